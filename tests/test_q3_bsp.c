/* Quake 3 .bsp input (src/q3_bsp.c): an OpenArena level's hulls against
 * brute force over the file's own brush planes (tests/support/brute_sweep,
 * which shares nothing with the reader's plane-to-points conversion or the
 * compiler), the content flags, and every structural error. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "brush.h"
#include "brute.h"
#include "brute_level.h"
#include "bytes.h"
#include "q3_bsp.h"
#include "q3_map.h"
#include "testutil.h"

#define BSP_Q3_TEST_LEVEL "data/q3dm6ish.bsp"

static unsigned char *bsp_q3_read(const char *path, size_t *len)
{
    char *d = bsp_test_read_file(path, len);
    if (!d)
        fail_msg("cannot read %s (tests run from tests/)", path);
    return (unsigned char *)d;
}

/* Every hull of every model with brushes at n points each against brute
 * force, away from boundaries (its margin >= 0.01). */
static void test_level_against_brute_force(void **state)
{
    (void)state;
    size_t len;
    unsigned char *d = bsp_q3_read(BSP_Q3_TEST_LEVEL, &len);
    bsp_q3_bsp q;
    bsp_error err;
    assert_int_equal(bsp_q3_bsp_read(d, len, &q, &err), BSP_OK);
    assert_int_equal(q.version, 46);
    assert_int_equal((int)q.num_models, 10);
    assert_int_equal((int)q.num_brushes, 449);
    assert_int_equal((int)q.num_sides, 2995);
    bsp_model *m = bsp_q3_bsp_model(&q, NULL, NULL, &err);
    if (!m)
        fail_msg("compile failed: %s", err.message);
    bsp_model_info info = bsp_model_get_info(m);
    assert_int_equal(info.num_submodels, 10);
    assert_int_equal(info.num_hulls, 3);
    assert_int_equal(info.dropped_brushes, 0);
    size_t tlen;
    int sub_of[64], nsubs;
    bsp_q3_map_counts mc;
    assert_true(q.num_models <= 64);
    char *text = bsp_q3_models_as_map(&q, 1, bsp_default_q3_options().patch_tolerance, &tlen, sub_of, &nsubs, &mc);
    assert_non_null(text);
    bsp_brute *brute = bsp_brute_create(text, tlen);
    assert_non_null(brute);
    assert_int_equal(brute->num_dropped, 0);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 46);
    long checked = 0, skipped = 0, solid = 0;
    for (int bs = 0; bs <= nsubs; bs++) {
        size_t s = bs == 0 ? 0 : (size_t)sub_of[bs - 1];
        for (int h = 0; h < 3; h++) {
            const bsp_hull *hull = bsp_model_hull(m, (int)s, h);
            double mins[3], maxs[3];
            for (int k = 0; k < 3; k++) {
                mins[k] = hull->mins[k];
                maxs[k] = hull->maxs[k];
            }
            int n = s == 0 ? 6000 : 300;
            for (int i = 0; i < n; i++) {
                double p[3], margin;
                for (int k = 0; k < 3; k++)
                    p[k] = bsp_test_rng_uniform(&r, q.models[s].mins[k] - 64, q.models[s].maxs[k] + 64);
                int want = bsp_brute_contents(brute, bs, mins, maxs, p, &margin);
                if (margin < 0.01) {
                    skipped++;
                    continue;
                }
                const float pf[3] = {(float)p[0], (float)p[1], (float)p[2]};
                int got = bsp_point_contents(m, hull, pf);
                if (got != want)
                    fail_msg("model %zu hull %d: point (%.17g %.17g %.17g): compiled %d, brute force %d (margin %g)", s,
                             h, p[0], p[1], p[2], got, want, margin);
                checked++;
                solid += got == BSP_CONTENTS_SOLID;
            }
        }
    }
    printf("q3dm6ish: %ld points in %d models x 3 hulls agree with brute force (%ld solid), %ld within 0.01 of a "
           "boundary skipped\n",
           checked, nsubs + 1, solid, skipped);
    assert_true(solid > 1000 && checked - solid > 1000);
    bsp_brute_free(brute);
    free(text);
    bsp_model_free(m);
    bsp_q3_bsp_free(&q);
    free(d);
}

static void test_contents_class(void **state)
{
    (void)state;
    assert_int_equal(bsp_q3_contents_class(0x1), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_q3_contents_class(0x1 | 0x20), BSP_CONTENTS_SOLID);
    assert_int_equal(bsp_q3_contents_class(0x8), BSP_CONTENTS_LAVA);
    assert_int_equal(bsp_q3_contents_class(0x10), BSP_CONTENTS_SLIME);
    assert_int_equal(bsp_q3_contents_class(0x20), BSP_CONTENTS_WATER);
    assert_int_equal(bsp_q3_contents_class(0x20 | 0x10000), BSP_CONTENTS_WATER);
    assert_int_equal(bsp_q3_contents_class(0x10000), BSP_BRUSH_CLIP);
    assert_int_equal(bsp_q3_contents_class(0x40), BSP_CONTENTS_EMPTY);         /* fog */
    assert_int_equal(bsp_q3_contents_class(0x40000000), BSP_CONTENTS_EMPTY);   /* trigger */
    assert_int_equal(bsp_q3_contents_class(0x20000), BSP_CONTENTS_EMPTY);      /* monster clip */
    assert_int_equal(bsp_q3_contents_class(0x8000000 | 0x20000000), BSP_CONTENTS_EMPTY); /* detail translucent */
    assert_int_equal(bsp_q3_contents_class(0), BSP_CONTENTS_EMPTY);
}

/* ---- malformed files -------------------------------------------------------------- */

static int32_t bsp_q3_lump_ofs(const unsigned char *d, int lump)
{
    return bsp_get_i32(d + 8 + 8 * lump);
}

static int32_t bsp_q3_lump_len(const unsigned char *d, int lump)
{
    return bsp_get_i32(d + 12 + 8 * lump);
}

static void bsp_q3_expect(const char *what, unsigned char *d, size_t len, int status, const char *want)
{
    bsp_q3_bsp q;
    bsp_error err;
    int st = bsp_q3_bsp_read(d, len, &q, &err);
    if (st == BSP_OK)
        bsp_q3_bsp_free(&q);
    if (st != status || err.status != status || (want && strcmp(err.message, want) != 0))
        fail_msg("%s: got %s \"%s\", want %s \"%s\"", what, bsp_status_name(st), err.message,
                 bsp_status_name(status), want ? want : "");
}

static void test_structural_errors(void **state)
{
    (void)state;
    size_t len;
    unsigned char *orig = bsp_q3_read(BSP_Q3_TEST_LEVEL, &len);
    unsigned char *d = malloc(len);
    assert_non_null(d);
    char want[256];
#define BSP_Q3_FRESH() memcpy(d, orig, len)
    BSP_Q3_FRESH();
    bsp_q3_expect("tiny", d, 7, BSP_ERR_TRUNCATED, "q3 bsp: 7 bytes, shorter than the 8-byte magic and version");
    memcpy(d, "JBSP", 4);
    bsp_q3_expect("magic", d, len, BSP_ERR_MAGIC, "q3 bsp: magic is not 'IBSP' (bytes 4a 42 53 50)");
    BSP_Q3_FRESH();
    bsp_put_i32(d + 4, 38);
    bsp_q3_expect("version", d, len, BSP_ERR_VERSION, "q3 bsp: IBSP version 38 is not 46 (Quake 3) or 47 (Enemy Territory)");
    BSP_Q3_FRESH();
    bsp_q3_expect("short header", d, 100, BSP_ERR_TRUNCATED, "q3 bsp: 100 bytes, shorter than the 144-byte header");
    BSP_Q3_FRESH();
    bsp_put_i32(d + 12 + 8 * BSP_Q3_LUMP_PLANES, (int32_t)len);
    snprintf(want, sizeof want, "q3 bsp: lump 2 (planes): offset %d + length %zu beyond the file's %zu bytes",
             (int)bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_PLANES), len, len);
    bsp_q3_expect("lump beyond", d, len, BSP_ERR_TRUNCATED, want);
    BSP_Q3_FRESH();
    bsp_put_i32(d + 8 + 8 * BSP_Q3_LUMP_BRUSHES, -1);
    snprintf(want, sizeof want, "q3 bsp: lump 8 (brushes): negative offset -1 or length %d",
             (int)bsp_q3_lump_len(orig, BSP_Q3_LUMP_BRUSHES));
    bsp_q3_expect("lump negative", d, len, BSP_ERR_HEADER, want);
    BSP_Q3_FRESH();
    bsp_put_i32(d + 12 + 8 * BSP_Q3_LUMP_BRUSHSIDES, bsp_q3_lump_len(orig, BSP_Q3_LUMP_BRUSHSIDES) - 3);
    snprintf(want, sizeof want, "q3 bsp: lump 9 (brushsides): length %d is not a multiple of 8-byte records",
             (int)bsp_q3_lump_len(orig, BSP_Q3_LUMP_BRUSHSIDES) - 3);
    bsp_q3_expect("side lump size", d, len, BSP_ERR_HEADER, want);
    int planes = bsp_q3_lump_len(orig, BSP_Q3_LUMP_PLANES) / 16, sides = bsp_q3_lump_len(orig, BSP_Q3_LUMP_BRUSHSIDES) / 8;
    int shaders = bsp_q3_lump_len(orig, BSP_Q3_LUMP_SHADERS) / 72, brushes = bsp_q3_lump_len(orig, BSP_Q3_LUMP_BRUSHES) / 12;
    BSP_Q3_FRESH();
    bsp_put_f32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_PLANES) + 16 * 5 + 12, INFINITY);
    bsp_q3_expect("plane inf", d, len, BSP_ERR_PLANE, "q3 bsp: plane 5: normal or distance not finite");
    BSP_Q3_FRESH();
    bsp_put_f32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_PLANES) + 16 * 7, 0.5f);
    bsp_put_f32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_PLANES) + 16 * 7 + 4, 0);
    bsp_put_f32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_PLANES) + 16 * 7 + 8, 0);
    bsp_q3_expect("plane short", d, len, BSP_ERR_PLANE, "q3 bsp: plane 7: normal length 0.5 is not 1");
    BSP_Q3_FRESH();
    bsp_put_i32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_BRUSHSIDES) + 8 * 3, planes);
    snprintf(want, sizeof want, "q3 bsp: brush side 3: plane %d out of range (%d planes)", planes, planes);
    bsp_q3_expect("side plane", d, len, BSP_ERR_NODE, want);
    BSP_Q3_FRESH();
    bsp_put_i32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_BRUSHSIDES) + 8 * 4 + 4, -1);
    snprintf(want, sizeof want, "q3 bsp: brush side 4: shader -1 out of range (%d shaders)", shaders);
    bsp_q3_expect("side shader", d, len, BSP_ERR_NODE, want);
    BSP_Q3_FRESH();
    bsp_put_i32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_BRUSHES) + 12 * 2 + 4, sides);
    int first = bsp_get_i32(orig + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_BRUSHES) + 12 * 2);
    snprintf(want, sizeof want, "q3 bsp: brush 2: sides %d..%d+%d out of range (%d brush sides)", first, first, sides,
             sides);
    bsp_q3_expect("brush sides", d, len, BSP_ERR_NODE, want);
    BSP_Q3_FRESH();
    bsp_put_i32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_BRUSHES) + 12 * 2 + 8, shaders);
    snprintf(want, sizeof want, "q3 bsp: brush 2: shader %d out of range (%d shaders)", shaders, shaders);
    bsp_q3_expect("brush shader", d, len, BSP_ERR_NODE, want);
    BSP_Q3_FRESH();
    bsp_put_i32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_MODELS) + 40 * 1 + 36, brushes);
    int mfirst = bsp_get_i32(orig + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_MODELS) + 40 * 1 + 32);
    snprintf(want, sizeof want, "q3 bsp: model 1: brushes %d+%d out of range (%d brushes)", mfirst, brushes, brushes);
    bsp_q3_expect("model brushes", d, len, BSP_ERR_NODE, want);
    BSP_Q3_FRESH();
    bsp_put_f32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_MODELS) + 4, NAN);
    bsp_q3_expect("model bounds", d, len, BSP_ERR_HULL, "q3 bsp: model 0: bounds not finite");
    BSP_Q3_FRESH();
    bsp_put_i32(d + 12 + 8 * BSP_Q3_LUMP_MODELS, 0);
    bsp_q3_expect("no models", d, len, BSP_ERR_HEADER, "q3 bsp: lump 7 (models) is empty: no world model");
    /* each part of the range checks alone */
    BSP_Q3_FRESH();
    bsp_put_i32(d + 12 + 8 * BSP_Q3_LUMP_PLANES, -16);
    snprintf(want, sizeof want, "q3 bsp: lump 2 (planes): negative offset %d or length -16",
             (int)bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_PLANES));
    bsp_q3_expect("lump length negative", d, len, BSP_ERR_HEADER, want);
    for (int k = 0; k < 3; k++) {
        BSP_Q3_FRESH();
        bsp_put_f32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_PLANES) + 16 * 2 + 4 * k, NAN);
        bsp_q3_expect("plane normal nan", d, len, BSP_ERR_PLANE, "q3 bsp: plane 2: normal or distance not finite");
    }
    static const int32_t side_ranges[3][2] = {{-1, 4}, {0, -1}, {0x7fffffff, 1}};
    for (int k = 0; k < 3; k++) {
        BSP_Q3_FRESH();
        bsp_put_i32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_BRUSHES) + 12 * 1, side_ranges[k][0]);
        bsp_put_i32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_BRUSHES) + 12 * 1 + 4, side_ranges[k][1]);
        snprintf(want, sizeof want, "q3 bsp: brush 1: sides %d..%d+%d out of range (%d brush sides)",
                 (int)side_ranges[k][0], (int)side_ranges[k][0], (int)side_ranges[k][1], sides);
        bsp_q3_expect("brush side range", d, len, BSP_ERR_NODE, want);
        BSP_Q3_FRESH();
        bsp_put_i32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_MODELS) + 32, side_ranges[k][0]);
        bsp_put_i32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_MODELS) + 36, side_ranges[k][1]);
        snprintf(want, sizeof want, "q3 bsp: model 0: brushes %d+%d out of range (%d brushes)",
                 (int)side_ranges[k][0], (int)side_ranges[k][1], brushes);
        bsp_q3_expect("model brush range", d, len, BSP_ERR_NODE, want);
    }
    BSP_Q3_FRESH();
    bsp_put_f32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_MODELS) + 12 + 8, INFINITY);
    bsp_q3_expect("model maxs", d, len, BSP_ERR_HULL, "q3 bsp: model 0: bounds not finite");
    /* Enemy Territory's version 47 reads as 46 does */
    BSP_Q3_FRESH();
    bsp_put_i32(d + 4, 47);
    assert_true(bsp_q3_bsp_detect(d, len));
    bsp_q3_expect("version 47", d, len, BSP_OK, "");
    bsp_put_i32(d + 4, 45);
    assert_false(bsp_q3_bsp_detect(d, len));
    assert_false(bsp_q3_bsp_detect(d, 7));
    assert_false(bsp_q3_bsp_detect(NULL, len));
    bsp_q3_expect("no data", NULL, 0, BSP_ERR_TRUNCATED, "q3 bsp: 0 bytes, shorter than the 8-byte magic and version");
#undef BSP_Q3_FRESH
    bsp_error err;
    assert_null(bsp_model_from_q3_bsp(NULL, 5, NULL, NULL, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_q3_bsp_model(NULL, NULL, NULL, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    bsp_compile_options bad = bsp_default_compile_options();
    bad.num_hulls = 0;
    assert_null(bsp_model_from_q3_bsp(orig, len, &bad, NULL, &err));
    assert_int_equal(err.status, BSP_ERR_RANGE);
    /* truncated at and around every lump end; byte flips in the lumps read */
    for (int i = 0; i < BSP_Q3_NUM_LUMPS; i++) {
        size_t end = (size_t)bsp_q3_lump_ofs(orig, i) + (size_t)bsp_q3_lump_len(orig, i);
        if (end == 0 || end > len || end == len)
            continue;
        bsp_q3_bsp q;
        if (bsp_q3_bsp_read(orig, end - 1, &q, &err) == BSP_OK)
            fail_msg("truncated to %zu: read", end - 1);
        assert_int_equal(err.status, BSP_ERR_TRUNCATED);
    }
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 47);
    static const int read_lumps[] = {BSP_Q3_LUMP_SHADERS, BSP_Q3_LUMP_PLANES, BSP_Q3_LUMP_MODELS, BSP_Q3_LUMP_BRUSHES,
                                     BSP_Q3_LUMP_BRUSHSIDES};
    int refused = 0;
    memcpy(d, orig, len);
    for (int i = 0; i < 300; i++) {
        int lump = read_lumps[bsp_test_rng_int(&r, 0, 4)];
        size_t at = (size_t)bsp_q3_lump_ofs(orig, lump) +
                    (size_t)bsp_test_rng_int(&r, 0, bsp_q3_lump_len(orig, lump) - 1);
        d[at] ^= (unsigned char)(1u << bsp_test_rng_int(&r, 0, 7));
        bsp_q3_bsp q;
        if (bsp_q3_bsp_read(d, len, &q, &err) == BSP_OK) {
            bsp_model *m = bsp_q3_bsp_model(&q, NULL, NULL, &err);
            if (m)
                bsp_model_free(m);
            else
                assert_true(err.status != BSP_OK && err.message[0] != '\0');
            bsp_q3_bsp_free(&q);
        } else {
            refused++;
            assert_true(err.message[0] != '\0');
        }
        d[at] = orig[at];
    }
    printf("q3 byte flips: 300, %d refused by the reader\n", refused);
    assert_true(refused > 0);
    free(d);
    free(orig);
}

/* ---- patches ---------------------------------------------------------------------- */

static void bsp_q3_patch_point(const bsp_q3_bsp *q, const bsp_q3_surface *s, int pi, int pj, double u, double v,
                               double out[3], double normal[3])
{
    /* biquadratic Bezier piece (pi, pj) at (u, v), its partial derivatives */
    double bu[3] = {(1 - u) * (1 - u), 2 * u * (1 - u), u * u}, du[3] = {-2 * (1 - u), 2 - 4 * u, 2 * u};
    double bv[3] = {(1 - v) * (1 - v), 2 * v * (1 - v), v * v}, dv[3] = {-2 * (1 - v), 2 - 4 * v, 2 * v};
    double su[3] = {0, 0, 0}, sv[3] = {0, 0, 0};
    for (int k = 0; k < 3; k++)
        out[k] = 0;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            const float *cp = q->verts[s->first_vert + (2 * pj + r) * s->width + 2 * pi + c];
            for (int k = 0; k < 3; k++) {
                out[k] += bv[r] * bu[c] * cp[k];
                su[k] += bv[r] * du[c] * cp[k];
                sv[k] += dv[r] * bu[c] * cp[k];
            }
        }
    normal[0] = su[1] * sv[2] - su[2] * sv[1];
    normal[1] = su[2] * sv[0] - su[0] * sv[2];
    normal[2] = su[0] * sv[1] - su[1] * sv[0];
    double l = sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
    for (int k = 0; k < 3; k++)
        normal[k] = l > 0 ? normal[k] / l : 0;
}

/* At random points of each solid patch of OpenArena's oa_ctf2, a segment
 * through the curve along its normal, from either side, enters solid
 * within the tolerance (plus the facets' half thickness and the skin) of
 * the curve; without patches the same segments pass. */
static void test_patches_follow_the_curve(void **state)
{
    (void)state;
    size_t len;
    unsigned char *d = bsp_q3_read("data/oa_ctf2.bsp", &len);
    bsp_q3_bsp q;
    bsp_error err;
    assert_int_equal(bsp_q3_bsp_read(d, len, &q, &err), BSP_OK);
    bsp_compile_options o = bsp_default_compile_options();
    o.num_hulls = 1;
    bsp_q3_options with = bsp_default_q3_options(), without = with;
    without.patches = 0;
    bsp_model *mp = bsp_q3_bsp_model(&q, &o, &with, &err), *mn = bsp_q3_bsp_model(&q, &o, &without, &err);
    assert_non_null(mp);
    assert_non_null(mn);
    assert_true(bsp_model_get_info(mp).num_nodes > bsp_model_get_info(mn).num_nodes);
    const bsp_hull *hp = bsp_model_hull(mp, 0, 0), *hn = bsp_model_hull(mn, 0, 0);
    double tol = with.patch_tolerance, reach = tol + 2, worst = 0, sum = 0;
    int patches = 0, probes = 0, skipped = 0;
    bsp_test_rng r;
    bsp_test_rng_seed(&r, 3);
    for (int32_t i = 0; i < q.models[0].num_surfaces; i++) {
        const bsp_q3_surface *s = &q.surfaces[q.models[0].first_surface + i];
        if (s->type != BSP_Q3_SURFACE_PATCH || !(q.shaders[s->shader].content_flags & BSP_Q3_CONTENTS_SOLID))
            continue;
        patches++;
        for (int k = 0; k < 40; k++) {
            int pi = bsp_test_rng_int(&r, 0, (s->width - 1) / 2 - 1), pj = bsp_test_rng_int(&r, 0, (s->height - 1) / 2 - 1);
            double p[3], n[3];
            bsp_q3_patch_point(&q, s, pi, pj, bsp_test_rng_uniform(&r, 0.02, 0.98), bsp_test_rng_uniform(&r, 0.02, 0.98),
                               p, n);
            if (n[0] == 0 && n[1] == 0 && n[2] == 0)
                continue;
            for (int side = -1; side <= 1; side += 2) {
                float a[3], b[3];
                for (int c = 0; c < 3; c++) {
                    a[c] = (float)(p[c] + side * reach * n[c]);
                    b[c] = (float)(p[c] - side * reach * n[c]);
                }
                bsp_trace without_patch = bsp_trace_line(mn, hn, a, b);
                if (without_patch.fraction < 1 || without_patch.start_solid) {
                    skipped++; /* other geometry on the segment */
                    continue;
                }
                bsp_trace t = bsp_trace_line(mp, hp, a, b);
                if (t.start_solid) {
                    skipped++; /* another part of the patch */
                    continue;
                }
                if (!(t.fraction < 1))
                    fail_msg("patch surface %d: segment through (%.9g %.9g %.9g) along the normal passes", (int)i,
                             p[0], p[1], p[2]);
                double off = fabs(reach - t.fraction * 2 * reach);
                worst = off > worst ? off : worst;
                sum += off;
                probes++;
            }
        }
    }
    printf("oa_ctf2: %d solid patches, %d segments through them stop at most %.4g (mean %.4g) from the curve "
           "(tolerance %.9g + half thickness %.9g + skin %.9g), %d skipped\n",
           patches, probes, worst, probes ? sum / probes : 0.0, tol, BSP_Q3_PATCH_HALF_THICKNESS, (double)BSP_SKIN,
           skipped);
    assert_true(patches > 10 && probes > 500);
    assert_true(worst <= tol + BSP_Q3_PATCH_HALF_THICKNESS + BSP_SKIN + 0.01);
    bsp_model_free(mp);
    bsp_model_free(mn);
    bsp_q3_bsp_free(&q);
    free(d);
}

/* ---- oa_ctf2 and its patches against brute force ------------------------------------ */

/* OpenArena's oa_ctf2 as the reader compiles it (default hulls, patches at
 * the default tolerance), in every hull, against brute force over the same
 * brushes and facets (tests/support/q3_map.c writes them as .map prisms
 * another way than the reader): the checks of tests/test_fidelity.c
 * (brute_level.h). And the segment on which a line sweep stopped in
 * mid-air, 6.5 units from any facet, when a leaf between two facet planes
 * 2.2e-6 apart in normal became a sliver in the float model (brush.h,
 * BSP_POOL_FACE_NORMAL_EPS): it now stops at a facet. */
static void test_patch_level_against_brute_force(void **state)
{
    (void)state;
    size_t len;
    unsigned char *d = bsp_q3_read("data/oa_ctf2.bsp", &len);
    bsp_q3_bsp q;
    bsp_error err;
    assert_int_equal(bsp_q3_bsp_read(d, len, &q, &err), BSP_OK);
    bsp_compile_options o = bsp_default_compile_options();
    bsp_q3_options q3 = bsp_default_q3_options();
    bsp_model *m = bsp_q3_bsp_model(&q, &o, &q3, &err);
    if (!m)
        fail_msg("compile failed: %s", err.message);
    size_t tlen;
    bsp_q3_map_counts mc;
    char *text = bsp_q3_world_as_map(&q, 1, q3.patch_tolerance, &tlen, &mc);
    assert_non_null(text);
    bsp_brute *brute = bsp_brute_create(text, tlen);
    assert_non_null(brute);

    const float a[3] = {2828.1550f, 691.2800f, 379.9790f}, b[3] = {2838.6310f, 693.0800f, 385.5470f};
    const bsp_hull *h0 = bsp_model_hull(m, 0, 0);
    bsp_trace t = bsp_trace_line(m, h0, a, b);
    double da = 0, db = 0, p[3], box[2][3] = {{-0.01, -0.01, -0.01}, {0.01, 0.01, 0.01}};
    for (int k = 0; k < 3; k++) {
        da += t.plane.normal[k] * (double)a[k];
        db += t.plane.normal[k] * (double)b[k];
    }
    da -= t.plane.dist;
    db -= t.plane.dist;
    for (int k = 0; k < 3; k++)
        p[k] = a[k] + da / (da - db) * ((double)b[k] - a[k]);
    printf("oa_ctf2: the segment of the phantom stops at fraction %.7g (was 0.0505573), its plane crossed at "
           "(%.4f %.4f %.4f)\n",
           (double)t.fraction, p[0], p[1], p[2]);
    assert_true(t.fraction > 0.6f && t.fraction < 0.63f);
    assert_int_not_equal(bsp_brute_contents(brute, 0, box[0], box[1], p, NULL), BSP_CONTENTS_EMPTY);

    bsp_level_counts st;
    memset(&st, 0, sizeof st);
    char msg[1024];
    bsp_check_level_model("data/oa_ctf2.bsp", 5, m, &o, text, tlen, 4000, 600, 1, &st, msg, sizeof msg);
    printf("oa_ctf2: %d brushes, %d patches (%ld facets); %ld (point, hull) pairs and %ld sweeps against brute "
           "force, %ld disagree\n",
           mc.brushes, mc.patches, mc.facets, st.points, st.sweeps.traces, st.disagreements);
    if (st.disagreements)
        fail_msg("%ld disagreements, the first: %s", st.disagreements, msg);
    assert_true(mc.patches > 40 && mc.facets > 1000);
    assert_true(st.box_solid > 500 && st.box_empty > 500 && st.nested > 500 && st.point_solid > 100);
    assert_true(st.sweeps.hits > 300 && st.sweeps.start_solid > 300 && st.sweeps.all_solid > 50);
    bsp_brute_free(brute);
    free(text);
    bsp_model_free(m);
    bsp_q3_bsp_free(&q);
    free(d);
}

/* ---- a hand-made IBSP 46 / 47 level ---------------------------------------------------- */

/* A room (six brushes 16 thick around x, y [-256, 256], z [0, 256]) and a
 * patch: a pw x ph arch across it (x -200..200, crown z 160; 5 x 3 for
 * bsp_q3_room), solid, as an IBSP file of `version` with
 * the seven lumps collision reads filled and the other ten empty. Quake 3
 * (46) and Wolfenstein: Enemy Territory (47) share these lumps' layout
 * (ET's tools write the same dbrush_t, dbrushside_t, dsurface_t). */
static unsigned char *bsp_q3_room_patch(int version, int pw, int ph, size_t *len)
{
    enum { NB = 6, NS = 36 };
    const int NV = pw * ph;
    unsigned char *d = calloc(1, 8 + 17 * 8 + 2 * 72 + NS * 16 + NB * 12 + NS * 8 + (size_t)NV * 44 + 104 + 40);
    assert_non_null(d);
    size_t at = 8 + 17 * 8;
    memcpy(d, "IBSP", 4);
    bsp_put_i32(d + 4, version);
#define BSP_Q3_ROOM_LUMP(i, bytes)                                                                                   \
    do {                                                                                                             \
        bsp_put_i32(d + 8 + 8 * (i), (int32_t)at);                                                                   \
        bsp_put_i32(d + 12 + 8 * (i), (int32_t)(bytes));                                                             \
    } while (0)
    BSP_Q3_ROOM_LUMP(BSP_Q3_LUMP_SHADERS, 2 * 72);
    const char *names[2] = {"textures/base_wall/concrete", "textures/base_wall/arch"};
    for (int i = 0; i < 2; i++, at += 72) {
        memcpy(d + at, names[i], strlen(names[i]));
        bsp_put_i32(d + at + 68, (int32_t)BSP_Q3_CONTENTS_SOLID);
    }
    /* brush b (0..5): the slab outside face b/2 (x, y, z), low or high side */
    const double lo[3] = {-256, -256, 0}, hi[3] = {256, 256, 256};
    BSP_Q3_ROOM_LUMP(BSP_Q3_LUMP_PLANES, NS * 16);
    for (int b = 0; b < NB; b++) {
        int axis = b / 2, high = b % 2;
        double mins[3], maxs[3];
        for (int k = 0; k < 3; k++) {
            mins[k] = lo[k] - 16;
            maxs[k] = hi[k] + 16;
        }
        if (high)
            mins[axis] = hi[axis];
        else
            maxs[axis] = lo[axis];
        for (int s = 0; s < 6; s++, at += 16) {
            int k = s / 2;
            bsp_put_f32(d + at + 4 * k, s % 2 ? 1.0f : -1.0f);
            bsp_put_f32(d + at + 12, s % 2 ? (float)maxs[k] : (float)-mins[k]);
        }
    }
    BSP_Q3_ROOM_LUMP(BSP_Q3_LUMP_BRUSHES, NB * 12);
    for (int b = 0; b < NB; b++, at += 12) {
        bsp_put_i32(d + at, 6 * b);
        bsp_put_i32(d + at + 4, 6);
    }
    BSP_Q3_ROOM_LUMP(BSP_Q3_LUMP_BRUSHSIDES, NS * 8);
    for (int s = 0; s < NS; s++, at += 8)
        bsp_put_i32(d + at, s);
    /* the arch: columns u along x, rows v along y; z rises to 192 mid-span */
    BSP_Q3_ROOM_LUMP(BSP_Q3_LUMP_DRAWVERTS, NV * 44);
    for (int v = 0; v < ph; v++)
        for (int u = 0; u < pw; u++, at += 44) {
            bsp_put_f32(d + at, (float)(-200 + 400 * u / (pw - 1)));
            bsp_put_f32(d + at + 4, (float)(-64 + 128 * v / (ph - 1)));
            /* more than three rows: every second row 64 higher, curved both ways */
            bsp_put_f32(d + at + 8, (float)((u == 0 || u == pw - 1 ? 0 : u % 2 ? 192 : 160) + (ph > 3 ? 64 * (v % 2) : 0)));
        }
    BSP_Q3_ROOM_LUMP(BSP_Q3_LUMP_SURFACES, 104);
    bsp_put_i32(d + at, 1);
    bsp_put_i32(d + at + 8, BSP_Q3_SURFACE_PATCH);
    bsp_put_i32(d + at + 16, NV);
    bsp_put_i32(d + at + 96, pw);
    bsp_put_i32(d + at + 100, ph);
    at += 104;
    BSP_Q3_ROOM_LUMP(BSP_Q3_LUMP_MODELS, 40);
    for (int k = 0; k < 3; k++) {
        bsp_put_f32(d + at + 4 * k, (float)(lo[k] - 16));
        bsp_put_f32(d + at + 12 + 4 * k, (float)(hi[k] + 16));
    }
    bsp_put_i32(d + at + 28, 1);
    bsp_put_i32(d + at + 36, NB);
    at += 40;
#undef BSP_Q3_ROOM_LUMP
    *len = at;
    return d;
}

static unsigned char *bsp_q3_room(int version, size_t *len)
{
    return bsp_q3_room_patch(version, 5, 3, len);
}

/* tests/data/room47.bsp is bsp_q3_room(47) (so that the tool can be shown
 * an Enemy Territory file); both versions read and compile to the same
 * model, and the arch blocks. */
static void test_hand_made_versions(void **state)
{
    (void)state;
    size_t len46, len47, flen;
    unsigned char *d46 = bsp_q3_room(46, &len46), *d47 = bsp_q3_room(47, &len47);
    unsigned char *file = bsp_q3_read("data/room47.bsp", &flen);
    assert_int_equal(flen, len47);
    assert_memory_equal(file, d47, len47);
    bsp_error err;
    bsp_model *m[2];
    for (int i = 0; i < 2; i++) {
        bsp_q3_bsp q;
        assert_int_equal(bsp_q3_bsp_read(i ? d47 : d46, i ? len47 : len46, &q, &err), BSP_OK);
        assert_int_equal(q.version, i ? 47 : 46);
        assert_int_equal((int)q.num_brushes, 6);
        assert_int_equal((int)q.num_surfaces, 1);
        m[i] = bsp_q3_bsp_model(&q, NULL, NULL, &err);
        if (!m[i])
            fail_msg("compile failed: %s", err.message);
        bsp_q3_bsp_free(&q);
    }
    bsp_model_info a = bsp_model_get_info(m[0]), b = bsp_model_get_info(m[1]);
    assert_int_equal(a.num_nodes, b.num_nodes);
    assert_int_equal(a.num_planes, b.num_planes);
    /* inside the room empty, in a wall solid; a drop onto the arch stops
     * on its crown (z 160 at x = 0, where its two pieces meet and a facet
     * corner lies on the curve), half the facet's thickness and the skin
     * above it */
    const float in[3] = {0, 0, 240}, wall[3] = {0, 0, -8}, below[3] = {0, 0, 100};
    for (int i = 0; i < 2; i++) {
        const bsp_hull *h = bsp_model_hull(m[i], 0, 0);
        assert_int_equal(bsp_point_contents(m[i], h, in), BSP_CONTENTS_EMPTY);
        assert_int_equal(bsp_point_contents(m[i], h, wall), BSP_CONTENTS_SOLID);
        bsp_trace t = bsp_trace_line(m[i], h, in, below);
        assert_true(t.fraction > 0 && t.fraction < 1);
        assert_true(t.end[2] >= 160 + BSP_Q3_PATCH_HALF_THICKNESS && t.end[2] <= 160.1f);
    }
    bsp_model_free(m[0]);
    bsp_model_free(m[1]);
    free(file);
    free(d46);
    free(d47);
}

/* The surfaces lump's checks, each part alone, on the hand-made room
 * (its one surface is the patch, control points 0..14 of 15). */
static void test_surface_errors(void **state)
{
    (void)state;
    size_t len;
    unsigned char *orig = bsp_q3_room(46, &len), *d = malloc(len);
    assert_non_null(d);
    const int32_t sf = bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_SURFACES), dv = bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_DRAWVERTS);
    char want[256];
    static const int32_t shaders[2] = {-1, 2};
    for (int k = 0; k < 2; k++) {
        memcpy(d, orig, len);
        bsp_put_i32(d + sf, shaders[k]);
        snprintf(want, sizeof want, "q3 bsp: surface 0: shader %d out of range (2 shaders)", (int)shaders[k]);
        bsp_q3_expect("surface shader", d, len, BSP_ERR_NODE, want);
        memcpy(d, orig, len);
        bsp_put_i32(d + bsp_q3_lump_ofs(orig, BSP_Q3_LUMP_BRUSHSIDES) + 8 * 5 + 4, shaders[k]);
        snprintf(want, sizeof want, "q3 bsp: brush side 5: shader %d out of range (2 shaders)", (int)shaders[k]);
        bsp_q3_expect("side shader", d, len, BSP_ERR_NODE, want);
    }
    /* width, height: below 3, above 129, even */
    static const int32_t sizes[6][2] = {{1, 3}, {5, 1}, {131, 3}, {5, 131}, {4, 3}, {5, 4}};
    for (int k = 0; k < 6; k++) {
        memcpy(d, orig, len);
        bsp_put_i32(d + sf + 96, sizes[k][0]);
        bsp_put_i32(d + sf + 100, sizes[k][1]);
        snprintf(want, sizeof want, "q3 bsp: surface 0: patch of %d x %d control points (odd, 3..129 each way)",
                 (int)sizes[k][0], (int)sizes[k][1]);
        bsp_q3_expect("patch size", d, len, BSP_ERR_RANGE, want);
    }
    memcpy(d, orig, len);
    bsp_put_i32(d + sf + 16, 14);
    bsp_q3_expect("patch vertices", d, len, BSP_ERR_RANGE, "q3 bsp: surface 0: patch of 5 x 3 has 14 vertices");
    static const int32_t firsts[3] = {-1, 16, 1};
    for (int k = 0; k < 3; k++) {
        memcpy(d, orig, len);
        bsp_put_i32(d + sf + 12, firsts[k]);
        snprintf(want, sizeof want, "q3 bsp: surface 0: vertices %d+15 out of range (15 drawverts)", (int)firsts[k]);
        bsp_q3_expect("patch first vertex", d, len, BSP_ERR_NODE, want);
    }
    static const float bad[3] = {NAN, 131073.0f, -INFINITY};
    for (int k = 0; k < 3; k++) {
        memcpy(d, orig, len);
        bsp_put_f32(d + dv + 44 * 3 + 4 * k, bad[k]);
        bsp_q3_expect("control point", d, len, BSP_ERR_RANGE,
                      "q3 bsp: surface 0: control point 3 not finite or beyond +-131072");
    }
    /* a surface other than a patch is not checked further */
    memcpy(d, orig, len);
    bsp_put_i32(d + sf + 8, 1);
    bsp_put_i32(d + sf + 96, 0);
    bsp_q3_expect("planar surface", d, len, BSP_OK, "");
    bsp_error err;
    assert_int_equal(bsp_q3_bsp_read(orig, len, NULL, &err), BSP_ERR_ARGUMENT);
    assert_string_equal(err.message, "q3 bsp: output is NULL");
    bsp_q3_bsp q;
    assert_int_equal(bsp_q3_bsp_read(NULL, 8, &q, &err), BSP_ERR_ARGUMENT);
    assert_string_equal(err.message, "q3 bsp: data is NULL with length 8");
    bsp_q3_bsp_free(NULL);
    free(d);
    free(orig);
}

/* Patches that add no brush: one whose shader does not collide, one whose
 * control points all lie on a line (every facet without area), and the
 * option turned off; the drop through the arch then reaches the floor. */
static void test_patches_that_add_nothing(void **state)
{
    (void)state;
    size_t len;
    unsigned char *d = bsp_q3_room(46, &len);
    const int32_t sh = bsp_q3_lump_ofs(d, BSP_Q3_LUMP_SHADERS), dv = bsp_q3_lump_ofs(d, BSP_Q3_LUMP_DRAWVERTS);
    const float in[3] = {0, 0, 240}, below[3] = {0, 0, 100};
    bsp_error err;
    for (int k = 0; k < 4; k++) {
        bsp_q3_options q3 = bsp_default_q3_options();
        if (k == 1)
            bsp_put_i32(d + sh + 72 + 68, 0);
        if (k == 2) {
            bsp_put_i32(d + sh + 72 + 68, (int32_t)BSP_Q3_CONTENTS_SOLID);
            for (int v = 0; v < 15; v++) /* on the line x = y = z */
                for (int c = 0; c < 3; c++)
                    bsp_put_f32(d + dv + 44 * v + 4 * c, (float)(10 * v));
        }
        if (k == 3)
            q3.patches = 0;
        bsp_model *m = bsp_model_from_q3_bsp(d, len, NULL, &q3, &err);
        if (!m)
            fail_msg("case %d: %s", k, err.message);
        bsp_model_info info = bsp_model_get_info(m);
        bsp_trace t = bsp_trace_line(m, bsp_model_hull(m, 0, 0), in, below);
        if (k == 0) {
            assert_true(info.num_brushes > 6);
            assert_true(t.fraction < 1.0f);
        } else {
            assert_int_equal(info.num_brushes, 6);
            assert_true(t.fraction == 1.0f);
            assert_int_equal(t.start_solid, 0);
        }
        bsp_model_free(m);
    }
    free(d);
}

/* The patch options out of range, a decoded file without models, and a
 * patch (33 x 33, curved both ways) that would make more than 2^18 facets
 * at the finest tolerance but not at the default. */
static void test_patch_limits(void **state)
{
    (void)state;
    size_t len;
    unsigned char *d = bsp_q3_room(46, &len);
    bsp_error err;
    static const float tols[4] = {0.001f, 65.0f, NAN, -1.0f};
    for (int k = 0; k < 4; k++) {
        bsp_q3_options q3 = bsp_default_q3_options();
        q3.patch_tolerance = tols[k];
        assert_null(bsp_model_from_q3_bsp(d, len, NULL, &q3, &err));
        assert_int_equal(err.status, BSP_ERR_RANGE);
        char want[128];
        snprintf(want, sizeof want, "q3 options: patch_tolerance %.9g outside 0.01..64", (double)tols[k]);
        assert_string_equal(err.message, want);
    }
    bsp_q3_bsp q;
    memset(&q, 0, sizeof q);
    assert_null(bsp_q3_bsp_model(&q, NULL, NULL, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_string_equal(err.message, "q3 bsp: no decoded file");
    bsp_q3_model one;
    memset(&one, 0, sizeof one);
    q.models = &one;
    assert_null(bsp_q3_bsp_model(&q, NULL, NULL, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    free(d);
    d = bsp_q3_room_patch(46, 33, 33, &len);
    bsp_q3_options fine = bsp_default_q3_options();
    fine.patch_tolerance = 0.01f;
    assert_null(bsp_model_from_q3_bsp(d, len, NULL, &fine, &err));
    assert_int_equal(err.status, BSP_ERR_RANGE);
    assert_string_equal(err.message,
                        "q3 bsp: surface 0: patches make more than 262144 facets at tolerance 0.00999999978 (raise it)");
    bsp_q3_bsp dq;
    assert_int_equal(bsp_q3_bsp_read(d, len, &dq, &err), BSP_OK);
    /* 16 x 16 pieces of 32 x 32 steps each way, two triangles a step */
    assert_int_equal((int)bsp_q3_patch_facets(&dq, 0, 0.01, NULL, 0), 16 * 16 * 32 * 32 * 2);
    bsp_q3_bsp_free(&dq);
    free(d);
}

/* Allocations of reading and compiling the room failing: each of the
 * first 64 (the reader's lumps, the brushes and facets assembled), then
 * every 2^k-th into the compile (62,000 in all): BSP_ERR_NOMEM and
 * nothing left allocated, until it compiles. */
static void test_allocation_failures(void **state)
{
    (void)state;
    size_t len;
    unsigned char *d = bsp_q3_room(46, &len);
    bsp_test_counter_install();
    long n = 0, tries = 0;
    for (;; n = n < 64 ? n + 1 : 2 * n, tries++) {
        bsp_test_counter_reset();
        bsp_test_counter_fail_after(n);
        bsp_error err;
        bsp_model *m = bsp_model_from_q3_bsp(d, len, NULL, NULL, &err);
        bsp_test_counter_fail_after(-1);
        if (m) {
            bsp_model_free(m);
            break;
        }
        if (err.status != BSP_ERR_NOMEM)
            fail_msg("allocation %ld failing: %s %s", n, bsp_status_name(err.status), err.message);
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
    }
    bsp_set_allocator(NULL);
    printf("q3 room: %ld allocation failures tried, compiled with none after %ld\n", tries, n);
    assert_true(n > 10000);
    free(d);
}

/* Whether a leaf of hull h holds contents c (an explicit stack). */
static int bsp_q3_hull_has(const bsp_model *m, const bsp_hull *h, int c)
{
    const bsp_node *nodes = bsp_model_nodes(m);
    int32_t stack[BSP_MAX_DEPTH + 1];
    int top = 0;
    if (h->root < 0)
        return h->root == c;
    stack[top++] = h->root;
    while (top > 0) {
        const bsp_node *n = &nodes[stack[--top]];
        for (int s = 0; s < 2; s++) {
            if (n->child[s] >= 0)
                stack[top++] = n->child[s];
            else if (n->child[s] == c)
                return 1;
        }
    }
    return 0;
}

/* Every shader's content flags set to one class: the world's brushes
 * become water, slime or lava leaves of the point hull (empty in the box
 * hulls, as for Quake's liquids), or player clip, which the point hull
 * lets through and the box hulls stop. */
static void test_liquid_and_clip_shaders(void **state)
{
    (void)state;
    size_t len;
    unsigned char *d = bsp_q3_read(BSP_Q3_TEST_LEVEL, &len);
    static const uint32_t flags[4] = {0x20, 0x10, 0x8, 0x10000};
    static const int want[4] = {BSP_CONTENTS_WATER, BSP_CONTENTS_SLIME, BSP_CONTENTS_LAVA, BSP_CONTENTS_SOLID};
    int32_t ofs = bsp_q3_lump_ofs(d, BSP_Q3_LUMP_SHADERS), shaders = bsp_q3_lump_len(d, BSP_Q3_LUMP_SHADERS) / 72;
    for (int c = 0; c < 4; c++) {
        for (int i = 0; i < shaders; i++)
            bsp_put_i32(d + ofs + 72 * i + 68, (int32_t)flags[c]);
        bsp_error err;
        bsp_model *m = bsp_model_from_q3_bsp(d, len, NULL, NULL, &err);
        if (!m)
            fail_msg("class %d: %s", c, err.message);
        const bsp_hull *point = bsp_model_hull(m, 0, 0), *player = bsp_model_hull(m, 0, 1);
        if (c < 3) {
            assert_true(bsp_q3_hull_has(m, point, want[c]));
            assert_false(bsp_q3_hull_has(m, point, BSP_CONTENTS_SOLID));
            assert_int_equal(player->root, BSP_CONTENTS_EMPTY);
        } else {
            assert_int_equal(point->root, BSP_CONTENTS_EMPTY);
            assert_true(bsp_q3_hull_has(m, player, BSP_CONTENTS_SOLID));
        }
        bsp_model_free(m);
    }
    free(d);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_level_against_brute_force),
        cmocka_unit_test(test_contents_class),
        cmocka_unit_test(test_structural_errors),
        cmocka_unit_test(test_patches_follow_the_curve),
        cmocka_unit_test(test_patch_level_against_brute_force),
        cmocka_unit_test(test_hand_made_versions),
        cmocka_unit_test(test_liquid_and_clip_shaders),
        cmocka_unit_test(test_surface_errors),
        cmocka_unit_test(test_patches_that_add_nothing),
        cmocka_unit_test(test_patch_limits),
        cmocka_unit_test(test_allocation_failures),
    };
    return cmocka_run_group_tests_name("q3_bsp", tests, NULL, NULL);
}
