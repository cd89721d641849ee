/* Melt geometry from the surface (issue 13, docs/melt.md "Surface
 * geometry"): planes of snow at any angle get their true normal and a
 * uniform exposure B, the sun leaves a slope that faces away from it and is
 * steeper than the sun is high in shade, and thin features keep the
 * thesis's face count. */
#include <math.h>
#include <stdio.h>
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

static int interior(const snow_melt *m, int64_t idx)
{
    int x = (int)(idx % m->nx), y = (int)(idx / m->nx % m->ny);
    return x >= MARGIN && x < m->nx - MARGIN && y >= MARGIN && y < m->ny - MARGIN;
}

START_TEST(planes_get_true_normals_and_uniform_exposure)
{
    static const double ANGLES[4] = {0, 20, 35, 50};
    double worst = 0.0;
    for (int a = 0; a < 4; ++a)
        for (int f = 0; f < 4; ++f) {
            double n[3];
            plane_normal(ANGLES[a], f, n);
            snow_grid *g = snow_plane(n);
            snow_melt_def d = snow_melt_def_default();
            d.samples = 4;
            snow_melt *m = NULL;
            ck_assert_int_eq(snow_melt_create(g, &d, &m), SNOW_OK);
            const double sun[3] = {0, 0, -1};
            ck_assert_int_eq(melt_rays_update(m, sun), SNOW_OK);
            int64_t checked = 0;
            int stair = 0;
            for (int64_t i = 0; i < m->surf_count; ++i) {
                const melt_surface *sv = &m->surf[i];
                if (!interior(m, sv->idx)) continue;
                const double *e = m->slots[sv->slot].normal;
                double c = e[0] * n[0] + e[1] * n[1] + e[2] * n[2];
                double err = acos(c > 1 ? 1 : c) * 180.0 / PI;
                if (err > worst) worst = err;
                ck_assert_msg(err < 5.0, "plane %g deg facing %d: voxel %lld normal off by %.2f deg", ANGLES[a], f,
                              (long long)sv->idx, err);
                ck_assert_msg(sv->b == 1, "plane %g deg facing %d: voxel %lld has B = %d", ANGLES[a], f,
                              (long long)sv->idx, sv->b);
                stair |= sv->n_air > 1; /* the staircase the old rule counted as corners */
                ++checked;
            }
            ck_assert_int_gt(checked, 100);
            ck_assert_int_eq(stair, ANGLES[a] > 0);
            snow_melt_free(m);
            snow_grid_free(g);
        }
    fprintf(stderr, "planes: worst normal error %.2f deg\n", worst);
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
        /* Facing south the same slope sees the sun at cos = sin(el + slope),
         * to the normal's 5 degrees. */
        sun_terms(STEEP[s], 2, sun, &lo, &hi);
        double a = el + STEEP[s] * PI / 180.0, tol = 5.0 * PI / 180.0;
        ck_assert_msg(hi <= t_sun * sin(a + tol) / (n_sky + 1) && hi >= t_sun * sin(a - tol) / (n_sky + 1),
                      "south slope %g deg: T_s max %g, expected %g", STEEP[s], hi, t_sun * sin(a) / (n_sky + 1));
    }
    /* A gentle north slope (10 deg) under the 15-degree sun still gets it, weakly. */
    sun_terms(10, 0, sun, &lo, &hi);
    double want = t_sun * sin(el - 10 * PI / 180.0) / (n_sky + 1);
    ck_assert_msg(hi > 0.5 * want && hi < 2.0 * want, "north slope 10 deg: T_s max %g, expected about %g", hi, want);
}
END_TEST

START_TEST(thin_features_keep_the_face_count)
{
    /* bits -x,+x,-y,+y,-z,+z */
    ck_assert_int_eq(melt_exposure(1 << 5), 1);                          /* flat top */
    ck_assert_int_eq(melt_exposure(1 << 5 | 1 << 1), 1);                 /* stair edge or box edge: a facet */
    ck_assert_int_eq(melt_exposure(1 << 5 | 1 << 1 | 1 << 3), 1);        /* stair corner or box corner */
    ck_assert_int_eq(melt_exposure(1 << 0 | 1 << 1), 2);                 /* side of a one-voxel wall */
    ck_assert_int_eq(melt_exposure(1 << 0 | 1 << 1 | 1 << 5), 3);        /* top of a one-voxel wall */
    ck_assert_int_eq(melt_exposure(0x0f), 4);                            /* side of a one-voxel post */
    ck_assert_int_eq(melt_exposure(0x0f | 1 << 5), 5);                   /* top of a one-voxel post */
    ck_assert_int_eq(melt_exposure(0x3f), 5);                            /* a lone voxel, clamped */
}
END_TEST

START_TEST(normal_of_a_lone_voxel_is_up)
{
    snow_grid *g = test_grid_new(12, 12, 12, 0.02);
    g->material[snow_index(g, 6, 6, 6)] = SNOW_SNOW;
    double n[3];
    melt_normal(g->material, 12, 12, 12, 6, 6, 6, n);
    ck_assert(n[0] == 0.0 && n[1] == 0.0 && n[2] == 1.0);
    /* A one-voxel step in x: the normal leans toward -x only. */
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 12; ++x)
            for (int z = 0; z <= (x < 6 ? 4 : 5); ++z) g->material[snow_index(g, x, y, z)] = SNOW_SNOW;
    melt_normal(g->material, 12, 12, 12, 5, 6, 4, n);
    ck_assert(n[0] < 0 && n[1] == 0.0 && n[2] > 0);
    snow_grid_free(g);
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("melt_shade");
    TCase *tc = tcase_create("melt_shade");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, planes_get_true_normals_and_uniform_exposure);
    tcase_add_test(tc, sun_leaves_steep_slopes_facing_away_in_shade);
    tcase_add_test(tc, thin_features_keep_the_face_count);
    tcase_add_test(tc, normal_of_a_lone_voxel_is_up);
    suite_add_tcase(s, tc);
    return s;
}
