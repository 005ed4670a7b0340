/* A compiled sweep against brute-force sweeps (brute_check.h). */
#include "brute_check.h"

#include <math.h>
#include <stdio.h>

typedef struct bsp_check_hull {
    const bsp_model *m;
    const bsp_hull *h;
} bsp_check_hull;

static int bsp_check_hull_blocked(const void *ctx, const float p[3])
{
    const bsp_check_hull *c = ctx;
    return bsp_sweep_blocked(c->m, c->h, p);
}

const char *bsp_check_trace(const bsp_model *m, const bsp_hull *h, const bsp_sweep_set *s,
                            const float a[3], const float b[3], double tol,
                            bsp_check_counts *counts, char *buf, size_t cap)
{
    bsp_check_hull c = {m, h};
    return bsp_check_trace_result(bsp_trace_line(m, h, a, b), bsp_check_hull_blocked, &c, s, a, b, tol, counts,
                                  buf, cap);
}

const char *bsp_check_trace_result(bsp_trace tr, int (*blocked)(const void *ctx, const float p[3]),
                                   const void *ctx, const bsp_sweep_set *s, const float a[3], const float b[3],
                                   double tol, bsp_check_counts *counts, char *buf, size_t cap)
{
    double sa[3] = {a[0], a[1], a[2]}, sb[3] = {b[0], b[1], b[2]};
    double dd[3] = {sb[0] - sa[0], sb[1] - sa[1], sb[2] - sa[2]};
    double len = sqrt(dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2]);
    bsp_sweep_hit outer = bsp_sweep_segment(s, sa, sb, BSP_BLOCK_DEFAULT, tol);
    bsp_sweep_hit inner = bsp_sweep_segment(s, sa, sb, BSP_BLOCK_DEFAULT, -tol);
    bsp_sweep_hit exact = bsp_sweep_segment(s, sa, sb, BSP_BLOCK_DEFAULT, 0);
    const char *why = NULL;
    counts->traces++;
    if (tr.status != BSP_OK)
        why = "status";
    else if (!tr.start_solid && blocked(ctx, tr.end))
        why = "end in solid";
    else if (inner.start_solid && !tr.start_solid)
        why = "missed start solid";
    else if (!outer.start_solid && tr.start_solid)
        why = "false start solid";
    else if (inner.all_solid && !tr.all_solid)
        why = "left solid where brute force stays inside (a crack)";
    else if (!outer.all_solid && tr.all_solid)
        why = "all solid where brute force leaves solid";
    else if (!inner.start_solid && !outer.start_solid) {
        /* dn: approach to the brute plane per unit fraction */
        double dn = -(exact.normal[0] * dd[0] + exact.normal[1] * dd[1] + exact.normal[2] * dd[2]);
        /* the grown brushes' contact lies before the exact one by at most
         * tol / dn; the shrunk ones' after by as much */
        int clear = exact.hit && inner.hit && outer.hit && exact.margin > 10 * tol && dn > 0.05 * len &&
                    (inner.t - outer.t) * dn < 4 * tol;
        if (inner.hit && !(tr.fraction < 1.0f))
            why = "missed hit";
        else if (inner.hit && tr.fraction > inner.t + 1e-6)
            why = "stopped beyond the brute hit";
        else if (!outer.hit && tr.fraction < 1.0f)
            why = "hit where brute force has none";
        else if (clear && tr.fraction > 0) {
            /* backed off along the segment by skin / dn, plus the tolerance */
            double back = (exact.t - tr.fraction) * dn;
            if (back > BSP_SKIN_MAX + 2 * tol || back < -2 * tol)
                why = "not within the skin of the brute contact";
        }
        if (!why && clear && tr.fraction < 1.0f) {
            double dot = exact.normal[0] * tr.plane.normal[0] + exact.normal[1] * tr.plane.normal[1] +
                         exact.normal[2] * tr.plane.normal[2];
            counts->planes++;
            if (dot < 1 - 1e-4)
                why = "different plane";
        }
    }
    counts->hits += tr.fraction < 1.0f;
    counts->started += tr.start_solid;
    counts->start_solid += inner.start_solid == outer.start_solid;
    counts->all_solid += inner.all_solid && outer.all_solid;
    if (!why)
        return NULL;
    snprintf(buf, cap,
             "%s: (%.9g %.9g %.9g) -> (%.9g %.9g %.9g): fraction %.9g start_solid %d all_solid %d "
             "plane (%.6g %.6g %.6g %.6g); brute inner %d %.9g solid %d/%d, outer %d %.9g solid %d/%d, "
             "exact %d %.9g margin %.3g normal (%.6g %.6g %.6g)",
             why, a[0], a[1], a[2], b[0], b[1], b[2], tr.fraction, tr.start_solid, tr.all_solid,
             tr.plane.normal[0], tr.plane.normal[1], tr.plane.normal[2], tr.plane.dist, inner.hit, inner.t,
             inner.start_solid, inner.all_solid, outer.hit, outer.t, outer.start_solid, outer.all_solid,
             exact.hit, exact.t, exact.margin, exact.normal[0], exact.normal[1], exact.normal[2]);
    return buf;
}
