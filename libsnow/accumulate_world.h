/* Private to the accumulation stage: the state one run works on and the
 * queries the particle rules ask of it (SPEC section 4).
 *
 * Every query has a plain form (look at the voxels) and a fast form (look
 * at structures kept up to date as snow is laid); both return the same
 * answer, so the particle code, written once against these queries, lays
 * exactly the same voxels on both paths. */
#ifndef SNOW_ACCUMULATE_WORLD_H
#define SNOW_ACCUMULATE_WORLD_H

#include <stddef.h>
#include <stdint.h>

#include "internal.h"
#include "snow/accumulate.h"

/* Spare entries after the per-voxel tables: 4-wide row words starting one
 * voxel left of the last voxel stay in bounds. */
#define ACC_TABLE_PAD 4

/* `near` of a voxel with no solid neighbour / with solid neighbours but no
 * snow; no solid in a column (height). */
#define ACC_NEAR_NONE 0u
#define ACC_NEAR_SOLID 1u
#define ACC_NO_HEIGHT (-1)

/* The 26 neighbour offsets in a fixed order, z slowest (the first 9 are the
 * layer below; ties in a move choice go to the first), with the unit vector
 * o/|o| and the 3D Sobel weights: along each axis the central difference
 * (-1, 0, 1), across it the smoothing (1, 2, 1). */
typedef struct acc_offset {
    int dx, dy, dz;
    double unit[3];
    int sobel[3];
} acc_offset;
extern const acc_offset ACC_NEIGHBOURS[26];

/* The migration decision for one integer Sobel gradient (each component in
 * -ACC_GRAD_MAX..ACC_GRAD_MAX) with or without the wind (lee): whether |F|
 * exceeds the threshold, whether the wind alone does, and the 26 moves with
 * F . o/|o| > ACC_MIN_SCORE ordered by that score (descending, ties by
 * index). Without wind, or with a fixed wind, F depends on nothing else, so
 * the fast path computes each plan once (on first use) and then takes the
 * first free admissible move of the list: the move best_move() would pick. */
enum { ACC_GRAD_MAX = 16, ACC_GRAD_SPAN = 2 * ACC_GRAD_MAX + 1,
       ACC_PLANS = 2 * ACC_GRAD_SPAN * ACC_GRAD_SPAN * ACC_GRAD_SPAN,
       /* Plans kept: the index is 16-bit (half the cache footprint of 32);
        * past this many a plan is recomputed in a scratch slot each time. */
       ACC_PLANS_KEPT = UINT16_MAX };
typedef struct acc_plan {
    uint8_t above;       /* |F| > slide threshold */
    uint8_t wind_drives; /* the wind's tangential part alone exceeds it */
    uint8_t n;           /* moves in `order` */
    uint8_t order[26];
} acc_plan;

typedef struct acc_world {
    int nx, ny, nz;
    size_t sy, sz;             /* strides of y and z in the [z][y][x] layout */
    ptrdiff_t offset[26];      /* linear index step to each of ACC_NEIGHBOURS */
    ptrdiff_t row_offset[9];   /* linear index step to the 9 rows (dz, dy) of the 3x3x3 block */
    uint8_t *mat;              /* the grid's material, borrowed */
    uint32_t *dep;             /* the grid's deposit_step, borrowed */
    double migration_limit;    /* D */
    double adhesion_time;      /* A: snow older than this holds a particle that has used up its moves */
    double catch_time;         /* catch_factor * A: snow older than this catches one still moving */
    int64_t adhesion_steps;    /* floor(A), floor(catch_factor * A): t - t0 > age is t - t0 > floor(age) */
    int64_t catch_steps;       /* for whole steps, an integer compare on the hot path */
    double threshold;          /* slide threshold, |g| units */
    int landing_fall;          /* a fall of this many voxels (0: none) below the last landing restarts L */
    double wind[3];            /* wind force, |g| units */
    double fall[3];            /* fall direction per line step: (wind + g) / max component */
    int straight_down;         /* fall == (0, 0, -1): columns can be jumped */
    int shelter_length;        /* S: columns upwind that shelter (0: none) */
    double upwind[2];          /* horizontal wind / its largest component: one column per step */
    uint64_t seed;
    int fast;
    /* Fast path only (NULL on the plain path). */
    uint32_t *near;            /* per voxel, over its in-grid 26-neighbours: ACC_NEAR_NONE (0) no solid
                                  (zero-filled pages stay untouched), ACC_NEAR_SOLID (1) solids but no
                                  snow, else UINT32_MAX - the earliest deposit step of the snow (at least
                                  1: snow of step UINT32_MAX - 1 or later, which no run reaches, reads
                                  as a plain solid; t - t0 > age is false for it as for a solid) */
    int32_t *height;           /* [y][x] highest solid z of each column, ACC_NO_HEIGHT if none */
    int32_t *height3;          /* [y][x] max of height over the 3x3 columns around */
    int32_t height_max;        /* max of height over the grid */
    int32_t *shelter;          /* [y][x] max of height over the S columns upwind (if S > 0) */
    uint16_t *plan_index;      /* [lee][gx][gy][gz] 1 + the plan's place in `plans`, 0 = not computed */
    acc_plan *plans;           /* the plans met so far, in order of first use (a few hundred: they stay
                                  in cache, where a table by gradient would be 2 MB); one more at the
                                  end is the scratch slot */
    int32_t plan_count;
} acc_world;

/* Fills `w` for `grid` (which must hold deposit steps) from `def`; no tables yet. */
void acc_world_init(acc_world *w, snow_grid *grid, const snow_accumulate_def *def);

/* Builds the fast structures (w->fast) from the voxels; frees them. */
snow_status acc_world_prepare(acc_world *w);
void acc_world_release(acc_world *w);

static inline size_t acc_at(const acc_world *w, int x, int y, int z)
{
    return (size_t)z * w->sz + (size_t)y * w->sy + (size_t)x;
}

static inline int acc_inside(const acc_world *w, int x, int y, int z)
{
    return x >= 0 && y >= 0 && z >= 0 && x < w->nx && y < w->ny && z < w->nz;
}

/* Snow laid at step t0 is older than `age_steps` = floor(age) at step t:
 * t - t0 > age. With age = A it is sticky (SPEC section 4). */
static inline int acc_older(uint32_t t0, int64_t t, int64_t age_steps)
{
    return t - (int64_t)t0 > age_steps;
}

/* floor(age) for an age >= 0, INT64_MAX for one no step count reaches. */
int64_t acc_age_steps(double age);

static inline int acc_sticky_at(const acc_world *w, uint32_t t0, int64_t t)
{
    return acc_older(t0, t, w->adhesion_steps);
}

/* The plain forms: look at the 26 neighbours. */
int acc_contact_plain(const acc_world *w, int x, int y, int z);
int acc_touches_older_plain(const acc_world *w, int x, int y, int z, int64_t t, int64_t age_steps);

/* One of the 26 in-grid neighbours is solid (SPEC section 1 "contact").
 * Fast: nothing within reach above height3 + 1, else `near`. */
static inline int acc_contact(const acc_world *w, int x, int y, int z)
{
    if (!w->fast) return acc_contact_plain(w, x, y, z);
    if (z > w->height3[(size_t)y * (size_t)w->nx + (size_t)x] + 1) return 0;
    return w->near[acc_at(w, x, y, z)] != ACC_NEAR_NONE;
}

/* A snow 26-neighbour laid at t0 with t - t0 > age_steps (floor(A): SPEC section 4
 * "touching sticky snow"). Fast: the oldest neighbour decides. */
static inline int acc_touches_older(const acc_world *w, int x, int y, int z, int64_t t, int64_t age_steps)
{
    if (!w->fast) return acc_touches_older_plain(w, x, y, z, t, age_steps);
    /* ACC_NEAR_SOLID reads as snow of step UINT32_MAX - 1: never older
     * (t <= UINT32_MAX - 1, checked before a run). */
    uint32_t near = w->near[acc_at(w, x, y, z)];
    return near != ACC_NEAR_NONE && acc_older(UINT32_MAX - near, t, age_steps);
}

/* Sheltered from the wind (lee eddy): a solid at or above z in one of the
 * shelter_length columns upwind of (x, y). Always 0 without horizontal wind. */
int acc_sheltered(const acc_world *w, int x, int y, int z);

/* Marks (x, y, z) SNOW laid at step t and updates the fast structures. */
void acc_deposit(acc_world *w, int x, int y, int z, int64_t t);

/* Straight down the column from z to the first voxel in contact (returns 1,
 * z updated), or out through the bottom (0). */
int acc_drop_to_contact(const acc_world *w, int x, int y, int *z);

/* One step of a support drop from (x, y, *z): one voxel down (returns 0 if
 * that leaves the grid). Fast: a voxel out of contact can neither hold nor
 * support a particle, so the drop goes on to the next voxel in contact,
 * which is where the plain steps would first ask again. */
static inline int acc_drop_step(const acc_world *w, int x, int y, int *z)
{
    if (--*z < 0) return 0;
    return !w->fast || acc_contact(w, x, y, *z) || acc_drop_to_contact(w, x, y, z);
}

/* Falls from (x, y, z) along w->fall (straight down once sheltered) until in contact (returns 1, position
 * updated) or out of the grid (returns 0). */
int acc_fall(const acc_world *w, int *x, int *y, int *z);

#endif
