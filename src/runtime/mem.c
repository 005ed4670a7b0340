/* The allocator hooks and error helpers shared by every stage. */
#include "mem.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Each block carries its size in front so that realloc can be built on the
 * user's alloc/free pair, which knows nothing of sizes. 16 bytes keeps the
 * payload aligned for any scalar type. */
#define BSP_MEM_HEADER 16

static void *bsp_default_alloc(size_t size, void *user)
{
    (void)user;
    return malloc(size);
}

static void bsp_default_free(void *ptr, void *user)
{
    (void)user;
    free(ptr);
}

static bsp_allocator bsp_allocator_hooks = {bsp_default_alloc, bsp_default_free, NULL};

void bsp_set_allocator(const bsp_allocator *a)
{
    if (a && a->alloc && a->free) {
        bsp_allocator_hooks = *a;
    } else {
        bsp_allocator_hooks.alloc = bsp_default_alloc;
        bsp_allocator_hooks.free = bsp_default_free;
        bsp_allocator_hooks.user = NULL;
    }
}

static bsp_log_fn bsp_log_hook;
static void *bsp_log_user;

void bsp_set_log(bsp_log_fn fn, void *user)
{
    bsp_log_hook = fn;
    bsp_log_user = fn ? user : NULL;
}

void bsp_log(int level, const char *fmt, ...)
{
    if (!bsp_log_hook)
        return;
    char message[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(message, sizeof message, fmt, ap);
    va_end(ap);
    bsp_log_hook(level, message, bsp_log_user);
}

void *bsp_mem_alloc(size_t size)
{
    if (size > SIZE_MAX - BSP_MEM_HEADER)
        return NULL;
    unsigned char *block = bsp_allocator_hooks.alloc(size + BSP_MEM_HEADER, bsp_allocator_hooks.user);
    if (!block)
        return NULL;
    memcpy(block, &size, sizeof size);
    return block + BSP_MEM_HEADER;
}

void *bsp_mem_array(size_t count, size_t size)
{
    if (size != 0 && count > SIZE_MAX / size)
        return NULL;
    return bsp_mem_alloc(count * size);
}

void *bsp_mem_calloc(size_t count, size_t size)
{
    void *p = bsp_mem_array(count, size);
    if (p)
        memset(p, 0, count * size);
    return p;
}

void bsp_mem_free(void *ptr)
{
    if (ptr)
        bsp_allocator_hooks.free((unsigned char *)ptr - BSP_MEM_HEADER, bsp_allocator_hooks.user);
}

void *bsp_mem_realloc(void *ptr, size_t size)
{
    if (!ptr)
        return bsp_mem_alloc(size);
    size_t old;
    memcpy(&old, (unsigned char *)ptr - BSP_MEM_HEADER, sizeof old);
    void *fresh = bsp_mem_alloc(size);
    if (!fresh)
        return NULL;
    memcpy(fresh, ptr, old < size ? old : size);
    bsp_mem_free(ptr);
    return fresh;
}

int bsp_mem_reserve(void **array, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap)
        return 0;
    size_t n = *cap ? *cap : 16;
    while (n < need) {
        if (n > SIZE_MAX / 2)
            return -1;
        n *= 2;
    }
    if (elem != 0 && n > SIZE_MAX / elem)
        return -1;
    void *p = bsp_mem_realloc(*array, n * elem);
    if (!p)
        return -1;
    *array = p;
    *cap = n;
    return 0;
}

static bsp_assert_fn bsp_assert_handler;
static void *bsp_assert_user;

void bsp_set_assert_handler(bsp_assert_fn fn, void *user)
{
    bsp_assert_handler = fn;
    bsp_assert_user = fn ? user : NULL;
}

void bsp_assert_failed(const char *condition, const char *file, int line)
{
    if (bsp_assert_handler) {
        bsp_assert_handler(condition, file, line, bsp_assert_user);
        return;
    }
    /* the default: say where through the log hook, then stop */
    bsp_log(BSP_LOG_WARNING, "internal check failed: %s (%s:%d)", condition, file, line);
    abort();
}

void bsp_free(void *ptr)
{
    bsp_mem_free(ptr);
}

int bsp_fail(bsp_error *err, int status, int line, const char *fmt, ...)
{
    if (err) {
        err->status = status;
        err->line = line;
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
    }
    return status;
}

void bsp_error_clear(bsp_error *err)
{
    if (err) {
        err->status = BSP_OK;
        err->line = 0;
        err->message[0] = '\0';
    }
}

const char *bsp_status_name(int status)
{
    static const char *const names[BSP_STATUS_COUNT] = {
        "BSP_OK",           "BSP_ERR_ARGUMENT", "BSP_ERR_NONFINITE", "BSP_ERR_RANGE",
        "BSP_ERR_NOMEM",    "BSP_ERR_IO",       "BSP_ERR_PARSE",     "BSP_ERR_EMPTY",
        "BSP_ERR_NO_HULL",  "BSP_ERR_MAGIC",    "BSP_ERR_VERSION",   "BSP_ERR_ENDIAN",
        "BSP_ERR_TRUNCATED", "BSP_ERR_HEADER",  "BSP_ERR_CHECKSUM",  "BSP_ERR_PLANE",
        "BSP_ERR_NODE",     "BSP_ERR_CHILD_ORDER", "BSP_ERR_CONTENTS", "BSP_ERR_HULL",
        "BSP_ERR_DEPTH",    "BSP_ERR_ENTITY",   "BSP_ERR_FACE",      "BSP_ERR_DUPLICATE", "BSP_ERR_BRUSH",
    };
    if (status < 0 || status >= BSP_STATUS_COUNT)
        return "BSP_ERR_UNKNOWN";
    return names[status];
}
