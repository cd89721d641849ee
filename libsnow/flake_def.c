/* Flake stage defs: defaults, validation, the Nakaya diagram, type names
 * and the parameter listing (SPEC section 6). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "flake_internal.h"

static const char *const TYPE_NAMES[SNOW_FLAKE_TYPE_COUNT] = {"plate", "sector", "dendrite", "column",
                                                              "aggregate"};

const char *snow_flake_type_name(int type)
{
    return type >= 0 && type < SNOW_FLAKE_TYPE_COUNT ? TYPE_NAMES[type] : NULL;
}

int snow_flake_type_parse(const char *name)
{
    if (name == NULL) return -1;
    for (int i = 0; i < SNOW_FLAKE_TYPE_COUNT; ++i)
        if (strcmp(name, TYPE_NAMES[i]) == 0) return i;
    return -1;
}

snow_flake_model_def snow_flake_model_def_default(void)
{
    snow_flake_model_def d;
    memset(&d, 0, sizeof d);
    d.type = SNOW_FLAKE_TYPE_DENDRITE;
    d.thickness = 0.04;
    d.column_radius = 0.3;
    d.branch = 0.7;
    d.arm_width = 0.04;
    d.crystals = 5;
    d.seed = 1;
    d.cookie = SNOW_COOKIE;
    return d;
}

#define check_range(name, v, lo, hi) snow_check_range("flake", name, v, lo, hi, "")

snow_status flake_check_model(const snow_flake_model_def *def)
{
    SNOW_CHECK_DEF(def, "snow_flake_model_def");
    SNOW_RETURN_IF(def->type < 0 || def->type >= SNOW_FLAKE_TYPE_COUNT, SNOW_ERR_ARGUMENT,
                   "flake: model type = %d is outside the allowed range 0..%d", def->type,
                   SNOW_FLAKE_TYPE_COUNT - 1);
    SNOW_FORWARD(check_range("model thickness", def->thickness, 0.005, 0.5));
    SNOW_FORWARD(check_range("model column_radius", def->column_radius, 0.02, 1.0));
    SNOW_FORWARD(check_range("model branch", def->branch, 0.0, 1.0));
    SNOW_FORWARD(check_range("model arm_width", def->arm_width, 0.01, 0.2));
    SNOW_RETURN_IF(def->crystals < 2 || def->crystals > SNOW_FLAKE_CRYSTALS_MAX, SNOW_ERR_ARGUMENT,
                   "flake: model crystals = %d is outside the allowed range 2..%d", def->crystals,
                   SNOW_FLAKE_CRYSTALS_MAX);
    return SNOW_OK;
}

/* Habit along the water-saturation line of the Nakaya diagram (Nakaya 1954;
 * Magono & Lee 1966; Libbrecht 2005, Rep. Prog. Phys. 68, 855, Fig. 2):
 *   0 .. -4 C   thin plates
 *  -4 .. -6 C   needles
 *  -6 .. -10 C  columns (hollow columns, sheaths)
 * -10 .. -12 C  sector plates
 * -12 .. -16 C  dendrites (the fern-like stellar crystals)
 * -16 .. -22 C  sector plates, then plates
 * below -22 C   columns and plates mixed: columns here.
 * Above 0 C in the cloud no crystal grows: plates (the warmest habit) are
 * returned. Wet snow near the ground (tg > 0) sticks into large aggregates
 * ("botan-yuki"; Magono 1953: large aggregates form only near 0 C). */
snow_status snow_flake_model_for_temperature(double tc, double tg, snow_flake_model_def *def)
{
    SNOW_CHECK_DEF(def, "snow_flake_model_def");
    SNOW_FORWARD(check_range("tc (degrees C)", tc, -100.0, 100.0));
    SNOW_FORWARD(check_range("tg (degrees C)", tg, -100.0, 100.0));
    def->thickness = 0.04;
    def->column_radius = 0.3;
    if (tg > 0.0) {
        def->type = SNOW_FLAKE_TYPE_AGGREGATE;
    } else if (tc > -4.0) {
        def->type = SNOW_FLAKE_TYPE_PLATE;
        def->thickness = 0.03;
    } else if (tc > -6.0) {
        def->type = SNOW_FLAKE_TYPE_COLUMN;
        def->column_radius = 0.08;   /* needle */
    } else if (tc > -10.0) {
        def->type = SNOW_FLAKE_TYPE_COLUMN;
    } else if (tc > -12.0) {
        def->type = SNOW_FLAKE_TYPE_SECTOR;
    } else if (tc > -16.0) {
        def->type = SNOW_FLAKE_TYPE_DENDRITE;
    } else if (tc > -19.0) {
        def->type = SNOW_FLAKE_TYPE_SECTOR;
    } else if (tc > -22.0) {
        def->type = SNOW_FLAKE_TYPE_PLATE;
        def->thickness = 0.06;
    } else {
        def->type = SNOW_FLAKE_TYPE_COLUMN;
        def->column_radius = 0.4;
    }
    return SNOW_OK;
}

snow_flake_texel_def snow_flake_texel_def_default(void)
{
    snow_flake_texel_def d;
    memset(&d, 0, sizeof d);
    d.resolution = 31;
    d.bundle = 8;
    d.reflectance = 0.8;
    d.transmittance = 0.45;
    d.impostor_rays = 16;
    d.cookie = SNOW_COOKIE;
    return d;
}

snow_status flake_check_texel_def(const snow_flake_texel_def *def)
{
    SNOW_CHECK_DEF(def, "snow_flake_texel_def");
    SNOW_RETURN_IF(def->resolution < SNOW_FLAKE_RESOLUTION_MIN || def->resolution > SNOW_FLAKE_RESOLUTION_MAX ||
                       def->resolution % 2 == 0,
                   SNOW_ERR_ARGUMENT, "flake: texel resolution = %d must be odd and within %d..%d",
                   def->resolution, SNOW_FLAKE_RESOLUTION_MIN, SNOW_FLAKE_RESOLUTION_MAX);
    SNOW_RETURN_IF(def->bundle < 2 || def->bundle > SNOW_FLAKE_BUNDLE_MAX, SNOW_ERR_ARGUMENT,
                   "flake: texel bundle = %d is outside the allowed range 2..%d", def->bundle,
                   SNOW_FLAKE_BUNDLE_MAX);
    SNOW_FORWARD(check_range("texel reflectance", def->reflectance, 0.0, 1.0));
    SNOW_FORWARD(check_range("texel transmittance", def->transmittance, 0.0, 1.0));
    SNOW_RETURN_IF(def->impostor_rays < 2 || def->impostor_rays > 128, SNOW_ERR_ARGUMENT,
                   "flake: texel impostor_rays = %d is outside the allowed range 2..128", def->impostor_rays);
    SNOW_RETURN_IF(def->threads < 0 || def->threads > 1024, SNOW_ERR_ARGUMENT,
                   "flake: texel threads = %d is outside the allowed range 0..1024", def->threads);
    return SNOW_OK;
}

snow_flake_render_def snow_flake_render_def_default(void)
{
    snow_flake_render_def d;
    memset(&d, 0, sizeof d);
    d.type = SNOW_FLAKE_TYPE_DENDRITE;
    d.radius = 0.003;
    d.radius_spread = 0.3;
    d.tilt_max = 35.0;
    d.sun_azimuth = 130.0;
    d.sun_elevation = 30.0;
    d.sun_color[0] = 1.0, d.sun_color[1] = 0.97, d.sun_color[2] = 0.92;
    d.sky_color[0] = 0.55, d.sky_color[1] = 0.62, d.sky_color[2] = 0.75;
    d.exposure = 1.0;
    d.step = 0.5;
    d.impostor_pixels = 2.0;
    d.shutter = 0.0;
    d.spp = 1;
    d.seed = 1;
    d.cookie = SNOW_COOKIE;
    return d;
}

snow_status flake_check_render_def(const snow_flake_render_def *def)
{
    SNOW_CHECK_DEF(def, "snow_flake_render_def");
    SNOW_RETURN_IF(def->type < 0 || def->type >= SNOW_FLAKE_TYPE_COUNT, SNOW_ERR_ARGUMENT,
                   "flake: render type = %d is outside the allowed range 0..%d", def->type,
                   SNOW_FLAKE_TYPE_COUNT - 1);
    SNOW_RETURN_IF(!snow_is_finite(def->radius) || !(def->radius > 0.0) || def->radius > 1.0, SNOW_ERR_ARGUMENT,
                   "flake: render radius = %g m is outside the allowed range (0, 1]", def->radius);
    SNOW_FORWARD(check_range("render radius_spread", def->radius_spread, 0.0, 0.9));
    SNOW_FORWARD(check_range("render tilt_max (degrees)", def->tilt_max, 0.0, 90.0));
    SNOW_FORWARD(check_range("render sun_azimuth (degrees)", def->sun_azimuth, -360.0, 360.0));
    SNOW_FORWARD(check_range("render sun_elevation (degrees)", def->sun_elevation, -90.0, 90.0));
    for (int k = 0; k < 3; ++k) {
        SNOW_FORWARD(check_range("render sun_color", def->sun_color[k], 0.0, 100.0));
        SNOW_FORWARD(check_range("render sky_color", def->sky_color[k], 0.0, 100.0));
    }
    SNOW_FORWARD(check_range("render exposure", def->exposure, 0.0, 1000.0));
    SNOW_FORWARD(check_range("render step (voxels)", def->step, 0.1, 1.0));
    SNOW_FORWARD(check_range("render impostor_pixels", def->impostor_pixels, 0.0, 64.0));
    SNOW_FORWARD(check_range("render shutter (s)", def->shutter, 0.0, 10.0));
    SNOW_RETURN_IF(def->spp < 1 || def->spp > SNOW_FLAKE_SPP_MAX, SNOW_ERR_ARGUMENT,
                   "flake: render spp = %d is outside the allowed range 1..%d", def->spp, SNOW_FLAKE_SPP_MAX);
    SNOW_RETURN_IF(def->threads < 0 || def->threads > 1024, SNOW_ERR_ARGUMENT,
                   "flake: render threads = %d is outside the allowed range 0..1024", def->threads);
    return SNOW_OK;
}

int snow_flake_describe(const snow_flake_render_def *def, char *buf, size_t size)
{
    if (def == NULL) return snprintf(buf, size, "%s", "");
    return snprintf(buf, size,
                    "stage=flake\ntype=%d\nradius=%.17g\nradius_spread=%.17g\ntilt_max=%.17g\n"
                    "sun_azimuth=%.17g\nsun_elevation=%.17g\nsun_color=%.17g,%.17g,%.17g\n"
                    "sky_color=%.17g,%.17g,%.17g\nexposure=%.17g\nstep=%.17g\nimpostor_pixels=%.17g\n"
                    "shutter=%.17g\nspp=%d\nseed=%llu\nlibsnow_version=%s\n",
                    def->type, def->radius, def->radius_spread, def->tilt_max, def->sun_azimuth,
                    def->sun_elevation, def->sun_color[0], def->sun_color[1], def->sun_color[2],
                    def->sky_color[0], def->sky_color[1], def->sky_color[2], def->exposure, def->step,
                    def->impostor_pixels, def->shutter, def->spp, (unsigned long long)def->seed,
                    snow_version());
}
