/* Near-plane soak: sweeps aimed within a few float steps of every node
 * plane of E1M1 and of a generated terrain, from near and from up to
 * 131,072 units away (tests/support/nearplane.c says what is checked).
 * Usage: soak_nearplane [traces per level] [seed]; prints name=value lines
 * and exits 1 when any sweep or move broke a promise. Run from tests/. */
#include "bsphull.h"
#include "bsphull_compile.h"
#include "nearplane.h"
#include "testutil.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>

/* Violations on one level, or -1 when it could not run. */
static int64_t soak_level(const char *name, const char *text, size_t len, uint64_t n, uint64_t seed)
{
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    if (!m) {
        fprintf(stderr, "%s: %s\n", name, err.message);
        return -1;
    }
    bsp_nearplane_stats st = {0};
    if (bsp_nearplane_run(m, seed, n, &st) != 0) {
        fprintf(stderr, "%s: out of memory\n", name);
        bsp_model_free(m);
        return -1;
    }
    printf("nearplane_%s_traces=%" PRIu64 "\n", name, st.traces);
    printf("nearplane_%s_hits=%" PRIu64 "\n", name, st.hits);
    printf("nearplane_%s_start_solid=%" PRIu64 "\n", name, st.start_solid);
    printf("nearplane_%s_moves=%" PRIu64 "\n", name, st.moves);
    printf("nearplane_%s_violations=%" PRIu64 "\n", name, st.violations);
    if (st.violations)
        printf("nearplane_%s_first_bad=seed %" PRIu64 " index %" PRIu64
               " hull %d: %.9g %.9g %.9g -> %.9g %.9g %.9g\n",
               name, seed, st.first_bad, st.bad_hull, st.bad_start[0], st.bad_start[1],
               st.bad_start[2], st.bad_end[0], st.bad_end[1], st.bad_end[2]);
    fflush(stdout);
    bsp_model_free(m);
    return (int64_t)st.violations;
}

int main(int argc, char **argv)
{
    uint64_t n = argc > 1 ? strtoull(argv[1], NULL, 10) : 50000000u; /* 10^8 in all */
    uint64_t seed = argc > 2 ? strtoull(argv[2], NULL, 10) : 9;
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    if (!text) {
        fprintf(stderr, "data/e1m1.map: cannot read (run from tests/)\n");
        return 1;
    }
    int64_t a = soak_level("e1m1", text, len, n, seed);
    free(text);
    text = bsp_nearplane_level(seed, &len);
    int64_t b = text ? soak_level("terrain", text, len, n, seed + 1) : -1;
    free(text);
    if (a < 0 || b < 0)
        return 1;
    printf("nearplane_traces=%" PRIu64 "\nnearplane_violations=%" PRId64 "\n", 2 * n, a + b);
    return a + b != 0;
}
