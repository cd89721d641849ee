/* Primitives, the built-in scenes at several sizes, and the snow layer. */
#include <math.h>
#include <string.h>

#include "check_suite.h"
#include "internal.h"

static const double PI = 3.14159265358979323846;

static int64_t count(const snow_grid *g, uint8_t m)
{
    int64_t c[4];
    snow_grid_count_materials(g, c);
    return c[m];
}

/* Object voxels in layer z. */
static int layer_count(const snow_grid *g, int z, uint8_t m)
{
    int c = 0;
    for (int y = 0; y < g->ny; ++y)
        for (int x = 0; x < g->nx; ++x) c += g->material[snow_index(g, x, y, z)] == m;
    return c;
}

START_TEST(box_is_exact)
{
    snow_grid *g = test_grid_new(10, 10, 10, 1.0);
    const double lo[3] = {2.0, 3.0, 0.0}, hi[3] = {5.0, 4.0, 10.0};
    /* Centres 2.5, 3.5, 4.5 in x; 3.5 in y; all ten in z. */
    ck_assert_int_eq(snow_grid_fill_box(g, lo, hi, SNOW_OBJECT), SNOW_OK);
    ck_assert_int_eq(count(g, SNOW_OBJECT), 3 * 1 * 10);
    ck_assert_uint_eq(g->material[snow_index(g, 2, 3, 9)], SNOW_OBJECT);
    ck_assert_uint_eq(g->material[snow_index(g, 5, 3, 9)], SNOW_AIR);
    const double far_lo[3] = {-50, -50, -50}, far_hi[3] = {-40, -40, -40};
    ck_assert_int_eq(snow_grid_fill_box(g, far_lo, far_hi, SNOW_SNOW), SNOW_OK);
    ck_assert_int_eq(count(g, SNOW_SNOW), 0);
    ck_assert_int_eq(snow_grid_fill_box(g, lo, hi, 7), SNOW_ERR_ARGUMENT);
    snow_grid_free(g);
}
END_TEST

/* Voxelised volumes converge to the exact ones as the grid is refined. */
START_TEST(sphere_volume_converges)
{
    double prev = 1e9;
    for (int n = 16; n <= 128; n *= 2) {
        snow_grid *g = test_grid_new(n, n, n, 1.0);
        const double c[3] = {n / 2.0 + 0.3, n / 2.0 - 0.2, n / 2.0 + 0.1};
        double r = 0.35 * n;
        snow_grid_fill_sphere(g, c, r, SNOW_OBJECT);
        double err = fabs(count(g, SNOW_OBJECT) / (4.0 / 3.0 * PI * r * r * r) - 1.0);
        snow_grid_free(g);
        ck_assert_double_lt(err, prev * 1.2);
        prev = err;
    }
    ck_assert_double_lt(prev, 0.005);
}
END_TEST

START_TEST(cone_frustum_volume_converges)
{
    double prev = 1e9;
    for (int n = 16; n <= 128; n *= 2) {
        snow_grid *g = test_grid_new(n, n, n, 1.0);
        const double base[3] = {n / 2.0, n / 2.0, 0.1 * n};
        double h = 0.7 * n, rb = 0.4 * n, rt = 0.1 * n;
        snow_grid_fill_frustum(g, base, rb, rt, h, SNOW_OBJECT);
        double exact = PI * h / 3.0 * (rb * rb + rb * rt + rt * rt);
        double err = fabs(count(g, SNOW_OBJECT) / exact - 1.0);
        snow_grid_free(g);
        ck_assert_double_lt(err, prev * 1.2);
        prev = err;
    }
    ck_assert_double_lt(prev, 0.01);
}
END_TEST

static void assert_mirror_symmetric(const snow_grid *g)
{
    int64_t broken = 0;
    for (int z = 0; z < g->nz; ++z)
        for (int y = 0; y < g->ny; ++y)
            for (int x = 0; x < g->nx; ++x) {
                uint8_t m = g->material[snow_index(g, x, y, z)];
                broken += m != g->material[snow_index(g, g->nx - 1 - x, y, z)];
                broken += m != g->material[snow_index(g, y, x, z)];
            }
    ck_assert_int_eq(broken, 0);
}

START_TEST(every_scene_at_every_size)
{
    static const int sizes[] = {8, 13, 32, 64, 100, 128};
    for (int s = 0; s < snow_scene_count(); ++s) {
        const char *name = snow_scene_name(s);
        for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; ++k) {
            int n = sizes[k];
            snow_grid *g = test_scene_new(name, n, 0);
            int ground = (int)lround(0.04 * n);
            if (ground < 1) ground = 1;
            for (int z = 0; z < ground; ++z) ck_assert_int_eq(layer_count(g, z, SNOW_GROUND), n * n);
            ck_assert_int_eq(count(g, SNOW_GROUND), (int64_t)ground * n * n);
            ck_assert_int_eq(count(g, SNOW_SNOW), 0);
            if (strcmp(name, "ground") == 0) ck_assert_int_eq(count(g, SNOW_OBJECT), 0);
            else ck_assert_int_gt(count(g, SNOW_OBJECT), 0);
            assert_mirror_symmetric(g);
            /* Every object stands on the ground and stays well below the top
             * (at size 8 the lantern's base is thinner than a voxel). */
            if (strcmp(name, "ground") != 0 && n >= 13) {
                ck_assert_int_gt(layer_count(g, ground, SNOW_OBJECT), 0);
                ck_assert_int_eq(layer_count(g, n - 1, SNOW_OBJECT), 0);
            }
            ck_assert_int_eq(snow_grid_history_count(g), 1);
            snow_grid_free(g);
        }
    }
}
END_TEST

START_TEST(post_matches_the_thesis_grid)
{
    snow_grid *g = test_scene_new("post", 100, 0);
    int ground = 4, top = -1;
    for (int z = ground; z < 100; ++z)
        if (layer_count(g, z, SNOW_OBJECT) > 0) top = z;
    ck_assert_int_eq(layer_count(g, ground, SNOW_OBJECT), 30 * 30); /* Ka = 30 */
    ck_assert_int_eq(layer_count(g, top, SNOW_OBJECT), 30 * 30);
    ck_assert_int_lt(top, 60);
    ck_assert_int_gt(top, 40);
    snow_grid_free(g);
}
END_TEST

START_TEST(lantern_has_its_parts)
{
    snow_grid *g = test_scene_new("lantern", 128, 0);
    int widest = 0, widest_z = 0, shaft = 1 << 30, topmost = 0;
    for (int z = 5; z < 128; ++z) {
        int c = layer_count(g, z, SNOW_OBJECT);
        if (c > widest) { widest = c; widest_z = z; }
        if (c > 0) topmost = z;
        if (z > 15 && z < 40 && c < shaft) shaft = c;
    }
    /* The roof (above the fire box) is the widest part; the shaft is slim. */
    ck_assert_int_gt(widest_z, 60);
    ck_assert_int_gt(widest, 5 * shaft);
    ck_assert_int_lt(topmost, 118);
    /* The fire box has windows: air at its centre height through the middle. */
    int window_z = 5 + (int)(0.435 * 128);
    ck_assert_uint_eq(g->material[snow_index(g, 64, 64, window_z)], SNOW_AIR);
    ck_assert_uint_eq(g->material[snow_index(g, 64 + 8, 64 + 8, window_z)], SNOW_OBJECT);
    snow_grid_free(g);
}
END_TEST

START_TEST(snow_layer_on_open_surfaces)
{
    snow_grid *g = test_scene_new("lantern", 64, 3);
    snow_grid *bare = test_scene_new("lantern", 64, 0);
    /* Every column: exactly three snow voxels right above its topmost solid. */
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            int top = -1, snow = 0;
            for (int z = 63; z >= 0 && top < 0; --z)
                if (bare->material[snow_index(bare, x, y, z)] != SNOW_AIR) top = z;
            for (int z = 0; z < 64; ++z) snow += g->material[snow_index(g, x, y, z)] == SNOW_SNOW;
            ck_assert_int_eq(snow, 3);
            for (int z = top + 1; z <= top + 3; ++z)
                ck_assert_uint_eq(g->material[snow_index(g, x, y, z)], SNOW_SNOW);
        }
    /* Nothing else changed. */
    for (int64_t i = 0; i < g->count; ++i)
        if (g->material[i] != SNOW_SNOW) ck_assert_uint_eq(g->material[i], bare->material[i]);
    snow_grid_free(bare);
    snow_grid_free(g);
}
END_TEST

START_TEST(snow_layer_refuses_to_leave_the_grid)
{
    snow_grid *g = test_scene_new("post", 32, 0);
    uint8_t before[32 * 32 * 32];
    memcpy(before, g->material, sizeof before);
    ck_assert_int_eq(snow_grid_lay_snow(g, 31), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "above the grid top"));
    ck_assert_mem_eq(before, g->material, sizeof before);
    ck_assert_int_eq(snow_grid_lay_snow(g, 32), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_grid_lay_snow(g, -1), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "0..31"));
    snow_grid_free(g);
}
END_TEST

START_TEST(scene_def_validation)
{
    snow_scene_def def = snow_scene_def_default();
    snow_grid *g = NULL;
    def.name = "igloo";
    ck_assert_int_eq(snow_scene_build(&def, &g), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "igloo"));
    def = snow_scene_def_default();
    def.size = 0;
    ck_assert_int_eq(snow_scene_build(&def, &g), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "8..1024"));
    def.size = -3;
    ck_assert_int_eq(snow_scene_build(&def, &g), SNOW_ERR_ARGUMENT);
    def = snow_scene_def_default();
    def.size = 16;
    def.snow_depth = 16;
    ck_assert_int_eq(snow_scene_build(&def, &g), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "snow_depth = 16"));
    def = snow_scene_def_default();
    def.voxel_size = 0;
    ck_assert_int_eq(snow_scene_build(&def, &g), SNOW_ERR_ARGUMENT);
    def.cookie = 0;
    ck_assert_int_eq(snow_scene_build(&def, &g), SNOW_ERR_DEF);
    ck_assert_ptr_null(g);
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("scene");
    TCase *tc = tcase_create("scene");
    tcase_add_test(tc, box_is_exact);
    tcase_add_test(tc, sphere_volume_converges);
    tcase_add_test(tc, cone_frustum_volume_converges);
    tcase_add_test(tc, every_scene_at_every_size);
    tcase_add_test(tc, post_matches_the_thesis_grid);
    tcase_add_test(tc, lantern_has_its_parts);
    tcase_add_test(tc, snow_layer_on_open_surfaces);
    tcase_add_test(tc, snow_layer_refuses_to_leave_the_grid);
    tcase_add_test(tc, scene_def_validation);
    tcase_set_timeout(tc, 240);
    suite_add_tcase(s, tc);
    return s;
}
