/* The dynamic world (src/runtime/world.c): insertion, frames, pairs, sphere
 * queries, traces, submodels, contents, memory. */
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
#include "mem.h"
#include "synthtree.h"
#include "testutil.h"
#include "world.h"


/* Hand-assembled arrays for create's own checks (no qnodes: such a model
 * never gets past create). */
static const bsp_plane one_planes[1] = {{{1, 0, 0}, 0}};
static const uint8_t one_types[1] = {BSP_PLANE_X};
static const bsp_submodel one_subs[1] = {{{-1, -1, -1}, {1, 1, 1}, {0, 0, 0}, 0}};

/* Built models: x >= 0 empty (leaf 0), x < 0 solid (leaf 1); one leaf. */
static bsp_model *one_plane(void)
{
    bsp_model *m = bsp_synth_one_plane();
    assert_non_null(m);
    return m;
}

static bsp_model *one_leaf(void)
{
    bsp_model *m = bsp_synth_one_leaf(BSP_CONTENTS_EMPTY);
    assert_non_null(m);
    return m;
}

/* The cell size of the worlds new_world makes (world.h); the tests of
 * results run at several. */
static float test_cell_size = BSP_WORLD_CELL_SIZE;

static bsp_world *new_world(const bsp_model *m, int hull)
{
    bsp_error err;
    bsp_world *w = bsp_world_create_cells(m, &m->hulls[hull], test_cell_size, &err);
    if (!w)
        fail_msg("bsp_world_create: %s", err.message);
    return w;
}

/* ---- random scenes ---------------------------------------------------------- */

typedef struct scene_obj {
    float c[3];
    float r;
} scene_obj;

/* Centers spread a little beyond the room (outside is solid), radii mostly
 * small with some large ones that straddle many planes. */
static void random_scene(bsp_test_rng *rng, scene_obj *o, size_t n, double extent, double rmax)
{
    for (size_t i = 0; i < n; i++) {
        for (int k = 0; k < 3; k++)
            o[i].c[k] = (float)bsp_test_rng_uniform(rng, -1.1 * extent, 1.1 * extent);
        double u = bsp_test_rng_uniform(rng, 0, 1);
        o[i].r = (float)(u < 0.05 ? bsp_test_rng_uniform(rng, 0, 8 * rmax)
                         : u < 0.1 ? 0.0
                                   : bsp_test_rng_uniform(rng, 0, rmax));
    }
}

static void insert_scene(bsp_world *w, const scene_obj *o, size_t n)
{
    for (size_t i = 0; i < n; i++)
        assert_int_equal(bsp_world_insert(w, (uint32_t)i, o[i].c, o[i].r), BSP_OK);
}

/* The same through bsp_world_insert_many. */
static void insert_scene_many(bsp_world *w, const scene_obj *o, size_t n)
{
    uint32_t *ids = malloc(n * sizeof *ids);
    float *xyz = malloc(3 * n * sizeof *xyz), *radii = malloc(n * sizeof *radii);
    for (size_t i = 0; i < n; i++) {
        ids[i] = (uint32_t)i;
        memcpy(&xyz[3 * i], o[i].c, sizeof o[i].c);
        radii[i] = o[i].r;
    }
    size_t done;
    assert_int_equal(bsp_world_insert_many(w, ids, xyz, radii, n, &done), BSP_OK);
    assert_int_equal(done, n);
    free(ids);
    free(xyz);
    free(radii);
}

static int cmp_pair(const void *pa, const void *pb)
{
    const bsp_world_pair *a = pa, *b = pb;
    if (a->a != b->a)
        return a->a < b->a ? -1 : 1;
    if (a->b != b->b)
        return a->b < b->b ? -1 : 1;
    return 0;
}

static int cmp_u32(const void *pa, const void *pb)
{
    uint32_t a = *(const uint32_t *)pa, b = *(const uint32_t *)pb;
    return a < b ? -1 : a > b;
}

/* ---- creation ------------------------------------------------------------------ */

static void test_create_checks_arguments(void **state)
{
    (void)state;
    bsp_error err;
    bsp_model *m = one_plane(), *other = one_leaf();
    assert_null(bsp_world_create(NULL, bsp_model_hull(m, 0, 0), &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_world_create(m, NULL, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    /* a hull of another model */
    assert_null(bsp_world_create(m, bsp_model_hull(other, 0, 0), &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_non_null(strstr(err.message, "submodel 0"));
    /* a hull of the model's submodel 1 */
    bsp_model *door = bsp_test_compile_file("data/door.map");
    assert_non_null(door);
    assert_null(bsp_world_create(door, bsp_model_hull(door, 1, 0), &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_string_equal(err.message, "bsp_world_create: hull is not a submodel 0 hull of the model");
    bsp_model_free(door);
    /* a NULL err is fine */
    assert_null(bsp_world_create(NULL, NULL, NULL));
    bsp_world *w = bsp_world_create(m, bsp_model_hull(m, 0, 0), &err);
    assert_non_null(w);
    assert_int_equal(err.status, BSP_OK);
    bsp_world_free(w);
    bsp_model_free(m);
    bsp_model_free(other);
}

static void test_create_rejects_bad_trees(void **state)
{
    (void)state;
    bsp_error err;
    bsp_node nodes[3] = {{0, {1, BSP_CONTENTS_SOLID}}, {0, {BSP_CONTENTS_EMPTY, -9}}, {0, {-1, -1}}};
    bsp_hull hull = {0, {0, 0, 0}, {0, 0, 0}, 2};
    bsp_model m = {.num_planes = 1, .num_nodes = 3, .num_submodels = 1, .num_hulls = 1, .planes = one_planes,
                   .plane_types = one_types, .nodes = nodes, .hulls = &hull, .submodels = one_subs};
    assert_null(bsp_world_create(&m, &hull, &err));
    assert_int_equal(err.status, BSP_ERR_CONTENTS);

    nodes[1].child[1] = BSP_CONTENTS_EMPTY;
    nodes[1].child[0] = 0; /* back up the tree */
    assert_null(bsp_world_create(&m, &hull, &err));
    assert_int_equal(err.status, BSP_ERR_CHILD_ORDER);

    nodes[1].child[0] = 3; /* past the end */
    assert_null(bsp_world_create(&m, &hull, &err));
    assert_int_equal(err.status, BSP_ERR_NODE);

    nodes[1].child[0] = BSP_CONTENTS_EMPTY;
    nodes[1].plane = 1; /* one plane only */
    assert_null(bsp_world_create(&m, &hull, &err));
    assert_int_equal(err.status, BSP_ERR_NODE);

    nodes[1].plane = 0;
    hull.root = 5;
    assert_null(bsp_world_create(&m, &hull, &err));
    assert_int_equal(err.status, BSP_ERR_HULL);

    hull.root = -7;
    assert_null(bsp_world_create(&m, &hull, &err));
    assert_int_equal(err.status, BSP_ERR_CONTENTS);

    /* a sound tree, but assembled by hand without the packed nodes that
     * traces walk */
    hull.root = 0;
    assert_null(bsp_world_create(&m, &hull, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_non_null(strstr(err.message, "qnodes"));
}

static void test_create_rejects_too_deep(void **state)
{
    (void)state;
    enum { N = BSP_MAX_DEPTH + 1 };
    bsp_node nodes[N];
    for (int i = 0; i < N; i++) {
        nodes[i].plane = 0;
        nodes[i].child[0] = i + 1 < N ? i + 1 : BSP_CONTENTS_EMPTY;
        nodes[i].child[1] = BSP_CONTENTS_SOLID;
    }
    bsp_hull hull = {0, {0, 0, 0}, {0, 0, 0}, N};
    bsp_model hm = {.num_planes = 1, .num_nodes = N, .num_submodels = 1, .num_hulls = 1, .planes = one_planes,
                    .plane_types = one_types, .nodes = nodes, .hulls = &hull, .submodels = one_subs};
    bsp_error err;
    assert_null(bsp_world_create(&hm, &hull, &err));
    assert_int_equal(err.status, BSP_ERR_DEPTH);

    /* as deep as allowed: a chain of planes x >= i */
    bsp_dplane planes[N - 1];
    bsp_cnode chain[N - 1];
    for (int i = 0; i < N - 1; i++) {
        planes[i].normal[0] = 1;
        planes[i].normal[1] = planes[i].normal[2] = 0;
        planes[i].dist = -i;
        chain[i].plane = i;
        chain[i].child[0] = i + 1 < N - 1 ? i + 1 : BSP_CONTENTS_EMPTY;
        chain[i].child[1] = BSP_CONTENTS_SOLID;
    }
    bsp_model *m = bsp_synth_tree_model(planes, N - 1, chain, N - 1, 0, &err);
    if (!m)
        fail_msg("bsp_model_build: %s", err.message);
    bsp_world *w = new_world(m, 0);
    assert_int_equal(bsp_world_get_info(w).num_leaves, N);
    /* x = 0.25 crosses x >= 0 only: the walk reaches the deepest leaf */
    float p[3] = {0.25f, 0, 0};
    assert_int_equal(bsp_world_insert(w, 7, p, 0.5f), BSP_OK);
    bsp_world_object o = bsp_world_get_object(w, 0);
    assert_int_equal(o.leaf, (N - 2) * 2 + 0 + 2 * m->hulls[0].root);
    assert_int_equal(o.contents, BSP_CONTENTS_EMPTY);
    /* home, and the solid back of x >= 0 */
    assert_int_equal(o.num_leaves, 2);
    const float q[3] = {-5.5f, 0, 0};
    assert_int_equal(bsp_world_insert(w, 8, q, 300.0f), BSP_OK);
    assert_int_equal(bsp_world_get_object(w, 1).num_leaves, N);
    bsp_world_free(w);
    bsp_model_free(m);
}

/* ---- insertion ---------------------------------------------------------------------- */

static void test_insert_one_plane(void **state)
{
    (void)state;
    bsp_model *m = one_plane();
    bsp_world *w = new_world(m, 0);
    const float a[3] = {5, 0, 0}, b[3] = {0.5f, 0, 0}, c[3] = {-3, 0, 0}, d[3] = {0, 7, 7};
    assert_int_equal(bsp_world_insert(w, 10, a, 1), BSP_OK);
    assert_int_equal(bsp_world_insert(w, 11, b, 1), BSP_OK);
    assert_int_equal(bsp_world_insert(w, 12, c, 1), BSP_OK);
    assert_int_equal(bsp_world_insert(w, 13, d, 0), BSP_OK);

    bsp_world_object o = bsp_world_get_object(w, 0);
    assert_int_equal(o.status, BSP_OK);
    assert_int_equal(o.id, 10);
    assert_true(o.center[0] == 5.0f && o.radius == 1.0f);
    assert_int_equal(o.leaf, 0);
    assert_int_equal(o.contents, BSP_CONTENTS_EMPTY);
    assert_int_equal(o.flags, 0);
    assert_int_equal(o.num_leaves, 1);

    o = bsp_world_get_object(w, 1); /* crosses the plane */
    assert_int_equal(o.leaf, 0);
    assert_int_equal(o.flags, BSP_WORLD_OBJECT_STRADDLES);
    assert_int_equal(o.num_leaves, 2);

    o = bsp_world_get_object(w, 2); /* center in the solid back */
    assert_int_equal(o.leaf, 1);
    assert_int_equal(o.contents, BSP_CONTENTS_SOLID);
    assert_int_equal(o.flags, BSP_WORLD_OBJECT_IN_SOLID);
    assert_int_equal(o.num_leaves, 1);

    o = bsp_world_get_object(w, 3); /* a point on the plane: front, and the margin reaches back */
    assert_int_equal(o.leaf, 0);
    assert_int_equal(o.num_leaves, 2);

    o = bsp_world_get_object(w, 4);
    assert_int_equal(o.status, BSP_ERR_RANGE);
    assert_int_equal(o.id, 0);
    assert_int_equal(bsp_world_get_object(NULL, 0).status, BSP_ERR_ARGUMENT);

    /* the level is 2 units across: the root is the one cell */
    bsp_world_info info = bsp_world_get_info(w);
    assert_int_equal(info.frame, 0);
    assert_int_equal(info.num_objects, 4);
    assert_int_equal(info.num_references, 4);
    assert_int_equal(info.num_cells_used, 1);
    assert_int_equal(info.num_cells, 1);
    assert_int_equal(info.num_leaves, 2);
    assert_int_equal(info.num_submodels_placed, 0);
    assert_true(info.bytes > sizeof(bsp_world));
    /* cells of size 0: every leaf is a cell, the straddlers are in both */
    bsp_error err;
    bsp_world *wl = bsp_world_create_cells(m, &m->hulls[0], 0.0f, &err);
    assert_non_null(wl);
    assert_int_equal(bsp_world_insert(wl, 10, a, 1), BSP_OK);
    assert_int_equal(bsp_world_insert(wl, 11, b, 1), BSP_OK);
    assert_int_equal(bsp_world_insert(wl, 12, c, 1), BSP_OK);
    assert_int_equal(bsp_world_insert(wl, 13, d, 0), BSP_OK);
    info = bsp_world_get_info(wl);
    assert_int_equal(info.num_references, 6);
    assert_int_equal(info.num_cells_used, 2);
    assert_int_equal(info.num_cells, 2);
    for (size_t i = 0; i < 4; i++) {
        bsp_world_object x = bsp_world_get_object(w, i), y = bsp_world_get_object(wl, i);
        assert_memory_equal(&x, &y, sizeof x);
    }
    bsp_world_free(wl);

    /* b overlaps a (distance 4.5 > 2: no) and c (3.5 > 2: no); b and d: no */
    bsp_world_pair pairs[4];
    bsp_world_count n = bsp_world_pairs(w, pairs, 4);
    assert_int_equal(n.status, BSP_OK);
    assert_int_equal(n.total, 0);
    const float e[3] = {-0.5f, 0, 0};
    assert_int_equal(bsp_world_insert(w, 14, e, 0.25f), BSP_OK); /* solid side, touches b */
    n = bsp_world_pairs(w, pairs, 4);
    assert_int_equal(n.total, 1);
    assert_int_equal(n.written, 1);
    assert_int_equal(pairs[0].a, 11);
    assert_int_equal(pairs[0].b, 14);
    bsp_world_free(w);
    bsp_model_free(m);
}

static void test_insert_checks_input(void **state)
{
    (void)state;
    bsp_model *m = one_plane();
    bsp_world *w = new_world(m, 0);
    const float ok[3] = {1, 2, 3}, bad[3] = {1, NAN, 3}, inf[3] = {INFINITY, 0, 0};
    assert_int_equal(bsp_world_insert(NULL, 1, ok, 1), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_insert(w, 1, NULL, 1), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_insert(w, 1, bad, 1), BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_insert(w, 1, inf, 1), BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_insert(w, 1, ok, NAN), BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_insert(w, 1, ok, INFINITY), BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_insert(w, 1, ok, -1), BSP_ERR_RANGE);
    assert_int_equal(bsp_world_insert(w, BSP_WORLD_NO_ID, ok, 1), BSP_ERR_RANGE);
    assert_int_equal(bsp_world_get_info(w).num_objects, 0);
    assert_int_equal(bsp_world_insert(w, 0, ok, 0), BSP_OK);
    assert_int_equal(bsp_world_get_info(w).num_objects, 1);
    bsp_world_begin_frame(NULL);
    bsp_world_free(NULL);
    bsp_world_free(w);
    bsp_model_free(m);
}

static void test_single_leaf_hull(void **state)
{
    (void)state;
    bsp_model *m = one_leaf();
    bsp_world *w = new_world(m, 0);
    const float a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {10, 0, 0};
    assert_int_equal(bsp_world_insert(w, 1, a, 1), BSP_OK);
    assert_int_equal(bsp_world_insert(w, 2, b, 0.5f), BSP_OK);
    assert_int_equal(bsp_world_insert(w, 3, c, 0.5f), BSP_OK);
    bsp_world_object o = bsp_world_get_object(w, 2);
    assert_int_equal(o.leaf, -1);
    assert_int_equal(o.contents, BSP_CONTENTS_EMPTY);
    assert_int_equal(o.num_leaves, 1);
    bsp_world_pair p[2];
    bsp_world_count n = bsp_world_pairs(w, p, 2);
    assert_int_equal(n.total, 1);
    assert_int_equal(p[0].a, 1);
    assert_int_equal(p[0].b, 2);
    uint32_t ids[4];
    n = bsp_world_query_sphere(w, c, 8.5f, ids, 4);
    assert_int_equal(n.total, 2);
    assert_int_equal(ids[0], 2);
    assert_int_equal(ids[1], 3);
    assert_int_equal(bsp_world_get_info(w).num_leaves, 1);
    bsp_world_free(w);
    bsp_model_free(m);
}

/* A crowded leaf is cut into slabs as wide as its largest sphere: spheres
 * that just touch across slab boundaries are still paired. */
static void test_crowded_leaf_touching_row(void **state)
{
    (void)state;
    bsp_model *m = one_leaf();
    bsp_world *w = new_world(m, 0);
    enum { N = 300 };
    /* radius 1 at x = 2i, inserted in a shuffled order: neighbours touch
     * exactly (distance 2), all others are 4 or more apart */
    for (int k = 0; k < N; k++) {
        int i = (k * 7) % N;
        const float c[3] = {2.0f * (float)i, 0, 0};
        assert_int_equal(bsp_world_insert(w, (uint32_t)i, c, 1.0f), BSP_OK);
    }
    static bsp_world_pair p[N];
    bsp_world_count k = bsp_world_pairs(w, p, N);
    assert_int_equal(k.total, N - 1);
    static int seen[N];
    for (size_t i = 0; i < k.total; i++) {
        uint32_t lo = p[i].a < p[i].b ? p[i].a : p[i].b, hi = p[i].a < p[i].b ? p[i].b : p[i].a;
        assert_int_equal(hi, lo + 1);
        assert_int_equal(seen[lo], 0);
        seen[lo] = 1;
    }
    bsp_world_free(w);
    bsp_model_free(m);
}

/* ---- pairs and queries against brute force ------------------------------------- */

static void check_pairs(bsp_world *w, const scene_obj *o, size_t n, uint64_t seed)
{
    size_t cap = 16;
    bsp_world_pair *brute = malloc(cap * sizeof *brute);
    size_t nb = 0;
    for (size_t i = 0; i < n; i++)
        for (size_t j = i + 1; j < n; j++)
            if (bsp_world_spheres_overlap(o[i].c, o[i].r, o[j].c, o[j].r)) {
                if (nb == cap) {
                    cap *= 2;
                    brute = realloc(brute, cap * sizeof *brute);
                }
                brute[nb].a = (uint32_t)i;
                brute[nb++].b = (uint32_t)j;
            }
    bsp_world_count c = bsp_world_pairs(w, NULL, 0);
    assert_int_equal(c.status, BSP_OK);
    assert_int_equal(c.written, 0);
    if (c.total != nb)
        fail_msg("seed %llu, %zu objects: %zu pairs, brute force %zu", (unsigned long long)seed, n,
                 c.total, nb);
    bsp_world_pair *got = malloc((nb + 1) * sizeof *got);
    c = bsp_world_pairs(w, got, nb + 1);
    assert_int_equal(c.total, nb);
    assert_int_equal(c.written, nb);
    /* a prefix when out is short, same order */
    if (nb > 2) {
        bsp_world_pair *part = malloc(nb / 2 * sizeof *part);
        bsp_world_count h = bsp_world_pairs(w, part, nb / 2);
        assert_int_equal(h.total, nb);
        assert_int_equal(h.written, nb / 2);
        assert_memory_equal(part, got, nb / 2 * sizeof *part);
        free(part);
    }
    for (size_t i = 0; i < nb; i++)
        if (got[i].a >= got[i].b)
            fail_msg("seed %llu: pair (%u, %u) not in insertion order", (unsigned long long)seed,
                     got[i].a, got[i].b);
    qsort(got, nb, sizeof *got, cmp_pair);
    for (size_t i = 0; i < nb; i++)
        if (got[i].a != brute[i].a || got[i].b != brute[i].b)
            fail_msg("seed %llu: pair %zu is (%u, %u), brute force (%u, %u)",
                     (unsigned long long)seed, i, got[i].a, got[i].b, brute[i].a, brute[i].b);
    free(got);
    free(brute);
}

static void check_queries(bsp_world *w, const scene_obj *o, size_t n, bsp_test_rng *rng,
                          double extent, int queries, uint64_t seed)
{
    uint32_t *brute = malloc((n + 1) * sizeof *brute);
    uint32_t *got = malloc((n + 1) * sizeof *got);
    for (int q = 0; q < queries; q++) {
        float c[3];
        for (int k = 0; k < 3; k++)
            c[k] = (float)bsp_test_rng_uniform(rng, -1.1 * extent, 1.1 * extent);
        float r = (float)(q % 4 == 0 ? bsp_test_rng_uniform(rng, 0, extent / 2)
                                     : bsp_test_rng_uniform(rng, 0, extent / 16));
        size_t nb = 0;
        for (size_t i = 0; i < n; i++)
            if (bsp_world_spheres_overlap(o[i].c, o[i].r, c, r))
                brute[nb++] = (uint32_t)i;
        bsp_world_count k = bsp_world_query_sphere(w, c, r, got, n + 1);
        assert_int_equal(k.status, BSP_OK);
        if (k.total != nb)
            fail_msg("seed %llu query %d (%g %g %g r %g): %zu objects, brute force %zu",
                     (unsigned long long)seed, q, c[0], c[1], c[2], r, k.total, nb);
        if (nb > 1) {
            uint32_t first = got[0];
            bsp_world_count h = bsp_world_query_sphere(w, c, r, got, 1);
            assert_int_equal(h.total, nb);
            assert_int_equal(h.written, 1);
            assert_int_equal(got[0], first);
            bsp_world_query_sphere(w, c, r, got, n + 1);
        }
        qsort(got, nb, sizeof *got, cmp_u32);
        for (size_t i = 0; i < nb; i++)
            if (got[i] != brute[i])
                fail_msg("seed %llu query %d: object %zu is %u, brute force %u",
                         (unsigned long long)seed, q, i, got[i], brute[i]);
    }
    free(brute);
    free(got);
}

/* Crowded cells (world.c's pair loop by crowd): one cell holding 300,
 * 1,500 and 5,000 objects (sweep, cubes, slabs of cubes), and 4,200 points
 * in two piles 1,000 units apart, each pile in one slab too crowded for
 * the cubes (every pair of its slab is tested), with every 100th point
 * given twice so that touching pairs exist. */
static void test_crowded_cells(void **state)
{
    (void)state;
    bsp_model *m = one_leaf();
    static const size_t counts[3] = {300, 1500, 5000};
    for (int k = 0; k < 3; k++) {
        bsp_world *w = new_world(m, 0);
        size_t n = counts[k];
        scene_obj *o = malloc(n * sizeof *o);
        bsp_test_rng rng;
        bsp_test_rng_seed(&rng, 4000 + (uint64_t)k);
        random_scene(&rng, o, n, 600.0, 12);
        insert_scene_many(w, o, n);
        assert_int_equal(bsp_world_get_info(w).num_cells_used, 1);
        check_pairs(w, o, n, 4000 + (uint64_t)k);
        free(o);
        bsp_world_free(w);
    }
    enum { PILE = 2100 };
    scene_obj *o = malloc(2 * PILE * sizeof *o);
    size_t n = 0;
    for (int pile = 0; pile < 2; pile++)
        for (int i = 0; i < PILE; i++, n++) {
            int src = i % 100 == 99 ? i - 1 : i;
            o[n].c[0] = 1000.0f * (float)pile + 0.01f * (float)(src % 10);
            o[n].c[1] = 0.01f * (float)(src / 10 % 10);
            o[n].c[2] = 0.01f * (float)(src / 100);
            o[n].r = 0.0f;
        }
    bsp_world *w = new_world(m, 0);
    insert_scene_many(w, o, n);
    check_pairs(w, o, n, 4100);
    assert_int_equal(bsp_world_pairs(w, NULL, 0).total, 2 * (PILE / 100));
    free(o);
    bsp_world_free(w);
    bsp_model_free(m);
}

static void run_random_scene(uint64_t seed, int splits, double oblique, size_t n, double rmax,
                             int queries)
{
    bsp_synth_options so = bsp_synth_defaults();
    so.num_splits = splits;
    so.oblique_fraction = oblique;
    bsp_model *m = bsp_synth_model(seed, &so);
    assert_non_null(m);
    bsp_world *w = new_world(m, 0);
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed * 7919 + 1);
    scene_obj *o = malloc(n * sizeof *o);
    random_scene(&rng, o, n, so.extent, rmax);
    if (seed % 2)
        insert_scene(w, o, n);
    else
        insert_scene_many(w, o, n);
    size_t straddlers = 0, solid = 0;
    for (size_t i = 0; i < n; i++) {
        bsp_world_object wo = bsp_world_get_object(w, i);
        straddlers += (wo.flags & BSP_WORLD_OBJECT_STRADDLES) != 0;
        solid += (wo.flags & BSP_WORLD_OBJECT_IN_SOLID) != 0;
        assert_int_equal(wo.contents == BSP_CONTENTS_SOLID, (wo.flags & BSP_WORLD_OBJECT_IN_SOLID) != 0);
    }
    /* the scenes must hold both kinds the tests are about */
    assert_true(straddlers > n / 20);
    assert_true(solid > n / 20);
    check_pairs(w, o, n, seed);
    check_queries(w, o, n, &rng, so.extent, queries, seed);
    free(o);
    bsp_world_free(w);
    bsp_model_free(m);
}

/* At the default cut, with every leaf a cell (size 0) and with cells
 * smaller and larger than the default. */
static const float test_cell_sizes[4] = {BSP_WORLD_CELL_SIZE, 0.0f, 200.0f, 1e9f};

static void test_pairs_and_queries_match_brute_force(void **state)
{
    (void)state;
    for (int k = 0; k < 4; k++) {
        test_cell_size = test_cell_sizes[k];
        for (uint64_t seed = 1; seed <= 12; seed++)
            run_random_scene(seed, (int)(seed * 37 % 400), seed % 3 ? 0.3 : 0.0, 50 + seed * 40, 60, 60);
        /* dense: many objects per leaf */
        run_random_scene(101, 20, 0.5, 2000, 40, 100);
        /* 10,000 objects in a fine tree */
        if (k < 3)
            run_random_scene(102, 2000, 0.25, 10000, 12, 100);
    }
    test_cell_size = BSP_WORLD_CELL_SIZE;
}

/* The cut (world.h) is a cut: every leaf lies in exactly one cell, found
 * the same way by its nodes' cell fields and by the walk from the root
 * that stops at the cut; the cells counted are the cells there are. */
static void check_cut(const bsp_world *w)
{
    if (w->root < 0) {
        assert_int_equal(w->num_cells, 1);
        return;
    }
    size_t cells = 0;
    for (size_t n = 0; n < w->num_nodes; n++) {
        const bsp_wnode *node = &w->nodes[n];
        if (n > 0 && node->parent < 0)
            continue; /* unreachable */
        int32_t up = node->parent;
        int above = n == 0 || w->nodes[up >> 1].cell < 0;
        if (node->cell >= 0 && above) {
            cells++; /* the top of a cell */
            assert_int_equal(node->cell, n == 0 ? (int32_t)bsp_world_root_cell(w) : up);
            assert_int_equal(bsp_world_cell_node(w, (uint32_t)node->cell), (int32_t)n);
        } else if (node->cell >= 0) {
            assert_int_equal(node->cell, w->nodes[up >> 1].cell);
        }
        for (int side = 0; side < 2; side++)
            if (node->child[side] < 0) {
                uint32_t slot = (uint32_t)n * 2 + (uint32_t)side;
                cells += node->cell < 0;
                assert_int_equal(bsp_world_leaf_cell(w, slot), node->cell >= 0 ? (uint32_t)node->cell : slot);
            }
    }
    assert_int_equal(cells, w->num_cells);
}

/* The cut changes where a world keeps its objects, never what it answers:
 * the same objects in worlds cut at different sizes give the same objects
 * (home leaf, contents, flags, leaves reached), the same pairs and sphere
 * query results as sets, and the same traces. */
static void test_cut_changes_no_answer(void **state)
{
    (void)state;
    bsp_synth_options so = bsp_synth_defaults();
    so.num_splits = 600;
    so.oblique_fraction = 0.3;
    bsp_model *m = bsp_synth_model(17, &so);
    assert_non_null(m);
    bsp_world *w[4];
    enum { N = 1500 };
    static scene_obj o[N];
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 1717);
    random_scene(&rng, o, N, so.extent, 50);
    for (int k = 0; k < 4; k++) {
        test_cell_size = test_cell_sizes[k];
        w[k] = new_world(m, 0);
        check_cut(w[k]);
        insert_scene_many(w[k], o, N);
    }
    test_cell_size = BSP_WORLD_CELL_SIZE;
    assert_true(bsp_world_get_info(w[1]).num_cells > bsp_world_get_info(w[2]).num_cells);
    assert_true(bsp_world_get_info(w[2]).num_cells > bsp_world_get_info(w[0]).num_cells);
    assert_int_equal(bsp_world_get_info(w[3]).num_cells, 1);
    static bsp_world_pair p0[8 * N], pk[8 * N];
    bsp_world_count c0 = bsp_world_pairs(w[0], p0, 8 * N);
    assert_true(c0.total > 0 && c0.total <= 8 * N);
    qsort(p0, c0.total, sizeof *p0, cmp_pair);
    static uint32_t q0[N], qk[N];
    for (int k = 1; k < 4; k++) {
        for (size_t i = 0; i < N; i++) {
            bsp_world_object a = bsp_world_get_object(w[0], i), b = bsp_world_get_object(w[k], i);
            assert_memory_equal(&a, &b, sizeof a);
        }
        bsp_world_count ck = bsp_world_pairs(w[k], pk, 8 * N);
        assert_int_equal(ck.total, c0.total);
        qsort(pk, ck.total, sizeof *pk, cmp_pair);
        assert_memory_equal(p0, pk, c0.total * sizeof *p0);
        bsp_test_rng_seed(&rng, 99 + (uint64_t)k);
        for (int q = 0; q < 200; q++) {
            float c[3], e[3];
            for (int a = 0; a < 3; a++) {
                c[a] = (float)bsp_test_rng_uniform(&rng, -so.extent, so.extent);
                e[a] = c[a] + (float)bsp_test_rng_uniform(&rng, -300, 300);
            }
            float r = (float)bsp_test_rng_uniform(&rng, 0, 100);
            bsp_world_count a = bsp_world_query_sphere(w[0], c, r, q0, N);
            bsp_world_count b = bsp_world_query_sphere(w[k], c, r, qk, N);
            assert_int_equal(a.total, b.total);
            qsort(q0, a.written, sizeof *q0, cmp_u32);
            qsort(qk, b.written, sizeof *qk, cmp_u32);
            assert_memory_equal(q0, qk, a.written * sizeof *q0);
            bsp_world_trace_result t0 = bsp_world_trace(w[0], c, e, r / 4, BSP_WORLD_NO_ID);
            bsp_world_trace_result tk = bsp_world_trace(w[k], c, e, r / 4, BSP_WORLD_NO_ID);
            assert_memory_equal(&t0, &tk, sizeof t0);
        }
    }
    for (int k = 0; k < 4; k++)
        bsp_world_free(w[k]);
    bsp_model_free(m);
}

static void test_same_inputs_same_output(void **state)
{
    (void)state;
    bsp_synth_options so = bsp_synth_defaults();
    bsp_model *m = bsp_synth_model(5, &so);
    bsp_world *w1 = new_world(m, 0), *w2 = new_world(m, 0);
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 55);
    scene_obj o[500];
    random_scene(&rng, o, 500, so.extent, 100);
    insert_scene(w1, o, 500);
    /* w2 sees a frame of other objects first */
    insert_scene(w2, o + 250, 250);
    bsp_world_begin_frame(w2);
    insert_scene(w2, o, 500);
    bsp_world_pair p1[4096], p2[4096];
    bsp_world_count c1 = bsp_world_pairs(w1, p1, 4096), c2 = bsp_world_pairs(w2, p2, 4096);
    assert_true(c1.total > 0 && c1.total <= 4096);
    assert_int_equal(c1.total, c2.total);
    assert_memory_equal(p1, p2, c1.total * sizeof *p1);
    bsp_world_free(w1);
    bsp_world_free(w2);
    bsp_model_free(m);
}

static void test_insert_many_equals_single(void **state)
{
    (void)state;
    bsp_synth_options so = bsp_synth_defaults();
    so.num_splits = 300;
    bsp_model *m = bsp_synth_model(31, &so);
    bsp_world *w1 = new_world(m, 0), *w2 = new_world(m, 0);
    enum { N = 1003 }; /* not a multiple of the batch */
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 3131);
    scene_obj o[N];
    random_scene(&rng, o, N, so.extent, 50);
    uint32_t ids[N];
    float xyz[3 * N], radii[N];
    for (size_t i = 0; i < N; i++) {
        ids[i] = (uint32_t)(N - i);
        memcpy(&xyz[3 * i], o[i].c, sizeof o[i].c);
        radii[i] = o[i].r;
        assert_int_equal(bsp_world_insert(w1, ids[i], o[i].c, o[i].r), BSP_OK);
    }
    size_t done = 77;
    assert_int_equal(bsp_world_insert_many(w2, ids, xyz, radii, N, &done), BSP_OK);
    assert_int_equal(done, N);
    for (size_t i = 0; i < N; i++) {
        bsp_world_object a = bsp_world_get_object(w1, i), b = bsp_world_get_object(w2, i);
        assert_memory_equal(&a, &b, sizeof a);
    }
    bsp_world_info i1 = bsp_world_get_info(w1), i2 = bsp_world_get_info(w2);
    assert_int_equal(i1.num_references, i2.num_references);
    assert_int_equal(i1.num_cells_used, i2.num_cells_used);
    static bsp_world_pair p1[20000], p2[20000];
    bsp_world_count c1 = bsp_world_pairs(w1, p1, 20000), c2 = bsp_world_pairs(w2, p2, 20000);
    assert_true(c1.total > 0 && c1.total <= 20000);
    assert_int_equal(c1.total, c2.total);
    assert_memory_equal(p1, p2, c1.total * sizeof *p1);

    /* stops at the first refused object, keeping those before it */
    bsp_world_begin_frame(w2);
    radii[6] = -1;
    assert_int_equal(bsp_world_insert_many(w2, ids, xyz, radii, N, &done), BSP_ERR_RANGE);
    assert_int_equal(done, 6);
    assert_int_equal(bsp_world_get_info(w2).num_objects, 6);
    radii[6] = 1;
    xyz[3 * 9 + 1] = NAN;
    assert_int_equal(bsp_world_insert_many(w2, ids + 6, xyz + 18, radii + 6, 10, NULL),
                     BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_get_info(w2).num_objects, 9);
    ids[0] = BSP_WORLD_NO_ID;
    assert_int_equal(bsp_world_insert_many(w2, ids, xyz, radii, 1, &done), BSP_ERR_RANGE);
    assert_int_equal(done, 0);
    assert_int_equal(bsp_world_insert_many(w2, NULL, xyz, radii, 1, &done), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_insert_many(NULL, ids, xyz, radii, 1, &done), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_insert_many(w2, NULL, NULL, NULL, 0, &done), BSP_OK);
    assert_int_equal(done, 0);
    bsp_world_free(w1);
    bsp_world_free(w2);
    bsp_model_free(m);
}

/* The insertion grid (world.c) changes where a walk starts, never what it
 * finds: objects inserted into a world whose grid is switched off (every
 * walk from the root) get the same home leaves, the same leaf references
 * in the same order and the same pairs, on synthetic trees with oblique
 * planes and on compiled levels, for radii on both sides of the grid's
 * reach. */
static void check_grid_same_as_root(const bsp_model *m, int hull, double extent, uint64_t seed, size_t n)
{
    bsp_world *wg = new_world(m, hull), *wr = new_world(m, hull);
    assert_true(wg->grid.dim[0] > 0);
    assert_true(wg->grid_reach > 0.0f);
    size_t deep = 0, cells = (size_t)wg->grid.dim[0] * (size_t)wg->grid.dim[1] * (size_t)wg->grid.dim[2];
    for (size_t i = 0; i < cells; i++)
        deep += wg->grid.entry[i] != 0;
    assert_true(deep > cells / 4); /* most cells skip the root */
    wr->grid_reach = 0.0f;
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed);
    scene_obj *o = malloc(n * sizeof *o);
    random_scene(&rng, o, n, extent, 60);
    for (size_t i = 0; i < n; i += 7) /* just below, at and above the reach */
        o[i].r = wg->grid_reach - BSP_WORLD_MARGIN - (float)(i % 3) * 0.5f + 0.5f;
    insert_scene_many(wg, o, n);
    insert_scene(wr, o, n);
    assert_int_equal(wg->num_refs, wr->num_refs);
    assert_memory_equal(wg->refs, wr->refs, wg->num_refs * sizeof *wg->refs);
    for (size_t i = 0; i < n; i++) {
        bsp_world_object a = bsp_world_get_object(wg, i), b = bsp_world_get_object(wr, i);
        assert_memory_equal(&a, &b, sizeof a);
    }
    bsp_world_pair *pg = malloc(8 * n * sizeof *pg), *pr = malloc(8 * n * sizeof *pr);
    bsp_world_count cg = bsp_world_pairs(wg, pg, 8 * n), cr = bsp_world_pairs(wr, pr, 8 * n);
    assert_int_equal(cg.total, cr.total);
    assert_true(cg.total > 0 && cg.total <= 8 * n);
    assert_memory_equal(pg, pr, cg.total * sizeof *pg);
    free(pg);
    free(pr);
    free(o);
    bsp_world_free(wg);
    bsp_world_free(wr);
}

static void test_insert_grid_same_as_root(void **state)
{
    (void)state;
    for (uint64_t seed = 1; seed <= 4; seed++) {
        bsp_synth_options so = bsp_synth_defaults();
        so.num_splits = 300 + 200 * (int)seed;
        so.oblique_fraction = seed % 2 ? 0.5 : 0.0;
        bsp_model *m = bsp_synth_model(seed, &so);
        assert_non_null(m);
        check_grid_same_as_root(m, 0, so.extent, seed * 31, 3000);
        bsp_model_free(m);
    }
    bsp_levelgen_options lo = bsp_levelgen_defaults();
    lo.num_brushes = 300;
    size_t len;
    char *text = bsp_levelgen(77, &lo, &len);
    assert_non_null(text);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    free(text);
    if (!m)
        fail_msg("levelgen 77: %s", err.message);
    for (int hull = 0; hull < 3; hull++)
        check_grid_same_as_root(m, hull, lo.extent, 500 + (uint64_t)hull, 4000);
    bsp_model_free(m);
}

static void test_query_checks_input(void **state)
{
    (void)state;
    bsp_model *m = one_plane();
    bsp_world *w = new_world(m, 0);
    const float c[3] = {0, 0, 0}, bad[3] = {0, 0, NAN};
    uint32_t ids[2];
    assert_int_equal(bsp_world_query_sphere(NULL, c, 1, ids, 2).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_query_sphere(w, NULL, 1, ids, 2).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_query_sphere(w, c, 1, NULL, 2).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_query_sphere(w, bad, 1, ids, 2).status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_query_sphere(w, c, INFINITY, ids, 2).status, BSP_ERR_NONFINITE);
    bsp_world_count k = bsp_world_query_sphere(w, c, -1, ids, 2);
    assert_int_equal(k.status, BSP_ERR_RANGE);
    assert_int_equal(k.total, 0);
    k = bsp_world_query_sphere(w, c, 1, NULL, 0);
    assert_int_equal(k.status, BSP_OK);
    assert_int_equal(bsp_world_pairs(NULL, NULL, 0).status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_pairs(w, NULL, 1).status, BSP_ERR_ARGUMENT);
    bsp_world_free(w);
    bsp_model_free(m);
}

/* ---- frames ----------------------------------------------------------------------------- */

static void test_begin_frame_drops_everything(void **state)
{
    (void)state;
    bsp_synth_options so = bsp_synth_defaults();
    so.num_doors = 1;
    bsp_model *m = bsp_synth_model(9, &so);
    bsp_world *w = new_world(m, 0);
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 99);
    scene_obj o[300];
    random_scene(&rng, o, 300, so.extent, 80);
    insert_scene(w, o, 300);
    const float origin[3] = {100, 100, 100};
    assert_int_equal(bsp_world_set_submodel(w, 1, origin), BSP_OK);
    assert_int_equal(bsp_world_point_contents(w, origin), BSP_CONTENTS_SOLID);
    assert_true(bsp_world_pairs(w, NULL, 0).total > 0);

    bsp_world_begin_frame(w);
    bsp_world_info info = bsp_world_get_info(w);
    assert_int_equal(info.frame, 1);
    assert_int_equal(info.num_objects, 0);
    assert_int_equal(info.num_references, 0);
    assert_int_equal(info.num_cells_used, 0);
    assert_int_equal(info.num_submodels_placed, 0);
    assert_int_equal(bsp_world_pairs(w, NULL, 0).total, 0);
    assert_int_equal(bsp_world_get_object(w, 0).status, BSP_ERR_RANGE);
    const float zero[3] = {0, 0, 0};
    assert_int_equal(bsp_world_query_sphere(w, zero, 5000, NULL, 0).total, 0);
    bsp_world *bare = new_world(m, 0);
    assert_int_equal(bsp_world_point_contents(w, origin), bsp_world_point_contents(bare, origin));
    bsp_world_free(bare);
    bsp_world_trace_result t = bsp_world_trace(w, o[0].c, o[1].c, 1000, BSP_WORLD_NO_ID);
    assert_int_not_equal(t.hit, BSP_WORLD_HIT_OBJECT);

    /* a new frame's objects are found, the old ones are not */
    insert_scene(w, o, 10);
    assert_int_equal(bsp_world_query_sphere(w, zero, 5000, NULL, 0).total, 10);
    bsp_world_free(w);
    bsp_model_free(m);
}

static void test_frame_stamp_wraps(void **state)
{
    (void)state;
    bsp_model *m = one_plane();
    bsp_world *w = new_world(m, 0);
    const float a[3] = {5, 0, 0}, b[3] = {5.5f, 0, 0};
    w->frame = UINT32_MAX; /* as after 2^32 - 2 frames */
    assert_int_equal(bsp_world_insert(w, 1, a, 1), BSP_OK);
    assert_int_equal(bsp_world_insert(w, 2, b, 1), BSP_OK);
    assert_int_equal(bsp_world_pairs(w, NULL, 0).total, 1);
    bsp_world_begin_frame(w); /* wraps: stale stamps are cleared */
    assert_int_equal(w->frame, 1);
    assert_int_equal(bsp_world_pairs(w, NULL, 0).total, 0);
    assert_int_equal(bsp_world_query_sphere(w, a, 10, NULL, 0).total, 0);
    assert_int_equal(bsp_world_insert(w, 3, a, 1), BSP_OK);
    assert_int_equal(bsp_world_query_sphere(w, a, 10, NULL, 0).total, 1);
    bsp_world_free(w);
    bsp_model_free(m);
}

/* Objects bounce around the room. Arrays only grow by doubling when a
 * frame needs more than any before it, so after a few such steps early on
 * the bytes held stay constant: no frame allocates, nothing leaks. */
static void test_memory_flat_across_frames(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_synth_options so = bsp_synth_defaults();
    so.num_splits = 500;
    bsp_model *m = bsp_synth_model(17, &so);
    size_t base_bytes = bsp_test_counter_live_bytes(), base_blocks = bsp_test_counter_live_blocks();
    bsp_world *w = new_world(m, 0);
    enum { N = 1000 };
    /* growth may happen while the scene explores its range in the first
     * 1,000 frames; after that the bytes held must not change */
    enum { WARM = 1000 };
    const int frames = 10000;
    scene_obj o[N];
    float v[N][3];
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 1717);
    random_scene(&rng, o, N, so.extent * 0.9, 30);
    for (int i = 0; i < N; i++)
        for (int k = 0; k < 3; k++)
            v[i][k] = (float)bsp_test_rng_uniform(&rng, -20, 20);
    bsp_world_pair pairs[256];
    size_t first = 0, last = 0, steps = 0, last_step = 0;
    for (int f = 0; f < frames; f++) {
        bsp_world_begin_frame(w);
        for (int i = 0; i < N; i++) {
            for (int k = 0; k < 3; k++) {
                o[i].c[k] += v[i][k];
                if (fabsf(o[i].c[k]) > 1000.0f)
                    v[i][k] = -v[i][k];
            }
            assert_int_equal(bsp_world_insert(w, (uint32_t)i, o[i].c, o[i].r), BSP_OK);
        }
        if (f % 50 == 0)
            bsp_world_pairs(w, pairs, 256);
        size_t live = bsp_test_counter_live_bytes() - base_bytes;
        if (f == 0)
            first = live;
        else if (live != last) {
            assert_true(live > last); /* never shrinks */
            steps++;
            last_step = (size_t)f;
        }
        last = live;
        /* info.bytes is the payload of the world's 17 blocks (10, and
         * 7 for the indexes of crowded cells and of draw order), each
         * with a 16-byte size header */
        assert_int_equal(bsp_test_counter_live_blocks() - base_blocks, 17);
        assert_int_equal(bsp_world_get_info(w).bytes + 16 * 17, live);
    }
    /* a handful of doublings, all early, then flat; at most 2x the first frame */
    if (steps > 3 || last_step >= WARM || last > 2 * first)
        fail_msg("%zu growth steps, the last at frame %zu; %zu bytes, %zu after frame 0", steps,
                 last_step, last, first);
    assert_int_equal(bsp_world_get_info(w).frame, frames);
    bsp_world_free(w);
    assert_int_equal(bsp_test_counter_live_bytes(), base_bytes);
    bsp_model_free(m);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

/* Queries never allocate: with every allocation failing they answer as
 * before. */
static void test_queries_allocate_nothing(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_synth_options so = bsp_synth_defaults();
    so.num_doors = 1;
    bsp_model *m = bsp_synth_model(29, &so);
    bsp_world *w = new_world(m, 0);
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 2929);
    scene_obj o[400];
    random_scene(&rng, o, 400, so.extent, 60);
    insert_scene(w, o, 400);
    const float origin[3] = {10, 20, 30}, eye[3] = {100, -50, 25}, s[3] = {-900, 10, 5},
                e[3] = {900, 30, -5};
    assert_int_equal(bsp_world_set_submodel(w, 1, origin), BSP_OK);
    static bsp_world_pair p1[8192], p2[8192];
    static uint32_t q1[400], q2[400];
    static bsp_draw_item d1[2000], d2[2000];
    bsp_world_count c1 = bsp_world_pairs(w, p1, 8192);
    bsp_world_count k1 = bsp_world_query_sphere(w, origin, 300, q1, 400);
    bsp_world_count r1 = bsp_world_draw_order(w, eye, d1, 2000);
    bsp_world_trace_result t1 = bsp_world_trace(w, s, e, 4, BSP_WORLD_NO_ID);
    int pc1 = bsp_world_point_contents(w, origin);
    size_t live = bsp_test_counter_live_bytes();
    bsp_test_counter_fail_after(0);
    bsp_world_count c2 = bsp_world_pairs(w, p2, 8192);
    bsp_world_count k2 = bsp_world_query_sphere(w, origin, 300, q2, 400);
    bsp_world_count r2 = bsp_world_draw_order(w, eye, d2, 2000);
    bsp_world_trace_result t2 = bsp_world_trace(w, s, e, 4, BSP_WORLD_NO_ID);
    int pc2 = bsp_world_point_contents(w, origin);
    bsp_world_object ob = bsp_world_get_object(w, 3);
    bsp_world_info info = bsp_world_get_info(w);
    bsp_test_counter_fail_after(-1);
    assert_int_equal(bsp_test_counter_live_bytes(), live);
    assert_true(c1.total > 0 && c1.total <= 8192 && r1.total <= 2000 && k1.total > 0);
    assert_true(c1.status == c2.status && c1.total == c2.total && c1.written == c2.written);
    assert_memory_equal(p1, p2, c1.total * sizeof *p1);
    assert_true(k1.status == k2.status && k1.total == k2.total && k1.written == k2.written);
    assert_memory_equal(q1, q2, k1.total * sizeof *q1);
    assert_true(r1.status == r2.status && r1.total == r2.total && r1.written == r2.written);
    assert_memory_equal(d1, d2, r1.total * sizeof *d1);
    assert_memory_equal(&t1, &t2, sizeof t1);
    assert_int_equal(pc1, pc2);
    assert_int_equal(ob.status, BSP_OK);
    assert_int_equal(info.num_objects, 400);
    bsp_world_free(w);
    bsp_model_free(m);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

static void test_out_of_memory_leaves_world_unchanged(void **state)
{
    (void)state;
    bsp_synth_options so = bsp_synth_defaults();
    bsp_model *m = bsp_synth_model(23, &so);
    bsp_test_counter_reset();
    bsp_test_counter_install();
    /* every allocation create makes, then none */
    for (long k = 0; k < 6; k++) {
        bsp_test_counter_fail_after(k);
        bsp_error err;
        assert_null(bsp_world_create(m, &m->hulls[0], &err));
        assert_int_equal(err.status, BSP_ERR_NOMEM);
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
    }
    bsp_test_counter_fail_after(-1);
    bsp_world *w = new_world(m, 0);
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, 2323);
    scene_obj o[64];
    random_scene(&rng, o, 64, so.extent, 300);
    size_t inserted = 0;
    bsp_test_counter_fail_after(0);
    for (size_t i = 0; i < 64; i++) {
        int s = bsp_world_insert(w, (uint32_t)i, o[i].c, o[i].r);
        assert_int_equal(s, BSP_ERR_NOMEM);
    }
    assert_int_equal(bsp_world_get_info(w).num_objects, 0);
    assert_int_equal(bsp_world_get_info(w).num_references, 0);
    /* room for a few objects, then failures part-way through a sphere's walk */
    bsp_test_counter_fail_after(-1);
    assert_int_equal(bsp_world_insert(w, 0, o[0].c, o[0].r), BSP_OK);
    inserted = 1;
    for (size_t i = 1; i < 64; i++) {
        size_t refs_before = bsp_world_get_info(w).num_references;
        bsp_test_counter_fail_after(0);
        int s = bsp_world_insert(w, (uint32_t)i, o[i].c, o[i].r);
        bsp_test_counter_fail_after(-1);
        if (s == BSP_OK) {
            inserted++;
            continue;
        }
        assert_int_equal(s, BSP_ERR_NOMEM);
        assert_int_equal(bsp_world_get_info(w).num_references, refs_before);
        assert_int_equal(bsp_world_get_info(w).num_objects, inserted);
        assert_int_equal(bsp_world_insert(w, (uint32_t)i, o[i].c, o[i].r), BSP_OK);
        inserted++;
    }
    check_pairs(w, o, 64, 23);
    bsp_world_free(w);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
    bsp_model_free(m);
}

/* ---- submodels and contents ---------------------------------------------------------- */

static void test_submodels_and_contents(void **state)
{
    (void)state;
    bsp_synth_options so = bsp_synth_defaults();
    so.num_splits = 0; /* an open room: walls only */
    so.solid_fraction = 0;
    so.num_doors = 2;
    so.door_size = 32;
    so.num_hulls = 2;
    bsp_model *m = bsp_synth_model(3, &so);
    bsp_world *w = new_world(m, 0);
    const float o1[3] = {200, 0, 0}, o2[3] = {-200, 50, 0}, bad[3] = {0, INFINITY, 0};
    assert_int_equal(bsp_world_set_submodel(NULL, 1, o1), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_set_submodel(w, 1, NULL), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_set_submodel(w, 0, o1), BSP_ERR_RANGE);
    assert_int_equal(bsp_world_set_submodel(w, 3, o1), BSP_ERR_RANGE);
    assert_int_equal(bsp_world_set_submodel(w, -1, o1), BSP_ERR_RANGE);
    assert_int_equal(bsp_world_set_submodel(w, 1, bad), BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_get_info(w).num_submodels_placed, 0);

    const float p1[3] = {220, 20, -20}, p2[3] = {-180, 60, 10}, open[3] = {0, 0, 0},
                wall[3] = {2000, 0, 0};
    assert_int_equal(bsp_world_point_contents(w, p1), BSP_CONTENTS_EMPTY);
    assert_int_equal(bsp_world_point_contents(w, wall), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_world_set_submodel(w, 2, o2), BSP_OK);
    assert_int_equal(bsp_world_set_submodel(w, 1, open), BSP_OK);
    assert_int_equal(bsp_world_set_submodel(w, 1, o1), BSP_OK); /* moved */
    assert_int_equal(bsp_world_get_info(w).num_submodels_placed, 2);
    assert_int_equal(bsp_world_point_contents(w, p1), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_world_point_contents(w, p2), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_world_point_contents(w, open), BSP_CONTENTS_EMPTY);
    assert_int_equal(bsp_world_point_contents(w, bad), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_world_point_contents(NULL, open), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_world_point_contents(w, NULL), BSP_CONTENTS_SOLID);

    /* a trace through door 1 along x stops at its face x = 200 - 32 */
    const float s[3] = {0, 10, 10}, e[3] = {400, 10, 10};
    bsp_world_trace_result t = bsp_world_trace(w, s, e, 0, BSP_WORLD_NO_ID);
    assert_int_equal(t.trace.status, BSP_OK);
    assert_int_equal(t.hit, BSP_WORLD_HIT_SUBMODEL);
    assert_int_equal(t.submodel, 1);
    assert_int_equal(t.object_id, BSP_WORLD_NO_ID);
    assert_float_equal(t.trace.fraction, 168.0f / 400.0f, 1e-3f);
    assert_float_equal(t.trace.plane.normal[0], -1.0f, 1e-6f);
    assert_float_equal(t.trace.plane.dist, -168.0f, 1e-3f);
    assert_int_equal(t.trace.start_solid, 0);

    /* the world on hull 1 uses the doors' hull 1, grown by 16 */
    bsp_world *w1 = new_world(m, 1);
    assert_int_equal(bsp_world_set_submodel(w1, 1, o1), BSP_OK);
    t = bsp_world_trace(w1, s, e, 0, BSP_WORLD_NO_ID);
    assert_int_equal(t.hit, BSP_WORLD_HIT_SUBMODEL);
    assert_float_equal(t.trace.fraction, 152.0f / 400.0f, 1e-3f);
    const float edge[3] = {200 + 40, 0, 0};
    assert_int_equal(bsp_world_point_contents(w1, edge), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_world_point_contents(w, edge), BSP_CONTENTS_EMPTY);
    bsp_world_free(w1);

    /* without doors the wall at x = 1024 stops it */
    bsp_world_begin_frame(w);
    const float far[3] = {2048, 10, 10};
    t = bsp_world_trace(w, s, far, 0, BSP_WORLD_NO_ID);
    assert_int_equal(t.hit, BSP_WORLD_HIT_STATIC);
    assert_int_equal(t.submodel, 0);
    assert_float_equal(t.trace.fraction, 0.5f, 1e-3f);
    assert_int_equal(t.trace.contents, BSP_CONTENTS_SOLID);
    bsp_world_free(w);
    bsp_model_free(m);
}

static void test_contents_strength(void **state)
{
    (void)state;
    /* point hull with water everywhere inside the room */
    bsp_synth_options so = bsp_synth_defaults();
    so.num_splits = 1;
    so.solid_fraction = 0;
    so.water_fraction = 1;
    so.num_doors = 1;
    bsp_model *m = bsp_synth_model(4, &so);
    bsp_world *w = new_world(m, 0);
    const float p[3] = {10, 10, 10};
    assert_int_equal(bsp_world_point_contents(w, p), BSP_CONTENTS_WATER);
    const float o[3] = {0, 0, 0};
    assert_int_equal(bsp_world_set_submodel(w, 1, o), BSP_OK);
    assert_int_equal(bsp_world_point_contents(w, p), BSP_CONTENTS_SOLID);
    const float q[3] = {100, 10, 10};
    assert_int_equal(bsp_world_point_contents(w, q), BSP_CONTENTS_WATER);
    bsp_world_free(w);
    bsp_model_free(m);
}

/* ---- traces against brute force ---------------------------------------------------------- */

/* Nearest object hit by brute force over every object, by the fraction
 * a trace reports (backed off by the skin), ties to the lower index. */
static int brute_object_hit(const scene_obj *o, size_t n, const float s[3], const float e[3],
                            float radius, uint32_t ignore, double *t_end, double *contact,
                            int *start_inside)
{
    float d[3] = {e[0] - s[0], e[1] - s[1], e[2] - s[2]};
    int best = -1;
    *start_inside = 0;
    for (size_t i = 0; i < n; i++) {
        if (i == ignore)
            continue;
        double ti;
        int in0, in1;
        if (!bsp_world_sweep_sphere(s, d, radius, o[i].c, o[i].r, &ti, &in0, &in1))
            continue;
        *start_inside |= in0;
        if (in0 && !in1)
            continue; /* started in and leaves: does not block */
        /* backed off the skin along the contact normal as the world
         * keeps it, in float: near a grazing contact the fraction is
         * sensitive to that normal's rounding */
        float normal[3];
        bsp_world_sweep_end(s, d, o[i].c, ti, 0.0f, normal);
        double rate = -((double)normal[0] * d[0] + (double)normal[1] * d[1] + (double)normal[2] * d[2]);
        double te = rate > 0.0 ? ti - (double)BSP_SKIN / rate : 0.0;
        te = te > 0.0 ? te : 0.0;
        if (best < 0 || te < *t_end) {
            best = (int)i;
            *t_end = te;
            *contact = ti;
        }
    }
    return best;
}

/* Distance from p to the box c +- h, by clamping. */
static double brute_box_dist(const double p[3], const float c[3], const float h[3])
{
    double s = 0.0;
    for (int k = 0; k < 3; k++) {
        double g = fabs(p[k] - c[k]) - h[k];
        if (g > 0.0)
            s += g * g;
    }
    return sqrt(s);
}

/* First contact of the origin s + t (e - s) with the rounded box (c, h, r),
 * independent of the library: the distance to the box is convex in t, so
 * its minimum is found by ternary search and the first crossing of r by
 * bisection before it. 2 when there is none, 0 when s is inside. */
static double brute_shape_gap(const float s[3], const float e[3], const float c[3],
                              const float h[3], float r, double t)
{
    double p[3];
    for (int k = 0; k < 3; k++)
        p[k] = s[k] + t * ((double)e[k] - s[k]);
    return brute_box_dist(p, c, h) - r;
}

static double brute_shape_contact(const float s[3], const float e[3], const float c[3],
                                  const float h[3], float r)
{
    /* starting inside: blocks (at 0) only when the end is inside too */
    if (brute_shape_gap(s, e, c, h, r, 0.0) <= 0.0)
        return brute_shape_gap(s, e, c, h, r, 1.0) <= 0.0 ? 0.0 : 2.0;
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 200; i++) {
        double a = lo + (hi - lo) / 3, b = hi - (hi - lo) / 3;
        if (brute_shape_gap(s, e, c, h, r, a) < brute_shape_gap(s, e, c, h, r, b))
            hi = b;
        else
            lo = a;
    }
    double tmin = 0.5 * (lo + hi);
    if (brute_shape_gap(s, e, c, h, r, tmin) > 1e-9)
        return 2.0;
    lo = 0.0;
    hi = tmin;
    for (int i = 0; i < 200; i++) {
        double mid = 0.5 * (lo + hi);
        if (brute_shape_gap(s, e, c, h, r, mid) <= 0.0)
            hi = mid;
        else
            lo = mid;
    }
    return hi;
}

/* A box query (origin-relative [qmins, qmaxs]) against sphere objects:
 * the earliest brute-force contact over the objects (2 if none), and, when
 * the world reports an object, checks that its result is consistent with
 * brute force: no later than that earliest contact, the reported plane
 * through the contact with that object, the end clear of every object. */
static double check_box_objects(const scene_obj *o, size_t n, const float s[3], const float e[3],
                                const float qmins[3], const float qmaxs[3],
                                const bsp_world_trace_result *r, uint64_t seed, int q,
                                int *start_inside)
{
    *start_inside = 0;
    float off[3], half[3];
    for (int k = 0; k < 3; k++) {
        off[k] = 0.5f * (qmins[k] + qmaxs[k]);
        half[k] = 0.5f * (qmaxs[k] - qmins[k]);
    }
    double first = 2.0;
    for (size_t i = 0; i < n; i++) {
        float c[3] = {o[i].c[0] - off[0], o[i].c[1] - off[1], o[i].c[2] - off[2]};
        double t = brute_shape_contact(s, e, c, half, o[i].r);
        if (t < first)
            first = t;
        *start_inside |= brute_shape_gap(s, e, c, half, o[i].r, 0.0) <= 0.0;
        if (r->hit == BSP_WORLD_HIT_OBJECT && r->trace.fraction > 0.0f && t <= 1.0) {
            double end[3] = {r->trace.end[0], r->trace.end[1], r->trace.end[2]};
            if (brute_box_dist(end, c, half) < o[i].r)
                fail_msg("seed %llu trace %d: end inside object %zu", (unsigned long long)seed, q, i);
        }
        if (r->hit == BSP_WORLD_HIT_OBJECT && r->object == i) {
            if (t > 1.0)
                fail_msg("seed %llu trace %d: object %zu reported, brute force misses it "
                         "(s %g %g %g e %g %g %g c %g %g %g h %g %g %g r %g, fraction %g)",
                         (unsigned long long)seed, q, i, s[0], s[1], s[2], e[0], e[1], e[2], c[0],
                         c[1], c[2], half[0], half[1], half[2], o[i].r, r->trace.fraction);
            double p[3];
            for (int k = 0; k < 3; k++)
                p[k] = s[k] + t * ((double)e[k] - s[k]);
            double on = r->trace.plane.normal[0] * p[0] + r->trace.plane.normal[1] * p[1] +
                        r->trace.plane.normal[2] * p[2] - r->trace.plane.dist;
            if (t > 0.0 && fabs(on) > 2e-3)
                fail_msg("seed %llu trace %d: contact %g off the reported plane",
                         (unsigned long long)seed, q, on);
        }
    }
    if (r->hit == BSP_WORLD_HIT_OBJECT && (double)r->trace.fraction > first + 1e-6)
        fail_msg("seed %llu trace %d: object fraction %g after the first contact %g",
                 (unsigned long long)seed, q, r->trace.fraction, first);
    return first;
}

/* ---- box objects, duplicates -------------------------------------------------------- */

/* An object of a mixed scene: a box (h > 0 somewhere, r 0) or a sphere. */
typedef struct mixed_obj {
    float c[3], h[3], r;
} mixed_obj;

/* Overlap by brute force: interval tests per axis for two boxes, the
 * clamped distance otherwise. */
static int brute_mixed_overlap(const mixed_obj *a, const mixed_obj *b)
{
    double s = 0.0;
    for (int k = 0; k < 3; k++) {
        double lo = fmax((double)a->c[k] - a->h[k], (double)b->c[k] - b->h[k]);
        double hi = fmin((double)a->c[k] + a->h[k], (double)b->c[k] + b->h[k]);
        if (lo > hi)
            s += (lo - hi) * (lo - hi);
    }
    double r = (double)a->r + b->r;
    return s <= r * r;
}

static void test_box_objects_match_brute_force(void **state)
{
    (void)state;
    for (uint64_t seed = 1; seed <= 4; seed++) {
        bsp_synth_options so = bsp_synth_defaults();
        so.num_splits = 200;
        bsp_model *m = bsp_synth_model(seed, &so);
        bsp_world *w = new_world(m, 0);
        bsp_test_rng rng;
        bsp_test_rng_seed(&rng, seed + 77);
        enum { N = 600 };
        mixed_obj *o = calloc(N, sizeof *o);
        for (size_t i = 0; i < N; i++) {
            for (int k = 0; k < 3; k++)
                o[i].c[k] = (float)bsp_test_rng_uniform(&rng, -500, 500);
            if (i % 2) {
                float mins[3], maxs[3];
                for (int k = 0; k < 3; k++) {
                    mins[k] = o[i].c[k] - (float)bsp_test_rng_uniform(&rng, 0, 40);
                    maxs[k] = o[i].c[k] + (float)bsp_test_rng_uniform(&rng, 0, 40);
                }
                assert_int_equal(bsp_world_insert_box(w, (uint32_t)i, mins, maxs), BSP_OK);
                bsp_world_object got = bsp_world_get_object(w, i);
                assert_int_equal(got.flags & BSP_WORLD_OBJECT_BOX, BSP_WORLD_OBJECT_BOX);
                assert_true(got.radius == 0.0f);
                for (int k = 0; k < 3; k++) {
                    /* the kept box covers the given one */
                    assert_true(got.center[k] - got.half_extents[k] <= mins[k]);
                    assert_true(got.center[k] + got.half_extents[k] >= maxs[k]);
                    o[i].c[k] = got.center[k];
                    o[i].h[k] = got.half_extents[k];
                }
            } else {
                o[i].r = (float)bsp_test_rng_uniform(&rng, 0, 40);
                assert_int_equal(bsp_world_insert(w, (uint32_t)i, o[i].c, o[i].r), BSP_OK);
            }
        }
        /* pairs */
        size_t nb = 0;
        for (size_t i = 0; i < N; i++)
            for (size_t j = i + 1; j < N; j++)
                nb += (size_t)brute_mixed_overlap(&o[i], &o[j]);
        bsp_world_count c = bsp_world_pairs(w, NULL, 0);
        if (c.total != nb)
            fail_msg("seed %llu: %zu pairs, brute force %zu", (unsigned long long)seed, c.total, nb);
        bsp_world_pair *pairs = malloc((nb + 1) * sizeof *pairs);
        c = bsp_world_pairs(w, pairs, nb + 1);
        for (size_t i = 0; i < c.written; i++)
            assert_true(brute_mixed_overlap(&o[pairs[i].a], &o[pairs[i].b]));
        free(pairs);
        /* sphere queries and traces of points, spheres and boxes */
        uint32_t ids[N];
        for (int q = 0; q < 150; q++) {
            mixed_obj qs = {{0, 0, 0}, {0, 0, 0}, (float)bsp_test_rng_uniform(&rng, 0, 30)};
            float e[3];
            for (int k = 0; k < 3; k++) {
                qs.c[k] = (float)bsp_test_rng_uniform(&rng, -500, 500);
                e[k] = qs.c[k] + (float)bsp_test_rng_uniform(&rng, -300, 300);
            }
            size_t expect = 0;
            for (size_t i = 0; i < N; i++)
                expect += (size_t)brute_mixed_overlap(&o[i], &qs);
            c = bsp_world_query_sphere(w, qs.c, qs.r, ids, N);
            if (c.total != expect)
                fail_msg("seed %llu query %d: %zu objects, brute force %zu", (unsigned long long)seed,
                         q, c.total, expect);
            for (size_t i = 0; i < c.written; i++)
                assert_true(brute_mixed_overlap(&o[ids[i]], &qs));
            /* the point hull's box is zero: a sphere of qs.r, or with
             * radius 0 a point, against the objects */
            float radius = q % 3 == 0 ? 0.0f : qs.r;
            bsp_world_trace_result r = bsp_world_trace(w, qs.c, e, radius, BSP_WORLD_NO_ID);
            assert_int_equal(r.trace.status, BSP_OK);
            double first = 2.0;
            size_t first_i = 0;
            for (size_t i = 0; i < N; i++) {
                double t = brute_shape_contact(qs.c, e, o[i].c, o[i].h, o[i].r + radius);
                if (t < first) {
                    first = t;
                    first_i = i;
                }
            }
            bsp_trace st = radius > 0.0f ? bsp_trace_sphere(m, &m->hulls[0], qs.c, e, radius, NULL)
                                         : bsp_trace_line(m, &m->hulls[0], qs.c, e);
            if (first < 1.0 && first < (double)st.fraction - 1e-3) {
                if (r.hit != BSP_WORLD_HIT_OBJECT)
                    fail_msg("seed %llu trace %d: hit %d, brute force object %zu at %g",
                             (unsigned long long)seed, q, r.hit, first_i, first);
                assert_true((double)r.trace.fraction <= first + 1e-6);
                /* the object reported touches within the skin of the first contact */
                const mixed_obj *k = &o[r.object];
                double tk = brute_shape_contact(qs.c, e, k->c, k->h, k->r + radius);
                double len = sqrt(bsp_world_dist2(qs.c, e));
                if ((tk - first) * len > 2 * BSP_SKIN_MAX)
                    fail_msg("seed %llu trace %d: object %u at %g, brute force %zu at %g",
                             (unsigned long long)seed, q, r.object, tk, first_i, first);
                if (r.trace.fraction > 0.0f) {
                    double end[3] = {r.trace.end[0], r.trace.end[1], r.trace.end[2]};
                    assert_true(brute_box_dist(end, k->c, k->h) > k->r + radius);
                }
            } else if (first > 1.0) {
                assert_true(r.hit != BSP_WORLD_HIT_OBJECT);
            }
        }
        free(o);
        bsp_world_free(w);
        bsp_model_free(m);
    }
}

static void test_duplicate_ids_refused(void **state)
{
    (void)state;
    bsp_model *m = one_plane();
    bsp_world *w = new_world(m, 0);
    const float a[3] = {1, 0, 0}, b[3] = {2, 0, 0};
    assert_int_equal(bsp_world_insert(w, 7, a, 1), BSP_OK);
    assert_int_equal(bsp_world_insert(w, 7, b, 1), BSP_ERR_DUPLICATE);
    assert_int_equal(bsp_world_insert_box(w, 7, a, b), BSP_ERR_DUPLICATE);
    assert_string_equal(bsp_status_name(BSP_ERR_DUPLICATE), "BSP_ERR_DUPLICATE");
    /* nothing of the refused object is left: one object, no pair (7, 7) */
    assert_int_equal(bsp_world_get_info(w).num_objects, 1);
    assert_int_equal(bsp_world_pairs(w, NULL, 0).total, 0);
    /* a batch stops at the repeated id, the ones before it stay */
    const uint32_t ids[4] = {8, 9, 8, 10};
    const float xyz[12] = {1, 0, 0, 2, 0, 0, 3, 0, 0, 4, 0, 0};
    const float radii[4] = {1, 1, 1, 1};
    size_t done = 99;
    assert_int_equal(bsp_world_insert_many(w, ids, xyz, radii, 4, &done), BSP_ERR_DUPLICATE);
    assert_int_equal(done, 2);
    assert_int_equal(bsp_world_get_info(w).num_objects, 3);
    /* a new frame forgets the ids; many ids grow the set */
    bsp_world_begin_frame(w);
    assert_int_equal(bsp_world_insert(w, 7, b, 1), BSP_OK);
    for (uint32_t i = 100; i < 5000; i++)
        assert_int_equal(bsp_world_insert(w, i, a, 0), BSP_OK);
    for (uint32_t i = 100; i < 5000; i += 97)
        assert_int_equal(bsp_world_insert(w, i, b, 0), BSP_ERR_DUPLICATE);
    assert_int_equal(bsp_world_insert(w, 7, a, 0), BSP_ERR_DUPLICATE);
    /* boxes: bad input */
    const float bad[3] = {NAN, 0, 0};
    assert_int_equal(bsp_world_insert_box(NULL, 1, a, b), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_insert_box(w, 1, NULL, b), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_insert_box(w, 1, bad, b), BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_insert_box(w, 1, a, bad), BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_insert_box(w, 1, a, NULL), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_insert_box(w, 1, b, a), BSP_ERR_RANGE);
    assert_int_equal(bsp_world_insert_box(w, BSP_WORLD_NO_ID, a, b), BSP_ERR_RANGE);
    bsp_world_free(w);
    bsp_model_free(m);
}

static void test_sweep_sphere(void **state)
{
    (void)state;
    const float s[3] = {0, 0, 0}, d[3] = {10, 0, 0}, c[3] = {5, 0, 0}, c2[3] = {5, 3, 0};
    double t;
    int in0, in1;
    assert_int_equal(bsp_world_sweep_sphere(s, d, 1, c, 1, &t, &in0, &in1), 1);
    assert_true(fabs(t - 0.3) < 1e-12);
    assert_int_equal(in0, 0);
    assert_int_equal(in1, 0);
    /* grazing miss and tangent hit */
    assert_int_equal(bsp_world_sweep_sphere(s, d, 1, c2, 1.5f, &t, &in0, &in1), 0);
    assert_int_equal(bsp_world_sweep_sphere(s, d, 1.5f, c2, 1.5f, &t, &in0, &in1), 1);
    assert_true(fabs(t - 0.5) < 1e-9);
    /* moving away from an object it starts in */
    const float back[3] = {-10, 0, 0};
    assert_int_equal(bsp_world_sweep_sphere(c, back, 0, c, 2, &t, &in0, &in1), 1);
    assert_true(t == 0.0 && in0 && !in1);
    /* does not reach */
    const float shortd[3] = {2, 0, 0};
    assert_int_equal(bsp_world_sweep_sphere(s, shortd, 1, c, 1, &t, &in0, &in1), 0);
    /* zero-length segments */
    const float zero[3] = {0, 0, 0};
    assert_int_equal(bsp_world_sweep_sphere(s, zero, 1, c, 1, &t, &in0, &in1), 0);
    assert_int_equal(bsp_world_sweep_sphere(c, zero, 1, c, 1, &t, &in0, &in1), 1);
    assert_true(in0 && in1);
}

/* An object hit ends at the brute force's fraction, except where that end
 * lies in the static solid the segment starts in: then, as for every hit
 * (bsp_trace), it is pulled back to a free point, or to the start at
 * fraction 0 when there is none. */
static void assert_object_hit_fraction(const bsp_world *w, const bsp_trace *tr, const float s[3],
                                       double tobj)
{
    if (tr->fraction == (float)tobj)
        return;
    assert_true(tr->start_solid && tr->fraction < (float)tobj);
    if (tr->fraction == 0.0f && memcmp(tr->end, s, sizeof tr->end) == 0)
        return;
    int c = bsp_world_point_contents(w, tr->end);
    assert_true(c != BSP_CONTENTS_SOLID && c != BSP_CONTENTS_SKY);
}

/* One world trace of a sphere (radius 0: a point) against the brute
 * force over the objects and the static sweep on its own: the nearest
 * object when it comes before the level, else the level's hit or none.
 * The work the trace did is added to *stats. */
static void check_world_trace(const bsp_world *w, const bsp_model *m, const scene_obj *o, size_t n,
                              const float s[3], const float e[3], float radius, uint32_t ignore,
                              uint64_t seed, int q, bsp_world_stats *stats)
{
    bsp_trace ss = radius > 0.0f ? bsp_trace_sphere(m, &m->hulls[0], s, e, radius, NULL)
                                 : bsp_trace_line(m, &m->hulls[0], s, e);
    assert_int_equal(ss.status, BSP_OK);
    double tobj = 2.0, contact = 2.0;
    int in;
    int obj = brute_object_hit(o, n, s, e, radius, ignore, &tobj, &contact, &in);
    bsp_world_trace_result t = bsp_world_trace_counted(w, s, e, radius, ignore, stats);
    assert_int_equal(t.trace.status, BSP_OK);
    if (t.trace.start_solid != (in | ss.start_solid))
        fail_msg("seed %llu trace %d: start_solid %d, brute force %d",
                 (unsigned long long)seed, q, t.trace.start_solid, in);
    if (obj >= 0 && (float)tobj < ss.fraction) {
        if (t.hit != BSP_WORLD_HIT_OBJECT || t.object != (uint32_t)obj)
            fail_msg("seed %llu trace %d: hit %d object %u, brute force object %d at %g",
                     (unsigned long long)seed, q, t.hit, t.object, obj, tobj);
        assert_int_equal(t.object_id, (uint32_t)obj);
        assert_object_hit_fraction(w, &t.trace, s, tobj);
        assert_int_equal(t.trace.contents, BSP_CONTENTS_SOLID);
        assert_int_equal(t.submodel, -1);
        float len = sqrtf(t.trace.plane.normal[0] * t.trace.plane.normal[0] +
                          t.trace.plane.normal[1] * t.trace.plane.normal[1] +
                          t.trace.plane.normal[2] * t.trace.plane.normal[2]);
        assert_float_equal(len, 1.0f, 1e-5f);
        /* the end keeps clear of the object, unless the trace began at it */
        if (t.trace.fraction > 0.0f) {
            double gap = sqrt(bsp_world_dist2(t.trace.end, o[obj].c)) - o[obj].r - radius;
            if (gap < BSP_SKIN * 0.9)
                fail_msg("seed %llu trace %d: end %g from object %d", (unsigned long long)seed,
                         q, gap, obj);
        }
    } else if (ss.fraction < 1.0f) {
        if (t.hit != BSP_WORLD_HIT_STATIC)
            fail_msg("seed %llu trace %d: hit %d, the static sweep hits at %g",
                     (unsigned long long)seed, q, t.hit, ss.fraction);
        assert_true(t.trace.fraction == ss.fraction);
        assert_memory_equal(t.trace.end, ss.end, sizeof ss.end);
        assert_memory_equal(&t.trace.plane, &ss.plane, sizeof ss.plane);
        assert_int_equal(t.submodel, 0);
    } else {
        assert_int_equal(t.hit, BSP_WORLD_HIT_NONE);
        assert_true(t.trace.fraction == 1.0f);
        assert_int_equal(t.submodel, -1);
        assert_int_equal(t.object, BSP_WORLD_NO_ID);
    }
}

static void test_trace_matches_brute_force(void **state)
{
    (void)state;
    for (uint64_t seed = 1; seed <= 9; seed++) {
        bsp_synth_options so = bsp_synth_defaults();
        /* first the open room, whose walls are the only static surfaces,
         * then rooms cut by axial and oblique planes into solid and empty */
        int open_room = seed <= 6;
        so.num_splits = open_room ? 0 : 300;
        so.solid_fraction = open_room ? 0 : 0.3;
        bsp_model *m = bsp_synth_model(seed, &so);
        bsp_world *w = new_world(m, 0);
        bsp_test_rng rng;
        bsp_test_rng_seed(&rng, seed + 1000);
        size_t n = 200 * seed;
        scene_obj *o = malloc(n * sizeof *o);
        random_scene(&rng, o, n, so.extent * 0.95, 40);
        insert_scene(w, o, n);
        for (int q = 0; q < 200; q++) {
            float s[3], e[3];
            for (int k = 0; k < 3; k++) {
                s[k] = (float)bsp_test_rng_uniform(&rng, -1000, 1000);
                e[k] = (float)bsp_test_rng_uniform(&rng, -1500, 1500);
            }
            float radius = q % 3 == 0 ? 0.0f : (float)bsp_test_rng_uniform(&rng, 0, 30);
            uint32_t ignore = q % 5 == 0 ? (uint32_t)bsp_test_rng_int(&rng, 0, (int)n - 1)
                                         : BSP_WORLD_NO_ID;
            /* walls: the first face of the box [-1024, 1024]^3 the segment leaves through */
            double wall = 1.0;
            int wall_axis = -1;
            for (int k = 0; k < 3; k++) {
                double dk = (double)e[k] - s[k];
                double lim = dk > 0 ? 1024.0 : -1024.0;
                if (dk != 0.0 && fabs(e[k]) > 1024.0) {
                    double tk = (lim - s[k]) / dk;
                    if (tk < wall) {
                        wall = tk;
                        wall_axis = k;
                    }
                }
            }
            bsp_trace st = bsp_trace_line(m, &m->hulls[0], s, e);
            assert_int_equal(st.status, BSP_OK);
            if (!open_room) {
                /* the walls are checked in the open rooms */
            } else if (wall_axis >= 0) {
                /* the sweep stops the skin short of the wall, along the segment */
                double dk = fabs((double)e[wall_axis] - s[wall_axis]);
                if (!(st.fraction < 1.0f) || st.fraction > wall + 1e-6 ||
                    st.fraction < wall - BSP_SKIN / dk * 1.01 - 1e-6)
                    fail_msg("seed %llu trace %d: static fraction %g, wall at %g",
                             (unsigned long long)seed, q, st.fraction, wall);
                assert_true(fabsf(st.plane.normal[wall_axis]) == 1.0f);
                assert_true(st.plane.normal[wall_axis] * (e[wall_axis] - s[wall_axis]) < 0);
            } else {
                assert_true(st.fraction == 1.0f);
            }
            check_world_trace(w, m, o, n, s, e, radius, ignore, seed, q, NULL);
        }
        free(o);
        bsp_world_free(w);
        bsp_model_free(m);
    }
}

/* ---- the work of a crowded cell ------------------------------------------------------ */

/* 20,000 objects in one room of 2,048 units (the open synthetic room:
 * one cell holds almost all of them), in four kinds of crowd: uniform
 * (radii 4-48, the bench's), 16 tight clusters (radii 0.5-3), one pile on
 * an 8-unit cube (radii 0.02-0.05, every 100th object given twice so that
 * touching pairs exist), and mixed radii (0.5-2, and ten of 300-600). */
enum { CROWD_N = 20000, CROWD_KINDS = 4 };

static void crowd_scene(int kind, bsp_test_rng *rng, scene_obj *o, size_t n)
{
    float cluster[16][3];
    for (int c = 0; c < 16; c++)
        for (int k = 0; k < 3; k++)
            cluster[c][k] = (float)bsp_test_rng_uniform(rng, -900, 900);
    for (size_t i = 0; i < n; i++) {
        for (int k = 0; k < 3; k++) {
            double u = bsp_test_rng_uniform(rng, -1, 1);
            o[i].c[k] = kind == 1 ? cluster[i % 16][k] + (float)(40 * u)
                        : kind == 2 ? (float)(4 + 4 * u)
                                    : (float)(950 * u);
        }
        o[i].r = (float)(kind == 0   ? bsp_test_rng_uniform(rng, 4, 48)
                         : kind == 1 ? bsp_test_rng_uniform(rng, 0.5, 3)
                         : kind == 2 ? bsp_test_rng_uniform(rng, 0.02, 0.05)
                         : i % 2000 == 7 ? bsp_test_rng_uniform(rng, 300, 600)
                                         : bsp_test_rng_uniform(rng, 0.5, 2));
        if (kind == 2 && i % 100 == 99)
            o[i] = o[i - 1];
    }
}

/* The work a query may do in a crowded cell, per kind of crowd: pair
 * tests (sphere against sphere) per object plus per pair found, and the
 * objects a sphere query (radius 8 or 64) or a trace (up to 256 units,
 * radius 0-8) may visit: at most `per_near` times the objects whose
 * spheres reach the query's box (the box around the sphere, or around
 * the swept segment) plus `extra`. Scanning the cell would visit 20,000
 * each time, and pairs by cubes of the largest radius would test about
 * 4,000 per object in the mixed crowd (the ten large radii make the
 * cubes 1,200 wide) and all 10,000 per object in the pile. The bounds
 * are about twice what was measured (the counts are printed; measured
 * in the comments). */
static const struct {
    double tests_per_object, tests_per_pair, per_near, extra;
} crowd_bound[CROWD_KINDS] = {
    {48, 4, 2, 250},  /* uniform: 25.5 tests an object; at most 106 visits beyond */
    {12, 4, 2, 2000}, /* clusters: 5.7; 882 (a cube of the coarse grid holds a cluster's edge) */
    {12, 4, 2, 4000}, /* pile: 5.7; 1,921 (every query reaches much of the pile) */
    {20, 4, 2, 60},   /* mixed radii: 9.2; 23 */
};

/* Objects whose spheres reach the box [lo, hi] (by brute force). */
static size_t crowd_near(const scene_obj *o, size_t n, const float lo[3], const float hi[3])
{
    size_t near = 0;
    for (size_t i = 0; i < n; i++)
        near += o[i].c[0] + o[i].r >= lo[0] && o[i].c[0] - o[i].r <= hi[0] && o[i].c[1] + o[i].r >= lo[1] &&
                o[i].c[1] - o[i].r <= hi[1] && o[i].c[2] + o[i].r >= lo[2] && o[i].c[2] - o[i].r <= hi[2];
    return near;
}

/* One query's visits against its bound; the most it visited beyond
 * per_near times the near ones, so far. */
static void crowd_visits(int kind, const char *what, uint64_t seed, int q, size_t visited, size_t near,
                         double *worst)
{
    double beyond = (double)visited - crowd_bound[kind].per_near * (double)near;
    if (beyond > crowd_bound[kind].extra)
        fail_msg("seed %llu %s %d: %zu objects visited, %zu near, bound %.0f", (unsigned long long)seed, what, q,
                 visited, near, crowd_bound[kind].per_near * (double)near + crowd_bound[kind].extra);
    *worst = beyond > *worst ? beyond : *worst;
}

static void test_crowded_cell_work_is_bounded(void **state)
{
    (void)state;
    bsp_synth_options so = bsp_synth_defaults();
    so.num_splits = 0;
    so.solid_fraction = 0;
    bsp_model *m = bsp_synth_model(12, &so);
    assert_non_null(m);
    scene_obj *o = malloc(CROWD_N * sizeof *o);
    uint32_t *got = malloc(CROWD_N * sizeof *got), *brute = malloc(CROWD_N * sizeof *brute);
    for (int kind = 0; kind < CROWD_KINDS; kind++) {
        uint64_t seed = 1200 + (uint64_t)kind;
        bsp_test_rng rng;
        bsp_test_rng_seed(&rng, seed);
        crowd_scene(kind, &rng, o, CROWD_N);
        bsp_world *w = new_world(m, 0);
        insert_scene_many(w, o, CROWD_N);
        /* one crowded cell: the objects near the walls reach the solid
         * around the room too */
        size_t most = 0;
        for (size_t t = 0; t < w->num_touched; t++)
            most = w->cells[w->touched[t]].count > most ? w->cells[w->touched[t]].count : most;
        assert_true(most >= CROWD_N * 95 / 100);

        bsp_world_stats st;
        memset(&st, 0, sizeof st);
        bsp_world_count pc = bsp_world_pairs_counted(w, NULL, 0, &st);
        assert_int_equal(pc.status, BSP_OK);
        double bound = crowd_bound[kind].tests_per_object * CROWD_N + crowd_bound[kind].tests_per_pair * pc.total;
        printf("crowd %d: %zu pairs, %zu sphere tests (bound %.0f), %zu cube lookups\n", kind, pc.total,
               st.sphere_tests, bound, st.cubes);
        if ((double)st.sphere_tests > bound)
            fail_msg("seed %llu: %zu pair tests for %zu pairs, bound %.0f", (unsigned long long)seed,
                     st.sphere_tests, pc.total, bound);
        check_pairs(w, o, CROWD_N, seed);

        size_t sum = 0, sum_near = 0;
        double worst = -1e9;
        enum { Q = 200 };
        for (int q = 0; q < Q; q++) {
            float c[3];
            int close = q % 2;
            for (int k = 0; k < 3; k++)
                c[k] = close ? o[bsp_test_rng_int(&rng, 0, CROWD_N - 1)].c[k] + (float)bsp_test_rng_uniform(&rng, -20, 20)
                            : (float)bsp_test_rng_uniform(&rng, -1000, 1000);
            float r = q % 4 < 2 ? 8.0f : 64.0f;
            memset(&st, 0, sizeof st);
            bsp_world_count k = bsp_world_query_sphere_counted(w, c, r, got, CROWD_N, &st);
            assert_int_equal(k.status, BSP_OK);
            size_t nb = 0;
            for (size_t i = 0; i < CROWD_N; i++)
                if (bsp_world_spheres_overlap(o[i].c, o[i].r, c, r))
                    brute[nb++] = (uint32_t)i;
            if (k.total != nb)
                fail_msg("seed %llu query %d: %zu objects, brute force %zu", (unsigned long long)seed, q,
                         k.total, nb);
            qsort(got, nb, sizeof *got, cmp_u32);
            assert_memory_equal(got, brute, nb * sizeof *got);
            float lo[3] = {c[0] - r, c[1] - r, c[2] - r}, hi[3] = {c[0] + r, c[1] + r, c[2] + r};
            size_t near = crowd_near(o, CROWD_N, lo, hi);
            crowd_visits(kind, "query", seed, q, st.visited, near, &worst);
            sum += st.visited;
            sum_near += near;
        }
        printf("crowd %d: sphere queries visit %.1f objects on average, %.1f near; at most %.0f beyond twice the near ones\n",
               kind, (double)sum / Q, (double)sum_near / Q, worst);

        sum = sum_near = 0;
        worst = -1e9;
        for (int q = 0; q < Q; q++) {
            float s[3], e[3];
            const float *at = o[bsp_test_rng_int(&rng, 0, CROWD_N - 1)].c;
            for (int k = 0; k < 3; k++) {
                s[k] = at[k] + (float)bsp_test_rng_uniform(&rng, -30, 30);
                e[k] = s[k] + (float)bsp_test_rng_uniform(&rng, -148, 148);
            }
            float radius = q % 3 == 0 ? 0.0f : (float)bsp_test_rng_uniform(&rng, 0, 8);
            memset(&st, 0, sizeof st);
            check_world_trace(w, m, o, CROWD_N, s, e, radius, q % 5 == 0 ? (uint32_t)q : BSP_WORLD_NO_ID, seed, q,
                              &st);
            float lo[3], hi[3];
            for (int k = 0; k < 3; k++) {
                lo[k] = (s[k] < e[k] ? s[k] : e[k]) - radius;
                hi[k] = (s[k] < e[k] ? e[k] : s[k]) + radius;
            }
            size_t near = crowd_near(o, CROWD_N, lo, hi);
            crowd_visits(kind, "trace", seed, q, st.visited, near, &worst);
            sum += st.visited;
            sum_near += near;
        }
        printf("crowd %d: traces visit %.1f objects on average, %.1f near; at most %.0f beyond twice the near ones\n", kind,
               (double)sum / Q, (double)sum_near / Q, worst);
        bsp_world_free(w);
    }
    free(o);
    free(got);
    free(brute);
    bsp_model_free(m);
}

/* Strongest contents, as the world ranks them. */
static int stronger(int a, int b)
{
    static const int rank[7] = {0, 0, 5, 2, 3, 4, 1}; /* by -contents: empty solid water slime lava sky */
    return rank[-a] > rank[-b] ? a : b;
}

/* A compiled level with brush entities: pairs and queries against brute
 * force; traces and contents against each part swept on its own. */
static void test_compiled_level(void **state)
{
    (void)state;
    int kinds[4] = {0, 0, 0, 0};
    for (uint64_t seed = 1; seed <= 3; seed++) {
        bsp_levelgen_options lo = bsp_levelgen_defaults();
        lo.num_brushes = 50;
        lo.num_entities = 3;
        size_t len;
        char *text = bsp_levelgen(seed, &lo, &len);
        assert_non_null(text);
        bsp_error err;
        bsp_model *m = bsp_compile_map(text, len, NULL, &err);
        free(text);
        if (!m)
            fail_msg("seed %llu: %s", (unsigned long long)seed, err.message);
        int subs = bsp_model_get_info(m).num_submodels;
        assert_true(subs >= 2);
        for (int hull = 0; hull < 2; hull++) {
            bsp_world *w = new_world(m, hull);
            bsp_test_rng rng;
            bsp_test_rng_seed(&rng, seed * 101 + (uint64_t)hull);
            enum { N = 1500 };
            scene_obj *o = malloc(N * sizeof *o);
            random_scene(&rng, o, N, lo.extent, 40);
            insert_scene_many(w, o, N);
            check_pairs(w, o, N, seed);
            check_queries(w, o, N, &rng, lo.extent, 40, seed);

            float origin[8][3];
            for (int sm = 1; sm < subs && sm < 8; sm++) {
                for (int k = 0; k < 3; k++)
                    origin[sm][k] = (float)bsp_test_rng_uniform(&rng, -200, 200);
                assert_int_equal(bsp_world_set_submodel(w, sm, origin[sm]), BSP_OK);
            }
            int placed = subs < 8 ? subs : 8;
            for (int q = 0; q < 300; q++) {
                float s[3], e[3];
                for (int k = 0; k < 3; k++) {
                    s[k] = (float)bsp_test_rng_uniform(&rng, -1100, 1100);
                    e[k] = s[k] + (float)bsp_test_rng_uniform(&rng, -600, 600);
                }
                if (q % 2 && placed > 1) {
                    /* aim at a door */
                    int sm = 1 + q / 2 % (placed - 1);
                    float bmin[3], bmax[3];
                    assert_int_equal(bsp_model_submodel_bounds(m, sm, bmin, bmax), BSP_OK);
                    for (int k = 0; k < 3; k++)
                        e[k] = origin[sm][k] + 0.5f * (bmin[k] + bmax[k]) +
                               (float)bsp_test_rng_uniform(&rng, -8, 8);
                }
                /* a world over the point hull sweeps a sphere, one over a
                 * box hull that box */
                float radius = hull == 0 ? (float)bsp_test_rng_uniform(&rng, 0, 16) : 0.0f;
                const bsp_hull *h0 = bsp_model_hull(m, 0, hull);
                /* each part on its own, nearest reported fraction first */
                bsp_trace best = radius > 0.0f ? bsp_trace_sphere(m, h0, s, e, radius, NULL)
                                               : bsp_trace_line(m, h0, s, e);
                int best_hit = best.fraction < 1.0f ? BSP_WORLD_HIT_STATIC : BSP_WORLD_HIT_NONE;
                int best_sub = best_hit ? 0 : -1, start_solid = best.start_solid;
                int contents = bsp_point_contents(m, h0, s);
                for (int sm = 1; sm < placed; sm++) {
                    const float *og = origin[sm];
                    float ls[3] = {s[0] - og[0], s[1] - og[1], s[2] - og[2]};
                    float le[3] = {e[0] - og[0], e[1] - og[1], e[2] - og[2]};
                    const bsp_hull *hs = bsp_model_hull(m, sm, hull);
                    bsp_trace t = radius > 0.0f ? bsp_trace_sphere(m, hs, ls, le, radius, NULL)
                                                : bsp_trace_line(m, hs, ls, le);
                    start_solid |= t.start_solid;
                    contents = stronger(contents, bsp_point_contents(m, hs, ls));
                    if (t.fraction < best.fraction) {
                        for (int k = 0; k < 3; k++)
                            t.end[k] += og[k];
                        t.plane.dist += t.plane.normal[0] * og[0] + t.plane.normal[1] * og[1] +
                                        t.plane.normal[2] * og[2];
                        best = t;
                        best_hit = BSP_WORLD_HIT_SUBMODEL;
                        best_sub = sm;
                    }
                }
                bsp_world_trace_result r = bsp_world_trace(w, s, e, radius, BSP_WORLD_NO_ID);
                assert_int_equal(r.trace.status, BSP_OK);
                assert_int_equal(bsp_world_point_contents(w, s), contents);
                int object_first;
                if (hull == 0) {
                    double tobj = 2.0, contact = 2.0;
                    int in;
                    int obj = brute_object_hit(o, N, s, e, radius, BSP_WORLD_NO_ID, &tobj, &contact, &in);
                    start_solid |= in;
                    object_first = obj >= 0 && (float)tobj < best.fraction;
                    if (object_first) {
                        assert_int_equal(r.object, (uint32_t)obj);
                        assert_object_hit_fraction(w, &r.trace, s, tobj);
                    }
                } else {
                    int in;
                    double first = check_box_objects(o, N, s, e, h0->mins, h0->maxs, &r, seed, q, &in);
                    start_solid |= in;
                    object_first = first < best.fraction || (r.hit == BSP_WORLD_HIT_OBJECT &&
                                                            r.trace.fraction < best.fraction);
                }
                if (object_first) {
                    assert_int_equal(r.hit, BSP_WORLD_HIT_OBJECT);
                } else {
                    if (r.hit != best_hit || r.submodel != best_sub)
                        fail_msg("seed %llu hull %d trace %d: hit %d submodel %d, parts give %d %d",
                                 (unsigned long long)seed, hull, q, r.hit, r.submodel, best_hit,
                                 best_sub);
                    assert_true(r.trace.fraction == best.fraction);
                    assert_memory_equal(r.trace.end, best.end, sizeof best.end);
                    assert_memory_equal(&r.trace.plane, &best.plane, sizeof best.plane);
                    assert_int_equal(r.trace.contents, best.contents);
                }
                assert_int_equal(r.trace.start_solid, start_solid);
                kinds[r.hit]++;
            }
            free(o);
            bsp_world_free(w);
        }
        bsp_model_free(m);
    }
    /* every kind of first hit was compared */
    for (int k = 0; k < 4; k++)
        if (kinds[k] < 10)
            fail_msg("only %d traces of hit kind %d", kinds[k], k);
}

static void test_trace_checks_input(void **state)
{
    (void)state;
    bsp_model *m = one_plane();
    bsp_world *w = new_world(m, 0);
    const float a[3] = {1, 0, 0}, b[3] = {2, 0, 0}, bad[3] = {NAN, 0, 0};
    assert_int_equal(bsp_world_trace(NULL, a, b, 0, 0).trace.status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_trace(w, NULL, b, 0, 0).trace.status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_trace(w, a, NULL, 0, 0).trace.status, BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_world_trace(w, bad, b, 0, 0).trace.status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_trace(w, a, bad, 0, 0).trace.status, BSP_ERR_NONFINITE);
    assert_int_equal(bsp_world_trace(w, a, b, NAN, 0).trace.status, BSP_ERR_NONFINITE);
    bsp_world_trace_result t = bsp_world_trace(w, a, b, -1, 0);
    assert_int_equal(t.trace.status, BSP_ERR_RANGE);
    assert_int_equal(t.hit, BSP_WORLD_HIT_NONE);
    /* into the solid half: the plane at 2/3, the end the skin before it */
    const float c[3] = {-1, 0, 0};
    t = bsp_world_trace(w, b, c, 0, BSP_WORLD_NO_ID);
    assert_int_equal(t.trace.status, BSP_OK);
    assert_int_equal(t.hit, BSP_WORLD_HIT_STATIC);
    assert_float_equal(t.trace.fraction, 2.0f / 3.0f - BSP_SKIN / 3.0f, 1e-6f);
    /* an object at the same distance as the wall: the wall keeps the tie */
    const float at[3] = {-0.5f, 0, 0};
    assert_int_equal(bsp_world_insert(w, 4, at, 0.5f), BSP_OK);
    t = bsp_world_trace(w, b, c, 0, BSP_WORLD_NO_ID);
    assert_int_equal(t.hit, BSP_WORLD_HIT_STATIC);
    /* a nearer object wins, unless ignored */
    const float near[3] = {1, 0, 0};
    assert_int_equal(bsp_world_insert(w, 5, near, 0.5f), BSP_OK);
    t = bsp_world_trace(w, b, c, 0, BSP_WORLD_NO_ID);
    assert_int_equal(t.hit, BSP_WORLD_HIT_OBJECT);
    assert_int_equal(t.object_id, 5);
    assert_int_equal(t.object, 1);
    /* touches at x = 1.5, fraction 1/6; ends the skin before that */
    assert_float_equal(t.trace.fraction, 0.5f / 3.0f - BSP_SKIN / 3.0f, 1e-6f);
    assert_float_equal(t.trace.end[0], 1.5f + BSP_SKIN, 1e-5f);
    assert_float_equal(t.trace.plane.normal[0], 1.0f, 1e-6f);
    assert_float_equal(t.trace.plane.dist, 1.5f, 1e-6f);
    t = bsp_world_trace(w, b, c, 0, 5);
    assert_int_equal(t.hit, BSP_WORLD_HIT_STATIC);
    /* starting inside an object and leaving it: start_solid, not blocked */
    t = bsp_world_trace(w, near, b, 0, BSP_WORLD_NO_ID);
    assert_int_equal(t.hit, BSP_WORLD_HIT_NONE);
    assert_int_equal(t.trace.start_solid, 1);
    assert_int_equal(t.trace.all_solid, 0);
    assert_true(t.trace.fraction == 1.0f);
    /* staying inside: all_solid, blocked at once */
    const float near2[3] = {1.2f, 0, 0};
    t = bsp_world_trace(w, near, near2, 0, BSP_WORLD_NO_ID);
    assert_int_equal(t.hit, BSP_WORLD_HIT_OBJECT);
    assert_int_equal(t.trace.all_solid, 1);
    assert_true(t.trace.fraction == 0.0f);
    bsp_world_free(w);
    bsp_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_create_checks_arguments),
        cmocka_unit_test(test_create_rejects_bad_trees),
        cmocka_unit_test(test_create_rejects_too_deep),
        cmocka_unit_test(test_insert_one_plane),
        cmocka_unit_test(test_insert_checks_input),
        cmocka_unit_test(test_single_leaf_hull),
        cmocka_unit_test(test_crowded_leaf_touching_row),
        cmocka_unit_test(test_crowded_cells),
        cmocka_unit_test(test_pairs_and_queries_match_brute_force),
        cmocka_unit_test(test_cut_changes_no_answer),
        cmocka_unit_test(test_same_inputs_same_output),
        cmocka_unit_test(test_insert_many_equals_single),
        cmocka_unit_test(test_insert_grid_same_as_root),
        cmocka_unit_test(test_query_checks_input),
        cmocka_unit_test(test_begin_frame_drops_everything),
        cmocka_unit_test(test_frame_stamp_wraps),
        cmocka_unit_test(test_memory_flat_across_frames),
        cmocka_unit_test(test_queries_allocate_nothing),
        cmocka_unit_test(test_out_of_memory_leaves_world_unchanged),
        cmocka_unit_test(test_submodels_and_contents),
        cmocka_unit_test(test_contents_strength),
        cmocka_unit_test(test_sweep_sphere),
        cmocka_unit_test(test_box_objects_match_brute_force),
        cmocka_unit_test(test_duplicate_ids_refused),
        cmocka_unit_test(test_trace_matches_brute_force),
        cmocka_unit_test(test_crowded_cell_work_is_bounded),
        cmocka_unit_test(test_trace_checks_input),
        cmocka_unit_test(test_compiled_level),
    };
    return cmocka_run_group_tests_name("world", tests, NULL, NULL);
}
