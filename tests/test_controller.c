/* The player controller (src/controller.c) on the small test levels:
 * stairs, ramps, water, jumps, unsticking, errors, a million random
 * frames never in solid, and bit-identical paths. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bsphull.h"
#include "bsphull_compile.h"
#include "testutil.h"

typedef struct level {
    bsp_model *m;
    bsp_world *w;
} level;

static level load(const char *path)
{
    size_t len;
    char *text = bsp_test_read_file(path, &len);
    assert_non_null(text);
    bsp_error err;
    level lv;
    lv.m = bsp_compile_map(text, len, NULL, &err);
    free(text);
    if (!lv.m)
        fail_msg("%s: %s", path, err.message);
    lv.w = bsp_world_create(lv.m, bsp_model_hull(lv.m, 0, 0), &err);
    if (!lv.w)
        fail_msg("%s: %s", path, err.message);
    return lv;
}

static void unload(level *lv)
{
    bsp_world_free(lv->w);
    bsp_model_free(lv->m);
}

static bsp_controller_state at(float x, float y, float z)
{
    bsp_controller_state st;
    memset(&st, 0, sizeof st);
    st.origin[0] = x;
    st.origin[1] = y;
    st.origin[2] = z;
    return st;
}

/* Is the controller's box at p free of the level (and what the world holds)? */
static int free_at(const bsp_world *w, const bsp_controller_def *d, const float p[3])
{
    bsp_world_shape sh = {{d->mins[0], d->mins[1], d->mins[2]}, {d->maxs[0], d->maxs[1], d->maxs[2]}, 0};
    bsp_world_trace_result t = bsp_world_trace_shape(w, &sh, p, p, BSP_WORLD_NO_ID, NULL);
    return t.trace.status == BSP_OK && !t.trace.start_solid;
}

/* Runs frames of constant input; returns how many steps were climbed. */
static int run(const level *lv, const bsp_controller_def *d, bsp_controller_state *st,
               const bsp_controller_input *in, int frames, float *max_z)
{
    int steps = 0;
    for (int f = 0; f < frames; f++) {
        bsp_controller_result r = bsp_controller_step(lv->w, d, st, in, 1.0f / 60);
        assert_int_equal(r.status, BSP_OK);
        assert_int_equal(r.stuck, 0);
        if (!free_at(lv->w, d, st->origin))
            fail_msg("frame %d: in solid at %g %g %g", f, st->origin[0], st->origin[1], st->origin[2]);
        steps += r.stepped;
        if (max_z && st->origin[2] > *max_z)
            *max_z = st->origin[2];
    }
    return steps;
}

/* stairs.map: eight steps of 16 up to a landing at z = 128. */
static void test_climbs_stairs(void **state)
{
    (void)state;
    level lv = load("data/stairs.map");
    bsp_controller_def d = bsp_default_controller_def();
    bsp_controller_state st = at(-200, 0, 30);
    bsp_controller_input in = {{320, 0, 0}, 0};
    int steps = run(&lv, &d, &st, &in, 300, NULL);
    /* on the landing, standing on it */
    assert_true(st.origin[0] > 300.0f);
    assert_float_equal(st.origin[2], 128.0f + 24.0f, 0.2f);
    assert_int_equal(st.on_ground, 1);
    assert_true(st.ground_plane.normal[2] == 1.0f);
    assert_true(steps >= 8);
    /* without step-up it stops at the first step (x = 0, box half width 16) */
    d.step_height = 0.0f;
    st = at(-200, 0, 30);
    run(&lv, &d, &st, &in, 300, NULL);
    assert_true(st.origin[0] < -16.0f && st.origin[0] > -16.5f);
    assert_float_equal(st.origin[2], 24.0f, 0.2f);
    /* a step of 16 needs step_height >= 16 */
    d.step_height = 15.0f;
    st = at(-200, 0, 30);
    run(&lv, &d, &st, &in, 300, NULL);
    assert_true(st.origin[0] < -16.0f);
    unload(&lv);
}

/* ramps.map: 30, 45 and 60 degree ramps rising along +x from x = -128 to 0. */
static void test_ramps(void **state)
{
    (void)state;
    level lv = load("data/ramps.map");
    bsp_controller_def d = bsp_default_controller_def();
    bsp_controller_input go = {{320, 0, 0}, 0}, none = {{0, 0, 0}, 0};
    /* 30 and 45 degrees are walkable: up to the top */
    const float ys[2] = {-320, 0}, tops[2] = {73.9f, 128.0f};
    for (int k = 0; k < 2; k++) {
        bsp_controller_state st = at(-300, ys[k], 30);
        float max_z = 0;
        run(&lv, &d, &st, &go, 240, &max_z);
        if (!(max_z > tops[k] + 24.0f - 1.0f))
            fail_msg("ramp %d: highest %g, top %g", k, max_z, tops[k]);
    }
    /* 60 degrees is not: pushing into it for 4 s gets nowhere near the top */
    bsp_controller_state st = at(-300, 320, 30);
    float max_z = 0;
    run(&lv, &d, &st, &go, 240, &max_z);
    if (!(max_z < 24.0f + 60.0f))
        fail_msg("60 degree ramp climbed to %g", max_z);
    assert_true(st.origin[0] < -100.0f);
    /* dropped onto it halfway up, it slides down to the floor */
    st = at(-60, 320, 150);
    run(&lv, &d, &st, &none, 180, NULL);
    assert_true(st.origin[0] < -128.0f - 16.0f + 1.0f);
    assert_float_equal(st.origin[2], 24.0f, 0.2f);
    assert_int_equal(st.on_ground, 1);
    /* standing on the 30 degree ramp without input: stays */
    st = at(-64, -320, 80);
    run(&lv, &d, &st, &none, 60, NULL);
    assert_int_equal(st.on_ground, 1);
    float still[3];
    memcpy(still, st.origin, sizeof still);
    run(&lv, &d, &st, &none, 120, NULL);
    assert_float_equal(st.origin[0], still[0], 0.05f);
    assert_float_equal(st.origin[2], still[2], 0.05f);
    assert_true(st.ground_plane.normal[2] < 0.9f);
    unload(&lv);
}

/* water.map: a water pit x, y in [-96, 96], water from z = -128 to -16. */
static void test_water(void **state)
{
    (void)state;
    level lv = load("data/water.map");
    bsp_controller_def d = bsp_default_controller_def();
    bsp_controller_input none = {{0, 0, 0}, 0}, up = {{0, 0, 0}, 1};
    bsp_controller_state st = at(0, 0, -100);
    bsp_controller_result r = bsp_controller_step(lv.w, &d, &st, &none, 1.0f / 60);
    assert_int_equal(r.status, BSP_OK);
    assert_int_equal(st.water_level, 3);
    assert_int_equal(st.water_contents, BSP_CONTENTS_WATER);
    /* without input it sinks slowly: never faster than the sink speed */
    for (int f = 0; f < 60; f++) {
        bsp_controller_step(lv.w, &d, &st, &none, 1.0f / 60);
        assert_true(st.velocity[2] >= -d.sink_speed - 1.0f);
    }
    /* holding jump swims up until the head is out */
    run(&lv, &d, &st, &up, 240, NULL);
    assert_true(st.water_level <= 2 && st.water_level >= 1);
    assert_true(st.origin[2] > -16.0f - 22.0f - 8.0f);
    /* the feet level: standing in the lava pit's shallow end is level 1..3, lava */
    bsp_controller_state lava = at(320, 0, -60);
    bsp_controller_step(lv.w, &d, &lava, &none, 1.0f / 60);
    assert_int_equal(lava.water_contents, BSP_CONTENTS_LAVA);
    /* dry on the floor */
    bsp_controller_state dry = at(0, 300, 25);
    bsp_controller_step(lv.w, &d, &dry, &none, 1.0f / 60);
    assert_int_equal(dry.water_level, 0);
    assert_int_equal(dry.water_contents, BSP_CONTENTS_EMPTY);
    unload(&lv);
}

/* Water level comes from the point hull: a model compiled with the
 * player's box hull alone has none, so the controller deep in the pool
 * stays dry (level 0, empty) and falls as in air. */
static void test_water_needs_the_point_hull(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/water.map", &len);
    assert_non_null(text);
    bsp_compile_options o = bsp_default_compile_options();
    bsp_controller_def d = bsp_default_controller_def();
    o.num_hulls = 1;
    o.store_faces = 0; /* faces hang in the point hull */
    memcpy(o.hull_mins[0], d.mins, sizeof d.mins);
    memcpy(o.hull_maxs[0], d.maxs, sizeof d.maxs);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, &o, &err);
    free(text);
    if (!m)
        fail_msg("compile: %s", err.message);
    const float zero[3] = {0, 0, 0};
    assert_null(bsp_model_hull_for_box(m, 0, zero, zero));
    bsp_world *w = bsp_world_create(m, bsp_model_hull(m, 0, 0), &err);
    if (!w)
        fail_msg("world: %s", err.message);
    bsp_controller_input none = {{0, 0, 0}, 0};
    bsp_controller_state st = at(0, 0, -100);
    bsp_controller_result r = bsp_controller_step(w, &d, &st, &none, 1.0f / 60);
    assert_int_equal(r.status, BSP_OK);
    assert_int_equal(st.water_level, 0);
    assert_int_equal(st.water_contents, BSP_CONTENTS_EMPTY);
    const float dt = 1.0f / 60;
    assert_true(st.velocity[2] == 0.0f - d.gravity * dt); /* gravity, no water drag */
    bsp_world_free(w);
    bsp_model_free(m);
}

/* A jump from flat ground peaks near v^2 / 2g and lands again; holding the
 * button does not jump again. */
static void test_jump(void **state)
{
    (void)state;
    level lv = load("data/room.map");
    bsp_controller_def d = bsp_default_controller_def();
    bsp_controller_state st = at(0, 0, 25);
    bsp_controller_input none = {{0, 0, 0}, 0}, jump = {{0, 0, 0}, 1};
    run(&lv, &d, &st, &none, 30, NULL);
    assert_int_equal(st.on_ground, 1);
    float floor_z = st.origin[2];
    bsp_controller_result r = bsp_controller_step(lv.w, &d, &st, &jump, 1.0f / 60);
    assert_int_equal(r.jumped, 1);
    float max_z = 0;
    run(&lv, &d, &st, &jump, 120, &max_z);
    float peak = 270.0f * 270.0f / (2 * 800.0f);
    if (fabsf(max_z - floor_z - peak) > 3.0f)
        fail_msg("peak %g above the floor, expected about %g", max_z - floor_z, peak);
    assert_int_equal(st.on_ground, 1);
    assert_float_equal(st.origin[2], floor_z, 0.1f);
    /* released and pressed again: jumps */
    bsp_controller_step(lv.w, &d, &st, &none, 1.0f / 60);
    r = bsp_controller_step(lv.w, &d, &st, &jump, 1.0f / 60);
    assert_int_equal(r.jumped, 1);
    /* friction: running then letting go stops within a second */
    st = at(0, 0, 25);
    bsp_controller_input run_in = {{320, 0, 0}, 0};
    run(&lv, &d, &st, &run_in, 60, NULL);
    assert_float_equal(st.velocity[0], 320.0f, 1.0f);
    run(&lv, &d, &st, &none, 60, NULL);
    assert_true(st.velocity[0] == 0.0f);
    unload(&lv);
}

static void test_unstick_and_errors(void **state)
{
    (void)state;
    level lv = load("data/room.map");
    bsp_controller_def d = bsp_default_controller_def();
    bsp_controller_input none = {{0, 0, 0}, 0};
    /* five units into the floor: moved out */
    bsp_controller_state st = at(0, 0, 19);
    assert_false(free_at(lv.w, &d, st.origin));
    bsp_controller_result r = bsp_controller_step(lv.w, &d, &st, &none, 1.0f / 60);
    assert_int_equal(r.status, BSP_OK);
    assert_int_equal(r.unstuck, 1);
    assert_true(free_at(lv.w, &d, st.origin));
    /* deep inside the floor slab: stuck, not moved */
    st = at(0, 0, -64);
    r = bsp_controller_step(lv.w, &d, &st, &none, 1.0f / 60);
    assert_int_equal(r.stuck, 1);
    assert_float_equal(st.origin[2], -64.0f, 0.0f);
    /* errors leave the state as it was */
    st = at(0, 0, 25);
    bsp_controller_state before = st;
    assert_int_equal(bsp_controller_step(NULL, &d, &st, &none, 0.1f).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_controller_step(lv.w, NULL, &st, &none, 0.1f).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_controller_step(lv.w, &d, NULL, &none, 0.1f).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_controller_step(lv.w, &d, &st, NULL, 0.1f).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_controller_step(lv.w, &d, &st, &none, NAN).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_controller_step(lv.w, &d, &st, &none, -1).status, BSP_ERR_RANGE);
    assert_int_equal(bsp_controller_step(lv.w, &d, &st, &none, 2).status, BSP_ERR_RANGE);
    bsp_controller_input bad = {{NAN, 0, 0}, 0};
    assert_int_equal(bsp_controller_step(lv.w, &d, &st, &bad, 0.1f).status, BSP_ERR_NONFINITE);
    bsp_controller_def dd = d;
    dd.walkable_normal = 2;
    assert_int_equal(bsp_controller_step(lv.w, &dd, &st, &none, 0.1f).status, BSP_ERR_RANGE);
    dd = d;
    dd.gravity = -1;
    assert_int_equal(bsp_controller_step(lv.w, &dd, &st, &none, 0.1f).status, BSP_ERR_RANGE);
    dd = d;
    dd.friction = INFINITY;
    assert_int_equal(bsp_controller_step(lv.w, &dd, &st, &none, 0.1f).status, BSP_ERR_NONFINITE);
    assert_memory_equal(&st, &before, sizeof st);
    /* a box without a hull of its own: swept against the brushes
     * (tests/test_brushtrace.c has the model without them) */
    dd = d;
    dd.mins[0] = -4;
    bsp_controller_state boxed = st;
    assert_int_equal(bsp_controller_step(lv.w, &dd, &boxed, &none, 0.1f).status, BSP_OK);
    /* each component of the box, the eye height (the one field that may
     * be negative), the step limit, the state's vectors */
    for (int k = 0; k < 3; k++) {
        dd = d;
        dd.mins[k] = NAN;
        assert_int_equal(bsp_controller_step(lv.w, &dd, &st, &none, 0.1f).status, BSP_ERR_NONFINITE);
        dd = d;
        dd.maxs[k] = -INFINITY;
        assert_int_equal(bsp_controller_step(lv.w, &dd, &st, &none, 0.1f).status, BSP_ERR_NONFINITE);
        bsp_controller_state bad_state = st;
        bad_state.origin[k] = NAN;
        assert_int_equal(bsp_controller_step(lv.w, &d, &bad_state, &none, 0.1f).status, BSP_ERR_NONFINITE);
        bad_state = st;
        bad_state.velocity[k] = INFINITY;
        assert_int_equal(bsp_controller_step(lv.w, &d, &bad_state, &none, 0.1f).status, BSP_ERR_NONFINITE);
        bsp_controller_input bad_wish = {{0, 0, 0}, 0};
        bad_wish.wish[k] = NAN;
        assert_int_equal(bsp_controller_step(lv.w, &d, &st, &bad_wish, 0.1f).status, BSP_ERR_NONFINITE);
    }
    dd = d;
    dd.step_height = 1025;
    assert_int_equal(bsp_controller_step(lv.w, &dd, &st, &none, 0.1f).status, BSP_ERR_RANGE);
    dd = d;
    dd.eye_height = -8;
    bsp_controller_state low = st;
    assert_int_equal(bsp_controller_step(lv.w, &dd, &low, &none, 0.1f).status, BSP_OK);
    assert_memory_equal(&st, &before, sizeof st);
    unload(&lv);
}

/* Random input on stairs.map and ramps.map with a crowd of objects: the
 * box never ends a frame in solid, and the same inputs give the same
 * path bit for bit. BSP_TEST_FRAMES overrides the million frames. */
static long frames_total(void)
{
    const char *s = getenv("BSP_TEST_FRAMES");
    return s ? atol(s) : 1000000L;
}

static long random_frames(const char *path, long frames, uint64_t seed, bsp_controller_state *out,
                          int check)
{
    level lv = load(path);
    bsp_controller_def d = bsp_default_controller_def();
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed);
    enum { PLAYERS = 8 };
    bsp_controller_state st[PLAYERS];
    for (int p = 0; p < PLAYERS; p++) {
        st[p] = at(p < 4 ? -220.0f : -160.0f, (float)(p % 4) * 60 - 90, 40);
        d.object_id = (uint32_t)p;
    }
    bsp_controller_input in[PLAYERS];
    memset(in, 0, sizeof in);
    long bad = 0, steps = 0, unstuck = 0, stuck = 0;
    for (long f = 0; f < frames / PLAYERS && bad == 0; f++) {
        bsp_world_begin_frame(lv.w);
        for (int p = 0; p < PLAYERS; p++) {
            float mins[3], maxs[3];
            for (int k = 0; k < 3; k++) {
                mins[k] = st[p].origin[k] + d.mins[k];
                maxs[k] = st[p].origin[k] + d.maxs[k];
            }
            assert_int_equal(bsp_world_insert_box(lv.w, (uint32_t)p, mins, maxs), BSP_OK);
        }
        for (int p = 0; p < PLAYERS; p++) {
            if (bsp_test_rng_int(&rng, 0, 20) == 0) {
                for (int k = 0; k < 3; k++)
                    in[p].wish[k] = (float)bsp_test_rng_uniform(&rng, -500, 500);
                in[p].jump = bsp_test_rng_int(&rng, 0, 3) == 0;
            }
            d.object_id = (uint32_t)p;
            float dt = bsp_test_rng_int(&rng, 0, 9) == 0 ? (float)bsp_test_rng_uniform(&rng, 0, 0.1)
                                                          : 1.0f / 60;
            bsp_controller_result r = bsp_controller_step(lv.w, &d, &st[p], &in[p], dt);
            if (r.status != BSP_OK) {
                printf("seed %llu frame %ld player %d: status %d at %.9g %.9g %.9g\n",
                       (unsigned long long)seed, f, p, r.status, st[p].origin[0], st[p].origin[1],
                       st[p].origin[2]);
                bad++;
            }
            /* two players that walked into each other in one frame overlap
             * at the next; with no free place within the nudges the box
             * stays (Quake's SV_CheckStuck does the same) */
            stuck += r.stuck;
            steps += r.stepped;
            unstuck += r.unstuck;
            /* the others are in the world as boxes of last frame; check
             * against the level and the doors alone */
            if (check) {
                bsp_world_shape sh = {{-16, -16, -24}, {16, 16, 32}, 0};
                bsp_trace t = bsp_trace_line(lv.m, bsp_model_hull_for_box(lv.m, 0, sh.mins, sh.maxs),
                                             st[p].origin, st[p].origin);
                if (t.start_solid) {
                    printf("seed %llu frame %ld player %d: in solid at %.9g %.9g %.9g\n",
                           (unsigned long long)seed, f, p, st[p].origin[0], st[p].origin[1],
                           st[p].origin[2]);
                    bad++;
                }
            }
        }
    }
    assert_int_equal(bad, 0);
    if (stuck * 100 > frames)
        fail_msg("seed %llu: stuck in %ld of %ld frames", (unsigned long long)seed, stuck, frames);
    (void)unstuck;
    memcpy(out, st, sizeof st);
    unload(&lv);
    return steps;
}

static void test_million_frames_never_in_solid(void **state)
{
    (void)state;
    long n = frames_total();
    bsp_controller_state end[8];
    long steps = random_frames("data/stairs.map", n / 2, 91, end, 1);
    random_frames("data/ramps.map", n / 2, 92, end, 1);
    /* the random walkers did climb steps */
    assert_true(steps > 0 || n < 100000);
}

static void test_same_inputs_same_path(void **state)
{
    (void)state;
    bsp_controller_state a[8], b[8];
    random_frames("data/stairs.map", 40000, 93, a, 0);
    random_frames("data/stairs.map", 40000, 93, b, 0);
    assert_memory_equal(a, b, sizeof a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_climbs_stairs),
        cmocka_unit_test(test_ramps),
        cmocka_unit_test(test_water),
        cmocka_unit_test(test_water_needs_the_point_hull),
        cmocka_unit_test(test_jump),
        cmocka_unit_test(test_unstick_and_errors),
        cmocka_unit_test(test_million_frames_never_in_solid),
        cmocka_unit_test(test_same_inputs_same_path),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
