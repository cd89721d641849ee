/* Falling-flake renderer (SPEC section 6, thesis ch. 5): flakes drawn from
 * anisotropic 3D textures ("texels") whose voxels store a density sphere
 * D_v(w) and a two-sided shade sphere H_v(l) over a fixed direction set.
 *
 *   snow_flake_model_def model = snow_flake_model_def_default();
 *   snow_flake_model_for_temperature(-14.0, -5.0, &model);   // Nakaya: dendrite
 *   snow_flake_texel_def tdef = snow_flake_texel_def_default();
 *   snow_flake_texel *full, *small;
 *   snow_flake_texel_create(&model, &tdef, &full);     // registration
 *   snow_flake_texel_compress(full, &small);           // the improved type
 *   snow_flake_texel_free(full);
 *   snow_flake_render_def rdef = snow_flake_render_def_default();
 *   rdef.texels[model.type] = small;
 *   snow_flake_render_srgb(&rdef, &flakes, &camera, rgb, depth, NULL);
 *
 * Flake frame: the texel box is [-1, 1]^3 in units of the flake radius; a
 * plate lies in the xy plane with a corner of its hexagon on +x, a column's
 * axis is z. Directions are unit vectors; direction nodes 0..63 are the
 * upper hemisphere (z >= 0) of an 8x8 octahedral map, 64..127 their mirror
 * images below (node 64 + k is node k with z negated). docs/flake.md. */
#ifndef SNOW_FLAKE_H
#define SNOW_FLAKE_H

#include <stddef.h>
#include <stdint.h>
#include "snow/export.h"
#include "snow/fall.h"
#include "snow/grid.h"
#include "snow/param.h"
#include "snow/progress.h"
#include "snow/render.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Crystal habits of the Nakaya diagram (snow_flake_model_for_temperature). */
typedef enum snow_flake_type {
    SNOW_FLAKE_TYPE_PLATE = 0,      /* thin hexagonal plate */
    SNOW_FLAKE_TYPE_SECTOR = 1,     /* sector plate: six broad paddles on a small core */
    SNOW_FLAKE_TYPE_DENDRITE = 2,   /* stellar dendrite: six arms with fern-like side branches */
    SNOW_FLAKE_TYPE_COLUMN = 3,     /* hexagonal column; a thin one is a needle */
    SNOW_FLAKE_TYPE_AGGREGATE = 4,  /* several crystals stuck together ("botan-yuki") */
    SNOW_FLAKE_TYPE_COUNT = 5
} snow_flake_type;

enum snow_flake_limits {
    SNOW_FLAKE_DIR_SIDE = 8,          /* octahedral nodes per side of a hemisphere map */
    SNOW_FLAKE_HEMI_DIRECTIONS = 64,  /* nodes per hemisphere */
    SNOW_FLAKE_DIRECTIONS = 128,      /* nodes over the sphere */
    SNOW_FLAKE_RESOLUTION_MIN = 5,    /* texel voxels per axis (odd) */
    SNOW_FLAKE_RESOLUTION_MAX = 129,
    SNOW_FLAKE_BUNDLE_MAX = 64,       /* rays per bundle side */
    SNOW_FLAKE_CRYSTALS_MAX = 16,     /* crystals in an aggregate */
    SNOW_FLAKE_SPP_MAX = 256,         /* samples per pixel */
    SNOW_FLAKE_BRICK = 4              /* edge of a sparse brick of the improved texel, voxels */
};

/* The names of snow_flake_type, in its order (CHOICE rows below). */
#define SNOW_FLAKE_TYPE_CHOICES "plate|sector|dendrite|column|aggregate"

/* ---- Flake models (geometry in the flake frame). Rows: X(TYPE, name,
 * default, BOUNDS, lower, upper, unit, help), see snow/param.h. */
#define SNOW_FLAKE_MODEL_PARAMS(X) \
    X(CHOICE, type, SNOW_FLAKE_TYPE_DENDRITE, CC, 0, SNOW_FLAKE_TYPE_COUNT - 1, SNOW_FLAKE_TYPE_CHOICES, "crystal habit (snow_flake_type)") \
    X(DOUBLE, thickness, 0.04, CC, 0.005, 0.5, "", "plate-like crystals: thickness / radius") \
    X(DOUBLE, column_radius, 0.3, CC, 0.02, 1, "", "column: prism radius / half-length (< 0.15 reads as a needle)") \
    X(DOUBLE, branch, 0.7, CC, 0, 1, "", "dendrite: side-branch length relative to the free arm") \
    X(DOUBLE, arm_width, 0.04, CC, 0.01, 0.2, "", "dendrite and sector: arm half-width / radius") \
    X(INT, crystals, 5, CC, 2, SNOW_FLAKE_CRYSTALS_MAX, "", "aggregate: crystals stuck together") \
    X(SEED, seed, 1, CC, 0, 0, "", "aggregate: keys the crystals' places and orientations")

typedef struct snow_flake_model_def {
    SNOW_FLAKE_MODEL_PARAMS(SNOW_PARAM_FIELD)
    uint32_t cookie;        /* set by snow_flake_model_def_default; do not touch */
} snow_flake_model_def;

SNOW_API snow_flake_model_def snow_flake_model_def_default(void);
/* Every field within its table's bounds. */
SNOW_API snow_status snow_flake_model_def_validate(const snow_flake_model_def *def);
/* Row `index` (0..snow_flake_model_param_count() - 1) of the table above. */
SNOW_API int snow_flake_model_param_count(void);
SNOW_API snow_status snow_flake_model_param(int index, snow_param_info *info);

/* The Nakaya diagram along water saturation (docs/flake.md gives the
 * sources): sets def->type and the shape fields for a cloud temperature tc
 * and a ground air temperature tg (degrees C, each -100..100). tg > 0 gives
 * wet aggregates ("botan-yuki") whatever tc is. */
SNOW_API snow_status snow_flake_model_for_temperature(double tc, double tg, snow_flake_model_def *def);

SNOW_API const char *snow_flake_type_name(int type);   /* "plate", ...; NULL if unknown */
SNOW_API int snow_flake_type_parse(const char *name);  /* -1 if unknown */

/* Defaults shared by several flake tables. */
#define SNOW_FLAKE_DEFAULT_RESOLUTION 31
#define SNOW_FLAKE_DEFAULT_RADIUS 0.003
#define SNOW_FLAKE_DEFAULT_RADIUS_SPREAD 0.3
#define SNOW_FLAKE_DEFAULT_IMPOSTOR_PIXELS 2.0

/* ---- Texels: registration (full) and the improved (compressed) type.
 * Rows as above; the resolution is further odd. */
#define SNOW_FLAKE_TEXEL_PARAMS(X) \
    X(INT, resolution, SNOW_FLAKE_DEFAULT_RESOLUTION, CC, SNOW_FLAKE_RESOLUTION_MIN, SNOW_FLAKE_RESOLUTION_MAX, "voxels", "voxels per texel axis, odd") \
    X(INT, bundle, 8, CC, 2, SNOW_FLAKE_BUNDLE_MAX, "", "parallel rays per bundle side (bundle^2 per voxel and direction)") \
    X(DOUBLE, reflectance, 0.8, CC, 0, 1, "", "two-sided Lambert reflectance of the ice surface") \
    X(DOUBLE, transmittance, 0.45, CC, 0, 1, "", "two-sided Lambert transmittance of the ice surface") \
    X(INT, impostor_rays, 16, CC, 2, 128, "", "orthographic rays per side for the whole-flake impostor") \
    X(INT, threads, 0, CC, 0, 1024, "", "OpenMP threads, 0: OpenMP's default")

typedef struct snow_flake_texel_def {
    SNOW_FLAKE_TEXEL_PARAMS(SNOW_PARAM_FIELD)
    snow_progress progress; /* called between stages of the registration, from the calling thread */
    uint32_t cookie;        /* set by snow_flake_texel_def_default; do not touch */
} snow_flake_texel_def;

SNOW_API snow_flake_texel_def snow_flake_texel_def_default(void);
/* Every field within its table's bounds, the resolution odd. */
SNOW_API snow_status snow_flake_texel_def_validate(const snow_flake_texel_def *def);
SNOW_API int snow_flake_texel_param_count(void);
SNOW_API snow_status snow_flake_texel_param(int index, snow_param_info *info);

typedef struct snow_flake_texel snow_flake_texel;

/* Registers the model into a full texel: resolution^3 voxels, each with D
 * over all 128 nodes and H over 128 light nodes for both sides, in floats,
 * plus the whole-flake impostor. */
SNOW_API snow_status snow_flake_texel_create(const snow_flake_model_def *model,
                                             const snow_flake_texel_def *def,
                                             snow_flake_texel **out);
/* The improved type made from a full texel: the upper hemisphere of D only,
 * one wedge of the hexagonal symmetry (types other than aggregates), only
 * 4^3 bricks that hold material, 8-bit values; its own impostor. */
SNOW_API snow_status snow_flake_texel_compress(const snow_flake_texel *full, snow_flake_texel **out);
SNOW_API void snow_flake_texel_free(snow_flake_texel *texel); /* accepts NULL */

typedef struct snow_flake_texel_info {
    int type;               /* snow_flake_type of the model */
    int resolution;         /* voxels per axis */
    int compressed;         /* 1: the improved type */
    int symmetric;          /* 1: stores one wedge of the hexagonal symmetry */
    int64_t voxels_stored;  /* voxels whose values are kept */
    int64_t bricks_stored;  /* compressed: bricks kept */
    int64_t bytes;          /* bytes of every table of the texel (impostor included) */
    double bound;           /* radius of the sphere around all material, flake radii */
} snow_flake_texel_info;

SNOW_API snow_status snow_flake_texel_get_info(const snow_flake_texel *texel, snow_flake_texel_info *info);

/* Direction of node 0..SNOW_FLAKE_DIRECTIONS-1 (unit vector). */
SNOW_API snow_status snow_flake_direction(int node, double out[3]);

/* Interpolated density sphere D (per flake radius) of the voxel holding
 * flake-frame point p, along unit direction w. */
SNOW_API snow_status snow_flake_texel_density(const snow_flake_texel *texel, const double p[3],
                                              const double w[3], double *out);
/* Interpolated shade H (0..1) of the voxel holding p, seen from the viewer
 * direction `view` (toward the viewer) and lit from `light` (toward the light). */
SNOW_API snow_status snow_flake_texel_shade(const snow_flake_texel *texel, const double p[3],
                                            const double view[3], const double light[3], double *out);
/* Whole-flake impostor along ray direction w lit from `light`: opacity area
 * (flake radii squared) and mean shade (0..1). */
SNOW_API snow_status snow_flake_texel_impostor(const snow_flake_texel *texel, const double w[3],
                                               const double light[3], double *area, double *shade);

/* ---- Many flakes. Arrays are caller-owned and borrowed for the call. */
typedef struct snow_flake_scene {
    int64_t count;          /* flakes, 0..2^40 */
    const float *position;  /* [count][3] m, scene frame, at the middle of the shutter */
    const float *velocity;  /* [count][3] m/s for motion blur, or NULL */
    const float *rotation;  /* [count][4] unit quaternions (w, x, y, z) flake frame -> scene, or NULL: from the seed */
    const float *radius;    /* [count] m, > 0, or NULL: from the def */
    const uint8_t *type;    /* [count] snow_flake_type, or NULL: the def's type */
    const int64_t *id;      /* [count] ids >= 0 keying seeded rotations and radii, or NULL: the index
                               (lets a subset of flakes keep each flake's look from frame to frame) */
    const float *sun_light; /* [count] 0..1, the part of the direct sun that reaches each flake (1: in
                               the open, 0: in a shadow), or NULL: all of it everywhere */
} snow_flake_scene;

/* The flake renderer's parameters; rows as above. */
#define SNOW_FLAKE_RENDER_PARAMS(X) \
    X(CHOICE, type, SNOW_FLAKE_TYPE_DENDRITE, CC, 0, SNOW_FLAKE_TYPE_COUNT - 1, SNOW_FLAKE_TYPE_CHOICES, "type of every flake when scene->type is NULL") \
    X(DOUBLE, radius, SNOW_FLAKE_DEFAULT_RADIUS, OC, 0, 1, "m", "flake radius when scene->radius is NULL") \
    X(DOUBLE, radius_spread, SNOW_FLAKE_DEFAULT_RADIUS_SPREAD, CC, 0, 0.9, "", "such radii vary by +- this fraction (Philox per flake)") \
    X(DOUBLE, tilt_max, 35.0, CC, 0, 90, "deg", "rotation from the seed: the crystal's plane tilts up to this from horizontal") \
    X(DOUBLE, sun_azimuth, 130.0, CC, -360, 360, "deg", "toward the sun, clockwise from north") \
    X(DOUBLE, sun_elevation, 30.0, CC, -90, 90, "deg", "above the horizon (below 0: no sun)") \
    X(VEC3, sun_color, (1.0, 0.97, 0.92), CC, 0, 100, "", "sun radiance per linear RGB channel") \
    X(VEC3, sky_color, (0.55, 0.62, 0.75), CC, 0, 100, "", "sky radiance per linear RGB channel") \
    X(DOUBLE, exposure, 1.0, CC, 0, 1000, "", "linear factor on the flakes' radiance") \
    X(DOUBLE, step, 0.5, CC, 0.1, 1, "texel voxels", "march step") \
    X(DOUBLE, impostor_pixels, SNOW_FLAKE_DEFAULT_IMPOSTOR_PIXELS, CC, 0, 64, "pixels", "flakes with a projected radius below this use the impostor (0: never)") \
    X(DOUBLE, shutter, 0.0, CC, 0, 10, "s", "motion blur: shutter time (0: none; needs scene->velocity)") \
    X(INT, spp, 1, CC, 1, SNOW_FLAKE_SPP_MAX, "", "samples per pixel (jittered position and time)") \
    X(SEED, seed, 1, CC, 0, 0, "", "keys the per-flake rotations and radii and the pixel jitter (Philox)") \
    X(INT, threads, 0, CC, 0, 1024, "", "OpenMP threads, 0: OpenMP's default")

typedef struct snow_flake_render_def {
    const snow_flake_texel *texels[5]; /* one per snow_flake_type (borrowed); a flake whose type has none is an error */
    SNOW_FLAKE_RENDER_PARAMS(SNOW_PARAM_FIELD)
    snow_progress progress; /* called between bands of tiles, from the calling thread */
    uint32_t cookie;        /* set by snow_flake_render_def_default; do not touch */
} snow_flake_render_def;

SNOW_API snow_flake_render_def snow_flake_render_def_default(void);
/* Every field within its table's bounds (the texels are checked when drawing). */
SNOW_API snow_status snow_flake_render_def_validate(const snow_flake_render_def *def);
SNOW_API int snow_flake_render_param_count(void);
SNOW_API snow_status snow_flake_render_param(int index, snow_param_info *info);

/* What a frame did (counts of flake instances). */
typedef struct snow_flake_stats {
    int64_t visible;        /* in front of the camera and inside the picture */
    int64_t marched;        /* drawn by marching the texel */
    int64_t impostors;      /* drawn as whole-flake impostors */
    int64_t tile_entries;   /* (flake, 16x16 tile) pairs binned */
} snow_flake_stats;

/* Composites the flakes over `rgb`, linear radiance [height][width][3]
 * floats, in place. `depth` ([height][width] distance from the camera
 * along the pixel's ray, m; INFINITY = nothing) hides flakes behind the
 * background; NULL means nothing. `stats` may be NULL. */
SNOW_API snow_status snow_flake_render(const snow_flake_render_def *def, const snow_flake_scene *scene,
                                       const snow_render_camera *camera, float *rgb,
                                       const float *depth, snow_flake_stats *stats);
/* The same over an 8-bit sRGB image (e.g. snow_render_image's), in place. */
SNOW_API snow_status snow_flake_render_srgb(const snow_flake_render_def *def, const snow_flake_scene *scene,
                                            const snow_render_camera *camera, uint8_t *rgb,
                                            const float *depth, snow_flake_stats *stats);

/* Depth buffer of a scene for snow_flake_render: distance (m) from the
 * camera along each pixel-centre ray to the first voxel that is not AIR,
 * INFINITY where the ray leaves the grid; depth is [height][width]. */
SNOW_API snow_status snow_flake_depth(const snow_grid *grid, const snow_render_camera *camera, float *depth);

/* ---- The falling flakes of a scene file over its snow-cover picture: the
 * one function snowtool render, snowtool fall --frames and Python's
 * libsnow.render(..., flakes=True) all call (docs/flake.md). */
/* Rows as above; the resolution is further odd. snowtool's flags are
 * --flake-NAME (render, fall --frames). */
#define SNOW_FLAKE_GRID_PARAMS(X) \
    X(DOUBLE, tc, -14.0, CC, -100, 100, "C", "cloud temperature: the habit by the Nakaya diagram (-14: dendrites)") \
    X(DOUBLE, tg, -5.0, CC, -100, 100, "C", "ground air temperature (> 0: wet aggregates)") \
    X(DOUBLE, radius, SNOW_FLAKE_DEFAULT_RADIUS, OC, 0, 1, "m", "flake radius") \
    X(DOUBLE, radius_spread, SNOW_FLAKE_DEFAULT_RADIUS_SPREAD, CC, 0, 0.9, "", "radii vary by +- this fraction (Philox per flake)") \
    X(DOUBLE, shutter, 0.0, CC, 0, 10, "s", "motion blur: shutter time (0: none)") \
    X(INT, spp, 1, CC, 1, SNOW_FLAKE_SPP_MAX, "", "samples per pixel") \
    X(BOOL, impostor, true, CC, 0, 1, "", "flakes under impostor_pixels use the whole-flake impostor; else every flake is marched") \
    X(DOUBLE, impostor_pixels, SNOW_FLAKE_DEFAULT_IMPOSTOR_PIXELS, CC, 0, 64, "pixels", "projected radius below which the impostor is used") \
    X(INT, resolution, SNOW_FLAKE_DEFAULT_RESOLUTION, CC, SNOW_FLAKE_RESOLUTION_MIN, SNOW_FLAKE_RESOLUTION_MAX, "voxels", "texel voxels per axis when the texel is built here, odd") \
    X(SEED, seed, 1, CC, 0, 0, "", "keys the per-flake rotations and radii and the pixel jitter (Philox)") \
    X(INT, threads, 0, CC, 0, 1024, "", "OpenMP threads, 0: OpenMP's default")

typedef struct snow_flake_grid_def {
    SNOW_FLAKE_GRID_PARAMS(SNOW_PARAM_FIELD)
    const snow_flake_texel *texel; /* borrowed texel to draw every flake with, or NULL (default): built from tc, tg and freed */
    const float *depth;     /* borrowed [height][width] snow_flake_depth of the grid for the camera, or NULL (default): computed here */
    snow_progress progress; /* called between bands of tiles, from the calling thread */
    uint32_t cookie;        /* set by snow_flake_grid_def_default; do not touch */
} snow_flake_grid_def;

SNOW_API snow_flake_grid_def snow_flake_grid_def_default(void);
/* Every field within its table's bounds, the resolution odd. */
SNOW_API snow_status snow_flake_grid_def_validate(const snow_flake_grid_def *def);
SNOW_API int snow_flake_grid_param_count(void);
SNOW_API snow_status snow_flake_grid_param(int index, snow_param_info *info);

/* The compressed texel of the Nakaya habit of (def->tc, def->tg) at
 * def->resolution; free it with snow_flake_texel_free. */
SNOW_API snow_status snow_flake_grid_texel(const snow_flake_grid_def *def, snow_flake_texel **out);

/* The snow_flake_render_def snow_flake_render_grid draws with: the sun
 * direction of `rdef`, the flake fields of `fdef`, the habit's type; its
 * texels are left NULL. For snow_flake_describe. */
SNOW_API snow_status snow_flake_grid_render_def(const snow_render_def *rdef, const snow_flake_grid_def *fdef,
                                                snow_flake_render_def *out);

/* Composites the falling flakes of `grid` (/flakes/position f32 [n,3],
 * /flakes/velocity f32 [n,3], /flakes/landed u8 [n]; landed flakes are
 * skipped) over `rgb`, the 8-bit sRGB picture [height][width][3] of the same
 * grid through rdef->camera (e.g. snow_render_image's), in place and
 * depth-correct. No /flakes/position: SNOW_ERR_STATE; a wrong dtype or
 * shape: SNOW_ERR_FORMAT. `stats` may be NULL. */
SNOW_API snow_status snow_flake_render_grid(const snow_grid *grid, const snow_render_def *rdef,
                                            const snow_flake_grid_def *fdef, uint8_t *rgb,
                                            snow_flake_stats *stats);

/* Writes the snowfall's current flakes into `grid` as /flakes/position,
 * /flakes/velocity (f32 [n,3]) and /flakes/landed (u8 [n], 1 for every
 * flake that is not falling, lost ones included) for
 * snow_flake_render_grid: the animation frames of snowtool fall --frames
 * and Python's render_fall_frames. Unlike snow_fall_store it writes no
 * history, landings or clock. */
SNOW_API snow_status snow_flake_grid_set_fall(snow_grid *grid, const snow_fall *sim);

/* Every parameter as "key=value" lines, for provenance (PNG text chunk);
 * returns the length it needed, like snprintf. */
SNOW_API int snow_flake_describe(const snow_flake_render_def *def, char *buf, size_t size);

#ifdef __cplusplus
}
#endif

#endif
