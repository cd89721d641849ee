/* The falling flakes stored in a grid (/flakes of a snowfall, SPEC 3.2)
 * drawn over the grid's snow-cover picture with the flake renderer (SPEC
 * section 6). snowtool render, snowtool fall --frames and Python's
 * libsnow.render(..., flakes=True) all go through snow_flake_render_grid,
 * so the reading of /flakes, the depth test and the habit choice exist
 * once. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "flake_internal.h"
#include "param_internal.h"

#define SNOW_PARAM_STRUCT snow_flake_grid_def
static const snow_param_info grid_params[] = {SNOW_FLAKE_GRID_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(flake_grid, grid_params)
#undef SNOW_PARAM_STRUCT

snow_flake_grid_def snow_flake_grid_def_default(void)
{
    snow_flake_grid_def d;
    memset(&d, 0, sizeof d);
    snow_param_table_defaults(grid_params, snow_flake_grid_param_count(), &d);
    d.cookie = SNOW_COOKIE;
    return d;
}

/* The fields this file uses itself; the rest are checked again by the
 * functions they are passed to (model, texel, render defs). */
snow_status snow_flake_grid_def_validate(const snow_flake_grid_def *d)
{
    SNOW_CHECK_DEF(d, "snow_flake_grid_def");
    SNOW_FORWARD(snow_param_table_check(grid_params, snow_flake_grid_param_count(), d, "flake grid"));
    return flake_check_resolution(d->resolution, "flake grid");
}

static snow_status habit(const snow_flake_grid_def *d, snow_flake_model_def *model)
{
    *model = snow_flake_model_def_default();
    return snow_flake_model_for_temperature(d->tc, d->tg, model);
}

snow_status snow_flake_grid_texel(const snow_flake_grid_def *def, snow_flake_texel **out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "flake grid: texel output pointer is NULL");
    *out = NULL;
    SNOW_FORWARD(snow_flake_grid_def_validate(def));
    snow_flake_model_def model;
    SNOW_FORWARD(habit(def, &model));
    snow_flake_texel_def tdef = snow_flake_texel_def_default();
    tdef.resolution = def->resolution;
    tdef.threads = def->threads;
    snow_flake_texel *full = NULL;
    SNOW_FORWARD(snow_flake_texel_create(&model, &tdef, &full));
    snow_status rc = snow_flake_texel_compress(full, out);
    snow_flake_texel_free(full);
    return rc;
}

snow_status snow_flake_grid_render_def(const snow_render_def *rdef, const snow_flake_grid_def *fdef,
                                       snow_flake_render_def *out)
{
    SNOW_CHECK_DEF(rdef, "snow_render_def");
    SNOW_FORWARD(snow_flake_grid_def_validate(fdef));
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "flake grid: render def output pointer is NULL");
    snow_flake_render_def d = snow_flake_render_def_default();
    if (fdef->texel != NULL) {
        snow_flake_texel_info info;
        SNOW_FORWARD(snow_flake_texel_get_info(fdef->texel, &info));
        d.type = info.type;
    } else {
        snow_flake_model_def model;
        SNOW_FORWARD(habit(fdef, &model));
        d.type = model.type;
    }
    /* The sun of the snow-cover picture lights the flakes too; the flake
     * radiance scales keep their own defaults because the snow-cover image
     * is auto-exposed (docs/flake.md). */
    d.sun_azimuth = rdef->sun_azimuth;
    d.sun_elevation = rdef->sun_elevation;
    d.radius = fdef->radius;
    d.radius_spread = fdef->radius_spread;
    d.shutter = fdef->shutter;
    d.spp = fdef->spp;
    d.impostor_pixels = fdef->impostor ? fdef->impostor_pixels : 0.0;
    d.seed = fdef->seed;
    d.threads = fdef->threads;
    d.progress = fdef->progress;
    *out = d;
    return SNOW_OK;
}

/* The falling flakes, packed: position and velocity [m][3] and their
 * index in /flakes as the id that keys each flake's rotation and radius, so
 * a flake keeps its look while others land. */
static snow_status falling_flakes(const snow_grid *grid, float **pos, float **vel, int64_t **ids, int64_t *count)
{
    snow_flakes_view f;
    snow_status rc = snow_flakes_get(grid, &f);
    if (rc != SNOW_OK) {
        snow_error_prefix("flake grid");
        return rc;
    }
    SNOW_RETURN_IF(!f.present, SNOW_ERR_STATE,
                   "flake grid: the grid has no /flakes/position (run a snowfall first: snowtool fall)");
    const int64_t n = f.count;
    const float *ps = f.position, *vs = f.velocity;
    const uint8_t *landed = f.landed;
    int64_t m = 0;
    for (int64_t i = 0; i < n; ++i) m += landed[i] == 0;
    size_t bytes = (size_t)(m > 0 ? m : 1) * 3 * sizeof(float);
    *pos = malloc(bytes);
    *vel = malloc(bytes);
    *ids = malloc((size_t)(m > 0 ? m : 1) * sizeof **ids);
    if (*pos == NULL || *vel == NULL || *ids == NULL) {
        free(*pos), free(*vel), free(*ids);
        *pos = *vel = NULL;
        *ids = NULL;
        return snow_fail(SNOW_ERR_NOMEM, "flake grid: out of memory for %lld flakes", (long long)m);
    }
    int64_t j = 0;
    for (int64_t i = 0; i < n; ++i) {
        if (landed[i]) continue;
        memcpy(*pos + 3 * j, ps + 3 * i, 3 * sizeof(float));
        memcpy(*vel + 3 * j, vs + 3 * i, 3 * sizeof(float));
        (*ids)[j++] = i;
    }
    *count = m;
    return SNOW_OK;
}

/* A flake is far smaller than a voxel, so its centre stands for all of it. */
snow_status flake_sun_light(const snow_grid *g, const snow_flake_render_def *d, const float *pos, int64_t count,
                            float **out)
{
    const double deg = 3.14159265358979323846 / 180.0;
    const double sun[3] = {sin(d->sun_azimuth * deg) * cos(d->sun_elevation * deg),
                           cos(d->sun_azimuth * deg) * cos(d->sun_elevation * deg), sin(d->sun_elevation * deg)};
    float *light = malloc((size_t)(count > 0 ? count : 1) * sizeof *light);
    SNOW_RETURN_IF(light == NULL, SNOW_ERR_NOMEM, "flake grid: out of memory for the sun light of %lld flakes",
                   (long long)count);
#pragma omp parallel for schedule(static)
    for (int64_t i = 0; i < count; ++i) {
        double o[3];
        for (int k = 0; k < 3; ++k) o[k] = ((double)pos[3 * i + k] - g->origin[k]) / g->voxel_size;
        light[i] = flake_first_hit(g, o, sun) == INFINITY ? 1.0f : 0.0f;
    }
    *out = light;
    return SNOW_OK;
}

snow_status snow_flake_render_grid(const snow_grid *grid, const snow_render_def *rdef,
                                   const snow_flake_grid_def *fdef, uint8_t *rgb, snow_flake_stats *stats)
{
    SNOW_RETURN_IF(grid == NULL || rgb == NULL, SNOW_ERR_ARGUMENT, "flake grid: grid or image is NULL");
    snow_flake_render_def d;
    SNOW_FORWARD(snow_flake_grid_render_def(rdef, fdef, &d));
    float *pos = NULL, *vel = NULL;
    int64_t *ids = NULL, count = 0;
    SNOW_FORWARD(falling_flakes(grid, &pos, &vel, &ids, &count));
    const snow_render_camera *cam = &rdef->camera;
    float *depth = NULL, *light = NULL;
    snow_flake_texel *built = NULL;
    snow_status rc = SNOW_OK;
    if (fdef->depth == NULL) {
        depth = malloc((size_t)cam->width * (size_t)cam->height * sizeof *depth);
        rc = depth == NULL ? snow_fail(SNOW_ERR_NOMEM, "flake grid: out of memory for a %dx%d depth buffer",
                                       cam->width, cam->height)
                           : snow_flake_depth(grid, cam, depth);
    }
    /* Without falling flakes the picture stays as it is: no texel to build. */
    if (rc == SNOW_OK && count == 0 && stats != NULL) memset(stats, 0, sizeof *stats);
    if (rc == SNOW_OK && count > 0 && fdef->texel == NULL) rc = snow_flake_grid_texel(fdef, &built);
    if (rc == SNOW_OK && count > 0) {
        d.texels[d.type] = fdef->texel != NULL ? fdef->texel : built;
        rc = flake_sun_light(grid, &d, pos, count, &light);
    }
    if (rc == SNOW_OK && count > 0) {
        snow_flake_scene scene = {count, pos, vel, NULL, NULL, NULL, ids, light};
        rc = snow_flake_render_srgb(&d, &scene, cam, rgb, fdef->depth != NULL ? fdef->depth : depth, stats);
    }
    free(light);
    snow_flake_texel_free(built);
    free(depth);
    free(pos);
    free(vel);
    free(ids);
    return rc;
}

snow_status snow_flake_grid_set_fall(snow_grid *grid, const snow_fall *sim)
{
    SNOW_RETURN_IF(grid == NULL || sim == NULL, SNOW_ERR_ARGUMENT, "flake grid: grid or snowfall is NULL");
    const int64_t n = snow_fall_flake_count(sim);
    const double *p = snow_fall_positions(sim), *v = snow_fall_velocities(sim);
    const uint8_t *state = snow_fall_states(sim);
    size_t m = (size_t)(n > 0 ? n : 1);
    float *pos = malloc(m * 3 * sizeof *pos), *vel = malloc(m * 3 * sizeof *vel);
    uint8_t *landed = malloc(m);
    snow_status rc = SNOW_OK;
    if (pos == NULL || vel == NULL || landed == NULL) {
        rc = snow_fail(SNOW_ERR_NOMEM, "flake grid: out of memory for %lld flakes", (long long)n);
    } else {
        for (int64_t i = 0; i < 3 * n; ++i) pos[i] = (float)p[i], vel[i] = (float)v[i];
        for (int64_t i = 0; i < n; ++i) landed[i] = state[i] != SNOW_FLAKE_FALLING;
        const int64_t s3[2] = {n, 3}, s1[1] = {n};
        rc = snow_grid_set_array(grid, "flakes/position", SNOW_DTYPE_F32, 2, s3, pos);
        if (rc == SNOW_OK) rc = snow_grid_set_array(grid, "flakes/velocity", SNOW_DTYPE_F32, 2, s3, vel);
        if (rc == SNOW_OK) rc = snow_grid_set_array(grid, "flakes/landed", SNOW_DTYPE_U8, 1, s1, landed);
    }
    free(pos);
    free(vel);
    free(landed);
    return rc;
}
