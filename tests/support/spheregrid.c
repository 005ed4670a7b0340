/* Moving spheres and the uniform grid (spheregrid.h). */
#include "spheregrid.h"

#include "testutil.h"

#include <stdlib.h>
#include <string.h>

void bsp_scene_make(bsp_scene_obj *o, size_t n, const float lo[3], const float hi[3], const bsp_model *m,
                    uint64_t seed)
{
    bsp_test_rng rng;
    bsp_test_rng_seed(&rng, seed);
    const bsp_hull *h0 = m ? bsp_model_hull(m, 0, 0) : NULL;
    for (size_t i = 0; i < n; i++) {
        int tries = 0;
        do {
            for (int k = 0; k < 3; k++)
                o[i].c[k] = (float)bsp_test_rng_uniform(&rng, lo[k], hi[k]);
        } while (h0 && tries++ < 1000 && bsp_point_contents(m, h0, o[i].c) != BSP_CONTENTS_EMPTY);
        for (int k = 0; k < 3; k++)
            o[i].v[k] = (float)bsp_test_rng_uniform(&rng, -8, 8);
        o[i].r = (float)(i % 4 == 0 ? bsp_test_rng_uniform(&rng, 4, 48) : bsp_test_rng_uniform(&rng, 4, 24));
    }
}

void bsp_scene_step(bsp_scene_obj *o, size_t n, const float lo[3], const float hi[3])
{
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) {
            o[i].c[k] += o[i].v[k];
            if (o[i].c[k] > hi[k] || o[i].c[k] < lo[k])
                o[i].v[k] = -o[i].v[k];
        }
}

int bsp_sphere_grid_init(bsp_sphere_grid *g, const float lo[3], const float hi[3], float rmax, size_t n)
{
    memset(g, 0, sizeof *g);
    g->cell = 2.0f * rmax;
    float span = 0;
    g->lo = lo[0];
    for (int k = 0; k < 3; k++) {
        g->lo = lo[k] < g->lo ? lo[k] : g->lo;
        span = hi[k] - lo[k] > span ? hi[k] - lo[k] : span;
    }
    g->dim = (int)(span / g->cell) + 2;
    size_t cells = (size_t)g->dim * (size_t)g->dim * (size_t)g->dim;
    g->start = malloc((cells + 1) * sizeof *g->start);
    g->items = malloc((n ? n : 1) * sizeof *g->items);
    g->cell_of = malloc((n ? n : 1) * sizeof *g->cell_of);
    if (!g->start || !g->items || !g->cell_of) {
        bsp_sphere_grid_free(g);
        return -1;
    }
    return 0;
}

void bsp_sphere_grid_free(bsp_sphere_grid *g)
{
    free(g->start);
    free(g->items);
    free(g->cell_of);
    memset(g, 0, sizeof *g);
}

static int bsp_sphere_grid_overlap(const bsp_scene_obj *a, const bsp_scene_obj *b)
{
    float dx = a->c[0] - b->c[0], dy = a->c[1] - b->c[1], dz = a->c[2] - b->c[2];
    float r = a->r + b->r;
    return dx * dx + dy * dy + dz * dz <= r * r;
}

size_t bsp_sphere_grid_pairs(bsp_sphere_grid *g, const bsp_scene_obj *o, size_t n)
{
    int dim = g->dim;
    size_t cells = (size_t)dim * (size_t)dim * (size_t)dim;
    memset(g->start, 0, (cells + 1) * sizeof *g->start);
    for (size_t i = 0; i < n; i++) {
        int ix[3];
        for (int k = 0; k < 3; k++) {
            int c = (int)((o[i].c[k] - g->lo) / g->cell);
            ix[k] = c < 0 ? 0 : c >= dim ? dim - 1 : c;
        }
        uint32_t cell = (uint32_t)((ix[2] * dim + ix[1]) * dim + ix[0]);
        g->cell_of[i] = cell;
        g->start[cell + 1]++;
    }
    for (size_t c = 0; c < cells; c++)
        g->start[c + 1] += g->start[c];
    for (size_t i = 0; i < n; i++)
        g->items[g->start[g->cell_of[i]]++] = (uint32_t)i;
    for (size_t c = cells; c > 0; c--)
        g->start[c] = g->start[c - 1];
    g->start[0] = 0;
    /* each cell against itself and the 13 neighbours after it */
    static const int half[13][3] = {{1, 0, 0},  {-1, 1, 0}, {0, 1, 0},  {1, 1, 0},  {-1, -1, 1},
                                    {0, -1, 1}, {1, -1, 1}, {-1, 0, 1}, {0, 0, 1},  {1, 0, 1},
                                    {-1, 1, 1}, {0, 1, 1},  {1, 1, 1}};
    size_t pairs = 0;
    for (int z = 0; z < dim; z++)
        for (int y = 0; y < dim; y++)
            for (int x = 0; x < dim; x++) {
                uint32_t c = (uint32_t)((z * dim + y) * dim + x);
                for (uint32_t a = g->start[c]; a < g->start[c + 1]; a++) {
                    const bsp_scene_obj *oa = &o[g->items[a]];
                    for (uint32_t b = a + 1; b < g->start[c + 1]; b++)
                        pairs += (size_t)bsp_sphere_grid_overlap(oa, &o[g->items[b]]);
                    for (int k = 0; k < 13; k++) {
                        int cx = x + half[k][0], cy = y + half[k][1], cz = z + half[k][2];
                        if (cx < 0 || cy < 0 || cz < 0 || cx >= dim || cy >= dim || cz >= dim)
                            continue;
                        uint32_t nc = (uint32_t)((cz * dim + cy) * dim + cx);
                        for (uint32_t b = g->start[nc]; b < g->start[nc + 1]; b++)
                            pairs += (size_t)bsp_sphere_grid_overlap(oa, &o[g->items[b]]);
                    }
                }
            }
    return pairs;
}
