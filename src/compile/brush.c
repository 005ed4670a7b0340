/* Planes, windings, brushes and the exact box expansion (DESIGN.md "Exact
 * box expansion"; the BSP FAQ 1.9 for splitting convex polygons). */
#include "brush.h"

#include "mathlib.h"
#include "mem.h"
#include "polytope.h"

#include <ctype.h>
#include <math.h>
#include <string.h>

/* ---- planes ------------------------------------------------------------------ */

void bsp_plane_snap(bsp_dplane *p)
{
    for (int i = 0; i < 3; i++) {
        double axis[3] = {0, 0, 0};
        axis[i] = p->normal[i] > 0 ? 1.0 : -1.0;
        double dx = p->normal[0] - axis[0], dy = p->normal[1] - axis[1], dz = p->normal[2] - axis[2];
        if (dx * dx + dy * dy + dz * dz < BSP_NORMAL_SNAP * BSP_NORMAL_SNAP) {
            memcpy(p->normal, axis, sizeof axis);
            break;
        }
    }
    double r = nearbyint(p->dist);
    if (fabs(p->dist - r) < BSP_DIST_SNAP)
        p->dist = r + 0.0; /* + 0.0 turns -0 into +0 */
}

int bsp_plane_from_points(const double p0[3], const double p1[3], const double p2[3],
                          bsp_dplane *out)
{
    for (int i = 0; i < 3; i++)
        if (!isfinite(p0[i]) || !isfinite(p1[i]) || !isfinite(p2[i]))
            return -1;
    /* qbsp: t1 = p0 - p1, t2 = p2 - p1, normal = t1 x t2, dist = p1 . normal */
    double t1[3], t2[3], n[3];
    bsp_sub3(p0, p1, t1);
    bsp_sub3(p2, p1, t2);
    bsp_cross3(t1, t2, n);
    double len = sqrt(bsp_dot3(n, n));
    double scale = sqrt(bsp_dot3(t1, t1) * bsp_dot3(t2, t2));
    if (!(len > 1e-12 * scale) || !isfinite(len))
        return -1;
    for (int i = 0; i < 3; i++)
        out->normal[i] = n[i] / len;
    out->dist = bsp_dot3(p1, out->normal);
    bsp_plane_snap(out);
    return 0;
}

int bsp_plane_type(const bsp_dplane *p)
{
    for (int i = 0; i < 3; i++)
        if (p->normal[i] == 1.0 || p->normal[i] == -1.0)
            return i;
    return BSP_PLANE_ANY;
}

/* ---- plane pool ---------------------------------------------------------------- */

void bsp_plane_pool_init(bsp_plane_pool *pool)
{
    memset(pool, 0, sizeof *pool);
}

void bsp_plane_pool_free(bsp_plane_pool *pool)
{
    bsp_mem_free(pool->planes);
    bsp_mem_free(pool->types);
    bsp_mem_free(pool->buckets);
    bsp_mem_free(pool->next);
    bsp_mem_free(pool->groups);
    bsp_mem_free(pool->group_buckets);
    bsp_mem_free(pool->spans);
    bsp_mem_free(pool->slots);
    bsp_mem_free(pool->plane_group);
    bsp_mem_free(pool->dist_buckets);
    bsp_mem_free(pool->dist_next);
    memset(pool, 0, sizeof *pool);
}

/* Buckets are BSP_POOL_BUCKET_WIDTH of distance wide, more than twice the
 * matching tolerance, so a distance has to look in at most two. They were
 * one unit wide: with 30,000 generated brushes (812,000 planes) a bucket
 * then held ~11 pairs and the pool's searches took 27% of the compile. */
#define BSP_POOL_BUCKET_WIDTH (4 * BSP_POOL_DIST_EPS)

static size_t bsp_pool_bucket(const bsp_plane_pool *pool, double dist)
{
    double k = floor(dist / BSP_POOL_BUCKET_WIDTH);
    int64_t key = (int64_t)k;
    uint64_t h = (uint64_t)key * 0x9E3779B97F4A7C15ull;
    return (size_t)(h >> 32) & (pool->num_buckets - 1);
}

static int bsp_pool_rehash(bsp_plane_pool *pool, size_t num_buckets)
{
    int32_t *buckets = bsp_mem_array(num_buckets, sizeof *buckets);
    if (!buckets)
        return -1;
    for (size_t i = 0; i < num_buckets; i++)
        buckets[i] = -1;
    bsp_mem_free(pool->buckets);
    pool->buckets = buckets;
    pool->num_buckets = num_buckets;
    size_t pairs = pool->num_planes / 2;
    /* Re-insert in index order so chains stay in a fixed order. */
    for (size_t k = 0; k < pairs; k++) {
        size_t b = bsp_pool_bucket(pool, pool->planes[2 * k].dist);
        pool->next[k] = buckets[b];
        buckets[b] = (int32_t)k;
    }
    return 0;
}

static int bsp_pool_match(const bsp_dplane *a, const double n[3], double d, double sign)
{
    return fabs(a->normal[0] - sign * n[0]) <= BSP_POOL_NORMAL_EPS &&
           fabs(a->normal[1] - sign * n[1]) <= BSP_POOL_NORMAL_EPS &&
           fabs(a->normal[2] - sign * n[2]) <= BSP_POOL_NORMAL_EPS &&
           fabs(a->dist - sign * d) <= BSP_POOL_DIST_EPS;
}

/* Searches the buckets of distance `d` for n,d (sign +1) or its opposite
 * (sign -1 compares against the negation). */
static int32_t bsp_pool_search(const bsp_plane_pool *pool, const double n[3], double d)
{
    /* n is canonical (its major component m positive). A canonical plane
     * within BSP_POOL_NORMAL_EPS of -n has that component negative, so
     * another one, -n_j, at least n_m - BSP_POOL_NORMAL_EPS: n then has a
     * component within twice the tolerance of n_m in size. Without one the
     * opposite cannot match, and its buckets are not read. */
    int major = 0;
    for (int i = 1; i < 3; i++)
        if (fabs(n[i]) > fabs(n[major]))
            major = i;
    int tie = !(n[major] > 10 * BSP_POOL_NORMAL_EPS);
    for (int i = 0; i < 3; i++)
        tie |= i != major && fabs(n[i]) >= n[major] - 10 * BSP_POOL_NORMAL_EPS;
    for (int s = 0; s < 1 + tie; s++) {
        double sign = s ? -1.0 : 1.0;
        double stored = sign * d; /* distance the matching canonical plane has */
        size_t b0 = bsp_pool_bucket(pool, stored - BSP_POOL_DIST_EPS);
        size_t b1 = bsp_pool_bucket(pool, stored + BSP_POOL_DIST_EPS);
        BSP_PREFETCH(&pool->buckets[b1]);
        for (int pass = 0; pass < 2; pass++) {
            size_t b = pass ? b1 : b0;
            if (pass && b1 == b0)
                break;
            for (int32_t k = pool->buckets[b]; k >= 0; k = pool->next[k]) {
                if (bsp_pool_match(&pool->planes[2 * (size_t)k], n, d, sign))
                    return 2 * k + s;
            }
        }
    }
    return -1;
}

/* The index of bsp_plane_pool_find_face. A face can only lie on a plane
 * whose normal n is within BSP_POOL_FACE_NORMAL_EPS of its own and whose
 * distance is within BSP_ON_EPSILON of n.x for the face's first point x.
 * Planes are grouped by their exact normal (a hash on the normal's bits);
 * within a group they are hashed on the distance in buckets
 * BSP_POOL_FACE_DIST_WIDTH wide, so that one group costs one or two
 * bucket reads. The groups a lookup reads come from a table keyed on the
 * normal's cell and the span of the distance (BSP_POOL_FACE_SPAN
 * buckets): each group has one entry (bsp_pool_span) per span that holds
 * one of its planes, chained per cell and span. Within a cell a normal
 * can move n.x across a range of at most the cell's width (clipped to the
 * tolerance) times |x|, summed over the components, and a lookup reads
 * the spans of that range only.
 * Cells are four times the normal tolerance wide and centred on 0 and +-1,
 * so that a lookup visits one cell per component when the face's normal
 * component is within the tolerance of those and a cell's centre (every
 * axial face and every component 0 of a bevel), about 1.5 otherwise.
 * Spans are 16,384 buckets (131 units): a face 30,000 units from the
 * origin reads one or two per cell.
 * Keying the cells alone read every group of the cell: the edge bevels of
 * rotated brushes have a normal component of exactly 0, their normals
 * pile up on the three axis circles, and with 100,000 generated brushes a
 * lookup read up to 128 groups of planes thousands of units away (48% of
 * a compile of 159 s). Before that, one chain per cell read every axial
 * plane of the level for each face of an axial brush. */
#define BSP_POOL_FACE_CELL (4 * BSP_POOL_FACE_NORMAL_EPS)
#define BSP_POOL_FACE_DIST_WIDTH (8 * BSP_ON_EPSILON)
#define BSP_POOL_FACE_SPAN 16384
/* Past this many spans per cell (a face some 10^6 units from the origin;
 * the faces the compile looks up lie within BSP_WORLD_LIMIT) the lookup
 * scans the planes instead. */
#define BSP_POOL_FACE_MAX_SPANS 64

static uint64_t bsp_pool_mix(uint64_t h)
{
    h ^= h >> 33;
    h *= 0xFF51AFD7ED558CCDull;
    h ^= h >> 33;
    return h;
}

/* floor(v) clamped to +-2^62 (a distance past any level's still gets a
 * key, in order). */
static int64_t bsp_pool_floor(double v)
{
    const double lim = 4611686018427387904.0; /* 2^62 */
    double k = floor(v);
    return k >= lim ? INT64_C(4611686018427387904) : k <= -lim ? -INT64_C(4611686018427387904) : (int64_t)k;
}

static int64_t bsp_pool_face_dist_key(double d)
{
    return bsp_pool_floor(d / BSP_POOL_FACE_DIST_WIDTH);
}

static int64_t bsp_pool_span_of(int64_t dist_key)
{
    int64_t s = dist_key / BSP_POOL_FACE_SPAN;
    return s * BSP_POOL_FACE_SPAN > dist_key ? s - 1 : s; /* floor */
}

/* Cell c holds the components in [(c - 1/2) w, (c + 1/2) w); the cells
 * are clamped to [BSP_POOL_CELL_MIN, BSP_POOL_CELL_MAX] (a unit normal's
 * lie within +-250), the two ends holding everything beyond. */
#define BSP_POOL_CELL_MIN (-256)
#define BSP_POOL_CELL_MAX 255
static void bsp_pool_face_cell(const double n[3], double offset, int32_t c[3])
{
    for (int k = 0; k < 3; k++) {
        int64_t v = bsp_pool_floor((n[k] + offset) / BSP_POOL_FACE_CELL + 0.5);
        c[k] = v < BSP_POOL_CELL_MIN ? BSP_POOL_CELL_MIN : v > BSP_POOL_CELL_MAX ? BSP_POOL_CELL_MAX : (int32_t)v;
    }
}

/* The span table's key: the cell in 9 bits per component and the span in
 * 37 (spans past that, of distances beyond 9e12, share the end ones; a
 * lookup reaching them scans instead). */
#define BSP_POOL_SPAN_MIN (-(INT64_C(1) << 36))
#define BSP_POOL_SPAN_MAX ((INT64_C(1) << 36) - 1)
static uint64_t bsp_pool_slot_key(const int32_t c[3], int64_t span)
{
    span = span < BSP_POOL_SPAN_MIN ? BSP_POOL_SPAN_MIN : span > BSP_POOL_SPAN_MAX ? BSP_POOL_SPAN_MAX : span;
    return (uint64_t)(c[0] & 511) | (uint64_t)(c[1] & 511) << 9 | (uint64_t)(c[2] & 511) << 18 |
           ((uint64_t)span & ((UINT64_C(1) << 37) - 1)) << 27;
}

static size_t bsp_pool_group_bucket(const bsp_plane_pool *pool, const double n[3])
{
    uint64_t h = 0;
    for (int k = 0; k < 3; k++) {
        double v = n[k] + 0.0; /* -0 hashes as +0, as it compares */
        uint64_t bits;
        memcpy(&bits, &v, sizeof bits);
        h = bsp_pool_mix(h ^ bits);
    }
    return (size_t)h & (pool->num_group_buckets - 1);
}

/* The slot of a key: its own, or the empty one it would take. */
static size_t bsp_pool_slot_find(const bsp_pool_slot *slots, size_t num_slots, uint64_t key)
{
    size_t i = (size_t)bsp_pool_mix(key * 0x9E3779B97F4A7C15ull) & (num_slots - 1);
    while (slots[i].head >= 0 && slots[i].key != key)
        i = (i + 1) & (num_slots - 1);
    return i;
}

static size_t bsp_pool_dist_bucket(const bsp_plane_pool *pool, int32_t group, int64_t key)
{
    uint64_t h = (uint64_t)group * 0x9E3779B97F4A7C15ull ^ (uint64_t)key * 0xC2B2AE3D27D4EB4Full;
    return (size_t)(h >> 32) & (pool->num_dist_buckets - 1);
}

static void bsp_pool_dist_insert(bsp_plane_pool *pool, size_t i)
{
    size_t b = bsp_pool_dist_bucket(pool, pool->plane_group[i], bsp_pool_face_dist_key(pool->planes[i].dist));
    pool->dist_next[i] = pool->dist_buckets[b];
    pool->dist_buckets[b] = (int32_t)i;
}

static void bsp_pool_group_link(bsp_plane_pool *pool, int32_t g)
{
    size_t b = bsp_pool_group_bucket(pool, pool->groups[g].normal);
    pool->groups[g].next = pool->group_buckets[b];
    pool->group_buckets[b] = g;
}

/* Grows one of the face index's chained hashes to 4 times its buckets
 * (512 at first, all -1) when it has fewer than `need`: 1 when it did (the
 * entries must be linked again), 0 when it was large enough, -1 when out
 * of memory (it is then as it was). */
static int bsp_pool_grow_buckets(int32_t **buckets, size_t *num_buckets, size_t need)
{
    if (*num_buckets >= need)
        return 0;
    size_t n = *num_buckets ? *num_buckets * 4 : 512;
    int32_t *grown = bsp_mem_array(n, sizeof *grown);
    if (!grown)
        return -1;
    for (size_t i = 0; i < n; i++)
        grown[i] = -1;
    bsp_mem_free(*buckets);
    *buckets = grown;
    *num_buckets = n;
    return 1;
}

/* Keeps the span table at most half full with two more cells and spans:
 * 0, or -1 when out of memory (it is then as it was). */
static int bsp_pool_grow_slots(bsp_plane_pool *pool)
{
    if (2 * (pool->num_used_slots + 2) <= pool->num_slots)
        return 0;
    size_t n = pool->num_slots ? pool->num_slots * 4 : 1024;
    bsp_pool_slot *grown = bsp_mem_array(n, sizeof *grown);
    if (!grown)
        return -1;
    for (size_t i = 0; i < n; i++)
        grown[i].head = -1;
    for (size_t i = 0; i < pool->num_slots; i++)
        if (pool->slots[i].head >= 0)
            grown[bsp_pool_slot_find(grown, n, pool->slots[i].key)] = pool->slots[i];
    bsp_mem_free(pool->slots);
    pool->slots = grown;
    pool->num_slots = n;
    return 0;
}

/* Room for two more planes, their groups and spans in the face index, the
 * hashes grown to at least as many buckets as entries. -1 when out of
 * memory (the index then finds what it found before). */
static int bsp_pool_face_reserve(bsp_plane_pool *pool)
{
    size_t need = pool->num_planes + 2;
    if (bsp_mem_reserve((void **)&pool->plane_group, &pool->max_plane_group, need, sizeof *pool->plane_group) != 0 ||
        bsp_mem_reserve((void **)&pool->dist_next, &pool->max_dist_next, need, sizeof *pool->dist_next) != 0 ||
        bsp_mem_reserve((void **)&pool->groups, &pool->max_groups, pool->num_groups + 2, sizeof *pool->groups) != 0 ||
        bsp_mem_reserve((void **)&pool->spans, &pool->max_spans, pool->num_spans + 2, sizeof *pool->spans) != 0 ||
        bsp_pool_grow_slots(pool) != 0)
        return -1;
    int grown = bsp_pool_grow_buckets(&pool->group_buckets, &pool->num_group_buckets, pool->num_groups + 2);
    for (size_t g = 0; grown > 0 && g < pool->num_groups; g++)
        bsp_pool_group_link(pool, (int32_t)g);
    if (grown < 0 || (grown = bsp_pool_grow_buckets(&pool->dist_buckets, &pool->num_dist_buckets, need)) < 0)
        return -1;
    for (size_t i = 0; grown > 0 && i < pool->num_planes; i++)
        bsp_pool_dist_insert(pool, i);
    return 0;
}

/* Adds plane i (room reserved) to the face index: to the group of its
 * exact normal (a new group when none has it) and to the group's span of
 * its distance (a new span when the group has no plane there yet). */
static void bsp_pool_face_insert(bsp_plane_pool *pool, size_t i)
{
    const double *n = pool->planes[i].normal;
    int32_t g = pool->group_buckets[bsp_pool_group_bucket(pool, n)];
    for (; g >= 0; g = pool->groups[g].next) {
        const double *m = pool->groups[g].normal;
        if (m[0] == n[0] && m[1] == n[1] && m[2] == n[2])
            break;
    }
    if (g < 0) {
        g = (int32_t)pool->num_groups++;
        memcpy(pool->groups[g].normal, n, sizeof pool->groups[g].normal);
        bsp_pool_group_link(pool, g);
    }
    pool->plane_group[i] = g;
    bsp_pool_dist_insert(pool, i);

    int32_t c[3];
    bsp_pool_face_cell(pool->groups[g].normal, 0.0, c);
    int64_t key = bsp_pool_span_of(bsp_pool_face_dist_key(pool->planes[i].dist));
    uint64_t skey = bsp_pool_slot_key(c, key);
    bsp_pool_slot *slot = &pool->slots[bsp_pool_slot_find(pool->slots, pool->num_slots, skey)];
    int32_t s = slot->head;
    while (s >= 0 && pool->spans[s].group != g)
        s = pool->spans[s].next;
    if (s >= 0)
        return;
    if (slot->head < 0) {
        slot->key = skey;
        pool->num_used_slots++;
    }
    s = (int32_t)pool->num_spans++;
    pool->spans[s].group = g;
    pool->spans[s].plane = (int32_t)i;
    pool->spans[s].next = slot->head;
    slot->head = s;
}

/* Plane i faces the same way as own within the tolerance and every point
 * of w lies within BSP_ON_EPSILON of it. */
static int bsp_pool_face_on(const bsp_dplane *p, const bsp_dplane *own, const bsp_winding *w)
{
    int on = fabs(p->normal[0] - own->normal[0]) <= BSP_POOL_FACE_NORMAL_EPS &&
             fabs(p->normal[1] - own->normal[1]) <= BSP_POOL_FACE_NORMAL_EPS &&
             fabs(p->normal[2] - own->normal[2]) <= BSP_POOL_FACE_NORMAL_EPS;
    for (int j = 0; j < w->num_points && on; j++)
        on = fabs(bsp_dot3(w->points[j], p->normal) - p->dist) <= BSP_ON_EPSILON;
    return on;
}

/* The earliest plane before `plane` that the face lies on, by a scan. */
static int32_t bsp_pool_face_scan(const bsp_plane_pool *pool, int32_t plane, const bsp_winding *w)
{
    for (int32_t i = 0; i < plane; i++)
        if (bsp_pool_face_on(&pool->planes[i], &pool->planes[plane], w))
            return i;
    return -1;
}

/* The span keys a group in cell c may have a candidate plane in: those of
 * the distances n.x +- 3 BSP_ON_EPSILON for every n of the cell within the
 * tolerance of own (BSP_ON_EPSILON of margin over the 2 the buckets are
 * read with, far above the rounding of the sums). */
static void bsp_pool_cell_spans(const int32_t c[3], const double own[3], const double x[3], int64_t *s0, int64_t *s1)
{
    double lo = 0, hi = 0;
    for (int k = 0; k < 3; k++) {
        double a = own[k] - BSP_POOL_FACE_NORMAL_EPS, b = own[k] + BSP_POOL_FACE_NORMAL_EPS;
        if (c[k] > BSP_POOL_CELL_MIN)
            a = fmax(a, (c[k] - 0.5) * BSP_POOL_FACE_CELL);
        if (c[k] < BSP_POOL_CELL_MAX)
            b = fmin(b, (c[k] + 0.5) * BSP_POOL_FACE_CELL);
        b = fmax(a, b);
        lo += fmin(a * x[k], b * x[k]);
        hi += fmax(a * x[k], b * x[k]);
    }
    *s0 = bsp_pool_span_of(bsp_pool_face_dist_key(lo - 3 * BSP_ON_EPSILON));
    *s1 = bsp_pool_span_of(bsp_pool_face_dist_key(hi + 3 * BSP_ON_EPSILON));
}

/* The earliest plane of group g before *best and `plane` that the face
 * lies on, among the buckets of span `key` within twice BSP_ON_EPSILON of
 * the first point's distance (where a plane the first point is within
 * BSP_ON_EPSILON of lies). */
static void bsp_pool_face_group(const bsp_plane_pool *pool, int32_t g, int64_t key, int32_t plane,
                                const bsp_winding *w, int32_t *best)
{
    const bsp_dplane *own = &pool->planes[plane];
    double v = bsp_dot3(w->points[0], pool->groups[g].normal);
    int64_t first = key * BSP_POOL_FACE_SPAN;
    int64_t k0 = bsp_pool_face_dist_key(v - 2 * BSP_ON_EPSILON);
    int64_t k1 = bsp_pool_face_dist_key(v + 2 * BSP_ON_EPSILON);
    if (k0 < first)
        k0 = first;
    if (k1 > first + BSP_POOL_FACE_SPAN - 1)
        k1 = first + BSP_POOL_FACE_SPAN - 1;
    for (int64_t k = k0; k <= k1; k++)
        for (int32_t i = pool->dist_buckets[bsp_pool_dist_bucket(pool, g, k)]; i >= 0; i = pool->dist_next[i]) {
            if (i >= plane || (*best >= 0 && i >= *best) || pool->plane_group[i] != g ||
                bsp_pool_face_dist_key(pool->planes[i].dist) != k)
                continue;
            if (bsp_pool_face_on(&pool->planes[i], own, w))
                *best = i;
        }
}

int32_t bsp_plane_pool_find_face(const bsp_plane_pool *pool, int32_t plane, const bsp_winding *w)
{
    if (!pool->num_slots || !w || plane < 0 || (size_t)plane >= pool->num_planes)
        return -1;
    if (w->num_points == 0) /* no point to place the face: any earlier plane facing its way */
        return bsp_pool_face_scan(pool, plane, w);
    const double *own = pool->planes[plane].normal;
    int32_t best = -1, lo[3], hi[3], c[3];
    bsp_pool_face_cell(own, -BSP_POOL_FACE_NORMAL_EPS, lo);
    bsp_pool_face_cell(own, BSP_POOL_FACE_NORMAL_EPS, hi);
    for (c[0] = lo[0]; c[0] <= hi[0]; c[0]++)
        for (c[1] = lo[1]; c[1] <= hi[1]; c[1]++)
            for (c[2] = lo[2]; c[2] <= hi[2]; c[2]++) {
                int64_t s0, s1;
                bsp_pool_cell_spans(c, own, w->points[0], &s0, &s1);
                if (s1 - s0 >= BSP_POOL_FACE_MAX_SPANS || s0 <= BSP_POOL_SPAN_MIN || s1 >= BSP_POOL_SPAN_MAX)
                    return bsp_pool_face_scan(pool, plane, w);
                for (int64_t key = s0; key <= s1; key++) {
                    int32_t s = pool->slots[bsp_pool_slot_find(pool->slots, pool->num_slots, bsp_pool_slot_key(c, key))].head;
                    for (; s >= 0; s = pool->spans[s].next) {
                        const bsp_pool_span *sp = &pool->spans[s];
                        const double *n = pool->groups[sp->group].normal;
                        if (sp->plane < plane && (best < 0 || sp->plane < best) &&
                            fabs(n[0] - own[0]) <= BSP_POOL_FACE_NORMAL_EPS &&
                            fabs(n[1] - own[1]) <= BSP_POOL_FACE_NORMAL_EPS &&
                            fabs(n[2] - own[2]) <= BSP_POOL_FACE_NORMAL_EPS)
                            bsp_pool_face_group(pool, sp->group, key, plane, w, &best);
                    }
                }
            }
    return best;
}

int32_t bsp_plane_pool_find(bsp_plane_pool *pool, const double normal[3], double dist)
{
    bsp_dplane p;
    memcpy(p.normal, normal, sizeof p.normal);
    p.dist = dist;
    bsp_plane_snap(&p);

    /* Canonical orientation: the largest component (first on ties) positive. */
    int major = 0;
    for (int i = 1; i < 3; i++)
        if (fabs(p.normal[i]) > fabs(p.normal[major]))
            major = i;
    int flip = p.normal[major] < 0;
    if (flip) {
        for (int i = 0; i < 3; i++)
            p.normal[i] = -p.normal[i] + 0.0;
        p.dist = -p.dist + 0.0;
    }

    if (pool->num_buckets) {
        int32_t found = bsp_pool_search(pool, p.normal, p.dist);
        if (found >= 0)
            return found ^ flip;
    }

    size_t pairs = pool->num_planes / 2;
    if (pairs >= INT32_MAX / 2 - 1)
        return -1;
    if (bsp_mem_reserve((void **)&pool->planes, &pool->max_planes, pool->num_planes + 2,
                        sizeof *pool->planes) != 0)
        return -1;
    if (bsp_mem_reserve((void **)&pool->types, &pool->max_types, pool->num_planes + 2, 1) != 0)
        return -1;
    if (bsp_mem_reserve((void **)&pool->next, &pool->max_next, pairs + 1, sizeof *pool->next) != 0)
        return -1;
    if (pool->num_buckets < 2 * (pairs + 1) && bsp_pool_rehash(pool, pool->num_buckets ? pool->num_buckets * 4 : 256) != 0)
        return -1;
    if (bsp_pool_face_reserve(pool) != 0)
        return -1;
    bsp_dplane *a = &pool->planes[pool->num_planes];
    a[0] = p;
    for (int i = 0; i < 3; i++)
        a[1].normal[i] = -p.normal[i] + 0.0;
    a[1].dist = -p.dist + 0.0;
    pool->types[pool->num_planes] = pool->types[pool->num_planes + 1] = (uint8_t)bsp_plane_type(&p);
    pool->num_planes += 2;
    size_t b = bsp_pool_bucket(pool, p.dist);
    pool->next[pairs] = pool->buckets[b];
    pool->buckets[b] = (int32_t)pairs;
    bsp_pool_face_insert(pool, pool->num_planes - 2);
    bsp_pool_face_insert(pool, pool->num_planes - 1);
    return (int32_t)(2 * pairs) ^ flip;
}

/* ---- windings ------------------------------------------------------------------ */

bsp_winding *bsp_winding_alloc(int max_points)
{
    if (max_points < 0 || (size_t)max_points > (SIZE_MAX - sizeof(bsp_winding)) / sizeof(double[3]))
        return NULL;
    bsp_winding *w = bsp_mem_alloc(sizeof *w + (size_t)max_points * sizeof(double[3]));
    if (w) {
        w->num_points = 0;
        w->max_points = max_points;
    }
    return w;
}

void bsp_winding_free(bsp_winding *w)
{
    bsp_mem_free(w);
}

bsp_winding *bsp_winding_copy(const bsp_winding *w)
{
    bsp_winding *c = bsp_winding_alloc(w->num_points);
    if (c) {
        c->num_points = w->num_points;
        memcpy(c->points, w->points, (size_t)w->num_points * sizeof(double[3]));
    }
    return c;
}

bsp_winding *bsp_winding_reverse(const bsp_winding *w)
{
    bsp_winding *c = bsp_winding_alloc(w->num_points);
    if (c) {
        c->num_points = w->num_points;
        for (int i = 0; i < w->num_points; i++)
            memcpy(c->points[i], w->points[w->num_points - 1 - i], sizeof(double[3]));
    }
    return c;
}

bsp_winding *bsp_winding_base(const bsp_dplane *p, double size)
{
    /* An up vector away from the normal's major axis, made orthogonal. */
    int major = 0;
    for (int i = 1; i < 3; i++)
        if (fabs(p->normal[i]) > fabs(p->normal[major]))
            major = i;
    double u[3] = {0, 0, 0};
    u[major == 2 ? 0 : 2] = 1;
    double k = bsp_dot3(u, p->normal);
    for (int i = 0; i < 3; i++)
        u[i] -= k * p->normal[i];
    bsp_normalize3(u);
    double v[3];
    bsp_cross3(p->normal, u, v); /* u x v = normal: counter-clockwise from the front */
    bsp_winding *w = bsp_winding_alloc(4);
    if (!w)
        return NULL;
    static const double su[4] = {1, -1, -1, 1}, sv[4] = {1, 1, -1, -1};
    for (int j = 0; j < 4; j++)
        for (int i = 0; i < 3; i++)
            w->points[j][i] = p->normal[i] * p->dist + size * (su[j] * u[i] + sv[j] * v[i]);
    w->num_points = 4;
    return w;
}

#define BSP_SIDE_FRONT 0
#define BSP_SIDE_BACK 1
#define BSP_SIDE_ON 2
/* bsp_winding_cut's *whole is bsp_winding_classify's answer when not cut */
_Static_assert(BSP_SIDE_FRONT == BSP_WINDING_FRONT && BSP_SIDE_BACK == BSP_WINDING_BACK, "side values");

/* The point where edge a (distance da) -> b (distance db) crosses p; axial
 * components are set exactly so that split faces stay on axial planes. */
void bsp_edge_cross(const double a[3], const double b[3], double da, double db,
                    const bsp_dplane *p, double out[3])
{
    double t = da / (da - db);
    for (int i = 0; i < 3; i++) {
        if (p->normal[i] == 1.0)
            out[i] = p->dist;
        else if (p->normal[i] == -1.0)
            out[i] = -p->dist;
        else
            out[i] = a[i] + t * (b[i] - a[i]);
    }
}

static int bsp_point_side(double d, double eps)
{
    return d > eps ? BSP_SIDE_FRONT : d < -eps ? BSP_SIDE_BACK : BSP_SIDE_ON;
}

/* Appends the parts of w cut by p to f and b (either may be NULL), which
 * have room for w->num_points + 4 more points. */
static void bsp_winding_fill(const bsp_winding *w, const bsp_dplane *p, double eps, bsp_winding *f,
                             bsp_winding *b)
{
    int n = w->num_points;
    for (int i = 0; i < n; i++) {
        const double *a = w->points[i], *c = w->points[(i + 1) % n];
        double da = bsp_dot3(a, p->normal) - p->dist;
        double dc = bsp_dot3(c, p->normal) - p->dist;
        int sa = bsp_point_side(da, eps), sc = bsp_point_side(dc, eps);
        if (sa != BSP_SIDE_BACK && f)
            memcpy(f->points[f->num_points++], a, sizeof(double[3]));
        if (sa != BSP_SIDE_FRONT && b)
            memcpy(b->points[b->num_points++], a, sizeof(double[3]));
        if (sa == BSP_SIDE_ON || sc == BSP_SIDE_ON || sa == sc)
            continue;
        double mid[3];
        bsp_edge_cross(a, c, da, dc, p, mid);
        if (f)
            memcpy(f->points[f->num_points++], mid, sizeof mid);
        if (b)
            memcpy(b->points[b->num_points++], mid, sizeof mid);
    }
}

/* Shared by split and chop: fills the requested parts (front/back may be
 * NULL when not wanted). Returns BSP_OK or BSP_ERR_NOMEM. *whole is set to
 * the side the winding lies on when it is not cut (-1 when cut). */
static int bsp_winding_cut(const bsp_winding *w, const bsp_dplane *p, double eps,
                           bsp_winding **front, bsp_winding **back, int *whole)
{
    if (front)
        *front = NULL;
    if (back)
        *back = NULL;
    int where = bsp_winding_classify(w, p, eps);
    *whole = where == BSP_WINDING_CUT ? -1 : where;
    if (*whole >= 0)
        return BSP_OK;
    bsp_winding *f = NULL, *b = NULL;
    if (front && !(f = bsp_winding_alloc(w->num_points + 4)))
        return BSP_ERR_NOMEM;
    if (back && !(b = bsp_winding_alloc(w->num_points + 4))) {
        bsp_winding_free(f);
        return BSP_ERR_NOMEM;
    }
    bsp_winding_fill(w, p, eps, f, b);
    if (front)
        *front = f;
    if (back)
        *back = b;
    return BSP_OK;
}

int bsp_winding_split(const bsp_winding *w, const bsp_dplane *p, double eps,
                      bsp_winding **front, bsp_winding **back)
{
    int whole;
    if (bsp_winding_cut(w, p, eps, front, back, &whole) != BSP_OK)
        return BSP_ERR_NOMEM;
    if (whole >= 0) {
        bsp_winding *c = bsp_winding_copy(w);
        if (!c)
            return BSP_ERR_NOMEM;
        if (whole == BSP_SIDE_FRONT)
            *front = c;
        else
            *back = c;
    }
    return BSP_OK;
}

int bsp_winding_chop(bsp_winding **w, const bsp_dplane *p, double eps)
{
    int whole;
    bsp_winding *b;
    if (bsp_winding_cut(*w, p, eps, NULL, &b, &whole) != BSP_OK) {
        bsp_winding_free(*w);
        *w = NULL;
        return BSP_ERR_NOMEM;
    }
    if (whole == BSP_SIDE_BACK)
        return BSP_OK;
    bsp_winding_free(*w);
    *w = whole == BSP_SIDE_FRONT ? NULL : b;
    return BSP_OK;
}

void bsp_winding_area_vector(const bsp_winding *w, double out[3])
{
    out[0] = out[1] = out[2] = 0;
    for (int i = 1; i + 1 < w->num_points; i++) {
        double e1[3], e2[3], c[3];
        bsp_sub3(w->points[i], w->points[0], e1);
        bsp_sub3(w->points[i + 1], w->points[0], e2);
        bsp_cross3(e1, e2, c);
        for (int k = 0; k < 3; k++)
            out[k] += c[k];
    }
}

double bsp_winding_area(const bsp_winding *w)
{
    double a[3];
    bsp_winding_area_vector(w, a);
    return 0.5 * sqrt(bsp_dot3(a, a));
}

void bsp_winding_center(const bsp_winding *w, double out[3])
{
    double total = 0, acc[3] = {0, 0, 0}, avg[3] = {0, 0, 0};
    for (int i = 0; i < w->num_points; i++)
        for (int k = 0; k < 3; k++)
            avg[k] += w->points[i][k];
    for (int i = 1; i + 1 < w->num_points; i++) {
        double e1[3], e2[3], c[3];
        bsp_sub3(w->points[i], w->points[0], e1);
        bsp_sub3(w->points[i + 1], w->points[0], e2);
        bsp_cross3(e1, e2, c);
        double a = sqrt(bsp_dot3(c, c));
        total += a;
        for (int k = 0; k < 3; k++)
            acc[k] += a * (w->points[0][k] + w->points[i][k] + w->points[i + 1][k]) / 3.0;
    }
    for (int k = 0; k < 3; k++)
        out[k] = total > 0 ? acc[k] / total : (w->num_points ? avg[k] / w->num_points : 0);
}

/* ---- contents ---------------------------------------------------------------------- */

static int bsp_prefix_nocase(const char *s, const char *prefix)
{
    for (; *prefix; s++, prefix++)
        if (tolower((unsigned char)*s) != *prefix)
            return 0;
    return 1;
}

static int bsp_equal_nocase(const char *s, const char *name)
{
    return bsp_prefix_nocase(s, name) && s[strlen(name)] == '\0';
}

int bsp_texture_contents(const char *texture)
{
    if (texture[0] == '*') {
        if (bsp_prefix_nocase(texture + 1, "slime"))
            return BSP_CONTENTS_SLIME;
        if (bsp_prefix_nocase(texture + 1, "lava"))
            return BSP_CONTENTS_LAVA;
        return BSP_CONTENTS_WATER;
    }
    if (bsp_prefix_nocase(texture, "sky"))
        return BSP_CONTENTS_SKY;
    if (bsp_equal_nocase(texture, "clip"))
        return BSP_BRUSH_CLIP;
    /* ericw-tools qbsp map.cc, Brush_GetContents: the tool textures by
     * their whole name, case-insensitive. */
    if (bsp_equal_nocase(texture, "hint") || bsp_equal_nocase(texture, "hintskip"))
        return BSP_BRUSH_HINT;
    if (bsp_equal_nocase(texture, "origin"))
        return BSP_BRUSH_ORIGIN;
    return BSP_CONTENTS_SOLID;
}

int bsp_sides_contents(const bsp_map_side *sides, int num_sides, int rule, int *mixed)
{
    int decide = -1;
    if (rule == BSP_CONTENTS_RULE_ID) {
        decide = num_sides - 1;
    } else {
        for (int i = 0; i < num_sides && decide < 0; i++)
            if (bsp_texture_contents(sides[i].texture) != BSP_BRUSH_HINT)
                decide = i;
    }
    int cls = decide < 0 ? BSP_BRUSH_HINT : bsp_texture_contents(sides[decide].texture);
    if (mixed) {
        *mixed = -1;
        for (int i = 0; i < num_sides && *mixed < 0 && decide >= 0; i++) {
            int c = bsp_texture_contents(sides[i].texture);
            if (c != BSP_BRUSH_HINT && c != cls)
                *mixed = i;
        }
    }
    return cls;
}

int bsp_hull_contents(int cls, int box_hull)
{
    if (cls == BSP_BRUSH_HINT || cls == BSP_BRUSH_ORIGIN)
        return BSP_CONTENTS_EMPTY;
    if (!box_hull)
        return cls == BSP_BRUSH_CLIP ? BSP_CONTENTS_EMPTY : cls;
    if (cls == BSP_CONTENTS_SOLID || cls == BSP_CONTENTS_SKY || cls == BSP_BRUSH_CLIP)
        return BSP_CONTENTS_SOLID;
    return BSP_CONTENTS_EMPTY;
}

/* ---- brushes ------------------------------------------------------------------------- */

const char *bsp_brush_defect_name(int defect)
{
    static const char *const names[BSP_BRUSH_DEFECT_COUNT] = {
        "ok", "side without a plane (collinear points)", "duplicate plane",
        "fewer than 4 faces", "no volume", "unbounded",
    };
    if (defect < 0 || defect >= BSP_BRUSH_DEFECT_COUNT)
        return "unknown defect";
    return names[defect];
}

bsp_brush *bsp_brush_alloc(int max_sides)
{
    if (max_sides < 0)
        return NULL;
    bsp_brush *b = bsp_mem_calloc(1, sizeof *b);
    if (!b)
        return NULL;
    b->max_sides = max_sides;
    if (max_sides && !(b->sides = bsp_mem_calloc((size_t)max_sides, sizeof *b->sides))) {
        bsp_mem_free(b);
        return NULL;
    }
    return b;
}

static void bsp_side_free_visible(bsp_side *s)
{
    for (int i = 0; i < s->num_visible; i++)
        bsp_winding_free(s->visible[i]);
    bsp_mem_free(s->visible);
    s->visible = NULL;
    s->num_visible = 0;
}

void bsp_brush_free(bsp_brush *b)
{
    if (!b)
        return;
    for (int i = 0; i < b->num_sides; i++) {
        bsp_winding_free(b->sides[i].winding);
        bsp_side_free_visible(&b->sides[i]);
    }
    bsp_mem_free(b->sides);
    bsp_mem_free(b);
}

bsp_brush *bsp_brush_copy(const bsp_brush *b)
{
    bsp_brush *c = bsp_brush_alloc(b->num_sides);
    if (!c)
        return NULL;
    c->contents = b->contents;
    c->line = b->line;
    memcpy(c->mins, b->mins, sizeof c->mins);
    memcpy(c->maxs, b->maxs, sizeof c->maxs);
    for (int i = 0; i < b->num_sides; i++) {
        const bsp_side *from = &b->sides[i];
        bsp_side *to = &c->sides[i];
        *to = *from;
        to->winding = NULL;
        to->visible = NULL;
        to->num_visible = 0;
        c->num_sides = i + 1;
        if (from->winding && !(to->winding = bsp_winding_copy(from->winding)))
            goto fail;
        if (from->visible) {
            if (!(to->visible = bsp_mem_calloc((size_t)from->num_visible, sizeof *to->visible)))
                goto fail;
            to->num_visible = from->num_visible;
            for (int j = 0; j < from->num_visible; j++)
                if (!(to->visible[j] = bsp_winding_copy(from->visible[j])))
                    goto fail;
        }
    }
    c->num_sides = b->num_sides;
    return c;
fail:
    bsp_brush_free(c);
    return NULL;
}

/* Makes *w (a scratch winding, NULL at first) hold at least `points`
 * points; its contents are not kept. */
static int bsp_winding_room(bsp_winding **w, int points)
{
    if (*w && (*w)->max_points >= points)
        return BSP_OK;
    bsp_winding_free(*w);
    *w = bsp_winding_alloc(points < 16 ? 16 : 2 * points);
    return *w ? BSP_OK : BSP_ERR_NOMEM;
}

static void bsp_brush_bounds(bsp_brush *b)
{
    for (int k = 0; k < 3; k++) {
        b->mins[k] = HUGE_VAL;
        b->maxs[k] = -HUGE_VAL;
    }
    for (int i = 0; i < b->num_sides; i++) {
        const bsp_winding *w = b->sides[i].winding;
        for (int j = 0; w && j < w->num_points; j++)
            for (int k = 0; k < 3; k++) {
                if (w->points[j][k] < b->mins[k])
                    b->mins[k] = w->points[j][k];
                if (w->points[j][k] > b->maxs[k])
                    b->maxs[k] = w->points[j][k];
            }
    }
}

static void bsp_brush_clear_faces(bsp_brush *b)
{
    for (int i = 0; i < b->num_sides; i++) {
        bsp_winding_free(b->sides[i].winding);
        b->sides[i].winding = NULL;
        bsp_side_free_visible(&b->sides[i]);
    }
}

int bsp_brush_clip_faces(bsp_brush *b, const bsp_plane_pool *pool)
{
    bsp_brush_clear_faces(b);
    /* Each face is its base winding chopped by every other side (as
     * bsp_winding_chop, the same arithmetic), in two scratch windings that
     * grow as needed: one allocation per face instead of one per cut. */
    bsp_winding *scratch[2] = {NULL, NULL};
    int status = BSP_OK;
    for (int i = 0; i < b->num_sides && status == BSP_OK; i++) {
        bsp_winding *base = bsp_winding_base(&pool->planes[b->sides[i].plane], BSP_BASE_WINDING_SIZE);
        if (!base || bsp_winding_room(&scratch[0], base->num_points) != BSP_OK) {
            bsp_winding_free(base);
            status = BSP_ERR_NOMEM;
            break;
        }
        scratch[0]->num_points = base->num_points;
        memcpy(scratch[0]->points, base->points, (size_t)base->num_points * sizeof(double[3]));
        bsp_winding_free(base);
        int cur = 0, alive = 1;
        for (int j = 0; j < b->num_sides && alive; j++) {
            const bsp_dplane *p = &pool->planes[b->sides[j].plane];
            int where = j == i ? BSP_WINDING_BACK : bsp_winding_classify(scratch[cur], p, BSP_FACE_EPSILON);
            if (where == BSP_WINDING_FRONT)
                alive = 0;
            if (where != BSP_WINDING_CUT)
                continue;
            if (bsp_winding_room(&scratch[cur ^ 1], scratch[cur]->num_points + 4) != BSP_OK) {
                status = BSP_ERR_NOMEM;
                break;
            }
            scratch[cur ^ 1]->num_points = 0;
            bsp_winding_fill(scratch[cur], p, BSP_FACE_EPSILON, NULL, scratch[cur ^ 1]);
            cur ^= 1;
        }
        if (status == BSP_OK && alive && !(b->sides[i].winding = bsp_winding_copy(scratch[cur])))
            status = BSP_ERR_NOMEM;
    }
    bsp_winding_free(scratch[0]);
    bsp_winding_free(scratch[1]);
    if (status != BSP_OK)
        for (int i = 0; i < b->num_sides; i++) {
            bsp_winding_free(b->sides[i].winding);
            b->sides[i].winding = NULL;
        }
    return status;
}

/* The faces from the polytope of the planes (polytope.c, near-linear in
 * the sides); where it finds the planes degenerate, by clipping each face
 * by every other side. *width gets the polytope's least depth behind a
 * side, or NAN when the faces were clipped (the caller measures then). */
static int bsp_brush_faces(bsp_brush *b, const bsp_plane_pool *pool, double *width)
{
    *width = NAN;
    bsp_brush_clear_faces(b);
    size_t n = (size_t)b->num_sides;
    bsp_dplane *planes = bsp_mem_array(n, sizeof *planes);
    bsp_winding **faces = bsp_mem_array(n, sizeof *faces);
    int status = planes && faces ? BSP_OK : BSP_ERR_NOMEM;
    for (size_t i = 0; i < n && status == BSP_OK; i++)
        planes[i] = pool->planes[b->sides[i].plane];
    if (status == BSP_OK)
        status = bsp_polytope_faces(planes, b->num_sides, BSP_FACE_EPSILON, faces, width);
    if (status == BSP_OK)
        for (size_t i = 0; i < n; i++)
            b->sides[i].winding = faces[i];
    bsp_mem_free(planes);
    bsp_mem_free(faces);
    if (status == BSP_POLYTOPE_DEGENERATE) {
        *width = NAN;
        status = bsp_brush_clip_faces(b, pool);
    }
    return status;
}

int bsp_brush_make_faces(bsp_brush *b, const bsp_plane_pool *pool, int *defect)
{
    *defect = BSP_BRUSH_OK;
    double width;
    int status = bsp_brush_faces(b, pool, &width);
    if (status != BSP_OK)
        return status;
    /* Sides without a face do not touch the brush: drop them. */
    int n = 0;
    for (int i = 0; i < b->num_sides; i++)
        if (b->sides[i].winding)
            b->sides[n++] = b->sides[i];
    b->num_sides = n;
    bsp_brush_bounds(b);
    if (n == 0) {
        *defect = BSP_BRUSH_NO_VOLUME;
        return BSP_OK;
    }
    for (int k = 0; k < 3; k++)
        if (b->mins[k] < -BSP_WORLD_LIMIT || b->maxs[k] > BSP_WORLD_LIMIT) {
            *defect = BSP_BRUSH_UNBOUNDED;
            return BSP_OK;
        }
    if (n < 4) {
        *defect = BSP_BRUSH_TOO_FEW_FACES;
        return BSP_OK;
    }
    /* Width: the least depth of the brush behind any of its sides. */
    for (int i = 0; i < n && isnan(width); i++) {
        double dmin, dmax;
        bsp_brush_plane_range(b, &pool->planes[b->sides[i].plane], &dmin, &dmax);
        if (-dmin < BSP_MIN_BRUSH_WIDTH)
            width = -dmin;
    }
    if (width < BSP_MIN_BRUSH_WIDTH)
        *defect = BSP_BRUSH_NO_VOLUME;
    return BSP_OK;
}

/* Builds from pooled plane indices; takes care of duplicates. */
static int bsp_brush_from_indices(const int32_t *planes, int n, int contents, int line,
                                  const bsp_plane_pool *pool, bsp_brush **out, int *defect)
{
    *out = NULL;
    *defect = BSP_BRUSH_OK;
    bsp_brush *b = bsp_brush_alloc(n);
    if (!b)
        return BSP_ERR_NOMEM;
    b->contents = contents;
    b->line = line;
    /* A side on the plane of an earlier side is dropped, the brush kept
     * (ericw-tools qbsp map.cc, ParseBrush: "Brush with duplicate plane"). */
    for (int i = 0; i < n; i++) {
        int dup = 0;
        for (int j = 0; j < i && !dup; j++)
            dup = planes[i] == planes[j];
        if (!dup)
            b->sides[b->num_sides++].plane = planes[i];
    }
    if (bsp_brush_make_faces(b, pool, defect) != BSP_OK) {
        bsp_brush_free(b);
        return BSP_ERR_NOMEM;
    }
    /* A face within the thick plane of an earlier plane takes it
     * (BSP_POOL_FACE_NORMAL_EPS); a side that then repeats another's
     * plane is dropped, and the faces are made again. */
    int moved = 0;
    for (int i = 0; *defect == BSP_BRUSH_OK && i < b->num_sides; i++) {
        int32_t earlier = bsp_plane_pool_find_face(pool, b->sides[i].plane, b->sides[i].winding);
        if (earlier >= 0) {
            b->sides[i].plane = earlier;
            moved = 1;
        }
    }
    if (moved) {
        int k = 0;
        for (int i = 0; i < b->num_sides; i++) {
            int dup = 0;
            for (int j = 0; j < k && !dup; j++)
                dup = b->sides[j].plane == b->sides[i].plane;
            if (dup) {
                bsp_side_free_visible(&b->sides[i]);
                bsp_winding_free(b->sides[i].winding);
            } else {
                b->sides[k++] = b->sides[i];
            }
        }
        b->num_sides = k;
        if (bsp_brush_make_faces(b, pool, defect) != BSP_OK) {
            bsp_brush_free(b);
            return BSP_ERR_NOMEM;
        }
    }
    if (*defect != BSP_BRUSH_OK)
        bsp_brush_free(b);
    else
        *out = b;
    return BSP_OK;
}

int bsp_brush_from_map(const bsp_map_side *sides, int num_sides, int line,
                       bsp_plane_pool *pool, bsp_brush **out, int *defect)
{
    *out = NULL;
    *defect = BSP_BRUSH_OK;
    int32_t *idx = bsp_mem_array((size_t)(num_sides > 0 ? num_sides : 1), sizeof *idx);
    if (!idx)
        return BSP_ERR_NOMEM;
    for (int i = 0; i < num_sides; i++) {
        bsp_dplane p;
        if (bsp_plane_from_points(sides[i].points[0], sides[i].points[1], sides[i].points[2], &p) != 0) {
            *defect = BSP_BRUSH_NO_PLANE;
            bsp_mem_free(idx);
            return BSP_OK;
        }
        idx[i] = bsp_plane_pool_find(pool, p.normal, p.dist);
        if (idx[i] < 0) {
            bsp_mem_free(idx);
            return BSP_ERR_NOMEM;
        }
    }
    int status = bsp_brush_from_indices(idx, num_sides, bsp_sides_contents(sides, num_sides, BSP_CONTENTS_RULE_ERICW, NULL), line,
                                        pool, out, defect);
    bsp_mem_free(idx);
    return status;
}

int bsp_brush_from_planes(const bsp_dplane *planes, int num_planes, int contents,
                          bsp_plane_pool *pool, bsp_brush **out, int *defect)
{
    *out = NULL;
    *defect = BSP_BRUSH_OK;
    int32_t *idx = bsp_mem_array((size_t)(num_planes > 0 ? num_planes : 1), sizeof *idx);
    if (!idx)
        return BSP_ERR_NOMEM;
    for (int i = 0; i < num_planes; i++) {
        bsp_dplane p = planes[i];
        if (!(bsp_normalize3(p.normal) > 0) || !isfinite(p.dist)) {
            *defect = BSP_BRUSH_NO_PLANE;
            bsp_mem_free(idx);
            return BSP_OK;
        }
        if ((idx[i] = bsp_plane_pool_find(pool, p.normal, p.dist)) < 0) {
            bsp_mem_free(idx);
            return BSP_ERR_NOMEM;
        }
    }
    int status = bsp_brush_from_indices(idx, num_planes, contents, 0, pool, out, defect);
    bsp_mem_free(idx);
    return status;
}

void bsp_brush_plane_range(const bsp_brush *b, const bsp_dplane *p, double *dmin, double *dmax)
{
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (int i = 0; i < b->num_sides; i++) {
        const bsp_winding *w = b->sides[i].winding;
        for (int j = 0; w && j < w->num_points; j++) {
            double d = bsp_dot3(w->points[j], p->normal) - p->dist;
            if (d < lo)
                lo = d;
            if (d > hi)
                hi = d;
        }
    }
    *dmin = lo;
    *dmax = hi;
}

double bsp_brush_volume(const bsp_brush *b)
{
    double c[3] = {0, 0, 0};
    int count = 0;
    for (int i = 0; i < b->num_sides; i++) {
        const bsp_winding *w = b->sides[i].winding;
        for (int j = 0; w && j < w->num_points; j++, count++)
            for (int k = 0; k < 3; k++)
                c[k] += w->points[j][k];
    }
    if (!count)
        return 0;
    for (int k = 0; k < 3; k++)
        c[k] /= count;
    /* Sum of the pyramids from an interior point over every face. */
    double v = 0;
    for (int i = 0; i < b->num_sides; i++) {
        const bsp_winding *w = b->sides[i].winding;
        if (!w || w->num_points < 3)
            continue;
        double a[3], rel[3];
        bsp_winding_area_vector(w, a);
        bsp_sub3(w->points[0], c, rel);
        v += bsp_dot3(a, rel) / 6.0;
    }
    return fabs(v);
}

int bsp_brush_vertices(const bsp_brush *b, double (*out)[3], int max)
{
    int n = 0;
    for (int i = 0; i < b->num_sides; i++) {
        const bsp_winding *w = b->sides[i].winding;
        for (int j = 0; w && j < w->num_points; j++) {
            const double *p = w->points[j];
            int dup = 0;
            for (int k = 0; k < n && k < max && !dup; k++)
                dup = fabs(out[k][0] - p[0]) <= 1e-9 && fabs(out[k][1] - p[1]) <= 1e-9 &&
                      fabs(out[k][2] - p[2]) <= 1e-9;
            if (dup)
                continue;
            if (n < max)
                memcpy(out[n], p, sizeof(double[3]));
            n++;
        }
    }
    return n;
}

int bsp_brush_contains(const bsp_brush *b, const bsp_plane_pool *pool, const double p[3], double eps)
{
    for (int i = 0; i < b->num_sides; i++) {
        const bsp_dplane *pl = &pool->planes[b->sides[i].plane];
        if (!(bsp_dot3(p, pl->normal) - pl->dist < -eps))
            return 0;
    }
    return 1;
}

/* ---- exact box expansion ---------------------------------------------------------------- */

typedef struct bsp_vec_list {
    double (*v)[3];
    size_t num, cap;
} bsp_vec_list;

static int bsp_vec_push(bsp_vec_list *l, const double v[3])
{
    if (bsp_mem_reserve((void **)&l->v, &l->cap, l->num + 1, sizeof *l->v) != 0)
        return -1;
    memcpy(l->v[l->num++], v, sizeof(double[3]));
    return 0;
}

/* Adds a unit normal unless one within 1e-9 is already there. */
static int bsp_vec_push_unique(bsp_vec_list *l, const double v[3])
{
    for (size_t i = 0; i < l->num; i++)
        if (fabs(l->v[i][0] - v[0]) <= 1e-9 && fabs(l->v[i][1] - v[1]) <= 1e-9 &&
            fabs(l->v[i][2] - v[2]) <= 1e-9)
            return 0;
    return bsp_vec_push(l, v);
}

/* True when the support sets of the brush vertices and of the box corners
 * along n add up to a two-dimensional face (a facet of the sum). */
static int bsp_is_facet(const double (*verts)[3], int nv, const double (*corners)[3], const double n[3])
{
    /* Face construction leaves a vertex up to BSP_FACE_EPSILON off a side's
     * plane (a corner within it is kept, not clipped), so the vertices of
     * one face may spread by twice that along its normal. A tighter
     * tolerance loses the facet and over-expands the brush there (measured:
     * a Quake 3 brush whose float diagonal plane passes 1e-5 from its box
     * corner). Taking a non-facet is harmless: its half-space still holds
     * the sum and face clipping drops it. */
    const double tol = 10 * BSP_FACE_EPSILON;
    double vmax = -HUGE_VAL, cmax = -HUGE_VAL;
    for (int i = 0; i < nv; i++)
        if (bsp_dot3(verts[i], n) > vmax)
            vmax = bsp_dot3(verts[i], n);
    for (int i = 0; i < 8; i++)
        if (bsp_dot3(corners[i], n) > cmax)
            cmax = bsp_dot3(corners[i], n);
    /* Collect the face's points (at most nv * 8, usually a handful). */
    double pts[64][3];
    int np = 0, overflow = 0;
    for (int i = 0; i < nv; i++) {
        if (bsp_dot3(verts[i], n) < vmax - tol)
            continue;
        for (int j = 0; j < 8; j++) {
            if (bsp_dot3(corners[j], n) < cmax - tol)
                continue;
            if (np == 64) {
                overflow = 1;
                continue;
            }
            for (int k = 0; k < 3; k++)
                pts[np][k] = verts[i][k] + corners[j][k];
            np++;
        }
    }
    if (overflow)
        return 1; /* many points on the plane: let face clipping decide */
    if (np < 3)
        return 0;
    int far = 0;
    double best = 0;
    for (int i = 1; i < np; i++) {
        double d[3];
        bsp_sub3(pts[i], pts[0], d);
        if (bsp_dot3(d, d) > best) {
            best = bsp_dot3(d, d);
            far = i;
        }
    }
    if (best <= tol * tol)
        return 0;
    double e[3];
    bsp_sub3(pts[far], pts[0], e);
    double elen = sqrt(best);
    for (int i = 1; i < np; i++) {
        double d[3], c[3];
        bsp_sub3(pts[i], pts[0], d);
        bsp_cross3(e, d, c);
        if (sqrt(bsp_dot3(c, c)) > tol * elen)
            return 1;
    }
    return 0;
}

int bsp_brush_expand(const bsp_brush *b, const double mins[3], const double maxs[3],
                     bsp_plane_pool *pool, bsp_brush **out)
{
    return bsp_brush_expand_ex(b, mins, maxs, 1, pool, out);
}

/* The brush's distinct vertices into verts and the candidate normals of
 * its exact sum with a box into normals: sides, axes, edge x axis (both
 * signs; DESIGN.md). 0, or -1 when out of memory. */
static int bsp_brush_candidates(const bsp_brush *b, int edge_bevels, const bsp_plane_pool *pool,
                                bsp_vec_list *verts, bsp_vec_list *normals)
{
    bsp_vec_list edges = {0};
    int status = -1;
    /* Vertices of the brush and its edge directions, deduplicated. */
    for (int i = 0; i < b->num_sides; i++) {
        const bsp_winding *w = b->sides[i].winding;
        for (int j = 0; j < w->num_points; j++) {
            const double *p = w->points[j], *q = w->points[(j + 1) % w->num_points];
            int dup = 0;
            for (size_t k = 0; k < verts->num && !dup; k++)
                dup = fabs(verts->v[k][0] - p[0]) <= 1e-9 && fabs(verts->v[k][1] - p[1]) <= 1e-9 &&
                      fabs(verts->v[k][2] - p[2]) <= 1e-9;
            if (!dup && bsp_vec_push(verts, p) != 0)
                goto done;
            double e[3];
            bsp_sub3(q, p, e);
            if (!(bsp_normalize3(e) > 1e-9))
                continue;
            dup = 0;
            for (size_t k = 0; k < edges.num && !dup; k++) {
                double c[3];
                bsp_cross3(edges.v[k], e, c);
                dup = bsp_dot3(c, c) <= 1e-18;
            }
            if (!dup && bsp_vec_push(&edges, e) != 0)
                goto done;
        }
    }

    for (int i = 0; i < b->num_sides; i++)
        if (bsp_vec_push_unique(normals, pool->planes[b->sides[i].plane].normal) != 0)
            goto done;
    for (int a = 0; a < 3; a++)
        for (int s = 0; s < 2; s++) {
            double n[3] = {0, 0, 0};
            n[a] = s ? -1.0 : 1.0;
            if (bsp_vec_push_unique(normals, n) != 0)
                goto done;
        }
    for (size_t e = 0; e < (edge_bevels ? edges.num : 0); e++)
        for (int a = 0; a < 3; a++) {
            double axis[3] = {0, 0, 0}, n[3];
            axis[a] = 1;
            bsp_cross3(edges.v[e], axis, n);
            if (!(bsp_normalize3(n) > 1e-6))
                continue; /* edge along the axis */
            for (int s = 0; s < 2; s++) {
                bsp_dplane p = {{n[0], n[1], n[2]}, 0};
                if (s)
                    for (int k = 0; k < 3; k++)
                        p.normal[k] = -n[k];
                bsp_plane_snap(&p);
                if (bsp_vec_push_unique(normals, p.normal) != 0)
                    goto done;
            }
        }
    status = 0;
done:
    bsp_mem_free(edges.v);
    return status;
}

int bsp_brush_collision_planes(const bsp_brush *b, const bsp_plane_pool *pool, bsp_dplane **out, int *num)
{
    *out = NULL;
    *num = 0;
    bsp_vec_list verts = {0}, normals = {0};
    int status = BSP_ERR_NOMEM;
    if (bsp_brush_candidates(b, 1, pool, &verts, &normals) != 0)
        goto done;
    /* A facet of the sum with a unit cube is one with any box of positive
     * size: an edge x axis normal lies in the normal cone of one of the
     * box's edges along that axis whatever the box's extents, so only the
     * brush's side decides (DESIGN.md). For a box flat along some axis the
     * extra planes are still supporting planes of the sum: harmless. */
    double corners[8][3];
    for (int c = 0; c < 8; c++)
        for (int k = 0; k < 3; k++)
            corners[c][k] = (c >> k) & 1 ? 1.0 : -1.0;
    *out = bsp_mem_array(normals.num + 6, sizeof **out);
    if (!*out)
        goto done;
    /* the six axial planes first, +x -x +y -y +z -z (the run time tests
     * them as the brush's bounds), then the others in candidate order */
    *num = 6;
    for (size_t i = 0; i < normals.num; i++) {
        const double *nv = normals.v[i];
        int axis = bsp_plane_type(&(bsp_dplane){{nv[0], nv[1], nv[2]}, 0});
        if (axis >= 3 && !bsp_is_facet((const double(*)[3])verts.v, (int)verts.num, (const double(*)[3])corners, nv))
            continue;
        double h = -HUGE_VAL;
        for (size_t k = 0; k < verts.num; k++)
            h = fmax(h, bsp_dot3(verts.v[k], nv));
        bsp_dplane *p = &(*out)[axis < 3 ? 2 * axis + (nv[axis] < 0) : (*num)++];
        memcpy(p->normal, nv, sizeof p->normal);
        p->dist = h;
    }
    status = BSP_OK;
done:
    if (status != BSP_OK) {
        bsp_mem_free(*out);
        *out = NULL;
        *num = 0;
    }
    bsp_mem_free(verts.v);
    bsp_mem_free(normals.v);
    return status;
}

int bsp_brush_expand_ex(const bsp_brush *b, const double mins[3], const double maxs[3], int edge_bevels,
                        bsp_plane_pool *pool, bsp_brush **out)
{
    *out = NULL;
    int status = BSP_ERR_NOMEM;
    bsp_vec_list verts = {0}, normals = {0};
    int32_t *idx = NULL;
    if (bsp_brush_candidates(b, edge_bevels, pool, &verts, &normals) != 0)
        goto done;

    /* The box summed in is [-maxs, -mins]. */
    double corners[8][3];
    for (int c = 0; c < 8; c++)
        for (int k = 0; k < 3; k++)
            corners[c][k] = (c >> k) & 1 ? -mins[k] : -maxs[k];

    idx = bsp_mem_array(normals.num + 6, sizeof *idx);
    if (!idx)
        goto done;
    int n = 0;
    for (size_t i = 0; i < normals.num + 6; i++) {
        double h = -HUGE_VAL, nv[3] = {0, 0, 0};
        if (i < normals.num) {
            memcpy(nv, normals.v[i], sizeof nv);
            if (!bsp_is_facet((const double(*)[3])verts.v, (int)verts.num, (const double(*)[3])corners, nv))
                continue;
            for (size_t k = 0; k < verts.num; k++)
                if (bsp_dot3(verts.v[k], nv) > h)
                    h = bsp_dot3(verts.v[k], nv);
            for (int k = 0; k < 3; k++)
                h += nv[k] * (nv[k] > 0 ? -mins[k] : -maxs[k]);
        } else {
            /* The clip at the coordinate limit (below), also where the
             * sum has no axial facet of its own. */
            int a = (int)(i - normals.num) / 2;
            nv[a] = (i - normals.num) % 2 ? -1.0 : 1.0;
            h = nv[a] > 0 ? b->maxs[a] - mins[a] : maxs[a] - b->mins[a];
        }
        /* A sum reaching past the coordinate limit is clipped there: every
         * origin within the limit keeps its contents, and the brush stays
         * bounded (bsp_brush_make_faces would call it unbounded). */
        int axis = bsp_plane_type(&(bsp_dplane){{nv[0], nv[1], nv[2]}, 0});
        if (axis < 3 && h > BSP_WORLD_LIMIT)
            h = BSP_WORLD_LIMIT;
        else if (i >= normals.num)
            continue;
        int32_t pi = bsp_plane_pool_find(pool, nv, h);
        if (pi < 0)
            goto done;
        int dup = 0;
        for (int k = 0; k < n && !dup; k++)
            dup = idx[k] == pi;
        if (!dup)
            idx[n++] = pi;
    }
    int defect;
    status = bsp_brush_from_indices(idx, n, b->contents, b->line, pool, out, &defect);

done:
    bsp_mem_free(verts.v);
    bsp_mem_free(normals.v);
    bsp_mem_free(idx);
    return status;
}

/* ---- splitting ---------------------------------------------------------------------------- */

int bsp_winding_classify(const bsp_winding *w, const bsp_dplane *p, double eps)
{
    int front = 0, back = 0;
    for (int i = 0; i < w->num_points; i++) {
        double d = bsp_dot3(w->points[i], p->normal) - p->dist;
        front |= d > eps;
        back |= d < -eps;
        if (front && back)
            return BSP_WINDING_CUT;
    }
    return front ? BSP_WINDING_FRONT : BSP_WINDING_BACK;
}

/* Smallest and largest signed distance of w's points to p. */
static void bsp_winding_range(const bsp_winding *w, const bsp_dplane *p, double *dmin, double *dmax)
{
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (int j = 0; j < w->num_points; j++) {
        double d = bsp_dot3(w->points[j], p->normal) - p->dist;
        lo = fmin(lo, d);
        hi = fmax(hi, d);
    }
    *dmin = lo;
    *dmax = hi;
}

/* The build trusts a piece's planes: one whose every plane is a splitter
 * fills its region. A piece thinner than the thick plane can lose sides
 * whose faces on it have no area although their planes still close it,
 * and then its planes enclose far more than it: on OpenArena's
 * oa_rpg3dm2, with its patches, a sliver of a brush 1.2e-5 thick kept 4
 * sides, planes of an unbounded wedge, and filled a leaf 87 units from
 * any brush. So a thin piece's faces are made again from its planes alone;
 * when they reach more than BSP_ON_EPSILON past its windings, *open is 1
 * (and the split is refused: the fragment stays whole on one side, the
 * part across going over as bsp_split_work says). Returns BSP_OK or
 * BSP_ERR_NOMEM. */
static int bsp_brush_open(const bsp_brush *b, const bsp_plane_pool *pool, int *open)
{
    *open = 0;
    double width = HUGE_VAL;
    for (int i = 0; i < b->num_sides; i++) {
        double dmin, dmax;
        bsp_brush_plane_range(b, &pool->planes[b->sides[i].plane], &dmin, &dmax);
        width = fmin(width, -dmin);
    }
    if (width >= BSP_ON_EPSILON)
        return BSP_OK;
    bsp_brush *c = bsp_brush_copy(b);
    int defect;
    if (!c || bsp_brush_make_faces(c, pool, &defect) != BSP_OK) {
        bsp_brush_free(c);
        return BSP_ERR_NOMEM;
    }
    double mins[3], maxs[3];
    for (int k = 0; k < 3; k++) {
        mins[k] = HUGE_VAL;
        maxs[k] = -HUGE_VAL;
    }
    for (int i = 0; i < b->num_sides; i++)
        for (int j = 0; j < b->sides[i].winding->num_points; j++)
            for (int k = 0; k < 3; k++) {
                mins[k] = fmin(mins[k], b->sides[i].winding->points[j][k]);
                maxs[k] = fmax(maxs[k], b->sides[i].winding->points[j][k]);
            }
    *open = c->num_sides == 0 || defect == BSP_BRUSH_UNBOUNDED;
    for (int k = 0; k < 3 && !*open; k++)
        *open = c->mins[k] < mins[k] - BSP_ON_EPSILON || c->maxs[k] > maxs[k] + BSP_ON_EPSILON;
    bsp_brush_free(c);
    return BSP_OK;
}

/* Where a split puts a winding of b: the parts in front of and behind the
 * plane (thick by eps). A winding wholly on one side goes there as it is,
 * b's own with take, else a copy: both give the same windings. */
static int bsp_split_part(bsp_winding *w, const bsp_dplane *p, double eps, int take, bsp_winding *out[2])
{
    out[0] = out[1] = NULL;
    int where = bsp_winding_classify(w, p, eps);
    if (where == BSP_WINDING_CUT)
        return bsp_winding_split(w, p, eps, &out[0], &out[1]);
    if (!(out[where] = take ? w : bsp_winding_copy(w)))
        return BSP_ERR_NOMEM;
    return BSP_OK;
}

/* After a split with take: the windings the piece shares with b are handed
 * over (b's pointers cleared) when the split is kept, else cleared in the
 * piece before it is freed. src[k] is the side of b that side k of the
 * piece came from (-1: the cap). */
static void bsp_split_settle(bsp_brush *b, bsp_brush *part, const int32_t *src, int keep)
{
    for (int k = 0; k < part->num_sides; k++) {
        if (src[k] < 0)
            continue;
        bsp_side *from = &b->sides[src[k]], *to = &part->sides[k];
        if (to->winding == from->winding) {
            if (keep)
                from->winding = NULL;
            else
                to->winding = NULL;
        }
        for (int m = 0; m < to->num_visible; m++)
            for (int j = 0; j < from->num_visible; j++)
                if (to->visible[m] && to->visible[m] == from->visible[j]) {
                    if (keep)
                        from->visible[j] = NULL;
                    else
                        to->visible[m] = NULL;
                }
    }
}

/* The polygon of pool plane `on` inside the half-spaces of b's sides other
 * than `skip`, then of pool plane `extra` when it is >= 0, clipped in that
 * order with a thick plane of eps exactly as bsp_winding_chop clips, but
 * in the scratch windings s[2] (NULL at first, grown as needed): one
 * allocation for the result instead of one per clip. *out is NULL when
 * nothing is left. */
static int bsp_plane_polygon(const bsp_brush *b, int skip, int32_t on, int32_t extra, double eps,
                             const bsp_plane_pool *pool, bsp_winding *s[2], bsp_winding **out)
{
    *out = NULL;
    bsp_winding *base = bsp_winding_base(&pool->planes[on], BSP_BASE_WINDING_SIZE);
    if (!base || bsp_winding_room(&s[0], base->num_points) != BSP_OK) {
        bsp_winding_free(base);
        return BSP_ERR_NOMEM;
    }
    s[0]->num_points = base->num_points;
    memcpy(s[0]->points, base->points, (size_t)base->num_points * sizeof(double[3]));
    bsp_winding_free(base);
    int cur = 0;
    for (int j = 0; j <= b->num_sides; j++) {
        if (j == skip || (j == b->num_sides && extra < 0))
            continue;
        const bsp_dplane *cut = &pool->planes[j < b->num_sides ? b->sides[j].plane : extra];
        int where = bsp_winding_classify(s[cur], cut, eps);
        if (where == BSP_WINDING_FRONT)
            return BSP_OK;
        if (where == BSP_WINDING_BACK)
            continue;
        if (bsp_winding_room(&s[cur ^ 1], s[cur]->num_points + 4) != BSP_OK)
            return BSP_ERR_NOMEM;
        s[cur ^ 1]->num_points = 0;
        bsp_winding_fill(s[cur], cut, eps, NULL, s[cur ^ 1]);
        cur ^= 1;
    }
    return (*out = bsp_winding_copy(s[cur])) ? BSP_OK : BSP_ERR_NOMEM;
}

/* The face on side `i`'s plane of b cut by pool plane `keep` (the part
 * behind it): the plane's base winding inside every other side and `keep`.
 * *out NULL when no face with area is left. */
static int bsp_brush_part_face(const bsp_brush *b, int i, int32_t keep, const bsp_plane_pool *pool,
                               bsp_winding *scratch[2], bsp_winding **out)
{
    bsp_winding *w;
    if (bsp_plane_polygon(b, i, b->sides[i].plane, keep, BSP_FACE_EPSILON, pool, scratch, &w) != BSP_OK)
        return BSP_ERR_NOMEM;
    if (w && (w->num_points < 3 || bsp_winding_area(w) < 1e-9)) {
        bsp_winding_free(w);
        w = NULL;
    }
    *out = w;
    return BSP_OK;
}

/* bsp_brush_split, and with take bsp_brush_split_take: the windings of b
 * that lie wholly on one side go to that piece as they are. */
static int bsp_brush_split_with(bsp_brush *b, int take, int32_t plane, const bsp_plane_pool *pool, double eps,
                                bsp_brush **front, bsp_brush **back)
{
    *front = *back = NULL;
    const bsp_dplane *p = &pool->planes[plane];
    double dmin, dmax;
    bsp_brush_plane_range(b, p, &dmin, &dmax);
    if (dmax <= eps || dmin >= -eps)
        return BSP_OK;

    bsp_winding *scratch[2] = {NULL, NULL}, *cap = NULL;
    bsp_brush *part[2] = {NULL, NULL};
    int32_t src_stack[2][64], *src[2] = {src_stack[0], src_stack[1]};
    int status = BSP_ERR_NOMEM, keep = 0;
    /* The cap: the plane's base winding inside every side. */
    if (bsp_plane_polygon(b, -1, plane, -1, 0.0, pool, scratch, &cap) != BSP_OK)
        goto done;
    if (!cap || cap->num_points < 3 || bsp_winding_area(cap) < 1e-9) {
        status = BSP_OK;
        goto done;
    }
    if (take && b->num_sides + 1 > 64) {
        src[0] = bsp_mem_array(2 * ((size_t)b->num_sides + 1), sizeof *src[0]);
        if (!src[0])
            goto done;
        src[1] = src[0] + b->num_sides + 1;
    }
    part[0] = bsp_brush_alloc(b->num_sides + 1);
    part[1] = bsp_brush_alloc(b->num_sides + 1);
    if (!part[0] || !part[1])
        goto done;
    for (int s = 0; s < 2; s++) {
        part[s]->contents = b->contents;
        part[s]->line = b->line;
    }
    for (int i = 0; i < b->num_sides; i++) {
        const bsp_side *from = &b->sides[i];
        bsp_winding *w[2];
        if (bsp_split_part(from->winding, p, eps, take, w) != BSP_OK)
            goto done;
        bsp_side *to[2] = {NULL, NULL};
        /* A face within eps of the plane goes wholly to one side of the
         * thick split, or leaves a piece of fewer than 3 points; yet on a
         * piece thinner than eps its plane may still bound the piece.
         * Dropping it would leave planes that enclose far more than the
         * piece (the tree build trusts a piece's planes: one whose every
         * plane is a splitter fills its region). So a side whose face
         * comes within eps of the plane gets its face on the piece from
         * the planes themselves and stays when that face has area. */
        double fmin, fmax;
        bsp_winding_range(from->winding, p, &fmin, &fmax);
        for (int s = 0; s < 2; s++) {
            if (w[s] && w[s]->num_points < 3) {
                if (w[s] != from->winding)
                    bsp_winding_free(w[s]);
                w[s] = NULL;
            }
            /* On a piece thinner than the thick plane the windings are no
             * better than the piece is thick: every side is checked. */
            int thin = s == 0 ? dmax <= BSP_ON_EPSILON : -dmin <= BSP_ON_EPSILON;
            if (!w[s] && (thin || (s == 0 ? fmax > -eps : fmin < eps)) &&
                bsp_brush_part_face(b, i, s == 0 ? plane ^ 1 : plane, pool, scratch, &w[s]) != BSP_OK) {
                if (s == 0 && w[1] != from->winding)
                    bsp_winding_free(w[1]); /* w[0] is owned by part[0] once s is 1 */
                goto done;
            }
            if (!w[s])
                continue;
            src[s][part[s]->num_sides] = i;
            to[s] = &part[s]->sides[part[s]->num_sides++];
            *to[s] = *from;
            to[s]->winding = w[s];
            to[s]->visible = NULL;
            to[s]->num_visible = 0;
        }
        if (!from->visible)
            continue;
        for (int s = 0; s < 2; s++)
            if (to[s] && !(to[s]->visible = bsp_mem_array((size_t)from->num_visible, sizeof *to[s]->visible)))
                goto done;
        for (int j = 0; j < from->num_visible; j++) {
            bsp_winding *v[2];
            if (bsp_split_part(from->visible[j], p, eps, take, v) != BSP_OK)
                goto done;
            for (int s = 0; s < 2; s++) {
                if (v[s] && to[s])
                    to[s]->visible[to[s]->num_visible++] = v[s];
                else if (v[s] != from->visible[j])
                    bsp_winding_free(v[s]);
            }
        }
        for (int s = 0; s < 2; s++) {
            if (!to[s] || to[s]->num_visible)
                continue;
            /* Nothing of the face outside other brushes is on this side. */
            bsp_mem_free(to[s]->visible);
            to[s]->visible = NULL;
            if (to[s]->used == BSP_SIDE_OPEN)
                to[s]->used = BSP_SIDE_HIDDEN;
        }
    }
    /* The front piece is bounded by the plane's opposite, the back by it. */
    bsp_side *fs = &part[0]->sides[part[0]->num_sides];
    src[0][part[0]->num_sides] = -1;
    fs->plane = plane ^ 1;
    fs->used = BSP_SIDE_USED;
    if (!(fs->winding = bsp_winding_reverse(cap)))
        goto done;
    part[0]->num_sides++;
    bsp_side *bs = &part[1]->sides[part[1]->num_sides];
    src[1][part[1]->num_sides] = -1;
    bs->plane = plane;
    bs->used = BSP_SIDE_USED;
    bs->winding = cap;
    cap = NULL;
    part[1]->num_sides++;
    int open[2] = {0, 0};
    if (part[0]->num_sides >= 4 && part[1]->num_sides >= 4 &&
        (bsp_brush_open(part[0], pool, &open[0]) != BSP_OK || bsp_brush_open(part[1], pool, &open[1]) != BSP_OK))
        goto done;
    status = BSP_OK;
    if (part[0]->num_sides < 4 || part[1]->num_sides < 4 || open[0] || open[1])
        goto done;
    bsp_brush_bounds(part[0]);
    bsp_brush_bounds(part[1]);
    keep = 1;

done:
    for (int s = 0; s < 2; s++) {
        if (take && part[s])
            bsp_split_settle(b, part[s], src[s], keep);
        if (!keep)
            bsp_brush_free(part[s]);
    }
    if (keep) {
        *front = part[0];
        *back = part[1];
    }
    if (src[0] != src_stack[0])
        bsp_mem_free(src[0]);
    bsp_winding_free(cap);
    bsp_winding_free(scratch[0]);
    bsp_winding_free(scratch[1]);
    return status;
}

int bsp_brush_split(const bsp_brush *b, int32_t plane, const bsp_plane_pool *pool, double eps,
                    bsp_brush **front, bsp_brush **back)
{
    /* Without take b is only read. */
    return bsp_brush_split_with((bsp_brush *)b, 0, plane, pool, eps, front, back);
}

int bsp_brush_split_take(bsp_brush *b, int32_t plane, const bsp_plane_pool *pool, double eps,
                         bsp_brush **front, bsp_brush **back)
{
    return bsp_brush_split_with(b, 1, plane, pool, eps, front, back);
}
