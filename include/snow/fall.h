/* Snowfall (SPEC section 3, thesis ch. 2): flakes falling through a wind
 * field made of a laminar part and 3D Rankine vortices.
 *
 *   snow_fall_def def = snow_fall_def_default();
 *   snow_fall_def_preset(&def, "storm");
 *   def.flakes = 5000;
 *   snow_fall *sim;
 *   snow_fall_create(grid, &def, &sim);      // checks def against the grid
 *   snow_fall_advance(sim, def.steps);       // or a few steps at a time
 *   snow_fall_store(sim, grid);              // /flakes, /landings, /vortices, history
 *   snow_fall_free(sim);
 *
 * or snow_fall_run(grid, &def) for all four. Positions are metres in the
 * scene frame, velocities m/s. Results are bitwise identical for any number
 * of OpenMP threads. */
#ifndef SNOW_FALL_H
#define SNOW_FALL_H

#include <stdint.h>
#include "snow/export.h"
#include "snow/grid.h"
#include "snow/param.h"
#include "snow/progress.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Time integrators for M dv/dt = C (u(x) - v) + f_r + M g, dx/dt = v
 * (docs/fall.md compares them). */
typedef enum snow_fall_integrator {
    SNOW_FALL_EULER = 0,          /* thesis: v += dt f/M, x += dt v_old; order 1, dt <= 2M/C */
    SNOW_FALL_SEMI_IMPLICIT = 1,  /* drag implicit, x += dt v_new; order 1, any dt */
    SNOW_FALL_EXPONENTIAL = 2,    /* exact for u frozen over the step; any dt */
    SNOW_FALL_RK4 = 3,            /* classical Runge-Kutta; order 4, dt <= 2.785 M/C */
    SNOW_FALL_INTEGRATOR_COUNT = 4
} snow_fall_integrator;

/* Laminar wind height profiles. */
typedef enum snow_fall_profile {
    SNOW_FALL_PROFILE_UNIFORM = 0,  /* the same wind everywhere */
    SNOW_FALL_PROFILE_LOG = 1       /* horizontal wind * ln(h/z0) / ln(h_ref/z0), 0 below z0 */
} snow_fall_profile;

/* What a flake is doing (the /flakes/landed array stores state == LANDED). */
typedef enum snow_flake_state {
    SNOW_FLAKE_FALLING = 0,
    SNOW_FLAKE_LANDED = 1,   /* stopped in contact with a solid voxel */
    SNOW_FLAKE_LOST = 2      /* left the grid through a face */
} snow_flake_state;

enum snow_fall_limits {
    SNOW_FALL_FLAKES_MAX = 100000000,   /* flakes per simulation */
    SNOW_FALL_VORTICES_MAX = 100000,    /* target vortex population */
    /* Mean number of newborn vortex windows over a point of the grid box
     * (vortices x min(1, mean window volume / box volume)): each vortex is moved by
     * all whose window reaches it, so a step costs about vortices x this;
     * a denser population is refused (docs/fall.md, "Cost"). */
    SNOW_FALL_OVERLAP_MAX = 1000,
    SNOW_FALL_FIXED_MAX = 10000         /* fixed vortices */
};

/* One Rankine vortex (SPEC 3.1). */
typedef struct snow_vortex {
    double centre[3];   /* m, scene frame */
    double axis[3];     /* unit vector (normalised on input; must not be zero) */
    double radius;      /* core radius R, m, > 0 */
    double omega;       /* signed angular speed, rad/s (right-handed about axis) */
    int fixed;          /* 1: never grows, decays, dies or moves */
} snow_vortex;

/* Called by snow_fall_advance from the calling thread after every step;
 * positions and states are the simulation's (borrowed for the call). A
 * non-zero return stops the run with SNOW_ERR_STATE. */
typedef int (*snow_fall_step_fn)(void *user, int64_t step, int64_t flakes,
                                 const double *position, const uint8_t *state);

/* The fall's parameters (SPEC 3; defaults: 2000 flakes, 400 steps of
 * 0.01 s, exponential integrator, M = 3e-6 kg, C = 3e-5 kg/s: terminal
 * speed 0.98 m/s; the random force's stationary velocity noise
 * sigma / sqrt(2 M C) = 0.037 m/s). Further checks between fields:
 * reference_height > roughness, radius_max >= radius_min, speed_max >=
 * speed_min, decay > growth, death_speed < speed_min, start inside the grid
 * when use_start, and the vortex overlap and stability limits (docs/fall.md).
 * CHOICE value i is the i-th name: snow_fall_integrator, snow_fall_profile.
 * Rows: X(TYPE, name, default, BOUNDS, lower, upper, unit, help), see snow/param.h. */
#define SNOW_FALL_PARAMS(X) \
    X(INT, flakes, 2000, CC, 1, SNOW_FALL_FLAKES_MAX, "", "number of flakes") \
    X(INT, steps, 400, CC, 0, 2147483647, "", "steps snow_fall_run takes") \
    X(DOUBLE, dt, 0.01, OC, 0, 1e4, "s", "time step") \
    X(CHOICE, integrator, SNOW_FALL_EXPONENTIAL, CC, 0, SNOW_FALL_INTEGRATOR_COUNT - 1, "euler|semi-implicit|exponential|rk4", "time integrator (docs/fall.md compares them)") \
    X(SEED, seed, 1, CC, 0, 0, "", "keys every random number (flakes, forces, vortices)") \
    X(DOUBLE, mass, 3e-6, CC, 1e-15, 1e3, "kg", "flake mass M") \
    X(DOUBLE, drag, 3e-5, CC, 1e-15, 1e3, "kg/s", "drag coefficient C (terminal speed M g / C)") \
    X(DOUBLE, gravity, 9.81, CC, 0, 1e3, "m/s^2", "|g|, along -z") \
    X(DOUBLE, random_force, 5e-7, CC, 0, 1e3, "N s^0.5", "sigma: the per-step random force has std sigma/sqrt(dt)") \
    X(VEC3, wind, (0.0, 0.0, 0.0), CC, -1000, 1000, "m/s", "laminar wind") \
    X(CHOICE, wind_profile, SNOW_FALL_PROFILE_UNIFORM, CC, 0, 1, "uniform|log", "height profile of the horizontal wind: the same everywhere, or scaled by ln(h/z0) / ln(h_ref/z0)") \
    X(DOUBLE, roughness, 0.01, CC, 1e-9, 1e3, "m", "log profile roughness length z0") \
    X(DOUBLE, reference_height, 1.0, OC, 1e-9, 1e6, "m", "log profile: height above the grid bottom where the wind is `wind` (> roughness)") \
    X(INT, vortices, 16, CC, 0, SNOW_FALL_VORTICES_MAX, "", "target population of free vortices (0: laminar only)") \
    X(DOUBLE, radius_min, 0.08, CC, 1e-6, 1e4, "m", "core radius of a new vortex, least") \
    X(DOUBLE, radius_max, 0.25, CC, 1e-6, 1e4, "m", "core radius of a new vortex, most (>= radius_min)") \
    X(DOUBLE, speed_min, 0.5, CC, 1e-9, 1e3, "m/s", "peak speed |omega| R of a new vortex, least") \
    X(DOUBLE, speed_max, 1.5, CC, 1e-9, 1e3, "m/s", "peak speed of a new vortex, most (>= speed_min)") \
    X(DOUBLE, window, 2.5, CC, 1.5, 10, "core radii", "k_cut: a vortex acts within k_cut R of its centre") \
    X(DOUBLE, decay, 0.5, OC, 0, 1e3, "1/s", "|omega| decays as exp(-decay t) (> growth, so vortices die)") \
    X(DOUBLE, growth, 0.1, CC, 0, 1e3, "1/s", "R grows as exp(growth t)") \
    X(DOUBLE, death_speed, 0.1, CO, 0, 1e3, "m/s", "a vortex dies when |omega| R drops below this (< speed_min)") \
    X(BOOL, use_start, false, CC, 0, 1, "", "every flake starts (and respawns) at `start`") \
    X(VEC3, start, (0.0, 0.0, 0.0), CC, -1e6, 1e6, "m", "where every flake starts with use_start (scene frame, inside the grid)") \
    X(BOOL, use_velocity, false, CC, 0, 1, "", "flakes start with `velocity`; else the local wind plus terminal fall") \
    X(VEC3, velocity, (0.0, 0.0, 0.0), CC, -1000, 1000, "m/s", "the start velocity with use_velocity") \
    X(BOOL, respawn, true, CC, 0, 1, "", "landed and lost flakes restart the next step, through the top (or by inflow in a horizontal wind)") \
    X(BOOL, allow_unstable, false, CC, 0, 1, "", "run euler/rk4 beyond their stability limit anyway")

typedef struct snow_fall_def {
    SNOW_FALL_PARAMS(SNOW_PARAM_FIELD)
    const snow_vortex *fixed; /* fixed vortices (copied by create; may be NULL if fixed_count is 0) */
    int fixed_count;        /* 0..SNOW_FALL_FIXED_MAX */
    snow_fall_step_fn on_step; /* NULL: no per-step callback */
    void *on_step_user;     /* passed back to on_step */
    snow_progress progress; /* reports steps done of the run */
    uint32_t cookie;        /* set by snow_fall_def_default; do not touch */
} snow_fall_def;

/* Row `index` (0..snow_fall_param_count() - 1) of the table above. */
SNOW_API int snow_fall_param_count(void);
SNOW_API snow_status snow_fall_param(int index, snow_param_info *info);

typedef struct snow_fall snow_fall;

/* The table's defaults: no laminar wind, 16 vortices of R 0.08..0.25 m and
 * peak speed 0.5..1.5 m/s, respawn on; no fixed vortices, no callbacks. */
SNOW_API snow_fall_def snow_fall_def_default(void);
/* Every check that needs no grid: the table's bounds, the checks between
 * fields above and the fixed vortices. snow_fall_create adds the grid's. */
SNOW_API snow_status snow_fall_def_validate(const snow_fall_def *def);

/* Overwrites the wind, vortex and noise fields of `def` with a named preset:
 * "calm" (thesis Fig. 3: flakes fall nearly straight) or "storm" (Fig. 4:
 * strong turbulence, flakes swirl). Counts, steps, dt and seed are kept. */
SNOW_API snow_status snow_fall_def_preset(snow_fall_def *def, const char *name);
SNOW_API int snow_fall_preset_count(void);
SNOW_API const char *snow_fall_preset_name(int index);

SNOW_API const char *snow_fall_integrator_name(int integrator);  /* "euler", ...; NULL if unknown */
SNOW_API int snow_fall_integrator_parse(const char *name);     /* -1 if unknown */

/* Largest stable dt of an explicit integrator for this mass and drag, s
 * (2M/C for Euler, 2.785M/C for RK4); 0 for the unconditionally stable ones. */
SNOW_API double snow_fall_stability_limit(int integrator, double mass, double drag);

/* Validates `def` against `grid` (which is only read) and makes a simulation
 * with flakes spread over the grid's free air (or at `start`) and the vortex
 * population at its target. SNOW_ERR_UNSTABLE if dt breaks the chosen
 * integrator's stability limit and allow_unstable is 0. */
SNOW_API snow_status snow_fall_create(const snow_grid *grid, const snow_fall_def *def, snow_fall **out);
SNOW_API void snow_fall_free(snow_fall *sim); /* accepts NULL */

/* Takes `steps` steps (>= 0): field update, then every flake. */
SNOW_API snow_status snow_fall_advance(snow_fall *sim, int64_t steps);

SNOW_API int64_t snow_fall_step_count(const snow_fall *sim);    /* steps taken */
SNOW_API double snow_fall_time(const snow_fall *sim);           /* s simulated */
SNOW_API int64_t snow_fall_flake_count(const snow_fall *sim);
/* Borrowed [flakes][3] arrays and [flakes] states, valid until the next
 * advance or free. Landed flakes sit where they stopped, velocity 0. */
SNOW_API const double *snow_fall_positions(const snow_fall *sim);
SNOW_API const double *snow_fall_velocities(const snow_fall *sim);
SNOW_API const uint8_t *snow_fall_states(const snow_fall *sim);
/* Landings so far, in (step, flake) order: where each flake stopped and
 * where it had been spawned, [count][3] m, and the step. Borrowed. */
SNOW_API int64_t snow_fall_landing_count(const snow_fall *sim);
SNOW_API const double *snow_fall_landing_positions(const snow_fall *sim);
SNOW_API const double *snow_fall_landing_spawns(const snow_fall *sim);
SNOW_API const int64_t *snow_fall_landing_steps(const snow_fall *sim);
SNOW_API int64_t snow_fall_lost_count(const snow_fall *sim);    /* flakes that left the grid */

/* What tells calm from storm: the variance of the falling flakes'
 * horizontal velocity about its mean, m^2/s^2, and the rms horizontal drift
 * from spawn to landing over the landings so far, m (0 without landings). */
SNOW_API void snow_fall_summary(const snow_fall *sim, double *velocity_variance, double *drift_rms);

/* The vortices now alive (fixed ones first); copies up to `capacity`,
 * returns how many there are. */
SNOW_API int snow_fall_vortices(const snow_fall *sim, snow_vortex *out, int capacity);
/* Air velocity u(p) at the current field state, m/s. */
SNOW_API void snow_fall_wind(const snow_fall *sim, const double p[3], double u[3]);

/* Writes the state into `grid` (the grid it was made from, or one of the
 * same shape): /flakes/position, /flakes/velocity (f32 [n,3]),
 * /flakes/landed (u8 [n], 1 = landed), /landings/position, /landings/spawn
 * (f32 [m,3]), /landings/step (i64 [m]), /vortices/centre, /vortices/axis
 * (f64 [k,3]), /vortices/radius, /vortices/omega (f64 [k]),
 * /vortices/fixed (u8 [k]); a "fall" history entry with every parameter;
 * and advances the grid clock by the simulated time and steps.
 * `wall_time_s` is recorded as given. */
SNOW_API snow_status snow_fall_store(const snow_fall *sim, snow_grid *grid, double wall_time_s);

/* create + advance(def->steps) + store + free. */
SNOW_API snow_status snow_fall_run(snow_grid *grid, const snow_fall_def *def);

#ifdef __cplusplus
}
#endif

#endif
