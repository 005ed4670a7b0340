/* The entry grid (src/runtime/entry_grid.c): point queries that start at a
 * cell's entry answer bit for bit what they answer from the root.
 * The reference is the library itself on a copy of the model without
 * grids, so any difference is the grid's. Seeded; a failure prints the
 * level, hull and seed. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bsphull_compile.h"
#include "levelgen.h"
#include "model.h"
#include "testutil.h"

static bsp_model *grid_level(const char *path, uint64_t seed, int brushes)
{
    bsp_model *m = path ? bsp_test_compile_file(path) : bsp_test_compile_levelgen(seed, brushes);
    assert_non_null(m);
    return m;
}

/* A point near a cell boundary of g: on it, or a few float steps off. */
static float grid_boundary_coord(const bsp_entry_grid *g, int a, bsp_test_rng *rng)
{
    int i = bsp_test_rng_int(rng, 0, g->dim[a]);
    float x = (float)((double)g->origin[a] + i / (double)g->scale[a]);
    int steps = bsp_test_rng_int(rng, -3, 3);
    for (; steps < 0; steps++)
        x = nextafterf(x, -INFINITY);
    for (; steps > 0; steps--)
        x = nextafterf(x, INFINITY);
    return x;
}

/* A point exactly on (or one float step off) the plane of a random node
 * of hull h, the hardest place for the grid's side test. */
static void grid_on_plane(const bsp_model *m, const bsp_hull *h, const bsp_entry_grid *g, bsp_test_rng *rng,
                          float p[3])
{
    for (int a = 0; a < 3; a++)
        p[a] = (float)bsp_test_rng_uniform(rng, g->origin[a], g->origin[a] + g->limit[a] / g->scale[a]);
    int32_t n = h->root + bsp_test_rng_int(rng, 0, 63);
    if ((uint32_t)n >= m->num_nodes)
        n = h->root;
    const bsp_qnode *q = &m->qnodes[n];
    bsp_test_onto_plane(q->normal, q->dist, rng, p);
}

/* A point in a cell with a program, exactly on (or a few float steps
 * off) one of the program's planes: where its table's sides must be the
 * walk's. Falls back to a uniform point when the grid has no programs. */
static int grid_on_prog_plane(const bsp_entry_grid *g, bsp_test_rng *rng, int wide, float p[3])
{
    if ((wide ? g->num_wide : g->num_progs) == 0)
        return 0;
    int32_t cells = g->dim[0] * g->dim[1] * g->dim[2];
    for (int tries = 0; tries < 1000; tries++) {
        int32_t c = bsp_test_rng_int(rng, 0, cells - 1), e = g->entry[c];
        if (e > BSP_ENTRY_PROG_BASE)
            continue;
        uint32_t i = bsp_entry_grid_prog_index(e);
        if ((i >= g->max_progs) != wide)
            continue;
        const float *nx, *ny, *nz, *dist;
        int j;
        if (wide) {
            const bsp_entry_wide *w = &g->wide[i - g->max_progs];
            nx = w->nx, ny = w->ny, nz = w->nz, dist = w->dist;
            j = bsp_test_rng_int(rng, 0, BSP_ENTRY_WIDE_PLANES - 1);
        } else {
            const bsp_entry_prog *r = &g->progs[i];
            nx = r->nx, ny = r->ny, nz = r->nz, dist = r->dist;
            j = bsp_test_rng_int(rng, 0, BSP_ENTRY_PROG_PLANES - 1);
        }
        if (nx[j] == 0.0f && ny[j] == 0.0f && nz[j] == 0.0f)
            j = 0; /* slot 0 is always used */
        int32_t at[3] = {c % g->dim[0], c / g->dim[0] % g->dim[1], c / g->dim[0] / g->dim[1]};
        for (int a = 0; a < 3; a++)
            p[a] = (float)((double)g->origin[a] + (at[a] + bsp_test_rng_uniform(rng, 0.0, 1.0)) / g->scale[a]);
        const float n[3] = {nx[j], ny[j], nz[j]};
        bsp_test_onto_plane(n, dist[j], rng, p);
        return 1;
    }
    return 0;
}

static void grid_random_point(const bsp_model *m, const bsp_hull *h, const bsp_entry_grid *g, bsp_test_rng *rng,
                              int kind, float p[3])
{
    for (int a = 0; a < 3; a++) {
        /* a little beyond the grid too, where queries start at the root */
        double span = g->limit[a] / g->scale[a];
        p[a] = (float)bsp_test_rng_uniform(rng, g->origin[a] - 0.05 * span, g->origin[a] + 1.05 * span);
    }
    if (kind == 1)
        for (int a = 0; a < 3; a++)
            p[a] = grid_boundary_coord(g, a, rng);
    else if (kind == 2)
        p[bsp_test_rng_int(rng, 0, 2)] = grid_boundary_coord(g, bsp_test_rng_int(rng, 0, 2), rng);
    else if (kind == 3)
        grid_on_plane(m, h, g, rng, p);
    else if (kind == 4)
        grid_on_prog_plane(g, rng, 0, p);
    else if (kind == 5)
        grid_on_prog_plane(g, rng, 1, p);
}

/* Every world hull of m: points (uniform, on cell corners, on cell faces,
 * on node planes, on the planes of cell programs and of wide programs),
 * with and without the grid, one at a time and many. */
static void grid_check_level(const bsp_model *m, const char *name, uint64_t seed)
{
    bsp_model bare = *m;
    bare.grids = NULL;
    enum { POINTS = 4000 };
    static float pts[3 * POINTS];
    static int many[POINTS];
    int gridded = 0;
    for (uint32_t k = 0; k < m->num_hulls; k++) {
        const bsp_hull *h = bsp_model_hull(m, 0, (int)k);
        const bsp_entry_grid *g = &m->grids[k];
        if (g->dim[0] == 0)
            continue;
        gridded++;
        bsp_test_rng rng;
        bsp_test_rng_seed(&rng, seed * 31 + k);
        for (int i = 0; i < POINTS; i++) {
            float *p = pts + 3 * i;
            grid_random_point(m, h, g, &rng, i % 6, p);
            int got = bsp_point_contents(m, h, p), want = bsp_point_contents(&bare, h, p);
            if (got != want) {
                fprintf(stderr, "%s seed %llu hull %u: point %d (%.9g %.9g %.9g): %d with the grid, %d without\n",
                        name, (unsigned long long)seed, k, i, p[0], p[1], p[2], got, want);
                fail();
            }
        }
        bsp_point_contents_many(m, h, pts, POINTS, many);
        for (int i = 0; i < POINTS; i++)
            if (many[i] != bsp_point_contents(&bare, h, pts + 3 * i)) {
                fprintf(stderr, "%s seed %llu hull %u: many differs at point %d\n", name,
                        (unsigned long long)seed, k, i);
                fail();
            }
    }
    assert_true(gridded > 0);
}

static void test_grid_e1m1_same_answers(void **state)
{
    (void)state;
    bsp_model *m = grid_level("data/e1m1.map", 0, 0);
    grid_check_level(m, "e1m1", 1);
    bsp_model_free(m);
}

static void test_grid_generated_same_answers(void **state)
{
    (void)state;
    for (uint64_t seed = 1; seed <= 4; seed++) {
        bsp_model *m = grid_level(NULL, seed, 150);
        grid_check_level(m, "levelgen", seed);
        bsp_model_free(m);
    }
}

/* Terrain (sloped planes everywhere, few one-leaf cells): the programs
 * hold planes of every direction. */
static void test_grid_terrain_same_answers(void **state)
{
    (void)state;
    for (uint64_t seed = 3; seed <= 4; seed++) {
        bsp_model *m = bsp_test_compile_terrain(seed, 16);
        assert_non_null(m);
        assert_true(m->grids[0].num_progs > 0 && m->grids[0].num_wide > 0);
        grid_check_level(m, "terrain", seed);
        bsp_model_free(m);
    }
}

/* The grids of m rebuilt with room for only max_progs programs each (0:
 * none), in test-owned arrays: the model answers as before, the cells the
 * budget leaves out keeping their entry nodes. */
static void grid_check_budget(const bsp_model *m, uint32_t max_progs, uint32_t max_wide, uint32_t *used,
                              uint32_t *used_wide)
{
    size_t cells = bsp_entry_grid_cells_for(m->num_nodes);
    uint32_t slots = max_progs + max_wide;
    bsp_entry_grid *grids = calloc(m->num_hulls, sizeof *grids);
    int32_t *entry = malloc(m->num_hulls * cells * sizeof *entry);
    bsp_entry_prog *progs = malloc((m->num_hulls * max_progs + 1) * sizeof *progs);
    bsp_entry_wide *wide = malloc((m->num_hulls * max_wide + 1) * sizeof *wide);
    uint64_t *tables = malloc((m->num_hulls * max_progs + 1) * sizeof *tables);
    int32_t *nodes = malloc((m->num_hulls * slots + 1) * sizeof *nodes);
    assert_true(grids && entry && progs && wide && tables && nodes);
    *used = *used_wide = 0;
    for (uint32_t k = 0; k < m->num_hulls; k++) {
        grids[k].entry = entry + k * cells;
        grids[k].progs = max_progs ? progs + k * max_progs : NULL;
        grids[k].tables = max_progs ? tables + k * max_progs : NULL;
        grids[k].prog_nodes = slots ? nodes + k * slots : NULL;
        grids[k].max_progs = max_progs;
        grids[k].wide = max_wide ? wide + k * max_wide : NULL;
        grids[k].max_wide = max_wide;
        bsp_entry_grid_build(m, (int)k, &grids[k], cells);
        assert_true(grids[k].num_progs <= max_progs);
        assert_true(grids[k].num_wide <= grids[k].max_wide);
        /* wide programs only beside room for programs */
        assert_true(grids[k].max_wide == (max_progs ? max_wide : 0));
        *used += grids[k].num_progs;
        *used_wide += grids[k].num_wide;
        /* the cells outside the programs are those of the full grid */
        const bsp_entry_grid *full = &m->grids[k];
        assert_memory_equal(grids[k].dim, full->dim, sizeof full->dim);
        for (size_t c = 0; c < (size_t)full->dim[0] * full->dim[1] * full->dim[2]; c++) {
            int32_t e = grids[k].entry[c], f = full->entry[c];
            assert_int_equal(bsp_entry_grid_cell_node(&grids[k], e), bsp_entry_grid_cell_node(full, f));
        }
    }
    bsp_model small = *m;
    small.grids = grids;
    grid_check_level(&small, "budget", max_progs);
    free(grids);
    free(entry);
    free(progs);
    free(wide);
    free(tables);
    free(nodes);
}

static void test_grid_program_budget(void **state)
{
    (void)state;
    bsp_model *m = grid_level("data/e1m1.map", 0, 0);
    uint32_t used, used_wide;
    grid_check_budget(m, 0, 0, &used, &used_wide);
    assert_int_equal(used, 0);
    assert_int_equal(used_wide, 0);
    /* room for wide programs alone gives none: they need program 0 */
    grid_check_budget(m, 0, 50, &used, &used_wide);
    assert_int_equal(used + used_wide, 0);
    grid_check_budget(m, 100, 0, &used, &used_wide);
    assert_int_equal(used, 100 * m->num_hulls);
    assert_int_equal(used_wide, 0);
    grid_check_budget(m, 100, 20, &used, &used_wide);
    assert_int_equal(used, 100 * m->num_hulls);
    assert_int_equal(used_wide, 20 * m->num_hulls);
    grid_check_budget(m, 1, 1, &used, &used_wide);
    assert_int_equal(used, m->num_hulls);
    assert_int_equal(used_wide, m->num_hulls);
    bsp_model_free(m);
}

/* The grid does what it is for: on E1M1 a good share of the cells are one
 * leaf, and no cell of a hull starts above its root or outside its tree;
 * most of the rest have a program, each within its grid's table. */
static void test_grid_cells(void **state)
{
    (void)state;
    bsp_model *m = grid_level("data/e1m1.map", 0, 0);
    for (uint32_t k = 0; k < m->num_hulls; k++) {
        const bsp_hull *h = bsp_model_hull(m, 0, (int)k);
        const bsp_entry_grid *g = &m->grids[k];
        long cells = (long)g->dim[0] * g->dim[1] * g->dim[2], leaves = 0, programs = 0, wide = 0;
        assert_true(cells > 1000 && (size_t)cells <= bsp_entry_grid_cells_for(m->num_nodes));
        assert_true(g->num_progs > 0 && g->num_progs <= g->max_progs);
        assert_true(g->max_progs == bsp_entry_grid_progs_for(m->num_nodes));
        for (long c = 0; c < cells; c++) {
            int32_t n = g->entry[c];
            if (n <= BSP_ENTRY_PROG_BASE) {
                uint32_t i = bsp_entry_grid_prog_index(n);
                if (i < g->max_progs) {
                    programs++;
                    assert_true(i < g->num_progs);
                } else {
                    wide++;
                    assert_true(i - g->max_progs < g->num_wide);
                }
                int32_t node = bsp_entry_grid_cell_node(g, n);
                assert_true(node >= h->root && (uint32_t)node < m->num_nodes);
            } else if (n < 0) {
                leaves++;
                assert_true(n >= BSP_CONTENTS_SKY);
            } else {
                assert_true(n >= h->root && (uint32_t)n < m->num_nodes);
            }
        }
        assert_true(leaves * 3 > cells);
        /* E1M1: 2.5-3.9% of the cells need five to eight planes */
        assert_true(g->num_wide > 0 && g->num_wide <= g->max_wide);
        assert_true(g->max_wide == bsp_entry_grid_wide_for(m->num_nodes));
        assert_true(wide * 100 > cells);
        /* E1M1: 87-90% of the cells are one leaf or a program */
        assert_true((leaves + programs) * 10 > cells * 8);
        /* every program's table holds contents only, and slot 0 is a plane */
        for (uint32_t i = 0; i < g->num_progs; i++) {
            const bsp_entry_prog *r = &g->progs[i];
            assert_true(r->nx[0] != 0.0f || r->ny[0] != 0.0f || r->nz[0] != 0.0f);
            for (int mask = 0; mask < 1 << BSP_ENTRY_PROG_PLANES; mask++) {
                int c = -(int)((g->tables[i] >> (4 * mask)) & 15u);
                assert_true(c <= BSP_CONTENTS_EMPTY && c >= BSP_CONTENTS_SKY);
            }
        }
        /* a wide program's too, and it has more planes than a program */
        for (uint32_t i = 0; i < g->num_wide; i++) {
            const bsp_entry_wide *w = &g->wide[i];
            int used = 0;
            for (int j = 0; j < BSP_ENTRY_WIDE_PLANES; j++)
                used += w->nx[j] != 0.0f || w->ny[j] != 0.0f || w->nz[j] != 0.0f;
            assert_true(used > BSP_ENTRY_PROG_PLANES);
            assert_true(w->nx[0] != 0.0f || w->ny[0] != 0.0f || w->nz[0] != 0.0f);
            for (int mask = 0; mask < 1 << BSP_ENTRY_WIDE_PLANES; mask++) {
                int c = -(int)((w->table[mask >> 1] >> (4 * (mask & 1))) & 15u);
                assert_true(c <= BSP_CONTENTS_EMPTY && c >= BSP_CONTENTS_SKY);
            }
        }
    }
    /* a point inside the grid finds its cell; one outside none */
    const bsp_entry_grid *g = &m->grids[0];
    float inside[3] = {g->origin[0] + 0.5f / g->scale[0], g->origin[1] + 0.5f / g->scale[1],
                       g->origin[2] + 0.5f / g->scale[2]};
    assert_int_equal(bsp_entry_grid_cell(g, inside), 0);
    float outside[3] = {g->origin[0] - 1.0f, inside[1], inside[2]};
    assert_int_equal(bsp_entry_grid_cell(g, outside), -1);
    float nan3[3] = {NAN, inside[1], inside[2]};
    assert_int_equal(bsp_entry_grid_cell(g, nan3), -1);
    bsp_model_free(m);
}

/* A level flat as a floor (12 x 12 slabs 2 units thick across 8,000
 * units): cubic cells would give the thin axis less than one cell, so it
 * gets one and the others shrink until the grid fits its budget; the
 * answers stay those of the tree. */
static void test_grid_flat_level(void **state)
{
    (void)state;
    size_t cap = 200000, len = 0;
    char *text = malloc(cap);
    assert_non_null(text);
    len += (size_t)snprintf(text + len, cap - len, "{\n\"classname\" \"worldspawn\"\n");
    for (int i = 0; i < 12; i++)
        for (int j = 0; j < 12; j++) {
            int x0 = i * 700 - 4000, y0 = j * 700 - 4000, x1 = x0 + 64 + 8 * i, y1 = y0 + 64 + 8 * j;
            len += (size_t)snprintf(text + len, cap - len,
                                    "{\n( %d 0 0 ) ( %d 1 0 ) ( %d 0 1 ) t 0 0 0 1 1\n"
                                    "( %d 0 0 ) ( %d 0 1 ) ( %d 1 0 ) t 0 0 0 1 1\n"
                                    "( 0 %d 0 ) ( 0 %d 1 ) ( 1 %d 0 ) t 0 0 0 1 1\n"
                                    "( 0 %d 0 ) ( 1 %d 0 ) ( 0 %d 1 ) t 0 0 0 1 1\n"
                                    "( 0 0 0 ) ( 1 0 0 ) ( 0 1 0 ) t 0 0 0 1 1\n"
                                    "( 0 0 2 ) ( 0 1 2 ) ( 1 0 2 ) t 0 0 0 1 1\n}\n",
                                    x0, x0, x0, x1, x1, x1, y0, y0, y0, y1, y1, y1);
        }
    len += (size_t)snprintf(text + len, cap - len, "}\n");
    assert_true(len < cap);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    free(text);
    assert_non_null(m);
    const bsp_entry_grid *g = &m->grids[0];
    long cells = (long)g->dim[0] * g->dim[1] * g->dim[2];
    assert_true(g->dim[2] == 1 && g->dim[0] > 64 && g->dim[1] > 64);
    assert_true((size_t)cells <= bsp_entry_grid_cells_for(m->num_nodes));
    grid_check_level(m, "flat", 5);
    bsp_model_free(m);
}

/* A small level's hulls get no grid: it would cost more than it saves.
 * The room's balance-splitter tree (28, 37, 37 nodes) is below the grid's
 * 64-node threshold in every hull; the cost splitter's (64, 69, 69) is not. */
static void test_grid_none_for_small_models(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/room.map", &len);
    assert_non_null(text);
    bsp_error err;
    bsp_compile_options o = bsp_default_compile_options();
    o.splitter = BSP_SPLITTER_BALANCE;
    bsp_model *m = bsp_compile_map(text, len, &o, &err);
    free(text);
    assert_non_null(m);
    assert_true(m->num_nodes < 64 * m->num_hulls);
    for (uint32_t k = 0; k < m->num_hulls; k++)
        assert_int_equal(m->grids[k].dim[0], 0);
    const float p[3] = {0, 0, 64};
    assert_int_equal(bsp_point_contents(m, bsp_model_hull(m, 0, 0), p), BSP_CONTENTS_EMPTY);
    bsp_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grid_e1m1_same_answers),
        cmocka_unit_test(test_grid_generated_same_answers),
        cmocka_unit_test(test_grid_terrain_same_answers),
        cmocka_unit_test(test_grid_program_budget),
        cmocka_unit_test(test_grid_cells),
        cmocka_unit_test(test_grid_flat_level),
        cmocka_unit_test(test_grid_none_for_small_models),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
