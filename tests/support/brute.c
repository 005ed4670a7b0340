/* Brute force over brushes; see brute.h. */
#include "brute.h"

#include "bsphull.h"
#include "map.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define BRUTE_CLIP (-100)
#define BRUTE_LIMIT 131072.0

static double brute_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void brute_cross(const double a[3], const double b[3], double o[3])
{
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    o[0] = x;
    o[1] = y;
    o[2] = z;
}

/* qbsp's plane from three points, then the snapping rules. 0 or -1. */
static int brute_plane(const double p[3][3], double out[4])
{
    double t1[3], t2[3], n[3];
    for (int k = 0; k < 3; k++) {
        if (!isfinite(p[0][k]) || !isfinite(p[1][k]) || !isfinite(p[2][k]))
            return -1;
        t1[k] = p[0][k] - p[1][k];
        t2[k] = p[2][k] - p[1][k];
    }
    brute_cross(t1, t2, n);
    double len = sqrt(brute_dot(n, n));
    if (!(len > 1e-12 * sqrt(brute_dot(t1, t1) * brute_dot(t2, t2))))
        return -1;
    for (int k = 0; k < 3; k++)
        n[k] /= len;
    double d = brute_dot(n, p[1]);
    for (int a = 0; a < 3; a++) {
        double e[3] = {0, 0, 0};
        e[a] = n[a] > 0 ? 1 : -1;
        double dx = n[0] - e[0], dy = n[1] - e[1], dz = n[2] - e[2];
        if (sqrt(dx * dx + dy * dy + dz * dz) < 1e-5) {
            memcpy(n, e, sizeof e);
            break;
        }
    }
    double r = nearbyint(d);
    if (fabs(d - r) < 1e-4)
        d = r;
    out[0] = n[0];
    out[1] = n[1];
    out[2] = n[2];
    out[3] = d;
    return 0;
}

static int brute_prefix(const char *s, const char *prefix)
{
    for (; *prefix; s++, prefix++)
        if (tolower((unsigned char)*s) != *prefix)
            return 0;
    return 1;
}

#define BRUTE_NONE (-101) /* hint, hintskip, origin: no collision */
#define BRUTE_HINT (-102)

static int brute_texture(const char *t)
{
    if ((brute_prefix(t, "hint") && t[4] == '\0') || (brute_prefix(t, "hintskip") && t[8] == '\0'))
        return BRUTE_HINT;
    if (brute_prefix(t, "origin") && t[6] == '\0')
        return BRUTE_NONE;
    if (t[0] == '*')
        return brute_prefix(t + 1, "slime") ? BSP_CONTENTS_SLIME
               : brute_prefix(t + 1, "lava") ? BSP_CONTENTS_LAVA
                                             : BSP_CONTENTS_WATER;
    if (brute_prefix(t, "sky"))
        return BSP_CONTENTS_SKY;
    if (brute_prefix(t, "clip") && t[4] == '\0')
        return BRUTE_CLIP;
    return BSP_CONTENTS_SOLID;
}

static int brute_strength(int c)
{
    static const int s[6] = {0, 5, 2, 3, 4, 1}; /* empty solid water slime lava sky */
    return (c <= -1 && c >= -6) ? s[-1 - c] : 0;
}

/* The polytope of n planes, or -1 when the brush is dropped. Two sides
 * count as one plane with normals within 1e-6 per component and distances
 * within 1e-3 (the compiler's plane pool, whose distance tolerance is its
 * thick plane). */
static int brute_polytope(bsp_brute_brush *br)
{
    /* A plane equal to an earlier one is dropped (qbsp's duplicate plane). */
    int n = 0;
    for (int i = 0; i < br->num_planes; i++) {
        int dup = 0;
        for (int j = 0; j < n && !dup; j++)
            dup = fabs(br->planes[i][0] - br->planes[j][0]) <= 1e-6 &&
                  fabs(br->planes[i][1] - br->planes[j][1]) <= 1e-6 &&
                  fabs(br->planes[i][2] - br->planes[j][2]) <= 1e-6 &&
                  fabs(br->planes[i][3] - br->planes[j][3]) <= 1e-3;
        if (!dup)
            memmove(br->planes[n++], br->planes[i], sizeof br->planes[i]);
    }
    br->num_planes = n;
    /* Vertices: every triple, kept when inside all the planes. */
    size_t cap = 16;
    int nv = 0;
    double(*v)[3] = malloc(cap * sizeof *v);
    if (!v)
        return -1;
    for (int a = 0; a < n; a++)
        for (int b = a + 1; b < n; b++)
            for (int c = b + 1; c < n; c++) {
                const double *pa = br->planes[a], *pb = br->planes[b], *pc = br->planes[c];
                double bc[3], ca[3], ab[3];
                brute_cross(pb, pc, bc);
                brute_cross(pc, pa, ca);
                brute_cross(pa, pb, ab);
                double det = brute_dot(pa, bc);
                if (fabs(det) < 1e-9)
                    continue;
                double x[3];
                for (int k = 0; k < 3; k++)
                    x[k] = (pa[3] * bc[k] + pb[3] * ca[k] + pc[3] * ab[k]) / det;
                int inside = 1;
                for (int i = 0; i < n && inside; i++)
                    inside = brute_dot(br->planes[i], x) - br->planes[i][3] <= 1e-5;
                if (!inside)
                    continue;
                int dup = 0;
                for (int i = 0; i < nv && !dup; i++)
                    dup = fabs(v[i][0] - x[0]) <= 1e-6 && fabs(v[i][1] - x[1]) <= 1e-6 && fabs(v[i][2] - x[2]) <= 1e-6;
                if (dup)
                    continue;
                if ((size_t)nv == cap) {
                    double(*nvp)[3] = realloc(v, 2 * cap * sizeof *v);
                    if (!nvp) {
                        free(v);
                        return -1;
                    }
                    v = nvp;
                    cap *= 2;
                }
                memcpy(v[nv++], x, sizeof x);
            }
    br->vertices = v;
    br->num_vertices = nv;
    if (nv < 4)
        return -1;
    for (int k = 0; k < 3; k++) {
        br->mins[k] = HUGE_VAL;
        br->maxs[k] = -HUGE_VAL;
    }
    for (int i = 0; i < nv; i++)
        for (int k = 0; k < 3; k++) {
            if (fabs(v[i][k]) > BRUTE_LIMIT)
                return -1;
            br->mins[k] = fmin(br->mins[k], v[i][k]);
            br->maxs[k] = fmax(br->maxs[k], v[i][k]);
        }
    for (int i = 0; i < n; i++) {
        double depth = 0;
        for (int j = 0; j < nv; j++)
            depth = fmax(depth, br->planes[i][3] - brute_dot(br->planes[i], v[j]));
        if (depth < 1e-3)
            return -1;
    }
    /* Edges: vertex pairs on two planes that are not parallel. */
    int *on = malloc((size_t)nv * (size_t)n * sizeof *on);
    br->edges = malloc(((size_t)nv * (size_t)nv / 2 + 1) * sizeof *br->edges);
    if (!on || !br->edges) {
        free(on);
        return -1;
    }
    for (int i = 0; i < nv; i++)
        for (int j = 0; j < n; j++)
            on[i * n + j] = fabs(brute_dot(br->planes[j], v[i]) - br->planes[j][3]) <= 1e-5;
    for (int a = 0; a < nv; a++)
        for (int b = a + 1; b < nv; b++) {
            int first = -1, edge = 0;
            for (int j = 0; j < n && !edge; j++) {
                if (!on[a * n + j] || !on[b * n + j])
                    continue;
                if (first < 0) {
                    first = j;
                } else {
                    double c[3];
                    brute_cross(br->planes[first], br->planes[j], c);
                    edge = brute_dot(c, c) > 1e-12;
                }
            }
            if (edge) {
                br->edges[br->num_edges][0] = a;
                br->edges[br->num_edges][1] = b;
                br->num_edges++;
            }
        }
    free(on);
    return 0;
}

static void brute_brush_release(bsp_brute_brush *br)
{
    free(br->planes);
    free(br->vertices);
    free(br->edges);
    memset(br, 0, sizeof *br);
}

void bsp_brute_free(bsp_brute *b)
{
    if (!b)
        return;
    for (int i = 0; i < b->num_brushes; i++)
        brute_brush_release(&b->brushes[i]);
    free(b->brushes);
    free(b->dropped_lines);
    free(b);
}

/* A brush entity's origin: the centre of the vertex bounds of its first
 * brush whose first non-hint side is "origin" (0 for the world and without
 * one). */
static void brute_origin(const bsp_map *map, int entity, double origin[3])
{
    origin[0] = origin[1] = origin[2] = 0;
    if (entity < 0 || map->entities[entity].submodel < 1)
        return;
    for (int i = 0; i < map->num_brushes; i++) {
        const bsp_map_brush *mb = &map->brushes[i];
        if (mb->entity != entity)
            continue;
        int cls = BRUTE_HINT;
        for (int s = 0; s < mb->num_sides && cls == BRUTE_HINT; s++)
            cls = brute_texture(map->sides[mb->first_side + s].texture);
        if (cls != BRUTE_NONE || mb->num_sides < 4)
            continue;
        bsp_brute_brush br;
        memset(&br, 0, sizeof br);
        br.planes = malloc((size_t)mb->num_sides * sizeof *br.planes);
        int ok = br.planes != NULL;
        for (int s = 0; s < mb->num_sides && ok; s++) {
            ok = brute_plane((const double(*)[3])map->sides[mb->first_side + s].points, br.planes[s]) == 0;
            br.num_planes = s + 1;
        }
        ok = ok && brute_polytope(&br) == 0;
        if (ok)
            for (int k = 0; k < 3; k++)
                origin[k] = 0.5 * (br.mins[k] + br.maxs[k]);
        brute_brush_release(&br);
        if (ok)
            return;
    }
}

bsp_brute *bsp_brute_create(const char *text, size_t len)
{
    bsp_map map;
    bsp_error err;
    if (bsp_map_parse(text, len, &map, &err) != BSP_OK)
        return NULL;
    bsp_brute *b = calloc(1, sizeof *b);
    size_t nb = map.num_brushes > 0 ? (size_t)map.num_brushes : 1;
    if (b) {
        b->brushes = calloc(nb, sizeof *b->brushes);
        b->dropped_lines = calloc(nb, sizeof *b->dropped_lines);
    }
    if (!b || !b->brushes || !b->dropped_lines) {
        if (b) {
            free(b->brushes);
            free(b->dropped_lines);
        }
        free(b);
        bsp_map_free(&map);
        return NULL;
    }
    b->num_submodels = map.num_submodels;
    for (int i = 0; i < map.num_brushes; i++) {
        const bsp_map_brush *mb = &map.brushes[i];
        int sub = map.entities[mb->entity].submodel;
        if (sub < 0)
            continue;
        bsp_brute_brush *br = &b->brushes[b->num_brushes];
        memset(br, 0, sizeof *br);
        br->submodel = sub;
        br->line = mb->line;
        /* ericw-tools: the first side that is not hint/hintskip decides */
        int cls = BRUTE_HINT;
        for (int s = 0; s < mb->num_sides && cls == BRUTE_HINT; s++)
            cls = brute_texture(map.sides[mb->first_side + s].texture);
        double origin[3];
        brute_origin(&map, mb->entity, origin);
        br->point_contents = cls == BRUTE_CLIP ? BSP_CONTENTS_EMPTY : cls;
        br->box_contents = (cls == BSP_CONTENTS_SOLID || cls == BSP_CONTENTS_SKY || cls == BRUTE_CLIP)
                               ? BSP_CONTENTS_SOLID
                               : BSP_CONTENTS_EMPTY;
        br->planes = malloc((size_t)(mb->num_sides > 0 ? mb->num_sides : 1) * sizeof *br->planes);
        int ok = br->planes != NULL;
        for (int s = 0; s < mb->num_sides && ok; s++) {
            ok = brute_plane((const double(*)[3])map.sides[mb->first_side + s].points, br->planes[s]) == 0;
            br->num_planes = s + 1;
            if (ok)
                br->planes[s][3] -= brute_dot(br->planes[s], origin);
        }
        if (ok && brute_polytope(br) == 0) {
            if (cls == BRUTE_HINT || cls == BRUTE_NONE)
                brute_brush_release(br); /* no collision, but not dropped */
            else
                b->num_brushes++;
        } else {
            brute_brush_release(br);
            b->dropped_lines[b->num_dropped++] = mb->line;
        }
    }
    bsp_map_free(&map);
    return b;
}

static int brute_is_point(const double mins[3], const double maxs[3])
{
    return mins[0] == 0 && mins[1] == 0 && mins[2] == 0 && maxs[0] == 0 && maxs[1] == 0 && maxs[2] == 0;
}

/* Separation of the box [p+mins, p+maxs] and the brush along unit axis n
 * (> 0 apart). */
static double brute_axis_sep(const bsp_brute_brush *br, const double mins[3], const double maxs[3],
                             const double p[3], const double n[3])
{
    double bmin = HUGE_VAL, bmax = -HUGE_VAL;
    for (int i = 0; i < br->num_vertices; i++) {
        double d = brute_dot(br->vertices[i], n);
        bmin = fmin(bmin, d);
        bmax = fmax(bmax, d);
    }
    double c = brute_dot(p, n), lo = c, hi = c;
    for (int k = 0; k < 3; k++) {
        lo += n[k] * (n[k] > 0 ? mins[k] : maxs[k]);
        hi += n[k] * (n[k] > 0 ? maxs[k] : mins[k]);
    }
    return fmax(bmin - hi, lo - bmax);
}

int bsp_brute_brush_test(const bsp_brute_brush *br, const double mins[3], const double maxs[3],
                         const double p[3], double *margin)
{
    double best = -HUGE_VAL;
    if (brute_is_point(mins, maxs)) {
        for (int i = 0; i < br->num_planes; i++)
            best = fmax(best, brute_dot(br->planes[i], p) - br->planes[i][3]);
    } else {
        /* A quick reject on the bounds, which are one of the axis sets. */
        for (int k = 0; k < 3; k++)
            best = fmax(best, fmax(br->mins[k] - (p[k] + maxs[k]), (p[k] + mins[k]) - br->maxs[k]));
        if (best < 1.0) {
            for (int i = 0; i < br->num_planes; i++)
                best = fmax(best, brute_axis_sep(br, mins, maxs, p, br->planes[i]));
            for (int e = 0; e < br->num_edges; e++) {
                double d[3];
                for (int k = 0; k < 3; k++)
                    d[k] = br->vertices[br->edges[e][1]][k] - br->vertices[br->edges[e][0]][k];
                for (int a = 0; a < 3; a++) {
                    double axis[3] = {0, 0, 0}, n[3];
                    axis[a] = 1;
                    brute_cross(d, axis, n);
                    double len = sqrt(brute_dot(n, n));
                    if (len < 1e-9 * sqrt(brute_dot(d, d)))
                        continue;
                    for (int k = 0; k < 3; k++)
                        n[k] /= len;
                    best = fmax(best, brute_axis_sep(br, mins, maxs, p, n));
                }
            }
        }
    }
    if (margin)
        *margin = fabs(best);
    return best < 0;
}

int bsp_brute_contents(const bsp_brute *b, int sub, const double mins[3], const double maxs[3],
                       const double p[3], double *margin)
{
    int point = brute_is_point(mins, maxs);
    int answer = BSP_CONTENTS_EMPTY;
    /* First pass: the answer; second: how far its nearest change is. */
    for (int i = 0; i < b->num_brushes; i++) {
        const bsp_brute_brush *br = &b->brushes[i];
        int c = point ? br->point_contents : br->box_contents;
        if (br->submodel != sub || c == BSP_CONTENTS_EMPTY || brute_strength(c) <= brute_strength(answer))
            continue;
        if (bsp_brute_brush_test(br, mins, maxs, p, NULL))
            answer = c;
    }
    if (margin) {
        double enter = HUGE_VAL, leave = answer == BSP_CONTENTS_EMPTY ? HUGE_VAL : 0;
        for (int i = 0; i < b->num_brushes; i++) {
            const bsp_brute_brush *br = &b->brushes[i];
            int c = point ? br->point_contents : br->box_contents;
            if (br->submodel != sub || c == BSP_CONTENTS_EMPTY || brute_strength(c) < brute_strength(answer))
                continue;
            double m;
            int in = bsp_brute_brush_test(br, mins, maxs, p, &m);
            if (c == answer && in)
                leave = fmax(leave, m); /* the answer holds while inside any of these */
            else if (brute_strength(c) > brute_strength(answer))
                enter = fmin(enter, m);  /* entering a stronger brush changes it */
        }
        *margin = fmin(enter, leave);
    }
    return answer;
}
