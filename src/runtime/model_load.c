/* The .bsph reader: header checks in the order that names the real
 * fault, one loop per section decoding its records, then the validator
 * (model_check.c). The file layout is in model.h. */
#include "model.h"

#include "bytes.h"
#include "file.h"
#include "mem.h"

#include <stdio.h>
#include <string.h>

/* CRC-32 (IEEE 802.3, reflected, as zlib's crc32). The table is built on
 * the stack per call: 256 entries cost less than hashing a small model
 * and keep the library free of mutable globals. */
static uint32_t bsp_crc32_update(const uint32_t table[256], uint32_t crc, const unsigned char *p, size_t n)
{
    for (size_t i = 0; i < n; i++)
        crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
    return crc;
}

static void bsp_crc32_table(uint32_t table[256])
{
    for (uint32_t i = 0; i < 256; i++) {
        uint32_t c = i;
        for (int k = 0; k < 8; k++)
            c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        table[i] = c;
    }
}

uint32_t bsp_file_checksum(const void *data, size_t size)
{
    const unsigned char *p = data;
    uint32_t table[256];
    bsp_crc32_table(table);
    uint32_t crc = 0xFFFFFFFFu;
    size_t cut = BSP_FILE_OFS_CHECKSUM;
    if (size <= cut)
        return bsp_crc32_update(table, crc, p, size) ^ 0xFFFFFFFFu;
    crc = bsp_crc32_update(table, crc, p, cut);
    if (size > cut + 4)
        crc = bsp_crc32_update(table, crc, p + cut + 4, size - cut - 4);
    return crc ^ 0xFFFFFFFFu;
}

const size_t bsp_section_elem[BSP_FILE_SECTIONS] = {
    BSP_FILE_PLANE_SIZE,    BSP_FILE_PLANE_TYPE_SIZE, BSP_FILE_NODE_SIZE, BSP_FILE_HULL_SIZE,
    BSP_FILE_SUBMODEL_SIZE, BSP_FILE_ENTITY_SIZE,     BSP_FILE_PAIR_SIZE, BSP_FILE_STRING_SIZE,
    BSP_FILE_FACE_SIZE,     BSP_FILE_FACE_VERTEX_SIZE, BSP_FILE_BRUSH_SIZE, BSP_FILE_BRUSH_SIDE_SIZE,
};

const char *const bsp_section_name[BSP_FILE_SECTIONS] = {
    "planes", "plane_types", "nodes", "hulls", "submodels", "entities", "pairs", "strings", "faces", "face_vertices",
    "brushes", "brush_sides",
};

/* Element counts of each section for these model counts. */
void bsp_section_counts(const bsp_model_counts *c, uint64_t count[BSP_FILE_SECTIONS])
{
    count[BSP_FILE_SECTION_PLANES] = c->planes;
    count[BSP_FILE_SECTION_PLANE_TYPES] = c->planes;
    count[BSP_FILE_SECTION_NODES] = c->nodes;
    count[BSP_FILE_SECTION_HULLS] = (uint64_t)c->submodels * c->hulls;
    count[BSP_FILE_SECTION_SUBMODELS] = c->submodels;
    count[BSP_FILE_SECTION_ENTITIES] = c->entities;
    count[BSP_FILE_SECTION_PAIRS] = c->pairs;
    count[BSP_FILE_SECTION_STRINGS] = c->string_bytes;
    count[BSP_FILE_SECTION_FACES] = c->faces;
    count[BSP_FILE_SECTION_FACE_VERTICES] = c->face_vertices;
    count[BSP_FILE_SECTION_BRUSHES] = c->brushes;
    count[BSP_FILE_SECTION_BRUSH_SIDES] = c->brush_sides;
}

/* The counts a header gives (as they are; bsp_file_check_header bounds
 * them). */
static bsp_model_counts bsp_file_counts(const unsigned char *d)
{
    bsp_model_counts c = {
        bsp_get_u32(d + BSP_FILE_OFS_NUM_PLANES),       bsp_get_u32(d + BSP_FILE_OFS_NUM_NODES),
        bsp_get_u32(d + BSP_FILE_OFS_NUM_SUBMODELS),    bsp_get_u32(d + BSP_FILE_OFS_NUM_HULLS),
        bsp_get_u32(d + BSP_FILE_OFS_NUM_ENTITIES),     bsp_get_u32(d + BSP_FILE_OFS_NUM_PAIRS),
        bsp_get_u32(d + BSP_FILE_OFS_NUM_STRING_BYTES), bsp_get_u32(d + BSP_FILE_OFS_NUM_FACES),
        bsp_get_u32(d + BSP_FILE_OFS_NUM_FACE_VERTICES), bsp_get_u32(d + BSP_FILE_OFS_NUM_BRUSHES),
        bsp_get_u32(d + BSP_FILE_OFS_NUM_BRUSH_SIDES),
    };
    return c;
}

/* Header checks in the order that names the real fault: what the file is
 * (magic), how it is written (byte order, version), whether it is all
 * there (size), whether it is intact (checksum), and only then whether its
 * counts and sections make sense. */
static int bsp_file_check_header(const unsigned char *d, size_t size, uint64_t offset[BSP_FILE_SECTIONS],
                                 bsp_error *err)
{
    size_t have = size < 4 ? size : 4;
    if (memcmp(d, BSP_FILE_MAGIC, have) != 0)
        return bsp_fail(err, BSP_ERR_MAGIC, 0, "offset 0: magic is not \"BSPH\", not a bsphull file");
    if (size < BSP_FILE_OFS_VERSION + 4)
        return bsp_fail(err, BSP_ERR_TRUNCATED, 0, "file is %zu bytes, shorter than the %u-byte header", size,
                        BSP_FILE_HEADER_SIZE);
    uint32_t order = bsp_get_u32(d + BSP_FILE_OFS_BYTE_ORDER);
    if (order != BSP_FILE_BYTE_ORDER)
        return bsp_fail(err, BSP_ERR_ENDIAN, 0, "offset %d: byte order marker 0x%08x, expected 0x%08x",
                        BSP_FILE_OFS_BYTE_ORDER, order, BSP_FILE_BYTE_ORDER);
    uint32_t version = bsp_get_u32(d + BSP_FILE_OFS_VERSION);
    if (version < BSP_FILE_VERSION)
        return bsp_fail(err, BSP_ERR_VERSION, 0,
                        "offset %d: version %u, this library reads %u: rebuild it with bsphull compile",
                        BSP_FILE_OFS_VERSION, version, BSP_FILE_VERSION);
    if (version != BSP_FILE_VERSION)
        return bsp_fail(err, BSP_ERR_VERSION, 0, "offset %d: version %u, this library reads %u",
                        BSP_FILE_OFS_VERSION, version, BSP_FILE_VERSION);
    if (size < BSP_FILE_HEADER_SIZE)
        return bsp_fail(err, BSP_ERR_TRUNCATED, 0, "file is %zu bytes, shorter than the %u-byte header", size,
                        BSP_FILE_HEADER_SIZE);
    uint64_t file_size = bsp_get_u64(d + BSP_FILE_OFS_FILE_SIZE);
    if (file_size > size)
        return bsp_fail(err, BSP_ERR_TRUNCATED, 0, "file is %zu bytes, its header says %llu", size,
                        (unsigned long long)file_size);
    if (file_size < size)
        return bsp_fail(err, BSP_ERR_HEADER, 0, "offset %d: file size %llu, but the file has %zu bytes",
                        BSP_FILE_OFS_FILE_SIZE, (unsigned long long)file_size, size);
    uint32_t stored = bsp_get_u32(d + BSP_FILE_OFS_CHECKSUM), actual = bsp_file_checksum(d, size);
    if (stored != actual)
        return bsp_fail(err, BSP_ERR_CHECKSUM, 0, "offset %d: checksum 0x%08x stored, data gives 0x%08x",
                        BSP_FILE_OFS_CHECKSUM, stored, actual);

    uint32_t header_size = bsp_get_u32(d + BSP_FILE_OFS_HEADER_SIZE);
    if (header_size != BSP_FILE_HEADER_SIZE)
        return bsp_fail(err, BSP_ERR_HEADER, 0, "offset %d: header size %u, expected %u",
                        BSP_FILE_OFS_HEADER_SIZE, header_size, BSP_FILE_HEADER_SIZE);
    uint32_t planes = bsp_get_u32(d + BSP_FILE_OFS_NUM_PLANES), nodes = bsp_get_u32(d + BSP_FILE_OFS_NUM_NODES);
    uint32_t subs = bsp_get_u32(d + BSP_FILE_OFS_NUM_SUBMODELS), hulls = bsp_get_u32(d + BSP_FILE_OFS_NUM_HULLS);
    if (planes > INT32_MAX)
        return bsp_fail(err, BSP_ERR_HEADER, 0, "offset %d: %u planes is too many", BSP_FILE_OFS_NUM_PLANES, planes);
    if (nodes > INT32_MAX)
        return bsp_fail(err, BSP_ERR_HEADER, 0, "offset %d: %u nodes is too many", BSP_FILE_OFS_NUM_NODES, nodes);
    if (subs < 1 || subs > INT32_MAX / BSP_MAX_HULLS)
        return bsp_fail(err, BSP_ERR_HEADER, 0, "offset %d: %u submodels", BSP_FILE_OFS_NUM_SUBMODELS, subs);
    if (hulls < 1 || hulls > BSP_MAX_HULLS)
        return bsp_fail(err, BSP_ERR_HEADER, 0, "offset %d: %u hulls per submodel, expected 1..%d",
                        BSP_FILE_OFS_NUM_HULLS, hulls, BSP_MAX_HULLS);
    bsp_model_counts c = bsp_file_counts(d);
    if (c.entities > INT32_MAX || c.pairs > INT32_MAX)
        return bsp_fail(err, BSP_ERR_HEADER, 0, "offset %d: %zu entities or %zu pairs is too many",
                        BSP_FILE_OFS_NUM_ENTITIES, c.entities, c.pairs);
    if (c.brushes > INT32_MAX || c.brush_sides > INT32_MAX)
        return bsp_fail(err, BSP_ERR_HEADER, 0, "offset %d: %zu brushes or %zu brush sides is too many",
                        BSP_FILE_OFS_NUM_BRUSHES, c.brushes, c.brush_sides);
    uint64_t count[BSP_FILE_SECTIONS];
    bsp_section_counts(&c, count);
    for (int s = 0; s < BSP_FILE_SECTIONS; s++) {
        int at = BSP_FILE_OFS_SECTIONS + 16 * s;
        uint64_t off = bsp_get_u64(d + at), bytes = bsp_get_u64(d + at + 8);
        /* counts < 2^32 and elements <= 40 bytes: no overflow in 64 bits */
        uint64_t want = count[s] * bsp_section_elem[s];
        if (bytes != want)
            return bsp_fail(err, BSP_ERR_HEADER, 0, "offset %d: %s section is %llu bytes, counts need %llu", at + 8,
                            bsp_section_name[s], (unsigned long long)bytes, (unsigned long long)want);
        if (off < BSP_FILE_HEADER_SIZE || off > file_size || bytes > file_size - off)
            return bsp_fail(err, BSP_ERR_HEADER, 0,
                            "offset %d: %s section at %llu+%llu lies outside the %u-byte header..%llu-byte file",
                            at, bsp_section_name[s], (unsigned long long)off, (unsigned long long)bytes,
                            BSP_FILE_HEADER_SIZE, (unsigned long long)file_size);
        offset[s] = off;
    }
    /* Sections may come in any order but never overlap. */
    for (int a = 0; a < BSP_FILE_SECTIONS; a++) {
        for (int b = a + 1; b < BSP_FILE_SECTIONS; b++) {
            uint64_t a0 = offset[a], a1 = a0 + count[a] * bsp_section_elem[a];
            uint64_t b0 = offset[b], b1 = b0 + count[b] * bsp_section_elem[b];
            if (a0 < a1 && b0 < b1 && a0 < b1 && b0 < a1)
                return bsp_fail(err, BSP_ERR_HEADER, 0, "offset %d: %s section overlaps the %s section",
                                BSP_FILE_OFS_SECTIONS + 16 * b, bsp_section_name[b], bsp_section_name[a]);
        }
    }
    return BSP_OK;
}

bsp_model *bsp_model_from_memory(const void *data, size_t size, bsp_error *err)
{
    bsp_error_clear(err);
    if (!data) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "data is NULL");
        return NULL;
    }
    const unsigned char *d = data;
    uint64_t offset[BSP_FILE_SECTIONS];
    if (bsp_file_check_header(d, size, offset, err) != BSP_OK)
        return NULL;
    bsp_model_counts counts = bsp_file_counts(d);
    uint32_t planes = (uint32_t)counts.planes, nodes = (uint32_t)counts.nodes;
    uint32_t subs = (uint32_t)counts.submodels, hulls = (uint32_t)counts.hulls;
    bsp_model *m = bsp_model_alloc(&counts, err);
    if (!m)
        return NULL;
    m->dropped_brushes = bsp_get_i32(d + BSP_FILE_OFS_DROPPED);
    m->faces.outside_removed = (bsp_get_u32(d + BSP_FILE_OFS_FACE_FLAGS) & 1u) != 0;
    m->faces.dropped = bsp_get_i32(d + BSP_FILE_OFS_FACES_DROPPED);

    const unsigned char *p = d + offset[BSP_FILE_SECTION_PLANES];
    bsp_plane *wp = bsp_w_planes(m);
    for (uint32_t i = 0; i < planes; i++, p += BSP_FILE_PLANE_SIZE) {
        for (int c = 0; c < 3; c++)
            wp[i].normal[c] = bsp_get_f32(p + 4 * c);
        wp[i].dist = bsp_get_f32(p + 12);
    }
    if (planes)
        memcpy(bsp_w_types(m), d + offset[BSP_FILE_SECTION_PLANE_TYPES], planes);
    p = d + offset[BSP_FILE_SECTION_NODES];
    bsp_node *wn = bsp_w_nodes(m);
    for (uint32_t i = 0; i < nodes; i++, p += BSP_FILE_NODE_SIZE) {
        wn[i].plane = bsp_get_i32(p);
        wn[i].child[0] = bsp_get_i32(p + 4);
        wn[i].child[1] = bsp_get_i32(p + 8);
    }
    p = d + offset[BSP_FILE_SECTION_HULLS];
    bsp_hull *wh = bsp_w_hulls(m);
    for (size_t k = 0; k < (size_t)subs * hulls; k++, p += BSP_FILE_HULL_SIZE) {
        wh[k].root = bsp_get_i32(p);
        for (int c = 0; c < 3; c++) {
            wh[k].mins[c] = bsp_get_f32(p + 4 + 4 * c);
            wh[k].maxs[c] = bsp_get_f32(p + 16 + 4 * c);
        }
        wh[k].depth = bsp_get_u32(p + 28);
    }
    p = d + offset[BSP_FILE_SECTION_SUBMODELS];
    bsp_submodel *ws = bsp_w_submodels(m);
    for (uint32_t s = 0; s < subs; s++, p += BSP_FILE_SUBMODEL_SIZE) {
        for (int c = 0; c < 3; c++) {
            ws[s].mins[c] = bsp_get_f32(p + 4 * c);
            ws[s].maxs[c] = bsp_get_f32(p + 12 + 4 * c);
            ws[s].origin[c] = bsp_get_f32(p + 24 + 4 * c);
        }
        ws[s].mixed_brushes = bsp_get_i32(p + 36);
    }
    p = d + offset[BSP_FILE_SECTION_ENTITIES];
    bsp_model_entity *we = bsp_w_entities(m);
    for (uint32_t e = 0; e < m->num_entities; e++, p += BSP_FILE_ENTITY_SIZE) {
        we[e].first_pair = bsp_get_u32(p);
        we[e].num_pairs = bsp_get_u32(p + 4);
        we[e].submodel = bsp_get_i32(p + 8);
    }
    p = d + offset[BSP_FILE_SECTION_PAIRS];
    bsp_model_pair *wpr = bsp_w_pairs(m);
    for (uint32_t i = 0; i < m->num_pairs; i++, p += BSP_FILE_PAIR_SIZE) {
        wpr[i].key = bsp_get_u32(p);
        wpr[i].value = bsp_get_u32(p + 4);
    }
    if (m->num_string_bytes)
        memcpy(bsp_w_strings(m), d + offset[BSP_FILE_SECTION_STRINGS], m->num_string_bytes);
    p = d + offset[BSP_FILE_SECTION_FACES];
    bsp_face *wf = bsp_w_faces(m);
    for (size_t i = 0; i < m->faces.num_faces; i++, p += BSP_FILE_FACE_SIZE) {
        wf[i].leaf = bsp_get_i32(p);
        wf[i].submodel = bsp_get_i32(p + 4);
        wf[i].contents = bsp_get_i32(p + 8);
        wf[i].leaf_contents = bsp_get_i32(p + 12);
        for (int c = 0; c < 3; c++)
            wf[i].normal[c] = bsp_get_f32(p + 16 + 4 * c);
        wf[i].dist = bsp_get_f32(p + 28);
        wf[i].first_vertex = bsp_get_u32(p + 32);
        wf[i].num_vertices = bsp_get_u32(p + 36);
    }
    p = d + offset[BSP_FILE_SECTION_FACE_VERTICES];
    float *wv = bsp_w_face_vertices(m);
    for (size_t v = 0; v < 3 * m->faces.num_vertices; v++, p += 4)
        wv[v] = bsp_get_f32(p);
    p = d + offset[BSP_FILE_SECTION_BRUSHES];
    bsp_model_brush *wb = bsp_w_brushes(m);
    for (uint32_t i = 0; i < m->num_brushes; i++, p += BSP_FILE_BRUSH_SIZE) {
        wb[i].submodel = bsp_get_i32(p);
        wb[i].contents = bsp_get_i32(p + 4);
        wb[i].first_side = bsp_get_u32(p + 8);
        wb[i].num_sides = bsp_get_u32(p + 12);
    }
    p = d + offset[BSP_FILE_SECTION_BRUSH_SIDES];
    bsp_plane *wbs = bsp_w_brush_sides(m);
    for (uint32_t i = 0; i < m->num_brush_sides; i++, p += BSP_FILE_BRUSH_SIDE_SIZE) {
        for (int c = 0; c < 3; c++)
            wbs[i].normal[c] = bsp_get_f32(p + 4 * c);
        wbs[i].dist = bsp_get_f32(p + 12);
    }
    if (bsp_model_validate_and_finish(m, err) != BSP_OK) {
        bsp_model_free(m);
        return NULL;
    }
    return m;
}


bsp_model *bsp_model_load(const char *path, bsp_error *err)
{
    bsp_error_clear(err);
    if (!path) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "path is NULL");
        return NULL;
    }
    unsigned char *buf;
    size_t n;
    if (bsp_file_read(path, &buf, &n, err) != BSP_OK)
        return NULL;
    bsp_model *m = bsp_model_from_memory(buf, n, err);
    if (!m && err && err->status != BSP_ERR_NOMEM) {
        char msg[2 * sizeof err->message + 8];
        snprintf(msg, sizeof msg, "%.255s: %s", path, err->message);
        size_t len = strlen(msg);
        if (len >= sizeof err->message)
            len = sizeof err->message - 1;
        memcpy(err->message, msg, len);
        err->message[len] = '\0';
    }
    bsp_mem_free(buf);
    return m;
}
