/* The .map reader's output: entities, key/value pairs, brushes and their
 * sides as three points each. Owned by map.c. */
#ifndef BSP_MAP_H
#define BSP_MAP_H

#include "bsphull.h"

#define BSP_MAP_TEXTURE_MAX 64

typedef struct bsp_map_side {
    double points[3][3];                /* as written: ( x y z ) x3 */
    char texture[BSP_MAP_TEXTURE_MAX];  /* texture name, NUL-terminated */
    int valve220;                       /* side was written in Valve 220 form */
    int line;                           /* 1-based line of the side */
} bsp_map_side;

typedef struct bsp_map_brush {
    int first_side, num_sides;
    int entity; /* index into entities */
    int line;   /* line of the brush's opening '{' */
} bsp_map_brush;

typedef struct bsp_map_pair {
    const char *key, *value; /* point into the map's string pool */
} bsp_map_pair;

typedef struct bsp_map_entity {
    int first_pair, num_pairs;
    int first_brush, num_brushes;
    int line;     /* line of the entity's opening '{' */
    int submodel; /* 0 world (worldspawn, func_group, func_detail*),
                     1..n other brush entities in file order,
                     -1 no collision (func_illusionary,
                     func_detail_illusionary) or no brushes */
} bsp_map_entity;

typedef struct bsp_map {
    bsp_map_entity *entities;
    int num_entities;
    bsp_map_brush *brushes;
    int num_brushes;
    bsp_map_side *sides;
    int num_sides;
    bsp_map_pair *pairs;
    int num_pairs;
    int num_submodels; /* 1 + the highest entity submodel */
    char *strings;     /* pool behind pairs */
} bsp_map;

/* Parses .map text; on failure returns the status, fills err with the line
 * and what was expected, and leaves *out empty (nothing to free). */
int bsp_map_parse(const char *text, size_t len, bsp_map *out, bsp_error *err);
void bsp_map_free(bsp_map *map);
/* Value of key in entity e, or NULL. */
const char *bsp_map_value(const bsp_map *map, const bsp_map_entity *e, const char *key);

#endif
