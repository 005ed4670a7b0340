/* Whole files in and out: the one place where the library calls the
 * operating system (POSIX open, stat, read, write, fsync, rename), so
 * that everything else is plain C11. Owned by file.c; load (runtime) reads,
 * save (offline side) writes. */
#ifndef BSP_FILE_H
#define BSP_FILE_H

#include "bsphull.h"

#include <stddef.h>

/* The whole regular file at path in a fresh bsp_mem block (*data, *size;
 * free with bsp_mem_free). BSP_OK, or BSP_ERR_IO / BSP_ERR_NOMEM with err
 * naming the path and the step that failed. */
int bsp_file_read(const char *path, unsigned char **data, size_t *size, bsp_error *err);

/* Writes data to what path names (file.c says how for each kind): a
 * regular file, or a link to one, is replaced through a temporary beside
 * it, fsync and rename, keeping its mode, so it is either what it was or
 * the whole new file and no temporary is left; a device, FIFO or socket is
 * written through; a directory or a dangling link is refused. BSP_OK, or
 * BSP_ERR_IO / BSP_ERR_NOMEM with err naming the path and the step. */
int bsp_file_write(const char *path, const void *data, size_t size, bsp_error *err);

#endif
