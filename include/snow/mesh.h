/* Polygon models as scenes (docs/mesh.md): triangle meshes read from OBJ,
 * PLY, STL, glTF 2.0 / GLB (through assimp) or given as arrays, turned into
 * the voxels of a grid (SPEC section 1) and kept as the scene's surfaces
 * (snow/surface.h). */
#ifndef SNOW_MESH_H
#define SNOW_MESH_H

#include <stdint.h>
#include "snow/export.h"
#include "snow/grid.h"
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

typedef struct snow_mesh_def {
    int up;              /* snow_mesh_up; default SNOW_MESH_UP_Y */
    double scale;        /* metres per model unit, finite, > 0; default 1 (glTF's unit is the metre) */
    int material;        /* SNOW_OBJECT (default) or SNOW_GROUND for the mesh's voxels */
    double temperature;  /* C of the mesh's voxels, [-100, 1000]; NaN (default): melt's default for the material */
    uint32_t cookie;     /* set by snow_mesh_def_default; do not touch */
} snow_mesh_def;

SNOW_API snow_mesh_def snow_mesh_def_default(void);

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

typedef struct snow_mesh_scene_def {
    int size;            /* voxels along the models' longest edge, SNOW_SCENE_SIZE_MIN..MAX; default 128 */
    double voxel_size;   /* m; > 0 overrides size; default 0 (from size) */
    double margin;       /* m of air beside and above the models for the snow; < 0 (default): the
                            larger of 10 % of the longest edge and 8 voxels */
    int ground;          /* enum snow_mesh_ground; default SNOW_MESH_GROUND_AUTO */
    int snow_depth;      /* voxels of snow laid on every surface open to the sky (snow_grid_lay_snow); default 0 */
    int64_t max_voxels;  /* refuse larger grids, >= 1; default SNOW_GRID_MAX_VOXELS_DEFAULT */
    uint32_t cookie;     /* set by snow_mesh_scene_def_default; do not touch */
} snow_mesh_scene_def;

SNOW_API snow_mesh_scene_def snow_mesh_scene_def_default(void);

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
