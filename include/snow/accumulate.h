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

typedef struct snow_accumulate_def {
    double tc;              /* cloud temperature Tc, degrees C, -100..100; default -10 */
    double tg;              /* ground air temperature Tg, degrees C, -100..100; default 0 */
    int64_t particles;      /* particles dropped = time steps, 0..2^31; default 100000 */
    double wind[3];         /* wind (east, north, up) in units of the fall speed, each
                               -10..10, up component <= 0.9 so particles descend; default 0 */
    uint64_t seed;          /* random seed, any value; default 1 */
    int reference;          /* 1: the plain algorithm, 0: the fast path (same grid); default 0 */
    double ts;              /* Ts, highest crystal-forming temperature, degrees C, -100..100; default -5 */
    double td;              /* Td, highest temperature snow reaches the ground unmelted, C, -100..100; default 5 */
    double alpha;           /* alpha of eq. 4, 1/degree C, -10..10; default 0.1 */
    double beta;            /* beta of eq. 6, 1/degree C, -10..10; default 0.2 */
    double ka;              /* Ka, characteristic object length, voxels, 1..65536; default 30 */
    double kb;              /* Kb of eq. 6, voxels, 0 (= the grid's nx) or 1..65536; default 0 */
    double slide_threshold; /* migration stops at |F| <= this, units of |g|, 0..10; default 0.3 */
    double catch_factor;    /* a particle still in motion (moves left, L <= D) is caught only by
                               snow older than catch_factor * A; one that has used up its moves
                               rests against snow older than A (the Tc cut-off at Tg = 0,
                               docs/accumulate.md), 1..100 (1 = one adhesion time for both,
                               the thesis's literal rule); default 2 */
    int shelter_length;     /* lee eddy: a particle with a solid at or above its height within
                               this many columns upwind feels no wind, voxels, 0..1024
                               (0 = off, the thesis); default 16 */
    int landing_fall;       /* a fall (support drop, or off an edge) of at least this many voxels
                               that ends below the particle's last landing is a new landing: its
                               move count L restarts at 0 (docs/accumulate.md), voxels, 0..65536
                               (0 = off: one L throughout, SPEC section 4); default 4 */
    snow_progress progress; /* called from the calling thread; default none */
    uint32_t cookie;        /* set by snow_accumulate_def_default; do not touch */
} snow_accumulate_def;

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
