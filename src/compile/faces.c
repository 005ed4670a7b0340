/* Visible faces of a level for drawing (FAQ 1.13): the outside surface of
 * the union of each submodel's brushes, cut into the leaves of the
 * submodel's point hull so that a back-to-front walk of the tree (FAQ
 * 1.10) draws them in order. Compile side: allocates, uses doubles. */
#include "faces.h"

#include "brush.h"
#include "grid.h"
#include "map.h"
#include "mathlib.h"
#include "mem.h"
#include "model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- growable arrays ---------------------------------------------------------- */

typedef struct bsp_ffrag {
    bsp_winding *w;
    int32_t submodel;
    int32_t contents;  /* contents of the brush in the point hull */
    int32_t plane;     /* pool index of the side (normal out of the brush) */
    int32_t leaf;      /* set when pushed */
    int32_t leaf_contents;
    uint32_t order;    /* creation order: keeps the sort stable */
} bsp_ffrag;

typedef struct bsp_fbuild {
    const bsp_model *m;
    bsp_plane_pool pool;
    bsp_brush **brushes;
    int32_t *brush_submodel;
    size_t num_brushes, cap_brushes;
    bsp_ffrag *frags;
    size_t num_frags, cap_frags;
    /* the fragment being pushed */
    bsp_ffrag pending;
    int dropped;
    /* leaf adjacency for the outside flood (world only) */
    int32_t *edges; /* pairs (leaf slot a, leaf slot b) */
    size_t num_edges, cap_edges;
    int32_t cell_slot; /* slot of the cell whose faces are being pushed */
    uint8_t *outside;  /* per leaf slot */
    int32_t *slot_of_leaf;
    int32_t slot_leaf_base;
} bsp_fbuild;

static bsp_dplane bsp_faces_model_plane(const bsp_model *m, int32_t index)
{
    const bsp_plane *p = &m->planes[index];
    bsp_dplane d = {{p->normal[0], p->normal[1], p->normal[2]}, p->dist};
    return d;
}

/* ---- pushing down the tree (no recursion: an explicit work list) ----------- */

typedef struct bsp_fwork {
    bsp_winding *w;
    int32_t node;
} bsp_fwork;

int bsp_faces_push(const bsp_model *m, int32_t root, bsp_winding *w, const double normal[3],
                   bsp_faces_leaf_fn fn, void *ctx)
{
    if (root < 0)
        return fn(ctx, w, -1, root);
    bsp_fwork *stack = NULL;
    size_t n = 0, cap = 0;
    int st = BSP_OK;
    if (bsp_mem_reserve((void **)&stack, &cap, 16, sizeof *stack) != 0) {
        bsp_winding_free(w);
        return BSP_ERR_NOMEM;
    }
    stack[n++] = (bsp_fwork){w, root};
    while (n > 0) {
        bsp_fwork it = stack[--n];
        if (st != BSP_OK) {
            bsp_winding_free(it.w);
            continue;
        }
        const bsp_node *node = &m->nodes[it.node];
        bsp_dplane p = bsp_faces_model_plane(m, node->plane);
        double dmin = INFINITY, dmax = -INFINITY;
        for (int i = 0; i < it.w->num_points; i++) {
            double d = bsp_dot3(p.normal, it.w->points[i]) - p.dist;
            dmin = d < dmin ? d : dmin;
            dmax = d > dmax ? d : dmax;
        }
        bsp_winding *part[2] = {NULL, NULL};
        if (dmin >= -BSP_FACES_EPSILON && dmax <= BSP_FACES_EPSILON) {
            /* in the node's plane: the side the face looks at */
            part[bsp_dot3(normal, p.normal) > 0 ? 0 : 1] = it.w;
        } else if (dmin >= -BSP_FACES_EPSILON) {
            part[0] = it.w;
        } else if (dmax <= BSP_FACES_EPSILON) {
            part[1] = it.w;
        } else {
            st = bsp_winding_split(it.w, &p, BSP_FACES_EPSILON, &part[0], &part[1]);
            bsp_winding_free(it.w);
            if (st != BSP_OK)
                continue;
        }
        for (int side = 0; side < 2; side++) {
            if (!part[side])
                continue;
            int32_t child = node->child[side];
            if (child < 0) {
                if (st == BSP_OK)
                    st = fn(ctx, part[side], it.node * 2 + side, child);
                else
                    bsp_winding_free(part[side]);
                continue;
            }
            if (bsp_mem_reserve((void **)&stack, &cap, n + 1, sizeof *stack) != 0) {
                bsp_winding_free(part[side]);
                st = BSP_ERR_NOMEM;
                continue;
            }
            stack[n++] = (bsp_fwork){part[side], child};
        }
    }
    bsp_mem_free(stack);
    return st;
}

int32_t bsp_faces_leaf_of_point(const bsp_model *m, int32_t root, const double p[3], int *contents)
{
    if (root < 0) {
        *contents = root;
        return -1;
    }
    int32_t n = root;
    for (;;) {
        const bsp_node *node = &m->nodes[n];
        bsp_dplane pl = bsp_faces_model_plane(m, node->plane);
        int side = bsp_dot3(pl.normal, p) - pl.dist >= 0 ? 0 : 1;
        int32_t c = node->child[side];
        if (c < 0) {
            *contents = c;
            return n * 2 + side;
        }
        n = c;
    }
}

/* ---- brushes and their clipping (FAQ 1.13) ------------------------------------ */

static int bsp_faces_solid_like(int c)
{
    return c == BSP_CONTENTS_SOLID || c == BSP_CONTENTS_SKY;
}

static int bsp_faces_liquid(int c)
{
    return c == BSP_CONTENTS_WATER || c == BSP_CONTENTS_SLIME || c == BSP_CONTENTS_LAVA;
}

/* Whether brush contents cb hide the part of a face of contents ca inside
 * them: solid hides everything; a liquid hides only liquid faces, so that
 * walls stay visible under water. */
static int bsp_faces_hides(int cb, int ca)
{
    return bsp_faces_solid_like(cb) || (bsp_faces_liquid(cb) && bsp_faces_liquid(ca));
}

static int bsp_faces_add_frag(bsp_fbuild *b, const bsp_ffrag *f)
{
    if (bsp_mem_reserve((void **)&b->frags, &b->cap_frags, b->num_frags + 1, sizeof *b->frags) != 0)
        return BSP_ERR_NOMEM;
    b->frags[b->num_frags] = *f;
    b->frags[b->num_frags].order = (uint32_t)b->num_frags;
    b->num_frags++;
    return BSP_OK;
}

static int bsp_faces_bounds_overlap(const bsp_winding *w, const bsp_brush *br)
{
    for (int k = 0; k < 3; k++) {
        double lo = INFINITY, hi = -INFINITY;
        for (int i = 0; i < w->num_points; i++) {
            lo = w->points[i][k] < lo ? w->points[i][k] : lo;
            hi = w->points[i][k] > hi ? w->points[i][k] : hi;
        }
        if (lo > br->maxs[k] + BSP_FACES_EPSILON || hi < br->mins[k] - BSP_FACES_EPSILON)
            return 0;
    }
    return 1;
}

/* Replaces the fragment list [*list, *count) by the parts outside brush
 * `other`. `later` says whether other comes after the face's own brush:
 * a fragment lying in one of other's side planes and pointing the same
 * way counts as inside when other is later (its face is the one kept),
 * one pointing the opposite way (back to back) always counts as inside. */
static int bsp_faces_clip_by_brush(bsp_fbuild *b, bsp_winding ***list, size_t *count, size_t *cap,
                                   const double fnormal[3], const bsp_brush *other, int later)
{
    bsp_winding **in = *list;
    size_t n_in = *count;
    bsp_winding **out = NULL;
    size_t n_out = 0, cap_out = 0;
    int st = BSP_OK;
    for (size_t f = 0; f < n_in; f++) {
        bsp_winding *cur = in[f];
        if (st != BSP_OK || !bsp_faces_bounds_overlap(cur, other)) {
            if (st == BSP_OK && bsp_mem_reserve((void **)&out, &cap_out, n_out + 1, sizeof *out) == 0)
                out[n_out++] = cur;
            else {
                bsp_winding_free(cur);
                st = BSP_ERR_NOMEM;
            }
            continue;
        }
        for (int s = 0; s < other->num_sides && cur; s++) {
            const bsp_dplane *p = &b->pool.planes[other->sides[s].plane];
            double dmin = INFINITY, dmax = -INFINITY;
            for (int i = 0; i < cur->num_points; i++) {
                double d = bsp_dot3(p->normal, cur->points[i]) - p->dist;
                dmin = d < dmin ? d : dmin;
                dmax = d > dmax ? d : dmax;
            }
            bsp_winding *outside = NULL;
            if (dmin >= -BSP_FACE_EPSILON && dmax <= BSP_FACE_EPSILON) {
                if (bsp_dot3(fnormal, p->normal) > 0 && !later) {
                    outside = cur;
                    cur = NULL;
                }
            } else if (dmin >= -BSP_FACE_EPSILON) {
                outside = cur;
                cur = NULL;
            } else if (dmax > BSP_FACE_EPSILON) {
                bsp_winding *front = NULL, *back = NULL;
                st = bsp_winding_split(cur, p, BSP_FACE_EPSILON, &front, &back);
                bsp_winding_free(cur);
                cur = back;
                outside = front;
                if (st != BSP_OK)
                    break;
            }
            if (outside) {
                if (bsp_mem_reserve((void **)&out, &cap_out, n_out + 1, sizeof *out) != 0) {
                    bsp_winding_free(outside);
                    st = BSP_ERR_NOMEM;
                    break;
                }
                out[n_out++] = outside;
            }
        }
        bsp_winding_free(cur); /* what is left lies inside other */
    }
    bsp_mem_free(in);
    *list = out;
    *count = n_out;
    *cap = cap_out;
    return st;
}

/* The visible fragments of side s of brush i, appended to b->frags.
 * near[0..num_near) are the brushes whose bounds come within
 * BSP_FACES_EPSILON of brush i's (bsp_grid_near, ascending): no other
 * brush overlaps a fragment, so clipping by it would keep the list as it
 * is. */
static int bsp_faces_side_fragments(bsp_fbuild *b, size_t i, int s, const size_t *near, size_t num_near)
{
    const bsp_brush *br = b->brushes[i];
    int ca = bsp_hull_contents(br->contents, 0);
    const bsp_dplane *plane = &b->pool.planes[br->sides[s].plane];
    bsp_winding **list = NULL;
    size_t count = 0, cap = 0;
    if (bsp_mem_reserve((void **)&list, &cap, 1, sizeof *list) != 0)
        return BSP_ERR_NOMEM;
    list[0] = bsp_winding_copy(br->sides[s].winding);
    if (!list[0]) {
        bsp_mem_free(list);
        return BSP_ERR_NOMEM;
    }
    count = 1;
    int st = BSP_OK;
    for (size_t q = 0; q < num_near && count > 0 && st == BSP_OK; q++) {
        size_t j = near[q];
        if (b->brush_submodel[j] != b->brush_submodel[i])
            continue;
        const bsp_brush *other = b->brushes[j];
        if (!bsp_faces_hides(bsp_hull_contents(other->contents, 0), ca))
            continue;
        st = bsp_faces_clip_by_brush(b, &list, &count, &cap, plane->normal, other, j > i);
    }
    for (size_t k = 0; k < count; k++) {
        if (st == BSP_OK && bsp_winding_area(list[k]) >= BSP_FACES_MIN_AREA) {
            bsp_ffrag f = {list[k], b->brush_submodel[i], ca, br->sides[s].plane, -1, 0, 0};
            st = bsp_faces_add_frag(b, &f);
            if (st == BSP_OK)
                continue;
        }
        bsp_winding_free(list[k]);
    }
    bsp_mem_free(list);
    return st;
}

/* ---- pushing fragments into leaves ----------------------------------------------- */

static int bsp_faces_emit(void *ctx, bsp_winding *w, int32_t leaf, int contents)
{
    bsp_fbuild *b = ctx;
    if (contents == BSP_CONTENTS_SOLID || bsp_winding_area(w) < BSP_FACES_MIN_AREA) {
        if (contents == BSP_CONTENTS_SOLID)
            b->dropped++;
        bsp_winding_free(w);
        return BSP_OK;
    }
    bsp_ffrag f = b->pending;
    f.w = w;
    f.leaf = leaf;
    f.leaf_contents = contents;
    int st = bsp_faces_add_frag(b, &f);
    if (st != BSP_OK)
        bsp_winding_free(w);
    return st;
}

/* ---- outside of a sealed world ------------------------------------------------------ */

/* Leaves of the world's point hull as slots 0..n-1; slot_of_leaf maps
 * leaf id - base to a slot (-1 none). */
typedef struct bsp_fleaves {
    int32_t *leaf;     /* [n] leaf ids */
    int32_t *contents; /* [n] */
    int32_t *parent;   /* [num_nodes]: parent*2+side, -1 root or unreached */
    size_t n;
} bsp_fleaves;

static int bsp_faces_edge_fn(void *ctx, bsp_winding *w, int32_t leaf, int contents)
{
    bsp_fbuild *b = ctx;
    bsp_winding_free(w);
    if (bsp_faces_solid_like(contents) || leaf < 0)
        return BSP_OK;
    int32_t slot = b->slot_of_leaf[leaf - b->slot_leaf_base];
    if (slot < 0 || slot == b->cell_slot)
        return BSP_OK;
    if (bsp_mem_reserve((void **)&b->edges, &b->cap_edges, b->num_edges + 2, sizeof *b->edges) != 0)
        return BSP_ERR_NOMEM;
    b->edges[b->num_edges++] = b->cell_slot;
    b->edges[b->num_edges++] = slot;
    return BSP_OK;
}

/* Marks b->outside[slot] for every leaf of the world reachable from the
 * void around the level without crossing solid or sky (sky brushes seal a
 * Quake level as walls do), by building each leaf's cell (the
 * half-spaces on its path, closed by a box around the level), pushing the
 * cell's faces through the tree to find its neighbours (portals, in
 * effect) and flooding from the cells that touch the box. */
/* The hull's leaves that are not solid, in preorder, with every node's
 * parent slot, and the index from a leaf id to its place in that list. */
static int bsp_faces_collect_leaves(bsp_fbuild *b, const bsp_hull *h, bsp_fleaves *lv)
{
    const bsp_model *m = b->m;
    int32_t root = h->root;
    int st = BSP_OK;
    size_t nodes_cap = 0, nn = 0;
    int32_t *stack = NULL;
    lv->parent = bsp_mem_array(m->num_nodes, sizeof *lv->parent);
    if (!lv->parent)
        return BSP_ERR_NOMEM;
    for (uint32_t i = 0; i < m->num_nodes; i++)
        lv->parent[i] = -1;
    /* leaves, in preorder; leaf ids of one hull lie in [2*root, 2*max+1] */
    size_t cap_leaves = 0;
    int32_t max_node = root;
    if (bsp_mem_reserve((void **)&stack, &nodes_cap, 1, sizeof *stack) != 0)
        return BSP_ERR_NOMEM;
    stack[nn++] = root;
    while (nn > 0 && st == BSP_OK) {
        int32_t n = stack[--nn];
        max_node = n > max_node ? n : max_node;
        for (int side = 1; side >= 0; side--) {
            int32_t c = m->nodes[n].child[side];
            if (c >= 0) {
                lv->parent[c] = n * 2 + side;
                if (bsp_mem_reserve((void **)&stack, &nodes_cap, nn + 1, sizeof *stack) != 0)
                    st = BSP_ERR_NOMEM;
                else
                    stack[nn++] = c;
            } else if (!bsp_faces_solid_like(c)) {
                size_t old_cap = cap_leaves;
                if (bsp_mem_reserve((void **)&lv->leaf, &cap_leaves, lv->n + 1, sizeof *lv->leaf) != 0) {
                    st = BSP_ERR_NOMEM;
                    break;
                }
                if (cap_leaves != old_cap) {
                    int32_t *c2 = bsp_mem_realloc(lv->contents, cap_leaves * sizeof *lv->contents);
                    if (!c2) {
                        st = BSP_ERR_NOMEM;
                        break;
                    }
                    lv->contents = c2;
                }
                lv->leaf[lv->n] = n * 2 + side;
                lv->contents[lv->n] = c;
                lv->n++;
            }
        }
    }
    bsp_mem_free(stack);
    if (st != BSP_OK)
        return st;
    b->slot_leaf_base = 2 * root;
    size_t span = (size_t)(2 * max_node + 2 - 2 * root);
    b->slot_of_leaf = bsp_mem_array(span, sizeof *b->slot_of_leaf);
    b->outside = bsp_mem_calloc(lv->n, 1);
    if (!b->slot_of_leaf || !b->outside)
        return BSP_ERR_NOMEM;
    for (size_t i = 0; i < span; i++)
        b->slot_of_leaf[i] = -1;
    for (size_t i = 0; i < lv->n; i++)
        b->slot_of_leaf[lv->leaf[i] - b->slot_leaf_base] = (int32_t)i;
    return BSP_OK;
}

/* The cell of each leaf (its path's half-spaces inside the world's box
 * with a margin) as a brush; a side on the box marks the leaf outside,
 * every other side is pushed down the tree to record which leaves it
 * touches (bsp_faces_edge_fn), the adjacency the flood walks. */
static int bsp_faces_cell_adjacency(bsp_fbuild *b, const bsp_hull *h, const bsp_fleaves *lv)
{
    const bsp_model *m = b->m;
    int32_t root = h->root;
    int st = BSP_OK;
    const bsp_submodel *sm = &m->submodels[0];
    double lo[3], hi[3];
    for (int k = 0; k < 3; k++) {
        lo[k] = sm->mins[k] - BSP_FACES_BOX_MARGIN;
        hi[k] = sm->maxs[k] + BSP_FACES_BOX_MARGIN;
    }
    bsp_dplane *planes = bsp_mem_array(h->depth + 6 + 1, sizeof *planes);
    if (!planes)
        return BSP_ERR_NOMEM;
    for (size_t i = 0; i < lv->n && st == BSP_OK; i++) {
        int np = 0;
        for (int32_t up = lv->leaf[i]; up >= 0 && np < (int)h->depth + 1; up = lv->parent[up / 2]) {
            bsp_dplane p = bsp_faces_model_plane(m, m->nodes[up / 2].plane);
            if (up % 2 == 0) { /* front side: the cell is behind the flipped plane */
                for (int k = 0; k < 3; k++)
                    p.normal[k] = -p.normal[k];
                p.dist = -p.dist;
            }
            planes[np++] = p;
            if (up / 2 == root)
                break;
        }
        for (int k = 0; k < 3; k++) {
            bsp_dplane a = {{0, 0, 0}, hi[k]}, c = {{0, 0, 0}, -lo[k]};
            a.normal[k] = 1;
            c.normal[k] = -1;
            planes[np++] = a;
            planes[np++] = c;
        }
        bsp_brush *cell = NULL;
        int defect = 0;
        st = bsp_brush_from_planes(planes, np, lv->contents[i], &b->pool, &cell, &defect);
        if (st != BSP_OK || !cell)
            continue; /* a cell without volume has no neighbours to reach */
        b->cell_slot = (int32_t)i;
        for (int s = 0; s < cell->num_sides && st == BSP_OK; s++) {
            const bsp_dplane *p = &b->pool.planes[cell->sides[s].plane];
            int on_box = 0;
            for (int k = 0; k < 3; k++)
                if ((fabs(p->normal[k] - 1) < 1e-9 && fabs(p->dist - hi[k]) < 1e-6) ||
                    (fabs(p->normal[k] + 1) < 1e-9 && fabs(p->dist + lo[k]) < 1e-6))
                    on_box = 1;
            if (on_box) {
                b->outside[i] = 1;
                continue;
            }
            bsp_winding *w = bsp_winding_copy(cell->sides[s].winding);
            if (!w) {
                st = BSP_ERR_NOMEM;
                break;
            }
            st = bsp_faces_push(m, root, w, p->normal, bsp_faces_edge_fn, b);
        }
        bsp_brush_free(cell);
    }
    bsp_mem_free(planes);
    if (st != BSP_OK)
        return st;
    return st;
}

/* Marks every leaf reachable from a leaf on the box through the
 * adjacency (both ways), breadth first. */
static int bsp_faces_flood(bsp_fbuild *b, const bsp_fleaves *lv)
{
    /* flood from the cells on the box through the adjacency (both ways) */
    size_t ns = lv->n;
    uint32_t *start = bsp_mem_calloc(ns + 1, sizeof *start);
    int32_t *adj = bsp_mem_array(b->num_edges, sizeof *adj);
    int32_t *queue = bsp_mem_array(ns, sizeof *queue);
    if (!start || !adj || !queue) {
        bsp_mem_free(start);
        bsp_mem_free(adj);
        bsp_mem_free(queue);
        return BSP_ERR_NOMEM;
    }
    for (size_t e = 0; e < b->num_edges; e++)
        start[b->edges[e] + 1]++;
    for (size_t i = 0; i < ns; i++)
        start[i + 1] += start[i];
    for (size_t e = 0; e < b->num_edges; e += 2) {
        int32_t a = b->edges[e], c = b->edges[e + 1];
        adj[start[a]++] = c;
        adj[start[c]++] = a;
    }
    for (size_t i = ns; i > 0; i--) /* the fill moved every start to the next one's */
        start[i] = start[i - 1];
    start[0] = 0;
    size_t qh = 0, qt = 0;
    for (size_t i = 0; i < ns; i++)
        if (b->outside[i])
            queue[qt++] = (int32_t)i;
    while (qh < qt) {
        int32_t a = queue[qh++];
        for (uint32_t k = start[a]; k < start[a + 1]; k++)
            if (!b->outside[adj[k]]) {
                b->outside[adj[k]] = 1;
                queue[qt++] = adj[k];
            }
    }
    bsp_mem_free(start);
    bsp_mem_free(adj);
    bsp_mem_free(queue);
    return BSP_OK;
}

/* Which leaves of the world's point hull the void outside the level
 * reaches (b->outside), as qbsp's outside fill: collect the leaves, find
 * which touch which through their cells, flood from the box. */
static int bsp_faces_flood_outside(bsp_fbuild *b, const bsp_hull *h, bsp_fleaves *lv)
{
    int st = bsp_faces_collect_leaves(b, h, lv);
    if (st == BSP_OK)
        st = bsp_faces_cell_adjacency(b, h, lv);
    if (st == BSP_OK)
        st = bsp_faces_flood(b, lv);
    return st;
}

/* Drops the world's fragments that face the outside void, unless the
 * level encloses nothing or a point entity stands outside (a leak). */
static int bsp_faces_remove_outside(bsp_fbuild *b, const bsp_map *map, const bsp_hull *h, int *removed)
{
    *removed = 0;
    if (h->root < 0)
        return BSP_OK;
    bsp_fleaves lv = {NULL, NULL, NULL, 0};
    int st = bsp_faces_flood_outside(b, h, &lv);
    if (st == BSP_OK) {
        int any_inside = 0, leak = 0;
        for (size_t i = 0; i < lv.n; i++)
            any_inside |= !b->outside[i];
        for (int e = 0; e < map->num_entities; e++) {
            const bsp_map_entity *ent = &map->entities[e];
            const char *org = ent->num_brushes == 0 ? bsp_map_value(map, ent, "origin") : NULL;
            double p[3];
            char *end;
            if (!org)
                continue;
            p[0] = strtod(org, &end);
            p[1] = strtod(end, &end);
            p[2] = strtod(end, &end);
            if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]))
                continue;
            int c;
            int32_t leaf = bsp_faces_leaf_of_point(b->m, h->root, p, &c);
            if (!bsp_faces_solid_like(c) && b->outside[b->slot_of_leaf[leaf - b->slot_leaf_base]])
                leak = 1;
        }
        if (any_inside && !leak) {
            size_t k = 0;
            for (size_t f = 0; f < b->num_frags; f++) {
                bsp_ffrag *fr = &b->frags[f];
                int32_t slot = fr->submodel == 0 && fr->leaf >= 0 ? b->slot_of_leaf[fr->leaf - b->slot_leaf_base] : -1;
                if (slot >= 0 && b->outside[slot]) {
                    bsp_winding_free(fr->w);
                    continue;
                }
                b->frags[k++] = *fr;
            }
            b->num_frags = k;
            *removed = 1;
        }
    }
    bsp_mem_free(lv.leaf);
    bsp_mem_free(lv.contents);
    bsp_mem_free(lv.parent);
    return st;
}

/* ---- the result ----------------------------------------------------------------------- */

static int bsp_faces_cmp(const void *pa, const void *pb)
{
    const bsp_ffrag *a = pa, *b = pb;
    if (a->submodel != b->submodel)
        return a->submodel < b->submodel ? -1 : 1;
    if (a->leaf != b->leaf)
        return a->leaf < b->leaf ? -1 : 1;
    return a->order < b->order ? -1 : a->order > b->order;
}

static bsp_face_set *bsp_faces_assemble(bsp_fbuild *b, int removed, bsp_error *err)
{
    size_t nv = 0;
    for (size_t f = 0; f < b->num_frags; f++)
        nv += (size_t)b->frags[f].w->num_points;
    qsort(b->frags, b->num_frags, sizeof *b->frags, bsp_faces_cmp);
    size_t head = (sizeof(bsp_face_set) + 15) & ~(size_t)15;
    size_t faces_bytes = b->num_frags * sizeof(bsp_face);
    size_t bytes = head + faces_bytes + nv * 3 * sizeof(float);
    unsigned char *block = bsp_mem_alloc(bytes);
    if (!block) {
        bsp_fail(err, BSP_ERR_NOMEM, 0, "faces: out of memory for %zu faces", b->num_frags);
        return NULL;
    }
    bsp_face_set *set = (bsp_face_set *)block;
    bsp_face *faces = (bsp_face *)(block + head);
    float *verts = (float *)(block + head + faces_bytes);
    size_t v = 0;
    for (size_t f = 0; f < b->num_frags; f++) {
        const bsp_ffrag *fr = &b->frags[f];
        const bsp_dplane *p = &b->pool.planes[fr->plane];
        bsp_face *out = &faces[f];
        out->leaf = fr->leaf;
        out->submodel = fr->submodel;
        out->contents = fr->contents;
        out->leaf_contents = fr->leaf_contents;
        for (int k = 0; k < 3; k++)
            out->normal[k] = (float)p->normal[k];
        out->dist = (float)p->dist;
        out->first_vertex = (uint32_t)v;
        out->num_vertices = (uint32_t)fr->w->num_points;
        for (int i = 0; i < fr->w->num_points; i++, v++)
            for (int k = 0; k < 3; k++)
                verts[v * 3 + k] = (float)fr->w->points[i][k];
    }
    set->faces = faces;
    set->num_faces = b->num_frags;
    set->vertices = verts;
    set->num_vertices = nv;
    set->outside_removed = removed;
    set->dropped = b->dropped;
    return set;
}

static void bsp_faces_release(bsp_fbuild *b)
{
    for (size_t i = 0; i < b->num_brushes; i++)
        bsp_brush_free(b->brushes[i]);
    for (size_t f = 0; f < b->num_frags; f++)
        bsp_winding_free(b->frags[f].w);
    bsp_mem_free(b->brushes);
    bsp_mem_free(b->brush_submodel);
    bsp_mem_free(b->frags);
    bsp_mem_free(b->edges);
    bsp_mem_free(b->outside);
    bsp_mem_free(b->slot_of_leaf);
    bsp_plane_pool_free(&b->pool);
}

bsp_face_set *bsp_faces_build(const bsp_model *m, const char *map_text, size_t len, bsp_error *err)
{
    bsp_error_clear(err);
    if (!m || (!map_text && len)) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "faces: NULL model or text");
        return NULL;
    }
    bsp_map map;
    if (bsp_map_parse(map_text, len, &map, err) != BSP_OK)
        return NULL;
    bsp_face_set *set = bsp_faces_from_map(m, &map, err);
    bsp_map_free(&map);
    return set;
}

bsp_face_set *bsp_faces_from_map(const bsp_model *m, const bsp_map *map, bsp_error *err)
{
    bsp_fbuild b;
    memset(&b, 0, sizeof b);
    b.m = m;
    bsp_plane_pool_init(&b.pool);
    int st = BSP_OK;
    bsp_face_set *set = NULL;
    if ((uint32_t)map->num_submodels != m->num_submodels) {
        bsp_fail(err, BSP_ERR_RANGE, 0, "faces: the text has %d submodels, the model %u",
                 map->num_submodels, m->num_submodels);
        goto done;
    }
    for (uint32_t s = 0; s < m->num_submodels; s++) {
        if (!bsp_model_point_hull(m, (int)s)) {
            bsp_fail(err, BSP_ERR_NO_HULL, 0, "faces: submodel %u has no point hull", s);
            goto done;
        }
    }
    for (int e = 0; e < map->num_entities && st == BSP_OK; e++) {
        const bsp_map_entity *ent = &map->entities[e];
        if (ent->submodel < 0)
            continue;
        for (int k = 0; k < ent->num_brushes && st == BSP_OK; k++) {
            const bsp_map_brush *mb = &map->brushes[ent->first_brush + k];
            bsp_brush *br = NULL;
            int defect = 0;
            st = bsp_brush_from_map(&map->sides[mb->first_side], mb->num_sides, mb->line, &b.pool, &br,
                                    &defect);
            if (st != BSP_OK || !br)
                continue; /* degenerate brushes are dropped, as by the compiler */
            if (bsp_hull_contents(br->contents, 0) == BSP_CONTENTS_EMPTY) {
                bsp_brush_free(br); /* clip brushes are not seen */
                continue;
            }
            size_t cap = b.cap_brushes;
            if (bsp_mem_reserve((void **)&b.brushes, &b.cap_brushes, b.num_brushes + 1, sizeof *b.brushes) ||
                bsp_mem_reserve((void **)&b.brush_submodel, &cap, b.num_brushes + 1,
                                sizeof *b.brush_submodel)) {
                bsp_brush_free(br);
                st = BSP_ERR_NOMEM;
                break;
            }
            b.brushes[b.num_brushes] = br;
            b.brush_submodel[b.num_brushes] = ent->submodel;
            b.num_brushes++;
        }
    }
    /* clip every side by the other brushes near it (a grid over the
     * bounds: all pairs took 35 s of a 40 s compile of 10,000 brushes) */
    bsp_brush_grid grid;
    size_t *near = NULL, tests = 0;
    if (st == BSP_OK) {
        near = bsp_mem_array(b.num_brushes, sizeof *near);
        if (!near || bsp_grid_build(&grid, b.brushes, b.num_brushes, BSP_FACES_EPSILON, 0) != BSP_OK) {
            bsp_mem_free(near);
            near = NULL;
            st = BSP_ERR_NOMEM;
        }
    }
    /* Copies of one brush (same planes and contents, grid.same): clipping
     * a face by an earlier copy keeps it as it is (it lies on the copy's
     * same-facing side), and a later copy in the same submodel removes all
     * of it. So a brush with such a later copy has no faces and its earlier
     * copies need no clipping: a stack of n copies costs n, not n^2. */
    int32_t *seen = NULL; /* per group: 1 + submodel of the nearest later copy */
    uint8_t *skip = NULL;
    if (st == BSP_OK && (!(seen = bsp_mem_calloc(b.num_brushes, sizeof *seen)) ||
                         !(skip = bsp_mem_calloc(b.num_brushes, 1))))
        st = BSP_ERR_NOMEM;
    for (size_t i = b.num_brushes; i-- > 0 && st == BSP_OK;) {
        size_t g = grid.same[i];
        int c = bsp_hull_contents(b.brushes[i]->contents, 0);
        skip[i] = (uint8_t)(seen[g] == b.brush_submodel[i] + 1 && bsp_faces_hides(c, c));
        seen[g] = b.brush_submodel[i] + 1;
    }
    for (size_t i = 0; i < b.num_brushes && st == BSP_OK; i++) {
        if (skip[i])
            continue;
        size_t num_near = bsp_grid_near(&grid, b.brushes, i, near, &tests), n = 0;
        for (size_t q = 0; q < num_near; q++)
            if (!(grid.same[near[q]] == grid.same[i] && near[q] < i))
                near[n++] = near[q];
        for (int s = 0; s < b.brushes[i]->num_sides && st == BSP_OK; s++)
            st = bsp_faces_side_fragments(&b, i, s, near, n);
    }
    bsp_mem_free(seen);
    bsp_mem_free(skip);
    if (near) {
        bsp_mem_free(near);
        bsp_grid_free(&grid);
    }
    /* push the fragments into the point hull's leaves */
    size_t clipped = b.num_frags;
    for (size_t f = 0; f < clipped && st == BSP_OK; f++) {
        b.pending = b.frags[f];
        b.frags[f].w = NULL;
        const bsp_hull *h = bsp_model_point_hull(m, b.pending.submodel);
        st = bsp_faces_push(m, h->root, b.pending.w, b.pool.planes[b.pending.plane].normal, bsp_faces_emit,
                            &b);
    }
    if (st == BSP_OK) {
        memmove(b.frags, b.frags + clipped, (b.num_frags - clipped) * sizeof *b.frags);
        b.num_frags -= clipped;
    }
    int removed = 0;
    if (st == BSP_OK)
        st = bsp_faces_remove_outside(&b, map, bsp_model_point_hull(m, 0), &removed);
    if (st == BSP_OK)
        set = bsp_faces_assemble(&b, removed, err);
    else
        bsp_fail(err, st, 0, "faces: out of memory");
done:
    bsp_faces_release(&b);
    return set;
}

void bsp_faces_free(bsp_face_set *s)
{
    bsp_mem_free(s);
}
