/* Seeded random .map levels for tests and benchmarks.
 *
 * The text is what src/compile/map.c reads: a worldspawn entity holding
 * num_brushes brushes, then num_entities func_door entities of 1-3 brushes
 * each (submodels 1..num_entities), nothing else. Every brush is a convex,
 * bounded polytope with a real face on each of its sides (no redundant,
 * duplicate or near-parallel planes, no edge shorter than
 * min(1, min_size / 4) units), all of one texture. Each side's three points
 * follow id qbsp's convention: normal = normalize(cross(p0 - p1, p2 - p1))
 * points out of the brush and dist = dot(normal, p1); the points are 64
 * units apart and printed with %.17g, so the planes are the intended ones
 * to the last bit that double arithmetic can keep. */
#ifndef BSP_LEVELGEN_H
#define BSP_LEVELGEN_H

#include <stddef.h>
#include <stdint.h>

typedef struct bsp_levelgen_options {
    int num_brushes;           /* world brushes, default 200 */
    double extent;             /* brushes lie within [-extent, extent]^3, default 1024 */
    double min_size, max_size; /* brush half-size range, default 8..128 */
    double rotated_fraction;   /* share of brushes rotated by a random rotation, default 0.4 */
    double slanted_fraction;   /* share with 1-3 extra random cutting planes, default 0.3 */
    double liquid_fraction;    /* *water / *slime / *lava, default 0.1 */
    double clip_fraction;      /* 'clip' texture, default 0.05 */
    double sky_fraction;       /* 'sky1', default 0.05 */
    int num_entities;          /* func_door entities with 1-3 brushes each, default 2 */
    double valve220_fraction;  /* brushes written in Valve 220 side form, default 0.2 */
    int grid;                  /* axial brushes snap to this grid (0: none), default 16 */
} bsp_levelgen_options;

bsp_levelgen_options bsp_levelgen_defaults(void);

/* malloc'd NUL-terminated .map text (release with free()); *len (may be
 * NULL) gets its length. o NULL = defaults. Same seed and options -> same
 * bytes. NULL when out of memory. Out-of-range options are clamped: counts
 * to >= 0, fractions to [0, 1], extent to >= 16, sizes to
 * 0.5 <= min_size <= max_size <= extent / 2, grid to [0, extent / 2]. */
char *bsp_levelgen(uint64_t seed, const bsp_levelgen_options *o, size_t *len);

#endif
