/* RGB images: PNG files (libpng), downscaling and a contact sheet. */
#ifndef BSP_DEMO_IMAGE_H
#define BSP_DEMO_IMAGE_H

#include "bsphull.h"

#include <stddef.h>

/* Rows of RGB bytes, top row first. */
typedef struct bsp_image {
    int width, height;
    unsigned char *rgb; /* width*height*3, bsp_mem allocated */
} bsp_image;

int bsp_image_alloc(bsp_image *img, int width, int height, bsp_error *err);
void bsp_image_free(bsp_image *img);
/* Writes via a temporary file and rename; compression 0..9. */
int bsp_png_write(const char *path, const unsigned char *rgb, int width, int height, int compression,
                  bsp_error *err);
/* Reads an 8-bit RGB or RGBA PNG (alpha dropped) into a fresh image. */
int bsp_png_read(const char *path, bsp_image *img, bsp_error *err);
/* Box-filters the sw x sh RGB image src into the rectangle
 * [x, x+w) x [y, y+h) of dst (clipped to dst). */
void bsp_image_blit_scaled(bsp_image *dst, int x, int y, int w, int h, const unsigned char *src, int sw,
                           int sh);

#endif
