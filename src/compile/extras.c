/* The entity list and the visible faces of a compiled map, added to its
 * model so that a game needs nothing but the .bsph (entities as the .map
 * wrote them, as Quake's .bsp keeps its entity lump). */
#include "extras.h"

#include "faces.h"
#include "mem.h"
#include "model.h"

#include <string.h>

/* The map's entities, pairs and one string pool in the model's layout. */
typedef struct bsp_entity_tables {
    bsp_model_entity *entities;
    bsp_model_pair *pairs;
    char *strings;
    size_t num_string_bytes;
} bsp_entity_tables;

static void bsp_entity_tables_free(bsp_entity_tables *t)
{
    bsp_mem_free(t->entities);
    bsp_mem_free(t->pairs);
    bsp_mem_free(t->strings);
}

static int bsp_entity_tables_make(const bsp_map *map, bsp_entity_tables *t, bsp_error *err)
{
    memset(t, 0, sizeof *t);
    size_t bytes = 0;
    for (int i = 0; i < map->num_pairs; i++)
        bytes += strlen(map->pairs[i].key) + 1 + strlen(map->pairs[i].value) + 1;
    if (bytes > UINT32_MAX)
        return bsp_fail(err, BSP_ERR_RANGE, 0, "entities: %zu bytes of keys and values is too many", bytes);
    /* never empty: a parsed map has its worldspawn and its classname */
    t->entities = bsp_mem_array((size_t)map->num_entities, sizeof *t->entities);
    t->pairs = bsp_mem_array((size_t)map->num_pairs, sizeof *t->pairs);
    t->strings = bsp_mem_alloc(bytes);
    if (!t->entities || !t->pairs || !t->strings) {
        bsp_entity_tables_free(t);
        return bsp_fail(err, BSP_ERR_NOMEM, 0, "entities: out of memory for %d entities", map->num_entities);
    }
    /* the map reader keeps each entity's pairs contiguous, in file order */
    for (int e = 0; e < map->num_entities; e++) {
        const bsp_map_entity *me = &map->entities[e];
        t->entities[e].first_pair = (uint32_t)me->first_pair;
        t->entities[e].num_pairs = (uint32_t)me->num_pairs;
        t->entities[e].submodel = me->submodel;
    }
    size_t at = 0;
    for (int i = 0; i < map->num_pairs; i++) {
        const char *kv[2] = {map->pairs[i].key, map->pairs[i].value};
        uint32_t *dst[2] = {&t->pairs[i].key, &t->pairs[i].value};
        for (int k = 0; k < 2; k++) {
            size_t n = strlen(kv[k]) + 1;
            *dst[k] = (uint32_t)at;
            memcpy(t->strings + at, kv[k], n);
            at += n;
        }
    }
    t->num_string_bytes = bytes;
    return BSP_OK;
}

bsp_model *bsp_compile_extras(const bsp_model *m, const bsp_map *map, const bsp_compile_options *opt,
                              bsp_error *err)
{
    bsp_entity_tables t;
    memset(&t, 0, sizeof t);
    if (opt->store_entities && bsp_entity_tables_make(map, &t, err) != BSP_OK)
        return NULL;
    bsp_face_set *faces = NULL;
    if (opt->store_faces) {
        faces = bsp_faces_from_map(m, map, err);
        if (!faces) {
            bsp_entity_tables_free(&t);
            return NULL;
        }
    }
    bsp_model_extras x;
    memset(&x, 0, sizeof x);
    if (opt->store_entities) {
        x.entities = t.entities;
        x.num_entities = (uint32_t)map->num_entities;
        x.pairs = t.pairs;
        x.num_pairs = (uint32_t)map->num_pairs;
        x.strings = t.strings;
        x.num_string_bytes = (uint32_t)t.num_string_bytes;
    }
    x.faces = faces;
    bsp_model *out = bsp_model_with_extras(m, &x, err);
    bsp_faces_free(faces);
    bsp_entity_tables_free(&t);
    return out;
}
