/* Allocation through the user's hooks, and error reporting. */
#ifndef BSP_MEM_H
#define BSP_MEM_H

#include "bsphull.h"

#include <stddef.h>

/* All return NULL on failure (including size overflow in bsp_mem_array),
 * and only then: a block of 0 bytes is a block like any other (its header
 * alone), so a count of zero needs no special case. */
void *bsp_mem_alloc(size_t size);
void *bsp_mem_calloc(size_t count, size_t size);
/* count * size bytes, uninitialised; NULL when the product overflows. */
void *bsp_mem_array(size_t count, size_t size);
/* Like realloc; on failure the old block is kept and NULL returned. */
void *bsp_mem_realloc(void *ptr, size_t size);
void bsp_mem_free(void *ptr);

/* Grows *array (of *cap elements of elem bytes) to hold at least need
 * elements, doubling; returns 0 on success, -1 on allocation failure. */
int bsp_mem_reserve(void **array, size_t *cap, size_t need, size_t elem);

/* Reports a failed internal invariant to the handler of
 * bsp_set_assert_handler (default: abort()). */
void bsp_assert_failed(const char *condition, const char *file, int line);
/* The condition's value, reporting it when false: `if (!BSP_INVARIANT(x))
 * return <a safe answer>;`, so that a handler that returns leaves the
 * library on a defined path. For the library's own invariants only, in
 * every build; misuse and bad input get statuses. */
#define BSP_INVARIANT(c) ((c) ? 1 : (bsp_assert_failed(#c, __FILE__, __LINE__), 0))

/* A hint to start loading the line at p (no effect on the result). */
#if defined(__GNUC__) || defined(__clang__)
#define BSP_PREFETCH(p) __builtin_prefetch(p)
#else
#define BSP_PREFETCH(p) ((void)(p))
#endif

/* Fills err (which may be NULL) and returns status, for `return bsp_fail(...)`. */
#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
int bsp_fail(bsp_error *err, int status, int line, const char *fmt, ...);
void bsp_error_clear(bsp_error *err);

/* Formats a message and hands it to the bsp_set_log callback, if any. */
#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
void bsp_log(int level, const char *fmt, ...);

#endif
