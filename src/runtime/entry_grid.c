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
#ifndef BSP_ENTRY_PROG_SHARE
#define BSP_ENTRY_PROG_SHARE 8
#endif
#ifndef BSP_ENTRY_WIDE_SHARE
#define BSP_ENTRY_WIDE_SHARE 16
#endif
#ifndef BSP_ENTRY_PROG_TILE
#define BSP_ENTRY_PROG_TILE 8
#endif

size_t bsp_entry_grid_progs_for(size_t num_nodes)
{
    /* Neighbours share programs: E1M1's hulls need 10-16% of their cells'
     * worth, a dense generated level 22-28%; past the budget a cell keeps
     * its entry node. */
    return bsp_entry_grid_cells_for(num_nodes) / BSP_ENTRY_PROG_SHARE;
}

size_t bsp_entry_grid_wide_for(size_t num_nodes)
{
    return bsp_entry_grid_cells_for(num_nodes) / BSP_ENTRY_WIDE_SHARE;
}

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

/* A node of a cell's restricted tree while its program is made. */
typedef struct bsp_entry_prog_node {
    int32_t node;     /* in the model's qnodes */
    int32_t child[2]; /* > 0 a later restricted node, < 0 contents */
    int slot;         /* its plane's slot in the program */
} bsp_entry_prog_node;

/* The search for a cell's program looks at up to this many distinct
 * planes and restricted nodes: a plane may cross the cell and still not
 * matter (both sides reach the same contents), and those are dropped
 * before the program is held to BSP_ENTRY_PROG_PLANES. */
#ifndef BSP_ENTRY_PROG_SEARCH
#define BSP_ENTRY_PROG_SEARCH 8
#endif
#ifndef BSP_ENTRY_PROG_NODES
#define BSP_ENTRY_PROG_NODES 64
#endif

/* Drops slot j from a table of 2^k entries over k planes. */
static void bsp_entry_prog_drop(uint8_t *t, int k, int j)
{
    for (int m = 0; m < 1 << (k - 1); m++) {
        int low = m & ((1 << j) - 1), high = (m >> j) << (j + 1);
        t[m] = t[high | low];
    }
}

/* The restricted tree of the cell [lo, hi] (grown) whose walk starts at
 * node n, as a table: the number of planes that matter (0: the cell lies
 * in one leaf, t[0] says which), their nodes in plane[], and t[mask] minus
 * the contents for each combination of their sides (bit j set: behind
 * plane j); -1 when more than BSP_ENTRY_WIDE_PLANES matter. The
 * restricted nodes are found breadth first, so a child always comes after
 * its parent and the table's walks terminate. */
static int bsp_entry_prog_make(const bsp_qnode *q, int32_t n, const double lo[3], const double hi[3],
                               const bsp_qnode *plane[BSP_ENTRY_PROG_SEARCH], uint8_t t[1 << BSP_ENTRY_PROG_SEARCH])
{
    bsp_entry_prog_node pn[BSP_ENTRY_PROG_NODES];
    int count = 0, planes = 0, whole;
    n = bsp_entry_grid_descend(q, n, lo, hi, 0, &whole);
    if (n >= 0)
        pn[count++].node = n;
    for (int i = 0; i < count; i++) {
        const bsp_qnode *x = &q[pn[i].node];
        int s = 0;
        while (s < planes && plane[s]->plane != x->plane)
            s++;
        if (s == planes) {
            if (planes == BSP_ENTRY_PROG_SEARCH)
                return -1;
            plane[planes++] = x;
        }
        pn[i].slot = s;
        for (int c = 0; c < 2; c++) {
            int32_t r = bsp_entry_grid_descend(q, x->child[c], lo, hi, 0, &whole);
            if (r >= 0) {
                if (count == BSP_ENTRY_PROG_NODES)
                    return -1;
                pn[count].node = r;
                r = count++;
            }
            pn[i].child[c] = r;
        }
    }
    for (int mask = 0; mask < 1 << planes; mask++) {
        int32_t i = 0, c = n;
        while (c >= 0) {
            c = pn[i].child[(mask >> pn[i].slot) & 1];
            i = c;
        }
        t[mask] = (uint8_t)-c;
    }
    for (int j = planes - 1; j >= 0; j--) {
        int matters = 0;
        for (int mask = 0; mask < 1 << planes && !matters; mask++)
            matters = t[mask] != t[mask ^ (1 << j)];
        if (matters)
            continue;
        bsp_entry_prog_drop(t, planes, j);
        for (int k = j; k + 1 < planes; k++)
            plane[k] = plane[k + 1];
        planes--;
    }
    return planes > BSP_ENTRY_WIDE_PLANES ? -1 : planes;
}

/* Planes stored across, as both kinds of program keep them; the caller
 * has zeroed the unused slots (zero planes: their bit is 0 for every
 * finite point). */
static void bsp_entry_planes_store(const bsp_qnode *const *plane, int planes, float *const row[4])
{
    for (int j = 0; j < planes; j++) {
        for (int a = 0; a < 3; a++)
            row[a][j] = plane[j]->normal[a];
        row[3][j] = plane[j]->dist;
    }
}

/* A cell's table of bsp_entry_prog_make over at most
 * BSP_ENTRY_PROG_PLANES planes as a program. */
static void bsp_entry_prog_pack(const bsp_qnode *const *plane, const uint8_t *t, int planes, bsp_entry_prog *prog,
                                uint64_t *table)
{
    memset(prog, 0, sizeof *prog);
    *table = 0;
    float *const row[4] = {prog->nx, prog->ny, prog->nz, prog->dist};
    bsp_entry_planes_store(plane, planes, row);
    for (int mask = 0; mask < 1 << BSP_ENTRY_PROG_PLANES; mask++)
        *table |= (uint64_t)t[mask & ((1 << planes) - 1)] << (4 * mask);
}

/* The same for a wide program, over at most BSP_ENTRY_WIDE_PLANES. */
static void bsp_entry_wide_pack(const bsp_qnode *const *plane, const uint8_t *t, int planes, bsp_entry_wide *w)
{
    memset(w, 0, sizeof *w);
    float *const row[4] = {w->nx, w->ny, w->nz, w->dist};
    bsp_entry_planes_store(plane, planes, row);
    for (int mask = 0; mask < 1 << BSP_ENTRY_WIDE_PLANES; mask++)
        w->table[mask >> 1] |= (uint8_t)(t[mask & ((1 << planes) - 1)] << (4 * (mask & 1)));
}

/* Program i of g (either kind) is the one made in prog and table, or in w,
 * for entry node `node`. */
static int bsp_entry_prog_equal(const bsp_entry_grid *g, uint32_t i, const bsp_entry_prog *prog, uint64_t table,
                                const bsp_entry_wide *w, int32_t node)
{
    if (g->prog_nodes[i] != node)
        return 0;
    if (i < g->max_progs)
        return !w && g->tables[i] == table && memcmp(&g->progs[i], prog, sizeof *prog) == 0;
    return w && memcmp(&g->wide[i - g->max_progs], w, sizeof *w) == 0;
}

/* One cell of bsp_entry_grid_build_progs (below). */
static void bsp_entry_grid_prog_cell(const bsp_model *m, bsp_entry_grid *g, const double cell[3],
                                     const double margin[3], int32_t x, int32_t y, int32_t z)
{
    const bsp_qnode *q = m->qnodes;
    int64_t sx = 1, sy = g->dim[0], sz = (int64_t)g->dim[0] * g->dim[1];
    int64_t c = z * sz + y * sy + x * sx;
    int32_t n = g->entry[c];
    if (n < 0)
        return;
    uint16_t clo[3] = {(uint16_t)x, (uint16_t)y, (uint16_t)z};
    uint16_t chi[3] = {(uint16_t)(x + 1), (uint16_t)(y + 1), (uint16_t)(z + 1)};
    double blo[3], bhi[3];
    bsp_entry_grid_box(g, cell, margin, clo, chi, blo, bhi);
    const bsp_qnode *plane[BSP_ENTRY_PROG_SEARCH];
    uint8_t t[1 << BSP_ENTRY_PROG_SEARCH];
    int planes = bsp_entry_prog_make(q, n, blo, bhi, plane, t);
    if (planes <= 0) {
        if (planes == 0)
            g->entry[c] = -(int32_t)t[0];
        return;
    }
    int is_wide = planes > BSP_ENTRY_PROG_PLANES;
    if (is_wide ? !g->max_wide : !g->max_progs)
        return;
    bsp_entry_prog prog;
    bsp_entry_wide wide;
    uint64_t table = 0;
    if (is_wide)
        bsp_entry_wide_pack(plane, t, planes, &wide);
    else
        bsp_entry_prog_pack(plane, t, planes, &prog, &table);
    int64_t near[3] = {x ? c - sx : -1, y ? c - sy : -1, z ? c - sz : -1};
    int32_t found = 0;
    for (int a = 0; a < 3 && !found; a++) {
        int32_t e = near[a] >= 0 ? g->entry[near[a]] : 0;
        if (e <= BSP_ENTRY_PROG_BASE &&
            bsp_entry_prog_equal(g, bsp_entry_grid_prog_index(e), &prog, table, is_wide ? &wide : NULL, n))
            found = e;
    }
    if (!found) {
        uint32_t i;
        if (is_wide) {
            if (g->num_wide == g->max_wide)
                return;
            g->wide[g->num_wide] = wide;
            i = g->max_progs + g->num_wide++;
        } else {
            if (g->num_progs == g->max_progs)
                return;
            g->progs[g->num_progs] = prog;
            g->tables[g->num_progs] = table;
            i = g->num_progs++;
        }
        g->prog_nodes[i] = n;
        found = BSP_ENTRY_PROG_BASE - (int32_t)i;
    }
    g->entry[c] = found;
}

/* Gives each cell of g whose walk starts at a node the contents of its
 * leaf when its restricted tree has no plane that matters, else a
 * program when it needs at most BSP_ENTRY_PROG_PLANES planes and there is
 * room (g->max_progs); other cells keep their entry node. A cell shares
 * the program of its x, y or z neighbour when equal (a wall's plane
 * crosses rows of cells alike). */
static void bsp_entry_grid_build_progs(const bsp_model *m, bsp_entry_grid *g, const double cell[3],
                                       const double margin[3])
{
    g->num_progs = 0;
    g->num_wide = 0;
    /* Tile by tile, so that neighbouring cells walk nodes still in cache;
     * every x, y, z neighbour below a cell still comes before it. */
    const int32_t t = BSP_ENTRY_PROG_TILE;
    for (int32_t tz = 0; tz < g->dim[2]; tz += t)
        for (int32_t ty = 0; ty < g->dim[1]; ty += t)
            for (int32_t tx = 0; tx < g->dim[0]; tx += t)
                for (int32_t i = 0; i < t * t * t; i++) {
                    int32_t x = tx + i % t, y = ty + i / t % t, z = tz + i / (t * t);
                    if (x >= g->dim[0] || y >= g->dim[1] || z >= g->dim[2])
                        continue;
                    bsp_entry_grid_prog_cell(m, g, cell, margin, x, y, z);
                }
}


void bsp_entry_grid_build(const bsp_model *m, int k, bsp_entry_grid *g, size_t budget)
{
    bsp_entry_grid_build_grown(m, k, g, budget, 0.0, 0);
    g->sweep_leaves = g->dim[0] ? bsp_entry_grid_sweep_leaves(m, k) : 0;
}

void bsp_entry_grid_build_grown(const bsp_model *m, int k, bsp_entry_grid *g, size_t budget, double grow,
                                int nodes_only)
{
    int32_t *cells = g->entry;
    bsp_entry_prog *progs = g->progs;
    uint64_t *tables = g->tables;
    int32_t *prog_nodes = g->prog_nodes;
    uint32_t max_progs = g->max_progs;
    bsp_entry_wide *wide = g->wide;
    uint32_t max_wide = g->max_wide;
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
    g->progs = progs;
    g->tables = tables;
    g->prog_nodes = prog_nodes;
    g->max_progs = progs && tables && prog_nodes && grow == 0.0 && !nodes_only ? max_progs : 0;
    /* wide programs only beside room for programs: program 0 stands in for
     * none in bsp_entry_grid_start, so it is defined before any cell runs it */
    g->wide = wide;
    g->max_wide = g->max_progs && wide ? max_wide : 0;
    if (g->max_progs) {
        memset(&progs[0], 0, sizeof progs[0]);
        tables[0] = 0;
        prog_nodes[0] = 0;
    }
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
    if (grow == 0.0 && !nodes_only)
        bsp_entry_grid_build_progs(m, g, cell, margin);
}

int bsp_entry_grid_sweep_leaves(const bsp_model *m, int k)
{
    const bsp_hull *h = &m->hulls[k];
    if (h->root < 0)
        return 1;
    /* Depth first with an explicit stack: when a node comes off it, path[0
     * .. depth) are its ancestors' planes (its siblings' subtrees, walked
     * in between, are all deeper). A valid model's depth is at most
     * BSP_MAX_DEPTH, and the stack holds at most one pending sibling per
     * level. */
    int32_t path[BSP_MAX_DEPTH];
    struct {
        int32_t node, depth;
    } stack[BSP_MAX_DEPTH + 2];
    int sp = 0;
    stack[sp].node = h->root;
    stack[sp++].depth = 0;
    while (sp > 0) {
        sp--;
        int32_t n = stack[sp].node, d = stack[sp].depth;
        int32_t plane = m->qnodes[n].plane;
        if (d >= BSP_MAX_DEPTH)
            return 0;
        for (int32_t i = 0; i < d; i++)
            if (path[i] == plane)
                return 0;
        path[d] = plane;
        for (int c = 1; c >= 0; c--) {
            int32_t child = m->qnodes[n].child[c];
            if (child >= 0) {
                if (sp == BSP_MAX_DEPTH + 2)
                    return 0;
                stack[sp].node = child;
                stack[sp++].depth = d + 1;
            }
        }
    }
    return 1;
}
