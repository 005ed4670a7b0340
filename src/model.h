/* The run-time model (flat arrays in one allocation) and the input from
 * which the compiler builds it. Owned by model.c; read by query.c,
 * trace.c, move.c, world.c and draworder.c. */
#ifndef BSP_MODEL_H
#define BSP_MODEL_H

#include "bsphull.h"

#include <stddef.h>
#include <stdint.h>

/* plane_types[] values: the axis of an axial plane (normal is +axis), or
 * BSP_PLANE_ANY. Axial planes always have their normal along +x/+y/+z;
 * the compiler flips a plane and swaps the children to make it so. */
#define BSP_PLANE_X 0
#define BSP_PLANE_Y 1
#define BSP_PLANE_Z 2
#define BSP_PLANE_ANY 3

typedef struct bsp_submodel {
    float mins[3], maxs[3]; /* bounds of the submodel's point-hull brushes */
} bsp_submodel;

struct bsp_model {
    uint32_t num_planes;
    uint32_t num_nodes;
    uint32_t num_submodels;
    uint32_t num_hulls;          /* per submodel */
    int32_t dropped_brushes;
    const bsp_plane *planes;     /* [num_planes] */
    const uint8_t *plane_types;  /* [num_planes] BSP_PLANE_* */
    const bsp_node *nodes;       /* [num_nodes], preorder per hull */
    const bsp_hull *hulls;       /* [num_submodels * num_hulls], index sub*num_hulls+h */
    const bsp_submodel *submodels; /* [num_submodels] */
    size_t bytes;                /* size of this single allocation */
};

/* True when h points into m's hull table. */
int bsp_model_owns_hull(const bsp_model *m, const bsp_hull *h);

/* ---- build input (compile side, doubles) --------------------------------- */

typedef struct bsp_dplane {
    double normal[3];
    double dist; /* front: dot(normal, p) - dist >= 0 */
} bsp_dplane;

/* A compile-time tree node; the tree may be in any order and share no
 * nodes with other trees. */
typedef struct bsp_cnode {
    int32_t plane;    /* index into the build input's planes */
    int32_t child[2]; /* >= 0 index into the same tree's nodes, < 0 contents */
} bsp_cnode;

typedef struct bsp_build_hull {
    const bsp_cnode *nodes;
    size_t num_nodes;
    int32_t root;           /* >= 0 node, < 0 contents */
    float mins[3], maxs[3]; /* the box */
} bsp_build_hull;

typedef struct bsp_build_input {
    const bsp_dplane *planes;
    size_t num_planes;
    int num_submodels;
    int num_hulls;                  /* per submodel */
    const bsp_build_hull *hulls;    /* [sub * num_hulls + h] */
    const bsp_submodel *submodels;  /* [num_submodels] */
    int dropped_brushes;
} bsp_build_input;

/* Flattens the trees into one model: preorder nodes (child > parent),
 * planes deduplicated in float with axial planes made positive, depth of
 * every hull computed. */
bsp_model *bsp_model_build(const bsp_build_input *in, bsp_error *err);

#endif
