/* Misuse through the C API (issue 18 points 7, 8, 11; issue 17 point 7): a
 * grid broken between calls (a code >= 4, a NaN temperature) is refused by
 * every stage, clone, save, the next melt step and the next fall advance,
 * naming the array and the voxel, never a hang; the vortex advection's
 * block path equals the per-vortex lookup bitwise on 1 and 2 threads; a
 * vortex population too dense to run is refused. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include <omp.h>

#include "check_suite.h"
#include "fall_internal.h"
#include "snow/accumulate.h"
#include "snow/melt.h"
#include "snow/render.h"

static void expect_bad_code(snow_status rc)
{
    ck_assert_int_eq(rc, SNOW_ERR_FORMAT);
    ck_assert_msg(strstr(snow_last_error(), "/voxels/material: code 250 at [z=2, y=3, x=4]") != NULL, "%s",
                  snow_last_error());
}

START_TEST(validate_names_the_first_bad_voxel)
{
    snow_grid *g = test_grid_new(70, 80, 9, 0.02); /* several validation blocks */
    ck_assert_int_eq(snow_grid_validate(g), SNOW_OK);
    ck_assert_int_eq(snow_grid_add_temperature(g, -3.0f), SNOW_OK);
    snow_grid_temperature(g)[snow_index(g, 69, 79, 8)] = INFINITY; /* the very last voxel */
    ck_assert_int_eq(snow_grid_validate(g), SNOW_ERR_FORMAT);
    ck_assert_msg(strstr(snow_last_error(), "/voxels/temperature: value inf at [z=8, y=79, x=69]") != NULL, "%s",
                  snow_last_error());
    snow_grid_material(g)[snow_index(g, 4, 3, 2)] = 250; /* an earlier voxel wins */
    expect_bad_code(snow_grid_validate(g));
    snow_grid_free(g);
}
END_TEST

static snow_grid *broken_scene(void)
{
    snow_grid *g = test_scene_new("post", 16, 3);
    snow_grid_material(g)[snow_index(g, 4, 3, 2)] = 250;
    return g;
}

/* Each stage's entry point on a broken grid, with whatever it made freed:
 * one table, one test, so a new stage is one row. */
static snow_status clone_broken(snow_grid *g)
{
    snow_grid *copy = NULL;
    snow_status rc = snow_grid_clone(g, &copy);
    ck_assert_ptr_null(copy);
    return rc;
}

static snow_status save_broken(snow_grid *g)
{
    const char *path = SNOW_TEST_PATH("misuse_broken.h5");
    unlink(path);
    snow_status rc = snow_grid_save(g, path);
    ck_assert_int_ne(access(path, F_OK), 0);
    return rc;
}

static snow_status accumulate_broken(snow_grid *g)
{
    snow_accumulate_def ad = snow_accumulate_def_default();
    ad.particles = 10;
    snow_accumulate_result ar;
    return snow_accumulate(g, &ad, &ar);
}

static snow_status fall_broken(snow_grid *g)
{
    snow_fall_def fd = snow_fall_def_default();
    snow_fall *sim = NULL;
    snow_status rc = snow_fall_create(g, &fd, &sim);
    snow_fall_free(sim);
    return rc;
}

static snow_status render_broken(snow_grid *g)
{
    snow_render_def rd = snow_render_def_default();
    snow_render_ctx *ctx = NULL;
    snow_status rc = snow_render_prepare(g, &rd, &ctx);
    snow_render_free(ctx);
    return rc;
}

static snow_status melt_broken(snow_grid *g)
{
    snow_melt_def md = snow_melt_def_default();
    snow_melt *m = NULL;
    snow_status rc = snow_melt_create(g, &md, &m);
    snow_melt_free(m);
    return rc;
}

static const struct {
    const char *name;
    snow_status (*run)(snow_grid *g);
} BROKEN_GRID_STAGES[] = {
    {"clone", clone_broken}, {"save", save_broken},     {"accumulate", accumulate_broken},
    {"fall", fall_broken},   {"render", render_broken}, {"melt", melt_broken},
};
enum { BROKEN_GRID_STAGE_COUNT = sizeof BROKEN_GRID_STAGES / sizeof BROKEN_GRID_STAGES[0] };

START_TEST(every_stage_refuses_a_broken_grid)
{
    snow_grid *g = broken_scene();
    snow_status rc = BROKEN_GRID_STAGES[_i].run(g);
    ck_assert_msg(rc == SNOW_ERR_FORMAT, "%s: status %d (%s)", BROKEN_GRID_STAGES[_i].name, (int)rc,
                  snow_last_error());
    expect_bad_code(rc);
    snow_grid_free(g);
}
END_TEST

/* The callback case of issue 18 point 7, as the C API sees it: code 250
 * written between two melt steps used to stall the collapse for ever. */
START_TEST(melt_step_after_a_broken_write_fails_at_once)
{
    snow_grid *g = test_scene_new("post", 16, 3);
    snow_melt_def md = snow_melt_def_default();
    md.steps = 3;
    snow_melt *m = NULL;
    ck_assert_msg(snow_melt_create(g, &md, &m) == SNOW_OK, "%s", snow_last_error());
    ck_assert_int_eq(snow_melt_step(m), SNOW_OK);
    snow_grid_material(g)[snow_index(g, 4, 3, 2)] = 250;
    expect_bad_code(snow_melt_step(m));
    snow_grid_material(g)[snow_index(g, 4, 3, 2)] = SNOW_AIR;
    snow_grid_temperature(g)[7] = NAN;
    ck_assert_int_eq(snow_melt_step(m), SNOW_ERR_FORMAT);
    ck_assert_msg(strstr(snow_last_error(), "/voxels/temperature") != NULL, "%s", snow_last_error());
    snow_melt_free(m);
    snow_grid_free(g);
}
END_TEST

START_TEST(fall_advance_after_a_broken_write_fails)
{
    snow_grid *g = test_scene_new("post", 16, 3);
    snow_fall_def fd = snow_fall_def_default();
    fd.flakes = 20;
    snow_fall *sim = NULL;
    ck_assert_msg(snow_fall_create(g, &fd, &sim) == SNOW_OK, "%s", snow_last_error());
    ck_assert_int_eq(snow_fall_advance(sim, 2), SNOW_OK);
    snow_grid_material(g)[snow_index(g, 4, 3, 2)] = 250;
    expect_bad_code(snow_fall_advance(sim, 1));
    snow_fall_free(sim);
    snow_grid_free(g);
}
END_TEST

static snow_fall *dense_storm(const snow_grid *g, int threads, int plain)
{
    omp_set_num_threads(threads);
    snow_fall_def d = snow_fall_def_default();
    ck_assert_int_eq(snow_fall_def_preset(&d, "storm"), SNOW_OK);
    d.flakes = 64;
    d.vortices = 2400; /* above ADVECT_PARALLEL_VORTICES: the parallel path */
    d.seed = 11;
    snow_fall *sim = NULL;
    ck_assert_msg(snow_fall_create(g, &d, &sim) == SNOW_OK, "%s", snow_last_error());
    sim->field.plain_advection = plain;
    ck_assert_int_eq(snow_fall_advance(sim, 6), SNOW_OK);
    return sim;
}

static void same_vortices(const fall_field *a, const fall_field *b)
{
    ck_assert_int_eq(a->count, b->count);
    size_t n = (size_t)a->count * sizeof(double);
    ck_assert(memcmp(a->cx, b->cx, n) == 0 && memcmp(a->cy, b->cy, n) == 0 && memcmp(a->cz, b->cz, n) == 0);
    ck_assert(memcmp(a->radius, b->radius, n) == 0 && memcmp(a->omega, b->omega, n) == 0);
}

START_TEST(block_advection_equals_the_per_vortex_lookup_bitwise)
{
    snow_grid *g = test_scene_new("lantern", 96, 0); /* 1.92 m: 2400 storm vortices overlap ~330-fold */
    snow_fall *plain = dense_storm(g, 1, 1), *one = dense_storm(g, 1, 0), *two = dense_storm(g, 2, 0);
    ck_assert_int_gt(plain->field.count, 2100); /* most survive six steps: the moves are compared */
    same_vortices(&plain->field, &one->field);
    same_vortices(&plain->field, &two->field);
    size_t n = 3 * (size_t)plain->n * sizeof(double);
    ck_assert(memcmp(plain->out_pos, two->out_pos, n) == 0);
    /* The centres really moved (the comparison is not of untouched births). */
    snow_fall *still = dense_storm(g, 1, 1);
    ck_assert_int_eq(snow_fall_advance(still, 1), SNOW_OK);
    ck_assert(memcmp(still->field.cx, plain->field.cx, (size_t)plain->field.count * sizeof(double)) != 0);
    snow_fall_free(plain);
    snow_fall_free(one);
    snow_fall_free(two);
    snow_fall_free(still);
    omp_set_num_threads(2);
    snow_grid_free(g);
}
END_TEST

START_TEST(a_too_dense_vortex_population_is_refused)
{
    snow_grid *g = test_scene_new("lantern", 32, 0);
    snow_fall_def d = snow_fall_def_default();
    d.flakes = 1;
    d.vortices = SNOW_FALL_OVERLAP_MAX + 1; /* every window covers the 0.64 m box */
    snow_fall *sim = NULL;
    ck_assert_int_eq(snow_fall_create(g, &d, &sim), SNOW_ERR_ARGUMENT);
    ck_assert_msg(strstr(snow_last_error(), "overlap 1001-fold") != NULL, "%s", snow_last_error());
    d.vortices = SNOW_FALL_OVERLAP_MAX;
    ck_assert_msg(snow_fall_create(g, &d, &sim) == SNOW_OK, "%s", snow_last_error());
    snow_fall_free(sim);
    snow_grid_free(g);
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("misuse");
    TCase *tc = tcase_create("misuse");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, validate_names_the_first_bad_voxel);
    tcase_add_loop_test(tc, every_stage_refuses_a_broken_grid, 0, BROKEN_GRID_STAGE_COUNT);
    tcase_add_test(tc, melt_step_after_a_broken_write_fails_at_once);
    tcase_add_test(tc, fall_advance_after_a_broken_write_fails);
    tcase_add_test(tc, block_advection_equals_the_per_vortex_lookup_bitwise);
    tcase_add_test(tc, a_too_dense_vortex_population_is_refused);
    suite_add_tcase(s, tc);
    return s;
}
