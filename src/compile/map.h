/* The .map reader's output: entities, key/value pairs, brushes and their
 * sides as three points each. Owned by map.c.
 *
 * Accepted text: entities `{ "key" "value" ... { brush } ... }`, keys and
 * values in double quotes (no escapes, no line breaks inside), pairs and
 * brushes in any order within an entity. A brush is a list of sides, each
 * `( x y z ) ( x y z ) ( x y z ) TEXTURE` then either the standard
 * `xoff yoff rot xscale yscale` or Valve 220's
 * `[ ux uy uz uoff ] [ vx vy vz voff ] rot xscale yscale`, optionally
 * followed by Quake 2's three integers `contents flags value` (read and
 * ignored); both forms may be mixed in one file and one brush. Numbers are
 * decimal (sign, digits, point, exponent), read as doubles; NaN, infinities,
 * hexadecimal and values that overflow a double are refused. Texture names
 * are any run of non-blank characters (`*04water1`, `+0button`, `{fence`) or
 * a quoted string, up to BSP_MAP_TEXTURE_MAX - 1 bytes. `//` starts a
 * comment wherever a token may start. The text need not end in a newline
 * nor be NUL-terminated; bytes past len are never read.
 *
 * The first entity must be worldspawn (as qbsp requires) and no other entity
 * may be; an empty file is an error too. classname comparisons ignore ASCII
 * case. No geometry is checked here: a brush may have any number of sides
 * up to BSP_MAX_BRUSH_SIDES (bsphull_compile.h), and the brush stage decides what is
 * degenerate. */
#ifndef BSP_MAP_H
#define BSP_MAP_H

#include "bsphull_compile.h"

#define BSP_MAP_TEXTURE_MAX 64
#define BSP_MAP_MAX_ITEMS (1 << 28)   /* entities, brushes, sides or pairs per file */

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

/* Parses .map text; on failure returns the status (BSP_ERR_PARSE with
 * err->line the 1-based line and a message "line N: expected ..., found
 * ..."; BSP_ERR_NOMEM; BSP_ERR_ARGUMENT for NULL out, or NULL text with
 * len > 0), and leaves *out empty (nothing to free). err may be NULL.
 * Errors at the end of the text name the last line. */
int bsp_map_parse(const char *text, size_t len, bsp_map *out, bsp_error *err);
void bsp_map_free(bsp_map *map);

/* The reader's number syntax, for other text readers (the tool's query
 * lines): exactly s[0..n) must be [+-]? (digits [. digits*] | . digits)
 * ([eE] [+-]? digits)?, at most BSP_MAP_NUMBER_MAX characters, and finite
 * as a double. Independent of the C locale. Returns one of: */
#define BSP_MAP_NUMBER_OK 1
#define BSP_MAP_NUMBER_SYNTAX 0 /* not a decimal number (NaN, inf, hex, garbage) */
#define BSP_MAP_NUMBER_LONG (-1) /* longer than BSP_MAP_NUMBER_MAX */
#define BSP_MAP_NUMBER_RANGE (-2) /* overflows a double */
#define BSP_MAP_NUMBER_MAX 256
int bsp_map_decimal(const char *s, size_t n, double *out);
/* Value of key in entity e (the last one when the key repeats, as the Quake
 * engine keeps the last), or NULL. Keys compare exactly. */
const char *bsp_map_value(const bsp_map *map, const bsp_map_entity *e, const char *key);

#endif
