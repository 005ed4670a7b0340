/* Dynamic world per-frame cost: insert N objects and find all pairs, beside
 * O(n^2) brute force and a uniform grid (spheregrid.h); what the straddle references cost;
 * sphere queries, traces and draw order. Prints name=value unit lines.
 * Times are the thread's CPU time (the machine is shared, so wall time
 * mostly measures the neighbours); per-frame figures are medians. */
#include "bsphull.h"
#include "bsphull_compile.h"
#include "spheregrid.h"
#include "synthtree.h"
#include "testutil.h"
#include "world.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double bench_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static int bench_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double bench_median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, bench_cmp_double);
    return v[n / 2];
}

typedef bsp_scene_obj bench_obj;

/* A level for the bench: a model, the world's hull, and the box objects
 * move in. */
typedef struct bench_level {
    const char *name;
    const bsp_model *m;
    float lo[3], hi[3];
} bench_level;

/* Brute force over all rows, or over every step-th row scaled up. */
static size_t bench_brute_pairs(const bench_obj *o, size_t n, size_t step)
{
    size_t pairs = 0;
    for (size_t i = 0; i < n; i += step)
        for (size_t j = i + 1; j < n; j++)
            pairs += (size_t)bsp_world_spheres_overlap(o[i].c, o[i].r, o[j].c, o[j].r);
    return pairs;
}

/* Traces per second of q random segments up to 256 units long, sphere
 * radius 8; *hits counts those that hit anything. */
static double bench_traces(const bsp_world *w, const bench_level *lv, bsp_test_rng *rng, int q,
                           size_t *hits)
{
    double t0 = bench_now();
    for (int i = 0; i < q; i++) {
        float s[3], e[3];
        for (int k = 0; k < 3; k++) {
            s[k] = (float)bsp_test_rng_uniform(rng, lv->lo[k], lv->hi[k]);
            e[k] = s[k] + (float)bsp_test_rng_uniform(rng, -256, 256);
        }
        *hits += bsp_world_trace(w, s, e, 8.0f, BSP_WORLD_NO_ID).hit != BSP_WORLD_HIT_NONE;
    }
    return q / (bench_now() - t0);
}

static void bench_size(const bench_level *lv, int empty_only, size_t n, int frames)
{
    const bsp_model *m = lv->m;
    const char *level = lv->name;
    bsp_error err;
    bsp_world *w = bsp_world_create(m, &m->hulls[0], &err);
    if (!w) {
        fprintf(stderr, "bench_world: %s\n", err.message);
        exit(1);
    }
    bench_obj *o = malloc(n * sizeof *o);
    bsp_scene_make(o, n, lv->lo, lv->hi, empty_only ? m : NULL, 1234 + n);
    size_t cap = 4 * n;
    bsp_world_pair *pairs = malloc(cap * sizeof *pairs);
    double *t_ins = malloc((size_t)frames * sizeof(double)), *t_pairs = malloc((size_t)frames * sizeof(double));
    double *t_pt = malloc((size_t)frames * sizeof(double)), *t_grid = malloc((size_t)frames * sizeof(double));
    double *t_one = malloc((size_t)frames * sizeof(double));
    uint32_t *ids = malloc(n * sizeof *ids);
    float *xyz = malloc(3 * n * sizeof *xyz), *radii = malloc(n * sizeof *radii),
          *zeros = calloc(n, sizeof *zeros);
    for (size_t i = 0; i < n; i++)
        ids[i] = (uint32_t)i;
    size_t total = 0, refs = 0, grid_total = 0;
    bsp_sphere_grid g;
    if (bsp_sphere_grid_init(&g, lv->lo, lv->hi, 48.0f, n) != 0) {
        fprintf(stderr, "bench_world: out of memory\n");
        exit(1);
    }
    for (int f = -2; f < frames; f++) { /* two warm-up frames */
        bsp_scene_step(o, n, lv->lo, lv->hi);
        for (size_t i = 0; i < n; i++) {
            memcpy(&xyz[3 * i], o[i].c, sizeof o[i].c);
            radii[i] = o[i].r;
        }
        /* as points: the cost without straddle references */
        double t0 = bench_now();
        bsp_world_begin_frame(w);
        bsp_world_insert_many(w, ids, xyz, zeros, n, NULL);
        double t1 = bench_now();
        bsp_world_begin_frame(w);
        for (size_t i = 0; i < n; i++)
            bsp_world_insert(w, (uint32_t)i, o[i].c, o[i].r);
        double t1b = bench_now();
        bsp_world_begin_frame(w);
        bsp_world_insert_many(w, ids, xyz, radii, n, NULL);
        double t2 = bench_now();
        bsp_world_count c = bsp_world_pairs(w, pairs, cap);
        double t3 = bench_now();
        size_t gp = bsp_sphere_grid_pairs(&g, o, n);
        double t4 = bench_now();
        if (f >= 0) {
            t_pt[f] = t1 - t0;
            t_one[f] = t1b - t1;
            t_ins[f] = t2 - t1b;
            t_pairs[f] = t3 - t2;
            t_grid[f] = t4 - t3;
        }
        total = c.total;
        grid_total = gp;
        refs = bsp_world_get_info(w).num_references;
    }
    if (grid_total != total) {
        fprintf(stderr, "bench_world: %zu pairs, grid %zu\n", total, grid_total);
        exit(1);
    }
    double ins = bench_median(t_ins, frames), pr = bench_median(t_pairs, frames);
    double pt = bench_median(t_pt, frames), gr = bench_median(t_grid, frames);
    double one = bench_median(t_one, frames);
    printf("world_%s_n%zu_pairs=%zu count\n", level, n, total);
    printf("world_%s_n%zu_refs_per_object=%.3f ratio\n", level, n, (double)refs / (double)n);
    printf("world_%s_n%zu_insert=%.3f ms\n", level, n, ins * 1e3);
    printf("world_%s_n%zu_insert_one_by_one=%.3f ms\n", level, n, one * 1e3);
    printf("world_%s_n%zu_insert_points=%.3f ms\n", level, n, pt * 1e3);
    printf("world_%s_n%zu_straddle_cost=%.3f ratio\n", level, n, ins / pt);
    printf("world_%s_n%zu_pairs_time=%.3f ms\n", level, n, pr * 1e3);
    printf("world_%s_n%zu_frame=%.3f ms\n", level, n, (ins + pr) * 1e3);
    printf("world_%s_n%zu_grid_frame=%.3f ms\n", level, n, gr * 1e3);

    /* brute force: every row up to 10k, a sample of rows beyond */
    size_t step = n > 20000 ? 100 : 1;
    double b0 = bench_now();
    size_t bp = bench_brute_pairs(o, n, step);
    double b1 = bench_now();
    if (step == 1 && bp != total) {
        fprintf(stderr, "bench_world: %zu pairs, brute force %zu\n", total, bp);
        exit(1);
    }
    /* rows i..n are n - i long: the sampled rows hold about 1/step of the work */
    printf("world_%s_n%zu_brute_frame=%.3f ms%s\n", level, n, (b1 - b0) * 1e3 * (double)step,
           step > 1 ? " (sampled 1/100 rows)" : "");
    printf("world_%s_n%zu_speedup_vs_brute=%.1f ratio\n", level, n,
           (b1 - b0) * (double)step / (ins + pr));

    /* queries on the last frame */
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 99);
    enum { Q = 20000 };
    uint32_t found_ids[1024];
    size_t found = 0;
    double q0 = bench_now();
    for (int q = 0; q < Q; q++) {
        float c[3];
        for (int k = 0; k < 3; k++)
            c[k] = (float)bsp_test_rng_uniform(&rng, lv->lo[k], lv->hi[k]);
        found += bsp_world_query_sphere(w, c, 64.0f, found_ids, 1024).total;
    }
    double q1 = bench_now();
    printf("world_%s_n%zu_query_sphere_r64=%.0f queries/s\n", level, n, Q / (q1 - q0));
    size_t hits = 0;
    double rate = bench_traces(w, lv, &rng, Q, &hits);
    printf("world_%s_n%zu_trace_256=%.0f traces/s\n", level, n, rate);
    if (m->num_submodels > 1) {
        /* every brush entity placed where the level has it */
        const float zero[3] = {0, 0, 0};
        for (uint32_t sm = 1; sm < m->num_submodels; sm++)
            bsp_world_set_submodel(w, (int)sm, zero);
        rate = bench_traces(w, lv, &rng, Q, &hits);
        printf("world_%s_n%zu_trace_256_with_%u_submodels=%.0f traces/s\n", level, n,
               m->num_submodels - 1, rate);
    }
    size_t items = bsp_world_get_info(w).num_leaves + n;
    bsp_draw_item *di = malloc(items * sizeof *di);
    const float eye[3] = {10, 20, 30};
    double d0 = bench_now();
    int dr = n >= 100000 ? 3 : 20;
    for (int k = 0; k < dr; k++)
        bsp_world_draw_order(w, eye, di, items);
    double d1 = bench_now();
    printf("world_%s_n%zu_draw_order=%.3f ms\n", level, n, (d1 - d0) * 1e3 / dr);
    if (found == 0 && hits == 0)
        printf("# no queries found anything\n");
    free(di);
    bsp_sphere_grid_free(&g);
    free(t_ins);
    free(t_pairs);
    free(t_pt);
    free(t_grid);
    free(t_one);
    free(ids);
    free(xyz);
    free(radii);
    free(zeros);
    free(pairs);
    free(o);
    bsp_world_free(w);
}

/* The game loop's per-frame costs among n objects: bsp_world_move of the
 * player box and of a sphere (one 1/60 s step at up to 400 units/s), and
 * one bsp_controller_step of a walking, jumping player, each per call,
 * over many movers started at free places of the level. */
static void bench_game(const bench_level *lv, size_t n)
{
    bsp_error err;
    bsp_world *w = bsp_world_create(lv->m, bsp_model_hull(lv->m, 0, 0), &err);
    if (!w) {
        fprintf(stderr, "bench_world: %s\n", err.message);
        return;
    }
    bench_obj *o = malloc(n * sizeof *o);
    bsp_scene_make(o, n, lv->lo, lv->hi, lv->m, 77);
    for (size_t i = 0; i < n; i++)
        bsp_world_insert(w, (uint32_t)(1000 + i), o[i].c, o[i].r);
    enum { MOVERS = 256, FRAMES = 60 };
    const bsp_world_shape player = {{-16, -16, -24}, {16, 16, 32}, 0};
    const bsp_world_shape ball = {{0, 0, 0}, {0, 0, 0}, 8};
    const bsp_world_shape *shapes[2] = {&player, &ball};
    bsp_controller_def def = bsp_default_controller_def();
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 78);
    static bsp_controller_state st[MOVERS];
    static bsp_controller_input in[MOVERS];
    for (int k = 0; k < MOVERS; k++) {
        memset(&st[k], 0, sizeof st[k]);
        for (int tries = 0; tries < 10000; tries++) {
            for (int a = 0; a < 3; a++)
                st[k].origin[a] = (float)bsp_test_rng_uniform(&rng, lv->lo[a], lv->hi[a]);
            bsp_world_trace_result t =
                bsp_world_trace_shape(w, &player, st[k].origin, st[k].origin, BSP_WORLD_NO_ID, NULL);
            if (!t.trace.start_solid)
                break;
        }
        in[k].wish[0] = (float)bsp_test_rng_uniform(&rng, -320, 320);
        in[k].wish[1] = (float)bsp_test_rng_uniform(&rng, -320, 320);
        in[k].wish[2] = 0;
    }
    double per_move[2];
    for (int s = 0; s < 2; s++) {
        double t0 = bench_now();
        long calls = 0;
        for (int f = 0; f < FRAMES; f++)
            for (int k = 0; k < MOVERS; k++) {
                float v[3] = {in[k].wish[0], in[k].wish[1], (float)(f % 7) * 50 - 150};
                bsp_world_move_result r =
                    bsp_world_move(w, shapes[s], st[k].origin, v, 1.0f / 60, BSP_WORLD_NO_ID, NULL);
                calls += r.move.status == BSP_OK;
            }
        per_move[s] = (bench_now() - t0) / (double)(calls ? calls : 1);
    }
    double t0 = bench_now();
    long steps = 0, stepped = 0;
    for (int f = 0; f < FRAMES; f++)
        for (int k = 0; k < MOVERS; k++) {
            in[k].jump = (f + k) % 40 == 0;
            bsp_controller_result r = bsp_controller_step(w, &def, &st[k], &in[k], 1.0f / 60);
            steps += r.status == BSP_OK;
            stepped += r.stepped;
        }
    double per_step = (bench_now() - t0) / (double)(steps ? steps : 1);
    printf("world_%s_n%zu_world_move_player=%.2f us/move\n", lv->name, n, per_move[0] * 1e6);
    printf("world_%s_n%zu_world_move_sphere_r8=%.2f us/move\n", lv->name, n, per_move[1] * 1e6);
    printf("world_%s_n%zu_controller_step=%.2f us/frame\n", lv->name, n, per_step * 1e6);
    printf("world_%s_n%zu_controller_steps_climbed=%ld count\n", lv->name, n, stepped);
    free(o);
    bsp_world_free(w);
}

int main(void)
{
    bsp_synth_options so = bsp_synth_defaults();
    so.num_splits = 4000;
    so.solid_fraction = 0.2;
    so.oblique_fraction = 0.25;
    bsp_model *m = bsp_synth_model(2026, &so);
    if (!m)
        return 1;
    printf("# synthetic level: %u nodes, room [-%g, %g]^3\n", m->num_nodes, so.extent, so.extent);
    float e = (float)(so.extent * 0.95);
    bench_level synth = {"synth", m, {-e, -e, -e}, {e, e, e}};
    bench_size(&synth, 0, 1000, 60);
    bench_size(&synth, 0, 10000, 30);
    bench_size(&synth, 0, 100000, 5);
    bsp_model_free(m);

    /* E1M1, compiled: point hull; objects start in its empty space */
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    bsp_error err;
    bsp_model *e1 = text ? bsp_compile_map(text, len, NULL, &err) : NULL;
    free(text);
    if (!e1) {
        printf("# e1m1: not compiled (%s)\n", text ? err.message : "data/e1m1.map unreadable");
        return 0;
    }
    bench_level lv = {"e1m1", e1, {0, 0, 0}, {0, 0, 0}};
    bsp_model_submodel_bounds(e1, 0, lv.lo, lv.hi);
    bsp_world *probe = bsp_world_create(e1, bsp_model_hull(e1, 0, 0), &err);
    bsp_world_info pi = bsp_world_get_info(probe);
    printf("# e1m1: point hull %zu leaves, depth %u, box %g %g %g .. %g %g %g\n", pi.num_leaves,
           bsp_model_hull(e1, 0, 0)->depth, lv.lo[0], lv.lo[1], lv.lo[2], lv.hi[0], lv.hi[1],
           lv.hi[2]);
    bsp_world_free(probe);
    bench_size(&lv, 1, 1000, 60);
    bench_size(&lv, 1, 10000, 30);
    bench_size(&lv, 1, 100000, 3);
    bench_game(&lv, 1000);
    bench_game(&lv, 10000);
    bsp_model_free(e1);
    return 0;
}
