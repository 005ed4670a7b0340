/* The entry grid: a coarse uniform grid over each world hull (submodel 0)
 * whose cells hold the deepest node whose region contains the whole cell,
 * or the contents of the leaf that does. A point query starts at its
 * cell's entry instead of the root. Derived from the tree when a model is
 * built or loaded (never stored in the file). Built by entry_grid.c, read
 * by query.c; a world builds its own with grown cells for its insertions
 * (bsp_entry_grid_build_grown, world.c). Sweeps do not use it: starting a
 * short sweep whose ends share a cell there measured no better (README,
 * "Where the time goes"). */
#ifndef BSP_ENTRY_GRID_H
#define BSP_ENTRY_GRID_H

#include <stddef.h>
#include <stdint.h>

/* Cells one hull's grid may have, at most (4 bytes each). */
#define BSP_ENTRY_GRID_MAX_CELLS (1u << 16)

typedef struct bsp_entry_grid {
    float origin[3];      /* the grid's low corner */
    float scale[3];       /* cells per unit along each axis */
    float limit[3];       /* dim[] as floats, for the range test */
    int32_t dim[3];       /* cells per axis; all 0 when the hull has no grid */
    int32_t *entry;       /* [dim[0] * dim[1] * dim[2]], x fastest: node >= 0 or contents < 0 */
} bsp_entry_grid;

struct bsp_model;

/* Cells each world hull's grid gets in a model of num_nodes nodes. */
size_t bsp_entry_grid_cells_for(size_t num_nodes);

/* Builds the grid of world hull k of m (submodel 0, hull k) into g, whose
 * entry points to room for `budget` cells. The model must be valid. Leaves
 * g without cells (dim 0) for a hull too small to gain from one. No
 * allocation. */
void bsp_entry_grid_build(const struct bsp_model *m, int k, bsp_entry_grid *g, size_t budget);
/* As bsp_entry_grid_build, for walks of spheres rather than points (the
 * world's insertion): each cell holds the deepest node whose region
 * contains the cell grown by `grow` units on every side, so that a sphere
 * of radius below grow centred in the cell crosses no plane above it;
 * with nodes_only the node above a leaf instead of the leaf's contents
 * (the walk must learn which of its two leaves it is). */
void bsp_entry_grid_build_grown(const struct bsp_model *m, int k, bsp_entry_grid *g, size_t budget, double grow,
                                int nodes_only);

/* The cell of p, or -1 when p lies outside the grid or is not finite (NaN
 * fails every comparison, an infinity the range). Its arithmetic is the
 * one entry_grid.c sizes its safety margin on. The six tests are combined
 * without branches: a point's side of each is as random as the point. */
static inline int32_t bsp_entry_grid_cell(const bsp_entry_grid *g, const float p[3])
{
    float fx = (p[0] - g->origin[0]) * g->scale[0];
    float fy = (p[1] - g->origin[1]) * g->scale[1];
    float fz = (p[2] - g->origin[2]) * g->scale[2];
    int in = (fx >= 0.0f) & (fx < g->limit[0]) & (fy >= 0.0f) & (fy < g->limit[1]) & (fz >= 0.0f) &
             (fz < g->limit[2]);
    if (!in)
        return -1;
    return ((int32_t)fz * g->dim[1] + (int32_t)fy) * g->dim[0] + (int32_t)fx;
}

#endif
