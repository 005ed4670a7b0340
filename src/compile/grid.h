/* Sorting without callbacks, and a grid over brush bounds that lists the
 * brushes near a brush without looking at every pair: the hidden-sides
 * pass of the tree build (compile.c) and the face clipping (faces.c) pair
 * brushes through it. Owned by grid.c. */
#ifndef BSP_GRID_H
#define BSP_GRID_H

#include "brush.h"

#include <stddef.h>
#include <stdint.h>

/* Ascending sorts in place (no recursion, no callbacks). */
void bsp_sort_doubles(double *a, size_t n);
void bsp_sort_sizes(size_t *a, size_t n);

/* The pairs of brushes whose bounds touch within a margin, without
 * looking at every pair (the hidden-sides pass was quadratic: 16,000
 * brushes took 126 s). A uniform grid over the brush bounds, cells about
 * as large as the median brush and no more cells than about 4 per brush,
 * each cell listing the brushes over it in ascending order (CSR arrays); a
 * brush over more than 64 cells is kept in one list every query reads.
 * With merge_equal, brushes with the same planes and contents strength as
 * an earlier one (same[i] < i) are left out: for hiding faces they are
 * that brush. */
typedef struct bsp_brush_grid {
    double origin[3], cell, margin;
    size_t dims[3];
    size_t *start;      /* [cells + 1] offsets into items */
    size_t *items;      /* brush indices, ascending within each cell */
    size_t *big;        /* brushes over too many cells, ascending */
    size_t num_big;
    size_t *same;       /* [n] the first brush with the same planes and strength, or i */
    int merged;         /* brushes with same[i] < i are left out of the cells */
    uint32_t *stamp;    /* [n] last query that listed the brush (query + 1) */
} bsp_brush_grid;

/* Builds the grid over b[0..n) (bounds set). BSP_OK or BSP_ERR_NOMEM (g is
 * then empty). */
int bsp_grid_build(bsp_brush_grid *g, bsp_brush *const *b, size_t n, double margin, int merge_equal);
/* The brushes other than i and its equals whose bounds come within the
 * margin of i's, ascending, into near[n]; returns how many. *tests grows
 * by the brushes looked at. Not thread safe (stamps in g). */
size_t bsp_grid_near(bsp_brush_grid *g, bsp_brush *const *b, size_t i, size_t *near, size_t *tests);
void bsp_grid_free(bsp_brush_grid *g);

#endif
