/* Writing scene files (SPEC section 2, docs/format.md): the file is built in
 * memory, then written to a temporary file beside the target and renamed
 * over it (io_atomic.c). Nothing half-written is ever left. */
#include <errno.h>
#include <math.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include <hdf5_hl.h> /* H5DS: dimension scales */

#include "io_chunks.h"
#include "io_common.h"

/* Target size of one chunk: big enough for deflate, small enough for the
 * default 1 MiB chunk cache of readers that take a slice. Deflate level 1:
 * after shuffle the voxel arrays are long runs, and level 4 spent 0.5 s more
 * on a 256^3 melt's file (temperatures in float32 and float64) for 22 %
 * fewer bytes (3.6 -> 2.8 MB) (docs/format.md). */
enum { CHUNK_BYTES = 1 << 20, DEFLATE_LEVEL = 1 };

/* ---- paths ---- */

snow_status snow_check_output_path(const char *path)
{
    SNOW_RETURN_IF(path == NULL || path[0] == '\0', SNOW_ERR_ARGUMENT, "output path is NULL or empty");
    struct stat st;
    SNOW_RETURN_IF(path[strlen(path) - 1] == '/' || (stat(path, &st) == 0 && S_ISDIR(st.st_mode)),
                   SNOW_ERR_IO, "output path '%s' is a folder, not a file", path);
    char *target = NULL;
    SNOW_FORWARD(snow_output_target(path, &target)); /* a symlink is written through */
    snow_status rc = SNOW_OK;
    if (lstat(target, &st) == 0) {
        if (!S_ISREG(st.st_mode))
            rc = snow_fail(SNOW_ERR_IO, "output path '%s' exists and is not a regular file", path);
        else if ((st.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) == 0 || access(target, W_OK) != 0)
            rc = snow_fail(SNOW_ERR_IO, "output path '%s' is read-only (mode %04o); libsnow does not "
                           "replace a file you cannot write", path, (unsigned)(st.st_mode & 07777));
    }
    char *dir = rc == SNOW_OK ? snow_path_folder(target) : NULL;
    if (rc == SNOW_OK && dir == NULL) rc = snow_fail(SNOW_ERR_NOMEM, "out of memory checking output path '%s'", path);
    if (rc != SNOW_OK) {
        free(target);
        return rc;
    }
    if (stat(dir, &st) != 0) {
        if (errno == ENOENT || errno == ENOTDIR)
            rc = snow_fail(SNOW_ERR_IO, "output path '%s': folder '%s' does not exist", path, dir);
        else
            rc = snow_fail(SNOW_ERR_IO, "output path '%s': folder '%s' cannot be examined: %s", path, dir,
                           strerror(errno));
    } else if (!S_ISDIR(st.st_mode)) {
        rc = snow_fail(SNOW_ERR_IO, "output path '%s': '%s' is not a folder", path, dir);
    } else if (access(dir, W_OK | X_OK) != 0) {
        rc = snow_fail(SNOW_ERR_IO, "output path '%s': folder '%s' is not writable: %s", path, dir,
                       strerror(errno));
    }
    free(dir);
    free(target);
    return rc;
}

snow_status snow_check_output_for_input(const char *path, const char *input)
{
    SNOW_FORWARD(snow_check_output_path(path));
    SNOW_RETURN_IF(input == NULL || input[0] == '\0', SNOW_ERR_ARGUMENT, "input path is NULL or empty");
    struct stat out_st, in_st;
    /* stat follows symlinks, and a hard link shares the inode: one test for all three. */
    SNOW_RETURN_IF(stat(path, &out_st) == 0 && stat(input, &in_st) == 0 && out_st.st_dev == in_st.st_dev
                       && out_st.st_ino == in_st.st_ino,
                   SNOW_ERR_ARGUMENT, "output '%s' is the input file '%s' (same file, hard link or symlink); "
                   "this stage does not write in place: choose another output", path, input);
    return SNOW_OK;
}

/* ---- datasets ---- */

/* A chunk of about CHUNK_BYTES, cut along the leading dimensions first. */
static void chunk_shape(int rank, const hsize_t *dims, size_t elem, hsize_t *chunk)
{
    for (int k = 0; k < rank; ++k) chunk[k] = dims[k];
    for (int k = 0; k < rank; ++k) {
        hsize_t trailing = elem;
        for (int j = k + 1; j < rank; ++j) trailing *= dims[j];
        if (trailing * chunk[k] <= CHUNK_BYTES) break;
        hsize_t fit = CHUNK_BYTES / trailing;
        if (fit >= 1) {
            chunk[k] = fit;
            break;
        }
        chunk[k] = 1;
    }
}

/* Shuffle + deflate where this HDF5 has them; says which it set. */
static herr_t set_filters(hid_t dcpl, int *shuffled, int *deflated)
{
    *shuffled = H5Zfilter_avail(H5Z_FILTER_SHUFFLE) > 0;
    *deflated = H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0;
    if (*shuffled && H5Pset_shuffle(dcpl) < 0) return -1;
    if (*deflated && H5Pset_deflate(dcpl, DEFLATE_LEVEL) < 0) return -1;
    return 0;
}

/* Writes `data` as dataset `name` below `loc`: chunked and compressed when it
 * has elements and `chunked`, else contiguous (no chunks can be zero-sized;
 * a few hundred bytes are smaller without a chunk index). */
static snow_status write_dataset_as(hid_t loc, const char *name, const char *what, hid_t file_type, hid_t mem_type,
                                    int rank, const hsize_t *dims, const void *data, int chunked)
{
    hsize_t count = 1, chunk[4];
    for (int k = 0; k < rank; ++k) count *= dims[k];
    int shuffled = 0, deflated = 0;
    snow_status rc = SNOW_OK;
    hid_t space = -1, dcpl = -1, ds = -1;
    if ((space = H5Screate_simple(rank, dims, NULL)) < 0 || (dcpl = H5Pcreate(H5P_DATASET_CREATE)) < 0) {
        rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot make its dataspace", what);
        goto done;
    }
    if (count > 0 && chunked) {
        chunk_shape(rank, dims, H5Tget_size(mem_type), chunk);
        if (H5Pset_chunk(dcpl, rank, chunk) < 0 || set_filters(dcpl, &shuffled, &deflated) < 0) {
            rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot set chunks and compression", what);
            goto done;
        }
    }
    if ((ds = H5Dcreate2(loc, name, file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT)) < 0) {
        rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot create the dataset", what);
        goto done;
    }
    /* Deflated chunks in the file's own type: compressed on all threads (io_chunks.c). */
    if (count > 0 && chunked && deflated && H5Tequal(file_type, mem_type) > 0) {
        rc = io_write_chunks(ds, rank, dims, chunk, H5Tget_size(mem_type), shuffled, DEFLATE_LEVEL, data, what);
        if (rc != SNOW_OK) goto done;
    } else if (count > 0 && H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
        rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot write the data", what);
        goto done;
    }
    if (H5Dclose(ds) < 0) rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot close the dataset", what);
    ds = -1;
done:
    snow_h5_close(ds);
    snow_h5_close(dcpl);
    snow_h5_close(space);
    return rc;
}

static snow_status write_dataset(hid_t loc, const char *name, const char *what, hid_t file_type,
                                 hid_t mem_type, int rank, const hsize_t *dims, const void *data)
{
    return write_dataset_as(loc, name, what, file_type, mem_type, rank, dims, data, 1);
}

static snow_status close_group(hid_t group, const char *what, snow_status rc)
{
    if (H5Gclose(group) < 0 && rc == SNOW_OK) return snow_h5_fail(SNOW_ERR_IO, "%s: cannot close the group", what);
    return rc;
}

/* ---- the parts of a scene ---- */

static snow_status write_root_attrs(hid_t root, const snow_grid *g)
{
    SNOW_FORWARD(snow_h5_attr_write_string(root, "format", SNOW_FORMAT_NAME, "root attribute 'format'"));
    SNOW_FORWARD(snow_h5_attr_write_int(root, "format_version", SNOW_FORMAT_VERSION,
                                        "root attribute 'format_version'"));
    SNOW_FORWARD(snow_h5_attr_write_string(root, "libsnow_version", snow_version(),
                                           "root attribute 'libsnow_version'"));
    SNOW_FORWARD(snow_h5_attr_write_doubles(root, "voxel_size", 1, &g->voxel_size, 0,
                                            "root attribute 'voxel_size'"));
    SNOW_FORWARD(snow_h5_attr_write_doubles(root, "origin", 3, g->origin, 1, "root attribute 'origin'"));
    SNOW_FORWARD(snow_h5_attr_write_doubles(root, "time", 1, &g->time, 0, "root attribute 'time'"));
    return snow_h5_attr_write_int(root, "step", g->step, "root attribute 'step'");
}

/* ---- coordinates: CF attributes and dimension scales on the voxels ---- */

/* The u8 array attribute `name` = values[0..count-1] on `loc`. */
static snow_status write_u8s(hid_t loc, const char *name, int count, const uint8_t *values, const char *what)
{
    const hsize_t dims[1] = {(hsize_t)count};
    hid_t space = H5Screate_simple(1, dims, NULL), attr = -1;
    snow_status rc = SNOW_OK;
    if (space < 0 || (attr = H5Acreate2(loc, name, H5T_STD_U8LE, space, H5P_DEFAULT, H5P_DEFAULT)) < 0 ||
        H5Awrite(attr, H5T_NATIVE_UINT8, values) < 0)
        rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot write attribute '%s'", what, name);
    snow_h5_close(attr);
    snow_h5_close(space);
    return rc;
}

/* What each voxel dataset says of itself (CF conventions 1.11: units in
 * UDUNITS spelling, flag_values/flag_meanings for the material codes). */
static snow_status describe_voxels(hid_t ds, const char *name, const char *what)
{
    if (strcmp(name, "material") == 0) {
        static const uint8_t codes[SNOW_MATERIAL_COUNT] = {SNOW_AIR, SNOW_SNOW, SNOW_OBJECT, SNOW_GROUND};
        SNOW_FORWARD(snow_h5_attr_write_string(ds, "long_name", "material code", what));
        SNOW_FORWARD(write_u8s(ds, "flag_values", SNOW_MATERIAL_COUNT, codes, what));
        return snow_h5_attr_write_string(ds, "flag_meanings", "air snow object ground", what);
    }
    if (strcmp(name, "temperature") == 0) {
        SNOW_FORWARD(snow_h5_attr_write_string(ds, "long_name", "temperature", what));
        return snow_h5_attr_write_string(ds, "units", "degree_Celsius", what);
    }
    return snow_h5_attr_write_string(ds, "long_name", "accumulation step the snow voxel was laid in (0 = none)", what);
}

/* /voxels/z, y, x: the voxel centres in scene metres, made HDF5 dimension
 * scales and attached to dimensions 0, 1, 2 of every voxel dataset, so that
 * netCDF-4 readers (xarray through h5netcdf) see named dimensions with
 * coordinates instead of phony ones (docs/format.md, "Coordinates"). */
static snow_status write_coordinates(hid_t voxels, const snow_grid *g, const char *const *names, int count)
{
    static const char *const axes[3] = {"z", "y", "x"}, *const upper[3] = {"Z", "Y", "X"};
    static const char *const long_names[3] = {"height of the voxel centre (up)",
                                              "northing of the voxel centre", "easting of the voxel centre"};
    const int n[3] = {g->nz, g->ny, g->nx};
    hid_t scale[3] = {-1, -1, -1};
    snow_status rc = SNOW_OK;
    char what[64];
    for (int k = 0; k < 3 && rc == SNOW_OK; ++k) {
        snprintf(what, sizeof what, "/voxels/%s", axes[k]);
        double *centre = malloc((size_t)n[k] * sizeof *centre);
        if (centre == NULL) {
            rc = snow_fail(SNOW_ERR_NOMEM, "%s: out of memory", what);
            break;
        }
        for (int i = 0; i < n[k]; ++i) centre[i] = g->origin[2 - k] + (i + 0.5) * g->voxel_size;
        const hsize_t dims[1] = {(hsize_t)n[k]};
        rc = write_dataset_as(voxels, axes[k], what, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, dims, centre, 0);
        free(centre);
        if (rc == SNOW_OK && (scale[k] = H5Dopen2(voxels, axes[k], H5P_DEFAULT)) < 0)
            rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot open the dataset", what);
        if (rc == SNOW_OK) rc = snow_h5_attr_write_string(scale[k], "units", "m", what);
        if (rc == SNOW_OK) rc = snow_h5_attr_write_string(scale[k], "axis", upper[k], what);
        if (rc == SNOW_OK) rc = snow_h5_attr_write_string(scale[k], "long_name", long_names[k], what);
        if (rc == SNOW_OK && k == 0) rc = snow_h5_attr_write_string(scale[k], "positive", "up", what);
        if (rc == SNOW_OK && H5DSset_scale(scale[k], axes[k]) < 0)
            rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot make it a dimension scale", what);
    }
    for (int i = 0; i < count && rc == SNOW_OK; ++i) {
        snprintf(what, sizeof what, "/voxels/%s", names[i]);
        hid_t ds = H5Dopen2(voxels, names[i], H5P_DEFAULT);
        if (ds < 0) rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot open the dataset", what);
        for (unsigned k = 0; k < 3 && rc == SNOW_OK; ++k)
            if (H5DSattach_scale(ds, scale[k], k) < 0)
                rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot attach dimension scale %s", what, axes[k]);
        if (rc == SNOW_OK) rc = describe_voxels(ds, names[i], what);
        snow_h5_close(ds);
    }
    for (int k = 0; k < 3; ++k) snow_h5_close(scale[k]);
    return rc;
}

static snow_status write_voxels(hid_t root, const snow_grid *g)
{
    hid_t voxels;
    SNOW_FORWARD(snow_h5_group_create(root, "voxels", "/voxels", &voxels));
    const hsize_t dims[3] = {(hsize_t)g->nz, (hsize_t)g->ny, (hsize_t)g->nx};
    snow_status rc = write_dataset(voxels, "material", "/voxels/material", H5T_STD_U8LE, H5T_NATIVE_UINT8,
                                   3, dims, g->material);
    if (rc == SNOW_OK && g->temperature != NULL)
        rc = write_dataset(voxels, "temperature", "/voxels/temperature", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT,
                           3, dims, g->temperature);
    if (rc == SNOW_OK && g->deposit_step != NULL)
        rc = write_dataset(voxels, "deposit_step", "/voxels/deposit_step", H5T_STD_U32LE,
                           H5T_NATIVE_UINT32, 3, dims, g->deposit_step);
    const char *names[3] = {"material", NULL, NULL};
    int count = 1;
    if (g->temperature != NULL) names[count++] = "temperature";
    if (g->deposit_step != NULL) names[count++] = "deposit_step";
    if (rc == SNOW_OK) rc = write_coordinates(voxels, g, names, count);
    return close_group(voxels, "/voxels", rc);
}

static void dtype_types(snow_dtype dtype, hid_t *file_type, hid_t *mem_type)
{
    switch (dtype) {
    case SNOW_DTYPE_U8: *file_type = H5T_STD_U8LE; *mem_type = H5T_NATIVE_UINT8; return;
    case SNOW_DTYPE_I32: *file_type = H5T_STD_I32LE; *mem_type = H5T_NATIVE_INT32; return;
    case SNOW_DTYPE_U32: *file_type = H5T_STD_U32LE; *mem_type = H5T_NATIVE_UINT32; return;
    case SNOW_DTYPE_I64: *file_type = H5T_STD_I64LE; *mem_type = H5T_NATIVE_INT64; return;
    case SNOW_DTYPE_F32: *file_type = H5T_IEEE_F32LE; *mem_type = H5T_NATIVE_FLOAT; return;
    case SNOW_DTYPE_F64: *file_type = H5T_IEEE_F64LE; *mem_type = H5T_NATIVE_DOUBLE; return;
    }
    *file_type = *mem_type = -1;
}

static snow_status write_array(hid_t root, const snow_array *a)
{
    char group_name[sizeof a->path], what[sizeof a->path + 1];
    snprintf(what, sizeof what, "/%s", a->path);
    snprintf(group_name, sizeof group_name, "%s", a->path);
    char *slash = strchr(group_name, '/');
    SNOW_RETURN_IF(slash == NULL, SNOW_ERR_INTERNAL, "%s: array path without a group", what);
    *slash = '\0';
    const char *name = slash + 1;
    hid_t file_type, mem_type;
    dtype_types(a->dtype, &file_type, &mem_type);
    SNOW_RETURN_IF(file_type < 0, SNOW_ERR_INTERNAL, "%s: unknown dtype %d", what, (int)a->dtype);

    hid_t group;
    htri_t has = H5Lexists(root, group_name, H5P_DEFAULT);
    if (has < 0) return snow_h5_fail(SNOW_ERR_IO, "/%s: cannot look it up", group_name);
    if (has > 0) {
        group = H5Gopen2(root, group_name, H5P_DEFAULT);
        if (group < 0) return snow_h5_fail(SNOW_ERR_IO, "/%s: cannot open the group", group_name);
    } else {
        char gwhat[sizeof a->path + 1];
        snprintf(gwhat, sizeof gwhat, "/%s", group_name);
        SNOW_FORWARD(snow_h5_group_create(root, group_name, gwhat, &group));
    }
    hsize_t dims[4];
    for (int k = 0; k < a->ndim; ++k) dims[k] = (hsize_t)a->shape[k];
    snow_status rc = write_dataset(group, name, what, file_type, mem_type, a->ndim, dims, a->data);
    return close_group(group, what, rc);
}

static snow_status write_entry(hid_t history, const snow_history_entry *e)
{
    char what[80];
    snprintf(what, sizeof what, "/history/%s", e->name);
    hid_t group;
    SNOW_FORWARD(snow_h5_group_create(history, e->name, what, &group));
    snow_status rc = SNOW_OK;
    for (int k = 0; k < e->attr_count && rc == SNOW_OK; ++k) {
        const snow_attr *at = &e->attrs[k];
        char awhat[160];
        snprintf(awhat, sizeof awhat, "%s: attribute '%s'", what, at->key);
        if (at->type == SNOW_ATTR_INT) rc = snow_h5_attr_write_int(group, at->key, at->i, awhat);
        else if (at->type == SNOW_ATTR_DOUBLE)
            rc = snow_h5_attr_write_doubles(group, at->key, at->count, at->d, 0, awhat);
        else rc = snow_h5_attr_write_string(group, at->key, at->s, awhat);
    }
    return close_group(group, what, rc);
}

static snow_status write_history(hid_t root, const snow_grid *g)
{
    hid_t history;
    SNOW_FORWARD(snow_h5_group_create(root, "history", "/history", &history));
    snow_status rc = SNOW_OK;
    for (int i = 0; i < g->history_count && rc == SNOW_OK; ++i) rc = write_entry(history, &g->history[i]);
    return close_group(history, "/history", rc);
}

static snow_status write_scene(hid_t root, const snow_grid *g)
{
    SNOW_FORWARD(write_root_attrs(root, g));
    SNOW_FORWARD(write_voxels(root, g));
    for (int i = 0; i < g->array_count; ++i) SNOW_FORWARD(write_array(root, &g->arrays[i]));
    return write_history(root, g);
}

/* Builds the HDF5 file in memory (the core driver, no backing store) and
 * hands back its image: HDF5 itself never writes to disk, so a failed write
 * (full disk, file-size limit) cannot leave HDF5 holding a half-closed file,
 * and snow_write_file_atomic owns every byte that reaches the disk. */
static snow_status build_image(const snow_grid *g, void **image, size_t *size)
{
    const unsigned order = H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED;
    snow_status rc = SNOW_OK;
    hid_t fcpl = -1, fapl = -1, file = -1, root = -1;
    *image = NULL;
    *size = 0;
    if ((fcpl = H5Pcreate(H5P_FILE_CREATE)) < 0 || H5Pset_link_creation_order(fcpl, order) < 0
        || (fapl = H5Pcreate(H5P_FILE_ACCESS)) < 0 || H5Pset_fapl_core(fapl, (size_t)CHUNK_BYTES * 4, 0) < 0
        /* STRONG: closing the file closes whatever an error path left open. */
        || H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG) < 0) {
        rc = snow_h5_fail(SNOW_ERR_INTERNAL, "cannot make the file property lists");
        goto done;
    }
    if ((file = H5Fcreate("libsnow-scene-in-memory", H5F_ACC_TRUNC, fcpl, fapl)) < 0) {
        rc = snow_h5_fail(SNOW_ERR_NOMEM, "cannot create the file in memory");
        goto done;
    }
    if ((root = H5Gopen2(file, "/", H5P_DEFAULT)) < 0) {
        rc = snow_h5_fail(SNOW_ERR_IO, "cannot open the root group");
        goto done;
    }
    rc = write_scene(root, g);
    if (H5Gclose(root) < 0 && rc == SNOW_OK) rc = snow_h5_fail(SNOW_ERR_IO, "cannot close the root group");
    root = -1;
    if (rc == SNOW_OK && H5Fflush(file, H5F_SCOPE_GLOBAL) < 0) rc = snow_h5_fail(SNOW_ERR_IO, "cannot flush the file");
    ssize_t n = rc == SNOW_OK ? H5Fget_file_image(file, NULL, 0) : -1;
    if (rc == SNOW_OK && n <= 0) rc = snow_h5_fail(SNOW_ERR_IO, "cannot size the file image");
    if (rc == SNOW_OK && (*image = malloc((size_t)n)) == NULL)
        rc = snow_fail(SNOW_ERR_NOMEM, "out of memory for a file image of %lld bytes", (long long)n);
    if (rc == SNOW_OK && H5Fget_file_image(file, *image, (size_t)n) != n)
        rc = snow_h5_fail(SNOW_ERR_IO, "cannot copy the file image");
    if (rc == SNOW_OK) *size = (size_t)n;
done:
    snow_h5_close(root);
    if (file >= 0 && H5Fclose(file) < 0 && rc == SNOW_OK) rc = snow_h5_fail(SNOW_ERR_IO, "cannot close the file");
    snow_h5_close(fapl);
    snow_h5_close(fcpl);
    if (rc != SNOW_OK) {
        free(*image);
        *image = NULL;
        *size = 0;
    }
    return rc;
}

/* libsnow writes only what it reads back: the ranges of io.h. */
static snow_status check_values(const snow_grid *g)
{
    SNOW_RETURN_IF(!(g->voxel_size >= SNOW_FILE_VOXEL_SIZE_MIN && g->voxel_size <= SNOW_FILE_VOXEL_SIZE_MAX),
                   SNOW_ERR_ARGUMENT, "voxel size %g m is outside the range a scene file allows, %g..%g m",
                   g->voxel_size, SNOW_FILE_VOXEL_SIZE_MIN, SNOW_FILE_VOXEL_SIZE_MAX);
    for (int k = 0; k < 3; ++k)
        SNOW_RETURN_IF(!(fabs(g->origin[k]) <= SNOW_FILE_COORD_MAX), SNOW_ERR_ARGUMENT,
                       "origin[%d] = %g m is outside the range a scene file allows, -%g..%g m", k, g->origin[k],
                       SNOW_FILE_COORD_MAX, SNOW_FILE_COORD_MAX);
    SNOW_RETURN_IF(!(fabs(g->time) <= SNOW_FILE_TIME_MAX), SNOW_ERR_ARGUMENT,
                   "time %g s is outside the range a scene file allows, -%g..%g s", g->time, SNOW_FILE_TIME_MAX,
                   SNOW_FILE_TIME_MAX);
    SNOW_RETURN_IF(g->step < 0 || g->step > SNOW_FILE_STEP_MAX, SNOW_ERR_ARGUMENT,
                   "step %lld is outside the range a scene file allows, 0..%lld", (long long)g->step,
                   (long long)SNOW_FILE_STEP_MAX);
    return SNOW_OK;
}

snow_status snow_grid_save(const snow_grid *grid, const char *path)
{
    SNOW_RETURN_IF(grid == NULL, SNOW_ERR_ARGUMENT, "snow_grid_save: grid is NULL");
    SNOW_FORWARD(snow_grid_validate(grid)); /* never write a file that load would refuse */
    SNOW_FORWARD(snow_check_output_path(path));
    snow_status vrc = check_values(grid);
    if (vrc != SNOW_OK) {
        snow_error_prefix("%s", path);
        return vrc;
    }
    void *image = NULL;
    size_t size = 0;
    snow_h5_quiet quiet;
    snow_h5_quiet_begin(&quiet);
    snow_status rc = build_image(grid, &image, &size);
    snow_h5_quiet_end(&quiet);
    if (rc == SNOW_OK) rc = snow_write_file_atomic(path, image, size);
    free(image);
    if (rc != SNOW_OK) snow_error_prefix("%s", path);
    return rc;
}
