/* Atomic output of the exporters: everything goes to a temporary file beside
 * the target ("<folder>/.<name>.tmp-XXXXXX", mkstemp), which is flushed,
 * synced and renamed over the target only when the whole file was written.
 * A failed export leaves the target as it was. */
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
    SNOW_FORWARD(export_temp_path(path, &out->tmp));
    out->path = path;
    out->f = fopen(out->tmp, "wb");
    if (out->f == NULL) {
        snow_status rc = snow_fail(SNOW_ERR_IO, "export: cannot open '%s': %s", out->tmp, strerror(errno));
        unlink(out->tmp);
        free(out->tmp);
        out->tmp = NULL;
        return rc;
    }
    return SNOW_OK;
}

snow_status export_file_commit(export_file *out, int ok)
{
    snow_status rc = SNOW_OK;
    int bad = ferror(out->f);
    if (fclose(out->f) != 0) bad = 1;
    out->f = NULL;
    if (!ok) {
        unlink(out->tmp);
    } else if (bad) {
        rc = snow_fail(SNOW_ERR_IO, "export: writing '%s' failed: %s", out->path, strerror(errno));
        unlink(out->tmp);
    } else {
        rc = export_publish(out->tmp, out->path);
    }
    free(out->tmp);
    out->tmp = NULL;
    return rc;
}
