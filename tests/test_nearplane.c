/* Property test of src/trace.c and src/move.c: sweeps aimed within a few
 * float steps of every node plane of E1M1 and of a generated terrain, from
 * near and from up to 131,072 units away, keep their promises (a sweep
 * without a hit ends exactly at its end, which is free; one with a hit
 * ends free; a move ends free). 10^6 sweeps here; `make soak` runs 10^8. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>

#include "bsphull_compile.h"
#include "nearplane.h"
#include "testutil.h"

#define NEARPLANE_TRACES 500000 /* per level */

static void run_level(const char *name, char *text, size_t len, uint64_t seed)
{
    assert_non_null(text);
    bsp_error err;
    bsp_model *m = bsp_compile_map(text, len, NULL, &err);
    free(text);
    assert_non_null(m);
    bsp_nearplane_stats st = {0};
    assert_int_equal(bsp_nearplane_run(m, seed, NEARPLANE_TRACES, &st), 0);
    if (st.violations)
        printf("%s: %" PRIu64 " violations, first: seed %" PRIu64 " index %" PRIu64
               " hull %d: %.9g %.9g %.9g -> %.9g %.9g %.9g\n",
               name, st.violations, seed, st.first_bad, st.bad_hull, st.bad_start[0],
               st.bad_start[1], st.bad_start[2], st.bad_end[0], st.bad_end[1], st.bad_end[2]);
    assert_true(st.violations == 0);
    assert_true(st.traces == NEARPLANE_TRACES);
    /* the sample is not degenerate: all kinds of outcome occur often */
    assert_true(st.hits > NEARPLANE_TRACES / 10 && st.hits < NEARPLANE_TRACES * 9 / 10);
    assert_true(st.start_solid > NEARPLANE_TRACES / 20);
    assert_true(st.moves > NEARPLANE_TRACES / 20);
    bsp_model_free(m);
}

static void test_e1m1_near_planes(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_test_read_file("data/e1m1.map", &len);
    run_level("e1m1", text, len, 77);
}

static void test_terrain_near_planes(void **state)
{
    (void)state;
    size_t len;
    char *text = bsp_nearplane_level(78, &len);
    run_level("terrain", text, len, 78);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_e1m1_near_planes),
        cmocka_unit_test(test_terrain_near_planes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
