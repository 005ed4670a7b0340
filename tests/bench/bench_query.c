/* Point-contents throughput, per hull, on Quake's E1M1, a generated seeded
 * level and a generated terrain: the library's iterative walk (bsp_point_contents, with its
 * argument checks), the interleaved bsp_point_contents_many, a plain
 * recursive walk over nodes[] + planes[] with the axial fast path (the
 * FAQ's recursive descent), the same recursion and the bare loop over the
 * packed nodes (loop against recursion, nothing else different), and
 * brute force over the brushes (tests/support/brute.h). Plus compile and
 * load time, and the entry grid's cells and programs (src/runtime/entry_grid.h):
 * what share of the cells is one leaf or a program, and the programs'
 * bytes used and reserved. Prints name=value lines.
 *
 * Variants of the loop's step, all with the library's arithmetic (the
 * left-to-right dot product over the packed node): the child picked by
 * index (child[d < 0], no branch), by a branch with a leaf test on each
 * side (the library's form), by a branch in a while loop with an
 * "unlikely back side" hint, by a branch that prefetches the back child,
 * and two levels per step (a node and both its children together). The
 * axial shortcut p[axis] - dist that the sweeps take (same sign, other
 * arithmetic) is measured beside them for reference.
 *
 * Two point sets: "uniform" in the world's bounds grown by 64 units, so
 * that they cover open space, walls and the void outside, each point
 * independent of the last; and "walk", a random walk of steps up to 8
 * units per axis through the same box, as a game's successive queries
 * are. Each rate is the median of several passes that run every walk in
 * turn (the machine is shared), timed in the thread's CPU time. The walks
 * must agree on every point; the program fails if they do not. */
#include "brute.h"
#include "bsphull.h"
#include "bsphull_compile.h"
#include "levelgen.h"
#include "model.h"
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define BENCH_POINTS (1 << 17)
#define BENCH_BRUTE_POINTS (1 << 11)
#define BENCH_PASSES 7
#define BENCH_WALK_STEP 8.0

/* Wall clock, for compile and load. */
static double bench_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

/* The thread's CPU time, for the walks: slices given to other processes
 * on the shared machine do not count. */
static double bench_cpu(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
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

#define BENCH_DIFF(node, p) \
    ((node)->normal[0] * (p)[0] + (node)->normal[1] * (p)[1] + (node)->normal[2] * (p)[2] - (node)->dist)

/* A walk that picks the child by a branch, with the leaf test repeated on
 * each side, so that the next node's load starts on the predicted side
 * before the dot product is known; `before` runs at each node first, and
 * `diff` is the node's signed distance. */
#define BENCH_BRANCH_WALK(name, before, diff)                               \
    static int name(const bsp_qnode *q, int32_t n, const float p[3])        \
    {                                                                       \
        if (n < 0)                                                          \
            return n;                                                       \
        for (;;) {                                                          \
            const bsp_qnode *node = &q[n];                                  \
            before;                                                         \
            float d = diff;                                                 \
            if (d < 0.0f) {                                                 \
                n = node->child[1];                                         \
                if (n < 0)                                                  \
                    return n;                                               \
            } else {                                                        \
                n = node->child[0];                                         \
                if (n < 0)                                                  \
                    return n;                                               \
            }                                                               \
        }                                                                   \
    }

/* The library's loop (src/runtime/query.c), compiled here beside the recursions:
 * loop against recursion with the same data, flags and no argument
 * checks. */
BENCH_BRANCH_WALK(bench_loop_packed, (void)0, BENCH_DIFF(node, p))

/* The child by index: no branch, but the next load waits for the dot
 * product (the library's loop before). */
static int bench_loop_index(const bsp_qnode *q, int32_t n, const float p[3])
{
    while (n >= 0) {
        const bsp_qnode *node = &q[n];
        float d = BENCH_DIFF(node, p);
        n = node->child[d < 0.0f];
    }
    return n;
}

#if defined(__GNUC__)
#define BENCH_UNLIKELY(x) __builtin_expect(!!(x), 0)
#define BENCH_PREFETCH(a) __builtin_prefetch(a)
#else
#define BENCH_UNLIKELY(x) (x)
#define BENCH_PREFETCH(a) ((void)(a))
#endif

/* A branch in a while loop (one shared leaf test), back side "unlikely". */
static int bench_loop_hint(const bsp_qnode *q, int32_t n, const float p[3])
{
    while (n >= 0) {
        const bsp_qnode *node = &q[n];
        float d = BENCH_DIFF(node, p);
        if (BENCH_UNLIKELY(d < 0.0f))
            n = node->child[1];
        else
            n = node->child[0];
    }
    return n;
}

/* The library's branch, prefetching the back child's node so that a
 * mispredicted front guess finds it nearer. The address is formed as an
 * integer: a child may be a leaf (negative), and a prefetch never faults. */
BENCH_BRANCH_WALK(bench_loop_prefetch,
                  BENCH_PREFETCH((const void *)((uintptr_t)q + (uintptr_t)(intptr_t)node->child[1] * sizeof *q)),
                  BENCH_DIFF(node, p))

/* Two levels per step: the node's and both children's planes at once (the
 * three dot products are independent), then the grandchild by index. */
static int bench_loop_two_level(const bsp_qnode *q, int32_t n, const float p[3])
{
    while (n >= 0) {
        const bsp_qnode *node = &q[n];
        int32_t c0 = node->child[0], c1 = node->child[1];
        float d = BENCH_DIFF(node, p);
        if (c0 >= 0 && c1 >= 0) {
            const bsp_qnode *a = &q[c0], *b = &q[c1];
            float da = BENCH_DIFF(a, p), db = BENCH_DIFF(b, p);
            int32_t ga = a->child[da < 0.0f], gb = b->child[db < 0.0f];
            n = d < 0.0f ? gb : ga;
        } else {
            n = d < 0.0f ? c1 : c0;
        }
    }
    return n;
}

/* The library's branch with the sweeps' axial shortcut p[axis] - dist: the
 * same side for every point, but not the same arithmetic as
 * bsp_point_contents (a zero can differ in sign), so for reference only. */
BENCH_BRANCH_WALK(bench_loop_axial, (void)0,
                  node->type < 3 ? p[node->type] - node->dist : BENCH_DIFF(node, p))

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

typedef int (*bench_walk_fn)(const bsp_qnode *q, int32_t n, const float p[3]);

/* The walks timed per pass, in this order. */
enum {
    BENCH_ITERATIVE,
    BENCH_MANY,
    BENCH_RECURSIVE,
    BENCH_RECURSIVE_PACKED,
    BENCH_LOOP_PACKED,
    BENCH_LOOP_INDEX,
    BENCH_LOOP_HINT,
    BENCH_LOOP_PREFETCH,
    BENCH_LOOP_TWO_LEVEL,
    BENCH_LOOP_AXIAL,
    BENCH_WALKS
};

static const char *const bench_walk_name[BENCH_WALKS] = {
    "contents_iterative", "contents_many",      "contents_recursive",      "contents_recursive_packed",
    "contents_loop_packed", "contents_loop_index", "contents_loop_hint", "contents_loop_prefetch",
    "contents_loop_two_level", "contents_loop_axial",
};

static const bench_walk_fn bench_walk_packed[BENCH_WALKS] = {
    [BENCH_RECURSIVE_PACKED] = bench_recursive_packed, [BENCH_LOOP_PACKED] = bench_loop_packed,
    [BENCH_LOOP_INDEX] = bench_loop_index,             [BENCH_LOOP_HINT] = bench_loop_hint,
    [BENCH_LOOP_PREFETCH] = bench_loop_prefetch,       [BENCH_LOOP_TWO_LEVEL] = bench_loop_two_level,
    [BENCH_LOOP_AXIAL] = bench_loop_axial,
};

static int bench_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Median seconds per walk over BENCH_PASSES passes, each running every
 * walk once in turn; ref gets bsp_point_contents' answers. 1 when a walk
 * disagrees with it. */
static int bench_time_walks(const bsp_model *m, const bsp_hull *h, const float *pts, const char *pre, int *out,
                            int *ref, double median[BENCH_WALKS])
{
    const size_t n = BENCH_POINTS;
    double t[BENCH_WALKS][BENCH_PASSES];
    for (int pass = 0; pass < BENCH_PASSES; pass++) {
        for (int v = 0; v < BENCH_WALKS; v++) {
            int *dst = v == BENCH_ITERATIVE ? ref : out;
            double t0 = bench_cpu();
            if (v == BENCH_ITERATIVE) {
                for (size_t i = 0; i < n; i++)
                    dst[i] = bsp_point_contents(m, h, pts + 3 * i);
            } else if (v == BENCH_MANY) {
                bsp_point_contents_many(m, h, pts, n, dst);
            } else if (v == BENCH_RECURSIVE) {
                for (size_t i = 0; i < n; i++)
                    dst[i] = bench_recursive(m, h->root, pts + 3 * i);
            } else {
                bench_walk_fn walk = bench_walk_packed[v];
                for (size_t i = 0; i < n; i++)
                    dst[i] = walk(m->qnodes, h->root, pts + 3 * i);
            }
            t[v][pass] = bench_cpu() - t0;
            if (v == BENCH_ITERATIVE)
                continue;
            for (size_t i = 0; i < n; i++)
                if (out[i] != ref[i]) {
                    fprintf(stderr, "%s: %s differs from bsp_point_contents at point %zu\n", pre,
                            bench_walk_name[v], i);
                    return 1;
                }
        }
        bench_sink = out[n - 1];
    }
    for (int v = 0; v < BENCH_WALKS; v++) {
        qsort(t[v], BENCH_PASSES, sizeof t[v][0], bench_cmp_double);
        median[v] = t[v][BENCH_PASSES / 2];
    }
    return 0;
}

static void bench_print_walks(const char *pre, const double median[BENCH_WALKS])
{
    const double n = BENCH_POINTS;
    for (int v = 0; v < BENCH_WALKS; v++)
        printf("%s_%s=%.2f Mq/s\n", pre, bench_walk_name[v], n / median[v] / 1e6);
    printf("%s_iterative_over_recursive=%.2f ratio\n", pre, median[BENCH_RECURSIVE] / median[BENCH_ITERATIVE]);
    printf("%s_loop_over_recursive_packed=%.2f ratio\n", pre,
           median[BENCH_RECURSIVE_PACKED] / median[BENCH_LOOP_PACKED]);
    printf("%s_branch_over_index=%.2f ratio\n", pre, median[BENCH_LOOP_INDEX] / median[BENCH_LOOP_PACKED]);
    printf("%s_many_over_iterative=%.2f ratio\n", pre, median[BENCH_ITERATIVE] / median[BENCH_MANY]);
}

/* Where the uniform points go: the share answered by the cell alone (a
 * leaf, a program, a wide program), the share that walks from a cell's
 * entry node and the nodes it walks there, and the share outside the
 * grid (walked from the root). */
static void bench_point_shares(const bsp_model *m, const bsp_hull *h, const bsp_entry_grid *g, const float *pts,
                               const char *pre)
{
    long kind[5] = {0}, walked = 0;
    for (size_t i = 0; i < BENCH_POINTS; i++) {
        const float *p = pts + 3 * i;
        int32_t c = bsp_entry_grid_cell(g, p), e = c >= 0 ? g->entry[c] : h->root;
        int k = c < 0 ? 4 : e >= 0 ? 3 : e > BSP_ENTRY_PROG_BASE ? 0
                                       : bsp_entry_grid_prog_index(e) < g->max_progs ? 1 : 2;
        kind[k]++;
        for (int32_t n = k >= 3 ? e : -1; n >= 0; walked++) {
            const bsp_qnode *x = &m->qnodes[n];
            n = x->child[x->normal[0] * p[0] + x->normal[1] * p[1] + x->normal[2] * p[2] - x->dist < 0.0f];
        }
    }
    static const char *const name[5] = {"leaf", "program", "wide", "node", "outside"};
    for (int k = 0; k < 5; k++)
        printf("%s_points_%s=%.3f fraction\n", pre, name[k], (double)kind[k] / BENCH_POINTS);
    printf("%s_points_walked_nodes=%.3f nodes/walking point\n", pre,
           kind[3] + kind[4] ? (double)walked / (double)(kind[3] + kind[4]) : 0.0);
    printf("%s_points_nodes=%.3f nodes/point\n", pre, (double)walked / BENCH_POINTS);
}

/* Hull k's grid rebuilt without wide programs (its other budgets as the
 * model's) into *g, in arrays the bench owns; 1 when out of memory. */
static int bench_grid_without_wide(const bsp_model *m, int k, bsp_entry_grid *g)
{
    size_t cells = bsp_entry_grid_cells_for(m->num_nodes), progs = m->grids[k].max_progs;
    memset(g, 0, sizeof *g);
    g->entry = malloc(cells * sizeof *g->entry);
    g->progs = progs ? aligned_alloc(64, progs * sizeof *g->progs) : NULL;
    g->tables = progs ? malloc(progs * sizeof *g->tables) : NULL;
    g->prog_nodes = progs ? malloc(progs * sizeof *g->prog_nodes) : NULL;
    g->max_progs = (uint32_t)progs;
    if (!g->entry || (progs && (!g->progs || !g->tables || !g->prog_nodes)))
        return 1;
    bsp_entry_grid_build(m, k, g, cells);
    return 0;
}

static void bench_grid_free(bsp_entry_grid *g)
{
    free(g->entry);
    free(g->progs);
    free(g->tables);
    free(g->prog_nodes);
}

/* bsp_point_contents with and without the wide programs, alternating in
 * one process (the machine is shared: a pass of each in turn sees the same
 * load), BENCH_PASSES pairs, medians; the two must agree on every point. */
static int bench_wide_pair(const bsp_model *m, int k, const float *pts, const char *pre, int *out, int *ref)
{
    bsp_entry_grid *grids = calloc(m->num_hulls, sizeof *grids);
    if (!grids)
        return 1;
    memcpy(grids, m->grids, m->num_hulls * sizeof *grids);
    bsp_entry_grid plain;
    int status = bench_grid_without_wide(m, k, &plain);
    grids[k] = plain;
    bsp_model without = *m;
    without.grids = grids;
    const bsp_hull *h = bsp_model_hull(m, 0, k), *hw = bsp_model_hull(&without, 0, k);
    double t[2][BENCH_PASSES];
    for (int pass = 0; pass < BENCH_PASSES && status == 0; pass++)
        for (int v = 0; v < 2; v++) {
            const bsp_model *mv = v ? &without : m;
            const bsp_hull *hv = v ? hw : h;
            int *dst = v ? out : ref;
            double t0 = bench_cpu();
            for (size_t i = 0; i < BENCH_POINTS; i++)
                dst[i] = bsp_point_contents(mv, hv, pts + 3 * i);
            t[v][pass] = bench_cpu() - t0;
        }
    for (size_t i = 0; i < BENCH_POINTS && status == 0; i++)
        if (out[i] != ref[i]) {
            fprintf(stderr, "%s: the grid without wide programs differs at point %zu\n", pre, i);
            status = 1;
        }
    if (status == 0) {
        for (int v = 0; v < 2; v++)
            qsort(t[v], BENCH_PASSES, sizeof t[v][0], bench_cmp_double);
        double on = t[0][BENCH_PASSES / 2], off = t[1][BENCH_PASSES / 2];
        printf("%s_pair_contents_wide=%.2f Mq/s\n", pre, BENCH_POINTS / on / 1e6);
        printf("%s_pair_contents_no_wide=%.2f Mq/s\n", pre, BENCH_POINTS / off / 1e6);
        printf("%s_pair_wide_over_no_wide=%.2f ratio\n", pre, off / on);
    }
    bench_grid_free(&plain);
    free(grids);
    return status;
}

static int bench_hull(const bench_level *lv, int k, const float *pts, const float *walk_pts, int *out, int *ref)
{
    const bsp_model *m = lv->model;
    const bsp_hull *h = bsp_model_hull(m, 0, k);
    char pre[64], walk_pre[80];
    snprintf(pre, sizeof pre, "%s_hull%d", lv->name, k);
    snprintf(walk_pre, sizeof walk_pre, "%s_walk", pre);
    printf("%s_nodes=%u nodes\n", pre, bench_hull_nodes(m, h));
    printf("%s_depth=%u nodes\n", pre, h->depth);
    const bsp_entry_grid *g = &m->grids[k];
    long cells = (long)g->dim[0] * g->dim[1] * g->dim[2], leaf = 0, prog = 0;
    for (long c = 0; c < cells; c++) {
        leaf += g->entry[c] < 0 && g->entry[c] > BSP_ENTRY_PROG_BASE;
        prog += g->entry[c] <= BSP_ENTRY_PROG_BASE;
    }
    /* a program's bytes: its planes, table and entry node */
    size_t prog_bytes = sizeof(bsp_entry_prog) + sizeof(uint64_t) + sizeof(int32_t);
    printf("%s_grid_cells=%ld cells\n", pre, cells);
    printf("%s_grid_leaf_cells=%.3f fraction\n", pre, cells ? (double)leaf / cells : 0.0);
    printf("%s_grid_program_cells=%.3f fraction\n", pre, cells ? (double)prog / cells : 0.0);
    printf("%s_grid_programs=%u programs\n", pre, g->num_progs);
    printf("%s_grid_program_bytes=%zu bytes\n", pre, (size_t)g->num_progs * prog_bytes);
    printf("%s_grid_program_room=%zu bytes\n", pre, (size_t)g->max_progs * prog_bytes);
    long wide = 0;
    for (long c = 0; c < cells; c++)
        wide += g->entry[c] <= BSP_ENTRY_PROG_BASE &&
                bsp_entry_grid_prog_index(g->entry[c]) >= g->max_progs;
    size_t wide_bytes = sizeof(bsp_entry_wide) + sizeof(int32_t);
    printf("%s_grid_wide_cells=%.3f fraction\n", pre, cells ? (double)wide / cells : 0.0);
    printf("%s_grid_wide_programs=%u programs\n", pre, g->num_wide);
    printf("%s_grid_wide_bytes=%zu bytes\n", pre, (size_t)g->num_wide * wide_bytes);
    printf("%s_grid_wide_room=%zu bytes\n", pre, (size_t)g->max_wide * wide_bytes);
    bench_point_shares(m, h, g, pts, pre);
    if (bench_wide_pair(m, k, pts, pre, out, ref))
        return 1;
    if (getenv("BENCH_QUERY_PAIR_ONLY"))
        return 0;

    double median[BENCH_WALKS];
    if (bench_time_walks(m, h, walk_pts, walk_pre, out, ref, median))
        return 1;
    bench_print_walks(walk_pre, median);
    if (bench_time_walks(m, h, pts, pre, out, ref, median))
        return 1;
    bench_print_walks(pre, median);

    /* brute force: fewer points, one pass */
    double dmins[3], dmaxs[3];
    for (int c = 0; c < 3; c++) {
        dmins[c] = h->mins[c];
        dmaxs[c] = h->maxs[c];
    }
    size_t agree = 0, counted = 0;
    double t0 = bench_cpu();
    for (size_t i = 0; i < BENCH_BRUTE_POINTS; i++) {
        const float *p = pts + 3 * i;
        double dp[3] = {p[0], p[1], p[2]}, margin;
        int c = bsp_brute_contents(lv->brute, 0, dmins, dmaxs, dp, &margin);
        if (fabs(margin) >= 0.05) {
            counted++;
            agree += c == ref[i];
        }
    }
    double tb = bench_cpu() - t0;
    printf("%s_contents_brute=%.4f Mq/s\n", pre, BENCH_BRUTE_POINTS / tb / 1e6);
    printf("%s_many_over_brute=%.0f ratio\n", pre, tb / BENCH_BRUTE_POINTS / (median[BENCH_MANY] / BENCH_POINTS));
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

static int bench_level_run(bench_level *lv, float *pts, float *walk_pts, int *out, int *ref)
{
    bsp_error err;
    bsp_compile_options opt = bsp_default_compile_options();
    opt.splitter = bsp_bench_splitter();
    double t0 = bench_now();
    lv->model = bsp_compile_map(lv->text, lv->len, &opt, &err);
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
    printf("%s_splitter=%s\n", lv->name, bsp_bench_splitter_name());
    printf("%s_compile_time=%.3f s\n", lv->name, t1 - t0);
    float mins[3], maxs[3];
    bsp_model_submodel_bounds(lv->model, 0, mins, maxs);
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 0xC0FFEE);
    for (size_t i = 0; i < BENCH_POINTS; i++)
        for (int c = 0; c < 3; c++)
            pts[3 * i + c] = (float)bsp_test_rng_uniform(&rng, mins[c] - 64.0, maxs[c] + 64.0);
    /* the walk starts at the box's centre and is clamped to it */
    double at[3];
    for (int c = 0; c < 3; c++)
        at[c] = 0.5 * ((double)mins[c] + maxs[c]);
    for (size_t i = 0; i < BENCH_POINTS; i++)
        for (int c = 0; c < 3; c++) {
            at[c] += bsp_test_rng_uniform(&rng, -BENCH_WALK_STEP, BENCH_WALK_STEP);
            at[c] = fmax(mins[c] - 64.0, fmin(maxs[c] + 64.0, at[c]));
            walk_pts[3 * i + c] = (float)at[c];
        }
    int status = bench_load(lv);
    bsp_model_info info = bsp_model_get_info(lv->model);
    for (int k = 0; k < info.num_hulls && status == 0; k++)
        status = bench_hull(lv, k, pts, walk_pts, out, ref);
    return status;
}

int main(void)
{
    float *pts = malloc(3 * sizeof(float) * BENCH_POINTS), *walk_pts = malloc(3 * sizeof(float) * BENCH_POINTS);
    int *out = malloc(sizeof(int) * BENCH_POINTS), *ref = malloc(sizeof(int) * BENCH_POINTS);
    if (!pts || !walk_pts || !out || !ref)
        return 1;
    enum { BENCH_LEVELS = 3 };
    bench_level levels[BENCH_LEVELS];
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
    /* bench_compile's terrain: sloped planes everywhere */
    bsp_terrain_options to = bsp_terrain_defaults();
    to.cells = 48;
    levels[2].name = "terrain";
    levels[2].text = bsp_levelgen_terrain(4646, &to, &levels[2].len);
    int status = levels[1].text && levels[2].text ? 0 : 1;
    for (int l = 0; l < BENCH_LEVELS && status == 0; l++)
        status = bench_level_run(&levels[l], pts, walk_pts, out, ref);
    for (int l = 0; l < BENCH_LEVELS; l++) {
        bsp_model_free(levels[l].model);
        if (levels[l].brute)
            bsp_brute_free(levels[l].brute);
        free(levels[l].text);
    }
    free(pts);
    free(walk_pts);
    free(out);
    free(ref);
    return status;
}
