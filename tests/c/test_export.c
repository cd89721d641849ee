/* The exporters (docs/export.md): the mesher's second-order convergence to
 * a sphere, a closed and consistently wound surface, the snow mesh meeting
 * walls at their faces, the height map conserving the snow, determinism
 * across thread counts, formats by extension, and atomic, clear failures. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check_suite.h"
#include "export_internal.h"

static const double PI = 3.14159265358979323846;

static int cmp_edge(const void *a, const void *b)
{
    const int64_t *x = a, *y = b;
    return (x[0] > y[0]) - (x[0] < y[0]) ? (x[0] > y[0]) - (x[0] < y[0]) : (x[1] > y[1]) - (x[1] < y[1]);
}

/* Every directed edge once and its reverse once: closed and consistently
 * wound (each undirected edge in exactly two triangles, opposite ways). */
static int closed_and_oriented(const snow_export_mesh *m)
{
    size_t n = (size_t)m->triangle_count * 3;
    int64_t *e = malloc(n * 2 * sizeof(int64_t));
    ck_assert_ptr_nonnull(e);
    for (int64_t t = 0; t < m->triangle_count; ++t)
        for (int q = 0; q < 3; ++q) {
            e[2 * (3 * t + q)] = m->triangles[3 * t + q];
            e[2 * (3 * t + q) + 1] = m->triangles[3 * t + (q + 1) % 3];
        }
    qsort(e, n, 2 * sizeof(int64_t), cmp_edge);
    int ok = n > 0;
    for (size_t i = 0; i < n && ok; ++i) {
        if (i + 1 < n && e[2 * i] == e[2 * i + 2] && e[2 * i + 1] == e[2 * i + 3]) ok = 0; /* twice the same way */
        int64_t rev[2] = {e[2 * i + 1], e[2 * i]};
        if (bsearch(rev, e, n, 2 * sizeof(int64_t), cmp_edge) == NULL) ok = 0; /* no partner */
    }
    free(e);
    return ok;
}

/* Relative volume error of the mesher on the field 0.5 + (R - r): its 0.5
 * level set is the sphere of radius R voxels. */
static double sphere_error(double radius)
{
    int n = (int)ceil(2 * radius) + 6;
    snow_grid *g = test_grid_new(n, n, n, 1.0);
    float *f = malloc((size_t)n * n * n * sizeof(float));
    ck_assert_ptr_nonnull(f);
    double c = 0.5 * n + 0.123; /* off the lattice */
    for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x) {
                double dx = x + 0.5 - c, dy = y + 0.5 - c, dz = z + 0.5 - c;
                f[snow_index(g, x, y, z)] = (float)(0.5 + radius - sqrt(dx * dx + dy * dy + dz * dz));
            }
    snow_export_mesh m;
    ck_assert_int_eq(export_level_set(g, f, 0.5, 0, NULL, NULL, &m), SNOW_OK);
    ck_assert(closed_and_oriented(&m));
    double err = snow_export_mesh_volume(&m) / (4.0 / 3.0 * PI * radius * radius * radius) - 1.0;
    snow_export_mesh_free(&m);
    free(f);
    snow_grid_free(g);
    return err;
}

START_TEST(mesher_converges_at_second_order_to_a_sphere)
{
    double e4 = sphere_error(4.0), e8 = sphere_error(8.0), e16 = sphere_error(16.0);
    /* Linear interpolation of a smooth surface: volume error O(h^2); the
     * inscribed triangles make it a deficit. */
    ck_assert(e4 < 0 && e8 < 0 && e16 < 0);
    double p1 = log2(e4 / e8), p2 = log2(e8 / e16);
    ck_assert_msg(p1 > 1.8 && p2 > 1.8, "observed orders %g %g (errors %g %g %g)", p1, p2, e4, e8, e16);
    ck_assert(fabs(e16) < 2e-3);
}
END_TEST

/* Ground (2 layers), a 6 x 6 x 6 block, a 4-voxel cover on both. */
static snow_grid *covered_block(void)
{
    snow_grid *g = test_grid_new(24, 20, 18, 0.1);
    for (int z = 0; z < 18; ++z)
        for (int y = 0; y < 20; ++y)
            for (int x = 0; x < 24; ++x) {
                uint8_t m = SNOW_AIR;
                if (z < 2) m = SNOW_GROUND;
                else if (z < 8 && x >= 9 && x < 15 && y >= 7 && y < 13) m = SNOW_OBJECT;
                else if (z < 6 || (z < 12 && x >= 9 && x < 15 && y >= 7 && y < 13)) m = SNOW_SNOW;
                g->material[snow_index(g, x, y, z)] = m;
            }
    return g;
}

/* The snow mesh of covered_block() with the default def; *g is the grid. */
static void covered_mesh(snow_grid **g, snow_export_mesh *m)
{
    *g = covered_block();
    snow_export_def d = snow_export_def_default();
    ck_assert_int_eq(snow_export_snow_mesh(*g, &d, m), SNOW_OK);
}

START_TEST(the_snow_mesh_is_closed)
{
    snow_grid *g;
    snow_export_mesh m;
    covered_mesh(&g, &m);
    ck_assert(closed_and_oriented(&m));
    snow_export_mesh_free(&m);
    ck_assert_int_eq(m.triangle_count, 0);
    snow_grid_free(g);
}
END_TEST

START_TEST(the_snow_mesh_holds_the_snow_volume)
{
    snow_grid *g;
    snow_export_mesh m;
    covered_mesh(&g, &m);
    int64_t counts[4];
    snow_grid_count_materials(g, counts);
    double voxels = (double)counts[SNOW_SNOW] * 1e-3;
    double v = snow_export_mesh_volume(&m);
    /* Inside the snow voxels' volume, short of it only by the rounded free edges. */
    ck_assert_msg(v < voxels && v > 0.96 * voxels, "mesh %g voxels %g", v, voxels);
    snow_export_mesh_free(&m);
    snow_grid_free(g);
}
END_TEST

START_TEST(the_snow_mesh_meets_the_walls)
{
    snow_grid *g;
    snow_export_mesh m;
    covered_mesh(&g, &m);
    /* The snow lies on the ground's face (z = 0.2 m) and is cut square at the box. */
    float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
    for (int64_t i = 0; i < m.vertex_count; ++i)
        for (int c = 0; c < 3; ++c) {
            lo[c] = fminf(lo[c], m.vertices[3 * i + c]);
            hi[c] = fmaxf(hi[c], m.vertices[3 * i + c]);
        }
    ck_assert(fabsf(lo[2] - 0.2f) < 1e-6f && fabsf(lo[0]) < 1e-6f && fabsf(hi[0] - 2.4f) < 1e-6f);
    ck_assert(fabsf(hi[1] - 2.0f) < 1e-6f && hi[2] < 1.2f && hi[2] > 1.1f);
    snow_export_mesh_free(&m);
    snow_grid_free(g);
}
END_TEST

START_TEST(the_snow_mesh_normals_are_unit)
{
    snow_grid *g;
    snow_export_mesh m;
    covered_mesh(&g, &m);
    for (int64_t i = 0; i < m.vertex_count; ++i) {
        const float *n = &m.normals[3 * i];
        ck_assert(fabs(sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) - 1.0) < 1e-5);
    }
    snow_export_mesh_free(&m);
    snow_grid_free(g);
}
END_TEST

START_TEST(same_mesh_for_any_thread_count)
{
    snow_grid *g = covered_block();
    snow_export_def d1 = snow_export_def_default(), d2 = d1;
    d1.threads = 1;
    d2.threads = 2;
    snow_export_mesh a, b;
    ck_assert_int_eq(snow_export_snow_mesh(g, &d1, &a), SNOW_OK);
    ck_assert_int_eq(snow_export_snow_mesh(g, &d2, &b), SNOW_OK);
    ck_assert_int_eq(a.vertex_count, b.vertex_count);
    ck_assert_int_eq(a.triangle_count, b.triangle_count);
    ck_assert(memcmp(a.vertices, b.vertices, (size_t)a.vertex_count * 12) == 0);
    ck_assert(memcmp(a.normals, b.normals, (size_t)a.vertex_count * 12) == 0);
    ck_assert(memcmp(a.triangles, b.triangles, (size_t)a.triangle_count * 12) == 0);
    snow_export_mesh_free(&a);
    snow_export_mesh_free(&b);
    snow_grid_free(g);
}
END_TEST

START_TEST(same_height_map_for_any_thread_count)
{
    snow_grid *g = covered_block();
    snow_export_def d1 = snow_export_def_default(), d2 = d1;
    d1.threads = 1;
    d2.threads = 2;
    float h1[24 * 20], h2[24 * 20];
    ck_assert_int_eq(snow_height_map(g, &d1, h1), SNOW_OK);
    ck_assert_int_eq(snow_height_map(g, &d2, h2), SNOW_OK);
    ck_assert(memcmp(h1, h2, sizeof h1) == 0);
    snow_grid_free(g);
}
END_TEST

START_TEST(the_height_map_holds_the_snow_volume)
{
    /* The blur moves snow sideways, never makes or loses it. */
    snow_grid *g = covered_block();
    snow_export_def d = snow_export_def_default();
    float h1[24 * 20];
    ck_assert_int_eq(snow_height_map(g, &d, h1), SNOW_OK);
    double sum = 0.0;
    for (int i = 0; i < 24 * 20; ++i) sum += h1[i];
    int64_t counts[4];
    snow_grid_count_materials(g, counts);
    ck_assert(fabs(sum * 0.01 - (double)counts[SNOW_SNOW] * 1e-3) < 1e-6 * sum);
    ck_assert(fabs(h1[0] - 0.4) < 1e-6); /* a corner column: 4 voxels of 0.1 m */
    snow_grid_free(g);
}
END_TEST

START_TEST(the_format_comes_from_the_extension)
{
    ck_assert_int_eq(snow_export_format_of("a/b.PLY"), SNOW_EXPORT_PLY);
    ck_assert_int_eq(snow_export_format_of("b.glb"), SNOW_EXPORT_GLB);
    ck_assert_int_eq(snow_export_format_of("b.tiff"), SNOW_EXPORT_HEIGHT_TIFF);
    ck_assert_int_eq(snow_export_format_of("b.h5"), SNOW_EXPORT_AUTO);
    ck_assert_int_eq(snow_export_format_of(".ply"), SNOW_EXPORT_AUTO);
}
END_TEST

START_TEST(a_failed_export_names_the_problem_writing_nothing)
{
    snow_grid *g = covered_block();
    snow_export_def d = snow_export_def_default();
    ck_assert_int_eq(snow_export(g, SNOW_TEST_PATH("x.h5"), &d, NULL), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), ".ply"));
    ck_assert_int_eq(snow_export(g, "no_such_folder/x.ply", &d, NULL), SNOW_ERR_IO);
    d.faces = 2;
    ck_assert_int_eq(snow_export(g, SNOW_TEST_PATH("x.ply"), &d, NULL), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "faces"));
    d = snow_export_def_default();
    d.smoothing = -1;
    ck_assert_int_eq(snow_export(g, SNOW_TEST_PATH("x.ply"), &d, NULL), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "smoothing"));
    snow_export_def raw;
    memset(&raw, 0, sizeof raw);
    ck_assert_int_eq(snow_export(g, SNOW_TEST_PATH("x.ply"), &raw, NULL), SNOW_ERR_DEF);
    ck_assert_int_ne(access(SNOW_TEST_PATH("x.ply"), F_OK), 0);
    snow_grid_free(g);
}
END_TEST

START_TEST(a_written_file_replaces_the_old_one_whole)
{
    snow_grid *g = covered_block();
    FILE *f = fopen(SNOW_TEST_PATH("x.stl"), "wb");
    ck_assert_ptr_nonnull(f);
    fputs("old", f);
    fclose(f);
    snow_export_def d = snow_export_def_default();
    ck_assert_int_eq(snow_export(g, SNOW_TEST_PATH("x.stl"), &d, NULL), SNOW_OK);
    snow_export_mesh m;
    ck_assert_int_eq(snow_export_snow_mesh(g, &d, &m), SNOW_OK);
    f = fopen(SNOW_TEST_PATH("x.stl"), "rb");
    ck_assert_ptr_nonnull(f);
    fseek(f, 0, SEEK_END);
    ck_assert_int_eq(ftell(f), 84 + 50 * m.triangle_count);
    fclose(f);
    snow_export_mesh_free(&m);
    unlink(SNOW_TEST_PATH("x.stl"));
    snow_grid_free(g);
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("export");
    TCase *t = tcase_create("export");
    tcase_set_timeout(t, 120);
    tcase_add_test(t, mesher_converges_at_second_order_to_a_sphere);
    tcase_add_test(t, the_snow_mesh_is_closed);
    tcase_add_test(t, the_snow_mesh_holds_the_snow_volume);
    tcase_add_test(t, the_snow_mesh_meets_the_walls);
    tcase_add_test(t, the_snow_mesh_normals_are_unit);
    tcase_add_test(t, same_mesh_for_any_thread_count);
    tcase_add_test(t, same_height_map_for_any_thread_count);
    tcase_add_test(t, the_height_map_holds_the_snow_volume);
    tcase_add_test(t, the_format_comes_from_the_extension);
    tcase_add_test(t, a_failed_export_names_the_problem_writing_nothing);
    tcase_add_test(t, a_written_file_replaces_the_old_one_whole);
    suite_add_tcase(s, t);
    return s;
}
