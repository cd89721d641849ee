/* The grid: defs and their validation, layout, optional arrays, clone,
 * history entries and the thread-local error message. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <omp.h>

#include "check_suite.h"
#include "internal.h"

START_TEST(def_must_come_from_default)
{
    snow_grid_def def;
    memset(&def, 0, sizeof def);
    def.nx = def.ny = def.nz = 4;
    def.voxel_size = 0.02;
    snow_grid *g = (snow_grid *)&def; /* must be reset to NULL */
    ck_assert_int_eq(snow_grid_create(&def, &g), SNOW_ERR_DEF);
    ck_assert_ptr_null(g);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "snow_grid_def"));
}
END_TEST

START_TEST(a_zero_dimension_is_refused)
{
    snow_grid_def def = snow_grid_def_default();
    snow_grid *g = NULL;
    def.nx = 0;
    ck_assert_int_eq(snow_grid_create(&def, &g), SNOW_ERR_LIMIT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "nx = 0"));
    ck_assert_ptr_null(g);
}
END_TEST

START_TEST(a_grid_over_the_memory_limit_is_refused)
{
    snow_grid_def def = snow_grid_def_default();
    snow_grid *g = NULL;
    def.nx = def.ny = def.nz = 2048; /* 8.6e9 voxels > 1024^3 */
    ck_assert_int_eq(snow_grid_create(&def, &g), SNOW_ERR_LIMIT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "memory limit"));
    ck_assert_ptr_null(g);
}
END_TEST

START_TEST(a_bad_voxel_size_is_refused)
{
    snow_grid_def def = snow_grid_def_default();
    snow_grid *g = NULL;
    def.voxel_size = -1;
    ck_assert_int_eq(snow_grid_create(&def, &g), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "voxel_size"));
    def.voxel_size = NAN;
    ck_assert_int_eq(snow_grid_create(&def, &g), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_null(g);
}
END_TEST

START_TEST(a_non_finite_origin_is_refused)
{
    snow_grid_def def = snow_grid_def_default();
    snow_grid *g = NULL;
    def.origin[1] = INFINITY;
    ck_assert_int_eq(snow_grid_create(&def, &g), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_null(g);
}
END_TEST

START_TEST(layout_is_z_y_x)
{
    snow_grid *g = test_grid_new(5, 3, 2, 0.02);
    ck_assert_int_eq(snow_grid_voxel_count(g), 30);
    ck_assert_uint_eq(snow_index(g, 1, 0, 0), 1);
    ck_assert_uint_eq(snow_index(g, 0, 1, 0), 5);
    ck_assert_uint_eq(snow_index(g, 0, 0, 1), 15);
    ck_assert_uint_eq(snow_index(g, 4, 2, 1), 29);
    uint8_t *m = snow_grid_material(g);
    for (int i = 0; i < 30; ++i) ck_assert_uint_eq(m[i], SNOW_AIR);
    m[snow_index(g, 4, 2, 1)] = SNOW_SNOW;
    m[0] = SNOW_GROUND;
    int64_t c[4];
    snow_grid_count_materials(g, c);
    ck_assert_int_eq(c[SNOW_AIR], 28);
    ck_assert_int_eq(c[SNOW_SNOW], 1);
    ck_assert_int_eq(c[SNOW_GROUND], 1);
    snow_grid_free(g);
}
END_TEST

START_TEST(optional_arrays)
{
    snow_grid *g = test_grid_new(4, 4, 4, 0.02);
    ck_assert_ptr_null(snow_grid_temperature(g));
    ck_assert_int_eq(snow_grid_add_temperature(g, -20.0f), SNOW_OK);
    float *t = snow_grid_temperature(g);
    ck_assert_float_eq(t[63], -20.0f);
    t[5] = 3.5f;
    ck_assert_int_eq(snow_grid_add_temperature(g, 99.0f), SNOW_OK); /* keeps values */
    ck_assert_ptr_eq(snow_grid_temperature(g), t);
    ck_assert_float_eq(t[5], 3.5f);
    ck_assert_float_eq(t[6], -20.0f);
    ck_assert_int_eq(snow_grid_add_deposit_step(g), SNOW_OK);
    for (int i = 0; i < 64; ++i) ck_assert_uint_eq(snow_grid_deposit_step(g)[i], 0);
    snow_grid_drop_temperature(g);
    ck_assert_ptr_null(snow_grid_temperature(g));
    snow_grid_free(g);
}
END_TEST

START_TEST(validate_names_the_voxel)
{
    snow_grid *g = test_grid_new(4, 3, 2, 0.02);
    ck_assert_int_eq(snow_grid_validate(g), SNOW_OK);
    snow_grid_material(g)[snow_index(g, 2, 1, 1)] = 9;
    ck_assert_int_eq(snow_grid_validate(g), SNOW_ERR_FORMAT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "code 9 at [z=1, y=1, x=2]"));
    snow_grid_material(g)[snow_index(g, 2, 1, 1)] = SNOW_SNOW;
    snow_grid_add_temperature(g, 0.0f);
    snow_grid_temperature(g)[snow_index(g, 3, 0, 0)] = NAN;
    ck_assert_int_eq(snow_grid_validate(g), SNOW_ERR_FORMAT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "/voxels/temperature"));
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "[z=0, y=0, x=3]"));
    snow_grid_free(g);
}
END_TEST

/* The melt's check on all threads names the same voxel as the serial one:
 * the first bad voxel in index order, whichever thread's block finds one. */
START_TEST(validate_on_threads_names_the_first_voxel)
{
    snow_grid *g = test_grid_new(128, 128, 96, 0.02); /* 1.5 M voxels: past the threshold of the parallel pass */
    ck_assert_int_eq(snow_grid_add_temperature(g, -3.0f), SNOW_OK);
    snow_grid_material(g)[snow_index(g, 5, 7, 90)] = 200; /* in the last thread's part */
    snow_grid_temperature(g)[snow_index(g, 100, 9, 50)] = INFINITY;
    const int before = omp_get_max_threads();
    for (int threads = 1; threads <= 4; ++threads) {
        omp_set_num_threads(threads);
        ck_assert_int_eq(grid_validate(g, 1), SNOW_ERR_FORMAT);
        ck_assert_ptr_nonnull(strstr(snow_last_error(), "/voxels/temperature: value inf at [z=50, y=9, x=100]"));
    }
    snow_grid_temperature(g)[snow_index(g, 100, 9, 50)] = 1.0f;
    ck_assert_int_eq(grid_validate(g, 1), SNOW_ERR_FORMAT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "code 200 at [z=90, y=7, x=5]"));
    snow_grid_material(g)[snow_index(g, 5, 7, 90)] = SNOW_AIR;
    ck_assert_int_eq(grid_validate(g, 1), SNOW_OK);
    omp_set_num_threads(before);
    snow_grid_free(g);
}
END_TEST

START_TEST(extra_arrays)
{
    snow_grid *g = test_grid_new(2, 2, 2, 0.02);
    const float pos[6] = {1, 2, 3, 4, 5, 6};
    const int64_t shape[2] = {2, 3};
    ck_assert_int_eq(snow_grid_set_array(g, "flakes/position", SNOW_DTYPE_F32, 2, shape, pos), SNOW_OK);
    snow_dtype dt;
    int ndim;
    int64_t got[4];
    const float *back = snow_grid_array(g, "flakes/position", &dt, &ndim, got);
    ck_assert_ptr_nonnull(back);
    ck_assert_ptr_ne(back, pos);
    ck_assert_int_eq(dt, SNOW_DTYPE_F32);
    ck_assert_int_eq(ndim, 2);
    ck_assert_int_eq(got[0], 2);
    ck_assert_int_eq(got[1], 3);
    ck_assert_mem_eq(back, pos, sizeof pos);
    const int64_t empty[2] = {0, 3};
    ck_assert_int_eq(snow_grid_set_array(g, "flakes/position", SNOW_DTYPE_F32, 2, empty, NULL), SNOW_OK);
    ck_assert_int_eq(snow_grid_array_count(g), 1);
    snow_grid_array(g, "flakes/position", &dt, &ndim, got);
    ck_assert_int_eq(got[0], 0);
    ck_assert_int_eq(snow_grid_set_array(g, "voxels/material", SNOW_DTYPE_U8, 1, shape, pos), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_grid_set_array(g, "noslash", SNOW_DTYPE_U8, 1, shape, pos), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_grid_set_array(g, "a/b/c", SNOW_DTYPE_U8, 1, shape, pos), SNOW_ERR_ARGUMENT);
    snow_grid_drop_array(g, "flakes/position");
    ck_assert_int_eq(snow_grid_array_count(g), 0);
    ck_assert_ptr_null(snow_grid_array(g, "flakes/position", NULL, &ndim, NULL));
    ck_assert_int_eq(ndim, 0);
    snow_grid_free(g);
}
END_TEST

START_TEST(history_entries)
{
    snow_grid *g = test_grid_new(2, 2, 2, 0.02);
    snow_history_entry *e;
    ck_assert_int_eq(snow_grid_history_append(g, "scene", &e), SNOW_OK);
    ck_assert_str_eq(snow_history_name(e), "0_scene");
    ck_assert_int_ge(snow_history_find(e, "libsnow_version"), 0);
    ck_assert_int_ge(snow_history_find(e, "created"), 0);
    ck_assert_int_eq(snow_history_set_int(e, "size", 64), SNOW_OK);
    ck_assert_int_eq(snow_history_set_int(e, "size", 128), SNOW_OK); /* replaces */
    const double wind[3] = {1.5, -2, 0.25};
    ck_assert_int_eq(snow_history_set_doubles(e, "wind", 3, wind), SNOW_OK);
    int k = snow_history_find(e, "size");
    ck_assert_int_eq(snow_history_attr_int(e, k), 128);
    char text[64];
    ck_assert_int_eq(snow_history_attr_format(e, snow_history_find(e, "wind"), text, sizeof text),
                     (int)strlen("1.5,-2,0.25"));
    ck_assert_str_eq(text, "1.5,-2,0.25");
    ck_assert_int_eq(snow_grid_history_append(g, "Bad Stage", &e), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_grid_history_append(g, "melt", &e), SNOW_OK);
    ck_assert_str_eq(snow_history_name(e), "1_melt");
    ck_assert_int_eq(snow_history_set_string(e, "a/b", "x"), SNOW_ERR_ARGUMENT);

    snow_grid *copy;
    ck_assert_int_eq(snow_grid_clone(g, &copy), SNOW_OK);
    ck_assert_int_eq(snow_grid_history_count(copy), 2);
    const snow_history_entry *c0 = snow_grid_history_entry(copy, 0);
    ck_assert_int_eq(snow_history_attr_int(c0, snow_history_find(c0, "size")), 128);
    double back[3];
    ck_assert_int_eq(snow_history_attr_doubles(c0, snow_history_find(c0, "wind"), back, 3), 3);
    ck_assert_mem_eq(back, wind, sizeof wind);
    snow_grid_free(copy);
    snow_grid_free(g);
}
END_TEST

START_TEST(clone_is_deep)
{
    snow_grid *g = test_grid_new(3, 4, 5, 0.02);
    snow_grid_material(g)[7] = SNOW_OBJECT;
    snow_grid_add_temperature(g, 1.0f);
    snow_grid_set_clock(g, 360.0, 4);
    snow_grid *c;
    ck_assert_int_eq(snow_grid_clone(g, &c), SNOW_OK);
    ck_assert_mem_eq(snow_grid_material(c), snow_grid_material(g), 60);
    ck_assert_ptr_ne(snow_grid_material(c), snow_grid_material(g));
    ck_assert_float_eq(snow_grid_temperature(c)[59], 1.0f);
    ck_assert_double_eq(snow_grid_time(c), 360.0);
    ck_assert_int_eq(snow_grid_step(c), 4);
    ck_assert_ptr_null(snow_grid_deposit_step(c));
    snow_grid_material(c)[7] = SNOW_AIR;
    ck_assert_uint_eq(snow_grid_material(g)[7], SNOW_OBJECT);
    ck_assert_int_eq(snow_grid_set_clock(g, NAN, 1), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_grid_set_clock(g, 0, -1), SNOW_ERR_ARGUMENT);
    snow_grid_free(c);
    snow_grid_free(g);
    snow_grid_free(NULL);
}
END_TEST

START_TEST(error_message_is_per_thread)
{
    int mismatches = 0;
#pragma omp parallel num_threads(2) reduction(+ : mismatches)
    {
        char want[32];
        snprintf(want, sizeof want, "thread %d", omp_get_thread_num());
        for (int i = 0; i < 1000; ++i) {
            snow_fail(SNOW_ERR_ARGUMENT, "thread %d", omp_get_thread_num());
            mismatches += strcmp(snow_last_error(), want) != 0;
        }
    }
    ck_assert_int_eq(mismatches, 0);
    snow_clear_error();
    ck_assert_str_eq(snow_last_error(), "");
    ck_assert_str_eq(snow_status_name(SNOW_ERR_FORMAT), "SNOW_ERR_FORMAT");
    /* Pinned numbers. */
    ck_assert_int_eq(SNOW_ERR_ARGUMENT, 1);
    ck_assert_int_eq(SNOW_ERR_IO, 4);
    ck_assert_int_eq(SNOW_ERR_INTERNAL, 9);
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("grid");
    TCase *tc = tcase_create("grid");
    tcase_add_test(tc, def_must_come_from_default);
    tcase_add_test(tc, validate_on_threads_names_the_first_voxel);
    tcase_add_test(tc, a_zero_dimension_is_refused);
    tcase_add_test(tc, a_grid_over_the_memory_limit_is_refused);
    tcase_add_test(tc, a_bad_voxel_size_is_refused);
    tcase_add_test(tc, a_non_finite_origin_is_refused);
    tcase_add_test(tc, layout_is_z_y_x);
    tcase_add_test(tc, optional_arrays);
    tcase_add_test(tc, validate_names_the_voxel);
    tcase_add_test(tc, extra_arrays);
    tcase_add_test(tc, history_entries);
    tcase_add_test(tc, clone_is_deep);
    tcase_add_test(tc, error_message_is_per_thread);
    suite_add_tcase(s, tc);
    return s;
}
