/* The compiler: brushes per hull, the solid-leaf BSP build and the public
 * bsp_compile_map.
 *
 * The tree is a brush BSP (DESIGN.md, "A solid-leaf tree from brushes";
 * the BSP FAQ 1.8 for the build, 1.9 for partitioning with a thick plane,
 * 1.20 for robustness, 1.22 for the choice of splitter, 1.23 for doing it
 * on an explicit stack). A work item is a convex region, known only
 * through the brush fragments inside it. A fragment whose every side has
 * been a splitter on the path fills its region; the item becomes a leaf
 * when no fragment stronger than the strongest filling one is left. */
#include "compile.h"

#include "extras.h"
#include "grid.h"
#include "mathlib.h"
#include "mem.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- splitter choice --------------------------------------------------------- */

/* Score weights of BSP_SPLITTER_BALANCE (lower is better; FAQ 1.22
 * trades splitting against balance; the cost model BSP_SPLITTER_SAH is
 * further down): cutting a fragment that still has open sides costs
 * BSP_SPLIT_COST (its open faces then need splitters on both sides), one
 * with none left BSP_IDLE_SPLIT_COST, each fragment of imbalance between
 * the sides BSP_BALANCE_COST, an open side lying on the candidate gains
 * BSP_FACING_GAIN (the node finishes it), and a non-axial plane pays
 * BSP_NONAXIAL_COST (axial planes take the fast path at run time).
 * Measured on E1M1's three default hulls: 13,527 nodes and depths 22/28/24,
 * against 17,010 nodes with all weights 1; on 1,000 random brushes packed
 * into 2048^3 balance 2 instead of 1 cuts the deepest leaf from 119 to 55
 * for 5% more nodes on E1M1. */
#define BSP_SPLIT_COST 8
#define BSP_IDLE_SPLIT_COST 1
#define BSP_BALANCE_COST 2
#define BSP_FACING_GAIN 8
#define BSP_NONAXIAL_COST 8

#define BSP_FRONT 0
#define BSP_BACK 1
#define BSP_CUT 2

typedef struct bsp_work {
    bsp_brush **frags;
    size_t num;
    int32_t parent; /* node whose child slot this item fills, -1 the root */
    int side;
    int floor;      /* contents already filling the whole region */
    double box[6];  /* bounds of the region (mins, maxs), clipped to the fragments' at the root */
} bsp_work;

typedef struct bsp_builder {
    const bsp_plane_pool *pool;
    uint64_t rng;
    int samples;
    int splitter;     /* BSP_SPLITTER_* */
    uint32_t stamp;
    uint32_t *mark;   /* [pairs] stamp of the last node that listed the pair */
    int32_t *facing;  /* [pairs] unused fragment sides on the pair */
    size_t max_mark, max_facing, num_marks; /* room in mark and facing; marks set to 0 so far */
    int32_t *cands;
    size_t num_cands, max_cands;
    uint8_t *done;     /* [fragments of the item] no open side left */
    size_t max_done;
    double *bounds;    /* [6 * fragments] sorted mins and maxs per axis */
    size_t max_bounds;
    double *boxes;     /* [6 * fragments] box centres, then half sizes */
    size_t max_boxes;
    size_t *picks;     /* positions of the sampled non-axial candidates */
    size_t max_picks;
    bsp_work *stack;
    size_t sp, max_stack;
    int32_t *parent;  /* [nodes] parent node, for collapsing */
    size_t max_parent;
    bsp_tree *tree;
} bsp_builder;

static uint64_t bsp_rng_next(uint64_t *s)
{
    /* splitmix64: fixed sequence on every platform */
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Which side of plane p (of axial type `type` or BSP_PLANE_ANY) the
 * fragment lies on: the bounds decide axial planes exactly and most others;
 * the vertices decide the rest. */
/* Signed distances to p that bound the fragment's bounding box. */
static void bsp_box_range(const bsp_brush *b, const bsp_dplane *p, double *lo, double *hi)
{
    double c = -p->dist, r = 0;
    for (int k = 0; k < 3; k++) {
        c += p->normal[k] * 0.5 * (b->mins[k] + b->maxs[k]);
        r += fabs(p->normal[k]) * 0.5 * (b->maxs[k] - b->mins[k]);
    }
    *lo = c - r;
    *hi = c + r;
}

static int bsp_frag_classify(const bsp_brush *b, const bsp_dplane *p, int type, double *dmin, double *dmax)
{
    double lo, hi;
    if (type < 3) {
        lo = b->mins[type] - p->dist;
        hi = b->maxs[type] - p->dist;
    } else {
        bsp_box_range(b, p, &lo, &hi);
        if (lo < -BSP_ON_EPSILON && hi > BSP_ON_EPSILON)
            bsp_brush_plane_range(b, p, &lo, &hi);
    }
    *dmin = lo;
    *dmax = hi;
    if (lo >= -BSP_ON_EPSILON && hi <= BSP_ON_EPSILON)
        return hi + lo > 0 ? BSP_FRONT : BSP_BACK;
    if (lo >= -BSP_ON_EPSILON)
        return BSP_FRONT;
    if (hi <= BSP_ON_EPSILON)
        return BSP_BACK;
    return BSP_CUT;
}

/* Every side is a splitter on the path: the fragment is the whole region. */
static int bsp_frag_filled(const bsp_brush *b)
{
    for (int i = 0; i < b->num_sides; i++)
        if (b->sides[i].used != BSP_SIDE_USED)
            return 0;
    return 1;
}

/* No side left that could still be a splitter. */
static int bsp_frag_done(const bsp_brush *b)
{
    for (int i = 0; i < b->num_sides; i++)
        if (b->sides[i].used == BSP_SIDE_OPEN)
            return 0;
    return 1;
}

/* First index of sorted a[0..n) with a[i] >= x (or_equal) or a[i] > x;
 * n if none. */
static size_t bsp_search(const double *a, size_t n, double x, int or_equal)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (or_equal ? a[mid] >= x : a[mid] > x)
            hi = mid;
        else
            lo = mid + 1;
    }
    return lo;
}

/* Scoring a non-axial candidate tests every fragment of the item (an axial
 * one takes binary searches in sorted bounds), so scoring them all is
 * quadratic in the fragments at the top of a large level: 66% of the
 * compile of 10,000 generated brushes. Above BSP_SCORE_BUDGET fragment
 * tests per node only a seeded random sample of the non-axial candidates
 * is scored, at least BSP_SCORE_MIN_SAMPLE of them, in their order; every
 * axial candidate still is. Below the budget (E1M1's every node: 383,432
 * tests at most, the small generated levels of the tests) nothing changes.
 * Any splitter gives an exact tree; the sample only trades tree size for
 * time. The budget bounds the scoring of a level of N fragments by about
 * 2 N sqrt(6 budget): at 4e6 it was 46% of the instructions of a
 * 4,000-brush generated compile; at 4e5 that compile runs 29% fewer
 * instructions and gives the same tree, 10,000 brushes give 473,689 nodes
 * instead of 473,698, the 4,640-brush terrain 123,022 instead of 122,916. */
#define BSP_SCORE_BUDGET 400000.0
#define BSP_SCORE_MIN_SAMPLE 16

static int bsp_sample_nonaxial(bsp_builder *bl, size_t num_frags, size_t *num_cands)
{
    size_t n = *num_cands, num_nonaxial = 0;
    if ((double)n * (double)num_frags <= BSP_SCORE_BUDGET)
        return BSP_OK;
    for (size_t c = 0; c < n; c++)
        num_nonaxial += bl->pool->types[2 * (size_t)bl->cands[c]] >= 3;
    if ((double)num_nonaxial * (double)num_frags <= BSP_SCORE_BUDGET)
        return BSP_OK;
    size_t keep = (size_t)(BSP_SCORE_BUDGET / (double)num_frags);
    if (keep < BSP_SCORE_MIN_SAMPLE)
        keep = BSP_SCORE_MIN_SAMPLE;
    if (keep >= num_nonaxial)
        return BSP_OK;
    if (bsp_mem_reserve((void **)&bl->picks, &bl->max_picks, num_nonaxial, sizeof *bl->picks) != 0)
        return BSP_ERR_NOMEM;
    size_t m = 0;
    for (size_t c = 0; c < n; c++)
        if (bl->pool->types[2 * (size_t)bl->cands[c]] >= 3)
            bl->picks[m++] = c;
    for (size_t i = 0; i < keep; i++) {
        size_t j = i + (size_t)(bsp_rng_next(&bl->rng) % (uint64_t)(m - i));
        size_t t = bl->picks[i];
        bl->picks[i] = bl->picks[j];
        bl->picks[j] = t;
    }
    bsp_sort_sizes(bl->picks, keep);
    size_t out = 0, p = 0;
    for (size_t c = 0; c < n; c++) {
        if (bl->pool->types[2 * (size_t)bl->cands[c]] < 3)
            bl->cands[out++] = bl->cands[c];
        else if (p < keep && bl->picks[p] == c) {
            bl->cands[out++] = bl->cands[c];
            p++;
        }
    }
    *num_cands = out;
    return BSP_OK;
}

/* How many of the boxes [first, last) lie wholly in front of p and how
 * many wholly behind it, within BSP_ON_EPSILON (a flat box counts on
 * both). The boxes are boxes[k * stride + i] centre component k,
 * boxes[(3 + k) * stride + i] half size. */
static void bsp_score_boxes(const bsp_dplane *p, const double *boxes, size_t stride, size_t first,
                            size_t last, long *front, long *back)
{
    const double n0 = p->normal[0], n1 = p->normal[1], n2 = p->normal[2], dist = p->dist;
    const double a0 = fabs(n0), a1 = fabs(n1), a2 = fabs(n2);
    const double *cx = boxes, *cy = boxes + stride, *cz = boxes + 2 * stride;
    const double *hx = boxes + 3 * stride, *hy = boxes + 4 * stride, *hz = boxes + 5 * stride;
    long nf = 0, nb = 0;
    for (size_t i = first; i < last; i++) {
        double d = n0 * cx[i] + n1 * cy[i] + n2 * cz[i] - dist;
        double r = a0 * hx[i] + a1 * hy[i] + a2 * hz[i];
        nf += d - r >= -BSP_ON_EPSILON;
        nb += d + r <= BSP_ON_EPSILON;
    }
    *front = nf;
    *back = nb;
}

/* ---- the cost model (BSP_SPLITTER_SAH) ------------------------------------------ */

/* Surface-area heuristic, as Havran's thesis (2000, ch. 4) states it for
 * kd-trees and Ize, Wald and Parker ("Ray Tracing with the BSP Tree",
 * 2008) for general planes: a walk that reaches a region crosses a child
 * with probability about area(child) / area(region), so a plane costs
 * one test plus, per side, that ratio times the estimated cost below it.
 * Here a region's estimated cost is its open fragments (the ones with a
 * side still to become a splitter); fragments with none cost nothing more,
 * and a cut one is counted on both sides. There is no early termination:
 * a solid-leaf tree must resolve every open side, so the model only
 * chooses the order, and planes that cut off large empty or fully solid
 * parts of a region come first. Regions are approximated by boxes: the
 * root's is the fragments' bounds, a child's the tight bounds of the
 * parent box's part on its side (exact for axial planes). Non-axial
 * planes cost BSP_SAH_NONAXIAL_COST tests (the walks' axial fast path). */
#define BSP_SAH_NONAXIAL_COST 1.1

static double bsp_min(double a, double b)
{
    return a < b ? a : b;
}

static double bsp_max(double a, double b)
{
    return a > b ? a : b;
}

/* Bounds of the fragments, mins then maxs (all zero for none). */
static void bsp_frags_bounds(bsp_brush *const *frags, size_t n, double box[6])
{
    for (int k = 0; k < 3; k++) {
        box[k] = n ? frags[0]->mins[k] : 0;
        box[3 + k] = n ? frags[0]->maxs[k] : 0;
        for (size_t i = 1; i < n; i++) {
            box[k] = bsp_min(box[k], frags[i]->mins[k]);
            box[3 + k] = bsp_max(box[3 + k], frags[i]->maxs[k]);
        }
    }
}

/* Surface area; an empty (inverted) box has none. */
static double bsp_box_area(const double box[6])
{
    double d[3];
    for (int k = 0; k < 3; k++)
        d[k] = bsp_max(box[3 + k] - box[k], 0.0);
    return 2.0 * (d[0] * d[1] + d[1] * d[2] + d[2] * d[0]);
}

/* The corners of a box: corner i has coordinate k at the maximum when bit
 * k of i is set. */
static void bsp_box_corners(const double in[6], double corner[8][3])
{
    for (int i = 0; i < 8; i++)
        for (int k = 0; k < 3; k++)
            corner[i][k] = in[(i >> k & 1) ? 3 + k : k];
}

/* Tight bounds of the parts of box `in` (whose corners are `corner`,
 * bsp_box_corners) in front of p (out[0]) and behind it (out[1]), p of
 * axial type `type` or BSP_PLANE_ANY: each part's corners and the
 * crossings of the box's edges. An empty part gives an inverted box. The
 * cost model scores every candidate of a region against one box, so the
 * corners are found once per region. */
static void bsp_box_split(const double in[6], const double corner[8][3], const bsp_dplane *p, int type,
                          double out[2][6])
{
    for (int k = 0; k < 3; k++)
        if (in[k] > in[3 + k]) {
            memcpy(out[0], in, 6 * sizeof *in);
            memcpy(out[1], in, 6 * sizeof *in);
            return;
        }
    if (type < 3) {
        /* Pair planes are canonical: an axial one points along +axis. */
        memcpy(out[0], in, 6 * sizeof *in);
        memcpy(out[1], in, 6 * sizeof *in);
        out[0][type] = bsp_max(in[type], p->dist);
        out[1][3 + type] = bsp_min(in[3 + type], p->dist);
        return;
    }
    double d[8];
    int num_front = 0, num_back = 0;
    for (int i = 0; i < 8; i++) {
        d[i] = -p->dist;
        for (int k = 0; k < 3; k++)
            d[i] += p->normal[k] * corner[i][k];
        num_front += d[i] > 0;
        num_back += d[i] < 0;
    }
    for (int side = 0; side < 2; side++)
        for (int k = 0; k < 3; k++) {
            out[side][k] = INFINITY;
            out[side][3 + k] = -INFINITY;
        }
    /* Wholly on one side (most candidates of a large region): that side's
     * part is the box itself, the min and max over its corners, and no
     * edge crosses the plane. */
    if (num_front == 8 || num_back == 8) {
        memcpy(out[num_front == 8 ? 0 : 1], in, 6 * sizeof *in);
        return;
    }
    for (int i = 0; i < 8; i++) {
        for (int side = 0; side < 2; side++) {
            if (side ? d[i] > 0 : d[i] < 0)
                continue;
            for (int k = 0; k < 3; k++) {
                out[side][k] = bsp_min(out[side][k], corner[i][k]);
                out[side][3 + k] = bsp_max(out[side][3 + k], corner[i][k]);
            }
        }
        /* An edge along axis k crosses the plane at a point whose other
         * two coordinates are its ends', one end on each side: only
         * coordinate k can widen either part. */
        for (int k = 0, bit = 1; k < 3; k++, bit <<= 1) {
            int j = i | bit;
            if (j == i || !((d[i] > 0 && d[j] < 0) || (d[i] < 0 && d[j] > 0)))
                continue;
            double t = d[i] / (d[i] - d[j]);
            double x = corner[i][k] + t * (corner[j][k] - corner[i][k]);
            for (int side = 0; side < 2; side++) {
                out[side][k] = bsp_min(out[side][k], x);
                out[side][3 + k] = bsp_max(out[side][3 + k], x);
            }
        }
    }
}

/* The plane pair (index / 2) to split the item by. The item has at least
 * one fragment with an unused side. */
static int bsp_choose_splitter(bsp_builder *bl, const bsp_work *w, int32_t *out)
{
    if (++bl->stamp == 0) { /* after 2^32 nodes: no mark may look current */
        memset(bl->mark, 0, bl->num_marks * sizeof *bl->mark);
        bl->stamp = 1;
    }
    bl->num_cands = 0;
    if (bsp_mem_reserve((void **)&bl->done, &bl->max_done, w->num, 1) != 0)
        return BSP_ERR_NOMEM;
    for (size_t f = 0; f < w->num; f++) {
        const bsp_brush *b = w->frags[f];
        bl->done[f] = (uint8_t)bsp_frag_done(b);
        for (int i = 0; i < b->num_sides; i++) {
            if (b->sides[i].used != BSP_SIDE_OPEN)
                continue;
            int32_t pair = b->sides[i].plane >> 1;
            if (bl->mark[pair] != bl->stamp) {
                bl->mark[pair] = bl->stamp;
                bl->facing[pair] = 0;
                if (bl->num_cands == bl->max_cands &&
                    bsp_mem_reserve((void **)&bl->cands, &bl->max_cands, bl->num_cands + 1,
                                    sizeof *bl->cands) != 0)
                    return BSP_ERR_NOMEM;
                bl->cands[bl->num_cands++] = pair;
            }
            bl->facing[pair]++;
        }
    }
    size_t n = bl->num_cands;
    if (bl->samples > 0 && n > (size_t)bl->samples) {
        /* A partial Fisher-Yates shuffle picks the sample. */
        for (size_t i = 0; i < (size_t)bl->samples; i++) {
            size_t j = i + (size_t)(bsp_rng_next(&bl->rng) % (uint64_t)(n - i));
            int32_t t = bl->cands[i];
            bl->cands[i] = bl->cands[j];
            bl->cands[j] = t;
        }
        n = (size_t)bl->samples;
    }
    if (bsp_sample_nonaxial(bl, w->num, &n) != BSP_OK)
        return BSP_ERR_NOMEM;
    /* Sorted bounds per axis, for open [0] and finished [1] fragments: the
     * counts for an axial candidate are then two binary searches each.
     * Both ways of counting give the same numbers. */
    size_t nf = w->num, num_kind[2] = {0, 0};
    int sorted = nf >= 16 && n >= 8;
    for (size_t f = 0; f < nf; f++)
        num_kind[bl->done[f]]++;
    if (sorted) {
        if (bsp_mem_reserve((void **)&bl->bounds, &bl->max_bounds, 6 * nf, sizeof *bl->bounds) != 0)
            return BSP_ERR_NOMEM;
        size_t at[2] = {0, num_kind[0]};
        for (size_t f = 0; f < nf; f++) {
            size_t i = at[bl->done[f]]++;
            for (int t = 0; t < 3; t++) {
                bl->bounds[(2 * t) * nf + i] = w->frags[f]->mins[t];
                bl->bounds[(2 * t + 1) * nf + i] = w->frags[f]->maxs[t];
            }
        }
        for (int a = 0; a < 6; a++) {
            bsp_sort_doubles(bl->bounds + a * nf, num_kind[0]);
            bsp_sort_doubles(bl->bounds + a * nf + num_kind[0], num_kind[1]);
        }
    }
    /* Box centres and half sizes for the non-axial candidates, one array
     * per component, open fragments first: the scoring loop is then two
     * plain runs with no store through the fragment's kind. */
    if (bsp_mem_reserve((void **)&bl->boxes, &bl->max_boxes, 6 * nf, sizeof *bl->boxes) != 0)
        return BSP_ERR_NOMEM;
    size_t slot[2] = {0, num_kind[0]};
    for (size_t f = 0; f < nf; f++) {
        size_t i = slot[bl->done[f]]++;
        for (int k = 0; k < 3; k++) {
            bl->boxes[k * nf + i] = 0.5 * (w->frags[f]->mins[k] + w->frags[f]->maxs[k]);
            bl->boxes[(3 + k) * nf + i] = 0.5 * (w->frags[f]->maxs[k] - w->frags[f]->mins[k]);
        }
    }
    size_t score_tests = 0;
    double best_cost = 0;
    int32_t best = -1;
    double area = bsp_box_area(w->box);
    /* A region with no area left (a sliver the thick plane kept) has no
     * probabilities to weigh: the balance rule decides there. */
    int sah = bl->splitter == BSP_SPLITTER_SAH && area > 0;
    double corner[8][3];
    bsp_box_corners(w->box, corner);
    for (size_t c = 0; c < n; c++) {
        int32_t pair = bl->cands[c];
        const bsp_dplane *p = &bl->pool->planes[2 * (size_t)pair];
        int type = bl->pool->types[2 * (size_t)pair];
        long front[2] = {0, 0}, back[2] = {0, 0}, cut[2];
        long total[2] = {0, 0};
        if (type < 3 && sorted) {
            double lo_edge = p->dist - BSP_ON_EPSILON, hi_edge = p->dist + BSP_ON_EPSILON;
            for (int k = 0; k < 2; k++) {
                const double *mins = bl->bounds + (2 * type) * nf + (k ? num_kind[0] : 0);
                const double *maxs = bl->bounds + (2 * type + 1) * nf + (k ? num_kind[0] : 0);
                size_t m = num_kind[k];
                total[k] = (long)m;
                front[k] = (long)(m - bsp_search(mins, m, lo_edge, 1));
                back[k] = (long)bsp_search(maxs, m, hi_edge, 0);
            }
        } else if (type < 3) {
            double lo_edge = p->dist - BSP_ON_EPSILON, hi_edge = p->dist + BSP_ON_EPSILON;
            for (size_t f = 0; f < nf; f++) {
                int k = bl->done[f];
                total[k]++;
                front[k] += w->frags[f]->mins[type] >= lo_edge;
                back[k] += w->frags[f]->maxs[type] <= hi_edge;
            }
        } else {
            score_tests += nf;
            for (int k = 0; k < 2; k++) {
                size_t first = k ? num_kind[0] : 0;
                total[k] = (long)num_kind[k];
                bsp_score_boxes(p, bl->boxes, nf, first, first + num_kind[k], &front[k], &back[k]);
            }
        }
        for (int k = 0; k < 2; k++) {
            cut[k] = total[k] - front[k] - back[k];
            if (cut[k] < 0)
                cut[k] = 0; /* flat fragments counted on both sides */
        }
        double cost;
        if (sah) {
            double part[2][6];
            bsp_box_split(w->box, (const double(*)[3])corner, p, type, part);
            cost = (type < 3 ? 1.0 : BSP_SAH_NONAXIAL_COST) +
                   (bsp_box_area(part[0]) * (double)(front[0] + cut[0]) +
                    bsp_box_area(part[1]) * (double)(back[0] + cut[0])) / area;
        } else {
            long imbalance = labs(front[0] + front[1] - back[0] - back[1]);
            cost = (double)(BSP_SPLIT_COST * cut[0] + BSP_IDLE_SPLIT_COST * cut[1] +
                            BSP_BALANCE_COST * imbalance - BSP_FACING_GAIN * (long)bl->facing[pair] +
                            (type < 3 ? 0 : BSP_NONAXIAL_COST));
        }
        if (best < 0 || cost < best_cost) {
            best = pair;
            best_cost = cost;
        }
    }
    if (score_tests > bl->tree->max_score_tests)
        bl->tree->max_score_tests = score_tests;
    *out = best;
    return BSP_OK;
}

/* ---- hidden sides ------------------------------------------------------------------ */

#define BSP_MAX_PIECES 64
/* Planes of a coverer whose classes of a whole piece bsp_pieces_minus
 * keeps for the cutting (past them it classifies again). */
#define BSP_MAX_SEEN 64

static int bsp_boxes_touch(const double amin[3], const double amax[3], const double bmin[3],
                           const double bmax[3])
{
    for (int k = 0; k < 3; k++)
        if (amin[k] > bmax[k] + BSP_ON_EPSILON || bmin[k] > amax[k] + BSP_ON_EPSILON)
            return 0;
    return 1;
}

/* Bounds of a winding's points. */
static void bsp_winding_bounds(const bsp_winding *w, double mins[3], double maxs[3])
{
    for (int k = 0; k < 3; k++) {
        mins[k] = HUGE_VAL;
        maxs[k] = -HUGE_VAL;
    }
    for (int j = 0; j < w->num_points; j++)
        for (int k = 0; k < 3; k++) {
            mins[k] = fmin(mins[k], w->points[j][k]);
            maxs[k] = fmax(maxs[k], w->points[j][k]);
        }
}

/* Every point of w within eps of p: w lies on p in the thick-plane sense. */
static int bsp_winding_on_plane(const bsp_winding *w, const bsp_dplane *p, double eps)
{
    for (int i = 0; i < w->num_points; i++) {
        double d = bsp_dot3(w->points[i], p->normal) - p->dist;
        if (d > eps || d < -eps)
            return 0;
    }
    return 1;
}

/* A piece of a face on `face_plane` that is behind or on every plane of
 * brush c may still lie on c's surface rather than inside c: when it is on
 * one of c's sides (within BSP_ON_EPSILON, the tree build's "on") that
 * faces the same way. Such a piece is where the two brushes' faces
 * coincide, and it must stay visible: were c allowed to hide it, c's face
 * could equally be hidden by the face's brush, and the two faces, the only
 * boundary there, would both go (a region behind them would then become a
 * leaf full of both brushes). The thick split alone cannot tell "on c's
 * side" from "inside c". A side on the face's own pool plane is the exact
 * case, taken before any cutting by bsp_mark_hidden. Faces on c's sides
 * turned around (flush contact, gaps up to BSP_ON_EPSILON) are inside c. */
static int bsp_piece_on_surface(const bsp_winding *w, const bsp_brush *c, int32_t face_plane,
                                const bsp_plane_pool *pool)
{
    const bsp_dplane *fp = &pool->planes[face_plane];
    for (int j = 0; j < c->num_sides; j++) {
        const bsp_dplane *p = &pool->planes[c->sides[j].plane];
        if (bsp_dot3(p->normal, fp->normal) > 0 && bsp_winding_on_plane(w, p, BSP_ON_EPSILON))
            return 1;
    }
    return 0;
}

/* Pieces may hold one winding they do not own (a face being tested): it is
 * never freed. */
static void bsp_piece_free(bsp_winding *w, const bsp_winding *borrowed)
{
    if (w != borrowed)
        bsp_winding_free(w);
}

/* Appends w to the pieces out[0, *n); when they are BSP_MAX_PIECES
 * already, frees w instead and returns -1. */
static int bsp_piece_keep(bsp_winding **out, int *n, bsp_winding *w, const bsp_winding *borrowed)
{
    if (*n == BSP_MAX_PIECES) {
        bsp_piece_free(w, borrowed);
        return -1;
    }
    out[(*n)++] = w;
    return BSP_OK;
}

/* Cuts the part of each piece inside brush c away (polygon minus convex
 * polytope: what lies in front of any of c's planes stays), keeping what
 * lies on c's surface (bsp_piece_on_surface). Sides of c on the face's own
 * plane turned around are skipped: the face lies on them and c is in front
 * of it there. `borrowed` (may be NULL) is the piece not to free. Returns
 * BSP_OK, or BSP_ERR_NOMEM; *num = -1 when the pieces grow too many to
 * follow. */
static int bsp_pieces_minus(bsp_winding **pieces, int *num, const bsp_brush *c, int32_t face_plane,
                            const bsp_plane_pool *pool, const bsp_winding *borrowed, int *removed)
{
    bsp_winding *out[BSP_MAX_PIECES];
    uint8_t seen[BSP_MAX_SEEN];
    int n = 0, status = BSP_OK;
    for (int i = 0; i < *num; i++) {
        bsp_winding *rest = pieces[i];
        pieces[i] = NULL;
        /* A piece wholly in front of one of c's planes lies outside c and
         * stays whole. Found first, before any plane cuts it: cut by the
         * planes in order, it would come back as the same area in several
         * pieces (a neighbour that only meets the face along an edge
         * cuts it once, then has the rest in front), which every later
         * brush would have to cut again. The classes found are used by
         * the cutting below while the piece is still whole. */
        int outside = 0, num_seen = c->num_sides < BSP_MAX_SEEN ? c->num_sides : BSP_MAX_SEEN;
        for (int j = 0; j < c->num_sides && !outside; j++) {
            int where = c->sides[j].plane == (face_plane ^ 1)
                            ? BSP_WINDING_BACK
                            : bsp_winding_classify(rest, &pool->planes[c->sides[j].plane], BSP_ON_EPSILON);
            outside = where == BSP_WINDING_FRONT;
            if (j < num_seen)
                seen[j] = (uint8_t)where;
        }
        if (outside) {
            if ((status = bsp_piece_keep(out, &n, rest, borrowed)) != BSP_OK)
                break;
            continue;
        }
        int whole = 1; /* rest is still the piece the classes are of */
        for (int j = 0; j < c->num_sides && rest; j++) {
            if (c->sides[j].plane == (face_plane ^ 1))
                continue;
            /* A piece wholly on one side stays as it is (bsp_winding_split
             * would give a copy of it): behind, it goes on to the next
             * plane. Most tests end so: on the 4,640-brush terrain 77%
             * behind and 19% in front. */
            const bsp_dplane *p = &pool->planes[c->sides[j].plane];
            int where = whole && j < num_seen ? seen[j] : bsp_winding_classify(rest, p, BSP_ON_EPSILON);
            if (where == BSP_WINDING_BACK)
                continue;
            whole = 0;
            bsp_winding *f = rest, *b = NULL;
            if (where == BSP_WINDING_CUT) {
                if (bsp_winding_split(rest, p, BSP_ON_EPSILON, &f, &b) != BSP_OK) {
                    status = BSP_ERR_NOMEM;
                    break;
                }
                bsp_piece_free(rest, borrowed);
            }
            rest = b;
            if (f && (status = bsp_piece_keep(out, &n, f, borrowed)) != BSP_OK)
                break;
        }
        if (status == BSP_OK && rest && rest->num_points >= 3 && bsp_piece_on_surface(rest, c, face_plane, pool)) {
            if (n == BSP_MAX_PIECES) {
                status = -1;
            } else {
                out[n++] = rest;
                rest = NULL;
            }
        }
        if (rest)
            *removed = 1;
        bsp_piece_free(rest, borrowed);
        if (status != BSP_OK)
            break;
    }
    for (int i = 0; i < *num; i++)
        bsp_piece_free(pieces[i], borrowed);
    memcpy(pieces, out, (size_t)n * sizeof *out);
    *num = n;
    if (status == -1) {
        for (int i = 0; i < n; i++)
            bsp_piece_free(pieces[i], borrowed);
        *num = -1;
        return BSP_OK;
    }
    return status;
}

/* Keeps with every side the parts of its face outside the other brushes at
 * least as strong (qbsp's CSG removes the rest of such faces), and marks
 * BSP_SIDE_HIDDEN the sides with no such part: those never need to be
 * splitters. "Outside" is measured with the thick plane of the build, and
 * a face part on the surface of another brush (on a side of it that faces
 * the same way) is outside it, whether that side is on the face's own pool
 * plane or only within BSP_ON_EPSILON of it (bsp_piece_on_surface). */
static int bsp_mark_hidden(bsp_brush **b, size_t n, const bsp_plane_pool *pool, size_t *pair_tests)
{
    bsp_winding *pieces[BSP_MAX_PIECES];
    bsp_brush_grid grid;
    size_t *near = bsp_mem_array(n, sizeof *near);
    if (!near || bsp_grid_build(&grid, b, n, BSP_ON_EPSILON, 1) != BSP_OK) {
        bsp_mem_free(near);
        return BSP_ERR_NOMEM;
    }
    int status = BSP_OK;
    for (size_t i = 0; i < n && status == BSP_OK; i++) {
        /* The brushes that can cover faces of brush i. */
        size_t num_near = 0, num_touch = bsp_grid_near(&grid, b, i, near, pair_tests);
        int strength = bsp_contents_strength(b[i]->contents);
        for (size_t q = 0; q < num_touch; q++)
            if (bsp_contents_strength(b[near[q]]->contents) >= strength)
                near[num_near++] = near[q];
        for (int s = 0; s < b[i]->num_sides && num_near; s++) {
            const bsp_winding *w = b[i]->sides[s].winding;
            int32_t plane = b[i]->sides[s].plane;
            double wmin[3], wmax[3];
            bsp_winding_bounds(w, wmin, wmax);
            int num = 0, removed = 0;
            for (size_t q = 0; q < num_near && num >= 0; q++) {
                const bsp_brush *c = b[near[q]];
                if (!bsp_boxes_touch(wmin, wmax, c->mins, c->maxs))
                    continue;
                /* A side of c on the face's own plane: all of the face
                 * that c could hide lies on c's surface. */
                int same = 0;
                for (int j = 0; j < c->num_sides && !same; j++)
                    same = c->sides[j].plane == plane;
                if (same)
                    continue;
                if (!removed && num == 0) {
                    pieces[0] = (bsp_winding *)w; /* never changed nor freed, as borrowed */
                    num = 1;
                }
                if (bsp_pieces_minus(pieces, &num, c, plane, pool, w, &removed) != BSP_OK) {
                    status = BSP_ERR_NOMEM;
                    break;
                }
                if (num == 0)
                    break;
            }
            bsp_side *side = &b[i]->sides[s];
            if (status == BSP_OK && removed && num == 0) {
                side->used = BSP_SIDE_HIDDEN;
            } else if (status == BSP_OK && removed && num > 0) {
                for (int j = 0; j < num && status == BSP_OK; j++)
                    if (pieces[j] == w && !(pieces[j] = bsp_winding_copy(w)))
                        status = BSP_ERR_NOMEM;
                if (status == BSP_OK &&
                    (side->visible = bsp_mem_array((size_t)num, sizeof *side->visible)) != NULL) {
                    memcpy(side->visible, pieces, (size_t)num * sizeof *pieces);
                    side->num_visible = num;
                    num = 0;
                } else {
                    status = BSP_ERR_NOMEM;
                }
            }
            for (int j = 0; j < num; j++)
                bsp_piece_free(pieces[j], w);
            if (status != BSP_OK)
                break;
        }
    }
    bsp_mem_free(near);
    bsp_grid_free(&grid);
    return status;
}

/* ---- hidden sides at a leaf ------------------------------------------------------ */

/* True when the fragment's face on side s still lies inside the other
 * fragments of the item that are at least as strong (the same thick-plane
 * test as bsp_mark_hidden, against the fragments that are in the region
 * now rather than the whole brushes). */
static int bsp_side_still_hidden(bsp_brush *const *frags, size_t num, size_t f, int s,
                                 const bsp_plane_pool *pool, int *status)
{
    const bsp_brush *b = frags[f];
    const bsp_side *side = &b->sides[s];
    int strength = bsp_contents_strength(b->contents);
    bsp_winding *pieces[BSP_MAX_PIECES];
    pieces[0] = side->winding; /* borrowed: never changed nor freed */
    int n = 1, removed = 0;
    /* Only fragments whose bounds touch the face's can cover it, as in
     * bsp_mark_hidden (the fragment's own bounds let through about twice
     * as many). */
    double wmin[3], wmax[3];
    bsp_winding_bounds(side->winding, wmin, wmax);
    for (size_t o = 0; o < num && n > 0; o++) {
        const bsp_brush *c = frags[o];
        if (o == f || bsp_contents_strength(c->contents) < strength ||
            !bsp_boxes_touch(wmin, wmax, c->mins, c->maxs))
            continue;
        int same = 0;
        for (int j = 0; j < c->num_sides && !same; j++)
            same = c->sides[j].plane == side->plane;
        if (same)
            continue; /* as in bsp_mark_hidden: c cannot hide a face on its own side's plane */
        if (bsp_pieces_minus(pieces, &n, c, side->plane, pool, side->winding, &removed) != BSP_OK) {
            *status = BSP_ERR_NOMEM;
            n = n < 0 ? 0 : n;
            break;
        }
    }
    for (int j = 0; j < n; j++)
        bsp_piece_free(pieces[j], side->winding);
    return n == 0;
}

/* The leaf test ("no open side left") trusts every BSP_SIDE_HIDDEN side
 * to be covered by other fragments in the region. bsp_mark_hidden decided
 * that on whole brushes, with the thick plane; the build's thick-plane
 * partition can since have sent a coverer to the other side of a splitter
 * it only touched, while a sliver of the covered brush, cut off within
 * BSP_ON_EPSILON of that splitter, stayed here. The region beyond the
 * sliver's hidden face is then bounded by no splitter at all, and the leaf
 * would give the whole of it the sliver's contents: on terrain, columns of
 * solid hundreds of units from any brush (tests/data/terrain_phantom.map).
 * So before the item becomes a leaf, every hidden side of a fragment as
 * strong as the leaf is checked against the fragments here; one that is no
 * longer covered is opened again, and the build splits on it. Returns the
 * number of sides opened, or -1 when out of memory. */
static int bsp_reopen_uncovered(bsp_brush **frags, size_t num, int leaf, const bsp_plane_pool *pool)
{
    int opened = 0, status = BSP_OK;
    for (size_t f = 0; f < num; f++) {
        bsp_brush *b = frags[f];
        if (b->contents != leaf)
            continue;
        for (int s = 0; s < b->num_sides; s++) {
            bsp_side *side = &b->sides[s];
            if (side->used != BSP_SIDE_HIDDEN)
                continue;
            if (bsp_side_still_hidden(frags, num, f, s, pool, &status))
                continue;
            if (status != BSP_OK)
                return -1;
            side->used = BSP_SIDE_OPEN;
            opened++;
        }
    }
    return opened;
}

/* ---- the build ------------------------------------------------------------------ */

static void bsp_free_frags(bsp_brush **frags, size_t num)
{
    for (size_t i = 0; i < num; i++)
        bsp_brush_free(frags[i]);
    bsp_mem_free(frags);
}

static void bsp_set_child(bsp_tree *t, int32_t parent, int side, int32_t value)
{
    if (parent < 0)
        t->root = value;
    else
        t->nodes[parent].child[side] = value;
}

static int bsp_push_work(bsp_builder *bl, bsp_brush **frags, size_t num, int32_t parent, int side,
                         int floor)
{
    if (bsp_mem_reserve((void **)&bl->stack, &bl->max_stack, bl->sp + 1, sizeof *bl->stack) != 0)
        return BSP_ERR_NOMEM;
    bsp_work *w = &bl->stack[bl->sp++];
    w->frags = frags;
    w->num = num;
    w->parent = parent;
    w->side = side;
    w->floor = floor;
    return BSP_OK;
}

/* Splits the item by the plane pair into two new items on the stack (the
 * front one on top). Consumes w's fragments. */
static int bsp_split_work(bsp_builder *bl, bsp_work *w, int32_t pair, int floor)
{
    bsp_tree *t = bl->tree;
    int32_t plane = 2 * pair;
    const bsp_dplane *p = &bl->pool->planes[plane];
    int type = bl->pool->types[plane];

    if (t->num_nodes >= (size_t)INT32_MAX)
        return BSP_ERR_NOMEM;
    if (bsp_mem_reserve((void **)&t->nodes, &t->max_nodes, t->num_nodes + 1, sizeof *t->nodes) != 0 ||
        bsp_mem_reserve((void **)&bl->parent, &bl->max_parent, t->num_nodes + 1, sizeof *bl->parent) != 0)
        return BSP_ERR_NOMEM;
    int32_t node = (int32_t)t->num_nodes++;
    t->nodes[node].plane = plane;
    t->nodes[node].child[0] = t->nodes[node].child[1] = BSP_CONTENTS_EMPTY;
    bl->parent[node] = w->parent < 0 ? -1 : (w->parent << 1 | w->side);
    bsp_set_child(t, w->parent, w->side, node);

    /* The front list is written over w's own array: a fragment adds at
     * most one entry to each list, so entry num[0] <= f is free once
     * fragment f is taken out. One allocation per node instead of two. */
    bsp_brush **list[2], *b = NULL;
    size_t num[2] = {0, 0};
    list[0] = w->frags;
    list[1] = bsp_mem_array(w->num, sizeof *list[1]);
    if (!list[1])
        return BSP_ERR_NOMEM;
    for (size_t f = 0; f < w->num; f++) {
        b = w->frags[f];
        w->frags[f] = NULL;
        int side = -1;
        for (int i = 0; i < b->num_sides; i++) {
            if (b->sides[i].plane >> 1 != pair)
                continue;
            b->sides[i].used = BSP_SIDE_USED;
            /* A fragment lies behind each of its own sides. */
            side = b->sides[i].plane == plane ? BSP_BACK : BSP_FRONT;
        }
        if (side < 0) {
            double lo, hi;
            side = bsp_frag_classify(b, p, type, &lo, &hi);
            if (side == BSP_CUT) {
                bsp_brush *piece[2];
                if (bsp_brush_split_take(b, plane, bl->pool, BSP_ON_EPSILON, &piece[0], &piece[1]) != BSP_OK)
                    goto nomem;
                if (piece[0]) {
                    list[0][num[0]++] = piece[0];
                    list[1][num[1]++] = piece[1];
                    bsp_brush_free(b);
                    t->num_splits++;
                    continue;
                }
                side = hi > -lo ? BSP_FRONT : BSP_BACK;
            }
            /* The thick plane puts a fragment that crosses the splitter by
             * less than BSP_ON_EPSILON wholly on one side. The part across
             * is real solid, and where no other fragment covers it the
             * other side would get an empty sliver inside the brushes: a
             * crack that a sweep starting in solid walks out through
             * (tests/data/neartilt.map, player hull: a wedge 7e-4 thick
             * between a face turned 1.1e-5 and a neighbour's face). So the
             * fragment stays whole on its side, and the far side gets the
             * part across, cut exactly (to BSP_FACE_EPSILON: crossing by
             * less is touching, as for faces); where that sliver cannot be
             * cut, the whole fragment. Either only makes solid what lies
             * within the fragment: a leaf is filled only by a fragment
             * bounded by the region's splitters, and hidden sides are
             * checked at the leaf (bsp_reopen_uncovered). */
            if (side == BSP_FRONT ? lo < -BSP_FACE_EPSILON : hi > BSP_FACE_EPSILON) {
                if (type >= 3)
                    bsp_brush_plane_range(b, p, &lo, &hi); /* lo, hi may be the box's */
                if (side == BSP_FRONT ? lo < -BSP_FACE_EPSILON : hi > BSP_FACE_EPSILON) {
                    bsp_brush *piece[2];
                    if (bsp_brush_split(b, plane, bl->pool, BSP_FACE_EPSILON, &piece[0], &piece[1]) != BSP_OK)
                        goto nomem;
                    bsp_brush *across = piece[!side];
                    bsp_brush_free(piece[side]);
                    if (!across && !(across = bsp_brush_copy(b)))
                        goto nomem;
                    list[!side][num[!side]++] = across;
                }
            }
        }
        list[side][num[side]++] = b;
    }
    w->frags = NULL;
    w->num = 0;
    /* Back first so that the front is built first. */
    if (bsp_push_work(bl, list[1], num[1], node, 1, floor) != BSP_OK) {
        bsp_free_frags(list[0], num[0]);
        bsp_free_frags(list[1], num[1]);
        return BSP_ERR_NOMEM;
    }
    if (bsp_push_work(bl, list[0], num[0], node, 0, floor) != BSP_OK) {
        bsp_free_frags(list[0], num[0]);
        return BSP_ERR_NOMEM;
    }
    return BSP_OK;

nomem:
    /* w's array now holds the front list, NULLs, then the fragments not yet
     * taken out, which the caller frees; b was being placed. */
    bsp_brush_free(b);
    bsp_free_frags(list[1], num[1]);
    return BSP_ERR_NOMEM;
}

/* Removes nodes whose two children are the same leaf (bottom-up: children
 * have larger indices than parents), then renumbers the survivors. */
static int bsp_tree_collapse(bsp_builder *bl)
{
    bsp_tree *t = bl->tree;
    size_t n = t->num_nodes;
    if (!n)
        return BSP_OK;
    int32_t *map = bsp_mem_array(n, sizeof *map);
    if (!map)
        return BSP_ERR_NOMEM;
    for (size_t i = n; i-- > 0;) {
        bsp_cnode *nd = &t->nodes[i];
        map[i] = 0;
        if (nd->child[0] < 0 && nd->child[0] == nd->child[1]) {
            map[i] = -1;
            int32_t up = bl->parent[i];
            bsp_set_child(t, up < 0 ? -1 : up >> 1, up & 1, nd->child[0]);
            t->num_collapsed++;
        }
    }
    size_t kept = 0;
    for (size_t i = 0; i < n; i++)
        if (map[i] == 0)
            map[i] = (int32_t)kept++;
    for (size_t i = 0; i < n; i++) {
        if (map[i] < 0)
            continue;
        bsp_cnode nd = t->nodes[i];
        for (int c = 0; c < 2; c++)
            if (nd.child[c] >= 0)
                nd.child[c] = map[nd.child[c]];
        t->nodes[map[i]] = nd;
    }
    if (t->root >= 0)
        t->root = map[t->root];
    t->num_nodes = kept;
    bsp_mem_free(map);

    /* Depth and leaves: parents come before children. */
    t->depth = 0;
    t->num_leaves = t->root < 0 ? 1 : 0;
    uint32_t *depth = bsp_mem_array(kept, sizeof *depth);
    if (!depth)
        return BSP_ERR_NOMEM;
    for (size_t i = 0; i < kept; i++)
        depth[i] = 0;
    if (t->root >= 0)
        depth[t->root] = 1;
    for (size_t i = 0; i < kept; i++) {
        if (depth[i] > t->depth)
            t->depth = depth[i];
        for (int c = 0; c < 2; c++) {
            int32_t v = t->nodes[i].child[c];
            if (v >= 0)
                depth[v] = depth[i] + 1;
            else
                t->num_leaves++;
        }
    }
    bsp_mem_free(depth);
    return BSP_OK;
}

void bsp_tree_free(bsp_tree *t)
{
    if (!t)
        return;
    bsp_mem_free(t->nodes);
    memset(t, 0, sizeof *t);
    t->root = BSP_CONTENTS_EMPTY;
}

static void bsp_builder_free(bsp_builder *bl)
{
    bsp_mem_free(bl->stack);
    bsp_mem_free(bl->mark);
    bsp_mem_free(bl->facing);
    bsp_mem_free(bl->cands);
    bsp_mem_free(bl->done);
    bsp_mem_free(bl->bounds);
    bsp_mem_free(bl->boxes);
    bsp_mem_free(bl->picks);
    bsp_mem_free(bl->parent);
    memset(bl, 0, sizeof *bl);
}

/* Room in the pair marks for every pair of the pool, new ones unmarked. */
static int bsp_builder_marks(bsp_builder *bl, size_t pairs)
{
    if (bsp_mem_reserve((void **)&bl->mark, &bl->max_mark, pairs, sizeof *bl->mark) != 0 ||
        bsp_mem_reserve((void **)&bl->facing, &bl->max_facing, pairs, sizeof *bl->facing) != 0)
        return BSP_ERR_NOMEM;
    if (pairs > bl->num_marks) {
        memset(bl->mark + bl->num_marks, 0, (pairs - bl->num_marks) * sizeof *bl->mark);
        bl->num_marks = pairs;
    }
    return BSP_OK;
}

/* bsp_tree_build with the scratch of bl, which one compile keeps for all
 * its hulls (bsp_trees_work): the arrays sized by the first, largest
 * trees are reused instead of freed and faulted in again for each. */
static int bsp_tree_build_with(bsp_builder *bl, bsp_brush **brushes, size_t num_brushes,
                               const bsp_plane_pool *pool, uint64_t seed, int samples, int splitter,
                               bsp_tree *out)
{
    memset(out, 0, sizeof *out);
    out->root = BSP_CONTENTS_EMPTY;
    bl->pool = pool;
    bl->rng = seed;
    bl->samples = samples;
    bl->splitter = splitter;
    bl->tree = out;
    bl->sp = 0;
    int status = BSP_ERR_NOMEM;
    bsp_brush **frags = bsp_mem_array(num_brushes, sizeof *frags);
    if (bsp_builder_marks(bl, pool->num_planes / 2) != BSP_OK || !frags) {
        bsp_mem_free(frags);
        for (size_t i = 0; i < num_brushes; i++)
            bsp_brush_free(brushes[i]);
        goto done;
    }
    for (size_t i = 0; i < num_brushes; i++) {
        frags[i] = brushes[i];
        for (int s = 0; s < frags[i]->num_sides; s++) {
            bsp_side *sd = &frags[i]->sides[s];
            sd->used = BSP_SIDE_OPEN;
            for (int j = 0; j < sd->num_visible; j++)
                bsp_winding_free(sd->visible[j]);
            bsp_mem_free(sd->visible);
            sd->visible = NULL;
            sd->num_visible = 0;
        }
    }
    if (bsp_mark_hidden(frags, num_brushes, pool, &out->num_pair_tests) != BSP_OK ||
        bsp_push_work(bl, frags, num_brushes, -1, 0, BSP_CONTENTS_EMPTY) != BSP_OK) {
        bsp_free_frags(frags, num_brushes);
        goto done;
    }
    bsp_frags_bounds(frags, num_brushes, bl->stack[0].box);

    while (bl->sp) {
        bsp_work w = bl->stack[--bl->sp];
        /* The strongest filling fragment fills the region; fragments no
         * stronger than it cannot change any point of it. */
        int floor = w.floor;
        for (size_t i = 0; i < w.num; i++)
            if (bsp_frag_filled(w.frags[i]) &&
                bsp_contents_strength(w.frags[i]->contents) > bsp_contents_strength(floor))
                floor = w.frags[i]->contents;
        size_t n = 0;
        for (size_t i = 0; i < w.num; i++) {
            if (bsp_contents_strength(w.frags[i]->contents) <= bsp_contents_strength(floor))
                bsp_brush_free(w.frags[i]);
            else
                w.frags[n++] = w.frags[i];
        }
        w.num = n;
        /* With no open side left, every contents level's boundary lies on
         * the region's planes or inside stronger brushes, so the region is
         * uniform: the strongest fragment's contents. */
        int leaf = floor, open = 0;
        for (size_t i = 0; i < n; i++) {
            open |= !bsp_frag_done(w.frags[i]);
            if (bsp_contents_strength(w.frags[i]->contents) > bsp_contents_strength(leaf))
                leaf = w.frags[i]->contents;
        }
        if (!open) {
            int opened = bsp_reopen_uncovered(w.frags, n, leaf, pool);
            if (opened < 0) {
                bsp_free_frags(w.frags, n);
                goto done;
            }
            open = opened > 0;
        }
        if (!open) {
            bsp_free_frags(w.frags, n);
            bsp_set_child(out, w.parent, w.side, leaf);
            continue;
        }
        int32_t pair;
        if (bsp_choose_splitter(bl, &w, &pair) != BSP_OK || bsp_split_work(bl, &w, pair, floor) != BSP_OK) {
            bsp_free_frags(w.frags, w.num);
            goto done;
        }
        /* The two new items are on top, the front one last. */
        const bsp_dplane *split = &pool->planes[2 * (size_t)pair];
        double part[2][6], corner[8][3];
        bsp_box_corners(w.box, corner);
        bsp_box_split(w.box, (const double(*)[3])corner, split, pool->types[2 * (size_t)pair], part);
        for (int side = 0; side < 2; side++)
            memcpy(bl->stack[bl->sp - 1 - side].box, part[side], sizeof part[side]);
    }
    status = bsp_tree_collapse(bl);

done:
    while (bl->sp) {
        bsp_work *w = &bl->stack[--bl->sp];
        bsp_free_frags(w->frags, w->num);
    }
    bl->tree = NULL;
    if (status != BSP_OK)
        bsp_tree_free(out);
    return status;
}

int bsp_tree_build(bsp_brush **brushes, size_t num_brushes, const bsp_plane_pool *pool,
                   uint64_t seed, int samples, int splitter, bsp_tree *out)
{
    bsp_builder bl;
    memset(&bl, 0, sizeof bl);
    int status = bsp_tree_build_with(&bl, brushes, num_brushes, pool, seed, samples, splitter, out);
    bsp_builder_free(&bl);
    return status;
}

int bsp_tree_contents(const bsp_tree *t, const bsp_dplane *planes, const double p[3])
{
    int32_t n = t->root;
    while (n >= 0) {
        const bsp_cnode *nd = &t->nodes[n];
        const bsp_dplane *pl = &planes[nd->plane];
        n = nd->child[bsp_dot3(p, pl->normal) - pl->dist >= 0 ? 0 : 1];
    }
    return n;
}

/* ---- options ------------------------------------------------------------------------ */

bsp_compile_options bsp_default_compile_options(void)
{
    bsp_compile_options o;
    memset(&o, 0, sizeof o);
    o.num_hulls = 3;
    const float m1[3] = {-16, -16, -24}, x1[3] = {16, 16, 32};
    const float m2[3] = {-32, -32, -24}, x2[3] = {32, 32, 64};
    memcpy(o.hull_mins[1], m1, sizeof m1);
    memcpy(o.hull_maxs[1], x1, sizeof x1);
    memcpy(o.hull_mins[2], m2, sizeof m2);
    memcpy(o.hull_maxs[2], x2, sizeof x2);
    o.seed = 0;
    o.splitter_samples = 0;
    o.splitter = BSP_SPLITTER_SAH;
    o.verbose = 0;
    o.contents_rule = BSP_CONTENTS_RULE_ERICW;
    o.store_entities = 1;
    o.store_faces = 1;
    o.store_brushes = 1;
    return o;
}

int bsp_compile_check_options(const bsp_compile_options *opt, bsp_error *err)
{
    if (opt->num_hulls < 1 || opt->num_hulls > BSP_MAX_HULLS)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "num_hulls %d out of range 1..%d", opt->num_hulls,
                        BSP_MAX_HULLS);
    if (opt->splitter_samples < 0)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "splitter_samples %d is negative", opt->splitter_samples);
    if (opt->splitter != BSP_SPLITTER_SAH && opt->splitter != BSP_SPLITTER_BALANCE)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "splitter %d is neither BSP_SPLITTER_SAH (%d) nor _BALANCE (%d)",
                        opt->splitter, BSP_SPLITTER_SAH, BSP_SPLITTER_BALANCE);
    if (opt->contents_rule != BSP_CONTENTS_RULE_ERICW && opt->contents_rule != BSP_CONTENTS_RULE_ID)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "contents_rule %d is neither BSP_CONTENTS_RULE_ERICW (%d) nor _ID (%d)",
                        opt->contents_rule, BSP_CONTENTS_RULE_ERICW, BSP_CONTENTS_RULE_ID);
    if (opt->axial_bevels_only != 0 && opt->axial_bevels_only != 1)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "axial_bevels_only %d is not 0 or 1", opt->axial_bevels_only);
    for (int h = 0; h < opt->num_hulls; h++) {
        for (int k = 0; k < 3; k++) {
            float lo = opt->hull_mins[h][k], hi = opt->hull_maxs[h][k];
            if (!isfinite(lo) || !isfinite(hi))
                return bsp_fail(err, BSP_ERR_NONFINITE, 0, "hull %d: box coordinate %d is not finite", h, k);
            if (fabsf(lo) > BSP_MAX_HULL_EXTENT || fabsf(hi) > BSP_MAX_HULL_EXTENT)
                return bsp_fail(err, BSP_ERR_RANGE, 0, "hull %d: box coordinate %d beyond +-%g", h, k,
                                (double)BSP_MAX_HULL_EXTENT);
            if (lo > hi)
                return bsp_fail(err, BSP_ERR_RANGE, 0, "hull %d: mins[%d] = %g > maxs[%d] = %g", h, k,
                                (double)lo, k, (double)hi);
        }
    }
    return BSP_OK;
}

/* ---- the whole map ------------------------------------------------------------------- */

void bsp_compiled_free(bsp_compiled *c)
{
    if (!c)
        return;
    if (c->trees)
        for (int i = 0; i < c->num_submodels * c->num_hulls; i++)
            bsp_tree_free(&c->trees[i]);
    bsp_mem_free(c->trees);
    bsp_mem_free(c->submodels);
    bsp_mem_free(c->dropped_lines);
    bsp_mem_free(c->clipped_lines);
    bsp_mem_free(c->brushes);
    bsp_mem_free(c->brush_sides);
    bsp_plane_pool_free(&c->pool);
    memset(c, 0, sizeof *c);
}

static int bsp_is_point_hull(const float mins[3], const float maxs[3])
{
    for (int k = 0; k < 3; k++)
        if (mins[k] != 0 || maxs[k] != 0)
            return 0;
    return 1;
}

/* The class of a brush or side in the mixed-contents warning: never hint
 * (hint sides neither decide nor disagree, bsp_sides_contents), and
 * bsp_texture_contents gives no class but these. */
static const char *bsp_class_name(int cls)
{
    switch (cls) {
    case BSP_CONTENTS_WATER: return "water";
    case BSP_CONTENTS_SLIME: return "slime";
    case BSP_CONTENTS_LAVA: return "lava";
    case BSP_CONTENTS_SKY: return "sky";
    case BSP_BRUSH_CLIP: return "clip";
    case BSP_BRUSH_ORIGIN: return "origin";
    default: return "solid";
    }
}

/* bsp_brush_from_map with every point moved by -origin (a brush entity's
 * brushes relative to its origin brush; origin 0: the points as they are). */
static int bsp_brush_from_map_at(const bsp_map_side *sides, int num_sides, int line, const float origin[3],
                                 bsp_plane_pool *pool, bsp_brush **out, int *defect)
{
    if (origin[0] == 0 && origin[1] == 0 && origin[2] == 0)
        return bsp_brush_from_map(sides, num_sides, line, pool, out, defect);
    bsp_map_side *moved = bsp_mem_array(num_sides > 0 ? (size_t)num_sides : 1, sizeof *moved);
    if (!moved)
        return BSP_ERR_NOMEM;
    for (int i = 0; i < num_sides; i++) {
        moved[i] = sides[i];
        for (int j = 0; j < 3; j++)
            for (int k = 0; k < 3; k++)
                moved[i].points[j][k] -= origin[k];
    }
    int status = bsp_brush_from_map(moved, num_sides, line, pool, out, defect);
    bsp_mem_free(moved);
    return status;
}

/* The origin of each brush entity that has a brush textured "origin": the
 * centre of the first such brush's bounds, as ericw-tools' qbsp gives a
 * rotating entity its origin (brush.cc, the rotate_offset of an origin
 * brush); the entity's brushes are then compiled relative to it. An
 * origin brush in the world gives nothing (qbsp ignores it there too). */
static int bsp_submodel_origins(const bsp_map *map, const int *sub_of, int nsub, int rule, bsp_compiled *out)
{
    uint8_t *set = bsp_mem_calloc((size_t)nsub, 1);
    if (!set)
        return BSP_ERR_NOMEM;
    for (int i = 0; i < map->num_brushes; i++) {
        const bsp_map_brush *mb = &map->brushes[i];
        int sub = sub_of[i];
        if (sub < 1 || sub >= nsub || set[sub])
            continue;
        const bsp_map_side *sides = map->sides + mb->first_side;
        if (bsp_sides_contents(sides, mb->num_sides, rule, NULL) != BSP_BRUSH_ORIGIN)
            continue;
        bsp_brush *b;
        int defect;
        if (bsp_brush_from_map(sides, mb->num_sides, mb->line, &out->pool, &b, &defect) != BSP_OK) {
            bsp_mem_free(set);
            return BSP_ERR_NOMEM;
        }
        if (!b)
            continue; /* a degenerate origin brush gives no origin; it is counted as dropped later */
        for (int k = 0; k < 3; k++)
            out->submodels[sub].origin[k] = (float)(0.5 * (b->mins[k] + b->maxs[k]));
        set[sub] = 1;
        bsp_brush_free(b);
    }
    bsp_mem_free(set);
    return BSP_OK;
}

/* Counts a brush left out (once, however many hulls leave it out) and
 * warns when verbose. dropped_lines stays in file order: lines grow with
 * the brushes. */
static void bsp_note_dropped(bsp_compiled *out, int line, const bsp_compile_options *opt, const char *why)
{
    int i = out->dropped_brushes;
    while (i > 0 && out->dropped_lines[i - 1] > line)
        i--;
    if (i > 0 && out->dropped_lines[i - 1] == line)
        return;
    memmove(out->dropped_lines + i + 1, out->dropped_lines + i,
            (size_t)(out->dropped_brushes - i) * sizeof *out->dropped_lines);
    out->dropped_lines[i] = line;
    out->dropped_brushes++;
    if (opt->verbose)
        bsp_log(BSP_LOG_WARNING, "line %d: brush dropped: %s", line, why);
}

/* A brush whose expansion for some box hull reaches past the coordinate
 * limit: bsp_brush_expand clips the sum there. Counted and named, as it
 * changes what lies beyond the limit. */
static void bsp_note_clipped(bsp_compiled *out, const bsp_brush *b, const bsp_compile_options *opt)
{
    for (int h = 0; h < opt->num_hulls; h++) {
        if (bsp_is_point_hull(opt->hull_mins[h], opt->hull_maxs[h]) ||
            bsp_hull_contents(b->contents, 1) == BSP_CONTENTS_EMPTY)
            continue;
        for (int k = 0; k < 3; k++) {
            if (b->maxs[k] - opt->hull_mins[h][k] > BSP_WORLD_LIMIT ||
                b->mins[k] - opt->hull_maxs[h][k] < -BSP_WORLD_LIMIT) {
                out->clipped_lines[out->clipped_brushes++] = b->line;
                if (opt->verbose)
                    bsp_log(BSP_LOG_WARNING,
                            "line %d: brush expanded for hull %d reaches past +-%g, clipped there",
                            b->line, h, BSP_WORLD_LIMIT);
                return;
            }
        }
    }
}

/* What the phases of bsp_compile_trees share: the map and options, the
 * result being filled, and the scratch arrays indexed by map brush (the
 * brush as read, its submodel) plus one list reused by every hull. */
typedef struct bsp_trees_work {
    const bsp_map *map;
    const bsp_compile_options *opt;
    bsp_compiled *out;
    int nsub;
    bsp_brush **brushes; /* per map brush, NULL when dropped or without collision */
    int *sub_of;         /* per map brush, its submodel or -1 */
    bsp_brush **list;    /* one hull's expanded brushes */
    bsp_builder builder; /* the tree build's scratch, kept from hull to hull */
} bsp_trees_work;

/* Allocates the result and the scratch arrays and finds each brush's
 * submodel and each submodel's origin. The allocation order is kept as
 * it is, since the tests fail allocations by count. */
static int bsp_trees_setup(bsp_trees_work *w)
{
    const bsp_map *map = w->map;
    const bsp_compile_options *opt = w->opt;
    bsp_compiled *out = w->out;
    memset(out, 0, sizeof *out);
    bsp_plane_pool_init(&out->pool);
    w->nsub = map->num_submodels > 0 ? map->num_submodels : 1;
    w->brushes = bsp_mem_calloc(map->num_brushes > 0 ? (size_t)map->num_brushes : 1, sizeof *w->brushes);
    w->sub_of = bsp_mem_calloc(map->num_brushes > 0 ? (size_t)map->num_brushes : 1, sizeof *w->sub_of);
    w->list = bsp_mem_array(map->num_brushes > 0 ? (size_t)map->num_brushes : 1, sizeof *w->list);
    out->num_submodels = w->nsub;
    out->num_hulls = opt->num_hulls;
    out->trees = bsp_mem_calloc((size_t)w->nsub * (size_t)opt->num_hulls, sizeof *out->trees);
    out->submodels = bsp_mem_calloc((size_t)w->nsub, sizeof *out->submodels);
    out->dropped_lines = bsp_mem_array(map->num_brushes > 0 ? (size_t)map->num_brushes : 1, sizeof(int));
    out->clipped_lines = bsp_mem_array(map->num_brushes > 0 ? (size_t)map->num_brushes : 1, sizeof(int));
    if (!w->brushes || !w->sub_of || !w->list || !out->trees || !out->submodels || !out->dropped_lines ||
        !out->clipped_lines)
        return BSP_ERR_NOMEM;
    for (int i = 0; i < w->nsub * opt->num_hulls; i++)
        out->trees[i].root = BSP_CONTENTS_EMPTY;
    memcpy(out->hull_mins, opt->hull_mins, sizeof out->hull_mins);
    memcpy(out->hull_maxs, opt->hull_maxs, sizeof out->hull_maxs);

    for (int i = 0; i < map->num_brushes; i++) {
        const bsp_map_brush *mb = &map->brushes[i];
        w->sub_of[i] = (mb->entity >= 0 && mb->entity < map->num_entities) ? map->entities[mb->entity].submodel : -1;
    }
    if (bsp_submodel_origins(map, w->sub_of, w->nsub, opt->contents_rule, out) != BSP_OK)
        return BSP_ERR_NOMEM;
    return BSP_OK;
}

/* Reads and classifies every brush of a submodel, in file order, so that
 * plane indices are reproducible. Degenerate brushes are counted as
 * dropped and brushes without collision are let go here, so the later
 * phases see only brushes some hull holds. A map whose world keeps none
 * has nothing to compile. */
static int bsp_trees_gather(bsp_trees_work *w, bsp_error *err)
{
    const bsp_map *map = w->map;
    const bsp_compile_options *opt = w->opt;
    bsp_compiled *out = w->out;
    bsp_brush **brushes = w->brushes;
    int world = 0;
    for (int i = 0; i < map->num_brushes; i++) {
        const bsp_map_brush *mb = &map->brushes[i];
        int sub = w->sub_of[i];
        if (sub < 0 || sub >= w->nsub)
            continue;
        const bsp_map_side *sides = map->sides + mb->first_side;
        int mixed, cls = bsp_sides_contents(sides, mb->num_sides, opt->contents_rule, &mixed);
        int defect;
        if (bsp_brush_from_map_at(sides, mb->num_sides, mb->line, out->submodels[sub].origin, &out->pool,
                                  &brushes[i], &defect) != BSP_OK)
            return BSP_ERR_NOMEM;
        if (!brushes[i]) {
            bsp_note_dropped(out, mb->line, opt, bsp_brush_defect_name(defect));
            continue;
        }
        brushes[i]->contents = cls;
        if (mixed >= 0) {
            out->submodels[sub].mixed_brushes++;
            if (opt->verbose)
                bsp_log(BSP_LOG_WARNING,
                        "line %d: brush sides disagree on contents: %s decides, the side on line %d is %s (%s rule)",
                        mb->line, bsp_class_name(cls), sides[mixed].line,
                        bsp_class_name(bsp_texture_contents(sides[mixed].texture)),
                        opt->contents_rule == BSP_CONTENTS_RULE_ID ? "id: last side" : "ericw: first non-hint side");
        }
        if (bsp_hull_contents(cls, 0) == BSP_CONTENTS_EMPTY && bsp_hull_contents(cls, 1) == BSP_CONTENTS_EMPTY) {
            bsp_brush_free(brushes[i]); /* hint, hintskip, origin: no collision */
            brushes[i] = NULL;
            continue;
        }
        out->num_brushes++;
        world += sub == 0;
        bsp_note_clipped(out, brushes[i], opt);
    }
    if (!world)
        return bsp_fail(err, BSP_ERR_EMPTY, 0, "no usable world brushes (%d dropped)", out->dropped_brushes);
    return BSP_OK;
}

/* Submodel bounds from the brushes the point hull holds. */
static void bsp_trees_bounds(bsp_trees_work *w)
{
    bsp_compiled *out = w->out;
    for (int s = 0; s < w->nsub; s++) {
        double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
        for (int i = 0; i < w->map->num_brushes; i++) {
            const bsp_brush *b = w->brushes[i];
            if (!b || w->sub_of[i] != s || bsp_hull_contents(b->contents, 0) == BSP_CONTENTS_EMPTY)
                continue;
            for (int k = 0; k < 3; k++) {
                lo[k] = fmin(lo[k], b->mins[k]);
                hi[k] = fmax(hi[k], b->maxs[k]);
            }
        }
        for (int k = 0; k < 3; k++) {
            int any = lo[k] <= hi[k];
            out->submodels[s].mins[k] = any ? (float)lo[k] : 0.0f;
            out->submodels[s].maxs[k] = any ? (float)hi[k] : 0.0f;
            /* float rounding must not shrink the bounds */
            if (any && out->submodels[s].mins[k] > lo[k])
                out->submodels[s].mins[k] = nextafterf(out->submodels[s].mins[k], -INFINITY);
            if (any && out->submodels[s].maxs[k] < hi[k])
                out->submodels[s].maxs[k] = nextafterf(out->submodels[s].maxs[k], INFINITY);
        }
    }
}

/* Expands submodel s's brushes for hull h (a copy for the point hull)
 * into the shared list and builds that hull's tree from them. The list
 * is handed to bsp_tree_build, so only a failure while filling it frees
 * what it holds. */
static int bsp_trees_hull(bsp_trees_work *w, int s, int h, bsp_error *err)
{
    const bsp_compile_options *opt = w->opt;
    bsp_compiled *out = w->out;
    int box = !bsp_is_point_hull(opt->hull_mins[h], opt->hull_maxs[h]);
    double mins[3], maxs[3];
    for (int k = 0; k < 3; k++) {
        mins[k] = opt->hull_mins[h][k];
        maxs[k] = opt->hull_maxs[h][k];
    }
    size_t n = 0;
    for (int i = 0; i < w->map->num_brushes; i++) {
        const bsp_brush *b = w->brushes[i];
        if (!b || w->sub_of[i] != s)
            continue;
        int contents = bsp_hull_contents(b->contents, box);
        if (contents == BSP_CONTENTS_EMPTY)
            continue;
        bsp_brush *c = NULL;
        int expanded = BSP_OK;
        if (box)
            expanded = bsp_brush_expand_ex(b, mins, maxs, !opt->axial_bevels_only, &out->pool, &c);
        else
            c = bsp_brush_copy(b);
        if (!c && expanded == BSP_OK && box) {
            /* Not expected (the sum holds the brush and is clipped
             * at the limit), but not worth failing the compile. */
            bsp_note_dropped(out, b->line, opt, "its expanded brush has no volume");
            continue;
        }
        if (!c) {
            for (size_t j = 0; j < n; j++)
                bsp_brush_free(w->list[j]);
            return BSP_ERR_NOMEM;
        }
        c->contents = contents;
        w->list[n++] = c;
    }
    uint64_t seed = (uint64_t)opt->seed * 0x100000001B3ull + (uint64_t)(s * opt->num_hulls + h);
    const bsp_tree *t = &out->trees[s * opt->num_hulls + h];
    if (bsp_tree_build_with(&w->builder, w->list, n, &out->pool, seed, opt->splitter_samples, opt->splitter,
                            &out->trees[s * opt->num_hulls + h]) != BSP_OK)
        return BSP_ERR_NOMEM;
    /* A model holds no hull deeper than the run-time walks' explicit
     * stacks (bsp_model_build would refuse it too); failing here
     * names the cause and skips the remaining hulls. A convex brush
     * of more than BSP_MAX_DEPTH sides is enough: its inside leaf
     * lies below every one of them. Flattening keeps the depth. */
    if (t->depth > BSP_MAX_DEPTH)
        return bsp_fail(err, BSP_ERR_DEPTH, 0,
                        "submodel %d hull %d: compiled tree is %u nodes deep, more than "
                        "BSP_MAX_DEPTH (%d)",
                        s, h, t->depth, BSP_MAX_DEPTH);
    return BSP_OK;
}

/* The collision brushes of every submodel (those a box hull holds, with
 * its contents) and their planes for sweeps of any box, sorted by
 * submodel and in file order within one, as Quake 3 keeps its brushes
 * with their bevels (q3map's AddBrushBevels) for CM_BoxTrace. */
static int bsp_trees_collision(bsp_trees_work *w)
{
    bsp_compiled *out = w->out;
    size_t n = 0, cap_sides = 0;
    for (int i = 0; i < w->map->num_brushes; i++)
        n += w->brushes[i] && bsp_hull_contents(w->brushes[i]->contents, 1) != BSP_CONTENTS_EMPTY;
    out->brushes = bsp_mem_array(n, sizeof *out->brushes);
    if (!out->brushes)
        return BSP_ERR_NOMEM;
    for (int s = 0; s < w->nsub; s++) {
        for (int i = 0; i < w->map->num_brushes; i++) {
            const bsp_brush *b = w->brushes[i];
            if (!b || w->sub_of[i] != s || bsp_hull_contents(b->contents, 1) == BSP_CONTENTS_EMPTY)
                continue;
            bsp_dplane *planes;
            int np;
            if (bsp_brush_collision_planes(b, &out->pool, &planes, &np) != BSP_OK)
                return BSP_ERR_NOMEM;
            if (out->num_brush_sides + (size_t)np > cap_sides) {
                size_t cap = 2 * cap_sides + (size_t)np + 64;
                bsp_plane *grown = bsp_mem_array(cap, sizeof *grown);
                if (!grown) {
                    bsp_mem_free(planes);
                    return BSP_ERR_NOMEM;
                }
                if (out->num_brush_sides)
                    memcpy(grown, out->brush_sides, out->num_brush_sides * sizeof *grown);
                bsp_mem_free(out->brush_sides);
                out->brush_sides = grown;
                cap_sides = cap;
            }
            bsp_model_brush *mb = &out->brushes[out->num_collision_brushes++];
            mb->submodel = s;
            mb->contents = bsp_hull_contents(b->contents, 1);
            mb->first_side = (uint32_t)out->num_brush_sides;
            mb->num_sides = (uint32_t)np;
            for (int k = 0; k < np; k++) {
                bsp_plane *p = &out->brush_sides[out->num_brush_sides++];
                for (int c = 0; c < 3; c++)
                    p->normal[c] = (float)planes[k].normal[c] + 0.0f;
                p->dist = (float)planes[k].dist;
            }
            bsp_mem_free(planes);
        }
    }
    return BSP_OK;
}

/* Frees the scratch arrays whatever happened; on failure also the partial
 * result, after naming an out-of-memory failure (the other failures named
 * themselves where they were found). */
static int bsp_trees_finish(bsp_trees_work *w, int status, bsp_error *err)
{
    if (w->brushes)
        for (int i = 0; i < w->map->num_brushes; i++)
            bsp_brush_free(w->brushes[i]);
    bsp_mem_free(w->brushes);
    bsp_mem_free(w->sub_of);
    bsp_mem_free(w->list);
    bsp_builder_free(&w->builder);
    if (status != BSP_OK) {
        if (status == BSP_ERR_NOMEM)
            bsp_fail(err, BSP_ERR_NOMEM, 0, "out of memory compiling the map");
        bsp_compiled_free(w->out);
    }
    return status;
}

int bsp_compile_trees(const bsp_map *map, const bsp_compile_options *opt, bsp_compiled *out,
                      bsp_error *err)
{
    bsp_trees_work w = {.map = map, .opt = opt, .out = out};
    int status = bsp_trees_setup(&w);
    if (status == BSP_OK)
        status = bsp_trees_gather(&w, err);
    if (status == BSP_OK) {
        bsp_trees_bounds(&w);
        for (int s = 0; s < w.nsub && status == BSP_OK; s++)
            for (int h = 0; h < opt->num_hulls && status == BSP_OK; h++)
                status = bsp_trees_hull(&w, s, h, err);
        if (status == BSP_OK && opt->store_brushes)
            status = bsp_trees_collision(&w);
    }
    return bsp_trees_finish(&w, status, err);
}

bsp_model *bsp_compiled_model(const bsp_compiled *c, bsp_error *err)
{
    size_t slots = (size_t)c->num_submodels * (size_t)c->num_hulls;
    bsp_build_hull *hulls = bsp_mem_calloc(slots, sizeof *hulls);
    if (!hulls) {
        bsp_fail(err, BSP_ERR_NOMEM, 0, "out of memory building the model");
        return NULL;
    }
    for (size_t i = 0; i < slots; i++) {
        const bsp_tree *t = &c->trees[i];
        hulls[i].nodes = t->nodes;
        hulls[i].num_nodes = t->num_nodes;
        hulls[i].root = t->root;
        int h = (int)(i % (size_t)c->num_hulls);
        memcpy(hulls[i].mins, c->hull_mins[h], sizeof hulls[i].mins);
        memcpy(hulls[i].maxs, c->hull_maxs[h], sizeof hulls[i].maxs);
    }
    bsp_build_input in;
    memset(&in, 0, sizeof in);
    in.planes = c->pool.planes;
    in.num_planes = c->pool.num_planes;
    in.num_submodels = c->num_submodels;
    in.num_hulls = c->num_hulls;
    in.hulls = hulls;
    in.submodels = c->submodels;
    in.dropped_brushes = c->dropped_brushes;
    in.brushes = c->brushes;
    in.num_brushes = c->num_collision_brushes;
    in.brush_sides = c->brush_sides;
    in.num_brush_sides = c->num_brush_sides;
    bsp_model *m = bsp_model_build(&in, err);
    bsp_mem_free(hulls);
    return m;
}

bsp_model *bsp_compile_map(const char *text, size_t len, const bsp_compile_options *opt, bsp_error *err)
{
    bsp_error_clear(err);
    bsp_compile_options defaults = bsp_default_compile_options();
    if (!opt)
        opt = &defaults;
    if (!text) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "bsp_compile_map: text is NULL");
        return NULL;
    }
    if (bsp_compile_check_options(opt, err) != BSP_OK)
        return NULL;
    bsp_map map;
    if (bsp_map_parse(text, len, &map, err) != BSP_OK)
        return NULL;
    bsp_compiled c;
    bsp_model *m = NULL;
    if (bsp_compile_trees(&map, opt, &c, err) == BSP_OK) {
        m = bsp_compiled_model(&c, err);
        bsp_compiled_free(&c);
    }
    if (m && (opt->store_entities || opt->store_faces)) {
        bsp_model *full = bsp_compile_extras(m, &map, opt, err);
        bsp_model_free(m);
        m = full;
    }
    bsp_map_free(&map);
    return m;
}
