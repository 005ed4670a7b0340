/* hullfaces.h. A depth-first walk with an explicit stack (the library's
 * rule, kept here too) that skips the side of a node the region does not
 * reach; windings in doubles, clipped Sutherland-Hodgman style. */
#include "hullfaces.h"

#include "render.h"

#include <math.h>
#include <string.h>

#define MAX_WINDING 64
#define BIG 65536.0

/* A half-space n.x <= d. */
typedef struct half {
    double n[3], d;
} half;

typedef struct winding {
    int n;
    double p[MAX_WINDING][3];
} winding;

static void base_winding(const half *h, winding *w)
{
    /* two axes in the plane, from the axis least along the normal */
    int a = 0;
    for (int q = 1; q < 3; q++)
        if (fabs(h->n[q]) < fabs(h->n[a]))
            a = q;
    double up[3] = {0, 0, 0}, u[3], v[3], o[3];
    up[a] = 1;
    double k = up[0] * h->n[0] + up[1] * h->n[1] + up[2] * h->n[2];
    for (int q = 0; q < 3; q++)
        u[q] = up[q] - k * h->n[q];
    double l = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (int q = 0; q < 3; q++)
        u[q] /= l;
    v[0] = h->n[1] * u[2] - h->n[2] * u[1];
    v[1] = h->n[2] * u[0] - h->n[0] * u[2];
    v[2] = h->n[0] * u[1] - h->n[1] * u[0];
    for (int q = 0; q < 3; q++)
        o[q] = h->n[q] * h->d;
    /* counter-clockwise seen from the side n points to */
    static const double sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
    w->n = 4;
    for (int i = 0; i < 4; i++)
        for (int q = 0; q < 3; q++)
            w->p[i][q] = o[q] + BIG * (sx[i] * u[q] + sy[i] * v[q]);
    /* u x v = n gives counter-clockwise around n */
}

/* Keeps the part of w with n.x <= d. */
static void clip(winding *w, const half *h)
{
    winding out;
    out.n = 0;
    for (int i = 0; i < w->n; i++) {
        const double *a = w->p[i], *b = w->p[(i + 1) % w->n];
        double da = a[0] * h->n[0] + a[1] * h->n[1] + a[2] * h->n[2] - h->d;
        double db = b[0] * h->n[0] + b[1] * h->n[1] + b[2] * h->n[2] - h->d;
        if (da <= 0 && out.n < MAX_WINDING)
            memcpy(out.p[out.n++], a, sizeof out.p[0]);
        if ((da < 0 && db > 0) || (da > 0 && db < 0)) {
            double t = da / (da - db);
            if (out.n < MAX_WINDING) {
                for (int q = 0; q < 3; q++)
                    out.p[out.n][q] = a[q] + t * (b[q] - a[q]);
                out.n++;
            }
        }
    }
    *w = out;
}

/* The sides of one solid leaf bounded by hs[0..n) (the last six the region). */
static void leaf_faces(const bsp_model *m, const bsp_hull *hull, const half *hs, int n, int path, hullfaces *out)
{
    for (int i = 0; i < path; i++) {
        winding w;
        base_winding(&hs[i], &w);
        for (int j = 0; j < n && w.n >= 3; j++)
            if (j != i)
                clip(&w, &hs[j]);
        if (w.n < 3)
            continue;
        /* only a side with free space in front is a face of the hull */
        double c[3] = {0, 0, 0};
        for (int k = 0; k < w.n; k++)
            for (int q = 0; q < 3; q++)
                c[q] += w.p[k][q] / w.n;
        float probe[3];
        for (int q = 0; q < 3; q++)
            probe[q] = (float)(c[q] + 0.25 * hs[i].n[q]);
        if (bsp_point_contents(m, hull, probe) == BSP_CONTENTS_SOLID)
            continue;
        if (out->num_faces == HULLFACES_MAX || out->num_verts + w.n > HULLFACES_MAX_VERTS) {
            out->truncated = 1;
            return;
        }
        int f = out->num_faces++;
        out->first[f] = out->num_verts;
        out->count[f] = w.n;
        for (int q = 0; q < 3; q++)
            out->normal[f][q] = (float)hs[i].n[q];
        for (int k = 0; k < w.n; k++)
            for (int q = 0; q < 3; q++)
                out->verts[out->num_verts + k][q] = (float)w.p[k][q];
        out->num_verts += w.n;
    }
}

int hullfaces_build(const bsp_model *m, const bsp_hull *h, const float rmin[3], const float rmax[3],
                    hullfaces *out)
{
    if (!m || !h || !rmin || !rmax || !out)
        return BSP_ERR_ARGUMENT;
    out->num_faces = out->num_verts = out->truncated = 0;
    const bsp_node *nodes = bsp_model_nodes(m);
    const bsp_plane *planes = bsp_model_planes(m);
    /* the path's half-spaces, then the region's six */
    half hs[BSP_MAX_DEPTH + 6];
    struct {
        int32_t child;
        int depth;
    } stack[BSP_MAX_DEPTH + 2];
    half side_of[BSP_MAX_DEPTH + 2];
    int sp = 0;
    stack[sp].child = h->root;
    stack[sp].depth = 0;
    sp++;
    while (sp > 0) {
        sp--;
        int32_t c = stack[sp].child;
        int depth = stack[sp].depth;
        if (depth > 0)
            hs[depth - 1] = side_of[sp];
        if (c < 0) {
            if (c != BSP_CONTENTS_SOLID)
                continue;
            for (int q = 0; q < 3; q++) {
                half *hi = &hs[depth + 2 * q], *lo = &hs[depth + 2 * q + 1];
                memset(hi, 0, sizeof *hi);
                memset(lo, 0, sizeof *lo);
                hi->n[q] = 1, hi->d = rmax[q];
                lo->n[q] = -1, lo->d = -rmin[q];
            }
            leaf_faces(m, h, hs, depth + 6, depth, out);
            continue;
        }
        if (depth >= BSP_MAX_DEPTH)
            continue;
        const bsp_plane *p = &planes[nodes[c].plane];
        /* the region's support on each side of the plane */
        double lo = -p->dist, hi = -p->dist;
        for (int q = 0; q < 3; q++) {
            lo += p->normal[q] * (p->normal[q] > 0 ? rmin[q] : rmax[q]);
            hi += p->normal[q] * (p->normal[q] > 0 ? rmax[q] : rmin[q]);
        }
        for (int s = 1; s >= 0; s--) {
            /* front (s 0) keeps n.x >= d, that is -n.x <= -d */
            if ((s == 0 && hi < 0) || (s == 1 && lo >= 0))
                continue;
            half e;
            for (int q = 0; q < 3; q++)
                e.n[q] = s == 0 ? -p->normal[q] : p->normal[q];
            e.d = s == 0 ? -p->dist : p->dist;
            stack[sp].child = nodes[c].child[s];
            stack[sp].depth = depth + 1;
            side_of[sp] = e;
            sp++;
        }
    }
    return BSP_OK;
}

void hullfaces_draw(const hullfaces *f, const float rgba[4])
{
    for (int i = 0; i < f->num_faces; i++)
        render_polygon(&f->verts[f->first[i]][0], f->count[i], f->normal[i], rgba);
}
