/* The voxel grid: the scene state every stage reads and writes (SPEC section 1).
 *
 * Arrays are C order [z][y][x] (x fastest), z up, +x east, +y north. The grid
 * owns its arrays; pointers handed out are borrowed: valid until the grid is
 * freed or the array is dropped, never to be freed by the caller. */
#ifndef SNOW_GRID_H
#define SNOW_GRID_H

#include <stddef.h>
#include <stdint.h>
#include "snow/export.h"
#include "snow/param.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Material codes (uint8), pinned by the file format. */
enum snow_material {
    SNOW_AIR = 0,
    SNOW_SNOW = 1,
    SNOW_OBJECT = 2,
    SNOW_GROUND = 3,
    SNOW_MATERIAL_COUNT = 4
};

/* Limits used both to validate and in the messages that report a violation. */
enum snow_grid_limits {
    SNOW_GRID_DIM_MAX = 65536                 /* voxels along one axis */
};
#define SNOW_GRID_MAX_VOXELS_DEFAULT 1073741824LL /* 1024^3: ~1 GiB material */

typedef struct snow_grid snow_grid;

/* A new grid. voxel_size and origin stop where a scene file does
 * (SNOW_FILE_VOXEL_SIZE_MAX, SNOW_FILE_COORD_MAX in snow/io.h), max_voxels at
 * SNOW_GRID_DIM_MAX^3; nx * ny * nz must not exceed max_voxels
 * (SNOW_ERR_LIMIT). Rows: X(TYPE, name, default, BOUNDS, lower, upper, unit,
 * help), see snow/param.h. */
#define SNOW_GRID_PARAMS(X) \
    X(INT, nx, 1, CC, 1, SNOW_GRID_DIM_MAX, "voxels", "voxels along x (east)") \
    X(INT, ny, 1, CC, 1, SNOW_GRID_DIM_MAX, "voxels", "voxels along y (north)") \
    X(INT, nz, 1, CC, 1, SNOW_GRID_DIM_MAX, "voxels", "voxels along z (up)") \
    X(DOUBLE, voxel_size, 0.02, OC, 0, 1e3, "m", "edge d of a cubic voxel") \
    X(VEC3, origin, (0.0, 0.0, 0.0), CC, -1e7, 1e7, "m", "scene-frame position of the grid's low corner") \
    X(INT64, max_voxels, SNOW_GRID_MAX_VOXELS_DEFAULT, CC, 1, 281474976710656.0, "voxels", "refuse larger grids (memory guard)")

typedef struct snow_grid_def {
    SNOW_GRID_PARAMS(SNOW_PARAM_FIELD)
    uint32_t cookie;     /* set by snow_grid_def_default; do not touch */
} snow_grid_def;

/* Row `index` (0..snow_grid_param_count() - 1) of the table above. */
SNOW_API int snow_grid_param_count(void);
SNOW_API snow_status snow_grid_param(int index, snow_param_info *info);

/* Defaults: 1x1x1 voxels of 0.02 m at the origin, max_voxels 1024^3. */
SNOW_API snow_grid_def snow_grid_def_default(void);
/* The table's bounds, then nx * ny * nz <= max_voxels (SNOW_ERR_LIMIT). */
SNOW_API snow_status snow_grid_def_validate(const snow_grid_def *def);

/* A new grid of AIR, clock at time 0, step 0, no temperature or deposit steps. */
SNOW_API snow_status snow_grid_create(const snow_grid_def *def, snow_grid **out);
SNOW_API snow_status snow_grid_clone(const snow_grid *grid, snow_grid **out);
SNOW_API void snow_grid_free(snow_grid *grid); /* accepts NULL */

SNOW_API void snow_grid_shape(const snow_grid *grid, int *nx, int *ny, int *nz);
SNOW_API int64_t snow_grid_voxel_count(const snow_grid *grid);
SNOW_API double snow_grid_voxel_size(const snow_grid *grid);
SNOW_API void snow_grid_origin(const snow_grid *grid, double origin[3]);
SNOW_API snow_status snow_grid_set_origin(snow_grid *grid, const double origin[3]);

/* The simulation clock: simulated seconds and steps taken by the stages. */
SNOW_API double snow_grid_time(const snow_grid *grid);
SNOW_API int64_t snow_grid_step(const snow_grid *grid);
SNOW_API snow_status snow_grid_set_clock(snow_grid *grid, double time, int64_t step);

/* Material codes [nz][ny][nx]; always present. */
SNOW_API uint8_t *snow_grid_material(snow_grid *grid);
SNOW_API const uint8_t *snow_grid_material_const(const snow_grid *grid);

/* Temperatures in degrees C [nz][ny][nx]; NULL until added. Adding keeps
 * existing values; `fill` initialises a newly made array. */
SNOW_API float *snow_grid_temperature(snow_grid *grid);
SNOW_API const float *snow_grid_temperature_const(const snow_grid *grid);
SNOW_API snow_status snow_grid_add_temperature(snow_grid *grid, float fill);
SNOW_API void snow_grid_drop_temperature(snow_grid *grid);

/* Accumulation step at which a snow voxel was laid (0 = pre-existing);
 * NULL until added; a new array is all zeros. */
SNOW_API uint32_t *snow_grid_deposit_step(snow_grid *grid);
SNOW_API const uint32_t *snow_grid_deposit_step_const(const snow_grid *grid);
SNOW_API snow_status snow_grid_add_deposit_step(snow_grid *grid);
SNOW_API void snow_grid_drop_deposit_step(snow_grid *grid);

/* Voxels of each material code: counts[SNOW_MATERIAL_COUNT]. */
SNOW_API void snow_grid_count_materials(const snow_grid *grid, int64_t counts[4]);

/* Checks what a file or a caller may have broken: material codes < 4 and
 * finite temperatures. The message names the first bad voxel. */
SNOW_API snow_status snow_grid_validate(const snow_grid *grid);

/* ---- Extra arrays: stage state stored beside the voxels (/flakes, /vortices).
 * Each has a path "group/name" below the file root, an element type and a
 * shape of 1 to 4 dimensions. The grid keeps its own copy. */
typedef enum snow_dtype {
    SNOW_DTYPE_U8 = 0,
    SNOW_DTYPE_I32 = 1,
    SNOW_DTYPE_U32 = 2,
    SNOW_DTYPE_I64 = 3,
    SNOW_DTYPE_F32 = 4,
    SNOW_DTYPE_F64 = 5
} snow_dtype;

SNOW_API size_t snow_dtype_size(snow_dtype dtype);

/* Stores (replacing any array of that path) a copy of `data`. */
SNOW_API snow_status snow_grid_set_array(snow_grid *grid, const char *path,
                                         snow_dtype dtype, int ndim,
                                         const int64_t *shape, const void *data);
/* The array at `path`, or NULL with *ndim = 0 if absent. */
SNOW_API const void *snow_grid_array(const snow_grid *grid, const char *path,
                                     snow_dtype *dtype, int *ndim, int64_t shape[4]);
SNOW_API void snow_grid_drop_array(snow_grid *grid, const char *path);
SNOW_API int snow_grid_array_count(const snow_grid *grid);
SNOW_API const char *snow_grid_array_path(const snow_grid *grid, int index);

#ifdef __cplusplus
}
#endif

#endif
