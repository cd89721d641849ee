/* The parameter tables (include/snow/param.h): every def's rows against its
 * default function and its validation, and the text forms every interface
 * shares. A stage joins by one line in `stages` below. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check_suite.h"

/* A def of the stage made by its default function, and its validation. */
typedef struct stage_table {
    const char *name;
    int (*count)(void);
    snow_status (*get)(int, snow_param_info *);
    size_t size;
    void (*make_default)(void *def);
    snow_status (*validate)(const void *def);
} stage_table;

#define STAGE(stage)                                                                                   \
    static void stage##_make(void *def) { *(snow_##stage##_def *)def = snow_##stage##_def_default(); } \
    static snow_status stage##_check(const void *def) { return snow_##stage##_def_validate(def); }
STAGE(melt)
STAGE(sun)
STAGE(render)
STAGE(render_camera)
STAGE(export)
STAGE(flake_model)
STAGE(flake_texel)
STAGE(flake_render)
STAGE(flake_grid)
STAGE(fall)
STAGE(accumulate)
STAGE(scene)
STAGE(mesh)
STAGE(mesh_scene)
STAGE(grid)
STAGE(load)
STAGE(contain)
#undef STAGE
#define ROW(stage) {#stage, snow_##stage##_param_count, snow_##stage##_param, sizeof(snow_##stage##_def), \
                    stage##_make, stage##_check}

static const stage_table stages[] = {
    ROW(melt),
    ROW(sun),
    ROW(render),
    ROW(render_camera),
    ROW(export),
    ROW(flake_model),
    ROW(flake_texel),
    ROW(flake_render),
    ROW(flake_grid),
    ROW(fall),
    ROW(accumulate),
    ROW(scene),
    ROW(mesh),
    ROW(mesh_scene),
    ROW(grid),
    ROW(load),
    ROW(contain),
};
enum { STAGE_COUNT = sizeof stages / sizeof stages[0], DEF_BYTES_MAX = 4096 };

static double *double_at(void *def, const snow_param_info *p) { return (double *)((char *)def + p->offset); }

/* A value of the row's type in `def`: the number v (INT, INT64, CHOICE,
 * DOUBLE, each VEC3 component). */
static void set_number(void *def, const snow_param_info *p, double v)
{
    void *f = (char *)def + p->offset;
    switch (p->type) {
    case SNOW_PARAM_INT: case SNOW_PARAM_CHOICE: *(int *)f = (int)v; break;
    case SNOW_PARAM_INT64: *(int64_t *)f = (int64_t)v; break;
    case SNOW_PARAM_DOUBLE: *(double *)f = v; break;
    case SNOW_PARAM_VEC3: double_at(def, p)[1] = v; break;
    default: break;
    }
}

START_TEST(defaults_lie_inside_their_bounds)
{
    for (int s = 0; s < STAGE_COUNT; ++s) {
        const stage_table *t = &stages[s];
        unsigned char def[DEF_BYTES_MAX];
        ck_assert_uint_le(t->size, sizeof def);
        t->make_default(def);
        ck_assert_msg(t->validate(def) == SNOW_OK, "%s: default def refused: %s", t->name, snow_last_error());
        for (int i = 0; i < t->count(); ++i) {
            snow_param_info p;
            ck_assert_int_eq(t->get(i, &p), SNOW_OK);
            ck_assert_msg(snow_param_check(&p, def, t->name) == SNOW_OK, "%s %s: %s", t->name, p.name,
                          snow_last_error());
        }
    }
}
END_TEST

START_TEST(default_function_writes_the_table_defaults)
{
    for (int s = 0; s < STAGE_COUNT; ++s) {
        const stage_table *t = &stages[s];
        unsigned char def[DEF_BYTES_MAX];
        t->make_default(def);
        for (int i = 0; i < t->count(); ++i) {
            snow_param_info p;
            ck_assert_int_eq(t->get(i, &p), SNOW_OK);
            const void *f = def + p.offset;
            double v = NAN;
            switch (p.type) {
            case SNOW_PARAM_INT: case SNOW_PARAM_CHOICE: v = *(const int *)f; break;
            case SNOW_PARAM_INT64: v = (double)*(const int64_t *)f; break;
            case SNOW_PARAM_SEED: v = (double)*(const uint64_t *)f; break;
            case SNOW_PARAM_DOUBLE: case SNOW_PARAM_VEC3: v = *(const double *)f; break;
            case SNOW_PARAM_BOOL: v = *(const bool *)f; break;
            case SNOW_PARAM_STRING: v = 0; break;
            }
            if (isnan(p.default_value[0])) ck_assert_msg(isnan(v), "%s %s", t->name, p.name);
            else ck_assert_msg(v == p.default_value[0], "%s %s: %g != %g", t->name, p.name, v, p.default_value[0]);
        }
    }
}
END_TEST

START_TEST(validation_refuses_just_outside_every_bound)
{
    for (int s = 0; s < STAGE_COUNT; ++s) {
        const stage_table *t = &stages[s];
        for (int i = 0; i < t->count(); ++i) {
            snow_param_info p;
            ck_assert_int_eq(t->get(i, &p), SNOW_OK);
            if (p.type == SNOW_PARAM_BOOL || p.type == SNOW_PARAM_STRING || p.type == SNOW_PARAM_SEED) continue;
            int integer = p.type != SNOW_PARAM_DOUBLE && p.type != SNOW_PARAM_VEC3;
            const double ends[2] = {p.lower, p.upper};
            for (int side = 0; side < 2; ++side) {
                int open = side ? p.upper_open : p.lower_open;
                double dir = side ? 1.0 : -1.0;
                double outside = open ? ends[side] : integer ? ends[side] + dir : nextafter(ends[side], dir * INFINITY);
                double inside = !open ? ends[side] : integer ? ends[side] - dir : nextafter(ends[side], -dir * INFINITY);
                unsigned char def[DEF_BYTES_MAX];
                t->make_default(def);
                set_number(def, &p, outside);
                ck_assert_msg(t->validate(def) == SNOW_ERR_ARGUMENT, "%s %s = %.17g passed", t->name, p.name, outside);
                ck_assert_msg(strstr(snow_last_error(), p.name) != NULL, "%s: message '%s' does not name %s",
                              t->name, snow_last_error(), p.name);
                ck_assert_int_eq(snow_param_check(&p, def, t->name), SNOW_ERR_ARGUMENT);
                t->make_default(def);
                set_number(def, &p, inside);
                ck_assert_msg(snow_param_check(&p, def, t->name) == SNOW_OK, "%s %s = %.17g refused: %s", t->name,
                              p.name, inside, snow_last_error());
            }
        }
    }
}
END_TEST

START_TEST(nan_passes_only_where_the_table_allows_it)
{
    for (int s = 0; s < STAGE_COUNT; ++s) {
        const stage_table *t = &stages[s];
        for (int i = 0; i < t->count(); ++i) {
            snow_param_info p;
            ck_assert_int_eq(t->get(i, &p), SNOW_OK);
            if (p.type != SNOW_PARAM_DOUBLE && p.type != SNOW_PARAM_VEC3) continue;
            unsigned char def[DEF_BYTES_MAX];
            t->make_default(def);
            set_number(def, &p, NAN);
            ck_assert_int_eq(snow_param_check(&p, def, t->name), p.nan_allowed ? SNOW_OK : SNOW_ERR_ARGUMENT);
            set_number(def, &p, INFINITY);
            ck_assert_int_eq(snow_param_check(&p, def, t->name), SNOW_ERR_ARGUMENT);
        }
    }
}
END_TEST

START_TEST(names_are_unique_and_fields_lie_inside_the_struct)
{
    for (int s = 0; s < STAGE_COUNT; ++s) {
        const stage_table *t = &stages[s];
        snow_param_info p, q;
        for (int i = 0; i < t->count(); ++i) {
            ck_assert_int_eq(t->get(i, &p), SNOW_OK);
            ck_assert_uint_lt(p.offset, t->size);
            ck_assert(p.help != NULL && p.help[0] != '\0');
            for (int j = 0; j < i; ++j) {
                ck_assert_int_eq(t->get(j, &q), SNOW_OK);
                ck_assert_str_ne(p.name, q.name);
            }
        }
        ck_assert_int_eq(t->get(t->count(), &p), SNOW_ERR_ARGUMENT);
        ck_assert_int_eq(t->get(-1, &p), SNOW_ERR_ARGUMENT);
    }
}
END_TEST

START_TEST(value_text_reads_back_to_the_same_value)
{
    /* Every field's default, and 1000 random doubles, through the text form
     * snowtool --help and the docs show and set_text reads. */
    for (int s = 0; s < STAGE_COUNT; ++s) {
        const stage_table *t = &stages[s];
        for (int i = 0; i < t->count(); ++i) {
            snow_param_info p;
            ck_assert_int_eq(t->get(i, &p), SNOW_OK);
            if (p.type == SNOW_PARAM_STRING) continue; /* set_text keeps the text's pointer */
            unsigned char a[DEF_BYTES_MAX], b[DEF_BYTES_MAX];
            t->make_default(a);
            t->make_default(b);
            char text[256];
            snow_param_format_value(&p, a, text, sizeof text);
            memset(b + p.offset, 0x5a, p.type == SNOW_PARAM_VEC3 ? 3 * sizeof(double) : 1);
            ck_assert_msg(snow_param_set_text(&p, b, text) == SNOW_OK, "%s %s '%s': %s", t->name, p.name, text,
                          snow_last_error());
            ck_assert_msg(memcmp(a, b, t->size) == 0 || (p.nan_allowed && isnan(*double_at(b, &p))),
                          "%s %s '%s' read back differently", t->name, p.name, text);
        }
    }
    snow_param_info p;
    ck_assert_int_eq(snow_melt_param(1, &p), SNOW_OK); /* dt, (0, 1e7] */
    ck_assert_str_eq(p.name, "dt");
    snow_melt_def d = snow_melt_def_default();
    unsigned state = 12345;
    for (int k = 0; k < 1000; ++k) {
        state = state * 1103515245u + 12345u;
        double v = ldexp((double)(state >> 8) + 1.0, (int)(state % 40) - 30);
        if (v > 1e7) continue;
        d.dt = v;
        char text[64];
        snow_param_format_value(&p, &d, text, sizeof text);
        d.dt = 0;
        ck_assert_int_eq(snow_param_set_text(&p, &d, text), SNOW_OK);
        ck_assert_msg(d.dt == v, "%s -> %.17g, not %.17g", text, d.dt, v);
    }
}
END_TEST

START_TEST(range_text_says_which_ends_are_open)
{
    char buf[128];
    snow_param_info p;
    ck_assert_int_eq(snow_melt_param(1, &p), SNOW_OK);
    snow_param_format_range(&p, buf, sizeof buf);
    ck_assert_str_eq(buf, "(0, 1e7]");
    for (int i = 0; i < snow_melt_param_count(); ++i) {
        ck_assert_int_eq(snow_melt_param(i, &p), SNOW_OK);
        snow_param_format_range(&p, buf, sizeof buf);
        if (strcmp(p.name, "t_snow_initial") == 0) ck_assert_str_eq(buf, "[-100, 0)");
        if (strcmp(p.name, "steps") == 0) ck_assert_str_eq(buf, "0..10000000");
        if (strcmp(p.name, "sun") == 0) ck_assert_str_eq(buf, "true|false");
        if (strcmp(p.name, "seed") == 0) ck_assert_str_eq(buf, "0..9223372036854775807");
    }
    for (int i = 0; i < snow_sun_param_count(); ++i) {
        ck_assert_int_eq(snow_sun_param(i, &p), SNOW_OK);
        snow_param_format_range(&p, buf, sizeof buf);
        if (strcmp(p.name, "delta_t") == 0) ck_assert_str_eq(buf, "[-8000, 8000] or NaN");
    }
}
END_TEST

START_TEST(set_text_refuses_what_is_not_the_type)
{
    snow_melt_def d = snow_melt_def_default();
    snow_param_info steps, dt, sun, seed;
    ck_assert_int_eq(snow_melt_param(0, &steps), SNOW_OK);
    ck_assert_int_eq(snow_melt_param(1, &dt), SNOW_OK);
    for (int i = 0; i < snow_melt_param_count(); ++i) {
        snow_param_info p;
        snow_melt_param(i, &p);
        if (strcmp(p.name, "sun") == 0) sun = p;
        if (strcmp(p.name, "seed") == 0) seed = p;
    }
    const char *bad_int[] = {"", "1.5", "1e3", "12x", "99999999999", "nan"};
    for (size_t k = 0; k < sizeof bad_int / sizeof bad_int[0]; ++k)
        ck_assert_int_eq(snow_param_set_text(&steps, &d, bad_int[k]), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_param_set_text(&steps, &d, "-1"), SNOW_ERR_ARGUMENT); /* outside 0.. */
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "0..10000000"));
    ck_assert_int_eq(snow_param_set_text(&steps, &d, "12"), SNOW_OK);
    ck_assert_int_eq(d.steps, 12);
    const char *bad_double[] = {"", "x", "1e999", "nan", "inf", "1,2"};
    for (size_t k = 0; k < sizeof bad_double / sizeof bad_double[0]; ++k)
        ck_assert_int_eq(snow_param_set_text(&dt, &d, bad_double[k]), SNOW_ERR_ARGUMENT);
    ck_assert_double_eq(d.dt, 360.0); /* failures leave the value */
    ck_assert_int_eq(snow_param_set_text(&sun, &d, "off"), SNOW_OK);
    ck_assert(!d.sun);
    ck_assert_int_eq(snow_param_set_text(&sun, &d, "2"), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_param_set_text(&seed, &d, "-1"), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_param_set_text(&seed, &d, "9223372036854775808"), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_param_set_text(&seed, &d, "9223372036854775807"), SNOW_OK);
    ck_assert_uint_eq(d.seed, (uint64_t)INT64_MAX);
}
END_TEST

START_TEST(history_records_every_row)
{
    snow_grid *g = test_scene_new("post", 32, 2);
    snow_melt_def d = snow_melt_def_default();
    d.steps = 1;
    d.samples = 4;
    d.t_sun = 17.25;
    ck_assert_int_eq(snow_melt_run(g, &d, NULL), SNOW_OK);
    const snow_history_entry *e = snow_grid_history_entry(g, snow_grid_history_count(g) - 1);
    for (int i = 0; i < snow_melt_param_count(); ++i) {
        snow_param_info p;
        snow_melt_param(i, &p);
        ck_assert_msg(snow_history_find(e, p.name) >= 0, "history lacks %s", p.name);
    }
    double v;
    ck_assert_int_eq(snow_history_attr_doubles(e, snow_history_find(e, "t_sun"), &v, 1), 1);
    ck_assert_double_eq(v, 17.25);
    snow_grid_free(g);
}
END_TEST

START_TEST(presets_are_listed_by_name)
{
    ck_assert_int_eq(snow_melt_preset_count(), 2);
    for (int i = 0; i < snow_melt_preset_count(); ++i) {
        snow_melt_def d = snow_melt_def_default();
        ck_assert_int_eq(snow_melt_preset(&d, snow_melt_preset_name(i)), SNOW_OK);
    }
    ck_assert_ptr_null(snow_melt_preset_name(2));
    ck_assert_ptr_null(snow_melt_preset_name(-1));
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("param");
    TCase *tc = tcase_create("tables");
    tcase_add_test(tc, defaults_lie_inside_their_bounds);
    tcase_add_test(tc, default_function_writes_the_table_defaults);
    tcase_add_test(tc, validation_refuses_just_outside_every_bound);
    tcase_add_test(tc, nan_passes_only_where_the_table_allows_it);
    tcase_add_test(tc, names_are_unique_and_fields_lie_inside_the_struct);
    tcase_add_test(tc, value_text_reads_back_to_the_same_value);
    tcase_add_test(tc, range_text_says_which_ends_are_open);
    tcase_add_test(tc, set_text_refuses_what_is_not_the_type);
    tcase_add_test(tc, history_records_every_row);
    tcase_add_test(tc, presets_are_listed_by_name);
    tcase_set_timeout(tc, 120);
    suite_add_tcase(s, tc);
    return s;
}
