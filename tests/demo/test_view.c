/* The GLFW viewer (demo/view.c) starts and draws under Xvfb. Skipped, with
 * a message, when Xvfb is not installed or no X server can be started. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "image.h"
#include "playback.h"

#ifndef DEMO_BIN
#define DEMO_BIN "../build/demo"
#endif

static const char *find_xvfb(void)
{
    static const char *const places[] = {"/usr/bin/Xvfb", "/usr/local/bin/Xvfb", "/bin/Xvfb"};
    for (size_t i = 0; i < sizeof places / sizeof places[0]; i++)
        if (access(places[i], X_OK) == 0)
            return places[i];
    return NULL;
}

static void sleep_ms(long ms)
{
    struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

/* Starts Xvfb on a free display; returns its pid (display in *num) or -1. */
static pid_t start_xvfb(const char *xvfb, int *num)
{
    for (int tries = 0; tries < 5; tries++) {
        int n = 90 + (int)((getpid() + tries * 37) % 400);
        char lock[64], sock[64];
        snprintf(lock, sizeof lock, "/tmp/.X%d-lock", n);
        snprintf(sock, sizeof sock, "/tmp/.X11-unix/X%d", n);
        if (access(lock, F_OK) == 0)
            continue;
        pid_t pid = fork();
        if (pid == 0) {
            char disp[16];
            snprintf(disp, sizeof disp, ":%d", n);
            if (!freopen("/dev/null", "w", stdout) || !freopen("/dev/null", "w", stderr))
                _exit(126);
            execl(xvfb, "Xvfb", disp, "-screen", "0", "640x480x24", "-nolisten", "tcp", (char *)NULL);
            _exit(127);
        }
        if (pid < 0)
            return -1;
        for (int waited = 0; waited < 100; waited++) {
            struct stat st;
            if (stat(sock, &st) == 0) {
                *num = n;
                return pid;
            }
            int status;
            if (waitpid(pid, &status, WNOHANG) == pid)
                break; /* it exited: try another display */
            sleep_ms(100);
        }
        kill(pid, SIGTERM);
        waitpid(pid, NULL, 0);
    }
    return -1;
}

static void test_viewer_draws_under_xvfb(void **state)
{
    (void)state;
    const char *xvfb = find_xvfb();
    if (!xvfb) {
        printf("skipped: Xvfb is not installed (apt-get install xvfb)\n");
        skip();
    }
    int display = 0;
    pid_t server = start_xvfb(xvfb, &display);
    if (server < 0) {
        printf("skipped: no X server could be started\n");
        skip();
    }
    char dir[] = "/tmp/bsphull-view-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char play[128], shot[128], cmd[1024];
    snprintf(play, sizeof play, "%s/p.bsplay", dir);
    snprintf(shot, sizeof shot, "%s/view.png", dir);
    /* three frames of four balls falling in the middle of the arena */
    playback pb;
    bsp_error err;
    assert_int_equal(playback_init(&pb, 60, 4, 1, 8, &err), BSP_OK);
    for (int f = 0; f < 3; f++) {
        float balls[24], mover[3] = {0, 0, (float)f};
        for (int i = 0; i < 4; i++) {
            float b[6] = {(float)(i * 40 - 60), 0, 200 - (float)f * 5, 0, 0, -300};
            memcpy(balls + i * 6, b, sizeof b);
        }
        assert_int_equal(playback_append(&pb, balls, mover, NULL, 0, &err), BSP_OK);
    }
    assert_int_equal(playback_save(&pb, play, &err), BSP_OK);
    playback_free(&pb);
    /* Under the sanitizer build the GL driver is unloaded before the leak
     * check runs, so its few one-time blocks cannot even be attributed;
     * the viewer's own code is leak-checked through test_render. */
    snprintf(cmd, sizeof cmd,
             "DISPLAY=:%d ASAN_OPTIONS=detect_leaks=0 timeout 120 %s/view '%s' --frames 3 --size 320x180 --screenshot '%s' > /dev/null",
             display, DEMO_BIN, play, shot);
    int rc = system(cmd);
    kill(server, SIGTERM);
    waitpid(server, NULL, 0);
    if (rc != 0)
        fail_msg("the viewer failed (%d): %s", rc, cmd);
    image img;
    assert_int_equal(png_read(shot, &img, &err), BSP_OK);
    assert_int_equal(img.width, 320);
    assert_int_equal(img.height, 180);
    int lit = 0;
    for (int i = 0; i < img.width * img.height; i++)
        lit += img.rgb[i * 3] > 40 || img.rgb[i * 3 + 1] > 40 || img.rgb[i * 3 + 2] > 40;
    printf("viewer frame: %d of %d pixels lit\n", lit, img.width * img.height);
    assert_true(lit * 2 > img.width * img.height);
    image_free(&img);
    unlink(shot);
    unlink(play);
    rmdir(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_viewer_draws_under_xvfb),
    };
    return cmocka_run_group_tests_name("view", tests, NULL, NULL);
}
