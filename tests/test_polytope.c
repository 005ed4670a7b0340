/* A brush's faces from its polytope (src/compile/polytope.c): exact on
 * boxes, the same faces as clipping each face by every other side
 * (bsp_brush_clip_faces) on seeded random brushes, the fallback where the
 * planes are degenerate, and balls of 256 and 10,000 sides checked vertex
 * by vertex against their planes, with Euler's formula. */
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
#include "brush.h"
#include "levelgen.h"
#include "mathlib.h"
#include "mem.h"
#include "polytope.h"
#include "testutil.h"

static void bsp_tp_free_faces(bsp_winding **faces, int n)
{
    for (int i = 0; i < n; i++)
        bsp_winding_free(faces[i]);
}

static void test_polytope_box(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    const bsp_dplane pl[6] = {{{1, 0, 0}, 64},  {{-1, 0, 0}, 16}, {{0, 1, 0}, 32},
                              {{0, -1, 0}, 0},  {{0, 0, 1}, 8},   {{0, 0, -1}, 8}};
    const double lo[3] = {-16, 0, -8}, hi[3] = {64, 32, 8};
    bsp_winding *faces[6];
    double width;
    assert_int_equal(bsp_polytope_faces(pl, 6, BSP_FACE_EPSILON, faces, &width), BSP_OK);
    assert_true(width == 16.0); /* the least depth: z from -8 to 8 */
    for (int i = 0; i < 6; i++) {
        assert_non_null(faces[i]);
        assert_int_equal(faces[i]->num_points, 4);
        int axis = i / 2;
        for (int j = 0; j < 4; j++) {
            for (int k = 0; k < 3; k++)
                assert_true(faces[i]->points[j][k] == lo[k] || faces[i]->points[j][k] == hi[k]);
            assert_true(faces[i]->points[j][axis] == (i % 2 ? lo[axis] : hi[axis]));
        }
        /* counter-clockwise seen from the front: the area vector along the normal */
        double a[3];
        bsp_winding_area_vector(faces[i], a);
        assert_true(bsp_dot3(a, pl[i].normal) > 0);
        assert_true(fabs(0.5 * bsp_dot3(a, pl[i].normal) - (hi[(axis + 1) % 3] - lo[(axis + 1) % 3]) *
                                                            (hi[(axis + 2) % 3] - lo[(axis + 2) % 3])) == 0);
    }
    bsp_tp_free_faces(faces, 6);

    /* No planes, a half-space, an empty intersection: nothing, or faces
     * that reach the cube (an unbounded brush). */
    assert_int_equal(bsp_polytope_faces(pl, 0, BSP_FACE_EPSILON, faces, &width), BSP_OK);
    assert_int_equal(bsp_polytope_faces(pl, 1, BSP_FACE_EPSILON, faces, &width), BSP_OK);
    assert_non_null(faces[0]);
    assert_int_equal(faces[0]->num_points, 4);
    assert_true(fabs(faces[0]->points[0][1]) == BSP_BASE_WINDING_SIZE);
    bsp_tp_free_faces(faces, 1);
    const bsp_dplane apart[2] = {{{1, 0, 0}, -20}, {{-1, 0, 0}, 10}}; /* x <= -20, x >= -10 */
    assert_int_equal(bsp_polytope_faces(apart, 2, BSP_FACE_EPSILON, faces, &width), BSP_OK);
    assert_null(faces[0]);
    assert_null(faces[1]);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

/* A random brush of 4..40 planes around a centre: tangent to a sphere of
 * radius 8..256 stretched along the axes, some axial, some far away
 * (redundant), some through a vertex of an axial box (more than three
 * planes at a corner). */
static int bsp_tp_random_planes(bsp_test_rng *r, bsp_dplane *pl, int max, int *through_corner)
{
    *through_corner = 0;
    int n = bsp_test_rng_int(r, 4, max);
    double c[3], s[3];
    for (int k = 0; k < 3; k++) {
        c[k] = bsp_test_rng_uniform(r, -2048, 2048);
        s[k] = bsp_test_rng_uniform(r, 8, 256);
    }
    int box = bsp_test_rng_int(r, 0, 1);
    for (int i = 0; i < n; i++) {
        double *nv = pl[i].normal;
        if (box && i < 6) {
            nv[0] = nv[1] = nv[2] = 0;
            nv[i / 2] = i % 2 ? -1 : 1;
        } else {
            double l2;
            do {
                for (int k = 0; k < 3; k++)
                    nv[k] = bsp_test_rng_uniform(r, -1, 1);
                l2 = bsp_dot3(nv, nv);
            } while (l2 > 1 || l2 < 1e-4);
            bsp_normalize3(nv);
        }
        /* support of the stretched sphere along nv */
        double h = sqrt(nv[0] * nv[0] * s[0] * s[0] + nv[1] * nv[1] * s[1] * s[1] + nv[2] * nv[2] * s[2] * s[2]);
        double u = bsp_test_rng_uniform(r, 0, 1);
        if (box && i < 6)
            h = s[i / 2];
        else if (box && u < 0.3) {
            /* through a corner of the box */
            double corner[3];
            for (int k = 0; k < 3; k++)
                corner[k] = (nv[k] > 0 ? 1 : -1) * s[k] * (bsp_test_rng_int(r, 0, 1) ? 1 : -1);
            h = bsp_dot3(nv, corner);
            if (h <= 0)
                h = s[0];
            else
                *through_corner = 1;
        } else if (u < 0.1)
            h *= 10; /* redundant */
        pl[i].dist = bsp_dot3(nv, c) + h;
    }
    return n;
}

/* The farthest any point of a is from the nearest point of b (max norm). */
static double bsp_tp_apart(const bsp_winding *a, const bsp_winding *b)
{
    double worst = 0;
    for (int i = 0; i < a->num_points; i++) {
        double best = HUGE_VAL;
        for (int j = 0; j < b->num_points; j++) {
            double d = 0;
            for (int k = 0; k < 3; k++)
                d = fmax(d, fabs(a->points[i][k] - b->points[j][k]));
            best = fmin(best, d);
        }
        worst = fmax(worst, best);
    }
    return worst;
}

static void test_polytope_matches_clipping(void **state)
{
    (void)state;
    enum { BRUSHES = 3000, MAX_PLANES = 40 };
    int degenerate = 0, compared = 0, opened = 0, sides = 0;
    double worst[2] = {0, 0};
    for (uint64_t seed = 1; seed <= BRUSHES; seed++) {
        bsp_test_rng r;
        bsp_test_rng_seed(&r, seed);
        bsp_dplane raw[MAX_PLANES];
        int corner;
        int n = bsp_tp_random_planes(&r, raw, MAX_PLANES, &corner);
        /* Where four planes meet within the thick plane, the two place the
         * corner differently within it (a point kept on a plane it is
         * within BSP_FACE_EPSILON of): measured up to 2.5e-6 apart. */
        double tol = corner ? 10 * BSP_FACE_EPSILON : 1e-6;
        bsp_plane_pool pool;
        bsp_plane_pool_init(&pool);
        bsp_brush *b = bsp_brush_alloc(n);
        assert_non_null(b);
        for (int i = 0; i < n; i++) {
            int32_t p = bsp_plane_pool_find(&pool, raw[i].normal, raw[i].dist);
            assert_true(p >= 0);
            int dup = 0;
            for (int j = 0; j < b->num_sides; j++)
                dup |= b->sides[j].plane == p;
            if (!dup)
                b->sides[b->num_sides++].plane = p;
        }
        bsp_dplane planes[MAX_PLANES];
        bsp_winding *faces[MAX_PLANES];
        for (int i = 0; i < b->num_sides; i++)
            planes[i] = pool.planes[b->sides[i].plane];
        double width;
        int st = bsp_polytope_faces(planes, b->num_sides, BSP_FACE_EPSILON, faces, &width);
        if (st == BSP_POLYTOPE_DEGENERATE) {
            degenerate++;
        } else {
            assert_int_equal(st, BSP_OK);
            assert_int_equal(bsp_brush_clip_faces(b, &pool), BSP_OK);
            /* An open brush: clipping ends its faces at each plane's base
             * square, the polytope at its cube; both pass the limit. */
            int open[2] = {0, 0};
            for (int i = 0; i < b->num_sides; i++)
                for (int m = 0; m < 2; m++) {
                    const bsp_winding *w = m ? faces[i] : b->sides[i].winding;
                    for (int j = 0; w && j < w->num_points; j++)
                        for (int k = 0; k < 3; k++)
                            open[m] |= fabs(w->points[j][k]) > BSP_WORLD_LIMIT;
                }
            if (open[0] != open[1])
                fail_msg("seed %llu: open %d when clipped, %d from the polytope", (unsigned long long)seed, open[0],
                         open[1]);
            if (open[0]) {
                opened++;
                bsp_tp_free_faces(faces, b->num_sides);
                bsp_brush_free(b);
                bsp_plane_pool_free(&pool);
                continue;
            }
            compared++;
            double deepest = HUGE_VAL;
            for (int i = 0; i < b->num_sides; i++) {
                const bsp_winding *w = b->sides[i].winding;
                double apart = w && faces[i] ? fmax(bsp_tp_apart(w, faces[i]), bsp_tp_apart(faces[i], w)) : 0;
                worst[corner] = fmax(worst[corner], apart);
                if (!w != !faces[i] || (w && w->num_points != faces[i]->num_points) || apart > tol)
                {
                    for (int m = 0; m < 2; m++) {
                        const bsp_winding *x = m ? faces[i] : w;
                        for (int j = 0; x && j < x->num_points; j++)
                            printf("  %s (%.17g %.17g %.17g)\n", m ? "polytope" : "clipped", x->points[j][0], x->points[j][1], x->points[j][2]);
                    }
                    fail_msg("seed %llu: side %d of %d: clipped %d points, polytope %d", (unsigned long long)seed, i,
                             b->num_sides, w ? w->num_points : -1, faces[i] ? faces[i]->num_points : -1);
                }
                if (!w)
                    continue;
                sides++;
                double dmin, dmax;
                bsp_brush_plane_range(b, &planes[i], &dmin, &dmax);
                deepest = fmin(deepest, -dmin);
            }
            if (fabs(width - deepest) > 1e-6 && !(isinf(width) && isinf(deepest)))
                fail_msg("seed %llu: width %.17g, clipped faces' %.17g", (unsigned long long)seed, width, deepest);
            bsp_tp_free_faces(faces, b->num_sides);
        }
        bsp_brush_free(b);
        bsp_plane_pool_free(&pool);
    }
    /* Random planes through box corners meet four at a vertex, which the
     * polytope holds; only planes within BSP_FACE_EPSILON of a whole face
     * fall back. */
    printf("%d closed brushes compared (%d faces), %d open, %d degenerate; corners at most %.3g apart, %.3g "
           "where planes meet four at a corner\n",
           compared, sides, opened, degenerate, worst[0], worst[1]);
    assert_true(degenerate * 100 < BRUSHES);
}

/* A box 0.4 x 0.4 x 32 and a seventh plane through its top edge at x = 0,
 * its normal tilted by 2e-5 (outside the pool's normal tolerance, within
 * the thick plane over the whole top). Clipping gives that plane a face lying
 * on the top; the polytope cannot hold two faces in one place, says so in
 * the order given here, and bsp_brush_make_faces then clips, to the same
 * bits. In another order the polytope may leave the plane without a
 * face; in every order bsp_brush_from_planes ends with the box: a face
 * within the thick plane of an earlier plane takes that plane and the
 * repeated side goes (bsp_plane_pool_find_face). */
static void test_polytope_degenerate_falls_back(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_plane_pool pool;
    bsp_plane_pool_init(&pool);
    /* The tilt is 2e-5 (a normal within BSP_NORMAL_SNAP of an axis would
     * be made the axis); the distance is snapped to 32 (BSP_DIST_SNAP), so
     * the plane runs from 32 down to 32 - 8e-6 over the top. */
    bsp_dplane pl[7] = {{{1, 0, 0}, 0.4}, {{-1, 0, 0}, 0}, {{0, 1, 0}, 0.4}, {{0, -1, 0}, 0},
                        {{0, 0, 1}, 32},  {{0, 0, -1}, 0}, {{2e-5, 0, 1}, 32}};
    bsp_normalize3(pl[6].normal);
    bsp_brush *b = bsp_brush_alloc(7);
    assert_non_null(b);
    for (int i = 0; i < 7; i++) {
        b->sides[i].plane = bsp_plane_pool_find(&pool, pl[i].normal, pl[i].dist);
        assert_true(b->sides[i].plane >= 0);
        pl[i] = pool.planes[b->sides[i].plane];
    }
    b->num_sides = 7;
    assert_true(b->sides[6].plane != b->sides[4].plane);
    assert_true(pl[6].dist == 32.0);
    bsp_winding *faces[7];
    double width;
    assert_int_equal(bsp_polytope_faces(pl, 7, BSP_FACE_EPSILON, faces, &width), BSP_POLYTOPE_DEGENERATE);
    for (int i = 0; i < 7; i++)
        assert_null(faces[i]);
    bsp_brush *c = bsp_brush_copy(b);
    assert_non_null(c);
    assert_int_equal(bsp_brush_clip_faces(c, &pool), BSP_OK);
    int defect;
    assert_int_equal(bsp_brush_make_faces(b, &pool, &defect), BSP_OK);
    assert_int_equal(defect, BSP_BRUSH_OK);
    assert_int_equal(b->num_sides, 7);
    for (int i = 0; i < 7; i++) {
        assert_non_null(c->sides[i].winding);
        assert_int_equal(b->sides[i].winding->num_points, c->sides[i].winding->num_points);
        assert_memory_equal(b->sides[i].winding->points, c->sides[i].winding->points,
                            (size_t)c->sides[i].winding->num_points * sizeof(double[3]));
    }
    bsp_brush_free(b);
    bsp_brush_free(c);
    bsp_plane_pool_free(&pool);

    /* Every rotation of the list: the box. */
    bsp_dplane q[7];
    for (int rot = 0; rot < 7; rot++) {
        for (int i = 0; i < 7; i++)
            q[i] = pl[(i + rot) % 7];
        bsp_plane_pool_init(&pool);
        assert_int_equal(bsp_brush_from_planes(q, 7, BSP_CONTENTS_SOLID, &pool, &b, &defect), BSP_OK);
        assert_non_null(b);
        assert_int_equal(b->num_sides, 6);
        /* the top is the earlier pooled of the two planes */
        int32_t top = bsp_plane_pool_find(&pool, pl[4].normal, pl[4].dist);
        int32_t tilted = bsp_plane_pool_find(&pool, pl[6].normal, pl[6].dist);
        int tops = 0;
        for (int i = 0; i < 6; i++)
            tops += b->sides[i].plane == (top < tilted ? top : tilted);
        assert_int_equal(tops, 1);
        assert_true(fabs(bsp_brush_volume(b) - 0.4 * 0.4 * 32) < 1e-5);
        bsp_brush_free(b);
        bsp_plane_pool_free(&pool);
    }
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

static int bsp_tp_point_cmp(const void *a, const void *b)
{
    const double *p = a, *q = b;
    for (int k = 0; k < 3; k++)
        if (p[k] != q[k])
            return p[k] < q[k] ? -1 : 1;
    return 0;
}

/* n planes tangent to a ball of radius 1024 through bsp_polytope_faces:
 * every plane a face; every face on its plane, counter-clockwise; the
 * vertices shared exactly, each on three faces, 2n - 4 of them (a simple
 * polytope: V = 2F - 4), and V - E + F = 2; no vertex in front of any
 * plane (all n against all vertices); the width the ball's diameter. */
static void bsp_tp_check_ball(int n, uint64_t seed)
{
    const double c[3] = {100, -200, 300}, radius = 1024;
    double (*raw)[4] = malloc((size_t)n * sizeof *raw);
    bsp_dplane *pl = malloc((size_t)n * sizeof *pl);
    bsp_winding **faces = malloc((size_t)n * sizeof *faces);
    assert_non_null(raw);
    assert_non_null(pl);
    assert_non_null(faces);
    bsp_levelgen_sphere_planes(seed, n, c, radius, raw);
    for (int i = 0; i < n; i++) {
        memcpy(pl[i].normal, raw[i], sizeof pl[i].normal);
        pl[i].dist = raw[i][3];
    }
    double width;
    assert_int_equal(bsp_polytope_faces(pl, n, BSP_FACE_EPSILON, faces, &width), BSP_OK);
    size_t corners = 0;
    for (int i = 0; i < n; i++) {
        assert_non_null(faces[i]);
        assert_true(faces[i]->num_points >= 3);
        corners += (size_t)faces[i]->num_points;
        double a[3];
        bsp_winding_area_vector(faces[i], a);
        assert_true(bsp_dot3(a, pl[i].normal) > 0);
        for (int j = 0; j < faces[i]->num_points; j++)
            assert_true(fabs(bsp_dot3(faces[i]->points[j], pl[i].normal) - pl[i].dist) <= BSP_FACE_EPSILON);
    }
    double(*pts)[3] = malloc(corners * sizeof *pts);
    assert_non_null(pts);
    size_t k = 0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < faces[i]->num_points; j++)
            memcpy(pts[k++], faces[i]->points[j], sizeof pts[0]);
    qsort(pts, corners, sizeof pts[0], bsp_tp_point_cmp);
    size_t vertices = 0;
    for (size_t i = 0; i < corners;) {
        size_t j = i;
        while (j < corners && bsp_tp_point_cmp(pts[i], pts[j]) == 0)
            j++;
        assert_int_equal(j - i, 3); /* the same coordinates in each of its three faces */
        memcpy(pts[vertices++], pts[i], sizeof pts[0]);
        i = j;
    }
    assert_int_equal(corners % 2, 0);
    assert_int_equal(vertices, 2 * (size_t)n - 4);
    assert_int_equal((long)vertices - (long)(corners / 2) + n, 2);
    for (size_t v = 0; v < vertices; v++)
        for (int i = 0; i < n; i++)
            assert_true(bsp_dot3(pts[v], pl[i].normal) - pl[i].dist <= BSP_FACE_EPSILON);
    assert_true(width >= 2 * radius - 1e-9 && width < 2.1 * radius);
    bsp_tp_free_faces(faces, n);
    free(pts);
    free(raw);
    free(pl);
    free(faces);
}

static void test_polytope_ball_256(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_tp_check_ball(BSP_MAX_BRUSH_SIDES, 256);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

static void test_polytope_ball_10000(void **state)
{
    (void)state;
    bsp_tp_check_ball(10000, 1);
}

/* The parser's cap follows the depth limit (bsphull_compile.h): a ball of
 * 96 sides compiles with the default hulls, its box hulls 213 deep (the
 * sides, the axial planes and the edge bevels of the expanded brush); one
 * of 128 sides makes the player hull 266 deep: BSP_ERR_DEPTH. A brush of
 * BSP_MAX_BRUSH_SIDES sides compiles in the point hull alone. */
static void test_polytope_ball_compiles_to_depth(void **state)
{
    (void)state;
    const double c[3] = {0, 0, 0};
    static const struct {
        int sides, hulls, status;
        uint32_t depth;
    } cases[] = {{96, 3, BSP_OK, 213}, {128, 3, BSP_ERR_DEPTH, 0}, {BSP_MAX_BRUSH_SIDES, 1, BSP_OK, BSP_MAX_BRUSH_SIDES}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        size_t len;
        char *text = bsp_levelgen_sphere_map(77, cases[i].sides, c, 256, &len);
        assert_non_null(text);
        bsp_compile_options o = bsp_default_compile_options();
        o.num_hulls = cases[i].hulls;
        bsp_error err;
        bsp_model *m = bsp_compile_map(text, len, &o, &err);
        free(text);
        if (cases[i].status != BSP_OK) {
            assert_null(m);
            assert_int_equal(err.status, cases[i].status);
            continue;
        }
        assert_non_null(m);
        bsp_model_info info = bsp_model_get_info(m);
        assert_int_equal(info.dropped_brushes, 0);
        assert_int_equal(bsp_model_hull(m, 0, 0)->depth, (uint32_t)cases[i].sides);
        assert_int_equal(bsp_model_hull(m, 0, cases[i].hulls - 1)->depth, cases[i].depth);
        bsp_model_free(m);
    }
}

/* Every allocation of a 64-side ball failing in turn: BSP_ERR_NOMEM,
 * every face NULL, nothing left allocated; then the faces. */
static void test_polytope_allocation_failures(void **state)
{
    (void)state;
    enum { N = 64 };
    const double c[3] = {0, 0, 0};
    double raw[N][4];
    bsp_dplane pl[N];
    bsp_levelgen_sphere_planes(5, N, c, 64, raw);
    for (int i = 0; i < N; i++) {
        memcpy(pl[i].normal, raw[i], sizeof pl[i].normal);
        pl[i].dist = raw[i][3];
    }
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_winding *faces[N];
    long failures = 0;
    for (long k = 0;; k++) {
        bsp_test_counter_reset();
        bsp_test_counter_fail_after(k);
        double width;
        int st = bsp_polytope_faces(pl, N, BSP_FACE_EPSILON, faces, &width);
        bsp_test_counter_fail_after(-1);
        if (st == BSP_OK) {
            for (int i = 0; i < N; i++)
                assert_non_null(faces[i]);
            bsp_tp_free_faces(faces, N);
            assert_int_equal(bsp_test_counter_live_bytes(), 0);
            break;
        }
        assert_int_equal(st, BSP_ERR_NOMEM);
        for (int i = 0; i < N; i++)
            assert_null(faces[i]);
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
        failures++;
    }
    assert_true(failures > N); /* one winding per face at least */
    bsp_set_allocator(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_polytope_box),
        cmocka_unit_test(test_polytope_matches_clipping),
        cmocka_unit_test(test_polytope_degenerate_falls_back),
        cmocka_unit_test(test_polytope_ball_256),
        cmocka_unit_test(test_polytope_ball_10000),
        cmocka_unit_test(test_polytope_ball_compiles_to_depth),
        cmocka_unit_test(test_polytope_allocation_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
