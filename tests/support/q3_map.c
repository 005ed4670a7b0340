/* Quake 3 levels as .map text for brute force (q3_map.h). */
#include "q3_map.h"

#include "bsphull.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct bsp_q3_text {
    char *t;
    size_t n, cap;
    int failed;
} bsp_q3_text;

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static void bsp_q3_put(bsp_q3_text *x, const char *fmt, ...)
{
    for (;;) {
        if (x->failed)
            return;
        va_list ap;
        va_start(ap, fmt);
        int k = vsnprintf(x->t + x->n, x->cap - x->n, fmt, ap);
        va_end(ap);
        if (k >= 0 && (size_t)k < x->cap - x->n) {
            x->n += (size_t)k;
            return;
        }
        char *t = realloc(x->t, x->cap * 2);
        if (!t) {
            x->failed = 1;
            return;
        }
        x->t = t;
        x->cap *= 2;
    }
}

static void bsp_q3_put_point(bsp_q3_text *x, const double p[3])
{
    bsp_q3_put(x, "( %.17g %.17g %.17g ) ", p[0], p[1], p[2]);
}

static const char *bsp_q3_texture(int cls)
{
    switch (cls) {
    case BSP_CONTENTS_WATER: return "*water";
    case BSP_CONTENTS_SLIME: return "*slime";
    case BSP_CONTENTS_LAVA: return "*lava";
    case BSP_CONTENTS_SOLID: return "q3solid";
    default: return "clip";
    }
}

static void bsp_q3_put_brush(bsp_q3_text *x, const bsp_q3_bsp *q, const bsp_q3_brush *b, const char *tex)
{
    bsp_q3_put(x, "{\n");
    for (int32_t k = 0; k < b->num_sides; k++) {
        const bsp_q3_plane *pl = &q->planes[q->sides[b->first_side + k].plane];
        double nv[3] = {pl->normal[0], pl->normal[1], pl->normal[2]};
        double l = sqrt(nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]);
        for (int j = 0; j < 3; j++)
            nv[j] /= l;
        int ax = 0;
        for (int j = 1; j < 3; j++)
            if (fabs(nv[j]) < fabs(nv[ax]))
                ax = j;
        double e[3] = {0, 0, 0}, u[3], v[3], p[3][3];
        e[ax] = 1;
        u[0] = nv[1] * e[2] - nv[2] * e[1];
        u[1] = nv[2] * e[0] - nv[0] * e[2];
        u[2] = nv[0] * e[1] - nv[1] * e[0];
        l = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        for (int j = 0; j < 3; j++)
            u[j] /= l;
        v[0] = nv[1] * u[2] - nv[2] * u[1];
        v[1] = nv[2] * u[0] - nv[0] * u[2];
        v[2] = nv[0] * u[1] - nv[1] * u[0];
        for (int j = 0; j < 3; j++) {
            p[1][j] = nv[j] * pl->dist;
            p[0][j] = p[1][j] + 128 * u[j];
            p[2][j] = p[1][j] + 128 * v[j];
        }
        for (int j = 0; j < 3; j++)
            bsp_q3_put_point(x, p[j]);
        bsp_q3_put(x, "%s 0 0 0 1 1\n", tex);
    }
    bsp_q3_put(x, "}\n");
}

/* The prism of triangle t: qbsp's plane of points (p0, p1, p2) has the
 * normal (p0 - p1) x (p2 - p1), out of the brush. */
static void bsp_q3_put_facet(bsp_q3_text *x, const double t[3][3], const char *tex)
{
    double e1[3], e2[3], n[3], top[3][3], bot[3][3];
    for (int k = 0; k < 3; k++) {
        e1[k] = t[1][k] - t[0][k];
        e2[k] = t[2][k] - t[0][k];
    }
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(l > 0.02)) /* as the reader: facets below 0.01 square units are left out */
        return;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) {
            top[i][k] = t[i][k] + BSP_Q3_PATCH_HALF_THICKNESS * n[k] / l;
            bot[i][k] = t[i][k] - BSP_Q3_PATCH_HALF_THICKNESS * n[k] / l;
        }
    bsp_q3_put(x, "{\n");
    bsp_q3_put_point(x, top[2]);
    bsp_q3_put_point(x, top[1]);
    bsp_q3_put_point(x, top[0]);
    bsp_q3_put(x, "%s 0 0 0 1 1\n", tex);
    bsp_q3_put_point(x, bot[0]);
    bsp_q3_put_point(x, bot[1]);
    bsp_q3_put_point(x, bot[2]);
    bsp_q3_put(x, "%s 0 0 0 1 1\n", tex);
    for (int e = 0; e < 3; e++) {
        /* (top[e] - top[e + 1]) x (bot[e + 1] - top[e + 1]) = 2 h (d x n)
         * for the edge direction d: out of the prism, the corners running
         * counter-clockwise about n */
        bsp_q3_put_point(x, top[e]);
        bsp_q3_put_point(x, top[(e + 1) % 3]);
        bsp_q3_put_point(x, bot[(e + 1) % 3]);
        bsp_q3_put(x, "%s 0 0 0 1 1\n", tex);
    }
    bsp_q3_put(x, "}\n");
}

/* Model m's colliding brushes and facets, as brushes of the open entity. */
static void bsp_q3_put_model(bsp_q3_text *x, const bsp_q3_bsp *q, size_t mi, int patches, double tolerance,
                             bsp_q3_map_counts *counts)
{
    const bsp_q3_model *m = &q->models[mi];
    for (int32_t i = 0; i < m->num_brushes; i++) {
        const bsp_q3_brush *b = &q->brushes[m->first_brush + i];
        int cls = bsp_q3_contents_class(q->shaders[b->shader].content_flags);
        if (cls == BSP_CONTENTS_EMPTY)
            continue;
        bsp_q3_put_brush(x, q, b, bsp_q3_texture(cls));
        counts->brushes++;
    }
    double (*tris)[3][3] = NULL;
    size_t max = 0;
    for (int32_t i = 0; patches && i < m->num_surfaces && !x->failed; i++) {
        size_t si = (size_t)(m->first_surface + i);
        const bsp_q3_surface *s = &q->surfaces[si];
        int cls = bsp_q3_contents_class(q->shaders[s->shader].content_flags);
        if (s->type != BSP_Q3_SURFACE_PATCH || cls == BSP_CONTENTS_EMPTY)
            continue;
        size_t nt = bsp_q3_patch_facets(q, si, tolerance, tris, max);
        if (nt > max) {
            free(tris);
            max = nt;
            if (!(tris = malloc(max * sizeof *tris))) {
                x->failed = 1;
                break;
            }
            bsp_q3_patch_facets(q, si, tolerance, tris, max);
        }
        counts->patches++;
        for (size_t t = 0; t < nt; t++) {
            bsp_q3_put_facet(x, (const double(*)[3])tris[t], bsp_q3_texture(cls));
            counts->facets++;
        }
    }
    free(tris);
}

static char *bsp_q3_as_map(const bsp_q3_bsp *q, int all, int patches, double tolerance, size_t *len, int *sub_of,
                           int *num_subs, bsp_q3_map_counts *counts)
{
    bsp_q3_text x = {malloc(1 << 16), 0, 1 << 16, 0};
    if (!x.t)
        return NULL;
    memset(counts, 0, sizeof *counts);
    if (num_subs)
        *num_subs = 0;
    for (size_t mi = 0; mi < (all ? q->num_models : 1); mi++) {
        size_t before = x.n;
        bsp_q3_map_counts mc = *counts;
        bsp_q3_put(&x, "{\n\"classname\" \"%s\"\n", mi == 0 ? "worldspawn" : "func_wall");
        bsp_q3_put_model(&x, q, mi, patches, tolerance, counts);
        if (mi > 0 && counts->brushes == mc.brushes && counts->facets == mc.facets) {
            x.n = before; /* nothing collides: no entity */
            continue;
        }
        bsp_q3_put(&x, "}\n");
        if (mi > 0)
            sub_of[(*num_subs)++] = (int)mi;
    }
    if (x.failed) {
        free(x.t);
        return NULL;
    }
    *len = x.n;
    return x.t;
}

char *bsp_q3_world_as_map(const bsp_q3_bsp *q, int patches, double tolerance, size_t *len,
                          bsp_q3_map_counts *counts)
{
    return bsp_q3_as_map(q, 0, patches, tolerance, len, NULL, NULL, counts);
}

char *bsp_q3_models_as_map(const bsp_q3_bsp *q, int patches, double tolerance, size_t *len, int *sub_of,
                           int *num_subs, bsp_q3_map_counts *counts)
{
    return bsp_q3_as_map(q, 1, patches, tolerance, len, sub_of, num_subs, counts);
}
