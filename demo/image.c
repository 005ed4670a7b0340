/* PNG reading and writing through libpng, and the scaling used for the
 * contact sheet. */
#include "image.h"

#include "util.h"

#include <errno.h>
#include <png.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int image_alloc(image *img, int width, int height, bsp_error *err)
{
    memset(img, 0, sizeof *img);
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
        return demo_fail(err, BSP_ERR_RANGE, "image: size %dx%d outside 1..16384", width, height);
    img->rgb = calloc((size_t)width * height, 3);
    if (!img->rgb)
        return demo_fail(err, BSP_ERR_NOMEM, "image: out of memory for %dx%d", width, height);
    img->width = width;
    img->height = height;
    return BSP_OK;
}

void image_free(image *img)
{
    if (img) {
        free(img->rgb);
        memset(img, 0, sizeof *img);
    }
}

/* libpng reports errors by longjmp; everything touched after setjmp that
 * must survive it is volatile or lives in the caller. */
static int png_write_file(FILE *f, const unsigned char *rgb, int width, int height, int compression)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    if (!png)
        return -1;
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, NULL);
        return -1;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return -1;
    }
    png_init_io(png, f);
    png_set_compression_level(png, compression);
    png_set_IHDR(png, info, (png_uint_32)width, (png_uint_32)height, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < height; y++)
        png_write_row(png, (png_const_bytep)(rgb + (size_t)y * width * 3));
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    return 0;
}

int png_write(const char *path, const unsigned char *rgb, int width, int height, int compression,
                  bsp_error *err)
{
    if (!path || !rgb || width <= 0 || height <= 0)
        return demo_fail(err, BSP_ERR_ARGUMENT, "png: bad arguments");
    size_t plen = strlen(path);
    char *tmp = malloc(plen + 16);
    if (!tmp)
        return demo_fail(err, BSP_ERR_NOMEM, "png: out of memory");
    memcpy(tmp, path, plen);
    memcpy(tmp + plen, ".tmp.XXXXXX", 12);
    int st = BSP_OK;
    int fd = mkstemp(tmp);
    FILE *f = fd >= 0 ? fdopen(fd, "wb") : NULL;
    if (!f) {
        st = demo_fail(err, BSP_ERR_IO, "png: cannot create %s: %s", tmp, strerror(errno));
        if (fd >= 0) {
            close(fd);
            unlink(tmp);
        }
    } else {
        int ok = png_write_file(f, rgb, width, height, compression) == 0;
        ok = (fclose(f) == 0) && ok;
        if (!ok || rename(tmp, path) != 0) {
            st = demo_fail(err, BSP_ERR_IO, "png: writing %s failed", path);
            unlink(tmp);
        }
    }
    free(tmp);
    return st;
}

/* Errors come back through setjmp with our own message; libpng's text
 * would only be noise on stderr. */
static void png_error_silent(png_structp png, png_const_charp msg)
{
    (void)msg;
    png_longjmp(png, 1);
}

static void png_warning_silent(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg;
}

int png_read(const char *path, image *img, bsp_error *err)
{
    memset(img, 0, sizeof *img);
    FILE *f = fopen(path, "rb");
    if (!f)
        return demo_fail(err, BSP_ERR_IO, "png: cannot open %s: %s", path, strerror(errno));
    png_structp png =
        png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, png_error_silent, png_warning_silent);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    unsigned char *volatile row = NULL;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, NULL);
        fclose(f);
        free(row);
        image_free(img);
        return demo_fail(err, BSP_ERR_IO, "png: %s is not a readable PNG", path);
    }
    png_init_io(png, f);
    png_read_info(png, info);
    png_set_strip_16(png);
    png_set_palette_to_rgb(png);
    png_set_gray_to_rgb(png);
    png_set_expand(png);
    png_read_update_info(png, info);
    int w = (int)png_get_image_width(png, info), h = (int)png_get_image_height(png, info);
    int ch = png_get_channels(png, info);
    if (ch < 3 || image_alloc(img, w, h, err) != BSP_OK)
        png_error(png, "unsupported");
    row = malloc((size_t)w * ch);
    if (!row)
        png_error(png, "out of memory");
    for (int y = 0; y < h; y++) {
        png_read_row(png, row, NULL);
        for (int x = 0; x < w; x++)
            memcpy(img->rgb + ((size_t)y * w + x) * 3, row + (size_t)x * ch, 3);
    }
    png_read_end(png, NULL);
    png_destroy_read_struct(&png, &info, NULL);
    free(row);
    fclose(f);
    return BSP_OK;
}

void image_blit_scaled(image *dst, int x, int y, int w, int h, const unsigned char *src, int sw,
                           int sh)
{
    for (int dy = 0; dy < h; dy++) {
        int ty = y + dy;
        if (ty < 0 || ty >= dst->height)
            continue;
        int sy0 = dy * sh / h, sy1 = (dy + 1) * sh / h;
        if (sy1 <= sy0)
            sy1 = sy0 + 1;
        for (int dx = 0; dx < w; dx++) {
            int tx = x + dx;
            if (tx < 0 || tx >= dst->width)
                continue;
            int sx0 = dx * sw / w, sx1 = (dx + 1) * sw / w;
            if (sx1 <= sx0)
                sx1 = sx0 + 1;
            unsigned sum[3] = {0, 0, 0}, n = 0;
            for (int sy = sy0; sy < sy1; sy++)
                for (int sx = sx0; sx < sx1; sx++, n++)
                    for (int c = 0; c < 3; c++)
                        sum[c] += src[((size_t)sy * sw + sx) * 3 + c];
            for (int c = 0; c < 3; c++)
                dst->rgb[((size_t)ty * dst->width + tx) * 3 + c] = (unsigned char)(sum[c] / n);
        }
    }
}
