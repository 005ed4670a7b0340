/* Brute-force segment sweeps against convex brushes, independent of the
 * compiled trees: each brush is a list of half-spaces, a segment is clipped
 * against each brush (Cyrus-Beck) and the contents along the segment are
 * combined with the library's strength order. Box hulls are swept as the
 * point against each brush's exact Minkowski expansion, computed here from
 * the brush's vertices (face normals, axes, and edge x axis directions,
 * each offset by the brush's and the box's support).
 *
 * Also builds small exact models from a brush set (a tree that tests the
 * brushes' planes one brush after another) for hand-made tests.
 *
 * Test support: plain C, no cmocka, allocates with malloc. */
#ifndef BSP_BRUTE_SWEEP_H
#define BSP_BRUTE_SWEEP_H

#include "bsphull.h"

#include <stddef.h>
#include <stdint.h>

typedef struct bsp_sweep_plane {
    double normal[3]; /* outward, unit length */
    double dist;      /* inside: dot(normal, p) <= dist */
} bsp_sweep_plane;

typedef struct bsp_sweep_brush {
    int first_plane, num_planes;
    int contents; /* BSP_CONTENTS_* */
    double mins[3], maxs[3]; /* bounds of the brush's vertices */
} bsp_sweep_brush;

typedef struct bsp_sweep_set {
    bsp_sweep_plane *planes;
    int num_planes, cap_planes;
    bsp_sweep_brush *brushes;
    int num_brushes, cap_brushes;
} bsp_sweep_set;

void bsp_sweep_set_init(bsp_sweep_set *s);
void bsp_sweep_set_free(bsp_sweep_set *s);
/* Adds a convex brush of n outward planes (normals need not be unit);
 * returns 0, or -1 if it is empty or unbounded. */
int bsp_sweep_set_add(bsp_sweep_set *s, const bsp_sweep_plane *planes, int n, int contents);
/* Adds the axis-aligned box [mins, maxs]. */
int bsp_sweep_set_add_box(bsp_sweep_set *s, const double mins[3], const double maxs[3],
                          int contents);

/* Adds the box [x0, x1] x [y0, y1] x [z0, z1]. */
int bsp_sweep_set_add_aabb(bsp_sweep_set *s, double x0, double y0, double z0, double x1,
                           double y1, double z1, int contents);
/* Adds a convex brush of n (at most BSP_SWEEP_MAX_ROWS) outward planes
 * written as rows {nx, ny, nz, dist}; returns as bsp_sweep_set_add. */
#define BSP_SWEEP_MAX_ROWS 64
int bsp_sweep_set_add_rows(bsp_sweep_set *s, const double (*rows)[4], int n, int contents);

/* Vertices of brush b (at most max; returns the count). */
int bsp_sweep_brush_vertices(const bsp_sweep_set *s, int b, double (*out)[3], int max);

/* out = every brush of in expanded for the box [mins, maxs] in Quake's hull
 * convention (the point p is inside iff the box [p+mins, p+maxs] overlaps
 * the brush, i.e. brush (+) [-maxs, -mins]). Box-hull contents: sky solid,
 * liquids dropped, everything else solid. */
int bsp_sweep_set_expand(const bsp_sweep_set *in, const float mins[3], const float maxs[3],
                         bsp_sweep_set *out);

struct bsp_brute;

/* The point-hull brushes of one submodel of a tests/support/brute.h set
 * (its planes and contents; clip brushes are absent there). Returns how
 * many were skipped as empty, -1 when out of memory. */
int bsp_sweep_set_from_brute(const struct bsp_brute *b, int submodel, bsp_sweep_set *out);
/* The box-hull brushes (box_contents solid) of one submodel, each expanded
 * exactly for [mins, maxs] from brute.h's own vertices and edges. Returns
 * how many were skipped, -1 when out of memory. */
int bsp_sweep_set_expand_brute(const struct bsp_brute *b, int submodel, const float mins[3],
                               const float maxs[3], bsp_sweep_set *out);

typedef struct bsp_sweep_hit {
    int hit;            /* entered blocking contents after a free stretch */
    double t;           /* fraction of entry (1 if none) */
    double normal[3];   /* entered plane's outward normal */
    double dist;
    int brush;          /* brush entered, -1 none */
    int contents;       /* contents entered */
    int start_solid;    /* fraction 0 is blocked */
    int all_solid;      /* nothing free along the segment */
    double margin;      /* distance from the entry point to the entered
                           brush's other planes and to the other brushes'
                           entries (large = not on an edge or a seam) */
} bsp_sweep_hit;

/* Sweeps start->end; every brush plane is moved outward by grow (negative
 * shrinks). Contents at each fraction: the strongest brush covering it
 * (solid > lava > slime > water > sky > empty); blocking per mask (bits as
 * BSP_CONTENTS_BIT). The starting blocked stretch is skipped as the
 * library does. */
bsp_sweep_hit bsp_sweep_segment(const bsp_sweep_set *s, const double start[3],
                                const double end[3], uint32_t mask, double grow);

/* Contents at p by brute force (strongest covering brush, planes grown by grow). */
int bsp_sweep_point_contents(const bsp_sweep_set *s, const double p[3], double grow);

/* A small exact model (through bsp_model_build) with one point hull
 * (submodel 0, hull 0) whose tree is the union of the brushes; its planes
 * are the brushes' planes in float. Free with bsp_model_free. NULL on
 * failure. */
bsp_model *bsp_sweep_model_build(const bsp_sweep_set *s);
/* The same with several hulls, one per set (sets[i] becomes hull i of
 * submodel 0 with box mins[i]..maxs[i]). */
bsp_model *bsp_sweep_model_build_hulls(const bsp_sweep_set *const *sets, int num_hulls,
                                       const float (*mins)[3], const float (*maxs)[3]);

/* Two hulls of submodel 0: hull 0 the point hull of `point`, hull 1 the
 * box hull [mins, maxs] of `box` (brushes already expanded for the box). */
bsp_model *bsp_sweep_model_build_box(const bsp_sweep_set *point, const bsp_sweep_set *box,
                                     const float mins[3], const float maxs[3]);
/* Hull 0 of submodel 0: the point hull of a model built here. */
const bsp_hull *bsp_sweep_hull0(const bsp_model *m);

/* Whether p is in blocking contents (solid or sky) by the library's point
 * query: the tests' independent check of where sweeps and moves end. */
int bsp_sweep_blocked(const bsp_model *m, const bsp_hull *h, const float p[3]);
/* The model's only non-axial plane; NULL if it has none or several. */
const bsp_plane *bsp_sweep_only_sloped_plane(const bsp_model *m);

#endif
