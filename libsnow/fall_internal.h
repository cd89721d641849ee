/* Private to the snowfall stage: the vortex field with its spatial hash, the
 * flake state and the kernels shared by fall_*.c. */
#ifndef SNOW_FALL_INTERNAL_H
#define SNOW_FALL_INTERNAL_H

#include <stdint.h>
#include "internal.h"
#include "snow/fall.h"

/* Stage tags in the high bits of the RNG stream (rng.h convention). */
#define FALL_TAG_FORCE   (UINT64_C(0xF1) << 56)
#define FALL_TAG_SPAWN   (UINT64_C(0xF2) << 56)
#define FALL_TAG_VORTEX  (UINT64_C(0xF3) << 56)

/* Flakes per block: the inner SIMD loop runs over a block (PERF.md). */
enum { FALL_BLOCK = 32 };
/* Re-sort the flakes by hash cell every this many steps (they move a few cm
 * per step against cells of ~0.2 m, so blocks stay compact in between). */
enum { FALL_SORT_EVERY = 8 };
/* A flake that landed or left during the current step, until the serial
 * pass after the parallel region records it (in flake order). */
enum { FALL_EVENT_LANDED = 3, FALL_EVENT_LOST = 4 };
/* Edge of the bricks of the coarse contact table, voxels. */
enum { FALL_BRICK = 4 };
/* Hash cells per axis at most. */
enum { FALL_HASH_MAX = 64 };

/* Vortex field: structure of arrays, fixed vortices first. */
typedef struct fall_field {
    int count, capacity, fixed_count;
    double *cx, *cy, *cz;     /* centre, m */
    double *ax, *ay, *az;     /* unit axis */
    double *radius;           /* R, m */
    double *omega;            /* rad/s */
    double *r2;               /* R^2 */
    double *w2;               /* window radius squared, (k_cut R)^2 */
    double *inv_w2;           /* 1 / (k_cut R)^2 */
    double *omega_r2;         /* omega R^2 */
    /* Laminar part. */
    double wind[3];
    int profile;
    double log_z0, log_norm;  /* ln(z0) and 1/ln(h_ref/z0) */
    double ground_z;          /* height origin of the profile: the grid bottom, m */
    double window;            /* k_cut */
    /* Spatial hash over the grid box: CSR lists of vortex indices (ascending)
     * per cell, a vortex listed in every cell its window's bounding box meets. */
    double lo[3];             /* box low corner, m */
    double inv_cell;          /* 1 / cell edge, 1/m */
    int n[3];                 /* cells per axis */
    int *cell_start;          /* [cells + 1] */
    int *cell_items;          /* [cell_start[cells]] */
    int item_capacity;
    int64_t births;           /* vortices born so far (their RNG stream) */
    /* 1: move the vortices with the per-vortex scalar lookup (the path
     * before the block kernel; the same result bitwise). Only tests and
     * bench/fall set it, to measure one against the other. */
    int plain_advection;
} fall_field;

/* A landing or loss during a step: flake id and slot. */
typedef struct fall_event {
    int64_t id, slot;
} fall_event;

/* Per-thread scratch for the block kernel. */
typedef struct fall_scratch {
    int *candidates;          /* [field capacity] */
    int64_t *stamp;           /* [field capacity]: last block that listed the vortex */
    int64_t mark;
} fall_scratch;

struct snow_fall {
    snow_fall_def def;
    snow_vortex *fixed;       /* owned copy of def.fixed */
    const snow_grid *grid;    /* read only during create and advance */
    int nx, ny, nz;
    double d, origin[3], hi[3];
    uint8_t *contact;         /* [nz][ny][nx]: 1 = solid or a 26-neighbour solid */
    uint8_t *brick;           /* [bz][by][bx]: 1 = the brick holds a contact voxel */
    int brick_n[3];           /* bricks per axis */
    int64_t n;
    /* Flake state in slot order: slots are re-sorted by hash cell every
     * FALL_SORT_EVERY steps, so a block's flakes are neighbours in space and
     * in memory. id[slot] is the flake id (RNG stream, output order). */
    double *pos, *vel;        /* [n][3] m and m/s */
    double *spawn;            /* [n][3] where the flake was last spawned, m */
    uint8_t *state;           /* snow_flake_state, or one of the FALL_EVENT_* below mid-step */
    int64_t *id;              /* [n] */
    /* The same by flake id, for the caller (refreshed by fall_publish). */
    double *out_pos, *out_vel;
    uint8_t *out_state;
    /* Scratch for the counting sort: [cells + 1] counts and one copy of
     * every slot array. */
    int64_t *sort_count;
    double *tmp3;
    int64_t *tmp_id, *dest;
    uint8_t *tmp_state;
    fall_event *events;       /* [n] this step's landings and losses */
    fall_field field;
    fall_scratch *scratch;    /* [threads] */
    int threads;
    int64_t step;
    double time;
    double grid_time0;
    int64_t grid_step0;
    int64_t lost;
    int64_t landing_count, landing_capacity;
    double *landing_pos, *landing_spawn;
    int64_t *landing_step;
};

/* ---- fall_def.c */
snow_status fall_validate(const snow_fall_def *def, const snow_grid *grid);
/* Every table row as a history attribute. */
snow_status fall_record_def(const snow_fall_def *def, snow_history_entry *e);

/* ---- fall_field.c */
snow_status fall_field_init(fall_field *f, const snow_fall *sim);
void fall_field_free(fall_field *f);
/* Births, growth, decay, death, motion and bounce over dt (SPEC 3.1). */
snow_status fall_field_update(fall_field *f, const snow_fall *sim, double dt);
/* Rebuilds the hash lists after the vortices changed. */
snow_status fall_field_rehash(fall_field *f);
/* Hash cell of a point (clamped into the box). */
int fall_field_cell(const fall_field *f, double x, double y, double z);
/* u(p) with the hash lists; vortex `skip` (or -1) left out. */
void fall_field_eval(const fall_field *f, double x, double y, double z, int skip, double u[3]);
/* The laminar part alone. */
void fall_field_laminar(const fall_field *f, double z, double u[3]);
/* Wind at `count` <= FALL_BLOCK points: candidate vortices of the points'
 * cells merged in ascending order, then the points as the inner loop. */
void fall_field_eval_block(const fall_field *f, fall_scratch *s, int count,
                           const double *x, const double *y, const double *z,
                           double *ux, double *uy, double *uz);

/* ---- fall_flakes.c */
/* Places the flake in `slot` at a spawn point drawn with counter `draw`
 * (initial: anywhere in the free air, draw 0; respawns: just inside an
 * inflow face, draw = step + 1). */
void fall_flake_spawn(snow_fall *sim, int64_t slot, int64_t draw, int initial);
/* Copies the slot arrays into out_* by flake id. */
void fall_publish(snow_fall *sim);
/* One step of every flake (respawn, sort, integrate, contact); workers
 * never fail. Landing and loss events are left as FALL_EVENT_* states. */
void fall_flakes_step(snow_fall *sim);
/* Contact mask of the grid's solids. */
snow_status fall_contact_mask(snow_fall *sim);
/* 1 if the point is inside the grid box and its voxel is a solid or touches one. */
int fall_point_contact(const snow_fall *sim, double x, double y, double z);

#endif
