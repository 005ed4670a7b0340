/* The operating system failing under src/runtime/file.c: this program is
 * linked with --wrap for the calls file.c makes (the Makefile's
 * BSP_FILE_FAULT_WRAP), so each call can be made to fail once, with a
 * chosen errno, at a chosen call: fstat, read and write failing or
 * interrupted, a device that will not open, close, fchmod, fsync and
 * rename failing, a link that cannot be resolved, a directory that cannot
 * be opened for the final fsync. Each case checks the exact status and
 * message, and that a failed save leaves the old file whole and no
 * temporary beside it. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "file.h"
#include "mem.h"

/* A wrapped call fails when its countdown reaches zero: 1 fails the next
 * call, 2 the one after, 0 none. */
typedef struct bsp_fault {
    int countdown;
    int error;
} bsp_fault;

static bsp_fault fault_fstat, fault_read, fault_write, fault_open, fault_close, fault_fchmod, fault_fsync,
    fault_rename, fault_realpath;

static int bsp_fault_fires(bsp_fault *f)
{
    if (f->countdown > 0 && --f->countdown == 0) {
        errno = f->error;
        return 1;
    }
    return 0;
}

static void bsp_fault_arm(bsp_fault *f, int countdown, int error)
{
    f->countdown = countdown;
    f->error = error;
}

int __real_fstat(int fd, struct stat *st);
int __real_open(const char *path, int flags, ...);
ssize_t __real_read(int fd, void *buf, size_t n);
ssize_t __real_write(int fd, const void *buf, size_t n);
int __real_close(int fd);
int __real_fchmod(int fd, mode_t mode);
int __real_fsync(int fd);
int __real_rename(const char *from, const char *to);
char *__real_realpath(const char *path, char *resolved);
int __wrap_fstat(int fd, struct stat *st);
int __wrap_open(const char *path, int flags, ...);
ssize_t __wrap_read(int fd, void *buf, size_t n);
ssize_t __wrap_write(int fd, const void *buf, size_t n);
int __wrap_close(int fd);
int __wrap_fchmod(int fd, mode_t mode);
int __wrap_fsync(int fd);
int __wrap_rename(const char *from, const char *to);
char *__wrap_realpath(const char *path, char *resolved);

int __wrap_fstat(int fd, struct stat *st)
{
    return bsp_fault_fires(&fault_fstat) ? -1 : __real_fstat(fd, st);
}

int __wrap_open(const char *path, int flags, ...)
{
    mode_t mode = 0;
    if (flags & O_CREAT) {
        va_list ap;
        va_start(ap, flags);
        mode = (mode_t)va_arg(ap, int);
        va_end(ap);
    }
    return bsp_fault_fires(&fault_open) ? -1 : __real_open(path, flags, mode);
}

ssize_t __wrap_read(int fd, void *buf, size_t n)
{
    return bsp_fault_fires(&fault_read) ? -1 : __real_read(fd, buf, n);
}

ssize_t __wrap_write(int fd, const void *buf, size_t n)
{
    return bsp_fault_fires(&fault_write) ? -1 : __real_write(fd, buf, n);
}

/* A failing close still closes, as Linux's does. */
int __wrap_close(int fd)
{
    int fires = bsp_fault_fires(&fault_close);
    int e = errno;
    int r = __real_close(fd);
    if (fires) {
        errno = e;
        return -1;
    }
    return r;
}

int __wrap_fchmod(int fd, mode_t mode)
{
    return bsp_fault_fires(&fault_fchmod) ? -1 : __real_fchmod(fd, mode);
}

int __wrap_fsync(int fd)
{
    return bsp_fault_fires(&fault_fsync) ? -1 : __real_fsync(fd);
}

int __wrap_rename(const char *from, const char *to)
{
    return bsp_fault_fires(&fault_rename) ? -1 : __real_rename(from, to);
}

char *__wrap_realpath(const char *path, char *resolved)
{
    return bsp_fault_fires(&fault_realpath) ? NULL : __real_realpath(path, resolved);
}

static char dir[] = "/tmp/bsphull_faults_XXXXXX";
static char file[300], link_path[300];

static const char old_bytes[] = "the old file, whole";
static const char new_bytes[] = "new bytes";

static int setup(void **state)
{
    (void)state;
    if (!mkdtemp(dir))
        return -1;
    snprintf(file, sizeof file, "%s/model.bsph", dir);
    snprintf(link_path, sizeof link_path, "%s/link.bsph", dir);
    return symlink("model.bsph", link_path);
}

static int teardown(void **state)
{
    (void)state;
    unlink(link_path);
    unlink(file);
    return rmdir(dir);
}

/* file holds old_bytes, mode 0640. */
static void fresh_file(void)
{
    FILE *f = fopen(file, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(old_bytes, 1, sizeof old_bytes - 1, f), sizeof old_bytes - 1);
    assert_int_equal(fclose(f), 0);
    assert_int_equal(chmod(file, 0640), 0);
}

/* The file holds `want` and the directory nothing but it and the link. */
static void expect_file(const char *want)
{
    bsp_error err;
    unsigned char *data;
    size_t size;
    assert_int_equal(bsp_file_read(file, &data, &size, &err), BSP_OK);
    assert_int_equal(size, strlen(want));
    assert_memory_equal(data, want, size);
    bsp_mem_free(data);
    DIR *d = opendir(dir);
    assert_non_null(d);
    int entries = 0;
    for (struct dirent *e; (e = readdir(d));)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0)
            entries++;
    closedir(d);
    assert_int_equal(entries, 2);
}

static void expect_read_error(int status, const char *message)
{
    bsp_error err;
    unsigned char *data = (unsigned char *)"x";
    size_t size = 7;
    assert_int_equal(bsp_file_read(file, &data, &size, &err), status);
    assert_int_equal(err.status, status);
    assert_string_equal(err.message, message);
    assert_null(data);
    assert_int_equal(size, 0);
}

static void test_read_faults(void **state)
{
    (void)state;
    char want[512];
    fresh_file();
    bsp_fault_arm(&fault_fstat, 1, EIO);
    snprintf(want, sizeof want, "%s: not a regular file", file);
    expect_read_error(BSP_ERR_IO, want);
    bsp_fault_arm(&fault_read, 1, EIO);
    snprintf(want, sizeof want, "%s: read failed: %s", file, strerror(EIO));
    expect_read_error(BSP_ERR_IO, want);
    /* an interrupted read is asked again */
    bsp_fault_arm(&fault_read, 1, EINTR);
    expect_file(old_bytes);
    assert_int_equal(fault_read.countdown, 0);
}

static void expect_write(const char *path, int status, const char *message)
{
    bsp_error err;
    int st = bsp_file_write(path, new_bytes, sizeof new_bytes - 1, &err);
    if (st != status || (message && strcmp(err.message, message) != 0))
        fail_msg("%s: got %s '%s', want %s '%s'", path, bsp_status_name(st), err.message, bsp_status_name(status),
                 message ? message : "");
}

/* Each step of the replacement failing: the old file stays whole, with
 * its mode, and the temporary is removed. */
static void test_replace_faults(void **state)
{
    (void)state;
    static const struct {
        bsp_fault *fault;
        int countdown;
        const char *step;
    } steps[] = {
        {&fault_fchmod, 1, "chmod"}, {&fault_write, 1, "write"},   {&fault_fsync, 1, "fsync"},
        {&fault_close, 1, "close"},  {&fault_rename, 1, "rename"},
    };
    char want[512];
    for (size_t i = 0; i < sizeof steps / sizeof steps[0]; i++) {
        fresh_file();
        bsp_fault_arm(steps[i].fault, steps[i].countdown, ENOSPC);
        snprintf(want, sizeof want, "%s: %s failed: %s", file, steps[i].step, strerror(ENOSPC));
        expect_write(file, BSP_ERR_IO, want);
        assert_int_equal(steps[i].fault->countdown, 0);
        expect_file(old_bytes);
        struct stat st;
        assert_int_equal(stat(file, &st), 0);
        assert_int_equal(st.st_mode & 07777, 0640);
    }
    /* an interrupted write is asked again */
    fresh_file();
    bsp_fault_arm(&fault_write, 1, EINTR);
    expect_write(file, BSP_OK, NULL);
    expect_file(new_bytes);
    /* the directory's fsync after the rename is best effort: its open
     * failing (the second open of the save) loses nothing */
    fresh_file();
    bsp_fault_arm(&fault_open, 2, EACCES);
    expect_write(file, BSP_OK, NULL);
    assert_int_equal(fault_open.countdown, 0);
    expect_file(new_bytes);
    /* a link whose target cannot be resolved */
    fresh_file();
    bsp_fault_arm(&fault_realpath, 1, ELOOP);
    snprintf(want, sizeof want, "%s: cannot resolve the link: %s", link_path, strerror(ELOOP));
    expect_write(link_path, BSP_ERR_IO, want);
    expect_file(old_bytes);
}

/* A device written through: it will not open, or its close fails. */
static void test_device_faults(void **state)
{
    (void)state;
    char want[512];
    bsp_fault_arm(&fault_open, 1, EACCES);
    snprintf(want, sizeof want, "/dev/null: cannot open for writing: %s", strerror(EACCES));
    expect_write("/dev/null", BSP_ERR_IO, want);
    bsp_fault_arm(&fault_close, 1, EIO);
    snprintf(want, sizeof want, "/dev/null: write failed: %s", strerror(EIO));
    expect_write("/dev/null", BSP_ERR_IO, want);
    bsp_fault_arm(&fault_write, 1, EINTR);
    expect_write("/dev/null", BSP_OK, NULL);
    assert_int_equal(fault_write.countdown, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_read_faults),
        cmocka_unit_test(test_replace_faults),
        cmocka_unit_test(test_device_faults),
    };
    return cmocka_run_group_tests_name("file_faults", tests, setup, teardown);
}
