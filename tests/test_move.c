/* Euler-step motion (src/runtime/move.c) on small exact models: free flight,
 * landing, sliding down a ramp, a two-plane crease, a three-plane corner,
 * bouncing, and random walks that must never end in solid or beyond a
 * wall. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brute_sweep.h"
#include "bsphull_compile.h"
#include "levelgen.h"
#include "model.h"
#include "testutil.h"

static void add_box(bsp_sweep_set *s, double x0, double y0, double z0, double x1, double y1,
                    double z1)
{
    assert_int_equal(bsp_sweep_set_add_aabb(s, x0, y0, z0, x1, y1, z1, BSP_CONTENTS_SOLID), 0);
}

static const bsp_plane *sloped_plane(const bsp_model *m)
{
    const bsp_plane *p = bsp_sweep_only_sloped_plane(m);
    assert_non_null(p);
    return p;
}


/* Signed distance of p from the plane through `dist` with normal n (double). */
static double plane_offset(const double n[3], double dist, const float p[3])
{
    return n[0] * p[0] + n[1] * p[1] + n[2] * p[2] - dist;
}

/* The library's clip, recomputed here: v - (1 + max(e, 1/1024)) (v.n) n. */
static void expect_clip(const double v[3], const float nf[3], double e, double out[3])
{
    double n[3] = {nf[0], nf[1], nf[2]};
    double into = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    double scale = 1.0 + (e > 1.0 / 1024 ? e : 1.0 / 1024);
    for (int a = 0; a < 3; a++)
        out[a] = into < 0 ? v[a] - n[a] * into * scale : v[a];
}

static bsp_model *floor_model(void)
{
    bsp_sweep_set s;
    bsp_sweep_set_init(&s);
    add_box(&s, -1000, -1000, -16, 1000, 1000, 0);
    bsp_model *m = bsp_sweep_model_build(&s);
    bsp_sweep_set_free(&s);
    assert_non_null(m);
    return m;
}

static void test_default_options(void **state)
{
    (void)state;
    bsp_move_options o = bsp_default_move_options();
    assert_int_equal(o.max_bumps, 4);
    assert_true(o.restitution == 0.0f);
    assert_true(o.skin == BSP_SKIN);
    assert_true(o.stop_speed == 0.0f);
}

static void test_free_flight(void **state)
{
    (void)state;
    bsp_model *m = floor_model();
    const float pos[3] = {1, 2, 100}, vel[3] = {10, -20, 30};
    bsp_move_result r = bsp_move(m, bsp_sweep_hull0(m), pos, vel, 0.5f, NULL);
    assert_int_equal(r.status, BSP_OK);
    assert_true(r.end[0] == 6.0f && r.end[1] == -8.0f && r.end[2] == 115.0f);
    assert_memory_equal(r.velocity, vel, sizeof vel);
    assert_true(r.first_impact == 0.5f);
    assert_int_equal(r.num_planes, 0);
    assert_int_equal(r.start_solid, 0);
    assert_int_equal(r.blocked, 0);
    /* dt 0: nothing moves */
    r = bsp_move(m, bsp_sweep_hull0(m), pos, vel, 0.0f, NULL);
    assert_int_equal(r.status, BSP_OK);
    assert_memory_equal(r.end, pos, sizeof pos);
    assert_memory_equal(r.velocity, vel, sizeof vel);
    assert_true(r.first_impact == 0.0f);
    bsp_model_free(m);
}

static void test_land_on_floor(void **state)
{
    (void)state;
    bsp_model *m = floor_model();
    const float pos[3] = {0, 0, 50}, vel[3] = {0, 0, -100};
    bsp_move_result r = bsp_move(m, bsp_sweep_hull0(m), pos, vel, 1.0f, NULL);
    assert_int_equal(r.status, BSP_OK);
    /* stops a skin above the floor; the slide leaves nothing along the
     * starting direction, so the body stops */
    assert_true(r.end[0] == 0.0f && r.end[1] == 0.0f);
    assert_true(fabsf(r.end[2] - BSP_SKIN) < 1e-5f);
    assert_true(r.velocity[0] == 0.0f && r.velocity[1] == 0.0f && r.velocity[2] == 0.0f);
    assert_true(r.first_impact == (float)(0.5 - (double)BSP_SKIN / 100.0));
    assert_int_equal(r.num_planes, 1);
    assert_true(r.planes[0].normal[2] == 1.0f && r.planes[0].dist == 0.0f);
    assert_int_equal(r.blocked, 0);
    bsp_model_free(m);
}

static void test_slide_along_floor(void **state)
{
    (void)state;
    bsp_model *m = floor_model();
    const float pos[3] = {0, 0, 10}, vel[3] = {100, 0, -100};
    bsp_move_result r = bsp_move(m, bsp_sweep_hull0(m), pos, vel, 1.0f, NULL);
    assert_int_equal(r.status, BSP_OK);
    double f = 0.1 - (double)BSP_SKIN / 100.0; /* the fraction of the first sweep */
    double v0[3] = {100, 0, -100}, v1[3];
    const float up[3] = {0, 0, 1};
    expect_clip(v0, up, 0, v1);
    assert_true(r.velocity[0] == (float)v1[0] && r.velocity[1] == 0.0f &&
                r.velocity[2] == (float)v1[2]);
    assert_true(v1[2] > 0); /* the overclip lifts it off the floor */
    double x = 100 * f + v1[0] * (1 - f);
    assert_true(fabs(r.end[0] - x) < 1e-3);
    assert_true(r.end[2] >= BSP_SKIN - 1e-5f && r.end[2] < BSP_SKIN + 0.1f);
    assert_true(r.first_impact == (float)f);
    assert_int_equal(r.num_planes, 1);
    bsp_model_free(m);
}

/* A 45 degree ramp falling towards +x: solid below z = -x. */
static bsp_model *ramp_model(bsp_sweep_set *s)
{
    bsp_sweep_set_init(s);
    static const double ramp[6][4] = {{1, 0, 1, 0},     {1, 0, 0, 2000},  {0, 1, 0, 1000},
                                      {0, -1, 0, 1000}, {0, 0, -1, 3000}, {-1, 0, 0, 1000}};
    assert_int_equal(bsp_sweep_set_add_rows(s, ramp, 6, BSP_CONTENTS_SOLID), 0);
    bsp_model *m = bsp_sweep_model_build(s);
    assert_non_null(m);
    return m;
}

static void test_slide_down_ramp(void **state)
{
    (void)state;
    bsp_sweep_set s;
    bsp_model *m = ramp_model(&s);
    const bsp_plane *rp = sloped_plane(m); /* the ramp, as the tree stores it */
    double n[3] = {rp->normal[0], rp->normal[1], rp->normal[2]}, d = rp->dist;
    assert_true(rp->normal[0] > 0.7f && rp->normal[2] > 0.7f);

    /* falling straight down onto it: the velocity turns down the slope */
    const float pos[3] = {0, 0, 20}, vel[3] = {0, 0, -100};
    bsp_move_result r = bsp_move(m, bsp_sweep_hull0(m), pos, vel, 1.0f, NULL);
    assert_int_equal(r.status, BSP_OK);
    double v0[3] = {0, 0, -100}, v1[3];
    expect_clip(v0, rp->normal, 0, v1);
    assert_true(fabsf(r.velocity[0] - (float)v1[0]) < 1e-4f);
    assert_true(r.velocity[1] == 0.0f);
    assert_true(fabsf(r.velocity[2] - (float)v1[2]) < 1e-4f);
    assert_true(fabs(v1[0] - 50.0488) < 1e-3 && fabs(v1[2] + 49.9512) < 1e-3);
    assert_int_equal(r.num_planes, 1);
    /* it hit after 0.2 s at (0, 0, 0) less the skin, and slid for the rest */
    double t_hit = 0.2 - (double)BSP_SKIN / (100 * n[2]);
    assert_true(fabs(r.first_impact - t_hit) < 1e-6);
    assert_true(fabs(r.end[0] - v1[0] * (1 - t_hit)) < 1e-3);
    /* a skin off the ramp, plus the overclip's drift away from it */
    double off = plane_offset(n, d, r.end);
    double drift = (v1[0] * n[0] + v1[2] * n[2]) * (1 - t_hit);
    assert_true(drift > 0 && drift < 0.06);
    assert_true(fabs(off - (BSP_SKIN + drift)) < 1e-4);

    /* under gravity from rest on the slope it slides down with the slope's
     * acceleration g sin 45 and never sinks in */
    float p[3] = {0, 0, 2 * BSP_SKIN};
    float v[3] = {0, 0, 0};
    const float g = 800, dt = 1.0f / 64;
    const int steps = 64;
    for (int i = 0; i < steps; i++) {
        v[2] -= g * dt;
        r = bsp_move(m, bsp_sweep_hull0(m), p, v, dt, NULL);
        assert_int_equal(r.status, BSP_OK);
        memcpy(p, r.end, sizeof p);
        memcpy(v, r.velocity, sizeof v);
        off = plane_offset(n, d, p);
        assert_true(off > 0 && off <= BSP_SKIN_MAX);
    }
    /* after 1 s: speed along the slope g sin45 * t, less the last step's
     * gain not yet turned (it is added before the move), within 1% */
    double along = (v[0] - v[2]) / sqrt(2.0);
    double expect = g * sqrt(0.5) * steps * dt;
    assert_true(fabs(along - expect) / expect < 0.01);
    assert_true(v[1] == 0.0f);
    /* distance slid: about g sin45 t^2 / 2 */
    double dist = p[0] * sqrt(2.0);
    double expect_dist = 0.5 * g * sqrt(0.5);
    assert_true(fabs(dist - expect_dist) / expect_dist < 0.03);
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

/* A V-shaped groove along y with steep sides (normals (+-2, 0, 1)/sqrt5):
 * clipping against one side goes into the other, so the body has to follow
 * the crease, along y. */
static void test_crease(void **state)
{
    (void)state;
    bsp_sweep_set s;
    bsp_sweep_set_init(&s);
    /* left side: solid where z < -2x (x < 0 side rising to the left) */
    static const double left[6][4] = {{2, 0, 1, 0},     {-1, 0, 0, 500}, {0, 1, 0, 1000},
                                      {0, -1, 0, 1000}, {0, 0, -1, 100}, {1, 0, 0, 0.5}};
    static const double right[6][4] = {{-2, 0, 1, 0},    {1, 0, 0, 500},  {0, 1, 0, 1000},
                                       {0, -1, 0, 1000}, {0, 0, -1, 100}, {-1, 0, 0, 0.5}};
    assert_int_equal(bsp_sweep_set_add_rows(&s, left, 6, BSP_CONTENTS_SOLID), 0);
    assert_int_equal(bsp_sweep_set_add_rows(&s, right, 6, BSP_CONTENTS_SOLID), 0);
    bsp_model *m = bsp_sweep_model_build(&s);
    assert_non_null(m);
    const float pos[3] = {3, 0, 40}, vel[3] = {0, 30, -100};
    bsp_move_result r = bsp_move(m, bsp_sweep_hull0(m), pos, vel, 1.0f, NULL);
    assert_int_equal(r.status, BSP_OK);
    assert_int_equal(r.num_planes, 2);
    assert_int_equal(r.blocked, 0);
    /* along the crease, keeping all of the motion along y */
    assert_true(r.velocity[0] == 0.0f && r.velocity[1] == 30.0f && r.velocity[2] == 0.0f);
    /* in the groove's bottom, off both sides */
    assert_true(fabsf(r.end[0]) < 0.05f && r.end[2] > 0 && r.end[2] < 0.2f);
    /* y is never clipped: all 30 units of it */
    assert_true(fabsf(r.end[1] - 30.0f) < 1e-4f);
    /* a skin off both sides: z = skin * sqrt5 at x = 0, plus the overclip */
    assert_true(r.end[2] >= BSP_SKIN * sqrtf(5.0f) - 1e-4f && r.end[2] < 0.1f);
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), r.end));
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

/* Floor and two walls meeting at a corner: moving into all three stops. */
static void test_three_plane_corner(void **state)
{
    (void)state;
    bsp_sweep_set s;
    bsp_sweep_set_init(&s);
    add_box(&s, -200, -200, -16, 200, 200, 0);
    add_box(&s, 100, -200, 0, 116, 200, 200);
    add_box(&s, -200, 100, 0, 100, 116, 200);
    bsp_model *m = bsp_sweep_model_build(&s);
    assert_non_null(m);
    const float pos[3] = {95, 95, 5}, vel[3] = {100, 90, -80};
    bsp_move_result r = bsp_move(m, bsp_sweep_hull0(m), pos, vel, 1.0f, NULL);
    assert_int_equal(r.status, BSP_OK);
    assert_int_equal(r.num_planes, 3);
    assert_int_equal(r.blocked, 1);
    assert_true(r.velocity[0] == 0.0f && r.velocity[1] == 0.0f && r.velocity[2] == 0.0f);
    /* tucked into the corner, a skin off each plane */
    assert_true(r.end[0] < 100 && r.end[0] > 100 - BSP_SKIN_MAX);
    assert_true(r.end[1] < 100 && r.end[1] > 100 - BSP_SKIN_MAX);
    assert_true(r.end[2] > 0 && r.end[2] < BSP_SKIN_MAX);
    /* the first contact: the wall x = 100 after 0.05 s */
    assert_true(fabs(r.first_impact - (0.05 - (double)BSP_SKIN / 100)) < 1e-6);
    /* a fourth and later bumps are not needed; one bump is not enough */
    bsp_move_options o = bsp_default_move_options();
    o.max_bumps = 1;
    r = bsp_move(m, bsp_sweep_hull0(m), pos, vel, 1.0f, &o);
    assert_int_equal(r.num_planes, 1);
    assert_int_equal(r.blocked, 0);
    assert_false(bsp_sweep_blocked(m, bsp_sweep_hull0(m), r.end));
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

static void test_bounce(void **state)
{
    (void)state;
    bsp_model *m = floor_model();
    bsp_move_options o = bsp_default_move_options();
    o.restitution = 1.0f;
    const float pos[3] = {0, 0, 50}, vel[3] = {10, 0, -100};
    bsp_move_result r = bsp_move(m, bsp_sweep_hull0(m), pos, vel, 1.0f, &o);
    assert_int_equal(r.status, BSP_OK);
    assert_true(r.velocity[0] == 10.0f && r.velocity[1] == 0.0f && r.velocity[2] == 100.0f);
    assert_true(fabsf(r.end[2] - 50.0f) < 0.1f);
    assert_true(fabsf(r.end[0] - 10.0f) < 1e-3f);
    /* half restitution */
    o.restitution = 0.5f;
    r = bsp_move(m, bsp_sweep_hull0(m), pos, vel, 1.0f, &o);
    assert_true(r.velocity[0] == 10.0f && r.velocity[2] == 50.0f);
    assert_true(fabsf(r.end[2] - 25.0f) < 0.1f);
    bsp_model_free(m);
}

static void test_stop_speed(void **state)
{
    (void)state;
    bsp_model *m = floor_model();
    bsp_move_options o = bsp_default_move_options();
    o.stop_speed = 5;
    const float pos[3] = {0, 0, 10}, slow[3] = {3, 0, 0}, fast[3] = {4, 0, -100};
    bsp_move_result r = bsp_move(m, bsp_sweep_hull0(m), pos, slow, 1.0f, &o);
    assert_memory_equal(r.end, pos, sizeof pos);
    assert_true(r.velocity[0] == 0.0f);
    /* after landing only 4 units/s are left: below stop_speed */
    r = bsp_move(m, bsp_sweep_hull0(m), pos, fast, 1.0f, &o);
    assert_true(r.velocity[0] == 0.0f && r.velocity[2] == 0.0f);
    assert_true(fabsf(r.end[2] - BSP_SKIN) < 1e-5f);
    bsp_model_free(m);
}

/* Each option out of range is named with its value; in range is BSP_OK. */
static void test_check_options_names_the_field(void **state)
{
    (void)state;
    bsp_error err;
    assert_int_equal(bsp_move_check_options(NULL, &err), BSP_OK);
    assert_int_equal(err.status, BSP_OK);
    bsp_move_options o = bsp_default_move_options();
    assert_int_equal(bsp_move_check_options(&o, &err), BSP_OK);
    o.max_bumps = BSP_MOVE_MAX_BUMPS + 1;
    assert_int_equal(bsp_move_check_options(&o, &err), BSP_ERR_RANGE);
    assert_int_equal(err.status, BSP_ERR_RANGE);
    assert_string_equal(err.message, "bsp_move_options.max_bumps = 65 is outside 1..64");
    o = bsp_default_move_options();
    o.restitution = NAN;
    assert_int_equal(bsp_move_check_options(&o, &err), BSP_ERR_RANGE);
    assert_string_equal(err.message, "bsp_move_options.restitution = nan is outside 0..1");
    o = bsp_default_move_options();
    o.skin = 0.5f;
    assert_int_equal(bsp_move_check_options(&o, &err), BSP_ERR_RANGE);
    assert_string_equal(err.message, "bsp_move_options.skin = 0.5 is outside 0..0.0625");
    o.skin = -0.25f;
    assert_int_equal(bsp_move_check_options(&o, &err), BSP_ERR_RANGE);
    assert_string_equal(err.message, "bsp_move_options.skin = -0.25 is outside 0..0.0625");
    o = bsp_default_move_options();
    o.stop_speed = -2;
    assert_int_equal(bsp_move_check_options(&o, NULL), BSP_ERR_RANGE);
    assert_int_equal(bsp_move_check_options(&o, &err), BSP_ERR_RANGE);
    assert_string_equal(err.message, "bsp_move_options.stop_speed = -2 is not a finite speed >= 0");
    /* the first field out of range is the one named */
    o.max_bumps = 0;
    assert_int_equal(bsp_move_check_options(&o, &err), BSP_ERR_RANGE);
    assert_string_equal(err.message, "bsp_move_options.max_bumps = 0 is outside 1..64");
}

static void test_errors_and_start_solid(void **state)
{
    (void)state;
    bsp_model *m = floor_model();
    const bsp_hull *h = bsp_sweep_hull0(m);
    const float pos[3] = {0, 0, 10}, vel[3] = {1, 2, 3};
    const float nan3[3] = {NAN, 0, 0}, inside[3] = {0, 0, -5};
    bsp_move_result r = bsp_move(NULL, h, pos, vel, 1, NULL);
    assert_int_equal(r.status, BSP_ERR_ARGUMENT);
    assert_memory_equal(r.end, pos, sizeof pos);
    assert_memory_equal(r.velocity, vel, sizeof vel);
    assert_int_equal(bsp_move(m, NULL, pos, vel, 1, NULL).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_move(m, h, NULL, vel, 1, NULL).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_move(m, h, pos, NULL, 1, NULL).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_move(m, h, nan3, vel, 1, NULL).status, BSP_ERR_NONFINITE);
    r = bsp_move(m, h, pos, nan3, 1, NULL);
    assert_int_equal(r.status, BSP_ERR_NONFINITE);
    assert_memory_equal(r.end, pos, sizeof pos);
    assert_int_equal(bsp_move(m, h, pos, vel, NAN, NULL).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_move(m, h, pos, vel, INFINITY, NULL).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_move(m, h, pos, vel, -0.1f, NULL).status, BSP_ERR_RANGE);
    bsp_move_options o = bsp_default_move_options();
    o.max_bumps = 0;
    assert_int_equal(bsp_move(m, h, pos, vel, 1, &o).status, BSP_ERR_RANGE);
    o.max_bumps = BSP_MOVE_MAX_BUMPS + 1;
    assert_int_equal(bsp_move(m, h, pos, vel, 1, &o).status, BSP_ERR_RANGE);
    o.max_bumps = BSP_MOVE_MAX_BUMPS;
    assert_int_equal(bsp_move(m, h, pos, vel, 1, &o).status, BSP_OK);
    o = bsp_default_move_options();
    o.restitution = 1.5f;
    assert_int_equal(bsp_move(m, h, pos, vel, 1, &o).status, BSP_ERR_RANGE);
    o.restitution = -0.5f;
    assert_int_equal(bsp_move(m, h, pos, vel, 1, &o).status, BSP_ERR_RANGE);
    o = bsp_default_move_options();
    o.skin = 1;
    assert_int_equal(bsp_move(m, h, pos, vel, 1, &o).status, BSP_ERR_RANGE);
    o = bsp_default_move_options();
    o.stop_speed = -1;
    assert_int_equal(bsp_move(m, h, pos, vel, 1, &o).status, BSP_ERR_RANGE);
    o.stop_speed = INFINITY;
    assert_int_equal(bsp_move(m, h, pos, vel, 1, &o).status, BSP_ERR_RANGE);
    /* starting in solid: reported, not moved */
    r = bsp_move(m, h, inside, vel, 1, NULL);
    assert_int_equal(r.status, BSP_OK);
    assert_int_equal(r.start_solid, 1);
    assert_memory_equal(r.end, inside, sizeof inside);
    assert_memory_equal(r.velocity, vel, sizeof vel);
    /* leaving the accepted range: stays at the last free point */
    const float fast[3] = {1e6f, 0, 0};
    r = bsp_move(m, h, pos, fast, 1, NULL);
    assert_int_equal(r.status, BSP_ERR_RANGE);
    assert_memory_equal(r.end, pos, sizeof pos);
    bsp_model_free(m);
}

/* ---- random walks --------------------------------------------------------- */

/* Number of random Euler steps: BSP_TEST_MOVE_STEPS overrides (e.g. for
 * sanitizer runs); 100000 by default. */
static long walk_steps(void)
{
    const char *env = getenv("BSP_TEST_MOVE_STEPS");
    long n = env ? strtol(env, NULL, 10) : 0;
    return n > 0 ? n : 100000;
}

/* A closed room [-200,200]^3 with walls `wall` thick and pillars, ramps and
 * a thin slab inside; sets[1] is the same expanded for a player box. */
static void room(bsp_sweep_set *s, double wall)
{
    bsp_sweep_set_init(s);
    double t = wall, r = 200;
    add_box(s, -r - t, -r - t, -r - t, r + t, r + t, -r);
    add_box(s, -r - t, -r - t, r, r + t, r + t, r + t);
    add_box(s, -r - t, -r - t, -r, -r, r + t, r);
    add_box(s, r, -r - t, -r, r + t, r + t, r);
    add_box(s, -r, -r - t, -r, r, -r, r);
    add_box(s, -r, r, -r, r, r + t, r);
    add_box(s, -50, -50, -200, -30, -30, 200);           /* pillar */
    add_box(s, 60, -150, -200, 61, 150, 50);             /* a 1-unit wall */
    add_box(s, -150, 60, -100, 150, 61, 100);            /* another */
    /* a 45 degree ramp */
    static const double ramp[6][4] = {{1, 0, 1, -120}, {1, 0, 0, 0},     {0, 1, 0, -60},
                                      {0, -1, 0, 190}, {0, 0, -1, 200}, {-1, 0, 0, 150}};
    assert_int_equal(bsp_sweep_set_add_rows(s, ramp, 6, BSP_CONTENTS_SOLID), 0);
}

static void random_walks(const bsp_model *m, const bsp_hull *h, double inner, double thinnest,
                         uint64_t seed, long steps)
{
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    const int walkers = 64;
    float p[64][3], v[64][3];
    for (int w = 0; w < walkers; w++) {
        do {
            for (int a = 0; a < 3; a++)
                p[w][a] = (float)bsp_test_rng_uniform(&r, -inner, inner);
        } while (bsp_sweep_blocked(m, h, p[w]));
        memset(v[w], 0, sizeof v[w]);
    }
    const float dt = 1.0f / 64;
    bsp_move_options o = bsp_default_move_options();
    long failures = 0, touched = 0;
    for (long i = 0; i < steps && failures == 0; i++) {
        int w = (int)(i % walkers);
        /* speeds up to ten times the thinnest wall per step, now and then
         * far faster, now and then bouncy */
        if (bsp_test_rng_int(&r, 0, 15) == 0) {
            double top = bsp_test_rng_int(&r, 0, 9) == 0 ? 2000 : 10 * thinnest;
            for (int a = 0; a < 3; a++)
                v[w][a] = (float)(bsp_test_rng_uniform(&r, -1, 1) * top / dt / sqrt(3.0));
        }
        v[w][2] -= 800 * dt;
        o.restitution = bsp_test_rng_int(&r, 0, 3) == 0 ? 0.5f : 0.0f;
        float before[3];
        memcpy(before, p[w], sizeof before);
        bsp_move_result res = bsp_move(m, h, p[w], v[w], dt, &o);
        int outside = 0;
        for (int a = 0; a < 3; a++)
            if (fabsf(res.end[a]) >= inner)
                outside = 1;
        /* Nor may a step pass through the 1-unit walls at 60..61: when the
         * path (no longer than the speed allows; a clip never adds more
         * than 1/1024 of it) cannot reach the wall's edges, its ends stay
         * on the same side. */
        double len = 1.01 * dt *
                     sqrt((double)v[w][0] * v[w][0] + (double)v[w][1] * v[w][1] +
                          (double)v[w][2] * v[w][2]);
        double grow = h->maxs[0]; /* the player box reaches this much further */
        int crossed =
            ((before[0] < 60 - grow) != (res.end[0] < 60 - grow) &&
             (before[0] > 61 + grow) != (res.end[0] > 61 + grow) &&
             fabs(before[1]) + len < 150 + grow && before[2] + len < 50 + grow &&
             before[2] - len > -200 + grow) ||
            ((before[1] < 60 - grow) != (res.end[1] < 60 - grow) &&
             (before[1] > 61 + grow) != (res.end[1] > 61 + grow) &&
             fabs(before[0]) + len < 150 + grow && fabs(before[2]) + len < 100 + grow);
        if (res.status != BSP_OK || res.start_solid || bsp_sweep_blocked(m, h, res.end) || outside ||
            crossed) {
            printf("seed %llu step %ld walker %d: status %d start_solid %d in solid %d "
                   "outside %d crossed %d: (%.9g %.9g %.9g) v (%.9g %.9g %.9g) -> (%.9g %.9g %.9g)\n",
                   (unsigned long long)seed, i, w, res.status, res.start_solid,
                   bsp_sweep_blocked(m, h, res.end), outside, crossed, before[0], before[1],
                   before[2], v[w][0], v[w][1], v[w][2], res.end[0], res.end[1], res.end[2]);
            failures++;
        }
        touched += res.num_planes > 0;
        memcpy(p[w], res.end, sizeof p[w]);
        memcpy(v[w], res.velocity, sizeof v[w]);
        for (int a = 0; a < 3; a++)
            if (!isfinite(v[w][a]) || fabsf(v[w][a]) > 1e6f)
                v[w][a] = 0;
    }
    assert_int_equal(failures, 0);
    /* most steps end up resting or sliding on something */
    assert_true(touched > steps / 4);
}

static void test_random_walks_point_hull(void **state)
{
    (void)state;
    bsp_sweep_set s;
    room(&s, 1);
    bsp_model *m = bsp_sweep_model_build(&s);
    assert_non_null(m);
    random_walks(m, bsp_sweep_hull0(m), 200, 1, 42, walk_steps());
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

static void test_random_walks_player_hull(void **state)
{
    (void)state;
    bsp_sweep_set s, x;
    room(&s, 1);
    bsp_sweep_set_init(&x);
    const float mins[3] = {-16, -16, -24}, maxs[3] = {16, 16, 32};
    assert_int_equal(bsp_sweep_set_expand(&s, mins, maxs, &x), 0);
    bsp_model *m = bsp_sweep_model_build_box(&s, &x, mins, maxs);
    assert_non_null(m);
    /* inside the room the origin stays 16 off the side walls, 24 off the
     * floor and 32 off the ceiling */
    random_walks(m, &m->hulls[1], 200 - 16, 1, 43, walk_steps() / 2);
    bsp_model_free(m);
    bsp_sweep_set_free(&x);
    bsp_sweep_set_free(&s);
}

/* Enclosed: sweeps along the six axis directions all hit within 4096. */
static int enclosed(const bsp_model *m, const bsp_hull *h, const float p[3])
{
    for (int a = 0; a < 6; a++) {
        float e[3] = {p[0], p[1], p[2]};
        e[a / 2] += a % 2 ? -4096.0f : 4096.0f;
        if (!(bsp_trace_line(m, h, p, e).fraction < 1.0f))
            return 0;
    }
    return 1;
}

/* Walkers with random kicks through a compiled level, point and player
 * hull: never in solid. In a sealed level (E1M1) walkers start enclosed,
 * fall under gravity and must never leave the level's bounds, which would
 * mean passing a wall; in an open one they bounce about without gravity
 * and start again elsewhere when they leave. */
static void level_walks(const char *text, size_t len, uint64_t seed, long steps, int sealed)
{
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    assert_non_null(m);
    float lo[3], hi[3];
    assert_int_equal(bsp_model_submodel_bounds(m, 0, lo, hi), BSP_OK);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    enum { W = 32 };
    bsp_move_options o = bsp_default_move_options();
    if (!sealed)
        o.restitution = 0.5f;
    for (int hull = 0; hull < 2; hull++) {
        const bsp_hull *h = bsp_model_hull(m, 0, hull);
        float p[W][3], v[W][3];
        long failures = 0, touched = 0;
        const float dt = 1.0f / 60;
        for (long i = 0; i < steps + W && failures == 0; i++) {
            int w = (int)(i % W);
            int fresh = i < W;
            if (!fresh && !sealed)
                for (int a = 0; a < 3; a++)
                    if (p[w][a] < lo[a] - 64 || p[w][a] > hi[a] + 64)
                        fresh = 1;
            if (fresh) {
                do {
                    for (int a = 0; a < 3; a++)
                        p[w][a] = (float)bsp_test_rng_uniform(&r, lo[a], hi[a]);
                } while (bsp_sweep_blocked(m, h, p[w]) || (sealed && !enclosed(m, h, p[w])));
                memset(v[w], 0, sizeof v[w]);
            }
            if (bsp_test_rng_int(&r, 0, 15) == 0)
                for (int a = 0; a < 3; a++)
                    v[w][a] = (float)bsp_test_rng_uniform(&r, -3000, 3000);
            if (sealed)
                v[w][2] -= 800 * dt;
            bsp_move_result res = bsp_move(m, h, p[w], v[w], dt, &o);
            int out = 0;
            for (int a = 0; a < 3; a++)
                if (sealed && (res.end[a] < lo[a] || res.end[a] > hi[a]))
                    out = 1;
            if (res.status != BSP_OK || res.start_solid || bsp_sweep_blocked(m, h, res.end) || out) {
                printf("seed %llu hull %d step %ld: status %d out %d (%.9g %.9g %.9g) v (%.9g "
                       "%.9g %.9g) -> (%.9g %.9g %.9g)\n",
                       (unsigned long long)seed, hull, i, res.status, out, p[w][0], p[w][1],
                       p[w][2], v[w][0], v[w][1], v[w][2], res.end[0], res.end[1], res.end[2]);
                failures++;
            }
            touched += res.num_planes > 0;
            memcpy(p[w], res.end, sizeof p[w]);
            memcpy(v[w], res.velocity, sizeof v[w]);
        }
        assert_int_equal(failures, 0);
        assert_true(touched > steps / 20);
    }
    bsp_model_free(m);
}

static void test_walks_e1m1(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    assert_non_null(text);
    level_walks(text, len, 51, walk_steps() / 5, 1);
    free(text);
}

static void test_walks_generated_level(void **state)
{
    (void)state;
    bsp_levelgen_options o = bsp_levelgen_defaults();
    o.num_brushes = 120;
    o.extent = 512;
    size_t len;
    char *text = bsp_levelgen(52, &o, &len);
    assert_non_null(text);
    level_walks(text, len, 52, walk_steps() / 5, 0);
    free(text);
}

static void test_deterministic(void **state)
{
    (void)state;
    bsp_sweep_set s;
    room(&s, 1);
    bsp_model *m = bsp_sweep_model_build(&s);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 8);
    for (int i = 0; i < 300; i++) {
        float p[3], v[3];
        for (int a = 0; a < 3; a++) {
            p[a] = (float)bsp_test_rng_uniform(&r, -190, 190);
            v[a] = (float)bsp_test_rng_uniform(&r, -5000, 5000);
        }
        bsp_move_result a = bsp_move(m, bsp_sweep_hull0(m), p, v, 1.0f / 30, NULL);
        bsp_move_result b = bsp_move(m, bsp_sweep_hull0(m), p, v, 1.0f / 30, NULL);
        assert_memory_equal(&a, &b, sizeof a);
    }
    bsp_model_free(m);
    bsp_sweep_set_free(&s);
}

/* ---- moves against a world ------------------------------------------------------ */

static const bsp_world_shape player_shape = {{-16, -16, -24}, {16, 16, 32}, 0};

static bsp_model *compile_file(const char *path)
{
    size_t len;
    char *text = bsp_test_read_file(path, &len);
    assert_non_null(text);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    free(text);
    if (!m)
        fail_msg("%s: %s", path, err.message);
    return m;
}

static bsp_world *point_world(const bsp_model *m)
{
    bsp_error err;
    bsp_world *w = bsp_world_create(m, bsp_model_hull(m, 0, 0), &err);
    if (!w)
        fail_msg("bsp_world_create: %s", err.message);
    return w;
}

/* door.map: the player box walks into the closed door, slides along it
 * and stops in the doorway's corner; each contact names what it hit. */
static void test_world_move_door(void **state)
{
    (void)state;
    bsp_model *m = compile_file("data/door.map");
    bsp_world *w = point_world(m);
    const float shut[3] = {0, 0, 0};
    assert_int_equal(bsp_world_set_submodel(w, 1, shut), BSP_OK);
    const float pos[3] = {-100, 0, 25}, vel[3] = {400, 100, 0};
    bsp_world_move_result r = bsp_world_move(w, &player_shape, pos, vel, 1.0f, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r.move.status, BSP_OK);
    /* the door's face x = -4, the box's half width 16 */
    /* (sliding clips 1/1024 more than the velocity into the plane, which
     * moves the body off it a little) */
    assert_true(r.move.end[0] <= -20.0f - BSP_SKIN && r.move.end[0] > -20.5f);
    /* slid along it to the doorway's side y = 64 */
    assert_true(r.move.end[1] <= 48.0f - BSP_SKIN && r.move.end[1] > 47.5f);
    assert_true(r.num_contacts >= 2);
    assert_int_equal(r.contacts[0].hit, BSP_WORLD_HIT_SUBMODEL);
    assert_int_equal(r.contacts[0].submodel, 1);
    assert_int_equal(r.contacts[0].object_id, BSP_WORLD_NO_ID);
    assert_true(r.contacts[0].plane.normal[0] == -1.0f);
    assert_float_equal(r.contacts[0].time, (80.0f - BSP_SKIN) / 400.0f, 1e-4f);
    assert_int_equal(r.contacts[1].hit, BSP_WORLD_HIT_STATIC);
    assert_int_equal(r.contacts[1].submodel, 0);
    assert_true(r.contacts[1].plane.normal[1] == -1.0f);
    assert_true(r.contacts[1].time > r.contacts[0].time);
    assert_int_equal(r.move.num_planes, 2);
    /* the door opened (raised out of the doorway) or made non-solid: through */
    const float open[3] = {0, 0, 200}, straight[3] = {400, 0, 0};
    for (int k = 0; k < 2; k++) {
        if (k == 0) {
            assert_int_equal(bsp_world_set_submodel(w, 1, open), BSP_OK);
        } else {
            assert_int_equal(bsp_world_set_submodel(w, 1, shut), BSP_OK);
            assert_int_equal(bsp_world_set_collision(w, 1, BSP_COLLIDE_NONE), BSP_OK);
        }
        r = bsp_world_move(w, &player_shape, pos, straight, 1.0f, BSP_WORLD_NO_ID, NULL);
        assert_int_equal(r.num_contacts, 0);
        assert_float_equal(r.move.end[0], 300.0f, 1e-4f);
    }
    /* a sphere of radius 20 against the same wall beside the doorway */
    assert_int_equal(bsp_world_set_collision(w, 1, BSP_COLLIDE_SOLID), BSP_OK);
    const bsp_world_shape ball = {{0, 0, 0}, {0, 0, 0}, 20};
    const float bpos[3] = {-100, 150, 60};
    r = bsp_world_move(w, &ball, bpos, straight, 1.0f, BSP_WORLD_NO_ID, NULL);
    assert_float_equal(r.move.end[0], -28.0f - BSP_SKIN, 2e-3f);
    assert_int_equal(r.contacts[0].hit, BSP_WORLD_HIT_STATIC);
    /* a box the model has no hull for moves over the brushes; grown by a
     * radius it has nothing to go through */
    const bsp_world_shape odd = {{-4, -4, -4}, {4, 4, 4}, 0}, odd_round = {{-4, -4, -4}, {4, 4, 4}, 1};
    r = bsp_world_move(w, &odd, pos, vel, 1.0f, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r.move.status, BSP_OK);
    r = bsp_world_move(w, &odd_round, pos, vel, 1.0f, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r.move.status, BSP_ERR_NO_HULL);
    assert_memory_equal(r.move.end, pos, sizeof pos);
    assert_int_equal(bsp_world_move(NULL, &ball, pos, vel, 1, 0, NULL).move.status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_move(w, NULL, pos, vel, 1, 0, NULL).move.status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_move(w, &ball, NULL, vel, 1, 0, NULL).move.status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_move(w, &ball, pos, NULL, 1, 0, NULL).move.status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_move(w, &ball, pos, vel, -1, 0, NULL).move.status, BSP_ERR_RANGE);
    bsp_world_free(w);
    bsp_model_free(m);
}

/* Objects block moves and are reported by id; the mover's own id is
 * skipped; a box object stops a sphere on its face. */
static void test_world_move_objects(void **state)
{
    (void)state;
    bsp_model *m = floor_model();
    bsp_world *w = point_world(m);
    const float bmins[3] = {100, -50, 0}, bmaxs[3] = {140, 50, 60};
    assert_int_equal(bsp_world_insert_box(w, 42, bmins, bmaxs), BSP_OK);
    const float self[3] = {0, 0, 20};
    assert_int_equal(bsp_world_insert(w, 7, self, 10), BSP_OK);
    const bsp_world_shape ball = {{0, 0, 0}, {0, 0, 0}, 10};
    const float vel[3] = {200, 0, 0};
    bsp_world_move_result r = bsp_world_move(w, &ball, self, vel, 1.0f, 7, NULL);
    assert_int_equal(r.move.status, BSP_OK);
    assert_int_equal(r.move.start_solid, 0);
    assert_float_equal(r.move.end[0], 90.0f - BSP_SKIN, 1e-4f);
    assert_true(r.num_contacts == 1);
    assert_int_equal(r.contacts[0].hit, BSP_WORLD_HIT_OBJECT);
    assert_int_equal(r.contacts[0].object_id, 42);
    assert_int_equal(r.contacts[0].submodel, -1);
    assert_true(r.contacts[0].plane.normal[0] == -1.0f);
    /* not skipping itself: it starts inside its own sphere and leaves it,
     * which does not block: the same move */
    bsp_world_move_result r2 = bsp_world_move(w, &ball, self, vel, 1.0f, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r2.move.start_solid, 0);
    assert_memory_equal(r2.move.end, r.move.end, sizeof r.move.end);
    /* a sphere inside a box object, moving but not out of it, stays */
    const float inbox[3] = {110, 0, 30};
    r2 = bsp_world_move(w, &ball, inbox, vel, 0.05f, 7, NULL);
    assert_memory_equal(r2.move.end, inbox, sizeof inbox);
    assert_true(r2.move.velocity[0] == 0.0f);
    /* falling onto the box's top: lands, slides on along +x */
    const float above[3] = {120, 0, 200}, fall[3] = {30, 0, -400};
    r = bsp_world_move(w, &ball, above, fall, 1.0f, 7, NULL);
    assert_true(r.move.end[2] >= 70.0f + BSP_SKIN && r.move.end[2] < 70.5f);
    assert_true(r.move.end[0] > 135.0f);
    assert_int_equal(r.contacts[0].object_id, 42);
    assert_true(r.contacts[0].plane.normal[2] == 1.0f);
    bsp_world_free(w);
    bsp_model_free(m);
}

/* With nothing placed and no objects a world move is bsp_move, bit for
 * bit, for the point and the player hull. */
static void test_world_move_equals_move(void **state)
{
    (void)state;
    bsp_levelgen_options lo = bsp_levelgen_defaults();
    lo.num_brushes = 80;
    lo.extent = 512;
    size_t len;
    char *text = bsp_levelgen(61, &lo, &len);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    free(text);
    assert_non_null(m);
    bsp_world *w = point_world(m);
    const bsp_world_shape point = {{0, 0, 0}, {0, 0, 0}, 0};
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 61);
    int moved = 0;
    for (int i = 0; i < 2000; i++) {
        int hull = i % 2;
        const bsp_hull *h = bsp_model_hull(m, 0, hull);
        float p[3], v[3];
        for (int a = 0; a < 3; a++) {
            p[a] = (float)bsp_test_rng_uniform(&r, -600, 600);
            v[a] = (float)bsp_test_rng_uniform(&r, -3000, 3000);
        }
        bsp_move_result a = bsp_move(m, h, p, v, 1.0f / 20, NULL);
        bsp_world_move_result b =
            bsp_world_move(w, hull ? &player_shape : &point, p, v, 1.0f / 20, BSP_WORLD_NO_ID, NULL);
        assert_memory_equal(&a, &b.move, sizeof a);
        assert_int_equal(b.num_contacts, a.num_planes > 0 ? b.num_contacts : 0);
        for (int k = 0; k < b.num_contacts; k++)
            assert_int_equal(b.contacts[k].hit, BSP_WORLD_HIT_STATIC);
        moved += a.num_planes > 0;
    }
    assert_true(moved > 200);
    bsp_world_free(w);
    bsp_model_free(m);
}

/* Movers among placed doors and a crowd of objects: never ending inside
 * the level, a door or an object (by brute force over the objects). */
static void test_world_move_random_never_inside(void **state)
{
    (void)state;
    bsp_levelgen_options lo = bsp_levelgen_defaults();
    lo.num_brushes = 80;
    lo.extent = 512;
    lo.num_entities = 3;
    size_t len;
    char *text = bsp_levelgen(62, &lo, &len);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    free(text);
    assert_non_null(m);
    bsp_world *w = point_world(m);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 62);
    enum { OBJ = 300, MOVERS = 16 };
    float oc[OBJ][3], orad[OBJ];
    float mp[MOVERS][3], mv[MOVERS][3];
    memset(mp, 0, sizeof mp);
    memset(mv, 0, sizeof mv);
    const bsp_world_shape shapes[3] = {{{0, 0, 0}, {0, 0, 0}, 6}, {{-16, -16, -24}, {16, 16, 32}, 0},
                                       {{0, 0, 0}, {0, 0, 0}, 0}};
    int bad = 0, contacts[4] = {0, 0, 0, 0};
    for (int frame = 0; frame < 1500 && !bad; frame++) {
        bsp_world_begin_frame(w);
        for (int sm = 1; sm < bsp_model_get_info(m).num_submodels; sm++) {
            float o[3] = {0, 0, (float)(frame % 100)};
            assert_int_equal(bsp_world_set_submodel(w, sm, o), BSP_OK);
        }
        if (frame % 50 == 0)
            for (int i = 0; i < OBJ; i++) {
                for (int a = 0; a < 3; a++)
                    oc[i][a] = (float)bsp_test_rng_uniform(&r, -500, 500);
                orad[i] = (float)bsp_test_rng_uniform(&r, 1, 24);
            }
        for (int i = 0; i < OBJ; i++)
            assert_int_equal(bsp_world_insert(w, (uint32_t)(1000 + i), oc[i], orad[i]), BSP_OK);
        for (int k = 0; k < MOVERS; k++) {
            const bsp_world_shape *sh = &shapes[k % 3];
            bsp_world_trace_result here = bsp_world_trace_shape(w, sh, mp[k], mp[k], BSP_WORLD_NO_ID, NULL);
            if (frame == 0 || here.trace.start_solid || (k % 4 == 0 && frame % 20 == 0)) {
                /* (re)start at a free place */
                /* a quarter of them beside a door */
                float lo3[3] = {-500, -500, -500}, hi3[3] = {500, 500, 500};
                if (k % 4 == 0) {
                    int sm = 1 + k / 4 % (bsp_model_get_info(m).num_submodels - 1);
                    assert_int_equal(bsp_model_submodel_bounds(m, sm, lo3, hi3), BSP_OK);
                    for (int a = 0; a < 3; a++) {
                        lo3[a] -= 48;
                        hi3[a] += 48;
                    }
                }
                do {
                    for (int a = 0; a < 3; a++)
                        mp[k][a] = (float)bsp_test_rng_uniform(&r, lo3[a], hi3[a]);
                    here = bsp_world_trace_shape(w, sh, mp[k], mp[k], BSP_WORLD_NO_ID, NULL);
                } while (here.trace.start_solid);
                if (k % 4 == 0)
                    for (int a = 0; a < 3; a++)
                        mv[k][a] = (0.5f * (lo3[a] + hi3[a]) + (a == 2 ? (float)(frame % 100) : 0.0f) -
                                    mp[k][a]) * 3.0f;
            }
            if (k % 4 && bsp_test_rng_int(&r, 0, 7) == 0)
                for (int a = 0; a < 3; a++)
                    mv[k][a] = (float)bsp_test_rng_uniform(&r, -2000, 2000);
            bsp_world_move_result res = bsp_world_move(w, sh, mp[k], mv[k], 1.0f / 30, BSP_WORLD_NO_ID, NULL);
            float start_at[3];
            memcpy(start_at, mp[k], sizeof start_at);
            if (res.move.status != BSP_OK)
                fail_msg("frame %d mover %d: status %d at %g %g %g v %g %g %g", frame, k,
                         res.move.status, mp[k][0], mp[k][1], mp[k][2], mv[k][0], mv[k][1], mv[k][2]);
            for (int c = 0; c < res.num_contacts; c++)
                contacts[res.contacts[c].hit]++;
            /* brute force over the objects: the end is clear of all */
            for (int i = 0; i < OBJ; i++) {
                double g = 0.0, g0 = 0.0;
                for (int a = 0; a < 3; a++) {
                    double lo_a = (double)res.move.end[a] + sh->mins[a], hi_a = (double)res.move.end[a] + sh->maxs[a];
                    double q = oc[i][a] < lo_a ? lo_a - oc[i][a] : oc[i][a] > hi_a ? oc[i][a] - hi_a : 0.0;
                    g += q * q;
                    lo_a = (double)start_at[a] + sh->mins[a];
                    hi_a = (double)start_at[a] + sh->maxs[a];
                    q = oc[i][a] < lo_a ? lo_a - oc[i][a] : oc[i][a] > hi_a ? oc[i][a] - hi_a : 0.0;
                    g0 += q * q;
                }
                /* (an object it started in may still hold it) */
                if (sqrt(g) <= (double)orad[i] + sh->radius && sqrt(g0) > (double)orad[i] + sh->radius) {
                    printf("frame %d mover %d: ends inside object %d\n", frame, k, i);
                    bad = 1;
                }
            }
            /* and clear of the level and the doors */
            bsp_world_trace_result after =
                bsp_world_trace_shape(w, sh, res.move.end, res.move.end, BSP_WORLD_NO_ID, NULL);
            if (after.trace.start_solid && !res.move.start_solid) {
                printf("frame %d mover %d: ends in solid (hit %d)\n", frame, k, after.hit);
                bad = 1;
            }
            memcpy(mp[k], res.move.end, sizeof mp[k]);
            memcpy(mv[k], res.move.velocity, sizeof mv[k]);
        }
    }
    assert_int_equal(bad, 0);
    for (int k = 1; k < 4; k++)
        if (contacts[k] < 10)
            fail_msg("only %d contacts of kind %d", contacts[k], k);
    bsp_world_free(w);
    bsp_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_options),
        cmocka_unit_test(test_free_flight),
        cmocka_unit_test(test_land_on_floor),
        cmocka_unit_test(test_slide_along_floor),
        cmocka_unit_test(test_slide_down_ramp),
        cmocka_unit_test(test_crease),
        cmocka_unit_test(test_three_plane_corner),
        cmocka_unit_test(test_bounce),
        cmocka_unit_test(test_stop_speed),
        cmocka_unit_test(test_check_options_names_the_field),
        cmocka_unit_test(test_errors_and_start_solid),
        cmocka_unit_test(test_random_walks_point_hull),
        cmocka_unit_test(test_random_walks_player_hull),
        cmocka_unit_test(test_walks_e1m1),
        cmocka_unit_test(test_walks_generated_level),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_world_move_door),
        cmocka_unit_test(test_world_move_objects),
        cmocka_unit_test(test_world_move_equals_move),
        cmocka_unit_test(test_world_move_random_never_inside),
    };
    return cmocka_run_group_tests_name("move", tests, NULL, NULL);
}
