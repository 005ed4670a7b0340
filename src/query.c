/* Point contents: a loop down one hull's tree (FAQ 1.23: the walk needs no
 * stack at all, since a point follows a single path). */
#include "model.h"

#include <assert.h>
#include <math.h>

int bsp_point_contents(const bsp_model *m, const bsp_hull *h, const float p[3])
{
    assert(m && h && p && bsp_model_owns_hull(m, h));
    if (!m || !h || !p || !bsp_model_owns_hull(m, h))
        return BSP_CONTENTS_SOLID;
    if (!(isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2])))
        return BSP_CONTENTS_SOLID;
    const bsp_node *nodes = m->nodes;
    const bsp_plane *planes = m->planes;
    const uint8_t *types = m->plane_types;
    int32_t n = h->root;
    while (n >= 0) {
        const bsp_node *node = &nodes[n];
        const bsp_plane *pl = &planes[node->plane];
        unsigned t = types[node->plane];
        float d = t < 3 ? p[t] - pl->dist
                        : pl->normal[0] * p[0] + pl->normal[1] * p[1] + pl->normal[2] * p[2] - pl->dist;
        n = node->child[d < 0.0f];
    }
    return n;
}

void bsp_point_contents_many(const bsp_model *m, const bsp_hull *h, const float *points, size_t n, int *out)
{
    assert(m && h && (points || !n) && (out || !n));
    if (!out)
        return;
    for (size_t i = 0; i < n; i++)
        out[i] = points ? bsp_point_contents(m, h, points + 3 * i) : BSP_CONTENTS_SOLID;
}
