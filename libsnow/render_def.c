/* The renderer's parameters: its tables (include/snow/render.h), defaults,
 * validation, quality presets and provenance text. */
#include <stdio.h>
#include <string.h>

#include "param_internal.h"
#include "render_internal.h"

#define SNOW_PARAM_STRUCT snow_render_def
static const snow_param_info render_params[] = {SNOW_RENDER_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(render, render_params)
#undef SNOW_PARAM_STRUCT

#define SNOW_PARAM_STRUCT snow_render_camera
static const snow_param_info render_camera_params[] = {SNOW_RENDER_CAMERA_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(render_camera, render_camera_params)
#undef SNOW_PARAM_STRUCT

/* In snow_render_quality's order. */
static const char *const render_presets[] = {"draft", "final"};
SNOW_PRESET_ACCESSORS(render, render_presets)

snow_render_camera snow_render_camera_def_default(void)
{
    snow_render_camera c;
    memset(&c, 0, sizeof c);
    snow_param_table_defaults(render_camera_params, snow_render_camera_param_count(), &c);
    return c;
}

snow_render_def snow_render_def_default(void)
{
    snow_render_def d;
    memset(&d, 0, sizeof d);
    /* The iso view of the default scene (a 128^3 lantern of 0.02 m voxels);
     * snow_render_view frames any other grid. */
    d.camera = snow_render_camera_def_default();
    snow_param_table_defaults(render_params, snow_render_param_count(), &d);
    d.cookie = SNOW_COOKIE;
    return d;
}

snow_status snow_render_camera_def_validate(const snow_render_camera *camera)
{
    SNOW_RETURN_IF(camera == NULL, SNOW_ERR_ARGUMENT, "render camera is NULL");
    /* look_at against position needs the grid's voxel size, and the
     * position against its materials: render_view_setup. */
    return snow_param_table_check(render_camera_params, snow_render_camera_param_count(), camera, "render camera");
}

snow_status snow_render_def_validate(const snow_render_def *def)
{
    SNOW_CHECK_DEF(def, "snow_render_def");
    return snow_param_table_check(render_params, snow_render_param_count(), def, "render");
}

snow_status snow_render_preset(snow_render_def *def, const char *name)
{
    char names[64];
    snow_preset_list(render_presets, snow_render_preset_count(), names, sizeof names);
    SNOW_CHECK_DEF(def, "snow_render_def");
    SNOW_RETURN_IF(name == NULL, SNOW_ERR_ARGUMENT, "render preset name is NULL (allowed: %s)", names);
    if (strcmp(name, "draft") == 0) {
        def->step = 0.5;
        def->spp = 1;
    } else if (strcmp(name, "final") == 0) {
        def->step = 0.25;
        def->spp = 8;
    } else {
        return snow_fail(SNOW_ERR_ARGUMENT, "unknown render preset '%s' (allowed: %s)", name, names);
    }
    return SNOW_OK;
}

snow_status snow_render_set_quality(snow_render_def *def, snow_render_quality quality)
{
    SNOW_CHECK_DEF(def, "snow_render_def");
    const char *name = snow_render_preset_name((int)quality);
    SNOW_RETURN_IF(name == NULL, SNOW_ERR_ARGUMENT, "render: quality %d is not draft (0) or final (1)", (int)quality);
    return snow_render_preset(def, name);
}

int snow_render_describe(const snow_render_def *d, char *buf, size_t size)
{
    int n = snow_param_table_describe(render_camera_params, snow_render_camera_param_count(), &d->camera,
                                      "camera_", NULL, buf, size);
    size_t at = (size_t)n < size ? (size_t)n : size;
    n += snow_param_table_describe(render_params, snow_render_param_count(), d, "", " threads ", buf + at,
                                   size - at);
    at = (size_t)n < size ? (size_t)n : size;
    return n + snprintf(buf + at, size - at, "libsnow_version=%s\n", snow_version());
}
