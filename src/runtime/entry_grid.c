/* Building the entry grid (entry_grid.h): it skips the top of the tree, and in
 * a real level most cells lie inside one leaf, so a point query there is
 * one load.
 *
 * A cell may start a walk at node N only if every node above N sends every
 * point the cell can hold to the same child, with the walks' own float
 * arithmetic. So the cell's box is grown by a margin that covers the
 * rounding of bsp_entry_grid_cell (a point a hair outside a cell's exact bounds
 * may map to it), and a non-axial plane must clear the grown box by a bound
 * on the rounding error of the float dot product. Then the walk from N
 * reaches the leaf the walk from the root reaches, bit for bit.
 *
 * The grid is filled top down: a block of cells descends the tree while
 * the whole block lies on one side of each plane, and is halved along its
 * longest axis where a plane cuts it, so the top of the tree is walked
 * once per block, not once per cell. An explicit stack; no allocation. */
#include "entry_grid.h"

#include "model.h"

#include <math.h>
#include <string.h>

/* Hulls with fewer nodes walk fast enough from the root. */
#define BSP_ENTRY_GRID_MIN_NODES 64
/* Room around the hull's bounds, as a fraction of their extent: points a
 * little outside the level are common (the void beyond a wall). */
#define BSP_ENTRY_GRID_PAD 0.0625
/* Halvings along one path: the block shrinks on every one, so at most
 * 3 * 16 (dims <= 65536); pushes stay below this plus one. */
#define BSP_ENTRY_GRID_STACK 64

size_t bsp_entry_grid_cells_for(size_t num_nodes)
{
    /* About eight cells a node, up to the cap: a model of a few nodes
     * needs no megabyte of grid. */
    size_t c = num_nodes < BSP_ENTRY_GRID_MIN_NODES ? 0 : num_nodes * 16;
    return c < BSP_ENTRY_GRID_MAX_CELLS ? c : BSP_ENTRY_GRID_MAX_CELLS;
}

typedef struct bsp_entry_grid_block {
    int32_t node;
    uint16_t lo[3], hi[3]; /* cells [lo, hi) */
} bsp_entry_grid_block;

/* Which child every point of the box [lo, hi] goes to at node q: 0 or 1,
 * or -1 when the plane may cut it. */
static int bsp_entry_grid_side(const bsp_qnode *q, const double lo[3], const double hi[3])
{
    if (q->type < 3) {
        /* 1 * x + zeros - dist: the sign of x - dist, exactly. */
        if (lo[q->type] >= q->dist)
            return 0;
        if (hi[q->type] < q->dist)
            return 1;
        return -1;
    }
    double centre = -(double)q->dist, radius = 0.0, mag = fabs((double)q->dist);
    for (int a = 0; a < 3; a++) {
        double n = q->normal[a], c = 0.5 * (lo[a] + hi[a]), h = 0.5 * (hi[a] - lo[a]);
        centre += n * c;
        radius += fabs(n) * h;
        mag += fabs(n) * fmax(fabs(lo[a]), fabs(hi[a]));
    }
    /* Three products, two sums and a difference in float: each within
     * 2^-24 relative, so the result within about 6 * 2^-24 * mag of the
     * exact value; 2^-19 * mag leaves room. */
    double err = mag * 0x1p-19;
    if (centre - radius > err)
        return 0;
    if (centre + radius < -err)
        return 1;
    return -1;
}

/* The box of cells [lo, hi), grown by the margin. */
static void bsp_entry_grid_box(const bsp_entry_grid *g, const double cell[3], const double margin[3],
                         const uint16_t lo[3], const uint16_t hi[3], double blo[3], double bhi[3])
{
    for (int a = 0; a < 3; a++) {
        blo[a] = (double)g->origin[a] + lo[a] * cell[a] - margin[a];
        bhi[a] = (double)g->origin[a] + hi[a] * cell[a] + margin[a];
    }
}

/* From n down while the box lies on one side: the deepest node (or the
 * leaf) whose region holds it. With nodes_only a leaf is never entered:
 * the walk stops at the node above it and *whole says that the box lies
 * on one side of that node too. */
static int32_t bsp_entry_grid_descend(const bsp_qnode *q, int32_t n, const double lo[3], const double hi[3],
                                      int nodes_only, int *whole)
{
    *whole = 0;
    while (n >= 0) {
        int s = bsp_entry_grid_side(&q[n], lo, hi);
        if (s < 0)
            break;
        if (nodes_only && q[n].child[s] < 0) {
            *whole = 1;
            break;
        }
        n = q[n].child[s];
    }
    return n;
}

void bsp_entry_grid_build(const bsp_model *m, int k, bsp_entry_grid *g, size_t budget)
{
    bsp_entry_grid_build_grown(m, k, g, budget, 0.0, 0);
}

void bsp_entry_grid_build_grown(const bsp_model *m, int k, bsp_entry_grid *g, size_t budget, double grow,
                                int nodes_only)
{
    int32_t *cells = g->entry;
    memset(g, 0, sizeof *g);
    const bsp_hull *h = &m->hulls[k];
    if (m->num_submodels == 0 || h->root < 0 || budget == 0)
        return;
    /* The hull's nodes are contiguous from its root (model.h): the
     * largest child reached bounds them. */
    uint32_t last = (uint32_t)h->root;
    for (uint32_t i = (uint32_t)h->root; i <= last; i++)
        for (int c = 0; c < 2; c++)
            if (m->nodes[i].child[c] > (int32_t)last)
                last = (uint32_t)m->nodes[i].child[c];
    if (last - (uint32_t)h->root + 1 < BSP_ENTRY_GRID_MIN_NODES)
        return;
    /* The hull's tree spans the point-hull brushes swept by the box:
     * p is blocked where p + [mins, maxs] meets a brush. */
    const bsp_submodel *sub = &m->submodels[0];
    double lo[3], ext[3], vol = 1.0;
    for (int a = 0; a < 3; a++) {
        double l = (double)sub->mins[a] - h->maxs[a], u = (double)sub->maxs[a] - h->mins[a];
        double pad = BSP_ENTRY_GRID_PAD * (u - l) + 1.0;
        lo[a] = l - pad;
        ext[a] = u - l + 2.0 * pad;
        vol *= ext[a];
    }
    /* Cubic cells as far as the budget allows. */
    double side = cbrt(vol / (double)budget);
    int64_t dim[3], total = 1;
    for (int a = 0; a < 3; a++) {
        double d = floor(ext[a] / side);
        dim[a] = d < 1.0 ? 1 : d > 65535.0 ? 65535 : (int64_t)d;
        total *= dim[a];
    }
    while (total > (int64_t)budget) {
        int a = dim[0] >= dim[1] && dim[0] >= dim[2] ? 0 : dim[1] >= dim[2] ? 1 : 2;
        total = total / dim[a] * (dim[a] - 1);
        dim[a]--;
    }
    double cell[3], margin[3];
    for (int a = 0; a < 3; a++) {
        g->origin[a] = (float)lo[a];
        g->scale[a] = (float)((double)dim[a] / ext[a]);
        g->limit[a] = (float)dim[a];
        g->dim[a] = (int32_t)dim[a];
        /* The cell width the float scale really gives, and a margin far
         * above the rounding of bsp_entry_grid_cell (a few 2^-24 of a cell index
         * below 65536, plus the subtraction's 2^-24 of the coordinate). */
        cell[a] = 1.0 / (double)g->scale[a];
        margin[a] = cell[a] / 64.0 + (fabs((double)g->origin[a]) + ext[a]) * 0x1p-20 + grow;
    }

    g->entry = cells;
    const bsp_qnode *q = m->qnodes;
    bsp_entry_grid_block stack[BSP_ENTRY_GRID_STACK];
    int sp = 0;
    stack[sp].node = h->root;
    for (int a = 0; a < 3; a++) {
        stack[sp].lo[a] = 0;
        stack[sp].hi[a] = (uint16_t)dim[a];
    }
    sp++;
    while (sp > 0) {
        bsp_entry_grid_block b = stack[--sp];
        double blo[3], bhi[3];
        bsp_entry_grid_box(g, cell, margin, b.lo, b.hi, blo, bhi);
        int whole;
        int32_t n = bsp_entry_grid_descend(q, b.node, blo, bhi, nodes_only, &whole);
        int a = 0;
        for (int c = 1; c < 3; c++)
            if (b.hi[c] - b.lo[c] > b.hi[a] - b.lo[a])
                a = c;
        int small = (b.hi[0] - b.lo[0]) * (b.hi[1] - b.lo[1]) * (b.hi[2] - b.lo[2]) <= 8;
        if (n < 0 || whole || small || sp + 2 > BSP_ENTRY_GRID_STACK) {
            /* A leaf fills the block; a small block cut by a plane has
             * each cell descend on its own (halving it to single cells
             * costs more, and most blocks are at the bottom). */
            for (uint16_t z = b.lo[2]; z < b.hi[2]; z++)
                for (uint16_t y = b.lo[1]; y < b.hi[1]; y++)
                    for (uint16_t x = b.lo[0]; x < b.hi[0]; x++) {
                        int32_t c = n;
                        if (n >= 0 && !whole && small) {
                            uint16_t clo[3] = {x, y, z}, chi[3] = {(uint16_t)(x + 1), (uint16_t)(y + 1),
                                                                  (uint16_t)(z + 1)};
                            bsp_entry_grid_box(g, cell, margin, clo, chi, blo, bhi);
                            int cell_whole;
                            c = bsp_entry_grid_descend(q, n, blo, bhi, nodes_only, &cell_whole);
                        }
                        cells[((int64_t)z * dim[1] + y) * dim[0] + x] = c;
                    }
            continue;
        }
        uint16_t mid = (uint16_t)(b.lo[a] + (b.hi[a] - b.lo[a]) / 2);
        bsp_entry_grid_block far = b, near = b;
        far.node = near.node = n;
        far.lo[a] = mid;
        near.hi[a] = mid;
        stack[sp++] = far;
        stack[sp++] = near;
    }
}
