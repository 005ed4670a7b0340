/* libFuzzer target: bsp_model_from_memory on arbitrary bytes, and on the
 * same bytes with the checksum made right (so that mutations reach the
 * structural checks instead of stopping at the checksum). A model that
 * loads is queried: point contents at fixed points, on its planes and from
 * the input, single against many, and the image must re-serialise and
 * reload identically. Any disagreement traps. */
#include "bsphull.h"
#include "bsphull_compile.h"
#include "model.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define BSP_FUZZ_POINTS 64

static void bsp_fuzz_check(int ok)
{
    if (!ok)
        __builtin_trap();
}

static void bsp_fuzz_queries(const bsp_model *m, const uint8_t *data, size_t size)
{
    bsp_model_info info = bsp_model_get_info(m);
    float pts[3 * BSP_FUZZ_POINTS];
    for (int i = 0; i < BSP_FUZZ_POINTS; i++) {
        for (int c = 0; c < 3; c++) {
            float v;
            if (i < 8) {
                v = (float)(((i >> c) & 1) ? 1000 : -1000);
            } else if (i < 40 && info.num_planes > 0) {
                const bsp_plane *p = &bsp_model_planes(m)[(size_t)i % (size_t)info.num_planes];
                v = p->normal[c] * p->dist; /* on (or next to) the plane */
            } else if (size >= 4) {
                size_t at = ((size_t)i * 12 + (size_t)c * 4) % (size - 3);
                memcpy(&v, data + at, 4); /* anything, NaN and Inf included */
            } else {
                v = (float)i;
            }
            pts[3 * i + c] = v;
        }
    }
    int many[BSP_FUZZ_POINTS];
    for (int s = 0; s < info.num_submodels; s++) {
        for (int k = 0; k < info.num_hulls; k++) {
            const bsp_hull *h = bsp_model_hull(m, s, k);
            bsp_fuzz_check(h != NULL && bsp_model_owns_hull(m, h));
            const bsp_hull *same = bsp_model_hull_for_box(m, s, h->mins, h->maxs);
            bsp_fuzz_check(same != NULL);
            for (int c = 0; c < 3; c++)
                bsp_fuzz_check(fabsf(same->mins[c] - h->mins[c]) <= BSP_HULL_BOX_TOLERANCE &&
                               fabsf(same->maxs[c] - h->maxs[c]) <= BSP_HULL_BOX_TOLERANCE);
            bsp_point_contents_many(m, h, pts, BSP_FUZZ_POINTS, many);
            for (int i = 0; i < BSP_FUZZ_POINTS; i++) {
                int c = bsp_point_contents(m, h, pts + 3 * i);
                bsp_fuzz_check(c == many[i]);
                bsp_fuzz_check(c <= BSP_CONTENTS_EMPTY && c >= BSP_CONTENTS_SKY);
            }
        }
        float mins[3], maxs[3];
        bsp_fuzz_check(bsp_model_submodel_bounds(m, s, mins, maxs) == BSP_OK);
    }
}

static void bsp_fuzz_one(const uint8_t *data, size_t size)
{
    bsp_error err;
    bsp_model *m = bsp_model_from_memory(data, size, &err);
    if (!m) {
        bsp_fuzz_check(err.status != BSP_OK && err.message[0] != '\0');
        return;
    }
    bsp_fuzz_queries(m, data, size);
    void *image = NULL;
    size_t isize = bsp_model_to_memory(m, &image, &err);
    bsp_fuzz_check(isize > 0);
    bsp_model *again = bsp_model_from_memory(image, isize, &err);
    bsp_fuzz_check(again != NULL);
    void *image2 = NULL;
    bsp_fuzz_check(bsp_model_to_memory(again, &image2, &err) == isize);
    bsp_fuzz_check(memcmp(image, image2, isize) == 0);
    bsp_free(image2);
    bsp_free(image);
    bsp_model_free(again);
    bsp_model_free(m);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    bsp_fuzz_one(data, size);
    if (size >= BSP_FILE_OFS_CHECKSUM + 4) {
        uint8_t *copy = malloc(size);
        if (!copy)
            return 0;
        memcpy(copy, data, size);
        uint32_t crc = bsp_file_checksum(copy, size);
        for (int i = 0; i < 4; i++)
            copy[BSP_FILE_OFS_CHECKSUM + i] = (uint8_t)(crc >> (8 * i));
        bsp_fuzz_one(copy, size);
        free(copy);
    }
    return 0;
}
