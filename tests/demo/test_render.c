/* Headless rendering (demo/render.c, demo/offscreen.c, demo/image.c)
 * with OSMesa at small sizes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "image.h"
#include "level.h"
#include "offscreen.h"
#include "playback.h"
#include "render.h"
#include "scene.h"
#include "sim.h"

/* Under LeakSanitizer (make check): Mesa keeps a few blocks until exit. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void)
{
    return "leak:libOSMesa.so\nleak:libLLVM\nleak:libgallium\nleak:libglapi.so\n";
}

#define W 160
#define H 120

static const unsigned char *pixel(const unsigned char *rgb, int x, int y)
{
    return rgb + ((size_t)y * W + x) * 3;
}

static int is_background(const unsigned char *p)
{
    /* the clear colour (0.06, 0.07, 0.09) */
    return p[0] < 25 && p[1] < 25 && p[2] < 30;
}

/* The camera's projection, computed here from the pinhole model rather
 * than by the code under test: the eye looks along +x. */
static void test_camera_projects_like_a_pinhole(void **state)
{
    (void)state;
    camera cam = {{0, 0, 0}, {100, 0, 0}, 90, 1, 1000, W, H};
    float x, y;
    /* straight ahead: the centre */
    const float ahead[3] = {100, 0, 0};
    assert_true(camera_project(&cam, ahead, &x, &y));
    assert_float_equal(x, W / 2.0f, 1e-3);
    assert_float_equal(y, H / 2.0f, 1e-3);
    /* 90 degrees vertical fov: z = distance is the top edge; +y is to the left */
    const float top[3] = {100, 0, 100};
    assert_true(camera_project(&cam, top, &x, &y));
    assert_float_equal(y, (float)H, 1e-2);
    const float left[3] = {100, 50, 0};
    assert_true(camera_project(&cam, left, &x, &y));
    float expect = W / 2.0f - 50.0f / 100.0f * (H / 2.0f);
    assert_float_equal(x, expect, 1e-2);
    const float behind[3] = {-10, 0, 0};
    assert_false(camera_project(&cam, behind, &x, &y));
}

static void test_sphere_appears_where_projected(void **state)
{
    (void)state;
    bsp_error err;
    offscreen *o = offscreen_create(W, H, &err);
    assert_non_null(o);
    camera cam = {{0, 0, 0}, {100, 0, 0}, 90, 1, 1000, W, H};
    /* 20 units left of and 10 above the axis at distance 100 */
    const float c[3] = {100, 20, 10}, red[3] = {1, 0, 0};
    render_begin(&cam, 0);
    render_sphere(c, 6, red);
    unsigned char *rgb = malloc(W * H * 3);
    render_read_rgb(W, H, rgb);
    /* pinhole: focal length in pixels is (H/2) / tan(45 deg) = 60 */
    int px = (int)lroundf(W / 2.0f - 20 * 0.6f), py = (int)lroundf(H / 2.0f - 10 * 0.6f); /* row, top down */
    const unsigned char *p = pixel(rgb, px, py);
    assert_true(p[0] > 60 && p[1] < 40 && p[2] < 40);
    /* radius 6 at distance 100 is 3.6 pixels: 6 pixels away is background */
    assert_true(is_background(pixel(rgb, px + 6, py)));
    assert_true(is_background(pixel(rgb, px - 6, py)));
    assert_true(is_background(pixel(rgb, px, py + 6)));
    assert_true(is_background(pixel(rgb, px, py - 6)));
    assert_true(is_background(pixel(rgb, W / 2, H / 2)));
    free(rgb);
    offscreen_free(o);
}

static void test_png_round_trip(void **state)
{
    (void)state;
    unsigned char rgb[7 * 5 * 3];
    for (size_t i = 0; i < sizeof rgb; i++)
        rgb[i] = (unsigned char)(i * 37 + 11);
    char dir[] = "/tmp/bsphull-render-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[64];
    snprintf(path, sizeof path, "%s/t.png", dir);
    bsp_error err;
    assert_int_equal(png_write(path, rgb, 7, 5, 6, &err), BSP_OK);
    image img;
    assert_int_equal(png_read(path, &img, &err), BSP_OK);
    assert_int_equal(img.width, 7);
    assert_int_equal(img.height, 5);
    assert_memory_equal(img.rgb, rgb, sizeof rgb);
    image_free(&img);
    unlink(path);
    assert_int_equal(png_read(path, &img, &err), BSP_ERR_IO);
    FILE *f = fopen(path, "wb");
    fputs("not a png", f);
    fclose(f);
    assert_int_equal(png_read(path, &img, &err), BSP_ERR_IO);
    assert_non_null(strstr(err.message, "not a readable PNG"));
    unlink(path);
    rmdir(dir);
}

static int count_diff(const unsigned char *a, const unsigned char *b, int w, int h)
{
    int n = 0;
    for (int i = 0; i < w * h; i++)
        n += abs(a[i * 3] - b[i * 3]) > 8 || abs(a[i * 3 + 1] - b[i * 3 + 1]) > 8 ||
             abs(a[i * 3 + 2] - b[i * 3 + 2]) > 8;
    return n;
}

/* A scene over the embedded level, which the scene keeps and done_scene
 * frees. */
static void init_scene(scene *s)
{
    bsp_error err;
    bsp_model *m = demo_level_load(NULL, &err);
    if (!m)
        fail_msg("level: %s", err.message);
    if (scene_init(s, m, &err) != BSP_OK)
        fail_msg("scene: %s", err.message);
}

static void done_scene(scene *s)
{
    bsp_model *m = (bsp_model *)(uintptr_t)s->model;
    scene_free(s);
    bsp_model_free(m);
}

/* A ball in the open in front of a wall: it covers the pixels the pinhole
 * model predicts, and nothing three radii away changes. */
static void test_ball_in_level_appears_at_expected_pixels(void **state)
{
    (void)state;
    bsp_error err;
    offscreen *o = offscreen_create(W, H, &err);
    assert_non_null(o);
    scene s;
    init_scene(&s);
    /* eye looking along +y at the north wall; +x is to the right */
    camera cam = {{-100, -150, 100}, {-100, 0, 100}, 60, 4, 4096, W, H};
    const float ball[6] = {-70, 0, 115, 0, 0, 0};
    unsigned char *with = malloc(W * H * 3), *without = malloc(W * H * 3);
    assert_int_equal(scene_draw(&s, &cam, ball, 1, 8, NULL, 0), BSP_OK);
    assert_int_equal(s.balls_drawn, 1);
    render_read_rgb(W, H, with);
    /* the same view with the ball far behind the eye, in the south */
    const float away[6] = {-100, -600, 100, 0, 0, 0};
    assert_int_equal(scene_draw(&s, &cam, away, 1, 8, NULL, 0), BSP_OK);
    render_read_rgb(W, H, without);
    double f = (H / 2.0) / tan(30.0 * 3.14159265358979 / 180.0); /* pixels per unit at distance 1 */
    double px = W / 2.0 + 30.0 * f / 150.0, py = H / 2.0 - 15.0 * f / 150.0; /* row from the top */
    double rad = 8.0 * f / 150.0;
    int cx = (int)lround(px), cy = (int)lround(py);
    const unsigned char *p = pixel(with, cx, cy);
    float rgb[3];
    render_ball_colour(0, rgb);
    /* ball 0 is reddish: red dominates where it is */
    assert_true(p[0] > p[1] + 20 && p[0] > p[2] + 20);
    assert_true(count_diff(pixel(with, cx, cy), pixel(without, cx, cy), 1, 1) == 1);
    int changed_inside = 0, changed_outside = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double d = hypot(x + 0.5 - px, y + 0.5 - py);
            int diff = count_diff(pixel(with, x, y), pixel(without, x, y), 1, 1);
            if (d < rad - 1)
                changed_inside += !diff;
            else if (d > rad + 1.5)
                changed_outside += diff;
        }
    assert_int_equal(changed_inside, 0);  /* every pixel well inside the disc shows the ball */
    assert_int_equal(changed_outside, 0); /* no pixel well outside it changed */
    free(with);
    free(without);
    done_scene(&s);
    offscreen_free(o);
}

/* The BSP's back-to-front order without a depth buffer gives the same
 * picture as the z-buffer (fewer than 1% of pixels differ), while the
 * reverse order gives a very different one. */
static void test_painter_order_matches_zbuffer(void **state)
{
    (void)state;
    bsp_error err;
    offscreen *o = offscreen_create(W, H, &err);
    assert_non_null(o);
    scene s;
    init_scene(&s);
    sim_options so = sim_default_options();
    so.seconds = 4;
    playback pb;
    assert_int_equal(sim_run(s.model, &so, &pb, &err), BSP_OK);
    unsigned char *a = malloc(W * H * 3), *b = malloc(W * H * 3);
    const uint32_t frames[] = {0, 90, 150, 239};
    for (size_t k = 0; k < 4; k++) {
        uint32_t f = frames[k];
        camera cam = scene_camera(&s, (float)f / 60, W, H);
        const float *balls = playback_frame_balls(&pb, f), *movers = playback_frame_movers(&pb, f);
        assert_int_equal(scene_draw(&s, &cam, balls, pb.num_balls, pb.ball_radius, movers, 0), BSP_OK);
        render_read_rgb(W, H, a);
        assert_int_equal(scene_draw(&s, &cam, balls, pb.num_balls, pb.ball_radius, movers, 1), BSP_OK);
        render_read_rgb(W, H, b);
        int d = count_diff(a, b, W, H);
        printf("frame %u: painter's order and z-buffer differ in %d of %d pixels\n", f, d, W * H);
        assert_true(d * 100 < W * H);
        s.reverse_order = 1;
        assert_int_equal(scene_draw(&s, &cam, balls, pb.num_balls, pb.ball_radius, movers, 0), BSP_OK);
        s.reverse_order = 0;
        render_read_rgb(W, H, a);
        int wrong = count_diff(a, b, W, H);
        assert_true(wrong * 10 > W * H); /* front to back is badly wrong */
    }
    free(a);
    free(b);
    playback_free(&pb);
    done_scene(&s);
    offscreen_free(o);
}

/* The first frame of the default demo shows the level and the balls. */
static void test_first_demo_frame_is_not_blank(void **state)
{
    (void)state;
    bsp_error err;
    offscreen *o = offscreen_create(W, H, &err);
    assert_non_null(o);
    scene s;
    init_scene(&s);
    sim_options so = sim_default_options();
    so.seconds = 1.0f / 60;
    playback pb;
    assert_int_equal(sim_run(s.model, &so, &pb, &err), BSP_OK);
    assert_int_equal(pb.num_frames, 1);
    camera cam = scene_camera(&s, 0, W, H);
    assert_int_equal(scene_draw(&s, &cam, playback_frame_balls(&pb, 0), pb.num_balls, pb.ball_radius,
                                    playback_frame_movers(&pb, 0), 0),
                     BSP_OK);
    unsigned char *rgb = malloc(W * H * 3);
    render_read_rgb(W, H, rgb);
    int background = 0, reddish = 0;
    for (int i = 0; i < W * H; i++) {
        background += is_background(rgb + i * 3);
        reddish += rgb[i * 3] > rgb[i * 3 + 1] + 40 && rgb[i * 3] > rgb[i * 3 + 2] + 40;
    }
    printf("first frame: %d faces and %zu balls drawn, %d background pixels of %d\n", (int)s.faces_drawn,
           s.balls_drawn, background, W * H);
    assert_true(s.faces_drawn > 20);
    assert_true(s.balls_drawn > 32); /* most balls are in view */
    assert_true(background * 20 < W * H); /* the level fills the view */
    assert_true(reddish > 0);             /* and some balls show */
    free(rgb);
    playback_free(&pb);
    done_scene(&s);
    offscreen_free(o);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_camera_projects_like_a_pinhole),
        cmocka_unit_test(test_sphere_appears_where_projected),
        cmocka_unit_test(test_png_round_trip),
        cmocka_unit_test(test_ball_in_level_appears_at_expected_pixels),
        cmocka_unit_test(test_painter_order_matches_zbuffer),
        cmocka_unit_test(test_first_demo_frame_is_not_blank),
    };
    return cmocka_run_group_tests_name("render", tests, NULL, NULL);
}
