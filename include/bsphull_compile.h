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
    int store_entities;              /* keep the entity list in the model (default 1) */
    int store_faces;                 /* keep the visible faces in the model (default 1) */
} bsp_compile_options;

/// Point hull, Quake's player hull (-16,-16,-24)..(16,16,32) and Quake's
/// large hull (-32,-32,-24)..(32,32,64).
BSP_API bsp_compile_options bsp_default_compile_options(void);

/// Compiles .map text into a model holding everything a game needs: the
/// hulls, the entity list and the visible faces (the last two as
/// opt->store_entities / store_faces say). On failure returns NULL and
/// fills err (line set for syntax errors). Warnings (dropped degenerate brushes) are counted in the
/// model's info and printed when opt->verbose. opt NULL = defaults.
BSP_API bsp_model *bsp_compile_map(const char *text, size_t len,
                                   const bsp_compile_options *opt, bsp_error *err);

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
