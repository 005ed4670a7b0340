/* The run-time model: one allocation holding every flat array
 * (bsp_model_alloc), and the read-only accessors of bsphull.h. Its other
 * jobs live beside it: validation (model_check.c), the .bsph reader
 * (model_load.c), and on the offline side the flattener
 * (src/compile/model_build.c) and the writer (model_save.c). */
#include "model.h"

#include "mem.h"

#include <string.h>

#define BSP_QNODE_ALIGN 64

typedef struct bsp_model_layout {
    size_t planes, plane_types, nodes, hulls, submodels, grids, cells, cells_per_grid, qnodes, total;
    size_t qnode_pad, progs, tables, prog_nodes, progs_per_grid, wide, wide_per_grid;
    size_t entities, pairs, strings, faces, face_vertices;
    size_t brushes, brush_sides, brush_bounds, brush_order, brush_nodes, brush_roots;
} bsp_model_layout;

/* Sections 16-byte aligned (bsp_mem_alloc's alignment; a plane stays in
 * one cache line); qnodes last, with slack to align them to 64 whatever
 * address the block gets. The entry grids (entry_grid.h) of submodel 0's
 * hulls come before them, their cell programs and wide programs after
 * them at multiples of 64 bytes from the qnodes' start, so that the same
 * shift aligns all three.
 * One table, so that every section passes the same overflow check. */
static int bsp_model_layout_compute(const bsp_model_counts *c, bsp_model_layout *l)
{
    size_t off = sizeof(struct bsp_model), cells, slots, nodes2, slack, progs, wide, prog_nodes,
           grids = c->submodels ? c->hulls : 0;
    l->cells_per_grid = bsp_entry_grid_cells_for(c->nodes);
    l->progs_per_grid = grids ? bsp_entry_grid_progs_for(c->nodes) : 0;
    l->wide_per_grid = l->progs_per_grid ? bsp_entry_grid_wide_for(c->nodes) : 0;
    if (bsp_size_mul(c->submodels, c->hulls, &slots) || bsp_size_mul(grids, l->cells_per_grid, &cells) ||
        bsp_size_mul(c->brushes, 2, &nodes2) || bsp_size_mul(grids, l->progs_per_grid, &progs) ||
        bsp_size_mul(grids, l->wide_per_grid, &wide) || bsp_size_mul(grids, l->progs_per_grid + l->wide_per_grid,
                                                                     &prog_nodes))
        return -1;
    const struct {
        size_t count, elem, *at;
    } sections[] = {
        {c->nodes, sizeof(bsp_node), &l->nodes},
        {c->planes, sizeof(bsp_plane), &l->planes},
        {slots, sizeof(bsp_hull), &l->hulls},
        {c->submodels, sizeof(bsp_submodel), &l->submodels},
        {grids, sizeof(bsp_entry_grid), &l->grids},
        {cells, sizeof(int32_t), &l->cells},
        {c->planes, 1, &l->plane_types},
        {c->entities, sizeof(bsp_model_entity), &l->entities},
        {c->pairs, sizeof(bsp_model_pair), &l->pairs},
        {c->string_bytes, 1, &l->strings},
        {c->faces, sizeof(bsp_face), &l->faces},
        {c->face_vertices, 3 * sizeof(float), &l->face_vertices},
        {c->brushes, sizeof(bsp_model_brush), &l->brushes},
        {c->brush_sides, sizeof(bsp_plane), &l->brush_sides},
        {c->brushes, 6 * sizeof(float), &l->brush_bounds},
        {c->brushes, sizeof(uint32_t), &l->brush_order},
        {nodes2, sizeof(bsp_brush_node), &l->brush_nodes},
        {c->brushes ? c->submodels : 0, sizeof(int32_t), &l->brush_roots},
        {c->nodes, sizeof(bsp_qnode), &l->qnodes},
        {c->nodes % 2, sizeof(bsp_qnode), &l->qnode_pad}, /* to a multiple of 64 bytes */
        {progs, sizeof(bsp_entry_prog), &l->progs},
        {wide, sizeof(bsp_entry_wide), &l->wide}, /* a multiple of 64 bytes from the qnodes too */
        {progs, sizeof(uint64_t), &l->tables},
        {prog_nodes, sizeof(int32_t), &l->prog_nodes},
        {1, BSP_QNODE_ALIGN - 16, &slack}, /* bsp_qnode is 32 bytes: no padding before it */
    };
    for (size_t i = 0; i < sizeof sections / sizeof sections[0]; i++)
        if (bsp_size_take(&off, sections[i].count, sections[i].elem, 16, sections[i].at))
            return -1;
    l->total = off;
    return 0;
}

/* Allocates a model with room for the given counts and points its arrays
 * into the block; the arrays are left for the caller to fill. */
bsp_model *bsp_model_alloc(const bsp_model_counts *c, bsp_error *err)
{
    bsp_model_layout l;
    if (bsp_model_layout_compute(c, &l)) {
        bsp_fail(err, BSP_ERR_NOMEM, 0, "model size overflows");
        return NULL;
    }
    unsigned char *block = bsp_mem_alloc(l.total);
    if (!block) {
        bsp_fail(err, BSP_ERR_NOMEM, 0, "out of memory allocating a model of %zu bytes", l.total);
        return NULL;
    }
    memset(block, 0, l.total);
    bsp_model *m = (bsp_model *)block;
    m->num_planes = (uint32_t)c->planes;
    m->num_nodes = (uint32_t)c->nodes;
    m->num_submodels = (uint32_t)c->submodels;
    m->num_hulls = (uint32_t)c->hulls;
    m->planes = (const bsp_plane *)(block + l.planes);
    m->plane_types = block + l.plane_types;
    m->nodes = (const bsp_node *)(block + l.nodes);
    m->hulls = (const bsp_hull *)(block + l.hulls);
    m->submodels = (const bsp_submodel *)(block + l.submodels);
    m->num_entities = (uint32_t)c->entities;
    m->num_pairs = (uint32_t)c->pairs;
    m->num_string_bytes = (uint32_t)c->string_bytes;
    m->entities = (const bsp_model_entity *)(block + l.entities);
    m->pairs = (const bsp_model_pair *)(block + l.pairs);
    m->strings = (const char *)(block + l.strings);
    m->faces.faces = (const bsp_face *)(block + l.faces);
    m->faces.num_faces = c->faces;
    m->faces.vertices = (const float *)(block + l.face_vertices);
    m->faces.num_vertices = c->face_vertices;
    m->num_brushes = (uint32_t)c->brushes;
    m->num_brush_sides = (uint32_t)c->brush_sides;
    m->brushes = (const bsp_model_brush *)(block + l.brushes);
    m->brush_sides = (const bsp_plane *)(block + l.brush_sides);
    m->brush_bounds = (const float *)(void *)(block + l.brush_bounds);
    m->brush_order = (const uint32_t *)(void *)(block + l.brush_order);
    m->brush_nodes = (const bsp_brush_node *)(block + l.brush_nodes);
    m->brush_roots = c->brushes ? (const int32_t *)(void *)(block + l.brush_roots) : NULL;
    size_t q = l.qnodes, mis = ((uintptr_t)block + q) % BSP_QNODE_ALIGN;
    if (mis)
        q += BSP_QNODE_ALIGN - mis; /* within the slack: block is 16-aligned */
    m->qnodes = (const bsp_qnode *)(block + q);
    if (c->submodels && c->hulls) {
        bsp_entry_grid *g = (bsp_entry_grid *)(block + l.grids);
        int32_t *cells = (int32_t *)(void *)(block + l.cells);
        size_t shift = q - l.qnodes; /* what aligned the qnodes aligns the programs */
        bsp_entry_prog *progs = (bsp_entry_prog *)(void *)(block + l.progs + shift);
        uint64_t *tables = (uint64_t *)(void *)(block + l.tables + shift);
        int32_t *prog_nodes = (int32_t *)(void *)(block + l.prog_nodes + shift);
        bsp_entry_wide *wide = (bsp_entry_wide *)(void *)(block + l.wide + shift);
        for (size_t k = 0; k < c->hulls; k++) {
            g[k].entry = cells + k * l.cells_per_grid;
            if (l.progs_per_grid) {
                g[k].progs = progs + k * l.progs_per_grid;
                g[k].tables = tables + k * l.progs_per_grid;
                g[k].prog_nodes = prog_nodes + k * (l.progs_per_grid + l.wide_per_grid);
                g[k].max_progs = (uint32_t)l.progs_per_grid;
            }
            if (l.wide_per_grid) {
                g[k].wide = wide + k * l.wide_per_grid;
                g[k].max_wide = (uint32_t)l.wide_per_grid;
            }
        }
        m->grids = g;
    }
    m->bytes = l.total;
    return m;
}


/* The counts of an existing model. */
bsp_model_counts bsp_model_counts_of(const bsp_model *m)
{
    bsp_model_counts c = {m->num_planes, m->num_nodes, m->num_submodels, m->num_hulls, m->num_entities,
                          m->num_pairs, m->num_string_bytes, m->faces.num_faces, m->faces.num_vertices,
                          m->num_brushes, m->num_brush_sides};
    return c;
}

void bsp_model_free(bsp_model *m)
{
    bsp_mem_free(m);
}

const bsp_hull *bsp_model_point_hull(const bsp_model *m, int submodel)
{
    const bsp_hull *h = bsp_model_hull(m, submodel, 0);
    if (h && h->mins[0] == 0 && h->mins[1] == 0 && h->mins[2] == 0 && h->maxs[0] == 0 && h->maxs[1] == 0 &&
        h->maxs[2] == 0)
        return h;
    const float zero[3] = {0, 0, 0};
    return bsp_model_hull_for_box(m, submodel, zero, zero);
}

/* ---- accessors -------------------------------------------------------------------- */

bsp_model_info bsp_model_get_info(const bsp_model *m)
{
    bsp_model_info info;
    memset(&info, 0, sizeof info);
    if (!m)
        return info;
    info.num_submodels = (int)m->num_submodels;
    info.num_hulls = (int)m->num_hulls;
    info.num_planes = (int)m->num_planes;
    info.num_nodes = (int)m->num_nodes;
    info.dropped_brushes = m->dropped_brushes;
    for (uint32_t s = 0; s < m->num_submodels; s++)
        info.mixed_contents_brushes += m->submodels[s].mixed_brushes;
    info.num_entities = (int)m->num_entities;
    info.num_faces = m->faces.num_faces;
    info.num_brushes = (int)m->num_brushes;
    info.bytes = m->bytes;
    return info;
}

const bsp_plane *bsp_model_planes(const bsp_model *m)
{
    return m ? m->planes : NULL;
}

const bsp_node *bsp_model_nodes(const bsp_model *m)
{
    return m ? m->nodes : NULL;
}

int bsp_model_submodel_bounds(const bsp_model *m, int submodel, float mins[3], float maxs[3])
{
    if (!m || !mins || !maxs)
        return BSP_ERR_ARGUMENT;
    if (submodel < 0 || (uint32_t)submodel >= m->num_submodels)
        return BSP_ERR_RANGE;
    memcpy(mins, m->submodels[submodel].mins, sizeof m->submodels[submodel].mins);
    memcpy(maxs, m->submodels[submodel].maxs, sizeof m->submodels[submodel].maxs);
    return BSP_OK;
}

int bsp_model_submodel_origin(const bsp_model *m, int submodel, float origin[3])
{
    if (!m || !origin)
        return BSP_ERR_ARGUMENT;
    if (submodel < 0 || (uint32_t)submodel >= m->num_submodels)
        return BSP_ERR_RANGE;
    memcpy(origin, m->submodels[submodel].origin, sizeof m->submodels[submodel].origin);
    return BSP_OK;
}

const bsp_hull *bsp_model_hull(const bsp_model *m, int submodel, int hull)
{
    if (!m || submodel < 0 || (uint32_t)submodel >= m->num_submodels || hull < 0 ||
        (uint32_t)hull >= m->num_hulls)
        return NULL;
    return &m->hulls[(size_t)submodel * m->num_hulls + (size_t)hull];
}

const bsp_hull *bsp_model_hull_for_box(const bsp_model *m, int submodel, const float mins[3],
                                       const float maxs[3])
{
    if (!m || !mins || !maxs || submodel < 0 || (uint32_t)submodel >= m->num_submodels)
        return NULL;
    if (!bsp_finite3(mins) || !bsp_finite3(maxs))
        return NULL;
    const bsp_hull *hulls = &m->hulls[(size_t)submodel * m->num_hulls];
    for (uint32_t k = 0; k < m->num_hulls; k++) {
        const bsp_hull *h = &hulls[k];
        int match = 1;
        for (int c = 0; c < 3; c++) {
            if (!(fabsf(h->mins[c] - mins[c]) <= BSP_HULL_BOX_TOLERANCE &&
                  fabsf(h->maxs[c] - maxs[c]) <= BSP_HULL_BOX_TOLERANCE))
                match = 0;
        }
        if (match)
            return h;
    }
    return NULL;
}
