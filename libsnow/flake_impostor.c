/* The whole-flake impostor (SPEC section 6, "Many flakes"): for each ray
 * direction node, orthographic rays over the flake's bounding disc give its
 * opacity area (integral of 1 - T over the image plane, flake radii^2) and,
 * for each light node, the opacity-weighted mean shade. A flake under ~2 px
 * is then drawn from two bilinear lookups instead of a march. Built from the
 * full texel; the improved type keeps a copy. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "flake_internal.h"

snow_status flake_texel_alloc_impostor(snow_flake_texel *t)
{
    t->imp_area = calloc(SNOW_FLAKE_DIRECTIONS, sizeof *t->imp_area);
    t->imp_shade = calloc((size_t)SNOW_FLAKE_DIRECTIONS * SNOW_FLAKE_DIRECTIONS, sizeof *t->imp_shade);
    SNOW_RETURN_IF(t->imp_area == NULL || t->imp_shade == NULL, SNOW_ERR_NOMEM,
                   "flake: out of memory for the impostor tables");
    return SNOW_OK;
}

static void perpendicular(const double w[3], double e1[3], double e2[3])
{
    int m = 0;
    for (int k = 1; k < 3; ++k)
        if (fabs(w[k]) < fabs(w[m])) m = k;
    double ax[3] = {0.0, 0.0, 0.0};
    ax[m] = 1.0;
    e1[0] = ax[1] * w[2] - ax[2] * w[1];
    e1[1] = ax[2] * w[0] - ax[0] * w[2];
    e1[2] = ax[0] * w[1] - ax[1] * w[0];
    double l = sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
    for (int k = 0; k < 3; ++k) e1[k] /= l;
    e2[0] = w[1] * e1[2] - w[2] * e1[1];
    e2[1] = w[2] * e1[0] - w[0] * e1[2];
    e2[2] = w[0] * e1[1] - w[1] * e1[0];
}

snow_status flake_build_impostor(snow_flake_texel *t, int rays, int threads)
{
    SNOW_FORWARD(flake_texel_alloc_impostor(t));
    const int n = t->n;
    const double step = 0.5 * t->h, cell = 2.0 * t->bound / rays;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int m = 0; m < SNOW_FLAKE_DIRECTIONS; ++m) {
        double w[3], e1[3], e2[3], view[3];
        flake_node_direction(m, w);
        perpendicular(w, e1, e2);
        for (int k = 0; k < 3; ++k) view[k] = -w[k];
        double acc[SNOW_FLAKE_DIRECTIONS] = {0.0}, area = 0.0;
        for (int a = 0; a < rays; ++a)
            for (int b = 0; b < rays; ++b) {
                double u = -t->bound + (a + 0.5) * cell, v = -t->bound + (b + 0.5) * cell;
                if (u * u + v * v > t->bound * t->bound) continue;
                double o[3], s0, s1;
                for (int k = 0; k < 3; ++k) o[k] = u * e1[k] + v * e2[k] - 2.0 * w[k];
                if (!flake_clip_box(o, w, &s0, &s1)) continue;
                double T = 1.0;
                for (double s = s0 + 0.5 * step; s < s1; s += step) {
                    int c[3], out = 0;
                    for (int k = 0; k < 3; ++k) {
                        c[k] = (int)floor((o[k] + s * w[k] + 1.0) / t->h);
                        if (c[k] < 0 || c[k] >= n) out = 1;
                    }
                    if (out) continue;
                    size_t vx = flake_vox(n, c[0], c[1], c[2]);
                    if (!t->occupied[vx]) continue;
                    double al = 1.0 - exp(-t->density[vx * SNOW_FLAKE_DIRECTIONS + m] * step);
                    if (al <= 0.0) continue;
                    const float *ax = &t->axis[3 * vx];
                    int side = ax[0] * view[0] + ax[1] * view[1] + ax[2] * view[2] >= 0.0 ? 0 : 1;
                    const float *hv = &t->shade[(vx * 2 + (size_t)side) * SNOW_FLAKE_DIRECTIONS];
                    double wgt = T * al;
                    for (int j = 0; j < SNOW_FLAKE_DIRECTIONS; ++j) acc[j] += wgt * hv[j];
                    T *= 1.0 - al;
                    if (T < FLAKE_MIN_TRANSMITTANCE) break;
                }
                area += 1.0 - T;
            }
        t->imp_area[m] = (float)(area * cell * cell);
        for (int j = 0; j < SNOW_FLAKE_DIRECTIONS; ++j)
            t->imp_shade[(size_t)m * SNOW_FLAKE_DIRECTIONS + j] = area > 0.0 ? (float)(acc[j] / area) : 0.0f;
    }
    return SNOW_OK;
}
