/* The demo simulation. Each step, in this order: doors move; each ball
 * falls, is moved by bsp_move against the ball hull (bounce with
 * restitution, ground friction) and stopped by the doors (through the
 * world's placed submodels); then all balls are inserted into the world
 * as points (FAQ 1.15) and every overlapping pair bounces. Everything
 * happens in a fixed order with a private generator, so a run is
 * deterministic. */
#include "sim.h"

#include "util.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define SIM_MAX_ZONES 16
#define SIM_EVENT_SPEED 40.0f /* slower contacts (resting) are not events */

sim_options sim_default_options(void)
{
    sim_options o;
    o.num_balls = 64;
    o.ball_radius = 10;
    o.seconds = 10;
    o.frame_rate = 60;
    o.gravity = 800;
    o.restitution = 0.55f;
    o.ball_restitution = 0.8f;
    o.friction = 0.6f;
    o.door_open_at = 2;
    o.door_open_time = 2;
    o.seed = 1;
    return o;
}

/* splitmix64: the same numbers on every machine */
static uint64_t sim_next(uint64_t *s)
{
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static float sim_uniform(uint64_t *s, float lo, float hi)
{
    double u = (double)(sim_next(s) >> 11) * (1.0 / 9007199254740992.0);
    return (float)(lo + (hi - lo) * u);
}

void sim_mover_origin(const bsp_model *m, int k, float t, const sim_options *opt, float out[3])
{
    float mins[3], maxs[3];
    out[0] = out[1] = out[2] = 0;
    if (bsp_model_submodel_bounds(m, k + 1, mins, maxs) != BSP_OK)
        return;
    float u = opt->door_open_time > 0 ? (t - opt->door_open_at) / opt->door_open_time : (float)(t >= opt->door_open_at);
    u = u < 0 ? 0 : u > 1 ? 1 : u;
    u = u * u * (3 - 2 * u); /* ease in and out */
    float travel = maxs[2] - mins[2] - 8;
    out[2] = travel > 0 ? travel * u : 0;
}

/* Where balls are dropped: "info_demo_drop" point entities (origin,
 * radius, share), else the whole level. */
typedef struct sim_zone {
    float centre[3];
    float radius;
    float share;
} sim_zone;

static int sim_zones(const bsp_model *m, sim_zone *zones)
{
    int n = 0;
    for (int e = bsp_entity_find(m, 0, "classname", "info_demo_drop"); e >= 0 && n < SIM_MAX_ZONES;
         e = bsp_entity_find(m, e + 1, "classname", "info_demo_drop")) {
        const char *org = bsp_entity_value(m, e, "origin");
        if (!org)
            continue;
        const char *rad = bsp_entity_value(m, e, "radius");
        const char *share = bsp_entity_value(m, e, "share");
        sim_zone z;
        char *end;
        z.centre[0] = strtof(org, &end);
        z.centre[1] = strtof(end, &end);
        z.centre[2] = strtof(end, &end);
        z.radius = rad ? strtof(rad, NULL) : 64;
        z.share = share ? strtof(share, NULL) : 1;
        if (isfinite(z.centre[0]) && isfinite(z.centre[1]) && isfinite(z.centre[2]) && isfinite(z.radius) &&
            z.radius > 0 && isfinite(z.share) && z.share > 0)
            zones[n++] = z;
    }
    if (n == 0) {
        float mins[3], maxs[3];
        bsp_model_submodel_bounds(m, 0, mins, maxs);
        for (int k = 0; k < 3; k++)
            zones[0].centre[k] = 0.5f * (mins[k] + maxs[k]);
        zones[0].centre[2] = mins[2] + 0.75f * (maxs[2] - mins[2]);
        zones[0].radius = 0.5f * fminf(maxs[0] - mins[0], maxs[1] - mins[1]) - 48;
        zones[0].share = 1;
        n = 1;
    }
    return n;
}

typedef struct sim {
    const sim_options *opt;
    const bsp_model *m;
    const bsp_hull *ball_hull, *point_hull;
    bsp_world *world;
    uint32_t n;
    int num_movers;
    float *state;     /* [n][6] */
    float *movers;    /* [num_movers][3] */
    float *movers_prev;
    playback_event *events;
    size_t num_events, cap_events;
    bsp_world_pair *pairs;
    size_t cap_pairs;
} sim;

static int sim_event(sim *s, int32_t a, int32_t b, const float p[3], float speed)
{
    if (demo_reserve((void **)&s->events, &s->cap_events, s->num_events + 1, sizeof *s->events) != 0)
        return BSP_ERR_NOMEM;
    playback_event *e = &s->events[s->num_events++];
    e->a = a;
    e->b = b;
    memcpy(e->point, p, sizeof e->point);
    e->speed = speed;
    return BSP_OK;
}

static int sim_place_balls(sim *s, const sim_zone *zones, int nz)
{
    const sim_options *o = s->opt;
    uint64_t rng = o->seed;
    float total = 0;
    for (int z = 0; z < nz; z++)
        total += zones[z].share;
    float r = o->ball_radius;
    for (uint32_t i = 0; i < s->n; i++) {
        /* zone by share: ball i takes the zone where (i + 0.5) / n falls */
        float u = ((float)i + 0.5f) / (float)s->n * total, acc = 0;
        int zi = 0;
        for (; zi < nz - 1; zi++) {
            acc += zones[zi].share;
            if (u < acc)
                break;
        }
        const sim_zone *z = &zones[zi];
        float *b = &s->state[i * 6];
        int placed = 0;
        for (int tries = 0; tries < 200 && !placed; tries++) {
            float a = sim_uniform(&rng, 0, 6.2831853f), d = z->radius * sqrtf(sim_uniform(&rng, 0, 1));
            b[0] = z->centre[0] + d * cosf(a);
            b[1] = z->centre[1] + d * sinf(a);
            b[2] = z->centre[2] + sim_uniform(&rng, -40, 40);
            if (bsp_point_contents(s->m, s->ball_hull, b) != BSP_CONTENTS_EMPTY)
                continue;
            placed = 1;
            for (uint32_t j = 0; j < i && placed; j++) {
                const float *c = &s->state[j * 6];
                float dx = b[0] - c[0], dy = b[1] - c[1], dz = b[2] - c[2];
                if (dx * dx + dy * dy + dz * dz < (2 * r + 2) * (2 * r + 2))
                    placed = 0;
            }
        }
        if (!placed) {
            /* stack it straight above the zone's centre, which is free */
            b[0] = z->centre[0];
            b[1] = z->centre[1];
            b[2] = z->centre[2] + (2 * r + 2) * (float)i;
        }
        b[3] = sim_uniform(&rng, -60, 60);
        b[4] = sim_uniform(&rng, -60, 60);
        b[5] = sim_uniform(&rng, -20, 20);
    }
    return BSP_OK;
}

/* Moves a ball by delta through the ball hull, stopping at walls. */
static void sim_nudge(const sim *s, float *b, const float delta[3])
{
    float to[3] = {b[0] + delta[0], b[1] + delta[1], b[2] + delta[2]};
    bsp_trace t = bsp_trace_line(s->m, s->ball_hull, b, to);
    if (t.status == BSP_OK && !t.start_solid)
        memcpy(b, t.end, 3 * sizeof(float));
}

static int sim_step_ball(sim *s, uint32_t i, float t, float dt, const bsp_move_options *mo)
{
    const sim_options *o = s->opt;
    float *b = &s->state[i * 6];
    float *v = b + 3;
    float r = o->ball_radius;
    int st = BSP_OK;

    /* a door that rose into the ball carries it */
    if (s->num_movers > 0 && bsp_world_point_contents(s->world, b) == BSP_CONTENTS_SOLID &&
        bsp_point_contents(s->m, s->ball_hull, b) != BSP_CONTENTS_SOLID) {
        for (int k = 0; k < s->num_movers; k++) {
            float dz = s->movers[k * 3 + 2] - s->movers_prev[k * 3 + 2];
            if (dz > 0) {
                const float up[3] = {0, 0, dz + 0.05f};
                sim_nudge(s, b, up);
                if (v[2] < dz / dt)
                    v[2] = dz / dt;
            }
        }
    }

    v[2] -= o->gravity * dt;
    if (bsp_point_contents(s->m, s->point_hull, b) == BSP_CONTENTS_WATER) {
        /* water: drag and buoyancy */
        float k = 1 - 2.5f * dt;
        v[0] *= k, v[1] *= k, v[2] *= k;
        v[2] += 0.85f * o->gravity * dt;
    }
    float vin[3] = {v[0], v[1], v[2]};
    bsp_move_result mr = bsp_move(s->m, s->ball_hull, b, v, dt, mo);
    if (mr.status != BSP_OK || mr.start_solid) {
        v[0] = v[1] = v[2] = 0;
        return BSP_OK;
    }
    float end[3] = {mr.end[0], mr.end[1], mr.end[2]};
    float nv[3] = {mr.velocity[0], mr.velocity[1], mr.velocity[2]};
    int ground = 0;
    for (int p = 0; p < mr.num_planes; p++)
        ground |= mr.planes[p].normal[2] > 0.7f;
    if (mr.num_planes > 0) {
        const float *n = mr.planes[0].normal;
        float speed = -(vin[0] * n[0] + vin[1] * n[1] + vin[2] * n[2]);
        if (speed > SIM_EVENT_SPEED) {
            float p[3] = {end[0] - n[0] * r, end[1] - n[1] * r, end[2] - n[2] * r};
            st = sim_event(s, (int32_t)i, PLAYBACK_HIT_WORLD, p, speed);
        }
    }
    if (s->num_movers > 0) {
        bsp_world_trace_result wt = bsp_world_trace(s->world, b, end, 0, BSP_WORLD_NO_ID);
        if (wt.trace.status == BSP_OK && wt.hit == BSP_WORLD_HIT_SUBMODEL && !wt.trace.start_solid) {
            const float *n = wt.trace.plane.normal;
            memcpy(end, wt.trace.end, sizeof end);
            float vn = nv[0] * n[0] + nv[1] * n[1] + nv[2] * n[2];
            if (vn < 0) {
                for (int k = 0; k < 3; k++)
                    nv[k] -= (1 + o->restitution) * vn * n[k];
                if (-vn > SIM_EVENT_SPEED && st == BSP_OK) {
                    float p[3] = {end[0] - n[0] * r, end[1] - n[1] * r, end[2] - n[2] * r};
                    st = sim_event(s, (int32_t)i, PLAYBACK_HIT_MOVER - (wt.submodel - 1), p, -vn);
                }
            }
            ground |= n[2] > 0.7f;
        }
    }
    if (ground) {
        float k = 1 - o->friction * dt;
        nv[0] *= k;
        nv[1] *= k;
    }
    (void)t;
    memcpy(b, end, sizeof end);
    memcpy(v, nv, sizeof nv);
    return st;
}

/* Bounces every overlapping pair, in the world's (deterministic) order. */
static int sim_collide_balls(sim *s)
{
    const sim_options *o = s->opt;
    float r = o->ball_radius;
    for (uint32_t i = 0; i < s->n; i++) {
        int st = bsp_world_insert(s->world, i, &s->state[i * 6], r);
        if (st != BSP_OK)
            return st;
    }
    bsp_world_count c = bsp_world_pairs(s->world, s->pairs, s->cap_pairs);
    if (c.status != BSP_OK)
        return c.status;
    if (c.total > s->cap_pairs) {
        size_t cap = s->cap_pairs;
        if (demo_reserve((void **)&s->pairs, &cap, c.total, sizeof *s->pairs) != 0)
            return BSP_ERR_NOMEM;
        s->cap_pairs = cap;
        c = bsp_world_pairs(s->world, s->pairs, s->cap_pairs);
        if (c.status != BSP_OK)
            return c.status;
    }
    for (size_t k = 0; k < c.written; k++) {
        uint32_t ia = s->pairs[k].a, ib = s->pairs[k].b;
        if (ia >= s->n || ib >= s->n)
            continue;
        float *a = &s->state[ia * 6], *b = &s->state[ib * 6];
        float d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        float dist = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (dist >= 2 * r)
            continue;
        float n[3];
        if (dist > 1e-4f) {
            n[0] = d[0] / dist, n[1] = d[1] / dist, n[2] = d[2] / dist;
        } else {
            n[0] = 0, n[1] = 0, n[2] = 1;
        }
        float vn = (b[3] - a[3]) * n[0] + (b[4] - a[4]) * n[1] + (b[5] - a[5]) * n[2];
        if (vn < 0) {
            float j = -(1 + o->ball_restitution) * vn * 0.5f;
            for (int q = 0; q < 3; q++) {
                a[3 + q] -= j * n[q];
                b[3 + q] += j * n[q];
            }
            if (-vn > SIM_EVENT_SPEED) {
                float p[3] = {0.5f * (a[0] + b[0]), 0.5f * (a[1] + b[1]), 0.5f * (a[2] + b[2])};
                int st = sim_event(s, (int32_t)ia, (int32_t)ib, p, -vn);
                if (st != BSP_OK)
                    return st;
            }
        }
        /* push apart, each half way, never into a wall */
        float half = 0.5f * (2 * r - dist) + 0.01f;
        float da[3] = {-n[0] * half, -n[1] * half, -n[2] * half}, db[3] = {n[0] * half, n[1] * half, n[2] * half};
        sim_nudge(s, a, da);
        sim_nudge(s, b, db);
    }
    return BSP_OK;
}

int sim_run(const bsp_model *m, const sim_options *opt, playback *out, bsp_error *err)
{
    sim_options def = sim_default_options();
    const sim_options *o = opt ? opt : &def;
    if (!out || !m)
        return demo_fail(err, BSP_ERR_ARGUMENT, "sim: NULL level or playback");
    memset(out, 0, sizeof *out);
    if (o->num_balls < 1 || o->num_balls > PLAYBACK_MAX_BALLS || !(o->ball_radius > 0) ||
        !(o->seconds >= 0) || o->seconds > 3600 || o->frame_rate < 1 || o->frame_rate > 1000)
        return demo_fail(err, BSP_ERR_RANGE, "sim: options out of range (balls 1..%u, radius > 0, "
                                               "seconds 0..3600, frame rate 1..1000)",
                        PLAYBACK_MAX_BALLS);
    sim s;
    memset(&s, 0, sizeof s);
    s.opt = o;
    s.n = o->num_balls;
    s.m = m;
    int st = BSP_OK;
    bsp_model_info info = bsp_model_get_info(s.m);
    s.num_movers = info.num_submodels - 1;
    if (s.num_movers > (int)PLAYBACK_MAX_MOVERS) {
        st = demo_fail(err, BSP_ERR_RANGE, "sim: %d brush entities, at most %u", s.num_movers,
                      PLAYBACK_MAX_MOVERS);
        goto done;
    }
    const float r = o->ball_radius, bmins[3] = {-r, -r, -r}, bmaxs[3] = {r, r, r}, zero[3] = {0, 0, 0};
    s.point_hull = bsp_model_hull_for_box(s.m, 0, zero, zero);
    s.ball_hull = bsp_model_hull_for_box(s.m, 0, bmins, bmaxs);
    if (!s.point_hull || !s.ball_hull) {
        st = demo_fail(err, BSP_ERR_NO_HULL,
                       "sim: the level has no %s hull; compile it with --hull %g,%g,%g:%g,%g,%g",
                       s.point_hull ? "ball" : "point", (double)-r, (double)-r, (double)-r, (double)r, (double)r,
                       (double)r);
        goto done;
    }
    s.world = bsp_world_create(s.m, s.ball_hull, err);
    s.state = calloc((size_t)s.n * 6, sizeof(float));
    s.movers = calloc((size_t)s.num_movers * 3 + 1, sizeof(float));
    s.movers_prev = calloc((size_t)s.num_movers * 3 + 1, sizeof(float));
    if (!s.world) {
        st = err ? err->status : BSP_ERR_NOMEM;
        goto done;
    }
    if (!s.state || !s.movers || !s.movers_prev) {
        st = demo_fail(err, BSP_ERR_NOMEM, "sim: out of memory");
        goto done;
    }
    sim_zone zones[SIM_MAX_ZONES];
    int nz = sim_zones(s.m, zones);
    sim_place_balls(&s, zones, nz);
    st = playback_init(out, o->frame_rate, s.n, (uint32_t)s.num_movers, o->ball_radius, err);
    if (st != BSP_OK)
        goto done;

    bsp_move_options mo = bsp_default_move_options();
    mo.restitution = o->restitution;
    float dt = 1.0f / (float)o->frame_rate;
    uint32_t frames = (uint32_t)lroundf(o->seconds * (float)o->frame_rate);
    for (int k = 0; k < s.num_movers; k++)
        sim_mover_origin(s.m, k, 0, o, &s.movers[k * 3]);
    /* frame 0 is the drop itself */
    st = playback_append(out, s.state, s.movers, NULL, 0, err);
    for (uint32_t f = 1; f < frames && st == BSP_OK; f++) {
        float t = (float)f * dt;
        memcpy(s.movers_prev, s.movers, (size_t)s.num_movers * 3 * sizeof(float));
        bsp_world_begin_frame(s.world);
        for (int k = 0; k < s.num_movers && st == BSP_OK; k++) {
            sim_mover_origin(s.m, k, t, o, &s.movers[k * 3]);
            st = bsp_world_set_submodel(s.world, k + 1, &s.movers[k * 3]);
        }
        s.num_events = 0;
        for (uint32_t i = 0; i < s.n && st == BSP_OK; i++)
            st = sim_step_ball(&s, i, t, dt, &mo);
        if (st == BSP_OK)
            st = sim_collide_balls(&s);
        if (st == BSP_OK)
            st = playback_append(out, s.state, s.movers, s.events, (uint32_t)s.num_events, err);
        else
            demo_fail(err, st, "sim: step %u failed (%s)", f, demo_status_name(st));
    }
done:
    if (st != BSP_OK)
        playback_free(out);
    bsp_world_free(s.world);
    free(s.state);
    free(s.movers);
    free(s.movers_prev);
    free(s.events);
    free(s.pairs);
    return st;
}
