/* Accumulation (SPEC section 4, thesis ch. 3): virtual snow particles with
 * virtual temperatures. One particle per time step falls, slides over the
 * surface and sticks; the cloud temperature Tc sets how far it may slide
 * (D, eq. 4) and the ground temperature Tg how soon laid snow grows sticky
 * (A, eq. 6). The particles run in order (each sees the snow of all before
 * it); every random number comes from Philox keyed by (seed, step), so a
 * run is a pure function of the scene and the def. docs/accumulate.md. */
#ifndef SNOW_ACCUMULATE_H
#define SNOW_ACCUMULATE_H

#include <stdint.h>
#include "snow/export.h"
#include "snow/grid.h"
#include "snow/param.h"
#include "snow/progress.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Ranges used both to validate and in the messages. */
enum snow_accumulate_limits {
    SNOW_ACCUMULATE_TEMP_MIN = -100,     /* tc, tg, ts, td, degrees C */
    SNOW_ACCUMULATE_TEMP_MAX = 100,
    SNOW_ACCUMULATE_WIND_MAX = 10,       /* |wind component|, units of the fall speed */
    SNOW_ACCUMULATE_K_MAX = 65536,       /* ka, kb, voxels */
    SNOW_ACCUMULATE_SHELTER_MAX = 1024,  /* shelter_length, voxels */
    SNOW_ACCUMULATE_CATCH_MAX = 100      /* catch_factor */
};

/* The accumulation's parameters (thesis section 3.5 for ts, td, alpha,
 * beta, ka). Further checks: kb is 0 or at least 1; the wind's up component
 * is at most 0.9 (particles descend); D, A and catch_factor * A are finite
 * for the grid. Rows: X(TYPE, name, default, BOUNDS, lower, upper, unit,
 * help), see snow/param.h. */
#define SNOW_ACCUMULATE_PARAMS(X) \
    X(DOUBLE, tc, -10.0, CC, SNOW_ACCUMULATE_TEMP_MIN, SNOW_ACCUMULATE_TEMP_MAX, "C", "cloud temperature Tc (sets the migration limit D, eq. 4)") \
    X(DOUBLE, tg, 0.0, CC, SNOW_ACCUMULATE_TEMP_MIN, SNOW_ACCUMULATE_TEMP_MAX, "C", "ground air temperature Tg (sets the adhesion time A, eq. 6)") \
    X(INT64, particles, 100000, CC, 0, 2147483647, "", "particles dropped, one per time step") \
    X(VEC3, wind, (0.0, 0.0, 0.0), CC, -SNOW_ACCUMULATE_WIND_MAX, SNOW_ACCUMULATE_WIND_MAX, "fall speeds", "wind (east, north, up); up at most 0.9 so particles descend") \
    X(SEED, seed, 1, CC, 0, 0, "", "random seed: Philox keyed by (seed, step)") \
    X(BOOL, reference, false, CC, 0, 1, "", "the plain algorithm instead of the fast path (same grid, slower)") \
    X(DOUBLE, ts, -5.0, CC, SNOW_ACCUMULATE_TEMP_MIN, SNOW_ACCUMULATE_TEMP_MAX, "C", "Ts, highest crystal-forming temperature (eq. 4)") \
    X(DOUBLE, td, 5.0, CC, SNOW_ACCUMULATE_TEMP_MIN, SNOW_ACCUMULATE_TEMP_MAX, "C", "Td, highest temperature snow reaches the ground unmelted (eq. 6)") \
    X(DOUBLE, alpha, 0.1, CC, -10, 10, "1/C", "alpha of eq. 4") \
    X(DOUBLE, beta, 0.2, CC, -10, 10, "1/C", "beta of eq. 6") \
    X(DOUBLE, ka, 30.0, CC, 1, SNOW_ACCUMULATE_K_MAX, "voxels", "Ka, the object's characteristic length (eq. 4)") \
    X(DOUBLE, kb, 0.0, CC, 0, SNOW_ACCUMULATE_K_MAX, "voxels", "Kb of eq. 6: 0 (the grid's nx) or at least 1") \
    X(DOUBLE, slide_threshold, 0.3, CC, 0, 10, "|g|", "migration stops at a force |F| <= this") \
    X(DOUBLE, catch_factor, 2.0, CC, 1, SNOW_ACCUMULATE_CATCH_MAX, "A", "a moving particle is caught only by snow older than catch_factor * A, one out of moves by snow older than A (1: the thesis's single A)") \
    X(INT, shelter_length, 16, CC, 0, SNOW_ACCUMULATE_SHELTER_MAX, "voxels", "lee eddy: no wind on a particle with a solid at or above it this close upwind (0: off, the thesis)") \
    X(INT, landing_fall, 4, CC, 0, SNOW_ACCUMULATE_K_MAX, "voxels", "a fall this long ending below the last landing is a new landing: moves restart (0: off, SPEC 4)")

typedef struct snow_accumulate_def {
    SNOW_ACCUMULATE_PARAMS(SNOW_PARAM_FIELD)
    snow_progress progress; /* called from the calling thread; default none */
    uint32_t cookie;        /* set by snow_accumulate_def_default; do not touch */
} snow_accumulate_def;

/* Row `index` (0..snow_accumulate_param_count() - 1) of the table above. */
SNOW_API int snow_accumulate_param_count(void);
SNOW_API snow_status snow_accumulate_param(int index, snow_param_info *info);

/* What a run did. */
typedef struct snow_accumulate_result {
    int64_t deposited;        /* particles that became SNOW voxels */
    int64_t lost;             /* particles that left the grid (or spawned inside a solid) */
    double migration_limit;   /* D, voxel moves */
    double adhesion_time;     /* A, time steps */
    double catch_time;        /* catch_factor * A: the age of snow that catches a moving particle */
    int64_t first_step;       /* step of the first particle */
    int64_t last_step;        /* step of the last particle (= the grid's step afterwards) */
} snow_accumulate_result;

SNOW_API snow_accumulate_def snow_accumulate_def_default(void);
/* Every check that needs no grid (the table and the checks above but D, A). */
SNOW_API snow_status snow_accumulate_def_validate(const snow_accumulate_def *def);

/* D = (0.133 Ka)^(alpha (Ts - Tc)), eq. 4, in voxel moves. */
SNOW_API double snow_accumulate_migration_limit(const snow_accumulate_def *def);

/* A = Kb^2 3^(beta (Td - Tg)), eq. 6, in time steps; Kb = 0 means `nx`. */
SNOW_API double snow_accumulate_adhesion_time(const snow_accumulate_def *def, int nx);

/* Drops def->particles particles into `grid`, in place, on top of whatever
 * snow it holds. Particle i runs at step t = grid step + 1 + i and a voxel it
 * lays gets deposit_step = t (the array is added if absent); the grid's step
 * advances to the last t; a history entry "accumulate" records every
 * parameter, the seed, particles_deposited, particles_lost and wall_time_s.
 * `result` may be NULL. SNOW_ERR_LIMIT if the steps would pass 2^32 - 2. */
SNOW_API snow_status snow_accumulate(snow_grid *grid, const snow_accumulate_def *def,
                                     snow_accumulate_result *result);

#ifdef __cplusplus
}
#endif

#endif
