/* The flattener: compile-time trees (any order, doubles) into the
 * model's preorder flat arrays (floats, deduplicated planes, axial planes
 * along +axis), validated as a load is; and a model with the entity list
 * and faces added (bsp_model_with_extras). */
#include "model.h"

#include "mem.h"

#include <math.h>
#include <string.h>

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
/* One hull being flattened: its input, its output record, where it is. */
typedef struct bsp_build_job {
    const bsp_build_hull *h;
    bsp_hull *out;
    int sub, hull;
    size_t count; /* input nodes reached from the root, in b->order */
    size_t first; /* its first output node */
} bsp_build_job;

/* The hull's box and root, and room for its nodes: BSP_OK to walk its
 * tree, or an error; a root that is a leaf is the whole hull (*done). */
static int bsp_build_start(bsp_flattener *b, bsp_build_job *j, int *done)
{
    const bsp_build_hull *h = j->h;
    int sub = j->sub, hull = j->hull;
    bsp_hull *out = j->out;
    *done = 0;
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
        *done = 1;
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

    return BSP_OK;
}

/* Preorder from the root (front subtree first) on the explicit stack:
 * every node reached once (a second parent or a cycle is an error), its
 * plane mapped to an output plane, its children checked and, where the
 * plane was flipped to +axis, swapped. */
static int bsp_build_walk(bsp_flattener *b, bsp_build_job *j)
{
    const bsp_build_input *in = b->in;
    const bsp_build_hull *h = j->h;
    int sub = j->sub, hull = j->hull;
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

    j->count = count;
    return BSP_OK;
}

/* Collapse bottom-up: a node whose children are equal leaves becomes that
 * leaf (slot.leaf < 0); reverse preorder sees children before parents. */
static void bsp_build_collapse(bsp_flattener *b, const bsp_build_job *j)
{
    bsp_build_slot *slots = b->slots;
    size_t count = j->count;
    for (size_t i = count; i-- > 0;) {
        bsp_build_slot *sl = &slots[b->order[i]];
        int32_t r[2];
        for (int c = 0; c < 2; c++) {
            int32_t v = sl->child[c];
            r[c] = v < 0 ? v : slots[v].leaf;
        }
        sl->leaf = (r[0] < 0 && r[0] == r[1]) ? r[0] : 0;
    }
}

/* The kept nodes appended to the output in preorder, children renumbered. */
static int bsp_build_emit(bsp_flattener *b, bsp_build_job *j)
{
    int sub = j->sub, hull = j->hull;
    bsp_build_slot *slots = b->slots;
    size_t count = j->count;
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

    j->first = first;
    return BSP_OK;
}

/* The hull's root and depth (longest root-to-leaf path, bottom-up over the
 * new nodes), refused beyond BSP_MAX_DEPTH. */
static int bsp_build_finish(bsp_flattener *b, const bsp_build_job *j)
{
    const bsp_build_hull *h = j->h;
    int sub = j->sub, hull = j->hull;
    bsp_hull *out = j->out;
    const bsp_build_slot *slots = b->slots;
    size_t first = j->first, next = b->num_nodes;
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

/* Flattens hull slot k: check, walk, collapse, emit, depth. */
static int bsp_build_flatten(bsp_flattener *b, size_t k)
{
    const bsp_build_input *in = b->in;
    bsp_build_job j;
    memset(&j, 0, sizeof j);
    j.h = &in->hulls[k];
    j.out = &b->hulls[k];
    j.sub = (int)(k / (size_t)in->num_hulls);
    j.hull = (int)(k % (size_t)in->num_hulls);
    int done, s = bsp_build_start(b, &j, &done);
    if (s != BSP_OK || done)
        return s;
    s = bsp_build_walk(b, &j);
    if (s != BSP_OK)
        return s;
    bsp_build_collapse(b, &j);
    s = bsp_build_emit(b, &j);
    if (s != BSP_OK)
        return s;
    return bsp_build_finish(b, &j);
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
        const float *o = in->submodels[s].origin;
        if (!isfinite(o[0]) || !isfinite(o[1]) || !isfinite(o[2]) || in->submodels[s].mixed_brushes < 0)
            return bsp_fail(b->err, BSP_ERR_HULL, 0, "submodel %d: origin not finite or negative count", s);
        if (!bsp_box_valid(in->submodels[s].mins, in->submodels[s].maxs))
            return bsp_fail(b->err, BSP_ERR_HULL, 0, "submodel %d: bounds non-finite or mins > maxs", s);
    }
    size_t slots = (size_t)in->num_submodels * (size_t)in->num_hulls;
    b->hulls = bsp_mem_calloc(slots, sizeof *b->hulls);
    b->plane_map = bsp_mem_array(in->num_planes, sizeof *b->plane_map);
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
                                   0, 0, 0, 0, 0, 0, 0};
        if ((in->num_brushes && !in->brushes) || (in->num_brush_sides && !in->brush_sides)) {
            bsp_fail(err, BSP_ERR_ARGUMENT, 0, "build input: brushes or brush sides NULL");
        } else if (in->num_brushes > UINT32_MAX || in->num_brush_sides > UINT32_MAX) {
            bsp_fail(err, BSP_ERR_RANGE, 0, "build input: %zu brushes with %zu sides is too many", in->num_brushes,
                     in->num_brush_sides);
        } else {
            counts.brushes = in->num_brushes;
            counts.brush_sides = in->num_brush_sides;
            m = bsp_model_alloc(&counts, err);
        }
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
            if (in->num_brushes)
                memcpy(bsp_w_brushes(m), in->brushes, in->num_brushes * sizeof *in->brushes);
            if (in->num_brush_sides)
                memcpy(bsp_w_brush_sides(m), in->brush_sides, in->num_brush_sides * sizeof *in->brush_sides);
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
    if (c.brushes)
        memcpy(bsp_w_brushes(out), m->brushes, c.brushes * sizeof *m->brushes);
    if (c.brush_sides)
        memcpy(bsp_w_brush_sides(out), m->brush_sides, c.brush_sides * sizeof *m->brush_sides);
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
    if (bsp_model_validate_and_finish_like(out, m, err) != BSP_OK) {
        bsp_model_free(out);
        return NULL;
    }
    return out;
}

