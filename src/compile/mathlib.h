/* Small vector helpers in double precision for the compile side. */
#ifndef BSP_MATHLIB_H
#define BSP_MATHLIB_H

#include <math.h>

static inline double bsp_dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void bsp_sub3(const double a[3], const double b[3], double out[3])
{
    out[0] = a[0] - b[0];
    out[1] = a[1] - b[1];
    out[2] = a[2] - b[2];
}

static inline void bsp_cross3(const double a[3], const double b[3], double out[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

/* Normalises v in place; returns its former length (0 leaves v as is). */
static inline double bsp_normalize3(double v[3])
{
    double len = sqrt(bsp_dot3(v, v));
    if (len > 0) {
        v[0] /= len;
        v[1] /= len;
        v[2] /= len;
    }
    return len;
}

#endif
