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
#include "offscreen.h"
#include "render.h"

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
    bsp_camera cam = {{0, 0, 0}, {100, 0, 0}, 90, 1, 1000, W, H};
    float x, y;
    /* straight ahead: the centre */
    const float ahead[3] = {100, 0, 0};
    assert_true(bsp_camera_project(&cam, ahead, &x, &y));
    assert_float_equal(x, W / 2.0f, 1e-3);
    assert_float_equal(y, H / 2.0f, 1e-3);
    /* 90 degrees vertical fov: z = distance is the top edge; +y is to the left */
    const float top[3] = {100, 0, 100};
    assert_true(bsp_camera_project(&cam, top, &x, &y));
    assert_float_equal(y, (float)H, 1e-2);
    const float left[3] = {100, 50, 0};
    assert_true(bsp_camera_project(&cam, left, &x, &y));
    float expect = W / 2.0f - 50.0f / 100.0f * (H / 2.0f);
    assert_float_equal(x, expect, 1e-2);
    const float behind[3] = {-10, 0, 0};
    assert_false(bsp_camera_project(&cam, behind, &x, &y));
}

static void test_sphere_appears_where_projected(void **state)
{
    (void)state;
    bsp_error err;
    bsp_offscreen *o = bsp_offscreen_create(W, H, &err);
    assert_non_null(o);
    bsp_camera cam = {{0, 0, 0}, {100, 0, 0}, 90, 1, 1000, W, H};
    /* 20 units left of and 10 above the axis at distance 100 */
    const float c[3] = {100, 20, 10}, red[3] = {1, 0, 0};
    bsp_render_begin(&cam, 0);
    bsp_render_sphere(c, 6, red);
    unsigned char *rgb = malloc(W * H * 3);
    bsp_render_read_rgb(W, H, rgb);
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
    bsp_offscreen_free(o);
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
    assert_int_equal(bsp_png_write(path, rgb, 7, 5, 6, &err), BSP_OK);
    bsp_image img;
    assert_int_equal(bsp_png_read(path, &img, &err), BSP_OK);
    assert_int_equal(img.width, 7);
    assert_int_equal(img.height, 5);
    assert_memory_equal(img.rgb, rgb, sizeof rgb);
    bsp_image_free(&img);
    unlink(path);
    assert_int_equal(bsp_png_read(path, &img, &err), BSP_ERR_IO);
    FILE *f = fopen(path, "wb");
    fputs("not a png", f);
    fclose(f);
    assert_int_equal(bsp_png_read(path, &img, &err), BSP_ERR_IO);
    assert_non_null(strstr(err.message, "not a readable PNG"));
    unlink(path);
    rmdir(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_camera_projects_like_a_pinhole),
        cmocka_unit_test(test_sphere_appears_where_projected),
        cmocka_unit_test(test_png_round_trip),
    };
    return cmocka_run_group_tests_name("render", tests, NULL, NULL);
}
