/* The run-time model (flat arrays in one allocation), its .bsph file and
 * the input from which the offline side builds it. The model's files:
 * model.c, model_check.c, model_load.c here; model_build.c and
 * model_save.c in src/compile/. Read by query.c, trace.c, move.c, world.c,
 * draworder.c and level.c. */
#ifndef BSP_MODEL_H
#define BSP_MODEL_H

#include "bsphull.h"
#include "entry_grid.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* plane_types[] values: the axis of an axial plane (normal is +axis), or
 * BSP_PLANE_ANY. Axial planes always have their normal along +x/+y/+z;
 * the compiler flips a plane and swaps the children to make it so. */
#define BSP_PLANE_X 0
#define BSP_PLANE_Y 1
#define BSP_PLANE_Z 2
#define BSP_PLANE_ANY 3

typedef struct bsp_submodel {
    float mins[3], maxs[3]; /* bounds of the submodel's point-hull brushes */
    float origin[3];        /* centre of its origin brush (0 without one); the
                               brushes are stored relative to it */
    int32_t mixed_brushes;  /* brushes whose sides disagree on contents */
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

/* An entity of the level: its pairs are pairs[first_pair ..
 * first_pair + num_pairs), entities' pairs in entity order. */
typedef struct bsp_model_entity {
    uint32_t first_pair, num_pairs;
    int32_t submodel; /* 0..num_submodels-1, -1 none */
} bsp_model_entity;

/* A collision brush for sweeps of any box (src/runtime/brushtrace.c, as
 * Quake 3's cbrush_t): its sides are brush_sides[first_side ..
 * first_side + num_sides), outward planes (inside: dot(normal, p) < dist)
 * holding the brush's own sides, the six axial planes and the edge bevels
 * (every plane through a brush edge whose normal is normalize(edge x axis)
 * and that touches the brush along that edge), so that moving each by a
 * box's support gives exactly the brush summed with the box. Brushes are
 * sorted by submodel. Only the brushes a box hull holds are kept (solid,
 * sky and clip; liquids are absent there), with the box hull's contents. */
typedef struct bsp_model_brush {
    int32_t submodel;        /* 0..num_submodels-1, non-decreasing over brushes[] */
    int32_t contents;        /* BSP_CONTENTS_* other than EMPTY */
    uint32_t first_side;     /* contiguous: brush i + 1 starts where brush i ends */
    uint32_t num_sides;      /* BSP_BRUSH_MIN_SIDES..BSP_BRUSH_MAX_SIDES, the six axial ones first */
} bsp_model_brush;

#define BSP_BRUSH_MIN_SIDES 6
#define BSP_BRUSH_MAX_SIDES 4096

/* A node of the bounds tree over one submodel's brushes, derived at build
 * and load (never stored): a leaf (count > 0) lists brush_order[first ..
 * first + count); an inner node's first child follows it, its second is at
 * `next`. */
typedef struct bsp_brush_node {
    float mins[3];
    uint32_t next;  /* inner: second child's index; leaf: first into brush_order */
    float maxs[3];
    uint32_t count; /* brushes in a leaf, 0 for an inner node */
} bsp_brush_node;

/* Most brushes in a bounds-tree leaf, and the deepest tree the build makes
 * (a median split halves the brushes each level: 2^64 brushes would not
 * fill it). */
#define BSP_BRUSH_LEAF_SIZE 2
#define BSP_BRUSH_TREE_STACK 64

/* A key/value pair as byte offsets of NUL-terminated strings in strings[]. */
typedef struct bsp_model_pair {
    uint32_t key, value;
} bsp_model_pair;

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
    const bsp_qnode *qnodes;     /* [num_nodes], same order as nodes; build and load
                                    make it, the queries walk it (never NULL with nodes) */
    uint32_t num_entities, num_pairs, num_string_bytes;
    const bsp_model_entity *entities; /* [num_entities] */
    const bsp_model_pair *pairs;      /* [num_pairs] */
    const char *strings;         /* [num_string_bytes], ends in NUL when not empty */
    bsp_face_set faces;          /* arrays inside this allocation; empty when none */
    size_t bytes;                /* size of this single allocation */
    const bsp_entry_grid *grids; /* [num_hulls]: entry grids of submodel 0's hulls
                                    (entry_grid.h), derived like qnodes; NULL in a model
                                    assembled by hand */
    uint32_t num_brushes, num_brush_sides; /* 0 when the model keeps no brushes */
    const bsp_model_brush *brushes;    /* [num_brushes] */
    const bsp_plane *brush_sides;      /* [num_brush_sides] */
    /* derived from the brushes at build and load, like qnodes: */
    const float *brush_bounds;         /* [num_brushes][6]: mins, maxs (the axial sides) */
    const uint32_t *brush_order;       /* [num_brushes] brush indices in tree-leaf order */
    const bsp_brush_node *brush_nodes; /* [2 * num_brushes] (at most 2n - 1 per submodel used) */
    const int32_t *brush_roots;        /* [num_submodels] root node, -1 for no brushes */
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
static inline const bsp_entry_grid *bsp_model_entry_grid(const bsp_model *m, const bsp_hull *h)
{
    size_t k = (size_t)(h - m->hulls);
    return m->grids && k < m->num_hulls ? &m->grids[k] : NULL;
}

/* All three coordinates finite: the check every query makes on its input. */
static inline int bsp_finite3(const float v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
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

/* The result of a sweep that could not run (bad argument, no hull, a hull
 * deeper than it says): status set, fraction 0, the end at the start (when
 * given), nothing hit. Shared by the line, box and sphere sweeps. */
static inline bsp_trace bsp_trace_failed(int status, const float start[3])
{
    bsp_trace tr;
    memset(&tr, 0, sizeof tr);
    tr.status = status;
    tr.contents = BSP_CONTENTS_EMPTY;
    if (start)
        memcpy(tr.end, start, sizeof tr.end);
    return tr;
}

/* Pulls an end that rounding put in solid back along start->end: tries the
 * points at fractions t - t * 2^-8, t - t * 2^-7, ... 0 (the start itself)
 * and returns the first fraction whose point `blocked` finds free, the
 * point in out; -1 when none is (the start is blocked too). For ends that
 * a sweep computes in one frame and reports in another (src/trace.c's box
 * offset, src/world.c's submodels). */
typedef int (*bsp_blocked_fn)(const void *ctx, const float p[3]);
double bsp_trace_pull_back(const float start[3], const float end[3], double t,
                           bsp_blocked_fn blocked, const void *ctx, float out[3]);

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
 *   all-zero bounds).
 * - entities: pairs contiguous in entity order; key and value offsets
 *   inside strings[], whose last byte is NUL; submodel -1 or in range, and
 *   a submodel >= 1 owned by one entity at most.
 * - faces: sorted by (submodel, leaf); submodel in range; leaf a leaf slot
 *   of the submodel's point hull (bsp_model_point_hull; -1 when that hull
 *   is one leaf) whose contents are leaf_contents; contents valid; plane
 *   finite with a unit normal; vertices finite, >= 3 per face, inside
 *   vertices[].
 * - brushes: sorted by submodel, each in range; contents valid, not EMPTY;
 *   sides contiguous in brush order covering brush_sides[] exactly,
 *   BSP_BRUSH_MIN_SIDES..BSP_BRUSH_MAX_SIDES each; every side finite with
 *   a unit normal; a brush's first six sides are its axial ones, normals
 *   exactly +x, -x, +y, -y, +z, -z in that order, no other side axial; they
 *   bound it: mins <= maxs, within +-BSP_MAX_COORD. */

/* The hull the faces of a submodel hang in: hull 0 when its box is zero,
 * else the one compiled for a zero box; NULL when there is none. */
const bsp_hull *bsp_model_point_hull(const bsp_model *m, int submodel);

/* What a model holds besides its hulls (compile side: the .map's entities
 * and the visible faces). */
typedef struct bsp_model_extras {
    const bsp_model_entity *entities;
    uint32_t num_entities;
    const bsp_model_pair *pairs;
    uint32_t num_pairs;
    const char *strings;
    uint32_t num_string_bytes;
    const bsp_face_set *faces; /* NULL: none */
} bsp_model_extras;

/* A new model: m's hulls and brushes with x's entities and faces
 * (replacing any m has), validated as a load would. m is left as it is. */
bsp_model *bsp_model_with_extras(const bsp_model *m, const bsp_model_extras *x, bsp_error *err);

/* ---- the .bsph file (little-endian) ------------------------------------------
 * header (BSP_FILE_HEADER_SIZE bytes), then the sections at the offsets the
 * header gives (any order, no overlap, 8-byte aligned when written):
 *   planes       16 bytes: f32 normal[3], f32 dist
 *   plane_types   1 byte : u8 BSP_PLANE_*
 *   nodes        12 bytes: i32 plane, i32 child[2]
 *   hulls        32 bytes: i32 root, f32 mins[3], f32 maxs[3], u32 depth
 *   submodels    40 bytes: f32 mins[3], f32 maxs[3], f32 origin[3],
 *                          i32 mixed_brushes
 *   entities     12 bytes: u32 first_pair, u32 num_pairs, i32 submodel
 *   pairs         8 bytes: u32 key, u32 value (offsets into strings)
 *   strings       1 byte : NUL-terminated keys and values
 *   faces        40 bytes: i32 leaf, i32 submodel, i32 contents, i32 leaf_contents,
 *                          f32 normal[3], f32 dist, u32 first_vertex, u32 num_vertices
 *   face_vertices 12 bytes: f32 xyz
 *   brushes      16 bytes: i32 submodel, i32 contents, u32 first_side, u32 num_sides
 *   brush_sides  16 bytes: f32 normal[3], f32 dist
 * Version 1 files (no entities or faces), version 2 files (24-byte
 * submodels: no origin, no count of mixed-contents brushes) and version 3
 * files (no brushes, a 256-byte header) are refused with a message to
 * rebuild them. The checksum is CRC-32 (zlib's) over the whole file except its own four
 * bytes. */
#define BSP_FILE_MAGIC "BSPH"
#define BSP_FILE_VERSION 4u
#define BSP_FILE_BYTE_ORDER 0x01020304u /* stored LE: 04 03 02 01 */
#define BSP_FILE_HEADER_SIZE 288u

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
#define BSP_FILE_OFS_NUM_ENTITIES 240 /* u32 */
#define BSP_FILE_OFS_NUM_PAIRS 244    /* u32 */
#define BSP_FILE_OFS_NUM_STRING_BYTES 248 /* u32 */
#define BSP_FILE_OFS_NUM_FACES 252    /* u32 */
#define BSP_FILE_OFS_NUM_FACE_VERTICES 256 /* u32 */
#define BSP_FILE_OFS_FACE_FLAGS 260   /* u32: bit 0 the world's outside faces were removed */
#define BSP_FILE_OFS_FACES_DROPPED 264 /* i32 sliver fragments dropped */
#define BSP_FILE_OFS_NUM_BRUSHES 268  /* u32 */
#define BSP_FILE_OFS_NUM_BRUSH_SIDES 272 /* u32 */

#define BSP_FILE_SECTION_PLANES 0
#define BSP_FILE_SECTION_PLANE_TYPES 1
#define BSP_FILE_SECTION_NODES 2
#define BSP_FILE_SECTION_HULLS 3
#define BSP_FILE_SECTION_SUBMODELS 4
#define BSP_FILE_SECTION_ENTITIES 5
#define BSP_FILE_SECTION_PAIRS 6
#define BSP_FILE_SECTION_STRINGS 7
#define BSP_FILE_SECTION_FACES 8
#define BSP_FILE_SECTION_FACE_VERTICES 9
#define BSP_FILE_SECTION_BRUSHES 10
#define BSP_FILE_SECTION_BRUSH_SIDES 11
#define BSP_FILE_SECTIONS 12

#define BSP_FILE_PLANE_SIZE 16
#define BSP_FILE_PLANE_TYPE_SIZE 1
#define BSP_FILE_NODE_SIZE 12
#define BSP_FILE_HULL_SIZE 32
#define BSP_FILE_SUBMODEL_SIZE 40
#define BSP_FILE_ENTITY_SIZE 12
#define BSP_FILE_PAIR_SIZE 8
#define BSP_FILE_STRING_SIZE 1
#define BSP_FILE_FACE_SIZE 40
#define BSP_FILE_FACE_VERTEX_SIZE 12
#define BSP_FILE_BRUSH_SIZE 16
#define BSP_FILE_BRUSH_SIDE_SIZE 16

/* The checksum a .bsph image of `size` bytes should carry. */
uint32_t bsp_file_checksum(const void *data, size_t size);

/* ---- shared by the files of the model ------------------------------------------
 * model.c (the one allocation, accessors), model_check.c (validation),
 * model_load.c (the .bsph reader) and, on the offline side,
 * src/compile/model_build.c and model_save.c. */

/* The element counts of a model's arrays. */
typedef struct bsp_model_counts {
    size_t planes, nodes, submodels, hulls; /* hulls per submodel */
    size_t entities, pairs, string_bytes, faces, face_vertices;
    size_t brushes, brush_sides;
} bsp_model_counts;

/* A zeroed model with room for these counts, its arrays pointed into the
 * block for the caller to fill; NULL with err set on overflow or failure. */
bsp_model *bsp_model_alloc(const bsp_model_counts *c, bsp_error *err);
bsp_model_counts bsp_model_counts_of(const bsp_model *m);
/* Checks every invariant above of a freshly filled model, then derives its
 * qnodes (model_check.c). */
int bsp_model_validate_and_finish(bsp_model *m, bsp_error *err);
/* The same for a model whose planes, nodes and hulls are those of the
 * finished model `like` (bsp_model_with_extras): the entry grids, derived
 * from those alone, are copied from it instead of built again (4% of a
 * terrain compile). */
int bsp_model_validate_and_finish_like(bsp_model *m, const bsp_model *like, bsp_error *err);

/* The arrays of a model under construction, writable. */
static inline bsp_plane *bsp_w_planes(bsp_model *m) { return (bsp_plane *)(uintptr_t)m->planes; }
static inline uint8_t *bsp_w_types(bsp_model *m) { return (uint8_t *)(uintptr_t)m->plane_types; }
static inline bsp_node *bsp_w_nodes(bsp_model *m) { return (bsp_node *)(uintptr_t)m->nodes; }
static inline bsp_hull *bsp_w_hulls(bsp_model *m) { return (bsp_hull *)(uintptr_t)m->hulls; }
static inline bsp_submodel *bsp_w_submodels(bsp_model *m) { return (bsp_submodel *)(uintptr_t)m->submodels; }
static inline bsp_qnode *bsp_w_qnodes(bsp_model *m) { return (bsp_qnode *)(uintptr_t)m->qnodes; }
static inline bsp_model_entity *bsp_w_entities(bsp_model *m) { return (bsp_model_entity *)(uintptr_t)m->entities; }
static inline bsp_model_pair *bsp_w_pairs(bsp_model *m) { return (bsp_model_pair *)(uintptr_t)m->pairs; }
static inline char *bsp_w_strings(bsp_model *m) { return (char *)(uintptr_t)m->strings; }
static inline bsp_face *bsp_w_faces(bsp_model *m) { return (bsp_face *)(uintptr_t)m->faces.faces; }
static inline float *bsp_w_face_vertices(bsp_model *m) { return (float *)(uintptr_t)m->faces.vertices; }
static inline bsp_model_brush *bsp_w_brushes(bsp_model *m) { return (bsp_model_brush *)(uintptr_t)m->brushes; }
static inline bsp_plane *bsp_w_brush_sides(bsp_model *m) { return (bsp_plane *)(uintptr_t)m->brush_sides; }

static inline int bsp_contents_valid(int32_t c)
{
    return c <= BSP_CONTENTS_EMPTY && c >= BSP_CONTENTS_SKY;
}

/* a += b, -1 on overflow. */
static inline int bsp_size_add(size_t *a, size_t b)
{
    if (*a > SIZE_MAX - b)
        return -1;
    *a += b;
    return 0;
}

static inline int bsp_size_mul(size_t a, size_t b, size_t *out)
{
    if (b != 0 && a > SIZE_MAX / b)
        return -1;
    *out = a * b;
    return 0;
}

/* Rounds *a up to a multiple of align (a power of two), -1 on overflow. */
static inline int bsp_size_align(size_t *a, size_t align)
{
    size_t r = *a & (align - 1);
    return r ? bsp_size_add(a, align - r) : 0;
}

/* Places count * elem bytes at the next multiple of align after *off. */
static inline int bsp_size_take(size_t *off, size_t count, size_t elem, size_t align, size_t *at)
{
    size_t bytes;
    if (bsp_size_align(off, align) || bsp_size_mul(count, elem, &bytes))
        return -1;
    *at = *off;
    return bsp_size_add(off, bytes);
}

static inline int bsp_box_valid(const float mins[3], const float maxs[3])
{
    return bsp_finite3(mins) && bsp_finite3(maxs) && mins[0] <= maxs[0] && mins[1] <= maxs[1] &&
           mins[2] <= maxs[2];
}

/* The type an exact +axis normal has, BSP_PLANE_ANY otherwise; -1 for an
 * exact -axis normal, which no model may hold. */
static inline int bsp_plane_type_of(const float n[3])
{
    for (int axis = 0; axis < 3; axis++) {
        if (n[(axis + 1) % 3] == 0.0f && n[(axis + 2) % 3] == 0.0f) {
            if (n[axis] == 1.0f)
                return axis;
            if (n[axis] == -1.0f)
                return -1;
        }
    }
    return BSP_PLANE_ANY;
}


/* The .bsph sections: bytes per element, names for messages, and the
 * element counts of each for a model's counts (model_load.c). */
extern const size_t bsp_section_elem[BSP_FILE_SECTIONS];
extern const char *const bsp_section_name[BSP_FILE_SECTIONS];
void bsp_section_counts(const bsp_model_counts *c, uint64_t count[BSP_FILE_SECTIONS]);

/* ---- build input (offline side, doubles; src/compile/model_build.c) ------ */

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
    const bsp_model_brush *brushes; /* [num_brushes] collision brushes, copied as they are */
    size_t num_brushes;
    const bsp_plane *brush_sides;   /* [num_brush_sides] */
    size_t num_brush_sides;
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
