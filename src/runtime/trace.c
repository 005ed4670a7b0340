/* Exact segment sweeps through a hull's solid-leaf tree (FAQ 1.27, Arvo's
 * and Jansen's front-to-back partitioning of the segment, with the explicit
 * stack of FAQ 1.23 instead of recursion) and FAQ 1.14's midpoint
 * bisection. Query side: no allocation, no recursion, const model. */
#include "bsphull.h"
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

static int bsp_trace_in_range3(const float v[3])
{
    return fabsf(v[0]) <= BSP_MAX_COORD && fabsf(v[1]) <= BSP_MAX_COORD &&
           fabsf(v[2]) <= BSP_MAX_COORD;
}

/* h must be one of m's hulls (not a copy), its root in range. The walks
 * read qnodes, which every built or loaded model has; a model assembled by
 * hand without them is refused rather than walked another way. */
static int bsp_trace_hull_of(const bsp_model *m, const bsp_hull *h)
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

static bsp_trace bsp_trace_failed(int status, const float start[3])
{
    bsp_trace tr;
    memset(&tr, 0, sizeof tr);
    tr.status = status;
    tr.contents = BSP_CONTENTS_EMPTY;
    if (start)
        memcpy(tr.end, start, sizeof tr.end);
    return tr;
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
BSP_TRACE_NOINLINE static int bsp_trace_place_end(const bsp_model *m, const bsp_hull *h,
                                                  const float s[3], const float e[3],
                                                  int32_t enter, double t_hit, double t_lo,
                                                  float skin, uint32_t mask, const int32_t *path,
                                                  int path_len, bsp_trace *tr)
{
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
        t_end = t_hit - (double)skin / rate;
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
        int c = path_len > 0 ? bsp_trace_contents_along(m, path, path_len, p)
                             : bsp_trace_point_contents(m, h->root, p);
        if (!bsp_trace_blocks(mask, c))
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
                                                    const int piecewise)
{
    const bsp_qnode *q = m->qnodes;
    bsp_trace_item stack[BSP_MAX_DEPTH];
    int sp = 0;
    int32_t node = h->root;
    int32_t enter = -1;
    /* Piecewise only: the nodes from the root down to the one walked now,
     * and the length of the part above the piece last taken off the stack.
     * A hit's piece always comes off the stack, and the free point placed
     * before it lies on the near side of the node that cut it, so that part
     * is the path the end's check starts along (bsp_trace_contents_along):
     * on E1M1 sweeps across the level it made them about 7% faster, the
     * check of the end being a tenth of their time. */
    int32_t path[BSP_MAX_DEPTH];
    uint16_t path_at[BSP_MAX_DEPTH]; /* per stack item: the path's length at its cut */
    int depth = 0, popped_depth = 0;
    float t0 = 0.0f, t1 = 1.0f;
    int state = 0; /* 0 before the first leaf, 1 in the starting solid, 2 free */
    float free_from = 0.0f;
    int start_contents = BSP_CONTENTS_EMPTY;

    bsp_trace tr;
    memset(&tr, 0, sizeof tr);
    tr.status = BSP_OK;
    tr.contents = BSP_CONTENTS_EMPTY;

    for (;;) {
        while (node >= 0) {
            const bsp_qnode *nd = &q[node];
            if (piecewise && depth < BSP_MAX_DEPTH)
                path[depth++] = node;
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

        if (bsp_trace_blocks(mask, node)) {
            if (state == 2)
                break; /* the hit */
            if (state == 0) {
                tr.start_solid = 1;
                start_contents = node;
                state = 1;
            }
        } else {
            if (state == 1)
                free_from = t0;
            state = 2;
        }
        if (sp == 0) {
            if (state == 1) {
                tr.all_solid = 1;
                tr.fraction = 0.0f;
                tr.contents = start_contents;
                memcpy(tr.end, s, sizeof tr.end);
            } else {
                tr.fraction = 1.0f;
                memcpy(tr.end, e, sizeof tr.end);
            }
            return tr;
        }
        sp--;
        node = stack[sp].node;
        t0 = stack[sp].t0;
        t1 = stack[sp].t1;
        enter = stack[sp].enter;
        if (piecewise)
            depth = popped_depth = path_at[sp];
    }

    /* Every piece after the first leaf came off the stack, so enter is set. */
    if (!BSP_INVARIANT(enter >= 0))
        return bsp_trace_failed(BSP_ERR_ARGUMENT, s);
    tr.contents = node;
    if (!bsp_trace_place_end(m, h, s, e, enter, t0, free_from, skin, mask,
                             piecewise ? path : NULL, popped_depth, &tr)) {
        /* Only possible after starting in solid: no free point between
         * leaving it and the next hit. */
        tr.fraction = 0.0f;
        memcpy(tr.end, s, sizeof tr.end);
        memset(&tr.plane, 0, sizeof tr.plane);
    }
    return tr;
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

static bsp_trace bsp_trace_walk(const bsp_model *m, const bsp_hull *h, const float s[3],
                                const float e[3], float skin, uint32_t mask)
{
    float len = fabsf(e[0] - s[0]) + fabsf(e[1] - s[1]) + fabsf(e[2] - s[2]);
    if (len > BSP_TRACE_PIECEWISE_LENGTH)
        return bsp_trace_walk_as(m, h, s, e, skin, mask, 1);
    return bsp_trace_walk_as(m, h, s, e, skin, mask, 0);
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

bsp_trace bsp_trace_line(const bsp_model *m, const bsp_hull *h, const float start[3],
                         const float end[3])
{
    int status = bsp_trace_check(m, h, start, end);
    if (status != BSP_OK)
        return bsp_trace_failed(status, start);
    return bsp_trace_walk(m, h, start, end, BSP_SKIN, BSP_BLOCK_DEFAULT);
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
} bsp_trace_offset_hull;

static int bsp_trace_offset_blocked(const void *ctx, const float p[3])
{
    const bsp_trace_offset_hull *o = ctx;
    float q[3] = {p[0] + o->offset[0], p[1] + o->offset[1], p[2] + o->offset[2]};
    return bsp_trace_blocks(BSP_BLOCK_DEFAULT, bsp_trace_point_contents(o->m, o->h->root, q));
}

bsp_trace bsp_trace_box(const bsp_model *m, int submodel, const float mins[3],
                        const float maxs[3], const float start[3], const float end[3])
{
    if (!m || !mins || !maxs || !start || !end)
        return bsp_trace_failed(BSP_ERR_ARGUMENT, start);
    if (!bsp_finite3(mins) || !bsp_finite3(maxs) || !bsp_finite3(start) ||
        !bsp_finite3(end))
        return bsp_trace_failed(BSP_ERR_NONFINITE, start);
    if (submodel < 0 || (uint32_t)submodel >= m->num_submodels)
        return bsp_trace_failed(BSP_ERR_RANGE, start);
    if (mins[0] > maxs[0] || mins[1] > maxs[1] || mins[2] > maxs[2])
        return bsp_trace_failed(BSP_ERR_ARGUMENT, start);
    const bsp_hull *h = bsp_model_hull_for_box(m, submodel, mins, maxs);
    if (!h)
        return bsp_trace_failed(BSP_ERR_NO_HULL, start);

    /* The hull was expanded so that its point stands for the box's origin
     * when the box is exactly the hull's. A box matching within the lookup
     * tolerance is placed, as Quake's SV_HullForEntity does, so that its
     * mins corner coincides with the hull box's: the point traced is the
     * origin moved by mins - hull->mins (p + hull->mins = origin + mins). */
    float offset[3] = {mins[0] - h->mins[0], mins[1] - h->mins[1], mins[2] - h->mins[2]};
    if (offset[0] == 0.0f && offset[1] == 0.0f && offset[2] == 0.0f)
        return bsp_trace_line(m, h, start, end);

    float s[3], e[3];
    for (int a = 0; a < 3; a++) {
        s[a] = start[a] + offset[a];
        e[a] = end[a] + offset[a];
    }
    bsp_trace tr = bsp_trace_line(m, h, s, e);
    if (tr.status != BSP_OK)
        return bsp_trace_failed(tr.status, start);
    if (tr.fraction == 1.0f) {
        memcpy(tr.end, end, sizeof tr.end);
    } else if (memcmp(tr.end, s, sizeof s) == 0) {
        memcpy(tr.end, start, sizeof tr.end);
    } else {
        for (int a = 0; a < 3; a++)
            tr.end[a] -= offset[a];
        bsp_trace_offset_hull oh = {m, h, offset};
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
