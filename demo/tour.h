/* The scripted walk of the demo video: a player box (Quake's player hull,
 * -16,-16,-24 .. 16,16,32) steered along waypoints through a level by the
 * library's controller (bsp_controller_step: Quake's walking, stepping,
 * swimming rules) against a bsp_world holding the doors as submodels.
 * Doors open as Quake's func_door does: one without a targetname when the
 * player touches the field around it, one with a targetname when a button
 * the player touches or a trigger it enters (bsp_world_touch) fires it.
 * The player fires a bullet (a point trace through bsp_world_trace) every
 * TOUR_FIRE_EVERY frames and, when the level has a hull for the ball's
 * box, throws a ball every TOUR_THROW_EVERY frames: balls move by
 * bsp_world_move with a bounce, off the level and the doors, and off each
 * other through the world's pairs. Every frame's move and its contacts
 * and every bullet are kept as sweeps, for drawing. Deterministic: the
 * same level and waypoints give the same frames, bit for bit. */
#ifndef DEMO_TOUR_H
#define DEMO_TOUR_H

#include "bsphull.h"

#include <stdint.h>

#define TOUR_MAX_SWEEPS 16   /* sweeps drawn per frame */
#define TOUR_MAX_WAYPOINTS 32
#define TOUR_MAX_DOORS 64
#define TOUR_SECONDS 20      /* length of the walk in the video */
#define TOUR_COMPARE_SECONDS 4 /* then the sloped edge (player --compare) */
#define TOUR_MAX_BALLS 24    /* balls in flight; the oldest is thrown again */
#define TOUR_BALL_RADIUS 6   /* the ball's box hull: -6,-6,-6 .. 6,6,6 */
#define TOUR_THROW_EVERY 40  /* frames between throws */
#define TOUR_FIRE_EVERY 15   /* frames between bullets */
#define TOUR_BULLET_RANGE 2048.0f

/* How a waypoint is walked (tour_waypoint.mode). */
#define TOUR_GO 0       /* to (x, y): done within 16 units */
#define TOUR_PUSH 1     /* towards (x, y) for `frames` frames (into a button, riding a lift) */
#define TOUR_SINK 2     /* no input for `frames` frames (sinking in water) */

typedef struct tour_waypoint {
    float x, y;
    int mode;           /* TOUR_* above */
    int frames;         /* for PUSH and SINK */
} tour_waypoint;

/* A func_door as the game moves it (doors.qc). */
typedef struct tour_door {
    int submodel;
    float open[3];      /* offset when fully open: movedir * (size along it - lip) */
    float travel;       /* |open| */
    float speed;        /* units/s, 100 unless the entity says */
    float state;        /* 0 closed .. 1 open; once fired it opens all the way and stays */
    int fired;
    const char *targetname;          /* NULL: opened by its touch field */
    float field_lo[3], field_hi[3];  /* the bounds grown by 60 60 8 (spawn_field) */
} tour_door;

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
    int bullet;             /* a bullet (a point trace from the eyes), not the player's move */
} tour_sweep;

typedef struct tour {
    const bsp_model *model;  /* not owned */
    bsp_world *world;        /* over the point hull: every hull sweeps through it */
    const bsp_hull *hull;    /* the player hull (drawn as the overlay) */
    bsp_controller_def def;  /* the player: Quake's defaults */
    bsp_controller_state player;
    float mins[3], maxs[3];  /* the player box */
    float pos[3], vel[3];    /* player.origin and player.velocity after the last step */
    float yaw;               /* facing, radians, for the camera and the bullets */
    int on_ground, water_level;
    int waypoint, num_waypoints, held; /* held: frames spent on a PUSH or SINK waypoint */
    tour_waypoint waypoints[TOUR_MAX_WAYPOINTS];
    float speed;             /* walking speed, units/s */
    int num_movers;          /* submodels 1..num_movers */
    float (*mover_origin)[3];/* this frame's origin of each */
    int num_doors;
    tour_door doors[TOUR_MAX_DOORS];
    int32_t touching[TOUR_MAX_DOORS]; /* triggers touched last frame */
    int num_touching;
    uint32_t triggers_entered;        /* entries so far */
    const bsp_hull *ball_hull; /* NULL: no balls */
    int num_balls;
    float balls[TOUR_MAX_BALLS][6]; /* position xyz, velocity xyz */
    uint32_t ball_door_bounces;     /* ball contacts with a door so far */
    int last_ball;                  /* the ball thrown last, -1 none */
    uint32_t last_throw;            /* its frame */
    uint32_t frame;
    uint32_t queries;        /* library queries of the last step */
    int num_sweeps;
    tour_sweep sweeps[TOUR_MAX_SWEEPS];
} tour;

/* A tour of level m (which needs the player hull) from start along
 * waypoints[n]. BSP_OK or an error status with err filled. */
int tour_init(tour *t, const bsp_model *m, const float start[3], const tour_waypoint *waypoints, int n,
              bsp_error *err);
void tour_free(tour *t);
/* One frame of dt seconds: doors, the player, balls, a bullet. */
int tour_step(tour *t, float dt);

/* The demo's path through E1M1 (tests/data/e1m1.map): from the player
 * start down the entrance ramp, up the west ledge's steps through a
 * trigger, through the sliding doors, onto the lift and down it by its
 * button, through the lower room into the pool, under the bridge to the
 * deep end, down to its bottom and up its six steps out of the water. */
extern const float tour_e1m1_start[3];
extern const tour_waypoint tour_e1m1_path[];
extern const int tour_e1m1_path_len;
/* A sweep of the player box past a sloped edge of E1M1 where the hull
 * compiled with axial bevels only (bsp_compile_options.axial_bevels_only)
 * stops the box 20.5 units short of the brush, in the air; the exact hull
 * lets it touch. Found by sweeping both hulls across that region. */
extern const float tour_e1m1_edge_start[3], tour_e1m1_edge_end[3];

#endif
