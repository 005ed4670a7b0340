/* Validation of a model, shared by build and load: every model passes
 * it, so the query side may rely on its invariants (model.h): indices in
 * range, child > parent (a walk down always terminates, FAQ 1.23's loop
 * needs no visited marks), each hull's nodes a contiguous tree owned by
 * that hull alone, stored depth equal to the real one (it sizes the
 * sweeps' explicit stacks) and at most BSP_MAX_DEPTH, unit normals with
 * axial planes along +axis; entity and face records consistent. */
#include "model.h"

#include "mem.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* "hull K (submodel S hull H)" in buf, for a message. */
static const char *bsp_hull_name(const bsp_model *m, uint32_t k, char *buf, size_t size)
{
    snprintf(buf, size, "hull %u (submodel %u hull %u)", k, k / m->num_hulls, k % m->num_hulls);
    return buf;
}

/* A finite plane with a unit normal (BSP_UNIT_TOLERANCE); else the
 * status `status` with a message naming `what` i. */
static int bsp_check_plane(const bsp_plane *p, int status, const char *what, uint32_t i, bsp_error *err)
{
    if (!bsp_finite3(p->normal) || !isfinite(p->dist))
        return bsp_fail(err, status, 0, "%s %u: non-finite normal or dist", what, i);
    double len = sqrt((double)p->normal[0] * p->normal[0] + (double)p->normal[1] * p->normal[1] +
                      (double)p->normal[2] * p->normal[2]);
    if (!(fabs(len - 1.0) < BSP_UNIT_TOLERANCE))
        return bsp_fail(err, status, 0, "%s %u: normal length %.9g is not 1", what, i, len);
    return BSP_OK;
}

static int bsp_model_validate_planes(const bsp_model *m, bsp_error *err)
{
    for (uint32_t i = 0; i < m->num_planes; i++) {
        const bsp_plane *p = &m->planes[i];
        if (bsp_check_plane(p, BSP_ERR_PLANE, "plane", i, err) != BSP_OK)
            return BSP_ERR_PLANE;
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
        const float *o = m->submodels[s].origin;
        if (!isfinite(o[0]) || !isfinite(o[1]) || !isfinite(o[2]))
            return bsp_fail(err, BSP_ERR_HULL, 0, "submodel %u: origin is not finite", s);
        if (m->submodels[s].mixed_brushes < 0)
            return bsp_fail(err, BSP_ERR_HULL, 0, "submodel %u: %d mixed-contents brushes is negative", s,
                            (int)m->submodels[s].mixed_brushes);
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

/* The collision brushes (model.h's invariants), and each one's bounds
 * from its axial sides into brush_bounds. */
static int bsp_model_validate_brushes(bsp_model *m, bsp_error *err)
{
    for (uint32_t i = 0; i < m->num_brush_sides; i++)
        if (bsp_check_plane(&m->brush_sides[i], BSP_ERR_BRUSH, "brush side", i, err) != BSP_OK)
            return BSP_ERR_BRUSH;
    float *bounds = (float *)(uintptr_t)m->brush_bounds;
    uint32_t next_side = 0;
    for (uint32_t i = 0; i < m->num_brushes; i++) {
        const bsp_model_brush *b = &m->brushes[i];
        if (b->submodel < 0 || (uint32_t)b->submodel >= m->num_submodels)
            return bsp_fail(err, BSP_ERR_BRUSH, 0, "brush %u: submodel %d out of range (%u submodels)", i,
                            b->submodel, m->num_submodels);
        if (i > 0 && b->submodel < m->brushes[i - 1].submodel)
            return bsp_fail(err, BSP_ERR_BRUSH, 0, "brush %u: submodel %d after submodel %d, not sorted", i,
                            b->submodel, m->brushes[i - 1].submodel);
        if (!bsp_contents_valid(b->contents) || b->contents == BSP_CONTENTS_EMPTY)
            return bsp_fail(err, BSP_ERR_BRUSH, 0, "brush %u: contents %d is not a brush's", i, b->contents);
        if (b->first_side != next_side)
            return bsp_fail(err, BSP_ERR_BRUSH, 0, "brush %u: first side %u, expected %u (sides in brush order)", i,
                            b->first_side, next_side);
        if (b->num_sides < BSP_BRUSH_MIN_SIDES || b->num_sides > BSP_BRUSH_MAX_SIDES)
            return bsp_fail(err, BSP_ERR_BRUSH, 0, "brush %u: %u sides, expected %d..%d", i, b->num_sides,
                            BSP_BRUSH_MIN_SIDES, BSP_BRUSH_MAX_SIDES);
        if (b->num_sides > m->num_brush_sides - next_side)
            return bsp_fail(err, BSP_ERR_BRUSH, 0, "brush %u: sides %u+%u past the %u brush sides", i, b->first_side,
                            b->num_sides, m->num_brush_sides);
        next_side += b->num_sides;
        float *bb = bounds + 6 * (size_t)i;
        for (uint32_t k = 0; k < b->num_sides; k++) {
            const bsp_plane *p = &m->brush_sides[b->first_side + k];
            int axis = (int)k / 2, neg = (int)k % 2;
            if (k >= 6) {
                int t = bsp_plane_type_of(p->normal);
                if (t != BSP_PLANE_ANY)
                    return bsp_fail(err, BSP_ERR_BRUSH, 0, "brush %u: side %u is axial, after the six axial ones", i,
                                    k);
                continue;
            }
            float want[3] = {0, 0, 0};
            want[axis] = neg ? -1.0f : 1.0f;
            if (!(p->normal[0] == want[0] && p->normal[1] == want[1] && p->normal[2] == want[2]))
                return bsp_fail(err, BSP_ERR_BRUSH, 0, "brush %u: side %u is not along %c%c", i, k, neg ? '-' : '+',
                                "xyz"[axis]);
            if (neg)
                bb[axis] = -p->dist;
            else
                bb[3 + axis] = p->dist;
        }
        for (int a = 0; a < 3; a++)
            if (!(bb[a] <= bb[3 + a]) || !(fabsf(bb[a]) <= BSP_MAX_COORD) || !(fabsf(bb[3 + a]) <= BSP_MAX_COORD))
                return bsp_fail(err, BSP_ERR_BRUSH, 0, "brush %u: axial sides give %c from %.9g to %.9g", i,
                                "xyz"[a], bb[a], bb[3 + a]);
    }
    if (next_side != m->num_brush_sides)
        return bsp_fail(err, BSP_ERR_BRUSH, 0, "brushes use %u of the %u brush sides", next_side,
                        m->num_brush_sides);
    return BSP_OK;
}

/* Twice the centre of brush b along axis: the bounds tree's sort key. */
static float bsp_brush_key(const float *bounds, uint32_t b, int axis)
{
    return bounds[6 * (size_t)b + (size_t)axis] + bounds[6 * (size_t)b + 3 + (size_t)axis];
}

/* Reorders order[lo, hi) so that position k holds the brush it would hold
 * sorted by key, smaller keys before it and larger after (quickselect with
 * a three-way partition: deterministic, no recursion). */
static void bsp_brush_select(uint32_t *order, const float *bounds, int axis, size_t lo, size_t hi, size_t k)
{
    while (hi - lo > 1) {
        float pivot = bsp_brush_key(bounds, order[lo + (hi - lo) / 2], axis);
        size_t lt = lo, i = lo, gt = hi;
        while (i < gt) {
            float key = bsp_brush_key(bounds, order[i], axis);
            uint32_t t = order[i];
            if (key < pivot) {
                order[i++] = order[lt];
                order[lt++] = t;
            } else if (key > pivot) {
                order[i] = order[--gt];
                order[gt] = t;
            } else {
                i++;
            }
        }
        if (k < lt)
            hi = lt;
        else if (k >= gt)
            lo = gt;
        else
            return;
    }
}

/* The bounds tree of each submodel's brushes (model.h): top down, each
 * node split at the median of the brush centres along its widest axis,
 * on an explicit stack, nodes in preorder. */
static void bsp_model_build_brush_trees(bsp_model *m)
{
    if (!m->num_brushes)
        return;
    uint32_t *order = (uint32_t *)(uintptr_t)m->brush_order;
    bsp_brush_node *nodes = (bsp_brush_node *)(uintptr_t)m->brush_nodes;
    int32_t *roots = (int32_t *)(uintptr_t)m->brush_roots;
    const float *bounds = m->brush_bounds;
    for (uint32_t i = 0; i < m->num_brushes; i++)
        order[i] = i;
    for (uint32_t s = 0; s < m->num_submodels; s++)
        roots[s] = -1;
    uint32_t num_nodes = 0;
    for (uint32_t first = 0; first < m->num_brushes;) {
        uint32_t last = first;
        int32_t sub = m->brushes[first].submodel;
        while (last < m->num_brushes && m->brushes[last].submodel == sub)
            last++;
        roots[sub] = (int32_t)num_nodes;
        struct { uint32_t lo, hi; int64_t parent; } stack[BSP_BRUSH_TREE_STACK];
        int sp = 0;
        stack[sp].lo = first;
        stack[sp].hi = last;
        stack[sp++].parent = -1;
        while (sp > 0) {
            sp--;
            uint32_t lo = stack[sp].lo, hi = stack[sp].hi, at = num_nodes++;
            if (stack[sp].parent >= 0)
                nodes[stack[sp].parent].next = at;
            bsp_brush_node *n = &nodes[at];
            float cmin[3], cmax[3];
            for (int a = 0; a < 3; a++) {
                n->mins[a] = cmin[a] = INFINITY;
                n->maxs[a] = cmax[a] = -INFINITY;
            }
            for (uint32_t i = lo; i < hi; i++) {
                const float *bb = bounds + 6 * (size_t)order[i];
                for (int a = 0; a < 3; a++) {
                    n->mins[a] = fminf(n->mins[a], bb[a]);
                    n->maxs[a] = fmaxf(n->maxs[a], bb[3 + a]);
                    cmin[a] = fminf(cmin[a], bsp_brush_key(bounds, order[i], a));
                    cmax[a] = fmaxf(cmax[a], bsp_brush_key(bounds, order[i], a));
                }
            }
            if (hi - lo <= BSP_BRUSH_LEAF_SIZE) {
                n->next = lo;
                n->count = hi - lo;
                continue;
            }
            int axis = 0;
            for (int a = 1; a < 3; a++)
                if (cmax[a] - cmin[a] > cmax[axis] - cmin[axis])
                    axis = a;
            uint32_t mid = lo + (hi - lo) / 2;
            bsp_brush_select(order, bounds, axis, lo, hi, mid);
            n->count = 0;
            /* the halves shrink by half each level: depth <= 33 < the stack */
            stack[sp].lo = mid;
            stack[sp].hi = hi;
            stack[sp++].parent = at;
            stack[sp].lo = lo;
            stack[sp].hi = mid;
            stack[sp++].parent = -1;
        }
        first = last;
    }
}

/* Checks every invariant of a freshly filled model, then derives qnodes,
 * the entry grids and the brushes' bounds trees.
 * The qnodes area is not filled yet, so it serves as the validator's
 * scratch (a word per node): loading needs no allocation but the model. */
/* Grid k of `like` into m's grid k, whose arrays have the same room (the
 * same node count gives the same budgets): the struct with m's own arrays,
 * then the cells, programs and wide programs in use. Every array that
 * bsp_model_alloc points a grid into must be restored and copied here
 * (test_compile's test_extras_keep_entry_grids compares each with a
 * fresh build). */
static void bsp_entry_grid_copy(bsp_entry_grid *g, const bsp_entry_grid *src)
{
    bsp_entry_grid own = *g;
    *g = *src;
    g->entry = own.entry;
    g->progs = own.progs;
    g->tables = own.tables;
    g->prog_nodes = own.prog_nodes;
    g->max_progs = own.max_progs;
    g->wide = own.wide;
    g->max_wide = own.max_wide;
    g->sweep_boxes = src->sweep_boxes ? own.sweep_boxes : NULL;
    size_t cells = (size_t)src->dim[0] * (size_t)src->dim[1] * (size_t)src->dim[2];
    if (cells)
        memcpy(g->entry, src->entry, cells * sizeof *g->entry);
    if (cells && g->sweep_boxes)
        memcpy(g->sweep_boxes, src->sweep_boxes, cells * sizeof *g->sweep_boxes);
    if (src->num_progs) {
        memcpy(g->progs, src->progs, src->num_progs * sizeof *g->progs);
        memcpy(g->tables, src->tables, src->num_progs * sizeof *g->tables);
        memcpy(g->prog_nodes, src->prog_nodes, src->num_progs * sizeof *g->prog_nodes);
    }
    if (src->num_wide) { /* wide program j's node is prog_nodes[max_progs + j] */
        memcpy(g->wide, src->wide, src->num_wide * sizeof *g->wide);
        memcpy(g->prog_nodes + src->max_progs, src->prog_nodes + src->max_progs,
               src->num_wide * sizeof *g->prog_nodes);
    }
}

static int bsp_model_finish(bsp_model *m, const bsp_model *like, bsp_error *err)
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
    if (s == BSP_OK)
        s = bsp_model_validate_brushes(m, err);
    if (s != BSP_OK)
        return s;
    bsp_model_build_brush_trees(m);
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
    int copy = like && like->grids && like->num_nodes == m->num_nodes && like->num_hulls == m->num_hulls;
    for (uint32_t k = 0; copy && m->grids && k < m->num_hulls; k++)
        copy = like->grids[k].max_progs == m->grids[k].max_progs && like->grids[k].max_wide == m->grids[k].max_wide;
    if (m->grids)
        for (uint32_t k = 0; k < m->num_hulls; k++) {
            bsp_entry_grid *g = (bsp_entry_grid *)(uintptr_t)&m->grids[k];
            if (copy)
                bsp_entry_grid_copy(g, &like->grids[k]);
            else
                bsp_entry_grid_build(m, (int)k, g, bsp_entry_grid_cells_for(m->num_nodes));
        }
    return BSP_OK;
}

int bsp_model_validate_and_finish(bsp_model *m, bsp_error *err)
{
    return bsp_model_finish(m, NULL, err);
}

int bsp_model_validate_and_finish_like(bsp_model *m, const bsp_model *like, bsp_error *err)
{
    return bsp_model_finish(m, like, err);
}

