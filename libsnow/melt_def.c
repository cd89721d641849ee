/* The melt def: defaults (docs/melt.md), the Table 1 presets, validation
 * and the explicit update's stability limits (SPEC section 5). */
#include <math.h>
#include <string.h>

#include "melt_internal.h"

snow_melt_def snow_melt_def_default(void)
{
    snow_melt_def d;
    memset(&d, 0, sizeof d);
    /* The thesis's place and morning: Morioka, mid-January, 09:00 local
     * solar time (Table 1) as a clock time (docs/melt.md). */
    snow_sun_def sun = snow_sun_def_default();
    d.year = sun.year;
    d.month = sun.month;
    d.day = sun.day;
    d.start_hour = sun.hour;
    d.utc_offset = sun.utc_offset;
    d.latitude = sun.latitude;
    d.longitude = sun.longitude;
    d.refraction = sun.refraction;
    d.samples = 64;
    d.snow_conductivity = 0.10;
    d.snow_density = 400.0;
    d.snow_heat_capacity = 2100.0;
    d.object_conductivity = 0.10;
    d.ground_conductivity = 0.10;
    d.air_transfer = 0.025;  /* h d = 5e-4 W/K per air face at d = 0.02 m */
    d.nu = 0.01;
    d.xi = 0.0025;
    d.c = 4.0;
    d.sun = d.sky = d.objects = d.air = d.collapse = 1;
    d.latent_heat_value = 334000.0;
    d.max_substeps = 100000;
    d.substep = 60.0;
    d.seed = 1;
    d.cookie = SNOW_COOKIE;
    snow_melt_preset(&d, "sun");
    return d;
}

snow_status snow_melt_preset(snow_melt_def *d, const char *name)
{
    SNOW_CHECK_DEF(d, "snow_melt_def");
    SNOW_RETURN_IF(name == NULL, SNOW_ERR_ARGUMENT, "melt preset name is NULL (allowed: sun, radiation)");
    /* Thesis Table 1; both start at 09:00 and have 1 C sky, 1 C ground, 0 C air. */
    d->start_hour = SNOW_SUN_THESIS_START_HOUR; /* 09:00 local solar time at the default place and date */
    d->t_sky = 1.0;
    d->t_ground = 1.0;
    d->t_air = 0.0;
    d->t_snow_initial = -20.0;
    d->sky_rays = 5;
    if (strcmp(name, "sun") == 0) {
        d->steps = 81;
        d->dt = 360.0;
        d->object_rays = 5;
        d->t_sun = 18.0;
        d->t_object = 2.0;
    } else if (strcmp(name, "radiation") == 0) {
        d->steps = 41;
        d->dt = 600.0;
        d->object_rays = 10;
        d->t_sun = 10.0;
        d->t_object = 50.0;
    } else {
        return snow_fail(SNOW_ERR_ARGUMENT, "unknown melt preset '%s' (allowed: sun, radiation)", name);
    }
    return SNOW_OK;
}

static snow_status range(double v, double lo, double hi, int lo_open, int hi_open, const char *name)
{
    int ok = snow_is_finite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    SNOW_RETURN_IF(!ok, SNOW_ERR_ARGUMENT, "melt %s = %g is outside the allowed range %s%g, %g%s", name, v,
                   lo_open ? "(" : "[", lo, hi, hi_open ? ")" : "]");
    return SNOW_OK;
}

static snow_status irange(long long v, long long lo, long long hi, const char *name)
{
    SNOW_RETURN_IF(v < lo || v > hi, SNOW_ERR_ARGUMENT, "melt %s = %lld is outside the allowed range %lld..%lld",
                   name, v, lo, hi);
    return SNOW_OK;
}

snow_status snow_melt_def_validate(const snow_melt_def *d)
{
    SNOW_CHECK_DEF(d, "snow_melt_def");
    SNOW_FORWARD(irange(d->steps, 0, SNOW_MELT_STEPS_MAX, "steps"));
    SNOW_FORWARD(range(d->dt, 0, 1e7, 1, 0, "dt (s)"));
    snow_sun_def sun;
    melt_sun_def(d, &sun);
    SNOW_FORWARD(melt_sun_validate(&sun, "melt", "start_hour")); /* date, time, zone, place */
    SNOW_FORWARD(irange(d->sky_rays, 1, SNOW_MELT_RAYS_MAX, "sky_rays"));
    SNOW_FORWARD(irange(d->object_rays, 1, SNOW_MELT_RAYS_MAX, "object_rays"));
    SNOW_FORWARD(irange(d->samples, 1, SNOW_MELT_SAMPLES_MAX, "samples"));
    SNOW_FORWARD(range(d->t_sun, -100, 1000, 0, 0, "t_sun (C)"));
    SNOW_FORWARD(range(d->t_sky, -100, 1000, 0, 0, "t_sky (C)"));
    SNOW_FORWARD(range(d->t_ground, -100, 1000, 0, 0, "t_ground (C)"));
    SNOW_FORWARD(range(d->t_object, -100, 1000, 0, 0, "t_object (C)"));
    SNOW_FORWARD(range(d->t_air, -100, 1000, 0, 0, "t_air (C)"));
    SNOW_FORWARD(range(d->t_snow_initial, -100, 0, 0, 1, "t_snow_initial (C)"));
    SNOW_FORWARD(range(d->snow_conductivity, 0, 1e4, 1, 0, "snow_conductivity (W/(m K))"));
    SNOW_FORWARD(range(d->snow_density, 0, 1e5, 1, 0, "snow_density (kg/m^3)"));
    SNOW_FORWARD(range(d->snow_heat_capacity, 0, 1e7, 1, 0, "snow_heat_capacity (J/(kg K))"));
    SNOW_FORWARD(range(d->object_conductivity, 0, 1e4, 0, 0, "object_conductivity (W/(m K))"));
    SNOW_FORWARD(range(d->ground_conductivity, 0, 1e4, 0, 0, "ground_conductivity (W/(m K))"));
    SNOW_FORWARD(range(d->air_transfer, 0, 1e4, 0, 0, "air_transfer (W/(m K))"));
    SNOW_FORWARD(range(d->nu, 0, 1e4, 0, 0, "nu (W/K)"));
    SNOW_FORWARD(range(d->xi, 0, 1e4, 0, 0, "xi (W/K)"));
    SNOW_FORWARD(range(d->c, 0, 1e12, 1, 0, "c (voxels^2)"));
    SNOW_FORWARD(irange(d->sun, 0, 1, "sun"));
    SNOW_FORWARD(irange(d->sky, 0, 1, "sky"));
    SNOW_FORWARD(irange(d->objects, 0, 1, "objects"));
    SNOW_FORWARD(irange(d->air, 0, 1, "air"));
    SNOW_FORWARD(irange(d->collapse, 0, 1, "collapse"));
    SNOW_FORWARD(irange(d->explicit_update, 0, 1, "explicit_update"));
    SNOW_FORWARD(irange(d->fresh_rays, 0, 1, "fresh_rays"));
    SNOW_FORWARD(irange(d->full_work, 0, 1, "full_work"));
    SNOW_FORWARD(irange(d->latent_heat, 0, 1, "latent_heat"));
    SNOW_FORWARD(range(d->latent_heat_value, 0, 1e8, 1, 0, "latent_heat_value (J/kg)"));
    SNOW_FORWARD(irange(d->max_substeps, 1, SNOW_MELT_SUBSTEPS_MAX, "max_substeps"));
    SNOW_FORWARD(range(d->substep, 0, 1e7, 1, 0, "substep (s)"));
    return SNOW_OK;
}

/* The sun's inputs from the melt def's fields. */
void melt_sun_def(const snow_melt_def *d, snow_sun_def *sun)
{
    *sun = snow_sun_def_default();
    sun->year = d->year;
    sun->month = d->month;
    sun->day = d->day;
    sun->hour = d->start_hour;
    sun->utc_offset = d->utc_offset;
    sun->latitude = d->latitude;
    sun->longitude = d->longitude;
    sun->refraction = d->refraction;
}

snow_status snow_melt_sun(const snow_melt_def *d, double seconds, snow_sun *out)
{
    SNOW_FORWARD(snow_melt_def_validate(d));
    snow_sun_def sun;
    melt_sun_def(d, &sun);
    return snow_sun_position(&sun, seconds, out);
}

snow_status snow_melt_explicit_limits(const snow_melt_def *d, double voxel_size, double *conduction_s,
                                      double *update_s)
{
    SNOW_FORWARD(snow_melt_def_validate(d));
    SNOW_FORWARD(range(voxel_size, 0, 1e6, 1, 0, "voxel_size (m)"));
    double cap = d->snow_heat_capacity * d->snow_density * voxel_size * voxel_size * voxel_size;
    /* Conductance of a face, eq. 12: lambda_vk A/d with the mean conductivity. */
    double lam = d->snow_conductivity;
    double lo = 0.5 * (d->snow_conductivity + d->object_conductivity);
    double lg = 0.5 * (d->snow_conductivity + d->ground_conductivity);
    if (lo > lam) lam = lo;
    if (lg > lam) lam = lg;
    double g = lam * voxel_size / cap;
    double relax = ((d->sun || d->sky) ? d->nu : 0.0) + (d->objects ? d->xi : 0.0);
    double h = d->air ? d->air_transfer * voxel_size : 0.0;
    /* A voxel with b air faces has 6 - b conducting faces. Forward Euler on
     * dT/dt = A T is stable when dt <= 2 / rho(A); Gershgorin bounds rho(A) by
     * max over rows of 2 * conduction + relaxation. */
    double worst = 0.0;
    for (int b = 0; b <= 6; ++b) {
        double kc = (6 - b) * g;
        double kr = b > 0 ? (relax + b * h) / cap : 0.0;
        if (2 * kc + kr > worst) worst = 2 * kc + kr;
    }
    if (conduction_s) *conduction_s = g > 0 ? 1.0 / (6.0 * g) : INFINITY;
    if (update_s) *update_s = worst > 0 ? 2.0 / worst : INFINITY;
    return SNOW_OK;
}
