/* Flake stage defs: defaults, validation, the Nakaya diagram, type names
 * and the parameter listing (SPEC section 6). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "flake_internal.h"
#include "param_internal.h"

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

#define SNOW_PARAM_STRUCT snow_flake_model_def
static const snow_param_info model_params[] = {SNOW_FLAKE_MODEL_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(flake_model, model_params)
#undef SNOW_PARAM_STRUCT

snow_flake_model_def snow_flake_model_def_default(void)
{
    snow_flake_model_def d;
    memset(&d, 0, sizeof d);
    snow_param_table_defaults(model_params, snow_flake_model_param_count(), &d);
    d.cookie = SNOW_COOKIE;
    return d;
}

snow_status snow_flake_model_def_validate(const snow_flake_model_def *def)
{
    SNOW_CHECK_DEF(def, "snow_flake_model_def");
    return snow_param_table_check(model_params, snow_flake_model_param_count(), def, "flake model");
}

#define check_range(name, v, lo, hi) snow_check_range("flake", name, v, lo, hi, "")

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

#define SNOW_PARAM_STRUCT snow_flake_texel_def
static const snow_param_info texel_params[] = {SNOW_FLAKE_TEXEL_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(flake_texel, texel_params)
#undef SNOW_PARAM_STRUCT

snow_flake_texel_def snow_flake_texel_def_default(void)
{
    snow_flake_texel_def d;
    memset(&d, 0, sizeof d);
    snow_param_table_defaults(texel_params, snow_flake_texel_param_count(), &d);
    d.cookie = SNOW_COOKIE;
    return d;
}

snow_status flake_check_resolution(int resolution, const char *who)
{
    /* The table bounds it; the voxel at the centre needs it odd. */
    SNOW_RETURN_IF(resolution % 2 == 0, SNOW_ERR_ARGUMENT, "%s resolution = %d must be odd (allowed %d..%d)", who,
                   resolution, SNOW_FLAKE_RESOLUTION_MIN, SNOW_FLAKE_RESOLUTION_MAX);
    return SNOW_OK;
}

snow_status snow_flake_texel_def_validate(const snow_flake_texel_def *def)
{
    SNOW_CHECK_DEF(def, "snow_flake_texel_def");
    SNOW_FORWARD(snow_param_table_check(texel_params, snow_flake_texel_param_count(), def, "flake texel"));
    return flake_check_resolution(def->resolution, "flake texel");
}

#define SNOW_PARAM_STRUCT snow_flake_render_def
static const snow_param_info render_params[] = {SNOW_FLAKE_RENDER_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(flake_render, render_params)
#undef SNOW_PARAM_STRUCT

snow_flake_render_def snow_flake_render_def_default(void)
{
    snow_flake_render_def d;
    memset(&d, 0, sizeof d);
    snow_param_table_defaults(render_params, snow_flake_render_param_count(), &d);
    d.cookie = SNOW_COOKIE;
    return d;
}

snow_status snow_flake_render_def_validate(const snow_flake_render_def *def)
{
    SNOW_CHECK_DEF(def, "snow_flake_render_def");
    return snow_param_table_check(render_params, snow_flake_render_param_count(), def, "flake render");
}

int snow_flake_describe(const snow_flake_render_def *def, char *buf, size_t size)
{
    if (def == NULL) return snprintf(buf, size, "%s", "");
    int n = snprintf(buf, size, "stage=flake\n");
    size_t at = (size_t)n < size ? (size_t)n : size;
    /* threads does not change the picture. */
    n += snow_param_table_describe(render_params, snow_flake_render_param_count(), def, "", " threads ", buf + at,
                                   size - at);
    at = (size_t)n < size ? (size_t)n : size;
    return n + snprintf(buf + at, size - at, "libsnow_version=%s\n", snow_version());
}
