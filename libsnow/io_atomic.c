/* Replacing an output file (docs/format.md "Writing"): the bytes go to a new
 * temporary file beside the target, created exclusively, then renamed over
 * the target. What replacing means:
 * - the target keeps its permission bits (its owner and group become the
 *   writer's, as with any new file); a new file gets 0666 & ~umask;
 * - a target without write permission is refused, never replaced;
 * - a symlink is written through: its final target is replaced and the link
 *   stays; a dangling symlink is refused;
 * - the temporary is ".<name>.tmp.XXXXXX" in the final target's folder,
 *   opened O_CREAT|O_EXCL|O_NOFOLLOW (never through a symlink), removed on
 *   every failure; only a kill -9 or a crash mid-write leaves one behind,
 *   recognisable by that name. */
#define _XOPEN_SOURCE 700 /* realpath */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>

#include "io_common.h"

#ifndef O_NOFOLLOW
#define O_NOFOLLOW 0
#endif
#ifndef O_CLOEXEC
#define O_CLOEXEC 0
#endif

char *snow_path_folder(const char *path)
{
    const char *slash = strrchr(path, '/');
    size_t n = slash == NULL ? 1 : (slash == path ? 1 : (size_t)(slash - path));
    char *dir = malloc(n + 1);
    if (dir == NULL) return NULL;
    if (slash == NULL) memcpy(dir, ".", 1);
    else memcpy(dir, slash == path ? "/" : path, n);
    dir[n] = '\0';
    return dir;
}

static const char *base_of(const char *path)
{
    const char *slash = strrchr(path, '/');
    return slash == NULL ? path : slash + 1;
}

snow_status snow_output_target(const char *path, char **out)
{
    *out = NULL;
    struct stat st;
    char *target = NULL;
    if (lstat(path, &st) == 0 && S_ISLNK(st.st_mode)) {
        target = realpath(path, NULL);
        SNOW_RETURN_IF(target == NULL, SNOW_ERR_IO, "output path '%s' is a symlink to a missing file (%s)", path,
                       strerror(errno));
    } else {
        target = malloc(strlen(path) + 1);
        SNOW_RETURN_IF(target == NULL, SNOW_ERR_NOMEM, "out of memory for output path '%s'", path);
        strcpy(target, path);
    }
    *out = target;
    return SNOW_OK;
}

/* Creates "<folder of target>/.<name>.tmp.XXXXXX" exclusively. */
static snow_status make_temp(const char *target, mode_t mode, int keep_mode, char **out, int *fd_out)
{
    *out = NULL;
    *fd_out = -1;
    const char *alphabet = "abcdefghijklmnopqrstuvwxyz0123456789";
    char *dir = snow_path_folder(target);
    SNOW_RETURN_IF(dir == NULL, SNOW_ERR_NOMEM, "out of memory for a temporary file name");
    size_t size = strlen(dir) + strlen(base_of(target)) + 32;
    char *tmp = malloc(size);
    if (tmp == NULL) {
        free(dir);
        return snow_fail(SNOW_ERR_NOMEM, "out of memory for a temporary file name");
    }
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    unsigned long state = (unsigned long)getpid() * 2654435761ul ^ (unsigned long)ts.tv_nsec
                          ^ (unsigned long)ts.tv_sec ^ (unsigned long)(size_t)tmp;
    snow_status rc = SNOW_ERR_IO;
    for (int attempt = 0; attempt < 100; ++attempt) {
        state ^= (unsigned long)(attempt + 1) * 2654435761ul; /* O_EXCL settles any clash */
        char suffix[7];
        unsigned long s = state | 1u;
        for (int k = 0; k < 6; ++k) {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            suffix[k] = alphabet[s % 36];
        }
        suffix[6] = '\0';
        state = s;
        snprintf(tmp, size, "%s/.%s.tmp.%s", dir, base_of(target), suffix);
        int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
        if (fd >= 0) {
            if (keep_mode && fchmod(fd, mode) != 0) {
                rc = snow_fail(SNOW_ERR_IO, "cannot give the temporary file '%s' the target's mode %04o: %s",
                               tmp, (unsigned)mode, strerror(errno));
                close(fd);
                unlink(tmp);
                break;
            }
            *fd_out = fd;
            rc = SNOW_OK;
            break;
        }
        if (errno != EEXIST) {
            rc = snow_fail(SNOW_ERR_IO, "cannot create a temporary file in folder '%s': %s", dir, strerror(errno));
            break;
        }
        rc = snow_fail(SNOW_ERR_IO, "cannot find a free temporary file name in folder '%s'", dir);
    }
    free(dir);
    if (rc != SNOW_OK) {
        free(tmp);
        return rc;
    }
    *out = tmp;
    return SNOW_OK;
}

static snow_status write_all(int fd, const char *tmp, const unsigned char *data, size_t size)
{
    size_t done = 0;
    while (done < size) {
        ssize_t w = write(fd, data + done, size - done > (1u << 30) ? (1u << 30) : size - done);
        if (w < 0 && errno == EINTR) continue;
        SNOW_RETURN_IF(w <= 0, SNOW_ERR_IO, "cannot write the temporary file '%s': %s", tmp,
                       w < 0 ? strerror(errno) : "no progress");
        done += (size_t)w;
    }
    return SNOW_OK;
}

snow_status snow_write_file_atomic(const char *path, const void *data, size_t size)
{
    char *target = NULL;
    SNOW_FORWARD(snow_output_target(path, &target));
    struct stat st;
    int exists = stat(target, &st) == 0;
    char *tmp = NULL;
    int fd = -1;
    snow_status rc = make_temp(target, exists ? (st.st_mode & 07777) : 0, exists, &tmp, &fd);
    if (rc == SNOW_OK) {
        rc = write_all(fd, tmp, data, size);
        /* fsync: the rename must publish complete data (EINVAL: cannot sync, e.g. a pipe-like fs). */
        if (rc == SNOW_OK && fsync(fd) != 0 && errno != EINVAL)
            rc = snow_fail(SNOW_ERR_IO, "cannot flush the temporary file '%s': %s", tmp, strerror(errno));
        if (close(fd) != 0 && rc == SNOW_OK)
            rc = snow_fail(SNOW_ERR_IO, "cannot close the temporary file '%s': %s", tmp, strerror(errno));
        if (rc == SNOW_OK && rename(tmp, target) != 0)
            rc = snow_fail(SNOW_ERR_IO, "cannot rename the temporary file '%s' over it: %s", tmp, strerror(errno));
        if (rc != SNOW_OK) unlink(tmp);
        free(tmp);
    }
    free(target);
    return rc;
}

snow_status snow_output_open(snow_output *out)
{
    memset(out, 0, sizeof *out);
    out->f = open_memstream(&out->data, &out->size);
    SNOW_RETURN_IF(out->f == NULL, SNOW_ERR_NOMEM, "out of memory for an output stream");
    return SNOW_OK;
}

snow_status snow_output_commit(snow_output *out, int ok, const char *path)
{
    /* A memory stream fails only for want of memory. */
    int bad = ferror(out->f) != 0;
    bad |= fclose(out->f) != 0;
    out->f = NULL;
    snow_status rc = SNOW_OK;
    if (ok && bad) rc = snow_fail(SNOW_ERR_NOMEM, "out of memory for the file's bytes");
    else if (ok) rc = snow_write_file_atomic(path, out->data, out->size);
    free(out->data);
    out->data = NULL;
    out->size = 0;
    return rc;
}
