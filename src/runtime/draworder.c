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

/* Writes the first (up to cap) objects homed in the leaf in draw order,
 * from the world's objects by home leaf (world.c, built once a frame).
 * A heap of the cap earliest objects seen so far, latest on top, keeps
 * the cost at O(k log cap) for k objects and needs no memory beyond out. */
static size_t bsp_draw_leaf_objects(const bsp_world *w, const float eye[3], uint32_t slot, int32_t leaf,
                                    int contents, bsp_draw_item *out, size_t cap)
{
    uint32_t lo = w->leaf_start[slot], hi = w->leaf_start[slot + 1];
    if (lo == hi || cap == 0)
        return 0;
    size_t n = 0;
    for (uint32_t i = lo; i < hi; i++) {
        uint32_t k = w->draw_objects[i];
        const bsp_wobject *o = &w->objects[k];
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
    bsp_world_need_draw_index(w);
    size_t pos = 0;
    uint32_t stack[BSP_MAX_DEPTH + 1];
    size_t sp = 0;
    stack[sp++] = w->root >= 0 ? 0 : BSP_WORLD_LEAF_BIT;
    while (sp > 0 && pos < cap) {
        uint32_t e = stack[--sp];
        if (!(e & BSP_WORLD_LEAF_BIT)) {
            const bsp_wnode *node = &w->nodes[e];
            int near = bsp_wnode_dist(node, eye) >= 0.0f ? 0 : 1;
            for (int k = 0; k < 2; k++) {
                int side = k == 0 ? near : 1 - near;
                int32_t c = node->child[side];
                stack[sp++] = c >= 0 ? (uint32_t)c : (e * 2 + (uint32_t)side) | BSP_WORLD_LEAF_BIT;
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
        pos += bsp_draw_leaf_objects(w, eye, slot, leaf, contents, out + pos, cap - pos);
    }
    r.written = pos;
    return r;
}
