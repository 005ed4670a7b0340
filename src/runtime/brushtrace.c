/* Sweeps of any box against the collision brushes (Quake 3's CM_BoxTrace
 * in ioquake3's code/qcommon/cm_trace.c: CM_TraceThroughBrush moves each
 * brush side out by the box's support, offsets[signbits] there, and keeps
 * the latest entry and the earliest exit), and the dispatch of
 * bsp_trace_box_ex between a compiled hull and the brushes.
 *
 * The brushes a sweep may reach come from a bounds tree over each
 * submodel's brushes (model.h, built at load), walked front to back on an
 * explicit stack with the segment tested against each node's box grown by
 * the swept box (a slab test), nodes beyond the nearest hit so far
 * skipped. Every brush is in one leaf, so none is tested twice and a query
 * needs no "checked" marks (Quake 3 stamps checkcount into the shared
 * brushes: not reentrant). Query side: no allocation, no recursion, const
 * model. */
#include "brushtrace.h"

#include <math.h>
#include <string.h>

/* As trace.c: when rounding puts the backed-off end inside a brush, it
 * is pulled towards the start of the free stretch in steps of 2^-8, 2^-7,
 * ... 1 of the way. */
#define BSP_BRUSH_RETRIES 8

/* One sweep's inputs, on the caller's stack (ioquake3's traceWork_t). */
typedef struct bsp_brush_work {
    const bsp_model *m;
    double s[3], d[3];        /* start, end - start */
    double inv[3];            /* 1 / d per axis (inf where d is 0) */
    double neg_mins[3], neg_maxs[3]; /* the box summed in is [-maxs, -mins] */
    double reach_lo[3], reach_hi[3]; /* bounds of the swept box */
    double lo_at[3], hi_at[3]; /* -(s + maxs) / d and -(s + mins) / d: a slab's ends */
    int slab;                 /* long enough for the nodes' slab test to pay */
    uint32_t mask;
} bsp_brush_work;

/* Sweeps longer than this along some axis test a node's box against the
 * segment (a slab test), shorter ones against the swept box's bounds
 * only: measured on E1M1 (make bench), the slab test costs short sweeps
 * more than it prunes. */
#define BSP_BRUSH_SLAB_LENGTH 64.0

static int bsp_brush_blocks(uint32_t mask, int contents)
{
    unsigned bit = (unsigned)(-(contents + 1));
    return bit < 32 && ((mask >> bit) & 1u);
}

/* A side's distance moved out by the box's support along its normal. */
static inline double bsp_brush_side_dist(const bsp_brush_work *w, const bsp_plane *p)
{
    double dist = p->dist;
    for (int a = 0; a < 3; a++)
        dist += p->normal[a] * (p->normal[a] > 0 ? w->neg_mins[a] : w->neg_maxs[a]);
    return dist;
}

/* Fractions [*t0, *t1] (clipped to [0, limit]) over which the origin lies
 * in the box [lo - maxs, hi - mins]: where the swept box touches the box
 * [lo, hi]. 0 when it never does. Closed: touching counts, so that what
 * the planes find inside is never culled. */
static inline int bsp_brush_slab(const bsp_brush_work *w, const float lo[3], const float hi[3], double limit,
                                 double *t0)
{
    if (!w->slab) {
        for (int k = 0; k < 3; k++)
            if ((double)lo[k] > w->reach_hi[k] || (double)hi[k] < w->reach_lo[k])
                return 0;
        *t0 = 0.0;
        return 1;
    }
    double a = 0.0, b = limit;
    for (int k = 0; k < 3; k++) {
        if (w->d[k] == 0.0) {
            if ((double)lo[k] > w->reach_hi[k] || (double)hi[k] < w->reach_lo[k])
                return 0;
            continue;
        }
        /* (lo - maxs - s) / d and (hi - mins - s) / d */
        double u = (double)lo[k] * w->inv[k] + w->lo_at[k], v = (double)hi[k] * w->inv[k] + w->hi_at[k];
        if (u > v) {
            double t = u;
            u = v;
            v = t;
        }
        if (u > a)
            a = u;
        if (v < b)
            b = v;
        if (a > b)
            return 0;
    }
    *t0 = a;
    return 1;
}

/* The open interval (*enter, *leave) of fractions over which the swept
 * box overlaps the inside of brush b; *side the side entered through (-1
 * when the start is inside). 0 when the interval misses (0, 1) or lies
 * wholly at or past `limit`. As CM_TraceThroughBrush, but exact: no
 * SURFACE_CLIP_EPSILON (the skin is applied when placing the end). */
static int bsp_brush_span(const bsp_brush_work *w, const bsp_model_brush *b, const float *bounds, double limit,
                          double *enter, double *leave, int32_t *side)
{
    double ta = -INFINITY, tb = INFINITY;
    int32_t enter_side = -1;
    /* the six axial sides are the bounds: a slab test, open */
    for (int k = 0; k < 3; k++) {
        if (w->d[k] == 0.0) {
            double l = (double)bounds[k] + w->neg_maxs[k] - w->s[k], h = (double)bounds[3 + k] + w->neg_mins[k] - w->s[k];
            if (!(l < 0.0 && h > 0.0))
                return 0;
            continue;
        }
        double u = (double)bounds[k] * w->inv[k] + w->lo_at[k], v = (double)bounds[3 + k] * w->inv[k] + w->hi_at[k];
        int32_t s = 2 * k + 1; /* moving up the axis: in through the -axis side */
        if (w->d[k] < 0.0) {
            double t = u;
            u = v;
            v = t;
            s = 2 * k;
        }
        if (u > ta) {
            ta = u;
            enter_side = (int32_t)b->first_side + s;
        }
        if (v < tb)
            tb = v;
    }
    if (!(ta < tb) || ta >= limit || tb <= 0.0)
        return 0;
    const bsp_plane *sides = w->m->brush_sides + b->first_side;
    for (uint32_t k = 6; k < b->num_sides; k++) {
        const bsp_plane *p = &sides[k];
        double f0 = p->normal[0] * w->s[0] + p->normal[1] * w->s[1] + p->normal[2] * w->s[2] -
                    bsp_brush_side_dist(w, p);
        double den = p->normal[0] * w->d[0] + p->normal[1] * w->d[1] + p->normal[2] * w->d[2];
        /* inside this side where f0 + t * den < 0 */
        if (den == 0.0) {
            if (f0 >= 0.0)
                return 0;
            continue;
        }
        double t = -f0 / den;
        if (den < 0.0) {
            if (t > ta) {
                ta = t;
                enter_side = (int32_t)(b->first_side + k);
            }
        } else if (t < tb) {
            tb = t;
        }
        if (!(ta < tb) || ta >= limit || tb <= 0.0)
            return 0;
    }
    *enter = ta;
    *leave = tb;
    *side = ta < 0.0 ? -1 : enter_side;
    return 1;
}

/* What a walk over the brushes found: the first entry after the stretch
 * of starting solid [0, t0), and the end of that stretch given a known
 * part of it. */
typedef struct bsp_brush_found {
    double t0;     /* start of the free stretch: brushes entered at or before it extend it */
    double new_t0; /* t0 extended by the brushes met (>= t0) */
    double hit;    /* smallest entry after t0; limit when none */
    int32_t side;  /* side of that entry */
    uint32_t brush; /* and its brush */
    int start_solid;
} bsp_brush_found;

/* Walks submodel's bounds tree front to back. With prune set, nodes whose
 * reach starts after the nearest hit so far are skipped (valid only while
 * no starting solid has been met). */
static void bsp_brush_walk(const bsp_brush_work *w, int32_t root, int prune, bsp_brush_found *f)
{
    const bsp_model *m = w->m;
    struct {
        uint32_t node;
        double t;
    } stack[BSP_BRUSH_TREE_STACK];
    int sp = 0;
    double t;
    if (!bsp_brush_slab(w, m->brush_nodes[root].mins, m->brush_nodes[root].maxs, 1.0, &t))
        return;
    stack[sp].node = (uint32_t)root;
    stack[sp++].t = t;
    while (sp > 0) {
        sp--;
        double limit = prune ? f->hit : 1.0;
        if (stack[sp].t > limit)
            continue;
        const bsp_brush_node *n = &m->brush_nodes[stack[sp].node];
        if (n->count == 0) {
            /* both children, the nearer on top (the stack holds at most one
             * pending sibling per level, the tree is at most 33 deep) */
            uint32_t c[2] = {stack[sp].node + 1, n->next};
            double tc[2];
            int in[2];
            for (int k = 0; k < 2; k++)
                in[k] = bsp_brush_slab(w, m->brush_nodes[c[k]].mins, m->brush_nodes[c[k]].maxs, limit, &tc[k]);
            int near = in[0] && in[1] ? tc[1] < tc[0] : !in[0];
            if (in[!near]) {
                stack[sp].node = c[!near];
                stack[sp++].t = tc[!near];
            }
            if (in[near]) {
                stack[sp].node = c[near];
                stack[sp++].t = tc[near];
            }
            continue;
        }
        for (uint32_t i = 0; i < n->count; i++) {
            uint32_t bi = m->brush_order[n->next + i];
            const bsp_model_brush *b = &m->brushes[bi];
            if (!bsp_brush_blocks(w->mask, b->contents))
                continue;
            double enter, leave;
            int32_t side;
            if (!bsp_brush_span(w, b, m->brush_bounds + 6 * (size_t)bi, limit, &enter, &leave, &side))
                continue;
            if (enter < 0.0)
                f->start_solid = 1;
            if (enter < 0.0 || enter <= f->t0) {
                if (leave > f->new_t0)
                    f->new_t0 = leave;
            } else if (enter < f->hit) {
                f->hit = enter;
                f->side = side;
                f->brush = bi;
            }
            if (prune)
                limit = f->hit;
        }
    }
}

static int bsp_brush_point_blocked(const bsp_brush_work *w, int32_t root, const float p[3])
{
    const bsp_model *m = w->m;
    uint32_t stack[BSP_BRUSH_TREE_STACK];
    int sp = 0;
    stack[sp++] = (uint32_t)root;
    while (sp > 0) {
        const bsp_brush_node *n = &m->brush_nodes[stack[--sp]];
        uint32_t at = (uint32_t)(n - m->brush_nodes);
        int out = 0;
        for (int k = 0; k < 3 && !out; k++)
            out = (double)p[k] < (double)n->mins[k] + w->neg_maxs[k] ||
                  (double)p[k] > (double)n->maxs[k] + w->neg_mins[k];
        if (out)
            continue;
        if (n->count == 0) {
            stack[sp++] = n->next;
            stack[sp++] = at + 1;
            continue;
        }
        for (uint32_t i = 0; i < n->count; i++) {
            const bsp_model_brush *b = &m->brushes[m->brush_order[n->next + i]];
            if (!bsp_brush_blocks(w->mask, b->contents))
                continue;
            const bsp_plane *sides = m->brush_sides + b->first_side;
            uint32_t k = 0;
            while (k < b->num_sides && (double)sides[k].normal[0] * p[0] + (double)sides[k].normal[1] * p[1] +
                                                   (double)sides[k].normal[2] * p[2] <
                                               bsp_brush_side_dist(w, &sides[k]))
                k++;
            if (k == b->num_sides)
                return 1;
        }
    }
    return 0;
}

static void bsp_brush_work_init(bsp_brush_work *w, const bsp_model *m, const float mins[3], const float maxs[3],
                                const float start[3], const float end[3], uint32_t mask)
{
    w->m = m;
    w->mask = mask;
    for (int a = 0; a < 3; a++) {
        w->s[a] = start[a];
        w->d[a] = (double)end[a] - start[a];
        w->inv[a] = 1.0 / w->d[a];
        w->neg_mins[a] = -(double)mins[a];
        w->neg_maxs[a] = -(double)maxs[a];
        w->reach_lo[a] = fmin(w->s[a], (double)end[a]) + mins[a];
        w->reach_hi[a] = fmax(w->s[a], (double)end[a]) + maxs[a];
    }
    for (int a = 0; a < 3; a++) {
        w->lo_at[a] = (w->neg_maxs[a] - w->s[a]) * w->inv[a];
        w->hi_at[a] = (w->neg_mins[a] - w->s[a]) * w->inv[a];
    }
    w->slab = fabs(w->d[0]) > BSP_BRUSH_SLAB_LENGTH || fabs(w->d[1]) > BSP_BRUSH_SLAB_LENGTH ||
              fabs(w->d[2]) > BSP_BRUSH_SLAB_LENGTH;
}

int bsp_brush_box_blocked(const bsp_model *m, int submodel, const float mins[3], const float maxs[3],
                          const float p[3], uint32_t mask)
{
    bsp_brush_work w;
    bsp_brush_work_init(&w, m, mins, maxs, p, p, mask);
    return bsp_model_has_brushes(m, submodel) && bsp_brush_point_blocked(&w, m->brush_roots[submodel], p);
}

static void bsp_brush_point_at(const bsp_brush_work *w, double t, float out[3])
{
    for (int a = 0; a < 3; a++)
        out[a] = (float)(w->s[a] + t * w->d[a]);
}

bsp_trace bsp_brush_trace(const bsp_model *m, int submodel, const float mins[3], const float maxs[3],
                          const float start[3], const float end[3], float skin, uint32_t mask)
{
    bsp_trace tr;
    memset(&tr, 0, sizeof tr);
    tr.fraction = 1.0f;
    tr.contents = BSP_CONTENTS_EMPTY;
    memcpy(tr.end, end, sizeof tr.end);
    bsp_brush_work w;
    bsp_brush_work_init(&w, m, mins, maxs, start, end, mask);
    int32_t root = m->brush_roots[submodel];

    /* The common case first: a start outside every brush, pruned by the
     * nearest entry. A start inside one gives up the pruning: the starting
     * solid is the union of the brushes it chains through, [0, t0), and
     * the hit the first entry after it (as the compiled hulls, whose
     * leaves merge touching brushes), found by walking again until t0
     * stops growing. */
    bsp_brush_found f = {-1.0, -1.0, 1.0, -1, 0, 0};
    bsp_brush_walk(&w, root, 1, &f);
    if (f.start_solid) {
        double t0 = f.new_t0;
        for (;;) {
            bsp_brush_found g = {t0, t0, 1.0, -1, 0, 0};
            bsp_brush_walk(&w, root, 0, &g);
            if (g.new_t0 <= t0) {
                f = g;
                break;
            }
            t0 = g.new_t0;
        }
        tr.start_solid = 1;
        if (f.t0 >= 1.0) {
            tr.all_solid = 1;
            tr.fraction = 0.0f;
            memcpy(tr.end, start, sizeof tr.end);
            tr.contents = BSP_CONTENTS_SOLID;
            return tr;
        }
        if (!(f.hit < 1.0))
            return tr;
    } else if (!(f.hit < 1.0)) {
        return tr;
    }

    /* The end: skin in front of the side entered, along the segment, then
     * checked free and pulled back towards the free stretch's start. */
    const bsp_plane *p = &m->brush_sides[f.side];
    double rate = -(p->normal[0] * w.d[0] + p->normal[1] * w.d[1] + p->normal[2] * w.d[2]);
    double t_lo = f.t0 > 0.0 ? f.t0 : 0.0;
    double first = rate > 0.0 ? f.hit - (double)skin / rate : t_lo;
    if (!(first > t_lo))
        first = t_lo;
    double t_end = first;
    float q[3];
    for (int k = 0;; k++) {
        bsp_brush_point_at(&w, t_end, q);
        if (!bsp_brush_point_blocked(&w, root, q))
            break;
        if (k > BSP_BRUSH_RETRIES) {
            /* nothing free between leaving the starting solid and the hit */
            tr.fraction = 0.0f;
            memcpy(tr.end, start, sizeof tr.end);
            t_end = -1.0;
            break;
        }
        t_end = first - (first - t_lo) * ldexp(1.0, k - BSP_BRUSH_RETRIES);
    }
    if (t_end >= 0.0) {
        tr.fraction = (float)t_end;
        if (tr.fraction >= 1.0f)
            tr.fraction = nextafterf(1.0f, 0.0f);
        memcpy(tr.end, q, sizeof q);
    }
    for (int a = 0; a < 3; a++)
        tr.plane.normal[a] = p->normal[a] + 0.0f;
    tr.plane.dist = (float)bsp_brush_side_dist(&w, p);
    tr.contents = m->brushes[f.brush].contents;
    return tr;
}

/* ---- the dispatch --------------------------------------------------------------- */

/* The smallest compiled box of submodel holding [mins, maxs] (within
 * bsp_model_hull_for_box's tolerance), by volume, the first of equals;
 * NULL when none does. */
static const bsp_hull *bsp_nearest_larger_hull(const bsp_model *m, int submodel, const float mins[3],
                                               const float maxs[3])
{
    const bsp_hull *best = NULL;
    double best_volume = INFINITY;
    for (uint32_t k = 0; k < m->num_hulls; k++) {
        const bsp_hull *h = &m->hulls[(size_t)submodel * m->num_hulls + k];
        int holds = 1;
        double volume = 1.0;
        for (int a = 0; a < 3; a++) {
            holds &= h->mins[a] <= mins[a] + BSP_HULL_BOX_TOLERANCE && h->maxs[a] >= maxs[a] - BSP_HULL_BOX_TOLERANCE;
            volume *= (double)h->maxs[a] - h->mins[a];
        }
        if (holds && volume < best_volume) {
            best = h;
            best_volume = volume;
        }
    }
    return best;
}

bsp_trace bsp_trace_box_ex(const bsp_model *m, int submodel, const float mins[3], const float maxs[3],
                           const float start[3], const float end[3], const bsp_trace_options *opt)
{
    bsp_trace_options o = opt ? *opt : bsp_default_trace_options();
    if (!m || !mins || !maxs || !start || !end)
        return bsp_trace_failed(BSP_ERR_ARGUMENT, start);
    if (!bsp_finite3(mins) || !bsp_finite3(maxs) || !bsp_finite3(start) || !bsp_finite3(end))
        return bsp_trace_failed(BSP_ERR_NONFINITE, start);
    if (submodel < 0 || (uint32_t)submodel >= m->num_submodels)
        return bsp_trace_failed(BSP_ERR_RANGE, start);
    if (mins[0] > maxs[0] || mins[1] > maxs[1] || mins[2] > maxs[2])
        return bsp_trace_failed(BSP_ERR_ARGUMENT, start);
    if (!(o.skin >= 0.0f && o.skin <= BSP_SKIN_MAX) ||
        (o.box_hulls != BSP_BOX_EXACT && o.box_hulls != BSP_BOX_NEAREST_LARGER))
        return bsp_trace_failed(BSP_ERR_RANGE, start);
    for (int a = 0; a < 3; a++)
        if (!(fabsf(start[a]) <= BSP_MAX_COORD && fabsf(end[a]) <= BSP_MAX_COORD && fabsf(mins[a]) <= BSP_MAX_COORD &&
              fabsf(maxs[a]) <= BSP_MAX_COORD))
            return bsp_trace_failed(BSP_ERR_RANGE, start);
    const bsp_hull *h = bsp_model_hull_for_box(m, submodel, mins, maxs);
    if (h)
        return bsp_trace_box_hull(m, h, mins, start, end, &o);
    if (o.box_hulls == BSP_BOX_NEAREST_LARGER) {
        h = bsp_nearest_larger_hull(m, submodel, mins, maxs);
        return h ? bsp_trace_box_hull(m, h, mins, start, end, &o) : bsp_trace_failed(BSP_ERR_NO_HULL, start);
    }
    if (!bsp_model_has_brushes(m, submodel))
        return bsp_trace_failed(BSP_ERR_NO_HULL, start);
    return bsp_brush_trace(m, submodel, mins, maxs, start, end, o.skin, o.blocking);
}
