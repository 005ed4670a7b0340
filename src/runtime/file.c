/* The library's only operating-system calls. Everything else is plain
 * C11; this file asks for POSIX.1-2008 (open, fstat, read, write, fchmod,
 * mkstemp, fsync, rename, unlink). */
#define _POSIX_C_SOURCE 200809L

#include "file.h"

#include "mem.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int bsp_file_read(const char *path, unsigned char **data, size_t *size, bsp_error *err)
{
    *data = NULL;
    *size = 0;
    int fd = open(path, O_RDONLY);
    if (fd < 0)
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: cannot open: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        close(fd);
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: not a regular file", path);
    }
    if ((uint64_t)st.st_size > SIZE_MAX - 1) {
        close(fd);
        return bsp_fail(err, BSP_ERR_NOMEM, 0, "%s: %lld bytes do not fit in memory", path, (long long)st.st_size);
    }
    /* One byte more than fstat says, to notice a file that grew. */
    size_t cap = (size_t)st.st_size + 1, n = 0;
    unsigned char *buf = bsp_mem_alloc(cap);
    if (!buf) {
        close(fd);
        return bsp_fail(err, BSP_ERR_NOMEM, 0, "%s: out of memory reading %zu bytes", path, cap - 1);
    }
    while (n < cap) {
        ssize_t r = read(fd, buf + n, cap - n);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            int e = errno;
            bsp_mem_free(buf);
            close(fd);
            return bsp_fail(err, BSP_ERR_IO, 0, "%s: read failed: %s", path, strerror(e));
        }
        if (r == 0)
            break;
        n += (size_t)r;
    }
    close(fd);
    if (n == cap) {
        bsp_mem_free(buf);
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: file changed while being read", path);
    }
    *data = buf;
    *size = n;
    return BSP_OK;
}

static int bsp_write_all(int fd, const unsigned char *p, size_t n)
{
    while (n) {
        ssize_t w = write(fd, p, n);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            return -1;
        }
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

int bsp_file_write_atomic(const char *path, const void *data, size_t size, bsp_error *err)
{
    size_t plen = strlen(path);
    static const char suffix[] = ".tmp.XXXXXX";
    char *tmp = plen < SIZE_MAX - sizeof suffix ? bsp_mem_alloc(plen + sizeof suffix) : NULL;
    if (!tmp)
        return bsp_fail(err, BSP_ERR_NOMEM, 0, "out of memory naming the temporary file for %s", path);
    memcpy(tmp, path, plen);
    memcpy(tmp + plen, suffix, sizeof suffix);

    int status = BSP_OK;
    int fd = mkstemp(tmp);
    if (fd < 0) {
        status = bsp_fail(err, BSP_ERR_IO, 0, "%s: cannot create a temporary file: %s", tmp, strerror(errno));
    } else {
        const char *step = NULL;
        if (fchmod(fd, 0644) != 0)
            step = "chmod";
        else if (bsp_write_all(fd, data, size) != 0)
            step = "write";
        else if (fsync(fd) != 0)
            step = "fsync";
        int e = errno;
        if (close(fd) != 0 && !step) {
            step = "close";
            e = errno;
        }
        if (!step && rename(tmp, path) != 0) {
            step = "rename";
            e = errno;
        }
        if (step) {
            unlink(tmp);
            status = bsp_fail(err, BSP_ERR_IO, 0, "%s: %s failed: %s", path, step, strerror(e));
        }
    }
    if (status == BSP_OK) {
        /* Make the rename itself durable; a failure here loses nothing. */
        const char *slash = strrchr(path, '/');
        if (!slash) {
            strcpy(tmp, ".");
        } else if (slash == path) {
            strcpy(tmp, "/");
        } else {
            memcpy(tmp, path, (size_t)(slash - path));
            tmp[slash - path] = '\0';
        }
        int dfd = open(tmp, O_RDONLY);
        if (dfd >= 0) {
            (void)fsync(dfd);
            close(dfd);
        }
    }
    bsp_mem_free(tmp);
    return status;
}
