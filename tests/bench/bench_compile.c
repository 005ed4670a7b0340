/* Compile time, peak memory and tree size: E1M1 with the default hulls,
 * and seeded generated levels of growing size. */
#include "bsphull.h"
#include "bsphull_compile.h"
#include "levelgen.h"
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include <sys/resource.h>
#include <time.h>

static double bsp_bench_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* Nodes reachable from a hull's root (explicit stack; trees are not shared). */
static int32_t bsp_bench_hull_nodes(const bsp_model *m, const bsp_hull *h)
{
    const bsp_node *nodes = bsp_model_nodes(m);
    int32_t stack[256], top = 0, count = 0;
    if (h->root >= 0)
        stack[top++] = h->root;
    while (top > 0) {
        const bsp_node *n = &nodes[stack[--top]];
        count++;
        for (int s = 0; s < 2; s++)
            if (n->child[s] >= 0 && top < 256)
                stack[top++] = n->child[s];
    }
    return count;
}

static void bsp_bench_report(const char *name, const bsp_model *m)
{
    bsp_model_info info = bsp_model_get_info(m);
    printf("%s_planes=%d\n", name, info.num_planes);
    printf("%s_nodes=%d\n", name, info.num_nodes);
    printf("%s_bytes=%zu bytes\n", name, info.bytes);
    printf("%s_dropped_brushes=%d\n", name, info.dropped_brushes);
    for (int h = 0; h < info.num_hulls; h++) {
        const bsp_hull *hull = bsp_model_hull(m, 0, h);
        printf("%s_hull%d_nodes=%d\n", name, h, (int)bsp_bench_hull_nodes(m, hull));
        printf("%s_hull%d_depth=%u\n", name, h, hull->depth);
    }
}

/* Best of `reps` wall-clock times for one compile. */
static bsp_model *bsp_bench_compile(const char *text, size_t len, int reps, double *best)
{
    bsp_model *m = NULL;
    *best = 1e30;
    for (int r = 0; r < reps; r++) {
        bsp_error err;
        if (m)
            bsp_model_free(m);
        double t0 = bsp_bench_now();
        m = bsp_compile_map(text, len, NULL, &err);
        double t = bsp_bench_now() - t0;
        if (!m) {
            fprintf(stderr, "compile failed: %s\n", err.message);
            exit(1);
        }
        if (t < *best)
            *best = t;
    }
    return m;
}

int main(void)
{
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    if (!text) {
        fprintf(stderr, "bench_compile: cannot read data/e1m1.map\n");
        return 1;
    }
    bsp_test_counter_reset();
    bsp_test_counter_install();
    double best;
    bsp_model *m = bsp_bench_compile(text, len, 3, &best);
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("e1m1_compile_time=%.3f s\n", best);
    printf("e1m1_compile_peak_heap=%.1f MB\n", (double)bsp_test_counter_peak_bytes() / 1e6);
    printf("e1m1_compile_peak_rss=%.1f MB\n", (double)ru.ru_maxrss / 1e3);
    bsp_bench_report("e1m1", m);
    bsp_model_free(m);
    free(text);

    static const int sizes[] = {250, 500, 1000, 2000};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        bsp_levelgen_options o = bsp_levelgen_defaults();
        o.num_brushes = sizes[i];
        o.extent = 256.0 * sqrt((double)sizes[i] / 16.0);
        char *gen = bsp_levelgen(1234, &o, &len);
        bsp_test_counter_reset();
        m = bsp_bench_compile(gen, len, 1, &best);
        char name[64];
        snprintf(name, sizeof name, "gen%d", sizes[i]);
        printf("%s_compile_time=%.3f s\n", name, best);
        printf("%s_compile_peak_heap=%.1f MB\n", name, (double)bsp_test_counter_peak_bytes() / 1e6);
        bsp_bench_report(name, m);
        bsp_model_free(m);
        free(gen);
    }
    bsp_set_allocator(NULL);
    return 0;
}
