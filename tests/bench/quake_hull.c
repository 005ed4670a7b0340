/* Quake's hull check, written from its description for the rival bench
 * (quake_hull.h).
 *
 * The engine (WinQuake / QuakeSpasm world.c and model.c) keeps every hull
 * of a level as clipnodes, { plane, children[2] } with a child < 0 being
 * contents: hulls 1 and 2 are the file's clipnode trees, and hull 0 is made
 * at load time from the point-hull nodes, each child that is a leaf
 * replaced by the leaf's contents (Mod_MakeHull0). One difference, for a
 * like-for-like comparison: the engine's hull 0 keeps CONTENTS_SKY, which
 * its traces pass through (only CONTENTS_SOLID stops SV_RecursiveHullCheck),
 * while bsphull's point hull blocks on sky; here sky leaves of hull 0 read
 * as solid, so both stop on the same solid. The box hulls have no sky
 * (qbsp makes it solid there).
 *
 * SV_RecursiveHullCheck walks the segment p1..p2 recursively: both ends on
 * one side of a node's plane go to that child; otherwise the crossing,
 * moved DIST_EPSILON (1/32 unit) back towards p1, splits the segment, the
 * near half is walked, and the point contents of the far child at that
 * midpoint decide: not solid, walk the far half from the midpoint; solid,
 * this plane is the impact, and the midpoint is backed off towards p1 in
 * steps of 0.1 of the split fraction while the whole hull says it is in
 * solid. A leaf that is not solid clears all_solid; a solid one sets
 * start_solid. */
#include "quake_hull.h"

#include "bsphull_compile.h"
#include "quake_bsp.h"
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define BSP_QH_DIST_EPSILON 0.03125f

typedef struct bsp_qh_hull {
    int32_t root;
    size_t num_nodes;
} bsp_qh_hull;

struct bsp_qh_level {
    bsp_quake_plane *planes;
    bsp_quake_clipnode *hull0;      /* nodes as clipnodes (Mod_MakeHull0) */
    bsp_quake_clipnode *clipnodes;  /* the file's, hulls 1.. */
    bsp_qh_hull hulls[BSP_QUAKE_MAX_HULLS];
    int num_hulls;
};

static const bsp_quake_clipnode *bsp_qh_nodes(const bsp_qh_level *q, int hull)
{
    return hull == 0 ? q->hull0 : q->clipnodes;
}

bsp_qh_level *bsp_qh_load(const char *path, char err[256])
{
    size_t len = 0;
    char *bytes = bsp_test_read_file(path, &len);
    if (!bytes) {
        snprintf(err, 256, "%.200s: cannot read", path);
        return NULL;
    }
    bsp_quake_bsp file;
    bsp_error e;
    int status = bsp_quake_bsp_read(bytes, len, &file, &e);
    free(bytes);
    if (status != BSP_OK) {
        snprintf(err, 256, "%.64s: %.180s", path, e.message);
        return NULL;
    }
    bsp_qh_level *q = calloc(1, sizeof *q);
    if (q) {
        q->planes = malloc((file.num_planes ? file.num_planes : 1) * sizeof *q->planes);
        q->hull0 = malloc((file.num_nodes ? file.num_nodes : 1) * sizeof *q->hull0);
        q->clipnodes = malloc((file.num_clipnodes ? file.num_clipnodes : 1) * sizeof *q->clipnodes);
    }
    if (!q || !q->planes || !q->hull0 || !q->clipnodes) {
        bsp_qh_free(q);
        bsp_quake_bsp_free(&file);
        snprintf(err, 256, "%.200s: out of memory", path);
        return NULL;
    }
    memcpy(q->planes, file.planes, file.num_planes * sizeof *q->planes);
    memcpy(q->clipnodes, file.clipnodes, file.num_clipnodes * sizeof *q->clipnodes);
    for (size_t i = 0; i < file.num_nodes; i++) {
        q->hull0[i].plane = file.nodes[i].plane;
        for (int s = 0; s < 2; s++) {
            int32_t c = file.nodes[i].child[s];
            if (c < 0) {
                c = file.leaf_contents[-(int64_t)c - 1];
                if (c == BSP_CONTENTS_SKY)
                    c = BSP_CONTENTS_SOLID;
            }
            q->hull0[i].child[s] = c;
        }
    }
    q->num_hulls = file.num_hulls;
    for (int h = 0; h < file.num_hulls; h++) {
        /* the leaf a point hull of one leaf is: its contents */
        int32_t root = file.models[0].headnode[h];
        if (h == 0 && root < 0)
            root = file.leaf_contents[-(int64_t)root - 1];
        q->hulls[h].root = root;
    }
    /* nodes of each hull: those reached from its head */
    size_t most = file.num_nodes > file.num_clipnodes ? file.num_nodes : file.num_clipnodes;
    int32_t *stack = malloc((most + 1) * sizeof *stack);
    for (int h = 0; stack && h < file.num_hulls; h++) {
        const bsp_quake_clipnode *nodes = bsp_qh_nodes(q, h);
        size_t sp = 0, count = 0;
        if (q->hulls[h].root >= 0)
            stack[sp++] = q->hulls[h].root;
        while (sp > 0 && count <= most) {
            int32_t n = stack[--sp];
            count++;
            for (int s = 0; s < 2; s++)
                if (nodes[n].child[s] >= 0 && sp < most)
                    stack[sp++] = nodes[n].child[s];
        }
        q->hulls[h].num_nodes = count;
    }
    free(stack);
    bsp_quake_bsp_free(&file);
    return q;
}

void bsp_qh_free(bsp_qh_level *q)
{
    if (!q)
        return;
    free(q->planes);
    free(q->hull0);
    free(q->clipnodes);
    free(q);
}

int bsp_qh_num_hulls(const bsp_qh_level *q) { return q->num_hulls; }

size_t bsp_qh_hull_nodes(const bsp_qh_level *q, int hull) { return q->hulls[hull].num_nodes; }

static inline float bsp_qh_dist(const bsp_quake_plane *p, const float x[3])
{
    if (p->type < 3)
        return x[p->type] - p->dist;
    return p->normal[0] * x[0] + p->normal[1] * x[1] + p->normal[2] * x[2] - p->dist;
}

/* SV_HullPointContents from node num. */
static int bsp_qh_point(const bsp_qh_level *q, const bsp_quake_clipnode *nodes, int32_t num, const float p[3])
{
    while (num >= 0) {
        const bsp_quake_clipnode *n = &nodes[num];
        num = n->child[bsp_qh_dist(&q->planes[n->plane], p) < 0];
    }
    return num;
}

int bsp_qh_contents(const bsp_qh_level *q, int hull, const float p[3])
{
    return bsp_qh_point(q, bsp_qh_nodes(q, hull), q->hulls[hull].root, p);
}

typedef struct bsp_qh_walk {
    const bsp_qh_level *q;
    const bsp_quake_clipnode *nodes;
    int32_t root;
    bsp_qh_trace *tr;
} bsp_qh_walk;

/* Returns 0 once the impact is found (the callers unwind), 1 to go on. */
static int bsp_qh_recursive(const bsp_qh_walk *k, int32_t num, float p1f, float p2f, const float p1[3],
                            const float p2[3])
{
    bsp_qh_trace *tr = k->tr;
    if (num < 0) {
        if (num != BSP_CONTENTS_SOLID)
            tr->all_solid = 0;
        else
            tr->start_solid = 1;
        return 1;
    }
    const bsp_quake_clipnode *node = &k->nodes[num];
    const bsp_quake_plane *plane = &k->q->planes[node->plane];
    float t1 = bsp_qh_dist(plane, p1), t2 = bsp_qh_dist(plane, p2);
    if (t1 >= 0 && t2 >= 0)
        return bsp_qh_recursive(k, node->child[0], p1f, p2f, p1, p2);
    if (t1 < 0 && t2 < 0)
        return bsp_qh_recursive(k, node->child[1], p1f, p2f, p1, p2);
    /* the crossing, DIST_EPSILON back on p1's side */
    float frac = t1 < 0 ? (t1 + BSP_QH_DIST_EPSILON) / (t1 - t2) : (t1 - BSP_QH_DIST_EPSILON) / (t1 - t2);
    if (frac < 0)
        frac = 0;
    if (frac > 1)
        frac = 1;
    float midf = p1f + (p2f - p1f) * frac, mid[3];
    for (int i = 0; i < 3; i++)
        mid[i] = p1[i] + frac * (p2[i] - p1[i]);
    int side = t1 < 0;
    if (!bsp_qh_recursive(k, node->child[side], p1f, midf, p1, mid))
        return 0;
    if (bsp_qh_point(k->q, k->nodes, node->child[side ^ 1], mid) != BSP_CONTENTS_SOLID)
        return bsp_qh_recursive(k, node->child[side ^ 1], midf, p2f, mid, p2);
    if (tr->all_solid)
        return 0; /* never got out of the solid */
    /* the impact: back off while the midpoint is in solid */
    while (bsp_qh_point(k->q, k->nodes, k->root, mid) == BSP_CONTENTS_SOLID) {
        frac -= 0.1f;
        if (frac < 0) {
            tr->fraction = midf;
            memcpy(tr->end, mid, sizeof tr->end);
            return 0;
        }
        midf = p1f + (p2f - p1f) * frac;
        for (int i = 0; i < 3; i++)
            mid[i] = p1[i] + frac * (p2[i] - p1[i]);
    }
    tr->fraction = midf;
    memcpy(tr->end, mid, sizeof tr->end);
    return 0;
}

bsp_qh_trace bsp_qh_trace_line(const bsp_qh_level *q, int hull, const float a[3], const float b[3])
{
    /* as SV_ClipMoveToEntity sets it up */
    bsp_qh_trace tr = {1.0f, {b[0], b[1], b[2]}, 0, 1};
    bsp_qh_walk k = {q, bsp_qh_nodes(q, hull), q->hulls[hull].root, &tr};
    bsp_qh_recursive(&k, k.root, 0.0f, 1.0f, a, b);
    return tr;
}
