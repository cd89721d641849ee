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

/* Whether the 8^3 block holding voxel (k; a, b) is marked. The path of a
 * sweep step reads only the 3x3x3 voxels around it (|eu|, |ew| <= 1, one
 * slice), and a block is marked wherever such a neighbourhood holds
 * density (build_blocks), so an unmarked block answers path_has_density
 * without its ten reads. */
static int block_marked(const snow_render_ctx *c, const render_sweep_geom *g, int k, int a, int b)
{
    int v[3];
    v[g->m] = k;
    v[g->u] = a;
    v[g->w] = b;
    return c->block[((size_t)(v[2] / RENDER_BLOCK) * c->by + v[1] / RENDER_BLOCK) * c->bx + v[0] / RENDER_BLOCK];
}

/* The bilinear upstream stencil of one sweep: weights and in-slice offsets
 * (the four taps at (ou, ow) + {0, 1}^2, fractions ru, rw). */
typedef struct sweep_stencil {
    double wt[4];
    int du[4], dw[4];
    int ou, ow;
    double ru, rw;
} sweep_stencil;

/* Optical depth at the in-slice point (iu + ru, iw + rw) of slice j of a
 * light volume, 0 <= ru, rw < 1: bilinear across the plane, first along u
 * on both rows, then along w. With `weighted`, each fraction is the
 * density-weighted one of render_depth_fraction: where a lit face crosses
 * the plane, the depth is far from linear between the voxel centres (it
 * grows from 0 to sigma / mu0 per voxel across the band), and the linear
 * fraction overestimated it by up to 2.4x at a low sun. Taps beyond a side
 * face read 0 (sky there), with linear fractions. */
static double plane_depth(const snow_render_ctx *c, const render_sweep_geom *g, const float *tau, int j, int iu,
                          int iw, double ru, double rw, int weighted)
{
    const int u1 = ru > 0.0 ? iu + 1 : iu, w1 = rw > 0.0 ? iw + 1 : iw;
    if (iu < 0 || iw < 0 || u1 >= g->nu || w1 >= g->nw) {
        const double wt[4] = {(1 - ru) * (1 - rw), ru * (1 - rw), (1 - ru) * rw, ru * rw};
        const int du[4] = {0, 1, 0, 1}, dw[4] = {0, 0, 1, 1};
        double sum = 0.0;
        for (int q = 0; q < 4; ++q) {
            int aa = iu + du[q], bb = iw + dw[q];
            if (aa < 0 || bb < 0 || aa >= g->nu || bb >= g->nw || wt[q] == 0.0) continue;
            sum += wt[q] * (double)tau[(long long)j * g->sm + (long long)aa * g->su + (long long)bb * g->sw];
        }
        return sum;
    }
    const long long base = (long long)j * g->sm;
    const long long i00 = base + (long long)iu * g->su + (long long)iw * g->sw;
    const long long i10 = base + (long long)u1 * g->su + (long long)iw * g->sw;
    const long long i01 = base + (long long)iu * g->su + (long long)w1 * g->sw;
    const long long i11 = base + (long long)u1 * g->su + (long long)w1 * g->sw;
    const double t00 = tau[i00], t10 = tau[i10], t01 = tau[i01], t11 = tau[i11];
    double fu0 = ru, fu1 = ru, fw = rw;
    if (weighted) {
        const float *f = c->field;
        const double o00 = f[2 * i00], o10 = f[2 * i10], o01 = f[2 * i01], o11 = f[2 * i11];
        fu0 = render_depth_fraction(o00, o10, ru);
        fu1 = render_depth_fraction(o01, o11, ru);
        /* The segment across the rows at u = iu + ru, where the trilinear
         * field is the linear blend of the two columns. */
        fw = render_depth_fraction(o00 + ru * (o10 - o00), o01 + ru * (o11 - o01), rw);
    }
    const double ta = t00 + fu0 * (t10 - t00), tb = t01 + fu1 * (t11 - t01);
    return ta + fw * (tb - ta);
}

/* The optical depth of voxel (k; a, b) from its upstream point. Inlined
 * into the loops of each sweep order, with `exact` a constant there: as a
 * call, the per-voxel work cost twice as much. */
SNOW_ALWAYS_INLINE void sweep_voxel(const snow_render_ctx *c, const render_sweep_geom *g, const sweep_stencil *st,
                                    const double toward[3], float *tau, int exact, int k, int a, int b)
{
    const int kp = k + g->sgn;
    const float *sigma = c->sigma;
    double tau_in = 0.0, sig_up = 0.0;
    /* The sun: density-weighted where the block holds density (an
     * unmarked block's upstream taps hold none, block_marked). */
    if (exact && kp >= 0 && kp < g->nm)
        tau_in = plane_depth(c, g, tau, kp, a + st->ou, b + st->ow, st->ru, st->rw, block_marked(c, g, k, a, b));
    else if (kp >= 0 && kp < g->nm)
        for (int q = 0; q < 4; ++q) {
            int aa = a + st->du[q], bb = b + st->dw[q];
            if (aa < 0 || bb < 0 || aa >= g->nu || bb >= g->nw || st->wt[q] == 0.0) continue;
            long long j = (long long)kp * g->sm + (long long)aa * g->su + (long long)bb * g->sw;
            tau_in += st->wt[q] * (double)tau[j];
            if (!exact) sig_up += st->wt[q] * (double)sigma[j];
        }
    long long i = (long long)k * g->sm + (long long)a * g->su + (long long)b * g->sw;
    int opaque = c->material[i] == SNOW_OBJECT || c->material[i] == SNOW_GROUND;
    double here = opaque ? 0.0 : (double)sigma[i];
    double step;
    if (exact && (!block_marked(c, g, k, a, b) || !path_has_density(c, g, k, kp, a, b, st->du, st->dw))) {
        step = 0.0;
    } else if (exact) {
        /* The density the marcher sees (smoothstep of the
         * interpolated field is not linear between centres). */
        double v[3] = {0, 0, 0};
        v[g->m] = k + 0.5;
        v[g->u] = a + 0.5;
        v[g->w] = b + 0.5;
        double up[3];
        for (int r = 0; r < 3; ++r) up[r] = v[r] + toward[r] * g->ds;
        double back[3] = {-toward[0], -toward[1], -toward[2]};
        step = path_depth(c, up, back, g->ds, render_sigma_smooth(c, up), here, 2);
    } else {
        step = 0.5 * g->ds * (sig_up + here);
    }
    /* With triangles the sun sweep passes objects: their shadows come from
     * the triangles themselves (render_build_sun_visibility), not from a
     * voxel staircase. */
    const double block = exact && c->mesh ? 0.0 : RENDER_OPAQUE_TAU;
    tau[i] = (float)(tau_in + step + (opaque ? block : 0.0));
}

/* One row along x (u = x) of a sky sweep. The voxels whose four upstream
 * taps all lie inside the grid take a branch-free loop (2-3x faster); it
 * adds the zero-weight taps too, and + 0.0 leaves a sum of non-negative
 * terms bit for bit as it was, so the row equals sweep_voxel's. */
static void sky_row(const snow_render_ctx *c, const render_sweep_geom *g, const sweep_stencil *st,
                    const double toward[3], float *tau, int k, int b)
{
    const int kp = k + g->sgn;
    int inside = kp >= 0 && kp < g->nm;
    for (int q = 0; q < 4; ++q)
        if (b + st->dw[q] < 0 || b + st->dw[q] >= g->nw) inside = 0;
    int lo = st->du[0] < 0 ? -st->du[0] : 0, hi = g->nu - (st->du[1] > 0 ? st->du[1] : 0);
    if (!inside || lo > hi) lo = hi = g->nu;
    for (int a = 0; a < lo; ++a) sweep_voxel(c, g, st, toward, tau, 0, k, a, b);
    if (lo < hi) {
        const float *tq[4], *sq[4];
        for (int q = 0; q < 4; ++q) {
            long long j = (long long)kp * g->sm + (long long)st->du[q] + (long long)(b + st->dw[q]) * g->sw;
            tq[q] = tau + j;
            sq[q] = c->sigma + j;
        }
        const long long row = (long long)k * g->sm + (long long)b * g->sw;
        const uint8_t *mat = c->material + row;
        const float *sig = c->sigma + row;
        float *out = tau + row;
        const double w0 = st->wt[0], w1 = st->wt[1], w2 = st->wt[2], w3 = st->wt[3], half = 0.5 * g->ds;
        for (int a = lo; a < hi; ++a) {
            double tau_in = 0.0, sig_up = 0.0;
            tau_in += w0 * (double)tq[0][a];
            sig_up += w0 * (double)sq[0][a];
            tau_in += w1 * (double)tq[1][a];
            sig_up += w1 * (double)sq[1][a];
            tau_in += w2 * (double)tq[2][a];
            sig_up += w2 * (double)sq[2][a];
            tau_in += w3 * (double)tq[3][a];
            sig_up += w3 * (double)sq[3][a];
            int opaque = mat[a] == SNOW_OBJECT || mat[a] == SNOW_GROUND;
            double here = opaque ? 0.0 : (double)sig[a];
            out[a] = (float)(tau_in + half * (sig_up + here) + (opaque ? RENDER_OPAQUE_TAU : 0.0));
        }
    }
    for (int a = hi; a < g->nu; ++a) sweep_voxel(c, g, st, toward, tau, 0, k, a, b);
}

SNOW_ALWAYS_INLINE void sweep_loops(const snow_render_ctx *c, const render_sweep_geom *gp, const sweep_stencil *stp,
                                    const double toward[3], float *tau, int exact)
{
    const render_sweep_geom g = *gp;
    const sweep_stencil st = *stp;
    /* Any order that visits a voxel after its upstream voxels gives the
     * same bytes; the loops keep x innermost so the reads stay contiguous
     * (a slice across x strides by whole rows: 5x slower). The upstream
     * voxels lie at in-slice offsets of the sign of eu, ew (0 or +1 if
     * e >= 0, -1 or 0 if e < 0): walking u and w away from them orders
     * whole rows. */
    const int nk = g.nm;
#define K_OF(s) (g.sgn > 0 ? nk - 1 - (s) : (s))
#define ORDERED(i, n, e) ((e) < 0.0 ? (i) : (n) - 1 - (i))
    if (g.m == 2) {
        for (int s = 0; s < nk; ++s)
            for (int b = 0; b < g.nw; ++b)
                if (exact)
                    for (int a = 0; a < g.nu; ++a) sweep_voxel(c, &g, &st, toward, tau, 1, K_OF(s), a, b);
                else
                    sky_row(c, &g, &st, toward, tau, K_OF(s), b);
    } else if (g.m == 1) {
        /* u = x, w = z: z planes in order, then the slices, x inner. */
        for (int ib = 0; ib < g.nw; ++ib) {
            const int b = ORDERED(ib, g.nw, g.ew);
            for (int s = 0; s < nk; ++s)
                if (exact)
                    for (int a = 0; a < g.nu; ++a) sweep_voxel(c, &g, &st, toward, tau, 1, K_OF(s), a, b);
                else
                    sky_row(c, &g, &st, toward, tau, K_OF(s), b);
        }
    } else {
        /* u = y, w = z: rows in order, each row swept along x. */
        for (int ib = 0; ib < g.nw; ++ib) {
            const int b = ORDERED(ib, g.nw, g.ew);
            for (int ia = 0; ia < g.nu; ++ia) {
                const int a = ORDERED(ia, g.nu, g.eu);
                for (int s = 0; s < nk; ++s) sweep_voxel(c, &g, &st, toward, tau, exact, K_OF(s), a, b);
            }
        }
    }
#undef K_OF
#undef ORDERED
}

void render_sweep(const snow_render_ctx *c, const double toward[3], float *tau, int exact)
{
    render_sweep_geom g;
    render_sweep_setup(c, toward, &g);
    const double fu = floor(g.eu), fw = floor(g.ew);
    const double ru = g.eu - fu, rw = g.ew - fw;
    const int ou = (int)fu, ow = (int)fw;
    const sweep_stencil st = {{(1 - ru) * (1 - rw), ru * (1 - rw), (1 - ru) * rw, ru * rw},
                              {ou, ou + 1, ou, ou + 1},
                              {ow, ow, ow + 1, ow + 1},
                              ou,
                              ow,
                              ru,
                              rw};
    if (exact)
        sweep_loops(c, &g, &st, toward, tau, 1);
    else
        sweep_loops(c, &g, &st, toward, tau, 0);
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
        tau_plane = plane_depth(c, g, c->tau_sun, j, (int)fu, (int)fw, qu - fu, qw - fw, 1);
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
        /* Most voxels see this direction unobstructed: exp(0) = 1 exactly.
         * With triangles an object voxel keeps the sky it sees (without its
         * own RENDER_OPAQUE_TAU): the surface lies somewhere inside it and
         * reads the volume there. */
        for (size_t i = 0; i < n; ++i) {
            float t = tau[i];
            if (c->mesh && (c->material[i] == SNOW_OBJECT || c->material[i] == SNOW_GROUND))
                t -= RENDER_OPAQUE_TAU;
            if (t <= 0.0f)
                sum[i] += (uint32_t)SKY_FIXED;
            else if (t < 40.0f)
                sum[i] += (uint32_t)lround(SKY_FIXED * exp(-(double)t));
        }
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
