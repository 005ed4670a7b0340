/* The demo's simulation: balls dropped into a level, moved by bsp_move
 * against the ball hull at a fixed step, bouncing off each other through
 * the world's pairs, with the level's brush entities (doors) rising over
 * time as moving submodels. Deterministic: the same options and level
 * give the same playback, byte for byte. */
#ifndef DEMO_SIM_H
#define DEMO_SIM_H

#include "bsphull.h"
#include "playback.h"

#include <stddef.h>
#include <stdint.h>

typedef struct sim_options {
    uint32_t num_balls;      /* 64 */
    float ball_radius;       /* 10 units */
    float seconds;           /* 10 */
    uint32_t frame_rate;     /* 60 steps (and frames) per second */
    float gravity;           /* 800 units/s^2, Quake's sv_gravity */
    float restitution;       /* bounce off walls, 0.55 */
    float ball_restitution;  /* bounce off each other, 0.8 */
    float friction;          /* fraction of ground speed lost per second, 0.6 */
    float door_open_at;      /* seconds until the doors start to rise, 2 */
    float door_open_time;    /* seconds the rise takes, 2 */
    uint64_t seed;           /* drop positions */
} sim_options;

sim_options sim_default_options(void);

/* Runs the simulation in level m (which needs a point hull and a hull for
 * the ball's box, [-radius, radius] on each axis) and records every step
 * into *out (initialised here; free with playback_free). Balls drop
 * around the level's info_demo_drop entities (origin, radius, share). */
int sim_run(const bsp_model *m, const sim_options *opt, playback *out, bsp_error *err);

/* Origin of mover k (submodel k + 1) at time t: rises by the submodel's
 * height less 8 units (Quake's default lip) between door_open_at and
 * door_open_at + door_open_time. */
void sim_mover_origin(const bsp_model *m, int k, float t, const sim_options *opt, float out[3]);

#endif
