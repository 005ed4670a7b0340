/* OSMesa: Mesa's software renderer into a memory buffer. */
#include "offscreen.h"

#include "util.h"

#include <GL/osmesa.h>
#include <stdlib.h>

struct offscreen {
    OSMesaContext ctx;
    unsigned char *buffer; /* width*height*4, rows bottom up */
};

offscreen *offscreen_create(int width, int height, bsp_error *err)
{
    if (width <= 0 || height <= 0 || width > 8192 || height > 8192) {
        demo_fail(err, BSP_ERR_RANGE, "offscreen: size %dx%d outside 1..8192", width, height);
        return NULL;
    }
    offscreen *o = calloc(1, sizeof *o);
    if (o)
        o->buffer = calloc((size_t)width * height, 4);
    if (!o || !o->buffer) {
        offscreen_free(o);
        demo_fail(err, BSP_ERR_NOMEM, "offscreen: out of memory for %dx%d", width, height);
        return NULL;
    }
    o->ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!o->ctx || !OSMesaMakeCurrent(o->ctx, o->buffer, GL_UNSIGNED_BYTE, width, height)) {
        offscreen_free(o);
        demo_fail(err, BSP_ERR_ARGUMENT, "offscreen: OSMesa could not create a %dx%d context", width,
                 height);
        return NULL;
    }
    return o;
}

void offscreen_free(offscreen *o)
{
    if (!o)
        return;
    if (o->ctx)
        OSMesaDestroyContext(o->ctx);
    free(o->buffer);
    free(o);
}
