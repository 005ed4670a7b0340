/* The dynamic world's internals, shared by world.c (insertion, pairs,
 * region queries, traces) and draworder.c (back-to-front walk). */
#ifndef BSP_WORLD_H
#define BSP_WORLD_H

#include "bsphull.h"
#include "model.h"

#include <stddef.h>
#include <stdint.h>

/* Deepest hull a world accepts: every walk keeps its explicit stack on the
 * caller's stack (FAQ 1.23), BSP_WORLD_MAX_DEPTH + 1 entries. */
#define BSP_WORLD_MAX_DEPTH 1024

/* Slack added to every sphere when it is pushed down the tree. The
 * plane distances are float; the slack makes "this sphere reaches that
 * side" hold whenever the exact sphere does, for coordinates within
 * +-65536, so that an overlap decided by bsp_world_spheres_overlap always
 * has a leaf that both spheres reached. */
#define BSP_WORLD_MARGIN (1.0f / 32.0f)

/* One object of the frame. */
typedef struct bsp_wobject {
    float center[3];
    float radius;
    uint32_t id;
    int32_t home;       /* home leaf id */
    int32_t contents;   /* contents of the home leaf */
    uint32_t flags;     /* BSP_WORLD_OBJECT_* */
    uint32_t first_ref; /* its references are refs[first_ref .. first_ref + num_refs) */
    uint32_t num_refs;
} bsp_wobject;

/* An object referenced in a leaf: the dynamic node of FAQ 1.15, linked
 * into its leaf's list in insertion order. */
typedef struct bsp_wref {
    int32_t object; /* index into objects */
    int32_t leaf;   /* leaf id */
    int32_t next;   /* next reference in the same leaf, -1 last */
} bsp_wref;

/* A leaf's list; valid only when stamp equals the world's frame, which is
 * what makes begin_frame O(1). */
typedef struct bsp_wleaf {
    uint32_t stamp;
    int32_t head, tail; /* indices into refs */
    uint32_t count;
} bsp_wleaf;

typedef struct bsp_wplacement {
    uint32_t stamp; /* placed this frame when equal to the world's frame */
    float origin[3];
} bsp_wplacement;

struct bsp_world {
    const bsp_model *model;
    const bsp_hull *hull;
    int hull_index;      /* index of hull within each submodel */
    int32_t root;        /* hull->root */
    int32_t node_lo;     /* reachable nodes lie in [node_lo, node_hi] */
    int32_t node_hi;
    uint32_t depth;      /* longest root-to-leaf path, in nodes */
    size_t num_leaves;   /* leaves of the hull */
    int32_t *parent;     /* [node_hi - node_lo + 1]: parent * 2 + side, -1 root */
    bsp_wleaf *leaves;   /* [num_slots], see bsp_world_slot */
    size_t num_slots;
    int32_t *touched;    /* leaves first reached this frame, in that order */
    size_t num_touched;
    uint32_t frame;

    bsp_wobject *objects;
    size_t num_objects, cap_objects;
    bsp_wref *refs;
    size_t num_refs, cap_refs;

    bsp_wplacement *placements; /* [model->num_submodels] */
    int32_t *placed;            /* submodels placed this frame, ascending */
    size_t num_placed;

    size_t bytes; /* held through bsp_mem_* */
};

/* Index of a leaf id in w->leaves. */
static inline size_t bsp_world_slot(const bsp_world *w, int32_t leaf)
{
    return leaf < 0 ? 0 : (size_t)(leaf - 2 * w->node_lo);
}

/* The leaf's list when it holds references this frame, else NULL. */
static inline const bsp_wleaf *bsp_world_leaf(const bsp_world *w, int32_t leaf)
{
    const bsp_wleaf *l = &w->leaves[bsp_world_slot(w, leaf)];
    return l->stamp == w->frame ? l : NULL;
}

/* Signed distance of p from plane index `plane` (front >= 0), with the
 * axial fast path; the one expression every walk of the world uses. */
static inline float bsp_world_plane_dist(const bsp_model *m, int32_t plane, const float p[3])
{
    const bsp_plane *pl = &m->planes[plane];
    uint8_t t = m->plane_types[plane];
    if (t < 3)
        return p[t] - pl->dist;
    return pl->normal[0] * p[0] + pl->normal[1] * p[1] + pl->normal[2] * p[2] - pl->dist;
}

/* The overlap test of two objects (touching counts). */
static inline int bsp_world_spheres_overlap(const float a[3], float ra, const float b[3], float rb)
{
    float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    float r = ra + rb;
    return dx * dx + dy * dy + dz * dz <= r * r;
}

/* Squared distance in double: from float inputs the differences and
 * squares are exact, so distinct points get distinct distances from an
 * eye far more often than in float (draw order). */
static inline double bsp_world_dist2(const float a[3], const float b[3])
{
    double dx = (double)a[0] - b[0], dy = (double)a[1] - b[1], dz = (double)a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
}

/* Hit of a sphere of radius r swept from s along d (s + t d, t in [0, 1])
 * against the sphere (c, rc): returns 1 and sets *t (0 when they overlap
 * at s), else 0. *inside is set when they overlap at s, *inside_end when
 * they overlap at s + d. */
int bsp_world_sweep_sphere(const float s[3], const float d[3], float r, const float c[3], float rc,
                           double *t, int *inside, int *inside_end);

#endif
