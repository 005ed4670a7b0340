/* The default demo level, demo/level.map, embedded in the programs. */
#ifndef BSP_DEMO_LEVEL_H
#define BSP_DEMO_LEVEL_H

#include <stddef.h>

/* The .map text (not NUL-terminated in general; use *len). */
const char *bsp_demo_level_text(size_t *len);

#endif
