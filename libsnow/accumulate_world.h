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

/* No snow neighbour (oldest) / no solid in a column (height). */
#define ACC_NO_STEP 0u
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

typedef struct acc_world {
    int nx, ny, nz;
    size_t sy, sz;             /* strides of y and z in the [z][y][x] layout */
    ptrdiff_t offset[26];      /* linear index step to each of ACC_NEIGHBOURS */
    uint8_t *mat;              /* the grid's material, borrowed */
    uint32_t *dep;             /* the grid's deposit_step, borrowed */
    double migration_limit;    /* D */
    double adhesion_time;      /* A */
    double threshold;          /* slide threshold, |g| units */
    double wind[3];            /* wind force, |g| units */
    double fall[3];            /* fall direction per line step: (wind + g) / max component */
    int straight_down;         /* fall == (0, 0, -1): columns can be jumped */
    int calm;                  /* wind == 0 */
    int shelter_length;        /* S: columns upwind that shelter (0: none) */
    double upwind[2];          /* horizontal wind / its largest component: one column per step */
    uint64_t seed;
    int fast;
    /* Fast path only (NULL on the plain path). */
    uint8_t *contacts;         /* in-grid solid 26-neighbours of each voxel */
    uint32_t *oldest;          /* UINT32_MAX - the earliest deposit step of the snow 26-neighbours,
                                  ACC_NO_STEP (0) if none: zero-filled pages stay untouched */
    int32_t *height;           /* [y][x] highest solid z of each column, ACC_NO_HEIGHT if none */
    int32_t *height3;          /* [y][x] max of height over the 3x3 columns around */
    int32_t height_max;        /* max of height over the grid */
    int32_t *shelter;          /* [y][x] max of height over the S columns upwind (if S > 0) */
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

/* Snow laid at step t0 is sticky at step t when t - t0 > A (SPEC section 4). */
static inline int acc_sticky_at(const acc_world *w, uint32_t t0, int64_t t)
{
    return (double)(t - (int64_t)t0) > w->adhesion_time;
}

/* The plain forms: look at the 26 neighbours. */
int acc_contact_plain(const acc_world *w, int x, int y, int z);
int acc_touches_sticky_plain(const acc_world *w, int x, int y, int z, int64_t t);

/* One of the 26 in-grid neighbours is solid (SPEC section 1 "contact").
 * Fast: nothing within reach above height3 + 1, else the count. */
static inline int acc_contact(const acc_world *w, int x, int y, int z)
{
    if (!w->fast) return acc_contact_plain(w, x, y, z);
    if (z > w->height3[(size_t)y * (size_t)w->nx + (size_t)x] + 1) return 0;
    return w->contacts[acc_at(w, x, y, z)] != 0;
}

/* A snow 26-neighbour laid at t0 with t - t0 > A (SPEC section 4 "sticky").
 * Fast: the oldest neighbour is the stickiest. */
static inline int acc_touches_sticky(const acc_world *w, int x, int y, int z, int64_t t)
{
    if (!w->fast) return acc_touches_sticky_plain(w, x, y, z, t);
    uint32_t oldest = w->oldest[acc_at(w, x, y, z)];
    return oldest != ACC_NO_STEP && acc_sticky_at(w, UINT32_MAX - oldest, t);
}

/* Sheltered from the wind (lee eddy): a solid at or above z in one of the
 * shelter_length columns upwind of (x, y). Always 0 without horizontal wind. */
int acc_sheltered(const acc_world *w, int x, int y, int z);

/* Marks (x, y, z) SNOW laid at step t and updates the fast structures. */
void acc_deposit(acc_world *w, int x, int y, int z, int64_t t);

/* Falls from (x, y, z) along w->fall (straight down once sheltered) until in contact (returns 1, position
 * updated) or out of the grid (returns 0). */
int acc_fall(const acc_world *w, int *x, int *y, int *z);

#endif
