/* The entry grid: a coarse uniform grid over each world hull (submodel 0)
 * whose cells hold the deepest node whose region contains the whole cell,
 * or the contents of the leaf that does, or a cell program: the tree
 * below that node restricted to the cell, when at most four planes of it
 * matter there (eight: a wide program), as a table of contents over their
 * sides. A point query starts at its cell's entry instead of the root,
 * and in a cell with a program its answer is four (eight) independent
 * plane tests and a table lookup, with no branch on the point. Derived from the tree when a model is
 * built or loaded (never stored in the file). Built by entry_grid.c, read
 * by query.c; a world builds its own with grown cells for its insertions
 * (bsp_entry_grid_build_grown, world.c), without programs. A short sweep
 * with both ends in one cell starts at the cell's entry node, or is
 * answered by the cell's contents (trace.c, bsp_trace_short_start;
 * bsp_entry_grid_sweep_leaves). */
#ifndef BSP_ENTRY_GRID_H
#define BSP_ENTRY_GRID_H

#include <stddef.h>
#include <stdint.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

/* Cells one hull's grid may have, at most (4 bytes each). */
#define BSP_ENTRY_GRID_MAX_CELLS (1u << 16)

/* Planes a cell program tests at most. */
#define BSP_ENTRY_PROG_PLANES 4
/* An entry at or below this names cell program BSP_ENTRY_PROG_BASE - entry
 * (the contents are -1 .. -6). */
#define BSP_ENTRY_PROG_BASE (-8)

/* A cell program: the tree below a cell's entry node restricted to the
 * cell. Every node whose plane leaves the cell on one side is replaced by
 * that side's child; what remains crosses the cell, and when that is at
 * most BSP_ENTRY_PROG_PLANES distinct planes the cell's leaf is a function
 * of their sides alone: table nibble `mask` (bit j set when the point is
 * behind plane j) holds minus the contents. Planes are stored across (x of
 * all four, then y, ...) so the four tests are independent; unused slots
 * are zero planes, behind which no finite point lies. 64 bytes. */
typedef struct bsp_entry_prog {
    float nx[BSP_ENTRY_PROG_PLANES], ny[BSP_ENTRY_PROG_PLANES], nz[BSP_ENTRY_PROG_PLANES];
    float dist[BSP_ENTRY_PROG_PLANES];
} bsp_entry_prog;

/* Planes a wide cell program tests at most. */
#define BSP_ENTRY_WIDE_PLANES 8

/* A wide cell program: as bsp_entry_prog, for a cell where five to eight
 * planes matter (3-14% of the volume of the bench's generated level and
 * terrain, against 1-4% on E1M1; tests/bench/bench_query.c). The eight
 * tests are independent, so a point pays them in parallel and no branch
 * depends on its sides; the table has a nibble per combination of sides,
 * table[mask >> 1] holding mask's entry in its low nibble when mask is
 * even, its high one when odd. 256 bytes, four cache lines, of which a
 * query reads three (the planes and one line of the table). */
typedef struct bsp_entry_wide {
    float nx[BSP_ENTRY_WIDE_PLANES], ny[BSP_ENTRY_WIDE_PLANES], nz[BSP_ENTRY_WIDE_PLANES];
    float dist[BSP_ENTRY_WIDE_PLANES];
    uint8_t table[1 << (BSP_ENTRY_WIDE_PLANES - 1)];
} bsp_entry_wide;

typedef struct bsp_entry_grid {
    float origin[3];      /* the grid's low corner */
    float scale[3];       /* cells per unit along each axis */
    float limit[3];       /* dim[] as floats, for the range test */
    int32_t dim[3];       /* cells per axis; all 0 when the hull has no grid */
    int32_t *entry;       /* [dim[0] * dim[1] * dim[2]], x fastest: node >= 0, contents -1 .. -6, or a
                             program <= BSP_ENTRY_PROG_BASE (index BSP_ENTRY_PROG_BASE - entry: a
                             program below max_progs, a wide program from there) */
    bsp_entry_prog *progs; /* [max_progs], 64-byte aligned; NULL: no programs */
    uint64_t *tables;      /* [max_progs]: program i's table */
    int32_t *prog_nodes;   /* [max_progs + max_wide]: the entry node program i stands for (sweeps start
                              there); wide program j is program max_progs + j */
    uint32_t num_progs, max_progs;
    bsp_entry_wide *wide;  /* [max_wide], 64-byte aligned; NULL: no wide programs */
    uint32_t num_wide, max_wide;
    int32_t sweep_leaves; /* 1: a sweep with both ends in a cell holding contents lies in leaves of
                             those contents alone (bsp_entry_grid_sweep_leaves) */
} bsp_entry_grid;

struct bsp_model;

/* Cells each world hull's grid gets in a model of num_nodes nodes. */
size_t bsp_entry_grid_cells_for(size_t num_nodes);
/* Room for cell programs each world hull's grid gets. */
size_t bsp_entry_grid_progs_for(size_t num_nodes);
/* Room for wide cell programs each world hull's grid gets. */
size_t bsp_entry_grid_wide_for(size_t num_nodes);

/* Builds the grid of world hull k of m (submodel 0, hull k) into g, whose
 * entry points to room for `budget` cells, and progs, tables and
 * prog_nodes to room for max_progs programs (or are NULL: no programs;
 * past max_progs a cell keeps its entry node). The model must be valid.
 * Leaves g without cells (dim 0) for a hull too small to gain from one.
 * No allocation. */
void bsp_entry_grid_build(const struct bsp_model *m, int k, bsp_entry_grid *g, size_t budget);
/* As bsp_entry_grid_build, for walks of spheres rather than points (the
 * world's insertion): each cell holds the deepest node whose region
 * contains the cell grown by `grow` units on every side, so that a sphere
 * of radius below grow centred in the cell crosses no plane above it;
 * with nodes_only the node above a leaf instead of the leaf's contents
 * (the walk must learn which of its two leaves it is). */
void bsp_entry_grid_build_grown(const struct bsp_model *m, int k, bsp_entry_grid *g, size_t budget, double grow,
                                int nodes_only);

/* Whether a sweep whose two ends fall in one cell that holds contents
 * (not a node, not a program) meets only leaves of those contents in the
 * walk of src/runtime/trace.c: 1 when no plane repeats on any path from
 * hull k's root to a leaf. Such a cell's contents are the one value of a
 * table over every combination of sides of the planes crossing the cell
 * (bsp_entry_prog_make), and the walk reaches a leaf through a choice of
 * side at each such plane, so with distinct planes on its path every leaf
 * it reaches is one of the table's. A plane met twice on one path would
 * share one slot of the table while the walk, cutting the segment at
 * rounded fractions, might take it on both sides. The model must be
 * valid. No allocation. */
int bsp_entry_grid_sweep_leaves(const struct bsp_model *m, int k);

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

/* The sides of p of four planes stored across (nx[0..3], ny[0..3], ...):
 * bit j set when p is behind plane j. Each test is the tree walk's
 * (query.c) term for term, (nx * x + ny * y) + nz * z - dist in float with
 * one rounding per operation, so each side is the walk's. With SSE the
 * four run as one packed operation per term: the same operations on the
 * same floats, rounded alike (x86-64's scalar float arithmetic is SSE's
 * too), in a tenth of the instructions (callgrind, E1M1: 50 -> 10 a
 * program). Unaligned loads: a test's grid may keep its programs anywhere. */
static inline unsigned bsp_entry_sides4(const float *nx, const float *ny, const float *nz, const float *dist,
                                        const float p[3])
{
#if defined(__SSE2__)
    __m128 d = _mm_add_ps(_mm_mul_ps(_mm_loadu_ps(nx), _mm_set1_ps(p[0])),
                          _mm_mul_ps(_mm_loadu_ps(ny), _mm_set1_ps(p[1])));
    d = _mm_sub_ps(_mm_add_ps(d, _mm_mul_ps(_mm_loadu_ps(nz), _mm_set1_ps(p[2]))), _mm_loadu_ps(dist));
    return (unsigned)_mm_movemask_ps(_mm_cmplt_ps(d, _mm_setzero_ps()));
#else
    /* written out: a loop is not unrolled at -O2, and its branch costs */
    float d0 = nx[0] * p[0] + ny[0] * p[1] + nz[0] * p[2] - dist[0];
    float d1 = nx[1] * p[0] + ny[1] * p[1] + nz[1] * p[2] - dist[1];
    float d2 = nx[2] * p[0] + ny[2] * p[1] + nz[2] * p[2] - dist[2];
    float d3 = nx[3] * p[0] + ny[3] * p[1] + nz[3] * p[2] - dist[3];
    return (unsigned)(d0 < 0.0f) | (unsigned)(d1 < 0.0f) << 1 | (unsigned)(d2 < 0.0f) << 2 |
           (unsigned)(d3 < 0.0f) << 3;
#endif
}

/* The contents program i of g gives p. */
static inline int32_t bsp_entry_prog_run(const bsp_entry_grid *g, uint32_t i, const float p[3])
{
    const bsp_entry_prog *r = &g->progs[i];
    unsigned mask = bsp_entry_sides4(r->nx, r->ny, r->nz, r->dist, p);
    return -(int32_t)((g->tables[i] >> (4 * mask)) & 15u);
}

/* The contents wide program w gives p: as bsp_entry_prog_run, eight
 * tests in two groups of four. */
static inline int32_t bsp_entry_wide_run(const bsp_entry_wide *w, const float p[3])
{
    unsigned mask = bsp_entry_sides4(w->nx, w->ny, w->nz, w->dist, p) |
                    bsp_entry_sides4(w->nx + 4, w->ny + 4, w->nz + 4, w->dist + 4, p) << 4;
    return -(int32_t)((w->table[mask >> 1] >> (4 * (mask & 1))) & 15u);
}

/* Program index of a cell entry: below max_progs a program, from there a
 * wide program, anything else (nodes, contents) far above both. Unsigned,
 * so that no entry overflows. */
static inline uint32_t bsp_entry_grid_prog_index(int32_t e)
{
    return (uint32_t)BSP_ENTRY_PROG_BASE - (uint32_t)e;
}

/* The start of a walk for p from cell c of g. A wide program answers on a
 * branch of its own (a tenth of the cells at most, see bsp_entry_wide);
 * the rest without a branch on the cell: its program's answer when it has
 * one, else its entry. Program 0 runs in place of none (g must have room
 * for one, max_progs > 0: the build leaves it defined) and its answer is
 * masked off. */
static inline int32_t bsp_entry_grid_start(const bsp_entry_grid *g, int32_t c, const float p[3])
{
    int32_t e = g->entry[c];
    uint32_t i = bsp_entry_grid_prog_index(e);
    if (i - g->max_progs < g->num_wide)
        return bsp_entry_wide_run(&g->wide[i - g->max_progs], p);
    uint32_t is = 0u - (uint32_t)(i < g->max_progs);
    uint32_t r = (uint32_t)bsp_entry_prog_run(g, i & is, p);
    return (int32_t)((r & is) | ((uint32_t)e & ~is));
}

/* As bsp_entry_grid_start with no branch on the cell at all, for walks
 * that interleave points (query.c's lanes, where a mispredicted branch
 * throws away every lane's work): a wide program's cell gives the node it
 * stands for, which the walk then takes down. g must have room for a
 * program (max_progs > 0: the build leaves program 0 defined). */
static inline int32_t bsp_entry_grid_lane_start(const bsp_entry_grid *g, int32_t c, const float p[3])
{
    int32_t e = g->entry[c];
    uint32_t i = bsp_entry_grid_prog_index(e);
    uint32_t is = 0u - (uint32_t)(i < g->max_progs), wide = 0u - (uint32_t)(i - g->max_progs < g->num_wide);
    uint32_t r = (uint32_t)bsp_entry_prog_run(g, i & is, p);
    uint32_t node = (uint32_t)g->prog_nodes[i & wide];
    return (int32_t)((r & is) | (node & wide) | ((uint32_t)e & ~(is | wide)));
}

/* Where a point walk for p may start in place of root: p's cell's leaf
 * contents, its program's answer, or its entry node; root when p lies
 * outside the grid. Each gives the root walk's leaf bit for bit
 * (entry_grid.c; tests/test_entry_grid.c). */
static inline int32_t bsp_entry_grid_point_start(const bsp_entry_grid *g, int32_t root, const float p[3])
{
    int32_t c = bsp_entry_grid_cell(g, p);
    if (c < 0)
        return root;
    int32_t e = g->entry[c];
    if (e > BSP_ENTRY_PROG_BASE)
        return e;
    uint32_t i = bsp_entry_grid_prog_index(e);
    return i < g->max_progs ? bsp_entry_prog_run(g, i, p) : bsp_entry_wide_run(&g->wide[i - g->max_progs], p);
}

/* The node a cell's entry sends every point of the cell to (the entry
 * node, or the one its program or wide program stands for), or -1 when
 * the cell holds contents. */
static inline int32_t bsp_entry_grid_cell_node(const bsp_entry_grid *g, int32_t entry)
{
    if (entry <= BSP_ENTRY_PROG_BASE)
        return g->prog_nodes[bsp_entry_grid_prog_index(entry)];
    return entry >= 0 ? entry : -1;
}

/* Where the whole-segment walk of a short segment s-e (trace.c) may start
 * in place of the root without changing a bit of its result: a node, or
 * contents when the walk would meet only leaves of those contents (then it
 * answers from them alone). The walk tests both ends at every node and,
 * while they lie on one side, sends the whole segment there, cutting
 * nothing (bsp_trace_walk_as). Every node above a cell's entry node sends
 * every point of the cell to one child with the walks' own arithmetic,
 * the plane diff of bsp_trace_plane_diff (entry_grid.c grows the cell by
 * the rounding of bsp_entry_grid_cell and the dot product), so two ends in
 * the cell reach that node together, as the walk from the root does, with
 * nothing cut, pushed or seen. When both ends fall in one cell holding
 * contents, every leaf below the planes crossing the cell has those
 * contents, and with no plane repeated on a path
 * (bsp_entry_grid_sweep_leaves) every leaf the walk can reach there is one
 * of them: the walk answers from its first leaf, start solid when the
 * contents block and free to the end when not, whatever leaves follow. */
static inline int32_t bsp_entry_grid_sweep_start(const bsp_entry_grid *g, int32_t root, const float s[3],
                                                 const float e[3])
{
    int32_t cs = bsp_entry_grid_cell(g, s), ce = bsp_entry_grid_cell(g, e);
    if ((cs | ce) < 0)
        return root;
    /* Ends in two cells with one entry node could start there too, but
     * that is 3% of E1M1's short sweeps, and the second cell's loads cost
     * more than the nodes they save (callgrind, E1M1: 2.65 against 1.75 L1
     * misses a sweep, 420 against 412 instructions). */
    if (cs != ce)
        return root;
    int32_t a = g->entry[cs];
    if (a < 0 && a > BSP_ENTRY_PROG_BASE)
        return g->sweep_leaves ? a : root;
    a = bsp_entry_grid_cell_node(g, a);
    return a >= 0 ? a : root;
}

#endif
