/*
 * bsphull — collision against compiled BSP hulls.
 *
 * bsphull compiles Quake .map levels (standard or Valve 220 brush format)
 * into solid-leaf BSP trees, one per box size ("hull"), stored in flat
 * arrays, and answers collision queries against them: point contents,
 * exact segment and box sweeps, midpoint bisection, Euler-step motion with
 * sliding and bouncing, and dynamic objects inserted into the static tree
 * each frame.
 *
 * A game loop:
 *
 *     bsp_error err;
 *     bsp_model *m = bsp_model_load("e1m1.bsph", &err);
 *     if (!m) { fprintf(stderr, "%s\n", err.message); return 1; }
 *     const float mins[3] = {-16, -16, -24}, maxs[3] = {16, 16, 32};
 *     const bsp_hull *player = bsp_model_hull_for_box(m, 0, mins, maxs);
 *     bsp_move_options mo = bsp_default_move_options();
 *     for (;;) {
 *         bsp_move_result r = bsp_move(m, player, pos, vel, 1.0f / 60, &mo);
 *         memcpy(pos, r.end, sizeof pos); memcpy(vel, r.velocity, sizeof vel);
 *     }
 *     bsp_model_free(m);
 *
 * Memory: the compile side allocates; a model is one allocation; the query
 * side (contents, traces, bisection, moves) never allocates, never recurses,
 * takes const models and may be called from many threads at once. All
 * allocation goes through bsp_set_allocator's hooks (malloc/free if unset).
 *
 * Errors: data from outside (files, .map text, coordinates) is checked; a
 * failure returns NULL or a non-zero BSP_ERR_* status and fills bsp_error
 * with a message naming what and where. Programmer misuse (a NULL or
 * foreign model, hull or world, NULL points or outputs) returns the
 * documented status or value in every build, debug or release; assertions
 * are kept for the library's own invariants (bsp_set_assert_handler).
 *
 * Coordinates are in map units (Quake: 1 unit ~ 1 inch), seconds for time.
 */
#ifndef BSPHULL_H
#define BSPHULL_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define BSP_VERSION_STRING "0.1.0"

/* Marks the functions a shared libbsphull exports; everything else in it
 * is built hidden (-fvisibility=hidden), as Box2D's B2_API. */
#ifndef BSP_API
#if defined(__GNUC__) || defined(__clang__)
#define BSP_API __attribute__((visibility("default")))
#else
#define BSP_API
#endif
#endif

/* ---- contents (Quake's numbers) ---------------------------------------- */

#define BSP_CONTENTS_EMPTY (-1)
#define BSP_CONTENTS_SOLID (-2)
#define BSP_CONTENTS_WATER (-3)
#define BSP_CONTENTS_SLIME (-4)
#define BSP_CONTENTS_LAVA (-5)
#define BSP_CONTENTS_SKY (-6)

/* ---- errors -------------------------------------------------------------- */

typedef enum bsp_status {
    BSP_OK = 0,
    BSP_ERR_ARGUMENT,    /* NULL or otherwise invalid argument */
    BSP_ERR_NONFINITE,   /* NaN or infinite coordinate */
    BSP_ERR_RANGE,       /* index or value out of range */
    BSP_ERR_NOMEM,       /* allocation failed */
    BSP_ERR_IO,          /* open/read/write/rename failed */
    BSP_ERR_PARSE,       /* malformed .map text (line is set) */
    BSP_ERR_EMPTY,       /* nothing to compile (no world brushes) */
    BSP_ERR_NO_HULL,     /* no hull compiled for that box */
    BSP_ERR_MAGIC,       /* .bsph: not a bsphull file */
    BSP_ERR_VERSION,     /* .bsph: unsupported version */
    BSP_ERR_ENDIAN,      /* .bsph: byte order marker wrong */
    BSP_ERR_TRUNCATED,   /* .bsph: shorter than its header says */
    BSP_ERR_HEADER,      /* .bsph: counts/offsets inconsistent */
    BSP_ERR_CHECKSUM,    /* .bsph: checksum mismatch */
    BSP_ERR_PLANE,       /* .bsph: non-finite or non-unit plane */
    BSP_ERR_NODE,        /* .bsph: plane index or child out of range */
    BSP_ERR_CHILD_ORDER, /* .bsph: child index not greater than parent */
    BSP_ERR_CONTENTS,    /* .bsph: unknown leaf contents */
    BSP_ERR_HULL,        /* .bsph: bad hull root, box or submodel table */
    BSP_ERR_DEPTH,       /* stored depth differs from the tree's, or deeper than BSP_MAX_DEPTH */
    BSP_ERR_ENTITY,      /* .bsph: entity list inconsistent */
    BSP_ERR_FACE,        /* .bsph: bad face, face vertex or face order */
    BSP_STATUS_COUNT
} bsp_status;

typedef struct bsp_error {
    int status;        /* bsp_status; BSP_OK on success */
    int line;          /* .map line (1-based) or 0 when not about text */
    char message[256]; /* human-readable, names what and where */
} bsp_error;

/// Short constant name of a status ("BSP_ERR_PARSE"); never NULL.
BSP_API const char *bsp_status_name(int status);

/* ---- allocator ------------------------------------------------------------ */

typedef struct bsp_allocator {
    void *(*alloc)(size_t size, void *user); /* may return NULL */
    void (*free)(void *ptr, void *user);     /* ptr may be NULL */
    void *user;
} bsp_allocator;

/// Routes all of the library's allocations through `a` (NULL restores
/// malloc/free). Set it before creating any object; process-wide.
BSP_API void bsp_set_allocator(const bsp_allocator *a);

/* ---- log ------------------------------------------------------------------ */

#define BSP_LOG_WARNING 1 /* input the library worked around (a dropped brush) */
#define BSP_LOG_INFO 2    /* progress */

/// Receives one message (no trailing newline) of `level` BSP_LOG_*.
typedef void (*bsp_log_fn)(int level, const char *message, void *user);

/// Routes the library's messages to fn (NULL: dropped, the default). The
/// library never writes to stdout or stderr itself. Process-wide; set it
/// before compiling or loading.
BSP_API void bsp_set_log(bsp_log_fn fn, void *user);

/* ---- internal checks ------------------------------------------------------- */

/* Misuse (a NULL or foreign handle, a NULL point or output, an option out
 * of range) and bad data return the documented status or value in every
 * build and never reach this. The handler is for the library's own
 * invariants only: it is called when one fails, which is a bug in bsphull,
 * with the condition's text, file and line. */
typedef void (*bsp_assert_fn)(const char *condition, const char *file, int line, void *user);

/// Routes failed internal invariants to fn (NULL restores the default,
/// which logs the condition through bsp_set_log's hook and calls abort());
/// process-wide, set it before creating any object.
/// When fn returns, the library goes on along a safe path: the query that
/// found the fault returns an error status (BSP_ERR_ARGUMENT) or a
/// conservative answer.
BSP_API void bsp_set_assert_handler(bsp_assert_fn fn, void *user);

/* ---- flat arrays ---------------------------------------------------------- */

typedef struct bsp_plane {
    float normal[3]; /* unit length */
    float dist;      /* front side: dot(normal, p) - dist >= 0 */
} bsp_plane;

typedef struct bsp_node {
    int32_t plane;    /* index into planes[] */
    int32_t child[2]; /* [0] front, [1] back; >= 0 node (> this index), < 0 contents */
} bsp_node;

typedef struct bsp_hull {
    int32_t root;    /* >= 0 node index, < 0 the whole hull is one contents */
    float mins[3];   /* box this hull was expanded for (origin-relative) */
    float maxs[3];   /* point hull: all zero */
    uint32_t depth;  /* nodes on the longest root-to-leaf path */
} bsp_hull;

/* ---- models ------------------------------------------------------------------ */

#define BSP_MAX_HULLS 8 /* hulls per submodel */

typedef struct bsp_model bsp_model; /* opaque; one allocation */

BSP_API bsp_model *bsp_model_load(const char *path, bsp_error *err);
/// Validates and copies a .bsph image from memory.
BSP_API bsp_model *bsp_model_from_memory(const void *data, size_t size, bsp_error *err);
BSP_API void bsp_model_free(bsp_model *m);
/// Frees memory returned by the library (bsp_model_to_memory of bsphull_compile.h).
BSP_API void bsp_free(void *ptr);

typedef struct bsp_model_info {
    int num_submodels;
    int num_hulls;       /* per submodel */
    int num_planes;
    int num_nodes;
    int dropped_brushes; /* degenerate/unbounded brushes skipped at compile */
    int num_entities;    /* bsp_model_num_entities */
    size_t num_faces;    /* bsp_model_faces(m)->num_faces */
    size_t bytes;        /* size of the model's single allocation */
} bsp_model_info;

BSP_API bsp_model_info bsp_model_get_info(const bsp_model *m);
/// Read-only views of the flat arrays (valid while m lives).
BSP_API const bsp_plane *bsp_model_planes(const bsp_model *m);
BSP_API const bsp_node *bsp_model_nodes(const bsp_model *m);
/// Bounds of a submodel's brushes (point hull), in its own frame.
BSP_API int bsp_model_submodel_bounds(const bsp_model *m, int submodel, float mins[3], float maxs[3]);

/// Hull `hull` (0..num_hulls-1) of `submodel`; NULL when out of range.
BSP_API const bsp_hull *bsp_model_hull(const bsp_model *m, int submodel, int hull);
/// The hull compiled for exactly this box (within 1e-3 per coordinate);
/// NULL when none was. A zero box gives the point hull.
BSP_API const bsp_hull *bsp_model_hull_for_box(const bsp_model *m, int submodel,
                                               const float mins[3], const float maxs[3]);

/* ---- point queries ---------------------------------------------------------- */

/// Contents at p (BSP_CONTENTS_*); for box hulls "is the box at p blocked".
/// Points exactly on a plane go to the front side. Non-finite p or NULL
/// arguments give BSP_CONTENTS_SOLID.
BSP_API int bsp_point_contents(const bsp_model *m, const bsp_hull *h, const float p[3]);
/// Contents of n points (xyz interleaved) into out[n]; same answers as
/// bsp_point_contents, walks several points at once.
BSP_API void bsp_point_contents_many(const bsp_model *m, const bsp_hull *h,
                                     const float *points, size_t n, int *out);

/* ---- sweeps ------------------------------------------------------------------ */

#define BSP_SKIN (1.0f / 32.0f)     /* default distance kept from a hit plane */
#define BSP_SKIN_MAX (1.0f / 16.0f) /* largest skin: a sweep ends within this of its plane */
#define BSP_MAX_DEPTH 256           /* deepest hull (bsp_hull.depth) a model holds: compile,
                                       build and load refuse a deeper one with
                                       BSP_ERR_DEPTH; sweeps and worlds walk this deep */
#define BSP_MAX_COORD 131072.0f     /* |coordinate| accepted by sweeps, bisection, moves */

/* Bit of a contents value in a blocking mask: BSP_CONTENTS_BIT(BSP_CONTENTS_SOLID). */
#define BSP_CONTENTS_BIT(c) (1u << (unsigned)(-(c)-1))
/* What stops sweeps, bisection and moves by default: solid and sky. */
#define BSP_BLOCK_DEFAULT (BSP_CONTENTS_BIT(BSP_CONTENTS_SOLID) | BSP_CONTENTS_BIT(BSP_CONTENTS_SKY))

/*
 * A sweep walks the segment start->end front to back through the hull's
 * tree (FAQ 1.27, without recursion as FAQ 1.23) and stops at the first
 * place where it enters a blocking leaf (solid or sky unless a mask says
 * otherwise; liquids never block by default). "Solid" below means blocking.
 *
 * Points are classified as bsp_point_contents does: a point exactly on a
 * plane belongs to the plane's front side, and so does a segment lying in
 * a plane. A segment that meets solid only at isolated points (grazing an
 * edge or a vertex) is not blocked, unless that point is the segment's end:
 * an end point that is in solid is always a hit.
 *
 * Cases:
 * - no hit: fraction 1, end = the given end exactly, plane zero, contents
 *   EMPTY, start_solid 0, all_solid 0.
 * - hit: fraction < 1 is the part of the segment travelled; end =
 *   start + fraction*(end-start), backed off along the segment so that it
 *   lies `skin` in front of the hit plane (never farther than BSP_SKIN_MAX),
 *   and checked to be outside solid (stepped back further if rounding put it
 *   inside). When start is closer than `skin` to the plane, fraction is 0 and
 *   end = start. plane: the plane entered, normal pointing out of the solid;
 *   contents: the contents entered.
 * - start in solid that the segment leaves: start_solid 1, all_solid 0; the
 *   starting solid is ignored and the result is that of the rest of the
 *   segment (a later hit, or no hit as above). Should no free point be found
 *   between leaving and the next hit, the result is fraction 0, end = start
 *   (in solid). This is the only case besides all_solid where end can be in
 *   solid.
 * - whole segment in solid (including a zero-length segment at a solid
 *   point): start_solid 1, all_solid 1, fraction 0, end = start, plane zero,
 *   contents the contents at start.
 * - a zero-length segment is a point test: fraction 1 when free.
 * - errors (status != BSP_OK): fraction 0, end = start as given (zero when
 *   start is NULL), everything else zero/EMPTY. NULL or foreign arguments:
 *   BSP_ERR_ARGUMENT; NaN or infinite coordinates: BSP_ERR_NONFINITE;
 *   |coordinate| > BSP_MAX_COORD or a skin outside 0..BSP_SKIN_MAX:
 *   BSP_ERR_RANGE; a hull deeper than BSP_MAX_DEPTH: BSP_ERR_DEPTH.
 * Results are bit-identical for identical inputs.
 */
typedef struct bsp_trace {
    int status;      /* BSP_OK, or BSP_ERR_NONFINITE / _ARGUMENT / _RANGE / _DEPTH / _NO_HULL */
    float fraction;  /* 0..1 of start->end travelled; 1 = no hit */
    float end[3];    /* start + fraction*(end-start), skin in front of the hit plane */
    bsp_plane plane; /* plane hit, normal pointing out of the solid; zero if none */
    int contents;    /* contents entered at the hit; at start when all_solid; else EMPTY */
    int start_solid; /* start point is in solid */
    int all_solid;   /* the whole segment is in solid (fraction 0) */
} bsp_trace;

typedef struct bsp_trace_options {
    float skin;        /* distance kept from the hit plane, 0..BSP_SKIN_MAX */
    uint32_t blocking; /* BSP_CONTENTS_BIT()s of the contents that stop the sweep */
} bsp_trace_options;

/// skin BSP_SKIN, blocking BSP_BLOCK_DEFAULT.
BSP_API bsp_trace_options bsp_default_trace_options(void);

/// Exact sweep of a point through hull h (for a box hull: the box's origin).
BSP_API bsp_trace bsp_trace_line(const bsp_model *m, const bsp_hull *h,
                                 const float start[3], const float end[3]);
/// bsp_trace_line with a skin and blocking mask (opt NULL = defaults).
BSP_API bsp_trace bsp_trace_line_ex(const bsp_model *m, const bsp_hull *h, const float start[3],
                                    const float end[3], const bsp_trace_options *opt);
/// Sweeps the box [mins,maxs] (origin-relative) from start to end against
/// the hull compiled for exactly that box; status BSP_ERR_NO_HULL if none,
/// BSP_ERR_RANGE for a submodel out of range, BSP_ERR_ARGUMENT for mins >
/// maxs. A box matching the hull's only within bsp_model_hull_for_box's
/// tolerance is placed with its mins corner on the hull box's (Quake's
/// SV_HullForEntity offset). start, end, and the result's end and plane are
/// in the submodel's frame.
BSP_API bsp_trace bsp_trace_box(const bsp_model *m, int submodel, const float mins[3],
                                const float maxs[3], const float start[3], const float end[3]);

#define BSP_BISECT_MAX_DEPTH 64

typedef struct bsp_bisect_result {
    int status;     /* BSP_OK or an error as bsp_trace (max_depth outside 0..64: _RANGE) */
    int hit;        /* the end probe found solid */
    float fraction; /* last free fraction: 1 when the end is free, else the free side of the
                       boundary found (0 if every probe was solid) */
    float end[3];   /* the point at fraction, exactly as probed (start at fraction 0) */
    int probes;     /* contents queries made: 1 + the midpoints probed */
} bsp_bisect_result;

/// FAQ 1.14's midpoint bisection: probes the end; when it is solid, halves
/// the interval between the last free point (the start, not probed: a body
/// is there) and the first solid one, up to max_depth times. end is never in
/// solid, save at fraction 0, where it is the start. Approximate: when the
/// end is free it reports no hit, missing any wall crossed in between; when
/// it is solid it finds a free/solid boundary within 2^-max_depth of the
/// segment, not necessarily the first one (a wall thinner than the probe
/// spacing before it is missed).
BSP_API bsp_bisect_result bsp_bisect(const bsp_model *m, const bsp_hull *h,
                                     const float start[3], const float end[3], int max_depth);

/* ---- motion ------------------------------------------------------------------ */

#define BSP_MOVE_MAX_PLANES 8
#define BSP_MOVE_MAX_BUMPS 64

typedef struct bsp_move_options {
    int max_bumps;       /* sweeps per move, 1..BSP_MOVE_MAX_BUMPS (Quake: 4) */
    float restitution;   /* 0 slide, 1 perfect bounce; 0..1 */
    float skin;          /* distance kept from planes, 0..BSP_SKIN_MAX, default BSP_SKIN */
    float stop_speed;    /* |v| below which the body stops, 0 = never */
} bsp_move_options;

/// max_bumps 4, restitution 0, skin BSP_SKIN, stop_speed 0.
BSP_API bsp_move_options bsp_default_move_options(void);
/// BSP_OK when every field of opt is in range (NULL: the defaults, which
/// are); else BSP_ERR_RANGE with err (may be NULL) naming the first field
/// out of range and its value. bsp_move refuses what this refuses.
BSP_API int bsp_move_check_options(const bsp_move_options *opt, bsp_error *err);

typedef struct bsp_move_result {
    int status;              /* BSP_OK or an error as bsp_trace (bad dt/options: _RANGE) */
    float end[3];            /* final position, never inside solid */
    float velocity[3];       /* velocity after clipping/bouncing */
    float first_impact;      /* time (s, 0..dt) of first contact; dt if none */
    int num_planes;          /* distinct planes touched, up to BSP_MOVE_MAX_PLANES */
    bsp_plane planes[BSP_MOVE_MAX_PLANES]; /* in order of first touch, normals out of solid */
    int start_solid;         /* started inside solid: not moved */
    int blocked;             /* stopped (velocity zero) against three or more planes */
} bsp_move_result;

/// Advances P(t) = pos + vel t over dt against hull h with sliding or
/// bouncing (opt NULL = defaults). Each contact clips the velocity against
/// the plane: v -= (1 + max(restitution, 1/1024)) (v.n) n, the extra 1/1024
/// keeping a sliding body off the plane. When that clip goes into another
/// plane touched in this move, the body follows the crease of two planes
/// (v projected on their cross product); if no crease is free either, or a
/// slide turns the velocity against its starting direction, it stops.
/// Errors (NULL, NaN/Inf, dt < 0, options out of range) leave end = pos and
/// velocity = vel as given; a step that would leave +-BSP_MAX_COORD stops
/// at the last free point with status BSP_ERR_RANGE.
BSP_API bsp_move_result bsp_move(const bsp_model *m, const bsp_hull *h, const float pos[3],
                                 const float vel[3], float dt, const bsp_move_options *opt);

/* ---- dynamic objects (world) ---------------------------------------------- */

typedef struct bsp_world bsp_world; /* opaque */

/// A world over hull h of m's submodel 0 (m must outlive it).
BSP_API bsp_world *bsp_world_create(const bsp_model *m, const bsp_hull *h, bsp_error *err);
/// Drops every object of the last frame, O(1).
BSP_API void bsp_world_begin_frame(bsp_world *w);
/// Inserts an object for this frame; BSP_OK or an error status.
BSP_API int bsp_world_insert(bsp_world *w, uint32_t id, const float center[3], float radius);
BSP_API void bsp_world_free(bsp_world *w);

/*
 * A world is the static hull plus, for one frame, a set of spheres
 * ("objects") and placed submodels. bsp_world_insert descends the static
 * tree with the object's center to one leaf (its home leaf); where the
 * sphere crosses a partition plane on the way it is also referenced in the
 * leaves it reaches on the other side, so the region queries below never
 * miss an overlap. Objects are spheres; two overlap when the distance of
 * their centers is at most the sum of their radii (touching counts).
 *
 * Leaf ids: a leaf is a child slot, id = node_index * 2 + side (0 front,
 * 1 back), node_index into bsp_model_nodes(); a hull whose root is < 0 has
 * the single leaf -1.
 *
 * Memory: insert and set_submodel grow the world's arrays amortised (by
 * doubling) and never shrink them, so after a warm-up frame of the same
 * size a frame allocates nothing. The queries (pairs, query_sphere, trace,
 * point_contents, draw_order, get_object, get_info) take a const world,
 * allocate nothing, use only the caller's stack and out arrays, and may run
 * on many threads at once, but not concurrently with begin_frame, insert
 * or set_submodel on the same world. Every result is deterministic: the
 * same calls in the same order give the same output in the same order.
 * Coordinates are handled exactly within +-65536 map units.
 */

#define BSP_WORLD_NO_ID 0xFFFFFFFFu        /* reserved: no object (insert refuses it) */
#define BSP_WORLD_OBJECT_IN_SOLID 1u       /* the center lies in a SOLID leaf */
#define BSP_WORLD_OBJECT_STRADDLES 2u      /* the sphere is referenced in more than one leaf */

/// Count of a query that writes into a caller array out[cap].
typedef struct bsp_world_count {
    int status;     /* BSP_OK, or BSP_ERR_ARGUMENT (NULL world/input, or out NULL
                       with cap > 0), BSP_ERR_NONFINITE, BSP_ERR_RANGE (radius < 0);
                       on error total = written = 0 */
    size_t total;   /* items found, also when more than cap */
    size_t written; /* items written to out: min(total, cap), the first ones */
} bsp_world_count;

/// Two overlapping objects, by id; a was inserted before b this frame.
typedef struct bsp_world_pair {
    uint32_t a;
    uint32_t b;
} bsp_world_pair;

/// One object of this frame, as inserted (bsp_world_get_object).
typedef struct bsp_world_object {
    int status;         /* BSP_OK, or BSP_ERR_ARGUMENT / BSP_ERR_RANGE (no such index);
                           then every other field is zero */
    uint32_t id;        /* as passed to bsp_world_insert */
    float center[3];    /* map units */
    float radius;       /* map units */
    int32_t leaf;       /* home leaf id: the leaf the center descends to */
    int contents;       /* contents of the home leaf (BSP_CONTENTS_*) */
    uint32_t flags;     /* BSP_WORLD_OBJECT_* */
    uint32_t num_leaves; /* leaves referencing the object: 1 + straddle references */
} bsp_world_object;

/// Sizes of a world (bsp_world_get_info).
typedef struct bsp_world_info {
    uint32_t frame;            /* frames begun since create */
    size_t num_objects;        /* objects inserted this frame */
    size_t num_references;     /* leaf references this frame (>= num_objects) */
    size_t num_leaves_used;    /* distinct leaves referenced this frame */
    size_t num_leaves;         /* leaves of the world hull */
    size_t num_submodels_placed; /* submodels placed this frame */
    size_t bytes;              /* bytes the world holds; grows, never shrinks */
} bsp_world_info;

/// What a world trace hit (bsp_world_trace_result.hit).
#define BSP_WORLD_HIT_NONE 0     /* nothing: fraction 1 */
#define BSP_WORLD_HIT_STATIC 1   /* the static hull (submodel 0) */
#define BSP_WORLD_HIT_SUBMODEL 2 /* a submodel placed this frame */
#define BSP_WORLD_HIT_OBJECT 3   /* an object's sphere */

/// First hit of a world trace.
typedef struct bsp_world_trace_result {
    bsp_trace trace;    /* as bsp_trace_line, in world coordinates, for the first hit:
                           status, fraction, end, plane (normal out of what was hit),
                           contents (SOLID for an object), start_solid / all_solid
                           OR-ed over everything the segment starts / stays in */
    int hit;            /* BSP_WORLD_HIT_* */
    int submodel;       /* 0 for the static hull, the submodel for _SUBMODEL, else -1 */
    uint32_t object_id; /* id of the object hit, else BSP_WORLD_NO_ID */
    uint32_t object;    /* its insertion index this frame, else BSP_WORLD_NO_ID */
} bsp_world_trace_result;

/// Kinds of bsp_draw_item.
#define BSP_DRAW_LEAF 0   /* a leaf of the static tree */
#define BSP_DRAW_OBJECT 1 /* an object, drawn after its home leaf */

/// One step of a back-to-front draw order.
typedef struct bsp_draw_item {
    int kind;          /* BSP_DRAW_LEAF or BSP_DRAW_OBJECT */
    int32_t leaf;      /* the leaf id; for an object its home leaf */
    int contents;      /* contents of that leaf: EMPTY, SOLID, ... */
    uint32_t id;       /* object: its id; leaf: BSP_WORLD_NO_ID */
    uint32_t object;   /* object: insertion index this frame; leaf: BSP_WORLD_NO_ID */
    float power;       /* object: |center - eye|^2 - radius^2, the square of the tangent
                          length from the eye (< 0 with the eye inside); the objects of
                          a leaf are drawn in decreasing power; leaf: 0 */
} bsp_draw_item;

/// Inserts n objects, object i being (ids[i], centers[3i..3i+2], radii[i]),
/// exactly as n calls of bsp_world_insert in that order would, but walks
/// several centers down the tree at once. Stops at the first object that
/// is refused: returns its status, objects before it stay inserted;
/// *inserted (may be NULL) gets how many were.
BSP_API int bsp_world_insert_many(bsp_world *w, const uint32_t *ids, const float *centers,
                                  const float *radii, size_t n, size_t *inserted);
/// The object inserted index-th (0-based) this frame.
BSP_API bsp_world_object bsp_world_get_object(const bsp_world *w, size_t index);
/// Counts and bytes of the world as of now.
BSP_API bsp_world_info bsp_world_get_info(const bsp_world *w);
/// Every pair of this frame's objects whose spheres overlap, each pair once,
/// grouped by the leaf where they meet (leaves in the order this frame
/// first reached them); within a leaf in insertion order, or for a leaf
/// holding many objects slab by slab along its longest axis.
BSP_API bsp_world_count bsp_world_pairs(const bsp_world *w, bsp_world_pair *out, size_t cap);
/// Ids of the objects whose spheres overlap the sphere (center, radius),
/// each once, in the order of a front-first walk of the leaves it reaches.
BSP_API bsp_world_count bsp_world_query_sphere(const bsp_world *w, const float center[3], float radius,
                                               uint32_t *out, size_t cap);
/// Places submodel (1..num_submodels-1) at origin (map units) for this
/// frame: it then takes part in bsp_world_trace and bsp_world_point_contents
/// through the hull with the world hull's index. Placing it again moves it.
BSP_API int bsp_world_set_submodel(bsp_world *w, int submodel, const float origin[3]);
/// Strongest contents at p over the static hull and the placed submodels
/// (objects do not count). NULL or non-finite p give BSP_CONTENTS_SOLID.
BSP_API int bsp_world_point_contents(const bsp_world *w, const float p[3]);
/// First hit of a sphere of `radius` swept from start to end against the
/// objects (sphere against sphere) and of the hull's origin against the
/// static hull and the placed submodels (their hull already holds the box;
/// radius does not apply to them). Objects with id ignore_id are skipped
/// (BSP_WORLD_NO_ID skips none). Ties go to the static hull, then the
/// submodels in ascending order, then objects in insertion order. A hit's
/// end is free of the static hull and every placed submodel: where it is
/// not (an object met inside the solid the segment starts in, a submodel's
/// end rounded on its way to world coordinates) it is pulled back along the
/// segment, to the start at fraction 0 if nothing before it is free.
BSP_API bsp_world_trace_result bsp_world_trace(const bsp_world *w, const float start[3],
                                               const float end[3], float radius, uint32_t ignore_id);
/// Back-to-front (painter's) order from eye (FAQ 1.10 with 1.15): every
/// leaf of the static tree, each followed by the objects whose center lies
/// in it, farther first (decreasing power; for points, farther centers).
/// total = leaves + objects. An object is placed by its center, so one
/// whose sphere crosses a partition plane may be misordered against what
/// lies beyond that plane (FAQ 1.15's caveat; those carry
/// BSP_WORLD_OBJECT_STRADDLES). Leaf ids are the world hull's: over the
/// point hull they are those of bsp_faces_in_leaf, whose faces are drawn
/// at their leaf's item. Placed submodels are not in the order.
BSP_API bsp_world_count bsp_world_draw_order(const bsp_world *w, const float eye[3], bsp_draw_item *out,
                                             size_t cap);

/* ---- entities ---------------------------------------------------------------- */

/*
 * The level's entity list as the .map wrote it: entity 0 is worldspawn;
 * each entity has key/value pairs in file order (a key may repeat: the
 * last one counts, as in the Quake engine) and owns a submodel when it is
 * a brush entity with collision (worldspawn and func_group: 0; func_door
 * ...: 1..n; -1 none). Empty (0 entities) when the model was compiled with
 * store_entities 0. Strings are NUL-terminated and live as long as the model.
 */

/// Entities in the model.
BSP_API int bsp_model_num_entities(const bsp_model *m);
/// Value of key in entity (the last pair with that key), NULL when the
/// entity has no such key or is out of range. Keys compare exactly.
BSP_API const char *bsp_entity_value(const bsp_model *m, int entity, const char *key);
/// The first entity at index >= start whose key has exactly this value
/// (bsp_entity_value), -1 when none: bsp_entity_find(m, 0, "classname",
/// "info_player_start"); continue from the result + 1.
BSP_API int bsp_entity_find(const bsp_model *m, int start, const char *key, const char *value);
/// Pairs of entity (0 when out of range); pair i's key and value in *key
/// and *value (either may be NULL) by bsp_entity_pair, which returns BSP_OK
/// or BSP_ERR_RANGE (then both are NULL).
BSP_API int bsp_entity_num_pairs(const bsp_model *m, int entity);
BSP_API int bsp_entity_pair(const bsp_model *m, int entity, int i, const char **key, const char **value);
/// The submodel an entity owns (0 world, 1..n brush entities), -1 none
/// or out of range.
BSP_API int bsp_entity_submodel(const bsp_model *m, int entity);
/// The entity owning submodel (1..n: its brush entity; 0: worldspawn),
/// -1 when none or out of range.
BSP_API int bsp_model_submodel_entity(const bsp_model *m, int submodel);

/* ---- visible faces (for drawing) --------------------------------------------- */

/*
 * The faces a renderer draws: the outside surface of the union of each
 * submodel's brushes (FAQ 1.13). Every brush side is clipped by the other
 * brushes of its submodel: the part inside a solid (or sky) brush is
 * hidden, a liquid brush hides only the faces of other liquid brushes, so
 * walls under water stay and the water's surface is kept, marked with its
 * contents. Two faces touching back to back are both removed; of two
 * coplanar faces pointing the same way the later brush's is kept. In the
 * world (submodel 0), faces that look into the void outside a sealed level
 * are dropped as qbsp does; a level that encloses nothing, or whose point
 * entities stand in that void (a leak), keeps them. Each remaining fragment
 * is pushed down the submodel's point hull, split by the node planes, and
 * attached to the leaf in front of it: the non-solid leaf it faces.
 */

/// One convex face; vertices counter-clockwise seen from the front.
typedef struct bsp_face {
    int32_t leaf;          /* point-hull leaf in front: node_index*2+side, -1 single-leaf hull */
    int32_t submodel;      /* 0 world, 1..n brush entities (in the submodel's own frame) */
    int32_t contents;      /* contents of the brush the face lies on (SOLID, WATER, ...) */
    int32_t leaf_contents; /* contents of that leaf (EMPTY, WATER, ...) */
    float normal[3];       /* unit, out of the brush, into the leaf */
    float dist;            /* plane: dot(normal, p) = dist */
    uint32_t first_vertex; /* into bsp_face_set.vertices, xyz each */
    uint32_t num_vertices; /* >= 3 */
} bsp_face;

/// Faces sorted by (submodel, leaf), so that a leaf's faces are contiguous.
/// bsp_model_faces gives the set a model holds; the arrays live as long
/// as the model.
typedef struct bsp_face_set {
    const bsp_face *faces;
    size_t num_faces;
    const float *vertices; /* [num_vertices][3] */
    size_t num_vertices;
    int outside_removed;   /* the world was found sealed and its outside faces dropped */
    int dropped;           /* fragments that fell into solid leaves (slivers) */
} bsp_face_set;

/// The visible faces the model holds (never NULL for a model: num_faces
/// 0 when it was compiled with store_faces 0); NULL for a NULL model.
BSP_API const bsp_face_set *bsp_model_faces(const bsp_model *m);
/// The faces attached to leaf of submodel (count in *count, 0 if none).
BSP_API const bsp_face *bsp_faces_in_leaf(const bsp_face_set *s, int submodel, int32_t leaf, size_t *count);

#ifdef __cplusplus
}
#endif

#endif
