/* An OSMesa context drawing into memory (no display needed). */
#ifndef BSP_DEMO_OFFSCREEN_H
#define BSP_DEMO_OFFSCREEN_H

#include "bsphull.h"

typedef struct bsp_offscreen bsp_offscreen;

/* Creates a width x height RGBA context with a depth buffer and makes it
 * current; NULL with err filled when OSMesa cannot. */
bsp_offscreen *bsp_offscreen_create(int width, int height, bsp_error *err);
void bsp_offscreen_free(bsp_offscreen *o);

#endif
