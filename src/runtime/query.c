/* Point contents: a loop down one hull's tree. A point follows a single
 * path, so the walk needs neither recursion nor a stack (FAQ 1.23); child >
 * parent, validated at load, makes it terminate.
 *
 * The walk runs over qnodes (the plane inlined in the node) with one dot
 * product per level, no branch on the plane type: axial planes are stored
 * as exact +axis normals, so the dot product equals the axial test
 * p[axis] - dist exactly. Inlining the plane removes one dependent load
 * per level; it beat the classic nodes[] + planes[] + plane-type branch by
 * about 1.5x.
 *
 * The child is picked by a branch, with the leaf test repeated on each
 * side, not by index (child[d < 0]): a query is a chain of dependent
 * loads, and an index makes every next load wait for the dot product,
 * while a predicted branch starts it at once. Measured with
 * tests/bench/bench_query.c (medians of 5 interleaved runs, E1M1 hull 0):
 * 9.9 -> 13.1 M queries/s on uniform random points, 19 -> 44 M/s on a
 * random walk of 8-unit steps, whose successive points take mostly the
 * same branches; the FAQ's recursion does 8.8 and 19. Also measured
 * there: prefetching the back child (+2% uniform, -10% walk), a while
 * loop with one shared leaf test and an "unlikely" hint (-5%, -3%), two
 * levels per step (-10%, -43%).
 *
 * Both start at the cell of the entry grid (entry_grid.h) that holds the point,
 * when the hull has one. Without cell programs that left 3.2 nodes a
 * uniform random point on E1M1 instead of 10.8, and 85% of the time went
 * to mispredicted branches in that walk below the cell (19 M/s). A cell
 * program answers its cell without a branch, and leaf cells and program
 * cells take one path (bsp_entry_grid_start: the program runs in both and
 * its answer is masked in), so a walk is left only where more than four
 * planes matter: 0.5 nodes a point on E1M1, 2.2 on a dense generated
 * level (tests/bench/bench_counts.c); 2.4x the rate on E1M1 (README).
 * A cell where five to eight planes matter holds a wide program, run on
 * a branch of its own (bsp_entry_grid_start); the lanes take such a cell
 * down the tree from the node it stands for instead, without a branch
 * (bsp_entry_grid_lane_start). Walks are left in 0.2-0.5% of E1M1's
 * uniform points, 17-36% of the generated level's, 22% of the terrain's
 * (tests/bench/bench_query.c, points_node).
 *
 * bsp_point_contents_many walks BSP_QUERY_LANES points at a time, one step
 * of each in turn, refilling a lane as soon as its point reaches a leaf:
 * the lanes' loads are independent, so their latencies overlap. There the
 * index select stays: a mispredicted branch would throw away the work of
 * all lanes (a branching step measured 4x slower). */
#include "model.h"

#include <math.h>

#define BSP_QUERY_LANES 8 /* as many as BSP_LANE_STEP lines below */

static inline int32_t bsp_walk(const bsp_qnode *q, int32_t n, const float p[3])
{
    if (n < 0)
        return n;
    for (;;) {
        const bsp_qnode *node = &q[n];
        float d = node->normal[0] * p[0] + node->normal[1] * p[1] + node->normal[2] * p[2] - node->dist;
        if (d < 0.0f) {
            n = node->child[1];
            if (n < 0)
                return n;
        } else {
            n = node->child[0];
            if (n < 0)
                return n;
        }
    }
}

/* Where a walk for p may start: the entry grid's cell (entry_grid.h), which in
 * most cells of a real level is the leaf itself, else the root. */
static inline int32_t bsp_query_start(const bsp_model *m, const bsp_hull *h, const float p[3])
{
    const bsp_entry_grid *g = bsp_model_entry_grid(m, h);
    return g ? bsp_entry_grid_point_start(g, h->root, p) : h->root;
}

/* bsp_query_start for the lanes: a cell's program runs whether or not the
 * cell has one (program 0 stands in) and the answer is selected, so that
 * no branch depends on the cell (a mispredicted one would discard every
 * lane's work). */
static inline int32_t bsp_query_start_lane(const bsp_entry_grid *g, const bsp_hull *h, const float p[3])
{
    if (!g)
        return h->root;
    int32_t c = bsp_entry_grid_cell(g, p);
    if (c < 0)
        return h->root;
    return g->max_progs ? bsp_entry_grid_lane_start(g, c, p) : g->entry[c];
}

int bsp_point_contents(const bsp_model *m, const bsp_hull *h, const float p[3])
{
    /* misuse answers SOLID in every build, as the header says */
    int usable = p && bsp_model_owns_hull(m, h);
    if (!usable)
        return BSP_CONTENTS_SOLID;
    /* A point the grid holds is finite: its test comes first, so that the
     * common case skips the separate finiteness check. */
    const bsp_entry_grid *g = bsp_model_entry_grid(m, h);
    if (g) {
        int32_t c = bsp_entry_grid_cell(g, p);
        if (c >= 0)
            return bsp_walk(m->qnodes, g->max_progs ? bsp_entry_grid_start(g, c, p) : g->entry[c], p);
    }
    if (!bsp_finite3(p))
        return BSP_CONTENTS_SOLID;
    return bsp_walk(m->qnodes, h->root, p);
}

/* One step of one lane: a node lane descends a level; a lane at a leaf
 * writes its result and takes the next point (a non-finite point starts at
 * a SOLID leaf, so its answer is written on the lane's next turn). The
 * lanes are separate scalars, not arrays, so that they stay in registers
 * at -O2; a loop over lane arrays measured about 20% slower. */
#define BSP_LANE_STEP(nd, ix)                                                                            \
    do {                                                                                                 \
        if (nd >= 0) {                                                                                   \
            const bsp_qnode *q_ = &q[nd];                                                                \
            const float *p_ = points + 3 * ix;                                                           \
            float d_ = q_->normal[0] * p_[0] + q_->normal[1] * p_[1] + q_->normal[2] * p_[2] - q_->dist; \
            nd = q_->child[d_ < 0.0f];                                                                   \
        } else if (ix < n) {                                                                             \
            out[ix] = nd;                                                                                \
            BSP_LANE_FILL(nd, ix);                                                                       \
        }                                                                                                \
    } while (0)

#define BSP_LANE_FILL(nd, ix)                                                                            \
    do {                                                                                                 \
        if (next < n) {                                                                                  \
            ix = next++;                                                                                 \
            nd = bsp_finite3(points + 3 * ix) ? bsp_query_start_lane(g, h, points + 3 * ix)             \
                                              : BSP_CONTENTS_SOLID;                                      \
        } else {                                                                                         \
            ix = n;                                                                                      \
            live--;                                                                                      \
        }                                                                                                \
    } while (0)

void bsp_point_contents_many(const bsp_model *m, const bsp_hull *h, const float *points, size_t n, int *out)
{
    int usable = bsp_model_owns_hull(m, h);
    if (!out)
        return;
    if (!usable || !points) {
        for (size_t i = 0; i < n; i++)
            out[i] = BSP_CONTENTS_SOLID;
        return;
    }
    const bsp_entry_grid *g = bsp_model_entry_grid(m, h);
    const bsp_qnode *q = m->qnodes;
    size_t next = 0;
    int live = BSP_QUERY_LANES;
    int32_t n0 = -1, n1 = -1, n2 = -1, n3 = -1, n4 = -1, n5 = -1, n6 = -1, n7 = -1;
    size_t i0 = n, i1 = n, i2 = n, i3 = n, i4 = n, i5 = n, i6 = n, i7 = n;
    BSP_LANE_FILL(n0, i0);
    BSP_LANE_FILL(n1, i1);
    BSP_LANE_FILL(n2, i2);
    BSP_LANE_FILL(n3, i3);
    BSP_LANE_FILL(n4, i4);
    BSP_LANE_FILL(n5, i5);
    BSP_LANE_FILL(n6, i6);
    BSP_LANE_FILL(n7, i7);
    while (live) {
        BSP_LANE_STEP(n0, i0);
        BSP_LANE_STEP(n1, i1);
        BSP_LANE_STEP(n2, i2);
        BSP_LANE_STEP(n3, i3);
        BSP_LANE_STEP(n4, i4);
        BSP_LANE_STEP(n5, i5);
        BSP_LANE_STEP(n6, i6);
        BSP_LANE_STEP(n7, i7);
    }
}
