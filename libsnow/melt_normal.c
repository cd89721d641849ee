/* The surface geometry of a snow voxel from the surface, not from the voxel
 * staircase (docs/melt.md, "Surface geometry"): the normal is the gradient
 * of a Gaussian-blurred solid occupancy, and the exposure B is the thesis's
 * face count of the plane with that normal, averaged over its staircase.
 *
 * Why a blur of sigma = 2 voxels cut at +-4: on digital planes of 0-50
 * degrees it gives normals within 4.2 degrees of the true ones (mean 1.4);
 * a Sobel of the occupancy (3^3) is off by up to 22 degrees, sigma = 1.5 by
 * 6.4 (bench/melt/normals.py, bench/results/melt_normals.csv). */
#include <math.h>

#include "melt_internal.h"

/* exp(-i^2 / (2 sigma^2)) for i = -4..4, sigma = 2. */
static const double W[2 * MELT_NORMAL_RADIUS + 1] = {
    0.1353352832366127, 0.32465246735834974, 0.6065306597126334, 0.8824969025845955, 1.0,
    0.8824969025845955, 0.6065306597126334, 0.32465246735834974, 0.1353352832366127};

static int clampi(int v, int hi) { return v < 0 ? 0 : v > hi ? hi : v; }

/* The row sums of one window row of solid flags b[0..2R] (the same
 * expressions in the same order as melt_normal's loop, so a table gives
 * the same bits). */
static void row_sums(const int b[2 * MELT_NORMAL_RADIUS + 1], double *s0, double *s1)
{
    enum { R = MELT_NORMAL_RADIUS };
    double a0 = W[R] * b[R], a1 = 0.0;
    for (int i = 1; i <= R; ++i) {
        a0 += W[R + i] * (b[R + i] + b[R - i]);
        a1 += i * W[R + i] * (b[R + i] - b[R - i]);
    }
    *s0 = a0;
    *s1 = a1;
}

/* The sums of one window plane from its rows' sums (the weights along y). */
static void plane_sums(const double s0[2 * MELT_NORMAL_RADIUS + 1], const double s1[2 * MELT_NORMAL_RADIUS + 1],
                       double *p0, double *px, double *py)
{
    enum { R = MELT_NORMAL_RADIUS };
    double q0 = W[R] * s0[R], qx = W[R] * s1[R], qy = 0.0;
    for (int i = 1; i <= R; ++i) {
        q0 += W[R + i] * (s0[R + i] + s0[R - i]);
        qx += W[R + i] * (s1[R + i] + s1[R - i]);
        qy += i * W[R + i] * (s0[R + i] - s0[R - i]);
    }
    *p0 = q0;
    *px = qx;
    *py = qy;
}

void melt_rows_init(melt_rows *r, const uint8_t *occ)
{
    enum { R = MELT_NORMAL_RADIUS, FULL = (1 << (2 * R + 1)) - 1 };
    r->occ = occ;
    for (int p = 0; p <= FULL; ++p) {
        int b[2 * R + 1];
        for (int i = 0; i <= 2 * R; ++i) b[i] = p >> i & 1;
        row_sums(b, &r->s0[p], &r->s1[p]);
    }
    /* A plane of the window that is solid throughout, as melt_normal would sum it. */
    double s0[2 * R + 1], s1[2 * R + 1];
    for (int i = 0; i <= 2 * R; ++i) {
        s0[i] = r->s0[FULL];
        s1[i] = r->s1[FULL];
    }
    plane_sums(s0, s1, &r->full[0], &r->full[1], &r->full[2]);
}

void melt_normal(const uint8_t *mat, const melt_rows *rows, int nx, int ny, int nz, int x, int y, int z, double n[3])
{
    enum { R = MELT_NORMAL_RADIUS };
    /* Columns of the window, mirrored at the sides (the voxel itself, as the
     * 6-neighbour rule of the rest of the stage). */
    int xs[2 * R + 1];
    for (int i = -R; i <= R; ++i) xs[i + R] = clampi(x + i, nx - 1);
    const int interior = x >= R && x < nx - R;
    /* Interior rows from the bit grid: the row's 2R + 1 bits index the table. */
    const uint8_t *occ = rows != NULL && interior ? rows->occ : NULL;
    /* First moment of the solid in the window, sum w(v - c) occ(v) (v - c):
     * it points into the solid. The weight is separable, so per row the sums
     * of w and i w, per plane those of the rows; mirrored pairs are
     * subtracted first, so a symmetric window gives exactly zero. */
    enum { FULL = (1 << (2 * R + 1)) - 1 };
    double p0[2 * R + 1], px[2 * R + 1], py[2 * R + 1];
    for (int dz = -R; dz <= R; ++dz) {
        int zz = z + dz;
        p0[dz + R] = px[dz + R] = py[dz + R] = 0.0;
        if (zz >= nz) continue; /* air above the top */
        zz = zz < 0 ? 0 : zz;
        double s0[2 * R + 1], s1[2 * R + 1];
        if (occ != NULL) {
            /* Most planes of a surface voxel's window are air throughout or
             * solid throughout: their sums are 0 or rows->full, the same
             * bits the rows would give. */
            uint32_t p[2 * R + 1], any = 0, all = FULL;
            for (int dy = -R; dy <= R; ++dy) {
                int64_t i0 = ((int64_t)zz * ny + clampi(y + dy, ny - 1)) * nx + x - R;
                uint32_t v = (uint32_t)occ[i0 >> 3] | (uint32_t)occ[(i0 >> 3) + 1] << 8;
                p[dy + R] = v >> (i0 & 7) & FULL;
                any |= p[dy + R];
                all &= p[dy + R];
            }
            if (any == 0) continue;
            if (all == FULL) {
                p0[dz + R] = rows->full[0];
                px[dz + R] = rows->full[1];
                py[dz + R] = rows->full[2];
                continue;
            }
            for (int i = 0; i <= 2 * R; ++i) {
                s0[i] = rows->s0[p[i]];
                s1[i] = rows->s1[p[i]];
            }
            plane_sums(s0, s1, &p0[dz + R], &px[dz + R], &py[dz + R]);
            continue;
        }
        for (int dy = -R; dy <= R; ++dy) {
            int64_t start = ((int64_t)zz * ny + clampi(y + dy, ny - 1)) * nx;
            const uint8_t *row = mat + start;
            int b[2 * R + 1];
            if (interior) {
                for (int i = 0; i <= 2 * R; ++i) b[i] = row[x - R + i] != SNOW_AIR;
            } else {
                for (int i = 0; i <= 2 * R; ++i) b[i] = row[xs[i]] != SNOW_AIR;
            }
            row_sums(b, &s0[dy + R], &s1[dy + R]);
        }
        plane_sums(s0, s1, &p0[dz + R], &px[dz + R], &py[dz + R]);
    }
    double mx = W[R] * px[R], my = W[R] * py[R], mz = 0.0;
    for (int i = 1; i <= R; ++i) {
        mx += W[R + i] * (px[R + i] + px[R - i]);
        my += W[R + i] * (py[R + i] + py[R - i]);
        mz += i * W[R + i] * (p0[R + i] - p0[R - i]);
    }
    double len = sqrt(mx * mx + my * my + mz * mz);
    if (len == 0.0) {
        n[0] = n[1] = 0.0;
        n[2] = 1.0;
        return;
    }
    n[0] = -mx / len;
    n[1] = -my / len;
    n[2] = -mz / len;
}

double melt_exposure(uint8_t mask, const double n[3])
{
    int both = 0, one = 0;
    for (int a = 0; a < 3; ++a) {
        int lo = mask >> (2 * a) & 1, hi = mask >> (2 * a + 1) & 1;
        both += lo & hi;
        one += lo ^ hi;
    }
    if (both > 0) {
        int b = 2 * both + (one > 0);
        return b > 5 ? 5.0 : (double)b;
    }
    /* A plane with normal n has |n|_inf surface voxels and |n|_1 air faces
     * per unit area (its projections on the axes). */
    double ax = fabs(n[0]), ay = fabs(n[1]), az = fabs(n[2]);
    double inf = ax > ay ? ax : ay;
    inf = az > inf ? az : inf;
    return (ax + ay + az) / inf;
}
