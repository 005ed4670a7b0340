/* RGB images: PNG files (libpng), downscaling and a contact sheet. */
#ifndef DEMO_IMAGE_H
#define DEMO_IMAGE_H

#include "bsphull.h"

#include <stddef.h>

/* Rows of RGB bytes, top row first. */
typedef struct image {
    int width, height;
    unsigned char *rgb; /* width*height*3, malloc'd */
} image;

int image_alloc(image *img, int width, int height, bsp_error *err);
void image_free(image *img);
/* Writes via a temporary file and rename; compression 0..9. */
int png_write(const char *path, const unsigned char *rgb, int width, int height, int compression,
                  bsp_error *err);
/* Reads an 8-bit RGB or RGBA PNG (alpha dropped) into a fresh image. */
int png_read(const char *path, image *img, bsp_error *err);
/* Box-filters the sw x sh RGB image src into the rectangle
 * [x, x+w) x [y, y+h) of dst (clipped to dst). */
void image_blit_scaled(image *dst, int x, int y, int w, int h, const unsigned char *src, int sw,
                           int sh);

#endif
