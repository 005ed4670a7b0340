/* Sorting and the grid over brush bounds (grid.h). */
#include "grid.h"

#include "mem.h"

#include <math.h>
#include <string.h>

/* A brush over more cells than this goes to the list every query reads. */
#define BSP_GRID_MAX_CELLS 64

/* Restores the max-heap a[0..end) below root. */
static void bsp_sift_down(double *a, size_t root, size_t end)
{
    for (;;) {
        size_t child = 2 * root + 1;
        if (child >= end)
            return;
        if (child + 1 < end && a[child + 1] > a[child])
            child++;
        if (!(a[child] > a[root]))
            return;
        double t = a[root];
        a[root] = a[child];
        a[child] = t;
        root = child;
    }
}

/* Ascending sort in place: insertion sort for short runs, heapsort
 * otherwise (no recursion, no callbacks). */
void bsp_sort_doubles(double *a, size_t n)
{
    if (n < 24) {
        for (size_t i = 1; i < n; i++) {
            double v = a[i];
            size_t j = i;
            for (; j > 0 && a[j - 1] > v; j--)
                a[j] = a[j - 1];
            a[j] = v;
        }
        return;
    }
    for (size_t start = n / 2; start-- > 0;)
        bsp_sift_down(a, start, n);
    for (size_t end = n; end-- > 1;) {
        double t = a[0];
        a[0] = a[end];
        a[end] = t;
        bsp_sift_down(a, 0, end);
    }
}

/* Ascending sort in place (Shell's method with Knuth's 3h+1 gaps: no
 * recursion, no callbacks). */
void bsp_sort_sizes(size_t *a, size_t n)
{
    size_t gap = 1;
    while (gap < n / 9)
        gap = 3 * gap + 1;
    for (; gap > 0; gap /= 3)
        for (size_t i = gap; i < n; i++) {
            size_t v = a[i], j = i;
            for (; j >= gap && a[j - gap] > v; j -= gap)
                a[j] = a[j - gap];
            a[j] = v;
        }
}

#define BSP_GRID_MAX_CELLS 64


void bsp_grid_free(bsp_brush_grid *g)
{
    bsp_mem_free(g->start);
    bsp_mem_free(g->items);
    bsp_mem_free(g->big);
    bsp_mem_free(g->same);
    bsp_mem_free(g->stamp);
    memset(g, 0, sizeof *g);
}

/* Cell index range [lo, hi] per axis that the box (grown by the margin)
 * covers; returns the number of cells. */
static size_t bsp_grid_range(const bsp_brush_grid *g, const double mins[3], const double maxs[3],
                             size_t lo[3], size_t hi[3])
{
    size_t count = 1;
    for (int k = 0; k < 3; k++) {
        double a = floor((mins[k] - g->margin - g->origin[k]) / g->cell);
        double b = floor((maxs[k] + g->margin - g->origin[k]) / g->cell);
        double top = (double)(g->dims[k] - 1);
        lo[k] = a < 0 ? 0 : a > top ? g->dims[k] - 1 : (size_t)a;
        hi[k] = b < 0 ? 0 : b > top ? g->dims[k] - 1 : (size_t)b;
        count *= hi[k] - lo[k] + 1;
    }
    return count;
}

static uint64_t bsp_mix64(uint64_t z)
{
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static int bsp_brush_has_plane(const bsp_brush *b, int32_t plane)
{
    for (int j = 0; j < b->num_sides; j++)
        if (b->sides[j].plane == plane)
            return 1;
    return 0;
}

/* same[]: brushes with one set of planes and one contents strength, found
 * through an open-addressing table on a hash of the plane set. */
static int bsp_grid_same(bsp_brush_grid *g, bsp_brush *const *b, size_t n)
{
    size_t size = 16;
    while (size < 2 * n)
        size *= 2;
    size_t *table = bsp_mem_array(size, sizeof *table);
    uint64_t *hash = bsp_mem_array(n ? n : 1, sizeof *hash);
    if (!table || !hash) {
        bsp_mem_free(table);
        bsp_mem_free(hash);
        return BSP_ERR_NOMEM;
    }
    for (size_t i = 0; i < size; i++)
        table[i] = SIZE_MAX;
    for (size_t i = 0; i < n; i++) {
        uint64_t h = bsp_mix64((uint64_t)b[i]->num_sides << 8 | (uint64_t)bsp_contents_strength(b[i]->contents));
        for (int j = 0; j < b[i]->num_sides; j++)
            h += bsp_mix64((uint64_t)(uint32_t)b[i]->sides[j].plane + 0x9E3779B97F4A7C15ull);
        hash[i] = h;
        for (size_t slot = (size_t)h & (size - 1);; slot = (slot + 1) & (size - 1)) {
            size_t o = table[slot];
            if (o == SIZE_MAX) {
                table[slot] = i;
                break;
            }
            if (hash[o] != h || b[o]->num_sides != b[i]->num_sides ||
                bsp_contents_strength(b[o]->contents) != bsp_contents_strength(b[i]->contents))
                continue;
            int all = 1;
            for (int j = 0; j < b[i]->num_sides && all; j++)
                all = bsp_brush_has_plane(b[o], b[i]->sides[j].plane);
            if (all) {
                g->same[i] = o;
                break;
            }
        }
    }
    bsp_mem_free(table);
    bsp_mem_free(hash);
    return BSP_OK;
}

int bsp_grid_build(bsp_brush_grid *g, bsp_brush *const *b, size_t n, double margin, int merge_equal)
{
    memset(g, 0, sizeof *g);
    g->margin = margin;
    g->same = bsp_mem_array(n ? n : 1, sizeof *g->same);
    g->stamp = bsp_mem_calloc(n ? n : 1, sizeof *g->stamp);
    double *sizes = bsp_mem_array(n ? n : 1, sizeof *sizes);
    int status = BSP_ERR_NOMEM;
    if (!g->same || !g->stamp || !sizes)
        goto done;
    for (size_t i = 0; i < n; i++)
        g->same[i] = i;
    g->merged = merge_equal;
    if (bsp_grid_same(g, b, n) != BSP_OK)
        goto done;
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    size_t m = 0;
    for (size_t i = 0; i < n; i++) {
        if (g->merged && g->same[i] != i)
            continue;
        double largest = 0;
        for (int k = 0; k < 3; k++) {
            lo[k] = fmin(lo[k], b[i]->mins[k]);
            hi[k] = fmax(hi[k], b[i]->maxs[k]);
            largest = fmax(largest, b[i]->maxs[k] - b[i]->mins[k]);
        }
        sizes[m++] = largest;
    }
    /* The cell: the median brush size, grown until the grid has at most
     * about four cells per brush. */
    bsp_sort_doubles(sizes, m);
    g->cell = m ? fmax(sizes[m / 2], 1.0) : 1.0;
    for (;;) {
        double cells = 1;
        for (int k = 0; k < 3; k++)
            cells *= m ? floor((hi[k] - lo[k] + 2 * margin) / g->cell) + 1 : 1;
        if (cells <= 4.0 * (double)m + 64)
            break;
        g->cell *= 1.25;
    }
    for (int k = 0; k < 3; k++) {
        g->origin[k] = m ? lo[k] - margin : 0;
        g->dims[k] = m ? (size_t)floor((hi[k] - lo[k] + 2 * margin) / g->cell) + 1 : 1;
    }
    size_t cells = g->dims[0] * g->dims[1] * g->dims[2];
    g->start = bsp_mem_calloc(cells + 1, sizeof *g->start);
    g->big = bsp_mem_array(m ? m : 1, sizeof *g->big);
    if (!g->start || !g->big)
        goto done;
    /* Two passes: count per cell, then fill (indices ascend in each). */
    size_t total = 0;
    for (int pass = 0; pass < 2; pass++) {
        g->num_big = 0;
        for (size_t i = 0; i < n; i++) {
            size_t l[3], h[3];
            if (g->merged && g->same[i] != i)
                continue;
            if (bsp_grid_range(g, b[i]->mins, b[i]->maxs, l, h) > BSP_GRID_MAX_CELLS) {
                g->big[g->num_big++] = i;
                continue;
            }
            for (size_t z = l[2]; z <= h[2]; z++)
                for (size_t y = l[1]; y <= h[1]; y++)
                    for (size_t x = l[0]; x <= h[0]; x++) {
                        size_t c = (z * g->dims[1] + y) * g->dims[0] + x;
                        if (pass == 0)
                            g->start[c + 1]++;
                        else
                            g->items[g->start[c]++] = i;
                    }
        }
        if (pass == 0) {
            for (size_t c = 0; c < cells; c++)
                g->start[c + 1] += g->start[c];
            total = g->start[cells];
            if (!(g->items = bsp_mem_array(total ? total : 1, sizeof *g->items)))
                goto done;
        } else {
            /* The fill advanced each start to the next cell's. */
            memmove(g->start + 1, g->start, cells * sizeof *g->start);
            g->start[0] = 0;
        }
    }
    status = BSP_OK;
done:
    bsp_mem_free(sizes);
    if (status != BSP_OK)
        bsp_grid_free(g);
    return status;
}

/* Whether the boxes overlap once grown by margin. */
static int bsp_grid_touch(const bsp_brush *a, const bsp_brush *b, double margin)
{
    for (int k = 0; k < 3; k++)
        if (a->mins[k] > b->maxs[k] + margin || b->mins[k] > a->maxs[k] + margin)
            return 0;
    return 1;
}

size_t bsp_grid_near(bsp_brush_grid *g, bsp_brush *const *b, size_t i, size_t *near, size_t *tests)
{
    size_t l[3], h[3], num = 0;
    uint32_t stamp = (uint32_t)i + 1;
    size_t self = g->merged ? g->same[i] : i;
    bsp_grid_range(g, b[i]->mins, b[i]->maxs, l, h);
    for (size_t z = l[2]; z <= h[2]; z++)
        for (size_t y = l[1]; y <= h[1]; y++)
            for (size_t x = l[0]; x <= h[0]; x++) {
                size_t c = (z * g->dims[1] + y) * g->dims[0] + x;
                for (size_t e = g->start[c]; e < g->start[c + 1]; e++) {
                    size_t o = g->items[e];
                    if (g->stamp[o] == stamp)
                        continue;
                    g->stamp[o] = stamp;
                    ++*tests;
                    if (o != self && o != i && bsp_grid_touch(b[i], b[o], g->margin))
                        near[num++] = o;
                }
            }
    *tests += g->num_big;
    for (size_t e = 0; e < g->num_big; e++) {
        size_t o = g->big[e];
        if (o != self && o != i && bsp_grid_touch(b[i], b[o], g->margin))
            near[num++] = o;
    }
    bsp_sort_sizes(near, num);
    return num;
}
