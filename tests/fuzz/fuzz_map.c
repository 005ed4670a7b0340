/* libFuzzer target for the .map reader: any bytes either parse into a map
 * whose indices are all consistent, or fail with a status, a line and an
 * empty map. Never a crash, a leak or a read past the input. */
#include "map.h"

#include <stddef.h>
#include <stdint.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void bsp_fuzz_check(int ok)
{
    if (!ok)
        __builtin_trap();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    bsp_map m;
    bsp_error err;
    int st = bsp_map_parse((const char *)data, size, &m, &err);
    bsp_fuzz_check(err.status == st);
    if (st != BSP_OK) {
        bsp_fuzz_check(st == BSP_ERR_PARSE || st == BSP_ERR_NOMEM);
        bsp_fuzz_check(st != BSP_ERR_PARSE || err.line >= 1);
        bsp_fuzz_check(memchr(err.message, '\0', sizeof err.message) != NULL);
        bsp_fuzz_check(m.entities == NULL && m.brushes == NULL && m.sides == NULL &&
                       m.pairs == NULL && m.strings == NULL && m.num_entities == 0);
        return 0;
    }
    bsp_fuzz_check(m.num_entities >= 1 && m.num_submodels >= 1);
    int brushes = 0, pairs = 0, highest = 0;
    for (int i = 0; i < m.num_entities; i++) {
        const bsp_map_entity *e = &m.entities[i];
        bsp_fuzz_check(e->first_brush == brushes && e->num_brushes >= 0);
        bsp_fuzz_check(e->first_pair == pairs && e->num_pairs >= 0);
        bsp_fuzz_check(e->submodel >= -1 && e->submodel < m.num_submodels);
        bsp_fuzz_check(i > 0 || e->submodel == 0);
        if (e->submodel > highest)
            highest = e->submodel;
        brushes += e->num_brushes;
        pairs += e->num_pairs;
        (void)bsp_map_value(&m, e, "classname");
    }
    bsp_fuzz_check(brushes == m.num_brushes && pairs == m.num_pairs);
    bsp_fuzz_check(m.num_submodels == highest + 1);
    int sides = 0;
    for (int i = 0; i < m.num_brushes; i++) {
        const bsp_map_brush *b = &m.brushes[i];
        bsp_fuzz_check(b->first_side == sides && b->num_sides >= 0 &&
                       b->num_sides <= BSP_MAX_BRUSH_SIDES);
        bsp_fuzz_check(b->entity >= 0 && b->entity < m.num_entities && b->line >= 1);
        sides += b->num_sides;
    }
    bsp_fuzz_check(sides == m.num_sides);
    for (int i = 0; i < m.num_sides; i++) {
        const bsp_map_side *s = &m.sides[i];
        bsp_fuzz_check(memchr(s->texture, '\0', sizeof s->texture) != NULL && s->line >= 1);
        for (int a = 0; a < 3; a++)
            for (int c = 0; c < 3; c++)
                bsp_fuzz_check(s->points[a][c] - s->points[a][c] == 0); /* finite */
    }
    for (int i = 0; i < m.num_pairs; i++)
        bsp_fuzz_check(m.pairs[i].key != NULL && m.pairs[i].value != NULL &&
                       strlen(m.pairs[i].key) <= size && strlen(m.pairs[i].value) <= size);
    bsp_map_free(&m);
    return 0;
}
