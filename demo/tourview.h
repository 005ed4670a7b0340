/* Drawing the tour (tour.h) for the video: the level with its doors where
 * the tour has them, the player box, the sweeps of the last second as
 * lines in a colour per what they hit with a marker where they touched,
 * and a text line; the camera follows the player. */
#ifndef DEMO_TOURVIEW_H
#define DEMO_TOURVIEW_H

#include "hullfaces.h"
#include "scene.h"
#include "tour.h"

#define TOURVIEW_TRAIL 256     /* sweeps kept for drawing */
#define TOURVIEW_HULL_FROM 40 /* frames during which the player hull is shown */
#define TOURVIEW_HULL_TO 200
#define TOURVIEW_HULL_REACH 320 /* around the player, map units */

typedef struct tourview {
    tour_sweep trail[TOURVIEW_TRAIL];
    int head, count;
    hullfaces hull; /* the player hull's faces near the player, when shown */
} tourview;

/* Colour of a sweep by what it hit (TOUR_HIT_*). */
void tourview_hit_colour(int hit, float rgb[3]);
/* Behind and above the player, looking where it walks; pulled in where a
 * wall is between (a point sweep from the player's head, as Quake's
 * chase camera). */
camera tourview_camera(const tour *t, const bsp_model *m, int width, int height);
/* Adds the tour's sweeps of this frame to the trail. */
void tourview_add(tourview *v, const tour *t);
/* One frame: scene, the player hull's faces around the player while
 * t->frame is in [TOURVIEW_HULL_FROM, TOURVIEW_HULL_TO), box, trail,
 * markers, text (NULL: none). */
int tourview_draw(scene *sc, tourview *v, const tour *t, const camera *cam, int zbuffer, const char *text);

/* The comparison at a sloped edge: the player box swept from start to
 * end, progress 0..1 of the way, once through the exact hull (green) and
 * once through the hull of the level compiled with axial bevels only
 * (red), in the same view; each stops where its hull stops it. */
int tourview_compare_draw(scene *sc, const bsp_model *exact, const bsp_model *axial, const float start[3],
                          const float end[3], float progress, int zbuffer, int width, int height,
                          uint32_t frame);

#endif
