#include "testutil.h"

#include "bsphull.h"
#include "bsphull_compile.h"
#include "levelgen.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static size_t counter_live, counter_blocks, counter_peak;
static long counter_fail_after = -1;

static void *counter_alloc(size_t size, void *user)
{
    (void)user;
    if (counter_fail_after == 0)
        return NULL;
    if (counter_fail_after > 0)
        counter_fail_after--;
    unsigned char *p = malloc(size + 16);
    if (!p)
        return NULL;
    memcpy(p, &size, sizeof size);
    counter_live += size;
    counter_blocks++;
    if (counter_live > counter_peak)
        counter_peak = counter_live;
    return p + 16;
}

static void counter_free(void *ptr, void *user)
{
    (void)user;
    if (!ptr)
        return;
    unsigned char *p = (unsigned char *)ptr - 16;
    size_t size;
    memcpy(&size, p, sizeof size);
    counter_live -= size;
    counter_blocks--;
    free(p);
}

void bsp_test_counter_install(void)
{
    bsp_allocator a = {counter_alloc, counter_free, NULL};
    bsp_set_allocator(&a);
}

void bsp_test_counter_reset(void)
{
    counter_live = counter_blocks = counter_peak = 0;
    counter_fail_after = -1;
}

size_t bsp_test_counter_live_bytes(void) { return counter_live; }
size_t bsp_test_counter_live_blocks(void) { return counter_blocks; }
size_t bsp_test_counter_peak_bytes(void) { return counter_peak; }
void bsp_test_counter_fail_after(long n) { counter_fail_after = n; }

void bsp_test_rng_seed(bsp_test_rng *r, uint64_t seed)
{
    uint64_t z = seed + 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    r->s = (z ^ (z >> 31)) | 1;
}

uint64_t bsp_test_rng_next(bsp_test_rng *r)
{
    uint64_t x = r->s;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    r->s = x;
    return x * 0x2545F4914F6CDD1Dull;
}

double bsp_test_rng_uniform(bsp_test_rng *r, double lo, double hi)
{
    double u = (double)(bsp_test_rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
    return lo + (hi - lo) * u;
}

int bsp_test_rng_int(bsp_test_rng *r, int lo, int hi)
{
    uint64_t span = (uint64_t)((int64_t)hi - lo) + 1;
    return lo + (int)(bsp_test_rng_next(r) % span);
}

void bsp_test_onto_plane(const float normal[3], float dist, bsp_test_rng *r, float p[3])
{
    int a = 0;
    for (int c = 1; c < 3; c++)
        if (fabsf(normal[c]) > fabsf(normal[a]))
            a = c;
    double rest = dist;
    for (int c = 0; c < 3; c++)
        if (c != a)
            rest -= (double)normal[c] * p[c];
    p[a] = (float)(rest / normal[a]);
    int step = bsp_test_rng_int(r, -1, 1);
    if (step)
        p[a] = nextafterf(p[a], step * INFINITY);
}

char *bsp_test_read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap + 1);
    size_t got;
    while (buf && (got = fread(buf + n, 1, cap - n, f)) > 0) {
        n += got;
        if (n == cap) {
            char *nb = realloc(buf, cap * 2 + 1);
            if (!nb) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = nb;
            cap *= 2;
        }
    }
    fclose(f);
    if (!buf)
        return NULL;
    buf[n] = '\0';
    if (len)
        *len = n;
    return buf;
}

bsp_model *bsp_test_compile_file(const char *path)
{
    size_t len;
    char *text = bsp_test_read_file(path, &len);
    if (!text) {
        printf("%s: cannot read\n", path);
        return NULL;
    }
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    if (!m)
        printf("%s: %s\n", path, err.message);
    free(text);
    return m;
}

/* The generated text of `what` from seed compiled with the default options
 * and freed; NULL (the reason printed) if there is none or it fails. */
static bsp_model *bsp_test_compile_generated(const char *what, uint64_t seed, char *text, size_t len)
{
    if (!text) {
        printf("%s seed %llu: no level\n", what, (unsigned long long)seed);
        return NULL;
    }
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    if (!m)
        printf("%s seed %llu: %s\n", what, (unsigned long long)seed, err.message);
    free(text);
    return m;
}

bsp_model *bsp_test_compile_levelgen(uint64_t seed, int num_brushes)
{
    bsp_levelgen_options o = bsp_levelgen_defaults();
    o.num_brushes = num_brushes;
    size_t len = 0;
    char *text = bsp_levelgen(seed, &o, &len);
    return bsp_test_compile_generated("levelgen", seed, text, len);
}

bsp_model *bsp_test_compile_terrain(uint64_t seed, int cells)
{
    bsp_terrain_options o = bsp_terrain_defaults();
    o.cells = cells;
    size_t len = 0;
    char *text = bsp_levelgen_terrain(seed, &o, &len);
    return bsp_test_compile_generated("terrain", seed, text, len);
}

int bsp_bench_splitter(void)
{
    const char *s = getenv("BSP_SPLITTER");
    return s && strcmp(s, "balance") == 0 ? BSP_SPLITTER_BALANCE : BSP_SPLITTER_SAH;
}

const char *bsp_bench_splitter_name(void)
{
    return bsp_bench_splitter() == BSP_SPLITTER_BALANCE ? "balance" : "sah";
}
