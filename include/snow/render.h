/* Rendering snow cover (SPEC section 7): single-scattering volume rendering of
 * the snow voxels with density fluctuation, plus shaded opaque surfaces for
 * objects and ground, seen through a pinhole camera.
 *
 * Two ways to use it:
 *   snow_render_image(grid, &def, rgb)        one picture, everything built
 *   snow_render_prepare(grid, &def, &ctx);    the density field and the light
 *   snow_render_draw(ctx, &camera, rgb); ...  volumes once, then any number of
 *   snow_render_free(ctx);                    camera views of the same state
 *
 * Units: positions in metres in the scene frame (voxel (i,j,k) has its centre
 * at origin + d*(i+0.5, j+0.5, k+0.5)); angles in degrees; azimuths are
 * compass bearings clockwise from north (+y) toward east (+x); radiances are
 * relative ("a white Lambert surface lit head-on by the sun has radiance
 * sun_intensity"). Images are [height][width][3], row 0 at the top. */
#ifndef SNOW_RENDER_H
#define SNOW_RENDER_H

#include <stddef.h>
#include <stdint.h>
#include "snow/export.h"
#include "snow/grid.h"
#include "snow/param.h"
#include "snow/progress.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

enum snow_render_limits {
    SNOW_RENDER_SIZE_MAX = 16384,     /* pixels along one image axis */
    SNOW_RENDER_SPP_MAX = 4096,       /* samples per pixel */
    SNOW_RENDER_OCTAVES_MAX = 8,      /* multiple-scattering octaves */
    SNOW_RENDER_SKY_DIRECTIONS_MAX = 64
};

/* Camera presets framing the scene's objects (snow_render_view). */
typedef enum snow_render_view_kind {
    SNOW_RENDER_VIEW_FRONT = 0,   /* from the south, slightly above */
    SNOW_RENDER_VIEW_ISO = 1,     /* from the south-west, 30 degrees up */
    SNOW_RENDER_VIEW_TOP = 2      /* straight down, north up in the picture */
} snow_render_view_kind;

/* Quality presets for step and spp (snow_render_set_quality). */
typedef enum snow_render_quality {
    SNOW_RENDER_DRAFT = 0,        /* step 0.5 voxel, 1 sample per pixel */
    SNOW_RENDER_FINAL = 1         /* step 0.25 voxel, 8 samples per pixel */
} snow_render_quality;

/* The pinhole camera's parameters (its own table, stage "render_camera";
 * snowtool's --fov, --width, --height; position and look_at come from
 * --view, --camera and --look-at). Rows: X(TYPE, name, default, BOUNDS,
 * lower, upper, unit, help), see snow/param.h. The default is the iso view
 * of a 128^3 lantern at 0.02 m, 640x480. */
#define SNOW_RENDER_CAMERA_PARAMS(X) \
    X(VEC3, position, (-0.52, -0.52, 2.35), OO, -INFINITY, INFINITY, "m", "pinhole, scene frame; must not lie inside OBJECT or GROUND") \
    X(VEC3, look_at, (1.28, 1.28, 0.72), OO, -INFINITY, INFINITY, "m", "point the camera looks at; must differ from position") \
    X(DOUBLE, fov, 35.0, CC, 1, 170, "deg", "vertical field of view") \
    X(INT, width, 640, CC, 1, SNOW_RENDER_SIZE_MAX, "pixels", "image width") \
    X(INT, height, 480, CC, 1, SNOW_RENDER_SIZE_MAX, "pixels", "image height")

typedef struct snow_render_camera {
    SNOW_RENDER_CAMERA_PARAMS(SNOW_PARAM_FIELD)
} snow_render_camera;
/* The stage's def name (snow_<stage>_def) for generic code. */
typedef snow_render_camera snow_render_camera_def;

/* The renderer's parameters (SPEC section 7). Rows as above. */
#define SNOW_RENDER_PARAMS(X) \
    X(DOUBLE, sun_azimuth, 130.0, CC, -360, 360, "deg", "direction toward the sun, clockwise from north") \
    X(DOUBLE, sun_elevation, 30.0, CC, -90, 90, "deg", "above the horizon (below 0: no direct sun)") \
    X(VEC3, sun_color, (1.0, 0.96, 0.90), CC, 0, 100, "", "sun radiance scale per linear RGB channel") \
    X(VEC3, sky_color, (0.30, 0.37, 0.50), CC, 0, 100, "", "uniform sky radiance per linear RGB channel") \
    X(INT, sky_directions, 12, CC, 1, SNOW_RENDER_SKY_DIRECTIONS_MAX, "", "upper-hemisphere sweeps for sky visibility") \
    X(DOUBLE, optical_depth, 3.0, CC, 0.01, 50, "per voxel", "extinction of dense snow per voxel edge (sigma_t * d)") \
    X(DOUBLE, albedo, 0.97, CC, 0, 1, "", "single-scattering albedo") \
    X(DOUBLE, g, 0.25, CC, -0.99, 0.99, "", "Henyey-Greenstein asymmetry of the first octave") \
    X(INT, octaves, 1, CC, 1, SNOW_RENDER_OCTAVES_MAX, "", "multiple-scattering octaves (1: plain single scattering)") \
    X(DOUBLE, octave_extinction, 0.5, CC, 0, 1, "", "factor a on the sun's optical depth per octave") \
    X(DOUBLE, octave_contribution, 0.5, CC, 0, 1, "", "factor b on the contribution per octave") \
    X(DOUBLE, octave_g, 0.5, CC, 0, 1, "", "factor c on g per octave") \
    X(DOUBLE, bulk_amplitude, 0.25, CC, 0, 1, "", "A_b of the bulk noise") \
    X(DOUBLE, bulk_period, 4.0, CC, 0.25, 64, "voxels", "period of the bulk noise") \
    X(DOUBLE, grain_amplitude, 0.8, CC, 0, 4, "", "A_s of the surface grain") \
    X(DOUBLE, grain_period, 0.5, CC, 0.05, 16, "voxels", "period of the surface grain") \
    X(DOUBLE, smoothing, 1.25, CC, 0, 3, "voxels", "blur (sigma) of the occupancy before the surface band: rounds one-voxel terraces, thinner layers lose density") \
    X(VEC3, object_albedo, (0.30, 0.29, 0.27), CC, 0, 1, "", "OBJECT (stone) reflectance per linear RGB channel") \
    X(VEC3, ground_albedo, (0.09, 0.075, 0.06), CC, 0, 1, "", "GROUND reflectance per linear RGB channel") \
    X(DOUBLE, step, 0.5, CC, 0.01, 1, "voxels", "ray-march step") \
    X(INT, spp, 1, CC, 1, SNOW_RENDER_SPP_MAX, "", "samples per pixel (jittered pixel position and step)") \
    X(DOUBLE, exposure, 0.0, CC, -16, 16, "stops", "above the automatic exposure (lit snow near white)") \
    X(BOOL, empty_space_skipping, true, CC, 0, 1, "", "skip 8^3 blocks without snow (same picture, faster)") \
    X(SEED, seed, 0, CC, 0, 0, "", "key of the noise and of the jitter (Philox)") \
    X(INT, threads, 0, CC, 0, 1024, "", "OpenMP threads, 0: OpenMP's default")

typedef struct snow_render_def {
    snow_render_camera camera; /* its own table, SNOW_RENDER_CAMERA_PARAMS */
    SNOW_RENDER_PARAMS(SNOW_PARAM_FIELD)
    snow_progress progress;  /* called between bands of image rows, from the calling thread */
    uint32_t cookie;         /* set by snow_render_def_default; do not touch */
} snow_render_def;

/* Rows `index` (0..count - 1) of the two tables above. */
SNOW_API int snow_render_param_count(void);
SNOW_API snow_status snow_render_param(int index, snow_param_info *info);
SNOW_API int snow_render_camera_param_count(void);
SNOW_API snow_status snow_render_camera_param(int index, snow_param_info *info);

/* Defaults: morning sun (azimuth 130, elevation 30), effective g = 0.25 with
 * one octave, optical depth 3 per voxel, albedo 0.97, draft quality; the
 * camera snow_render_camera_def_default(). */
SNOW_API snow_render_def snow_render_def_default(void);
SNOW_API snow_render_camera snow_render_camera_def_default(void);

/* Every field within its table's bounds (the camera's are checked by
 * snow_render_camera_def_validate, and against the grid when drawing). */
SNOW_API snow_status snow_render_def_validate(const snow_render_def *def);
SNOW_API snow_status snow_render_camera_def_validate(const snow_render_camera *camera);

/* Quality presets by name: "draft" (step 0.5 voxel, 1 spp, the default) and
 * "final" (step 0.25 voxel, 8 spp); they set step and spp only. The names
 * are 0..snow_render_preset_count() - 1 in snow_render_quality's order;
 * NULL outside that range. */
SNOW_API snow_status snow_render_preset(snow_render_def *def, const char *name);
SNOW_API int snow_render_preset_count(void);
SNOW_API const char *snow_render_preset_name(int index);

/* snow_render_preset by the enum. */
SNOW_API snow_status snow_render_set_quality(snow_render_def *def, snow_render_quality quality);

/* Sets def->camera (position, look_at, fov; not the size) to a preset that
 * frames the grid's objects and the snow on them. */
SNOW_API snow_status snow_render_view(const snow_grid *grid, snow_render_view_kind view,
                                      snow_render_def *def);

/* The sun of the scene's melt clock: the /melt/sun array (f64 [2]:
 * azimuth, elevation in degrees, written by the melt stage after every
 * step) if valid, else from the last "melt" history entry: keys sun_azimuth and sun_elevation (degrees) if present, else latitude,
 * day and start_hour with the melt seconds (/melt/clock[0], else the
 * entry's melt_time_s, else the grid clock), through the melt stage's
 * snow_sun_direction. Returns 1 and sets the two angles if the entry has
 * them, 0 (angles untouched) otherwise. */
SNOW_API int snow_render_sun_from_history(const snow_grid *grid, double *azimuth,
                                          double *elevation);

/* ---- One picture. `rgb` is caller-owned, width*height*3 bytes, sRGB. */
SNOW_API snow_status snow_render_image(const snow_grid *grid, const snow_render_def *def,
                                       uint8_t *rgb);

/* ---- Prepared state: density field, empty-space mip, sun and sky volumes.
 * The context copies what it needs; the grid may change or be freed after. */
typedef struct snow_render_ctx snow_render_ctx;

SNOW_API snow_status snow_render_prepare(const snow_grid *grid, const snow_render_def *def,
                                         snow_render_ctx **out);
SNOW_API void snow_render_free(snow_render_ctx *ctx); /* accepts NULL */

/* Tone-mapped 8-bit sRGB, width*height*3 bytes. */
SNOW_API snow_status snow_render_draw(snow_render_ctx *ctx, const snow_render_camera *camera,
                                      uint8_t *rgb);
/* Linear radiance before exposure and tone mapping, width*height*3 floats. */
SNOW_API snow_status snow_render_draw_radiance(snow_render_ctx *ctx,
                                               const snow_render_camera *camera, float *rgb);

/* Every parameter as "key=value" lines, for provenance (PNG text chunk):
 * the camera's rows as camera_NAME, then the render rows but threads (the
 * picture does not depend on it), then libsnow_version; values as
 * snow_param_format_value writes them. Returns the length it needed, like
 * snprintf. */
SNOW_API int snow_render_describe(const snow_render_def *def, char *buf, size_t size);

/* Writes an 8-bit RGB PNG (libpng) to a temporary file beside `path` and
 * renames it over `path`. `comment` (may be NULL) goes into a tEXt chunk. */
SNOW_API snow_status snow_png_save(const char *path, int width, int height,
                                   const uint8_t *rgb, const char *comment);

#ifdef __cplusplus
}
#endif

#endif
