/* An OSMesa context drawing into memory (no display needed). */
#ifndef DEMO_OFFSCREEN_H
#define DEMO_OFFSCREEN_H

#include "bsphull.h"

typedef struct offscreen offscreen;

/* Creates a width x height RGBA context with a depth buffer and makes it
 * current; NULL with err filled when OSMesa cannot. */
offscreen *offscreen_create(int width, int height, bsp_error *err);
void offscreen_free(offscreen *o);

#endif
