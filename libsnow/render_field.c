/* The snow density field of the renderer (SPEC section 7, "Density"):
 * smoothed occupancy with a 1-2 voxel surface band, bulk noise baked at the
 * voxel centres, surface grain evaluated per sample, the 8^3 empty-space
 * blocks and a blurred solid indicator for smooth object normals. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "render_internal.h"

/* The band: `smoothing` (sigma, voxels) sets how many [1 2 1]/4 passes blur
 * the occupancy (each adds variance 1/2); per sample, a smoothstep over
 * [0.2, 0.8] of the trilinear blurred occupancy makes the bulk dense again.
 * A flat face then ramps from 0 to 1 over about 1.5 sigma and one-voxel
 * terraces are rounded. The light sweeps take the smoothstep at the voxel
 * centres; because the blurred profile is odd-symmetric about a face and
 * so is the smoothstep about 0.5, their voxel sum (a slab's optical depth)
 * is exactly that of the voxels themselves. */
static const double BAND_LO = RENDER_BAND_LO, BAND_HI = RENDER_BAND_HI;

/* Noise offsets so the bulk and grain lattices do not line up with the grid
 * (a lattice point on every voxel centre would show the grid). */
static const double BULK_OFFSET[3] = {0.37, 0.71, 0.13};
static const double GRAIN_OFFSET[3] = {0.53, 0.29, 0.91};
static const double GRAIN_RATIO = 0.618034; /* second grain lattice's period, relative */
/* A fixed rotation of the grain coordinates (from the unit quaternion along
 * (0.9, 0.3, 0.2, 0.25)): the periodic lattice then repeats along no grid
 * axis. Orthonormal to 2e-16. */
static const double GRAIN_ROT[3][3] = {
    {0.79551122194513724, -0.32917705735660852, 0.50872817955112215},
    {0.5685785536159601, 0.69576059850374072, -0.43890274314214461},
    {-0.20947630922693269, 0.63840399002493764, 0.74064837905236902},
};

/* Mirror index (the scene continues beyond the faces, SPEC section 1), or -1
 * beyond the top face where the sky begins. */
static int mirror(int i, int n, int open_high)
{
    if (i < 0) i = -i - 1;
    if (i >= n) {
        if (open_high) return -1;
        i = 2 * n - i - 1;
    }
    return i < 0 ? 0 : (i >= n ? n - 1 : i);
}

/* Lines blurred together: TILE neighbours across the line, one 64-byte
 * cache line of floats for the y and z axes (their lines are strided). */
enum { BLUR_TILE = 16 };

/* In-place separable blur of a [nz][ny][nx] volume: `passes` of [1 2 1]/4
 * along each axis (a binomial kernel of 2 passes + 1 taps). Lines go in
 * tiles of BLUR_TILE neighbours, so the strided axes read whole cache lines,
 * and a pass touches only the span that can be non-zero (the tile's
 * non-zero span grown by one voxel a pass): outside it every value is and
 * stays 0, and inside the arithmetic is the same per element, so the result
 * is bitwise that of blurring every whole line, for any thread count. */
static snow_status blur(const snow_render_ctx *c, float *vol, int passes, int threads)
{
    if (passes < 1) return SNOW_OK;
    const int n[3] = {c->nx, c->ny, c->nz};
    const size_t stride[3] = {1, (size_t)c->nx, (size_t)c->nx * (size_t)c->ny};
    int longest = n[0] > n[1] ? n[0] : n[1];
    if (n[2] > longest) longest = n[2];
    for (int axis = 0; axis < 3; ++axis) {
        const int u = axis == 0 ? 1 : 0, w = axis == 2 ? 1 : 2;
        const int nu = n[u], nw = n[w], na = n[axis], open_high = axis == 2;
        const int tiles_u = (nu + BLUR_TILE - 1) / BLUR_TILE;
        const size_t tiles = (size_t)tiles_u * (size_t)nw;
        int failed = 0;
#pragma omp parallel num_threads(threads)
        {
            float *buf = malloc(2 * (size_t)longest * BLUR_TILE * sizeof(float));
            if (buf == NULL) {
#pragma omp atomic write
                failed = 1;
            }
#pragma omp for schedule(static)
            for (long long l = 0; l < (long long)tiles; ++l) {
                if (buf == NULL) continue;
                float *a = buf, *b = buf + (size_t)longest * BLUR_TILE;
                const int u0 = (int)(l % tiles_u) * BLUR_TILE;
                const int width = nu - u0 < BLUR_TILE ? nu - u0 : BLUR_TILE;
                const size_t base = (size_t)u0 * stride[u] + (size_t)(l / tiles_u) * stride[w];
                int lo = na, hi = -1;
                for (int i = 0; i < na; ++i) {
                    const float *src = vol + base + (size_t)i * stride[axis];
                    float *row = a + (size_t)i * BLUR_TILE;
                    int any = 0;
                    for (int t = 0; t < width; ++t) {
                        row[t] = src[(size_t)t * stride[u]];
                        any |= row[t] != 0.0f;
                    }
                    for (int t = width; t < BLUR_TILE; ++t) row[t] = 0.0f;
                    if (any) {
                        if (lo == na) lo = i;
                        hi = i;
                    }
                }
                /* Lines of zeros (open air) blur to zeros: skip them. */
                if (hi < 0) continue;
                memset(b, 0, (size_t)na * BLUR_TILE * sizeof(float));
                for (int p = 1; p <= passes; ++p) {
                    const int from = lo - p > 0 ? lo - p : 0, to = hi + p < na - 1 ? hi + p : na - 1;
                    for (int i = from; i <= to; ++i) {
                        int jl = mirror(i - 1, na, open_high), jh = mirror(i + 1, na, open_high);
                        const float *al = jl >= 0 ? a + (size_t)jl * BLUR_TILE : NULL;
                        const float *ah = jh >= 0 ? a + (size_t)jh * BLUR_TILE : NULL;
                        const float *ai = a + (size_t)i * BLUR_TILE;
                        float *bi = b + (size_t)i * BLUR_TILE;
                        for (int t = 0; t < BLUR_TILE; ++t)
                            bi[t] = 0.5f * ai[t] + 0.25f * ((al ? al[t] : 0.0f) + (ah ? ah[t] : 0.0f));
                    }
                    float *swap = a;
                    a = b;
                    b = swap;
                }
                const int from = lo - passes > 0 ? lo - passes : 0, to = hi + passes < na - 1 ? hi + passes : na - 1;
                for (int i = from; i <= to; ++i) {
                    float *dst = vol + base + (size_t)i * stride[axis];
                    const float *row = a + (size_t)i * BLUR_TILE;
                    for (int t = 0; t < width; ++t) dst[(size_t)t * stride[u]] = row[t];
                }
            }
            free(buf);
        }
        SNOW_RETURN_IF(failed, SNOW_ERR_NOMEM, "render: out of memory for the blur");
    }
    return SNOW_OK;
}

static double smoothstep(double lo, double hi, double x)
{
    double t = (x - lo) / (hi - lo);
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    return t * t * (3.0 - 2.0 * t);
}

static int is_opaque(uint8_t m) { return m == SNOW_OBJECT || m == SNOW_GROUND; }

/* A solid voxel touching snow counts as snow for the band, so the density
 * stays whole down to a stone face under the snow instead of thinning in
 * the last voxel (a bright seam at every contact otherwise). */
static int touches_snow(const snow_render_ctx *c, int x, int y, int z)
{
    for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                int i = x + dx, j = y + dy, k = z + dz;
                if (i < 0 || j < 0 || k < 0 || i >= c->nx || j >= c->ny || k >= c->nz) continue;
                if (c->material[render_index(c, i, j, k)] == SNOW_SNOW) return 1;
            }
    return 0;
}

double render_noise(const float *lattice, double x, double y, double z)
{
    const int mask = RENDER_NOISE_N - 1;
    double fx = floor(x), fy = floor(y), fz = floor(z);
    int ix = (int)((long long)fx & mask), iy = (int)((long long)fy & mask), iz = (int)((long long)fz & mask);
    double tx = x - fx, ty = y - fy, tz = z - fz;
    /* Quintic fade: C2 across lattice cells, so no creases in the shading. */
    tx = tx * tx * tx * (tx * (tx * 6.0 - 15.0) + 10.0);
    ty = ty * ty * ty * (ty * (ty * 6.0 - 15.0) + 10.0);
    tz = tz * tz * tz * (tz * (tz * 6.0 - 15.0) + 10.0);
    int jx = (ix + 1) & mask, jy = (iy + 1) & mask, jz = (iz + 1) & mask;
    const size_t N = RENDER_NOISE_N;
#define L(a, b, c3) ((double)lattice[((size_t)(c3) * N + (size_t)(b)) * N + (size_t)(a)])
    double x00 = L(ix, iy, iz) + tx * (L(jx, iy, iz) - L(ix, iy, iz));
    double x10 = L(ix, jy, iz) + tx * (L(jx, jy, iz) - L(ix, jy, iz));
    double x01 = L(ix, iy, jz) + tx * (L(jx, iy, jz) - L(ix, iy, jz));
    double x11 = L(ix, jy, jz) + tx * (L(jx, jy, jz) - L(ix, jy, jz));
#undef L
    double y0 = x00 + ty * (x10 - x00);
    double y1 = x01 + ty * (x11 - x01);
    return y0 + tz * (y1 - y0);
}

/* Corner indices and weights of the trilinear stencil at p along one axis,
 * clamped at the faces. */
static void stencil(double p, int n, int *i0, int *i1, double *f)
{
    double u = p - 0.5;
    double fl = floor(u);
    int i = (int)fl;
    *f = u - fl;
    *i0 = i < 0 ? 0 : (i >= n ? n - 1 : i);
    *i1 = i + 1 < 0 ? 0 : (i + 1 >= n ? n - 1 : i + 1);
}

/* The trilinear stencil of p inside the grid box; 0 (and nothing set) outside. */
static int field_stencil(const snow_render_ctx *c, const double p[3], int *x0, int *x1, int *y0, int *y1,
                         int *z0, int *z1, double *fx, double *fy, double *fz)
{
    if (p[0] < 0.0 || p[1] < 0.0 || p[2] < 0.0 || p[0] > c->nx || p[1] > c->ny || p[2] > c->nz) return 0;
    stencil(p[0], c->nx, x0, x1, fx);
    stencil(p[1], c->ny, y0, y1, fy);
    stencil(p[2], c->nz, z0, z1, fz);
    return 1;
}

double render_sample(const snow_render_ctx *c, const float *vol, const double p[3])
{
    int x0, x1, y0, y1, z0, z1;
    double fx, fy, fz;
    stencil(p[0], c->nx, &x0, &x1, &fx);
    stencil(p[1], c->ny, &y0, &y1, &fy);
    stencil(p[2], c->nz, &z0, &z1, &fz);
#define V(x, y, z) ((double)vol[render_index(c, x, y, z)])
    double a = V(x0, y0, z0) + fx * (V(x1, y0, z0) - V(x0, y0, z0));
    double b = V(x0, y1, z0) + fx * (V(x1, y1, z0) - V(x0, y1, z0));
    double d = V(x0, y0, z1) + fx * (V(x1, y0, z1) - V(x0, y0, z1));
    double e = V(x0, y1, z1) + fx * (V(x1, y1, z1) - V(x0, y1, z1));
#undef V
    double lo = a + fy * (b - a), hi = d + fy * (e - d);
    return lo + fz * (hi - lo);
}

double render_density(const snow_render_ctx *c, const double p[3])
{
    int x0, x1, y0, y1, z0, z1;
    double fx, fy, fz;
    if (!field_stencil(c, p, &x0, &x1, &y0, &y1, &z0, &z1, &fx, &fy, &fz)) return 0.0;
    const float *f = c->field;
    const size_t i000 = 2 * render_index(c, x0, y0, z0), i100 = 2 * render_index(c, x1, y0, z0);
    const size_t i010 = 2 * render_index(c, x0, y1, z0), i110 = 2 * render_index(c, x1, y1, z0);
    const size_t i001 = 2 * render_index(c, x0, y0, z1), i101 = 2 * render_index(c, x1, y0, z1);
    const size_t i011 = 2 * render_index(c, x0, y1, z1), i111 = 2 * render_index(c, x1, y1, z1);
    double w000 = (1 - fx) * (1 - fy) * (1 - fz), w100 = fx * (1 - fy) * (1 - fz);
    double w010 = (1 - fx) * fy * (1 - fz), w110 = fx * fy * (1 - fz);
    double w001 = (1 - fx) * (1 - fy) * fz, w101 = fx * (1 - fy) * fz;
    double w011 = (1 - fx) * fy * fz, w111 = fx * fy * fz;
    double blurred = w000 * f[i000] + w100 * f[i100] + w010 * f[i010] + w110 * f[i110] + w001 * f[i001] +
                     w101 * f[i101] + w011 * f[i011] + w111 * f[i111];
    if (!(blurred > BAND_LO)) return 0.0;
    /* The band after the interpolation: the surface is then a level set of
     * the smooth blurred field. Interpolating the banded values instead
     * shows every voxel of the surface as a knit-like pattern. */
    double rho0 = smoothstep(BAND_LO, BAND_HI, blurred);
    const snow_render_def *d = &c->def;
    double factor = 1.0;
    if (d->bulk_amplitude > 0.0) {
        double nb = w000 * f[i000 + 1] + w100 * f[i100 + 1] + w010 * f[i010 + 1] + w110 * f[i110 + 1] +
                    w001 * f[i001 + 1] + w101 * f[i101 + 1] + w011 * f[i011 + 1] + w111 * f[i111 + 1];
        factor += d->bulk_amplitude * nb;
    }
    /* The grain lives in the band only: 4 rho0 (1 - rho0) is 0 in the bulk. */
    double band = 4.0 * rho0 * (1.0 - rho0);
    if (d->grain_amplitude > 0.0 && band > 0.0) {
        /* Two lattices, rotated (R and its transpose) and at periods in the
         * ratio 1 : GRAIN_RATIO, averaged: one value-noise lattice alone
         * shows its cells as a regular knit on a flat cap. */
        double q[3], s[3];
        for (int r = 0; r < 3; ++r) {
            q[r] = (GRAIN_ROT[r][0] * p[0] + GRAIN_ROT[r][1] * p[1] + GRAIN_ROT[r][2] * p[2]) / d->grain_period +
                   GRAIN_OFFSET[r];
            s[r] = (GRAIN_ROT[0][r] * p[0] + GRAIN_ROT[1][r] * p[1] + GRAIN_ROT[2][r] * p[2]) /
                   (GRAIN_RATIO * d->grain_period);
        }
        double grain = 0.5 * (render_noise(c->noise, q[0], q[1], q[2]) + render_noise(c->noise, s[0], s[1], s[2]));
        factor += d->grain_amplitude * band * grain;
    }
    return factor > 0.0 ? rho0 * factor : 0.0;
}

double render_sigma_smooth(const snow_render_ctx *c, const double p[3])
{
    int x0, x1, y0, y1, z0, z1;
    double fx, fy, fz;
    if (!field_stencil(c, p, &x0, &x1, &y0, &y1, &z0, &z1, &fx, &fy, &fz)) return 0.0;
    const float *f = c->field;
    double b = 0.0, nb = 0.0;
    const int xs[2] = {x0, x1}, ys[2] = {y0, y1}, zs[2] = {z0, z1};
    const double wx[2] = {1 - fx, fx}, wy[2] = {1 - fy, fy}, wz[2] = {1 - fz, fz};
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i) {
                size_t at = 2 * render_index(c, xs[i], ys[j], zs[k]);
                double w = wx[i] * wy[j] * wz[k];
                b += w * f[at];
                nb += w * f[at + 1];
            }
    if (!(b > BAND_LO)) return 0.0;
    double factor = 1.0 + c->def.bulk_amplitude * nb;
    return factor > 0.0 ? c->def.optical_depth * smoothstep(BAND_LO, BAND_HI, b) * factor : 0.0;
}

/* Antiderivative over the blurred occupancy o of the band's shape
 * smoothstep(LO, HI, o): 0 below the band, (HI - LO)(x^3 - x^4/2) in it
 * (x = (o - LO)/(HI - LO)), (HI - LO)/2 + (o - HI) above. */
static double band_antiderivative(double o)
{
    const double w = BAND_HI - BAND_LO;
    if (o <= BAND_LO) return 0.0;
    if (o >= BAND_HI) return 0.5 * w + (o - BAND_HI);
    const double x = (o - BAND_LO) / w;
    return w * x * x * x * (1.0 - 0.5 * x);
}

double render_depth_fraction(double oa, double ob, double r)
{
    if (!(r > 0.0)) return 0.0;
    if (!(r < 1.0)) return 1.0;
    if (oa <= BAND_LO && ob <= BAND_LO) return r;
    /* Along the segment o is linear, so the integral of the band's shape
     * is a difference of antiderivatives: exact, no quadrature. The bulk
     * noise (a factor 1 +- 0.25 varying over 4 voxels) is left out of the
     * weights: they stay exact for a noise-free face and convex always. */
    const double d = ob - oa;
    if (fabs(d) < 1e-9) return r;
    const double g0 = band_antiderivative(oa);
    const double whole = band_antiderivative(ob) - g0;
    if (!(fabs(whole) > 1e-12)) return r;
    return (band_antiderivative(oa + d * r) - g0) / whole;
}

/* Lattice values uniform in [-1, 1], four per Philox draw. */
static void build_noise(snow_render_ctx *c)
{
    const size_t n = (size_t)RENDER_NOISE_N * RENDER_NOISE_N * RENDER_NOISE_N;
    for (size_t i = 0; i < n; i += 4) {
        uint32_t w[4];
        snow_rng_u32x4(c->def.seed, RENDER_TAG_NOISE << 32, (uint64_t)(i / 4), w);
        for (int k = 0; k < 4; ++k) c->noise[i + (size_t)k] = (float)((double)w[k] * (2.0 / 4294967296.0) - 1.0);
    }
}

/* Marks the blocks holding opaque voxels, and the blocks whose samples can
 * reach voxel density: a sample in cell w reads voxels w-1..w+1, so a dense
 * voxel v marks the blocks of v-1..v+1. Also finds the snow's box. */
static void build_blocks(snow_render_ctx *c)
{
    int lo[3] = {c->nx, c->ny, c->nz}, hi[3] = {-1, -1, -1};
    const int n[3] = {c->nx, c->ny, c->nz};
    for (int z = 0; z < c->nz; ++z)
        for (int y = 0; y < c->ny; ++y)
            for (int x = 0; x < c->nx; ++x) {
                size_t i = render_index(c, x, y, z);
                if (is_opaque(c->material[i]))
                    c->opaque_block[((size_t)(z / RENDER_BLOCK) * c->by + y / RENDER_BLOCK) * c->bx +
                                    x / RENDER_BLOCK] = 1;
                if (!(c->field[2 * i] > (float)BAND_LO)) continue;
                const int v[3] = {x, y, z};
                int b0[3], b1[3];
                for (int a = 0; a < 3; ++a) {
                    int l = v[a] - 1 < 0 ? 0 : v[a] - 1, h = v[a] + 1 >= n[a] ? n[a] - 1 : v[a] + 1;
                    if (l < lo[a]) lo[a] = l;
                    if (h > hi[a]) hi[a] = h;
                    b0[a] = l / RENDER_BLOCK;
                    b1[a] = h / RENDER_BLOCK;
                }
                for (int bz = b0[2]; bz <= b1[2]; ++bz)
                    for (int by = b0[1]; by <= b1[1]; ++by)
                        for (int bx = b0[0]; bx <= b1[0]; ++bx)
                            c->block[((size_t)bz * c->by + by) * c->bx + bx] = 1;
            }
    for (int a = 0; a < 3; ++a) {
        c->snow_lo[a] = lo[a];
        c->snow_hi[a] = hi[a] + 1;
    }
}

/* block_free by growing cubes: an unmarked block has radius r + 1 if it had
 * radius r and so did its 26 neighbours (blocks beyond the grid count as
 * free: the march never samples there). Lets a ray in open air jump out of
 * the whole free cube at once instead of block by block. */
static void build_block_free(snow_render_ctx *c)
{
    const int bx = c->bx, by = c->by, bz = c->bz;
    uint8_t *f = c->block_free;
    for (size_t i = 0; i < (size_t)bx * by * bz; ++i) f[i] = c->block[i] ? 0 : 1;
    for (int r = 1; r < RENDER_FREE_MAX; ++r) {
        int grew = 0;
        /* In place is safe: a block only grows from r to r + 1, and the test
         * below asks for >= r, which a grown neighbour still meets. */
        for (int z = 0; z < bz; ++z)
            for (int y = 0; y < by; ++y)
                for (int x = 0; x < bx; ++x) {
                    uint8_t *here = &f[((size_t)z * by + y) * bx + x];
                    if (*here != r) continue;
                    int ok = 1;
                    for (int dz = -1; dz <= 1 && ok; ++dz)
                        for (int dy = -1; dy <= 1 && ok; ++dy)
                            for (int dx = -1; dx <= 1 && ok; ++dx) {
                                int i = x + dx, j = y + dy, k = z + dz;
                                if (i < 0 || j < 0 || k < 0 || i >= bx || j >= by || k >= bz) continue;
                                if (f[((size_t)k * by + j) * bx + i] < r) ok = 0;
                            }
                    if (ok) {
                        *here = (uint8_t)(r + 1);
                        grew = 1;
                    }
                }
        if (!grew) break;
    }
}

/* The 0/1 indicators before the blur: snow (with the opaque voxels touching
 * it if `contact`) into occ, opaque voxels into solid; either may be NULL. */
static void fill_indicators(const snow_render_ctx *c, int contact, float *occ, float *solid, int threads)
{
    /* Rows (y, z) holding snow: an opaque voxel with no such row among its
     * nine neighbouring rows touches no snow (the bulk of the ground). If
     * the flags cannot be had, every voxel is tested. */
    uint8_t *row_snow = contact && occ ? malloc((size_t)c->ny * (size_t)c->nz) : NULL;
    if (row_snow != NULL) {
#pragma omp parallel for schedule(static) num_threads(threads)
        for (int r = 0; r < c->ny * c->nz; ++r) {
            const uint8_t *m = c->material + (size_t)r * (size_t)c->nx;
            uint8_t any = 0;
            for (int x = 0; x < c->nx; ++x) any |= m[x] == SNOW_SNOW;
            row_snow[r] = any;
        }
    }
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int z = 0; z < c->nz; ++z)
        for (int y = 0; y < c->ny; ++y) {
            int near = row_snow == NULL;
            for (int dz = -1; dz <= 1 && !near; ++dz)
                for (int dy = -1; dy <= 1 && !near; ++dy) {
                    int j = y + dy, k = z + dz;
                    near = j >= 0 && k >= 0 && j < c->ny && k < c->nz && row_snow[(size_t)k * (size_t)c->ny + (size_t)j];
                }
            for (int x = 0; x < c->nx; ++x) {
                size_t i = render_index(c, x, y, z);
                uint8_t m = c->material[i];
                if (occ)
                    occ[i] = (m == SNOW_SNOW || (contact && near && is_opaque(m) && touches_snow(c, x, y, z))) ? 1.0f
                                                                                                                : 0.0f;
                if (solid) solid[i] = is_opaque(m) ? 1.0f : 0.0f;
            }
        }
    free(row_snow);
}

/* Variance 1/2 per pass: sigma^2 = passes / 2. */
static int smoothing_passes(double sigma) { return (int)lround(2.0 * sigma * sigma); }

snow_status render_blurred_indicator(const snow_grid *grid, render_indicator what, double smoothing, int threads,
                                     float *out)
{
    snow_render_ctx c;
    memset(&c, 0, sizeof c);
    snow_grid_shape(grid, &c.nx, &c.ny, &c.nz);
    /* Only read: fill_indicators and blur never write the materials. */
    c.material = (uint8_t *)snow_grid_material_const(grid);
    fill_indicators(&c, what == RENDER_SNOW_AND_CONTACT, what == RENDER_SOLID ? NULL : out,
                    what == RENDER_SOLID ? out : NULL, threads);
    return blur(&c, out, what == RENDER_SOLID ? 2 : smoothing_passes(smoothing), threads);
}

snow_status render_build_field(snow_render_ctx *c, const snow_grid *grid, int threads)
{
    const size_t n = (size_t)c->count;
    memcpy(c->material, snow_grid_material_const(grid), n);
    float *occ = malloc(n * sizeof(float));
    SNOW_RETURN_IF(occ == NULL, SNOW_ERR_NOMEM, "render: out of memory for the density field");
    fill_indicators(c, 1, occ, c->solid, threads);
    snow_status rc = blur(c, occ, smoothing_passes(c->def.smoothing), threads);
    /* Object normals: sigma 1 whatever the snow's band. */
    if (rc == SNOW_OK) rc = blur(c, c->solid, 2, threads);
    if (rc != SNOW_OK) {
        free(occ);
        return rc;
    }
    build_noise(c);
    const snow_render_def *d = &c->def;
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int z = 0; z < c->nz; ++z)
        for (int y = 0; y < c->ny; ++y)
            for (int x = 0; x < c->nx; ++x) {
                size_t i = render_index(c, x, y, z);
                double rho0 = smoothstep(BAND_LO, BAND_HI, occ[i]);
                double nb = render_noise(c->noise, (x + 0.5) / d->bulk_period + BULK_OFFSET[0],
                                         (y + 0.5) / d->bulk_period + BULK_OFFSET[1],
                                         (z + 0.5) / d->bulk_period + BULK_OFFSET[2]);
                c->field[2 * i] = occ[i];
                c->field[2 * i + 1] = (float)nb;
                double f = 1.0 + d->bulk_amplitude * nb;
                c->sigma[i] = is_opaque(c->material[i]) ? 0.0f
                                                        : (float)(d->optical_depth * rho0 * (f > 0.0 ? f : 0.0));
            }
    free(occ);
    build_blocks(c);
    build_block_free(c);
    return SNOW_OK;
}
