/* Sweeps, bisection and moves per second per core (one thread) on E1M1 and
 * on a generated level of a few thousand brushes, beside a recursive sweep
 * as the BSP FAQ's section 1.27 writes it and brute force over the
 * brushes; the batch bsp_trace_line_many beside single calls. Quake's own
 * hull check (SV_RecursiveHullCheck on qbsp's hulls) is in the rival bench
 * (rival.cpp, quake_hull.c). Prints name=value
 * lines. BSP_BENCH_SCALE (default 1) scales the work. */
#include "brute.h"
#include "brute_sweep.h"
#include "bsphull_compile.h"
#include "levelgen.h"
#include "model.h"
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Per core: the thread's own CPU time, so that time slices given to other
 * processes on this shared machine do not count. */
static double bsp_bench_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double bsp_bench_wall(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double bsp_bench_scale(void)
{
    const char *s = getenv("BSP_BENCH_SCALE");
    double v = s ? atof(s) : 1.0;
    return v > 0 ? v : 1.0;
}

/* Keeps results alive so the compiler cannot drop the work. */
static volatile double bsp_bench_sink;

/* ---- the FAQ's recursive sweep (1.27, Arvo's second version) ----------------
 * The same front-to-back partition of the segment as src/runtime/trace.c, written
 * as the FAQ writes it: recursion instead of the explicit stack. */

typedef struct bsp_bench_rec {
    const bsp_model *m;
    const float *s, *e;
    int state; /* as the library's walk: 0 first leaf, 1 starting solid, 2 free */
    float hit; /* fraction of the first entry, 1 if none */
    int32_t enter;
} bsp_bench_rec;

/* Returns 1 once the hit is found, so that the callers unwind. */
static int bsp_bench_rec_walk(bsp_bench_rec *r, int32_t node, float t0, float t1, int32_t enter)
{
    if (node < 0) {
        int solid = node == BSP_CONTENTS_SOLID || node == BSP_CONTENTS_SKY;
        if (solid) {
            if (r->state == 2) {
                r->hit = t0;
                r->enter = enter;
                return 1;
            }
            if (r->state == 0)
                r->state = 1;
        } else {
            r->state = 2;
        }
        return 0;
    }
    const bsp_node *nd = &r->m->nodes[node];
    const bsp_plane *pl = &r->m->planes[nd->plane];
    unsigned type = r->m->plane_types[nd->plane];
    const float *s = r->s, *e = r->e;
    float ds, de;
    if (type < 3) {
        ds = s[type] - pl->dist;
        de = e[type] - pl->dist;
    } else {
        ds = pl->normal[0] * s[0] + pl->normal[1] * s[1] + pl->normal[2] * s[2] - pl->dist;
        de = pl->normal[0] * e[0] + pl->normal[1] * e[1] + pl->normal[2] * e[2] - pl->dist;
    }
    if (ds >= 0 && de >= 0)
        return bsp_bench_rec_walk(r, nd->child[0], t0, t1, enter);
    if (ds < 0 && de < 0)
        return bsp_bench_rec_walk(r, nd->child[1], t0, t1, enter);
    int side = ds < 0;
    float tc = ds / (ds - de);
    if (tc >= t1 && t1 < 1)
        return bsp_bench_rec_walk(r, nd->child[side], t0, t1, enter);
    if (tc <= t0 && t0 > 0)
        return bsp_bench_rec_walk(r, nd->child[side ^ 1], t0, t1, enter);
    if (bsp_bench_rec_walk(r, nd->child[side], t0, tc, enter))
        return 1;
    return bsp_bench_rec_walk(r, nd->child[side ^ 1], tc, t1, nd->plane * 2 + side);
}

/* The end of a hit placed as the library places it (crossing recomputed in
 * double, backed off by the skin, checked with bsp_point_contents and pulled
 * back if needed), so that iterative and recursive sweeps compare by their
 * walks alone. Returns the fraction. */
static float bsp_bench_place(const bsp_model *m, const bsp_hull *h, const float s[3],
                             const float e[3], int32_t enter, float t_hit)
{
    const bsp_plane *hp = &m->planes[enter >> 1];
    double sg = (enter & 1) ? -1.0 : 1.0;
    double ds = sg * ((double)hp->normal[0] * s[0] + (double)hp->normal[1] * s[1] +
                      (double)hp->normal[2] * s[2] - hp->dist);
    double de = sg * ((double)hp->normal[0] * e[0] + (double)hp->normal[1] * e[1] +
                      (double)hp->normal[2] * e[2] - hp->dist);
    double rate = ds - de, t = t_hit;
    if (rate > 0 && ds / rate >= 0 && ds / rate <= 1)
        t = ds / rate;
    double t_end = rate > 0 ? t - BSP_SKIN / rate : 0;
    if (!(t_end > 0))
        t_end = 0;
    for (int k = 0; k < 10; k++) {
        float p[3];
        for (int a = 0; a < 3; a++)
            p[a] = (float)(s[a] + t_end * ((double)e[a] - s[a]));
        int c = bsp_point_contents(m, h, p);
        if (c != BSP_CONTENTS_SOLID && c != BSP_CONTENTS_SKY)
            break;
        t_end *= 0.5;
    }
    return (float)t_end;
}

static float bsp_bench_trace_faq(const bsp_model *m, const bsp_hull *h, const float s[3],
                                 const float e[3])
{
    bsp_bench_rec r = {m, s, e, 0, 1.0f, -1};
    if (bsp_bench_rec_walk(&r, h->root, 0.0f, 1.0f, -1))
        return bsp_bench_place(m, h, s, e, r.enter, r.hit);
    return r.state == 1 ? 0.0f : 1.0f;
}

/* ---- levels and queries ----------------------------------------------------- */

typedef struct bsp_bench_level {
    const char *name;
    bsp_model *m;
    bsp_model bare; /* *m without entry grids (BSP_BENCH_ROOT) */
    bsp_model one_cell; /* *m with grids that answer only ends in one cell (BSP_BENCH_ONE_CELL) */
    bsp_entry_grid *one_cell_grids;
    bsp_sweep_set point_brushes, box_brushes; /* brute force: point hull, player hull */
    float mins[3], maxs[3];
} bsp_bench_level;

static const float bsp_bench_player_mins[3] = {-16, -16, -24}, bsp_bench_player_maxs[3] = {16, 16, 32};

static int bsp_bench_level_load(bsp_bench_level *lv, const char *name, char *text, size_t len)
{
    memset(lv, 0, sizeof *lv);
    lv->name = name;
    bsp_error err;
    bsp_compile_options opt = bsp_default_compile_options();
    opt.splitter = bsp_bench_splitter();
    double t0 = bsp_bench_wall();
    lv->m = bsp_compile_map(text, len, &opt, &err);
    double t1 = bsp_bench_wall();
    if (!lv->m) {
        fprintf(stderr, "%s: compile failed: %s\n", name, err.message);
        return -1;
    }
    lv->bare = *lv->m;
    lv->bare.grids = NULL;
    lv->one_cell = *lv->m;
    if (lv->m->grids) {
        lv->one_cell_grids = malloc(lv->m->num_hulls * sizeof *lv->one_cell_grids);
        if (!lv->one_cell_grids)
            return -1;
        memcpy(lv->one_cell_grids, lv->m->grids, lv->m->num_hulls * sizeof *lv->one_cell_grids);
        for (uint32_t k = 0; k < lv->m->num_hulls; k++)
            lv->one_cell_grids[k].sweep_boxes = NULL;
        lv->one_cell.grids = lv->one_cell_grids;
    }
    printf("splitter_%s=%s\n", name, bsp_bench_splitter_name());
    printf("compile_%s=%.3f s\n", name, t1 - t0);
    bsp_sweep_set_init(&lv->point_brushes);
    bsp_sweep_set_init(&lv->box_brushes);
    bsp_brute *brute = bsp_brute_create(text, len);
    if (brute) {
        bsp_sweep_set_from_brute(brute, 0, &lv->point_brushes);
        bsp_sweep_set_expand_brute(brute, 0, bsp_bench_player_mins, bsp_bench_player_maxs,
                                   &lv->box_brushes);
        bsp_brute_free(brute);
    }
    bsp_model_submodel_bounds(lv->m, 0, lv->mins, lv->maxs);
    for (int h = 0; h < 2; h++) {
        const bsp_hull *hu = bsp_model_hull(lv->m, 0, h);
        printf("hull_depth_%s_%s=%u nodes\n", name, h ? "player" : "point", hu->depth);
    }
    printf("brushes_%s=%d\n", name, lv->point_brushes.num_brushes);
    return 0;
}

static void bsp_bench_level_free(bsp_bench_level *lv)
{
    bsp_model_free(lv->m);
    free(lv->one_cell_grids);
    bsp_sweep_set_free(&lv->point_brushes);
    bsp_sweep_set_free(&lv->box_brushes);
}

static int bsp_bench_free_at(const bsp_model *m, const bsp_hull *h, const float p[3])
{
    int c = bsp_point_contents(m, h, p);
    return c != BSP_CONTENTS_SOLID && c != BSP_CONTENTS_SKY;
}

/* A random point free in hull h (and in the point hull), inside the level. */
static void bsp_bench_free_point(const bsp_bench_level *lv, const bsp_hull *h, bsp_test_rng *r, float p[3])
{
    const bsp_hull *h0 = bsp_model_hull(lv->m, 0, 0);
    for (int tries = 0; tries < 100000; tries++) {
        for (int a = 0; a < 3; a++)
            p[a] = (float)bsp_test_rng_uniform(r, lv->mins[a], lv->maxs[a]);
        if (bsp_bench_free_at(lv->m, h, p) && bsp_bench_free_at(lv->m, h0, p))
            return;
    }
}

typedef struct bsp_bench_segs {
    float (*a)[3], (*b)[3];
    int n;
} bsp_bench_segs;

/* Short: 1-40 units in a random direction; long: between two free points. */
static void bsp_bench_make_segs(const bsp_bench_level *lv, const bsp_hull *h, int longs, int n,
                            uint64_t seed, bsp_bench_segs *out)
{
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    out->a = malloc((size_t)n * sizeof *out->a);
    out->b = malloc((size_t)n * sizeof *out->b);
    out->n = n;
    for (int i = 0; i < n; i++) {
        bsp_bench_free_point(lv, h, &r, out->a[i]);
        if (longs) {
            bsp_bench_free_point(lv, h, &r, out->b[i]);
        } else {
            double d[3], l;
            do {
                for (int k = 0; k < 3; k++)
                    d[k] = bsp_test_rng_uniform(&r, -1, 1);
                l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            } while (l < 0.1 || l > 1);
            double len = bsp_test_rng_uniform(&r, 1, 40);
            for (int k = 0; k < 3; k++)
                out->b[i][k] = (float)(out->a[i][k] + d[k] / l * len);
        }
    }
}

static void bsp_bench_segs_free(bsp_bench_segs *s)
{
    free(s->a);
    free(s->b);
}

/* BSP_BENCH_ROOT: bsp_trace_line on a copy of the model without entry
 * grids, so every sweep starts at the root, as before short sweeps started
 * at the grid; BSP_BENCH_ONE_CELL: with grids that answer only sweeps whose
 * ends lie in one cell (no sweep_boxes), as before ends in neighbouring
 * cells were answered: they take turns in one process on the same
 * segments. */
enum { BSP_BENCH_ITER, BSP_BENCH_ROOT, BSP_BENCH_ONE_CELL, BSP_BENCH_FAQ, BSP_BENCH_BRUTE, BSP_BENCH_KINDS };

/* One pass of one kind of sweep over segments [i0, i1). */
static double bsp_bench_pass(const bsp_bench_level *lv, const bsp_hull *h,
                             const bsp_sweep_set *brushes, const bsp_bench_segs *sg, int kind,
                             int i0, int i1)
{
    double sum = 0;
    for (int i = i0; i < i1; i++) {
        switch (kind) {
        case BSP_BENCH_ITER:
            sum += bsp_trace_line(lv->m, h, sg->a[i], sg->b[i]).fraction;
            break;
        case BSP_BENCH_ROOT:
            sum += bsp_trace_line(&lv->bare, h, sg->a[i], sg->b[i]).fraction;
            break;
        case BSP_BENCH_ONE_CELL:
            sum += bsp_trace_line(&lv->one_cell, h, sg->a[i], sg->b[i]).fraction;
            break;
        case BSP_BENCH_FAQ:
            sum += bsp_bench_trace_faq(lv->m, h, sg->a[i], sg->b[i]);
            break;
        default: {
            double a[3] = {sg->a[i][0], sg->a[i][1], sg->a[i][2]};
            double b[3] = {sg->b[i][0], sg->b[i][1], sg->b[i][2]};
            sum += bsp_sweep_segment(brushes, a, b, BSP_BLOCK_DEFAULT, 0).t;
        }
        }
    }
    return sum;
}

/* Sweeps per second of each kind, the kinds taking turns over blocks of the
 * segments so that they see the same machine; brute force on a prefix. */
static void bsp_bench_run(const bsp_bench_level *lv, const bsp_hull *h,
                          const bsp_sweep_set *brushes, const bsp_bench_segs *sg,
                          double min_time, double rate[BSP_BENCH_KINDS])
{
    double spent[BSP_BENCH_KINDS] = {0}, count[BSP_BENCH_KINDS] = {0}, sum = 0;
    const int block = 1000;
    int brute_n = sg->n < 1000 ? sg->n : 1000;
    do {
        for (int i0 = 0; i0 < sg->n; i0 += block) {
            int i1 = i0 + block < sg->n ? i0 + block : sg->n;
            for (int j = 0; j < BSP_BENCH_BRUTE; j++) {
                /* the first three take turns at running first: the kind
                 * that runs right after the others' blocks finds colder
                 * caches (7% on E1M1's long sweeps) */
                int k = j < 3 ? (j + i0 / block) % 3 : j;
                double t0 = bsp_bench_now();
                sum += bsp_bench_pass(lv, h, brushes, sg, k, i0, i1);
                spent[k] += bsp_bench_now() - t0;
                count[k] += i1 - i0;
            }
        }
        double t0 = bsp_bench_now();
        sum += bsp_bench_pass(lv, h, brushes, sg, BSP_BENCH_BRUTE, 0, brute_n);
        spent[BSP_BENCH_BRUTE] += bsp_bench_now() - t0;
        count[BSP_BENCH_BRUTE] += brute_n;
    } while (spent[BSP_BENCH_ITER] < min_time);
    bsp_bench_sink += sum;
    for (int k = 0; k < BSP_BENCH_KINDS; k++)
        rate[k] = count[k] / spent[k];
}

static void bsp_bench_sweeps(const bsp_bench_level *lv, double scale)
{
    static const char *hull_names[2] = {"point", "player"};
    static const char *len_names[2] = {"short", "long"};
    for (int hi = 0; hi < 2; hi++) {
        const bsp_hull *h = bsp_model_hull(lv->m, 0, hi);
        const bsp_sweep_set *brushes = hi ? &lv->box_brushes : &lv->point_brushes;
        for (int li = 0; li < 2; li++) {
            bsp_bench_segs sg;
            bsp_bench_make_segs(lv, h, li, 20000, 1000 + (uint64_t)(2 * hi + li), &sg);
            double rate[BSP_BENCH_KINDS];
            bsp_bench_run(lv, h, brushes, &sg, 0.2 * scale, rate);
            double it = rate[BSP_BENCH_ITER], faq = rate[BSP_BENCH_FAQ];
            double br = rate[BSP_BENCH_BRUTE], root = rate[BSP_BENCH_ROOT], one = rate[BSP_BENCH_ONE_CELL];
            printf("trace_%s_%s_%s=%.2f Mtraces/s\n", len_names[li], hull_names[hi], lv->name, it / 1e6);
            printf("trace_from_root_%s_%s_%s=%.2f Mtraces/s\n", len_names[li], hull_names[hi], lv->name,
                   root / 1e6);
            printf("trace_grid_over_root_%s_%s_%s=%.2f x\n", len_names[li], hull_names[hi], lv->name,
                   it / root);
            printf("trace_one_cell_%s_%s_%s=%.2f Mtraces/s\n", len_names[li], hull_names[hi], lv->name, one / 1e6);
            printf("trace_grid_over_one_cell_%s_%s_%s=%.2f x\n", len_names[li], hull_names[hi], lv->name,
                   it / one);
            printf("trace_recursive_faq_%s_%s_%s=%.2f Mtraces/s\n", len_names[li], hull_names[hi],
                   lv->name, faq / 1e6);
            printf("trace_brute_%s_%s_%s=%.4f Mtraces/s\n", len_names[li], hull_names[hi],
                   lv->name, br / 1e6);
            printf("trace_iterative_over_recursive_%s_%s_%s=%.2f x\n", len_names[li],
                   hull_names[hi], lv->name, it / faq);
            /* the same segments through bsp_trace_line_many, blocks of 1000
             * taking turns with single calls */
            double spent_one = 0, spent_many = 0, sum = 0;
            long batched = 0;
            static bsp_trace out[1000];
            do {
                for (int i0 = 0; i0 + 1000 <= sg.n; i0 += 1000) {
                    double t0 = bsp_bench_now();
                    for (int i = i0; i < i0 + 1000; i++)
                        sum += bsp_trace_line(lv->m, h, sg.a[i], sg.b[i]).fraction;
                    double t1 = bsp_bench_now();
                    bsp_trace_line_many(lv->m, h, sg.a[i0], sg.b[i0], 1000, out);
                    spent_many += bsp_bench_now() - t1;
                    spent_one += t1 - t0;
                    sum += out[999].fraction;
                    batched += 1000;
                }
            } while (spent_many < 0.1 * scale);
            bsp_bench_sink += sum;
            printf("trace_many_%s_%s_%s=%.2f Mtraces/s\n", len_names[li], hull_names[hi], lv->name,
                   (double)batched / spent_many / 1e6);
            printf("trace_many_over_single_%s_%s_%s=%.2f x\n", len_names[li], hull_names[hi], lv->name,
                   spent_one / spent_many);
            /* the hit rate, to read the numbers by */
            int hits = 0;
            for (int i = 0; i < sg.n; i++)
                hits += bsp_trace_line(lv->m, h, sg.a[i], sg.b[i]).fraction < 1.0f;
            printf("trace_hit_rate_%s_%s_%s=%.3f\n", len_names[li], hull_names[hi], lv->name,
                   (double)hits / sg.n);
            bsp_bench_segs_free(&sg);
        }
    }
}

/* Bisection per second and how often it misses: no hit where the exact
 * sweep hits ("miss": the end is free, a wall crossed whole), or a boundary
 * more than a unit past the exact sweep's first contact ("late": a wall
 * between probes skipped). Short segments are Euler steps, which end inside
 * the walls they hit unless the walls are thin; long ones mostly cross. */
static void bsp_bench_bisect(const bsp_bench_level *lv, double scale)
{
    const bsp_hull *h = bsp_model_hull(lv->m, 0, 0);
    static const char *len_names[2] = {"short", "long"};
    for (int li = 0; li < 2; li++) {
        bsp_bench_segs sg;
        bsp_bench_make_segs(lv, h, li, 20000, 77 + (uint64_t)li, &sg);
        static const int depths[3] = {4, 8, 16};
        for (int di = 0; di < 3; di++) {
            int d = depths[di];
            /* bisection and the exact sweep take turns over blocks */
            double spent_b = 0, spent_t = 0, sum = 0;
            long count = 0;
            do {
                for (int i0 = 0; i0 < sg.n; i0 += 1000) {
                    int i1 = i0 + 1000 < sg.n ? i0 + 1000 : sg.n;
                    double t0 = bsp_bench_now();
                    for (int i = i0; i < i1; i++)
                        sum += bsp_bisect(lv->m, h, sg.a[i], sg.b[i], d).fraction;
                    double t1 = bsp_bench_now();
                    for (int i = i0; i < i1; i++)
                        sum += bsp_trace_line(lv->m, h, sg.a[i], sg.b[i]).fraction;
                    spent_b += t1 - t0;
                    spent_t += bsp_bench_now() - t1;
                    count += i1 - i0;
                }
            } while (spent_b < 0.1 * scale);
            bsp_bench_sink += sum;
            int hits = 0, miss = 0, late = 0;
            for (int i = 0; i < sg.n; i++) {
                bsp_trace tr = bsp_trace_line(lv->m, h, sg.a[i], sg.b[i]);
                bsp_bisect_result b = bsp_bisect(lv->m, h, sg.a[i], sg.b[i], d);
                if (!(tr.fraction < 1.0f))
                    continue;
                hits++;
                double dx = sg.b[i][0] - sg.a[i][0], dy = sg.b[i][1] - sg.a[i][1];
                double dz = sg.b[i][2] - sg.a[i][2];
                double len = sqrt(dx * dx + dy * dy + dz * dz);
                if (!b.hit)
                    miss++;
                else if ((b.fraction - tr.fraction) * len > 1.0)
                    late++;
            }
            printf("bisect_depth%d_%s_point_%s=%.2f Mbisections/s\n", d, len_names[li], lv->name,
                   (double)count / spent_b / 1e6);
            printf("bisect_depth%d_%s_point_exact_sweep_%s=%.2f Mtraces/s\n", d, len_names[li],
                   lv->name, (double)count / spent_t / 1e6);
            printf("bisect_depth%d_%s_point_miss_rate_%s=%.3f\n", d, len_names[li], lv->name,
                   hits ? (double)miss / hits : 0);
            printf("bisect_depth%d_%s_point_late_rate_%s=%.3f\n", d, len_names[li], lv->name,
                   hits ? (double)late / hits : 0);
        }
        bsp_bench_segs_free(&sg);
    }
}

/* Moves per second: walkers under gravity with random kicks (player hull). */
static void bsp_bench_moves(const bsp_bench_level *lv, double scale)
{
    const bsp_hull *h = bsp_model_hull(lv->m, 0, 1);
    enum { W = 256 };
    float p[W][3], v[W][3];
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 5);
    for (int w = 0; w < W; w++) {
        bsp_bench_free_point(lv, h, &r, p[w]);
        memset(v[w], 0, sizeof v[w]);
    }
    const float dt = 1.0f / 60;
    long count = 0;
    double t0 = bsp_bench_now(), t;
    do {
        for (int w = 0; w < W; w++) {
            if (bsp_test_rng_int(&r, 0, 31) == 0)
                for (int a = 0; a < 2; a++)
                    v[w][a] = (float)bsp_test_rng_uniform(&r, -320, 320);
            if (bsp_test_rng_int(&r, 0, 63) == 0)
                v[w][2] = 270;
            v[w][2] -= 800 * dt;
            bsp_move_result res = bsp_move(lv->m, h, p[w], v[w], dt, NULL);
            memcpy(p[w], res.end, sizeof p[w]);
            memcpy(v[w], res.velocity, sizeof v[w]);
        }
        count += W;
        t = bsp_bench_now() - t0;
    } while (t < 0.3 * scale);
    printf("move_player_%s=%.2f Mmoves/s\n", lv->name, (double)count / t / 1e6);
}

/* BSP_BENCH_LEVELS: "e1m1", "gen" or both (default). */
static int bsp_bench_want(const char *name)
{
    const char *s = getenv("BSP_BENCH_LEVELS");
    return !s || strstr(s, name) != NULL;
}

int main(void)
{
    double scale = bsp_bench_scale();
    size_t len = 0;
    char *text = bsp_bench_want("e1m1") ? bsp_test_read_file("data/e1m1.map", &len) : NULL;
    bsp_bench_level lv;
    if (text && bsp_bench_level_load(&lv, "e1m1", text, len) == 0) {
        bsp_bench_sweeps(&lv, scale);
        bsp_bench_bisect(&lv, scale);
        bsp_bench_moves(&lv, scale);
        bsp_bench_level_free(&lv);
    } else if (bsp_bench_want("e1m1")) {
        fprintf(stderr, "bench_trace: data/e1m1.map missing or not compiled\n");
    }
    free(text);

    bsp_levelgen_options o = bsp_levelgen_defaults();
    o.num_brushes = 3000;
    o.extent = 4096;
    o.num_entities = 0;
    text = bsp_bench_want("gen") ? bsp_levelgen(2024, &o, &len) : NULL;
    if (text && bsp_bench_level_load(&lv, "gen3000", text, len) == 0) {
        bsp_bench_sweeps(&lv, scale);
        bsp_bench_bisect(&lv, scale);
        bsp_bench_moves(&lv, scale);
        bsp_bench_level_free(&lv);
    }
    free(text);
    return 0;
}
