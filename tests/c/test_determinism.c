/* Pinned determinism (the rule "same seed => bitwise-identical output for
 * any thread count", docs/conventions.md), after Box2D's test_determinism.c:
 * each stage runs a small scene at 1, 2, 3, 5 and 8 OpenMP threads and the
 * 64-bit FNV-1a hash of its output arrays must equal the constant pinned
 * below. The other tests compare thread counts with each other; this one
 * also fails when a change moves the results equally on every thread count,
 * so that such a change is made knowingly.
 *
 * What is hashed: the numbers a stage produces, never wall times or
 * history strings (which hold times): a grid's shape, voxel size, origin,
 * clock, material, temperature, deposit steps and every extra array (path,
 * dtype, shape and bytes); an image's pixels; a mesh's vertex, normal,
 * triangle, temperature and age arrays. Bytes are hashed as they lie in
 * memory: the constants hold for little-endian IEEE 754 machines (the
 * build has -ffp-contract=off, so no FMA contraction differs by target).
 *
 * Updating a hash knowingly: when a change is meant to move a stage's
 * output (a fixed bug, a new default, a different equation), run
 *     build/tests/c/test_determinism
 * which fails naming the stage, the thread count and the hash it got; check
 * that every thread count got the same new hash (one that differs between
 * thread counts is a determinism bug, not a change to pin), replace the
 * stage's constant in PINNED below, and say in the commit message why the
 * output moved. A change meant to be a refactoring (same results) must
 * leave every constant as it is. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "check_suite.h"
#include "snow/snowout.h"

/* The pinned hashes, one per stage (see above for how to update one). */
enum stage {
    STAGE_SCENE,
    STAGE_FALL,
    STAGE_ACCUMULATE,
    STAGE_MELT,
    STAGE_RENDER_MESH,
    STAGE_RENDER_VOXELS,
    STAGE_FLAKE_RENDER,
    STAGE_EXPORT_MESH,
    STAGE_COUNT
};

static const struct {
    const char *name;
    uint64_t hash;
} PINNED[STAGE_COUNT] = {
    [STAGE_SCENE] = {"scene", 0x79c77920d431deabull},
    [STAGE_FALL] = {"fall", 0x73e438d4e6d8e64cull},
    [STAGE_ACCUMULATE] = {"accumulate", 0x294832ded7db51c8ull},
    [STAGE_MELT] = {"melt", 0x46175d5c28bb9d65ull},
    [STAGE_RENDER_MESH] = {"render (triangles)", 0xc5ee77b35778ac89ull},
    [STAGE_RENDER_VOXELS] = {"render (voxels)", 0xa503054f4c24dfb7ull},
    [STAGE_FLAKE_RENDER] = {"flake render", 0x5ad7a1118d3b8204ull},
    [STAGE_EXPORT_MESH] = {"export mesh", 0xdd355dd22e97d961ull},
};

static const int THREADS[] = {1, 2, 3, 5, 8};
enum { THREAD_COUNTS = sizeof THREADS / sizeof THREADS[0] };

/* ---- FNV-1a, 64 bits. */
static const uint64_t FNV_OFFSET = 0xcbf29ce484222325ull, FNV_PRIME = 0x100000001b3ull;

static void fnv(uint64_t *h, const void *data, size_t bytes)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < bytes; ++i) {
        *h ^= p[i];
        *h *= FNV_PRIME;
    }
}

static void fnv_i64(uint64_t *h, int64_t v) { fnv(h, &v, sizeof v); }
static void fnv_f64(uint64_t *h, double v) { fnv(h, &v, sizeof v); }

/* An optional array: its presence, then its bytes. */
static void fnv_array(uint64_t *h, const void *data, size_t bytes)
{
    fnv_i64(h, data != NULL);
    if (data != NULL) fnv(h, data, bytes);
}

static uint64_t grid_hash(const snow_grid *g)
{
    uint64_t h = FNV_OFFSET;
    int n[3];
    snow_grid_shape(g, &n[0], &n[1], &n[2]);
    for (int k = 0; k < 3; ++k) fnv_i64(&h, n[k]);
    double origin[3];
    snow_grid_origin(g, origin);
    for (int k = 0; k < 3; ++k) fnv_f64(&h, origin[k]);
    fnv_f64(&h, snow_grid_voxel_size(g));
    fnv_f64(&h, snow_grid_time(g));
    fnv_i64(&h, snow_grid_step(g));
    const size_t count = (size_t)snow_grid_voxel_count(g);
    fnv_array(&h, snow_grid_material_const(g), count);
    fnv_array(&h, snow_grid_temperature_const(g), count * sizeof(float));
    fnv_array(&h, snow_grid_deposit_step_const(g), count * sizeof(uint32_t));
    const int arrays = snow_grid_array_count(g);
    fnv_i64(&h, arrays);
    for (int i = 0; i < arrays; ++i) {
        const char *path = snow_grid_array_path(g, i);
        snow_dtype dt;
        int ndim;
        int64_t shape[4];
        const void *data = snow_grid_array(g, path, &dt, &ndim, shape);
        ck_assert_ptr_nonnull(data);
        fnv(&h, path, strlen(path) + 1);
        fnv_i64(&h, dt);
        fnv_i64(&h, ndim);
        size_t bytes = snow_dtype_size(dt);
        for (int k = 0; k < ndim; ++k) {
            fnv_i64(&h, shape[k]);
            bytes *= (size_t)shape[k];
        }
        fnv(&h, data, bytes);
    }
    return h;
}

static uint64_t mesh_hash(uint64_t h, const snow_export_mesh *m)
{
    const size_t nv = (size_t)m->vertex_count, nt = (size_t)m->triangle_count;
    fnv_i64(&h, m->vertex_count);
    fnv_i64(&h, m->triangle_count);
    fnv_array(&h, m->vertices, 3 * nv * sizeof(float));
    fnv_array(&h, m->normals, 3 * nv * sizeof(float));
    fnv_array(&h, m->triangles, 3 * nt * sizeof(int32_t));
    fnv_array(&h, m->temperature, nv * sizeof(float));
    fnv_array(&h, m->age, nv * sizeof(float));
    return h;
}

/* ---- One small run per stage, at the current OpenMP thread count. */

static uint64_t run_scene(void)
{
    snow_grid *g = test_scene_new("lantern", 24, 2);
    uint64_t h = grid_hash(g);
    snow_grid_free(g);
    return h;
}

static uint64_t run_fall(void)
{
    snow_grid *g = test_scene_new("post", 24, 0);
    snow_fall_def d = snow_fall_def_default();
    ck_assert_int_eq(snow_fall_def_preset(&d, "storm"), SNOW_OK);
    d.flakes = 1024; /* 32 blocks of flakes: the step runs in parallel */
    d.steps = 30;
    d.radius_min = 0.03;
    d.radius_max = 0.12;
    ck_assert_msg(snow_fall_run(g, &d) == SNOW_OK, "%s", snow_last_error());
    uint64_t h = grid_hash(g);
    snow_grid_free(g);
    return h;
}

static snow_grid *accumulated(void)
{
    snow_grid *g = test_scene_new("post", 24, 0);
    snow_accumulate_def d = snow_accumulate_def_default();
    d.particles = 1500;
    d.tg = 5;
    d.kb = 10;
    d.seed = 42;
    ck_assert_msg(snow_accumulate(g, &d, NULL) == SNOW_OK, "%s", snow_last_error());
    return g;
}

static uint64_t run_accumulate(void)
{
    snow_grid *g = accumulated();
    uint64_t h = grid_hash(g);
    snow_grid_free(g);
    return h;
}

static uint64_t run_melt(void)
{
    snow_grid *g = test_scene_new("lantern", 24, 3);
    snow_melt_def d = snow_melt_def_default();
    d.steps = 8;
    ck_assert_msg(snow_melt_run(g, &d, NULL) == SNOW_OK, "%s", snow_last_error());
    uint64_t h = grid_hash(g);
    snow_grid_free(g);
    return h;
}

/* Draft quality, 40x30 pixels of the lantern: through its triangles, or
 * (surface dropped) through the voxels' exact traversal. */
static uint64_t run_render(int triangles)
{
    snow_grid *g = test_scene_new("lantern", 24, 2);
    if (!triangles) snow_surface_drop(g);
    snow_render_def d = snow_render_def_default();
    ck_assert_int_eq(snow_render_view(g, SNOW_RENDER_VIEW_ISO, &d), SNOW_OK);
    d.camera.width = 40;
    d.camera.height = 30;
    uint8_t rgb[40 * 30 * 3];
    ck_assert_msg(snow_render_image(g, &d, rgb) == SNOW_OK, "%s", snow_last_error());
    uint64_t h = FNV_OFFSET;
    fnv(&h, rgb, sizeof rgb);
    snow_grid_free(g);
    return h;
}

/* Every flake type registered (9^3 texels) and compressed, then 150
 * flakes, splats and marched ones, with motion blur, 2 samples per pixel
 * and a depth buffer that hides some. */
static uint64_t run_flake_render(void)
{
    enum { N = 150, W = 48, H = 40 };
    snow_flake_texel *tex[SNOW_FLAKE_TYPE_COUNT];
    snow_flake_render_def d = snow_flake_render_def_default();
    for (int k = 0; k < SNOW_FLAKE_TYPE_COUNT; ++k) {
        snow_flake_model_def m = snow_flake_model_def_default();
        m.type = k;
        snow_flake_texel_def td = snow_flake_texel_def_default();
        td.resolution = 9;
        td.bundle = 3;
        td.impostor_rays = 8;
        snow_flake_texel *full = NULL;
        ck_assert_msg(snow_flake_texel_create(&m, &td, &full) == SNOW_OK, "%s", snow_last_error());
        ck_assert_int_eq(snow_flake_texel_compress(full, &tex[k]), SNOW_OK);
        snow_flake_texel_free(full);
        d.texels[k] = tex[k];
    }
    static float pos[N * 3], vel[N * 3];
    static uint8_t type[N];
    for (int i = 0; i < N; ++i) {
        double u[2], w[2];
        snow_rng_uniform2(5, (uint64_t)i, 0, u);
        snow_rng_uniform2(5, (uint64_t)i, 1, w);
        pos[3 * i] = (float)(0.4 * u[0] - 0.2), pos[3 * i + 1] = (float)(0.3 * u[1] - 0.15);
        pos[3 * i + 2] = (float)(-0.6 * w[0]);
        vel[3 * i] = 0.1f, vel[3 * i + 1] = 0.0f, vel[3 * i + 2] = -1.0f;
        type[i] = (uint8_t)(i % SNOW_FLAKE_TYPE_COUNT);
    }
    d.spp = 2;
    d.shutter = 0.02;
    d.radius = 0.03;
    d.impostor_pixels = 2.0;
    snow_flake_scene s = {N, pos, vel, NULL, NULL, type, NULL, NULL};
    snow_render_camera c = {{0.0, 0.0, 0.5}, {0.0, 0.0, -1.0}, 40.0, W, H};
    static float img[W * H * 3], depth[W * H];
    for (int i = 0; i < W * H * 3; ++i) img[i] = 0.1f;
    for (int i = 0; i < W * H; ++i) depth[i] = i % W < W / 3 ? 0.75f : INFINITY;
    snow_flake_stats st;
    ck_assert_msg(snow_flake_render(&d, &s, &c, img, depth, &st) == SNOW_OK, "%s", snow_last_error());
    ck_assert_msg(st.impostors > 0 && st.marched > 0, "impostors %lld, marched %lld", (long long)st.impostors,
                  (long long)st.marched);
    uint64_t h = FNV_OFFSET;
    fnv(&h, img, sizeof img);
    fnv_i64(&h, st.visible);
    fnv_i64(&h, st.impostors);
    fnv_i64(&h, st.tile_entries);
    for (int k = 0; k < SNOW_FLAKE_TYPE_COUNT; ++k) snow_flake_texel_free(tex[k]);
    return h;
}

/* The snow mesh (with temperatures and deposit ages) and the object mesh
 * of an accumulated post. */
static uint64_t run_export_mesh(void)
{
    snow_grid *g = accumulated();
    ck_assert_int_eq(snow_grid_add_temperature(g, -3.0f), SNOW_OK);
    float *t = snow_grid_temperature(g);
    for (int64_t i = 0; i < snow_grid_voxel_count(g); ++i) t[i] = (float)(-5.0 + 1e-3 * (double)(i % 4001));
    snow_export_def d = snow_export_def_default();
    d.attributes = 1;
    snow_export_mesh m;
    ck_assert_msg(snow_export_snow_mesh(g, &d, &m) == SNOW_OK, "%s", snow_last_error());
    ck_assert_int_gt(m.triangle_count, 0);
    uint64_t h = mesh_hash(FNV_OFFSET, &m);
    snow_export_mesh_free(&m);
    ck_assert_msg(snow_export_object_mesh(g, &d, &m) == SNOW_OK, "%s", snow_last_error());
    h = mesh_hash(h, &m);
    snow_export_mesh_free(&m);
    snow_grid_free(g);
    return h;
}

static uint64_t run_stage(int stage)
{
    switch (stage) {
    case STAGE_SCENE: return run_scene();
    case STAGE_FALL: return run_fall();
    case STAGE_ACCUMULATE: return run_accumulate();
    case STAGE_MELT: return run_melt();
    case STAGE_RENDER_MESH: return run_render(1);
    case STAGE_RENDER_VOXELS: return run_render(0);
    case STAGE_FLAKE_RENDER: return run_flake_render();
    case STAGE_EXPORT_MESH: return run_export_mesh();
    default: ck_abort_msg("no stage %d", stage);
    }
    return 0;
}

/* One test per stage (the loop index picks it): every thread count gives
 * the pinned hash. All hashes are computed before asserting, so that a
 * failure shows whether the thread counts agree with each other. */
START_TEST(stage_output_equals_the_pinned_hash_on_1_2_3_5_8_threads)
{
    const int restore = omp_get_max_threads();
    uint64_t got[THREAD_COUNTS];
    for (int k = 0; k < THREAD_COUNTS; ++k) {
        omp_set_num_threads(THREADS[k]);
        got[k] = run_stage(_i);
    }
    omp_set_num_threads(restore);
    for (int k = 0; k < THREAD_COUNTS; ++k)
        ck_assert_msg(got[k] == PINNED[_i].hash,
                      "%s: %d threads gave hash 0x%016llxull, pinned 0x%016llxull "
                      "(1 thread: 0x%016llxull; see the file header before updating)",
                      PINNED[_i].name, THREADS[k], (unsigned long long)got[k], (unsigned long long)PINNED[_i].hash,
                      (unsigned long long)got[0]);
}
END_TEST

/* The hash itself: FNV-1a's published test vectors. */
START_TEST(fnv1a_matches_its_reference_vectors)
{
    uint64_t h = FNV_OFFSET;
    ck_assert(h == 0xcbf29ce484222325ull); /* "" */
    fnv(&h, "a", 1);
    ck_assert(h == 0xaf63dc4c8601ec8cull);
    h = FNV_OFFSET;
    fnv(&h, "foobar", 6);
    ck_assert(h == 0x85944171f73967e8ull);
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("determinism");
    TCase *tc = tcase_create("pinned");
    tcase_set_timeout(tc, 240);
    tcase_add_test(tc, fnv1a_matches_its_reference_vectors);
    tcase_add_loop_test(tc, stage_output_equals_the_pinned_hash_on_1_2_3_5_8_threads, 0, STAGE_COUNT);
    suite_add_tcase(s, tc);
    return s;
}
