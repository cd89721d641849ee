/* Private to the melt stage: the state of a melt in progress and the phases
 * that work on it (melt_rays.c, melt_heat.c, melt_collapse.c). */
#ifndef SNOW_MELT_INTERNAL_H
#define SNOW_MELT_INTERNAL_H

#include "internal.h"
#include "snow/melt.h"

/* Ray results stored per hemisphere sample. */
enum { MELT_RAY_SKY = -1,    /* left through the top or a side: reached the dome */
       MELT_RAY_BOTTOM = -2  /* left through the bottom: blocked */
};
/* A cached hit on snow: the voxel index with this bit set (melt_rays.c,
 * cast), so a melt's grid holds at most this many voxels. */
enum { MELT_HIT_SNOW = 1 << 30 };

/* A row segment of snow voxels [x0, x1) at (y, z): conduction runs over these. */
typedef struct melt_run {
    int32_t x0, x1, y, z;
    int64_t start;   /* position of (x0, y, z) in the packed snow order */
} melt_run;

/* Surface voxels surf[first .. first + n) are the voxels idx .. idx + n - 1. */
typedef struct melt_span {
    int64_t idx, first, n;
} melt_span;

/* A surface snow voxel of the current step. */
typedef struct melt_surface {
    int64_t idx;       /* voxel index */
    int64_t pos;       /* position in the packed snow order */
    int32_t x, y, z;   /* its coordinates (three divisions fewer per use) */
    int32_t slot;      /* its ray cache slot */
    uint8_t air_mask;  /* bit k: 6-neighbour k is air (k = -x,+x,-y,+y,-z,+z) */
    uint8_t n_air;     /* air 6-neighbours, 1..6 (the faces that exchange heat with the air) */
    double b;          /* exposure B of eq. 8-9, 1..5 (melt_exposure), of this step */
    double t_s, t_b;   /* eq. 8 and eq. 9 of this step, C */
    double k_relax;    /* relaxation rate (nu + xi + n_air h d) / C, 1/s */
    double t_eq;       /* the temperature it relaxes toward, C */
} melt_surface;

/* Where solids can be: none at z >= za outside the box [lo, hi) (voxel
 * units), so a rising ray above za that has left the box has escaped.
 * Snow only melts or falls, so bounds taken at the start stay true. */
typedef struct melt_bounds {
    int za;
    double lo[3], hi[3];
    /* Per tile of 2^MELT_TILE_SHIFT x 2^MELT_TILE_SHIFT columns, one above its highest solid voxel
     * (a rising ray at or above it crosses the tile without a hit), kept
     * exact every step from the column tops col_top; NULL: no tiles. */
    int32_t *tile_top, *col_top;
    int tnx, tny;
    uint8_t *occ; /* bit i & 7 of byte i >> 3: voxel i is not air (kept every step); NULL: read the bytes */
    /* Per layer z: the columns whose top is above z, as the rectangle
     * x0, y0, x1, y1 ([x0, x1) x [y0, y1); empty: x0 >= x1), kept every
     * step: a rising ray in layer z outside it and not heading back has
     * nothing left to hit (every solid voxel at or above z lies in such a
     * column). NULL: not kept. */
    int32_t (*layer)[4];
    /* Per block of 2^MELT_BLOCK_SHIFT voxels a side (x fastest, bnx by bny
     * per layer of blocks): how many of its voxels are solid, kept every
     * step with occ; a ray in an empty block jumps to where it leaves it.
     * NULL: no blocks. */
    uint16_t *block_solid;
    int bnx, bny;
    uint32_t *tile_stamp; /* per tile: the step whose changes last listed it (bounds_update's scratch) */
    int32_t *tile_list;   /* the tiles those changes touch, each once */
} melt_bounds;

/* A slot's voxel hits by slab (melt_slot.slabs): 64 consecutive voxel
 * indices, a shift away; up to 8 of them listed. */
enum { MELT_SLAB_SHIFT = 6, MELT_SLABS = 8, MELT_SLABS_UNKNOWN = 255, MELT_SLABS_MANY = 254 };

/* Cached hemisphere samples of one surface voxel. */
typedef struct melt_slot {
    int64_t idx;       /* voxel it belongs to, -1 if free */
    double normal[3];  /* smoothed outward normal of the voxel (melt_normal) */
    uint8_t normal_ok; /* normal holds for the current geometry unless its window changed */
    uint8_t rays_ok;   /* the cached rays hold for the current geometry, from face `face` */
    uint8_t face;      /* the open face (0..5: -x,+x,-y,+y,-z,+z) the cached rays start from */
    double turn[2];    /* cos, sin of the voxel's turn of the cached directions about z */
    double sky;        /* mean over samples of cos(theta) for rays reaching the dome */
    double obj_sum;    /* sum over object rays hitting OBJECT/GROUND of weight * U (not yet divided) */
    float obj_min;     /* coldest U among those hits (INFINITY: none, -INFINITY: no sum); all count while T < obj_min */
    int32_t voxel_hits; /* cached rays that hit a voxel (the ones that can go stale) */
    /* The slabs (runs of 2^MELT_SLAB_SHIFT voxel indices) its voxel hits lie
     * in, n_slabs of them; MELT_SLABS_UNKNOWN: not listed since the hits
     * changed, MELT_SLABS_MANY: more than MELT_SLABS. */
    int32_t slabs[MELT_SLABS];
    uint8_t n_slabs;
    /* The rays stored, j in [lo, hi]: those that can lie in the hemisphere of
     * the normal (melt_ray_range); the others count as not traced. */
    uint16_t lo, hi;
    uint8_t pad[10]; /* 128 bytes: on 64-byte aligned storage (melt_rays.c) a slot is two cache lines, not three */
} melt_slot;

struct snow_melt {
    snow_grid *grid;
    snow_melt_def def;
    int nx, ny, nz;
    melt_bounds bounds;       /* where rays can still hit something */
    int64_t count, plane;     /* voxels, nx*ny */
    double d, heat_cap;       /* voxel edge m, c_p rho d^3 J/K */
    double g[SNOW_MATERIAL_COUNT]; /* conductance snow <-> material, W/K (0 for air) */
    snow_sun_def sun;         /* where and when the melt clock starts (melt_sun_def) */
    double elapsed;           /* melt clock, s */
    int64_t melt_step;        /* melt steps taken (also the ray counter) */
    int first_step;           /* the next step relabels everything */
    double created;           /* wall clock at create, s */

    /* Packed snow voxels: runs, and the conduction's buffers. */
    melt_run *runs;
    int64_t run_count, run_cap;
    int64_t snow_count;
    double *temp;             /* [count]: the solver's float64 temperatures (snow voxels; the grid's float32 are
                                 these rounded), /melt/temperature64 */
    double *t_alt;            /* [count]: the other temperature grid of the sub-step ping-pong; finite everywhere */
    float *is_snow;           /* [count]: 1 where snow, 0 elsewhere (what the conduction loads instead of bytes) */
    double *fix_g, *fix_t;    /* per packed snow voxel: fixed-neighbour conductance and inflow of a sub-step */
    int64_t fix_cap;
    int64_t *run_surf;        /* [run_count + 1]: the first surface voxel (index into surf) of each run (find_surface) */
    uint8_t *run_kind;        /* [run_count + 1]: what the run's row kernel needs (melt_heat.c), set per step */
    uint8_t *run_melts;       /* [run_count + 1]: a voxel of the run may melt (the heat's last pass), then: one did */
    double *relax_teq, *relax_decay; /* [surf_count]: t_eq and decay of surf[i], contiguous for the relaxation loops */
    melt_span *spans;         /* [surf_cap]: the consecutive surface voxels of a run starting at surf[i], at i
                                 (the next span of the run at i + n); set by find_surface */
    int64_t relax_cap;
    int64_t run_surf_cap;
    int snow_dirty;           /* the snow set changed: rebuild the runs */
    const double *synced_data; /* the grid's /melt/temperature64 as the last sync left it (melt_heat_sync) */
    int64_t synced_step;      /* melt_step at that sync */

    /* Surface voxels and their ray cache. */
    melt_surface *surf;
    int64_t surf_count, surf_cap;
    uint8_t *scan_mask;       /* [snow_count]: air faces of each packed snow voxel (find_surface's scratch) */
    int64_t scan_cap;
    int64_t *scan_first;      /* [run blocks + 1]: the first surface voxel of each block of runs (find_surface) */
    int64_t *scan_new;        /* [run blocks]: how many of a block's surface voxels have no slot yet */
    int64_t scan_first_cap;
    int32_t *slot_of;         /* [count]: cache slot of a voxel, -1 none */
    melt_slot *slots;
    int32_t *ray_hit;         /* [slot * samples + j]: hit voxel (| MELT_HIT_SNOW on snow), MELT_RAY_* or not traced */
    float *ray_dist;          /* [slot * samples + j]: ray length to the hit voxel's entry, voxels (object and ground hits) */
    double *dirs;             /* [samples][3]: the cached rays' directions before each voxel's turn (melt_rays.c) */
    struct melt_rows *rows;   /* the normal's row table over bounds.occ; NULL: none (no bit grid) */
    int32_t slot_count, slot_cap;
    int32_t *free_slots;
    int32_t free_count;
    int samples;              /* rays per slot: fresh, max(sky_rays, object_rays); cached, 2 * def.samples over the sphere */
    uint32_t *brick_changed;  /* [bricks]: melt_step of the step that last changed a voxel in the brick */
    uint32_t *slab_changed;   /* [voxels >> MELT_SLAB_SHIFT]: the same per slab (melt_slot.slabs) */
    int bx, by, bz;           /* bricks of MELT_BRICK^3 voxels per axis */

    /* Change tracking of this step (for the cache and the labelling). */
    uint32_t *changed;        /* [count]: melt_step + 1 of the step that last changed the voxel */
    uint8_t *changed_bits;    /* [count / 8 + 1]: bit set while the rays look at what the previous step changed */
    int64_t *changed_list;    /* voxels changed this step */
    int64_t changed_count, changed_cap;
    int filled_box[6];        /* bounds of voxels that became snow this step (x0,y0,z0,x1,y1,z1) */
    int filled_any;

    /* Labelling scratch. */
    uint32_t *stamp;          /* [count] */
    uint32_t stamp_value;
    int64_t *queue, *members;
    int64_t queue_cap, members_cap, members_count;

    float *melt_fraction;     /* [count] latent heat absorbed / (L m); NULL without latent heat */
    float object_max_t;       /* warmest object/ground voxel: object rays only when above the coldest surface snow */

    snow_status failed;       /* an allocation failure inside melt_mark_changed */
    int interrupted;          /* the progress hook asked to stop (recorded in the history) */
    snow_melt_profile profile;
};

/* melt_normal.c: the surface geometry of a snow voxel (docs/melt.md,
 * "Surface geometry"). The normal is the gradient of the solid occupancy
 * blurred by a Gaussian of MELT_NORMAL_SIGMA voxels (cut at a cube of
 * +-MELT_NORMAL_RADIUS), pointing into the air; straight up where it
 * vanishes. Depends only on the voxels of that cube (sides and bottom
 * mirrored, air above the top). */
enum { MELT_NORMAL_RADIUS = 4, MELT_BRICK_SHIFT = 3, MELT_TILE_SHIFT = 3, MELT_BLOCK_SHIFT = 4 };
#define MELT_NORMAL_SIGMA 2.0
/* Row sums of the window for every pattern of 2R + 1 solid flags, read
 * from the occupancy bit grid `occ` (melt_bounds.occ): the same normal,
 * bit for bit, as from the bytes, a table look-up per row. */
typedef struct melt_rows {
    const uint8_t *occ;
    double s0[1 << (2 * MELT_NORMAL_RADIUS + 1)], s1[1 << (2 * MELT_NORMAL_RADIUS + 1)];
    double full[3]; /* the sums of a window plane that is solid throughout */
} melt_rows;
void melt_rows_init(melt_rows *r, const uint8_t *occ);
/* rows: NULL reads the bytes `mat`. */
void melt_normal(const uint8_t *mat, const melt_rows *rows, int nx, int ny, int nz, int x, int y, int z, double n[3]);
/* Exposure B (1..5) of a surface voxel with air 6-neighbours `mask` (bit k:
 * -x,+x,-y,+y,-z,+z) and smoothed normal `n`: where no axis has air on both
 * sides (what every plane looks like), the thesis's face count averaged over
 * the staircase of the plane with normal n, |n|_1 / |n|_inf (1 flat, 2 at
 * 45 degrees or a box edge, 3 on the diagonal or a box corner); where an
 * axis is open on both sides (a feature thinner than a voxel), the thesis's
 * count 2 per such axis + 1 if another face is open, clamped to 5. */
double melt_exposure(uint8_t mask, const double n[3]);

/* melt_rays.c */
snow_status melt_rays_init(snow_melt *m);
/* The cached directions j in [lo, hi] of `samples` that can lie in the open
 * hemisphere of the unit normal n, whatever a voxel's turn about z (all of
 * them for `fresh` rays, which are not ordered by height). */
void melt_ray_range(int samples, int fresh, const double n[3], int *lo, int *hi);
/* Finds the surface voxels and fills t_s, t_b (eq. 8, 9) for the sun at
 * `sun[3]` (unit, toward the sun; sun[2] <= 0: below the horizon). */
snow_status melt_rays_update(snow_melt *m, const double sun[3]);

/* Amanatides-Woo traversal from `o` (voxel units) along unit `dir`, skipping
 * the voxel that holds `o`; returns the first solid voxel or MELT_RAY_*,
 * and in *dist the ray length to its entry (voxels). */
int64_t melt_trace(const uint8_t *mat, int nx, int ny, int nz, const melt_bounds *b, const double o[3],
                   const double dir[3], double *dist);
/* The same traversal resumed in voxel `from` (air, on the ray: a cached
 * hit that has melted while nothing on the way became solid); the hit and
 * the distance from `o` are what melt_trace would give. from < 0: from o. */
int64_t melt_trace_from(const uint8_t *mat, int nx, int ny, int nz, const melt_bounds *b, const double o[3],
                        const double dir[3], int64_t from, double *dist);
void melt_bounds_init(snow_melt *m);
void melt_bounds_free(melt_bounds *b);
void melt_free_slot(snow_melt *m, int64_t idx);

/* melt_def.c: the sun's inputs from the melt def's fields. */
void melt_sun_def(const snow_melt_def *d, snow_sun_def *sun);
/* melt_sun.c: the day within its month (the one bound a table cannot hold);
 * the message names `who` (sun, melt). */
snow_status melt_sun_day_check(const snow_sun_def *d, const char *who);
/* The def's parameters into a history entry (its table, snow/param.h). */
snow_status melt_record_def(const snow_melt_def *d, snow_history_entry *e);

/* melt_heat.c */
/* The float64 state from /melt/temperature64 (where it still rounds to the voxels) or the voxels. */
snow_status melt_heat_init(snow_melt *m);
/* Writes the float64 state to /melt/temperature64. */
snow_status melt_heat_sync(snow_melt *m);
snow_status melt_rebuild_runs(snow_melt *m);
/* Relaxation and conduction over dt; returns the sub-steps used. */
snow_status melt_heat(snow_melt *m, int64_t *substeps);
/* Melts snow at 0 C (after latent heat): returns the count. */
int64_t melt_melting(snow_melt *m);
int melt_substeps(const snow_melt *m, double dt);
/* Room in the relaxation arrays for this step's surface (melt_rays_update
 * fills relax_teq and relax_decay as it makes each voxel's t_eq). */
snow_status melt_heat_surface(snow_melt *m);
/* The length of a conduction sub-step of this melt, s. */
double melt_heat_substep(const snow_melt *m);

/* melt_collapse.c */
/* Lets floating clumps fall; `full` labels every snow voxel, otherwise only
 * the clumps touching a voxel changed this step. */
snow_status melt_collapse(snow_melt *m, int full);

/* melt.c: records a voxel changed this step (for the cache and the
 * labelling); an allocation failure is kept in m->failed. */
void melt_mark_changed(snow_melt *m, int64_t idx);
/* Appends idx to the changed list without the test: for a caller that
 * stamped it itself (m->changed[idx] = melt_step + 1) and knows it new. */
void melt_list_changed(snow_melt *m, int64_t idx);

#endif
