/* Sweeps of boxes without a compiled hull (src/runtime/brushtrace.c) per
 * second per core: random boxes from 8x8x8 to Quake's player box, short
 * (1-40 units) and long (between two free points) sweeps, on E1M1, a
 * terrain level and, when BSP_BENCH_OA names a compiled OpenArena level
 * (make bench builds oa_dm1 from openarena-data's pak1-maps.pk3 when it is
 * installed), that one; beside the compiled player hull's sweep and
 * Quake's nearest larger hull (BSP_BOX_NEAREST_LARGER) on the same
 * segments. The ratio is to a reference figure for Quake 3's CM_BoxTrace
 * (ioquake3) on three Nexuiz levels: 2.0-2.6 M/s short, 0.41-0.63 M/s
 * long; divided by the top of each range. Prints name=value lines;
 * BSP_BENCH_SCALE (default 1) scales the time spent. */
#include "bsphull_compile.h"
#include "levelgen.h"
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define BSP_ANCHOR_SHORT 2.6 /* M/s, CM_BoxTrace's best short figure */
#define BSP_ANCHOR_LONG 0.63 /* M/s, its best long figure */
#define BSP_NUM_SEGS 20000

static double bsp_bench_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double bsp_bench_scale(void)
{
    const char *s = getenv("BSP_BENCH_SCALE");
    double v = s ? atof(s) : 1.0;
    return v > 0 ? v : 1.0;
}

static volatile double bsp_bench_sink;

static const float player_mins[3] = {-16, -16, -24}, player_maxs[3] = {16, 16, 32};

typedef struct bsp_bench_seg {
    float a[3], b[3];
    float mins[3], maxs[3];
} bsp_bench_seg;

static int bsp_bench_free(const bsp_model *m, const float p[3])
{
    const bsp_hull *h0 = bsp_model_hull(m, 0, 0);
    const bsp_hull *hp = bsp_model_hull_for_box(m, 0, player_mins, player_maxs);
    int c0 = bsp_point_contents(m, h0, p), cp = bsp_point_contents(m, hp, p);
    return c0 != BSP_CONTENTS_SOLID && c0 != BSP_CONTENTS_SKY && cp == BSP_CONTENTS_EMPTY;
}

/* A point free for the player box, hence for every box inside it. */
static void bsp_bench_point(const bsp_model *m, bsp_test_rng *r, const float lo[3], const float hi[3], float p[3])
{
    for (int tries = 0; tries < 100000; tries++) {
        for (int k = 0; k < 3; k++)
            p[k] = (float)bsp_test_rng_uniform(r, lo[k], hi[k]);
        if (bsp_bench_free(m, p))
            return;
    }
}

/* Boxes from 8x8x8 up to the player's: half sizes 4..16 across, the
 * bottom 4..24 and the top 4..32 from the origin. */
static void bsp_bench_make(const bsp_model *m, int longs, uint64_t seed, bsp_bench_seg *sg)
{
    float lo[3], hi[3];
    bsp_model_submodel_bounds(m, 0, lo, hi);
    bsp_test_rng r;
    bsp_test_rng_seed(&r, seed);
    for (int i = 0; i < BSP_NUM_SEGS; i++) {
        bsp_bench_seg *s = &sg[i];
        for (int k = 0; k < 2; k++) {
            float h = (float)bsp_test_rng_uniform(&r, 4, 16);
            s->mins[k] = -h;
            s->maxs[k] = h;
        }
        s->mins[2] = -(float)bsp_test_rng_uniform(&r, 4, 24);
        s->maxs[2] = (float)bsp_test_rng_uniform(&r, 4, 32);
        bsp_bench_point(m, &r, lo, hi, s->a);
        if (longs) {
            bsp_bench_point(m, &r, lo, hi, s->b);
        } else {
            double d[3], l;
            do {
                for (int k = 0; k < 3; k++)
                    d[k] = bsp_test_rng_uniform(&r, -1, 1);
                l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            } while (l < 0.1 || l > 1);
            double len = bsp_test_rng_uniform(&r, 1, 40);
            for (int k = 0; k < 3; k++)
                s->b[k] = (float)(s->a[k] + d[k] / l * len);
        }
    }
}

enum { BSP_KIND_ANY, BSP_KIND_PLAYER, BSP_KIND_LARGER, BSP_KINDS };

/* Sweeps per second of one kind over the segments. */
static double bsp_bench_rate(const bsp_model *m, const bsp_bench_seg *sg, int kind, double seconds, int *hits)
{
    bsp_trace_options larger = bsp_default_trace_options();
    larger.box_hulls = BSP_BOX_NEAREST_LARGER;
    long count = 0;
    double sum = 0, t0 = bsp_bench_now(), t;
    *hits = 0;
    do {
        for (int i = 0; i < BSP_NUM_SEGS; i++) {
            const bsp_bench_seg *s = &sg[i];
            bsp_trace tr;
            if (kind == BSP_KIND_ANY)
                tr = bsp_trace_box(m, 0, s->mins, s->maxs, s->a, s->b);
            else if (kind == BSP_KIND_PLAYER)
                tr = bsp_trace_box(m, 0, player_mins, player_maxs, s->a, s->b);
            else
                tr = bsp_trace_box_ex(m, 0, s->mins, s->maxs, s->a, s->b, &larger);
            sum += tr.fraction;
            if (count < BSP_NUM_SEGS)
                *hits += tr.fraction < 1.0f;
            count++;
        }
        t = bsp_bench_now() - t0;
    } while (t < seconds);
    bsp_bench_sink += sum;
    return (double)count / t;
}

static void bsp_bench_level(const char *name, const bsp_model *m, double scale)
{
    static const char *len_names[2] = {"short", "long"};
    static const char *kind_names[BSP_KINDS] = {"anybox", "player_hull", "nearest_larger"};
    bsp_model_info info = bsp_model_get_info(m);
    printf("anybox_brushes_%s=%d\n", name, info.num_brushes);
    bsp_bench_seg *sg = malloc(BSP_NUM_SEGS * sizeof *sg);
    if (!sg)
        return;
    for (int li = 0; li < 2; li++) {
        bsp_bench_make(m, li, 3000 + (uint64_t)li, sg);
        double rate[BSP_KINDS];
        for (int k = 0; k < BSP_KINDS; k++) {
            int hits;
            rate[k] = bsp_bench_rate(m, sg, k, 0.3 * scale, &hits);
            printf("%s_%s_%s=%.2f Mtraces/s\n", kind_names[k], len_names[li], name, rate[k] / 1e6);
            printf("%s_hit_rate_%s_%s=%.3f\n", kind_names[k], len_names[li], name, (double)hits / BSP_NUM_SEGS);
        }
        double anchor = li ? BSP_ANCHOR_LONG : BSP_ANCHOR_SHORT;
        printf("anybox_%s_%s_over_cm_boxtrace=%.2f x (anchor %.2f M/s)\n", len_names[li], name,
               rate[BSP_KIND_ANY] / 1e6 / anchor, anchor);
        printf("anybox_%s_%s_over_player_hull=%.2f x\n", len_names[li], name,
               rate[BSP_KIND_ANY] / rate[BSP_KIND_PLAYER]);
    }
    free(sg);
}

static bsp_model *bsp_bench_compile(char *text, size_t len)
{
    bsp_error err;
    bsp_compile_options o = bsp_default_compile_options();
    o.store_faces = 0;
    bsp_model *m = text ? bsp_compile_map(text, len, &o, &err) : NULL;
    if (text && !m)
        fprintf(stderr, "bench_anybox: %s\n", err.message);
    free(text);
    return m;
}

int main(void)
{
    double scale = bsp_bench_scale();
    size_t len = 0;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    bsp_model *m = bsp_bench_compile(text, len);
    if (!m)
        return 1;
    bsp_bench_level("e1m1", m, scale);
    bsp_model_free(m);

    text = bsp_levelgen_terrain(7, NULL, &len);
    m = bsp_bench_compile(text, len);
    if (!m)
        return 1;
    bsp_bench_level("terrain", m, scale);
    bsp_model_free(m);

    const char *oa = getenv("BSP_BENCH_OA");
    bsp_error err;
    m = oa && *oa ? bsp_model_load(oa, &err) : NULL;
    if (m) {
        bsp_bench_level("oa_dm1", m, scale);
        bsp_model_free(m);
    } else {
        printf("skipping anybox on oa_dm1: %s\n",
               oa && *oa ? err.message : "no BSP_BENCH_OA (install openarena-data, then make bench)");
    }
    return 0;
}
