/* Sweeps of any box size (src/runtime/brushtrace.c): against brute force
 * over the level's brushes (tests/support/brute*.c expands each .map
 * brush for the box from its own vertices and clips the segment against
 * it) on random and terrain levels for boxes of random size; starting in
 * solid; boxes with a compiled hull against that hull; Quake's nearest
 * larger hull; levels without brushes; misuse. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brushtrace.h"
#include "brute.h"
#include "brute_check.h"
#include "brute_sweep.h"
#include "bsphull_compile.h"
#include "levelgen.h"
#include "model.h"
#include "testutil.h"

static const float player_mins[3] = {-16, -16, -24}, player_maxs[3] = {16, 16, 32};

/* The brute-force set of one box: the end of a sweep is in solid when it
 * lies inside an expanded brush shrunk by the tolerance. */
typedef struct box_set {
    const bsp_sweep_set *set;
    double tol;
} box_set;

static int box_set_blocked(const void *ctx, const float p[3])
{
    const box_set *b = ctx;
    double q[3] = {p[0], p[1], p[2]};
    return bsp_sweep_point_contents(b->set, q, -b->tol) != BSP_CONTENTS_EMPTY;
}

/* A random box: each half size 1..24 on either side of the origin, not
 * centred (the sum's support differs per side), so that no compiled hull
 * matches it. */
static void random_box(bsp_test_rng *r, float mins[3], float maxs[3])
{
    for (int a = 0; a < 3; a++) {
        mins[a] = -(float)bsp_test_rng_uniform(r, 1, 24);
        maxs[a] = (float)bsp_test_rng_uniform(r, 1, 24);
    }
}

typedef struct any_box_stats {
    bsp_check_counts c;
    long boxes;
} any_box_stats;

/* `boxes` random boxes, `n` sweeps each (half of them 1-40 units, half
 * across the level, a third of all starting next to a brush so that many
 * start in solid), every one checked against brute force. */
static int check_level_any_box(const char *label, const char *text, size_t len, uint64_t seed, int boxes, int n,
                               double tol, any_box_stats *st)
{
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    if (!m)
        printf("%s: compile: %s\n", label, err.message);
    assert_non_null(m);
    bsp_brute *brute = bsp_brute_create(text, len);
    assert_non_null(brute);
    float lo[3], hi[3];
    assert_int_equal(bsp_model_submodel_bounds(m, 0, lo, hi), BSP_OK);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    int ok = 1;
    for (int bi = 0; bi < boxes && ok; bi++) {
        float mins[3], maxs[3];
        random_box(&r, mins, maxs);
        assert_null(bsp_model_hull_for_box(m, 0, mins, maxs));
        bsp_sweep_set set;
        bsp_sweep_set_init(&set);
        assert_true(bsp_sweep_set_expand_brute(brute, 0, mins, maxs, &set) >= 0);
        box_set bs = {&set, tol};
        st->boxes++;
        for (int i = 0; i < n && ok; i++) {
            float a[3], b[3];
            if (i % 3 == 2 && set.num_brushes > 0) {
                const bsp_sweep_brush *sb = &set.brushes[bsp_test_rng_int(&r, 0, set.num_brushes - 1)];
                for (int k = 0; k < 3; k++)
                    a[k] = (float)bsp_test_rng_uniform(&r, sb->mins[k] - 4, sb->maxs[k] + 4);
            } else {
                for (int k = 0; k < 3; k++)
                    a[k] = (float)bsp_test_rng_uniform(&r, lo[k] - 64, hi[k] + 64);
            }
            if (i % 2) {
                for (int k = 0; k < 3; k++)
                    b[k] = (float)bsp_test_rng_uniform(&r, lo[k] - 64, hi[k] + 64);
            } else {
                double l = bsp_test_rng_uniform(&r, 1, 40);
                for (int k = 0; k < 3; k++)
                    b[k] = a[k] + (float)(l * bsp_test_rng_uniform(&r, -1, 1));
            }
            bsp_trace tr = bsp_trace_box(m, 0, mins, maxs, a, b);
            char msg[1024];
            const char *why =
                bsp_check_trace_result(tr, box_set_blocked, &bs, &set, a, b, tol, &st->c, msg, sizeof msg);
            if (why) {
                printf("%s seed %llu box %d (%g %g %g : %g %g %g) sweep %d: %s\n", label, (unsigned long long)seed,
                       bi, mins[0], mins[1], mins[2], maxs[0], maxs[1], maxs[2], i, why);
                ok = 0;
            }
        }
        bsp_sweep_set_free(&set);
    }
    bsp_brute_free(brute);
    bsp_model_free(m);
    return ok;
}

static void test_random_levels_any_box(void **state)
{
    (void)state;
    const uint64_t seeds[] = {41, 42, 43};
    any_box_stats st;
    memset(&st, 0, sizeof st);
    for (size_t si = 0; si < sizeof seeds / sizeof *seeds; si++) {
        bsp_levelgen_options o = bsp_levelgen_defaults();
        o.num_brushes = 60;
        o.extent = 384;
        o.max_size = 96;
        size_t len;
        char *text = bsp_levelgen(seeds[si], &o, &len);
        assert_non_null(text);
        assert_true(check_level_any_box("levelgen", text, len, seeds[si], 12, 300, 1e-3, &st));
        free(text);
    }
    /* the seeds exercise every case */
    assert_true(st.c.hits > st.c.traces / 4 && st.c.planes > st.c.traces / 10 && st.c.started > st.c.traces / 20);
}

static void test_terrain_any_box(void **state)
{
    (void)state;
    const uint64_t seeds[] = {51, 52};
    any_box_stats st;
    memset(&st, 0, sizeof st);
    for (size_t si = 0; si < sizeof seeds / sizeof *seeds; si++) {
        bsp_terrain_options o = bsp_terrain_defaults();
        o.cells = 8;
        size_t len;
        char *text = bsp_levelgen_terrain(seeds[si], &o, &len);
        assert_non_null(text);
        assert_true(check_level_any_box("terrain", text, len, seeds[si], 10, 300, 1e-3, &st));
        free(text);
    }
    assert_true(st.c.hits > st.c.traces / 4 && st.c.planes > st.c.traces / 20 && st.c.started > st.c.traces / 20);
}

static void test_e1m1_any_box(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    assert_non_null(text);
    any_box_stats st;
    memset(&st, 0, sizeof st);
    assert_true(check_level_any_box("e1m1", text, len, 61, 4, 300, 1e-3, &st));
    assert_true(st.c.hits > st.c.traces / 4 && st.c.started > st.c.traces / 20);
    free(text);
}

/* ---- hand-made cases ------------------------------------------------------------- */

static const char box_room[] = "{\n\"classname\" \"worldspawn\"\n"
                               /* a floor slab 0..64 in z, and a block above it at x 100..200 */
                               "{\n( -512 -512 0 ) ( -512 512 0 ) ( 512 -512 0 ) floor 0 0 0 1 1\n"
                               "( -512 -512 -64 ) ( 512 -512 -64 ) ( -512 512 -64 ) floor 0 0 0 1 1\n"
                               "( -512 -512 0 ) ( 512 -512 0 ) ( -512 -512 -64 ) floor 0 0 0 1 1\n"
                               "( -512 512 0 ) ( -512 512 -64 ) ( 512 512 0 ) floor 0 0 0 1 1\n"
                               "( -512 -512 0 ) ( -512 -512 -64 ) ( -512 512 0 ) floor 0 0 0 1 1\n"
                               "( 512 -512 0 ) ( 512 512 0 ) ( 512 -512 -64 ) floor 0 0 0 1 1\n}\n"
                               "{\n( 100 -50 128 ) ( 100 50 128 ) ( 200 -50 128 ) wall 0 0 0 1 1\n"
                               "( 100 -50 0 ) ( 200 -50 0 ) ( 100 50 0 ) wall 0 0 0 1 1\n"
                               "( 100 -50 128 ) ( 200 -50 128 ) ( 100 -50 0 ) wall 0 0 0 1 1\n"
                               "( 100 50 128 ) ( 100 50 0 ) ( 200 50 128 ) wall 0 0 0 1 1\n"
                               "( 100 -50 128 ) ( 100 -50 0 ) ( 100 50 128 ) wall 0 0 0 1 1\n"
                               "( 200 -50 128 ) ( 200 50 128 ) ( 200 -50 0 ) wall 0 0 0 1 1\n}\n"
                               "}\n";

static bsp_model *compile_text(const char *text, const bsp_compile_options *o)
{
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, strlen(text), o, &err);
    if (!m)
        printf("compile: %s\n", err.message);
    assert_non_null(m);
    return m;
}

/* An 8x8x8 grenade box against the block's face: stops skin before it, the
 * plane moved out by the box's half size; dropped on the floor, stops 4
 * (plus skin) above it. */
static void test_small_box_hits_faces(void **state)
{
    (void)state;
    bsp_model *m = compile_text(box_room, NULL);
    assert_true(bsp_model_get_info(m).num_brushes == 2);
    const float mins[3] = {-4, -4, -4}, maxs[3] = {4, 4, 4};
    const float a[3] = {0, 0, 64}, b[3] = {150, 0, 64};
    bsp_trace t = bsp_trace_box(m, 0, mins, maxs, a, b);
    assert_int_equal(t.status, BSP_OK);
    assert_false(t.start_solid);
    assert_true(t.plane.normal[0] == -1.0f && t.plane.normal[1] == 0.0f && t.plane.normal[2] == 0.0f);
    assert_true(t.plane.dist == -96.0f);
    assert_float_equal(t.end[0], 96.0f - BSP_SKIN, 1e-4f);
    assert_float_equal(t.fraction, (96.0f - BSP_SKIN) / 150.0f, 1e-6f);
    assert_int_equal(t.contents, BSP_CONTENTS_SOLID);
    const float c[3] = {0, 0, 64}, d[3] = {0, 0, -64};
    t = bsp_trace_box(m, 0, mins, maxs, c, d);
    assert_true(t.plane.normal[2] == 1.0f && t.plane.dist == 4.0f);
    assert_float_equal(t.end[2], 4.0f + BSP_SKIN, 1e-4f);
    /* no hit: the end exactly as given */
    const float e[3] = {-100, -100, 64}, f[3] = {-50, 80, 70};
    t = bsp_trace_box(m, 0, mins, maxs, e, f);
    assert_true(t.fraction == 1.0f && memcmp(t.end, f, sizeof f) == 0 && !t.start_solid &&
                t.contents == BSP_CONTENTS_EMPTY && t.plane.normal[0] == 0.0f);
    bsp_model_free(m);
}

/* Starting inside the block: leaving it is free (start_solid, then the
 * floor, or nothing); staying inside is all_solid; the floor slab touching
 * the block counts as one solid with it (as the compiled hulls merge it). */
static void test_start_in_solid(void **state)
{
    (void)state;
    bsp_model *m = compile_text(box_room, NULL);
    const float mins[3] = {-4, -4, -4}, maxs[3] = {4, 4, 4};
    const float a[3] = {150, 0, 64}, b[3] = {300, 0, 64};
    bsp_trace t = bsp_trace_box(m, 0, mins, maxs, a, b);
    assert_true(t.start_solid && !t.all_solid && t.fraction == 1.0f && memcmp(t.end, b, sizeof b) == 0);
    const float c[3] = {160, 0, 64};
    t = bsp_trace_box(m, 0, mins, maxs, a, c);
    assert_true(t.start_solid && t.all_solid && t.fraction == 0.0f && memcmp(t.end, a, sizeof a) == 0);
    assert_int_equal(t.contents, BSP_CONTENTS_SOLID);
    /* zero length: a point test */
    t = bsp_trace_box(m, 0, mins, maxs, a, a);
    assert_true(t.all_solid && t.fraction == 0.0f);
    /* from inside the block down through the floor it touches: all solid;
     * out of the block's side then down onto the floor: that hit */
    const float d[3] = {150, 0, -20};
    t = bsp_trace_box(m, 0, mins, maxs, a, d);
    assert_true(t.start_solid && t.all_solid);
    const float e[3] = {150, 0, 100}, g[3] = {300, 0, -100};
    t = bsp_trace_box(m, 0, mins, maxs, e, g);
    assert_true(t.start_solid && !t.all_solid && t.fraction < 1.0f && t.fraction > 0.0f);
    assert_true(t.plane.normal[2] == 1.0f && t.plane.dist == 4.0f);
    assert_true(t.end[2] > 4.0f && t.end[0] > 204.0f);
    bsp_model_free(m);
}

/* A box that has a hull gives that hull's sweep; the brushes give the same
 * result within what the compiled planes' rounding moves (the plane pool
 * and float: src/compile/brush.h's 0.004, measured below on E1M1). */
static void test_exact_size_matches_hull(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    assert_non_null(text);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    assert_non_null(m);
    const bsp_hull *h = bsp_model_hull_for_box(m, 0, player_mins, player_maxs);
    assert_non_null(h);
    float lo[3], hi[3];
    assert_int_equal(bsp_model_submodel_bounds(m, 0, lo, hi), BSP_OK);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 71);
    double worst = 0;
    int compared = 0, same_flags = 0;
    for (int i = 0; i < 4000; i++) {
        float a[3], b[3];
        for (int k = 0; k < 3; k++) {
            a[k] = (float)bsp_test_rng_uniform(&r, lo[k], hi[k]);
            b[k] = i % 2 ? (float)bsp_test_rng_uniform(&r, lo[k], hi[k]) : a[k] + (float)bsp_test_rng_uniform(&r, -40, 40);
        }
        bsp_trace th = bsp_trace_box(m, 0, player_mins, player_maxs, a, b);
        bsp_trace tl = bsp_trace_line(m, h, a, b);
        assert_memory_equal(&th, &tl, sizeof th); /* the hull, not the brushes */
        bsp_trace tb = bsp_brush_trace(m, 0, player_mins, player_maxs, a, b, BSP_SKIN, BSP_BLOCK_DEFAULT);
        assert_int_equal(tb.status, BSP_OK);
        if (th.start_solid != tb.start_solid || th.all_solid != tb.all_solid)
            continue; /* a start within the rounding of a face */
        same_flags++;
        if (th.start_solid)
            continue;
        double dx = 0, len2 = 0;
        for (int k = 0; k < 3; k++) {
            double dk = (double)b[k] - a[k];
            len2 += dk * dk;
        }
        dx = fabs((double)th.fraction - tb.fraction) * sqrt(len2);
        if (dx > worst)
            worst = dx;
        compared++;
    }
    printf("exact-size box: %d sweeps compared, largest end difference %.6f units\n", compared, worst);
    assert_true(same_flags > 3900 && compared > 2500);
    /* a grazing sweep along a face differs by up to the whole way when the
     * rounding decides the graze; keep the bound at what E1M1 measures */
    assert_true(worst < 0.05);
    bsp_model_free(m);
    free(text);
}

/* Quake's behaviour: the smallest compiled box holding this one, placed by
 * its mins corner; without brushes only that option sweeps a box without
 * a hull. */
static void test_nearest_larger_and_no_brushes(void **state)
{
    (void)state;
    bsp_compile_options o = bsp_default_compile_options();
    o.store_brushes = 0;
    bsp_model *bare = compile_text(box_room, &o);
    assert_int_equal(bsp_model_get_info(bare).num_brushes, 0);
    const float mins[3] = {-4, -4, -4}, maxs[3] = {4, 4, 4};
    const float a[3] = {0, 0, 64}, b[3] = {150, 0, 64};
    bsp_trace t = bsp_trace_box(bare, 0, mins, maxs, a, b);
    assert_int_equal(t.status, BSP_ERR_NO_HULL);
    assert_true(t.fraction == 0.0f && memcmp(t.end, a, sizeof a) == 0);
    bsp_trace_options opt = bsp_default_trace_options();
    opt.box_hulls = BSP_BOX_NEAREST_LARGER;
    t = bsp_trace_box_ex(bare, 0, mins, maxs, a, b, &opt);
    assert_int_equal(t.status, BSP_OK);
    /* the player hull, its mins corner on the box's: its +x face at
     * origin x + 28 meets the block at 100 */
    const bsp_hull *h = bsp_model_hull_for_box(bare, 0, player_mins, player_maxs);
    const float off[3] = {12, 12, 20};
    float as[3], bs[3];
    for (int k = 0; k < 3; k++) {
        as[k] = a[k] + off[k];
        bs[k] = b[k] + off[k];
    }
    bsp_trace tl = bsp_trace_line(bare, h, as, bs);
    assert_true(t.fraction == tl.fraction);
    assert_float_equal(t.end[0], 100.0f - 28.0f - BSP_SKIN, 1e-3f);
    /* a box larger than every hull has none */
    const float big_mins[3] = {-40, -40, -40}, big_maxs[3] = {40, 40, 40};
    assert_int_equal(bsp_trace_box_ex(bare, 0, big_mins, big_maxs, a, b, &opt).status, BSP_ERR_NO_HULL);
    /* with brushes, the option still takes the hull */
    bsp_model *m = compile_text(box_room, NULL);
    bsp_trace t2 = bsp_trace_box_ex(m, 0, mins, maxs, a, b, &opt);
    assert_memory_equal(&t2, &t, sizeof t);
    bsp_trace t3 = bsp_trace_box(m, 0, mins, maxs, a, b);
    assert_float_equal(t3.end[0], 96.0f - BSP_SKIN, 1e-4f);
    bsp_model_free(m);
    bsp_model_free(bare);
}

/* A Quake 1 .bsp import keeps no brushes; a Quake 3 one does, and its
 * player box swept over them agrees with its compiled hull. */
static void test_imports(void **state)
{
    (void)state;
    size_t len;
    char *bytes = bsp_test_read_file("data/room.bsp", &len);
    assert_non_null(bytes);
    bsp_error err;
    bsp_model *q1 = bsp_model_from_quake_bsp(bytes, len, &err);
    assert_non_null(q1);
    assert_int_equal(bsp_model_get_info(q1).num_brushes, 0);
    const float mins[3] = {-4, -4, -4}, maxs[3] = {4, 4, 4}, a[3] = {0, 0, 0}, b[3] = {10, 0, 0};
    assert_int_equal(bsp_trace_box(q1, 0, mins, maxs, a, b).status, BSP_ERR_NO_HULL);
    bsp_model_free(q1);
    free(bytes);

    bytes = bsp_test_read_file("data/q3dm6ish.bsp", &len);
    assert_non_null(bytes);
    bsp_model *q3 = bsp_model_from_q3_bsp(bytes, len, NULL, NULL, &err);
    assert_non_null(q3);
    assert_true(bsp_model_get_info(q3).num_brushes > 10);
    float lo[3], hi[3];
    assert_int_equal(bsp_model_submodel_bounds(q3, 0, lo, hi), BSP_OK);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 81);
    int hits = 0, agree = 0, free_starts = 0;
    for (int i = 0; i < 500; i++) {
        float s[3], e[3];
        for (int k = 0; k < 3; k++) {
            s[k] = (float)bsp_test_rng_uniform(&r, lo[k], hi[k]);
            e[k] = (float)bsp_test_rng_uniform(&r, lo[k], hi[k]);
        }
        bsp_trace th = bsp_trace_box(q3, 0, player_mins, player_maxs, s, e);
        bsp_trace tb = bsp_brush_trace(q3, 0, player_mins, player_maxs, s, e, BSP_SKIN, BSP_BLOCK_DEFAULT);
        if (th.start_solid)
            continue;
        free_starts++;
        hits += th.fraction < 1.0f;
        double l = 0;
        for (int k = 0; k < 3; k++)
            l += ((double)e[k] - s[k]) * ((double)e[k] - s[k]);
        /* ends within 0.01 units of each other along the segment */
        agree += !tb.start_solid && fabs((double)th.fraction - tb.fraction) * sqrt(l) < 0.01;
    }
    printf("q3dm6ish: %d of %d free starts (%d hits) end within 0.01 units of the hull's sweep\n", agree,
           free_starts, hits);
    assert_true(hits > 50);
    assert_true(agree >= free_starts - free_starts / 100);
    bsp_model_free(q3);
    free(bytes);
}

/* Saved and loaded, the brushes sweep as before, bit for bit; the same
 * inputs always give the same bits. */
static void test_save_load_deterministic(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_levelgen(91, NULL, &len);
    assert_non_null(text);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    assert_non_null(m);
    void *img;
    size_t n = bsp_model_to_memory(m, &img, &err);
    assert_true(n > 0);
    bsp_model *l = bsp_model_from_memory(img, n, &err);
    assert_non_null(l);
    assert_int_equal(bsp_model_get_info(l).num_brushes, bsp_model_get_info(m).num_brushes);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 92);
    for (int i = 0; i < 500; i++) {
        float mins[3], maxs[3], a[3], b[3];
        random_box(&r, mins, maxs);
        for (int k = 0; k < 3; k++) {
            a[k] = (float)bsp_test_rng_uniform(&r, -1100, 1100);
            b[k] = (float)bsp_test_rng_uniform(&r, -1100, 1100);
        }
        bsp_trace t1 = bsp_trace_box(m, 0, mins, maxs, a, b), t2 = bsp_trace_box(l, 0, mins, maxs, a, b),
                  t3 = bsp_trace_box(m, 0, mins, maxs, a, b);
        assert_memory_equal(&t1, &t2, sizeof t1);
        assert_memory_equal(&t1, &t3, sizeof t1);
    }
    bsp_model_free(l);
    bsp_free(img);
    bsp_model_free(m);
    free(text);
}

/* The world sweeps a box without a hull over the level's brushes and each
 * placed submodel's: with nothing placed the level's sweep exactly; with
 * the door placed the nearer of the two; a crouching controller (a box
 * 16 units lower than the player's) climbs stairs.map and never ends a
 * frame in solid. */
static void test_world_and_controller(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/door.map", &len);
    assert_non_null(text);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    free(text);
    assert_non_null(m);
    bsp_world *w = bsp_world_create(m, bsp_model_hull(m, 0, 0), &err);
    assert_non_null(w);
    const bsp_world_shape sh = {{-4, -4, -4}, {4, 4, 4}, 0};
    float lo[3], hi[3];
    assert_int_equal(bsp_model_submodel_bounds(m, 0, lo, hi), BSP_OK);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 101);
    float a[300][3], b[300][3];
    for (int i = 0; i < 300; i++)
        for (int k = 0; k < 3; k++) {
            a[i][k] = (float)bsp_test_rng_uniform(&r, lo[k], hi[k]);
            b[i][k] = (float)bsp_test_rng_uniform(&r, lo[k], hi[k]);
        }
    bsp_world_begin_frame(w);
    int hits = 0;
    for (int i = 0; i < 300; i++) {
        bsp_world_trace_result t = bsp_world_trace_shape(w, &sh, a[i], b[i], BSP_WORLD_NO_ID, NULL);
        bsp_trace tb = bsp_trace_box(m, 0, sh.mins, sh.maxs, a[i], b[i]);
        assert_int_equal(t.trace.status, BSP_OK);
        assert_memory_equal(&t.trace, &tb, sizeof tb);
        hits += t.hit == BSP_WORLD_HIT_STATIC;
    }
    assert_true(hits > 50);
    /* the door (submodel 1) placed at its own origin: the first of the two */
    const float zero[3] = {0, 0, 0};
    bsp_world_begin_frame(w);
    assert_int_equal(bsp_world_set_submodel(w, 1, zero), BSP_OK);
    int door_hits = 0;
    for (int i = 0; i < 300; i++) {
        bsp_world_trace_result t = bsp_world_trace_shape(w, &sh, a[i], b[i], BSP_WORLD_NO_ID, NULL);
        bsp_trace ts = bsp_trace_box(m, 0, sh.mins, sh.maxs, a[i], b[i]);
        bsp_trace td = bsp_trace_box(m, 1, sh.mins, sh.maxs, a[i], b[i]);
        assert_int_equal(t.trace.status, BSP_OK);
        if (ts.start_solid || td.start_solid)
            continue;
        float want = ts.fraction < td.fraction ? ts.fraction : td.fraction;
        assert_true(fabsf(t.trace.fraction - want) <= 1e-5f);
        door_hits += t.hit == BSP_WORLD_HIT_SUBMODEL;
        if (t.trace.fraction < 1.0f)
            assert_false(bsp_trace_box(m, 0, sh.mins, sh.maxs, t.trace.end, t.trace.end).start_solid ||
                         bsp_trace_box(m, 1, sh.mins, sh.maxs, t.trace.end, t.trace.end).start_solid);
    }
    assert_true(door_hits > 0);
    /* a sphere around such a box has nothing to go through */
    const bsp_world_shape round = {{-4, -4, -4}, {4, 4, 4}, 2};
    assert_int_equal(bsp_world_trace_shape(w, &round, a[0], b[0], BSP_WORLD_NO_ID, NULL).trace.status,
                     BSP_ERR_NO_HULL);
    bsp_world_free(w);
    bsp_model_free(m);

    text = bsp_test_read_file("data/stairs.map", &len);
    assert_non_null(text);
    m = bsp_compile_map(text, len, NULL, &err);
    assert_non_null(m);
    w = bsp_world_create(m, bsp_model_hull(m, 0, 0), &err);
    assert_non_null(w);
    bsp_controller_def d = bsp_default_controller_def();
    d.maxs[2] = 16; /* crouching */
    bsp_controller_state st;
    memset(&st, 0, sizeof st);
    st.origin[0] = -200;
    st.origin[2] = 30;
    bsp_controller_input in = {{320, 0, 0}, 0};
    const bsp_world_shape crouch = {{d.mins[0], d.mins[1], d.mins[2]}, {d.maxs[0], d.maxs[1], d.maxs[2]}, 0};
    int steps = 0;
    for (int f = 0; f < 300; f++) {
        bsp_controller_result cr = bsp_controller_step(w, &d, &st, &in, 1.0f / 60);
        assert_int_equal(cr.status, BSP_OK);
        steps += cr.stepped;
        assert_false(bsp_world_trace_shape(w, &crouch, st.origin, st.origin, BSP_WORLD_NO_ID, NULL).trace.start_solid);
    }
    assert_true(steps >= 8 && st.origin[0] > 300.0f && st.on_ground);
    assert_float_equal(st.origin[2], 128.0f + 24.0f, 0.2f);
    bsp_world_free(w);
    bsp_model_free(m);
    /* a model without brushes: the crouching box has no way to be swept */
    bsp_compile_options o = bsp_default_compile_options();
    o.store_brushes = 0;
    m = bsp_compile_map(text, len, &o, &err);
    free(text);
    assert_non_null(m);
    w = bsp_world_create(m, bsp_model_hull(m, 0, 0), &err);
    assert_non_null(w);
    bsp_controller_state before = st;
    assert_int_equal(bsp_controller_step(w, &d, &st, &in, 1.0f / 60).status, BSP_ERR_NO_HULL);
    assert_memory_equal(&st, &before, sizeof st);
    bsp_world_free(w);
    bsp_model_free(m);
}

static void test_misuse(void **state)
{
    (void)state;
    bsp_model *m = compile_text(box_room, NULL);
    const float mins[3] = {-4, -4, -4}, maxs[3] = {4, 4, 4}, a[3] = {0, 0, 64}, b[3] = {150, 0, 64};
    const float nan3[3] = {0, NAN, 0}, inf3[3] = {INFINITY, 0, 0}, far3[3] = {200000, 0, 0};
    const float bad_mins[3] = {5, -4, -4};
    assert_int_equal(bsp_trace_box(NULL, 0, mins, maxs, a, b).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_trace_box(m, 0, NULL, maxs, a, b).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_trace_box(m, 0, mins, maxs, a, NULL).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_trace_box(m, 0, nan3, maxs, a, b).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_trace_box(m, 0, mins, maxs, inf3, b).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_trace_box(m, 0, mins, maxs, a, nan3).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_trace_box(m, 0, mins, maxs, far3, b).status, BSP_ERR_RANGE);
    assert_int_equal(bsp_trace_box(m, 0, far3, far3, a, b).status, BSP_ERR_RANGE);
    assert_int_equal(bsp_trace_box(m, 1, mins, maxs, a, b).status, BSP_ERR_RANGE);
    assert_int_equal(bsp_trace_box(m, -1, mins, maxs, a, b).status, BSP_ERR_RANGE);
    bsp_trace t = bsp_trace_box(m, 0, bad_mins, maxs, a, b);
    assert_int_equal(t.status, BSP_ERR_ARGUMENT);
    assert_true(t.fraction == 0.0f && memcmp(t.end, a, sizeof a) == 0);
    bsp_trace_options o = bsp_default_trace_options();
    o.box_hulls = 2;
    assert_int_equal(bsp_trace_box_ex(m, 0, mins, maxs, a, b, &o).status, BSP_ERR_RANGE);
    o = bsp_default_trace_options();
    o.skin = 1.0f;
    assert_int_equal(bsp_trace_box_ex(m, 0, mins, maxs, a, b, &o).status, BSP_ERR_RANGE);
    o.skin = -1.0f;
    assert_int_equal(bsp_trace_box_ex(m, 0, mins, maxs, a, b, &o).status, BSP_ERR_RANGE);
    o.skin = NAN;
    assert_int_equal(bsp_trace_box_ex(m, 0, mins, maxs, a, b, &o).status, BSP_ERR_RANGE);
    /* a box whose maxs alone pass the coordinate limit */
    const float far_maxs[3] = {4, 4, 200000};
    assert_int_equal(bsp_trace_box(m, 0, mins, far_maxs, a, b).status, BSP_ERR_RANGE);
    /* the nearest larger hull must hold the box on every side: one longer
     * than every hull along x has none */
    o = bsp_default_trace_options();
    o.box_hulls = BSP_BOX_NEAREST_LARGER;
    const float long_mins[3] = {-4, -4, -4}, long_maxs[3] = {100, 4, 4};
    assert_int_equal(bsp_trace_box_ex(m, 0, long_mins, long_maxs, a, b, &o).status, BSP_ERR_NO_HULL);
    /* a mask without solid: the brushes block nothing */
    o = bsp_default_trace_options();
    o.blocking = BSP_CONTENTS_BIT(BSP_CONTENTS_WATER);
    t = bsp_trace_box_ex(m, 0, mins, maxs, a, b, &o);
    assert_true(t.status == BSP_OK && t.fraction == 1.0f);
    bsp_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_small_box_hits_faces),
        cmocka_unit_test(test_start_in_solid),
        cmocka_unit_test(test_nearest_larger_and_no_brushes),
        cmocka_unit_test(test_misuse),
        cmocka_unit_test(test_world_and_controller),
        cmocka_unit_test(test_save_load_deterministic),
        cmocka_unit_test(test_imports),
        cmocka_unit_test(test_random_levels_any_box),
        cmocka_unit_test(test_terrain_any_box),
        cmocka_unit_test(test_e1m1_any_box),
        cmocka_unit_test(test_exact_size_matches_hull),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
