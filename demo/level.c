/* The embedded level: the Makefile compiles demo/level.map with the tool
 * and turns the .bsph into level_bsph.inc with od and sed (xxd is not on
 * every machine). */
#include "level.h"

static const unsigned char demo_level_bytes[] = {
#include "level_bsph.inc"
};

bsp_model *demo_level_load(const char *path, bsp_error *err)
{
    if (path)
        return bsp_model_load(path, err);
    return bsp_model_from_memory(demo_level_bytes, sizeof demo_level_bytes, err);
}
