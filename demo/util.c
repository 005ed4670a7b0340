#include "util.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

int demo_fail(bsp_error *err, int status, const char *fmt, ...)
{
    if (err) {
        err->status = status;
        err->line = 0;
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
    }
    return status;
}

void demo_error_clear(bsp_error *err)
{
    if (err) {
        err->status = BSP_OK;
        err->line = 0;
        err->message[0] = '\0';
    }
}

const char *demo_status_name(int status)
{
    return status == DEMO_ERR_PLAYBACK ? "DEMO_ERR_PLAYBACK" : bsp_status_name(status);
}

void *demo_array(size_t count, size_t size)
{
    if (size && count > SIZE_MAX / size)
        return NULL;
    size_t bytes = count * size;
    return malloc(bytes ? bytes : 1);
}

int demo_reserve(void **array, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap)
        return 0;
    size_t n = *cap ? *cap : 16;
    while (n < need) {
        if (n > SIZE_MAX / 2)
            return -1;
        n *= 2;
    }
    if (elem && n > SIZE_MAX / elem)
        return -1;
    void *p = realloc(*array, n * elem);
    if (!p)
        return -1;
    *array = p;
    *cap = n;
    return 0;
}

unsigned char *demo_read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    unsigned char *buf = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
        void *b = buf;
        if (demo_reserve(&b, &cap, n + 65536, 1) != 0) {
            free(buf);
            fclose(f);
            return NULL;
        }
        buf = b;
        size_t got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (got == 0)
            break;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(buf);
        return NULL;
    }
    *len = n;
    return buf;
}
