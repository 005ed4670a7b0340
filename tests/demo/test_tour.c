/* The scripted walk (demo/tour.c) and its drawing (demo/tourview.c,
 * demo/overlay.c) in tests/data/room.map: the box walks into the east wall
 * (inner face x = 512) and stops against it, never in solid; its hit marker
 * lands on the pixel the camera's projection predicts. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bsphull_compile.h"
#include "hullfaces.h"
#include "offscreen.h"
#include "overlay.h"
#include "scene.h"
#include "tour.h"
#include "tourview.h"
#include "util.h"

const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void)
{
    return "leak:libOSMesa.so\nleak:libLLVM\nleak:libgallium\nleak:libglapi.so\n";
}

#define W 160
#define H 120

static bsp_model *room(void)
{
    size_t len;
    unsigned char *text = demo_read_file("data/room.map", &len);
    assert_non_null(text);
    bsp_compile_options o = bsp_default_compile_options();
    bsp_error err;
    bsp_model *m = bsp_compile_map((const char *)text, len, &o, &err);
    free(text);
    if (!m)
        fail_msg("room.map: %s", err.message);
    return m;
}

/* tests/data/<name> compiled with the point hull, the player's and the
 * ball's box, as make demo compiles E1M1. */
static bsp_model *level(const char *path)
{
    size_t len;
    unsigned char *text = demo_read_file(path, &len);
    assert_non_null(text);
    bsp_compile_options o = bsp_default_compile_options();
    const float ball[3] = {TOUR_BALL_RADIUS, TOUR_BALL_RADIUS, TOUR_BALL_RADIUS};
    for (int q = 0; q < 3; q++) {
        o.hull_mins[2][q] = -ball[q];
        o.hull_maxs[2][q] = ball[q];
    }
    bsp_error err;
    bsp_model *m = bsp_compile_map((const char *)text, len, &o, &err);
    free(text);
    if (!m)
        fail_msg("%s: %s", path, err.message);
    return m;
}

/* Walks east from the centre for four seconds. */
static void walk_into_east_wall(tour *t, const bsp_model *m)
{
    const float start[3] = {0, 0, 25};
    const tour_waypoint east[1] = {{1000, 0, TOUR_GO, 0}};
    bsp_error err;
    assert_int_equal(tour_init(t, m, start, east, 1, &err), BSP_OK);
    const float mins[3] = {-16, -16, -24}, maxs[3] = {16, 16, 32};
    const bsp_hull *h = bsp_model_hull_for_box(m, 0, mins, maxs);
    for (int f = 0; f < 240; f++) {
        assert_int_equal(tour_step(t, 1.0f / 60), BSP_OK);
        assert_int_equal(bsp_point_contents(m, h, t->pos), BSP_CONTENTS_EMPTY);
        /* the controller's step and the touch query at least; the move kept */
        assert_true(t->num_sweeps > 0 && t->queries >= 2);
    }
}

static void test_box_stops_against_the_wall(void **state)
{
    (void)state;
    bsp_model *m = room();
    tour t;
    walk_into_east_wall(&t, m);
    /* the box's east face at 512 less the skin; on the floor (z = 0) */
    printf("stopped at %.6f %.6f %.6f, %d sweeps in the last frame\n", t.pos[0], t.pos[1], t.pos[2], t.num_sweeps);
    assert_true(t.pos[0] < 496 && t.pos[0] >= 496 - BSP_SKIN_MAX);
    assert_float_equal(t.pos[1], 0, 0);
    assert_true(t.pos[2] >= 24 && t.pos[2] <= 24 + BSP_SKIN_MAX);
    assert_true(t.on_ground);
    /* the walk's sweep hits the level at the wall; its contact is on the
     * box's east face, at the height of the box's middle */
    const tour_sweep *s = &t.sweeps[0];
    assert_int_equal(s->hit, TOUR_HIT_LEVEL);
    assert_float_equal(s->normal[0], -1, 0);
    assert_float_equal(s->contact[0], s->end[0] + 16, 0);
    assert_float_equal(s->contact[2], s->end[2] + 4, 0);
    tour_free(&t);
    bsp_model_free(m);
}

/* The video's walk on E1M1, on the controller: every waypoint done within
 * the video's 20 s, never in solid, down the lift, into water to the
 * eyes and out of it; two triggers entered; bullets hit the level, doors
 * and balls; balls bounce off doors; the same frames twice. */
typedef struct tour_summary {
    uint32_t done_frame, hits[4], ball_door_bounces, triggers;
    int max_water, final_water;
    float min_z, path_hash;
} tour_summary;

static tour_summary run_e1m1(const bsp_model *m)
{
    tour_summary s;
    memset(&s, 0, sizeof s);
    tour t;
    bsp_error err;
    assert_int_equal(tour_init(&t, m, tour_e1m1_start, tour_e1m1_path, tour_e1m1_path_len, &err), BSP_OK);
    s.min_z = t.pos[2];
    bsp_world_shape box = {{-16, -16, -24}, {16, 16, 32}, 0};
    for (uint32_t f = 0; f < TOUR_SECONDS * 60; f++) {
        assert_int_equal(tour_step(&t, 1.0f / 60), BSP_OK);
        bsp_world_trace_result here = bsp_world_trace_shape(t.world, &box, t.pos, t.pos, BSP_WORLD_NO_ID, NULL);
        if (here.trace.start_solid && here.hit != BSP_WORLD_HIT_OBJECT)
            fail_msg("frame %u: the player at %g %g %g is in solid", t.frame, t.pos[0], t.pos[1], t.pos[2]);
        for (int i = 0; i < t.num_sweeps; i++)
            if (t.sweeps[i].bullet)
                s.hits[t.sweeps[i].hit]++;
        if (t.water_level > s.max_water)
            s.max_water = t.water_level;
        if (t.pos[2] < s.min_z)
            s.min_z = t.pos[2];
        if (!s.done_frame && t.waypoint == t.num_waypoints)
            s.done_frame = t.frame;
        s.path_hash = s.path_hash * 0.5f + t.pos[0] + t.pos[1] + t.pos[2] + t.yaw;
    }
    s.final_water = t.water_level;
    s.ball_door_bounces = t.ball_door_bounces;
    s.triggers = t.triggers_entered;
    tour_free(&t);
    return s;
}

static void test_e1m1_walk_on_the_controller(void **state)
{
    (void)state;
    bsp_model *m = level("data/e1m1.map");
    tour_summary a = run_e1m1(m), b = run_e1m1(m);
    printf("walk done at frame %u; water level %d; lowest z %.3f; bullets: level %u, door %u, object %u, "
           "nothing %u; triggers entered %u; ball contacts with doors %u\n",
           a.done_frame, a.max_water, a.min_z, a.hits[TOUR_HIT_LEVEL], a.hits[TOUR_HIT_DOOR],
           a.hits[TOUR_HIT_OBJECT], a.hits[TOUR_HIT_NONE], a.triggers, a.ball_door_bounces);
    assert_true(a.done_frame > 0 && a.done_frame <= TOUR_SECONDS * 60);
    assert_int_equal(a.max_water, 3);
    assert_true(a.min_z < -300); /* down the lift and in the pool */
    assert_int_equal(a.final_water, 0); /* up the steps out of the pool */
    assert_int_equal(a.triggers, 2);    /* the ledge's trigger_multiple, the steps' trigger_secret */
    assert_true(a.hits[TOUR_HIT_LEVEL] > 0 && a.hits[TOUR_HIT_DOOR] > 0 && a.hits[TOUR_HIT_OBJECT] > 0);
    assert_true(a.ball_door_bounces > 0);
    assert_memory_equal(&a, &b, sizeof a);
    bsp_model_free(m);
}

static int near(const unsigned char *p, int r, int g, int b)
{
    return abs(p[0] - r) <= 1 && abs(p[1] - g) <= 1 && abs(p[2] - b) <= 1;
}

/* The marker of sweep s (a hit of colour `hit`) drawn by tourview_draw
 * lands on the pixel cam projects its contact to, is 7 pixels wide, and
 * is not there without the trail. */
static void marker_on_pixel(const bsp_model *m, tour *t, const tour_sweep *s, int hit, camera cam)
{
    bsp_error err;
    offscreen *o = offscreen_create(W, H, &err);
    assert_non_null(o);
    scene sc;
    assert_int_equal(scene_init(&sc, m, &err), BSP_OK);
    static tourview v;
    memset(&v, 0, sizeof v);
    v.trail[0] = *s;
    v.head = v.count = 1;
    assert_int_equal(s->hit, hit);
    const float *c = s->contact;
    float x, y;
    assert_true(camera_project(&cam, c, &x, &y));
    int px = (int)floorf(x), py = H - 1 - (int)floorf(y);
    float rgb[3];
    tourview_hit_colour(hit, rgb);
    int r = (int)lroundf(rgb[0] * 255), g = (int)lroundf(rgb[1] * 255), b = (int)lroundf(rgb[2] * 255);
    unsigned char *img = malloc(W * H * 3);
    assert_int_equal(tourview_draw(&sc, &v, t, &cam, 0, NULL), BSP_OK);
    render_read_rgb(W, H, img);
    const unsigned char *p = img + ((size_t)py * W + px) * 3;
    printf("marker at %.2f,%.2f (pixel %d,%d): %d %d %d, expected %d %d %d\n", x, y, px, py, p[0], p[1], p[2], r,
           g, b);
    assert_true(near(p, r, g, b));
    /* a 7-pixel square: 5 pixels off it is something else */
    const unsigned char *off = img + ((size_t)py * W + px + 5) * 3;
    assert_false(near(off, r, g, b));
    /* without the trail that pixel is the box and the wall */
    memset(&v, 0, sizeof v);
    assert_int_equal(tourview_draw(&sc, &v, t, &cam, 0, NULL), BSP_OK);
    render_read_rgb(W, H, img);
    assert_false(near(p, r, g, b));
    free(img);
    scene_free(&sc);
    offscreen_free(o);
}

static void test_hit_marker_on_predicted_pixel(void **state)
{
    (void)state;
    bsp_model *m = room();
    tour t;
    walk_into_east_wall(&t, m);
    const float *c = t.sweeps[0].contact;
    /* from the south-west, looking past the contact (off the centre); no fog */
    camera cam = {{300, -200, 60}, {c[0], c[1] + 40, c[2] + 15}, 60, 2, 4096, W, H, 0, 0};
    marker_on_pixel(m, &t, &t.sweeps[0], TOUR_HIT_LEVEL, cam);
    tour_free(&t);
    bsp_model_free(m);
}

/* tests/data/door.map: the door (x -4..4, a targetname nothing fires)
 * stays closed; the player walking east from the start stops at it, its
 * moves touch the door, its balls bounce off it, and its bullets hit the
 * door first, where the door's face is: the marker lands on the pixel
 * predicted for it. */
static void test_door_hit_marker_on_predicted_pixel(void **state)
{
    (void)state;
    bsp_model *m = level("data/door.map");
    const float start[3] = {-256, 0, 24};
    const tour_waypoint east[1] = {{1000, 0, TOUR_GO, 0}};
    tour t;
    bsp_error err;
    assert_int_equal(tour_init(&t, m, start, east, 1, &err), BSP_OK);
    assert_int_equal(t.num_doors, 1);
    tour_sweep bullet;
    memset(&bullet, 0, sizeof bullet);
    int door_moves = 0;
    for (int f = 0; f < 180; f++) {
        assert_int_equal(tour_step(&t, 1.0f / 60), BSP_OK);
        for (int i = 0; i < t.num_sweeps; i++) {
            if (t.sweeps[i].bullet)
                bullet = t.sweeps[i];
            else
                door_moves += t.sweeps[i].hit == TOUR_HIT_DOOR;
        }
    }
    printf("stopped at %.6f; door contacts %d; last bullet %.6f %.6f %.6f\n", t.pos[0], door_moves,
           bullet.contact[0], bullet.contact[1], bullet.contact[2]);
    assert_true(t.pos[0] <= -20 && t.pos[0] >= -20 - BSP_SKIN_MAX);
    assert_true(door_moves > 60);
    /* the ball thrown at it bounces off it (later throws would start
     * inside the door: not thrown) */
    printf("%d balls, %u contacts with the door\n", t.num_balls, t.ball_door_bounces);
    assert_true(t.num_balls >= 1 && t.ball_door_bounces >= 1);
    for (int i = 0; i < t.num_balls; i++)
        assert_true(t.balls[i][0] <= -4 - TOUR_BALL_RADIUS);
    assert_true(bullet.bullet);
    assert_int_equal(bullet.hit, TOUR_HIT_DOOR);
    assert_float_equal(bullet.normal[0], -1, 0);
    assert_true(bullet.contact[0] <= -4 && bullet.contact[0] >= -4 - BSP_SKIN_MAX);
    assert_float_equal(bullet.contact[2], t.pos[2] + t.def.eye_height, 1e-4);
    camera cam = {{-150, -120, 90}, {bullet.contact[0], bullet.contact[1] + 30, bullet.contact[2] - 10}, 60, 2,
                  4096, W, H, 0, 0};
    marker_on_pixel(m, &t, &bullet, TOUR_HIT_DOOR, cam);
    tour_free(&t);
    bsp_model_free(m);
}

/* The font: every character of the video's text line has a glyph, and
 * text draws whole pixels of its colour at the place asked. */
static void test_text_draws_at_its_pixels(void **state)
{
    (void)state;
    const char *line = "FRAME 1234  QUERIES 5  12.5 US";
    for (const char *q = line; *q; q++)
        assert_true(overlay_has_glyph(*q));
    assert_false(overlay_has_glyph('~'));
    bsp_error err;
    offscreen *o = offscreen_create(W, H, &err);
    assert_non_null(o);
    camera cam = {{0, 0, 0}, {100, 0, 0}, 90, 1, 1000, W, H, 0, 0};
    render_begin(&cam, 0);
    const float white[3] = {1, 1, 1};
    /* "1": rows 0x04 0x0c 0x04 ... : column 2 lit in row 0, at scale 2 */
    assert_int_equal(overlay_text(&cam, 10, 20, "1", 2, white), 12);
    unsigned char *img = malloc(W * H * 3);
    render_read_rgb(W, H, img);
    assert_true(near(img + ((size_t)20 * W + 10 + 4) * 3, 255, 255, 255));
    assert_true(near(img + ((size_t)21 * W + 10 + 5) * 3, 255, 255, 255));
    assert_false(near(img + ((size_t)20 * W + 10 + 2) * 3, 255, 255, 255));
    assert_false(near(img + ((size_t)20 * W + 10 + 6) * 3, 255, 255, 255));
    free(img);
    offscreen_free(o);
}

/* The player hull near the room's east wall (inner face x = 512): one
 * face at x = 512 - 16 looking west, the expanded wall, and the floor
 * raised by 24; drawing it changes the pixels where it projects and no
 * pixel beyond the region. */
static void test_hull_overlay(void **state)
{
    (void)state;
    bsp_model *m = room();
    const float mins[3] = {-16, -16, -24}, maxs[3] = {16, 16, 32};
    const bsp_hull *h = bsp_model_hull_for_box(m, 0, mins, maxs);
    const float rmin[3] = {400, -64, 10}, rmax[3] = {520, 64, 100};
    static hullfaces hf;
    assert_int_equal(hullfaces_build(m, h, rmin, rmax, &hf), BSP_OK);
    assert_false(hf.truncated);
    int wall = 0, floor_ = 0;
    for (int i = 0; i < hf.num_faces; i++) {
        const float *n = hf.normal[i], *v = hf.verts[hf.first[i]];
        if (n[0] == -1 && n[1] == 0 && n[2] == 0) {
            for (int k = 0; k < hf.count[i]; k++)
                assert_float_equal(v[3 * k], 496, 1e-3);
            wall++;
        }
        if (n[0] == 0 && n[1] == 0 && n[2] == 1) {
            for (int k = 0; k < hf.count[i]; k++)
                assert_float_equal(v[3 * k + 2], 24, 1e-3);
            floor_++;
        }
        /* every vertex inside the region */
        for (int k = 0; k < hf.count[i]; k++)
            for (int q = 0; q < 3; q++)
                assert_true(v[3 * k + q] >= rmin[q] - 1e-3f && v[3 * k + q] <= rmax[q] + 1e-3f);
    }
    printf("hull overlay: %d faces, %d on the wall, %d on the floor\n", hf.num_faces, wall, floor_);
    assert_true(wall >= 1 && floor_ >= 1);

    bsp_error err;
    offscreen *o = offscreen_create(W, H, &err);
    assert_non_null(o);
    scene sc;
    assert_int_equal(scene_init(&sc, m, &err), BSP_OK);
    camera cam = {{200, -60, 60}, {500, 30, 60}, 60, 2, 4096, W, H, 0, 0};
    unsigned char *a = malloc(W * H * 3), *b = malloc(W * H * 3);
    assert_int_equal(scene_draw(&sc, &cam, NULL, 0, 1, NULL, 0), BSP_OK);
    render_read_rgb(W, H, a);
    assert_int_equal(scene_draw(&sc, &cam, NULL, 0, 1, NULL, 0), BSP_OK);
    const float rgba[4] = {0.2f, 0.9f, 1.0f, 0.4f};
    hullfaces_draw(&hf, rgba);
    render_read_rgb(W, H, b);
    const float on[3] = {496, 0, 60}, beyond[3] = {510, 150, 60};
    float x, y;
    assert_true(camera_project(&cam, on, &x, &y));
    size_t i_on = ((size_t)(H - 1 - (int)y) * W + (size_t)x) * 3;
    assert_true(camera_project(&cam, beyond, &x, &y));
    size_t i_beyond = ((size_t)(H - 1 - (int)y) * W + (size_t)x) * 3;
    printf("on the hull face: %d %d %d -> %d %d %d\n", a[i_on], a[i_on + 1], a[i_on + 2], b[i_on], b[i_on + 1],
           b[i_on + 2]);
    assert_memory_not_equal(a + i_on, b + i_on, 3);
    assert_memory_equal(a + i_beyond, b + i_beyond, 3);
    free(a);
    free(b);
    scene_free(&sc);
    offscreen_free(o);
    bsp_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_box_stops_against_the_wall),
        cmocka_unit_test(test_e1m1_walk_on_the_controller),
        cmocka_unit_test(test_hit_marker_on_predicted_pixel),
        cmocka_unit_test(test_door_hit_marker_on_predicted_pixel),
        cmocka_unit_test(test_text_draws_at_its_pixels),
        cmocka_unit_test(test_hull_overlay),
    };
    return cmocka_run_group_tests_name("tour", tests, NULL, NULL);
}
