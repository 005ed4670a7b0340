/* Demo playback files: a recorded simulation, frame by frame.
 *
 * Layout (all fields little-endian, floats IEEE-754 binary32):
 *
 *   header, PLAYBACK_HEADER_SIZE bytes
 *     char     magic[8]       "BSPPLAY\0"
 *     uint32   version        PLAYBACK_VERSION
 *     uint32   header_size    PLAYBACK_HEADER_SIZE
 *     uint32   frame_rate     frames per second, 1..1000
 *     uint32   num_frames     0..PLAYBACK_MAX_FRAMES
 *     uint32   num_balls      1..PLAYBACK_MAX_BALLS
 *     uint32   num_movers     moving submodels, 0..PLAYBACK_MAX_MOVERS
 *     float    ball_radius    > 0, finite
 *     uint32   num_events     total over all frames
 *     uint32   checksum       FNV-1a 32 of every byte after the header
 *     uint32   reserved       0
 *   then per frame
 *     uint32   frame          its own index (0, 1, ...)
 *     uint32   num_events     contact events of this frame
 *     float    mover[num_movers][3]     submodel origins
 *     float    ball[num_balls][6]       position xyz, velocity xyz
 *     event    events[num_events]       int32 a, int32 b, float point[3], float speed
 *
 * Event b is another ball's index, or PLAYBACK_HIT_WORLD /
 * PLAYBACK_HIT_MOVER - mover. A file is accepted only when every byte
 * is accounted for: sizes, indices, finite numbers, checksum. */
#ifndef DEMO_PLAYBACK_H
#define DEMO_PLAYBACK_H

#include "bsphull.h"

#include <stddef.h>
#include <stdint.h>

#define PLAYBACK_VERSION 1u
#define PLAYBACK_HEADER_SIZE 48u
#define PLAYBACK_MAX_FRAMES (1u << 20)
#define PLAYBACK_MAX_BALLS 4096u
#define PLAYBACK_MAX_MOVERS 64u
#define PLAYBACK_MAX_EVENTS_PER_FRAME (1u << 20)
#define PLAYBACK_EVENT_SIZE 24u

#define PLAYBACK_HIT_WORLD (-1)
#define PLAYBACK_HIT_MOVER (-2) /* mover k is -2 - k */

typedef struct playback_event {
    int32_t a;      /* ball index */
    int32_t b;      /* other ball, or PLAYBACK_HIT_WORLD, or HIT_MOVER - k */
    float point[3]; /* contact point */
    float speed;    /* closing speed, units/s */
} playback_event;

typedef struct playback {
    uint32_t frame_rate;
    uint32_t num_frames;
    uint32_t num_balls;
    uint32_t num_movers;
    float ball_radius;
    float *balls;          /* [num_frames][num_balls][6]: pos xyz, vel xyz */
    float *movers;         /* [num_frames][num_movers][3] */
    uint32_t *first_event; /* [num_frames + 1]; events of frame f: first_event[f]..[f+1] */
    playback_event *events;
    uint32_t num_events;
    /* growth bookkeeping while recording */
    uint32_t cap_frames;
    uint32_t cap_events;
} playback;

/* An empty playback for recording; returns BSP_OK or an error status. */
int playback_init(playback *pb, uint32_t frame_rate, uint32_t num_balls,
                      uint32_t num_movers, float ball_radius, bsp_error *err);
/* Appends one frame: balls[num_balls*6], movers[num_movers*3] (NULL when
 * none), events[n]. */
int playback_append(playback *pb, const float *balls, const float *movers,
                        const playback_event *events, uint32_t n, bsp_error *err);
void playback_free(playback *pb);

/* Frame f's ball state (num_balls*6 floats) and mover origins. */
const float *playback_frame_balls(const playback *pb, uint32_t f);
const float *playback_frame_movers(const playback *pb, uint32_t f);

/* The file image in a fresh malloc'd buffer (free with free). */
int playback_encode(const playback *pb, unsigned char **out, size_t *size,
                        bsp_error *err);
/* Validates an image; on failure *pb is left empty (nothing to free). */
int playback_decode(const unsigned char *data, size_t size, playback *pb,
                        bsp_error *err);

/* Writes via a temporary file in the same directory and rename: on failure
 * no partial file is left and an existing file is untouched. */
int playback_save(const playback *pb, const char *path, bsp_error *err);
int playback_load(const char *path, playback *pb, bsp_error *err);

#endif
