/* view: the player in a GLFW window.
 *
 *   view [PLAYBACK] [--level FILE.bsph] [--size WxH] [--zbuffer]
 *        [--frames N --screenshot FILE.png]   (draw N frames, save, exit)
 *
 * Without PLAYBACK it opens demo/out/demo.bsplay, or records the default
 * simulation in memory when that file is not there.
 *
 * Keys: space play/pause; Right/Left step one frame (pauses); Up/Down
 * one second; Home/End first/last frame; Z z-buffer on/off; O follow the
 * recorded orbit again; Esc or Q quit. Mouse: drag with the left button
 * to orbit, drag with the right button (or on the bar at the bottom) to
 * scrub, wheel to zoom. */
#include "level.h"
#include "playback.h"
#include "render.h"
#include "scene.h"
#include "sim.h"

#include "image.h"
#include "util.h"

#include <GLFW/glfw3.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct viewer {
    playback pb;
    scene scene;
    double frame;     /* current frame, fractional while playing */
    int playing;
    int zbuffer;
    int free_camera;  /* the mouse took over the orbit */
    float yaw, pitch, dist;
    double last_x, last_y;
    int dragging, scrubbing;
} viewer;

static uint32_t view_frame(const viewer *v)
{
    double f = floor(v->frame);
    if (f < 0)
        return 0;
    if (f >= v->pb.num_frames)
        return v->pb.num_frames ? v->pb.num_frames - 1 : 0;
    return (uint32_t)f;
}

static void view_scrub_to(viewer *v, GLFWwindow *win, double x)
{
    int w, h;
    glfwGetWindowSize(win, &w, &h);
    double u = w > 1 ? x / (w - 1) : 0;
    u = u < 0 ? 0 : u > 1 ? 1 : u;
    v->frame = u * (v->pb.num_frames ? v->pb.num_frames - 1 : 0);
}

static void view_key(GLFWwindow *win, int key, int scancode, int action, int mods)
{
    (void)scancode;
    (void)mods;
    viewer *v = glfwGetWindowUserPointer(win);
    if (action != GLFW_PRESS && action != GLFW_REPEAT)
        return;
    double last = v->pb.num_frames ? v->pb.num_frames - 1 : 0;
    switch (key) {
    case GLFW_KEY_SPACE: v->playing = !v->playing; break;
    case GLFW_KEY_RIGHT: v->playing = 0; v->frame = floor(v->frame) + 1; break;
    case GLFW_KEY_LEFT: v->playing = 0; v->frame = floor(v->frame) - 1; break;
    case GLFW_KEY_UP: v->frame += v->pb.frame_rate; break;
    case GLFW_KEY_DOWN: v->frame -= v->pb.frame_rate; break;
    case GLFW_KEY_HOME: v->frame = 0; break;
    case GLFW_KEY_END: v->frame = last; break;
    case GLFW_KEY_Z: v->zbuffer = !v->zbuffer; break;
    case GLFW_KEY_O: v->free_camera = 0; break;
    case GLFW_KEY_ESCAPE:
    case GLFW_KEY_Q: glfwSetWindowShouldClose(win, 1); break;
    default: break;
    }
    v->frame = v->frame < 0 ? 0 : v->frame > last ? last : v->frame;
}

static void view_button(GLFWwindow *win, int button, int action, int mods)
{
    (void)mods;
    viewer *v = glfwGetWindowUserPointer(win);
    double x, y;
    int w, h;
    glfwGetCursorPos(win, &x, &y);
    glfwGetWindowSize(win, &w, &h);
    if (action == GLFW_PRESS) {
        if (button == GLFW_MOUSE_BUTTON_RIGHT || (button == GLFW_MOUSE_BUTTON_LEFT && y > h - 16)) {
            v->scrubbing = 1;
            view_scrub_to(v, win, x);
        } else if (button == GLFW_MOUSE_BUTTON_LEFT) {
            v->dragging = 1;
            v->free_camera = 1;
        }
        v->last_x = x;
        v->last_y = y;
    } else if (action == GLFW_RELEASE) {
        v->dragging = 0;
        v->scrubbing = 0;
    }
}

static void view_cursor(GLFWwindow *win, double x, double y)
{
    viewer *v = glfwGetWindowUserPointer(win);
    if (v->scrubbing)
        view_scrub_to(v, win, x);
    if (v->dragging) {
        v->yaw -= (float)(x - v->last_x) * 0.01f;
        v->pitch += (float)(y - v->last_y) * 0.01f;
        v->pitch = v->pitch < 0.05f ? 0.05f : v->pitch > 1.5f ? 1.5f : v->pitch;
    }
    v->last_x = x;
    v->last_y = y;
}

static void view_scroll(GLFWwindow *win, double dx, double dy)
{
    (void)dx;
    viewer *v = glfwGetWindowUserPointer(win);
    v->free_camera = 1;
    v->dist *= (float)pow(0.9, dy);
    v->dist = v->dist < 50 ? 50 : v->dist > 4000 ? 4000 : v->dist;
}

static camera view_camera(viewer *v, int w, int h)
{
    float t = (float)view_frame(v) / (float)v->pb.frame_rate;
    camera cam = scene_camera(&v->scene, t, w, h);
    float d[3] = {cam.eye[0] - cam.target[0], cam.eye[1] - cam.target[1], cam.eye[2] - cam.target[2]};
    if (!v->free_camera) {
        /* follow the recorded orbit, remembering it for the mouse */
        v->dist = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        v->yaw = atan2f(d[1], d[0]);
        v->pitch = asinf(d[2] / v->dist);
        return cam;
    }
    cam.eye[0] = cam.target[0] + v->dist * cosf(v->pitch) * cosf(v->yaw);
    cam.eye[1] = cam.target[1] + v->dist * cosf(v->pitch) * sinf(v->yaw);
    cam.eye[2] = cam.target[2] + v->dist * sinf(v->pitch);
    return cam;
}

/* The scrub bar along the bottom: the played part bright. */
static void view_bar(const viewer *v, int w, int h)
{
    glDisable(GL_DEPTH_TEST);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(0, w, 0, h, -1, 1);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    float u = v->pb.num_frames > 1 ? (float)view_frame(v) / (float)(v->pb.num_frames - 1) : 0;
    glColor4f(0.2f, 0.2f, 0.25f, 0.8f);
    glRectf(0, 0, (float)w, 8);
    glColor4f(0.9f, 0.75f, 0.3f, 1);
    glRectf(0, 0, u * (float)w, 8);
}

static int view_load(viewer *v, const char *path, int explicit_path, const bsp_model *level)
{
    bsp_error err;
    if (playback_load(path, &v->pb, &err) == BSP_OK)
        return 0;
    if (explicit_path) {
        fprintf(stderr, "view: %s\n", err.message);
        return -1;
    }
    printf("view: no %s; recording the default simulation...\n", path);
    sim_options o = sim_default_options();
    if (sim_run(level, &o, &v->pb, &err) != BSP_OK) {
        fprintf(stderr, "view: %s\n", err.message);
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    const char *path = "demo/out/demo.bsplay", *shot = NULL, *level_path = NULL;
    int explicit_path = 0, width = 960, height = 540, max_frames = -1, zbuffer = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int more = i + 1 < argc;
        if (!strcmp(a, "--frames") && more)
            max_frames = atoi(argv[++i]);
        else if (!strcmp(a, "--screenshot") && more)
            shot = argv[++i];
        else if (!strcmp(a, "--level") && more)
            level_path = argv[++i];
        else if (!strcmp(a, "--zbuffer"))
            zbuffer = 1;
        else if (!strcmp(a, "--size") && more) {
            if (sscanf(argv[++i], "%dx%d", &width, &height) != 2 || width < 16 || height < 16) {
                fprintf(stderr, "view: --size wants WxH\n");
                return 2;
            }
        } else if (a[0] != '-') {
            path = a;
            explicit_path = 1;
        } else {
            fprintf(stderr, "usage: view [PLAYBACK] [--level FILE.bsph] [--size WxH] [--zbuffer] "
                            "[--frames N --screenshot FILE.png]\n");
            return 2;
        }
    }
    bsp_error err;
    bsp_model *level = demo_level_load(level_path, &err);
    if (!level) {
        fprintf(stderr, "view: level: %s\n", err.message);
        return 1;
    }
    static viewer v;
    v.zbuffer = zbuffer;
    v.playing = 1;
    if (view_load(&v, path, explicit_path, level) != 0) {
        bsp_model_free(level);
        return 1;
    }
    if (scene_init(&v.scene, level, &err) != BSP_OK) {
        fprintf(stderr, "view: level: %s\n", err.message);
        playback_free(&v.pb);
        bsp_model_free(level);
        return 1;
    }
    if (!glfwInit()) {
        fprintf(stderr, "view: cannot open a window (no display?)\n");
        scene_free(&v.scene);
        playback_free(&v.pb);
        bsp_model_free(level);
        return 3;
    }
    glfwWindowHint(GLFW_RESIZABLE, shot ? GLFW_FALSE : GLFW_TRUE);
    GLFWwindow *win = glfwCreateWindow(width, height, "bsphull demo", NULL, NULL);
    if (!win) {
        fprintf(stderr, "view: cannot create a %dx%d OpenGL window\n", width, height);
        glfwTerminate();
        scene_free(&v.scene);
        playback_free(&v.pb);
        bsp_model_free(level);
        return 3;
    }
    glfwMakeContextCurrent(win);
    glfwSwapInterval(1);
    glfwSetWindowUserPointer(win, &v);
    glfwSetKeyCallback(win, view_key);
    glfwSetMouseButtonCallback(win, view_button);
    glfwSetCursorPosCallback(win, view_cursor);
    glfwSetScrollCallback(win, view_scroll);
    printf("view: space play/pause, arrows step, Home/End, Z z-buffer, drag to orbit, right-drag to scrub\n");
    int rc = 0, drawn = 0;
    double last = glfwGetTime();
    char title[160];
    while (!glfwWindowShouldClose(win)) {
        double now = glfwGetTime();
        if (v.playing) {
            v.frame += (now - last) * v.pb.frame_rate;
            if (v.frame > v.pb.num_frames - 1.0)
                v.frame = 0; /* loop */
        }
        last = now;
        if (shot)
            v.frame = drawn; /* a fixed sequence for the screenshot run */
        int fw, fh;
        glfwGetFramebufferSize(win, &fw, &fh);
        uint32_t f = view_frame(&v);
        camera cam = view_camera(&v, fw, fh);
        if (scene_draw(&v.scene, &cam, playback_frame_balls(&v.pb, f), v.pb.num_balls, v.pb.ball_radius,
                           playback_frame_movers(&v.pb, f), v.zbuffer) != BSP_OK) {
            fprintf(stderr, "view: frame %u could not be drawn\n", f);
            rc = 1;
            break;
        }
        view_bar(&v, fw, fh);
        drawn++;
        if (shot && drawn >= (max_frames > 0 ? max_frames : 1)) {
            unsigned char *rgb = malloc((size_t)fw * fh * 3);
            if (rgb) {
                render_read_rgb(fw, fh, rgb);
                if (png_write(shot, rgb, fw, fh, 6, &err) != BSP_OK) {
                    fprintf(stderr, "view: %s\n", err.message);
                    rc = 1;
                } else {
                    printf("view: drew %d frames, saved %s (%dx%d)\n", drawn, shot, fw, fh);
                }
                free(rgb);
            } else {
                rc = 1;
            }
            break;
        }
        glfwSwapBuffers(win);
        snprintf(title, sizeof title, "bsphull demo  frame %u/%u  %.2f s  %s%s", f, v.pb.num_frames,
                 (double)f / v.pb.frame_rate, v.zbuffer ? "z-buffer" : "BSP order", v.playing ? "" : "  (paused)");
        glfwSetWindowTitle(win, title);
        glfwPollEvents();
        if (max_frames > 0 && drawn >= max_frames)
            break;
    }
    glfwDestroyWindow(win);
    glfwTerminate();
    scene_free(&v.scene);
    playback_free(&v.pb);
    bsp_model_free(level);
    return rc;
}
