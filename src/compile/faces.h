/* Internals of the visible-face builder (faces.c), exposed for tests. */
#ifndef BSP_FACES_H
#define BSP_FACES_H

#include "brush.h"
#include "bsphull_compile.h"

/* Thick plane used when face fragments and cell faces are pushed down a
 * compiled (float) tree: the float planes of a 4096-unit level are good
 * to ~5e-4, so 0.01 keeps a face lying on a node plane from being cut
 * into slivers by its own plane's rounding. */
#define BSP_FACES_EPSILON 0.01
/* Fragments smaller than this (square units) are dropped. */
#define BSP_FACES_MIN_AREA 1e-3
/* Margin of the box that closes the world's outermost leaves. */
#define BSP_FACES_BOX_MARGIN 64.0

/* bsp_faces_build for a map already parsed (map is only read). */
bsp_face_set *bsp_faces_from_map(const bsp_model *m, const bsp_map *map, bsp_error *err);

/* Receives a fragment that reached leaf (id node*2+side, -1 for a
 * single-leaf hull) with its contents; takes ownership of w. Returns
 * BSP_OK or an error that stops the walk. */
typedef int (*bsp_faces_leaf_fn)(void *ctx, bsp_winding *w, int32_t leaf, int contents);

/* Pushes w (owned) down the tree from node `root` (< 0: a single leaf)
 * without recursion: split by each node plane it crosses; when it lies in a
 * node's plane it goes to the side `normal` points to. */
int bsp_faces_push(const bsp_model *m, int32_t root, bsp_winding *w, const double normal[3],
                   bsp_faces_leaf_fn fn, void *ctx);

/* The leaf a point descends to in the tree from root (id as above);
 * *contents gets its contents. Points on a plane go to the front. */
int32_t bsp_faces_leaf_of_point(const bsp_model *m, int32_t root, const double p[3], int *contents);

#endif
