/* What a long sweep would cost walked leaf to leaf, in counts: the two
 * known alternatives to the stack walk of src/runtime/trace.c for segments
 * across the level, measured on the walk's own leaves before building
 * either. Prints name=value lines; no timing.
 *
 * - The stack walk (FAQ 1.27 with the explicit stack, the piece-end rules
 *   of bsp_trace_walk_as for long segments): nodes visited, leaves reached
 *   and cuts (pieces pushed) per sweep, up to the hit.
 * - Rope links (Havran, Bittner and Zara, "Ray Tracing with Rope Trees",
 *   1998): each empty leaf keeps its cell's faces, each face a link to the
 *   deepest node whose region holds the whole face (the smallest subtree
 *   across it). A sweep finds the start's leaf once, then in each leaf
 *   tests the leaf's faces for the exit and descends from the exit face's
 *   link to the leaf holding the point just past it. Counted: the first
 *   descent (from the root and from the entry grid's cell), faces tested,
 *   the nodes below the links, and how often a link is the leaf itself.
 *   The cells are the intersections of the half-spaces on the leaf's path
 *   (FAQ 1.2), clipped to the level's bounds grown by 64 units; a face is a
 *   side with a non-empty polygon.
 * - A 3D-DDA over the entry grid (src/runtime/entry_grid.c), Amanatides
 *   and Woo's cell walk: cells crossed up to the hit, cells that are one
 *   empty leaf (skipped), and the nodes the walk visits from the cell's
 *   entry node on the piece of the segment inside each other cell.
 * - Bounds of the solid below a node: per node, the box of the blocking
 *   leaves under it (each leaf's region cut by the axial planes of its
 *   path, a conservative box); a piece of the segment that misses a
 *   node's box would skip the node's subtree. Counted on the stack walk:
 *   boxes tested (at nodes up to depth 8, or at every node), subtrees
 *   skipped and the nodes inside them.
 *
 * Levels and segments as the rival bench (tests/bench/rival.cpp): E1M1,
 * the generated 3,000-brush level and the terrain; long segments between
 * two random free points of the hull, in the point hull and the player
 * hull. Recursion and allocation are fine here: this is a bench. */
#include "bsphull_compile.h"
#include "levelgen.h"
#include "model.h"
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef BENCH_LONG_SWEEPS
#define BENCH_LONG_SWEEPS 2000
#endif
#define BENCH_LONG_MAX_PATH 128 /* half-spaces on a leaf's path, at most */
#define BENCH_LONG_MAX_VERTS 96 /* of a face's polygon */
#define BENCH_LONG_EPS 0.01     /* units: a vertex this close to a plane lies on it */

typedef struct bench_long_half {
    double n[3], d; /* inside: dot(n, x) - d <= 0 */
} bench_long_half;

typedef struct bench_long_winding {
    double v[BENCH_LONG_MAX_VERTS][3];
    int n;
} bench_long_winding;

typedef struct bench_long_counts {
    double nodes, leaves, cuts;                   /* stack walk */
    double first_root, first_grid;                /* rope walk: the start's leaf */
    double faces, left, descent, to_leaf;         /* rope walk: per leaf left */
    double cells, empty_cells, cell_nodes;        /* grid DDA */
    double free_leaves;                           /* stack walk: leaves that do not block */
    double skippable, skips, bound_tests;         /* solid bounds: nodes inside skipped subtrees,
                                                     subtrees skipped, bounds tested */
} bench_long_counts;

typedef struct bench_long_walk {
    const bsp_model *m;
    const bsp_hull *h;
    const float *s, *e;
    float lo[3], hi[3]; /* the level's bounds grown by 64 */
    int state;          /* 0 before the first leaf, 1 in the starting solid, 2 free */
    int ropes;          /* 1: measure the rope walk at each leaf left */
    float hit_t;        /* fraction where the hit leaf was entered, 1 when none */
    bench_long_half path[BENCH_LONG_MAX_PATH];
    bench_long_counts *c;
    const float (*solid)[6]; /* per node: the box of the blocking leaves below it, NULL: not counted */
    int bound_depth;         /* nodes this deep or less have their box tested */
    int skipping;            /* 1 inside a subtree whose box the piece misses */
} bench_long_walk;

static int bench_long_blocks(int contents)
{
    return contents == BSP_CONTENTS_SOLID || contents == BSP_CONTENTS_SKY;
}

static double bench_long_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* A square of side 2e5 on the plane of h. */
static void bench_long_base(const bench_long_half *h, bench_long_winding *w)
{
    int ax = 0;
    for (int a = 1; a < 3; a++)
        if (fabs(h->n[a]) > fabs(h->n[ax]))
            ax = a;
    double up[3] = {0, 0, 0};
    up[ax == 2 ? 0 : 2] = 1;
    double k = bench_long_dot(up, h->n), l = 0;
    for (int a = 0; a < 3; a++) {
        up[a] -= k * h->n[a];
        l += up[a] * up[a];
    }
    l = sqrt(l);
    for (int a = 0; a < 3; a++)
        up[a] /= l;
    double rt[3] = {up[1] * h->n[2] - up[2] * h->n[1], up[2] * h->n[0] - up[0] * h->n[2],
                    up[0] * h->n[1] - up[1] * h->n[0]};
    for (int i = 0; i < 4; i++) {
        double su = i < 2 ? 1e5 : -1e5, sr = (i == 0 || i == 3) ? 1e5 : -1e5;
        for (int a = 0; a < 3; a++)
            w->v[i][a] = h->n[a] * h->d + up[a] * su + rt[a] * sr;
    }
    w->n = 4;
}

/* Keeps the part of w inside h. */
static void bench_long_clip(bench_long_winding *w, const bench_long_half *h)
{
    bench_long_winding out;
    out.n = 0;
    for (int i = 0; i < w->n; i++) {
        const double *a = w->v[i], *b = w->v[(i + 1) % w->n];
        double da = bench_long_dot(h->n, a) - h->d, db = bench_long_dot(h->n, b) - h->d;
        if (da <= BENCH_LONG_EPS && out.n < BENCH_LONG_MAX_VERTS)
            memcpy(out.v[out.n++], a, sizeof out.v[0]);
        if (((da < -BENCH_LONG_EPS && db > BENCH_LONG_EPS) || (da > BENCH_LONG_EPS && db < -BENCH_LONG_EPS)) &&
            out.n < BENCH_LONG_MAX_VERTS) {
            double t = da / (da - db);
            for (int k = 0; k < 3; k++)
                out.v[out.n][k] = a[k] + t * (b[k] - a[k]);
            out.n++;
        }
    }
    *w = out;
}

/* The faces of the cell of a leaf whose path holds n half-spaces: the index
 * (into the path) and polygon of each; their count. */
static int bench_long_cell(const bench_long_walk *w, int n, int *which, bench_long_winding *faces)
{
    bench_long_half all[BENCH_LONG_MAX_PATH + 6];
    memcpy(all, w->path, (size_t)n * sizeof all[0]);
    int k = n;
    for (int a = 0; a < 3; a++) {
        bench_long_half up = {{0, 0, 0}, w->hi[a]}, down = {{0, 0, 0}, -w->lo[a]};
        up.n[a] = 1;
        down.n[a] = -1;
        all[k++] = up;
        all[k++] = down;
    }
    int f = 0;
    for (int i = 0; i < n; i++) {
        bench_long_winding *fw = &faces[f];
        bench_long_base(&all[i], fw);
        for (int j = 0; j < k && fw->n >= 3; j++) {
            const double *a = all[i].n, *b = all[j].n;
            if (j != i && !(a[0] == b[0] && a[1] == b[1] && a[2] == b[2] && all[i].d == all[j].d))
                bench_long_clip(fw, &all[j]);
        }
        if (fw->n >= 3)
            which[f++] = i;
    }
    return f;
}

/* Nodes from n down to p's leaf (the point walk's arithmetic). */
static int bench_long_descent(const bsp_qnode *q, int32_t n, const float p[3])
{
    int k = 0;
    for (; n >= 0; k++) {
        const bsp_qnode *x = &q[n];
        float d = x->normal[0] * p[0] + x->normal[1] * p[1] + x->normal[2] * p[2] - x->dist;
        n = x->child[d < 0.0f];
    }
    return k;
}

/* The rope walk's work on leaving a leaf (path of n half-spaces) at t1. */
static void bench_long_leave(bench_long_walk *w, int n, float t1)
{
    static bench_long_winding faces[BENCH_LONG_MAX_PATH];
    int which[BENCH_LONG_MAX_PATH];
    int f = bench_long_cell(w, n, which, faces);
    double p[3], dir[3], len = 0;
    for (int a = 0; a < 3; a++) {
        dir[a] = (double)w->e[a] - w->s[a];
        p[a] = w->s[a] + (double)t1 * dir[a];
        len += dir[a] * dir[a];
    }
    len = sqrt(len);
    int best = -1;
    double bd = INFINITY;
    for (int i = 0; i < f; i++) {
        const bench_long_half *hs = &w->path[which[i]];
        double d = fabs(bench_long_dot(hs->n, p) - hs->d);
        if (d < bd) {
            bd = d;
            best = i;
        }
    }
    w->c->faces += f;
    w->c->left += 1;
    if (best < 0)
        return;
    /* The link: down from the root while the face lies on one side; a
     * face on the node's plane goes to the side the segment moves to. */
    const bsp_qnode *q = w->m->qnodes;
    const bench_long_winding *fw = &faces[best];
    int32_t node = w->h->root;
    while (node >= 0) {
        const bsp_qnode *x = &q[node];
        double nn[3] = {x->normal[0], x->normal[1], x->normal[2]};
        int front = 0, back = 0;
        for (int i = 0; i < fw->n; i++) {
            double d = bench_long_dot(nn, fw->v[i]) - x->dist;
            front |= d > BENCH_LONG_EPS;
            back |= d < -BENCH_LONG_EPS;
        }
        if (front && back)
            break;
        if (!front && !back)
            back = bench_long_dot(nn, dir) < 0;
        node = x->child[back];
    }
    w->c->to_leaf += node < 0;
    float past[3];
    for (int a = 0; a < 3; a++)
        past[a] = (float)(p[a] + dir[a] / len * 0.05);
    w->c->descent += bench_long_descent(q, node, past);
}

static void bench_long_half_of(const bsp_qnode *x, int side, bench_long_half *hs)
{
    double sign = side ? 1.0 : -1.0; /* the back (side 1) is dot - dist < 0 */
    for (int a = 0; a < 3; a++)
        hs->n[a] = sign * x->normal[a];
    hs->d = sign * x->dist;
}

/* Whether the piece [t0, t1] of the walk's segment meets the box b (lo,
 * hi; empty when lo > hi): the slab test in double, grown by a unit. */
static int bench_long_meets(const bench_long_walk *w, const float b[6], float t0, float t1)
{
    double lo = t0, hi = t1;
    for (int a = 0; a < 3 && lo <= hi; a++) {
        double s = w->s[a], d = (double)w->e[a] - s, bl = b[a] - 1.0, bh = b[3 + a] + 1.0;
        if (bl > bh)
            return 0;
        if (d == 0.0) {
            if (s < bl || s > bh)
                return 0;
            continue;
        }
        double ta = (bl - s) / d, tb = (bh - s) / d;
        if (ta > tb) {
            double x = ta;
            ta = tb;
            tb = x;
        }
        lo = ta > lo ? ta : lo;
        hi = tb < hi ? tb : hi;
    }
    return lo <= hi;
}

/* Per node of h, the box of the blocking leaves below it: each leaf's box
 * is its region's box cut by the axial planes on its path only (a
 * conservative box: the other planes are left out), within bounds lo, hi.
 * Nodes are in preorder, so parents' regions come first and, walked
 * backwards, children's boxes before their parents'. */
static float (*bench_long_solid_boxes(const bsp_model *m, const bsp_hull *h, const float lo[3],
                                      const float hi[3]))[6]
{
    float(*box)[6] = calloc(m->num_nodes, sizeof *box);
    float(*region)[6] = calloc(m->num_nodes, sizeof *region);
    if (!box || !region || h->root < 0) {
        free(region);
        return box;
    }
    int32_t last = h->root;
    for (int a = 0; a < 3; a++) {
        region[h->root][a] = lo[a];
        region[h->root][3 + a] = hi[a];
    }
    for (int32_t i = h->root; i <= last; i++) {
        const bsp_qnode *x = &m->qnodes[i];
        for (int c = 0; c < 2; c++) {
            float r[6];
            memcpy(r, region[i], sizeof r);
            if (x->type < 3) {
                if (c == 0 && x->dist > r[x->type])
                    r[x->type] = x->dist;
                if (c == 1 && x->dist < r[3 + x->type])
                    r[3 + x->type] = x->dist;
            }
            if (x->child[c] >= 0) {
                memcpy(region[x->child[c]], r, sizeof r);
                last = x->child[c] > last ? x->child[c] : last;
            }
        }
    }
    for (int32_t i = last; i >= h->root; i--) {
        const bsp_qnode *x = &m->qnodes[i];
        float b[6] = {1, 1, 1, 0, 0, 0}; /* empty */
        for (int c = 0; c < 2; c++) {
            float r[6];
            if (x->child[c] >= 0) {
                memcpy(r, box[x->child[c]], sizeof r);
            } else if (bench_long_blocks(x->child[c])) {
                memcpy(r, region[i], sizeof r);
                if (x->type < 3 && c == 0 && x->dist > r[x->type])
                    r[x->type] = x->dist;
                if (x->type < 3 && c == 1 && x->dist < r[3 + x->type])
                    r[3 + x->type] = x->dist;
            } else {
                continue;
            }
            if (r[0] > r[3] || r[1] > r[4] || r[2] > r[5])
                continue;
            if (b[0] > b[3]) {
                memcpy(b, r, sizeof b);
                continue;
            }
            for (int a = 0; a < 3; a++) {
                b[a] = r[a] < b[a] ? r[a] : b[a];
                b[3 + a] = r[3 + a] > b[3 + a] ? r[3 + a] : b[3 + a];
            }
        }
        memcpy(box[i], b, sizeof b);
    }
    free(region);
    return box;
}

/* The stack walk's partition, recursively: the piece [t0, t1] of the
 * segment in the subtree n whose path holds depth half-spaces. 1 at the
 * hit. */
static int bench_long_stack(bench_long_walk *w, int32_t n, float t0, float t1, int depth)
{
    const float *s = w->s, *e = w->e;
    int marked = 0;
    while (n >= 0) {
        const bsp_qnode *x = &w->m->qnodes[n];
        w->c->nodes += 1;
        if (w->solid && !w->skipping && depth <= w->bound_depth) {
            w->c->bound_tests += 1;
            if (!bench_long_meets(w, w->solid[n], t0, t1)) {
                w->skipping = marked = 1;
                w->c->skips += 1;
            }
        }
        w->c->skippable += w->skipping;
        float ds, de;
        if (x->type < 3) {
            ds = s[x->type] - x->dist;
            de = e[x->type] - x->dist;
        } else {
            ds = x->normal[0] * s[0] + x->normal[1] * s[1] + x->normal[2] * s[2] - x->dist;
            de = x->normal[0] * e[0] + x->normal[1] * e[1] + x->normal[2] * e[2] - x->dist;
        }
        float dd = de - ds, d0 = ds + t0 * dd, d1 = t1 == 1.0f ? de : ds + t1 * dd;
        int side;
        if (d0 >= 0.0f && d1 >= 0.0f) {
            side = 0;
        } else if (d0 < 0.0f && d1 < 0.0f) {
            side = 1;
        } else {
            side = ds < 0.0f;
            if (side != (de < 0.0f)) {
                float tc = ds / (ds - de);
                if (tc <= t0 && t0 > 0.0f) {
                    side ^= 1;
                } else if (!(tc >= t1 && t1 < 1.0f) && depth < BENCH_LONG_MAX_PATH) {
                    w->c->cuts += 1;
                    bench_long_half_of(x, side, &w->path[depth]);
                    if (bench_long_stack(w, x->child[side], t0, tc, depth + 1))
                        return 1;
                    side ^= 1;
                    t0 = tc;
                }
            }
        }
        if (depth < BENCH_LONG_MAX_PATH)
            bench_long_half_of(x, side, &w->path[depth++]);
        n = x->child[side];
    }
    int b = bench_long_blocks(n);
    if (marked)
        w->skipping = 0;
    w->c->leaves += 1;
    w->c->free_leaves += !b;
    if (b && w->state == 2) {
        w->hit_t = t0;
        return 1;
    }
    if (b && w->state == 0)
        w->state = 1;
    if (!b)
        w->state = 2;
    if (w->ropes && t1 < 1.0f)
        bench_long_leave(w, depth, t1);
    return 0;
}

/* The grid DDA up to fraction t_end: each cell crossed, and in a cell whose
 * entry is a node, the stack walk from there on the piece inside it. */
static void bench_long_dda(bench_long_walk *w, const bsp_entry_grid *g, float t_end)
{
    double p[3], dir[3], tmax[3], tdelta[3];
    int cell[3], step[3];
    for (int a = 0; a < 3; a++) {
        p[a] = ((double)w->s[a] - g->origin[a]) * g->scale[a];
        dir[a] = ((double)w->e[a] - w->s[a]) * g->scale[a];
        cell[a] = (int)floor(p[a]);
        step[a] = dir[a] > 0 ? 1 : -1;
        double next = dir[a] > 0 ? cell[a] + 1 - p[a] : p[a] - cell[a];
        tdelta[a] = dir[a] != 0 ? 1.0 / fabs(dir[a]) : INFINITY;
        tmax[a] = dir[a] != 0 ? next * tdelta[a] : INFINITY;
    }
    double t = 0;
    w->state = 0;
    while (t < t_end) {
        int a = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
        double t_next = tmax[a] < t_end ? tmax[a] : t_end;
        w->c->cells += 1;
        int inside = 1;
        for (int k = 0; k < 3; k++)
            inside &= cell[k] >= 0 && cell[k] < g->dim[k];
        int32_t entry = inside ? g->entry[(cell[2] * g->dim[1] + cell[1]) * g->dim[0] + cell[0]] : w->h->root;
        if (entry == BSP_CONTENTS_EMPTY) {
            w->c->empty_cells += 1;
            w->state = 2;
        } else {
            bench_long_counts *keep = w->c, mine = {0};
            w->c = &mine;
            int hit;
            if (entry >= 0) {
                hit = bench_long_stack(w, entry, (float)t, (float)t_next, 0);
            } else {
                hit = bench_long_blocks(entry) && w->state == 2;
                w->state = bench_long_blocks(entry) ? w->state : 2;
            }
            w->c = keep;
            w->c->cell_nodes += mine.nodes;
            if (hit)
                return;
        }
        t = t_next;
        cell[a] += step[a];
        tmax[a] += tdelta[a];
    }
}

static void bench_long_level(const char *name, const char *text, size_t len)
{
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    if (!m) {
        fprintf(stderr, "bench_longwalk: %s: %s\n", name, err.message);
        return;
    }
    float mins[3], maxs[3];
    bsp_model_submodel_bounds(m, 0, mins, maxs);
    static const char *const hull_names[2] = {"point", "player"};
    for (int k = 0; k < 2; k++) {
        const bsp_hull *h = bsp_model_hull(m, 0, k);
        const bsp_entry_grid *g = bsp_model_entry_grid(m, h);
        bench_long_counts c = {0}, dda = {0}, bound[2];
        memset(bound, 0, sizeof bound);
        static const int bound_depths[2] = {8, BENCH_LONG_MAX_PATH};
        static bench_long_walk w;
        w.m = m;
        w.h = h;
        for (int a = 0; a < 3; a++) {
            w.lo[a] = mins[a] - 64;
            w.hi[a] = maxs[a] + 64;
        }
        float(*solid)[6] = bench_long_solid_boxes(m, h, w.lo, w.hi);
        w.solid = NULL;
        w.skipping = 0;
        bsp_test_rng r;
        bsp_test_rng_seed(&r, 1200 + (uint64_t)k);
        for (int i = 0; i < BENCH_LONG_SWEEPS; i++) {
            float ends[2][3];
            for (int j = 0; j < 2; j++) {
                do {
                    for (int a = 0; a < 3; a++)
                        ends[j][a] = (float)bsp_test_rng_uniform(&r, mins[a], maxs[a]);
                } while (bench_long_blocks(bsp_point_contents(m, h, ends[j])));
            }
            w.s = ends[0];
            w.e = ends[1];
            w.c = &c;
            w.state = 0;
            w.hit_t = 1.0f;
            w.ropes = 1;
            bench_long_stack(&w, h->root, 0.0f, 1.0f, 0);
            w.ropes = 0;
            c.first_root += bench_long_descent(m->qnodes, h->root, w.s);
            int32_t cell = g && g->dim[0] ? bsp_entry_grid_cell(g, w.s) : -1;
            c.first_grid += 1 + bench_long_descent(m->qnodes, cell >= 0 ? g->entry[cell] : h->root, w.s);
            if (g && g->dim[0]) {
                w.c = &dda;
                bench_long_dda(&w, g, w.hit_t);
            }
            for (int b = 0; b < 2 && solid; b++) {
                w.c = &bound[b];
                w.state = 0;
                w.solid = (const float(*)[6])solid;
                w.bound_depth = bound_depths[b];
                bench_long_stack(&w, h->root, 0.0f, 1.0f, 0);
                w.solid = NULL;
            }
        }
        double n = BENCH_LONG_SWEEPS, left = c.left > 0 ? c.left : 1;
        const char *hn = hull_names[k];
        printf("longwalk_%s_%s_stack_nodes=%.2f nodes/sweep\n", name, hn, c.nodes / n);
        printf("longwalk_%s_%s_stack_leaves=%.2f leaves/sweep\n", name, hn, c.leaves / n);
        printf("longwalk_%s_%s_stack_cuts=%.2f cuts/sweep\n", name, hn, c.cuts / n);
        printf("longwalk_%s_%s_rope_first_leaf_nodes=%.2f nodes/sweep\n", name, hn, c.first_root / n);
        printf("longwalk_%s_%s_rope_first_leaf_from_grid=%.2f loads/sweep\n", name, hn, c.first_grid / n);
        printf("longwalk_%s_%s_rope_leaves_left=%.2f leaves/sweep\n", name, hn, c.left / n);
        printf("longwalk_%s_%s_rope_faces_per_leaf=%.2f faces\n", name, hn, c.faces / left);
        printf("longwalk_%s_%s_rope_faces_tested=%.2f faces/sweep\n", name, hn, c.faces / n);
        printf("longwalk_%s_%s_rope_link_is_leaf=%.3f fraction\n", name, hn, c.to_leaf / left);
        printf("longwalk_%s_%s_rope_nodes_below_links=%.2f nodes/sweep\n", name, hn, c.descent / n);
        printf("longwalk_%s_%s_rope_nodes=%.2f nodes/sweep\n", name, hn, (c.first_grid + c.descent) / n);
        printf("longwalk_%s_%s_dda_cells=%.2f cells/sweep\n", name, hn, dda.cells / n);
        printf("longwalk_%s_%s_dda_empty_leaf_cells=%.2f cells/sweep\n", name, hn, dda.empty_cells / n);
        printf("longwalk_%s_%s_dda_nodes_in_cells=%.2f nodes/sweep\n", name, hn, dda.cell_nodes / n);
        printf("longwalk_%s_%s_stack_free_leaves=%.2f leaves/sweep\n", name, hn, c.free_leaves / n);
        printf("longwalk_%s_%s_stack_nodes_per_leaf=%.2f nodes\n", name, hn, c.nodes / (c.leaves > 0 ? c.leaves : 1));
        for (int b = 0; b < 2; b++) {
            const bench_long_counts *x = &bound[b];
            const char *bd = b ? "all" : "top8";
            printf("longwalk_%s_%s_bounds_%s_tests=%.2f boxes/sweep\n", name, hn, bd, x->bound_tests / n);
            printf("longwalk_%s_%s_bounds_%s_skips=%.2f subtrees/sweep\n", name, hn, bd, x->skips / n);
            printf("longwalk_%s_%s_bounds_%s_nodes_skipped=%.2f nodes/sweep\n", name, hn, bd, x->skippable / n);
        }
        free(solid);
    }
    bsp_model_free(m);
}

int main(void)
{
    bsp_levelgen_options o = bsp_levelgen_defaults();
    o.num_brushes = 3000;
    o.extent = 4096;
    o.num_entities = 0;
    bsp_terrain_options to = bsp_terrain_defaults();
    to.cells = 32;
    to.num_walls = 12;
    to.num_wedges = 8;
    static const char *const names[3] = {"e1m1", "gen3000", "terrain"};
    for (int l = 0; l < 3; l++) {
        size_t len;
        char *text = l == 0 ? bsp_test_read_file("data/e1m1.map", &len)
                     : l == 1 ? bsp_levelgen(2024, &o, &len)
                              : bsp_levelgen_terrain(4646, &to, &len);
        if (text)
            bench_long_level(names[l], text, len);
        free(text);
    }
    return 0;
}
