/* Scenes: solid primitives painted into a grid, the built-in scenes made from
 * them, and an initial snow layer (so melt can run before accumulation). */
#ifndef SNOW_SCENE_H
#define SNOW_SCENE_H

#include <stdint.h>
#include "snow/export.h"
#include "snow/grid.h"
#include "snow/param.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

enum snow_scene_limits {
    SNOW_SCENE_SIZE_MIN = 8,     /* below this the lantern's parts vanish */
    SNOW_SCENE_SIZE_MAX = 1024
};

/* A built-in scene's parameters. Further checks: name is one of
 * snow_scene_name(), snow_depth < size. voxel_size's upper bound is the
 * largest a scene file holds (SNOW_FILE_VOXEL_SIZE_MAX, snow/io.h). Rows:
 * X(TYPE, name, default, BOUNDS, lower, upper, unit, help), see snow/param.h. */
#define SNOW_SCENE_PARAMS(X) \
    X(STRING, name, "lantern", CC, 0, 0, "", "built-in scene: ground, post, lantern or cylinder") \
    X(INT, size, 128, CC, SNOW_SCENE_SIZE_MIN, SNOW_SCENE_SIZE_MAX, "voxels", "grid edge: the grid is size^3 voxels (snowtool scene --mesh: voxels along the models' longest edge)") \
    X(DOUBLE, voxel_size, 0.02, OC, 0, 1e3, "m", "voxel edge (SPEC section 1)") \
    X(INT, snow_depth, 0, CC, 0, SNOW_SCENE_SIZE_MAX - 1, "voxels", "snow on every upward surface open to the sky (< size)")

typedef struct snow_scene_def {
    SNOW_SCENE_PARAMS(SNOW_PARAM_FIELD)
    uint32_t cookie;     /* set by snow_scene_def_default; do not touch */
} snow_scene_def;

/* Row `index` (0..snow_scene_param_count() - 1) of the table above. */
SNOW_API int snow_scene_param_count(void);
SNOW_API snow_status snow_scene_param(int index, snow_param_info *info);

/* Defaults: "lantern", size 128, voxel 0.02 m, no snow. */
SNOW_API snow_scene_def snow_scene_def_default(void);
/* The table's bounds and the checks above. */
SNOW_API snow_status snow_scene_def_validate(const snow_scene_def *def);

/* Builds a built-in scene and records a "scene" history entry. */
SNOW_API snow_status snow_scene_build(const snow_scene_def *def, snow_grid **out);

/* The built-in scene names, index 0..count-1. */
SNOW_API int snow_scene_count(void);
SNOW_API const char *snow_scene_name(int index);
SNOW_API const char *snow_scene_description(int index);

/* Primitives, in metres in the scene frame (voxel (i,j,k) has its centre at
 * origin + d*(i+0.5, j+0.5, k+0.5)). A voxel takes `material` when its
 * centre lies inside the shape; `material` may be SNOW_AIR to carve. */
SNOW_API snow_status snow_grid_fill_box(snow_grid *grid, const double lo[3],
                                        const double hi[3], uint8_t material);
/* Upright (axis +z) frustum from `base` (centre of the bottom disc) up
 * `height` m; radius r_bottom at the base, r_top at the top. A cylinder has
 * r_top = r_bottom, a cone r_top = 0. */
SNOW_API snow_status snow_grid_fill_frustum(snow_grid *grid, const double base[3],
                                            double r_bottom, double r_top,
                                            double height, uint8_t material);
SNOW_API snow_status snow_grid_fill_sphere(snow_grid *grid, const double centre[3],
                                           double radius, uint8_t material);

/* Lays `depth` voxels of SNOW above every solid, non-snow voxel whose column
 * is open to the sky straight above (a uniform fall from above). Fails, and
 * changes nothing, if the layer would leave the grid. */
SNOW_API snow_status snow_grid_lay_snow(snow_grid *grid, int depth);

#ifdef __cplusplus
}
#endif

#endif
