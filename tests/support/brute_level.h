/* Levels checked against brute force over their brushes (tests and the
 * soak): the invariants src/brush.h states for the compiler, in every hull
 * of the world. Plain C, no cmocka. */
#ifndef BSP_BRUTE_LEVEL_H
#define BSP_BRUTE_LEVEL_H

#include "brute_check.h"
#include "bsphull_compile.h"

#include <stddef.h>
#include <stdint.h>

/* The distance within which the compiled boundary may differ from the
 * brushes' (src/brush.h: ~0.004 where merged planes share a normal). */
#define BSP_LEVEL_TOL 0.01

typedef struct bsp_level_counts {
    long points;      /* (point, hull) pairs checked */
    long box_solid;   /* box-hull points solid, with a brush within the box */
    long box_empty;   /* box-hull points empty, no brush in the shrunk box */
    long nested;      /* solid in a hull, checked solid in a hull around it */
    long point_solid; /* of those, solid in the point hull */
    bsp_check_counts sweeps;
    long disagreements; /* checks that failed (bsp_check_level_model with keep_going) */
} bsp_level_counts;

/* Compiles the .map text with the default options and checks, with the
 * seed: `points` random points (half uniform over the world's bounds, half
 * near a brush) in every hull -
 *   point hull: contents as brute force farther than BSP_LEVEL_TOL from a
 *   boundary;
 *   box hulls: solid only with a brush within the box grown by the
 *   tolerance, empty only with none overlapping the box shrunk by it;
 *   nesting: solid in hull A is solid in every box hull B whose box holds
 *   A's (the point hull's solid and sky in every box hull);
 * and `sweeps` sweeps per hull (half starting in solid, half short) by
 * bsp_check_trace. Adds to *counts. Returns 0, or -1 with a message in msg
 * naming the level, seed, hull and query. */
int bsp_check_level(const char *label, uint64_t seed, const char *text, size_t len, int points, int sweeps,
                    bsp_level_counts *counts, char *msg, size_t cap);

/* The same checks on a model built elsewhere (e.g. from a Quake 3 .bsp)
 * with options o, against brute force over the .map text of the same
 * brushes. With keep_going every disagreement is counted in
 * counts->disagreements (msg: the first) instead of ending the checks.
 * Returns 0 when all agree, else -1. */
int bsp_check_level_model(const char *label, uint64_t seed, const bsp_model *m, const bsp_compile_options *o,
                          const char *text, size_t len, int points, int sweeps, int keep_going,
                          bsp_level_counts *counts, char *msg, size_t cap);

#endif
