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

typedef struct snow_render_camera {
    double position[3];   /* pinhole, m, scene frame; must not lie inside OBJECT or GROUND */
    double look_at[3];    /* point the camera looks at, m; must differ from position */
    double fov;           /* vertical field of view, degrees, 1..170 */
    int width;            /* image width, pixels, 1..SNOW_RENDER_SIZE_MAX */
    int height;           /* image height, pixels, 1..SNOW_RENDER_SIZE_MAX */
} snow_render_camera;

typedef struct snow_render_def {
    snow_render_camera camera; /* default: the iso view of a 128^3 lantern at 0.02 m, 640x480 */

    /* Light. */
    double sun_azimuth;      /* direction toward the sun, degrees clockwise from north, -360..360 */
    double sun_elevation;    /* degrees above the horizon, -90..90 (below 0: no direct sun) */
    double sun_color[3];     /* sun radiance scale per linear RGB channel, 0..100 */
    double sky_color[3];     /* uniform sky radiance per linear RGB channel, 0..100 */
    int sky_directions;      /* upper-hemisphere sweeps for sky visibility, 1..SNOW_RENDER_SKY_DIRECTIONS_MAX */

    /* Snow medium (SPEC section 7). */
    double optical_depth;    /* extinction of dense snow per voxel edge (sigma_t * d), 0.01..50 */
    double albedo;           /* single-scattering albedo, 0..1 */
    double g;                /* Henyey-Greenstein asymmetry of the first octave, -0.99..0.99 */
    int octaves;             /* multiple-scattering octaves (1 = plain single scattering),
                                1..SNOW_RENDER_OCTAVES_MAX */
    double octave_extinction;   /* factor a on the sun's optical depth per octave, 0..1 */
    double octave_contribution; /* factor b on the contribution per octave, 0..1 */
    double octave_g;            /* factor c on g per octave, 0..1 */
    double bulk_amplitude;   /* A_b of the bulk noise, 0..1 */
    double bulk_period;      /* period of the bulk noise, voxels, 0.25..64 */
    double grain_amplitude;  /* A_s of the surface grain, 0..4 */
    double grain_period;     /* period of the surface grain, voxels, 0.05..16 */
    double smoothing;        /* blur of the occupancy before the surface band, sigma in voxels, 0..3
                                (rounds one-voxel terraces; thinner layers lose density) */

    /* Opaque surfaces: Lambert with sun, sky and shadows. */
    double object_albedo[3]; /* OBJECT (stone) reflectance per linear RGB channel, 0..1 */
    double ground_albedo[3]; /* GROUND reflectance per linear RGB channel, 0..1 */

    /* Sampling and output. */
    double step;             /* ray-march step, voxels, 0.01..1 */
    int spp;                 /* samples per pixel (jittered pixel position and step), 1..SNOW_RENDER_SPP_MAX */
    double exposure;         /* stops above the automatic exposure (lit snow near white), -16..16 */
    int empty_space_skipping;/* 1: skip 8^3 blocks without snow (same picture, faster); 0: march everything */
    uint64_t seed;           /* key of the noise and of the jitter (Philox), any value */
    int threads;             /* OpenMP threads, 0 = OpenMP's default, 0..1024 */
    snow_progress progress;  /* called between bands of image rows, from the calling thread */
    uint32_t cookie;         /* set by snow_render_def_default; do not touch */
} snow_render_def;

/* Defaults: morning sun (azimuth 130, elevation 30), effective g = 0.25 with
 * one octave, optical depth 3 per voxel, albedo 0.97, draft quality. */
SNOW_API snow_render_def snow_render_def_default(void);

/* Sets step and spp for a quality preset. */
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

/* Every parameter as "key=value" lines, for provenance (PNG text chunk);
 * returns the length it needed, like snprintf. */
SNOW_API int snow_render_describe(const snow_render_def *def, char *buf, size_t size);

/* Writes an 8-bit RGB PNG (libpng) to a temporary file beside `path` and
 * renames it over `path`. `comment` (may be NULL) goes into a tEXt chunk. */
SNOW_API snow_status snow_png_save(const char *path, int width, int height,
                                   const uint8_t *rgb, const char *comment);

#ifdef __cplusplus
}
#endif

#endif
