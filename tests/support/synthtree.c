#include "synthtree.h"

#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The model and the arrays behind its const pointers. */
typedef struct bsp_synth {
    bsp_model model; /* first: the model pointer is the block pointer */
    bsp_plane *planes;
    uint8_t *types;
    bsp_node *nodes;
    bsp_hull *hulls;
    bsp_submodel *subs;
} bsp_synth;

typedef struct bsp_synth_build {
    bsp_plane *planes;
    uint8_t *types;
    size_t num_planes, cap_planes;
    bsp_node *nodes; /* final, preorder per hull */
    size_t num_nodes, cap_nodes;
    int failed;
} bsp_synth_build;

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

static int32_t bsp_synth_plane(bsp_synth_build *b, const float n[3], float dist, uint8_t type)
{
    if (b->num_planes == b->cap_planes) {
        size_t cap = b->cap_planes ? b->cap_planes * 2 : 64;
        bsp_plane *p = realloc(b->planes, cap * sizeof *p);
        uint8_t *t = p ? realloc(b->types, cap) : NULL;
        if (p)
            b->planes = p;
        if (!p || !t) {
            b->failed = 1;
            return 0;
        }
        b->types = t;
        b->cap_planes = cap;
    }
    bsp_plane *p = &b->planes[b->num_planes];
    memcpy(p->normal, n, sizeof p->normal);
    p->dist = dist;
    b->types[b->num_planes] = type;
    return (int32_t)b->num_planes++;
}

static int32_t bsp_synth_axial(bsp_synth_build *b, int axis, float dist)
{
    float n[3] = {0, 0, 0};
    n[axis] = 1.0f;
    return bsp_synth_plane(b, n, dist, (uint8_t)axis);
}

/* A tree under construction, in any order: child >= 0 index here, < 0
 * contents. */
typedef struct bsp_synth_tree {
    bsp_node *nodes;
    size_t num, cap;
} bsp_synth_tree;

static int32_t bsp_synth_tnode(bsp_synth_build *b, bsp_synth_tree *t, int32_t plane, int32_t front,
                               int32_t back)
{
    if (t->num == t->cap) {
        size_t cap = t->cap ? t->cap * 2 : 64;
        bsp_node *n = realloc(t->nodes, cap * sizeof *n);
        if (!n) {
            b->failed = 1;
            return BSP_CONTENTS_SOLID;
        }
        t->nodes = n;
        t->cap = cap;
    }
    bsp_node *n = &t->nodes[t->num];
    n->plane = plane;
    n->child[0] = front;
    n->child[1] = back;
    return (int32_t)t->num++;
}

/* Appends tree t (root r) to the model's nodes in preorder, front first;
 * returns the new root and fills *depth. */
static int32_t bsp_synth_flatten(bsp_synth_build *b, const bsp_synth_tree *t, int32_t r,
                                 uint32_t *depth)
{
    *depth = 0;
    if (r < 0)
        return r;
    if (b->num_nodes + t->num > b->cap_nodes) {
        size_t cap = b->cap_nodes ? b->cap_nodes : 64;
        while (cap < b->num_nodes + t->num)
            cap *= 2;
        bsp_node *n = realloc(b->nodes, cap * sizeof *n);
        if (!n) {
            b->failed = 1;
            return BSP_CONTENTS_SOLID;
        }
        b->nodes = n;
        b->cap_nodes = cap;
    }
    int32_t *stack = malloc((t->num + 1) * sizeof *stack);
    uint32_t *level = malloc((t->num + 1) * sizeof *level);
    int32_t *fixup = malloc((t->num + 1) * sizeof *fixup); /* final index of parent slot */
    if (!stack || !level || !fixup) {
        free(stack);
        free(level);
        free(fixup);
        b->failed = 1;
        return BSP_CONTENTS_SOLID;
    }
    size_t sp = 0;
    int32_t root = (int32_t)b->num_nodes;
    stack[sp] = r;
    level[sp] = 1;
    fixup[sp++] = -1;
    while (sp > 0) {
        sp--;
        int32_t tn = stack[sp];
        uint32_t lv = level[sp];
        int32_t slot = fixup[sp];
        int32_t idx = (int32_t)b->num_nodes++;
        if (slot >= 0)
            b->nodes[slot >> 1].child[slot & 1] = idx;
        if (lv > *depth)
            *depth = lv;
        bsp_node *n = &b->nodes[idx];
        *n = t->nodes[tn];
        for (int side = 1; side >= 0; side--) {
            if (n->child[side] >= 0) {
                stack[sp] = n->child[side];
                level[sp] = lv + 1;
                fixup[sp++] = idx * 2 + side;
            }
        }
    }
    free(stack);
    free(level);
    free(fixup);
    return root;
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
    float e = (float)o->extent;
    /* walls: for each axis "x >= e" (front solid) then "x >= -e" (back solid) */
    int32_t walls[6];
    for (int i = 0; i < 6; i++)
        walls[i] = bsp_synth_tnode(b, t, bsp_synth_axial(b, i / 2, i % 2 == 0 ? e : -e), 0, 0);
    for (int i = 0; i < 6; i++) {
        bsp_node *n = &t->nodes[walls[i]];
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
        if (bsp_test_rng_uniform(rng, 0.0, 1.0) < o->oblique_fraction) {
            double n[3], len;
            do {
                for (int k = 0; k < 3; k++)
                    n[k] = bsp_test_rng_uniform(rng, -1.0, 1.0);
                len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            } while (len < 0.2 || len > 1.0);
            float nf[3] = {(float)(n[0] / len), (float)(n[1] / len), (float)(n[2] / len)};
            float dist = (float)(nf[0] * p[0] + nf[1] * p[1] + nf[2] * p[2]);
            plane = bsp_synth_plane(b, nf, dist, BSP_PLANE_ANY);
        } else {
            axis = bsp_test_rng_int(rng, 0, 2);
            plane = bsp_synth_axial(b, axis, (float)p[axis]);
        }
        int32_t node = bsp_synth_tnode(b, t, plane, BSP_CONTENTS_EMPTY, BSP_CONTENTS_EMPTY);
        t->nodes[it.parent].child[it.side] = node;
        for (int side = 0; side < 2; side++) {
            bsp_synth_item c = it;
            c.parent = node;
            c.side = side;
            if (axis >= 0) {
                double d = (double)b->planes[plane].dist;
                if (side == 0)
                    c.lo[axis] = d;
                else
                    c.hi[axis] = d;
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
static int32_t bsp_synth_cube(bsp_synth_build *b, bsp_synth_tree *t, float s)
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
    bsp_synth *s = calloc(1, sizeof *s);
    bsp_hull *hulls = calloc(nsub * nh, sizeof *hulls);
    bsp_submodel *subs = calloc(nsub, sizeof *subs);
    if (!s || !hulls || !subs)
        b.failed = 1;

    bsp_synth_tree room = {0};
    int32_t room_root = b.failed ? 0 : bsp_synth_room(&b, &room, &rng, &o);
    for (size_t h = 0; h < nh && !b.failed; h++) {
        hulls[h].root = bsp_synth_flatten(&b, &room, room_root, &hulls[h].depth);
        for (int k = 0; k < 3; k++) {
            hulls[h].mins[k] = -16.0f * (float)h;
            hulls[h].maxs[k] = 16.0f * (float)h;
        }
    }
    for (int k = 0; k < 3 && subs; k++) {
        subs[0].mins[k] = (float)-o.extent;
        subs[0].maxs[k] = (float)o.extent;
    }
    free(room.nodes);
    for (size_t d = 1; d < nsub && !b.failed; d++) {
        for (int k = 0; k < 3; k++) {
            subs[d].mins[k] = (float)-o.door_size;
            subs[d].maxs[k] = (float)o.door_size;
        }
        for (size_t h = 0; h < nh && !b.failed; h++) {
            bsp_synth_tree cube = {0};
            int32_t r = bsp_synth_cube(&b, &cube, (float)(o.door_size + 16.0 * (double)h));
            bsp_hull *hu = &hulls[d * nh + h];
            hu->root = bsp_synth_flatten(&b, &cube, r, &hu->depth);
            for (int k = 0; k < 3; k++) {
                hu->mins[k] = -16.0f * (float)h;
                hu->maxs[k] = 16.0f * (float)h;
            }
            free(cube.nodes);
        }
    }
    if (b.failed) {
        free(b.planes);
        free(b.types);
        free(b.nodes);
        free(hulls);
        free(subs);
        free(s);
        return NULL;
    }
    s->planes = b.planes;
    s->types = b.types;
    s->nodes = b.nodes;
    s->hulls = hulls;
    s->subs = subs;
    s->model.num_planes = (uint32_t)b.num_planes;
    s->model.num_nodes = (uint32_t)b.num_nodes;
    s->model.num_submodels = (uint32_t)nsub;
    s->model.num_hulls = (uint32_t)nh;
    s->model.planes = b.planes;
    s->model.plane_types = b.types;
    s->model.nodes = b.nodes;
    s->model.hulls = hulls;
    s->model.submodels = subs;
    s->model.bytes = sizeof *s;
    return &s->model;
}

void bsp_synth_free(bsp_model *m)
{
    if (!m)
        return;
    bsp_synth *s = (bsp_synth *)m;
    free(s->planes);
    free(s->types);
    free(s->nodes);
    free(s->hulls);
    free(s->subs);
    free(s);
}
