/* Quake 3-engine .bsp files (IBSP 46 and 47) as brush input.
 *
 * A Quake 3 level keeps the convex brushes its collision runs on (the
 * engine traces boxes against them, cm_trace.c): per model a range of
 * brushes, each a range of sides on shared planes (normal out of the
 * brush), and a shader whose content flags say what the brush is. The
 * reader decodes those five lumps and, for patches, the surfaces and draw
 * vertices, one function per lump as ioquake3's CMod_LoadShaders /
 * _LoadPlanes / _LoadBrushSides / _LoadBrushes / _LoadPatches /
 * _LoadSubmodels, checking every offset, length and index, which the
 * engine's loader mostly does not. The brushes are then compiled exactly as
 * .map brushes are (compile.c): each side becomes three points on its plane
 * in qbsp's order, each brush a texture name of its class, each model a
 * submodel, so the hulls are exact Minkowski expansions for whatever boxes
 * the caller names. Patches (curved surfaces) become thin brushes made of
 * their facets (below), or are left out. */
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
#define BSP_Q3_DRAWVERT_SIZE 44
#define BSP_Q3_SURFACE_SIZE 104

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
    *out = bsp_mem_array(*count, elem);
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

static int bsp_q3_load_verts(bsp_q3_reader *r, bsp_q3_bsp *q)
{
    int st = bsp_q3_lump(r, BSP_Q3_LUMP_DRAWVERTS, BSP_Q3_DRAWVERT_SIZE, sizeof *q->verts, &q->num_verts,
                         (void **)&q->verts);
    if (st != BSP_OK)
        return st;
    const unsigned char *p = r->d + r->ofs[BSP_Q3_LUMP_DRAWVERTS];
    for (size_t i = 0; i < q->num_verts; i++, p += BSP_Q3_DRAWVERT_SIZE)
        for (int k = 0; k < 3; k++)
            q->verts[i][k] = bsp_get_f32(p + 4 * k);
    return BSP_OK;
}

/* Surfaces: every shader index is checked; a patch's size and control
 * points too (its vertices must be finite and inside the world limit,
 * checked here since only patches read them). */
static int bsp_q3_load_surfaces(bsp_q3_reader *r, bsp_q3_bsp *q)
{
    int st = bsp_q3_lump(r, BSP_Q3_LUMP_SURFACES, BSP_Q3_SURFACE_SIZE, sizeof *q->surfaces, &q->num_surfaces,
                         (void **)&q->surfaces);
    if (st != BSP_OK)
        return st;
    const unsigned char *p = r->d + r->ofs[BSP_Q3_LUMP_SURFACES];
    for (size_t i = 0; i < q->num_surfaces; i++, p += BSP_Q3_SURFACE_SIZE) {
        bsp_q3_surface *s = &q->surfaces[i];
        s->shader = bsp_get_i32(p);
        s->type = bsp_get_i32(p + 8);
        s->first_vert = bsp_get_i32(p + 12);
        s->num_verts = bsp_get_i32(p + 16);
        s->width = bsp_get_i32(p + 96);
        s->height = bsp_get_i32(p + 100);
        if (s->shader < 0 || (size_t)s->shader >= q->num_shaders)
            return bsp_fail(r->err, BSP_ERR_NODE, 0, "q3 bsp: surface %zu: shader %d out of range (%zu shaders)", i,
                            (int)s->shader, q->num_shaders);
        if (s->type != BSP_Q3_SURFACE_PATCH)
            continue;
        if (s->width < 3 || s->height < 3 || s->width > BSP_Q3_MAX_PATCH_SIZE || s->height > BSP_Q3_MAX_PATCH_SIZE ||
            s->width % 2 == 0 || s->height % 2 == 0)
            return bsp_fail(r->err, BSP_ERR_RANGE, 0,
                            "q3 bsp: surface %zu: patch of %d x %d control points (odd, 3..%d each way)", i,
                            (int)s->width, (int)s->height, BSP_Q3_MAX_PATCH_SIZE);
        if (s->num_verts != s->width * s->height)
            return bsp_fail(r->err, BSP_ERR_RANGE, 0, "q3 bsp: surface %zu: patch of %d x %d has %d vertices", i,
                            (int)s->width, (int)s->height, (int)s->num_verts);
        if (s->first_vert < 0 || (size_t)s->first_vert > q->num_verts ||
            (size_t)s->num_verts > q->num_verts - (size_t)s->first_vert)
            return bsp_fail(r->err, BSP_ERR_NODE, 0, "q3 bsp: surface %zu: vertices %d+%d out of range (%zu drawverts)",
                            i, (int)s->first_vert, (int)s->num_verts, q->num_verts);
        for (int32_t k = 0; k < s->num_verts; k++) {
            const float *v = q->verts[s->first_vert + k];
            for (int c = 0; c < 3; c++)
                if (!(fabsf(v[c]) <= (float)BSP_WORLD_LIMIT))
                    return bsp_fail(r->err, BSP_ERR_RANGE, 0,
                                    "q3 bsp: surface %zu: control point %d not finite or beyond +-%.9g", i, (int)k,
                                    BSP_WORLD_LIMIT);
        }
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
    /* a lump's length is an int32: at most 53,687,091 models of 40 bytes,
     * below BSP_MAP_MAX_ITEMS entities */
    const unsigned char *p = r->d + r->ofs[BSP_Q3_LUMP_MODELS];
    for (size_t i = 0; i < q->num_models; i++, p += BSP_Q3_MODEL_SIZE) {
        bsp_q3_model *m = &q->models[i];
        for (int k = 0; k < 3; k++) {
            m->mins[k] = bsp_get_f32(p + 4 * k);
            m->maxs[k] = bsp_get_f32(p + 12 + 4 * k);
            if (!isfinite(m->mins[k]) || !isfinite(m->maxs[k]))
                return bsp_fail(r->err, BSP_ERR_HULL, 0, "q3 bsp: model %zu: bounds not finite", i);
        }
        m->first_surface = bsp_get_i32(p + 24);
        m->num_surfaces = bsp_get_i32(p + 28);
        m->first_brush = bsp_get_i32(p + 32);
        m->num_brushes = bsp_get_i32(p + 36);
        if (m->first_surface < 0 || m->num_surfaces < 0 || (size_t)m->first_surface > q->num_surfaces ||
            (size_t)m->num_surfaces > q->num_surfaces - (size_t)m->first_surface)
            return bsp_fail(r->err, BSP_ERR_NODE, 0, "q3 bsp: model %zu: surfaces %d+%d out of range (%zu surfaces)", i,
                            (int)m->first_surface, (int)m->num_surfaces, q->num_surfaces);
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
    bsp_mem_free(q->verts);
    bsp_mem_free(q->surfaces);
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
    /* sides name planes and shaders; brushes name sides; surfaces name
     * shaders and vertices; models name brushes and surfaces */
    if (st != BSP_OK || (st = bsp_q3_load_shaders(&r, out)) != BSP_OK || (st = bsp_q3_load_planes(&r, out)) != BSP_OK ||
        (st = bsp_q3_load_sides(&r, out)) != BSP_OK || (st = bsp_q3_load_brushes(&r, out)) != BSP_OK ||
        (st = bsp_q3_load_verts(&r, out)) != BSP_OK || (st = bsp_q3_load_surfaces(&r, out)) != BSP_OK ||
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

/* Three points on the plane (n, dist) in qbsp's order: normalize(cross(p0 -
 * p1, p2 - p1)) is the normal, so the brush lies behind it as in Quake 3. */
static void bsp_q3_side_points(const double normal[3], double dist, double pts[3][3])
{
    double n[3] = {normal[0], normal[1], normal[2]};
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
        pts[1][k] = n[k] * dist;
        pts[0][k] = pts[1][k] + size * u[k];
        pts[2][k] = pts[1][k] + size * v[k];
    }
}

bsp_q3_options bsp_default_q3_options(void)
{
    bsp_q3_options o;
    o.patches = 1;
    o.patch_tolerance = 4.0f;
    return o;
}

/* ---- patches -------------------------------------------------------------------- */

/* A patch is a grid of 3x3 biquadratic Bezier pieces. Each piece is
 * sampled on a grid fine enough that its quadratic curves stay within
 * half the tolerance of their chords each way (a quadratic with control
 * points P0 P1 P2 sampled at steps of 1/n is off its chords by at most
 * |P0 - 2 P1 + P2| / (4 n^2)), and each grid cell is cut into two
 * triangles. This follows Quake 3's CM_GeneratePatchCollide (cm_patch.c):
 * subdivide until flat within a distance (16 units there), then facets;
 * Quake 3 adds border and bevel planes to each facet, here each facet
 * becomes a thin prism brush and the exact box expansion supplies the
 * bevels. */
#define BSP_Q3_PATCH_MAX_STEPS 32
/* Facets of one level at most (a crafted 129 x 129 patch at a fine
 * tolerance would ask for millions): about 190 MB of .map sides. */
#define BSP_Q3_MAX_FACETS (1u << 18)

static void bsp_q3_bezier3(const double a[3], const double b[3], const double c[3], double t, double out[3])
{
    double wa = (1 - t) * (1 - t), wb = 2 * t * (1 - t), wc = t * t;
    for (int k = 0; k < 3; k++)
        out[k] = wa * a[k] + wb * b[k] + wc * c[k];
}

static int bsp_q3_steps(const double a[3], const double b[3], const double c[3], double tol)
{
    double d[3] = {a[0] - 2 * b[0] + c[0], a[1] - 2 * b[1] + c[1], a[2] - 2 * b[2] + c[2]};
    double dev = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    double n = ceil(sqrt(dev / (4 * (tol / 2))));
    return n < 1 ? 1 : n > BSP_Q3_PATCH_MAX_STEPS ? BSP_Q3_PATCH_MAX_STEPS : (int)n;
}

size_t bsp_q3_patch_facets(const bsp_q3_bsp *q, size_t si, double tol, double (*tris)[3][3], size_t max)
{
    const bsp_q3_surface *s = &q->surfaces[si];
    size_t count = 0;
    int w = s->width;
    for (int pj = 0; pj + 2 < s->height; pj += 2)
        for (int pi = 0; pi + 2 < w; pi += 2) {
            double cp[3][3][3]; /* [row v][column u] */
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++)
                    for (int k = 0; k < 3; k++)
                        cp[r][c][k] = q->verts[s->first_vert + (pj + r) * w + pi + c][k];
            int nu = 1, nv = 1;
            for (int r = 0; r < 3; r++) {
                int a = bsp_q3_steps(cp[r][0], cp[r][1], cp[r][2], tol);
                int b = bsp_q3_steps(cp[0][r], cp[1][r], cp[2][r], tol);
                nu = a > nu ? a : nu;
                nv = b > nv ? b : nv;
            }
            double g[BSP_Q3_PATCH_MAX_STEPS + 1][BSP_Q3_PATCH_MAX_STEPS + 1][3];
            for (int i = 0; i <= nu; i++) {
                double row[3][3];
                for (int r = 0; r < 3; r++)
                    bsp_q3_bezier3(cp[r][0], cp[r][1], cp[r][2], (double)i / nu, row[r]);
                for (int j = 0; j <= nv; j++)
                    bsp_q3_bezier3(row[0], row[1], row[2], (double)j / nv, g[i][j]);
            }
            for (int i = 0; i < nu; i++)
                for (int j = 0; j < nv; j++) {
                    const double *t2[2][3] = {{g[i][j], g[i + 1][j], g[i + 1][j + 1]},
                                              {g[i][j], g[i + 1][j + 1], g[i][j + 1]}};
                    for (int t = 0; t < 2; t++, count++)
                        if (count < max)
                            for (int v = 0; v < 3; v++)
                                memcpy(tris[count][v], t2[t][v], sizeof tris[count][v]);
                }
        }
    return count;
}

/* The five planes (outward) of the prism of triangle t: its plane moved
 * BSP_Q3_PATCH_HALF_THICKNESS to either side, and through each edge the
 * plane square to it. Returns 0 for a triangle of (almost) no area. */
static int bsp_q3_facet_planes(const double t[3][3], double normals[5][3], double dists[5])
{
    double e1[3], e2[3], n[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = t[1][k] - t[0][k];
        e2[k] = t[2][k] - t[0][k];
    }
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len > 0.02)) /* twice the area: below 0.01 square units the facet is dropped */
        return 0;
    for (int k = 0; k < 3; k++)
        n[k] /= len;
    double d = n[0] * t[0][0] + n[1] * t[0][1] + n[2] * t[0][2];
    for (int k = 0; k < 3; k++) {
        normals[0][k] = n[k];
        normals[1][k] = -n[k];
    }
    dists[0] = d + BSP_Q3_PATCH_HALF_THICKNESS;
    dists[1] = -d + BSP_Q3_PATCH_HALF_THICKNESS;
    for (int e = 0; e < 3; e++) {
        const double *p = t[e], *qv = t[(e + 1) % 3];
        double ed[3] = {qv[0] - p[0], qv[1] - p[1], qv[2] - p[2]}, o[3];
        o[0] = ed[1] * n[2] - ed[2] * n[1];
        o[1] = ed[2] * n[0] - ed[0] * n[2];
        o[2] = ed[0] * n[1] - ed[1] * n[0];
        double ol = sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
        /* outward already: with n = e1 x e2, (edge x n) . (third corner - p)
         * = -|e1 x e2| / |edge|, below -5e-8 for a kept facet (len > 0.02,
         * edges under 4e5) and far beyond the rounding of these products */
        for (int k = 0; k < 3; k++)
            o[k] /= ol;
        memcpy(normals[2 + e], o, sizeof o);
        dists[2 + e] = o[0] * p[0] + o[1] * p[1] + o[2] * p[2];
    }
    return 1;
}

/* ---- the model ------------------------------------------------------------------- */

/* The .map brushes being assembled (grown as facets are added). */
typedef struct bsp_q3_map_out {
    bsp_map map;
    size_t max_brushes, max_sides;
} bsp_q3_map_out;

static bsp_map_side *bsp_q3_add_brush(bsp_q3_map_out *o, int entity, int line, int num_sides)
{
    if (bsp_mem_reserve((void **)&o->map.brushes, &o->max_brushes, (size_t)o->map.num_brushes + 1,
                        sizeof *o->map.brushes) != 0 ||
        bsp_mem_reserve((void **)&o->map.sides, &o->max_sides, (size_t)o->map.num_sides + (size_t)num_sides,
                        sizeof *o->map.sides) != 0)
        return NULL;
    bsp_map_brush *mb = &o->map.brushes[o->map.num_brushes++];
    mb->first_side = o->map.num_sides;
    mb->num_sides = num_sides;
    mb->entity = entity;
    mb->line = line;
    bsp_map_side *sides = &o->map.sides[o->map.num_sides];
    o->map.num_sides += num_sides;
    memset(sides, 0, (size_t)num_sides * sizeof *sides);
    return sides;
}

bsp_model *bsp_q3_bsp_model(const bsp_q3_bsp *q, const bsp_compile_options *opt, const bsp_q3_options *q3opt,
                            bsp_error *err)
{
    bsp_error_clear(err);
    if (!q || !q->models || q->num_models == 0) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "q3 bsp: no decoded file");
        return NULL;
    }
    bsp_compile_options defaults = bsp_default_compile_options();
    bsp_q3_options q3defaults = bsp_default_q3_options();
    if (!opt)
        opt = &defaults;
    if (!q3opt)
        q3opt = &q3defaults;
    if (bsp_compile_check_options(opt, err) != BSP_OK)
        return NULL;
    if (!(q3opt->patch_tolerance >= 0.01f && q3opt->patch_tolerance <= 64.0f)) {
        bsp_fail(err, BSP_ERR_RANGE, 0, "q3 options: patch_tolerance %.9g outside 0.01..64",
                 (double)q3opt->patch_tolerance);
        return NULL;
    }
    /* One .map entity per model: its colliding brushes, then its patches'
     * facets. A brush's "line" is the file's brush number + 1, a facet's 0. */
    bsp_q3_map_out o;
    memset(&o, 0, sizeof o);
    double (*tris)[3][3] = NULL;
    size_t max_tris = 0;
    bsp_model *model = NULL;
    size_t facets = 0;
    o.map.entities = bsp_mem_calloc(q->num_models, sizeof *o.map.entities);
    if (!o.map.entities)
        goto nomem;
    o.map.num_entities = (int)q->num_models;
    o.map.num_submodels = (int)q->num_models;
    for (size_t m = 0; m < q->num_models; m++) {
        bsp_map_entity *e = &o.map.entities[m];
        e->first_brush = o.map.num_brushes;
        e->submodel = (int)m;
        for (int32_t i = 0; i < q->models[m].num_brushes; i++) {
            int32_t bi = q->models[m].first_brush + i;
            const bsp_q3_brush *b = &q->brushes[bi];
            int cls = bsp_q3_contents_class(q->shaders[b->shader].content_flags);
            if (cls == BSP_CONTENTS_EMPTY)
                continue;
            if ((size_t)o.map.num_sides + (size_t)b->num_sides > BSP_MAP_MAX_ITEMS)
                goto toomany;
            bsp_map_side *sides = bsp_q3_add_brush(&o, (int)m, bi + 1, b->num_sides);
            if (!sides)
                goto nomem;
            for (int32_t k = 0; k < b->num_sides; k++) {
                const bsp_q3_plane *pl = &q->planes[q->sides[b->first_side + k].plane];
                const double n[3] = {pl->normal[0], pl->normal[1], pl->normal[2]};
                bsp_q3_side_points(n, pl->dist, sides[k].points);
                strcpy(sides[k].texture, bsp_q3_class_texture(cls));
                sides[k].line = bi + 1;
            }
        }
        for (int32_t i = 0; q3opt->patches && i < q->models[m].num_surfaces; i++) {
            size_t si = (size_t)(q->models[m].first_surface + i);
            const bsp_q3_surface *sf = &q->surfaces[si];
            int cls = bsp_q3_contents_class(q->shaders[sf->shader].content_flags);
            if (sf->type != BSP_Q3_SURFACE_PATCH || cls == BSP_CONTENTS_EMPTY)
                continue;
            size_t nt = bsp_q3_patch_facets(q, si, q3opt->patch_tolerance, tris, max_tris);
            facets += nt;
            if (facets > BSP_Q3_MAX_FACETS) {
                bsp_fail(err, BSP_ERR_RANGE, 0,
                         "q3 bsp: surface %zu: patches make more than %u facets at tolerance %.9g (raise it)", si,
                         BSP_Q3_MAX_FACETS, (double)q3opt->patch_tolerance);
                goto done;
            }
            if (nt > max_tris) {
                if (bsp_mem_reserve((void **)&tris, &max_tris, nt, sizeof *tris) != 0)
                    goto nomem;
                bsp_q3_patch_facets(q, si, q3opt->patch_tolerance, tris, max_tris);
            }
            for (size_t t = 0; t < nt; t++) {
                double normals[5][3], dists[5];
                if (!bsp_q3_facet_planes((const double(*)[3])tris[t], normals, dists))
                    continue;
                if ((size_t)o.map.num_sides + 5 > BSP_MAP_MAX_ITEMS)
                    goto toomany;
                bsp_map_side *sides = bsp_q3_add_brush(&o, (int)m, 0, 5);
                if (!sides)
                    goto nomem;
                for (int k = 0; k < 5; k++) {
                    bsp_q3_side_points(normals[k], dists[k], sides[k].points);
                    strcpy(sides[k].texture, bsp_q3_class_texture(cls));
                }
            }
        }
        e->num_brushes = o.map.num_brushes - e->first_brush;
    }
    bsp_compiled c;
    if (bsp_compile_trees(&o.map, opt, &c, err) == BSP_OK) {
        model = bsp_compiled_model(&c, err);
        bsp_compiled_free(&c);
    }
    goto done;
toomany:
    bsp_fail(err, BSP_ERR_RANGE, 0, "q3 bsp: more than %d brush sides with patches' facets", BSP_MAP_MAX_ITEMS);
    goto done;
nomem:
    bsp_fail(err, BSP_ERR_NOMEM, 0, "q3 bsp: out of memory for %d brushes", o.map.num_brushes);
done:
    bsp_mem_free(o.map.entities);
    bsp_mem_free(o.map.brushes);
    bsp_mem_free(o.map.sides);
    bsp_mem_free(tris);
    return model;
}

bsp_model *bsp_model_from_q3_bsp(const void *bytes, size_t len, const bsp_compile_options *opt,
                                 const bsp_q3_options *q3opt, bsp_error *err)
{
    bsp_q3_bsp q;
    if (bsp_q3_bsp_read(bytes, len, &q, err) != BSP_OK)
        return NULL;
    bsp_model *m = bsp_q3_bsp_model(&q, opt, q3opt, err);
    bsp_q3_bsp_free(&q);
    return m;
}
