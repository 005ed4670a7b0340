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
 * with a message naming what and where. Programmer misuse (NULL model)
 * asserts in debug builds and returns an empty result in release builds.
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
    BSP_ERR_DEPTH,       /* .bsph: stored depth differs from the tree's */
    BSP_ERR_PLAYBACK,    /* demo playback file malformed */
    BSP_STATUS_COUNT
} bsp_status;

typedef struct bsp_error {
    int status;        /* bsp_status; BSP_OK on success */
    int line;          /* .map line (1-based) or 0 when not about text */
    char message[256]; /* human-readable, names what and where */
} bsp_error;

/// Short constant name of a status ("BSP_ERR_PARSE"); never NULL.
const char *bsp_status_name(int status);

/* ---- allocator ------------------------------------------------------------ */

typedef struct bsp_allocator {
    void *(*alloc)(size_t size, void *user); /* may return NULL */
    void (*free)(void *ptr, void *user);     /* ptr may be NULL */
    void *user;
} bsp_allocator;

/// Routes all of the library's allocations through `a` (NULL restores
/// malloc/free). Set it before creating any object; process-wide.
void bsp_set_allocator(const bsp_allocator *a);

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

/* ---- compiling ------------------------------------------------------------- */

#define BSP_MAX_HULLS 8

typedef struct bsp_compile_options {
    int num_hulls;                   /* 1..BSP_MAX_HULLS; hull 0 should be the point */
    float hull_mins[BSP_MAX_HULLS][3];
    float hull_maxs[BSP_MAX_HULLS][3];
    uint32_t seed;                   /* splitter sampling; same seed, same tree */
    int splitter_samples;            /* candidates scored per node; 0 = all */
    int verbose;                     /* print warnings to stderr */
} bsp_compile_options;

/// Point hull, Quake's player hull (-16,-16,-24)..(16,16,32) and Quake's
/// large hull (-32,-32,-24)..(32,32,64).
bsp_compile_options bsp_default_compile_options(void);

typedef struct bsp_model bsp_model; /* opaque; one allocation */

/// Compiles .map text. On failure returns NULL and fills err (line set for
/// syntax errors). Warnings (dropped degenerate brushes) are counted in the
/// model's info and printed when opt->verbose. opt NULL = defaults.
bsp_model *bsp_compile_map(const char *text, size_t len,
                           const bsp_compile_options *opt, bsp_error *err);

/// Writes the model to path via a temporary file and rename; on failure the
/// old file (if any) is untouched and no partial file is left.
int bsp_model_save(const bsp_model *m, const char *path, bsp_error *err);
/// Reads and fully validates a .bsph file.
bsp_model *bsp_model_load(const char *path, bsp_error *err);
/// Validates and copies a .bsph image from memory.
bsp_model *bsp_model_from_memory(const void *data, size_t size, bsp_error *err);
/// Serialises to a fresh buffer (free with bsp_free); returns its size or 0.
size_t bsp_model_to_memory(const bsp_model *m, void **out, bsp_error *err);
void bsp_model_free(bsp_model *m);
/// Frees memory returned by the library (bsp_model_to_memory).
void bsp_free(void *ptr);

typedef struct bsp_model_info {
    int num_submodels;
    int num_hulls;       /* per submodel */
    int num_planes;
    int num_nodes;
    int dropped_brushes; /* degenerate/unbounded brushes skipped at compile */
    size_t bytes;        /* size of the model's single allocation */
} bsp_model_info;

bsp_model_info bsp_model_get_info(const bsp_model *m);
/// Read-only views of the flat arrays (valid while m lives).
const bsp_plane *bsp_model_planes(const bsp_model *m);
const bsp_node *bsp_model_nodes(const bsp_model *m);
/// Bounds of a submodel's brushes (point hull), in its own frame.
int bsp_model_submodel_bounds(const bsp_model *m, int submodel, float mins[3], float maxs[3]);

/// Hull `hull` (0..num_hulls-1) of `submodel`; NULL when out of range.
const bsp_hull *bsp_model_hull(const bsp_model *m, int submodel, int hull);
/// The hull compiled for exactly this box (within 1e-3 per coordinate);
/// NULL when none was. A zero box gives the point hull.
const bsp_hull *bsp_model_hull_for_box(const bsp_model *m, int submodel,
                                       const float mins[3], const float maxs[3]);

/* ---- point queries ---------------------------------------------------------- */

/// Contents at p (BSP_CONTENTS_*); for box hulls "is the box at p blocked".
/// Points exactly on a plane go to the front side. Non-finite p or NULL
/// arguments give BSP_CONTENTS_SOLID.
int bsp_point_contents(const bsp_model *m, const bsp_hull *h, const float p[3]);
/// Contents of n points (xyz interleaved) into out[n]; same answers as
/// bsp_point_contents, walks several points at once.
void bsp_point_contents_many(const bsp_model *m, const bsp_hull *h,
                             const float *points, size_t n, int *out);

/* ---- sweeps ------------------------------------------------------------------ */

#define BSP_SKIN (1.0f / 32.0f) /* default distance kept from a hit plane */

typedef struct bsp_trace {
    int status;      /* BSP_OK, or BSP_ERR_NONFINITE / _ARGUMENT / _NO_HULL */
    float fraction;  /* 0..1 of start->end travelled; 1 = no hit */
    float end[3];    /* start + fraction*(end-start), backed off by the skin */
    bsp_plane plane; /* plane hit, normal pointing out of the solid; zero if none */
    int contents;    /* contents entered at the hit; EMPTY when no hit */
    int start_solid; /* start point is in solid */
    int all_solid;   /* the whole segment is in solid (fraction 0) */
} bsp_trace;

/// Exact sweep of a point through hull h (for a box hull: the box's origin).
bsp_trace bsp_trace_line(const bsp_model *m, const bsp_hull *h,
                         const float start[3], const float end[3]);
/// Sweeps the box [mins,maxs] (origin-relative) from start to end against
/// the hull compiled for exactly that box; status BSP_ERR_NO_HULL if none.
bsp_trace bsp_trace_box(const bsp_model *m, int submodel, const float mins[3],
                        const float maxs[3], const float start[3], const float end[3]);

typedef struct bsp_bisect_result {
    int status;     /* BSP_OK or an error as bsp_trace */
    int hit;        /* a probe found solid */
    float fraction; /* last probed free fraction (0 when start is solid) */
    int probes;     /* contents queries made */
} bsp_bisect_result;

/// FAQ 1.14's midpoint bisection: probes the end, then midpoints, to
/// max_depth halvings. Approximate: misses walls thinner than the probe spacing.
bsp_bisect_result bsp_bisect(const bsp_model *m, const bsp_hull *h,
                             const float start[3], const float end[3], int max_depth);

/* ---- motion ------------------------------------------------------------------ */

#define BSP_MOVE_MAX_PLANES 8

typedef struct bsp_move_options {
    int max_bumps;       /* sweeps per move (Quake: 4) */
    float restitution;   /* 0 slide, 1 perfect bounce */
    float skin;          /* distance kept from planes, default BSP_SKIN */
    float stop_speed;    /* |v| below which the body stops, 0 = never */
} bsp_move_options;

bsp_move_options bsp_default_move_options(void);

typedef struct bsp_move_result {
    int status;              /* BSP_OK or an error as bsp_trace */
    float end[3];            /* final position, never inside solid */
    float velocity[3];       /* velocity after clipping/bouncing */
    float first_impact;      /* time (s, 0..dt) of first contact; dt if none */
    int num_planes;          /* planes touched, up to BSP_MOVE_MAX_PLANES */
    bsp_plane planes[BSP_MOVE_MAX_PLANES];
    int start_solid;         /* started inside solid: not moved */
    int blocked;             /* stopped against three or more planes */
} bsp_move_result;

/// Advances P(t) = pos + vel t over dt against hull h with sliding or
/// bouncing (opt NULL = defaults).
bsp_move_result bsp_move(const bsp_model *m, const bsp_hull *h, const float pos[3],
                         const float vel[3], float dt, const bsp_move_options *opt);

/* ---- dynamic objects (world) ---------------------------------------------- */

typedef struct bsp_world bsp_world; /* opaque */

/// A world over hull h of m's submodel 0 (m must outlive it).
bsp_world *bsp_world_create(const bsp_model *m, const bsp_hull *h, bsp_error *err);
/// Drops every object of the last frame, O(1).
void bsp_world_begin_frame(bsp_world *w);
/// Inserts an object for this frame; BSP_OK or an error status.
int bsp_world_insert(bsp_world *w, uint32_t id, const float center[3], float radius);
void bsp_world_free(bsp_world *w);

#ifdef __cplusplus
}
#endif

#endif
