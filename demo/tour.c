/* The scripted walk (tour.h). The move is Quake's: SV_FlyMove's slide
 * over up to four sweeps with the velocity clipped against every plane
 * touched (a crease between two, a stop in a corner of three), and
 * PM_StepSlideMove's stairs: the same move tried again lifted by the step
 * height and put back down, kept when it got farther and lands on ground
 * (normal z > 0.7, Quake's walkable test). */
#include "tour.h"

#include "util.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define TOUR_MAX_PLANES 5
#define TOUR_DOOR_LIP 8.0f     /* func_door's default lip */
#define TOUR_DOOR_SPEED 100.0f /* func_door's default speed, units/s */
#define TOUR_DOOR_REACH 80.0f  /* a door opens when the box comes this near its bounds */

static float v3_dot(const float a[3], const float b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

int tour_init(tour *t, const bsp_model *m, const float start[3], const float (*waypoints)[3], int n,
              bsp_error *err)
{
    memset(t, 0, sizeof *t);
    if (!m || !start || (n > 0 && !waypoints) || n < 0 || n > TOUR_MAX_WAYPOINTS)
        return demo_fail(err, BSP_ERR_ARGUMENT, "tour: NULL level or start, or %d waypoints (0..%d)", n,
                         TOUR_MAX_WAYPOINTS);
    const float mins[3] = {-16, -16, -24}, maxs[3] = {16, 16, 32};
    memcpy(t->mins, mins, sizeof mins);
    memcpy(t->maxs, maxs, sizeof maxs);
    t->model = m;
    t->hull = bsp_model_hull_for_box(m, 0, mins, maxs);
    if (!t->hull)
        return demo_fail(err, BSP_ERR_NO_HULL, "tour: the level has no hull for the player box -16,-16,-24:16,16,32");
    const float ball_min[3] = {-TOUR_BALL_RADIUS, -TOUR_BALL_RADIUS, -TOUR_BALL_RADIUS};
    const float ball_max[3] = {TOUR_BALL_RADIUS, TOUR_BALL_RADIUS, TOUR_BALL_RADIUS};
    t->ball_hull = bsp_model_hull_for_box(m, 0, ball_min, ball_max);
    t->world = bsp_world_create(m, t->hull, err);
    if (!t->world)
        return err ? err->status : BSP_ERR_NOMEM;
    bsp_model_info info = bsp_model_get_info(m);
    t->num_movers = info.num_submodels - 1;
    t->mover_origin = calloc((size_t)t->num_movers + 1, sizeof *t->mover_origin);
    t->mover_open = calloc((size_t)t->num_movers + 1, sizeof *t->mover_open);
    t->mover_state = calloc((size_t)t->num_movers + 1, sizeof *t->mover_state);
    if (!t->mover_origin || !t->mover_open || !t->mover_state) {
        tour_free(t);
        return demo_fail(err, BSP_ERR_NOMEM, "tour: out of memory");
    }
    for (int k = 0; k < t->num_movers; k++) {
        int e = bsp_model_submodel_entity(m, k + 1);
        const char *cls = e >= 0 ? bsp_entity_value(m, e, "classname") : NULL;
        if (!cls || strcmp(cls, "func_door") != 0)
            continue;
        const char *a = bsp_entity_value(m, e, "angle"), *l = bsp_entity_value(m, e, "lip");
        float angle = a ? strtof(a, NULL) : 0, lip = l ? strtof(l, NULL) : TOUR_DOOR_LIP;
        float dir[3] = {0, 0, 0}, bmin[3], bmax[3];
        /* Quake's SetMovedir: -1 is up, -2 down, else a yaw in degrees */
        if (angle == -1)
            dir[2] = 1;
        else if (angle == -2)
            dir[2] = -1;
        else {
            dir[0] = (float)cos(angle * 3.14159265358979 / 180);
            dir[1] = (float)sin(angle * 3.14159265358979 / 180);
        }
        bsp_model_submodel_bounds(m, k + 1, bmin, bmax);
        float size[3] = {bmax[0] - bmin[0], bmax[1] - bmin[1], bmax[2] - bmin[2]};
        float travel = fabsf(dir[0]) * size[0] + fabsf(dir[1]) * size[1] + fabsf(dir[2]) * size[2] - lip;
        for (int q = 0; q < 3; q++)
            t->mover_open[k][q] = dir[q] * (travel > 0 ? travel : 0);
    }
    memcpy(t->pos, start, sizeof t->pos);
    for (int i = 0; i < n; i++)
        memcpy(t->waypoints[i], waypoints[i], sizeof t->waypoints[i]);
    t->num_waypoints = n;
    t->speed = 200; /* slower than Quake's 320, to be watched */
    return BSP_OK;
}

void tour_free(tour *t)
{
    if (!t)
        return;
    bsp_world_free(t->world);
    free(t->mover_origin);
    free(t->mover_open);
    free(t->mover_state);
    memset(t, 0, sizeof *t);
}

/* One sweep through the world, kept for drawing. */
static bsp_world_trace_result tour_sweep_world(tour *t, const float start[3], const float end[3])
{
    bsp_world_trace_result r = bsp_world_trace(t->world, start, end, 0, BSP_WORLD_NO_ID);
    t->queries++;
    if (t->num_sweeps < TOUR_MAX_SWEEPS) {
        tour_sweep *s = &t->sweeps[t->num_sweeps++];
        memcpy(s->start, start, sizeof s->start);
        memcpy(s->end, r.trace.end, sizeof s->end);
        memcpy(s->normal, r.trace.plane.normal, sizeof s->normal);
        /* the box's support point against the normal: on each axis the
         * side facing the plane, the middle where the normal has no part */
        for (int q = 0; q < 3; q++) {
            float n = s->normal[q];
            s->contact[q] = s->end[q] + (n > 1e-6f    ? t->mins[q]
                                         : n < -1e-6f ? t->maxs[q]
                                                      : 0.5f * (t->mins[q] + t->maxs[q]));
        }
        s->hit = r.hit == BSP_WORLD_HIT_STATIC     ? TOUR_HIT_LEVEL
                 : r.hit == BSP_WORLD_HIT_SUBMODEL ? TOUR_HIT_DOOR
                 : r.hit == BSP_WORLD_HIT_OBJECT   ? TOUR_HIT_OBJECT
                                                   : TOUR_HIT_NONE;
    }
    return r;
}

/* v less its part into n (overbounce 1, as PM_ClipVelocity with 1.001
 * would push off slightly; the sweep's skin keeps the box off already). */
static void tour_clip(float v[3], const float n[3])
{
    float d = v3_dot(v, n);
    for (int q = 0; q < 3; q++)
        v[q] -= n[q] * d;
}

/* SV_FlyMove: pos and vel moved over dt. */
static void tour_slide(tour *t, float pos[3], float vel[3], float dt)
{
    float planes[TOUR_MAX_PLANES][3], left = dt, orig[3];
    int np = 0;
    memcpy(orig, vel, sizeof orig);
    for (int bump = 0; bump < 4 && left > 0; bump++) {
        float end[3] = {pos[0] + vel[0] * left, pos[1] + vel[1] * left, pos[2] + vel[2] * left};
        bsp_world_trace_result r = tour_sweep_world(t, pos, end);
        if (r.trace.status != BSP_OK || r.trace.all_solid) {
            memset(vel, 0, 3 * sizeof *vel);
            return;
        }
        memcpy(pos, r.trace.end, 3 * sizeof *pos);
        if (r.hit == BSP_WORLD_HIT_NONE)
            return;
        left *= 1 - r.trace.fraction;
        if (np == TOUR_MAX_PLANES) {
            memset(vel, 0, 3 * sizeof *vel);
            return;
        }
        memcpy(planes[np++], r.trace.plane.normal, sizeof planes[0]);
        /* a velocity that leaves every plane touched, clipped against one */
        int i;
        for (i = 0; i < np; i++) {
            memcpy(vel, orig, 3 * sizeof *vel);
            tour_clip(vel, planes[i]);
            int j;
            for (j = 0; j < np; j++)
                if (j != i && v3_dot(vel, planes[j]) < 0)
                    break;
            if (j == np)
                break;
        }
        if (i == np) {
            if (np != 2) {
                memset(vel, 0, 3 * sizeof *vel);
                return;
            }
            /* along the crease of the two */
            float c[3] = {planes[0][1] * planes[1][2] - planes[0][2] * planes[1][1],
                          planes[0][2] * planes[1][0] - planes[0][0] * planes[1][2],
                          planes[0][0] * planes[1][1] - planes[0][1] * planes[1][0]};
            float cc = v3_dot(c, c), d = cc > 0 ? v3_dot(c, orig) / cc : 0;
            for (int q = 0; q < 3; q++)
                vel[q] = c[q] * d;
        }
        if (v3_dot(vel, orig) <= 0) {
            memset(vel, 0, 3 * sizeof *vel);
            return;
        }
    }
}

/* A sweep straight down by d: 1 when it lands on walkable ground. */
static int tour_drop(tour *t, float pos[3], float d)
{
    float end[3] = {pos[0], pos[1], pos[2] - d};
    bsp_world_trace_result r = tour_sweep_world(t, pos, end);
    if (r.trace.status != BSP_OK || r.trace.all_solid)
        return 0;
    if (r.hit != BSP_WORLD_HIT_NONE && r.trace.plane.normal[2] > 0.7f) {
        memcpy(pos, r.trace.end, 3 * sizeof *pos);
        return 1;
    }
    return 0;
}

/* PM_StepSlideMove: the plain slide, and the slide lifted by a step and
 * put down again; the one that got farther on the ground wins. */
static void tour_step_slide(tour *t, float dt)
{
    float p0[3], v0[3], down[3], down_v[3];
    memcpy(p0, t->pos, sizeof p0);
    memcpy(v0, t->vel, sizeof v0);
    memcpy(down, p0, sizeof down);
    memcpy(down_v, v0, sizeof down_v);
    tour_slide(t, down, down_v, dt);
    float moved_down = hypotf(down[0] - p0[0], down[1] - p0[1]);
    float want = hypotf(v0[0], v0[1]) * dt;
    if (moved_down >= want * 0.999f) {
        memcpy(t->pos, down, sizeof down);
        memcpy(t->vel, down_v, sizeof down_v);
        return;
    }
    float up[3] = {p0[0], p0[1], p0[2] + TOUR_STEP_HEIGHT}, up_v[3];
    bsp_world_trace_result r = tour_sweep_world(t, p0, up);
    memcpy(up, r.trace.end, sizeof up);
    memcpy(up_v, v0, sizeof up_v);
    up_v[2] = 0;
    tour_slide(t, up, up_v, dt);
    float lift = up[2] - p0[2];
    if (tour_drop(t, up, lift + 1) && hypotf(up[0] - p0[0], up[1] - p0[1]) > moved_down + 0.5f) {
        memcpy(t->pos, up, sizeof up);
        memcpy(t->vel, up_v, sizeof up_v);
        t->vel[2] = 0;
    } else {
        memcpy(t->pos, down, sizeof down);
        memcpy(t->vel, down_v, sizeof down_v);
    }
}

static void tour_doors(tour *t, float dt)
{
    for (int k = 0; k < t->num_movers; k++) {
        float *o = t->mover_open[k];
        float travel = sqrtf(v3_dot(o, o));
        if (travel == 0)
            continue;
        float bmin[3], bmax[3];
        bsp_model_submodel_bounds(t->model, k + 1, bmin, bmax);
        int near = 1;
        for (int q = 0; q < 3; q++)
            near &= t->pos[q] + t->maxs[q] > bmin[q] - TOUR_DOOR_REACH &&
                    t->pos[q] + t->mins[q] < bmax[q] + TOUR_DOOR_REACH;
        if (near || t->mover_state[k] > 0) {
            /* once started a door opens all the way and stays open */
            float s = t->mover_state[k] + TOUR_DOOR_SPEED * dt / travel;
            t->mover_state[k] = s > 1 ? 1 : s;
        }
        for (int q = 0; q < 3; q++)
            t->mover_origin[k][q] = o[q] * t->mover_state[k];
        bsp_world_set_submodel(t->world, k + 1, t->mover_origin[k]);
    }
}

/* Throws, moves and bounces the balls; they go into the world as objects
 * for this frame's pairs and the player's sweeps. */
static int tour_balls(tour *t, float dt)
{
    if (!t->ball_hull)
        return BSP_OK;
    if (t->frame % TOUR_THROW_EVERY == 0) {
        int i = (int)(t->frame / TOUR_THROW_EVERY - 1) % TOUR_MAX_BALLS;
        float fx = cosf(t->yaw), fy = sinf(t->yaw), *b = t->balls[i];
        const float p[6] = {t->pos[0] + 26 * fx, t->pos[1] + 26 * fy, t->pos[2] + 24,
                            t->vel[0] + 420 * fx, t->vel[1] + 420 * fy, 260};
        /* only where the ball is free: never thrown into a wall */
        if (bsp_point_contents(t->model, t->ball_hull, p) == BSP_CONTENTS_EMPTY) {
            memcpy(b, p, sizeof p);
            if (i >= t->num_balls)
                t->num_balls = i + 1;
        }
        t->queries++;
    }
    bsp_move_options mo = bsp_default_move_options();
    mo.restitution = 0.6f;
    mo.stop_speed = 4;
    for (int i = 0; i < t->num_balls; i++) {
        float *b = t->balls[i];
        b[5] -= 800 * dt;
        bsp_move_result r = bsp_move(t->model, t->ball_hull, b, b + 3, dt, &mo);
        t->queries++;
        if (r.status != BSP_OK || r.start_solid) {
            b[3] = b[4] = b[5] = 0;
            continue;
        }
        memcpy(b, r.end, 3 * sizeof(float));
        memcpy(b + 3, r.velocity, 3 * sizeof(float));
        for (int p = 0; p < r.num_planes; p++)
            if (r.planes[p].normal[2] > 0.7f) {
                /* rolling on the ground loses speed */
                float k = 1 - 1.5f * dt;
                b[3] *= k;
                b[4] *= k;
                break;
            }
        int st = bsp_world_insert(t->world, (uint32_t)i, b, TOUR_BALL_RADIUS);
        if (st != BSP_OK)
            return st;
    }
    bsp_world_pair pairs[TOUR_MAX_BALLS * 4];
    bsp_world_count c = bsp_world_pairs(t->world, pairs, sizeof pairs / sizeof pairs[0]);
    t->queries++;
    if (c.status != BSP_OK)
        return c.status;
    for (size_t k = 0; k < c.written; k++) {
        float *a = t->balls[pairs[k].a], *b = t->balls[pairs[k].b];
        float d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, dist = sqrtf(v3_dot(d, d));
        if (dist >= 2 * TOUR_BALL_RADIUS || dist < 1e-4f)
            continue;
        float n[3] = {d[0] / dist, d[1] / dist, d[2] / dist};
        float vn = (b[3] - a[3]) * n[0] + (b[4] - a[4]) * n[1] + (b[5] - a[5]) * n[2];
        if (vn < 0) {
            /* equal masses, restitution 0.8: the normal parts exchanged */
            float j = -(1 + 0.8f) * vn * 0.5f;
            for (int q = 0; q < 3; q++) {
                a[3 + q] -= j * n[q];
                b[3 + q] += j * n[q];
            }
        }
    }
    return BSP_OK;
}

int tour_step(tour *t, float dt)
{
    if (!t || !t->world || !(dt > 0))
        return BSP_ERR_ARGUMENT;
    t->frame++;
    t->queries = 0;
    t->num_sweeps = 0;
    bsp_world_begin_frame(t->world);
    tour_doors(t, dt);
    int st = tour_balls(t, dt);
    if (st != BSP_OK)
        return st;
    /* steer at the next waypoint; the last one is where the walk ends */
    float wish[3] = {0, 0, 0};
    if (t->waypoint < t->num_waypoints) {
        const float *w = t->waypoints[t->waypoint];
        float dx = w[0] - t->pos[0], dy = w[1] - t->pos[1], d = hypotf(dx, dy);
        if (d < 24)
            t->waypoint++;
        else {
            wish[0] = dx / d * t->speed;
            wish[1] = dy / d * t->speed;
        }
    }
    /* Quake's ground acceleration (sv_accelerate 10) and friction (4) */
    float k = fminf(1, 10 * dt);
    for (int q = 0; q < 2; q++)
        t->vel[q] += (wish[q] - t->vel[q]) * k;
    if (wish[0] != 0 || wish[1] != 0) {
        float target = atan2f(wish[1], wish[0]), d = target - t->yaw;
        while (d > 3.14159265f)
            d -= 6.2831853f;
        while (d < -3.14159265f)
            d += 6.2831853f;
        t->yaw += d * fminf(1, 4 * dt);
    }
    if (!t->on_ground)
        t->vel[2] -= 800 * dt; /* sv_gravity */
    if (t->on_ground)
        tour_step_slide(t, dt);
    else
        tour_slide(t, t->pos, t->vel, dt);
    /* on ground when a short drop lands on walkable ground */
    float probe[3];
    memcpy(probe, t->pos, sizeof probe);
    if (t->vel[2] <= 0 && tour_drop(t, probe, 2)) {
        memcpy(t->pos, probe, sizeof probe);
        t->on_ground = 1;
        t->vel[2] = 0;
    } else {
        t->on_ground = 0;
    }
    return BSP_OK;
}

const float tour_e1m1_start[3] = {480, -352, 88};
const float tour_e1m1_path[][3] = {
    /* down the entrance stairs, through the first door and back, round
     * the hall and up the stairs again */
    {480, 0, 0},   {470, 420, 0}, {380, 576, 0}, {120, 576, 0}, {380, 576, 0},
    {470, 420, 0}, {540, 640, 0}, {480, 300, 0}, {480, 0, 0},   {480, -320, 0},
};
const int tour_e1m1_path_len = (int)(sizeof tour_e1m1_path / sizeof tour_e1m1_path[0]);

const float tour_e1m1_edge_start[3] = {816.295f, 2824.24f, 70};
const float tour_e1m1_edge_end[3] = {739.705f, 2683.76f, 70};
