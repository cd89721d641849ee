/* Accumulation (SPEC section 4): eqs. 4 and 6, the Sobel force, stickiness
 * timing, mass accounting, no overlap, fast == reference, determinism,
 * appending, parameter validation. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "accumulate_particle.h"
#include "accumulate_world.h"
#include "check_suite.h"
#include "internal.h"

static snow_grid *empty(int nx, int ny, int nz)
{
    snow_grid *g = test_grid_new(nx, ny, nz, snow_grid_def_default().voxel_size);
    ck_assert_int_eq(snow_grid_add_deposit_step(g), SNOW_OK);
    return g;
}

static void set(snow_grid *g, int x, int y, int z, uint8_t m, uint32_t step)
{
    g->material[snow_index(g, x, y, z)] = m;
    g->deposit_step[snow_index(g, x, y, z)] = step;
}

static int64_t count(const snow_grid *g, uint8_t m)
{
    int64_t c[4];
    snow_grid_count_materials(g, c);
    return c[m];
}

static void run(snow_grid *g, const snow_accumulate_def *def, snow_accumulate_result *r)
{
    ck_assert_msg(snow_accumulate(g, def, r) == SNOW_OK, "%s", snow_last_error());
}

/* ---- eqs. 4 and 6 against values worked by hand ---- */

START_TEST(migration_limit_by_hand)
{
    snow_accumulate_def d = snow_accumulate_def_default();
    /* Ka = 30: 0.133 * 30 = 3.99; exponent 0.1 (-5 - Tc). */
    d.tc = -5;
    ck_assert_double_eq_tol(snow_accumulate_migration_limit(&d), 1.0, 1e-15);
    d.tc = -15;
    ck_assert_double_eq_tol(snow_accumulate_migration_limit(&d), 3.99, 1e-13);
    d.tc = -10;
    ck_assert_double_eq_tol(snow_accumulate_migration_limit(&d), 1.997498435543818, 1e-13); /* sqrt(3.99) */
    d.tc = -20;
    ck_assert_double_eq_tol(snow_accumulate_migration_limit(&d), 3.99 * 1.997498435543818, 1e-12);
}
END_TEST

START_TEST(adhesion_time_by_hand)
{
    snow_accumulate_def d = snow_accumulate_def_default();
    d.tc = -20;
    /* Kb = nx = 100: 1e4 * 3^(0.2 (5 - Tg)). */
    d.tg = 5;
    ck_assert_double_eq_tol(snow_accumulate_adhesion_time(&d, 100), 10000.0, 1e-9);
    d.tg = 0;
    ck_assert_double_eq_tol(snow_accumulate_adhesion_time(&d, 100), 30000.0, 1e-8);
    d.tg = -5;
    ck_assert_double_eq_tol(snow_accumulate_adhesion_time(&d, 100), 90000.0, 1e-7);
}
END_TEST

START_TEST(an_explicit_kb_wins_over_nx)
{
    snow_accumulate_def d = snow_accumulate_def_default();
    d.tg = -5;
    d.kb = 20;
    ck_assert_double_eq_tol(snow_accumulate_adhesion_time(&d, 100), 3600.0, 1e-9);
}
END_TEST

START_TEST(defaults_are_the_thesis_constants)
{
    snow_accumulate_def d = snow_accumulate_def_default();
    ck_assert_double_eq(d.ts, -5);
    ck_assert_double_eq(d.td, 5);
    ck_assert_double_eq(d.alpha, 0.1);
    ck_assert_double_eq(d.beta, 0.2);
    ck_assert_double_eq(d.ka, 30);
    ck_assert_double_eq(d.kb, 0);
    ck_assert_double_eq(d.slide_threshold, 0.3);
}
END_TEST

/* ---- the Sobel force ---- */

static void world_for(acc_world *w, snow_grid *g, int reference)
{
    snow_accumulate_def d = snow_accumulate_def_default();
    d.reference = reference;
    acc_world_init(w, g, &d);
    ck_assert_int_eq(acc_world_prepare(w), SNOW_OK);
}

START_TEST(sobel_normal_of_a_flat_floor_is_vertical)
{
    snow_grid *g = empty(8, 8, 8);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) set(g, x, y, 0, SNOW_GROUND, 0);
    acc_world w;
    world_for(&w, g, 1);
    double f[3];
    /* Also at the border: the mirror boundary continues the floor. */
    const int at[3][2] = {{4, 4}, {0, 3}, {7, 7}};
    for (int i = 0; i < 3; ++i) {
        acc_migration_force(&w, at[i][0], at[i][1], 1, f, NULL);
        ck_assert_double_eq(f[0], 0.0); /* normal straight up: no tangential gravity */
        ck_assert_double_eq(f[1], 0.0);
        ck_assert_double_eq_tol(f[2], 0.0, 1e-15);
    }
    acc_world_release(&w);
    snow_grid_free(g);
}
END_TEST

START_TEST(sobel_normal_of_a_45_degree_slope_is_at_45_degrees)
{
    /* Solid where z <= 10 - x: a staircase descending toward +x at 45 degrees. */
    snow_grid *g = empty(12, 6, 12);
    for (int z = 0; z < 12; ++z)
        for (int y = 0; y < 6; ++y)
            for (int x = 0; x < 12; ++x)
                if (z <= 10 - x) set(g, x, y, z, SNOW_OBJECT, 0);
    acc_world w;
    world_for(&w, g, 1);
    double f[3];
    for (int x = 2; x <= 7; ++x) {
        int z = 11 - x; /* the air voxel on the surface */
        acc_migration_force(&w, x, 3, z, f, NULL);
        /* n = (1, 0, 1)/sqrt 2, g_t = g - (g.n) n = (1/2, 0, -1/2): |g_t| = sin 45. */
        ck_assert_double_eq_tol(f[0], 0.5, 1e-12);
        ck_assert_double_eq_tol(f[1], 0.0, 1e-12);
        ck_assert_double_eq_tol(f[2], -0.5, 1e-12);
    }
    acc_world_release(&w);
    snow_grid_free(g);
}
END_TEST

/* The migration force on top of a 6-wide block at column x (y = 8, z = 4). */
static void flat_top_force(int x, double f[3])
{
    snow_grid *g = empty(16, 16, 10);
    for (int z = 0; z < 4; ++z)
        for (int y = 5; y < 11; ++y)
            for (int xx = 5; xx < 11; ++xx) set(g, xx, y, z, SNOW_OBJECT, 0);
    acc_world w;
    world_for(&w, g, 1);
    acc_migration_force(&w, x, 8, 4, f, NULL);
    acc_world_release(&w);
    snow_grid_free(g);
}

START_TEST(edge_of_a_flat_top_slides)
{
    /* The edge column's force is sqrt(0.1) > 0.3, outward. */
    double f[3];
    flat_top_force(10, f);
    ck_assert_double_eq_tol(sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]), sqrt(0.1), 1e-12);
    ck_assert(f[0] > 0.0);
}
END_TEST

START_TEST(inside_of_a_flat_top_does_not_slide)
{
    double f[3];
    flat_top_force(8, f);
    ck_assert_double_eq_tol(sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]), 0.0, 1e-15);
}
END_TEST

START_TEST(a_particle_at_the_foot_of_a_wall_stays_there)
{
    /* Wall x = 0..1 (z = 1..6) on ground z = 0. A particle dropped beside it
     * first touches the wall's top edge (z = 7), drops to the floor, and is
     * not pushed along the level floor by the wall's tilt of the normal. */
    for (int reference = 0; reference <= 1; ++reference) {
        snow_grid *g = empty(10, 3, 10);
        for (int y = 0; y < 3; ++y) {
            for (int x = 0; x < 10; ++x) set(g, x, y, 0, SNOW_GROUND, 0);
            for (int z = 1; z <= 6; ++z) {
                set(g, 0, y, z, SNOW_OBJECT, 0);
                set(g, 1, y, z, SNOW_OBJECT, 0);
            }
        }
        acc_world w;
        world_for(&w, g, reference);
        double f[3];
        acc_migration_force(&w, 2, 1, 1, f, NULL);
        ck_assert(sqrt(f[0] * f[0] + f[2] * f[2]) > 0.3); /* the tilted normal alone would slide it */
        ck_assert_int_eq(acc_particle_from(&w, 1, 2, 1, 9), 1);
        ck_assert_uint_eq(g->material[snow_index(g, 2, 1, 1)], SNOW_SNOW);
        acc_world_release(&w);
        snow_grid_free(g);
    }
}
END_TEST

/* ---- stickiness timing ---- */

/* A wall at x = 0 (object z = 1..7, snow laid at step 10 on top at z = 8);
 * a particle dropped beside it at x = 1 from z = 11. */
static snow_grid *sticky_wall(void)
{
    snow_grid *g = empty(5, 1, 12);
    for (int x = 0; x < 5; ++x) set(g, x, 0, 0, SNOW_GROUND, 0);
    for (int z = 1; z <= 7; ++z) set(g, 0, 0, z, SNOW_OBJECT, 0);
    set(g, 0, 0, 8, SNOW_SNOW, 10);
    return g;
}

/* A particle dropped beside the sticky wall, whose snow was laid A + extra
 * steps before (extra 0: not yet sticky; 1: sticky), for both paths. */
static void sticky_case(int extra)
{
    for (int reference = 0; reference <= 1; ++reference) {
        snow_accumulate_def d = snow_accumulate_def_default();
        d.reference = reference;
        d.kb = 2; /* A = 4 * 3^(0.2 (5 - 0)) = 12 */
        d.catch_factor = 1.0; /* one age for moving and resting particles: the thesis's rule */
        const double A = snow_accumulate_adhesion_time(&d, 5);
        ck_assert_double_eq_tol(A, 12.0, 1e-12);
        {
            snow_grid *g = sticky_wall();
            acc_world w;
            acc_world_init(&w, g, &d);
            ck_assert_int_eq(acc_world_prepare(&w), SNOW_OK);
            int64_t t = 10 + 12 + extra;
            ck_assert_int_eq(acc_touches_older(&w, 1, 0, 9, t, w.adhesion_steps), extra);
            ck_assert_int_eq(acc_touches_older(&w, 1, 0, 8, t, w.adhesion_steps), extra);
            ck_assert_int_eq(acc_touches_older(&w, 2, 0, 8, t, w.adhesion_steps), 0); /* two voxels away */
            acc_particle_from(&w, t, 1, 0, 11);
            if (extra) {
                /* Caught at first contact (z = 9, diagonally above the sticky
                 * voxel), settled down to hang beside it (z = 8), not below it. */
                ck_assert_uint_eq(g->material[snow_index(g, 1, 0, 8)], SNOW_SNOW);
                ck_assert_uint_eq(g->deposit_step[snow_index(g, 1, 0, 8)], (uint32_t)t);
                ck_assert_uint_eq(g->material[snow_index(g, 1, 0, 9)], SNOW_AIR);
            } else {
                /* Not held: it dropped to the ground and slid away from the wall. */
                for (int z = 2; z < 12; ++z)
                    ck_assert_uint_eq(g->material[snow_index(g, 1, 0, z)], SNOW_AIR);
            }
            acc_world_release(&w);
            snow_grid_free(g);
        }
    }
}

START_TEST(snow_laid_A_steps_ago_is_not_sticky)
{
    sticky_case(0);
}
END_TEST

START_TEST(snow_laid_A_plus_1_steps_ago_is_sticky)
{
    sticky_case(1);
}
END_TEST

/* The default catch_factor 2: the falling particle beside the wall still has
 * all its moves, so snow older than A (but not 2A) lets it pass; snow older
 * than 2A catches it (docs/accumulate.md, the Tc cut-off). */
START_TEST(a_moving_particle_is_caught_only_by_snow_older_than_catch_factor_A)
{
    for (int reference = 0; reference <= 1; ++reference) {
        snow_accumulate_def d = snow_accumulate_def_default();
        d.reference = reference;
        d.kb = 2; /* A = 12 */
        ck_assert_double_eq(d.catch_factor, 2.0);
        static const int ages[3] = {13, 24, 25}; /* A + 1: passes; 2A: passes; 2A + 1: caught */
        for (int k = 0; k < 3; ++k) {
            snow_grid *g = sticky_wall();
            acc_world w;
            acc_world_init(&w, g, &d);
            ck_assert_int_eq(acc_world_prepare(&w), SNOW_OK);
            ck_assert_double_eq_tol(w.catch_time, 24.0, 1e-12);
            ck_assert_int_eq(w.catch_steps, 24);
            ck_assert_int_eq(w.adhesion_steps, 12);
            int64_t t = 10 + ages[k];
            acc_particle_from(&w, t, 1, 0, 11);
            int caught = ages[k] > 24;
            ck_assert_uint_eq(g->material[snow_index(g, 1, 0, 8)], caught ? SNOW_SNOW : SNOW_AIR);
            for (int z = 2; z < 12; ++z)
                if (z != 8) ck_assert_uint_eq(g->material[snow_index(g, 1, 0, z)], SNOW_AIR);
            acc_world_release(&w);
            snow_grid_free(g);
        }
    }
}
END_TEST

/* ---- whole runs ---- */

/* Whole runs shared by the tests of their properties: each is made by the
 * first test that needs it and freed by the test case's teardown. */
static struct {
    snow_grid *g, *before;          /* 6000 particles on the 40^3 lantern, and the grid before */
    snow_accumulate_def d;
    snow_accumulate_result r;
    snow_grid *threads[3];          /* post 32^3: 1 thread, 2 threads, 2 threads with another seed */
    snow_grid *once, *twice;        /* post 32^3: one run of 6000, two of 3000 */
    snow_accumulate_result r1, r2;  /* the two runs of 3000 */
    int64_t snow1;                  /* snow voxels after the first of them */
} runs;

static void free_runs(void)
{
    snow_grid_free(runs.g);
    snow_grid_free(runs.before);
    for (int k = 0; k < 3; ++k) snow_grid_free(runs.threads[k]);
    snow_grid_free(runs.once);
    snow_grid_free(runs.twice);
    memset(&runs, 0, sizeof runs);
}

static void lantern_run(void)
{
    if (runs.g != NULL) return;
    runs.g = test_scene_new("lantern", 40, 1);
    ck_assert_int_eq(snow_grid_clone(runs.g, &runs.before), SNOW_OK);
    runs.d = snow_accumulate_def_default();
    runs.d.particles = 6000;
    runs.d.tg = 5;
    run(runs.g, &runs.d, &runs.r);
}

START_TEST(every_particle_is_deposited_or_lost)
{
    lantern_run();
    ck_assert_int_eq(runs.r.deposited + runs.r.lost, runs.d.particles);
    ck_assert_int_gt(runs.r.deposited, runs.d.particles / 2);
}
END_TEST

START_TEST(each_deposited_particle_is_one_new_snow_voxel)
{
    lantern_run();
    const snow_grid *g = runs.g, *before = runs.before;
    ck_assert_int_eq(count(g, SNOW_SNOW) - count(before, SNOW_SNOW), runs.r.deposited);
    int64_t fresh = 0;
    for (int64_t i = 0; i < g->count; ++i)
        if (before->material[i] == SNOW_AIR && g->material[i] == SNOW_SNOW) {
            ++fresh;
            ck_assert(g->deposit_step[i] >= 1 && g->deposit_step[i] <= (uint32_t)runs.d.particles);
        }
    ck_assert_int_eq(fresh, runs.r.deposited);
}
END_TEST

START_TEST(snow_lands_only_in_air)
{
    lantern_run();
    /* Solid voxels never change; snow only lands in air. */
    for (int64_t i = 0; i < runs.g->count; ++i)
        if (runs.before->material[i] != SNOW_AIR) ck_assert_uint_eq(runs.g->material[i], runs.before->material[i]);
}
END_TEST

START_TEST(the_grid_step_advances_by_the_particles)
{
    lantern_run();
    ck_assert_int_eq(snow_grid_step(runs.g), runs.d.particles);
}
END_TEST

START_TEST(the_history_entry_records_the_counts)
{
    lantern_run();
    const snow_history_entry *e = snow_grid_history_entry(runs.g, snow_grid_history_count(runs.g) - 1);
    ck_assert_str_eq(snow_history_attr_string(e, snow_history_find(e, "stage")), "accumulate");
    ck_assert_int_eq(snow_history_attr_int(e, snow_history_find(e, "particles_deposited")), runs.r.deposited);
    ck_assert_int_eq(snow_history_attr_int(e, snow_history_find(e, "particles_lost")), runs.r.lost);
    ck_assert_int_ge(snow_history_find(e, "wall_time_s"), 0);
    ck_assert_int_ge(snow_history_find(e, "seed"), 0);
}
END_TEST

static void assert_same_grid(const snow_grid *a, const snow_grid *b, const char *what)
{
    ck_assert_msg(memcmp(a->material, b->material, (size_t)a->count) == 0, "%s: materials differ", what);
    ck_assert_msg(memcmp(a->deposit_step, b->deposit_step, (size_t)a->count * sizeof(uint32_t)) == 0,
                  "%s: deposit steps differ", what);
}

START_TEST(fast_path_equals_reference_on_several_scenes)
{
    const struct {
        const char *scene;
        int size, depth;
        double tc, tg, wind[3];
    } cases[] = {
        {"post", 40, 0, -10, 5, {0, 0, 0}},
        {"post", 40, 0, -20, -5, {0, 0, 0}},
        {"lantern", 40, 2, -5, 0, {0, 0, 0}},
        {"cylinder", 32, 0, -15, 5, {0.6, -0.3, 0}},
        {"post", 32, 1, -10, 5, {-1.5, 0.4, -0.2}},
        {"ground", 24, 0, -20, 5, {0, 0, 0}},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        snow_grid *fast = test_scene_new(cases[i].scene, cases[i].size, cases[i].depth), *ref;
        ck_assert_int_eq(snow_grid_clone(fast, &ref), SNOW_OK);
        snow_accumulate_def d = snow_accumulate_def_default();
        d.particles = 5000;
        d.tc = cases[i].tc;
        d.tg = cases[i].tg;
        d.kb = 12; /* A of a few hundred steps: stickiness matters within the run */
        memcpy(d.wind, cases[i].wind, sizeof d.wind);
        d.seed = 7 + i;
        snow_accumulate_result rf, rr;
        run(fast, &d, &rf);
        d.reference = 1;
        run(ref, &d, &rr);
        char what[64];
        snprintf(what, sizeof what, "case %zu (%s)", i, cases[i].scene);
        assert_same_grid(fast, ref, what);
        ck_assert_int_eq(rf.deposited, rr.deposited);
        ck_assert_int_eq(rf.lost, rr.lost);
        ck_assert_int_gt(rf.deposited, 0);
        snow_grid_free(fast);
        snow_grid_free(ref);
    }
}
END_TEST

static void thread_runs(void)
{
    if (runs.threads[0] != NULL) return;
    const int threads[3] = {1, 2, 2};
    for (int k = 0; k < 3; ++k) {
        omp_set_num_threads(threads[k]);
        runs.threads[k] = test_scene_new("post", 32, 0);
        snow_accumulate_def d = snow_accumulate_def_default();
        d.particles = 4000;
        d.tg = 5;
        d.kb = 10;
        d.seed = k < 2 ? 42 : 43;
        run(runs.threads[k], &d, NULL);
    }
    omp_set_num_threads(2);
}

START_TEST(same_grid_for_any_thread_count)
{
    thread_runs();
    assert_same_grid(runs.threads[0], runs.threads[1], "1 vs 2 threads");
}
END_TEST

START_TEST(another_seed_gives_another_grid)
{
    thread_runs();
    ck_assert_msg(memcmp(runs.threads[0]->material, runs.threads[2]->material, (size_t)runs.threads[0]->count) != 0,
                  "another seed should give another grid");
}
END_TEST

static void appended_runs(void)
{
    if (runs.once != NULL) return;
    runs.once = test_scene_new("post", 32, 0);
    runs.twice = test_scene_new("post", 32, 0);
    snow_accumulate_def d = snow_accumulate_def_default();
    d.particles = 3000;
    run(runs.twice, &d, &runs.r1);
    runs.snow1 = count(runs.twice, SNOW_SNOW);
    run(runs.twice, &d, &runs.r2);
    d.particles = 6000;
    run(runs.once, &d, NULL);
}

START_TEST(a_second_run_continues_the_steps)
{
    appended_runs();
    ck_assert_int_eq(runs.r2.first_step, runs.r1.last_step + 1);
    ck_assert_int_eq(snow_grid_step(runs.twice), 6000);
}
END_TEST

START_TEST(a_second_run_adds_its_snow_to_the_first)
{
    appended_runs();
    ck_assert_int_eq(count(runs.twice, SNOW_SNOW), runs.snow1 + runs.r2.deposited);
}
END_TEST

START_TEST(a_second_run_appends_a_history_entry)
{
    appended_runs();
    ck_assert_int_eq(snow_grid_history_count(runs.twice), 3); /* scene + two runs */
}
END_TEST

START_TEST(two_runs_give_the_grid_of_one_run_of_their_sum)
{
    /* Two runs of 3000 are one run of 6000: the steps key the random numbers. */
    appended_runs();
    assert_same_grid(runs.once, runs.twice, "3000 + 3000 vs 6000");
}
END_TEST

static int stop_at_half(void *user, const char *stage, int64_t done, int64_t total)
{
    (void)stage;
    *(int *)user += 1;
    return done * 2 >= total;
}

/* 1000 particles on a 24^3 post with a progress callback that stops the
 * run at half: the status, the callback's calls and the result. */
static snow_status interrupted_run(int *calls, snow_accumulate_result *r, snow_grid **out)
{
    snow_grid *g = test_scene_new("post", 24, 0);
    snow_accumulate_def d = snow_accumulate_def_default();
    d.particles = 1000;
    *calls = 0;
    d.progress.fn = stop_at_half;
    d.progress.user = calls;
    snow_status rc = snow_accumulate(g, &d, r);
    *out = g;
    return rc;
}

START_TEST(progress_is_reported)
{
    int calls;
    snow_accumulate_result r;
    snow_grid *g;
    interrupted_run(&calls, &r, &g);
    ck_assert_int_gt(calls, 1);
    snow_grid_free(g);
}
END_TEST

START_TEST(progress_can_interrupt_the_run)
{
    int calls;
    snow_accumulate_result r;
    snow_grid *g;
    ck_assert_int_eq(interrupted_run(&calls, &r, &g), SNOW_ERR_STATE);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "interrupted"));
    snow_grid_free(g);
}
END_TEST

START_TEST(an_interrupted_run_keeps_the_particles_it_ran)
{
    int calls;
    snow_accumulate_result r;
    snow_grid *g;
    interrupted_run(&calls, &r, &g);
    ck_assert_int_eq(r.deposited + r.lost, 500);
    ck_assert_int_eq(snow_grid_step(g), 500);
    snow_grid_free(g);
}
END_TEST

START_TEST(bad_parameters_are_refused_with_their_name)
{
    snow_grid *g = test_scene_new("post", 16, 0);
    snow_accumulate_def d = snow_accumulate_def_default();
    const struct {
        const char *name;
        double *field;
        double bad;
    } cases[] = {
        {"tc", &d.tc, 150}, {"tg", &d.tg, NAN}, {"ts", &d.ts, -1e3}, {"td", &d.td, INFINITY},
        {"alpha", &d.alpha, 11}, {"beta", &d.beta, -11}, {"ka", &d.ka, 0.5}, {"kb", &d.kb, 0.5},
        {"slide_threshold", &d.slide_threshold, -0.1}, {"wind[2]", &d.wind[2], 1.0},
        {"wind = 11,0,0", &d.wind[0], 11}, {"catch_factor", &d.catch_factor, 0.5}, {"catch_factor", &d.catch_factor, 101},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        d = snow_accumulate_def_default();
        double *field = (double *)((char *)&d + ((char *)cases[i].field - (char *)&d));
        *field = cases[i].bad;
        ck_assert_int_eq(snow_accumulate(g, &d, NULL), SNOW_ERR_ARGUMENT);
        ck_assert_msg(strstr(snow_last_error(), cases[i].name) != NULL, "%s: %s", cases[i].name, snow_last_error());
    }
    d = snow_accumulate_def_default();
    d.particles = -1;
    ck_assert_int_eq(snow_accumulate(g, &d, NULL), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "particles"));
    const struct {
        const char *name;
        int *field;
        int bad;
    } ints[] = {{"shelter_length", &d.shelter_length, -1}, {"shelter_length", &d.shelter_length, 1025},
                {"landing_fall", &d.landing_fall, -1}, {"landing_fall", &d.landing_fall, 65537}};
    for (size_t i = 0; i < sizeof ints / sizeof ints[0]; ++i) {
        d = snow_accumulate_def_default();
        int *field = (int *)((char *)&d + ((char *)ints[i].field - (char *)&d));
        *field = ints[i].bad;
        ck_assert_int_eq(snow_accumulate(g, &d, NULL), SNOW_ERR_ARGUMENT);
        ck_assert_msg(strstr(snow_last_error(), ints[i].name) != NULL, "%s: %s", ints[i].name, snow_last_error());
    }
    d = snow_accumulate_def_default();
    d.tc = -100;
    d.alpha = 10; /* D = 3.99^950 overflows */
    ck_assert_int_eq(snow_accumulate(g, &d, NULL), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "D ="));
    d = snow_accumulate_def_default();
    ck_assert_int_eq(snow_grid_set_clock(g, 0.0, (int64_t)UINT32_MAX - 10), SNOW_OK);
    ck_assert_int_eq(snow_accumulate(g, &d, NULL), SNOW_ERR_LIMIT);
    snow_accumulate_def raw;
    memset(&raw, 0, sizeof raw);
    ck_assert_int_eq(snow_accumulate(g, &raw, NULL), SNOW_ERR_DEF);
    ck_assert_int_eq(count(g, SNOW_SNOW), 0); /* nothing was touched */
    ck_assert_int_eq(snow_grid_history_count(g), 1);
    snow_grid_free(g);
}
END_TEST

START_TEST(a_full_grid_loses_particles_instead_of_overlapping)
{
    snow_grid *g = empty(6, 6, 6);
    for (int64_t i = 0; i < g->count; ++i) g->material[i] = SNOW_GROUND;
    snow_accumulate_def d = snow_accumulate_def_default();
    d.particles = 50;
    snow_accumulate_result r;
    run(g, &d, &r);
    ck_assert_int_eq(r.lost, 50);
    ck_assert_int_eq(count(g, SNOW_SNOW), 0);
    snow_grid_free(g);
}
END_TEST

/* Snow up to the last voxel: every border and corner deposit (the fast
 * path's row words reach one voxel past the grid's end; under ASan this
 * shows they stay in their padding) gives the reference's grid. */
START_TEST(filling_a_grid_to_its_last_voxel_matches_the_reference)
{
    snow_grid *fast = empty(6, 5, 7), *ref;
    for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 6; ++x) set(fast, x, y, 0, SNOW_GROUND, 0);
    ck_assert_int_eq(snow_grid_clone(fast, &ref), SNOW_OK);
    snow_accumulate_def d = snow_accumulate_def_default();
    d.particles = 3000;
    d.kb = 3; /* A = 27 steps: sticky snow within the run */
    snow_accumulate_result rf, rr;
    run(fast, &d, &rf);
    d.reference = 1;
    run(ref, &d, &rr);
    assert_same_grid(fast, ref, "full grid");
    ck_assert_int_eq(count(fast, SNOW_SNOW), 6 * 5 * 6);
    ck_assert_int_eq(rf.deposited, 6 * 5 * 6);
    ck_assert_int_eq(rf.lost, rr.lost);
    snow_grid_free(fast);
    snow_grid_free(ref);
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("accumulate");
    TCase *c = tcase_create("accumulate");
    tcase_set_timeout(c, 120);
    tcase_add_unchecked_fixture(c, NULL, free_runs);
    tcase_add_test(c, migration_limit_by_hand);
    tcase_add_test(c, adhesion_time_by_hand);
    tcase_add_test(c, an_explicit_kb_wins_over_nx);
    tcase_add_test(c, defaults_are_the_thesis_constants);
    tcase_add_test(c, sobel_normal_of_a_flat_floor_is_vertical);
    tcase_add_test(c, sobel_normal_of_a_45_degree_slope_is_at_45_degrees);
    tcase_add_test(c, edge_of_a_flat_top_slides);
    tcase_add_test(c, inside_of_a_flat_top_does_not_slide);
    tcase_add_test(c, a_particle_at_the_foot_of_a_wall_stays_there);
    tcase_add_test(c, snow_laid_A_steps_ago_is_not_sticky);
    tcase_add_test(c, snow_laid_A_plus_1_steps_ago_is_sticky);
    tcase_add_test(c, a_moving_particle_is_caught_only_by_snow_older_than_catch_factor_A);
    tcase_add_test(c, every_particle_is_deposited_or_lost);
    tcase_add_test(c, each_deposited_particle_is_one_new_snow_voxel);
    tcase_add_test(c, snow_lands_only_in_air);
    tcase_add_test(c, the_grid_step_advances_by_the_particles);
    tcase_add_test(c, the_history_entry_records_the_counts);
    tcase_add_test(c, fast_path_equals_reference_on_several_scenes);
    tcase_add_test(c, same_grid_for_any_thread_count);
    tcase_add_test(c, another_seed_gives_another_grid);
    tcase_add_test(c, a_second_run_continues_the_steps);
    tcase_add_test(c, a_second_run_adds_its_snow_to_the_first);
    tcase_add_test(c, a_second_run_appends_a_history_entry);
    tcase_add_test(c, two_runs_give_the_grid_of_one_run_of_their_sum);
    tcase_add_test(c, progress_is_reported);
    tcase_add_test(c, progress_can_interrupt_the_run);
    tcase_add_test(c, an_interrupted_run_keeps_the_particles_it_ran);
    tcase_add_test(c, bad_parameters_are_refused_with_their_name);
    tcase_add_test(c, a_full_grid_loses_particles_instead_of_overlapping);
    tcase_add_test(c, filling_a_grid_to_its_last_voxel_matches_the_reference);
    suite_add_tcase(s, c);
    return s;
}
