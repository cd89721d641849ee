/* Private to the exporters (docs/export.md): the level-set mesher, the
 * atomic output file and the per-format writers. */
#ifndef SNOW_EXPORT_INTERNAL_H
#define SNOW_EXPORT_INTERNAL_H

#include <stdio.h>

#include "internal.h"
#include "snow/snowout.h"

/* ---- export_def.c ---- */
/* def->up resolved for `format`. */
snow_export_up export_up(const snow_export_def *def, snow_export_format format);

/* ---- export_mesh.c ---- */
/* The iso-level set of a [nz][ny][nx] field sampled at the voxel centres,
 * closed at the grid box (0 beyond it), outward = toward values <= iso.
 * With `walls`, the field must be 0 in the opaque voxels, and the surface
 * meets them (and the box) at their faces. temperature / deposit may be
 * NULL; they fill mesh->temperature / age from the voxel at each vertex's
 * inner end. */
snow_status export_level_set(const snow_grid *grid, const float *field, double iso, int walls,
                             const float *temperature, const uint32_t *deposit, snow_export_mesh *mesh);
/* Keeps at most `faces` triangles (meshoptimizer), then drops unused vertices. */
snow_status export_decimate(snow_export_mesh *mesh, int64_t faces);
/* Rotates a mesh in place to y up: (x, y, z) -> (x, z, -y). */
void export_mesh_y_up(snow_export_mesh *mesh);

/* ---- export_file.c: atomic output ---- */
/* The writers print to `f`, a memory stream (snow_output); commit writes the
 * bytes with snow_write_file_atomic, so an export replaces its target as a
 * scene file does (docs/format.md "Writing"). */
typedef struct export_file {
    FILE *f;          /* = out.f */
    snow_output out;
    const char *path;
} export_file;
/* Checks `path` (snow_check_output_path) and opens the stream. */
snow_status export_file_open(export_file *out, const char *path);
/* Writes the file atomically; on any failure (or if `ok` is 0) leaves the
 * target as it was. Always closes. */
snow_status export_file_commit(export_file *out, int ok);
/* The temporary path alone (for writers that open files themselves: OpenVDB):
 * *tmp is a fresh empty file beside `path`; rename or remove it. */
snow_status export_temp_path(const char *path, char **tmp);
snow_status export_publish(const char *tmp, const char *path);

/* ---- export_write.c: mesh formats ---- */
/* `meshes` (count 1 or 2: snow, then objects) with names; normals and
 * attributes as the format carries them. */
snow_status export_write_mesh(const char *path, snow_export_format format, const snow_export_mesh *meshes,
                              const char *const *names, int count);

/* ---- export_height.c ---- */
snow_status export_write_height(const char *path, snow_export_format format, const snow_grid *grid,
                                const float *depth, double metres_per_unit, double *unit_used);

/* ---- export_vdb.c (through the OpenVDB module; refuses when built without OpenVDB) ---- */
/* SNOW_OK if .vdb files can be written (the OpenVDB module loads); else the
 * reason, for an export to `path` (or NULL). */
snow_status export_vdb_ready(const char *path);
/* density [nz][ny][nx] and temperature (or NULL), index (x, y, z) -> world
 * origin + (index + 0.5) * voxel_size; y_up swaps the world axes. */
snow_status export_write_vdb(const char *path, int nx, int ny, int nz, double voxel_size, const double origin[3],
                             const float *density, const float *temperature, int y_up);

#endif
