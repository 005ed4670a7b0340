/* Seeded random .map levels (see levelgen.h). Each brush starts as a box
 * (axial and grid-snapped, or under a random rotation), optionally cut by
 * 1-3 random planes that keep the box's centre strictly inside. Every
 * candidate brush is checked by building the winding of each side (a large
 * square on the plane clipped by all other planes, FAQ 1.9): a side whose
 * face is empty, a sliver or has a very short edge makes the cut be drawn
 * again, so every written side contributes a real face. */
#include "levelgen.h"

#include "testutil.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define BSP_LG_MAX_PLANES 9  /* six box sides + up to three cuts */
#define BSP_LG_MAX_POINTS 24 /* a winding clipped by 8 planes gains at most 8 */
#define BSP_LG_CUT_TRIES 32
#define BSP_LG_POINT_SPAN 64.0 /* distance between a side's three points */
#define BSP_LG_PI 3.14159265358979323846

typedef struct bsp_lg_plane {
    double n[3];
    double d;
    int axial; /* normal is exactly +-axis: print integer-friendly points */
} bsp_lg_plane;

typedef struct bsp_lg_brush {
    double center[3];
    double axes[3][3]; /* box axes (unit, orthonormal) */
    double half[3];
    bsp_lg_plane planes[BSP_LG_MAX_PLANES];
    int num_planes;
} bsp_lg_brush;

typedef struct bsp_lg_text {
    char *buf;
    size_t len, cap;
    int failed;
} bsp_lg_text;

bsp_levelgen_options bsp_levelgen_defaults(void)
{
    bsp_levelgen_options o;
    o.num_brushes = 200;
    o.extent = 1024;
    o.min_size = 8;
    o.max_size = 128;
    o.rotated_fraction = 0.4;
    o.slanted_fraction = 0.3;
    o.liquid_fraction = 0.1;
    o.clip_fraction = 0.05;
    o.sky_fraction = 0.05;
    o.num_entities = 2;
    o.valve220_fraction = 0.2;
    o.grid = 16;
    return o;
}

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static void bsp_lg_printf(bsp_lg_text *t, const char *fmt, ...)
{
    if (t->failed)
        return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(t->buf + t->len, t->cap - t->len, fmt, ap);
        va_end(ap);
        if (n < 0) {
            t->failed = 1;
            return;
        }
        if ((size_t)n < t->cap - t->len) {
            t->len += (size_t)n;
            return;
        }
        size_t cap = t->cap * 2 + (size_t)n + 1;
        char *nb = realloc(t->buf, cap);
        if (!nb) {
            t->failed = 1;
            return;
        }
        t->buf = nb;
        t->cap = cap;
    }
}

static double bsp_lg_clampd(double x, double lo, double hi)
{
    return x < lo ? lo : x > hi ? hi : x;
}

static double bsp_lg_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void bsp_lg_cross(const double a[3], const double b[3], double out[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

static void bsp_lg_normalize(double v[3])
{
    double l = sqrt(bsp_lg_dot(v, v));
    v[0] /= l;
    v[1] /= l;
    v[2] /= l;
}

/* u, v orthonormal with cross(u, v) == n, so that points p1 + L u, p1,
 * p1 + L v (p0, p1, p2) give qbsp's normal cross(p0 - p1, p2 - p1) = n. */
static void bsp_lg_tangents(const bsp_lg_plane *p, double u[3], double v[3])
{
    if (p->axial) {
        /* exact axis pairs: y x z = x, z x x = y, x x y = z, and swapped
         * for the negative axes */
        int axis = p->n[0] != 0 ? 0 : p->n[1] != 0 ? 1 : 2;
        int a = (axis + 1) % 3, b = (axis + 2) % 3;
        if (p->n[axis] < 0) {
            int t = a;
            a = b;
            b = t;
        }
        memset(u, 0, 3 * sizeof *u);
        memset(v, 0, 3 * sizeof *v);
        u[a] = 1;
        v[b] = 1;
        return;
    }
    double ref[3] = {0, 0, 0};
    int k = 0;
    for (int i = 1; i < 3; i++)
        if (fabs(p->n[i]) < fabs(p->n[k]))
            k = i;
    ref[k] = 1;
    bsp_lg_cross(ref, p->n, u);
    bsp_lg_normalize(u);
    bsp_lg_cross(p->n, u, v);
    bsp_lg_normalize(v);
}

static double bsp_lg_radius(const bsp_lg_brush *b)
{
    return sqrt(bsp_lg_dot(b->half, b->half));
}

/* The face of plane i: a large square on it clipped to the back of every
 * other plane. Returns the number of points (0 when nothing is left). */
static int bsp_lg_face(const bsp_lg_brush *b, int i, double pts[][3])
{
    const bsp_lg_plane *p = &b->planes[i];
    double u[3], v[3], o[3];
    bsp_lg_tangents(p, u, v);
    double off = bsp_lg_dot(p->n, b->center) - p->d;
    for (int k = 0; k < 3; k++)
        o[k] = b->center[k] - off * p->n[k];
    double s = 2 * bsp_lg_radius(b) + 16;
    static const double corner[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    int n = 4;
    for (int c = 0; c < 4; c++)
        for (int k = 0; k < 3; k++)
            pts[c][k] = o[k] + s * (corner[c][0] * u[k] + corner[c][1] * v[k]);
    const double eps = 1e-7;
    for (int j = 0; j < b->num_planes && n > 0; j++) {
        if (j == i)
            continue;
        const bsp_lg_plane *q = &b->planes[j];
        double out[BSP_LG_MAX_POINTS][3];
        int m = 0;
        for (int k = 0; k < n; k++) {
            const double *a = pts[k], *c = pts[(k + 1) % n];
            double da = bsp_lg_dot(q->n, a) - q->d, dc = bsp_lg_dot(q->n, c) - q->d;
            if (da <= eps && m < BSP_LG_MAX_POINTS)
                memcpy(out[m++], a, sizeof out[0]);
            if (((da < -eps && dc > eps) || (da > eps && dc < -eps)) && m < BSP_LG_MAX_POINTS) {
                double t = da / (da - dc);
                for (int x = 0; x < 3; x++)
                    out[m][x] = a[x] + t * (c[x] - a[x]);
                m++;
            }
        }
        n = m;
        memcpy(pts, out, (size_t)m * sizeof out[0]);
    }
    return n < 3 ? 0 : n;
}

/* Every side has a face with >= 3 corners, no edge shorter than min_edge
 * and an area of at least min_edge^2; no two normals within ~8 degrees. */
static int bsp_lg_brush_valid(const bsp_lg_brush *b, double min_edge)
{
    for (int i = 0; i < b->num_planes; i++)
        for (int j = i + 1; j < b->num_planes; j++)
            if (bsp_lg_dot(b->planes[i].n, b->planes[j].n) > 0.99)
                return 0;
    for (int i = 0; i < b->num_planes; i++) {
        double pts[BSP_LG_MAX_POINTS][3];
        int n = bsp_lg_face(b, i, pts);
        if (n < 3)
            return 0;
        double area[3] = {0, 0, 0};
        for (int k = 0; k < n; k++) {
            const double *a = pts[k], *c = pts[(k + 1) % n];
            double e[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
            if (sqrt(bsp_lg_dot(e, e)) < min_edge)
                return 0;
            double x[3], ra[3] = {a[0] - pts[0][0], a[1] - pts[0][1], a[2] - pts[0][2]},
                         rc[3] = {c[0] - pts[0][0], c[1] - pts[0][1], c[2] - pts[0][2]};
            bsp_lg_cross(ra, rc, x);
            for (int m = 0; m < 3; m++)
                area[m] += x[m];
        }
        if (0.5 * sqrt(bsp_lg_dot(area, area)) < min_edge * min_edge)
            return 0;
    }
    return 1;
}

static void bsp_lg_random_unit(bsp_test_rng *r, double v[3])
{
    double l2;
    do {
        for (int k = 0; k < 3; k++)
            v[k] = bsp_test_rng_uniform(r, -1, 1);
        l2 = bsp_lg_dot(v, v);
    } while (l2 > 1 || l2 < 1e-4);
    bsp_lg_normalize(v);
}

/* Uniform random rotation from a unit quaternion (Shoemake's method);
 * axes[i] is the image of axis i. */
static void bsp_lg_random_rotation(bsp_test_rng *r, double axes[3][3])
{
    double u1 = bsp_test_rng_uniform(r, 0, 1), u2 = bsp_test_rng_uniform(r, 0, 1),
           u3 = bsp_test_rng_uniform(r, 0, 1);
    double a = sqrt(1 - u1), c = sqrt(u1);
    double x = a * sin(2 * BSP_LG_PI * u2), y = a * cos(2 * BSP_LG_PI * u2);
    double z = c * sin(2 * BSP_LG_PI * u3), w = c * cos(2 * BSP_LG_PI * u3);
    double m[3][3] = {
        {1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
        {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
        {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)},
    };
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 3; k++)
            axes[i][k] = m[k][i];
        bsp_lg_normalize(axes[i]);
    }
}

static void bsp_lg_box_planes(bsp_lg_brush *b, int axial)
{
    b->num_planes = 0;
    for (int i = 0; i < 3; i++)
        for (int s = 1; s >= -1; s -= 2) {
            bsp_lg_plane *p = &b->planes[b->num_planes++];
            for (int k = 0; k < 3; k++)
                p->n[k] = s * b->axes[i][k] + 0.0;
            p->d = bsp_lg_dot(p->n, b->center) + b->half[i];
            p->axial = axial;
        }
}

static void bsp_lg_make_brush(bsp_test_rng *r, const bsp_levelgen_options *o, bsp_lg_brush *b)
{
    int rotated = bsp_test_rng_uniform(r, 0, 1) < o->rotated_fraction;
    int slanted = bsp_test_rng_uniform(r, 0, 1) < o->slanted_fraction;
    double ext = o->extent;
    memset(b, 0, sizeof *b);
    if (rotated) {
        for (int k = 0; k < 3; k++)
            b->half[k] = bsp_test_rng_uniform(r, o->min_size, o->max_size);
        double rad = bsp_lg_radius(b);
        if (rad > ext / 2) /* keep the rotated box inside the extent */
            for (int k = 0; k < 3; k++)
                b->half[k] *= ext / 2 / rad;
        rad = bsp_lg_radius(b);
        for (int k = 0; k < 3; k++)
            b->center[k] = bsp_test_rng_uniform(r, -ext + rad, ext - rad);
        bsp_lg_random_rotation(r, b->axes);
    } else {
        double g = o->grid, emax = g > 0 ? floor(ext / g) * g : ext;
        for (int k = 0; k < 3; k++) {
            double h = bsp_test_rng_uniform(r, o->min_size, o->max_size);
            double c = bsp_test_rng_uniform(r, -ext + h, ext - h);
            double lo = c - h, hi = c + h;
            if (g > 0) {
                lo = bsp_lg_clampd(g * floor(lo / g + 0.5), -emax, emax);
                hi = bsp_lg_clampd(g * floor(hi / g + 0.5), -emax, emax);
                if (hi - lo < g) {
                    if (lo + g <= emax)
                        hi = lo + g;
                    else
                        lo = hi - g;
                }
            }
            b->center[k] = 0.5 * (lo + hi);
            b->half[k] = 0.5 * (hi - lo);
            b->axes[k][k] = 1;
        }
    }
    bsp_lg_box_planes(b, !rotated);
    if (!slanted)
        return;
    double min_edge = o->min_size / 4 < 1 ? o->min_size / 4 : 1;
    int cuts = bsp_test_rng_int(r, 1, 3);
    for (int c = 0; c < cuts; c++) {
        for (int t = 0; t < BSP_LG_CUT_TRIES; t++) {
            bsp_lg_plane *p = &b->planes[b->num_planes];
            bsp_lg_random_unit(r, p->n);
            double nc = bsp_lg_dot(p->n, b->center), support = 0;
            for (int i = 0; i < 3; i++)
                support += b->half[i] * fabs(bsp_lg_dot(p->n, b->axes[i]));
            /* between the centre and the farthest corner: the centre stays
             * strictly inside, the corner is cut away */
            p->d = nc + bsp_test_rng_uniform(r, 0.35, 0.85) * support;
            p->axial = 0;
            b->num_planes++;
            if (bsp_lg_brush_valid(b, min_edge))
                break;
            b->num_planes--;
        }
    }
}

static double bsp_lg_clean(double x)
{
    return x == 0 ? 0.0 : x; /* no "-0" in the text */
}

static void bsp_lg_write_brush(bsp_lg_text *t, const bsp_lg_brush *b, const char *texture,
                               int valve, int index)
{
    bsp_lg_printf(t, "// brush %d\n{\n", index);
    for (int i = 0; i < b->num_planes; i++) {
        const bsp_lg_plane *p = &b->planes[i];
        double u[3], v[3], p1[3], pts[3][3];
        bsp_lg_tangents(p, u, v);
        double off = bsp_lg_dot(p->n, b->center) - p->d;
        for (int k = 0; k < 3; k++)
            p1[k] = p->axial && p->n[k] != 0 ? p->d * p->n[k] : b->center[k] - off * p->n[k];
        for (int k = 0; k < 3; k++) {
            pts[0][k] = p1[k] + BSP_LG_POINT_SPAN * u[k];
            pts[1][k] = p1[k];
            pts[2][k] = p1[k] + BSP_LG_POINT_SPAN * v[k];
        }
        for (int m = 0; m < 3; m++)
            bsp_lg_printf(t, "( %.17g %.17g %.17g ) ", bsp_lg_clean(pts[m][0]),
                          bsp_lg_clean(pts[m][1]), bsp_lg_clean(pts[m][2]));
        if (valve)
            bsp_lg_printf(t, "%s [ %.9g %.9g %.9g 0 ] [ %.9g %.9g %.9g 0 ] 0 1 1\n", texture,
                          bsp_lg_clean(u[0]), bsp_lg_clean(u[1]), bsp_lg_clean(u[2]),
                          bsp_lg_clean(-v[0]), bsp_lg_clean(-v[1]), bsp_lg_clean(-v[2]));
        else
            bsp_lg_printf(t, "%s 0 0 0 1 1\n", texture);
    }
    bsp_lg_printf(t, "}\n");
}

static const char *bsp_lg_texture(bsp_test_rng *r, const bsp_levelgen_options *o, int world)
{
    static const char *const solid[] = {"ground1_6", "wbrick1_5", "+0button", "{fence", "city4_2"};
    static const char *const liquid[] = {"*04water1", "*water0", "*slime0", "*lava1"};
    double x = bsp_test_rng_uniform(r, 0, 1);
    int pick = bsp_test_rng_int(r, 0, 4);
    if (world) {
        if (x < o->liquid_fraction)
            return liquid[pick % 4];
        x -= o->liquid_fraction;
        if (x < o->clip_fraction)
            return "clip";
        x -= o->clip_fraction;
        if (x < o->sky_fraction)
            return "sky1";
    }
    return solid[pick];
}

char *bsp_levelgen(uint64_t seed, const bsp_levelgen_options *opt, size_t *len)
{
    bsp_levelgen_options o = opt ? *opt : bsp_levelgen_defaults();
    if (o.num_brushes < 0)
        o.num_brushes = 0;
    if (o.num_entities < 0)
        o.num_entities = 0;
    if (!(o.extent >= 16))
        o.extent = 16;
    if (!(o.max_size <= o.extent / 2))
        o.max_size = o.extent / 2;
    if (!(o.min_size >= 0.5))
        o.min_size = 0.5;
    if (o.max_size < o.min_size)
        o.max_size = o.min_size;
    if (o.min_size > o.extent / 2)
        o.min_size = o.max_size = o.extent / 2;
    double *fractions[] = {&o.rotated_fraction, &o.slanted_fraction, &o.liquid_fraction,
                           &o.clip_fraction, &o.sky_fraction, &o.valve220_fraction};
    for (size_t i = 0; i < sizeof fractions / sizeof fractions[0]; i++)
        *fractions[i] = (*fractions[i] >= 0) ? bsp_lg_clampd(*fractions[i], 0, 1) : 0;
    if (o.grid < 0)
        o.grid = 0;
    if (o.grid > o.extent / 2)
        o.grid = (int)(o.extent / 2);

    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    bsp_lg_text t = {NULL, 0, 0, 0};
    t.cap = 4096;
    t.buf = malloc(t.cap);
    if (!t.buf)
        return NULL;
    t.buf[0] = '\0';
    bsp_lg_printf(&t, "// Game: Quake\n// Format: Standard\n// bsphull levelgen seed %llu\n",
                  (unsigned long long)seed);
    bsp_lg_printf(&t, "// entity 0\n{\n\"classname\" \"worldspawn\"\n\"wad\" \"gfx/base.wad\"\n");
    bsp_lg_brush b;
    int index = 0;
    for (int i = 0; i < o.num_brushes; i++) {
        bsp_lg_make_brush(&r, &o, &b);
        const char *tex = bsp_lg_texture(&r, &o, 1);
        int valve = bsp_test_rng_uniform(&r, 0, 1) < o.valve220_fraction;
        bsp_lg_write_brush(&t, &b, tex, valve, index++);
    }
    bsp_lg_printf(&t, "}\n");
    for (int e = 0; e < o.num_entities; e++) {
        bsp_lg_printf(&t, "// entity %d\n{\n\"classname\" \"func_door\"\n\"angle\" \"%d\"\n"
                          "\"targetname\" \"door%d\"\n",
                      e + 1, 90 * bsp_test_rng_int(&r, 0, 3), e + 1);
        int n = bsp_test_rng_int(&r, 1, 3);
        for (int i = 0; i < n; i++) {
            bsp_lg_make_brush(&r, &o, &b);
            const char *tex = bsp_lg_texture(&r, &o, 0);
            int valve = bsp_test_rng_uniform(&r, 0, 1) < o.valve220_fraction;
            bsp_lg_write_brush(&t, &b, tex, valve, i);
        }
        bsp_lg_printf(&t, "}\n");
    }
    if (t.failed) {
        free(t.buf);
        return NULL;
    }
    if (len)
        *len = t.len;
    return t.buf;
}

/* ---- terrain -------------------------------------------------------------------- */

bsp_terrain_options bsp_terrain_defaults(void)
{
    bsp_terrain_options o;
    o.cells = 12;
    o.cell = 64;
    o.height = 384;
    o.max_slope_deg = 70;
    o.floor = -64;
    o.far_fraction = 0.2;
    o.num_walls = 6;
    o.num_wedges = 6;
    return o;
}

static double bsp_lg_round3(double x)
{
    return bsp_lg_clean(nearbyint(x * 1000.0) / 1000.0);
}

/* One side through three points, ordered so that qbsp's normal
 * cross(p0 - p1, p2 - p1) points away from `inside`; with probability
 * far_fraction the points first move along the plane by 500..3000 units
 * (one in-plane direction for all three); then rounded to 3 decimals. */
static void bsp_lg_write_side(bsp_lg_text *t, bsp_test_rng *r, const bsp_terrain_options *o,
                              const double a[3], const double b[3], const double c[3],
                              const double inside[3])
{
    double pts[3][3], e1[3], e2[3], n[3];
    memcpy(pts[0], a, sizeof pts[0]);
    memcpy(pts[1], b, sizeof pts[1]);
    memcpy(pts[2], c, sizeof pts[2]);
    for (int k = 0; k < 3; k++) {
        e1[k] = pts[0][k] - pts[1][k];
        e2[k] = pts[2][k] - pts[1][k];
    }
    bsp_lg_cross(e1, e2, n);
    double rel[3] = {inside[0] - pts[1][0], inside[1] - pts[1][1], inside[2] - pts[1][2]};
    if (bsp_lg_dot(n, rel) > 0) {
        double tmp[3];
        memcpy(tmp, pts[0], sizeof tmp);
        memcpy(pts[0], pts[2], sizeof tmp);
        memcpy(pts[2], tmp, sizeof tmp);
    }
    if (bsp_test_rng_uniform(r, 0, 1) < o->far_fraction) {
        double dir[3];
        for (int k = 0; k < 3; k++)
            dir[k] = e1[k];
        bsp_lg_normalize(dir);
        double shift = bsp_test_rng_uniform(r, 500, 3000) * (bsp_test_rng_int(r, 0, 1) ? 1 : -1);
        for (int m = 0; m < 3; m++)
            for (int k = 0; k < 3; k++)
                pts[m][k] += shift * dir[k];
    }
    for (int m = 0; m < 3; m++)
        bsp_lg_printf(t, "( %.3f %.3f %.3f ) ", bsp_lg_round3(pts[m][0]), bsp_lg_round3(pts[m][1]),
                      bsp_lg_round3(pts[m][2]));
    bsp_lg_printf(t, "terrain 0 0 0 1 1\n");
}

/* A 5-side prism over triangle (a, b, c) (x, y and the top z of each
 * corner) down to z = floor. */
static void bsp_lg_write_prism(bsp_lg_text *t, bsp_test_rng *r, const bsp_terrain_options *o,
                               const double (*v)[3], double floor, int index)
{
    double inside[3] = {0, 0, 0};
    for (int m = 0; m < 3; m++)
        for (int k = 0; k < 3; k++)
            inside[k] += v[m][k] / 3.0;
    inside[2] = floor + 0.5 * (inside[2] - floor);
    bsp_lg_printf(t, "// brush %d\n{\n", index);
    bsp_lg_write_side(t, r, o, v[0], v[1], v[2], inside);
    double f[3][3];
    for (int m = 0; m < 3; m++) {
        f[m][0] = v[m][0];
        f[m][1] = v[m][1];
        f[m][2] = floor;
    }
    bsp_lg_write_side(t, r, o, f[0], f[1], f[2], inside);
    for (int m = 0; m < 3; m++) {
        int q = (m + 1) % 3;
        bsp_lg_write_side(t, r, o, f[m], f[q], v[m], inside);
    }
    bsp_lg_printf(t, "}\n");
}

char *bsp_levelgen_terrain(uint64_t seed, const bsp_terrain_options *opt, size_t *len)
{
    bsp_terrain_options o = opt ? *opt : bsp_terrain_defaults();
    if (o.cells < 1)
        o.cells = 1;
    if (o.cells > 256)
        o.cells = 256;
    if (!(o.cell >= 8))
        o.cell = 8;
    if (!(o.height >= 0))
        o.height = 0;
    o.max_slope_deg = bsp_lg_clampd(o.max_slope_deg, 0, 85);
    o.far_fraction = bsp_lg_clampd(o.far_fraction, 0, 1);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    int n = o.cells + 1;
    double *h = malloc((size_t)n * (size_t)n * sizeof *h);
    bsp_lg_text t = {NULL, 0, 4096, 0};
    t.buf = malloc(t.cap);
    if (!h || !t.buf) {
        free(h);
        free(t.buf);
        return NULL;
    }
    t.buf[0] = '\0';
    /* A few random waves, then a slope limit between neighbours (a cliff
     * where a wave is steep), heights rounded to 3 decimals. */
    double amp[4], kx[4], ky[4], ph[4];
    for (int w = 0; w < 4; w++) {
        amp[w] = bsp_test_rng_uniform(&r, 0.1, 0.5);
        kx[w] = bsp_test_rng_uniform(&r, -0.9, 0.9);
        ky[w] = bsp_test_rng_uniform(&r, -0.9, 0.9);
        ph[w] = bsp_test_rng_uniform(&r, 0, 2 * BSP_LG_PI);
    }
    double rise = o.cell * tan(o.max_slope_deg * BSP_LG_PI / 180.0);
    double base = o.floor + 8;
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            double z = 0.5;
            for (int w = 0; w < 4; w++)
                z += amp[w] * sin(kx[w] * i + ky[w] * j + ph[w]) * 0.5;
            z += bsp_test_rng_uniform(&r, -0.08, 0.08);
            z = base + o.height * bsp_lg_clampd(z, 0, 1);
            if (i > 0)
                z = bsp_lg_clampd(z, h[j * n + i - 1] - rise, h[j * n + i - 1] + rise);
            if (j > 0)
                z = bsp_lg_clampd(z, h[(j - 1) * n + i] - rise, h[(j - 1) * n + i] + rise);
            h[j * n + i] = bsp_lg_round3(bsp_lg_clampd(z, base, base + o.height));
        }
    bsp_lg_printf(&t, "// Game: Quake\n// Format: Standard\n// bsphull terrain seed %llu\n",
                  (unsigned long long)seed);
    bsp_lg_printf(&t, "// entity 0\n{\n\"classname\" \"worldspawn\"\n\"wad\" \"gfx/base.wad\"\n");
    double x0 = -0.5 * o.cells * o.cell;
    int index = 0;
    for (int j = 0; j < o.cells; j++)
        for (int i = 0; i < o.cells; i++) {
            double q[4][3];
            for (int c = 0; c < 4; c++) {
                int ci = i + (c & 1), cj = j + (c >> 1);
                q[c][0] = x0 + ci * o.cell;
                q[c][1] = x0 + cj * o.cell;
                q[c][2] = h[cj * n + ci];
            }
            /* corners 0 (i, j), 1 (i+1, j), 2 (i, j+1), 3 (i+1, j+1) */
            double tri[3][3];
            int diag = bsp_test_rng_int(&r, 0, 1);
            const int order[2][2][3] = {{{0, 1, 3}, {0, 3, 2}}, {{0, 1, 2}, {1, 3, 2}}};
            for (int k = 0; k < 2; k++) {
                for (int m = 0; m < 3; m++)
                    memcpy(tri[m], q[order[diag][k][m]], sizeof tri[m]);
                bsp_lg_write_prism(&t, &r, &o, (const double(*)[3])tri, o.floor, index++);
            }
        }
    double span = o.cells * o.cell;
    for (int w = 0; w < o.num_walls + o.num_wedges; w++) {
        double c[2] = {bsp_test_rng_uniform(&r, x0 + 32, x0 + span - 32),
                       bsp_test_rng_uniform(&r, x0 + 32, x0 + span - 32)};
        double ang = bsp_test_rng_uniform(&r, 0, 2 * BSP_LG_PI);
        double u[2] = {cos(ang), sin(ang)}, v[2] = {-sin(ang), cos(ang)};
        double top = o.floor + 8 + o.height + bsp_test_rng_uniform(&r, 16, 256);
        double tri[3][3];
        if (w < o.num_walls) {
            /* A steep wall: a thin box as two prisms would share a
             * diagonal; one prism with a slanted top instead, 2..8 thick. */
            double len2 = bsp_test_rng_uniform(&r, 32, 160), thick = bsp_test_rng_uniform(&r, 2, 8);
            double pts[4][2];
            for (int k = 0; k < 4; k++) {
                double a = (k & 1 ? 1 : -1) * len2 * 0.5, b = (k & 2 ? 1 : -1) * thick * 0.5;
                pts[k][0] = c[0] + a * u[0] + b * v[0];
                pts[k][1] = c[1] + a * u[1] + b * v[1];
            }
            const int quad[2][3] = {{0, 1, 3}, {0, 3, 2}};
            for (int k = 0; k < 2; k++) {
                for (int m = 0; m < 3; m++) {
                    tri[m][0] = pts[quad[k][m]][0];
                    tri[m][1] = pts[quad[k][m]][1];
                    tri[m][2] = top + 4.0 * (quad[k][m] & 1);
                }
                bsp_lg_write_prism(&t, &r, &o, (const double(*)[3])tri, o.floor, index++);
            }
        } else {
            double l = bsp_test_rng_uniform(&r, 48, 192);
            double a = bsp_test_rng_uniform(&r, 2, 6) * BSP_LG_PI / 180.0;
            double d[3][2] = {{0, 0}, {l, 0}, {l * cos(a), l * sin(a)}};
            for (int m = 0; m < 3; m++) {
                tri[m][0] = c[0] + d[m][0] * u[0] + d[m][1] * v[0];
                tri[m][1] = c[1] + d[m][0] * u[1] + d[m][1] * v[1];
                tri[m][2] = top - 0.25 * (top - o.floor) * m;
            }
            bsp_lg_write_prism(&t, &r, &o, (const double(*)[3])tri, o.floor, index++);
        }
    }
    bsp_lg_printf(&t, "}\n");
    free(h);
    if (t.failed) {
        free(t.buf);
        return NULL;
    }
    if (len)
        *len = t.len;
    return t.buf;
}

/* ---- a brush around a sphere ------------------------------------------------------ */

void bsp_levelgen_sphere_planes(uint64_t seed, int n, const double c[3], double r, double (*out)[4])
{
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed);
    for (int i = 0; i < n; i++) {
        double v[3];
        bsp_lg_random_unit(&rng, v);
        for (int k = 0; k < 3; k++)
            out[i][k] = v[k];
        out[i][3] = bsp_lg_dot(v, c) + r;
    }
}

char *bsp_levelgen_sphere_map(uint64_t seed, int n, const double c[3], double r, size_t *len)
{
    double (*planes)[4] = malloc((size_t)(n > 0 ? n : 1) * sizeof *planes);
    bsp_lg_text t = {NULL, 0, 0, 0};
    if (!planes)
        return NULL;
    bsp_levelgen_sphere_planes(seed, n, c, r, planes);
    bsp_lg_printf(&t, "{\n\"classname\" \"worldspawn\"\n{\n");
    for (int i = 0; i < n; i++) {
        bsp_lg_plane p = {{planes[i][0], planes[i][1], planes[i][2]}, planes[i][3], 0};
        double u[3], v[3], p1[3];
        bsp_lg_tangents(&p, u, v);
        for (int k = 0; k < 3; k++)
            p1[k] = c[k] + r * p.n[k];
        for (int m = 0; m < 3; m++) {
            const double *dir = m == 0 ? u : v;
            double q[3];
            for (int k = 0; k < 3; k++)
                q[k] = p1[k] + (m == 1 ? 0 : BSP_LG_POINT_SPAN * dir[k]);
            bsp_lg_printf(&t, "( %.17g %.17g %.17g ) ", bsp_lg_clean(q[0]), bsp_lg_clean(q[1]), bsp_lg_clean(q[2]));
        }
        bsp_lg_printf(&t, "ball 0 0 0 1 1\n");
    }
    bsp_lg_printf(&t, "}\n}\n");
    free(planes);
    if (t.failed) {
        free(t.buf);
        return NULL;
    }
    if (len)
        *len = t.len;
    return t.buf;
}
