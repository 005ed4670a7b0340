/* The brush grid and the sorts (src/compile/grid.c): bsp_grid_near lists
 * exactly the brushes an all-pairs test finds, on seeded random boxes with
 * copies, brushes over many cells and a grid of nothing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brush.h"
#include "grid.h"
#include "testutil.h"

/* An axial box brush [lo, hi] of the given contents, planes from the pool. */
static bsp_brush *box_brush(bsp_plane_pool *pool, const double lo[3], const double hi[3], int contents)
{
    bsp_dplane planes[6];
    for (int k = 0; k < 3; k++) {
        memset(&planes[2 * k], 0, sizeof planes[0]);
        memset(&planes[2 * k + 1], 0, sizeof planes[0]);
        planes[2 * k].normal[k] = 1;
        planes[2 * k].dist = hi[k];
        planes[2 * k + 1].normal[k] = -1;
        planes[2 * k + 1].dist = -lo[k];
    }
    bsp_brush *b;
    int defect;
    assert_int_equal(bsp_brush_from_planes(planes, 6, contents, pool, &b, &defect), BSP_OK);
    assert_non_null(b);
    return b;
}

static int boxes_touch(const bsp_brush *a, const bsp_brush *b, double margin)
{
    for (int k = 0; k < 3; k++)
        if (a->mins[k] > b->maxs[k] + margin || b->mins[k] > a->maxs[k] + margin)
            return 0;
    return 1;
}

/* Whether brushes a and b have one plane set and one contents strength. */
static int brushes_equal(const bsp_brush *a, const bsp_brush *b)
{
    if (a->num_sides != b->num_sides || bsp_contents_strength(a->contents) != bsp_contents_strength(b->contents))
        return 0;
    for (int i = 0; i < a->num_sides; i++) {
        int found = 0;
        for (int j = 0; j < b->num_sides && !found; j++)
            found = a->sides[i].plane == b->sides[j].plane;
        if (!found)
            return 0;
    }
    return 1;
}

/* For every brush, the grid's list against all pairs: with merge_equal the
 * expected list leaves out i's equals and every brush equal to an earlier
 * one. */
static void check_near(bsp_brush **b, size_t n, double margin, int merge, uint64_t seed)
{
    bsp_brush_grid g;
    assert_int_equal(bsp_grid_build(&g, b, n, margin, merge), BSP_OK);
    size_t *near = malloc((n ? n : 1) * sizeof *near), *want = malloc((n ? n : 1) * sizeof *want);
    size_t *first = malloc((n ? n : 1) * sizeof *first);
    assert_true(near && want && first);
    for (size_t i = 0; i < n; i++) {
        first[i] = i;
        for (size_t o = 0; o < i; o++)
            if (brushes_equal(b[o], b[i])) {
                first[i] = first[o];
                break;
            }
        assert_int_equal(g.same[i], first[i]);
    }
    size_t tests = 0;
    for (size_t i = 0; i < n; i++) {
        size_t num = bsp_grid_near(&g, b, i, near, &tests), num_want = 0;
        for (size_t o = 0; o < n; o++) {
            if (o == i || (merge && (first[o] != o || o == first[i])))
                continue;
            if (boxes_touch(b[i], b[o], margin))
                want[num_want++] = o;
        }
        if (num != num_want || (num && memcmp(near, want, num * sizeof *near) != 0))
            fail_msg("seed %llu merge %d brush %zu: %zu near, %zu expected", (unsigned long long)seed, merge, i,
                     num, num_want);
    }
    assert_true(tests >= (n > 1 ? n : 0));
    free(near);
    free(want);
    free(first);
    bsp_grid_free(&g);
    assert_null(g.start);
}

static void test_grid_matches_all_pairs(void **state)
{
    (void)state;
    for (uint64_t seed = 1; seed <= 6; seed++) {
        bsp_test_rng rng;
        bsp_test_rng_seed(&rng, seed);
        bsp_plane_pool pool;
        bsp_plane_pool_init(&pool);
        enum { N = 300 };
        bsp_brush *b[N];
        size_t n = 0;
        for (; n < N; n++) {
            double lo[3], hi[3];
            int r = (int)bsp_test_rng_uniform(&rng, 0, 100);
            if (n > 0 && r < 15) {
                /* a copy of an earlier brush, maybe of other contents */
                size_t o = (size_t)bsp_test_rng_uniform(&rng, 0, (double)n);
                for (int k = 0; k < 3; k++) {
                    lo[k] = b[o]->mins[k];
                    hi[k] = b[o]->maxs[k];
                }
                b[n] = box_brush(&pool, lo, hi, r < 10 ? b[o]->contents : BSP_CONTENTS_WATER);
                continue;
            }
            /* mostly small boxes packed close, a few spanning the level */
            double size = r < 20 ? bsp_test_rng_uniform(&rng, 600, 1500) : bsp_test_rng_uniform(&rng, 4, 64);
            for (int k = 0; k < 3; k++) {
                lo[k] = 16 * (int)bsp_test_rng_uniform(&rng, -64, 64);
                hi[k] = lo[k] + size * bsp_test_rng_uniform(&rng, 0.5, 1.0);
            }
            b[n] = box_brush(&pool, lo, hi, r < 50 ? BSP_CONTENTS_SOLID : BSP_CONTENTS_SKY);
        }
        check_near(b, n, 0.0, 0, seed);
        check_near(b, n, 0.5, 1, seed);
        check_near(b, n, 40.0, 1, seed);
        for (size_t i = 0; i < n; i++)
            bsp_brush_free(b[i]);
        bsp_plane_pool_free(&pool);
    }
}

/* A grid of no brushes, and of one, builds and answers. */
static void test_grid_empty_and_single(void **state)
{
    (void)state;
    bsp_brush_grid g;
    assert_int_equal(bsp_grid_build(&g, NULL, 0, 0.1, 1), BSP_OK);
    assert_int_equal(g.dims[0] * g.dims[1] * g.dims[2], 1);
    assert_int_equal(g.num_big, 0);
    bsp_grid_free(&g);
    bsp_plane_pool pool;
    bsp_plane_pool_init(&pool);
    const double lo[3] = {-8, -8, -8}, hi[3] = {8, 8, 8};
    bsp_brush *b = box_brush(&pool, lo, hi, BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_grid_build(&g, &b, 1, 0.1, 0), BSP_OK);
    size_t near[1], tests = 0;
    assert_int_equal(bsp_grid_near(&g, &b, 0, near, &tests), 0);
    assert_int_equal(tests, 1);
    bsp_grid_free(&g);
    bsp_brush_free(b);
    bsp_plane_pool_free(&pool);
}

/* Every failed allocation of a build gives BSP_ERR_NOMEM and leaves
 * nothing allocated. */
static void test_grid_nomem(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_plane_pool pool;
    bsp_plane_pool_init(&pool);
    bsp_brush *b[40];
    for (int i = 0; i < 40; i++) {
        const double lo[3] = {i * 10.0, 0, 0}, hi[3] = {i * 10.0 + 12, 16, 16};
        b[i] = box_brush(&pool, lo, hi, BSP_CONTENTS_SOLID);
    }
    size_t before = bsp_test_counter_live_bytes();
    int ok = 0;
    for (long fail = 0; fail < 64 && !ok; fail++) {
        bsp_test_counter_fail_after(fail);
        bsp_brush_grid g;
        int st = bsp_grid_build(&g, b, 40, 0.1, 1);
        bsp_test_counter_fail_after(-1);
        if (st == BSP_OK) {
            ok = 1;
            /* same, stamp, sizes, the table, the hashes, start, big, items */
            assert_int_equal(fail, 8);
            assert_int_equal(g.num_big, 0);
            bsp_grid_free(&g);
        } else {
            assert_int_equal(st, BSP_ERR_NOMEM);
            assert_null(g.start);
            assert_null(g.same);
        }
        assert_int_equal(bsp_test_counter_live_bytes(), before);
    }
    assert_true(ok);
    for (int i = 0; i < 40; i++)
        bsp_brush_free(b[i]);
    bsp_plane_pool_free(&pool);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

/* The sorts against qsort on seeded arrays with many repeats. */
static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int cmp_size(const void *a, const void *b)
{
    size_t x = *(const size_t *)a, y = *(const size_t *)b;
    return (x > y) - (x < y);
}

static void test_sorts(void **state)
{
    (void)state;
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 77);
    static const size_t sizes[] = {0, 1, 2, 3, 17, 1000, 5001};
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++) {
        size_t n = sizes[s];
        double *d = malloc((n + 1) * sizeof *d), *dw = malloc((n + 1) * sizeof *dw);
        size_t *z = malloc((n + 1) * sizeof *z), *zw = malloc((n + 1) * sizeof *zw);
        assert_true(d && dw && z && zw);
        for (size_t i = 0; i < n; i++) {
            dw[i] = d[i] = (double)(int)bsp_test_rng_uniform(&rng, -50, 50) * 0.25;
            zw[i] = z[i] = (size_t)bsp_test_rng_uniform(&rng, 0, 200);
        }
        bsp_sort_doubles(d, n);
        bsp_sort_sizes(z, n);
        qsort(dw, n, sizeof *dw, cmp_double);
        qsort(zw, n, sizeof *zw, cmp_size);
        if (n) {
            assert_memory_equal(d, dw, n * sizeof *d);
            assert_memory_equal(z, zw, n * sizeof *z);
        }
        free(d);
        free(dw);
        free(z);
        free(zw);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grid_matches_all_pairs),
        cmocka_unit_test(test_grid_empty_and_single),
        cmocka_unit_test(test_grid_nomem),
        cmocka_unit_test(test_sorts),
    };
    return cmocka_run_group_tests_name("grid", tests, NULL, NULL);
}
