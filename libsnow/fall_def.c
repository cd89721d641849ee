/* Snowfall parameters: defaults, the thesis presets, integrator names,
 * stability limits and validation (SPEC 3). */
#include <math.h>
#include <string.h>

#include "fall_internal.h"
#include "param_internal.h"

/* Where |R(z)| = 1 for RK4's stability polynomial 1 + z + z^2/2 + z^3/6 + z^4/24
 * on the negative real axis. */
#define RK4_REAL_LIMIT 2.785293563405282

static const char *const integrator_names[SNOW_FALL_INTEGRATOR_COUNT] = {
    "euler", "semi-implicit", "exponential", "rk4"};

#define SNOW_PARAM_STRUCT snow_fall_def
static const snow_param_info fall_params[] = {SNOW_FALL_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(fall, fall_params)
#undef SNOW_PARAM_STRUCT

static const char *const preset_names[] = {"calm", "storm"};
SNOW_PRESET_ACCESSORS(fall, preset_names)

snow_fall_def snow_fall_def_default(void)
{
    snow_fall_def d;
    memset(&d, 0, sizeof d);
    snow_param_table_defaults(fall_params, snow_fall_param_count(), &d);
    d.cookie = SNOW_COOKIE;
    return d;
}

snow_status fall_record_def(const snow_fall_def *d, snow_history_entry *e)
{
    return snow_param_table_record(fall_params, snow_fall_param_count(), d, e);
}

snow_status snow_fall_def_preset(snow_fall_def *def, const char *name)
{
    char names[64];
    snow_preset_list(preset_names, snow_fall_preset_count(), names, sizeof names);
    SNOW_CHECK_DEF(def, "fall def");
    SNOW_RETURN_IF(name == NULL, SNOW_ERR_ARGUMENT, "fall preset: name is NULL (allowed: %s)", names);
    if (strcmp(name, "calm") == 0) {
        /* Fig. 3: a breath of wind and a few weak eddies. */
        def->wind[0] = 0.05; def->wind[1] = 0.0; def->wind[2] = 0.0;
        def->random_force = 2e-7;
        def->vortices = 4;
        def->radius_min = 0.1; def->radius_max = 0.3;
        def->speed_min = 0.05; def->speed_max = 0.15;
        def->decay = 0.3; def->growth = 0.05; def->death_speed = 0.02;
        def->window = 2.5;
        return SNOW_OK;
    }
    if (strcmp(name, "storm") == 0) {
        /* Fig. 4: a steady gale and many strong eddies, renewed as they die. */
        def->wind[0] = 0.6; def->wind[1] = 0.2; def->wind[2] = 0.0;
        def->random_force = 1.5e-6;
        def->vortices = 48;
        def->radius_min = 0.1; def->radius_max = 0.35;
        def->speed_min = 1.5; def->speed_max = 4.0;
        def->decay = 0.4; def->growth = 0.1; def->death_speed = 0.4;
        def->window = 2.5;
        return SNOW_OK;
    }
    return snow_fail(SNOW_ERR_ARGUMENT, "fall preset '%s' is unknown (allowed: %s)", name, names);
}

const char *snow_fall_integrator_name(int integrator)
{
    return integrator >= 0 && integrator < SNOW_FALL_INTEGRATOR_COUNT ? integrator_names[integrator] : NULL;
}

int snow_fall_integrator_parse(const char *name)
{
    if (name == NULL) return -1;
    for (int i = 0; i < SNOW_FALL_INTEGRATOR_COUNT; ++i)
        if (strcmp(name, integrator_names[i]) == 0) return i;
    return -1;
}

double snow_fall_stability_limit(int integrator, double mass, double drag)
{
    /* Drag alone is dv/dt = -(C/M) v: an explicit scheme is stable while
     * its amplification factor at z = -dt C/M stays in [-1, 1]. */
    if (!(mass > 0) || !(drag > 0)) return 0.0;
    if (integrator == SNOW_FALL_EULER) return 2.0 * mass / drag;
    if (integrator == SNOW_FALL_RK4) return RK4_REAL_LIMIT * mass / drag;
    return 0.0;
}

static int finite_in(double v, double lo, double hi) { return isfinite(v) && v >= lo && v <= hi; }

#define FALL_RANGE(cond, ...) SNOW_RETURN_IF(!(cond), SNOW_ERR_ARGUMENT, __VA_ARGS__)

static snow_status validate_vortex(const snow_vortex *v, int i)
{
    for (int k = 0; k < 3; ++k)
        FALL_RANGE(finite_in(v->centre[k], -1e6, 1e6), "fall: fixed vortex %d: centre[%d] = %g is outside -1e6..1e6 m",
                   i, k, v->centre[k]);
    double a2 = 0;
    for (int k = 0; k < 3; ++k) {
        FALL_RANGE(isfinite(v->axis[k]), "fall: fixed vortex %d: axis[%d] is not finite", i, k);
        a2 += v->axis[k] * v->axis[k];
    }
    FALL_RANGE(a2 > 1e-24, "fall: fixed vortex %d: axis has zero length (need a non-zero vector)", i);
    FALL_RANGE(finite_in(v->radius, 1e-6, 1e4), "fall: fixed vortex %d: radius %g is outside 1e-6..1e4 m", i, v->radius);
    FALL_RANGE(finite_in(v->omega, -1e6, 1e6), "fall: fixed vortex %d: omega %g is outside -1e6..1e6 rad/s", i,
               v->omega);
    return SNOW_OK;
}

snow_status snow_fall_def_validate(const snow_fall_def *d)
{
    SNOW_CHECK_DEF(d, "fall def");
    SNOW_FORWARD(snow_param_table_check(fall_params, snow_fall_param_count(), d, "fall"));
    FALL_RANGE(d->reference_height > d->roughness, "fall: reference_height %g must be above roughness %g m",
               d->reference_height, d->roughness);
    FALL_RANGE(d->radius_max >= d->radius_min, "fall: radius_max %g is below radius_min %g m", d->radius_max,
               d->radius_min);
    FALL_RANGE(d->speed_max >= d->speed_min, "fall: speed_max %g is below speed_min %g m/s", d->speed_max,
               d->speed_min);
    FALL_RANGE(d->decay > d->growth,
               "fall: decay %g must exceed growth %g (so peak speeds fall and vortices die) 1/s", d->decay, d->growth);
    FALL_RANGE(d->death_speed < d->speed_min, "fall: death_speed %g is outside [0, speed_min = %g) m/s",
               d->death_speed, d->speed_min);
    FALL_RANGE(d->fixed_count >= 0 && d->fixed_count <= SNOW_FALL_FIXED_MAX, "fall: fixed_count %d is outside 0..%d",
               d->fixed_count, SNOW_FALL_FIXED_MAX);
    FALL_RANGE(d->fixed_count == 0 || d->fixed != NULL, "fall: fixed is NULL but fixed_count is %d", d->fixed_count);
    for (int i = 0; i < d->fixed_count; ++i) SNOW_FORWARD(validate_vortex(&d->fixed[i], i));
    return SNOW_OK;
}

snow_status fall_validate(const snow_fall_def *d, const snow_grid *grid)
{
    SNOW_CHECK_DEF(d, "fall def");
    SNOW_RETURN_IF(grid == NULL, SNOW_ERR_ARGUMENT, "fall: grid is NULL");
    SNOW_FORWARD(snow_grid_validate(grid)); /* a caller may have written any code into the arrays */
    SNOW_FORWARD(snow_fall_def_validate(d));
    if (d->use_start) {
        double lo[3], hi[3];
        int n[3];
        snow_grid_origin(grid, lo);
        snow_grid_shape(grid, &n[0], &n[1], &n[2]);
        for (int k = 0; k < 3; ++k) {
            hi[k] = lo[k] + n[k] * snow_grid_voxel_size(grid);
            FALL_RANGE(isfinite(d->start[k]) && d->start[k] >= lo[k] && d->start[k] < hi[k],
                       "fall: start[%d] = %g m is outside the grid [%g, %g)", k, d->start[k], lo[k], hi[k]);
        }
    }
    /* E[R^3] of R uniform in [radius_min, radius_max]. */
    double r0 = d->radius_min, r1 = d->radius_max;
    double r3 = r1 > r0 ? (r1 * r1 * r1 * r1 - r0 * r0 * r0 * r0) / (4.0 * (r1 - r0)) : r0 * r0 * r0;
    double box = snow_grid_voxel_size(grid) * snow_grid_voxel_size(grid) * snow_grid_voxel_size(grid) *
                 (double)snow_grid_voxel_count(grid);
    /* A window larger than the box covers it at most once. */
    double window_volume = 4.0 / 3.0 * 3.141592653589793 * d->window * d->window * d->window * r3;
    double overlap = d->vortices * (window_volume < box ? window_volume / box : 1.0);
    FALL_RANGE(overlap <= SNOW_FALL_OVERLAP_MAX,
               "fall: %d vortices of radius %g..%g m with window %g overlap %.0f-fold in this %g m^3 grid "
               "(allowed <= %d: a step costs vortices x overlap); use fewer or smaller vortices or a larger grid",
               d->vortices, r0, r1, d->window, overlap, box, SNOW_FALL_OVERLAP_MAX);
    double limit = snow_fall_stability_limit(d->integrator, d->mass, d->drag);
    if (limit > 0 && d->dt > limit && !d->allow_unstable)
        return snow_fail(SNOW_ERR_UNSTABLE,
                         "fall: dt %g s exceeds the %s stability limit %s = %g s for mass %g kg and drag %g kg/s; "
                         "use a smaller dt, the semi-implicit or exponential integrator, or allow_unstable "
                         "(--allow-unstable) to insist",
                         d->dt, integrator_names[d->integrator], d->integrator == SNOW_FALL_EULER ? "2M/C" : "2.785M/C",
                         limit, d->mass, d->drag);
    return SNOW_OK;
}
