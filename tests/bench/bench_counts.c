/* Where the query time goes, in counts rather than seconds: nodes visited
 * per query kind, with and without the entry grid (src/runtime/entry_grid.c), and
 * the grid's own figures (for short sweeps the nodes from where
 * bsp_trace_line starts them and the share the grid answers without a
 * walk; long sweeps start at the root); for sweeps also the nodes above
 * the first plane that separates the ends, which bsp_trace_line_many walks
 * in its lanes, and how many segments lie in one leaf. Then the two
 * splitters (BSP_SPLITTER_SAH, _BALANCE) side by side on the levels of
 * bench_trace and the rival bench (E1M1, gen3000, terrain): compile time,
 * per hull nodes, deepest and mean leaf depth, and the point hull's
 * visited nodes per query kind (names counts_split_LEVEL_SPLITTER_*).
 * Prints name=value lines.
 *
 *   bench_counts                 the counts, on E1M1 and a generated level
 *   bench_counts --splitters     only the splitter comparison
 *   bench_counts --save DIR      compiles both and writes DIR/e1m1.bsph,
 *                                DIR/gen3000.bsph
 *   bench_counts --loop KIND FILE GRID
 *                                loads FILE and runs one query set of KIND
 *                                (contents, short, long) in
 *                                bench_counts_loop, with the grid (GRID 1)
 *                                or without it (0): `make bench-counts`
 *                                runs this under callgrind's cache and
 *                                branch simulation, collecting only that
 *                                function, and prints instructions, cache
 *                                misses and mispredicted branches per query.
 *   bench_counts --world FILE    loads FILE and runs the world frames of the
 *                                rival bench (10,000 spheres of radius 4-48
 *                                moving in the level's empty space: begin
 *                                frame, insert_many, pairs) in
 *                                bench_counts_world_frames, after two
 *                                frames of warm-up; `make bench-counts`
 *                                prints their counts per frame.
 *
 * Nodes are counted by walks written here that take the library's path:
 * a point walk is one path, and a sweep's count is the FAQ's recursive
 * front-to-back walk (1.27), which cuts the segment where the library's
 * walk does, stopping at the first blocking leaf after a free one. */
#include "bsphull_compile.h"
#include "levelgen.h"
#include "model.h"
#include "spheregrid.h"
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define BENCH_COUNTS_POINTS 100000
#define BENCH_COUNTS_SWEEPS 20000

static volatile double bench_counts_sink;

/* Nodes a point walk from n visits. */
static int bench_counts_point_nodes(const bsp_qnode *q, int32_t n, const float p[3])
{
    int k = 0;
    while (n >= 0) {
        const bsp_qnode *x = &q[n];
        float d = x->normal[0] * p[0] + x->normal[1] * p[1] + x->normal[2] * p[2] - x->dist;
        n = x->child[d < 0.0f];
        k++;
    }
    return k;
}

typedef struct bench_counts_sweep {
    const bsp_qnode *q;
    const float *s, *e;
    int state; /* 0 first leaf, 1 starting solid, 2 free */
    long nodes;
} bench_counts_sweep;

/* Returns 1 at the hit. Recursion is fine here: this is a bench. */
static int bench_counts_sweep_walk(bench_counts_sweep *w, int32_t n, float t0, float t1)
{
    if (n < 0) {
        int solid = n == BSP_CONTENTS_SOLID || n == BSP_CONTENTS_SKY;
        if (solid && w->state == 2)
            return 1;
        if (solid && w->state == 0)
            w->state = 1;
        if (!solid)
            w->state = 2;
        return 0;
    }
    w->nodes++;
    const bsp_qnode *x = &w->q[n];
    float ds, de;
    if (x->type < 3) {
        ds = w->s[x->type] - x->dist;
        de = w->e[x->type] - x->dist;
    } else {
        ds = x->normal[0] * w->s[0] + x->normal[1] * w->s[1] + x->normal[2] * w->s[2] - x->dist;
        de = x->normal[0] * w->e[0] + x->normal[1] * w->e[1] + x->normal[2] * w->e[2] - x->dist;
    }
    if (ds >= 0 && de >= 0)
        return bench_counts_sweep_walk(w, x->child[0], t0, t1);
    if (ds < 0 && de < 0)
        return bench_counts_sweep_walk(w, x->child[1], t0, t1);
    int side = ds < 0;
    float tc = ds / (ds - de);
    if (tc >= t1 && t1 < 1)
        return bench_counts_sweep_walk(w, x->child[side], t0, t1);
    if (tc <= t0 && t0 > 0)
        return bench_counts_sweep_walk(w, x->child[side ^ 1], t0, t1);
    if (bench_counts_sweep_walk(w, x->child[side], t0, tc))
        return 1;
    return bench_counts_sweep_walk(w, x->child[side ^ 1], tc, t1);
}

static long bench_counts_sweep_nodes(const bsp_model *m, int32_t start, const float s[3], const float e[3])
{
    bench_counts_sweep w = {m->qnodes, s, e, 0, 0};
    bench_counts_sweep_walk(&w, start, 0.0f, 1.0f);
    return w.nodes;
}

/* The part of a sweep bsp_trace_line_many walks in its lanes: nodes from
 * the root while both ends lie on one side; *whole is 1 when that reaches
 * a leaf (the segment lies in one leaf), 0 when a plane separates them. */
static int bench_counts_lane_nodes(const bsp_qnode *q, int32_t n, const float s[3], const float e[3],
                                   int *whole)
{
    int k = 0;
    while (n >= 0) {
        const bsp_qnode *x = &q[n];
        int bs = x->normal[0] * s[0] + x->normal[1] * s[1] + x->normal[2] * s[2] - x->dist < 0.0f;
        int be = x->normal[0] * e[0] + x->normal[1] * e[1] + x->normal[2] * e[2] - x->dist < 0.0f;
        if (bs != be)
            break;
        n = x->child[bs];
        k++;
    }
    *whole = n < 0;
    return k;
}

/* Where bsp_trace_line starts a short sweep (trace.c,
 * bsp_trace_short_start): the grid's bsp_entry_grid_sweep_start. */
static int32_t bench_counts_sweep_start(const bsp_model *m, const bsp_hull *h, const float s[3],
                                        const float e[3])
{
    const bsp_entry_grid *g = bsp_model_entry_grid(m, h);
    return g ? bsp_entry_grid_sweep_start(g, h->root, s, e) : h->root;
}

static int32_t bench_counts_point_start(const bsp_model *m, const bsp_hull *h, const float p[3])
{
    const bsp_entry_grid *g = bsp_model_entry_grid(m, h);
    int32_t c = g ? bsp_entry_grid_cell(g, p) : -1;
    return c < 0 ? h->root : g->max_progs ? bsp_entry_grid_start(g, c, p) : g->entry[c];
}

typedef struct bench_counts_set {
    float *a, *b; /* points, or sweep starts and ends */
    int n;
} bench_counts_set;

static int bench_counts_free(const bsp_model *m, const bsp_hull *h, const float p[3])
{
    int c = bsp_point_contents(m, h, p);
    return c != BSP_CONTENTS_SOLID && c != BSP_CONTENTS_SKY;
}

static void bench_counts_free_point(const bsp_model *m, const bsp_hull *h, const float mins[3],
                                    const float maxs[3], bsp_test_rng *r, float p[3])
{
    for (int tries = 0; tries < 100000; tries++) {
        for (int a = 0; a < 3; a++)
            p[a] = (float)bsp_test_rng_uniform(r, mins[a], maxs[a]);
        if (bench_counts_free(m, h, p))
            return;
    }
}

/* kind 0: uniform points in the bounds grown by 64 (bench_query's set);
 * 1: sweeps of 1-40 units from free points; 2: between two free points
 * (bench_trace's sets), all in the point hull. */
static int bench_counts_make(const bsp_model *m, int kind, bench_counts_set *set)
{
    const bsp_hull *h = bsp_model_hull(m, 0, 0);
    float mins[3], maxs[3];
    bsp_model_submodel_bounds(m, 0, mins, maxs);
    set->n = kind == 0 ? BENCH_COUNTS_POINTS : BENCH_COUNTS_SWEEPS;
    set->a = malloc(3 * sizeof(float) * (size_t)set->n);
    set->b = malloc(3 * sizeof(float) * (size_t)set->n);
    if (!set->a || !set->b)
        return 1;
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 0xC0FFEE + (uint64_t)kind);
    for (int i = 0; i < set->n; i++) {
        float *a = set->a + 3 * i, *b = set->b + 3 * i;
        if (kind == 0) {
            for (int c = 0; c < 3; c++)
                a[c] = (float)bsp_test_rng_uniform(&r, mins[c] - 64.0, maxs[c] + 64.0);
            continue;
        }
        bench_counts_free_point(m, h, mins, maxs, &r, a);
        if (kind == 2) {
            bench_counts_free_point(m, h, mins, maxs, &r, b);
            continue;
        }
        double d[3], l;
        do {
            for (int c = 0; c < 3; c++)
                d[c] = bsp_test_rng_uniform(&r, -1, 1);
            l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        } while (l < 0.1 || l > 1);
        double len = bsp_test_rng_uniform(&r, 1, 40);
        for (int c = 0; c < 3; c++)
            b[c] = (float)(a[c] + d[c] / l * len);
    }
    return 0;
}

static void bench_counts_set_free(bench_counts_set *set)
{
    free(set->a);
    free(set->b);
}

static bsp_model *bench_counts_level(int which)
{
    size_t len;
    char *text;
    if (which == 0) {
        text = bsp_test_read_file("data/e1m1.map", &len);
    } else {
        bsp_levelgen_options o = bsp_levelgen_defaults();
        o.num_brushes = 3000;
        o.extent = 4096;
        text = bsp_levelgen(1, &o, &len);
    }
    if (!text)
        return NULL;
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    free(text);
    if (!m)
        fprintf(stderr, "bench_counts: compile failed: %s\n", err.message);
    return m;
}

static const char *const bench_counts_level_names[2] = {"e1m1", "gen3000"};
static const char *const bench_counts_kind_names[3] = {"contents", "short", "long"};

static void bench_counts_report(const bsp_model *m, const char *name)
{
    for (uint32_t k = 0; k < m->num_hulls; k++) {
        const bsp_entry_grid *g = &m->grids[k];
        long cells = (long)g->dim[0] * g->dim[1] * g->dim[2], leaves = 0, progs = 0;
        for (long c = 0; c < cells; c++) {
            leaves += g->entry[c] < 0 && g->entry[c] > BSP_ENTRY_PROG_BASE;
            progs += g->entry[c] <= BSP_ENTRY_PROG_BASE;
        }
        size_t prog_bytes = sizeof(bsp_entry_prog) + sizeof(uint64_t) + sizeof(int32_t);
        printf("counts_%s_hull%u_grid_cells=%ld cells\n", name, k, cells);
        printf("counts_%s_hull%u_grid_bytes=%ld bytes\n", name, k, cells * 4);
        printf("counts_%s_hull%u_grid_leaf_cells=%.3f fraction\n", name, k, cells ? (double)leaves / cells : 0.0);
        printf("counts_%s_hull%u_grid_program_cells=%.3f fraction\n", name, k, cells ? (double)progs / cells : 0.0);
        printf("counts_%s_hull%u_grid_programs=%u programs\n", name, k, g->num_progs);
        printf("counts_%s_hull%u_grid_sweep_leaves=%d flag\n", name, k, (int)g->sweep_leaves);
        printf("counts_%s_hull%u_grid_program_bytes=%zu bytes used of %zu\n", name, k, g->num_progs * prog_bytes,
               (size_t)g->max_progs * prog_bytes);
    }
    const bsp_hull *h = bsp_model_hull(m, 0, 0);
    for (int kind = 0; kind < 3; kind++) {
        bench_counts_set set;
        if (bench_counts_make(m, kind, &set)) {
            bench_counts_set_free(&set);
            return;
        }
        double root = 0, grid = 0, below = 0, lane = 0, whole = 0, answered = 0;
        for (int i = 0; i < set.n; i++) {
            const float *a = set.a + 3 * i, *b = set.b + 3 * i;
            int32_t start = kind == 0 ? bench_counts_point_start(m, h, a)
                                      : kind == 1 ? bench_counts_sweep_start(m, h, a, b) : h->root;
            below += start != h->root;
            answered += kind > 0 && start < 0;
            if (kind == 0) {
                root += bench_counts_point_nodes(m->qnodes, h->root, a);
                grid += bench_counts_point_nodes(m->qnodes, start, a);
            } else {
                root += (double)bench_counts_sweep_nodes(m, h->root, a, b);
                grid += (double)bench_counts_sweep_nodes(m, start, a, b);
                int in_leaf;
                lane += bench_counts_lane_nodes(m->qnodes, h->root, a, b, &in_leaf);
                whole += in_leaf;
            }
        }
        const char *kn = bench_counts_kind_names[kind];
        printf("counts_%s_point_%s_nodes_from_root=%.2f nodes/query\n", name, kn, root / set.n);
        printf("counts_%s_point_%s_nodes=%.2f nodes/query\n", name, kn, grid / set.n);
        printf("counts_%s_point_%s_started_below_root=%.3f fraction\n", name, kn, below / set.n);
        if (kind > 0) {
            printf("counts_%s_point_%s_nodes_before_split=%.2f nodes/query\n", name, kn, lane / set.n);
            printf("counts_%s_point_%s_in_one_leaf=%.3f fraction\n", name, kn, whole / set.n);
            printf("counts_%s_point_%s_answered_by_grid=%.3f fraction\n", name, kn, answered / set.n);
        }
        bench_counts_set_free(&set);
    }
}

/* The function callgrind collects: one pass over the set. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static double bench_counts_loop(const bsp_model *m, int kind, const bench_counts_set *set)
{
    const bsp_hull *h = bsp_model_hull(m, 0, 0);
    double sum = 0;
    for (int i = 0; i < set->n; i++) {
        if (kind == 0)
            sum += bsp_point_contents(m, h, set->a + 3 * i);
        else
            sum += bsp_trace_line(m, h, set->a + 3 * i, set->b + 3 * i).fraction;
    }
    return sum;
}

static int bench_counts_run_loop(const char *kind_name, const char *path, int grid)
{
    int kind = -1;
    for (int k = 0; k < 3; k++)
        if (strcmp(kind_name, bench_counts_kind_names[k]) == 0)
            kind = k;
    bsp_error err;
    bsp_model *m = bsp_model_load(path, &err);
    if (kind < 0 || !m) {
        fprintf(stderr, "bench_counts: %s\n", m ? "kind is contents, short or long" : err.message);
        bsp_model_free(m);
        return 1;
    }
    bench_counts_set set;
    int status = bench_counts_make(m, kind, &set);
    if (status == 0) {
        bsp_model bare = *m;
        bare.grids = NULL;
        bench_counts_sink = bench_counts_loop(grid ? m : &bare, kind, &set);
        printf("queries=%d\n", set.n);
    }
    bench_counts_set_free(&set);
    bsp_model_free(m);
    return status;
}

/* ---- the two splitters ------------------------------------------------------------ */

/* Nodes, deepest leaf and mean depth of the leaf slots of each hull
 * (nodes are in preorder, so a parent's depth is known before its
 * children's). */
static int bench_counts_tree_stats(const bsp_model *m, const char *name)
{
    uint32_t *depth = malloc(sizeof *depth * (m->num_nodes ? m->num_nodes : 1));
    if (!depth)
        return 1;
    long total = 0;
    for (uint32_t k = 0; k < m->num_hulls; k++) {
        const bsp_hull *h = bsp_model_hull(m, 0, (int)k);
        long nodes = 0, leaves = 0;
        double sum = 0;
        uint32_t deepest = 0;
        if (h->root >= 0) {
            int32_t end = h->root + 1;
            depth[h->root] = 1;
            for (int32_t i = h->root; i < end; i++) {
                nodes++;
                for (int c = 0; c < 2; c++) {
                    int32_t v = m->nodes[i].child[c];
                    if (v >= 0) {
                        depth[v] = depth[i] + 1;
                        end = v + 1 > end ? v + 1 : end;
                    } else {
                        leaves++;
                        sum += depth[i];
                        deepest = depth[i] > deepest ? depth[i] : deepest;
                    }
                }
            }
        }
        total += nodes;
        printf("counts_split_%s_hull%u_nodes=%ld nodes\n", name, k, nodes);
        printf("counts_split_%s_hull%u_depth=%u nodes\n", name, k, deepest);
        printf("counts_split_%s_hull%u_mean_leaf_depth=%.2f nodes\n", name, k, leaves ? sum / (double)leaves : 0.0);
    }
    printf("counts_split_%s_nodes=%ld nodes\n", name, total);
    free(depth);
    return 0;
}

static double bench_counts_wall(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The levels of bench_trace.c and rival.cpp (same generators, seeds and
 * options), each compiled with both splitters. */
static int bench_counts_splitters(void)
{
    static const char *const levels[3] = {"e1m1", "gen3000", "terrain"};
    static const char *const splitters[2] = {"sah", "balance"};
    for (int l = 0; l < 3; l++) {
        size_t len = 0;
        char *text;
        if (l == 0) {
            text = bsp_test_read_file("data/e1m1.map", &len);
        } else if (l == 1) {
            bsp_levelgen_options o = bsp_levelgen_defaults();
            o.num_brushes = 3000;
            o.extent = 4096;
            o.num_entities = 0;
            text = bsp_levelgen(2024, &o, &len);
        } else {
            bsp_terrain_options to = bsp_terrain_defaults();
            to.cells = 32;
            to.num_walls = 12;
            to.num_wedges = 8;
            text = bsp_levelgen_terrain(4646, &to, &len);
        }
        if (!text)
            return 1;
        for (int s = 0; s < 2; s++) {
            bsp_compile_options o = bsp_default_compile_options();
            o.splitter = s == 0 ? BSP_SPLITTER_SAH : BSP_SPLITTER_BALANCE;
            o.store_faces = 0;
            bsp_error err;
            double t0 = bench_counts_wall();
            bsp_model *m = bsp_compile_map(text, len, &o, &err);
            double t1 = bench_counts_wall();
            if (!m) {
                fprintf(stderr, "bench_counts: %s: %s\n", levels[l], err.message);
                free(text);
                return 1;
            }
            char name[64];
            snprintf(name, sizeof name, "%s_%s", levels[l], splitters[s]);
            printf("counts_split_%s_compile=%.3f s\n", name, t1 - t0);
            int status = bench_counts_tree_stats(m, name);
            if (status == 0) {
                char full[80];
                snprintf(full, sizeof full, "split_%s", name);
                bench_counts_report(m, full);
            }
            bsp_model_free(m);
            if (status) {
                free(text);
                return 1;
            }
        }
        free(text);
    }
    return 0;
}

/* The world frames callgrind collects: the scene moved, then one frame. */
#define BENCH_COUNTS_WORLD_OBJECTS 10000
#define BENCH_COUNTS_WORLD_FRAMES 5

typedef struct bench_counts_world {
    bsp_world *w;
    bsp_scene_obj *o;
    uint32_t *ids;
    float *xyz, *radii, lo[3], hi[3];
    bsp_world_pair *pairs;
    size_t n, cap;
} bench_counts_world;

static size_t bench_counts_world_frame(bench_counts_world *k)
{
    bsp_scene_step(k->o, k->n, k->lo, k->hi);
    for (size_t i = 0; i < k->n; i++) {
        memcpy(&k->xyz[3 * i], k->o[i].c, sizeof k->o[i].c);
        k->radii[i] = k->o[i].r;
    }
    bsp_world_begin_frame(k->w);
    bsp_world_insert_many(k->w, k->ids, k->xyz, k->radii, k->n, NULL);
    return bsp_world_pairs(k->w, k->pairs, k->cap).total;
}

#if defined(__GNUC__)
__attribute__((noinline))
#endif
static size_t bench_counts_world_frames(bench_counts_world *k, int frames)
{
    size_t pairs = 0;
    for (int f = 0; f < frames; f++)
        pairs += bench_counts_world_frame(k);
    return pairs;
}

static int bench_counts_run_world(const char *path)
{
    bsp_error err;
    bsp_model *m = bsp_model_load(path, &err);
    bench_counts_world k;
    memset(&k, 0, sizeof k);
    k.w = m ? bsp_world_create(m, bsp_model_hull(m, 0, 0), &err) : NULL;
    if (!k.w) {
        fprintf(stderr, "bench_counts: %s\n", err.message);
        bsp_model_free(m);
        return 1;
    }
    k.n = BENCH_COUNTS_WORLD_OBJECTS;
    k.cap = 8 * k.n;
    bsp_model_submodel_bounds(m, 0, k.lo, k.hi);
    k.o = malloc(k.n * sizeof *k.o);
    k.ids = malloc(k.n * sizeof *k.ids);
    k.xyz = malloc(3 * k.n * sizeof *k.xyz);
    k.radii = malloc(k.n * sizeof *k.radii);
    k.pairs = malloc(k.cap * sizeof *k.pairs);
    int status = 1;
    if (k.o && k.ids && k.xyz && k.radii && k.pairs) {
        /* the rival bench's scene and seed */
        bsp_scene_make(k.o, k.n, k.lo, k.hi, m, 1234 + k.n);
        for (size_t i = 0; i < k.n; i++)
            k.ids[i] = (uint32_t)i;
        bench_counts_world_frame(&k);
        bench_counts_world_frame(&k);
        size_t pairs = bench_counts_world_frames(&k, BENCH_COUNTS_WORLD_FRAMES);
        bsp_world_info info = bsp_world_get_info(k.w);
        printf("frames=%d\n", BENCH_COUNTS_WORLD_FRAMES);
        printf("pairs=%.1f\n", (double)pairs / BENCH_COUNTS_WORLD_FRAMES);
        printf("refs_per_object=%.3f\n", (double)info.num_references / (double)k.n);
        status = 0;
    }
    free(k.o);
    free(k.ids);
    free(k.xyz);
    free(k.radii);
    free(k.pairs);
    bsp_world_free(k.w);
    bsp_model_free(m);
    return status;
}

/* The rival bench's terrain (rival.cpp), saved for the world's counts. */
static bsp_model *bench_counts_terrain(void)
{
    size_t len;
    bsp_terrain_options to = bsp_terrain_defaults();
    to.cells = 32;
    to.num_walls = 12;
    to.num_wedges = 8;
    char *text = bsp_levelgen_terrain(4646, &to, &len);
    bsp_error err;
    bsp_model *m = text ? bsp_compile_map(text, len, NULL, &err) : NULL;
    free(text);
    return m;
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "--world") == 0)
        return bench_counts_run_world(argv[2]);
    if (argc == 5 && strcmp(argv[1], "--loop") == 0)
        return bench_counts_run_loop(argv[2], argv[3], atoi(argv[4]));
    if (argc == 2 && strcmp(argv[1], "--splitters") == 0)
        return bench_counts_splitters();
    int save = argc == 3 && strcmp(argv[1], "--save") == 0;
    if (argc != 1 && !save) {
        fprintf(stderr, "usage: bench_counts [--splitters | --save DIR | --loop contents|short|long FILE 0|1 | --world FILE]\n");
        return 2;
    }
    for (int l = 0; l < 2; l++) {
        bsp_model *m = bench_counts_level(l);
        if (!m)
            return 1;
        int status = 0;
        if (save) {
            char path[4096];
            snprintf(path, sizeof path, "%s/%s.bsph", argv[2], bench_counts_level_names[l]);
            bsp_error err;
            status = bsp_model_save(m, path, &err);
            if (status != BSP_OK)
                fprintf(stderr, "bench_counts: %s: %s\n", path, err.message);
        } else {
            bench_counts_report(m, bench_counts_level_names[l]);
        }
        bsp_model_free(m);
        if (status != BSP_OK)
            return 1;
    }
    if (save) {
        bsp_model *m = bench_counts_terrain();
        char path[4096];
        snprintf(path, sizeof path, "%s/terrain.bsph", argv[2]);
        bsp_error err;
        int status = m ? bsp_model_save(m, path, &err) : BSP_ERR_ARGUMENT;
        if (status != BSP_OK)
            fprintf(stderr, "bench_counts: %s: %s\n", path, m ? err.message : "terrain not compiled");
        bsp_model_free(m);
        return status == BSP_OK ? 0 : 1;
    }
    return bench_counts_splitters();
}
