/* Little-endian field access for the binary files (.bsph, demo playback):
 * byte by byte, so the files read the same on any host byte order. */
#ifndef BSP_BYTES_H
#define BSP_BYTES_H

#include <stdint.h>
#include <string.h>

static inline void bsp_put_u32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)v;
    p[1] = (unsigned char)(v >> 8);
    p[2] = (unsigned char)(v >> 16);
    p[3] = (unsigned char)(v >> 24);
}

static inline uint32_t bsp_get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static inline void bsp_put_u64(unsigned char *p, uint64_t v)
{
    bsp_put_u32(p, (uint32_t)v);
    bsp_put_u32(p + 4, (uint32_t)(v >> 32));
}

static inline uint64_t bsp_get_u64(const unsigned char *p)
{
    return (uint64_t)bsp_get_u32(p) | (uint64_t)bsp_get_u32(p + 4) << 32;
}

static inline void bsp_put_f32(unsigned char *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, 4);
    bsp_put_u32(p, v);
}

static inline float bsp_get_f32(const unsigned char *p)
{
    uint32_t v = bsp_get_u32(p);
    float f;
    memcpy(&f, &v, 4);
    return f;
}

static inline void bsp_put_i32(unsigned char *p, int32_t v)
{
    bsp_put_u32(p, (uint32_t)v);
}

static inline int32_t bsp_get_i32(const unsigned char *p)
{
    uint32_t v = bsp_get_u32(p);
    int32_t i;
    memcpy(&i, &v, 4);
    return i;
}

#endif
