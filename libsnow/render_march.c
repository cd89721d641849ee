/* The per-pixel renderer (SPEC section 7, "Ray march"): clip the ray to the
 * grid, find the first opaque voxel with an exact voxel traversal, march
 * the snow in front of it with jittered steps, shade what lies behind, and
 * tone-map. OpenMP over 16x16 tiles; every random number is keyed by the
 * pixel, so the picture does not depend on the thread count. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "render_internal.h"

enum { TILE = 16 };

/* Knee of the tone curve: linear up to KNEE, then an exponential shoulder
 * that approaches 1 and never reaches it (lit snow white, not clipped). */
static const double KNEE = 0.6;

static int is_opaque(uint8_t m) { return m == SNOW_OBJECT || m == SNOW_GROUND; }

double render_phase_hg(double g, double cos_theta)
{
    /* Normalised to 4 pi: the isotropic phase is 1. */
    double den = 1.0 + g * g - 2.0 * g * cos_theta;
    return (1.0 - g * g) / (den * sqrt(den));
}

void render_background(const snow_render_ctx *c, const double dir[3], double out[3])
{
    /* A pale horizon and a deeper zenith, from the sky colour. */
    double up = dir[2] > 0.0 ? dir[2] : 0.0;
    double f = 1.25 - 0.45 * up;
    for (int k = 0; k < 3; ++k) out[k] = f * c->def.sky_color[k];
}

double render_tone(double x)
{
    if (!(x > 0.0)) return 0.0;
    if (x <= KNEE) return x;
    return KNEE + (1.0 - KNEE) * (1.0 - exp(-(x - KNEE) / (1.0 - KNEE)));
}

uint8_t render_encode_srgb(double linear)
{
    double v = linear <= 0.0031308 ? 12.92 * linear : 1.055 * pow(linear, 1.0 / 2.4) - 0.055;
    v = v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v);
    return (uint8_t)lround(255.0 * v);
}

/* Ray parameters where the ray is inside the box [lo, hi]; 0 if it misses. */
static int clip_box(const double o[3], const double dir[3], const double lo[3], const double hi[3],
                    double *t0, double *t1, int *axis)
{
    double near = -INFINITY, far = INFINITY;
    int entry = 0;
    for (int a = 0; a < 3; ++a) {
        if (dir[a] == 0.0) {
            if (o[a] < lo[a] || o[a] > hi[a]) return 0;
            continue;
        }
        double ta = (lo[a] - o[a]) / dir[a], tb = (hi[a] - o[a]) / dir[a];
        if (ta > tb) { double s = ta; ta = tb; tb = s; }
        if (ta > near) { near = ta; entry = a; }
        if (tb < far) far = tb;
    }
    if (near < 0.0) near = 0.0;
    if (!(near < far)) return 0;
    *t0 = near;
    *t1 = far;
    if (axis) *axis = entry;
    return 1;
}

/* Amanatides-Woo traversal of cells of edge `scale` voxels. */
typedef struct dda {
    int cell[3], step[3];
    double tmax[3], tdelta[3];
    double t;   /* where the ray entered the current cell */
    int axis;   /* axis of the face it entered through */
} dda;

/* Starts in the cell holding the ray at t, clamped into [lo, hi] so a point
 * rounded onto the far side of a face still starts in the right cell. */
static void dda_start(dda *q, const double o[3], const double dir[3], double t, int axis, double scale,
                      const int lo[3], const int hi[3])
{
    q->t = t;
    q->axis = axis;
    for (int a = 0; a < 3; ++a) {
        int i = (int)floor((o[a] + t * dir[a]) / scale);
        q->cell[a] = i < lo[a] ? lo[a] : (i > hi[a] ? hi[a] : i);
        if (dir[a] > 0.0) {
            q->step[a] = 1;
            q->tdelta[a] = scale / dir[a];
            q->tmax[a] = ((q->cell[a] + 1) * scale - o[a]) / dir[a];
        } else if (dir[a] < 0.0) {
            q->step[a] = -1;
            q->tdelta[a] = -scale / dir[a];
            q->tmax[a] = (q->cell[a] * scale - o[a]) / dir[a];
        } else {
            q->step[a] = 0;
            q->tdelta[a] = INFINITY;
            q->tmax[a] = INFINITY;
        }
    }
}

/* Moves to the next cell; 0 once it leaves [lo, hi] or passes t_end. */
static int dda_next(dda *q, double t_end, const int lo[3], const int hi[3])
{
    const double *m = q->tmax;
    int a = m[0] <= m[1] ? (m[0] <= m[2] ? 0 : 2) : (m[1] <= m[2] ? 1 : 2);
    q->t = m[a];
    q->axis = a;
    if (q->t >= t_end) return 0;
    q->cell[a] += q->step[a];
    if (q->cell[a] < lo[a] || q->cell[a] > hi[a]) return 0;
    q->tmax[a] += q->tdelta[a];
    return 1;
}

/* The first OBJECT/GROUND voxel between t0 and t1: a traversal of the 8^3
 * blocks that descends to voxels only in blocks holding an opaque voxel.
 * Gives the ray parameter where the ray enters that voxel and the axis of
 * the face it enters through. */
static int find_opaque(const snow_render_ctx *c, const double o[3], const double dir[3], double t0,
                       double t1, int entry_axis, double *t_hit, int *hit_axis, int cell_out[3])
{
    const int blo[3] = {0, 0, 0};
    const int bhi[3] = {c->bx - 1, c->by - 1, c->bz - 1};
    const int n[3] = {c->nx, c->ny, c->nz};
    dda blocks;
    dda_start(&blocks, o, dir, t0, entry_axis, RENDER_BLOCK, blo, bhi);
    do {
        const int *b = blocks.cell;
        if (!c->opaque_block[((size_t)b[2] * c->by + b[1]) * c->bx + b[0]]) continue;
        int lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = b[a] * RENDER_BLOCK;
            hi[a] = lo[a] + RENDER_BLOCK - 1 < n[a] - 1 ? lo[a] + RENDER_BLOCK - 1 : n[a] - 1;
        }
        double t_exit = blocks.tmax[0];
        if (blocks.tmax[1] < t_exit) t_exit = blocks.tmax[1];
        if (blocks.tmax[2] < t_exit) t_exit = blocks.tmax[2];
        if (t_exit > t1) t_exit = t1;
        dda cells;
        dda_start(&cells, o, dir, blocks.t, blocks.axis, 1.0, lo, hi);
        do {
            if (is_opaque(c->material[render_index(c, cells.cell[0], cells.cell[1], cells.cell[2])])) {
                *t_hit = cells.t;
                *hit_axis = cells.axis;
                memcpy(cell_out, cells.cell, sizeof cells.cell);
                return 1;
            }
        } while (dda_next(&cells, t_exit, lo, hi));
    } while (dda_next(&blocks, t1, blo, bhi));
    return 0;
}

/* Lambert with sun, sky and shadows. The normal is the gradient of the
 * blurred solid indicator, so staircased stone shades smoothly; the light
 * volumes are read half a voxel in front of the voxel face that was hit. */
static void shade_opaque(const snow_render_ctx *c, const double p[3], const double dir[3], int axis,
                         const int cell[3], double out[3])
{
    double nf[3] = {0, 0, 0};
    nf[axis] = dir[axis] > 0.0 ? -1.0 : 1.0;
    double grad[3];
    for (int a = 0; a < 3; ++a) {
        double q0[3] = {p[0], p[1], p[2]}, q1[3] = {p[0], p[1], p[2]};
        q0[a] -= 1.0;
        q1[a] += 1.0;
        grad[a] = render_sample(c, c->solid, q0) - render_sample(c, c->solid, q1);
    }
    double len = sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]);
    double n[3];
    /* Where the blurred field is flat or disagrees with the face (thin
     * parts, grid faces), the face normal is the honest answer. */
    if (len > 1e-6 && (grad[0] * nf[0] + grad[1] * nf[1] + grad[2] * nf[2]) > 0.2 * len)
        for (int a = 0; a < 3; ++a) n[a] = grad[a] / len;
    else
        memcpy(n, nf, sizeof n);
    double q[3] = {p[0] + 0.5 * nf[0], p[1] + 0.5 * nf[1], p[2] + 0.5 * nf[2]};
    double sun = 0.0;
    if (c->sun_up) {
        double cs = n[0] * c->sun_dir[0] + n[1] * c->sun_dir[1] + n[2] * c->sun_dir[2];
        if (cs > 0.0) sun = cs * exp(-render_sun_depth(c, q, 0.0));
    }
    double sky = render_sample(c, c->sky, q);
    uint8_t m = c->material[render_index(c, cell[0], cell[1], cell[2])];
    const double *albedo = m == SNOW_GROUND ? c->def.ground_albedo : c->def.object_albedo;
    for (int k = 0; k < 3; ++k) out[k] = albedo[k] * (sun * c->def.sun_color[k] + sky * c->def.sky_color[k]);
}

/* A triangle hit (render_mesh.c): Lambert with the interpolated vertex
 * normal; the sun passes a shadow ray against the triangles (exact object
 * shadows, no staircase) and the snow's optical depth read at the surface
 * (the sun sweep passes objects when there are triangles, so the volume is
 * smooth across them: snow on a roof shades the roof under it); the sky
 * visibility is read a quarter voxel in front of the face. */
static void shade_triangle(const snow_render_ctx *c, const double p[3], const render_hit *h, double out[3])
{
    const double *n = h->normal;
    double sun = 0.0;
    if (c->sun_up) {
        double cs = n[0] * c->sun_dir[0] + n[1] * c->sun_dir[1] + n[2] * c->sun_dir[2];
        double cf = h->face[0] * c->sun_dir[0] + h->face[1] * c->sun_dir[1] + h->face[2] * c->sun_dir[2];
        if (cs > 0.0 && cf > -0.5) {
            /* Off the surface along the face normal, so the ray does not
             * hit the triangle it starts on. */
            double q[3];
            for (int k = 0; k < 3; ++k) q[k] = p[k] + 1e-3 * h->face[k];
            if (render_mesh_visible(c->mesh, q, c->sun_dir, 4.0 * (c->nx + c->ny + c->nz)))
                sun = cs * exp(-render_sun_depth(c, q, render_sigma_smooth(c, q)));
        }
    }
    double qs[3];
    for (int k = 0; k < 3; ++k) qs[k] = p[k] + 0.25 * h->face[k];
    double sky = render_sample(c, c->sky, qs);
    const double *albedo = h->material == SNOW_GROUND ? c->def.ground_albedo : c->def.object_albedo;
    for (int k = 0; k < 3; ++k) out[k] = albedo[k] * (sun * c->def.sun_color[k] + sky * c->def.sky_color[k]);
}

/* What a ray meets behind the snow: a triangle, an opaque voxel, or
 * nothing inside the grid. */
typedef struct surface_hit {
    int hit;
    double t;        /* ray parameter of the hit; the far end of the grid if none */
    int axis;        /* voxels: axis of the face entered */
    int cell[3];     /* voxels: the opaque voxel */
    render_hit tri;  /* triangles: the hit */
} surface_hit;

static void first_surface(const snow_render_ctx *c, const double o[3], const double dir[3], double t0, double t1,
                          int entry_axis, surface_hit *h)
{
    h->t = t1;
    h->axis = 0;
    h->cell[0] = h->cell[1] = h->cell[2] = 0;
    if (c->mesh) {
        /* From the pinhole: a face on the grid's boundary lies at t0. */
        h->hit = render_mesh_hit(c->mesh, o, dir, 0.0, t1 * (1.0 + 1e-6) + 1e-4, &h->tri);
        if (h->hit) h->t = h->tri.t;
    } else {
        h->hit = find_opaque(c, o, dir, t0, t1, entry_axis, &h->t, &h->axis, h->cell);
    }
}

/* The march along one ray: its lattice, the per-octave phase and
 * extinction, and what has been gathered so far. */
typedef struct march {
    const snow_render_ctx *c;
    const double *o, *dir;
    double t0, jitter, delta, sigma_scale;
    double phase[SNOW_RENDER_OCTAVES_MAX], ext[SNOW_RENDER_OCTAVES_MAX];
    double T, acc_sun, acc_sky;
    /* The far end of the previous sample's segment, reused by the next. */
    double prev_sigma, prev_tau;
    long long prev_i;
} march;

static void march_begin(march *m, const snow_render_ctx *c, const double o[3], const double dir[3], double t0,
                        double jitter)
{
    const snow_render_def *d = &c->def;
    m->c = c;
    m->o = o;
    m->dir = dir;
    m->t0 = t0;
    m->jitter = jitter;
    m->delta = d->step;
    m->sigma_scale = d->optical_depth;
    const double cos_theta = c->sun_dir[0] * dir[0] + c->sun_dir[1] * dir[1] + c->sun_dir[2] * dir[2];
    double g = d->g, weight = 1.0, a = 1.0;
    for (int k = 0; k < d->octaves; ++k) {
        m->phase[k] = weight * render_phase_hg(g, cos_theta);
        m->ext[k] = a;
        g *= d->octave_g;
        weight *= d->octave_contribution;
        a *= d->octave_extinction;
    }
    m->T = 1.0, m->acc_sun = 0.0, m->acc_sky = 0.0;
    m->prev_sigma = 0.0, m->prev_tau = 0.0;
    m->prev_i = -2;
}

/* The part [*t_first, *t_last) of [t0, t_end) worth marching: with
 * empty-space skipping, the part inside the snow's bounding box (empty if
 * the ray misses it). */
static void march_range(const snow_render_ctx *c, const double o[3], const double dir[3], double t0, double t_end,
                        double *t_first, double *t_last)
{
    *t_first = t0, *t_last = t_end;
    if (!c->def.empty_space_skipping) return;
    double s0 = 0, s1 = 0;
    const double lo[3] = {c->snow_lo[0], c->snow_lo[1], c->snow_lo[2]};
    const double hi[3] = {c->snow_hi[0], c->snow_hi[1], c->snow_hi[2]};
    int any_snow = c->snow_lo[0] < c->snow_hi[0];
    if (!any_snow || !clip_box(o, dir, lo, hi, &s0, &s1, NULL)) {
        *t_last = *t_first; /* nothing to march */
    } else {
        if (s0 > *t_first) *t_first = s0;
        if (s1 < *t_last) *t_last = s1;
    }
}

/* Empty-space skipping at p: 1 and the lattice index of the first sample
 * past the cube of (2r-1)^3 unmarked blocks around p's block if that block
 * is unmarked (r > 0); the ray stays in the convex cube up to there, so no
 * skipped sample can see density. 0 if p's block may hold snow. */
static int skip_empty(const march *m, const double p[3], long long *next)
{
    const snow_render_ctx *c = m->c;
    int b[3];
    const int nb[3] = {c->bx, c->by, c->bz};
    for (int a = 0; a < 3; ++a) {
        int v = (int)floor(p[a] / RENDER_BLOCK);
        b[a] = v < 0 ? 0 : (v >= nb[a] ? nb[a] - 1 : v);
    }
    const int r = c->block_free[((size_t)b[2] * c->by + b[1]) * c->bx + b[0]];
    if (r <= 0) return 0;
    double t_exit = INFINITY;
    for (int a = 0; a < 3; ++a) {
        if (m->dir[a] == 0.0) continue;
        double face = (m->dir[a] > 0.0 ? b[a] + r : b[a] - (r - 1)) * (double)RENDER_BLOCK;
        double ta = (face - m->o[a]) / m->dir[a];
        if (ta < t_exit) t_exit = ta;
    }
    *next = (long long)ceil((t_exit - m->t0) / m->delta - m->jitter);
    return 1;
}

/* Sample i at p, density rho > 0: the sample stands for its segment
 * [t - delta/2, t + delta/2]: the view's optical depth over it by Simpson
 * (ends and middle), the sun's depth linear between the values at its
 * ends, and the source weighted by the segment's mean extinction,
 * integrated exactly. Where the sun's depth is a multiple of the view's (a
 * flat face) the segments then telescope to the closed form whatever the
 * density profile; the depth at the sample with a slope from the previous
 * sample instead was +5 % on a slab with the sun 5 degrees up and plain
 * alpha * S(sample) -15 % lit head-on at 1.5 optical depths per step. The
 * far end is the next segment's near end. */
static void march_sample(march *m, long long i, const double p[3], double rho)
{
    const snow_render_ctx *c = m->c;
    const snow_render_def *d = &c->def;
    const double delta = m->delta, sigma_scale = m->sigma_scale, *dir = m->dir;
    double ends[2][3];
    for (int r = 0; r < 3; ++r) {
        ends[0][r] = p[r] - 0.5 * delta * dir[r];
        ends[1][r] = p[r] + 0.5 * delta * dir[r];
    }
    double sigma_near, tau_near;
    if (m->prev_i == i - 1) {
        sigma_near = m->prev_sigma;
        tau_near = m->prev_tau;
    } else {
        sigma_near = sigma_scale * render_density(c, ends[0]);
        tau_near = c->sun_up ? render_sun_depth(c, ends[0], sigma_near) : 0.0;
    }
    const double sigma_far = sigma_scale * render_density(c, ends[1]);
    const double tau_far = c->sun_up ? render_sun_depth(c, ends[1], sigma_far) : 0.0;
    m->prev_sigma = sigma_far;
    m->prev_tau = tau_far;
    m->prev_i = i;
    const double depth = (sigma_near + 4.0 * sigma_scale * rho + sigma_far) * delta / 6.0;
    const double sigma = depth / delta;
    const double alpha = -expm1(-depth);
    double sun = 0.0;
    if (c->sun_up) {
        const double slope = (tau_far - tau_near) / delta;
        for (int k = 0; k < d->octaves; ++k) {
            /* Past e^-40 the light is nil; skipping it also keeps exp
             * out of the slow subnormal range deep in shadow. */
            if (m->ext[k] * tau_near >= 40.0) continue;
            double x = sigma + m->ext[k] * slope;
            double seg = fabs(x * delta) < 1e-9 ? delta : -expm1(-x * delta) / x;
            sun += m->phase[k] * exp(-m->ext[k] * tau_near) * sigma * seg;
        }
        /* Object shadows from the triangles (one-voxel penumbra). */
        if (c->sun_vis && sun > 0.0) sun *= render_sample(c, c->sun_vis, p);
    }
    double sky = render_sample(c, c->sky, p);
    m->acc_sun += m->T * sun;
    m->acc_sky += m->T * alpha * sky;
    m->T *= 1.0 - alpha;
}

/* The snow along [t_first, t_last), on the lattice t0 + (i + jitter) delta
 * whatever is skipped, so empty-space skipping changes the run time, not
 * the picture; stops once the snow is opaque. */
static void march_snow(march *m, double t_first, double t_last)
{
    const snow_render_ctx *c = m->c;
    const int skipping = c->def.empty_space_skipping;
    long long i = (long long)ceil((t_first - m->t0) / m->delta - m->jitter);
    if (i < 0) i = 0;
    for (;;) {
        double t = m->t0 + ((double)i + m->jitter) * m->delta;
        if (t >= t_last) break;
        double p[3] = {m->o[0] + t * m->dir[0], m->o[1] + t * m->dir[1], m->o[2] + t * m->dir[2]};
        long long next;
        if (skipping && skip_empty(m, p, &next)) {
            i = next > i ? next : i + 1;
            continue;
        }
        double rho = render_density(c, p);
        if (rho > 0.0) {
            march_sample(m, i, p, rho);
            if (m->T < RENDER_MIN_TRANSMITTANCE) break;
        }
        ++i;
    }
}

/* Radiance of what lies behind the snow: the surface hit, else the sky;
 * nothing (and T = 0) where the snow is opaque. */
static void shade_behind(const snow_render_ctx *c, const double o[3], const double dir[3], const surface_hit *h,
                         double *T, double out[3])
{
    out[0] = out[1] = out[2] = 0.0;
    if (!(*T >= RENDER_MIN_TRANSMITTANCE)) {
        *T = 0.0;
        return;
    }
    if (!h->hit) {
        render_background(c, dir, out);
        return;
    }
    double p[3] = {o[0] + h->t * dir[0], o[1] + h->t * dir[1], o[2] + h->t * dir[2]};
    if (c->mesh)
        shade_triangle(c, p, &h->tri, out);
    else
        shade_opaque(c, p, dir, h->axis, h->cell, out);
}

/* Radiance along one ray; `jitter` in [0, 1) places the march samples:
 * clip to the grid, find the surface, march the snow in front of it, shade
 * what lies behind, and add the snow's light. */
static void trace(const snow_render_ctx *c, const double o[3], const double dir[3], double jitter, double out[3])
{
    const double box_lo[3] = {0, 0, 0}, box_hi[3] = {c->nx, c->ny, c->nz};
    double t0, t1;
    int entry_axis;
    if (!clip_box(o, dir, box_lo, box_hi, &t0, &t1, &entry_axis)) {
        render_background(c, dir, out);
        return;
    }
    surface_hit h;
    first_surface(c, o, dir, t0, t1, entry_axis, &h);
    double t_first, t_last;
    march_range(c, o, dir, t0, h.hit ? h.t : t1, &t_first, &t_last);
    march m;
    march_begin(&m, c, o, dir, t0, jitter);
    march_snow(&m, t_first, t_last);
    double behind[3];
    shade_behind(c, o, dir, &h, &m.T, behind);
    /* Source normalised so a flat semi-infinite field lit and seen head-on
     * with the isotropic phase has the radiance of a Lambert surface of
     * albedo `albedo`: the factor 2 stands in for the light that multiple
     * scattering would return (docs/render.md). */
    const snow_render_def *d = &c->def;
    const double w = 2.0 * d->albedo;
    const double acc_sun = c->sun_up ? m.acc_sun : 0.0;
    for (int k = 0; k < 3; ++k)
        out[k] = w * (acc_sun * d->sun_color[k] + m.acc_sky * d->sky_color[k]) + m.T * behind[k];
}

static void pixel(const snow_render_ctx *c, const render_view *v, int px, int py, double out[3])
{
    const int spp = c->def.spp;
    const uint64_t stream = (RENDER_TAG_PIXEL << 32) | ((uint64_t)py * (uint64_t)v->width + (uint64_t)px);
    double sum[3] = {0, 0, 0};
    for (int s = 0; s < spp; ++s) {
        uint32_t r[4];
        snow_rng_u32x4(c->def.seed, stream, (uint64_t)s, r);
        const double scale = 1.0 / 4294967296.0;
        double sx = spp == 1 ? 0.5 : r[0] * scale, sy = spp == 1 ? 0.5 : r[1] * scale;
        double dir[3], rad[3];
        render_view_ray(v, px, py, sx, sy, dir);
        trace(c, v->origin, dir, r[2] * scale, rad);
        for (int k = 0; k < 3; ++k) sum[k] += rad[k];
    }
    for (int k = 0; k < 3; ++k) out[k] = sum[k] / spp;
}

static snow_status draw(snow_render_ctx *c, const snow_render_camera *cam, float *radiance, uint8_t *rgb)
{
    SNOW_RETURN_IF(c == NULL || cam == NULL, SNOW_ERR_ARGUMENT, "snow_render_draw: NULL argument");
    SNOW_RETURN_IF(radiance == NULL && rgb == NULL, SNOW_ERR_ARGUMENT,
                   "snow_render_draw: the image buffer is NULL");
    render_view v;
    SNOW_FORWARD(render_view_setup(c, cam, &v));
    /* Tiles of 16x16 pixels, handed out dynamically, in chunks with a
     * progress report after each. The chunk is sized so a report comes
     * about every REPORT_S seconds (the caller's chance to stop: Ctrl-C in
     * Python is answered there, docs/conventions.md), never under
     * 4 tiles per thread, so a thread that the shared machine deschedules
     * stalls few barriers; without a callback one chunk is the whole
     * picture. Pixels are independent: the chunks do not change them. */
    const double REPORT_S = 0.25;
    const int tiles_x = (v.width + TILE - 1) / TILE, tiles_y = (v.height + TILE - 1) / TILE;
    const int tiles = tiles_x * tiles_y, fewest = 4 * c->threads;
    int chunk = c->def.progress.fn != NULL && fewest < tiles ? fewest : tiles;
    for (int first = 0; first < tiles;) {
        const int count = chunk < tiles - first ? chunk : tiles - first;
        const double started = omp_get_wtime();
#pragma omp parallel for schedule(dynamic, 1) num_threads(c->threads)
        for (int k = 0; k < count; ++k) {
            const int tile = first + k, tx = tile % tiles_x, ty = tile / tiles_x;
            for (int py = ty * TILE; py < (ty + 1) * TILE && py < v.height; ++py)
                for (int px = tx * TILE; px < (tx + 1) * TILE && px < v.width; ++px) {
                    double rad[3];
                    pixel(c, &v, px, py, rad);
                    size_t at = 3 * ((size_t)py * (size_t)v.width + (size_t)px);
                    for (int k = 0; k < 3; ++k) {
                        if (radiance) radiance[at + k] = (float)rad[k];
                        if (rgb) rgb[at + k] = render_encode_srgb(render_tone(c->exposure_scale * rad[k]));
                    }
                }
        }
        first += count;
        if (c->def.progress.fn == NULL) continue;
        if (c->def.progress.fn(c->def.progress.user, "render", first, tiles) != 0)
            return snow_fail(SNOW_ERR_STATE, "render: interrupted by the progress callback");
        /* The next chunk: REPORT_S at this chunk's pace, at most twice as big. */
        const double spent = omp_get_wtime() - started;
        const double want = spent > 0 ? count * REPORT_S / spent : 2.0 * count;
        chunk = want > 2.0 * count ? 2 * count : want < fewest ? fewest : (int)want;
    }
    return SNOW_OK;
}

snow_status snow_render_draw(snow_render_ctx *c, const snow_render_camera *cam, uint8_t *rgb)
{
    SNOW_RETURN_IF(rgb == NULL, SNOW_ERR_ARGUMENT, "snow_render_draw: rgb is NULL");
    return draw(c, cam, NULL, rgb);
}

snow_status snow_render_draw_radiance(snow_render_ctx *c, const snow_render_camera *cam, float *rgb)
{
    SNOW_RETURN_IF(rgb == NULL, SNOW_ERR_ARGUMENT, "snow_render_draw_radiance: rgb is NULL");
    return draw(c, cam, rgb, NULL);
}
