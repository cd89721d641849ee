/* Scene files (SPEC section 2): exact round trips, the file's layout as other
 * HDF5 readers see it, atomic writes, output-path checks, and every
 * validation failure of the reader, each from its own bad file made here
 * with the HDF5 C API. */
#include <dirent.h>
#include <math.h>
#include <omp.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <hdf5.h>

#include "check_suite.h"
#include "internal.h"

/* ---- helpers ---- */

/* No HDF5 file, group, dataset, named type or attribute left open. */
static void assert_no_open_ids(void)
{
    ck_assert_int_eq(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
}

/* A valid 4x4x4 scene with temperature and deposit steps. */
static void save_good(const char *path)
{
    snow_grid *g = test_grid_new(4, 4, 4, 0.02);
    ck_assert_int_eq(snow_grid_add_temperature(g, -5.0f), SNOW_OK);
    ck_assert_int_eq(snow_grid_add_deposit_step(g), SNOW_OK);
    snow_grid_material(g)[0] = SNOW_GROUND;
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK);
    snow_grid_free(g);
    assert_no_open_ids();
}

static hid_t open_rw(const char *path)
{
    hid_t f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
    ck_assert_int_ge(f, 0);
    return f;
}

static void close_file(hid_t f)
{
    ck_assert_int_ge(H5Fclose(f), 0);
    assert_no_open_ids();
}

static void drop_attr(hid_t loc, const char *name)
{
    if (H5Aexists(loc, name) > 0) ck_assert_int_ge(H5Adelete(loc, name), 0);
}

/* Replaces attribute `name` with `n` values (n == 0: scalar) stored as
 * `type`, given in memory as `mem`. */
static void put_attr_as(hid_t loc, const char *name, hid_t type, hid_t mem, int n, const void *data)
{
    drop_attr(loc, name);
    hsize_t dims[1] = {(hsize_t)n};
    hid_t space = n == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims, NULL);
    hid_t a = H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    ck_assert_int_ge(a, 0);
    ck_assert_int_ge(H5Awrite(a, mem, data), 0);
    H5Aclose(a);
    H5Sclose(space);
}

static void put_attr(hid_t loc, const char *name, hid_t type, int n, const void *data)
{
    put_attr_as(loc, name, type, type, n, data);
}

/* A scalar fixed-length string attribute (as numpy bytes_ would write it). */
static void put_fixed_string(hid_t loc, const char *name, const char *value)
{
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, strlen(value) > 0 ? strlen(value) : 1);
    H5Tset_strpad(type, H5T_STR_NULLPAD);
    put_attr(loc, name, type, 0, value);
    H5Tclose(type);
}

static void put_f64(hid_t loc, const char *name, double v) { put_attr(loc, name, H5T_NATIVE_DOUBLE, 0, &v); }
static void put_i64(hid_t loc, const char *name, int64_t v) { put_attr(loc, name, H5T_NATIVE_INT64, 0, &v); }

/* Replaces dataset `path` (below the file root). `data` NULL: nothing
 * written, so a chunked dataset of any declared size stays tiny. */
static void put_dataset_as(hid_t file, const char *path, hid_t type, hid_t mem, int rank,
                           const hsize_t *dims, const hsize_t *chunk, const void *data)
{
    H5E_auto2_t func;
    void *data_;
    H5Eget_auto2(H5E_DEFAULT, &func, &data_);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* a missing parent group is an error to H5Lexists */
    htri_t has = H5Lexists(file, path, H5P_DEFAULT);
    H5Eset_auto2(H5E_DEFAULT, func, data_);
    if (has > 0) ck_assert_int_ge(H5Ldelete(file, path, H5P_DEFAULT), 0);
    hid_t space = H5Screate_simple(rank, dims, NULL);
    ck_assert_int_ge(space, 0);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (chunk != NULL) ck_assert_int_ge(H5Pset_chunk(dcpl, rank, chunk), 0);
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t ds = H5Dcreate2(file, path, type, space, lcpl, dcpl, H5P_DEFAULT);
    ck_assert_int_ge(ds, 0);
    if (data != NULL) ck_assert_int_ge(H5Dwrite(ds, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0);
    H5Dclose(ds);
    H5Pclose(lcpl);
    H5Pclose(dcpl);
    H5Sclose(space);
}

static void put_dataset(hid_t file, const char *path, hid_t type, int rank, const hsize_t *dims,
                        const hsize_t *chunk, const void *data)
{
    put_dataset_as(file, path, type, type, rank, dims, chunk, data);
}

/* Overwrites one value of an existing 3-D dataset. */
static void poke(hid_t file, const char *path, hid_t type, hsize_t z, hsize_t y, hsize_t x, const void *value)
{
    hid_t ds = H5Dopen2(file, path, H5P_DEFAULT);
    ck_assert_int_ge(ds, 0);
    hid_t fspace = H5Dget_space(ds);
    hsize_t start[3] = {z, y, x}, one[3] = {1, 1, 1};
    H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, NULL, one, NULL);
    hid_t mspace = H5Screate_simple(3, one, NULL);
    ck_assert_int_ge(H5Dwrite(ds, type, mspace, fspace, H5P_DEFAULT, value), 0);
    H5Sclose(mspace);
    H5Sclose(fspace);
    H5Dclose(ds);
}

/* Loading fails with `want`; the message starts with the file path and
 * names what is wrong (`needle`, and `needle2` when not NULL). */
static void expect_load_fail(const char *path, const snow_load_def *def, snow_status want,
                             const char *needle, const char *needle2)
{
    snow_grid *g = (snow_grid *)&g; /* must be reset to NULL */
    snow_status rc = snow_grid_load(path, def, &g);
    const char *msg = snow_last_error();
    if (getenv("SNOW_TEST_VERBOSE") != NULL) printf("%s: %s\n", snow_status_name(rc), msg);
    if (rc != want || strncmp(msg, path, strlen(path)) != 0 || strstr(msg, needle) == NULL
        || (needle2 != NULL && strstr(msg, needle2) == NULL))
        ck_abort_msg("load '%s': got %s \"%s\"; wanted %s naming '%s'%s%s", path, snow_status_name(rc), msg,
                     snow_status_name(want), needle, needle2 ? " and " : "", needle2 ? needle2 : "");
    ck_assert_ptr_null(g);
    assert_no_open_ids();
}

/* A good file changed by `edit` must fail to load as stated. */
typedef void (*edit_fn)(hid_t file);

static void expect_edit_fails(const char *path, edit_fn edit, snow_status want, const char *needle,
                              const char *needle2)
{
    save_good(path);
    hid_t f = open_rw(path);
    edit(f);
    close_file(f);
    expect_load_fail(path, NULL, want, needle, needle2);
    unlink(path);
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    ck_assert_ptr_nonnull(f);
    fputs(text, f);
    fclose(f);
}

/* Number of entries in a folder other than "." and "..". */
static int folder_entries(const char *dir)
{
    DIR *d = opendir(dir);
    ck_assert_ptr_nonnull(d);
    int n = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL;)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0) ++n;
    closedir(d);
    return n;
}

/* An empty scratch folder. */
static void fresh_folder(const char *dir)
{
    DIR *d = opendir(dir);
    if (d != NULL) {
        char path[512];
        for (struct dirent *e; (e = readdir(d)) != NULL;) {
            if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
            snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
            unlink(path);
        }
        closedir(d);
    } else {
        ck_assert_int_eq(mkdir(dir, 0777), 0);
    }
}

static void assert_same_history(const snow_grid *a, const snow_grid *b)
{
    ck_assert_int_eq(snow_grid_history_count(a), snow_grid_history_count(b));
    for (int i = 0; i < snow_grid_history_count(a); ++i) {
        const snow_history_entry *ea = snow_grid_history_entry(a, i), *eb = snow_grid_history_entry(b, i);
        ck_assert_str_eq(snow_history_name(ea), snow_history_name(eb));
        ck_assert_int_eq(snow_history_attr_count(ea), snow_history_attr_count(eb));
        for (int k = 0; k < snow_history_attr_count(ea); ++k) {
            ck_assert_str_eq(snow_history_attr_key(ea, k), snow_history_attr_key(eb, k));
            ck_assert_int_eq(snow_history_attr_type(ea, k), snow_history_attr_type(eb, k));
            switch (snow_history_attr_type(ea, k)) {
            case SNOW_ATTR_INT:
                ck_assert_int_eq(snow_history_attr_int(ea, k), snow_history_attr_int(eb, k));
                break;
            case SNOW_ATTR_DOUBLE: {
                double va[16], vb[16];
                int na = snow_history_attr_doubles(ea, k, va, 16), nb = snow_history_attr_doubles(eb, k, vb, 16);
                ck_assert_int_eq(na, nb);
                ck_assert(na <= 16 && memcmp(va, vb, (size_t)na * sizeof(double)) == 0);
                break;
            }
            case SNOW_ATTR_STRING:
                ck_assert_str_eq(snow_history_attr_string(ea, k), snow_history_attr_string(eb, k));
                break;
            }
        }
    }
}

static void assert_same_grid(const snow_grid *a, const snow_grid *b)
{
    int ax, ay, az, bx, by, bz;
    snow_grid_shape(a, &ax, &ay, &az);
    snow_grid_shape(b, &bx, &by, &bz);
    ck_assert(ax == bx && ay == by && az == bz);
    size_t n = (size_t)snow_grid_voxel_count(a);
    ck_assert(snow_grid_voxel_size(a) == snow_grid_voxel_size(b));
    double oa[3], ob[3];
    snow_grid_origin(a, oa);
    snow_grid_origin(b, ob);
    ck_assert(memcmp(oa, ob, sizeof oa) == 0);
    ck_assert(snow_grid_time(a) == snow_grid_time(b));
    ck_assert_int_eq(snow_grid_step(a), snow_grid_step(b));
    ck_assert(memcmp(snow_grid_material_const(a), snow_grid_material_const(b), n) == 0);
    const float *ta = snow_grid_temperature_const(a), *tb = snow_grid_temperature_const(b);
    ck_assert((ta == NULL) == (tb == NULL));
    if (ta) ck_assert(memcmp(ta, tb, n * sizeof(float)) == 0);
    const uint32_t *da = snow_grid_deposit_step_const(a), *db = snow_grid_deposit_step_const(b);
    ck_assert((da == NULL) == (db == NULL));
    if (da) ck_assert(memcmp(da, db, n * sizeof(uint32_t)) == 0);
    ck_assert_int_eq(snow_grid_array_count(a), snow_grid_array_count(b));
    for (int i = 0; i < snow_grid_array_count(a); ++i) {
        const char *path = snow_grid_array_path(a, i);
        ck_assert_str_eq(path, snow_grid_array_path(b, i)); /* order kept too */
        snow_dtype ta_, tb_;
        int na, nb;
        int64_t sa[4], sb[4];
        const void *pa = snow_grid_array(a, path, &ta_, &na, sa);
        const void *pb = snow_grid_array(b, path, &tb_, &nb, sb);
        ck_assert(ta_ == tb_ && na == nb);
        int64_t count = 1;
        for (int k = 0; k < na; ++k) {
            ck_assert_int_eq(sa[k], sb[k]);
            count *= sa[k];
        }
        if (count > 0) ck_assert(memcmp(pa, pb, (size_t)count * snow_dtype_size(ta_)) == 0);
    }
    assert_same_history(a, b);
}

static snow_grid *load_ok(const char *path)
{
    snow_grid *g = NULL;
    snow_status rc = snow_grid_load(path, NULL, &g);
    if (rc != SNOW_OK) ck_abort_msg("load '%s': %s %s", path, snow_status_name(rc), snow_last_error());
    assert_no_open_ids();
    return g;
}

/* ---- round trips ---- */

START_TEST(round_trip_is_exact)
{
    const char *path = SNOW_TEST_PATH("io_round_trip.h5");
    snow_grid_def def = snow_grid_def_default();
    def.nx = 5;
    def.ny = 4;
    def.nz = 3;
    def.voxel_size = 0.025;
    def.origin[0] = 1.5;
    def.origin[1] = -2.25;
    def.origin[2] = 0.1; /* not exact in binary: must survive bit for bit */
    snow_grid *g;
    ck_assert_int_eq(snow_grid_create(&def, &g), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_clock(g, 3600.123456789, 42), SNOW_OK);
    ck_assert_int_eq(snow_grid_add_temperature(g, 0.0f), SNOW_OK);
    ck_assert_int_eq(snow_grid_add_deposit_step(g), SNOW_OK);
    for (int64_t i = 0; i < snow_grid_voxel_count(g); ++i) {
        snow_grid_material(g)[i] = (uint8_t)(i % 4);
        snow_grid_temperature(g)[i] = -20.0f + 0.37f * (float)i;
        snow_grid_deposit_step(g)[i] = (uint32_t)(i * 7) + (i == 5 ? 4000000000u : 0u);
    }
    float pos[6][3];
    for (int i = 0; i < 6; ++i)
        for (int k = 0; k < 3; ++k) pos[i][k] = 0.1f * (float)(i * 3 + k);
    const double radius[4] = {0.5, 1.0 / 3.0, 2.0, -0.0};
    const uint8_t flags[4] = {0, 1, 255, 7};
    const int32_t ids[2][2] = {{-1, 2}, {INT32_MIN, INT32_MAX}};
    const int64_t big[1][1][2][3] = {{{{INT64_MIN, -1, 0}, {1, 2, INT64_MAX}}}};
    const uint32_t u[3] = {0, 1, UINT32_MAX};
    int64_t s_pos[2] = {6, 3}, s_none[2] = {0, 3}, s4[1] = {4}, s22[2] = {2, 2}, s_big[4] = {1, 1, 2, 3}, s3[1] = {3};
    ck_assert_int_eq(snow_grid_set_array(g, "drops/position", SNOW_DTYPE_F32, 2, s_pos, pos), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_array(g, "drops/velocity", SNOW_DTYPE_F32, 2, s_none, NULL), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_array(g, "vortices/radius", SNOW_DTYPE_F64, 1, s4, radius), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_array(g, "vortices/flags", SNOW_DTYPE_U8, 1, s4, flags), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_array(g, "vortices/ids", SNOW_DTYPE_I32, 2, s22, ids), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_array(g, "misc/big", SNOW_DTYPE_I64, 4, s_big, big), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_array(g, "Misc/u", SNOW_DTYPE_U32, 1, s3, u), SNOW_OK);

    snow_history_entry *e;
    const double vals[3] = {1.0, -2.5, 1e-300};
    ck_assert_int_eq(snow_grid_history_append(g, "fall", &e), SNOW_OK);
    ck_assert_int_eq(snow_history_set_int(e, "seed", -5), SNOW_OK);
    ck_assert_int_eq(snow_history_set_int(e, "big", INT64_MAX), SNOW_OK);
    ck_assert_int_eq(snow_history_set_double(e, "dt", 0.1), SNOW_OK);
    ck_assert_int_eq(snow_history_set_doubles(e, "wind", 3, vals), SNOW_OK);
    ck_assert_int_eq(snow_history_set_string(e, "note", "snow \xc3\xa9t\xc3\xa9, \"quoted\""), SNOW_OK);
    ck_assert_int_eq(snow_history_set_string(e, "empty", ""), SNOW_OK);
    ck_assert_int_eq(snow_grid_history_append(g, "melt", &e), SNOW_OK);
    ck_assert_int_eq(snow_history_set_int(e, "a_last_key", 1), SNOW_OK); /* order is creation, not names */
    ck_assert_int_eq(snow_history_set_double(e, "A_first", 2.0), SNOW_OK);

    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK);
    assert_no_open_ids();
    snow_grid *back = load_ok(path);
    assert_same_grid(g, back);
    /* A contained load copies the child's grid through a pipe: every array kind and history
     * value kind (io_contain_wire.c) must arrive bit for bit. */
    snow_grid *copied = NULL;
    ck_assert_int_eq(snow_grid_load_contained(path, NULL, NULL, &copied), SNOW_OK);
    assert_same_grid(g, copied);
    snow_grid_free(copied);

    /* Saving what was loaded gives the same scene again. */
    ck_assert_int_eq(snow_grid_save(back, path), SNOW_OK);
    snow_grid *again = load_ok(path);
    assert_same_grid(g, again);
    snow_grid_free(again);
    snow_grid_free(back);
    snow_grid_free(g);
    unlink(path);
}
END_TEST

START_TEST(round_trip_without_optional_parts)
{
    const char *path = SNOW_TEST_PATH("io_minimal.h5");
    snow_grid *g = test_grid_new(1, 1, 1, 0.02);
    snow_grid_material(g)[0] = SNOW_SNOW;
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK);
    snow_grid *back = load_ok(path);
    assert_same_grid(g, back);
    ck_assert_ptr_null(snow_grid_temperature_const(back));
    ck_assert_ptr_null(snow_grid_deposit_step_const(back));
    ck_assert_int_eq(snow_grid_array_count(back), 0);
    ck_assert_int_eq(snow_grid_history_count(back), 0);
    snow_grid_free(back);
    snow_grid_free(g);
    unlink(path);
}
END_TEST

/* A grid of random material codes and temperatures: `levels` values `step` apart, from 0 down. */
static snow_grid *random_grid(int nx, int ny, int nz, uint64_t seed, int levels, float step)
{
    snow_grid *g = test_grid_new(nx, ny, nz, 0.02);
    ck_assert_int_eq(snow_grid_add_temperature(g, 0.0f), SNOW_OK);
    uint64_t s = seed;
    for (int64_t i = 0; i < snow_grid_voxel_count(g); ++i) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        snow_grid_material(g)[i] = (uint8_t)((s >> 33) % 4);
        snow_grid_temperature(g)[i] = (float)((s >> 40) % (uint64_t)levels) * -step;
    }
    return g;
}

/* Saved to `path` and loaded, g comes back the same. */
static void assert_round_trip(const snow_grid *g, const char *path)
{
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK);
    snow_grid *back = load_ok(path);
    assert_same_grid(g, back);
    snow_grid_free(back);
}

/* Several chunks per dataset (f32 slabs larger than one chunk). */
START_TEST(round_trip_many_chunks)
{
    const char *path = SNOW_TEST_PATH("io_chunks.h5");
    snow_grid *g = random_grid(300, 257, 9, 12345, 1000, 0.01f);
    assert_round_trip(g, path);
    snow_grid_free(g);
    unlink(path);
}
END_TEST

/* Chunks that reach past the array on one axis or two, in four element
 * sizes, each compressed on its own thread (io_chunks.c), with one and two
 * threads: the writer's chunks are read back through HDF5's own filters,
 * and a chunk shuffled, cut or placed wrongly comes back as other values.
 * (Arrays of at most 2.4 MB: a larger block freed would raise glibc's mmap
 * threshold for the tests after this one in the same process, and the
 * parent's free heap then lets contained_load_rules' child load past its
 * budget.) */
START_TEST(round_trip_edge_chunks)
{
    const char *path = SNOW_TEST_PATH("io_edge_chunks.h5");
    snow_grid *g = random_grid(40, 30, 20, 777, 100000, 1e-3f);
    /* f64 slabs of 200 x 700 are 1.1 MB: chunks of 1 x 187 x 700, the second axis cut at 200;
     * u8 slabs of 22.5 kB: chunks of 46, the second holding 4 of the 50; f32 rows of 1.2 MB
     * split along their last axis: chunks of 1 x 1 x 262144 */
    enum { A = 2, B = 200, C = 700, P = 50, Q = 150, L = 300000 };
    double *wide = malloc(sizeof(double) * A * B * C);
    uint8_t *bytes = malloc((size_t)P * Q * Q);
    float *row = malloc(sizeof(float) * 2 * L);
    int64_t *small = malloc(sizeof(int64_t) * 3 * 7 * 11 * 13);
    ck_assert(wide != NULL && bytes != NULL && row != NULL && small != NULL);
    for (int64_t i = 0; i < (int64_t)A * B * C; ++i) wide[i] = sin(0.001 * (double)i) * 1e3;
    for (int64_t i = 0; i < (int64_t)P * Q * Q; ++i) bytes[i] = (uint8_t)(i * 131 >> 3);
    for (int64_t i = 0; i < 2 * L; ++i) row[i] = (float)i * 0.25f - 7.0f;
    for (int i = 0; i < 3 * 7 * 11 * 13; ++i) small[i] = (int64_t)((uint64_t)i * 0x9E3779B97F4A7C15ull) - 5000;
    const int64_t s_wide[3] = {A, B, C}, s_bytes[3] = {P, Q, Q}, s_row[3] = {2, 1, L}, s_small[4] = {3, 7, 11, 13};
    ck_assert_int_eq(snow_grid_set_array(g, "melt/wide", SNOW_DTYPE_F64, 3, s_wide, wide), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_array(g, "misc/bytes", SNOW_DTYPE_U8, 3, s_bytes, bytes), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_array(g, "misc/row", SNOW_DTYPE_F32, 3, s_row, row), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_array(g, "misc/small", SNOW_DTYPE_I64, 4, s_small, small), SNOW_OK);
    free(wide);
    free(bytes);
    free(row);
    free(small);
    const int threads = omp_get_max_threads();
    for (int t = 1; t <= 2; ++t) {
        omp_set_num_threads(t);
        assert_round_trip(g, path);
    }
    omp_set_num_threads(threads);
    snow_grid_free(g);
    unlink(path);
}
END_TEST

/* More than ten entries: name order would put 10_x before 2_x. */
START_TEST(history_keeps_its_order)
{
    const char *path = SNOW_TEST_PATH("io_history.h5");
    snow_grid *g = test_grid_new(2, 2, 2, 0.02);
    for (int i = 0; i < 12; ++i) {
        snow_history_entry *e;
        ck_assert_int_eq(snow_grid_history_append(g, i % 2 ? "melt" : "accumulate", &e), SNOW_OK);
        ck_assert_int_eq(snow_history_set_int(e, "index", i), SNOW_OK);
    }
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK);
    snow_grid *back = load_ok(path);
    assert_same_grid(g, back);
    ck_assert_str_eq(snow_history_name(snow_grid_history_entry(back, 11)), "11_melt");
    snow_grid_free(back);
    snow_grid_free(g);
    unlink(path);
}
END_TEST

/* ---- the file as other HDF5 readers see it ---- */

static void assert_attr(hid_t loc, const char *name, H5T_class_t cls, int64_t elements)
{
    ck_assert_int_gt(H5Aexists(loc, name), 0);
    hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
    hid_t t = H5Aget_type(a), s = H5Aget_space(a);
    ck_assert_int_eq(H5Tget_class(t), cls);
    ck_assert_int_eq(H5Sget_simple_extent_npoints(s), elements);
    if (elements == 1) ck_assert_int_eq(H5Sget_simple_extent_type(s), H5S_SCALAR);
    H5Sclose(s);
    H5Tclose(t);
    H5Aclose(a);
}

static void assert_dataset(hid_t file, const char *path, H5T_class_t cls, size_t size, int chunked)
{
    hid_t ds = H5Dopen2(file, path, H5P_DEFAULT);
    ck_assert_int_ge(ds, 0);
    hid_t t = H5Dget_type(ds), dcpl = H5Dget_create_plist(ds);
    ck_assert_int_eq(H5Tget_class(t), cls);
    ck_assert_uint_eq(H5Tget_size(t), size);
    ck_assert_int_eq(H5Pget_layout(dcpl), chunked ? H5D_CHUNKED : H5D_CONTIGUOUS);
    if (chunked) {
        int found = 0;
        for (int i = 0; i < H5Pget_nfilters(dcpl); ++i) {
            unsigned flags, config;
            size_t nvals = 0;
            H5Z_filter_t f = H5Pget_filter2(dcpl, (unsigned)i, &flags, &nvals, NULL, 0, NULL, &config);
            found |= f == H5Z_FILTER_DEFLATE ? 1 : f == H5Z_FILTER_SHUFFLE ? 2 : 0;
        }
        ck_assert_int_eq(found, 3);
    }
    H5Pclose(dcpl);
    H5Tclose(t);
    H5Dclose(ds);
}

static char *read_vlen_string(hid_t loc, const char *name)
{
    hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
    hid_t t = H5Aget_type(a);
    ck_assert_int_gt(H5Tis_variable_str(t), 0);
    char *raw = NULL;
    ck_assert_int_ge(H5Aread(a, t, &raw), 0);
    char *copy = malloc(strlen(raw) + 1);
    strcpy(copy, raw);
    H5free_memory(raw);
    H5Tclose(t);
    H5Aclose(a);
    return copy;
}

START_TEST(file_layout_for_other_readers)
{
    const char *path = SNOW_TEST_PATH("io_layout.h5");
    snow_grid *g = test_grid_new(3, 4, 5, 0.02);
    ck_assert_int_eq(snow_grid_add_temperature(g, 1.0f), SNOW_OK);
    ck_assert_int_eq(snow_grid_add_deposit_step(g), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_clock(g, 12.5, 3), SNOW_OK);
    const int64_t none[2] = {0, 3}, some[2] = {2, 3};
    const float xyz[6] = {0};
    ck_assert_int_eq(snow_grid_set_array(g, "drops/velocity", SNOW_DTYPE_F32, 2, none, NULL), SNOW_OK);
    ck_assert_int_eq(snow_grid_set_array(g, "drops/position", SNOW_DTYPE_F32, 2, some, xyz), SNOW_OK);
    snow_history_entry *e;
    ck_assert_int_eq(snow_grid_history_append(g, "scene", &e), SNOW_OK);
    ck_assert_int_eq(snow_history_set_doubles(e, "size", 2, (const double[]){1, 2}), SNOW_OK);
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK);
    snow_grid_free(g);

    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    ck_assert_int_ge(f, 0);
    assert_attr(f, "format", H5T_STRING, 1);
    assert_attr(f, "format_version", H5T_INTEGER, 1);
    assert_attr(f, "libsnow_version", H5T_STRING, 1);
    assert_attr(f, "voxel_size", H5T_FLOAT, 1);
    assert_attr(f, "origin", H5T_FLOAT, 3);
    assert_attr(f, "time", H5T_FLOAT, 1);
    assert_attr(f, "step", H5T_INTEGER, 1);
    char *format = read_vlen_string(f, "format"), *version = read_vlen_string(f, "libsnow_version");
    ck_assert_str_eq(format, "libsnow-scene");
    ck_assert_str_eq(version, snow_version());
    free(format);
    free(version);
    int64_t fv = 0, step = 0;
    double t = 0;
    hid_t a = H5Aopen(f, "format_version", H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_INT64, &fv);
    H5Aclose(a);
    a = H5Aopen(f, "step", H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_INT64, &step);
    H5Aclose(a);
    a = H5Aopen(f, "time", H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_DOUBLE, &t);
    H5Aclose(a);
    ck_assert_int_eq(fv, 1);
    ck_assert_int_eq(step, 3);
    ck_assert(t == 12.5);

    assert_dataset(f, "/voxels/material", H5T_INTEGER, 1, 1);
    assert_dataset(f, "/voxels/temperature", H5T_FLOAT, 4, 1);
    assert_dataset(f, "/voxels/deposit_step", H5T_INTEGER, 4, 1);
    assert_dataset(f, "/drops/position", H5T_FLOAT, 4, 1);
    assert_dataset(f, "/drops/velocity", H5T_FLOAT, 4, 0); /* zero-sized: not chunked */
    hid_t ds = H5Dopen2(f, "/voxels/material", H5P_DEFAULT), space = H5Dget_space(ds);
    hsize_t dims[3];
    ck_assert_int_eq(H5Sget_simple_extent_dims(space, dims, NULL), 3);
    ck_assert(dims[0] == 5 && dims[1] == 4 && dims[2] == 3); /* [nz, ny, nx] */
    H5Sclose(space);
    H5Dclose(ds);
    hid_t h = H5Gopen2(f, "/history/0_scene", H5P_DEFAULT);
    ck_assert_int_ge(h, 0);
    assert_attr(h, "stage", H5T_STRING, 1);
    assert_attr(h, "size", H5T_FLOAT, 2);
    H5Gclose(h);
    H5Fclose(f);
    assert_no_open_ids();
    unlink(path);
}
END_TEST

/* ---- atomic writes and output paths ---- */

START_TEST(save_leaves_no_temporary)
{
    const char *dir = SNOW_TEST_PATH("io_atomic");
    char path[256];
    fresh_folder(dir);
    snprintf(path, sizeof path, "%s/scene.h5", dir);
    snow_grid *g = test_grid_new(3, 3, 3, 0.02);
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK);
    ck_assert_int_eq(folder_entries(dir), 1);
    struct stat st;
    mode_t mask = umask(0);
    umask(mask);
    ck_assert_int_eq(stat(path, &st), 0);
    ck_assert_int_eq(st.st_mode & 0777, 0666 & ~mask); /* as a plain new file, not mkstemp's 0600 */
    snow_grid_material(g)[4] = SNOW_OBJECT;
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK); /* over an existing file */
    ck_assert_int_eq(folder_entries(dir), 1);
    snow_grid *back = load_ok(path);
    ck_assert_int_eq(snow_grid_material(back)[4], SNOW_OBJECT);
    snow_grid_free(back);
    snow_grid_free(g);
    unlink(path);
    rmdir(dir);
}
END_TEST

START_TEST(failed_save_leaves_nothing)
{
    const char *dir = SNOW_TEST_PATH("io_failed");
    char path[256];
    fresh_folder(dir);
    snprintf(path, sizeof path, "%s/scene.h5", dir);

    /* Into a missing folder: refused before any work, nothing created. */
    snow_grid *g = test_grid_new(2, 2, 2, 0.02);
    const char *missing = SNOW_TEST_PATH("io_no_such_folder/scene.h5");
    ck_assert_int_eq(snow_grid_save(g, missing), SNOW_ERR_IO);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), missing));
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "does not exist"));
    ck_assert_int_ne(access(missing, F_OK), 0);

    /* Failing half-way (two history entries of one name cannot both be
     * HDF5 groups): the temporary is removed and an older file survives. */
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK);
    snow_grid *bad = test_grid_new(2, 2, 2, 0.02);
    snow_grid_material(bad)[0] = SNOW_SNOW;
    snow_history_entry *e;
    ck_assert_int_eq(snow_history_adopt(bad, "0_same", &e), SNOW_OK);
    ck_assert_int_eq(snow_history_adopt(bad, "0_same", &e), SNOW_OK);
    ck_assert_int_eq(snow_grid_save(bad, path), SNOW_ERR_IO);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), path));
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "/history/0_same"));
    assert_no_open_ids();
    ck_assert_int_eq(folder_entries(dir), 1);
    snow_grid *old = load_ok(path);
    ck_assert_int_eq(snow_grid_material(old)[0], SNOW_AIR);
    snow_grid_free(old);
    unlink(path);
    ck_assert_int_eq(snow_grid_save(bad, path), SNOW_ERR_IO);
    ck_assert_int_eq(folder_entries(dir), 0);
    snow_grid_free(bad);
    snow_grid_free(g);
    rmdir(dir);
}
END_TEST

START_TEST(output_path_checks)
{
    const char *dir = SNOW_TEST_PATH("io_outdir");
    fresh_folder(dir);
    char path[256];
    snprintf(path, sizeof path, "%s/x.h5", dir);
    ck_assert_int_eq(snow_check_output_path(path), SNOW_OK);
    ck_assert_int_eq(snow_check_output_path("plain_name.h5"), SNOW_OK);

    const char *missing = SNOW_TEST_PATH("io_missing_dir/b.h5");
    char want[256];
    snprintf(want, sizeof want, "output path '%s': folder '%s' does not exist", missing,
             SNOW_TEST_PATH("io_missing_dir"));
    ck_assert_int_eq(snow_check_output_path(missing), SNOW_ERR_IO);
    ck_assert_str_eq(snow_last_error(), want);

    ck_assert_int_eq(snow_check_output_path(dir), SNOW_ERR_IO); /* a folder */
    ck_assert_ptr_nonnull(strstr(snow_last_error(), dir));
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "is a folder"));

    /* A path through a file, not a folder. */
    char through[300];
    snprintf(through, sizeof through, "%s/x.h5", path);
    write_text(path, "x");
    ck_assert_int_eq(snow_check_output_path(through), SNOW_ERR_IO);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), through));
    unlink(path);

    /* Not over a device or other special file. */
    ck_assert_int_eq(snow_check_output_path("/dev/null"), SNOW_ERR_IO);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "not a regular file"));

    if (geteuid() != 0) { /* root may write anywhere */
        ck_assert_int_eq(chmod(dir, 0500), 0);
        ck_assert_int_eq(snow_check_output_path(path), SNOW_ERR_IO);
        ck_assert_ptr_nonnull(strstr(snow_last_error(), "not writable"));
        chmod(dir, 0700);
    }
    ck_assert_int_eq(snow_check_output_path(NULL), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_grid_save(NULL, path), SNOW_ERR_ARGUMENT);
    rmdir(dir);
}
END_TEST

/* ---- defs ---- */

START_TEST(load_def_rules)
{
    snow_load_def def = snow_load_def_default();
    ck_assert_int_eq(def.max_voxels, SNOW_GRID_MAX_VOXELS_DEFAULT);
    const char *path = SNOW_TEST_PATH("io_def.h5");
    save_good(path);
    snow_load_def raw;
    memset(&raw, 0, sizeof raw);
    raw.max_voxels = 1000;
    snow_grid *g = (snow_grid *)&raw;
    ck_assert_int_eq(snow_grid_load(path, &raw, &g), SNOW_ERR_DEF);
    ck_assert_ptr_null(g);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "snow_load_def"));
    def.max_voxels = 0;
    ck_assert_int_eq(snow_grid_load(path, &def, &g), SNOW_ERR_ARGUMENT);
    def.max_voxels = 64; /* exactly the file's 4x4x4 */
    ck_assert_int_eq(snow_grid_load(path, &def, &g), SNOW_OK);
    snow_grid_free(g);
    ck_assert_int_eq(snow_grid_load(path, NULL, NULL), SNOW_ERR_ARGUMENT);
    unlink(path);
}
END_TEST

/* ---- HDF5's error printing stays as the host set it ---- */

static int host_handler_calls;

static herr_t host_handler(hid_t stack, void *data)
{
    (void)stack;
    (void)data;
    ++host_handler_calls;
    return 0;
}

START_TEST(hdf5_printing_is_restored)
{
    H5E_auto2_t old_func;
    void *old_data;
    H5Eget_auto2(H5E_DEFAULT, &old_func, &old_data);
    ck_assert_int_ge(H5Eset_auto2(H5E_DEFAULT, host_handler, &host_handler_calls), 0);
    host_handler_calls = 0;

    const char *path = SNOW_TEST_PATH("io_quiet.h5");
    save_good(path);
    hid_t f = open_rw(path);
    ck_assert_int_ge(H5Ldelete(f, "/voxels/material", H5P_DEFAULT), 0);
    close_file(f);
    expect_load_fail(path, NULL, SNOW_ERR_FORMAT, "/voxels/material", "missing");
    snow_grid *g = test_grid_new(1, 1, 1, 0.02);
    snow_history_entry *e;
    snow_history_adopt(g, "0_x", &e);
    snow_history_adopt(g, "0_x", &e);
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_ERR_IO);
    snow_grid_free(g);
    ck_assert_int_eq(host_handler_calls, 0);

    H5E_auto2_t now_func;
    void *now_data;
    H5Eget_auto2(H5E_DEFAULT, &now_func, &now_data);
    ck_assert(now_func == host_handler && now_data == &host_handler_calls);
    H5Eset_auto2(H5E_DEFAULT, old_func, old_data);
    unlink(path);
}
END_TEST

/* ---- the file itself ---- */

START_TEST(missing_file)
{
    const char *path = SNOW_TEST_PATH("io_does_not_exist.h5");
    unlink(path);
    expect_load_fail(path, NULL, SNOW_ERR_IO, "No such file", NULL);
}
END_TEST

START_TEST(zero_byte_file)
{
    const char *path = SNOW_TEST_PATH("io_empty.h5");
    write_text(path, "");
    expect_load_fail(path, NULL, SNOW_ERR_FORMAT, "empty", "0 bytes");
    unlink(path);
}
END_TEST

START_TEST(text_file)
{
    const char *path = SNOW_TEST_PATH("io_text.h5");
    write_text(path, "this is not a scene\n");
    expect_load_fail(path, NULL, SNOW_ERR_FORMAT, "not an HDF5 file", NULL);
    unlink(path);
}
END_TEST

START_TEST(folder_or_unreadable_file)
{
    const char *dir = SNOW_TEST_PATH("io_a_folder.h5");
    fresh_folder(dir);
    expect_load_fail(dir, NULL, SNOW_ERR_IO, "folder", NULL);
    rmdir(dir);
    if (geteuid() != 0) {
        const char *path = SNOW_TEST_PATH("io_unreadable.h5");
        save_good(path);
        chmod(path, 0);
        expect_load_fail(path, NULL, SNOW_ERR_IO, "Permission denied", NULL);
        unlink(path);
    }
}
END_TEST

/* ---- root attributes ---- */

static void drop_format(hid_t f) { drop_attr(f, "format"); }
static void other_format(hid_t f) { put_fixed_string(f, "format", "other-scene"); }
static void drop_version(hid_t f) { drop_attr(f, "format_version"); }
static void version_2(hid_t f) { put_i64(f, "format_version", 2); }
static void version_float(hid_t f) { put_f64(f, "format_version", 1.0); }
static void drop_voxel_size(hid_t f) { drop_attr(f, "voxel_size"); }
static void voxel_size_string(hid_t f) { put_fixed_string(f, "voxel_size", "0.02"); }
static void voxel_size_negative(hid_t f) { put_f64(f, "voxel_size", -0.02); }
static void voxel_size_nan(hid_t f) { put_f64(f, "voxel_size", NAN); }
static void origin_two(hid_t f) { put_attr(f, "origin", H5T_NATIVE_DOUBLE, 2, (const double[]){0, 0}); }
static void origin_inf(hid_t f) { put_attr(f, "origin", H5T_NATIVE_DOUBLE, 3, (const double[]){0, INFINITY, 0}); }
static void drop_time(hid_t f) { drop_attr(f, "time"); }
static void time_inf(hid_t f) { put_f64(f, "time", -INFINITY); }
static void step_negative(hid_t f) { put_i64(f, "step", -1); }
static void step_float(hid_t f) { put_f64(f, "step", 3.0); }

START_TEST(bad_root_attributes)
{
    const char *p = SNOW_TEST_PATH("io_bad_root.h5");
    expect_edit_fails(p, drop_format, SNOW_ERR_FORMAT, "'format'", "missing");
    expect_edit_fails(p, other_format, SNOW_ERR_FORMAT, "'format'", "other-scene");
    expect_edit_fails(p, drop_version, SNOW_ERR_FORMAT, "'format_version'", "missing");
    expect_edit_fails(p, version_2, SNOW_ERR_FORMAT, "'format_version' is 2", "reads version 1");
    expect_edit_fails(p, version_float, SNOW_ERR_FORMAT, "'format_version'", "expected an integer");
    expect_edit_fails(p, drop_voxel_size, SNOW_ERR_FORMAT, "'voxel_size'", "missing");
    expect_edit_fails(p, voxel_size_string, SNOW_ERR_FORMAT, "'voxel_size'", "expected a float");
    expect_edit_fails(p, voxel_size_negative, SNOW_ERR_FORMAT, "'voxel_size'", "allowed range 0.001..1000 m");
    expect_edit_fails(p, voxel_size_nan, SNOW_ERR_FORMAT, "'voxel_size'", "not finite");
    expect_edit_fails(p, origin_two, SNOW_ERR_FORMAT, "'origin'", "2 values, expected 3");
    expect_edit_fails(p, origin_inf, SNOW_ERR_FORMAT, "'origin'", "not finite");
    expect_edit_fails(p, drop_time, SNOW_ERR_FORMAT, "'time'", "missing");
    expect_edit_fails(p, time_inf, SNOW_ERR_FORMAT, "'time'", "not finite");
    expect_edit_fails(p, step_negative, SNOW_ERR_FORMAT, "'step'", "allowed range 0..");
    expect_edit_fails(p, step_float, SNOW_ERR_FORMAT, "'step'", "expected an integer");
}
END_TEST

/* ---- /voxels/material ---- */

static void drop_material(hid_t f) { ck_assert_int_ge(H5Ldelete(f, "/voxels/material", H5P_DEFAULT), 0); }
static void drop_voxels(hid_t f) { ck_assert_int_ge(H5Ldelete(f, "/voxels", H5P_DEFAULT), 0); }

static void material_rank_2(hid_t f)
{
    const hsize_t dims[2] = {4, 4};
    put_dataset(f, "/voxels/material", H5T_NATIVE_UINT8, 2, dims, NULL, NULL);
}

static void material_zero_dim(hid_t f)
{
    const hsize_t dims[3] = {4, 0, 4};
    put_dataset(f, "/voxels/material", H5T_NATIVE_UINT8, 3, dims, NULL, NULL);
}

static void material_i16(hid_t f)
{
    const hsize_t dims[3] = {4, 4, 4};
    put_dataset(f, "/voxels/material", H5T_STD_I16LE, 3, dims, NULL, NULL);
}

static void material_f32(hid_t f)
{
    const hsize_t dims[3] = {4, 4, 4};
    put_dataset(f, "/voxels/material", H5T_IEEE_F32LE, 3, dims, NULL, NULL);
}

/* 2^21 per axis: each fits hsize_t, the product (2^63) overflows int64. */
static void material_overflow(hid_t f)
{
    const hsize_t dims[3] = {(hsize_t)1 << 21, (hsize_t)1 << 21, (hsize_t)1 << 21}, chunk[3] = {1, 1, 1024};
    put_dataset(f, "/voxels/material", H5T_NATIVE_UINT8, 3, dims, chunk, NULL);
}

/* 65536^3: every axis at the limit, 2^48 voxels over the default guard. */
static void material_huge(hid_t f)
{
    const hsize_t dims[3] = {65536, 65536, 65536}, chunk[3] = {1, 1, 65536};
    put_dataset(f, "/voxels/material", H5T_NATIVE_UINT8, 3, dims, chunk, NULL);
    ck_assert_int_ge(H5Ldelete(f, "/voxels/temperature", H5P_DEFAULT), 0);
    ck_assert_int_ge(H5Ldelete(f, "/voxels/deposit_step", H5P_DEFAULT), 0);
}

static void material_code_9(hid_t f)
{
    const uint8_t nine = 9;
    poke(f, "/voxels/material", H5T_NATIVE_UINT8, 2, 1, 3, &nine);
}

START_TEST(bad_material)
{
    const char *p = SNOW_TEST_PATH("io_bad_material.h5");
    expect_edit_fails(p, drop_material, SNOW_ERR_FORMAT, "/voxels/material", "missing");
    expect_edit_fails(p, drop_voxels, SNOW_ERR_FORMAT, "/voxels/material", "missing");
    expect_edit_fails(p, material_rank_2, SNOW_ERR_FORMAT, "/voxels/material: rank 2", "expected 3");
    expect_edit_fails(p, material_zero_dim, SNOW_ERR_FORMAT, "/voxels/material", "[4, 0, 4]");
    expect_edit_fails(p, material_i16, SNOW_ERR_FORMAT, "/voxels/material", "type i16");
    expect_edit_fails(p, material_f32, SNOW_ERR_FORMAT, "/voxels/material", "type f32");
    expect_edit_fails(p, material_overflow, SNOW_ERR_LIMIT, "/voxels/material", "2097152");
    expect_edit_fails(p, material_huge, SNOW_ERR_LIMIT, "/voxels/material", "memory limit");
    expect_edit_fails(p, material_code_9, SNOW_ERR_FORMAT, "/voxels/material: code 9",
                      "[z=2, y=1, x=3]");
}
END_TEST

START_TEST(exceeds_max_voxels)
{
    const char *p = SNOW_TEST_PATH("io_max_voxels.h5");
    save_good(p);
    snow_load_def def = snow_load_def_default();
    def.max_voxels = 63; /* the file holds 4x4x4 = 64 */
    expect_load_fail(p, &def, SNOW_ERR_LIMIT, "/voxels/material", "memory limit of 63");

    /* Extra arrays are guarded too: max_array_bytes for all of them together. */
    hid_t f = open_rw(p);
    const hsize_t dims[1] = {100}; /* 800 bytes */
    const double zeros[100] = {0};
    put_dataset(f, "/vortices/omega", H5T_NATIVE_DOUBLE, 1, dims, NULL, zeros);
    put_dataset(f, "/vortices/radius", H5T_NATIVE_DOUBLE, 1, dims, NULL, zeros);
    close_file(f);
    def.max_voxels = 64;
    def.max_array_bytes = 1599; /* one byte short of both */
    expect_load_fail(p, &def, SNOW_ERR_LIMIT, "/vortices/radius", "max_array_bytes = 1599");
    def.max_array_bytes = 1600;
    snow_grid *g = NULL;
    ck_assert_int_eq(snow_grid_load(p, &def, &g), SNOW_OK);
    snow_grid_free(g);
    def.max_array_bytes = -1;
    ck_assert_int_eq(snow_grid_load(p, &def, &g), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "max_array_bytes = -1 is outside the allowed range 0.."));
    unlink(p);
}
END_TEST

/* ---- temperature and deposit steps ---- */

static void temperature_shape(hid_t f)
{
    const hsize_t dims[3] = {4, 4, 5};
    put_dataset(f, "/voxels/temperature", H5T_NATIVE_FLOAT, 3, dims, NULL, NULL);
}

static void temperature_rank_2(hid_t f)
{
    const hsize_t dims[2] = {16, 4};
    put_dataset(f, "/voxels/temperature", H5T_NATIVE_FLOAT, 2, dims, NULL, NULL);
}

static void temperature_int(hid_t f)
{
    const hsize_t dims[3] = {4, 4, 4};
    put_dataset(f, "/voxels/temperature", H5T_NATIVE_INT32, 3, dims, NULL, NULL);
}

static void temperature_nan(hid_t f)
{
    const float v = NAN;
    poke(f, "/voxels/temperature", H5T_NATIVE_FLOAT, 3, 0, 1, &v);
}

static void temperature_inf(hid_t f)
{
    const float v = INFINITY;
    poke(f, "/voxels/temperature", H5T_NATIVE_FLOAT, 0, 2, 0, &v);
}

/* f64 beyond the f32 range must not be clipped silently. */
static void temperature_f64_huge(hid_t f)
{
    double v[64];
    for (int i = 0; i < 64; ++i) v[i] = i == 7 ? 1e300 : -1.0;
    const hsize_t dims[3] = {4, 4, 4};
    put_dataset(f, "/voxels/temperature", H5T_NATIVE_DOUBLE, 3, dims, NULL, v);
}

static void deposit_shape(hid_t f)
{
    const hsize_t dims[3] = {3, 4, 4};
    put_dataset(f, "/voxels/deposit_step", H5T_NATIVE_UINT32, 3, dims, NULL, NULL);
}

static void deposit_float(hid_t f)
{
    const hsize_t dims[3] = {4, 4, 4};
    put_dataset(f, "/voxels/deposit_step", H5T_NATIVE_FLOAT, 3, dims, NULL, NULL);
}

static void deposit_negative(hid_t f)
{
    int64_t v[64] = {0};
    v[10] = -3;
    const hsize_t dims[3] = {4, 4, 4};
    put_dataset(f, "/voxels/deposit_step", H5T_NATIVE_INT64, 3, dims, NULL, v);
}

START_TEST(bad_voxel_fields)
{
    const char *p = SNOW_TEST_PATH("io_bad_fields.h5");
    expect_edit_fails(p, temperature_shape, SNOW_ERR_FORMAT, "/voxels/temperature: shape [4, 4, 5]",
                      "/voxels/material [4, 4, 4]");
    expect_edit_fails(p, temperature_rank_2, SNOW_ERR_FORMAT, "/voxels/temperature: shape [16, 4]",
                      "[4, 4, 4]");
    expect_edit_fails(p, temperature_int, SNOW_ERR_FORMAT, "/voxels/temperature", "type i32");
    expect_edit_fails(p, temperature_nan, SNOW_ERR_FORMAT, "/voxels/temperature", "[z=3, y=0, x=1] is not finite");
    expect_edit_fails(p, temperature_inf, SNOW_ERR_FORMAT, "/voxels/temperature", "[z=0, y=2, x=0] is not finite");
    expect_edit_fails(p, temperature_f64_huge, SNOW_ERR_FORMAT, "/voxels/temperature", "does not fit f32");
    expect_edit_fails(p, deposit_shape, SNOW_ERR_FORMAT, "/voxels/deposit_step: shape [3, 4, 4]",
                      "/voxels/material [4, 4, 4]");
    expect_edit_fails(p, deposit_float, SNOW_ERR_FORMAT, "/voxels/deposit_step", "type f32");
    expect_edit_fails(p, deposit_negative, SNOW_ERR_FORMAT, "/voxels/deposit_step", "does not fit u32");
}
END_TEST

/* ---- extra arrays and history ---- */

static void array_i16(hid_t f)
{
    const hsize_t dims[1] = {3};
    put_dataset(f, "/drops/kind", H5T_STD_I16LE, 1, dims, NULL, NULL);
}

static void array_scalar(hid_t f)
{
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t g = H5Gcreate2(f, "/drops", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    hid_t ds = H5Dcreate2(g, "count", H5T_NATIVE_INT32, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ck_assert_int_ge(ds, 0);
    H5Dclose(ds);
    H5Gclose(g);
    H5Sclose(space);
}

static void array_bad_name(hid_t f)
{
    const hsize_t dims[1] = {2};
    put_dataset(f, "/drops/bad-name", H5T_NATIVE_FLOAT, 1, dims, NULL, NULL);
}

static void history_not_group(hid_t f)
{
    const hsize_t dims[1] = {2};
    put_dataset(f, "/history/0_fall", H5T_NATIVE_FLOAT, 1, dims, NULL, NULL);
}

static void history_compound_attr(hid_t f)
{
    hid_t g = H5Gcreate2(f, "/history/0_fall", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    hid_t t = H5Tcreate(H5T_COMPOUND, 8);
    H5Tinsert(t, "a", 0, H5T_NATIVE_DOUBLE);
    const double v = 1;
    put_attr(g, "pair", t, 0, &v);
    H5Tclose(t);
    H5Gclose(g);
}

START_TEST(bad_extra_arrays_are_refused)
{
    const char *p = SNOW_TEST_PATH("io_bad_extra.h5");
    expect_edit_fails(p, array_i16, SNOW_ERR_FORMAT, "/drops/kind", "type i16");
    expect_edit_fails(p, array_scalar, SNOW_ERR_FORMAT, "/drops/count", "rank 0");
    expect_edit_fails(p, array_bad_name, SNOW_ERR_FORMAT, "/drops/bad-name", "letters");
}
END_TEST

START_TEST(a_bad_history_is_refused)
{
    const char *p = SNOW_TEST_PATH("io_bad_history.h5");
    expect_edit_fails(p, history_not_group, SNOW_ERR_FORMAT, "/history/0_fall", "not a group");
    expect_edit_fails(p, history_compound_attr, SNOW_ERR_FORMAT, "/history/0_fall: attribute 'pair'",
                      "compound");
}
END_TEST

/* A file written by another tool: fixed-length strings, other integer and
 * float widths, f64 temperatures, i64 deposit steps, and /history without
 * creation order (entries sorted by their number, not their name). */
/* ---- hostile files (docs/security.md) ---- */

/* issue 17.1: a dataset whose bytes live in another local file. */
START_TEST(external_storage_is_refused)
{
    const char *p = SNOW_TEST_PATH("io_external.h5"), *secret = SNOW_TEST_PATH("io_secret.bin");
    write_text(secret, "root:x:0:0:root:/root:/bin/sh root:x:0:0:root:/root:/bin/sh");
    save_good(p);
    hid_t f = open_rw(p);
    const hsize_t dims[1] = {16};
    hid_t space = H5Screate_simple(1, dims, NULL);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    ck_assert_int_ge(H5Pset_external(dcpl, secret, 0, 16), 0);
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t ds = H5Dcreate2(f, "/misc/leak", H5T_STD_U8LE, space, lcpl, dcpl, H5P_DEFAULT);
    ck_assert_int_ge(ds, 0);
    H5Dclose(ds);
    H5Pclose(lcpl);
    H5Pclose(dcpl);
    H5Sclose(space);
    close_file(f);
    expect_load_fail(p, NULL, SNOW_ERR_FORMAT, "/misc/leak", "external raw storage");
    unlink(p);
    unlink(secret);
}
END_TEST

/* issue 17.2: one corrupted length in the global heap (under ASan this was
 * a heap-buffer-overflow inside H5Aread). */
START_TEST(corrupted_global_heap_is_refused)
{
    const char *p = SNOW_TEST_PATH("io_heap.h5");
    save_good(p); /* libsnow writes its strings variable-length: they live in a GCOL */
    FILE *f = fopen(p, "r+b");
    ck_assert_ptr_nonnull(f);
    static unsigned char buf[1 << 16];
    size_t n = fread(buf, 1, sizeof buf, f);
    long at = -1;
    for (size_t i = 0; i + 4 <= n && at < 0; ++i)
        if (memcmp(buf + i, "GCOL", 4) == 0) at = (long)i;
    ck_assert_int_gt(at, 0);
    /* The first object's size (after the 16-byte collection header). */
    const unsigned char big[8] = {0, 0, 0x10, 0, 0, 0, 0, 0}; /* 1 MiB */
    ck_assert_int_eq(fseek(f, at + 16 + 8, SEEK_SET), 0);
    ck_assert_int_eq(fwrite(big, 1, 8, f), 8);
    fclose(f);
    expect_load_fail(p, NULL, SNOW_ERR_FORMAT, "global heap collection", "1048576 bytes");
    unlink(p);
}
END_TEST

/* issue 17.3: a never-written dataset declares far more than it stores. */
START_TEST(amplification_is_refused)
{
    const char *p = SNOW_TEST_PATH("io_amplify.h5");
    save_good(p);
    hid_t f = open_rw(p);
    const hsize_t dims[1] = {(hsize_t)1 << 26}, chunk[1] = {1 << 16}; /* 64 MiB, nothing written */
    put_dataset(f, "/misc/big", H5T_STD_U8LE, 1, dims, chunk, NULL);
    close_file(f);
    expect_load_fail(p, NULL, SNOW_ERR_LIMIT, "/misc/big", "declares 67108864 bytes but stores only 0");
    unlink(p);
}
END_TEST

/* issues 17.4 / 18.9: out-of-range values and a clock that cannot advance. */
static void voxel_size_tiny(hid_t f) { put_f64(f, "voxel_size", 1e-300); }
static void voxel_size_micro(hid_t f) { put_f64(f, "voxel_size", 1e-6); }
static void origin_far(hid_t f) { put_attr(f, "origin", H5T_NATIVE_DOUBLE, 3, (const double[]){0, 0, 1e300}); }
static void step_max(hid_t f) { put_i64(f, "step", INT64_MAX); }
static void flakes_without_landed(hid_t f)
{
    const hsize_t d2[2] = {2, 3};
    const float zero[6] = {0};
    put_dataset(f, "/flakes/position", H5T_NATIVE_FLOAT, 2, d2, NULL, zero);
    put_dataset(f, "/flakes/velocity", H5T_NATIVE_FLOAT, 2, d2, NULL, zero);
}
static void flakes_nan_velocity(hid_t f)
{
    const hsize_t d2[2] = {2, 3}, d1[1] = {2};
    const float pos[6] = {0}, vel[6] = {0, 0, 0, 0, NAN, 0};
    const uint8_t landed[2] = {0, 1};
    put_dataset(f, "/flakes/position", H5T_NATIVE_FLOAT, 2, d2, NULL, pos);
    put_dataset(f, "/flakes/velocity", H5T_NATIVE_FLOAT, 2, d2, NULL, vel);
    put_dataset(f, "/flakes/landed", H5T_NATIVE_UINT8, 1, d1, NULL, landed);
}

START_TEST(bad_values_are_refused_at_load)
{
    const char *p = SNOW_TEST_PATH("io_bad_values.h5");
    expect_edit_fails(p, voxel_size_tiny, SNOW_ERR_FORMAT, "'voxel_size' = 1e-300", "allowed range");
    expect_edit_fails(p, voxel_size_micro, SNOW_ERR_FORMAT, "'voxel_size' = 1e-06", "allowed range");
    expect_edit_fails(p, origin_far, SNOW_ERR_FORMAT, "'origin' value 2", "allowed range");
    expect_edit_fails(p, step_max, SNOW_ERR_FORMAT, "'step' = 9223372036854775807", "cannot advance");
    expect_edit_fails(p, flakes_without_landed, SNOW_ERR_FORMAT, "/flakes/landed is missing", NULL);
    expect_edit_fails(p, flakes_nan_velocity, SNOW_ERR_FORMAT, "/flakes/velocity: flake 1 component 1", NULL);

    /* and the writer refuses what the reader would */
    snow_grid *g = test_grid_new(2, 2, 2, 0.02);
    ck_assert_int_eq(snow_grid_set_clock(g, 0.0, INT64_MAX), SNOW_OK);
    ck_assert_int_eq(snow_grid_save(g, p), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "outside the range a scene file allows"));
    ck_assert_int_ne(access(p, F_OK), 0);
    snow_grid_free(g);
}
END_TEST

/* issue 18.6: "1_melt", "2_melt" without "0_scene": the next is "3_melt". */
START_TEST(history_names_never_collide)
{
    snow_grid *g = test_grid_new(2, 2, 2, 0.02);
    snow_history_entry *e;
    ck_assert_int_eq(snow_history_adopt(g, "1_melt", &e), SNOW_OK);
    ck_assert_int_eq(snow_history_adopt(g, "2_melt", &e), SNOW_OK);
    ck_assert_int_eq(snow_grid_history_append(g, "melt", &e), SNOW_OK);
    ck_assert_str_eq(snow_history_name(e), "3_melt");
    const char *p = SNOW_TEST_PATH("io_history_names.h5");
    ck_assert_int_eq(snow_grid_save(g, p), SNOW_OK);
    snow_grid_free(g);
    unlink(p);
}
END_TEST

static mode_t mode_of(const char *path)
{
    struct stat st;
    ck_assert_int_eq(stat(path, &st), 0);
    return st.st_mode & 07777;
}

/* issues 18.3 and 18.5: never over the input; mode kept; read-only refused;
 * symlinks written through. */
START_TEST(replacing_outputs)
{
    const char *in = SNOW_TEST_PATH("io_rep_in.h5"), *hard = SNOW_TEST_PATH("io_rep_hard.h5"),
               *sym = SNOW_TEST_PATH("io_rep_sym.h5"), *out = SNOW_TEST_PATH("io_rep_out.h5");
    unlink(hard), unlink(sym), unlink(out);
    save_good(in);
    ck_assert_int_eq(link(in, hard), 0);
    ck_assert_int_eq(symlink("scratch_io_rep_in.h5", sym), 0);
    const char *same[] = {in, hard, sym};
    for (int i = 0; i < 3; ++i) {
        ck_assert_int_eq(snow_check_output_for_input(same[i], in), SNOW_ERR_ARGUMENT);
        ck_assert_ptr_nonnull(strstr(snow_last_error(), "is the input file"));
    }
    ck_assert_int_eq(snow_check_output_for_input(out, in), SNOW_OK); /* does not exist yet */
    save_good(out);
    ck_assert_int_eq(snow_check_output_for_input(out, in), SNOW_OK);

    ck_assert_int_eq(chmod(out, 0600), 0);
    save_good(out);
    ck_assert_uint_eq(mode_of(out), 0600);

    ck_assert_int_eq(chmod(out, 0444), 0);
    snow_grid *g = test_grid_new(2, 2, 2, 0.02);
    ck_assert_int_eq(snow_grid_save(g, out), SNOW_ERR_IO);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "read-only (mode 0444)"));
    ck_assert_int_eq(chmod(out, 0644), 0);

    /* through the symlink: the link stays, its target is replaced */
    ck_assert_int_eq(snow_grid_save(g, sym), SNOW_OK);
    struct stat st;
    ck_assert_int_eq(lstat(sym, &st), 0);
    ck_assert(S_ISLNK(st.st_mode));
    snow_grid *back = NULL;
    ck_assert_int_eq(snow_grid_load(in, NULL, &back), SNOW_OK);
    ck_assert_int_eq(snow_grid_voxel_count(back), 8);
    snow_grid_free(back);
    snow_grid_free(g);
    unlink(in), unlink(hard), unlink(sym), unlink(out);
    assert_no_open_ids();
}
END_TEST

START_TEST(foreign_file)
{
    const char *path = SNOW_TEST_PATH("io_foreign.h5");
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    ck_assert_int_ge(f, 0);
    put_fixed_string(f, "format", "libsnow-scene");
    const int32_t one = 1, step = 7;
    const float voxel = 0.5f;
    put_attr_as(f, "format_version", H5T_STD_I32BE, H5T_NATIVE_INT32, 0, &one);
    put_attr(f, "voxel_size", H5T_NATIVE_FLOAT, 0, &voxel);
    put_attr(f, "origin", H5T_NATIVE_DOUBLE, 3, (const double[]){1, 2, 3});
    put_f64(f, "time", 60.0);
    put_attr(f, "step", H5T_NATIVE_INT32, 0, &step);
    const hsize_t dims[3] = {2, 3, 4};
    uint8_t mat[24];
    double temp[24];
    int64_t dep[24];
    for (int i = 0; i < 24; ++i) {
        mat[i] = (uint8_t)(i % 4);
        temp[i] = -0.25 * i;
        dep[i] = 3 * i;
    }
    put_dataset(f, "/voxels/material", H5T_NATIVE_UINT8, 3, dims, NULL, mat);
    put_dataset_as(f, "/voxels/temperature", H5T_IEEE_F64BE, H5T_NATIVE_DOUBLE, 3, dims, NULL, temp);
    put_dataset(f, "/voxels/deposit_step", H5T_NATIVE_INT64, 3, dims, NULL, dep);
    put_dataset(f, "/voxels/unknown_extra", H5T_NATIVE_UINT8, 3, dims, NULL, mat); /* ignored */
    const char *names[3] = {"10_melt", "2_fall", "0_scene"};
    hid_t hist = H5Gcreate2(f, "history", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    for (int i = 0; i < 3; ++i) {
        hid_t g = H5Gcreate2(hist, names[i], H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        const int16_t small = -12;
        const uint64_t wide = 1234567890123ull;
        const float half = 0.5f;
        put_attr(g, "small", H5T_NATIVE_INT16, 0, &small);
        put_attr(g, "wide", H5T_NATIVE_UINT64, 0, &wide);
        put_attr(g, "half", H5T_NATIVE_FLOAT, 0, &half);
        put_attr(g, "pair", H5T_NATIVE_FLOAT, 2, (const float[]){1.5f, 2.5f});
        put_fixed_string(g, "stage", names[i] + (i == 0 ? 3 : 2));
        H5Gclose(g);
    }
    H5Gclose(hist);
    close_file(f);

    snow_grid *g = load_ok(path);
    int nx, ny, nz;
    snow_grid_shape(g, &nx, &ny, &nz);
    ck_assert(nx == 4 && ny == 3 && nz == 2);
    ck_assert(snow_grid_voxel_size(g) == 0.5);
    ck_assert_int_eq(snow_grid_step(g), 7);
    for (int i = 0; i < 24; ++i) {
        ck_assert_int_eq(snow_grid_material(g)[i], i % 4);
        ck_assert(snow_grid_temperature(g)[i] == (float)(-0.25 * i));
        ck_assert_uint_eq(snow_grid_deposit_step(g)[i], 3u * (unsigned)i);
    }
    ck_assert_int_eq(snow_grid_array_count(g), 0);
    ck_assert_int_eq(snow_grid_history_count(g), 3);
    ck_assert_str_eq(snow_history_name(snow_grid_history_entry(g, 0)), "0_scene");
    ck_assert_str_eq(snow_history_name(snow_grid_history_entry(g, 1)), "2_fall");
    ck_assert_str_eq(snow_history_name(snow_grid_history_entry(g, 2)), "10_melt");
    const snow_history_entry *e = snow_grid_history_entry(g, 2);
    int k = snow_history_find(e, "small");
    ck_assert(k >= 0 && snow_history_attr_type(e, k) == SNOW_ATTR_INT && snow_history_attr_int(e, k) == -12);
    k = snow_history_find(e, "wide");
    ck_assert(k >= 0 && snow_history_attr_type(e, k) == SNOW_ATTR_INT
              && snow_history_attr_int(e, k) == 1234567890123ll);
    k = snow_history_find(e, "half");
    double v[2];
    ck_assert(k >= 0 && snow_history_attr_doubles(e, k, v, 2) == 1 && v[0] == 0.5);
    k = snow_history_find(e, "pair");
    ck_assert(k >= 0 && snow_history_attr_doubles(e, k, v, 2) == 2 && v[0] == 1.5 && v[1] == 2.5);
    k = snow_history_find(e, "stage");
    ck_assert(k >= 0 && snow_history_attr_type(e, k) == SNOW_ATTR_STRING);
    ck_assert_str_eq(snow_history_attr_string(e, k), "melt");
    snow_grid_free(g);
    unlink(path);
}
END_TEST

/* ---- contained loads (io_contain.c, docs/security.md) ---- */

#if defined(__SANITIZE_ADDRESS__)
#define SNOW_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SNOW_TEST_ASAN 1
#endif
#endif
#ifndef SNOW_TEST_ASAN
#define SNOW_TEST_ASAN 0
#endif

/* A contained load that fails with one of `want`/`want2`, its message
 * starting with the path and naming `needle`; no grid, no id left open. */
static void expect_contained_fail(const char *path, const snow_contain_def *c, snow_status want,
                                  snow_status want2, const char *needle)
{
    snow_grid *g = (snow_grid *)&g;
    snow_status rc = snow_grid_load_contained(path, NULL, c, &g);
    const char *msg = snow_last_error();
    if (getenv("SNOW_TEST_VERBOSE") != NULL) printf("%s: %s\n", snow_status_name(rc), msg);
    if ((rc != want && rc != want2) || strncmp(msg, path, strlen(path)) != 0 || strstr(msg, needle) == NULL)
        ck_abort_msg("contained load '%s': got %s \"%s\"; wanted %s naming '%s'", path, snow_status_name(rc),
                     msg, snow_status_name(want), needle);
    ck_assert_ptr_null(g);
    assert_no_open_ids();
}

START_TEST(contained_load_is_the_load)
{
    ck_assert_int_eq(snow_contain_available(), 1);
    const char *path = SNOW_TEST_PATH("io_contained.h5");
    snow_grid *g = test_scene_new("lantern", 24, 2);
    ck_assert_int_eq(snow_grid_add_temperature(g, -3.0f), SNOW_OK);
    ck_assert_int_eq(snow_grid_add_deposit_step(g), SNOW_OK);
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK);
    snow_grid_free(g);
    snow_grid *plain = load_ok(path), *contained = NULL;
    ck_assert_int_eq(snow_grid_load_contained(path, NULL, NULL, &contained), SNOW_OK);
    assert_no_open_ids();
    assert_same_grid(plain, contained);
    snow_grid_free(contained);
    /* The load def reaches the child: its refusal comes back word for word. */
    snow_load_def small = snow_load_def_default();
    small.max_voxels = 100;
    ck_assert_int_ne(snow_grid_load(path, &small, &contained), SNOW_OK);
    char plain_msg[1024];
    snprintf(plain_msg, sizeof plain_msg, "%s", snow_last_error());
    ck_assert_int_eq(snow_grid_load_contained(path, &small, NULL, &contained), SNOW_ERR_LIMIT);
    ck_assert_str_eq(snow_last_error(), plain_msg);
    ck_assert_ptr_null(contained);
    /* A host that ignores SIGCHLD (children reaped by the kernel) still gets the child's verdict. */
    void (*old)(int) = signal(SIGCHLD, SIG_IGN);
    ck_assert_int_eq(snow_grid_load_contained(path, NULL, NULL, &contained), SNOW_OK);
    assert_same_grid(plain, contained);
    snow_grid_free(contained);
    signal(SIGCHLD, old);
    snow_grid_free(plain);
    unlink(path);
}
END_TEST

START_TEST(contained_load_rules)
{
    const char *path = SNOW_TEST_PATH("io_contained_rules.h5");
    save_good(path);
    snow_grid *g = NULL;
    snow_contain_def c = snow_contain_def_default();
    ck_assert(c.max_seconds == 0 && c.max_bytes == 0);
    c.max_seconds = -1;
    ck_assert_int_eq(snow_grid_load_contained(path, NULL, &c, &g), SNOW_ERR_ARGUMENT);
    ck_assert_ptr_nonnull(strstr(snow_last_error(), "max_seconds"));
    c = snow_contain_def_default();
    c.max_bytes = -1;
    ck_assert_int_eq(snow_grid_load_contained(path, NULL, &c, &g), SNOW_ERR_ARGUMENT);
    snow_contain_def raw;
    memset(&raw, 0, sizeof raw);
    ck_assert_int_eq(snow_grid_load_contained(path, NULL, &raw, &g), SNOW_ERR_DEF);
    ck_assert_int_eq(snow_grid_load_contained(path, NULL, NULL, NULL), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_grid_load_contained("", NULL, NULL, &g), SNOW_ERR_ARGUMENT);
    ck_assert_int_eq(snow_grid_load_contained(SNOW_TEST_PATH("io_no_such.h5"), NULL, NULL, &g), SNOW_ERR_IO);
    /* A child past its wall-clock limit is killed: a hang becomes SNOW_ERR_LIMIT. */
    c = snow_contain_def_default();
    c.max_seconds = 1e-6;
    expect_contained_fail(path, &c, SNOW_ERR_LIMIT, SNOW_ERR_LIMIT, "took more than");
    unlink(path);
    /* A child out of its memory fails; under ASan its allocator aborts instead of returning NULL. */
    g = test_grid_new(128, 128, 128, 0.02);
    ck_assert_int_eq(snow_grid_add_temperature(g, -3.0f), SNOW_OK);
    ck_assert_int_eq(snow_grid_save(g, path), SNOW_OK);
    snow_grid_free(g);
    c = snow_contain_def_default();
    c.max_bytes = 4 << 20;
    expect_contained_fail(path, &c, SNOW_TEST_ASAN ? SNOW_ERR_FORMAT : SNOW_ERR_LIMIT, SNOW_ERR_LIMIT,
                          SNOW_TEST_ASAN ? "past the load's 4 MiB limit" : "limited to 4 MiB");
    c.max_bytes = 0;
    g = NULL;
    ck_assert_int_eq(snow_grid_load_contained(path, NULL, &c, &g), SNOW_OK);
    snow_grid_free(g);
    unlink(path);
}
END_TEST

/* The parent of a contained load must not enter HDF5 (docs/security.md):
 * each call takes HDF5's global lock, and a fork by another thread while
 * it is held leaves that child waiting on it until max_seconds. The crash
 * messages once asked H5get_libversion; this definition takes the place of
 * HDF5's in this executable (the library's own calls included) and counts
 * the calls this process makes. */
static int libversion_calls;

herr_t H5get_libversion(unsigned *majnum, unsigned *minnum, unsigned *relnum)
{
    ++libversion_calls;
    *majnum = H5_VERS_MAJOR;
    *minnum = H5_VERS_MINOR;
    *relnum = H5_VERS_RELEASE;
    return 0;
}

/* Every kept input that crashes HDF5 1.10.8 itself (fuzz/hdf5_1.10_crashes/)
 * is a clean failure naming the file; the one that segfaults without a
 * sanitizer is reported as HDF5's crash. */
START_TEST(hdf5_crashes_are_contained)
{
    const int calls_before = libversion_calls;
    const char *root = getenv("SNOW_SOURCE_ROOT");
    ck_assert_msg(root != NULL, "SNOW_SOURCE_ROOT is not set (tests/meson.build)");
    char dir[4096], path[4096 + 260];
    snprintf(dir, sizeof dir, "%s/fuzz/hdf5_1.10_crashes", root);
    DIR *d = opendir(dir);
    ck_assert_ptr_nonnull(d);
    int files = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        if (e->d_name[0] == '.') continue;
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        expect_contained_fail(path, NULL, SNOW_ERR_FORMAT, SNOW_ERR_LIMIT, "");
        ++files;
    }
    closedir(d);
    ck_assert_int_ge(files, 5);
    /* Children that crashed or were refused, and no HDF5 call here in the parent. */
    ck_assert_int_eq(libversion_calls, calls_before);
    /* One class is refused before HDF5 reads it, contained or not: an attribute storing fewer
     * bytes than its values need (H5A__read would copy past them in 1.10.8 and 1.14.6). */
    snprintf(path, sizeof path, "%s/fuzz/corpus/fixed_attr_short_storage_H5A__read_overflow.h5", root);
    expect_load_fail(path, NULL, SNOW_ERR_FORMAT, "root attribute 'format': stores 4 bytes for 1 values of 16 bytes",
                     NULL);
    unsigned maj, min, rel;
    H5get_libversion(&maj, &min, &rel);
    if (maj == 1 && min == 10) {
        snprintf(path, sizeof path, "%s/H5HG_read_bad_heap_index.h5", dir);
        /* Under ASan its handler reports the SIGSEGV and exits instead. */
        char needle[128];
        snprintf(needle, sizeof needle, "HDF5 %u.%u.%u crashed while reading it (%s", maj, min, rel,
                 SNOW_TEST_ASAN ? "the contained load aborted" : "signal 11, SIGSEGV)");
        expect_contained_fail(path, NULL, SNOW_ERR_FORMAT, SNOW_ERR_FORMAT, needle);
    }
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("io");
    TCase *tc = tcase_create("io");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, round_trip_is_exact);
    tcase_add_test(tc, round_trip_without_optional_parts);
    tcase_add_test(tc, round_trip_many_chunks);
    tcase_add_test(tc, round_trip_edge_chunks);
    tcase_add_test(tc, history_keeps_its_order);
    tcase_add_test(tc, file_layout_for_other_readers);
    tcase_add_test(tc, save_leaves_no_temporary);
    tcase_add_test(tc, failed_save_leaves_nothing);
    tcase_add_test(tc, output_path_checks);
    tcase_add_test(tc, load_def_rules);
    tcase_add_test(tc, hdf5_printing_is_restored);
    tcase_add_test(tc, missing_file);
    tcase_add_test(tc, zero_byte_file);
    tcase_add_test(tc, text_file);
    tcase_add_test(tc, folder_or_unreadable_file);
    tcase_add_test(tc, bad_root_attributes);
    tcase_add_test(tc, bad_material);
    tcase_add_test(tc, exceeds_max_voxels);
    tcase_add_test(tc, bad_voxel_fields);
    tcase_add_test(tc, bad_extra_arrays_are_refused);
    tcase_add_test(tc, a_bad_history_is_refused);
    tcase_add_test(tc, foreign_file);
    tcase_add_test(tc, external_storage_is_refused);
    tcase_add_test(tc, corrupted_global_heap_is_refused);
    tcase_add_test(tc, amplification_is_refused);
    tcase_add_test(tc, bad_values_are_refused_at_load);
    tcase_add_test(tc, history_names_never_collide);
    tcase_add_test(tc, replacing_outputs);
    tcase_add_test(tc, contained_load_is_the_load);
    tcase_add_test(tc, contained_load_rules);
    tcase_add_test(tc, hdf5_crashes_are_contained);
    suite_add_tcase(s, tc);
    return s;
}
