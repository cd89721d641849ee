/* Object surfaces: the triangles of the scene's objects, kept beside the
 * voxels so that pictures and exports can show true surfaces instead of voxel
 * staircases (docs/format.md, "Object surfaces").
 *
 * They live in the grid's extra arrays (saved under /surface, carried by
 * snow_grid_clone and by every stage):
 *   surface/vertices       F32 [nv][3]  scene metres, the grid's frame (x east, y north, z up)
 *   surface/normals        F32 [nv][3]  unit vertex normals (creases: vertices duplicated)
 *   surface/triangles      I32 [nt][3]  vertex indices, counter-clockwise seen from outside
 *   surface/part           I32 [nt]     part index per triangle, 0..np-1
 *   surface/part_material  U8  [np]     SNOW_OBJECT or SNOW_GROUND per part
 * Either all five are present or none. */
#ifndef SNOW_SURFACE_H
#define SNOW_SURFACE_H

#include <stdint.h>
#include "snow/export.h"
#include "snow/grid.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define SNOW_SURFACE_VERTICES "surface/vertices"
#define SNOW_SURFACE_NORMALS "surface/normals"
#define SNOW_SURFACE_TRIANGLES "surface/triangles"
#define SNOW_SURFACE_PART "surface/part"
#define SNOW_SURFACE_PART_MATERIAL "surface/part_material"

/* Borrowed pointers into the grid's arrays (transient: valid until the grid
 * is freed or its surface replaced; do not store). */
typedef struct snow_surface_view {
    int64_t vertex_count;          /* nv */
    int64_t triangle_count;        /* nt */
    int64_t part_count;            /* np */
    const float *vertices;         /* [nv][3] m */
    const float *normals;          /* [nv][3] unit */
    const int32_t *triangles;      /* [nt][3] */
    const int32_t *part;           /* [nt] */
    const uint8_t *part_material;  /* [np] */
} snow_surface_view;

/* 1 if the grid has any surface/ array, else 0. */
SNOW_API int snow_surface_present(const snow_grid *grid);

/* SNOW_OK if the grid has no surface or a consistent one: all five arrays,
 * their types and shapes, finite vertices, unit normals, indices in range,
 * part materials SNOW_OBJECT or SNOW_GROUND. Else SNOW_ERR_FORMAT with a
 * message naming the array and the first bad element. */
SNOW_API snow_status snow_surface_validate(const snow_grid *grid);

/* Fills `out` with the grid's (validated) surface; SNOW_ERR_STATE if it has none. */
SNOW_API snow_status snow_surface_get(const snow_grid *grid, snow_surface_view *out);

/* Replaces the grid's surface by a copy of `s` after validating it
 * (SNOW_ERR_ARGUMENT, naming the array and element, if it is inconsistent:
 * the grid is unchanged then; after a memory failure it has no surface). */
SNOW_API snow_status snow_surface_set(snow_grid *grid, const snow_surface_view *s);

/* Removes the five surface arrays (no-op without them). */
SNOW_API void snow_surface_drop(snow_grid *grid);

#ifdef __cplusplus
}
#endif

#endif
