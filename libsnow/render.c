/* The renderer's public entry points: defaults and their checks, the
 * prepared context, the sun of the melt clock, and provenance text. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "render_internal.h"

static const double DEG = 3.14159265358979323846 / 180.0;

/* Lit snow maps to this tone-curve input at exposure 0. */
static const double WHITE_INPUT = 1.1;

snow_render_def snow_render_def_default(void)
{
    snow_render_def d;
    memset(&d, 0, sizeof d);
    /* The iso view of the default scene (a 128^3 lantern of 0.02 m voxels);
     * snow_render_view frames any other grid. */
    d.camera.position[0] = -0.52;
    d.camera.position[1] = -0.52;
    d.camera.position[2] = 2.35;
    d.camera.look_at[0] = 1.28;
    d.camera.look_at[1] = 1.28;
    d.camera.look_at[2] = 0.72;
    d.camera.fov = 35.0;
    d.camera.width = 640;
    d.camera.height = 480;
    d.sun_azimuth = 130.0;
    d.sun_elevation = 30.0;
    d.sun_color[0] = 1.0;
    d.sun_color[1] = 0.96;
    d.sun_color[2] = 0.90;
    d.sky_color[0] = 0.30;
    d.sky_color[1] = 0.37;
    d.sky_color[2] = 0.50;
    d.sky_directions = 12;
    d.optical_depth = 3.0;
    d.albedo = 0.97;
    d.g = 0.25;
    d.octaves = 1;
    d.octave_extinction = 0.5;
    d.octave_contribution = 0.5;
    d.octave_g = 0.5;
    d.bulk_amplitude = 0.25;
    d.bulk_period = 4.0;
    d.grain_amplitude = 0.8;
    d.grain_period = 0.5;
    d.smoothing = 1.25;
    d.object_albedo[0] = 0.30;
    d.object_albedo[1] = 0.29;
    d.object_albedo[2] = 0.27;
    d.ground_albedo[0] = 0.09;
    d.ground_albedo[1] = 0.075;
    d.ground_albedo[2] = 0.06;
    d.step = 0.5;
    d.spp = 1;
    d.exposure = 0.0;
    d.empty_space_skipping = 1;
    d.seed = 0;
    d.threads = 0;
    d.cookie = SNOW_COOKIE;
    return d;
}

snow_status snow_render_set_quality(snow_render_def *def, snow_render_quality quality)
{
    SNOW_CHECK_DEF(def, "snow_render_def");
    if (quality == SNOW_RENDER_DRAFT) {
        def->step = 0.5;
        def->spp = 1;
    } else if (quality == SNOW_RENDER_FINAL) {
        def->step = 0.25;
        def->spp = 8;
    } else {
        return snow_fail(SNOW_ERR_ARGUMENT, "render: quality %d is not draft (0) or final (1)", (int)quality);
    }
    return SNOW_OK;
}

#define CHECK_RANGE(field, lo, hi, unit)                                                                    \
    SNOW_RETURN_IF(!(def->field >= (lo) && def->field <= (hi)), SNOW_ERR_ARGUMENT,                       \
                   "snow_render_def." #field " = %g is outside the allowed range %g..%g" unit,              \
                   (double)def->field, (double)(lo), (double)(hi))

static snow_status check_def(const snow_render_def *def)
{
    SNOW_CHECK_DEF(def, "snow_render_def");
    CHECK_RANGE(sun_azimuth, -360.0, 360.0, " degrees");
    CHECK_RANGE(sun_elevation, -90.0, 90.0, " degrees");
    for (int k = 0; k < 3; ++k) {
        CHECK_RANGE(sun_color[k], 0.0, 100.0, "");
        CHECK_RANGE(sky_color[k], 0.0, 100.0, "");
        CHECK_RANGE(object_albedo[k], 0.0, 1.0, "");
        CHECK_RANGE(ground_albedo[k], 0.0, 1.0, "");
    }
    CHECK_RANGE(sky_directions, 1, SNOW_RENDER_SKY_DIRECTIONS_MAX, "");
    CHECK_RANGE(optical_depth, 0.01, 50.0, " per voxel");
    CHECK_RANGE(albedo, 0.0, 1.0, "");
    CHECK_RANGE(g, -0.99, 0.99, "");
    CHECK_RANGE(octaves, 1, SNOW_RENDER_OCTAVES_MAX, "");
    CHECK_RANGE(octave_extinction, 0.0, 1.0, "");
    CHECK_RANGE(octave_contribution, 0.0, 1.0, "");
    CHECK_RANGE(octave_g, 0.0, 1.0, "");
    CHECK_RANGE(bulk_amplitude, 0.0, 1.0, "");
    CHECK_RANGE(bulk_period, 0.25, 64.0, " voxels");
    CHECK_RANGE(grain_amplitude, 0.0, 4.0, "");
    CHECK_RANGE(grain_period, 0.05, 16.0, " voxels");
    CHECK_RANGE(smoothing, 0.0, 3.0, " voxels");
    CHECK_RANGE(step, 0.01, 1.0, " voxels");
    CHECK_RANGE(spp, 1, SNOW_RENDER_SPP_MAX, "");
    CHECK_RANGE(exposure, -16.0, 16.0, " stops");
    CHECK_RANGE(empty_space_skipping, 0, 1, "");
    CHECK_RANGE(threads, 0, 1024, "");
    return SNOW_OK;
}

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
    SNOW_FORWARD(check_def(def));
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
    SNOW_FORWARD(check_def(def));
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

int snow_render_describe(const snow_render_def *d, char *buf, size_t size)
{
    const snow_render_camera *c = &d->camera;
    return snprintf(buf, size,
                    "camera_position=%.9g,%.9g,%.9g\ncamera_look_at=%.9g,%.9g,%.9g\nfov=%.9g\nwidth=%d\n"
                    "height=%d\nsun_azimuth=%.9g\nsun_elevation=%.9g\nsun_color=%.9g,%.9g,%.9g\n"
                    "sky_color=%.9g,%.9g,%.9g\nsky_directions=%d\noptical_depth=%.9g\nalbedo=%.9g\ng=%.9g\n"
                    "octaves=%d\noctave_extinction=%.9g\noctave_contribution=%.9g\noctave_g=%.9g\n"
                    "bulk_amplitude=%.9g\nbulk_period=%.9g\ngrain_amplitude=%.9g\ngrain_period=%.9g\n"
                    "smoothing=%.9g\n"
                    "object_albedo=%.9g,%.9g,%.9g\nground_albedo=%.9g,%.9g,%.9g\nstep=%.9g\nspp=%d\n"
                    "exposure=%.9g\nempty_space_skipping=%d\nseed=%llu\nlibsnow_version=%s\n",
                    c->position[0], c->position[1], c->position[2], c->look_at[0], c->look_at[1], c->look_at[2],
                    c->fov, c->width, c->height, d->sun_azimuth, d->sun_elevation, d->sun_color[0],
                    d->sun_color[1], d->sun_color[2], d->sky_color[0], d->sky_color[1], d->sky_color[2],
                    d->sky_directions, d->optical_depth, d->albedo, d->g, d->octaves, d->octave_extinction,
                    d->octave_contribution, d->octave_g, d->bulk_amplitude, d->bulk_period, d->grain_amplitude,
                    d->grain_period, d->smoothing, d->object_albedo[0], d->object_albedo[1], d->object_albedo[2],
                    d->ground_albedo[0], d->ground_albedo[1], d->ground_albedo[2], d->step, d->spp, d->exposure,
                    d->empty_space_skipping, (unsigned long long)d->seed, snow_version());
}
