/* What the player and the viewer draw: the level, its visible faces in the point hull's leaves, and a world over
 * the point hull into which each frame's balls and movers are inserted as
 * points (FAQ 1.15) to get one back-to-front order (FAQ 1.10). */
#ifndef DEMO_SCENE_H
#define DEMO_SCENE_H

#include "bsphull.h"
#include "render.h"

#include <stddef.h>
#include <stdint.h>

typedef struct scene {
    const bsp_model *model;       /* the level, not owned */
    const bsp_face_set *faces;    /* the level's visible faces */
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
} scene;

/* A scene over level m (kept, not owned: m must outlive the scene), which
 * needs a point hull and its visible faces. */
int scene_init(scene *s, const bsp_model *m, bsp_error *err);
void scene_free(scene *s);

/* One frame into the current GL context: balls[n][6] (position, velocity),
 * movers[num_movers][3] origins (NULL: all at 0). zbuffer: draw the same
 * order with depth testing (for comparison); otherwise painter's order
 * alone hides what is behind. Returns BSP_OK or an error status. */
int scene_draw(scene *s, const camera *cam, const float *balls, uint32_t n, float radius,
                   const float *movers, int zbuffer);

/* The demo's orbiting camera at time t (seconds). */
camera scene_camera(const scene *s, float t, int width, int height);

#endif
