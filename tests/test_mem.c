/* Allocator hooks and error helpers (src/runtime/mem.c). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdlib.h>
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
    assert_string_equal(bsp_status_name(BSP_STATUS_COUNT - 1), "BSP_ERR_BRUSH");
    assert_string_equal(bsp_status_name(BSP_STATUS_COUNT), "BSP_ERR_UNKNOWN");
}

/* Growth that would overflow, and a failed reallocation, leave the array
 * as it was. */
static void test_reserve_and_realloc_failures(void **state)
{
    (void)state;
    size_t cap = 0;
    char *v = NULL;
    assert_int_equal(bsp_mem_reserve((void **)&v, &cap, SIZE_MAX, 1), -1);
    assert_null(v);
    assert_int_equal(cap, 0);
    assert_int_equal(bsp_mem_reserve((void **)&v, &cap, 16, SIZE_MAX / 8), -1);
    assert_int_equal(bsp_mem_reserve((void **)&v, &cap, 3, 1), 0);
    memcpy(v, "ab", 3);
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_test_counter_fail_after(0);
    assert_int_equal(bsp_mem_reserve((void **)&v, &cap, 100, 1), -1);
    assert_null(bsp_mem_realloc(v, 1000));
    bsp_test_counter_fail_after(-1);
    bsp_set_allocator(NULL);
    assert_int_equal(cap, 16);
    assert_string_equal(v, "ab");
    bsp_mem_free(v);
    /* a realloc of NULL allocates */
    v = bsp_mem_realloc(NULL, 8);
    assert_non_null(v);
    bsp_mem_free(v);
}

/* A block of zero bytes is a real block: not NULL, distinct from another,
 * counted and freed like any (callers allocate arrays of a count that may
 * be zero without a special case). */
static void test_zero_size_blocks(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    void *a = bsp_mem_array(0, 8), *b = bsp_mem_calloc(0, 4), *c = bsp_mem_alloc(0), *d = bsp_mem_array(5, 0);
    assert_non_null(a);
    assert_non_null(b);
    assert_non_null(c);
    assert_non_null(d);
    assert_true(a != b && b != c && a != c && c != d);
    assert_int_equal(bsp_test_counter_live_blocks(), 4);
    bsp_mem_free(a);
    bsp_mem_free(b);
    bsp_mem_free(c);
    bsp_mem_free(d);
    assert_int_equal(bsp_test_counter_live_blocks(), 0);
    bsp_set_allocator(NULL);
}

static int log_calls;

static void count_log(int level, const char *message, void *user)
{
    assert_int_equal(level, BSP_LOG_WARNING);
    assert_string_equal(message, "seen 1");
    assert_ptr_equal(user, &log_calls);
    log_calls++;
}

static void *plain_alloc(size_t size, void *user)
{
    (void)user;
    return malloc(size);
}

/* The log hook gets the formatted message and its user pointer while set,
 * nothing once cleared; reserve of zero-byte elements. */
static void test_log_hook_and_zero_elements(void **state)
{
    (void)state;
    log_calls = 0;
    bsp_set_log(count_log, &log_calls);
    bsp_log(BSP_LOG_WARNING, "seen %d", 1);
    bsp_set_log(NULL, &log_calls);
    bsp_log(BSP_LOG_WARNING, "not seen %d", 2);
    assert_int_equal(log_calls, 1);
    char *v = NULL;
    size_t cap = 0;
    assert_int_equal(bsp_mem_reserve((void **)&v, &cap, 4, 0), 0);
    assert_non_null(v);
    assert_int_equal(cap, 16);
    bsp_mem_free(v);
}

/* An allocator without both hooks restores malloc/free. */
static void test_incomplete_allocator_restores_default(void **state)
{
    (void)state;
    bsp_test_counter_reset();
    bsp_test_counter_install();
    bsp_allocator half = {NULL, NULL, NULL};
    bsp_set_allocator(&half);
    void *p = bsp_mem_alloc(64);
    assert_non_null(p);
    assert_int_equal(bsp_test_counter_live_blocks(), 0);
    bsp_mem_free(p);
    /* an alloc hook without its free hook is refused too */
    bsp_test_counter_install();
    bsp_allocator no_free = {plain_alloc, NULL, NULL};
    bsp_set_allocator(&no_free);
    p = bsp_mem_alloc(64);
    assert_non_null(p);
    assert_int_equal(bsp_test_counter_live_blocks(), 0);
    bsp_mem_free(p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_counting_allocator_sees_every_byte),
        cmocka_unit_test(test_array_overflow_is_refused),
        cmocka_unit_test(test_reserve_grows_and_keeps_contents),
        cmocka_unit_test(test_fail_fills_error),
        cmocka_unit_test(test_reserve_and_realloc_failures),
        cmocka_unit_test(test_incomplete_allocator_restores_default),
        cmocka_unit_test(test_zero_size_blocks),
        cmocka_unit_test(test_log_hook_and_zero_elements),
    };
    return cmocka_run_group_tests_name("mem", tests, NULL, NULL);
}
