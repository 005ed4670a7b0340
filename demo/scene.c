/* Drawing a frame in the BSP's own order: the world's draw order yields
 * every leaf of the point hull back to front from the eye, each followed
 * by the objects (balls, movers) inserted into it as points this frame,
 * farther first (FAQ 1.10, 1.15). A leaf's faces are the visible faces in
 * front of it; none of them can hide another from any eye, so drawing
 * them in any order within the leaf is right. */
#include "scene.h"

#include "sim.h"
#include "util.h"

#include <GL/gl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

int scene_init(scene *s, const bsp_model *m, bsp_error *err)
{
    memset(s, 0, sizeof *s);
    if (!m)
        return demo_fail(err, BSP_ERR_ARGUMENT, "scene: NULL level");
    s->model = m;
    const float zero[3] = {0, 0, 0};
    s->point_hull = bsp_model_hull_for_box(m, 0, zero, zero);
    s->faces = bsp_model_faces(m);
    if (!s->point_hull || s->faces->num_faces == 0) {
        demo_fail(err, BSP_ERR_NO_HULL, "scene: the level has no point hull or no faces (compiled with --no-faces?)");
        goto fail;
    }
    s->world = bsp_world_create(s->model, s->point_hull, err);
    if (!s->world)
        goto fail;
    bsp_model_info info = bsp_model_get_info(s->model);
    s->num_movers = info.num_submodels - 1;
    s->mover_centre = calloc((size_t)s->num_movers + 1, sizeof *s->mover_centre);
    s->mover_radius = calloc((size_t)s->num_movers + 1, sizeof *s->mover_radius);
    if (!s->mover_centre || !s->mover_radius) {
        demo_fail(err, BSP_ERR_NOMEM, "scene: out of memory");
        goto fail;
    }
    for (int k = 0; k < s->num_movers; k++) {
        float mins[3], maxs[3], r2 = 0;
        bsp_model_submodel_bounds(s->model, k + 1, mins, maxs);
        for (int q = 0; q < 3; q++) {
            float h = 0.5f * (maxs[q] - mins[q]);
            s->mover_centre[k][q] = 0.5f * (mins[q] + maxs[q]);
            r2 += h * h;
        }
        s->mover_radius[k] = sqrtf(r2);
    }
    return BSP_OK;
fail:;
    int st = err ? err->status : BSP_ERR_NOMEM;
    scene_free(s);
    return st ? st : BSP_ERR_NOMEM;
}

void scene_free(scene *s)
{
    if (!s)
        return;
    bsp_world_free(s->world);
    free(s->mover_centre);
    free(s->mover_radius);
    free(s->order);
    memset(s, 0, sizeof *s);
}

camera scene_camera(const scene *s, float t, int width, int height)
{
    float mins[3] = {-512, -512, 0}, maxs[3] = {512, 512, 256};
    if (s && s->model)
        bsp_model_submodel_bounds(s->model, 0, mins, maxs);
    float centre[3] = {0.5f * (mins[0] + maxs[0]), 0.5f * (mins[1] + maxs[1]),
                       mins[2] + 0.25f * (maxs[2] - mins[2])};
    float extent = fminf(maxs[0] - mins[0], maxs[1] - mins[1]);
    float angle = -2.2f + t * (6.2831853f / 24.0f);
    camera cam = camera_orbit(centre, 0.30f * extent, 0.38f * (maxs[2] - mins[2]), angle, width, height);
    cam.fov_y = 64;
    return cam;
}

/* The faces of one run, culled when the eye is behind them. */
static size_t scene_draw_faces(const scene *s, const bsp_face *f, size_t n, const float eye[3])
{
    size_t drawn = 0;
    for (size_t i = 0; i < n; i++) {
        const bsp_face *face = &f[i];
        float side = face->normal[0] * eye[0] + face->normal[1] * eye[1] + face->normal[2] * eye[2] - face->dist;
        if (side <= 0)
            continue;
        float rgba[4];
        render_face_colour(face->contents, face->submodel, face->normal, rgba);
        /* a small tint per plane tells neighbouring walls apart */
        uint32_t hash = (uint32_t)(int32_t)lroundf(face->dist * 7 + face->normal[0] * 131 + face->normal[1] * 71);
        hash *= 2654435761u;
        float tint = 0.92f + 0.08f * (float)(hash >> 24) / 255.0f;
        rgba[0] *= tint, rgba[1] *= tint, rgba[2] *= tint;
        render_polygon(s->faces->vertices + (size_t)face->first_vertex * 3, (int)face->num_vertices,
                           face->normal, rgba);
        drawn++;
    }
    return drawn;
}

/* All faces of submodel sub, which are contiguous in the sorted set. */
static const bsp_face *scene_submodel_faces(const scene *s, int sub, size_t *n)
{
    const bsp_face_set *fs = s->faces;
    size_t lo = 0;
    while (lo < fs->num_faces && fs->faces[lo].submodel < sub)
        lo++;
    size_t hi = lo;
    while (hi < fs->num_faces && fs->faces[hi].submodel == sub)
        hi++;
    *n = hi - lo;
    return fs->faces + lo;
}

int scene_draw(scene *s, const camera *cam, const float *balls, uint32_t n, float radius,
                   const float *movers, int zbuffer)
{
    bsp_world_begin_frame(s->world);
    for (uint32_t i = 0; i < n; i++) {
        int st = bsp_world_insert(s->world, i, balls + (size_t)i * 6, radius);
        if (st != BSP_OK)
            return st;
    }
    for (int k = 0; k < s->num_movers; k++) {
        float c[3];
        for (int q = 0; q < 3; q++)
            c[q] = s->mover_centre[k][q] + (movers ? movers[k * 3 + q] : 0);
        int st = bsp_world_insert(s->world, n + (uint32_t)k, c, s->mover_radius[k]);
        if (st != BSP_OK)
            return st;
    }
    bsp_world_count c = bsp_world_draw_order(s->world, cam->eye, s->order, s->cap_order);
    if (c.status != BSP_OK)
        return c.status;
    if (c.total > s->cap_order) {
        if (demo_reserve((void **)&s->order, &s->cap_order, c.total, sizeof *s->order) != 0)
            return BSP_ERR_NOMEM;
        c = bsp_world_draw_order(s->world, cam->eye, s->order, s->cap_order);
        if (c.status != BSP_OK)
            return c.status;
    }
    s->num_order = c.written;
    s->faces_drawn = 0;
    s->balls_drawn = 0;

    render_begin(cam, zbuffer);
    for (size_t j = 0; j < s->num_order; j++) {
        const bsp_draw_item *it = &s->order[s->reverse_order ? s->num_order - 1 - j : j];
        if (it->kind == BSP_DRAW_LEAF) {
            size_t nf;
            const bsp_face *f = bsp_faces_in_leaf(s->faces, 0, it->leaf, &nf);
            s->faces_drawn += scene_draw_faces(s, f, nf, cam->eye);
        } else if (it->id < n) {
            float rgb[3];
            render_ball_colour(it->id, rgb);
            render_sphere(balls + (size_t)it->id * 6, radius, rgb);
            s->balls_drawn++;
        } else if (it->id - n < (uint32_t)s->num_movers) {
            int k = (int)(it->id - n);
            float o[3] = {0, 0, 0}, eye[3];
            if (movers)
                memcpy(o, movers + k * 3, sizeof o);
            for (int q = 0; q < 3; q++)
                eye[q] = cam->eye[q] - o[q];
            size_t nf;
            const bsp_face *f = scene_submodel_faces(s, k + 1, &nf);
            glPushMatrix();
            glTranslatef(o[0], o[1], o[2]);
            s->faces_drawn += scene_draw_faces(s, f, nf, eye);
            glPopMatrix();
        }
    }
    return BSP_OK;
}
