/* Compile time, peak memory and tree size: E1M1 with the default hulls,
 * seeded generated levels of 250 to 100,000 brushes, and 16,000 copies of
 * one brush; then the faces of one brush against its number of sides. */
#include "bsphull.h"
#include "bsphull_compile.h"
#include "brush.h"
#include "levelgen.h"
#include "polytope.h"
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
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

/* A worldspawn of n copies of one 64-unit box (malloc'd text). */
static char *bsp_bench_copies(int n, size_t *len)
{
    static const char box[] = "{\n"
                              "( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n"
                              "( 64 0 0 ) ( 64 0 1 ) ( 64 1 0 ) t 0 0 0 1 1\n"
                              "( 0 0 0 ) ( 0 0 1 ) ( 1 0 0 ) t 0 0 0 1 1\n"
                              "( 0 64 0 ) ( 1 64 0 ) ( 0 64 1 ) t 0 0 0 1 1\n"
                              "( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) t 0 0 0 1 1\n"
                              "( 0 0 64 ) ( 0 1 64 ) ( 1 0 64 ) t 0 0 0 1 1\n"
                              "}\n";
    static const char head[] = "{\n\"classname\" \"worldspawn\"\n", tail[] = "}\n";
    size_t size = sizeof head - 1 + (size_t)n * (sizeof box - 1) + sizeof tail;
    char *text = malloc(size);
    if (!text)
        return NULL;
    char *p = text;
    memcpy(p, head, sizeof head - 1);
    p += sizeof head - 1;
    for (int i = 0; i < n; i++, p += sizeof box - 1)
        memcpy(p, box, sizeof box - 1);
    memcpy(p, tail, sizeof tail);
    *len = size - 1;
    return text;
}

static double bsp_bench_cpu(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

/* CPU time of the last compile of bsp_bench_compile (the wall clock counts
 * what other processes on the machine take from it). */
static double bsp_bench_last_cpu;

/* Best of `reps` wall-clock times for one compile. */
static bsp_model *bsp_bench_compile(const char *text, size_t len, int reps, double *best)
{
    bsp_model *m = NULL;
    *best = 1e30;
    for (int r = 0; r < reps; r++) {
        bsp_error err;
        if (m)
            bsp_model_free(m);
        double t0 = bsp_bench_now(), c0 = bsp_bench_cpu();
        m = bsp_compile_map(text, len, NULL, &err);
        double t = bsp_bench_now() - t0;
        bsp_bench_last_cpu = bsp_bench_cpu() - c0;
        if (!m) {
            fprintf(stderr, "compile failed: %s\n", err.message);
            exit(1);
        }
        if (t < *best)
            *best = t;
    }
    return m;
}

/* The faces of one brush of n sides tangent to a sphere (radius 1024),
 * from its polytope (bsp_polytope_faces, what bsp_brush_make_faces uses)
 * and by clipping each face by every other side (bsp_brush_clip_faces,
 * the fallback and the former way; up to 4,096 sides, as it grows with
 * n^2). CPU time (the machine may be shared), best of several runs;
 * ns_per_side shows the growth. */
static void bsp_bench_brush_faces(void)
{
    static const int sides[] = {64, 256, 1024, 4096, 16384};
    const double c[3] = {0, 0, 0};
    for (size_t s = 0; s < sizeof sides / sizeof sides[0]; s++) {
        int n = sides[s];
        double (*raw)[4] = malloc((size_t)n * sizeof *raw);
        bsp_dplane *planes = malloc((size_t)n * sizeof *planes);
        bsp_winding **faces = malloc((size_t)n * sizeof *faces);
        if (!raw || !planes || !faces) {
            fprintf(stderr, "bench_compile: out of memory for %d sides\n", n);
            exit(1);
        }
        bsp_levelgen_sphere_planes(77, n, c, 1024, raw);
        for (int i = 0; i < n; i++) {
            memcpy(planes[i].normal, raw[i], sizeof planes[i].normal);
            planes[i].dist = raw[i][3];
        }
        int runs = n <= 1024 ? 20 : 3, made = 0;
        double best = HUGE_VAL;
        for (int r = 0; r < runs; r++) {
            double t0 = bsp_bench_cpu(), width;
            int st = bsp_polytope_faces(planes, n, BSP_FACE_EPSILON, faces, &width);
            best = fmin(best, bsp_bench_cpu() - t0);
            made = 0;
            for (int i = 0; i < n; i++) {
                made += faces[i] != NULL;
                bsp_winding_free(faces[i]);
            }
            if (st != BSP_OK) {
                fprintf(stderr, "bench_compile: polytope of %d sides: status %d\n", n, st);
                exit(1);
            }
        }
        printf("brush_faces_%d_sides_faces=%d\n", n, made);
        printf("brush_faces_%d_sides_polytope_time=%.3f ms\n", n, best * 1e3);
        printf("brush_faces_%d_sides_polytope_ns_per_side=%.0f ns\n", n, best * 1e9 / n);
        if (n <= 4096) {
            bsp_plane_pool pool;
            bsp_plane_pool_init(&pool);
            bsp_brush *b;
            int defect;
            if (bsp_brush_from_planes(planes, n, BSP_CONTENTS_SOLID, &pool, &b, &defect) != BSP_OK || !b) {
                fprintf(stderr, "bench_compile: brush of %d sides not built (defect %d)\n", n, defect);
                exit(1);
            }
            best = HUGE_VAL;
            for (int r = 0; r < (n <= 256 ? 20 : 1); r++) {
                double t0 = bsp_bench_cpu();
                if (bsp_brush_clip_faces(b, &pool) != BSP_OK) {
                    fprintf(stderr, "bench_compile: out of memory clipping %d sides\n", n);
                    exit(1);
                }
                best = fmin(best, bsp_bench_cpu() - t0);
            }
            printf("brush_faces_%d_sides_clip_time=%.3f ms\n", n, best * 1e3);
            printf("brush_faces_%d_sides_clip_ns_per_side=%.0f ns\n", n, best * 1e9 / n);
            bsp_brush_free(b);
            bsp_plane_pool_free(&pool);
        }
        free(raw);
        free(planes);
        free(faces);
    }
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
    printf("e1m1_compile_cpu=%.3f s\n", bsp_bench_last_cpu);
    printf("e1m1_compile_peak_heap=%.1f MB\n", (double)bsp_test_counter_peak_bytes() / 1e6);
    printf("e1m1_compile_peak_rss=%.1f MB\n", (double)ru.ru_maxrss / 1e3);
    bsp_bench_report("e1m1", m);
    bsp_model_free(m);
    free(text);

    /* Generated levels up to 100,000 brushes (extent grows with the square
     * root of the count, as in the tests), then 16,000 copies of one box
     * (the pairing worst case of the hidden-sides pass). The peak heap is
     * what the library held at most during the compile; the RSS, the
     * process's peak so far. */
    static const int sizes[] = {250, 1000, 4000, 16000, 100000};
    for (size_t i = 0; i <= sizeof sizes / sizeof sizes[0]; i++) {
        char name[64];
        char *gen;
        if (i < sizeof sizes / sizeof sizes[0]) {
            bsp_levelgen_options o = bsp_levelgen_defaults();
            o.num_brushes = sizes[i];
            o.extent = 256.0 * sqrt((double)sizes[i] / 16.0);
            gen = bsp_levelgen(1234, &o, &len);
            snprintf(name, sizeof name, "gen%d", sizes[i]);
        } else {
            gen = bsp_bench_copies(16000, &len);
            snprintf(name, sizeof name, "copies16000");
        }
        if (!gen) {
            fprintf(stderr, "bench_compile: out of memory generating %s\n", name);
            return 1;
        }
        bsp_test_counter_reset();
        m = bsp_bench_compile(gen, len, 1, &best);
        getrusage(RUSAGE_SELF, &ru);
        printf("%s_compile_time=%.3f s\n", name, best);
        printf("%s_compile_cpu=%.3f s\n", name, bsp_bench_last_cpu);
        printf("%s_compile_peak_heap=%.1f MB\n", name, (double)bsp_test_counter_peak_bytes() / 1e6);
        printf("%s_compile_peak_rss=%.1f MB\n", name, (double)ru.ru_maxrss / 1e3);
        bsp_bench_report(name, m);
        bsp_model_free(m);
        free(gen);
    }

    /* Terrain as Quake 3 terrain converts (tests/support/levelgen.c): 48 x 48
     * quads, two 5-side prisms each, plus walls and wedges: 4,640 brushes
     * with rounded, near-shared planes. */
    bsp_terrain_options to = bsp_terrain_defaults();
    to.cells = 48;
    to.num_walls = 12;
    to.num_wedges = 8;
    char *terrain = bsp_levelgen_terrain(4646, &to, &len);
    bsp_test_counter_reset();
    m = bsp_bench_compile(terrain, len, 1, &best);
    int terrain_brushes = to.cells * to.cells * 2 + 2 * to.num_walls + to.num_wedges;
    printf("terrain_brushes=%d\n", terrain_brushes);
    printf("terrain_compile_time=%.3f s\n", best);
    printf("terrain_compile_cpu=%.3f s\n", bsp_bench_last_cpu);
    printf("terrain_compile_cpu_per_brush=%.1f us\n", 1e6 * bsp_bench_last_cpu / terrain_brushes);
    printf("terrain_compile_peak_heap=%.1f MB\n", (double)bsp_test_counter_peak_bytes() / 1e6);
    bsp_bench_report("terrain", m);
    bsp_model_free(m);
    free(terrain);
    /* Smaller terrains of the same kind, for the growth with the brush
     * count: CPU time per brush (three hulls and the faces). */
    static const int cells[] = {12, 24, 34};
    for (size_t i = 0; i < sizeof cells / sizeof cells[0]; i++) {
        to.cells = cells[i];
        terrain = bsp_levelgen_terrain(4646, &to, &len);
        if (!terrain) {
            fprintf(stderr, "bench_compile: out of memory generating a terrain\n");
            return 1;
        }
        int brushes = to.cells * to.cells * 2 + 2 * to.num_walls + to.num_wedges;
        m = bsp_bench_compile(terrain, len, 1, &best);
        printf("terrain%d_compile_cpu=%.3f s\n", brushes, bsp_bench_last_cpu);
        printf("terrain%d_compile_cpu_per_brush=%.1f us\n", brushes, 1e6 * bsp_bench_last_cpu / brushes);
        bsp_model_free(m);
        free(terrain);
    }
    bsp_set_allocator(NULL);
    bsp_bench_brush_faces();
    return 0;
}
