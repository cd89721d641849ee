/* Melt (SPEC section 5, thesis chapter 4): heat in the snow voxels from the
 * sun, the sky, warm objects, the air and conduction; snow at 0 C becomes
 * air and floating clumps fall.
 *
 * One step: rays (sun, sky and object view of every surface voxel), heat
 * (relaxation eq. 10-11 and conduction eq. 12-13), melting, collapse. The
 * default numerics are stable for any dt (docs/melt.md); `explicit_update`
 * selects the thesis's forward-Euler update, refused beyond its limit.
 *
 *   snow_melt_def def = snow_melt_def_default();
 *   snow_melt_preset(&def, "sun");
 *   snow_melt_run(grid, &def, &profile);
 *
 * Units: temperatures in degrees C, times in seconds, lengths in metres
 * unless a field says voxels. */
#ifndef SNOW_MELT_H
#define SNOW_MELT_H

#include <stdint.h>
#include "snow/export.h"
#include "snow/grid.h"
#include "snow/param.h"
#include "snow/progress.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

enum snow_melt_limits {
    SNOW_MELT_STEPS_MAX = 10000000,
    SNOW_MELT_RAYS_MAX = 1024,        /* sky_rays, object_rays */
    SNOW_MELT_SAMPLES_MAX = 4096,     /* samples */
    SNOW_MELT_SUBSTEPS_MAX = 10000000 /* max_substeps */
};

/* The thesis's place and morning (Table 1: 09:00 local solar time,
 * docs/melt.md): 08:44:37 JST at Morioka (39.7 N, 141.15 E) on 2026-01-15,
 * when the sun's hour angle is -45 degrees. */
#define SNOW_SUN_THESIS_START_HOUR (8.0 + 44.0 / 60.0 + 37.0 / 3600.0)
#define SNOW_SUN_THESIS_YEAR 2026
#define SNOW_SUN_THESIS_MONTH 1
#define SNOW_SUN_THESIS_DAY 15
#define SNOW_SUN_THESIS_UTC_OFFSET 9.0
#define SNOW_SUN_THESIS_LATITUDE 39.7
#define SNOW_SUN_THESIS_LONGITUDE 141.15

/* The rows the sun and the melt share: a date in a zone, and a place. */
#define SNOW_SUN_DATE_PARAMS(X) \
    X(INT, year, SNOW_SUN_THESIS_YEAR, CC, -2000, 6000, "", "year of the date in the zone utc_offset (SPA's range)") \
    X(INT, month, SNOW_SUN_THESIS_MONTH, CC, 1, 12, "", "month of the date") \
    X(INT, day, SNOW_SUN_THESIS_DAY, CC, 1, 31, "", "day of the month")
#define SNOW_SUN_PLACE_PARAMS(X) \
    X(DOUBLE, utc_offset, SNOW_SUN_THESIS_UTC_OFFSET, CC, -14, 14, "h", "the zone, hours east of UTC (JST 9, MST -7)") \
    X(DOUBLE, latitude, SNOW_SUN_THESIS_LATITUDE, CC, -90, 90, "deg", "degrees north") \
    X(DOUBLE, longitude, SNOW_SUN_THESIS_LONGITUDE, CC, -180, 180, "deg", "degrees east")
/* Where and when the sun is computed (the inputs of NREL's SPA, Reda and
 * Andreas 2004): a civil date and clock time in a zone, and a place. The
 * day's upper bound is further the length of the month. Rows:
 * X(TYPE, name, default, BOUNDS, lower, upper, unit, help), see snow/param.h. */
#define SNOW_SUN_PARAMS(X) \
    SNOW_SUN_DATE_PARAMS(X) \
    X(DOUBLE, hour, SNOW_SUN_THESIS_START_HOUR, CO, 0, 24, "h", "clock time in the zone") \
    SNOW_SUN_PLACE_PARAMS(X) \
    X(DOUBLE, elevation, 0.0, CC, -1e4, 1e5, "m", "observer above sea level (parallax)") \
    X(DOUBLE, pressure, 1010.0, OC, 0, 5000, "mbar", "air pressure (refraction)") \
    X(DOUBLE, temperature, 10.0, OC, -273, 1000, "C", "air temperature (refraction)") \
    X(DOUBLE, delta_t, NAN, NCC, -8000, 8000, "s", "TT - UT; NaN: estimated from the date") \
    X(BOOL, refraction, true, CC, 0, 1, "", "the apparent (refracted) sun")

typedef struct snow_sun_def {
    SNOW_SUN_PARAMS(SNOW_PARAM_FIELD)
    uint32_t cookie;           /* set by snow_sun_def_default; do not touch */
} snow_sun_def;

/* The sun seen from the def's place. */
typedef struct snow_sun {
    double zenith;             /* topocentric zenith angle, degrees */
    double elevation;          /* 90 - zenith, degrees */
    double azimuth;            /* degrees eastward from north, [0, 360) */
    double direction[3];       /* unit (east, north, up) toward the sun */
    double declination;        /* topocentric, degrees */
    double hour_angle;         /* topocentric local hour angle, degrees, (-180, 180]: 15 per hour of
                                  apparent solar time from noon */
    double julian_day;         /* UT */
} snow_sun;


/* Defaults: Morioka, 2026-01-15 at SNOW_SUN_THESIS_START_HOUR JST, sea level,
 * 1010 mbar, 10 C, delta_t estimated, refraction on. */
SNOW_API snow_sun_def snow_sun_def_default(void);
SNOW_API snow_status snow_sun_def_validate(const snow_sun_def *def);
/* The sun `seconds` after the def's date and time (any sign; dates roll over). */
SNOW_API snow_status snow_sun_position(const snow_sun_def *def, double seconds, snow_sun *out);

/* The melt's parameters; the defaults are the "sun" preset of Table 1 with
 * the constants of docs/melt.md. Rows: X(TYPE, name, default, BOUNDS,
 * lower, upper, unit, help), see snow/param.h. */
#define SNOW_MELT_PARAMS(X) \
    X(INT, steps, 81, CC, 0, SNOW_MELT_STEPS_MAX, "", "steps to run") \
    X(DOUBLE, dt, 360.0, OC, 0, 1e7, "s", "step") \
    SNOW_SUN_DATE_PARAMS(X) \
    X(DOUBLE, start_hour, SNOW_SUN_THESIS_START_HOUR, CO, 0, 24, "h", "clock time at melt clock 0 in that zone (08:44:37 JST is 09:00 solar time at Morioka)") \
    SNOW_SUN_PLACE_PARAMS(X) \
    X(BOOL, refraction, true, CC, 0, 1, "", "the sun's direction includes refraction (1010 mbar, 10 C)") \
    X(INT, sky_rays, 5, CC, 1, SNOW_MELT_RAYS_MAX, "", "n of eq. 8: sky weight n/(n+1) against the sun's 1/(n+1); sky rays with fresh_rays") \
    X(INT, object_rays, 5, CC, 1, SNOW_MELT_RAYS_MAX, "", "m of eq. 9: object rays with fresh_rays (eq. 9 is a mean, so m sets no weight)") \
    X(INT, samples, 64, CC, 1, SNOW_MELT_SAMPLES_MAX, "", "cached stratified hemisphere rays per surface voxel (sky and objects share them)") \
    X(DOUBLE, t_sun, 18.0, CC, -100, 1000, "C", "direct sun temperature T_sun") \
    X(DOUBLE, t_sky, 1.0, CC, -100, 1000, "C", "diffuse sky temperature T_sky") \
    X(DOUBLE, t_ground, 1.0, CC, -100, 1000, "C", "ground temperature where the grid has none") \
    X(DOUBLE, t_object, 2.0, CC, -100, 1000, "C", "object temperature where the grid has none") \
    X(DOUBLE, t_air, 0.0, CC, -100, 1000, "C", "air temperature T_air") \
    X(DOUBLE, t_snow_initial, -20.0, CO, -100, 0, "C", "snow temperature where the grid has none") \
    X(DOUBLE, snow_conductivity, 0.10, OC, 0, 1e4, "W/(m K)", "lambda_v of snow") \
    X(DOUBLE, snow_density, 400.0, OC, 0, 1e5, "kg/m^3", "snow density rho") \
    X(DOUBLE, snow_heat_capacity, 2100.0, OC, 0, 1e7, "J/(kg K)", "snow specific heat c_p") \
    X(DOUBLE, object_conductivity, 0.10, CC, 0, 1e4, "W/(m K)", "lambda of objects") \
    X(DOUBLE, ground_conductivity, 0.10, CC, 0, 1e4, "W/(m K)", "lambda of ground") \
    X(DOUBLE, air_transfer, 0.025, CC, 0, 1e4, "W/(m K)", "h of eq. 11: an air face conducts h*A/d = h*d W/K") \
    X(DOUBLE, nu, 0.01, CC, 0, 1e4, "W/K", "sun/sky coefficient nu of eq. 10, per surface voxel") \
    X(DOUBLE, xi, 0.0025, CC, 0, 1e4, "W/K", "object coefficient xi of eq. 10, per surface voxel") \
    X(DOUBLE, c, 4.0, OC, 0, 1e12, "voxels^2", "distance constant c of eq. 9") \
    X(BOOL, sun, true, CC, 0, 1, "", "direct sun term") \
    X(BOOL, sky, true, CC, 0, 1, "", "diffuse sky term") \
    X(BOOL, objects, true, CC, 0, 1, "", "object and ground term (xi)") \
    X(BOOL, air, true, CC, 0, 1, "", "air exchange (eq. 11)") \
    X(BOOL, collapse, true, CC, 0, 1, "", "floating clumps fall") \
    X(BOOL, explicit_update, false, CC, 0, 1, "", "the thesis's forward Euler (refused beyond its limit)") \
    X(BOOL, fresh_rays, false, CC, 0, 1, "", "new random rays every step, sky_rays and object_rays of them (the thesis); else cached stratified samples") \
    X(BOOL, full_work, false, CC, 0, 1, "", "no shortcuts: every ray recast every step, object rays always, full relabel (same result, for tests)") \
    X(BOOL, latent_heat, false, CC, 0, 1, "", "a voxel melts only after absorbing L*m above 0 C") \
    X(DOUBLE, latent_heat_value, 334000.0, OC, 0, 1e8, "J/kg", "latent heat L") \
    X(INT, max_substeps, 100000, CC, 1, SNOW_MELT_SUBSTEPS_MAX, "", "refuse a dt needing more conduction sub-steps") \
    X(DOUBLE, substep, 60.0, OC, 0, 1e7, "s", "longest sub-step of the default scheme (the conduction limit caps it further)") \
    X(SEED, seed, 1, CC, 0, 0, "", "random rays: keyed by (seed, voxel, ray, step); keep it when resuming")

typedef struct snow_melt_def {
    SNOW_MELT_PARAMS(SNOW_PARAM_FIELD)
    snow_progress progress;    /* called after every step, calling thread only */
    uint32_t cookie;           /* set by snow_melt_def_default; do not touch */
} snow_melt_def;

/* Row `index` (0..snow_melt_param_count() - 1) of the table above. */
SNOW_API int snow_melt_param_count(void);
SNOW_API snow_status snow_melt_param(int index, snow_param_info *info);
SNOW_API int snow_sun_param_count(void);
SNOW_API snow_status snow_sun_param(int index, snow_param_info *info);

/* Where the time went and what happened, summed over the steps of a run. */
typedef struct snow_melt_profile {
    double rays_s;         /* surface detection, sun/sky/object rays, s */
    double conduction_s;   /* relaxation and conduction, s */
    double melting_s;      /* melting and latent heat, s */
    double collapse_s;     /* labelling and drops, s */
    double total_s;        /* whole steps, s */
    int64_t steps;         /* steps taken */
    int64_t substeps;      /* conduction sub-steps taken */
    int64_t rays;          /* rays traced (sun + hemisphere) */
    int64_t initial_snow;  /* snow voxels when the run began */
    int64_t melted;        /* snow voxels melted */
    int64_t lost;          /* snow voxels that fell out through the grid bottom */
    int64_t remaining;     /* snow voxels now */
    int64_t drops;         /* clump drops made */
    int64_t labelled;      /* voxels visited by the labelling */
} snow_melt_profile;

/* Defaults: the "sun" preset of Table 1 with the constants of docs/melt.md. */
SNOW_API snow_melt_def snow_melt_def_default(void);

/* Sets the Table 1 values of preset "sun" (Fig. 12) or "radiation" (Fig. 13):
 * steps, dt, rays and temperatures; other fields are left as they are. */
SNOW_API snow_status snow_melt_preset(snow_melt_def *def, const char *name);
/* The preset names, 0..snow_melt_preset_count() - 1 ("sun", "radiation");
 * NULL outside that range. */
SNOW_API int snow_melt_preset_count(void);
SNOW_API const char *snow_melt_preset_name(int index);

/* Checks every field; the message names the first bad one and its range. */
SNOW_API snow_status snow_melt_def_validate(const snow_melt_def *def);

/* Stability limits of the thesis's explicit update, s, for voxels of edge
 * `voxel_size` m: conduction alone (rho c_p d^2 / (6 lambda_max)) and the
 * whole update (Gershgorin bound with the relaxation terms). */
SNOW_API snow_status snow_melt_explicit_limits(const snow_melt_def *def, double voxel_size,
                                               double *conduction_s, double *update_s);

/* The sun of the melt def at `seconds` on the melt clock: its fields in a
 * snow_sun_def, at sea level, 1010 mbar and 10 C, delta_t estimated. */
SNOW_API snow_status snow_melt_sun(const snow_melt_def *def, double seconds, snow_sun *out);

/* The melt stage's earlier sun, for the history entries it wrote (render):
 * unit vector (east, north, up) at local solar time `hour` of day of the
 * year `day` (Spencer 1971 declination; 0.15-0.29 degrees off SPA). */
SNOW_API snow_status snow_sun_direction(double latitude, int day, double hour, double dir[3]);

/* A melt in progress on `grid` (borrowed: the grid must outlive it). */
typedef struct snow_melt snow_melt;

/* Validates, fills missing temperatures (t_* fields) and resumes the melt
 * clock and state stored in the grid (/melt/clock, /melt/melt_fraction). */
SNOW_API snow_status snow_melt_create(snow_grid *grid, const snow_melt_def *def, snow_melt **out);
/* One step; advances the grid clock by dt. */
SNOW_API snow_status snow_melt_step(snow_melt *melt);
/* Writes the melt state into the grid (before saving a frame). */
SNOW_API snow_status snow_melt_sync(snow_melt *melt);
/* Syncs and appends the history entry (every parameter, seed, wall time). */
SNOW_API snow_status snow_melt_record(snow_melt *melt);
SNOW_API void snow_melt_get_profile(const snow_melt *melt, snow_melt_profile *out);
SNOW_API void snow_melt_free(snow_melt *melt); /* accepts NULL */

/* create + def->steps steps with progress + record + free. `profile` may be NULL. */
SNOW_API snow_status snow_melt_run(snow_grid *grid, const snow_melt_def *def, snow_melt_profile *profile);

#ifdef __cplusplus
}
#endif

#endif
