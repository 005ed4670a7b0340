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

static int bsp_finite3(const float v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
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

typedef struct bsp_model_layout {
    size_t planes, plane_types, nodes, hulls, submodels, grids, cells, cells_per_grid, qnodes, total;
} bsp_model_layout;

/* Sections 16-byte aligned (bsp_mem_alloc's alignment; a plane stays in
 * one cache line); qnodes last, with slack to align them to 64 whatever
 * address the block gets. The entry grids (grid.h) of submodel 0's
 * hulls come before them. */
static int bsp_model_layout_compute(size_t num_planes, size_t num_nodes, size_t num_submodels,
                                    size_t num_hulls, bsp_model_layout *l)
{
    size_t off = sizeof(struct bsp_model), qbytes, slots, grids = num_submodels ? num_hulls : 0;
    l->cells_per_grid = bsp_grid_cells_for(num_nodes);
    if (bsp_size_mul(num_submodels, num_hulls, &slots) ||
        bsp_size_take(&off, num_nodes, sizeof(bsp_node), 16, &l->nodes) ||
        bsp_size_take(&off, num_planes, sizeof(bsp_plane), 16, &l->planes) ||
        bsp_size_take(&off, slots, sizeof(bsp_hull), 16, &l->hulls) ||
        bsp_size_take(&off, num_submodels, sizeof(bsp_submodel), 16, &l->submodels) ||
        bsp_size_take(&off, grids, sizeof(bsp_grid), 16, &l->grids) ||
        bsp_size_mul(grids, l->cells_per_grid, &qbytes) ||
        bsp_size_take(&off, qbytes, sizeof(int32_t), 16, &l->cells) ||
        bsp_size_take(&off, num_planes, 1, 16, &l->plane_types) || bsp_size_align(&off, 16))
        return -1;
    l->qnodes = off;
    if (bsp_size_mul(num_nodes, sizeof(bsp_qnode), &qbytes) || bsp_size_add(&off, qbytes) ||
        bsp_size_add(&off, BSP_QNODE_ALIGN - 16))
        return -1;
    l->total = off;
    return 0;
}

/* Allocates a model with room for the given counts and points its arrays
 * into the block; the arrays are left for the caller to fill. */
static bsp_model *bsp_model_alloc(size_t num_planes, size_t num_nodes, size_t num_submodels,
                                  size_t num_hulls, bsp_error *err)
{
    bsp_model_layout l;
    if (bsp_model_layout_compute(num_planes, num_nodes, num_submodels, num_hulls, &l)) {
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
    m->num_planes = (uint32_t)num_planes;
    m->num_nodes = (uint32_t)num_nodes;
    m->num_submodels = (uint32_t)num_submodels;
    m->num_hulls = (uint32_t)num_hulls;
    m->planes = (const bsp_plane *)(block + l.planes);
    m->plane_types = block + l.plane_types;
    m->nodes = (const bsp_node *)(block + l.nodes);
    m->hulls = (const bsp_hull *)(block + l.hulls);
    m->submodels = (const bsp_submodel *)(block + l.submodels);
    size_t q = l.qnodes, mis = ((uintptr_t)block + q) % BSP_QNODE_ALIGN;
    if (mis)
        q += BSP_QNODE_ALIGN - mis; /* within the slack: block is 16-aligned */
    m->qnodes = (const bsp_qnode *)(block + q);
    if (num_submodels && num_hulls) {
        bsp_grid *g = (bsp_grid *)(block + l.grids);
        int32_t *cells = (int32_t *)(void *)(block + l.cells);
        for (size_t k = 0; k < num_hulls; k++)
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
            bsp_grid_build(m, (int)k, (bsp_grid *)(uintptr_t)&m->grids[k], bsp_grid_cells_for(m->num_nodes));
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

typedef struct bsp_builder {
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
} bsp_builder;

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

static int bsp_build_table_grow(bsp_builder *b)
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
static int bsp_build_plane(bsp_builder *b, int32_t ip, int sub, int hull, int32_t node, int32_t *out,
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

static int bsp_build_reserve_scratch(bsp_builder *b, size_t n)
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
static int bsp_build_flatten(bsp_builder *b, size_t k)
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

static void bsp_builder_free(bsp_builder *b)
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

static int bsp_build_run(bsp_builder *b)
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
    bsp_builder b;
    memset(&b, 0, sizeof b);
    b.in = in;
    b.err = err;
    bsp_model *m = NULL;
    if (bsp_build_run(&b) == BSP_OK) {
        m = bsp_model_alloc(b.num_planes, b.num_nodes, (size_t)in->num_submodels, (size_t)in->num_hulls, err);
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
    bsp_builder_free(&b);
    return m;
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
    BSP_FILE_PLANE_SIZE, BSP_FILE_PLANE_TYPE_SIZE, BSP_FILE_NODE_SIZE, BSP_FILE_HULL_SIZE, BSP_FILE_SUBMODEL_SIZE,
};

static const char *const bsp_section_name[BSP_FILE_SECTIONS] = {
    "planes", "plane_types", "nodes", "hulls", "submodels",
};

/* Element counts of each section for these model counts. */
static void bsp_section_counts(uint64_t planes, uint64_t nodes, uint64_t slots, uint64_t submodels,
                               uint64_t count[BSP_FILE_SECTIONS])
{
    count[BSP_FILE_SECTION_PLANES] = planes;
    count[BSP_FILE_SECTION_PLANE_TYPES] = planes;
    count[BSP_FILE_SECTION_NODES] = nodes;
    count[BSP_FILE_SECTION_HULLS] = slots;
    count[BSP_FILE_SECTION_SUBMODELS] = submodels;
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
    bsp_section_counts(m->num_planes, m->num_nodes, slots, m->num_submodels, count);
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
    if (size < BSP_FILE_HEADER_SIZE)
        return bsp_fail(err, BSP_ERR_TRUNCATED, 0, "file is %zu bytes, shorter than the %u-byte header", size,
                        BSP_FILE_HEADER_SIZE);
    uint32_t order = bsp_get_u32(d + BSP_FILE_OFS_BYTE_ORDER);
    if (order != BSP_FILE_BYTE_ORDER)
        return bsp_fail(err, BSP_ERR_ENDIAN, 0, "offset %d: byte order marker 0x%08x, expected 0x%08x",
                        BSP_FILE_OFS_BYTE_ORDER, order, BSP_FILE_BYTE_ORDER);
    uint32_t version = bsp_get_u32(d + BSP_FILE_OFS_VERSION);
    if (version != BSP_FILE_VERSION)
        return bsp_fail(err, BSP_ERR_VERSION, 0, "offset %d: version %u, this library reads %u",
                        BSP_FILE_OFS_VERSION, version, BSP_FILE_VERSION);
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
    uint64_t count[BSP_FILE_SECTIONS];
    bsp_section_counts(planes, nodes, (uint64_t)subs * hulls, subs, count);
    for (int s = 0; s < BSP_FILE_SECTIONS; s++) {
        int at = BSP_FILE_OFS_SECTIONS + 16 * s;
        uint64_t off = bsp_get_u64(d + at), bytes = bsp_get_u64(d + at + 8);
        /* counts < 2^31 and elements <= 32 bytes: no overflow in 64 bits */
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
    uint32_t planes = bsp_get_u32(d + BSP_FILE_OFS_NUM_PLANES), nodes = bsp_get_u32(d + BSP_FILE_OFS_NUM_NODES);
    uint32_t subs = bsp_get_u32(d + BSP_FILE_OFS_NUM_SUBMODELS), hulls = bsp_get_u32(d + BSP_FILE_OFS_NUM_HULLS);
    bsp_model *m = bsp_model_alloc(planes, nodes, subs, hulls, err);
    if (!m)
        return NULL;
    m->dropped_brushes = bsp_get_i32(d + BSP_FILE_OFS_DROPPED);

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

/* Serialise, write `path.tmp.XXXXXX` beside the target, fsync, rename over
 * the target, fsync the directory. Any failure unlinks the temporary file,
 * so the target is either the old file or the complete new one. */
int bsp_model_save(const bsp_model *m, const char *path, bsp_error *err)
{
    bsp_error_clear(err);
    if (!m || !path || !*path)
        return bsp_fail(err, BSP_ERR_ARGUMENT, 0, "model or path is NULL or empty");
    void *image = NULL;
    size_t size = bsp_model_to_memory(m, &image, err);
    if (!size)
        return err ? err->status : BSP_ERR_NOMEM;
    size_t plen = strlen(path);
    static const char suffix[] = ".tmp.XXXXXX";
    char *tmp = plen < SIZE_MAX - sizeof suffix ? bsp_mem_alloc(plen + sizeof suffix) : NULL;
    if (!tmp) {
        bsp_mem_free(image);
        return bsp_fail(err, BSP_ERR_NOMEM, 0, "out of memory naming the temporary file for %s", path);
    }
    memcpy(tmp, path, plen);
    memcpy(tmp + plen, suffix, sizeof suffix);

    int status = BSP_OK;
    int fd = mkstemp(tmp);
    if (fd < 0) {
        status = bsp_fail(err, BSP_ERR_IO, 0, "%s: cannot create a temporary file: %s", tmp, strerror(errno));
    } else {
        const char *step = NULL;
        if (fchmod(fd, 0644) != 0)
            step = "chmod";
        else if (bsp_write_all(fd, image, size) != 0)
            step = "write";
        else if (fsync(fd) != 0)
            step = "fsync";
        int e = errno;
        if (close(fd) != 0 && !step) {
            step = "close";
            e = errno;
        }
        if (!step && rename(tmp, path) != 0) {
            step = "rename";
            e = errno;
        }
        if (step) {
            unlink(tmp);
            status = bsp_fail(err, BSP_ERR_IO, 0, "%s: %s failed: %s", path, step, strerror(e));
        }
    }
    if (status == BSP_OK) {
        /* Make the rename itself durable; a failure here loses nothing. */
        const char *slash = strrchr(path, '/');
        if (!slash) {
            strcpy(tmp, ".");
        } else if (slash == path) {
            strcpy(tmp, "/");
        } else {
            memcpy(tmp, path, (size_t)(slash - path));
            tmp[slash - path] = '\0';
        }
        int dfd = open(tmp, O_RDONLY);
        if (dfd >= 0) {
            (void)fsync(dfd);
            close(dfd);
        }
    }
    bsp_mem_free(tmp);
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
