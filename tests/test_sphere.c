/* Sphere sweeps (src/sphere.c) against brute force over the brushes:
 * exact on faces, the cube's result on levels of axis-aligned boxes, and
 * on any level never a sphere overlapping solid nor a miss of a brush the
 * exact sphere would touch. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brute.h"
#include "bsphull_compile.h"
#include "brute_sweep.h"
#include "levelgen.h"
#include "model.h"
#include "testutil.h"

/* The reported case: a sphere of radius 30 against a wall stops with its
 * centre 30 (and the skin) before it, the plane moved by the radius. */
static void test_sphere_against_wall(void **state)
{
    (void)state;
    bsp_sweep_set s;
    bsp_sweep_set_init(&s);
    assert_int_equal(bsp_sweep_set_add_aabb(&s, 100, -500, -500, 200, 500, 500, BSP_CONTENTS_SOLID), 0);
    bsp_model *m = bsp_sweep_model_build(&s);
    assert_non_null(m);
    const bsp_hull *h = bsp_sweep_hull0(m);
    const float a[3] = {0, 0, 0}, b[3] = {150, 0, 0};
    bsp_trace t = bsp_trace_sphere(m, h, a, b, 30, NULL);
    assert_int_equal(t.status, BSP_OK);
    assert_float_equal(t.end[0], 70.0f - BSP_SKIN, 1e-4f);
    assert_float_equal(t.fraction, (70.0f - BSP_SKIN) / 150.0f, 1e-6f);
    assert_true(t.plane.normal[0] == -1.0f && t.plane.normal[1] == 0.0f);
    assert_float_equal(t.plane.dist, -70.0f, 1e-5f);
    assert_int_equal(t.contents, BSP_CONTENTS_SOLID);
    assert_int_equal(t.start_solid, 0);
    /* radius 0 is the point sweep */
    bsp_trace p = bsp_trace_sphere(m, h, a, b, 0, NULL);
    assert_float_equal(p.end[0], 100.0f - BSP_SKIN, 1e-4f);
    /* passing beside the wall's edge by more than the radius: free */
    const float c[3] = {150, 531, 0}, d[3] = {-150, 531, 0};
    t = bsp_trace_sphere(m, h, c, d, 30, NULL);
    assert_true(t.fraction == 1.0f);
    assert_memory_equal(t.end, d, sizeof d);
    /* starting within the radius and leaving: start_solid, not blocked */
    const float in[3] = {80, 0, 0}, out[3] = {0, 0, 0};
    t = bsp_trace_sphere(m, h, in, out, 30, NULL);
    assert_int_equal(t.start_solid, 1);
    assert_int_equal(t.all_solid, 0);
    assert_true(t.fraction == 1.0f);
    /* staying within it: all_solid */
    const float in2[3] = {85, 0, 0};
    t = bsp_trace_sphere(m, h, in, in2, 30, NULL);
    assert_int_equal(t.all_solid, 1);
    assert_true(t.fraction == 0.0f);
    assert_int_equal(t.contents, BSP_CONTENTS_SOLID);
    /* bad input */
    const float bad[3] = {NAN, 0, 0}, far[3] = {1e6f, 0, 0};
    bsp_trace_options o = bsp_default_trace_options();
    assert_int_equal(bsp_trace_sphere(NULL, h, a, b, 1, NULL).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_trace_sphere(m, NULL, a, b, 1, NULL).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_trace_sphere(m, h, NULL, b, 1, NULL).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_trace_sphere(m, h, bad, b, 1, NULL).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_trace_sphere(m, h, a, b, NAN, NULL).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_trace_sphere(m, h, a, b, -1, NULL).status, BSP_ERR_RANGE);
    assert_int_equal(bsp_trace_sphere(m, h, a, far, 1, NULL).status, BSP_ERR_RANGE);
    o.skin = 1.0f;
    t = bsp_trace_sphere(m, h, a, b, 1, &o);
    assert_int_equal(t.status, BSP_ERR_RANGE);
    assert_true(t.fraction == 0.0f);
    assert_memory_equal(t.end, a, sizeof a);
    bsp_hull copy = *h;
    assert_int_equal(bsp_trace_sphere(m, &copy, a, b, 1, NULL).status, BSP_ERR_ARGUMENT);
    /* every other operand alone */
    const float bad_y[3] = {0, INFINITY, 0}, bad_z[3] = {0, 0, NAN}, far_y[3] = {0, -1e6f, 0}, far_z[3] = {0, 0, 1e6f};
    assert_int_equal(bsp_trace_sphere(m, h, a, NULL, 1, NULL).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_trace_sphere(m, h, bad_y, b, 1, NULL).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_trace_sphere(m, h, bad_z, b, 1, NULL).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_trace_sphere(m, h, a, bad, 1, NULL).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_trace_sphere(m, h, a, b, INFINITY, NULL).status, BSP_ERR_NONFINITE);
    o.skin = NAN;
    assert_int_equal(bsp_trace_sphere(m, h, a, b, 1, &o).status, BSP_ERR_NONFINITE);
    o.skin = -0.001f;
    assert_int_equal(bsp_trace_sphere(m, h, a, b, 1, &o).status, BSP_ERR_RANGE);
    assert_int_equal(bsp_trace_sphere(m, h, far, b, 1, NULL).status, BSP_ERR_RANGE);
    assert_int_equal(bsp_trace_sphere(m, h, far_y, b, 1, NULL).status, BSP_ERR_RANGE);
    assert_int_equal(bsp_trace_sphere(m, h, a, far_z, 1, NULL).status, BSP_ERR_RANGE);
    assert_int_equal(bsp_trace_sphere(m, h, a, b, 2e6f, NULL).status, BSP_ERR_RANGE);
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

/* Distance from p to the convex brush b of s (0 inside), by Dykstra's
 * alternating projections onto its half-spaces: independent of any tree. */
static double brush_distance(const bsp_sweep_set *s, int b, const double p[3])
{
    const bsp_sweep_brush *br = &s->brushes[b];
    int n = br->num_planes;
    double x[3] = {p[0], p[1], p[2]};
    double corr[64][3];
    memset(corr, 0, sizeof corr);
    assert_true(n <= 64);
    for (int it = 0; it < 400; it++) {
        double moved = 0.0;
        for (int i = 0; i < n; i++) {
            const bsp_sweep_plane *pl = &s->planes[br->first_plane + i];
            double len2 = pl->normal[0] * pl->normal[0] + pl->normal[1] * pl->normal[1] +
                          pl->normal[2] * pl->normal[2];
            double y[3] = {x[0] + corr[i][0], x[1] + corr[i][1], x[2] + corr[i][2]};
            double over = pl->normal[0] * y[0] + pl->normal[1] * y[1] + pl->normal[2] * y[2] -
                          pl->dist * sqrt(len2);
            double z[3] = {y[0], y[1], y[2]};
            if (over > 0.0)
                for (int k = 0; k < 3; k++)
                    z[k] -= over * pl->normal[k] / len2;
            for (int k = 0; k < 3; k++) {
                corr[i][k] = y[k] - z[k];
                moved += fabs(z[k] - x[k]);
                x[k] = z[k];
            }
        }
        if (moved < 1e-9)
            break;
    }
    return sqrt((x[0] - p[0]) * (x[0] - p[0]) + (x[1] - p[1]) * (x[1] - p[1]) +
                (x[2] - p[2]) * (x[2] - p[2]));
}

static int blocking(int contents)
{
    return contents == BSP_CONTENTS_SOLID || contents == BSP_CONTENTS_SKY;
}

/* Distance from p to the nearest blocking brush (large if none near). */
static double solid_distance(const bsp_sweep_set *s, const double p[3], double within)
{
    double best = 1e30;
    for (int b = 0; b < s->num_brushes; b++) {
        const bsp_sweep_brush *br = &s->brushes[b];
        if (!blocking(br->contents))
            continue;
        int near = 1;
        for (int k = 0; k < 3; k++)
            if (p[k] < br->mins[k] - within || p[k] > br->maxs[k] + within)
                near = 0;
        if (!near)
            continue;
        double d = brush_distance(s, b, p);
        if (d < best)
            best = d;
    }
    return best;
}

typedef struct sphere_counts {
    int hits, misses, start_solid, compared;
} sphere_counts;

/* Random sweeps over a compiled level. axial: every brush is an axis-
 * aligned box, so the sweep must equal brute force over the brushes with
 * their planes moved by the radius (the cube's Minkowski sum). Always: the
 * end keeps the sphere off every blocking brush, and a sweep that brute
 * force says touches a brush even with a smaller sphere is a hit. */
static void check_level(uint64_t seed, int axial, sphere_counts *n)
{
    bsp_levelgen_options lo = bsp_levelgen_defaults();
    lo.num_brushes = 60;
    lo.extent = 512;
    lo.num_entities = 0;
    if (axial) {
        lo.rotated_fraction = 0;
        lo.slanted_fraction = 0;
    }
    size_t len;
    char *text = bsp_levelgen(seed, &lo, &len);
    assert_non_null(text);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    if (!m)
        fail_msg("seed %llu: %s", (unsigned long long)seed, err.message);
    bsp_brute *brute = bsp_brute_create(text, len);
    assert_non_null(brute);
    free(text);
    bsp_sweep_set set;
    bsp_sweep_set_init(&set);
    assert_true(bsp_sweep_set_from_brute(brute, 0, &set) >= 0);
    const bsp_hull *h = bsp_model_hull(m, 0, 0);
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed * 31 + (uint64_t)axial);
    const double tol = 0.02;
    for (int q = 0; q < 300; q++) {
        float s[3], e[3];
        for (int k = 0; k < 3; k++) {
            s[k] = (float)bsp_test_rng_uniform(&rng, -600, 600);
            e[k] = s[k] + (float)bsp_test_rng_uniform(&rng, -400, 400);
        }
        float r = (float)bsp_test_rng_uniform(&rng, 0, 40);
        double sd[3] = {s[0], s[1], s[2]}, ed[3] = {e[0], e[1], e[2]};
        bsp_trace t = bsp_trace_sphere(m, h, s, e, r, NULL);
        assert_int_equal(t.status, BSP_OK);
        bsp_sweep_hit lo_hit = bsp_sweep_segment(&set, sd, ed, BSP_BLOCK_DEFAULT, r - tol);
        bsp_sweep_hit hi_hit = bsp_sweep_segment(&set, sd, ed, BSP_BLOCK_DEFAULT, r + tol);
        if (lo_hit.start_solid || hi_hit.start_solid || t.start_solid) {
            n->start_solid++;
            if (axial && lo_hit.start_solid != t.start_solid && hi_hit.start_solid == lo_hit.start_solid)
                fail_msg("seed %llu sweep %d: start_solid %d, brute force %d", (unsigned long long)seed,
                         q, t.start_solid, lo_hit.start_solid);
            continue;
        }
        double end[3] = {t.end[0], t.end[1], t.end[2]};
        double gap = solid_distance(&set, end, r + 1.0);
        if (gap < r - tol)
            fail_msg("seed %llu sweep %d: the sphere of %g ends %g from solid (fraction %g)",
                     (unsigned long long)seed, q, r, gap, t.fraction);
        if (t.fraction == 1.0f) {
            n->misses++;
            /* exact brute force: a sphere smaller by tol touches nothing */
            int touched = 0;
            for (int i = 0; i <= 64 && !touched; i++) {
                double f = i / 64.0, p[3];
                for (int k = 0; k < 3; k++)
                    p[k] = sd[k] + f * (ed[k] - sd[k]);
                touched = solid_distance(&set, p, r + 1.0) < r - tol;
            }
            if (touched)
                fail_msg("seed %llu sweep %d: missed, brute force touches a brush",
                         (unsigned long long)seed, q);
            if (axial && lo_hit.hit)
                fail_msg("seed %llu sweep %d: missed, brute force hits at %g", (unsigned long long)seed,
                         q, lo_hit.t);
            continue;
        }
        n->hits++;
        if (!axial)
            continue;
        if (!hi_hit.hit)
            fail_msg("seed %llu sweep %d: hit at %g, brute force misses", (unsigned long long)seed, q,
                     t.fraction);
        /* the end lies the skin in front of the brute-force plane moved by r */
        if (hi_hit.margin > 0.1 && lo_hit.hit) {
            double off = hi_hit.normal[0] * end[0] + hi_hit.normal[1] * end[1] +
                         hi_hit.normal[2] * end[2] - (hi_hit.dist - tol); /* dist is moved by r + tol */
            if (t.fraction > 0.0f && (off < BSP_SKIN - tol || off > BSP_SKIN_MAX + tol))
                fail_msg("seed %llu sweep %d: end %g in front of the plane, fraction %g vs %g",
                         (unsigned long long)seed, q, off, t.fraction, hi_hit.t);
            n->compared++;
        }
    }
    bsp_sweep_set_free(&set);
    bsp_brute_free(brute);
    bsp_model_free(m);
}

static void test_sphere_axial_levels_match_brute_force(void **state)
{
    (void)state;
    sphere_counts n = {0, 0, 0, 0};
    for (uint64_t seed = 1; seed <= 4; seed++)
        check_level(seed, 1, &n);
    if (n.hits < 200 || n.misses < 100 || n.compared < 150)
        fail_msg("only %d hits, %d misses, %d compared", n.hits, n.misses, n.compared);
}

static void test_sphere_random_levels_never_overlap(void **state)
{
    (void)state;
    sphere_counts n = {0, 0, 0, 0};
    for (uint64_t seed = 11; seed <= 14; seed++)
        check_level(seed, 0, &n);
    if (n.hits < 200 || n.misses < 100)
        fail_msg("only %d hits, %d misses", n.hits, n.misses);
}

/* Same inputs, same bits. */
static void test_sphere_deterministic(void **state)
{
    (void)state;
    bsp_levelgen_options lo = bsp_levelgen_defaults();
    lo.num_brushes = 40;
    size_t len;
    char *text = bsp_levelgen(5, &lo, &len);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    free(text);
    assert_non_null(m);
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 5);
    for (int q = 0; q < 100; q++) {
        float s[3], e[3];
        for (int k = 0; k < 3; k++) {
            s[k] = (float)bsp_test_rng_uniform(&rng, -900, 900);
            e[k] = (float)bsp_test_rng_uniform(&rng, -900, 900);
        }
        bsp_trace a = bsp_trace_sphere(m, bsp_model_hull(m, 0, 0), s, e, 12, NULL);
        bsp_trace b = bsp_trace_sphere(m, bsp_model_hull(m, 0, 0), s, e, 12, NULL);
        assert_memory_equal(&a, &b, sizeof a);
    }
    bsp_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sphere_against_wall),
        cmocka_unit_test(test_sphere_axial_levels_match_brute_force),
        cmocka_unit_test(test_sphere_random_levels_never_overlap),
        cmocka_unit_test(test_sphere_deterministic),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
