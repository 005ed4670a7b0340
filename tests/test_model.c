/* The model: flattening (src/runtime/model.c bsp_model_build) and the .bsph file. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <dirent.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "bsphull_compile.h"
#include "mem.h"
#include "model.h"
#include "levelgen.h"
#include "synthtree.h"
#include "testutil.h"

#define E BSP_CONTENTS_EMPTY
#define S BSP_CONTENTS_SOLID
#define W BSP_CONTENTS_WATER
#define L BSP_CONTENTS_LAVA

/* ---- hand-made input ------------------------------------------------------ */

static const bsp_dplane test_planes[] = {
    {{1, 0, 0}, 0},      /* 0: x >= 0 */
    {{-1, 0, 0}, -10},   /* 1: x <= 10, stored flipped as x >= 10 */
    {{0, 0, 1}, 0},      /* 2: z >= 0 */
    {{0.6, 0.8, 0}, 2},  /* 3: oblique */
    {{1, 0, 0}, 0},      /* 4: duplicate of 0 */
    {{0, -1, 0}, 5},     /* 5: y <= -5, stored flipped as y >= -5 */
    {{0, 0, -1}, -0.0},  /* 6: z <= 0 with a negative zero dist */
};

/* Deliberately out of preorder: the root is node 3. */
static const bsp_cnode tree_a[] = {
    {4, {S, 4}},  /* 0: duplicate plane; back collapses to LAVA */
    {1, {2, S}},  /* 1: flipped plane: children swap */
    {3, {E, W}},  /* 2 */
    {0, {1, 0}},  /* 3: root */
    {2, {L, L}},  /* 4: equal leaves: collapses */
};

static const bsp_cnode tree_b[] = {
    {2, {E, S}},
};

static const bsp_cnode tree_c[] = {
    {0, {1, E}},
    {5, {S, E}},
};

static const bsp_submodel test_subs[2] = {
    {{-10, -10, -10}, {10, 10, 10}, {0, 0, 0}, 0},
    {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 0},
};

static bsp_build_hull test_hulls[4];

static bsp_build_input test_input(void)
{
    static const float zero[3] = {0, 0, 0}, pmin[3] = {-16, -16, -24}, pmax[3] = {16, 16, 32};
    memset(test_hulls, 0, sizeof test_hulls);
    test_hulls[0].nodes = tree_a;
    test_hulls[0].num_nodes = 5;
    test_hulls[0].root = 3;
    test_hulls[1].nodes = tree_b;
    test_hulls[1].num_nodes = 1;
    test_hulls[1].root = 0;
    test_hulls[2].root = S;
    test_hulls[3].nodes = tree_c;
    test_hulls[3].num_nodes = 2;
    test_hulls[3].root = 0;
    for (int k = 0; k < 4; k++) {
        memcpy(test_hulls[k].mins, (k % 2) ? pmin : zero, sizeof zero);
        memcpy(test_hulls[k].maxs, (k % 2) ? pmax : zero, sizeof zero);
    }
    bsp_build_input in;
    memset(&in, 0, sizeof in);
    in.planes = test_planes;
    in.num_planes = sizeof test_planes / sizeof test_planes[0];
    in.num_submodels = 2;
    in.num_hulls = 2;
    in.hulls = test_hulls;
    in.submodels = test_subs;
    in.dropped_brushes = 3;
    return in;
}

static bsp_model *test_model(void)
{
    bsp_build_input in = test_input();
    bsp_error err;
    bsp_model *m = bsp_model_build(&in, &err);
    if (!m)
        print_error("build failed: %s\n", err.message);
    assert_non_null(m);
    return m;
}

/* Build input of up to two submodels (zero bounds) of num_hulls hulls. */
static bsp_build_input build_input(const bsp_dplane *planes, size_t num_planes, int num_submodels, int num_hulls,
                                   const bsp_build_hull *hulls)
{
    static const bsp_submodel zero_subs[2];
    assert_true(num_submodels >= 1 && num_submodels <= 2);
    bsp_build_input in;
    memset(&in, 0, sizeof in);
    in.planes = planes;
    in.num_planes = num_planes;
    in.num_submodels = num_submodels;
    in.num_hulls = num_hulls;
    in.hulls = hulls;
    in.submodels = zero_subs;
    return in;
}

/* One hull over a caller's nodes. */
static bsp_model *build_one(const bsp_cnode *nodes, size_t n, int32_t root, bsp_error *err)
{
    return bsp_synth_tree_model(test_planes, sizeof test_planes / sizeof test_planes[0], nodes, n, root,
                                err);
}

static void assert_node(const bsp_node *n, int32_t plane, int32_t c0, int32_t c1)
{
    assert_int_equal(n->plane, plane);
    assert_int_equal(n->child[0], c0);
    assert_int_equal(n->child[1], c1);
}

static void assert_plane(const bsp_plane *p, float x, float y, float z, float d)
{
    assert_true(p->normal[0] == x && p->normal[1] == y && p->normal[2] == z && p->dist == d);
    assert_false(signbit(p->normal[0]) || signbit(p->normal[1]) || signbit(p->normal[2]));
}

/* ---- build -------------------------------------------------------------------- */

static void test_build_flattens_in_preorder(void **state)
{
    (void)state;
    bsp_model *m = test_model();
    /* hull 0: root 3 -> [0]; flipped node 1 -> [1] with SOLID in front;
     * oblique node 2 -> [2]; node 0 -> [3], its collapsed back LAVA.
     * hull 1: [4]. hull 3: [5], [6]. */
    assert_int_equal(m->num_nodes, 7);
    assert_node(&m->nodes[0], 0, 1, 3);
    assert_node(&m->nodes[1], 1, S, 2);
    assert_node(&m->nodes[2], 2, E, W);
    assert_node(&m->nodes[3], 0, S, L);
    assert_node(&m->nodes[4], 3, E, S);
    assert_node(&m->nodes[5], 0, 6, E);
    assert_node(&m->nodes[6], 4, E, S);

    /* planes in order of first use, duplicate 4 merged into 0, unused 6
     * dropped, axial planes made +axis */
    assert_int_equal(m->num_planes, 5);
    assert_plane(&m->planes[0], 1, 0, 0, 0);
    assert_plane(&m->planes[1], 1, 0, 0, 10);
    assert_plane(&m->planes[2], 0.6f, 0.8f, 0, 2);
    assert_plane(&m->planes[3], 0, 0, 1, 0);
    assert_plane(&m->planes[4], 0, 1, 0, -5);
    assert_int_equal(m->plane_types[0], BSP_PLANE_X);
    assert_int_equal(m->plane_types[1], BSP_PLANE_X);
    assert_int_equal(m->plane_types[2], BSP_PLANE_ANY);
    assert_int_equal(m->plane_types[3], BSP_PLANE_Z);
    assert_int_equal(m->plane_types[4], BSP_PLANE_Y);

    assert_int_equal(m->num_submodels, 2);
    assert_int_equal(m->num_hulls, 2);
    assert_int_equal(m->hulls[0].root, 0);
    assert_int_equal(m->hulls[0].depth, 3);
    assert_int_equal(m->hulls[1].root, 4);
    assert_int_equal(m->hulls[1].depth, 1);
    assert_int_equal(m->hulls[2].root, S);
    assert_int_equal(m->hulls[2].depth, 0);
    assert_int_equal(m->hulls[3].root, 5);
    assert_int_equal(m->hulls[3].depth, 2);
    assert_true(m->hulls[1].mins[2] == -24 && m->hulls[1].maxs[2] == 32);
    assert_true(m->submodels[0].mins[0] == -10 && m->submodels[1].maxs[0] == 0);

    bsp_model_info info = bsp_model_get_info(m);
    assert_int_equal(info.num_submodels, 2);
    assert_int_equal(info.num_hulls, 2);
    assert_int_equal(info.num_planes, 5);
    assert_int_equal(info.num_nodes, 7);
    assert_int_equal(info.dropped_brushes, 3);
    assert_int_equal(info.bytes, m->bytes);
    assert_true(bsp_model_planes(m) == m->planes);
    assert_true(bsp_model_nodes(m) == m->nodes);
    bsp_model_free(m);
}

static void test_build_one_allocation_aligned(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_model *m = test_model();
    assert_int_equal(bsp_test_counter_live_blocks(), 1);
    assert_int_equal(bsp_test_counter_live_bytes(), m->bytes + 16); /* + bsp_mem's size header */
    uintptr_t lo = (uintptr_t)m, hi = lo + m->bytes;
    const void *arrays[] = {m->planes, m->plane_types, m->nodes, m->hulls, m->submodels, m->qnodes};
    for (int i = 0; i < 6; i++) {
        uintptr_t a = (uintptr_t)arrays[i];
        assert_true(a > lo && a < hi);
        assert_int_equal(a % 16, 0);
    }
    assert_int_equal((uintptr_t)m->qnodes % 64, 0);
    assert_true((uintptr_t)(m->qnodes + m->num_nodes) <= hi);
    /* qnodes mirror nodes and planes */
    for (uint32_t i = 0; i < m->num_nodes; i++) {
        const bsp_qnode *q = &m->qnodes[i];
        assert_int_equal(q->plane, m->nodes[i].plane);
        assert_int_equal(q->child[0], m->nodes[i].child[0]);
        assert_int_equal(q->child[1], m->nodes[i].child[1]);
        assert_int_equal(q->type, m->plane_types[q->plane]);
        assert_memory_equal(q->normal, m->planes[q->plane].normal, 12);
        assert_true(q->dist == m->planes[q->plane].dist);
    }
    bsp_model_free(m);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

static void test_build_depth_values(void **state)
{
    (void)state;
    bsp_error err;
    /* a chain of 4 nodes: depth 4, whichever side it leans */
    const bsp_cnode chain[] = {{0, {1, S}}, {2, {E, 2}}, {3, {3, W}}, {2, {E, S}}};
    bsp_model *m = build_one(chain, 4, 0, &err);
    assert_non_null(m);
    assert_int_equal(m->hulls[0].depth, 4);
    bsp_model_free(m);

    /* full tree of 7 nodes: depth 3; plus one longer branch: 4 */
    const bsp_cnode full[] = {{0, {1, 2}}, {2, {3, 4}}, {2, {5, 6}}, {3, {E, S}},
                              {3, {E, S}}, {3, {E, S}}, {3, {E, 7}}, {0, {W, S}}};
    m = build_one(full, 7, 0, &err);
    assert_null(m); /* child 7 out of range for 7 nodes */
    assert_int_equal(err.status, BSP_ERR_NODE);
    m = build_one(full, 8, 0, &err);
    assert_non_null(m);
    assert_int_equal(m->hulls[0].depth, 4);
    assert_int_equal(m->num_nodes, 8);
    bsp_model_free(m);

    /* a leaf root: depth 0, no nodes */
    m = build_one(NULL, 0, W, &err);
    assert_non_null(m);
    assert_int_equal(m->hulls[0].root, W);
    assert_int_equal(m->hulls[0].depth, 0);
    assert_int_equal(m->num_nodes, 0);
    assert_int_equal(m->num_planes, 0);
    bsp_model_free(m);

    /* collapse cascades up to the root */
    const bsp_cnode same[] = {{0, {1, 2}}, {2, {S, S}}, {3, {3, S}}, {2, {S, S}}};
    m = build_one(same, 4, 0, &err);
    assert_non_null(m);
    assert_int_equal(m->hulls[0].root, S);
    assert_int_equal(m->hulls[0].depth, 0);
    assert_int_equal(m->num_nodes, 0);
    bsp_model_free(m);

    /* unreachable input nodes are dropped */
    const bsp_cnode spare[] = {{0, {E, S}}, {99, {-42, 7}}};
    m = build_one(spare, 2, 0, &err);
    assert_non_null(m);
    assert_int_equal(m->num_nodes, 1);
    assert_int_equal(m->hulls[0].depth, 1);
    bsp_model_free(m);
}

static void test_build_negative_zero_dist_dedupes(void **state)
{
    (void)state;
    bsp_error err;
    /* plane 6 is -z with dist -0: flipped to +z with +0, same as plane 2 */
    const bsp_cnode t[] = {{2, {1, S}}, {6, {E, S}}};
    bsp_model *m = build_one(t, 2, 0, &err);
    assert_non_null(m);
    assert_int_equal(m->num_planes, 1);
    assert_plane(&m->planes[0], 0, 0, 1, 0);
    assert_false(signbit(m->planes[0].dist));
    assert_node(&m->nodes[1], 0, S, E);
    bsp_model_free(m);
}

static void expect_build_error(const bsp_cnode *nodes, size_t n, int32_t root, int status, const char *text)
{
    bsp_error err;
    bsp_model *m = build_one(nodes, n, root, &err);
    assert_null(m);
    if (err.status != status || !strstr(err.message, text))
        print_error("got %s \"%s\", expected %s containing \"%s\"\n", bsp_status_name(err.status), err.message,
                    bsp_status_name(status), text);
    assert_int_equal(err.status, status);
    assert_non_null(strstr(err.message, text));
}

static void test_build_errors(void **state)
{
    (void)state;
    const bsp_cnode plane_range[] = {{0, {1, S}}, {7, {E, S}}};
    expect_build_error(plane_range, 2, 0, BSP_ERR_NODE, "node 1: plane 7 out of range");
    const bsp_cnode plane_negative[] = {{-1, {E, S}}};
    expect_build_error(plane_negative, 1, 0, BSP_ERR_NODE, "plane -1 out of range");
    const bsp_cnode child_range[] = {{0, {E, 5}}};
    expect_build_error(child_range, 1, 0, BSP_ERR_NODE, "node 0: child[1] = 5 out of range");
    expect_build_error(child_range, 1, 1, BSP_ERR_NODE, "root 1 out of range");
    const bsp_cnode cycle[] = {{0, {1, S}}, {2, {E, 2}}, {3, {0, S}}};
    expect_build_error(cycle, 3, 0, BSP_ERR_CHILD_ORDER, "node 0 is a child of its descendant 2");
    const bsp_cnode self[] = {{0, {E, 0}}};
    expect_build_error(self, 1, 0, BSP_ERR_CHILD_ORDER, "node 0 is a child of its descendant 0");
    const bsp_cnode shared[] = {{0, {1, 2}}, {2, {3, S}}, {3, {3, E}}, {2, {E, S}}};
    expect_build_error(shared, 4, 0, BSP_ERR_NODE, "node 3 has two parents");
    const bsp_cnode twice[] = {{0, {1, 1}}, {2, {E, S}}};
    expect_build_error(twice, 2, 0, BSP_ERR_NODE, "node 1 has two parents (0 and 0)");
    const bsp_cnode contents[] = {{0, {1, S}}, {2, {E, -7}}};
    expect_build_error(contents, 2, 0, BSP_ERR_CONTENTS, "node 1: child[1] = -7 is not a contents value");
    expect_build_error(NULL, 0, -9, BSP_ERR_CONTENTS, "root -9 is not a contents value");
    expect_build_error(NULL, 1, 0, BSP_ERR_ARGUMENT, "nodes is NULL");

    /* planes: non-finite, not unit, overflowing float */
    static const bsp_dplane bad[] = {{{NAN, 0, 0}, 0}, {{0.5, 0, 0}, 0}, {{1, 0, 0}, 1e300}, {{0, 1, 0}, 1}};
    bsp_build_hull h;
    memset(&h, 0, sizeof h);
    bsp_cnode one[] = {{0, {E, S}}};
    h.nodes = one;
    h.num_nodes = 1;
    bsp_submodel sub = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 0};
    bsp_build_input in;
    memset(&in, 0, sizeof in);
    in.planes = bad;
    in.num_planes = 4;
    in.num_submodels = 1;
    in.num_hulls = 1;
    in.hulls = &h;
    in.submodels = &sub;
    bsp_error err;
    const char *want[3] = {"plane 0 is not finite", "plane 1 has normal length 0.5", "plane 2 is not finite"};
    for (int i = 0; i < 3; i++) {
        one[0].plane = i;
        assert_null(bsp_model_build(&in, &err));
        assert_int_equal(err.status, BSP_ERR_PLANE);
        assert_non_null(strstr(err.message, want[i]));
    }
    one[0].plane = 3;
    bsp_model *m = bsp_model_build(&in, &err);
    assert_non_null(m);
    bsp_model_free(m);

    /* hull box and submodel bounds */
    h.mins[0] = 1;
    assert_null(bsp_model_build(&in, &err));
    assert_int_equal(err.status, BSP_ERR_HULL);
    assert_non_null(strstr(err.message, "submodel 0 hull 0: box"));
    h.mins[0] = NAN;
    assert_null(bsp_model_build(&in, &err));
    assert_int_equal(err.status, BSP_ERR_HULL);
    h.mins[0] = 0;
    sub.maxs[1] = INFINITY;
    assert_null(bsp_model_build(&in, &err));
    assert_int_equal(err.status, BSP_ERR_HULL);
    assert_non_null(strstr(err.message, "submodel 0: bounds"));
    sub.maxs[1] = 0;

    /* counts and pointers */
    in.num_hulls = 0;
    assert_null(bsp_model_build(&in, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    in.num_hulls = BSP_MAX_HULLS + 1;
    assert_null(bsp_model_build(&in, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    in.num_hulls = 1;
    in.num_submodels = 0;
    assert_null(bsp_model_build(&in, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    in.num_submodels = 1;
    in.planes = NULL;
    assert_null(bsp_model_build(&in, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_model_build(NULL, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_model_build(NULL, NULL));
    in.planes = bad;
    in.hulls = NULL;
    assert_null(bsp_model_build(&in, &err));
    assert_string_equal(err.message, "hulls, submodels or planes is NULL");
    in.hulls = &h;
    in.submodels = NULL;
    assert_null(bsp_model_build(&in, &err));
    assert_string_equal(err.message, "hulls, submodels or planes is NULL");
    in.submodels = &sub;
    /* counts no index of the model could hold (checked before any is read) */
    in.num_planes = (size_t)INT32_MAX;
    assert_null(bsp_model_build(&in, &err));
    assert_int_equal(err.status, BSP_ERR_RANGE);
    assert_string_equal(err.message, "2147483647 planes is too many");
    in.num_planes = 4;
    in.num_submodels = INT32_MAX / BSP_MAX_HULLS + 1;
    assert_null(bsp_model_build(&in, &err));
    assert_int_equal(err.status, BSP_ERR_RANGE);
    assert_string_equal(err.message, "268435456 submodels is too many");
    in.num_submodels = 1;
    /* a submodel's origin and count */
    sub.origin[2] = NAN;
    assert_null(bsp_model_build(&in, &err));
    assert_int_equal(err.status, BSP_ERR_HULL);
    assert_string_equal(err.message, "submodel 0: origin not finite or negative count");
    sub.origin[2] = 0;
    sub.mixed_brushes = -1;
    assert_null(bsp_model_build(&in, &err));
    assert_string_equal(err.message, "submodel 0: origin not finite or negative count");
    sub.mixed_brushes = 0;
    assert_non_null(m = bsp_model_build(&in, &err));
    bsp_model_free(m);
}

/* bsp_model_with_extras: NULL model, extras or arrays behind nonzero
 * counts; face counts past the file's 32 bits; extras that fail the
 * model's checks; and a model of one leaf (no planes, no nodes) with
 * nothing added, which stays what it was. */
static void test_with_extras_checks(void **state)
{
    (void)state;
    bsp_build_hull h;
    memset(&h, 0, sizeof h);
    h.root = S;
    bsp_submodel sub = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 0};
    bsp_build_input in;
    memset(&in, 0, sizeof in);
    in.num_submodels = 1;
    in.num_hulls = 1;
    in.hulls = &h;
    in.submodels = &sub;
    bsp_error err;
    bsp_model *m = bsp_model_build(&in, &err);
    assert_non_null(m);
    bsp_model_extras x;
    memset(&x, 0, sizeof x);
    bsp_model *n = bsp_model_with_extras(m, &x, &err);
    assert_non_null(n);
    assert_int_equal(err.status, BSP_OK);
    bsp_model_info a = bsp_model_get_info(m), b = bsp_model_get_info(n);
    assert_int_equal(b.num_planes, 0);
    assert_int_equal(b.num_nodes, 0);
    assert_int_equal(b.num_entities, 0);
    assert_int_equal(b.num_faces, 0);
    assert_int_equal(a.bytes, b.bytes);
    const float p[3] = {1, 2, 3};
    assert_int_equal(bsp_point_contents(n, bsp_model_hull(n, 0, 0), p), S);
    bsp_model_free(n);

    const char *const why = "model, extras or one of their arrays is NULL";
    assert_null(bsp_model_with_extras(NULL, &x, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_string_equal(err.message, why);
    assert_null(bsp_model_with_extras(m, NULL, &err));
    assert_string_equal(err.message, why);
    x.num_entities = 1;
    assert_null(bsp_model_with_extras(m, &x, &err));
    assert_string_equal(err.message, why);
    x.num_entities = 0;
    x.num_pairs = 1;
    assert_null(bsp_model_with_extras(m, &x, &err));
    assert_string_equal(err.message, why);
    x.num_pairs = 0;
    x.num_string_bytes = 1;
    assert_null(bsp_model_with_extras(m, &x, &err));
    assert_string_equal(err.message, why);
    x.num_string_bytes = 0;
    bsp_face_set faces;
    memset(&faces, 0, sizeof faces);
    faces.num_faces = (size_t)UINT32_MAX + 1;
    x.faces = &faces;
    assert_null(bsp_model_with_extras(m, &x, &err));
    assert_int_equal(err.status, BSP_ERR_RANGE);
    assert_string_equal(err.message, "4294967296 faces or 0 face vertices is too many");
    faces.num_faces = 0;
    faces.num_vertices = (size_t)UINT32_MAX + 1;
    assert_null(bsp_model_with_extras(m, &x, &err));
    assert_int_equal(err.status, BSP_ERR_RANGE);
    faces.num_vertices = 0;
    /* an entity whose pairs lie past the pair array */
    const bsp_model_entity ent = {0, 2, -1};
    const bsp_model_pair pair = {0, 2};
    const char strings[] = "a\0b";
    x.entities = &ent;
    x.num_entities = 1;
    x.pairs = &pair;
    x.num_pairs = 1;
    x.strings = strings;
    x.num_string_bytes = sizeof strings;
    assert_null(bsp_model_with_extras(m, &x, &err));
    assert_int_equal(err.status, BSP_ERR_ENTITY);
    assert_string_equal(err.message, "entity 0: pairs 0+2, expected from 0 within 1");
    bsp_model_free(m);
}

/* Whole messages of the flattening's checks: where (submodel, hull, input
 * node) and what. */
static void test_build_error_messages_exact(void **state)
{
    (void)state;
    bsp_error err;
    const bsp_cnode plane_range[] = {{0, {1, S}}, {7, {E, S}}};
    assert_null(build_one(plane_range, 2, 0, &err));
    assert_string_equal(err.message, "submodel 0 hull 0: node 1: plane 7 out of range (7 planes)");
    const bsp_cnode child_range[] = {{0, {E, 5}}};
    assert_null(build_one(child_range, 1, 0, &err));
    assert_string_equal(err.message, "submodel 0 hull 0: node 0: child[1] = 5 out of range (1 nodes)");
    assert_null(build_one(child_range, 1, 1, &err));
    assert_string_equal(err.message, "submodel 0 hull 0: root 1 out of range (1 nodes)");
    const bsp_cnode contents[] = {{0, {1, S}}, {2, {E, -7}}};
    assert_null(build_one(contents, 2, 0, &err));
    assert_string_equal(err.message, "submodel 0 hull 0: node 1: child[1] = -7 is not a contents value");
    const bsp_cnode cycle[] = {{0, {1, S}}, {2, {E, 2}}, {3, {0, S}}};
    assert_null(build_one(cycle, 3, 0, &err));
    assert_string_equal(err.message, "submodel 0 hull 0: node 0 is a child of its descendant 2");
    const bsp_cnode twice[] = {{0, {1, 1}}, {2, {E, S}}};
    assert_null(build_one(twice, 2, 0, &err));
    assert_string_equal(err.message, "submodel 0 hull 0: node 1 has two parents (0 and 0)");

    /* a bad plane in the last hull of the second submodel */
    static const bsp_dplane planes[] = {{{1, 0, 0}, 0}, {{0.5, 0, 0}, 0}, {{NAN, 0, 0}, 0}};
    const bsp_cnode good[] = {{0, {E, S}}};
    bsp_cnode bad[] = {{0, {1, S}}, {0, {2, S}}, {1, {E, S}}};
    bsp_build_hull h[4];
    memset(h, 0, sizeof h);
    for (int k = 0; k < 3; k++) {
        h[k].nodes = good;
        h[k].num_nodes = 1;
    }
    h[3].nodes = bad;
    h[3].num_nodes = 3;
    bsp_build_input in = build_input(planes, 3, 2, 2, h);
    assert_null(bsp_model_build(&in, &err));
    assert_int_equal(err.status, BSP_ERR_PLANE);
    assert_string_equal(err.message, "submodel 1 hull 1: node 2: plane 1 has normal length 0.5, not 1");
    bad[2].plane = 2;
    assert_null(bsp_model_build(&in, &err));
    assert_string_equal(err.message, "submodel 1 hull 1: node 2: plane 2 is not finite in float");
    h[2].mins[1] = NAN;
    assert_null(bsp_model_build(&in, &err));
    assert_string_equal(err.message, "submodel 1 hull 0: box is non-finite or has mins > maxs");
}

static void test_build_nomem(void **state)
{
    (void)state;
    bsp_build_input in = test_input();
    bsp_test_counter_reset();
    bsp_test_counter_install();
    int failures = 0;
    for (long n = 0;; n++) {
        bsp_test_counter_fail_after(n);
        bsp_error err;
        bsp_model *m = bsp_model_build(&in, &err);
        bsp_test_counter_fail_after(-1);
        if (m) {
            bsp_model_free(m);
            assert_int_equal(bsp_test_counter_live_bytes(), 0);
            break;
        }
        assert_int_equal(err.status, BSP_ERR_NOMEM);
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
        failures++;
    }
    assert_true(failures >= 5);
    bsp_set_allocator(NULL);
}

/* A chain of n nodes over plane 0 (x >= 0): node i's front is node i + 1,
 * its back solid; the last node's children are `front` and `back`. */
static bsp_cnode *chain_nodes(size_t n, int32_t front, int32_t back)
{
    bsp_cnode *c = malloc(n * sizeof *c);
    assert_non_null(c);
    for (size_t i = 0; i < n; i++) {
        c[i].plane = 0;
        c[i].child[0] = i + 1 < n ? (int32_t)(i + 1) : front;
        c[i].child[1] = i + 1 < n ? S : back;
    }
    return c;
}

/* Two submodels of two hulls; submodel 1 hull 1 is the chain, the others
 * single leaves. */
static bsp_model *build_chain(const bsp_cnode *chain, size_t n, bsp_error *err)
{
    bsp_build_hull h[4];
    memset(h, 0, sizeof h);
    for (int k = 0; k < 3; k++)
        h[k].root = E;
    h[3].nodes = chain;
    h[3].num_nodes = n;
    h[3].root = 0;
    bsp_build_input in = build_input(test_planes, sizeof test_planes / sizeof test_planes[0], 2, 2, h);
    return bsp_model_build(&in, err);
}

static void test_build_rejects_too_deep(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_error err;
    /* exactly BSP_MAX_DEPTH deep: accepted */
    bsp_cnode *c = chain_nodes(BSP_MAX_DEPTH, E, S);
    bsp_model *m = build_chain(c, BSP_MAX_DEPTH, &err);
    assert_non_null(m);
    assert_int_equal(m->hulls[3].depth, BSP_MAX_DEPTH);
    assert_int_equal(m->num_nodes, BSP_MAX_DEPTH);
    bsp_model_free(m);
    free(c);

    /* one more: refused, naming the hull and the depth, nothing leaked */
    c = chain_nodes(BSP_MAX_DEPTH + 1, E, S);
    memset(&err, 0, sizeof err);
    assert_null(build_chain(c, BSP_MAX_DEPTH + 1, &err));
    assert_int_equal(err.status, BSP_ERR_DEPTH);
    assert_int_equal(err.line, 0);
    assert_string_equal(err.message, "submodel 1 hull 1: depth 257 exceeds BSP_MAX_DEPTH (256)");
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    assert_int_equal(bsp_test_counter_live_blocks(), 0);
    free(c);

    /* depth counts after collapsing: 257 input nodes whose last one has two
     * equal leaves are 256 deep, the last kept node's front water */
    c = chain_nodes(BSP_MAX_DEPTH + 1, W, W);
    m = build_chain(c, BSP_MAX_DEPTH + 1, &err);
    assert_non_null(m);
    assert_int_equal(m->hulls[3].depth, BSP_MAX_DEPTH);
    assert_int_equal(m->num_nodes, BSP_MAX_DEPTH);
    assert_node(&m->nodes[BSP_MAX_DEPTH - 1], 0, W, S);
    bsp_model_free(m);
    free(c);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
}

/* ---- accessors ------------------------------------------------------------------ */

static void test_hull_lookup(void **state)
{
    (void)state;
    bsp_model *m = test_model();
    assert_true(bsp_model_hull(m, 0, 0) == &m->hulls[0]);
    assert_true(bsp_model_hull(m, 1, 1) == &m->hulls[3]);
    assert_null(bsp_model_hull(m, 2, 0));
    assert_null(bsp_model_hull(m, 0, 2));
    assert_null(bsp_model_hull(m, -1, 0));
    assert_null(bsp_model_hull(m, 0, -1));
    assert_null(bsp_model_hull(NULL, 0, 0));

    const float zero[3] = {0, 0, 0}, pmin[3] = {-16, -16, -24}, pmax[3] = {16, 16, 32};
    const float near_min[3] = {-16.0009f, -15.9991f, -24}, far_min[3] = {-16.002f, -16, -24};
    const float nan_min[3] = {-16, NAN, -24};
    assert_true(bsp_model_hull_for_box(m, 0, zero, zero) == &m->hulls[0]);
    assert_true(bsp_model_hull_for_box(m, 1, zero, zero) == &m->hulls[2]);
    assert_true(bsp_model_hull_for_box(m, 0, pmin, pmax) == &m->hulls[1]);
    assert_true(bsp_model_hull_for_box(m, 1, near_min, pmax) == &m->hulls[3]);
    assert_null(bsp_model_hull_for_box(m, 0, far_min, pmax));
    assert_null(bsp_model_hull_for_box(m, 0, nan_min, pmax));
    assert_null(bsp_model_hull_for_box(m, 0, pmax, pmin));
    assert_null(bsp_model_hull_for_box(m, 2, zero, zero));
    assert_null(bsp_model_hull_for_box(m, 0, NULL, zero));

    assert_true(bsp_model_owns_hull(m, &m->hulls[3]));
    assert_false(bsp_model_owns_hull(m, &m->hulls[4]));
    assert_false(bsp_model_owns_hull(m, (const bsp_hull *)((const char *)&m->hulls[1] + 4)));
    bsp_hull local = m->hulls[0];
    assert_false(bsp_model_owns_hull(m, &local));
    assert_false(bsp_model_owns_hull(NULL, &local));
    assert_false(bsp_model_owns_hull(m, NULL));

    float mins[3], maxs[3];
    assert_int_equal(bsp_model_submodel_bounds(m, 0, mins, maxs), BSP_OK);
    assert_true(mins[0] == -10 && maxs[2] == 10);
    assert_int_equal(bsp_model_submodel_bounds(m, 2, mins, maxs), BSP_ERR_RANGE);
    assert_int_equal(bsp_model_submodel_bounds(m, -1, mins, maxs), BSP_ERR_RANGE);
    assert_int_equal(bsp_model_submodel_bounds(m, 0, NULL, maxs), BSP_ERR_ARGUMENT);
    bsp_model_info none = bsp_model_get_info(NULL);
    assert_int_equal(none.num_nodes, 0);
    assert_int_equal(none.bytes, 0);
    bsp_model_free(m);
    bsp_model_free(NULL);
}

/* ---- the file ----------------------------------------------------------------- */

static unsigned char *test_image(size_t *size)
{
    bsp_model *m = test_model();
    void *buf = NULL;
    bsp_error err;
    *size = bsp_model_to_memory(m, &buf, &err);
    assert_true(*size > 0);
    bsp_model_free(m);
    return buf;
}

static uint64_t get_u64(const unsigned char *p)
{
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--)
        v = v << 8 | p[i];
    return v;
}

static uint32_t get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void put_u32(unsigned char *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (unsigned char)(v >> (8 * i));
}

static void put_u64(unsigned char *p, uint64_t v)
{
    for (int i = 0; i < 8; i++)
        p[i] = (unsigned char)(v >> (8 * i));
}

static size_t section(const unsigned char *img, int s)
{
    return (size_t)get_u64(img + BSP_FILE_OFS_SECTIONS + 16 * s);
}

static void reseal(unsigned char *img, size_t size)
{
    put_u32(img + BSP_FILE_OFS_CHECKSUM, bsp_file_checksum(img, size));
}

static void expect_load_error(const unsigned char *img, size_t size, int status, const char *text)
{
    bsp_error err;
    bsp_model *m = bsp_model_from_memory(img, size, &err);
    if (m || err.status != status || (text && !strstr(err.message, text)))
        print_error("got %s \"%s\", expected %s containing \"%s\"\n", m ? "a model" : bsp_status_name(err.status),
                    m ? "" : err.message, bsp_status_name(status), text ? text : "");
    assert_null(m);
    assert_int_equal(err.status, status);
    if (text)
        assert_non_null(strstr(err.message, text));
}

static void test_file_round_trip_bit_identical(void **state)
{
    (void)state;
    size_t size;
    unsigned char *img = test_image(&size);
    /* header fields */
    assert_memory_equal(img, "BSPH", 4);
    assert_int_equal(img[4], 0x04);
    assert_int_equal(img[7], 0x01);
    assert_int_equal(get_u32(img + BSP_FILE_OFS_VERSION), BSP_FILE_VERSION);
    assert_int_equal(get_u64(img + BSP_FILE_OFS_FILE_SIZE), size);
    assert_int_equal(get_u32(img + BSP_FILE_OFS_CHECKSUM), bsp_file_checksum(img, size));
    assert_int_equal(get_u32(img + BSP_FILE_OFS_NUM_NODES), 7);
    assert_int_equal(section(img, BSP_FILE_SECTION_PLANES), BSP_FILE_HEADER_SIZE);

    bsp_error err;
    bsp_model *m = bsp_model_from_memory(img, size, &err);
    assert_non_null(m);
    assert_int_equal(err.status, BSP_OK);
    bsp_model *orig = test_model();
    assert_int_equal(m->num_planes, orig->num_planes);
    assert_int_equal(m->num_nodes, orig->num_nodes);
    assert_int_equal(m->dropped_brushes, 3);
    assert_memory_equal(m->planes, orig->planes, orig->num_planes * sizeof *m->planes);
    assert_memory_equal(m->plane_types, orig->plane_types, orig->num_planes);
    assert_memory_equal(m->nodes, orig->nodes, orig->num_nodes * sizeof *m->nodes);
    assert_memory_equal(m->hulls, orig->hulls, 4 * sizeof *m->hulls);
    assert_memory_equal(m->submodels, orig->submodels, 2 * sizeof *m->submodels);
    assert_int_equal(m->bytes, orig->bytes);

    void *again = NULL;
    assert_int_equal(bsp_model_to_memory(m, &again, &err), size);
    assert_memory_equal(again, img, size);
    bsp_free(again);

    /* through a file */
    char path[] = "/tmp/bsphull_test_model_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    assert_int_equal(bsp_model_save(m, path, &err), BSP_OK);
    size_t flen;
    char *file = bsp_test_read_file(path, &flen);
    assert_non_null(file);
    assert_int_equal(flen, size);
    assert_memory_equal(file, img, size);
    free(file);
    bsp_model *loaded = bsp_model_load(path, &err);
    assert_non_null(loaded);
    assert_int_equal(bsp_model_to_memory(loaded, &again, &err), size);
    assert_memory_equal(again, img, size);
    bsp_free(again);
    bsp_model_free(loaded);
    unlink(path);

    bsp_model_free(orig);
    bsp_model_free(m);
    bsp_free(img);
}

/* Names in dir beginning with prefix. */
static int count_prefixed(const char *dir, const char *prefix)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        n += strncmp(e->d_name, prefix, strlen(prefix)) == 0;
    closedir(d);
    return n;
}

static void test_save_failure_leaves_old_file(void **state)
{
    (void)state;
    char dir[] = "/tmp/bsphull_save_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[256], sub[256], missing[256];
    snprintf(path, sizeof path, "%s/level.bsph", dir);
    snprintf(sub, sizeof sub, "%s/adir", dir);
    snprintf(missing, sizeof missing, "%s/no/such/dir/level.bsph", dir);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs("old contents", f);
    fclose(f);
    bsp_model *m = test_model();
    bsp_error err;

    /* A write that fails: the file size limit (which binds root too) stops
     * the temporary file at 64 bytes. */
    struct rlimit old, small;
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
    small = old;
    small.rlim_cur = 64;
    void (*prev)(int) = signal(SIGXFSZ, SIG_IGN);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &small), 0);
    int s = bsp_model_save(m, path, &err);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &old), 0);
    signal(SIGXFSZ, prev);
    assert_int_equal(s, BSP_ERR_IO);
    assert_int_equal(err.status, BSP_ERR_IO);
    assert_non_null(strstr(err.message, "write failed"));
    size_t len;
    char *text = bsp_test_read_file(path, &len);
    assert_non_null(text);
    assert_string_equal(text, "old contents");
    free(text);
    assert_int_equal(count_prefixed(dir, "level.bsph.tmp."), 0);

    /* A directory is refused before anything is written. */
    assert_int_equal(mkdir(sub, 0755), 0);
    assert_int_equal(bsp_model_save(m, sub, &err), BSP_ERR_IO);
    assert_non_null(strstr(err.message, "is a directory"));
    assert_int_equal(count_prefixed(dir, "adir.tmp."), 0);
    struct stat st;
    assert_int_equal(stat(sub, &st), 0);
    assert_true(S_ISDIR(st.st_mode));

    /* No directory to put the temporary file in. */
    assert_int_equal(bsp_model_save(m, missing, &err), BSP_ERR_IO);
    assert_non_null(strstr(err.message, "temporary file"));

    /* Allocation failures: nothing written. */
    bsp_test_counter_reset();
    bsp_test_counter_install();
    for (long n = 0; n < 2; n++) {
        bsp_test_counter_fail_after(n);
        assert_int_equal(bsp_model_save(m, path, &err), BSP_ERR_NOMEM);
        bsp_test_counter_fail_after(-1);
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
    }
    bsp_set_allocator(NULL);
    text = bsp_test_read_file(path, &len);
    assert_string_equal(text, "old contents");
    free(text);

    /* Success replaces the old file; nothing else is left. */
    assert_int_equal(bsp_model_save(m, path, &err), BSP_OK);
    assert_int_equal(count_prefixed(dir, "level.bsph"), 1);
    bsp_model *back = bsp_model_load(path, &err);
    assert_non_null(back);
    bsp_model_free(back);
    /* a relative path (directory ".") */
    char cwd[512];
    assert_non_null(getcwd(cwd, sizeof cwd));
    assert_int_equal(chdir(dir), 0);
    assert_int_equal(bsp_model_save(m, "rel.bsph", &err), BSP_OK);
    assert_int_equal(chdir(cwd), 0);
    assert_int_equal(count_prefixed(dir, "rel.bsph"), 1);

    assert_int_equal(bsp_model_save(NULL, path, &err), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_model_save(m, "", &err), BSP_ERR_ARGUMENT);
    bsp_model_free(m);
    char rel[300];
    snprintf(rel, sizeof rel, "%s/rel.bsph", dir);
    unlink(rel);
    unlink(path);
    rmdir(sub);
    rmdir(dir);
}

static mode_t file_mode(const char *path)
{
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    return st.st_mode & 07777;
}

static void assert_saved_model(const char *path)
{
    bsp_error err;
    bsp_model *back = bsp_model_load(path, &err);
    assert_non_null(back);
    bsp_model_free(back);
}

/* A save writes to what the path names: a regular file keeps its mode, a
 * link stays a link to the replaced file, a FIFO gets the bytes and stays
 * a FIFO, a link to nothing is refused; a new file gets 0666 less the
 * umask. */
static void test_save_keeps_what_the_path_names(void **state)
{
    (void)state;
    char dir[] = "/tmp/bsphull_save_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[256], link[256], dangling[256], fifo[256], dirlink[256], fresh[256];
    snprintf(path, sizeof path, "%s/level.bsph", dir);
    snprintf(link, sizeof link, "%s/link.bsph", dir);
    snprintf(dangling, sizeof dangling, "%s/dangling.bsph", dir);
    snprintf(fifo, sizeof fifo, "%s/pipe", dir);
    snprintf(dirlink, sizeof dirlink, "%s/dirlink", dir);
    snprintf(fresh, sizeof fresh, "%s/fresh.bsph", dir);
    bsp_model *m = test_model();
    bsp_error err;

    /* an existing file's mode survives the replacement */
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fclose(f);
    assert_int_equal(chmod(path, 0640), 0);
    assert_int_equal(bsp_model_save(m, path, &err), BSP_OK);
    assert_int_equal(file_mode(path), 0640);
    assert_saved_model(path);
    assert_int_equal(chmod(path, 0600), 0);
    assert_int_equal(bsp_model_save(m, path, &err), BSP_OK);
    assert_int_equal(file_mode(path), 0600);

    /* a temporary left by an earlier run under the same name does not
     * stop the save, nor is it touched */
    char stale[300];
    snprintf(stale, sizeof stale, "%s.tmp.%ld.0", path, (long)getpid());
    f = fopen(stale, "wb");
    assert_non_null(f);
    fputs("stale", f);
    fclose(f);
    assert_int_equal(bsp_model_save(m, path, &err), BSP_OK);
    assert_saved_model(path);
    assert_int_equal(count_prefixed(dir, "level.bsph.tmp."), 1);
    unlink(stale);

    /* a new file: 0666 less the umask */
    mode_t mask = umask(022);
    umask(mask);
    assert_int_equal(bsp_model_save(m, fresh, &err), BSP_OK);
    assert_int_equal(file_mode(fresh), 0666 & ~mask);

    /* through a link: the link stays, its target is replaced */
    assert_int_equal(symlink("level.bsph", link), 0);
    assert_int_equal(chmod(path, 0604), 0);
    assert_int_equal(bsp_model_save(m, link, &err), BSP_OK);
    struct stat st;
    assert_int_equal(lstat(link, &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    assert_int_equal(file_mode(path), 0604);
    assert_saved_model(link);
    assert_int_equal(count_prefixed(dir, "level.bsph"), 1);

    /* a link to nothing is not followed, nothing is created */
    assert_int_equal(symlink("missing.bsph", dangling), 0);
    assert_int_equal(bsp_model_save(m, dangling, &err), BSP_ERR_IO);
    assert_non_null(strstr(err.message, "link to nothing"));
    assert_int_equal(count_prefixed(dir, "missing"), 0);
    /* a loop of links */
    char loop_a[256], loop_b[256];
    snprintf(loop_a, sizeof loop_a, "%s/loop_a", dir);
    snprintf(loop_b, sizeof loop_b, "%s/loop_b", dir);
    assert_int_equal(symlink("loop_b", loop_a), 0);
    assert_int_equal(symlink("loop_a", loop_b), 0);
    assert_int_equal(bsp_model_save(m, loop_a, &err), BSP_ERR_IO);
    assert_non_null(strstr(err.message, "cannot follow the link"));
    unlink(loop_a);
    unlink(loop_b);
    /* a device that fails the write: the error, the node stays */
    if (access("/dev/full", W_OK) == 0) {
        assert_int_equal(bsp_model_save(m, "/dev/full", &err), BSP_ERR_IO);
        assert_non_null(strstr(err.message, "/dev/full: write failed"));
        assert_int_equal(lstat("/dev/full", &st), 0);
        assert_true(S_ISCHR(st.st_mode));
    }
    /* a link to a directory is a directory */
    assert_int_equal(symlink("/tmp", dirlink), 0);
    assert_int_equal(bsp_model_save(m, dirlink, &err), BSP_ERR_IO);
    assert_non_null(strstr(err.message, "is a directory"));

    /* a FIFO with a reader gets the image and stays a FIFO */
    assert_int_equal(mkfifo(fifo, 0600), 0);
    int rd = open(fifo, O_RDONLY | O_NONBLOCK);
    assert_true(rd >= 0);
    assert_int_equal(bsp_model_save(m, fifo, &err), BSP_OK);
    void *image = NULL;
    size_t size = bsp_model_to_memory(m, &image, &err);
    assert_true(size > 0 && size < 4096);
    unsigned char got[4096];
    ssize_t n = read(rd, got, sizeof got);
    close(rd);
    assert_int_equal(n, (ssize_t)size);
    assert_memory_equal(got, image, size);
    bsp_free(image);
    assert_int_equal(lstat(fifo, &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
    assert_int_equal(count_prefixed(dir, "pipe"), 1);
    /* ...and without one, opening it for writing would wait: not tried */

    bsp_model_free(m);
    unlink(fifo);
    unlink(dirlink);
    unlink(dangling);
    unlink(link);
    unlink(fresh);
    unlink(path);
    rmdir(dir);
}

static void test_load_io_errors(void **state)
{
    (void)state;
    bsp_error err;
    assert_null(bsp_model_load("/nonexistent/x.bsph", &err));
    assert_int_equal(err.status, BSP_ERR_IO);
    assert_non_null(strstr(err.message, "/nonexistent/x.bsph"));
    assert_null(bsp_model_load("/tmp", &err));
    assert_int_equal(err.status, BSP_ERR_IO);
    assert_null(bsp_model_load(NULL, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_model_from_memory(NULL, 10, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    void *out = (void *)1;
    assert_int_equal(bsp_model_to_memory(NULL, &out, &err), 0);
    assert_null(out);
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);

    /* a file's errors carry its path */
    char path[] = "/tmp/bsphull_test_bad_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, "BSPX", 4), 4);
    close(fd);
    assert_null(bsp_model_load(path, &err));
    assert_int_equal(err.status, BSP_ERR_MAGIC);
    assert_true(strncmp(err.message, path, strlen(path)) == 0);
    unlink(path);
}

static void test_truncation_at_every_byte(void **state)
{
    (void)state;
    size_t size;
    unsigned char *img = test_image(&size);
    for (size_t len = 0; len < size; len++) {
        unsigned char *cut = malloc(len ? len : 1); /* exact size: ASan sees any overread */
        memcpy(cut, img, len);
        bsp_error err;
        bsp_model *m = bsp_model_from_memory(cut, len, &err);
        if (m || err.status != BSP_ERR_TRUNCATED)
            print_error("length %zu: %s\n", len, m ? "loaded" : err.message);
        assert_null(m);
        assert_int_equal(err.status, BSP_ERR_TRUNCATED);
        free(cut);
    }
    /* one trailing byte: the header's size is wrong instead */
    unsigned char *longer = malloc(size + 1);
    memcpy(longer, img, size);
    longer[size] = 0;
    expect_load_error(longer, size + 1, BSP_ERR_HEADER, "file size");
    free(longer);
    bsp_free(img);
}

/* The status a single changed byte at `pos` must give. */
static int flip_status(const unsigned char *img, size_t size, size_t pos)
{
    if (pos < 4)
        return BSP_ERR_MAGIC;
    if (pos < 8)
        return BSP_ERR_ENDIAN;
    if (pos < 12)
        return BSP_ERR_VERSION;
    if (pos >= 16 && pos < 24)
        return get_u64(img + BSP_FILE_OFS_FILE_SIZE) > size ? BSP_ERR_TRUNCATED : BSP_ERR_HEADER;
    return BSP_ERR_CHECKSUM;
}

static void test_random_byte_flips_rejected(void **state)
{
    (void)state;
    size_t size;
    unsigned char *img = test_image(&size);
    unsigned char *copy = malloc(size);
    const uint64_t seed = 0xB5B5F11Full;
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed);
    for (int iter = 0; iter < 4000; iter++) {
        memcpy(copy, img, size);
        size_t pos = (size_t)bsp_test_rng_int(&rng, 0, (int)size - 1);
        copy[pos] ^= (unsigned char)bsp_test_rng_int(&rng, 1, 255);
        int want = flip_status(copy, size, pos);
        /* more changed bytes past the header's fixed fields */
        int extra = bsp_test_rng_int(&rng, 0, 3);
        if (pos >= 24)
            for (int e = 0; e < extra; e++) {
                size_t at = (size_t)bsp_test_rng_int(&rng, 24, (int)size - 1);
                if (at != pos)
                    copy[at] ^= (unsigned char)bsp_test_rng_int(&rng, 1, 255);
            }
        bsp_error err;
        bsp_model *m = bsp_model_from_memory(copy, size, &err);
        if (m || err.status != want)
            print_error("seed %llu iteration %d: byte %zu changed: %s (want %s)\n", (unsigned long long)seed, iter,
                        pos, m ? "loaded" : err.message, bsp_status_name(want));
        assert_null(m);
        assert_int_equal(err.status, want);
    }
    free(copy);
    bsp_free(img);
}

/* Offset of field f (0 plane, 1 child[0], 2 child[1]) of node i. */
static size_t node_at(const unsigned char *img, int i, int f)
{
    return section(img, BSP_FILE_SECTION_NODES) + (size_t)(BSP_FILE_NODE_SIZE * i + 4 * f);
}

static size_t plane_at(const unsigned char *img, int i, int f)
{
    return section(img, BSP_FILE_SECTION_PLANES) + (size_t)(BSP_FILE_PLANE_SIZE * i + 4 * f);
}

/* Field f of hull k: 0 root, 1..3 mins, 4..6 maxs, 7 depth. */
static size_t hull_at(const unsigned char *img, int k, int f)
{
    return section(img, BSP_FILE_SECTION_HULLS) + (size_t)(BSP_FILE_HULL_SIZE * k + 4 * f);
}

typedef struct edit {
    size_t at;
    uint32_t value;
} edit;

/* Applies the edits to a fresh copy, reseals it and expects the error. */
static void expect_edit(const unsigned char *img, size_t size, const edit *edits, int n, int status,
                        const char *text)
{
    unsigned char *copy = malloc(size);
    memcpy(copy, img, size);
    for (int i = 0; i < n; i++)
        put_u32(copy + edits[i].at, edits[i].value);
    reseal(copy, size);
    expect_load_error(copy, size, status, text);
    free(copy);
}

static uint32_t fbits(float f)
{
    uint32_t v;
    memcpy(&v, &f, 4);
    return v;
}

static void test_structural_errors(void **state)
{
    (void)state;
    size_t size;
    unsigned char *img = test_image(&size);
    /* nodes: 0 {0, 1, 3}, 1 {1, S, 2}, 2 {2, E, W}, 3 {0, S, L}, 4 {3, E, S},
     * 5 {0, 6, E}, 6 {4, E, S}; hulls roots 0, 4, S, 5 */
    {
        edit e[] = {{node_at(img, 1, 2), 7}};
        expect_edit(img, size, e, 1, BSP_ERR_NODE, "node 1: child[1] = 7 out of range (7 nodes)");
    }
    {
        edit e[] = {{node_at(img, 0, 1), 0x7FFFFFFF}};
        expect_edit(img, size, e, 1, BSP_ERR_NODE, "node 0: child[0] = 2147483647 out of range");
    }
    {
        edit e[] = {{node_at(img, 2, 1), 1}};
        expect_edit(img, size, e, 1, BSP_ERR_CHILD_ORDER, "node 2: child[0] = 1 is not greater than 2");
    }
    {
        edit e[] = {{node_at(img, 3, 1), 3}};
        expect_edit(img, size, e, 1, BSP_ERR_CHILD_ORDER, "node 3: child[0] = 3 is not greater than 3");
    }
    {
        edit e[] = {{node_at(img, 4, 1), 5}};
        expect_edit(img, size, e, 1, BSP_ERR_NODE, "node 5: second parent 4");
    }
    {
        edit e[] = {{node_at(img, 0, 2), (uint32_t)S}};
        expect_edit(img, size, e, 1, BSP_ERR_NODE, "node 3: not reachable from any hull root");
    }
    {
        edit e[] = {{node_at(img, 6, 1), 5}};
        expect_edit(img, size, e, 1, BSP_ERR_CHILD_ORDER, "node 6: child[0] = 5");
    }
    {
        edit e[] = {{node_at(img, 5, 1), (uint32_t)-7}};
        expect_edit(img, size, e, 1, BSP_ERR_CONTENTS, "node 5: child[0] = -7 is not a contents value");
    }
    {
        edit e[] = {{node_at(img, 2, 2), (uint32_t)INT32_MIN}};
        expect_edit(img, size, e, 1, BSP_ERR_CONTENTS, "node 2: child[1] = -2147483648");
    }
    {
        edit e[] = {{node_at(img, 2, 0), 5}};
        expect_edit(img, size, e, 1, BSP_ERR_NODE, "node 2: plane 5 out of range (5 planes)");
    }
    {
        edit e[] = {{node_at(img, 2, 0), (uint32_t)-1}};
        expect_edit(img, size, e, 1, BSP_ERR_NODE, "node 2: plane -1 out of range");
    }
    /* planes */
    {
        edit e[] = {{plane_at(img, 2, 0), fbits(0.9f)}};
        expect_edit(img, size, e, 1, BSP_ERR_PLANE, "plane 2: normal length");
    }
    {
        edit e[] = {{plane_at(img, 2, 3), fbits(NAN)}};
        expect_edit(img, size, e, 1, BSP_ERR_PLANE, "plane 2: non-finite");
    }
    {
        edit e[] = {{plane_at(img, 4, 1), fbits(INFINITY)}};
        expect_edit(img, size, e, 1, BSP_ERR_PLANE, "plane 4: non-finite");
    }
    {
        edit e[] = {{plane_at(img, 0, 0), fbits(-1.0f)}};
        expect_edit(img, size, e, 1, BSP_ERR_PLANE, "plane 0: axial normal points along -axis");
    }
    {
        /* plane 2 is oblique: give it type X */
        unsigned char *copy = malloc(size);
        memcpy(copy, img, size);
        copy[section(img, BSP_FILE_SECTION_PLANE_TYPES) + 2] = BSP_PLANE_X;
        reseal(copy, size);
        expect_load_error(copy, size, BSP_ERR_PLANE, "plane 2: type 0 does not match its normal (3)");
        copy[section(img, BSP_FILE_SECTION_PLANE_TYPES) + 2] = 9;
        reseal(copy, size);
        expect_load_error(copy, size, BSP_ERR_PLANE, "plane 2: type 9");
        free(copy);
    }
    /* hulls */
    {
        edit e[] = {{hull_at(img, 0, 7), 4}};
        expect_edit(img, size, e, 1, BSP_ERR_DEPTH, "hull 0 (submodel 0 hull 0): depth 4 stored, tree has 3");
    }
    {
        edit e[] = {{hull_at(img, 3, 7), 1}};
        expect_edit(img, size, e, 1, BSP_ERR_DEPTH, "hull 3 (submodel 1 hull 1): depth 1 stored, tree has 2");
    }
    {
        edit e[] = {{hull_at(img, 2, 7), 1}};
        expect_edit(img, size, e, 1, BSP_ERR_DEPTH, "hull 2 (submodel 1 hull 0): depth 1 stored, tree has 0");
    }
    {
        edit e[] = {{hull_at(img, 1, 0), 7}};
        expect_edit(img, size, e, 1, BSP_ERR_HULL, "hull 1 (submodel 0 hull 1): root 7 out of range");
    }
    {
        edit e[] = {{hull_at(img, 2, 0), (uint32_t)-8}};
        expect_edit(img, size, e, 1, BSP_ERR_CONTENTS, "hull 2 (submodel 1 hull 0): root -8");
    }
    {
        edit e[] = {{hull_at(img, 3, 0), 4}};
        expect_edit(img, size, e, 1, BSP_ERR_HULL, "hull 3 (submodel 1 hull 1): root 4 is also the root of hull 1");
    }
    {
        edit e[] = {{hull_at(img, 1, 1), fbits(NAN)}};
        expect_edit(img, size, e, 1, BSP_ERR_HULL, "hull 1 (submodel 0 hull 1): box");
    }
    {
        edit e[] = {{hull_at(img, 1, 6), fbits(-30.0f)}};
        expect_edit(img, size, e, 1, BSP_ERR_HULL, "hull 1 (submodel 0 hull 1): box");
    }
    {
        edit e[] = {{section(img, BSP_FILE_SECTION_SUBMODELS) + 4, fbits(INFINITY)}};
        expect_edit(img, size, e, 1, BSP_ERR_HULL, "submodel 0: bounds");
    }
    {
        edit e[] = {{section(img, BSP_FILE_SECTION_SUBMODELS) + BSP_FILE_SUBMODEL_SIZE, fbits(1.0f)}};
        expect_edit(img, size, e, 1, BSP_ERR_HULL, "submodel 1: bounds");
    }
    {
        edit e[] = {{section(img, BSP_FILE_SECTION_SUBMODELS) + BSP_FILE_SUBMODEL_SIZE + 28, fbits(NAN)}};
        expect_edit(img, size, e, 1, BSP_ERR_HULL, "submodel 1: origin is not finite");
    }
    {
        edit e[] = {{section(img, BSP_FILE_SECTION_SUBMODELS) + 36, 0xFFFFFFFFu}};
        expect_edit(img, size, e, 1, BSP_ERR_HULL, "submodel 0: -1 mixed-contents brushes");
    }
    bsp_free(img);
}

/* A file whose hull is one node deeper than BSP_MAX_DEPTH, with a valid
 * checksum: saved from a model whose hull 0 is a chain of BSP_MAX_DEPTH
 * nodes and hull 1 one node after it, then edited so that the chain's last
 * node leads into hull 1's node, hull 1 becoming a leaf. */
/* A compiled room with its entities and faces as an image. */
static unsigned char *room_image(size_t *size)
{
    size_t len;
    char *text = bsp_test_read_file("data/room.map", &len);
    assert_non_null(text);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    free(text);
    assert_non_null(m);
    void *buf = NULL;
    *size = bsp_model_to_memory(m, &buf, &err);
    assert_true(*size > 0);
    bsp_model_free(m);
    return buf;
}

/* Every field of the entity and face sections is checked at load, and
 * the message names the record. */
static void test_entity_and_face_errors(void **state)
{
    (void)state;
    size_t size;
    unsigned char *img = room_image(&size);
    bsp_error err;
    bsp_model *m = bsp_model_from_memory(img, size, &err);
    assert_non_null(m);
    uint32_t nf = get_u32(img + BSP_FILE_OFS_NUM_FACES), nb = get_u32(img + BSP_FILE_OFS_NUM_STRING_BYTES);
    assert_int_equal(nf, bsp_model_faces(m)->num_faces);
    assert_true(nf > 2 && get_u32(img + BSP_FILE_OFS_NUM_ENTITIES) > 0);
    /* two faces in different leaves, for the order check */
    size_t j = 1;
    while (j < nf && bsp_model_faces(m)->faces[j].leaf == bsp_model_faces(m)->faces[0].leaf)
        j++;
    assert_true(j < nf);
    bsp_model_free(m);
    size_t ent = section(img, BSP_FILE_SECTION_ENTITIES), pairs = section(img, BSP_FILE_SECTION_PAIRS);
    size_t strs = section(img, BSP_FILE_SECTION_STRINGS), faces = section(img, BSP_FILE_SECTION_FACES);
    size_t verts = section(img, BSP_FILE_SECTION_FACE_VERTICES), sub = section(img, BSP_FILE_SECTION_SUBMODELS);
    uint32_t ne = get_u32(img + BSP_FILE_OFS_NUM_ENTITIES), nv = get_u32(img + BSP_FILE_OFS_NUM_FACE_VERTICES);
    uint32_t last_pairs = get_u32(img + ent + BSP_FILE_ENTITY_SIZE * (ne - 1) + 4);
    assert_true(last_pairs > 0 && nv > 3);
    size_t f0 = faces, fj = faces + j * BSP_FILE_FACE_SIZE;
    const struct {
        edit e;
        int status;
        const char *text;
    } cases[] = {
        {{ent, 1}, BSP_ERR_ENTITY, "entity 0: pairs 1+"},
        {{ent + 4, 1000}, BSP_ERR_ENTITY, "entity 0: pairs 0+1000"},
        {{ent + 8, 9}, BSP_ERR_ENTITY, "entity 0: submodel 9 outside -1..0"},
        {{ent + 8, (uint32_t)-2}, BSP_ERR_ENTITY, "entity 0: submodel -2"},
        {{pairs, nb}, BSP_ERR_ENTITY, "pair 0: key"},
        {{pairs + 4, 0xFFFFFFFFu}, BSP_ERR_ENTITY, "pair 0: key 0 or value 4294967295 outside"},
        {{strs + nb - 4, 0x41414141u}, BSP_ERR_ENTITY, "strings: the last of"},
        {{f0, 1u << 30}, BSP_ERR_FACE, "face 0: leaf 1073741824"},
        {{f0 + 4, 1}, BSP_ERR_FACE, "face 0: submodel 1 outside 0..0"},
        {{f0 + 8, 7}, BSP_ERR_FACE, "contents 7 unknown"},
        {{f0 + 12, (uint32_t)BSP_CONTENTS_LAVA}, BSP_ERR_FACE, "face 0: leaf"},
        {{fj, 0}, BSP_ERR_FACE, "not sorted by submodel and leaf"},
        {{f0 + 16, fbits(2.0f)}, BSP_ERR_FACE, "face 0: plane non-finite or not unit"},
        {{f0 + 28, fbits(INFINITY)}, BSP_ERR_FACE, "face 0: plane non-finite"},
        {{f0 + 36, 2}, BSP_ERR_FACE, "face 0: vertices 0+2 outside"},
        {{f0 + 32, 0xFFFFFFF0u}, BSP_ERR_FACE, "face 0: vertices 4294967280+"},
        {{verts + 4, fbits(NAN)}, BSP_ERR_FACE, "face vertex 0: not finite"},
        {{BSP_FILE_OFS_NUM_FACES, nf + 1}, BSP_ERR_HEADER, "faces section is"},
        {{BSP_FILE_OFS_NUM_ENTITIES, 0x80000000u}, BSP_ERR_HEADER, "2147483648 entities"},
        /* each part of a check alone */
        {{ent + BSP_FILE_ENTITY_SIZE * (ne - 1) + 4, last_pairs - 1}, BSP_ERR_ENTITY, "entities use "},
        {{f0 + 20, fbits(NAN)}, BSP_ERR_FACE, "face 0: plane non-finite"},
        {{f0 + 4, (uint32_t)-1}, BSP_ERR_FACE, "face 0: submodel -1 outside 0..0"},
        {{f0 + 32, nv - 2}, BSP_ERR_FACE, "face 0: vertices "},
        {{sub + 28, fbits(NAN)}, BSP_ERR_HULL, "submodel 0: origin is not finite"},
        {{sub + 32, fbits(-INFINITY)}, BSP_ERR_HULL, "submodel 0: origin is not finite"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++)
        expect_edit(img, size, &cases[i].e, 1, cases[i].status, cases[i].text);
    bsp_free(img);
}

static void test_load_rejects_too_deep(void **state)
{
    (void)state;
    enum { N = BSP_MAX_DEPTH };
    bsp_cnode *chain = chain_nodes(N, E, S);
    const bsp_cnode one[] = {{0, {E, S}}};
    bsp_build_hull h[2];
    memset(h, 0, sizeof h);
    h[0].nodes = chain;
    h[0].num_nodes = N;
    h[0].root = 0;
    h[1].nodes = one;
    h[1].num_nodes = 1;
    h[1].root = 0;
    h[1].mins[2] = -1;
    bsp_build_input in = build_input(test_planes, 1, 1, 2, h);
    bsp_error err;
    bsp_model *m = bsp_model_build(&in, &err);
    free(chain);
    assert_non_null(m);
    assert_int_equal(m->hulls[0].depth, N);
    assert_int_equal(m->hulls[1].root, N);
    unsigned char *img;
    size_t size = bsp_model_to_memory(m, (void **)&img, &err);
    assert_true(size > 0);
    bsp_model_free(m);

    /* as saved, BSP_MAX_DEPTH deep: loads */
    m = bsp_model_from_memory(img, size, &err);
    assert_non_null(m);
    assert_int_equal(m->hulls[0].depth, N);
    bsp_model_free(m);

    edit e[] = {
        {node_at(img, N - 1, 1), N},
        {hull_at(img, 1, 0), (uint32_t)S},
        {hull_at(img, 1, 7), 0},
        {hull_at(img, 0, 7), N + 1},
    };
    bsp_test_counter_reset();
    bsp_test_counter_install();
    expect_edit(img, size, e, 4, BSP_ERR_DEPTH, "hull 0 (submodel 0 hull 0): depth 257 exceeds BSP_MAX_DEPTH (256)");
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    bsp_set_allocator(NULL);
    unsigned char *copy = malloc(size);
    assert_non_null(copy);
    memcpy(copy, img, size);
    for (int i = 0; i < 4; i++)
        put_u32(copy + e[i].at, e[i].value);
    reseal(copy, size);
    memset(&err, 0, sizeof err);
    assert_null(bsp_model_from_memory(copy, size, &err));
    assert_int_equal(err.status, BSP_ERR_DEPTH);
    assert_string_equal(err.message, "hull 0 (submodel 0 hull 0): depth 257 exceeds BSP_MAX_DEPTH (256)");

    /* the same file through bsp_model_load: the message carries the path */
    char path[] = "/tmp/bsphull_test_deep_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, copy, size), (ssize_t)size);
    close(fd);
    assert_null(bsp_model_load(path, &err));
    assert_int_equal(err.status, BSP_ERR_DEPTH);
    char want[sizeof err.message];
    snprintf(want, sizeof want, "%s: hull 0 (submodel 0 hull 0): depth 257 exceeds BSP_MAX_DEPTH (256)", path);
    assert_string_equal(err.message, want);
    unlink(path);
    free(copy);

    /* a stored depth that hides the real one is the mismatch error */
    e[3].value = N;
    expect_edit(img, size, e, 4, BSP_ERR_DEPTH, "hull 0 (submodel 0 hull 0): depth 256 stored, tree has 257");
    bsp_free(img);
}

static void test_noncontiguous_hull_rejected(void **state)
{
    (void)state;
    /* two hulls, two nodes each: [0]->[1] and [2]->[3] */
    const bsp_cnode t[] = {{0, {1, S}}, {2, {E, S}}};
    bsp_build_hull h[2];
    memset(h, 0, sizeof h);
    for (int k = 0; k < 2; k++) {
        h[k].nodes = t;
        h[k].num_nodes = 2;
        h[k].root = 0;
    }
    h[1].mins[0] = -1;
    bsp_build_input in = build_input(test_planes, 3, 1, 2, h);
    bsp_error err;
    bsp_model *m = bsp_model_build(&in, &err);
    assert_non_null(m);
    assert_int_equal(m->hulls[1].root, 2);
    unsigned char *img;
    size_t size = bsp_model_to_memory(m, (void **)&img, &err);
    assert_true(size > 0);
    bsp_model_free(m);
    /* interleave: hull 0 = [0]->[2], hull 1 = [1]->[3] */
    edit e[] = {
        {node_at(img, 0, 1), 2}, {node_at(img, 1, 0), 1}, {node_at(img, 1, 1), 3},
        {node_at(img, 1, 2), (uint32_t)S}, {node_at(img, 2, 0), 1}, {node_at(img, 2, 1), (uint32_t)E},
        {hull_at(img, 1, 0), 1},
    };
    expect_edit(img, size, e, 7, BSP_ERR_HULL, "hull 0 (submodel 0 hull 0): node 2 is not contiguous");
    bsp_free(img);
}

/* The submodel record's origin and mixed-contents count go through the
 * file, and the accessors check their arguments. */
static void test_submodel_origin_and_count_in_file(void **state)
{
    (void)state;
    size_t size;
    unsigned char *img = test_image(&size);
    size_t at = section(img, BSP_FILE_SECTION_SUBMODELS) + BSP_FILE_SUBMODEL_SIZE; /* submodel 1 */
    const float origin[3] = {320, -8.5f, 64};
    for (int c = 0; c < 3; c++) {
        uint32_t bits;
        memcpy(&bits, &origin[c], sizeof bits);
        put_u32(img + at + 24 + 4 * c, bits);
    }
    put_u32(img + at + 36, 5);
    reseal(img, size);
    bsp_error err;
    bsp_model *m = bsp_model_from_memory(img, size, &err);
    assert_non_null(m);
    float o[3];
    assert_int_equal(bsp_model_submodel_origin(m, 1, o), BSP_OK);
    assert_memory_equal(o, origin, sizeof o);
    assert_int_equal(bsp_model_submodel_origin(m, 0, o), BSP_OK);
    assert_true(o[0] == 0 && o[1] == 0 && o[2] == 0);
    assert_int_equal(bsp_model_get_info(m).mixed_contents_brushes, 5);
    assert_int_equal(bsp_model_submodel_origin(m, 2, o), BSP_ERR_RANGE);
    assert_int_equal(bsp_model_submodel_origin(m, -1, o), BSP_ERR_RANGE);
    assert_int_equal(bsp_model_submodel_origin(NULL, 0, o), BSP_ERR_ARGUMENT);
    assert_int_equal(bsp_model_submodel_origin(m, 0, NULL), BSP_ERR_ARGUMENT);
    bsp_model_free(m);
    bsp_free(img);
}

static void test_header_errors(void **state)
{
    (void)state;
    size_t size;
    unsigned char *img = test_image(&size);
    unsigned char *copy = malloc(size);
#define FRESH() memcpy(copy, img, size)

    FRESH();
    copy[3] = 'X';
    expect_load_error(copy, size, BSP_ERR_MAGIC, "magic");
    expect_load_error(copy, 2, BSP_ERR_TRUNCATED, "shorter than the 288-byte header"); /* "BS" is a prefix */
    expect_load_error((const unsigned char *)"BX", 2, BSP_ERR_MAGIC, NULL);
    FRESH();
    put_u32(copy + BSP_FILE_OFS_BYTE_ORDER, 0x04030201); /* as a big-endian writer would */
    expect_load_error(copy, size, BSP_ERR_ENDIAN, "byte order marker 0x04030201");
    FRESH();
    put_u32(copy + BSP_FILE_OFS_VERSION, 5);
    expect_load_error(copy, size, BSP_ERR_VERSION, "offset 8: version 5, this library reads 4");
    /* an older file, even one shorter than today's header: rebuild it */
    FRESH();
    put_u32(copy + BSP_FILE_OFS_VERSION, 1);
    expect_load_error(copy, size, BSP_ERR_VERSION,
                      "offset 8: version 1, this library reads 4: rebuild it with bsphull compile");
    expect_load_error(copy, 128, BSP_ERR_VERSION, "version 1");
    /* version 2: submodels without origin and mixed-contents count */
    FRESH();
    put_u32(copy + BSP_FILE_OFS_VERSION, 2);
    expect_load_error(copy, size, BSP_ERR_VERSION, "version 2, this library reads 4: rebuild it");
    /* version 3: no collision brushes, a 256-byte header */
    FRESH();
    put_u32(copy + BSP_FILE_OFS_VERSION, 3);
    expect_load_error(copy, size, BSP_ERR_VERSION, "version 3, this library reads 4: rebuild it");
    FRESH();
    copy[BSP_FILE_OFS_CHECKSUM] ^= 1;
    expect_load_error(copy, size, BSP_ERR_CHECKSUM, "offset 12: checksum");
    FRESH();
    copy[size - 1] ^= 0x80;
    expect_load_error(copy, size, BSP_ERR_CHECKSUM, NULL);
    FRESH();
    put_u64(copy + BSP_FILE_OFS_FILE_SIZE, UINT64_MAX);
    expect_load_error(copy, size, BSP_ERR_TRUNCATED, "its header says 18446744073709551615");

    /* resealed: the header itself is inconsistent */
    struct {
        size_t at;
        uint64_t value;
        int wide;
        const char *text;
    } cases[] = {
        {BSP_FILE_OFS_HEADER_SIZE, 64, 0, "header size 64"},
        {BSP_FILE_OFS_NUM_HULLS, 0, 0, "0 hulls per submodel"},
        {BSP_FILE_OFS_NUM_HULLS, 9, 0, "9 hulls per submodel"},
        {BSP_FILE_OFS_NUM_SUBMODELS, 0, 0, "0 submodels"},
        {BSP_FILE_OFS_NUM_NODES, 8, 0, "nodes section is 84 bytes, counts need 96"},
        {BSP_FILE_OFS_NUM_NODES, 0x80000000u, 0, "2147483648 nodes is too many"},
        {BSP_FILE_OFS_NUM_PLANES, 0xFFFFFFFFu, 0, "4294967295 planes is too many"},
        {BSP_FILE_OFS_SECTIONS + 16 * BSP_FILE_SECTION_HULLS + 8, 1u << 20, 1, "hulls section is 1048576 bytes"},
        {BSP_FILE_OFS_SECTIONS + 16 * BSP_FILE_SECTION_NODES, 64, 1, "nodes section at 64+84 lies outside"},
        {BSP_FILE_OFS_SECTIONS + 16 * BSP_FILE_SECTION_SUBMODELS, UINT64_MAX - 8, 1, "submodels section at"},
        {BSP_FILE_OFS_SECTIONS + 16 * BSP_FILE_SECTION_SUBMODELS, 0, 1, "lies outside"},
        {BSP_FILE_OFS_SECTIONS + 16 * BSP_FILE_SECTION_HULLS, BSP_FILE_HEADER_SIZE + 8, 1,
         "hulls section overlaps the planes section"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        FRESH();
        if (cases[i].wide)
            put_u64(copy + cases[i].at, cases[i].value);
        else
            put_u32(copy + cases[i].at, (uint32_t)cases[i].value);
        reseal(copy, size);
        expect_load_error(copy, size, BSP_ERR_HEADER, cases[i].text);
    }
    /* the end of the submodels section past the file */
    FRESH();
    put_u64(copy + BSP_FILE_OFS_SECTIONS + 16 * BSP_FILE_SECTION_SUBMODELS, size - 8);
    reseal(copy, size);
    expect_load_error(copy, size, BSP_ERR_HEADER, "submodels section at");
#undef FRESH
    free(copy);
    bsp_free(img);
}

/* The collision brush sections (version 4): an image of a small generated
 * level (rotated brushes, so with edge bevels; a door, so two
 * submodels). */
static unsigned char *brush_image(size_t *size, uint32_t *num_brushes, uint32_t *num_sides)
{
    bsp_levelgen_options o = bsp_levelgen_defaults();
    o.num_brushes = 4;
    o.num_entities = 1;
    o.rotated_fraction = 1;
    o.liquid_fraction = o.clip_fraction = o.sky_fraction = 0;
    size_t len;
    char *text = bsp_levelgen(5, &o, &len);
    assert_non_null(text);
    bsp_compile_options co = bsp_default_compile_options();
    co.num_hulls = 1;
    co.store_faces = co.store_entities = 0;
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, &co, &err);
    free(text);
    assert_non_null(m);
    void *img;
    *size = bsp_model_to_memory(m, &img, &err);
    assert_true(*size > 0);
    bsp_model_free(m);
    *num_brushes = get_u32((unsigned char *)img + BSP_FILE_OFS_NUM_BRUSHES);
    *num_sides = get_u32((unsigned char *)img + BSP_FILE_OFS_NUM_BRUSH_SIDES);
    return img;
}

/* Offset of field f of brush i (0 submodel, 1 contents, 2 first side, 3
 * count), of component f of brush side i (0..2 normal, 3 dist). */
static size_t brush_at(const unsigned char *img, uint32_t i, int f)
{
    return section(img, BSP_FILE_SECTION_BRUSHES) + (size_t)(BSP_FILE_BRUSH_SIZE * i + 4 * (uint32_t)f);
}

static size_t side_at(const unsigned char *img, uint32_t i, int f)
{
    return section(img, BSP_FILE_SECTION_BRUSH_SIDES) + (size_t)(BSP_FILE_BRUSH_SIDE_SIZE * i + 4 * (uint32_t)f);
}

static void test_brush_sections(void **state)
{
    (void)state;
    size_t size;
    uint32_t nb, ns;
    unsigned char *img = brush_image(&size, &nb, &ns);
    printf("brush image: %u brushes, %u sides, %zu bytes\n", nb, ns, size);
    assert_true(nb == 6 && ns > 6 * nb);
    uint32_t last = nb - 1;
    uint32_t first1 = get_u32(img + brush_at(img, 1, 2)), n0 = get_u32(img + brush_at(img, 0, 3));
    uint32_t last_first = get_u32(img + brush_at(img, last, 2)), last_n = get_u32(img + brush_at(img, last, 3));
    assert_int_equal(first1, n0);
    assert_true(n0 > 6 && last_n > 6);
    assert_int_equal(get_u32(img + brush_at(img, last, 0)), 1); /* the door */
    assert_int_equal(get_u32(img + brush_at(img, 0, 0)), 0);
    char text[160];
    {
        edit e[] = {{brush_at(img, 1, 0), 99}};
        expect_edit(img, size, e, 1, BSP_ERR_BRUSH, "brush 1: submodel 99 out of range (2 submodels)");
    }
    {
        edit e[] = {{brush_at(img, 0, 0), 1}};
        expect_edit(img, size, e, 1, BSP_ERR_BRUSH, "brush 1: submodel 0 after submodel 1, not sorted");
    }
    {
        edit e[] = {{brush_at(img, 2, 1), (uint32_t)BSP_CONTENTS_EMPTY}};
        expect_edit(img, size, e, 1, BSP_ERR_BRUSH, "brush 2: contents -1 is not a brush's");
    }
    {
        edit e[] = {{brush_at(img, 1, 2), first1 + 1}};
        snprintf(text, sizeof text, "brush 1: first side %u, expected %u (sides in brush order)", first1 + 1, first1);
        expect_edit(img, size, e, 1, BSP_ERR_BRUSH, text);
    }
    {
        edit e[] = {{brush_at(img, 0, 3), 5}};
        expect_edit(img, size, e, 1, BSP_ERR_BRUSH, "brush 0: 5 sides, expected 6..4096");
    }
    {
        edit e[] = {{brush_at(img, last, 3), last_n + 1}};
        snprintf(text, sizeof text, "brush %u: sides %u+%u past the %u brush sides", last, last_first, last_n + 1, ns);
        expect_edit(img, size, e, 1, BSP_ERR_BRUSH, text);
    }
    {
        edit e[] = {{brush_at(img, last, 3), last_n - 1}};
        snprintf(text, sizeof text, "brushes use %u of the %u brush sides", ns - 1, ns);
        expect_edit(img, size, e, 1, BSP_ERR_BRUSH, text);
    }
    {
        edit e[] = {{side_at(img, 3, 1), fbits(NAN)}};
        expect_edit(img, size, e, 1, BSP_ERR_BRUSH, "brush side 3: non-finite normal or dist");
    }
    {
        edit e[] = {{side_at(img, 0, 0), fbits(2.0f)}};
        expect_edit(img, size, e, 1, BSP_ERR_BRUSH, "brush side 0: normal length 2 is not 1");
    }
    {
        edit e[] = {{side_at(img, 1, 0), fbits(1.0f)}};
        expect_edit(img, size, e, 1, BSP_ERR_BRUSH, "brush 0: side 1 is not along -x");
    }
    {
        edit e[] = {{side_at(img, 6, 0), 0}, {side_at(img, 6, 1), 0}, {side_at(img, 6, 2), fbits(1.0f)}};
        expect_edit(img, size, e, 3, BSP_ERR_BRUSH, "brush 0: side 6 is axial, after the six axial ones");
    }
    {
        edit e[] = {{side_at(img, 2, 3), fbits(-1e6f)}};
        expect_edit(img, size, e, 1, BSP_ERR_BRUSH, "brush 0: axial sides give y from");
    }
    {
        edit e[] = {{side_at(img, 4, 3), fbits(2e5f)}};
        expect_edit(img, size, e, 1, BSP_ERR_BRUSH, "to 200000");
    }
    /* the header's counts */
    {
        edit e[] = {{BSP_FILE_OFS_NUM_BRUSHES, 0x80000000u}};
        expect_edit(img, size, e, 1, BSP_ERR_HEADER, "2147483648 brushes or");
    }
    {
        edit e[] = {{BSP_FILE_OFS_NUM_BRUSH_SIDES, ns + 1}};
        snprintf(text, sizeof text, "brush_sides section is %u bytes, counts need %u", 16 * ns, 16 * (ns + 1));
        expect_edit(img, size, e, 1, BSP_ERR_HEADER, text);
    }
    {
        edit e[] = {{BSP_FILE_OFS_NUM_BRUSHES, nb - 1}};
        expect_edit(img, size, e, 1, BSP_ERR_HEADER, "brushes section is");
    }
    /* cut anywhere: truncated, never a crash (ASan reads the exact size) */
    for (size_t len = 0; len < size; len++) {
        unsigned char *cut = malloc(len ? len : 1);
        memcpy(cut, img, len);
        bsp_error err;
        bsp_model *m = bsp_model_from_memory(cut, len, &err);
        assert_null(m);
        assert_int_equal(err.status, BSP_ERR_TRUNCATED);
        free(cut);
    }
    /* bytes changed in the brush sections and resealed: refused as a bad
     * brush, or (a change that keeps every invariant) loaded and swept */
    unsigned char *copy = malloc(size);
    size_t lo = section(img, BSP_FILE_SECTION_BRUSHES), hi = side_at(img, ns, 0);
    const uint64_t seed = 0xB0B5EEDull;
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed);
    int loaded = 0, refused = 0;
    for (int iter = 0; iter < 2000; iter++) {
        memcpy(copy, img, size);
        for (int k = bsp_test_rng_int(&rng, 1, 3); k > 0; k--)
            copy[(size_t)bsp_test_rng_int(&rng, (int)lo, (int)hi - 1)] ^= (unsigned char)bsp_test_rng_int(&rng, 1, 255);
        reseal(copy, size);
        bsp_error err;
        bsp_model *m = bsp_model_from_memory(copy, size, &err);
        if (!m && err.status != BSP_ERR_BRUSH)
            print_error("seed %llu iteration %d: %s\n", (unsigned long long)seed, iter, err.message);
        assert_true(m || err.status == BSP_ERR_BRUSH);
        if (m) {
            const float mins[3] = {-3, -3, -3}, maxs[3] = {5, 5, 5}, a[3] = {-900, -800, -700}, b[3] = {900, 800, 700};
            assert_int_equal(bsp_trace_box(m, 0, mins, maxs, a, b).status, BSP_OK);
            assert_int_equal(bsp_trace_box(m, 1, mins, maxs, b, a).status, BSP_OK);
            loaded++;
            bsp_model_free(m);
        } else {
            refused++;
        }
    }
    assert_true(refused > 1000 && loaded > 10);
    free(copy);
    bsp_free(img);
}

/* A file whose sections are laid out differently still loads, and
 * re-serialises to the canonical layout. */
static void test_sections_in_any_order(void **state)
{
    (void)state;
    size_t size;
    unsigned char *img = test_image(&size);
    /* move the submodels section to the end, 8 bytes later */
    size_t sub = section(img, BSP_FILE_SECTION_SUBMODELS), bytes = 2 * BSP_FILE_SUBMODEL_SIZE;
    assert_int_equal(sub + bytes, size);
    unsigned char *big = calloc(1, size + 8 + bytes);
    memcpy(big, img, size);
    memcpy(big + size + 8, img + sub, bytes);
    memset(big + sub, 0xAA, bytes);
    put_u64(big + BSP_FILE_OFS_SECTIONS + 16 * BSP_FILE_SECTION_SUBMODELS, size + 8);
    put_u64(big + BSP_FILE_OFS_FILE_SIZE, size + 8 + bytes);
    reseal(big, size + 8 + bytes);
    bsp_error err;
    bsp_model *m = bsp_model_from_memory(big, size + 8 + bytes, &err);
    assert_non_null(m);
    void *again;
    assert_int_equal(bsp_model_to_memory(m, &again, &err), size);
    assert_memory_equal(again, img, size);
    bsp_free(again);
    bsp_model_free(m);
    free(big);
    bsp_free(img);
}

static void test_load_nomem(void **state)
{
    (void)state;
    size_t size;
    unsigned char *img = test_image(&size);
    char path[] = "/tmp/bsphull_test_nomem_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, img, size), (ssize_t)size);
    close(fd);
    bsp_test_counter_reset();
    bsp_test_counter_install();
    for (int which = 0; which < 3; which++) {
        int failures = 0;
        for (long n = 0;; n++) {
            bsp_test_counter_fail_after(n);
            bsp_error err;
            bsp_model *m = NULL;
            void *out = NULL;
            int ok;
            if (which == 0) {
                m = bsp_model_from_memory(img, size, &err);
                ok = m != NULL;
            } else if (which == 1) {
                m = bsp_model_load(path, &err);
                ok = m != NULL;
            } else {
                bsp_test_counter_fail_after(-1);
                bsp_model *src = test_model();
                bsp_test_counter_fail_after(n);
                ok = bsp_model_to_memory(src, &out, &err) > 0;
                bsp_test_counter_fail_after(-1);
                bsp_model_free(src);
            }
            bsp_test_counter_fail_after(-1);
            if (ok) {
                bsp_model_free(m);
                bsp_free(out);
                assert_int_equal(bsp_test_counter_live_bytes(), 0);
                break;
            }
            assert_int_equal(err.status, BSP_ERR_NOMEM);
            assert_int_equal(bsp_test_counter_live_bytes(), 0);
            failures++;
        }
        /* from memory: the model only; from a file: the file's bytes too */
        assert_int_equal(failures, which == 1 ? 2 : 1);
    }
    bsp_set_allocator(NULL);
    unlink(path);
    bsp_free(img);
}

/* Seeded random trees through build, save and load: the loaded model is the
 * built one, byte for byte. */
static void test_random_trees_round_trip(void **state)
{
    (void)state;
    const uint64_t seed = 20240601;
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed);
    bsp_dplane planes[40];
    for (int i = 0; i < 40; i++) {
        bsp_synth_random_normal(&rng, bsp_test_rng_int(&rng, 0, 1), planes[i].normal);
        planes[i].dist = (double)bsp_test_rng_int(&rng, -8, 8) * 16;
    }
    for (int iter = 0; iter < 50; iter++) {
        bsp_cnode nodes[200];
        int count = bsp_test_rng_int(&rng, 1, 200);
        /* node i's children are later nodes or leaves, then indices shuffled */
        int perm[200];
        for (int i = 0; i < count; i++)
            perm[i] = i;
        for (int i = count - 1; i > 0; i--) {
            int j = bsp_test_rng_int(&rng, 0, i), t = perm[i];
            perm[i] = perm[j];
            perm[j] = t;
        }
        int next = 1;
        for (int i = 0; i < count; i++) {
            bsp_cnode *n = &nodes[perm[i]];
            n->plane = bsp_test_rng_int(&rng, 0, 39);
            for (int c = 0; c < 2; c++) {
                if (next < count && bsp_test_rng_int(&rng, 0, 2))
                    n->child[c] = perm[next++];
                else
                    n->child[c] = -bsp_test_rng_int(&rng, 1, 6);
            }
        }
        bsp_error err;
        bsp_model *m = bsp_synth_tree_model(planes, 40, nodes, (size_t)count, perm[0], &err);
        if (!m)
            print_error("seed %llu iteration %d: %s\n", (unsigned long long)seed, iter, err.message);
        assert_non_null(m);
        assert_true(m->num_nodes <= (uint32_t)next);
        for (uint32_t i = 0; i < m->num_nodes; i++) {
            for (int c = 0; c < 2; c++)
                assert_true(m->nodes[i].child[c] < 0 || (uint32_t)m->nodes[i].child[c] > i);
            assert_false(m->nodes[i].child[0] < 0 && m->nodes[i].child[0] == m->nodes[i].child[1]);
        }
        void *img;
        size_t size = bsp_model_to_memory(m, &img, &err);
        bsp_model *back = bsp_model_from_memory(img, size, &err);
        assert_non_null(back);
        assert_memory_equal(back->nodes, m->nodes, m->num_nodes * sizeof *m->nodes);
        assert_memory_equal(back->planes, m->planes, m->num_planes * sizeof *m->planes);
        assert_int_equal(back->hulls[0].depth, m->hulls[0].depth);
        bsp_model_free(back);
        bsp_free(img);
        bsp_model_free(m);
    }
}

/* bsp_model_alloc refuses counts whose block size overflows size_t, each
 * count alone (a product past SIZE_MAX, or for byte counts the sum) and the
 * submodel-hull product, with BSP_ERR_NOMEM and its message; counts the
 * file format allows (below 2^32 each) never overflow on a 64-bit size_t,
 * so the loader cannot reach this. */
static void test_alloc_size_overflow(void **state)
{
    (void)state;
    static const size_t big[] = {SIZE_MAX, SIZE_MAX - 100};
    const size_t fields = sizeof(bsp_model_counts) / sizeof(size_t);
    for (size_t f = 0; f < fields; f++) {
        for (size_t v = 0; v < sizeof big / sizeof big[0]; v++) {
            bsp_model_counts c = {4, 4, 1, 1, 0, 0, 0, 0, 0, 0, 0};
            ((size_t *)&c)[f] = big[v];
            bsp_error err;
            bsp_error_clear(&err);
            bsp_model *m = bsp_model_alloc(&c, &err);
            if (m)
                fail_msg("count %zu = %zu: allocated", f, big[v]);
            assert_int_equal(err.status, BSP_ERR_NOMEM);
            assert_string_equal(err.message, "model size overflows");
        }
    }
    /* submodels * hulls overflows though each is representable */
    bsp_model_counts c = {4, 4, SIZE_MAX / 4, 8, 0, 0, 0, 0, 0, 0, 0};
    bsp_error err;
    assert_null(bsp_model_alloc(&c, &err));
    assert_int_equal(err.status, BSP_ERR_NOMEM);
    assert_string_equal(err.message, "model size overflows");
    /* and the smallest counts still allocate */
    bsp_model_counts ok = {1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0};
    bsp_model *m = bsp_model_alloc(&ok, &err);
    assert_non_null(m);
    assert_int_equal(bsp_model_get_info(m).num_nodes, 1);
    bsp_model_free(m);
}

/* A model without submodels or without hulls has no entry grids; the
 * point hull is hull 0 only when all six of its box's bounds are zero,
 * else the zero box's hull found by size, or NULL; bsp_model_hull_for_box
 * refuses each bad argument alone. */
static void test_point_hull_and_empty_layouts(void **state)
{
    (void)state;
    bsp_error err;
    for (int k = 0; k < 2; k++) {
        bsp_model_counts c = {1, 1, k ? 1 : 0, k ? 0 : 2, 0, 0, 0, 0, 0, 0, 0};
        bsp_model *m = bsp_model_alloc(&c, &err);
        assert_non_null(m);
        assert_null(m->grids);
        assert_null(m->brush_roots);
        bsp_model_free(m);
    }
    bsp_model_counts c = {1, 1, 1, 2, 0, 0, 0, 0, 0, 0, 0};
    bsp_model *m = bsp_model_alloc(&c, &err);
    assert_non_null(m);
    assert_non_null(m->grids);
    bsp_hull *h = bsp_w_hulls(m);
    for (int bound = 0; bound < 6; bound++) {
        memset(h, 0, 2 * sizeof *h);
        (bound < 3 ? h[0].mins : h[0].maxs)[bound % 3] = bound < 3 ? -1.0f : 1.0f;
        assert_ptr_equal(bsp_model_point_hull(m, 0), &m->hulls[1]); /* hull 1's zero box */
        h[1].maxs[bound % 3] = 8.0f;
        assert_null(bsp_model_point_hull(m, 0));
    }
    memset(h, 0, 2 * sizeof *h);
    assert_ptr_equal(bsp_model_point_hull(m, 0), &m->hulls[0]);
    assert_null(bsp_model_point_hull(m, 1));
    const float zero[3] = {0, 0, 0}, nan3[3] = {0, NAN, 0};
    assert_ptr_equal(bsp_model_hull_for_box(m, 0, zero, zero), &m->hulls[0]);
    assert_null(bsp_model_hull_for_box(NULL, 0, zero, zero));
    assert_null(bsp_model_hull_for_box(m, 0, NULL, zero));
    assert_null(bsp_model_hull_for_box(m, 0, zero, NULL));
    assert_null(bsp_model_hull_for_box(m, -1, zero, zero));
    assert_null(bsp_model_hull_for_box(m, 1, zero, zero));
    assert_null(bsp_model_hull_for_box(m, 0, nan3, zero));
    assert_null(bsp_model_hull_for_box(m, 0, zero, nan3));
    bsp_model_free(m);
}

/* Saves and loads the operating system lets a test provoke: a link loop,
 * every temporary name taken, a path without a directory part, and a
 * regular file that holds more than its size says (/proc's files report
 * size 0). */
static void test_file_edge_cases(void **state)
{
    (void)state;
    char dir[] = "/tmp/bsphull_edge_XXXXXX";
    assert_non_null(mkdtemp(dir));
    char loop[256], path[256], tmp[300], cwd[4096], want[512];
    bsp_model *m = test_model();
    bsp_error err;
    /* a link to itself cannot be followed */
    snprintf(loop, sizeof loop, "%s/loop.bsph", dir);
    assert_int_equal(symlink(loop, loop), 0);
    assert_int_equal(bsp_model_save(m, loop, &err), BSP_ERR_IO);
    snprintf(want, sizeof want, "%s: cannot follow the link: Too many levels of symbolic links", loop);
    assert_string_equal(err.message, want);
    unlink(loop);
    /* every temporary name beside the target taken: refused, nothing written */
    snprintf(path, sizeof path, "%s/busy.bsph", dir);
    for (int k = 0; k < 64; k++) {
        snprintf(tmp, sizeof tmp, "%s.tmp.%ld.%d", path, (long)getpid(), k);
        int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL, 0600);
        assert_true(fd >= 0);
        close(fd);
    }
    assert_int_equal(bsp_model_save(m, path, &err), BSP_ERR_IO);
    snprintf(want, sizeof want, "%s: cannot create a temporary file: File exists", tmp);
    assert_string_equal(err.message, want);
    assert_int_equal(access(path, F_OK), -1);
    for (int k = 0; k < 64; k++) {
        snprintf(tmp, sizeof tmp, "%s.tmp.%ld.%d", path, (long)getpid(), k);
        unlink(tmp);
    }
    /* a bare file name: saved in the current directory, loads back */
    assert_non_null(getcwd(cwd, sizeof cwd));
    assert_int_equal(chdir(dir), 0);
    int saved = bsp_model_save(m, "bare.bsph", &err);
    bsp_model *back = saved == BSP_OK ? bsp_model_load("bare.bsph", &err) : NULL;
    unlink("bare.bsph");
    assert_int_equal(chdir(cwd), 0);
    assert_int_equal(saved, BSP_OK);
    assert_non_null(back);
    assert_int_equal(bsp_model_get_info(back).num_nodes, bsp_model_get_info(m).num_nodes);
    bsp_model_free(back);
    /* a regular file larger than fstat says */
    if (access("/proc/self/status", R_OK) == 0) {
        assert_null(bsp_model_load("/proc/self/status", &err));
        assert_int_equal(err.status, BSP_ERR_IO);
        assert_string_equal(err.message, "/proc/self/status: file changed while being read");
    }
    bsp_model_free(m);
    assert_int_equal(rmdir(dir), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_build_flattens_in_preorder),
        cmocka_unit_test(test_build_one_allocation_aligned),
        cmocka_unit_test(test_build_depth_values),
        cmocka_unit_test(test_build_negative_zero_dist_dedupes),
        cmocka_unit_test(test_build_errors),
        cmocka_unit_test(test_build_error_messages_exact),
        cmocka_unit_test(test_with_extras_checks),
        cmocka_unit_test(test_build_nomem),
        cmocka_unit_test(test_build_rejects_too_deep),
        cmocka_unit_test(test_hull_lookup),
        cmocka_unit_test(test_file_round_trip_bit_identical),
        cmocka_unit_test(test_save_failure_leaves_old_file),
        cmocka_unit_test(test_save_keeps_what_the_path_names),
        cmocka_unit_test(test_load_io_errors),
        cmocka_unit_test(test_file_edge_cases),
        cmocka_unit_test(test_truncation_at_every_byte),
        cmocka_unit_test(test_random_byte_flips_rejected),
        cmocka_unit_test(test_structural_errors),
        cmocka_unit_test(test_load_rejects_too_deep),
        cmocka_unit_test(test_noncontiguous_hull_rejected),
        cmocka_unit_test(test_header_errors),
        cmocka_unit_test(test_submodel_origin_and_count_in_file),
        cmocka_unit_test(test_entity_and_face_errors),
        cmocka_unit_test(test_sections_in_any_order),
        cmocka_unit_test(test_brush_sections),
        cmocka_unit_test(test_load_nomem),
        cmocka_unit_test(test_random_trees_round_trip),
        cmocka_unit_test(test_alloc_size_overflow),
        cmocka_unit_test(test_point_hull_and_empty_layouts),
    };
    return cmocka_run_group_tests_name("model", tests, NULL, NULL);
}
