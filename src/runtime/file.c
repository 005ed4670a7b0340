/* The library's only operating-system calls. Everything else is plain
 * C11; this file asks for POSIX.1-2008 with the XSI extension realpath
 * (open, fstat, lstat, stat, read, write, fchmod, fchown, fsync, rename,
 * unlink, realpath). */
#define _XOPEN_SOURCE 700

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

/* What a save does depends on what the path names (lstat, then stat
 * through links), as a shell's `>` or qbsp's fopen would treat it, save
 * that a regular file is never left half written:
 * - nothing: a new regular file, mode 0666 less the umask, as any tool
 *   creating a file gets;
 * - a regular file, or a symbolic link to one: replaced whole through a
 *   temporary file beside it and a rename (beside the link's target, so
 *   that the link stays a link), keeping the file's mode and, where the
 *   process may, its owner;
 * - a character or block device, FIFO or socket (/dev/null, a terminal,
 *   /dev/stdout on a pipe): the bytes are written through to it, as a
 *   stream can only be (no temporary, no rename: the device node stays);
 * - a directory, or a link to nothing: refused with BSP_ERR_IO. A dangling
 *   link would make the save create a file at a place the caller did not
 *   name (the classic /tmp link attack), so it is not followed.
 * Replacing a device node or a link by a regular file, as a plain rename
 * did, is never what a caller meant: as root, `-o /dev/stdout` replaced
 * the /dev/stdout link. */
#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

#define BSP_SAVE_TMP_TRIES 64

/* Writes data to the stream or device at path. */
static int bsp_save_through(const char *path, const void *data, size_t size, bsp_error *err)
{
    int fd = open(path, O_WRONLY | O_NOCTTY);
    if (fd < 0)
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: cannot open for writing: %s", path, strerror(errno));
    int failed = bsp_write_all(fd, data, size) != 0;
    int e = errno;
    if (close(fd) != 0 && !failed) {
        failed = 1;
        e = errno;
    }
    if (failed)
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: write failed: %s", path, strerror(e));
    return BSP_OK;
}

/* Replaces the regular file `target` (or creates it when old is NULL)
 * through `target.tmp.<pid>.<n>`; tmp has room for that name. */
static int bsp_save_replace(const char *target, const struct stat *old, char *tmp, const void *data,
                            size_t size, bsp_error *err)
{
    int fd = -1;
    for (int k = 0; k < BSP_SAVE_TMP_TRIES && fd < 0; k++) {
        sprintf(tmp, "%s.tmp.%ld.%d", target, (long)getpid(), k);
        /* 0666: the umask applies, as to any new file; an old file's mode
         * is set below */
        fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL, 0666);
        if (fd < 0 && errno != EEXIST)
            break;
    }
    if (fd < 0)
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: cannot create a temporary file: %s", tmp, strerror(errno));
    const char *step = NULL;
    if (old) {
        /* the owner first: changing it may clear set-id bits */
        if (fchown(fd, old->st_uid, old->st_gid) != 0) {
            /* not permitted for an ordinary user; the file is then theirs */
        }
        if (fchmod(fd, old->st_mode & 07777) != 0)
            step = "chmod";
    }
    if (!step && bsp_write_all(fd, data, size) != 0)
        step = "write";
    else if (!step && fsync(fd) != 0)
        step = "fsync";
    int e = errno;
    if (close(fd) != 0 && !step) {
        step = "close";
        e = errno;
    }
    if (!step && rename(tmp, target) != 0) {
        step = "rename";
        e = errno;
    }
    if (step) {
        unlink(tmp);
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: %s failed: %s", target, step, strerror(e));
    }
    /* Make the rename itself durable; a failure here loses nothing. */
    const char *slash = strrchr(target, '/');
    if (!slash) {
        strcpy(tmp, ".");
    } else if (slash == target) {
        strcpy(tmp, "/");
    } else {
        memmove(tmp, target, (size_t)(slash - target));
        tmp[slash - target] = '\0';
    }
    int dfd = open(tmp, O_RDONLY);
    if (dfd >= 0) {
        (void)fsync(dfd);
        close(dfd);
    }
    return BSP_OK;
}

int bsp_file_write(const char *path, const void *data, size_t size, bsp_error *err)
{
    struct stat link, st;
    int named = lstat(path, &link) == 0;
    int exists = named && stat(path, &st) == 0;
    if (named && !exists && errno == ENOENT)
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: a symbolic link to nothing; not followed", path);
    if (named && !exists)
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: cannot follow the link: %s", path, strerror(errno));
    if (exists && S_ISDIR(st.st_mode))
        return bsp_fail(err, BSP_ERR_IO, 0, "%s: is a directory", path);
    if (exists && !S_ISREG(st.st_mode))
        return bsp_save_through(path, data, size, err);
    /* room for the resolved target and the temporary's suffix */
    size_t plen = strlen(path);
    size_t room = (plen > PATH_MAX ? plen : PATH_MAX) + 64;
    char *target = bsp_mem_alloc(room), *tmp = target ? bsp_mem_alloc(room) : NULL;
    int status;
    if (!tmp) {
        status = bsp_fail(err, BSP_ERR_NOMEM, 0, "out of memory naming the temporary file for %s", path);
    } else if (exists && S_ISLNK(link.st_mode) && !realpath(path, target)) {
        status = bsp_fail(err, BSP_ERR_IO, 0, "%s: cannot resolve the link: %s", path, strerror(errno));
    } else {
        if (!(exists && S_ISLNK(link.st_mode)))
            memcpy(target, path, plen + 1);
        status = bsp_save_replace(target, exists ? &st : NULL, tmp, data, size, err);
    }
    bsp_mem_free(tmp);
    bsp_mem_free(target);
    return status;
}
