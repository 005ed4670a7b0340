/* Quake-family .bsp files as collision models: BSP29 (id's bspfile.h),
 * BSP2 and 2PSB (the large-map formats of ericw-tools and RMQ, read as
 * QuakeSpasm's Mod_LoadNodes_L1/_L2 do) and Half-Life's BSP30.
 *
 * A Quake .bsp already holds what a bsphull model is: the point hull as
 * nodes over leaves (leaf contents) and each box hull as a clipnode tree,
 * per model, all indexing one plane lump. The reader decodes the five
 * lumps collision needs, one function per lump as ioquake3's CMod_Load*,
 * and checks every offset, length, count and index there: the Quake
 * engine's loader checks few of them, which is how a crafted level crashes
 * a server. The trees are then handed to bsp_model_build, so every query,
 * the world and the demo run on an imported level unchanged. */
#include "quake_bsp.h"

#include "bytes.h"
#include "mem.h"

#include <math.h>
#include <string.h>

/* ---- formats ------------------------------------------------------------------ */

typedef struct bsp_quake_layout {
    int format;
    const char *name;
    size_t node_size, clipnode_size, leaf_size;
    int wide; /* 32-bit children (BSP2, 2PSB) */
} bsp_quake_layout;

/* Record sizes: BSP29/30 dnode_t 24, dclipnode_t 8, dleaf_t 28 (shorts);
 * BSP2 44, 12, 44 (ints, float bounds); 2PSB 32, 12, 32 (ints, short bounds). */
static const bsp_quake_layout bsp_quake_layouts[] = {
    {BSP_QUAKE_BSP29, "BSP29", 24, 8, 28, 0},
    {BSP_QUAKE_BSP30, "BSP30", 24, 8, 28, 0},
    {BSP_QUAKE_BSP2, "BSP2", 44, 12, 44, 1},
    {BSP_QUAKE_2PSB, "2PSB", 32, 12, 32, 1},
};

#define BSP_QUAKE_PLANE_SIZE 20
#define BSP_QUAKE_MODEL_SIZE 64

static const char *const bsp_quake_lump_names[BSP_QUAKE_NUM_LUMPS] = {
    "entities", "planes",   "textures", "vertexes",     "visibility", "nodes", "texinfo", "faces",
    "lighting", "clipnodes", "leafs",   "marksurfaces", "edges",      "surfedges", "models",
};

static const bsp_quake_layout *bsp_quake_layout_of(const unsigned char *d, size_t len)
{
    if (len < 4)
        return NULL;
    int f = 0;
    if (memcmp(d, "BSP2", 4) == 0)
        f = BSP_QUAKE_BSP2;
    else if (memcmp(d, "2PSB", 4) == 0)
        f = BSP_QUAKE_2PSB;
    else if (bsp_get_i32(d) == 29)
        f = BSP_QUAKE_BSP29;
    else if (bsp_get_i32(d) == 30)
        f = BSP_QUAKE_BSP30;
    for (size_t i = 0; i < sizeof bsp_quake_layouts / sizeof bsp_quake_layouts[0]; i++)
        if (bsp_quake_layouts[i].format == f)
            return &bsp_quake_layouts[i];
    return NULL;
}

const char *bsp_quake_format_name(int format)
{
    for (size_t i = 0; i < sizeof bsp_quake_layouts / sizeof bsp_quake_layouts[0]; i++)
        if (bsp_quake_layouts[i].format == format)
            return bsp_quake_layouts[i].name;
    return "unknown";
}

int bsp_quake_bsp_detect(const void *bytes, size_t len)
{
    return bytes && bsp_quake_layout_of(bytes, len) != NULL;
}

/* Hull boxes: Quake's are fixed by the engine (hull 1 player, hull 2
 * shambler; Mod_LoadClipnodes in id's model.c); Half-Life's four are those
 * of its compilers and engine (hull 1 standing, 2 large, 3 crouching). */
static const float bsp_quake_boxes[2][BSP_QUAKE_MAX_HULLS][2][3] = {
    {{{0, 0, 0}, {0, 0, 0}},
     {{-16, -16, -24}, {16, 16, 32}},
     {{-32, -32, -24}, {32, 32, 64}},
     {{0, 0, 0}, {0, 0, 0}}},
    {{{0, 0, 0}, {0, 0, 0}},
     {{-16, -16, -36}, {16, 16, 36}},
     {{-32, -32, -32}, {32, 32, 32}},
     {{-16, -16, -18}, {16, 16, 18}}},
};

/* ---- lumps ---------------------------------------------------------------------- */

typedef struct bsp_quake_reader {
    const unsigned char *d;
    size_t len;
    const bsp_quake_layout *layout;
    size_t ofs[BSP_QUAKE_NUM_LUMPS], size[BSP_QUAKE_NUM_LUMPS];
    bsp_error *err;
} bsp_quake_reader;

static int bsp_quake_read_header(bsp_quake_reader *r)
{
    if (r->len < 4)
        return bsp_fail(r->err, BSP_ERR_TRUNCATED, 0, "bsp: %zu bytes, shorter than the 4-byte version", r->len);
    r->layout = bsp_quake_layout_of(r->d, r->len);
    if (!r->layout) {
        if (memcmp(r->d, "IBSP", 4) == 0 || memcmp(r->d, "RBSP", 4) == 0)
            return bsp_fail(r->err, BSP_ERR_VERSION, 0,
                            "bsp: magic '%.4s' is an id Tech 2/3 BSP, not a Quake 1 or Half-Life one", r->d);
        return bsp_fail(r->err, BSP_ERR_MAGIC, 0,
                        "bsp: version %d (bytes %02x %02x %02x %02x) is none of 29, 30, 'BSP2', '2PSB'",
                        (int)bsp_get_i32(r->d), r->d[0], r->d[1], r->d[2], r->d[3]);
    }
    if (r->len < BSP_QUAKE_HEADER_SIZE)
        return bsp_fail(r->err, BSP_ERR_TRUNCATED, 0, "bsp: %zu bytes, shorter than the %d-byte %s header", r->len,
                        BSP_QUAKE_HEADER_SIZE, r->layout->name);
    for (int i = 0; i < BSP_QUAKE_NUM_LUMPS; i++) {
        int32_t ofs = bsp_get_i32(r->d + 4 + 8 * i), size = bsp_get_i32(r->d + 8 + 8 * i);
        if (ofs < 0 || size < 0)
            return bsp_fail(r->err, BSP_ERR_HEADER, 0, "bsp: lump %d (%s): negative offset %d or length %d", i,
                            bsp_quake_lump_names[i], (int)ofs, (int)size);
        if ((size_t)ofs > r->len || (size_t)size > r->len - (size_t)ofs)
            return bsp_fail(r->err, BSP_ERR_TRUNCATED, 0,
                            "bsp: lump %d (%s): offset %d + length %d beyond the file's %zu bytes", i,
                            bsp_quake_lump_names[i], (int)ofs, (int)size, r->len);
        r->ofs[i] = (size_t)ofs;
        r->size[i] = (size_t)size;
    }
    return BSP_OK;
}

/* Count of whole records in lump i, or an error when its length is not a
 * multiple of the record size. */
static int bsp_quake_lump_count(bsp_quake_reader *r, int i, size_t elem, size_t *count)
{
    if (r->size[i] % elem != 0)
        return bsp_fail(r->err, BSP_ERR_HEADER, 0, "bsp: lump %d (%s): length %zu is not a multiple of %zu-byte records",
                        i, bsp_quake_lump_names[i], r->size[i], elem);
    *count = r->size[i] / elem;
    return BSP_OK;
}

static int bsp_quake_finite3(const float v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

static int bsp_quake_load_planes(bsp_quake_reader *r, bsp_quake_bsp *q)
{
    int st = bsp_quake_lump_count(r, BSP_QUAKE_LUMP_PLANES, BSP_QUAKE_PLANE_SIZE, &q->num_planes);
    if (st != BSP_OK)
        return st;
    q->planes = bsp_mem_array(q->num_planes, sizeof *q->planes);
    if (!q->planes)
        return bsp_fail(r->err, BSP_ERR_NOMEM, 0, "bsp: out of memory for %zu planes", q->num_planes);
    const unsigned char *p = r->d + r->ofs[BSP_QUAKE_LUMP_PLANES];
    for (size_t i = 0; i < q->num_planes; i++, p += BSP_QUAKE_PLANE_SIZE) {
        bsp_quake_plane *pl = &q->planes[i];
        for (int k = 0; k < 3; k++)
            pl->normal[k] = bsp_get_f32(p + 4 * k);
        pl->dist = bsp_get_f32(p + 12);
        pl->type = bsp_get_i32(p + 16);
        if (!bsp_quake_finite3(pl->normal) || !isfinite(pl->dist))
            return bsp_fail(r->err, BSP_ERR_PLANE, 0, "bsp: plane %zu: normal or distance not finite", i);
        double n2 = (double)pl->normal[0] * pl->normal[0] + (double)pl->normal[1] * pl->normal[1] +
                    (double)pl->normal[2] * pl->normal[2];
        if (fabs(sqrt(n2) - 1.0) >= BSP_UNIT_TOLERANCE)
            return bsp_fail(r->err, BSP_ERR_PLANE, 0, "bsp: plane %zu: normal length %.9g is not 1", i, sqrt(n2));
    }
    return BSP_OK;
}

/* A child as stored. BSP29/30 store shorts; QuakeSpasm reads them unsigned
 * (Mod_LoadNodes_S, Mod_LoadClipnodes), which lets a level have up to 65520
 * nodes or clipnodes: a node child u < count is a node, else leaf 65535 - u;
 * a clipnode child u < count is a clipnode, else contents u - 65536. BSP2
 * and 2PSB store signed ints: >= 0 a node, < 0 leaf -(c + 1) / contents. */
static int32_t bsp_quake_child(const bsp_quake_reader *r, const unsigned char *p, size_t count, int clip)
{
    if (r->layout->wide)
        return bsp_get_i32(p);
    uint32_t u = (uint32_t)p[0] | (uint32_t)p[1] << 8;
    if (u < count)
        return (int32_t)u;
    return clip ? (int32_t)u - 65536 : -(int32_t)(65535 - u) - 1;
}

static int bsp_quake_load_nodes(bsp_quake_reader *r, bsp_quake_bsp *q)
{
    int st = bsp_quake_lump_count(r, BSP_QUAKE_LUMP_NODES, r->layout->node_size, &q->num_nodes);
    if (st != BSP_OK)
        return st;
    q->nodes = bsp_mem_array(q->num_nodes, sizeof *q->nodes);
    if (!q->nodes)
        return bsp_fail(r->err, BSP_ERR_NOMEM, 0, "bsp: out of memory for %zu nodes", q->num_nodes);
    const unsigned char *p = r->d + r->ofs[BSP_QUAKE_LUMP_NODES];
    size_t cw = r->layout->wide ? 4 : 2;
    for (size_t i = 0; i < q->num_nodes; i++, p += r->layout->node_size) {
        bsp_quake_node *n = &q->nodes[i];
        n->plane = bsp_get_i32(p);
        if (n->plane < 0 || (size_t)n->plane >= q->num_planes)
            return bsp_fail(r->err, BSP_ERR_NODE, 0, "bsp: node %zu: plane %d out of range (%zu planes)", i,
                            (int)n->plane, q->num_planes);
        for (int c = 0; c < 2; c++) {
            int32_t v = bsp_quake_child(r, p + 4 + cw * (size_t)c, q->num_nodes, 0);
            n->child[c] = v;
            if (v >= 0 && (size_t)v >= q->num_nodes)
                return bsp_fail(r->err, BSP_ERR_NODE, 0, "bsp: node %zu: child %d is node %d, out of range (%zu nodes)",
                                i, c, (int)v, q->num_nodes);
            if (v < 0 && (size_t)(-(int64_t)v - 1) >= q->num_leaves)
                return bsp_fail(r->err, BSP_ERR_NODE, 0, "bsp: node %zu: child %d is leaf %lld, out of range (%zu leafs)",
                                i, c, (long long)(-(int64_t)v - 1), q->num_leaves);
        }
    }
    return BSP_OK;
}

/* Quake contents a leaf may hold; the currents count as water, as the
 * engine's SV_PointContents reads them. */
static int bsp_quake_leaf_contents(int32_t c, int *out)
{
    if (c <= BSP_CONTENTS_EMPTY && c >= BSP_CONTENTS_SKY) {
        *out = c;
        return 1;
    }
    if (c <= BSP_QUAKE_CONTENTS_CURRENT_0 && c >= BSP_QUAKE_CONTENTS_CURRENT_DOWN) {
        *out = BSP_CONTENTS_WATER;
        return 1;
    }
    return 0;
}

static int bsp_quake_load_leaves(bsp_quake_reader *r, bsp_quake_bsp *q)
{
    int st = bsp_quake_lump_count(r, BSP_QUAKE_LUMP_LEAFS, r->layout->leaf_size, &q->num_leaves);
    if (st != BSP_OK)
        return st;
    q->leaf_contents = bsp_mem_array(q->num_leaves, sizeof *q->leaf_contents);
    if (!q->leaf_contents)
        return bsp_fail(r->err, BSP_ERR_NOMEM, 0, "bsp: out of memory for %zu leafs", q->num_leaves);
    const unsigned char *p = r->d + r->ofs[BSP_QUAKE_LUMP_LEAFS];
    for (size_t i = 0; i < q->num_leaves; i++, p += r->layout->leaf_size) {
        int32_t c = bsp_get_i32(p);
        int mapped;
        if (!bsp_quake_leaf_contents(c, &mapped))
            return bsp_fail(r->err, BSP_ERR_CONTENTS, 0, "bsp: leaf %zu: contents %d is not a point-hull contents", i,
                            (int)c);
        q->leaf_contents[i] = c;
    }
    return BSP_OK;
}

/* Whether a negative clipnode child (a leaf) holds contents a clipnode
 * leaf may: Quake's -1..-14 (CLIP and ORIGIN included; qbsp writes only
 * EMPTY and SOLID there). Callers pass children below zero only. */
static int bsp_quake_clip_contents_valid(int32_t c)
{
    return c >= BSP_QUAKE_CONTENTS_CURRENT_DOWN;
}

static int bsp_quake_load_clipnodes(bsp_quake_reader *r, bsp_quake_bsp *q)
{
    int st = bsp_quake_lump_count(r, BSP_QUAKE_LUMP_CLIPNODES, r->layout->clipnode_size, &q->num_clipnodes);
    if (st != BSP_OK)
        return st;
    q->clipnodes = bsp_mem_array(q->num_clipnodes, sizeof *q->clipnodes);
    if (!q->clipnodes)
        return bsp_fail(r->err, BSP_ERR_NOMEM, 0, "bsp: out of memory for %zu clipnodes", q->num_clipnodes);
    const unsigned char *p = r->d + r->ofs[BSP_QUAKE_LUMP_CLIPNODES];
    size_t cw = r->layout->wide ? 4 : 2;
    for (size_t i = 0; i < q->num_clipnodes; i++, p += r->layout->clipnode_size) {
        bsp_quake_clipnode *n = &q->clipnodes[i];
        n->plane = bsp_get_i32(p);
        if (n->plane < 0 || (size_t)n->plane >= q->num_planes)
            return bsp_fail(r->err, BSP_ERR_NODE, 0, "bsp: clipnode %zu: plane %d out of range (%zu planes)", i,
                            (int)n->plane, q->num_planes);
        for (int c = 0; c < 2; c++) {
            int32_t v = bsp_quake_child(r, p + 4 + cw * (size_t)c, q->num_clipnodes, 1);
            n->child[c] = v;
            if (v >= 0 && (size_t)v >= q->num_clipnodes)
                return bsp_fail(r->err, BSP_ERR_NODE, 0,
                                "bsp: clipnode %zu: child %d is clipnode %d, out of range (%zu clipnodes)", i, c,
                                (int)v, q->num_clipnodes);
            if (v < 0 && !bsp_quake_clip_contents_valid(v))
                return bsp_fail(r->err, BSP_ERR_CONTENTS, 0, "bsp: clipnode %zu: child %d is contents %d, not a Quake contents",
                                i, c, (int)v);
        }
    }
    return BSP_OK;
}

static int bsp_quake_load_models(bsp_quake_reader *r, bsp_quake_bsp *q)
{
    int st = bsp_quake_lump_count(r, BSP_QUAKE_LUMP_MODELS, BSP_QUAKE_MODEL_SIZE, &q->num_models);
    if (st != BSP_OK)
        return st;
    if (q->num_models == 0)
        return bsp_fail(r->err, BSP_ERR_HEADER, 0, "bsp: lump %d (models) is empty: no world model",
                        BSP_QUAKE_LUMP_MODELS);
    /* a lump's length is an int32: at most 33,554,431 models of 64 bytes,
     * so models * BSP_QUAKE_MAX_HULLS hull slots fit an int32 */
    q->models = bsp_mem_array(q->num_models, sizeof *q->models);
    if (!q->models)
        return bsp_fail(r->err, BSP_ERR_NOMEM, 0, "bsp: out of memory for %zu models", q->num_models);
    const unsigned char *p = r->d + r->ofs[BSP_QUAKE_LUMP_MODELS];
    for (size_t i = 0; i < q->num_models; i++, p += BSP_QUAKE_MODEL_SIZE) {
        bsp_quake_model *m = &q->models[i];
        for (int k = 0; k < 3; k++) {
            m->mins[k] = bsp_get_f32(p + 4 * k);
            m->maxs[k] = bsp_get_f32(p + 12 + 4 * k);
            m->origin[k] = bsp_get_f32(p + 24 + 4 * k);
        }
        for (int h = 0; h < BSP_QUAKE_MAX_HULLS; h++)
            m->headnode[h] = bsp_get_i32(p + 36 + 4 * h);
        if (!bsp_quake_finite3(m->mins) || !bsp_quake_finite3(m->maxs) || !bsp_quake_finite3(m->origin))
            return bsp_fail(r->err, BSP_ERR_HULL, 0, "bsp: model %zu: bounds or origin not finite", i);
        for (int k = 0; k < 3; k++)
            if (m->mins[k] > m->maxs[k])
                return bsp_fail(r->err, BSP_ERR_HULL, 0, "bsp: model %zu: mins[%d] %.9g > maxs[%d] %.9g", i, k,
                                (double)m->mins[k], k, (double)m->maxs[k]);
        int32_t h0 = m->headnode[0];
        if (h0 >= 0 && (size_t)h0 >= q->num_nodes)
            return bsp_fail(r->err, BSP_ERR_HULL, 0, "bsp: model %zu: hull 0 head node %d out of range (%zu nodes)", i,
                            (int)h0, q->num_nodes);
        if (h0 < 0 && (size_t)(-(int64_t)h0 - 1) >= q->num_leaves)
            return bsp_fail(r->err, BSP_ERR_HULL, 0, "bsp: model %zu: hull 0 head is leaf %lld, out of range (%zu leafs)",
                            i, (long long)(-(int64_t)h0 - 1), q->num_leaves);
        for (int h = 1; h < q->num_hulls; h++) {
            int32_t v = m->headnode[h];
            if (v >= 0 && (size_t)v >= q->num_clipnodes)
                return bsp_fail(r->err, BSP_ERR_HULL, 0,
                                "bsp: model %zu: hull %d head clipnode %d out of range (%zu clipnodes)", i, h, (int)v,
                                q->num_clipnodes);
            if (v < 0 && !bsp_quake_clip_contents_valid(v))
                return bsp_fail(r->err, BSP_ERR_HULL, 0, "bsp: model %zu: hull %d head is contents %d, not a Quake contents",
                                i, h, (int)v);
        }
    }
    return BSP_OK;
}

void bsp_quake_bsp_free(bsp_quake_bsp *q)
{
    if (!q)
        return;
    bsp_mem_free(q->planes);
    bsp_mem_free(q->nodes);
    bsp_mem_free(q->leaf_contents);
    bsp_mem_free(q->clipnodes);
    bsp_mem_free(q->models);
    memset(q, 0, sizeof *q);
}

int bsp_quake_bsp_read(const void *bytes, size_t len, bsp_quake_bsp *out, bsp_error *err)
{
    bsp_error_clear(err);
    if (!out)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "bsp: output is NULL");
    memset(out, 0, sizeof *out);
    if (!bytes && len > 0)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "bsp: data is NULL with length %zu", len);
    bsp_quake_reader r;
    memset(&r, 0, sizeof r);
    r.d = bytes;
    r.len = bytes ? len : 0;
    r.err = err;
    int st = bsp_quake_read_header(&r);
    if (st != BSP_OK)
        return st;
    out->format = r.layout->format;
    out->num_hulls = out->format == BSP_QUAKE_BSP30 ? 4 : 3;
    int hl = out->format == BSP_QUAKE_BSP30;
    for (int h = 0; h < BSP_QUAKE_MAX_HULLS; h++)
        for (int k = 0; k < 3; k++) {
            out->hull_mins[h][k] = bsp_quake_boxes[hl][h][0][k];
            out->hull_maxs[h][k] = bsp_quake_boxes[hl][h][1][k];
        }
    /* leaves before nodes: a node child names a leaf */
    if ((st = bsp_quake_load_planes(&r, out)) != BSP_OK || (st = bsp_quake_load_leaves(&r, out)) != BSP_OK ||
        (st = bsp_quake_load_nodes(&r, out)) != BSP_OK || (st = bsp_quake_load_clipnodes(&r, out)) != BSP_OK ||
        (st = bsp_quake_load_models(&r, out)) != BSP_OK) {
        bsp_quake_bsp_free(out);
        return st;
    }
    return BSP_OK;
}

/* ---- model -------------------------------------------------------------------- */

/* One pending child while copying a tree: the source index to copy into
 * slot `side` of output node `parent` (-1: the root), at depth `depth`. */
typedef struct bsp_quake_item {
    int32_t src;
    int32_t parent;
    int32_t side;
    uint32_t depth;
} bsp_quake_item;

typedef struct bsp_quake_copy {
    const bsp_quake_bsp *q;
    bsp_cnode *nodes; /* every hull's copy, one after another */
    size_t num_nodes, max_nodes, limit;
    bsp_quake_item *stack;
    size_t max_stack;
    bsp_error *err;
} bsp_quake_copy;

/* bsphull contents of a Quake leaf reached in hull h: the point hull keeps
 * the leaf's contents; in a box hull only SOLID blocks, as in the engine's
 * SV_RecursiveHullCheck, where any other contents is open. */
static int32_t bsp_quake_hull_contents(const bsp_quake_bsp *q, int hull, int32_t child)
{
    if (hull == 0) {
        int c = BSP_CONTENTS_SOLID;
        bsp_quake_leaf_contents(q->leaf_contents[-(int64_t)child - 1], &c);
        return c;
    }
    return child == BSP_CONTENTS_SOLID ? BSP_CONTENTS_SOLID : BSP_CONTENTS_EMPTY;
}

/* Copies the tree under `head` of hull h of model `sub` into c->nodes from
 * c->num_nodes on, as a tree: a node reached twice is copied twice. Sets
 * *root (the first copied node's index relative to the hull's start, or
 * the contents). */
static int bsp_quake_copy_tree(bsp_quake_copy *c, size_t sub, int hull, int32_t head, int32_t *root)
{
    const bsp_quake_bsp *q = c->q;
    size_t start = c->num_nodes, top = 0;
    if (head < 0) {
        *root = bsp_quake_hull_contents(q, hull, head);
        return BSP_OK;
    }
    *root = 0;
    c->stack[top++] = (bsp_quake_item){head, -1, 0, 1};
    while (top > 0) {
        bsp_quake_item it = c->stack[--top];
        int32_t value;
        if (it.src < 0) {
            value = bsp_quake_hull_contents(q, hull, it.src);
        } else {
            if (it.depth > BSP_MAX_DEPTH)
                return bsp_fail(c->err, BSP_ERR_DEPTH, 0,
                                "bsp: model %zu hull %d: tree deeper than BSP_MAX_DEPTH (%d) at %s %d (or a cycle)", sub,
                                hull, BSP_MAX_DEPTH, hull == 0 ? "node" : "clipnode", (int)it.src);
            if (c->num_nodes >= c->limit)
                return bsp_fail(c->err, BSP_ERR_NODE, 0,
                                "bsp: model %zu hull %d: trees reach more than %zu nodes (nodes shared by many parents)",
                                sub, hull, c->limit);
            if (bsp_mem_reserve((void **)&c->nodes, &c->max_nodes, c->num_nodes + 1, sizeof *c->nodes) != 0)
                return bsp_fail(c->err, BSP_ERR_NOMEM, 0, "bsp: out of memory copying model %zu hull %d", sub, hull);
            value = (int32_t)(c->num_nodes - start);
            const int32_t *child = hull == 0 ? q->nodes[it.src].child : q->clipnodes[it.src].child;
            bsp_cnode *n = &c->nodes[c->num_nodes++];
            n->plane = hull == 0 ? q->nodes[it.src].plane : q->clipnodes[it.src].plane;
            n->child[0] = n->child[1] = 0;
            if (top + 2 > c->max_stack &&
                bsp_mem_reserve((void **)&c->stack, &c->max_stack, top + 2, sizeof *c->stack) != 0)
                return bsp_fail(c->err, BSP_ERR_NOMEM, 0, "bsp: out of memory copying model %zu hull %d", sub, hull);
            for (int s = 1; s >= 0; s--)
                c->stack[top++] = (bsp_quake_item){child[s], value, s, it.depth + 1};
        }
        if (it.parent >= 0)
            c->nodes[start + (size_t)it.parent].child[it.side] = value;
        else
            *root = value;
    }
    return BSP_OK;
}

bsp_model *bsp_quake_bsp_model(const bsp_quake_bsp *q, bsp_error *err)
{
    bsp_error_clear(err);
    if (!q || !q->models || q->num_models == 0 || q->num_hulls < 1 || q->num_hulls > BSP_QUAKE_MAX_HULLS) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "bsp: no decoded file");
        return NULL;
    }
    size_t nh = (size_t)q->num_hulls, slots = q->num_models * nh;
    bsp_quake_copy c;
    memset(&c, 0, sizeof c);
    c.q = q;
    c.err = err;
    /* A file written by a compiler reaches each node from one root; allow
     * some sharing, but not the exponential blow-up of a crafted DAG. */
    c.limit = 2 * (q->num_nodes + q->num_clipnodes) + 4096;
    bsp_dplane *planes = bsp_mem_array(q->num_planes, sizeof *planes);
    bsp_build_hull *hulls = bsp_mem_calloc(slots, sizeof *hulls);
    size_t *first = bsp_mem_array(slots, sizeof *first);
    bsp_submodel *subs = bsp_mem_calloc(q->num_models, sizeof *subs);
    bsp_model *m = NULL;
    int st = BSP_OK;
    if (!planes || !hulls || !first || !subs || bsp_mem_reserve((void **)&c.stack, &c.max_stack, 64, sizeof *c.stack)) {
        bsp_fail(err, BSP_ERR_NOMEM, 0, "bsp: out of memory for %zu models", q->num_models);
        goto done;
    }
    for (size_t i = 0; i < q->num_planes; i++) {
        for (int k = 0; k < 3; k++)
            planes[i].normal[k] = q->planes[i].normal[k];
        planes[i].dist = q->planes[i].dist;
    }
    for (size_t s = 0; s < q->num_models && st == BSP_OK; s++) {
        memcpy(subs[s].mins, q->models[s].mins, sizeof subs[s].mins);
        memcpy(subs[s].maxs, q->models[s].maxs, sizeof subs[s].maxs);
        /* dmodel_t's origin: where a compiler that honours origin brushes
         * (hipnotic's rotating entities) put the model's own frame; zero
         * otherwise, as bsp_submodel.origin is without an origin brush. */
        memcpy(subs[s].origin, q->models[s].origin, sizeof subs[s].origin);
        for (size_t h = 0; h < nh && st == BSP_OK; h++) {
            bsp_build_hull *bh = &hulls[s * nh + h];
            first[s * nh + h] = c.num_nodes;
            st = bsp_quake_copy_tree(&c, s, (int)h, q->models[s].headnode[h], &bh->root);
            bh->num_nodes = c.num_nodes - first[s * nh + h];
            memcpy(bh->mins, q->hull_mins[h], sizeof bh->mins);
            memcpy(bh->maxs, q->hull_maxs[h], sizeof bh->maxs);
        }
    }
    if (st != BSP_OK)
        goto done;
    for (size_t k = 0; k < slots; k++)
        hulls[k].nodes = c.nodes ? c.nodes + first[k] : NULL;
    bsp_build_input in;
    memset(&in, 0, sizeof in);
    in.planes = planes;
    in.num_planes = q->num_planes;
    in.num_submodels = (int)q->num_models;
    in.num_hulls = (int)nh;
    in.hulls = hulls;
    in.submodels = subs;
    m = bsp_model_build(&in, err);
done:
    bsp_mem_free(planes);
    bsp_mem_free(hulls);
    bsp_mem_free(first);
    bsp_mem_free(subs);
    bsp_mem_free(c.nodes);
    bsp_mem_free(c.stack);
    return m;
}

bsp_model *bsp_model_from_quake_bsp(const void *bytes, size_t len, bsp_error *err)
{
    bsp_quake_bsp q;
    if (bsp_quake_bsp_read(bytes, len, &q, err) != BSP_OK)
        return NULL;
    bsp_model *m = bsp_quake_bsp_model(&q, err);
    bsp_quake_bsp_free(&q);
    return m;
}
