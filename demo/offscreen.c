/* OSMesa: Mesa's software renderer into a memory buffer. */
#include "offscreen.h"

#include "mem.h"

#include <GL/osmesa.h>

struct bsp_offscreen {
    OSMesaContext ctx;
    unsigned char *buffer; /* width*height*4, rows bottom up */
};

bsp_offscreen *bsp_offscreen_create(int width, int height, bsp_error *err)
{
    if (width <= 0 || height <= 0 || width > 8192 || height > 8192) {
        bsp_fail(err, BSP_ERR_RANGE, 0, "offscreen: size %dx%d outside 1..8192", width, height);
        return NULL;
    }
    bsp_offscreen *o = bsp_mem_calloc(1, sizeof *o);
    if (o)
        o->buffer = bsp_mem_calloc((size_t)width * height, 4);
    if (!o || !o->buffer) {
        bsp_offscreen_free(o);
        bsp_fail(err, BSP_ERR_NOMEM, 0, "offscreen: out of memory for %dx%d", width, height);
        return NULL;
    }
    o->ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!o->ctx || !OSMesaMakeCurrent(o->ctx, o->buffer, GL_UNSIGNED_BYTE, width, height)) {
        bsp_offscreen_free(o);
        bsp_fail(err, BSP_ERR_ARGUMENT, 0, "offscreen: OSMesa could not create a %dx%d context", width,
                 height);
        return NULL;
    }
    return o;
}

void bsp_offscreen_free(bsp_offscreen *o)
{
    if (!o)
        return;
    if (o->ctx)
        OSMesaDestroyContext(o->ctx);
    bsp_mem_free(o->buffer);
    bsp_mem_free(o);
}
