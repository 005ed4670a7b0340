/* The compiler: .map brushes -> per-hull brush sets (expanded for box
 * hulls) -> solid-leaf BSP trees (the brush-BSP method of DESIGN.md) ->
 * the model's build input. Owned by compile.c. */
#ifndef BSP_COMPILE_H
#define BSP_COMPILE_H

#include "bsphull_compile.h"

#include "brush.h"
#include "map.h"
#include "model.h"

#include <stddef.h>
#include <stdint.h>

/* Largest |coordinate| of a hull box. */
#define BSP_MAX_HULL_EXTENT 65536.0f

/* One compile-time tree: nodes in creation order (every child index is
 * greater than its parent's), equal-leaf nodes already collapsed. */
typedef struct bsp_tree {
    bsp_cnode *nodes;
    size_t num_nodes, max_nodes;
    int32_t root;        /* >= 0 node, < 0 the contents of the whole hull */
    uint32_t depth;      /* nodes on the longest root-to-leaf path */
    size_t num_leaves;   /* leaf slots (child < 0) after collapsing */
    size_t num_splits;   /* brush fragments cut while building */
    size_t num_collapsed;/* nodes removed for having two equal leaves */
    size_t num_pair_tests;   /* brush pairs whose bounds the hidden-sides pass compared */
    size_t max_score_tests;  /* most fragment tests one node spent scoring non-axial splitters */
} bsp_tree;

/* Builds the solid-leaf tree of `brushes`, whose `contents` must already
 * be the hull's (BSP_CONTENTS_SOLID ... SKY, never EMPTY or CLIP). Takes
 * ownership: every brush is freed, also on failure. Splitters are chosen
 * among the fragments' unused sides, by the rule `splitter` names
 * (BSP_SPLITTER_*); samples > 0 scores only that many candidates per node,
 * drawn with `seed`. Returns BSP_OK or
 * BSP_ERR_NOMEM (out is then empty). */
int bsp_tree_build(bsp_brush **brushes, size_t num_brushes, const bsp_plane_pool *pool,
                   uint64_t seed, int samples, int splitter, bsp_tree *out);
void bsp_tree_free(bsp_tree *t);
/* Contents at p by walking the tree (points on a plane go to the front). */
int bsp_tree_contents(const bsp_tree *t, const bsp_dplane *planes, const double p[3]);

/* A whole compiled map before flattening. */
typedef struct bsp_compiled {
    bsp_plane_pool pool;         /* every plane the trees use */
    int num_submodels;
    int num_hulls;               /* per submodel */
    bsp_tree *trees;             /* [sub * num_hulls + hull] */
    bsp_submodel *submodels;     /* [num_submodels] bounds of the point-hull brushes */
    float hull_mins[BSP_MAX_HULLS][3], hull_maxs[BSP_MAX_HULLS][3];
    int num_brushes;             /* .map brushes with collision that were kept */
    int dropped_brushes;         /* degenerate or unbounded brushes skipped */
    int *dropped_lines;          /* [dropped_brushes] .map line of each, in file order */
    int clipped_brushes;         /* brushes whose box-hull expansion was clipped at BSP_WORLD_LIMIT */
    int *clipped_lines;          /* [clipped_brushes] .map line of each, in file order */
    bsp_model_brush *brushes;    /* [num_collision_brushes] when opt->store_brushes, by submodel */
    size_t num_collision_brushes;
    bsp_plane *brush_sides;      /* [num_brush_sides] their planes (bsp_brush_collision_planes) */
    size_t num_brush_sides;
} bsp_compiled;

/* BSP_OK, or the status and message of the first bad option. */
int bsp_compile_check_options(const bsp_compile_options *opt, bsp_error *err);
/* Brushes of every submodel, then one tree per submodel and hull. opt must
 * have passed bsp_compile_check_options. Returns BSP_OK, BSP_ERR_EMPTY (no
 * usable world brush), BSP_ERR_DEPTH (a tree deeper than BSP_MAX_DEPTH;
 * the message names its submodel and hull) or BSP_ERR_NOMEM; *out is
 * empty on failure. */
int bsp_compile_trees(const bsp_map *map, const bsp_compile_options *opt, bsp_compiled *out,
                      bsp_error *err);
/* Flattens c into a model (bsp_model_build). */
bsp_model *bsp_compiled_model(const bsp_compiled *c, bsp_error *err);
void bsp_compiled_free(bsp_compiled *c);

#endif
