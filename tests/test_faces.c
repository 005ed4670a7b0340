/* Visible faces (src/compile/faces.c): CSG of the brushes, outside removal, and
 * the partition into the point hull's leaves. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "faces.h"
#include "mathlib.h"
#include "model.h"
#include "testutil.h"

/* A box brush in Quake standard format (outward normals by qbsp's rule). */
static void box_brush(char *out, size_t cap, double x0, double y0, double z0, double x1, double y1, double z1,
                      const char *tex)
{
    snprintf(out, cap,
             "{\n"
             "( %g %g %g ) ( %g %g %g ) ( %g %g %g ) %s 0 0 0 1 1\n" /* -x */
             "( %g %g %g ) ( %g %g %g ) ( %g %g %g ) %s 0 0 0 1 1\n" /* +x */
             "( %g %g %g ) ( %g %g %g ) ( %g %g %g ) %s 0 0 0 1 1\n" /* -y */
             "( %g %g %g ) ( %g %g %g ) ( %g %g %g ) %s 0 0 0 1 1\n" /* +y */
             "( %g %g %g ) ( %g %g %g ) ( %g %g %g ) %s 0 0 0 1 1\n" /* -z */
             "( %g %g %g ) ( %g %g %g ) ( %g %g %g ) %s 0 0 0 1 1\n" /* +z */
             "}\n",
             x0, y0, z0, x0, y1, z0, x0, y0, z1, tex,  /* cross((0,-dy,0),(0,-dy,dz)) = -x */
             x1, y0, z0, x1, y0, z1, x1, y1, z0, tex,  /* +x */
             x0, y0, z0, x0, y0, z1, x1, y0, z0, tex,  /* -y */
             x0, y1, z0, x1, y1, z0, x0, y1, z1, tex,  /* +y */
             x0, y0, z0, x1, y0, z0, x0, y1, z0, tex,  /* -z */
             x0, y0, z1, x0, y1, z1, x1, y0, z1, tex); /* +z */
}

typedef struct level {
    char *text;
    size_t len, cap;
} level;

static void level_add(level *l, const char *s)
{
    size_t n = strlen(s);
    if (l->len + n + 1 > l->cap) {
        l->cap = (l->len + n + 1) * 2;
        l->text = realloc(l->text, l->cap);
    }
    memcpy(l->text + l->len, s, n + 1);
    l->len += n;
}

static void level_box(level *l, double x0, double y0, double z0, double x1, double y1, double z1, const char *tex)
{
    char b[2048];
    box_brush(b, sizeof b, x0, y0, z0, x1, y1, z1, tex);
    level_add(l, b);
}

/* A sealed room, inside [x0,x1] x [y0,y1] x [z0,z1], walls t thick,
 * overlapping at the corners as hand-made maps usually do. */
static void level_room(level *l, double x0, double y0, double z0, double x1, double y1, double z1, double t)
{
    level_box(l, x0 - t, y0 - t, z0 - t, x1 + t, y1 + t, z0, "floor");
    level_box(l, x0 - t, y0 - t, z1, x1 + t, y1 + t, z1 + t, "ceiling");
    level_box(l, x0 - t, y0 - t, z0 - t, x0, y1 + t, z1 + t, "wall");
    level_box(l, x1, y0 - t, z0 - t, x1 + t, y1 + t, z1 + t, "wall");
    level_box(l, x0 - t, y0 - t, z0 - t, x1 + t, y0, z1 + t, "wall");
    level_box(l, x0 - t, y1, z0 - t, x1 + t, y1 + t, z1 + t, "wall");
}

static double face_area(const bsp_face_set *s, const bsp_face *f)
{
    const float *v = s->vertices + (size_t)f->first_vertex * 3;
    double a[3] = {0, 0, 0};
    for (uint32_t i = 1; i + 1 < f->num_vertices; i++) {
        double e1[3], e2[3], c[3];
        for (int k = 0; k < 3; k++) {
            e1[k] = (double)v[i * 3 + k] - v[k];
            e2[k] = (double)v[(i + 1) * 3 + k] - v[k];
        }
        bsp_cross3(e1, e2, c);
        for (int k = 0; k < 3; k++)
            a[k] += c[k];
    }
    /* counter-clockwise seen from the front: the sum points along the normal */
    return 0.5 * (a[0] * f->normal[0] + a[1] * f->normal[1] + a[2] * f->normal[2]);
}

static double total_area(const bsp_face_set *s, int submodel)
{
    double sum = 0;
    for (size_t i = 0; i < s->num_faces; i++)
        if (s->faces[i].submodel == submodel)
            sum += face_area(s, &s->faces[i]);
    return sum;
}

static bsp_model *compile_text(const char *text, size_t len)
{
    bsp_compile_options o = bsp_default_compile_options();
    o.num_hulls = 1; /* the point hull is all the faces need */
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, &o, &err);
    if (!m)
        fail_msg("compile: %s", err.message);
    return m;
}

static bsp_face_set *build(const bsp_model *m, const char *text, size_t len)
{
    bsp_error err;
    bsp_face_set *s = bsp_faces_build(m, text, len, &err);
    if (!s)
        fail_msg("faces: %s (%s)", err.message, bsp_status_name(err.status));
    return s;
}

/* Every face lies on the boundary of its leaf: just in front of it is that
 * leaf, just behind it is the brush it came from. */
static void assert_faces_on_leaf_boundaries(const bsp_model *m, const bsp_face_set *s)
{
    for (size_t i = 0; i < s->num_faces; i++) {
        const bsp_face *f = &s->faces[i];
        const bsp_hull *h = bsp_model_hull(m, f->submodel, 0);
        const float *v = s->vertices + (size_t)f->first_vertex * 3;
        double c[3] = {0, 0, 0};
        for (uint32_t k = 0; k < f->num_vertices; k++)
            for (int q = 0; q < 3; q++)
                c[q] += v[k * 3 + q] / (double)f->num_vertices;
        double d = f->normal[0] * c[0] + f->normal[1] * c[1] + f->normal[2] * c[2] - f->dist;
        if (fabs(d) > 1e-2)
            fail_msg("face %zu: centre %g off its plane", i, d);
        double front[3], back[3];
        for (int q = 0; q < 3; q++) {
            front[q] = c[q] + 0.05 * f->normal[q];
            back[q] = c[q] - 0.05 * f->normal[q];
        }
        int cf, cb;
        int32_t leaf = bsp_faces_leaf_of_point(m, h->root, front, &cf);
        bsp_faces_leaf_of_point(m, h->root, back, &cb);
        if (leaf != f->leaf || cf != f->leaf_contents)
            fail_msg("face %zu at (%g %g %g): in front is leaf %d (contents %d), the face says %d (%d)", i, c[0],
                     c[1], c[2], (int)leaf, cf, (int)f->leaf, (int)f->leaf_contents);
        if (cf == BSP_CONTENTS_SOLID)
            fail_msg("face %zu faces solid", i);
        if (bsp_contents_strength(cb) < bsp_contents_strength(f->contents))
            fail_msg("face %zu at (%g %g %g): behind is contents %d, the face's brush is %d", i, c[0], c[1], c[2],
                     cb, (int)f->contents);
        if (f->num_vertices < 3 || face_area(s, f) <= 0)
            fail_msg("face %zu: %u vertices, area %g", i, f->num_vertices, face_area(s, f));
    }
}

static void test_box_room_has_its_six_inner_faces(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    level l = {0};
    level_add(&l, "{\n\"classname\" \"worldspawn\"\n");
    level_room(&l, -64, -32, 0, 64, 32, 96, 16);
    level_add(&l, "}\n");
    bsp_model *m = compile_text(l.text, l.len);
    bsp_face_set *s = build(m, l.text, l.len);
    assert_int_equal(s->num_faces, 6);
    assert_true(s->outside_removed);
    assert_int_equal(s->dropped, 0);
    int seen[6] = {0};
    for (size_t i = 0; i < 6; i++) {
        const bsp_face *f = &s->faces[i];
        assert_int_equal(f->submodel, 0);
        assert_int_equal(f->contents, BSP_CONTENTS_SOLID);
        assert_int_equal(f->leaf_contents, BSP_CONTENTS_EMPTY);
        assert_int_equal(f->leaf, s->faces[0].leaf); /* one leaf: the room */
        int axis = fabsf(f->normal[0]) == 1 ? 0 : fabsf(f->normal[1]) == 1 ? 1 : 2;
        assert_true(fabsf(f->normal[axis]) == 1.0f);
        int dir = f->normal[axis] > 0; /* into the room: the -x wall's face points +x */
        seen[axis * 2 + dir]++;
        const double expect[3] = {64.0 * 96.0, 128.0 * 96.0, 128.0 * 64.0};
        assert_float_equal(face_area(s, f), expect[axis], 1e-3);
        const double where[3][2] = {{64, -64}, {32, -32}, {96, 0}}; /* plane by direction */
        assert_float_equal(f->normal[axis] * f->dist, where[axis][dir], 1e-4);
        assert_int_equal(f->num_vertices, 4);
    }
    for (int k = 0; k < 6; k++)
        assert_int_equal(seen[k], 1);
    size_t n;
    assert_non_null(bsp_faces_in_leaf(s, 0, s->faces[0].leaf, &n));
    assert_int_equal(n, 6);
    assert_null(bsp_faces_in_leaf(s, 0, s->faces[0].leaf + 1, &n));
    assert_int_equal(n, 0);
    assert_faces_on_leaf_boundaries(m, s);
    bsp_faces_free(s);
    bsp_model_free(m);
    free(l.text);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

static void test_touching_boxes_hide_their_shared_face(void **state)
{
    (void)state;
    level l = {0};
    level_add(&l, "{\n\"classname\" \"worldspawn\"\n");
    level_box(&l, 0, 0, 0, 64, 64, 64, "a");
    level_box(&l, 64, 0, 0, 128, 64, 64, "b");
    level_add(&l, "}\n");
    bsp_model *m = compile_text(l.text, l.len);
    bsp_face_set *s = build(m, l.text, l.len);
    /* encloses nothing: its outside is all there is, and is kept */
    assert_false(s->outside_removed);
    assert_int_equal(s->num_faces, 10);
    for (size_t i = 0; i < s->num_faces; i++) {
        const bsp_face *f = &s->faces[i];
        int on_shared = fabsf(f->normal[0]) == 1 && fabsf(f->dist) == 64;
        assert_false(on_shared);
    }
    assert_float_equal(total_area(s, 0), 2 * 128 * 64 * 2 + 2 * 64 * 64, 1e-3);
    assert_faces_on_leaf_boundaries(m, s);
    bsp_faces_free(s);
    bsp_model_free(m);
    free(l.text);
}

/* The level's faces are those of the box [0,96] x [0,64] x [0,64], each
 * once (the union of [0,64] and [32,96] along x); frees the level. */
static void assert_union_of_two_boxes(level *l)
{
    bsp_model *m = compile_text(l->text, l->len);
    bsp_face_set *s = build(m, l->text, l->len);
    assert_float_equal(total_area(s, 0), 2 * 96 * 64 * 2 + 2 * 64 * 64, 1e-3);
    double top = 0;
    for (size_t i = 0; i < s->num_faces; i++)
        if (s->faces[i].normal[2] == 1)
            top += face_area(s, &s->faces[i]);
    assert_float_equal(top, 96 * 64, 1e-3);
    assert_faces_on_leaf_boundaries(m, s);
    bsp_faces_free(s);
    bsp_model_free(m);
    free(l->text);
}

static void test_overlapping_boxes_count_coplanar_faces_once(void **state)
{
    (void)state;
    level l = {0};
    level_add(&l, "{\n\"classname\" \"worldspawn\"\n");
    level_box(&l, 0, 0, 0, 64, 64, 64, "a");
    level_box(&l, 32, 0, 0, 96, 64, 64, "b");
    level_add(&l, "}\n");
    assert_union_of_two_boxes(&l);
}

static void test_room_with_pillars_has_exact_inner_area(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/room.map", &len);
    assert_non_null(text);
    bsp_model *m = compile_text(text, len);
    bsp_face_set *s = build(m, text, len);
    assert_true(s->outside_removed);
    /* floor and ceiling less four 64x64 pillars, four walls, sixteen pillar sides */
    double expect = 2 * (1024.0 * 1024 - 4 * 64 * 64) + 4 * 1024.0 * 256 + 16 * 64.0 * 256;
    assert_float_equal(total_area(s, 0), expect, 1e-2);
    assert_faces_on_leaf_boundaries(m, s);
    size_t sum = 0;
    for (size_t i = 0; i < s->num_faces;) {
        size_t n;
        const bsp_face *f = bsp_faces_in_leaf(s, s->faces[i].submodel, s->faces[i].leaf, &n);
        assert_ptr_equal(f, &s->faces[i]);
        sum += n;
        i += n;
    }
    assert_int_equal(sum, s->num_faces);
    bsp_faces_free(s);
    bsp_model_free(m);
    free(text);
}

/* Stacks of copies of two overlapping boxes have the faces of the one
 * union, each once: a copy's faces are clipped away by the later copy and
 * the earlier copies leave them as they are (the path that keeps stacks of
 * copies linear in their number). */
static void test_copies_count_their_faces_once(void **state)
{
    (void)state;
    level l = {0};
    level_add(&l, "{\n\"classname\" \"worldspawn\"\n");
    for (int i = 0; i < 300; i++)
        level_box(&l, 0, 0, 0, 64, 64, 64, "a");
    for (int i = 0; i < 100; i++)
        level_box(&l, 32, 0, 0, 96, 64, 64, "b");
    level_add(&l, "}\n");
    assert_union_of_two_boxes(&l);
}

static void test_water_surface_is_kept_and_marked(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/water.map", &len);
    assert_non_null(text);
    bsp_model *m = compile_text(text, len);
    bsp_face_set *s = build(m, text, len);
    /* water pit x in [-96, 96], y in [-96, 96], surface at z = -16 */
    double surface = 0, under = 0;
    for (size_t i = 0; i < s->num_faces; i++) {
        const bsp_face *f = &s->faces[i];
        if (f->contents == BSP_CONTENTS_WATER) {
            assert_float_equal(f->normal[2], 1, 0);
            assert_float_equal(f->dist, -16, 1e-4);
            assert_int_equal(f->leaf_contents, BSP_CONTENTS_EMPTY);
            surface += face_area(s, f);
        }
        if (f->leaf_contents == BSP_CONTENTS_WATER) {
            assert_int_equal(f->contents, BSP_CONTENTS_SOLID); /* pit walls and bottom seen under water */
            under += face_area(s, f);
        }
    }
    assert_float_equal(surface, 192.0 * 192.0, 1e-2);
    /* the pit's bottom and four walls below the surface (z in [-128, -16]) */
    assert_float_equal(under, 192.0 * 192.0 + 4 * 192.0 * 112.0, 1e-2);
    assert_faces_on_leaf_boundaries(m, s);
    bsp_faces_free(s);
    bsp_model_free(m);
    free(text);
}

static void test_levels_faces_lie_on_their_leaves(void **state)
{
    (void)state;
    const char *files[] = {"data/stairs.map", "data/ramps.map", "data/rotated.map", "data/thinwall.map",
                           "data/door.map",   "data/clip.map",  "data/valve.map",   "../demo/level.map"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        size_t len;
        char *text = bsp_test_read_file(files[i], &len);
        if (!text)
            fail_msg("cannot read %s", files[i]);
        bsp_model *m = compile_text(text, len);
        bsp_face_set *s = build(m, text, len);
        assert_true(s->num_faces > 0);
        assert_faces_on_leaf_boundaries(m, s);
        bsp_faces_free(s);
        bsp_model_free(m);
        free(text);
    }
}

/* Quake's E1M1: sealed by its world brushes (sky included), so its
 * outside is dropped; every face still lies on its leaf. */
static void test_e1m1_is_sealed(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    assert_non_null(text);
    bsp_model *m = compile_text(text, len);
    bsp_face_set *s = build(m, text, len);
    assert_true(s->outside_removed);
    printf("e1m1: %zu faces, %zu vertices, %d slivers dropped\n", s->num_faces, s->num_vertices, s->dropped);
    assert_true(s->num_faces > 1000);
    assert_faces_on_leaf_boundaries(m, s);
    bsp_faces_free(s);
    bsp_model_free(m);
    free(text);
}

static void test_door_faces_belong_to_submodel_1(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/door.map", &len);
    assert_non_null(text);
    bsp_model *m = compile_text(text, len);
    bsp_face_set *s = build(m, text, len);
    /* the open doorway joins the room's two halves; the room itself is sealed */
    assert_true(s->outside_removed);
    /* the door: x in [-4, 4], y in [-64, 64], z in [0, 128], all six faces */
    assert_float_equal(total_area(s, 1), 2 * (8.0 * 128 + 8.0 * 128 + 128.0 * 128), 1e-2);
    for (size_t i = 0; i < s->num_faces; i++)
        assert_true(s->faces[i].submodel == 0 || s->faces[i].submodel == 1);
    bsp_faces_free(s);
    bsp_model_free(m);
    free(text);
}

static void test_a_leak_keeps_the_outside(void **state)
{
    (void)state;
    level l = {0};
    level_add(&l, "{\n\"classname\" \"worldspawn\"\n");
    level_room(&l, -64, -64, 0, 64, 64, 96, 16);
    level_add(&l, "}\n{\n\"classname\" \"info_player_start\"\n\"origin\" \"0 0 32\"\n}\n");
    bsp_model *m = compile_text(l.text, l.len);
    bsp_face_set *inside = build(m, l.text, l.len);
    assert_true(inside->outside_removed);
    assert_int_equal(inside->num_faces, 6);
    bsp_faces_free(inside);
    bsp_model_free(m);
    /* the same room with the player standing outside it: a leak */
    level_add(&l, "{\n\"classname\" \"light\"\n\"origin\" \"500 0 32\"\n}\n");
    m = compile_text(l.text, l.len);
    bsp_face_set *leak = build(m, l.text, l.len);
    assert_false(leak->outside_removed);
    assert_true(leak->num_faces > 6);
    bsp_faces_free(leak);
    bsp_model_free(m);
    free(l.text);
}

/* Builds the faces of m with the n-th allocation failing, for n = 0, 1, ...
 * until a build succeeds (at most limit tries): every failure is reported as
 * BSP_ERR_NOMEM and leaks nothing. */
static void faces_survive_each_allocation_failure(const bsp_model *m, const char *text, size_t len, long limit,
                                                  const char *what)
{
    bsp_error err;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    int ok = 0;
    long n = 0;
    for (; n < limit && !ok; n++) {
        bsp_test_counter_fail_after(n);
        bsp_face_set *s = bsp_faces_build(m, text, len, &err);
        bsp_test_counter_fail_after(-1);
        if (s) {
            ok = 1;
            bsp_faces_free(s);
        } else {
            assert_int_equal(err.status, BSP_ERR_NOMEM);
        }
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
    }
    bsp_set_allocator(NULL);
    assert_true(ok);
    print_message("faces of %s: built after %ld allocation failures in turn\n", what, n - 1);
}

static void test_bad_input_is_reported(void **state)
{
    (void)state;
    level l = {0};
    level_add(&l, "{\n\"classname\" \"worldspawn\"\n");
    level_box(&l, 0, 0, 0, 64, 64, 64, "a");
    level_add(&l, "}\n");
    bsp_model *m = compile_text(l.text, l.len);
    size_t base_len = l.len;
    bsp_error err;
    assert_null(bsp_faces_build(NULL, l.text, l.len, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_faces_build(m, "{ \"classname\" ", 14, &err));
    assert_int_equal(err.status, BSP_ERR_PARSE);
    level_add(&l, "{\n\"classname\" \"func_door\"\n");
    level_box(&l, 100, 0, 0, 110, 64, 64, "door");
    level_add(&l, "}\n");
    assert_null(bsp_faces_build(m, l.text, l.len, &err)); /* the text has a submodel the model lacks */
    assert_int_equal(err.status, BSP_ERR_RANGE);
    assert_null(bsp_faces_build(m, NULL, 5, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_string_equal(err.message, "faces: NULL model or text");
    assert_null(bsp_faces_build(m, NULL, 0, &err)); /* no text: no worldspawn */
    assert_int_equal(err.status, BSP_ERR_PARSE);
    /* a model compiled with a box hull alone has no hull for faces */
    bsp_compile_options box = bsp_default_compile_options();
    box.num_hulls = 1;
    box.hull_mins[0][0] = box.hull_mins[0][1] = box.hull_mins[0][2] = -8;
    box.hull_maxs[0][0] = box.hull_maxs[0][1] = box.hull_maxs[0][2] = 8;
    box.store_faces = 0;
    bsp_model *boxed = bsp_compile_map(l.text, base_len, &box, &err);
    if (!boxed)
        fail_msg("box hull compile: %s", err.message);
    assert_null(bsp_faces_build(boxed, l.text, base_len, &err));
    assert_int_equal(err.status, BSP_ERR_NO_HULL);
    assert_string_equal(err.message, "faces: submodel 0 has no point hull");
    bsp_model_free(boxed);
    /* allocation failures are reported and leak nothing */
    faces_survive_each_allocation_failure(m, l.text, base_len, 4000, "one box");
    bsp_model_free(m);
    free(l.text);
    /* and of a level with touching, overlapping and liquid brushes and a
     * door: every allocation failing in turn */
    level r = {0};
    level_add(&r, "{\n\"classname\" \"worldspawn\"\n");
    level_box(&r, -256, -256, -16, 256, 256, 0, "floor");
    level_box(&r, -256, -256, 0, -240, 256, 128, "wall");
    level_box(&r, -240, -64, 0, -128, 64, 64, "block");
    level_box(&r, -160, -32, 32, -96, 32, 96, "block");
    level_box(&r, 0, 0, 0, 128, 128, 48, "*water");
    level_box(&r, 128, 0, 0, 160, 128, 48, "wall");
    level_add(&r, "}\n{\n\"classname\" \"func_door\"\n");
    level_box(&r, 64, -128, 0, 72, -64, 96, "door");
    level_add(&r, "}\n");
    m = compile_text(r.text, r.len);
    faces_survive_each_allocation_failure(m, r.text, r.len, 20000, "a small level");
    bsp_model_free(m);
    free(r.text);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_box_room_has_its_six_inner_faces),
        cmocka_unit_test(test_touching_boxes_hide_their_shared_face),
        cmocka_unit_test(test_overlapping_boxes_count_coplanar_faces_once),
        cmocka_unit_test(test_copies_count_their_faces_once),
        cmocka_unit_test(test_room_with_pillars_has_exact_inner_area),
        cmocka_unit_test(test_water_surface_is_kept_and_marked),
        cmocka_unit_test(test_levels_faces_lie_on_their_leaves),
        cmocka_unit_test(test_e1m1_is_sealed),
        cmocka_unit_test(test_door_faces_belong_to_submodel_1),
        cmocka_unit_test(test_a_leak_keeps_the_outside),
        cmocka_unit_test(test_bad_input_is_reported),
    };
    return cmocka_run_group_tests_name("faces", tests, NULL, NULL);
}
