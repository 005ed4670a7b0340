/* demo/level.map as bytes: the Makefile turns it into level_map.inc with
 * od and sed (xxd is not on every machine). */
#include "level.h"

#include "mem.h"

#include <stdio.h>

static const unsigned char bsp_demo_level_bytes[] = {
#include "level_map.inc"
};

const char *bsp_demo_level_text(size_t *len)
{
    if (len)
        *len = sizeof bsp_demo_level_bytes;
    return (const char *)bsp_demo_level_bytes;
}

char *bsp_demo_read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    char *buf = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
        if (bsp_mem_reserve((void **)&buf, &cap, n + 65536, 1) != 0) {
            bsp_mem_free(buf);
            fclose(f);
            return NULL;
        }
        size_t got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (got == 0)
            break;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        bsp_mem_free(buf);
        return NULL;
    }
    *len = n;
    return buf;
}
