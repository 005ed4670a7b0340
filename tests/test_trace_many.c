/* bsp_trace_line_many and bsp_trace_box_many (src/runtime/trace.c): every
 * result is the single bsp_trace_line's (bsp_trace_box's), bit for bit,
 * statuses included. The reference is the
 * single call on the same model; the single call is checked against brute
 * force in test_trace.c. Segments: short and long, in open space, ending on
 * node planes (exactly and a float step off, axial and not), degenerate,
 * outside the level, and bad elements mixed in (single-leaf hulls: in
 * test_trace.c). Seeded; a failure prints
 * the level, seed, hull and element. */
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
#include "model.h"
#include "testutil.h"

/* p moved onto the plane of a random node of h, or a float step off it. */
static void many_onto_plane(const bsp_model *m, const bsp_hull *h, bsp_test_rng *r, float p[3])
{
    if (h->root < 0)
        return;
    int32_t n = h->root + bsp_test_rng_int(r, 0, (int)h->depth * 8);
    if ((uint32_t)n >= m->num_nodes)
        n = h->root;
    const bsp_qnode *q = &m->qnodes[n];
    bsp_test_onto_plane(q->normal, q->dist, r, p);
}

enum { MANY_N = 6000 };

/* Segment i of kind i % 8: short, long, short ending on a plane, both ends
 * on one plane, zero length, outside the level, integer coordinates, and
 * now and then a bad element. */
static void many_segment(const bsp_model *m, const bsp_hull *h, bsp_test_rng *r, int i, float a[3],
                         float b[3])
{
    float mins[3], maxs[3];
    bsp_model_submodel_bounds(m, 0, mins, maxs);
    for (int k = 0; k < 3; k++)
        a[k] = (float)bsp_test_rng_uniform(r, mins[k] - 32, maxs[k] + 32);
    double len = bsp_test_rng_uniform(r, 0.25, 40);
    for (int k = 0; k < 3; k++)
        b[k] = a[k] + (float)(len * bsp_test_rng_uniform(r, -1, 1));
    switch (i % 8) {
    case 1:
        for (int k = 0; k < 3; k++)
            b[k] = (float)bsp_test_rng_uniform(r, mins[k] - 32, maxs[k] + 32);
        break;
    case 2:
        many_onto_plane(m, h, r, b);
        break;
    case 3:
        many_onto_plane(m, h, r, a);
        memcpy(b, a, 3 * sizeof *b);
        b[bsp_test_rng_int(r, 0, 2)] += (float)len;
        many_onto_plane(m, h, r, b);
        break;
    case 4:
        memcpy(b, a, 3 * sizeof *b);
        break;
    case 5:
        for (int k = 0; k < 3; k++) {
            a[k] += maxs[k] - mins[k] + 100;
            b[k] += maxs[k] - mins[k] + 100;
        }
        break;
    case 6:
        for (int k = 0; k < 3; k++) {
            a[k] = floorf(a[k]);
            b[k] = floorf(b[k]);
        }
        break;
    default:
        break;
    }
    if (bsp_test_rng_int(r, 0, 199) == 0) {
        static const float bad[4] = {NAN, INFINITY, 2.0f * BSP_MAX_COORD, -INFINITY};
        float *p = bsp_test_rng_int(r, 0, 1) ? a : b;
        p[bsp_test_rng_int(r, 0, 2)] = bad[bsp_test_rng_int(r, 0, 3)];
    }
}

/* Compares the batch with single calls on every hull of m. */
static void many_check_level(const bsp_model *m, const char *name, uint64_t seed)
{
    static float a[3 * MANY_N], b[3 * MANY_N];
    static bsp_trace out[MANY_N];
    for (uint32_t k = 0; k < m->num_hulls; k++) {
        const bsp_hull *h = bsp_model_hull(m, 0, (int)k);
        bsp_test_rng r;
        bsp_test_rng_seed(&r, seed * 131 + k);
        for (int i = 0; i < MANY_N; i++)
            many_segment(m, h, &r, i, a + 3 * i, b + 3 * i);
        /* the whole set, and pieces of it that leave lanes idle */
        static const size_t counts[] = {MANY_N, 1, 3, 7, 9, 17};
        int hits = 0, solid = 0, bad = 0;
        for (size_t c = 0; c < sizeof counts / sizeof counts[0]; c++) {
            size_t n = counts[c], first = c ? (size_t)bsp_test_rng_int(&r, 0, MANY_N - 20) : 0;
            bsp_trace_line_many(m, h, a + 3 * first, b + 3 * first, n, out);
            for (size_t i = 0; i < n; i++) {
                const float *s = a + 3 * (first + i), *e = b + 3 * (first + i);
                bsp_trace want = bsp_trace_line(m, h, s, e);
                if (memcmp(&want, &out[i], sizeof want) != 0) {
                    fprintf(stderr,
                            "%s seed %llu hull %u: element %zu (%.9g %.9g %.9g)->(%.9g %.9g %.9g): "
                            "status %d fraction %.9g, single call status %d fraction %.9g\n",
                            name, (unsigned long long)seed, k, first + i, s[0], s[1], s[2], e[0], e[1], e[2],
                            out[i].status, out[i].fraction, want.status, want.fraction);
                    fail();
                }
                if (c == 0) {
                    hits += want.status == BSP_OK && want.fraction < 1.0f && !want.all_solid;
                    solid += want.all_solid;
                    bad += want.status != BSP_OK;
                }
            }
        }
        /* the set reaches every kind of answer */
        assert_true(hits > MANY_N / 20 && solid > MANY_N / 100 && bad > 0);
    }
}

static void test_many_e1m1(void **state)
{
    (void)state;
    bsp_model *m = bsp_test_compile_file("data/e1m1.map");
    assert_non_null(m);
    many_check_level(m, "e1m1", 1);
    bsp_model_free(m);
}

static void test_many_generated(void **state)
{
    (void)state;
    for (uint64_t seed = 1; seed <= 3; seed++) {
        bsp_model *m = bsp_test_compile_levelgen(seed, 200);
        assert_non_null(m);
        many_check_level(m, "levelgen", seed);
        bsp_model_free(m);
    }
}

/* Box sweeps: the player box (its hull's own), a box matching a hull only
 * within the tolerance (offset), a box without a hull, bad boxes. */
static void test_many_boxes(void **state)
{
    (void)state;
    bsp_model *m = bsp_test_compile_file("data/e1m1.map");
    assert_non_null(m);
    const bsp_hull *player = bsp_model_hull(m, 0, 1);
    const float near_mins[3] = {player->mins[0] + 1e-4f, player->mins[1], player->mins[2]};
    const float big[3] = {-40, -40, -40}, big_max[3] = {40, 40, 40}, nan3[3] = {0, NAN, 0};
    const float *mins[] = {player->mins, near_mins, big, player->mins, player->maxs};
    const float *maxs[] = {player->maxs, player->maxs, big_max, nan3, player->mins};
    static float a[3 * MANY_N], b[3 * MANY_N];
    static bsp_trace out[MANY_N];
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 7);
    for (int i = 0; i < MANY_N; i++)
        many_segment(m, player, &r, i, a + 3 * i, b + 3 * i);
    for (int c = 0; c < 5; c++) {
        int n = c == 0 ? MANY_N : 300, ok = 0;
        bsp_trace_box_many(m, 0, mins[c], maxs[c], a, b, (size_t)n, out);
        for (int i = 0; i < n; i++) {
            bsp_trace want = bsp_trace_box(m, 0, mins[c], maxs[c], a + 3 * i, b + 3 * i);
            if (memcmp(&want, &out[i], sizeof want) != 0) {
                fprintf(stderr, "box %d: element %d: status %d fraction %.9g, single call %d %.9g\n", c, i,
                        out[i].status, out[i].fraction, want.status, want.fraction);
                fail();
            }
            ok += want.status == BSP_OK;
        }
        /* the good boxes sweep, the bad ones fail (the box without a hull
         * answers whatever the single call answers) */
        if (c < 2)
            assert_true(ok > n / 2);
        if (c > 2)
            assert_int_equal(ok, 0);
    }
    /* each check of the batch's hull lookup alone: a NaN mins, each axis
     * of mins above maxs, a negative submodel, a NULL maxs, and boxes
     * within the tolerance of the hull's on y or z only; each element as
     * the single call answers */
    const float ymin[3] = {player->mins[0], player->mins[1] + 1e-4f, player->mins[2]};
    const float zmin[3] = {player->mins[0], player->mins[1], player->mins[2] + 1e-4f};
    const float swap1[3] = {player->mins[0], player->maxs[1] + 1, player->mins[2]};
    const float swap2[3] = {player->mins[0], player->mins[1], player->maxs[2] + 1};
    const float *more_mins[] = {nan3, swap1, swap2, ymin, zmin, player->mins, player->mins};
    const float *more_maxs[] = {player->maxs, player->maxs, player->maxs, player->maxs, player->maxs, NULL,
                                player->maxs};
    const int more_sub[] = {0, 0, 0, 0, 0, 0, -1};
    for (int c = 0; c < 7; c++) {
        bsp_trace_box_many(m, more_sub[c], more_mins[c], more_maxs[c], a, b, 3, out);
        int ok = 0;
        for (int i = 0; i < 3; i++) {
            bsp_trace want = bsp_trace_box(m, more_sub[c], more_mins[c], more_maxs[c], a + 3 * i, b + 3 * i);
            assert_memory_equal(&want, &out[i], sizeof want);
            ok += want.status == BSP_OK;
        }
        assert_int_equal(ok, c == 3 || c == 4 ? 3 : 0);
    }
    bsp_trace_box_many(m, 0, player->mins, player->maxs, NULL, b, 1, out);
    assert_int_equal(out[0].status, BSP_ERR_ARGUMENT);
    bsp_trace_box_many(m, 1000, player->mins, player->maxs, a, b, 1, out);
    assert_int_equal(out[0].status, BSP_ERR_RANGE);
    bsp_trace_box_many(m, 0, player->mins, player->maxs, a, b, 1, NULL);
    bsp_model_free(m);
}

/* Misuse answers as the single call does, element by element. */
static void test_many_bad_arguments(void **state)
{
    (void)state;
    bsp_model *m = bsp_test_compile_file("data/room.map");
    assert_non_null(m);
    const bsp_hull *h = bsp_model_hull(m, 0, 0);
    const float a[6] = {0, 0, 64, 0, NAN, 0}, b[6] = {10, 0, 64, 0, 0, 0};
    bsp_trace out[2], copy_out[2];
    bsp_hull copy = *h;
    const bsp_model *models[] = {m, NULL, m, m, m};
    const bsp_hull *hulls[] = {NULL, h, &copy, h, h};
    const float *starts[] = {a, a, a, NULL, a}, *ends[] = {b, b, b, b, NULL};
    for (int c = 0; c < 5; c++) {
        bsp_trace_line_many(models[c], hulls[c], starts[c], ends[c], 2, out);
        for (int i = 0; i < 2; i++) {
            bsp_trace want = bsp_trace_line(models[c], hulls[c], starts[c] ? starts[c] + 3 * i : NULL,
                                            ends[c] ? ends[c] + 3 * i : NULL);
            assert_memory_equal(&want, &out[i], sizeof want);
            assert_true(out[i].status != BSP_OK);
        }
    }
    /* a good call for contrast: the first free, the second NaN */
    bsp_trace_line_many(m, h, a, b, 2, out);
    assert_int_equal(out[0].status, BSP_OK);
    assert_true(out[0].fraction == 1.0f);
    assert_int_equal(out[1].status, BSP_ERR_NONFINITE);
    /* nothing written for n 0, nothing done for out NULL */
    memset(copy_out, 0x5a, sizeof copy_out);
    memcpy(out, copy_out, sizeof out);
    bsp_trace_line_many(m, h, a, b, 0, out);
    assert_memory_equal(out, copy_out, sizeof out);
    bsp_trace_line_many(m, h, a, b, 2, NULL);
    bsp_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_many_e1m1),
        cmocka_unit_test(test_many_generated),
        cmocka_unit_test(test_many_boxes),
        cmocka_unit_test(test_many_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
