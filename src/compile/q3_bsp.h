/* Quake 3-engine compiled levels (IBSP version 46: Quake 3, OpenArena;
 * 47: Wolfenstein: Enemy Territory): the convex brushes of each model,
 * decoded and validated, and compiled through bsphull's brush pipeline
 * into hulls for the boxes the caller names. Owned by q3_bsp.c. */
#ifndef BSP_Q3_BSP_H
#define BSP_Q3_BSP_H

#include "bsphull_compile.h"

#include <stddef.h>
#include <stdint.h>

#define BSP_Q3_NUM_LUMPS 17
#define BSP_Q3_HEADER_SIZE (8 + BSP_Q3_NUM_LUMPS * 8)
#define BSP_Q3_LUMP_SHADERS 1
#define BSP_Q3_LUMP_PLANES 2
#define BSP_Q3_LUMP_MODELS 7
#define BSP_Q3_LUMP_BRUSHES 8
#define BSP_Q3_LUMP_BRUSHSIDES 9
#define BSP_Q3_LUMP_DRAWVERTS 10
#define BSP_Q3_LUMP_SURFACES 13
#define BSP_Q3_SURFACE_PATCH 2     /* MST_PATCH */
#define BSP_Q3_MAX_PATCH_SIZE 129  /* control points per side (cm_patch.h MAX_GRID_SIZE) */
/* Half the thickness of the prism made of each patch facet (map units). */
#define BSP_Q3_PATCH_HALF_THICKNESS 0.0625

/* Content flags of a Quake 3 shader (surfaceflags.h in the game code). */
#define BSP_Q3_CONTENTS_SOLID 0x1u
#define BSP_Q3_CONTENTS_LAVA 0x8u
#define BSP_Q3_CONTENTS_SLIME 0x10u
#define BSP_Q3_CONTENTS_WATER 0x20u
#define BSP_Q3_CONTENTS_PLAYERCLIP 0x10000u

typedef struct bsp_q3_shader {
    char name[64];      /* NUL-terminated */
    uint32_t surface_flags;
    uint32_t content_flags;
} bsp_q3_shader;

typedef struct bsp_q3_plane {
    float normal[3];
    float dist;
} bsp_q3_plane;

typedef struct bsp_q3_brush {
    int32_t first_side, num_sides;
    int32_t shader;
} bsp_q3_brush;

typedef struct bsp_q3_side {
    int32_t plane; /* normal out of the brush */
    int32_t shader;
} bsp_q3_side;

typedef struct bsp_q3_surface {
    int32_t shader;
    int32_t type;                  /* BSP_Q3_SURFACE_PATCH or another kind (not read) */
    int32_t first_vert, num_verts; /* patches: width * height control points */
    int32_t width, height;         /* patches: odd, 3..BSP_Q3_MAX_PATCH_SIZE */
} bsp_q3_surface;

typedef struct bsp_q3_model {
    float mins[3], maxs[3];
    int32_t first_surface, num_surfaces;
    int32_t first_brush, num_brushes;
} bsp_q3_model;

typedef struct bsp_q3_bsp {
    int version; /* 46 or 47 */
    size_t num_shaders, num_planes, num_brushes, num_sides, num_models, num_verts, num_surfaces;
    bsp_q3_shader *shaders;
    float (*verts)[3];          /* drawvert positions */
    bsp_q3_surface *surfaces;
    bsp_q3_plane *planes;
    bsp_q3_brush *brushes;
    bsp_q3_side *sides;
    bsp_q3_model *models;
} bsp_q3_bsp;

/* 1 when the bytes start like a Quake 3 BSP ("IBSP" then 46 or 47). */
int bsp_q3_bsp_detect(const void *bytes, size_t len);

/* Decodes and checks the seven lumps collision needs (every offset,
 * length, count and index, each with its own message); on failure returns
 * BSP_ERR_MAGIC / _VERSION / _TRUNCATED / _HEADER / _PLANE / _NODE (a
 * brush's sides or shader, a side's plane or shader, a surface's shader
 * or a patch's control points, a model's brushes or surfaces out of range)
 * / _RANGE (a patch's size) / _HULL (model bounds) / _NOMEM / _ARGUMENT
 * and leaves *out empty. */
int bsp_q3_bsp_read(const void *bytes, size_t len, bsp_q3_bsp *out, bsp_error *err);
void bsp_q3_bsp_free(bsp_q3_bsp *q);

/* The bsphull class of a shader's content flags: BSP_CONTENTS_SOLID,
 * _LAVA, _SLIME, _WATER, BSP_BRUSH_CLIP (player clip: solid in box hulls
 * only), or BSP_CONTENTS_EMPTY for what does not collide (fog, triggers,
 * area portals, bot and monster clip, ...). Solid wins over liquids, and
 * liquids over player clip. */
int bsp_q3_contents_class(uint32_t content_flags);

/* Compiles the decoded brushes, and the patches as q3opt says: submodel i
 * is the file's model i (0 the world), hulls as opt (NULL: bsphull's
 * defaults; q3opt NULL: bsp_default_q3_options). */
bsp_model *bsp_q3_bsp_model(const bsp_q3_bsp *q, const bsp_compile_options *opt, const bsp_q3_options *q3opt,
                            bsp_error *err);

/* Facets of patch surface `s` (tolerance as bsp_q3_options) into tris[max]
 * (three points each); returns how many there are (may exceed max: only
 * max are written). */
size_t bsp_q3_patch_facets(const bsp_q3_bsp *q, size_t s, double tolerance, double (*tris)[3][3], size_t max);

#endif
