/* Private to the renderer (SPEC section 7): the prepared context and the
 * pieces the files render_*.c share. Everything works in voxel units: a
 * position p has voxel (i,j,k) centred at (i+0.5, j+0.5, k+0.5) and the grid
 * box is [0,nx] x [0,ny] x [0,nz]. */
#ifndef SNOW_RENDER_INTERNAL_H
#define SNOW_RENDER_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "internal.h"
#include "snow/render.h"

/* Philox stream tags (high bits) of the renderer's random numbers. */
#define RENDER_TAG_NOISE 0x52440000ull   /* "RD": noise lattice values */
#define RENDER_TAG_PIXEL 0x52500000ull   /* "RP": per-pixel jitter */

enum {
    RENDER_BLOCK = 8,        /* edge of an empty-space-skipping block, voxels */
    RENDER_NOISE_N = 64,     /* edge of the periodic noise lattice (power of 2) */
    RENDER_FREE_MAX = 16     /* cap of block_free, blocks */
};

/* Optical depth an opaque voxel adds to a light sweep: e^-20 ~ 2e-9, so a
 * fully covered path is black, while a path that grazes an object's voxel
 * with interpolation weight w keeps e^(-20 w) (a one-voxel penumbra). */
#define RENDER_OPAQUE_TAU 20.0f

/* The surface band: smoothstep over these values of the blurred occupancy
 * (render_field.c); at or below the foot the density is 0. */
#define RENDER_BAND_LO 0.2f
#define RENDER_BAND_HI 0.8f

/* Early ray termination (SPEC section 7). */
#define RENDER_MIN_TRANSMITTANCE 1e-3

/* The slicing of one light sweep (render_light.c). */
typedef struct render_sweep_geom {
    int m, u, w;             /* slice axis and the two in-slice axes */
    int sgn;                 /* +1: the light is toward +m */
    double eu, ew, ds;       /* in-slice offset and path length per slice */
    int nm, nu, nw;
    long long sm, su, sw;    /* strides */
} render_sweep_geom;

/* The objects' triangles (render_mesh.c), NULL where the grid has none. */
typedef struct render_mesh render_mesh;

/* A camera ray's first triangle: ray parameter, unit shading normal (the
 * interpolated vertex normal) and unit face normal, both toward the ray's
 * origin, and the part's material. */
typedef struct render_hit {
    double t;
    double normal[3], face[3];
    uint8_t material;
} render_hit;

struct snow_render_ctx {
    snow_render_def def;     /* light and medium parameters of the prepare call */
    int nx, ny, nz;
    int64_t count;
    double voxel_size, origin[3];
    uint8_t *material;       /* copy of the grid's materials */
    float *field;            /* per voxel: blurred occupancy and n_b, interleaved */
    /* sigma below: smoothstep of the blurred occupancy at the centre, times
     * the bulk noise and optical_depth; 0 in opaque voxels. */
    float *sigma;            /* voxel-centre extinction per voxel length (no grain) */
    float *tau_sun;          /* optical depth from each voxel centre toward the sun (render_sweep) */
    render_sweep_geom sun_geom; /* its slicing, for render_sun_depth */
    float *sky;              /* cosine-weighted sky visibility, 0..1 */
    float *solid;            /* blurred OBJECT/GROUND indicator, for smooth surface normals */
    uint8_t *block;          /* per 8^3 block: 1 if any sample in it can see snow */
    uint8_t *opaque_block;   /* per 8^3 block: 1 if it holds an OBJECT or GROUND voxel */
    uint8_t *block_free;     /* per block: r such that the (2r-1)^3 blocks centred on it are unmarked
                              * in `block` (0 for a marked block, at most RENDER_FREE_MAX) */
    int bx, by, bz;          /* blocks per axis */
    int snow_lo[3], snow_hi[3]; /* box holding every voxel with density (hi exclusive), or lo > hi */
    float *noise;            /* RENDER_NOISE_N^3 lattice values in [-1, 1] */
    double sun_dir[3];       /* unit vector toward the sun (voxel frame = scene frame axes) */
    int sun_up;              /* sun above the horizon */
    double exposure_scale;   /* radiance -> tone-mapper input */
    int threads;             /* OpenMP threads of every parallel loop, >= 1 */
    render_mesh *mesh;       /* object triangles; NULL: objects are drawn as voxels */
    float *sun_vis;          /* with a mesh: 1 where a voxel centre sees the sun past the triangles, else 0
                              * (the sun sweep then passes objects: their shadows come from here) */
};

/* Index of voxel (x, y, z). */
static inline size_t render_index(const snow_render_ctx *c, int x, int y, int z)
{
    return ((size_t)z * (size_t)c->ny + (size_t)y) * (size_t)c->nx + (size_t)x;
}

/* render_field.c: density field, noise, empty-space blocks, solid field. */
snow_status render_build_field(snow_render_ctx *c, const snow_grid *grid, int threads);
double render_noise(const float *lattice, double x, double y, double z);
/* The blurred indicators behind the density (and behind the exported snow
 * mesh and volume): snow only; snow with the opaque voxels touching it (what
 * the renderer's density uses); or the opaque voxels (2 passes, sigma 1).
 * `out` holds nx*ny*nz floats [z][y][x]. */
typedef enum render_indicator { RENDER_SNOW, RENDER_SNOW_AND_CONTACT, RENDER_SOLID } render_indicator;
snow_status render_blurred_indicator(const snow_grid *grid, render_indicator what, double smoothing, int threads,
                                     float *out);
/* Density rho in [0, ~2] at voxel-frame point p (0 outside the grid). */
double render_density(const snow_render_ctx *c, const double p[3]);
/* Extinction per voxel length at p without the grain (whose mean is 0):
 * what the light sweeps integrate. */
double render_sigma_smooth(const snow_render_ctx *c, const double p[3]);
/* How far the optical depth toward a light has changed at t = r of the
 * straight segment from grid node A (t = 0) to grid node B (t = 1) of one
 * grid plane, as a fraction of its change from A to B, given the blurred
 * occupancy o at both ends: the band's density shape integrated over
 * [0, r] over its integral over [0, 1] (r where the segment holds no
 * density). In a locally layered medium (density a function of
 * n.p, e.g. any flat snow face) the depth changes along any segment in
 * proportion to the density integrated along it, so interpolating with
 * this fraction is exact there; the linear fraction r overestimates the
 * depth where the segment crosses a lit surface (render_light.c). */
double render_depth_fraction(double oa, double ob, double r);
/* Trilinear value of a per-voxel float volume (clamped at the grid faces). */
double render_sample(const snow_render_ctx *c, const float *vol, const double p[3]);

/* render_light.c: light pre-pass. `toward` is a unit vector toward the
 * light; tau receives the optical depth from each voxel centre toward it
 * (opaque voxels: the depth arriving at them + RENDER_OPAQUE_TAU). */
void render_sweep_setup(const snow_render_ctx *c, const double toward[3], render_sweep_geom *g);
/* exact: Simpson on the marcher's density (the sun) instead of the
 * trapezoid on voxel-centre values (the sky, where softness is welcome). */
void render_sweep(const snow_render_ctx *c, const double toward[3], float *tau, int exact);
/* Optical depth toward the sun at p; sigma_p is the extinction at p. */
double render_sun_depth(const snow_render_ctx *c, const double p[3], double sigma_p);
snow_status render_build_light(snow_render_ctx *c, int threads);
/* The i-th of n cosine-distributed upper-hemisphere directions. */
void render_sky_direction(int i, int n, double out[3]);

/* render_mesh.c: the grid's surface arrays as an Embree scene. */
snow_status render_mesh_build(snow_render_ctx *c, const snow_grid *grid);
void render_mesh_free(render_mesh *m);
/* The first triangle along o + t dir for t in (t0, t1); 0 if none. */
int render_mesh_hit(const render_mesh *m, const double o[3], const double dir[3], double t0, double t1,
                    render_hit *hit);
/* 1 if p sees along dir up to t1 past every triangle the ray enters a
 * solid through (crossings that leave a solid do not block). */
int render_mesh_visible(const render_mesh *m, const double p[3], const double dir[3], double t1);
/* c->sun_vis from c->tau_sun (after the sun sweep). */
snow_status render_build_sun_visibility(snow_render_ctx *c);

/* render_march.c: the per-pixel renderer and the tone curve. */
double render_phase_hg(double g, double cos_theta);
void render_background(const snow_render_ctx *c, const double dir[3], double out[3]);
double render_tone(double x);
uint8_t render_encode_srgb(double linear);

/* A pinhole camera in the voxel frame. */
typedef struct render_view {
    double origin[3];              /* pinhole, voxel frame */
    double forward[3], right[3], up[3];
    double tan_half;               /* tan(fov / 2) */
    int width, height;
} render_view;

/* render_camera.c: camera checks and rays. */
snow_status render_view_setup(const snow_render_ctx *c, const snow_render_camera *cam, render_view *v);
/* Unit direction of the ray through image point (px + sx, py + sy). */
void render_view_ray(const render_view *v, int px, int py, double sx, double sy, double dir[3]);

#endif
