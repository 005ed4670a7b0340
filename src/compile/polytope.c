/* A brush's faces from its planes by incremental half-space intersection:
 * start from a large cube and cut it by one plane after another, in a
 * seeded, biased random order (bsp_ptope_order). Each cut finds the
 * vertex farthest in front of the plane by walking up the vertex graph (on
 * a convex polytope a local maximum of a linear function is the global
 * one: the simplex method's argument), removes the vertices in front by a
 * flood fill over the graph (the set in front is connected for the same
 * reason), clips each face around them and closes the hole with the new
 * face. The work of a cut is the size of what it removes and creates, so
 * a brush costs about O(n log n) over its n planes in random order (the
 * randomised incremental construction of Clarkson and Shor; de Berg et
 * al., Computational Geometry, ch. 11, for its dual, the convex hull),
 * where clipping each face by every other side costs O(n^2). The walk
 * starts at the vertex last found or made for a nearby normal (grids over
 * the directions), so it is short: on balls of 1,024 to 65,536 sides the
 * walks take 6 steps, the floods 4 vertices and the clipping 38 face
 * corners per plane, whatever n (make bench: brush_faces_*). *
 * The arithmetic follows the per-face clipping it replaces (brush.c,
 * bsp_brush_clip_faces): the same thick plane, edges crossed by
 * bsp_edge_cross (axial coordinates exact), vertices within eps of a plane
 * kept on it. Where a configuration has no consistent half-edge form with
 * that thick plane (a plane within eps of a whole face, which per-face
 * clipping keeps as a second face; a face lying in the new plane) the
 * function says so and the caller clips face by face. */
#include "polytope.h"

#include "mathlib.h"
#include "mem.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct bsp_pvert {
    double p[3];
    double d;            /* signed distance to the plane of cut `stamp` */
    int32_t he;          /* an outgoing half-edge; -1 once cut away */
    int32_t succ;        /* once cut away: a vertex made by that cut */
    int32_t stamp;       /* the cut d belongs to */
    int32_t front;       /* the last cut that found it in front */
    int32_t start;       /* the new face's half-edge leaving it (cut start_stamp) */
    int32_t start_stamp;
} bsp_pvert;

typedef struct bsp_pedge {
    int32_t v;           /* origin */
    int32_t next;        /* next half-edge of the face, counter-clockwise from outside */
    int32_t twin;        /* the same edge in the neighbouring face */
    int32_t face;        /* plane index (0..5 the cube, 6 + i plane i) */
    int32_t cross;       /* where cut cross_stamp crosses this edge */
    int32_t cross_stamp;
} bsp_pedge;

/* A face clipped by the current cut: its new edge on the cut plane. */
typedef struct bsp_pclip {
    int32_t face;
    int32_t edge;        /* the new half-edge X -> Y of the clipped face */
    int32_t other;       /* the face's one remaining old half-edge when it keeps only 2 vertices, else -1 */
} bsp_pclip;

typedef struct bsp_ptope {
    bsp_pvert *v;
    size_t nv, cv;
    bsp_pedge *e;
    size_t ne, ce;
    bsp_dplane *planes;  /* [6 + n]: the cube's, then the brush's */
    int32_t *face;       /* [6 + n]: a half-edge of each face, -1 when none */
    int32_t *face_stamp; /* [6 + n]: the last cut that touched the face */
    int32_t *hint;       /* per cell of the direction grids: a vertex extreme along normals in it, -1 none */
    int levels;          /* grids 1 x 1 to 2^levels x 2^levels per cube face */
    int32_t *stack;      /* vertices in front of the current cut */
    size_t nstack, cstack;
    bsp_pclip *clips;
    size_t nclips, cclips;
    int32_t live;        /* vertices not cut away */
    int32_t cut;         /* stamp of the current cut */
    int empty;
    const bsp_dplane *cur;
    size_t aim[9];       /* [0, levels]: the cells of cur's normal */
    double eps;
} bsp_ptope;

/* bsp_mem_reserve behind the check that the room is already there, which
 * is nearly always (bsp_ptope_init reserves for a typical brush): the
 * growth of the arrays is a call per vertex and edge otherwise. */
static int bsp_ptope_room(void *array, size_t *cap, size_t need, size_t elem)
{
    return need <= *cap ? 0 : bsp_mem_reserve((void **)array, cap, need, elem);
}

/* The vertex extreme along a direction among the cube's corners: corner c
 * has coordinate k positive when bit k of c is set. */
static int32_t bsp_ptope_corner(const double n[3])
{
    return (n[0] > 0) | (n[1] > 0) << 1 | (n[2] > 0) << 2;
}

static double bsp_ptope_dist(bsp_ptope *t, int32_t v)
{
    bsp_pvert *pv = &t->v[v];
    if (pv->stamp != t->cut) {
        pv->stamp = t->cut;
        pv->d = bsp_dot3(pv->p, t->cur->normal) - t->cur->dist;
    }
    return pv->d;
}

static int32_t bsp_ptope_new_vert(bsp_ptope *t, const double p[3])
{
    if (t->nv >= INT32_MAX || bsp_ptope_room(&t->v, &t->cv, t->nv + 1, sizeof *t->v) != 0)
        return -1;
    bsp_pvert *pv = &t->v[t->nv];
    memcpy(pv->p, p, sizeof pv->p);
    pv->d = 0;
    pv->he = -1;
    pv->succ = -1;
    pv->stamp = pv->front = pv->start_stamp = -1;
    pv->start = -1;
    t->live++;
    return (int32_t)t->nv++;
}

static int32_t bsp_ptope_new_edge(bsp_ptope *t, int32_t v, int32_t face)
{
    if (t->ne >= INT32_MAX || bsp_ptope_room(&t->e, &t->ce, t->ne + 1, sizeof *t->e) != 0)
        return -1;
    bsp_pedge *pe = &t->e[t->ne];
    pe->v = v;
    pe->next = pe->twin = -1;
    pe->face = face;
    pe->cross = -1;
    pe->cross_stamp = -1;
    return (int32_t)t->ne++;
}

/* The cell holding normal n in level `level` of the direction grids: the
 * cube face of its major axis, split 2^level x 2^level; the levels' cells
 * follow each other in t->hint. */
static size_t bsp_ptope_cell(const double n[3], int level)
{
    int a = 0;
    for (int k = 1; k < 3; k++)
        if (fabs(n[k]) > fabs(n[a]))
            a = k;
    double m = fabs(n[a]);
    int g = 1 << level;
    size_t cell = (size_t)(2 * a + (n[a] < 0));
    for (int k = 1; k < 3; k++) {
        double u = m > 0 ? n[(a + k) % 3] / m : 0;
        int i = (int)((u + 1) * 0.5 * g);
        cell = cell * (size_t)g + (size_t)(i < 0 ? 0 : i >= g ? g - 1 : i);
    }
    /* levels before this one hold 6 (4^level - 1) / 3 cells */
    return cell + 2 * (((size_t)1 << 2 * level) - 1);
}

/* Makes p the current plane, with its normal's cell at every level: the
 * finest level's row and column shifted down are the coarser levels' (the
 * scaling by powers of two in bsp_ptope_cell is exact). */
static void bsp_ptope_aim(bsp_ptope *t, const bsp_dplane *p)
{
    t->cur = p;
    const double *n = p->normal;
    int a = 0, top = t->levels;
    for (int k = 1; k < 3; k++)
        if (fabs(n[k]) > fabs(n[a]))
            a = k;
    double m = fabs(n[a]);
    int g = 1 << top, i[2];
    for (int k = 0; k < 2; k++) {
        double u = m > 0 ? n[(a + k + 1) % 3] / m : 0;
        i[k] = (int)((u + 1) * 0.5 * g);
        i[k] = i[k] < 0 ? 0 : i[k] >= g ? g - 1 : i[k];
    }
    size_t face = (size_t)(2 * a + (n[a] < 0));
    for (int l = 0; l <= top; l++) {
        size_t gl = (size_t)1 << l;
        t->aim[l] = (face * gl + (size_t)(i[0] >> (top - l))) * gl + (size_t)(i[1] >> (top - l)) +
                    2 * (((size_t)1 << 2 * l) - 1);
    }
}

/* A live vertex near v: v, or the vertices made by the cuts that removed
 * it; the chain is shortened to its end. */
static int32_t bsp_ptope_alive(bsp_ptope *t, int32_t v)
{
    int32_t end = v;
    while (t->v[end].he < 0)
        end = t->v[end].succ;
    while (v != end) {
        int32_t next = t->v[v].succ;
        t->v[v].succ = end;
        v = next;
    }
    return end;
}

/* Makes v the hint for the current plane's normal at every level. */
static void bsp_ptope_set_hint(bsp_ptope *t, int32_t v)
{
    for (int l = 0; l <= t->levels; l++)
        t->hint[t->aim[l]] = v;
}

/* Walks from v to the vertex farthest in front of the current plane. */
static int32_t bsp_ptope_climb(bsp_ptope *t, int32_t v)
{
    for (;;) {
        double best = bsp_ptope_dist(t, v);
        int32_t to = v, h = t->v[v].he;
        do {
            int32_t w = t->e[t->e[h].next].v;
            if (bsp_ptope_dist(t, w) > best) {
                best = t->v[w].d;
                to = w;
            }
            h = t->e[t->e[h].twin].next;
        } while (h != t->v[v].he);
        if (to == v)
            return v;
        v = to;
    }
}

/* The vertex of the extreme of the current plane's normal, walking from
 * the hint of the finest cell around the normal that has one (the hints
 * of a cell are the vertices last found or made for a normal in it: with
 * the planes in random order a cell of a level with about as many cells
 * as planes so far has one, so the walk is short). */
static int32_t bsp_ptope_extreme(bsp_ptope *t)
{
    int32_t v = -1;
    for (int l = t->levels; l >= 0 && v < 0; l--)
        v = t->hint[t->aim[l]];
    v = bsp_ptope_climb(t, bsp_ptope_alive(t, v >= 0 ? v : bsp_ptope_corner(t->cur->normal)));
    bsp_ptope_set_hint(t, v);
    return v;
}

/* Whether a face lies wholly within eps of the current plane, which no
 * vertex passes by more than eps: the vertices within eps of it (a
 * connected set, v among them) are searched for a face of only such
 * vertices. Per-face clipping gives the plane a face there too. */
static int bsp_ptope_touches_face(bsp_ptope *t, int32_t v)
{
    t->nstack = 0;
    if (bsp_ptope_room(&t->stack, &t->cstack, 1, sizeof *t->stack) != 0)
        return -1;
    t->stack[t->nstack++] = v;
    t->v[v].front = t->cut;
    for (size_t i = 0; i < t->nstack; i++) {
        int32_t u = t->stack[i], h = t->v[u].he;
        do {
            int32_t g = h, on = 1;
            do {
                on = bsp_ptope_dist(t, t->e[g].v) >= -t->eps;
                g = t->e[g].next;
            } while (on && g != h);
            if (on)
                return 1;
            int32_t w = t->e[t->e[h].next].v;
            if (t->v[w].front != t->cut && bsp_ptope_dist(t, w) >= -t->eps) {
                if (bsp_ptope_room(&t->stack, &t->cstack, t->nstack + 1, sizeof *t->stack) != 0)
                    return -1;
                t->v[w].front = t->cut;
                t->stack[t->nstack++] = w;
            }
            h = t->e[t->e[h].twin].next;
        } while (h != t->v[u].he);
    }
    return 0;
}

static int bsp_ptope_is_front(const bsp_ptope *t, int32_t v)
{
    return t->v[v].front == t->cut;
}

/* The vertex where the current plane crosses edge h (from a vertex behind
 * to one in front, or the other way), made once for both half-edges. */
static int32_t bsp_ptope_crossing(bsp_ptope *t, int32_t h)
{
    if (t->e[h].cross_stamp == t->cut)
        return t->e[h].cross;
    int32_t a = t->e[h].v, b = t->e[t->e[h].next].v;
    if (bsp_ptope_is_front(t, a)) {
        int32_t s = a;
        a = b;
        b = s;
    }
    /* From the vertex behind, whichever face asks first. */
    double p[3], pa[3], pb[3];
    memcpy(pa, t->v[a].p, sizeof pa);
    memcpy(pb, t->v[b].p, sizeof pb);
    bsp_edge_cross(pa, pb, bsp_ptope_dist(t, a), bsp_ptope_dist(t, b), t->cur, p);
    int32_t x = bsp_ptope_new_vert(t, p);
    if (x < 0)
        return -1;
    int32_t tw = t->e[h].twin;
    t->e[h].cross = t->e[tw].cross = x;
    t->e[h].cross_stamp = t->e[tw].cross_stamp = t->cut;
    return x;
}

/* Clips face f to the part behind the current plane: the arc of vertices
 * in front is replaced by one new edge X -> Y on the plane (X, Y new
 * crossings, or the vertices within eps at the arc's ends). Records the
 * new edge in t->clips. */
static int bsp_ptope_clip_face(bsp_ptope *t, int32_t f)
{
    int32_t h0 = t->face[f], h = h0, prev = -1, enter = -1, enter_prev = -1, leave = -1;
    int transitions = 0, nonfront = 0, behind = 0;
    /* prev of h0: the last half-edge of the cycle. */
    do {
        prev = h;
        h = t->e[h].next;
    } while (h != h0);
    h = h0;
    do {
        int32_t a = t->e[h].v, b = t->e[t->e[h].next].v;
        int fa = bsp_ptope_is_front(t, a), fb = bsp_ptope_is_front(t, b);
        if (!fa) {
            nonfront++;
            double d = bsp_ptope_dist(t, a);
            if (d > t->eps)
                return BSP_POLYTOPE_DEGENERATE; /* in front, yet not reached from the extreme */
            behind += d < -t->eps;
        }
        if (!fa && fb) {
            enter = h;
            enter_prev = prev;
            transitions++;
        }
        if (fa && !fb)
            leave = h;
        prev = h;
        h = t->e[h].next;
    } while (h != h0);
    if (nonfront == 0) {
        t->face[f] = -1; /* wholly in front */
        return BSP_OK;
    }
    if (transitions != 1)
        return BSP_POLYTOPE_DEGENERATE;
    int32_t p = t->e[enter].v, q = t->e[t->e[leave].next].v;
    int pb = bsp_ptope_dist(t, p) < -t->eps, qb = bsp_ptope_dist(t, q) < -t->eps;
    int remaining = nonfront + pb + qb;
    if (remaining < 2) {
        t->face[f] = -1; /* only a corner on the plane is left */
        return BSP_OK;
    }
    if (remaining >= 3 && !behind)
        return BSP_POLYTOPE_DEGENERATE; /* the face would lie in the plane */
    int32_t x = pb ? bsp_ptope_crossing(t, enter) : p;
    int32_t y = qb ? bsp_ptope_crossing(t, leave) : q;
    if (x < 0 || y < 0)
        return BSP_ERR_NOMEM;
    int32_t g = bsp_ptope_new_edge(t, x, f);
    if (g < 0 || bsp_ptope_room(&t->clips, &t->cclips, t->nclips + 1, sizeof *t->clips) != 0)
        return BSP_ERR_NOMEM;
    int32_t after = t->e[leave].next;
    if (pb)
        t->e[enter].next = g;        /* p -> X */
    else
        t->e[enter_prev].next = g;   /* ... -> p = X */
    if (qb) {
        t->e[leave].v = y;           /* Y -> q */
        t->e[g].next = leave;
        t->v[y].he = leave;
    } else {
        t->e[g].next = after;        /* X -> q = Y -> ... */
    }
    t->v[x].he = g;
    t->face[f] = g;
    bsp_pclip *c = &t->clips[t->nclips++];
    c->face = f;
    c->edge = g;
    c->other = remaining == 2 ? t->e[g].next : -1;
    return BSP_OK;
}

/* Cuts the polytope by plane f. */
static int bsp_ptope_cut(bsp_ptope *t, int32_t f)
{
    t->cut++;
    bsp_ptope_aim(t, &t->planes[f]);
    int32_t top = bsp_ptope_extreme(t);
    double dmax = bsp_ptope_dist(t, top);
    if (dmax <= t->eps) {
        if (dmax < -t->eps)
            return BSP_OK;
        int touch = bsp_ptope_touches_face(t, top);
        return touch < 0 ? BSP_ERR_NOMEM : touch ? BSP_POLYTOPE_DEGENERATE : BSP_OK;
    }
    /* The vertices in front: a flood fill from the extreme. */
    t->nstack = 0;
    t->nclips = 0;
    if (bsp_ptope_room(&t->stack, &t->cstack, 1, sizeof *t->stack) != 0)
        return BSP_ERR_NOMEM;
    t->stack[t->nstack++] = top;
    t->v[top].front = t->cut;
    for (size_t i = 0; i < t->nstack; i++) {
        int32_t u = t->stack[i], h = t->v[u].he;
        do {
            int32_t w = t->e[t->e[h].next].v;
            if (t->v[w].front != t->cut && bsp_ptope_dist(t, w) > t->eps) {
                if (bsp_ptope_room(&t->stack, &t->cstack, t->nstack + 1, sizeof *t->stack) != 0)
                    return BSP_ERR_NOMEM;
                t->v[w].front = t->cut;
                t->stack[t->nstack++] = w;
            }
            h = t->e[t->e[h].twin].next;
        } while (h != t->v[u].he);
    }
    if ((int32_t)t->nstack == t->live) {
        t->empty = 1; /* nothing is left behind the plane */
        return BSP_OK;
    }
    /* The faces around them, gathered before any is clipped (clipping
     * changes the edges a walk around a vertex follows), after them on
     * the stack. */
    size_t fronts = t->nstack;
    for (size_t i = 0; i < fronts; i++) {
        int32_t u = t->stack[i], h = t->v[u].he;
        do {
            int32_t g = t->e[h].face;
            if (t->face_stamp[g] != t->cut) {
                t->face_stamp[g] = t->cut;
                if (bsp_ptope_room(&t->stack, &t->cstack, t->nstack + 1, sizeof *t->stack) != 0)
                    return BSP_ERR_NOMEM;
                t->stack[t->nstack++] = g;
            }
            h = t->e[t->e[h].twin].next;
        } while (h != t->v[u].he);
    }
    for (size_t i = fronts; i < t->nstack; i++) {
        int st = bsp_ptope_clip_face(t, t->stack[i]);
        if (st != BSP_OK)
            return st;
    }
    /* The new face: the twins of the clipped faces' new edges, each
     * leaving the vertex where the previous one arrives. */
    if (t->nclips < 3)
        return BSP_POLYTOPE_DEGENERATE;
    for (size_t i = 0; i < t->nclips; i++) {
        int32_t g = t->clips[i].edge, y = t->e[t->e[g].next].v;
        int32_t j = bsp_ptope_new_edge(t, y, f);
        if (j < 0)
            return BSP_ERR_NOMEM;
        t->e[g].twin = j;
        t->e[j].twin = g;
        if (t->v[y].start_stamp == t->cut)
            return BSP_POLYTOPE_DEGENERATE;
        t->v[y].start_stamp = t->cut;
        t->v[y].start = j;
    }
    for (size_t i = 0; i < t->nclips; i++) {
        int32_t g = t->clips[i].edge, x = t->e[g].v;
        if (t->v[x].start_stamp != t->cut)
            return BSP_POLYTOPE_DEGENERATE;
        t->e[t->e[g].twin].next = t->v[x].start;
    }
    int32_t j0 = t->e[t->clips[0].edge].twin, j = j0;
    size_t count = 0;
    do {
        t->v[t->e[j].v].he = j;
        j = t->e[j].next;
        count++;
    } while (j != j0 && count <= t->nclips);
    if (count != t->nclips)
        return BSP_POLYTOPE_DEGENERATE;
    t->face[f] = j0;
    /* A face left with two vertices is an edge between its old neighbour
     * and the new face. */
    for (size_t i = 0; i < t->nclips; i++)
        if (t->clips[i].other >= 0)
            t->face[t->clips[i].face] = -1;
    for (size_t i = 0; i < t->nclips; i++) {
        const bsp_pclip *c = &t->clips[i];
        if (c->other < 0)
            continue;
        int32_t out = t->e[c->other].twin, in = t->e[c->edge].twin;
        int32_t g = t->e[out].face;
        if (g == f || t->face[g] < 0)
            return BSP_POLYTOPE_DEGENERATE; /* two such faces side by side, or a flat polytope */
        t->e[out].twin = in;
        t->e[in].twin = out;
    }
    int32_t made = t->e[j0].v;
    for (size_t i = 0; i < fronts; i++) {
        bsp_pvert *pv = &t->v[t->stack[i]];
        pv->he = -1;
        pv->succ = made;
        t->live--;
    }
    bsp_ptope_set_hint(t, made);
    return BSP_OK;
}

static int bsp_ptope_init(bsp_ptope *t, const bsp_dplane *planes, int n, double eps)
{
    memset(t, 0, sizeof *t);
    t->eps = eps;
    t->cut = 0;
    size_t nf = (size_t)n + 6;
    double size = BSP_BASE_WINDING_SIZE;
    for (int i = 0; i < n; i++)
        size = fmax(size, 2 * fabs(planes[i].dist));
    t->levels = 0;
    while (6 << 2 * t->levels < n && t->levels < 8)
        t->levels++;
    size_t cells = 2 * (((size_t)1 << 2 * (t->levels + 1)) - 1);
    t->planes = bsp_mem_array(nf, sizeof *t->planes);
    t->face = bsp_mem_array(nf, sizeof *t->face);
    t->face_stamp = bsp_mem_array(nf, sizeof *t->face_stamp);
    t->hint = bsp_mem_array(cells, sizeof *t->hint);
    /* Room for what a cut by each plane makes on a small brush (about
     * four vertices and twelve half-edges), grown as needed beyond. */
    if (!t->planes || !t->face || !t->face_stamp || !t->hint ||
        bsp_mem_reserve((void **)&t->v, &t->cv, 8 + 4 * (size_t)n, sizeof *t->v) != 0 ||
        bsp_mem_reserve((void **)&t->e, &t->ce, 24 + 12 * (size_t)n, sizeof *t->e) != 0 ||
        bsp_mem_reserve((void **)&t->stack, &t->cstack, 16 + (size_t)n, sizeof *t->stack) != 0 ||
        bsp_mem_reserve((void **)&t->clips, &t->cclips, 16 + (size_t)n, sizeof *t->clips) != 0)
        return BSP_ERR_NOMEM;
    for (size_t c = 0; c < cells; c++)
        t->hint[c] = -1;
    for (size_t i = 0; i < nf; i++) {
        t->face[i] = -1;
        t->face_stamp[i] = -1;
        if (i >= 6) {
            t->planes[i] = planes[i - 6];
            continue;
        }
        memset(&t->planes[i], 0, sizeof t->planes[i]);
        t->planes[i].normal[i / 2] = i % 2 ? -1.0 : 1.0;
        t->planes[i].dist = size;
    }
    for (int c = 0; c < 8; c++) {
        double p[3];
        for (int k = 0; k < 3; k++)
            p[k] = (c >> k) & 1 ? size : -size;
        if (bsp_ptope_new_vert(t, p) < 0)
            return BSP_ERR_NOMEM;
    }
    /* Cube face 2a + s (axis a, s 1 for the negative side): corners
     * counter-clockwise seen from outside, as bsp_winding_base orders a
     * square (u x v along the outward normal). */
    static const int su[4] = {1, 0, 0, 1}, sv[4] = {1, 1, 0, 0};
    for (int f = 0; f < 6; f++) {
        int a = f / 2, s = f % 2, ua = (a + 1) % 3, va = (a + 2) % 3;
        int32_t first = (int32_t)t->ne;
        for (int j = 0; j < 4; j++) {
            int jj = s ? 3 - j : j;
            int c = (s ? 0 : 1) << a | su[jj] << ua | sv[jj] << va;
            if (bsp_ptope_new_edge(t, c, f) < 0)
                return BSP_ERR_NOMEM;
        }
        for (int j = 0; j < 4; j++)
            t->e[first + j].next = first + (j + 1) % 4;
        t->face[f] = first;
    }
    /* Twins: the half-edge b -> a of each a -> b, found through a table
     * of the cube's 8 x 8 corner pairs. */
    int32_t from_to[64];
    for (size_t h = 0; h < t->ne; h++) {
        int32_t a = t->e[h].v, b = t->e[t->e[h].next].v;
        t->v[a].he = (int32_t)h;
        from_to[a * 8 + b] = (int32_t)h;
    }
    for (size_t h = 0; h < t->ne; h++)
        t->e[h].twin = from_to[t->e[t->e[h].next].v * 8 + t->e[h].v];
    return BSP_OK;
}

static void bsp_ptope_free(bsp_ptope *t)
{
    bsp_mem_free(t->v);
    bsp_mem_free(t->e);
    bsp_mem_free(t->planes);
    bsp_mem_free(t->face);
    bsp_mem_free(t->face_stamp);
    bsp_mem_free(t->hint);
    bsp_mem_free(t->stack);
    bsp_mem_free(t->clips);
}

/* Euler's formula over what is left (V - E + F = 2, a sphere), a check
 * that the cuts kept a closed surface. */
static int bsp_ptope_closed(const bsp_ptope *t, int n)
{
    long faces = 0, halves = 0;
    for (int f = 0; f < n + 6; f++) {
        if (t->face[f] < 0)
            continue;
        int32_t h = t->face[f];
        long m = 0;
        do {
            if (t->e[h].face != f || t->v[t->e[h].v].he < 0 || m > 2 * (long)t->ne)
                return 0;
            h = t->e[h].next;
            m++;
        } while (h != t->face[f]);
        if (m < 3)
            return 0;
        faces++;
        halves += m;
    }
    return halves % 2 == 0 && (long)t->live - halves / 2 + faces == 2;
}

/* The least depth of the polytope behind each plane with a face: walks
 * down to the vertex deepest behind it, from the hint for its opposite. */
static double bsp_ptope_width(bsp_ptope *t, int n)
{
    double width = HUGE_VAL;
    for (int i = 0; i < n; i++) {
        if (t->face[6 + i] < 0)
            continue;
        bsp_dplane back;
        for (int k = 0; k < 3; k++)
            back.normal[k] = -t->planes[6 + i].normal[k];
        back.dist = -t->planes[6 + i].dist;
        t->cut++;
        bsp_ptope_aim(t, &back);
        int32_t v = bsp_ptope_extreme(t);
        width = fmin(width, bsp_ptope_dist(t, v));
    }
    return width;
}

/* Spreads the bits of a 16-bit number to the even bits. */
static uint32_t bsp_ptope_spread(uint32_t x)
{
    x = (x | x << 8) & 0x00ff00ffu;
    x = (x | x << 4) & 0x0f0f0f0fu;
    x = (x | x << 2) & 0x33333333u;
    x = (x | x << 1) & 0x55555555u;
    return x;
}

static int bsp_ptope_key_cmp(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* The insertion order: a biased randomised insertion order (Amenta, Choi
 * and Rote, "Incremental constructions con BRIO", 2003): a seeded random
 * permutation cut into rounds of doubling size, each round sorted along a
 * Morton curve over the normals' directions. The rounds keep the expected
 * work of a random order; the sort makes each cut start near the last,
 * in memory too (a random order spends most of its time in cache misses
 * once the polytope outgrows the cache). The seed is fixed: the same
 * planes give the same faces on every run. */
static int bsp_ptope_order(const bsp_dplane *planes, int n, int32_t *order)
{
    uint64_t s = 0x9e3779b97f4a7c15u;
    for (int i = 0; i < n; i++)
        order[i] = i;
    for (int i = n - 1; i > 0; i--) {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        int j = (int)(s % (uint64_t)(i + 1));
        int32_t k = order[i];
        order[i] = order[j];
        order[j] = k;
    }
    uint64_t *keys = bsp_mem_array((size_t)n, sizeof *keys);
    if (!keys)
        return BSP_ERR_NOMEM;
    for (int i = 0; i < n; i++) {
        const double *nv = planes[order[i]].normal;
        /* cell (face, i, j) of the 1024 x 1024 grid of level 10 */
        size_t c = bsp_ptope_cell(nv, 10) - 2 * (((size_t)1 << 20) - 1);
        uint32_t i10 = (uint32_t)(c >> 10) & 0x3ffu, j10 = (uint32_t)c & 0x3ffu;
        uint64_t key = (uint64_t)(c >> 20) << 20 | bsp_ptope_spread(i10) << 1 | bsp_ptope_spread(j10);
        keys[i] = key << 32 | (uint32_t)order[i];
    }
    for (int lo = 0, size = 1; lo < n; lo += size, size *= 2) {
        int count = size < n - lo ? size : n - lo;
        qsort(keys + lo, (size_t)count, sizeof *keys, bsp_ptope_key_cmp);
    }
    for (int i = 0; i < n; i++)
        order[i] = (int32_t)(keys[i] & 0xffffffffu);
    bsp_mem_free(keys);
    return BSP_OK;
}

int bsp_polytope_faces(const bsp_dplane *planes, int n, double eps, bsp_winding **faces, double *width)
{
    for (int i = 0; i < n; i++)
        faces[i] = NULL;
    if (width)
        *width = HUGE_VAL;
    bsp_ptope t;
    int32_t *order = NULL;
    int status = bsp_ptope_init(&t, planes, n, eps);
    if (status == BSP_OK && !(order = bsp_mem_array((size_t)n, sizeof *order)))
        status = BSP_ERR_NOMEM;
    if (status == BSP_OK && bsp_ptope_order(planes, n, order) != BSP_OK)
        status = BSP_ERR_NOMEM;
    for (int i = 0; i < n && status == BSP_OK && !t.empty; i++)
        status = bsp_ptope_cut(&t, 6 + order[i]);
    if (status == BSP_OK && !t.empty && !bsp_ptope_closed(&t, n))
        status = BSP_POLYTOPE_DEGENERATE;
    if (status == BSP_OK && !t.empty && width)
        *width = bsp_ptope_width(&t, n);
    for (int i = 0; i < n && status == BSP_OK && !t.empty; i++) {
        int32_t h0 = t.face[6 + i], h = h0;
        if (h0 < 0)
            continue;
        int m = 0;
        do {
            m++;
            h = t.e[h].next;
        } while (h != h0);
        if (!(faces[i] = bsp_winding_alloc(m))) {
            status = BSP_ERR_NOMEM;
            break;
        }
        do {
            memcpy(faces[i]->points[faces[i]->num_points++], t.v[t.e[h].v].p, sizeof(double[3]));
            h = t.e[h].next;
        } while (h != h0);
    }
    if (status != BSP_OK)
        for (int i = 0; i < n; i++) {
            bsp_winding_free(faces[i]);
            faces[i] = NULL;
        }
    bsp_mem_free(order);
    bsp_ptope_free(&t);
    return status;
}
