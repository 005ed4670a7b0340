/* The faces of a box hull's solid leaves inside a region, to draw the
 * hull itself: what the box's origin cannot enter. Built from the public
 * tree (bsp_model_nodes, bsp_model_planes): each solid leaf is the
 * intersection of the half-spaces on its path from the root (FAQ 1.2),
 * here clipped to the region; of its sides only those with free space in
 * front are kept. */
#ifndef DEMO_HULLFACES_H
#define DEMO_HULLFACES_H

#include "bsphull.h"

#define HULLFACES_MAX 512        /* faces kept per build */
#define HULLFACES_MAX_VERTS 4096 /* vertices over all of them */

typedef struct hullfaces {
    int num_faces, num_verts;
    int first[HULLFACES_MAX], count[HULLFACES_MAX];
    float normal[HULLFACES_MAX][3]; /* out of the solid, into the free side */
    float verts[HULLFACES_MAX_VERTS][3];
    int truncated;                  /* 1 when more faces than fit were found */
} hullfaces;

/* Faces of hull h of submodel 0 in the box [rmin, rmax]. BSP_OK, or
 * BSP_ERR_ARGUMENT for NULL arguments. */
int hullfaces_build(const bsp_model *m, const bsp_hull *h, const float rmin[3], const float rmax[3],
                    hullfaces *out);
/* Draws them blended with rgba into the current GL context. */
void hullfaces_draw(const hullfaces *f, const float rgba[4]);

#endif
