/* Quake-family .bsp import (src/quake_bsp.c): the levels of tests/data
 * compiled by ericw-tools' qbsp (tests/data/README.md) against bsphull's own
 * compile of the same .map and against brute force over its brushes; the
 * formats against each other; every structural error of the reader. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brute.h"
#include "brute_sweep.h"
#include "bytes.h"
#include "map.h"
#include "model.h"
#include "quake_bsp.h"
#include "testutil.h"

#define E BSP_CONTENTS_EMPTY
#define S BSP_CONTENTS_SOLID

/* ---- helpers -------------------------------------------------------------------- */

static unsigned char *bsp_q_read(const char *path, size_t *len)
{
    char *d = bsp_test_read_file(path, len);
    if (!d)
        fail_msg("cannot read %s (tests run from tests/)", path);
    return (unsigned char *)d;
}

static bsp_model *bsp_q_import(const char *path)
{
    size_t len;
    unsigned char *d = bsp_q_read(path, &len);
    bsp_error err;
    bsp_model *m = bsp_model_from_quake_bsp(d, len, &err);
    if (!m)
        fail_msg("%s: import failed: %s (%s)", path, err.message, bsp_status_name(err.status));
    free(d);
    return m;
}

/* bsphull's compile of a .map with the hull boxes of an imported model. */
static bsp_model *bsp_q_compile_like(const char *text, size_t len, const bsp_model *q)
{
    bsp_compile_options o = bsp_default_compile_options();
    bsp_model_info qi = bsp_model_get_info(q);
    o.num_hulls = qi.num_hulls;
    for (int h = 0; h < qi.num_hulls; h++) {
        const bsp_hull *qh = bsp_model_hull(q, 0, h);
        memcpy(o.hull_mins[h], qh->mins, sizeof o.hull_mins[h]);
        memcpy(o.hull_maxs[h], qh->maxs, sizeof o.hull_maxs[h]);
    }
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, &o, &err);
    if (!m)
        fail_msg("compile failed: %s (%s)", err.message, bsp_status_name(err.status));
    return m;
}

static void bsp_q_random_unit(bsp_test_rng *r, double d[3])
{
    double n2;
    do {
        for (int k = 0; k < 3; k++)
            d[k] = bsp_test_rng_uniform(r, -1, 1);
        n2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    } while (n2 < 0.01 || n2 > 1);
    for (int k = 0; k < 3; k++)
        d[k] /= sqrt(n2);
}

/* Where the free space around p (in hull h of the compile c) leads, looking
 * along 26 directions: 2 when a segment leaves the level's bounds
 * unblocked (p is outside the walls), 1 when every free stretch stays in
 * solid of the imported hull qh (p is in a pocket that qbsp filled: its
 * default fill makes solid whatever no entity can reach), 0 when a free
 * stretch reaches open space of the import (the two disagree inside). */
static int bsp_q_free_space(const bsp_model *c, const bsp_hull *h, const bsp_model *q, const bsp_hull *qh,
                            const double p[3])
{
    const float start[3] = {(float)p[0], (float)p[1], (float)p[2]};
    int pocket = 1;
    for (int dx = -1; dx <= 1; dx++)
        for (int dy = -1; dy <= 1; dy++)
            for (int dz = -1; dz <= 1; dz++) {
                if (!dx && !dy && !dz)
                    continue;
                const float d[3] = {(float)dx, (float)dy, (float)dz};
                float end[3];
                for (int k = 0; k < 3; k++)
                    end[k] = start[k] + 16384.0f * d[k];
                bsp_trace t = bsp_trace_line(c, h, start, end);
                if (t.status != BSP_OK)
                    continue;
                if (t.fraction == 1.0f)
                    return 2;
                float reach = 16384.0f * t.fraction - 0.1f;
                for (int i = 1; i <= 64 && pocket; i++) {
                    float at[3];
                    for (int k = 0; k < 3; k++)
                        at[k] = start[k] + d[k] * reach * (float)i / 64.0f;
                    if (bsp_point_contents(q, qh, at) != S)
                        pocket = 0;
                }
            }
    return pocket;
}

/* ---- point hull: imported against bsphull's compile ------------------------------ */

typedef struct bsp_q_point_stats {
    int inside;      /* points where the imported hull is not solid */
    int near;        /* of those, skipped within 0.01 of a brush boundary */
    int filled;      /* imported solid, compiled open: outside the walls */
    int pockets;     /* imported solid, compiled open: a pocket no entity reaches */
    int unexplained; /* imported solid, compiled open, neither */
} bsp_q_point_stats;

/* Compares submodel `sub` of the compile with model `qsub` of the import at
 * n points in the model's bounds. Inside the level (the imported hull not
 * solid) both must agree away from boundaries; where only the import is
 * solid the point must lie outside the walls (qbsp fills the outside). */
static bsp_q_point_stats bsp_q_check_points(const char *label, const char *map_path, const char *bsp_path, int sub,
                                            int qsub, int hull, int n, uint64_t seed)
{
    bsp_q_point_stats st = {0, 0, 0, 0, 0};
    size_t len;
    char *text = (char *)bsp_q_read(map_path, &len);
    bsp_model *q = bsp_q_import(bsp_path);
    bsp_model *c = bsp_q_compile_like(text, len, q);
    bsp_brute *brute = bsp_brute_create(text, len);
    assert_non_null(brute);
    const bsp_hull *qh = bsp_model_hull(q, qsub, hull), *ch = bsp_model_hull(c, sub, hull);
    const bsp_hull *cw = bsp_model_hull(c, 0, hull);
    assert_non_null(qh);
    assert_non_null(ch);
    float bmins[3], bmaxs[3];
    assert_int_equal(bsp_model_submodel_bounds(q, qsub, bmins, bmaxs), BSP_OK);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    double mins[3], maxs[3];
    for (int k = 0; k < 3; k++) {
        mins[k] = qh->mins[k];
        maxs[k] = qh->maxs[k];
    }
    for (int i = 0; i < n; i++) {
        double p[3];
        for (int k = 0; k < 3; k++)
            p[k] = bsp_test_rng_uniform(&r, bmins[k] - 8 - maxs[k], bmaxs[k] + 8 - mins[k]);
        const float pf[3] = {(float)p[0], (float)p[1], (float)p[2]};
        int qc = bsp_point_contents(q, qh, pf), cc = bsp_point_contents(c, ch, pf);
        if (qc != S)
            st.inside++;
        if (qc == cc)
            continue;
        double margin;
        bsp_brute_contents(brute, sub, mins, maxs, p, &margin);
        if (margin < 0.01) {
            st.near++;
            continue;
        }
        if (qc == S && sub == 0) {
            int where = bsp_q_free_space(c, cw, q, qh, p);
            st.filled += where == 2;
            st.pockets += where == 1;
            st.unexplained += where == 0;
            if (where == 0)
                printf("%s: point (%.9g %.9g %.9g) imported solid, compiled %d, reaches open space\n", label, p[0],
                       p[1], p[2], cc);
            continue;
        }
        fail_msg("%s seed %llu submodel %d hull %d: point (%.9g %.9g %.9g): imported %d, compiled %d (margin %g)", label,
                 (unsigned long long)seed, sub, hull, p[0], p[1], p[2], qc, cc, margin);
    }
    printf("%s submodel %d hull %d: %d points, %d inside, %d within 0.01 of a boundary; imported solid, compiled open: "
           "%d outside the walls, %d in pockets no entity reaches (qbsp fills both), %d unexplained\n",
           label, sub, hull, n, st.inside, st.near, st.filled, st.pockets, st.unexplained);
    bsp_brute_free(brute);
    bsp_model_free(c);
    bsp_model_free(q);
    free(text);
    return st;
}

/* Every hull of the small levels, point and boxes */
static void test_hulls_agree_with_compile(void **state)
{
    (void)state;
    static const char *const levels[] = {"room", "stairs", "ramps", "rotated", "water", "clip", "door"};
    for (size_t i = 0; i < sizeof levels / sizeof levels[0]; i++)
        for (int h = 0; h < 3; h++) {
            char mp[64], bp[64];
            snprintf(mp, sizeof mp, "data/%s.map", levels[i]);
            snprintf(bp, sizeof bp, "data/%s.bsp", levels[i]);
            bsp_q_point_stats st = bsp_q_check_points(levels[i], mp, bp, 0, 0, h, 3000, 100 + 3 * i + (uint64_t)h);
            assert_true(st.inside > 300);
            assert_int_equal(st.unexplained, 0);
        }
    /* door.map: the func_door is bsphull's submodel 1 and the file's model 1 */
    for (int h = 0; h < 3; h++) {
        bsp_q_point_stats st = bsp_q_check_points("door", "data/door.map", "data/door.bsp", 1, 1, h, 1000, 7);
        assert_int_equal(st.unexplained, 0);
    }
}

static void test_e1m1_hulls_agree_with_compile(void **state)
{
    (void)state;
    for (int h = 0; h < 3; h++) {
        bsp_q_point_stats st = bsp_q_check_points("e1m1", "data/e1m1.map", "data/e1m1.bsp", 0, 0, h, 20000, 11 + (uint64_t)h);
        assert_true(st.inside > 300);
        assert_int_equal(st.unexplained, 0);
    }
}

/* ---- box hulls: Quake's bulge ---------------------------------------------------- */

typedef struct bsp_q_bulge {
    int rays;          /* segments from free points inside the level */
    int hits;          /* of those, stopped by the imported hull */
    int bulged;        /* imported stop more than 0.01 short of the brushes */
    double max_gap;    /* largest gap between the box at the imported stop and the brushes */
    double sum_gap;    /* over the bulged stops */
    double bsp_max_gap;/* the same for bsphull's exact hull */
    int overshoot;     /* imported stop inside the brushes by more than 0.01 */
} bsp_q_bulge;

/* Sweeps n random segments of length 128 from points where the box is free
 * (brute force) and the imported hull is empty, through the imported hull
 * and bsphull's hull for the same box, both with a skin of 1/1024, and measures at
 * each stop the gap between the box and the nearest brush (brute force's
 * separating-axis distance): zero for an exact hull, Quake's bulge where
 * its hull stops the box early. */
static bsp_q_bulge bsp_q_measure_bulge(const char *label, const char *map_path, const char *bsp_path, int hull,
                                       int aim, int n, uint64_t seed)
{
    bsp_q_bulge b;
    memset(&b, 0, sizeof b);
    size_t len;
    char *text = (char *)bsp_q_read(map_path, &len);
    bsp_model *q = bsp_q_import(bsp_path);
    bsp_model *c = bsp_q_compile_like(text, len, q);
    bsp_brute *brute = bsp_brute_create(text, len);
    assert_non_null(brute);
    const bsp_hull *qh = bsp_model_hull(q, 0, hull), *ch = bsp_model_hull(c, 0, hull);
    double mins[3], maxs[3];
    for (int k = 0; k < 3; k++) {
        mins[k] = qh->mins[k];
        maxs[k] = qh->maxs[k];
    }
    float bmins[3], bmaxs[3];
    bsp_model_submodel_bounds(q, 0, bmins, bmaxs);
    bsp_trace_options to = bsp_default_trace_options();
    to.skin = 1.0f / 1024; /* the stop lies this far in front of the plane hit */
    to.blocking = BSP_CONTENTS_BIT(BSP_CONTENTS_SOLID);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    int tries = 0;
    while (b.rays < n && tries++ < 200 * n) {
        double p[3], d[3], margin, length = 128;
        if (aim) {
            /* towards a point on a random brush edge, from up to 96 units away */
            const bsp_brute_brush *br = &brute->brushes[bsp_test_rng_int(&r, 0, brute->num_brushes - 1)];
            if (br->submodel != 0 || br->num_edges == 0)
                continue;
            const int *e = br->edges[bsp_test_rng_int(&r, 0, br->num_edges - 1)];
            double u = bsp_test_rng_uniform(&r, 0, 1), x[3];
            for (int k = 0; k < 3; k++)
                x[k] = br->vertices[e[0]][k] + u * (br->vertices[e[1]][k] - br->vertices[e[0]][k]);
            bsp_q_random_unit(&r, d);
            double dist = bsp_test_rng_uniform(&r, 8, 96);
            for (int k = 0; k < 3; k++) {
                p[k] = x[k] + dist * d[k];
                d[k] = -d[k];
            }
            length = 2 * dist;
        } else {
            for (int k = 0; k < 3; k++)
                p[k] = bsp_test_rng_uniform(&r, bmins[k], bmaxs[k]);
            bsp_q_random_unit(&r, d);
        }
        const float pf[3] = {(float)p[0], (float)p[1], (float)p[2]};
        if (bsp_point_contents(q, qh, pf) != E || bsp_brute_contents(brute, 0, mins, maxs, p, &margin) != E ||
            margin < 0.01)
            continue;
        const float ef[3] = {(float)(p[0] + length * d[0]), (float)(p[1] + length * d[1]),
                             (float)(p[2] + length * d[2])};
        b.rays++;
        bsp_trace tq = bsp_trace_line_ex(q, qh, pf, ef, &to), tc = bsp_trace_line_ex(c, ch, pf, ef, &to);
        assert_int_equal(tq.status, BSP_OK);
        assert_int_equal(tc.status, BSP_OK);
        if (tc.fraction < 1) {
            const double e[3] = {tc.end[0], tc.end[1], tc.end[2]};
            int cont = bsp_brute_contents(brute, 0, mins, maxs, e, &margin);
            double gap = cont == E ? margin : 0;
            if (gap > b.bsp_max_gap)
                b.bsp_max_gap = gap;
        }
        if (tq.fraction < 1) {
            b.hits++;
            const double e[3] = {tq.end[0], tq.end[1], tq.end[2]};
            int cont = bsp_brute_contents(brute, 0, mins, maxs, e, &margin);
            if (cont != E && margin > 0.01)
                b.overshoot++;
            double gap = cont == E ? margin : 0;
            if (gap > 0.01) {
                b.bulged++;
                b.sum_gap += gap;
            }
            if (gap > b.max_gap)
                b.max_gap = gap;
        }
    }
    assert_int_equal(b.rays, n);
    printf("%s hull %d, %s: %d segments, %d stopped by qbsp's hull, %d of them more than 0.01 short "
           "(largest gap %.4g, mean %.4g), %d inside a brush; bsphull's exact hull: largest gap %.4g\n",
           label, hull, aim ? "aimed at brush edges" : "random", b.rays, b.hits, b.bulged, b.max_gap, b.bulged ? b.sum_gap / b.bulged : 0.0, b.overshoot,
           b.bsp_max_gap);
    bsp_brute_free(brute);
    bsp_model_free(c);
    bsp_model_free(q);
    free(text);
    return b;
}

static void test_box_hulls_bulge_only_at_slopes(void **state)
{
    (void)state;
    /* only axial faces: qbsp's hulls are exact */
    static const char *const axial[] = {"room", "stairs", "water", "clip"};
    for (size_t i = 0; i < sizeof axial / sizeof axial[0]; i++)
        for (int h = 1; h <= 2; h++) {
            char mp[64], bp[64];
            snprintf(mp, sizeof mp, "data/%s.map", axial[i]);
            snprintf(bp, sizeof bp, "data/%s.bsp", axial[i]);
            bsp_q_bulge b = bsp_q_measure_bulge(axial[i], mp, bp, h, 1, 1500, 200 + i);
            assert_true(b.hits > 100);
            assert_int_equal(b.bulged, 0);
            assert_int_equal(b.overshoot, 0);
            assert_true(b.bsp_max_gap <= 0.01);
        }
    static const char *const sloped[] = {"ramps", "rotated"};
    for (size_t i = 0; i < sizeof sloped / sizeof sloped[0]; i++)
        for (int h = 1; h <= 2; h++) {
            char mp[64], bp[64];
            snprintf(mp, sizeof mp, "data/%s.map", sloped[i]);
            snprintf(bp, sizeof bp, "data/%s.bsp", sloped[i]);
            bsp_q_bulge b = bsp_q_measure_bulge(sloped[i], mp, bp, h, 1, 3000, 300 + i);
            assert_int_equal(b.overshoot, 0);
            assert_true(b.bsp_max_gap <= 0.01);
        }
}

static void test_e1m1_box_hulls_bulge(void **state)
{
    (void)state;
    for (int h = 1; h <= 2; h++) {
        bsp_q_bulge b = bsp_q_measure_bulge("e1m1", "data/e1m1.map", "data/e1m1.bsp", h, 1, 3000, 400 + h);
        assert_true(b.hits > 300);
        assert_true(b.bsp_max_gap <= 0.01);
    }
}


/* ---- formats -------------------------------------------------------------------- */

/* The .bsph image of a model, for comparing two imports byte by byte. */
static void *bsp_q_image(const bsp_model *m, size_t *size)
{
    void *out = NULL;
    bsp_error err;
    *size = bsp_model_to_memory(m, &out, &err);
    assert_true(*size > 0);
    return out;
}

static void bsp_q_assert_same_model(const char *a, const char *b)
{
    bsp_model *ma = bsp_q_import(a), *mb = bsp_q_import(b);
    size_t na, nb;
    void *ia = bsp_q_image(ma, &na), *ib = bsp_q_image(mb, &nb);
    if (na != nb || memcmp(ia, ib, na) != 0)
        fail_msg("%s and %s import to different models (%zu and %zu bytes)", a, b, na, nb);
    bsp_free(ia);
    bsp_free(ib);
    bsp_model_free(ma);
    bsp_model_free(mb);
}

/* qbsp writes the same trees in every format: the imports are identical. */
static void test_formats_give_one_model(void **state)
{
    (void)state;
    bsp_q_assert_same_model("data/ramps.bsp", "data/ramps-bsp2.bsp");
    bsp_q_assert_same_model("data/ramps.bsp", "data/ramps-2psb.bsp");
    bsp_q_assert_same_model("data/e1m1.bsp", "data/e1m1-bsp2.bsp");
}

static void test_formats_and_counts(void **state)
{
    (void)state;
    static const struct {
        const char *path;
        int format, submodels, hulls, planes, nodes;
    } files[] = {
        {"data/e1m1.bsp", BSP_QUAKE_BSP29, 58, 3, 1464, 10816},
        {"data/e1m1-bsp2.bsp", BSP_QUAKE_BSP2, 58, 3, 1464, 10816},
        {"data/ramps.bsp", BSP_QUAKE_BSP29, 1, 3, 50, 73},
        {"data/ramps-2psb.bsp", BSP_QUAKE_2PSB, 1, 3, 50, 73},
        {"data/ramps-hl.bsp", BSP_QUAKE_BSP30, 1, 4, 62, 101},
        {"data/door.bsp", BSP_QUAKE_BSP29, 3, 3, 56, 89},
    };
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        size_t len;
        unsigned char *d = bsp_q_read(files[i].path, &len);
        bsp_quake_bsp q;
        bsp_error err;
        assert_int_equal(bsp_quake_bsp_read(d, len, &q, &err), BSP_OK);
        assert_int_equal(q.format, files[i].format);
        assert_int_equal((int)q.num_models, files[i].submodels);
        assert_int_equal(q.num_hulls, files[i].hulls);
        bsp_model *m = bsp_quake_bsp_model(&q, &err);
        assert_non_null(m);
        bsp_model_info info = bsp_model_get_info(m);
        assert_int_equal(info.num_submodels, files[i].submodels);
        assert_int_equal(info.num_hulls, files[i].hulls);
        assert_int_equal(info.num_planes, files[i].planes);
        assert_int_equal(info.num_nodes, files[i].nodes);
        bsp_model_free(m);
        bsp_quake_bsp_free(&q);
        free(d);
    }
    assert_string_equal(bsp_quake_format_name(BSP_QUAKE_2PSB), "2PSB");
    assert_string_equal(bsp_quake_format_name(0), "unknown");
}

/* Half-Life's four hulls, with their boxes, against bsphull's compile for
 * the same boxes and brute force */
static void test_half_life_hulls(void **state)
{
    (void)state;
    bsp_model *m = bsp_q_import("data/ramps-hl.bsp");
    static const float want[4][2][3] = {{{0, 0, 0}, {0, 0, 0}},
                                        {{-16, -16, -36}, {16, 16, 36}},
                                        {{-32, -32, -32}, {32, 32, 32}},
                                        {{-16, -16, -18}, {16, 16, 18}}};
    for (int h = 0; h < 4; h++) {
        const bsp_hull *hl = bsp_model_hull(m, 0, h);
        for (int k = 0; k < 3; k++) {
            assert_true(hl->mins[k] == want[h][0][k]);
            assert_true(hl->maxs[k] == want[h][1][k]);
        }
        assert_ptr_equal(bsp_model_hull_for_box(m, 0, want[h][0], want[h][1]), hl);
    }
    bsp_model_free(m);
    static const char *const levels[] = {"ramps", "rotated"};
    for (size_t i = 0; i < 2; i++)
        for (int h = 0; h < 4; h++) {
            char mp[64], bp[64];
            snprintf(mp, sizeof mp, "data/%s.map", levels[i]);
            snprintf(bp, sizeof bp, "data/%s-hl.bsp", levels[i]);
            bsp_q_point_stats st = bsp_q_check_points(levels[i], mp, bp, 0, 0, h, 2000, 500 + 4 * i + (uint64_t)h);
            assert_true(st.inside > 300);
            assert_int_equal(st.unexplained, 0);
            if (h > 0) {
                bsp_q_bulge b = bsp_q_measure_bulge(levels[i], mp, bp, h, 1, 1000, 600 + 4 * i + (uint64_t)h);
                assert_int_equal(b.bulged, 0);
                assert_int_equal(b.overshoot, 0);
            }
        }
}

/* ---- malformed files -------------------------------------------------------------- */

static int32_t bsp_q_lump_ofs(const unsigned char *d, int lump)
{
    return bsp_get_i32(d + 4 + 8 * lump);
}

static int32_t bsp_q_lump_len(const unsigned char *d, int lump)
{
    return bsp_get_i32(d + 8 + 8 * lump);
}

static void bsp_q_put_u16(unsigned char *p, unsigned v)
{
    p[0] = (unsigned char)v;
    p[1] = (unsigned char)(v >> 8);
}

/* Imports a copy of room.bsp changed by `edit`; expects failure with
 * `status` and, when want is not NULL, exactly that message. */
typedef void (*bsp_q_edit)(unsigned char *d, size_t *len);

static void bsp_q_expect(const char *what, bsp_q_edit edit, int status, const char *want)
{
    size_t len;
    unsigned char *d = bsp_q_read("data/room.bsp", &len);
    edit(d, &len);
    bsp_error err;
    bsp_model *m = bsp_model_from_quake_bsp(d, len, &err);
    if (m || err.status != status || (want && strcmp(err.message, want) != 0))
        fail_msg("%s: got %s \"%s\", want %s \"%s\"", what, m ? "a model" : bsp_status_name(err.status),
                 m ? "" : err.message, bsp_status_name(status), want ? want : "");
    free(d);
}

static void bsp_q_edit_version(unsigned char *d, size_t *len) { (void)len; bsp_put_i32(d, 28); }
static void bsp_q_edit_ibsp(unsigned char *d, size_t *len) { (void)len; memcpy(d, "IBSP", 4); }
static void bsp_q_edit_short_header(unsigned char *d, size_t *len) { (void)d; *len = 100; }
static void bsp_q_edit_tiny(unsigned char *d, size_t *len) { (void)d; *len = 3; }
static void bsp_q_edit_lump_beyond(unsigned char *d, size_t *len)
{
    bsp_put_i32(d + 8 + 8 * BSP_QUAKE_LUMP_PLANES, (int32_t)*len);
}
static void bsp_q_edit_lump_negative(unsigned char *d, size_t *len)
{
    (void)len;
    bsp_put_i32(d + 4 + 8 * BSP_QUAKE_LUMP_NODES, -4);
}
static void bsp_q_edit_plane_size(unsigned char *d, size_t *len)
{
    (void)len;
    bsp_put_i32(d + 8 + 8 * BSP_QUAKE_LUMP_PLANES, bsp_q_lump_len(d, BSP_QUAKE_LUMP_PLANES) - 1);
}
static void bsp_q_edit_plane_nan(unsigned char *d, size_t *len)
{
    (void)len;
    bsp_put_f32(d + bsp_q_lump_ofs(d, BSP_QUAKE_LUMP_PLANES) + 20 * 3 + 4, NAN);
}
static void bsp_q_edit_plane_long(unsigned char *d, size_t *len)
{
    (void)len;
    unsigned char *p = d + bsp_q_lump_ofs(d, BSP_QUAKE_LUMP_PLANES) + 20 * 2;
    bsp_put_f32(p, 2);
    bsp_put_f32(p + 4, 0);
    bsp_put_f32(p + 8, 0);
}
static void bsp_q_edit_node_plane(unsigned char *d, size_t *len)
{
    (void)len;
    bsp_put_i32(d + bsp_q_lump_ofs(d, BSP_QUAKE_LUMP_NODES) + 24 * 4, bsp_q_lump_len(d, BSP_QUAKE_LUMP_PLANES) / 20);
}
static void bsp_q_edit_node_leaf(unsigned char *d, size_t *len)
{
    (void)len;
    int leaves = bsp_q_lump_len(d, BSP_QUAKE_LUMP_LEAFS) / 28;
    bsp_q_put_u16(d + bsp_q_lump_ofs(d, BSP_QUAKE_LUMP_NODES) + 24 * 3 + 6, (unsigned)(65535 - leaves));
}
static void bsp_q_edit_node_cycle(unsigned char *d, size_t *len)
{
    (void)len;
    bsp_q_put_u16(d + bsp_q_lump_ofs(d, BSP_QUAKE_LUMP_NODES) + 24 * 5 + 4, 0);
}
static void bsp_q_edit_leaf_contents(unsigned char *d, size_t *len)
{
    (void)len;
    bsp_put_i32(d + bsp_q_lump_ofs(d, BSP_QUAKE_LUMP_LEAFS) + 28 * 2, -20);
}
static void bsp_q_edit_clip_contents(unsigned char *d, size_t *len)
{
    (void)len;
    bsp_q_put_u16(d + bsp_q_lump_ofs(d, BSP_QUAKE_LUMP_CLIPNODES) + 8 * 1 + 4, 65536 - 20);
}
static void bsp_q_edit_clip_plane(unsigned char *d, size_t *len)
{
    (void)len;
    bsp_put_i32(d + bsp_q_lump_ofs(d, BSP_QUAKE_LUMP_CLIPNODES) + 8 * 6, -1);
}
static void bsp_q_edit_model_head(unsigned char *d, size_t *len)
{
    (void)len;
    bsp_put_i32(d + bsp_q_lump_ofs(d, BSP_QUAKE_LUMP_MODELS) + 36 + 4 * 2,
                bsp_q_lump_len(d, BSP_QUAKE_LUMP_CLIPNODES) / 8);
}
static void bsp_q_edit_model_bounds(unsigned char *d, size_t *len)
{
    (void)len;
    bsp_put_f32(d + bsp_q_lump_ofs(d, BSP_QUAKE_LUMP_MODELS) + 4, 1e9f);
}
static void bsp_q_edit_no_models(unsigned char *d, size_t *len)
{
    (void)len;
    bsp_put_i32(d + 8 + 8 * BSP_QUAKE_LUMP_MODELS, 0);
}

static void test_structural_errors(void **state)
{
    (void)state;
    size_t len;
    unsigned char *d = bsp_q_read("data/room.bsp", &len);
    char want[256];
    bsp_q_expect("version", bsp_q_edit_version, BSP_ERR_MAGIC,
                 "bsp: version 28 (bytes 1c 00 00 00) is none of 29, 30, 'BSP2', '2PSB'");
    bsp_q_expect("ibsp", bsp_q_edit_ibsp, BSP_ERR_VERSION,
                 "bsp: magic 'IBSP' is an id Tech 2/3 BSP, not a Quake 1 or Half-Life one");
    bsp_q_expect("short header", bsp_q_edit_short_header, BSP_ERR_TRUNCATED,
                 "bsp: 100 bytes, shorter than the 124-byte BSP29 header");
    bsp_q_expect("tiny", bsp_q_edit_tiny, BSP_ERR_TRUNCATED, "bsp: 3 bytes, shorter than the 4-byte version");
    snprintf(want, sizeof want, "bsp: lump 1 (planes): offset %d + length %zu beyond the file's %zu bytes",
             (int)bsp_q_lump_ofs(d, 1), len, len);
    bsp_q_expect("lump beyond", bsp_q_edit_lump_beyond, BSP_ERR_TRUNCATED, want);
    snprintf(want, sizeof want, "bsp: lump 5 (nodes): negative offset -4 or length %d", (int)bsp_q_lump_len(d, 5));
    bsp_q_expect("lump negative", bsp_q_edit_lump_negative, BSP_ERR_HEADER, want);
    snprintf(want, sizeof want, "bsp: lump 1 (planes): length %d is not a multiple of 20-byte records",
             (int)bsp_q_lump_len(d, 1) - 1);
    bsp_q_expect("plane lump size", bsp_q_edit_plane_size, BSP_ERR_HEADER, want);
    bsp_q_expect("plane nan", bsp_q_edit_plane_nan, BSP_ERR_PLANE, "bsp: plane 3: normal or distance not finite");
    bsp_q_expect("plane long", bsp_q_edit_plane_long, BSP_ERR_PLANE, "bsp: plane 2: normal length 2 is not 1");
    int planes = bsp_q_lump_len(d, 1) / 20, leaves = bsp_q_lump_len(d, 10) / 28, clip = bsp_q_lump_len(d, 9) / 8;
    snprintf(want, sizeof want, "bsp: node 4: plane %d out of range (%d planes)", planes, planes);
    bsp_q_expect("node plane", bsp_q_edit_node_plane, BSP_ERR_NODE, want);
    snprintf(want, sizeof want, "bsp: node 3: child 1 is leaf %d, out of range (%d leafs)", leaves, leaves);
    bsp_q_expect("node leaf", bsp_q_edit_node_leaf, BSP_ERR_NODE, want);
    bsp_q_expect("node cycle", bsp_q_edit_node_cycle, BSP_ERR_DEPTH, NULL);
    bsp_q_expect("leaf contents", bsp_q_edit_leaf_contents, BSP_ERR_CONTENTS,
                 "bsp: leaf 2: contents -20 is not a point-hull contents");
    bsp_q_expect("clip contents", bsp_q_edit_clip_contents, BSP_ERR_CONTENTS,
                 "bsp: clipnode 1: child 0 is contents -20, not a Quake contents");
    snprintf(want, sizeof want, "bsp: clipnode 6: plane -1 out of range (%d planes)", planes);
    bsp_q_expect("clip plane", bsp_q_edit_clip_plane, BSP_ERR_NODE, want);
    snprintf(want, sizeof want, "bsp: model 0: hull 2 head clipnode %d out of range (%d clipnodes)", clip, clip);
    bsp_q_expect("model head", bsp_q_edit_model_head, BSP_ERR_HULL, want);
    bsp_q_expect("model bounds", bsp_q_edit_model_bounds, BSP_ERR_HULL, "bsp: model 0: mins[1] 1e+09 > maxs[1] 527");
    bsp_q_expect("no models", bsp_q_edit_no_models, BSP_ERR_HEADER, "bsp: lump 14 (models) is empty: no world model");
    bsp_error err;
    assert_null(bsp_model_from_quake_bsp(NULL, 10, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_model_from_quake_bsp(NULL, 0, &err));
    assert_int_equal(err.status, BSP_ERR_TRUNCATED);
    assert_int_equal(bsp_quake_bsp_read(d, len, NULL, &err), BSP_ERR_ARGUMENT);
    assert_null(bsp_quake_bsp_model(NULL, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    free(d);
}

/* room.bsp changed by code, then imported: status and message. */
static void bsp_q_expect_bytes(const char *what, const unsigned char *d, size_t len, int status, const char *want)
{
    bsp_error err;
    bsp_model *m = bsp_model_from_quake_bsp(d, len, &err);
    if (m || err.status != status || strcmp(err.message, want) != 0)
        fail_msg("%s: got %s \"%s\", want %s \"%s\"", what, m ? "a model" : bsp_status_name(err.status),
                 m ? "" : err.message, bsp_status_name(status), want);
}

/* The lump sizes of nodes, leafs, clipnodes and models; RBSP; a model's
 * hull 0 head a leaf out of range and a box hull's head not a contents;
 * a decoded file that is not one; every head a leaf (no node at all);
 * and a tree whose nodes share children, which would copy into 2^N nodes. */
static void test_more_structural_errors(void **state)
{
    (void)state;
    size_t len;
    unsigned char *orig = bsp_q_read("data/room.bsp", &len), *d = malloc(len);
    assert_non_null(d);
    char want[256];
    static const struct {
        int lump;
        const char *name;
        int record;
    } lumps[] = {{BSP_QUAKE_LUMP_NODES, "nodes", 24},
                 {BSP_QUAKE_LUMP_LEAFS, "leafs", 28},
                 {BSP_QUAKE_LUMP_CLIPNODES, "clipnodes", 8},
                 {BSP_QUAKE_LUMP_MODELS, "models", 64}};
    for (int k = 0; k < 4; k++) {
        memcpy(d, orig, len);
        int32_t l = bsp_q_lump_len(orig, lumps[k].lump) - 1;
        bsp_put_i32(d + 8 + 8 * lumps[k].lump, l);
        snprintf(want, sizeof want, "bsp: lump %d (%s): length %d is not a multiple of %d-byte records",
                 lumps[k].lump, lumps[k].name, (int)l, lumps[k].record);
        bsp_q_expect_bytes(lumps[k].name, d, len, BSP_ERR_HEADER, want);
    }
    memcpy(d, orig, len);
    memcpy(d, "RBSP", 4);
    bsp_q_expect_bytes("rbsp", d, len, BSP_ERR_VERSION,
                       "bsp: magic 'RBSP' is an id Tech 2/3 BSP, not a Quake 1 or Half-Life one");
    const int32_t models = bsp_q_lump_ofs(orig, BSP_QUAKE_LUMP_MODELS);
    const int leaves = bsp_q_lump_len(orig, BSP_QUAKE_LUMP_LEAFS) / 28;
    memcpy(d, orig, len);
    bsp_put_i32(d + models + 36, -leaves - 1);
    snprintf(want, sizeof want, "bsp: model 0: hull 0 head is leaf %d, out of range (%d leafs)", leaves, leaves);
    bsp_q_expect_bytes("head leaf", d, len, BSP_ERR_HULL, want);
    memcpy(d, orig, len);
    bsp_put_i32(d + models + 36 + 4, -20);
    bsp_q_expect_bytes("head contents", d, len, BSP_ERR_HULL,
                       "bsp: model 0: hull 1 head is contents -20, not a Quake contents");
    /* shared children: node i's both children are node i + 1, the last
     * node's are leaf 0 */
    const int nodes = bsp_q_lump_len(orig, BSP_QUAKE_LUMP_NODES) / 24;
    const int32_t no = bsp_q_lump_ofs(orig, BSP_QUAKE_LUMP_NODES);
    assert_true(nodes >= 14);
    memcpy(d, orig, len);
    for (int i = 0; i < nodes; i++)
        for (int c = 0; c < 2; c++)
            bsp_q_put_u16(d + no + 24 * i + 4 + 2 * c, i + 1 < nodes ? (unsigned)(i + 1) : 65535u);
    bsp_put_i32(d + models + 36, 0);
    const int clip = bsp_q_lump_len(orig, BSP_QUAKE_LUMP_CLIPNODES) / 8;
    snprintf(want, sizeof want,
             "bsp: model 0 hull 0: trees reach more than %d nodes (nodes shared by many parents)",
             2 * (nodes + clip) + 4096);
    bsp_q_expect_bytes("shared children", d, len, BSP_ERR_NODE, want);
    /* every model's every head a leaf: leaf 0 (solid) for the point hull,
     * empty for the box hulls */
    memcpy(d, orig, len);
    const int num_models = bsp_q_lump_len(orig, BSP_QUAKE_LUMP_MODELS) / 64;
    for (int mi = 0; mi < num_models; mi++)
        for (int h = 0; h < 4; h++)
            bsp_put_i32(d + models + 64 * mi + 36 + 4 * h, h == 0 ? -1 : BSP_CONTENTS_EMPTY);
    bsp_error err;
    bsp_model *m = bsp_model_from_quake_bsp(d, len, &err);
    if (!m)
        fail_msg("all leaves: %s", err.message);
    assert_int_equal(bsp_model_get_info(m).num_nodes, 0);
    for (int h = 0; h < 3; h++)
        assert_int_equal(bsp_model_hull(m, 0, h)->root, h == 0 ? BSP_CONTENTS_SOLID : BSP_CONTENTS_EMPTY);
    bsp_model_free(m);
    /* decoded files that are not */
    bsp_quake_bsp q;
    assert_int_equal(bsp_quake_bsp_read(orig, len, &q, &err), BSP_OK);
    bsp_quake_bsp bad = q;
    bad.models = NULL;
    assert_null(bsp_quake_bsp_model(&bad, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    bad = q;
    bad.num_models = 0;
    assert_null(bsp_quake_bsp_model(&bad, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    static const int hulls[2] = {0, BSP_QUAKE_MAX_HULLS + 1};
    for (int k = 0; k < 2; k++) {
        bad = q;
        bad.num_hulls = hulls[k];
        assert_null(bsp_quake_bsp_model(&bad, &err));
        assert_int_equal(err.status, BSP_ERR_ARGUMENT);
        assert_string_equal(err.message, "bsp: no decoded file");
    }
    bsp_quake_bsp_free(&q);
    bsp_quake_bsp_free(NULL);
    assert_false(bsp_quake_bsp_detect(NULL, 8));
    assert_true(bsp_quake_bsp_detect(orig, len));
    free(d);
    free(orig);
}

/* One value written into record `rec` of a lump of a level (at byte
 * `at` of the record, as i32, f32 or u16), then imported. */
typedef struct bsp_q_poke {
    const char *path;
    int lump, record, size, at;
    char kind; /* 'i', 'f', 'h' */
    double value;
} bsp_q_poke;

static unsigned char *bsp_q_poked(const bsp_q_poke *k, size_t *len)
{
    unsigned char *d = bsp_q_read(k->path, len);
    unsigned char *p = d + bsp_q_lump_ofs(d, k->lump) + k->size * k->record + k->at;
    if (k->kind == 'i')
        bsp_put_i32(p, (int32_t)k->value);
    else if (k->kind == 'f')
        bsp_put_f32(p, (float)k->value);
    else
        bsp_q_put_u16(p, (unsigned)k->value);
    return d;
}

/* Each part of the checks alone: every component of a plane and of a
 * model's bounds and origin, a node's and a clipnode's child past the
 * array, a model's heads past the leaves or naming no contents. */
static void test_structural_errors_each_part(void **state)
{
    (void)state;
    size_t len;
    unsigned char *d = bsp_q_read("data/room.bsp", &len);
    int leaves = bsp_q_lump_len(d, BSP_QUAKE_LUMP_LEAFS) / 28;
    free(d);
    /* children past the array: only the 32-bit children of BSP2 can say so */
    d = bsp_q_read("data/ramps-bsp2.bsp", &len);
    int nodes = bsp_q_lump_len(d, BSP_QUAKE_LUMP_NODES) / 44, clip = bsp_q_lump_len(d, BSP_QUAKE_LUMP_CLIPNODES) / 12;
    free(d);
    char node_child[128], clip_child[128], head_leaf[128];
    snprintf(node_child, sizeof node_child, "bsp: node 2: child 0 is node %d, out of range (%d nodes)", nodes, nodes);
    snprintf(clip_child, sizeof clip_child, "bsp: clipnode 3: child 1 is clipnode %d, out of range (%d clipnodes)",
             clip + 5, clip);
    snprintf(head_leaf, sizeof head_leaf, "bsp: model 0: hull 0 head is leaf %d, out of range (%d leafs)", leaves,
             leaves);
    const struct {
        bsp_q_poke poke;
        int status;
        const char *want;
    } cases[] = {
        {{"data/room.bsp", BSP_QUAKE_LUMP_PLANES, 3, 20, 0, 'f', NAN}, BSP_ERR_PLANE, "bsp: plane 3: normal or distance not finite"},
        {{"data/room.bsp", BSP_QUAKE_LUMP_PLANES, 3, 20, 8, 'f', INFINITY}, BSP_ERR_PLANE, "bsp: plane 3: normal or distance not finite"},
        {{"data/room.bsp", BSP_QUAKE_LUMP_PLANES, 3, 20, 12, 'f', NAN}, BSP_ERR_PLANE, "bsp: plane 3: normal or distance not finite"},
        {{"data/room.bsp", BSP_QUAKE_LUMP_MODELS, 0, 64, 0, 'f', NAN}, BSP_ERR_HULL, "bsp: model 0: bounds or origin not finite"},
        {{"data/room.bsp", BSP_QUAKE_LUMP_MODELS, 0, 64, 16, 'f', INFINITY}, BSP_ERR_HULL, "bsp: model 0: bounds or origin not finite"},
        {{"data/room.bsp", BSP_QUAKE_LUMP_MODELS, 0, 64, 32, 'f', NAN}, BSP_ERR_HULL, "bsp: model 0: bounds or origin not finite"},
        {{"data/ramps-bsp2.bsp", BSP_QUAKE_LUMP_NODES, 2, 44, 4, 'i', nodes}, BSP_ERR_NODE, node_child},
        {{"data/ramps-bsp2.bsp", BSP_QUAKE_LUMP_CLIPNODES, 3, 12, 8, 'i', clip + 5}, BSP_ERR_NODE, clip_child},
        {{"data/room.bsp", BSP_QUAKE_LUMP_MODELS, 0, 64, 36, 'i', -leaves - 1}, BSP_ERR_HULL, head_leaf},
        {{"data/room.bsp", BSP_QUAKE_LUMP_MODELS, 0, 64, 40, 'i', -20}, BSP_ERR_HULL,
         "bsp: model 0: hull 1 head is contents -20, not a Quake contents"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        unsigned char *e = bsp_q_poked(&cases[i].poke, &len);
        bsp_error err;
        bsp_model *m = bsp_model_from_quake_bsp(e, len, &err);
        if (m || err.status != cases[i].status || strcmp(err.message, cases[i].want) != 0)
            fail_msg("case %zu: got %s \"%s\", want %s \"%s\"", i, m ? "a model" : bsp_status_name(err.status),
                     m ? "" : err.message, bsp_status_name(cases[i].status), cases[i].want);
        free(e);
    }
    /* a current (CONTENTS_CURRENT_0 .. _DOWN) is water, as the engine reads it */
    for (int leaf = 1; leaf < leaves; leaf++) {
        bsp_q_poke k = {"data/room.bsp", BSP_QUAKE_LUMP_LEAFS, leaf, 28, 0, 'i', -9 - (leaf % 6)};
        unsigned char *e = bsp_q_poked(&k, &len);
        bsp_error err;
        bsp_model *m = bsp_model_from_quake_bsp(e, len, &err);
        assert_non_null(m);
        const bsp_node *n = bsp_model_nodes(m);
        int water = 0;
        for (int i = 0; i < bsp_model_get_info(m).num_nodes; i++)
            water += (n[i].child[0] == BSP_CONTENTS_WATER) + (n[i].child[1] == BSP_CONTENTS_WATER);
        bsp_model_free(m);
        free(e);
        if (water)
            return;
    }
    fail_msg("no leaf made a current shows as water");
}

/* Every prefix of a file fails as truncated, or (past the last lump's
 * end) gives the same model; single byte flips never crash and fail with
 * a status and message or give a valid model. */
static void test_truncation_and_byte_flips(void **state)
{
    (void)state;
    size_t len;
    unsigned char *d = bsp_q_read("data/room.bsp", &len);
    bsp_model *full = bsp_q_import("data/room.bsp");
    size_t nfull;
    void *ifull = bsp_q_image(full, &nfull);
    bsp_error err;
    int truncated = 0;
    for (size_t n = 0; n < len; n++) {
        bsp_model *m = bsp_model_from_quake_bsp(d, n, &err);
        if (!m) {
            if (err.status != BSP_ERR_TRUNCATED)
                fail_msg("prefix %zu: %s \"%s\"", n, bsp_status_name(err.status), err.message);
            truncated++;
            continue;
        }
        size_t ni;
        void *im = bsp_q_image(m, &ni);
        assert_true(ni == nfull && memcmp(im, ifull, ni) == 0);
        bsp_free(im);
        bsp_model_free(m);
    }
    assert_true(truncated > 0);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 77);
    int failed = 0;
    for (int i = 0; i < 4000; i++) {
        size_t at = (size_t)bsp_test_rng_int(&r, 0, (int)len - 1);
        unsigned char old = d[at];
        d[at] ^= (unsigned char)(1u << bsp_test_rng_int(&r, 0, 7));
        bsp_model *m = bsp_model_from_quake_bsp(d, len, &err);
        if (!m) {
            assert_true(err.status > BSP_OK && err.status < BSP_STATUS_COUNT);
            assert_true(strncmp(err.message, "bsp: ", 5) == 0 || err.message[0] != '\0');
            failed++;
        } else {
            bsp_model_free(m);
        }
        d[at] = old;
    }
    printf("byte flips: 4000, %d refused\n", failed);
    assert_true(failed > 0);
    bsp_free(ifull);
    bsp_model_free(full);
    free(d);
}

/* Every allocation may fail: NULL with BSP_ERR_NOMEM, nothing leaked. */
static void test_allocation_failure(void **state)
{
    (void)state;
    size_t len;
    unsigned char *d = bsp_q_read("data/door.bsp", &len);
    bsp_test_counter_install();
    int ok = 0;
    for (long n = 0; n < 200 && !ok; n++) {
        bsp_test_counter_reset();
        bsp_test_counter_fail_after(n);
        bsp_error err;
        bsp_model *m = bsp_model_from_quake_bsp(d, len, &err);
        bsp_test_counter_fail_after(-1);
        if (m) {
            ok = 1;
            bsp_model_free(m);
        } else {
            assert_int_equal(err.status, BSP_ERR_NOMEM);
        }
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
    }
    assert_true(ok);
    bsp_set_allocator(NULL);
    free(d);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hulls_agree_with_compile),
        cmocka_unit_test(test_e1m1_hulls_agree_with_compile),
        cmocka_unit_test(test_box_hulls_bulge_only_at_slopes),
        cmocka_unit_test(test_e1m1_box_hulls_bulge),
        cmocka_unit_test(test_formats_give_one_model),
        cmocka_unit_test(test_formats_and_counts),
        cmocka_unit_test(test_half_life_hulls),
        cmocka_unit_test(test_structural_errors),
        cmocka_unit_test(test_more_structural_errors),
        cmocka_unit_test(test_structural_errors_each_part),
        cmocka_unit_test(test_truncation_and_byte_flips),
        cmocka_unit_test(test_allocation_failure),
    };
    return cmocka_run_group_tests_name("quake_bsp", tests, NULL, NULL);
}
