/* HDF5 scene files, format "libsnow-scene" version 1 (SPEC section 2;
 * docs/format.md). Reading validates everything; writing is atomic. */
#ifndef SNOW_IO_H
#define SNOW_IO_H

#include <stdint.h>
#include "snow/export.h"
#include "snow/grid.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SNOW_FORMAT_NAME "libsnow-scene"
enum { SNOW_FORMAT_VERSION = 1 };

typedef struct snow_load_def {
    int64_t max_voxels;  /* refuse files with more voxels (memory guard), >= 1 */
    uint32_t cookie;     /* set by snow_load_def_default; do not touch */
} snow_load_def;

SNOW_API snow_load_def snow_load_def_default(void);

/* Reads and validates a scene file. `def` may be NULL for the defaults;
 * its max_voxels (not the grid def's) bounds the grid it makes.
 * SNOW_ERR_IO: cannot open; SNOW_ERR_FORMAT: bad content; SNOW_ERR_LIMIT:
 * dimensions overflow or exceed max_voxels. */
SNOW_API snow_status snow_grid_load(const char *path, const snow_load_def *def,
                                    snow_grid **out);

/* Writes to a temporary file in the target's folder, then renames it over
 * `path`: an interrupted or failed write leaves no partial output. */
SNOW_API snow_status snow_grid_save(const snow_grid *grid, const char *path);

/* Checks, before any work, that `path` can be written: its folder exists
 * and is writable, and it is not a folder itself. SNOW_ERR_IO otherwise;
 * SNOW_ERR_ARGUMENT for a NULL or empty path. */
SNOW_API snow_status snow_check_output_path(const char *path);

/* Writes an XDMF sidecar `xmf_path` describing the voxel arrays of the
 * scene file `h5_path` (as saved from `grid`) so ParaView can open it. */
SNOW_API snow_status snow_write_xdmf(const snow_grid *grid, const char *h5_path,
                                     const char *xmf_path);

#ifdef __cplusplus
}
#endif

#endif
