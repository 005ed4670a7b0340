/* Quake 3-engine .bsp files (IBSP 46 and 47) as brush input.
 *
 * A Quake 3 level keeps the convex brushes its collision runs on (the
 * engine traces boxes against them, cm_trace.c): per model a range of
 * brushes, each a range of sides on shared planes (normal out of the
 * brush), and a shader whose content flags say what the brush is. The
 * reader decodes those five lumps, one function per lump as ioquake3's
 * CMod_LoadShaders / _LoadPlanes / _LoadBrushSides / _LoadBrushes /
 * _LoadSubmodels, checking every offset, length and index, which the
 * engine's loader mostly does not. The brushes are then compiled exactly as
 * .map brushes are (compile.c): each side becomes three points on its plane
 * in qbsp's order, each brush a texture name of its class, each model a
 * submodel, so the hulls are exact Minkowski expansions for whatever boxes
 * the caller names. Patches (curved surfaces) are not read. */
#include "q3_bsp.h"

#include "brush.h"
#include "bytes.h"
#include "compile.h"
#include "map.h"
#include "mem.h"

#include <math.h>
#include <string.h>

#define BSP_Q3_SHADER_SIZE 72
#define BSP_Q3_PLANE_SIZE 16
#define BSP_Q3_MODEL_SIZE 40
#define BSP_Q3_BRUSH_SIZE 12
#define BSP_Q3_SIDE_SIZE 8

static const char *const bsp_q3_lump_names[BSP_Q3_NUM_LUMPS] = {
    "entities", "shaders",   "planes",   "nodes", "leafs",    "leafsurfaces", "leafbrushes", "models",    "brushes",
    "brushsides", "drawverts", "drawindexes", "fogs", "surfaces", "lightmaps", "lightgrid", "visibility",
};

int bsp_q3_bsp_detect(const void *bytes, size_t len)
{
    const unsigned char *d = bytes;
    if (!d || len < 8 || memcmp(d, "IBSP", 4) != 0)
        return 0;
    int32_t v = bsp_get_i32(d + 4);
    return v == 46 || v == 47;
}

int bsp_q3_contents_class(uint32_t f)
{
    if (f & BSP_Q3_CONTENTS_SOLID)
        return BSP_CONTENTS_SOLID;
    if (f & BSP_Q3_CONTENTS_LAVA)
        return BSP_CONTENTS_LAVA;
    if (f & BSP_Q3_CONTENTS_SLIME)
        return BSP_CONTENTS_SLIME;
    if (f & BSP_Q3_CONTENTS_WATER)
        return BSP_CONTENTS_WATER;
    if (f & BSP_Q3_CONTENTS_PLAYERCLIP)
        return BSP_BRUSH_CLIP;
    return BSP_CONTENTS_EMPTY;
}

/* ---- lumps ---------------------------------------------------------------------- */

typedef struct bsp_q3_reader {
    const unsigned char *d;
    size_t len;
    size_t ofs[BSP_Q3_NUM_LUMPS], size[BSP_Q3_NUM_LUMPS];
    bsp_error *err;
} bsp_q3_reader;

static int bsp_q3_read_header(bsp_q3_reader *r, int *version)
{
    if (r->len < 8)
        return bsp_fail(r->err, BSP_ERR_TRUNCATED, 0, "q3 bsp: %zu bytes, shorter than the 8-byte magic and version",
                        r->len);
    if (memcmp(r->d, "IBSP", 4) != 0)
        return bsp_fail(r->err, BSP_ERR_MAGIC, 0, "q3 bsp: magic is not 'IBSP' (bytes %02x %02x %02x %02x)", r->d[0],
                        r->d[1], r->d[2], r->d[3]);
    *version = bsp_get_i32(r->d + 4);
    if (*version != 46 && *version != 47)
        return bsp_fail(r->err, BSP_ERR_VERSION, 0,
                        "q3 bsp: IBSP version %d is not 46 (Quake 3) or 47 (Enemy Territory)", *version);
    if (r->len < BSP_Q3_HEADER_SIZE)
        return bsp_fail(r->err, BSP_ERR_TRUNCATED, 0, "q3 bsp: %zu bytes, shorter than the %d-byte header", r->len,
                        BSP_Q3_HEADER_SIZE);
    for (int i = 0; i < BSP_Q3_NUM_LUMPS; i++) {
        int32_t ofs = bsp_get_i32(r->d + 8 + 8 * i), size = bsp_get_i32(r->d + 12 + 8 * i);
        if (ofs < 0 || size < 0)
            return bsp_fail(r->err, BSP_ERR_HEADER, 0, "q3 bsp: lump %d (%s): negative offset %d or length %d", i,
                            bsp_q3_lump_names[i], (int)ofs, (int)size);
        if ((size_t)ofs > r->len || (size_t)size > r->len - (size_t)ofs)
            return bsp_fail(r->err, BSP_ERR_TRUNCATED, 0,
                            "q3 bsp: lump %d (%s): offset %d + length %d beyond the file's %zu bytes", i,
                            bsp_q3_lump_names[i], (int)ofs, (int)size, r->len);
        r->ofs[i] = (size_t)ofs;
        r->size[i] = (size_t)size;
    }
    return BSP_OK;
}

/* Records of lump i into a fresh array of *count elements of elem bytes. */
static int bsp_q3_lump(bsp_q3_reader *r, int i, size_t record, size_t elem, size_t *count, void **out)
{
    if (r->size[i] % record != 0)
        return bsp_fail(r->err, BSP_ERR_HEADER, 0,
                        "q3 bsp: lump %d (%s): length %zu is not a multiple of %zu-byte records", i,
                        bsp_q3_lump_names[i], r->size[i], record);
    *count = r->size[i] / record;
    *out = bsp_mem_array(*count ? *count : 1, elem);
    if (!*out)
        return bsp_fail(r->err, BSP_ERR_NOMEM, 0, "q3 bsp: out of memory for %zu %s", *count, bsp_q3_lump_names[i]);
    return BSP_OK;
}

static int bsp_q3_load_shaders(bsp_q3_reader *r, bsp_q3_bsp *q)
{
    int st = bsp_q3_lump(r, BSP_Q3_LUMP_SHADERS, BSP_Q3_SHADER_SIZE, sizeof *q->shaders, &q->num_shaders,
                         (void **)&q->shaders);
    if (st != BSP_OK)
        return st;
    const unsigned char *p = r->d + r->ofs[BSP_Q3_LUMP_SHADERS];
    for (size_t i = 0; i < q->num_shaders; i++, p += BSP_Q3_SHADER_SIZE) {
        memcpy(q->shaders[i].name, p, 64);
        q->shaders[i].name[63] = '\0';
        q->shaders[i].surface_flags = bsp_get_u32(p + 64);
        q->shaders[i].content_flags = bsp_get_u32(p + 68);
    }
    return BSP_OK;
}

static int bsp_q3_load_planes(bsp_q3_reader *r, bsp_q3_bsp *q)
{
    int st = bsp_q3_lump(r, BSP_Q3_LUMP_PLANES, BSP_Q3_PLANE_SIZE, sizeof *q->planes, &q->num_planes,
                         (void **)&q->planes);
    if (st != BSP_OK)
        return st;
    const unsigned char *p = r->d + r->ofs[BSP_Q3_LUMP_PLANES];
    for (size_t i = 0; i < q->num_planes; i++, p += BSP_Q3_PLANE_SIZE) {
        bsp_q3_plane *pl = &q->planes[i];
        for (int k = 0; k < 3; k++)
            pl->normal[k] = bsp_get_f32(p + 4 * k);
        pl->dist = bsp_get_f32(p + 12);
        if (!isfinite(pl->normal[0]) || !isfinite(pl->normal[1]) || !isfinite(pl->normal[2]) || !isfinite(pl->dist))
            return bsp_fail(r->err, BSP_ERR_PLANE, 0, "q3 bsp: plane %zu: normal or distance not finite", i);
        double len = sqrt((double)pl->normal[0] * pl->normal[0] + (double)pl->normal[1] * pl->normal[1] +
                          (double)pl->normal[2] * pl->normal[2]);
        if (fabs(len - 1.0) >= 1e-4)
            return bsp_fail(r->err, BSP_ERR_PLANE, 0, "q3 bsp: plane %zu: normal length %.9g is not 1", i, len);
        if (fabs(pl->dist) > BSP_WORLD_LIMIT)
            return bsp_fail(r->err, BSP_ERR_PLANE, 0, "q3 bsp: plane %zu: distance %.9g beyond +-%.9g", i,
                            (double)pl->dist, BSP_WORLD_LIMIT);
    }
    return BSP_OK;
}

static int bsp_q3_load_sides(bsp_q3_reader *r, bsp_q3_bsp *q)
{
    int st = bsp_q3_lump(r, BSP_Q3_LUMP_BRUSHSIDES, BSP_Q3_SIDE_SIZE, sizeof *q->sides, &q->num_sides,
                         (void **)&q->sides);
    if (st != BSP_OK)
        return st;
    const unsigned char *p = r->d + r->ofs[BSP_Q3_LUMP_BRUSHSIDES];
    for (size_t i = 0; i < q->num_sides; i++, p += BSP_Q3_SIDE_SIZE) {
        bsp_q3_side *s = &q->sides[i];
        s->plane = bsp_get_i32(p);
        s->shader = bsp_get_i32(p + 4);
        if (s->plane < 0 || (size_t)s->plane >= q->num_planes)
            return bsp_fail(r->err, BSP_ERR_NODE, 0, "q3 bsp: brush side %zu: plane %d out of range (%zu planes)", i,
                            (int)s->plane, q->num_planes);
        if (s->shader < 0 || (size_t)s->shader >= q->num_shaders)
            return bsp_fail(r->err, BSP_ERR_NODE, 0, "q3 bsp: brush side %zu: shader %d out of range (%zu shaders)", i,
                            (int)s->shader, q->num_shaders);
    }
    return BSP_OK;
}

static int bsp_q3_load_brushes(bsp_q3_reader *r, bsp_q3_bsp *q)
{
    int st = bsp_q3_lump(r, BSP_Q3_LUMP_BRUSHES, BSP_Q3_BRUSH_SIZE, sizeof *q->brushes, &q->num_brushes,
                         (void **)&q->brushes);
    if (st != BSP_OK)
        return st;
    const unsigned char *p = r->d + r->ofs[BSP_Q3_LUMP_BRUSHES];
    for (size_t i = 0; i < q->num_brushes; i++, p += BSP_Q3_BRUSH_SIZE) {
        bsp_q3_brush *b = &q->brushes[i];
        b->first_side = bsp_get_i32(p);
        b->num_sides = bsp_get_i32(p + 4);
        b->shader = bsp_get_i32(p + 8);
        if (b->first_side < 0 || b->num_sides < 0 || (size_t)b->first_side > q->num_sides ||
            (size_t)b->num_sides > q->num_sides - (size_t)b->first_side)
            return bsp_fail(r->err, BSP_ERR_NODE, 0,
                            "q3 bsp: brush %zu: sides %d..%d+%d out of range (%zu brush sides)", i,
                            (int)b->first_side, (int)b->first_side, (int)b->num_sides, q->num_sides);
        if (b->num_sides > BSP_MAX_BRUSH_SIDES)
            return bsp_fail(r->err, BSP_ERR_NODE, 0, "q3 bsp: brush %zu: %d sides, more than %d", i, (int)b->num_sides,
                            BSP_MAX_BRUSH_SIDES);
        if (b->shader < 0 || (size_t)b->shader >= q->num_shaders)
            return bsp_fail(r->err, BSP_ERR_NODE, 0, "q3 bsp: brush %zu: shader %d out of range (%zu shaders)", i,
                            (int)b->shader, q->num_shaders);
    }
    return BSP_OK;
}

static int bsp_q3_load_models(bsp_q3_reader *r, bsp_q3_bsp *q)
{
    int st = bsp_q3_lump(r, BSP_Q3_LUMP_MODELS, BSP_Q3_MODEL_SIZE, sizeof *q->models, &q->num_models,
                         (void **)&q->models);
    if (st != BSP_OK)
        return st;
    if (q->num_models == 0)
        return bsp_fail(r->err, BSP_ERR_HEADER, 0, "q3 bsp: lump %d (models) is empty: no world model",
                        BSP_Q3_LUMP_MODELS);
    if (q->num_models > BSP_MAP_MAX_ITEMS)
        return bsp_fail(r->err, BSP_ERR_HEADER, 0, "q3 bsp: lump %d (models): %zu models, too many",
                        BSP_Q3_LUMP_MODELS, q->num_models);
    const unsigned char *p = r->d + r->ofs[BSP_Q3_LUMP_MODELS];
    for (size_t i = 0; i < q->num_models; i++, p += BSP_Q3_MODEL_SIZE) {
        bsp_q3_model *m = &q->models[i];
        for (int k = 0; k < 3; k++) {
            m->mins[k] = bsp_get_f32(p + 4 * k);
            m->maxs[k] = bsp_get_f32(p + 12 + 4 * k);
            if (!isfinite(m->mins[k]) || !isfinite(m->maxs[k]))
                return bsp_fail(r->err, BSP_ERR_HULL, 0, "q3 bsp: model %zu: bounds not finite", i);
        }
        m->first_brush = bsp_get_i32(p + 32);
        m->num_brushes = bsp_get_i32(p + 36);
        if (m->first_brush < 0 || m->num_brushes < 0 || (size_t)m->first_brush > q->num_brushes ||
            (size_t)m->num_brushes > q->num_brushes - (size_t)m->first_brush)
            return bsp_fail(r->err, BSP_ERR_NODE, 0, "q3 bsp: model %zu: brushes %d+%d out of range (%zu brushes)", i,
                            (int)m->first_brush, (int)m->num_brushes, q->num_brushes);
    }
    return BSP_OK;
}

void bsp_q3_bsp_free(bsp_q3_bsp *q)
{
    if (!q)
        return;
    bsp_mem_free(q->shaders);
    bsp_mem_free(q->planes);
    bsp_mem_free(q->brushes);
    bsp_mem_free(q->sides);
    bsp_mem_free(q->models);
    memset(q, 0, sizeof *q);
}

int bsp_q3_bsp_read(const void *bytes, size_t len, bsp_q3_bsp *out, bsp_error *err)
{
    bsp_error_clear(err);
    if (!out)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "q3 bsp: output is NULL");
    memset(out, 0, sizeof *out);
    if (!bytes && len > 0)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "q3 bsp: data is NULL with length %zu", len);
    bsp_q3_reader r;
    memset(&r, 0, sizeof r);
    r.d = bytes;
    r.len = bytes ? len : 0;
    r.err = err;
    int st = bsp_q3_read_header(&r, &out->version);
    /* sides name planes and shaders; brushes name sides; models name brushes */
    if (st != BSP_OK || (st = bsp_q3_load_shaders(&r, out)) != BSP_OK || (st = bsp_q3_load_planes(&r, out)) != BSP_OK ||
        (st = bsp_q3_load_sides(&r, out)) != BSP_OK || (st = bsp_q3_load_brushes(&r, out)) != BSP_OK ||
        (st = bsp_q3_load_models(&r, out)) != BSP_OK) {
        bsp_q3_bsp_free(out);
        return st;
    }
    return BSP_OK;
}

/* ---- compiling ---------------------------------------------------------------- */

/* A texture name of each class, read back by bsp_texture_contents. */
static const char *bsp_q3_class_texture(int cls)
{
    switch (cls) {
    case BSP_CONTENTS_WATER: return "*water";
    case BSP_CONTENTS_SLIME: return "*slime";
    case BSP_CONTENTS_LAVA: return "*lava";
    case BSP_BRUSH_CLIP: return "clip";
    default: return "q3solid";
    }
}

/* Three points on plane p in qbsp's order: normalize(cross(p0 - p1,
 * p2 - p1)) is the normal, so the brush lies behind it as in Quake 3. */
static void bsp_q3_side_points(const bsp_q3_plane *p, double pts[3][3])
{
    double n[3] = {p->normal[0], p->normal[1], p->normal[2]};
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; k++)
        n[k] /= len;
    /* u: any unit vector across n; v = n x u, so u x v = n */
    int a = fabs(n[0]) < fabs(n[1]) ? (fabs(n[0]) < fabs(n[2]) ? 0 : 2) : (fabs(n[1]) < fabs(n[2]) ? 1 : 2);
    double e[3] = {0, 0, 0}, u[3], v[3];
    e[a] = 1;
    double d = e[0] * n[0] + e[1] * n[1] + e[2] * n[2];
    for (int k = 0; k < 3; k++)
        u[k] = e[k] - d * n[k];
    double ul = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (int k = 0; k < 3; k++)
        u[k] /= ul;
    v[0] = n[1] * u[2] - n[2] * u[1];
    v[1] = n[2] * u[0] - n[0] * u[2];
    v[2] = n[0] * u[1] - n[1] * u[0];
    const double size = 256.0;
    for (int k = 0; k < 3; k++) {
        pts[1][k] = n[k] * (double)p->dist;
        pts[0][k] = pts[1][k] + size * u[k];
        pts[2][k] = pts[1][k] + size * v[k];
    }
}

bsp_model *bsp_q3_bsp_model(const bsp_q3_bsp *q, const bsp_compile_options *opt, bsp_error *err)
{
    bsp_error_clear(err);
    if (!q || !q->models || q->num_models == 0) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "q3 bsp: no decoded file");
        return NULL;
    }
    bsp_compile_options defaults = bsp_default_compile_options();
    if (!opt)
        opt = &defaults;
    if (bsp_compile_check_options(opt, err) != BSP_OK)
        return NULL;
    /* The brushes that collide, as .map brushes of one entity per model. */
    size_t nb = 0, ns = 0;
    for (size_t m = 0; m < q->num_models; m++)
        for (int32_t i = 0; i < q->models[m].num_brushes; i++) {
            const bsp_q3_brush *b = &q->brushes[q->models[m].first_brush + i];
            if (bsp_q3_contents_class(q->shaders[b->shader].content_flags) != BSP_CONTENTS_EMPTY) {
                nb++;
                ns += (size_t)b->num_sides;
            }
        }
    if (nb > BSP_MAP_MAX_ITEMS || ns > BSP_MAP_MAX_ITEMS) {
        bsp_fail(err, BSP_ERR_RANGE, 0, "q3 bsp: %zu brushes with %zu sides, more than %d", nb, ns, BSP_MAP_MAX_ITEMS);
        return NULL;
    }
    bsp_map map;
    memset(&map, 0, sizeof map);
    map.entities = bsp_mem_calloc(q->num_models, sizeof *map.entities);
    map.brushes = bsp_mem_calloc(nb ? nb : 1, sizeof *map.brushes);
    map.sides = bsp_mem_calloc(ns ? ns : 1, sizeof *map.sides);
    bsp_model *model = NULL;
    if (!map.entities || !map.brushes || !map.sides) {
        bsp_fail(err, BSP_ERR_NOMEM, 0, "q3 bsp: out of memory for %zu brushes", nb);
        goto done;
    }
    map.num_entities = (int)q->num_models;
    map.num_submodels = (int)q->num_models;
    for (size_t m = 0; m < q->num_models; m++) {
        bsp_map_entity *e = &map.entities[m];
        e->first_brush = map.num_brushes;
        e->submodel = (int)m;
        for (int32_t i = 0; i < q->models[m].num_brushes; i++) {
            int32_t bi = q->models[m].first_brush + i;
            const bsp_q3_brush *b = &q->brushes[bi];
            int cls = bsp_q3_contents_class(q->shaders[b->shader].content_flags);
            if (cls == BSP_CONTENTS_EMPTY)
                continue;
            bsp_map_brush *mb = &map.brushes[map.num_brushes++];
            mb->first_side = map.num_sides;
            mb->num_sides = b->num_sides;
            mb->entity = (int)m;
            mb->line = bi + 1; /* reported as the "line" of a dropped brush: the file's brush number + 1 */
            for (int32_t k = 0; k < b->num_sides; k++) {
                bsp_map_side *s = &map.sides[map.num_sides++];
                bsp_q3_side_points(&q->planes[q->sides[b->first_side + k].plane], s->points);
                strcpy(s->texture, bsp_q3_class_texture(cls));
                s->line = mb->line;
            }
        }
        e->num_brushes = map.num_brushes - e->first_brush;
    }
    bsp_compiled c;
    if (bsp_compile_trees(&map, opt, &c, err) == BSP_OK) {
        model = bsp_compiled_model(&c, err);
        bsp_compiled_free(&c);
    }
done:
    bsp_mem_free(map.entities);
    bsp_mem_free(map.brushes);
    bsp_mem_free(map.sides);
    return model;
}

bsp_model *bsp_model_from_q3_bsp(const void *bytes, size_t len, const bsp_compile_options *opt, bsp_error *err)
{
    bsp_q3_bsp q;
    if (bsp_q3_bsp_read(bytes, len, &q, err) != BSP_OK)
        return NULL;
    bsp_model *m = bsp_q3_bsp_model(&q, opt, err);
    bsp_q3_bsp_free(&q);
    return m;
}
