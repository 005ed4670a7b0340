/* Helpers shared by the tests: a counting allocator, a seeded generator,
 * file reading. */
#ifndef BSP_TESTUTIL_H
#define BSP_TESTUTIL_H

#include "bsphull.h"

#include <stddef.h>
#include <stdint.h>

/* Counting allocator: install, run, assert live bytes are zero. */
void bsp_test_counter_install(void);
void bsp_test_counter_reset(void);
size_t bsp_test_counter_live_bytes(void);
size_t bsp_test_counter_live_blocks(void);
size_t bsp_test_counter_peak_bytes(void);
/* After n more successful allocations, every further one fails (-1: never). */
void bsp_test_counter_fail_after(long n);

/* splitmix64-seeded xorshift generator: deterministic across platforms. */
typedef struct bsp_test_rng { uint64_t s; } bsp_test_rng;
void bsp_test_rng_seed(bsp_test_rng *r, uint64_t seed);
uint64_t bsp_test_rng_next(bsp_test_rng *r);
double bsp_test_rng_uniform(bsp_test_rng *r, double lo, double hi); /* [lo, hi) */
int bsp_test_rng_int(bsp_test_rng *r, int lo, int hi);              /* [lo, hi] */

/* p moved onto the plane normal . x = dist (solved for the normal's
 * largest component, the other two kept), then 0 or 1 float step off it
 * either way: the hardest place for a side test. */
void bsp_test_onto_plane(const float normal[3], float dist, bsp_test_rng *r, float p[3]);

/* Whole file into a NUL-terminated buffer (free()); NULL if unreadable. */
char *bsp_test_read_file(const char *path, size_t *len);

/* For the benchmarks: BSP_SPLITTER_BALANCE when the environment's
 * BSP_SPLITTER is "balance", else BSP_SPLITTER_SAH (the default), so that
 * `make bench-splitters` runs the same benchmarks once per splitter. */
int bsp_bench_splitter(void);
/* Its name ("sah", "balance"). */
const char *bsp_bench_splitter_name(void);

/* The .map file at path compiled with the default options; NULL (the
 * reason printed) when it cannot be read or compiled. */
bsp_model *bsp_test_compile_file(const char *path);
/* A level of levelgen's defaults with num_brushes brushes from seed,
 * compiled with the default options; NULL (the reason printed) if not. */
bsp_model *bsp_test_compile_levelgen(uint64_t seed, int num_brushes);
/* A terrain of levelgen's defaults with cells x cells quads from seed,
 * compiled with the default options; NULL (the reason printed) if not. */
bsp_model *bsp_test_compile_terrain(uint64_t seed, int cells);

#endif
