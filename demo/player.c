/* player: renders a playback file offscreen with OSMesa into PNG frames,
 * a contact sheet and, when ffmpeg is installed, an MP4.
 *
 *   player PLAYBACK [-o DIR] [--zbuffer] [--size WxH] [--every N]
 *          [--frames N] [--level FILE.bsph] [--no-video]
 */
#include "image.h"
#include "level.h"
#include "offscreen.h"
#include "playback.h"
#include "render.h"
#include "scene.h"

#include "util.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#define SHEET_COLS 4
#define SHEET_ROWS 3

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void usage(void)
{
    fprintf(stderr, "usage: player PLAYBACK [-o DIR] [--zbuffer] [--size WxH] [--every N] [--frames N]\n"
                    "              [--level FILE.bsph] [--no-video]\n");
}

static int have_ffmpeg(void)
{
    return system("command -v ffmpeg >/dev/null 2>&1") == 0;
}

int main(int argc, char **argv)
{
    const char *in = NULL, *outdir = "demo/out", *level_path = NULL;
    int zbuffer = 0, width = 480, height = 270, every = 1, video = 1;
    long max_frames = -1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "-o") && i + 1 < argc)
            outdir = argv[++i];
        else if (!strcmp(a, "--zbuffer"))
            zbuffer = 1;
        else if (!strcmp(a, "--no-video"))
            video = 0;
        else if (!strcmp(a, "--size") && i + 1 < argc) {
            if (sscanf(argv[++i], "%dx%d", &width, &height) != 2 || width < 16 || height < 16 || width > 4096 ||
                height > 4096) {
                fprintf(stderr, "player: --size wants WxH, 16..4096 each\n");
                return 2;
            }
        } else if (!strcmp(a, "--every") && i + 1 < argc) {
            every = atoi(argv[++i]);
            if (every < 1) {
                fprintf(stderr, "player: --every wants a positive number\n");
                return 2;
            }
        } else if (!strcmp(a, "--frames") && i + 1 < argc)
            max_frames = atol(argv[++i]);
        else if (!strcmp(a, "--level") && i + 1 < argc)
            level_path = argv[++i];
        else if (a[0] != '-' && !in)
            in = a;
        else {
            usage();
            return 2;
        }
    }
    if (!in) {
        usage();
        return 2;
    }
    bsp_error err;
    playback pb;
    if (playback_load(in, &pb, &err) != BSP_OK) {
        fprintf(stderr, "player: %s\n", err.message);
        return 1;
    }
    bsp_model *level = demo_level_load(level_path, &err);
    if (!level) {
        fprintf(stderr, "player: level: %s\n", err.message);
        playback_free(&pb);
        return 1;
    }
    int rc = 1;
    double t0 = now();
    scene sc;
    offscreen *os = NULL;
    image sheet = {0, 0, NULL};
    unsigned char *rgb = NULL;
    if (scene_init(&sc, level, &err) != BSP_OK) {
        fprintf(stderr, "player: level: %s\n", err.message);
        goto done_pb;
    }
    if ((uint32_t)sc.num_movers != pb.num_movers) {
        fprintf(stderr, "player: the playback has %u movers, the level %d: wrong level?\n", pb.num_movers,
                sc.num_movers);
        goto done;
    }
    os = offscreen_create(width, height, &err);
    if (!os) {
        fprintf(stderr, "player: %s\n", err.message);
        goto done;
    }
    mkdir(outdir, 0777);
    rgb = malloc((size_t)width * height * 3);
    int tw = width / 2, th = height / 2;
    if (!rgb || image_alloc(&sheet, tw * SHEET_COLS, th * SHEET_ROWS, &err) != BSP_OK) {
        fprintf(stderr, "player: out of memory\n");
        goto done;
    }
    double t_setup = now() - t0;
    uint32_t frames = pb.num_frames;
    if (max_frames >= 0 && (uint32_t)max_frames < frames)
        frames = (uint32_t)max_frames;
    uint32_t written = 0, nsheet = SHEET_COLS * SHEET_ROWS;
    size_t faces = 0;
    char path[4096];
    double t1 = now();
    for (uint32_t f = 0; f < frames; f += (uint32_t)every) {
        float t = (float)f / (float)pb.frame_rate;
        camera cam = scene_camera(&sc, t, width, height);
        if (scene_draw(&sc, &cam, playback_frame_balls(&pb, f), pb.num_balls, pb.ball_radius,
                           playback_frame_movers(&pb, f), zbuffer) != BSP_OK) {
            fprintf(stderr, "player: frame %u could not be drawn\n", f);
            goto done;
        }
        faces += sc.faces_drawn;
        render_read_rgb(width, height, rgb);
        snprintf(path, sizeof path, "%s/frame_%04u.png", outdir, written);
        if (png_write(path, rgb, width, height, 3, &err) != BSP_OK) {
            fprintf(stderr, "player: %s\n", err.message);
            goto done;
        }
        /* the sheet shows frames evenly spread over the playback */
        uint32_t count = (frames + (uint32_t)every - 1) / (uint32_t)every;
        uint32_t slots = count < nsheet ? count : nsheet;
        for (uint32_t k = 0; k < slots; k++) {
            uint32_t want = slots > 1 ? (uint32_t)((uint64_t)k * (count - 1) / (slots - 1)) : 0;
            if (want == written)
                image_blit_scaled(&sheet, (int)(k % SHEET_COLS) * tw, (int)(k / SHEET_COLS) * th, tw,
                                      th, rgb, width, height);
        }
        written++;
    }
    double t_render = now() - t1;
    snprintf(path, sizeof path, "%s/contact_sheet.png", outdir);
    if (png_write(path, sheet.rgb, sheet.width, sheet.height, 6, &err) != BSP_OK) {
        fprintf(stderr, "player: %s\n", err.message);
        goto done;
    }
    printf("player: %u frames of %dx%d (%s) in %s/frame_NNNN.png, contact sheet %s\n", written, width, height,
           zbuffer ? "z-buffer" : "BSP back-to-front order, no depth test", outdir, path);
    printf("player: level setup %.2f s, rendering %.2f s (%.1f ms per frame, %.0f faces drawn per frame)\n",
           t_setup, t_render, written ? 1000 * t_render / written : 0.0, written ? (double)faces / written : 0.0);
    if (video && written > 1) {
        if (have_ffmpeg()) {
            char cmd[8192];
            double t2 = now();
            snprintf(cmd, sizeof cmd,
                     "ffmpeg -loglevel error -y -framerate %u -i '%s/frame_%%04d.png' -c:v libx264 "
                     "-pix_fmt yuv420p '%s/demo.mp4'",
                     pb.frame_rate / (uint32_t)every ? pb.frame_rate / (uint32_t)every : 1, outdir, outdir);
            if (system(cmd) == 0)
                printf("player: video %s/demo.mp4 (%.2f s)\n", outdir, now() - t2);
            else
                printf("player: ffmpeg failed; the PNG frames are there\n");
        } else {
            printf("player: ffmpeg is not installed, so no demo.mp4 (apt-get install ffmpeg); "
                   "the PNG frames are there\n");
        }
    }
    rc = 0;
done:
    free(rgb);
    image_free(&sheet);
    offscreen_free(os);
    scene_free(&sc);
done_pb:
    playback_free(&pb);
    bsp_model_free(level);
    return rc;
}
