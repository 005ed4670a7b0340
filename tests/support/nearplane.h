/* Near-plane sweeps: traces whose end (or start) lies within a few float
 * steps of a node plane of a hull, inside that node's region, from near
 * and from up to 131,072 units away, each checked against the promises of
 * bsp_trace_line that need no brute force:
 *   - no hit: fraction 1, end is the given end bit for bit, and it is free;
 *   - a hit: the end is free (unless the sweep started in solid and found
 *     no free point, then fraction 0 and end = start);
 *   - start_solid is the contents of start, all_solid implies both ends
 *     solid, end = start.
 * "Free" is bsp_point_contents outside BSP_BLOCK_DEFAULT. A move from the
 * same start towards the same end (every 8th sweep) must end free.
 * Shared by tests/test_nearplane.c (make test) and the soak program. */
#ifndef BSP_NEARPLANE_H
#define BSP_NEARPLANE_H

#include "bsphull.h"

#include <stdint.h>

typedef struct bsp_nearplane_stats {
    uint64_t traces;         /* sweeps made */
    uint64_t hits;           /* of them with fraction < 1 */
    uint64_t start_solid;    /* of them starting in solid */
    uint64_t moves;          /* bsp_move calls made */
    uint64_t violations;     /* sweeps or moves that broke a promise */
    uint64_t first_bad;      /* index of the first violation (when violations > 0) */
    float bad_start[3], bad_end[3];
    int bad_hull;
} bsp_nearplane_stats;

/* n sweeps over the hulls of submodel 0 of m in turn, seeded; adds to st
 * (zero it first). Returns 0, or -1 when out of memory. */
int bsp_nearplane_run(const bsp_model *m, uint64_t seed, uint64_t n, bsp_nearplane_stats *st);

/* The soak's generated terrain: a seeded heightfield of triangular prism
 * brushes (malloc'd .map text, *len its length); NULL when out of memory. */
char *bsp_nearplane_level(uint64_t seed, size_t *len);

#endif
