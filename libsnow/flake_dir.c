/* The fixed direction set of the density and shade spheres (SPEC section 6,
 * "Directions"): per hemisphere an 8x8 octahedral map. A direction w with
 * w_z >= 0 maps to p = (w_x, w_y) / (|w_x| + |w_y| + |w_z|) in the diamond
 * |p_x| + |p_y| <= 1, rotated by 45 degrees to the square u = p_x + p_y,
 * v = p_x - p_y in [-1, 1]^2; nodes sit on the 8x8 lattice of that square
 * (its border is the equator), values in between are bilinear. Weights
 * depend on the direction only, so a ray computes them once per flake.
 * Also the folds of the hexagonal symmetry (D6h) used by the improved type. */
#include <math.h>

#include "flake_internal.h"

static const double SQRT3 = 1.7320508075688772;
static const double HALF_SQRT3 = 0.8660254037844386;

void flake_node_direction(int node, double out[3])
{
    int lower = node >= SNOW_FLAKE_HEMI_DIRECTIONS;
    int k = lower ? node - SNOW_FLAKE_HEMI_DIRECTIONS : node;
    int i = k / SNOW_FLAKE_DIR_SIDE, j = k % SNOW_FLAKE_DIR_SIDE;
    /* (2i - 7) / 7: exactly antisymmetric, so opposite nodes are exact negatives. */
    const double cells = SNOW_FLAKE_DIR_SIDE - 1;
    double u = (2 * i - (SNOW_FLAKE_DIR_SIDE - 1)) / cells, v = (2 * j - (SNOW_FLAKE_DIR_SIDE - 1)) / cells;
    double px = 0.5 * (u + v), py = 0.5 * (u - v);
    double pz = 1.0 - fabs(px) - fabs(py);
    if (pz < 0.0) pz = 0.0;
    double len = sqrt(px * px + py * py + pz * pz);
    out[0] = px / len;
    out[1] = py / len;
    out[2] = (lower ? -pz : pz) / len;
}

int flake_node_opposite(int node)
{
    int lower = node >= SNOW_FLAKE_HEMI_DIRECTIONS;
    int k = lower ? node - SNOW_FLAKE_HEMI_DIRECTIONS : node;
    int i = k / SNOW_FLAKE_DIR_SIDE, j = k % SNOW_FLAKE_DIR_SIDE;
    int o = (SNOW_FLAKE_DIR_SIDE - 1 - i) * SNOW_FLAKE_DIR_SIDE + (SNOW_FLAKE_DIR_SIDE - 1 - j);
    return lower ? o : o + SNOW_FLAKE_HEMI_DIRECTIONS;
}

static void hemi_weights(const double w[3], int base, int idx[4], double wt[4])
{
    double s = fabs(w[0]) + fabs(w[1]) + fabs(w[2]);
    double px = w[0] / s, py = w[1] / s;
    const double cells = SNOW_FLAKE_DIR_SIDE - 1;
    double fu = 0.5 * (px + py + 1.0) * cells, fv = 0.5 * (px - py + 1.0) * cells;
    if (fu < 0.0) fu = 0.0;
    if (fu > cells) fu = cells;
    if (fv < 0.0) fv = 0.0;
    if (fv > cells) fv = cells;
    int i0 = (int)fu, j0 = (int)fv;
    if (i0 > SNOW_FLAKE_DIR_SIDE - 2) i0 = SNOW_FLAKE_DIR_SIDE - 2;
    if (j0 > SNOW_FLAKE_DIR_SIDE - 2) j0 = SNOW_FLAKE_DIR_SIDE - 2;
    double a = fu - i0, b = fv - j0;
    int k = base + i0 * SNOW_FLAKE_DIR_SIDE + j0;
    idx[0] = k, wt[0] = (1.0 - a) * (1.0 - b);
    idx[1] = k + SNOW_FLAKE_DIR_SIDE, wt[1] = a * (1.0 - b);
    idx[2] = k + 1, wt[2] = (1.0 - a) * b;
    idx[3] = k + SNOW_FLAKE_DIR_SIDE + 1, wt[3] = a * b;
}

void flake_dir_weights(const double w[3], int idx[4], double wt[4])
{
    hemi_weights(w, w[2] < 0.0 ? SNOW_FLAKE_HEMI_DIRECTIONS : 0, idx, wt);
}

void flake_dir_weights_even(const double w[3], int idx[4], double wt[4])
{
    if (w[2] < 0.0) {
        double m[3] = {-w[0], -w[1], -w[2]};
        hemi_weights(m, 0, idx, wt);
    } else {
        hemi_weights(w, 0, idx, wt);
    }
}

/* Reflections across the lines at 60 and 30 degrees in the xy plane. */
static void reflect60(double *x, double *y)
{
    double a = -0.5 * *x + HALF_SQRT3 * *y, b = HALF_SQRT3 * *x + 0.5 * *y;
    *x = a, *y = b;
}

static void reflect30(double *x, double *y)
{
    double a = 0.5 * *x + HALF_SQRT3 * *y, b = HALF_SQRT3 * *x - 0.5 * *y;
    *x = a, *y = b;
}

/* Fold bits: 1 x-mirror, 2 y-mirror, 4 z-mirror, 8 the 60-degree
 * reflection, 16 the 30-degree one, applied in that order. Every point ends
 * in 0 <= phi <= 30 degrees, z >= 0. */
int flake_fold_point(const double p[3], double q[3])
{
    int code = 0;
    double x = p[0], y = p[1], z = p[2];
    if (x < 0.0) x = -x, code |= 1;
    if (y < 0.0) y = -y, code |= 2;
    if (z < 0.0) z = -z, code |= 4;
    if (y > SQRT3 * x) reflect60(&x, &y), code |= 8;
    if (SQRT3 * y > x) reflect30(&x, &y), code |= 16;
    q[0] = x, q[1] = y, q[2] = z;
    return code;
}

void flake_fold_vector(int code, const double v[3], double out[3])
{
    double x = v[0], y = v[1], z = v[2];
    if (code & 1) x = -x;
    if (code & 2) y = -y;
    if (code & 4) z = -z;
    if (code & 8) reflect60(&x, &y);
    if (code & 16) reflect30(&x, &y);
    out[0] = x, out[1] = y, out[2] = z;
}

snow_status snow_flake_direction(int node, double out[3])
{
    SNOW_RETURN_IF(node < 0 || node >= SNOW_FLAKE_DIRECTIONS, SNOW_ERR_ARGUMENT,
                   "flake: direction node = %d is outside the allowed range 0..%d", node,
                   SNOW_FLAKE_DIRECTIONS - 1);
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "flake: direction output is NULL");
    flake_node_direction(node, out);
    return SNOW_OK;
}
