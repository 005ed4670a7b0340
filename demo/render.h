/* Drawing with legacy OpenGL 1.x into whatever context is current
 * (OSMesa in the player and tests, GLFW in the viewer): a camera, flat
 * shaded convex polygons and shaded spheres. No depth buffer is needed
 * unless zbuffer is set: the caller draws back to front. */
#ifndef DEMO_RENDER_H
#define DEMO_RENDER_H

#include <stddef.h>

typedef struct camera {
    float eye[3];
    float target[3];
    float fov_y;        /* vertical field of view, degrees */
    float znear, zfar;  /* clip distances, map units */
    int width, height;  /* viewport, pixels */
} camera;

/* Column-major 4x4 matrices as OpenGL takes them. */
void camera_matrices(const camera *cam, float proj[16], float view[16]);
/* Window coordinates of p (origin bottom-left, pixels); returns 0 when p
 * is behind the eye. */
int camera_project(const camera *cam, const float p[3], float *x, float *y);
/* The camera orbiting centre at radius and height, angle in radians. */
camera camera_orbit(const float centre[3], float radius, float height, float angle, int width,
                            int height_px);

/* Clears, sets viewport and matrices; depth test only when zbuffer. */
void render_begin(const camera *cam, int zbuffer);
/* A convex polygon of n vertices (xyz), counter-clockwise seen from the
 * side its normal points to, flat shaded from the normal; rgba[3] < 1
 * blends it over what is drawn. */
void render_polygon(const float *vertices, int n, const float normal[3], const float rgba[4]);
/* A sphere shaded per vertex; back faces culled so that it draws right
 * without a depth buffer. */
void render_sphere(const float centre[3], float radius, const float rgb[3]);
/* Finishes and reads the frame as rows of RGB bytes, top row first. */
void render_read_rgb(int width, int height, unsigned char *rgb);

/* Colour of a face by contents and submodel, and of ball i. */
void render_face_colour(int contents, int submodel, const float normal[3], float rgba[4]);
void render_ball_colour(unsigned i, float rgb[3]);

#endif
