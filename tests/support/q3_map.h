/* A decoded Quake 3 level as .map text for brute force (brute.h): the
 * colliding brushes of the world and, optionally, its patches' facets as
 * prisms BSP_Q3_PATCH_HALF_THICKNESS to either side. Planes are written
 * as three points each, built here another way than the reader builds
 * them (brushes: u = n x a for the axis a least along n, v = n x u;
 * facets: the triangle's own corners moved along its normal), so the
 * brute force re-derives every plane itself. Plain C, no cmocka. */
#ifndef BSP_Q3_MAP_H
#define BSP_Q3_MAP_H

#include "q3_bsp.h"

#include <stddef.h>

typedef struct bsp_q3_map_counts {
    int brushes; /* colliding brushes written */
    int patches; /* colliding patch surfaces */
    long facets; /* facet prisms written */
} bsp_q3_map_counts;

/* .map text of model 0 (the worldspawn entity); facets at `tolerance`
 * (bsp_q3_options.patch_tolerance) when patches is non-zero. Textures by
 * bsp_q3_contents_class: "q3solid", "clip", "*water", "*slime", "*lava".
 * NULL when out of memory. */
char *bsp_q3_world_as_map(const bsp_q3_bsp *q, int patches, double tolerance, size_t *len,
                          bsp_q3_map_counts *counts);
/* The same for every model: after the world, one func_wall per further
 * model that has something colliding; sub_of[k] (room for num_models) =
 * the model of the k-th entity after the world, *num_subs how many. */
char *bsp_q3_models_as_map(const bsp_q3_bsp *q, int patches, double tolerance, size_t *len, int *sub_of,
                           int *num_subs, bsp_q3_map_counts *counts);

#endif
