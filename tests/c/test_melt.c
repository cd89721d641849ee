/* Melt (SPEC 5): the Fourier mode of the heat equation (accuracy, 1000x the
 * explicit limit, observed order 2), eq. 8's expected value in full sun,
 * an enclosed voxel, exact traversal, solar position, collapse (exact free
 * drop, stacked clumps, loss through the bottom, never into an object),
 * every shortcut against the full work, resume, threads, mass, latent heat
 * and parameter checks. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "check_suite.h"
#include "melt_internal.h"

static const double PI = 3.14159265358979323846;

/* Only conduction: every radiative and air term off, nothing falls. */
static snow_melt_def conduction_only(void)
{
    snow_melt_def d = snow_melt_def_default();
    d.sun = d.sky = d.objects = d.air = d.collapse = 0;
    return d;
}

static void run_steps(snow_grid *g, const snow_melt_def *d)
{
    ck_assert_msg(snow_melt_run(g, d, NULL) == SNOW_OK, "%s", snow_last_error());
}

/* ---- Heat equation: a snow cube inside object walls at T_W. */
static const double T_W = -10.0, AMP = -5.0, BOX = 0.62; /* m between the wall centres */

/* n^3 grid, walls at i = 0 and n-1, snow between with T_W + AMP * mode. */
static snow_grid *fourier_box(int n)
{
    snow_grid *g = test_grid_new(n, n, n, BOX / (n - 1));
    ck_assert_int_eq(snow_grid_add_temperature(g, (float)T_W), SNOW_OK);
    for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                size_t i = snow_index(g, x, y, z);
                int wall = x == 0 || y == 0 || z == 0 || x == n - 1 || y == n - 1 || z == n - 1;
                g->material[i] = wall ? SNOW_OBJECT : SNOW_SNOW;
                double mode = sin(PI * x / (n - 1)) * sin(PI * y / (n - 1)) * sin(PI * z / (n - 1));
                g->temperature[i] = (float)(wall ? T_W : T_W + AMP * mode);
            }
    return g;
}

/* Amplitude of the mode (projection), and the extremes of the snow. */
static double amplitude(const snow_grid *g, int n, double *lo, double *hi)
{
    double num = 0, den = 0;
    *lo = INFINITY;
    *hi = -INFINITY;
    for (int z = 1; z < n - 1; ++z)
        for (int y = 1; y < n - 1; ++y)
            for (int x = 1; x < n - 1; ++x) {
                double t = g->temperature[snow_index(g, x, y, z)];
                double mode = sin(PI * x / (n - 1)) * sin(PI * y / (n - 1)) * sin(PI * z / (n - 1));
                num += (t - T_W) * mode;
                den += mode * mode;
                if (t < *lo) *lo = t;
                if (t > *hi) *hi = t;
            }
    return num / den;
}

/* Relative error of the mode's decay against the continuum heat equation,
 * exp(-3 alpha (pi/L)^2 t), after `steps` steps of `dt`. */
static double decay_error(int n, double dt, int steps, int explicit_update, double *lo, double *hi)
{
    snow_grid *g = fourier_box(n);
    snow_melt_def d = conduction_only();
    d.substep = 1e7; /* sub-steps from the conduction limit only */
    d.dt = dt;
    d.steps = steps;
    d.explicit_update = explicit_update;
    d.max_substeps = SNOW_MELT_SUBSTEPS_MAX;
    run_steps(g, &d);
    double alpha = d.snow_conductivity / (d.snow_density * d.snow_heat_capacity);
    double exact = exp(-3.0 * alpha * PI * PI / (BOX * BOX) * dt * steps);
    double a = amplitude(g, n, lo, hi) / AMP;
    snow_grid_free(g);
    return fabs(a - exact) / exact;
}

START_TEST(fourier_mode_decays_like_the_heat_equation)
{
    double lo, hi;
    /* 300 six-minute steps: the mode decays to about e^-1. */
    double err = decay_error(32, 360.0, 300, 0, &lo, &hi);
    ck_assert_msg(err < 0.01, "32^3 decay error %g", err);
    ck_assert(lo >= T_W + AMP - 1e-4 && hi <= T_W + 1e-4);
    /* The thesis's explicit update below its limit gives the same. */
    double err_explicit = decay_error(32, 360.0, 300, 1, &lo, &hi);
    ck_assert_msg(fabs(err_explicit - err) < 1e-6, "explicit %g vs default %g", err_explicit, err);
}
END_TEST

START_TEST(thousand_times_the_explicit_limit)
{
    snow_melt_def d = conduction_only();
    double cond, update;
    ck_assert_int_eq(snow_melt_explicit_limits(&d, BOX / 31, &cond, &update), SNOW_OK);
    double lo, hi;
    /* One step of 1000 limits: sub-steps keep it bounded and accurate. */
    double err = decay_error(32, 1000.0 * cond, 1, 0, &lo, &hi);
    ck_assert_msg(isfinite(lo) && isfinite(hi), "not finite");
    ck_assert_msg(lo >= T_W + AMP - 1e-4 && hi <= T_W + 1e-4, "maximum principle broken: [%g, %g]", lo, hi);
    ck_assert_msg(err < 0.015, "decay error %g at 1000x the limit", err);
    /* The explicit update refuses it instead of blowing up. */
    snow_grid *g = fourier_box(32);
    d.explicit_update = 1;
    d.dt = 1000.0 * cond;
    snow_melt *m = NULL;
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_ERR_UNSTABLE);
    ck_assert_ptr_null(m);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "unstable"));
    snow_grid_free(g);
}
END_TEST

START_TEST(observed_spatial_order_is_two)
{
    snow_melt_def d = conduction_only();
    double t_end = 9.0e4, err[3];
    const int sizes[3] = {10, 19, 37};
    for (int k = 0; k < 3; ++k) {
        double cond;
        ck_assert_int_eq(snow_melt_explicit_limits(&d, BOX / (sizes[k] - 1), &cond, NULL), SNOW_OK);
        int steps = (int)ceil(t_end / (0.25 * cond));
        double lo, hi;
        err[k] = decay_error(sizes[k], t_end / steps, steps, 0, &lo, &hi);
    }
    /* d halves from one size to the next. */
    double p1 = log(err[0] / err[1]) / log(2.0), p2 = log(err[1] / err[2]) / log(2.0);
    ck_assert_msg(p1 > 1.8 && p1 < 2.2 && p2 > 1.8 && p2 < 2.2, "orders %g %g (errors %g %g %g)", p1, p2, err[0],
                  err[1], err[2]);
}
END_TEST

/* ---- Rays. */

/* Flat open field: ground z = 0, one snow layer z = 1. */
static snow_grid *field(void)
{
    snow_grid *g = test_grid_new(16, 16, 8, 0.02);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) {
            g->material[snow_index(g, x, y, 0)] = SNOW_GROUND;
            g->material[snow_index(g, x, y, 1)] = SNOW_SNOW;
        }
    return g;
}

static const melt_surface *surface_at(const snow_melt *m, int64_t idx)
{
    for (int64_t i = 0; i < m->surf_count; ++i)
        if (m->surf[i].idx == idx) return &m->surf[i];
    return NULL;
}

/* Mean and standard error of t_s at the field's centre over many seeds. */
static void sun_statistics(int fresh, const double sun[3], double *mean, double *se)
{
    const int seeds = 250;
    double s1 = 0, s2 = 0;
    for (int seed = 0; seed < seeds; ++seed) {
        snow_grid *g = field();
        snow_melt_def d = snow_melt_def_default();
        d.seed = (uint64_t)seed + 1;
        d.fresh_rays = fresh;
        snow_melt *m = NULL;
        ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
        ck_assert_int_eq(melt_rays_update(m, sun), SNOW_OK);
        const melt_surface *sv = surface_at(m, (int64_t)snow_index(g, 8, 8, 1));
        ck_assert_ptr_nonnull(sv);
        s1 += sv->t_s;
        s2 += sv->t_s * sv->t_s;
        snow_melt_free(m);
        snow_grid_free(g);
    }
    *mean = s1 / seeds;
    double var = (s2 - s1 * s1 / seeds) / (seeds - 1);
    *se = sqrt(var > 0 ? var / seeds : 0);
}

START_TEST(full_sun_on_an_open_field_matches_eq8)
{
    snow_melt_def d = snow_melt_def_default();
    const double el = 0.5, az = 2.4;
    const double sun[3] = {cos(el) * sin(az), cos(el) * cos(az), sin(el)};
    /* B = 1, normal up, every ray reaches the dome: E[cos] over a uniform hemisphere is 1/2. */
    double expected = (d.t_sun * sun[2] + d.sky_rays * d.t_sky * 0.5) / (d.sky_rays + 1);
    for (int fresh = 0; fresh <= 1; ++fresh) {
        double mean, se;
        sun_statistics(fresh, sun, &mean, &se);
        double tol = 3 * se > 1e-6 ? 3 * se : 1e-6;
        ck_assert_msg(fabs(mean - expected) <= tol, "fresh %d: mean %.7f expected %.7f (3 SE %.2g)", fresh, mean,
                      expected, 3 * se);
    }
}
END_TEST

START_TEST(mirror_sides_are_not_walls)
{
    /* A snow layer reaching the grid's sides: the scene continues there
     * (SPEC 1), so border voxels face up like the others and keep pace. */
    snow_grid *g = field();
    snow_melt_def d = snow_melt_def_default();
    d.steps = 20;
    d.collapse = 0;
    snow_melt *m = NULL;
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
    const double sun[3] = {0.3, -0.5, 0.81};
    ck_assert_int_eq(melt_rays_update(m, sun), SNOW_OK);
    ck_assert_int_eq(m->surf_count, 16 * 16);
    for (int64_t i = 0; i < m->surf_count; ++i) {
        ck_assert_int_eq(m->surf[i].air_mask, 1 << 5);
        ck_assert_int_eq(m->surf[i].n_air, 1);
    }
    snow_melt_free(m);
    d.sky = 0; /* the sun alone is the same everywhere: so is every temperature */
    run_steps(g, &d);
    float corner = g->temperature[snow_index(g, 0, 0, 1)], centre = g->temperature[snow_index(g, 8, 8, 1)];
    ck_assert_float_eq(corner, centre);
    ck_assert(centre > (float)d.t_snow_initial);
    snow_grid_free(g);
}
END_TEST

START_TEST(enclosed_voxel_sees_no_sky)
{
    /* A hollow object box with one snow voxel on its cavity floor. */
    snow_grid *g = test_grid_new(9, 9, 9, 0.02);
    for (int z = 1; z <= 7; ++z)
        for (int y = 1; y <= 7; ++y)
            for (int x = 1; x <= 7; ++x) {
                int inside = x > 1 && x < 7 && y > 1 && y < 7 && z > 1 && z < 7;
                g->material[snow_index(g, x, y, z)] = inside ? SNOW_AIR : SNOW_OBJECT;
            }
    int64_t idx = (int64_t)snow_index(g, 4, 4, 2);
    g->material[idx] = SNOW_SNOW;
    snow_melt_def d = snow_melt_def_default();
    snow_melt *m = NULL;
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
    const double sun[3] = {0, 0, 1};
    ck_assert_int_eq(melt_rays_update(m, sun), SNOW_OK);
    const melt_surface *sv = surface_at(m, idx);
    ck_assert_ptr_nonnull(sv);
    ck_assert(sv->t_s == 0.0);
    ck_assert(m->slots[sv->slot].sky == 0.0);
    /* The warm walls (2 C) are what it sees instead. */
    ck_assert(sv->t_b > 0.0);
    snow_melt_free(m);
    snow_grid_free(g);
}
END_TEST

/* The 40^3 lantern under `depth` voxels of snow, with pits dug at z in
 * [z0, z1) where (a x + b y) % period == 0 (uneven tile tops). */
static snow_grid *pitted_lantern(int depth, int z0, int z1, int a, int b, int period)
{
    snow_grid *g = test_scene_new("lantern", 40, depth);
    for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 40; ++x)
            for (int z = z0; z < z1 && (x * a + y * b) % period == 0; ++z)
                if (g->material[snow_index(g, x, y, z)] == SNOW_SNOW) g->material[snow_index(g, x, y, z)] = SNOW_AIR;
    return g;
}

START_TEST(traversal_is_exact)
{
    /* Against fine stepping along random rays in a random grid. */
    snow_grid *g = test_grid_new(12, 10, 9, 1.0);
    for (int64_t i = 0; i < g->count; ++i) {
        uint32_t w[4];
        snow_rng_u32x4(7, 1, (uint64_t)i, w);
        g->material[i] = w[0] % 9 == 0 ? SNOW_OBJECT : SNOW_AIR;
    }
    int mismatches = 0;
    for (int r = 0; r < 400; ++r) {
        double u[2], v[2];
        snow_rng_uniform2(3, 2, (uint64_t)r, u);
        snow_rng_uniform2(3, 3, (uint64_t)r, v);
        double o[3] = {1 + 10 * u[0], 1 + 8 * u[1], 1 + 7 * v[0]};
        double ct = 2 * v[1] - 1, st = sqrt(1 - ct * ct), phi = 2 * PI * u[0] * 7.3;
        double dir[3] = {st * cos(phi), st * sin(phi), ct};
        double dist;
        melt_bounds b = {.za = 9, .lo = {0, 0, 9}, .hi = {0, 0, 9}}; /* no shortcuts */
        int64_t hit = melt_trace(g->material, 12, 10, 9, &b, o, dir, &dist);
        int64_t start = (int64_t)snow_index(g, (int)o[0], (int)o[1], (int)o[2]), ref = MELT_RAY_SKY;
        for (double t = 0; t < 40; t += 1e-4) {
            double p[3] = {o[0] + t * dir[0], o[1] + t * dir[1], o[2] + t * dir[2]};
            if (p[2] < 0) { ref = MELT_RAY_BOTTOM; break; }
            if (p[0] < 0 || p[1] < 0 || p[0] >= 12 || p[1] >= 10 || p[2] >= 9) break;
            int64_t i = (int64_t)snow_index(g, (int)p[0], (int)p[1], (int)p[2]);
            if (i != start && g->material[i] != SNOW_AIR) { ref = i; break; }
        }
        mismatches += hit != ref;
    }
    /* Fine stepping can only miss a corner cut shorter than its step. */
    ck_assert_msg(mismatches <= 1, "%d of 400 rays differ from fine stepping", mismatches);
    snow_grid_free(g);
    /* The early exit above the scene's bounds and the jumps over tiles below
     * a rising ray change no hit: half the rays start low over a field with
     * pits (uneven tile tops). */
    g = pitted_lantern(2, 3, 6, 7, 3, 5);
    snow_melt_def d = snow_melt_def_default();
    snow_melt *m = NULL;
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
    ck_assert(m->bounds.za < 10 && m->bounds.hi[2] > 30 && m->bounds.hi[0] - m->bounds.lo[0] < 30);
    melt_bounds none = {.za = 40, .lo = {0, 0, 40}, .hi = {0, 0, 40}}; /* no shortcuts */
    /* The same bounds without the layers' rectangles: those end a rising
     * ray earlier (a shorter distance to the dome), never change a hit. */
    melt_bounds no_layers = m->bounds;
    no_layers.layer = NULL;
    int earlier = 0;
    for (int r = 0; r < 4000; ++r) {
        double u[2], v[2];
        snow_rng_uniform2(5, 2, (uint64_t)r, u);
        snow_rng_uniform2(5, 3, (uint64_t)r, v);
        double o[3] = {40 * u[0], 40 * u[1], r % 2 ? 3 + 36 * v[0] : 4 + 2 * v[0]};
        double ct = r % 2 ? 2 * v[1] - 1 : 0.3 * v[1], st = sqrt(1 - ct * ct), phi = 2 * PI * u[1] * 5.1;
        double dir[3] = {st * cos(phi), st * sin(phi), ct}, d1, d2;
        int64_t a = melt_trace(g->material, 40, 40, 40, &m->bounds, o, dir, &d1);
        int64_t b = melt_trace(g->material, 40, 40, 40, &none, o, dir, &d2);
        ck_assert_int_eq(a, b);
        if (a >= 0) ck_assert_double_eq_tol(d1, d2, 1e-9 * d2); /* after a jump: computed, not summed */
        double d3;
        ck_assert_int_eq(melt_trace(g->material, 40, 40, 40, &no_layers, o, dir, &d3), a);
        earlier += a == MELT_RAY_SKY && d1 < d3;
    }
    ck_assert_msg(earlier > 10, "the layers ended only %d rays early", earlier);
    /* Straight up over the field (no side to leave a tile by) and under the lantern's roof. */
    const double up[3] = {0, 0, 1}, field[3] = {1.5, 1.5, 6.5}, eaves[3] = {20.5, 13.5, 6.5};
    double d1;
    ck_assert_int_eq(melt_trace(g->material, 40, 40, 40, &m->bounds, field, up, &d1), MELT_RAY_SKY);
    int64_t roof = melt_trace(g->material, 40, 40, 40, &none, eaves, up, &d1);
    ck_assert_int_eq(melt_trace(g->material, 40, 40, 40, &m->bounds, eaves, up, &d1), roof);
    snow_melt_free(m);
    snow_grid_free(g);
    /* Across empty blocks: single voxels scattered in the air, so that
     * many blocks hold one or two, over a field of snow (rays from the
     * field and from the air, rising and falling). */
    g = test_grid_new(48, 40, 44, 1.0);
    for (int64_t i = 0; i < g->count; ++i) {
        uint32_t w[4];
        snow_rng_u32x4(9, 4, (uint64_t)i, w);
        g->material[i] = i < 3 * 48 * 40 ? SNOW_SNOW : w[0] % 1500 == 0 ? SNOW_OBJECT : SNOW_AIR;
    }
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
    ck_assert(m->bounds.block_solid != NULL);
    melt_bounds open = {.za = 44, .lo = {0, 0, 44}, .hi = {0, 0, 44}}; /* no shortcuts */
    int hits = 0;
    for (int r = 0; r < 4000; ++r) {
        double u[2], v[2];
        snow_rng_uniform2(6, 2, (uint64_t)r, u);
        snow_rng_uniform2(6, 3, (uint64_t)r, v);
        double o[3] = {48 * u[0], 40 * u[1], r % 2 ? 3.5 : 3 + 40 * v[0]};
        double ct = 2 * v[1] - 1, st = sqrt(1 - ct * ct), phi = 2 * PI * u[1] * 3.7;
        double dir[3] = {st * cos(phi), st * sin(phi), ct}, d1, d2;
        int64_t a = melt_trace(g->material, 48, 40, 44, &m->bounds, o, dir, &d1);
        ck_assert_int_eq(a, melt_trace(g->material, 48, 40, 44, &open, o, dir, &d2));
        if (a >= 0) ck_assert_double_eq_tol(d1, d2, 1e-9 * d2);
        hits += a >= 3 * 48 * 40; /* one of the scattered voxels */
    }
    ck_assert_msg(hits > 30, "only %d rays met a scattered voxel", hits);
    snow_melt_free(m);
    snow_grid_free(g);
}
END_TEST

START_TEST(resumed_traversal_is_the_traversal)
{
    /* Rays over a pitted field and at the lantern; then every snow voxel
     * they hit melts (as a step melts the voxels rays had hit), and each such
     * ray resumed in its old hit voxel must find what a ray cast again from
     * its origin finds, with the bounds of the melted grid and without. */
    snow_grid *g = pitted_lantern(3, 4, 7, 5, 3, 7);
    snow_melt_def d = snow_melt_def_default();
    snow_melt *m = NULL;
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
    enum { RAYS = 4000 };
    static double o[RAYS][3], dir[RAYS][3];
    static int64_t hit[RAYS];
    for (int r = 0; r < RAYS; ++r) {
        double u[2], v[2];
        snow_rng_uniform2(8, 2, (uint64_t)r, u);
        snow_rng_uniform2(8, 3, (uint64_t)r, v);
        o[r][0] = 40 * u[0];
        o[r][1] = 40 * u[1];
        o[r][2] = r % 2 ? 4 + 3 * v[0] : 4 + 30 * v[0];
        double ct = r % 3 ? 0.6 * v[1] : 2 * v[1] - 1, st = sqrt(1 - ct * ct), phi = 2 * PI * u[1] * 6.1;
        dir[r][0] = st * cos(phi);
        dir[r][1] = st * sin(phi);
        dir[r][2] = ct;
        double l;
        hit[r] = melt_trace(g->material, 40, 40, 40, &m->bounds, o[r], dir[r], &l);
    }
    snow_melt_free(m);
    int resumed = 0, again = 0, sky = 0;
    for (int r = 0; r < RAYS; ++r)
        if (hit[r] >= 0 && g->material[hit[r]] == SNOW_SNOW) g->material[hit[r]] = SNOW_AIR;
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
    melt_bounds none = {.za = 40, .lo = {0, 0, 40}, .hi = {0, 0, 40}}; /* no shortcuts */
    for (int r = 0; r < RAYS; ++r) {
        if (hit[r] < 0 || g->material[hit[r]] != SNOW_AIR) continue; /* not a melted hit */
        for (int k = 0; k < 2; ++k) {
            const melt_bounds *b = k ? &none : &m->bounds;
            double d1, d2;
            int64_t a = melt_trace(g->material, 40, 40, 40, b, o[r], dir[r], &d1);
            int64_t c = melt_trace_from(g->material, 40, 40, 40, b, o[r], dir[r], hit[r], &d2);
            ck_assert_msg(a == c, "ray %d: cast %lld, resumed %lld", r, (long long)a, (long long)c);
            if (a >= 0) ck_assert_double_eq_tol(d1, d2, 1e-9 * d1);
        }
        ++resumed;
        int64_t a = melt_trace(g->material, 40, 40, 40, &m->bounds, o[r], dir[r], &(double){0});
        again += a >= 0;
        sky += a == MELT_RAY_SKY;
    }
    ck_assert_msg(resumed > 500 && again > 100 && sky > 100, "resumed %d rays: %d hit again, %d reach the sky", resumed,
                  again, sky);
    snow_melt_free(m);
    snow_grid_free(g);
}
END_TEST

START_TEST(solar_position)
{
    double s[3];
    /* Equinox-ish noon on the equator: overhead within the declination. */
    ck_assert_int_eq(snow_sun_direction(0.0, 80, 12.0, s), SNOW_OK);
    ck_assert(s[2] > 0.999);
    /* Latitude 40 N, 21 June noon: elevation 90 - 40 + 23.44, due south. */
    ck_assert_int_eq(snow_sun_direction(40.0, 172, 12.0, s), SNOW_OK);
    ck_assert_msg(fabs(asin(s[2]) * 180 / PI - 73.44) < 0.1, "elevation %g", asin(s[2]) * 180 / PI);
    ck_assert(fabs(s[0]) < 1e-12 && s[1] < 0);
    /* Morning in the east, afternoon in the west, symmetric about noon. */
    double a[3], b[3];
    snow_sun_direction(39.7, 15, 9.0, a);
    snow_sun_direction(39.7, 15, 15.0, b);
    ck_assert(a[0] > 0 && b[0] < 0 && fabs(a[0] + b[0]) < 1e-12 && fabs(a[2] - b[2]) < 1e-12);
    ck_assert(fabs(a[0] * a[0] + a[1] * a[1] + a[2] * a[2] - 1) < 1e-12);
    /* Midnight: below the horizon. */
    snow_sun_direction(39.7, 15, 0.0, a);
    ck_assert(a[2] < 0);
    ck_assert_int_eq(snow_sun_direction(91.0, 15, 9.0, a), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_sun_direction(10.0, 0, 9.0, a), SNOW_ERR_ARGUMENT);
}
END_TEST

/* ---- Collapse. */

static void put_box(snow_grid *g, int x0, int y0, int z0, int x1, int y1, int z1, uint8_t mat, float t)
{
    for (int z = z0; z <= z1; ++z)
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                g->material[snow_index(g, x, y, z)] = mat;
                if (g->temperature) g->temperature[snow_index(g, x, y, z)] = t;
            }
}

static snow_melt_def cold_collapse(void)
{
    snow_melt_def d = conduction_only();
    d.collapse = 1;
    d.steps = 1;
    d.snow_conductivity = 1e-9; /* temperatures stay as laid, to follow them */
    d.object_conductivity = d.ground_conductivity = 0;
    return d;
}

START_TEST(clump_falls_exactly_its_free_distance)
{
    snow_grid *g = test_grid_new(10, 10, 20, 0.02);
    ck_assert_int_eq(snow_grid_add_temperature(g, 0.0f), SNOW_OK);
    ck_assert_int_eq(snow_grid_add_deposit_step(g), SNOW_OK);
    put_box(g, 0, 0, 0, 9, 9, 1, SNOW_GROUND, 1.0f);
    put_box(g, 3, 3, 10, 4, 5, 12, SNOW_SNOW, -5.0f);
    /* Mark each voxel to follow it. */
    for (int z = 10; z <= 12; ++z) {
        g->temperature[snow_index(g, 3, 3, z)] = (float)(-10 - z);
        g->deposit_step[snow_index(g, 4, 5, z)] = (uint32_t)z;
    }
    snow_melt_def d = cold_collapse();
    snow_melt_profile p;
    ck_assert_int_eq(snow_melt_run(g, &d, &p), SNOW_OK);
    /* Lowest voxel at z = 10 over ground top z = 1: it falls 8. */
    for (int z = 2; z <= 4; ++z) {
        for (int y = 3; y <= 5; ++y)
            for (int x = 3; x <= 4; ++x) ck_assert_uint_eq(g->material[snow_index(g, x, y, z)], SNOW_SNOW);
        ck_assert_float_eq(g->temperature[snow_index(g, 3, 3, z)], (float)(-10 - (z + 8)));
        ck_assert_uint_eq(g->deposit_step[snow_index(g, 4, 5, z)], (uint32_t)(z + 8));
    }
    int64_t c[4];
    snow_grid_count_materials(g, c);
    ck_assert_int_eq(c[SNOW_SNOW], 18);
    ck_assert_int_eq(p.drops, 1);
    ck_assert_int_eq(p.lost, 0);
    snow_grid_free(g);
}
END_TEST

START_TEST(stacked_clumps_both_land)
{
    snow_grid *g = test_grid_new(10, 10, 24, 0.02);
    ck_assert_int_eq(snow_grid_add_temperature(g, 0.0f), SNOW_OK);
    put_box(g, 0, 0, 0, 9, 9, 0, SNOW_GROUND, 1.0f);
    put_box(g, 2, 2, 6, 6, 6, 7, SNOW_SNOW, -5.0f);    /* lower, wide */
    put_box(g, 3, 3, 12, 4, 4, 14, SNOW_SNOW, -7.0f);  /* upper, narrow, over the lower one */
    put_box(g, 8, 8, 18, 8, 8, 18, SNOW_SNOW, -9.0f);  /* a lone voxel beside them */
    snow_melt_def d = cold_collapse();
    snow_melt_profile p;
    ck_assert_int_eq(snow_melt_run(g, &d, &p), SNOW_OK);
    ck_assert_uint_eq(g->material[snow_index(g, 2, 2, 1)], SNOW_SNOW);
    ck_assert_uint_eq(g->material[snow_index(g, 6, 6, 2)], SNOW_SNOW);
    ck_assert_uint_eq(g->material[snow_index(g, 2, 2, 3)], SNOW_AIR);
    for (int z = 3; z <= 5; ++z) {
        ck_assert_uint_eq(g->material[snow_index(g, 3, 3, z)], SNOW_SNOW);
        ck_assert_float_eq(g->temperature[snow_index(g, 4, 4, z)], -7.0f);
    }
    ck_assert_uint_eq(g->material[snow_index(g, 3, 3, 6)], SNOW_AIR);
    ck_assert_uint_eq(g->material[snow_index(g, 8, 8, 1)], SNOW_SNOW);
    int64_t c[4];
    snow_grid_count_materials(g, c);
    ck_assert_int_eq(c[SNOW_SNOW], 50 + 12 + 1);
    snow_grid_free(g);
}
END_TEST

START_TEST(clump_without_support_is_lost)
{
    snow_grid *g = test_grid_new(6, 6, 10, 0.02);
    put_box(g, 1, 1, 4, 2, 2, 5, SNOW_SNOW, 0.0f);
    put_box(g, 4, 4, 0, 4, 4, 2, SNOW_OBJECT, 0.0f);
    put_box(g, 4, 4, 6, 4, 4, 6, SNOW_SNOW, 0.0f);
    snow_melt_def d = cold_collapse();
    snow_melt_profile p;
    ck_assert_int_eq(snow_melt_run(g, &d, &p), SNOW_OK);
    ck_assert_int_eq(p.lost, 8);
    ck_assert_int_eq(p.remaining, 1);
    ck_assert_uint_eq(g->material[snow_index(g, 4, 4, 3)], SNOW_SNOW);
    ck_assert_int_eq(p.initial_snow, p.melted + p.lost + p.remaining);
    snow_grid_free(g);
}
END_TEST

/* Random objects and snow under a hot sun: objects never change, no snow
 * ends inside one, mass adds up, and nothing is left floating. */
/* Ground, random blocks and shelves (some floating), half the air snow. */
static snow_grid *random_scene(int trial)
{
    snow_grid *g = test_grid_new(20, 20, 24, 0.02);
    put_box(g, 0, 0, 0, 19, 19, 0, SNOW_GROUND, 0.0f);
    for (int b = 0; b < 6; ++b) {
        uint32_t w[4];
        snow_rng_u32x4(11, (uint64_t)trial, (uint64_t)b, w);
        int x = (int)(w[0] % 16), y = (int)(w[1] % 16), z = 1 + (int)(w[2] % 16), h = 1 + (int)(w[3] % 4);
        put_box(g, x, y, z, x + 3, y + 3, z + h, SNOW_OBJECT, 0.0f);
    }
    for (int64_t i = g->nx * (int64_t)g->ny; i < g->count; ++i) {
        uint32_t w[4];
        snow_rng_u32x4(12, (uint64_t)trial, (uint64_t)i, w);
        if (g->material[i] == SNOW_AIR && w[0] % 10 < 5) g->material[i] = SNOW_SNOW;
    }
    return g;
}

static snow_melt_def hot_sun(void)
{
    snow_melt_def d = snow_melt_def_default();
    d.t_sun = 60.0;
    d.t_snow_initial = -2.0;
    return d;
}

/* The rays' bounds kept step by step (column tops, tile tops, the layers'
 * rectangles) are those a fresh scan of the geometry `mat` gives. */
static void bounds_match(const snow_melt *m, const uint8_t *mat)
{
    const melt_bounds *b = &m->bounds;
    int32_t rect[64][4];
    ck_assert_int_le(m->nz, 64);
    for (int z = 0; z < m->nz; ++z) {
        rect[z][0] = m->nx;
        rect[z][1] = m->ny;
        rect[z][2] = rect[z][3] = 0;
    }
    for (int y = 0; y < m->ny; ++y)
        for (int x = 0; x < m->nx; ++x) {
            int64_t c = (int64_t)y * m->nx + x;
            int32_t top = 0;
            for (int z = m->nz - 1; z >= 0 && top == 0; --z)
                if (mat[z * m->plane + c] != SNOW_AIR) top = z + 1;
            ck_assert_int_eq(b->col_top[c], top);
            for (int z = 0; z < top; ++z) {
                if (x < rect[z][0]) rect[z][0] = x;
                if (y < rect[z][1]) rect[z][1] = y;
                if (x + 1 > rect[z][2]) rect[z][2] = x + 1;
                if (y + 1 > rect[z][3]) rect[z][3] = y + 1;
            }
        }
    for (int z = 0; z < m->nz; ++z)
        for (int k = 0; k < 4; ++k) ck_assert_int_eq(b->layer[z][k], rect[z][k]);
    /* Each tile's top is its tallest column's, not just a bound. */
    for (int ty = 0; ty < b->tny; ++ty)
        for (int tx = 0; tx < b->tnx; ++tx) {
            int32_t most = 0;
            for (int y = ty << MELT_TILE_SHIFT; y < m->ny && y < (ty + 1) << MELT_TILE_SHIFT; ++y)
                for (int x = tx << MELT_TILE_SHIFT; x < m->nx && x < (tx + 1) << MELT_TILE_SHIFT; ++x)
                    if (b->col_top[(int64_t)y * m->nx + x] > most) most = b->col_top[(int64_t)y * m->nx + x];
            ck_assert_int_eq(b->tile_top[ty * b->tnx + tx], most);
        }
    /* Each block's count is its solid voxels. */
    enum { S = MELT_BLOCK_SHIFT };
    int bnz = ((m->nz - 1) >> S) + 1;
    for (int bz = 0; bz < bnz; ++bz)
        for (int by = 0; by < b->bny; ++by)
            for (int bx = 0; bx < b->bnx; ++bx) {
                int solid = 0;
                for (int z = bz << S; z < m->nz && z < (bz + 1) << S; ++z)
                    for (int y = by << S; y < m->ny && y < (by + 1) << S; ++y)
                        for (int x = bx << S; x < m->nx && x < (bx + 1) << S; ++x)
                            solid += mat[(int64_t)z * m->plane + (int64_t)y * m->nx + x] != SNOW_AIR;
                ck_assert_int_eq(b->block_solid[((int64_t)bz * b->bny + by) * b->bnx + bx], solid);
            }
}

START_TEST(nothing_ends_inside_an_object)
{
    for (int trial = 0; trial < 3; ++trial) {
        snow_grid *g = random_scene(trial);
        uint8_t objects[20 * 20 * 24];
        for (int64_t i = 0; i < g->count; ++i) objects[i] = g->material[i] == SNOW_OBJECT;
        snow_melt_def d = hot_sun();
        snow_melt *m = NULL;
        ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
        for (int step = 0; step < 12; ++step) {
            ck_assert_int_eq(snow_melt_step(m), SNOW_OK);
            for (int64_t i = 0; i < g->count; ++i) ck_assert_int_eq(objects[i], g->material[i] == SNOW_OBJECT);
            snow_melt_profile p;
            snow_melt_get_profile(m, &p);
            int64_t c[4];
            snow_grid_count_materials(g, c);
            ck_assert_int_eq(c[SNOW_SNOW], p.remaining);
            ck_assert_int_eq(p.initial_snow, p.melted + p.lost + p.remaining);
            /* A full relabel finds nothing left to drop. */
            int64_t drops = p.drops;
            m->changed_count = 0;
            ck_assert_int_eq(melt_collapse(m, 1), SNOW_OK);
            snow_melt_get_profile(m, &p);
            ck_assert_int_eq(p.drops, drops);
        }
        snow_melt_profile p;
        snow_melt_get_profile(m, &p);
        ck_assert_msg(p.melted > 0 && p.drops > 0, "trial %d: melted %lld, drops %lld", trial, (long long)p.melted,
                      (long long)p.drops);
        snow_melt_free(m);
        snow_grid_free(g);
    }
}
END_TEST

/* ---- Shortcuts, resume, threads: bitwise equality. */

static int same_state(const snow_grid *a, const snow_grid *b)
{
    return memcmp(a->material, b->material, (size_t)a->count) == 0 &&
           memcmp(a->temperature, b->temperature, (size_t)a->count * sizeof(float)) == 0;
}

/* Runs `steps` steps on two copies, the second with full_work, comparing every step. */
static void compare_full_work(snow_grid *g, snow_melt_def d, int steps, int saves_rays, int64_t *melted, int64_t *drops)
{
    snow_grid *h = NULL;
    ck_assert_int_eq(snow_grid_clone(g, &h), SNOW_OK);
    snow_melt_def full = d;
    full.full_work = 1;
    snow_melt *a = NULL, *b = NULL;
    ck_assert_int_eq(snow_melt_create(g, &d, &a), SNOW_OK);
    ck_assert_int_eq(snow_melt_create(h, &full, &b), SNOW_OK);
    uint8_t *before = malloc((size_t)g->count);
    ck_assert_ptr_nonnull(before);
    for (int s = 0; s < steps; ++s) {
        memcpy(before, g->material, (size_t)g->count);
        ck_assert_int_eq(snow_melt_step(a), SNOW_OK);
        ck_assert_int_eq(snow_melt_step(b), SNOW_OK);
        ck_assert_msg(same_state(g, h), "shortcut and full work differ at step %d", s + 1);
        /* The step's rays saw the bounds of the geometry it started from. */
        bounds_match(a, before);
    }
    free(before);
    snow_melt_profile pa, pb;
    snow_melt_get_profile(a, &pa);
    snow_melt_get_profile(b, &pb);
    /* Fewer rays, except where every surface voxel's normal window changes
     * every step (the random shelves under a hot sun): then as many. */
    if (saves_rays) ck_assert_int_lt(pa.rays, pb.rays);
    else ck_assert_int_le(pa.rays, pb.rays);
    ck_assert_int_le(pa.labelled, pb.labelled);
    *melted = pa.melted;
    *drops = pa.drops;
    snow_melt_free(a);
    snow_melt_free(b);
    snow_grid_free(h);
}

START_TEST(shortcuts_equal_the_full_work)
{
    int64_t melted, drops;
    /* Sun on the lantern: cached rays and incremental labelling. */
    snow_grid *g = test_scene_new("lantern", 40, 3);
    snow_melt_def d = snow_melt_def_default();
    compare_full_work(g, d, 45, 1, &melted, &drops);
    ck_assert_msg(melted > 1000, "melted %lld", (long long)melted);
    snow_grid_free(g);
    /* Random shelves under a hot sun: clumps break off and fall. */
    g = random_scene(0);
    compare_full_work(g, hot_sun(), 12, 0, &melted, &drops);
    ck_assert_msg(melted > 0 && drops > 0, "melted %lld drops %lld", (long long)melted, (long long)drops);
    snow_grid_free(g);
    /* A warm cylinder: object rays in use. */
    g = test_scene_new("cylinder", 32, 3);
    ck_assert_int_eq(snow_melt_preset(&d, "radiation"), SNOW_OK);
    compare_full_work(g, d, 20, 1, &melted, &drops);
    ck_assert(melted > 0);
    snow_grid_free(g);
    /* Objects colder than the snow: no object rays (and no sky: no hemisphere rays). */
    g = test_scene_new("cylinder", 32, 3);
    d.t_object = d.t_ground = -30.0;
    d.sky = 0;
    d.t_sun = 40.0;
    compare_full_work(g, d, 20, 1, &melted, &drops);
    ck_assert(melted > 0);
    snow_grid_free(g);
}
END_TEST

START_TEST(resume_equals_one_run)
{
    snow_grid *once = test_scene_new("lantern", 32, 3), *twice = NULL;
    ck_assert_int_eq(snow_grid_clone(once, &twice), SNOW_OK);
    snow_melt_def d = snow_melt_def_default();
    d.steps = 81;
    run_steps(once, &d);
    d.steps = 40;
    run_steps(twice, &d);
    d.steps = 41;
    run_steps(twice, &d);
    ck_assert(same_state(once, twice));
    ck_assert(snow_grid_time(once) == snow_grid_time(twice) && snow_grid_step(once) == snow_grid_step(twice));
    ck_assert_int_eq(snow_grid_step(once), 81);
    /* The float64 state too: what the next resume starts from. */
    snow_dtype ta, tb;
    int na, nb;
    int64_t sa[4], sb[4];
    const double *a = snow_grid_array(once, "melt/temperature64", &ta, &na, sa);
    const double *b = snow_grid_array(twice, "melt/temperature64", &tb, &nb, sb);
    ck_assert(a != NULL && b != NULL && ta == SNOW_DTYPE_F64 && na == 3);
    ck_assert(memcmp(a, b, (size_t)once->count * sizeof *a) == 0);
    snow_grid_free(once);
    snow_grid_free(twice);
}
END_TEST

/* A hook that keeps a copy of the float64 state the grid holds after step `at`. */
typedef struct state_copy {
    const snow_grid *grid;
    int64_t at;
    double *copy;
} state_copy;

static int copy_state(void *user, const char *stage, int64_t done, int64_t total)
{
    (void)stage;
    (void)total;
    state_copy *c = user;
    if (done != c->at) return 0;
    snow_dtype t;
    int ndim;
    int64_t shape[4];
    const double *a = snow_grid_array(c->grid, "melt/temperature64", &t, &ndim, shape);
    ck_assert(a != NULL && t == SNOW_DTYPE_F64 && ndim == 3);
    c->copy = malloc((size_t)c->grid->count * sizeof *c->copy);
    ck_assert_ptr_nonnull(c->copy);
    memcpy(c->copy, a, (size_t)c->grid->count * sizeof *c->copy);
    return 0;
}

START_TEST(per_step_syncs_save_the_same_state)
{
    /* With a hook the float64 state is written into the grid after every
     * step, in place and only where that step could change it (the snow and
     * what melted or moved); the end of a run writes the whole array. What
     * a hook sees after step k must be what a k-step run saves. */
    snow_grid *hooked = test_scene_new("lantern", 32, 3), *plain = NULL;
    ck_assert_int_eq(snow_grid_clone(hooked, &plain), SNOW_OK);
    snow_melt_def d = snow_melt_def_default();
    d.steps = 60;
    state_copy c = {hooked, 45, NULL};
    d.progress.fn = copy_state;
    d.progress.user = &c;
    ck_assert_msg(snow_melt_run(hooked, &d, NULL) == SNOW_OK, "%s", snow_last_error());
    ck_assert_ptr_nonnull(c.copy);
    d.progress.fn = NULL;
    d.steps = 45;
    snow_melt_profile p;
    ck_assert_msg(snow_melt_run(plain, &d, &p) == SNOW_OK, "%s", snow_last_error());
    ck_assert(p.melted > 0); /* voxels changed on the way */
    const double *b = snow_grid_array(plain, "melt/temperature64", NULL, NULL, NULL);
    ck_assert(b != NULL && memcmp(c.copy, b, (size_t)plain->count * sizeof *b) == 0);
    free(c.copy);
    snow_grid_free(hooked);
    snow_grid_free(plain);
}
END_TEST

START_TEST(same_result_for_any_thread_count)
{
    snow_grid *one = test_scene_new("lantern", 40, 3), *two = NULL;
    ck_assert_int_eq(snow_grid_clone(one, &two), SNOW_OK);
    snow_melt_def d = snow_melt_def_default();
    d.steps = 50;
    int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    run_steps(one, &d);
    omp_set_num_threads(2);
    run_steps(two, &d);
    omp_set_num_threads(threads);
    ck_assert(same_state(one, two));
    snow_grid_free(one);
    snow_grid_free(two);
}
END_TEST

/* The default run of a 32^3 lantern without and with latent heat, shared
 * by the tests of its properties (made once, freed by the teardown). */
static struct {
    snow_grid *plain, *latent;
    snow_melt_profile pp, pl;
} latent_runs;

static void free_latent_runs(void)
{
    snow_grid_free(latent_runs.plain);
    snow_grid_free(latent_runs.latent);
    memset(&latent_runs, 0, sizeof latent_runs);
}

static void run_latent(void)
{
    if (latent_runs.plain != NULL) return;
    latent_runs.plain = test_scene_new("lantern", 32, 3);
    ck_assert_int_eq(snow_grid_clone(latent_runs.plain, &latent_runs.latent), SNOW_OK);
    snow_melt_def d = snow_melt_def_default();
    ck_assert_int_eq(snow_melt_run(latent_runs.plain, &d, &latent_runs.pp), SNOW_OK);
    d.latent_heat = 1;
    ck_assert_int_eq(snow_melt_run(latent_runs.latent, &d, &latent_runs.pl), SNOW_OK);
}

START_TEST(snow_is_conserved_with_or_without_latent_heat)
{
    run_latent();
    const snow_melt_profile *pp = &latent_runs.pp, *pl = &latent_runs.pl;
    ck_assert_int_eq(pp->initial_snow, pp->melted + pp->lost + pp->remaining);
    ck_assert_int_eq(pl->initial_snow, pl->melted + pl->lost + pl->remaining);
}
END_TEST

START_TEST(latent_heat_holds_the_snow_back)
{
    /* Latent heat (334 kJ/kg, 160 K of sensible heat) holds the snow back. */
    run_latent();
    ck_assert_msg(latent_runs.pl.melted < latent_runs.pp.melted / 2, "latent %lld plain %lld",
                  (long long)latent_runs.pl.melted, (long long)latent_runs.pp.melted);
}
END_TEST

START_TEST(the_melt_fraction_is_stored_for_the_snow)
{
    run_latent();
    const snow_grid *latent = latent_runs.latent;
    snow_dtype t;
    int ndim;
    int64_t shape[4];
    const float *frac = snow_grid_array(latent, "melt/melt_fraction", &t, &ndim, shape);
    ck_assert_ptr_nonnull(frac);
    double most = 0;
    for (int64_t i = 0; i < latent->count; ++i) {
        ck_assert(frac[i] >= 0 && frac[i] < 1);
        if (latent->material[i] != SNOW_SNOW) ck_assert(frac[i] == 0);
        if (frac[i] > most) most = frac[i];
    }
    ck_assert(most > 0.05);
}
END_TEST

START_TEST(temperatures_from_the_grid_are_used)
{
    snow_grid *g = test_scene_new("cylinder", 24, 2);
    ck_assert_int_eq(snow_grid_add_temperature(g, 7.0f), SNOW_OK);
    for (int64_t i = 0; i < g->count; ++i)
        if (g->material[i] == SNOW_SNOW) g->temperature[i] = -3.0f;
    snow_melt_def d = snow_melt_def_default();
    snow_melt *m = NULL;
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
    ck_assert_float_eq(m->object_max_t, 7.0f);
    snow_melt_free(m);
    snow_grid_drop_temperature(g);
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
    for (int64_t i = 0; i < g->count; ++i) {
        float want = g->material[i] == SNOW_SNOW     ? (float)d.t_snow_initial
                     : g->material[i] == SNOW_OBJECT ? (float)d.t_object
                     : g->material[i] == SNOW_GROUND ? (float)d.t_ground
                                                     : (float)d.t_air;
        ck_assert_float_eq(g->temperature[i], want);
    }
    snow_melt_free(m);
    snow_grid_free(g);
}
END_TEST

START_TEST(parameters_are_checked)
{
    snow_grid *g = test_scene_new("ground", 16, 1);
    snow_melt_def d = snow_melt_def_default();
    d.dt = 0;
    snow_melt *m = NULL;
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "dt"));
    d = snow_melt_def_default();
    d.samples = 0;
    ck_assert_int_eq(snow_melt_def_validate(&d), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "samples"));
    d = snow_melt_def_default();
    d.t_snow_initial = 0.0;
    ck_assert_int_eq(snow_melt_def_validate(&d), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "t_snow_initial"));
    ck_assert_int_eq(snow_melt_preset(&d, "moon"), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "sun, radiation"));
    d = snow_melt_def_default();
    d.max_substeps = 3;
    d.dt = 1e6;
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
    ck_assert_int_eq(snow_melt_step(m), SNOW_ERR_UNSTABLE);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "max_substeps"));
    snow_melt_free(m);
    memset(&d, 0, sizeof d);
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_ERR_DEF);
    /* The presets' limits: 6-minute steps need no sub-step, 10-minute steps two. */
    d = snow_melt_def_default();
    double cond, update;
    ck_assert_int_eq(snow_melt_explicit_limits(&d, 0.02, &cond, &update), SNOW_OK);
    ck_assert_msg(fabs(cond - 560.0) < 1e-9, "conduction limit %g", cond);
    ck_assert(update > 360.0 && update < 560.0);
    snow_grid_free(g);
}
END_TEST

/* ---- The float64 heat state (issue 12): the solver's temperatures are
 * float64 (saved as /melt/temperature64 next to the float32 voxels), so
 * small sub-step increments are not rounded away. */

/* The solver's temperature of voxel i: the float64 state where the grid has
 * it (after snow_melt_sync), else the float32 voxels. */
static double state_t(const snow_grid *g, int64_t i)
{
    snow_dtype t;
    int ndim;
    int64_t shape[4];
    const double *t64 = snow_grid_array(g, "melt/temperature64", &t, &ndim, shape);
    return t64 != NULL ? t64[i] : g->temperature[i];
}

/* conduction_only() with steps of the conduction limit `cond` split into
 * exactly `n` sub-steps (n >= 2). */
static snow_melt_def substeps_def(double cond, int n, int steps)
{
    snow_melt_def d = conduction_only();
    d.dt = cond;
    d.substep = cond / n * (1.0 + 1e-12);
    d.steps = steps;
    d.max_substeps = SNOW_MELT_SUBSTEPS_MAX;
    return d;
}

static const double T_LO = -15.0, T_HI = -2.0;

/* Snow between a ground plate at T_LO (z = 0) and an object plate at T_HI
 * (z = nz - 1), mirror sides, from -20 C run to steady state with `n`
 * sub-steps per step: the largest deviation from the exact steady profile
 * (linear between the plate centres, the discrete one too), and that of the
 * float32 voxels in *saved. */
static double plates_error(int n, double *saved)
{
    const int nx = 8, ny = 1, nz = 8;
    snow_grid *g = test_grid_new(nx, ny, nz, 0.02);
    ck_assert_int_eq(snow_grid_add_temperature(g, -20.0f), SNOW_OK);
    for (int z = 0; z < nz; ++z)
        for (int y = 0; y < ny; ++y)
            for (int x = 0; x < nx; ++x) {
                size_t i = snow_index(g, x, y, z);
                g->material[i] = z == 0 ? SNOW_GROUND : z == nz - 1 ? SNOW_OBJECT : SNOW_SNOW;
                g->temperature[i] = (float)(z == 0 ? T_LO : z == nz - 1 ? T_HI : -20.0);
            }
    snow_melt_def d = conduction_only();
    double cond;
    ck_assert_int_eq(snow_melt_explicit_limits(&d, 0.02, &cond, NULL), SNOW_OK);
    /* The slowest mode decays at 4 alpha/d^2 sin^2(pi/14) = 5.9e-5 /s: 6e5 s leaves 1e-14 C. */
    d = substeps_def(cond, n, (int)ceil(6e5 / cond));
    snow_melt_profile p;
    ck_assert_msg(snow_melt_run(g, &d, &p) == SNOW_OK, "%s", snow_last_error());
    ck_assert_int_eq(p.substeps, (int64_t)d.steps * n);
    double err = 0.0;
    *saved = 0.0;
    for (int z = 1; z < nz - 1; ++z)
        for (int y = 0; y < ny; ++y)
            for (int x = 0; x < nx; ++x) {
                size_t i = snow_index(g, x, y, z);
                double exact = T_LO + (T_HI - T_LO) * z / (nz - 1);
                err = fmax(err, fabs(state_t(g, i) - exact));
                *saved = fmax(*saved, fabs(g->temperature[i] - exact));
                /* The file's float32 voxels are the float64 state rounded to nearest. */
                ck_assert(g->temperature[i] == (float)state_t(g, i));
            }
    snow_grid_free(g);
    return err;
}

START_TEST(steady_profile_between_plates_is_exact)
{
    /* float32 state: 9.0e-5, 2.0e-4, 4.1e-4 C here (worse with more sub-steps; docs/melt.md). */
    const int n[3] = {7, 15, 31};
    for (int k = 0; k < 3; ++k) {
        double saved, err = plates_error(n[k], &saved);
        ck_assert_msg(err < 1e-9, "%d sub-steps: steady profile off by %g C", n[k], err);
        /* Rounding at save: half a float32 ulp of |T| <= 15 C. */
        ck_assert_msg(saved <= 4.8e-7, "%d sub-steps: saved voxels off by %g C", n[k], saved);
    }
}
END_TEST

/* The Fourier box's mode amplitude from the solver's state. */
static double amplitude_state(const snow_grid *g, int n)
{
    double num = 0, den = 0;
    for (int z = 1; z < n - 1; ++z)
        for (int y = 1; y < n - 1; ++y)
            for (int x = 1; x < n - 1; ++x) {
                double mode = sin(PI * x / (n - 1)) * sin(PI * y / (n - 1)) * sin(PI * z / (n - 1));
                num += (state_t(g, snow_index(g, x, y, z)) - T_W) * mode;
                den += mode * mode;
            }
    return num / den;
}

START_TEST(observed_time_order_is_one_down_to_tiny_substeps)
{
    /* 10^3 box: the mode is an eigenvector of the discrete operator with rate
     * mu = -12 alpha sin^2(pi/18) / d^2, so the exact semi-discrete amplitude
     * is a0 e^(mu t) and forward Euler gives a0 (1 + h mu)^K exactly: the time
     * error alone, first order in h. */
    const int n = 10, steps = 16;
    const double dx = BOX / (n - 1);
    snow_melt_def d = conduction_only();
    double cond;
    ck_assert_int_eq(snow_melt_explicit_limits(&d, dx, &cond, NULL), SNOW_OK);
    double alpha = d.snow_conductivity / (d.snow_density * d.snow_heat_capacity);
    double s = sin(PI / (2.0 * (n - 1))), mu = -12.0 * alpha * s * s / (dx * dx);
    double err[9];
    for (int k = 0; k < 9; ++k) {
        int sub = 2 << k; /* 2 .. 512 sub-steps per step of the conduction limit */
        snow_grid *g = fourier_box(n);
        double a0 = amplitude_state(g, n);
        d = substeps_def(cond, sub, steps);
        snow_melt_profile p;
        ck_assert_msg(snow_melt_run(g, &d, &p) == SNOW_OK, "%s", snow_last_error());
        ck_assert_int_eq(p.substeps, (int64_t)steps * sub);
        double h = cond / sub, t = steps * cond, a = amplitude_state(g, n);
        double euler = a0 * pow(1.0 + h * mu, (double)steps * sub);
        ck_assert_msg(fabs(a - euler) < 1e-11 * fabs(a), "%d sub-steps: %.17g against forward Euler %.17g", sub, a,
                      euler);
        err[k] = fabs(a - a0 * exp(mu * t)) / fabs(a0 * exp(mu * t));
        snow_grid_free(g);
    }
    for (int k = 0; k + 1 < 9; ++k) {
        double p = log(err[k] / err[k + 1]) / log(2.0);
        ck_assert_msg(p > 0.97 && p < 1.03, "order %g from %d to %d sub-steps (errors %g, %g)", p, 2 << k, 4 << k,
                      err[k], err[k + 1]);
    }
}
END_TEST

/* n voxels in a column: object at z = 0 and z = n - 1 at T_W, snow between
 * in the mode T_W + AMP sin(pi z / (n - 1)), sides mirrored (1D). */
static double column_decay_error(int n, double t_end)
{
    snow_grid *g = test_grid_new(1, 1, n, BOX / (n - 1));
    ck_assert_int_eq(snow_grid_add_temperature(g, (float)T_W), SNOW_OK);
    for (int z = 0; z < n; ++z) {
        int wall = z == 0 || z == n - 1;
        g->material[z] = wall ? (z == 0 ? SNOW_GROUND : SNOW_OBJECT) : SNOW_SNOW;
        g->temperature[z] = (float)(wall ? T_W : T_W + AMP * sin(PI * z / (n - 1)));
    }
    snow_melt_def d = conduction_only();
    double cond;
    ck_assert_int_eq(snow_melt_explicit_limits(&d, BOX / (n - 1), &cond, NULL), SNOW_OK);
    /* Sub-steps of a quarter of the conduction limit (so h ~ d^2 too), 32 per step. */
    d.substep = 0.25 * cond;
    d.steps = (int)ceil(t_end / (32 * d.substep));
    d.dt = t_end / d.steps;
    d.max_substeps = SNOW_MELT_SUBSTEPS_MAX;
    run_steps(g, &d);
    double num = 0, den = 0;
    for (int z = 1; z < n - 1; ++z) {
        double mode = sin(PI * z / (n - 1));
        num += (state_t(g, z) - T_W) * mode;
        den += mode * mode;
    }
    double alpha = d.snow_conductivity / (d.snow_density * d.snow_heat_capacity);
    double exact = exp(-alpha * PI * PI / (BOX * BOX) * t_end);
    snow_grid_free(g);
    return fabs(num / den / AMP - exact) / exact;
}

START_TEST(observed_space_order_is_two_down_to_fine_grids)
{
    /* The mode decays to e^-1; d halves from one size to the next. */
    double alpha = 0.10 / (400.0 * 2100.0), t_end = BOX * BOX / (alpha * PI * PI);
    const int sizes[4] = {10, 19, 37, 73}; /* a float32 state broke the order from 37 to 73 */
    double err[4];
    for (int k = 0; k < 4; ++k) err[k] = column_decay_error(sizes[k], t_end);
    for (int k = 0; k + 1 < 4; ++k) {
        double p = log(err[k] / err[k + 1]) / log(2.0);
        ck_assert_msg(p > 1.9 && p < 2.1, "order %g from %d to %d voxels (errors %g, %g)", p, sizes[k], sizes[k + 1],
                      err[k], err[k + 1]);
    }
}
END_TEST

START_TEST(saved_state_is_used_only_where_it_matches_the_voxels)
{
    snow_grid *g = test_scene_new("lantern", 24, 3);
    snow_melt_def d = snow_melt_def_default();
    d.steps = 5;
    run_steps(g, &d);
    snow_dtype t;
    int ndim;
    int64_t shape[4];
    const double *saved = snow_grid_array(g, "melt/temperature64", &t, &ndim, shape);
    ck_assert_ptr_nonnull(saved);
    int64_t kept = -1, edited = -1;
    for (int64_t i = 0; i < g->count && edited < 0; ++i)
        if (g->material[i] == SNOW_SNOW && (double)g->temperature[i] != saved[i]) {
            if (kept < 0) kept = i;
            else edited = i;
        }
    ck_assert(kept >= 0 && edited >= 0);
    double kept_t = saved[kept];
    /* A voxel changed after the save (a user, another stage): its float32 value wins. */
    g->temperature[edited] = -7.25f;
    snow_melt *m = NULL;
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
    ck_assert(m->temp[kept] == kept_t && m->temp[edited] == -7.25);
    snow_melt_free(m);
    /* A state of the wrong shape is refused, naming the dataset. */
    const int64_t wrong[3] = {1, 1, 1};
    const double one = 0.0;
    ck_assert_int_eq(snow_grid_set_array(g, "melt/temperature64", SNOW_DTYPE_F64, 3, wrong, &one), SNOW_OK);
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_ERR_FORMAT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "melt/temperature64"));
    snow_grid_free(g);
}
END_TEST

/* ---- Solar position (SPA, issue 12). */

START_TEST(sun_matches_the_spa_papers_example)
{
    /* Reda and Andreas (2004), Table A5.1 and A5.2: 2003-10-17 12:30:30 at
     * UTC-7, 39.742476 N, 105.1786 W, 1830.14 m, 820 mbar, 11 C, delta_t 67 s. */
    snow_sun_def d = snow_sun_def_default();
    d.year = 2003;
    d.month = 10;
    d.day = 17;
    d.hour = 12.0 + 30.0 / 60.0 + 30.0 / 3600.0;
    d.utc_offset = -7.0;
    d.latitude = 39.742476;
    d.longitude = -105.1786;
    d.elevation = 1830.14;
    d.pressure = 820.0;
    d.temperature = 11.0;
    d.delta_t = 67.0;
    snow_sun s;
    ck_assert_int_eq(snow_sun_position(&d, 0.0, &s), SNOW_OK);
    ck_assert_msg(fabs(s.julian_day - 2452930.312847) < 1e-6, "JD %.7f", s.julian_day);
    ck_assert_msg(fabs(s.zenith - 50.11162) < 1e-5, "zenith %.6f", s.zenith);
    ck_assert_msg(fabs(s.azimuth - 194.34024) < 1e-5, "azimuth %.6f", s.azimuth);
    ck_assert_msg(fabs(s.declination - -9.316179) < 1e-6, "topocentric declination %.7f", s.declination);
    /* H' = H - delta alpha = 11.105900 + (202.22741 - 202.22704) (the paper's H, alpha, alpha'). */
    ck_assert_msg(fabs(s.hour_angle - 11.10627) < 1e-5, "topocentric hour angle %.6f", s.hour_angle);
    double len = s.direction[0] * s.direction[0] + s.direction[1] * s.direction[1] + s.direction[2] * s.direction[2];
    ck_assert(fabs(len - 1.0) < 1e-14);
    ck_assert(fabs(asin(s.direction[2]) * 180 / PI - s.elevation) < 1e-9);
    /* The same instant given in UTC and a second later by the seconds argument. */
    snow_sun u;
    d.utc_offset = 0.0;
    d.hour = 19.0 + 30.0 / 60.0 + 29.0 / 3600.0;
    ck_assert_int_eq(snow_sun_position(&d, 1.0, &u), SNOW_OK);
    ck_assert(fabs(u.zenith - s.zenith) < 1e-8 && fabs(u.azimuth - s.azimuth) < 1e-8);
    /* Refraction: 0.0165 degrees here (e0 = 39.9 degrees), scaled by P/1010 and 283/(273 + T). */
    d.refraction = 0;
    ck_assert_int_eq(snow_sun_position(&d, 1.0, &u), SNOW_OK);
    double e0 = u.elevation, want = 820.0 / 1010.0 * 283.0 / 284.0 * 1.02 / (60 * tan((e0 + 10.3 / (e0 + 5.11)) * PI / 180));
    ck_assert(fabs((s.elevation - u.elevation) - want) < 1e-9 && want > 0.015 && want < 0.02);
    /* Bad input is named. */
    d.month = 2;
    d.day = 29;
    d.year = 2023;
    ck_assert_int_eq(snow_sun_position(&d, 0.0, &u), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "1..28"));
    d.year = 2024; /* a leap year */
    ck_assert_int_eq(snow_sun_position(&d, 0.0, &u), SNOW_OK);
    d.longitude = 181.0;
    ck_assert_int_eq(snow_sun_position(&d, 0.0, &u), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "longitude"));
}
END_TEST

START_TEST(melt_sun_keeps_the_thesis_morning)
{
    /* The default and both presets start at 09:00 local apparent solar time
     * (hour angle -45 degrees, to 0.01 degrees = 2.4 s) in mid-January at 39.7 N. */
    snow_melt_def d = snow_melt_def_default();
    const char *presets[2] = {"sun", "radiation"};
    for (int k = 0; k < 2; ++k) {
        ck_assert_int_eq(snow_melt_preset(&d, presets[k]), SNOW_OK);
        snow_sun s;
        ck_assert_int_eq(snow_melt_sun(&d, 0.0, &s), SNOW_OK);
        ck_assert_msg(fabs(s.hour_angle + 45.0) < 0.01, "hour angle %g", s.hour_angle);
        ck_assert(d.month == 1 && d.day == 15 && d.latitude == 39.7);
        /* Low winter sun in the south-east, rising: 16.1 degrees at 09:00. */
        ck_assert(s.elevation > 15.0 && s.elevation < 17.5 && s.azimuth > 130 && s.azimuth < 140);
    }
    /* The clock runs through midnight into the next date: 24 h later the sun
     * is back, the declination moved by the day's change (0.19 degrees). */
    snow_sun a, b;
    ck_assert_int_eq(snow_melt_sun(&d, 0.0, &a), SNOW_OK);
    ck_assert_int_eq(snow_melt_sun(&d, 86400.0, &b), SNOW_OK);
    ck_assert(b.declination - a.declination > 0.15 && b.declination - a.declination < 0.25);
    ck_assert(fabs(b.hour_angle - a.hour_angle) < 0.1);
    /* The melt field names are checked by the melt def. */
    d.utc_offset = 15.0;
    ck_assert_int_eq(snow_melt_def_validate(&d), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "utc_offset"));
    d = snow_melt_def_default();
    d.month = 4;
    d.day = 31;
    ck_assert_int_eq(snow_melt_def_validate(&d), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "day = 31"));
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("melt");
    TCase *tc = tcase_create("melt");
    tcase_add_test(tc, fourier_mode_decays_like_the_heat_equation);
    tcase_add_test(tc, thousand_times_the_explicit_limit);
    tcase_add_test(tc, observed_spatial_order_is_two);
    tcase_add_test(tc, full_sun_on_an_open_field_matches_eq8);
    tcase_add_test(tc, mirror_sides_are_not_walls);
    tcase_add_test(tc, enclosed_voxel_sees_no_sky);
    tcase_add_test(tc, traversal_is_exact);
    tcase_add_test(tc, resumed_traversal_is_the_traversal);
    tcase_add_test(tc, solar_position);
    tcase_add_test(tc, clump_falls_exactly_its_free_distance);
    tcase_add_test(tc, stacked_clumps_both_land);
    tcase_add_test(tc, clump_without_support_is_lost);
    tcase_add_test(tc, nothing_ends_inside_an_object);
    tcase_add_test(tc, shortcuts_equal_the_full_work);
    tcase_add_test(tc, resume_equals_one_run);
    tcase_add_test(tc, per_step_syncs_save_the_same_state);
    tcase_add_test(tc, same_result_for_any_thread_count);
    tcase_add_test(tc, snow_is_conserved_with_or_without_latent_heat);
    tcase_add_test(tc, latent_heat_holds_the_snow_back);
    tcase_add_test(tc, the_melt_fraction_is_stored_for_the_snow);
    tcase_add_test(tc, temperatures_from_the_grid_are_used);
    tcase_add_test(tc, parameters_are_checked);
    tcase_add_test(tc, steady_profile_between_plates_is_exact);
    tcase_add_test(tc, observed_time_order_is_one_down_to_tiny_substeps);
    tcase_add_test(tc, observed_space_order_is_two_down_to_fine_grids);
    tcase_add_test(tc, saved_state_is_used_only_where_it_matches_the_voxels);
    tcase_add_test(tc, sun_matches_the_spa_papers_example);
    tcase_add_test(tc, melt_sun_keeps_the_thesis_morning);
    tcase_set_timeout(tc, 600);
    tcase_add_unchecked_fixture(tc, NULL, free_latent_runs);
    suite_add_tcase(s, tc);
    return s;
}
