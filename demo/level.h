/* The demo's level: a .bsph file, or by default demo/level.map compiled at
 * build time by the bsphull tool with the demo's hulls (the point and the
 * ball's box, radius DEMO_BALL_RADIUS) and embedded in the programs. */
#ifndef DEMO_LEVEL_H
#define DEMO_LEVEL_H

#include "bsphull.h"

#define DEMO_BALL_RADIUS 10.0f /* the box hull of the embedded level: +-10 */

/* Loads path, or the embedded level when path is NULL; NULL with err set
 * on failure. Free with bsp_model_free. */
bsp_model *demo_level_load(const char *path, bsp_error *err);

#endif
