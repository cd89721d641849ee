/* Between libsnow and its OpenVDB module, libsnow_vdb.so (docs/export.md,
 * "VDB"). libsnow loads the module with dlopen on the first .vdb export, not
 * at start: OpenVDB takes 55 ms to load (its relocations), which linking it
 * would add to every snowtool command and every `import libsnow`. The
 * module calls nothing in libsnow: everything it needs comes in the request. */
#ifndef SNOW_EXPORT_VDB_MODULE_H
#define SNOW_EXPORT_VDB_MODULE_H

#include <stddef.h>

#define SNOW_VDB_MODULE_FILE "libsnow_vdb.so"
#define SNOW_VDB_MODULE_ENTRY "snow_vdb_module_write"

typedef struct snow_vdb_request {
    const char *path;         /* the file to write (libsnow's temporary path; it publishes it) */
    int nx, ny, nz;
    double voxel_size;
    double origin[3];
    const float *density;     /* [nz][ny][nx] */
    const float *temperature; /* [nz][ny][nx] or NULL */
    int y_up;                 /* swap the world axes: (x, y, z) -> (x, z, -y) */
    const char *creator;      /* the file's `creator` metadata */
} snow_vdb_request;

/* Writes the request's file: 0, or -1 with what OpenVDB said in message. */
typedef int (*snow_vdb_write_fn)(const snow_vdb_request *request, char *message, size_t size);

#endif
