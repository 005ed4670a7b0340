/* The compiler (src/compile/compile.c): trees against brute force over brushes
 * (tests/support/brute.c), options, errors, determinism and memory. */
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
#include "compile.h"
#include "levelgen.h"
#include "mem.h"
#include "model.h"
#include "testutil.h"

#define E BSP_CONTENTS_EMPTY
#define S BSP_CONTENTS_SOLID

/* ---- helpers -------------------------------------------------------------------- */

static char *bsp_read(const char *path, size_t *len)
{
    char *text = bsp_test_read_file(path, len);
    if (!text)
        fail_msg("cannot read %s (tests run from tests/)", path);
    return text;
}

/* Collects the messages of bsp_set_log, one line each. */
typedef struct bsp_test_log {
    int count;
    int last_level;
    char text[1024];
} bsp_test_log;

static void bsp_test_log_append(int level, const char *message, void *user)
{
    bsp_test_log *log = user;
    size_t used = strlen(log->text);
    snprintf(log->text + used, sizeof log->text - used, "%s\n", message);
    log->count++;
    log->last_level = level;
}

static bsp_model *bsp_compile_ok(const char *text, size_t len, const bsp_compile_options *o)
{
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, o, &err);
    if (!m)
        fail_msg("compile failed: %s (%s, line %d)", err.message, bsp_status_name(err.status), err.line);
    return m;
}

/* Parses and compiles text into trees (o NULL: defaults). */
static void bsp_trees_of(const char *text, size_t len, const bsp_compile_options *o, bsp_compiled *c)
{
    bsp_compile_options defaults = bsp_default_compile_options();
    bsp_map map;
    bsp_error err;
    assert_int_equal(bsp_map_parse(text, len, &map, &err), BSP_OK);
    if (bsp_compile_trees(&map, o ? o : &defaults, c, &err) != BSP_OK)
        fail_msg("compile failed: %s", err.message);
    bsp_map_free(&map);
}

/* Appends an axial box brush (sides in qbsp's point order, normals out). */
static size_t bsp_put_box(char *buf, size_t n, size_t cap, const int lo[3], const int hi[3], const char *tex)
{
    int w = snprintf(buf + n, cap - n,
                     "{\n"
                     "( %d 0 0 ) ( %d 1 0 ) ( %d 0 1 ) %s 0 0 0 1 1\n"
                     "( %d 0 0 ) ( %d 0 1 ) ( %d 1 0 ) %s 0 0 0 1 1\n"
                     "( 0 %d 0 ) ( 0 %d 1 ) ( 1 %d 0 ) %s 0 0 0 1 1\n"
                     "( 0 %d 0 ) ( 1 %d 0 ) ( 0 %d 1 ) %s 0 0 0 1 1\n"
                     "( 0 0 %d ) ( 1 0 %d ) ( 0 1 %d ) %s 0 0 0 1 1\n"
                     "( 0 0 %d ) ( 0 1 %d ) ( 1 0 %d ) %s 0 0 0 1 1\n"
                     "}\n",
                     lo[0], lo[0], lo[0], tex, hi[0], hi[0], hi[0], tex, lo[1], lo[1], lo[1], tex, hi[1], hi[1],
                     hi[1], tex, lo[2], lo[2], lo[2], tex, hi[2], hi[2], hi[2], tex);
    assert_true(w > 0 && (size_t)w < cap - n);
    return n + (size_t)w;
}

/* A worldspawn holding the given boxes. */
static size_t bsp_boxes_map(char *buf, size_t cap, int count, const int (*lo)[3], const int (*hi)[3],
                            const char *const *tex)
{
    size_t n = (size_t)snprintf(buf, cap, "{\n\"classname\" \"worldspawn\"\n");
    for (int i = 0; i < count; i++)
        n = bsp_put_box(buf, n, cap, lo[i], hi[i], tex ? tex[i] : "t");
    n += (size_t)snprintf(buf + n, cap - n, "}\n");
    return n;
}

/* Walks every tree checking the shape the model relies on: children after
 * parents, reachable exactly once, no node with two equal leaves. */
static void bsp_check_tree_shape(const bsp_tree *t, size_t num_planes)
{
    if (t->root < 0) {
        assert_int_equal(t->num_nodes, 0);
        return;
    }
    assert_true((size_t)t->root < t->num_nodes);
    size_t leaves = 0;
    for (size_t i = 0; i < t->num_nodes; i++) {
        const bsp_cnode *n = &t->nodes[i];
        assert_true(n->plane >= 0 && (size_t)n->plane < num_planes);
        assert_int_equal(n->plane & 1, 0); /* canonical orientation */
        for (int c = 0; c < 2; c++) {
            if (n->child[c] >= 0)
                assert_true((size_t)n->child[c] > i && (size_t)n->child[c] < t->num_nodes);
            else
                leaves++;
        }
        assert_false(n->child[0] < 0 && n->child[0] == n->child[1]);
    }
    assert_int_equal(leaves, t->num_nodes + 1); /* a full binary tree */
    assert_int_equal(leaves, t->num_leaves);
}

typedef struct bsp_check_stats {
    long points, nonempty;
} bsp_check_stats;

/* Compiled contents (the compile-time tree in double, and the model in
 * float) equal brute force at random points farther than 0.01 from any
 * decision boundary, for every submodel and hull. Half of the points are
 * uniform over the submodel's bounds, half near one of its brushes. */
static bsp_check_stats bsp_check_level(const char *label, const char *text, size_t len,
                                       const bsp_compile_options *o, uint64_t seed, int points)
{
    bsp_check_stats st = {0, 0};
    bsp_brute *brute = bsp_brute_create(text, len);
    assert_non_null(brute);
    bsp_compiled c;
    bsp_trees_of(text, len, o, &c);
    bsp_error err;
    bsp_model *m = bsp_compiled_model(&c, &err);
    assert_non_null(m);
    assert_int_equal(c.num_submodels, brute->num_submodels);
    assert_int_equal(c.dropped_brushes, brute->num_dropped);
    for (int i = 0; i < c.dropped_brushes; i++)
        assert_int_equal(c.dropped_lines[i], brute->dropped_lines[i]);

    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    for (int s = 0; s < c.num_submodels; s++) {
        int nb = 0;
        for (int i = 0; i < brute->num_brushes; i++)
            nb += brute->brushes[i].submodel == s;
        int n = s == 0 ? points : points / 8 > 40 ? points / 8 : 40;
        for (int h = 0; h < c.num_hulls; h++) {
            const bsp_tree *t = &c.trees[s * c.num_hulls + h];
            bsp_check_tree_shape(t, c.pool.num_planes);
            const bsp_hull *hull = bsp_model_hull(m, s, h);
            assert_non_null(hull);
            double mins[3], maxs[3];
            for (int k = 0; k < 3; k++) {
                mins[k] = o->hull_mins[h][k];
                maxs[k] = o->hull_maxs[h][k];
            }
            for (int i = 0; i < n; i++) {
                double p[3];
                if (nb && (i & 1)) {
                    int pick = bsp_test_rng_int(&r, 0, nb - 1);
                    const bsp_brute_brush *b = NULL;
                    for (int j = 0; j < brute->num_brushes; j++)
                        if (brute->brushes[j].submodel == s && pick-- == 0)
                            b = &brute->brushes[j];
                    for (int k = 0; k < 3; k++)
                        p[k] = bsp_test_rng_uniform(&r, b->mins[k] - maxs[k] - 24, b->maxs[k] - mins[k] + 24);
                } else {
                    for (int k = 0; k < 3; k++)
                        p[k] = bsp_test_rng_uniform(&r, c.submodels[s].mins[k] - 96, c.submodels[s].maxs[k] + 96);
                }
                double margin;
                int want = bsp_brute_contents(brute, s, mins, maxs, p, &margin);
                if (margin < 0.01)
                    continue;
                int got = bsp_tree_contents(t, c.pool.planes, p);
                const float pf[3] = {(float)p[0], (float)p[1], (float)p[2]};
                int got_model = bsp_point_contents(m, hull, pf);
                if (got != want || got_model != want)
                    fail_msg("%s seed %llu submodel %d hull %d: point (%.17g %.17g %.17g): tree %d, model %d, "
                             "brute force %d (margin %g)",
                             label, (unsigned long long)seed, s, h, p[0], p[1], p[2], got, got_model, want, margin);
                st.points++;
                st.nonempty += want != E;
            }
        }
    }
    bsp_model_free(m);
    bsp_compiled_free(&c);
    bsp_brute_free(brute);
    return st;
}

static int bsp_model_at(const bsp_model *m, int sub, int hull, float x, float y, float z)
{
    const float p[3] = {x, y, z};
    return bsp_point_contents(m, bsp_model_hull(m, sub, hull), p);
}

/* ---- options and errors ----------------------------------------------------------- */

static void test_default_options(void **state)
{
    (void)state;
    bsp_compile_options o = bsp_default_compile_options();
    assert_int_equal(o.num_hulls, 3);
    const float want[3][2][3] = {{{0, 0, 0}, {0, 0, 0}},
                                 {{-16, -16, -24}, {16, 16, 32}},
                                 {{-32, -32, -24}, {32, 32, 64}}};
    for (int h = 0; h < 3; h++)
        for (int k = 0; k < 3; k++) {
            assert_true(o.hull_mins[h][k] == want[h][0][k]);
            assert_true(o.hull_maxs[h][k] == want[h][1][k]);
        }
    assert_int_equal(o.seed, 0);
    assert_int_equal(o.splitter_samples, 0);
    assert_int_equal(o.splitter, BSP_SPLITTER_SAH);
    assert_int_equal(o.verbose, 0);
    assert_int_equal(bsp_compile_check_options(&o, NULL), BSP_OK);
}

/* The cube 0..64. */
static size_t bsp_box_map(char *buf, size_t cap)
{
    static const int lo[1][3] = {{0, 0, 0}}, hi[1][3] = {{64, 64, 64}};
    return bsp_boxes_map(buf, cap, 1, lo, hi, NULL);
}

static void bsp_expect_error(const char *text, size_t len, const bsp_compile_options *o, int status,
                             int line, const char *fragment)
{
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, o, &err);
    assert_null(m);
    assert_int_equal(err.status, status);
    assert_int_equal(err.line, line);
    if (!strstr(err.message, fragment))
        fail_msg("message \"%s\" lacks \"%s\"", err.message, fragment);
}

static void test_bad_options_and_text(void **state)
{
    (void)state;
    char box[1024];
    const size_t len = bsp_box_map(box, sizeof box);
    bsp_compile_options o = bsp_default_compile_options();
    o.num_hulls = 0;
    bsp_expect_error(box, len, &o, BSP_ERR_RANGE, 0, "num_hulls 0");
    o.num_hulls = BSP_MAX_HULLS + 1;
    bsp_expect_error(box, len, &o, BSP_ERR_RANGE, 0, "num_hulls 9");
    o = bsp_default_compile_options();
    o.hull_mins[1][2] = NAN;
    bsp_expect_error(box, len, &o, BSP_ERR_NONFINITE, 0, "hull 1: box coordinate 2");
    o = bsp_default_compile_options();
    o.hull_maxs[2][0] = INFINITY;
    bsp_expect_error(box, len, &o, BSP_ERR_NONFINITE, 0, "hull 2");
    o = bsp_default_compile_options();
    o.hull_mins[1][0] = 17;
    bsp_expect_error(box, len, &o, BSP_ERR_RANGE, 0, "hull 1: mins[0] = 17 > maxs[0] = 16");
    o = bsp_default_compile_options();
    o.hull_maxs[1][1] = 1e6f;
    bsp_expect_error(box, len, &o, BSP_ERR_RANGE, 0, "beyond");
    o = bsp_default_compile_options();
    o.hull_mins[2][2] = -70000.0f;
    bsp_expect_error(box, len, &o, BSP_ERR_RANGE, 0, "hull 2: box coordinate 2 beyond +-65536");
    o = bsp_default_compile_options();
    o.splitter_samples = -1;
    bsp_expect_error(box, len, &o, BSP_ERR_RANGE, 0, "splitter_samples");
    o = bsp_default_compile_options();
    o.splitter = 2;
    bsp_expect_error(box, len, &o, BSP_ERR_RANGE, 0, "splitter 2 is neither BSP_SPLITTER_SAH (0) nor _BALANCE (1)");
    o.splitter = -1;
    bsp_expect_error(box, len, &o, BSP_ERR_RANGE, 0, "splitter -1");
    /* Hulls past num_hulls are not looked at. */
    o = bsp_default_compile_options();
    o.num_hulls = 1;
    o.hull_mins[2][0] = NAN;
    bsp_model *m = bsp_compile_ok(box, len, &o);
    assert_int_equal(bsp_model_get_info(m).num_hulls, 1);
    bsp_model_free(m);

    bsp_expect_error(NULL, 10, NULL, BSP_ERR_ARGUMENT, 0, "text is NULL");
    /* The reader's error and line pass through. */
    const char bad[] = "{\n\"classname\" \"worldspawn\"\n{\n( 0 0 0 ) ( 0 1 0 ) oops\n}\n}\n";
    bsp_error err;
    assert_null(bsp_compile_map(bad, sizeof bad - 1, NULL, &err));
    assert_int_equal(err.status, BSP_ERR_PARSE);
    assert_int_equal(err.line, 4);
    /* Nothing to compile. */
    const char none[] = "{\n\"classname\" \"worldspawn\"\n}\n";
    bsp_expect_error(none, sizeof none - 1, NULL, BSP_ERR_EMPTY, 0, "no usable world brushes");
    /* Only a degenerate brush. */
    const char flat[] = "{\n\"classname\" \"worldspawn\"\n{\n"
                        "( 0 0 0 ) ( 1 1 1 ) ( 2 2 2 ) t 0 0 0 1 1\n"
                        "( 64 0 0 ) ( 64 0 1 ) ( 64 1 0 ) t 0 0 0 1 1\n"
                        "( 0 0 0 ) ( 0 0 1 ) ( 1 0 0 ) t 0 0 0 1 1\n"
                        "( 0 64 0 ) ( 1 64 0 ) ( 0 64 1 ) t 0 0 0 1 1\n"
                        "}\n}\n";
    bsp_expect_error(flat, sizeof flat - 1, NULL, BSP_ERR_EMPTY, 0, "1 dropped");
}

/* Runs a verbose compile of text with stderr captured into log[cap]. */
static void bsp_compile_verbose_log(const char *text, size_t len, char *log, size_t cap)
{
    bsp_test_log got = {0};
    bsp_set_log(bsp_test_log_append, &got);
    bsp_compile_options verbose = bsp_default_compile_options();
    verbose.verbose = 1;
    bsp_model *m = bsp_compile_ok(text, len, &verbose);
    bsp_set_log(NULL, NULL);
    bsp_model_free(m);
    assert_true(got.count > 0);
    snprintf(log, cap, "%s", got.text);
}

static void test_dropped_brushes_are_counted_with_lines(void **state)
{
    (void)state;
    /* Brush at line 3 is fine, line 12 has collinear points, line 21 is
     * open (five sides), line 28 has a duplicate plane: only that side is
     * dropped, as qbsp does, and the brush kept. */
    const char text[] =
        "{\n\"classname\" \"worldspawn\"\n"
        "{\n"
        "( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n"
        "( 64 0 0 ) ( 64 0 1 ) ( 64 1 0 ) t 0 0 0 1 1\n"
        "( 0 0 0 ) ( 0 0 1 ) ( 1 0 0 ) t 0 0 0 1 1\n"
        "( 0 64 0 ) ( 1 64 0 ) ( 0 64 1 ) t 0 0 0 1 1\n"
        "( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) t 0 0 0 1 1\n"
        "( 0 0 64 ) ( 0 1 64 ) ( 1 0 64 ) t 0 0 0 1 1\n"
        "}\n"
        "\n"
        "{\n"
        "( 0 0 0 ) ( 1 1 1 ) ( 2 2 2 ) t 0 0 0 1 1\n"
        "( 64 0 0 ) ( 64 0 1 ) ( 64 1 0 ) t 0 0 0 1 1\n"
        "( 0 0 0 ) ( 0 0 1 ) ( 1 0 0 ) t 0 0 0 1 1\n"
        "( 0 64 0 ) ( 1 64 0 ) ( 0 64 1 ) t 0 0 0 1 1\n"
        "( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) t 0 0 0 1 1\n"
        "( 0 0 64 ) ( 0 1 64 ) ( 1 0 64 ) t 0 0 0 1 1\n"
        "}\n"
        "\n"
        "{\n"
        "( 100 0 0 ) ( 100 1 0 ) ( 100 0 1 ) t 0 0 0 1 1\n"
        "( 164 0 0 ) ( 164 0 1 ) ( 164 1 0 ) t 0 0 0 1 1\n"
        "( 0 0 0 ) ( 0 0 1 ) ( 1 0 0 ) t 0 0 0 1 1\n"
        "( 0 64 0 ) ( 1 64 0 ) ( 0 64 1 ) t 0 0 0 1 1\n"
        "( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) t 0 0 0 1 1\n"
        "}\n"
        "{\n"
        "( 200 0 0 ) ( 200 1 0 ) ( 200 0 1 ) t 0 0 0 1 1\n"
        "( 264 0 0 ) ( 264 0 1 ) ( 264 1 0 ) t 0 0 0 1 1\n"
        "( 264 5 5 ) ( 264 5 6 ) ( 264 6 5 ) t 0 0 0 1 1\n"
        "( 0 0 0 ) ( 0 0 1 ) ( 1 0 0 ) t 0 0 0 1 1\n"
        "( 0 64 0 ) ( 1 64 0 ) ( 0 64 1 ) t 0 0 0 1 1\n"
        "( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) t 0 0 0 1 1\n"
        "( 0 0 64 ) ( 0 1 64 ) ( 1 0 64 ) t 0 0 0 1 1\n"
        "}\n"
        "}\n";
    bsp_compiled c;
    bsp_trees_of(text, sizeof text - 1, NULL, &c);
    assert_int_equal(c.num_brushes, 2);
    assert_int_equal(c.dropped_brushes, 2);
    assert_int_equal(c.dropped_lines[0], 12);
    assert_int_equal(c.dropped_lines[1], 21);
    bsp_compiled_free(&c);
    bsp_model *m = bsp_compile_ok(text, sizeof text - 1, NULL);
    assert_int_equal(bsp_model_get_info(m).dropped_brushes, 2);
    assert_int_equal(bsp_model_at(m, 0, 0, 232, 32, 32), S);
    bsp_model_free(m);

    /* verbose: one warning per dropped brush to the log, naming its line;
     * without verbose, none. */
    bsp_test_log log = {0};
    bsp_set_log(bsp_test_log_append, &log);
    m = bsp_compile_ok(text, sizeof text - 1, NULL);
    bsp_model_free(m);
    assert_int_equal(log.count, 0);
    bsp_compile_options verbose = bsp_default_compile_options();
    verbose.verbose = 1;
    m = bsp_compile_ok(text, sizeof text - 1, &verbose);
    bsp_set_log(NULL, NULL);
    bsp_model_free(m);
    assert_int_equal(log.count, 2);
    assert_int_equal(log.last_level, BSP_LOG_WARNING);
    assert_string_equal(log.text, "line 12: brush dropped: side without a plane (collinear points)\n"
                                  "line 21: brush dropped: unbounded\n");
    bsp_brute *b = bsp_brute_create(text, sizeof text - 1);
    assert_int_equal(b->num_dropped, 2);
    assert_int_equal(b->dropped_lines[1], 21);
    assert_int_equal(b->num_brushes, 2);
    bsp_brute_free(b);
}

/* Brushes inside the coordinate limit whose expansion by the player and
 * large hulls reaches past it: the expansion is clipped at the limit, the
 * compile succeeds, the brushes are counted and named, and the box hulls
 * agree with brute force at every origin within the limit. */
static void test_expansion_past_the_limit_is_clipped(void **state)
{
    (void)state;
    const int lo[3][3] = {{0, 0, 0}, {131000, 0, 0}, {-131060, 0, -131050}};
    const int hi[3][3] = {{64, 64, 64}, {131060, 64, 64}, {-131000, 64, -131000}};
    char text[2048];
    size_t len = bsp_boxes_map(text, sizeof text, 3, lo, hi, NULL);
    bsp_compiled c;
    bsp_trees_of(text, len, NULL, &c);
    assert_int_equal(c.num_brushes, 3);
    assert_int_equal(c.dropped_brushes, 0);
    assert_int_equal(c.clipped_brushes, 2);
    assert_int_equal(c.clipped_lines[0], 11);
    assert_int_equal(c.clipped_lines[1], 19);
    bsp_brute *brute = bsp_brute_create(text, len);
    assert_non_null(brute);
    long checked = 0, solid = 0;
    for (int h = 1; h < 3; h++) {
        double mins[3], maxs[3];
        for (int k = 0; k < 3; k++) {
            mins[k] = c.hull_mins[h][k];
            maxs[k] = c.hull_maxs[h][k];
        }
        for (int b = 1; b < 3; b++)
            for (double x = lo[b][0] - 80.25; x <= hi[b][0] + 80.25; x += 0.5)
                for (double z = lo[b][2] - 100.25; z <= hi[b][2] + 100.25; z += 2.5) {
                    const double p[3] = {x, 32, z};
                    if (fabs(x) > BSP_WORLD_LIMIT || fabs(z) > BSP_WORLD_LIMIT)
                        continue;
                    double margin;
                    int want = bsp_brute_contents(brute, 0, mins, maxs, p, &margin);
                    if (fabs(margin) < 0.01)
                        continue;
                    assert_int_equal(bsp_tree_contents(&c.trees[h], c.pool.planes, p), want);
                    checked++;
                    solid += want == S;
                }
    }
    assert_true(checked > 10000 && solid > 1000);
    bsp_brute_free(brute);
    bsp_compiled_free(&c);

    char log[1024];
    bsp_compile_verbose_log(text, len, log, sizeof log);
    assert_non_null(strstr(log, "line 11: brush expanded for hull 1 reaches past +-131072, clipped there\n"));
    assert_non_null(strstr(log, "line 19: brush expanded for hull 1 reaches past +-131072, clipped there\n"));
    assert_null(strstr(log, "line 3:"));
}

/* Two sides of one brush within the plane pool's distance tolerance (the
 * thick plane, 1e-3) are one plane: the later side is dropped and the brush
 * kept, by the compiler and by brute force alike; 0.0015 apart they are two
 * planes and the brush lies behind both. */
static void test_duplicate_plane_tolerance(void **state)
{
    (void)state;
    const double extra[3] = {64.0005, 64.0015, 63.9991};
    for (int i = 0; i < 3; i++) {
        char text[1024];
        int n = snprintf(text, sizeof text,
                         "{\n\"classname\" \"worldspawn\"\n{\n"
                         "( 0 0 0 ) ( 0 1 0 ) ( 0 0 1 ) t 0 0 0 1 1\n"
                         "( 64 0 0 ) ( 64 0 1 ) ( 64 1 0 ) t 0 0 0 1 1\n"
                         "( %.17g 5 5 ) ( %.17g 5 6 ) ( %.17g 6 5 ) t 0 0 0 1 1\n"
                         "( 0 0 0 ) ( 0 0 1 ) ( 1 0 0 ) t 0 0 0 1 1\n"
                         "( 0 64 0 ) ( 1 64 0 ) ( 0 64 1 ) t 0 0 0 1 1\n"
                         "( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) t 0 0 0 1 1\n"
                         "( 0 0 64 ) ( 0 1 64 ) ( 1 0 64 ) t 0 0 0 1 1\n"
                         "}\n{\n"
                         "( 100 0 0 ) ( 100 1 0 ) ( 100 0 1 ) t 0 0 0 1 1\n"
                         "( 164 0 0 ) ( 164 0 1 ) ( 164 1 0 ) t 0 0 0 1 1\n"
                         "( 0 0 0 ) ( 0 0 1 ) ( 1 0 0 ) t 0 0 0 1 1\n"
                         "( 0 64 0 ) ( 1 64 0 ) ( 0 64 1 ) t 0 0 0 1 1\n"
                         "( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) t 0 0 0 1 1\n"
                         "( 0 0 64 ) ( 0 1 64 ) ( 1 0 64 ) t 0 0 0 1 1\n"
                         "}\n}\n",
                         extra[i], extra[i], extra[i]);
        assert_true(n > 0 && (size_t)n < sizeof text);
        bsp_compiled c;
        bsp_trees_of(text, (size_t)n, NULL, &c);
        assert_int_equal(c.dropped_brushes, 0);
        assert_int_equal(c.num_brushes, 2);
        bsp_compiled_free(&c);
        bsp_model *m = bsp_compile_ok(text, (size_t)n, NULL);
        double edge = i == 2 ? 63.9991 : 64; /* the first side of a pooled pair stands for both */
        assert_int_equal(bsp_model_at(m, 0, 0, (float)(edge - 0.002), 32, 32), S);
        assert_int_equal(bsp_model_at(m, 0, 0, (float)(edge + 0.002), 32, 32), E);
        bsp_model_free(m);
        bsp_brute *b = bsp_brute_create(text, (size_t)n);
        assert_non_null(b);
        assert_int_equal(b->num_dropped, 0);
        assert_int_equal(b->num_brushes, 2);
        bsp_brute_free(b);
    }
}

/* ---- hand-made trees ---------------------------------------------------------------- */

static void test_box_tree(void **state)
{
    (void)state;
    char box[1024];
    bsp_compiled c;
    bsp_trees_of(box, bsp_box_map(box, sizeof box), NULL, &c);
    assert_int_equal(c.num_submodels, 1);
    assert_int_equal(c.num_hulls, 3);
    for (int h = 0; h < 3; h++) {
        const bsp_tree *t = &c.trees[h];
        /* One convex brush: one node per side, a chain of six. */
        assert_int_equal(t->num_nodes, 6);
        assert_int_equal(t->depth, 6);
        assert_int_equal(t->num_leaves, 7);
        assert_int_equal(t->num_splits, 0);
        bsp_check_tree_shape(t, c.pool.num_planes);
        int solid = 0;
        for (size_t i = 0; i < t->num_nodes; i++)
            for (int k = 0; k < 2; k++)
                solid += t->nodes[i].child[k] == S;
        assert_int_equal(solid, 1);
        for (size_t i = 0; i < t->num_nodes; i++)
            assert_int_equal(bsp_plane_type(&c.pool.planes[t->nodes[i].plane]) < 3, 1);
    }
    /* Point hull: the box itself; player hull: x in (-16, 80), z in (-32, 88). */
    const double in0[3] = {32, 32, 32}, out0[3] = {-1, 32, 32};
    assert_int_equal(bsp_tree_contents(&c.trees[0], c.pool.planes, in0), S);
    assert_int_equal(bsp_tree_contents(&c.trees[0], c.pool.planes, out0), E);
    const double in1[3] = {-15.5, 32, -31.5}, out1[3] = {-16.5, 32, 32}, out2[3] = {32, 32, 88.5};
    assert_int_equal(bsp_tree_contents(&c.trees[1], c.pool.planes, in1), S);
    assert_int_equal(bsp_tree_contents(&c.trees[1], c.pool.planes, out1), E);
    assert_int_equal(bsp_tree_contents(&c.trees[1], c.pool.planes, out2), E);
    const float sm[3] = {0, 0, 0}, sx[3] = {64, 64, 64};
    for (int k = 0; k < 3; k++) {
        assert_true(c.submodels[0].mins[k] == sm[k]);
        assert_true(c.submodels[0].maxs[k] == sx[k]);
    }
    bsp_compiled_free(&c);
}

/* Two overlapping boxes and a water box half inside one of them: faces
 * inside other brushes need no node. */
static void test_hidden_faces_need_no_nodes(void **state)
{
    (void)state;
    /* x 0..64 and x 32..128 with the same y and z: the union is one box. */
    static const int lo[2][3] = {{0, 0, 0}, {32, 0, 0}}, hi[2][3] = {{64, 64, 64}, {128, 64, 64}};
    char text[2048];
    bsp_compiled c;
    bsp_trees_of(text, bsp_boxes_map(text, sizeof text, 2, lo, hi, NULL), NULL, &c);
    for (int h = 0; h < 3; h++) {
        assert_int_equal(c.trees[h].num_nodes, 6);
        bsp_check_tree_shape(&c.trees[h], c.pool.num_planes);
    }
    const double mid[3] = {48, 32, 32}, end[3] = {120, 32, 32}, past[3] = {129, 32, 32};
    assert_int_equal(bsp_tree_contents(&c.trees[0], c.pool.planes, mid), S);
    assert_int_equal(bsp_tree_contents(&c.trees[0], c.pool.planes, end), S);
    assert_int_equal(bsp_tree_contents(&c.trees[0], c.pool.planes, past), E);
    bsp_compiled_free(&c);
}

static void test_contents_by_hull(void **state)
{
    (void)state;
    /* Side by side along x: water 0..64, slime 64..128, lava 128..192,
     * sky 192..256, clip 256..320, and a solid box inside the water
     * (16..48) that wins there. */
    static const char *const tex[6] = {"*04water1", "*slime0", "*lava1", "sky1", "clip", "wall"};
    static const int lo[6][3] = {{0, 0, 0}, {64, 0, 0}, {128, 0, 0}, {192, 0, 0}, {256, 0, 0}, {16, 16, 16}};
    static const int hi[6][3] = {{64, 64, 64}, {128, 64, 64}, {192, 64, 64}, {256, 64, 64}, {320, 64, 64}, {48, 48, 48}};
    char text[8192];
    size_t n = bsp_boxes_map(text, sizeof text, 6, lo, hi, tex);
    bsp_model *m = bsp_compile_ok(text, n, NULL);
    const float pts[7][3] = {{8, 32, 8}, {32, 32, 32}, {96, 32, 32}, {160, 32, 32},
                             {224, 32, 32}, {288, 32, 32}, {400, 32, 32}};
    const int point[7] = {BSP_CONTENTS_WATER, S, BSP_CONTENTS_SLIME, BSP_CONTENTS_LAVA, BSP_CONTENTS_SKY, E, E};
    const int box[7] = {S, S, E, E, S, S, E}; /* the water point is near the solid box */
    for (int i = 0; i < 7; i++) {
        assert_int_equal(bsp_point_contents(m, bsp_model_hull(m, 0, 0), pts[i]), point[i]);
        assert_int_equal(bsp_point_contents(m, bsp_model_hull(m, 0, 1), pts[i]), box[i]);
    }
    /* Box hull points away from the solid box: liquids are empty. */
    const float water_far[3] = {4, 60, 4};
    assert_int_equal(bsp_point_contents(m, bsp_model_hull(m, 0, 0), water_far), BSP_CONTENTS_WATER);
    assert_int_equal(bsp_point_contents(m, bsp_model_hull(m, 0, 1), water_far), S); /* 16 from the solid box */
    const float water_farther[3] = {4, 60, 120};
    assert_int_equal(bsp_point_contents(m, bsp_model_hull(m, 0, 1), water_farther), E);
    /* Submodel bounds leave out the clip brush (absent in the point hull). */
    float mins[3], maxs[3];
    assert_int_equal(bsp_model_submodel_bounds(m, 0, mins, maxs), BSP_OK);
    assert_true(mins[0] == 0 && maxs[0] == 256 && maxs[2] == 64);
    bsp_model_free(m);
    bsp_compile_options o = bsp_default_compile_options();
    bsp_check_level("contents", text, n, &o, 3, 3000);
}

/* ---- against brute force ------------------------------------------------------------- */

static void test_random_levels_match_brute_force(void **state)
{
    (void)state;
    const uint64_t seeds[3] = {1, 2, 20240611};
    long total = 0, nonempty = 0;
    for (int i = 0; i < 3; i++) {
        bsp_levelgen_options lo = bsp_levelgen_defaults();
        lo.num_brushes = i == 2 ? 300 : 200;
        lo.extent = i == 1 ? 512 : 1024; /* denser overlaps */
        size_t len;
        char *text = bsp_levelgen(seeds[i], &lo, &len);
        assert_non_null(text);
        /* Both splitters: different trees, the same solid. */
        for (int splitter = BSP_SPLITTER_SAH; splitter <= BSP_SPLITTER_BALANCE; splitter++) {
            bsp_compile_options o = bsp_default_compile_options();
            o.splitter = splitter;
            bsp_check_stats st = bsp_check_level(splitter == BSP_SPLITTER_SAH ? "levelgen sah" : "levelgen balance",
                                                 text, len, &o, seeds[i], 2000);
            total += st.points;
            nonempty += st.nonempty;
        }
        free(text);
    }
    assert_true(total > 30000);
    assert_true(nonempty > total / 5);
}

static void test_sampled_splitters_and_odd_hulls(void **state)
{
    (void)state;
    bsp_levelgen_options lo = bsp_levelgen_defaults();
    lo.num_brushes = 150;
    size_t len;
    char *text = bsp_levelgen(77, &lo, &len);
    bsp_compile_options o = bsp_default_compile_options();
    o.splitter_samples = 5;
    o.seed = 99;
    o.num_hulls = 4;
    /* A box off the origin and a flat one. */
    const float m3[3] = {-8, 0, -40}, x3[3] = {24, 2, -30};
    memcpy(o.hull_mins[3], m3, sizeof m3);
    memcpy(o.hull_maxs[3], x3, sizeof x3);
    bsp_check_level("sampled", text, len, &o, 77, 1500);
    o.num_hulls = 2;
    const float m1[3] = {-40, -3, 0}, x1[3] = {-40, 30, 0};
    memcpy(o.hull_mins[1], m1, sizeof m1);
    memcpy(o.hull_maxs[1], x1, sizeof x1);
    bsp_check_level("flat box", text, len, &o, 78, 1500);
    free(text);
}

static void test_data_levels_match_brute_force(void **state)
{
    (void)state;
    const char *files[] = {"data/room.map",   "data/stairs.map", "data/ramps.map",
                           "data/thinwall.map", "data/rotated.map", "data/water.map",
                           "data/clip.map",   "data/door.map",   "data/valve.map",
                           "data/nearcoplanar.map", "data/neartilt.map", "data/nearslope.map"};
    for (size_t i = 0; i < sizeof files / sizeof *files; i++) {
        size_t len;
        char *text = bsp_read(files[i], &len);
        for (int splitter = BSP_SPLITTER_SAH; splitter <= BSP_SPLITTER_BALANCE; splitter++) {
            bsp_compile_options o = bsp_default_compile_options();
            o.splitter = splitter;
            bsp_check_level(files[i], text, len, &o, 1000 + i, 3000);
        }
        free(text);
    }
}

static void test_data_levels_known_points(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_read("data/room.map", &len);
    bsp_model *m = bsp_compile_ok(text, len, NULL);
    assert_int_equal(bsp_model_at(m, 0, 0, 0, 0, -100), S);
    assert_int_equal(bsp_model_at(m, 0, 0, 0, 0, 64), E);
    assert_int_equal(bsp_model_at(m, 0, 0, 256, 256, 100), S);   /* a pillar */
    assert_int_equal(bsp_model_at(m, 0, 1, 0, 0, 23), S);        /* player feet below the floor */
    assert_int_equal(bsp_model_at(m, 0, 1, 0, 0, 25), E);
    assert_int_equal(bsp_model_at(m, 0, 1, 256 - 32 - 17, 256, 100), E);
    assert_int_equal(bsp_model_at(m, 0, 1, 256 - 32 - 15, 256, 100), S);
    bsp_model_free(m);
    free(text);

    text = bsp_read("data/thinwall.map", &len);
    m = bsp_compile_ok(text, len, NULL);
    assert_int_equal(bsp_model_at(m, 0, 0, 0.5f, 0, 100), S);
    assert_int_equal(bsp_model_at(m, 0, 0, -0.5f, 0, 100), E);
    assert_int_equal(bsp_model_at(m, 0, 0, 1.5f, 0, 100), E);
    assert_int_equal(bsp_model_at(m, 0, 1, -15.5f, 0, 100), S);
    assert_int_equal(bsp_model_at(m, 0, 1, -16.5f, 0, 100), E);
    bsp_model_free(m);
    free(text);

    text = bsp_read("data/clip.map", &len);
    m = bsp_compile_ok(text, len, NULL);
    assert_int_equal(bsp_model_at(m, 0, 0, 0, 0, 64), E);
    assert_int_equal(bsp_model_at(m, 0, 1, 0, 0, 64), S);
    assert_int_equal(bsp_model_at(m, 0, 2, 0, 0, 64), S);
    bsp_model_free(m);
    free(text);

    text = bsp_read("data/water.map", &len);
    m = bsp_compile_ok(text, len, NULL);
    assert_int_equal(bsp_model_at(m, 0, 0, 0, 0, -64), BSP_CONTENTS_WATER);
    assert_int_equal(bsp_model_at(m, 0, 0, -320, 0, -64), BSP_CONTENTS_SLIME);
    assert_int_equal(bsp_model_at(m, 0, 0, 320, 0, -64), BSP_CONTENTS_LAVA);
    assert_int_equal(bsp_model_at(m, 0, 1, 0, 0, -64), E);
    assert_int_equal(bsp_model_at(m, 0, 0, 0, 0, 264), BSP_CONTENTS_SKY); /* the ceiling */
    assert_int_equal(bsp_model_at(m, 0, 1, 0, 0, 264), S);
    assert_int_equal(bsp_model_at(m, 0, 0, 0, 0, 300), E);
    bsp_model_free(m);
    free(text);

    text = bsp_read("data/door.map", &len);
    m = bsp_compile_ok(text, len, NULL);
    assert_int_equal(bsp_model_get_info(m).num_submodels, 2);
    assert_int_equal(bsp_model_at(m, 0, 0, 0, 0, 64), E); /* the world's doorway is open */
    assert_int_equal(bsp_model_at(m, 1, 0, 0, 0, 64), S); /* the door fills it */
    assert_int_equal(bsp_model_at(m, 1, 0, 0, 100, 64), E);
    assert_int_equal(bsp_model_at(m, 0, 0, 288, -224, 64), E); /* func_illusionary */
    float mins[3], maxs[3];
    assert_int_equal(bsp_model_submodel_bounds(m, 1, mins, maxs), BSP_OK);
    assert_true(mins[0] == -4 && maxs[0] == 4 && mins[1] == -64 && maxs[1] == 64 && mins[2] == 0 &&
                maxs[2] == 128);
    bsp_model_free(m);
    free(text);
}

static void test_e1m1_matches_brute_force(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_read("data/e1m1.map", &len);
    bsp_compile_options o = bsp_default_compile_options();
    bsp_check_stats st = bsp_check_level("e1m1", text, len, &o, 11, 1500);
    assert_true(st.points > 20000);
    bsp_compiled c;
    bsp_trees_of(text, len, &o, &c);
    assert_int_equal(c.num_submodels, 58);
    assert_int_equal(c.num_brushes, 1257);
    assert_int_equal(c.dropped_brushes, 0);
    /* No node is left with two equal leaves (the build collapses them;
     * E1M1 makes none since hidden faces are kept whole when a brush only
     * meets their edges), and the world hulls are of a sane size. */
    for (int i = 0; i < c.num_submodels * c.num_hulls; i++)
        for (size_t k = 0; k < c.trees[i].num_nodes; k++) {
            const int32_t *child = c.trees[i].nodes[k].child;
            assert_false(child[0] < 0 && child[0] == child[1]);
        }
    for (int h = 0; h < 3; h++) {
        assert_true(c.trees[h].num_nodes > 1000 && c.trees[h].num_nodes < 8000);
        assert_true(c.trees[h].depth < 40);
    }
    bsp_compiled_free(&c);
    free(text);
}

/* tests/data/contents.map: ericw-tools' contents rules. A brush whose
 * first side is a wall and whose last is *water2 is solid (id's rule:
 * water) and counted and named as mixed; a hint-only brush has no
 * collision; hint sides do not decide; the func_door's origin brush gives
 * submodel 1 its origin and the door is compiled relative to it; the
 * origin and the count survive save and load. Brute force agrees. */
static void test_contents_rules_and_tool_textures(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_read("data/contents.map", &len);
    bsp_model *m = bsp_compile_ok(text, len, NULL);
    assert_int_equal(bsp_model_at(m, 0, 0, -200, 0, 64), S);
    assert_int_equal(bsp_model_at(m, 0, 1, -200, 0, 64), S);
    assert_int_equal(bsp_model_at(m, 0, 0, 0, 0, 64), E);
    assert_int_equal(bsp_model_at(m, 0, 1, 0, 0, 64), E);
    assert_int_equal(bsp_model_at(m, 0, 0, 200, 0, 64), BSP_CONTENTS_SLIME);
    assert_int_equal(bsp_model_at(m, 0, 1, 200, 0, 64), E);
    assert_int_equal(bsp_model_get_info(m).mixed_contents_brushes, 1);
    float o[3];
    assert_int_equal(bsp_model_submodel_origin(m, 0, o), BSP_OK);
    assert_true(o[0] == 0 && o[1] == 0 && o[2] == 0);
    assert_int_equal(bsp_model_submodel_origin(m, 1, o), BSP_OK);
    assert_true(o[0] == 320 && o[1] == 0 && o[2] == 64);
    float mins[3], maxs[3];
    assert_int_equal(bsp_model_submodel_bounds(m, 1, mins, maxs), BSP_OK);
    assert_true(mins[0] == -16 && maxs[0] == 16 && mins[1] == -96 && maxs[1] == 96 && mins[2] == -64 &&
                maxs[2] == 64);
    assert_int_equal(bsp_model_at(m, 1, 0, 0, 0, 0), S);     /* the door's centre, relative */
    assert_int_equal(bsp_model_at(m, 1, 0, 320, 0, 64), E);  /* not where the map put it */
    /* brute force moves the door by the same origin */
    bsp_brute *brute = bsp_brute_create(text, len);
    assert_non_null(brute);
    const double zero[3] = {0, 0, 0};
    int checked = 0;
    for (int x = -40; x <= 40; x += 5)
        for (int z = -80; z <= 80; z += 5) {
            const double p[3] = {x + 0.5, 3.25, z + 0.5};
            double margin;
            int want = bsp_brute_contents(brute, 1, zero, zero, p, &margin);
            if (margin < 0.01)
                continue;
            assert_int_equal(bsp_model_at(m, 1, 0, (float)p[0], (float)p[1], (float)p[2]), want);
            checked += want == S;
        }
    assert_true(checked > 50);
    bsp_brute_free(brute);
    /* the .bsph image keeps origin and count */
    void *img = NULL;
    bsp_error err;
    size_t size = bsp_model_to_memory(m, &img, &err);
    assert_true(size > 0);
    bsp_model *l = bsp_model_from_memory(img, size, &err);
    bsp_free(img);
    assert_non_null(l);
    assert_int_equal(bsp_model_get_info(l).mixed_contents_brushes, 1);
    assert_int_equal(bsp_model_submodel_origin(l, 1, o), BSP_OK);
    assert_true(o[0] == 320 && o[1] == 0 && o[2] == 64);
    bsp_model_free(l);
    bsp_model_free(m);

    /* id's rule: the last side decides. */
    bsp_compile_options o_id = bsp_default_compile_options();
    o_id.contents_rule = BSP_CONTENTS_RULE_ID;
    m = bsp_compile_ok(text, len, &o_id);
    assert_int_equal(bsp_model_at(m, 0, 0, -200, 0, 64), BSP_CONTENTS_WATER);
    assert_int_equal(bsp_model_at(m, 0, 1, -200, 0, 64), E);
    assert_int_equal(bsp_model_at(m, 0, 0, 0, 0, 64), E);
    assert_int_equal(bsp_model_get_info(m).mixed_contents_brushes, 1);
    bsp_model_free(m);
    o_id.contents_rule = 2;
    bsp_expect_error(text, len, &o_id, BSP_ERR_RANGE, 0, "contents_rule 2");

    /* verbose: the warning names the brush's line and the side's. */
    bsp_test_log log = {0};
    bsp_set_log(bsp_test_log_append, &log);
    bsp_compile_options verbose = bsp_default_compile_options();
    verbose.verbose = 1;
    m = bsp_compile_ok(text, len, &verbose);
    bsp_set_log(NULL, NULL);
    bsp_model_free(m);
    assert_int_equal(log.count, 1);
    assert_int_equal(log.last_level, BSP_LOG_WARNING);
    assert_string_equal(log.text, "line 17: brush sides disagree on contents: solid decides, the side on line 23 "
                                  "is water (ericw: first non-hint side rule)\n");
    /* and under id's rule the warning says so */
    bsp_test_log log_id = {0};
    bsp_set_log(bsp_test_log_append, &log_id);
    o_id.contents_rule = BSP_CONTENTS_RULE_ID;
    o_id.verbose = 1;
    m = bsp_compile_ok(text, len, &o_id);
    bsp_set_log(NULL, NULL);
    bsp_model_free(m);
    assert_int_equal(log_id.count, 1);
    assert_non_null(strstr(log_id.text, " (id: last side rule)\n"));
    free(text);
}

/* The verbose warning of a brush whose sides disagree names the class that
 * decides and the class of the side that disagrees, for every class a
 * side can have: each brush's first side is of one class, the other five
 * of the next. */
static void test_mixed_contents_names_every_class(void **state)
{
    (void)state;
    static const char *const tex[7] = {"wall", "*water1", "*slime0", "*lava1", "sky4", "clip", "origin"};
    static const char *const name[7] = {"solid", "water", "slime", "lava", "sky", "clip", "origin"};
    char text[8192], want[4096];
    size_t len = (size_t)snprintf(text, sizeof text, "{\n\"classname\" \"worldspawn\"\n");
    size_t wl = 0;
    int line = 3;
    for (int i = 0; i < 7; i++) {
        const char *b = tex[(i + 1) % 7];
        double x = 128.0 * i;
        len += (size_t)snprintf(text + len, sizeof text - len,
                                "{\n"
                                "( %g 0 0 ) ( %g 1 0 ) ( %g 0 1 ) %s 0 0 0 1 1\n"
                                "( %g 0 0 ) ( %g 0 1 ) ( %g 1 0 ) %s 0 0 0 1 1\n"
                                "( 0 0 0 ) ( 0 0 1 ) ( 1 0 0 ) %s 0 0 0 1 1\n"
                                "( 0 64 0 ) ( 1 64 0 ) ( 0 64 1 ) %s 0 0 0 1 1\n"
                                "( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) %s 0 0 0 1 1\n"
                                "( 0 0 64 ) ( 0 1 64 ) ( 1 0 64 ) %s 0 0 0 1 1\n"
                                "}\n",
                                x, x, x, tex[i], x + 64, x + 64, x + 64, b, b, b, b, b);
        wl += (size_t)snprintf(want + wl, sizeof want - wl,
                               "line %d: brush sides disagree on contents: %s decides, the side on line %d is %s "
                               "(ericw: first non-hint side rule)\n",
                               line, name[i], line + 2, name[(i + 1) % 7]);
        line += 8;
    }
    len += (size_t)snprintf(text + len, sizeof text - len, "}\n");
    assert_true(len < sizeof text);
    bsp_test_log log = {0};
    bsp_set_log(bsp_test_log_append, &log);
    bsp_compile_options verbose = bsp_default_compile_options();
    verbose.verbose = 1;
    bsp_model *m = bsp_compile_ok(text, len, &verbose);
    bsp_set_log(NULL, NULL);
    assert_int_equal(bsp_model_get_info(m).mixed_contents_brushes, 7);
    bsp_model_free(m);
    assert_string_equal(log.text, want);
}

/* tests/data/terrain_phantom.map: six prisms of a Quake 3 terrain
 * conversion. A sliver of one prism, cut off within the thick plane of a
 * splitter its neighbours only touched, kept a face marked hidden by those
 * neighbours; the leaf then gave the sliver's solid to a column the height
 * of the level (compile.c, bsp_reopen_uncovered). The player box at the
 * point below overlaps no brush. */
static void test_terrain_phantom(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_read("data/terrain_phantom.map", &len);
    bsp_model *m = bsp_compile_ok(text, len, NULL);
    for (int h = 0; h < 3; h++)
        assert_int_equal(bsp_model_at(m, 0, h, 592.708f, 1049.144f, 453.925f), E);
    bsp_model_free(m);
    bsp_compile_options o = bsp_default_compile_options();
    bsp_check_stats st = bsp_check_level("terrain_phantom", text, len, &o, 8, 20000);
    assert_true(st.points > 50000);
    assert_true(st.nonempty > st.points / 10);
    free(text);
}

/* ---- near-coplanar faces ------------------------------------------------------------------ */

/* tests/data/nearcoplanar.map, neartilt.map and nearslope.map:
 * A = [0,128]x[0,64]x[0,256] and B = [0,128+d]x[0,64]x[96,384] have +x
 * faces d = 0.0005 apart (neartilt: A's face turned 1.1e-5 about z, d =
 * 0.0004; nearslope: A's face, and C's -x face on the same plane, turned
 * 1.1e-5 about y through x = 128.0004 at z = 176, so that A's and B's faces
 * are within the thick plane only where they overlap); C fills x [128,384]
 * below z = 96, D = [128+d,384] above z = 256. The pocket between C and D
 * is open air, wide and tall enough for every default hull:
 * x >= 128 + d - mins.x, 96 - mins.z <= z <= 256 - maxs.z. */
static void test_near_coplanar_levels_known_points(void **state)
{
    (void)state;
    typedef struct { float p[3]; int want; } bsp_probe;
    static const bsp_probe point[] = {
        {{256, 32, 176}, E},    {{128.25f, 32, 176}, E}, {{127.75f, 32, 176}, S}, {{64, 32, 128}, S},
        {{256, 32, 95.75f}, S}, {{256, 32, 96.25f}, E},  {{256, 32, 255.75f}, E}, {{256, 32, 256.25f}, S},
        {{128.25f, 32, 96.25f}, E}, {{128.25f, 32, 255.75f}, E}, {{-0.25f, 32, 176}, E}, {{256, 32, 384.25f}, E},
    };
    static const bsp_probe player[] = {
        {{256, 32, 176}, E},     {{144.25f, 32, 176}, E},  {{143.75f, 32, 176}, S},  {{64, 32, 128}, S},
        {{256, 32, 119.75f}, S}, {{256, 32, 120.25f}, E},  {{256, 32, 223.75f}, E},  {{256, 32, 224.25f}, S},
        {{144.25f, 32, 120.25f}, E}, {{144.25f, 32, 223.75f}, E}, {{-16.25f, 32, 176}, E},
    };
    static const bsp_probe big[] = {
        {{256, 32, 156}, E},     {{160.25f, 32, 156}, E},  {{159.75f, 32, 156}, S},  {{64, 32, 128}, S},
        {{256, 32, 119.75f}, S}, {{256, 32, 120.25f}, E},  {{256, 32, 191.75f}, E},  {{256, 32, 192.25f}, S},
        {{160.25f, 32, 120.25f}, E}, {{160.25f, 32, 191.75f}, E}, {{-32.25f, 32, 176}, E},
    };
    const bsp_probe *probes[3] = {point, player, big};
    const size_t counts[3] = {sizeof point / sizeof *point, sizeof player / sizeof *player, sizeof big / sizeof *big};
    const char *files[3] = {"data/nearcoplanar.map", "data/neartilt.map", "data/nearslope.map"};
    for (int f = 0; f < 3; f++) {
        size_t len;
        char *text = bsp_read(files[f], &len);
        bsp_model *m = bsp_compile_ok(text, len, NULL);
        assert_int_equal(bsp_model_get_info(m).dropped_brushes, 0);
        for (int h = 0; h < 3; h++)
            for (size_t i = 0; i < counts[h]; i++) {
                const float *p = probes[h][i].p;
                int got = bsp_model_at(m, 0, h, p[0], p[1], p[2]);
                if (got != probes[h][i].want)
                    fail_msg("%s hull %d (%g %g %g): %d, want %d", files[f], h, (double)p[0], (double)p[1],
                             (double)p[2], got, probes[h][i].want);
            }
        bsp_model_free(m);
        bsp_compile_options o = bsp_default_compile_options();
        bsp_check_level(files[f], text, len, &o, 40 + (uint64_t)f, 3000);
        free(text);
    }
}

/* One brush of a near-coplanar cluster, in the cluster's local frame
 * (u, v, w): a box, optionally with its -u (face 0) or +u (face 1) side
 * turned about local axis `pivot` (1 = v, 2 = w) through the face centre,
 * `slope` units along the outward normal per unit along the other axis. */
typedef struct bsp_np_box {
    double lo[3], hi[3];
    int face, pivot;
    double slope;
    const char *texture;
} bsp_np_box;

/* Four boxes as in data/nearcoplanar.map, local u along world axis
 * axis[0] times sign: A and B side by side along v with +u faces near
 * u = L, C and D beyond u = L below and above the overlap of A and B,
 * leaving a pocket between them. */
typedef struct bsp_np_cluster {
    int axis[3];
    double sign;
    double origin[3];
    double L, M, W, vA, vB0, vB1;
    bsp_np_box box[4];
} bsp_np_cluster;

static void bsp_np_world(const bsp_np_cluster *c, const double local[3], double out[3])
{
    out[c->axis[0]] = c->origin[c->axis[0]] + c->sign * local[0];
    out[c->axis[1]] = c->origin[c->axis[1]] + local[1];
    out[c->axis[2]] = c->origin[c->axis[2]] + local[2];
}

/* 0 with probability 1/4, else +-[lo, hi] log-uniformly. */
static double bsp_np_small(bsp_test_rng *r, double lo, double hi)
{
    if (bsp_test_rng_int(r, 0, 3) == 0)
        return 0;
    double v = exp(bsp_test_rng_uniform(r, log(lo), log(hi)));
    return bsp_test_rng_int(r, 0, 1) ? v : -v;
}

static void bsp_np_make_cluster(bsp_test_rng *r, int index, bsp_np_cluster *c)
{
    memset(c, 0, sizeof *c);
    int a = bsp_test_rng_int(r, 0, 2), b = (a + 1 + bsp_test_rng_int(r, 0, 1)) % 3;
    c->axis[0] = a;
    c->axis[1] = b;
    c->axis[2] = 3 - a - b;
    c->sign = bsp_test_rng_int(r, 0, 1) ? 1.0 : -1.0;
    c->origin[0] = (index % 4 - 2) * 1024.0 + 384;
    c->origin[1] = (index / 4 - 2) * 1024.0 + 384;
    c->origin[2] = 0;
    c->L = 16.0 * bsp_test_rng_int(r, 2, 12);
    c->M = 16.0 * bsp_test_rng_int(r, 4, 16);
    c->W = 16.0 * bsp_test_rng_int(r, 4, 16);
    c->vA = 16.0 * bsp_test_rng_int(r, 8, 16);
    c->vB0 = c->vA - 16.0 * bsp_test_rng_int(r, 2, (int)(c->vA / 16) - 2);
    c->vB1 = c->vA + 16.0 * bsp_test_rng_int(r, 4, 12);
    /* Offsets of the four faces near u = L: A's usually on it. */
    double off[4];
    off[0] = bsp_test_rng_int(r, 0, 1) ? 0 : bsp_np_small(r, 1e-5, 5e-3);
    for (int i = 1; i < 4; i++)
        off[i] = off[0] + bsp_np_small(r, 1e-5, 5e-3);
    const double lo[4][3] = {{0, 0, 0}, {0, c->vB0, 0}, {c->L + off[2], 0, 0}, {c->L + off[3], c->vA, 0}};
    const double hi[4][3] = {{c->L + off[0], c->vA, c->W}, {c->L + off[1], c->vB1, c->W},
                             {c->L + c->M, c->vB0, c->W}, {c->L + c->M, c->vB1, c->W}};
    for (int i = 0; i < 4; i++) {
        bsp_np_box *bx = &c->box[i];
        memcpy(bx->lo, lo[i], sizeof bx->lo);
        memcpy(bx->hi, hi[i], sizeof bx->hi);
        bx->face = -1;
        bx->texture = "wall";
        if (bsp_test_rng_int(r, 0, 1)) {
            bx->face = i < 2 ? 1 : 0; /* the face near u = L */
            bx->pivot = bsp_test_rng_int(r, 1, 2);
            double s = exp(bsp_test_rng_uniform(r, log(1e-6), log(1e-4)));
            bx->slope = bsp_test_rng_int(r, 0, 1) ? s : -s;
        }
    }
    if (bsp_test_rng_int(r, 0, 5) == 0)
        c->box[1].texture = "*04water1";
    if (bsp_test_rng_int(r, 0, 5) == 0)
        c->box[2].texture = "*lava1";
}

static size_t bsp_np_put_box(char *buf, size_t n, size_t cap, const bsp_np_cluster *c, const bsp_np_box *bx)
{
    n += (size_t)snprintf(buf + n, cap - n, "{\n");
    for (int k = 0; k < 3; k++)
        for (int s = 0; s < 2; s++) {
            /* Three points 64 apart on the face, around its centre. */
            int i = (k + 1) % 3, j = (k + 2) % 3;
            double q[3], p0[3], p2[3], out[3] = {0, 0, 0};
            out[k] = s ? 1 : -1;
            for (int t = 0; t < 3; t++)
                q[t] = 0.5 * (bx->lo[t] + bx->hi[t]);
            q[k] = s ? bx->hi[k] : bx->lo[k];
            memcpy(p0, q, sizeof q);
            memcpy(p2, q, sizeof q);
            if (k == 0 && s == bx->face) {
                int m = 3 - bx->pivot;
                p0[bx->pivot] += 64;
                p2[m] += 64;
                p2[0] += 64 * bx->slope * out[0];
            } else {
                p0[i] += 64;
                p2[j] += 64;
            }
            double w[3][3], wout[3], e1[3], e2[3], nrm[3];
            bsp_np_world(c, p0, w[0]);
            bsp_np_world(c, q, w[1]);
            bsp_np_world(c, p2, w[2]);
            double zero[3] = {0, 0, 0}, o0[3];
            bsp_np_world(c, zero, o0);
            bsp_np_world(c, out, wout);
            for (int t = 0; t < 3; t++) {
                wout[t] -= o0[t];
                e1[t] = w[0][t] - w[1][t];
                e2[t] = w[2][t] - w[1][t];
            }
            nrm[0] = e1[1] * e2[2] - e1[2] * e2[1];
            nrm[1] = e1[2] * e2[0] - e1[0] * e2[2];
            nrm[2] = e1[0] * e2[1] - e1[1] * e2[0];
            int flip = nrm[0] * wout[0] + nrm[1] * wout[1] + nrm[2] * wout[2] < 0;
            const double *pa = w[flip ? 2 : 0], *pc = w[flip ? 0 : 2];
            int len = snprintf(buf + n, cap - n,
                               "( %.17g %.17g %.17g ) ( %.17g %.17g %.17g ) ( %.17g %.17g %.17g ) %s 0 0 0 1 1\n",
                               pa[0], pa[1], pa[2], w[1][0], w[1][1], w[1][2], pc[0], pc[1], pc[2], bx->texture);
            assert_true(len > 0 && (size_t)len < cap - n);
            n += (size_t)len;
        }
    n += (size_t)snprintf(buf + n, cap - n, "}\n");
    assert_true(n < cap);
    return n;
}

static void bsp_np_describe(const bsp_np_cluster *c)
{
    fprintf(stderr, "cluster: u = %s%c, v = %c, origin (%g %g %g), L %g M %g W %g vA %g vB0 %g vB1 %g\n",
            c->sign > 0 ? "+" : "-", "xyz"[c->axis[0]], "xyz"[c->axis[1]], c->origin[0], c->origin[1],
            c->origin[2], c->L, c->M, c->W, c->vA, c->vB0, c->vB1);
    for (int i = 0; i < 4; i++) {
        const bsp_np_box *b = &c->box[i];
        fprintf(stderr, "  %c: u [%.17g, %.17g] v [%g, %g] w [%g, %g] %s, tilted face %d pivot %d slope %.3g\n",
                "ABCD"[i], b->lo[0], b->hi[0], b->lo[1], b->hi[1], b->lo[2], b->hi[2], b->texture, b->face,
                b->pivot, b->slope);
    }
}

/* Seeded levels of near-coplanar clusters: face offsets in [1e-5, 5e-3],
 * tilts in [1e-6, 1e-4], contents against brute force in every hull,
 * half the points within 2 units of the expanded faces near u = L. */
static void test_near_coplanar_pairs_match_brute_force(void **state)
{
    (void)state;
    enum { CLUSTERS = 16, LEVELS = 6, POINTS = 160 };
    long checked = 0, nonempty = 0, pocket = 0;
    for (int level = 0; level < LEVELS; level++) {
        uint64_t seed = 9000 + (uint64_t)level;
        bsp_test_rng r;
        bsp_test_rng_seed(&r, seed);
        bsp_np_cluster cl[CLUSTERS];
        static char text[CLUSTERS * 4 * 800 + 256];
        size_t n = (size_t)snprintf(text, sizeof text, "{\n\"classname\" \"worldspawn\"\n");
        for (int i = 0; i < CLUSTERS; i++) {
            bsp_np_make_cluster(&r, i, &cl[i]);
            for (int b = 0; b < 4; b++)
                n = bsp_np_put_box(text, n, sizeof text, &cl[i], &cl[i].box[b]);
        }
        n += (size_t)snprintf(text + n, sizeof text - n, "}\n");
        assert_true(n < sizeof text);

        bsp_brute *brute = bsp_brute_create(text, n);
        assert_non_null(brute);
        assert_int_equal(brute->num_dropped, 0);
        bsp_compile_options o = bsp_default_compile_options();
        bsp_compiled c;
        bsp_trees_of(text, n, &o, &c);
        assert_int_equal(c.dropped_brushes, 0);
        bsp_error err;
        bsp_model *m = bsp_compiled_model(&c, &err);
        assert_non_null(m);
        for (int h = 0; h < c.num_hulls; h++) {
            const bsp_tree *t = &c.trees[h];
            bsp_check_tree_shape(t, c.pool.num_planes);
            const bsp_hull *hull = bsp_model_hull(m, 0, h);
            double mins[3], maxs[3];
            for (int k = 0; k < 3; k++) {
                mins[k] = o.hull_mins[h][k];
                maxs[k] = o.hull_maxs[h][k];
            }
            for (int i = 0; i < CLUSTERS; i++) {
                const bsp_np_cluster *cc = &cl[i];
                /* Where the faces near u = L lie in this hull. */
                int a = cc->axis[0];
                double wall = cc->L + (cc->sign > 0 ? -mins[a] : maxs[a]);
                for (int j = 0; j < POINTS; j++) {
                    double local[3], p[3];
                    if (j & 1)
                        local[0] = bsp_test_rng_uniform(&r, wall - 2, wall + 2);
                    else
                        local[0] = bsp_test_rng_uniform(&r, -72, cc->L + cc->M + 72);
                    local[1] = bsp_test_rng_uniform(&r, -72, cc->vB1 + 72);
                    local[2] = bsp_test_rng_uniform(&r, -72, cc->W + 72);
                    bsp_np_world(cc, local, p);
                    double margin;
                    int want = bsp_brute_contents(brute, 0, mins, maxs, p, &margin);
                    if (margin < 0.01)
                        continue;
                    int got = bsp_tree_contents(t, c.pool.planes, p);
                    const float pf[3] = {(float)p[0], (float)p[1], (float)p[2]};
                    int got_model = bsp_point_contents(m, hull, pf);
                    if (got != want || got_model != want) {
                        bsp_np_describe(cc);
                        fail_msg("near-coplanar seed %llu cluster %d hull %d: point (%.17g %.17g %.17g) "
                                 "(local u %.9g v %.9g w %.9g): tree %d, model %d, brute force %d (margin %g)",
                                 (unsigned long long)seed, i, h, p[0], p[1], p[2], local[0], local[1], local[2],
                                 got, got_model, want, margin);
                    }
                    checked++;
                    nonempty += want != E;
                    pocket += want == E && local[0] > wall && local[1] > cc->vB0 && local[1] < cc->vA &&
                              local[0] < cc->L + cc->M && local[2] > 0 && local[2] < cc->W;
                }
            }
        }
        bsp_model_free(m);
        bsp_compiled_free(&c);
        bsp_brute_free(brute);
    }
    assert_true(checked > LEVELS * CLUSTERS * POINTS * 3 * 9 / 10);
    assert_true(nonempty > checked / 4);
    assert_true(pocket > checked / 50);
}

/* The hidden-sides pass pairs brushes through a grid, not every pair with
 * every other: a 40 x 40 x 2 lattice of boxes (neighbours touch once
 * expanded) plus 1,000 copies of one box makes 4,200 brushes, and every
 * hull compares the bounds of fewer than 64 pairs per brush (all pairs:
 * 4,200 * 4,199). The trees agree with brute force. */
static void test_hidden_sides_pass_is_not_quadratic(void **state)
{
    (void)state;
    enum { SIDE = 40, LAYERS = 2, COPIES = 1000 };
    int count = SIDE * SIDE * LAYERS + COPIES;
    int (*lo)[3] = malloc((size_t)count * sizeof *lo), (*hi)[3] = malloc((size_t)count * sizeof *hi);
    assert_true(lo && hi);
    int n = 0;
    for (int z = 0; z < LAYERS; z++)
        for (int y = 0; y < SIDE; y++)
            for (int x = 0; x < SIDE; x++, n++) {
                const int at[3] = {x * 48, y * 48, z * 64};
                for (int k = 0; k < 3; k++) {
                    lo[n][k] = at[k];
                    hi[n][k] = at[k] + 32;
                }
            }
    for (; n < count; n++)
        for (int k = 0; k < 3; k++) {
            lo[n][k] = 1000 + 16 * k;
            hi[n][k] = 1040 + 16 * k;
        }
    size_t cap = (size_t)count * 300 + 64;
    char *text = malloc(cap);
    assert_non_null(text);
    size_t len = bsp_boxes_map(text, cap, count, (const int(*)[3])lo, (const int(*)[3])hi, NULL);
    bsp_compiled c;
    bsp_trees_of(text, len, NULL, &c);
    assert_int_equal(c.num_brushes, count);
    for (int h = 0; h < c.num_hulls; h++) {
        if (c.trees[h].num_pair_tests >= 64 * (size_t)count)
            fail_msg("hull %d: %zu pair tests for %d brushes", h, c.trees[h].num_pair_tests, count);
        assert_true(c.trees[h].num_pair_tests >= (size_t)count);
    }
    bsp_compiled_free(&c);
    bsp_compile_options o = bsp_default_compile_options();
    bsp_check_stats st = bsp_check_level("lattice", text, len, &o, 11, 1500);
    assert_true(st.nonempty > 300);
    free(text);
    free(lo);
    free(hi);
}

/* Scoring the non-axial candidates of a node tests each fragment once per
 * candidate; a 1,500-brush generated level would need ~7e6 tests at its
 * root, and no node spends more than BSP_SCORE_BUDGET (4e5) now. The
 * sampled trees agree with brute force. E1M1 stays below the budget, so
 * its trees are those of scoring every candidate. */
static void test_splitter_scoring_is_bounded(void **state)
{
    (void)state;
    bsp_levelgen_options g = bsp_levelgen_defaults();
    g.num_brushes = 1500;
    g.extent = 256.0 * sqrt(1500 / 16.0);
    size_t len;
    char *text = bsp_levelgen(4242, &g, &len);
    assert_non_null(text);
    bsp_compiled c;
    bsp_trees_of(text, len, NULL, &c);
    for (int i = 0; i < c.num_submodels * c.num_hulls; i++)
        if (c.trees[i].max_score_tests > 400000)
            fail_msg("tree %d: %zu fragment tests in one node", i, c.trees[i].max_score_tests);
    assert_true(c.trees[0].max_score_tests > 300000);
    bsp_compiled_free(&c);
    size_t elen;
    char *e1m1 = bsp_read("data/e1m1.map", &elen);
    bsp_trees_of(e1m1, elen, NULL, &c);
    size_t most = 0;
    for (int i = 0; i < c.num_submodels * c.num_hulls; i++)
        most = c.trees[i].max_score_tests > most ? c.trees[i].max_score_tests : most;
    assert_int_equal(most, 383432);
    bsp_compiled_free(&c);
    free(e1m1);
    bsp_compile_options o = bsp_default_compile_options();
    bsp_check_stats st = bsp_check_level("budget", text, len, &o, 12, 3000);
    assert_true(st.nonempty > 300);
    free(text);
}

/* ---- determinism and memory --------------------------------------------------------------- */

static size_t bsp_model_bytes(const char *text, size_t len, const bsp_compile_options *o, void **out)
{
    bsp_model *m = bsp_compile_ok(text, len, o);
    bsp_error err;
    size_t n = bsp_model_to_memory(m, out, &err);
    assert_true(n > 0);
    bsp_model_free(m);
    return n;
}

static void test_deterministic(void **state)
{
    (void)state;
    bsp_levelgen_options lo = bsp_levelgen_defaults();
    size_t len;
    char *text = bsp_levelgen(5, &lo, &len);
    for (int samples = 0; samples <= 6; samples += 6) {
        bsp_compile_options o = bsp_default_compile_options();
        o.splitter_samples = samples;
        o.seed = 1234;
        void *a, *b;
        size_t na = bsp_model_bytes(text, len, &o, &a);
        size_t nb = bsp_model_bytes(text, len, &o, &b);
        assert_int_equal(na, nb);
        assert_memory_equal(a, b, na);
        bsp_free(b);
        if (samples) {
            /* Another seed samples other splitters: another tree. */
            o.seed = 4321;
            nb = bsp_model_bytes(text, len, &o, &b);
            assert_true(na != nb || memcmp(a, b, na) != 0);
            bsp_free(b);
        } else {
            /* Without sampling the seed plays no part. */
            o.seed = 4321;
            nb = bsp_model_bytes(text, len, &o, &b);
            assert_int_equal(na, nb);
            assert_memory_equal(a, b, na);
            bsp_free(b);
        }
        bsp_free(a);
    }
    free(text);
}

/* Compiles with the n-th allocation failing for n = 0, 1, ... (the step
 * grows by 1 every `stride` failures; 0 = every n) until one succeeds;
 * each failure must be BSP_ERR_NOMEM with nothing left allocated. Returns
 * the number of failures. */
/* A worldspawn box and a func_wall that is one vertical prism of `sides`
 * sides (radius 1024, 64 high) plus top and bottom: the prism's inside is a
 * leaf below all its sides + 2 planes. malloc'ed text. */
static char *bsp_prism_map(int sides, size_t *len)
{
    size_t cap = 512 + 128 * (size_t)sides, n = 0;
    char *buf = malloc(cap);
    assert_non_null(buf);
    static const int lo[3] = {-16, -16, -16}, hi[3] = {16, 16, 16};
    n += (size_t)snprintf(buf, cap, "{\n\"classname\" \"worldspawn\"\n");
    n = bsp_put_box(buf, n, cap, lo, hi, "t");
    n += (size_t)snprintf(buf + n, cap - n, "}\n{\n\"classname\" \"func_wall\"\n{\n");
    const double turn = 6.28318530717958647692; /* 2 pi */
    for (int i = 0; i < sides; i++) {
        double a = turn * i / sides, b = turn * (i + 1) / sides;
        double ax = 1024 * cos(a), ay = 1024 * sin(a), bx = 1024 * cos(b), by = 1024 * sin(b);
        n += (size_t)snprintf(buf + n, cap - n, "( %.3f %.3f 0 ) ( %.3f %.3f 0 ) ( %.3f %.3f 64 ) t 0 0 0 1 1\n", bx,
                              by, ax, ay, ax, ay);
    }
    n += (size_t)snprintf(buf + n, cap - n,
                          "( 0 0 64 ) ( 0 1 64 ) ( 1 0 64 ) t 0 0 0 1 1\n"
                          "( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) t 0 0 0 1 1\n}\n}\n");
    assert_true(n < cap);
    *len = n;
    return buf;
}

/* The compile fails with BSP_ERR_DEPTH and exactly this message, leaving
 * nothing allocated. */
static void bsp_expect_depth_error(const char *text, size_t len, const bsp_compile_options *o, const char *message)
{
    bsp_error err;
    memset(&err, 0, sizeof err);
    assert_null(bsp_compile_map(text, len, o, &err));
    assert_int_equal(err.status, BSP_ERR_DEPTH);
    assert_int_equal(err.line, 0);
    assert_string_equal(err.message, message);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    assert_int_equal(bsp_test_counter_live_blocks(), 0);
}

/* A tree deeper than BSP_MAX_DEPTH fails the compile with BSP_ERR_DEPTH
 * naming the submodel and hull, leaking nothing, also when an allocation
 * fails on the way. */
static void test_too_deep_tree_fails_cleanly(void **state)
{
    (void)state;
    bsp_compile_options point = bsp_default_compile_options();
    point.num_hulls = 1;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    size_t len;
    /* 254 sides + 2: exactly BSP_MAX_DEPTH deep in the point hull */
    char *text = bsp_prism_map(254, &len);
    bsp_model *m = bsp_compile_ok(text, len, &point);
    assert_int_equal(bsp_model_hull(m, 1, 0)->depth, BSP_MAX_DEPTH);
    assert_int_equal(bsp_model_hull(m, 0, 0)->depth, 6);
    bsp_model_free(m);
    /* the player hull's bevels make it 258 deep */
    bsp_expect_depth_error(text, len, NULL,
                           "submodel 1 hull 1: compiled tree is 258 nodes deep, more than BSP_MAX_DEPTH (256)");
    free(text);

    /* 255 sides + 2: more than BSP_MAX_BRUSH_SIDES, which is what a brush
     * alone can compile to (it used to compile and fail on the depth, and
     * 10,000 sides took 10.8 s): refused by the parser, naming the line. */
    assert_int_equal(BSP_MAX_BRUSH_SIDES, BSP_MAX_DEPTH);
    text = bsp_prism_map(255, &len);
    bsp_expect_error(text, len, &point, BSP_ERR_PARSE, 15 + BSP_MAX_BRUSH_SIDES,
                     "line 271: brush opened at line 14 has more than 256 sides");
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    free(text);

    /* 254 + 2 in the player hull: 258 deep */
    text = bsp_prism_map(254, &len);

    /* every allocation failing in turn (a stride keeps it quick): NOMEM
     * until the depth is reached, never a leak */
    long failures = 0;
    bsp_error err;
    for (long k = 0;; k += 1 + k / 32) {
        bsp_test_counter_reset();
        bsp_test_counter_fail_after(k);
        m = bsp_compile_map(text, len, NULL, &err);
        bsp_test_counter_fail_after(-1);
        assert_null(m);
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
        assert_int_equal(bsp_test_counter_live_blocks(), 0);
        if (err.status == BSP_ERR_DEPTH)
            break;
        assert_int_equal(err.status, BSP_ERR_NOMEM);
        failures++;
    }
    assert_true(failures > 20);
    bsp_set_allocator(NULL);
    free(text);
}

static long bsp_nomem_sweep(const char *text, size_t len, long stride)
{
    long failures = 0;
    for (long k = 0;; k += 1 + (stride ? k / stride : 0)) {
        bsp_test_counter_reset();
        bsp_test_counter_fail_after(k);
        bsp_error err;
        bsp_model *m = bsp_compile_map(text, len, NULL, &err);
        bsp_test_counter_fail_after(-1);
        if (m) {
            bsp_model_free(m);
            assert_int_equal(bsp_test_counter_live_bytes(), 0);
            return failures;
        }
        assert_int_equal(err.status, BSP_ERR_NOMEM);
        assert_int_equal(bsp_test_counter_live_bytes(), 0);
        assert_int_equal(bsp_test_counter_live_blocks(), 0);
        failures++;
    }
}

static void test_memory_freed_and_nomem_paths(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_read("data/rotated.map", &len);
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_model *m = bsp_compile_ok(text, len, NULL);
    size_t model_bytes = bsp_model_get_info(m).bytes;
    assert_true(bsp_test_counter_live_bytes() >= model_bytes);
    bsp_model_free(m);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    assert_int_equal(bsp_test_counter_live_blocks(), 0);

    /* Every allocation failing in turn (a stride keeps it quick): NOMEM,
     * nothing leaked. */
    assert_true(bsp_nomem_sweep(text, len, 64) > 100);
    char box[1024];
    assert_true(bsp_nomem_sweep(box, bsp_box_map(box, sizeof box), 0) > 10);
    bsp_set_allocator(NULL);
    free(text);
}

/* The model keeps the .map's entities (pairs in file order, the submodel
 * each owns) and the visible faces bsp_faces_build makes, through a save
 * and load; store_entities / store_faces 0 leave them out and the hulls
 * as they were. */
static void test_model_holds_entities_and_faces(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_read("data/door.map", &len);
    bsp_model *m = bsp_compile_ok(text, len, NULL);
    bsp_map map;
    bsp_error err;
    assert_int_equal(bsp_map_parse(text, len, &map, &err), BSP_OK);
    assert_int_equal(bsp_model_num_entities(m), map.num_entities);
    assert_int_equal(bsp_model_num_entities(m), 6);
    for (int e = 0; e < map.num_entities; e++) {
        const bsp_map_entity *me = &map.entities[e];
        assert_int_equal(bsp_entity_num_pairs(m, e), me->num_pairs);
        assert_int_equal(bsp_entity_submodel(m, e), me->submodel);
        for (int i = 0; i < me->num_pairs; i++) {
            const char *k, *v;
            assert_int_equal(bsp_entity_pair(m, e, i, &k, &v), BSP_OK);
            assert_string_equal(k, map.pairs[me->first_pair + i].key);
            assert_string_equal(v, map.pairs[me->first_pair + i].value);
        }
    }
    bsp_map_free(&map);
    assert_string_equal(bsp_entity_value(m, 0, "classname"), "worldspawn");
    assert_string_equal(bsp_entity_value(m, 0, "message"), "bsphull door");
    assert_null(bsp_entity_value(m, 0, "nokey"));
    assert_null(bsp_entity_value(m, 6, "classname"));
    int door = bsp_entity_find(m, 0, "classname", "func_door");
    assert_int_equal(door, 2);
    assert_string_equal(bsp_entity_value(m, door, "targetname"), "door1");
    assert_int_equal(bsp_entity_find(m, 0, "targetname", "door1"), door); /* past entities without the key */
    assert_int_equal(bsp_entity_submodel(m, door), 1);
    assert_int_equal(bsp_model_submodel_entity(m, 1), door);
    assert_int_equal(bsp_model_submodel_entity(m, 0), 0);
    assert_int_equal(bsp_model_submodel_entity(m, 2), -1);
    assert_int_equal(bsp_entity_submodel(m, bsp_entity_find(m, 0, "classname", "func_illusionary")), -1);
    int light = bsp_entity_find(m, 0, "classname", "light");
    assert_int_equal(light, 4);
    assert_int_equal(bsp_entity_find(m, light + 1, "classname", "light"), 5);
    assert_int_equal(bsp_entity_find(m, 6, "classname", "light"), -1);
    const char *k = "x", *v = "y";
    assert_int_equal(bsp_entity_pair(m, 0, 3, &k, &v), BSP_ERR_RANGE);
    assert_null(k);
    assert_null(v);
    assert_int_equal(bsp_model_num_entities(NULL), 0);
    assert_int_equal(bsp_entity_pair(m, 0, -1, &k, &v), BSP_ERR_RANGE);
    assert_int_equal(bsp_entity_pair(m, 0, 0, NULL, NULL), BSP_OK);
    assert_int_equal(bsp_entity_find(m, 0, "classname", "func_wall"), -1); /* key there, value not */
    assert_int_equal(bsp_entity_find(m, 0, NULL, "light"), -1);
    assert_int_equal(bsp_model_submodel_entity(m, -1), -1);
    assert_int_equal(bsp_model_submodel_entity(NULL, 0), -1);

    /* the faces are bsp_faces_build's, exactly */
    bsp_face_set *built = bsp_faces_build(m, text, len, &err);
    assert_non_null(built);
    const bsp_face_set *held = bsp_model_faces(m);
    assert_int_equal(held->num_faces, built->num_faces);
    assert_int_equal(held->num_vertices, built->num_vertices);
    assert_true(held->num_faces > 0);
    assert_memory_equal(held->faces, built->faces, built->num_faces * sizeof *built->faces);
    assert_memory_equal(held->vertices, built->vertices, built->num_vertices * 3 * sizeof(float));
    assert_int_equal(held->outside_removed, built->outside_removed);
    assert_int_equal(held->dropped, built->dropped);
    assert_int_equal(bsp_model_get_info(m).num_faces, built->num_faces);
    bsp_faces_free(built);
    /* each leaf's faces found by their (submodel, leaf), every face once */
    size_t found = 0;
    for (size_t i = 0; i < held->num_faces; i++) {
        if (i > 0 && held->faces[i].submodel == held->faces[i - 1].submodel &&
            held->faces[i].leaf == held->faces[i - 1].leaf)
            continue;
        size_t count;
        const bsp_face *f = bsp_faces_in_leaf(held, held->faces[i].submodel, held->faces[i].leaf, &count);
        assert_ptr_equal(f, &held->faces[i]);
        found += count;
    }
    assert_int_equal(found, held->num_faces);
    size_t none = 7;
    assert_null(bsp_faces_in_leaf(held, 57, 0, &none));
    assert_int_equal(none, 0);
    assert_null(bsp_faces_in_leaf(held, 0, 0, NULL));
    assert_null(bsp_faces_in_leaf(NULL, 0, 0, &none));

    /* through the file format */
    void *img = NULL;
    size_t size = bsp_model_to_memory(m, &img, &err);
    assert_true(size > 0);
    bsp_model *loaded = bsp_model_from_memory(img, size, &err);
    assert_non_null(loaded);
    assert_int_equal(bsp_model_num_entities(loaded), 6);
    assert_string_equal(bsp_entity_value(loaded, door, "speed"), "100");
    assert_int_equal(bsp_model_faces(loaded)->num_faces, held->num_faces);
    assert_memory_equal(bsp_model_faces(loaded)->faces, held->faces, held->num_faces * sizeof *held->faces);
    assert_int_equal(bsp_model_faces(loaded)->outside_removed, held->outside_removed);
    bsp_model_free(loaded);

    /* left out on request; the collision part is the same */
    bsp_compile_options bare = bsp_default_compile_options();
    bare.store_entities = 0;
    bare.store_faces = 0;
    bsp_model *b = bsp_compile_ok(text, len, &bare);
    assert_int_equal(bsp_model_num_entities(b), 0);
    assert_int_equal(bsp_model_faces(b)->num_faces, 0);
    assert_int_equal(bsp_model_submodel_entity(b, 1), -1);
    void *bimg = NULL;
    size_t bsize = bsp_model_to_memory(b, &bimg, &err);
    assert_true(bsize > 0 && bsize < size);
    assert_int_equal(bsp_model_get_info(b).num_nodes, bsp_model_get_info(m).num_nodes);
    assert_memory_equal(bsp_model_nodes(b), bsp_model_nodes(m),
                        (size_t)bsp_model_get_info(m).num_nodes * sizeof(bsp_node));
    bsp_free(bimg);
    bsp_model_free(b);
    /* either part alone */
    bsp_compile_options only = bsp_default_compile_options();
    only.store_faces = 0;
    b = bsp_compile_ok(text, len, &only);
    assert_int_equal(bsp_model_num_entities(b), 6);
    assert_string_equal(bsp_entity_value(b, door, "speed"), "100");
    assert_int_equal(bsp_model_faces(b)->num_faces, 0);
    bsp_model_free(b);
    only = bsp_default_compile_options();
    only.store_entities = 0;
    b = bsp_compile_ok(text, len, &only);
    assert_int_equal(bsp_model_num_entities(b), 0);
    assert_int_equal(bsp_model_faces(b)->num_faces, held->num_faces);
    assert_memory_equal(bsp_model_faces(b)->faces, held->faces, held->num_faces * sizeof *held->faces);
    bsp_model_free(b);
    bsp_free(img);
    bsp_model_free(m);
    free(text);
}

/* axial_bevels_only (for comparison): a five-sided brush of E1M1 (brush
 * 498 of tests/data/e1m1.map, by the sloped edge the demo video shows)
 * has edges oblique to the axes; without their bevels the player hull
 * holds every origin the exact one does and more. The option is 0 or 1. */
static void test_axial_bevels_only_over_expands(void **state)
{
    (void)state;
    static const char text[] =
        "{\n\"classname\" \"worldspawn\"\n{\n"
        "( 560 2736 120 ) ( 816 2736 120 ) ( 816 2736 96 ) TECH01_7 0 0 0 1 1\n"
        "( 560 2760 120 ) ( 816 2760 120 ) ( 816 2736 120 ) TECH01_7 0 0 0 1 1\n"
        "( 608 2736 120 ) ( 608 2736 96 ) ( 608 2760 96 ) TECH01_7 0 0 0 1 1\n"
        "( 576 2736 96 ) ( 560 2760 120 ) ( 560 2736 96 ) TECH01_7 0 0 0 1 1\n"
        "( 792 2760 96 ) ( 768 2736 96 ) ( 792 2760 112 ) TECH01_7 0 0 0 1 1\n"
        "}\n}\n";
    bsp_compile_options o = bsp_default_compile_options();
    bsp_error err;
    bsp_model *exact = bsp_compile_map(text, sizeof text - 1, &o, &err);
    assert_non_null(exact);
    o.axial_bevels_only = 1;
    bsp_model *axial = bsp_compile_map(text, sizeof text - 1, &o, &err);
    assert_non_null(axial);
    const float mins[3] = {-16, -16, -24}, maxs[3] = {16, 16, 32};
    const bsp_hull *he = bsp_model_hull_for_box(exact, 0, mins, maxs), *ha = bsp_model_hull_for_box(axial, 0, mins, maxs);
    int more = 0, fewer = 0, solid = 0;
    for (float x = 560; x <= 840; x += 2)
        for (float y = 2700; y <= 2800; y += 2)
            for (float z = 60; z <= 160; z += 2) {
                const float p[3] = {x + 0.5f, y + 0.5f, z + 0.5f};
                int ce = bsp_point_contents(exact, he, p), ca = bsp_point_contents(axial, ha, p);
                solid += ce == BSP_CONTENTS_SOLID;
                more += ca == BSP_CONTENTS_SOLID && ce != BSP_CONTENTS_SOLID;
                fewer += ca != BSP_CONTENTS_SOLID && ce == BSP_CONTENTS_SOLID;
            }
    printf("axial bevels only: %d more solid origins, %d fewer, of %d solid\n", more, fewer, solid);
    assert_true(solid > 0);
    assert_true(more > 0);
    assert_int_equal(fewer, 0);
    bsp_model_free(exact);
    bsp_model_free(axial);
    o.axial_bevels_only = 2;
    assert_null(bsp_compile_map(text, sizeof text - 1, &o, &err));
    assert_int_equal(err.status, BSP_ERR_RANGE);
    assert_string_equal(err.message, "axial_bevels_only 2 is not 0 or 1");
}

/* bsp_model_with_extras copies the entry grids of the model it extends
 * instead of building them again: each world hull's grid of a compiled
 * level (entities and faces added) equals one built afresh from its tree,
 * cell for cell and program for program. */
static void test_extras_keep_entry_grids(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_read("data/e1m1.map", &len);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    free(text);
    assert_non_null(m);
    assert_true(m->faces.num_faces > 0);
    size_t cells = bsp_entry_grid_cells_for(m->num_nodes), max_progs = bsp_entry_grid_progs_for(m->num_nodes);
    size_t max_wide = max_progs ? bsp_entry_grid_wide_for(m->num_nodes) : 0;
    int32_t *entry = malloc(cells * sizeof *entry);
    bsp_entry_prog *progs = malloc((max_progs + 1) * sizeof *progs);
    bsp_entry_wide *wide = malloc((max_wide + 1) * sizeof *wide);
    uint64_t *tables = malloc((max_progs + 1) * sizeof *tables);
    int32_t *nodes = malloc((max_progs + max_wide + 1) * sizeof *nodes);
    uint8_t *boxes = malloc(cells);
    assert_true(entry && progs && wide && tables && nodes && boxes);
    uint32_t with_progs = 0, with_wide = 0, with_boxes = 0;
    for (uint32_t k = 0; k < m->num_hulls; k++) {
        bsp_entry_grid g;
        memset(&g, 0, sizeof g);
        g.entry = entry;
        g.progs = max_progs ? progs : NULL;
        g.tables = max_progs ? tables : NULL;
        g.prog_nodes = max_progs ? nodes : NULL;
        g.max_progs = (uint32_t)max_progs;
        g.wide = max_wide ? wide : NULL;
        g.max_wide = (uint32_t)max_wide;
        g.sweep_boxes = boxes;
        bsp_entry_grid_build(m, (int)k, &g, cells);
        const bsp_entry_grid *kept = &m->grids[k];
        assert_true(kept->entry != entry);
        assert_memory_equal(kept->dim, g.dim, sizeof g.dim);
        assert_true(g.dim[0] > 0);
        assert_memory_equal(kept->origin, g.origin, sizeof g.origin);
        assert_memory_equal(kept->scale, g.scale, sizeof g.scale);
        assert_memory_equal(kept->limit, g.limit, sizeof g.limit);
        assert_int_equal(kept->sweep_leaves, g.sweep_leaves);
        assert_int_equal(kept->num_progs, g.num_progs);
        assert_int_equal(kept->max_progs, g.max_progs);
        assert_memory_equal(kept->entry, g.entry, (size_t)g.dim[0] * g.dim[1] * g.dim[2] * sizeof *g.entry);
        assert_non_null(g.sweep_boxes);
        assert_non_null(kept->sweep_boxes);
        assert_true(kept->sweep_boxes != boxes);
        assert_memory_equal(kept->sweep_boxes, g.sweep_boxes, (size_t)g.dim[0] * g.dim[1] * g.dim[2]);
        for (size_t c = 0; c < (size_t)g.dim[0] * g.dim[1] * g.dim[2]; c++)
            with_boxes += g.sweep_boxes[c] > 1; /* a box of more than its own cell */
        if (g.num_progs) {
            assert_memory_equal(kept->progs, g.progs, g.num_progs * sizeof *g.progs);
            assert_memory_equal(kept->tables, g.tables, g.num_progs * sizeof *g.tables);
            assert_memory_equal(kept->prog_nodes, g.prog_nodes, g.num_progs * sizeof *g.prog_nodes);
        }
        assert_int_equal(kept->num_wide, g.num_wide);
        assert_int_equal(kept->max_wide, g.max_wide);
        if (g.num_wide) {
            assert_true(kept->wide != wide);
            assert_memory_equal(kept->wide, g.wide, g.num_wide * sizeof *g.wide);
            assert_memory_equal(kept->prog_nodes + g.max_progs, g.prog_nodes + g.max_progs,
                                g.num_wide * sizeof *g.prog_nodes);
        }
        with_progs += g.num_progs > 0;
        with_wide += g.num_wide > 0;
    }
    assert_true(with_progs > 0);
    assert_true(with_wide > 0);
    assert_true(with_boxes > 0);
    free(boxes);
    free(entry);
    free(progs);
    free(wide);
    free(tables);
    free(nodes);
    bsp_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_options),
        cmocka_unit_test(test_extras_keep_entry_grids),
        cmocka_unit_test(test_bad_options_and_text),
        cmocka_unit_test(test_dropped_brushes_are_counted_with_lines),
        cmocka_unit_test(test_expansion_past_the_limit_is_clipped),
        cmocka_unit_test(test_duplicate_plane_tolerance),
        cmocka_unit_test(test_box_tree),
        cmocka_unit_test(test_hidden_faces_need_no_nodes),
        cmocka_unit_test(test_contents_by_hull),
        cmocka_unit_test(test_random_levels_match_brute_force),
        cmocka_unit_test(test_sampled_splitters_and_odd_hulls),
        cmocka_unit_test(test_data_levels_match_brute_force),
        cmocka_unit_test(test_data_levels_known_points),
        cmocka_unit_test(test_e1m1_matches_brute_force),
        cmocka_unit_test(test_terrain_phantom),
        cmocka_unit_test(test_contents_rules_and_tool_textures),
        cmocka_unit_test(test_mixed_contents_names_every_class),
        cmocka_unit_test(test_model_holds_entities_and_faces),
        cmocka_unit_test(test_near_coplanar_levels_known_points),
        cmocka_unit_test(test_near_coplanar_pairs_match_brute_force),
        cmocka_unit_test(test_hidden_sides_pass_is_not_quadratic),
        cmocka_unit_test(test_splitter_scoring_is_bounded),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_memory_freed_and_nomem_paths),
        cmocka_unit_test(test_too_deep_tree_fails_cleanly),
        cmocka_unit_test(test_axial_bevels_only_over_expands),
    };
    return cmocka_run_group_tests_name("compile", tests, NULL, NULL);
}
