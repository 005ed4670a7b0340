/* The default demo level, demo/level.map, embedded in the programs. */
#ifndef BSP_DEMO_LEVEL_H
#define BSP_DEMO_LEVEL_H

#include <stddef.h>

/* The .map text (not NUL-terminated in general; use *len). */
const char *bsp_demo_level_text(size_t *len);
/* A whole file in a fresh bsp_mem buffer (free with bsp_mem_free), for
 * levels given with --map; NULL when it cannot be read. */
char *bsp_demo_read_file(const char *path, size_t *len);

#endif
