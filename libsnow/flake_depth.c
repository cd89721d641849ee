/* Depth buffer of a scene for the flake compositor: the distance along each
 * pixel-centre ray to the first voxel that is not AIR (Amanatides-Woo
 * traversal), so flakes behind snow, objects and ground are hidden; the
 * same traversal toward the sun puts flakes in the scene's shadows. */
#include <math.h>
#include <string.h>

#include <omp.h>

#include "flake_internal.h"

static const double DEG = 3.14159265358979323846 / 180.0;

static void normalize(double v[3])
{
    double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int k = 0; k < 3; ++k) v[k] /= l;
}

double flake_first_hit(const snow_grid *g, const double o[3], const double d[3])
{
    const int n[3] = {g->nx, g->ny, g->nz};
    const double lo[3] = {0.0, 0.0, 0.0}, hi[3] = {n[0], n[1], n[2]};
    double t0, t1;
    if (!flake_ray_box(o, d, lo, hi, &t0, &t1)) return INFINITY;
    if (t0 < 0.0) t0 = 0.0;
    if (!(t0 < t1)) return INFINITY;
    int c[3], step[3];
    double next[3], delta[3];
    for (int k = 0; k < 3; ++k) {
        double p = o[k] + t0 * d[k];
        c[k] = (int)floor(p);
        if (c[k] < 0) c[k] = 0;
        if (c[k] >= n[k]) c[k] = n[k] - 1;
        if (d[k] > 0.0) {
            step[k] = 1, delta[k] = 1.0 / d[k], next[k] = (c[k] + 1 - o[k]) / d[k];
        } else if (d[k] < 0.0) {
            step[k] = -1, delta[k] = -1.0 / d[k], next[k] = (c[k] - o[k]) / d[k];
        } else {
            step[k] = 0, delta[k] = INFINITY, next[k] = INFINITY;
        }
    }
    double t = t0;
    for (;;) {
        if (g->material[snow_index(g, c[0], c[1], c[2])] != SNOW_AIR) return t;
        int a = next[0] < next[1] ? (next[0] < next[2] ? 0 : 2) : (next[1] < next[2] ? 1 : 2);
        t = next[a];
        if (t >= t1) return INFINITY;
        c[a] += step[a];
        if (c[a] < 0 || c[a] >= n[a]) return INFINITY;
        next[a] += delta[a];
    }
}

snow_status snow_flake_depth(const snow_grid *grid, const snow_render_camera *cam, float *depth)
{
    SNOW_RETURN_IF(grid == NULL || cam == NULL || depth == NULL, SNOW_ERR_ARGUMENT,
                   "flake: depth: grid, camera or output is NULL");
    SNOW_RETURN_IF(cam->width < 1 || cam->width > SNOW_RENDER_SIZE_MAX || cam->height < 1 ||
                       cam->height > SNOW_RENDER_SIZE_MAX,
                   SNOW_ERR_ARGUMENT, "flake: camera size %dx%d is outside the allowed range 1..%d per axis",
                   cam->width, cam->height, SNOW_RENDER_SIZE_MAX);
    SNOW_RETURN_IF(!(cam->fov >= 1.0 && cam->fov <= 170.0), SNOW_ERR_ARGUMENT,
                   "flake: camera fov = %g degrees is outside the allowed range 1..170", cam->fov);
    double f[3], o[3];
    for (int k = 0; k < 3; ++k) {
        SNOW_RETURN_IF(!snow_is_finite(cam->position[k]) || !snow_is_finite(cam->look_at[k]), SNOW_ERR_ARGUMENT,
                       "flake: camera position[%d] or look_at[%d] is not finite", k, k);
        f[k] = cam->look_at[k] - cam->position[k];
        o[k] = (cam->position[k] - grid->origin[k]) / grid->voxel_size;
    }
    SNOW_RETURN_IF(!(f[0] * f[0] + f[1] * f[1] + f[2] * f[2] > 0.0), SNOW_ERR_ARGUMENT,
                   "flake: camera look_at must differ from its position");
    normalize(f);
    double up[3] = {0.0, 0.0, 1.0}, right[3], u[3];
    if (fabs(f[2]) > 1.0 - 1e-12) up[1] = 1.0, up[2] = 0.0;
    right[0] = f[1] * up[2] - f[2] * up[1], right[1] = f[2] * up[0] - f[0] * up[2], right[2] = f[0] * up[1] - f[1] * up[0];
    normalize(right);
    u[0] = right[1] * f[2] - right[2] * f[1], u[1] = right[2] * f[0] - right[0] * f[2], u[2] = right[0] * f[1] - right[1] * f[0];
    const double th = tan(0.5 * cam->fov * DEG), aspect = (double)cam->width / cam->height;
    const int w = cam->width, h = cam->height;
#pragma omp parallel for schedule(dynamic, 4)
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px) {
            double x = (2.0 * (px + 0.5) / w - 1.0) * th * aspect, y = (1.0 - 2.0 * (py + 0.5) / h) * th, d[3];
            for (int k = 0; k < 3; ++k) d[k] = f[k] + x * right[k] + y * u[k];
            normalize(d);
            double t = flake_first_hit(grid, o, d);
            depth[(size_t)py * w + px] = (float)(t * grid->voxel_size);
        }
    return SNOW_OK;
}
