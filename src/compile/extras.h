/* The parts of a model a game reads besides the hulls, made from the
 * parsed .map: the entity list and the visible faces. Owned by extras.c. */
#ifndef BSP_EXTRAS_H
#define BSP_EXTRAS_H

#include "bsphull_compile.h"
#include "map.h"

/* m with the map's entities (when opt->store_entities) and visible faces
 * (when opt->store_faces) added, as a new model; m is left as it is. With
 * neither, a copy of m. */
bsp_model *bsp_compile_extras(const bsp_model *m, const bsp_map *map, const bsp_compile_options *opt,
                              bsp_error *err);

#endif
