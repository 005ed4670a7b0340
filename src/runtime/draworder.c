/* Back-to-front order of the static tree's leaves and the frame's objects
 * (FAQ 1.10's painter's walk, with FAQ 1.15's dynamic points).
 *
 * At each node the eye is classified against the partition plane and the
 * far child is drawn before the near one; a point on the plane counts as
 * front, as everywhere in the library. The walk keeps its own stack
 * (FAQ 1.23): popping a node pushes the near child and then the far one, so
 * the far subtree is finished first.
 *
 * Each object is drawn right after the leaf that holds its center: the
 * FAQ's point insertion, which orders an object correctly against every
 * leaf and object across a plane it does not cross. Several objects in one
 * leaf are ordered as FAQ 1.15 orders dynamic nodes: a later point b is
 * tested against the plane through an earlier point a whose normal points
 * at the eye, and whatever lies behind that plane is drawn first. Behind
 * means dot(b - a, eye - a) < 0, so |b - eye|^2 = |a - eye|^2 + |b - a|^2
 * - 2 dot(b - a, eye - a) > |a - eye|^2: b is farther from the eye.
 * Sorting farther first therefore satisfies the FAQ's test for every pair
 * at once, without building a per-leaf tree of eye-dependent planes.
 *
 * Objects are spheres, not points, so the plane used is the radical plane
 * of the two spheres (where |p - a|^2 - ra^2 = |p - b|^2 - rb^2), which
 * separates two disjoint spheres: the eye lies on the side of the sphere
 * of smaller power |c - eye|^2 - r^2, and that sphere cannot be hidden by
 * the other. Decreasing power is thus a correct painter's order for
 * disjoint spheres, and for radius 0 it is the FAQ's order above. Equal
 * powers go in insertion order. */
#include "world.h"

#include <math.h>
#include <string.h>

/* Power of the eye with respect to object k's sphere, in double so that
 * the order has no float ties between distinct spheres. */
static double bsp_draw_power(const bsp_world *w, const float eye[3], uint32_t k)
{
    const bsp_wobject *o = &w->objects[k];
    return bsp_world_dist2(o->center, eye) - (double)o->radius * o->radius;
}

/* Is object a drawn after object b (smaller power, or equal and inserted
 * later)? */
static int bsp_draw_later(const bsp_world *w, const float eye[3], uint32_t a, uint32_t b)
{
    double pa = bsp_draw_power(w, eye, a), pb = bsp_draw_power(w, eye, b);
    return pa < pb || (pa == pb && a > b);
}

/* Restores the heap (latest item at the top) below index i of h[0..n). */
static void bsp_draw_sift_down(const bsp_world *w, const float eye[3], bsp_draw_item *h, size_t n,
                               size_t i)
{
    for (;;) {
        size_t top = i, l = 2 * i + 1, r = l + 1;
        if (l < n && bsp_draw_later(w, eye, h[l].object, h[top].object))
            top = l;
        if (r < n && bsp_draw_later(w, eye, h[r].object, h[top].object))
            top = r;
        if (top == i)
            return;
        bsp_draw_item t = h[i];
        h[i] = h[top];
        h[top] = t;
        i = top;
    }
}

static void bsp_draw_sift_up(const bsp_world *w, const float eye[3], bsp_draw_item *h, size_t i)
{
    while (i > 0) {
        size_t p = (i - 1) / 2;
        if (!bsp_draw_later(w, eye, h[i].object, h[p].object))
            return;
        bsp_draw_item t = h[i];
        h[i] = h[p];
        h[p] = t;
        i = p;
    }
}

/* Does the center p of an object homed in cell `cell` lie in the leaf
 * slot? Its walk from the cell's top node reaches the leaf when it takes
 * the leaf's side at every node on the way up from the leaf to that node. */
static int bsp_draw_in_leaf(const bsp_world *w, uint32_t cell, uint32_t slot, const float p[3])
{
    int32_t top = bsp_world_cell_node(w, cell);
    if (top < 0)
        return 1; /* the cell is this leaf */
    for (;;) {
        uint32_t n = slot >> 1;
        const bsp_wnode *node = &w->nodes[n];
        if ((bsp_wnode_dist(node, p) < 0.0f) != (int)(slot & 1))
            return 0;
        if (n == (uint32_t)top)
            return 1;
        slot = (uint32_t)node->parent;
    }
}

/* The objects homed in a cell's leaves, while the walk is below the
 * cell's top: gathered there into part[], and at each node split into
 * the front and back children's ranges by the side of their centers, so
 * that a leaf's range holds its objects. A cell with more than
 * BSP_DRAW_PART objects homed in it is not gathered (range lo > hi): each
 * of its leaves then looks at every object of the cell. */
#define BSP_DRAW_PART 4096
#define BSP_DRAW_NO_RANGE 0xFFFFFFFFu

/* Writes the first (up to cap) objects homed in the leaf in draw order:
 * those of part[lo .. hi), or without a range those of the leaf's cell
 * whose center lies in it. A heap of the cap earliest objects seen so
 * far, latest on top, keeps the cost at O(k log cap) for k objects and
 * needs no memory beyond out. */
static size_t bsp_draw_leaf_objects(const bsp_world *w, const float eye[3], uint32_t slot,
                                    const uint32_t *part, uint32_t lo, uint32_t hi, int32_t leaf,
                                    int contents, bsp_draw_item *out, size_t cap)
{
    uint32_t cell = bsp_world_leaf_cell(w, slot);
    const bsp_wcell *l = bsp_world_cell(w, cell);
    if (!l || cap == 0)
        return 0;
    size_t n = 0;
    const bsp_wsphere *ent = &w->pool_spheres[l->start];
    int ranged = lo != BSP_DRAW_NO_RANGE;
    uint32_t count = ranged ? hi - lo : l->count;
    for (uint32_t i = 0; i < count; i++) {
        uint32_t k = ranged ? part[lo + i] : ent[i].object;
        const bsp_wobject *o = &w->objects[k];
        if (!ranged && (o->home != cell || !bsp_draw_in_leaf(w, cell, slot, o->center)))
            continue;
        bsp_draw_item it;
        it.kind = BSP_DRAW_OBJECT;
        it.leaf = leaf;
        it.contents = contents;
        it.id = o->id;
        it.object = k;
        it.power = (float)bsp_draw_power(w, eye, k);
        if (n < cap) {
            out[n] = it;
            bsp_draw_sift_up(w, eye, out, n);
            n++;
        } else if (bsp_draw_later(w, eye, out[0].object, k)) {
            out[0] = it;
            bsp_draw_sift_down(w, eye, out, n, 0);
        }
    }
    /* heap sort: the latest goes to the end each round */
    for (size_t end = n; end > 1; end--) {
        bsp_draw_item t = out[0];
        out[0] = out[end - 1];
        out[end - 1] = t;
        bsp_draw_sift_down(w, eye, out, end - 1, 0);
    }
    return n;
}

bsp_world_count bsp_world_draw_order(const bsp_world *w, const float eye[3], bsp_draw_item *out,
                                     size_t cap)
{
    bsp_world_count r = {BSP_OK, 0, 0};
    if (!w || !eye || (!out && cap > 0)) {
        r.status = BSP_ERR_ARGUMENT;
        return r;
    }
    if (!bsp_finite3(eye)) {
        r.status = BSP_ERR_NONFINITE;
        return r;
    }
    r.total = w->num_leaves + w->num_objects;
    size_t pos = 0;
    uint32_t stack[BSP_MAX_DEPTH + 1], range_lo[BSP_MAX_DEPTH + 1], range_hi[BSP_MAX_DEPTH + 1];
    uint32_t part[BSP_DRAW_PART];
    size_t sp = 0;
    stack[sp] = w->root >= 0 ? 0 : BSP_WORLD_LEAF_BIT;
    range_lo[sp] = range_hi[sp] = BSP_DRAW_NO_RANGE;
    sp++;
    while (sp > 0 && pos < cap) {
        sp--;
        uint32_t e = stack[sp], lo = range_lo[sp], hi = range_hi[sp];
        if (!(e & BSP_WORLD_LEAF_BIT)) {
            const bsp_wnode *node = &w->nodes[e];
            uint32_t top = e == 0 ? bsp_world_root_cell(w) : (uint32_t)node->parent;
            if (node->cell >= 0 && (uint32_t)node->cell == top) {
                /* the top of a cell: gather the objects homed in it */
                const bsp_wcell *l = bsp_world_cell(w, top);
                lo = hi = 0;
                if (l) {
                    const bsp_wsphere *ent = &w->pool_spheres[l->start];
                    for (uint32_t i = 0; i < l->count && hi != BSP_DRAW_NO_RANGE; i++) {
                        if (w->objects[ent[i].object].home != top)
                            continue;
                        if (hi == BSP_DRAW_PART)
                            lo = hi = BSP_DRAW_NO_RANGE;
                        else
                            part[hi++] = ent[i].object;
                    }
                }
            }
            /* the range split by the side of each center: front first */
            uint32_t mid = lo;
            if (lo != BSP_DRAW_NO_RANGE)
                for (uint32_t i = lo; i < hi; i++)
                    if (bsp_wnode_dist(node, w->objects[part[i]].center) >= 0.0f) {
                        uint32_t t = part[i];
                        part[i] = part[mid];
                        part[mid++] = t;
                    }
            int near = bsp_wnode_dist(node, eye) >= 0.0f ? 0 : 1;
            for (int k = 0; k < 2; k++) {
                int side = k == 0 ? near : 1 - near;
                int32_t c = node->child[side];
                stack[sp] = c >= 0 ? (uint32_t)c : (e * 2 + (uint32_t)side) | BSP_WORLD_LEAF_BIT;
                range_lo[sp] = lo == BSP_DRAW_NO_RANGE ? lo : side == 0 ? lo : mid;
                range_hi[sp] = lo == BSP_DRAW_NO_RANGE ? hi : side == 0 ? mid : hi;
                sp++;
            }
            continue;
        }
        uint32_t slot = e & ~BSP_WORLD_LEAF_BIT;
        int32_t leaf = bsp_world_leaf_id(w, slot);
        int contents = bsp_world_slot_contents(w, slot);
        bsp_draw_item *it = &out[pos++];
        memset(it, 0, sizeof *it);
        it->kind = BSP_DRAW_LEAF;
        it->leaf = leaf;
        it->contents = contents;
        it->id = BSP_WORLD_NO_ID;
        it->object = BSP_WORLD_NO_ID;
        pos += bsp_draw_leaf_objects(w, eye, slot, part, lo, hi, leaf, contents, out + pos, cap - pos);
    }
    r.written = pos;
    return r;
}
