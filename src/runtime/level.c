/* What a model carries for a game besides its hulls: the level's entity
 * list and the visible faces, as the .bsph stores them (validated at load
 * by model.c). Read-only lookups; nothing allocates. Sees bsphull.h and
 * src/runtime/ only. */
#include "model.h"

#include <string.h>

static const bsp_model_entity *bsp_entity_at(const bsp_model *m, int entity)
{
    if (!m || entity < 0 || (uint32_t)entity >= m->num_entities)
        return NULL;
    return &m->entities[entity];
}

int bsp_model_num_entities(const bsp_model *m)
{
    return m ? (int)m->num_entities : 0;
}

int bsp_entity_num_pairs(const bsp_model *m, int entity)
{
    const bsp_model_entity *e = bsp_entity_at(m, entity);
    return e ? (int)e->num_pairs : 0;
}

int bsp_entity_pair(const bsp_model *m, int entity, int i, const char **key, const char **value)
{
    const bsp_model_entity *e = bsp_entity_at(m, entity);
    const char *k = NULL, *v = NULL;
    int status = BSP_ERR_RANGE;
    if (e && i >= 0 && (uint32_t)i < e->num_pairs) {
        const bsp_model_pair *p = &m->pairs[e->first_pair + (uint32_t)i];
        k = m->strings + p->key;
        v = m->strings + p->value;
        status = BSP_OK;
    }
    if (key)
        *key = k;
    if (value)
        *value = v;
    return status;
}

/* The last pair wins, as the Quake engine's entity parser keeps the last
 * value of a repeated key. */
const char *bsp_entity_value(const bsp_model *m, int entity, const char *key)
{
    const bsp_model_entity *e = bsp_entity_at(m, entity);
    if (!e || !key)
        return NULL;
    for (uint32_t i = e->num_pairs; i-- > 0;) {
        const bsp_model_pair *p = &m->pairs[e->first_pair + i];
        if (strcmp(m->strings + p->key, key) == 0)
            return m->strings + p->value;
    }
    return NULL;
}

int bsp_entity_find(const bsp_model *m, int start, const char *key, const char *value)
{
    if (!m || !key || !value)
        return -1;
    for (int e = start < 0 ? 0 : start; e < (int)m->num_entities; e++) {
        const char *v = bsp_entity_value(m, e, key);
        if (v && strcmp(v, value) == 0)
            return e;
    }
    return -1;
}

int bsp_entity_submodel(const bsp_model *m, int entity)
{
    const bsp_model_entity *e = bsp_entity_at(m, entity);
    return e ? e->submodel : -1;
}

int bsp_model_submodel_entity(const bsp_model *m, int submodel)
{
    if (!m || submodel < 0 || (uint32_t)submodel >= m->num_submodels)
        return -1;
    /* Owners of submodels >= 1 are in ascending order (load checks it);
     * submodel 0 belongs to the first entity that has it, worldspawn. */
    for (uint32_t e = 0; e < m->num_entities; e++) {
        if (m->entities[e].submodel == submodel)
            return (int)e;
        if (submodel > 0 && m->entities[e].submodel > submodel)
            break;
    }
    return -1;
}

const bsp_face_set *bsp_model_faces(const bsp_model *m)
{
    return m ? &m->faces : NULL;
}

const bsp_face *bsp_faces_in_leaf(const bsp_face_set *s, int submodel, int32_t leaf, size_t *count)
{
    if (count)
        *count = 0;
    if (!s || !count)
        return NULL;
    size_t lo = 0, hi = s->num_faces;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        const bsp_face *f = &s->faces[mid];
        if (f->submodel < submodel || (f->submodel == submodel && f->leaf < leaf))
            lo = mid + 1;
        else
            hi = mid;
    }
    size_t end = lo;
    while (end < s->num_faces && s->faces[end].submodel == submodel && s->faces[end].leaf == leaf)
        end++;
    *count = end - lo;
    return *count ? &s->faces[lo] : NULL;
}

