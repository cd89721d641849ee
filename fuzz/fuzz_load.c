/* libFuzzer target for the load path (docs/security.md): each input is
 * written to a private file and loaded with snow_grid_load_contained, as
 * snowtool and Scene.load do; every outcome but a crash, a sanitizer report,
 * a hang or an out-of-memory of this process is fine. A crash inside HDF5
 * happens in the contained child: libFuzzer's handler there still writes
 * the input as a crash-* artifact, while this process goes on (fuzz/README.md).
 * A file the child refused cleanly is loaded again in this process, for the
 * coverage the child's run cannot report, and must get the same status. A
 * loaded grid is also saved and loaded again, so the writer sees whatever
 * the reader let through. */
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "snow/io.h"

/* One scratch folder per process (libFuzzer's -fork/-jobs run several). */
static const char *scratch(const char *name, char *buf, size_t size)
{
    const char *dir = getenv("SNOW_FUZZ_DIR");
    snprintf(buf, size, "%s/snowfuzz-%ld-%s", dir ? dir : "/tmp", (long)getpid(), name);
    return buf;
}

static int write_all(const char *path, const uint8_t *data, size_t size)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd < 0) return -1;
    size_t done = 0;
    while (done < size) {
        ssize_t w = write(fd, data + done, size - done);
        if (w <= 0) break;
        done += (size_t)w;
    }
    close(fd);
    return done == size ? 0 : -1;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char in[512], out[512];
    scratch("in.h5", in, sizeof in);
    scratch("out.h5", out, sizeof out);
    if (write_all(in, data, size) != 0) abort();
    /* A small voxel limit keeps each run fast; the budget logic is the same. */
    snow_load_def def = snow_load_def_default();
    def.max_voxels = 1 << 16;
    snow_contain_def contain = snow_contain_def_default();
    contain.max_seconds = 15; /* below libFuzzer's -timeout=20 */
    snow_grid *g = NULL;
    snow_status rc = snow_grid_load_contained(in, &def, &contain, &g);
    const char *msg = snow_last_error();
    if (rc != SNOW_OK && strstr(msg, "crashed while reading it") == NULL && strstr(msg, "took more than") == NULL) {
        snow_status plain = snow_grid_load(in, &def, &g);
        /* The child's memory limit is the one difference allowed. */
        if (plain != rc && rc != SNOW_ERR_LIMIT) {
            fprintf(stderr, "contained load %s, plain load %s: %s\n", snow_status_name(rc), snow_status_name(plain),
                    snow_last_error());
            abort();
        }
        rc = plain;
    }
    if (rc == SNOW_OK) {
        if (snow_grid_save(g, out) == SNOW_OK) {
            snow_grid *again = NULL;
            /* What libsnow wrote must load again. */
            if (snow_grid_load(out, &def, &again) != SNOW_OK) {
                fprintf(stderr, "reload failed: %s\n", snow_last_error());
                abort();
            }
            snow_grid_free(again);
        }
        snow_grid_free(g);
    }
    unlink(in);
    unlink(out);
    return 0;
}
