/* The dynamic world's internals, shared by world.c (insertion, pairs,
 * region queries, traces) and draworder.c (back-to-front walk). */
#ifndef BSP_WORLD_H
#define BSP_WORLD_H

#include "bsphull.h"
#include "model.h"

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

/* The deepest hull a world accepts is BSP_MAX_DEPTH, as for sweeps: every
 * walk keeps its explicit stack on the caller's stack (FAQ 1.23),
 * BSP_MAX_DEPTH + 1 entries. The largest frames: an insertion's walk
 * holds about 1 KB of stack, bsp_world_pairs about 60 KB for the cubes of
 * a crowded cell (world.c, BSP_WORLD_BIN_MAX entries). */

/* Slack added to every sphere when it is pushed down the tree. The
 * plane distances are float; the slack makes "this sphere reaches that
 * side" hold whenever the exact sphere does, for coordinates within
 * +-65536, so that an overlap decided by bsp_world_spheres_overlap always
 * has a cell that both spheres reached. */
#define BSP_WORLD_MARGIN (1.0f / 32.0f)

/* The world's copy of its hull: plane and children in one record, so that
 * a walk makes one load per level, and the plane always as a full dot
 * product, which for an axial plane gives exactly p[axis] - dist (the
 * other terms are zeros) without a branch on the plane's type. Indices
 * are local: record i is model node node_lo + i. */
typedef struct bsp_wnode {
    float normal[3];
    float dist;
    int32_t child[2]; /* >= 0 local node index, < 0 contents */
    int32_t parent;   /* local parent * 2 + side, -1 for the root */
    int32_t cell;     /* slot of the object cell this node lies in, -1 above the cut */
} bsp_wnode;

/* Object cells. The world does not keep objects in the hull's leaves but
 * in a cut of its tree made at create time: the topmost nodes whose region
 * is at most BSP_WORLD_CELL_SIZE across on every axis, and the leaves
 * above them. Each such node or leaf is a cell; an object is referenced in
 * every cell its sphere reaches (walked from the root, stopping at the
 * cut), so that two overlapping objects always share a cell, as they
 * share a leaf (a cell's region is the union of its leaves'). A cell is
 * named by its child slot, local parent * 2 + side, the numbering of
 * leaves; the root, when it is a cell itself, by 2 * num_nodes; a hull
 * that is one leaf has the one cell 0. Leaf-exact answers (the home leaf,
 * draw order) are found below the cell when asked for. Why cells, and why
 * this size: world.c (bsp_world_cut). */
#ifndef BSP_WORLD_CELL_SIZE
#define BSP_WORLD_CELL_SIZE 2048.0f
#endif

/* Set in a pool entry's low copy when the object is a box. */
#define BSP_WORLD_LOW_BOX 0x80000000u

/* One object of the frame. */
typedef struct bsp_wobject {
    float center[3];
    float radius;       /* of the bounding sphere the tree holds: |half| + round */
    float half[3];      /* a box object's half size, zero for a sphere */
    float round;        /* a sphere object's radius, zero for a box */
    uint32_t id;
    uint32_t home;      /* cell slot of the cell that holds the center */
    uint32_t flags;     /* BSP_WORLD_OBJECT_BOX; the leaf flags are found on demand */
    uint32_t first_ref; /* its cell slots are refs[first_ref .. first_ref + num_refs), ascending */
    uint32_t num_refs;
    uint32_t low_ref;   /* the smallest of those slots */
    uint32_t pad[2];    /* 64 bytes: one cache line per object */
} bsp_wobject;

/* An object as a cell holds it: the dynamic node of FAQ 1.15. A cell's
 * objects lie contiguous in the frame pool, in insertion order, so that
 * the pair loop streams over them. */
typedef struct bsp_wsphere {
    float center[3];
    float radius;
    uint32_t object; /* its index this frame */
    uint32_t low;    /* its low_ref, BSP_WORLD_LOW_BOX set for a box: the pair loop decides
                        most pairs without the object records */
} bsp_wsphere;

/* The inner index of a crowded cell (world.c, bsp_world_index_build):
 * built once per frame, by the first query that needs it, for every cell
 * of more than BSP_WORLD_INDEX_MIN objects. The cell's objects are split
 * into levels by radius (level k holds radii in (rmax / 4^(k+1), rmax /
 * 4^k], the last one everything smaller), and each level into a hashed
 * grid of cubes as wide as twice its own largest radius, so that two
 * overlapping objects of one level lie in one cube or two neighbours,
 * whatever the radii of the other levels. */
#define BSP_WORLD_INDEX_MIN 32
#define BSP_WORLD_LEVELS 8
#define BSP_WORLD_CUBE_MAX 0x1FFFFFu /* largest cube coordinate: 21 bits each in a key */

/* An object of an indexed cell, in cube order: a copy of its pool entry's
 * sphere, so that a cube's candidates are read in a row. */
typedef struct bsp_wentry {
    bsp_wsphere s;    /* first: a pointer to it is one to the entry */
    uint64_t key;     /* its cube: x | y << 21 | z << 42 */
    uint32_t id;      /* the object's id, so that most pairs need no object record */
    uint32_t pad;
} bsp_wentry;

/* One level of an indexed cell: entries[first .. first + count), sorted
 * by bucket (buckets[bucket + h] .. buckets[bucket + h + 1], relative to
 * first), by cube within a bucket, in block order within a cube. A dense
 * level (its centers' box holds at most 4 cubes per object) has a bucket
 * per cube, numbered x + dim0 * y + dim01 * z; a sparse one (a crowd in a
 * corner, a few far apart) buckets by a hash of the cube, mask + 1 of
 * them. Each level has a coarse dense grid besides, for queries much
 * larger than its cubes: orders[corder + i] lists its entries (relative
 * to first) by coarse cube, buckets[cstart + c] .. [cstart + c + 1]
 * those of coarse cube c. */
typedef struct bsp_wlevel {
    float lo[3];      /* low corner of cube (0, 0, 0): the level's lowest center */
    float scale;      /* 1 / the cube side */
    float rmax;       /* largest radius of the level */
    uint32_t hi[3];   /* largest cube coordinate holding an object, per axis */
    uint32_t first, count;
    uint32_t bucket, mask;
    uint32_t dense, dim0, dim01;
    float cscale;     /* 1 / the coarse cube side (same lo) */
    uint32_t chi[3], cdim0, cdim01, cstart, corder;
} bsp_wlevel;

/* Work a query did, for the tests that bound it (bsp_world_*_counted). */
typedef struct bsp_world_stats {
    size_t sphere_tests; /* bounding-sphere (or box) tests of a query against objects */
    size_t visited;      /* object references read (pool or index entries) */
    size_t cubes;        /* cube lookups in cell indexes */
} bsp_world_stats;

/* A cell's block in the pool: pool_spheres[start .. start + count), room
 * for cap. Valid only when stamp equals the world's
 * frame, which is what makes begin_frame O(1). A full block doubles, in
 * place when it is the pool's topmost, else by moving to the top. */
typedef struct bsp_wcell {
    uint32_t stamp;
    uint32_t start;
    uint32_t count;
    uint32_t cap;
} bsp_wcell;

typedef struct bsp_wplacement {
    uint32_t stamp; /* placed this frame when equal to the world's frame */
    float origin[3];
    int collision;  /* BSP_COLLIDE_*, kept across frames */
} bsp_wplacement;

/* Set of this frame's object ids, open addressing with linear probing:
 * an entry is live when its stamp is the world's frame, so begin_frame
 * empties it in O(1) as it does the leaves. */
typedef struct bsp_wid {
    uint32_t stamp;
    uint32_t id;
} bsp_wid;

struct bsp_world {
    const bsp_model *model;
    const bsp_hull *hull;
    int hull_index;      /* index of hull within each submodel */
    int32_t root;        /* hull->root; the root record is local node 0 */
    int32_t node_lo;     /* model index of local node 0 */
    uint32_t depth;      /* longest root-to-leaf path, in nodes */
    size_t num_leaves;   /* leaves of the hull */
    bsp_wnode *nodes;    /* [num_nodes], 64-byte aligned inside nodes_block */
    size_t num_nodes;
    void *nodes_block;
    size_t num_records;  /* nodes_block's size in records */
    bsp_entry_grid grid; /* insertion grid (world.c): local nodes, inside nodes_block */
    float grid_reach;    /* objects whose reach is below this may start at their cell */
    bsp_wcell *cells;    /* [num_slots] by cell slot (only the cut's slots are used) */
    size_t num_slots;
    size_t num_cells;    /* cells of the cut */
    float cell_size;     /* the cut's bound on a cell's extent */
    uint32_t *touched;   /* cell slots first reached this frame, in that order */
    size_t num_touched;
    uint32_t frame;

    bsp_wobject *objects;
    size_t num_objects, cap_objects;
    uint32_t *refs;      /* cell slots of each object, see bsp_wobject */
    size_t num_refs, cap_refs;
    bsp_wsphere *pool_spheres; /* cell blocks, see bsp_wcell */
    size_t pool_used, pool_cap;

    bsp_wid *ids;               /* [cap_ids], a power of two, at most half full */
    size_t cap_ids;

    bsp_wplacement *placements; /* [model->num_submodels] */
    int32_t *placed;            /* submodels placed this frame, ascending */
    size_t num_placed;

    /* The frame's indexes, caches that const queries build on first need
     * (world.c, bsp_world_need_index): valid while their version equals
     * `version`, which every change of the frame's objects bumps. The
     * memory is reserved by insert, so building allocates nothing. */
    uint32_t version;
    atomic_uint index_version, draw_version;
    atomic_int index_lock;      /* held while one of them is built */
    bsp_wentry *entries;        /* the indexed cells' objects */
    size_t cap_entries;
    uint32_t *buckets;
    size_t cap_buckets;
    bsp_wlevel *levels;
    size_t cap_levels;
    uint32_t *orders;           /* coarse orders of the levels */
    size_t cap_orders;
    size_t index_room;          /* references the index memory has room for */
    uint32_t *cell_levels;      /* [2 * num_slots]: an indexed cell's first level and level count */
    uint32_t *draw_objects;     /* [cap_draw] the frame's objects by home leaf slot (draw order) */
    size_t cap_draw;
    uint32_t *leaf_start;       /* [num_slots + 1]: a leaf slot's objects in draw_objects */
};

static inline float bsp_wnode_dist(const bsp_wnode *n, const float p[3])
{
    return n->normal[0] * p[0] + n->normal[1] * p[1] + n->normal[2] * p[2] - n->dist;
}

/* Stack entries of the walks: a local node, or a leaf or cell slot tagged
 * by the top bit. */
#define BSP_WORLD_LEAF_BIT 0x80000000u

/* Public leaf id of a slot. */
static inline int32_t bsp_world_leaf_id(const bsp_world *w, uint32_t slot)
{
    return w->root < 0 ? -1 : (int32_t)slot + 2 * w->node_lo;
}

/* Contents of a leaf slot. */
static inline int32_t bsp_world_slot_contents(const bsp_world *w, uint32_t slot)
{
    return w->root < 0 ? w->root : w->nodes[slot >> 1].child[slot & 1];
}

/* Slot of the root as a cell. */
static inline uint32_t bsp_world_root_cell(const bsp_world *w)
{
    return w->root < 0 ? 0u : (uint32_t)(2 * w->num_nodes);
}

/* The cell a leaf slot lies in. */
static inline uint32_t bsp_world_leaf_cell(const bsp_world *w, uint32_t slot)
{
    if (w->root < 0)
        return 0;
    int32_t c = w->nodes[slot >> 1].cell;
    return c >= 0 ? (uint32_t)c : slot;
}

/* The local node at the top of a cell, or -1 when the cell is a leaf. */
static inline int32_t bsp_world_cell_node(const bsp_world *w, uint32_t cell)
{
    if (w->root < 0)
        return -1;
    if (cell == bsp_world_root_cell(w))
        return 0;
    return w->nodes[cell >> 1].child[cell & 1];
}

/* The cell's block when it holds objects this frame, else NULL. */
static inline const bsp_wcell *bsp_world_cell(const bsp_world *w, uint32_t slot)
{
    const bsp_wcell *l = &w->cells[slot];
    return l->stamp == w->frame ? l : NULL;
}

/* The indexes the queries use, built when this frame's are not yet:
 * the crowded cells' (pairs, sphere queries, traces) and the objects by
 * home leaf (draw order). Thread safe: one caller builds, others wait. */
void bsp_world_need_index(const bsp_world *w);
void bsp_world_need_draw_index(const bsp_world *w);

/* The public queries, with the work they did added to *stats (tests). */
bsp_world_count bsp_world_pairs_counted(const bsp_world *w, bsp_world_pair *out, size_t cap,
                                        bsp_world_stats *stats);
bsp_world_count bsp_world_query_sphere_counted(const bsp_world *w, const float center[3], float radius,
                                               uint32_t *out, size_t cap, bsp_world_stats *stats);
bsp_world_trace_result bsp_world_trace_counted(const bsp_world *w, const float start[3],
                                               const float end[3], float radius, uint32_t ignore_id,
                                               bsp_world_stats *stats);

/* A world whose cells are at most cell_size across (bsp_world_create uses
 * BSP_WORLD_CELL_SIZE; 0 makes every leaf a cell). */
bsp_world *bsp_world_create_cells(const bsp_model *m, const bsp_hull *h, float cell_size, bsp_error *err);

/* Home leaf slot of a point in the cell: its walk down from the cell's
 * top node. */
uint32_t bsp_world_home_leaf(const bsp_world *w, uint32_t cell, const float p[3]);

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

/* Strongest contents at p over hull hull_index of the static world and of
 * the placed solid submodels (bsp_world_point_contents uses the world's
 * hull; the controller the point hull, for liquids). */
int bsp_world_contents_in(const bsp_world *w, int hull_index, const float p[3]);

/* The world's objects and query shapes are rounded boxes: the points
 * within `round` of the box center +- half (a sphere has half zero, a box
 * round zero). Two overlap when the distance between their boxes summed
 * is at most the sum of their rounds (touching counts). */
int bsp_world_shapes_overlap(const float ca[3], const float ha[3], float ra, const float cb[3],
                             const float hb[3], float rb);
/* Hit of the point s + t d (t in [0, 1]) with the rounded box (c, h, r):
 * returns 1 and sets *t (0 when s is inside) and normal (out of the shape
 * at the contact), else 0. *inside / *inside_end tell whether s / s + d
 * are in it. Exact: the union of the box grown along each axis, the edge
 * cylinders and the corner spheres. */
int bsp_world_sweep_shape(const float s[3], const float d[3], const float c[3], const float h[3],
                          float r, double *t, float normal[3], int *inside, int *inside_end);
/* Hit of a sphere of radius r swept from s along d (s + t d, t in [0, 1])
 * against the sphere (c, rc): returns 1 and sets *t (0 when they overlap
 * at s), else 0. *inside is set when they overlap at s, *inside_end when
 * they overlap at s + d. */
int bsp_world_sweep_sphere(const float s[3], const float d[3], float r, const float c[3], float rc,
                           double *t, int *inside, int *inside_end);
/* Where a sweep that touches a sphere around c at fraction t ends, as bsp_trace
 * places its ends: backed off along the segment to `skin` in front of the
 * tangent plane of the grown sphere at the contact (0 when that is behind
 * the start); normal gets that plane's normal, out of the object. */
double bsp_world_sweep_end(const float s[3], const float d[3], const float c[3], double t,
                           float skin, float normal[3]);

#endif
