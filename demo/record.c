/* record: runs the demo simulation and writes its playback file.
 *
 *   record [-o FILE] [--balls N] [--seconds S] [--seed N] [--radius R]
 *          [--map FILE]
 *
 * With no --map it uses the level embedded in the program. */
#include "level.h"
#include "playback.h"
#include "sim.h"

#include "mem.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double bsp_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

int main(int argc, char **argv)
{
    bsp_sim_options o = bsp_sim_default_options();
    const char *out = "demo/out/demo.bsplay", *map_path = NULL;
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
        else if (!strcmp(a, "--map") && more)
            map_path = argv[++i];
        else {
            fprintf(stderr, "usage: record [-o FILE] [--balls N] [--seconds S] [--seed N] [--radius R] "
                            "[--map FILE]\n");
            return 2;
        }
    }
    size_t len;
    char *owned = NULL;
    const char *text;
    if (map_path) {
        owned = bsp_demo_read_file(map_path, &len);
        if (!owned) {
            fprintf(stderr, "record: cannot read %s\n", map_path);
            return 1;
        }
        text = owned;
    } else {
        text = bsp_demo_level_text(&len);
    }
    bsp_error err;
    bsp_playback pb;
    double t0 = bsp_now();
    int st = bsp_sim_run(text, len, &o, &pb, &err);
    double t_sim = bsp_now() - t0;
    bsp_mem_free(owned);
    if (st != BSP_OK) {
        fprintf(stderr, "record: %s\n", err.message);
        return 1;
    }
    if (bsp_playback_save(&pb, out, &err) != BSP_OK) {
        fprintf(stderr, "record: %s\n", err.message);
        bsp_playback_free(&pb);
        return 1;
    }
    printf("record: %u balls, %u frames at %u Hz (%.1f s), %u contact events -> %s\n", pb.num_balls,
           pb.num_frames, pb.frame_rate, (double)pb.num_frames / pb.frame_rate, pb.num_events, out);
    printf("record: simulation took %.3f s (level compile included)\n", t_sim);
    bsp_playback_free(&pb);
    return 0;
}
