/* player: renders a playback file offscreen with OSMesa into an MP4
 * (H.264, the frames piped raw into ffmpeg), a contact sheet and, with
 * --png, one PNG per frame.
 *
 *   player PLAYBACK [-o DIR] [--zbuffer] [--size WxH] [--every N]
 *          [--frames N] [--level FILE.bsph] [--png] [--no-video]
 *   player --tour --level E1M1.bsph [--compare AXIAL.bsph] [-o DIR] [--frames N] [--no-timing] ...
 *
 * --tour renders the scripted walk of tour.h instead of a playback: the
 * player box along its path, its sweeps and hits, a text line with the
 * frame, the queries of the frame and the microseconds they took
 * (--no-timing prints none, for frames that are the same bytes run to
 * run). --compare adds TOUR_COMPARE_SECONDS at a sloped edge: the level
 * compiled with axial bevels only against the exact hull.
 * The default is 1280x720 at the playback's frame rate (60). Without
 * ffmpeg it says so and writes the sheet (and PNGs when asked) alone.
 */
#include "image.h"
#include "level.h"
#include "offscreen.h"
#include "playback.h"
#include "render.h"
#include "scene.h"
#include "tour.h"
#include "tourview.h"

#include "util.h"

#include <signal.h>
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
                    "              [--level FILE.bsph] [--png] [--no-video]\n"
                    "       player --tour --level FILE.bsph [--compare AXIAL.bsph] [-o DIR] [--frames N] [--no-timing] [...]\n");
}

static int have_ffmpeg(void)
{
    return system("command -v ffmpeg >/dev/null 2>&1") == 0;
}

/* ffmpeg reading raw RGB frames on its stdin and writing H.264 in an MP4
 * (yuv420p, which every player decodes); it writes to a temporary name
 * that the caller renames once ffmpeg has succeeded, so that a failed
 * run never leaves a partial demo.mp4. NULL when it cannot start. */
static FILE *video_open(const char *tmp, int width, int height, unsigned fps)
{
    char cmd[8192];
    int n = snprintf(cmd, sizeof cmd,
                     "ffmpeg -loglevel error -y -f rawvideo -pix_fmt rgb24 -s %dx%d -framerate %u -i - "
                     "-c:v libx264 -preset medium -crf 20 -pix_fmt yuv420p -movflags +faststart -f mp4 '%s'",
                     width, height, fps, tmp);
    if (n < 0 || (size_t)n >= sizeof cmd || strchr(tmp, '\''))
        return NULL;
    return popen(cmd, "w");
}

int main(int argc, char **argv)
{
    const char *in = NULL, *outdir = "demo/out", *level_path = NULL, *compare_path = NULL;
    int zbuffer = 0, width = 1280, height = 720, every = 1, video = 1, png = 0, tour_mode = 0, timing = 1;
    long max_frames = -1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "-o") && i + 1 < argc)
            outdir = argv[++i];
        else if (!strcmp(a, "--zbuffer"))
            zbuffer = 1;
        else if (!strcmp(a, "--no-video"))
            video = 0;
        else if (!strcmp(a, "--png"))
            png = 1;
        else if (!strcmp(a, "--tour"))
            tour_mode = 1;
        else if (!strcmp(a, "--no-timing"))
            timing = 0;
        else if (!strcmp(a, "--compare") && i + 1 < argc)
            compare_path = argv[++i];
        else if (!strcmp(a, "--size") && i + 1 < argc) {
            if (sscanf(argv[++i], "%dx%d", &width, &height) != 2 || width < 16 || height < 16 || width > 4096 ||
                height > 4096 || width % 2 || height % 2) {
                /* even: H.264 in yuv420p halves both */
                fprintf(stderr, "player: --size wants WxH, even numbers 16..4096\n");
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
    if (!in && !tour_mode) {
        usage();
        return 2;
    }
    bsp_error err;
    playback pb;
    memset(&pb, 0, sizeof pb);
    bsp_model *axial = NULL;
    if (tour_mode) {
        pb.frame_rate = 60;
        pb.num_frames = TOUR_SECONDS * 60;
        if (compare_path) {
            if (!(axial = bsp_model_load(compare_path, &err))) {
                fprintf(stderr, "player: --compare: %s\n", err.message);
                return 1;
            }
            pb.num_frames += TOUR_COMPARE_SECONDS * 60;
        }
    } else if (playback_load(in, &pb, &err) != BSP_OK) {
        fprintf(stderr, "player: %s\n", err.message);
        return 1;
    }
    bsp_model *level = demo_level_load(level_path, &err);
    if (!level) {
        fprintf(stderr, "player: level: %s\n", err.message);
        playback_free(&pb);
        bsp_model_free(axial);
        return 1;
    }
    int rc = 1;
    FILE *enc = NULL;
    /* a dead ffmpeg shows as a short write, not as a signal */
    signal(SIGPIPE, SIG_IGN);
    double t0 = now();
    scene sc;
    offscreen *os = NULL;
    image sheet = {0, 0, NULL};
    unsigned char *rgb = NULL;
    tour tr;
    static tourview tv;
    memset(&tr, 0, sizeof tr);
    if (scene_init(&sc, level, &err) != BSP_OK) {
        fprintf(stderr, "player: level: %s\n", err.message);
        goto done_pb;
    }
    if (tour_mode) {
        if (tour_init(&tr, level, tour_e1m1_start, tour_e1m1_path, tour_e1m1_path_len, &err) != BSP_OK) {
            fprintf(stderr, "player: tour: %s\n", err.message);
            goto done;
        }
        pb.num_movers = (uint32_t)sc.num_movers;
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
    uint32_t count = (frames + (uint32_t)every - 1) / (uint32_t)every;
    unsigned fps = pb.frame_rate / (uint32_t)every ? pb.frame_rate / (uint32_t)every : 1;
    size_t faces = 0;
    char path[4096], video_tmp[4096], video_path[4096];
    snprintf(video_path, sizeof video_path, "%s/demo.mp4", outdir);
    snprintf(video_tmp, sizeof video_tmp, "%s/demo.mp4.tmp", outdir);
    if (video && count > 0) {
        if (!have_ffmpeg())
            printf("player: ffmpeg is not installed, so no demo.mp4 (apt-get install ffmpeg, or make deps-demo)\n");
        else if (!(enc = video_open(video_tmp, width, height, fps))) {
            fprintf(stderr, "player: cannot start ffmpeg for %s\n", video_path);
            goto done;
        }
    }
    double t1 = now();
    for (uint32_t f = 0; f < frames; f += (uint32_t)every) {
        float t = (float)f / (float)pb.frame_rate;
        int drawn;
        if (tour_mode && f >= TOUR_SECONDS * 60) {
            /* the comparison at the sloped edge: a second of sweep, then held */
            float u = (float)(f - TOUR_SECONDS * 60) / (float)pb.frame_rate;
            drawn = tourview_compare_draw(&sc, level, axial, tour_e1m1_edge_start, tour_e1m1_edge_end, u / 1.5f,
                                          zbuffer, width, height, f);
        } else if (tour_mode) {
            double us = 0;
            uint32_t queries = 0;
            while (tr.frame <= f) {
                double q0 = now();
                if (tour_step(&tr, 1.0f / (float)pb.frame_rate) != BSP_OK) {
                    fprintf(stderr, "player: tour step %u failed\n", tr.frame);
                    goto done;
                }
                us = (now() - q0) * 1e6;
                queries = tr.queries;
                tourview_add(&tv, &tr);
            }
            char text[128];
            if (timing)
                snprintf(text, sizeof text, "FRAME %u  QUERIES %u  %.1f US", f, queries, us);
            else
                snprintf(text, sizeof text, "FRAME %u  QUERIES %u", f, queries);
            camera cam = tourview_camera(&tr, level, width, height);
            drawn = tourview_draw(&sc, &tv, &tr, &cam, zbuffer, text);
        } else {
            camera cam = scene_camera(&sc, t, width, height);
            drawn = scene_draw(&sc, &cam, playback_frame_balls(&pb, f), pb.num_balls, pb.ball_radius,
                               playback_frame_movers(&pb, f), zbuffer);
        }
        if (drawn != BSP_OK) {
            fprintf(stderr, "player: frame %u could not be drawn\n", f);
            goto done;
        }
        faces += sc.faces_drawn;
        render_read_rgb(width, height, rgb);
        if (enc && fwrite(rgb, 3, (size_t)width * height, enc) != (size_t)width * height) {
            fprintf(stderr, "player: ffmpeg stopped taking frames at frame %u\n", f);
            goto done;
        }
        if (png) {
            snprintf(path, sizeof path, "%s/frame_%04u.png", outdir, written);
            if (png_write(path, rgb, width, height, 3, &err) != BSP_OK) {
                fprintf(stderr, "player: %s\n", err.message);
                goto done;
            }
        }
        /* the sheet shows frames evenly spread over the playback */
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
    if (enc) {
        int st = pclose(enc);
        enc = NULL;
        if (st != 0 || rename(video_tmp, video_path) != 0) {
            fprintf(stderr, "player: ffmpeg failed (status %d); no %s\n", st, video_path);
            remove(video_tmp);
            goto done;
        }
        printf("player: video %s: %u frames of %dx%d at %u fps, H.264\n", video_path, written, width, height,
               fps);
    }
    snprintf(path, sizeof path, "%s/contact_sheet.png", outdir);
    if (png_write(path, sheet.rgb, sheet.width, sheet.height, 6, &err) != BSP_OK) {
        fprintf(stderr, "player: %s\n", err.message);
        goto done;
    }
    printf("player: %u frames of %dx%d (%s)%s, contact sheet %s\n", written, width, height,
           zbuffer ? "z-buffer" : "BSP back-to-front order, no depth test",
           png ? ", PNG frames frame_NNNN.png" : "", path);
    printf("player: level setup %.2f s, rendering and encoding %.2f s (%.1f ms per frame, %.0f faces drawn per "
           "frame)\n",
           t_setup, t_render, written ? 1000 * t_render / written : 0.0, written ? (double)faces / written : 0.0);
    rc = 0;
done:
    if (enc) {
        pclose(enc);
        remove(video_tmp);
    }
    free(rgb);
    image_free(&sheet);
    offscreen_free(os);
    tour_free(&tr);
    scene_free(&sc);
done_pb:
    playback_free(&pb);
    bsp_model_free(level);
    bsp_model_free(axial);
    return rc;
}
