/* Back-to-front draw order (src/runtime/draworder.c).
 *
 * "Behind", made testable two ways:
 * - by the tree's planes: two leaves are separated by the plane of the
 *   node where their root paths part; the one on the far side from the eye
 *   is behind. An object counts as its home leaf, but only against a plane
 *   its sphere lies wholly on one side of (FAQ 1.15's caveat). Two disjoint
 *   spheres in one leaf are separated by their radical plane.
 * - by rays from the eye, independent of the tree walk: along a ray, a leaf
 *   or a sphere that the ray meets first is in front of one it meets later
 *   (convex cells and spheres are met once each), so it must be drawn
 *   later. Objects crossing a plane are left out here.
 * No item may be drawn after one that it is behind. */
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
#include "levelgen.h"
#include "synthtree.h"
#include "testutil.h"
#include "world.h"

static bsp_world *new_world(const bsp_model *m)
{
    bsp_error err;
    bsp_world *w = bsp_world_create(m, &m->hulls[0], &err);
    if (!w)
        fail_msg("bsp_world_create: %s", err.message);
    return w;
}

static float plane_dist(const bsp_model *m, int32_t plane, const float p[3])
{
    const bsp_plane *pl = &m->planes[plane];
    return pl->normal[0] * p[0] + pl->normal[1] * p[1] + pl->normal[2] * p[2] - pl->dist;
}

/* ---- small exact cases ----------------------------------------------------- */

static void test_one_plane(void **state)
{
    (void)state;
    bsp_model *m = bsp_synth_one_plane(); /* x >= 0 empty (leaf 0), else solid (leaf 1) */
    assert_non_null(m);
    bsp_world *w = new_world(m);
    const float a[3] = {2, 0, 0}, b[3] = {8, 0, 0}, c[3] = {3, 0, 0}, d[3] = {-3, 0, 0};
    assert_int_equal(bsp_world_insert(w, 100, a, 1), BSP_OK);
    assert_int_equal(bsp_world_insert(w, 101, b, 1), BSP_OK);
    assert_int_equal(bsp_world_insert(w, 102, c, 0), BSP_OK);
    assert_int_equal(bsp_world_insert(w, 103, d, 1), BSP_OK);
    bsp_draw_item it[8];
    const float eye[3] = {5, 0, 0};
    bsp_world_count n = bsp_world_draw_order(w, eye, it, 8);
    assert_int_equal(n.status, BSP_OK);
    assert_int_equal(n.total, 6);
    assert_int_equal(n.written, 6);
    /* back (solid) leaf first, its object, then the eye's leaf: a and b
     * have equal power 8 (insertion order), c power 4 */
    assert_int_equal(it[0].kind, BSP_DRAW_LEAF);
    assert_int_equal(it[0].leaf, 1);
    assert_int_equal(it[0].contents, BSP_CONTENTS_SOLID);
    assert_int_equal(it[0].id, BSP_WORLD_NO_ID);
    assert_int_equal(it[0].object, BSP_WORLD_NO_ID);
    assert_true(it[0].power == 0.0f);
    assert_int_equal(it[1].kind, BSP_DRAW_OBJECT);
    assert_int_equal(it[1].id, 103);
    assert_int_equal(it[1].object, 3);
    assert_int_equal(it[1].leaf, 1);
    assert_int_equal(it[1].contents, BSP_CONTENTS_SOLID);
    assert_true(it[1].power == 63.0f);
    assert_int_equal(it[2].kind, BSP_DRAW_LEAF);
    assert_int_equal(it[2].leaf, 0);
    assert_int_equal(it[2].contents, BSP_CONTENTS_EMPTY);
    assert_int_equal(it[3].id, 100);
    assert_int_equal(it[4].id, 101);
    assert_int_equal(it[5].id, 102);
    assert_true(it[3].power == 8.0f && it[4].power == 8.0f && it[5].power == 4.0f);

    /* from the solid side the empty leaf comes first; on the plane counts as front */
    const float behind[3] = {-10, 0, 0}, on[3] = {0, 5, 5};
    n = bsp_world_draw_order(w, behind, it, 8);
    assert_int_equal(it[0].leaf, 0);
    assert_int_equal(it[1].id, 101); /* power 323 */
    assert_int_equal(it[2].id, 102); /* 169 */
    assert_int_equal(it[3].id, 100); /* 143 */
    n = bsp_world_draw_order(w, on, it, 8);
    assert_int_equal(it[0].leaf, 1);
    bsp_world_free(w);
    bsp_model_free(m);
}

static void test_single_leaf(void **state)
{
    (void)state;
    bsp_model *m = bsp_synth_one_leaf(BSP_CONTENTS_SOLID);
    assert_non_null(m);
    bsp_world *w = new_world(m);
    const float a[3] = {0, 0, 0}, b[3] = {10, 0, 0}, eye[3] = {1, 0, 0};
    bsp_draw_item it[4];
    bsp_world_count n = bsp_world_draw_order(w, eye, it, 4);
    assert_int_equal(n.total, 1);
    assert_int_equal(it[0].leaf, -1);
    assert_int_equal(it[0].contents, BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_world_insert(w, 1, a, 2), BSP_OK);
    assert_int_equal(bsp_world_insert(w, 2, b, 1), BSP_OK);
    n = bsp_world_draw_order(w, eye, it, 4);
    assert_int_equal(n.total, 3);
    assert_int_equal(it[1].id, 2); /* power 80 */
    assert_int_equal(it[2].id, 1); /* power -3: the eye is inside */
    assert_true(it[2].power == -3.0f);
    assert_int_equal(it[1].leaf, -1);
    bsp_world_free(w);
    bsp_model_free(m);
}

static void test_checks_input(void **state)
{
    (void)state;
    bsp_model *m = bsp_synth_one_plane();
    assert_non_null(m);
    bsp_world *w = new_world(m);
    const float eye[3] = {1, 2, 3}, bad[3] = {1, NAN, 3};
    bsp_draw_item it[2];
    assert_int_equal(bsp_world_draw_order(NULL, eye, it, 2).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_draw_order(w, NULL, it, 2).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_draw_order(w, eye, NULL, 2).status, BSP_ERR_ARGUMENT);
    bsp_world_count n = bsp_world_draw_order(w, bad, it, 2);
    assert_int_equal(n.status, BSP_ERR_NONFINITE);
    assert_int_equal(n.total, 0);
    n = bsp_world_draw_order(w, eye, NULL, 0);
    assert_int_equal(n.status, BSP_OK);
    assert_int_equal(n.total, 2);
    assert_int_equal(n.written, 0);
    bsp_world_free(w);
    bsp_model_free(m);
}

/* ---- random scenes ---------------------------------------------------------------- */

typedef struct tree_info {
    const bsp_model *m;
    int32_t *parent;  /* per node: parent * 2 + side, -1 root */
    int32_t *depth;   /* per node */
    int32_t *leaves;  /* every leaf id of the hull */
    size_t num_leaves;
} tree_info;

static void tree_info_make(tree_info *t, const bsp_model *m, int32_t root)
{
    t->m = m;
    t->parent = malloc((m->num_nodes + 1) * sizeof *t->parent);
    t->depth = malloc((m->num_nodes + 1) * sizeof *t->depth);
    t->leaves = malloc((2 * m->num_nodes + 1) * sizeof *t->leaves);
    t->num_leaves = 0;
    int32_t *stack = malloc((m->num_nodes + 1) * sizeof *stack);
    size_t sp = 0;
    t->parent[root] = -1;
    t->depth[root] = 0;
    stack[sp++] = root;
    while (sp > 0) {
        int32_t n = stack[--sp];
        for (int s = 0; s < 2; s++) {
            int32_t c = m->nodes[n].child[s];
            if (c < 0) {
                t->leaves[t->num_leaves++] = n * 2 + s;
                continue;
            }
            t->parent[c] = n * 2 + s;
            t->depth[c] = t->depth[n] + 1;
            stack[sp++] = c;
        }
    }
    free(stack);
}

static void tree_info_free(tree_info *t)
{
    free(t->parent);
    free(t->depth);
    free(t->leaves);
}

/* The node where the root paths of two different leaves part, and the
 * side of it each lies on. */
static int32_t tree_split(const tree_info *t, int32_t la, int32_t lb, int *sa, int *sb)
{
    int32_t a = la, b = lb; /* slots: node * 2 + side */
    while (t->depth[a >> 1] > t->depth[b >> 1])
        a = t->parent[a >> 1];
    while (t->depth[b >> 1] > t->depth[a >> 1])
        b = t->parent[b >> 1];
    while ((a >> 1) != (b >> 1)) {
        a = t->parent[a >> 1];
        b = t->parent[b >> 1];
    }
    *sa = a & 1;
    *sb = b & 1;
    return a >> 1;
}

/* Leaf of p, and the smallest |distance| to a plane on its path. */
static int32_t classify(const bsp_model *m, int32_t root, const float p[3], float *margin)
{
    int32_t n = root, leaf = -1;
    *margin = INFINITY;
    while (n >= 0) {
        float d = plane_dist(m, m->nodes[n].plane, p);
        if (fabsf(d) < *margin)
            *margin = fabsf(d);
        int s = d >= 0 ? 0 : 1;
        leaf = n * 2 + s;
        n = m->nodes[n].child[s];
    }
    return leaf;
}

/* Is the sphere wholly on `side` of the plane? */
static int sphere_on_side(const bsp_model *m, int32_t node, int side, const float c[3], float r)
{
    float d = plane_dist(m, m->nodes[node].plane, c);
    return side == 0 ? d - r >= 0 : d + r < 0;
}

static double power(const float c[3], float r, const float eye[3])
{
    return bsp_world_dist2(c, eye) - (double)r * r;
}

typedef struct check_ctx {
    const bsp_model *m;
    const tree_info *t;
    bsp_world *w;
    const float *eye;
    const bsp_draw_item *items;
    size_t n;
    size_t *leaf_pos;   /* by index in t->leaves */
    size_t *object_pos; /* by object index */
    uint64_t seed;
} check_ctx;

static size_t leaf_index(const tree_info *t, int32_t leaf)
{
    for (size_t i = 0; i < t->num_leaves; i++)
        if (t->leaves[i] == leaf)
            return i;
    fail_msg("leaf %d is not in the hull", leaf);
    return 0;
}

/* Every leaf and object exactly once; objects right after their leaf. */
static void check_structure(check_ctx *c)
{
    size_t nobj = bsp_world_get_info(c->w).num_objects;
    assert_int_equal(c->n, c->t->num_leaves + nobj);
    for (size_t i = 0; i < c->t->num_leaves; i++)
        c->leaf_pos[i] = SIZE_MAX;
    for (size_t i = 0; i < nobj; i++)
        c->object_pos[i] = SIZE_MAX;
    int32_t current = INT32_MIN;
    for (size_t i = 0; i < c->n; i++) {
        const bsp_draw_item *it = &c->items[i];
        if (it->kind == BSP_DRAW_LEAF) {
            size_t li = leaf_index(c->t, it->leaf);
            assert_int_equal(c->leaf_pos[li], SIZE_MAX);
            c->leaf_pos[li] = i;
            current = it->leaf;
            int32_t contents = c->m->nodes[it->leaf >> 1].child[it->leaf & 1];
            assert_int_equal(it->contents, contents);
            continue;
        }
        assert_int_equal(it->kind, BSP_DRAW_OBJECT);
        assert_true(it->object < nobj);
        assert_int_equal(c->object_pos[it->object], SIZE_MAX);
        c->object_pos[it->object] = i;
        bsp_world_object o = bsp_world_get_object(c->w, it->object);
        assert_int_equal(it->id, o.id);
        assert_int_equal(it->leaf, o.leaf);
        assert_int_equal(it->leaf, current);
        assert_int_equal(it->contents, o.contents);
        assert_true(it->power == (float)power(o.center, o.radius, c->eye));
        float margin;
        assert_int_equal(classify(c->m, c->w->root, o.center, &margin), o.leaf);
    }
}

/* An item's leaf and sphere (radius < 0 for a leaf). */
static int32_t item_place(const check_ctx *c, size_t i, float center[3], float *radius)
{
    const bsp_draw_item *it = &c->items[i];
    *radius = -1;
    center[0] = center[1] = center[2] = 0;
    if (it->kind == BSP_DRAW_OBJECT) {
        bsp_world_object o = bsp_world_get_object(c->w, it->object);
        memcpy(center, o.center, sizeof o.center);
        *radius = o.radius;
    }
    return it->leaf;
}

static void check_tree_planes(const check_ctx *c)
{
    for (size_t i = 0; i < c->n; i++) {
        float ci[3], ri;
        int32_t li = item_place(c, i, ci, &ri);
        for (size_t j = i + 1; j < c->n; j++) {
            float cj[3], rj;
            int32_t lj = item_place(c, j, cj, &rj);
            if (li == lj) {
                /* two objects in one leaf: radical plane of disjoint spheres */
                if (ri < 0 || rj < 0 || bsp_world_spheres_overlap(ci, ri, cj, rj))
                    continue;
                if (power(ci, ri, c->eye) < power(cj, rj, c->eye))
                    fail_msg("seed %llu: object item %zu drawn before %zu, which it hides",
                             (unsigned long long)c->seed, i, j);
                continue;
            }
            int si, sj;
            int32_t k = tree_split(c->t, li, lj, &si, &sj);
            if (ri >= 0 && !sphere_on_side(c->m, k, si, ci, ri))
                continue;
            if (rj >= 0 && !sphere_on_side(c->m, k, sj, cj, rj))
                continue;
            int eye_side = plane_dist(c->m, c->m->nodes[k].plane, c->eye) >= 0 ? 0 : 1;
            if (si == eye_side && sj != eye_side)
                fail_msg("seed %llu: item %zu (leaf %d) is in front of item %zu (leaf %d) across "
                         "node %d but drawn first",
                         (unsigned long long)c->seed, i, li, j, lj, k);
        }
    }
}

/* Ray entry/exit of a sphere; 0 when the ray misses it. */
static int ray_sphere(const float eye[3], const double dir[3], const float c[3], float r, double *t0,
                      double *t1)
{
    double m[3] = {(double)eye[0] - c[0], (double)eye[1] - c[1], (double)eye[2] - c[2]};
    double b = m[0] * dir[0] + m[1] * dir[1] + m[2] * dir[2];
    double cc = m[0] * m[0] + m[1] * m[1] + m[2] * m[2] - (double)r * r;
    double disc = b * b - cc;
    if (disc <= 0)
        return 0;
    *t0 = -b - sqrt(disc);
    *t1 = -b + sqrt(disc);
    return *t1 > 0;
}

static void check_rays(const check_ctx *c, bsp_test_rng *rng, int rays, double extent)
{
    size_t nobj = bsp_world_get_info(c->w).num_objects;
    size_t maxs = 4096;
    size_t *seen_leaf = malloc(maxs * sizeof *seen_leaf);
    double *seen_t = malloc(maxs * sizeof *seen_t);
    for (int r = 0; r < rays; r++) {
        double dir[3], len;
        do {
            for (int k = 0; k < 3; k++)
                dir[k] = bsp_test_rng_uniform(rng, -1, 1);
            len = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
        } while (len < 0.1 || len > 1);
        for (int k = 0; k < 3; k++)
            dir[k] /= len;
        /* leaves in the order the ray meets them */
        size_t ns = 0;
        int32_t last = INT32_MIN;
        double tmax = 4 * extent;
        for (double t = 0.25; t < tmax && ns < maxs; t += 2.0) {
            float p[3];
            for (int k = 0; k < 3; k++)
                p[k] = (float)(c->eye[k] + t * dir[k]);
            float margin;
            int32_t leaf = classify(c->m, c->w->root, p, &margin);
            if (margin < 0.01f || leaf == last)
                continue;
            last = leaf;
            size_t li = leaf_index(c->t, leaf);
            for (size_t s = 0; s < ns; s++)
                if (seen_leaf[s] == li)
                    fail_msg("seed %llu ray %d: leaf %d met twice", (unsigned long long)c->seed, r,
                             leaf);
            seen_leaf[ns] = li;
            seen_t[ns++] = t;
        }
        for (size_t a = 0; a < ns; a++)
            for (size_t b = a + 1; b < ns; b++)
                if (c->leaf_pos[seen_leaf[a]] < c->leaf_pos[seen_leaf[b]])
                    fail_msg("seed %llu ray %d: leaf %d (met at %g) drawn before leaf %d (met at %g)",
                             (unsigned long long)c->seed, r, c->t->leaves[seen_leaf[a]], seen_t[a],
                             c->t->leaves[seen_leaf[b]], seen_t[b]);
        /* objects that lie inside their leaf, against the leaves and each other */
        for (size_t i = 0; i < nobj; i++) {
            bsp_world_object oi = bsp_world_get_object(c->w, i);
            double a0, a1;
            if (oi.num_leaves != 1 || !ray_sphere(c->eye, dir, oi.center, oi.radius, &a0, &a1) ||
                a0 <= 0)
                continue;
            size_t pi = c->object_pos[i];
            for (size_t s = 0; s < ns; s++) {
                if (c->t->leaves[seen_leaf[s]] == oi.leaf)
                    continue;
                size_t pl = c->leaf_pos[seen_leaf[s]];
                if ((seen_t[s] < a0 && pl < pi) || (seen_t[s] > a1 && pl > pi))
                    fail_msg("seed %llu ray %d: object %zu [%g, %g] and leaf %d at %g misordered",
                             (unsigned long long)c->seed, r, i, a0, a1, c->t->leaves[seen_leaf[s]],
                             seen_t[s]);
            }
            for (size_t j = 0; j < nobj; j++) {
                bsp_world_object oj = bsp_world_get_object(c->w, j);
                double b0, b1;
                if (j == i || oj.num_leaves != 1 ||
                    bsp_world_spheres_overlap(oi.center, oi.radius, oj.center, oj.radius) ||
                    !ray_sphere(c->eye, dir, oj.center, oj.radius, &b0, &b1) || b0 <= 0)
                    continue;
                if (a0 < b0 && pi < c->object_pos[j])
                    fail_msg("seed %llu ray %d: object %zu (met at %g) drawn before object %zu (%g)",
                             (unsigned long long)c->seed, r, i, a0, j, b0);
            }
        }
    }
    free(seen_leaf);
    free(seen_t);
}

/* Objects and eyes at random in [-1.05, 1.05] * extent (eyes 1.2), checked
 * every way above. */
static void run_scene_on(bsp_model *m, double extent, uint64_t seed, size_t nobj, int eyes, int rays)
{
    bsp_world *w = new_world(m);
    /* every leaf a cell, and small cells */
    static const float cut_sizes[2] = {0.0f, 200.0f};
    bsp_world *cut[2];
    for (int k = 0; k < 2; k++) {
        bsp_error err;
        cut[k] = bsp_world_create_cells(m, &m->hulls[0], cut_sizes[k], &err);
        assert_non_null(cut[k]);
    }
    tree_info t;
    tree_info_make(&t, m, m->hulls[0].root);
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed * 31 + 7);
    for (size_t i = 0; i < nobj; i++) {
        float c[3];
        for (int k = 0; k < 3; k++)
            c[k] = (float)bsp_test_rng_uniform(&rng, -1.05 * extent, 1.05 * extent);
        float r = (float)(i % 10 == 0 ? bsp_test_rng_uniform(&rng, 0, 200)
                                      : bsp_test_rng_uniform(&rng, 0, 25));
        assert_int_equal(bsp_world_insert(w, (uint32_t)(1000 + i), c, r), BSP_OK);
        for (int k = 0; k < 2; k++)
            assert_int_equal(bsp_world_insert(cut[k], (uint32_t)(1000 + i), c, r), BSP_OK);
    }
    size_t total = t.num_leaves + nobj;
    bsp_draw_item *items = malloc(total * sizeof *items);
    bsp_draw_item *part = malloc(total * sizeof *part);
    check_ctx c = {m, &t, w, NULL, items, total, malloc(t.num_leaves * sizeof(size_t)),
                   malloc((nobj + 1) * sizeof(size_t)), seed};
    for (int e = 0; e < eyes; e++) {
        float eye[3];
        for (int k = 0; k < 3; k++)
            eye[k] = (float)bsp_test_rng_uniform(&rng, -1.2 * extent, 1.2 * extent);
        bsp_world_count n = bsp_world_draw_order(w, eye, items, total);
        assert_int_equal(n.status, BSP_OK);
        assert_int_equal(n.total, total);
        assert_int_equal(n.written, total);
        /* the same order whatever the world's cells (world.h) */
        for (int k = 0; k < 2; k++) {
            bsp_world_count h = bsp_world_draw_order(cut[k], eye, part, total);
            assert_int_equal(h.written, total);
            if (memcmp(part, items, total * sizeof *part) != 0)
                fail_msg("seed %llu: draw order with cells of %g differs", (unsigned long long)seed,
                         (double)cut_sizes[k]);
        }
        c.eye = eye;
        check_structure(&c);
        check_tree_planes(&c);
        check_rays(&c, &rng, rays, extent);
        /* a short out gets the same first items, cut anywhere */
        for (size_t cap = 0; cap < total; cap += 1 + cap / 8) {
            bsp_world_count h = bsp_world_draw_order(w, eye, part, cap);
            assert_int_equal(h.total, total);
            assert_int_equal(h.written, cap);
            if (cap && memcmp(part, items, cap * sizeof *part) != 0)
                fail_msg("seed %llu: cap %zu changes the order", (unsigned long long)seed, cap);
        }
    }
    free(c.leaf_pos);
    free(c.object_pos);
    free(items);
    free(part);
    tree_info_free(&t);
    bsp_world_free(w);
    for (int k = 0; k < 2; k++)
        bsp_world_free(cut[k]);
}

static void run_scene(uint64_t seed, int splits, size_t nobj, int eyes, int rays)
{
    bsp_synth_options so = bsp_synth_defaults();
    so.num_splits = splits;
    so.oblique_fraction = 0.3;
    bsp_model *m = bsp_synth_model(seed, &so);
    assert_non_null(m);
    run_scene_on(m, so.extent, seed, nobj, eyes, rays);
    bsp_model_free(m);
}

static void test_random_scenes_are_painter_orders(void **state)
{
    (void)state;
    for (uint64_t seed = 1; seed <= 6; seed++)
        run_scene(seed, 40 + (int)seed * 30, 60 + seed * 30, 3, 40);
    /* crowded leaves */
    run_scene(77, 10, 400, 2, 30);
}

/* The same on compiled levels (point hull, the one faces are drawn in). */
static void test_compiled_levels_are_painter_orders(void **state)
{
    (void)state;
    for (uint64_t seed = 1; seed <= 3; seed++) {
        bsp_levelgen_options lo = bsp_levelgen_defaults();
        lo.num_brushes = 40;
        size_t len;
        char *text = bsp_levelgen(seed + 40, &lo, &len);
        assert_non_null(text);
        bsp_error err;
        bsp_model *m = bsp_compile_map(text, len, NULL, &err);
        free(text);
        if (!m)
            fail_msg("seed %llu: %s", (unsigned long long)seed, err.message);
        run_scene_on(m, lo.extent, seed, 150, 3, 30);
        bsp_model_free(m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_one_plane),
        cmocka_unit_test(test_single_leaf),
        cmocka_unit_test(test_checks_input),
        cmocka_unit_test(test_random_scenes_are_painter_orders),
        cmocka_unit_test(test_compiled_levels_are_painter_orders),
    };
    return cmocka_run_group_tests_name("draworder", tests, NULL, NULL);
}
