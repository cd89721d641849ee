/* Atomic output of the exporters. The mesh and height-map writers print to
 * a memory stream, written by snow_write_file_atomic (io_atomic.c) once it is
 * complete, as scene files are. OpenVDB opens its file itself: it gets a
 * temporary path beside the target ("<folder>/.<name>.tmp-XXXXXX", mkstemp),
 * synced and renamed over the target when the whole file was written. A
 * failed export leaves the target as it was. */
#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "export_internal.h"

snow_status export_temp_path(const char *path, char **tmp)
{
    *tmp = NULL;
    SNOW_FORWARD(snow_check_output_path(path));
    const char *slash = strrchr(path, '/');
    size_t dir = slash ? (size_t)(slash - path) + 1 : 0;
    size_t n = strlen(path) + 16;
    char *t = malloc(n);
    SNOW_RETURN_IF(t == NULL, SNOW_ERR_NOMEM, "export: out of memory for a temporary file name");
    snprintf(t, n, "%.*s.%s.tmp-XXXXXX", (int)dir, path, path + dir);
    int fd = mkstemp(t);
    if (fd < 0) {
        snow_status rc = snow_fail(SNOW_ERR_IO, "export: cannot create a temporary file beside '%s': %s", path,
                                   strerror(errno));
        free(t);
        return rc;
    }
    /* mkstemp gives 0600; the export gets what a plain fopen would. */
    mode_t mask = umask(0);
    umask(mask);
    fchmod(fd, 0666 & ~mask);
    close(fd);
    *tmp = t;
    return SNOW_OK;
}

snow_status export_publish(const char *tmp, const char *path)
{
    int fd = open(tmp, O_RDONLY);
    int synced = fd >= 0 && (fsync(fd) == 0 || errno == EINVAL);
    if (fd >= 0) close(fd);
    if (!synced || rename(tmp, path) != 0) {
        snow_status rc = snow_fail(SNOW_ERR_IO, "export: cannot write '%s': %s", path, strerror(errno));
        unlink(tmp);
        return rc;
    }
    return SNOW_OK;
}

snow_status export_file_open(export_file *out, const char *path)
{
    memset(out, 0, sizeof *out);
    SNOW_FORWARD(snow_check_output_path(path));
    out->path = path;
    snow_status rc = snow_output_open(&out->out);
    if (rc != SNOW_OK) {
        snow_error_prefix("export: '%s'", path);
        return rc;
    }
    out->f = out->out.f;
    return SNOW_OK;
}

snow_status export_file_commit(export_file *out, int ok)
{
    snow_status rc = snow_output_commit(&out->out, ok, out->path);
    out->f = NULL;
    if (rc != SNOW_OK) snow_error_prefix("export: cannot write '%s'", out->path);
    return rc;
}
