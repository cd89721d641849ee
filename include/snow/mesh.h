/* Polygon models as scenes (docs/mesh.md): triangle meshes read from OBJ,
 * PLY, STL, glTF 2.0 / GLB (through assimp) or given as arrays, turned into
 * the voxels of a grid (SPEC section 1) and kept as the scene's surfaces
 * (snow/surface.h). */
#ifndef SNOW_MESH_H
#define SNOW_MESH_H

#include <stdint.h>
#include "snow/export.h"
#include "snow/grid.h"
#include "snow/param.h"
#include "snow/scene.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct snow_mesh snow_mesh;

/* The model's up axis. Y is the default: glTF 2.0 is y-up by its
 * specification and Blender's OBJ/glTF/PLY exporters write y-up by default;
 * CAD tools' STL are often z-up (say SNOW_MESH_UP_Z). */
typedef enum snow_mesh_up {
    SNOW_MESH_UP_Y = 1,  /* file (x, y, z) -> scene (x, -z, y): a +90 degree turn about x */
    SNOW_MESH_UP_Z = 2   /* file axes are the scene's */
} snow_mesh_up;

/* How a model file becomes scene metres and voxels. CHOICE values are the
 * enum's: up 1 y, 2 z (0 is no axis); material the material codes, 2 object,
 * 3 ground. Rows: X(TYPE, name, default, BOUNDS, lower, upper, unit, help),
 * see snow/param.h. */
#define SNOW_MESH_PARAMS(X) \
    X(CHOICE, up, SNOW_MESH_UP_Y, CC, SNOW_MESH_UP_Y, SNOW_MESH_UP_Z, "0|y|z", "the model's up axis (y: glTF's and Blender's; CAD STL often z)") \
    X(DOUBLE, scale, 1.0, OC, 0, 1e9, "m", "metres per model unit (glTF's unit is the metre)") \
    X(CHOICE, material, SNOW_OBJECT, CC, SNOW_OBJECT, SNOW_GROUND, "air|snow|object|ground", "what the mesh's voxels are") \
    X(DOUBLE, temperature, NAN, NCC, -100, 1000, "C", "the mesh's voxels' temperature; NaN: melt's default for the material")

typedef struct snow_mesh_def {
    SNOW_MESH_PARAMS(SNOW_PARAM_FIELD)
    uint32_t cookie;     /* set by snow_mesh_def_default; do not touch */
} snow_mesh_def;

/* Row `index` (0..snow_mesh_param_count() - 1) of the table above. */
SNOW_API int snow_mesh_param_count(void);
SNOW_API snow_status snow_mesh_param(int index, snow_param_info *info);

SNOW_API snow_mesh_def snow_mesh_def_default(void);
/* The table's bounds. */
SNOW_API snow_status snow_mesh_def_validate(const snow_mesh_def *def);

/* Reads every triangle of every mesh of a model file, node transforms
 * applied, then the def's up axis and scale. Each mesh instance of the file
 * is one part. SNOW_ERR_IO if the file cannot be read, SNOW_ERR_FORMAT (the
 * message names the file) if it is not a model, has no triangles, or has a
 * vertex that is not finite. */
SNOW_API snow_status snow_mesh_load(const char *path, const snow_mesh_def *def, snow_mesh **out);

/* A one-part mesh from `vertices` [nv][3] (model units) and `triangles`
 * [nt][3] (indices into vertices); copied. `name` names it in messages
 * (may be NULL). */
SNOW_API snow_status snow_mesh_from_arrays(const double *vertices, int64_t vertex_count,
                                           const int32_t *triangles, int64_t triangle_count,
                                           const char *name, const snow_mesh_def *def, snow_mesh **out);
SNOW_API void snow_mesh_free(snow_mesh *mesh); /* accepts NULL */

/* After welding (vertices at the same position are one) and dropping
 * zero-area triangles. */
SNOW_API int64_t snow_mesh_vertex_count(const snow_mesh *mesh);
SNOW_API int64_t snow_mesh_triangle_count(const snow_mesh *mesh);
SNOW_API int snow_mesh_part_count(const snow_mesh *mesh);
/* Bounding box in scene metres. */
SNOW_API void snow_mesh_bounds(const snow_mesh *mesh, double lo[3], double hi[3]);

/* Sets every voxel of `grid` that the mesh holds to `material` (other voxels
 * unchanged): a voxel whose centre is inside by a vote of rays along x, y
 * and z (per part: winding number where the part is consistently oriented,
 * parity where it is not; a ray through a hole abstains), plus, where the
 * mesh is thinner than a voxel, the voxels its triangles pass through. */
SNOW_API snow_status snow_mesh_voxelize(const snow_mesh *mesh, snow_grid *grid, uint8_t material);

enum snow_mesh_ground {
    SNOW_MESH_GROUND_AUTO = 0, /* a ground slab under the models unless one of them is SNOW_GROUND */
    SNOW_MESH_GROUND_NONE = 1  /* no slab */
};

/* A scene around meshes. size counts only when voxel_size is 0; margin < 0:
 * the larger of 10 % of the longest edge and 8 voxels; snow_depth is cut
 * to the grid's height. max_voxels' upper bound is SNOW_GRID_DIM_MAX^3.
 * Rows: X(TYPE, name, default, BOUNDS, lower, upper, unit, help), see
 * snow/param.h. */
#define SNOW_MESH_SCENE_PARAMS(X) \
    X(INT, size, 128, CC, SNOW_SCENE_SIZE_MIN, SNOW_SCENE_SIZE_MAX, "voxels", "voxels along the models' longest edge") \
    X(DOUBLE, voxel_size, 0.0, CC, 0, 1e3, "m", "voxel edge; > 0 overrides size, 0: from size") \
    X(DOUBLE, margin, -1.0, CC, -1, 1e4, "m", "air beside and above the models for the snow; < 0: 10% of the longest edge, at least 8 voxels") \
    X(CHOICE, ground, SNOW_MESH_GROUND_AUTO, CC, 0, 1, "auto|none", "a ground slab under the models unless one is ground, or none") \
    X(INT, snow_depth, 0, CC, 0, SNOW_GRID_DIM_MAX, "voxels", "snow laid on every surface open to the sky") \
    X(INT64, max_voxels, SNOW_GRID_MAX_VOXELS_DEFAULT, CC, 1, 281474976710656.0, "voxels", "refuse larger grids (memory guard)")

typedef struct snow_mesh_scene_def {
    SNOW_MESH_SCENE_PARAMS(SNOW_PARAM_FIELD)
    uint32_t cookie;     /* set by snow_mesh_scene_def_default; do not touch */
} snow_mesh_scene_def;

/* Row `index` (0..snow_mesh_scene_param_count() - 1) of the table above. */
SNOW_API int snow_mesh_scene_param_count(void);
SNOW_API snow_status snow_mesh_scene_param(int index, snow_param_info *info);

SNOW_API snow_mesh_scene_def snow_mesh_scene_def_default(void);
/* The table's bounds. */
SNOW_API snow_status snow_mesh_scene_def_validate(const snow_mesh_scene_def *def);

/* A scene from `count` meshes placed as they are in the scene frame: a grid
 * around their bounding box (plus margins), the ground slab (its top at the
 * models' lowest point), ground meshes painted before object meshes, the
 * surfaces of all of them in /surface, temperatures if any mesh has one,
 * and a "scene" history entry. */
SNOW_API snow_status snow_mesh_scene_build(const snow_mesh_scene_def *def, const snow_mesh *const *meshes,
                                           int count, snow_grid **out);

#ifdef __cplusplus
}
#endif

#endif
