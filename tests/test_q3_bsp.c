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
    bsp_model *m = bsp_q3_bsp_model(&q, NULL, &err);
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
    assert_null(bsp_model_from_q3_bsp(NULL, 5, NULL, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    assert_null(bsp_q3_bsp_model(NULL, NULL, &err));
    assert_int_equal(err.status, BSP_ERR_ARGUMENT);
    bsp_compile_options bad = bsp_default_compile_options();
    bad.num_hulls = 0;
    assert_null(bsp_model_from_q3_bsp(orig, len, &bad, &err));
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
            bsp_model *m = bsp_q3_bsp_model(&q, NULL, &err);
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
        bsp_model *m = bsp_model_from_q3_bsp(d, len, NULL, &err);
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
        cmocka_unit_test(test_liquid_and_clip_shaders),
    };
    return cmocka_run_group_tests_name("q3_bsp", tests, NULL, NULL);
}
