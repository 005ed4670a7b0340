/* Moving spheres for the world benchmarks, and the uniform grid they are
 * measured against.
 *
 * The scene: objects of radius 4..24 (every fourth 4..48) with a velocity
 * of up to 8 units a step per axis, bouncing off the faces of a box; on a
 * compiled level they start where the point hull is empty. The grid: cells
 * of twice the largest radius over a cube holding the box, objects binned
 * by center with a counting sort each frame, each cell paired with itself
 * and the 13 neighbours after it: the plain broadphase a game would write
 * in twenty lines. bench_world.c and rival.cpp share both. */
#ifndef BSP_SPHEREGRID_H
#define BSP_SPHEREGRID_H

#include "bsphull.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct bsp_scene_obj {
    float c[3];
    float r;
    float v[3];
} bsp_scene_obj;

/* n objects in [lo, hi]; with m non-NULL, centers are drawn again (up to
 * 1,000 times) until the point hull of m is empty there. */
void bsp_scene_make(bsp_scene_obj *o, size_t n, const float lo[3], const float hi[3], const bsp_model *m,
                    uint64_t seed);
/* One step: every center moves by its velocity, which flips on an axis
 * where the center left [lo, hi]. */
void bsp_scene_step(bsp_scene_obj *o, size_t n, const float lo[3], const float hi[3]);

typedef struct bsp_sphere_grid {
    int dim;
    float lo, cell;
    uint32_t *start;   /* [cells + 1] */
    uint32_t *items;   /* object indices sorted by cell */
    uint32_t *cell_of; /* [n] */
} bsp_sphere_grid;

/* A grid over [lo, hi] for up to n objects of radius at most rmax; 0, or
 * -1 when out of memory (nothing to free then). */
int bsp_sphere_grid_init(bsp_sphere_grid *g, const float lo[3], const float hi[3], float rmax, size_t n);
void bsp_sphere_grid_free(bsp_sphere_grid *g);
/* Bins the objects and counts the overlapping pairs (touching counts, as
 * bsp_world_pairs), each once. */
size_t bsp_sphere_grid_pairs(bsp_sphere_grid *g, const bsp_scene_obj *o, size_t n);

#ifdef __cplusplus
}
#endif

#endif
