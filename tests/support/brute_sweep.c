/* Brute-force sweeps against convex brushes and small exact models built
 * from them (see brute_sweep.h). Deliberately simple: everything in double,
 * no tree, no shared code with the library. */
#include "brute_sweep.h"

#include "brute.h"
#include "mathlib.h"
#include "model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define BSP_SWEEP_EPS 1e-7

void bsp_sweep_set_init(bsp_sweep_set *s)
{
    memset(s, 0, sizeof *s);
}

void bsp_sweep_set_free(bsp_sweep_set *s)
{
    free(s->planes);
    free(s->brushes);
    memset(s, 0, sizeof *s);
}

static int bsp_sweep_grow(void **p, int *cap, int need, size_t elem)
{
    if (need <= *cap)
        return 0;
    int c = *cap ? *cap : 16;
    while (c < need)
        c *= 2;
    void *q = realloc(*p, (size_t)c * elem);
    if (!q)
        return -1;
    *p = q;
    *cap = c;
    return 0;
}

/* Vertices of the polytope of n planes: triple intersections inside all. */
static int bsp_sweep_vertices(const bsp_sweep_plane *pl, int n, double (*out)[3], int max)
{
    int count = 0;
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++)
            for (int k = j + 1; k < n; k++) {
                double c[3], jk[3], ki[3], ij[3];
                bsp_cross3(pl[j].normal, pl[k].normal, jk);
                double det = bsp_dot3(pl[i].normal, jk);
                if (fabs(det) < 1e-12)
                    continue;
                bsp_cross3(pl[k].normal, pl[i].normal, ki);
                bsp_cross3(pl[i].normal, pl[j].normal, ij);
                for (int a = 0; a < 3; a++)
                    c[a] = (pl[i].dist * jk[a] + pl[j].dist * ki[a] + pl[k].dist * ij[a]) / det;
                int inside = 1;
                for (int q = 0; q < n && inside; q++)
                    if (bsp_dot3(pl[q].normal, c) - pl[q].dist > 1e-6 * (1 + fabs(pl[q].dist)))
                        inside = 0;
                if (!inside)
                    continue;
                int dup = 0;
                for (int v = 0; v < count && !dup; v++)
                    if (fabs(out[v][0] - c[0]) < 1e-6 && fabs(out[v][1] - c[1]) < 1e-6 &&
                        fabs(out[v][2] - c[2]) < 1e-6)
                        dup = 1;
                if (dup || count == max)
                    continue;
                memcpy(out[count++], c, sizeof c);
            }
    return count;
}

#define BSP_SWEEP_MAX_VERTS 256

/* Appends a brush of n unit planes with the given vertex bounds. */
static int bsp_sweep_append(bsp_sweep_set *s, const bsp_sweep_plane *planes, int n, int contents,
                            const double mins[3], const double maxs[3])
{
    if (bsp_sweep_grow((void **)&s->planes, &s->cap_planes, s->num_planes + n,
                       sizeof *s->planes) ||
        bsp_sweep_grow((void **)&s->brushes, &s->cap_brushes, s->num_brushes + 1,
                       sizeof *s->brushes))
        return -1;
    bsp_sweep_brush *b = &s->brushes[s->num_brushes++];
    b->first_plane = s->num_planes;
    b->num_planes = n;
    b->contents = contents;
    memcpy(b->mins, mins, sizeof b->mins);
    memcpy(b->maxs, maxs, sizeof b->maxs);
    memcpy(s->planes + s->num_planes, planes, (size_t)n * sizeof *planes);
    s->num_planes += n;
    return 0;
}

int bsp_sweep_set_add(bsp_sweep_set *s, const bsp_sweep_plane *planes, int n, int contents)
{
    bsp_sweep_plane *tmp = malloc((size_t)(n > 0 ? n : 1) * sizeof *tmp);
    double (*v)[3] = malloc(BSP_SWEEP_MAX_VERTS * sizeof *v);
    int rc = -1;
    if (tmp && v) {
        for (int i = 0; i < n; i++) {
            double len = sqrt(bsp_dot3(planes[i].normal, planes[i].normal));
            for (int a = 0; a < 3; a++)
                tmp[i].normal[a] = planes[i].normal[a] / len;
            tmp[i].dist = planes[i].dist / len;
        }
        int nv = bsp_sweep_vertices(tmp, n, v, BSP_SWEEP_MAX_VERTS);
        if (nv >= 4) {
            double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
            for (int i = 0; i < nv; i++)
                for (int a = 0; a < 3; a++) {
                    lo[a] = fmin(lo[a], v[i][a]);
                    hi[a] = fmax(hi[a], v[i][a]);
                }
            rc = bsp_sweep_append(s, tmp, n, contents, lo, hi);
        }
    }
    free(v);
    free(tmp);
    return rc;
}

int bsp_sweep_set_add_box(bsp_sweep_set *s, const double mins[3], const double maxs[3],
                          int contents)
{
    bsp_sweep_plane p[6];
    memset(p, 0, sizeof p);
    for (int a = 0; a < 3; a++) {
        p[2 * a].normal[a] = 1;
        p[2 * a].dist = maxs[a];
        p[2 * a + 1].normal[a] = -1;
        p[2 * a + 1].dist = -mins[a];
    }
    return bsp_sweep_set_add(s, p, 6, contents);
}

int bsp_sweep_set_add_aabb(bsp_sweep_set *s, double x0, double y0, double z0, double x1,
                           double y1, double z1, int contents)
{
    const double mins[3] = {x0, y0, z0}, maxs[3] = {x1, y1, z1};
    return bsp_sweep_set_add_box(s, mins, maxs, contents);
}

int bsp_sweep_set_add_rows(bsp_sweep_set *s, const double (*rows)[4], int n, int contents)
{
    bsp_sweep_plane p[BSP_SWEEP_MAX_ROWS];
    if (n < 0 || n > BSP_SWEEP_MAX_ROWS)
        return -1;
    for (int i = 0; i < n; i++) {
        for (int a = 0; a < 3; a++)
            p[i].normal[a] = rows[i][a];
        p[i].dist = rows[i][3];
    }
    return bsp_sweep_set_add(s, p, n, contents);
}

int bsp_sweep_brush_vertices(const bsp_sweep_set *s, int b, double (*out)[3], int max)
{
    const bsp_sweep_brush *br = &s->brushes[b];
    return bsp_sweep_vertices(s->planes + br->first_plane, br->num_planes, out, max);
}

/* ---- exact expansion ---------------------------------------------------- */

static double bsp_sweep_box_support(const double n[3], const float mins[3], const float maxs[3])
{
    /* support of [-maxs, -mins] in direction n */
    double h = 0;
    for (int a = 0; a < 3; a++)
        h += n[a] >= 0 ? n[a] * -(double)mins[a] : n[a] * -(double)maxs[a];
    return h;
}

#define BSP_SWEEP_MAX_CAND 4096

/* Adds the Minkowski sum of one convex brush (outward planes, vertices,
 * edges as vertex pairs) and the box term [-maxs, -mins] to out: candidate
 * normals are the brush's face normals, the six axes and normalize(e x axis)
 * of every edge e and axis (both signs); each gets the offset max over the
 * brush's vertices of n.v plus the box term's support in n. A candidate is
 * kept when at least three non-collinear vertices of the sum lie on its
 * plane, i.e. when it is a face of the sum. */
static int bsp_sweep_add_expanded(bsp_sweep_set *out, const bsp_sweep_plane *pl, int np,
                                  const double (*v)[3], int nv, const int (*edges)[2], int ne,
                                  const float mins[3], const float maxs[3], int contents)
{
    bsp_sweep_plane *cand = malloc(BSP_SWEEP_MAX_CAND * sizeof *cand);
    bsp_sweep_plane *keep = malloc(BSP_SWEEP_MAX_CAND * sizeof *keep);
    double (*sum)[3] = malloc((size_t)(nv > 0 ? nv : 1) * 8 * sizeof *sum);
    int rc = 0;
    if (!cand || !keep || !sum) {
        rc = -1;
        goto done;
    }
    int nc = 0;
    for (int i = 0; i < np && nc < BSP_SWEEP_MAX_CAND; i++)
        memcpy(cand[nc++].normal, pl[i].normal, sizeof pl[i].normal);
    for (int a = 0; a < 3; a++)
        for (int sgn = -1; sgn <= 1; sgn += 2) {
            memset(cand[nc].normal, 0, sizeof cand[nc].normal);
            cand[nc++].normal[a] = sgn;
        }
    for (int k = 0; k < ne; k++) {
        const double *p0 = v[edges[k][0]], *p1 = v[edges[k][1]];
        double e[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
        for (int a = 0; a < 3; a++) {
            double ax[3] = {0, 0, 0}, c[3];
            ax[a] = 1;
            bsp_cross3(e, ax, c);
            double len = sqrt(bsp_dot3(c, c));
            if (len < 1e-9 * sqrt(bsp_dot3(e, e)) || nc + 2 > BSP_SWEEP_MAX_CAND)
                continue;
            for (int q = 0; q < 3; q++) {
                cand[nc].normal[q] = c[q] / len;
                cand[nc + 1].normal[q] = -c[q] / len;
            }
            nc += 2;
        }
    }
    int ns = 0;
    for (int i = 0; i < nv; i++)
        for (int c = 0; c < 8; c++) {
            sum[ns][0] = v[i][0] - ((c & 1) ? maxs[0] : mins[0]);
            sum[ns][1] = v[i][1] - ((c & 2) ? maxs[1] : mins[1]);
            sum[ns][2] = v[i][2] - ((c & 4) ? maxs[2] : mins[2]);
            ns++;
        }
    int nk = 0;
    for (int i = 0; i < nc; i++) {
        double *n = cand[i].normal;
        int dup = 0;
        for (int k = 0; k < nk && !dup; k++)
            if (bsp_dot3(keep[k].normal, n) > 1 - 1e-12)
                dup = 1;
        if (dup)
            continue;
        double hb = -INFINITY;
        for (int q = 0; q < nv; q++)
            hb = fmax(hb, bsp_dot3(n, v[q]));
        double h = hb + bsp_sweep_box_support(n, mins, maxs);
        int on[2], non = 0, face = 0;
        for (int q = 0; q < ns && !face; q++) {
            if (fabs(bsp_dot3(n, sum[q]) - h) > 1e-6 * (1 + fabs(h)))
                continue;
            if (non < 2) {
                int same = 0;
                for (int r = 0; r < non; r++)
                    if (fabs(sum[on[r]][0] - sum[q][0]) + fabs(sum[on[r]][1] - sum[q][1]) +
                            fabs(sum[on[r]][2] - sum[q][2]) < 1e-9)
                        same = 1;
                if (!same)
                    on[non++] = q;
            } else {
                double a[3], b2[3], c[3];
                for (int k = 0; k < 3; k++) {
                    a[k] = sum[on[1]][k] - sum[on[0]][k];
                    b2[k] = sum[q][k] - sum[on[0]][k];
                }
                bsp_cross3(a, b2, c);
                if (bsp_dot3(c, c) > 1e-12)
                    face = 1;
            }
        }
        if (!face)
            continue;
        memcpy(keep[nk].normal, n, sizeof keep[nk].normal);
        keep[nk].dist = h;
        nk++;
    }
    /* bounds of the sum: the brush's less the box term's */
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int q = 0; q < ns; q++)
        for (int a = 0; a < 3; a++) {
            lo[a] = fmin(lo[a], sum[q][a]);
            hi[a] = fmax(hi[a], sum[q][a]);
        }
    if (nk < 4 || bsp_sweep_append(out, keep, nk, contents, lo, hi) != 0)
        rc = -1;
done:
    free(cand);
    free(keep);
    free(sum);
    return rc;
}

/* Edges of a polytope from its vertices: pairs lying on two common planes. */
static int bsp_sweep_edges(const bsp_sweep_plane *pl, int np, const double (*v)[3], int nv,
                           int (*out)[2], int max)
{
    int ne = 0;
    for (int i = 0; i < nv; i++)
        for (int j = i + 1; j < nv; j++) {
            int shared = 0;
            for (int q = 0; q < np; q++)
                if (fabs(bsp_dot3(pl[q].normal, v[i]) - pl[q].dist) < 1e-6 &&
                    fabs(bsp_dot3(pl[q].normal, v[j]) - pl[q].dist) < 1e-6)
                    shared++;
            if (shared >= 2 && ne < max) {
                out[ne][0] = i;
                out[ne][1] = j;
                ne++;
            }
        }
    return ne;
}

int bsp_sweep_set_expand(const bsp_sweep_set *in, const float mins[3], const float maxs[3],
                         bsp_sweep_set *out)
{
    double (*v)[3] = malloc(BSP_SWEEP_MAX_VERTS * sizeof *v);
    int (*edges)[2] = malloc(BSP_SWEEP_MAX_VERTS * BSP_SWEEP_MAX_VERTS / 2 * sizeof *edges);
    int rc = v && edges ? 0 : -1;
    for (int b = 0; b < in->num_brushes && rc == 0; b++) {
        const bsp_sweep_brush *br = &in->brushes[b];
        int contents = br->contents;
        if (contents == BSP_CONTENTS_WATER || contents == BSP_CONTENTS_SLIME ||
            contents == BSP_CONTENTS_LAVA)
            continue;
        const bsp_sweep_plane *pl = in->planes + br->first_plane;
        int nv = bsp_sweep_vertices(pl, br->num_planes, v, BSP_SWEEP_MAX_VERTS);
        int ne = bsp_sweep_edges(pl, br->num_planes, (const double(*)[3])v, nv, edges,
                                 BSP_SWEEP_MAX_VERTS * BSP_SWEEP_MAX_VERTS / 2);
        rc = bsp_sweep_add_expanded(out, pl, br->num_planes, (const double(*)[3])v, nv,
                                    (const int(*)[2])edges, ne, mins, maxs, BSP_CONTENTS_SOLID);
    }
    free(v);
    free(edges);
    return rc;
}

/* ---- brushes of a .map, through tests/support/brute.h ---------------------- */

static int bsp_sweep_planes_of(const bsp_brute_brush *br, bsp_sweep_plane **pl, int *cap)
{
    if (*cap < br->num_planes) {
        free(*pl);
        *cap = br->num_planes;
        *pl = malloc((size_t)*cap * sizeof **pl);
        if (!*pl)
            return -1;
    }
    for (int k = 0; k < br->num_planes; k++) {
        memcpy((*pl)[k].normal, br->planes[k], 3 * sizeof(double));
        (*pl)[k].dist = br->planes[k][3];
    }
    return 0;
}

int bsp_sweep_set_from_brute(const bsp_brute *b, int submodel, bsp_sweep_set *out)
{
    bsp_sweep_plane *pl = NULL;
    int cap = 0, skipped = 0;
    for (int i = 0; i < b->num_brushes; i++) {
        const bsp_brute_brush *br = &b->brushes[i];
        if (br->submodel != submodel || br->point_contents == BSP_CONTENTS_EMPTY)
            continue;
        if (bsp_sweep_planes_of(br, &pl, &cap) != 0)
            return -1;
        if (bsp_sweep_set_add(out, pl, br->num_planes, br->point_contents) != 0)
            skipped++;
    }
    free(pl);
    return skipped;
}

int bsp_sweep_set_expand_brute(const bsp_brute *b, int submodel, const float mins[3],
                               const float maxs[3], bsp_sweep_set *out)
{
    bsp_sweep_plane *pl = NULL;
    int cap = 0, skipped = 0;
    for (int i = 0; i < b->num_brushes; i++) {
        const bsp_brute_brush *br = &b->brushes[i];
        if (br->submodel != submodel || br->box_contents != BSP_CONTENTS_SOLID)
            continue;
        if (bsp_sweep_planes_of(br, &pl, &cap) != 0)
            return -1;
        int before = out->num_brushes;
        if (bsp_sweep_add_expanded(out, pl, br->num_planes, (const double(*)[3])br->vertices,
                                   br->num_vertices, (const int(*)[2])br->edges, br->num_edges,
                                   mins, maxs, BSP_CONTENTS_SOLID) != 0 ||
            out->num_brushes == before)
            skipped++;
    }
    free(pl);
    return skipped;
}

/* ---- sweeps ----------------------------------------------------------- */

static int bsp_sweep_strength(int contents)
{
    switch (contents) {
    case BSP_CONTENTS_SOLID: return 5;
    case BSP_CONTENTS_LAVA: return 4;
    case BSP_CONTENTS_SLIME: return 3;
    case BSP_CONTENTS_WATER: return 2;
    case BSP_CONTENTS_SKY: return 1;
    default: return 0;
    }
}

static int bsp_sweep_blocks(uint32_t mask, int contents)
{
    unsigned bit = (unsigned)(-(contents + 1));
    return bit < 32 && ((mask >> bit) & 1u);
}

int bsp_sweep_point_contents(const bsp_sweep_set *s, const double p[3], double grow)
{
    int best = BSP_CONTENTS_EMPTY;
    for (int b = 0; b < s->num_brushes; b++) {
        const bsp_sweep_brush *br = &s->brushes[b];
        int inside = 1;
        for (int k = 0; k < br->num_planes && inside; k++) {
            const bsp_sweep_plane *pl = &s->planes[br->first_plane + k];
            if (bsp_dot3(pl->normal, p) - (pl->dist + grow) > 0)
                inside = 0;
        }
        if (inside && bsp_sweep_strength(br->contents) > bsp_sweep_strength(best))
            best = br->contents;
    }
    return best;
}

typedef struct bsp_sweep_span {
    double a, b; /* entry and exit fraction, clipped to [0,1] */
    int enter_plane; /* plane giving a, -1 when the start is inside */
    int brush;
} bsp_sweep_span;

static int bsp_sweep_cmp(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return (a > b) - (a < b);
}

bsp_sweep_hit bsp_sweep_segment(const bsp_sweep_set *s, const double start[3],
                                const double end[3], uint32_t mask, double grow)
{
    bsp_sweep_hit r;
    memset(&r, 0, sizeof r);
    r.t = 1;
    r.brush = -1;
    r.contents = BSP_CONTENTS_EMPTY;
    r.margin = INFINITY;
    double d[3] = {end[0] - start[0], end[1] - start[1], end[2] - start[2]};
    double lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        lo[a] = fmin(start[a], end[a]) - fabs(grow) - 1e-6;
        hi[a] = fmax(start[a], end[a]) + fabs(grow) + 1e-6;
    }
    bsp_sweep_span *spans = malloc((size_t)(s->num_brushes + 1) * sizeof *spans);
    double *ev = malloc((size_t)(2 * s->num_brushes + 2) * sizeof *ev);
    if (!spans || !ev) {
        free(spans);
        free(ev);
        r.hit = -1;
        return r;
    }
    int nspan = 0, nev = 0;
    for (int b = 0; b < s->num_brushes; b++) {
        const bsp_sweep_brush *br = &s->brushes[b];
        int skip = 0;
        for (int a = 0; a < 3; a++)
            if (br->mins[a] > hi[a] || br->maxs[a] < lo[a])
                skip = 1;
        if (skip)
            continue;
        double ta = 0, tb = 1;
        int ep = -1, empty = 0;
        for (int k = 0; k < br->num_planes && !empty; k++) {
            const bsp_sweep_plane *pl = &s->planes[br->first_plane + k];
            double num = pl->dist + grow - bsp_dot3(pl->normal, start);
            double den = bsp_dot3(pl->normal, d);
            if (den == 0) {
                if (num < 0)
                    empty = 1;
            } else if (den > 0) {
                tb = fmin(tb, num / den);
            } else {
                double t = num / den;
                if (t > ta) {
                    ta = t;
                    ep = br->first_plane + k;
                }
            }
        }
        if (empty || !(tb > ta))
            continue;
        spans[nspan].a = ta;
        spans[nspan].b = tb;
        spans[nspan].enter_plane = ep;
        spans[nspan].brush = b;
        nspan++;
        ev[nev++] = ta;
        ev[nev++] = tb;
    }
    ev[nev++] = 0;
    ev[nev++] = 1;
    qsort(ev, (size_t)nev, sizeof *ev, bsp_sweep_cmp);

    int state = 0; /* as the library: 0 first stretch, 1 in starting solid, 2 free */
    for (int i = 0; i + 1 < nev; i++) {
        double t0 = ev[i], t1 = ev[i + 1];
        if (!(t1 > t0))
            continue;
        double mid = 0.5 * (t0 + t1);
        int best = BSP_CONTENTS_EMPTY, best_span = -1;
        for (int k = 0; k < nspan; k++)
            if (spans[k].a < mid && mid < spans[k].b &&
                bsp_sweep_strength(s->brushes[spans[k].brush].contents) > bsp_sweep_strength(best)) {
                best = s->brushes[spans[k].brush].contents;
                best_span = k;
            }
        int blocked = bsp_sweep_blocks(mask, best);
        if (blocked) {
            if (state == 2) {
                r.hit = 1;
                r.t = t0;
                r.contents = best;
                /* the entered brush: a blocking one starting exactly here */
                int k = best_span;
                if (spans[k].a != t0) {
                    k = -1;
                    for (int q = 0; q < nspan; q++)
                        if (spans[q].a == t0 && spans[q].a < mid && mid < spans[q].b &&
                            bsp_sweep_blocks(mask, s->brushes[spans[q].brush].contents))
                            k = q;
                }
                if (k < 0 || spans[k].enter_plane < 0) {
                    r.margin = 0; /* entered by leaving something stronger */
                    break;
                }
                const bsp_sweep_plane *ep = &s->planes[spans[k].enter_plane];
                memcpy(r.normal, ep->normal, sizeof r.normal);
                r.dist = ep->dist + grow;
                r.brush = spans[k].brush;
                double p[3];
                for (int a = 0; a < 3; a++)
                    p[a] = start[a] + t0 * d[a];
                const bsp_sweep_brush *br = &s->brushes[r.brush];
                for (int q = 0; q < br->num_planes; q++) {
                    const bsp_sweep_plane *pl = &s->planes[br->first_plane + q];
                    if (br->first_plane + q == spans[k].enter_plane)
                        continue;
                    double m = pl->dist + grow - bsp_dot3(pl->normal, p);
                    r.margin = fmin(r.margin, fabs(m));
                }
                for (int b = 0; b < s->num_brushes; b++) {
                    if (b == r.brush)
                        continue;
                    const bsp_sweep_brush *ob = &s->brushes[b];
                    double sd = -INFINITY;
                    for (int q = 0; q < ob->num_planes; q++) {
                        const bsp_sweep_plane *pl = &s->planes[ob->first_plane + q];
                        sd = fmax(sd, bsp_dot3(pl->normal, p) - (pl->dist + grow));
                    }
                    r.margin = fmin(r.margin, fabs(sd));
                }
                break;
            }
            if (state == 0) {
                r.start_solid = 1;
                state = 1;
            }
        } else {
            state = 2;
        }
    }
    if (state == 1)
        r.all_solid = 1;
    free(spans);
    free(ev);
    return r;
}

/* ---- exact models ------------------------------------------------------- */

/* The tree tests one brush's planes after another: a point outside a plane
 * goes on to the next brushes, a point inside all of a brush's planes has
 * (at least) its contents. Brushes lying outside the current cell are
 * skipped, which keeps the tree small. The planes go in as written (front
 * = outside); bsp_model_build turns the axial ones to +axis. */

#define BSP_SWEEP_MAX_PATH 512

typedef struct bsp_sweep_builder {
    const bsp_sweep_set *set;
    int plane_base;   /* index of the set's first plane in the build input */
    bsp_cnode *nodes;
    int count, cap;
    int failed;
    /* brush vertices, for culling brushes outside the current cell */
    double (*verts)[3];
    int *first_vert, *num_verts;
    /* the cell: half-spaces dot(n, p) <= d along the current path */
    double path_n[BSP_SWEEP_MAX_PATH][3], path_d[BSP_SWEEP_MAX_PATH];
    int path_len;
} bsp_sweep_builder;

static int bsp_sweep_stronger(int a, int b)
{
    return bsp_sweep_strength(b) > bsp_sweep_strength(a) ? b : a;
}

/* Brush b lies entirely outside the current cell (beyond one of its planes). */
static int bsp_sweep_culled(const bsp_sweep_builder *bld, int b)
{
    for (int q = 0; q < bld->path_len; q++) {
        int all_out = 1;
        for (int v = 0; v < bld->num_verts[b] && all_out; v++) {
            const double *p = bld->verts[bld->first_vert[b] + v];
            if (bsp_dot3(bld->path_n[q], p) - bld->path_d[q] < 1e-6)
                all_out = 0;
        }
        if (all_out)
            return 1;
    }
    return 0;
}

static int32_t bsp_sweep_emit_brush(bsp_sweep_builder *bld, int b, int k, int best);

static int32_t bsp_sweep_emit(bsp_sweep_builder *bld, int b, int best)
{
    while (b < bld->set->num_brushes && bsp_sweep_culled(bld, b))
        b++;
    if (b == bld->set->num_brushes)
        return best;
    return bsp_sweep_emit_brush(bld, b, 0, best);
}

static void bsp_sweep_push(bsp_sweep_builder *bld, const double n[3], double d, double sign)
{
    if (bld->path_len == BSP_SWEEP_MAX_PATH) {
        bld->failed = 1;
        return;
    }
    for (int a = 0; a < 3; a++)
        bld->path_n[bld->path_len][a] = sign * n[a];
    bld->path_d[bld->path_len] = sign * d;
    bld->path_len++;
}

static int32_t bsp_sweep_emit_brush(bsp_sweep_builder *bld, int b, int k, int best)
{
    const bsp_sweep_brush *br = &bld->set->brushes[b];
    if (k == br->num_planes)
        return bsp_sweep_emit(bld, b + 1, bsp_sweep_stronger(best, br->contents));
    if (bld->failed)
        return BSP_CONTENTS_EMPTY;
    if (bld->count == bld->cap) {
        int cap = bld->cap ? bld->cap * 2 : 64;
        bsp_cnode *n = realloc(bld->nodes, (size_t)cap * sizeof *n);
        if (!n) {
            bld->failed = 1;
            return BSP_CONTENTS_EMPTY;
        }
        bld->nodes = n;
        bld->cap = cap;
    }
    int32_t idx = bld->count++;
    int pi = br->first_plane + k;
    const bsp_sweep_plane *sp = &bld->set->planes[pi];
    bld->nodes[idx].plane = bld->plane_base + pi;
    int saved = bld->path_len;
    bsp_sweep_push(bld, sp->normal, sp->dist, -1); /* outside: dot(n,p) >= d */
    int32_t outside = bsp_sweep_emit(bld, b + 1, best);
    bld->path_len = saved;
    bsp_sweep_push(bld, sp->normal, sp->dist, 1);
    int32_t inside = bsp_sweep_emit_brush(bld, b, k + 1, best);
    bld->path_len = saved;
    bld->nodes[idx].child[0] = outside;
    bld->nodes[idx].child[1] = inside;
    return idx;
}

bsp_model *bsp_sweep_model_build_hulls(const bsp_sweep_set *const *sets, int num_hulls,
                                       const float (*mins)[3], const float (*maxs)[3])
{
    if (num_hulls < 1 || num_hulls > BSP_MAX_HULLS)
        return NULL;
    int total = 0;
    for (int h = 0; h < num_hulls; h++)
        total += sets[h]->num_planes;
    bsp_dplane *planes = malloc((size_t)(total + 1) * sizeof *planes);
    bsp_build_hull hulls[BSP_MAX_HULLS];
    bsp_cnode *trees[BSP_MAX_HULLS];
    memset(hulls, 0, sizeof hulls);
    memset(trees, 0, sizeof trees);
    bsp_sweep_builder *bld = calloc(1, sizeof *bld);
    int failed = !planes || !bld;
    int base = 0;
    for (int h = 0; h < num_hulls && !failed; h++) {
        const bsp_sweep_set *set = sets[h];
        for (int i = 0; i < set->num_planes; i++) {
            memcpy(planes[base + i].normal, set->planes[i].normal, sizeof planes[0].normal);
            planes[base + i].dist = set->planes[i].dist;
        }
        memset(bld, 0, sizeof *bld);
        bld->set = set;
        bld->plane_base = base;
        bld->verts = malloc((size_t)(set->num_brushes + 1) * BSP_SWEEP_MAX_VERTS * sizeof *bld->verts);
        bld->first_vert = malloc((size_t)(set->num_brushes + 1) * sizeof(int));
        bld->num_verts = malloc((size_t)(set->num_brushes + 1) * sizeof(int));
        if (!bld->verts || !bld->first_vert || !bld->num_verts) {
            failed = 1;
        } else {
            int nv = 0;
            for (int b = 0; b < set->num_brushes; b++) {
                bld->first_vert[b] = nv;
                bld->num_verts[b] = bsp_sweep_brush_vertices(set, b, bld->verts + nv,
                                                             BSP_SWEEP_MAX_VERTS);
                nv += bld->num_verts[b];
            }
            hulls[h].root = bsp_sweep_emit(bld, 0, BSP_CONTENTS_EMPTY);
            failed = bld->failed;
        }
        trees[h] = bld->nodes;
        hulls[h].nodes = bld->nodes;
        hulls[h].num_nodes = (size_t)bld->count;
        memcpy(hulls[h].mins, mins[h], sizeof hulls[h].mins);
        memcpy(hulls[h].maxs, maxs[h], sizeof hulls[h].maxs);
        free(bld->verts);
        free(bld->first_vert);
        free(bld->num_verts);
        base += set->num_planes;
    }
    bsp_model *m = NULL;
    if (!failed) {
        bsp_submodel sub;
        memset(&sub, 0, sizeof sub);
        for (int a = 0; a < 3; a++) {
            sub.mins[a] = 0;
            sub.maxs[a] = 0;
        }
        for (int b = 0; b < sets[0]->num_brushes; b++)
            for (int a = 0; a < 3; a++) {
                float lo = (float)sets[0]->brushes[b].mins[a], hi = (float)sets[0]->brushes[b].maxs[a];
                sub.mins[a] = b == 0 || lo < sub.mins[a] ? lo : sub.mins[a];
                sub.maxs[a] = b == 0 || hi > sub.maxs[a] ? hi : sub.maxs[a];
            }
        bsp_build_input in;
        memset(&in, 0, sizeof in);
        in.planes = planes;
        in.num_planes = (size_t)total;
        in.num_submodels = 1;
        in.num_hulls = num_hulls;
        in.hulls = hulls;
        in.submodels = &sub;
        bsp_error err;
        m = bsp_model_build(&in, &err);
    }
    for (int h = 0; h < num_hulls; h++)
        free(trees[h]);
    free(planes);
    free(bld);
    return m;
}

bsp_model *bsp_sweep_model_build(const bsp_sweep_set *s)
{
    const float zero[1][3] = {{0, 0, 0}};
    return bsp_sweep_model_build_hulls(&s, 1, zero, zero);
}

bsp_model *bsp_sweep_model_build_box(const bsp_sweep_set *point, const bsp_sweep_set *box,
                                     const float mins[3], const float maxs[3])
{
    const bsp_sweep_set *sets[2] = {point, box};
    const float hm[2][3] = {{0, 0, 0}, {mins[0], mins[1], mins[2]}};
    const float hM[2][3] = {{0, 0, 0}, {maxs[0], maxs[1], maxs[2]}};
    return bsp_sweep_model_build_hulls(sets, 2, hm, hM);
}

/* ---- small checks shared by the sweep and motion tests ------------------- */

const bsp_hull *bsp_sweep_hull0(const bsp_model *m)
{
    return &m->hulls[0];
}

int bsp_sweep_blocked(const bsp_model *m, const bsp_hull *h, const float p[3])
{
    int c = bsp_point_contents(m, h, p);
    return c == BSP_CONTENTS_SOLID || c == BSP_CONTENTS_SKY;
}

const bsp_plane *bsp_sweep_only_sloped_plane(const bsp_model *m)
{
    const bsp_plane *found = NULL;
    for (uint32_t i = 0; i < m->num_planes; i++)
        if (m->plane_types[i] == BSP_PLANE_ANY) {
            if (found)
                return NULL;
            found = &m->planes[i];
        }
    return found;
}
