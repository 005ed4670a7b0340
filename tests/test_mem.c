/* Allocator hooks and error helpers (src/runtime/mem.c). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <string.h>

#include "mem.h"
#include "testutil.h"

static void test_counting_allocator_sees_every_byte(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    void *a = bsp_mem_alloc(100);
    void *b = bsp_mem_calloc(10, 8);
    assert_non_null(a);
    assert_non_null(b);
    assert_true(bsp_test_counter_live_bytes() >= 180);
    a = bsp_mem_realloc(a, 1000);
    assert_non_null(a);
    bsp_mem_free(a);
    bsp_mem_free(b);
    assert_int_equal(bsp_test_counter_live_bytes(), 0);
    assert_int_equal(bsp_test_counter_live_blocks(), 0);
    bsp_set_allocator(NULL);
}

static void test_array_overflow_is_refused(void **state)
{
    (void)state;
    assert_null(bsp_mem_array(SIZE_MAX / 2, 4));
    assert_null(bsp_mem_alloc(SIZE_MAX - 3));
}

static void test_reserve_grows_and_keeps_contents(void **state)
{
    (void)state;
    int *v = NULL;
    size_t cap = 0;
    for (int i = 0; i < 1000; i++) {
        assert_int_equal(bsp_mem_reserve((void **)&v, &cap, (size_t)i + 1, sizeof *v), 0);
        v[i] = i;
    }
    assert_true(cap >= 1000);
    for (int i = 0; i < 1000; i++)
        assert_int_equal(v[i], i);
    bsp_mem_free(v);
}

static void test_fail_fills_error(void **state)
{
    (void)state;
    bsp_error err;
    int s = bsp_fail(&err, BSP_ERR_PARSE, 12, "expected '%s'", "(");
    assert_int_equal(s, BSP_ERR_PARSE);
    assert_int_equal(err.status, BSP_ERR_PARSE);
    assert_int_equal(err.line, 12);
    assert_string_equal(err.message, "expected '('");
    assert_int_equal(bsp_fail(NULL, BSP_ERR_IO, 0, "x"), BSP_ERR_IO);
    assert_string_equal(bsp_status_name(BSP_ERR_CHECKSUM), "BSP_ERR_CHECKSUM");
    assert_string_equal(bsp_status_name(-5), "BSP_ERR_UNKNOWN");
    assert_string_equal(bsp_status_name(BSP_ERR_FACE), "BSP_ERR_FACE");
    assert_string_equal(bsp_status_name(BSP_STATUS_COUNT - 1), "BSP_ERR_FACE");
    assert_string_equal(bsp_status_name(BSP_STATUS_COUNT), "BSP_ERR_UNKNOWN");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_counting_allocator_sees_every_byte),
        cmocka_unit_test(test_array_overflow_is_refused),
        cmocka_unit_test(test_reserve_grows_and_keeps_contents),
        cmocka_unit_test(test_fail_fills_error),
    };
    return cmocka_run_group_tests_name("mem", tests, NULL, NULL);
}
