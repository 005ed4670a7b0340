/* Point-contents throughput, per hull, on Quake's E1M1 and on a generated
 * seeded level: the library's iterative walk (bsp_point_contents, with its
 * argument checks), the interleaved bsp_point_contents_many, a plain
 * recursive walk over nodes[] + planes[] with the axial fast path (the
 * FAQ's recursive descent), the same recursion and the bare loop over the
 * packed nodes (loop against recursion, nothing else different), and
 * brute force over the brushes (tests/support/brute.h). Plus compile and
 * load time. Prints name=value lines.
 *
 * Points are uniform in the world's bounds grown by 64 units, so that they
 * cover open space, walls and the void outside. Each rate is the best of
 * several timed passes (the machine is shared). The walks must agree on
 * every point; the program fails if they do not. */
#include "brute.h"
#include "bsphull.h"
#include "levelgen.h"
#include "model.h"
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define BENCH_POINTS (1 << 18)
#define BENCH_BRUTE_POINTS (1 << 11)
#define BENCH_PASSES 5

static double bench_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

/* A point walk is tail recursive, and compilers turn tail self-calls into
 * the loop; this empty barrier after each call keeps the recursion real. */
#if defined(__GNUC__)
#define BENCH_KEEP_CALL(r) __asm__ volatile("" : "+r"(r))
#else
#define BENCH_KEEP_CALL(r) ((void)0)
#endif

/* The recursive walk: the classic form, nodes[] then planes[], an axial
 * fast path on the plane type, one call per level. */
static int bench_recursive(const bsp_model *m, int32_t n, const float p[3])
{
    if (n < 0)
        return n;
    const bsp_node *node = &m->nodes[n];
    const bsp_plane *pl = &m->planes[node->plane];
    unsigned t = m->plane_types[node->plane];
    float d = t < 3 ? p[t] - pl->dist : pl->normal[0] * p[0] + pl->normal[1] * p[1] + pl->normal[2] * p[2] - pl->dist;
    int r = bench_recursive(m, node->child[d < 0.0f], p);
    BENCH_KEEP_CALL(r);
    return r;
}

/* The same recursion over the packed nodes the iterative walk uses, so the
 * iterative/recursive ratio compares control flow only. */
static int bench_recursive_packed(const bsp_qnode *q, int32_t n, const float p[3])
{
    if (n < 0)
        return n;
    const bsp_qnode *node = &q[n];
    float d = node->normal[0] * p[0] + node->normal[1] * p[1] + node->normal[2] * p[2] - node->dist;
    int r = bench_recursive_packed(q, node->child[d < 0.0f], p);
    BENCH_KEEP_CALL(r);
    return r;
}

/* The library's loop, compiled here beside the recursions: loop against
 * recursion with the same data, flags and no argument checks. */
static int bench_loop_packed(const bsp_qnode *q, int32_t n, const float p[3])
{
    while (n >= 0) {
        const bsp_qnode *node = &q[n];
        float d = node->normal[0] * p[0] + node->normal[1] * p[1] + node->normal[2] * p[2] - node->dist;
        n = node->child[d < 0.0f];
    }
    return n;
}

static volatile int bench_sink;

typedef struct bench_level {
    const char *name;
    char *text;
    size_t len;
    bsp_model *model;
    bsp_brute *brute;
} bench_level;

/* Nodes of the hull's tree: contiguous from its root, so the largest index
 * reachable bounds it. */
static uint32_t bench_hull_nodes(const bsp_model *m, const bsp_hull *h)
{
    if (h->root < 0)
        return 0;
    uint32_t last = (uint32_t)h->root;
    for (uint32_t i = (uint32_t)h->root; i <= last && i < m->num_nodes; i++)
        for (int c = 0; c < 2; c++)
            if (m->nodes[i].child[c] > (int32_t)last)
                last = (uint32_t)m->nodes[i].child[c];
    return last - (uint32_t)h->root + 1;
}

static int bench_hull(const bench_level *lv, int k, const float *pts, int *out, int *ref)
{
    const bsp_model *m = lv->model;
    const bsp_hull *h = bsp_model_hull(m, 0, k);
    const size_t n = BENCH_POINTS;
    char pre[64];
    snprintf(pre, sizeof pre, "%s_hull%d", lv->name, k);
    printf("%s_nodes=%u nodes\n", pre, bench_hull_nodes(m, h));
    printf("%s_depth=%u nodes\n", pre, h->depth);

    double best[5] = {1e30, 1e30, 1e30, 1e30, 1e30};
    for (int pass = 0; pass < BENCH_PASSES; pass++) {
        double t0 = bench_now();
        for (size_t i = 0; i < n; i++)
            ref[i] = bsp_point_contents(m, h, pts + 3 * i);
        double t1 = bench_now();
        bsp_point_contents_many(m, h, pts, n, out);
        double t2 = bench_now();
        for (size_t i = 0; i < n; i++)
            if (out[i] != ref[i]) {
                fprintf(stderr, "%s: contents_many differs at point %zu\n", pre, i);
                return 1;
            }
        for (size_t i = 0; i < n; i++)
            out[i] = bench_recursive(m, h->root, pts + 3 * i);
        double t3 = bench_now();
        for (size_t i = 0; i < n; i++)
            if (out[i] != ref[i]) {
                fprintf(stderr, "%s: recursive walk differs at point %zu\n", pre, i);
                return 1;
            }
        double t4 = bench_now();
        for (size_t i = 0; i < n; i++)
            out[i] = bench_recursive_packed(m->qnodes, h->root, pts + 3 * i);
        double t5 = bench_now();
        bench_sink = out[n - 1];
        for (size_t i = 0; i < n; i++)
            out[i] = bench_loop_packed(m->qnodes, h->root, pts + 3 * i);
        double t6 = bench_now();
        for (size_t i = 0; i < n; i++)
            if (out[i] != ref[i]) {
                fprintf(stderr, "%s: loop walk differs at point %zu\n", pre, i);
                return 1;
            }
        double t[5] = {t1 - t0, t2 - t1, t3 - t2, t5 - t4, t6 - t5};
        for (int v = 0; v < 5; v++)
            if (t[v] < best[v])
                best[v] = t[v];
    }
    printf("%s_contents_iterative=%.2f Mq/s\n", pre, (double)n / best[0] / 1e6);
    printf("%s_contents_many=%.2f Mq/s\n", pre, (double)n / best[1] / 1e6);
    printf("%s_contents_recursive=%.2f Mq/s\n", pre, (double)n / best[2] / 1e6);
    printf("%s_contents_recursive_packed=%.2f Mq/s\n", pre, (double)n / best[3] / 1e6);
    printf("%s_contents_loop_packed=%.2f Mq/s\n", pre, (double)n / best[4] / 1e6);
    printf("%s_iterative_over_recursive=%.2f ratio\n", pre, best[2] / best[0]);
    printf("%s_loop_over_recursive_packed=%.2f ratio\n", pre, best[3] / best[4]);
    printf("%s_many_over_iterative=%.2f ratio\n", pre, best[0] / best[1]);

    /* brute force: fewer points, one pass */
    double dmins[3], dmaxs[3];
    for (int c = 0; c < 3; c++) {
        dmins[c] = h->mins[c];
        dmaxs[c] = h->maxs[c];
    }
    size_t agree = 0, counted = 0;
    double t0 = bench_now();
    for (size_t i = 0; i < BENCH_BRUTE_POINTS; i++) {
        const float *p = pts + 3 * i;
        double dp[3] = {p[0], p[1], p[2]}, margin;
        int c = bsp_brute_contents(lv->brute, 0, dmins, dmaxs, dp, &margin);
        if (fabs(margin) >= 0.05) {
            counted++;
            agree += c == ref[i];
        }
    }
    double tb = bench_now() - t0;
    printf("%s_contents_brute=%.4f Mq/s\n", pre, BENCH_BRUTE_POINTS / tb / 1e6);
    printf("%s_many_over_brute=%.0f ratio\n", pre, tb / BENCH_BRUTE_POINTS / (best[1] / (double)n));
    printf("%s_agree_with_brute=%.4f fraction\n", pre, counted ? (double)agree / (double)counted : 1.0);
    return 0;
}

static int bench_load(const bench_level *lv)
{
    void *image = NULL;
    bsp_error err;
    size_t size = bsp_model_to_memory(lv->model, &image, &err);
    if (!size) {
        fprintf(stderr, "%s: %s\n", lv->name, err.message);
        return 1;
    }
    char path[] = "/tmp/bench_query_XXXXXX";
    int fd = mkstemp(path);
    if (fd < 0 || write(fd, image, size) != (ssize_t)size) {
        fprintf(stderr, "%s: cannot write %s\n", lv->name, path);
        bsp_free(image);
        return 1;
    }
    close(fd);
    double best_mem = 1e30, best_file = 1e30;
    for (int pass = 0; pass < 20; pass++) {
        double t0 = bench_now();
        bsp_model *a = bsp_model_from_memory(image, size, &err);
        double t1 = bench_now();
        bsp_model *b = bsp_model_load(path, &err);
        double t2 = bench_now();
        if (!a || !b) {
            fprintf(stderr, "%s: reload failed: %s\n", lv->name, err.message);
            bsp_model_free(a);
            bsp_model_free(b);
            bsp_free(image);
            unlink(path);
            return 1;
        }
        bsp_model_free(a);
        bsp_model_free(b);
        if (t1 - t0 < best_mem)
            best_mem = t1 - t0;
        if (t2 - t1 < best_file)
            best_file = t2 - t1;
    }
    bsp_model_info info = bsp_model_get_info(lv->model);
    printf("%s_file_bytes=%zu bytes\n", lv->name, size);
    printf("%s_model_bytes=%zu bytes\n", lv->name, info.bytes);
    printf("%s_load_from_memory=%.3f ms\n", lv->name, best_mem * 1e3);
    printf("%s_load_file=%.3f ms\n", lv->name, best_file * 1e3);
    bsp_free(image);
    unlink(path);
    return 0;
}

static int bench_level_run(bench_level *lv, float *pts, int *out, int *ref)
{
    bsp_error err;
    double t0 = bench_now();
    lv->model = bsp_compile_map(lv->text, lv->len, NULL, &err);
    double t1 = bench_now();
    if (!lv->model) {
        fprintf(stderr, "%s: compile failed: %s\n", lv->name, err.message);
        return 1;
    }
    lv->brute = bsp_brute_create(lv->text, lv->len);
    if (!lv->brute) {
        fprintf(stderr, "%s: brute force could not read the level\n", lv->name);
        return 1;
    }
    printf("%s_compile_time=%.3f s\n", lv->name, t1 - t0);
    float mins[3], maxs[3];
    bsp_model_submodel_bounds(lv->model, 0, mins, maxs);
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 0xC0FFEE);
    for (size_t i = 0; i < BENCH_POINTS; i++)
        for (int c = 0; c < 3; c++)
            pts[3 * i + c] = (float)bsp_test_rng_uniform(&rng, mins[c] - 64.0, maxs[c] + 64.0);
    int status = bench_load(lv);
    bsp_model_info info = bsp_model_get_info(lv->model);
    for (int k = 0; k < info.num_hulls && status == 0; k++)
        status = bench_hull(lv, k, pts, out, ref);
    return status;
}

int main(void)
{
    float *pts = malloc(3 * sizeof(float) * BENCH_POINTS);
    int *out = malloc(sizeof(int) * BENCH_POINTS), *ref = malloc(sizeof(int) * BENCH_POINTS);
    if (!pts || !out || !ref)
        return 1;
    bench_level levels[2];
    memset(levels, 0, sizeof levels);
    levels[0].name = "e1m1";
    levels[0].text = bsp_test_read_file("data/e1m1.map", &levels[0].len);
    if (!levels[0].text) {
        fprintf(stderr, "cannot read data/e1m1.map (run from tests/)\n");
        return 1;
    }
    bsp_levelgen_options o = bsp_levelgen_defaults();
    o.num_brushes = 2000;
    o.extent = 2048;
    levels[1].name = "gen2000";
    levels[1].text = bsp_levelgen(1, &o, &levels[1].len);
    int status = levels[1].text ? 0 : 1;
    for (int l = 0; l < 2 && status == 0; l++)
        status = bench_level_run(&levels[l], pts, out, ref);
    for (int l = 0; l < 2; l++) {
        bsp_model_free(levels[l].model);
        if (levels[l].brute)
            bsp_brute_free(levels[l].brute);
        free(levels[l].text);
    }
    free(pts);
    free(out);
    free(ref);
    return status;
}
