/* Small helpers of the demo programs: error messages in a bsp_error,
 * growing arrays, little-endian fields of the playback file, whole-file
 * reads. The demo is a user of bsphull.h like a game, so it keeps its
 * own. */
#ifndef DEMO_UTIL_H
#define DEMO_UTIL_H

#include "bsphull.h"

#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* The status of a malformed playback file (not one of the library's). */
#define DEMO_ERR_PLAYBACK 1000

/* Fills err (may be NULL) and returns status, for `return demo_fail(...)`. */
#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
int demo_fail(bsp_error *err, int status, const char *fmt, ...);
void demo_error_clear(bsp_error *err);
/* The library's status name, or "DEMO_ERR_PLAYBACK". */
const char *demo_status_name(int status);

/* count * size bytes (uninitialised), NULL on overflow or failure. */
void *demo_array(size_t count, size_t size);
/* Grows *array (of *cap elements of elem bytes) to hold at least need,
 * doubling; 0 on success, -1 on failure (the array is kept). */
int demo_reserve(void **array, size_t *cap, size_t need, size_t elem);

/* A whole file in a fresh malloc'd buffer; NULL when it cannot be read. */
unsigned char *demo_read_file(const char *path, size_t *len);

static inline void demo_put_u32(unsigned char *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (unsigned char)(v >> (8 * i));
}

static inline uint32_t demo_get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static inline void demo_put_f32(unsigned char *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, 4);
    demo_put_u32(p, v);
}

static inline float demo_get_f32(const unsigned char *p)
{
    uint32_t v = demo_get_u32(p);
    float f;
    memcpy(&f, &v, 4);
    return f;
}

#endif
