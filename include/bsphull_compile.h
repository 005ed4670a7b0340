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
    int splitter;                    /* BSP_SPLITTER_*: how a node's splitting plane is chosen */
    int verbose;                     /* warnings to the bsp_set_log callback */
    int store_entities;              /* keep the entity list in the model (default 1) */
    int store_faces;                 /* keep the visible faces in the model (default 1) */
    int store_brushes;               /* keep the collision brushes, with their bevel planes, for
                                        sweeps of boxes no hull was compiled for (bsp_trace_box;
                                        default 1) */
    int contents_rule;               /* BSP_CONTENTS_RULE_*: which side decides a
                                        brush's contents when its sides disagree */
    int axial_bevels_only;           /* for comparison only (default 0): expand box hulls by the
                                        brush's sides and the six axial planes alone, without the
                                        edge bevels; at a sloped edge that hull reaches out past
                                        the exact sum, so a box stops short of the brush */
} bsp_compile_options;

/// The first side whose texture is not hint/hintskip decides, as ericw-tools'
/// qbsp (Brush_GetContents in qbsp/map.cc); the default.
#define BSP_CONTENTS_RULE_ERICW 0
/// The last side decides, as id's qbsp (the compiler Quake shipped with).
#define BSP_CONTENTS_RULE_ID 1

/// Each node's plane is the candidate of least expected walk cost: one
/// plane test plus, per side, the side's share of the region's surface
/// area times the open brush fragments there (the surface-area heuristic
/// of Havran's thesis, 2000, and of Ize, Wald and Parker's general BSPs,
/// 2008). A query's walk visits a region about as often as its area says,
/// so large empty regions end up near the root; the default.
#define BSP_SPLITTER_SAH 0
/// The splitter of earlier versions: fewest fragments cut, balanced
/// fragment counts, open sides on the plane finished (the BSP FAQ 1.22).
/// Kept for comparison and for levels where it measures better (see
/// README: it gives fewer nodes, the cost model fewer visited ones).
#define BSP_SPLITTER_BALANCE 1

/// Point hull, Quake's player hull (-16,-16,-24)..(16,16,32) and Quake's
/// large hull (-32,-32,-24)..(32,32,64).
BSP_API bsp_compile_options bsp_default_compile_options(void);

/// Most sides a .map brush (or a Quake 3 brush) may have; the parser
/// refuses a brush with more (BSP_ERR_PARSE naming its line). It is the
/// depth limit: a brush's inside leaf lies below every one of its faces, so
/// a brush of more than BSP_MAX_DEPTH faces compiles in no hull. Box hulls
/// run deeper (the expanded brush adds axial and edge bevels): a ball of 96
/// sides compiles with the default hulls (point hull 96 deep, box hulls
/// 213), one of 128 sides does not (player hull 266 deep, BSP_ERR_DEPTH),
/// one of 256 compiles in the point hull alone (tests/test_polytope.c).
/// Faces take about 1 ms for 256 sides, so the cap is not a time limit:
/// they grow near-linearly (30 ms for 4,096 sides, make bench). Between
/// Quake 2 qbsp3's 128 (MAX_BRUSH_SIDES) and q3map2's 1024, as LordHavoc's
/// raised Quake qbsp limit (MAX_FACES 256).
#define BSP_MAX_BRUSH_SIDES BSP_MAX_DEPTH

/// Compiles .map text into a model holding everything a game needs: the
/// hulls, the entity list and the visible faces (the last two as
/// opt->store_entities / store_faces say). On failure returns NULL and
/// fills err (line set for syntax errors). Warnings (dropped degenerate brushes) are counted in the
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

/* ---- saving ------------------------------------------------------------------ */

/// Writes the model to path. A regular file (or a symbolic link to one) is
/// replaced through a temporary file and a rename: on failure the old file
/// is untouched and no partial file is left; the file keeps its mode (a new
/// one gets 0666 less the umask) and a link stays a link. A device, FIFO or
/// socket is written to as a stream. A directory or a link to nothing gives
/// BSP_ERR_IO.
BSP_API int bsp_model_save(const bsp_model *m, const char *path, bsp_error *err);
/// Serialises to a fresh buffer (free with bsp_free); returns its size or 0.
BSP_API size_t bsp_model_to_memory(const bsp_model *m, void **out, bsp_error *err);

/* ---- visible faces ------------------------------------------------------------ */

/// Builds the faces of the level text that m was compiled from (the same
/// .map text); bsp_compile_map stores them in the model (bsp_model_faces)
/// unless opt->store_faces is 0. NULL with err filled on failure (BSP_ERR_PARSE for the
/// text, BSP_ERR_NO_HULL when a submodel has no point hull, BSP_ERR_RANGE
/// when the text's submodels do not match m's).
BSP_API bsp_face_set *bsp_faces_build(const bsp_model *m, const char *map_text, size_t len, bsp_error *err);
BSP_API void bsp_faces_free(bsp_face_set *s);

#ifdef __cplusplus
}
#endif

#endif
