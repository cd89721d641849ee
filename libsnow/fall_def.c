/* Snowfall parameters: defaults, the thesis presets, integrator names,
 * stability limits and validation (SPEC 3). */
#include <math.h>
#include <string.h>

#include "fall_internal.h"

/* Where |R(z)| = 1 for RK4's stability polynomial 1 + z + z^2/2 + z^3/6 + z^4/24
 * on the negative real axis. */
#define RK4_REAL_LIMIT 2.785293563405282

static const char *const integrator_names[SNOW_FALL_INTEGRATOR_COUNT] = {
    "euler", "semi-implicit", "exponential", "rk4"};

static const char *const preset_names[] = {"calm", "storm"};
enum { PRESET_COUNT = sizeof preset_names / sizeof preset_names[0] };

snow_fall_def snow_fall_def_default(void)
{
    snow_fall_def d;
    memset(&d, 0, sizeof d);
    d.flakes = 2000;
    d.steps = 400;
    d.dt = 0.01;
    d.integrator = SNOW_FALL_EXPONENTIAL;
    d.seed = 1;
    d.mass = 3e-6;
    d.drag = 3e-5;
    d.gravity = 9.81;
    /* Stationary velocity noise sigma / sqrt(2 M C) = 0.037 m/s. */
    d.random_force = 5e-7;
    d.wind_profile = SNOW_FALL_PROFILE_UNIFORM;
    d.roughness = 0.01;
    d.reference_height = 1.0;
    d.vortices = 16;
    d.radius_min = 0.08;
    d.radius_max = 0.25;
    d.speed_min = 0.5;
    d.speed_max = 1.5;
    d.window = 2.5;
    d.decay = 0.5;
    d.growth = 0.1;
    d.death_speed = 0.1;
    d.respawn = 1;
    d.cookie = SNOW_COOKIE;
    return d;
}

snow_status snow_fall_def_preset(snow_fall_def *def, const char *name)
{
    SNOW_CHECK_DEF(def, "fall def");
    SNOW_RETURN_IF(name == NULL, SNOW_ERR_ARGUMENT, "fall preset: name is NULL (allowed: calm, storm)");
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
    return snow_fail(SNOW_ERR_ARGUMENT, "fall preset '%s' is unknown (allowed: calm, storm)", name);
}

int snow_fall_preset_count(void) { return PRESET_COUNT; }

const char *snow_fall_preset_name(int index)
{
    return index >= 0 && index < PRESET_COUNT ? preset_names[index] : NULL;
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

snow_status fall_validate(const snow_fall_def *d, const snow_grid *grid)
{
    SNOW_CHECK_DEF(d, "fall def");
    SNOW_RETURN_IF(grid == NULL, SNOW_ERR_ARGUMENT, "fall: grid is NULL");
    SNOW_FORWARD(snow_grid_validate(grid)); /* a caller may have written any code into the arrays */
    FALL_RANGE(d->flakes >= 1 && d->flakes <= SNOW_FALL_FLAKES_MAX, "fall: flakes %d is outside 1..%d", d->flakes,
               SNOW_FALL_FLAKES_MAX);
    FALL_RANGE(d->steps >= 0, "fall: steps %d is outside 0..2147483647", d->steps);
    FALL_RANGE(isfinite(d->dt) && d->dt > 0 && d->dt <= 1e4, "fall: dt %g is outside (0, 1e4] s", d->dt);
    FALL_RANGE(d->integrator >= 0 && d->integrator < SNOW_FALL_INTEGRATOR_COUNT,
               "fall: integrator %d is unknown (allowed 0..%d: euler, semi-implicit, exponential, rk4)", d->integrator,
               SNOW_FALL_INTEGRATOR_COUNT - 1);
    FALL_RANGE(finite_in(d->mass, 1e-15, 1e3), "fall: mass %g is outside 1e-15..1e3 kg", d->mass);
    FALL_RANGE(finite_in(d->drag, 1e-15, 1e3), "fall: drag %g is outside 1e-15..1e3 kg/s", d->drag);
    FALL_RANGE(finite_in(d->gravity, 0, 1e3), "fall: gravity %g is outside 0..1e3 m/s^2", d->gravity);
    FALL_RANGE(finite_in(d->random_force, 0, 1e3), "fall: random_force %g is outside 0..1e3 N s^0.5",
               d->random_force);
    for (int k = 0; k < 3; ++k)
        FALL_RANGE(finite_in(d->wind[k], -1000, 1000), "fall: wind[%d] = %g is outside -1000..1000 m/s", k, d->wind[k]);
    FALL_RANGE(d->wind_profile == SNOW_FALL_PROFILE_UNIFORM || d->wind_profile == SNOW_FALL_PROFILE_LOG,
               "fall: wind_profile %d is unknown (allowed 0 uniform, 1 log)", d->wind_profile);
    FALL_RANGE(finite_in(d->roughness, 1e-9, 1e3), "fall: roughness %g is outside 1e-9..1e3 m", d->roughness);
    FALL_RANGE(isfinite(d->reference_height) && d->reference_height > d->roughness && d->reference_height <= 1e6,
               "fall: reference_height %g must be above roughness %g m and <= 1e6 m", d->reference_height,
               d->roughness);
    FALL_RANGE(d->vortices >= 0 && d->vortices <= SNOW_FALL_VORTICES_MAX, "fall: vortices %d is outside 0..%d",
               d->vortices, SNOW_FALL_VORTICES_MAX);
    FALL_RANGE(finite_in(d->radius_min, 1e-6, 1e4), "fall: radius_min %g is outside 1e-6..1e4 m", d->radius_min);
    FALL_RANGE(finite_in(d->radius_max, d->radius_min, 1e4), "fall: radius_max %g is outside radius_min (%g)..1e4 m",
               d->radius_max, d->radius_min);
    FALL_RANGE(finite_in(d->speed_min, 1e-9, 1e3), "fall: speed_min %g is outside 1e-9..1e3 m/s", d->speed_min);
    FALL_RANGE(finite_in(d->speed_max, d->speed_min, 1e3), "fall: speed_max %g is outside speed_min (%g)..1e3 m/s",
               d->speed_max, d->speed_min);
    FALL_RANGE(finite_in(d->window, 1.5, 10), "fall: window %g is outside 1.5..10 (core radii)", d->window);
    FALL_RANGE(finite_in(d->growth, 0, 1e3), "fall: growth %g is outside 0..1e3 1/s", d->growth);
    FALL_RANGE(isfinite(d->decay) && d->decay > d->growth && d->decay <= 1e3,
               "fall: decay %g must exceed growth %g (so peak speeds fall and vortices die) and be <= 1e3 1/s",
               d->decay, d->growth);
    FALL_RANGE(isfinite(d->death_speed) && d->death_speed >= 0 && d->death_speed < d->speed_min,
               "fall: death_speed %g is outside [0, speed_min = %g) m/s", d->death_speed, d->speed_min);
    FALL_RANGE(d->fixed_count >= 0 && d->fixed_count <= SNOW_FALL_FIXED_MAX, "fall: fixed_count %d is outside 0..%d",
               d->fixed_count, SNOW_FALL_FIXED_MAX);
    FALL_RANGE(d->fixed_count == 0 || d->fixed != NULL, "fall: fixed is NULL but fixed_count is %d", d->fixed_count);
    for (int i = 0; i < d->fixed_count; ++i) SNOW_FORWARD(validate_vortex(&d->fixed[i], i));
    FALL_RANGE(d->use_start == 0 || d->use_start == 1, "fall: use_start %d is not 0 or 1", d->use_start);
    FALL_RANGE(d->use_velocity == 0 || d->use_velocity == 1, "fall: use_velocity %d is not 0 or 1", d->use_velocity);
    FALL_RANGE(d->respawn == 0 || d->respawn == 1, "fall: respawn %d is not 0 or 1", d->respawn);
    FALL_RANGE(d->allow_unstable == 0 || d->allow_unstable == 1, "fall: allow_unstable %d is not 0 or 1",
               d->allow_unstable);
    for (int k = 0; k < 3; ++k)
        FALL_RANGE(finite_in(d->velocity[k], -1000, 1000), "fall: velocity[%d] = %g is outside -1000..1000 m/s", k,
                   d->velocity[k]);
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
