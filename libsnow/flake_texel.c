/* Texel objects (SPEC section 6): registration into the full texel, the
 * improved type (hemisphere, hexagonal wedge, sparse bricks, 8 bits), their
 * sizes, and the public lookups. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "flake_internal.h"

void snow_flake_texel_free(snow_flake_texel *t)
{
    if (t == NULL) return;
    free(t->density);
    free(t->shade);
    free(t->axis);
    free(t->occupied);
    free(t->brick_index);
    free(t->brick_data);
    free(t->imp_area);
    free(t->imp_shade);
    free(t);
}

snow_status snow_flake_texel_create(const snow_flake_model_def *model, const snow_flake_texel_def *def,
                                    snow_flake_texel **out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "flake: texel output pointer is NULL");
    *out = NULL;
    SNOW_FORWARD(snow_flake_model_def_validate(model));
    SNOW_FORWARD(snow_flake_texel_def_validate(def));
    flake_geom g;
    SNOW_FORWARD(flake_geom_build(model, &g));
    snow_flake_texel *t = calloc(1, sizeof *t);
    if (t == NULL) {
        flake_geom_free(&g);
        return snow_fail(SNOW_ERR_NOMEM, "flake: out of memory for a texel");
    }
    snow_status rc = flake_register(&g, model, def, t);
    flake_geom_free(&g);
    if (rc == SNOW_OK)
        rc = flake_build_impostor(t, def->impostor_rays, def->threads > 0 ? def->threads : omp_get_max_threads());
    if (rc != SNOW_OK) {
        snow_flake_texel_free(t);
        return rc;
    }
    *out = t;
    return SNOW_OK;
}

static uint8_t quantise(double v, double scale)
{
    double q = floor(v / scale + 0.5);
    return (uint8_t)(q < 0.0 ? 0.0 : q > 255.0 ? 255.0 : q);
}

/* A stored voxel of the symmetric type is needed if its square meets the
 * wedge 0 <= phi <= 30 degrees (folded points land only there). */
static int meets_wedge(const snow_flake_texel *t, int i, int j)
{
    double x1 = -1.0 + t->h * (i + 1), y0 = -1.0 + t->h * j;
    return 1.7320508075688772 * y0 <= x1;
}

snow_status snow_flake_texel_compress(const snow_flake_texel *full, snow_flake_texel **out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "flake: compressed texel output pointer is NULL");
    *out = NULL;
    SNOW_RETURN_IF(full == NULL, SNOW_ERR_ARGUMENT, "flake: texel to compress is NULL");
    SNOW_RETURN_IF(full->compressed, SNOW_ERR_ARGUMENT, "flake: texel is already compressed");
    snow_flake_texel *t = calloc(1, sizeof *t);
    SNOW_RETURN_IF(t == NULL, SNOW_ERR_NOMEM, "flake: out of memory for a texel");
    t->type = full->type, t->n = full->n, t->h = full->h;
    t->compressed = 1;
    t->symmetric = full->symmetric;
    t->reflectance = full->reflectance, t->transmittance = full->transmittance;
    t->bound = full->bound;
    memcpy(t->inv_chord, full->inv_chord, sizeof t->inv_chord);
    const int n = full->n;
    t->offset = full->symmetric ? (n - 1) / 2 : 0;
    const int m = n - t->offset;
    t->nb = (m + SNOW_FLAKE_BRICK - 1) / SNOW_FLAKE_BRICK;
    const size_t nbricks = (size_t)t->nb * t->nb * t->nb;
    t->brick_index = malloc(nbricks * sizeof *t->brick_index);
    if (t->brick_index == NULL || flake_texel_alloc_impostor(t) != SNOW_OK) {
        snow_flake_texel_free(t);
        return snow_fail(SNOW_ERR_NOMEM, "flake: out of memory for the compressed texel");
    }
    /* Which bricks hold material the folded lookups can reach. */
    int64_t kept = 0;
    for (int bz = 0; bz < t->nb; ++bz)
        for (int by = 0; by < t->nb; ++by)
            for (int bx = 0; bx < t->nb; ++bx) {
                int need = 0;
                for (int lz = 0; lz < SNOW_FLAKE_BRICK && !need; ++lz)
                    for (int ly = 0; ly < SNOW_FLAKE_BRICK && !need; ++ly)
                        for (int lx = 0; lx < SNOW_FLAKE_BRICK && !need; ++lx) {
                            int i = t->offset + bx * SNOW_FLAKE_BRICK + lx, j = t->offset + by * SNOW_FLAKE_BRICK + ly,
                                k = t->offset + bz * SNOW_FLAKE_BRICK + lz;
                            if (i >= n || j >= n || k >= n) continue;
                            if (!full->occupied[flake_vox(n, i, j, k)]) continue;
                            if (t->symmetric && !meets_wedge(t, i, j)) continue;
                            need = 1;
                        }
                t->brick_index[((size_t)bz * t->nb + by) * t->nb + bx] = need ? (int32_t)kept++ : -1;
            }
    t->bricks = kept;
    const size_t per_brick = (size_t)SNOW_FLAKE_BRICK * SNOW_FLAKE_BRICK * SNOW_FLAKE_BRICK;
    t->brick_data = calloc((size_t)(kept > 0 ? kept : 1) * per_brick * FLAKE_VOXEL_BYTES, 1);
    if (t->brick_data == NULL) {
        snow_flake_texel_free(t);
        return snow_fail(SNOW_ERR_NOMEM, "flake: out of memory for %lld bricks", (long long)kept);
    }
    /* 8 bits: alpha linearly over [0, 0.999] (error <= 0.002 in alpha),
     * shade over [0, max(reflectance, transmittance)], axis over [-1, 1]. */
    const double alpha_scale = FLAKE_ALPHA_MAX / 255.0;
    double hmax = full->reflectance > full->transmittance ? full->reflectance : full->transmittance;
    double shade_scale = hmax > 0.0 ? hmax / 255.0 : 1.0 / 255.0;
    t->shade_scale = (float)shade_scale;
    for (int q = 0; q < 256; ++q) t->tau_lut[q] = (float)(-log(1.0 - q * alpha_scale));
    for (int bz = 0; bz < t->nb; ++bz)
        for (int by = 0; by < t->nb; ++by)
            for (int bx = 0; bx < t->nb; ++bx) {
                int32_t bi = t->brick_index[((size_t)bz * t->nb + by) * t->nb + bx];
                if (bi < 0) continue;
                for (int l = 0; l < (int)per_brick; ++l) {
                    int lx = l % SNOW_FLAKE_BRICK, ly = (l / SNOW_FLAKE_BRICK) % SNOW_FLAKE_BRICK,
                        lz = l / (SNOW_FLAKE_BRICK * SNOW_FLAKE_BRICK);
                    int i = t->offset + bx * SNOW_FLAKE_BRICK + lx, j = t->offset + by * SNOW_FLAKE_BRICK + ly,
                        k = t->offset + bz * SNOW_FLAKE_BRICK + lz;
                    if (i >= n || j >= n || k >= n) continue;
                    size_t v = flake_vox(n, i, j, k);
                    if (!full->occupied[v]) continue;
                    uint8_t *rec = t->brick_data + ((size_t)bi * per_brick + (size_t)l) * FLAKE_VOXEL_BYTES;
                    for (int d = 0; d < SNOW_FLAKE_HEMI_DIRECTIONS; ++d) {
                        double a = 1.0 - exp(-full->density[v * SNOW_FLAKE_DIRECTIONS + d] / full->inv_chord[d]);
                        rec[FLAKE_VOXEL_ALPHA + d] = quantise(a, alpha_scale);
                    }
                    for (int s = 0; s < 2 * SNOW_FLAKE_DIRECTIONS; ++s)
                        rec[FLAKE_VOXEL_SHADE + s] = quantise(full->shade[v * 2 * SNOW_FLAKE_DIRECTIONS + s], shade_scale);
                    for (int a = 0; a < 3; ++a) {
                        double q = floor(127.0 * full->axis[3 * v + a] + 0.5);
                        ((int8_t *)rec)[FLAKE_VOXEL_AXIS + a] = (int8_t)(q < -127 ? -127 : q > 127 ? 127 : q);
                    }
                }
            }
    memcpy(t->imp_area, full->imp_area, SNOW_FLAKE_DIRECTIONS * sizeof *t->imp_area);
    memcpy(t->imp_shade, full->imp_shade, (size_t)SNOW_FLAKE_DIRECTIONS * SNOW_FLAKE_DIRECTIONS * sizeof *t->imp_shade);
    *out = t;
    return SNOW_OK;
}

static int64_t impostor_bytes(void)
{
    return (int64_t)(SNOW_FLAKE_DIRECTIONS + SNOW_FLAKE_DIRECTIONS * SNOW_FLAKE_DIRECTIONS) * (int64_t)sizeof(float);
}

snow_status snow_flake_texel_get_info(const snow_flake_texel *t, snow_flake_texel_info *info)
{
    SNOW_RETURN_IF(t == NULL || info == NULL, SNOW_ERR_ARGUMENT, "flake: texel info: texel or output is NULL");
    memset(info, 0, sizeof *info);
    info->type = t->type;
    info->resolution = t->n;
    info->compressed = t->compressed;
    info->symmetric = t->symmetric;
    info->bound = t->bound;
    const int64_t nv = (int64_t)t->n * t->n * t->n;
    if (!t->compressed) {
        info->voxels_stored = nv;
        info->bytes = nv * (int64_t)((SNOW_FLAKE_DIRECTIONS * 3 + 3) * sizeof(float) + 1);
    } else {
        const int64_t per_brick = SNOW_FLAKE_BRICK * SNOW_FLAKE_BRICK * SNOW_FLAKE_BRICK;
        info->bricks_stored = t->bricks;
        info->voxels_stored = t->bricks * per_brick;
        info->bytes = (int64_t)t->nb * t->nb * t->nb * (int64_t)sizeof(int32_t) +
                      t->bricks * per_brick * FLAKE_VOXEL_BYTES + (int64_t)sizeof t->tau_lut;
    }
    info->bytes += impostor_bytes() + (int64_t)sizeof t->inv_chord;
    return SNOW_OK;
}

static snow_status check_vec(const char *what, const double v[3], int unit)
{
    SNOW_RETURN_IF(v == NULL, SNOW_ERR_ARGUMENT, "flake: %s is NULL", what);
    for (int k = 0; k < 3; ++k)
        SNOW_RETURN_IF(!snow_is_finite(v[k]), SNOW_ERR_ARGUMENT, "flake: %s[%d] is not finite", what, k);
    double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    SNOW_RETURN_IF(unit && fabs(l - 1.0) > 1e-6, SNOW_ERR_ARGUMENT,
                   "flake: %s has length %g; it must be a unit vector", what, l);
    return SNOW_OK;
}

snow_status snow_flake_texel_density(const snow_flake_texel *t, const double p[3], const double w[3], double *out)
{
    SNOW_RETURN_IF(t == NULL || out == NULL, SNOW_ERR_ARGUMENT, "flake: texel density: texel or output is NULL");
    SNOW_FORWARD(check_vec("point", p, 0));
    SNOW_FORWARD(check_vec("direction", w, 1));
    flake_ray r;
    const double up[3] = {0.0, 0.0, 1.0};
    flake_ray_init(&r, t, w, up);
    double d = 0.0, h = 0.0;
    if (!flake_ray_sample(&r, p, &d, &h)) d = 0.0;
    *out = d;
    return SNOW_OK;
}

snow_status snow_flake_texel_shade(const snow_flake_texel *t, const double p[3], const double view[3],
                                   const double light[3], double *out)
{
    SNOW_RETURN_IF(t == NULL || out == NULL, SNOW_ERR_ARGUMENT, "flake: texel shade: texel or output is NULL");
    SNOW_FORWARD(check_vec("point", p, 0));
    SNOW_FORWARD(check_vec("view", view, 1));
    SNOW_FORWARD(check_vec("light", light, 1));
    flake_ray r;
    const double dir[3] = {-view[0], -view[1], -view[2]};
    flake_ray_init(&r, t, dir, light);
    double d = 0.0, h = 0.0;
    if (!flake_ray_sample(&r, p, &d, &h)) h = 0.0;
    *out = h;
    return SNOW_OK;
}

snow_status snow_flake_texel_impostor(const snow_flake_texel *t, const double w[3], const double light[3],
                                      double *area, double *shade)
{
    SNOW_RETURN_IF(t == NULL || area == NULL || shade == NULL, SNOW_ERR_ARGUMENT,
                   "flake: texel impostor: texel or an output is NULL");
    SNOW_FORWARD(check_vec("direction", w, 1));
    SNOW_FORWARD(check_vec("light", light, 1));
    int vi[4], li[4];
    double vw[4], lw[4];
    flake_dir_weights(w, vi, vw);
    flake_dir_weights(light, li, lw);
    double a = 0.0, s = 0.0;
    for (int i = 0; i < 4; ++i) {
        a += vw[i] * t->imp_area[vi[i]];
        for (int j = 0; j < 4; ++j) s += vw[i] * lw[j] * t->imp_shade[(size_t)vi[i] * SNOW_FLAKE_DIRECTIONS + li[j]];
    }
    *area = a, *shade = s;
    return SNOW_OK;
}
