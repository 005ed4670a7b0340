/* The end of a world trace (src/world.c, bsp_world_trace) keeps the promise
 * of bsp_trace_line for the whole world: after a hit it is free of the
 * static hull and of every placed submodel, even where moving a
 * submodel's end back to world coordinates rounds it into solid. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "bsphull.h"
#include "bsphull_compile.h"

typedef struct text {
    char buf[4096];
    size_t len;
} text;

/* An axial box brush, its sides given by three points in qbsp's order. */
static void box(text *t, double x0, double y0, double z0, double x1, double y1, double z1)
{
    const double p[6][9] = {
        {x0, y0, z0, x0, y0 + 64, z0, x0, y0, z0 + 64}, {x0, y0, z0, x0, y0, z0 + 64, x0 + 64, y0, z0},
        {x0, y0, z0, x0 + 64, y0, z0, x0, y0 + 64, z0}, {x1, y1, z1, x1, y1 + 64, z1, x1 + 64, y1, z1},
        {x1, y1, z1, x1 + 64, y1, z1, x1, y1, z1 + 64}, {x1, y1, z1, x1, y1, z1 + 64, x1, y1 + 64, z1},
    };
    t->len += (size_t)snprintf(t->buf + t->len, sizeof t->buf - t->len, "{\n");
    for (int k = 0; k < 6; k++)
        t->len += (size_t)snprintf(t->buf + t->len, sizeof t->buf - t->len,
                                   "( %g %g %g ) ( %g %g %g ) ( %g %g %g ) wall 0 0 0 1 1\n", p[k][0],
                                   p[k][1], p[k][2], p[k][3], p[k][4], p[k][5], p[k][6], p[k][7], p[k][8]);
    t->len += (size_t)snprintf(t->buf + t->len, sizeof t->buf - t->len, "}\n");
    assert_true(t->len < sizeof t->buf);
}

/* A door (submodel 1) of a ceiling z = 64..96 and a wall x = 900..1000
 * under it, placed 60,000 units up; a sweep rises from 0.004 to 0 below
 * the ceiling and hits the wall. Its end in the door's frame is below the
 * ceiling, but 60,000 units up the end's z rounds to the ceiling's plane
 * (float steps of 0.0039 there), which is solid. */
static void test_submodel_end_free_in_world(void **state)
{
    (void)state;
    text t = {{0}, 0};
    t.len += (size_t)snprintf(t.buf, sizeof t.buf, "{\n\"classname\" \"worldspawn\"\n");
    box(&t, -64, -64, -1000, 64, 64, -990);
    t.len += (size_t)snprintf(t.buf + t.len, sizeof t.buf - t.len, "}\n{\n\"classname\" \"func_door\"\n");
    box(&t, -256, -256, 64, 2048, 256, 96);
    box(&t, 900, -256, 0, 1000, 256, 64);
    t.len += (size_t)snprintf(t.buf + t.len, sizeof t.buf - t.len, "}\n");
    bsp_error err;
    bsp_model *m = bsp_compile_map(t.buf, t.len, NULL, &err);
    assert_non_null(m);
    bsp_world *w = bsp_world_create(m, bsp_model_hull(m, 0, 0), &err);
    assert_non_null(w);
    bsp_world_begin_frame(w);
    const float origin[3] = {0, 0, 60000};
    assert_int_equal(bsp_world_set_submodel(w, 1, origin), BSP_OK);

    const float s[3] = {0, 0, 60063.99609375f}, e[3] = {1000, 0, 60064};
    /* in the door's frame the same sweep ends free, 1/32 before the wall */
    const float ls[3] = {0, 0, 63.99609375f}, le[3] = {1000, 0, 64};
    bsp_trace local = bsp_trace_line(m, bsp_model_hull(m, 1, 0), ls, le);
    assert_true(local.fraction < 1.0f);
    assert_true(local.end[0] == 899.96875f);
    const float back[3] = {local.end[0], local.end[1], local.end[2] + origin[2]};
    assert_int_equal(bsp_world_point_contents(w, back), BSP_CONTENTS_SOLID);

    bsp_world_trace_result r = bsp_world_trace(w, s, e, 0.0f, BSP_WORLD_NO_ID);
    assert_int_equal(r.trace.status, BSP_OK);
    assert_int_equal(r.hit, BSP_WORLD_HIT_SUBMODEL);
    assert_int_equal(r.submodel, 1);
    assert_true(r.trace.fraction > 0.0f && r.trace.fraction < local.fraction);
    assert_int_equal(bsp_world_point_contents(w, r.trace.end), BSP_CONTENTS_EMPTY);
    /* pulled back along the segment, towards the start */
    assert_true(r.trace.end[0] > 0.0f && r.trace.end[0] < local.end[0]);
    assert_true(r.trace.end[1] == 0.0f);
    bsp_world_free(w);
    bsp_model_free(m);
}

/* Bad arguments of bsp_world_trace_shape and bsp_world_touch: each gives
 * its documented status, fraction 0 and end = start where there is a
 * start; a box without a hull, on a model kept without brushes, gives
 * BSP_ERR_NO_HULL; a bad skin, RANGE or NONFINITE. */
static void test_world_queries_check_input(void **state)
{
    (void)state;
    text t = {{0}, 0};
    t.len += (size_t)snprintf(t.buf, sizeof t.buf, "{\n\"classname\" \"worldspawn\"\n");
    box(&t, -64, -64, -64, 64, 64, 0);
    t.len += (size_t)snprintf(t.buf + t.len, sizeof t.buf - t.len, "}\n");
    bsp_error err;
    bsp_compile_options co = bsp_default_compile_options();
    co.store_brushes = 0; /* no brushes to sweep a box without a hull against */
    bsp_model *m = bsp_compile_map(t.buf, t.len, &co, &err);
    assert_non_null(m);
    bsp_world *w = bsp_world_create(m, bsp_model_hull(m, 0, 0), &err);
    assert_non_null(w);
    bsp_world_begin_frame(w);
    const bsp_world_shape point = {{0, 0, 0}, {0, 0, 0}, 0}, nohull = {{-1, -1, -1}, {1, 1, 1}, 0};
    const float a[3] = {0, 0, 100}, b[3] = {0, 0, -10}, nan3[3] = {0, NAN, 0};
    bsp_world_trace_result r = bsp_world_trace_shape(w, &point, a, b, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r.trace.status, BSP_OK);
    assert_int_equal(r.hit, BSP_WORLD_HIT_STATIC);
    assert_true(r.trace.fraction > 0.0f && r.trace.fraction < 1.0f);

    r = bsp_world_trace_shape(NULL, &point, a, b, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r.trace.status, BSP_ERR_ARGUMENT);
    assert_true(r.trace.fraction == 0.0f && r.trace.end[2] == 100.0f);
    r = bsp_world_trace_shape(w, NULL, a, b, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r.trace.status, BSP_ERR_ARGUMENT);
    r = bsp_world_trace_shape(w, &point, a, NULL, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r.trace.status, BSP_ERR_ARGUMENT);
    assert_true(r.trace.end[2] == 100.0f);
    r = bsp_world_trace_shape(w, &point, NULL, b, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r.trace.status, BSP_ERR_ARGUMENT);
    assert_int_equal(r.hit, BSP_WORLD_HIT_NONE);
    r = bsp_world_trace_shape(w, &point, nan3, b, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r.trace.status, BSP_ERR_NONFINITE);
    r = bsp_world_trace_shape(w, &point, a, nan3, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r.trace.status, BSP_ERR_NONFINITE);
    assert_true(r.trace.fraction == 0.0f && r.trace.end[2] == 100.0f);
    r = bsp_world_trace_shape(w, &nohull, a, b, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r.trace.status, BSP_ERR_NO_HULL);
    assert_true(r.trace.end[2] == 100.0f);
    static const float skins[3] = {-0.01f, BSP_SKIN_MAX * 2, NAN};
    static const int want[3] = {BSP_ERR_RANGE, BSP_ERR_RANGE, BSP_ERR_NONFINITE};
    for (int i = 0; i < 3; i++) {
        bsp_trace_options o = bsp_default_trace_options();
        o.skin = skins[i];
        r = bsp_world_trace_shape(w, &point, a, b, BSP_WORLD_NO_ID, &o);
        assert_int_equal(r.trace.status, want[i]);
        assert_true(r.trace.fraction == 0.0f && r.trace.end[2] == 100.0f);
    }

    int32_t out[4];
    assert_int_equal(bsp_world_touch(w, &point, a, out, 4).status, BSP_OK);
    assert_int_equal(bsp_world_touch(w, NULL, a, out, 4).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_touch(w, &point, NULL, out, 4).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_touch(w, &point, a, NULL, 4).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_touch(w, &point, a, NULL, 0).status, BSP_OK);
    assert_int_equal(bsp_world_touch(w, &point, nan3, out, 4).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_touch(w, &nohull, a, out, 4).status, BSP_ERR_NO_HULL);
    /* shapes: each bad field alone */
    bsp_world_shape sh = point;
    for (int k = 0; k < 3; k++) {
        sh = point;
        sh.mins[k] = NAN;
        assert_int_equal(bsp_world_trace_shape(w, &sh, a, b, BSP_WORLD_NO_ID, NULL).trace.status,
                         BSP_ERR_NONFINITE);
        sh = point;
        sh.maxs[k] = INFINITY;
        assert_int_equal(bsp_world_touch(w, &sh, a, out, 4).status, BSP_ERR_NONFINITE);
        sh = point;
        sh.mins[k] = 1;
        assert_int_equal(bsp_world_trace_shape(w, &sh, a, b, BSP_WORLD_NO_ID, NULL).trace.status,
                         BSP_ERR_ARGUMENT);
    }
    sh = point;
    sh.radius = NAN;
    assert_int_equal(bsp_world_touch(w, &sh, a, out, 4).status, BSP_ERR_NONFINITE);
    sh.radius = -1;
    assert_int_equal(bsp_world_touch(w, &sh, a, out, 4).status, BSP_ERR_RANGE);
    sh.radius = 2e6f;
    assert_int_equal(bsp_world_touch(w, &sh, a, out, 4).status, BSP_ERR_RANGE);
    /* objects: each bad operand alone, and nothing inserted */
    const float c0[3] = {0, 0, 50}, lo[3] = {-1, -1, 40}, hi[3] = {1, 1, 42};
    for (int k = 0; k < 3; k++) {
        float bad_c[3] = {0, 0, 50}, bad_lo[3] = {-1, -1, 40};
        bad_c[k] = NAN;
        assert_int_equal(bsp_world_insert(w, 1, bad_c, 1), BSP_ERR_NONFINITE);
        bad_lo[k] = INFINITY;
        assert_int_equal(bsp_world_insert_box(w, 2, bad_lo, hi), BSP_ERR_NONFINITE);
        bad_lo[k] = 5 + hi[k];
        assert_int_equal(bsp_world_insert_box(w, 2, bad_lo, hi), BSP_ERR_RANGE);
    }
    assert_int_equal(bsp_world_insert(w, 1, c0, NAN), BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_insert(w, 1, c0, -1), BSP_ERR_RANGE);
    assert_int_equal(bsp_world_insert(w, BSP_WORLD_NO_ID, c0, 1), BSP_ERR_RANGE);
    assert_int_equal(bsp_world_insert_box(NULL, 2, lo, hi), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_insert_box(w, 2, lo, NULL), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_get_info(w).num_objects, 0);
    /* a box flat in x only is still a box: a sweep down the middle meets
     * its top */
    const float flo[3] = {0, -8, 40}, fhi[3] = {0, 8, 44};
    assert_int_equal(bsp_world_insert_box(w, 3, flo, fhi), BSP_OK);
    r = bsp_world_trace_shape(w, &point, a, b, BSP_WORLD_NO_ID, NULL);
    assert_int_equal(r.trace.status, BSP_OK);
    assert_int_equal(r.hit, BSP_WORLD_HIT_OBJECT);
    assert_int_equal(r.object_id, 3);
    assert_true(r.trace.end[2] >= 44.0f && r.trace.end[2] < 44.1f);
    bsp_world_free(w);
    bsp_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_submodel_end_free_in_world),
        cmocka_unit_test(test_world_queries_check_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
