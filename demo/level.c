/* demo/level.map as bytes: the Makefile turns it into level_map.inc with
 * od and sed (xxd is not on every machine). */
#include "level.h"

static const unsigned char bsp_demo_level_bytes[] = {
#include "level_map.inc"
};

const char *bsp_demo_level_text(size_t *len)
{
    if (len)
        *len = sizeof bsp_demo_level_bytes;
    return (const char *)bsp_demo_level_bytes;
}
