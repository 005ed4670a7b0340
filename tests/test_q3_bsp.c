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
#include "bytes.h"
#include "q3_bsp.h"
#include "testutil.h"

#define BSP_Q3_TEST_LEVEL "data/q3dm6ish.bsp"

static unsigned char *bsp_q3_read(const char *path, size_t *len)
{
    char *d = bsp_test_read_file(path, len);
    if (!d)
        fail_msg("cannot read %s (tests run from tests/)", path);
    return (unsigned char *)d;
}

/* The colliding brushes of the file as .map text, sides as three points
 * on each plane (built here another way than the reader does: u = n x a
 * for the axis a least along n, v = n x u), solid brushes textured
 * "q3solid", player clip "clip": the input of brute force (brute.h), which
 * re-derives the planes itself and shares nothing with the compiler. One
 * entity per model that has such brushes; sub_of[k] = the model of the
 * k-th entity after the world. */
static char *bsp_q3_as_map(const bsp_q3_bsp *q, size_t *len, int *sub_of, int *num_subs)
{
    size_t cap = 1 << 20, n = 0;
    char *t = malloc(cap);
    assert_non_null(t);
    *num_subs = 0;
    for (size_t m = 0; m < q->num_models; m++) {
        int any = 0;
        for (int32_t i = 0; i < q->models[m].num_brushes; i++) {
            const bsp_q3_brush *b = &q->brushes[q->models[m].first_brush + i];
            uint32_t f = q->shaders[b->shader].content_flags;
            if (!(f & (BSP_Q3_CONTENTS_SOLID | BSP_Q3_CONTENTS_PLAYERCLIP)))
                continue;
            if (!any) {
                if (m > 0)
                    sub_of[(*num_subs)++] = (int)m;
                any = 1;
                n += (size_t)snprintf(t + n, cap - n, "{\n\"classname\" \"%s\"\n", m == 0 ? "worldspawn" : "func_wall");
            }
            n += (size_t)snprintf(t + n, cap - n, "{\n");
            for (int32_t k = 0; k < b->num_sides; k++) {
                const bsp_q3_plane *pl = &q->planes[q->sides[b->first_side + k].plane];
                double nv[3] = {pl->normal[0], pl->normal[1], pl->normal[2]};
                double l = sqrt(nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]);
                for (int j = 0; j < 3; j++)
                    nv[j] /= l;
                int ax = 0;
                for (int j = 1; j < 3; j++)
                    if (fabs(nv[j]) < fabs(nv[ax]))
                        ax = j;
                double e[3] = {0, 0, 0}, u[3], v[3], p1[3];
                e[ax] = 1;
                u[0] = nv[1] * e[2] - nv[2] * e[1];
                u[1] = nv[2] * e[0] - nv[0] * e[2];
                u[2] = nv[0] * e[1] - nv[1] * e[0];
                l = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
                for (int j = 0; j < 3; j++)
                    u[j] /= l;
                v[0] = nv[1] * u[2] - nv[2] * u[1];
                v[1] = nv[2] * u[0] - nv[0] * u[2];
                v[2] = nv[0] * u[1] - nv[1] * u[0];
                for (int j = 0; j < 3; j++)
                    p1[j] = nv[j] * pl->dist;
                n += (size_t)snprintf(t + n, cap - n, "( %.17g %.17g %.17g ) ( %.17g %.17g %.17g ) ( %.17g %.17g %.17g ) %s 0 0 0 1 1\n",
                                      p1[0] + 128 * u[0], p1[1] + 128 * u[1], p1[2] + 128 * u[2], p1[0], p1[1], p1[2],
                                      p1[0] + 128 * v[0], p1[1] + 128 * v[1], p1[2] + 128 * v[2],
                                      (f & BSP_Q3_CONTENTS_SOLID) ? "q3solid" : "clip");
                if (cap - n < 4096) {
                    cap *= 2;
                    t = realloc(t, cap);
                    assert_non_null(t);
                }
            }
            n += (size_t)snprintf(t + n, cap - n, "}\n");
        }
        if (any)
            n += (size_t)snprintf(t + n, cap - n, "}\n");
    }
    *len = n;
    return t;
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
    char *text = bsp_q3_as_map(&q, &tlen, sub_of, &nsubs);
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_level_against_brute_force),
        cmocka_unit_test(test_contents_class),
        cmocka_unit_test(test_structural_errors),
        cmocka_unit_test(test_patches_follow_the_curve),
    };
    return cmocka_run_group_tests_name("q3_bsp", tests, NULL, NULL);
}
