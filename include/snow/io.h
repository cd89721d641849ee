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
 * file can and cannot make the loader do: docs/security.md. For a file you
 * do not trust, snow_grid_load_contained (below): HDF5 1.10 can crash on
 * one in this process. */
SNOW_API snow_status snow_grid_load(const char *path, const snow_load_def *def,
                                    snow_grid **out);

/* ---- loading a file you do not trust (docs/security.md, "Contained loads") ----
 * HDF5 1.10 can crash on a crafted file inside its own decoders, before
 * libsnow sees a value. A contained load first runs the same snow_grid_load
 * in a fork()ed child process under memory, CPU and wall-clock limits; only
 * if the child loaded the file cleanly does this process load it. */
#define SNOW_CONTAIN_PARAMS(X) \
    X(DOUBLE, max_seconds, 0.0, CC, 0, 1e9, "s", "wall-clock limit of the child; 0: 60 s + 1 s per MiB of file") \
    X(INT64, max_bytes, 0, CC, 0, 1125899906842624.0, "bytes", "memory the child may map beyond what it inherits; 0: from the file size and the load def (docs/security.md)")

typedef struct snow_contain_def {
    SNOW_CONTAIN_PARAMS(SNOW_PARAM_FIELD)
    uint32_t cookie;    /* set by snow_contain_def_default; do not touch */
} snow_contain_def;

SNOW_API snow_contain_def snow_contain_def_default(void);
/* The table's bounds. */
SNOW_API snow_status snow_contain_def_validate(const snow_contain_def *def);
SNOW_API int snow_contain_param_count(void);
SNOW_API snow_status snow_contain_param(int index, snow_param_info *info);

/* 1 where loads can be contained (POSIX: fork), 0 where
 * snow_grid_load_contained is a plain snow_grid_load (e.g. Windows). */
SNOW_API int snow_contain_available(void);

/* snow_grid_load, with the file first read by a child process (above);
 * `contain` may be NULL for the defaults. The result is the child's: its
 * status and message when it refused the file; SNOW_ERR_FORMAT naming the
 * file and the HDF5 version when the child crashed (a signal, or a
 * sanitizer's abort); SNOW_ERR_LIMIT when it ran past max_seconds or ran
 * out of its max_bytes; SNOW_ERR_NOMEM when no child can be started.
 * Call it from one thread at a time per process while no other thread is
 * inside HDF5 (the child inherits HDF5's lock as fork found it; a child
 * that waits on it ends at max_seconds as SNOW_ERR_LIMIT). */
SNOW_API snow_status snow_grid_load_contained(const char *path, const snow_load_def *def,
                                              const snow_contain_def *contain, snow_grid **out);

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
