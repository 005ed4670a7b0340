/*
 * bsphull_compile — the offline side of bsphull: reads levels (.map text)
 * and compiles them into the models that bsphull.h loads and queries.
 *
 * A build step (or the bsphull tool) runs it once per level:
 *
 *     bsp_error err;
 *     bsp_compile_options opt = bsp_default_compile_options();
 *     bsp_model *m = bsp_compile_map(text, len, &opt, &err);
 *     if (!m || bsp_model_save(m, "e1m1.bsph", &err) != BSP_OK)
 *         fprintf(stderr, "%s\n", err.message);
 *     bsp_model_free(m);
 *
 * Link libbsphull_compile and libbsphull. Memory and error rules are those
 * of bsphull.h; the compiler allocates and works in double precision.
 */
#ifndef BSPHULL_COMPILE_H
#define BSPHULL_COMPILE_H

#ifdef BSP_RUNTIME_SOURCE
#error "bsphull_compile.h is the offline side; src/runtime/ builds libbsphull without it"
#endif

#include "bsphull.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- compiling ------------------------------------------------------------- */

typedef struct bsp_compile_options {
    int num_hulls;                   /* 1..BSP_MAX_HULLS; hull 0 should be the point */
    float hull_mins[BSP_MAX_HULLS][3];
    float hull_maxs[BSP_MAX_HULLS][3];
    uint32_t seed;                   /* splitter sampling; same seed, same tree */
    int splitter_samples;            /* candidates scored per node; 0 = all */
    int verbose;                     /* warnings to the bsp_set_log callback */
} bsp_compile_options;

/// Point hull, Quake's player hull (-16,-16,-24)..(16,16,32) and Quake's
/// large hull (-32,-32,-24)..(32,32,64).
BSP_API bsp_compile_options bsp_default_compile_options(void);

/// Compiles .map text. On failure returns NULL and fills err (line set for
/// syntax errors). Warnings (dropped degenerate brushes) are counted in the
/// model's info and printed when opt->verbose. opt NULL = defaults.
BSP_API bsp_model *bsp_compile_map(const char *text, size_t len,
                                   const bsp_compile_options *opt, bsp_error *err);

/* ---- compiled levels ---------------------------------------------------------- */

/// Builds a model from a Quake-family compiled level in memory: BSP29
/// (Quake), BSP2 / 2PSB (ericw-tools' large-map formats) or BSP30
/// (Half-Life). Submodel i is the file's model i; the hulls are the file's
/// (Quake: point, -16,-16,-24:16,16,32 and -32,-32,-24:32,32,64; Half-Life:
/// point, -16,-16,-36:16,16,36, -32,-32,-32:32,32,32, -16,-16,-18:16,16,18).
/// Every lump and index is checked: a malformed file gives NULL and a
/// status and message naming the lump and record.
BSP_API bsp_model *bsp_model_from_quake_bsp(const void *bytes, size_t len, bsp_error *err);

/// What a Quake 3 level's patches (curved surfaces) become.
typedef struct bsp_q3_options {
    int patches;           /* 1: patches collide, as facets made into thin brushes; 0: left out */
    float patch_tolerance; /* largest distance of the facets from the curve, map units, 0.01..64 */
} bsp_q3_options;

/// patches 1, patch_tolerance 4 (Quake 3's own collision subdivides to 16).
BSP_API bsp_q3_options bsp_default_q3_options(void);

/// Compiles the brushes and patches of a Quake 3-engine level in memory
/// (IBSP 46: Quake 3, OpenArena; 47: Enemy Territory) into the hulls opt
/// names (NULL: defaults; q3opt NULL: bsp_default_q3_options). Submodel i
/// is the file's model i; contents come from the shader's content flags
/// (solid, lava, slime, water; player clip solid in box hulls only; fog,
/// triggers and the like do not collide). Malformed files give NULL with a
/// status and message naming the lump and record; q3opt out of range gives
/// BSP_ERR_RANGE.
BSP_API bsp_model *bsp_model_from_q3_bsp(const void *bytes, size_t len, const bsp_compile_options *opt,
                                         const bsp_q3_options *q3opt, bsp_error *err);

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
typedef struct bsp_face_set {
    const bsp_face *faces;
    size_t num_faces;
    const float *vertices; /* [num_vertices][3] */
    size_t num_vertices;
    int outside_removed;   /* the world was found sealed and its outside faces dropped */
    int dropped;           /* fragments that fell into solid leaves (slivers) */
} bsp_face_set;

/// Builds the faces of the level text that m was compiled from (the same
/// .map text). NULL with err filled on failure (BSP_ERR_PARSE for the
/// text, BSP_ERR_NO_HULL when a submodel has no point hull, BSP_ERR_RANGE
/// when the text's submodels do not match m's).
BSP_API bsp_face_set *bsp_faces_build(const bsp_model *m, const char *map_text, size_t len, bsp_error *err);
/// The faces attached to leaf of submodel (count in *count, 0 if none).
BSP_API const bsp_face *bsp_faces_in_leaf(const bsp_face_set *s, int submodel, int32_t leaf, size_t *count);
BSP_API void bsp_faces_free(bsp_face_set *s);

#ifdef __cplusplus
}
#endif

#endif
