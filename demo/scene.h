/* What the player and the viewer draw: the level compiled with the demo's
 * hulls, its visible faces in the point hull's leaves, and a world over
 * the point hull into which each frame's balls and movers are inserted as
 * points (FAQ 1.15) to get one back-to-front order (FAQ 1.10). */
#ifndef BSP_DEMO_SCENE_H
#define BSP_DEMO_SCENE_H

#include "bsphull.h"
#include "bsphull_compile.h"
#include "render.h"

#include <stddef.h>
#include <stdint.h>

typedef struct bsp_scene {
    bsp_model *model;
    bsp_face_set *faces;
    bsp_world *world;             /* over the point hull of submodel 0 */
    const bsp_hull *point_hull;
    int num_movers;               /* submodels 1..num_movers */
    float (*mover_centre)[3];     /* centre of each mover's bounds, own frame */
    float *mover_radius;          /* radius of the sphere around those bounds */
    bsp_draw_item *order;         /* last frame's draw order */
    size_t num_order, cap_order;
    int reverse_order;            /* draw front to back instead (a wrong order, for tests) */
    /* counts of the last frame drawn */
    size_t faces_drawn;
    size_t balls_drawn;
} bsp_scene;

/* Compiles the level with the demo's hulls (bsp_sim_compile_options). */
int bsp_scene_init(bsp_scene *s, const char *map_text, size_t len, float ball_radius, bsp_error *err);
void bsp_scene_free(bsp_scene *s);

/* One frame into the current GL context: balls[n][6] (position, velocity),
 * movers[num_movers][3] origins (NULL: all at 0). zbuffer: draw the same
 * order with depth testing (for comparison); otherwise painter's order
 * alone hides what is behind. Returns BSP_OK or an error status. */
int bsp_scene_draw(bsp_scene *s, const bsp_camera *cam, const float *balls, uint32_t n, float radius,
                   const float *movers, int zbuffer);

/* The demo's orbiting camera at time t (seconds). */
bsp_camera bsp_scene_camera(const bsp_scene *s, float t, int width, int height);

#endif
