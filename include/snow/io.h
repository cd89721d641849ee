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

/* What a scene file may hold (docs/format.md "Allowed values"): anything
 * else is refused at load with SNOW_ERR_FORMAT, so no stage fails later on a
 * value that came from a file. */
#define SNOW_FILE_VOXEL_SIZE_MIN 1e-3 /* m */
#define SNOW_FILE_VOXEL_SIZE_MAX 1e3  /* m */
#define SNOW_FILE_COORD_MAX 1e7       /* m: |origin|, |flake positions| */
#define SNOW_FILE_SPEED_MAX 1e4       /* m/s: |flake velocity| components */
#define SNOW_FILE_TIME_MAX 1e15       /* s: |time| */
/* The largest step a file may hold: 2^62 leaves room for any run of any
 * stage (at most 2^31 steps each) without signed overflow. */
#define SNOW_FILE_STEP_MAX 4611686018427387904LL

/* Default budget for the extra arrays (/flakes, /surface, ...) of one file. */
#define SNOW_LOAD_ARRAY_BYTES_DEFAULT 1073741824LL /* 1 GiB */

/* What a load may cost (memory guards; the upper bounds SNOW_GRID_DIM_MAX^3
 * voxels and 2^50 bytes). Rows: X(TYPE, name, default, BOUNDS, lower, upper,
 * unit, help), see snow/param.h. */
#define SNOW_LOAD_PARAMS(X) \
    X(INT64, max_voxels, SNOW_GRID_MAX_VOXELS_DEFAULT, CC, 1, 281474976710656.0, "voxels", "refuse files with more voxels") \
    X(INT64, max_array_bytes, SNOW_LOAD_ARRAY_BYTES_DEFAULT, CC, 0, 1125899906842624.0, "bytes", "refuse files whose extra arrays need more bytes in all")

typedef struct snow_load_def {
    SNOW_LOAD_PARAMS(SNOW_PARAM_FIELD)
    uint32_t cookie;         /* set by snow_load_def_default; do not touch */
} snow_load_def;

SNOW_API snow_load_def snow_load_def_default(void);
/* The table's bounds. */
SNOW_API snow_status snow_load_def_validate(const snow_load_def *def);
/* Row `index` (0..snow_load_param_count() - 1) of the table above. */
SNOW_API int snow_load_param_count(void);
SNOW_API snow_status snow_load_param(int index, snow_param_info *info);

/* Reads and validates a scene file. `def` may be NULL for the defaults;
 * its max_voxels (not the grid def's) bounds the grid it makes.
 * SNOW_ERR_IO: cannot open; SNOW_ERR_FORMAT: bad content; SNOW_ERR_LIMIT:
 * dimensions overflow or exceed max_voxels, extra arrays exceed
 * max_array_bytes, or a dataset declares far more than it stores. What a
 * file can and cannot make the loader do: docs/security.md. */
SNOW_API snow_status snow_grid_load(const char *path, const snow_load_def *def,
                                    snow_grid **out);

/* Builds the file in memory, writes it to an exclusive temporary file
 * ".<name>.tmp.XXXXXX" in the target's folder, then renames it over `path`:
 * an interrupted or failed write leaves no partial output. A replaced file
 * keeps its mode; a symlink is written through (docs/format.md, Writing). */
SNOW_API snow_status snow_grid_save(const snow_grid *grid, const char *path);

/* Checks, before any work, that `path` can be written: its folder exists
 * and is writable, it is not a folder, and an existing file there (or the
 * target of a symlink there) is a regular file you may write. SNOW_ERR_IO
 * otherwise; SNOW_ERR_ARGUMENT for a NULL or empty path. */
SNOW_API snow_status snow_check_output_path(const char *path);

/* snow_check_output_path, and `path` is not the file `input` (the same
 * path, a hard link to it or a symlink to it): SNOW_ERR_ARGUMENT. For every
 * stage that does not document writing in place. */
SNOW_API snow_status snow_check_output_for_input(const char *path, const char *input);

/* Writes an XDMF sidecar `xmf_path` describing the voxel arrays of the
 * scene file `h5_path` (as saved from `grid`) so ParaView can open it. */
SNOW_API snow_status snow_write_xdmf(const snow_grid *grid, const char *h5_path,
                                     const char *xmf_path);

#ifdef __cplusplus
}
#endif

#endif
