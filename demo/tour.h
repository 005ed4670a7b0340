/* The scripted walk of the demo video: a player box (Quake's player hull,
 * -16,-16,-24 .. 16,16,32) steered along waypoints through a level, moved
 * each frame by box sweeps through a bsp_world (the static hull, the doors
 * placed as submodels), sliding along what it hits and stepping up stairs
 * as Quake's SV_WalkMove / PM_StepSlideMove do; doors slide open when the
 * player comes near, as func_door does. Every sweep of a frame is kept
 * with what it hit, for drawing. Deterministic: the same level and
 * waypoints give the same frames, bit for bit. When the level has a hull
 * for the ball's box, the player throws a ball ahead every
 * TOUR_THROW_EVERY frames: moved by bsp_move against that hull with a
 * bounce, off each other through the world's pairs, and in the world as
 * objects, so the player's sweeps can hit them. */
#ifndef DEMO_TOUR_H
#define DEMO_TOUR_H

#include "bsphull.h"

#include <stdint.h>

#define TOUR_MAX_SWEEPS 16   /* sweeps drawn per frame */
#define TOUR_MAX_WAYPOINTS 32
#define TOUR_STEP_HEIGHT 18  /* Quake's STEPSIZE */
#define TOUR_SECONDS 20      /* length of the walk in the video */
#define TOUR_COMPARE_SECONDS 4 /* then the sloped edge (player --compare) */
#define TOUR_MAX_BALLS 24    /* balls in flight; the oldest is thrown again */
#define TOUR_BALL_RADIUS 6   /* the ball's box hull: -6,-6,-6 .. 6,6,6 */
#define TOUR_THROW_EVERY 40  /* frames between throws */

/* What a sweep hit (its colour in the video). */
#define TOUR_HIT_NONE 0
#define TOUR_HIT_LEVEL 1
#define TOUR_HIT_DOOR 2
#define TOUR_HIT_OBJECT 3

typedef struct tour_sweep {
    float start[3], end[3]; /* the box's origin */
    int hit;                /* TOUR_HIT_* */
    float normal[3];        /* plane hit, out of what was hit (zero if none) */
    float contact[3];       /* where the box touched: its corner or face centre on the hit side */
} tour_sweep;

typedef struct tour {
    const bsp_model *model;  /* not owned */
    bsp_world *world;        /* over the player hull */
    const bsp_hull *hull;
    float mins[3], maxs[3];  /* the player box */
    float pos[3], vel[3];
    float yaw;               /* facing, radians, for the camera */
    int on_ground;
    int waypoint, num_waypoints;
    float waypoints[TOUR_MAX_WAYPOINTS][3];
    float speed;             /* walking speed, units/s (Quake's 320) */
    int num_movers;          /* submodels 1..num_movers */
    float (*mover_origin)[3];/* this frame's origin of each */
    float (*mover_open)[3];  /* fully open offset of each door (zero: not a door) */
    float *mover_state;      /* 0 closed .. 1 open */
    const bsp_hull *ball_hull; /* NULL: no balls */
    int num_balls;
    float balls[TOUR_MAX_BALLS][6]; /* position xyz, velocity xyz */
    uint32_t frame;
    uint32_t queries;        /* sweeps and point tests of the last step */
    int num_sweeps;
    tour_sweep sweeps[TOUR_MAX_SWEEPS];
} tour;

/* A tour of level m (which needs the player hull) from start along
 * waypoints[n][3]. BSP_OK or an error status with err filled. */
int tour_init(tour *t, const bsp_model *m, const float start[3], const float (*waypoints)[3], int n,
              bsp_error *err);
void tour_free(tour *t);
/* One frame of dt seconds: doors, then the player's move. */
int tour_step(tour *t, float dt);

/* The demo's path through E1M1 (tests/data/e1m1.map): from the player
 * start through the first door and down the stairs. */
extern const float tour_e1m1_start[3];
extern const float tour_e1m1_path[][3];
extern const int tour_e1m1_path_len;
/* A sweep of the player box past a sloped edge of E1M1 where the hull
 * compiled with axial bevels only (bsp_compile_options.axial_bevels_only)
 * stops the box 20.5 units short of the brush, in the air; the exact hull
 * lets it touch. Found by sweeping both hulls across that region. */
extern const float tour_e1m1_edge_start[3], tour_e1m1_edge_end[3];

#endif
