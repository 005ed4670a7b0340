/* libFuzzer target: bsp_model_from_q3_bsp on arbitrary bytes, compiled for
 * the point hull and one box (to keep a run fast). A model that compiles
 * is queried at points from its planes and the input, and must
 * re-serialise as a .bsph that loads. Seeds: a few brushes of the tests'
 * OpenArena level with only the lumps the reader reads. Any failed check
 * traps. */
#include "bsphull_compile.h"

#include <stdint.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void bsp_fuzz_check(int ok)
{
    if (!ok)
        __builtin_trap();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    bsp_compile_options o = bsp_default_compile_options();
    o.num_hulls = 2;
    bsp_q3_options q3 = bsp_default_q3_options();
    q3.patch_tolerance = 64; /* coarse facets: a crafted patch stays fast */
    bsp_error err;
    bsp_model *m = bsp_model_from_q3_bsp(data, size, &o, &q3, &err);
    if (!m) {
        bsp_fuzz_check(err.status != BSP_OK && err.message[0] != '\0');
        return 0;
    }
    bsp_model_info info = bsp_model_get_info(m);
    for (int s = 0; s < info.num_submodels && s < 4; s++)
        for (int k = 0; k < info.num_hulls; k++) {
            const bsp_hull *h = bsp_model_hull(m, s, k);
            bsp_fuzz_check(h != NULL);
            for (int i = 0; i < 8; i++) {
                float p[3];
                for (int c = 0; c < 3; c++) {
                    if (info.num_planes > 0 && i < 4) {
                        const bsp_plane *pl = &bsp_model_planes(m)[(size_t)i % (size_t)info.num_planes];
                        p[c] = pl->normal[c] * pl->dist;
                    } else if (size >= 4) {
                        memcpy(&p[c], data + ((size_t)i * 12 + (size_t)c * 4) % (size - 3), 4);
                    } else {
                        p[c] = (float)i;
                    }
                }
                int c = bsp_point_contents(m, h, p);
                bsp_fuzz_check(c <= BSP_CONTENTS_EMPTY && c >= BSP_CONTENTS_SKY);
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
