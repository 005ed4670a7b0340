/* Point contents (src/runtime/query.c). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"
#include "synthtree.h"
#include "testutil.h"

#define E BSP_CONTENTS_EMPTY
#define S BSP_CONTENTS_SOLID
#define W BSP_CONTENTS_WATER
#define SL BSP_CONTENTS_SLIME

static const bsp_dplane q_planes[] = {
    {{0, 0, 1}, 0},     /* 0: z >= 0 */
    {{0.6, 0.8, 0}, 0}, /* 1: oblique through the origin */
    {{1, 0, 0}, 8},     /* 2: x >= 8 */
    {{0, -1, 0}, 4},    /* 3: y <= -4, stored as y >= -4 with children swapped */
};

/* z >= 0 ? (0.6x + 0.8y >= 0 ? (x >= 8 ? SLIME : (y <= -4 ? WATER : EMPTY)) : WATER) : SOLID */
static const bsp_cnode q_nodes[] = {
    {0, {1, S}},
    {1, {2, W}},
    {2, {SL, 3}},
    {3, {W, E}},
};

static bsp_model *q_model(void)
{
    bsp_build_hull h[2];
    memset(h, 0, sizeof h);
    h[0].nodes = q_nodes;
    h[0].num_nodes = 4;
    h[0].root = 0;
    h[1].root = E; /* a hull that is one leaf */
    h[1].mins[0] = -1;
    bsp_submodel sub = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 0};
    bsp_build_input in;
    memset(&in, 0, sizeof in);
    in.planes = q_planes;
    in.num_planes = 4;
    in.num_submodels = 1;
    in.num_hulls = 2;
    in.hulls = h;
    in.submodels = &sub;
    bsp_error err;
    bsp_model *m = bsp_model_build(&in, &err);
    assert_non_null(m);
    return m;
}

static int contents_at(const bsp_model *m, int hull, float x, float y, float z)
{
    const float p[3] = {x, y, z};
    return bsp_point_contents(m, bsp_model_hull(m, 0, hull), p);
}

static void test_contents_at_chosen_points(void **state)
{
    (void)state;
    bsp_model *m = q_model();
    assert_int_equal(contents_at(m, 0, 0, 0, -1), S);
    assert_int_equal(contents_at(m, 0, 1, -1, 1), W);  /* behind the oblique plane */
    assert_int_equal(contents_at(m, 0, 9, 0, 3), SL);
    assert_int_equal(contents_at(m, 0, 7, 0, 3), E);
    assert_int_equal(contents_at(m, 0, 7, -5, 3), W);  /* y <= -4, x small, still in front of the oblique */
    assert_int_equal(contents_at(m, 0, 7, -3.9f, 3), E);
    assert_int_equal(contents_at(m, 0, -1e30f, 1e30f, 1e30f), E);
    assert_int_equal(contents_at(m, 1, 0, 0, -1), E);
    assert_int_equal(contents_at(m, 1, 5, 5, 5), E);
    bsp_model_free(m);
}

static void test_points_on_planes_go_front(void **state)
{
    (void)state;
    bsp_model *m = q_model();
    /* z = 0 exactly: front (not SOLID); on the oblique plane too */
    assert_int_equal(contents_at(m, 0, 0, 0, 0), E);
    assert_int_equal(contents_at(m, 0, 0, 0, -0.0f), E);
    /* x = 8 exactly: front, SLIME */
    assert_int_equal(contents_at(m, 0, 8, 0, 1), SL);
    assert_int_equal(contents_at(m, 0, nextafterf(8, 0), 0, 1), E);
    /* y = -4 exactly lies on a flipped plane: stored as y >= -4, front is
     * now the old back side (EMPTY) */
    assert_int_equal(contents_at(m, 0, 7, -4, 1), E);
    assert_int_equal(contents_at(m, 0, 7, nextafterf(-4, -5), 1), W);
    /* just below z = 0 */
    assert_int_equal(contents_at(m, 0, 0, 0, -1e-30f), S);
    bsp_model_free(m);
}

static void test_nonfinite_points_are_solid(void **state)
{
    (void)state;
    bsp_model *m = q_model();
    const float bad[] = {NAN, INFINITY, -INFINITY};
    for (int i = 0; i < 3; i++) {
        for (int c = 0; c < 3; c++) {
            float p[3] = {7, 0, 3};
            p[c] = bad[i];
            for (int hull = 0; hull < 2; hull++)
                assert_int_equal(bsp_point_contents(m, bsp_model_hull(m, 0, hull), p), S);
        }
    }
    float pts[9] = {7, 0, 3, NAN, 0, 3, 9, 0, 3};
    int out[3];
    bsp_point_contents_many(m, bsp_model_hull(m, 0, 0), pts, 3, out);
    assert_int_equal(out[0], E);
    assert_int_equal(out[1], S);
    assert_int_equal(out[2], SL);
    bsp_model_free(m);
}

/* A random tree over random planes, built through bsp_model_build. */
static bsp_model *random_model(bsp_test_rng *rng, int count)
{
    bsp_dplane planes[64];
    for (int i = 0; i < 64; i++) {
        bsp_synth_random_normal(rng, bsp_test_rng_int(rng, 0, 2), planes[i].normal);
        planes[i].dist = bsp_test_rng_uniform(rng, -100, 100);
    }
    bsp_cnode *nodes = malloc((size_t)count * sizeof *nodes);
    int next = 1;
    for (int i = 0; i < count; i++) {
        nodes[i].plane = bsp_test_rng_int(rng, 0, 63);
        for (int c = 0; c < 2; c++)
            nodes[i].child[c] = (next < count && bsp_test_rng_int(rng, 0, 3)) ? next++ : -bsp_test_rng_int(rng, 1, 6);
    }
    bsp_error err;
    bsp_model *m = bsp_synth_tree_model(planes, 64, nodes, (size_t)count, 0, &err);
    free(nodes);
    assert_non_null(m);
    return m;
}

/* Contents by the definition: follow the planes in double precision. */
static int reference_contents(const bsp_model *m, const bsp_hull *h, const float p[3])
{
    int32_t n = h->root;
    while (n >= 0) {
        const bsp_node *node = &m->nodes[n];
        const bsp_plane *pl = &m->planes[node->plane];
        float d = pl->normal[0] * p[0] + pl->normal[1] * p[1] + pl->normal[2] * p[2] - pl->dist;
        n = node->child[d < 0];
    }
    return n;
}

static void test_many_equals_single(void **state)
{
    (void)state;
    const uint64_t seed = 77001;
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed);
    for (int iter = 0; iter < 20; iter++) {
        bsp_model *m = random_model(&rng, bsp_test_rng_int(&rng, 1, 3000));
        const bsp_hull *h = bsp_model_hull(m, 0, 0);
        size_t n = (size_t)bsp_test_rng_int(&rng, 0, 2000);
        float *pts = malloc((n ? n : 1) * 3 * sizeof *pts);
        int *out = malloc((n ? n : 1) * sizeof *out);
        for (size_t i = 0; i < 3 * n; i++) {
            int kind = bsp_test_rng_int(&rng, 0, 99);
            pts[i] = kind == 0 ? NAN : kind == 1 ? INFINITY : (float)bsp_test_rng_uniform(&rng, -150, 150);
            if (kind == 2) /* land on a plane now and then */
                pts[i] = (float)bsp_test_rng_int(&rng, -100, 100);
        }
        bsp_point_contents_many(m, h, pts, n, out);
        for (size_t i = 0; i < n; i++) {
            int single = bsp_point_contents(m, h, pts + 3 * i);
            const float *p = pts + 3 * i;
            int want = (isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2])) ? reference_contents(m, h, p) : S;
            if (out[i] != single || single != want)
                print_error("seed %llu iteration %d point %zu (%.9g %.9g %.9g): many %d single %d reference %d\n",
                            (unsigned long long)seed, iter, i, p[0], p[1], p[2], out[i], single, want);
            assert_int_equal(out[i], single);
            assert_int_equal(single, want);
        }
        free(pts);
        free(out);
        bsp_model_free(m);
    }
}

/* bsp_point_contents and the sweeps classify a point alike (the sweeps'
 * end-point guarantee rests on it): a zero-length trace at p is all_solid
 * exactly when p's contents block (solid or sky), with those contents.
 * Points are random, exactly on a stored axial plane (both zero signs
 * included), or one float step off one. */
static void test_contents_agree_with_trace(void **state)
{
    (void)state;
    const uint64_t seed = 77002;
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed);
    long blocked = 0, free_points = 0;
    for (int iter = 0; iter < 20; iter++) {
        bsp_model *m = random_model(&rng, bsp_test_rng_int(&rng, 1, 3000));
        const bsp_hull *h = bsp_model_hull(m, 0, 0);
        for (int i = 0; i < 2000; i++) {
            float p[3];
            for (int c = 0; c < 3; c++)
                p[c] = (float)bsp_test_rng_uniform(&rng, -150, 150);
            int kind = bsp_test_rng_int(&rng, 0, 3);
            if (kind > 0 && m->num_planes > 0) {
                uint32_t k = (uint32_t)bsp_test_rng_int(&rng, 0, (int)m->num_planes - 1);
                if (m->plane_types[k] < 3) {
                    float v = m->planes[k].dist;
                    if (kind == 2)
                        v = nextafterf(v, bsp_test_rng_int(&rng, 0, 1) ? INFINITY : -INFINITY);
                    p[m->plane_types[k]] = v;
                }
            }
            if (bsp_test_rng_int(&rng, 0, 49) == 0)
                p[bsp_test_rng_int(&rng, 0, 2)] = bsp_test_rng_int(&rng, 0, 1) ? -0.0f : 0.0f;
            int c = bsp_point_contents(m, h, p);
            bsp_trace tr = bsp_trace_line(m, h, p, p);
            int blocks = c == S || c == BSP_CONTENTS_SKY;
            if (tr.status != BSP_OK || tr.all_solid != blocks || (blocks && tr.contents != c))
                print_error("seed %llu iteration %d point %d (%.9g %.9g %.9g): contents %d, trace status %d "
                            "all_solid %d contents %d\n",
                            (unsigned long long)seed, iter, i, p[0], p[1], p[2], c, tr.status, tr.all_solid,
                            tr.contents);
            assert_int_equal(tr.status, BSP_OK);
            assert_int_equal(tr.all_solid, blocks);
            assert_int_equal(tr.start_solid, blocks);
            if (blocks)
                assert_int_equal(tr.contents, c);
            else
                assert_true(tr.fraction == 1.0f);
            blocked += blocks;
            free_points += !blocks;
        }
        bsp_model_free(m);
    }
    print_message("%ld blocked, %ld free points\n", blocked, free_points);
    assert_true(blocked > 5000 && free_points > 5000);
}

static void test_many_small_counts(void **state)
{
    (void)state;
    bsp_model *m = q_model();
    const bsp_hull *h = bsp_model_hull(m, 0, 0);
    bsp_point_contents_many(m, h, NULL, 0, NULL);
    float pts[3 * 20];
    int out[21];
    for (int n = 0; n <= 20; n++) {
        for (int i = 0; i < n; i++) {
            pts[3 * i] = (float)(i % 10);
            pts[3 * i + 1] = (float)(i % 3) - 5;
            pts[3 * i + 2] = (float)(i % 4) - 1;
        }
        out[n] = 12345;
        bsp_point_contents_many(m, h, pts, (size_t)n, out);
        assert_int_equal(out[n], 12345); /* nothing written past n */
        for (int i = 0; i < n; i++)
            assert_int_equal(out[i], bsp_point_contents(m, h, pts + 3 * i));
    }
    /* the leaf hull */
    bsp_point_contents_many(m, bsp_model_hull(m, 0, 1), pts, 20, out);
    for (int i = 0; i < 20; i++)
        assert_int_equal(out[i], E);
    /* non-finite points in every lane of the first fill are solid */
    for (int i = 0; i < 3 * 9; i++)
        pts[i] = i % 3 == 1 ? NAN : 0.0f;
    bsp_point_contents_many(m, h, pts, 9, out);
    for (int i = 0; i < 9; i++)
        assert_int_equal(out[i], S);
    bsp_model_free(m);
}

/* A submodel's hull has no entry grid: its walks start at the root, and
 * agree with the point at a time. door.map's door (submodel 1) is solid
 * at the middle of its bounds and empty outside them. */
static void test_submodel_hull_walks_from_the_root(void **state)
{
    (void)state;
    bsp_model *m = bsp_test_compile_file("data/door.map");
    assert_non_null(m);
    const bsp_hull *h = bsp_model_hull(m, 1, 0);
    assert_non_null(h);
    float mins[3], maxs[3];
    assert_int_equal(bsp_model_submodel_bounds(m, 1, mins, maxs), BSP_OK);
    float pts[9] = {0.5f * (mins[0] + maxs[0]), 0.5f * (mins[1] + maxs[1]), 0.5f * (mins[2] + maxs[2]),
                    maxs[0] + 8, maxs[1] + 8, maxs[2] + 8, mins[0] - 8, mins[1], mins[2]};
    int out[3];
    bsp_point_contents_many(m, h, pts, 3, out);
    assert_int_equal(out[0], S);
    assert_int_equal(out[1], E);
    assert_int_equal(out[2], E);
    for (int i = 0; i < 3; i++)
        assert_int_equal(bsp_point_contents(m, h, pts + 3 * i), out[i]);
    bsp_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_contents_at_chosen_points),
        cmocka_unit_test(test_points_on_planes_go_front),
        cmocka_unit_test(test_nonfinite_points_are_solid),
        cmocka_unit_test(test_many_equals_single),
        cmocka_unit_test(test_contents_agree_with_trace),
        cmocka_unit_test(test_many_small_counts),
        cmocka_unit_test(test_submodel_hull_walks_from_the_root),
    };
    return cmocka_run_group_tests_name("query", tests, NULL, NULL);
}
