/* The renderer's public entry points: the prepared context, one picture,
 * and the sun of the melt clock (the parameters: render_def.c). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "render_internal.h"

static const double DEG = 3.14159265358979323846 / 180.0;

/* Lit snow maps to this tone-curve input at exposure 0. */
static const double WHITE_INPUT = 1.1;

void snow_render_free(snow_render_ctx *c)
{
    if (c == NULL) return;
    free(c->material);
    free(c->field);
    free(c->sigma);
    free(c->tau_sun);
    free(c->sky);
    free(c->solid);
    free(c->block);
    free(c->opaque_block);
    free(c->block_free);
    free(c->noise);
    free(c->sun_vis);
    render_mesh_free(c->mesh);
    free(c);
}

static double luminance(const double rgb[3]) { return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]; }

snow_status snow_render_prepare(const snow_grid *grid, const snow_render_def *def, snow_render_ctx **out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "snow_render_prepare: out is NULL");
    *out = NULL;
    SNOW_RETURN_IF(grid == NULL, SNOW_ERR_ARGUMENT, "snow_render_prepare: grid is NULL");
    SNOW_FORWARD(snow_grid_validate(grid)); /* a caller may have written any code into the arrays */
    SNOW_FORWARD(snow_render_def_validate(def));
    snow_render_ctx *c = calloc(1, sizeof *c);
    SNOW_RETURN_IF(c == NULL, SNOW_ERR_NOMEM, "render: out of memory");
    c->def = *def;
    snow_grid_shape(grid, &c->nx, &c->ny, &c->nz);
    c->count = snow_grid_voxel_count(grid);
    c->voxel_size = snow_grid_voxel_size(grid);
    snow_grid_origin(grid, c->origin);
    c->threads = def->threads > 0 ? def->threads : omp_get_max_threads();
    c->bx = (c->nx + RENDER_BLOCK - 1) / RENDER_BLOCK;
    c->by = (c->ny + RENDER_BLOCK - 1) / RENDER_BLOCK;
    c->bz = (c->nz + RENDER_BLOCK - 1) / RENDER_BLOCK;
    const size_t n = (size_t)c->count;
    const size_t lattice = (size_t)RENDER_NOISE_N * RENDER_NOISE_N * RENDER_NOISE_N;
    c->material = malloc(n);
    c->field = malloc(2 * n * sizeof(float));
    c->sigma = malloc(n * sizeof(float));
    c->tau_sun = malloc(n * sizeof(float));
    c->sky = malloc(n * sizeof(float));
    c->solid = malloc(n * sizeof(float));
    c->block = calloc((size_t)c->bx * c->by * c->bz, 1);
    c->opaque_block = calloc((size_t)c->bx * c->by * c->bz, 1);
    c->block_free = calloc((size_t)c->bx * c->by * c->bz, 1);
    c->noise = malloc(lattice * sizeof(float));
    if (!c->material || !c->field || !c->sigma || !c->tau_sun || !c->sky || !c->solid || !c->block ||
        !c->opaque_block || !c->block_free || !c->noise) {
        snow_render_free(c);
        return snow_fail(SNOW_ERR_NOMEM, "render: out of memory for the volumes of %lld voxels (25 bytes each)",
                         (long long)n);
    }
    double az = def->sun_azimuth * DEG, el = def->sun_elevation * DEG;
    c->sun_dir[0] = sin(az) * cos(el);
    c->sun_dir[1] = cos(az) * cos(el);
    c->sun_dir[2] = sin(el);
    c->sun_up = def->sun_elevation > 0.0;
    /* Automatic exposure: a flat semi-infinite snow field lit by the sun
     * and the sky (radiance albedo * (sun + sky) in our units) maps to
     * WHITE_INPUT, then the tone curve keeps it below 1. It depends on the
     * light colours only, so a melt sequence keeps one exposure. */
    double white = def->albedo * (luminance(def->sun_color) + luminance(def->sky_color));
    c->exposure_scale = (white > 0.0 ? WHITE_INPUT / white : 1.0) * pow(2.0, def->exposure);
    snow_status rc = render_build_field(c, grid, c->threads);
    if (rc == SNOW_OK) rc = render_mesh_build(c, grid);
    if (rc == SNOW_OK) rc = render_build_light(c, c->threads);
    if (rc == SNOW_OK && c->mesh) rc = render_build_sun_visibility(c);
    if (rc != SNOW_OK) {
        snow_render_free(c);
        return rc;
    }
    *out = c;
    return SNOW_OK;
}

snow_status snow_render_image(const snow_grid *grid, const snow_render_def *def, uint8_t *rgb)
{
    SNOW_RETURN_IF(rgb == NULL, SNOW_ERR_ARGUMENT, "snow_render_image: rgb is NULL");
    SNOW_FORWARD(snow_render_def_validate(def));
    SNOW_RETURN_IF(grid == NULL, SNOW_ERR_ARGUMENT, "snow_render_image: grid is NULL");
    /* Check the camera before the pre-pass, so a bad one fails at once:
     * a context holding only the geometry and the grid's materials. */
    snow_render_ctx probe;
    memset(&probe, 0, sizeof probe);
    snow_grid_shape(grid, &probe.nx, &probe.ny, &probe.nz);
    probe.voxel_size = snow_grid_voxel_size(grid);
    snow_grid_origin(grid, probe.origin);
    probe.material = (uint8_t *)snow_grid_material_const(grid); /* only read */
    render_view view;
    SNOW_FORWARD(render_view_setup(&probe, &def->camera, &view));
    snow_render_ctx *c;
    SNOW_FORWARD(snow_render_prepare(grid, def, &c));
    snow_status rc = snow_render_draw(c, &def->camera, rgb);
    snow_render_free(c);
    return rc;
}

static int history_double(const snow_history_entry *e, const char *key, double *out)
{
    int i = snow_history_find(e, key);
    if (i < 0) return 0;
    if (snow_history_attr_type(e, i) == SNOW_ATTR_DOUBLE) {
        double v[1];
        snow_history_attr_doubles(e, i, v, 1);
        *out = v[0];
        return snow_is_finite(v[0]);
    }
    if (snow_history_attr_type(e, i) == SNOW_ATTR_INT) {
        *out = (double)snow_history_attr_int(e, i);
        return 1;
    }
    return 0;
}

/* The melt clock's seconds: /melt/clock[0] (written with every melt frame),
 * else the entry's melt_time_s, else the grid clock. */
static double melt_seconds(const snow_grid *grid, const snow_history_entry *e)
{
    snow_dtype dtype;
    int ndim;
    int64_t shape[4];
    const void *clock = snow_grid_array(grid, "melt/clock", &dtype, &ndim, shape);
    if (clock != NULL && dtype == SNOW_DTYPE_F64 && ndim == 1 && shape[0] >= 1 &&
        snow_is_finite(((const double *)clock)[0]))
        return ((const double *)clock)[0];
    double t;
    if (history_double(e, "melt_time_s", &t)) return t;
    return snow_grid_time(grid);
}

/* /melt/sun: the melt stage's sun at its clock, rewritten after every step,
 * so a state saved between steps carries its own sun (docs/format.md). Taken
 * only as f64 [2] of finite angles in the render def's ranges. */
static int melt_sun_array(const snow_grid *grid, double *azimuth, double *elevation)
{
    snow_dtype dtype;
    int ndim;
    int64_t shape[4];
    const double *sun = snow_grid_array(grid, "melt/sun", &dtype, &ndim, shape);
    if (sun == NULL || dtype != SNOW_DTYPE_F64 || ndim != 1 || shape[0] != 2) return 0;
    if (!(fabs(sun[0]) <= 360.0 && fabs(sun[1]) <= 90.0)) return 0; /* also false for NaN */
    *azimuth = sun[0];
    *elevation = sun[1];
    return 1;
}

int snow_render_sun_from_history(const snow_grid *grid, double *azimuth, double *elevation)
{
    if (grid == NULL || azimuth == NULL || elevation == NULL) return 0;
    if (melt_sun_array(grid, azimuth, elevation)) return 1;
    for (int i = snow_grid_history_count(grid) - 1; i >= 0; --i) {
        const snow_history_entry *e = snow_grid_history_entry(grid, i);
        int at = snow_history_find(e, "stage");
        const char *stage = at >= 0 ? snow_history_attr_string(e, at) : NULL;
        if (stage == NULL || strcmp(stage, "melt") != 0) continue;
        double az, el, lat, day, start;
        if (history_double(e, "sun_azimuth", &az) && history_double(e, "sun_elevation", &el)) {
            *azimuth = az;
            *elevation = el;
            return 1;
        }
        if (!history_double(e, "latitude", &lat) || !history_double(e, "day", &day) ||
            !history_double(e, "start_hour", &start))
            return 0;
        /* The melt stage's own sun model (snow_sun_direction), with its day
         * roll-over, so the picture's sun is the one that melted the snow. */
        double hours = start + melt_seconds(grid, e) / 3600.0;
        double days = floor(hours / 24.0);
        int d = (int)fmod(day - 1.0 + days, 365.0) + 1;
        double dir[3];
        if (snow_sun_direction(lat, d, hours - 24.0 * days, dir) != SNOW_OK) {
            snow_clear_error();
            return 0;
        }
        double a = atan2(dir[0], dir[1]) / DEG;
        *azimuth = a < 0.0 ? a + 360.0 : a;
        *elevation = asin(dir[2] > 1.0 ? 1.0 : (dir[2] < -1.0 ? -1.0 : dir[2])) / DEG;
        return 1;
    }
    return 0;
}
