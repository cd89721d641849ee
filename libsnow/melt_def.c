/* The melt def: defaults (docs/melt.md), the Table 1 presets, validation
 * and the explicit update's stability limits (SPEC section 5). */
#include <math.h>
#include <string.h>

#include "melt_internal.h"
#include "param_internal.h"

#define SNOW_PARAM_STRUCT snow_melt_def
static const snow_param_info melt_params[] = {SNOW_MELT_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(melt, melt_params)
#undef SNOW_PARAM_STRUCT

static const char *const melt_presets[] = {"sun", "radiation"};
SNOW_PRESET_ACCESSORS(melt, melt_presets)

snow_melt_def snow_melt_def_default(void)
{
    snow_melt_def d;
    memset(&d, 0, sizeof d);
    snow_param_table_defaults(melt_params, snow_melt_param_count(), &d);
    d.cookie = SNOW_COOKIE;
    return d;
}

snow_status snow_melt_preset(snow_melt_def *d, const char *name)
{
    char names[64];
    snow_preset_list(melt_presets, snow_melt_preset_count(), names, sizeof names);
    SNOW_CHECK_DEF(d, "snow_melt_def");
    SNOW_RETURN_IF(name == NULL, SNOW_ERR_ARGUMENT, "melt preset name is NULL (allowed: %s)", names);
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
        return snow_fail(SNOW_ERR_ARGUMENT, "unknown melt preset '%s' (allowed: %s)", name, names);
    }
    return SNOW_OK;
}

snow_status snow_melt_def_validate(const snow_melt_def *d)
{
    SNOW_CHECK_DEF(d, "snow_melt_def");
    SNOW_FORWARD(snow_param_table_check(melt_params, snow_melt_param_count(), d, "melt"));
    snow_sun_def sun;
    melt_sun_def(d, &sun);
    return melt_sun_day_check(&sun, "melt");
}

snow_status melt_record_def(const snow_melt_def *d, snow_history_entry *e)
{
    return snow_param_table_record(melt_params, snow_melt_param_count(), d, e);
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
    SNOW_RETURN_IF(!(voxel_size > 0 && voxel_size <= 1e6), SNOW_ERR_ARGUMENT,
                   "melt voxel_size = %g is outside the allowed range (0, 1e6] m", voxel_size);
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
