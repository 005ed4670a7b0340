/* The .bsph writer: the model's arrays as little-endian sections after
 * the header (layout in src/runtime/model.h), and the file written whole
 * or not at all (src/runtime/file.c). */
#include "bsphull_compile.h"

#include "bytes.h"
#include "file.h"
#include "mem.h"
#include "model.h"

#include <string.h>

size_t bsp_model_to_memory(const bsp_model *m, void **out, bsp_error *err)
{
    bsp_error_clear(err);
    if (out)
        *out = NULL;
    if (!m || !out) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "model or out is NULL");
        return 0;
    }
    uint64_t count[BSP_FILE_SECTIONS];
    size_t slots = (size_t)m->num_submodels * m->num_hulls;
    bsp_model_counts counts = bsp_model_counts_of(m);
    bsp_section_counts(&counts, count);
    size_t offset[BSP_FILE_SECTIONS], bytes[BSP_FILE_SECTIONS];
    size_t size = BSP_FILE_HEADER_SIZE;
    for (int s = 0; s < BSP_FILE_SECTIONS; s++) {
        if (bsp_size_take(&size, (size_t)count[s], bsp_section_elem[s], 8, &offset[s])) {
            bsp_fail(err, BSP_ERR_NOMEM, 0, "file size overflows");
            return 0;
        }
        bytes[s] = (size_t)count[s] * bsp_section_elem[s];
    }
    unsigned char *buf = bsp_mem_alloc(size);
    if (!buf) {
        bsp_fail(err, BSP_ERR_NOMEM, 0, "out of memory serialising %zu bytes", size);
        return 0;
    }
    memset(buf, 0, size);
    memcpy(buf + BSP_FILE_OFS_MAGIC, BSP_FILE_MAGIC, 4);
    bsp_put_u32(buf + BSP_FILE_OFS_BYTE_ORDER, BSP_FILE_BYTE_ORDER);
    bsp_put_u32(buf + BSP_FILE_OFS_VERSION, BSP_FILE_VERSION);
    bsp_put_u64(buf + BSP_FILE_OFS_FILE_SIZE, size);
    bsp_put_u32(buf + BSP_FILE_OFS_HEADER_SIZE, BSP_FILE_HEADER_SIZE);
    bsp_put_u32(buf + BSP_FILE_OFS_NUM_PLANES, m->num_planes);
    bsp_put_u32(buf + BSP_FILE_OFS_NUM_NODES, m->num_nodes);
    bsp_put_u32(buf + BSP_FILE_OFS_NUM_SUBMODELS, m->num_submodels);
    bsp_put_u32(buf + BSP_FILE_OFS_NUM_HULLS, m->num_hulls);
    bsp_put_i32(buf + BSP_FILE_OFS_DROPPED, m->dropped_brushes);
    bsp_put_u32(buf + BSP_FILE_OFS_NUM_ENTITIES, m->num_entities);
    bsp_put_u32(buf + BSP_FILE_OFS_NUM_PAIRS, m->num_pairs);
    bsp_put_u32(buf + BSP_FILE_OFS_NUM_STRING_BYTES, m->num_string_bytes);
    bsp_put_u32(buf + BSP_FILE_OFS_NUM_FACES, (uint32_t)m->faces.num_faces);
    bsp_put_u32(buf + BSP_FILE_OFS_NUM_FACE_VERTICES, (uint32_t)m->faces.num_vertices);
    bsp_put_u32(buf + BSP_FILE_OFS_FACE_FLAGS, m->faces.outside_removed ? 1u : 0u);
    bsp_put_i32(buf + BSP_FILE_OFS_FACES_DROPPED, m->faces.dropped);
    bsp_put_u32(buf + BSP_FILE_OFS_NUM_BRUSHES, m->num_brushes);
    bsp_put_u32(buf + BSP_FILE_OFS_NUM_BRUSH_SIDES, m->num_brush_sides);
    for (int s = 0; s < BSP_FILE_SECTIONS; s++) {
        bsp_put_u64(buf + BSP_FILE_OFS_SECTIONS + 16 * s, offset[s]);
        bsp_put_u64(buf + BSP_FILE_OFS_SECTIONS + 16 * s + 8, bytes[s]);
    }

    unsigned char *p = buf + offset[BSP_FILE_SECTION_PLANES];
    for (uint32_t i = 0; i < m->num_planes; i++, p += BSP_FILE_PLANE_SIZE) {
        for (int c = 0; c < 3; c++)
            bsp_put_f32(p + 4 * c, m->planes[i].normal[c]);
        bsp_put_f32(p + 12, m->planes[i].dist);
    }
    if (m->num_planes)
        memcpy(buf + offset[BSP_FILE_SECTION_PLANE_TYPES], m->plane_types, m->num_planes);
    p = buf + offset[BSP_FILE_SECTION_NODES];
    for (uint32_t i = 0; i < m->num_nodes; i++, p += BSP_FILE_NODE_SIZE) {
        bsp_put_i32(p, m->nodes[i].plane);
        bsp_put_i32(p + 4, m->nodes[i].child[0]);
        bsp_put_i32(p + 8, m->nodes[i].child[1]);
    }
    p = buf + offset[BSP_FILE_SECTION_HULLS];
    for (size_t k = 0; k < slots; k++, p += BSP_FILE_HULL_SIZE) {
        const bsp_hull *h = &m->hulls[k];
        bsp_put_i32(p, h->root);
        for (int c = 0; c < 3; c++) {
            bsp_put_f32(p + 4 + 4 * c, h->mins[c]);
            bsp_put_f32(p + 16 + 4 * c, h->maxs[c]);
        }
        bsp_put_u32(p + 28, h->depth);
    }
    p = buf + offset[BSP_FILE_SECTION_SUBMODELS];
    for (uint32_t s = 0; s < m->num_submodels; s++, p += BSP_FILE_SUBMODEL_SIZE) {
        for (int c = 0; c < 3; c++) {
            bsp_put_f32(p + 4 * c, m->submodels[s].mins[c]);
            bsp_put_f32(p + 12 + 4 * c, m->submodels[s].maxs[c]);
            bsp_put_f32(p + 24 + 4 * c, m->submodels[s].origin[c]);
        }
        bsp_put_i32(p + 36, m->submodels[s].mixed_brushes);
    }
    p = buf + offset[BSP_FILE_SECTION_ENTITIES];
    for (uint32_t e = 0; e < m->num_entities; e++, p += BSP_FILE_ENTITY_SIZE) {
        bsp_put_u32(p, m->entities[e].first_pair);
        bsp_put_u32(p + 4, m->entities[e].num_pairs);
        bsp_put_i32(p + 8, m->entities[e].submodel);
    }
    p = buf + offset[BSP_FILE_SECTION_PAIRS];
    for (uint32_t i = 0; i < m->num_pairs; i++, p += BSP_FILE_PAIR_SIZE) {
        bsp_put_u32(p, m->pairs[i].key);
        bsp_put_u32(p + 4, m->pairs[i].value);
    }
    if (m->num_string_bytes)
        memcpy(buf + offset[BSP_FILE_SECTION_STRINGS], m->strings, m->num_string_bytes);
    p = buf + offset[BSP_FILE_SECTION_FACES];
    for (size_t i = 0; i < m->faces.num_faces; i++, p += BSP_FILE_FACE_SIZE) {
        const bsp_face *f = &m->faces.faces[i];
        bsp_put_i32(p, f->leaf);
        bsp_put_i32(p + 4, f->submodel);
        bsp_put_i32(p + 8, f->contents);
        bsp_put_i32(p + 12, f->leaf_contents);
        for (int c = 0; c < 3; c++)
            bsp_put_f32(p + 16 + 4 * c, f->normal[c]);
        bsp_put_f32(p + 28, f->dist);
        bsp_put_u32(p + 32, f->first_vertex);
        bsp_put_u32(p + 36, f->num_vertices);
    }
    p = buf + offset[BSP_FILE_SECTION_FACE_VERTICES];
    for (size_t v = 0; v < 3 * m->faces.num_vertices; v++, p += 4)
        bsp_put_f32(p, m->faces.vertices[v]);
    p = buf + offset[BSP_FILE_SECTION_BRUSHES];
    for (uint32_t i = 0; i < m->num_brushes; i++, p += BSP_FILE_BRUSH_SIZE) {
        bsp_put_i32(p, m->brushes[i].submodel);
        bsp_put_i32(p + 4, m->brushes[i].contents);
        bsp_put_u32(p + 8, m->brushes[i].first_side);
        bsp_put_u32(p + 12, m->brushes[i].num_sides);
    }
    p = buf + offset[BSP_FILE_SECTION_BRUSH_SIDES];
    for (uint32_t i = 0; i < m->num_brush_sides; i++, p += BSP_FILE_BRUSH_SIDE_SIZE) {
        for (int c = 0; c < 3; c++)
            bsp_put_f32(p + 4 * c, m->brush_sides[i].normal[c]);
        bsp_put_f32(p + 12, m->brush_sides[i].dist);
    }
    bsp_put_u32(buf + BSP_FILE_OFS_CHECKSUM, bsp_file_checksum(buf, size));
    *out = buf;
    return size;
}

int bsp_model_save(const bsp_model *m, const char *path, bsp_error *err)
{
    bsp_error_clear(err);
    if (!m || !path || !*path)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "model or path is NULL or empty");
    void *image = NULL;
    size_t size = bsp_model_to_memory(m, &image, err);
    if (!size)
        return err ? err->status : BSP_ERR_NOMEM;
    int status = bsp_file_write(path, image, size, err);
    bsp_mem_free(image);
    return status;
}
