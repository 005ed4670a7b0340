#include "nearplane.h"

#include "testutil.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A hull's nodes with a box around each node's region: the box of its
 * parent cut by the parent's plane when that is axial (oblique planes do
 * not shrink it), starting from the level's bounds. A point picked on a
 * node's plane inside that box is where the plane is a real boundary more
 * often than anywhere in the level. */
typedef struct bsp_np_node {
    int32_t node;
    float mins[3], maxs[3];
} bsp_np_node;

typedef struct bsp_np_hull {
    const bsp_hull *hull;
    bsp_np_node *nodes;
    size_t count;
} bsp_np_hull;

static int bsp_np_axis(const bsp_plane *p)
{
    for (int a = 0; a < 3; a++)
        if (p->normal[a] == 1.0f && p->normal[(a + 1) % 3] == 0.0f && p->normal[(a + 2) % 3] == 0.0f)
            return a;
    return -1;
}

static int bsp_np_hull_nodes(const bsp_model *m, const bsp_hull *h, const float mins[3],
                             const float maxs[3], bsp_np_hull *out)
{
    const bsp_node *nodes = bsp_model_nodes(m);
    const bsp_plane *planes = bsp_model_planes(m);
    size_t total = (size_t)bsp_model_get_info(m).num_nodes;
    out->hull = h;
    out->count = 0;
    out->nodes = NULL;
    if (h->root < 0)
        return 0;
    out->nodes = malloc(total * sizeof *out->nodes);
    if (!out->nodes)
        return -1;
    /* preorder with child > parent: a stack of pending nodes and boxes */
    size_t sp = 0;
    bsp_np_node *stack = malloc(total * sizeof *stack);
    if (!stack)
        return -1;
    stack[sp].node = h->root;
    memcpy(stack[sp].mins, mins, sizeof stack[sp].mins);
    memcpy(stack[sp].maxs, maxs, sizeof stack[sp].maxs);
    sp++;
    while (sp > 0) {
        bsp_np_node cur = stack[--sp];
        out->nodes[out->count++] = cur;
        const bsp_node *nd = &nodes[cur.node];
        const bsp_plane *p = &planes[nd->plane];
        int axis = bsp_np_axis(p);
        for (int side = 0; side < 2; side++) {
            if (nd->child[side] < 0)
                continue;
            bsp_np_node c = cur;
            c.node = nd->child[side];
            if (axis >= 0) {
                if (side == 0 && c.mins[axis] < p->dist)
                    c.mins[axis] = p->dist;
                if (side == 1 && c.maxs[axis] > p->dist)
                    c.maxs[axis] = p->dist;
            }
            stack[sp++] = c;
        }
    }
    free(stack);
    return 0;
}

static float bsp_np_clamp(double v)
{
    if (v > BSP_MAX_COORD)
        return BSP_MAX_COORD;
    if (v < -BSP_MAX_COORD)
        return -BSP_MAX_COORD;
    return (float)v;
}

static float bsp_np_step(float v, int steps)
{
    for (; steps > 0; steps--)
        v = nextafterf(v, INFINITY);
    for (; steps < 0; steps++)
        v = nextafterf(v, -INFINITY);
    return v;
}

static void bsp_np_unit(bsp_test_rng *r, double d[3])
{
    double len;
    do {
        for (int a = 0; a < 3; a++)
            d[a] = bsp_test_rng_uniform(r, -1, 1);
        len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    } while (len < 1e-3 || len > 1);
    for (int a = 0; a < 3; a++)
        d[a] /= len;
}

/* A point within a few float steps of node n's plane, inside its box;
 * half of the time also near one or two faces of the box, which are the
 * planes of ancestors: a sweep ending there is cut by them close to its
 * end, where rounding of the walk's fractions matters most. */
static void bsp_np_on_plane(const bsp_plane *p, const bsp_np_node *n, bsp_test_rng *r, float q[3])
{
    double x[3];
    for (int a = 0; a < 3; a++) {
        x[a] = bsp_test_rng_uniform(r, n->mins[a], n->maxs[a]);
        int face = bsp_test_rng_int(r, 0, 3);
        if (face < 2)
            x[a] = bsp_np_step(face ? n->maxs[a] : n->mins[a], bsp_test_rng_int(r, -4, 4));
    }
    double off = p->normal[0] * x[0] + p->normal[1] * x[1] + p->normal[2] * x[2] - p->dist;
    for (int a = 0; a < 3; a++)
        q[a] = bsp_np_clamp(x[a] - off * p->normal[a]);
    int axis = bsp_np_axis(p);
    if (axis >= 0) {
        q[axis] = bsp_np_step(p->dist, bsp_test_rng_int(r, -6, 6));
    } else {
        for (int a = 0; a < 3; a++)
            q[a] = bsp_np_step(q[a], bsp_test_rng_int(r, -3, 3));
    }
    for (int a = 0; a < 3; a++)
        q[a] = bsp_np_clamp(q[a]);
}

static int bsp_np_blocks(int contents)
{
    return (BSP_BLOCK_DEFAULT & BSP_CONTENTS_BIT(contents)) != 0;
}

static int bsp_np_trace_ok(const bsp_model *m, const bsp_hull *h, const float s[3], const float e[3],
                           bsp_nearplane_stats *st)
{
    bsp_trace tr = bsp_trace_line(m, h, s, e);
    st->traces++;
    if (tr.status != BSP_OK)
        return 0;
    int ss = bsp_np_blocks(bsp_point_contents(m, h, s));
    if (tr.start_solid != ss)
        return 0;
    st->start_solid += (uint64_t)ss;
    if (tr.all_solid)
        return tr.fraction == 0.0f && memcmp(tr.end, s, sizeof tr.end) == 0 &&
               bsp_np_blocks(bsp_point_contents(m, h, e));
    if (tr.fraction == 1.0f)
        return memcmp(tr.end, e, sizeof tr.end) == 0 && !bsp_np_blocks(bsp_point_contents(m, h, e));
    st->hits++;
    if (!(tr.fraction >= 0.0f && tr.fraction < 1.0f))
        return 0;
    if (tr.start_solid && tr.fraction == 0.0f && memcmp(tr.end, s, sizeof tr.end) == 0)
        return 1; /* the documented case: no free point after leaving the start */
    return !bsp_np_blocks(bsp_point_contents(m, h, tr.end));
}

static int bsp_np_move_ok(const bsp_model *m, const bsp_hull *h, const float s[3], const float e[3],
                          int bounce, bsp_nearplane_stats *st)
{
    if (bsp_np_blocks(bsp_point_contents(m, h, s)))
        return 1;
    float vel[3] = {e[0] - s[0], e[1] - s[1], e[2] - s[2]};
    bsp_move_options o = bsp_default_move_options();
    o.restitution = bounce ? 1.0f : 0.0f;
    bsp_move_result r = bsp_move(m, h, s, vel, 1.0f, &o);
    st->moves++;
    if (r.status != BSP_OK && r.status != BSP_ERR_RANGE)
        return 0;
    return !r.start_solid && !bsp_np_blocks(bsp_point_contents(m, h, r.end));
}

int bsp_nearplane_run(const bsp_model *m, uint64_t seed, uint64_t n, bsp_nearplane_stats *st)
{
    bsp_model_info info = bsp_model_get_info(m);
    float mins[3], maxs[3];
    if (bsp_model_submodel_bounds(m, 0, mins, maxs) != BSP_OK)
        return -1;
    for (int a = 0; a < 3; a++) {
        mins[a] -= 128;
        maxs[a] += 128;
    }
    bsp_np_hull hulls[BSP_MAX_HULLS];
    int nh = 0, failed = 0;
    for (int k = 0; k < info.num_hulls && k < BSP_MAX_HULLS; k++) {
        const bsp_hull *h = bsp_model_hull(m, 0, k);
        if (bsp_np_hull_nodes(m, h, mins, maxs, &hulls[nh]) != 0)
            failed = 1;
        if (hulls[nh].count > 0 || failed)
            nh++;
    }
    const bsp_plane *planes = bsp_model_planes(m);
    const bsp_node *nodes = bsp_model_nodes(m);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    for (uint64_t i = 0; i < n && nh > 0 && !failed; i++) {
        bsp_np_hull *hh = &hulls[i % (uint64_t)nh];
        const bsp_np_node *nd = &hh->nodes[(i / (uint64_t)nh) % hh->count];
        const bsp_plane *p = &planes[nodes[nd->node].plane];
        float q[3], o[3];
        bsp_np_on_plane(p, nd, &r, q);
        double dir[3];
        bsp_np_unit(&r, dir);
        if (bsp_test_rng_int(&r, 0, 7) == 0) {
            /* nearly along the plane: both ends close to it */
            double along = dir[0] * p->normal[0] + dir[1] * p->normal[1] + dir[2] * p->normal[2];
            double tilt = ldexp(bsp_test_rng_uniform(&r, -1, 1), -bsp_test_rng_int(&r, 4, 30));
            for (int a = 0; a < 3; a++)
                dir[a] += (tilt - along) * p->normal[a];
        }
        /* near: 1/256..128 units; far: 128..~185,000 units (clamped to the
         * coordinate limit) */
        double len = bsp_test_rng_int(&r, 0, 1) ? exp2(bsp_test_rng_uniform(&r, -8, 7))
                                                : exp2(bsp_test_rng_uniform(&r, 7, 17.5));
        for (int a = 0; a < 3; a++)
            o[a] = bsp_np_clamp(q[a] + len * dir[a]);
        int aimed = bsp_test_rng_int(&r, 0, 3) != 0; /* end on the plane, else the start */
        const float *s = aimed ? o : q, *e = aimed ? q : o;
        int ok = bsp_np_trace_ok(m, hh->hull, s, e, st);
        if (ok && i % 8 == 0)
            ok = bsp_np_move_ok(m, hh->hull, s, e, (int)(i / 8) & 1, st);
        if (!ok) {
            if (st->violations == 0) {
                st->first_bad = i;
                memcpy(st->bad_start, s, sizeof st->bad_start);
                memcpy(st->bad_end, e, sizeof st->bad_end);
                st->bad_hull = (int)(i % (uint64_t)nh);
            }
            st->violations++;
        }
    }
    for (int k = 0; k < nh; k++)
        free(hulls[k].nodes);
    return failed ? -1 : 0;
}

/* ---- the generated terrain ------------------------------------------------- */

/* The terrain's text goes into one buffer sized for it in advance (each
 * side line is at most BSP_NP_SIDE_CHARS); overflowing it is a bug here,
 * reported as failure. */
typedef struct bsp_np_text {
    char *buf;
    size_t len, cap;
    int failed;
} bsp_np_text;

#define BSP_NP_SIDE_CHARS 320

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static void bsp_np_printf(bsp_np_text *t, const char *fmt, ...)
{
    if (t->failed)
        return;
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(t->buf + t->len, t->cap - t->len, fmt, ap);
    va_end(ap);
    if (k < 0 || (size_t)k >= t->cap - t->len)
        t->failed = 1;
    else
        t->len += (size_t)k;
}

static void bsp_np_side(bsp_np_text *t, const double p0[3], const double p1[3], const double p2[3])
{
    bsp_np_printf(t, "( %.17g %.17g %.17g ) ( %.17g %.17g %.17g ) ( %.17g %.17g %.17g ) ground1_6 0 0 0 1 1\n",
                  p0[0], p0[1], p0[2], p1[0], p1[1], p1[2], p2[0], p2[1], p2[2]);
}

/* One triangular prism under the terrain: a, b, c counter-clockwise seen
 * from above (their z the surface), down to z = floor. Side points follow
 * qbsp: normal = cross(p0 - p1, p2 - p1), out of the brush. */
static void bsp_np_prism(bsp_np_text *t, const double a[3], const double b[3], const double c[3],
                         double floor_z)
{
    const double *v[3] = {a, b, c};
    bsp_np_printf(t, "{\n");
    bsp_np_side(t, b, a, c);
    double fa[3] = {a[0], a[1], floor_z}, fb[3] = {b[0], b[1], floor_z}, fc[3] = {c[0], c[1], floor_z};
    bsp_np_side(t, fc, fa, fb);
    for (int k = 0; k < 3; k++) {
        const double *p = v[k], *q = v[(k + 1) % 3];
        double fp[3] = {p[0], p[1], floor_z}, fq[3] = {q[0], q[1], floor_z};
        double up[3] = {p[0], p[1], floor_z + 64};
        bsp_np_side(t, fq, fp, up);
    }
    bsp_np_printf(t, "}\n");
}

/* A heightfield of GRID x GRID cells of 128 units, each cell two prisms
 * (the way Quake 3 terrain converts to brushes), heights a seeded sum of
 * waves with slopes up to about 60 degrees, side points of three
 * decimals. */
#define BSP_NP_GRID 24
#define BSP_NP_CELL 128.0

char *bsp_nearplane_level(uint64_t seed, size_t *len)
{
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    double amp[4], fx[4], fy[4], ph[4];
    for (int k = 0; k < 4; k++) {
        amp[k] = bsp_test_rng_uniform(&r, 16, 96);
        fx[k] = bsp_test_rng_uniform(&r, -0.6, 0.6);
        fy[k] = bsp_test_rng_uniform(&r, -0.6, 0.6);
        ph[k] = bsp_test_rng_uniform(&r, 0, 6.283185307179586);
    }
    double hgt[BSP_NP_GRID + 1][BSP_NP_GRID + 1];
    for (int i = 0; i <= BSP_NP_GRID; i++)
        for (int j = 0; j <= BSP_NP_GRID; j++) {
            double z = 0;
            for (int k = 0; k < 4; k++)
                z += amp[k] * sin(fx[k] * i + fy[k] * j + ph[k]);
            /* three decimals, as converted terrain carries */
            hgt[i][j] = round(z * 1000.0) / 1000.0;
        }
    size_t cap = 512 + (size_t)BSP_NP_GRID * BSP_NP_GRID * 2 * (5 * BSP_NP_SIDE_CHARS + 8);
    bsp_np_text t = {malloc(cap), 0, cap, 0};
    if (!t.buf)
        return NULL;
    bsp_np_printf(&t, "// bsphull near-plane soak terrain, seed %llu\n{\n\"classname\" \"worldspawn\"\n",
                  (unsigned long long)seed);
    const double half = BSP_NP_GRID * BSP_NP_CELL / 2;
    const double floor_z = -512;
    for (int i = 0; i < BSP_NP_GRID; i++)
        for (int j = 0; j < BSP_NP_GRID; j++) {
            double x0 = i * BSP_NP_CELL - half, y0 = j * BSP_NP_CELL - half;
            double p00[3] = {x0, y0, hgt[i][j]};
            double p10[3] = {x0 + BSP_NP_CELL, y0, hgt[i + 1][j]};
            double p01[3] = {x0, y0 + BSP_NP_CELL, hgt[i][j + 1]};
            double p11[3] = {x0 + BSP_NP_CELL, y0 + BSP_NP_CELL, hgt[i + 1][j + 1]};
            if ((i + j) & 1) {
                bsp_np_prism(&t, p00, p10, p11, floor_z);
                bsp_np_prism(&t, p00, p11, p01, floor_z);
            } else {
                bsp_np_prism(&t, p00, p10, p01, floor_z);
                bsp_np_prism(&t, p10, p11, p01, floor_z);
            }
        }
    bsp_np_printf(&t, "}\n");
    if (t.failed) {
        free(t.buf);
        return NULL;
    }
    if (len)
        *len = t.len;
    return t.buf;
}
