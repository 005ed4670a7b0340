/* The run-time model (flat arrays in one allocation) and the input from
 * which the compiler builds it. Owned by model.c; read by query.c,
 * trace.c, move.c, world.c and draworder.c. */
#ifndef BSP_MODEL_H
#define BSP_MODEL_H

#include "bsphull.h"
#include "grid.h"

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

/* A node with its plane inlined, derived from nodes[] and planes[] when a
 * model is built or loaded (never stored in the file): the point walk then
 * makes one dependent load per level instead of two. 32 bytes, 64-byte
 * aligned array, so a node never straddles a cache line. For an axial
 * plane the normal is exactly +axis, so the full dot product equals the
 * axial test bit for bit. */
typedef struct bsp_qnode {
    float normal[3];
    float dist;
    int32_t child[2]; /* as nodes[i].child */
    int32_t plane;    /* nodes[i].plane */
    uint32_t type;    /* plane_types[plane] */
} bsp_qnode;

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
    const bsp_qnode *qnodes;     /* [num_nodes], same order as nodes; NULL only in a
                                    model assembled by hand (contents then walks nodes[]) */
    size_t bytes;                /* size of this single allocation */
    const bsp_grid *grids;       /* [num_hulls]: entry grids of submodel 0's hulls (grid.h),
                                    derived like qnodes; NULL in a model assembled by hand */
};

/* True when h points into m's hull table. Inline: the query side checks
 * it on every call. */
static inline int bsp_model_owns_hull(const bsp_model *m, const bsp_hull *h)
{
    if (!m || !h)
        return 0;
    uintptr_t a = (uintptr_t)m->hulls, p = (uintptr_t)h;
    size_t slots = (size_t)m->num_submodels * m->num_hulls;
    return p >= a && p - a < slots * sizeof *h && (p - a) % sizeof *h == 0;
}

/* The entry grid of hull h, or NULL (h not a world hull, or no grids). */
static inline const bsp_grid *bsp_model_grid(const bsp_model *m, const bsp_hull *h)
{
    size_t k = (size_t)(h - m->hulls);
    return m->grids && k < m->num_hulls ? &m->grids[k] : NULL;
}

/* Strength order of contents: solid > lava > slime > water > sky > empty.
 * The compiler gives a leaf its strongest brush's contents; the world gives
 * a point the strongest over the static hull and the placed submodels. */
static inline int bsp_contents_strength(int contents)
{
    switch (contents) {
    case BSP_CONTENTS_SOLID: return 5;
    case BSP_CONTENTS_LAVA: return 4;
    case BSP_CONTENTS_SLIME: return 3;
    case BSP_CONTENTS_WATER: return 2;
    case BSP_CONTENTS_SKY: return 1;
    default: return 0;
    }
}

/* A plane's normal is unit when | |n| - 1 | < this (build and load). */
#define BSP_UNIT_TOLERANCE 1e-4
/* bsp_model_hull_for_box matches a hull's box within this per coordinate. */
#define BSP_HULL_BOX_TOLERANCE 1e-3f

/* Invariants of every model (built or loaded; load rejects files that
 * break them, naming the check):
 * - planes: finite, | |normal| - 1 | < BSP_UNIT_TOLERANCE; plane_types[i]
 *   is BSP_PLANE_X/Y/Z exactly when the normal is exactly +x/+y/+z, else
 *   BSP_PLANE_ANY; no normal is exactly -x/-y/-z.
 * - nodes: plane in range; a child >= 0 is in range and greater than its
 *   parent; a child < 0 is one of the six contents.
 * - hulls: box finite with mins <= maxs; root < 0 is a contents value (and
 *   depth 0), root >= 0 a node no other hull has as root. Every node is
 *   reached from exactly one hull root through exactly one parent, and a
 *   hull's nodes are contiguous, [root, root + count), in preorder.
 *   depth = nodes on the longest root-to-leaf path, exactly, and
 *   depth <= BSP_MAX_DEPTH (the sweeps' and the world's explicit stacks
 *   hold that many entries; a deeper hull is BSP_ERR_DEPTH).
 * - submodels: bounds finite with mins <= maxs (an empty submodel has
 *   all-zero bounds). */

/* ---- the .bsph file (little-endian) ------------------------------------------
 * header (BSP_FILE_HEADER_SIZE bytes), then the sections at the offsets the
 * header gives (any order, no overlap, 8-byte aligned when written):
 *   planes       16 bytes: f32 normal[3], f32 dist
 *   plane_types   1 byte : u8 BSP_PLANE_*
 *   nodes        12 bytes: i32 plane, i32 child[2]
 *   hulls        32 bytes: i32 root, f32 mins[3], f32 maxs[3], u32 depth
 *   submodels    24 bytes: f32 mins[3], f32 maxs[3]
 * The checksum is CRC-32 (zlib's) over the whole file except its own four
 * bytes. */
#define BSP_FILE_MAGIC "BSPH"
#define BSP_FILE_VERSION 1u
#define BSP_FILE_BYTE_ORDER 0x01020304u /* stored LE: 04 03 02 01 */
#define BSP_FILE_HEADER_SIZE 128u

#define BSP_FILE_OFS_MAGIC 0          /* char[4] "BSPH" */
#define BSP_FILE_OFS_BYTE_ORDER 4     /* u32 BSP_FILE_BYTE_ORDER */
#define BSP_FILE_OFS_VERSION 8        /* u32 */
#define BSP_FILE_OFS_CHECKSUM 12      /* u32 */
#define BSP_FILE_OFS_FILE_SIZE 16     /* u64 total bytes */
#define BSP_FILE_OFS_NUM_PLANES 24    /* u32 */
#define BSP_FILE_OFS_NUM_NODES 28     /* u32 */
#define BSP_FILE_OFS_NUM_SUBMODELS 32 /* u32 */
#define BSP_FILE_OFS_NUM_HULLS 36     /* u32 per submodel */
#define BSP_FILE_OFS_DROPPED 40       /* i32 dropped brushes */
#define BSP_FILE_OFS_HEADER_SIZE 44   /* u32 BSP_FILE_HEADER_SIZE */
#define BSP_FILE_OFS_SECTIONS 48      /* BSP_FILE_SECTIONS x {u64 offset, u64 bytes} */

#define BSP_FILE_SECTION_PLANES 0
#define BSP_FILE_SECTION_PLANE_TYPES 1
#define BSP_FILE_SECTION_NODES 2
#define BSP_FILE_SECTION_HULLS 3
#define BSP_FILE_SECTION_SUBMODELS 4
#define BSP_FILE_SECTIONS 5

#define BSP_FILE_PLANE_SIZE 16
#define BSP_FILE_PLANE_TYPE_SIZE 1
#define BSP_FILE_NODE_SIZE 12
#define BSP_FILE_HULL_SIZE 32
#define BSP_FILE_SUBMODEL_SIZE 24

/* The checksum a .bsph image of `size` bytes should carry. */
uint32_t bsp_file_checksum(const void *data, size_t size);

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

/* Flattens the trees into one model: preorder nodes (child > parent, front
 * subtree first), planes converted to float, axial ones (two components
 * zero in float) made exactly +axis with the node's children swapped,
 * deduplicated by exact float value (zeros as +0); only planes the trees
 * use are kept, in order of first use. Nodes whose children are equal
 * leaves collapse into the leaf; unreachable input nodes are dropped.
 * Depth of every hull computed. A point exactly on a flipped plane goes to
 * the front of the stored plane, i.e. the input's back child. Errors:
 * BSP_ERR_NODE (plane/child index out of range, a node with two parents),
 * BSP_ERR_CHILD_ORDER (a cycle), BSP_ERR_CONTENTS, BSP_ERR_PLANE (not
 * finite or not unit in float), BSP_ERR_HULL (box or submodel bounds),
 * BSP_ERR_DEPTH (a hull deeper than BSP_MAX_DEPTH after collapsing, named
 * "submodel S hull H: depth D exceeds BSP_MAX_DEPTH (N)"),
 * BSP_ERR_ARGUMENT, BSP_ERR_RANGE, BSP_ERR_NOMEM. */
bsp_model *bsp_model_build(const bsp_build_input *in, bsp_error *err);

#endif
