/* A player controller over a world: Quake's walking rules, written anew
 * from their description in WinQuake's sv_phys.c / sv_user.c
 * (SV_WalkMove, SV_FlyMove, SV_CheckStuck, SV_CheckWater, SV_Friction,
 * SV_Accelerate) and Quake 3's bg_pmove.c / bg_slidemove.c
 * (PM_GroundTrace, PM_StepSlideMove, PM_AirMove, PM_WaterMove).
 *
 * One frame: unstick, water level, ground, jump, friction, acceleration,
 * gravity, then a slide move with step-up, then ground and water again
 * for the state the game keeps. Every sweep is a bsp_world_trace_shape or
 * bsp_world_move of the controller's box, so doors, plats and objects
 * block as the level does. Query side: no allocation, no recursion; the
 * state is the game's, the world is only read. */
#include "world.h"

#include <math.h>
#include <string.h>

/* Ground is looked for this far below the box (Quake 3's PM_GroundTrace
 * probes 0.25 units), beyond the skin the box keeps from it. */
#define BSP_CONTROLLER_PROBE 0.25f

/* Moving up faster than this along the ground normal leaves the ground
 * (Quake 3: a jump or a push must not be cancelled by a ground snap). */
#define BSP_CONTROLLER_LEAVE_SPEED 10.0f

bsp_controller_def bsp_default_controller_def(void)
{
    bsp_controller_def d;
    memset(&d, 0, sizeof d);
    const float mins[3] = {-16, -16, -24}, maxs[3] = {16, 16, 32};
    memcpy(d.mins, mins, sizeof mins);
    memcpy(d.maxs, maxs, sizeof maxs);
    d.step_height = 18.0f;      /* STEPSIZE in both */
    d.walkable_normal = 0.7f;   /* MIN_WALK_NORMAL: slopes up to ~45.6 degrees */
    d.gravity = 800.0f;         /* sv_gravity */
    d.max_speed = 320.0f;       /* sv_maxspeed */
    d.accelerate = 10.0f;       /* sv_accelerate */
    d.air_accelerate = 1.0f;    /* pm_airaccelerate */
    d.water_accelerate = 4.0f;  /* pm_wateraccelerate */
    d.friction = 4.0f;          /* sv_friction */
    d.water_friction = 1.0f;    /* pm_waterfriction */
    d.stop_speed = 100.0f;      /* sv_stopspeed */
    d.jump_speed = 270.0f;      /* JUMP_VELOCITY */
    d.eye_height = 22.0f;       /* Quake's view_ofs */
    d.swim_scale = 0.7f;        /* SV_WaterMove's 0.7 */
    d.sink_speed = 60.0f;       /* PM_WaterMove: drift down without input */
    d.object_id = BSP_WORLD_NO_ID;
    return d;
}

static int bsp_controller_finite3(const float v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

static int bsp_controller_check_def(const bsp_controller_def *d)
{
    const float *f[] = {&d->step_height,    &d->walkable_normal, &d->gravity,
                        &d->max_speed,      &d->accelerate,      &d->air_accelerate,
                        &d->water_accelerate, &d->friction,      &d->water_friction,
                        &d->stop_speed,     &d->jump_speed,      &d->eye_height,
                        &d->swim_scale,     &d->sink_speed};
    if (!bsp_controller_finite3(d->mins) || !bsp_controller_finite3(d->maxs))
        return BSP_ERR_NONFINITE;
    for (size_t i = 0; i < sizeof f / sizeof *f; i++)
        if (!isfinite(*f[i]))
            return BSP_ERR_NONFINITE;
    for (size_t i = 0; i < sizeof f / sizeof *f; i++)
        if (*f[i] < 0.0f && f[i] != &d->eye_height)
            return BSP_ERR_RANGE;
    if (d->walkable_normal > 1.0f || d->step_height > 1024.0f)
        return BSP_ERR_RANGE;
    return BSP_OK;
}

/* ---- water (point hull) ---------------------------------------------------- */

/* Contents at p through the point hulls (box hulls hold no liquids). */
static int bsp_controller_contents(const bsp_world *w, int point_hull, const float p[3])
{
    return bsp_world_contents_in(w, point_hull, p);
}

static int bsp_controller_liquid(int c)
{
    return c == BSP_CONTENTS_WATER || c == BSP_CONTENTS_SLIME || c == BSP_CONTENTS_LAVA;
}

/* SV_CheckWater: one unit above the feet, the box's middle, the eyes. */
static void bsp_controller_water(const bsp_world *w, int point_hull, const bsp_controller_def *d,
                                 bsp_controller_state *st)
{
    st->water_level = 0;
    st->water_contents = BSP_CONTENTS_EMPTY;
    if (point_hull < 0)
        return;
    float p[3] = {st->origin[0] + 0.5f * (d->mins[0] + d->maxs[0]),
                  st->origin[1] + 0.5f * (d->mins[1] + d->maxs[1]), st->origin[2] + d->mins[2] + 1.0f};
    int c = bsp_controller_contents(w, point_hull, p);
    if (!bsp_controller_liquid(c))
        return;
    st->water_level = 1;
    st->water_contents = c;
    p[2] = st->origin[2] + 0.5f * (d->mins[2] + d->maxs[2]);
    if (!bsp_controller_liquid(bsp_controller_contents(w, point_hull, p)))
        return;
    st->water_level = 2;
    p[2] = st->origin[2] + d->eye_height;
    if (bsp_controller_liquid(bsp_controller_contents(w, point_hull, p)))
        st->water_level = 3;
}

/* ---- ground ------------------------------------------------------------------ */

typedef struct bsp_controller_ctx {
    const bsp_world *w;
    const bsp_controller_def *d;
    bsp_world_shape shape;
} bsp_controller_ctx;

static bsp_world_trace_result bsp_controller_trace(const bsp_controller_ctx *c, const float a[3],
                                                   const float b[3])
{
    return bsp_world_trace_shape(c->w, &c->shape, a, b, c->d->object_id, NULL);
}

/* Free of the level and the solid submodels at p. Objects do not count:
 * a box inside another body moves out of it (bsp_world_move ignores an
 * object a sweep starts in and leaves), and the hulls, swept first, win a
 * tie at fraction 0, so a start in solid reported as an object's is free
 * of the hulls. */
static int bsp_controller_free_at(const bsp_controller_ctx *c, const float p[3])
{
    bsp_world_trace_result t = bsp_controller_trace(c, p, p);
    return t.trace.status == BSP_OK && (!t.trace.start_solid || t.hit == BSP_WORLD_HIT_OBJECT);
}

/* PM_GroundTrace: a short sweep down; ground when it hits a plane flat
 * enough to walk on. */
static void bsp_controller_ground(const bsp_controller_ctx *c, bsp_controller_state *st)
{
    st->on_ground = 0;
    st->ground_hit = BSP_WORLD_HIT_NONE;
    st->ground_submodel = -1;
    st->ground_object = BSP_WORLD_NO_ID;
    memset(&st->ground_plane, 0, sizeof st->ground_plane);
    float down[3] = {st->origin[0], st->origin[1],
                     st->origin[2] - BSP_CONTROLLER_PROBE - BSP_SKIN_MAX};
    bsp_world_trace_result t = bsp_controller_trace(c, st->origin, down);
    if (t.trace.status != BSP_OK || t.hit == BSP_WORLD_HIT_NONE || t.trace.all_solid)
        return;
    st->ground_plane = t.trace.plane;
    st->ground_hit = t.hit;
    st->ground_submodel = t.submodel;
    st->ground_object = t.object_id;
    const float *n = t.trace.plane.normal;
    float away = st->velocity[0] * n[0] + st->velocity[1] * n[1] + st->velocity[2] * n[2];
    if (n[2] >= c->d->walkable_normal && !(st->velocity[2] > 0.0f && away > BSP_CONTROLLER_LEAVE_SPEED))
        st->on_ground = 1;
}

/* v loses its part into the plane (PM_ClipVelocity without overclip: the
 * slide loop keeps its own margin). */
static void bsp_controller_clip(float v[3], const float n[3])
{
    float into = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    if (into < 0.0f)
        for (int k = 0; k < 3; k++)
            v[k] -= into * n[k];
}

/* v made parallel to the ground plane: walking neither sinks into the
 * ground nor drifts off it. */
static void bsp_controller_along(float v[3], const float n[3])
{
    float into = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    for (int k = 0; k < 3; k++)
        v[k] -= into * n[k];
}

/* ---- unstick ------------------------------------------------------------------ */

/* SV_CheckStuck: a box that starts a frame in solid (a door closed on it)
 * is moved to the nearest free place among nudges
 * of 1, 2, 4, 8 units and the step height, up first. Returns 1 when it
 * was moved, 0 when already free, -1 when no place was found. */
static int bsp_controller_unstick(const bsp_controller_ctx *c, bsp_controller_state *st)
{
    if (bsp_controller_free_at(c, st->origin))
        return 0;
    static const float scales[5] = {1, 2, 4, 8, -1};
    for (int s = 0; s < 5; s++) {
        float d = scales[s] < 0 ? c->d->step_height : scales[s];
        /* z first as Quake, then x and y, each from + to - */
        for (int z = 1; z >= -1; z--)
            for (int x = 1; x >= -1; x--)
                for (int y = 1; y >= -1; y--) {
                    if (!x && !y && !z)
                        continue;
                    float p[3] = {st->origin[0] + x * d, st->origin[1] + y * d, st->origin[2] + z * d};
                    if (bsp_controller_free_at(c, p)) {
                        memcpy(st->origin, p, sizeof p);
                        return 1;
                    }
                }
    }
    return -1;
}

/* ---- acceleration ------------------------------------------------------------- */

/* SV_Friction / PM_Friction: on ground the speed drops by
 * max(speed, stop_speed) * friction * dt; in water by speed *
 * water_friction * level * dt. */
static void bsp_controller_friction(const bsp_controller_def *d, bsp_controller_state *st, float dt)
{
    float *v = st->velocity;
    float speed = st->on_ground ? sqrtf(v[0] * v[0] + v[1] * v[1])
                                : sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (speed < 1.0f) {
        v[0] = v[1] = 0.0f;
        if (!st->on_ground && st->water_level >= 2)
            v[2] = 0.0f;
        return;
    }
    float drop = 0.0f;
    if (st->on_ground && st->water_level <= 1)
        drop += (speed < d->stop_speed ? d->stop_speed : speed) * d->friction * dt;
    if (st->water_level >= 2)
        drop += speed * d->water_friction * (float)st->water_level * dt;
    float scale = speed - drop > 0.0f ? (speed - drop) / speed : 0.0f;
    v[0] *= scale;
    v[1] *= scale;
    if (!st->on_ground)
        v[2] *= scale;
}

/* SV_Accelerate: add speed along wishdir up to wishspeed, at most accel *
 * wishspeed * dt per frame. */
static void bsp_controller_accelerate(float v[3], const float dir[3], float wishspeed, float accel,
                                      float dt)
{
    float current = v[0] * dir[0] + v[1] * dir[1] + v[2] * dir[2];
    float add = wishspeed - current;
    if (add <= 0.0f)
        return;
    float step = accel * dt * wishspeed;
    if (step > add)
        step = add;
    for (int k = 0; k < 3; k++)
        v[k] += step * dir[k];
}

/* ---- the frame ------------------------------------------------------------------ */

static float bsp_controller_dist2(const float a[3], const float b[3])
{
    float dx = a[0] - b[0], dy = a[1] - b[1];
    return dx * dx + dy * dy;
}

/* PM_StepSlideMove: the plain slide, and when it was blocked on the ground
 * by something steep, the same slide from step_height higher, followed by
 * a sweep down; the step wins when it lands on walkable ground and went
 * farther. */
static bsp_world_move_result bsp_controller_slide(const bsp_controller_ctx *c,
                                                  bsp_controller_state *st, float dt, int *stepped)
{
    const bsp_controller_def *d = c->d;
    bsp_move_options mo = bsp_default_move_options();
    bsp_world_move_result plain =
        bsp_world_move(c->w, &c->shape, st->origin, st->velocity, dt, d->object_id, &mo);
    *stepped = 0;
    if (plain.move.status != BSP_OK || !st->on_ground || d->step_height <= 0.0f)
        return plain;
    int wall = 0;
    for (int i = 0; i < plain.num_contacts; i++)
        if (plain.contacts[i].plane.normal[2] < d->walkable_normal)
            wall = 1;
    if (!wall)
        return plain;
    float up[3] = {st->origin[0], st->origin[1], st->origin[2] + d->step_height};
    bsp_world_trace_result ut = bsp_controller_trace(c, st->origin, up);
    if (ut.trace.status != BSP_OK || ut.trace.start_solid || ut.trace.fraction <= 0.0f)
        return plain;
    float raised = ut.trace.end[2] - st->origin[2];
    float flat[3] = {st->velocity[0], st->velocity[1], 0.0f};
    bsp_world_move_result high =
        bsp_world_move(c->w, &c->shape, ut.trace.end, flat, dt, d->object_id, &mo);
    if (high.move.status != BSP_OK || high.move.start_solid)
        return plain;
    float down[3] = {high.move.end[0], high.move.end[1], high.move.end[2] - raised - BSP_SKIN_MAX};
    bsp_world_trace_result dt2 = bsp_controller_trace(c, high.move.end, down);
    if (dt2.trace.status != BSP_OK || dt2.trace.start_solid)
        return plain;
    if (dt2.hit == BSP_WORLD_HIT_NONE || dt2.trace.plane.normal[2] < d->walkable_normal)
        return plain;
    if (bsp_controller_dist2(high.move.end, st->origin) <=
        bsp_controller_dist2(plain.move.end, st->origin))
        return plain;
    memcpy(high.move.end, dt2.trace.end, sizeof high.move.end);
    high.move.velocity[2] = plain.move.velocity[2] > 0.0f ? 0.0f : plain.move.velocity[2];
    *stepped = 1;
    return high;
}

bsp_controller_result bsp_controller_step(const bsp_world *w, const bsp_controller_def *def,
                                          bsp_controller_state *state,
                                          const bsp_controller_input *in, float dt)
{
    bsp_controller_result r;
    memset(&r, 0, sizeof r);
    if (!w || !def || !state || !in) {
        r.status = BSP_ERR_ARGUMENT;
        return r;
    }
    /* worked on a copy: an error leaves the game's state as it was */
    bsp_controller_state work = *state, *st = &work;
    if (!bsp_controller_finite3(st->origin) || !bsp_controller_finite3(st->velocity) ||
        !bsp_controller_finite3(in->wish) || !isfinite(dt)) {
        r.status = BSP_ERR_NONFINITE;
        return r;
    }
    if (!(dt >= 0.0f) || dt > 1.0f) {
        r.status = BSP_ERR_RANGE;
        return r;
    }
    r.status = bsp_controller_check_def(def);
    if (r.status != BSP_OK)
        return r;
    bsp_controller_ctx c = {w, def, {{0, 0, 0}, {0, 0, 0}, 0.0f}};
    memcpy(c.shape.mins, def->mins, sizeof c.shape.mins);
    memcpy(c.shape.maxs, def->maxs, sizeof c.shape.maxs);
    bsp_world_trace_result probe = bsp_controller_trace(&c, st->origin, st->origin);
    if (probe.trace.status != BSP_OK) {
        r.status = probe.trace.status;
        return r;
    }
    static const float zero[3] = {0, 0, 0};
    const bsp_hull *ph = bsp_model_hull_for_box(w->model, 0, zero, zero);
    int point_hull = ph ? (int)(ph - w->model->hulls) : -1;

    int unstuck = bsp_controller_unstick(&c, st);
    r.unstuck = unstuck > 0;
    if (unstuck < 0) {
        /* nowhere to go: stay, as Quake does */
        r.stuck = 1;
        memset(st->velocity, 0, sizeof st->velocity);
        bsp_controller_water(w, point_hull, def, st);
        *state = work;
        return r;
    }
    bsp_controller_water(w, point_hull, def, st);
    bsp_controller_ground(&c, st);

    /* jump: once per press, from the ground; in deep water it swims up */
    int jump = in->jump && !st->jump_held;
    st->jump_held = in->jump != 0;
    if (in->jump && st->water_level >= 2) {
        st->velocity[2] = def->max_speed * def->swim_scale * 0.5f;
    } else if (jump && st->on_ground) {
        st->velocity[2] = def->jump_speed;
        st->on_ground = 0;
        r.jumped = 1;
    }

    bsp_controller_friction(def, st, dt);

    float wish[3] = {in->wish[0], in->wish[1], in->wish[2]};
    if (st->water_level < 2)
        wish[2] = 0.0f; /* walking and falling: the input is horizontal */
    float wishspeed = sqrtf(wish[0] * wish[0] + wish[1] * wish[1] + wish[2] * wish[2]);
    float dir[3] = {0, 0, 0};
    if (wishspeed > 0.0f)
        for (int k = 0; k < 3; k++)
            dir[k] = wish[k] / wishspeed;
    if (wishspeed > def->max_speed)
        wishspeed = def->max_speed;
    if (st->water_level >= 2) {
        /* PM_WaterMove: slower, and drifting down without input */
        if (wishspeed == 0.0f) {
            dir[2] = -1.0f;
            wishspeed = def->sink_speed;
        } else {
            wishspeed *= def->swim_scale;
        }
        bsp_controller_accelerate(st->velocity, dir, wishspeed, def->water_accelerate, dt);
    } else if (st->on_ground) {
        /* walking: along the ground plane, no speed into it */
        bsp_controller_along(dir, st->ground_plane.normal);
        float len = sqrtf(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
        if (len > 0.0f)
            for (int k = 0; k < 3; k++)
                dir[k] /= len;
        bsp_controller_accelerate(st->velocity, dir, wishspeed, def->accelerate, dt);
        bsp_controller_along(st->velocity, st->ground_plane.normal);
    } else {
        /* PM_AirMove: on a slope too steep to stand on, the input slides
         * along it, so that pushing into it does not climb it */
        if (st->ground_hit != BSP_WORLD_HIT_NONE) {
            bsp_controller_clip(dir, st->ground_plane.normal);
            float len = sqrtf(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
            if (len > 0.0f)
                for (int k = 0; k < 3; k++)
                    dir[k] /= len;
        }
        bsp_controller_accelerate(st->velocity, dir, wishspeed, def->air_accelerate, dt);
        st->velocity[2] -= def->gravity * dt;
    }

    bsp_world_move_result mv = bsp_controller_slide(&c, st, dt, &r.stepped);
    if (mv.move.status != BSP_OK) {
        r.status = mv.move.status;
        return r;
    }
    memcpy(st->origin, mv.move.end, sizeof st->origin);
    memcpy(st->velocity, mv.move.velocity, sizeof st->velocity);
    r.num_contacts = mv.num_contacts;
    memcpy(r.contacts, mv.contacts, sizeof r.contacts);

    bsp_controller_ground(&c, st);
    if (st->on_ground)
        bsp_controller_along(st->velocity, st->ground_plane.normal);
    bsp_controller_water(w, point_hull, def, st);
    *state = work;
    return r;
}
