/* Sphere sweeps through a hull by shifting its planes at query time
 * (Melax, "Dynamic Plane Shifting BSP Traversal", Graphics Interface
 * 2000; Quake 3's CM_TraceThroughSphere does the same against brush
 * sides, code/qcommon/cm_trace.c).
 *
 * A leaf of the tree is the convex cell cut out by the planes on its root
 * path. A sphere of radius r is blocked at p when p lies in some blocking
 * cell with every path plane moved outward by r. That region contains the
 * exact Minkowski sum of the cell and the ball (each moved half-space
 * holds its half-space grown by r), equals it on the faces, and exceeds it
 * only at the cell's convex edges and corners, where the moved planes meet
 * beyond the rounded sum: by r (sqrt(2) - 1) at a right-angled edge and r
 * (sqrt(3) - 1) at a box corner; on a level of axis-aligned boxes it is
 * exactly the sum with the cube [-r, r]^3. Planes between two blocking
 * cells cost nothing: the neighbour's region covers what they add.
 *
 * Each blocking cell is treated as Quake 3 treats a brush: the entry
 * fraction is the latest entry over its moved planes, the exit the
 * earliest exit; a cell the start lies in and that the segment leaves does
 * not block. The walk keeps, per stack entry, the part of the segment
 * inside every moved plane so far; entries whose part starts after the
 * best hit are dropped.
 *
 * Query side: no allocation, no recursion, const model; the explicit stack
 * holds BSP_MAX_DEPTH + 1 entries (a depth-first walk that pushes two
 * children per node never holds more than depth + 1). */
#include "bsphull.h"
#include "model.h"

#include <math.h>
#include <string.h>

typedef struct bsp_sphere_entry {
    int32_t node;    /* >= 0 node, < 0 a leaf's contents */
    int32_t by;      /* node whose moved plane gave t0; -1 when none (start inside) */
    int32_t sign;    /* that plane's normal out of the cell: sign * normal */
    int32_t pad;
    double t0, t1;   /* fractions of the segment inside every moved plane so far */
} bsp_sphere_entry;

typedef struct bsp_sphere_walk {
    double t;        /* entry fraction of the nearest blocking cell, 2 if none */
    int32_t by, sign;
    int contents;    /* contents of that cell */
    int start_solid; /* the start lies in a blocking cell's region */
    int all_solid;   /* ... that the segment never leaves */
    int solid_contents;
} bsp_sphere_walk;

static int bsp_sphere_blocks(uint32_t mask, int contents)
{
    return contents < 0 && contents >= BSP_CONTENTS_SKY &&
           (mask & BSP_CONTENTS_BIT(contents)) != 0;
}

static double bsp_sphere_dist(const bsp_qnode *q, const float p[3])
{
    return (double)q->normal[0] * p[0] + (double)q->normal[1] * p[1] +
           (double)q->normal[2] * p[2] - (double)q->dist;
}

/* A blocking cell reached with the part [t0, t1] of the segment. */
static void bsp_sphere_leaf(bsp_sphere_walk *k, const bsp_sphere_entry *e)
{
    if (e->by < 0) {
        k->start_solid = 1;
        if (e->t1 >= 1.0 && !k->all_solid) {
            k->all_solid = 1;
            k->solid_contents = e->node;
        }
        return;
    }
    /* a segment that only grazes the region does not enter it, unless it
     * ends there */
    if (!(e->t0 < e->t1 || e->t1 >= 1.0))
        return;
    if (e->t0 < k->t) {
        k->t = e->t0;
        k->by = e->by;
        k->sign = e->sign;
        k->contents = e->node;
    }
}

static bsp_sphere_walk bsp_sphere_run(const bsp_model *m, const bsp_hull *h, const float s[3],
                                      const float e[3], double r, uint32_t mask)
{
    bsp_sphere_walk k = {2.0, -1, 0, BSP_CONTENTS_EMPTY, 0, 0, BSP_CONTENTS_EMPTY};
    bsp_sphere_entry stack[BSP_MAX_DEPTH + 1];
    size_t sp = 0;
    stack[sp++] = (bsp_sphere_entry){h->root, -1, 0, 0, 0.0, 1.0};
    while (sp > 0) {
        bsp_sphere_entry cur = stack[--sp];
        if (cur.t0 >= k.t)
            continue;
        if (cur.node < 0) {
            if (bsp_sphere_blocks(mask, cur.node))
                bsp_sphere_leaf(&k, &cur);
            continue;
        }
        const bsp_qnode *q = &m->qnodes[cur.node];
        double ds = bsp_sphere_dist(q, s), de = bsp_sphere_dist(q, e);
        /* the nearer side first: pushed last */
        int near = ds >= 0.0 ? 0 : 1;
        for (int i = 0; i < 2; i++) {
            int side = i == 0 ? 1 - near : near;
            /* the child's side is f >= 0, moved outward: f >= -r */
            double fs = side == 0 ? ds : -ds, fe = side == 0 ? de : -de;
            bsp_sphere_entry next = cur;
            next.node = q->child[side];
            if (fs < -r && fe < -r)
                continue;
            if (fs < -r || fe < -r) {
                double t = (-r - fs) / (fe - fs);
                if (fs < -r) {
                    if (next.by < 0 || t > next.t0) {
                        next.t0 = t > next.t0 ? t : next.t0;
                        next.by = cur.node;
                        next.sign = side == 0 ? -1 : 1;
                    }
                } else if (t < next.t1) {
                    next.t1 = t;
                }
                if (next.t0 > next.t1)
                    continue;
            }
            stack[sp++] = next;
        }
    }
    return k;
}

static int bsp_sphere_finite3(const float v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

static int bsp_sphere_in_range3(const float v[3])
{
    return fabsf(v[0]) <= BSP_MAX_COORD && fabsf(v[1]) <= BSP_MAX_COORD &&
           fabsf(v[2]) <= BSP_MAX_COORD;
}

/* Is the sphere of radius r at p in a blocking cell's moved region? */
static int bsp_sphere_point_blocked(const bsp_model *m, const bsp_hull *h, const float p[3],
                                    double r, uint32_t mask)
{
    bsp_sphere_walk k = bsp_sphere_run(m, h, p, p, r, mask);
    return k.start_solid;
}

bsp_trace bsp_trace_sphere(const bsp_model *m, const bsp_hull *h, const float start[3],
                           const float end[3], float radius, const bsp_trace_options *opt)
{
    bsp_trace_options o = opt ? *opt : bsp_default_trace_options();
    if (!m || !h || !start || !end)
        return bsp_trace_failed(BSP_ERR_ARGUMENT, start);
    if (!bsp_sphere_finite3(start) || !bsp_sphere_finite3(end) || !isfinite(radius) ||
        !isfinite(o.skin))
        return bsp_trace_failed(BSP_ERR_NONFINITE, start);
    if (!bsp_sphere_in_range3(start) || !bsp_sphere_in_range3(end) || !(radius >= 0.0f) ||
        radius > BSP_MAX_COORD || !(o.skin >= 0.0f && o.skin <= BSP_SKIN_MAX))
        return bsp_trace_failed(BSP_ERR_RANGE, start);
    if (!bsp_model_owns_hull(m, h) ||
        (h->root >= 0 && ((uint32_t)h->root >= m->num_nodes || !m->qnodes)))
        return bsp_trace_failed(BSP_ERR_ARGUMENT, start);
    if (h->depth > BSP_MAX_DEPTH)
        return bsp_trace_failed(BSP_ERR_DEPTH, start);

    bsp_trace tr;
    memset(&tr, 0, sizeof tr);
    tr.status = BSP_OK;
    tr.contents = BSP_CONTENTS_EMPTY;
    double r = radius;
    bsp_sphere_walk k = bsp_sphere_run(m, h, start, end, r, o.blocking);
    tr.start_solid = k.start_solid;
    if (k.all_solid) {
        tr.all_solid = 1;
        tr.contents = k.solid_contents;
        memcpy(tr.end, start, sizeof tr.end);
        return tr;
    }
    if (k.by < 0) {
        tr.fraction = 1.0f;
        memcpy(tr.end, end, sizeof tr.end);
        return tr;
    }
    const bsp_qnode *q = &m->qnodes[k.by];
    double n[3] = {k.sign * (double)q->normal[0], k.sign * (double)q->normal[1],
                   k.sign * (double)q->normal[2]};
    double dist = k.sign * (double)q->dist + r; /* the moved plane */
    double d[3] = {(double)end[0] - start[0], (double)end[1] - start[1], (double)end[2] - start[2]};
    double rate = -(n[0] * d[0] + n[1] * d[1] + n[2] * d[2]);
    double gap = n[0] * start[0] + n[1] * start[1] + n[2] * start[2] - dist;
    /* back off along the segment to the skin in front of the plane */
    double f = rate > 0.0 ? (gap - o.skin) / rate : 0.0;
    if (f > k.t)
        f = k.t;
    if (!(f > 0.0))
        f = 0.0;
    tr.plane.normal[0] = (float)n[0];
    tr.plane.normal[1] = (float)n[1];
    tr.plane.normal[2] = (float)n[2];
    tr.plane.dist = (float)dist;
    tr.contents = k.contents;
    /* rounding may leave the end a hair inside: step back, then give up
     * at the start */
    for (int tries = 0; tries < 4 && f > 0.0; tries++) {
        float p[3] = {(float)(start[0] + f * d[0]), (float)(start[1] + f * d[1]),
                      (float)(start[2] + f * d[2])};
        if (!bsp_sphere_point_blocked(m, h, p, r, o.blocking)) {
            tr.fraction = (float)f;
            if (tr.fraction >= 1.0f)
                tr.fraction = nextafterf(1.0f, 0.0f);
            memcpy(tr.end, p, sizeof p);
            return tr;
        }
        f -= rate > 0.0 ? (double)BSP_SKIN_MAX / rate : f;
    }
    tr.fraction = 0.0f;
    memcpy(tr.end, start, sizeof tr.end);
    return tr;
}
