/* Exact sweeps and bisection (src/runtime/trace.c) on small exact models built from
 * brushes, and against brute force over the brushes. */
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
#include "brute_check.h"
#include "brute_sweep.h"
#include "bsphull_compile.h"
#include "levelgen.h"
#include "model.h"
#include "synthtree.h"
#include "testutil.h"

static const float zero3[3] = {0, 0, 0};

/* ---- fixtures ------------------------------------------------------------- */

static void add_box(bsp_sweep_set *s, double x0, double y0, double z0, double x1, double y1,
                    double z1, int contents)
{
    assert_int_equal(bsp_sweep_set_add_aabb(s, x0, y0, z0, x1, y1, z1, contents), 0);
}

/* A floor [-64,64]^2 x [-16,0] and a ceiling [-64,64]^2 x [50,60]. */
static bsp_model *floor_ceiling(void)
{
    bsp_sweep_set s;
    bsp_sweep_set_init(&s);
    add_box(&s, -64, -64, -16, 64, 64, 0, BSP_CONTENTS_SOLID);
    add_box(&s, -64, -64, 50, 64, 64, 60, BSP_CONTENTS_SOLID);
    bsp_model *m = bsp_sweep_model_build(&s);
    bsp_sweep_set_free(&s);
    assert_non_null(m);
    return m;
}

static const bsp_plane *sloped_plane(const bsp_model *m)
{
    const bsp_plane *p = bsp_sweep_only_sloped_plane(m);
    assert_non_null(p);
    return p;
}

static bsp_trace trace(const bsp_model *m, float x0, float y0, float z0, float x1, float y1,
                       float z1)
{
    const float s[3] = {x0, y0, z0}, e[3] = {x1, y1, z1};
    return bsp_trace_line(m, bsp_sweep_hull0(m), s, e);
}

static void assert_plane(const bsp_trace *tr, float nx, float ny, float nz, float dist)
{
    /* zeros are +0 (signbit clear), so that printing them never shows -0 */
    for (int a = 0; a < 3; a++)
        if (tr->plane.normal[a] == 0.0f)
            assert_false(signbit(tr->plane.normal[a]));
    assert_true(tr->plane.normal[0] == nx);
    assert_true(tr->plane.normal[1] == ny);
    assert_true(tr->plane.normal[2] == nz);
    assert_true(tr->plane.dist == dist);
}

static void assert_no_plane(const bsp_trace *tr)
{
    assert_plane(tr, 0, 0, 0, 0);
}


/* Fraction and end of a hit on a plane crossed at t_hit (double), approach
 * rate `rate` (distance per unit fraction) and the default skin. */
static float expect_fraction(double t_hit, double rate)
{
    return (float)(t_hit - (double)BSP_SKIN / rate);
}

/* ---- basic hits -------------------------------------------------------------- */

static void test_hit_floor_from_above(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    bsp_trace tr = trace(m, 3, 4, 10, 3, 4, -10);
    assert_int_equal(tr.status, BSP_OK);
    double t_end = 0.5 - (double)BSP_SKIN / 20.0;
    assert_true(tr.fraction == (float)t_end);
    assert_true(tr.end[0] == 3.0f && tr.end[1] == 4.0f);
    assert_true(tr.end[2] == (float)(10.0 + t_end * -20.0));
    assert_true(fabsf(tr.end[2] - BSP_SKIN) < 1e-6f);
    assert_plane(&tr, 0, 0, 1, 0);
    assert_int_equal(tr.contents, BSP_CONTENTS_SOLID);
    assert_int_equal(tr.start_solid, 0);
    assert_int_equal(tr.all_solid, 0);
    bsp_model_free(m);
}

static void test_hit_ceiling_from_below(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    bsp_trace tr = trace(m, 0, 0, 10, 0, 0, 90);
    assert_int_equal(tr.status, BSP_OK);
    assert_true(tr.fraction == expect_fraction(0.5, 80.0));
    assert_plane(&tr, 0, 0, -1, -50);
    assert_true(tr.end[2] == (float)(10.0 + (0.5 - (double)BSP_SKIN / 80.0) * 80.0));
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end));
    bsp_model_free(m);
}

static void test_no_hit_returns_end_exactly(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    bsp_trace tr = trace(m, -10.3f, 7.1f, 20.25f, 33.3f, -1.7f, 40.125f);
    assert_int_equal(tr.status, BSP_OK);
    assert_true(tr.fraction == 1.0f);
    assert_true(tr.end[0] == 33.3f);
    assert_true(tr.end[1] == -1.7f && tr.end[2] == 40.125f);
    assert_no_plane(&tr);
    assert_int_equal(tr.contents, BSP_CONTENTS_EMPTY);
    assert_int_equal(tr.start_solid, 0);
    assert_int_equal(tr.all_solid, 0);
    /* outside the slabs' xy extent: nothing at all */
    tr = trace(m, 100, 0, -100, 100, 0, 100);
    assert_true(tr.fraction == 1.0f);
    bsp_model_free(m);
}

static void test_slanted_plane(void **state)
{
    (void)state;
    /* a 45 degree ramp: below z = x (normal (-1,0,1)/sqrt2 outward) in a box */
    bsp_sweep_set s;
    bsp_sweep_set_init(&s);
    static const double ramp[6][4] = {{-1, 0, 1, 0},  {1, 0, 0, 64},  {0, 1, 0, 64},
                                      {0, -1, 0, 64}, {0, 0, -1, 16}, {-1, 0, 0, 16}};
    assert_int_equal(bsp_sweep_set_add_rows(&s, ramp, 6, BSP_CONTENTS_SOLID), 0);
    bsp_model *m = bsp_sweep_model_build(&s);
    assert_non_null(m);
    bsp_trace tr = trace(m, 10, 0, 30, 10, 0, -10);
    assert_int_equal(tr.status, BSP_OK);
    const bsp_plane *rp = sloped_plane(m);
    double n[3] = {rp->normal[0], rp->normal[1], rp->normal[2]}, d = rp->dist;
    double ds = n[0] * 10 + n[2] * 30 - d, de = n[0] * 10 + n[2] * -10 - d;
    double t_end = ds / (ds - de) - (double)BSP_SKIN / (ds - de);
    assert_true(tr.fraction == (float)t_end);
    assert_true(tr.plane.normal[0] == rp->normal[0] && tr.plane.normal[2] == rp->normal[2]);
    assert_true(tr.plane.normal[0] < 0 && tr.plane.normal[2] > 0);
    /* skin distance from the ramp along its normal */
    double off = n[0] * tr.end[0] + n[1] * tr.end[1] + n[2] * tr.end[2] - d;
    assert_true(fabs(off - BSP_SKIN) < 1e-5);
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end));
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

/* ---- edge cases ------------------------------------------------------------- */

static void test_segment_in_plane(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    /* On the floor's top plane: the front (free) side, like a point there. */
    bsp_trace tr = trace(m, -10, 0, 0, 10, 0, 0);
    assert_true(tr.fraction == 1.0f);
    assert_int_equal(tr.start_solid, 0);
    /* In the ceiling's bottom plane: its front is the ceiling's inside. */
    tr = trace(m, -10, 0, 50, 10, 0, 50);
    assert_int_equal(tr.status, BSP_OK);
    assert_int_equal(tr.start_solid, 1);
    assert_int_equal(tr.all_solid, 1);
    assert_true(tr.fraction == 0.0f);
    assert_true(tr.end[0] == -10.0f && tr.end[2] == 50.0f);
    assert_no_plane(&tr);
    assert_int_equal(tr.contents, BSP_CONTENTS_SOLID);
    /* ...and leaving the ceiling's extent sideways along it */
    tr = trace(m, 60, 0, 50, 80, 0, 50);
    assert_int_equal(tr.start_solid, 1);
    assert_int_equal(tr.all_solid, 0);
    assert_true(tr.fraction == 1.0f);
    bsp_model_free(m);
}

static void test_start_on_plane(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    /* on the floor moving down: blocked at once, end = start, not start_solid */
    bsp_trace tr = trace(m, 1, 2, 0, 1, 2, -5);
    assert_int_equal(tr.start_solid, 0);
    assert_true(tr.fraction == 0.0f);
    assert_true(tr.end[0] == 1.0f && tr.end[1] == 2.0f && tr.end[2] == 0.0f);
    assert_plane(&tr, 0, 0, 1, 0);
    /* on the floor moving up: free */
    tr = trace(m, 1, 2, 0, 1, 2, 5);
    assert_true(tr.fraction == 1.0f);
    assert_int_equal(tr.start_solid, 0);
    /* on the ceiling's bottom (inside by the front rule) moving down: leaves */
    tr = trace(m, 1, 2, 50, 1, 2, 40);
    assert_int_equal(tr.start_solid, 1);
    assert_int_equal(tr.all_solid, 0);
    assert_true(tr.fraction == 1.0f);
    assert_true(tr.end[2] == 40.0f);
    assert_no_plane(&tr);
    bsp_model_free(m);
}

static void test_zero_length(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    bsp_trace tr = trace(m, 5, 5, 5, 5, 5, 5);
    assert_true(tr.fraction == 1.0f);
    assert_int_equal(tr.start_solid, 0);
    assert_true(tr.end[2] == 5.0f);
    tr = trace(m, 5, 5, -5, 5, 5, -5);
    assert_int_equal(tr.start_solid, 1);
    assert_int_equal(tr.all_solid, 1);
    assert_true(tr.fraction == 0.0f);
    assert_int_equal(tr.contents, BSP_CONTENTS_SOLID);
    bsp_model_free(m);
}

static void test_start_in_solid_and_leave(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    /* leaves the floor, no further hit */
    bsp_trace tr = trace(m, 0, 0, -8, 0, 0, 10);
    assert_int_equal(tr.start_solid, 1);
    assert_int_equal(tr.all_solid, 0);
    assert_true(tr.fraction == 1.0f);
    assert_true(tr.end[2] == 10.0f);
    assert_no_plane(&tr);
    assert_int_equal(tr.contents, BSP_CONTENTS_EMPTY);
    /* leaves the floor and hits the ceiling */
    tr = trace(m, 0, 0, -8, 0, 0, 55);
    assert_int_equal(tr.start_solid, 1);
    assert_int_equal(tr.all_solid, 0);
    assert_true(tr.fraction == expect_fraction(58.0 / 63.0, 63.0));
    assert_plane(&tr, 0, 0, -1, -50);
    assert_true(fabsf(tr.end[2] - (50.0f - BSP_SKIN)) < 1e-5f);
    assert_int_equal(tr.contents, BSP_CONTENTS_SOLID);
    /* never leaves */
    tr = trace(m, -30, 0, -8, 30, 0, -1);
    assert_int_equal(tr.start_solid, 1);
    assert_int_equal(tr.all_solid, 1);
    assert_true(tr.fraction == 0.0f);
    assert_true(tr.end[0] == -30.0f && tr.end[2] == -8.0f);
    bsp_model_free(m);
}

static void test_end_in_solid(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    bsp_trace tr = trace(m, 0, 0, 4, 0, 0, -4);
    assert_true(tr.fraction == expect_fraction(0.5, 8.0));
    assert_plane(&tr, 0, 0, 1, 0);
    /* ending exactly on the ceiling's bottom plane is ending in solid */
    tr = trace(m, 0, 0, 40, 0, 0, 50);
    assert_true(tr.fraction < 1.0f);
    assert_true(tr.fraction == expect_fraction(1.0, 10.0));
    assert_plane(&tr, 0, 0, -1, -50);
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end));
    /* ending exactly on the floor's top plane is not */
    tr = trace(m, 0, 0, 10, 0, 0, 0);
    assert_true(tr.fraction == 1.0f);
    bsp_model_free(m);
}

static void test_grazing_edge_and_vertex(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    /* through the floor's top edge x = 64, z = 0 (free by the front rule) */
    bsp_trace tr = trace(m, 60, 0, 4, 68, 0, -4);
    assert_true(tr.fraction == 1.0f);
    /* through its bottom edge x = -64, z = -16 (a solid point, but only one) */
    tr = trace(m, -68, 0, -12, -60, 0, -20);
    assert_true(tr.fraction == 1.0f);
    assert_int_equal(tr.start_solid, 0);
    /* through the bottom vertex (-64, -64, -16) */
    tr = trace(m, -68, -68, -12, -60, -60, -20);
    assert_true(tr.fraction == 1.0f);
    /* ...but ending on that vertex is ending in solid */
    tr = trace(m, -68, -68, -12, -64, -64, -16);
    assert_true(tr.fraction < 1.0f);
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end));
    /* running along the bottom edge line enters the brush through y = -64 */
    tr = trace(m, -64, -100, -16, -64, 0, -16);
    assert_true(tr.fraction == expect_fraction(36.0 / 100.0, 100.0));
    assert_plane(&tr, 0, -1, 0, 64);
    /* along the top edge line it never enters */
    tr = trace(m, 64, -100, 0, 64, 100, 0);
    assert_true(tr.fraction == 1.0f);
    bsp_model_free(m);
}

static void test_coplanar_faces_meeting(void **state)
{
    (void)state;
    /* a floor made of two boxes meeting at x = 0, and a wall on top of the
     * seam's right half */
    bsp_sweep_set s;
    bsp_sweep_set_init(&s);
    add_box(&s, -64, -64, -16, 0, 64, 0, BSP_CONTENTS_SOLID);
    add_box(&s, 0, -64, -16, 64, 64, 0, BSP_CONTENTS_SOLID);
    bsp_model *m = bsp_sweep_model_build(&s);
    assert_non_null(m);
    /* straight down the seam */
    bsp_trace tr = trace(m, 0, 0, 10, 0, 0, -10);
    assert_true(tr.fraction == expect_fraction(0.5, 20.0));
    assert_plane(&tr, 0, 0, 1, 0);
    /* down the seam inside the seam plane, at a slant along y */
    tr = trace(m, 0, -10, 10, 0, 10, -10);
    assert_true(tr.fraction == expect_fraction(0.5, 20.0));
    assert_plane(&tr, 0, 0, 1, 0);
    /* a shallow dive across the seam hits the top, not the seam */
    tr = trace(m, -8, 3, 0.02f, 8.5f, 3, -0.02f);
    assert_true(tr.fraction == 0.0f); /* starts within the skin: stays */
    assert_plane(&tr, 0, 0, 1, 0);
    /* exactly through the seam's top edge the entry is on an edge of the
     * tree's cells: the plane is one of the two planes meeting there */
    tr = trace(m, -8, 3, 0.02f, 8, 3, -0.02f);
    assert_true(tr.fraction < 1.0f);
    assert_true((tr.plane.normal[2] == 1.0f && tr.plane.dist == 0.0f) ||
                (tr.plane.normal[0] == -1.0f && tr.plane.dist == 0.0f));
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end));
    tr = trace(m, -8, 3, 4, 4, 3, -4);
    assert_true(tr.fraction == expect_fraction(0.5, 8.0));
    assert_plane(&tr, 0, 0, 1, 0);
    /* inside, from one box into the other: solid all the way */
    tr = trace(m, -10, 0, -8, 10, 0, -8);
    assert_int_equal(tr.all_solid, 1);
    /* up out of the seam */
    tr = trace(m, 0, 0, -8, 0, 0, 8);
    assert_int_equal(tr.start_solid, 1);
    assert_int_equal(tr.all_solid, 0);
    assert_true(tr.fraction == 1.0f);
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

static void test_large_coordinates(void **state)
{
    (void)state;
    bsp_sweep_set s;
    bsp_sweep_set_init(&s);
    add_box(&s, 65000, -65600, -65600, 66000, -65500, -65536, BSP_CONTENTS_SOLID);
    add_box(&s, 65536, -65600, -65536, 65600, -65500, -65000, BSP_CONTENTS_SOLID);
    bsp_model *m = bsp_sweep_model_build(&s);
    assert_non_null(m);
    /* down onto the floor at z = -65536 */
    bsp_trace tr = trace(m, 65530, -65550, -65500, 65530, -65550, -65550);
    assert_int_equal(tr.status, BSP_OK);
    assert_true(tr.fraction < 1.0f);
    assert_plane(&tr, 0, 0, 1, -65536);
    float off = tr.end[2] - -65536.0f;
    assert_true(off > 0 && off <= BSP_SKIN_MAX);
    assert_true(tr.end[2] == -65536.0f + BSP_SKIN);
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end));
    /* along x into the wall at x = 65536 */
    tr = trace(m, 65400, -65550, -65520, 65550, -65550, -65520);
    assert_true(tr.fraction < 1.0f);
    assert_plane(&tr, -1, 0, 0, -65536);
    assert_true(tr.end[0] == 65536.0f - BSP_SKIN);
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end));
    /* a diagonal into the corner */
    tr = trace(m, 65500.1f, -65550, -65500.3f, 65560.7f, -65550, -65560.9f);
    assert_true(tr.fraction < 1.0f);
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end));
    float along = -(tr.plane.normal[0] * tr.end[0] + tr.plane.normal[1] * tr.end[1] +
                    tr.plane.normal[2] * tr.end[2] - tr.plane.dist);
    assert_true(-along > 0 && -along <= BSP_SKIN_MAX);
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

static void test_skin_option_and_mask(void **state)
{
    (void)state;
    bsp_sweep_set s;
    bsp_sweep_set_init(&s);
    add_box(&s, -64, -64, -16, 64, 64, 0, BSP_CONTENTS_SOLID);
    add_box(&s, -64, -64, 50, 64, 64, 60, BSP_CONTENTS_SOLID);
    add_box(&s, -64, -64, 10, 64, 64, 20, BSP_CONTENTS_WATER);
    bsp_model *m = bsp_sweep_model_build(&s);
    assert_non_null(m);
    const float a[3] = {0, 0, 30}, b[3] = {0, 0, -10}, c[3] = {0, 0, 40}, d[3] = {0, 0, 55};
    bsp_trace_options o = bsp_default_trace_options();
    assert_true(o.skin == BSP_SKIN);
    assert_int_equal(o.blocking, BSP_BLOCK_DEFAULT);
    /* water does not block by default */
    bsp_trace tr = bsp_trace_line_ex(m, bsp_sweep_hull0(m), a, b, &o);
    assert_true(tr.fraction == expect_fraction(0.75, 40.0));
    assert_plane(&tr, 0, 0, 1, 0);
    /* skin 0: the end is on the floor plane, which is outside */
    o.skin = 0;
    tr = bsp_trace_line_ex(m, bsp_sweep_hull0(m), a, b, &o);
    assert_true(tr.fraction == 0.75f);
    assert_true(tr.end[2] == 0.0f);
    /* skin 0 into the ceiling: the plane itself is inside, so the end backs off */
    tr = bsp_trace_line_ex(m, bsp_sweep_hull0(m), c, d, &o);
    assert_true(tr.fraction < 2.0f / 3.0f);
    assert_true(tr.end[2] < 50.0f && tr.end[2] > 50.0f - BSP_SKIN_MAX);
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end));
    /* the largest skin */
    o.skin = BSP_SKIN_MAX;
    tr = bsp_trace_line_ex(m, bsp_sweep_hull0(m), a, b, &o);
    assert_true(tr.fraction == (float)(0.75 - (double)BSP_SKIN_MAX / 40.0));
    /* water as the only blocking contents: stops at its top */
    o.skin = BSP_SKIN;
    o.blocking = BSP_CONTENTS_BIT(BSP_CONTENTS_WATER);
    tr = bsp_trace_line_ex(m, bsp_sweep_hull0(m), a, b, &o);
    assert_true(tr.fraction == expect_fraction(0.25, 40.0));
    assert_int_equal(tr.contents, BSP_CONTENTS_WATER);
    assert_plane(&tr, 0, 0, 1, 20);
    /* nothing blocks */
    o.blocking = 0;
    tr = bsp_trace_line_ex(m, bsp_sweep_hull0(m), a, b, &o);
    assert_true(tr.fraction == 1.0f);
    /* skins out of range */
    o = bsp_default_trace_options();
    o.skin = -0.001f;
    assert_int_equal(bsp_trace_line_ex(m, bsp_sweep_hull0(m), a, b, &o).status, BSP_ERR_RANGE);
    o.skin = BSP_SKIN_MAX * 1.01f;
    assert_int_equal(bsp_trace_line_ex(m, bsp_sweep_hull0(m), a, b, &o).status, BSP_ERR_RANGE);
    o.skin = NAN;
    assert_int_equal(bsp_trace_line_ex(m, bsp_sweep_hull0(m), a, b, &o).status, BSP_ERR_RANGE);
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

static void test_grazing_approach_stays_at_start(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    /* closer to the floor than the skin and diving: no progress */
    bsp_trace tr = trace(m, 0, 0, 0.01f, 40, 0, -0.01f);
    assert_true(tr.fraction == 0.0f);
    assert_true(tr.end[0] == 0.0f && tr.end[2] == 0.01f);
    assert_plane(&tr, 0, 0, 1, 0);
    assert_int_equal(tr.start_solid, 0);
    bsp_model_free(m);
}

/* The edge cases again with segments long enough for the walk's
 * piece-end test (longer than 128 units). */
static void test_edge_cases_long_segments(void **state)
{
    (void)state;
    bsp_sweep_set s;
    bsp_sweep_set_init(&s);
    add_box(&s, -2000, -2000, -16, 2000, 2000, 0, BSP_CONTENTS_SOLID);
    add_box(&s, -2000, -2000, 50, 2000, 2000, 60, BSP_CONTENTS_SOLID);
    bsp_model *m = bsp_sweep_model_build(&s);
    assert_non_null(m);
    /* in the floor's plane: free; in the ceiling's: solid */
    bsp_trace tr = trace(m, -1000, 0, 0, 1000, 0, 0);
    assert_true(tr.fraction == 1.0f);
    tr = trace(m, -1000, 0, 50, 1000, 0, 50);
    assert_int_equal(tr.all_solid, 1);
    /* starting on the floor, diving: stays; rising: free */
    tr = trace(m, 0, 0, 0, 500, 0, -300);
    assert_true(tr.fraction == 0.0f);
    assert_int_equal(tr.start_solid, 0);
    assert_plane(&tr, 0, 0, 1, 0);
    tr = trace(m, 0, 0, 0, 500, 0, 40);
    assert_true(tr.fraction == 1.0f);
    /* start in solid and leave, then hit the ceiling */
    tr = trace(m, 0, 0, -8, 300, 0, 55);
    assert_int_equal(tr.start_solid, 1);
    assert_int_equal(tr.all_solid, 0);
    assert_plane(&tr, 0, 0, -1, -50);
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end));
    /* ending exactly on the ceiling's plane is a hit */
    tr = trace(m, -300, 0, 10, 300, 0, 50);
    assert_true(tr.fraction < 1.0f);
    assert_plane(&tr, 0, 0, -1, -50);
    /* through the floor's bottom edge x = -2000, z = -16: one solid point */
    tr = trace(m, -2200, 0, 184, -1800, 0, -216);
    assert_true(tr.fraction == 1.0f);
    /* ...ending on it is a hit */
    tr = trace(m, -2200, 0, 184, -2000, 0, -16);
    assert_true(tr.fraction < 1.0f);
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end));
    /* along the bottom edge line: enters through y = -2000 */
    tr = trace(m, -2000, -2500, -16, -2000, 0, -16);
    assert_true(tr.fraction == expect_fraction(500.0 / 2500.0, 2500.0));
    assert_plane(&tr, 0, -1, 0, 2000);
    /* straight down from high above */
    tr = trace(m, 7, 9, 49, 7, 9, -300);
    assert_true(tr.fraction == expect_fraction(49.0 / 349.0, 349.0));
    assert_plane(&tr, 0, 0, 1, 0);
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

/* A long sweep whose last piece is cut off at fraction 1.0f by one plane
 * (x = 0, crossed 1e-4 before the end, 10,000 units from the start) and
 * then meets a plane that start and end are both behind (y = 0, the end
 * 0.0012 behind it, the start 67,692): the piece's rounded start distance
 * -67692 + 1 * 67692 is 0, the front, where both ends are on the back. The
 * end's region {x >= 0, y < 0} is solid; the sweep enters it through
 * x = 0. Before the fix the last piece went to the front and the sweep
 * reported no hit with its end in solid. */
static void test_long_sweep_end_follows_end_side(void **state)
{
    (void)state;
    const bsp_dplane planes[2] = {{{1, 0, 0}, 0}, {{0, 1, 0}, 0}};
    const bsp_cnode nodes[2] = {{0, {1, BSP_CONTENTS_EMPTY}},
                                {1, {BSP_CONTENTS_EMPTY, BSP_CONTENTS_SOLID}}};
    bsp_error err;
    bsp_model *m = bsp_synth_tree_model(planes, 2, nodes, 2, 0, &err);
    assert_non_null(m);
    const bsp_hull *h = bsp_model_hull(m, 0, 0);
    const float s[3] = {-10000.0f, -67692.0f, 0.0f}, e[3] = {1e-4f, -0.0012f, 0.0f};
    assert_int_equal(bsp_point_contents(m, h, e), BSP_CONTENTS_SOLID);
    bsp_trace tr = bsp_trace_line(m, h, s, e);
    assert_int_equal(tr.status, BSP_OK);
    assert_int_equal(tr.start_solid, 0);
    assert_true(tr.fraction < 1.0f);
    assert_plane(&tr, -1, 0, 0, 0);
    assert_int_equal(bsp_point_contents(m, h, tr.end), BSP_CONTENTS_EMPTY);
    /* the same backwards leaves the solid at once */
    tr = bsp_trace_line(m, h, e, s);
    assert_int_equal(tr.start_solid, 1);
    assert_int_equal(tr.all_solid, 0);
    assert_true(tr.fraction == 1.0f);
    bsp_model_free(m);
}

/* The same on E1M1 as the tool compiles it (a reported reproduction): the
 * player-sized hull 2, an end 5 float steps behind y = 2864 and a start
 * 67,693 units away. */
static void test_e1m1_long_sweep_near_plane(void **state)
{
    (void)state;
    bsp_model *m = bsp_test_compile_file("data/e1m1.map");
    assert_non_null(m);
    const bsp_hull *h = bsp_model_hull(m, 0, 2);
    const float s[3] = {-72278.5625f, -64828.9219f, -56529.9805f};
    const float e[3] = {-640.0f, 2863.99878f, 198.005127f};
    assert_int_equal(bsp_point_contents(m, h, e), BSP_CONTENTS_SOLID);
    bsp_trace tr = bsp_trace_line(m, h, s, e);
    assert_int_equal(tr.status, BSP_OK);
    assert_int_equal(tr.start_solid, 0);
    assert_true(tr.fraction < 1.0f);
    assert_int_equal(bsp_point_contents(m, h, tr.end), BSP_CONTENTS_EMPTY);
    bsp_model_free(m);
}

/* ---- errors ---------------------------------------------------------------- */

static void assert_failed(const bsp_trace *tr, int status, const float *start)
{
    assert_int_equal(tr->status, status);
    assert_true(tr->fraction == 0.0f);
    if (start)
        assert_memory_equal(tr->end, start, sizeof tr->end);
    assert_no_plane(tr);
    assert_int_equal(tr->start_solid, 0);
    assert_int_equal(tr->all_solid, 0);
}

static void test_bad_input(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    const float a[3] = {0, 0, 10}, b[3] = {0, 0, -10};
    const float nan3[3] = {0, NAN, 0}, inf3[3] = {INFINITY, 0, 0}, big[3] = {0, 0, 131073};
    bsp_trace tr = bsp_trace_line(NULL, bsp_sweep_hull0(m), a, b);
    assert_failed(&tr, BSP_ERR_ARGUMENT, a);
    tr = bsp_trace_line(m, NULL, a, b);
    assert_failed(&tr, BSP_ERR_ARGUMENT, a);
    tr = bsp_trace_line(m, bsp_sweep_hull0(m), NULL, b);
    assert_failed(&tr, BSP_ERR_ARGUMENT, zero3);
    tr = bsp_trace_line(m, bsp_sweep_hull0(m), a, NULL);
    assert_failed(&tr, BSP_ERR_ARGUMENT, a);
    tr = bsp_trace_line(m, bsp_sweep_hull0(m), nan3, b);
    assert_int_equal(tr.status, BSP_ERR_NONFINITE);
    assert_true(tr.fraction == 0.0f && isnan(tr.end[1]));
    tr = bsp_trace_line(m, bsp_sweep_hull0(m), a, nan3);
    assert_failed(&tr, BSP_ERR_NONFINITE, a);
    tr = bsp_trace_line(m, bsp_sweep_hull0(m), a, inf3);
    assert_failed(&tr, BSP_ERR_NONFINITE, a);
    tr = bsp_trace_line(m, bsp_sweep_hull0(m), a, big);
    assert_failed(&tr, BSP_ERR_RANGE, a);
    const float edge[3] = {0, 0, BSP_MAX_COORD};
    tr = bsp_trace_line(m, bsp_sweep_hull0(m), a, edge);
    assert_int_equal(tr.status, BSP_OK);
    /* a hull that is not the model's own (a copy) */
    bsp_hull copy = m->hulls[0];
    tr = bsp_trace_line(m, &copy, a, b);
    assert_failed(&tr, BSP_ERR_ARGUMENT, a);
    /* a hull claiming more depth than the stack holds */
    bsp_hull *h = (bsp_hull *)&m->hulls[0];
    uint32_t depth = h->depth;
    h->depth = BSP_MAX_DEPTH + 1;
    tr = bsp_trace_line(m, h, a, b);
    assert_failed(&tr, BSP_ERR_DEPTH, a);
    h->depth = BSP_MAX_DEPTH;
    assert_int_equal(bsp_trace_line(m, h, a, b).status, BSP_OK);
    h->depth = depth;
    bsp_model_free(m);
}

/* A chain of nested crossings deeper than the stack, in a hull whose stored
 * depth lies: the walk reports it instead of overflowing. */
static void test_lying_depth_cannot_overflow(void **state)
{
    (void)state;
    enum { N = BSP_MAX_DEPTH + 20 };
    static bsp_plane planes[N];
    static bsp_node nodes[N];
    static bsp_qnode qnodes[N];
    static uint8_t types[N];
    for (int i = 0; i < N; i++) {
        planes[i].normal[0] = 1;
        planes[i].normal[1] = planes[i].normal[2] = 0;
        planes[i].dist = (float)(N - i); /* decreasing: the near side nests */
        types[i] = BSP_PLANE_X;
        nodes[i].plane = i;
        nodes[i].child[0] = BSP_CONTENTS_EMPTY;
        nodes[i].child[1] = i + 1 < N ? i + 1 : BSP_CONTENTS_SOLID;
        memcpy(qnodes[i].normal, planes[i].normal, sizeof qnodes[i].normal);
        qnodes[i].dist = planes[i].dist;
        qnodes[i].child[0] = nodes[i].child[0];
        qnodes[i].child[1] = nodes[i].child[1];
        qnodes[i].plane = i;
        qnodes[i].type = BSP_PLANE_X;
    }
    bsp_hull hull;
    memset(&hull, 0, sizeof hull);
    hull.root = 0;
    hull.depth = 10; /* a lie */
    bsp_submodel sub;
    memset(&sub, 0, sizeof sub);
    bsp_model m;
    memset(&m, 0, sizeof m);
    m.num_planes = N;
    m.num_nodes = N;
    m.num_submodels = 1;
    m.num_hulls = 1;
    m.planes = planes;
    m.plane_types = types;
    m.nodes = nodes;
    m.qnodes = qnodes;
    m.hulls = &hull;
    m.submodels = &sub;
    const float a[3] = {0.5f, 0, 0}, b[3] = {N + 10.0f, 0, 0};
    bsp_trace tr = bsp_trace_line(&m, &hull, a, b);
    assert_failed(&tr, BSP_ERR_DEPTH, a);
    /* without the inlined nodes the model is refused */
    m.qnodes = NULL;
    tr = bsp_trace_line(&m, &hull, a, b);
    assert_failed(&tr, BSP_ERR_ARGUMENT, a);
    m.qnodes = qnodes;
    /* a segment crossing fewer planes than the stack holds works */
    const float c[3] = {N - 100.5f, 0, 0};
    tr = bsp_trace_line(&m, &hull, c, b);
    assert_int_equal(tr.status, BSP_OK);
    assert_true(tr.fraction == 1.0f);
    /* and a hit: from the free front of the root down into the solid end */
    const float d[3] = {0.25f, 0, 0};
    tr = bsp_trace_line(&m, &hull, c, d);
    assert_int_equal(tr.status, BSP_OK);
    assert_int_equal(tr.start_solid, 0);
    assert_true(tr.fraction < 1.0f);
    assert_plane(&tr, 1, 0, 0, 1);
    assert_true(tr.end[0] == (float)(1.0 + BSP_SKIN) || fabsf(tr.end[0] - (1 + BSP_SKIN)) < 1e-5f);
}

static void test_single_leaf_hulls(void **state)
{
    (void)state;
    bsp_hull hulls[2];
    memset(hulls, 0, sizeof hulls);
    hulls[0].root = BSP_CONTENTS_EMPTY;
    hulls[1].root = BSP_CONTENTS_SOLID;
    bsp_submodel sub;
    memset(&sub, 0, sizeof sub);
    bsp_model m;
    memset(&m, 0, sizeof m);
    m.num_submodels = 1;
    m.num_hulls = 2;
    m.hulls = hulls;
    m.submodels = &sub;
    const float a[3] = {1, 2, 3}, b[3] = {4, 5, 6};
    bsp_trace tr = bsp_trace_line(&m, &hulls[0], a, b);
    assert_int_equal(tr.status, BSP_OK);
    assert_true(tr.fraction == 1.0f);
    assert_memory_equal(tr.end, b, sizeof b);
    tr = bsp_trace_line(&m, &hulls[1], a, b);
    assert_int_equal(tr.all_solid, 1);
    assert_true(tr.fraction == 0.0f);
    assert_memory_equal(tr.end, a, sizeof a);
    /* the batch gives each segment the same */
    for (int k = 0; k < 2; k++) {
        bsp_trace out;
        bsp_trace_line_many(&m, &hulls[k], a, b, 1, &out);
        tr = bsp_trace_line(&m, &hulls[k], a, b);
        assert_memory_equal(&out, &tr, sizeof tr);
    }
}

/* ---- box sweeps ------------------------------------------------------------ */

static const float player_mins[3] = {-16, -16, -24}, player_maxs[3] = {16, 16, 32};

/* A floor [-64,64]^2 x [-16,0] and a ceiling at [100,110] with a point
 * hull and a player hull. */
static bsp_model *two_hulls(bsp_sweep_set *s, bsp_sweep_set *x)
{
    bsp_sweep_set_init(s);
    add_box(s, -64, -64, -16, 64, 64, 0, BSP_CONTENTS_SOLID);
    add_box(s, -64, -64, 100, 64, 64, 110, BSP_CONTENTS_SOLID);
    bsp_sweep_set_init(x);
    assert_int_equal(bsp_sweep_set_expand(s, player_mins, player_maxs, x), 0);
    bsp_model *m = bsp_sweep_model_build_box(s, x, player_mins, player_maxs);
    assert_non_null(m);
    return m;
}

static void test_trace_box(void **state)
{
    (void)state;
    bsp_sweep_set s, x;
    bsp_model *m = two_hulls(&s, &x);
    const float a[3] = {10, 0, 40}, b[3] = {10, 0, 0};
    /* the player's origin stops 24 + skin above the floor */
    bsp_trace tr = bsp_trace_box(m, 0, player_mins, player_maxs, a, b);
    assert_int_equal(tr.status, BSP_OK);
    assert_true(tr.fraction == expect_fraction(16.0 / 40.0, 40.0));
    assert_true(fabsf(tr.end[2] - (24 + BSP_SKIN)) < 1e-5f);
    assert_plane(&tr, 0, 0, 1, 24);
    /* the same as a line through the hull itself */
    bsp_trace line = bsp_trace_line(m, &m->hulls[1], a, b);
    assert_memory_equal(&tr, &line, sizeof tr);
    /* the box's top reaches the ceiling: origin stops 32 + skin below it */
    const float up[3] = {10, 0, 90};
    tr = bsp_trace_box(m, 0, player_mins, player_maxs, a, up);
    assert_true(tr.fraction == expect_fraction(28.0 / 50.0, 50.0));
    assert_plane(&tr, 0, 0, -1, -68);
    /* past the floor's side the box clears its top edge by the box size */
    const float c[3] = {70, 0, 10}, d[3] = {90, 0, 10};
    tr = bsp_trace_box(m, 0, player_mins, player_maxs, d, c);
    assert_true(tr.fraction < 1.0f);
    assert_plane(&tr, 1, 0, 0, 80);
    /* a zero box is the point hull */
    tr = bsp_trace_box(m, 0, zero3, zero3, a, b);
    line = bsp_trace_line(m, &m->hulls[0], a, b);
    assert_memory_equal(&tr, &line, sizeof tr);
    bsp_model_free(m);
    bsp_sweep_set_free(&x);
    bsp_sweep_set_free(&s);
}

static void test_trace_box_near_match(void **state)
{
    (void)state;
    bsp_sweep_set s, x;
    bsp_model *m = two_hulls(&s, &x);
    /* a box within the lookup tolerance: placed with its mins corner on the
     * hull box's (origin + mins = point + hull mins) */
    const float mins[3] = {-16.0005f, -16, -24.0005f}, maxs[3] = {16, 16.0005f, 32};
    const float a[3] = {10, 0, 40}, b[3] = {10, 0, 0};
    bsp_trace tr = bsp_trace_box(m, 0, mins, maxs, a, b);
    assert_int_equal(tr.status, BSP_OK);
    float off[3] = {mins[0] - player_mins[0], 0, mins[2] - player_mins[2]};
    const float as[3] = {a[0] + off[0], a[1], a[2] + off[2]};
    const float bs[3] = {b[0] + off[0], b[1], b[2] + off[2]};
    bsp_trace line = bsp_trace_line(m, &m->hulls[1], as, bs);
    assert_true(tr.fraction == line.fraction);
    assert_true(tr.end[0] == line.end[0] - off[0]);
    assert_true(tr.end[2] == line.end[2] - off[2]);
    /* the plane as seen by the box's origin: z = 24 + 0.0005 */
    assert_true(tr.plane.normal[2] == 1.0f);
    assert_true(tr.plane.dist == 24.0f - off[2]);
    /* no hit: the end exactly */
    const float c[3] = {10, 0, 30};
    tr = bsp_trace_box(m, 0, mins, maxs, a, c);
    assert_true(tr.fraction == 1.0f);
    assert_memory_equal(tr.end, c, sizeof c);
    bsp_model_free(m);
    bsp_sweep_set_free(&x);
    bsp_sweep_set_free(&s);
}

static void test_trace_box_errors(void **state)
{
    (void)state;
    bsp_sweep_set s, x;
    bsp_model *m = two_hulls(&s, &x);
    const float a[3] = {10, 0, 40}, b[3] = {10, 0, 0};
    const float big_mins[3] = {-32, -32, -24}, big_maxs[3] = {32, 32, 64};
    bsp_trace tr = bsp_trace_box(m, 0, big_mins, big_maxs, a, b);
    assert_failed(&tr, BSP_ERR_NO_HULL, a);
    const float off_mins[3] = {-16.002f, -16, -24};
    tr = bsp_trace_box(m, 0, off_mins, player_maxs, a, b);
    assert_failed(&tr, BSP_ERR_NO_HULL, a);
    tr = bsp_trace_box(m, 1, player_mins, player_maxs, a, b);
    assert_failed(&tr, BSP_ERR_RANGE, a);
    tr = bsp_trace_box(m, -1, player_mins, player_maxs, a, b);
    assert_failed(&tr, BSP_ERR_RANGE, a);
    tr = bsp_trace_box(m, 0, player_maxs, player_mins, a, b);
    assert_failed(&tr, BSP_ERR_ARGUMENT, a);
    tr = bsp_trace_box(NULL, 0, player_mins, player_maxs, a, b);
    assert_failed(&tr, BSP_ERR_ARGUMENT, a);
    tr = bsp_trace_box(m, 0, NULL, player_maxs, a, b);
    assert_failed(&tr, BSP_ERR_ARGUMENT, a);
    tr = bsp_trace_box(m, 0, player_mins, player_maxs, a, NULL);
    assert_failed(&tr, BSP_ERR_ARGUMENT, a);
    const float nan3[3] = {NAN, 0, 0};
    tr = bsp_trace_box(m, 0, nan3, player_maxs, a, b);
    assert_failed(&tr, BSP_ERR_NONFINITE, a);
    tr = bsp_trace_box(m, 0, player_mins, player_maxs, a, nan3);
    assert_failed(&tr, BSP_ERR_NONFINITE, a);
    const float far[3] = {0, 0, 2e5f};
    tr = bsp_trace_box(m, 0, player_mins, player_maxs, a, far);
    assert_failed(&tr, BSP_ERR_RANGE, a);
    bsp_model_free(m);
    bsp_sweep_set_free(&x);
    bsp_sweep_set_free(&s);
}

/* ---- bisection ---------------------------------------------------------- */

/* The pull-back of ends reported in another frame: the first free point
 * stepping from t back towards the start, the start itself last, -1 when
 * even that is blocked. */
static int blocked_past_half(const void *ctx, const float p[3])
{
    return p[0] > *(const float *)ctx;
}

static void test_pull_back(void **state)
{
    (void)state;
    const float s[3] = {0, 0, 0}, e[3] = {1, 0, 0};
    float out[3], limit = 0.5f;
    /* from 0.9: 0.9 - 0.9 * 2^-8 ... until below 0.5, at 0.9 - 0.9 / 2 */
    double t = bsp_trace_pull_back(s, e, 0.9, blocked_past_half, &limit, out);
    assert_true(t == 0.45);
    assert_true(out[0] == (float)0.45);
    /* blocked everywhere but the start: the start */
    limit = 0.0f;
    t = bsp_trace_pull_back(s, e, 0.9, blocked_past_half, &limit, out);
    assert_true(t == 0.0);
    assert_memory_equal(out, s, sizeof out);
    /* blocked everywhere */
    limit = -1.0f;
    assert_true(bsp_trace_pull_back(s, e, 0.9, blocked_past_half, &limit, out) == -1.0);
}

/* A near-match box that starts and stays in solid reports the start as
 * given, not moved by the offset; one whose end is past the limit is out
 * of range, reported with the start as given. */
static void test_trace_box_near_match_solid_and_range(void **state)
{
    (void)state;
    bsp_sweep_set s, x;
    bsp_model *m = two_hulls(&s, &x);
    const float mins[3] = {-16.0005f, -16, -24}, maxs[3] = {16, 16, 32};
    const float a[3] = {0, 0, -8}, b[3] = {5, 0, -9};
    bsp_trace tr = bsp_trace_box(m, 0, mins, maxs, a, b);
    assert_int_equal(tr.status, BSP_OK);
    assert_int_equal(tr.all_solid, 1);
    assert_memory_equal(tr.end, a, sizeof tr.end);
    const float far[3] = {BSP_MAX_COORD, 0, 10};
    tr = bsp_trace_box(m, 0, mins, maxs, a, far);
    assert_int_equal(tr.status, BSP_OK);
    const float past[3] = {nextafterf(-BSP_MAX_COORD, -INFINITY), 0, 10};
    tr = bsp_trace_box(m, 0, mins, maxs, a, past);
    assert_int_equal(tr.status, BSP_ERR_RANGE);
    assert_memory_equal(tr.end, a, sizeof tr.end);
    /* each coordinate of each input checked */
    for (int k = 0; k < 3; k++) {
        float bad[3] = {0, 0, 0};
        bad[k] = NAN;
        assert_int_equal(bsp_trace_box(m, 0, bad, maxs, a, b).status, BSP_ERR_NONFINITE);
        assert_int_equal(bsp_trace_box(m, 0, mins, bad, a, b).status, BSP_ERR_NONFINITE);
        assert_int_equal(bsp_trace_box(m, 0, mins, maxs, bad, b).status, BSP_ERR_NONFINITE);
        assert_int_equal(bsp_trace_box(m, 0, mins, maxs, a, bad).status, BSP_ERR_NONFINITE);
        float inv[3] = {maxs[0], maxs[1], maxs[2]};
        inv[k] = mins[k] - 1;
        assert_int_equal(bsp_trace_box(m, 0, mins, inv, a, b).status, BSP_ERR_ARGUMENT);
    }
    bsp_model_free(m);
    bsp_sweep_set_free(&x);
    bsp_sweep_set_free(&s);
}

/* A model assembled by hand without qnodes is refused by the sweeps and
 * bisection (their walks need them), not walked another way. */
static void test_trace_needs_qnodes(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    bsp_model bare = *m;
    bare.qnodes = NULL;
    const bsp_hull *h = bsp_model_hull(&bare, 0, 0);
    const float a[3] = {0, 0, 10}, b[3] = {0, 0, -10};
    assert_int_equal(bsp_trace_line(&bare, h, a, b).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_bisect(&bare, h, a, b, 8).status, BSP_ERR_ARGUMENT);
    bsp_model_free(m);
}

static void test_bisect(void **state)
{
    (void)state;
    bsp_model *m = floor_ceiling();
    const bsp_hull *h = bsp_sweep_hull0(m);
    const float a[3] = {0, 0, 10}, b[3] = {0, 0, -6}, up[3] = {0, 0, 40};
    /* end free: no hit after one probe */
    bsp_bisect_result r = bsp_bisect(m, h, a, up, 8);
    assert_int_equal(r.status, BSP_OK);
    assert_int_equal(r.hit, 0);
    assert_true(r.fraction == 1.0f);
    assert_int_equal(r.probes, 1);
    assert_memory_equal(r.end, up, sizeof up);
    /* into the floor at 10/16 of the way; probes z = 2 free, -2 solid,
     * 0 free (on the floor's plane), -1 solid */
    r = bsp_bisect(m, h, a, b, 4);
    assert_int_equal(r.hit, 1);
    assert_int_equal(r.probes, 5);
    assert_true(r.fraction == 0.625f);
    assert_true(r.end[2] == 0.0f);
    r = bsp_bisect(m, h, a, b, 0);
    assert_int_equal(r.hit, 1);
    assert_true(r.fraction == 0.0f);
    assert_memory_equal(r.end, a, sizeof a);
    assert_int_equal(r.probes, 1);
    r = bsp_bisect(m, h, a, b, 16);
    assert_int_equal(r.probes, 17);
    assert_true(r.fraction <= 0.625f && r.fraction > 0.625f - 1.0f / 65536);
    assert_false(bsp_sweep_blocked(m, h, r.end));
    /* the start is not probed: from inside the floor out, the end is free */
    r = bsp_bisect(m, h, b, a, 8);
    assert_int_equal(r.hit, 0);
    assert_true(r.fraction == 1.0f);
    /* inside the floor all along: every probe solid, fraction 0 at the start */
    const float c[3] = {5, 0, -2};
    r = bsp_bisect(m, h, b, c, 6);
    assert_int_equal(r.hit, 1);
    assert_int_equal(r.probes, 7);
    assert_true(r.fraction == 0.0f);
    assert_memory_equal(r.end, b, sizeof b);
    /* from the floor up into the ceiling: a free point between is found */
    const float d[3] = {0, 0, 55};
    r = bsp_bisect(m, h, b, d, 8);
    assert_int_equal(r.hit, 1);
    assert_true(r.fraction > 0.0f);
    assert_false(bsp_sweep_blocked(m, h, r.end));
    /* misses the floor entirely when the end is free below it */
    const float below[3] = {0, 0, -30};
    r = bsp_bisect(m, h, a, below, 16);
    assert_int_equal(r.hit, 0);
    /* float resolution ends the halving early: near z = 50 floats are
     * 2^-18 apart, so a unit segment holds about 2^18 points */
    const float e0[3] = {0, 0, 49.5f}, e1[3] = {0, 0, 50.5f};
    r = bsp_bisect(m, h, e0, e1, BSP_BISECT_MAX_DEPTH);
    assert_int_equal(r.hit, 1);
    assert_true(r.probes >= 18 && r.probes <= 21);
    assert_true(r.end[2] == nextafterf(50.0f, 0.0f));
    /* errors */
    assert_int_equal(bsp_bisect(m, h, a, b, -1).status, BSP_ERR_RANGE);
    assert_int_equal(bsp_bisect(m, h, a, b, BSP_BISECT_MAX_DEPTH + 1).status, BSP_ERR_RANGE);
    assert_int_equal(bsp_bisect(m, h, a, b, BSP_BISECT_MAX_DEPTH).status, BSP_OK);
    const float nan3[3] = {NAN, 0, 0};
    r = bsp_bisect(m, h, a, nan3, 4);
    assert_int_equal(r.status, BSP_ERR_NONFINITE);
    assert_memory_equal(r.end, a, sizeof a);
    assert_int_equal(bsp_bisect(NULL, h, a, b, 4).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_bisect(m, h, NULL, b, 4).status, BSP_ERR_ARGUMENT);
    const float far[3] = {0, 0, -2e5f};
    assert_int_equal(bsp_bisect(m, h, a, far, 4).status, BSP_ERR_RANGE);
    bsp_model_free(m);
}

/* ---- random brushes against brute force ------------------------------------- */

/* A random convex brush: a box, rotated about a random axis, or a box cut by
 * a few random planes. */
static void random_brush(bsp_test_rng *r, bsp_sweep_set *s, int contents)
{
    double c[3], ext[3];
    for (int a = 0; a < 3; a++) {
        c[a] = bsp_test_rng_uniform(r, -200, 200);
        ext[a] = bsp_test_rng_uniform(r, 1, 60);
    }
    int kind = bsp_test_rng_int(r, 0, 2);
    if (kind == 0) {
        double lo[3], hi[3];
        for (int a = 0; a < 3; a++) {
            lo[a] = floor(c[a] - ext[a]);
            hi[a] = floor(c[a] + ext[a]) + 1;
        }
        bsp_sweep_set_add_box(s, lo, hi, contents);
        return;
    }
    /* rotated box: an orthonormal frame from a random rotation */
    double ang = bsp_test_rng_uniform(r, 0, 3.14159265358979);
    double ax[3] = {bsp_test_rng_uniform(r, -1, 1), bsp_test_rng_uniform(r, -1, 1),
                    bsp_test_rng_uniform(r, -1, 1)};
    double len = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]) + 1e-9;
    for (int a = 0; a < 3; a++)
        ax[a] /= len;
    double cs = cos(ang), sn = sin(ang), R[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            R[i][j] = (i == j ? cs : 0) + (1 - cs) * ax[i] * ax[j];
        }
    R[0][1] -= sn * ax[2], R[0][2] += sn * ax[1];
    R[1][0] += sn * ax[2], R[1][2] -= sn * ax[0];
    R[2][0] -= sn * ax[1], R[2][1] += sn * ax[0];
    bsp_sweep_plane p[10];
    int n = 0;
    for (int a = 0; a < 3; a++)
        for (int sg = -1; sg <= 1; sg += 2) {
            for (int k = 0; k < 3; k++)
                p[n].normal[k] = sg * R[k][a];
            p[n].dist = p[n].normal[0] * c[0] + p[n].normal[1] * c[1] + p[n].normal[2] * c[2] +
                        ext[a];
            n++;
        }
    if (kind == 2) {
        int cuts = bsp_test_rng_int(r, 1, 4);
        for (int q = 0; q < cuts; q++) {
            double d[3] = {bsp_test_rng_uniform(r, -1, 1), bsp_test_rng_uniform(r, -1, 1),
                           bsp_test_rng_uniform(r, -1, 1)};
            double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) + 1e-9;
            for (int k = 0; k < 3; k++)
                p[n].normal[k] = d[k] / l;
            double rad = fmin(ext[0], fmin(ext[1], ext[2]));
            p[n].dist = p[n].normal[0] * c[0] + p[n].normal[1] * c[1] + p[n].normal[2] * c[2] +
                        bsp_test_rng_uniform(r, 0.3, 1.0) * rad;
            n++;
        }
    }
    bsp_sweep_set_add(s, p, n, contents);
}

static void random_point(bsp_test_rng *r, float p[3])
{
    for (int a = 0; a < 3; a++)
        p[a] = (float)bsp_test_rng_uniform(r, -230, 230);
}

/* A random segment from a random point: to another random point or, as
 * often, a short hop of up to 40 units. */
static void random_segment(bsp_test_rng *r, float a[3], float b[3])
{
    random_point(r, a);
    if (bsp_test_rng_int(r, 0, 1)) {
        random_point(r, b);
    } else {
        double l = bsp_test_rng_uniform(r, 0.1, 40);
        for (int k = 0; k < 3; k++)
            b[k] = a[k] + (float)(l * bsp_test_rng_uniform(r, -1, 1));
    }
}

/* Counts of what check_against_brute saw, so tests can insist that their
 * seeds exercise each case. */
static int stat_hits, stat_planes, stat_solid;

/* Checks one trace against brute force (tests/support/brute_check.c);
 * returns 0 and prints on failure. */
static int check_against_brute(const bsp_model *m, const bsp_hull *h, const bsp_sweep_set *s,
                               const float a[3], const float b[3], double tol, uint64_t seed,
                               int i)
{
    bsp_check_counts c = {0, 0, 0, 0, 0, 0};
    char msg[768];
    const char *why = bsp_check_trace(m, h, s, a, b, tol, &c, msg, sizeof msg);
    stat_hits += (int)c.hits;
    stat_planes += (int)c.planes;
    stat_solid += (int)c.started;
    if (why) {
        printf("seed %llu segment %d: %s\n", (unsigned long long)seed, i, why);
        return 0;
    }
    return 1;
}

static void test_random_brushes_point_hull(void **state)
{
    (void)state;
    const uint64_t seeds[] = {1, 2, 3, 77, 2024};
    for (size_t si = 0; si < sizeof seeds / sizeof seeds[0]; si++) {
        bsp_test_rng r;
        bsp_test_rng_seed(&r, seeds[si]);
        bsp_sweep_set s;
        bsp_sweep_set_init(&s);
        static const int kinds[] = {BSP_CONTENTS_SOLID, BSP_CONTENTS_SOLID, BSP_CONTENTS_SOLID,
                                     BSP_CONTENTS_WATER, BSP_CONTENTS_SKY, BSP_CONTENTS_LAVA};
        for (int b = 0; b < 16; b++)
            random_brush(&r, &s, kinds[bsp_test_rng_int(&r, 0, 5)]);
        bsp_model *m = bsp_sweep_model_build(&s);
        assert_non_null(m);
        stat_hits = stat_planes = stat_solid = 0;
        int ok = 1;
        for (int i = 0; i < 4000 && ok; i++) {
            float a[3], b[3];
            random_segment(&r, a, b);
            ok = check_against_brute(m, bsp_sweep_hull0(m), &s, a, b, 1e-3, seeds[si], i);
        }
        assert_true(ok);
        /* the seeds give enough of each case to mean something */
        assert_true(stat_hits > 250 && stat_planes > 200 && stat_solid > 40);
        bsp_model_free(m);
        bsp_sweep_set_free(&s);
    }
}

/* The same for the player hull: the random brushes expanded exactly (from
 * their vertices) and built into a hull, swept against brute force over the
 * expanded brushes. This exercises the bevel planes' many slopes. */
static void test_random_brushes_player_hull(void **state)
{
    (void)state;
    const uint64_t seeds[] = {4, 5, 6};
    for (size_t si = 0; si < sizeof seeds / sizeof seeds[0]; si++) {
        bsp_test_rng r;
        bsp_test_rng_seed(&r, seeds[si]);
        bsp_sweep_set s, x;
        bsp_sweep_set_init(&s);
        bsp_sweep_set_init(&x);
        for (int b = 0; b < 8; b++)
            random_brush(&r, &s, BSP_CONTENTS_SOLID);
        assert_int_equal(bsp_sweep_set_expand(&s, player_mins, player_maxs, &x), 0);
        bsp_model *m = bsp_sweep_model_build_box(&s, &x, player_mins, player_maxs);
        assert_non_null(m);
        stat_hits = stat_planes = stat_solid = 0;
        int ok = 1;
        for (int i = 0; i < 3000 && ok; i++) {
            float a[3], b[3];
            random_segment(&r, a, b);
            ok = check_against_brute(m, &m->hulls[1], &x, a, b, 1e-3, seeds[si], i);
        }
        assert_true(ok);
        assert_true(stat_hits > 250 && stat_planes > 200 && stat_solid > 40);
        bsp_model_free(m);
        bsp_sweep_set_free(&x);
        bsp_sweep_set_free(&s);
    }
}

/* ---- compiled levels against brute force ------------------------------------ */

/* A compiled .map with the brute-force brush sets of its world: the point
 * hull's brushes and the player box's exact expansions. */
typedef struct level {
    bsp_model *m;
    bsp_brute *brute;
    bsp_sweep_set point, player;
    float mins[3], maxs[3];
} level;

static void level_load(level *lv, const char *text, size_t len)
{
    bsp_error err;
    lv->m = bsp_compile_map(text, len, NULL, &err);
    if (!lv->m)
        printf("compile: %s\n", err.message);
    assert_non_null(lv->m);
    lv->brute = bsp_brute_create(text, len);
    assert_non_null(lv->brute);
    bsp_sweep_set_init(&lv->point);
    bsp_sweep_set_init(&lv->player);
    assert_true(bsp_sweep_set_from_brute(lv->brute, 0, &lv->point) >= 0);
    assert_true(bsp_sweep_set_expand_brute(lv->brute, 0, player_mins, player_maxs,
                                           &lv->player) >= 0);
    assert_int_equal(bsp_model_submodel_bounds(lv->m, 0, lv->mins, lv->maxs), BSP_OK);
    /* the player hull is hull 1 of the default options */
    const bsp_hull *h = bsp_model_hull(lv->m, 0, 1);
    assert_non_null(h);
    assert_true(h == bsp_model_hull_for_box(lv->m, 0, player_mins, player_maxs));
}

static void level_free(level *lv)
{
    bsp_model_free(lv->m);
    bsp_brute_free(lv->brute);
    bsp_sweep_set_free(&lv->point);
    bsp_sweep_set_free(&lv->player);
}

static void level_point(const level *lv, bsp_test_rng *r, double pad, float p[3])
{
    for (int a = 0; a < 3; a++)
        p[a] = (float)bsp_test_rng_uniform(r, lv->mins[a] - pad, lv->maxs[a] + pad);
}

/* n segments, half short (up to 40 units), half across the level, for the
 * point hull and the player hull. */
static void level_sweeps(const level *lv, uint64_t seed, int n, double tol)
{
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    for (int hi = 0; hi < 2; hi++) {
        const bsp_hull *h = bsp_model_hull(lv->m, 0, hi);
        const bsp_sweep_set *set = hi ? &lv->player : &lv->point;
        stat_hits = stat_planes = stat_solid = 0;
        int ok = 1;
        for (int i = 0; i < n && ok; i++) {
            float a[3], b[3];
            level_point(lv, &r, 64, a);
            if (i % 2) {
                level_point(lv, &r, 64, b);
            } else {
                double l = bsp_test_rng_uniform(&r, 0.5, 40);
                for (int k = 0; k < 3; k++)
                    b[k] = a[k] + (float)(l * bsp_test_rng_uniform(&r, -1, 1));
            }
            ok = check_against_brute(lv->m, h, set, a, b, tol, seed * 2 + (uint64_t)hi, i);
        }
        assert_true(ok);
        assert_true(stat_hits > n / 10 && stat_planes > n / 20);
    }
}

static void test_generated_levels_against_brute(void **state)
{
    (void)state;
    const uint64_t seeds[] = {21, 22, 23};
    for (size_t si = 0; si < sizeof seeds / sizeof seeds[0]; si++) {
        bsp_levelgen_options o = bsp_levelgen_defaults();
        o.num_brushes = 60;
        o.extent = 384;
        o.max_size = 96;
        size_t len;
        char *text = bsp_levelgen(seeds[si], &o, &len);
        assert_non_null(text);
        level lv;
        level_load(&lv, text, len);
        level_sweeps(&lv, seeds[si], 2000, 0.01);
        level_free(&lv);
        free(text);
    }
}

static void test_e1m1_against_brute(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    assert_non_null(text);
    level lv;
    level_load(&lv, text, len);
    level_sweeps(&lv, 1001, 2000, 0.01);
    level_free(&lv);
    free(text);
}

/* Through the middle of a level's brushes: a segment from one side of a
 * solid brush to the other (both ends free, the middle inside it) is
 * blocked before the brush, however long it is. */
static void test_level_walls_always_block(void **state)
{
    (void)state;
    const uint64_t seed = 31;
    bsp_levelgen_options o = bsp_levelgen_defaults();
    o.num_brushes = 80;
    o.extent = 512;
    o.min_size = 1;
    o.max_size = 48;
    size_t len;
    char *text = bsp_levelgen(seed, &o, &len);
    level lv;
    level_load(&lv, text, len);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    int tested = 0, failures = 0;
    for (int i = 0; i < 4000 && failures == 0; i++) {
        int hi = i % 2;
        const bsp_hull *h = bsp_model_hull(lv.m, 0, hi);
        const bsp_sweep_set *set = hi ? &lv.player : &lv.point;
        int b = bsp_test_rng_int(&r, 0, set->num_brushes - 1);
        const bsp_sweep_brush *br = &set->brushes[b];
        if (br->contents != BSP_CONTENTS_SOLID)
            continue;
        /* a point deep inside: the average of the brush's vertices */
        double verts[256][3], c[3] = {0, 0, 0};
        int nv = bsp_sweep_brush_vertices(set, b, verts, 256);
        for (int v = 0; v < nv; v++)
            for (int k = 0; k < 3; k++)
                c[k] += verts[v][k] / nv;
        double d[3] = {bsp_test_rng_uniform(&r, -1, 1), bsp_test_rng_uniform(&r, -1, 1),
                       bsp_test_rng_uniform(&r, -1, 1)};
        double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) + 1e-9;
        /* each end beyond the brush by 0.05 to 60000 units */
        double ext = 2 * (br->maxs[0] - br->mins[0] + br->maxs[1] - br->mins[1] +
                          br->maxs[2] - br->mins[2]);
        double near = bsp_test_rng_int(&r, 0, 1) ? bsp_test_rng_uniform(&r, 0.05, 2)
                                                  : bsp_test_rng_uniform(&r, 0.05, 60000);
        float a[3], e[3];
        double sa[3], se[3];
        /* walk out from the centre along -d until free (by brute force) */
        double ta = 0, te = 0;
        for (ta = 0; ta < ext; ta += 0.25) {
            for (int k = 0; k < 3; k++)
                sa[k] = c[k] - d[k] / l * ta;
            if (bsp_sweep_point_contents(set, sa, 0.02) == BSP_CONTENTS_EMPTY)
                break;
        }
        for (te = 0; te < ext; te += 0.25) {
            for (int k = 0; k < 3; k++)
                se[k] = c[k] + d[k] / l * te;
            if (bsp_sweep_point_contents(set, se, 0.02) == BSP_CONTENTS_EMPTY)
                break;
        }
        if (ta >= ext || te >= ext)
            continue;
        for (int k = 0; k < 3; k++) {
            a[k] = (float)(c[k] - d[k] / l * ta);
            e[k] = (float)(c[k] + d[k] / l * (te + near));
        }
        double pa[3] = {a[0], a[1], a[2]};
        if (fabsf(e[0]) > BSP_MAX_COORD || fabsf(e[1]) > BSP_MAX_COORD ||
            fabsf(e[2]) > BSP_MAX_COORD ||
            bsp_sweep_point_contents(set, pa, 0.02) != BSP_CONTENTS_EMPTY)
            continue;
        tested++;
        bsp_trace tr = bsp_trace_line(lv.m, h, a, e);
        /* the end must be on a's side of the centre */
        double along = 0, full = 0;
        for (int k = 0; k < 3; k++) {
            along += (tr.end[k] - a[k]) * d[k] / l;
            full += (c[k] - a[k]) * d[k] / l;
        }
        if (tr.status != BSP_OK || !(tr.fraction < 1.0f) || along > full ||
            bsp_sweep_blocked(lv.m, h, tr.end)) {
            printf("seed %llu case %d hull %d: (%.9g %.9g %.9g) -> (%.9g %.9g %.9g) fraction "
                   "%.9g\n",
                   (unsigned long long)seed, i, hi, a[0], a[1], a[2], e[0], e[1], e[2],
                   tr.fraction);
            failures++;
        }
    }
    assert_int_equal(failures, 0);
    assert_true(tested > 1000);
    level_free(&lv);
    free(text);
}

/* Segments built to lie on, start on, end on and run along the brushes'
 * planes, edges and vertices: the end is never in solid, start_solid is the
 * start's contents, and a hit on a brush's face is within the skin. */
static void test_random_degenerate_segments(void **state)
{
    (void)state;
    const uint64_t seed = 99;
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    bsp_sweep_set s;
    bsp_sweep_set_init(&s);
    for (int b = 0; b < 4; b++)
        random_brush(&r, &s, BSP_CONTENTS_SOLID);
    bsp_model *m = bsp_sweep_model_build(&s);
    assert_non_null(m);
    double verts[256][3];
    int failures = 0;
    for (int i = 0; i < 20000 && failures == 0; i++) {
        int b = bsp_test_rng_int(&r, 0, s.num_brushes - 1);
        int nv = bsp_sweep_brush_vertices(&s, b, verts, 256);
        float a[3], e[3];
        int v0 = bsp_test_rng_int(&r, 0, nv - 1), v1 = bsp_test_rng_int(&r, 0, nv - 1);
        int mode = bsp_test_rng_int(&r, 0, 3);
        for (int k = 0; k < 3; k++) {
            double p0 = verts[v0][k], p1 = verts[v1][k];
            double u = bsp_test_rng_uniform(&r, -0.5, 1.5);
            switch (mode) {
            case 0: /* along an edge line or a diagonal, beyond its ends */
                a[k] = (float)(p0 + (p1 - p0) * u);
                e[k] = (float)(p0 + (p1 - p0) * (1 - u));
                break;
            case 1: /* ending at a vertex */
                a[k] = (float)(p0 + bsp_test_rng_uniform(&r, -30, 30));
                e[k] = (float)p1;
                break;
            case 2: /* starting at a vertex */
                a[k] = (float)p0;
                e[k] = (float)(p1 + bsp_test_rng_uniform(&r, -30, 30));
                break;
            default: /* tiny segments near a vertex */
                a[k] = (float)(p0 + bsp_test_rng_uniform(&r, -1e-3, 1e-3));
                e[k] = (float)(p0 + bsp_test_rng_uniform(&r, -1e-3, 1e-3));
                break;
            }
        }
        bsp_trace tr = bsp_trace_line(m, bsp_sweep_hull0(m), a, e);
        int start_blocked = bsp_sweep_blocked(m, bsp_sweep_hull0(m), a);
        const char *why = NULL;
        if (tr.status != BSP_OK)
            why = "status";
        else if (tr.start_solid != start_blocked)
            why = "start_solid differs from the start's contents";
        else if (!tr.start_solid && bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end))
            why = "end in solid";
        else if (tr.fraction == 1.0f && bsp_sweep_blocked(m, bsp_sweep_hull0(m), e))
            why = "no hit but the end is solid";
        else if (tr.fraction < 1.0f && !tr.start_solid) {
            float off = tr.plane.normal[0] * tr.end[0] + tr.plane.normal[1] * tr.end[1] +
                        tr.plane.normal[2] * tr.end[2] - tr.plane.dist;
            if (off > BSP_SKIN_MAX + 1e-4f || off < -1e-3f)
                why = "end not within the skin of the plane";
        }
        if (why) {
            printf("seed %llu case %d mode %d: %s: (%.9g %.9g %.9g) -> (%.9g %.9g %.9g) "
                   "fraction %.9g\n",
                   (unsigned long long)seed, i, mode, why, a[0], a[1], a[2], e[0], e[1], e[2],
                   tr.fraction);
            failures++;
        }
    }
    assert_int_equal(failures, 0);
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

/* A segment with its ends on either side of a closed wall is blocked,
 * however long it is and however thin the wall. */
static void test_closed_wall_always_blocks(void **state)
{
    (void)state;
    const uint64_t seed = 5;
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    const double thick[] = {1.0 / 16, 0.25, 1, 8};
    for (size_t w = 0; w < sizeof thick / sizeof thick[0]; w++) {
        bsp_sweep_set s;
        bsp_sweep_set_init(&s);
        /* a closed box room: walls of thickness thick[w] around [-100,100]^3 */
        double t = thick[w];
        add_box(&s, -100 - t, -100 - t, -100 - t, 100 + t, 100 + t, -100, BSP_CONTENTS_SOLID);
        add_box(&s, -100 - t, -100 - t, 100, 100 + t, 100 + t, 100 + t, BSP_CONTENTS_SOLID);
        add_box(&s, -100 - t, -100 - t, -100, -100, 100 + t, 100, BSP_CONTENTS_SOLID);
        add_box(&s, 100, -100 - t, -100, 100 + t, 100 + t, 100, BSP_CONTENTS_SOLID);
        add_box(&s, -100, -100 - t, -100, 100, -100, 100, BSP_CONTENTS_SOLID);
        add_box(&s, -100, 100, -100, 100, 100 + t, 100, BSP_CONTENTS_SOLID);
        bsp_model *m = bsp_sweep_model_build(&s);
        assert_non_null(m);
        int failures = 0;
        for (int i = 0; i < 2000; i++) {
            float a[3], b[3];
            for (int k = 0; k < 3; k++)
                a[k] = (float)bsp_test_rng_uniform(&r, -99.9, 99.9);
            /* an end outside the room, up to far away */
            double dir[3] = {bsp_test_rng_uniform(&r, -1, 1), bsp_test_rng_uniform(&r, -1, 1),
                             bsp_test_rng_uniform(&r, -1, 1)};
            double l = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]) + 1e-9;
            double far = bsp_test_rng_uniform(&r, 180, 120000);
            for (int k = 0; k < 3; k++)
                b[k] = (float)(dir[k] / l * far);
            int outside = 0;
            for (int k = 0; k < 3; k++)
                if (fabsf(b[k]) > 100 + t + 0.01)
                    outside = 1;
            if (!outside)
                continue;
            bsp_trace tr = bsp_trace_line(m, bsp_sweep_hull0(m), a, b);
            int in_room = fabsf(tr.end[0]) < 100 && fabsf(tr.end[1]) < 100 &&
                          fabsf(tr.end[2]) < 100;
            if (tr.status != BSP_OK || !(tr.fraction < 1.0f) || !in_room ||
                bsp_sweep_blocked(m, bsp_sweep_hull0(m), tr.end)) {
                printf("seed %llu wall %g case %d: (%.9g %.9g %.9g) -> (%.9g %.9g %.9g) "
                       "fraction %.9g end (%.9g %.9g %.9g)\n",
                       (unsigned long long)seed, t, i, a[0], a[1], a[2], b[0], b[1], b[2],
                       tr.fraction, tr.end[0], tr.end[1], tr.end[2]);
                failures++;
            }
            bsp_bisect_result br = bsp_bisect(m, bsp_sweep_hull0(m), a, b, 12);
            if (br.status != BSP_OK || bsp_sweep_blocked(m, bsp_sweep_hull0(m), br.end)) {
                printf("seed %llu bisect case %d: end in solid\n", (unsigned long long)seed, i);
                failures++;
            }
        }
        assert_int_equal(failures, 0);
        bsp_model_free(m);
        bsp_sweep_set_free(&s);
    }
}

static void test_deterministic(void **state)
{
    (void)state;
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 11);
    bsp_sweep_set s;
    bsp_sweep_set_init(&s);
    for (int b = 0; b < 4; b++)
        random_brush(&r, &s, BSP_CONTENTS_SOLID);
    bsp_model *m = bsp_sweep_model_build(&s);
    for (int i = 0; i < 500; i++) {
        float a[3], b[3];
        random_point(&r, a);
        random_point(&r, b);
        bsp_trace t1 = bsp_trace_line(m, bsp_sweep_hull0(m), a, b);
        bsp_trace t2 = bsp_trace_line(m, bsp_sweep_hull0(m), a, b);
        assert_memory_equal(&t1, &t2, sizeof t1);
    }
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

/* ---- sweeps started from the entry grid -------------------------------------
 * A short sweep with both ends in one cell starts at the cell's entry
 * node, or is answered by the cell's contents (src/runtime/trace.c,
 * bsp_trace_short_start); every field of every result must be what the
 * walk from the root gives. The reference is the library on a copy of the
 * model without grids. Seeded; a failure prints level, hull, seed and the
 * segment. */

static int grid_same_trace(const bsp_trace *a, const bsp_trace *b)
{
    return a->status == b->status && memcmp(&a->fraction, &b->fraction, sizeof a->fraction) == 0 &&
           memcmp(a->end, b->end, sizeof a->end) == 0 && memcmp(&a->plane, &b->plane, sizeof a->plane) == 0 &&
           a->contents == b->contents && a->start_solid == b->start_solid && a->all_solid == b->all_solid;
}

static void grid_trace_mismatch(const char *what, const char *name, uint64_t seed, uint32_t k, int i,
                                const float *a, const float *b, const bsp_trace *got, const bsp_trace *want)
{
    fprintf(stderr,
            "%s seed %llu hull %u segment %d %s: (%.9g %.9g %.9g)-(%.9g %.9g %.9g): fraction %.9g / %.9g, "
            "contents %d / %d, solid %d%d / %d%d (grid / root)\n",
            name, (unsigned long long)seed, k, i, what, a[0], a[1], a[2], b[0], b[1], b[2], got->fraction,
            want->fraction, got->contents, want->contents, got->start_solid, got->all_solid, want->start_solid,
            want->all_solid);
    fail();
}

/* A coordinate on a cell border of g along axis a, or a few float steps
 * off it. */
static float grid_border(const bsp_entry_grid *g, int a, int cell, bsp_test_rng *r)
{
    float x = (float)((double)g->origin[a] + cell / (double)g->scale[a]);
    for (int steps = bsp_test_rng_int(r, -3, 3); steps != 0; steps += steps < 0 ? 1 : -1)
        x = nextafterf(x, steps < 0 ? -INFINITY : INFINITY);
    return x;
}

/* A point inside cell c of g, each coordinate uniform or on one of the
 * cell's borders. */
static void grid_in_cell(const bsp_entry_grid *g, int32_t c, int borders, bsp_test_rng *r, float p[3])
{
    int32_t at[3] = {c % g->dim[0], c / g->dim[0] % g->dim[1], c / g->dim[0] / g->dim[1]};
    for (int a = 0; a < 3; a++) {
        if (borders && bsp_test_rng_int(r, 0, 1))
            p[a] = grid_border(g, a, at[a] + bsp_test_rng_int(r, 0, 1), r);
        else
            p[a] = (float)((double)g->origin[a] + (at[a] + bsp_test_rng_uniform(r, 0.0, 1.0)) / g->scale[a]);
    }
}

/* A random cell of g whose entry is of the kind asked for (0 node, 1
 * contents, 2 program), or any cell when none is found. */
static int32_t grid_cell_of_kind(const bsp_entry_grid *g, int kind, bsp_test_rng *r)
{
    int32_t cells = g->dim[0] * g->dim[1] * g->dim[2], c = 0;
    for (int tries = 0; tries < 1000; tries++) {
        c = bsp_test_rng_int(r, 0, cells - 1);
        int32_t e = g->entry[c];
        int is = e >= 0 ? 0 : e > BSP_ENTRY_PROG_BASE ? 1 : 2;
        if (is == kind)
            break;
    }
    return c;
}

/* A random cell of g with a sweep box (sweep_boxes) in c[0] and the box's
 * far cell in c[1]; 0 when none is found. */
static int grid_cells_of_box(const bsp_entry_grid *g, bsp_test_rng *r, int32_t c[2])
{
    if (!g->sweep_boxes)
        return 0;
    int32_t cells = g->dim[0] * g->dim[1] * g->dim[2];
    for (int tries = 0; tries < 1000; tries++) {
        int32_t x = bsp_test_rng_int(r, 0, cells - 1);
        unsigned bits = g->sweep_boxes[x];
        if (!bits)
            continue;
        if (!(bits & 0xFEu))
            continue;
        int j;
        do
            j = bsp_test_rng_int(r, 1, 7);
        while (!(bits >> j & 1u));
        c[0] = x;
        c[1] = x + (j & 1) + (j >> 1 & 1) * g->dim[0] + (j >> 2 & 1) * g->dim[0] * g->dim[1];
        return 1;
    }
    return 0;
}

/* Whether the sweep s-e has its ends in two different cells of g and is
 * answered from their box (bsp_entry_grid_sweep_start). */
static int grid_answered_across(const bsp_entry_grid *g, const bsp_hull *h, const float s[3], const float e[3])
{
    int32_t cs = bsp_entry_grid_cell(g, s), ce = bsp_entry_grid_cell(g, e);
    return cs >= 0 && ce >= 0 && cs != ce && bsp_entry_grid_sweep_start(g, h->root, s, e) < 0;
}

/* b = a moved len units in a random direction. */
static void grid_step(const float a[3], double len, bsp_test_rng *r, float b[3])
{
    double d[3], l;
    do {
        for (int k = 0; k < 3; k++)
            d[k] = bsp_test_rng_uniform(r, -1, 1);
        l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    } while (l < 0.1 || l > 1);
    for (int k = 0; k < 3; k++)
        b[k] = (float)(a[k] + d[k] / l * len);
}

/* Segment i of hull h's test set: kinds that cover the grid's shortcuts and
 * their edges. */
static void grid_segment(const bsp_model *m, const bsp_hull *h, const bsp_entry_grid *g, int kind,
                         bsp_test_rng *r, float a[3], float b[3])
{
    switch (kind) {
    case 0: /* anywhere in (and a little beyond) the grid, 1-40 units */
        for (int k = 0; k < 3; k++) {
            double span = g->limit[k] / g->scale[k];
            a[k] = (float)bsp_test_rng_uniform(r, g->origin[k] - 0.05 * span, g->origin[k] + 1.05 * span);
        }
        grid_step(a, bsp_test_rng_uniform(r, 1, 40), r, b);
        break;
    case 1: /* both ends in one cell holding contents, often on its borders */
    case 2: /* both ends in one cell with a program */
    case 3: { /* both ends in one cell holding a node */
        int32_t c = grid_cell_of_kind(g, kind == 1 ? 1 : kind == 2 ? 2 : 0, r);
        grid_in_cell(g, c, 1, r, a);
        grid_in_cell(g, c, 1, r, b);
        break;
    }
    case 4: { /* ends in neighbouring cells, on the border between them or near it */
        int32_t c = grid_cell_of_kind(g, bsp_test_rng_int(r, 0, 2), r);
        grid_in_cell(g, c, 1, r, a);
        grid_step(a, bsp_test_rng_uniform(r, 0.001, 2.0 / g->scale[0]), r, b);
        break;
    }
    case 5: { /* an end on a node plane, the other near it or on it too */
        for (int k = 0; k < 3; k++)
            a[k] = (float)bsp_test_rng_uniform(r, g->origin[k], g->origin[k] + g->limit[k] / g->scale[k]);
        int32_t n = h->root + bsp_test_rng_int(r, 0, 255);
        if ((uint32_t)n >= m->num_nodes)
            n = h->root;
        const bsp_qnode *q = &m->qnodes[n];
        bsp_test_onto_plane(q->normal, q->dist, r, a);
        grid_step(a, bsp_test_rng_uniform(r, 0.01, 40), r, b);
        if (bsp_test_rng_int(r, 0, 2) == 0)
            bsp_test_onto_plane(q->normal, q->dist, r, b);
        break;
    }
    case 6: { /* both ends on one plane of a cell program, inside its cell */
        int32_t c = grid_cell_of_kind(g, 2, r), e = g->entry[c];
        grid_in_cell(g, c, 0, r, a);
        grid_in_cell(g, c, 0, r, b);
        if (e <= BSP_ENTRY_PROG_BASE) {
            const bsp_entry_prog *pr = &g->progs[BSP_ENTRY_PROG_BASE - e];
            int j = bsp_test_rng_int(r, 0, BSP_ENTRY_PROG_PLANES - 1);
            if (pr->nx[j] == 0.0f && pr->ny[j] == 0.0f && pr->nz[j] == 0.0f)
                j = 0;
            const float n[3] = {pr->nx[j], pr->ny[j], pr->nz[j]};
            bsp_test_onto_plane(n, pr->dist[j], r, a);
            if (bsp_test_rng_int(r, 0, 1))
                bsp_test_onto_plane(n, pr->dist[j], r, b);
        }
        break;
    }
    case 7: { /* ends in two neighbouring cells whose box the grid answers (sweep_boxes), on or near
                 their borders; either way round */
        int32_t c[2];
        if (!grid_cells_of_box(g, r, c)) {
            grid_in_cell(g, grid_cell_of_kind(g, 1, r), 1, r, a);
            grid_step(a, bsp_test_rng_uniform(r, 0.001, 2.0 / g->scale[0]), r, b);
            break;
        }
        int k = bsp_test_rng_int(r, 0, 1);
        grid_in_cell(g, c[k], 1, r, a);
        grid_in_cell(g, c[1 - k], 1, r, b);
        break;
    }
    default: /* zero length, in a cell of any kind */
        grid_in_cell(g, grid_cell_of_kind(g, bsp_test_rng_int(r, 0, 2), r), 1, r, a);
        memcpy(b, a, 3 * sizeof *a);
        break;
    }
}

enum { GRID_SEGMENT_KINDS = 9 };

/* Every world hull of m with a grid: the segment kinds above through
 * bsp_trace_line, bsp_trace_line_ex (other masks and skins),
 * bsp_trace_box with the hull's own box, and the _many calls, with and
 * without the grid. Returns how many segments had both ends in one cell
 * holding contents (the shortcut that answers without a walk). */
static int grid_check_sweeps(const bsp_model *m, const char *name, uint64_t seed, int n)
{
    bsp_model bare = *m;
    bare.grids = NULL;
    float *as = malloc(3 * sizeof(float) * (size_t)n), *bs = malloc(3 * sizeof(float) * (size_t)n);
    bsp_trace *many = malloc(sizeof(bsp_trace) * (size_t)n);
    assert_true(as && bs && many);
    const uint32_t masks[3] = {BSP_BLOCK_DEFAULT,
                               BSP_BLOCK_DEFAULT | BSP_CONTENTS_BIT(BSP_CONTENTS_WATER) |
                                   BSP_CONTENTS_BIT(BSP_CONTENTS_SLIME) | BSP_CONTENTS_BIT(BSP_CONTENTS_LAVA),
                               BSP_CONTENTS_BIT(BSP_CONTENTS_EMPTY)};
    int in_leaf_cell = 0, gridded = 0, across = 0;
    for (uint32_t k = 0; k < m->num_hulls; k++) {
        const bsp_hull *h = bsp_model_hull(m, 0, (int)k);
        const bsp_entry_grid *g = &m->grids[k];
        if (g->dim[0] == 0)
            continue;
        gridded++;
        assert_int_equal(g->sweep_leaves, 1);
        bsp_test_rng r;
        bsp_test_rng_seed(&r, seed * 131 + k);
        for (int i = 0; i < n; i++) {
            float *a = as + 3 * i, *b = bs + 3 * i;
            grid_segment(m, h, g, i % GRID_SEGMENT_KINDS, &r, a, b);
            int32_t ca = bsp_entry_grid_cell(g, a);
            in_leaf_cell += ca >= 0 && ca == bsp_entry_grid_cell(g, b) && g->entry[ca] < 0 &&
                            g->entry[ca] > BSP_ENTRY_PROG_BASE;
            across += grid_answered_across(g, h, a, b);
            bsp_trace got = bsp_trace_line(m, h, a, b), want = bsp_trace_line(&bare, h, a, b);
            if (!grid_same_trace(&got, &want))
                grid_trace_mismatch("line", name, seed, k, i, a, b, &got, &want);
            bsp_trace_options o = bsp_default_trace_options();
            o.blocking = masks[i % 3];
            o.skin = i % 2 ? 0.0f : BSP_SKIN_MAX;
            got = bsp_trace_line_ex(m, h, a, b, &o);
            want = bsp_trace_line_ex(&bare, h, a, b, &o);
            if (!grid_same_trace(&got, &want))
                grid_trace_mismatch("line_ex", name, seed, k, i, a, b, &got, &want);
            if (k > 0) {
                got = bsp_trace_box(m, 0, h->mins, h->maxs, a, b);
                want = bsp_trace_box(&bare, 0, h->mins, h->maxs, a, b);
                if (!grid_same_trace(&got, &want))
                    grid_trace_mismatch("box", name, seed, k, i, a, b, &got, &want);
            }
        }
        bsp_trace_line_many(m, h, as, bs, (size_t)n, many);
        for (int i = 0; i < n; i++) {
            bsp_trace want = bsp_trace_line(&bare, h, as + 3 * i, bs + 3 * i);
            if (!grid_same_trace(&many[i], &want))
                grid_trace_mismatch("line_many", name, seed, k, i, as + 3 * i, bs + 3 * i, &many[i], &want);
        }
        if (k > 0) {
            bsp_trace_box_many(m, 0, h->mins, h->maxs, as, bs, (size_t)n, many);
            for (int i = 0; i < n; i++) {
                bsp_trace want = bsp_trace_box(&bare, 0, h->mins, h->maxs, as + 3 * i, bs + 3 * i);
                if (!grid_same_trace(&many[i], &want))
                    grid_trace_mismatch("box_many", name, seed, k, i, as + 3 * i, bs + 3 * i, &many[i], &want);
            }
        }
    }
    assert_true(gridded > 0);
    /* the segments of kind 7 are answered from two cells' box */
    assert_true(across >= gridded * n / GRID_SEGMENT_KINDS / 2);
    free(as);
    free(bs);
    free(many);
    return in_leaf_cell;
}

static void test_grid_sweeps_e1m1(void **state)
{
    (void)state;
    bsp_model *m = bsp_test_compile_file("data/e1m1.map");
    assert_non_null(m);
    assert_true(grid_check_sweeps(m, "e1m1", 1, 6000) > 1000);
    bsp_model_free(m);
}

static void test_grid_sweeps_generated(void **state)
{
    (void)state;
    for (uint64_t seed = 1; seed <= 4; seed++) {
        bsp_model *m = bsp_test_compile_levelgen(seed, 150);
        assert_non_null(m);
        assert_true(grid_check_sweeps(m, "levelgen", seed, 3000) > 100);
        bsp_model_free(m);
    }
}

static void test_grid_sweeps_terrain(void **state)
{
    (void)state;
    for (uint64_t seed = 3; seed <= 4; seed++) {
        bsp_model *m = bsp_test_compile_terrain(seed, 16);
        assert_non_null(m);
        assert_true(grid_check_sweeps(m, "terrain", seed, 3000) > 100);
        bsp_model_free(m);
    }
}

/* Every point of a box the grid answers sweeps from (sweep_boxes) has the
 * box's contents in the walk from the root, and a planted box of two cells
 * of different contents gives sweeps that differ from the root walk's,
 * which grid_check_sweeps would report: the comparison can fail. */
static void test_grid_sweep_boxes(void **state)
{
    (void)state;
    bsp_model *m = bsp_test_compile_file("data/e1m1.map");
    assert_non_null(m);
    bsp_model bare = *m;
    bare.grids = NULL;
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 12);
    for (uint32_t k = 0; k < m->num_hulls; k++) {
        const bsp_hull *h = bsp_model_hull(m, 0, (int)k);
        const bsp_entry_grid *g = &m->grids[k];
        assert_non_null(g->sweep_boxes);
        int32_t cells = g->dim[0] * g->dim[1] * g->dim[2], boxes = 0;
        for (int32_t c = 0; c < cells; c++)
            boxes += g->sweep_boxes[c] != 0;
        assert_true(boxes > cells / 2);
        for (int i = 0; i < 2000; i++) {
            int32_t c[2];
            assert_true(grid_cells_of_box(g, &r, c));
            float a[3], b[3], p[3];
            grid_in_cell(g, c[0], 0, &r, a);
            grid_in_cell(g, c[1], 0, &r, b);
            double t = bsp_test_rng_uniform(&r, 0.0, 1.0);
            for (int j = 0; j < 3; j++)
                p[j] = (float)(a[j] + t * ((double)b[j] - a[j]));
            assert_int_equal(bsp_point_contents(&bare, h, p), g->entry[c[0]]);
        }
    }

    /* planted: an empty cell and its x neighbour, which a wall crosses,
     * marked as one box; the sweeps end in the wall */
    const bsp_hull *h = bsp_model_hull(m, 0, 0);
    bsp_entry_grid *grids = malloc(m->num_hulls * sizeof *grids);
    assert_non_null(grids);
    memcpy(grids, m->grids, m->num_hulls * sizeof *grids);
    bsp_entry_grid *g = &grids[0];
    int32_t cells = g->dim[0] * g->dim[1] * g->dim[2];
    uint8_t *planted = malloc((size_t)cells);
    assert_non_null(planted);
    memcpy(planted, g->sweep_boxes, (size_t)cells);
    g->sweep_boxes = planted;
    bsp_model wrong = *m;
    wrong.grids = grids;
    int tried = 0, differ = 0, differ_right = 0;
    for (int32_t c = 0; c + 1 < cells && tried < 200; c++) {
        if (c % g->dim[0] + 1 == g->dim[0] || g->entry[c] != BSP_CONTENTS_EMPTY ||
            (g->entry[c + 1] < 0 && g->entry[c + 1] > BSP_ENTRY_PROG_BASE))
            continue;
        float a[3], b[3];
        grid_in_cell(g, c, 0, &r, a);
        int solid = 0;
        for (int i = 0; i < 20 && !solid; i++) {
            grid_in_cell(g, c + 1, 0, &r, b);
            solid = bsp_point_contents(&bare, h, b) == BSP_CONTENTS_SOLID;
        }
        planted[c] |= 2u;
        /* a short sweep (trace.c, bsp_trace_is_long) from the planted box */
        if (!solid || fabsf(b[0] - a[0]) + fabsf(b[1] - a[1]) + fabsf(b[2] - a[2]) > 128.0f ||
            !grid_answered_across(g, h, a, b))
            continue;
        bsp_trace got = bsp_trace_line(&wrong, h, a, b), want = bsp_trace_line(&bare, h, a, b);
        bsp_trace right = bsp_trace_line(m, h, a, b);
        differ += !grid_same_trace(&got, &want);
        differ_right += !grid_same_trace(&right, &want);
        tried++;
    }
    assert_true(tried >= 100);
    assert_int_equal(differ, tried);
    assert_int_equal(differ_right, 0);
    free(planted);
    free(grids);
    bsp_model_free(m);
}

/* A plane met twice on one path from the root would let the walk take it
 * on both sides where a cell's table has one slot for it: such a hull's
 * cells holding contents must not answer sweeps. */
static void test_grid_sweep_leaves_repeated_plane(void **state)
{
    (void)state;
    bsp_model *m = bsp_test_compile_levelgen(7, 150);
    assert_non_null(m);
    const bsp_hull *h = bsp_model_hull(m, 0, 0);
    assert_int_equal(bsp_entry_grid_sweep_leaves(m, 0), 1);
    bsp_qnode *q = malloc(sizeof *q * m->num_nodes);
    assert_non_null(q);
    memcpy(q, m->qnodes, sizeof *q * m->num_nodes);
    /* a grandchild of the root takes the root's plane */
    int32_t c = q[h->root].child[0] >= 0 ? q[h->root].child[0] : q[h->root].child[1];
    assert_true(c >= 0);
    int32_t gc = q[c].child[0] >= 0 ? q[c].child[0] : q[c].child[1];
    assert_true(gc >= 0);
    q[gc].plane = q[h->root].plane;
    bsp_model copy = *m;
    copy.qnodes = q;
    assert_int_equal(bsp_entry_grid_sweep_leaves(&copy, 0), 0);
    q[gc].plane = m->qnodes[gc].plane;
    q[c].plane = q[h->root].plane; /* a child */
    assert_int_equal(bsp_entry_grid_sweep_leaves(&copy, 0), 0);
    free(q);
    bsp_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hit_floor_from_above),
        cmocka_unit_test(test_grid_sweeps_e1m1),
        cmocka_unit_test(test_grid_sweeps_generated),
        cmocka_unit_test(test_grid_sweeps_terrain),
        cmocka_unit_test(test_grid_sweep_leaves_repeated_plane),
        cmocka_unit_test(test_grid_sweep_boxes),
        cmocka_unit_test(test_hit_ceiling_from_below),
        cmocka_unit_test(test_no_hit_returns_end_exactly),
        cmocka_unit_test(test_slanted_plane),
        cmocka_unit_test(test_segment_in_plane),
        cmocka_unit_test(test_start_on_plane),
        cmocka_unit_test(test_zero_length),
        cmocka_unit_test(test_start_in_solid_and_leave),
        cmocka_unit_test(test_end_in_solid),
        cmocka_unit_test(test_grazing_edge_and_vertex),
        cmocka_unit_test(test_coplanar_faces_meeting),
        cmocka_unit_test(test_large_coordinates),
        cmocka_unit_test(test_skin_option_and_mask),
        cmocka_unit_test(test_grazing_approach_stays_at_start),
        cmocka_unit_test(test_edge_cases_long_segments),
        cmocka_unit_test(test_long_sweep_end_follows_end_side),
        cmocka_unit_test(test_e1m1_long_sweep_near_plane),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_lying_depth_cannot_overflow),
        cmocka_unit_test(test_single_leaf_hulls),
        cmocka_unit_test(test_trace_box),
        cmocka_unit_test(test_trace_box_near_match),
        cmocka_unit_test(test_trace_box_near_match_solid_and_range),
        cmocka_unit_test(test_pull_back),
        cmocka_unit_test(test_trace_needs_qnodes),
        cmocka_unit_test(test_trace_box_errors),
        cmocka_unit_test(test_bisect),
        cmocka_unit_test(test_random_brushes_point_hull),
        cmocka_unit_test(test_random_brushes_player_hull),
        cmocka_unit_test(test_random_degenerate_segments),
        cmocka_unit_test(test_generated_levels_against_brute),
        cmocka_unit_test(test_e1m1_against_brute),
        cmocka_unit_test(test_level_walls_always_block),
        cmocka_unit_test(test_closed_wall_always_blocks),
        cmocka_unit_test(test_deterministic),
    };
    return cmocka_run_group_tests_name("trace", tests, NULL, NULL);
}
