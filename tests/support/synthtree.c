#include "synthtree.h"

#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct bsp_synth_build {
    bsp_dplane *planes;
    size_t num_planes, cap_planes;
    int failed;
} bsp_synth_build;

/* A tree under construction, in any order: child >= 0 index here, < 0
 * contents. */
typedef struct bsp_synth_tree {
    bsp_cnode *nodes;
    size_t num, cap;
} bsp_synth_tree;

bsp_synth_options bsp_synth_defaults(void)
{
    bsp_synth_options o;
    o.num_splits = 200;
    o.extent = 1024.0;
    o.oblique_fraction = 0.25;
    o.solid_fraction = 0.3;
    o.water_fraction = 0.0;
    o.num_doors = 0;
    o.door_size = 32.0;
    o.num_hulls = 1;
    return o;
}

static int32_t bsp_synth_plane(bsp_synth_build *b, const double n[3], double dist)
{
    if (b->num_planes == b->cap_planes) {
        size_t cap = b->cap_planes ? b->cap_planes * 2 : 64;
        bsp_dplane *p = realloc(b->planes, cap * sizeof *p);
        if (!p) {
            b->failed = 1;
            return 0;
        }
        b->planes = p;
        b->cap_planes = cap;
    }
    bsp_dplane *p = &b->planes[b->num_planes];
    memcpy(p->normal, n, sizeof p->normal);
    p->dist = dist;
    return (int32_t)b->num_planes++;
}

static int32_t bsp_synth_axial(bsp_synth_build *b, int axis, double dist)
{
    double n[3] = {0, 0, 0};
    n[axis] = 1.0;
    return bsp_synth_plane(b, n, dist);
}

static int32_t bsp_synth_tnode(bsp_synth_build *b, bsp_synth_tree *t, int32_t plane, int32_t front,
                               int32_t back)
{
    if (t->num == t->cap) {
        size_t cap = t->cap ? t->cap * 2 : 64;
        bsp_cnode *n = realloc(t->nodes, cap * sizeof *n);
        if (!n) {
            b->failed = 1;
            return BSP_CONTENTS_SOLID;
        }
        t->nodes = n;
        t->cap = cap;
    }
    bsp_cnode *n = &t->nodes[t->num];
    n->plane = plane;
    n->child[0] = front;
    n->child[1] = back;
    return (int32_t)t->num++;
}

typedef struct bsp_synth_item {
    int32_t parent; /* tree node */
    int side;
    double lo[3], hi[3];
} bsp_synth_item;

static int32_t bsp_synth_leaf_contents(bsp_test_rng *rng, const bsp_synth_options *o)
{
    double u = bsp_test_rng_uniform(rng, 0.0, 1.0);
    if (u < o->solid_fraction)
        return BSP_CONTENTS_SOLID;
    if (u < o->solid_fraction + o->water_fraction)
        return BSP_CONTENTS_WATER;
    return BSP_CONTENTS_EMPTY;
}

/* The room: walls then the interior cut breadth first. */
static int32_t bsp_synth_room(bsp_synth_build *b, bsp_synth_tree *t, bsp_test_rng *rng,
                              const bsp_synth_options *o)
{
    double e = o->extent;
    /* walls: for each axis "x >= e" (front solid) then "x >= -e" (back solid) */
    int32_t walls[6];
    for (int i = 0; i < 6; i++)
        walls[i] = bsp_synth_tnode(b, t, bsp_synth_axial(b, i / 2, i % 2 == 0 ? e : -e), 0, 0);
    if (b->failed)
        return 0;
    for (int i = 0; i < 6; i++) {
        bsp_cnode *n = &t->nodes[walls[i]];
        if (i % 2 == 0) {
            n->child[0] = BSP_CONTENTS_SOLID;
            n->child[1] = walls[i + 1];
        } else {
            n->child[0] = i + 1 < 6 ? walls[i + 1] : BSP_CONTENTS_EMPTY;
            n->child[1] = BSP_CONTENTS_SOLID;
        }
    }
    size_t cap = (size_t)o->num_splits * 2 + 2, head = 0, tail = 0;
    bsp_synth_item *q = malloc(cap * sizeof *q);
    if (!q) {
        b->failed = 1;
        return walls[0];
    }
    q[tail].parent = walls[5];
    q[tail].side = 0;
    for (int k = 0; k < 3; k++) {
        q[tail].lo[k] = -o->extent;
        q[tail].hi[k] = o->extent;
    }
    tail++;
    for (int s = 0; s < o->num_splits && head < tail && !b->failed; s++) {
        bsp_synth_item it = q[head++];
        double p[3];
        for (int k = 0; k < 3; k++)
            p[k] = it.lo[k] + (it.hi[k] - it.lo[k]) * bsp_test_rng_uniform(rng, 0.2, 0.8);
        int32_t plane;
        int axis = -1;
        double dist;
        if (bsp_test_rng_uniform(rng, 0.0, 1.0) < o->oblique_fraction) {
            double n[3], len;
            do {
                for (int k = 0; k < 3; k++)
                    n[k] = bsp_test_rng_uniform(rng, -1.0, 1.0);
                len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            } while (len < 0.2 || len > 1.0);
            for (int k = 0; k < 3; k++)
                n[k] /= len;
            dist = n[0] * p[0] + n[1] * p[1] + n[2] * p[2];
            plane = bsp_synth_plane(b, n, dist);
        } else {
            axis = bsp_test_rng_int(rng, 0, 2);
            /* on a 1/8 grid, so the float plane is the double one */
            dist = floor(p[axis] * 8.0) / 8.0;
            plane = bsp_synth_axial(b, axis, dist);
        }
        int32_t node = bsp_synth_tnode(b, t, plane, BSP_CONTENTS_EMPTY, BSP_CONTENTS_EMPTY);
        if (b->failed)
            break;
        t->nodes[it.parent].child[it.side] = node;
        for (int side = 0; side < 2; side++) {
            bsp_synth_item c = it;
            c.parent = node;
            c.side = side;
            if (axis >= 0) {
                if (side == 0)
                    c.lo[axis] = dist;
                else
                    c.hi[axis] = dist;
            }
            q[tail++] = c;
        }
    }
    for (size_t i = head; i < tail && !b->failed; i++)
        t->nodes[q[i].parent].child[q[i].side] = bsp_synth_leaf_contents(rng, o);
    free(q);
    return walls[0];
}

/* A solid axial cube of half-size s around the origin. */
static int32_t bsp_synth_cube(bsp_synth_build *b, bsp_synth_tree *t, double s)
{
    int32_t prev = BSP_CONTENTS_SOLID, root = BSP_CONTENTS_SOLID;
    for (int i = 5; i >= 0; i--) {
        /* built inside out: i even "x >= s" (front empty), odd "x >= -s" (back empty) */
        int32_t plane = bsp_synth_axial(b, i / 2, i % 2 == 0 ? s : -s);
        root = i % 2 == 0 ? bsp_synth_tnode(b, t, plane, BSP_CONTENTS_EMPTY, prev)
                          : bsp_synth_tnode(b, t, plane, prev, BSP_CONTENTS_EMPTY);
        prev = root;
    }
    return root;
}

bsp_model *bsp_synth_model(uint64_t seed, const bsp_synth_options *opt)
{
    bsp_synth_options o = opt ? *opt : bsp_synth_defaults();
    if (o.num_splits < 0)
        o.num_splits = 0;
    if (o.num_doors < 0)
        o.num_doors = 0;
    if (o.num_hulls < 1)
        o.num_hulls = 1;
    if (o.num_hulls > BSP_MAX_HULLS)
        o.num_hulls = BSP_MAX_HULLS;
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed);
    bsp_synth_build b;
    memset(&b, 0, sizeof b);
    size_t nsub = (size_t)o.num_doors + 1, nh = (size_t)o.num_hulls;
    bsp_build_hull *hulls = calloc(nsub * nh, sizeof *hulls);
    bsp_submodel *subs = calloc(nsub, sizeof *subs);
    bsp_synth_tree *trees = calloc(1 + nsub * nh, sizeof *trees);
    if (!hulls || !subs || !trees)
        b.failed = 1;

    int32_t room_root = b.failed ? 0 : bsp_synth_room(&b, &trees[0], &rng, &o);
    for (size_t h = 0; h < nh && !b.failed; h++) {
        hulls[h].nodes = trees[0].nodes;
        hulls[h].num_nodes = trees[0].num;
        hulls[h].root = room_root;
        for (int k = 0; k < 3; k++) {
            hulls[h].mins[k] = -16.0f * (float)h;
            hulls[h].maxs[k] = 16.0f * (float)h;
        }
    }
    for (int k = 0; k < 3 && subs; k++) {
        subs[0].mins[k] = (float)-o.extent;
        subs[0].maxs[k] = (float)o.extent;
    }
    for (size_t d = 1; d < nsub && !b.failed; d++) {
        for (int k = 0; k < 3; k++) {
            subs[d].mins[k] = (float)-o.door_size;
            subs[d].maxs[k] = (float)o.door_size;
        }
        for (size_t h = 0; h < nh && !b.failed; h++) {
            bsp_synth_tree *t = &trees[1 + (d - 1) * nh + h];
            bsp_build_hull *hu = &hulls[d * nh + h];
            hu->root = bsp_synth_cube(&b, t, o.door_size + 16.0 * (double)h);
            hu->nodes = t->nodes;
            hu->num_nodes = t->num;
            for (int k = 0; k < 3; k++) {
                hu->mins[k] = -16.0f * (float)h;
                hu->maxs[k] = 16.0f * (float)h;
            }
        }
    }
    bsp_model *m = NULL;
    if (!b.failed) {
        bsp_build_input in;
        memset(&in, 0, sizeof in);
        in.planes = b.planes;
        in.num_planes = b.num_planes;
        in.num_submodels = (int)nsub;
        in.num_hulls = (int)nh;
        in.hulls = hulls;
        in.submodels = subs;
        bsp_error err;
        m = bsp_model_build(&in, &err);
    }
    for (size_t i = 0; trees && i < 1 + nsub * nh; i++)
        free(trees[i].nodes);
    free(trees);
    free(b.planes);
    free(hulls);
    free(subs);
    return m;
}

bsp_model *bsp_synth_tree_model(const bsp_dplane *planes, size_t num_planes, const bsp_cnode *nodes,
                                size_t num_nodes, int32_t root, bsp_error *err)
{
    bsp_build_hull hull;
    memset(&hull, 0, sizeof hull);
    hull.nodes = nodes;
    hull.num_nodes = num_nodes;
    hull.root = root;
    bsp_submodel sub;
    memset(&sub, 0, sizeof sub);
    bsp_build_input in;
    memset(&in, 0, sizeof in);
    in.planes = planes;
    in.num_planes = num_planes;
    in.num_submodels = 1;
    in.num_hulls = 1;
    in.hulls = &hull;
    in.submodels = &sub;
    return bsp_model_build(&in, err);
}

void bsp_synth_random_normal(bsp_test_rng *rng, int axial, double n[3])
{
    n[0] = n[1] = n[2] = 0;
    if (axial) {
        n[bsp_test_rng_int(rng, 0, 2)] = bsp_test_rng_int(rng, 0, 1) ? 1 : -1;
        return;
    }
    for (int c = 0; c < 3; c++)
        n[c] = bsp_test_rng_uniform(rng, -1, 1);
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int c = 0; c < 3; c++)
        n[c] /= len;
}

bsp_model *bsp_synth_one_plane(void)
{
    static const bsp_dplane planes[1] = {{{1, 0, 0}, 0}};
    static const bsp_cnode nodes[1] = {{0, {BSP_CONTENTS_EMPTY, BSP_CONTENTS_SOLID}}};
    return bsp_synth_tree_model(planes, 1, nodes, 1, 0, NULL);
}

bsp_model *bsp_synth_one_leaf(int32_t contents)
{
    return bsp_synth_tree_model(NULL, 0, NULL, 0, contents, NULL);
}
