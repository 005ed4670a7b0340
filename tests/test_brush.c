/* Planes, the plane pool, windings, brushes and the exact box expansion
 * (src/compile/brush.c). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "brush.h"
#include "mathlib.h"
#include "mem.h"
#include "testutil.h"

#define BSP_PI 3.14159265358979323846
#define BSP_SQRT2 1.41421356237309504880
#define BSP_SQRT1_2 0.70710678118654752440

static bsp_map_side bsp_mside(double x0, double y0, double z0, double x1, double y1, double z1,
                             double x2, double y2, double z2, const char *texture)
{
    bsp_map_side s;
    memset(&s, 0, sizeof s);
    double p[9] = {x0, y0, z0, x1, y1, z1, x2, y2, z2};
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            s.points[i][k] = p[3 * i + k];
    snprintf(s.texture, sizeof s.texture, "%s", texture);
    return s;
}

/* E1M1's first brush (x 448..512, y -384..-320, z 48..64), as written. */
static int bsp_e1m1_first_brush(bsp_map_side *s)
{
    s[0] = bsp_mside(448, -320, 64, 448, -384, 64, 448, -384, 0, "SLIPBOTSD");
    s[1] = bsp_mside(512, -320, 64, 448, -320, 64, 448, -320, 0, "SLIPBOTSD");
    s[2] = bsp_mside(512, -384, 64, 512, -320, 64, 512, -320, 0, "SLIPBOTSD");
    s[3] = bsp_mside(448, -384, 64, 512, -384, 64, 512, -384, 0, "SLIPBOTSD");
    s[4] = bsp_mside(448, -384, 64, 448, -320, 64, 512, -320, 64, "+0SLIPBOT");
    s[5] = bsp_mside(512, -320, 48, 448, -320, 48, 448, -384, 48, "SLIPBOTSD");
    return 6;
}

/* An axial box brush written as a level editor would (normals outward). */
static int bsp_box_sides(bsp_map_side *s, const double lo[3], const double hi[3], const char *tex)
{
    s[0] = bsp_mside(lo[0], 0, 0, lo[0], 1, 0, lo[0], 0, 1, tex);       /* -x */
    s[1] = bsp_mside(hi[0], 0, 0, hi[0], 0, 1, hi[0], 1, 0, tex);       /* +x */
    s[2] = bsp_mside(0, lo[1], 0, 0, lo[1], 1, 1, lo[1], 0, tex);       /* -y */
    s[3] = bsp_mside(0, hi[1], 0, 1, hi[1], 0, 0, hi[1], 1, tex);       /* +y */
    s[4] = bsp_mside(0, 0, lo[2], 1, 0, lo[2], 0, 1, lo[2], tex);       /* -z */
    s[5] = bsp_mside(0, 0, hi[2], 0, 1, hi[2], 1, 0, hi[2], tex);       /* +z */
    return 6;
}

/* ---- planes -------------------------------------------------------------------- */

static void test_plane_from_points_follows_qbsp(void **state)
{
    (void)state;
    bsp_map_side s[6];
    bsp_e1m1_first_brush(s);
    bsp_dplane p;
    /* normal = normalize((p0 - p1) x (p2 - p1)), dist = normal . p1 */
    assert_int_equal(bsp_plane_from_points(s[0].points[0], s[0].points[1], s[0].points[2], &p), 0);
    assert_true(p.normal[0] == -1.0 && p.normal[1] == 0.0 && p.normal[2] == 0.0);
    assert_true(p.dist == -448.0);
    assert_int_equal(bsp_plane_type(&p), BSP_PLANE_X);
    const double expect[6][4] = {{-1, 0, 0, -448}, {0, 1, 0, -320}, {1, 0, 0, 512},
                                 {0, -1, 0, 384},  {0, 0, 1, 64},   {0, 0, -1, -48}};
    for (int i = 0; i < 6; i++) {
        assert_int_equal(bsp_plane_from_points(s[i].points[0], s[i].points[1], s[i].points[2], &p), 0);
        for (int k = 0; k < 3; k++)
            assert_true(p.normal[k] == expect[i][k]);
        assert_true(p.dist == expect[i][3]);
    }
    /* Swapping two points flips the plane. */
    assert_int_equal(bsp_plane_from_points(s[0].points[1], s[0].points[0], s[0].points[2], &p), 0);
    assert_true(p.normal[0] == 1.0 && p.dist == 448.0);
}

static void test_plane_snapping(void **state)
{
    (void)state;
    bsp_dplane p;
    /* normal ~ (1e-6, 0, -1): within 1e-5 of -z, snapped exactly. */
    const double a[3] = {0, 1, 0}, b[3] = {0, 0, 0}, c[3] = {1, 0, 1e-6};
    assert_int_equal(bsp_plane_from_points(a, b, c, &p), 0);
    assert_true(p.normal[0] == 0.0 && p.normal[1] == 0.0 && p.normal[2] == -1.0);
    assert_true(p.dist == 0.0 && !signbit(p.dist));
    /* A tilt of 1e-4 is kept. */
    const double c2[3] = {1, 0, 1e-4};
    assert_int_equal(bsp_plane_from_points(a, b, c2, &p), 0);
    assert_true(p.normal[2] != -1.0);
    assert_int_equal(bsp_plane_type(&p), BSP_PLANE_ANY);
    assert_true(fabs(p.normal[0] - 1e-4) < 1e-8);
    /* A distance within 1e-4 of an integer is rounded, one 1e-3 away kept. */
    const double d0[3] = {0, 1, 10.00001}, d1[3] = {0, 0, 10.00001}, d2[3] = {1, 0, 10.00001};
    assert_int_equal(bsp_plane_from_points(d0, d1, d2, &p), 0);
    assert_true(p.normal[2] == -1.0 && p.dist == -10.0);
    const double e0[3] = {0, 1, 10.001}, e1[3] = {0, 0, 10.001}, e2[3] = {1, 0, 10.001};
    assert_int_equal(bsp_plane_from_points(e0, e1, e2, &p), 0);
    assert_true(fabs(p.dist + 10.001) < 1e-12);
    /* Collinear, coincident and non-finite points give no plane. */
    const double l0[3] = {0, 0, 0}, l1[3] = {1, 1, 1}, l2[3] = {3, 3, 3};
    assert_int_equal(bsp_plane_from_points(l0, l1, l2, &p), -1);
    assert_int_equal(bsp_plane_from_points(l0, l0, l1, &p), -1);
    const double nan3[3] = {NAN, 0, 0};
    assert_int_equal(bsp_plane_from_points(nan3, l1, l2, &p), -1);
}

static void test_plane_pool_shares_indices(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_plane_pool pool;
    bsp_plane_pool_init(&pool);
    const double px[3] = {1, 0, 0}, nx[3] = {-1, 0, 0};
    int32_t a = bsp_plane_pool_find(&pool, px, 64);
    assert_int_equal(a, 0);
    assert_int_equal(bsp_plane_pool_find(&pool, nx, -64), 1);
    /* Distances within the thick plane (1e-3) share the plane first added;
     * farther ones are a new plane, so parallel pool planes are always more
     * than BSP_ON_EPSILON apart. */
    assert_true(BSP_POOL_DIST_EPS == BSP_ON_EPSILON);
    assert_int_equal(bsp_plane_pool_find(&pool, px, 64.00005), 0);
    assert_int_equal(bsp_plane_pool_find(&pool, px, 64.0009), 0);
    assert_int_equal(bsp_plane_pool_find(&pool, nx, -63.9991), 1);
    assert_true(pool.planes[0].dist == 64.0 && pool.num_planes == 2);
    assert_int_equal(bsp_plane_pool_find(&pool, px, 64.0011), 2);    /* a new plane */
    assert_true(pool.planes[2].dist == 64.0011);
    assert_int_equal(bsp_plane_pool_find(&pool, nx, 128), 5);        /* x = -128 */
    assert_true(pool.planes[4].normal[0] == 1.0 && pool.planes[4].dist == -128.0);
    assert_true(pool.planes[5].normal[0] == -1.0 && pool.planes[5].dist == 128.0);

    /* Normals within 1e-6 share, 1e-5 apart do not. */
    double n[3] = {0.6, 0.8, 0};
    int32_t s = bsp_plane_pool_find(&pool, n, 10);
    assert_int_equal(s, 6);
    assert_true(pool.planes[6].normal[1] == 0.8); /* largest component positive */
    double m[3] = {0.6 + 5e-7, 0.8, 0};
    bsp_normalize3(m);
    assert_int_equal(bsp_plane_pool_find(&pool, m, 10), 6);
    double neg[3] = {-m[0], -m[1], -m[2]};
    assert_int_equal(bsp_plane_pool_find(&pool, neg, -10), 7);
    double far[3] = {0.6 + 2e-5, 0.8, 0};
    bsp_normalize3(far);
    assert_int_equal(bsp_plane_pool_find(&pool, far, 10), 8);

    /* 45 degrees: a perturbation flips which component is largest, the
     * planes still match (in either orientation). */
    double d1[3] = {BSP_SQRT1_2 + 1e-8, -(BSP_SQRT1_2 - 1e-8), 0};
    double d2[3] = {BSP_SQRT1_2 - 1e-8, -(BSP_SQRT1_2 + 1e-8), 0};
    int32_t i1 = bsp_plane_pool_find(&pool, d1, 3);
    int32_t i2 = bsp_plane_pool_find(&pool, d2, 3);
    assert_int_equal(i1, i2);
    assert_int_equal(i1, 10);

    /* Many planes: rehashing keeps every index. */
    int32_t idx[3000];
    for (int i = 0; i < 3000; i++) {
        double v[3] = {cos(i * 0.37), sin(i * 0.37), (i % 7) * 0.1};
        bsp_normalize3(v);
        idx[i] = bsp_plane_pool_find(&pool, v, i * 0.5 - 700);
        assert_true(idx[i] >= 0);
    }
    for (int i = 0; i < 3000; i++) {
        double v[3] = {cos(i * 0.37), sin(i * 0.37), (i % 7) * 0.1};
        bsp_normalize3(v);
        assert_int_equal(bsp_plane_pool_find(&pool, v, i * 0.5 - 700), idx[i]);
        double w[3] = {-v[0], -v[1], -v[2]};
        assert_int_equal(bsp_plane_pool_find(&pool, w, -(i * 0.5 - 700)), idx[i] ^ 1);
    }
    for (size_t i = 0; i < pool.num_planes; i += 2) {
        for (int k = 0; k < 3; k++)
            assert_true(pool.planes[i].normal[k] == -pool.planes[i + 1].normal[k]);
        assert_true(pool.planes[i].dist == -pool.planes[i + 1].dist);
    }
    bsp_plane_pool_free(&pool);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);

    /* Allocation failure: -1, nothing leaked. */
    for (long k = 0; k < 4; k++) {
        bsp_test_counter_reset();
        bsp_plane_pool_init(&pool);
        bsp_test_counter_fail_after(k);
        int32_t r = bsp_plane_pool_find(&pool, px, 1);
        assert_true(r == -1 || k >= 3);
        bsp_plane_pool_free(&pool);
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
    }
    bsp_set_allocator(NULL);
}

/* ---- windings ---------------------------------------------------------------------- */

static bsp_winding *bsp_square(double x0, double y0, double x1, double y1)
{
    bsp_winding *w = bsp_winding_alloc(4);
    const double p[4][3] = {{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}};
    memcpy(w->points, p, sizeof p);
    w->num_points = 4;
    return w;
}

/* A face within the thick plane of an earlier plane with a normal within
 * BSP_POOL_FACE_NORMAL_EPS takes it (brush.h): two boxes side by side at
 * x ~ 2,800 whose tops are turned 3e-5 against each other (past the axis
 * snap of 1e-5; 6e-4 apart at the far edge) share the first one's top;
 * turned 1e-2 (past the normal tolerance) or 1e-4 on a face 40 units wide
 * (4e-3 apart at its far edge), they do not. */
static void test_plane_pool_faces_share_planes(void **state)
{
    (void)state;
    bsp_plane_pool pool;
    bsp_plane_pool_init(&pool);
    const double turns[4] = {0, 3e-5, 1e-2, 1e-4};
    int32_t top[4];
    for (int i = 0; i < 4; i++) {
        /* box i: x [2800 + 20 i, 2820 + 20 i] (40 wide for the last), y [0, 20], z [0, ~100] */
        double x0 = 2800 + 20 * i, x1 = i == 3 ? x0 + 40 : x0 + 20, t = turns[i];
        double l = sqrt(1 + t * t);
        bsp_dplane pl[6] = {{{1, 0, 0}, x1}, {{-1, 0, 0}, -x0}, {{0, 1, 0}, 20}, {{0, -1, 0}, 0},
                            {{-t / l, 0, 1 / l}, (100 - t * x0) / l}, {{0, 0, -1}, 0}};
        bsp_brush *b;
        int defect;
        assert_int_equal(bsp_brush_from_planes(pl, 6, BSP_CONTENTS_SOLID, &pool, &b, &defect), BSP_OK);
        assert_non_null(b);
        top[i] = -1;
        for (int s = 0; s < b->num_sides; s++)
            if (pool.planes[b->sides[s].plane].normal[2] > 0.5)
                top[i] = b->sides[s].plane;
        assert_true(top[i] >= 0);
        if (i == 1) /* the shared plane is the first box's: its top is now exact */
            for (int s = 0; s < b->num_sides; s++)
                if (b->sides[s].plane == top[0])
                    for (int j = 0; j < b->sides[s].winding->num_points; j++)
                        assert_true(b->sides[s].winding->points[j][2] == 100.0);
        bsp_brush_free(b);
    }
    assert_int_equal(top[1], top[0]);
    assert_true(top[2] != top[0]);
    assert_true(top[3] != top[0]);
    /* The lookup itself: only earlier planes, facing the same way. */
    bsp_winding *w = bsp_winding_base(&pool.planes[top[0]], 10);
    assert_non_null(w);
    assert_int_equal(bsp_plane_pool_find_face(&pool, top[0], w), -1); /* none before it */
    assert_int_equal(bsp_plane_pool_find_face(&pool, top[0] ^ 1, w), -1); /* faces the other way */
    assert_int_equal(bsp_plane_pool_find_face(&pool, -1, w), -1);
    assert_int_equal(bsp_plane_pool_find_face(&pool, top[0], NULL), -1);
    bsp_winding_free(w);
    bsp_plane_pool_free(&pool);
}

/* The earliest plane a face lies on, by a scan over every earlier plane
 * (what bsp_plane_pool_find_face promises, with no index). */
static int32_t bsp_scan_find_face(const bsp_plane_pool *pool, int32_t plane, const bsp_winding *w)
{
    const bsp_dplane *own = &pool->planes[plane];
    for (int32_t i = 0; i < plane; i++) {
        const bsp_dplane *p = &pool->planes[i];
        int on = 1;
        for (int k = 0; k < 3; k++)
            on &= fabs(p->normal[k] - own->normal[k]) <= BSP_POOL_FACE_NORMAL_EPS;
        for (int j = 0; j < w->num_points && on; j++)
            on = fabs(bsp_dot3(w->points[j], p->normal) - p->dist) <= BSP_ON_EPSILON;
        if (on)
            return i;
    }
    return -1;
}

/* A unit normal near the circle of normals whose component `zero` is 0
 * (where the edge bevels of rotated brushes lie): that component exactly
 * 0, the others at an angle near a multiple of 90 degrees. */
static void bsp_circle_normal(bsp_test_rng *r, double n[3])
{
    int zero = bsp_test_rng_int(r, 0, 2);
    double t = bsp_test_rng_int(r, 0, 3) * 1.5707963267948966 + bsp_test_rng_uniform(r, -4e-3, 4e-3);
    n[zero] = 0;
    n[(zero + 1) % 3] = cos(t);
    n[(zero + 2) % 3] = sin(t);
}

/* Pools 1,200 planes of a level `extent` units from the origin and checks
 * bsp_plane_pool_find_face against the scan for a face around a point of
 * each (both orientations): many axial planes at many distances, planes
 * tilted by 1e-5 to 2e-3 about points of earlier ones, with small faces
 * around those points (which lie on the earlier plane within the thick
 * plane, or just not), and with `circles` a third of the planes near the
 * axis circles. Returns how many faces lie on an earlier plane. */
static int bsp_check_find_face(uint64_t seed, double extent, int circles)
{
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    bsp_plane_pool pool;
    bsp_plane_pool_init(&pool);
    int32_t made[1200];
    bsp_dplane tilt_at[1200];
    double point[1200][3];
    int num = 0, matched = 0;
    for (int i = 0; i < 1200; i++) {
        double n[3] = {0, 0, 0}, d, q[3];
        int kind = i < 400 ? 0 : bsp_test_rng_int(&r, circles ? -1 : 0, 2);
        if (kind == 0) {
            n[bsp_test_rng_int(&r, 0, 2)] = bsp_test_rng_int(&r, 0, 1) ? 1 : -1;
            d = floor(bsp_test_rng_uniform(&r, -extent, extent)) + 0.125 * bsp_test_rng_int(&r, 0, 7);
            for (int k = 0; k < 3; k++)
                q[k] = n[k] != 0 ? n[k] * d : bsp_test_rng_uniform(&r, -extent, extent);
        } else if (kind < 0) {
            bsp_circle_normal(&r, n);
            for (int k = 0; k < 3; k++)
                q[k] = bsp_test_rng_uniform(&r, -extent, extent);
            d = bsp_dot3(n, q);
        } else {
            /* tilted about a point q of an earlier plane */
            int e = bsp_test_rng_int(&r, 0, num - 1);
            const bsp_dplane *p = &pool.planes[made[e]];
            double size = pow(10, bsp_test_rng_uniform(&r, -5, -2.7));
            for (int k = 0; k < 3; k++)
                n[k] = p->normal[k] + bsp_test_rng_uniform(&r, -size, size);
            bsp_normalize3(n);
            for (int k = 0; k < 3; k++)
                q[k] = point[e][k];
            d = bsp_dot3(n, q);
        }
        int32_t idx = bsp_plane_pool_find(&pool, n, d);
        assert_true(idx >= 0);
        made[num] = idx;
        tilt_at[num] = pool.planes[idx];
        /* a point of the plane as pooled, for later tilts and faces */
        double off = bsp_dot3(tilt_at[num].normal, q) - tilt_at[num].dist;
        for (int k = 0; k < 3; k++)
            point[num][k] = q[k] - off * tilt_at[num].normal[k];
        num++;
    }
    for (int i = 0; i < num; i++) {
        for (int side = 0; side < 2; side++) {
            int32_t plane = made[i] ^ side;
            const bsp_dplane *p = &pool.planes[plane];
            /* a square of half size 0.01 to 20 around the point */
            bsp_winding *w = bsp_winding_base(p, pow(10, bsp_test_rng_uniform(&r, -2, 1.3)));
            assert_non_null(w);
            for (int j = 0; j < w->num_points; j++)
                for (int k = 0; k < 3; k++)
                    w->points[j][k] += point[i][k] - p->normal[k] * p->dist;
            int32_t want = bsp_scan_find_face(&pool, plane, w);
            if (bsp_plane_pool_find_face(&pool, plane, w) != want)
                fail_msg("seed %llu, extent %g: plane %d: index %d, scan %d", (unsigned long long)seed, extent,
                         (int)plane, (int)bsp_plane_pool_find_face(&pool, plane, w), (int)want);
            matched += want >= 0;
            /* no point to place it: the first earlier plane facing its way */
            int n = w->num_points;
            w->num_points = 0;
            assert_int_equal(bsp_plane_pool_find_face(&pool, plane, w), bsp_scan_find_face(&pool, plane, w));
            w->num_points = n;
            bsp_winding_free(w);
        }
    }
    bsp_plane_pool_free(&pool);
    return matched;
}

/* bsp_plane_pool_find_face's index (brush.c: groups of equal normals,
 * spans of distance per normal cell) gives what the scan gives, on pools
 * like a large level's: within +-4,000 units, and within the coordinate
 * limit with normals on the axis circles, where a lookup reads several
 * spans per cell. */
static void test_plane_pool_find_face_matches_scan(void **state)
{
    (void)state;
    for (uint64_t seed = 1; seed <= 4; seed++)
        assert_true(bsp_check_find_face(seed, 4000, 0) > 400); /* the faces do lie on earlier planes */
    for (uint64_t seed = 5; seed <= 8; seed++)
        assert_true(bsp_check_find_face(seed, BSP_WORLD_LIMIT, 1) > 400);
}

/* A face millions of units out (more spans than the index reads) is
 * found by the scan, with the same answer; so is one 10^13 units out,
 * past the spans the index keys apart. */
static void test_plane_pool_find_face_far(void **state)
{
    (void)state;
    const double fars[2] = {5e6, 1e13};
    for (int f = 0; f < 2; f++) {
        bsp_plane_pool pool;
        bsp_plane_pool_init(&pool);
        /* x = far + 0.0005 and a plane turned 9e-4 about z through a point of it */
        const double far = fars[f], t = 9e-4, n0[3] = {1, 0, 0}, n1[3] = {sqrt(1 - t * t), t, 0};
        const double p[3] = {far + 0.0005, (far - n1[0] * (far + 0.0005)) / t, 0};
        int32_t a = bsp_plane_pool_find(&pool, n0, p[0]);
        int32_t b = bsp_plane_pool_find(&pool, n1, bsp_dot3(n1, p));
        assert_true(a >= 0 && b >= 0 && a != b);
        bsp_winding *w = bsp_winding_base(&pool.planes[b], 0.01);
        assert_non_null(w);
        const bsp_dplane *pb = &pool.planes[b];
        for (int j = 0; j < w->num_points; j++)
            for (int k = 0; k < 3; k++)
                w->points[j][k] += p[k] - pb->normal[k] * pb->dist;
        int32_t want = bsp_scan_find_face(&pool, b, w);
        if (f == 0)
            assert_int_equal(want, a);
        assert_int_equal(bsp_plane_pool_find_face(&pool, b, w), want);
        bsp_winding_free(w);
        bsp_plane_pool_free(&pool);
    }
}

static void test_winding_split_areas(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_winding *w = bsp_square(0, 0, 10, 10);
    assert_true(bsp_winding_area(w) == 100.0);
    double c[3];
    bsp_winding_center(w, c);
    assert_true(c[0] == 5.0 && c[1] == 5.0 && c[2] == 0.0);

    bsp_winding *f, *b;
    bsp_dplane x3 = {{1, 0, 0}, 3};
    assert_int_equal(bsp_winding_split(w, &x3, BSP_ON_EPSILON, &f, &b), BSP_OK);
    assert_non_null(f);
    assert_non_null(b);
    assert_int_equal(f->num_points, 4);
    assert_int_equal(b->num_points, 4);
    assert_true(bsp_winding_area(f) == 70.0);
    assert_true(bsp_winding_area(b) == 30.0);
    for (int i = 0; i < f->num_points; i++)
        assert_true(f->points[i][0] >= 3.0); /* the cut lies exactly on x = 3 */
    bsp_winding_center(b, c);
    assert_true(fabs(c[0] - 1.5) < 1e-12 && fabs(c[1] - 5) < 1e-12);
    bsp_winding_free(f);
    bsp_winding_free(b);

    /* The diagonal: two triangles of 50. */
    bsp_dplane diag = {{BSP_SQRT1_2, BSP_SQRT1_2, 0}, 10 * BSP_SQRT1_2};
    assert_int_equal(bsp_winding_split(w, &diag, BSP_ON_EPSILON, &f, &b), BSP_OK);
    assert_int_equal(f->num_points, 3);
    assert_int_equal(b->num_points, 3);
    assert_true(fabs(bsp_winding_area(f) - 50) < 1e-9);
    assert_true(fabs(bsp_winding_area(b) - 50) < 1e-9);
    bsp_winding_center(f, c);
    assert_true(fabs(c[0] - 20.0 / 3) < 1e-9 && fabs(c[1] - 20.0 / 3) < 1e-9);
    bsp_winding_free(f);
    bsp_winding_free(b);

    /* A slanted cut of a known area: x + 2y = 10 cuts off the triangle
     * (0,0) (10,0) (0,5) of area 25. */
    double n[3] = {1, 2, 0};
    double len = bsp_normalize3(n);
    bsp_dplane sl = {{n[0], n[1], n[2]}, 10 / len};
    assert_int_equal(bsp_winding_split(w, &sl, BSP_ON_EPSILON, &f, &b), BSP_OK);
    assert_true(fabs(bsp_winding_area(b) - 25) < 1e-9);
    assert_true(fabs(bsp_winding_area(f) - 75) < 1e-9);
    bsp_winding_free(f);
    bsp_winding_free(b);

    /* Thick plane: a cut within epsilon of an edge does not split. */
    bsp_dplane edge = {{1, 0, 0}, 10 + 0.5 * BSP_ON_EPSILON};
    assert_int_equal(bsp_winding_split(w, &edge, BSP_ON_EPSILON, &f, &b), BSP_OK);
    assert_null(f);
    assert_non_null(b);
    assert_true(bsp_winding_area(b) == 100.0);
    bsp_winding_free(b);
    bsp_dplane edge2 = {{1, 0, 0}, -0.5 * BSP_ON_EPSILON};
    assert_int_equal(bsp_winding_split(w, &edge2, BSP_ON_EPSILON, &f, &b), BSP_OK);
    assert_null(b);
    assert_true(bsp_winding_area(f) == 100.0);
    bsp_winding_free(f);
    /* On the plane: to the back. */
    bsp_dplane z0 = {{0, 0, 1}, 0};
    assert_int_equal(bsp_winding_split(w, &z0, BSP_ON_EPSILON, &f, &b), BSP_OK);
    assert_null(f);
    assert_int_equal(b->num_points, 4);
    bsp_winding_free(b);

    /* Chop keeps the back: x <= 3, then nothing of x <= -1. */
    bsp_winding *k = bsp_winding_copy(w);
    assert_int_equal(bsp_winding_chop(&k, &x3, BSP_FACE_EPSILON), BSP_OK);
    assert_true(bsp_winding_area(k) == 30.0);
    bsp_dplane xm1 = {{1, 0, 0}, -1};
    assert_int_equal(bsp_winding_chop(&k, &xm1, BSP_FACE_EPSILON), BSP_OK);
    assert_null(k);

    /* Reverse and base windings. */
    bsp_winding *r = bsp_winding_reverse(w);
    assert_true(r->points[0][0] == 0 && r->points[0][1] == 10);
    assert_true(bsp_winding_area(r) == 100.0);
    bsp_winding_free(r);
    bsp_dplane slant = {{0, 0.6, 0.8}, 7};
    bsp_winding *base = bsp_winding_base(&slant, 100);
    assert_int_equal(base->num_points, 4);
    assert_true(fabs(bsp_winding_area(base) - 40000) < 1e-6);
    double ctr[3];
    bsp_winding_center(base, ctr);
    for (int i = 0; i < 3; i++)
        assert_true(fabs(ctr[i] - slant.normal[i] * 7) < 1e-9);
    for (int i = 0; i < 4; i++)
        assert_true(fabs(bsp_dot3(base->points[i], slant.normal) - 7) < 1e-9);
    /* Counter-clockwise seen from the front. */
    double e1[3], e2[3], cr[3];
    bsp_sub3(base->points[1], base->points[0], e1);
    bsp_sub3(base->points[2], base->points[0], e2);
    bsp_cross3(e1, e2, cr);
    assert_true(bsp_dot3(cr, slant.normal) > 0);
    bsp_winding_free(base);
    bsp_winding_free(w);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

/* ---- brushes ------------------------------------------------------------------------ */

static double bsp_face_area_sum(const bsp_brush *b)
{
    double a = 0;
    for (int i = 0; i < b->num_sides; i++)
        a += bsp_winding_area(b->sides[i].winding);
    return a;
}

static void test_brush_box_windings(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_plane_pool pool;
    bsp_plane_pool_init(&pool);
    bsp_map_side s[6];
    bsp_e1m1_first_brush(s);
    bsp_brush *b;
    int defect;
    assert_int_equal(bsp_brush_from_map(s, 6, 7, &pool, &b, &defect), BSP_OK);
    assert_int_equal(defect, BSP_BRUSH_OK);
    assert_non_null(b);
    assert_int_equal(b->line, 7);
    assert_int_equal(b->contents, BSP_CONTENTS_SOLID);
    assert_int_equal(b->num_sides, 6);
    const double mins[3] = {448, -384, 48}, maxs[3] = {512, -320, 64};
    for (int k = 0; k < 3; k++) {
        assert_true(b->mins[k] == mins[k]);
        assert_true(b->maxs[k] == maxs[k]);
    }
    const double areas[6] = {1024, 1024, 1024, 1024, 4096, 4096};
    for (int i = 0; i < 6; i++) {
        assert_int_equal(b->sides[i].winding->num_points, 4);
        assert_true(bsp_winding_area(b->sides[i].winding) == areas[i]);
        for (int j = 0; j < 4; j++)
            for (int k = 0; k < 3; k++)
                assert_true(b->sides[i].winding->points[j][k] == mins[k] ||
                            b->sides[i].winding->points[j][k] == maxs[k]);
    }
    assert_true(fabs(bsp_brush_volume(b) - 65536) < 1e-6);
    double v[16][3];
    assert_int_equal(bsp_brush_vertices(b, v, 16), 8);
    const double in[3] = {480, -350, 50}, out[3] = {480, -350, 70};
    assert_true(bsp_brush_contains(b, &pool, in, 0));
    assert_false(bsp_brush_contains(b, &pool, out, 0));
    /* Shared planes: the same box again reuses all six. */
    size_t planes = pool.num_planes;
    bsp_brush *b2;
    assert_int_equal(bsp_brush_from_map(s, 6, 1, &pool, &b2, &defect), BSP_OK);
    assert_int_equal(pool.num_planes, planes);
    for (int i = 0; i < 6; i++)
        assert_int_equal(b2->sides[i].plane, b->sides[i].plane);
    bsp_brush *c = bsp_brush_copy(b);
    assert_int_equal(c->num_sides, 6);
    assert_true(bsp_face_area_sum(c) == bsp_face_area_sum(b));
    bsp_brush_free(c);
    bsp_brush_free(b2);
    bsp_brush_free(b);
    bsp_plane_pool_free(&pool);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

static void test_brush_slanted_and_rotated(void **state)
{
    (void)state;
    bsp_plane_pool pool;
    bsp_plane_pool_init(&pool);
    int defect;
    bsp_brush *b;
    /* A ramp: the box 0..64 cube cut by the plane z = x (a 45 degree wedge
     * of volume 64^3 / 2). */
    bsp_map_side s[7];
    const double lo[3] = {0, 0, 0}, hi[3] = {64, 64, 64};
    bsp_box_sides(s, lo, hi, "ramp");
    s[6] = bsp_mside(0, 0, 0, 0, 1, 0, 1, 0, 1, "ramp"); /* z - x <= 0: normal (-1,0,1)/sqrt2 */
    bsp_dplane rp;
    assert_int_equal(bsp_plane_from_points(s[6].points[0], s[6].points[1], s[6].points[2], &rp), 0);
    assert_true(fabs(rp.normal[0] + BSP_SQRT1_2) < 1e-15 && fabs(rp.normal[2] - BSP_SQRT1_2) < 1e-15);
    assert_int_equal(bsp_brush_from_map(s, 7, 3, &pool, &b, &defect), BSP_OK);
    assert_int_equal(defect, BSP_BRUSH_OK);
    /* The top (z = 64) and the -x face only touch the wedge at an edge:
     * dropped as redundant, the brush kept. */
    assert_int_equal(b->num_sides, 5);
    assert_true(fabs(bsp_brush_volume(b) - 64.0 * 64 * 64 / 2) < 1e-6);
    assert_true(fabs(bsp_face_area_sum(b) - (64 * 64 * 2 + 64 * 64 + 64 * 64 * BSP_SQRT2)) < 1e-6);
    bsp_brush_free(b);

    /* A cube of side 32 rotated by 30 degrees about z. */
    double ca = cos(BSP_PI / 6), sa = sin(BSP_PI / 6);
    bsp_dplane planes[6];
    for (int i = 0; i < 4; i++) {
        double ang = BSP_PI / 6 + i * BSP_PI / 2;
        planes[i] = (bsp_dplane){{cos(ang), sin(ang), 0}, 16};
    }
    planes[4] = (bsp_dplane){{0, 0, 1}, 16};
    planes[5] = (bsp_dplane){{0, 0, -1}, 16};
    assert_int_equal(bsp_brush_from_planes(planes, 6, BSP_CONTENTS_WATER, &pool, &b, &defect), BSP_OK);
    assert_int_equal(defect, BSP_BRUSH_OK);
    assert_int_equal(b->num_sides, 6);
    assert_int_equal(b->contents, BSP_CONTENTS_WATER);
    assert_true(fabs(bsp_brush_volume(b) - 32768) < 1e-6);
    assert_true(fabs(bsp_face_area_sum(b) - 6 * 1024) < 1e-6);
    double ext = 16 * (ca + sa);
    assert_true(fabs(b->maxs[0] - ext) < 1e-9 && fabs(b->mins[1] + ext) < 1e-9);
    assert_true(b->maxs[2] == 16 && b->mins[2] == -16);
    for (int i = 0; i < b->num_sides; i++)
        assert_int_equal(b->sides[i].winding->num_points, 4);
    bsp_brush_free(b);

    /* A tetrahedron: four faces, volume 1/6 of the cube's corner. */
    double t = 1 / sqrt(3.0);
    bsp_dplane tet[4] = {{{-1, 0, 0}, 0}, {{0, -1, 0}, 0}, {{0, 0, -1}, 0}, {{t, t, t}, 30 * t}};
    assert_int_equal(bsp_brush_from_planes(tet, 4, BSP_CONTENTS_SOLID, &pool, &b, &defect), BSP_OK);
    assert_int_equal(defect, BSP_BRUSH_OK);
    assert_true(fabs(bsp_brush_volume(b) - 30.0 * 30 * 30 / 6) < 1e-6);
    for (int i = 0; i < 4; i++)
        assert_int_equal(b->sides[i].winding->num_points, 3);
    bsp_brush_free(b);
    bsp_plane_pool_free(&pool);
}

static void test_brush_degenerate_and_unbounded(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_plane_pool pool;
    bsp_plane_pool_init(&pool);
    const double lo[3] = {0, 0, 0}, hi[3] = {32, 32, 32};
    bsp_map_side s[8];
    bsp_brush *b;
    int defect;

    /* Collinear points. */
    bsp_box_sides(s, lo, hi, "t");
    s[2] = bsp_mside(0, 0, 0, 1, 1, 1, 2, 2, 2, "t");
    assert_int_equal(bsp_brush_from_map(s, 6, 40, &pool, &b, &defect), BSP_OK);
    assert_null(b);
    assert_int_equal(defect, BSP_BRUSH_NO_PLANE);
    assert_string_equal(bsp_brush_defect_name(defect), "side without a plane (collinear points)");

    /* The same plane twice (written from other points): the later side is
     * dropped, the brush kept (qbsp). */
    bsp_box_sides(s, lo, hi, "t");
    s[6] = bsp_mside(32, 5, 5, 32, 5, 6, 32, 6, 5, "t");
    assert_int_equal(bsp_brush_from_map(s, 7, 41, &pool, &b, &defect), BSP_OK);
    assert_non_null(b);
    assert_int_equal(defect, BSP_BRUSH_OK);
    assert_int_equal(b->num_sides, 6);
    bsp_brush_free(b);

    /* Open: the top missing. */
    bsp_box_sides(s, lo, hi, "t");
    assert_int_equal(bsp_brush_from_map(s, 5, 42, &pool, &b, &defect), BSP_OK);
    assert_null(b);
    assert_int_equal(defect, BSP_BRUSH_UNBOUNDED);
    /* A slab of two planes. */
    assert_int_equal(bsp_brush_from_map(s, 2, 42, &pool, &b, &defect), BSP_OK);
    assert_int_equal(defect, BSP_BRUSH_UNBOUNDED);

    /* Zero volume: top and bottom on the same height leave only those two
     * faces (the four walls have no area). */
    const double flat[3] = {32, 32, 0};
    bsp_box_sides(s, lo, flat, "t");
    assert_int_equal(bsp_brush_from_map(s, 6, 43, &pool, &b, &defect), BSP_OK);
    assert_null(b);
    assert_int_equal(defect, BSP_BRUSH_TOO_FEW_FACES);
    /* A slab 0.0005 thick: its top and bottom are within the pool's
     * tolerance (the thick plane), so they pool as the two orientations of
     * one plane and the slab is flat like the one above. */
    bsp_dplane tp[6] = {{{-1, 0, 0}, 0}, {{1, 0, 0}, 32}, {{0, -1, 0}, 0},
                        {{0, 1, 0}, 32}, {{0, 0, -1}, 0}, {{0, 0, 1}, 0.0005}};
    assert_int_equal(bsp_brush_from_planes(tp, 6, BSP_CONTENTS_SOLID, &pool, &b, &defect), BSP_OK);
    assert_null(b);
    assert_int_equal(defect, BSP_BRUSH_TOO_FEW_FACES);
    /* Thinner than the minimum width with a top not parallel to the bottom
     * (a wedge from 0.0002 to 0.0008 over x in [0, 32]: the normals differ
     * by 1.9e-5, so the planes stay apart). */
    double slope = 0.0006 / 32;
    tp[5].normal[0] = -slope;
    tp[5].normal[2] = 1;
    tp[5].dist = 0.0002;
    assert_int_equal(bsp_brush_from_planes(tp, 6, BSP_CONTENTS_SOLID, &pool, &b, &defect), BSP_OK);
    assert_null(b);
    assert_int_equal(defect, BSP_BRUSH_NO_VOLUME);
    /* 0.0015 thick: two planes, wider than the minimum: kept. */
    tp[5].normal[0] = 0;
    tp[5].dist = 0.0015;
    assert_int_equal(bsp_brush_from_planes(tp, 6, BSP_CONTENTS_SOLID, &pool, &b, &defect), BSP_OK);
    assert_non_null(b);
    assert_int_equal(defect, BSP_BRUSH_OK);
    assert_int_equal(b->num_sides, 6);
    assert_true(fabs(bsp_brush_volume(b) - 32 * 32 * 0.0015) < 1e-9);
    bsp_brush_free(b);
    /* Inside out: x <= 0 and x >= 10. */
    bsp_box_sides(s, lo, hi, "t");
    s[0] = bsp_mside(-20, 0, 0, -20, 0, 1, -20, 1, 0, "t"); /* +x at x = -20: x <= -20 */
    s[1] = bsp_mside(-10, 0, 0, -10, 1, 0, -10, 0, 1, "t"); /* -x at x = -10: x >= -10 */
    assert_int_equal(bsp_brush_from_map(s, 6, 44, &pool, &b, &defect), BSP_OK);
    assert_null(b);
    assert_int_equal(defect, BSP_BRUSH_NO_VOLUME);

    /* A 1-unit wall is fine. */
    const double wall[3] = {32, 1, 32};
    bsp_box_sides(s, lo, wall, "t");
    assert_int_equal(bsp_brush_from_map(s, 6, 45, &pool, &b, &defect), BSP_OK);
    assert_non_null(b);
    assert_true(fabs(bsp_brush_volume(b) - 1024) < 1e-9);
    bsp_brush_free(b);

    /* A redundant side far away and one touching an edge: dropped, brush kept. */
    bsp_box_sides(s, lo, hi, "t");
    s[6] = bsp_mside(1000, 0, 0, 1000, 0, 1, 1000, 1, 0, "t");      /* x <= 1000 */
    s[7] = bsp_mside(32, 0, 32, 32, 1, 32, 33, 0, 31, "t");          /* x + z <= 64 */
    bsp_dplane chk;
    assert_int_equal(bsp_plane_from_points(s[7].points[0], s[7].points[1], s[7].points[2], &chk), 0);
    assert_true(fabs(chk.normal[0] - BSP_SQRT1_2) < 1e-12 && fabs(chk.normal[2] - BSP_SQRT1_2) < 1e-12);
    assert_int_equal(bsp_brush_from_map(s, 8, 46, &pool, &b, &defect), BSP_OK);
    assert_non_null(b);
    assert_int_equal(defect, BSP_BRUSH_OK);
    assert_int_equal(b->num_sides, 6);
    assert_int_equal(b->line, 46);
    bsp_brush_free(b);

    bsp_plane_pool_free(&pool);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);

    /* Allocation failures: BSP_ERR_NOMEM, nothing leaked. */
    for (long k = 0;; k++) {
        bsp_test_counter_reset();
        bsp_plane_pool_init(&pool);
        bsp_test_counter_fail_after(k);
        int st = bsp_brush_from_map(s, 8, 46, &pool, &b, &defect);
        bsp_test_counter_fail_after(-1);
        if (st == BSP_OK) {
            assert_non_null(b);
            bsp_brush_free(b);
            bsp_plane_pool_free(&pool);
            assert_int_equal(bsp_test_counter_live_bytes(), 0);
            break;
        }
        assert_int_equal(st, BSP_ERR_NOMEM);
        assert_null(b);
        bsp_plane_pool_free(&pool);
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
    }
    bsp_set_allocator(NULL);
}

static void test_contents_rules(void **state)
{
    (void)state;
    assert_int_equal(bsp_texture_contents("*slime0"), BSP_CONTENTS_SLIME);
    assert_int_equal(bsp_texture_contents("*SLIME"), BSP_CONTENTS_SLIME);
    assert_int_equal(bsp_texture_contents("*lava1"), BSP_CONTENTS_LAVA);
    assert_int_equal(bsp_texture_contents("*LaVa_x"), BSP_CONTENTS_LAVA);
    assert_int_equal(bsp_texture_contents("*04water1"), BSP_CONTENTS_WATER);
    assert_int_equal(bsp_texture_contents("*teleport"), BSP_CONTENTS_WATER);
    assert_int_equal(bsp_texture_contents("*"), BSP_CONTENTS_WATER);
    assert_int_equal(bsp_texture_contents("*slim"), BSP_CONTENTS_WATER);
    assert_int_equal(bsp_texture_contents("sky4"), BSP_CONTENTS_SKY);
    assert_int_equal(bsp_texture_contents("SKY1"), BSP_CONTENTS_SKY);
    assert_int_equal(bsp_texture_contents("sky"), BSP_CONTENTS_SKY);
    assert_int_equal(bsp_texture_contents("clip"), BSP_BRUSH_CLIP);
    assert_int_equal(bsp_texture_contents("CLIP"), BSP_BRUSH_CLIP);
    assert_int_equal(bsp_texture_contents("clipper"), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_texture_contents("cli"), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_texture_contents("tech04_3"), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_texture_contents("slime"), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_texture_contents("+0slipbot"), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_texture_contents(""), BSP_CONTENTS_SOLID);

    /* Tool textures by their whole name; skip still collides. */
    assert_int_equal(bsp_texture_contents("hint"), BSP_BRUSH_HINT);
    assert_int_equal(bsp_texture_contents("HINTSKIP"), BSP_BRUSH_HINT);
    assert_int_equal(bsp_texture_contents("hinter"), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_texture_contents("Origin"), BSP_BRUSH_ORIGIN);
    assert_int_equal(bsp_texture_contents("skip"), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_texture_contents("clipper"), BSP_CONTENTS_SOLID);

    /* ericw-tools: the first side not hint/hintskip decides, and a side of
     * another class is reported; id: the last side. */
    bsp_map_side s[4];
    s[0] = bsp_mside(0, 0, 0, 0, 0, 1, 0, 1, 0, "hint");
    s[1] = bsp_mside(0, 0, 0, 0, 0, 1, 0, 1, 0, "tech04_3");
    s[2] = bsp_mside(0, 0, 0, 0, 0, 1, 0, 1, 0, "SKY4");
    s[3] = bsp_mside(0, 0, 0, 0, 0, 1, 0, 1, 0, "*water");
    int mixed = 99;
    assert_int_equal(bsp_sides_contents(s, 4, BSP_CONTENTS_RULE_ERICW, &mixed), BSP_CONTENTS_SOLID);
    assert_int_equal(mixed, 2);
    assert_int_equal(bsp_sides_contents(s, 4, BSP_CONTENTS_RULE_ID, &mixed), BSP_CONTENTS_WATER);
    assert_int_equal(mixed, 1);
    assert_int_equal(bsp_sides_contents(s + 2, 2, BSP_CONTENTS_RULE_ERICW, &mixed), BSP_CONTENTS_SKY);
    assert_int_equal(mixed, 1);
    assert_int_equal(bsp_sides_contents(s + 1, 1, BSP_CONTENTS_RULE_ERICW, &mixed), BSP_CONTENTS_SOLID);
    assert_int_equal(mixed, -1);
    assert_int_equal(bsp_sides_contents(s, 1, BSP_CONTENTS_RULE_ERICW, &mixed), BSP_BRUSH_HINT);
    assert_int_equal(mixed, -1);
    assert_int_equal(bsp_sides_contents(s + 3, 1, BSP_CONTENTS_RULE_ERICW, NULL), BSP_CONTENTS_WATER);
    /* hint, hintskip and origin brushes are in no hull */
    for (int h = 0; h < 2; h++) {
        assert_int_equal(bsp_hull_contents(BSP_BRUSH_HINT, h), BSP_CONTENTS_EMPTY);
        assert_int_equal(bsp_hull_contents(BSP_BRUSH_ORIGIN, h), BSP_CONTENTS_EMPTY);
    }

    /* Point hull keeps all but clip; box hulls: sky and clip solid, liquids gone. */
    const int cls[6] = {BSP_CONTENTS_SOLID, BSP_CONTENTS_WATER, BSP_CONTENTS_SLIME,
                        BSP_CONTENTS_LAVA, BSP_CONTENTS_SKY, BSP_BRUSH_CLIP};
    const int point[6] = {BSP_CONTENTS_SOLID, BSP_CONTENTS_WATER, BSP_CONTENTS_SLIME,
                          BSP_CONTENTS_LAVA, BSP_CONTENTS_SKY, BSP_CONTENTS_EMPTY};
    const int box[6] = {BSP_CONTENTS_SOLID, BSP_CONTENTS_EMPTY, BSP_CONTENTS_EMPTY,
                        BSP_CONTENTS_EMPTY, BSP_CONTENTS_SOLID, BSP_CONTENTS_SOLID};
    for (int i = 0; i < 6; i++) {
        assert_int_equal(bsp_hull_contents(cls[i], 0), point[i]);
        assert_int_equal(bsp_hull_contents(cls[i], 1), box[i]);
    }
    assert_true(bsp_contents_strength(BSP_CONTENTS_SOLID) > bsp_contents_strength(BSP_CONTENTS_LAVA));
    assert_true(bsp_contents_strength(BSP_CONTENTS_LAVA) > bsp_contents_strength(BSP_CONTENTS_SLIME));
    assert_true(bsp_contents_strength(BSP_CONTENTS_SLIME) > bsp_contents_strength(BSP_CONTENTS_WATER));
    assert_true(bsp_contents_strength(BSP_CONTENTS_WATER) > bsp_contents_strength(BSP_CONTENTS_SKY));
    assert_true(bsp_contents_strength(BSP_CONTENTS_SKY) > bsp_contents_strength(BSP_CONTENTS_EMPTY));
}

/* ---- splitting --------------------------------------------------------------------------- */

/* Every piece bsp_brush_split returns is closed by its own planes (the
 * tree build trusts them: brush.c, bsp_brush_open): faces made again from
 * the planes alone stay within 1e-3 of the piece. Rotated boxes and
 * wedges cut next to a corner or an edge by planes 1e-5 to 1e-3 inside,
 * both thick-plane widths the build splits with. */
static void test_brush_split_pieces_are_closed(void **state)
{
    (void)state;
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 11);
    long pieces = 0, thin = 0;
    for (int iter = 0; iter < 3000; iter++) {
        bsp_plane_pool pool;
        bsp_plane_pool_init(&pool);
        /* a box or a wedge (one face turned), rotated about a random axis */
        double ax[3] = {bsp_test_rng_uniform(&r, -1, 1), bsp_test_rng_uniform(&r, -1, 1), bsp_test_rng_uniform(&r, -1, 1)};
        bsp_normalize3(ax);
        double ang = bsp_test_rng_uniform(&r, 0, 3.14159), ca = cos(ang), sa = sin(ang);
        bsp_dplane pl[6];
        for (int i = 0; i < 6; i++) {
            double n[3] = {0, 0, 0}, o[3];
            n[i / 2] = i % 2 ? 1 : -1;
            if (i == 5 && (iter & 1)) {
                n[0] = bsp_test_rng_uniform(&r, -0.9, 0.9);
                bsp_normalize3(n);
            }
            /* Rodrigues rotation of n about ax */
            double d = bsp_dot3(ax, n), c[3];
            bsp_cross3(ax, n, c);
            for (int k = 0; k < 3; k++)
                o[k] = n[k] * ca + c[k] * sa + ax[k] * d * (1 - ca);
            bsp_normalize3(o);
            memcpy(pl[i].normal, o, sizeof o);
            pl[i].dist = 32 + 2800 * bsp_dot3(o, (double[3]){1, 0.3, 0.2});
        }
        bsp_brush *b;
        int defect;
        assert_int_equal(bsp_brush_from_planes(pl, 6, BSP_CONTENTS_SOLID, &pool, &b, &defect), BSP_OK);
        if (!b) {
            bsp_plane_pool_free(&pool);
            continue;
        }
        /* a splitter just inside a vertex, or an edge's midpoint */
        double v[64][3], p[3];
        int nv = bsp_brush_vertices(b, v, 64);
        nv = nv > 64 ? 64 : nv;
        int a = bsp_test_rng_int(&r, 0, nv - 1), e = bsp_test_rng_int(&r, 0, nv - 1);
        double t = iter % 3 ? 0 : 0.5;
        for (int k = 0; k < 3; k++)
            p[k] = v[a][k] + t * (v[e][k] - v[a][k]);
        double n[3] = {bsp_test_rng_uniform(&r, -1, 1), bsp_test_rng_uniform(&r, -1, 1), bsp_test_rng_uniform(&r, -1, 1)};
        bsp_normalize3(n);
        double inside = pow(10, bsp_test_rng_uniform(&r, -5, -3));
        /* the vertex on the back side: the piece behind is the corner */
        double lo, hi;
        bsp_dplane probe = {{n[0], n[1], n[2]}, bsp_dot3(n, p)};
        bsp_brush_plane_range(b, &probe, &lo, &hi);
        if (hi - 0 < -lo)
            for (int k = 0; k < 3; k++)
                n[k] = -n[k];
        int32_t sp = bsp_plane_pool_find(&pool, n, bsp_dot3(n, p) + inside);
        assert_true(sp >= 0);
        double eps = iter & 2 ? BSP_FACE_EPSILON : BSP_ON_EPSILON;
        bsp_brush *f, *k;
        assert_int_equal(bsp_brush_split(b, sp, &pool, eps, &f, &k), BSP_OK);
        bsp_brush *part[2] = {f, k};
        for (int s = 0; s < 2; s++) {
            if (!part[s])
                continue;
            pieces++;
            bsp_brush *c = bsp_brush_copy(part[s]);
            assert_non_null(c);
            assert_int_equal(bsp_brush_make_faces(c, &pool, &defect), BSP_OK);
            thin += defect == BSP_BRUSH_NO_VOLUME;
            for (int q = 0; q < 3; q++)
                if (c->num_sides == 0 || c->mins[q] < part[s]->mins[q] - 0.05 || c->maxs[q] > part[s]->maxs[q] + 0.05)
                    fail_msg("case %d: piece %d (%d sides, %.9g..%.9g on axis %d) is not closed by its planes: "
                             "they reach %.9g..%.9g (%d sides)",
                             iter, s, part[s]->num_sides, part[s]->mins[q], part[s]->maxs[q], q, c->mins[q],
                             c->maxs[q], c->num_sides);
            bsp_brush_free(c);
            bsp_brush_free(part[s]);
        }
        bsp_brush_free(b);
        bsp_plane_pool_free(&pool);
    }
    printf("split: %ld pieces closed by their planes, %ld of them thinner than 1e-3\n", pieces, thin);
    assert_true(pieces > 1000 && thin > 100);
}

static void test_brush_split(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_plane_pool pool;
    bsp_plane_pool_init(&pool);
    bsp_map_side s[6];
    const double lo[3] = {0, 0, 0}, hi[3] = {64, 64, 64};
    bsp_box_sides(s, lo, hi, "t");
    bsp_brush *b, *f, *k;
    int defect;
    assert_int_equal(bsp_brush_from_map(s, 6, 1, &pool, &b, &defect), BSP_OK);
    const double nx[3] = {1, 0, 0};
    int32_t x16 = bsp_plane_pool_find(&pool, nx, 16);
    assert_int_equal(bsp_brush_split(b, x16, &pool, BSP_ON_EPSILON, &f, &k), BSP_OK);
    assert_non_null(f);
    assert_non_null(k);
    assert_true(fabs(bsp_brush_volume(f) - 48.0 * 64 * 64) < 1e-6);
    assert_true(fabs(bsp_brush_volume(k) - 16.0 * 64 * 64) < 1e-6);
    assert_true(f->mins[0] == 16 && f->maxs[0] == 64 && k->mins[0] == 0 && k->maxs[0] == 16);
    assert_int_equal(f->num_sides, 6);
    assert_int_equal(k->num_sides, 6);
    /* The cap sides: used, on the plane (back piece) or its opposite (front). */
    assert_int_equal(f->sides[5].plane, x16 ^ 1);
    assert_int_equal(f->sides[5].used, 1);
    assert_int_equal(k->sides[5].plane, x16);
    assert_true(bsp_winding_area(k->sides[5].winding) == 4096);
    for (int i = 0; i < 5; i++)
        assert_int_equal(f->sides[i].used, 0);
    bsp_brush_free(f);
    bsp_brush_free(k);

    /* A diagonal cut: two prisms of half the volume. */
    double d[3] = {BSP_SQRT1_2, BSP_SQRT1_2, 0};
    int32_t dp = bsp_plane_pool_find(&pool, d, 64 * BSP_SQRT1_2);
    assert_int_equal(bsp_brush_split(b, dp, &pool, BSP_ON_EPSILON, &f, &k), BSP_OK);
    assert_true(fabs(bsp_brush_volume(f) - 64.0 * 64 * 32) < 1e-6);
    assert_true(fabs(bsp_brush_volume(k) - 64.0 * 64 * 32) < 1e-6);
    assert_int_equal(f->num_sides, 5);
    assert_int_equal(k->num_sides, 5);
    bsp_brush_free(f);
    bsp_brush_free(k);

    /* Not cut: outside, touching, or within the thick plane. A parallel
     * plane that close is the face's own pool plane; a plane tilted 2e-5
     * (not snapped, not pooled with x = 64) stays within the thick plane
     * over the whole face. */
    int32_t x64 = bsp_plane_pool_find(&pool, nx, 64);
    assert_int_equal(bsp_plane_pool_find(&pool, nx, 64 - 0.5 * BSP_ON_EPSILON), x64);
    double tn[3] = {1, 2e-5, 0};
    double tlen = bsp_normalize3(tn);
    int32_t xin = bsp_plane_pool_find(&pool, tn, (64 + 32 * 2e-5 + 0.0002) / tlen);
    assert_true(xin >> 1 != x64 >> 1);
    double tlo, thi;
    bsp_brush_plane_range(b, &pool.planes[xin], &tlo, &thi);
    assert_true(thi > 0 && thi < BSP_ON_EPSILON);
    int32_t x99 = bsp_plane_pool_find(&pool, nx, 99);
    const int32_t none[3] = {x64, xin, x99};
    for (int i = 0; i < 3; i++) {
        assert_int_equal(bsp_brush_split(b, none[i], &pool, BSP_ON_EPSILON, &f, &k), BSP_OK);
        assert_null(f);
        assert_null(k);
    }
    double lo_d, hi_d;
    bsp_brush_plane_range(b, &pool.planes[x16], &lo_d, &hi_d);
    assert_true(lo_d == -16 && hi_d == 48);
    bsp_brush_free(b);
    bsp_plane_pool_free(&pool);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

/* ---- expansion ------------------------------------------------------------------------------ */

static void test_expand_axial_box_sign_convention(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_plane_pool pool;
    bsp_plane_pool_init(&pool);
    bsp_map_side s[6];
    const double lo[3] = {0, 0, 0}, hi[3] = {64, 64, 64};
    bsp_box_sides(s, lo, hi, "t");
    bsp_brush *b, *e;
    int defect;
    assert_int_equal(bsp_brush_from_map(s, 6, 1, &pool, &b, &defect), BSP_OK);
    /* Quake's player: the box at origin p spans [p + mins, p + maxs], so it
     * is blocked for x in (-16, 80) and z in (0 - 32, 64 + 24). */
    const double mins[3] = {-16, -16, -24}, maxs[3] = {16, 16, 32};
    assert_int_equal(bsp_brush_expand(b, mins, maxs, &pool, &e), BSP_OK);
    assert_non_null(e);
    assert_int_equal(e->num_sides, 6);
    const double emins[3] = {-16, -16, -32}, emaxs[3] = {80, 80, 88};
    for (int k = 0; k < 3; k++) {
        assert_true(e->mins[k] == emins[k]);
        assert_true(e->maxs[k] == emaxs[k]);
    }
    const double blocked[3] = {-15.9, 0, -31.9}, free1[3] = {-16.1, 0, 10}, free2[3] = {10, 10, 88.1};
    assert_true(bsp_brush_contains(e, &pool, blocked, 0));
    assert_false(bsp_brush_contains(e, &pool, free1, 0));
    assert_false(bsp_brush_contains(e, &pool, free2, 0));
    bsp_brush_free(e);

    /* The zero box gives the brush itself. */
    const double zero[3] = {0, 0, 0};
    assert_int_equal(bsp_brush_expand(b, zero, zero, &pool, &e), BSP_OK);
    assert_int_equal(e->num_sides, 6);
    for (int k = 0; k < 3; k++)
        assert_true(e->mins[k] == 0 && e->maxs[k] == 64);
    bsp_brush_free(e);
    bsp_brush_free(b);

    /* A 45 degree wedge: one edge bevel set makes the top edge exact.
     * Wedge: 0 <= x, y <= 64, 0 <= z <= x (normal (-1,0,1)). */
    bsp_map_side w[7];
    bsp_box_sides(w, lo, hi, "t");
    w[6] = bsp_mside(0, 0, 0, 0, 1, 0, 1, 0, 1, "t");
    assert_int_equal(bsp_brush_from_map(w, 7, 2, &pool, &b, &defect), BSP_OK);
    assert_int_equal(bsp_brush_expand(b, mins, maxs, &pool, &e), BSP_OK);
    /* Faces: slope, bottom, +x, -y, +y, top (z = 64 + 24) and -x (x = -16)
     * where the box's corners meet the wedge's top and bottom edges. */
    assert_int_equal(e->num_sides, 7);
    /* Right above the top edge (64, y, 64): a box whose bottom is just over
     * z = 64 is free, just below it blocked. */
    const double above[3] = {70, 32, 64 + 24 + 0.01}, below[3] = {70, 32, 64 + 24 - 0.01};
    assert_false(bsp_brush_contains(e, &pool, above, 0));
    assert_true(bsp_brush_contains(e, &pool, below, 0));
    /* Over the slope: the box's corner (p.x + 16, p.z - 24) touches z = x. */
    const double on_slope_free[3] = {20, 32, 20 + 24 + 16 + 0.01};
    const double on_slope_hit[3] = {20, 32, 20 + 24 + 16 - 0.01};
    assert_false(bsp_brush_contains(e, &pool, on_slope_free, 0));
    assert_true(bsp_brush_contains(e, &pool, on_slope_hit, 0));
    bsp_brush_free(e);
    bsp_brush_free(b);
    bsp_plane_pool_free(&pool);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

/* Separating axes between the box [p + mins, p + maxs] and the brush:
 * box axes, brush face normals, brush edges x axes. Returns 1 when they
 * overlap; *margin is the smallest penetration (overlap) or the largest
 * separation (apart), both >= 0. */
static int bsp_sat_overlap(const bsp_brush *b, const bsp_plane_pool *pool, const double mins[3],
                           const double maxs[3], const double p[3], double *margin)
{
    double verts[256][3];
    int nv = bsp_brush_vertices(b, verts, 256);
    assert_true(nv <= 256);
    double axes[512][3];
    int na = 0;
    for (int a = 0; a < 3; a++) {
        axes[na][0] = axes[na][1] = axes[na][2] = 0;
        axes[na++][a] = 1;
    }
    for (int i = 0; i < b->num_sides && na < 512; i++)
        memcpy(axes[na++], pool->planes[b->sides[i].plane].normal, sizeof(double[3]));
    for (int i = 0; i < b->num_sides; i++) {
        const bsp_winding *w = b->sides[i].winding;
        for (int j = 0; j < w->num_points; j++) {
            double e[3];
            bsp_sub3(w->points[(j + 1) % w->num_points], w->points[j], e);
            for (int a = 0; a < 3 && na < 512; a++) {
                double axis[3] = {0, 0, 0}, c[3];
                axis[a] = 1;
                bsp_cross3(e, axis, c);
                if (bsp_normalize3(c) > 1e-9)
                    memcpy(axes[na++], c, sizeof c);
            }
        }
    }
    double best_sep = -HUGE_VAL;
    for (int i = 0; i < na; i++) {
        const double *n = axes[i];
        double bmin = HUGE_VAL, bmax = -HUGE_VAL;
        for (int k = 0; k < nv; k++) {
            double d = bsp_dot3(verts[k], n);
            bmin = d < bmin ? d : bmin;
            bmax = d > bmax ? d : bmax;
        }
        double c = bsp_dot3(p, n), lo = c, hi = c;
        for (int k = 0; k < 3; k++) {
            lo += n[k] * (n[k] > 0 ? mins[k] : maxs[k]);
            hi += n[k] * (n[k] > 0 ? maxs[k] : mins[k]);
        }
        double sep = fmax(bmin - hi, lo - bmax);
        if (sep > best_sep)
            best_sep = sep;
    }
    *margin = fabs(best_sep);
    return best_sep < 0;
}

/* A random convex brush: a box of random size, rotated at random (or kept
 * axial), cut by up to four random planes through its inside. */
static bsp_brush *bsp_random_brush(bsp_test_rng *r, bsp_plane_pool *pool)
{
    for (;;) {
        bsp_dplane planes[10];
        int n = 0;
        double half[3], c[3];
        for (int k = 0; k < 3; k++) {
            half[k] = bsp_test_rng_uniform(r, 2, 48);
            c[k] = bsp_test_rng_uniform(r, -32, 32);
        }
        /* Rotation from a random unit quaternion (identity one time in four). */
        double q[4] = {1, 0, 0, 0};
        if (bsp_test_rng_int(r, 0, 3)) {
            double len = 0;
            for (int k = 0; k < 4; k++) {
                q[k] = bsp_test_rng_uniform(r, -1, 1);
                len += q[k] * q[k];
            }
            len = sqrt(len);
            for (int k = 0; k < 4; k++)
                q[k] /= len;
        }
        double m[3][3] = {
            {1 - 2 * (q[2] * q[2] + q[3] * q[3]), 2 * (q[1] * q[2] - q[0] * q[3]), 2 * (q[1] * q[3] + q[0] * q[2])},
            {2 * (q[1] * q[2] + q[0] * q[3]), 1 - 2 * (q[1] * q[1] + q[3] * q[3]), 2 * (q[2] * q[3] - q[0] * q[1])},
            {2 * (q[1] * q[3] - q[0] * q[2]), 2 * (q[2] * q[3] + q[0] * q[1]), 1 - 2 * (q[1] * q[1] + q[2] * q[2])}};
        for (int a = 0; a < 3; a++)
            for (int s = -1; s <= 1; s += 2) {
                double nn[3] = {s * m[0][a], s * m[1][a], s * m[2][a]};
                planes[n] = (bsp_dplane){{nn[0], nn[1], nn[2]}, bsp_dot3(nn, c) + half[a]};
                n++;
            }
        int cuts = bsp_test_rng_int(r, 0, 4);
        for (int i = 0; i < cuts; i++) {
            double nn[3];
            do {
                for (int k = 0; k < 3; k++)
                    nn[k] = bsp_test_rng_uniform(r, -1, 1);
            } while (bsp_normalize3(nn) < 0.1);
            double reach = fabs(nn[0]) * half[0] + fabs(nn[1]) * half[1] + fabs(nn[2]) * half[2];
            planes[n++] = (bsp_dplane){{nn[0], nn[1], nn[2]},
                                       bsp_dot3(nn, c) + bsp_test_rng_uniform(r, 0.2, 0.9) * reach};
        }
        bsp_brush *b;
        int defect;
        assert_int_equal(bsp_brush_from_planes(planes, n, BSP_CONTENTS_SOLID, pool, &b, &defect), BSP_OK);
        if (b)
            return b;
    }
}

static void test_expand_property_matches_separating_axes(void **state)
{
    (void)state;
    const uint64_t seeds[3] = {1, 20240607, 977};
    for (int si = 0; si < 3; si++) {
        bsp_test_rng r;
        bsp_test_rng_seed(&r, seeds[si]);
        bsp_plane_pool pool;
        bsp_plane_pool_init(&pool);
        long checked = 0, inside = 0;
        for (int trial = 0; trial < 120; trial++) {
            bsp_brush *b = bsp_random_brush(&r, &pool);
            double mins[3], maxs[3];
            int kind = bsp_test_rng_int(&r, 0, 5);
            for (int k = 0; k < 3; k++) {
                if (kind == 0) { /* point */
                    mins[k] = maxs[k] = 0;
                } else if (kind == 1) { /* Quake's player hull */
                    mins[k] = k == 2 ? -24 : -16;
                    maxs[k] = k == 2 ? 32 : 16;
                } else { /* any box, not necessarily around the origin */
                    mins[k] = bsp_test_rng_uniform(&r, -40, 10);
                    maxs[k] = mins[k] + bsp_test_rng_uniform(&r, 0, 60);
                }
            }
            bsp_brush *e;
            assert_int_equal(bsp_brush_expand(b, mins, maxs, &pool, &e), BSP_OK);
            assert_non_null(e);
            for (int i = 0; i < 200; i++) {
                double p[3];
                for (int k = 0; k < 3; k++)
                    p[k] = bsp_test_rng_uniform(&r, e->mins[k] - 4, e->maxs[k] + 4);
                /* Inside the expanded brush, and how far from its boundary. */
                double worst = -HUGE_VAL, least = HUGE_VAL;
                for (int j = 0; j < e->num_sides; j++) {
                    const bsp_dplane *pl = &pool.planes[e->sides[j].plane];
                    double d = bsp_dot3(p, pl->normal) - pl->dist;
                    worst = d > worst ? d : worst;
                    least = fabs(d) < least ? fabs(d) : least;
                }
                int in_e = worst < 0;
                double em = in_e ? least : worst;
                double sm;
                int in_s = bsp_sat_overlap(b, &pool, mins, maxs, p, &sm);
                if (em < 1e-3 || sm < 1e-3)
                    continue;
                if (in_e != in_s)
                    fail_msg("seed %llu trial %d: point (%.17g %.17g %.17g) box (%g %g %g)-(%g %g %g): "
                             "expanded says %d, separating axes %d (margins %g %g)",
                             (unsigned long long)seeds[si], trial, p[0], p[1], p[2], mins[0], mins[1],
                             mins[2], maxs[0], maxs[1], maxs[2], in_e, in_s, em, sm);
                checked++;
                inside += in_e;
            }
            bsp_brush_free(e);
            bsp_brush_free(b);
        }
        /* Both answers occur often enough for the test to mean something. */
        assert_true(checked > 20000);
        assert_true(inside > checked / 5 && inside < checked * 4 / 5);
        bsp_plane_pool_free(&pool);
    }
}

static void test_expand_allocation_failures(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 5);
    bsp_plane_pool pool;
    bsp_plane_pool_init(&pool);
    bsp_brush *b = bsp_random_brush(&r, &pool);
    const double mins[3] = {-16, -16, -24}, maxs[3] = {16, 16, 32};
    for (long k = 0;; k++) {
        bsp_test_counter_fail_after(k);
        bsp_brush *e;
        int st = bsp_brush_expand(b, mins, maxs, &pool, &e);
        bsp_test_counter_fail_after(-1);
        if (st == BSP_OK) {
            bsp_brush_free(e);
            break;
        }
        assert_int_equal(st, BSP_ERR_NOMEM);
        assert_null(e);
    }
    bsp_brush_free(b);
    bsp_plane_pool_free(&pool);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plane_from_points_follows_qbsp),
        cmocka_unit_test(test_plane_snapping),
        cmocka_unit_test(test_plane_pool_shares_indices),
        cmocka_unit_test(test_plane_pool_faces_share_planes),
        cmocka_unit_test(test_plane_pool_find_face_matches_scan),
        cmocka_unit_test(test_plane_pool_find_face_far),
        cmocka_unit_test(test_winding_split_areas),
        cmocka_unit_test(test_brush_box_windings),
        cmocka_unit_test(test_brush_slanted_and_rotated),
        cmocka_unit_test(test_brush_degenerate_and_unbounded),
        cmocka_unit_test(test_contents_rules),
        cmocka_unit_test(test_brush_split),
        cmocka_unit_test(test_brush_split_pieces_are_closed),
        cmocka_unit_test(test_expand_axial_box_sign_convention),
        cmocka_unit_test(test_expand_property_matches_separating_axes),
        cmocka_unit_test(test_expand_allocation_failures),
    };
    return cmocka_run_group_tests_name("brush", tests, NULL, NULL);
}
