/* Brute force over the brushes of a .map, for tests and benchmarks: an
 * implementation independent of src/compile/brush.c and src/compile/compile.c (it shares
 * only the .map reader). Each brush becomes a polytope from its own planes:
 * vertices by intersecting plane triples, edges from vertices sharing two
 * planes. Contents at a point are decided per brush, for box hulls by
 * separating axes between the box and the brush.
 *
 * The rules it re-implements (DESIGN.md, src/compile/brush.h):
 * - plane of a side: normal = normalize(cross(p0 - p1, p2 - p1)), dist =
 *   dot(normal, p1) (qbsp); a normal within 1e-5 of an axis becomes it, a
 *   distance within 1e-4 of an integer becomes it;
 * - a side on the plane of an earlier one (normals within 1e-6, distances
 *   within 1e-3) is dropped; dropped brushes: a side without a plane
 *   (collinear points), a vertex beyond +-131072 (unbounded), fewer than 4
 *   vertices, or thinner than 1e-3 behind one of its planes;
 * - a brush entity with an "origin" brush has its brushes moved by minus
 *   the centre of that brush's bounds;
 * - contents: the first side whose texture is not hint/hintskip decides
 *   (ericw-tools; hint-only and origin brushes have no collision): "*slime..."
 *   slime, "*lava..." lava, other "*..." water, "sky..." sky, "clip" (box
 *   hulls only), else solid; point hull: all but clip; box hulls: solid,
 *   sky and clip are solid, liquids absent;
 * - a point inside several brushes has the strongest contents: solid > lava
 *   > slime > water > sky > empty.
 * Plain malloc, no cmocka: usable from benches too. */
#ifndef BSP_BRUTE_H
#define BSP_BRUTE_H

#include <stddef.h>

typedef struct bsp_brute_brush {
    int submodel;          /* 0 world, 1.. brush entities */
    int line;              /* .map line of the brush's '{' */
    int point_contents;    /* BSP_CONTENTS_* in the point hull, EMPTY if absent (clip) */
    int box_contents;      /* SOLID or EMPTY (liquids) in box hulls */
    int num_planes;
    double (*planes)[4];   /* normal xyz, dist: inside is dot(n, p) - dist < 0 */
    int num_vertices;
    double (*vertices)[3];
    int num_edges;
    int (*edges)[2];       /* vertex index pairs */
    double mins[3], maxs[3];
} bsp_brute_brush;

typedef struct bsp_brute {
    int num_submodels;
    int num_brushes;
    bsp_brute_brush *brushes; /* file order, only brushes with collision */
    int num_dropped;
    int *dropped_lines;       /* [num_dropped] lines of the dropped brushes */
} bsp_brute;

bsp_brute *bsp_brute_create(const char *text, size_t len); /* NULL on parse failure */
void bsp_brute_free(bsp_brute *b);

/* Contents at p of submodel `sub` for the hull of box (mins, maxs) (all zero
 * = point hull; for a box hull "is the box [p + mins, p + maxs] blocked").
 * *margin (may be NULL) = distance to the nearest decision boundary (for
 * box hulls the separating-axis separation or penetration along the best
 * axis), so tests skip |margin| < 0.01: the compiler may move a boundary
 * by up to ~0.004 (plane pool, thick plane and float model; src/compile/brush.h). */
int bsp_brute_contents(const bsp_brute *b, int sub, const double mins[3], const double maxs[3],
                       const double p[3], double *margin);

/* One brush alone: 1 when p is inside (point hull) or the box at p overlaps
 * it; *margin as above, >= 0. */
int bsp_brute_brush_test(const bsp_brute_brush *br, const double mins[3], const double maxs[3],
                         const double p[3], double *margin);

#endif
