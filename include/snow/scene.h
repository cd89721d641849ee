/* Scenes: solid primitives painted into a grid, the built-in scenes made from
 * them, and an initial snow layer (so melt can run before accumulation). */
#ifndef SNOW_SCENE_H
#define SNOW_SCENE_H

#include <stdint.h>
#include "snow/export.h"
#include "snow/grid.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

enum snow_scene_limits {
    SNOW_SCENE_SIZE_MIN = 8,     /* below this the lantern's parts vanish */
    SNOW_SCENE_SIZE_MAX = 1024
};

typedef struct snow_scene_def {
    const char *name;    /* "ground", "post", "lantern" or "cylinder" */
    int size;            /* grid is size^3 voxels, SNOW_SCENE_SIZE_MIN..MAX */
    double voxel_size;   /* m, > 0; default 0.02 (SPEC section 1) */
    int snow_depth;      /* voxels of snow on every upward surface open to the sky; >= 0 */
    uint32_t cookie;     /* set by snow_scene_def_default; do not touch */
} snow_scene_def;

/* Defaults: "lantern", size 128, voxel 0.02 m, no snow. */
SNOW_API snow_scene_def snow_scene_def_default(void);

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
