/* record: runs the demo simulation and writes its playback file.
 *
 *   record [-o FILE] [--balls N] [--seconds S] [--seed N] [--radius R]
 *          [--level FILE.bsph]
 *
 * With no --level it uses the level embedded in the program (demo/level.map
 * compiled at build time). The ball radius must match a box hull of the
 * level: the embedded one has DEMO_BALL_RADIUS. */
#include "level.h"
#include "playback.h"
#include "sim.h"

#include "util.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

int main(int argc, char **argv)
{
    sim_options o = sim_default_options();
    const char *out = "demo/out/demo.bsplay", *level_path = NULL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int more = i + 1 < argc;
        if (!strcmp(a, "-o") && more)
            out = argv[++i];
        else if (!strcmp(a, "--balls") && more)
            o.num_balls = (uint32_t)strtoul(argv[++i], NULL, 10);
        else if (!strcmp(a, "--seconds") && more)
            o.seconds = strtof(argv[++i], NULL);
        else if (!strcmp(a, "--seed") && more)
            o.seed = strtoull(argv[++i], NULL, 10);
        else if (!strcmp(a, "--radius") && more)
            o.ball_radius = strtof(argv[++i], NULL);
        else if (!strcmp(a, "--level") && more)
            level_path = argv[++i];
        else {
            fprintf(stderr, "usage: record [-o FILE] [--balls N] [--seconds S] [--seed N] [--radius R] "
                            "[--level FILE.bsph]\n");
            return 2;
        }
    }
    bsp_error err;
    bsp_model *level = demo_level_load(level_path, &err);
    if (!level) {
        fprintf(stderr, "record: level: %s\n", err.message);
        return 1;
    }
    playback pb;
    double t0 = now();
    int st = sim_run(level, &o, &pb, &err);
    double t_sim = now() - t0;
    bsp_model_free(level);
    if (st != BSP_OK) {
        fprintf(stderr, "record: %s\n", err.message);
        return 1;
    }
    if (playback_save(&pb, out, &err) != BSP_OK) {
        fprintf(stderr, "record: %s\n", err.message);
        playback_free(&pb);
        return 1;
    }
    printf("record: %u balls, %u frames at %u Hz (%.1f s), %u contact events -> %s\n", pb.num_balls,
           pb.num_frames, pb.frame_rate, (double)pb.num_frames / pb.frame_rate, pb.num_events, out);
    printf("record: simulation took %.3f s\n", t_sim);
    playback_free(&pb);
    return 0;
}
