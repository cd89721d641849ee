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

/* Where and when the sun is computed (the inputs of NREL's SPA, Reda and
 * Andreas 2004): a civil date and clock time in a zone, and a place. */
typedef struct snow_sun_def {
    int year, month, day;      /* date in the zone: year -2000..6000, month 1..12, day 1..days of the month */
    double hour;               /* clock time in the zone, hours, [0, 24) */
    double utc_offset;         /* the zone, hours east of UTC (JST +9, MST -7), [-14, 14] */
    double latitude;           /* degrees north, [-90, 90] */
    double longitude;          /* degrees east, [-180, 180] */
    double elevation;          /* observer above sea level, m, [-1e4, 1e5] (parallax) */
    double pressure;           /* mbar, (0, 5000] (refraction) */
    double temperature;        /* air, C, (-273, 1000] (refraction) */
    double delta_t;            /* TT - UT, s, [-8000, 8000]; NaN (default): estimated from the date */
    int refraction;            /* 1: the apparent (refracted) sun; 0 or 1 */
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

/* The thesis's morning (Table 1: 09:00 local solar time, docs/melt.md):
 * 08:44:37 JST at Morioka (39.7 N, 141.15 E) on 2026-01-15, when the sun's
 * hour angle is -45 degrees. */
#define SNOW_SUN_THESIS_START_HOUR (8.0 + 44.0 / 60.0 + 37.0 / 3600.0)

/* Defaults: Morioka, 2026-01-15 at SNOW_SUN_THESIS_START_HOUR JST, sea level,
 * 1010 mbar, 10 C, delta_t estimated, refraction on. */
SNOW_API snow_sun_def snow_sun_def_default(void);
SNOW_API snow_status snow_sun_def_validate(const snow_sun_def *def);
/* The sun `seconds` after the def's date and time (any sign; dates roll over). */
SNOW_API snow_status snow_sun_position(const snow_sun_def *def, double seconds, snow_sun *out);

typedef struct snow_melt_def {
    int steps;                 /* steps to run, 0..SNOW_MELT_STEPS_MAX */
    double dt;                 /* step, s, (0, 1e7] */
    int year, month, day;      /* date at melt clock 0 in the zone utc_offset (snow_sun_def) */
    double start_hour;         /* clock time at melt clock 0 in that zone, hours, [0, 24) */
    double utc_offset;         /* the zone, hours east of UTC, [-14, 14] */
    double latitude;           /* degrees north, [-90, 90] */
    double longitude;          /* degrees east, [-180, 180] */
    int refraction;            /* 1: the sun's direction includes refraction (1010 mbar, 10 C); 0 or 1 */
    int sky_rays;              /* n of eq. 8: sky weight n/(n+1) against the sun's 1/(n+1),
                                  and the sky sample count with fresh_rays; 1..SNOW_MELT_RAYS_MAX */
    int object_rays;           /* m of eq. 9: object sample count with fresh_rays (eq. 9 is a
                                  mean, so m sets no weight); 1..SNOW_MELT_RAYS_MAX */
    int samples;               /* hemisphere rays per surface voxel of the cached, stratified
                                  estimator (sky and objects share them); 1..SNOW_MELT_SAMPLES_MAX */
    double t_sun;              /* direct sun temperature T_sun, C, [-100, 1000] */
    double t_sky;              /* diffuse sky temperature T_sky, C, [-100, 1000] */
    double t_ground;           /* ground temperature where the grid has none, C, [-100, 1000] */
    double t_object;           /* object temperature where the grid has none, C, [-100, 1000] */
    double t_air;              /* air temperature T_air, C, [-100, 1000] */
    double t_snow_initial;     /* snow temperature where the grid has none, C, [-100, 0) */
    double snow_conductivity;  /* lambda_v of snow, W/(m K), (0, 1e4] */
    double snow_density;       /* rho, kg/m^3, (0, 1e5] */
    double snow_heat_capacity; /* c_p, J/(kg K), (0, 1e7] */
    double object_conductivity; /* lambda of objects, W/(m K), [0, 1e4] */
    double ground_conductivity; /* lambda of ground, W/(m K), [0, 1e4] */
    double air_transfer;       /* h of eq. 11, W/(m K): an air face conducts h*A/d = h*d W/K; [0, 1e4] */
    double nu;                 /* sun/sky coefficient nu of eq. 10, W/K per surface voxel, [0, 1e4] */
    double xi;                 /* object coefficient xi of eq. 10, W/K per surface voxel, [0, 1e4] */
    double c;                  /* distance constant c of eq. 9, voxels^2, (0, 1e12] */
    int sun;                   /* 1: direct sun term on; 0 or 1 */
    int sky;                   /* 1: diffuse sky term on; 0 or 1 */
    int objects;               /* 1: object term (xi) on; 0 or 1 */
    int air;                   /* 1: air exchange (eq. 11) on; 0 or 1 */
    int collapse;              /* 1: floating clumps fall; 0 or 1 */
    int explicit_update;       /* 1: the thesis's forward Euler (refused beyond its limit); 0 or 1 */
    int fresh_rays;            /* 1: new random rays every step, sky_rays and object_rays of them
                                  (the thesis); 0: cached stratified samples; 0 or 1 */
    int full_work;             /* 1: no shortcuts (recast every ray every step, object rays always,
                                  full relabel every step); same result, for tests; 0 or 1 */
    int latent_heat;           /* 1: a voxel melts only after absorbing L*m above 0 C; 0 or 1 */
    double latent_heat_value;  /* L, J/kg, (0, 1e8] */
    int max_substeps;          /* refuse a dt needing more conduction sub-steps, 1..SNOW_MELT_SUBSTEPS_MAX */
    double substep;            /* longest sub-step of the default scheme, s, (0, 1e7]; the conduction
                                  limit caps it further (accuracy: the splitting error) */
    uint64_t seed;             /* random rays: keyed by (seed, voxel, ray, step) */
    snow_progress progress;    /* called after every step, calling thread only */
    uint32_t cookie;           /* set by snow_melt_def_default; do not touch */
} snow_melt_def;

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
