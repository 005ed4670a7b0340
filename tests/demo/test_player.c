/* The player program (demo/player.c): the MP4 it pipes through ffmpeg,
 * checked with ffprobe (skipped, with a message, without ffmpeg), its run
 * without ffmpeg, and PNG frames that are the same bytes run to run. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "level.h"
#include "playback.h"
#include "sim.h"

#ifndef DEMO_BIN
#define DEMO_BIN "../build/demo"
#endif

/* The sanitizer build: the GL driver's one-time blocks are not the
 * player's (its own code is leak-checked through test_render). */
#define RUN_ENV "ASAN_OPTIONS=detect_leaks=0 timeout 300 "

static int have(const char *tool)
{
    char cmd[256];
    snprintf(cmd, sizeof cmd, "command -v %s >/dev/null 2>&1", tool);
    return system(cmd) == 0;
}

/* A playback of the arena: frames frames of 8 balls. */
static void write_playback(const char *path, float seconds)
{
    sim_options o = sim_default_options();
    o.num_balls = 8;
    o.seconds = seconds;
    bsp_error err;
    bsp_model *m = demo_level_load(NULL, &err);
    assert_non_null(m);
    playback pb;
    assert_int_equal(sim_run(m, &o, &pb, &err), BSP_OK);
    assert_int_equal(playback_save(&pb, path, &err), BSP_OK);
    playback_free(&pb);
    bsp_model_free(m);
}

static int run(const char *cmd)
{
    int rc = system(cmd);
    if (rc != 0)
        printf("failed (%d): %s\n", rc, cmd);
    return rc;
}

/* One line of ffprobe's output for the first video stream. */
static void probe(const char *file, const char *entries, char *out, size_t cap)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd,
             "ffprobe -v error -count_frames -select_streams v:0 -show_entries %s -of csv=p=0 '%s'", entries,
             file);
    FILE *p = popen(cmd, "r");
    assert_non_null(p);
    out[0] = 0;
    if (!fgets(out, (int)cap, p))
        out[0] = 0;
    assert_int_equal(pclose(p), 0);
    out[strcspn(out, "\r\n")] = 0;
}

static void test_video_is_h264_720p_at_60(void **state)
{
    (void)state;
    if (!have("ffmpeg") || !have("ffprobe")) {
        printf("skipped: ffmpeg is not installed (make deps-demo installs it)\n");
        skip();
    }
    char dir[] = "/tmp/bsphull-player-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char play[128], mp4[128], cmd[1024], line[256];
    snprintf(play, sizeof play, "%s/p.bsplay", dir);
    snprintf(mp4, sizeof mp4, "%s/demo.mp4", dir);
    write_playback(play, 1.0f);
    /* 45 of the 60 frames, at the default size and rate */
    snprintf(cmd, sizeof cmd, RUN_ENV "%s/player '%s' -o '%s' --frames 45 > /dev/null", DEMO_BIN, play, dir);
    assert_int_equal(run(cmd), 0);
    probe(mp4, "stream=codec_name,width,height,pix_fmt,r_frame_rate,nb_read_frames", line, sizeof line);
    printf("ffprobe: %s\n", line);
    assert_string_equal(line, "h264,1280,720,yuv420p,60/1,45");
    probe(mp4, "format=duration", line, sizeof line);
    assert_string_equal(line, "0.750000");
    /* no temporary left, no PNG frames unless asked */
    snprintf(cmd, sizeof cmd, "%s/demo.mp4.tmp", dir);
    assert_int_not_equal(access(cmd, F_OK), 0);
    snprintf(cmd, sizeof cmd, "%s/frame_0000.png", dir);
    assert_int_not_equal(access(cmd, F_OK), 0);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

/* Without ffmpeg on PATH the player still writes the contact sheet. */
static void test_without_ffmpeg_no_video(void **state)
{
    (void)state;
    char dir[] = "/tmp/bsphull-player-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char play[128], cmd[1024];
    snprintf(play, sizeof play, "%s/p.bsplay", dir);
    write_playback(play, 0.1f);
    snprintf(cmd, sizeof cmd, RUN_ENV "env PATH=/nonexistent %s/player '%s' -o '%s' --size 64x36 > %s/out.txt",
             DEMO_BIN, play, dir, dir);
    assert_int_equal(run(cmd), 0);
    snprintf(cmd, sizeof cmd, "grep -q 'ffmpeg is not installed' %s/out.txt", dir);
    assert_int_equal(run(cmd), 0);
    snprintf(cmd, sizeof cmd, "%s/contact_sheet.png", dir);
    assert_int_equal(access(cmd, F_OK), 0);
    snprintf(cmd, sizeof cmd, "%s/demo.mp4", dir);
    assert_int_not_equal(access(cmd, F_OK), 0);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

static void test_png_frames_same_bytes_run_to_run(void **state)
{
    (void)state;
    char dir[] = "/tmp/bsphull-player-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char play[128], cmd[1024];
    snprintf(play, sizeof play, "%s/p.bsplay", dir);
    write_playback(play, 0.5f);
    for (int r = 0; r < 2; r++) {
        snprintf(cmd, sizeof cmd, RUN_ENV "%s/player '%s' -o '%s/run%d' --png --no-video --every 10 --size 320x180 > /dev/null",
                 DEMO_BIN, play, dir, r);
        assert_int_equal(run(cmd), 0);
    }
    /* every 10th of 30 frames: 0000, 0001, 0002 */
    snprintf(cmd, sizeof cmd, "%s/run0/frame_0002.png", dir);
    assert_int_equal(access(cmd, F_OK), 0);
    snprintf(cmd, sizeof cmd, "%s/run0/frame_0003.png", dir);
    assert_int_not_equal(access(cmd, F_OK), 0);
    snprintf(cmd, sizeof cmd, "diff -r '%s/run0' '%s/run1'", dir, dir);
    assert_int_equal(run(cmd), 0);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

/* The walk on E1M1 without timings: the same PNG bytes run to run, and
 * the text line changes the frame (it is drawn). */
static void test_tour_frames_same_bytes_run_to_run(void **state)
{
    (void)state;
    char dir[] = "/tmp/bsphull-player-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char cmd[1024];
    for (int r = 0; r < 2; r++) {
        snprintf(cmd, sizeof cmd,
                 RUN_ENV "%s/player --tour --level %s/e1m1.bsph -o '%s/run%d' --png --no-video --no-timing "
                         "--every 40 --frames 120 --size 320x180 > /dev/null",
                 DEMO_BIN, DEMO_BIN, dir, r);
        assert_int_equal(run(cmd), 0);
    }
    snprintf(cmd, sizeof cmd, "%s/run0/frame_0002.png", dir);
    assert_int_equal(access(cmd, F_OK), 0);
    snprintf(cmd, sizeof cmd, "diff -r '%s/run0' '%s/run1'", dir, dir);
    assert_int_equal(run(cmd), 0);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_video_is_h264_720p_at_60),
        cmocka_unit_test(test_without_ffmpeg_no_video),
        cmocka_unit_test(test_png_frames_same_bytes_run_to_run),
        cmocka_unit_test(test_tour_frames_same_bytes_run_to_run),
    };
    return cmocka_run_group_tests_name("player", tests, NULL, NULL);
}
