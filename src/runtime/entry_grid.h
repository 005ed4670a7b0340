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
 * bsp_entry_grid_sweep_leaves); one with its ends in two neighbouring
 * cells is answered by the contents of the box of cells between them when
 * the box holds only leaves of them (sweep_boxes,
 * bsp_entry_grid_build_sweep_boxes). */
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
    uint8_t *sweep_boxes; /* [cells] or NULL: bit j (j = dx | dy << 1 | dz << 2, 0..7) set when the
                             box from this cell to the cell (dx, dy, dz) further holds only leaves of
                             this cell's contents (bsp_entry_grid_build_sweep_boxes); bit 0 is the
                             cell alone */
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
 * answers from them alone: start solid and all solid when they block,
 * free to the end when not, whatever leaves follow).
 *
 * Contents: when both ends fall in one cell holding contents, or in two
 * neighbouring cells (across a face, an edge or a corner) whose box
 * g->sweep_boxes marks as holding only leaves of one contents. Why that is the walk's answer, bit
 * for bit: the walk from the root tests both ends at every node and, while
 * they lie on one side, sends the whole segment there
 * (bsp_trace_walk_as), so every leaf it reaches lies below a path of which
 * every node either sends both ends to the child taken or has them on two
 * sides. Both ends lie in the box grown by its margin (bsp_entry_grid_cell
 * puts a point in a cell only inside the cell grown by less than it,
 * entry_grid.c), and the box is convex; a node whose plane leaves the
 * grown box on one side, by the walks' own float arithmetic
 * (bsp_entry_grid_side, the plane diff of bsp_trace_plane_diff), has both
 * ends on that side and never sends a piece to the other. So every path
 * the walk takes is a path of the box's restricted tree, and every leaf it
 * meets is a leaf of that tree, all of one contents. No bound on the
 * rounding of the walk's cuts enters: wherever it cuts, each piece follows
 * a path of the restricted tree.
 *
 * A node: when both ends fall in one cell whose entry is a node (or a
 * program, which stands for one). Every node above it sends every point of
 * the cell to one child, so two ends in the cell reach it together, as
 * the walk from the root does, with nothing cut, pushed or seen.
 *
 * Both ends in one cell holding contents answer from the cell's entry,
 * without its box bit: when no plane repeats on any path
 * (bsp_entry_grid_sweep_leaves), its contents are the one value of a
 * table over every combination of sides of the planes crossing it, so
 * every leaf of its restricted tree has them, as the argument above needs.
 * Ends in two cells with one entry node could start there
 * too, but that is 3% of E1M1's short sweeps, and the second cell's loads
 * cost more than the nodes they save (callgrind, E1M1: 2.65 against 1.75
 * L1 misses a sweep, 420 against 412 instructions). */
#if defined(__GNUC__)
#define BSP_ENTRY_INLINE inline __attribute__((always_inline))
#else
#define BSP_ENTRY_INLINE inline
#endif

#if defined(__SSE2__)
/* v[0..2] in lanes 0..2, lane 3 zero: two loads and a move (GCC made
 * four moves and a trip through the stack of _mm_setr_ps). */
static inline __m128 bsp_entry_load3(const float v[3])
{
    return _mm_movelh_ps(_mm_loadl_pi(_mm_setzero_ps(), (const __m64 *)(const void *)v), _mm_load_ss(v + 2));
}
#endif

/* Inlined into its callers (trace.c's short sweep): called, it cost a
 * sweep about 20 instructions of moves and saves. */
static BSP_ENTRY_INLINE int32_t bsp_entry_grid_sweep_start(const bsp_entry_grid *g, int32_t root,
                                                           const float s[3], const float e[3])
{
#if defined(__SSE2__)
    /* bsp_entry_grid_cell's arithmetic for both ends, the three axes as
     * one packed operation per term (the same float operations, rounded
     * alike), the range tests and the neighbour test in one branch.
     * origin, scale and limit are read four floats at a time, each with
     * the next field's first float in lane 3, which the masks drop. */
    __m128 o = _mm_loadu_ps(g->origin), sc = _mm_loadu_ps(g->scale), lim = _mm_loadu_ps(g->limit);
    __m128 fs = _mm_mul_ps(_mm_sub_ps(bsp_entry_load3(s), o), sc);
    __m128 fe = _mm_mul_ps(_mm_sub_ps(bsp_entry_load3(e), o), sc);
    __m128 zero = _mm_setzero_ps();
    __m128 in = _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(fs, zero), _mm_cmplt_ps(fs, lim)),
                           _mm_and_ps(_mm_cmpge_ps(fe, zero), _mm_cmplt_ps(fe, lim)));
    __m128i is = _mm_cvttps_epi32(fs);
    __m128i d = _mm_sub_epi32(_mm_cvttps_epi32(fe), is);
    __m128i far = _mm_or_si128(_mm_cmpgt_epi32(d, _mm_set1_epi32(1)), _mm_cmplt_epi32(d, _mm_set1_epi32(-1)));
    unsigned bad = ((unsigned)_mm_movemask_ps(in) ^ 7u) | (unsigned)_mm_movemask_ps(_mm_castsi128_ps(far));
    if (bad & 7u)
        return root;
    /* the low corner of the box of the two cells: is + min(d, 0) */
    __m128i lo = _mm_add_epi32(is, _mm_and_si128(d, _mm_srai_epi32(d, 31)));
    int32_t x = _mm_cvtsi128_si32(lo), y = _mm_cvtsi128_si32(_mm_shuffle_epi32(lo, 1)),
            z = _mm_cvtsi128_si32(_mm_shuffle_epi32(lo, 2));
    unsigned j = ~(unsigned)_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(d, _mm_setzero_si128()))) & 7u;
#else
    float fxs = (s[0] - g->origin[0]) * g->scale[0], fxe = (e[0] - g->origin[0]) * g->scale[0];
    float fys = (s[1] - g->origin[1]) * g->scale[1], fye = (e[1] - g->origin[1]) * g->scale[1];
    float fzs = (s[2] - g->origin[2]) * g->scale[2], fze = (e[2] - g->origin[2]) * g->scale[2];
    int in = (fxs >= 0.0f) & (fxs < g->limit[0]) & (fys >= 0.0f) & (fys < g->limit[1]) & (fzs >= 0.0f) &
             (fzs < g->limit[2]) & (fxe >= 0.0f) & (fxe < g->limit[0]) & (fye >= 0.0f) & (fye < g->limit[1]) &
             (fze >= 0.0f) & (fze < g->limit[2]);
    if (!in)
        return root;
    int32_t xs = (int32_t)fxs, ys = (int32_t)fys, zs = (int32_t)fzs;
    int32_t dx = (int32_t)fxe - xs, dy = (int32_t)fye - ys, dz = (int32_t)fze - zs;
    if (((uint32_t)(dx + 1) > 2u) | ((uint32_t)(dy + 1) > 2u) | ((uint32_t)(dz + 1) > 2u))
        return root;
    /* the low corner of the box of the two cells */
    int32_t x = xs + (dx < 0 ? dx : 0), y = ys + (dy < 0 ? dy : 0), z = zs + (dz < 0 ? dz : 0);
    unsigned j = (unsigned)(dx != 0) | (unsigned)(dy != 0) << 1 | (unsigned)(dz != 0) << 2;
#endif
    int32_t c = (z * g->dim[1] + y) * g->dim[0] + x;
    if (j) {
        /* two cells: the byte's load only here (one cell needs only its
         * entry: on gen 3,000, where 87% of short sweeps have both ends in
         * one cell, loading it for every sweep made 3.84 against 2.96 L1
         * misses a sweep) */
        if (!g->sweep_boxes || !((g->sweep_boxes[c] >> j) & 1u))
            return root;
        return g->entry[c];
    }
    int32_t a = g->entry[c];
    if (a < 0 && a > BSP_ENTRY_PROG_BASE)
        return g->sweep_leaves ? a : root;
    a = bsp_entry_grid_cell_node(g, a);
    return a >= 0 ? a : root;
}

/* Nodes of a box's restricted tree bsp_entry_grid_box_contents keeps
 * pending, and nodes it tests, at most. */
#define BSP_ENTRY_BOX_NODES 16
#ifndef BSP_ENTRY_BOX_TESTS
#define BSP_ENTRY_BOX_TESTS 64
#endif

struct bsp_qnode;

/* The contents every leaf below node n of the tree restricted to the box
 * [lo, hi] has, or 0 when two of them differ (or when the search would
 * test more than BSP_ENTRY_BOX_TESTS nodes). The restricted
 * tree is the one bsp_entry_prog_make builds: a node whose plane leaves the
 * box on one side, with the float arithmetic of the walks and its rounding
 * bound (entry_grid.c, bsp_entry_grid_side), stands for that side's child.
 * No allocation, no recursion. */
int32_t bsp_entry_grid_box_contents(const struct bsp_qnode *q, int32_t n, const double lo[3], const double hi[3]);

/* Fills g->sweep_boxes for the grid of world hull k of m, just built: for
 * each cell holding contents, the boxes of two to eight cells with this
 * cell at their low corner whose restricted tree
 * (bsp_entry_grid_box_contents) has only leaves of those contents, each
 * grown by a margin that holds every point bsp_entry_grid_cell puts in one
 * of their cells. No allocation. */
void bsp_entry_grid_build_sweep_boxes(const struct bsp_model *m, int k, bsp_entry_grid *g);

#endif
