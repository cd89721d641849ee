/* The light pre-pass (SPEC section 7): a sun optical-depth volume and a sky
 * visibility volume, each built by sweeping slices away from the light, so
 * the cost is O(N^3) per direction and is paid once per sun/snow change, not
 * per ray. */
#include <math.h>
#include <stdlib.h>

#include <omp.h>

#include "render_internal.h"

/* Slices are taken across the axis m along which the light direction is
 * longest; going one slice away from the light moves the ray by exactly one
 * voxel along m and by a fixed fraction of a voxel along the other two, so
 * the point upstream of every voxel falls at the same offset in the
 * previous slice and one set of bilinear weights serves the whole sweep.
 * The optical depth grows by the trapezoid rule between that point and the
 * voxel centre, which is exact for the piecewise-linear density the ray
 * marcher sees along axis-aligned rays. Beyond the side and top faces there
 * is sky (tau = 0). An opaque voxel holds the depth arriving at it plus
 * RENDER_OPAQUE_TAU. One sweep runs on one thread (the slices depend on each
 * other); the caller runs several sweeps at once. */
void render_sweep_setup(const snow_render_ctx *c, const double toward[3], render_sweep_geom *s)
{
    const int n[3] = {c->nx, c->ny, c->nz};
    int m = 0;
    for (int a = 1; a < 3; ++a)
        if (fabs(toward[a]) > fabs(toward[m])) m = a;
    s->m = m;
    s->u = m == 0 ? 1 : 0;
    s->w = m == 2 ? 1 : 2;
    s->sgn = toward[m] > 0.0 ? 1 : -1;
    const double lm = fabs(toward[m]);
    s->eu = toward[s->u] / lm;
    s->ew = toward[s->w] / lm;
    s->ds = 1.0 / lm;
    s->nm = n[m];
    s->nu = n[s->u];
    s->nw = n[s->w];
    const long long stride[3] = {1, c->nx, (long long)c->nx * c->ny};
    s->sm = stride[m];
    s->su = stride[s->u];
    s->sw = stride[s->w];
}

/* Optical depth from `from` along `dir` over `length` voxels: composite
 * Simpson on `intervals` intervals of the marcher's grain-free density,
 * with the end values given. The smoothstep band has kinks where it meets
 * 0 and full density, so one interval per voxel step in the sweep was 1-2 %
 * off on a slab lit head-on at optical depth 3 per voxel; two are 0.1 %. */
static double path_depth(const snow_render_ctx *c, const double from[3], const double dir[3], double length,
                         double sigma_from, double sigma_to, int intervals)
{
    const int n = 2 * intervals;
    const double h = length / n;
    double sum = sigma_from + sigma_to;
    for (int k = 1; k < n; ++k) {
        double q[3] = {from[0] + k * h * dir[0], from[1] + k * h * dir[1], from[2] + k * h * dir[2]};
        sum += (k % 2 ? 4.0 : 2.0) * render_sigma_smooth(c, q);
    }
    return sum * h / 3.0;
}

/* Whether the path from voxel (k; a, b) to its upstream point in slice kp
 * can meet density: the trilinear stencils along it use only the voxels
 * at the four upstream offsets in both slices (a sample with no blurred
 * occupancy above the band's foot has none, render_sigma_smooth). */
static int path_has_density(const snow_render_ctx *c, const render_sweep_geom *g, int k, int kp, int a, int b,
                            const int du[4], const int dw[4])
{
    const int slices[2] = {k, kp};
    for (int s = 0; s < 2; ++s) {
        if (slices[s] < 0 || slices[s] >= g->nm) continue;
        for (int q = -1; q < 4; ++q) {
            int aa = q < 0 ? a : a + du[q], bb = q < 0 ? b : b + dw[q];
            aa = aa < 0 ? 0 : (aa >= g->nu ? g->nu - 1 : aa);
            bb = bb < 0 ? 0 : (bb >= g->nw ? g->nw - 1 : bb);
            long long i = (long long)slices[s] * g->sm + (long long)aa * g->su + (long long)bb * g->sw;
            if (c->field[2 * i] > RENDER_BAND_LO) return 1;
        }
    }
    return 0;
}

void render_sweep(const snow_render_ctx *c, const double toward[3], float *tau, int exact)
{
    render_sweep_geom g;
    render_sweep_setup(c, toward, &g);
    const double fu = floor(g.eu), fw = floor(g.ew);
    const double ru = g.eu - fu, rw = g.ew - fw;
    const int ou = (int)fu, ow = (int)fw;
    const double wt[4] = {(1 - ru) * (1 - rw), ru * (1 - rw), (1 - ru) * rw, ru * rw};
    const int du[4] = {ou, ou + 1, ou, ou + 1}, dw[4] = {ow, ow, ow + 1, ow + 1};
    const uint8_t *mat = c->material;
    const float *sigma = c->sigma;
    for (int s = 0; s < g.nm; ++s) {
        const int k = g.sgn > 0 ? g.nm - 1 - s : s;
        const int kp = k + g.sgn;
        const int upstream = kp >= 0 && kp < g.nm;
        for (int b = 0; b < g.nw; ++b)
            for (int a = 0; a < g.nu; ++a) {
                double tau_in = 0.0, sig_up = 0.0;
                if (upstream)
                    for (int q = 0; q < 4; ++q) {
                        int aa = a + du[q], bb = b + dw[q];
                        if (aa < 0 || bb < 0 || aa >= g.nu || bb >= g.nw || wt[q] == 0.0) continue;
                        long long j = (long long)kp * g.sm + (long long)aa * g.su + (long long)bb * g.sw;
                        tau_in += wt[q] * (double)tau[j];
                        if (!exact) sig_up += wt[q] * (double)sigma[j];
                    }
                long long i = (long long)k * g.sm + (long long)a * g.su + (long long)b * g.sw;
                int opaque = mat[i] == SNOW_OBJECT || mat[i] == SNOW_GROUND;
                double here = opaque ? 0.0 : (double)sigma[i];
                double step;
                if (exact && !path_has_density(c, &g, k, kp, a, b, du, dw)) {
                    step = 0.0;
                } else if (exact) {
                    /* The density the marcher sees (smoothstep of the
                     * interpolated field is not linear between centres). */
                    double v[3] = {0, 0, 0};
                    v[g.m] = k + 0.5;
                    v[g.u] = a + 0.5;
                    v[g.w] = b + 0.5;
                    double up[3];
                    for (int r = 0; r < 3; ++r) up[r] = v[r] + toward[r] * g.ds;
                    double back[3] = {-toward[0], -toward[1], -toward[2]};
                    step = path_depth(c, up, back, g.ds, render_sigma_smooth(c, up), here, 2);
                } else {
                    step = 0.5 * g.ds * (sig_up + here);
                }
                tau[i] = (float)(tau_in + step + (opaque ? RENDER_OPAQUE_TAU : 0.0));
            }
    }
}

double render_sun_depth(const snow_render_ctx *c, const double p[3], double sigma_p)
{
    /* The depth on the nearest voxel-centre plane toward the sun (bilinear,
     * as the sweep itself reads it) plus the last partial step, integrated
     * as in the sweep. Trilinear interpolation of the depth instead
     * is 12 % off on a slab at optical depth 3 per voxel: the depth is
     * curved inside the surface band. */
    const render_sweep_geom *g = &c->sun_geom;
    double pm = p[g->m] - 0.5;
    int j;
    double delta;
    if (g->sgn > 0) {
        j = (int)floor(pm) + 1;
        delta = j - pm;
    } else {
        j = (int)ceil(pm) - 1;
        delta = pm - j;
    }
    double tau_plane = 0.0;
    if (j >= 0 && j < g->nm) {
        double qu = p[g->u] - 0.5 + delta * g->eu, qw = p[g->w] - 0.5 + delta * g->ew;
        double fu = floor(qu), fw = floor(qw);
        int iu = (int)fu, iw = (int)fw;
        double ru = qu - fu, rw = qw - fw;
        const double wt[4] = {(1 - ru) * (1 - rw), ru * (1 - rw), (1 - ru) * rw, ru * rw};
        const int du[4] = {0, 1, 0, 1}, dw[4] = {0, 0, 1, 1};
        for (int q = 0; q < 4; ++q) {
            int aa = iu + du[q], bb = iw + dw[q];
            if (aa < 0 || bb < 0 || aa >= g->nu || bb >= g->nw) continue;
            tau_plane += wt[q] * (double)c->tau_sun[(long long)j * g->sm + (long long)aa * g->su +
                                                   (long long)bb * g->sw];
        }
    }
    if (!(delta > 0.0)) return tau_plane;
    double q[3];
    for (int r = 0; r < 3; ++r) q[r] = p[r] + delta * g->ds * c->sun_dir[r];
    /* One interval: the partial step is short, and this runs per sample. */
    return tau_plane + path_depth(c, p, c->sun_dir, delta * g->ds, sigma_p, render_sigma_smooth(c, q), 1);
}

void render_sky_direction(int i, int n, double out[3])
{
    /* Malley's method on a Fibonacci disc: equal-weight directions with
     * density proportional to cos(zenith angle). */
    const double golden = 2.39996322972865332;
    double r = sqrt((i + 0.5) / n), phi = golden * i;
    out[0] = r * cos(phi);
    out[1] = r * sin(phi);
    out[2] = sqrt(1.0 - r * r);
}

/* Sky visibility is accumulated in fixed point (2^24 per unit) so the sum
 * over directions does not depend on which thread ran which direction. */
static const double SKY_FIXED = 16777216.0;

snow_status render_build_light(snow_render_ctx *c, int threads)
{
    const size_t n = (size_t)c->count;
    const int dirs = c->def.sky_directions;
    const int tasks = dirs + 1; /* task 0: the sun */
    int workers = threads < tasks ? threads : tasks;
    float *scratch = malloc((size_t)workers * n * sizeof(float));
    uint32_t *acc = calloc((size_t)workers * n, sizeof(uint32_t));
    if (scratch == NULL || acc == NULL) {
        free(scratch);
        free(acc);
        return snow_fail(SNOW_ERR_NOMEM, "render: out of memory for the light volumes (%d x %lld voxels)",
                         workers, (long long)n);
    }
    render_sweep_setup(c, c->sun_dir, &c->sun_geom);
#pragma omp parallel for schedule(dynamic, 1) num_threads(workers)
    for (int t = 0; t < tasks; ++t) {
        int me = omp_get_thread_num();
        if (t == 0) {
            if (c->sun_up)
                render_sweep(c, c->sun_dir, c->tau_sun, 1);
            else
                for (size_t i = 0; i < n; ++i) c->tau_sun[i] = 0.0f;
            continue;
        }
        double d[3];
        render_sky_direction(t - 1, dirs, d);
        float *tau = scratch + (size_t)me * n;
        uint32_t *sum = acc + (size_t)me * n;
        render_sweep(c, d, tau, 0);
        for (size_t i = 0; i < n; ++i)
            if (tau[i] < 40.0f) sum[i] += (uint32_t)lround(SKY_FIXED * exp(-(double)tau[i]));
    }
    const double scale = 1.0 / (SKY_FIXED * dirs);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long long i = 0; i < (long long)n; ++i) {
        uint32_t total = 0;
        for (int w = 0; w < workers; ++w) total += acc[(size_t)w * n + (size_t)i];
        c->sky[i] = (float)(total * scale);
    }
    free(scratch);
    free(acc);
    return SNOW_OK;
}
