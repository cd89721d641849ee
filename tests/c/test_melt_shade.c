/* Melt geometry from the surface (issue 13, docs/melt.md "Surface
 * geometry"): planes of snow at any angle get their true normal and the
 * exposure B of the plane on every voxel, the sun leaves a slope that faces
 * away from it and is steeper than the sun is high in shade, edges, corners
 * and thin features keep the thesis's face count; interrupted runs resume
 * exactly. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check_suite.h"
#include "melt_internal.h"

static const double PI = 3.14159265358979323846;
enum { NX = 32, NY = 32, NZ = 48, MARGIN = 6 };

/* Unit normal of a plane tilted `deg` from the vertical toward compass
 * `facing` (0 N, 1 E, 2 S, 3 W). */
static void plane_normal(double deg, int facing, double n[3])
{
    static const double AZ[4][2] = {{0, 1}, {1, 0}, {0, -1}, {-1, 0}};
    double t = deg * PI / 180.0;
    n[0] = AZ[facing][0] * sin(t);
    n[1] = AZ[facing][1] * sin(t);
    n[2] = cos(t);
}

/* Snow wherever the voxel centre lies on or below the plane through the box
 * centre; ground in the bottom layer. */
static snow_grid *snow_plane(const double n[3])
{
    snow_grid *g = test_grid_new(NX, NY, NZ, 0.02);
    for (int z = 0; z < NZ; ++z)
        for (int y = 0; y < NY; ++y)
            for (int x = 0; x < NX; ++x) {
                double s = n[0] * (x + 0.5 - NX / 2.0) + n[1] * (y + 0.5 - NY / 2.0) + n[2] * (z + 0.5 - NZ / 2.0);
                if (s <= 0.0123) g->material[snow_index(g, x, y, z)] = z == 0 ? SNOW_GROUND : SNOW_SNOW;
            }
    return g;
}

/* The thesis's face count averaged over the staircase of a plane. */
static double plane_exposure(const double n[3])
{
    double ax = fabs(n[0]), ay = fabs(n[1]), az = fabs(n[2]);
    double inf = ax > ay ? (ax > az ? ax : az) : (ay > az ? ay : az);
    return (ax + ay + az) / inf;
}

static int interior(const snow_melt *m, int64_t idx)
{
    int x = (int)(idx % m->nx), y = (int)(idx / m->nx % m->ny);
    return x >= MARGIN && x < m->nx - MARGIN && y >= MARGIN && y < m->ny - MARGIN;
}

/* Snow planes at 0, 20, 35, 50 degrees facing each of 4 ways, their
 * interior surface voxels observed once and shared by the tests below. */
static struct {
    int done;
    double err[4][4];           /* worst normal error on the plane, degrees */
    int64_t err_voxel[4][4];    /* where */
    double b_dev[4][4];         /* worst |B - B_plane| / B_plane */
    int64_t b_voxel[4][4];
    double b_seen[4][4], b_true[4][4];
    int64_t checked[4][4];      /* interior surface voxels */
    int stair[4][4];            /* any with more than one air face */
    double b_spread;            /* widest B range on one plane */
} planes;

static const double PLANE_ANGLES[4] = {0, 20, 35, 50};

static void observe_planes(void)
{
    if (planes.done) return;
    for (int a = 0; a < 4; ++a)
        for (int f = 0; f < 4; ++f) {
            double n[3];
            plane_normal(PLANE_ANGLES[a], f, n);
            snow_grid *g = snow_plane(n);
            snow_melt_def d = snow_melt_def_default();
            d.samples = 4;
            snow_melt *m = NULL;
            ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
            const double sun[3] = {0, 0, -1};
            ck_assert_int_eq(melt_rays_update(m, sun), SNOW_OK);
            double b_true = plane_exposure(n), b_lo = INFINITY, b_hi = -INFINITY;
            planes.b_true[a][f] = b_true;
            for (int64_t i = 0; i < m->surf_count; ++i) {
                const melt_surface *sv = &m->surf[i];
                if (!interior(m, sv->idx)) continue;
                const double *e = m->slots[sv->slot].normal;
                double c = e[0] * n[0] + e[1] * n[1] + e[2] * n[2];
                double err = acos(c > 1 ? 1 : c) * 180.0 / PI;
                if (err > planes.err[a][f]) planes.err[a][f] = err, planes.err_voxel[a][f] = sv->idx;
                double dev = fabs(sv->b - b_true) / b_true;
                if (dev > planes.b_dev[a][f])
                    planes.b_dev[a][f] = dev, planes.b_voxel[a][f] = sv->idx, planes.b_seen[a][f] = sv->b;
                if (sv->b < b_lo) b_lo = sv->b;
                if (sv->b > b_hi) b_hi = sv->b;
                planes.stair[a][f] |= sv->n_air > 1; /* the staircase the old rule counted as corners */
                ++planes.checked[a][f];
            }
            if (b_hi - b_lo > planes.b_spread) planes.b_spread = b_hi - b_lo;
            snow_melt_free(m);
            snow_grid_free(g);
        }
    planes.done = 1;
}

START_TEST(planes_get_true_normals)
{
    observe_planes();
    double worst = 0.0;
    for (int a = 0; a < 4; ++a)
        for (int f = 0; f < 4; ++f) {
            ck_assert_int_gt(planes.checked[a][f], 100);
            ck_assert_msg(planes.err[a][f] < 5.0, "plane %g deg facing %d: voxel %lld normal off by %.2f deg",
                          PLANE_ANGLES[a], f, (long long)planes.err_voxel[a][f], planes.err[a][f]);
            if (planes.err[a][f] > worst) worst = planes.err[a][f];
        }
    fprintf(stderr, "planes: worst normal error %.2f deg\n", worst);
}
END_TEST

START_TEST(planes_get_uniform_exposure)
{
    observe_planes();
    for (int a = 0; a < 4; ++a)
        for (int f = 0; f < 4; ++f)
            ck_assert_msg(planes.b_dev[a][f] <= 0.08, "plane %g deg facing %d: voxel %lld has B = %g, the plane %g",
                          PLANE_ANGLES[a], f, (long long)planes.b_voxel[a][f], planes.b_seen[a][f], planes.b_true[a][f]);
    fprintf(stderr, "planes: widest B range on one plane %.3f\n", planes.b_spread);
}
END_TEST

START_TEST(tilted_planes_show_the_staircase_the_old_rule_counted)
{
    observe_planes();
    for (int a = 0; a < 4; ++a)
        for (int f = 0; f < 4; ++f) ck_assert_int_eq(planes.stair[a][f], PLANE_ANGLES[a] > 0);
}
END_TEST

/* T_s with the sky off: only the sun ray. */
static void sun_terms(double slope, int facing, const double sun[3], double *lo, double *hi)
{
    double n[3];
    plane_normal(slope, facing, n);
    snow_grid *g = snow_plane(n);
    snow_melt_def d = snow_melt_def_default();
    d.sky = 0;
    d.samples = 4;
    snow_melt *m = NULL;
    ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
    ck_assert_int_eq(melt_rays_update(m, sun), SNOW_OK);
    *lo = INFINITY;
    *hi = -INFINITY;
    for (int64_t i = 0; i < m->surf_count; ++i) {
        if (!interior(m, m->surf[i].idx)) continue;
        double t = m->surf[i].t_s;
        if (t < *lo) *lo = t;
        if (t > *hi) *hi = t;
    }
    snow_melt_free(m);
    snow_grid_free(g);
}

START_TEST(sun_leaves_steep_slopes_facing_away_in_shade)
{
    /* Sun 15 degrees high in the south. */
    const double el = 15.0 * PI / 180.0;
    const double sun[3] = {0, -cos(el), sin(el)};
    const double t_sun = snow_melt_def_default().t_sun, n_sky = snow_melt_def_default().sky_rays;
    double lo, hi;
    for (int s = 0; s < 3; ++s) {
        static const double STEEP[3] = {20, 35, 50};
        sun_terms(STEEP[s], 0, sun, &lo, &hi); /* facing north, steeper than the sun */
        ck_assert_msg(hi == 0.0, "north slope %g deg: T_s up to %g", STEEP[s], hi);
        /* Facing south the same slope sees the sun at cos = sin(el + slope)
         * with B of the plane on every voxel, to the normal's 5 degrees. */
        sun_terms(STEEP[s], 2, sun, &lo, &hi);
        double n[3];
        plane_normal(STEEP[s], 2, n);
        double a = el + STEEP[s] * PI / 180.0, want = plane_exposure(n) * t_sun * sin(a) / (n_sky + 1);
        ck_assert_msg(lo >= 0.85 * want && hi <= 1.15 * want, "south slope %g deg: T_s %g..%g, expected %g", STEEP[s],
                      lo, hi, want);
    }
    /* A gentle north slope (10 deg) under the 15-degree sun still gets it, weakly. */
    sun_terms(10, 0, sun, &lo, &hi);
    double n10[3];
    plane_normal(10, 0, n10);
    double want = plane_exposure(n10) * t_sun * sin(el - 10 * PI / 180.0) / (n_sky + 1);
    ck_assert_msg(hi > 0.5 * want && hi < 2.0 * want, "north slope 10 deg: T_s max %g, expected about %g", hi, want);
}
END_TEST

START_TEST(exposure_keeps_the_face_count)
{
    /* bits -x,+x,-y,+y,-z,+z */
    const double up[3] = {0, 0, 1}, edge[3] = {0.7071067811865476, 0, 0.7071067811865476};
    const double corner[3] = {0.5773502691896258, 0.5773502691896258, 0.5773502691896258};
    ck_assert(melt_exposure(1 << 5, up) == 1.0);                       /* flat */
    ck_assert(melt_exposure(1 << 5 | 1 << 1, edge) == 2.0);            /* box edge or 45-degree stairs */
    ck_assert(fabs(melt_exposure(1 << 5, corner) - 3.0) < 1e-12);      /* box corner or diagonal stairs */
    ck_assert(melt_exposure(1 << 0 | 1 << 1, up) == 2.0);              /* side of a one-voxel wall */
    ck_assert(melt_exposure(1 << 0 | 1 << 1 | 1 << 5, up) == 3.0);     /* top of a one-voxel wall */
    ck_assert(melt_exposure(0x0f, up) == 4.0);                         /* side of a one-voxel post */
    ck_assert(melt_exposure(0x0f | 1 << 5, up) == 5.0);                /* top of a one-voxel post */
    ck_assert(melt_exposure(0x3f, up) == 5.0);                         /* a lone voxel, clamped */
    /* On a thick block the smoothed normal makes its edges 2 and corners 3. */
    snow_grid *g = test_grid_new(24, 24, 24, 0.02);
    for (int z = 0; z < 12; ++z)
        for (int y = 6; y < 18; ++y)
            for (int x = 6; x < 18; ++x) g->material[snow_index(g, x, y, z)] = SNOW_SNOW;
    double n[3];
    melt_normal(g->material, NULL, 24, 24, 24, 17, 12, 11, n);
    double b_edge = melt_exposure(1 << 1 | 1 << 5, n);
    melt_normal(g->material, NULL, 24, 24, 24, 17, 17, 11, n);
    double b_corner = melt_exposure(1 << 1 | 1 << 3 | 1 << 5, n);
    ck_assert_msg(fabs(b_edge - 2.0) < 0.1 && fabs(b_corner - 3.0) < 0.2, "edge B %g, corner B %g", b_edge, b_corner);
    snow_grid_free(g);
}
END_TEST

START_TEST(normal_of_a_lone_voxel_is_up)
{
    snow_grid *g = test_grid_new(12, 12, 12, 0.02);
    g->material[snow_index(g, 6, 6, 6)] = SNOW_SNOW;
    double n[3];
    melt_normal(g->material, NULL, 12, 12, 12, 6, 6, 6, n);
    ck_assert(n[0] == 0.0 && n[1] == 0.0 && n[2] == 1.0);
    /* A one-voxel step in x: the normal leans toward -x only. */
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 12; ++x)
            for (int z = 0; z <= (x < 6 ? 4 : 5); ++z) g->material[snow_index(g, x, y, z)] = SNOW_SNOW;
    melt_normal(g->material, NULL, 12, 12, 12, 5, 6, 4, n);
    ck_assert(n[0] < 0 && n[1] == 0.0 && n[2] > 0);
    snow_grid_free(g);
}
END_TEST

/* The row table over the bit grid gives the byte loop's normal bit for bit,
 * also where it takes a whole plane of the window as air or solid. */
START_TEST(normal_from_the_bit_grid_is_the_same)
{
    enum { N = 21, STEP_SHIFT = 3 }; /* the air's height steps every 8 voxels */
    snow_grid *g = test_grid_new(N, N, N, 0.02);
    uint8_t occ[N * N * N / 8 + 2] = {0};
    for (int64_t i = 0; i < g->count; ++i) {
        uint32_t w[4];
        snow_rng_u32x4(11, 4, (uint64_t)i, w);
        int x = (int)(i % N), y = (int)(i / N % N), z = (int)(i / (N * N));
        /* Denser toward the bottom, solid throughout at z = 0, air above a
         * height that varies across the grid: every row pattern from empty
         * to full, and whole planes of both. */
        const int height = N - 3 - 4 * ((x >> STEP_SHIFT) + (y >> STEP_SHIFT));
        g->material[i] = z >= height                 ? SNOW_AIR
                         : w[0] % N >= (uint32_t)z ? SNOW_SNOW
                         : w[1] % 7 == 0           ? SNOW_OBJECT
                                                   : SNOW_AIR;
        if (g->material[i] != SNOW_AIR) occ[i >> 3] |= (uint8_t)(1u << (i & 7));
    }
    melt_rows *rows = malloc(sizeof *rows);
    ck_assert_ptr_nonnull(rows);
    melt_rows_init(rows, occ);
    for (int z = 0; z < N; ++z)
        for (int y = 0; y < N; ++y)
            for (int x = 0; x < N; ++x) {
                double a[3], b[3];
                melt_normal(g->material, NULL, N, N, N, x, y, z, a);
                melt_normal(g->material, rows, N, N, N, x, y, z, b);
                ck_assert_msg(a[0] == b[0] && a[1] == b[1] && a[2] == b[2], "normal at (%d, %d, %d) differs", x, y, z);
            }
    free(rows);
    snow_grid_free(g);
}
END_TEST

/* The stored range of a slot's cached rays leaves out only directions
 * outside the hemisphere: for normals of every tilt and azimuth (up, down,
 * level) and any turn of the directions about z, every direction outside
 * [lo, hi] has n . d <= 0; and the range is not everything where it need
 * not be (a level surface stores about half, a wall all). */
START_TEST(stored_rays_hold_every_direction_in_the_hemisphere)
{
    const double golden = PI * (3.0 - sqrt(5.0));
    const int sizes[3] = {128, 200, 10};
    for (int si = 0; si < 3; ++si) {
        const int s = sizes[si];
        int64_t outside = 0;
        for (int k = 0; k < 4000; ++k) {
            uint32_t w[4];
            snow_rng_u32x4(7, 9, (uint64_t)k, w);
            /* Tilts spread over [0, pi] with the exact ends and level among them. */
            const double tilt = k < 3 ? k * PI / 2 : PI * (w[0] / 4294967296.0);
            const double az = 2 * PI * (w[1] / 4294967296.0), turn = 2 * PI * (w[2] / 4294967296.0);
            const double n[3] = {sin(tilt) * cos(az), sin(tilt) * sin(az), cos(tilt)};
            int lo, hi;
            melt_ray_range(s, 0, n, &lo, &hi);
            ck_assert(0 <= lo && lo <= hi && hi < s);
            for (int j = 0; j < s; ++j) {
                if (j >= lo && j <= hi) continue;
                const double z = -1.0 + (2.0 * j + 1.0) / s, r = sqrt(1.0 - z * z);
                const double d[3] = {r * cos(golden * j + turn), r * sin(golden * j + turn), z};
                ck_assert_msg(n[0] * d[0] + n[1] * d[1] + n[2] * d[2] <= 0,
                              "samples %d, tilt %g: ray %d left out of [%d, %d] has n.d = %g", s, tilt, j, lo, hi,
                              n[0] * d[0] + n[1] * d[1] + n[2] * d[2]);
                ++outside;
            }
        }
        if (s >= 100) ck_assert_int_gt(outside, 4000 * s / 8); /* the range is not everything */
    }
    const double up[3] = {0, 0, 1}, level[3] = {1, 0, 0};
    int lo, hi;
    melt_ray_range(128, 0, up, &lo, &hi);
    ck_assert_int_le(hi - lo + 1, 128 / 2 + 3);
    melt_ray_range(128, 0, level, &lo, &hi);
    ck_assert(lo == 0 && hi == 127);
    melt_ray_range(128, 1, up, &lo, &hi); /* fresh rays: all */
    ck_assert(lo == 0 && hi == 127);
}
END_TEST

/* ---- Interrupted runs (docs/melt.md, "Interrupted runs"). */

static int stop_at(void *user, const char *stage, int64_t done, int64_t total)
{
    (void)stage;
    (void)total;
    return done == *(const int64_t *)user;
}

static int64_t last_melt_int(const snow_grid *g, const char *key)
{
    const snow_history_entry *e = snow_grid_history_entry(g, snow_grid_history_count(g) - 1);
    ck_assert_str_eq(strchr(snow_history_name(e), '_') + 1, "melt");
    int i = snow_history_find(e, key);
    ck_assert_int_ge(i, 0);
    return snow_history_attr_int(e, i);
}

START_TEST(interrupted_run_resumes_exactly)
{
    enum { N = 30, K = 12 };
    snow_grid *once = test_scene_new("lantern", 32, 3), *twice = NULL;
    ck_assert_int_eq(snow_grid_clone(once, &twice), SNOW_OK);
    snow_melt_def d = snow_melt_def_default();
    d.steps = N;
    ck_assert_int_eq(snow_melt_run(once, &d, NULL), SNOW_OK);
    ck_assert_int_eq(last_melt_int(once, "interrupted"), 0);
    /* Stopped by the hook after step K of N: an error, but whole steps, the
     * clock and the history entry kept. */
    int64_t k = K;
    d.progress.fn = stop_at;
    d.progress.user = &k;
    snow_melt_profile p;
    ck_assert_int_eq(snow_melt_run(twice, &d, &p), SNOW_ERR_STATE);
    ck_assert_int_eq(p.steps, K);
    ck_assert_int_eq(snow_grid_step(twice), K);
    ck_assert_int_eq(last_melt_int(twice, "interrupted"), 1);
    ck_assert_int_eq(last_melt_int(twice, "melt_step"), K);
    ck_assert_int_eq(last_melt_int(twice, "steps"), K);
    snow_dtype dt;
    int ndim;
    int64_t shape[4];
    const double *clock = snow_grid_array(twice, "melt/clock", &dt, &ndim, shape);
    ck_assert_ptr_nonnull(clock);
    ck_assert(clock[0] == K * d.dt && clock[1] == K);
    int64_t counts[4];
    snow_grid_count_materials(twice, counts);
    ck_assert_int_eq(counts[SNOW_SNOW], p.remaining);
    /* The rest of the run on it equals the run in one go, bitwise. */
    d.progress.fn = NULL;
    d.steps = N - K;
    ck_assert_int_eq(snow_melt_run(twice, &d, NULL), SNOW_OK);
    ck_assert_int_eq(last_melt_int(twice, "interrupted"), 0);
    ck_assert(memcmp(once->material, twice->material, (size_t)once->count) == 0);
    ck_assert(memcmp(once->temperature, twice->temperature, (size_t)once->count * sizeof(float)) == 0);
    ck_assert(snow_grid_time(once) == snow_grid_time(twice) && snow_grid_step(once) == snow_grid_step(twice));
    snow_grid_free(once);
    snow_grid_free(twice);
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("melt_shade");
    TCase *tc = tcase_create("melt_shade");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, planes_get_true_normals);
    tcase_add_test(tc, planes_get_uniform_exposure);
    tcase_add_test(tc, tilted_planes_show_the_staircase_the_old_rule_counted);
    tcase_add_test(tc, sun_leaves_steep_slopes_facing_away_in_shade);
    tcase_add_test(tc, exposure_keeps_the_face_count);
    tcase_add_test(tc, normal_of_a_lone_voxel_is_up);
    tcase_add_test(tc, normal_from_the_bit_grid_is_the_same);
    tcase_add_test(tc, stored_rays_hold_every_direction_in_the_hemisphere);
    tcase_add_test(tc, interrupted_run_resumes_exactly);
    suite_add_tcase(s, tc);
    return s;
}
