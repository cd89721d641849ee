/* Private to the flake renderer (SPEC section 6): flake geometry, the
 * direction set, the texel layouts and the march shared by the impostor
 * builder and the renderer. Positions are in the flake frame (texel box
 * [-1, 1]^3); voxel (i, j, k) of an n^3 texel spans [-1 + i h, -1 + (i+1) h]
 * along x with h = 2 / n. */
#ifndef SNOW_FLAKE_INTERNAL_H
#define SNOW_FLAKE_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "internal.h"
#include "snow/flake.h"

/* Philox stream tags (high bits) of the stage's random numbers. */
#define FLAKE_TAG_MODEL 0x464d000000000000ull     /* "FM": aggregate crystals */
#define FLAKE_TAG_INSTANCE 0x4649000000000000ull  /* "FI": per-flake rotation and radius */
#define FLAKE_TAG_PIXEL 0x4650000000000000ull     /* "FP": per-pixel jitter and time */
#define FLAKE_TAG_BUNDLE 0x4642000000000000ull    /* "FB": registration bundle jitter (stream low bits: voxel << 8 | node) */
#define FLAKE_BUNDLE_SEED 0x7465786c7265ull       /* registration is a pure function of the model */

/* Distance in voxels from o (voxel frame, anywhere) along unit d to the
 * first voxel of `g` that is not AIR (0 if o is in one), INFINITY if none:
 * an Amanatides-Woo traversal clipped to the grid (flake_depth.c). */
double flake_first_hit(const snow_grid *g, const double o[3], const double d[3]);

/* The part of the direct sun (d's sun) that reaches each of `count` flakes
 * at `pos` ([count][3] m): 0 where the line from its centre toward the sun
 * meets a voxel of `g` that is not AIR (the shadows of objects and snow, of
 * the ground for a sun below the horizon), else 1; *out is malloc'ed. */
snow_status flake_sun_light(const snow_grid *g, const snow_flake_render_def *d, const float *pos, int64_t count,
                            float **out);

/* Early ray termination (SPEC section 6). */
#define FLAKE_MIN_TRANSMITTANCE 1e-3
/* D = -ln(1 - min(alpha, FLAKE_ALPHA_MAX)) / l (SPEC section 6). */
#define FLAKE_ALPHA_MAX 0.999

enum {
    FLAKE_PLANES_MAX = 12,   /* planes of one convex piece */
    FLAKE_NORMALS_MAX = 24,  /* distinct surface normals kept per voxel */
    FLAKE_FOLDS = 32         /* fold codes of the hexagonal wedge (5 bits) */
};

/* A convex polyhedron: inside where n_i . p <= c_i for every plane. */
typedef struct flake_piece {
    int planes;
    double n[FLAKE_PLANES_MAX][3];
    double c[FLAKE_PLANES_MAX];
    double lo[3], hi[3];     /* bounding box */
} flake_piece;

/* A flake model: the union of its pieces. */
typedef struct flake_geom {
    int count, capacity;
    flake_piece *pieces;
    int symmetric;           /* 1: invariant under the 24 symmetries of a hexagonal prism (D6h) */
} flake_geom;

/* flake_model.c: builds the pieces of a (validated) model. */
snow_status flake_geom_build(const snow_flake_model_def *def, flake_geom *g);
void flake_geom_free(flake_geom *g);

/* flake_dir.c: the octahedral direction set. */
void flake_node_direction(int node, double out[3]);
/* Bilinear weights of unit direction w over the nodes of its hemisphere
 * (nodes 0..63 for w_z >= 0, else 64..127). */
void flake_dir_weights(const double w[3], int idx[4], double wt[4]);
/* The same over the upper hemisphere for an even function: -w if w_z < 0. */
void flake_dir_weights_even(const double w[3], int idx[4], double wt[4]);
/* Node of -direction(node). */
int flake_node_opposite(int node);
/* Folds p into the wedge 0 <= phi <= 30 degrees, z >= 0; returns the fold
 * code and writes the folded point. */
int flake_fold_point(const double p[3], double q[3]);
/* Applies the linear part of fold `code` to a vector. */
void flake_fold_vector(int code, const double v[3], double out[3]);

/* A texel, full or improved. */
struct snow_flake_texel {
    int type, n;
    double h;                /* voxel edge, flake radii */
    int compressed, symmetric;
    double reflectance, transmittance;
    double bound;            /* radius around all material */
    double inv_chord[SNOW_FLAKE_DIRECTIONS]; /* 1 / l(w) of each node: (|wx|+|wy|+|wz|) / h */

    /* Full: every voxel, floats. */
    float *density;          /* [n^3][128] D per flake radius */
    float *shade;            /* [n^3][2][128] H per side and light node */
    float *axis;             /* [n^3][3] side axis a_v */
    uint8_t *occupied;       /* [n^3] 1 if any material */

    /* Improved: voxels offset..n-1 per axis (0..n-1 if not symmetric) in
     * 4^3 bricks; brick b holds 64 voxels of (alpha[64], shade[2][128], axis[3]). */
    int offset;              /* first stored voxel index per axis */
    int nb;                  /* bricks per axis */
    int32_t *brick_index;    /* [nb^3], -1 = empty */
    int64_t bricks;
    uint8_t *brick_data;     /* [bricks][64][FLAKE_VOXEL_BYTES] */
    float tau_lut[256];      /* -ln(1 - alpha) of a quantised alpha */
    float shade_scale;       /* H = q * shade_scale */

    /* Whole-flake impostor, both kinds: per ray-direction node. */
    float *imp_area;         /* [128] opacity area, flake radii^2 */
    float *imp_shade;        /* [128 ray][128 light] opacity-weighted mean H */
};

enum {
    FLAKE_VOXEL_ALPHA = 0,                 /* 64 bytes: quantised alpha of the upper nodes */
    FLAKE_VOXEL_SHADE = 64,                /* 256 bytes: [side][light node] */
    FLAKE_VOXEL_AXIS = 64 + 256,           /* 3 signed bytes */
    FLAKE_VOXEL_BYTES = 64 + 256 + 4       /* padded to 4 */
};

/* Index of voxel (i, j, k) of an n^3 texel. */
static inline size_t flake_vox(int n, int i, int j, int k)
{
    return ((size_t)k * (size_t)n + (size_t)j) * (size_t)n + (size_t)i;
}

/* flake_register.c */
snow_status flake_register(const flake_geom *g, const snow_flake_model_def *model,
                           const snow_flake_texel_def *def, snow_flake_texel *t);
/* Hit fraction alpha of voxel (i,j,k) along unit w by a bundle of b^2
 * parallel rays (the registration's own kernel, for the tests); -1 if out
 * of memory. */
double flake_bundle_alpha(const flake_geom *g, int n, int i, int j, int k, const double w[3], int b);

/* flake_sample.c: per ray-flake direction caches and the march. */
typedef struct flake_dir_cache {
    int valid;
    int d_idx[4];            /* D weights (upper hemisphere; full texel: 0..127) */
    double d_wt[4];
    int l_idx[4];            /* H weights over the light nodes */
    double l_wt[4];
    double view[3];          /* toward the viewer, folded */
} flake_dir_cache;

typedef struct flake_ray {
    const snow_flake_texel *t;
    double dir[3];           /* ray direction, flake frame, unit */
    double light[3];         /* toward the sun, flake frame, unit */
    flake_dir_cache cache[FLAKE_FOLDS];
} flake_ray;

void flake_ray_init(flake_ray *r, const snow_flake_texel *t, const double dir[3], const double light[3]);
/* D and H at flake-frame point p; returns 0 where the texel stores nothing
 * (outside the box, an empty voxel or brick). */
int flake_ray_sample(flake_ray *r, const double p[3], double *density, double *shade);
/* The line o + t d against the axis box lo..hi: *t0, *t1 where it enters
 * and leaves (unbounded in t); returns 0 if it misses. */
int flake_ray_box(const double o[3], const double d[3], const double lo[3], const double hi[3], double *t0,
                  double *t1);
/* Clips origin + s dir to the texel box [-1, 1]^3; returns 0 if it misses. */
int flake_clip_box(const double o[3], const double d[3], double *s0, double *s1);
/* Marches o + s dir for s in [s0, s1] (flake radii) with step `step` (flake
 * radii) starting at s0 + offset*step; composites front to back into *T
 * (transmittance), *sun (sum of T alpha H) and *opacity (sum of T alpha). */
void flake_march(flake_ray *r, const double o[3], double s0, double s1, double step, double offset,
                 double *T, double *sun, double *opacity);
/* flake_impostor.c */
snow_status flake_build_impostor(snow_flake_texel *t, int rays, int threads);
snow_status flake_texel_alloc_impostor(snow_flake_texel *t);

/* flake_def.c: a texel resolution is odd (its table bounds it); the
 * message names `who`. */
snow_status flake_check_resolution(int resolution, const char *who);
/* flake_render.c's name for the public check. */
#define flake_check_render_def snow_flake_render_def_validate

#endif
