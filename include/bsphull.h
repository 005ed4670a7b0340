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
    BSP_ERR_DUPLICATE,   /* an id already inserted into the world this frame */
    BSP_ERR_BRUSH,       /* .bsph: bad collision brush or brush side */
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

/// Reads and fully validates a .bsph file.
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
    int mixed_contents_brushes; /* brushes whose sides disagree on contents (the
                                   compile option contents_rule decided) */
    int num_entities;    /* bsp_model_num_entities */
    size_t num_faces;    /* bsp_model_faces(m)->num_faces */
    int num_brushes;     /* collision brushes kept for sweeps of any box (bsp_trace_box) */
    size_t bytes;        /* size of the model's single allocation */
} bsp_model_info;

BSP_API bsp_model_info bsp_model_get_info(const bsp_model *m);
/// Read-only views of the flat arrays (valid while m lives).
BSP_API const bsp_plane *bsp_model_planes(const bsp_model *m);
BSP_API const bsp_node *bsp_model_nodes(const bsp_model *m);
/// Bounds of a submodel's brushes (point hull), in its own frame.
BSP_API int bsp_model_submodel_bounds(const bsp_model *m, int submodel, float mins[3], float maxs[3]);
/// A brush entity's origin: the centre of the bounds of its first brush
/// textured `origin` (ericw-tools' qbsp: rotating entities), (0,0,0) without
/// one. Its brushes are compiled relative to it, so the game places the
/// submodel at the entity's position. BSP_OK, BSP_ERR_ARGUMENT (NULL) or
/// BSP_ERR_RANGE (submodel).
BSP_API int bsp_model_submodel_origin(const bsp_model *m, int submodel, float origin[3]);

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

/* How bsp_trace_box_ex sweeps a box no hull was compiled for (a box with
 * a hull always takes it). */
#define BSP_BOX_EXACT 0          /* against the collision brushes, exactly (Quake 3's way) */
#define BSP_BOX_NEAREST_LARGER 1 /* through the smallest compiled hull whose box holds it, its mins
                                    corner on the box's (Quake's SV_HullForEntity) */

typedef struct bsp_trace_options {
    float skin;        /* distance kept from the hit plane, 0..BSP_SKIN_MAX */
    uint32_t blocking; /* BSP_CONTENTS_BIT()s of the contents that stop the sweep */
    int box_hulls;     /* BSP_BOX_EXACT or BSP_BOX_NEAREST_LARGER (box sweeps only) */
} bsp_trace_options;

/// skin BSP_SKIN, blocking BSP_BLOCK_DEFAULT, box_hulls BSP_BOX_EXACT.
BSP_API bsp_trace_options bsp_default_trace_options(void);

/// Exact sweep of a point through hull h (for a box hull: the box's origin).
BSP_API bsp_trace bsp_trace_line(const bsp_model *m, const bsp_hull *h,
                                 const float start[3], const float end[3]);
/// bsp_trace_line with a skin and blocking mask (opt NULL = defaults).
BSP_API bsp_trace bsp_trace_line_ex(const bsp_model *m, const bsp_hull *h, const float start[3],
                                    const float end[3], const bsp_trace_options *opt);
/// n sweeps, start i at starts[3i..3i+2] and its end at ends[3i..3i+2]:
/// out[i] is bsp_trace_line(m, h, start i, end i) bit for bit, statuses
/// included (NULL starts or ends: every out[i] BSP_ERR_ARGUMENT); walks
/// several segments at once. Nothing happens when out is NULL.
BSP_API void bsp_trace_line_many(const bsp_model *m, const bsp_hull *h, const float *starts,
                                 const float *ends, size_t n, bsp_trace *out);
/// Sweeps the box [mins,maxs] (origin-relative) from start to end, with
/// bsp_trace_line's result rules. Through the hull compiled for that box
/// when there is one (bsp_model_hull_for_box; a box matching only within
/// its tolerance is placed with its mins corner on the hull box's, Quake's
/// SV_HullForEntity offset); else exactly against the submodel's collision
/// brushes (bsp_compile_options.store_brushes). BSP_ERR_NO_HULL when there
/// is neither (a Quake 1 .bsp import keeps no brushes), BSP_ERR_RANGE for a
/// submodel out of range or a coordinate beyond BSP_MAX_COORD,
/// BSP_ERR_ARGUMENT for mins > maxs. start, end, and the result's end and
/// plane are in the submodel's frame.
/// Cost, measured by make bench on E1M1 (one core; README, "Any box
/// size"): the player box through its hull 7.4-7.7 M sweeps/s short (1-40
/// units) and 1.8-2.0 M/s across the level; boxes from 8x8x8 to the
/// player's over the brushes 3.5-4.5 and 0.70-0.87 M/s (2-4x slower); with
/// BSP_BOX_NEAREST_LARGER 5.7-6.0 and 1.5-1.6 M/s.
BSP_API bsp_trace bsp_trace_box(const bsp_model *m, int submodel, const float mins[3],
                                const float maxs[3], const float start[3], const float end[3]);
/// bsp_trace_box with a skin, a blocking mask and, for a box without its
/// own hull, box_hulls: BSP_BOX_EXACT (the brushes, as above) or
/// BSP_BOX_NEAREST_LARGER, Quake's behaviour: the smallest compiled hull
/// whose box holds this one (within bsp_model_hull_for_box's tolerance),
/// its mins corner on the box's, so the box collides as that larger one
/// (the cost of a compiled hull's sweep; BSP_ERR_NO_HULL when no hull is
/// large enough). The brush sweep's planes are the brushes' sides, axial
/// planes and edge bevels moved out by the box's support (Quake 3's
/// CM_TraceThroughBrush), so its result is the exact sum of brush and box;
/// its hit plane is that moved plane, contents SOLID (box hulls' contents:
/// sky and clip are solid there, liquids absent). opt NULL = defaults;
/// box_hulls outside the two values: BSP_ERR_RANGE.
BSP_API bsp_trace bsp_trace_box_ex(const bsp_model *m, int submodel, const float mins[3],
                                   const float maxs[3], const float start[3], const float end[3],
                                   const bsp_trace_options *opt);
/// n box sweeps, as bsp_trace_line_many: out[i] is bsp_trace_box(m,
/// submodel, mins, maxs, start i, end i) bit for bit; several at once when
/// the box is its hull's own (no offset), one by one otherwise.
BSP_API void bsp_trace_box_many(const bsp_model *m, int submodel, const float mins[3],
                                const float maxs[3], const float *starts, const float *ends, size_t n,
                                bsp_trace *out);
/// Sweeps a sphere of `radius` (map units, 0..BSP_MAX_COORD) centred on
/// start->end through hull h (usually the point hull; over a box hull the
/// shape is that box grown by the sphere). Quake 3's sphere trace: every
/// plane bounding a blocking leaf is moved out by radius at query time, so
/// the centre stays radius off every face, exactly; at a convex edge or
/// corner the stop is up to radius*(sqrt(2)-1) or radius*(sqrt(3)-1)
/// early (never late: the sphere never overlaps solid), and on a level of
/// axis-aligned boxes the result is that of the cube [-radius, radius]^3.
/// The hit plane is the moved plane (normal out of the solid), the result
/// fields as bsp_trace_line's (opt NULL = defaults); radius 0 is a point.
/// Costs about one bsp_trace_line per leaf the grown segment reaches.
BSP_API bsp_trace bsp_trace_sphere(const bsp_model *m, const bsp_hull *h, const float start[3],
                                   const float end[3], float radius,
                                   const bsp_trace_options *opt);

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
/// Inserts a sphere object for this frame; BSP_OK or an error status
/// (BSP_ERR_DUPLICATE when id is already in this frame: nothing changes).
BSP_API int bsp_world_insert(bsp_world *w, uint32_t id, const float center[3], float radius);
/// Inserts an axis-aligned box object [mins, maxs] (world coordinates) for
/// this frame; as bsp_world_insert (mins > maxs: BSP_ERR_RANGE).
BSP_API int bsp_world_insert_box(bsp_world *w, uint32_t id, const float mins[3], const float maxs[3]);
BSP_API void bsp_world_free(bsp_world *w);

/*
 * A world is the static hull plus, for one frame, a set of spheres and
 * axis-aligned boxes ("objects") and placed submodels. The hull given to
 * bsp_world_create only partitions the objects (any hull of submodel 0
 * will do; the point hull is the natural one): the queries that sweep
 * (bsp_world_trace_shape, bsp_world_move) name their own shape, and one
 * world serves every hull the model has. Ids are unique within a frame.
 * The world keeps its objects in cells: bsp_world_create cuts the static
 * tree at the topmost nodes whose region is at most 2,048 units across
 * (and the leaves above them), each such subtree or leaf a cell.
 * bsp_world_insert references an object in every cell its sphere reaches
 * (a box as its bounding sphere), so the region queries below never miss
 * an overlap; most objects reach one cell and find it in a lookup grid
 * without walking the tree. An object's home leaf, the leaf its center
 * descends to, and the leaves it reaches are found below its cell when
 * asked for (bsp_world_get_object, bsp_world_draw_order). A cell of more
 * than 32 objects is indexed: its objects in levels by radius (each
 * within a factor of 4 of the cell's largest / 4^k), each level in a grid
 * of cubes twice its own largest radius wide (dense over the level's
 * centers, or hashed when they are few and far apart), so that pairs,
 * sphere queries and traces in a crowded cell look at the objects near
 * them only. Two objects overlap when their shapes share a point
 * (touching counts): spheres by the distance of their centers, a box
 * exactly.
 *
 * Leaf ids: a leaf is a child slot, id = node_index * 2 + side (0 front,
 * 1 back), node_index into bsp_model_nodes(); a hull whose root is < 0 has
 * the single leaf -1.
 *
 * Memory: insert and set_submodel grow the world's arrays amortised (by
 * doubling) and never shrink them, so after a warm-up frame of the same
 * size a frame allocates nothing. Once a frame holds more than 32 cell
 * references, insert also reserves the crowded cells' index (about 52
 * bytes per reference) and the draw order's list (4 bytes per object;
 * create allocates 4 bytes per leaf slot for it). The queries (pairs,
 * query_sphere, trace, point_contents, draw_order, get_object, get_info)
 * take a const world, allocate nothing, use only the caller's stack and
 * out arrays, and may run on many threads at once, but not concurrently
 * with begin_frame, insert or set_submodel on the same world
 * (bsp_world_pairs uses up to 64 KB of the caller's stack for a crowded
 * cell). The first query after a change of the frame's objects that needs
 * an index (pairs with a cell of more than 2,048 objects, query_sphere,
 * trace, draw_order) builds it, in O(objects), in the reserved memory;
 * other threads asking at the same time wait for it. Every result is
 * deterministic: the same calls in the same order give the same output in
 * the same order.
 * Coordinates are handled exactly within +-65536 map units.
 */

#define BSP_WORLD_NO_ID 0xFFFFFFFFu        /* reserved: no object (insert refuses it) */
#define BSP_WORLD_OBJECT_IN_SOLID 1u       /* the center lies in a SOLID leaf */
#define BSP_WORLD_OBJECT_STRADDLES 2u      /* the sphere reaches more than one leaf */
#define BSP_WORLD_OBJECT_BOX 4u            /* a box (bsp_world_insert_box), not a sphere */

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
    float center[3];    /* map units; a box's center */
    float radius;       /* map units; 0 for a box */
    float half_extents[3]; /* a box's half size (covering [mins, maxs]); 0 for a sphere */
    int32_t leaf;       /* home leaf id: the leaf the center descends to */
    int contents;       /* contents of the home leaf (BSP_CONTENTS_*) */
    uint32_t flags;     /* BSP_WORLD_OBJECT_* */
    uint32_t num_leaves; /* leaves its sphere reaches (home leaf included) */
} bsp_world_object;

/// Sizes of a world (bsp_world_get_info).
typedef struct bsp_world_info {
    uint32_t frame;            /* frames begun since create */
    size_t num_objects;        /* objects inserted this frame */
    size_t num_references;     /* cell references this frame (>= num_objects) */
    size_t num_cells_used;     /* distinct cells referenced this frame */
    size_t num_cells;          /* object cells of the world (see below) */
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
/// Every pair of this frame's objects whose shapes overlap, each pair once,
/// grouped by the cell where they meet (the lowest cell both reach; cells
/// in the order this frame first reached them). Within a cell: for up to
/// 24 objects in insertion order; up to 128 in sweep order along the axis
/// its centers spread most (by the low end of each sphere's extent on it,
/// ties in insertion order); up to 2,048 in the order of a grid of cubes
/// over the cell (cube by cube, x fastest, then y, z; in a cube the
/// objects in insertion order, each with the cubes after it); up to 16,384
/// the same over slabs of the cell along its widest spread, one run of
/// slabs after the other, unless a slab and the next hold more than 2,048
/// objects; those and larger cells in the order of the cell's index:
/// level by level (largest radii first), in a
/// level cube by cube in bucket order (a dense level: x fastest, then y,
/// z; a hashed one: by hash, then cube), each cube with itself and then
/// with its neighbours after it, then each object of the level with the
/// cubes of the larger levels its sphere reaches, in the same order.
BSP_API bsp_world_count bsp_world_pairs(const bsp_world *w, bsp_world_pair *out, size_t cap);
/// Ids of the objects whose shapes overlap the sphere (center, radius),
/// each once, in the order of a front-first walk of the cells it reaches
/// (in a cell of up to 32 objects in insertion order, in an indexed one
/// level by level, the cubes the sphere reaches z, y, x ascending, in a
/// cube insertion order; in a hashed level that the sphere's cubes
/// outnumber, the level's bucket order; an object in several cells is
/// reported in the lowest the sphere reaches).
BSP_API bsp_world_count bsp_world_query_sphere(const bsp_world *w, const float center[3], float radius,
                                               uint32_t *out, size_t cap);
/// Places submodel (1..num_submodels-1) at origin (map units) for this
/// frame: it then takes part in bsp_world_trace and bsp_world_point_contents
/// through the hull with the world hull's index. Placing it again moves it.
BSP_API int bsp_world_set_submodel(bsp_world *w, int submodel, const float origin[3]);
/// How a submodel takes part in a world (bsp_world_set_collision).
#define BSP_COLLIDE_SOLID 0 /* blocks sweeps and moves, counts in point contents (doors, plats) */
#define BSP_COLLIDE_TOUCH 1 /* blocks nothing; reported by bsp_world_touch (trigger_*) */
#define BSP_COLLIDE_NONE 2  /* ignored by every query (func_illusionary) */

/// Sets how submodel (1..num_submodels-1) collides from now on, kept
/// across frames. A new world takes each submodel's class from its
/// entity's classname as Quake's solid types do: trigger_* TOUCH
/// (SOLID_TRIGGER), func_illusionary NONE (SOLID_NOT), any other SOLID
/// (SOLID_BSP: doors, plats, trains, buttons); SOLID when the model has no
/// entity list. BSP_ERR_RANGE for a submodel or class out of range.
BSP_API int bsp_world_set_collision(bsp_world *w, int submodel, int collision);
/// The submodel's BSP_COLLIDE_* class, -1 when out of range or w NULL.
BSP_API int bsp_world_get_collision(const bsp_world *w, int submodel);
/// Strongest contents at p over the static hull and the placed solid
/// submodels (objects do not count). NULL or non-finite p give
/// BSP_CONTENTS_SOLID.
BSP_API int bsp_world_point_contents(const bsp_world *w, const float p[3]);
/// The shape a world query sweeps: the box [mins, maxs] around the origin
/// grown by radius. A box the model has a hull for (bsp_model_hull_for_box;
/// all zero: the point hull) goes through that hull in the level and every
/// submodel; any other box is swept against their collision brushes,
/// exactly, as bsp_trace_box does (a crouching player, a grenade). Such a
/// box with a radius, or on a model without brushes (a Quake 1 import,
/// store_brushes 0): BSP_ERR_NO_HULL. radius 0 and a zero box: a point.
typedef struct bsp_world_shape {
    float mins[3], maxs[3]; /* origin-relative box, map units */
    float radius;           /* >= 0, map units */
} bsp_world_shape;

/// First hit of the shape swept from start to end (origin positions)
/// against the static hull, the placed solid submodels (through the hull
/// of the shape's box; a radius sweeps that hull as bsp_trace_sphere) and
/// the objects (exactly: box or sphere against box or sphere; an object the
/// segment starts in and leaves does not block, as a hull's starting
/// solid, but sets start_solid; one it stays in gives all_solid). Objects with
/// id ignore_id are skipped (BSP_WORLD_NO_ID skips none). Ties go to the
/// static hull, then the submodels in ascending order, then objects in
/// insertion order. opt: skin and blocking mask (NULL = defaults; the mask
/// applies to hulls, objects always block). Errors as bsp_trace (fraction
/// 0, end = start), BSP_ERR_NO_HULL as bsp_world_shape says. A hit's end
/// is free of the static hull and every placed solid submodel: where it is
/// not (an object met inside the solid the segment starts in, a submodel's
/// end rounded on its way to world coordinates) it is pulled back along the
/// segment, to the start at fraction 0 if nothing before it is free.
BSP_API bsp_world_trace_result bsp_world_trace_shape(const bsp_world *w, const bsp_world_shape *shape,
                                             const float start[3], const float end[3],
                                             uint32_t ignore_id, const bsp_trace_options *opt);
/// The placed BSP_COLLIDE_TOUCH submodels (triggers) that the shape at
/// origin overlaps this frame, in ascending order, into out[cap]: as Quake's
/// SV_TouchLinks, the position is tested, not the path to it (a trigger
/// thinner than a frame's step can be jumped). Errors as
/// bsp_world_trace_shape's in status.
BSP_API bsp_world_count bsp_world_touch(const bsp_world *w, const bsp_world_shape *shape,
                                        const float origin[3], int32_t *out, size_t cap);
/// bsp_world_trace_shape with the world hull's box grown by `radius`: for a
/// world over the point hull, a sphere of radius against everything.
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

/// One contact of bsp_world_move.
typedef struct bsp_world_contact {
    int hit;            /* BSP_WORLD_HIT_STATIC, _SUBMODEL or _OBJECT */
    int submodel;       /* 0 static, the submodel for _SUBMODEL, -1 for an object */
    uint32_t object_id; /* the object's id for _OBJECT, else BSP_WORLD_NO_ID */
    float time;         /* s into the move (0..dt) */
    bsp_plane plane;    /* plane touched, normal out of what was hit */
} bsp_world_contact;

typedef struct bsp_world_move_result {
    bsp_move_result move;  /* as bsp_move's, over everything the world holds */
    int num_contacts;      /* contacts in order, one per sweep that hit (<= max_bumps) */
    bsp_world_contact contacts[BSP_MOVE_MAX_BUMPS];
} bsp_world_move_result;

/// bsp_move for a shape (bsp_world_shape) against the static hull, the
/// placed solid submodels and this frame's objects together, with the same
/// slide / crease / corner / bounce rules, each sweep a
/// bsp_world_trace_shape (objects with ignore_id skipped: the mover's own).
/// Every contact is reported: what was hit, which submodel or object, the
/// plane and the time. Starting inside the level or a solid submodel: not
/// moved (start_solid). Starting inside objects: moves; a sweep ignores an
/// object it starts in and leaves, and stops at once in one it stays in.
/// Errors as bsp_move's, plus BSP_ERR_NO_HULL as bsp_world_shape says.
BSP_API bsp_world_move_result bsp_world_move(const bsp_world *w, const bsp_world_shape *shape,
                                     const float pos[3], const float vel[3], float dt,
                                     uint32_t ignore_id, const bsp_move_options *opt);

/* ---- player controller -------------------------------------------------------- */

/*
 * A walking, jumping, swimming box with Quake's rules (WinQuake's
 * sv_phys.c SV_WalkMove / SV_CheckStuck / SV_CheckWater, Quake 3's
 * bg_pmove.c PM_GroundTrace / PM_StepSlideMove / PM_AirMove /
 * PM_WaterMove), swept against everything a world holds. The game owns
 * the state and calls bsp_controller_step once per frame:
 *
 *     bsp_controller_def def = bsp_default_controller_def();
 *     bsp_controller_state st = {0};  // set st.origin to the spawn point
 *     bsp_controller_input in = {{wish_x, wish_y, 0}, jump_pressed};
 *     bsp_controller_step(world, &def, &st, &in, 1.0f / 60);
 *
 * A frame: unstick (a box found in solid moves to the nearest free place
 * among nudges of 1, 2, 4, 8 units and step_height, z first), water level
 * from the point hull, ground (a sweep 0.25 units down hitting a plane
 * with normal z >= walkable_normal), jump (once per press, from the
 * ground; in water at waist level it swims up), friction, acceleration
 * (ground, air or water), gravity when not on the ground, then the world
 * slide move; when that was blocked on the ground by something steep, the
 * same move from step_height higher followed by a sweep down, kept when it
 * lands on walkable ground and goes farther (stairs). A slope steeper than
 * walkable_normal is not ground: the box slides down it and pushing into
 * it does not climb it. Deterministic: the same inputs give the same
 * state bit for bit. Cost: about 4 world sweeps a frame, 7 with a step.
 */
typedef struct bsp_controller_def {
    float mins[3], maxs[3];  /* the box (any: bsp_world_shape); default Quake's player -16,-16,-24..16,16,32 */
    float step_height;       /* highest step climbed, 18 (Quake's STEPSIZE); 0 none */
    float walkable_normal;   /* ground when normal z >= this, 0.7 (Quake 3's MIN_WALK_NORMAL) */
    float gravity;           /* units/s^2, 800 */
    float max_speed;         /* units/s, 320 */
    float accelerate;        /* on ground, 10 (sv_accelerate) */
    float air_accelerate;    /* in the air, 1 (Quake 3's pm_airaccelerate) */
    float water_accelerate;  /* in water, 4 */
    float friction;          /* on ground, 4 (sv_friction) */
    float water_friction;    /* in water, times the water level, 1 */
    float stop_speed;        /* friction acts as if at least this fast, 100 */
    float jump_speed;        /* upward speed of a jump, 270 */
    float eye_height;        /* above the origin, for water level 3, 22 */
    float swim_scale;        /* wished speed in water scaled by this, 0.7 */
    float sink_speed;        /* drift down in water without input, 60 */
    uint32_t object_id;      /* the player's own object in the world, skipped; BSP_WORLD_NO_ID none */
} bsp_controller_def;

/// The defaults above.
BSP_API bsp_controller_def bsp_default_controller_def(void);

/// The game's state of one controlled box; zero it, then set origin.
typedef struct bsp_controller_state {
    float origin[3];         /* map units */
    float velocity[3];       /* units/s */
    int on_ground;           /* standing on walkable ground */
    bsp_plane ground_plane;  /* the plane below (also when too steep), zero when none */
    int ground_hit;          /* BSP_WORLD_HIT_* of what is below, NONE when nothing */
    int ground_submodel;     /* submodel below (a plat), else -1 or 0 for the level */
    uint32_t ground_object;  /* object below, else BSP_WORLD_NO_ID */
    int water_level;         /* 0 dry, 1 feet, 2 waist, 3 eyes (Quake's waterlevel) */
    int water_contents;      /* WATER, SLIME or LAVA at the feet, else EMPTY */
    int jump_held;           /* jump was down last frame (a jump needs a new press) */
} bsp_controller_state;

/// One frame's input.
typedef struct bsp_controller_input {
    float wish[3];           /* wished velocity, units/s (world axes; z only used in water),
                                its length capped at max_speed */
    int jump;                /* jump button down */
} bsp_controller_input;

typedef struct bsp_controller_result {
    int status;              /* BSP_OK or an error (NULL: _ARGUMENT, NaN: _NONFINITE, dt outside
                                0..1 or a def out of range: _RANGE, a box without hull or brushes:
                                _NO_HULL); on error the state is unchanged */
    int stepped;             /* climbed a step this frame */
    int jumped;              /* left the ground by a jump */
    int unstuck;             /* started in solid and was moved out */
    int stuck;               /* started in solid with no free place near: not moved */
    int num_contacts;        /* contacts of the frame's move (bsp_world_move) */
    bsp_world_contact contacts[BSP_MOVE_MAX_BUMPS];
} bsp_controller_result;

/// Advances st by dt seconds (0..1) with input in, against w.
BSP_API bsp_controller_result bsp_controller_step(const bsp_world *w, const bsp_controller_def *def,
                                          bsp_controller_state *st, const bsp_controller_input *in,
                                          float dt);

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
