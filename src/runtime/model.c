/* The run-time model: flattening compile-time trees into the shared flat
 * arrays, and the validated .bsph file.
 *
 * Every model, built or loaded, passes the same validator
 * (bsp_model_validate), so the query side may rely on its invariants:
 * indices in range, child > parent (a walk down always terminates, FAQ
 * 1.23's loop needs no visited marks), each hull's nodes a contiguous tree
 * owned by that hull alone, stored depth equal to the real one (it sizes
 * the sweeps' explicit stacks) and at most BSP_MAX_DEPTH, unit normals with
 * axial planes along +axis.
 */
/* realpath (saving through a symbolic link) is an XSI interface */
#define _XOPEN_SOURCE 700
#include "model.h"

#include "bytes.h"

#include "mem.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- small helpers ---------------------------------------------------------- */

static int bsp_contents_valid(int32_t c)
{
    return c <= BSP_CONTENTS_EMPTY && c >= BSP_CONTENTS_SKY;
}

/* a += b, -1 on overflow. */
static int bsp_size_add(size_t *a, size_t b)
{
    if (*a > SIZE_MAX - b)
        return -1;
    *a += b;
    return 0;
}

static int bsp_size_mul(size_t a, size_t b, size_t *out)
{
    if (b != 0 && a > SIZE_MAX / b)
        return -1;
    *out = a * b;
    return 0;
}

/* Rounds *a up to a multiple of align (a power of two), -1 on overflow. */
static int bsp_size_align(size_t *a, size_t align)
{
    size_t r = *a & (align - 1);
    return r ? bsp_size_add(a, align - r) : 0;
}

/* Places count * elem bytes at the next multiple of align after *off. */
static int bsp_size_take(size_t *off, size_t count, size_t elem, size_t align, size_t *at)
{
    size_t bytes;
    if (bsp_size_align(off, align) || bsp_size_mul(count, elem, &bytes))
        return -1;
    *at = *off;
    return bsp_size_add(off, bytes);
}

static int bsp_box_valid(const float mins[3], const float maxs[3])
{
    return bsp_finite3(mins) && bsp_finite3(maxs) && mins[0] <= maxs[0] && mins[1] <= maxs[1] &&
           mins[2] <= maxs[2];
}

/* The type an exact +axis normal has, BSP_PLANE_ANY otherwise; -1 for an
 * exact -axis normal, which no model may hold. */
static int bsp_plane_type_of(const float n[3])
{
    for (int axis = 0; axis < 3; axis++) {
        if (n[(axis + 1) % 3] == 0.0f && n[(axis + 2) % 3] == 0.0f) {
            if (n[axis] == 1.0f)
                return axis;
            if (n[axis] == -1.0f)
                return -1;
        }
    }
    return BSP_PLANE_ANY;
}

/* ---- the single allocation ---------------------------------------------------- */

#define BSP_QNODE_ALIGN 64

/* The element counts of a model's arrays. */
typedef struct bsp_model_counts {
    size_t planes, nodes, submodels, hulls; /* hulls per submodel */
    size_t entities, pairs, string_bytes, faces, face_vertices;
} bsp_model_counts;

typedef struct bsp_model_layout {
    size_t planes, plane_types, nodes, hulls, submodels, grids, cells, cells_per_grid, qnodes, total;
    size_t entities, pairs, strings, faces, face_vertices;
} bsp_model_layout;

/* Sections 16-byte aligned (bsp_mem_alloc's alignment; a plane stays in
 * one cache line); qnodes last, with slack to align them to 64 whatever
 * address the block gets. The entry grids (entry_grid.h) of submodel 0's
 * hulls come before them. */
static int bsp_model_layout_compute(const bsp_model_counts *c, bsp_model_layout *l)
{
    size_t off = sizeof(struct bsp_model), qbytes, slots, grids = c->submodels ? c->hulls : 0;
    l->cells_per_grid = bsp_entry_grid_cells_for(c->nodes);
    if (bsp_size_mul(c->submodels, c->hulls, &slots) ||
        bsp_size_take(&off, c->nodes, sizeof(bsp_node), 16, &l->nodes) ||
        bsp_size_take(&off, c->planes, sizeof(bsp_plane), 16, &l->planes) ||
        bsp_size_take(&off, slots, sizeof(bsp_hull), 16, &l->hulls) ||
        bsp_size_take(&off, c->submodels, sizeof(bsp_submodel), 16, &l->submodels) ||
        bsp_size_take(&off, grids, sizeof(bsp_entry_grid), 16, &l->grids) ||
        bsp_size_mul(grids, l->cells_per_grid, &qbytes) ||
        bsp_size_take(&off, qbytes, sizeof(int32_t), 16, &l->cells) ||
        bsp_size_take(&off, c->planes, 1, 16, &l->plane_types) ||
        bsp_size_take(&off, c->entities, sizeof(bsp_model_entity), 16, &l->entities) ||
        bsp_size_take(&off, c->pairs, sizeof(bsp_model_pair), 16, &l->pairs) ||
        bsp_size_take(&off, c->string_bytes, 1, 16, &l->strings) ||
        bsp_size_take(&off, c->faces, sizeof(bsp_face), 16, &l->faces) ||
        bsp_size_take(&off, c->face_vertices, 3 * sizeof(float), 16, &l->face_vertices) ||
        bsp_size_align(&off, 16))
        return -1;
    l->qnodes = off;
    if (bsp_size_mul(c->nodes, sizeof(bsp_qnode), &qbytes) || bsp_size_add(&off, qbytes) ||
        bsp_size_add(&off, BSP_QNODE_ALIGN - 16))
        return -1;
    l->total = off;
    return 0;
}

/* Allocates a model with room for the given counts and points its arrays
 * into the block; the arrays are left for the caller to fill. */
static bsp_model *bsp_model_alloc(const bsp_model_counts *c, bsp_error *err)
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
    size_t q = l.qnodes, mis = ((uintptr_t)block + q) % BSP_QNODE_ALIGN;
    if (mis)
        q += BSP_QNODE_ALIGN - mis; /* within the slack: block is 16-aligned */
    m->qnodes = (const bsp_qnode *)(block + q);
    if (c->submodels && c->hulls) {
        bsp_entry_grid *g = (bsp_entry_grid *)(block + l.grids);
        int32_t *cells = (int32_t *)(void *)(block + l.cells);
        for (size_t k = 0; k < c->hulls; k++)
            g[k].entry = cells + k * l.cells_per_grid;
        m->grids = g;
    }
    m->bytes = l.total;
    return m;
}

/* The arrays of a model under construction, writable. */
static bsp_plane *bsp_w_planes(bsp_model *m) { return (bsp_plane *)(uintptr_t)m->planes; }
static uint8_t *bsp_w_types(bsp_model *m) { return (uint8_t *)(uintptr_t)m->plane_types; }
static bsp_node *bsp_w_nodes(bsp_model *m) { return (bsp_node *)(uintptr_t)m->nodes; }
static bsp_hull *bsp_w_hulls(bsp_model *m) { return (bsp_hull *)(uintptr_t)m->hulls; }
static bsp_submodel *bsp_w_submodels(bsp_model *m) { return (bsp_submodel *)(uintptr_t)m->submodels; }
static bsp_qnode *bsp_w_qnodes(bsp_model *m) { return (bsp_qnode *)(uintptr_t)m->qnodes; }
static bsp_model_entity *bsp_w_entities(bsp_model *m) { return (bsp_model_entity *)(uintptr_t)m->entities; }
static bsp_model_pair *bsp_w_pairs(bsp_model *m) { return (bsp_model_pair *)(uintptr_t)m->pairs; }
static char *bsp_w_strings(bsp_model *m) { return (char *)(uintptr_t)m->strings; }
static bsp_face *bsp_w_faces(bsp_model *m) { return (bsp_face *)(uintptr_t)m->faces.faces; }
static float *bsp_w_face_vertices(bsp_model *m) { return (float *)(uintptr_t)m->faces.vertices; }

/* The counts of an existing model. */
static bsp_model_counts bsp_model_counts_of(const bsp_model *m)
{
    bsp_model_counts c = {m->num_planes, m->num_nodes, m->num_submodels, m->num_hulls, m->num_entities,
                          m->num_pairs, m->num_string_bytes, m->faces.num_faces, m->faces.num_vertices};
    return c;
}

void bsp_model_free(bsp_model *m)
{
    bsp_mem_free(m);
}

/* ---- validation (shared by build and load) ----------------------------------- */

/* "hull K (submodel S hull H)" in buf, for a message. */
static const char *bsp_hull_name(const bsp_model *m, uint32_t k, char *buf, size_t size)
{
    snprintf(buf, size, "hull %u (submodel %u hull %u)", k, k / m->num_hulls, k % m->num_hulls);
    return buf;
}

static int bsp_model_validate_planes(const bsp_model *m, bsp_error *err)
{
    for (uint32_t i = 0; i < m->num_planes; i++) {
        const bsp_plane *p = &m->planes[i];
        if (!bsp_finite3(p->normal) || !isfinite(p->dist))
            return bsp_fail(err, BSP_ERR_PLANE, 0, "plane %u: non-finite normal or dist", i);
        double len = sqrt((double)p->normal[0] * p->normal[0] + (double)p->normal[1] * p->normal[1] +
                          (double)p->normal[2] * p->normal[2]);
        if (!(fabs(len - 1.0) < BSP_UNIT_TOLERANCE))
            return bsp_fail(err, BSP_ERR_PLANE, 0, "plane %u: normal length %.9g is not 1", i, len);
        int type = bsp_plane_type_of(p->normal);
        if (type < 0)
            return bsp_fail(err, BSP_ERR_PLANE, 0, "plane %u: axial normal points along -axis", i);
        if (m->plane_types[i] != type)
            return bsp_fail(err, BSP_ERR_PLANE, 0, "plane %u: type %u does not match its normal (%d)", i,
                            m->plane_types[i], type);
    }
    return BSP_OK;
}

static int bsp_model_validate_nodes(const bsp_model *m, bsp_error *err)
{
    for (uint32_t i = 0; i < m->num_nodes; i++) {
        const bsp_node *n = &m->nodes[i];
        if (n->plane < 0 || (uint32_t)n->plane >= m->num_planes)
            return bsp_fail(err, BSP_ERR_NODE, 0, "node %u: plane %d out of range (%u planes)", i, n->plane,
                            m->num_planes);
        for (int s = 0; s < 2; s++) {
            int32_t c = n->child[s];
            if (c >= 0) {
                if ((uint32_t)c >= m->num_nodes)
                    return bsp_fail(err, BSP_ERR_NODE, 0, "node %u: child[%d] = %d out of range (%u nodes)", i, s,
                                    c, m->num_nodes);
                if ((uint32_t)c <= i)
                    return bsp_fail(err, BSP_ERR_CHILD_ORDER, 0, "node %u: child[%d] = %d is not greater than %u",
                                    i, s, c, i);
            } else if (!bsp_contents_valid(c)) {
                return bsp_fail(err, BSP_ERR_CONTENTS, 0, "node %u: child[%d] = %d is not a contents value", i, s,
                                c);
            }
        }
    }
    return BSP_OK;
}

/* Hull boxes and roots, then ownership: every node reached from exactly one
 * hull root through exactly one parent, each hull's nodes contiguous; then
 * depth. `scratch` holds num_nodes words. Because child > parent, one
 * forward pass sees every parent before its children, and one backward
 * pass every child before its parent. */
static int bsp_model_validate_hulls(const bsp_model *m, uint32_t *scratch, bsp_error *err)
{
    char name[64];
    uint32_t slots = m->num_submodels * m->num_hulls;
    const uint32_t unowned = UINT32_MAX;
    for (uint32_t i = 0; i < m->num_nodes; i++)
        scratch[i] = unowned;
    for (uint32_t k = 0; k < slots; k++) {
        const bsp_hull *h = &m->hulls[k];
        if (!bsp_box_valid(h->mins, h->maxs))
            return bsp_fail(err, BSP_ERR_HULL, 0, "%s: box is non-finite or has mins > maxs",
                            bsp_hull_name(m, k, name, sizeof name));
        if (h->root < 0) {
            if (!bsp_contents_valid(h->root))
                return bsp_fail(err, BSP_ERR_CONTENTS, 0, "%s: root %d is not a contents value",
                                bsp_hull_name(m, k, name, sizeof name), h->root);
            if (h->depth != 0)
                return bsp_fail(err, BSP_ERR_DEPTH, 0, "%s: depth %u stored, tree has 0",
                                bsp_hull_name(m, k, name, sizeof name), h->depth);
            continue;
        }
        if ((uint32_t)h->root >= m->num_nodes)
            return bsp_fail(err, BSP_ERR_HULL, 0, "%s: root %d out of range (%u nodes)",
                            bsp_hull_name(m, k, name, sizeof name), h->root, m->num_nodes);
        if (scratch[h->root] != unowned)
            return bsp_fail(err, BSP_ERR_HULL, 0, "%s: root %d is also the root of hull %u",
                            bsp_hull_name(m, k, name, sizeof name), h->root, scratch[h->root]);
        scratch[h->root] = k;
    }

    /* Ownership: a parent's owner passes to its children. */
    for (uint32_t i = 0; i < m->num_nodes; i++) {
        uint32_t k = scratch[i];
        if (k == unowned)
            return bsp_fail(err, BSP_ERR_NODE, 0, "node %u: not reachable from any hull root", i);
        for (int s = 0; s < 2; s++) {
            int32_t c = m->nodes[i].child[s];
            if (c < 0)
                continue;
            if (scratch[c] != unowned)
                return bsp_fail(err, BSP_ERR_NODE, 0, "node %d: second parent %u (child[%d]), nodes are shared", c,
                                i, s);
            scratch[c] = k;
        }
    }
    /* Contiguity: the owners along the array form one run per hull, and a
     * run can only start at its hull's root, the hull's smallest index. */
    for (uint32_t i = 1; i < m->num_nodes; i++) {
        uint32_t k = scratch[i];
        if (k != scratch[i - 1] && m->hulls[k].root != (int32_t)i)
            return bsp_fail(err, BSP_ERR_HULL, 0, "%s: node %u is not contiguous with the hull's other nodes",
                            bsp_hull_name(m, k, name, sizeof name), i);
    }

    /* Depth: the words are free now; depth[i] = 1 + max over node children. */
    for (uint32_t i = m->num_nodes; i-- > 0;) {
        uint32_t d = 0;
        for (int s = 0; s < 2; s++) {
            int32_t c = m->nodes[i].child[s];
            if (c >= 0 && scratch[c] > d)
                d = scratch[c];
        }
        scratch[i] = d + 1;
    }
    for (uint32_t k = 0; k < slots; k++) {
        const bsp_hull *h = &m->hulls[k];
        if (h->root >= 0 && h->depth != scratch[h->root])
            return bsp_fail(err, BSP_ERR_DEPTH, 0, "%s: depth %u stored, tree has %u",
                            bsp_hull_name(m, k, name, sizeof name), h->depth, scratch[h->root]);
        /* The sweeps' and the world's explicit stacks hold BSP_MAX_DEPTH
         * entries; a deeper hull is refused here, not at every query. */
        if (h->depth > BSP_MAX_DEPTH)
            return bsp_fail(err, BSP_ERR_DEPTH, 0, "%s: depth %u exceeds BSP_MAX_DEPTH (%d)",
                            bsp_hull_name(m, k, name, sizeof name), h->depth, BSP_MAX_DEPTH);
    }
    return BSP_OK;
}

static int bsp_model_validate_submodels(const bsp_model *m, bsp_error *err)
{
    for (uint32_t s = 0; s < m->num_submodels; s++) {
        if (!bsp_box_valid(m->submodels[s].mins, m->submodels[s].maxs))
            return bsp_fail(err, BSP_ERR_HULL, 0, "submodel %u: bounds non-finite or mins > maxs", s);
    }
    return BSP_OK;
}

static int bsp_model_validate_entities(const bsp_model *m, bsp_error *err)
{
    uint32_t nb = m->num_string_bytes;
    if (nb && m->strings[nb - 1] != '\0')
        return bsp_fail(err, BSP_ERR_ENTITY, 0, "strings: the last of %u bytes is not NUL", nb);
    uint32_t next = 0;
    int32_t last_sub = 0;
    for (uint32_t e = 0; e < m->num_entities; e++) {
        const bsp_model_entity *ent = &m->entities[e];
        if (ent->first_pair != next || ent->num_pairs > m->num_pairs - next)
            return bsp_fail(err, BSP_ERR_ENTITY, 0, "entity %u: pairs %u+%u, expected from %u within %u", e,
                            ent->first_pair, ent->num_pairs, next, m->num_pairs);
        next += ent->num_pairs;
        if (ent->submodel < -1 || ent->submodel >= (int32_t)m->num_submodels)
            return bsp_fail(err, BSP_ERR_ENTITY, 0, "entity %u: submodel %d outside -1..%u", e, ent->submodel,
                            m->num_submodels - 1);
        /* brush entities own submodels 1..n in file order, one each */
        if (ent->submodel > 0) {
            if (ent->submodel <= last_sub)
                return bsp_fail(err, BSP_ERR_ENTITY, 0, "entity %u: submodel %d after submodel %d", e,
                                ent->submodel, last_sub);
            last_sub = ent->submodel;
        }
    }
    if (next != m->num_pairs)
        return bsp_fail(err, BSP_ERR_ENTITY, 0, "entities use %u of %u pairs", next, m->num_pairs);
    for (uint32_t i = 0; i < m->num_pairs; i++) {
        if (m->pairs[i].key >= nb || m->pairs[i].value >= nb)
            return bsp_fail(err, BSP_ERR_ENTITY, 0, "pair %u: key %u or value %u outside %u string bytes", i,
                            m->pairs[i].key, m->pairs[i].value, nb);
    }
    return BSP_OK;
}

/* The leaf slots of a hull lie in nodes [root, end): hulls own contiguous
 * node ranges, so end is the next larger root (or the node count). */
static uint32_t bsp_hull_node_end(const bsp_model *m, const bsp_hull *h)
{
    uint32_t end = m->num_nodes;
    for (size_t k = 0; k < (size_t)m->num_submodels * m->num_hulls; k++) {
        int32_t r = m->hulls[k].root;
        if (r > h->root && (uint32_t)r < end)
            end = (uint32_t)r;
    }
    return end;
}

/* Whether face i hangs in a leaf of hull h (nodes below node_end) with
 * that leaf's contents, and has known contents itself. */
static int bsp_model_face_in_hull(const bsp_model *m, size_t i, const bsp_hull *h, uint32_t node_end)
{
    const bsp_face *f = &m->faces.faces[i];
    int32_t contents;
    if (h->root < 0) {
        if (f->leaf != -1)
            return 0;
        contents = h->root;
    } else {
        if (f->leaf < 2 * h->root || (uint32_t)(f->leaf / 2) >= node_end)
            return 0;
        contents = m->nodes[f->leaf / 2].child[f->leaf % 2];
        if (contents >= 0)
            return 0;
    }
    return f->leaf_contents == contents && bsp_contents_valid(f->contents);
}

static int bsp_model_validate_faces(const bsp_model *m, bsp_error *err)
{
    const bsp_face_set *s = &m->faces;
    for (size_t v = 0; v < 3 * s->num_vertices; v++) {
        if (!isfinite(s->vertices[v]))
            return bsp_fail(err, BSP_ERR_FACE, 0, "face vertex %zu: not finite", v / 3);
    }
    const bsp_hull *h = NULL;
    uint32_t node_end = 0;
    for (size_t i = 0; i < s->num_faces; i++) {
        const bsp_face *f = &s->faces[i];
        if (f->submodel < 0 || (uint32_t)f->submodel >= m->num_submodels)
            return bsp_fail(err, BSP_ERR_FACE, 0, "face %zu: submodel %d outside 0..%u", i, f->submodel,
                            m->num_submodels - 1);
        if (i > 0) {
            const bsp_face *p = &s->faces[i - 1];
            if (f->submodel < p->submodel || (f->submodel == p->submodel && f->leaf < p->leaf))
                return bsp_fail(err, BSP_ERR_FACE, 0, "face %zu: not sorted by submodel and leaf", i);
        }
        if (i == 0 || f->submodel != s->faces[i - 1].submodel) {
            h = bsp_model_point_hull(m, f->submodel);
            if (!h)
                return bsp_fail(err, BSP_ERR_FACE, 0, "face %zu: submodel %d has no point hull", i, f->submodel);
            node_end = bsp_hull_node_end(m, h);
        }
        if (!bsp_model_face_in_hull(m, i, h, node_end))
            return bsp_fail(err, BSP_ERR_FACE, 0,
                            "face %zu: leaf %d (contents %d) is no leaf of submodel %d's point hull, or "
                            "contents %d unknown",
                            i, f->leaf, f->leaf_contents, f->submodel, f->contents);
        float n2 = f->normal[0] * f->normal[0] + f->normal[1] * f->normal[1] + f->normal[2] * f->normal[2];
        if (!bsp_finite3(f->normal) || !isfinite(f->dist) || !(fabsf(sqrtf(n2) - 1) < BSP_UNIT_TOLERANCE))
            return bsp_fail(err, BSP_ERR_FACE, 0, "face %zu: plane non-finite or not unit", i);
        if (f->num_vertices < 3 || f->first_vertex > s->num_vertices ||
            f->num_vertices > s->num_vertices - f->first_vertex)
            return bsp_fail(err, BSP_ERR_FACE, 0, "face %zu: vertices %u+%u outside 3.. of %zu", i,
                            f->first_vertex, f->num_vertices, s->num_vertices);
    }
    return BSP_OK;
}

/* Checks every invariant of a freshly filled model, then derives qnodes.
 * The qnodes area is not filled yet, so it serves as the validator's
 * scratch (a word per node): loading needs no allocation but the model. */
static int bsp_model_validate_and_finish(bsp_model *m, bsp_error *err)
{
    int s = bsp_model_validate_planes(m, err);
    if (s == BSP_OK)
        s = bsp_model_validate_nodes(m, err);
    if (s == BSP_OK)
        s = bsp_model_validate_hulls(m, (uint32_t *)(void *)bsp_w_qnodes(m), err);
    if (s == BSP_OK)
        s = bsp_model_validate_submodels(m, err);
    if (s == BSP_OK)
        s = bsp_model_validate_entities(m, err);
    if (s == BSP_OK)
        s = bsp_model_validate_faces(m, err);
    if (s != BSP_OK)
        return s;
    bsp_qnode *q = bsp_w_qnodes(m);
    for (uint32_t i = 0; i < m->num_nodes; i++) {
        const bsp_node *n = &m->nodes[i];
        const bsp_plane *p = &m->planes[n->plane];
        memcpy(q[i].normal, p->normal, sizeof q[i].normal);
        q[i].dist = p->dist;
        q[i].child[0] = n->child[0];
        q[i].child[1] = n->child[1];
        q[i].plane = n->plane;
        q[i].type = m->plane_types[n->plane];
    }
    if (m->grids)
        for (uint32_t k = 0; k < m->num_hulls; k++)
            bsp_entry_grid_build(m, (int)k, (bsp_entry_grid *)(uintptr_t)&m->grids[k], bsp_entry_grid_cells_for(m->num_nodes));
    return BSP_OK;
}

/* ---- build: compile-time trees -> flat arrays ---------------------------------- */

typedef struct bsp_build_slot {
    int32_t parent;   /* -2 unvisited, -1 the root, else the input parent */
    int32_t child[2]; /* input children, swapped when the plane was flipped */
    int32_t plane;    /* output plane */
    int32_t leaf;     /* < 0: the node collapses to these contents; 0: kept */
    int32_t index;    /* output node index */
} bsp_build_slot;

/* State of bsp_model_build: the output arrays as they grow, the plane set
 * that dedupes them, and scratch sized to the largest tree. */
typedef struct bsp_flattener {
    const bsp_build_input *in;
    bsp_error *err;
    bsp_plane *planes; /* output planes, grown */
    uint8_t *types;
    size_t num_planes, cap_planes, cap_types;
    int32_t *table; /* open-addressing set of output planes, -1 empty */
    size_t table_cap;
    int32_t *plane_map; /* input plane -> output << 1 | flipped, -1 unresolved */
    bsp_node *nodes;    /* output nodes, grown */
    size_t num_nodes, cap_nodes;
    bsp_hull *hulls;
    bsp_build_slot *slots; /* per-hull scratch, sized to the largest tree */
    int32_t *order;
    int32_t *stack; /* pairs: node, parent */
    uint32_t *depth;
    size_t scratch_cap;
} bsp_flattener;

static uint32_t bsp_plane_hash(const bsp_plane *p)
{
    uint32_t w[4];
    memcpy(w, p->normal, 12);
    memcpy(&w[3], &p->dist, 4);
    uint64_t h = 0x9E3779B97F4A7C15ull;
    for (int i = 0; i < 4; i++) {
        h ^= w[i];
        h *= 0xBF58476D1CE4E5B9ull;
        h ^= h >> 29;
    }
    return (uint32_t)(h ^ (h >> 32));
}

/* Exact float equality; zeros are stored as +0, so bits compare. */
static int bsp_plane_same(const bsp_plane *a, const bsp_plane *b)
{
    return memcmp(a, b, sizeof *a) == 0;
}

static int bsp_build_table_grow(bsp_flattener *b)
{
    size_t cap = b->table_cap ? b->table_cap * 2 : 64;
    int32_t *t = bsp_mem_array(cap, sizeof *t);
    if (!t)
        return -1;
    for (size_t i = 0; i < cap; i++)
        t[i] = -1;
    for (size_t i = 0; i < b->num_planes; i++) {
        size_t j = bsp_plane_hash(&b->planes[i]) & (cap - 1);
        while (t[j] >= 0)
            j = (j + 1) & (cap - 1);
        t[j] = (int32_t)i;
    }
    bsp_mem_free(b->table);
    b->table = t;
    b->table_cap = cap;
    return 0;
}

/* Output plane and flip for input plane `ip`, first used by input node
 * `node` of submodel `sub` hull `hull` (named only in an error message):
 * converted to float, an axial plane (two zero components in float) made
 * exactly +axis, zeros made +0, then looked up among the output planes. */
static int bsp_build_plane(bsp_flattener *b, int32_t ip, int sub, int hull, int32_t node, int32_t *out,
                           int *flipped)
{
    int32_t mapped = b->plane_map[ip];
    if (mapped >= 0) {
        *out = mapped >> 1;
        *flipped = mapped & 1;
        return BSP_OK;
    }
    const bsp_dplane *dp = &b->in->planes[ip];
    bsp_plane p = {{(float)dp->normal[0], (float)dp->normal[1], (float)dp->normal[2]}, (float)dp->dist};
    if (!bsp_finite3(p.normal) || !isfinite(p.dist))
        return bsp_fail(b->err, BSP_ERR_PLANE, 0, "submodel %d hull %d: node %d: plane %d is not finite in float",
                        sub, hull, node, ip);
    double len = sqrt((double)p.normal[0] * p.normal[0] + (double)p.normal[1] * p.normal[1] +
                      (double)p.normal[2] * p.normal[2]);
    if (!(fabs(len - 1.0) < BSP_UNIT_TOLERANCE))
        return bsp_fail(b->err, BSP_ERR_PLANE, 0,
                        "submodel %d hull %d: node %d: plane %d has normal length %.9g, not 1", sub, hull, node,
                        ip, len);
    int flip = 0, type = BSP_PLANE_ANY;
    for (int axis = 0; axis < 3; axis++) {
        if (p.normal[(axis + 1) % 3] == 0.0f && p.normal[(axis + 2) % 3] == 0.0f) {
            flip = p.normal[axis] < 0.0f;
            type = axis;
            p.normal[0] = p.normal[1] = p.normal[2] = 0.0f;
            p.normal[axis] = 1.0f;
            if (flip)
                p.dist = -p.dist;
            break;
        }
    }
    for (int i = 0; i < 3; i++)
        p.normal[i] += 0.0f; /* -0 -> +0 */
    p.dist += 0.0f;

    if (2 * (b->num_planes + 1) > b->table_cap && bsp_build_table_grow(b))
        return bsp_fail(b->err, BSP_ERR_NOMEM, 0, "out of memory deduplicating planes");
    size_t j = bsp_plane_hash(&p) & (b->table_cap - 1);
    int32_t found = -1;
    while (b->table[j] >= 0) {
        if (bsp_plane_same(&b->planes[b->table[j]], &p)) {
            found = b->table[j];
            break;
        }
        j = (j + 1) & (b->table_cap - 1);
    }
    if (found < 0) {
        if (bsp_mem_reserve((void **)&b->planes, &b->cap_planes, b->num_planes + 1, sizeof *b->planes) ||
            bsp_mem_reserve((void **)&b->types, &b->cap_types, b->num_planes + 1, 1))
            return bsp_fail(b->err, BSP_ERR_NOMEM, 0, "out of memory collecting planes");
        found = (int32_t)b->num_planes++;
        b->planes[found] = p;
        b->types[found] = (uint8_t)type;
        b->table[j] = found;
    }
    b->plane_map[ip] = found << 1 | flip;
    *out = found;
    *flipped = flip;
    return BSP_OK;
}

static int bsp_build_reserve_scratch(bsp_flattener *b, size_t n)
{
    if (n <= b->scratch_cap)
        return 0;
    bsp_mem_free(b->slots);
    bsp_mem_free(b->order);
    bsp_mem_free(b->stack);
    bsp_mem_free(b->depth);
    b->slots = bsp_mem_array(n, sizeof *b->slots);
    b->order = bsp_mem_array(n, sizeof *b->order);
    b->stack = bsp_mem_array(n + 1, 2 * sizeof *b->stack);
    b->depth = bsp_mem_array(n, sizeof *b->depth);
    b->scratch_cap = (b->slots && b->order && b->stack && b->depth) ? n : 0;
    return b->scratch_cap ? 0 : -1;
}

/* Flattens hull k: a preorder walk on an explicit stack that validates and
 * detects cycles and shared nodes, a backward pass that collapses nodes
 * whose children are equal leaves, then numbering, output and depth.
 * Messages are formatted only when a check fails: the walk visits every
 * node of the level, and formatting a location per node took about 45% of
 * bsp_model_build on E1M1 (1.7 ms of 13,527 nodes, now 0.94 ms). */
static int bsp_build_flatten(bsp_flattener *b, size_t k)
{
    const bsp_build_input *in = b->in;
    const bsp_build_hull *h = &in->hulls[k];
    bsp_hull *out = &b->hulls[k];
    int sub = (int)(k / (size_t)in->num_hulls), hull = (int)(k % (size_t)in->num_hulls);

    if (!bsp_box_valid(h->mins, h->maxs))
        return bsp_fail(b->err, BSP_ERR_HULL, 0, "submodel %d hull %d: box is non-finite or has mins > maxs", sub,
                        hull);
    memcpy(out->mins, h->mins, sizeof out->mins);
    memcpy(out->maxs, h->maxs, sizeof out->maxs);
    out->depth = 0;
    if (h->root < 0) {
        if (!bsp_contents_valid(h->root))
            return bsp_fail(b->err, BSP_ERR_CONTENTS, 0, "submodel %d hull %d: root %d is not a contents value", sub,
                            hull, h->root);
        out->root = h->root;
        return BSP_OK;
    }
    if (h->num_nodes > INT32_MAX)
        return bsp_fail(b->err, BSP_ERR_RANGE, 0, "submodel %d hull %d: %zu nodes is too many", sub, hull,
                        h->num_nodes);
    if ((size_t)h->root >= h->num_nodes)
        return bsp_fail(b->err, BSP_ERR_NODE, 0, "submodel %d hull %d: root %d out of range (%zu nodes)", sub, hull,
                        h->root, h->num_nodes);
    if (!h->nodes)
        return bsp_fail(b->err, BSP_ERR_ARGUMENT, 0, "submodel %d hull %d: nodes is NULL", sub, hull);
    if (bsp_build_reserve_scratch(b, h->num_nodes))
        return bsp_fail(b->err, BSP_ERR_NOMEM, 0, "out of memory flattening submodel %d hull %d", sub, hull);

    bsp_build_slot *slots = b->slots;
    for (size_t i = 0; i < h->num_nodes; i++)
        slots[i].parent = -2;
    size_t sp = 0, count = 0;
    b->stack[sp++] = h->root;
    b->stack[sp++] = -1;
    while (sp) {
        int32_t parent = b->stack[--sp];
        int32_t x = b->stack[--sp];
        if (slots[x].parent != -2) {
            for (int32_t a = parent; a >= 0; a = slots[a].parent) {
                if (a == x)
                    return bsp_fail(b->err, BSP_ERR_CHILD_ORDER, 0,
                                    "submodel %d hull %d: node %d is a child of its descendant %d", sub, hull, x,
                                    parent);
            }
            return bsp_fail(b->err, BSP_ERR_NODE, 0, "submodel %d hull %d: node %d has two parents (%d and %d)", sub,
                            hull, x, slots[x].parent, parent);
        }
        slots[x].parent = parent;
        b->order[count++] = x;
        const bsp_cnode *n = &h->nodes[x];
        if (n->plane < 0 || (size_t)n->plane >= in->num_planes)
            return bsp_fail(b->err, BSP_ERR_NODE, 0, "submodel %d hull %d: node %d: plane %d out of range (%zu planes)",
                            sub, hull, x, n->plane, in->num_planes);
        int flip = 0;
        int s = bsp_build_plane(b, n->plane, sub, hull, x, &slots[x].plane, &flip);
        if (s != BSP_OK)
            return s;
        for (int c = 0; c < 2; c++) {
            int32_t v = n->child[c];
            if (v < 0 ? !bsp_contents_valid(v) : 0)
                return bsp_fail(b->err, BSP_ERR_CONTENTS, 0,
                                "submodel %d hull %d: node %d: child[%d] = %d is not a contents value", sub, hull, x,
                                c, v);
            if (v >= 0 && (size_t)v >= h->num_nodes)
                return bsp_fail(b->err, BSP_ERR_NODE, 0,
                                "submodel %d hull %d: node %d: child[%d] = %d out of range (%zu nodes)", sub, hull, x,
                                c, v, h->num_nodes);
        }
        slots[x].child[0] = n->child[flip];
        slots[x].child[1] = n->child[!flip];
        for (int c = 1; c >= 0; c--) { /* back pushed first: front is walked first */
            if (slots[x].child[c] >= 0) {
                b->stack[sp++] = slots[x].child[c];
                b->stack[sp++] = x;
            }
        }
    }

    /* Collapse bottom-up: reverse preorder sees children before parents. */
    for (size_t i = count; i-- > 0;) {
        bsp_build_slot *sl = &slots[b->order[i]];
        int32_t r[2];
        for (int c = 0; c < 2; c++) {
            int32_t v = sl->child[c];
            r[c] = v < 0 ? v : slots[v].leaf;
        }
        sl->leaf = (r[0] < 0 && r[0] == r[1]) ? r[0] : 0;
    }

    /* Kept nodes are closed under parents, so the kept subsequence of the
     * preorder is the preorder of the collapsed tree. */
    size_t first = b->num_nodes, kept = 0;
    for (size_t i = 0; i < count; i++)
        kept += slots[b->order[i]].leaf == 0;
    if (kept > (size_t)INT32_MAX - first)
        return bsp_fail(b->err, BSP_ERR_RANGE, 0, "submodel %d hull %d: more than %d nodes in the model", sub, hull,
                        INT32_MAX);
    if (bsp_mem_reserve((void **)&b->nodes, &b->cap_nodes, first + kept, sizeof *b->nodes))
        return bsp_fail(b->err, BSP_ERR_NOMEM, 0, "out of memory flattening submodel %d hull %d", sub, hull);
    size_t next = first;
    for (size_t i = 0; i < count; i++) {
        bsp_build_slot *sl = &slots[b->order[i]];
        if (sl->leaf == 0)
            sl->index = (int32_t)next++;
    }
    for (size_t i = 0; i < count; i++) {
        const bsp_build_slot *sl = &slots[b->order[i]];
        if (sl->leaf != 0)
            continue;
        bsp_node *o = &b->nodes[sl->index];
        o->plane = sl->plane;
        for (int c = 0; c < 2; c++) {
            int32_t v = sl->child[c];
            o->child[c] = v < 0 ? v : (slots[v].leaf < 0 ? slots[v].leaf : slots[v].index);
        }
    }
    b->num_nodes = next;

    const bsp_build_slot *root = &slots[h->root];
    if (root->leaf < 0) {
        out->root = root->leaf;
        return BSP_OK;
    }
    out->root = (int32_t)first;
    for (size_t i = next; i-- > first;) {
        uint32_t d = 0;
        for (int c = 0; c < 2; c++) {
            int32_t v = b->nodes[i].child[c];
            if (v >= 0 && b->depth[(size_t)v - first] > d)
                d = b->depth[(size_t)v - first];
        }
        b->depth[i - first] = d + 1;
    }
    out->depth = b->depth[0];
    if (out->depth > BSP_MAX_DEPTH)
        return bsp_fail(b->err, BSP_ERR_DEPTH, 0, "submodel %d hull %d: depth %u exceeds BSP_MAX_DEPTH (%d)", sub,
                        hull, out->depth, BSP_MAX_DEPTH);
    return BSP_OK;
}

static void bsp_flattener_free(bsp_flattener *b)
{
    bsp_mem_free(b->planes);
    bsp_mem_free(b->types);
    bsp_mem_free(b->table);
    bsp_mem_free(b->plane_map);
    bsp_mem_free(b->nodes);
    bsp_mem_free(b->hulls);
    bsp_mem_free(b->slots);
    bsp_mem_free(b->order);
    bsp_mem_free(b->stack);
    bsp_mem_free(b->depth);
}

static int bsp_build_run(bsp_flattener *b)
{
    const bsp_build_input *in = b->in;
    if (in->num_submodels < 1 || in->num_hulls < 1 || in->num_hulls > BSP_MAX_HULLS)
        return bsp_fail(b->err, BSP_ERR_ARGUMENT, 0, "need 1.. submodels and 1..%d hulls, got %d and %d",
                        BSP_MAX_HULLS, in->num_submodels, in->num_hulls);
    if (!in->hulls || !in->submodels || (in->num_planes && !in->planes))
        return bsp_fail(b->err, BSP_ERR_ARGUMENT, 0, "hulls, submodels or planes is NULL");
    if (in->num_planes > (size_t)INT32_MAX / 2)
        return bsp_fail(b->err, BSP_ERR_RANGE, 0, "%zu planes is too many", in->num_planes);
    if ((size_t)in->num_submodels > (size_t)INT32_MAX / BSP_MAX_HULLS)
        return bsp_fail(b->err, BSP_ERR_RANGE, 0, "%d submodels is too many", in->num_submodels);
    for (int s = 0; s < in->num_submodels; s++) {
        if (!bsp_box_valid(in->submodels[s].mins, in->submodels[s].maxs))
            return bsp_fail(b->err, BSP_ERR_HULL, 0, "submodel %d: bounds non-finite or mins > maxs", s);
    }
    size_t slots = (size_t)in->num_submodels * (size_t)in->num_hulls;
    b->hulls = bsp_mem_calloc(slots, sizeof *b->hulls);
    b->plane_map = bsp_mem_array(in->num_planes ? in->num_planes : 1, sizeof *b->plane_map);
    if (!b->hulls || !b->plane_map)
        return bsp_fail(b->err, BSP_ERR_NOMEM, 0, "out of memory starting a build");
    for (size_t i = 0; i < in->num_planes; i++)
        b->plane_map[i] = -1;
    for (size_t k = 0; k < slots; k++) {
        int s = bsp_build_flatten(b, k);
        if (s != BSP_OK)
            return s;
    }
    return BSP_OK;
}

bsp_model *bsp_model_build(const bsp_build_input *in, bsp_error *err)
{
    bsp_error_clear(err);
    if (!in) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "build input is NULL");
        return NULL;
    }
    bsp_flattener b;
    memset(&b, 0, sizeof b);
    b.in = in;
    b.err = err;
    bsp_model *m = NULL;
    if (bsp_build_run(&b) == BSP_OK) {
        bsp_model_counts counts = {b.num_planes, b.num_nodes, (size_t)in->num_submodels, (size_t)in->num_hulls,
                                   0, 0, 0, 0, 0};
        m = bsp_model_alloc(&counts, err);
        if (m) {
            m->dropped_brushes = in->dropped_brushes;
            if (b.num_planes) {
                memcpy(bsp_w_planes(m), b.planes, b.num_planes * sizeof *b.planes);
                memcpy(bsp_w_types(m), b.types, b.num_planes);
            }
            if (b.num_nodes)
                memcpy(bsp_w_nodes(m), b.nodes, b.num_nodes * sizeof *b.nodes);
            memcpy(bsp_w_hulls(m), b.hulls, (size_t)in->num_submodels * (size_t)in->num_hulls * sizeof *b.hulls);
            memcpy(bsp_w_submodels(m), in->submodels, (size_t)in->num_submodels * sizeof *in->submodels);
            /* By construction this holds; checking keeps build and load
             * under one definition of a valid model. */
            if (bsp_model_validate_and_finish(m, err) != BSP_OK) {
                bsp_model_free(m);
                m = NULL;
            }
        }
    }
    bsp_flattener_free(&b);
    return m;
}

bsp_model *bsp_model_with_extras(const bsp_model *m, const bsp_model_extras *x, bsp_error *err)
{
    bsp_error_clear(err);
    if (!m || !x || (x->num_entities && !x->entities) || (x->num_pairs && !x->pairs) ||
        (x->num_string_bytes && !x->strings)) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "model, extras or one of their arrays is NULL");
        return NULL;
    }
    bsp_model_counts c = bsp_model_counts_of(m);
    c.entities = x->num_entities;
    c.pairs = x->num_pairs;
    c.string_bytes = x->num_string_bytes;
    c.faces = x->faces ? x->faces->num_faces : 0;
    c.face_vertices = x->faces ? x->faces->num_vertices : 0;
    if (c.faces > UINT32_MAX || c.face_vertices > UINT32_MAX) {
        bsp_fail(err, BSP_ERR_RANGE, 0, "%zu faces or %zu face vertices is too many", c.faces, c.face_vertices);
        return NULL;
    }
    bsp_model *out = bsp_model_alloc(&c, err);
    if (!out)
        return NULL;
    out->dropped_brushes = m->dropped_brushes;
    if (m->num_planes) {
        memcpy(bsp_w_planes(out), m->planes, m->num_planes * sizeof *m->planes);
        memcpy(bsp_w_types(out), m->plane_types, m->num_planes);
    }
    if (m->num_nodes)
        memcpy(bsp_w_nodes(out), m->nodes, m->num_nodes * sizeof *m->nodes);
    memcpy(bsp_w_hulls(out), m->hulls, (size_t)m->num_submodels * m->num_hulls * sizeof *m->hulls);
    memcpy(bsp_w_submodels(out), m->submodels, m->num_submodels * sizeof *m->submodels);
    if (c.entities)
        memcpy(bsp_w_entities(out), x->entities, c.entities * sizeof *x->entities);
    if (c.pairs)
        memcpy(bsp_w_pairs(out), x->pairs, c.pairs * sizeof *x->pairs);
    if (c.string_bytes)
        memcpy(bsp_w_strings(out), x->strings, c.string_bytes);
    if (x->faces) {
        if (c.faces)
            memcpy(bsp_w_faces(out), x->faces->faces, c.faces * sizeof *x->faces->faces);
        if (c.face_vertices)
            memcpy(bsp_w_face_vertices(out), x->faces->vertices, c.face_vertices * 3 * sizeof(float));
        out->faces.outside_removed = x->faces->outside_removed;
        out->faces.dropped = x->faces->dropped;
    }
    if (bsp_model_validate_and_finish(out, err) != BSP_OK) {
        bsp_model_free(out);
        return NULL;
    }
    return out;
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

/* ---- the .bsph file ------------------------------------------------------------ */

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

static const size_t bsp_section_elem[BSP_FILE_SECTIONS] = {
    BSP_FILE_PLANE_SIZE,    BSP_FILE_PLANE_TYPE_SIZE, BSP_FILE_NODE_SIZE, BSP_FILE_HULL_SIZE,
    BSP_FILE_SUBMODEL_SIZE, BSP_FILE_ENTITY_SIZE,     BSP_FILE_PAIR_SIZE, BSP_FILE_STRING_SIZE,
    BSP_FILE_FACE_SIZE,     BSP_FILE_FACE_VERTEX_SIZE,
};

static const char *const bsp_section_name[BSP_FILE_SECTIONS] = {
    "planes", "plane_types", "nodes", "hulls", "submodels", "entities", "pairs", "strings", "faces", "face_vertices",
};

/* Element counts of each section for these model counts. */
static void bsp_section_counts(const bsp_model_counts *c, uint64_t count[BSP_FILE_SECTIONS])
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
        bsp_get_u32(d + BSP_FILE_OFS_NUM_FACE_VERTICES),
    };
    return c;
}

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
        }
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
    bsp_put_u32(buf + BSP_FILE_OFS_CHECKSUM, bsp_file_checksum(buf, size));
    *out = buf;
    return size;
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
        }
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
    if (bsp_model_validate_and_finish(m, err) != BSP_OK) {
        bsp_model_free(m);
        return NULL;
    }
    return m;
}

/* ---- files ---------------------------------------------------------------------- */

static int bsp_write_all(int fd, const unsigned char *p, size_t n)
{
    while (n) {
        ssize_t w = write(fd, p, n);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            return -1;
        }
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

/* What a save does depends on what the path names (lstat, then stat
 * through links), as a shell's `>` or qbsp's fopen would treat it, save
 * that a regular file is never left half written:
 * - nothing: a new regular file, mode 0666 less the umask, as any tool
 *   creating a file gets;
 * - a regular file, or a symbolic link to one: replaced whole through a
 *   temporary file beside it and a rename (beside the link's target, so
 *   that the link stays a link), keeping the file's mode and, where the
 *   process may, its owner;
 * - a character or block device, FIFO or socket (/dev/null, a terminal,
 *   /dev/stdout on a pipe): the bytes are written through to it, as a
 *   stream can only be (no temporary, no rename: the device node stays);
 * - a directory, or a link to nothing: refused with BSP_ERR_IO. A dangling
 *   link would make the save create a file at a place the caller did not
 *   name (the classic /tmp link attack), so it is not followed.
 * Replacing a device node or a link by a regular file, as a plain rename
 * did, is never what a caller meant: as root, `-o /dev/stdout` replaced
 * the /dev/stdout link. */
#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

#define BSP_SAVE_TMP_TRIES 64

/* Writes image to the stream or device at path. */
static int bsp_save_through(const char *path, const void *image, size_t size, bsp_error *err)
{
    int fd = open(path, O_WRONLY | O_NOCTTY);
    if (fd < 0)
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: cannot open for writing: %s", path, strerror(errno));
    int failed = bsp_write_all(fd, image, size) != 0;
    int e = errno;
    if (close(fd) != 0 && !failed) {
        failed = 1;
        e = errno;
    }
    if (failed)
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: write failed: %s", path, strerror(e));
    return BSP_OK;
}

/* Replaces the regular file `target` (or creates it when old is NULL)
 * through `target.tmp.<pid>.<n>`; tmp has room for that name. */
static int bsp_save_replace(const char *target, const struct stat *old, char *tmp, const void *image,
                            size_t size, bsp_error *err)
{
    int fd = -1;
    for (int k = 0; k < BSP_SAVE_TMP_TRIES && fd < 0; k++) {
        sprintf(tmp, "%s.tmp.%ld.%d", target, (long)getpid(), k);
        /* 0666: the umask applies, as to any new file; an old file's mode
         * is set below */
        fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL, 0666);
        if (fd < 0 && errno != EEXIST)
            break;
    }
    if (fd < 0)
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: cannot create a temporary file: %s", tmp, strerror(errno));
    const char *step = NULL;
    if (old) {
        /* the owner first: changing it may clear set-id bits */
        if (fchown(fd, old->st_uid, old->st_gid) != 0) {
            /* not permitted for an ordinary user; the file is then theirs */
        }
        if (fchmod(fd, old->st_mode & 07777) != 0)
            step = "chmod";
    }
    if (!step && bsp_write_all(fd, image, size) != 0)
        step = "write";
    else if (!step && fsync(fd) != 0)
        step = "fsync";
    int e = errno;
    if (close(fd) != 0 && !step) {
        step = "close";
        e = errno;
    }
    if (!step && rename(tmp, target) != 0) {
        step = "rename";
        e = errno;
    }
    if (step) {
        unlink(tmp);
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: %s failed: %s", target, step, strerror(e));
    }
    /* Make the rename itself durable; a failure here loses nothing. */
    const char *slash = strrchr(target, '/');
    if (!slash) {
        strcpy(tmp, ".");
    } else if (slash == target) {
        strcpy(tmp, "/");
    } else {
        memmove(tmp, target, (size_t)(slash - target));
        tmp[slash - target] = '\0';
    }
    int dfd = open(tmp, O_RDONLY);
    if (dfd >= 0) {
        (void)fsync(dfd);
        close(dfd);
    }
    return BSP_OK;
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

    struct stat link, st;
    int named = lstat(path, &link) == 0;
    int exists = named && stat(path, &st) == 0;
    int status;
    if (named && !exists) {
        status = bsp_fail(err, BSP_ERR_IO, 0, "%s: a symbolic link to nothing; not followed", path);
    } else if (exists && S_ISDIR(st.st_mode)) {
        status = bsp_fail(err, BSP_ERR_IO, 0, "%s: is a directory", path);
    } else if (exists && !S_ISREG(st.st_mode)) {
        status = bsp_save_through(path, image, size, err);
    } else {
        /* room for the resolved target and the temporary's suffix */
        size_t plen = strlen(path);
        size_t room = (plen > PATH_MAX ? plen : PATH_MAX) + 64;
        char *target = bsp_mem_alloc(room), *tmp = target ? bsp_mem_alloc(room) : NULL;
        if (!tmp) {
            status = bsp_fail(err, BSP_ERR_NOMEM, 0, "out of memory naming the temporary file for %s",
                              path);
        } else if (exists && S_ISLNK(link.st_mode) && !realpath(path, target)) {
            status = bsp_fail(err, BSP_ERR_IO, 0, "%s: cannot resolve the link: %s", path,
                              strerror(errno));
        } else {
            if (!(exists && S_ISLNK(link.st_mode)))
                memcpy(target, path, plen + 1);
            status = bsp_save_replace(target, exists ? &st : NULL, tmp, image, size, err);
        }
        bsp_mem_free(tmp);
        bsp_mem_free(target);
    }
    bsp_mem_free(image);
    return status;
}

bsp_model *bsp_model_load(const char *path, bsp_error *err)
{
    bsp_error_clear(err);
    if (!path) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "path is NULL");
        return NULL;
    }
    int fd = open(path, O_RDONLY);
    if (fd < 0) {
        bsp_fail(err, BSP_ERR_IO, 0, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        bsp_fail(err, BSP_ERR_IO, 0, "%s: not a regular file", path);
        close(fd);
        return NULL;
    }
    if ((uint64_t)st.st_size > SIZE_MAX - 1) {
        bsp_fail(err, BSP_ERR_NOMEM, 0, "%s: %lld bytes do not fit in memory", path, (long long)st.st_size);
        close(fd);
        return NULL;
    }
    /* One byte more than fstat says, to notice a file that grew. */
    size_t cap = (size_t)st.st_size + 1, n = 0;
    unsigned char *buf = bsp_mem_alloc(cap);
    if (!buf) {
        bsp_fail(err, BSP_ERR_NOMEM, 0, "%s: out of memory reading %zu bytes", path, cap - 1);
        close(fd);
        return NULL;
    }
    while (n < cap) {
        ssize_t r = read(fd, buf + n, cap - n);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            bsp_fail(err, BSP_ERR_IO, 0, "%s: read failed: %s", path, strerror(errno));
            bsp_mem_free(buf);
            close(fd);
            return NULL;
        }
        if (r == 0)
            break;
        n += (size_t)r;
    }
    close(fd);
    bsp_model *m = NULL;
    if (n == cap)
        bsp_fail(err, BSP_ERR_IO, 0, "%s: file changed while being read", path);
    else
        m = bsp_model_from_memory(buf, n, err);
    if (!m && err && err->status != BSP_ERR_NOMEM && err->status != BSP_ERR_IO) {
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
    info.num_entities = (int)m->num_entities;
    info.num_faces = m->faces.num_faces;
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
