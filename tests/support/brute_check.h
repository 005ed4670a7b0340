/* One compiled sweep checked against brute-force sweeps over the brushes
 * (brute_sweep.h), for tests and soaks. Plain C, no cmocka. */
#ifndef BSP_BRUTE_CHECK_H
#define BSP_BRUTE_CHECK_H

#include "brute_sweep.h"

#include <stddef.h>

/* What the checks saw, so a test can insist that its seeds exercise each
 * case (a check that never meets a hit or a start in solid proves little). */
typedef struct bsp_check_counts {
    long traces;      /* sweeps checked */
    long hits;        /* fraction < 1 */
    long planes;      /* hits whose plane was compared with the brute contact's */
    long started;     /* start_solid reported */
    long start_solid; /* start_solid compared where brute force is unambiguous */
    long all_solid;   /* all_solid compared where brute force is unambiguous, and true */
} bsp_check_counts;

/* Traces a -> b in hull h of m and compares with brute force over s (the
 * hull's brushes, already expanded for a box hull), whose boundaries the
 * tree reproduces to within tol. Brute force runs with the brushes grown
 * and shrunk by tol: what the shrunk brushes block must be blocked, what
 * the grown ones leave free must be free. That covers start_solid,
 * all_solid (blocked along the whole segment), the first hit, the end
 * lying within the skin of the brute contact and the hit plane on a face
 * away from edges and seams, and the end never in solid. Returns NULL, or
 * a one-line message in buf naming what differs. */
const char *bsp_check_trace(const bsp_model *m, const bsp_hull *h, const bsp_sweep_set *s,
                            const float a[3], const float b[3], double tol,
                            bsp_check_counts *counts, char *buf, size_t cap);

/* The same for a sweep already made (tr), its end checked by blocked(ctx,
 * p) (1 when p is in solid): for sweeps that are not through one hull. */
const char *bsp_check_trace_result(bsp_trace tr, int (*blocked)(const void *ctx, const float p[3]),
                                   const void *ctx, const bsp_sweep_set *s, const float a[3], const float b[3],
                                   double tol, bsp_check_counts *counts, char *buf, size_t cap);

#endif
