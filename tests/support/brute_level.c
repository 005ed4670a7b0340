/* Levels against brute force (brute_level.h). */
#include "brute_level.h"

#include "brute.h"
#include "bsphull_compile.h"
#include "testutil.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define E BSP_CONTENTS_EMPTY
#define S BSP_CONTENTS_SOLID

typedef struct bsp_level {
    const char *label;
    uint64_t seed;
    bsp_compile_options o;
    bsp_model *m;
    const bsp_model *given; /* checked instead of compiling the text (not freed) */
    int keep_going;         /* count disagreements instead of stopping at the first */
    long disagreements;
    bsp_brute *brute;
    bsp_sweep_set sets[BSP_MAX_HULLS]; /* world brushes of each hull, expanded */
    float mins[3], maxs[3];            /* world bounds */
    char *msg;
    size_t cap;
} bsp_level;

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static int bsp_level_fail(bsp_level *lv, const char *fmt, ...)
{
    if (lv->disagreements > 0)
        return -1; /* keep_going: the first message stays */
    int n = snprintf(lv->msg, lv->cap, "%s seed %llu: ", lv->label, (unsigned long long)lv->seed);
    va_list ap;
    va_start(ap, fmt);
    if (n >= 0 && (size_t)n < lv->cap)
        vsnprintf(lv->msg + n, lv->cap - (size_t)n, fmt, ap);
    va_end(ap);
    return -1;
}

static void bsp_level_free(bsp_level *lv)
{
    for (int h = 0; h < lv->o.num_hulls; h++)
        bsp_sweep_set_free(&lv->sets[h]);
    bsp_brute_free(lv->brute);
    if (lv->m != lv->given)
        bsp_model_free(lv->m);
}

/* After a failed check: -1 stops the level; with keep_going the
 * disagreement is counted and the checks go on. */
static int bsp_level_disagree(bsp_level *lv)
{
    lv->disagreements++;
    return lv->keep_going ? 0 : -1;
}

static int bsp_level_load(bsp_level *lv, const char *text, size_t len)
{
    bsp_error err;
    if (lv->given)
        lv->m = (bsp_model *)lv->given;
    else if (!(lv->m = bsp_compile_map(text, len, &lv->o, &err)))
        return bsp_level_fail(lv, "compile failed: %s", err.message);
    if (!(lv->brute = bsp_brute_create(text, len)))
        return bsp_level_fail(lv, "brute force cannot read the level");
    for (int h = 0; h < lv->o.num_hulls; h++) {
        bsp_sweep_set_init(&lv->sets[h]);
        int skipped = h == 0 ? bsp_sweep_set_from_brute(lv->brute, 0, &lv->sets[h])
                             : bsp_sweep_set_expand_brute(lv->brute, 0, lv->o.hull_mins[h], lv->o.hull_maxs[h],
                                                          &lv->sets[h]);
        if (skipped < 0)
            return bsp_level_fail(lv, "out of memory");
    }
    if (bsp_model_submodel_bounds(lv->m, 0, lv->mins, lv->maxs) != BSP_OK)
        return bsp_level_fail(lv, "no world bounds");
    return 0;
}

/* Uniform over the world's bounds (padded), or near one of its brushes. */
static void bsp_level_point(const bsp_level *lv, bsp_test_rng *r, int near, float p[3])
{
    int nb = lv->brute->num_brushes;
    const bsp_brute_brush *b = NULL;
    for (int tries = 0; near && nb && tries < 16 && !b; tries++) {
        b = &lv->brute->brushes[bsp_test_rng_int(r, 0, nb - 1)];
        if (b->submodel != 0)
            b = NULL;
    }
    for (int k = 0; k < 3; k++)
        p[k] = b ? (float)bsp_test_rng_uniform(r, b->mins[k] - 40, b->maxs[k] + 40)
                 : (float)bsp_test_rng_uniform(r, lv->mins[k] - 96, lv->maxs[k] + 96);
}

static int bsp_level_box_inside(const bsp_level *lv, int a, int b)
{
    for (int k = 0; k < 3; k++)
        if (lv->o.hull_mins[a][k] < lv->o.hull_mins[b][k] || lv->o.hull_maxs[a][k] > lv->o.hull_maxs[b][k])
            return 0;
    return 1;
}

static int bsp_level_is_point_hull(const bsp_level *lv, int h)
{
    for (int k = 0; k < 3; k++)
        if (lv->o.hull_mins[h][k] != 0 || lv->o.hull_maxs[h][k] != 0)
            return 0;
    return 1;
}

/* Brute force: is the box [p + mins - g, p + maxs + g] of hull h blocked
 * (g < 0 shrinks); *margin (may be NULL) as bsp_brute_contents. */
static int bsp_level_brute(const bsp_level *lv, int h, const double p[3], double g, double *margin)
{
    double mins[3], maxs[3];
    for (int k = 0; k < 3; k++) {
        mins[k] = lv->o.hull_mins[h][k] - g;
        maxs[k] = lv->o.hull_maxs[h][k] + g;
    }
    return bsp_brute_contents(lv->brute, 0, mins, maxs, p, margin);
}

/* One point in every hull, and nesting. */
static int bsp_level_point_check(bsp_level *lv, const float pf[3], bsp_level_counts *st)
{
    int nh = lv->o.num_hulls;
    const double p[3] = {pf[0], pf[1], pf[2]};
    int got[BSP_MAX_HULLS];
    double margin[BSP_MAX_HULLS];
    for (int h = 0; h < nh; h++) {
        got[h] = bsp_point_contents(lv->m, bsp_model_hull(lv->m, 0, h), pf);
        int want = bsp_level_brute(lv, h, p, 0, &margin[h]);
        st->points++;
        if (bsp_level_is_point_hull(lv, h)) {
            if (margin[h] >= BSP_LEVEL_TOL && got[h] != want)
                return bsp_level_fail(lv, "hull %d: point (%.9g %.9g %.9g): compiled %d, brute force %d "
                                          "(margin %g)",
                                      h, p[0], p[1], p[2], got[h], want, margin[h]);
            continue;
        }
        if (got[h] == S && bsp_level_brute(lv, h, p, BSP_LEVEL_TOL, NULL) != S)
            return bsp_level_fail(lv, "hull %d: point (%.9g %.9g %.9g) solid, but no brush within the box "
                                      "(phantom solid)",
                                  h, p[0], p[1], p[2]);
        if (got[h] == E && bsp_level_brute(lv, h, p, -BSP_LEVEL_TOL, NULL) != E)
            return bsp_level_fail(lv, "hull %d: point (%.9g %.9g %.9g) empty, but a brush overlaps the "
                                      "shrunk box (crack)",
                                  h, p[0], p[1], p[2]);
        if (got[h] != S && got[h] != E)
            return bsp_level_fail(lv, "hull %d: box hull contents %d", h, got[h]);
        st->box_solid += got[h] == S;
        st->box_empty += got[h] == E;
    }
    /* Nesting, away from A's boundary (B's may coincide with it, e.g.
     * the same mins.z). */
    for (int a = 0; a < nh; a++) {
        int a_point = bsp_level_is_point_hull(lv, a);
        int a_solid = got[a] == S || (a_point && got[a] == BSP_CONTENTS_SKY);
        if (!a_solid || margin[a] < BSP_LEVEL_TOL)
            continue;
        for (int b = 0; b < nh; b++) {
            if (b == a || bsp_level_is_point_hull(lv, b) || !bsp_level_box_inside(lv, a, b))
                continue;
            if (got[b] != S)
                return bsp_level_fail(lv, "point (%.9g %.9g %.9g) solid in hull %d, %d in hull %d around it",
                                      p[0], p[1], p[2], a, got[b], b);
            st->nested++;
            st->point_solid += a_point;
        }
    }
    return 0;
}

static int bsp_level_points(bsp_level *lv, int n, bsp_level_counts *st)
{
    bsp_test_rng r;
    bsp_test_rng_seed(&r, lv->seed);
    for (int i = 0; i < n; i++) {
        float p[3];
        bsp_level_point(lv, &r, i & 1, p);
        if (bsp_level_point_check(lv, p, st) != 0 && bsp_level_disagree(lv) != 0)
            return -1;
    }
    return 0;
}

/* n sweeps per hull; half start in solid (the hull's own contents decide,
 * up to 64 tries), half are short (up to 64 units). */
static int bsp_level_sweeps(bsp_level *lv, int n, bsp_level_counts *st)
{
    bsp_test_rng r;
    bsp_test_rng_seed(&r, lv->seed ^ 0x5eedull);
    char why[768];
    for (int h = 0; h < lv->o.num_hulls; h++) {
        const bsp_hull *hull = bsp_model_hull(lv->m, 0, h);
        for (int i = 0; i < n; i++) {
            float a[3], b[3];
            bsp_level_point(lv, &r, 1, a);
            for (int tries = 0; (i & 2) && tries < 64 && bsp_point_contents(lv->m, hull, a) != S; tries++)
                bsp_level_point(lv, &r, 1, a);
            if (i & 1) {
                double l = bsp_test_rng_uniform(&r, 0.5, 64);
                for (int k = 0; k < 3; k++)
                    b[k] = a[k] + (float)(l * bsp_test_rng_uniform(&r, -1, 1));
            } else {
                bsp_level_point(lv, &r, i & 4, b);
            }
            if (bsp_check_trace(lv->m, hull, &lv->sets[h], a, b, BSP_LEVEL_TOL, &st->sweeps, why, sizeof why)) {
                bsp_level_fail(lv, "hull %d sweep %d: %s", h, i, why);
                if (bsp_level_disagree(lv) != 0)
                    return -1;
            }
        }
    }
    return 0;
}

static int bsp_level_run(bsp_level *lv, const char *text, size_t len, int points, int sweeps,
                         bsp_level_counts *counts)
{
    int status = bsp_level_load(lv, text, len);
    if (status == 0)
        status = bsp_level_points(lv, points, counts);
    if (status == 0)
        status = bsp_level_sweeps(lv, sweeps, counts);
    counts->disagreements += lv->disagreements;
    bsp_level_free(lv);
    return status;
}

int bsp_check_level(const char *label, uint64_t seed, const char *text, size_t len, int points, int sweeps,
                    bsp_level_counts *counts, char *msg, size_t cap)
{
    bsp_level lv;
    memset(&lv, 0, sizeof lv);
    lv.label = label;
    lv.seed = seed;
    lv.o = bsp_default_compile_options();
    lv.msg = msg;
    lv.cap = cap;
    return bsp_level_run(&lv, text, len, points, sweeps, counts);
}

int bsp_check_level_model(const char *label, uint64_t seed, const bsp_model *m, const bsp_compile_options *o,
                          const char *text, size_t len, int points, int sweeps, int keep_going,
                          bsp_level_counts *counts, char *msg, size_t cap)
{
    bsp_level lv;
    memset(&lv, 0, sizeof lv);
    lv.label = label;
    lv.seed = seed;
    lv.o = *o;
    lv.given = m;
    lv.keep_going = keep_going;
    lv.msg = msg;
    lv.cap = cap;
    if (cap)
        msg[0] = 0;
    int status = bsp_level_run(&lv, text, len, points, sweeps, counts);
    return status != 0 || lv.disagreements > 0 ? -1 : 0;
}
