/* Reading scene files (SPEC section 2, docs/format.md): every part of the file
 * is validated before it is trusted, and each failure names the file, the
 * dataset or attribute, and the problem. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

#include "io_common.h"
#include "param_internal.h"

#define SNOW_PARAM_STRUCT snow_load_def
static const snow_param_info load_params[] = {SNOW_LOAD_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(load, load_params)
#undef SNOW_PARAM_STRUCT

snow_load_def snow_load_def_default(void)
{
    snow_load_def def;
    memset(&def, 0, sizeof def);
    snow_param_table_defaults(load_params, snow_load_param_count(), &def);
    def.cookie = SNOW_COOKIE;
    return def;
}

snow_status snow_load_def_validate(const snow_load_def *def)
{
    SNOW_CHECK_DEF(def, "snow_load_def");
    return snow_param_table_check(load_params, snow_load_param_count(), def, "snow_load_def");
}

/* The most a dataset may expand over the bytes it stores: deflate's limit is
 * about 1032:1, so an honest file never comes near; a never-written or
 * fill-value dataset may declare up to AMPLIFY_SLACK bytes more. */
enum { AMPLIFY_RATIO = 1100, AMPLIFY_SLACK = 1 << 20 };

typedef struct reader {
    hid_t root;
    snow_load_def def;
    snow_grid *g;
    int rank;              /* of /voxels/material */
    hsize_t dims[3];       /* [nz, ny, nx] of /voxels/material */
    long long file_size;   /* bytes on disk */
    long long stored;      /* bytes the datasets read so far store in the file */
    int64_t array_bytes;   /* bytes of the extra arrays read so far */
} reader;

/* ---- the file before HDF5 sees it ---- */

static snow_status check_file(const char *path, long long *base, long long *size)
{
    static const unsigned char signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
    struct stat st;
    SNOW_RETURN_IF(stat(path, &st) != 0, SNOW_ERR_IO, "cannot open the file: %s", strerror(errno));
    SNOW_RETURN_IF(S_ISDIR(st.st_mode), SNOW_ERR_IO, "is a folder, not a scene file");
    SNOW_RETURN_IF(!S_ISREG(st.st_mode), SNOW_ERR_IO, "is not a regular file");
    *size = (long long)st.st_size;
    FILE *f = fopen(path, "rb");
    SNOW_RETURN_IF(f == NULL, SNOW_ERR_IO, "cannot open the file: %s", strerror(errno));
    snow_status rc = SNOW_OK;
    if (st.st_size == 0) {
        rc = snow_fail(SNOW_ERR_FORMAT, "the file is empty (0 bytes), not an HDF5 file");
    } else {
        /* The superblock sits at 0 or after a user block of 512, 1024, ... bytes. */
        int found = 0;
        for (off_t at = 0; !found && at + 8 <= st.st_size; at = at ? 2 * at : 512) {
            unsigned char head[8];
            if (fseeko(f, at, SEEK_SET) != 0 || fread(head, 1, 8, f) != 8) break;
            found = memcmp(head, signature, 8) == 0;
            if (found) *base = (long long)at;
        }
        if (ferror(f))
            rc = snow_fail(SNOW_ERR_IO, "cannot read the file: %s", strerror(errno));
        else if (!found)
            rc = snow_fail(SNOW_ERR_FORMAT, "not an HDF5 file (no HDF5 signature in its %lld bytes)",
                           (long long)st.st_size);
    }
    fclose(f);
    return rc;
}

/* ---- small helpers ---- */

static const char *format_shape(char *buf, size_t size, int rank, const hsize_t *dims)
{
    size_t used = (size_t)snprintf(buf, size, "[");
    for (int k = 0; k < rank && used < size; ++k)
        used += (size_t)snprintf(buf + used, size - used, k ? ", %llu" : "%llu", (unsigned long long)dims[k]);
    if (used < size) snprintf(buf + used, size - used, "]");
    return buf;
}

/* Opens the object that hard link `name` below `loc` points to. Absent:
 * *obj = -1 (an error if `required`). *kind says group, dataset, ... */
static snow_status open_member(hid_t loc, const char *name, const char *what, int required,
                               hid_t *obj, H5I_type_t *kind)
{
    *obj = -1;
    *kind = H5I_BADID;
    htri_t has = H5Lexists(loc, name, H5P_DEFAULT);
    if (has < 0) return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot look it up", what);
    if (has == 0) {
        SNOW_RETURN_IF(required, SNOW_ERR_FORMAT, "%s is missing", what);
        return SNOW_OK;
    }
    H5L_info_t link;
    if (H5Lget_info(loc, name, &link, H5P_DEFAULT) < 0)
        return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read its link", what);
    SNOW_RETURN_IF(link.type != H5L_TYPE_HARD, SNOW_ERR_FORMAT,
                   "%s is a soft or external link; scene files hold only hard links", what);
    *obj = H5Oopen(loc, name, H5P_DEFAULT);
    if (*obj < 0) return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot open it", what);
    *kind = H5Iget_type(*obj);
    return SNOW_OK;
}

/* A dataset's rank (up to H5S_MAX_RANK) and dims; a scalar or null space is rank 0. */
static snow_status dataset_shape(hid_t ds, const char *what, int *rank, hsize_t dims[H5S_MAX_RANK])
{
    *rank = 0;
    hid_t space = H5Dget_space(ds);
    if (space < 0) return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read its shape", what);
    int n = H5Sget_simple_extent_type(space) == H5S_SIMPLE ? H5Sget_simple_extent_ndims(space) : 0;
    snow_status rc = SNOW_OK;
    if (n < 0 || (n > 0 && H5Sget_simple_extent_dims(space, dims, NULL) < 0))
        rc = snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read its shape", what);
    H5Sclose(space);
    *rank = n;
    return rc;
}

/* The dataset's type class/size/sign, and its name for messages. */
typedef struct type_info {
    H5T_class_t cls;
    size_t size;
    H5T_sign_t sign;
    char name[32];
} type_info;

static snow_status dataset_type(hid_t ds, const char *what, type_info *t)
{
    hid_t type = H5Dget_type(ds);
    if (type < 0) return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read its type", what);
    t->cls = H5Tget_class(type);
    t->size = H5Tget_size(type);
    t->sign = t->cls == H5T_INTEGER ? H5Tget_sign(type) : H5T_SGN_ERROR;
    snow_h5_type_name(type, t->name, sizeof t->name);
    H5Tclose(type);
    return SNOW_OK;
}

/* Where a dataset's bytes come from, before any is read: only from this
 * file (no external raw storage, no virtual dataset mapping other files or
 * datasets), through filters HDF5 has built in (no plugin is loaded for a
 * file), and no more than AMPLIFY_RATIO times what it stores, with the sum
 * of what all datasets store within the file's size. So a small file cannot
 * make the loader allocate much, and no file can make it read another. */
static snow_status check_storage(reader *r, hid_t ds, const char *what, int64_t declared_bytes)
{
    hid_t dcpl = H5Dget_create_plist(ds);
    if (dcpl < 0) return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read its storage properties", what);
    snow_status rc = SNOW_OK;
    H5D_layout_t layout = H5Pget_layout(dcpl);
    int external = H5Pget_external_count(dcpl);
    int nfilters = H5Pget_nfilters(dcpl);
    if (layout < 0 || external < 0 || nfilters < 0)
        rc = snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read its storage properties", what);
    else if (layout == H5D_VIRTUAL)
        rc = snow_fail(SNOW_ERR_FORMAT, "%s is a virtual dataset; scene files hold their data themselves", what);
    else if (external > 0)
        rc = snow_fail(SNOW_ERR_FORMAT, "%s uses external raw storage (its data in %d other file%s); scene "
                       "files hold their data themselves", what, external, external == 1 ? "" : "s");
    for (int i = 0; i < nfilters && rc == SNOW_OK; ++i) {
        unsigned flags = 0, config = 0;
        size_t nelem = 0;
        char name[64] = "";
        H5Z_filter_t id = H5Pget_filter2(dcpl, (unsigned)i, &flags, &nelem, NULL, sizeof name, name, &config);
        if (id != H5Z_FILTER_DEFLATE && id != H5Z_FILTER_SHUFFLE && id != H5Z_FILTER_FLETCHER32)
            rc = snow_fail(SNOW_ERR_FORMAT, "%s: filter %d ('%.40s') is not one of deflate, shuffle, fletcher32",
                           what, (int)id, name);
    }
    H5Pclose(dcpl);
    SNOW_FORWARD(rc);
    const hsize_t raw = H5Dget_storage_size(ds);
    SNOW_RETURN_IF(raw > (hsize_t)r->file_size || (long long)raw > r->file_size - r->stored, SNOW_ERR_FORMAT,
                   "%s: its datasets claim to store %llu more bytes in a file of %lld", what,
                   (unsigned long long)raw, r->file_size);
    const long long stored = (long long)raw;
    r->stored += stored;
    /* Divided, not multiplied: no overflow whatever the sizes. */
    SNOW_RETURN_IF(declared_bytes > AMPLIFY_SLACK && (declared_bytes - AMPLIFY_SLACK) / AMPLIFY_RATIO > stored,
                   SNOW_ERR_LIMIT,
                   "%s declares %lld bytes but stores only %lld (more than %d:1; never written?)", what,
                   (long long)declared_bytes, stored, AMPLIFY_RATIO);
    return SNOW_OK;
}

/* Conversions that would clip a value (f64 -> f32 overflow, a negative or
 * too-large deposit step) abort the read instead of changing the data. */
static H5T_conv_ret_t refuse_out_of_range(H5T_conv_except_t except, hid_t src, hid_t dst,
                                          void *src_buf, void *dst_buf, void *data)
{
    (void)src;
    (void)dst;
    (void)src_buf;
    (void)dst_buf;
    if (except == H5T_CONV_EXCEPT_RANGE_HI || except == H5T_CONV_EXCEPT_RANGE_LOW) {
        *(int *)data = 1;
        return H5T_CONV_ABORT;
    }
    return H5T_CONV_UNHANDLED;
}

static snow_status read_all(hid_t ds, hid_t mem_type, void *buf, const char *what, const char *target)
{
    int clipped = 0;
    hid_t dxpl = H5Pcreate(H5P_DATASET_XFER);
    if (dxpl < 0) return snow_h5_fail(SNOW_ERR_INTERNAL, "%s: cannot make a transfer property list", what);
    snow_status rc = SNOW_OK;
    if (H5Pset_type_conv_cb(dxpl, refuse_out_of_range, &clipped) < 0)
        rc = snow_h5_fail(SNOW_ERR_INTERNAL, "%s: cannot set the conversion check", what);
    else if (H5Dread(ds, mem_type, H5S_ALL, H5S_ALL, dxpl, buf) < 0)
        rc = clipped ? snow_fail(SNOW_ERR_FORMAT, "%s: a value does not fit %s", what, target)
                     : snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read the data", what);
    H5Pclose(dxpl);
    return rc;
}

/* ---- root attributes ---- */

static snow_status open_root_attr(hid_t root, const char *name, hid_t *attr)
{
    *attr = -1;
    htri_t has = H5Aexists(root, name);
    if (has < 0) return snow_h5_fail(SNOW_ERR_FORMAT, "root attribute '%s': cannot look it up", name);
    SNOW_RETURN_IF(has == 0, SNOW_ERR_FORMAT, "root attribute '%s' is missing", name);
    *attr = H5Aopen(root, name, H5P_DEFAULT);
    if (*attr < 0) return snow_h5_fail(SNOW_ERR_FORMAT, "root attribute '%s': cannot open it", name);
    return SNOW_OK;
}

static snow_status root_string(hid_t root, const char *name, char **value)
{
    char what[96];
    hid_t attr;
    *value = NULL;
    SNOW_FORWARD(open_root_attr(root, name, &attr));
    snprintf(what, sizeof what, "root attribute '%s'", name);
    snow_status rc = snow_h5_attr_read_string(attr, what, value);
    H5Aclose(attr);
    return rc;
}

static snow_status root_int(hid_t root, const char *name, int64_t *value)
{
    char what[96];
    hid_t attr;
    SNOW_FORWARD(open_root_attr(root, name, &attr));
    snprintf(what, sizeof what, "root attribute '%s'", name);
    snow_status rc = snow_h5_attr_read_int(attr, what, value);
    H5Aclose(attr);
    return rc;
}

/* Exactly `count` finite float values. */
static snow_status root_doubles(hid_t root, const char *name, int count, double *out)
{
    char what[96];
    hid_t attr;
    SNOW_FORWARD(open_root_attr(root, name, &attr));
    snprintf(what, sizeof what, "root attribute '%s'", name);
    double *values;
    int n;
    snow_status rc = snow_h5_attr_read_doubles(attr, what, &values, &n);
    H5Aclose(attr);
    SNOW_FORWARD(rc);
    if (n != count) {
        rc = snow_fail(SNOW_ERR_FORMAT, "%s: %d values, expected %d", what, n, count);
    } else {
        for (int k = 0; k < n && rc == SNOW_OK; ++k) {
            if (!snow_is_finite(values[k]))
                rc = snow_fail(SNOW_ERR_FORMAT, "%s: value %d (%g) is not finite", what, k, values[k]);
            out[k] = values[k];
        }
    }
    free(values);
    return rc;
}

typedef struct root_attrs {
    double voxel_size, origin[3], time;
    int64_t step;
} root_attrs;

static snow_status read_root_attrs(hid_t root, root_attrs *a)
{
    char *format;
    SNOW_FORWARD(root_string(root, "format", &format));
    int ok = strcmp(format, SNOW_FORMAT_NAME) == 0;
    if (!ok) {
        snow_status rc = snow_fail(SNOW_ERR_FORMAT, "root attribute 'format' is '%.64s', expected '%s'",
                                   format, SNOW_FORMAT_NAME);
        free(format);
        return rc;
    }
    free(format);
    int64_t version;
    SNOW_FORWARD(root_int(root, "format_version", &version));
    SNOW_RETURN_IF(version != SNOW_FORMAT_VERSION, SNOW_ERR_FORMAT,
                   "root attribute 'format_version' is %lld; this libsnow (%s) reads version %d only",
                   (long long)version, snow_version(), SNOW_FORMAT_VERSION);
    SNOW_FORWARD(root_doubles(root, "voxel_size", 1, &a->voxel_size));
    SNOW_RETURN_IF(!(a->voxel_size >= SNOW_FILE_VOXEL_SIZE_MIN && a->voxel_size <= SNOW_FILE_VOXEL_SIZE_MAX),
                   SNOW_ERR_FORMAT, "root attribute 'voxel_size' = %g m is outside the allowed range %g..%g m",
                   a->voxel_size, SNOW_FILE_VOXEL_SIZE_MIN, SNOW_FILE_VOXEL_SIZE_MAX);
    SNOW_FORWARD(root_doubles(root, "origin", 3, a->origin));
    for (int k = 0; k < 3; ++k)
        SNOW_RETURN_IF(fabs(a->origin[k]) > SNOW_FILE_COORD_MAX, SNOW_ERR_FORMAT,
                       "root attribute 'origin' value %d = %g m is outside the allowed range -%g..%g m", k,
                       a->origin[k], SNOW_FILE_COORD_MAX, SNOW_FILE_COORD_MAX);
    SNOW_FORWARD(root_doubles(root, "time", 1, &a->time));
    SNOW_RETURN_IF(fabs(a->time) > SNOW_FILE_TIME_MAX, SNOW_ERR_FORMAT,
                   "root attribute 'time' = %g s is outside the allowed range -%g..%g s", a->time,
                   SNOW_FILE_TIME_MAX, SNOW_FILE_TIME_MAX);
    SNOW_FORWARD(root_int(root, "step", &a->step));
    SNOW_RETURN_IF(a->step < 0 || a->step > SNOW_FILE_STEP_MAX, SNOW_ERR_FORMAT,
                   "root attribute 'step' = %lld is outside the allowed range 0..%lld (a clock that "
                   "cannot advance)", (long long)a->step, (long long)SNOW_FILE_STEP_MAX);
    return SNOW_OK;
}

/* ---- /voxels ---- */

/* Checks /voxels/material's rank, type and dims before anything is allocated. */
static snow_status check_material(reader *r, hid_t ds)
{
    const char *what = "/voxels/material";
    hsize_t dims[H5S_MAX_RANK];
    char shape[96];
    type_info t;
    SNOW_FORWARD(dataset_shape(ds, what, &r->rank, dims));
    SNOW_RETURN_IF(r->rank != 3, SNOW_ERR_FORMAT, "%s: rank %d, expected 3 ([nz, ny, nx])", what, r->rank);
    SNOW_FORWARD(dataset_type(ds, what, &t));
    SNOW_RETURN_IF(t.cls != H5T_INTEGER || t.size != 1 || t.sign != H5T_SGN_NONE, SNOW_ERR_FORMAT,
                   "%s: type %s, expected u8 (unsigned 8-bit integer)", what, t.name);
    format_shape(shape, sizeof shape, 3, dims);
    for (int k = 0; k < 3; ++k)
        SNOW_RETURN_IF(dims[k] == 0, SNOW_ERR_FORMAT,
                       "%s: shape %s [nz, ny, nx] has a zero dimension; a scene needs at least one voxel",
                       what, shape);
    for (int k = 0; k < 3; ++k)
        SNOW_RETURN_IF(dims[k] > SNOW_GRID_DIM_MAX, SNOW_ERR_LIMIT,
                       "%s: shape %s [nz, ny, nx]: n%c = %llu is outside the allowed range 1..%d",
                       what, shape, "zyx"[k], (unsigned long long)dims[k], SNOW_GRID_DIM_MAX);
    SNOW_FORWARD(snow_check_dims((int64_t)dims[2], (int64_t)dims[1], (int64_t)dims[0],
                                 r->def.max_voxels, what));
    memcpy(r->dims, dims, sizeof r->dims);
    return check_storage(r, ds, what, (int64_t)(dims[0] * dims[1] * dims[2]));
}

/* An optional per-voxel field: same shape as material, type class `cls`. */
static snow_status check_field(reader *r, hid_t ds, const char *what, H5T_class_t cls,
                               const char *expected)
{
    hsize_t dims[H5S_MAX_RANK];
    int rank = 0;
    char have[96], want[96];
    type_info t;
    SNOW_FORWARD(dataset_shape(ds, what, &rank, dims));
    int same = rank == 3 && memcmp(dims, r->dims, sizeof r->dims) == 0;
    SNOW_RETURN_IF(!same, SNOW_ERR_FORMAT, "%s: shape %s disagrees with /voxels/material %s",
                   what, rank > 8 ? "(rank > 8)" : format_shape(have, sizeof have, rank, dims),
                   format_shape(want, sizeof want, 3, r->dims));
    SNOW_FORWARD(dataset_type(ds, what, &t));
    SNOW_RETURN_IF(t.cls != cls, SNOW_ERR_FORMAT, "%s: type %s, expected %s", what, t.name, expected);
    SNOW_RETURN_IF(t.size < 1 || t.size > 16, SNOW_ERR_FORMAT, "%s: type %s of %zu bytes", what, t.name, t.size);
    return check_storage(r, ds, what, (int64_t)(dims[0] * dims[1] * dims[2] * t.size));
}

/* Opens an optional dataset below /voxels; *ds = -1 when absent. */
static snow_status open_field(hid_t voxels, const char *name, const char *what, int required, hid_t *ds)
{
    H5I_type_t kind;
    SNOW_FORWARD(open_member(voxels, name, what, required, ds, &kind));
    if (*ds >= 0 && kind != H5I_DATASET) {
        snow_h5_close(*ds);
        *ds = -1;
        return snow_fail(SNOW_ERR_FORMAT, "%s is not a dataset", what);
    }
    return SNOW_OK;
}

static snow_status read_fields(reader *r, hid_t voxels, const root_attrs *a)
{
    hid_t ds;
    SNOW_FORWARD(open_field(voxels, "material", "/voxels/material", 1, &ds));
    snow_status rc = check_material(r, ds);
    if (rc == SNOW_OK) {
        snow_grid_def gd = snow_grid_def_default();
        gd.nz = (int)r->dims[0];
        gd.ny = (int)r->dims[1];
        gd.nx = (int)r->dims[2];
        gd.voxel_size = a->voxel_size;
        memcpy(gd.origin, a->origin, sizeof gd.origin);
        gd.max_voxels = r->def.max_voxels;
        rc = snow_grid_create(&gd, &r->g);
    }
    if (rc == SNOW_OK) rc = snow_grid_set_clock(r->g, a->time, a->step);
    if (rc == SNOW_OK) rc = read_all(ds, H5T_NATIVE_UINT8, r->g->material, "/voxels/material", "u8");
    snow_h5_close(ds);
    SNOW_FORWARD(rc);

    SNOW_FORWARD(open_field(voxels, "temperature", "/voxels/temperature", 0, &ds));
    if (ds >= 0) {
        rc = check_field(r, ds, "/voxels/temperature", H5T_FLOAT, "a float type (f32)");
        if (rc == SNOW_OK) rc = snow_grid_add_temperature(r->g, 0.0f);
        if (rc == SNOW_OK)
            rc = read_all(ds, H5T_NATIVE_FLOAT, r->g->temperature, "/voxels/temperature", "f32");
        snow_h5_close(ds);
        SNOW_FORWARD(rc);
    }

    SNOW_FORWARD(open_field(voxels, "deposit_step", "/voxels/deposit_step", 0, &ds));
    if (ds >= 0) {
        rc = check_field(r, ds, "/voxels/deposit_step", H5T_INTEGER, "an integer type (u32)");
        if (rc == SNOW_OK) rc = snow_grid_add_deposit_step(r->g);
        if (rc == SNOW_OK)
            rc = read_all(ds, H5T_NATIVE_UINT32, r->g->deposit_step, "/voxels/deposit_step", "u32");
        snow_h5_close(ds);
        SNOW_FORWARD(rc);
    }
    return snow_grid_validate(r->g);
}

static snow_status read_voxels(reader *r, const root_attrs *a)
{
    hid_t voxels;
    H5I_type_t kind;
    SNOW_FORWARD(open_member(r->root, "voxels", "/voxels/material", 1, &voxels, &kind));
    snow_status rc = kind == H5I_GROUP ? read_fields(r, voxels, a)
                                       : snow_fail(SNOW_ERR_FORMAT, "/voxels is not a group");
    snow_h5_close(voxels);
    return rc;
}

/* ---- extra arrays: /<group>/<name> ---- */

/* The libsnow dtype of a file type, and the native type to read it as. */
static int dtype_of(const type_info *t, snow_dtype *dtype, hid_t *mem)
{
    static const struct {
        H5T_class_t cls;
        size_t size;
        H5T_sign_t sign;
        snow_dtype dtype;
    } table[] = {
        {H5T_INTEGER, 1, H5T_SGN_NONE, SNOW_DTYPE_U8},
        {H5T_INTEGER, 4, H5T_SGN_2, SNOW_DTYPE_I32},
        {H5T_INTEGER, 4, H5T_SGN_NONE, SNOW_DTYPE_U32},
        {H5T_INTEGER, 8, H5T_SGN_2, SNOW_DTYPE_I64},
        {H5T_FLOAT, 4, H5T_SGN_ERROR, SNOW_DTYPE_F32},
        {H5T_FLOAT, 8, H5T_SGN_ERROR, SNOW_DTYPE_F64},
    };
    for (size_t i = 0; i < sizeof table / sizeof table[0]; ++i) {
        if (table[i].cls != t->cls || table[i].size != t->size || table[i].sign != t->sign) continue;
        *dtype = table[i].dtype;
        *mem = -1;
        switch (*dtype) {
        case SNOW_DTYPE_U8: *mem = H5T_NATIVE_UINT8; break;
        case SNOW_DTYPE_I32: *mem = H5T_NATIVE_INT32; break;
        case SNOW_DTYPE_U32: *mem = H5T_NATIVE_UINT32; break;
        case SNOW_DTYPE_I64: *mem = H5T_NATIVE_INT64; break;
        case SNOW_DTYPE_F32: *mem = H5T_NATIVE_FLOAT; break;
        case SNOW_DTYPE_F64: *mem = H5T_NATIVE_DOUBLE; break;
        }
        return 1;
    }
    return 0;
}

static snow_status read_array(reader *r, hid_t ds, const char *group, const char *name)
{
    char what[300], path[300];
    snprintf(what, sizeof what, "/%s/%s", group, name);
    snprintf(path, sizeof path, "%s/%s", group, name);
    hsize_t dims[H5S_MAX_RANK];
    int rank = 0;
    type_info t;
    snow_dtype dtype;
    hid_t mem = -1;
    SNOW_FORWARD(dataset_shape(ds, what, &rank, dims));
    SNOW_RETURN_IF(rank < 1 || rank > 4, SNOW_ERR_FORMAT, "%s: rank %d, expected 1..4", what, rank);
    SNOW_FORWARD(dataset_type(ds, what, &t));
    SNOW_RETURN_IF(!dtype_of(&t, &dtype, &mem), SNOW_ERR_FORMAT,
                   "%s: type %s is not one of u8, i32, u32, i64, f32, f64", what, t.name);
    /* What is left of the budget for all extra arrays together. */
    const int64_t max_bytes = r->def.max_array_bytes - r->array_bytes;
    const int64_t elem = (int64_t)snow_dtype_size(dtype);
    int64_t shape[4], count = 1;
    char text[128];
    for (int k = 0; k < rank; ++k) {
        int too_big = dims[k] > (hsize_t)INT64_MAX
                      || (dims[k] > 0 && count > max_bytes / elem / (int64_t)dims[k]);
        SNOW_RETURN_IF(too_big, SNOW_ERR_LIMIT,
                       "%s: shape %s does not fit what is left (%lld bytes) of the budget for extra "
                       "arrays (snow_load_def.max_array_bytes = %lld)",
                       what, format_shape(text, sizeof text, rank, dims), (long long)max_bytes,
                       (long long)r->def.max_array_bytes);
        shape[k] = (int64_t)dims[k];
        count *= shape[k];
    }
    SNOW_FORWARD(check_storage(r, ds, what, count * (int64_t)t.size));
    r->array_bytes += count * elem;
    size_t bytes = (size_t)(count * elem);
    void *buf = malloc(bytes ? bytes : 1);
    SNOW_RETURN_IF(buf == NULL, SNOW_ERR_NOMEM, "%s: out of memory for %zu bytes", what, bytes);
    snow_status rc = count > 0 ? read_all(ds, mem, buf, what, t.name) : SNOW_OK;
    if (rc == SNOW_OK) {
        rc = snow_grid_set_array(r->g, path, dtype, rank, shape, buf);
        if (rc == SNOW_ERR_ARGUMENT) { /* a name libsnow cannot hold */
            snow_error_prefix("%s: cannot be kept", what);
            rc = SNOW_ERR_FORMAT;
        }
    }
    free(buf);
    return rc;
}

static snow_status read_array_group(reader *r, hid_t group, const char *gname)
{
    char what[300];
    snprintf(what, sizeof what, "/%s", gname);
    snow_h5_names names;
    SNOW_FORWARD(snow_h5_link_names(group, what, &names));
    snow_status rc = SNOW_OK;
    for (int i = 0; i < names.count && rc == SNOW_OK; ++i) {
        char member[300];
        snprintf(member, sizeof member, "/%s/%s", gname, names.names[i]);
        hid_t obj;
        H5I_type_t kind;
        rc = open_member(group, names.names[i], member, 1, &obj, &kind);
        if (rc == SNOW_OK && kind == H5I_DATASET) rc = read_array(r, obj, gname, names.names[i]);
        snow_h5_close(obj); /* subgroups and named types are not scene state */
    }
    snow_h5_names_free(&names);
    return rc;
}

static snow_status read_arrays(reader *r, const snow_h5_names *top)
{
    snow_status rc = SNOW_OK;
    for (int i = 0; i < top->count && rc == SNOW_OK; ++i) {
        const char *name = top->names[i];
        if (strcmp(name, "voxels") == 0 || strcmp(name, "history") == 0) continue;
        char what[300];
        snprintf(what, sizeof what, "/%s", name);
        hid_t obj;
        H5I_type_t kind;
        rc = open_member(r->root, name, what, 1, &obj, &kind);
        if (rc == SNOW_OK && kind == H5I_GROUP) rc = read_array_group(r, obj, name);
        snow_h5_close(obj); /* datasets at the root are not scene state */
    }
    return rc;
}

/* ---- /flakes: the snowfall's state, used by fall and render ---- */

static snow_status check_flake_values(const float *v, int64_t n, const char *name, double limit,
                                      const char *unit)
{
    for (int64_t i = 0; i < 3 * n; ++i)
        SNOW_RETURN_IF(!(fabs((double)v[i]) <= limit), SNOW_ERR_FORMAT,
                       "/%s: flake %lld component %d = %g %s is outside the allowed range -%g..%g",
                       name, (long long)(i / 3), (int)(i % 3), (double)v[i], unit, limit, limit);
    return SNOW_OK;
}

/* Either no /flakes at all, or all three arrays, consistent (snow_flakes_get)
 * and in range. */
static snow_status check_flakes(const snow_grid *g)
{
    snow_flakes_view f;
    SNOW_FORWARD(snow_flakes_get(g, &f));
    if (!f.present) return SNOW_OK;
    SNOW_FORWARD(check_flake_values(f.position, f.count, "flakes/position", SNOW_FILE_COORD_MAX, "m"));
    SNOW_FORWARD(check_flake_values(f.velocity, f.count, "flakes/velocity", SNOW_FILE_SPEED_MAX, "m/s"));
    for (int64_t i = 0; i < f.count; ++i)
        SNOW_RETURN_IF(f.landed[i] > 1, SNOW_ERR_FORMAT, "/flakes/landed: flake %lld is %u, expected 0 or 1",
                       (long long)i, (unsigned)f.landed[i]);
    return SNOW_OK;
}

/* ---- /history/<n>_<stage> ---- */

static long long numeric_prefix(const char *s)
{
    if (*s < '0' || *s > '9') return LLONG_MAX;
    long long v = 0;
    for (; *s >= '0' && *s <= '9'; ++s) v = v > (LLONG_MAX - 9) / 10 ? LLONG_MAX - 1 : 10 * v + (*s - '0');
    return v;
}

static int by_prefix(const void *pa, const void *pb)
{
    const char *a = *(const char *const *)pa, *b = *(const char *const *)pb;
    long long na = numeric_prefix(a), nb = numeric_prefix(b);
    if (na != nb) return na < nb ? -1 : 1;
    return strcmp(a, b);
}

static snow_status read_history_attr(snow_history_entry *e, hid_t attr, const char *key, const char *what)
{
    hid_t type = H5Aget_type(attr);
    if (type < 0) return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read its type", what);
    H5T_class_t cls = H5Tget_class(type);
    char tname[32];
    snow_h5_type_name(type, tname, sizeof tname);
    H5Tclose(type);
    snow_status rc;
    if (cls == H5T_INTEGER) {
        int64_t v;
        rc = snow_h5_attr_read_int(attr, what, &v);
        if (rc == SNOW_OK) rc = snow_history_set_int(e, key, v);
    } else if (cls == H5T_FLOAT) {
        double *v;
        int n;
        rc = snow_h5_attr_read_doubles(attr, what, &v, &n);
        if (rc == SNOW_OK) rc = snow_history_set_doubles(e, key, n, v);
        free(v);
    } else if (cls == H5T_STRING) {
        char *v;
        rc = snow_h5_attr_read_string(attr, what, &v);
        if (rc == SNOW_OK) rc = snow_history_set_string(e, key, v);
        free(v);
    } else {
        return snow_fail(SNOW_ERR_FORMAT, "%s: type %s, expected an integer, a float or a string", what, tname);
    }
    if (rc == SNOW_ERR_ARGUMENT) { /* a key libsnow cannot hold */
        snow_error_prefix("%s", what);
        rc = SNOW_ERR_FORMAT;
    }
    return rc;
}

static snow_status read_history_entry(reader *r, hid_t group, const char *name, const char *what)
{
    snow_history_entry *e;
    snow_status rc = snow_history_adopt(r->g, name, &e);
    if (rc != SNOW_OK) {
        snow_error_prefix("%s", what);
        return rc == SNOW_ERR_ARGUMENT ? SNOW_ERR_FORMAT : rc;
    }
    snow_h5_names attrs;
    SNOW_FORWARD(snow_h5_attr_names(group, what, &attrs));
    for (int i = 0; i < attrs.count && rc == SNOW_OK; ++i) {
        char awhat[400];
        snprintf(awhat, sizeof awhat, "%s: attribute '%s'", what, attrs.names[i]);
        hid_t attr = H5Aopen(group, attrs.names[i], H5P_DEFAULT);
        if (attr < 0) {
            rc = snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot open it", awhat);
            break;
        }
        rc = read_history_attr(e, attr, attrs.names[i], awhat);
        H5Aclose(attr);
    }
    snow_h5_names_free(&attrs);
    return rc;
}

static snow_status read_history_group(reader *r, hid_t history)
{
    snow_h5_names names;
    SNOW_FORWARD(snow_h5_link_names(history, "/history", &names));
    if (!names.by_creation && names.count > 1)
        qsort(names.names, (size_t)names.count, sizeof names.names[0], by_prefix);
    snow_status rc = SNOW_OK;
    for (int i = 0; i < names.count && rc == SNOW_OK; ++i) {
        char what[300];
        snprintf(what, sizeof what, "/history/%s", names.names[i]);
        hid_t obj;
        H5I_type_t kind;
        rc = open_member(history, names.names[i], what, 1, &obj, &kind);
        if (rc == SNOW_OK && kind != H5I_GROUP) rc = snow_fail(SNOW_ERR_FORMAT, "%s is not a group", what);
        if (rc == SNOW_OK) rc = read_history_entry(r, obj, names.names[i], what);
        snow_h5_close(obj);
    }
    snow_h5_names_free(&names);
    return rc;
}

static snow_status read_history(reader *r)
{
    hid_t history;
    H5I_type_t kind;
    SNOW_FORWARD(open_member(r->root, "history", "/history", 0, &history, &kind));
    if (history < 0) return SNOW_OK;
    snow_status rc = kind == H5I_GROUP ? read_history_group(r, history)
                                       : snow_fail(SNOW_ERR_FORMAT, "/history is not a group");
    snow_h5_close(history);
    return rc;
}

/* ---- the whole file ---- */

static snow_status read_scene(reader *r)
{
    root_attrs a;
    SNOW_FORWARD(read_root_attrs(r->root, &a));
    SNOW_FORWARD(read_voxels(r, &a));
    snow_h5_names top;
    SNOW_FORWARD(snow_h5_link_names(r->root, "/", &top));
    snow_status rc = read_arrays(r, &top);
    snow_h5_names_free(&top);
    SNOW_FORWARD(rc);
    SNOW_FORWARD(check_flakes(r->g));
    SNOW_FORWARD(snow_surface_validate(r->g)); /* the object surfaces' own checks (libsnow/surface.c) */
    return read_history(r);
}

static snow_status load_file(const char *path, long long size, const snow_load_def *def, snow_grid **out)
{
    reader r;
    memset(&r, 0, sizeof r);
    r.def = *def;
    r.file_size = size;
    r.root = -1;
    /* STRONG: closing the file closes every object still open in it, so an
     * HDF5 error path that leaves one open (reported for H5Oopen on corrupted
     * object headers) cannot keep the file and its memory alive until the
     * library shuts down ("infinite loop closing library"). */
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (fapl < 0 || H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG) < 0) {
        snow_status rc = snow_h5_fail(SNOW_ERR_INTERNAL, "cannot make the file access property list");
        snow_h5_close(fapl);
        return rc;
    }
    hid_t file = H5Fopen(path, H5F_ACC_RDONLY, fapl);
    H5Pclose(fapl);
    if (file < 0) return snow_h5_fail(SNOW_ERR_FORMAT, "HDF5 cannot open the file");
    snow_status rc = SNOW_OK;
    r.root = H5Gopen2(file, "/", H5P_DEFAULT);
    if (r.root < 0) rc = snow_h5_fail(SNOW_ERR_FORMAT, "cannot open the root group");
    if (rc == SNOW_OK) rc = read_scene(&r);
    snow_h5_close(r.root);
    H5Fclose(file);
    if (rc != SNOW_OK) {
        snow_grid_free(r.g);
        return rc;
    }
    *out = r.g;
    return SNOW_OK;
}

snow_status snow_grid_load(const char *path, const snow_load_def *def, snow_grid **out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "snow_grid_load: out is NULL");
    *out = NULL;
    SNOW_RETURN_IF(path == NULL || path[0] == '\0', SNOW_ERR_ARGUMENT, "snow_grid_load: path is NULL or empty");
    snow_load_def d = snow_load_def_default();
    if (def != NULL) {
        SNOW_FORWARD(snow_load_def_validate(def));
        d = *def;
    }
    long long base = 0, size = 0;
    snow_status rc = check_file(path, &base, &size);
    if (rc == SNOW_OK) rc = snow_h5_check_global_heaps(path, base);
    if (rc == SNOW_OK) {
        snow_h5_quiet quiet;
        snow_h5_quiet_begin(&quiet);
        rc = load_file(path, size, &d, out);
        snow_h5_quiet_end(&quiet);
    }
    if (rc != SNOW_OK) snow_error_prefix("%s", path);
    return rc;
}
