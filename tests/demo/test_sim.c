/* The demo simulation (demo/sim.c): deterministic, never in solid, never
 * out of the level, the door rises and lets balls out. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "level.h"
#include "util.h"
#include "playback.h"
#include "sim.h"

static bsp_model *level(void)
{
    bsp_error err;
    bsp_model *m = demo_level_load(NULL, &err);
    if (!m)
        fail_msg("level: %s", err.message);
    return m;
}

static void run(const sim_options *o, playback *pb)
{
    bsp_model *m = level();
    bsp_error err;
    int st = sim_run(m, o, pb, &err);
    bsp_model_free(m);
    if (st != BSP_OK)
        fail_msg("sim: %s", err.message);
}

static void test_same_inputs_give_identical_bytes(void **state)
{
    (void)state;
    sim_options o = sim_default_options();
    o.num_balls = 24;
    o.seconds = 3;
    playback a, b;
    run(&o, &a);
    run(&o, &b);
    unsigned char *ia, *ib;
    size_t na, nb;
    bsp_error err;
    assert_int_equal(playback_encode(&a, &ia, &na, &err), BSP_OK);
    assert_int_equal(playback_encode(&b, &ib, &nb, &err), BSP_OK);
    assert_int_equal(na, nb);
    assert_memory_equal(ia, ib, na);
    /* another seed drops the balls elsewhere */
    playback c;
    o.seed = 2;
    run(&o, &c);
    assert_memory_not_equal(a.balls, c.balls, sizeof(float) * 6 * a.num_balls);
    free(ia);
    free(ib);
    playback_free(&a);
    playback_free(&b);
    playback_free(&c);
}

static void test_default_run_stays_in_the_level(void **state)
{
    (void)state;
    sim_options o = sim_default_options();
    playback pb;
    run(&o, &pb);
    assert_int_equal(pb.num_balls, 64);
    assert_int_equal(pb.frame_rate, 60);
    assert_int_equal(pb.num_frames, 600);
    assert_int_equal(pb.num_movers, 1);
    bsp_model *m = level();
    const float r = o.ball_radius, bmins[3] = {-r, -r, -r}, bmaxs[3] = {r, r, r};
    const bsp_hull *ball = bsp_model_hull_for_box(m, 0, bmins, bmaxs);
    assert_non_null(ball);
    int in_pen_at_start = 0, out_of_pen_at_end = 0, ball_events = 0, world_events = 0, door_events = 0;
    for (uint32_t f = 0; f < pb.num_frames; f++) {
        const float *b = playback_frame_balls(&pb, f);
        for (uint32_t i = 0; i < pb.num_balls; i++) {
            const float *p = b + i * 6;
            /* inside the arena's walls and above the pool's bottom, never in a wall */
            if (!(fabsf(p[0]) < 640 && fabsf(p[1]) < 640 && p[2] > -64 && p[2] < 384))
                fail_msg("frame %u ball %u left the level: %g %g %g", f, i, p[0], p[1], p[2]);
            if (bsp_point_contents(m, ball, p) == BSP_CONTENTS_SOLID)
                fail_msg("frame %u ball %u in solid at %g %g %g", f, i, p[0], p[1], p[2]);
        }
    }
    const float *first = playback_frame_balls(&pb, 0), *last = playback_frame_balls(&pb, pb.num_frames - 1);
    for (uint32_t i = 0; i < pb.num_balls; i++) {
        int pen0 = first[i * 6] > 336 && first[i * 6 + 1] > 336;
        in_pen_at_start += pen0;
        out_of_pen_at_end += pen0 && last[i * 6 + 1] < 320;
    }
    for (uint32_t e = 0; e < pb.num_events; e++) {
        ball_events += pb.events[e].b >= 0;
        world_events += pb.events[e].b == PLAYBACK_HIT_WORLD;
        door_events += pb.events[e].b == PLAYBACK_HIT_MOVER;
    }
    printf("pen: %d balls at start, %d out at the end; events: %d ball, %d world, %d door\n", in_pen_at_start,
           out_of_pen_at_end, ball_events, world_events, door_events);
    assert_true(in_pen_at_start >= 16); /* the pen's zone, and some of the arena's */
    assert_true(out_of_pen_at_end > 0);
    assert_true(ball_events > 0);
    assert_true(world_events > 0);
    /* the door: closed, then risen by its height less the lip */
    assert_float_equal(playback_frame_movers(&pb, 0)[2], 0, 0);
    assert_float_equal(playback_frame_movers(&pb, pb.num_frames - 1)[2], 120, 1e-3);
    bsp_model_free(m);
    playback_free(&pb);
}

static void test_bad_options_are_refused(void **state)
{
    (void)state;
    bsp_model *m = level();
    sim_options o = sim_default_options();
    playback pb;
    bsp_error err;
    o.num_balls = 0;
    assert_int_equal(sim_run(m, &o, &pb, &err), BSP_ERR_RANGE);
    o = sim_default_options();
    o.ball_radius = NAN;
    assert_int_equal(sim_run(m, &o, &pb, &err), BSP_ERR_RANGE);
    /* a ball for which the level has no hull */
    o = sim_default_options();
    o.ball_radius = 12;
    assert_int_equal(sim_run(m, &o, &pb, &err), BSP_ERR_NO_HULL);
    assert_string_equal(err.message, "sim: the level has no ball hull; compile it with --hull -12,-12,-12:12,12,12");
    o = sim_default_options();
    assert_int_equal(sim_run(NULL, &o, &pb, &err), BSP_ERR_ARGUMENT);
    assert_int_equal(sim_run(m, &o, NULL, &err), BSP_ERR_ARGUMENT);
    bsp_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_same_inputs_give_identical_bytes),
        cmocka_unit_test(test_default_run_stays_in_the_level),
        cmocka_unit_test(test_bad_options_are_refused),
    };
    return cmocka_run_group_tests_name("sim", tests, NULL, NULL);
}
