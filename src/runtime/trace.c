/* Exact segment sweeps through a hull's solid-leaf tree (FAQ 1.27, Arvo's
 * and Jansen's front-to-back partitioning of the segment, with the explicit
 * stack of FAQ 1.23 instead of recursion) and FAQ 1.14's midpoint
 * bisection. Query side: no allocation, no recursion, const model. */
#include "bsphull.h"
#include "brushtrace.h"
#include "mem.h"
#include "model.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

/* A piece of the segment still to walk: the subtree, the fractions it
 * spans, and the plane it was entered through at t0 (plane * 2 + 1 when
 * the solid lies on the plane's front, so that the outward normal is the
 * negated one). */
typedef struct bsp_trace_item {
    int32_t node;
    float t0, t1;
    int32_t enter;
} bsp_trace_item;

/* What the walk has seen of the leaves so far. A local of the walk that
 * only inlined phases touch, so that it stays in registers. */
typedef struct bsp_trace_leaves {
    int state;          /* 0 before the first leaf, 1 in the starting solid, 2 free */
    float free_from;    /* fraction where the free stretch before the hit began */
    int start_contents; /* of the starting solid */
} bsp_trace_leaves;

/* One sweep's inputs and the path its walk took, on the caller's stack
 * (ioquake3's traceWork_t): placing the end takes it instead of a dozen
 * parameters. The walk fills the inputs only at a hit, so that a sweep
 * without one pays for none of it; its per-node variables (node, t0, t1,
 * the stack pointer) stay locals of the loop, in registers. */
typedef struct bsp_trace_work {
    const bsp_model *m;
    const bsp_hull *h;
    const float *s, *e; /* start, end */
    float skin;
    uint32_t mask;      /* BSP_CONTENTS_BIT()s that block */
    /* Piecewise walks only: the nodes from the root down to the one walked
     * now, and path_len, the length of the part above the piece last taken
     * off the stack. A hit's piece always comes off the stack, and the free
     * point placed before it lies on the near side of the node that cut it,
     * so that part is the path the end's check starts along
     * (bsp_trace_contents_along): on E1M1 sweeps across the level it made
     * them about 7% faster, the check of the end being a tenth of their
     * time. path_len is 0 for the other walk: the check starts at the root. */
    int32_t path[BSP_MAX_DEPTH];
    int path_len;
} bsp_trace_work;

/* When the point backed off from the hit plane lands in solid after
 * rounding, it is pulled back towards the last certainly free point in
 * steps of 2^-8, 2^-7, ... 1 of the way: the first tries stay close to the
 * plane, the last one reaches the free point itself. */
#define BSP_TRACE_RETRIES 8

/* Placing the end runs once per hit; kept out of the walk's loop, it left
 * the loop's code measurably (about 3%) faster on short sweeps. */
#if defined(__GNUC__)
#define BSP_TRACE_NOINLINE __attribute__((noinline))
#define BSP_TRACE_INLINE inline __attribute__((always_inline))
#else
#define BSP_TRACE_NOINLINE
#define BSP_TRACE_INLINE inline
#endif

bsp_trace_options bsp_default_trace_options(void)
{
    bsp_trace_options o;
    o.skin = BSP_SKIN;
    o.blocking = BSP_BLOCK_DEFAULT;
    o.box_hulls = BSP_BOX_EXACT;
    return o;
}

/* Signed distance of v to a node's plane, computed exactly as the point
 * contents walk (src/query.c) computes it: the full dot product over the
 * node's inlined plane. Sweeps classify their end points with this
 * arithmetic, which is what makes "the end is never in solid" hold bit for
 * bit against bsp_point_contents. An axial plane's normal is exactly +axis,
 * so the axial shortcut v[type] - dist gives the same float (1 * x is x,
 * 0 * y is a zero, and adding a zero changes nothing but the sign of a
 * zero, which no test here can see); the walks take that shortcut, which
 * measured about 5% faster on E1M1, whose planes are mostly axial. */
static inline float bsp_trace_plane_diff(const bsp_qnode *q, const float v[3])
{
    return q->normal[0] * v[0] + q->normal[1] * v[1] + q->normal[2] * v[2] - q->dist;
}

static inline int bsp_trace_blocks(uint32_t mask, int contents)
{
    unsigned bit = (unsigned)(-(contents + 1));
    if (bit >= 32)
        return 1; /* unknown contents: treat as solid */
    return (int)((mask >> bit) & 1u);
}

static int bsp_trace_point_contents(const bsp_model *m, int32_t root, const float p[3])
{
    const bsp_qnode *q = m->qnodes;
    int32_t n = root;
    while (n >= 0) {
        const bsp_qnode *node = &q[n];
        float d = node->type < 3 ? p[node->type] - node->dist : bsp_trace_plane_diff(node, p);
        if (d < 0.0f)
            n = node->child[1];
        else
            n = node->child[0];
    }
    return n;
}

/* The contents at p, given the path[0..len) of nodes from the root down
 * that p is expected to follow: the path's nodes are known in advance, so
 * their tests do not wait for one another, and only where p leaves the path
 * (or below its end) does the ordinary walk take over. The same leaf as
 * bsp_trace_point_contents by construction. */
static int bsp_trace_contents_along(const bsp_model *m, const int32_t *path, int len,
                                    const float p[3])
{
    const bsp_qnode *q = m->qnodes;
    int32_t n = path[0];
    for (int k = 0; k < len; k++) {
        const bsp_qnode *node = &q[path[k]];
        float d = node->type < 3 ? p[node->type] - node->dist : bsp_trace_plane_diff(node, p);
        n = node->child[d < 0.0f];
        if (k + 1 == len || n != path[k + 1])
            break;
    }
    return bsp_trace_point_contents(m, n, p);
}

/* The contents at p as bsp_trace_point_contents from h's root gives them,
 * started where the entry grid lets a point walk start
 * (bsp_entry_grid_point_start). */
static int bsp_trace_contents_at(const bsp_model *m, const bsp_hull *h, const float p[3])
{
    const bsp_entry_grid *g = bsp_model_entry_grid(m, h);
    return bsp_trace_point_contents(m, g ? bsp_entry_grid_point_start(g, h->root, p) : h->root, p);
}

/* Where a short sweep on h starts: bsp_entry_grid_sweep_start on h's
 * grid, the root without one. */
static BSP_TRACE_INLINE int32_t bsp_trace_short_start(const bsp_model *m, const bsp_hull *h, const float s[3],
                                                      const float e[3])
{
    const bsp_entry_grid *g = bsp_model_entry_grid(m, h);
    return g ? bsp_entry_grid_sweep_start(g, h->root, s, e) : h->root;
}

static int bsp_trace_in_range3(const float v[3])
{
    return fabsf(v[0]) <= BSP_MAX_COORD && fabsf(v[1]) <= BSP_MAX_COORD &&
           fabsf(v[2]) <= BSP_MAX_COORD;
}

/* h must be one of m's hulls (not a copy), its root in range. The walks
 * read qnodes, which every built or loaded model has; a model assembled by
 * hand without them is refused rather than walked another way. */
static BSP_TRACE_INLINE int bsp_trace_hull_of(const bsp_model *m, const bsp_hull *h)
{
    if (!bsp_model_owns_hull(m, h))
        return 0;
    return h->root < 0 || ((uint32_t)h->root < m->num_nodes && m->qnodes != NULL);
}

/* The checks every query of this file shares; BSP_OK or the status. */
static int bsp_trace_check(const bsp_model *m, const bsp_hull *h, const float start[3],
                           const float end[3])
{
    if (!m || !h || !start || !end)
        return BSP_ERR_ARGUMENT;
    /* The range test fails for NaN and infinities too, so in the common
     * case it alone covers both; only a failure needs telling them apart. */
    if (!(bsp_trace_in_range3(start) & bsp_trace_in_range3(end))) {
        if (!bsp_finite3(start) || !bsp_finite3(end))
            return BSP_ERR_NONFINITE;
        return BSP_ERR_RANGE;
    }
    if (!bsp_trace_hull_of(m, h))
        return BSP_ERR_ARGUMENT;
    if (h->depth > BSP_MAX_DEPTH)
        return BSP_ERR_DEPTH;
    return BSP_OK;
}

static void bsp_trace_point_at(const double s[3], const double d[3], double t, float out[3])
{
    out[0] = (float)(s[0] + t * d[0]);
    out[1] = (float)(s[1] + t * d[1]);
    out[2] = (float)(s[2] + t * d[2]);
}

/* Places the end of a trace that entered plane `enter` at about fraction
 * t_hit: the crossing is recomputed in double from the plane itself (the
 * walk's float crossings only order the leaves), backed off by skin along
 * the segment, then verified against the tree and pulled back towards t_lo,
 * the start of the free stretch before the hit, if rounding put it inside.
 * Returns 0 when no free point was found. */
BSP_TRACE_NOINLINE static int bsp_trace_place_end(const bsp_trace_work *w, int32_t enter, double t_hit,
                                                  double t_lo, bsp_trace *tr)
{
    const bsp_model *m = w->m;
    const float *s = w->s, *e = w->e;
    const bsp_plane *hp = &m->planes[enter >> 1];
    double sign = (enter & 1) ? -1.0 : 1.0;
    double n[3] = {sign * hp->normal[0], sign * hp->normal[1], sign * hp->normal[2]};
    double dist = sign * hp->dist;
    double sd[3] = {s[0], s[1], s[2]};
    double dd[3] = {(double)e[0] - s[0], (double)e[1] - s[1], (double)e[2] - s[2]};
    double ds = n[0] * sd[0] + n[1] * sd[1] + n[2] * sd[2] - dist;
    double de = n[0] * e[0] + n[1] * e[1] + n[2] * e[2] - dist;
    double rate = ds - de; /* approach towards the plane per unit fraction */
    double t_end;

    if (rate > 0) {
        double t = ds / rate;
        if (t >= t_lo && t <= 1)
            t_hit = t;
        t_end = t_hit - (double)w->skin / rate;
    } else {
        t_end = t_lo;
    }
    if (!(t_end > t_lo))
        t_end = t_lo;

    double first = t_end;
    float p[3];
    int k = 0;
    for (;;) {
        bsp_trace_point_at(sd, dd, t_end, p);
        int c = w->path_len > 0 ? bsp_trace_contents_along(m, w->path, w->path_len, p)
                                : bsp_trace_contents_at(m, w->h, p);
        if (!bsp_trace_blocks(w->mask, c))
            break;
        if (k > BSP_TRACE_RETRIES)
            return 0;
        t_end = first - (first - t_lo) * ldexp(1.0, k - BSP_TRACE_RETRIES);
        k++;
    }

    tr->fraction = (float)t_end;
    if (tr->fraction >= 1.0f)
        tr->fraction = nextafterf(1.0f, 0.0f);
    memcpy(tr->end, p, sizeof p);
    /* negated, + 0.0f so that zero components stay +0 */
    tr->plane.normal[0] = (enter & 1) ? -hp->normal[0] + 0.0f : hp->normal[0];
    tr->plane.normal[1] = (enter & 1) ? -hp->normal[1] + 0.0f : hp->normal[1];
    tr->plane.normal[2] = (enter & 1) ? -hp->normal[2] + 0.0f : hp->normal[2];
    tr->plane.dist = (enter & 1) ? -hp->dist + 0.0f : hp->dist;
    return 1;
}

/* A leaf reached by the walk, in order of fraction from t0: 1 when it is
 * the hit (blocking after a free leaf), else 0 with the state advanced
 * (the starting solid noted, or the free stretch begun). */
static BSP_TRACE_INLINE int bsp_trace_leaf(bsp_trace_leaves *lv, uint32_t mask, int32_t contents, float t0,
                                           bsp_trace *tr)
{
    if (bsp_trace_blocks(mask, contents)) {
        if (lv->state == 2)
            return 1;
        if (lv->state == 0) {
            tr->start_solid = 1;
            lv->start_contents = contents;
            lv->state = 1;
        }
    } else {
        if (lv->state == 1)
            lv->free_from = t0;
        lv->state = 2;
    }
    return 0;
}

/* The result when the walk ran out of pieces without a hit: all solid, or
 * free to the end. */
static BSP_TRACE_INLINE bsp_trace bsp_trace_no_hit(const bsp_trace_leaves *lv, const float s[3],
                                                   const float e[3], bsp_trace tr)
{
    if (lv->state == 1) {
        tr.all_solid = 1;
        tr.fraction = 0.0f;
        tr.contents = lv->start_contents;
        memcpy(tr.end, s, sizeof tr.end);
    } else {
        tr.fraction = 1.0f;
        memcpy(tr.end, e, sizeof tr.end);
    }
    return tr;
}

/* The result of a hit on leaf `contents` entered through `enter` at t0,
 * the free stretch before it having begun at free_from. */
static bsp_trace bsp_trace_hit(const bsp_trace_work *w, int32_t contents, int32_t enter, float t0,
                               float free_from, bsp_trace tr)
{
    tr.contents = contents;
    if (!bsp_trace_place_end(w, enter, t0, free_from, &tr)) {
        /* Only possible after starting in solid: no free point between
         * leaving it and the next hit. */
        tr.fraction = 0.0f;
        memcpy(tr.end, w->s, sizeof tr.end);
        memset(&tr.plane, 0, sizeof tr.plane);
    }
    return tr;
}

/* The walk. The segment is cut at every node whose plane it crosses into a
 * near piece (start's side) and a far piece; the near piece is walked
 * first, the far one waits on the stack, so leaves come in order of
 * fraction and the first blocking leaf after a free one is the hit.
 * Pieces of zero length are dropped (grazing contact), except at the two
 * ends: the piece holding fraction 0 always follows the side of start and
 * the one holding 1 the side of end, so the walk's first and last leaves
 * are exactly the point contents of start and end. That holds by
 * construction, whatever the rounding of fractions: ds and de are the
 * point walk's own distances of start and end; the first piece is the one
 * with t0 == 0 (near pieces keep t0) and the last the one with t1 == 1 (far
 * pieces keep t1), walked last of all; every test that sends a piece
 * whole to a side sends it to ds's side only if t1 < 1 or de agrees, and
 * to de's side only if t0 > 0 or ds agrees (the piece-end test reads ds
 * itself at t0 == 0 and de at t1 == 1); and a cut, made only when ds and
 * de differ, sends its near piece to ds's side and its far piece to de's.
 * So "no hit" means the
 * end's leaf is free, and a hit's end is checked against the tree
 * (bsp_trace_place_end), falling back to the start, which is then free. */
static BSP_TRACE_INLINE bsp_trace bsp_trace_walk_as(const bsp_model *m, const bsp_hull *h,
                                                    const float s[3], const float e[3],
                                                    float skin, uint32_t mask,
                                                    const int piecewise, int32_t from)
{
    const bsp_qnode *q = m->qnodes;
    bsp_trace_work w; /* the path only, until a hit fills in the rest */
    w.path_len = 0;
    bsp_trace_leaves lv = {0, 0.0f, BSP_CONTENTS_EMPTY};
    bsp_trace_item stack[BSP_MAX_DEPTH];
    uint16_t path_at[BSP_MAX_DEPTH]; /* piecewise: per stack item, the path's length at its cut */
    int sp = 0, depth = 0;
    int32_t node = from;
    int32_t enter = -1;
    float t0 = 0.0f, t1 = 1.0f;

    bsp_trace tr;
    memset(&tr, 0, sizeof tr);
    tr.status = BSP_OK;
    tr.contents = BSP_CONTENTS_EMPTY;

    for (;;) {
        while (node >= 0) {
            const bsp_qnode *nd = &q[node];
            if (piecewise && depth < BSP_MAX_DEPTH)
                w.path[depth++] = node;
            float ds, de;
            if (nd->type < 3) {
                ds = s[nd->type] - nd->dist;
                de = e[nd->type] - nd->dist;
            } else {
                ds = bsp_trace_plane_diff(nd, s);
                de = bsp_trace_plane_diff(nd, e);
            }
            int side;
            if (!piecewise) {
                /* The whole segment on one side, the common case for short
                 * segments. Each side repeats the leaf test, as the point
                 * walk of src/query.c does, so that each test is predicted
                 * on its own history: short sweeps on E1M1 measured 4-6%
                 * faster than with the loop's one shared test. */
                if (ds >= 0.0f && de >= 0.0f) {
                    node = nd->child[0];
                    if (node < 0)
                        break;
                    continue;
                }
                if (ds < 0.0f && de < 0.0f) {
                    node = nd->child[1];
                    if (node < 0)
                        break;
                    continue;
                }
                /* The signs differ: the crossing is at tc = |ds| / (|ds| +
                 * |de|), in [0, 1]; whether it lies outside the piece is
                 * two multiplications. */
                side = ds < 0.0f;
                float a = fabsf(ds), b = a + fabsf(de);
                if (a >= t1 * b && t1 < 1.0f) {
                    node = nd->child[side];
                    continue;
                }
                if (a <= t0 * b && t0 > 0.0f) {
                    node = nd->child[side ^ 1];
                    continue;
                }
            } else {
                /* Long segments cross most planes they meet while the piece
                 * being walked does not: test the piece's ends directly.
                 * At fraction 0 this is ds exactly, and at 1 de is taken,
                 * so the pieces holding start and end follow their sides.
                 * Between them d0 and d1 are rounded interpolations, which
                 * may lose a sign that ds and de share: 67,693 units away
                 * from a plane, ds + t0 * (de - ds) cancels to 0 (the
                 * front) for an end 0.0012 behind it. The split below
                 * sends the far piece to the side of de, which is only
                 * right when ds and de differ; when they agree the whole
                 * segment, and so this piece, is on their side. */
                float dd = de - ds;
                float d0 = ds + t0 * dd;
                float d1 = t1 == 1.0f ? de : ds + t1 * dd;
                if (d0 >= 0.0f && d1 >= 0.0f) {
                    node = nd->child[0];
                    if (node < 0)
                        break;
                    continue;
                }
                if (d0 < 0.0f && d1 < 0.0f) {
                    node = nd->child[1];
                    if (node < 0)
                        break;
                    continue;
                }
                side = ds < 0.0f;
                if (side == (de < 0.0f)) {
                    node = nd->child[side];
                    if (node < 0)
                        break;
                    continue;
                }
            }
            /* Rounding may still put the crossing at an end of the piece:
             * then the piece goes whole, so that no zero-length piece is
             * walked inside the segment. */
            float tc = ds / (ds - de);
            if (tc >= t1 && t1 < 1.0f) {
                node = nd->child[side];
                continue;
            }
            if (tc <= t0 && t0 > 0.0f) {
                node = nd->child[side ^ 1];
                continue;
            }
            if (sp == BSP_MAX_DEPTH) {
                /* More nested crossings than the stored depth allows: the
                 * hull lies about its depth. */
                return bsp_trace_failed(BSP_ERR_DEPTH, s);
            }
            stack[sp].node = nd->child[side ^ 1];
            stack[sp].t0 = tc;
            stack[sp].t1 = t1;
            stack[sp].enter = nd->plane * 2 + side;
            if (piecewise)
                path_at[sp] = (uint16_t)depth;
            sp++;
            t1 = tc;
            node = nd->child[side];
        }

        if (bsp_trace_leaf(&lv, mask, node, t0, &tr)) {
            /* Every piece after the first leaf came off the stack, so
             * enter is set. */
            if (!BSP_INVARIANT(enter >= 0)) /* GCOVR_EXCL_BR_LINE: an invariant (README, Coverage) */
                return bsp_trace_failed(BSP_ERR_ARGUMENT, s);
            w.m = m;
            w.h = h;
            w.s = s;
            w.e = e;
            w.skin = skin;
            w.mask = mask;
            return bsp_trace_hit(&w, node, enter, t0, lv.free_from, tr);
        }
        if (sp == 0)
            return bsp_trace_no_hit(&lv, s, e, tr);
        sp--;
        node = stack[sp].node;
        t0 = stack[sp].t0;
        t1 = stack[sp].t1;
        enter = stack[sp].enter;
        if (piecewise)
            depth = w.path_len = path_at[sp];
    }
}

/* Two versions of the walk's node test, decided per segment by its length:
 * the whole-segment sign test is cheapest for short segments (their pieces
 * rarely cross anything), the piece-end test for long ones, whose pieces
 * mostly lie on one side of planes the whole segment crosses. Measured on
 * E1M1 (alternating blocks, thread CPU time): the piece-end test makes
 * sweeps across the level 20% faster and short ones 10% slower. Both give
 * the same partition up to rounding at a crossing. The walk is inlined into
 * each, so that neither pays for the other's tests. */
#define BSP_TRACE_PIECEWISE_LENGTH 128.0f

static inline int bsp_trace_is_long(const float s[3], const float e[3])
{
#if defined(__SSE2__)
    /* the same sum, (|dx| + |dy|) + |dz|, on the ends' packed loads, which
     * the checks and the grid before and after it share */
    __m128 d = _mm_andnot_ps(_mm_set1_ps(-0.0f), _mm_sub_ps(bsp_entry_load3(e), bsp_entry_load3(s)));
    __m128 len = _mm_add_ss(_mm_add_ss(d, _mm_shuffle_ps(d, d, 1)), _mm_movehl_ps(d, d));
    return _mm_comigt_ss(len, _mm_set_ss(BSP_TRACE_PIECEWISE_LENGTH));
#else
    float len = fabsf(e[0] - s[0]) + fabsf(e[1] - s[1]) + fabsf(e[2] - s[2]);
    return len > BSP_TRACE_PIECEWISE_LENGTH;
#endif
}

/* What the walk answers for a segment whose every leaf has these contents:
 * its first leaf is no hit, and none after it can be one; so all solid
 * from the start when they block (bsp_trace_leaf, then bsp_trace_no_hit's
 * all-solid answer), else free to the end. Written out rather than run
 * through those two: the result is built once, not zeroed and copied. */
static BSP_TRACE_INLINE bsp_trace bsp_trace_in_leaf(int32_t contents, uint32_t mask, const float s[3],
                                                    const float e[3])
{
    bsp_trace tr;
    memset(&tr, 0, sizeof tr);
    tr.status = BSP_OK;
    if (bsp_trace_blocks(mask, contents)) {
        tr.start_solid = 1;
        tr.all_solid = 1;
        tr.contents = contents;
        memcpy(tr.end, s, sizeof tr.end);
    } else {
        tr.fraction = 1.0f;
        tr.contents = BSP_CONTENTS_EMPTY;
        memcpy(tr.end, e, sizeof tr.end);
    }
    return tr;
}

/* Long segments walk from the root (their ends rarely share a cell, and
 * the piece-end test reads interpolated distances, not the ends' own);
 * short ones from where bsp_trace_short_start says. */
static bsp_trace bsp_trace_walk(const bsp_model *m, const bsp_hull *h, const float s[3],
                                const float e[3], float skin, uint32_t mask)
{
    if (bsp_trace_is_long(s, e))
        return bsp_trace_walk_as(m, h, s, e, skin, mask, 1, h->root);
    int32_t from = bsp_trace_short_start(m, h, s, e);
    if (from < 0)
        return bsp_trace_in_leaf(from, mask, s, e);
    return bsp_trace_walk_as(m, h, s, e, skin, mask, 0, from);
}

/* The whole-segment walk of a short segment from node n, which every node
 * above it sends the whole segment to: there the walk from the root has
 * cut nothing, pushed nothing and seen no leaf, so going on from n is that
 * walk, step for step. */
BSP_TRACE_NOINLINE static bsp_trace bsp_trace_walk_short_from(const bsp_model *m, const bsp_hull *h,
                                                              const float s[3], const float e[3],
                                                              int32_t n)
{
    return bsp_trace_walk_as(m, h, s, e, BSP_SKIN, BSP_BLOCK_DEFAULT, 0, n);
}

bsp_trace bsp_trace_line_ex(const bsp_model *m, const bsp_hull *h, const float start[3],
                            const float end[3], const bsp_trace_options *opt)
{
    bsp_trace_options o = opt ? *opt : bsp_default_trace_options();
    int status = bsp_trace_check(m, h, start, end);
    if (status != BSP_OK)
        return bsp_trace_failed(status, start);
    if (!(o.skin >= 0.0f && o.skin <= BSP_SKIN_MAX))
        return bsp_trace_failed(BSP_ERR_RANGE, start);
    return bsp_trace_walk(m, h, start, end, o.skin, o.blocking);
}

/* Whether bsp_trace_check passes m, h, s and e, decided in fewer
 * instructions for the common case: one branch on the pointers, one on the
 * six coordinates' range (with SSE as two packed compares, NaN failing
 * them as it fails the scalar ones), then the hull's. 0 says only "not
 * known to pass": bsp_trace_check then names the status. */
static BSP_TRACE_INLINE int bsp_trace_line_ok(const bsp_model *m, const bsp_hull *h, const float s[3],
                                              const float e[3])
{
    if ((m == NULL) | (h == NULL) | (s == NULL) | (e == NULL))
        return 0;
#if defined(__SSE2__)
    __m128 sign = _mm_set1_ps(-0.0f), lim = _mm_set1_ps(BSP_MAX_COORD);
    __m128 in = _mm_and_ps(_mm_cmple_ps(_mm_andnot_ps(sign, bsp_entry_load3(s)), lim),
                           _mm_cmple_ps(_mm_andnot_ps(sign, bsp_entry_load3(e)), lim));
    if (_mm_movemask_ps(in) != 15)
        return 0;
#else
    if (!(bsp_trace_in_range3(s) & bsp_trace_in_range3(e)))
        return 0;
#endif
    return bsp_trace_hull_of(m, h) && h->depth <= BSP_MAX_DEPTH;
}

/* The piecewise walk of a long segment from the root, with the default
 * skin and blocking. */
BSP_TRACE_NOINLINE static bsp_trace bsp_trace_walk_long_default(const bsp_model *m, const bsp_hull *h,
                                                                const float s[3], const float e[3])
{
    return bsp_trace_walk_as(m, h, s, e, BSP_SKIN, BSP_BLOCK_DEFAULT, 1, h->root);
}

/* bsp_trace_walk with the default options, its branches taken here so
 * that a short sweep the entry grid answers returns without entering a
 * walk: the walk's frame (its stack, the registers it saves) cost that
 * sweep about 30 instructions (callgrind, E1M1). */
bsp_trace bsp_trace_line(const bsp_model *m, const bsp_hull *h, const float start[3],
                         const float end[3])
{
    if (!bsp_trace_line_ok(m, h, start, end)) {
        int status = bsp_trace_check(m, h, start, end);
        if (status != BSP_OK)
            return bsp_trace_failed(status, start);
    }
    if (bsp_trace_is_long(start, end))
        return bsp_trace_walk_long_default(m, h, start, end);
    int32_t from = bsp_trace_short_start(m, h, start, end);
    if (from < 0)
        return bsp_trace_in_leaf(from, BSP_BLOCK_DEFAULT, start, end);
    return bsp_trace_walk_short_from(m, h, start, end, from);
}

/* ---- many sweeps at once ------------------------------------------------------
 * bsp_trace_line_many walks the top of the tree for BSP_TRACE_LANES short
 * segments at a time, one node of each in turn, as bsp_point_contents_many
 * walks points (src/runtime/query.c): the lanes' loads are independent, so
 * their latencies overlap, and the child is picked by index, not by a
 * branch a mispredict of which would throw away every lane's work. A lane
 * starts where the single walk would (bsp_trace_short_start: the entry
 * grid's node, or no lane at all when the grid answers), then
 * follows its segment while both ends lie on one side of each plane; at the
 * first plane that separates them it hands the segment to the single walk,
 * which goes on from that node (bsp_trace_walk_short_from); a segment that
 * reaches a leaf first is answered from the leaf alone. Long segments, which
 * cross planes near the root, and bad elements go to the single sweep at
 * once. Each result is the single sweep's, bit for bit: the lane's distance
 * is the point walk's full dot product, which equals the axial shortcut the
 * single walk takes (bsp_trace_plane_diff), and the lane ends where the
 * single walk's first cut or first leaf would be. */

#define BSP_TRACE_LANES 8 /* as many as BSP_TRACE_LANE_STEP lines below */

typedef struct bsp_trace_many_work {
    const bsp_model *m;
    const bsp_hull *h;
    const float *starts, *ends;
    bsp_trace *out;
    size_t next, n;
} bsp_trace_many_work;

/* The next segment for a lane and the node it starts at (the single
 * walk's, bsp_trace_short_start), answering on the way those that take no
 * lane (bad or long ones, and those the start answers); n when none is
 * left. */
static size_t bsp_trace_many_take(bsp_trace_many_work *w, int32_t *from)
{
    while (w->next < w->n) {
        size_t i = w->next++;
        const float *s = w->starts + 3 * i, *e = w->ends + 3 * i;
        if (!(bsp_trace_in_range3(s) & bsp_trace_in_range3(e))) {
            w->out[i] = bsp_trace_line(w->m, w->h, s, e); /* its status, as the single call */
        } else if (w->h->root < 0) {
            w->out[i] = bsp_trace_in_leaf(w->h->root, BSP_BLOCK_DEFAULT, s, e);
        } else if (bsp_trace_is_long(s, e)) {
            w->out[i] = bsp_trace_walk_as(w->m, w->h, s, e, BSP_SKIN, BSP_BLOCK_DEFAULT, 1, w->h->root);
        } else {
            *from = bsp_trace_short_start(w->m, w->h, s, e);
            if (*from >= 0)
                return i;
            w->out[i] = bsp_trace_in_leaf(*from, BSP_BLOCK_DEFAULT, s, e);
        }
    }
    return w->n;
}

#define BSP_TRACE_LANE_FILL(nd, ix)                                                                      \
    do {                                                                                                 \
        ix = bsp_trace_many_take(&w, &nd);                                                               \
        if (ix >= n)                                                                                     \
            live--;                                                                                      \
    } while (0)

#define BSP_TRACE_LANE_STEP(nd, ix)                                                                      \
    do {                                                                                                 \
        if (ix < n) {                                                                                    \
            const float *s_ = starts + 3 * ix, *e_ = ends + 3 * ix;                                      \
            if (nd >= 0) {                                                                               \
                const bsp_qnode *q_ = &q[nd];                                                            \
                int bs_ = bsp_trace_plane_diff(q_, s_) < 0.0f, be_ = bsp_trace_plane_diff(q_, e_) < 0.0f; \
                if (bs_ == be_) {                                                                        \
                    nd = q_->child[bs_];                                                                 \
                } else {                                                                                 \
                    out[ix] = bsp_trace_walk_short_from(m, h, s_, e_, nd);                               \
                    BSP_TRACE_LANE_FILL(nd, ix);                                                         \
                }                                                                                        \
            } else {                                                                                     \
                out[ix] = bsp_trace_in_leaf(nd, BSP_BLOCK_DEFAULT, s_, e_);                              \
                BSP_TRACE_LANE_FILL(nd, ix);                                                             \
            }                                                                                            \
        }                                                                                                \
    } while (0)

void bsp_trace_line_many(const bsp_model *m, const bsp_hull *h, const float *starts, const float *ends,
                         size_t n, bsp_trace *out)
{
    if (!out)
        return;
    /* The checks of the model and hull, made once with a point that passes
     * the others; when they fail, each element gets the single call, so
     * that its status is the one that call gives (a NaN start is
     * BSP_ERR_NONFINITE even with a bad hull). */
    const float zero[3] = {0.0f, 0.0f, 0.0f};
    if (!starts || !ends || bsp_trace_check(m, h, zero, zero) != BSP_OK) {
        for (size_t i = 0; i < n; i++)
            out[i] = bsp_trace_line(m, h, starts ? starts + 3 * i : NULL, ends ? ends + 3 * i : NULL);
        return;
    }
    bsp_trace_many_work w = {m, h, starts, ends, out, 0, n};
    const bsp_qnode *q = m->qnodes;
    int live = BSP_TRACE_LANES;
    int32_t n0 = -1, n1 = -1, n2 = -1, n3 = -1, n4 = -1, n5 = -1, n6 = -1, n7 = -1;
    size_t i0, i1, i2, i3, i4, i5, i6, i7;
    BSP_TRACE_LANE_FILL(n0, i0);
    BSP_TRACE_LANE_FILL(n1, i1);
    BSP_TRACE_LANE_FILL(n2, i2);
    BSP_TRACE_LANE_FILL(n3, i3);
    BSP_TRACE_LANE_FILL(n4, i4);
    BSP_TRACE_LANE_FILL(n5, i5);
    BSP_TRACE_LANE_FILL(n6, i6);
    BSP_TRACE_LANE_FILL(n7, i7);
    while (live > 0) {
        BSP_TRACE_LANE_STEP(n0, i0);
        BSP_TRACE_LANE_STEP(n1, i1);
        BSP_TRACE_LANE_STEP(n2, i2);
        BSP_TRACE_LANE_STEP(n3, i3);
        BSP_TRACE_LANE_STEP(n4, i4);
        BSP_TRACE_LANE_STEP(n5, i5);
        BSP_TRACE_LANE_STEP(n6, i6);
        BSP_TRACE_LANE_STEP(n7, i7);
    }
}

/* ---- bisection (FAQ 1.14, first approach) ---------------------------------- */

static bsp_bisect_result bsp_bisect_failed(int status, const float start[3])
{
    bsp_bisect_result r;
    memset(&r, 0, sizeof r);
    r.status = status;
    if (start)
        memcpy(r.end, start, sizeof r.end);
    return r;
}

bsp_bisect_result bsp_bisect(const bsp_model *m, const bsp_hull *h, const float start[3],
                             const float end[3], int max_depth)
{
    int status = bsp_trace_check(m, h, start, end);
    if (status != BSP_OK)
        return bsp_bisect_failed(status, start);
    if (max_depth < 0 || max_depth > BSP_BISECT_MAX_DEPTH)
        return bsp_bisect_failed(BSP_ERR_RANGE, start);

    const uint32_t mask = BSP_BLOCK_DEFAULT;
    bsp_bisect_result r;
    memset(&r, 0, sizeof r);
    r.status = BSP_OK;
    memcpy(r.end, start, sizeof r.end);

    r.probes = 1;
    if (!bsp_trace_blocks(mask, bsp_trace_point_contents(m, h->root, end))) {
        r.fraction = 1.0f;
        memcpy(r.end, end, sizeof r.end);
        return r;
    }

    /* Invariant: the point at hi is solid; the one at lo free, or the
     * start. */
    double sd[3] = {start[0], start[1], start[2]};
    double dd[3] = {(double)end[0] - start[0], (double)end[1] - start[1],
                    (double)end[2] - start[2]};
    double lo = 0.0, hi = 1.0;
    float lo_p[3], hi_p[3];
    memcpy(lo_p, start, sizeof lo_p);
    memcpy(hi_p, end, sizeof hi_p);
    for (int k = 0; k < max_depth; k++) {
        double mid = 0.5 * (lo + hi);
        float p[3];
        bsp_trace_point_at(sd, dd, mid, p);
        if (memcmp(p, lo_p, sizeof p) == 0 || memcmp(p, hi_p, sizeof p) == 0)
            break; /* float resolution reached */
        r.probes++;
        if (bsp_trace_blocks(mask, bsp_trace_point_contents(m, h->root, p))) {
            hi = mid;
            memcpy(hi_p, p, sizeof p);
        } else {
            lo = mid;
            memcpy(lo_p, p, sizeof p);
        }
    }
    r.hit = 1;
    r.fraction = (float)lo;
    if (r.fraction >= 1.0f)
        r.fraction = nextafterf(1.0f, 0.0f);
    memcpy(r.end, lo_p, sizeof r.end);
    return r;
}

/* ---- ends reported in another frame ----------------------------------------- */

double bsp_trace_pull_back(const float start[3], const float end[3], double t,
                           bsp_blocked_fn blocked, const void *ctx, float out[3])
{
    double sd[3] = {start[0], start[1], start[2]};
    double dd[3] = {(double)end[0] - start[0], (double)end[1] - start[1],
                    (double)end[2] - start[2]};
    for (int k = 0; k <= BSP_TRACE_RETRIES; k++) {
        double tk = t - t * ldexp(1.0, k - BSP_TRACE_RETRIES);
        bsp_trace_point_at(sd, dd, tk, out);
        if (!blocked(ctx, out))
            return tk;
    }
    return -1.0;
}

/* ---- box sweeps ------------------------------------------------------------ */

/* A near-match box's sweep runs in the hull's frame (the origin moved by
 * offset); its end is free there, but moved back into the box's frame and
 * forward again it may round into solid. */
typedef struct bsp_trace_offset_hull {
    const bsp_model *m;
    const bsp_hull *h;
    const float *offset;
    uint32_t mask;
} bsp_trace_offset_hull;

static int bsp_trace_offset_blocked(const void *ctx, const float p[3])
{
    const bsp_trace_offset_hull *o = ctx;
    float q[3] = {p[0] + o->offset[0], p[1] + o->offset[1], p[2] + o->offset[2]};
    return bsp_trace_blocks(o->mask, bsp_trace_point_contents(o->m, o->h->root, q));
}

bsp_trace bsp_trace_box(const bsp_model *m, int submodel, const float mins[3],
                        const float maxs[3], const float start[3], const float end[3])
{
    return bsp_trace_box_ex(m, submodel, mins, maxs, start, end, NULL);
}

bsp_trace bsp_trace_box_hull(const bsp_model *m, const bsp_hull *h, const float mins[3], const float start[3],
                             const float end[3], const bsp_trace_options *o)
{
    /* The hull was expanded so that its point stands for the box's origin
     * when the box is exactly the hull's. A box matching within the lookup
     * tolerance is placed, as Quake's SV_HullForEntity does, so that its
     * mins corner coincides with the hull box's: the point traced is the
     * origin moved by mins - hull->mins (p + hull->mins = origin + mins). */
    float offset[3] = {mins[0] - h->mins[0], mins[1] - h->mins[1], mins[2] - h->mins[2]};
    if (offset[0] == 0.0f && offset[1] == 0.0f && offset[2] == 0.0f)
        return bsp_trace_line_ex(m, h, start, end, o);

    float s[3], e[3];
    for (int a = 0; a < 3; a++) {
        s[a] = start[a] + offset[a];
        e[a] = end[a] + offset[a];
    }
    bsp_trace tr = bsp_trace_line_ex(m, h, s, e, o);
    if (tr.status != BSP_OK)
        return bsp_trace_failed(tr.status, start);
    if (tr.fraction == 1.0f) {
        memcpy(tr.end, end, sizeof tr.end);
    } else if (memcmp(tr.end, s, sizeof s) == 0) {
        memcpy(tr.end, start, sizeof tr.end);
    } else {
        for (int a = 0; a < 3; a++)
            tr.end[a] -= offset[a];
        bsp_trace_offset_hull oh = {m, h, offset, o->blocking};
        if (bsp_trace_offset_blocked(&oh, tr.end)) {
            double t = bsp_trace_pull_back(start, end, tr.fraction, bsp_trace_offset_blocked, &oh,
                                           tr.end);
            tr.fraction = t > 0.0 ? (float)t : 0.0f;
            if (t < 0.0)
                memcpy(tr.end, start, sizeof tr.end);
        }
    }
    if (tr.fraction < 1.0f && !tr.all_solid)
        tr.plane.dist -= tr.plane.normal[0] * offset[0] + tr.plane.normal[1] * offset[1] +
                         tr.plane.normal[2] * offset[2];
    return tr;
}

/* The box's hull when a sweep of it is exactly the line sweep of its hull
 * (the box is the hull's own, no offset), else NULL. */
static const bsp_hull *bsp_trace_box_exact_hull(const bsp_model *m, int submodel, const float mins[3],
                                                const float maxs[3])
{
    if (!m || !mins || !maxs || !bsp_finite3(mins) || !bsp_finite3(maxs) || submodel < 0 ||
        (uint32_t)submodel >= m->num_submodels || mins[0] > maxs[0] || mins[1] > maxs[1] ||
        mins[2] > maxs[2])
        return NULL;
    const bsp_hull *h = bsp_model_hull_for_box(m, submodel, mins, maxs);
    if (!h || mins[0] != h->mins[0] || mins[1] != h->mins[1] || mins[2] != h->mins[2])
        return NULL;
    return h;
}

void bsp_trace_box_many(const bsp_model *m, int submodel, const float mins[3], const float maxs[3],
                        const float *starts, const float *ends, size_t n, bsp_trace *out)
{
    if (!out)
        return;
    /* bsp_trace_box of the hull's own box is bsp_trace_line through the
     * hull, statuses included (its checks of start and end give what the
     * line's give); any other box takes the single call. */
    const bsp_hull *h = bsp_trace_box_exact_hull(m, submodel, mins, maxs);
    if (h && starts && ends) {
        bsp_trace_line_many(m, h, starts, ends, n, out);
        return;
    }
    for (size_t i = 0; i < n; i++)
        out[i] = bsp_trace_box(m, submodel, mins, maxs, starts ? starts + 3 * i : NULL,
                               ends ? ends + 3 * i : NULL);
}
