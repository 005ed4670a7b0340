/* Dynamic objects in a static tree, one frame at a time (FAQ 1.15).
 *
 * Each frame starts from the static hull alone and the objects are inserted
 * as points: one front/back test per node down the tree. FAQ 1.15 warns
 * that an object modelled as a point is misplaced when its body spans a
 * partition plane; a sphere that reaches the other side of a plane on the
 * way down is therefore followed down that side too. The walk stops at the
 * world's object cells (world.h: a cut of the tree made at create time,
 * regions a few objects across), not at the leaves: an object is
 * referenced in every cell it reaches, the cells it reaches are a cover of
 * the sphere, so two overlapping spheres always share a cell, and so do a
 * query sphere and every object it overlaps. Most objects reach one cell
 * and find it in the insertion grid without a walk. The leaf-exact facts
 * (home leaf, draw order) are found below the cell when they are asked for:
 * most frames never ask, and a walk to the leaf per object was most of the
 * frame's cost when objects were kept in leaves.
 *
 * Cleanup is the FAQ's observation made O(1): no static node is ever the
 * child of a dynamic one, so all dynamic nodes go at once. Each cell's block
 * carries the frame it was written in; begin_frame bumps the frame and
 * resets a few counters, and a block with an old stamp reads as empty.
 *
 * Every walk keeps an explicit stack (FAQ 1.23) on the caller's stack,
 * sized by BSP_MAX_DEPTH, which create checks the hull against. */
#include "world.h"
#include "brushtrace.h"

#include "mem.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* ---- creation ------------------------------------------------------------ */

static int bsp_world_valid_contents(int32_t c)
{
    return c <= BSP_CONTENTS_EMPTY && c >= BSP_CONTENTS_SKY;
}

typedef struct bsp_world_hull_shape {
    int32_t lo, hi;
    uint32_t depth;
    size_t leaves;
} bsp_world_hull_shape;

/* Walks a hull once: checks indices, order and contents, finds the node
 * range, depth and leaf count, and fills the world's records when given
 * (indexed from the range's low end, which is the root). A node reached
 * twice (a shared subtree) is refused, so the walk is linear in the hull's
 * size. */
static int bsp_world_walk_hull(const bsp_model *m, const bsp_hull *h, const char *what,
                               bsp_world_hull_shape *shape, bsp_wnode *out, bsp_error *err)
{
    shape->lo = shape->hi = h->root;
    shape->depth = 0;
    shape->leaves = 1;
    if (h->root < 0) {
        if (!bsp_world_valid_contents(h->root))
            return bsp_fail(err, BSP_ERR_CONTENTS, 0, "%s: root contents %d unknown", what,
                            (int)h->root);
        return BSP_OK;
    }
    if ((uint32_t)h->root >= m->num_nodes)
        return bsp_fail(err, BSP_ERR_HULL, 0, "%s: root %d out of range (%u nodes)", what,
                        (int)h->root, m->num_nodes);
    int32_t stack[BSP_MAX_DEPTH + 1];
    uint32_t level[BSP_MAX_DEPTH + 1];
    size_t sp = 0, visited = 0;
    shape->leaves = 0;
    stack[sp] = h->root;
    level[sp++] = 1;
    if (out)
        out[0].parent = -1;
    while (sp > 0) {
        sp--;
        int32_t n = stack[sp];
        uint32_t lv = level[sp];
        if (++visited > m->num_nodes)
            return bsp_fail(err, BSP_ERR_NODE, 0, "%s: node %d reached twice", what, (int)n);
        if (lv > shape->depth)
            shape->depth = lv;
        if (lv > BSP_MAX_DEPTH)
            return bsp_fail(err, BSP_ERR_DEPTH, 0, "%s: deeper than %d nodes", what,
                            BSP_MAX_DEPTH);
        const bsp_node *node = &m->nodes[n];
        if (node->plane < 0 || (uint32_t)node->plane >= m->num_planes)
            return bsp_fail(err, BSP_ERR_NODE, 0, "%s: node %d plane %d out of range", what,
                            (int)n, (int)node->plane);
        if (out) {
            bsp_wnode *r = &out[n - h->root];
            const bsp_plane *pl = &m->planes[node->plane];
            memcpy(r->normal, pl->normal, sizeof r->normal);
            r->dist = pl->dist;
            r->cell = -1;
        }
        for (int side = 0; side < 2; side++) {
            int32_t c = node->child[side];
            if (c < 0) {
                if (!bsp_world_valid_contents(c))
                    return bsp_fail(err, BSP_ERR_CONTENTS, 0, "%s: node %d child %d contents %d",
                                    what, (int)n, side, (int)c);
                shape->leaves++;
                if (out)
                    out[n - h->root].child[side] = c;
                continue;
            }
            if ((uint32_t)c >= m->num_nodes)
                return bsp_fail(err, BSP_ERR_NODE, 0, "%s: node %d child %d out of range", what,
                                (int)n, (int)c);
            if (c <= n)
                return bsp_fail(err, BSP_ERR_CHILD_ORDER, 0, "%s: node %d child %d not after it",
                                what, (int)n, (int)c);
            if (c > shape->hi)
                shape->hi = c;
            if (out) {
                out[n - h->root].child[side] = c - h->root;
                out[c - h->root].parent = (n - h->root) * 2 + side;
            }
            stack[sp] = c;
            level[sp++] = lv + 1;
        }
    }
    return BSP_OK;
}

/* A submodel's class from its entity's classname, as Quake's QuakeC gives
 * it a solid type: trigger_* are SOLID_TRIGGER (touched, never blocking),
 * func_illusionary SOLID_NOT (neither); everything else (doors, plats,
 * trains, buttons, walls) SOLID_BSP. Without an entity list: solid. */
static int bsp_world_default_collision(const bsp_model *m, int submodel)
{
    const char *cls = bsp_entity_value(m, bsp_model_submodel_entity(m, submodel), "classname");
    if (!cls)
        return BSP_COLLIDE_SOLID;
    if (strncmp(cls, "trigger_", 8) == 0)
        return BSP_COLLIDE_TOUCH;
    if (strcmp(cls, "func_illusionary") == 0)
        return BSP_COLLIDE_NONE;
    return BSP_COLLIDE_SOLID;
}

/* The insertion grid: an entry grid (entry_grid.h) whose cells are grown
 * by BSP_WORLD_GRID_REACH, so that a sphere of smaller reach whose center
 * lies in a cell reaches one side only of every plane above the cell's
 * node, with the insertion walk's float arithmetic. When that node lies
 * in an object cell, the sphere reaches that cell alone; else its walk
 * from that node reaches the cells the walk from the root would, and its
 * center the same home cell. Cells hold local node indices (never a leaf).
 * The reach covers the objects of most games (a player box's bounding
 * sphere is 36 units); larger ones start at the root. */
#define BSP_WORLD_GRID_REACH 49.0f
/* Cells grown by the reach skip less of the tree than the point queries'
 * grid does, so fewer of them do as well: 16,384 (64 KB) stay in L2 where
 * the 65,536 of a point grid missed it on every insertion. */
#define BSP_WORLD_GRID_CELLS 16384u

static void bsp_world_grid_build(bsp_world *w, size_t cells)
{
    memset(&w->grid, 0, sizeof w->grid);
    w->grid_reach = 0.0f;
    if (cells == 0)
        return;
    w->grid.entry = (int32_t *)(void *)(w->nodes + w->num_nodes);
    bsp_entry_grid_build_grown(w->model, w->hull_index, &w->grid, cells, BSP_WORLD_GRID_REACH, 1);
    if (w->grid.dim[0] == 0)
        return;
    size_t n = (size_t)w->grid.dim[0] * (size_t)w->grid.dim[1] * (size_t)w->grid.dim[2];
    for (size_t i = 0; i < n; i++)
        w->grid.entry[i] -= w->node_lo;
    w->grid_reach = BSP_WORLD_GRID_REACH;
}

/* The box [b[0..2], b[3..5]] cut to one side of the node's plane: each
 * bound tightened as far as the plane allows given the box's other
 * extents (an axial plane moves one face; an oblique one may move several,
 * less than the region shrinks). A box left empty collapses to a face. */
static void bsp_world_clip_box(const float in[6], const bsp_wnode *p, int side, float out[6])
{
    double sign = side ? -1.0 : 1.0, d = sign * p->dist, n[3];
    for (int k = 0; k < 3; k++)
        n[k] = sign * p->normal[k];
    memcpy(out, in, 6 * sizeof *out);
    /* the side is n . x >= d */
    for (int k = 0; k < 3; k++) {
        if (n[k] == 0.0)
            continue;
        double most = 0.0;
        for (int j = 0; j < 3; j++)
            if (j != k)
                most += n[j] > 0.0 ? n[j] * in[3 + j] : n[j] * in[j];
        double b = (d - most) / n[k];
        if (n[k] > 0.0 && b > out[k])
            out[k] = (float)b;
        if (n[k] < 0.0 && b < out[3 + k])
            out[3 + k] = (float)b;
    }
    for (int k = 0; k < 3; k++)
        if (out[k] > out[3 + k])
            out[3 + k] = out[k];
}

/* The cut into object cells (world.h): nodes in preorder, each region's
 * bounding box from its parent's (inside the level's bounds grown by
 * BSP_WORLD_CELL_GROW, which the objects of a game stay in); the first
 * node on each path whose box is at most cell_size across on every axis
 * is a cell, the nodes below it lie in that cell, and a leaf whose parent
 * is above the cut is a cell of its own. The size (world.h): a cell much
 * larger than the grown insertion grid cells mostly holds them whole, so
 * that most insertions need no walk, and much larger than the objects it
 * is seldom straddled; the pair loop's cubes (below) keep a crowded cell
 * cheap. Measured on the rival bench's 10,000 spheres of radius 4-48
 * (callgrind, per frame): 2,048 units against 1,024 and 3,072 on E1M1,
 * gen3000 and a terrain, the fewest instructions and misses taken
 * together; at 2,048 units E1M1 has 6 cells and its spheres reach 1.04
 * cells each (1.8 leaves), 82% of them found in the grid. */
#define BSP_WORLD_CELL_GROW 128.0f

static int bsp_world_cut(bsp_world *w)
{
    size_t n = w->num_nodes;
    float(*box)[6] = bsp_mem_array(n, sizeof *box);
    if (!box)
        return -1;
    float lo[3], hi[3];
    if (bsp_model_submodel_bounds(w->model, 0, lo, hi) != BSP_OK)
        for (int k = 0; k < 3; k++) {
            lo[k] = -BSP_MAX_COORD;
            hi[k] = BSP_MAX_COORD;
        }
    for (int k = 0; k < 3; k++) {
        box[0][k] = lo[k] - BSP_WORLD_CELL_GROW;
        box[0][3 + k] = hi[k] + BSP_WORLD_CELL_GROW;
    }
    w->num_cells = 0;
    for (size_t i = 0; i < n; i++) {
        bsp_wnode *node = &w->nodes[i];
        int32_t up = node->parent;
        if (i > 0) {
            node->cell = -1;
            if (up < 0)
                continue; /* a record no walk reaches */
            const bsp_wnode *p = &w->nodes[up >> 1];
            if (p->cell >= 0) {
                node->cell = p->cell;
                continue;
            }
            bsp_world_clip_box(box[up >> 1], p, up & 1, box[i]);
        }
        float ext = 0.0f;
        for (int k = 0; k < 3; k++)
            ext = box[i][3 + k] - box[i][k] > ext ? box[i][3 + k] - box[i][k] : ext;
        if (ext <= w->cell_size) {
            node->cell = i == 0 ? (int32_t)bsp_world_root_cell(w) : up;
            w->num_cells++;
        } else {
            node->cell = -1;
            w->num_cells += (size_t)(node->child[0] < 0) + (size_t)(node->child[1] < 0);
        }
    }
    bsp_mem_free(box);
    return 0;
}

bsp_world *bsp_world_create_cells(const bsp_model *m, const bsp_hull *h, float cell_size, bsp_error *err)
{
    bsp_error_clear(err);
    if (!m || !h) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "bsp_world_create: %s is NULL", m ? "hull" : "model");
        return NULL;
    }
    if (!bsp_model_owns_hull(m, h) || (size_t)(h - m->hulls) >= m->num_hulls) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "bsp_world_create: hull is not a submodel 0 hull of the model");
        return NULL;
    }
    int hull_index = (int)(h - m->hulls);
    bsp_world_hull_shape shape;
    if (bsp_world_walk_hull(m, h, "world hull", &shape, NULL, err) != BSP_OK)
        return NULL;
    /* Submodel hulls are walked by traces and contents: the same bound on
     * their depth keeps those walks on the stack too. */
    for (uint32_t s = 1; s < m->num_submodels; s++) {
        bsp_world_hull_shape sub;
        char what[48];
        snprintf(what, sizeof what, "submodel %u hull %d", s, hull_index);
        if (bsp_world_walk_hull(m, &m->hulls[s * m->num_hulls + (uint32_t)hull_index], what, &sub,
                                NULL, err) != BSP_OK)
            return NULL;
    }

    /* traces walk the model's packed nodes, which only a built or loaded
     * model has */
    if (m->num_nodes > 0 && !m->qnodes) {
        bsp_fail(err, BSP_ERR_ARGUMENT, 0,
                 "bsp_world_create: model has no qnodes (build it with bsp_model_build or load it)");
        return NULL;
    }
    bsp_world *w = bsp_mem_calloc(1, sizeof *w);
    if (!w) {
        bsp_fail(err, BSP_ERR_NOMEM, 0, "bsp_world_create: out of memory");
        return NULL;
    }
    w->model = m;
    w->hull = h;
    w->hull_index = hull_index;
    w->root = h->root;
    w->depth = shape.depth;
    w->num_leaves = shape.leaves;
    w->frame = 1;
    w->cell_size = cell_size;
    w->num_cells = 1;
    if (h->root >= 0) {
        w->node_lo = shape.lo;
        w->num_nodes = (size_t)(shape.hi - shape.lo) + 1;
        w->num_slots = 2 * w->num_nodes + 1; /* the last: the root as a cell */
    } else {
        w->num_slots = 1;
    }
    /* records on 64-byte lines: two per line, none split; then the
     * insertion grid's cells */
    size_t cells = h->root >= 0 ? bsp_entry_grid_cells_for(w->num_nodes) : 0;
    cells = cells < BSP_WORLD_GRID_CELLS ? cells : BSP_WORLD_GRID_CELLS;
    w->num_records = w->num_nodes + 2 + (cells * sizeof(int32_t) + sizeof *w->nodes - 1) / sizeof *w->nodes;
    w->nodes_block = bsp_mem_array(w->num_records, sizeof *w->nodes);
    w->cells = bsp_mem_calloc(w->num_slots, sizeof *w->cells);
    w->touched = bsp_mem_array(w->num_slots, sizeof *w->touched);
    w->placements = bsp_mem_calloc(m->num_submodels, sizeof *w->placements);
    w->placed = bsp_mem_array(m->num_submodels, sizeof *w->placed);
    w->cell_levels = bsp_mem_calloc(2 * w->num_slots, sizeof *w->cell_levels);
    w->leaf_start = bsp_mem_array(w->num_slots + 1, sizeof *w->leaf_start);
    w->version = 1;
    atomic_init(&w->index_version, 0u);
    atomic_init(&w->draw_version, 0u);
    atomic_init(&w->index_lock, 0);
    if (!w->nodes_block || !w->cells || !w->touched || !w->placements || !w->placed ||
        !w->cell_levels || !w->leaf_start) {
        bsp_world_free(w);
        bsp_fail(err, BSP_ERR_NOMEM, 0, "bsp_world_create: out of memory");
        return NULL;
    }
    for (uint32_t s = 0; s < m->num_submodels; s++)
        w->placements[s].collision = bsp_world_default_collision(m, (int)s);
    uintptr_t at = ((uintptr_t)w->nodes_block + 63) & ~(uintptr_t)63;
    w->nodes = (bsp_wnode *)at;
    if (h->root >= 0) {
        /* unreachable records inside the range stay inert leaves */
        for (size_t i = 0; i < w->num_nodes; i++) {
            memset(&w->nodes[i], 0, sizeof w->nodes[i]);
            w->nodes[i].child[0] = w->nodes[i].child[1] = BSP_CONTENTS_SOLID;
            w->nodes[i].parent = -1;
        }
        bsp_world_walk_hull(m, h, "world hull", &shape, w->nodes, NULL);
        if (bsp_world_cut(w) != 0) {
            bsp_world_free(w);
            bsp_fail(err, BSP_ERR_NOMEM, 0, "bsp_world_create: out of memory");
            return NULL;
        }
        bsp_world_grid_build(w, cells);
    }
    return w;
}

bsp_world *bsp_world_create(const bsp_model *m, const bsp_hull *h, bsp_error *err)
{
    return bsp_world_create_cells(m, h, BSP_WORLD_CELL_SIZE, err);
}

void bsp_world_free(bsp_world *w)
{
    if (!w)
        return;
    bsp_mem_free(w->nodes_block);
    bsp_mem_free(w->cells);
    bsp_mem_free(w->touched);
    bsp_mem_free(w->placements);
    bsp_mem_free(w->placed);
    bsp_mem_free(w->ids);
    bsp_mem_free(w->objects);
    bsp_mem_free(w->refs);
    bsp_mem_free(w->pool_spheres);
    bsp_mem_free(w->entries);
    bsp_mem_free(w->buckets);
    bsp_mem_free(w->levels);
    bsp_mem_free(w->orders);
    bsp_mem_free(w->cell_levels);
    bsp_mem_free(w->draw_objects);
    bsp_mem_free(w->leaf_start);
    bsp_mem_free(w);
}

void bsp_world_begin_frame(bsp_world *w)
{
    if (!w)
        return;
    w->num_objects = 0;
    w->num_refs = 0;
    w->pool_used = 0;
    w->num_touched = 0;
    w->num_placed = 0;
    if (++w->version == 0)
        w->version = 1; /* 0 is the indexes' "never built" */
    if (++w->frame == 0) {
        /* The stamp wrapped: a list stamped 2^32 frames ago would read as
         * current. Once in 2^32 frames the stamps are cleared for real. */
        for (size_t i = 0; i < w->num_slots; i++)
            w->cells[i].stamp = 0;
        for (uint32_t s = 0; s < w->model->num_submodels; s++)
            w->placements[s].stamp = 0;
        for (size_t i = 0; i < w->cap_ids; i++)
            w->ids[i].stamp = 0;
        w->frame = 1;
    }
}

/* ---- insertion --------------------------------------------------------------- */

/* Does a sphere whose center lies at signed distance d from a plane, with
 * radius r (margin included), reach the front / back side? Points on the
 * plane belong to the front: the sphere reaches the front when
 * d + r >= 0 and the back when d - r < 0, which for finite floats are
 * exactly -d <= r and d < r (a difference is zero only for equal
 * operands), the forms used here. */
static inline int bsp_world_reaches_front(float d, float r) { return -d <= r; }
static inline int bsp_world_reaches_back(float d, float r) { return d < r; }

static inline int bsp_world_add_ref(bsp_world *w, uint32_t slot)
{
    if (w->num_refs == w->cap_refs &&
        bsp_mem_reserve((void **)&w->refs, &w->cap_refs, w->num_refs + 1, sizeof *w->refs) != 0)
        return -1;
    w->refs[w->num_refs++] = slot;
    return 0;
}

/* Room for `need` more pool entries in both pool arrays. A frame's use of
 * the pool varies more than its object count (blocks that moved leave
 * gaps), so growth goes to twice what is needed, not just past it: after
 * the first frames the pool then has room for the ups and downs. */
static int bsp_world_pool_reserve(bsp_world *w, size_t need)
{
    if (w->pool_used + need <= w->pool_cap)
        return 0;
    size_t cap = w->pool_cap ? w->pool_cap : 256;
    while (cap < 2 * (w->pool_used + need)) {
        if (cap > SIZE_MAX / 2 / sizeof *w->pool_spheres)
            return -1;
        cap *= 2;
    }
    bsp_wsphere *s = bsp_mem_realloc(w->pool_spheres, cap * sizeof *s);
    if (!s)
        return -1;
    w->pool_spheres = s;
    w->pool_cap = cap;
    return 0;
}

/* Appends an object's entry to the cell's block. */
static int bsp_world_cell_append(bsp_world *w, uint32_t slot, const bsp_wsphere *s)
{
    bsp_wcell *l = &w->cells[slot];
    if (l->stamp != w->frame) {
        /* Objects move little between frames: a cell also reached last
         * frame starts with room for as many as it held then, so that its
         * block seldom has to move. Room first, so that a failure leaves
         * the cell untouched. */
        uint32_t cap = 4;
        if (l->stamp == w->frame - 1)
            while (cap < l->count)
                cap *= 2;
        if (bsp_world_pool_reserve(w, cap) != 0)
            return -1;
        l->stamp = w->frame;
        l->start = (uint32_t)w->pool_used;
        l->count = 0;
        l->cap = cap;
        w->pool_used += cap;
        w->touched[w->num_touched++] = slot;
    } else if (l->count == l->cap) {
        uint32_t cap = l->cap * 2;
        if ((size_t)l->start + l->cap == w->pool_used) {
            if (bsp_world_pool_reserve(w, cap - l->cap) != 0)
                return -1;
            w->pool_used += cap - l->cap;
        } else {
            if (bsp_world_pool_reserve(w, cap) != 0)
                return -1;
            memcpy(&w->pool_spheres[w->pool_used], &w->pool_spheres[l->start],
                   l->count * sizeof *w->pool_spheres);
            l->start = (uint32_t)w->pool_used;
            w->pool_used += cap;
        }
        l->cap = cap;
    }
    w->pool_spheres[l->start + l->count] = *s;
    l->count++;
    return 0;
}

/* The cells a sphere reaches below local node `start`, which lies above
 * the cut, walked on a stack (back side first: the front child is walked
 * first), and in *home the cell its center's walk reaches. */
static int bsp_world_collect(bsp_world *w, uint32_t start, const float c[3], float reach, uint32_t *home)
{
    const bsp_wnode *nodes = w->nodes;
    uint32_t n = start;
    for (;;) {
        const bsp_wnode *node = &nodes[n];
        uint32_t side = bsp_wnode_dist(node, c) < 0.0f;
        int32_t child = node->child[side];
        if (child < 0 || nodes[child].cell >= 0) {
            *home = n * 2 + side;
            break;
        }
        n = (uint32_t)child;
    }
    uint32_t stack[BSP_MAX_DEPTH + 1];
    size_t sp = 0;
    stack[sp++] = start;
    while (sp > 0) {
        n = stack[--sp];
        const bsp_wnode *node = &nodes[n];
        float d = bsp_wnode_dist(node, c);
        int reach_side[2] = {bsp_world_reaches_front(d, reach), bsp_world_reaches_back(d, reach)};
        for (int side = 1; side >= 0; side--) {
            if (!reach_side[side])
                continue;
            int32_t child = node->child[side];
            if (child >= 0 && nodes[child].cell < 0)
                stack[sp++] = (uint32_t)child;
            else if (bsp_world_add_ref(w, n * 2 + (uint32_t)side) != 0)
                return -1;
        }
    }
    return 0;
}

/* ---- the frame's ids ------------------------------------------------------- */

static size_t bsp_world_id_slot(uint32_t id, size_t cap)
{
    /* Fibonacci hashing: consecutive ids spread over the table */
    return (size_t)((id * 2654435769u) >> 7) & (cap - 1);
}

static int bsp_world_id_taken(const bsp_world *w, uint32_t id)
{
    if (w->cap_ids == 0)
        return 0;
    for (size_t i = bsp_world_id_slot(id, w->cap_ids);; i = (i + 1) & (w->cap_ids - 1)) {
        const bsp_wid *e = &w->ids[i];
        if (e->stamp != w->frame)
            return 0;
        if (e->id == id)
            return 1;
    }
}

static void bsp_world_id_put(bsp_wid *ids, size_t cap, uint32_t frame, uint32_t id)
{
    size_t i = bsp_world_id_slot(id, cap);
    while (ids[i].stamp == frame)
        i = (i + 1) & (cap - 1);
    ids[i].stamp = frame;
    ids[i].id = id;
}

/* Room in the id set for one more object (at most half full), before any
 * other change, so that a failure leaves the world as it was. */
static int bsp_world_id_reserve(bsp_world *w)
{
    if (2 * (w->num_objects + 1) <= w->cap_ids)
        return 0;
    size_t cap = w->cap_ids ? 2 * w->cap_ids : 64;
    if (cap > SIZE_MAX / sizeof *w->ids)
        return -1;
    bsp_wid *ids = bsp_mem_calloc(cap, sizeof *ids);
    if (!ids)
        return -1;
    for (size_t k = 0; k < w->num_objects; k++)
        bsp_world_id_put(ids, cap, w->frame, w->objects[k].id);
    bsp_mem_free(w->ids);
    w->ids = ids;
    w->cap_ids = cap;
    return 0;
}

/* Room for the crowded cells' index (world.h) with every reference of
 * the frame in one: entries for all of them, buckets for up to 4 per
 * entry plus one per level (fine cubes, and a sparse level's coarse ones
 * besides), coarse orders, and the levels of as many cells as could be
 * crowded. None while no cell can be. */
static int bsp_world_index_reserve(bsp_world *w)
{
    size_t n = w->num_refs;
    if (n <= BSP_WORLD_INDEX_MIN || n <= w->index_room)
        return 0;
    size_t levels = BSP_WORLD_LEVELS * (n / (BSP_WORLD_INDEX_MIN + 1) + 1);
    if (bsp_mem_reserve((void **)&w->entries, &w->cap_entries, n, sizeof *w->entries) != 0 ||
        bsp_mem_reserve((void **)&w->buckets, &w->cap_buckets, 8 * n + 2 * levels, sizeof *w->buckets) != 0 ||
        bsp_mem_reserve((void **)&w->orders, &w->cap_orders, n, sizeof *w->orders) != 0 ||
        bsp_mem_reserve((void **)&w->levels, &w->cap_levels, levels, sizeof *w->levels) != 0)
        return -1;
    w->index_room = n;
    return 0;
}

/* Links the object's references into their cells and records it; on
 * failure undoes the links made, leaving the world as it was. */
static int bsp_world_commit(bsp_world *w, uint32_t id, const float c[3], float radius,
                            const float half[3], float round, uint32_t home, size_t first)
{
    int box = half[0] != 0.0f || half[1] != 0.0f || half[2] != 0.0f;
    if (bsp_world_index_reserve(w) != 0)
        return -1;
    uint32_t low = w->refs[first];
    for (size_t i = first + 1; i < w->num_refs; i++)
        low = w->refs[i] < low ? w->refs[i] : low;
    bsp_wsphere sph = {{c[0], c[1], c[2]}, radius, (uint32_t)w->num_objects,
                       low | (box ? BSP_WORLD_LOW_BOX : 0u)};
    for (size_t i = first; i < w->num_refs; i++) {
        if (bsp_world_cell_append(w, w->refs[i], &sph) == 0)
            continue;
        /* this object is the last entry of every cell it reached so far;
         * a cell left empty was first reached by it and reads as
         * untouched again */
        for (size_t j = first; j < i; j++) {
            bsp_wcell *l = &w->cells[w->refs[j]];
            if (--l->count == 0) {
                l->stamp = 0;
                w->num_touched--;
            }
        }
        return -1;
    }
    /* the cells are linked in walk order (which decides the order of
     * first reach); the list is kept ascending, for the pair loop's merge */
    uint32_t *r = &w->refs[first];
    size_t nr = w->num_refs - first;
    for (size_t i = 1; i < nr; i++) {
        uint32_t v = r[i];
        size_t j = i;
        for (; j > 0 && r[j - 1] > v; j--)
            r[j] = r[j - 1];
        r[j] = v;
    }
    bsp_wobject *o = &w->objects[w->num_objects++];
    memcpy(o->center, c, sizeof o->center);
    o->radius = radius;
    memcpy(o->half, half, sizeof o->half);
    o->round = round;
    o->id = id;
    o->first_ref = (uint32_t)first;
    o->num_refs = (uint32_t)nr;
    o->low_ref = low;
    o->pad[0] = o->pad[1] = 0;
    o->home = home;
    o->flags = box ? BSP_WORLD_OBJECT_BOX : 0u;
    bsp_world_id_put(w->ids, w->cap_ids, w->frame, id);
    if (++w->version == 0)
        w->version = 1;
    return 0;
}

/* A box's half sizes need no check: bsp_world_insert_box makes them from
 * ordered finite bounds whose centre, checked here, is finite, and then
 * they are finite and >= 0. */
static int bsp_world_check_object(uint32_t id, const float c[3], float radius)
{
    if (!bsp_finite3(c) || !isfinite(radius))
        return BSP_ERR_NONFINITE;
    if (radius < 0.0f || id == BSP_WORLD_NO_ID)
        return BSP_ERR_RANGE;
    return BSP_OK;
}

/* Radius of the sphere around a rounded box, rounded up. */
static float bsp_world_bound(const float *half, float radius)
{
    if (!half)
        return radius;
    double h2 = (double)half[0] * half[0] + (double)half[1] * half[1] + (double)half[2] * half[2];
    return nextafterf((float)sqrt(h2), INFINITY) + radius;
}

/* The cells of object i among the group's, into refs, and its home cell:
 * one cell found in the insertion grid when the grid cell's node lies in
 * a cell, else the walk from that node (or from the root) to the cut. */
static int bsp_world_place(bsp_world *w, const float c[3], float reach, int32_t grid_cell, uint32_t *home)
{
    if (w->root < 0) {
        *home = 0;
        return bsp_world_add_ref(w, 0);
    }
    uint32_t start = grid_cell >= 0 ? (uint32_t)w->grid.entry[grid_cell] : 0;
    int32_t cell = w->nodes[start].cell;
    if (cell >= 0) {
        *home = (uint32_t)cell;
        return bsp_world_add_ref(w, (uint32_t)cell);
    }
    return bsp_world_collect(w, start, c, reach, home);
}

/* n objects: object i is (ids[i], centers[3i..], halves[3i..] or a sphere
 * when halves is NULL, radii[i]), one after the other, in order. A group's
 * grid cells are found first and the loads that miss (the grid cell's
 * node, the id set's slot) are asked for a few objects ahead. */
#define BSP_WORLD_GROUP 16
#define BSP_WORLD_AHEAD 4

static int bsp_world_insert_shapes(bsp_world *w, const uint32_t *ids, const float *centers,
                                   const float *halves, const float *radii, size_t n,
                                   size_t *inserted)
{
    static const float no_half[3] = {0, 0, 0};
    int32_t grid_cell[BSP_WORLD_GROUP];
    float bound[BSP_WORLD_GROUP], reach[BSP_WORLD_GROUP];
    size_t done = 0;
    int status = BSP_OK;
    while (done < n && status == BSP_OK) {
        size_t g = n - done < BSP_WORLD_GROUP ? n - done : BSP_WORLD_GROUP;
        for (size_t j = 0; j < g; j++) {
            size_t i = done + j;
            int s = bsp_world_check_object(ids[i], &centers[3 * i], radii[i]);
            if (s != BSP_OK) {
                g = j;
                status = s;
                break;
            }
            bound[j] = bsp_world_bound(halves ? &halves[3 * i] : NULL, radii[i]);
            reach[j] = bound[j] + BSP_WORLD_MARGIN;
            grid_cell[j] = w->root >= 0 && reach[j] < w->grid_reach
                               ? bsp_entry_grid_cell(&w->grid, &centers[3 * i]) : -1;
            if (j < BSP_WORLD_AHEAD && grid_cell[j] >= 0)
                BSP_PREFETCH(&w->grid.entry[grid_cell[j]]);
        }
        size_t j = 0;
        for (; j < g; j++) {
            size_t i = done + j;
            if (j + BSP_WORLD_AHEAD < g) {
                if (grid_cell[j + BSP_WORLD_AHEAD] >= 0)
                    BSP_PREFETCH(&w->grid.entry[grid_cell[j + BSP_WORLD_AHEAD]]);
                if (w->cap_ids > 0)
                    BSP_PREFETCH(&w->ids[bsp_world_id_slot(ids[i + BSP_WORLD_AHEAD], w->cap_ids)]);
            }
            if (bsp_world_id_taken(w, ids[i])) {
                status = BSP_ERR_DUPLICATE;
                break;
            }
            if (w->num_objects >= (size_t)INT32_MAX || w->num_refs >= UINT32_MAX / 2 ||
                w->pool_used >= UINT32_MAX / 4 || bsp_world_id_reserve(w) != 0 ||
                (w->num_objects == w->cap_objects &&
                 bsp_mem_reserve((void **)&w->objects, &w->cap_objects, w->num_objects + 1,
                                 sizeof *w->objects) != 0) ||
                (w->num_objects >= w->cap_draw &&
                 bsp_mem_reserve((void **)&w->draw_objects, &w->cap_draw, w->cap_objects,
                                 sizeof *w->draw_objects) != 0)) {
                status = BSP_ERR_NOMEM;
                break;
            }
            const float *c = &centers[3 * i];
            const float *half = halves ? &halves[3 * i] : no_half;
            size_t first = w->num_refs;
            uint32_t home = 0;
            if (bsp_world_place(w, c, reach[j], grid_cell[j], &home) != 0 ||
                bsp_world_commit(w, ids[i], c, bound[j], half, radii[i], home, first) != 0) {
                w->num_refs = first;
                status = BSP_ERR_NOMEM;
                break;
            }
        }
        done += j;
        if (j < g)
            break;
    }
    if (inserted)
        *inserted = done;
    return status;
}

int bsp_world_insert_many(bsp_world *w, const uint32_t *ids, const float *centers,
                          const float *radii, size_t n, size_t *inserted)
{
    if (inserted)
        *inserted = 0;
    if (!w || (n > 0 && (!ids || !centers || !radii)))
        return BSP_ERR_ARGUMENT;
    return bsp_world_insert_shapes(w, ids, centers, NULL, radii, n, inserted);
}

int bsp_world_insert(bsp_world *w, uint32_t id, const float center[3], float radius)
{
    if (!w || !center)
        return BSP_ERR_ARGUMENT;
    return bsp_world_insert_shapes(w, &id, center, NULL, &radius, 1, NULL);
}

int bsp_world_insert_box(bsp_world *w, uint32_t id, const float mins[3], const float maxs[3])
{
    if (!w || !mins || !maxs)
        return BSP_ERR_ARGUMENT;
    if (!bsp_finite3(mins) || !bsp_finite3(maxs))
        return BSP_ERR_NONFINITE;
    float c[3], half[3], round = 0.0f;
    for (int k = 0; k < 3; k++) {
        if (mins[k] > maxs[k])
            return BSP_ERR_RANGE;
        c[k] = 0.5f * (mins[k] + maxs[k]);
        /* the box kept covers [mins, maxs] whatever the rounding of c */
        float lo = c[k] - mins[k], hi = maxs[k] - c[k];
        half[k] = lo > hi ? lo : hi;
        while (c[k] - half[k] > mins[k] || c[k] + half[k] < maxs[k])
            half[k] = nextafterf(half[k], INFINITY);
    }
    return bsp_world_insert_shapes(w, &id, c, half, &round, 1, NULL);
}

/* ---- looking objects up -------------------------------------------------- */

uint32_t bsp_world_home_leaf(const bsp_world *w, uint32_t cell, const float p[3])
{
    int32_t n = bsp_world_cell_node(w, cell);
    if (n < 0)
        return cell;
    for (;;) {
        const bsp_wnode *node = &w->nodes[n];
        uint32_t side = bsp_wnode_dist(node, p) < 0.0f;
        if (node->child[side] < 0)
            return (uint32_t)n * 2 + side;
        n = node->child[side];
    }
}

/* Leaves of the whole tree that the sphere (c, reach) reaches: the leaves
 * the insertion walk would reach if it went down to the leaves. */
static uint32_t bsp_world_count_leaves(const bsp_world *w, const float c[3], float reach)
{
    if (w->root < 0)
        return 1;
    uint32_t stack[BSP_MAX_DEPTH + 1], count = 0;
    size_t sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const bsp_wnode *node = &w->nodes[stack[--sp]];
        float d = bsp_wnode_dist(node, c);
        int reach_side[2] = {bsp_world_reaches_front(d, reach), bsp_world_reaches_back(d, reach)};
        for (int side = 0; side < 2; side++) {
            if (!reach_side[side])
                continue;
            if (node->child[side] < 0)
                count++;
            else
                stack[sp++] = (uint32_t)node->child[side];
        }
    }
    return count;
}

bsp_world_object bsp_world_get_object(const bsp_world *w, size_t index)
{
    bsp_world_object r;
    memset(&r, 0, sizeof r);
    if (!w) {
        r.status = BSP_ERR_ARGUMENT;
        return r;
    }
    if (index >= w->num_objects) {
        r.status = BSP_ERR_RANGE;
        return r;
    }
    const bsp_wobject *o = &w->objects[index];
    r.status = BSP_OK;
    r.id = o->id;
    memcpy(r.center, o->center, sizeof r.center);
    r.radius = o->round;
    memcpy(r.half_extents, o->half, sizeof r.half_extents);
    uint32_t home = bsp_world_home_leaf(w, o->home, o->center);
    r.leaf = bsp_world_leaf_id(w, home);
    r.contents = bsp_world_slot_contents(w, home);
    r.num_leaves = bsp_world_count_leaves(w, o->center, o->radius + BSP_WORLD_MARGIN);
    r.flags = o->flags;
    if (r.contents == BSP_CONTENTS_SOLID)
        r.flags |= BSP_WORLD_OBJECT_IN_SOLID;
    if (r.num_leaves > 1)
        r.flags |= BSP_WORLD_OBJECT_STRADDLES;
    return r;
}

bsp_world_info bsp_world_get_info(const bsp_world *w)
{
    bsp_world_info info;
    memset(&info, 0, sizeof info);
    if (!w)
        return info;
    info.frame = w->frame - 1;
    info.num_objects = w->num_objects;
    info.num_references = w->num_refs;
    info.num_cells_used = w->num_touched;
    info.num_cells = w->num_cells;
    info.num_leaves = w->num_leaves;
    info.num_submodels_placed = w->num_placed;
    info.bytes = sizeof *w + w->num_records * sizeof *w->nodes +
                 w->num_slots * (sizeof *w->cells + sizeof *w->touched) +
                 w->model->num_submodels * (sizeof *w->placements + sizeof *w->placed) +
                 w->cap_objects * sizeof *w->objects + w->cap_refs * sizeof *w->refs +
                 w->pool_cap * sizeof *w->pool_spheres +
                 w->cap_ids * sizeof *w->ids + w->cap_entries * sizeof *w->entries +
                 w->cap_buckets * sizeof *w->buckets + w->cap_levels * sizeof *w->levels +
                 w->cap_orders * sizeof *w->orders +
                 w->num_slots * 2 * sizeof *w->cell_levels + (w->num_slots + 1) * sizeof *w->leaf_start +
                 w->cap_draw * sizeof *w->draw_objects;
    return info;
}

/* ---- the crowded cells' index ---------------------------------------------------- */

/* Slack of the sweep's interval ends and of the cubes' width over the
 * exact overlap test: the ends, offsets and distances are rounded
 * differently (up to a few ulps of 65536, 1/128 each) */
#define BSP_WORLD_BIN_SLACK (4.0f * BSP_WORLD_MARGIN)

/* The width that holds every overlapping pair of spheres of radius up to
 * rmax in one cube or two neighbours. */
static double bsp_world_bin_width(float rmax)
{
    return 2.0 * rmax * (1.0 + 1e-3) + BSP_WORLD_BIN_SLACK;
}

static inline uint64_t bsp_world_cube_key(uint32_t x, uint32_t y, uint32_t z)
{
    return (uint64_t)x | (uint64_t)y << 21 | (uint64_t)z << 42;
}

/* Fibonacci hashing of a cube key, the high half of the product. */
static inline uint32_t bsp_world_cube_hash(uint64_t key, uint32_t mask)
{
    return (uint32_t)((key * 0x9E3779B97F4A7C15ull) >> 32) & mask;
}

/* A level's bucket of cube (x, y, z) (world.h). */
static inline uint32_t bsp_world_cube_bucket(const bsp_wlevel *lv, uint32_t x, uint32_t y, uint32_t z)
{
    return lv->dense ? x + lv->dim0 * y + lv->dim01 * z
                     : bsp_world_cube_hash(bsp_world_cube_key(x, y, z), lv->mask);
}

/* Cube coordinate of v on an axis of a level: (v - lo) * scale rounded
 * down, clamped to 0 .. BSP_WORLD_CUBE_MAX. Float subtraction and product
 * are monotone, so a larger v never gets a smaller cube. */
static inline uint32_t bsp_world_cube_coord(float v, float lo, float scale)
{
    float f = (v - lo) * scale;
    return f <= 0.0f ? 0u : f >= (float)BSP_WORLD_CUBE_MAX ? BSP_WORLD_CUBE_MAX : (uint32_t)f;
}

/* Level (0: the largest radii) of radius r in a cell whose largest is rmax. */
static inline uint32_t bsp_world_level_of(float r, float rmax)
{
    uint32_t k = 0;
    for (float t = rmax * 0.25f; k + 1 < BSP_WORLD_LEVELS && r < t; t *= 0.25f)
        k++;
    return k;
}

/* A level's cubes of side width over its centers up to hi[]: returns 0
 * when dense and they would be more than 4 per object. */
static int bsp_world_level_grid(bsp_wlevel *lv, const float hi[3], double width, int dense, uint32_t count)
{
    lv->scale = (float)(1.0 / width);
    double cubes = 1.0;
    for (int a = 0; a < 3; a++) {
        lv->hi[a] = bsp_world_cube_coord(hi[a], lv->lo[a], lv->scale);
        cubes *= (double)lv->hi[a] + 1.0;
    }
    if (dense && cubes > 4.0 * count)
        return 0;
    lv->dense = (uint32_t)dense;
    lv->dim0 = lv->hi[0] + 1;
    lv->dim01 = lv->dim0 * (lv->hi[1] + 1);
    uint32_t buckets = 2;
    if (dense)
        buckets = (uint32_t)cubes;
    else
        while (buckets < 2 * count)
            buckets *= 2;
    lv->mask = buckets - 1;
    return 1;
}

/* The counting pass of a level's sort: start[h + 1] = objects of bucket
 * h, then their prefix sums in start[h + 1], so that start[h] is bucket
 * h's start. Returns the sum of the squared counts of the buckets. */
static double bsp_world_level_count(const bsp_wlevel *lv, const bsp_wsphere *sph, uint32_t n, uint32_t k,
                                    float rmax, uint32_t *start)
{
    uint32_t buckets = lv->mask + 1;
    memset(start, 0, (buckets + 1) * sizeof *start);
    for (uint32_t i = 0; i < n; i++) {
        if (bsp_world_level_of(sph[i].radius, rmax) != k)
            continue;
        const float *c = sph[i].center;
        start[bsp_world_cube_bucket(lv, bsp_world_cube_coord(c[0], lv->lo[0], lv->scale),
                                    bsp_world_cube_coord(c[1], lv->lo[1], lv->scale),
                                    bsp_world_cube_coord(c[2], lv->lo[2], lv->scale)) + 1]++;
    }
    double sq = 0.0;
    for (uint32_t h = 0; h < buckets; h++) {
        sq += (double)start[h + 1] * start[h + 1];
        start[h + 1] += start[h];
    }
    return sq;
}

/* A level's coarse grid (world.h): cubes 4 times as wide as its own, or
 * wider by 1.25 steps until they are at most 4 per object over the
 * centers' box; its entries listed by coarse cube (a counting sort,
 * entry order within a cube). */
static void bsp_world_level_coarse(bsp_world *w, bsp_wlevel *lv, const float hi[3], double width, uint32_t *nb)
{
    double cubes;
    for (;;) {
        lv->cscale = (float)(1.0 / width);
        cubes = 1.0;
        for (int a = 0; a < 3; a++) {
            lv->chi[a] = bsp_world_cube_coord(hi[a], lv->lo[a], lv->cscale);
            cubes *= (double)lv->chi[a] + 1.0;
        }
        if (cubes <= 4.0 * lv->count)
            break;
        width *= 1.25;
    }
    lv->cdim0 = lv->chi[0] + 1;
    lv->cdim01 = lv->cdim0 * (lv->chi[1] + 1);
    uint32_t nc = (uint32_t)cubes;
    lv->cstart = *nb;
    lv->corder = lv->first;
    uint32_t *start = &w->buckets[*nb], *order = &w->orders[lv->corder];
    *nb += nc + 1;
    memset(start, 0, (nc + 1) * sizeof *start);
    const bsp_wentry *en = &w->entries[lv->first];
    for (int pass = 0; pass < 2; pass++) {
        for (uint32_t p = 0; p < lv->count; p++) {
            const float *c = en[p].s.center;
            uint32_t b = bsp_world_cube_coord(c[0], lv->lo[0], lv->cscale) +
                         lv->cdim0 * bsp_world_cube_coord(c[1], lv->lo[1], lv->cscale) +
                         lv->cdim01 * bsp_world_cube_coord(c[2], lv->lo[2], lv->cscale);
            if (pass == 0)
                start[b + 1]++;
            else
                order[start[b]++] = p;
        }
        if (pass == 0)
            for (uint32_t b = 0; b < nc; b++)
                start[b + 1] += start[b];
    }
    for (uint32_t b = nc; b > 0; b--)
        start[b] = start[b - 1];
    start[0] = 0;
}

/* The index of one cell of n > BSP_WORLD_INDEX_MIN objects: its levels
 * appended to w->levels, its entries to w->entries at *ne, buckets at
 * *nb. A counting sort by bucket per level (block order kept), then an
 * insertion sort by cube within each bucket, which holds about one cube. */
static void bsp_world_index_cell(bsp_world *w, uint32_t slot, uint32_t *ne, uint32_t *nb, uint32_t *nl)
{
    const bsp_wcell *l = &w->cells[slot];
    const bsp_wsphere *sph = &w->pool_spheres[l->start];
    uint32_t n = l->count;
    float rmax = 0.0f;
    for (uint32_t i = 0; i < n; i++)
        rmax = sph[i].radius > rmax ? sph[i].radius : rmax;
    uint32_t count[BSP_WORLD_LEVELS] = {0};
    float lrmax[BSP_WORLD_LEVELS] = {0}, lo[BSP_WORLD_LEVELS][3], hi[BSP_WORLD_LEVELS][3];
    for (uint32_t i = 0; i < n; i++) {
        uint32_t k = bsp_world_level_of(sph[i].radius, rmax);
        const float *c = sph[i].center;
        if (count[k]++ == 0) {
            memcpy(lo[k], c, sizeof lo[k]);
            memcpy(hi[k], c, sizeof hi[k]);
        }
        for (int a = 0; a < 3; a++) {
            lo[k][a] = c[a] < lo[k][a] ? c[a] : lo[k][a];
            hi[k][a] = c[a] > hi[k][a] ? c[a] : hi[k][a];
        }
        lrmax[k] = sph[i].radius > lrmax[k] ? sph[i].radius : lrmax[k];
    }
    w->cell_levels[2 * slot] = *nl;
    w->cell_levels[2 * slot + 1] = 0;
    for (uint32_t k = 0; k < BSP_WORLD_LEVELS; k++) {
        if (count[k] == 0)
            continue;
        bsp_wlevel *lv = &w->levels[(*nl)++];
        w->cell_levels[2 * slot + 1]++;
        memcpy(lv->lo, lo[k], sizeof lv->lo);
        lv->rmax = lrmax[k];
        lv->first = *ne;
        lv->count = count[k];
        /* Cubes as wide as the level's pairs need, or wider (up to 16
         * times) when that makes the centers' box a dense grid of at most
         * 4 cubes per object, unless the objects crowd a few of those
         * cubes (a sum of squared counts above 8 per object: the pair
         * tests grow with it). Else hashed cubes, the widest of the pairs'
         * width times 1, 2, 4 .. 64 that keeps that sum within 2 per
         * object (so that a sphere query or a trace looks up fewer cubes
         * where objects are sparse). */
        double width = bsp_world_bin_width(lrmax[k]), wd = width, crowd = 8.0 * count[k];
        while (wd <= 16.0 * width && !bsp_world_level_grid(lv, hi[k], wd, 1, count[k]))
            wd *= 1.25;
        uint32_t *start = &w->buckets[*nb];
        if (wd > 16.0 * width || bsp_world_level_count(lv, sph, n, k, rmax, start) > crowd) {
            wd = width;
            for (int j = 0; j < 6; j++) {
                bsp_world_level_grid(lv, hi[k], 2.0 * wd, 0, count[k]);
                if (bsp_world_level_count(lv, sph, n, k, rmax, start) > 0.25 * crowd)
                    break;
                wd *= 2.0;
            }
            bsp_world_level_grid(lv, hi[k], wd, 0, count[k]);
            bsp_world_level_count(lv, sph, n, k, rmax, start);
        }
        uint32_t buckets = lv->mask + 1;
        lv->bucket = *nb;
        *nb += buckets + 1;
        *ne += count[k];
        bsp_wentry *en = &w->entries[lv->first];
        /* each start[h] counts up through its bucket, ending at the next
         * bucket's start */
        for (uint32_t i = 0; i < n; i++) {
            if (bsp_world_level_of(sph[i].radius, rmax) != k)
                continue;
            const float *c = sph[i].center;
            uint32_t x = bsp_world_cube_coord(c[0], lv->lo[0], lv->scale),
                     y = bsp_world_cube_coord(c[1], lv->lo[1], lv->scale),
                     z = bsp_world_cube_coord(c[2], lv->lo[2], lv->scale);
            bsp_wentry *e = &en[start[bsp_world_cube_bucket(lv, x, y, z)]++];
            e->s = sph[i];
            e->key = bsp_world_cube_key(x, y, z);
            e->id = w->objects[sph[i].object].id;
            e->pad = 0;
        }
        for (uint32_t h = buckets; h > 0; h--)
            start[h] = start[h - 1];
        start[0] = 0;
        for (uint32_t h = 0; h < buckets && !lv->dense; h++) {
            for (uint32_t p = start[h] + 1; p < start[h + 1]; p++) {
                bsp_wentry v = en[p];
                uint32_t q = p;
                for (; q > start[h] && en[q - 1].key > v.key; q--)
                    en[q] = en[q - 1];
                en[q] = v;
            }
        }
        bsp_world_level_coarse(w, lv, hi[k], 4.0 / lv->scale, nb);
    }
}

static void bsp_world_index_build(bsp_world *w)
{
    uint32_t ne = 0, nb = 0, nl = 0;
    for (size_t t = 0; t < w->num_touched; t++) {
        uint32_t slot = w->touched[t];
        if (w->cells[slot].count > BSP_WORLD_INDEX_MIN)
            bsp_world_index_cell(w, slot, &ne, &nb, &nl);
    }
}

/* Objects of the frame by home leaf slot (draw order): a counting sort
 * over the slots, insertion order within a leaf. Each object's home leaf
 * is found below its cell and kept in its pad[0]. */
static void bsp_world_draw_index_build(bsp_world *w)
{
    uint32_t *start = w->leaf_start;
    memset(start, 0, (w->num_slots + 1) * sizeof *start);
    for (size_t k = 0; k < w->num_objects; k++) {
        bsp_wobject *o = &w->objects[k];
        o->pad[0] = bsp_world_home_leaf(w, o->home, o->center);
        start[o->pad[0] + 1]++;
    }
    for (size_t s = 0; s < w->num_slots; s++)
        start[s + 1] += start[s];
    for (size_t k = w->num_objects; k-- > 0;)
        w->draw_objects[--start[w->objects[k].pad[0] + 1]] = (uint32_t)k;
    for (size_t s = 0; s < w->num_slots; s++)
        start[s] = start[s + 1];
    start[w->num_slots] = (uint32_t)w->num_objects;
}

/* A const world's caches (world.h): the index a query needs is built by
 * the first caller of the frame under a spin lock, and published with a
 * release store that the others' acquire load sees. The world itself was
 * never defined const (bsp_world_create allocates it). */
static void bsp_world_need(const bsp_world *cw, int draw)
{
    bsp_world *w = (bsp_world *)cw;
    atomic_uint *v = draw ? &w->draw_version : &w->index_version;
    if (atomic_load_explicit(v, memory_order_acquire) == w->version)
        return;
    while (atomic_exchange_explicit(&w->index_lock, 1, memory_order_acquire) != 0)
        ;
    if (atomic_load_explicit(v, memory_order_relaxed) != w->version) {
        if (draw)
            bsp_world_draw_index_build(w);
        else
            bsp_world_index_build(w);
        atomic_store_explicit(v, w->version, memory_order_release);
    }
    atomic_store_explicit(&w->index_lock, 0, memory_order_release);
}

void bsp_world_need_index(const bsp_world *w)
{
    bsp_world_need(w, 0);
}

void bsp_world_need_draw_index(const bsp_world *w)
{
    bsp_world_need(w, 1);
}

/* The entries [*a, *b) of a level's cube, empty when no object is in it. */
static inline void bsp_world_cube_find(const bsp_world *w, const bsp_wlevel *lv, uint32_t x, uint32_t y,
                                       uint32_t z, uint32_t *a, uint32_t *b)
{
    const uint32_t *start = &w->buckets[lv->bucket];
    uint32_t h = bsp_world_cube_bucket(lv, x, y, z);
    uint32_t p = start[h], e = start[h + 1];
    if (lv->dense) {
        *a = lv->first + p;
        *b = lv->first + e;
        return;
    }
    uint64_t key = bsp_world_cube_key(x, y, z);
    const bsp_wentry *en = &w->entries[lv->first];
    while (p < e && en[p].key < key)
        p++;
    uint32_t q = p;
    while (q < e && en[q].key == key)
        q++;
    *a = lv->first + p;
    *b = lv->first + q;
}

/* The objects of one cell that may reach the box [blo, bhi]: in an
 * indexed cell those of the cubes the box grown by each level's largest
 * radius covers (level by level, cubes z, y, x ascending; the level's
 * entries in order when that is fewer than its cubes), else the cell's
 * block in order. Yields each object at most once. */
typedef struct bsp_world_cands {
    const bsp_world *w;
    const bsp_wlevel *lv, *lv_end;
    float blo[3], bhi[3];
    uint32_t lo[3], hi[3], x, y, z;
    uint32_t p, e;
    int indexed, coarse;
    bsp_world_stats *stats;
} bsp_world_cands;

/* A level's cube range over the box grown by its largest radius, for
 * cubes of the given scale up to hi[]; returns the number of cubes, 0
 * when the box misses the level. */
static double bsp_world_cands_range(bsp_world_cands *k, float scale, const uint32_t hi[3])
{
    const bsp_wlevel *lv = k->lv;
    float grow = lv->rmax + BSP_WORLD_BIN_SLACK;
    double cubes = 1.0;
    for (int a = 0; a < 3; a++) {
        float lo = k->blo[a] - grow, up = k->bhi[a] + grow;
        if ((up - lv->lo[a]) * scale < 0.0f)
            return 0.0;
        k->lo[a] = bsp_world_cube_coord(lo, lv->lo[a], scale);
        k->hi[a] = bsp_world_cube_coord(up, lv->lo[a], scale);
        k->hi[a] = k->hi[a] < hi[a] ? k->hi[a] : hi[a];
        if (k->lo[a] > k->hi[a])
            return 0.0;
        cubes *= (double)(k->hi[a] - k->lo[a] + 1);
    }
    return cubes;
}

/* The entries of the current cube (x, y, z) in k->p .. k->e. */
static inline void bsp_world_cands_cube(bsp_world_cands *k)
{
    const bsp_wlevel *lv = k->lv;
    if (k->stats)
        k->stats->cubes++;
    if (!k->coarse) {
        bsp_world_cube_find(k->w, lv, k->x, k->y, k->z, &k->p, &k->e);
        return;
    }
    const uint32_t *start = &k->w->buckets[lv->cstart];
    uint32_t c = k->x + lv->cdim0 * k->y + lv->cdim01 * k->z;
    k->p = start[c];
    k->e = start[c + 1];
}

/* Sets up level lv's cubes; returns 0 when the box misses it. Its cubes
 * when the box covers up to 64, else its coarse ones; the whole level in
 * entry order when that is fewer than the cubes. */
static int bsp_world_cands_level(bsp_world_cands *k)
{
    const bsp_wlevel *lv = k->lv;
    k->coarse = 0;
    double cubes = bsp_world_cands_range(k, lv->scale, lv->hi);
    if (cubes == 0.0)
        return 0;
    if (cubes > 64.0) {
        k->coarse = 1;
        cubes = bsp_world_cands_range(k, lv->cscale, lv->chi);
        if (cubes == 0.0)
            return 0;
    }
    if (cubes >= (double)lv->count) {
        /* the whole level: one pass, no lookups */
        k->coarse = 0;
        k->p = lv->first;
        k->e = lv->first + lv->count;
        k->x = k->hi[0];
        k->y = k->hi[1];
        k->z = k->hi[2];
        return 1;
    }
    k->x = k->lo[0];
    k->y = k->lo[1];
    k->z = k->lo[2];
    bsp_world_cands_cube(k);
    return 1;
}

static void bsp_world_cands_begin(bsp_world_cands *k, const bsp_world *w, uint32_t slot,
                                  const bsp_wcell *l, const float blo[3], const float bhi[3],
                                  bsp_world_stats *stats)
{
    k->w = w;
    k->stats = stats;
    k->indexed = l->count > BSP_WORLD_INDEX_MIN;
    if (!k->indexed) {
        k->p = l->start;
        k->e = l->start + l->count;
        return;
    }
    memcpy(k->blo, blo, sizeof k->blo);
    memcpy(k->bhi, bhi, sizeof k->bhi);
    k->lv = &w->levels[w->cell_levels[2 * slot]];
    k->lv_end = k->lv + w->cell_levels[2 * slot + 1];
    k->p = k->e = 0;
    while (k->lv < k->lv_end && !bsp_world_cands_level(k))
        k->lv++;
}

/* The next candidate's pool entry, NULL when done. */
static inline const bsp_wsphere *bsp_world_cands_next(bsp_world_cands *k)
{
    const bsp_world *w = k->w;
    if (!k->indexed) {
        if (k->p == k->e)
            return NULL;
        if (k->stats)
            k->stats->visited++;
        return &w->pool_spheres[k->p++];
    }
    while (k->p == k->e) {
        if (k->lv == k->lv_end)
            return NULL;
        if (++k->x > k->hi[0]) {
            k->x = k->lo[0];
            if (++k->y > k->hi[1]) {
                k->y = k->lo[1];
                if (++k->z > k->hi[2]) {
                    do
                        k->lv++;
                    while (k->lv < k->lv_end && !bsp_world_cands_level(k));
                    continue;
                }
            }
        }
        bsp_world_cands_cube(k);
    }
    if (k->stats)
        k->stats->visited++;
    if (k->coarse)
        return &w->entries[k->lv->first + w->orders[k->lv->corder + k->p++]].s;
    return &w->entries[k->p++].s;
}

/* ---- pairs ---------------------------------------------------------------------- */

/* A pair that shares several cells is reported in the one with the
 * smallest slot: is the smallest slot both reach below `slot`? A merge of
 * the two ascending reference lists, integer work only, so the choice
 * cannot disagree with the insertion walk. */
static int bsp_world_share_lower_cell(const bsp_world *w, const bsp_wobject *a, const bsp_wobject *b,
                                      uint32_t slot)
{
    const uint32_t *ra = &w->refs[a->first_ref], *ea = ra + a->num_refs;
    const uint32_t *rb = &w->refs[b->first_ref], *eb = rb + b->num_refs;
    while (ra < ea && rb < eb && *ra < slot && *rb < slot) {
        if (*ra == *rb)
            return 1;
        if (*ra < *rb)
            ra++;
        else
            rb++;
    }
    return 0;
}

/* How a cell's pairs are found, by the number n of objects it holds:
 * - n <= BSP_WORLD_ALL_PAIRS: every pair, in block order;
 * - up to BSP_WORLD_SWEEP_MAX: sort and sweep along the axis the centers
 *   spread most (Baraff's sweep and prune on one axis);
 * - more: a grid of cubes over the centers' spread, as wide as the
 *   largest pair distance in the cell (twice its largest radius), so that
 *   every overlapping pair lies in one cube or in two neighbouring ones:
 *   each cube against itself and its 13 neighbours after it, the uniform
 *   grid broadphase, in the cell alone and on the caller's stack (with
 *   more cubes than twice the objects, or than BSP_WORLD_BIN_CUBES, the
 *   cubes are made wider: empty cubes cost too);
 * - more than BSP_WORLD_BIN_MAX (the stack room), up to
 *   BSP_WORLD_SLAB_MAX: the cell is cut into slabs one cube wide along
 *   the axis of widest spread, and runs of slabs holding up to half of
 *   BSP_WORLD_BIN_MAX go through the cubes with the next slab as a halo
 *   (its pairs with the run; its own pairs are the next run's);
 * - more, or when a slab and its halo hold more than BSP_WORLD_BIN_MAX
 *   (a pile): the cell's index (world.h), whose cubes follow each
 *   level's own largest radius, so that neither a crowd nor a few large
 *   objects among small ones make the cubes hold more than their
 *   neighbourhood overlaps.
 * The sizes measured fastest on E1M1, a generated level and a terrain. */
#define BSP_WORLD_ALL_PAIRS 24
#define BSP_WORLD_SWEEP_MAX 128
#define BSP_WORLD_BIN_MAX 2048
#define BSP_WORLD_BIN_CUBES 4096
#define BSP_WORLD_SLABS 1024
#define BSP_WORLD_SLAB_MAX 16384

typedef struct bsp_world_pair_sink {
    const bsp_world *w;
    bsp_world_pair *out;
    size_t cap, total;
    uint32_t slot;
    bsp_world_stats *stats; /* NULL: not counted */
    size_t tests;           /* sphere tests, counted always (a branch costs more) */
} bsp_world_pair_sink;

/* Entries ei and ej overlap as spheres: report them unless they are boxes that do not overlap or they
 * meet again in a lower cell, the earlier inserted object first. The
 * object records are read only when a box or a lower cell has to be
 * ruled out, and for a reported pair's ids. */
static inline void bsp_world_pair_found(bsp_world_pair_sink *k, const bsp_wsphere *ei,
                                        const bsp_wsphere *ej)
{
    const bsp_world *w = k->w;
    uint32_t oi = ei->object, oj = ej->object, li = ei->low, lj = ej->low;
    uint32_t lo = oi < oj ? oi : oj, hi = oi < oj ? oj : oi;
    const bsp_wobject *a = &w->objects[lo], *b = &w->objects[hi];
    if (((li | lj) & BSP_WORLD_LOW_BOX) &&
        !bsp_world_shapes_overlap(a->center, a->half, a->round, b->center, b->half, b->round))
        return;
    /* a cell below this one that both reach is below the lowest of each */
    if ((li & ~BSP_WORLD_LOW_BOX) < k->slot && (lj & ~BSP_WORLD_LOW_BOX) < k->slot &&
        bsp_world_share_lower_cell(w, a, b, k->slot))
        return;
    if (k->total < k->cap) {
        k->out[k->total].a = a->id;
        k->out[k->total].b = b->id;
    }
    k->total++;
}

/* The entries of a cell the cubes work on: sph[idx[0 .. n)], those from
 * halo on only paired with those before it. */
typedef struct bsp_world_bin_set {
    const bsp_wsphere *sph;
    const uint32_t *idx;
    uint32_t n, halo;
} bsp_world_bin_set;

/* The set's entries in cube order: the centers and radii in arrays of
 * their own, so that a cube's candidates are contiguous floats. */
typedef struct bsp_world_bin_sorted {
    float x[BSP_WORLD_BIN_MAX], y[BSP_WORLD_BIN_MAX], z[BSP_WORLD_BIN_MAX], r[BSP_WORLD_BIN_MAX];
    uint16_t order[BSP_WORLD_BIN_MAX]; /* place in the set */
} bsp_world_bin_sorted;

/* Every pair among the entries at sorted places pa .. pa_end (one cube)
 * and pb .. pb_end (cubes after it); with same, each pair of the first
 * range once. */
static inline void bsp_world_bin_pairs(bsp_world_pair_sink *sink, const bsp_world_bin_set *set,
                                       const bsp_world_bin_sorted *e, uint32_t pa, uint32_t pa_end, uint32_t pb,
                                       uint32_t pb_end, int same)
{
    for (uint32_t p = pa; p < pa_end; p++) {
        float xi = e->x[p], yi = e->y[p], zi = e->z[p], ri = e->r[p];
        sink->tests += pb_end - (same ? p + 1 : pb);
        for (uint32_t q = same ? p + 1 : pb; q < pb_end; q++) {
            float dx = xi - e->x[q], dy = yi - e->y[q], dz = zi - e->z[q], rr = ri + e->r[q];
            if (dx * dx + dy * dy + dz * dz > rr * rr)
                continue;
            uint32_t i = e->order[p], j = e->order[q];
            if (i >= set->halo && j >= set->halo)
                continue;
            bsp_world_pair_found(sink, &set->sph[set->idx[i]], &set->sph[set->idx[j]]);
        }
    }
}

/* Bounds of the centers and the largest radius of sph[idx[0 .. n)]. */
static float bsp_world_spread(const bsp_wsphere *sph, const uint32_t *idx, uint32_t n, float lo[3],
                              float hi[3])
{
    const bsp_wsphere *s0 = &sph[idx ? idx[0] : 0];
    float rmax = s0->radius;
    memcpy(lo, s0->center, 3 * sizeof *lo);
    memcpy(hi, s0->center, 3 * sizeof *hi);
    for (uint32_t i = 1; i < n; i++) {
        const bsp_wsphere *e = &sph[idx ? idx[i] : i];
        for (int a = 0; a < 3; a++) {
            lo[a] = e->center[a] < lo[a] ? e->center[a] : lo[a];
            hi[a] = e->center[a] > hi[a] ? e->center[a] : hi[a];
        }
        rmax = e->radius > rmax ? e->radius : rmax;
    }
    return rmax;
}


/* The cubes over a set (see BSP_WORLD_ALL_PAIRS): a counting sort of the
 * entries by cube (x fastest, then y, then z; set order within a cube),
 * then in that order each occupied cube against itself, its east
 * neighbour, the three to its north (west to east) and the nine above it
 * (south-west to north-east, rows of three). */
static void bsp_world_cell_bins(bsp_world_pair_sink *sink, const bsp_world_bin_set *set)
{
    uint16_t bin[BSP_WORLD_BIN_MAX], start[BSP_WORLD_BIN_CUBES + 1];
    bsp_world_bin_sorted e;
    uint32_t n = set->n;
    float lo[3], hi[3];
    double width = bsp_world_bin_width(bsp_world_spread(set->sph, set->idx, n, lo, hi));
    uint32_t dim[3], most = 2 * n < BSP_WORLD_BIN_CUBES ? 2 * n : BSP_WORLD_BIN_CUBES;
    for (;;) {
        double f[3], cubes = 1.0;
        for (int a = 0; a < 3; a++) {
            f[a] = ((double)hi[a] - lo[a]) / width + 1.0;
            cubes *= (double)(uint32_t)f[a];
        }
        if (cubes <= most) {
            for (int a = 0; a < 3; a++)
                dim[a] = (uint32_t)f[a];
            break;
        }
        width *= 1.25;
    }
    float scale = (float)(1.0 / width);
    uint32_t nx = dim[0], nxy = dim[0] * dim[1], nb = nxy * dim[2];
    memset(start, 0, (nb + 1) * sizeof *start);
    for (uint32_t i = 0; i < n; i++) {
        const float *c = set->sph[set->idx[i]].center;
        uint32_t k = 0, stride = 1;
        for (int a = 0; a < 3; a++) {
            uint32_t q = (uint32_t)((c[a] - lo[a]) * scale);
            k += (q < dim[a] ? q : dim[a] - 1) * stride;
            stride *= dim[a];
        }
        bin[i] = (uint16_t)k;
        start[k + 1]++;
    }
    for (uint32_t k = 0; k < nb; k++)
        start[k + 1] = (uint16_t)(start[k + 1] + start[k]);
    for (uint32_t i = 0; i < n; i++) {
        uint32_t p = start[bin[i]]++;
        const bsp_wsphere *s = &set->sph[set->idx[i]];
        e.order[p] = (uint16_t)i;
        e.x[p] = s->center[0];
        e.y[p] = s->center[1];
        e.z[p] = s->center[2];
        e.r[p] = s->radius;
    }
    /* each start moved to the next cube's: move them back */
    for (uint32_t k = nb; k > 0; k--)
        start[k] = start[k - 1];
    start[0] = 0;
    for (uint32_t a0 = 0; a0 < n;) {
        uint32_t k = bin[e.order[a0]], a1 = start[k + 1];
        uint32_t x = k % nx, y = k / nx % dim[1], z = k / nxy;
        bsp_world_bin_pairs(sink, set, &e, a0, a1, 0, a1, 1);
        uint32_t x0 = x > 0 ? x - 1 : x, x1 = x + 1 < dim[0] ? x + 1 : x;
        if (x1 > x)
            bsp_world_bin_pairs(sink, set, &e, a0, a1, a1, start[k + 2], 0);
        if (y + 1 < dim[1]) {
            uint32_t row = (y + 1) * nx + z * nxy;
            bsp_world_bin_pairs(sink, set, &e, a0, a1, start[row + x0], start[row + x1 + 1], 0);
        }
        if (z + 1 < dim[2])
            for (uint32_t yy = y > 0 ? y - 1 : y; yy <= y + 1 && yy < dim[1]; yy++) {
                uint32_t row = yy * nx + (z + 1) * nxy;
                bsp_world_bin_pairs(sink, set, &e, a0, a1, start[row + x0], start[row + x1 + 1], 0);
            }
        a0 = a1;
    }
}

/* Slab of an entry along the axis (see BSP_WORLD_ALL_PAIRS). */
static inline uint32_t bsp_world_slab(const bsp_wsphere *e, int axis, float lo, float scale, uint32_t slabs)
{
    uint32_t q = (uint32_t)((e->center[axis] - lo) * scale);
    return q < slabs ? q : slabs - 1;
}

/* A cell too crowded for one set of cubes but not for slabs of them:
 * runs of slabs, each with the slab after it as its halo. Returns 0,
 * having paired nothing, when a run of one slab does not fit with its
 * halo (objects piled on a few units): the cell's index pairs it then. */
static int bsp_world_cell_slabs(bsp_world_pair_sink *sink, const bsp_wsphere *sph, uint32_t n)
{
    uint32_t count[BSP_WORLD_SLABS + 1], idx[BSP_WORLD_BIN_MAX];
    float lo[3], hi[3];
    double width = bsp_world_bin_width(bsp_world_spread(sph, NULL, n, lo, hi));
    int axis = 0;
    for (int a = 1; a < 3; a++)
        if (hi[a] - lo[a] > hi[axis] - lo[axis])
            axis = a;
    while (((double)hi[axis] - lo[axis]) / width + 1.0 > BSP_WORLD_SLABS)
        width *= 2.0;
    uint32_t slabs = (uint32_t)(((double)hi[axis] - lo[axis]) / width + 1.0);
    float scale = (float)(1.0 / width);
    memset(count, 0, (slabs + 1) * sizeof *count);
    for (uint32_t i = 0; i < n; i++)
        count[bsp_world_slab(&sph[i], axis, lo[axis], scale, slabs)]++;
    for (int pass = 0; pass < 2; pass++) {
        for (uint32_t s0 = 0; s0 < slabs;) {
            uint32_t s1 = s0, run = 0;
            while (s1 < slabs && (s1 == s0 || run + count[s1] <= BSP_WORLD_BIN_MAX / 2))
                run += count[s1++];
            /* slabs s0 .. s1 - 1, halo s1 (count[slabs] is 0) */
            if (run + count[s1] > BSP_WORLD_BIN_MAX)
                return 0;
            if (pass == 1) {
                bsp_world_bin_set set = {sph, idx, 0, run};
                uint32_t m = 0, h = run;
                for (uint32_t i = 0; i < n; i++) {
                    uint32_t s = bsp_world_slab(&sph[i], axis, lo[axis], scale, slabs);
                    if (s >= s0 && s < s1)
                        idx[m++] = i;
                    else if (s == s1)
                        idx[h++] = i;
                }
                set.n = h;
                if (h > 0)
                    bsp_world_cell_bins(sink, &set);
            }
            s0 = s1;
        }
    }
    return 1;
}

/* Index entries a and b overlap as spheres: as bsp_world_pair_found, but
 * two spheres that meet in no lower cell are reported from the entries
 * alone. */
static inline void bsp_world_entry_pair_found(bsp_world_pair_sink *k, const bsp_wentry *a, const bsp_wentry *b)
{
    uint32_t la = a->s.low, lb = b->s.low;
    if (((la | lb) & BSP_WORLD_LOW_BOX) || (la < k->slot && lb < k->slot)) {
        bsp_world_pair_found(k, &a->s, &b->s);
        return;
    }
    if (k->total < k->cap) {
        int first = a->s.object < b->s.object;
        k->out[k->total].a = first ? a->id : b->id;
        k->out[k->total].b = first ? b->id : a->id;
    }
    k->total++;
}

/* Every pair among entries [a0, a1) and [b0, b1) of the index (with
 * same, each pair of the first range once). */
static inline void bsp_world_index_pairs_in(bsp_world_pair_sink *sink, const bsp_wentry *en, uint32_t a0,
                                            uint32_t a1, uint32_t b0, uint32_t b1, int same)
{
    for (uint32_t p = a0; p < a1; p++) {
        const bsp_wsphere *si = &en[p].s;
        float xi = si->center[0], yi = si->center[1], zi = si->center[2], ri = si->radius;
        uint32_t q = same ? p + 1 : b0;
        sink->tests += b1 - q;
        for (; q < b1; q++) {
            const bsp_wsphere *sj = &en[q].s;
            float dx = xi - sj->center[0], dy = yi - sj->center[1], dz = zi - sj->center[2],
                  rr = ri + sj->radius;
            if (dx * dx + dy * dy + dz * dz <= rr * rr)
                bsp_world_entry_pair_found(sink, &en[p], &en[q]);
        }
    }
}

/* The pairs of an indexed cell (world.h): in each level, cube by cube in
 * the entries' order, each cube against itself and then its 13
 * neighbours after it (x + 1; the row y + 1 from x - 1 to x + 1; the nine
 * of z + 1, y and x ascending), the uniform grid's half neighbourhood;
 * then each entry of a level against the cubes of every larger level its
 * sphere grown by that level's largest radius covers (a smaller sphere
 * than the level's largest: at most two cubes an axis), larger levels
 * first. */
static void bsp_world_index_pairs(bsp_world_pair_sink *sink, uint32_t slot)
{
    bsp_world_stats *stats = sink->stats;
    const bsp_world *w = sink->w;
    const bsp_wlevel *lvs = &w->levels[w->cell_levels[2 * slot]];
    uint32_t nl = w->cell_levels[2 * slot + 1];
    const bsp_wentry *en = w->entries;
    for (uint32_t k = 0; k < nl; k++) {
        const bsp_wlevel *lv = &lvs[k];
        uint32_t end = lv->first + lv->count;
        for (uint32_t p = lv->first; p < end;) {
            uint64_t key = en[p].key;
            uint32_t q = p + 1;
            while (q < end && en[q].key == key)
                q++;
            bsp_world_index_pairs_in(sink, en, p, q, p, q, 1);
            uint32_t x = (uint32_t)(key & BSP_WORLD_CUBE_MAX), y = (uint32_t)(key >> 21 & BSP_WORLD_CUBE_MAX),
                     z = (uint32_t)(key >> 42);
            if (lv->dense) {
                /* the neighbours as runs of buckets: x + 1, then the rows
                 * x - 1 .. x + 1 of (y + 1, z) and of (y - 1 .. y + 1, z + 1) */
                const uint32_t *start = &w->buckets[lv->bucket];
                uint32_t x0 = x > 0 ? x - 1 : x, x1 = x < lv->hi[0] ? x + 1 : x;
                uint32_t b = x + lv->dim0 * y + lv->dim01 * z;
                if (x1 > x)
                    bsp_world_index_pairs_in(sink, en, p, q, lv->first + start[b + 1], lv->first + start[b + 2],
                                             0);
                for (int row = 0; row < 4; row++) {
                    uint32_t ry = row == 0 ? y + 1 : y + (uint32_t)row - 2, rz = row == 0 ? z : z + 1;
                    if ((row == 1 && y == 0) || ry > lv->hi[1] || rz > lv->hi[2])
                        continue;
                    uint32_t r0 = x0 + lv->dim0 * ry + lv->dim01 * rz, r1 = x1 + lv->dim0 * ry + lv->dim01 * rz;
                    if (stats)
                        stats->cubes++;
                    bsp_world_index_pairs_in(sink, en, p, q, lv->first + start[r0], lv->first + start[r1 + 1],
                                             0);
                }
                p = q;
                continue;
            }
            for (int nb = 0; nb < 13; nb++) {
                /* nb 0: (1, 0, 0); 1-3: (-1..1, 1, 0); 4-12: (-1..1, -1..1, 1) */
                int dx = nb == 0 ? 1 : nb < 4 ? nb - 2 : (nb - 4) % 3 - 1;
                int dy = nb == 0 ? 0 : nb < 4 ? 1 : (nb - 4) / 3 - 1;
                int dz = nb < 4 ? 0 : 1;
                if ((dx < 0 && x == 0) || (dy < 0 && y == 0) || x + (uint32_t)(dx > 0) > lv->hi[0] ||
                    y + (uint32_t)(dy > 0) > lv->hi[1] || z + (uint32_t)dz > lv->hi[2])
                    continue;
                uint32_t b0, b1;
                if (stats)
                    stats->cubes++;
                bsp_world_cube_find(w, lv, x + (uint32_t)dx, y + (uint32_t)dy, z + (uint32_t)dz, &b0, &b1);
                if (b0 < b1)
                    bsp_world_index_pairs_in(sink, en, p, q, b0, b1, 0);
            }
            p = q;
        }
        for (uint32_t j = 0; j < k; j++) {
            const bsp_wlevel *big = &lvs[j];
            for (uint32_t p = lv->first; p < end; p++) {
                const bsp_wsphere *si = &en[p].s;
                float blo[3], bhi[3];
                for (int a = 0; a < 3; a++) {
                    blo[a] = si->center[a] - si->radius;
                    bhi[a] = si->center[a] + si->radius;
                }
                bsp_world_cands c;
                c.w = w;
                c.stats = stats;
                c.indexed = 1;
                memcpy(c.blo, blo, sizeof blo);
                memcpy(c.bhi, bhi, sizeof bhi);
                c.lv = big;
                c.lv_end = big + 1;
                c.p = c.e = 0;
                if (!bsp_world_cands_level(&c))
                    continue;
                const bsp_wsphere *sj;
                while ((sj = bsp_world_cands_next(&c)) != NULL) {
                    sink->tests++;
                    if (bsp_world_spheres_overlap(si->center, si->radius, sj->center, sj->radius))
                        bsp_world_entry_pair_found(sink, &en[p], (const bsp_wentry *)(const void *)sj);
                }
            }
        }
    }
}

/* Bucket of a sweep key among n: the key's place in [lo, lo + (n - 1) /
 * scale], clamped (keys lie up to a radius below lo). */
static inline uint32_t bsp_world_bucket(float key, float lo, float scale, uint32_t n)
{
    float f = (key - lo) * scale;
    return f <= 0.0f ? 0 : f < (float)(n - 1) ? (uint32_t)f : n - 1;
}

/* The sweep of a cell of up to BSP_WORLD_SWEEP_MAX objects: a counting
 * sort of the entries by the low ends of their intervals into about one
 * bucket per entry, which leaves only the few entries sharing a bucket
 * out of order, then an insertion sort that puts those right (ties in
 * block order), then the sweep. */
static void bsp_world_cell_sweep(bsp_world_pair_sink *sink, const bsp_wsphere *sph, uint32_t n)
{
    float key[BSP_WORLD_SWEEP_MAX], lo3[3], hi3[3];
    uint8_t order[BSP_WORLD_SWEEP_MAX], start[BSP_WORLD_SWEEP_MAX + 1];
    bsp_world_spread(sph, NULL, n, lo3, hi3);
    int axis = 0;
    for (int a = 1; a < 3; a++)
        if (hi3[a] - lo3[a] > hi3[axis] - lo3[axis])
            axis = a;
    float lo = lo3[axis], hi = hi3[axis];
    /* the keys (center - radius) lie a radius below the centers' range
     * at most: the buckets need only be roughly right, the insertion sort
     * puts the rest in order */
    float scale = hi > lo ? (float)(n - 1) / (hi - lo) : 0.0f;
    memset(start, 0, (n + 1) * sizeof *start);
    for (uint32_t i = 0; i < n; i++) {
        key[i] = sph[i].center[axis] - sph[i].radius;
        start[bsp_world_bucket(key[i], lo, scale, n) + 1]++;
    }
    for (uint32_t k = 0; k < n; k++)
        start[k + 1] = (uint8_t)(start[k + 1] + start[k]);
    for (uint32_t i = 0; i < n; i++)
        order[start[bsp_world_bucket(key[i], lo, scale, n)]++] = (uint8_t)i;
    for (uint32_t p = 1; p < n; p++) {
        uint8_t v = order[p];
        uint32_t q = p;
        for (; q > 0 && (key[order[q - 1]] > key[v] || (key[order[q - 1]] == key[v] && order[q - 1] > v)); q--)
            order[q] = order[q - 1];
        order[q] = v;
    }
    for (uint32_t p = 0; p + 1 < n; p++) {
        uint32_t i = order[p];
        const bsp_wsphere si = sph[i];
        float end = si.center[axis] + si.radius + BSP_WORLD_BIN_SLACK;
        for (uint32_t q = p + 1; q < n && key[order[q]] <= end; q++) {
            const bsp_wsphere *sj = &sph[order[q]];
            sink->tests++;
            if (bsp_world_spheres_overlap(si.center, si.radius, sj->center, sj->radius))
                bsp_world_pair_found(sink, &si, sj);
        }
    }
}

static void bsp_world_cell_pairs(bsp_world_pair_sink *sink, uint32_t slot)
{
    const bsp_world *w = sink->w;
    const bsp_wcell *l = &w->cells[slot];
    const bsp_wsphere *sph = &w->pool_spheres[l->start];
    uint32_t n = l->count;
    if (n > BSP_WORLD_BIN_MAX) {
        /* each run of slabs reads the whole cell: slabs only up to
         * BSP_WORLD_SLAB_MAX objects */
        if (n <= BSP_WORLD_SLAB_MAX && bsp_world_cell_slabs(sink, sph, n))
            return;
        bsp_world_need_index(w);
        bsp_world_index_pairs(sink, slot);
        return;
    }
    if (n > BSP_WORLD_SWEEP_MAX) {
        uint32_t idx[BSP_WORLD_BIN_MAX];
        for (uint32_t i = 0; i < n; i++)
            idx[i] = i;
        bsp_world_bin_set set = {sph, idx, n, n};
        bsp_world_cell_bins(sink, &set);
    } else if (n > BSP_WORLD_ALL_PAIRS) {
        bsp_world_cell_sweep(sink, sph, n);
    } else {
        sink->tests += (size_t)n * (n - 1) / 2;
        for (uint32_t i = 0; i + 1 < n; i++) {
            const bsp_wsphere si = sph[i];
            for (uint32_t j = i + 1; j < n; j++)
                if (bsp_world_spheres_overlap(si.center, si.radius, sph[j].center, sph[j].radius))
                    bsp_world_pair_found(sink, &si, &sph[j]);
        }
    }
}

bsp_world_count bsp_world_pairs_counted(const bsp_world *w, bsp_world_pair *out, size_t cap,
                                        bsp_world_stats *stats)
{
    bsp_world_count r = {BSP_OK, 0, 0};
    if (!w || (!out && cap > 0)) {
        r.status = BSP_ERR_ARGUMENT;
        return r;
    }
    bsp_world_pair_sink sink = {w, out, cap, 0, 0, stats, 0};
    for (size_t t = 0; t < w->num_touched; t++) {
        sink.slot = w->touched[t];
        bsp_world_cell_pairs(&sink, sink.slot);
    }
    if (stats)
        stats->sphere_tests += sink.tests;
    r.total = sink.total;
    r.written = sink.total < cap ? sink.total : cap;
    return r;
}

bsp_world_count bsp_world_pairs(const bsp_world *w, bsp_world_pair *out, size_t cap)
{
    return bsp_world_pairs_counted(w, out, cap, NULL);
}

/* ---- sphere queries -------------------------------------------------------------- */

/* A walk over the world's nodes to the cells that the capsule of radius
 * reach around the segment a-b reaches (the sphere around a when b == a).
 * The stack holds node indices, and cell slots tagged with
 * BSP_WORLD_LEAF_BIT; it lives on the caller's stack and is sized by the
 * depth bound every world's tree keeps. */
typedef struct bsp_world_walk {
    uint32_t stack[BSP_MAX_DEPTH + 1];
    size_t sp;
} bsp_world_walk;

static void bsp_world_walk_begin(bsp_world_walk *k, const bsp_world *w)
{
    k->sp = 0;
    k->stack[k->sp++] = w->root < 0 || w->nodes[0].cell >= 0 ? bsp_world_root_cell(w) | BSP_WORLD_LEAF_BIT : 0;
}

/* The next reached cell that holds objects this frame (front children
 * first) and its slot; NULL when the walk is done. */
static const bsp_wcell *bsp_world_walk_next(const bsp_world *w, bsp_world_walk *k,
                                            const float a[3], const float b[3], float reach,
                                            uint32_t *slot)
{
    while (k->sp > 0) {
        uint32_t e = k->stack[--k->sp];
        if (e & BSP_WORLD_LEAF_BIT) {
            const bsp_wcell *l = bsp_world_cell(w, e & ~BSP_WORLD_LEAF_BIT);
            if (l) {
                *slot = e & ~BSP_WORLD_LEAF_BIT;
                return l;
            }
            continue;
        }
        const bsp_wnode *node = &w->nodes[e];
        float d0 = bsp_wnode_dist(node, a);
        float d1 = b == a ? d0 : bsp_wnode_dist(node, b);
        float lo = d0 < d1 ? d0 : d1, hi = d0 < d1 ? d1 : d0;
        int reach_side[2] = {bsp_world_reaches_front(hi, reach), bsp_world_reaches_back(lo, reach)};
        for (int side = 1; side >= 0; side--) {
            if (!reach_side[side])
                continue;
            int32_t c = node->child[side];
            k->stack[k->sp++] = c >= 0 && w->nodes[c].cell < 0 ? (uint32_t)c
                                                                : (e * 2 + (uint32_t)side) | BSP_WORLD_LEAF_BIT;
        }
    }
    return NULL;
}

/* Would a walk of the sphere (c, reach) from the root reach the cell? The
 * same tests as the walk, up the parent links. */
static int bsp_world_sphere_reaches_cell(const bsp_world *w, const float c[3], float reach,
                                         uint32_t slot)
{
    if (slot == bsp_world_root_cell(w))
        return 1;
    int32_t s = (int32_t)slot;
    while (s >= 0) {
        const bsp_wnode *node = &w->nodes[s >> 1];
        float d = bsp_wnode_dist(node, c);
        if ((s & 1) == 0 ? !bsp_world_reaches_front(d, reach) : !bsp_world_reaches_back(d, reach))
            return 0;
        s = node->parent;
    }
    return 1;
}

bsp_world_count bsp_world_query_sphere_counted(const bsp_world *w, const float center[3], float radius,
                                               uint32_t *out, size_t cap, bsp_world_stats *stats)
{
    bsp_world_count r = {BSP_OK, 0, 0};
    if (!w || !center || (!out && cap > 0)) {
        r.status = BSP_ERR_ARGUMENT;
        return r;
    }
    if (!bsp_finite3(center) || !isfinite(radius)) {
        r.status = BSP_ERR_NONFINITE;
        return r;
    }
    if (radius < 0.0f) {
        r.status = BSP_ERR_RANGE;
        return r;
    }
    static const float no_half[3] = {0, 0, 0};
    float reach = radius + BSP_WORLD_MARGIN;
    float blo[3] = {center[0] - reach, center[1] - reach, center[2] - reach};
    float bhi[3] = {center[0] + reach, center[1] + reach, center[2] + reach};
    bsp_world_need_index(w);
    size_t total = 0;
    bsp_world_walk walk;
    bsp_world_walk_begin(&walk, w);
    const bsp_wcell *l;
    uint32_t slot;
    while ((l = bsp_world_walk_next(w, &walk, center, center, reach, &slot)) != NULL) {
        bsp_world_cands cands;
        bsp_world_cands_begin(&cands, w, slot, l, blo, bhi, stats);
        const bsp_wsphere *e;
        while ((e = bsp_world_cands_next(&cands)) != NULL) {
            if (stats)
                stats->sphere_tests++;
            if (!bsp_world_spheres_overlap(e->center, e->radius, center, radius))
                continue;
            const bsp_wobject *o = &w->objects[e->object];
            if ((o->flags & BSP_WORLD_OBJECT_BOX) &&
                !bsp_world_shapes_overlap(o->center, o->half, 0.0f, center, no_half, radius))
                continue;
            if (o->num_refs > 1) {
                /* reported in the lowest cell slot both reach */
                const uint32_t *ro = &w->refs[o->first_ref];
                int earlier = 0;
                for (uint32_t k = 0; k < o->num_refs && !earlier; k++)
                    earlier = ro[k] < slot && bsp_world_sphere_reaches_cell(w, center, reach, ro[k]);
                if (earlier)
                    continue;
            }
            if (total < cap)
                out[total] = o->id;
            total++;
        }
    }
    r.total = total;
    r.written = total < cap ? total : cap;
    return r;
}

bsp_world_count bsp_world_query_sphere(const bsp_world *w, const float center[3], float radius,
                                       uint32_t *out, size_t cap)
{
    return bsp_world_query_sphere_counted(w, center, radius, out, cap, NULL);
}

/* ---- submodels and contents ------------------------------------------------------- */

int bsp_world_set_submodel(bsp_world *w, int submodel, const float origin[3])
{
    if (!w || !origin)
        return BSP_ERR_ARGUMENT;
    if (submodel < 1 || (uint32_t)submodel >= w->model->num_submodels)
        return BSP_ERR_RANGE;
    if (!bsp_finite3(origin))
        return BSP_ERR_NONFINITE;
    bsp_wplacement *p = &w->placements[submodel];
    if (p->stamp != w->frame) {
        p->stamp = w->frame;
        size_t i = w->num_placed++;
        while (i > 0 && w->placed[i - 1] > submodel) {
            w->placed[i] = w->placed[i - 1];
            i--;
        }
        w->placed[i] = submodel;
    }
    memcpy(p->origin, origin, sizeof p->origin);
    return BSP_OK;
}

int bsp_world_set_collision(bsp_world *w, int submodel, int collision)
{
    if (!w)
        return BSP_ERR_ARGUMENT;
    if (submodel < 1 || (uint32_t)submodel >= w->model->num_submodels ||
        collision < BSP_COLLIDE_SOLID || collision > BSP_COLLIDE_NONE)
        return BSP_ERR_RANGE;
    w->placements[submodel].collision = collision;
    return BSP_OK;
}

int bsp_world_get_collision(const bsp_world *w, int submodel)
{
    if (!w || submodel < 1 || (uint32_t)submodel >= w->model->num_submodels)
        return -1;
    return w->placements[submodel].collision;
}

int bsp_world_contents_in(const bsp_world *w, int hull_index, const float p[3])
{
    const bsp_model *m = w->model;
    int best = bsp_point_contents(m, &m->hulls[hull_index], p);
    for (size_t i = 0; i < w->num_placed; i++) {
        int32_t s = w->placed[i];
        if (w->placements[s].collision != BSP_COLLIDE_SOLID)
            continue;
        const float *o = w->placements[s].origin;
        float local[3] = {p[0] - o[0], p[1] - o[1], p[2] - o[2]};
        int c = bsp_point_contents(m, &m->hulls[(size_t)s * m->num_hulls + (size_t)hull_index], local);
        if (bsp_contents_strength(c) > bsp_contents_strength(best))
            best = c;
    }
    return best;
}

int bsp_world_point_contents(const bsp_world *w, const float p[3])
{
    if (!w || !p || !bsp_finite3(p))
        return BSP_CONTENTS_SOLID;
    return bsp_world_contents_in(w, w->hull_index, p);
}

/* ---- traces ------------------------------------------------------------------------ */

int bsp_world_sweep_sphere(const float s[3], const float d[3], float r, const float c[3], float rc,
                           double *t, int *inside, int *inside_end)
{
    double rr = (double)r + (double)rc;
    double mx = (double)s[0] - c[0], my = (double)s[1] - c[1], mz = (double)s[2] - c[2];
    double dx = d[0], dy = d[1], dz = d[2];
    double ex = mx + dx, ey = my + dy, ez = mz + dz;
    double cc = mx * mx + my * my + mz * mz - rr * rr;
    *inside = cc <= 0.0;
    *inside_end = ex * ex + ey * ey + ez * ez - rr * rr <= 0.0;
    if (*inside) {
        *t = 0.0;
        return 1;
    }
    double a = dx * dx + dy * dy + dz * dz;
    double b = mx * dx + my * dy + mz * dz;
    if (a == 0.0 || b >= 0.0)
        return 0;
    double disc = b * b - a * cc;
    if (disc < 0.0)
        return 0;
    double hit = (-b - sqrt(disc)) / a;
    if (hit > 1.0)
        return 0;
    *t = hit < 0.0 ? 0.0 : hit;
    return 1;
}

double bsp_world_sweep_end(const float s[3], const float d[3], const float c[3], double t,
                           float skin, float normal[3])
{
    double p[3], n[3], len = 0.0;
    for (int k = 0; k < 3; k++) {
        p[k] = (double)s[k] + t * d[k];
        n[k] = p[k] - c[k];
        len += n[k] * n[k];
    }
    len = sqrt(len);
    if (len > 0.0) {
        for (int k = 0; k < 3; k++)
            n[k] /= len;
    } else {
        /* the sweep starts at the center: face back along the segment, or
         * up for a point */
        double dl = sqrt((double)d[0] * d[0] + (double)d[1] * d[1] + (double)d[2] * d[2]);
        for (int k = 0; k < 3; k++)
            n[k] = dl > 0.0 ? -d[k] / dl : (k == 2 ? 1.0 : 0.0);
    }
    for (int k = 0; k < 3; k++)
        normal[k] = (float)n[k];
    /* approach towards the tangent plane per unit fraction */
    double rate = -(n[0] * d[0] + n[1] * d[1] + n[2] * d[2]);
    double t_end = rate > 0.0 ? t - (double)skin / rate : 0.0;
    return t_end > 0.0 ? t_end : 0.0;
}

int bsp_world_shapes_overlap(const float ca[3], const float ha[3], float ra, const float cb[3],
                             const float hb[3], float rb)
{
    double s = 0.0;
    for (int k = 0; k < 3; k++) {
        double g = fabs((double)ca[k] - cb[k]) - ((double)ha[k] + hb[k]);
        if (g > 0.0)
            s += g * g;
    }
    double r = (double)ra + rb;
    return s <= r * r;
}

/* Entry of s + t d into the box c +- e (slab test): 1 with *t and the
 * entered face's outward normal, 0 on a miss. */
static int bsp_world_ray_box(const float s[3], const float d[3], const float c[3], const double e[3],
                             double *t, float normal[3])
{
    double tmin = 0.0, tmax = 1.0;
    int axis = -1;
    float sign = 0.0f;
    for (int k = 0; k < 3; k++) {
        double lo = (double)c[k] - e[k] - s[k], hi = (double)c[k] + e[k] - s[k];
        if (d[k] == 0.0f) {
            if (lo > 0.0 || hi < 0.0)
                return 0;
            continue;
        }
        double t1 = lo / d[k], t2 = hi / d[k];
        if (t1 > t2) {
            double x = t1;
            t1 = t2;
            t2 = x;
        }
        if (t1 > tmin || axis < 0) {
            if (t1 > tmin)
                tmin = t1;
            axis = k;
            sign = d[k] > 0.0f ? -1.0f : 1.0f;
        }
        if (t2 < tmax)
            tmax = t2;
        if (tmin > tmax)
            return 0;
    }
    if (axis < 0)
        return 0;
    *t = tmin;
    normal[0] = normal[1] = normal[2] = 0.0f;
    normal[axis] = sign;
    return 1;
}

int bsp_world_sweep_shape(const float s[3], const float d[3], const float c[3], const float h[3],
                          float r, double *t, float normal[3], int *inside, int *inside_end)
{
    if (h[0] == 0.0f && h[1] == 0.0f && h[2] == 0.0f) {
        if (!bsp_world_sweep_sphere(s, d, 0.0f, c, r, t, inside, inside_end))
            return 0;
        bsp_world_sweep_end(s, d, c, *t, 0.0f, normal);
        return 1;
    }
    static const float zero[3] = {0, 0, 0};
    float e[3] = {s[0] + d[0], s[1] + d[1], s[2] + d[2]};
    *inside = bsp_world_shapes_overlap(s, zero, 0.0f, c, h, r);
    *inside_end = bsp_world_shapes_overlap(e, zero, 0.0f, c, h, r);
    if (*inside) {
        *t = 0.0;
        double dl = sqrt((double)d[0] * d[0] + (double)d[1] * d[1] + (double)d[2] * d[2]);
        for (int k = 0; k < 3; k++)
            normal[k] = dl > 0.0 ? (float)(-d[k] / dl) : (k == 2 ? 1.0f : 0.0f);
        return 1;
    }
    double best = 2.0;
    /* the box grown along one axis at a time */
    for (int a = 0; a < 3; a++) {
        double ext[3] = {h[0], h[1], h[2]};
        ext[a] += r;
        double ta;
        float na[3];
        if (bsp_world_ray_box(s, d, c, ext, &ta, na) && ta < best) {
            best = ta;
            memcpy(normal, na, sizeof na);
        }
    }
    if (r > 0.0f) {
        /* corner spheres */
        for (int k = 0; k < 8; k++) {
            float corner[3];
            for (int a = 0; a < 3; a++)
                corner[a] = c[a] + ((k >> a) & 1 ? h[a] : -h[a]);
            double tc;
            int i0, i1;
            if (bsp_world_sweep_sphere(s, d, 0.0f, corner, r, &tc, &i0, &i1) && tc < best) {
                best = tc;
                bsp_world_sweep_end(s, d, corner, tc, 0.0f, normal);
            }
        }
        /* edge cylinders: along axis a, at the corners of the other two */
        for (int a = 0; a < 3; a++) {
            int b = (a + 1) % 3, q = (a + 2) % 3;
            for (int k = 0; k < 4; k++) {
                double eb = (double)c[b] + (k & 1 ? h[b] : -h[b]);
                double eq = (double)c[q] + (k & 2 ? h[q] : -h[q]);
                double mb = s[b] - eb, mq = s[q] - eq;
                double A = (double)d[b] * d[b] + (double)d[q] * d[q];
                double B = mb * d[b] + mq * d[q];
                double C = mb * mb + mq * mq - (double)r * r;
                if (A == 0.0 || B >= 0.0 || C <= 0.0)
                    continue;
                double disc = B * B - A * C;
                if (disc < 0.0)
                    continue;
                double tc = (-B - sqrt(disc)) / A;
                if (tc < 0.0 || tc > 1.0 || tc >= best)
                    continue;
                double along = s[a] + tc * d[a];
                if (along < (double)c[a] - h[a] || along > (double)c[a] + h[a])
                    continue;
                best = tc;
                double nb = mb + tc * d[b], nq = mq + tc * d[q];
                double len = sqrt(nb * nb + nq * nq);
                normal[a] = 0.0f;
                normal[b] = (float)(nb / len);
                normal[q] = (float)(nq / len);
            }
        }
    }
    if (best > 1.0)
        return 0;
    *t = best;
    return 1;
}

/* How far to back off from a contact at fraction t with the plane of
 * `normal`: to `skin` in front of it along the segment, 0 at the least. */
static double bsp_world_backoff(const float d[3], const float normal[3], double t, float skin)
{
    double rate = -((double)normal[0] * d[0] + (double)normal[1] * d[1] + (double)normal[2] * d[2]);
    double t_end = rate > 0.0 ? t - (double)skin / rate : 0.0;
    return t_end > 0.0 ? t_end : 0.0;
}

/* A query shape resolved against the world: the hull its box was compiled
 * for, and its rounded box relative to the origin. */
typedef struct bsp_world_query {
    int hull_index;   /* within each submodel; -1: no hull has the box, the brushes are swept
                         (src/runtime/brushtrace.c) */
    float mins[3], maxs[3]; /* the box */
    float offset[3];  /* box center - origin */
    float half[3];
    float round;
    float bound;      /* bounding sphere around the box center, margin included */
    float reach;      /* bounding sphere around the origin, margin included */
} bsp_world_query;

static int bsp_world_resolve(const bsp_world *w, const bsp_world_shape *sh, bsp_world_query *q)
{
    if (!bsp_finite3(sh->mins) || !bsp_finite3(sh->maxs) || !isfinite(sh->radius))
        return BSP_ERR_NONFINITE;
    if (!(sh->radius >= 0.0f) || sh->radius > BSP_MAX_COORD)
        return BSP_ERR_RANGE;
    for (int k = 0; k < 3; k++)
        if (sh->mins[k] > sh->maxs[k])
            return BSP_ERR_ARGUMENT;
    const bsp_hull *h = bsp_model_hull_for_box(w->model, 0, sh->mins, sh->maxs);
    if (!h && (sh->radius > 0.0f || !bsp_model_has_brushes(w->model, 0)))
        return BSP_ERR_NO_HULL;
    q->hull_index = h ? (int)(h - w->model->hulls) : -1;
    memcpy(q->mins, sh->mins, sizeof q->mins);
    memcpy(q->maxs, sh->maxs, sizeof q->maxs);
    double o2 = 0.0, h2 = 0.0;
    for (int k = 0; k < 3; k++) {
        q->offset[k] = 0.5f * (sh->mins[k] + sh->maxs[k]);
        q->half[k] = 0.5f * (sh->maxs[k] - sh->mins[k]);
        o2 += (double)q->offset[k] * q->offset[k];
        h2 += (double)q->half[k] * q->half[k];
    }
    q->round = sh->radius;
    q->bound = (float)sqrt(h2) + sh->radius + BSP_WORLD_MARGIN;
    q->reach = (float)(sqrt(o2) + sqrt(h2)) + sh->radius + BSP_WORLD_MARGIN;
    return BSP_OK;
}

/* Nearest object the swept shape hits: walks the cells the capsule
 * around the segment reaches and sweeps against the objects referenced
 * there. An object met in several cells is swept again with the same
 * answer, which changes nothing. */
typedef struct bsp_world_object_hit {
    double t;       /* reported fraction: backed off from the contact */
    double contact; /* fraction at contact */
    float normal[3];
    int32_t object; /* -1 none */
    int start_inside, all_inside;
} bsp_world_object_hit;

static bsp_world_object_hit bsp_world_trace_objects(const bsp_world *w, const bsp_world_query *q,
                                                    const float start[3], const float end[3],
                                                    uint32_t ignore_id, float skin, bsp_world_stats *stats)
{
    bsp_world_object_hit best = {2.0, 2.0, {0, 0, 0}, -1, 0, 0};
    if (w->num_objects == 0)
        return best;
    float dir[3] = {end[0] - start[0], end[1] - start[1], end[2] - start[2]};
    int box_query = q->half[0] != 0.0f || q->half[1] != 0.0f || q->half[2] != 0.0f ||
                    q->offset[0] != 0.0f || q->offset[1] != 0.0f || q->offset[2] != 0.0f;
    /* the box center's path, for the bounding-sphere test that rejects
     * most objects before the exact one */
    float cstart[3] = {start[0] + q->offset[0], start[1] + q->offset[1], start[2] + q->offset[2]};
    /* the box around the capsule of the walk: a cell holds objects far
     * from a short segment, and three pairs of compares reject most of
     * them before the sweep (a rejected object's sphere is beyond the
     * reach of every point of the segment on some axis) */
    float blo[3], bhi[3];
    for (int a = 0; a < 3; a++) {
        blo[a] = (start[a] < end[a] ? start[a] : end[a]) - q->reach;
        bhi[a] = (start[a] < end[a] ? end[a] : start[a]) + q->reach;
    }
    bsp_world_need_index(w);
    bsp_world_walk walk;
    bsp_world_walk_begin(&walk, w);
    const bsp_wcell *l;
    uint32_t slot;
    while ((l = bsp_world_walk_next(w, &walk, start, end, q->reach, &slot)) != NULL) {
        bsp_world_cands cands;
        bsp_world_cands_begin(&cands, w, slot, l, blo, bhi, stats);
        const bsp_wsphere *e;
        while ((e = bsp_world_cands_next(&cands)) != NULL) {
            const float *sc = e->center;
            float sr = e->radius + BSP_WORLD_MARGIN;
            if (sc[0] + sr < blo[0] || sc[0] - sr > bhi[0] || sc[1] + sr < blo[1] || sc[1] - sr > bhi[1] ||
                sc[2] + sr < blo[2] || sc[2] - sr > bhi[2])
                continue;
            if (stats)
                stats->sphere_tests++;
            int32_t k = (int32_t)e->object;
            const bsp_wobject *o = &w->objects[k];
            double t;
            int in0, in1, hit;
            float normal[3];
            if (!box_query && !(o->flags & BSP_WORLD_OBJECT_BOX)) {
                /* sphere against sphere, as it always was */
                hit = bsp_world_sweep_sphere(start, dir, q->round, e->center, e->radius, &t,
                                             &in0, &in1);
                if (hit && o->id != ignore_id)
                    bsp_world_sweep_end(start, dir, e->center, t, 0.0f, normal);
            } else {
                double tb;
                int b0, b1;
                if (!bsp_world_sweep_sphere(cstart, dir, q->bound, e->center, e->radius, &tb,
                                            &b0, &b1))
                    continue;
                float c[3], h[3];
                for (int a = 0; a < 3; a++) {
                    c[a] = o->center[a] - q->offset[a];
                    h[a] = o->half[a] + q->half[a];
                }
                hit = bsp_world_sweep_shape(start, dir, c, h, o->round + q->round, &t, normal,
                                            &in0, &in1);
            }
            if (!hit || o->id == ignore_id)
                continue;
            best.start_inside |= in0;
            best.all_inside |= in0 && in1;
            /* an object the segment starts in and leaves does not block
             * (bsp_trace's start-solid rule, Quake 3's for brushes), so
             * that bodies pushed into each other can part */
            if (in0 && !in1)
                continue;
            double t_end = bsp_world_backoff(dir, normal, t, skin);
            if (t_end < best.t || (t_end == best.t && k < best.object)) {
                best.t = t_end;
                best.contact = t;
                best.object = k;
                memcpy(best.normal, normal, sizeof normal);
            }
        }
    }
    return best;
}

/* Folds one hull trace (already in world coordinates) into the result:
 * the strictly nearer hit wins, so earlier parts keep ties. */
static void bsp_world_take_trace(bsp_world_trace_result *r, const bsp_trace *t, int hit, int submodel)
{
    r->trace.start_solid |= t->start_solid;
    r->trace.all_solid |= t->all_solid;
    if (t->fraction < r->trace.fraction) {
        int ss = r->trace.start_solid, as = r->trace.all_solid;
        r->trace = *t;
        r->trace.start_solid = ss;
        r->trace.all_solid = as;
        r->hit = hit;
        r->submodel = submodel;
    }
}

/* Whether p is blocked for the query shape in the static hull or a placed
 * solid submodel, each tested as its sweep tests it: the shape's hull by
 * point contents against the mask, or a sphere by its plane-shifted
 * regions (bsp_trace_sphere of zero length). */
typedef struct bsp_world_block_ctx {
    const bsp_world *w;
    const bsp_world_query *q;
    const bsp_trace_options *to;
} bsp_world_block_ctx;

static int bsp_world_hull_blocked(const bsp_world_block_ctx *k, int32_t submodel, const float p[3])
{
    const bsp_model *m = k->w->model;
    if (k->q->hull_index < 0)
        return bsp_brush_box_blocked(m, submodel, k->q->mins, k->q->maxs, p, k->to->blocking);
    const bsp_hull *h = &m->hulls[(size_t)submodel * m->num_hulls + (size_t)k->q->hull_index];
    if (k->q->round > 0.0f)
        return bsp_trace_sphere(m, h, p, p, k->q->round, k->to).start_solid;
    return (k->to->blocking & BSP_CONTENTS_BIT(bsp_point_contents(m, h, p))) != 0;
}

static int bsp_world_blocked(const bsp_world_block_ctx *k, const float p[3])
{
    const bsp_world *w = k->w;
    if (bsp_world_hull_blocked(k, 0, p))
        return 1;
    for (size_t i = 0; i < w->num_placed; i++) {
        int32_t s = w->placed[i];
        if (w->placements[s].collision != BSP_COLLIDE_SOLID)
            continue;
        const float *o = w->placements[s].origin;
        float local[3] = {p[0] - o[0], p[1] - o[1], p[2] - o[2]};
        if (bsp_world_hull_blocked(k, s, local))
            return 1;
    }
    return 0;
}

static int bsp_world_blocked_fn(const void *ctx, const float p[3])
{
    return bsp_world_blocked(ctx, p);
}

/* A hit's end must be free, as bsp_trace promises, of everything the world
 * holds; each part checked only its own end: a submodel's end moved back
 * to world coordinates rounds (at 60,000 units, by up to 0.002), and the
 * end of one part's hit or of an object's is not tested against the
 * others. A blocked end is pulled back along the segment towards the
 * start; when even that is blocked (the segment starts in solid), the end
 * is the start at fraction 0. An end without a hit is the given end, which
 * every hull found free with the same arithmetic as bsp_world_blocked. */
static void bsp_world_settle_end(const bsp_world_block_ctx *k, const float start[3],
                                 const float end[3], bsp_trace *tr)
{
    if (tr->fraction >= 1.0f || !bsp_world_blocked(k, tr->end))
        return;
    double t = bsp_trace_pull_back(start, end, tr->fraction, bsp_world_blocked_fn, k, tr->end);
    tr->fraction = t > 0.0 ? (float)t : 0.0f;
    if (t < 0.0)
        memcpy(tr->end, start, sizeof tr->end);
}

/* One hull (static or a placed submodel) against the query shape. */
static bsp_trace bsp_world_hull_trace(const bsp_world *w, const bsp_world_query *q, int32_t submodel,
                                      const float start[3], const float end[3],
                                      const bsp_trace_options *to)
{
    if (q->hull_index < 0) {
        if (bsp_model_has_brushes(w->model, submodel))
            return bsp_brush_trace(w->model, submodel, q->mins, q->maxs, start, end, to->skin, to->blocking);
        bsp_trace none = bsp_trace_failed(BSP_OK, start);
        none.fraction = 1.0f;
        memcpy(none.end, end, sizeof none.end);
        return none;
    }
    const bsp_hull *h =
        &w->model->hulls[(size_t)submodel * w->model->num_hulls + (size_t)q->hull_index];
    if (q->round > 0.0f)
        return bsp_trace_sphere(w->model, h, start, end, q->round, to);
    return bsp_trace_line_ex(w->model, h, start, end, to);
}

static bsp_world_trace_result bsp_world_trace_none(void)
{
    bsp_world_trace_result r;
    memset(&r, 0, sizeof r);
    r.trace.fraction = 1.0f;
    r.trace.contents = BSP_CONTENTS_EMPTY;
    r.hit = BSP_WORLD_HIT_NONE;
    r.submodel = -1;
    r.object_id = BSP_WORLD_NO_ID;
    r.object = BSP_WORLD_NO_ID;
    return r;
}

static bsp_world_trace_result bsp_world_trace_shape_counted(const bsp_world *w, const bsp_world_shape *shape,
                                                            const float start[3], const float end[3],
                                                            uint32_t ignore_id, const bsp_trace_options *opt,
                                                            bsp_world_stats *stats)
{
    bsp_world_trace_result r = bsp_world_trace_none();
    bsp_trace_options to = opt ? *opt : bsp_default_trace_options();
    if (!w || !shape || !start || !end) {
        r.trace.status = BSP_ERR_ARGUMENT;
        if (start)
            memcpy(r.trace.end, start, sizeof r.trace.end);
        r.trace.fraction = 0.0f;
        return r;
    }
    bsp_world_query q;
    int status = bsp_finite3(start) && bsp_finite3(end) ? bsp_world_resolve(w, shape, &q)
                                                                    : BSP_ERR_NONFINITE;
    if (status == BSP_OK && !(to.skin >= 0.0f && to.skin <= BSP_SKIN_MAX))
        status = isfinite(to.skin) ? BSP_ERR_RANGE : BSP_ERR_NONFINITE;
    if (status != BSP_OK) {
        r.trace.status = status;
        r.trace.fraction = 0.0f;
        memcpy(r.trace.end, start, sizeof r.trace.end);
        return r;
    }
    memcpy(r.trace.end, end, sizeof r.trace.end);

    bsp_trace t = bsp_world_hull_trace(w, &q, 0, start, end, &to);
    if (t.status != BSP_OK) {
        r.trace = t;
        return r;
    }
    bsp_world_take_trace(&r, &t, BSP_WORLD_HIT_STATIC, 0);

    for (size_t i = 0; i < w->num_placed; i++) {
        int32_t s = w->placed[i];
        if (w->placements[s].collision != BSP_COLLIDE_SOLID)
            continue;
        const float *o = w->placements[s].origin;
        float ls[3] = {start[0] - o[0], start[1] - o[1], start[2] - o[2]};
        float le[3] = {end[0] - o[0], end[1] - o[1], end[2] - o[2]};
        t = bsp_world_hull_trace(w, &q, s, ls, le, &to);
        if (t.status != BSP_OK) {
            r.trace = t;
            memcpy(r.trace.end, start, sizeof r.trace.end);
            return r;
        }
        if (t.fraction == 1.0f) {
            memcpy(t.end, end, sizeof t.end);
        } else {
            for (int k = 0; k < 3; k++)
                t.end[k] += o[k];
            t.plane.dist +=
                t.plane.normal[0] * o[0] + t.plane.normal[1] * o[1] + t.plane.normal[2] * o[2];
        }
        bsp_world_take_trace(&r, &t, BSP_WORLD_HIT_SUBMODEL, s);
    }

    bsp_world_object_hit oh = bsp_world_trace_objects(w, &q, start, end, ignore_id, to.skin, stats);
    r.trace.start_solid |= oh.start_inside;
    r.trace.all_solid |= oh.all_inside;
    if (oh.object >= 0 && (float)oh.t < r.trace.fraction) {
        const bsp_wobject *o = &w->objects[oh.object];
        bsp_trace *tr = &r.trace;
        tr->fraction = (float)oh.t;
        float contact[3];
        for (int k = 0; k < 3; k++) {
            double d = (double)end[k] - start[k];
            tr->end[k] = (float)(start[k] + oh.t * d);
            contact[k] = (float)(start[k] + oh.contact * d);
        }
        /* the tangent plane of the grown shape where the swept origin
         * touches it; end lies the skin in front of it */
        memcpy(tr->plane.normal, oh.normal, sizeof oh.normal);
        tr->plane.dist = oh.normal[0] * contact[0] + oh.normal[1] * contact[1] +
                         oh.normal[2] * contact[2];
        tr->contents = BSP_CONTENTS_SOLID;
        r.hit = BSP_WORLD_HIT_OBJECT;
        r.submodel = -1;
        r.object_id = o->id;
        r.object = (uint32_t)oh.object;
    }
    bsp_world_block_ctx k = {w, &q, &to};
    bsp_world_settle_end(&k, start, end, &r.trace);
    return r;
}

bsp_world_trace_result bsp_world_trace_shape(const bsp_world *w, const bsp_world_shape *shape,
                                             const float start[3], const float end[3],
                                             uint32_t ignore_id, const bsp_trace_options *opt)
{
    return bsp_world_trace_shape_counted(w, shape, start, end, ignore_id, opt, NULL);
}

bsp_world_trace_result bsp_world_trace_counted(const bsp_world *w, const float start[3],
                                               const float end[3], float radius, uint32_t ignore_id,
                                               bsp_world_stats *stats)
{
    if (!w) {
        bsp_world_trace_result r = bsp_world_trace_none();
        r.trace.status = BSP_ERR_ARGUMENT;
        r.trace.fraction = 0.0f;
        if (start)
            memcpy(r.trace.end, start, sizeof r.trace.end);
        return r;
    }
    bsp_world_shape sh;
    memcpy(sh.mins, w->hull->mins, sizeof sh.mins);
    memcpy(sh.maxs, w->hull->maxs, sizeof sh.maxs);
    sh.radius = radius;
    return bsp_world_trace_shape_counted(w, &sh, start, end, ignore_id, NULL, stats);
}

bsp_world_trace_result bsp_world_trace(const bsp_world *w, const float start[3], const float end[3],
                                       float radius, uint32_t ignore_id)
{
    return bsp_world_trace_counted(w, start, end, radius, ignore_id, NULL);
}

bsp_world_count bsp_world_touch(const bsp_world *w, const bsp_world_shape *shape,
                                const float origin[3], int32_t *out, size_t cap)
{
    bsp_world_count r = {BSP_OK, 0, 0};
    if (!w || !shape || !origin || (!out && cap > 0)) {
        r.status = BSP_ERR_ARGUMENT;
        return r;
    }
    bsp_world_query q;
    int status = bsp_finite3(origin) ? bsp_world_resolve(w, shape, &q) : BSP_ERR_NONFINITE;
    if (status != BSP_OK) {
        r.status = status;
        return r;
    }
    bsp_trace_options to = bsp_default_trace_options();
    bsp_world_block_ctx k = {w, &q, &to};
    for (size_t i = 0; i < w->num_placed; i++) {
        int32_t s = w->placed[i];
        if (w->placements[s].collision != BSP_COLLIDE_TOUCH)
            continue;
        const float *o = w->placements[s].origin;
        float local[3] = {origin[0] - o[0], origin[1] - o[1], origin[2] - o[2]};
        if (!bsp_world_hull_blocked(&k, s, local))
            continue;
        if (r.total < cap)
            out[r.total] = s;
        r.total++;
    }
    r.written = r.total < cap ? r.total : cap;
    return r;
}
