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
#include "mem.h"
#include "playback.h"
#include "sim.h"

static void run(const bsp_sim_options *o, bsp_playback *pb)
{
    size_t len;
    const char *text = bsp_demo_level_text(&len);
    bsp_error err;
    int st = bsp_sim_run(text, len, o, pb, &err);
    if (st != BSP_OK)
        fail_msg("sim: %s", err.message);
}

static void test_same_inputs_give_identical_bytes(void **state)
{
    (void)state;
    bsp_sim_options o = bsp_sim_default_options();
    o.num_balls = 24;
    o.seconds = 3;
    bsp_playback a, b;
    run(&o, &a);
    run(&o, &b);
    unsigned char *ia, *ib;
    size_t na, nb;
    bsp_error err;
    assert_int_equal(bsp_playback_encode(&a, &ia, &na, &err), BSP_OK);
    assert_int_equal(bsp_playback_encode(&b, &ib, &nb, &err), BSP_OK);
    assert_int_equal(na, nb);
    assert_memory_equal(ia, ib, na);
    /* another seed drops the balls elsewhere */
    bsp_playback c;
    o.seed = 2;
    run(&o, &c);
    assert_memory_not_equal(a.balls, c.balls, sizeof(float) * 6 * a.num_balls);
    bsp_mem_free(ia);
    bsp_mem_free(ib);
    bsp_playback_free(&a);
    bsp_playback_free(&b);
    bsp_playback_free(&c);
}

static void test_default_run_stays_in_the_level(void **state)
{
    (void)state;
    bsp_sim_options o = bsp_sim_default_options();
    bsp_playback pb;
    run(&o, &pb);
    assert_int_equal(pb.num_balls, 64);
    assert_int_equal(pb.frame_rate, 60);
    assert_int_equal(pb.num_frames, 600);
    assert_int_equal(pb.num_movers, 1);
    size_t len;
    const char *text = bsp_demo_level_text(&len);
    bsp_compile_options co = bsp_sim_compile_options(o.ball_radius);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, &co, &err);
    assert_non_null(m);
    const bsp_hull *ball = bsp_model_hull(m, 0, 1);
    int in_pen_at_start = 0, out_of_pen_at_end = 0, ball_events = 0, world_events = 0, door_events = 0;
    for (uint32_t f = 0; f < pb.num_frames; f++) {
        const float *b = bsp_playback_frame_balls(&pb, f);
        for (uint32_t i = 0; i < pb.num_balls; i++) {
            const float *p = b + i * 6;
            /* inside the arena's walls and above the pool's bottom, never in a wall */
            if (!(fabsf(p[0]) < 640 && fabsf(p[1]) < 640 && p[2] > -64 && p[2] < 384))
                fail_msg("frame %u ball %u left the level: %g %g %g", f, i, p[0], p[1], p[2]);
            if (bsp_point_contents(m, ball, p) == BSP_CONTENTS_SOLID)
                fail_msg("frame %u ball %u in solid at %g %g %g", f, i, p[0], p[1], p[2]);
        }
    }
    const float *first = bsp_playback_frame_balls(&pb, 0), *last = bsp_playback_frame_balls(&pb, pb.num_frames - 1);
    for (uint32_t i = 0; i < pb.num_balls; i++) {
        int pen0 = first[i * 6] > 336 && first[i * 6 + 1] > 336;
        in_pen_at_start += pen0;
        out_of_pen_at_end += pen0 && last[i * 6 + 1] < 320;
    }
    for (uint32_t e = 0; e < pb.num_events; e++) {
        ball_events += pb.events[e].b >= 0;
        world_events += pb.events[e].b == BSP_PLAYBACK_HIT_WORLD;
        door_events += pb.events[e].b == BSP_PLAYBACK_HIT_MOVER;
    }
    printf("pen: %d balls at start, %d out at the end; events: %d ball, %d world, %d door\n", in_pen_at_start,
           out_of_pen_at_end, ball_events, world_events, door_events);
    assert_true(in_pen_at_start >= 16); /* the pen's zone, and some of the arena's */
    assert_true(out_of_pen_at_end > 0);
    assert_true(ball_events > 0);
    assert_true(world_events > 0);
    /* the door: closed, then risen by its height less the lip */
    assert_float_equal(bsp_playback_frame_movers(&pb, 0)[2], 0, 0);
    assert_float_equal(bsp_playback_frame_movers(&pb, pb.num_frames - 1)[2], 120, 1e-3);
    bsp_model_free(m);
    bsp_playback_free(&pb);
}

static void test_bad_options_are_refused(void **state)
{
    (void)state;
    size_t len;
    const char *text = bsp_demo_level_text(&len);
    bsp_sim_options o = bsp_sim_default_options();
    bsp_playback pb;
    bsp_error err;
    o.num_balls = 0;
    assert_int_equal(bsp_sim_run(text, len, &o, &pb, &err), BSP_ERR_RANGE);
    o = bsp_sim_default_options();
    o.ball_radius = NAN;
    assert_int_equal(bsp_sim_run(text, len, &o, &pb, &err), BSP_ERR_RANGE);
    o = bsp_sim_default_options();
    assert_int_equal(bsp_sim_run("{ oops", 6, &o, &pb, &err), BSP_ERR_PARSE);
    assert_int_equal(bsp_sim_run(text, len, &o, NULL, &err), BSP_ERR_ARGUMENT);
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
