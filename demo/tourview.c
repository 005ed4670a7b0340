/* Drawing the tour (tourview.h). */
#include "tourview.h"

#include "overlay.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

void tourview_hit_colour(int hit, float rgb[3])
{
    static const float colours[4][3] = {
        {0.55f, 0.90f, 1.00f}, /* nothing: pale cyan */
        {1.00f, 0.85f, 0.10f}, /* the level: yellow */
        {1.00f, 0.15f, 0.15f}, /* a door: red */
        {1.00f, 0.25f, 1.00f}, /* an object: magenta */
    };
    memcpy(rgb, colours[hit >= 0 && hit < 4 ? hit : 0], 3 * sizeof(float));
}

camera tourview_camera(const tour *t, const bsp_model *m, int width, int height)
{
    float fx = cosf(t->yaw), fy = sinf(t->yaw);
    float head[3] = {t->pos[0], t->pos[1], t->pos[2] + 22};
    float want[3] = {head[0] - 150 * fx, head[1] - 150 * fy, head[2] + 60};
    const float zero[3] = {0, 0, 0};
    const bsp_hull *point = bsp_model_hull_for_box(m, 0, zero, zero);
    camera cam = camera_orbit(head, 0, 0, 0, width, height);
    bsp_trace r = bsp_trace_line(m, point, head, want);
    /* a little short of the wall, so the near plane does not cut it */
    float f = r.fraction < 1 ? fmaxf(0, r.fraction - 0.08f) : 1;
    for (int q = 0; q < 3; q++)
        cam.eye[q] = head[q] + (want[q] - head[q]) * f;
    cam.target[0] = t->pos[0] + 80 * fx;
    cam.target[1] = t->pos[1] + 80 * fy;
    cam.target[2] = t->pos[2];
    cam.fov_y = 70;
    cam.znear = 2;
    cam.fog_start = 600;
    cam.fog_end = 3000;
    return cam;
}

void tourview_add(tourview *v, const tour *t)
{
    for (int i = 0; i < t->num_sweeps; i++) {
        v->trail[v->head] = t->sweeps[i];
        v->head = (v->head + 1) % TOURVIEW_TRAIL;
        if (v->count < TOURVIEW_TRAIL)
            v->count++;
    }
}

int tourview_draw(scene *sc, tourview *v, const tour *t, const camera *cam, int zbuffer, const char *text)
{
    int st = scene_draw(sc, cam, t->ball_hull ? &t->balls[0][0] : NULL, (uint32_t)t->num_balls, TOUR_BALL_RADIUS,
                        (const float *)t->mover_origin, zbuffer);
    if (st != BSP_OK)
        return st;
    int show_hull = t->frame >= TOURVIEW_HULL_FROM && t->frame < TOURVIEW_HULL_TO;
    if (show_hull) {
        /* what the box's origin cannot enter: the level grown by the box */
        float rmin[3], rmax[3];
        for (int q = 0; q < 3; q++) {
            float reach = q == 2 ? 0.5f * TOURVIEW_HULL_REACH : TOURVIEW_HULL_REACH;
            rmin[q] = t->pos[q] - reach;
            rmax[q] = t->pos[q] + reach;
        }
        st = hullfaces_build(t->model, t->hull, rmin, rmax, &v->hull);
        if (st != BSP_OK)
            return st;
        const float rgba[4] = {0.20f, 0.90f, 1.00f, 0.30f};
        hullfaces_draw(&v->hull, rgba);
    }
    /* the box first: the lines and markers show through it */
    float mins[3], maxs[3];
    for (int q = 0; q < 3; q++) {
        mins[q] = t->pos[q] + t->mins[q];
        maxs[q] = t->pos[q] + t->maxs[q];
    }
    const float box[4] = {0.30f, 0.85f, 0.45f, 0.35f};
    overlay_box(mins, maxs, box);
    /* the trail, oldest first; hits marked where the box touched */
    for (int k = 0; k < v->count; k++) {
        const tour_sweep *s = &v->trail[(v->head - v->count + k + TOURVIEW_TRAIL) % TOURVIEW_TRAIL];
        float rgb[3];
        tourview_hit_colour(s->hit, rgb);
        overlay_line(s->start, s->end, rgb, 2);
        if (s->hit != TOUR_HIT_NONE)
            overlay_marker(s->contact, rgb, 7);
    }
    const float white[3] = {1, 1, 1}, shadow[3] = {0, 0, 0};
    if (text) {
        overlay_text(cam, 18, 18, text, 3, shadow);
        overlay_text(cam, 16, 16, text, 3, white);
    }
    if (show_hull) {
        const char *caption = "PLAYER HULL: THE LEVEL GROWN BY THE BOX";
        overlay_text(cam, 18, cam->height - 40, caption, 3, shadow);
        overlay_text(cam, 16, cam->height - 42, caption, 3, white);
    }
    return BSP_OK;
}

/* Where the box gets on start..end in hull h of m, at most progress of the
 * way; *fraction the hull's own stop. */
static void compare_box(const bsp_model *m, const float start[3], const float end[3], float progress, float out[3],
                        float *fraction)
{
    const float mins[3] = {-16, -16, -24}, maxs[3] = {16, 16, 32};
    const bsp_hull *h = bsp_model_hull_for_box(m, 0, mins, maxs);
    bsp_trace r = bsp_trace_line(m, h, start, end);
    *fraction = r.fraction;
    float f = progress < r.fraction ? progress : r.fraction;
    for (int q = 0; q < 3; q++)
        out[q] = start[q] + (end[q] - start[q]) * f;
    if (progress >= r.fraction)
        memcpy(out, r.end, 3 * sizeof(float));
}

int tourview_compare_draw(scene *sc, const bsp_model *exact, const bsp_model *axial, const float start[3],
                          const float end[3], float progress, int zbuffer, int width, int height,
                          uint32_t frame)
{
    float pe[3], pa[3], fe, fa;
    compare_box(exact, start, end, progress, pe, &fe);
    compare_box(axial, start, end, progress, pa, &fa);
    /* from the side of the sweep, a little above, at the exact stop */
    float d[3] = {end[0] - start[0], end[1] - start[1], 0}, len = hypotf(d[0], d[1]);
    float stop[3];
    for (int q = 0; q < 3; q++)
        stop[q] = start[q] + (end[q] - start[q]) * fe;
    float side[3] = {-d[1] / len, d[0] / len, 0};
    const float zero[3] = {0, 0, 0};
    camera cam = camera_orbit(stop, 0, 0, 0, width, height);
    float want[3] = {stop[0] + 170 * side[0] - 60 * d[0] / len, stop[1] + 170 * side[1] - 60 * d[1] / len,
                     stop[2] + 70};
    bsp_trace r = bsp_trace_line(exact, bsp_model_hull_for_box(exact, 0, zero, zero), stop, want);
    if (r.fraction < 1) {
        /* the other side, if this one is walled in */
        for (int q = 0; q < 2; q++)
            want[q] = stop[q] - 170 * side[q] - 60 * d[q] / len;
        r = bsp_trace_line(exact, bsp_model_hull_for_box(exact, 0, zero, zero), stop, want);
    }
    float f = r.fraction < 1 ? fmaxf(0, r.fraction - 0.08f) : 1;
    for (int q = 0; q < 3; q++)
        cam.eye[q] = stop[q] + (want[q] - stop[q]) * f;
    cam.fov_y = 70;
    cam.znear = 2;
    cam.fog_start = 600;
    cam.fog_end = 3000;
    int st = scene_draw(sc, &cam, NULL, 0, 1, NULL, zbuffer);
    if (st != BSP_OK)
        return st;
    const float green[4] = {0.30f, 0.90f, 0.45f, 0.45f}, red[4] = {1.00f, 0.25f, 0.20f, 0.45f};
    float mins[3], maxs[3];
    const float bmin[3] = {-16, -16, -24}, bmax[3] = {16, 16, 32};
    for (int q = 0; q < 3; q++) {
        mins[q] = pa[q] + bmin[q];
        maxs[q] = pa[q] + bmax[q];
    }
    overlay_box(mins, maxs, red);
    for (int q = 0; q < 3; q++) {
        mins[q] = pe[q] + bmin[q];
        maxs[q] = pe[q] + bmax[q];
    }
    overlay_box(mins, maxs, green);
    const float yellow[3] = {1.00f, 0.85f, 0.10f};
    overlay_line(start, end, yellow, 2);
    const float white[3] = {1, 1, 1}, shadow[3] = {0, 0, 0}, rtext[3] = {1.0f, 0.45f, 0.40f},
                gtext[3] = {0.45f, 1.0f, 0.55f};
    char line[128];
    snprintf(line, sizeof line, "FRAME %u  A SLOPED EDGE OF E1M1", frame);
    overlay_text(&cam, 18, 18, line, 3, shadow);
    overlay_text(&cam, 16, 16, line, 3, white);
    float short_by = (fe - fa) * hypotf(hypotf(end[0] - start[0], end[1] - start[1]), end[2] - start[2]);
    snprintf(line, sizeof line, "EXACT HULL: THE BOX TOUCHES THE BRUSH");
    overlay_text(&cam, 18, height - 82, line, 3, shadow);
    overlay_text(&cam, 16, height - 84, line, 3, gtext);
    snprintf(line, sizeof line, "AXIAL BEVELS ONLY: STOPS %.1f UNITS SHORT", short_by);
    overlay_text(&cam, 18, height - 40, line, 3, shadow);
    overlay_text(&cam, 16, height - 42, line, 3, rtext);
    return BSP_OK;
}
