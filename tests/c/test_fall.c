/* Snowfall (SPEC 3): the Rankine profile against its formula, the hash
 * against brute force, the block kernel against the scalar path, the
 * constant-wind closed form and observed orders, terminal velocity,
 * stability refusal, a long storm, contact, and determinism 1 vs 2 threads. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <omp.h>

#include "check_suite.h"
#include "fall_internal.h"

static snow_fall *make(const snow_grid *g, const snow_fall_def *def)
{
    snow_fall *sim = NULL;
    ck_assert_msg(snow_fall_create(g, def, &sim) == SNOW_OK, "%s", snow_last_error());
    return sim;
}

/* A still-air def with one flake at `start`, nothing random. */
static snow_fall_def one_flake(double x, double y, double z)
{
    snow_fall_def d = snow_fall_def_default();
    d.flakes = 1;
    d.vortices = 0;
    d.random_force = 0;
    d.respawn = 0;
    d.use_start = 1;
    d.start[0] = x; d.start[1] = y; d.start[2] = z;
    d.use_velocity = 1;
    return d;
}

/* SPEC 3.1 written out literally: r_vec, r, e, s(r), w(|q|). */
static void rankine_reference(const snow_vortex *v, double k_cut, const double p[3], double u[3])
{
    double q[3], r[3], qa = 0, r2 = 0, q2 = 0;
    for (int k = 0; k < 3; ++k) q[k] = p[k] - v->centre[k];
    for (int k = 0; k < 3; ++k) qa += q[k] * v->axis[k];
    for (int k = 0; k < 3; ++k) { r[k] = q[k] - qa * v->axis[k]; r2 += r[k] * r[k]; q2 += q[k] * q[k]; }
    double rr = sqrt(r2), R = v->radius;
    double s = rr <= R ? v->omega * rr : v->omega * R * R / rr;
    double e[3] = {v->axis[1] * r[2] - v->axis[2] * r[1], v->axis[2] * r[0] - v->axis[0] * r[2],
                   v->axis[0] * r[1] - v->axis[1] * r[0]};
    double qn = sqrt(q2) / (k_cut * R);
    double w = qn < 1 ? (1 - qn * qn) * (1 - qn * qn) : 0;
    for (int k = 0; k < 3; ++k) u[k] = rr > 0 ? s * e[k] / rr * w : 0.0;
}

START_TEST(rankine_profile)
{
    snow_grid *g = test_grid_new(16, 16, 16, 0.1);
    snow_vortex v = {{0.8, 0.8, 0.8}, {0.0, 0.6, 0.8}, 0.2, 3.0, 1};
    snow_fall_def d = one_flake(0.05, 0.05, 1.55);
    d.fixed = &v;
    d.fixed_count = 1;
    d.window = 3.0;
    snow_fall *sim = make(g, &d);
    /* Points in the plane through the centre normal to the axis: speed
     * omega r inside, omega R^2 / r outside, times the window. */
    const double n1[3] = {1, 0, 0}, n2[3] = {0, 0.8, -0.6};
    for (int i = 1; i <= 60; ++i) {
        double r = 0.01 * i, ang = 0.3 * i;
        double p[3], u[3], ref[3];
        for (int k = 0; k < 3; ++k) p[k] = v.centre[k] + r * (cos(ang) * n1[k] + sin(ang) * n2[k]);
        snow_fall_wind(sim, p, u);
        rankine_reference(&v, d.window, p, ref);
        double speed = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        double w = r < 0.6 ? pow(1 - (r / 0.6) * (r / 0.6), 2) : 0.0;
        double expect = (r <= 0.2 ? 3.0 * r : 3.0 * 0.04 / r) * w;
        ck_assert_msg(fabs(speed - expect) <= 1e-12 * (1 + expect), "r %g: speed %.17g, formula %.17g", r, speed,
                      expect);
        for (int k = 0; k < 3; ++k) ck_assert_double_eq_tol(u[k], ref[k], 1e-13);
        /* Tangential: perpendicular to both the axis and the radius. */
        double ua = u[0] * v.axis[0] + u[1] * v.axis[1] + u[2] * v.axis[2];
        ck_assert_double_eq_tol(ua, 0.0, 1e-14);
    }
    /* Off the plane, along the axis too, and beyond the window exactly 0. */
    for (int i = 0; i < 200; ++i) {
        double uu[2];
        snow_rng_uniform2(3, 4, (uint64_t)i, uu);
        double p[3] = {0.8 + 1.4 * (uu[0] - 0.5), 0.8 + 1.4 * (uu[1] - 0.5), 0.8 + 0.7 * sin(i)};
        double u[3], ref[3];
        snow_fall_wind(sim, p, u);
        rankine_reference(&v, d.window, p, ref);
        for (int k = 0; k < 3; ++k) ck_assert_double_eq_tol(u[k], ref[k], 1e-13);
    }
    double far[3] = {0.8 + 0.61, 0.8, 0.8}, u[3];
    snow_fall_wind(sim, far, u);
    ck_assert(u[0] == 0.0 && u[1] == 0.0 && u[2] == 0.0);
    snow_fall_free(sim);
    snow_grid_free(g);
}
END_TEST

/* 200 blocks of points of any composition in a 256-vortex field: with
 * `block`, the block kernel must equal the scalar path bitwise; without,
 * the scalar path through the hash must equal the sum over every vortex
 * (the hash may list extra vortices but never miss one). */
static void field_trials(int block)
{
    snow_grid *g = test_scene_new("post", 32, 0);
    snow_fall_def d = snow_fall_def_default();
    d.flakes = 10;
    d.vortices = 256;
    d.radius_min = 0.02;
    d.radius_max = 0.1;
    d.wind[0] = 0.3;
    snow_fall *sim = make(g, &d);
    const fall_field *f = &sim->field;
    ck_assert_int_eq(f->count, 256);
    fall_scratch *s = &sim->scratch[0];
    double bx[FALL_BLOCK], by[FALL_BLOCK], bz[FALL_BLOCK], ux[FALL_BLOCK], uy[FALL_BLOCK], uz[FALL_BLOCK];
    int nonzero = 0;
    for (int trial = 0; trial < 200; ++trial) {
        int count = 1 + trial % FALL_BLOCK;
        for (int i = 0; i < count; ++i) {
            double r[4];
            snow_rng_uniform2(9, (uint64_t)trial, (uint64_t)(2 * i), r);
            snow_rng_uniform2(9, (uint64_t)trial, (uint64_t)(2 * i + 1), r + 2);
            /* Clustered blocks and scattered ones. */
            double spread = trial % 2 ? 0.64 : 0.05;
            bx[i] = 0.32 + spread * (r[0] - 0.5);
            by[i] = 0.32 + spread * (r[1] - 0.5);
            bz[i] = 0.05 + 0.55 * r[2];
        }
        fall_field_eval_block(f, s, count, bx, by, bz, ux, uy, uz);
        for (int i = 0; i < count; ++i) {
            double u[3], brute[3];
            fall_field_eval(f, bx[i], by[i], bz[i], -1, u);
            if (block) {
                ck_assert(memcmp(&u[0], &ux[i], sizeof(double)) == 0);
                ck_assert(memcmp(&u[1], &uy[i], sizeof(double)) == 0);
                ck_assert(memcmp(&u[2], &uz[i], sizeof(double)) == 0);
                continue;
            }
            fall_field_laminar(f, bz[i], brute);
            for (int v = 0; v < f->count; ++v) {
                snow_vortex vx = {{f->cx[v], f->cy[v], f->cz[v]}, {f->ax[v], f->ay[v], f->az[v]}, f->radius[v],
                                  f->omega[v], 0};
                double p[3] = {bx[i], by[i], bz[i]}, c[3];
                rankine_reference(&vx, d.window, p, c);
                for (int k = 0; k < 3; ++k) brute[k] += c[k];
            }
            for (int k = 0; k < 3; ++k) ck_assert_double_eq_tol(u[k], brute[k], 1e-11);
            nonzero += fabs(u[1]) > 1e-3;
        }
    }
    if (!block) ck_assert_int_gt(nonzero, 500); /* the vortices really act */
    snow_fall_free(sim);
    snow_grid_free(g);
}

START_TEST(block_kernel_equals_the_scalar_path_bitwise)
{
    field_trials(1);
}
END_TEST

START_TEST(hashed_wind_equals_the_sum_over_every_vortex)
{
    field_trials(0);
}
END_TEST

/* One flake, constant wind, drag and gravity, from rest (SPEC 3.2):
 * v(t) = v_inf + (v0 - v_inf) e^(-t/tau), v_inf = u + tau g. */
static double closed_form_error(int integrator, int steps, double total)
{
    snow_grid *g = test_grid_new(8, 8, 8, 10.0);
    snow_fall_def d = one_flake(40, 40, 70);
    d.integrator = integrator;
    d.wind[0] = 1.0; d.wind[1] = -0.5; d.wind[2] = 0.2;
    d.velocity[0] = 0.0; d.velocity[1] = 0.3; d.velocity[2] = 0.5;
    d.dt = total / steps;
    snow_fall *sim = make(g, &d);
    ck_assert_int_eq(snow_fall_advance(sim, steps), SNOW_OK);
    double tau = d.mass / d.drag, t = total, decay = exp(-t / tau), rise = -expm1(-t / tau);
    double a[3] = {0, 0, -d.gravity}, err = 0;
    const double *x = snow_fall_positions(sim), *v = snow_fall_velocities(sim);
    ck_assert_int_eq(snow_fall_states(sim)[0], SNOW_FLAKE_FALLING);
    for (int k = 0; k < 3; ++k) {
        double vinf = d.wind[k] + tau * a[k];
        double vx = vinf + (d.velocity[k] - vinf) * decay;
        double xx = d.start[k] + vinf * t + tau * (d.velocity[k] - vinf) * rise;
        err = fmax(err, fmax(fabs(x[k] - xx), fabs(v[k] - vx)));
    }
    snow_fall_free(sim);
    snow_grid_free(g);
    return err;
}

START_TEST(closed_form_exponential_to_rounding)
{
    for (int steps = 1; steps <= 1000; steps *= 10) {
        double err = closed_form_error(SNOW_FALL_EXPONENTIAL, steps, 1.0);
        ck_assert_msg(err < 1e-12 * steps, "%d steps: error %g", steps, err);
    }
}
END_TEST

START_TEST(closed_form_orders)
{
    const struct { int integrator, first; double order; } cases[] = {
        {SNOW_FALL_EULER, 32, 1.0}, {SNOW_FALL_SEMI_IMPLICIT, 32, 1.0}, {SNOW_FALL_RK4, 16, 4.0}};
    /* Over 3 time constants, where the transient dominates the error; RK4
     * stops at 256 steps, where it reaches rounding (1e-13 on 40 m). */
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        double prev = closed_form_error(cases[c].integrator, cases[c].first, 0.3);
        for (int steps = 2 * cases[c].first; steps <= 16 * cases[c].first; steps *= 2) {
            double err = closed_form_error(cases[c].integrator, steps, 0.3);
            double order = log2(prev / err);
            ck_assert_msg(fabs(order - cases[c].order) <= 0.15, "%s, %d steps: error %g, observed order %.3f",
                          snow_fall_integrator_name(cases[c].integrator), steps, err, order);
            prev = err;
        }
    }
}
END_TEST

START_TEST(terminal_velocity)
{
    for (int integ = 0; integ < SNOW_FALL_INTEGRATOR_COUNT; ++integ) {
        snow_grid *g = test_grid_new(8, 8, 8, 100.0);
        snow_fall_def d = one_flake(400, 400, 790);
        d.integrator = integ;
        d.wind[0] = 0.7;
        d.dt = 0.02;
        snow_fall *sim = make(g, &d);
        ck_assert_int_eq(snow_fall_advance(sim, 500), SNOW_OK); /* 100 time constants */
        const double *v = snow_fall_velocities(sim);
        double vt = d.mass * d.gravity / d.drag;
        ck_assert_double_eq_tol(v[0], 0.7, 1e-12);
        ck_assert_double_eq_tol(v[1], 0.0, 1e-12);
        ck_assert_double_eq_tol(v[2], -vt, 1e-12);
        snow_fall_free(sim);
        snow_grid_free(g);
    }
}
END_TEST

START_TEST(stability_rule)
{
    snow_grid *g = test_grid_new(8, 8, 8, 100.0);
    snow_fall_def d = one_flake(400, 400, 790);
    double limit = 2 * d.mass / d.drag;
    ck_assert_double_eq_tol(snow_fall_stability_limit(SNOW_FALL_EULER, d.mass, d.drag), limit, 1e-15);
    d.integrator = SNOW_FALL_EULER;
    d.dt = 1.01 * limit;
    snow_fall *sim = NULL;
    ck_assert_int_eq(snow_fall_create(g, &d, &sim), SNOW_ERR_UNSTABLE);
    ck_assert_ptr_null(sim);
    ck_assert_msg(strstr(snow_last_error(), "2M/C = 0.2 s") != NULL, "%s", snow_last_error());
    d.integrator = SNOW_FALL_RK4;
    d.dt = 2.8 * d.mass / d.drag;
    ck_assert_int_eq(snow_fall_create(g, &d, &sim), SNOW_ERR_UNSTABLE);
    /* Insisting runs, and Euler then really diverges: the rule is needed. */
    d.integrator = SNOW_FALL_EULER;
    d.dt = 1.5 * limit;
    d.allow_unstable = 1;
    d.gravity = 0;
    d.velocity[0] = 1.0;
    d.velocity[2] = 0.0;
    sim = make(g, &d);
    ck_assert_int_eq(snow_fall_advance(sim, 20), SNOW_OK);
    ck_assert_double_gt(fabs(snow_fall_velocities(sim)[0]), 1e3); /* |1 - 3|^20 */
    snow_fall_free(sim);
    /* Exponential and semi-implicit at 100x the limit: |v - v_inf| never grows. */
    for (int integ = SNOW_FALL_SEMI_IMPLICIT; integ <= SNOW_FALL_EXPONENTIAL; ++integ) {
        snow_fall_def e = one_flake(400, 400, 790);
        e.integrator = integ;
        e.dt = 100 * limit;
        e.gravity = 0;
        e.wind[1] = 0.5;
        e.velocity[0] = 3.0;
        sim = make(g, &e);
        double prev = 3.0 * 3.0 + 0.5 * 0.5;
        for (int s = 0; s < 5; ++s) {
            ck_assert_int_eq(snow_fall_advance(sim, 1), SNOW_OK);
            const double *v = snow_fall_velocities(sim);
            double dev = v[0] * v[0] + (v[1] - 0.5) * (v[1] - 0.5) + v[2] * v[2];
            ck_assert(isfinite(dev) && dev <= prev);
            prev = dev;
        }
        ck_assert_double_lt(prev, 1e-6);
        snow_fall_free(sim);
    }
    snow_grid_free(g);
}
END_TEST

/* The first flake that is not finite, not in the grid while not lost, in a
 * solid, or landed out of contact; -1 if none. */
static int64_t misplaced_flake(const snow_grid *g, const snow_fall *sim)
{
    const uint8_t *m = snow_grid_material_const(g);
    int nx, ny, nz;
    snow_grid_shape(g, &nx, &ny, &nz);
    double d = snow_grid_voxel_size(g);
    const double *x = snow_fall_positions(sim);
    const uint8_t *st = snow_fall_states(sim);
    for (int64_t i = 0; i < snow_fall_flake_count(sim); ++i) {
        const double *p = &x[3 * i];
        if (!(isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]))) return i;
        int vx = (int)floor(p[0] / d), vy = (int)floor(p[1] / d), vz = (int)floor(p[2] / d);
        int in = vx >= 0 && vy >= 0 && vz >= 0 && vx < nx && vy < ny && vz < nz;
        if (st[i] != SNOW_FLAKE_LOST && !in) return i;
        if (in && m[snow_index(g, vx, vy, vz)] != SNOW_AIR) return i;
        if (st[i] == SNOW_FLAKE_LANDED && !sim->contact[snow_index(g, vx, vy, vz)]) return i;
    }
    return -1;
}

static void assert_never_in_solid(const snow_grid *g, const snow_fall *sim)
{
    int64_t bad = misplaced_flake(g, sim);
    ck_assert_msg(bad < 0, "flake %lld is not finite, outside the grid, inside a solid or landed out of contact",
                  (long long)bad);
}

/* 12 s of storm over a 32^3 lantern, observed every second; shared by the
 * tests of its properties (made once, freed by the test case's teardown). */
static struct {
    int done;
    int64_t misplaced;       /* the first misplaced flake of any observation, -1 if none */
    int vortex_in_solid;     /* a vortex centre was ever outside the air */
    int fewest_vortices;     /* the smallest population observed */
    int target;              /* the population the field keeps */
    double vmax;             /* largest velocity component, m/s */
    int64_t landings;
} storm;

static void long_storm(void)
{
    if (storm.done) return;
    snow_grid *g = test_scene_new("lantern", 32, 0);
    snow_fall_def d = snow_fall_def_default();
    ck_assert_int_eq(snow_fall_def_preset(&d, "storm"), SNOW_OK);
    d.flakes = 500;
    d.radius_min = 0.03;
    d.radius_max = 0.12;
    snow_fall *sim = make(g, &d);
    storm.misplaced = -1;
    storm.fewest_vortices = INT32_MAX;
    storm.target = d.vortices;
    for (int chunk = 0; chunk < 12; ++chunk) { /* 12 s of storm */
        ck_assert_int_eq(snow_fall_advance(sim, 100), SNOW_OK);
        int64_t bad = misplaced_flake(g, sim);
        if (storm.misplaced < 0) storm.misplaced = bad;
        const double *v = snow_fall_velocities(sim);
        for (int64_t i = 0; i < 3 * sim->n; ++i) storm.vmax = fmax(storm.vmax, fabs(v[i]));
        const fall_field *f = &sim->field;
        for (int i = 0; i < f->count; ++i) {
            int vx = (int)floor(f->cx[i] / sim->d), vy = (int)floor(f->cy[i] / sim->d), vz = (int)floor(f->cz[i] / sim->d);
            if (snow_grid_material_const(g)[snow_index(g, vx, vy, vz)] != SNOW_AIR) storm.vortex_in_solid = 1;
        }
        if (f->count < storm.fewest_vortices) storm.fewest_vortices = f->count;
    }
    storm.landings = snow_fall_landing_count(sim);
    storm.done = 1;
    snow_fall_free(sim);
    snow_grid_free(g);
}

START_TEST(a_long_storm_keeps_every_flake_out_of_solids)
{
    long_storm();
    ck_assert_msg(storm.misplaced < 0, "flake %lld is not finite, outside the grid, inside a solid or landed out of contact",
                  (long long)storm.misplaced);
}
END_TEST

START_TEST(a_long_storm_keeps_its_vortex_centres_in_the_air)
{
    long_storm();
    ck_assert(!storm.vortex_in_solid);
}
END_TEST

START_TEST(a_long_storm_keeps_its_vortex_population)
{
    long_storm();
    ck_assert_int_ge(storm.fewest_vortices, storm.target - 2);
}
END_TEST

START_TEST(a_long_storm_keeps_velocities_bounded)
{
    long_storm();
    ck_assert(isfinite(storm.vmax) && storm.vmax < 30.0);
}
END_TEST

START_TEST(a_long_storm_lands_its_flakes)
{
    long_storm();
    ck_assert_int_gt(storm.landings, 200);
}
END_TEST

/* One flake dropped from (0.15, 0.15, 0.3) on a 16^3 ground scene, 200 steps. */
static snow_fall *one_landing(snow_grid **grid, snow_fall_def *def)
{
    snow_grid *g = test_scene_new("ground", 16, 0); /* ground layer at the bottom */
    snow_fall_def d = one_flake(0.15, 0.15, 0.3);
    d.use_velocity = 0;
    d.dt = 0.005;
    snow_fall *sim = make(g, &d);
    ck_assert_int_eq(snow_fall_advance(sim, 200), SNOW_OK);
    *grid = g;
    if (def) *def = d;
    return sim;
}

START_TEST(contact_stops_a_flake_on_the_ground)
{
    snow_grid *g;
    snow_fall *sim = one_landing(&g, NULL);
    ck_assert_int_eq(snow_fall_states(sim)[0], SNOW_FLAKE_LANDED);
    const double *p = snow_fall_positions(sim);
    /* The top ground voxel layer: first z with air above. */
    int top = 0;
    while (snow_grid_material_const(g)[snow_index(g, 7, 7, top)] != SNOW_AIR) ++top;
    double floor_z = top * 0.02;
    ck_assert_msg(p[2] >= floor_z && p[2] < floor_z + 0.02, "landed at z %g, ground top %g", p[2], floor_z);
    ck_assert_double_eq_tol(p[0], 0.15, 1e-12);
    ck_assert(snow_fall_velocities(sim)[2] == 0.0);
    assert_never_in_solid(g, sim);
    snow_fall_free(sim);
    snow_grid_free(g);
}
END_TEST

START_TEST(a_landing_is_recorded_with_its_spawn_point)
{
    snow_grid *g;
    snow_fall *sim = one_landing(&g, NULL);
    ck_assert_int_eq(snow_fall_landing_count(sim), 1);
    ck_assert_double_eq(snow_fall_landing_positions(sim)[2], snow_fall_positions(sim)[2]);
    ck_assert_double_eq(snow_fall_landing_spawns(sim)[2], 0.3);
    snow_fall_free(sim);
    snow_grid_free(g);
}
END_TEST

START_TEST(with_respawn_a_flake_keeps_landing)
{
    snow_grid *g;
    snow_fall_def d;
    snow_fall_free(one_landing(&g, &d));
    /* With respawn the flake starts over and lands again and again. */
    d.respawn = 1;
    d.use_start = 0;
    snow_fall *sim = make(g, &d);
    ck_assert_int_eq(snow_fall_advance(sim, 400), SNOW_OK);
    ck_assert_int_ge(snow_fall_landing_count(sim), 3);
    snow_fall_free(sim);
    snow_grid_free(g);
}
END_TEST

static snow_fall *storm_run(const snow_grid *g, int threads, int integrator)
{
    omp_set_num_threads(threads);
    snow_fall_def d = snow_fall_def_default();
    ck_assert_int_eq(snow_fall_def_preset(&d, "storm"), SNOW_OK);
    d.flakes = 2560; /* 80 blocks: the step runs in parallel */
    d.integrator = integrator;
    d.radius_min = 0.03;
    d.radius_max = 0.12;
    snow_fall *sim = make(g, &d);
    ck_assert_int_eq(sim->threads, threads);
    ck_assert_int_eq(snow_fall_advance(sim, 60), SNOW_OK);
    return sim;
}

START_TEST(deterministic_across_threads)
{
    snow_grid *g = test_scene_new("post", 32, 0);
    for (int integ = 0; integ < SNOW_FALL_INTEGRATOR_COUNT; integ += 2) {
        int integrator = integ == 0 ? SNOW_FALL_RK4 : SNOW_FALL_EXPONENTIAL;
        snow_fall *a = storm_run(g, 1, integrator), *b = storm_run(g, 2, integrator);
        int64_t n = a->n;
        ck_assert(memcmp(snow_fall_positions(a), snow_fall_positions(b), (size_t)(3 * n) * sizeof(double)) == 0);
        ck_assert(memcmp(snow_fall_velocities(a), snow_fall_velocities(b), (size_t)(3 * n) * sizeof(double)) == 0);
        ck_assert(memcmp(snow_fall_states(a), snow_fall_states(b), (size_t)n) == 0);
        ck_assert(memcmp(a->id, b->id, (size_t)n * sizeof(int64_t)) == 0);
        ck_assert_int_eq(a->landing_count, b->landing_count);
        ck_assert_int_gt(a->landing_count, 10);
        ck_assert(memcmp(a->landing_pos, b->landing_pos, (size_t)(3 * a->landing_count) * sizeof(double)) == 0);
        ck_assert_int_eq(a->field.count, b->field.count);
        ck_assert(memcmp(a->field.cx, b->field.cx, (size_t)a->field.count * sizeof(double)) == 0);
        snow_fall_free(a);
        snow_fall_free(b);
    }
    omp_set_num_threads(2);
    snow_grid_free(g);
}
END_TEST

/* Velocity noise of the exponential step with a piecewise-constant random
 * force: stationary variance (sigma^2 / (dt M^2 k^2)) (1 - e)/(1 + e),
 * which tends to sigma^2 / (2 M C) as dt -> 0 (independent of dt). */
START_TEST(random_force_variance)
{
    snow_grid *g = test_grid_new(8, 8, 8, 1000.0);
    snow_fall_def d = snow_fall_def_default();
    d.flakes = 4000;
    d.vortices = 0;
    d.gravity = 0;
    d.respawn = 0;
    d.use_velocity = 1;
    d.random_force = 1e-6;
    d.dt = 0.01;
    snow_fall *sim = make(g, &d);
    ck_assert_int_eq(snow_fall_advance(sim, 200), SNOW_OK); /* 20 time constants */
    double sum2 = 0;
    const double *v = snow_fall_velocities(sim);
    for (int64_t i = 0; i < 3 * sim->n; ++i) sum2 += v[i] * v[i];
    double var = sum2 / (3.0 * sim->n);
    double k = d.drag / d.mass, e = exp(-k * d.dt);
    double expect = d.random_force * d.random_force / (d.dt * d.mass * d.mass * k * k) * (1 - e) / (1 + e);
    /* 12000 samples: relative standard error sqrt(2/12000) = 1.3 %. */
    ck_assert_msg(fabs(var / expect - 1) < 0.05, "variance %g, expected %g", var, expect);
    ck_assert_double_lt(fabs(expect / (d.random_force * d.random_force / (2 * d.mass * d.drag)) - 1), 0.01);
    snow_fall_free(sim);
    snow_grid_free(g);
}
END_TEST

START_TEST(log_profile)
{
    snow_grid *g = test_grid_new(8, 8, 8, 1.0);
    snow_fall_def d = one_flake(4, 4, 7);
    d.wind[0] = 2.0; d.wind[2] = 0.1;
    d.wind_profile = SNOW_FALL_PROFILE_LOG;
    d.roughness = 0.05;
    d.reference_height = 2.0;
    snow_fall *sim = make(g, &d);
    for (double h = 0.01; h < 8; h *= 1.7) {
        double p[3] = {1, 1, h}, u[3];
        snow_fall_wind(sim, p, u);
        double expect = h > 0.05 ? 2.0 * log(h / 0.05) / log(2.0 / 0.05) : 0.0;
        ck_assert_double_eq_tol(u[0], expect, 1e-12);
        ck_assert_double_eq(u[2], 0.1);
    }
    snow_fall_free(sim);
    snow_grid_free(g);
}
END_TEST

/* One fixed vortex and 8 free ones over a 32^3 ground, 300 steps: the
 * vortices at the start and at the end. */
typedef struct vortex_run {
    snow_fall_def d;
    snow_vortex first[16], later[16];
    int first_count, later_count;
    int64_t births;
} vortex_run;

static void run_vortices(vortex_run *r)
{
    snow_grid *g = test_scene_new("ground", 32, 0);
    static const snow_vortex v = {{0.3, 0.3, 0.4}, {0, 0, 2}, 0.1, -4.0, 1};
    r->d = snow_fall_def_default();
    r->d.flakes = 50;
    r->d.fixed = &v;
    r->d.fixed_count = 1;
    r->d.vortices = 8;
    snow_fall *sim = make(g, &r->d);
    r->first_count = snow_fall_vortices(sim, r->first, 16);
    ck_assert_int_eq(snow_fall_advance(sim, 300), SNOW_OK);
    r->later_count = snow_fall_vortices(sim, r->later, 16);
    r->births = sim->field.births;
    snow_fall_free(sim);
    snow_grid_free(g);
}

START_TEST(a_fixed_vortex_never_changes)
{
    vortex_run r;
    run_vortices(&r);
    ck_assert_double_eq(r.first[0].axis[2], 1.0); /* normalised */
    for (int k = 0; k < 3; ++k) {
        ck_assert_double_eq(r.first[0].centre[k], r.later[0].centre[k]);
        ck_assert_double_eq(r.first[0].axis[k], r.later[0].axis[k]);
    }
    ck_assert_double_eq(r.first[0].radius, r.later[0].radius);
    ck_assert_double_eq(r.first[0].omega, r.later[0].omega);
    ck_assert_int_eq(r.later[0].fixed, 1);
}
END_TEST

START_TEST(births_keep_the_free_vortex_population)
{
    vortex_run r;
    run_vortices(&r);
    ck_assert_int_eq(r.first_count, 9);
    ck_assert_int_eq(r.later_count, 9);
    ck_assert_int_eq(r.later[1].fixed, 0);
    /* Births replaced the dead: more vortices were born than live now. */
    ck_assert_int_gt(r.births, 8);
}
END_TEST

START_TEST(free_vortices_keep_their_peak_speed_in_range)
{
    vortex_run r;
    run_vortices(&r);
    for (int i = 1; i < r.later_count; ++i) {
        double peak = fabs(r.later[i].omega) * r.later[i].radius;
        ck_assert_double_ge(peak, r.d.death_speed);
        ck_assert_double_le(peak, r.d.speed_max);
    }
}
END_TEST

START_TEST(bad_parameters_are_named)
{
    snow_grid *g = test_grid_new(8, 8, 8, 0.1);
    snow_fall *sim = NULL;
    snow_fall_def d = snow_fall_def_default();
    d.cookie = 0;
    ck_assert_int_eq(snow_fall_create(g, &d, &sim), SNOW_ERR_DEF);
    static const char *const names[] = {"flakes", "dt", "mass", "window", "decay", "start[2]"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; ++i) {
        d = snow_fall_def_default();
        if (i == 0) d.flakes = 0;
        if (i == 1) d.dt = NAN;
        if (i == 2) d.mass = -1;
        if (i == 3) d.window = 1.0;
        if (i == 4) d.decay = d.growth;
        if (i == 5) { d.use_start = 1; d.start[2] = 0.81; }
        ck_assert_int_eq(snow_fall_create(g, &d, &sim), SNOW_ERR_ARGUMENT);
        ck_assert_msg(strstr(snow_last_error(), names[i]) != NULL, "%s", snow_last_error());
    }
    d = snow_fall_def_default();
    ck_assert_int_eq(snow_fall_def_preset(&d, "blizzard"), SNOW_ERR_ARGUMENT);
    ck_assert(strstr(snow_last_error(), "calm, storm") != NULL);
    snow_grid_free(g);
    /* A start in contact with the ground is refused. */
    g = test_scene_new("ground", 16, 0);
    d = one_flake(0.15, 0.15, 0.01);
    ck_assert_int_eq(snow_fall_create(g, &d, &sim), SNOW_ERR_ARGUMENT);
    ck_assert(strstr(snow_last_error(), "solid") != NULL);
    snow_grid_free(g);
}
END_TEST

/* snow_fall_run of 100 flakes, 50 steps, 3 vortices on a 16^3 post. */
static snow_grid *stored_run(void)
{
    snow_grid *g = test_scene_new("post", 16, 0);
    snow_fall_def d = snow_fall_def_default();
    d.flakes = 100;
    d.steps = 50;
    d.vortices = 3;
    ck_assert_int_eq(snow_fall_run(g, &d), SNOW_OK);
    return g;
}

START_TEST(store_writes_the_state_arrays)
{
    snow_grid *g = stored_run();
    snow_dtype t;
    int nd;
    int64_t shape[4];
    const float *pos = snow_grid_array(g, "flakes/position", &t, &nd, shape);
    ck_assert_ptr_nonnull(pos);
    ck_assert(t == SNOW_DTYPE_F32 && nd == 2 && shape[0] == 100 && shape[1] == 3);
    ck_assert_ptr_nonnull(snow_grid_array(g, "flakes/velocity", &t, &nd, shape));
    const uint8_t *landed = snow_grid_array(g, "flakes/landed", &t, &nd, shape);
    ck_assert(landed && t == SNOW_DTYPE_U8 && shape[0] == 100);
    for (int i = 0; i < 100; ++i) ck_assert(landed[i] <= 1);
    ck_assert_ptr_nonnull(snow_grid_array(g, "vortices/centre", &t, &nd, shape));
    ck_assert(shape[0] == 3 && shape[1] == 3);
    ck_assert_ptr_nonnull(snow_grid_array(g, "landings/step", &t, &nd, shape));
    snow_grid_free(g);
}
END_TEST

START_TEST(store_advances_the_clock)
{
    snow_grid *g = stored_run();
    ck_assert_double_eq_tol(snow_grid_time(g), 0.5, 1e-12);
    ck_assert_int_eq(snow_grid_step(g), 50);
    snow_grid_free(g);
}
END_TEST

START_TEST(store_appends_the_history_entry)
{
    snow_grid *g = stored_run();
    const snow_history_entry *e = snow_grid_history_entry(g, snow_grid_history_count(g) - 1);
    ck_assert_str_eq(snow_history_attr_string(e, snow_history_find(e, "integrator")), "exponential");
    ck_assert_int_ge(snow_history_find(e, "wall_time_s"), 0);
    ck_assert_int_ge(snow_history_find(e, "seed"), 0);
    ck_assert_int_ge(snow_history_find(e, "death_speed"), 0);
    snow_grid_free(g);
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("fall");
    TCase *tc = tcase_create("fall");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, rankine_profile);
    tcase_add_test(tc, block_kernel_equals_the_scalar_path_bitwise);
    tcase_add_test(tc, hashed_wind_equals_the_sum_over_every_vortex);
    tcase_add_test(tc, closed_form_exponential_to_rounding);
    tcase_add_test(tc, closed_form_orders);
    tcase_add_test(tc, terminal_velocity);
    tcase_add_test(tc, stability_rule);
    tcase_add_test(tc, a_long_storm_keeps_every_flake_out_of_solids);
    tcase_add_test(tc, a_long_storm_keeps_its_vortex_centres_in_the_air);
    tcase_add_test(tc, a_long_storm_keeps_its_vortex_population);
    tcase_add_test(tc, a_long_storm_keeps_velocities_bounded);
    tcase_add_test(tc, a_long_storm_lands_its_flakes);
    tcase_add_test(tc, contact_stops_a_flake_on_the_ground);
    tcase_add_test(tc, a_landing_is_recorded_with_its_spawn_point);
    tcase_add_test(tc, with_respawn_a_flake_keeps_landing);
    tcase_add_test(tc, deterministic_across_threads);
    tcase_add_test(tc, random_force_variance);
    tcase_add_test(tc, log_profile);
    tcase_add_test(tc, a_fixed_vortex_never_changes);
    tcase_add_test(tc, births_keep_the_free_vortex_population);
    tcase_add_test(tc, free_vortices_keep_their_peak_speed_in_range);
    tcase_add_test(tc, bad_parameters_are_named);
    tcase_add_test(tc, store_writes_the_state_arrays);
    tcase_add_test(tc, store_advances_the_clock);
    tcase_add_test(tc, store_appends_the_history_entry);
    suite_add_tcase(s, tc);
    return s;
}
