/* Writing scene files (SPEC section 2, docs/format.md): everything goes to a
 * temporary file beside the target, which is renamed over the target only
 * after HDF5 closed it without error. Nothing half-written is ever left. */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>

#include "io_common.h"

/* Target size of one chunk: big enough for deflate, small enough for the
 * default 1 MiB chunk cache of readers that take a slice. */
enum { CHUNK_BYTES = 1 << 20, DEFLATE_LEVEL = 4 };

/* ---- paths ---- */

/* The folder part of `path` ("a/b.h5" -> "a", "b.h5" -> ".", "/b.h5" -> "/"). */
static char *folder_of(const char *path)
{
    const char *slash = strrchr(path, '/');
    size_t n = slash == NULL ? 1 : (slash == path ? 1 : (size_t)(slash - path));
    char *dir = malloc(n + 1);
    if (dir == NULL) return NULL;
    if (slash == NULL) memcpy(dir, ".", 1);
    else memcpy(dir, slash == path ? "/" : path, n);
    dir[n] = '\0';
    return dir;
}

static const char *base_of(const char *path)
{
    const char *slash = strrchr(path, '/');
    return slash == NULL ? path : slash + 1;
}

snow_status snow_check_output_path(const char *path)
{
    SNOW_RETURN_IF(path == NULL || path[0] == '\0', SNOW_ERR_ARGUMENT, "output path is NULL or empty");
    struct stat st;
    SNOW_RETURN_IF(path[strlen(path) - 1] == '/' || (stat(path, &st) == 0 && S_ISDIR(st.st_mode)),
                   SNOW_ERR_IO, "output path '%s' is a folder, not a file", path);
    SNOW_RETURN_IF(lstat(path, &st) == 0 && !S_ISREG(st.st_mode) && !S_ISLNK(st.st_mode), SNOW_ERR_IO,
                   "output path '%s' exists and is not a regular file", path);
    char *dir = folder_of(path);
    SNOW_RETURN_IF(dir == NULL, SNOW_ERR_NOMEM, "out of memory checking output path '%s'", path);
    snow_status rc = SNOW_OK;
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
    return rc;
}

/* Creates an empty "<folder>/.<name>.tmp.XXXXXX" (like mkstemp, but with the
 * mode 0666 & ~umask a plain fopen would give the final file). */
static snow_status make_temp(const char *path, char **out)
{
    *out = NULL;
    const char *alphabet = "abcdefghijklmnopqrstuvwxyz0123456789";
    char *dir = folder_of(path);
    SNOW_RETURN_IF(dir == NULL, SNOW_ERR_NOMEM, "out of memory for a temporary file name");
    size_t size = strlen(dir) + strlen(base_of(path)) + 32;
    char *tmp = malloc(size);
    if (tmp == NULL) {
        free(dir);
        return snow_fail(SNOW_ERR_NOMEM, "out of memory for a temporary file name");
    }
    unsigned long state = (unsigned long)getpid() * 2654435761ul ^ (unsigned long)time(NULL)
                          ^ (unsigned long)clock() ^ (unsigned long)(size_t)tmp;
    snow_status rc = SNOW_ERR_IO;
    for (int attempt = 0; attempt < 100; ++attempt) {
        state ^= (unsigned long)(attempt + 1) * 2654435761ul; /* O_EXCL settles any clash */
        char suffix[7];
        unsigned long s = state;
        for (int k = 0; k < 6; ++k) {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            suffix[k] = alphabet[s % 36];
        }
        suffix[6] = '\0';
        state = s;
        snprintf(tmp, size, "%s/.%s.tmp.%s", dir, base_of(path), suffix);
        int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL, 0666);
        if (fd >= 0) {
            close(fd);
            rc = SNOW_OK;
            break;
        }
        if (errno != EEXIST) {
            rc = snow_fail(SNOW_ERR_IO, "cannot create a temporary file in folder '%s': %s", dir,
                           strerror(errno));
            break;
        }
        rc = snow_fail(SNOW_ERR_IO, "cannot find a free temporary file name in folder '%s'", dir);
    }
    free(dir);
    if (rc != SNOW_OK) {
        free(tmp);
        return rc;
    }
    *out = tmp;
    return SNOW_OK;
}

/* Flushes the temporary file to disk so the rename publishes complete data. */
static snow_status sync_file(const char *tmp)
{
    int fd = open(tmp, O_RDONLY);
    SNOW_RETURN_IF(fd < 0, SNOW_ERR_IO, "cannot reopen the temporary file to flush it: %s", strerror(errno));
    snow_status rc = SNOW_OK;
    if (fsync(fd) != 0 && errno != EINVAL)
        rc = snow_fail(SNOW_ERR_IO, "cannot flush the temporary file: %s", strerror(errno));
    close(fd);
    return rc;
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

/* Shuffle + deflate where this HDF5 has them. */
static herr_t set_filters(hid_t dcpl)
{
    if (H5Zfilter_avail(H5Z_FILTER_SHUFFLE) > 0 && H5Pset_shuffle(dcpl) < 0) return -1;
    if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0 && H5Pset_deflate(dcpl, DEFLATE_LEVEL) < 0) return -1;
    return 0;
}

/* Writes `data` as dataset `name` below `loc`: chunked and compressed when it
 * has elements, contiguous (no chunks can be zero-sized) when it has none. */
static snow_status write_dataset(hid_t loc, const char *name, const char *what, hid_t file_type,
                                 hid_t mem_type, int rank, const hsize_t *dims, const void *data)
{
    hsize_t count = 1, chunk[4];
    for (int k = 0; k < rank; ++k) count *= dims[k];
    snow_status rc = SNOW_OK;
    hid_t space = -1, dcpl = -1, ds = -1;
    if ((space = H5Screate_simple(rank, dims, NULL)) < 0 || (dcpl = H5Pcreate(H5P_DATASET_CREATE)) < 0) {
        rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot make its dataspace", what);
        goto done;
    }
    if (count > 0) {
        chunk_shape(rank, dims, H5Tget_size(mem_type), chunk);
        if (H5Pset_chunk(dcpl, rank, chunk) < 0 || set_filters(dcpl) < 0) {
            rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot set chunks and compression", what);
            goto done;
        }
    }
    if ((ds = H5Dcreate2(loc, name, file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT)) < 0) {
        rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot create the dataset", what);
        goto done;
    }
    if (count > 0 && H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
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

/* Creates `tmp` as an HDF5 file holding the grid and closes it. */
static snow_status write_file(const char *tmp, const snow_grid *g)
{
    const unsigned order = H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED;
    snow_status rc = SNOW_OK;
    hid_t fcpl = -1, fapl = -1, file = -1, root = -1;
    if ((fcpl = H5Pcreate(H5P_FILE_CREATE)) < 0 || H5Pset_link_creation_order(fcpl, order) < 0
        || (fapl = H5Pcreate(H5P_FILE_ACCESS)) < 0
        /* SEMI: closing fails, instead of lingering, if anything is still open. */
        || H5Pset_fclose_degree(fapl, H5F_CLOSE_SEMI) < 0) {
        rc = snow_h5_fail(SNOW_ERR_INTERNAL, "cannot make the file property lists");
        goto done;
    }
    if ((file = H5Fcreate(tmp, H5F_ACC_TRUNC, fcpl, fapl)) < 0) {
        rc = snow_h5_fail(SNOW_ERR_IO, "cannot create the temporary file '%s'", tmp);
        goto done;
    }
    if ((root = H5Gopen2(file, "/", H5P_DEFAULT)) < 0) {
        rc = snow_h5_fail(SNOW_ERR_IO, "cannot open the root group");
        goto done;
    }
    rc = write_scene(root, g);
    if (H5Gclose(root) < 0 && rc == SNOW_OK) rc = snow_h5_fail(SNOW_ERR_IO, "cannot close the root group");
    root = -1;
    if (H5Fclose(file) < 0 && rc == SNOW_OK) rc = snow_h5_fail(SNOW_ERR_IO, "cannot close the file");
    file = -1;
done:
    snow_h5_close(root);
    snow_h5_close(file);
    snow_h5_close(fapl);
    snow_h5_close(fcpl);
    return rc;
}

snow_status snow_grid_save(const snow_grid *grid, const char *path)
{
    SNOW_RETURN_IF(grid == NULL, SNOW_ERR_ARGUMENT, "snow_grid_save: grid is NULL");
    SNOW_FORWARD(snow_grid_validate(grid)); /* never write a file that load would refuse */
    SNOW_FORWARD(snow_check_output_path(path));
    char *tmp = NULL;
    snow_status rc = make_temp(path, &tmp);
    if (rc == SNOW_OK) {
        snow_h5_quiet quiet;
        snow_h5_quiet_begin(&quiet);
        rc = write_file(tmp, grid);
        snow_h5_quiet_end(&quiet);
        if (rc == SNOW_OK) rc = sync_file(tmp);
        if (rc == SNOW_OK && rename(tmp, path) != 0)
            rc = snow_fail(SNOW_ERR_IO, "cannot rename the temporary file '%s' over it: %s", tmp,
                           strerror(errno));
        if (rc != SNOW_OK) unlink(tmp);
        free(tmp);
    }
    if (rc != SNOW_OK) snow_error_prefix("%s", path);
    return rc;
}
