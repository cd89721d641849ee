/* Texel lookups and the march through one flake (SPEC section 6,
 * "Rendering"). A ray is transformed into the flake frame once; its
 * direction weights (density over the ray direction, shade over the light
 * direction) are computed once per fold code of the hexagonal wedge and
 * reused by every sample of the march. */
#include <math.h>
#include <string.h>

#include "flake_internal.h"

void flake_ray_init(flake_ray *r, const snow_flake_texel *t, const double dir[3], const double light[3])
{
    r->t = t;
    memcpy(r->dir, dir, sizeof r->dir);
    memcpy(r->light, light, sizeof r->light);
    for (int c = 0; c < FLAKE_FOLDS; ++c) r->cache[c].valid = 0;
}

static const flake_dir_cache *cache_for(flake_ray *r, int code)
{
    flake_dir_cache *c = &r->cache[code];
    if (c->valid) return c;
    double d[3], l[3];
    flake_fold_vector(code, r->dir, d);
    flake_fold_vector(code, r->light, l);
    if (r->t->compressed) flake_dir_weights_even(d, c->d_idx, c->d_wt);
    else flake_dir_weights(d, c->d_idx, c->d_wt);
    flake_dir_weights(l, c->l_idx, c->l_wt);
    for (int k = 0; k < 3; ++k) c->view[k] = -d[k];
    c->valid = 1;
    return c;
}

int flake_ray_sample(flake_ray *r, const double p[3], double *density, double *shade)
{
    const snow_flake_texel *t = r->t;
    const int n = t->n;
    if (!t->compressed) {
        int c[3];
        for (int a = 0; a < 3; ++a) {
            c[a] = (int)floor((p[a] + 1.0) / t->h);
            if (c[a] < 0 || c[a] >= n) return 0;
        }
        size_t v = flake_vox(n, c[0], c[1], c[2]);
        if (!t->occupied[v]) return 0;
        const flake_dir_cache *dc = cache_for(r, 0);
        const float *dv = &t->density[v * SNOW_FLAKE_DIRECTIONS];
        double d = dc->d_wt[0] * dv[dc->d_idx[0]] + dc->d_wt[1] * dv[dc->d_idx[1]] +
                   dc->d_wt[2] * dv[dc->d_idx[2]] + dc->d_wt[3] * dv[dc->d_idx[3]];
        const float *ax = &t->axis[3 * v];
        int side = ax[0] * dc->view[0] + ax[1] * dc->view[1] + ax[2] * dc->view[2] >= 0.0 ? 0 : 1;
        const float *hv = &t->shade[(v * 2 + (size_t)side) * SNOW_FLAKE_DIRECTIONS];
        *shade = dc->l_wt[0] * hv[dc->l_idx[0]] + dc->l_wt[1] * hv[dc->l_idx[1]] + dc->l_wt[2] * hv[dc->l_idx[2]] +
                 dc->l_wt[3] * hv[dc->l_idx[3]];
        *density = d;
        return 1;
    }
    double q[3];
    int code = 0;
    if (t->symmetric) code = flake_fold_point(p, q);
    else memcpy(q, p, sizeof q);
    int c[3];
    const int m = n - t->offset;
    for (int a = 0; a < 3; ++a) {
        c[a] = (int)floor((q[a] + 1.0) / t->h) - t->offset;
        if (c[a] < 0 || c[a] >= m) return 0;
    }
    int32_t bi = t->brick_index[((size_t)(c[2] / SNOW_FLAKE_BRICK) * t->nb + (size_t)(c[1] / SNOW_FLAKE_BRICK)) * t->nb +
                                (size_t)(c[0] / SNOW_FLAKE_BRICK)];
    if (bi < 0) return 0;
    int local = ((c[2] % SNOW_FLAKE_BRICK) * SNOW_FLAKE_BRICK + c[1] % SNOW_FLAKE_BRICK) * SNOW_FLAKE_BRICK +
                c[0] % SNOW_FLAKE_BRICK;
    const uint8_t *rec =
        t->brick_data + ((size_t)bi * SNOW_FLAKE_BRICK * SNOW_FLAKE_BRICK * SNOW_FLAKE_BRICK + (size_t)local) *
                            FLAKE_VOXEL_BYTES;
    const flake_dir_cache *dc = cache_for(r, code);
    const uint8_t *al = rec + FLAKE_VOXEL_ALPHA;
    double d = 0.0;
    for (int k = 0; k < 4; ++k) d += dc->d_wt[k] * t->tau_lut[al[dc->d_idx[k]]] * t->inv_chord[dc->d_idx[k]];
    const int8_t *ax = (const int8_t *)(rec + FLAKE_VOXEL_AXIS);
    int side = ax[0] * dc->view[0] + ax[1] * dc->view[1] + ax[2] * dc->view[2] >= 0.0 ? 0 : 1;
    const uint8_t *hv = rec + FLAKE_VOXEL_SHADE + side * SNOW_FLAKE_DIRECTIONS;
    *shade = t->shade_scale * (dc->l_wt[0] * hv[dc->l_idx[0]] + dc->l_wt[1] * hv[dc->l_idx[1]] +
                               dc->l_wt[2] * hv[dc->l_idx[2]] + dc->l_wt[3] * hv[dc->l_idx[3]]);
    *density = d;
    return 1;
}

int flake_ray_box(const double o[3], const double d[3], const double lo[3], const double hi[3], double *t0,
                  double *t1)
{
    double a = -INFINITY, b = INFINITY;
    for (int k = 0; k < 3; ++k) {
        if (d[k] == 0.0) {
            if (o[k] < lo[k] || o[k] > hi[k]) return 0;
            continue;
        }
        double u = (lo[k] - o[k]) / d[k], v = (hi[k] - o[k]) / d[k];
        if (u > v) {
            double w = u;
            u = v, v = w;
        }
        if (u > a) a = u;
        if (v < b) b = v;
    }
    *t0 = a, *t1 = b;
    return a < b;
}

int flake_clip_box(const double o[3], const double d[3], double *s0, double *s1)
{
    static const double lo[3] = {-1.0, -1.0, -1.0}, hi[3] = {1.0, 1.0, 1.0};
    return flake_ray_box(o, d, lo, hi, s0, s1);
}

void flake_march(flake_ray *r, const double o[3], double s0, double s1, double step, double offset, double *T,
                 double *sun, double *opacity)
{
    double tr = *T, su = *sun, op = *opacity;
    for (double s = s0 + offset * step; s < s1; s += step) {
        double p[3] = {o[0] + s * r->dir[0], o[1] + s * r->dir[1], o[2] + s * r->dir[2]};
        double dens, sh;
        if (!flake_ray_sample(r, p, &dens, &sh) || !(dens > 0.0)) continue;
        double a = 1.0 - exp(-dens * step);
        su += tr * a * sh;
        op += tr * a;
        tr *= 1.0 - a;
        if (tr < FLAKE_MIN_TRANSMITTANCE) break;
    }
    *T = tr, *sun = su, *opacity = op;
}
