/* Meshes into voxels against an independent inside test (the generalized
 * winding number), on broken meshes, thin parts, files, and the surfaces. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "check_suite.h"
#include "mesh_internal.h"

static const double PI = 3.14159265358979323846;

typedef struct soup {
    double v[3 * 4096];
    int32_t t[3 * 8192];
    int nv, nt;
} soup;

static void torus(soup *s, double cx, double cy, double cz, double R, double r, int nu, int nw)
{
    int base = s->nv;
    for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nw; ++j) {
            double a = 2 * PI * i / nu, b = 2 * PI * j / nw;
            double *p = s->v + 3 * s->nv++;
            p[0] = cx + (R + r * cos(b)) * cos(a);
            p[1] = cy + (R + r * cos(b)) * sin(a);
            p[2] = cz + r * sin(b);
        }
    for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nw; ++j) {
            int a = base + i * nw + j, b = base + ((i + 1) % nu) * nw + j;
            int c = base + ((i + 1) % nu) * nw + (j + 1) % nw, d = base + i * nw + (j + 1) % nw;
            int32_t *t = s->t + 3 * s->nt;
            t[0] = a, t[1] = b, t[2] = c, t[3] = a, t[4] = c, t[5] = d;
            s->nt += 2;
        }
}

static void box(soup *s, const double lo[3], const double hi[3])
{
    snow_tris b;
    memset(&b, 0, sizeof b);
    snow_tris_part(&b, SNOW_OBJECT);
    snow_tess_box(&b, lo, hi);
    for (int64_t i = 0; i < b.nv; ++i)
        for (int k = 0; k < 3; ++k) s->v[3 * (s->nv + i) + k] = b.v[3 * i + k];
    for (int64_t i = 0; i < 3 * b.nt; ++i) s->t[3 * s->nt + i] = s->nv + b.t[i];
    s->nv += (int)b.nv;
    s->nt += (int)b.nt;
    snow_tris_free(&b);
}

static snow_mesh *mesh_of(const soup *s)
{
    snow_mesh_def d = snow_mesh_def_default();
    d.up = SNOW_MESH_UP_Z;
    snow_mesh *m = NULL;
    ck_assert_int_eq(snow_mesh_from_arrays(s->v, s->nv, s->t, s->nt, "test", &d, &m), SNOW_OK);
    return m;
}

/* Voxelises `s` into an n^3 grid of edge d at origin (-n d / 2)^3. */
static snow_grid *voxels(const soup *s, int n, double d)
{
    snow_grid *g = test_grid_new(n, n, n, d);
    const double o[3] = {-n * d / 2, -n * d / 2, -n * d / 2};
    ck_assert_int_eq(snow_grid_set_origin(g, o), SNOW_OK);
    snow_mesh *m = mesh_of(s);
    ck_assert_int_eq(snow_mesh_voxelize(m, g, SNOW_OBJECT), SNOW_OK);
    snow_mesh_free(m);
    return g;
}

/* Generalized winding number at p (Van Oosterom & Strackee solid angles). */
static double winding(const soup *s, const double p[3])
{
    double sum = 0;
    for (int i = 0; i < s->nt; ++i) {
        double a[3], b[3], c[3];
        for (int k = 0; k < 3; ++k) {
            a[k] = s->v[3 * s->t[3 * i] + k] - p[k];
            b[k] = s->v[3 * s->t[3 * i + 1] + k] - p[k];
            c[k] = s->v[3 * s->t[3 * i + 2] + k] - p[k];
        }
        double la = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]), lb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
        double lc = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                     + a[2] * (b[0] * c[1] - b[1] * c[0]);
        double ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2], bc = b[0] * c[0] + b[1] * c[1] + b[2] * c[2];
        double ca = c[0] * a[0] + c[1] * a[1] + c[2] * a[2];
        sum += 2 * atan2(det, la * lb * lc + ab * lc + bc * la + ca * lb);
    }
    return sum / (4 * PI);
}

/* Reference inside (1) / outside (0) per voxel centre. */
static uint8_t *reference(const soup *s, const snow_grid *g)
{
    uint8_t *ref = malloc((size_t)g->count);
#pragma omp parallel for schedule(dynamic, 1)
    for (int z = 0; z < g->nz; ++z)
        for (int y = 0; y < g->ny; ++y)
            for (int x = 0; x < g->nx; ++x) {
                const double p[3] = {g->origin[0] + (x + 0.5) * g->voxel_size, g->origin[1] + (y + 0.5) * g->voxel_size,
                                     g->origin[2] + (z + 0.5) * g->voxel_size};
                ref[snow_index(g, x, y, z)] = fabs(winding(s, p)) > 0.5;
            }
    return ref;
}

/* Voxels whose 3x3x3 block is all inside or all outside the reference: away from the surface band. */
static int away(const snow_grid *g, const uint8_t *ref, int x, int y, int z)
{
    uint8_t first = ref[snow_index(g, x, y, z)];
    for (int c = -1; c <= 1; ++c)
        for (int b = -1; b <= 1; ++b)
            for (int a = -1; a <= 1; ++a) {
                int X = x + a, Y = y + b, Z = z + c;
                if (X < 0 || Y < 0 || Z < 0 || X >= g->nx || Y >= g->ny || Z >= g->nz) continue;
                if (ref[snow_index(g, X, Y, Z)] != first) return 0;
            }
    return 1;
}

/* Disagreements with the reference: away from the band (*far) and anywhere (returned). */
static int64_t disagree(const snow_grid *g, const uint8_t *ref, int64_t *far)
{
    int64_t all = 0;
    *far = 0;
    for (int z = 0; z < g->nz; ++z)
        for (int y = 0; y < g->ny; ++y)
            for (int x = 0; x < g->nx; ++x) {
                size_t i = snow_index(g, x, y, z);
                int got = g->material[i] == SNOW_OBJECT;
                if (got == ref[i]) continue;
                all++;
                if (away(g, ref, x, y, z)) (*far)++;
            }
    return all;
}

static soup *two_tori(void)
{
    soup *s = calloc(1, sizeof *s);
    torus(s, 0, 0, 0, 0.55, 0.22, 32, 16);
    torus(s, 0.3, 0.1, 0.15, 0.35, 0.12, 24, 12); /* overlaps the first: a self-intersecting part */
    return s;
}

START_TEST(closed_meshes_match_the_winding_number)
{
    soup *s = two_tori();
    const double lo[3] = {-0.7, -0.8, -0.6}, hi[3] = {-0.2, -0.4, -0.35};
    box(s, lo, hi);
    snow_grid *g = voxels(s, 32, 2.0 / 32);
    uint8_t *ref = reference(s, g);
    int64_t far, all = disagree(g, ref, &far);
    ck_assert_int_eq(far, 0);
    ck_assert_int_eq(all, 0); /* closed and consistently wound: exact, band included */
    free(ref);
    snow_grid_free(g);
    free(s);
}
END_TEST

static void turn_over(soup *s, int every)
{
    for (int i = 0; i < s->nt; i += every) {
        int32_t t = s->t[3 * i + 1];
        s->t[3 * i + 1] = s->t[3 * i + 2];
        s->t[3 * i + 2] = t;
    }
}

START_TEST(flipped_winding_changes_nothing)
{
    soup *s = two_tori();
    snow_grid *g = voxels(s, 24, 2.0 / 24);
    turn_over(s, 1); /* every triangle turned over */
    snow_grid *f = voxels(s, 24, 2.0 / 24);
    ck_assert_mem_eq(g->material, f->material, (size_t)g->count);
    snow_grid_free(g), snow_grid_free(f);
    free(s);
}
END_TEST

START_TEST(inconsistent_winding_changes_only_where_parts_overlap)
{
    soup *s = two_tori();
    snow_grid *g = voxels(s, 24, 2.0 / 24);
    turn_over(s, 1);
    turn_over(s, 3); /* a third turned back: inconsistent */
    snow_mesh *m = mesh_of(s);
    ck_assert_int_eq(m->consistent[0], 0);
    snow_mesh_free(m);
    snow_grid *h = voxels(s, 24, 2.0 / 24);
    /* Parity: the same voxels except where the two tori overlap (even there). */
    int64_t diff = 0, in_both = 0;
    for (int64_t i = 0; i < g->count; ++i) diff += g->material[i] != h->material[i];
    soup one;
    memset(&one, 0, sizeof one);
    torus(&one, 0.3, 0.1, 0.15, 0.35, 0.12, 24, 12);
    uint8_t *small = reference(&one, g);
    soup big;
    memset(&big, 0, sizeof big);
    torus(&big, 0, 0, 0, 0.55, 0.22, 32, 16);
    uint8_t *large = reference(&big, g);
    for (int64_t i = 0; i < g->count; ++i) in_both += small[i] && large[i];
    ck_assert_int_gt(in_both, 0);
    ck_assert_int_le(diff, in_both);
    free(small), free(large);
    snow_grid_free(g), snow_grid_free(h);
    free(s);
}
END_TEST

START_TEST(a_hole_is_outvoted)
{
    soup *s = calloc(1, sizeof *s);
    torus(s, 0, 0, 0, 0.55, 0.25, 40, 20);
    snow_grid *closed = voxels(s, 32, 2.0 / 32);
    /* Cut a hole: drop 6 neighbouring quads on the top of the tube. */
    int kept = 0;
    for (int i = 0; i < s->nt; ++i) {
        int quad = i / 2, ring = quad / 20, around = quad % 20;
        if (ring >= 3 && ring < 6 && around >= 4 && around < 6) continue;
        memmove(s->t + 3 * kept++, s->t + 3 * i, 3 * sizeof(int32_t));
    }
    ck_assert_int_eq(kept, s->nt - 12);
    s->nt = kept;
    snow_grid *holed = voxels(s, 32, 2.0 / 32);
    int64_t diff = 0;
    for (int64_t i = 0; i < closed->count; ++i) diff += closed->material[i] != holed->material[i];
    ck_assert_int_eq(diff, 0);
    snow_grid_free(closed), snow_grid_free(holed);
    free(s);
}
END_TEST

START_TEST(a_thin_plate_keeps_one_layer)
{
    soup *s = calloc(1, sizeof *s);
    /* 0.3 voxel thick, between the centre planes z = 0.5 d and 1.5 d (d = 1/16). */
    const double d = 1.0 / 16, lo[3] = {-0.3, -0.2, 0.6 * d}, hi[3] = {0.3, 0.2, 0.9 * d};
    box(s, lo, hi);
    snow_grid *g = voxels(s, 32, d);
    int64_t c[4];
    snow_grid_count_materials(g, c);
    ck_assert_int_gt(c[SNOW_OBJECT], 0);
    int z_plate = 16; /* the voxel [0, d) holds the plate */
    for (int z = 0; z < g->nz; ++z)
        for (int y = 0; y < g->ny; ++y)
            for (int x = 0; x < g->nx; ++x) {
                double cx = g->origin[0] + (x + 0.5) * d, cy = g->origin[1] + (y + 0.5) * d;
                int inside = fabs(cx) < 0.3 && fabs(cy) < 0.2;
                int got = g->material[snow_index(g, x, y, z)] == SNOW_OBJECT;
                if (z == z_plate && inside) ck_assert_int_eq(got, 1);
                if (z != z_plate) ck_assert_int_eq(got, 0);
            }
    snow_grid_free(g);
    free(s);
}
END_TEST

START_TEST(a_non_manifold_pair_is_their_union)
{
    soup *s = calloc(1, sizeof *s);
    /* Two cubes sharing one edge, and a third sharing a face with the first. */
    const double a0[3] = {-0.5, -0.5, -0.5}, a1[3] = {0, 0, 0};
    const double b0[3] = {0, 0, -0.5}, b1[3] = {0.5, 0.5, 0};
    const double c0[3] = {-0.5, -0.5, 0}, c1[3] = {0, 0, 0.25};
    box(s, a0, a1), box(s, b0, b1), box(s, c0, c1);
    snow_mesh *m = mesh_of(s);
    ck_assert_int_eq(m->consistent[0], 1);
    snow_mesh_free(m);
    snow_grid *g = voxels(s, 32, 1.0 / 16);
    snow_grid *want = test_grid_new(32, 32, 32, 1.0 / 16);
    const double o[3] = {-1, -1, -1};
    snow_grid_set_origin(want, o);
    snow_grid_fill_box(want, a0, a1, SNOW_OBJECT);
    snow_grid_fill_box(want, b0, b1, SNOW_OBJECT);
    snow_grid_fill_box(want, c0, c1, SNOW_OBJECT);
    ck_assert_mem_eq(g->material, want->material, (size_t)g->count);
    snow_grid_free(g), snow_grid_free(want);
    free(s);
}
END_TEST

START_TEST(bad_meshes_are_refused_or_cleaned)
{
    soup *s = calloc(1, sizeof *s);
    const double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    box(s, lo, hi);
    int nt = s->nt;
    /* Zero-area triangles: a repeated vertex and three collinear ones. */
    s->t[3 * s->nt] = 0, s->t[3 * s->nt + 1] = 0, s->t[3 * s->nt + 2] = 1, s->nt++;
    s->v[3 * s->nv] = 2, s->v[3 * s->nv + 1] = 2, s->v[3 * s->nv + 2] = 2;
    s->v[3 * s->nv + 3] = 3, s->v[3 * s->nv + 4] = 3, s->v[3 * s->nv + 5] = 3;
    s->v[3 * s->nv + 6] = 4, s->v[3 * s->nv + 7] = 4, s->v[3 * s->nv + 8] = 4;
    s->t[3 * s->nt] = s->nv, s->t[3 * s->nt + 1] = s->nv + 1, s->t[3 * s->nt + 2] = s->nv + 2, s->nt++;
    s->nv += 3;
    snow_mesh *m = mesh_of(s);
    ck_assert_int_eq(snow_mesh_triangle_count(m), nt);
    ck_assert_int_eq(snow_mesh_vertex_count(m), 8 + 3); /* the box's 24 corners welded to 8 */
    snow_mesh_free(m);
    s->v[4] = NAN;
    snow_mesh_def d = snow_mesh_def_default();
    ck_assert_int_eq(snow_mesh_from_arrays(s->v, s->nv, s->t, s->nt, "broken.obj", &d, &m), SNOW_ERR_FORMAT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "broken.obj"));
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "vertex 1"));
    s->v[4] = 0;
    s->t[0] = 999;
    ck_assert_int_eq(snow_mesh_from_arrays(s->v, s->nv, s->t, s->nt, "broken.obj", &d, &m), SNOW_ERR_FORMAT);
    d.scale = 0;
    ck_assert_int_eq(snow_mesh_from_arrays(s->v, s->nv, s->t, s->nt, "x", &d, &m), SNOW_ERR_ARGUMENT);
    free(s);
}
END_TEST

START_TEST(same_voxels_for_any_thread_count)
{
    soup *s = two_tori();
    omp_set_num_threads(1);
    snow_grid *a = voxels(s, 48, 2.0 / 48);
    omp_set_num_threads(2);
    snow_grid *b = voxels(s, 48, 2.0 / 48);
    ck_assert_mem_eq(a->material, b->material, (size_t)a->count);
    snow_grid_free(a), snow_grid_free(b);
    free(s);
}
END_TEST

/* An OBJ cube written here, read through assimp, y-up and z-up. */
START_TEST(obj_files_load_with_either_up_axis)
{
    const char *path = SNOW_TEST_PATH("cube.obj");
    FILE *f = fopen(path, "w");
    ck_assert_ptr_nonnull(f);
    fputs("v 0 0 0\nv 1 0 0\nv 1 2 0\nv 0 2 0\nv 0 0 3\nv 1 0 3\nv 1 2 3\nv 0 2 3\n"
          "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 3 4 8 7\nf 2 3 7 6\nf 1 5 8 4\n", f);
    fclose(f);
    snow_mesh_def d = snow_mesh_def_default();
    snow_mesh *m;
    ck_assert_int_eq(snow_mesh_load(path, &d, &m), SNOW_OK);
    double lo[3], hi[3];
    snow_mesh_bounds(m, lo, hi);
    /* y-up: file (x, y, z) -> (x, -z, y). */
    ck_assert(lo[0] == 0 && hi[0] == 1 && lo[1] == -3 && hi[1] == 0 && lo[2] == 0 && hi[2] == 2);
    ck_assert_int_eq(snow_mesh_triangle_count(m), 12);
    snow_mesh_free(m);
    d.up = SNOW_MESH_UP_Z;
    d.scale = 0.5;
    ck_assert_int_eq(snow_mesh_load(path, &d, &m), SNOW_OK);
    snow_mesh_bounds(m, lo, hi);
    ck_assert(hi[0] == 0.5 && hi[1] == 1 && hi[2] == 1.5);
    snow_mesh_scene_def sd = snow_mesh_scene_def_default();
    sd.voxel_size = 0.05;
    sd.margin = 0.25;
    snow_grid *g;
    const snow_mesh *one[1] = {m};
    ck_assert_int_eq(snow_mesh_scene_build(&sd, one, 1, &g), SNOW_OK);
    int64_t c[4];
    snow_grid_count_materials(g, c);
    ck_assert_int_eq(c[SNOW_OBJECT], 10 * 20 * 30);
    ck_assert_int_eq(g->nx, 20); /* 0.5 m + 2 x 0.25 m */
    ck_assert_double_eq_tol(g->origin[2] + c[SNOW_GROUND] / (g->nx * g->ny) * g->voxel_size, 0, 1e-12);
    snow_surface_view v;
    ck_assert_int_eq(snow_surface_get(g, &v), SNOW_OK);
    ck_assert_int_eq(v.part_count, 2);
    ck_assert_int_eq(v.part_material[0], SNOW_GROUND);
    ck_assert_int_eq(v.part_material[1], SNOW_OBJECT);
    ck_assert_int_eq(v.triangle_count, 24);
    ck_assert_int_eq(v.vertex_count, 48); /* every cube corner in three creased faces */
    snow_grid_free(g);
    snow_mesh_free(m);
    f = fopen(path, "w");
    fputs("v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n", f);
    fclose(f);
    d = snow_mesh_def_default();
    ck_assert_int_eq(snow_mesh_load(path, &d, &m), SNOW_ERR_FORMAT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), path));
    ck_assert_int_eq(snow_mesh_load(SNOW_TEST_PATH("missing.obj"), &d, &m), SNOW_ERR_IO);
    remove(path);
}
END_TEST

START_TEST(built_in_surfaces_voxelize_back_to_the_scene)
{
    snow_grid *g = test_scene_new("lantern", 64, 0);
    snow_surface_view v;
    ck_assert_int_eq(snow_surface_get(g, &v), SNOW_OK);
    ck_assert_int_gt(v.triangle_count, 500);
    /* The tessellated primitives, voxelised, give back the painted voxels (up
     * to centres within the 0.05-voxel chord error of a curved face). */
    snow_mesh *parts[64];
    int np = 0;
    soup *s = calloc(1, sizeof *s);
    snow_grid *again = test_grid_new(64, 64, 64, g->voxel_size);
    for (int p = 0; p < v.part_count; ++p) {
        memset(s, 0, sizeof *s);
        int32_t *remap = malloc((size_t)v.vertex_count * sizeof *remap);
        for (int64_t i = 0; i < v.vertex_count; ++i) remap[i] = -1;
        for (int64_t i = 0; i < v.triangle_count; ++i) {
            if (v.part[i] != p) continue;
            for (int k = 0; k < 3; ++k) {
                int32_t o = v.triangles[3 * i + k];
                if (remap[o] < 0) {
                    for (int c = 0; c < 3; ++c) s->v[3 * s->nv + c] = v.vertices[3 * o + c];
                    remap[o] = s->nv++;
                }
                s->t[3 * s->nt + k] = remap[o];
            }
            s->nt++;
        }
        free(remap);
        snow_mesh_def d = snow_mesh_def_default();
        d.up = SNOW_MESH_UP_Z;
        ck_assert_int_eq(snow_mesh_from_arrays(s->v, s->nv, s->t, s->nt, "part", &d, &parts[np]), SNOW_OK);
        ck_assert_int_eq(snow_mesh_voxelize(parts[np], again, v.part_material[p]), SNOW_OK);
        np++;
    }
    int64_t diff = 0;
    for (int64_t i = 0; i < g->count; ++i) diff += g->material[i] != again->material[i];
    ck_assert_int_le(diff, g->count / 2000);
    for (int i = 0; i < np; ++i) snow_mesh_free(parts[i]);
    snow_grid_free(again);
    free(s);
    snow_grid_free(g);
}
END_TEST

START_TEST(clone_keeps_the_surfaces)
{
    snow_grid *g = test_scene_new("lantern", 64, 0);
    snow_grid *c;
    ck_assert_int_eq(snow_grid_clone(g, &c), SNOW_OK);
    ck_assert_int_eq(snow_surface_present(c), 1);
    snow_grid_free(c);
    snow_grid_free(g);
}
END_TEST

START_TEST(a_saved_file_keeps_the_surfaces)
{
    snow_grid *g = test_scene_new("lantern", 64, 0), *c;
    snow_surface_view v;
    ck_assert_int_eq(snow_surface_get(g, &v), SNOW_OK);
    const char *path = SNOW_TEST_PATH("surface.h5");
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK);
    ck_assert_int_eq(snow_grid_load(path, NULL, &c), SNOW_OK);
    snow_surface_view w;
    ck_assert_int_eq(snow_surface_get(c, &w), SNOW_OK);
    ck_assert_int_eq(w.triangle_count, v.triangle_count);
    ck_assert_mem_eq(w.vertices, v.vertices, (size_t)v.vertex_count * 3 * sizeof(float));
    snow_grid_free(c);
    remove(path);
    snow_grid_free(g);
}
END_TEST

START_TEST(broken_surfaces_are_refused_by_name)
{
    snow_grid *g = test_scene_new("lantern", 64, 0), *c;
    snow_surface_view v;
    ck_assert_int_eq(snow_surface_get(g, &v), SNOW_OK);
    const char *path = SNOW_TEST_PATH("surface_broken.h5");
    int32_t *bad = malloc((size_t)v.triangle_count * 3 * sizeof *bad);
    memcpy(bad, v.triangles, (size_t)v.triangle_count * 3 * sizeof *bad);
    bad[7] = (int32_t)v.vertex_count;
    const int64_t shape[2] = {v.triangle_count, 3};
    ck_assert_int_eq(snow_grid_set_array(g, SNOW_SURFACE_TRIANGLES, SNOW_DTYPE_I32, 2, shape, bad), SNOW_OK);
    free(bad);
    ck_assert_int_eq(snow_surface_validate(g), SNOW_ERR_FORMAT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "surface/triangles[2][1]"));
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK);
    ck_assert_int_eq(snow_grid_load(path, NULL, &c), SNOW_ERR_FORMAT);
    snow_grid_drop_array(g, SNOW_SURFACE_NORMALS);
    ck_assert_int_eq(snow_surface_validate(g), SNOW_ERR_FORMAT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "surface/normals is missing"));
    /* A wrong shape: the dataset, what it has and what is expected. */
    float *wide = calloc((size_t)v.vertex_count * 4, sizeof *wide);
    const int64_t shape4[2] = {v.vertex_count, 4};
    ck_assert_int_eq(snow_grid_set_array(g, SNOW_SURFACE_NORMALS, SNOW_DTYPE_F32, 2, shape4, wide), SNOW_OK);
    free(wide);
    ck_assert_int_eq(snow_surface_validate(g), SNOW_ERR_FORMAT);
    ck_assert_msg(strstr(snow_last_error(), "/surface/normals has dtype f32 and shape [") != NULL
                      && strstr(snow_last_error(), "][4], expected dtype f32 and shape [n][3]") != NULL,
                  "%s", snow_last_error());
    snow_surface_drop(g);
    ck_assert_int_eq(snow_surface_validate(g), SNOW_OK);
    remove(path);
    snow_grid_free(g);
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("mesh");
    TCase *tc = tcase_create("mesh");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, closed_meshes_match_the_winding_number);
    tcase_add_test(tc, flipped_winding_changes_nothing);
    tcase_add_test(tc, inconsistent_winding_changes_only_where_parts_overlap);
    tcase_add_test(tc, a_hole_is_outvoted);
    tcase_add_test(tc, a_thin_plate_keeps_one_layer);
    tcase_add_test(tc, a_non_manifold_pair_is_their_union);
    tcase_add_test(tc, bad_meshes_are_refused_or_cleaned);
    tcase_add_test(tc, same_voxels_for_any_thread_count);
    tcase_add_test(tc, obj_files_load_with_either_up_axis);
    tcase_add_test(tc, built_in_surfaces_voxelize_back_to_the_scene);
    tcase_add_test(tc, clone_keeps_the_surfaces);
    tcase_add_test(tc, a_saved_file_keeps_the_surfaces);
    tcase_add_test(tc, broken_surfaces_are_refused_by_name);
    suite_add_tcase(s, tc);
    return s;
}
