/* The scripted walk (tour.h): the game side of a player on the library's
 * controller. What Quake's progs do around the engine's physics is done
 * here the same way: func_door's movement and touch field (doors.qc
 * func_door, spawn_field, door_go_up), func_button firing its target when
 * touched (buttons.qc button_touch), triggers firing theirs on entry
 * (triggers.qc multi_touch), SetMovedir's angles (subs.qc). Doors never
 * close again here (Quake's wait 3 s and return), so the tour's path
 * stays open behind the player. */
#include "tour.h"

#include "util.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define TOUR_DOOR_LIP 8.0f     /* func_door's default lip */
#define TOUR_DOOR_SPEED 100.0f /* func_door's default speed, units/s */
#define TOUR_FIELD_XY 60.0f    /* spawn_field: the door's bounds grown by 60 60 8 */
#define TOUR_FIELD_Z 8.0f
#define TOUR_PI 3.14159265358979

static float v3_dot(const float a[3], const float b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static const char *tour_key(const bsp_model *m, int submodel, const char *key)
{
    return bsp_entity_value(m, bsp_model_submodel_entity(m, submodel), key);
}

static int tour_is(const bsp_model *m, int submodel, const char *classname)
{
    const char *c = tour_key(m, submodel, "classname");
    return c && strcmp(c, classname) == 0;
}

/* SetMovedir: angle -1 is up, -2 down, else a yaw in degrees (axial
 * yaws exactly, so a door's path has no rounding across it). */
static void tour_movedir(float angle, float dir[3])
{
    dir[0] = dir[1] = dir[2] = 0;
    if (angle == -1)
        dir[2] = 1;
    else if (angle == -2)
        dir[2] = -1;
    else if (fmodf(angle, 90) == 0) {
        int q = (((int)angle / 90) % 4 + 4) % 4;
        dir[0] = q == 0 ? 1.0f : q == 2 ? -1.0f : 0.0f;
        dir[1] = q == 1 ? 1.0f : q == 3 ? -1.0f : 0.0f;
    } else {
        dir[0] = (float)cos(angle * TOUR_PI / 180);
        dir[1] = (float)sin(angle * TOUR_PI / 180);
    }
}

static void tour_find_doors(tour *t)
{
    const bsp_model *m = t->model;
    for (int s = 1; s <= t->num_movers && t->num_doors < TOUR_MAX_DOORS; s++) {
        if (!tour_is(m, s, "func_door"))
            continue;
        tour_door *d = &t->doors[t->num_doors++];
        const char *a = tour_key(m, s, "angle"), *l = tour_key(m, s, "lip"), *v = tour_key(m, s, "speed");
        float dir[3], lo[3], hi[3], lip = l ? strtof(l, NULL) : TOUR_DOOR_LIP;
        tour_movedir(a ? strtof(a, NULL) : 0, dir);
        bsp_model_submodel_bounds(m, s, lo, hi);
        float along = fabsf(dir[0]) * (hi[0] - lo[0]) + fabsf(dir[1]) * (hi[1] - lo[1]) +
                      fabsf(dir[2]) * (hi[2] - lo[2]) - lip;
        d->submodel = s;
        d->travel = along > 0 ? along : 0;
        d->speed = v && strtof(v, NULL) > 0 ? strtof(v, NULL) : TOUR_DOOR_SPEED;
        d->targetname = tour_key(m, s, "targetname");
        for (int q = 0; q < 3; q++) {
            float grow = q < 2 ? TOUR_FIELD_XY : TOUR_FIELD_Z;
            d->open[q] = dir[q] * d->travel;
            d->field_lo[q] = lo[q] - grow;
            d->field_hi[q] = hi[q] + grow;
        }
    }
}

int tour_init(tour *t, const bsp_model *m, const float start[3], const tour_waypoint *waypoints, int n,
              bsp_error *err)
{
    memset(t, 0, sizeof *t);
    if (!m || !start || (n > 0 && !waypoints) || n < 0 || n > TOUR_MAX_WAYPOINTS)
        return demo_fail(err, BSP_ERR_ARGUMENT, "tour: NULL level or start, or %d waypoints (0..%d)", n,
                         TOUR_MAX_WAYPOINTS);
    t->def = bsp_default_controller_def();
    memcpy(t->mins, t->def.mins, sizeof t->mins);
    memcpy(t->maxs, t->def.maxs, sizeof t->maxs);
    t->model = m;
    t->hull = bsp_model_hull_for_box(m, 0, t->mins, t->maxs);
    if (!t->hull)
        return demo_fail(err, BSP_ERR_NO_HULL, "tour: the level has no hull for the player box -16,-16,-24:16,16,32");
    const float ball_min[3] = {-TOUR_BALL_RADIUS, -TOUR_BALL_RADIUS, -TOUR_BALL_RADIUS};
    const float ball_max[3] = {TOUR_BALL_RADIUS, TOUR_BALL_RADIUS, TOUR_BALL_RADIUS};
    t->ball_hull = bsp_model_hull_for_box(m, 0, ball_min, ball_max);
    /* over the point hull: the bullets are points, every box names its hull */
    const float zero[3] = {0, 0, 0};
    const bsp_hull *point = bsp_model_hull_for_box(m, 0, zero, zero);
    if (!point)
        return demo_fail(err, BSP_ERR_NO_HULL, "tour: the level has no point hull");
    t->world = bsp_world_create(m, point, err);
    if (!t->world)
        return err ? err->status : BSP_ERR_NOMEM;
    t->num_movers = bsp_model_get_info(m).num_submodels - 1;
    t->mover_origin = calloc((size_t)t->num_movers + 1, sizeof *t->mover_origin);
    if (!t->mover_origin) {
        tour_free(t);
        return demo_fail(err, BSP_ERR_NOMEM, "tour: out of memory");
    }
    tour_find_doors(t);
    memcpy(t->player.origin, start, sizeof t->player.origin);
    memcpy(t->pos, start, sizeof t->pos);
    if (n > 0)
        memcpy(t->waypoints, waypoints, (size_t)n * sizeof *waypoints);
    t->num_waypoints = n;
    t->speed = 320; /* Quake's sv_maxspeed */
    t->last_ball = -1;
    t->yaw = n > 0 ? atan2f(waypoints[0].y - start[1], waypoints[0].x - start[0]) : 0;
    return BSP_OK;
}

void tour_free(tour *t)
{
    if (!t)
        return;
    bsp_world_free(t->world);
    free(t->mover_origin);
    memset(t, 0, sizeof *t);
}

/* A sweep kept for drawing; contact is where the box (of mins..maxs at
 * end) touches the plane: on each axis the side facing it, the middle
 * where the normal has no part. A point's contact is its end. */
static void tour_keep(tour *t, const float start[3], const float end[3], int what, const float normal[3],
                      const float *mins, const float *maxs)
{
    if (t->num_sweeps >= TOUR_MAX_SWEEPS)
        return;
    tour_sweep *s = &t->sweeps[t->num_sweeps++];
    memcpy(s->start, start, sizeof s->start);
    memcpy(s->end, end, sizeof s->end);
    memcpy(s->normal, normal, sizeof s->normal);
    for (int q = 0; q < 3; q++) {
        float n = normal[q];
        s->contact[q] = end[q] + (!mins ? 0.0f
                                  : n > 1e-6f  ? mins[q]
                                  : n < -1e-6f ? maxs[q]
                                               : 0.5f * (mins[q] + maxs[q]));
    }
    s->bullet = mins == NULL;
    s->hit = what == BSP_WORLD_HIT_STATIC     ? TOUR_HIT_LEVEL
             : what == BSP_WORLD_HIT_SUBMODEL ? TOUR_HIT_DOOR
             : what == BSP_WORLD_HIT_OBJECT   ? TOUR_HIT_OBJECT
                                              : TOUR_HIT_NONE;
}

static void tour_fire(tour *t, const char *target)
{
    for (int i = 0; target && i < t->num_doors; i++)
        if (t->doors[i].targetname && strcmp(t->doors[i].targetname, target) == 0)
            t->doors[i].fired = 1;
}

/* Doors move; every submodel is placed for this frame. */
static int tour_doors(tour *t, float dt)
{
    memset(t->mover_origin, 0, ((size_t)t->num_movers + 1) * sizeof *t->mover_origin);
    for (int i = 0; i < t->num_doors; i++) {
        tour_door *d = &t->doors[i];
        if (d->fired && d->travel > 0) {
            float s = d->state + d->speed * dt / d->travel;
            d->state = s > 1 ? 1 : s;
        }
        for (int q = 0; q < 3; q++)
            t->mover_origin[d->submodel - 1][q] = d->open[q] * d->state;
    }
    for (int s = 1; s <= t->num_movers; s++) {
        int st = bsp_world_set_submodel(t->world, s, t->mover_origin[s - 1]);
        if (st != BSP_OK)
            return st;
    }
    return BSP_OK;
}

/* What the player's move touched and where it stands fire doors: a
 * button it pushed, a trigger it entered, a door field it is in. */
static int tour_touches(tour *t, const bsp_controller_result *r)
{
    for (int k = 0; k < r->num_contacts; k++) {
        const bsp_world_contact *c = &r->contacts[k];
        if (c->hit == BSP_WORLD_HIT_SUBMODEL && tour_is(t->model, c->submodel, "func_button"))
            tour_fire(t, tour_key(t->model, c->submodel, "target"));
    }
    bsp_world_shape box = {{t->mins[0], t->mins[1], t->mins[2]}, {t->maxs[0], t->maxs[1], t->maxs[2]}, 0};
    int32_t now[TOUR_MAX_DOORS];
    bsp_world_count n = bsp_world_touch(t->world, &box, t->pos, now, TOUR_MAX_DOORS);
    t->queries++;
    if (n.status != BSP_OK)
        return n.status;
    for (size_t i = 0; i < n.written; i++) {
        int was = 0;
        for (int j = 0; j < t->num_touching; j++)
            was |= t->touching[j] == now[i];
        if (!was) {
            t->triggers_entered++;
            tour_fire(t, tour_key(t->model, now[i], "target"));
        }
    }
    memcpy(t->touching, now, n.written * sizeof *now);
    t->num_touching = (int)n.written;
    for (int i = 0; i < t->num_doors; i++) {
        tour_door *d = &t->doors[i];
        int in = 1;
        for (int q = 0; q < 3; q++)
            in &= t->pos[q] + t->maxs[q] >= d->field_lo[q] && t->pos[q] + t->mins[q] <= d->field_hi[q];
        if (in && !d->targetname)
            d->fired = 1;
    }
    return BSP_OK;
}

/* Throws, moves and bounces the balls (off the level and the doors by
 * bsp_world_move, off each other through the world's pairs); they go into
 * the world as objects for the pairs and the bullets. */
static int tour_balls(tour *t, float dt)
{
    if (!t->ball_hull)
        return BSP_OK;
    const bsp_world_shape ball = {{-TOUR_BALL_RADIUS, -TOUR_BALL_RADIUS, -TOUR_BALL_RADIUS},
                                  {TOUR_BALL_RADIUS, TOUR_BALL_RADIUS, TOUR_BALL_RADIUS},
                                  0};
    if (t->frame % TOUR_THROW_EVERY == 0) {
        int i = (int)(t->frame / TOUR_THROW_EVERY - 1) % TOUR_MAX_BALLS;
        float fx = cosf(t->yaw), fy = sinf(t->yaw), *b = t->balls[i];
        const float p[6] = {t->pos[0] + 26 * fx, t->pos[1] + 26 * fy, t->pos[2] + 24,
                            t->vel[0] + 420 * fx, t->vel[1] + 420 * fy, 260};
        /* only where the ball is free of the level and the doors */
        bsp_world_trace_result here = bsp_world_trace_shape(t->world, &ball, p, p, BSP_WORLD_NO_ID, NULL);
        t->queries++;
        if (here.trace.status == BSP_OK && !here.trace.start_solid) {
            memcpy(b, p, sizeof p);
            t->last_ball = i;
            t->last_throw = t->frame;
            if (i >= t->num_balls)
                t->num_balls = i + 1;
        }
    }
    bsp_move_options mo = bsp_default_move_options();
    mo.restitution = 0.6f;
    mo.stop_speed = 4;
    for (int i = 0; i < t->num_balls; i++) {
        float *b = t->balls[i];
        b[5] -= t->def.gravity * dt;
        bsp_world_move_result r = bsp_world_move(t->world, &ball, b, b + 3, dt, BSP_WORLD_NO_ID, &mo);
        t->queries++;
        if (r.move.status != BSP_OK || r.move.start_solid) {
            b[3] = b[4] = b[5] = 0;
            continue;
        }
        memcpy(b, r.move.end, 3 * sizeof(float));
        memcpy(b + 3, r.move.velocity, 3 * sizeof(float));
        for (int k = 0; k < r.num_contacts; k++)
            t->ball_door_bounces += r.contacts[k].hit == BSP_WORLD_HIT_SUBMODEL;
        for (int p = 0; p < r.move.num_planes; p++)
            if (r.move.planes[p].normal[2] > 0.7f) {
                /* rolling on the ground loses speed */
                float k = 1 - 1.5f * dt;
                b[3] *= k;
                b[4] *= k;
                break;
            }
    }
    for (int i = 0; i < t->num_balls; i++) {
        int st = bsp_world_insert(t->world, (uint32_t)i, t->balls[i], TOUR_BALL_RADIUS);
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

/* A bullet from the eyes: at the ball thrown last while it is new and
 * ahead, else along the facing; it stops at the first of level, door and
 * ball it meets. */
static void tour_bullet(tour *t)
{
    const float a[3] = {t->pos[0], t->pos[1], t->pos[2] + t->def.eye_height};
    float dir[3] = {cosf(t->yaw), sinf(t->yaw), 0};
    if (t->last_ball >= 0 && t->frame - t->last_throw <= TOUR_FIRE_EVERY) {
        const float *c = t->balls[t->last_ball];
        float to[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]}, len = sqrtf(v3_dot(to, to));
        if (len > 1 && v3_dot(to, dir) > 0)
            for (int q = 0; q < 3; q++)
                dir[q] = to[q] / len;
    }
    const float b[3] = {a[0] + TOUR_BULLET_RANGE * dir[0], a[1] + TOUR_BULLET_RANGE * dir[1],
                        a[2] + TOUR_BULLET_RANGE * dir[2]};
    bsp_world_trace_result r = bsp_world_trace(t->world, a, b, 0, BSP_WORLD_NO_ID);
    t->queries++;
    if (r.trace.status == BSP_OK && !r.trace.start_solid)
        tour_keep(t, a, r.trace.end, r.hit, r.trace.plane.normal, NULL, NULL);
}

/* This frame's input from the waypoint; moves on when it is done. */
static bsp_controller_input tour_steer(tour *t, float dt)
{
    bsp_controller_input in = {{0, 0, 0}, 0};
    if (t->waypoint >= t->num_waypoints)
        return in;
    const tour_waypoint *w = &t->waypoints[t->waypoint];
    float dx = w->x - t->pos[0], dy = w->y - t->pos[1], d = hypotf(dx, dy);
    int done = 0;
    if (w->mode == TOUR_GO || w->mode == TOUR_PUSH) {
        if (w->mode == TOUR_GO && d < 16)
            done = 1;
        else if (d > 1e-3f) {
            in.wish[0] = dx / d * t->speed;
            in.wish[1] = dy / d * t->speed;
        }
    }
    if (w->mode != TOUR_GO && ++t->held >= w->frames)
        done = 1;
    if (done) {
        t->waypoint++;
        t->held = 0;
    }
    if (in.wish[0] != 0 || in.wish[1] != 0) {
        float target = atan2f(in.wish[1], in.wish[0]), turn = target - t->yaw;
        while (turn > (float)TOUR_PI)
            turn -= 2 * (float)TOUR_PI;
        while (turn < -(float)TOUR_PI)
            turn += 2 * (float)TOUR_PI;
        t->yaw += turn * fminf(1, 6 * dt);
    }
    return in;
}

int tour_step(tour *t, float dt)
{
    if (!t || !t->world || !(dt > 0))
        return BSP_ERR_ARGUMENT;
    t->frame++;
    t->queries = 0;
    t->num_sweeps = 0;
    bsp_world_begin_frame(t->world);
    int st = tour_doors(t, dt);
    if (st != BSP_OK)
        return st;
    bsp_controller_input in = tour_steer(t, dt);
    float from[3];
    memcpy(from, t->pos, sizeof from);
    bsp_controller_result r = bsp_controller_step(t->world, &t->def, &t->player, &in, dt);
    t->queries++;
    if (r.status != BSP_OK)
        return r.status;
    memcpy(t->pos, t->player.origin, sizeof t->pos);
    memcpy(t->vel, t->player.velocity, sizeof t->vel);
    t->on_ground = t->player.on_ground;
    t->water_level = t->player.water_level;
    /* the frame's move, once per contact (where the box touched) */
    const float none[3] = {0, 0, 0};
    if (r.num_contacts == 0)
        tour_keep(t, from, t->pos, BSP_WORLD_HIT_NONE, none, t->mins, t->maxs);
    for (int k = 0; k < r.num_contacts && k < TOUR_MAX_SWEEPS / 2; k++)
        tour_keep(t, from, t->pos, r.contacts[k].hit, r.contacts[k].plane.normal, t->mins, t->maxs);
    st = tour_touches(t, &r);
    if (st != BSP_OK)
        return st;
    st = tour_balls(t, dt);
    if (st != BSP_OK)
        return st;
    if (t->frame % TOUR_FIRE_EVERY == 0)
        tour_bullet(t);
    return BSP_OK;
}

const float tour_e1m1_start[3] = {480, -352, 88}; /* info_player_start */
const tour_waypoint tour_e1m1_path[] = {
    {480, 100, TOUR_GO, 0},       /* down the entrance ramp into the hall */
    {376, 300, TOUR_GO, 0},       /* a step up onto the west ledge */
    {368, 500, TOUR_GO, 0},       /* a second step, through a trigger */
    {344, 548, TOUR_GO, 0},       /* off the ledge */
    {150, 596, TOUR_GO, 0},       /* into the sliding doors as they open, along them, through */
    {24, 590, TOUR_GO, 0},        /* onto the lift */
    {-60, 576, TOUR_PUSH, 150},   /* into its button, riding it down */
    {-40, 720, TOUR_GO, 0},       /* off the lift */
    {-56, 1000, TOUR_GO, 0},      /* the lower room */
    {-56, 1212, TOUR_GO, 0},      /* into the pool */
    {480, 1212, TOUR_GO, 0},      /* under the bridge */
    {584, 1150, TOUR_GO, 0},      /* round the corner */
    {584, 968, TOUR_GO, 0},       /* over the deep end */
    {584, 968, TOUR_SINK, 60},    /* to the bottom, under water to the eyes */
    {680, 960, TOUR_GO, 0},       /* to the foot of the steps */
    {900, 960, TOUR_GO, 0},       /* up six steps out of the water, through a trigger_secret */
    {1040, 968, TOUR_GO, 0},      /* along the top */
};
const int tour_e1m1_path_len = (int)(sizeof tour_e1m1_path / sizeof tour_e1m1_path[0]);

const float tour_e1m1_edge_start[3] = {816.295f, 2824.24f, 70};
const float tour_e1m1_edge_end[3] = {739.705f, 2683.76f, 70};
