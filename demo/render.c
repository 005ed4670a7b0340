/* Legacy GL 1.x drawing for the demo: matrices computed here (no GLU),
 * colours computed on the CPU from one fixed light, immediate mode. */
#include "render.h"

#include <GL/gl.h>
#include <math.h>
#include <string.h>

#define DEMO_PI 3.14159265358979323846

static const float light[3] = {0.3713907f, 0.5570860f, 0.7427814f}; /* normalised (2,3,4) */

static void v3_sub(const float a[3], const float b[3], float o[3])
{
    o[0] = a[0] - b[0];
    o[1] = a[1] - b[1];
    o[2] = a[2] - b[2];
}

static float v3_dot(const float a[3], const float b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void v3_cross(const float a[3], const float b[3], float o[3])
{
    float x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    o[0] = x;
    o[1] = y;
    o[2] = z;
}

static void v3_normalize(float v[3])
{
    float l = sqrtf(v3_dot(v, v));
    if (l > 0) {
        v[0] /= l;
        v[1] /= l;
        v[2] /= l;
    }
}

void camera_matrices(const camera *cam, float proj[16], float view[16])
{
    float f = 1.0f / tanf((float)(cam->fov_y * DEMO_PI / 360.0));
    float aspect = (float)cam->width / (float)(cam->height > 0 ? cam->height : 1);
    float n = cam->znear, fa = cam->zfar;
    memset(proj, 0, 16 * sizeof(float));
    proj[0] = f / aspect;
    proj[5] = f;
    proj[10] = (fa + n) / (n - fa);
    proj[11] = -1;
    proj[14] = 2 * fa * n / (n - fa);

    /* look-at with +z up (Quake's convention) */
    float fw[3], s[3], u[3];
    const float up[3] = {0, 0, 1};
    v3_sub(cam->target, cam->eye, fw);
    v3_normalize(fw);
    v3_cross(fw, up, s);
    if (v3_dot(s, s) < 1e-12f) {
        const float alt[3] = {0, 1, 0};
        v3_cross(fw, alt, s);
    }
    v3_normalize(s);
    v3_cross(s, fw, u);
    float m[16] = {s[0], u[0], -fw[0], 0, s[1], u[1], -fw[1], 0, s[2], u[2], -fw[2], 0, 0, 0, 0, 1};
    m[12] = -v3_dot(s, cam->eye);
    m[13] = -v3_dot(u, cam->eye);
    m[14] = v3_dot(fw, cam->eye);
    memcpy(view, m, sizeof m);
}

int camera_project(const camera *cam, const float p[3], float *x, float *y)
{
    float proj[16], view[16], e[4], c[4];
    camera_matrices(cam, proj, view);
    for (int r = 0; r < 4; r++)
        e[r] = view[r] * p[0] + view[4 + r] * p[1] + view[8 + r] * p[2] + view[12 + r];
    for (int r = 0; r < 4; r++)
        c[r] = proj[r] * e[0] + proj[4 + r] * e[1] + proj[8 + r] * e[2] + proj[12 + r] * e[3];
    if (c[3] <= 0)
        return 0;
    *x = (c[0] / c[3] + 1) * 0.5f * (float)cam->width;
    *y = (c[1] / c[3] + 1) * 0.5f * (float)cam->height;
    return 1;
}

camera camera_orbit(const float centre[3], float radius, float height, float angle, int width,
                            int height_px)
{
    camera cam;
    cam.eye[0] = centre[0] + radius * cosf(angle);
    cam.eye[1] = centre[1] + radius * sinf(angle);
    cam.eye[2] = centre[2] + height;
    memcpy(cam.target, centre, sizeof cam.target);
    cam.fov_y = 60;
    cam.znear = 4;
    cam.zfar = 4096;
    cam.width = width;
    cam.height = height_px;
    return cam;
}

void render_begin(const camera *cam, int zbuffer)
{
    float proj[16], view[16];
    camera_matrices(cam, proj, view);
    glViewport(0, 0, cam->width, cam->height);
    glMatrixMode(GL_PROJECTION);
    glLoadMatrixf(proj);
    glMatrixMode(GL_MODELVIEW);
    glLoadMatrixf(view);
    glDisable(GL_LIGHTING);
    glDisable(GL_TEXTURE_2D);
    glShadeModel(GL_SMOOTH);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glFrontFace(GL_CCW);
    glCullFace(GL_BACK);
    glDisable(GL_CULL_FACE);
    glClearColor(0.06f, 0.07f, 0.09f, 1);
    if (zbuffer) {
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LEQUAL);
        glDepthMask(GL_TRUE);
        glClearDepth(1.0);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    } else {
        glDisable(GL_DEPTH_TEST);
        glClear(GL_COLOR_BUFFER_BIT);
    }
}

static float shade(const float n[3])
{
    float d = v3_dot(n, light);
    /* a little sky light from above keeps walls facing away readable */
    return 0.50f + 0.42f * (d > 0 ? d : 0) + 0.08f * (n[2] > 0 ? n[2] : 0);
}

void render_polygon(const float *vertices, int n, const float normal[3], const float rgba[4])
{
    float k = shade(normal);
    glColor4f(rgba[0] * k, rgba[1] * k, rgba[2] * k, rgba[3]);
    glBegin(GL_POLYGON);
    for (int i = 0; i < n; i++)
        glVertex3fv(vertices + 3 * i);
    glEnd();
}

#define SPHERE_SLICES 18
#define SPHERE_STACKS 10

static void sphere_vertex(const float c[3], float r, const float rgb[3], int stack, int slice)
{
    double th = DEMO_PI * stack / SPHERE_STACKS, ph = 2 * DEMO_PI * slice / SPHERE_SLICES;
    float n[3] = {(float)(sin(th) * cos(ph)), (float)(sin(th) * sin(ph)), (float)cos(th)};
    float d = v3_dot(n, light);
    float k = 0.30f + 0.70f * (d > 0 ? d : 0);
    float spec = d > 0.9f ? (d - 0.9f) * 4.0f : 0;
    glColor4f(rgb[0] * k + spec, rgb[1] * k + spec, rgb[2] * k + spec, 1);
    glVertex3f(c[0] + r * n[0], c[1] + r * n[1], c[2] + r * n[2]);
}

void render_sphere(const float centre[3], float radius, const float rgb[3])
{
    glEnable(GL_CULL_FACE);
    for (int st = 0; st < SPHERE_STACKS; st++) {
        glBegin(GL_QUAD_STRIP);
        for (int sl = 0; sl <= SPHERE_SLICES; sl++) {
            /* counter-clockwise seen from outside */
            sphere_vertex(centre, radius, rgb, st, sl);
            sphere_vertex(centre, radius, rgb, st + 1, sl);
        }
        glEnd();
    }
    glDisable(GL_CULL_FACE);
}

void render_read_rgb(int width, int height, unsigned char *rgb)
{
    glFinish();
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    for (int y = 0; y < height; y++)
        glReadPixels(0, height - 1 - y, width, 1, GL_RGB, GL_UNSIGNED_BYTE, rgb + (size_t)y * width * 3);
}

void render_face_colour(int contents, int submodel, const float normal[3], float rgba[4])
{
    float c[4] = {0.74f, 0.72f, 0.70f, 1}; /* stone walls */
    if (contents == -3) {                  /* water */
        c[0] = 0.16f, c[1] = 0.42f, c[2] = 0.88f, c[3] = 0.62f;
    } else if (contents == -4) { /* slime */
        c[0] = 0.30f, c[1] = 0.75f, c[2] = 0.20f, c[3] = 0.75f;
    } else if (contents == -5) { /* lava */
        c[0] = 0.95f, c[1] = 0.40f, c[2] = 0.10f, c[3] = 1;
    } else if (contents == -6) { /* sky */
        c[0] = 0.45f, c[1] = 0.60f, c[2] = 0.90f, c[3] = 1;
    } else if (submodel > 0) { /* doors and other movers */
        c[0] = 0.78f, c[1] = 0.38f, c[2] = 0.18f;
    } else if (normal[2] > 0.7f) { /* floors and steps */
        c[0] = 0.66f, c[1] = 0.60f, c[2] = 0.50f;
    } else if (normal[2] < -0.7f) { /* ceilings */
        c[0] = 0.42f, c[1] = 0.42f, c[2] = 0.46f;
    } else if (normal[2] > 0.05f) { /* ramps and slopes */
        c[0] = 0.56f, c[1] = 0.68f, c[2] = 0.50f;
    }
    memcpy(rgba, c, sizeof c);
}

void render_ball_colour(unsigned i, float rgb[3])
{
    /* golden-ratio hue steps give neighbouring indices distinct colours */
    double h = fmod(i * 0.618033988749895, 1.0) * 6.0;
    int sector = (int)h;
    float f = (float)(h - sector), s = 0.75f, v = 0.95f;
    float p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
    float r, g, b;
    switch (sector) {
    case 0: r = v, g = t, b = p; break;
    case 1: r = q, g = v, b = p; break;
    case 2: r = p, g = v, b = t; break;
    case 3: r = p, g = q, b = v; break;
    case 4: r = t, g = p, b = v; break;
    default: r = v, g = p, b = q; break;
    }
    rgb[0] = r;
    rgb[1] = g;
    rgb[2] = b;
}
