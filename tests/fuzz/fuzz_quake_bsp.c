/* libFuzzer target: bsp_model_from_quake_bsp on arbitrary bytes. A model
 * that imports is queried (point contents and a sweep per hull at points
 * taken from its planes and from the input) and must re-serialise as a
 * .bsph that loads. Seeds: the tests' qbsp levels with only the lumps
 * collision reads (planes, nodes, clipnodes, leafs, models). Any failed
 * check traps. */
#include "bsphull_compile.h"
#include "model.h"

#include <stdint.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void bsp_fuzz_check(int ok)
{
    if (!ok)
        __builtin_trap();
}

static void bsp_fuzz_point(const bsp_model *m, int i, const uint8_t *data, size_t size, float p[3])
{
    bsp_model_info info = bsp_model_get_info(m);
    for (int c = 0; c < 3; c++) {
        if (i < 8 && info.num_planes > 0) {
            const bsp_plane *pl = &bsp_model_planes(m)[(size_t)i % (size_t)info.num_planes];
            p[c] = pl->normal[c] * pl->dist + (float)(i - 4);
        } else if (size >= 4) {
            memcpy(&p[c], data + ((size_t)i * 12 + (size_t)c * 4) % (size - 3), 4);
        } else {
            p[c] = (float)i;
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    bsp_error err;
    bsp_model *m = bsp_model_from_quake_bsp(data, size, &err);
    if (!m) {
        bsp_fuzz_check(err.status != BSP_OK && err.message[0] != '\0');
        return 0;
    }
    bsp_model_info info = bsp_model_get_info(m);
    for (int s = 0; s < info.num_submodels && s < 4; s++)
        for (int k = 0; k < info.num_hulls; k++) {
            const bsp_hull *h = bsp_model_hull(m, s, k);
            bsp_fuzz_check(h != NULL);
            for (int i = 0; i < 12; i++) {
                float a[3], b[3];
                bsp_fuzz_point(m, i, data, size, a);
                bsp_fuzz_point(m, i + 1, data, size, b);
                int c = bsp_point_contents(m, h, a);
                bsp_fuzz_check(c <= BSP_CONTENTS_EMPTY && c >= BSP_CONTENTS_SKY);
                bsp_trace t = bsp_trace_line(m, h, a, b);
                bsp_fuzz_check(t.status != BSP_OK || (t.fraction >= 0 && t.fraction <= 1));
            }
        }
    void *image = NULL;
    size_t isize = bsp_model_to_memory(m, &image, &err);
    bsp_fuzz_check(isize > 0);
    bsp_model *again = bsp_model_from_memory(image, isize, &err);
    bsp_fuzz_check(again != NULL);
    bsp_model_free(again);
    bsp_free(image);
    bsp_model_free(m);
    return 0;
}
