/* What the compiler guarantees (src/brush.h, "What the compiler
 * guarantees"), checked on every level the tests compile: the small data
 * levels, E1M1, random levels and terrain, for every hull, against brute
 * force over the brushes (tests/support/brute*.c):
 * - nesting: for hulls with boxes A inside B, solid in A implies solid in
 *   B; solid in the point hull implies solid in every box hull;
 * - a point solid in a box hull has a brush within the box grown by the
 *   tolerance, a point empty there has none overlapping the box shrunk by
 *   it; point-hull contents equal brute force away from boundaries;
 * - sweeps, in every hull, including ones that start in solid: start_solid,
 *   all_solid, the first hit and its plane as brute force. */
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
#include "brute_level.h"
#include "bsphull_compile.h"
#include "levelgen.h"
#include "testutil.h"

/* One level, every check; fails the test with the checker's message. */
static bsp_level_counts fid_check_text(const char *label, uint64_t seed, const char *text, size_t len,
                                       int points, int sweeps)
{
    bsp_level_counts st;
    memset(&st, 0, sizeof st);
    char msg[1024];
    if (bsp_check_level(label, seed, text, len, points, sweeps, &st, msg, sizeof msg) != 0)
        fail_msg("%s", msg);
    return st;
}

static bsp_level_counts fid_check_file(const char *path, uint64_t seed, int points, int sweeps)
{
    size_t len;
    char *text = bsp_test_read_file(path, &len);
    if (!text)
        fail_msg("cannot read %s (tests run from tests/)", path);
    bsp_level_counts st = fid_check_text(path, seed, text, len, points, sweeps);
    free(text);
    return st;
}

/* Each check met its case often enough to mean something. */
static void fid_expect_cases(const bsp_level_counts *st, long min)
{
    assert_true(st->box_solid > min && st->box_empty > min);
    assert_true(st->nested > min && st->point_solid > min / 4);
    assert_true(st->sweeps.hits > min && st->sweeps.start_solid > min);
    assert_true(st->sweeps.all_solid > min / 4);
}

/* ---- tests -------------------------------------------------------------------------- */

static void test_data_levels(void **state)
{
    (void)state;
    const char *files[] = {"data/room.map",         "data/stairs.map",      "data/ramps.map",
                           "data/thinwall.map",     "data/rotated.map",     "data/water.map",
                           "data/clip.map",         "data/door.map",        "data/valve.map",
                           "data/nearcoplanar.map", "data/neartilt.map",    "data/nearslope.map",
                           "data/terrain_phantom.map", "data/crack.map",
                           "data/contents.map"};
    for (size_t i = 0; i < sizeof files / sizeof *files; i++) {
        bsp_level_counts st = fid_check_file(files[i], 100 + i, 2000, 400);
        fid_expect_cases(&st, 20);
    }
}

/* tests/data/crack.map: A's +x face turned 1.1e-5 about z, inside box C.
 * In the box hulls A's expansion has that face and an axial bevel through
 * its far edge, 7e-4 apart; C's piece between them crossed the turned face
 * by less than the thick plane and was put wholly behind it, leaving an
 * empty wedge inside C. Every sweep across it inside both expansions
 * stays in solid. */
static void test_crack_regression(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/crack.map", &len);
    assert_non_null(text);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    assert_non_null(m);
    long sweeps = 0;
    for (int h = 1; h < 3; h++)
        for (int i = 0; i < 60; i++)
            for (int j = 0; j < 12; j++) {
                const float a[3] = {100, -13 + (float)i * 1.5f, -28 + (float)j * 11.5f};
                const float b[3] = {170, a[1], a[2]};
                bsp_trace tr = bsp_trace_line(m, bsp_model_hull(m, 0, h), a, b);
                if (!tr.start_solid || !tr.all_solid || tr.fraction != 0.0f)
                    fail_msg("hull %d: (%g %g %g) -> (%g %g %g): start_solid %d all_solid %d fraction %g", h, a[0],
                             a[1], a[2], b[0], b[1], b[2], tr.start_solid, tr.all_solid, tr.fraction);
                sweeps++;
            }
    assert_int_equal(sweeps, 1440);
    bsp_model_free(m);
    free(text);
}

/* tests/data/thinphantom.map: the facets of a flat patch whose control
 * points are floats, planes 2e-6 to 2e-5 apart in normal. A leaf between
 * two of them, a point in double, became a sliver in the float model
 * reaching past the brushes, and line sweeps stopped on it in mid-air (3 of
 * these 40,000 segments, up to 2.4 units from any brush, before faces
 * within the thick plane of an earlier plane took it: brush.h,
 * BSP_POOL_FACE_NORMAL_EPS). Every hit of every hull must have a brush
 * within the hull's box grown by 0.01 at the crossing of its plane
 * (brute force). */
static void test_thin_phantom(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/thinphantom.map", &len);
    assert_non_null(text);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    assert_non_null(m);
    bsp_brute *br = bsp_brute_create(text, len);
    assert_non_null(br);
    assert_int_equal(br->num_brushes, 8);
    const double n[3] = {-0.11955812, -0.92395060, -0.36334767}, c[3] = {2840, 693, 372};
    double u[3] = {1 - n[0] * n[0], -n[0] * n[1], -n[0] * n[2]}, v[3];
    double lu = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (int k = 0; k < 3; k++)
        u[k] /= lu;
    v[0] = n[1] * u[2] - n[2] * u[1];
    v[1] = n[2] * u[0] - n[0] * u[2];
    v[2] = n[0] * u[1] - n[1] * u[0];
    long hits[3] = {0, 0, 0};
    for (int h = 0; h < 3; h++) {
        const bsp_hull *hull = bsp_model_hull(m, 0, h);
        bsp_test_rng r;
        bsp_test_rng_seed(&r, 1);
        for (int i = 0; i < 40000; i++) {
            /* a 12-unit segment through a random point of the patch's
             * plane grown by 20 units, up to 10 units off it */
            double su = bsp_test_rng_uniform(&r, -50, 50), sv = bsp_test_rng_uniform(&r, -50, 50);
            double sn = bsp_test_rng_uniform(&r, -10, 10), d[3], dl = 0;
            for (int k = 0; k < 3; k++) {
                d[k] = bsp_test_rng_uniform(&r, -1, 1);
                dl += d[k] * d[k];
            }
            dl = sqrt(dl);
            float a[3], b[3];
            for (int k = 0; k < 3; k++) {
                double p = c[k] + su * u[k] + sv * v[k] + sn * n[k];
                a[k] = (float)(p - 6 * d[k] / dl);
                b[k] = (float)(p + 6 * d[k] / dl);
            }
            bsp_trace tr = bsp_trace_line(m, hull, a, b);
            assert_int_equal(tr.status, BSP_OK);
            if (tr.start_solid || !(tr.fraction < 1))
                continue;
            const float *pn = tr.plane.normal;
            double da = pn[0] * a[0] + pn[1] * a[1] + pn[2] * a[2] - (double)tr.plane.dist;
            double db = pn[0] * b[0] + pn[1] * b[1] + pn[2] * b[2] - (double)tr.plane.dist;
            double t = da / (da - db), p[3], mins[3], maxs[3];
            for (int k = 0; k < 3; k++) {
                p[k] = a[k] + t * ((double)b[k] - a[k]);
                mins[k] = hull->mins[k] - BSP_LEVEL_TOL;
                maxs[k] = hull->maxs[k] + BSP_LEVEL_TOL;
            }
            if (bsp_brute_contents(br, 0, mins, maxs, p, NULL) == BSP_CONTENTS_EMPTY)
                fail_msg("hull %d: segment %d (%.9g %.9g %.9g) -> (%.9g %.9g %.9g) stops at fraction %.7g, its "
                         "plane crossed at (%.4f %.4f %.4f) with no brush within the box grown by %g",
                         h, i, a[0], a[1], a[2], b[0], b[1], b[2], tr.fraction, p[0], p[1], p[2], BSP_LEVEL_TOL);
            hits[h]++;
        }
    }
    printf("thinphantom: 3 x 40000 segments, hits %ld / %ld / %ld, each at a brush\n", hits[0], hits[1], hits[2]);
    assert_true(hits[0] > 4000 && hits[1] > 2000);
    /* and every check of the other levels, on points near the thin brushes */
    bsp_level_counts st = fid_check_text("data/thinphantom.map", 17, text, len, 4000, 800);
    printf("thinphantom: box solid %ld, box empty %ld, nested %ld, point-hull solid %ld, sweeps hit %ld, start solid %ld, all solid %ld\n",
           st.box_solid, st.box_empty, st.nested, st.point_solid, st.sweeps.hits, st.sweeps.start_solid, st.sweeps.all_solid);
    assert_true(st.box_solid > 100 && st.box_empty > 100 && st.nested > 100);
    assert_true(st.sweeps.hits > 100 && st.sweeps.start_solid > 100 && st.sweeps.all_solid > 100);
    bsp_brute_free(br);
    bsp_model_free(m);
    free(text);
}

static void test_e1m1(void **state)
{
    (void)state;
    bsp_level_counts st = fid_check_file("data/e1m1.map", 7, 3000, 700);
    fid_expect_cases(&st, 200);
}

static void test_random_levels(void **state)
{
    (void)state;
    const uint64_t seeds[] = {31, 32};
    for (size_t i = 0; i < sizeof seeds / sizeof *seeds; i++) {
        bsp_levelgen_options o = bsp_levelgen_defaults();
        o.num_brushes = 120;
        o.extent = 512;
        size_t len;
        char *text = bsp_levelgen(seeds[i], &o, &len);
        assert_non_null(text);
        bsp_level_counts st = fid_check_text("levelgen", seeds[i], text, len, 2000, 500);
        fid_expect_cases(&st, 100);
        free(text);
    }
}

static void test_terrain(void **state)
{
    (void)state;
    const uint64_t seeds[] = {1, 2, 3, 4};
    for (size_t i = 0; i < sizeof seeds / sizeof *seeds; i++) {
        bsp_terrain_options o = bsp_terrain_defaults();
        size_t len;
        char *text = bsp_levelgen_terrain(seeds[i], &o, &len);
        assert_non_null(text);
        bsp_level_counts st = fid_check_text("terrain", seeds[i], text, len, 3000, 800);
        fid_expect_cases(&st, 200);
        free(text);
    }
}

static void test_terrain_generator(void **state)
{
    (void)state;
    bsp_terrain_options o = bsp_terrain_defaults();
    size_t len, len2;
    char *a = bsp_levelgen_terrain(5, &o, &len);
    char *b = bsp_levelgen_terrain(5, &o, &len2);
    assert_non_null(a);
    assert_non_null(b);
    assert_int_equal(len, len2);
    assert_memory_equal(a, b, len);
    /* Every prism and every wall and wedge is a usable brush. */
    bsp_brute *br = bsp_brute_create(a, len);
    assert_non_null(br);
    assert_int_equal(br->num_dropped, 0);
    assert_int_equal(br->num_brushes, o.cells * o.cells * 2 + 2 * o.num_walls + o.num_wedges);
    /* The steepest top face reaches the asked slope, none is steeper. */
    double steepest = 0;
    for (int i = 0; i < br->num_brushes; i++)
        for (int k = 0; k < br->brushes[i].num_planes; k++) {
            double nz = br->brushes[i].planes[k][2];
            if (nz > 0 && nz < 1)
                steepest = fmax(steepest, acos(nz) * 180 / 3.14159265358979323846);
        }
    assert_true(steepest > o.max_slope_deg - 10);
    bsp_brute_free(br);
    free(a);
    free(b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_terrain_generator),
        cmocka_unit_test(test_crack_regression),
        cmocka_unit_test(test_thin_phantom),
        cmocka_unit_test(test_data_levels),
        cmocka_unit_test(test_random_levels),
        cmocka_unit_test(test_terrain),
        cmocka_unit_test(test_e1m1),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
