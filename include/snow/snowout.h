/* Snow out to other 3D tools (docs/export.md): the snow as a watertight
 * triangle mesh (PLY, OBJ, glTF binary, STL), as a volume (OpenVDB) or as a
 * height map of snow depth (16-bit PNG, 32-bit float TIFF).
 *
 * The mesh is the 0.5 level set of the renderer's blurred snow occupancy
 * (SPEC section 7, "Density"), so it looks like the render, not like voxels.
 * (This header is not snow/export.h: that one holds the symbol-visibility
 * macro.) */
#ifndef SNOW_SNOWOUT_H
#define SNOW_SNOWOUT_H

#include <stdint.h>
#include "snow/export.h"
#include "snow/grid.h"
#include "snow/param.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum snow_export_format {
    SNOW_EXPORT_AUTO = 0,     /* from the output path's extension */
    SNOW_EXPORT_PLY = 1,      /* binary little-endian PLY: normals, temperature, age, part */
    SNOW_EXPORT_OBJ = 2,      /* Wavefront OBJ: one object per mesh, normals */
    SNOW_EXPORT_GLB = 3,      /* glTF 2.0 binary: one node per mesh, normals, _TEMPERATURE, _AGE */
    SNOW_EXPORT_STL = 4,      /* binary STL: every triangle in one solid */
    SNOW_EXPORT_VDB = 5,      /* OpenVDB: float grids density and temperature */
    SNOW_EXPORT_HEIGHT_PNG = 6,  /* snow depth, 16-bit grey PNG, depth = value * metres_per_unit */
    SNOW_EXPORT_HEIGHT_TIFF = 7  /* snow depth in metres, 32-bit float TIFF */
} snow_export_format;

/* Up axis of the written coordinates. The scene is z-up (x east, y north);
 * y-up maps a scene point (x, y, z) to (x, z, -y), a rotation, so the
 * winding stays outward. */
typedef enum snow_export_up {
    SNOW_UP_DEFAULT = 0,      /* per format: y for glTF (its spec) and OBJ, z for the others */
    SNOW_UP_Z = 1,
    SNOW_UP_Y = 2
} snow_export_up;

enum snow_export_limits {
    SNOW_EXPORT_FACES_MAX = 1 << 30   /* largest --faces budget */
};

/* The export's parameters. Rows: X(TYPE, name, default, BOUNDS, lower,
 * upper, unit, help), see snow/param.h. format and up are CHOICEs in the
 * order of snow_export_format and snow_export_up. faces is further 0 or at
 * least 4 (and needs meshoptimizer when not 0). */
#define SNOW_EXPORT_PARAMS(X) \
    X(CHOICE, format, SNOW_EXPORT_AUTO, CC, 0, 7, "auto|ply|obj|glb|stl|vdb|height_png|height_tiff", "file format; auto: from the output path's extension") \
    X(CHOICE, up, SNOW_UP_DEFAULT, CC, 0, 2, "default|z|y", "up axis of the written coordinates; default: y for glTF and OBJ, z for the others") \
    X(DOUBLE, smoothing, 1.25, CC, 0, 3, "voxels", "blur of the snow occupancy, sigma (the renderer's default)") \
    X(INT64, faces, 0, CC, 0, SNOW_EXPORT_FACES_MAX, "", "decimate the snow mesh to at most this many triangles (0: keep all, else 4 or more; meshoptimizer)") \
    X(BOOL, objects, false, CC, 0, 1, "", "also write the object surfaces (surface/ arrays, else the opaque voxels' level set)") \
    X(BOOL, attributes, true, CC, 0, 1, "", "per-vertex temperature (C) and deposit age (steps) where the format carries them") \
    X(DOUBLE, metres_per_unit, 0.0, CC, 0, 1e3, "m", "16-bit height map: depth of one unit; 0: the deepest snow is 65535") \
    X(INT, threads, 0, CC, 0, 1024, "", "OpenMP threads, 0: OpenMP's default")

typedef struct snow_export_def {
    SNOW_EXPORT_PARAMS(SNOW_PARAM_FIELD)
    uint32_t cookie;         /* set by snow_export_def_default; do not touch */
} snow_export_def;

/* Row `index` (0..snow_export_param_count() - 1) of the table above. */
SNOW_API int snow_export_param_count(void);
SNOW_API snow_status snow_export_param(int index, snow_param_info *info);

/* Every field within its table's bounds, faces 0 or >= 4 and a build with
 * meshoptimizer for faces != 0; the message names the first bad field. */
SNOW_API snow_status snow_export_def_validate(const snow_export_def *def);

SNOW_API snow_export_def snow_export_def_default(void);

/* The format an output path's extension names (.ply .obj .glb .stl .vdb
 * .png .tif .tiff, any case), or SNOW_EXPORT_AUTO if none. */
SNOW_API snow_export_format snow_export_format_of(const char *path);

/* A triangle mesh owned by the library (free with snow_export_mesh_free). */
typedef struct snow_export_mesh {
    int64_t vertex_count, triangle_count;
    float *vertices;         /* [vertex_count][3], scene metres (z up) */
    float *normals;          /* [vertex_count][3], unit, outward */
    int32_t *triangles;      /* [triangle_count][3], counter-clockwise seen from outside */
    float *temperature;      /* [vertex_count] C, or NULL (no temperatures or attributes off) */
    float *age;              /* [vertex_count] steps since the snow was laid, or NULL */
} snow_export_mesh;

/* The snow's level set, decimated to def->faces if set. Empty (counts 0,
 * pointers NULL) if the grid holds no snow. */
SNOW_API snow_status snow_export_snow_mesh(const snow_grid *grid, const snow_export_def *def, snow_export_mesh *out);

/* The object surfaces: the grid's surface/ arrays if it has them, else the
 * 0.5 level set of the blurred OBJECT/GROUND indicator. */
SNOW_API snow_status snow_export_object_mesh(const snow_grid *grid, const snow_export_def *def, snow_export_mesh *out);

SNOW_API void snow_export_mesh_free(snow_export_mesh *mesh); /* frees the arrays, zeroes the counts; accepts NULL */

/* Enclosed volume, m^3 (divergence theorem; exact for a closed mesh). */
SNOW_API double snow_export_mesh_volume(const snow_export_mesh *mesh);

/* Snow depth per column, m, [ny][nx]: the column sum of the blurred snow
 * occupancy times the voxel size (equal to the snow voxels' depth where the
 * blur does not spill sideways). */
SNOW_API snow_status snow_height_map(const snow_grid *grid, const snow_export_def *def, float *depth);

/* Writes `path` atomically (a temporary file renamed over it) in def->format
 * (or the extension's). *metres_per_unit, if not NULL, receives the height
 * map's unit (1 for TIFF, 0 for the other formats). */
SNOW_API snow_status snow_export(const snow_grid *grid, const char *path, const snow_export_def *def,
                                 double *metres_per_unit);

/* An XDMF temporal collection `xmf_path` of the scene files `h5_paths`
 * (e.g. the states of snowtool melt --states), so ParaView and VisIt play
 * them: one uniform grid per file like snow_write_xdmf's sidecar (paths
 * relative to the .xmf's folder), at the file's time, ordered by time.
 * Every file is loaded and validated (one at a time); two at the same time
 * are SNOW_ERR_FORMAT. Written atomically. */
SNOW_API snow_status snow_write_xdmf_series(const char *const *h5_paths, int count, const char *xmf_path);

/* 1 if this build writes OpenVDB files, 0 if not: built without OpenVDB, or
 * its module (libsnow_vdb.so, loaded on first use) cannot be loaded;
 * snow_last_error() then says which. Likewise for the meshoptimizer decimation. */
SNOW_API int snow_export_has_vdb(void);
SNOW_API int snow_export_has_decimation(void);

#ifdef __cplusplus
}
#endif

#endif
