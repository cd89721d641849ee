/* HDF5 helpers shared by the scene reader and writer (see io_common.h). */
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io_common.h"

/* ---- automatic error printing ---- */

void snow_h5_quiet_begin(snow_h5_quiet *q)
{
    q->func = NULL;
    q->data = NULL;
    /* A host that set its printer with H5Eset_auto1 cannot be read back
     * this way: leave its setting alone rather than lose it. */
    q->saved = H5Eget_auto2(H5E_DEFAULT, &q->func, &q->data) >= 0;
    if (q->saved) H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}

void snow_h5_quiet_end(const snow_h5_quiet *q)
{
    if (q->saved) H5Eset_auto2(H5E_DEFAULT, q->func, q->data);
}

/* ---- the error stack as text ---- */

typedef struct stack_text {
    char api[256];   /* the API call that failed (top of the stack) */
    char inner[256]; /* where the error was first detected */
    unsigned depth;
    int out_of_memory; /* an entry says an allocation failed */
} stack_text;

static herr_t walk_error(unsigned n, const H5E_error2_t *err, void *data)
{
    stack_text *t = data;
    const char *func = err->func_name ? err->func_name : "?";
    const char *desc = err->desc ? err->desc : "";
    if (n == 0) snprintf(t->api, sizeof t->api, "%s(): %s", func, desc);
    snprintf(t->inner, sizeof t->inner, "%s", desc);
    t->depth = n + 1;
    t->out_of_memory |= err->maj_num == H5E_RESOURCE && (err->min_num == H5E_NOSPACE || err->min_num == H5E_CANTALLOC);
    return 0;
}

/* The text, and whether HDF5 failed for want of memory. */
static int error_text(char *buf, size_t size)
{
    stack_text t;
    memset(&t, 0, sizeof t);
    if (size == 0) return 0;
    buf[0] = '\0';
    if (H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, walk_error, &t) < 0 || t.depth == 0) return 0;
    /* The innermost text usually says what happened ("object 'x' doesn't
     * exist", "errno = 2"); the API line says which call it was. */
    if (t.depth > 1 && t.inner[0] != '\0' && strstr(t.api, t.inner) == NULL)
        snprintf(buf, size, "%s: %s", t.api, t.inner);
    else
        snprintf(buf, size, "%s", t.api);
    return t.out_of_memory;
}

void snow_h5_error_text(char *buf, size_t size) { (void)error_text(buf, size); }

snow_status snow_h5_fail(snow_status status, const char *fmt, ...)
{
    char what[512], detail[600];
    /* A read HDF5 could not make room for is out of memory, not a bad file
     * (a contained load's child then reports its limit, io_contain.c). */
    if (error_text(detail, sizeof detail) && status == SNOW_ERR_FORMAT) status = SNOW_ERR_NOMEM;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    if (detail[0] != '\0') return snow_fail(status, "%s (HDF5: %s)", what, detail);
    return snow_fail(status, "%s", what);
}

/* ---- ids ---- */

herr_t snow_h5_close(hid_t id)
{
    if (id < 0) return 0;
    switch (H5Iget_type(id)) {
    case H5I_FILE: return H5Fclose(id);
    case H5I_GROUP: return H5Gclose(id);
    case H5I_DATASET: return H5Dclose(id);
    case H5I_DATASPACE: return H5Sclose(id);
    case H5I_DATATYPE: return H5Tclose(id);
    case H5I_ATTR: return H5Aclose(id);
    case H5I_GENPROP_LST: return H5Pclose(id);
    default: return H5Idec_ref(id) < 0 ? -1 : 0;
    }
}

int64_t snow_h5_space_elements(hid_t space)
{
    hssize_t n = H5Sget_simple_extent_npoints(space);
    return n < 0 ? -1 : (int64_t)n;
}

const char *snow_h5_type_name(hid_t type, char *buf, size_t size)
{
    size_t bytes = H5Tget_size(type);
    switch (H5Tget_class(type)) {
    case H5T_INTEGER:
        snprintf(buf, size, "%c%zu", H5Tget_sign(type) == H5T_SGN_NONE ? 'u' : 'i', 8 * bytes);
        break;
    case H5T_FLOAT: snprintf(buf, size, "f%zu", 8 * bytes); break;
    case H5T_STRING: snprintf(buf, size, "string"); break;
    case H5T_BITFIELD: snprintf(buf, size, "bitfield"); break;
    case H5T_OPAQUE: snprintf(buf, size, "opaque"); break;
    case H5T_COMPOUND: snprintf(buf, size, "compound"); break;
    case H5T_REFERENCE: snprintf(buf, size, "reference"); break;
    case H5T_ENUM: snprintf(buf, size, "enum"); break;
    case H5T_VLEN: snprintf(buf, size, "variable-length sequence"); break;
    case H5T_ARRAY: snprintf(buf, size, "array"); break;
    default: snprintf(buf, size, "unknown type"); break;
    }
    return buf;
}

/* ---- names in a stable order ---- */

void snow_h5_names_free(snow_h5_names *n)
{
    for (int i = 0; i < n->count; ++i) free(n->names[i]);
    free(n->names);
    n->names = NULL;
    n->count = 0;
}

static snow_status names_push(snow_h5_names *n, int *capacity, const char *name, size_t len)
{
    if (n->count == *capacity) {
        int cap = *capacity ? 2 * *capacity : 16;
        char **grown = realloc(n->names, (size_t)cap * sizeof *grown);
        SNOW_RETURN_IF(grown == NULL, SNOW_ERR_NOMEM, "out of memory listing names");
        n->names = grown;
        *capacity = cap;
    }
    char *copy = malloc(len + 1);
    SNOW_RETURN_IF(copy == NULL, SNOW_ERR_NOMEM, "out of memory listing names");
    memcpy(copy, name, len);
    copy[len] = '\0';
    n->names[n->count++] = copy;
    return SNOW_OK;
}

/* The creation-order flags of a group's links or attributes (0 if unknown). */
static unsigned creation_flags(hid_t obj, int for_attrs)
{
    hid_t plist = -1;
    switch (H5Iget_type(obj)) {
    case H5I_GROUP: plist = H5Gget_create_plist(obj); break;
    case H5I_DATASET: plist = H5Dget_create_plist(obj); break;
    default: return 0;
    }
    if (plist < 0) return 0;
    unsigned flags = 0;
    herr_t err = for_attrs ? H5Pget_attr_creation_order(plist, &flags)
                           : H5Pget_link_creation_order(plist, &flags);
    H5Pclose(plist);
    return err < 0 ? 0 : flags;
}

static snow_status list_links(hid_t group, H5_index_t index, hsize_t total, const char *what,
                              snow_h5_names *out)
{
    int capacity = 0;
    for (hsize_t i = 0; i < total; ++i) {
        ssize_t len = H5Lget_name_by_idx(group, ".", index, H5_ITER_INC, i, NULL, 0, H5P_DEFAULT);
        if (len < 0) return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read the name of link %llu",
                                         what, (unsigned long long)i);
        char *buf = malloc((size_t)len + 1);
        SNOW_RETURN_IF(buf == NULL, SNOW_ERR_NOMEM, "out of memory listing names");
        if (H5Lget_name_by_idx(group, ".", index, H5_ITER_INC, i, buf, (size_t)len + 1, H5P_DEFAULT) < 0) {
            free(buf);
            return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read the name of link %llu",
                                what, (unsigned long long)i);
        }
        snow_status rc = names_push(out, &capacity, buf, (size_t)len);
        free(buf);
        SNOW_FORWARD(rc);
    }
    return SNOW_OK;
}

snow_status snow_h5_link_names(hid_t group, const char *what, snow_h5_names *out)
{
    memset(out, 0, sizeof *out);
    H5G_info_t info;
    if (H5Gget_info(group, &info) < 0)
        return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot list its members", what);
    SNOW_RETURN_IF(info.nlinks > (hsize_t)(INT_MAX / 2), SNOW_ERR_LIMIT,
                   "%s: %llu members is too many", what, (unsigned long long)info.nlinks);
    if (creation_flags(group, 0) & H5P_CRT_ORDER_TRACKED) {
        if (list_links(group, H5_INDEX_CRT_ORDER, info.nlinks, what, out) == SNOW_OK) {
            out->by_creation = 1;
            return SNOW_OK;
        }
        snow_h5_names_free(out); /* tracked but unreadable: fall back to names */
    }
    snow_status rc = list_links(group, H5_INDEX_NAME, info.nlinks, what, out);
    if (rc != SNOW_OK) snow_h5_names_free(out);
    return rc;
}

typedef struct attr_walk {
    snow_h5_names *out;
    int capacity;
    snow_status rc;
} attr_walk;

static herr_t collect_attr(hid_t loc, const char *name, const H5A_info_t *info, void *data)
{
    (void)loc;
    (void)info;
    attr_walk *w = data;
    w->rc = names_push(w->out, &w->capacity, name, strlen(name));
    return w->rc == SNOW_OK ? 0 : 1; /* positive: stop without an HDF5 error */
}

static snow_status list_attrs(hid_t obj, H5_index_t index, const char *what, snow_h5_names *out)
{
    attr_walk w = {out, 0, SNOW_OK};
    hsize_t at = 0;
    herr_t err = H5Aiterate2(obj, index, H5_ITER_INC, &at, collect_attr, &w);
    if (w.rc != SNOW_OK) return w.rc;
    if (err < 0) return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot list its attributes", what);
    return SNOW_OK;
}

snow_status snow_h5_attr_names(hid_t obj, const char *what, snow_h5_names *out)
{
    memset(out, 0, sizeof *out);
    if (creation_flags(obj, 1) & H5P_CRT_ORDER_TRACKED) {
        if (list_attrs(obj, H5_INDEX_CRT_ORDER, what, out) == SNOW_OK) {
            out->by_creation = 1;
            return SNOW_OK;
        }
        snow_h5_names_free(out);
    }
    snow_status rc = list_attrs(obj, H5_INDEX_NAME, what, out);
    if (rc != SNOW_OK) snow_h5_names_free(out);
    return rc;
}

snow_status snow_h5_group_create(hid_t loc, const char *name, const char *what, hid_t *out)
{
    *out = -1;
    hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
    if (gcpl < 0) return snow_h5_fail(SNOW_ERR_IO, "%s: cannot make a group property list", what);
    const unsigned order = H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED;
    snow_status rc = SNOW_OK;
    if (H5Pset_link_creation_order(gcpl, order) < 0 || H5Pset_attr_creation_order(gcpl, order) < 0)
        rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot ask for creation order", what);
    else if ((*out = H5Gcreate2(loc, name, H5P_DEFAULT, gcpl, H5P_DEFAULT)) < 0)
        rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot create the group", what);
    H5Pclose(gcpl);
    return rc;
}

/* ---- reading attributes ---- */

enum { ATTR_BYTES_MAX = 1 << 20 };

/* The bytes of stored data HDF5 copies per value when it reads an attribute:
 * the file type's size, or for a variable-length value its heap descriptor
 * (4-byte length, collection address, 4-byte index); 0 if unknown. */
static size_t stored_value_size(hid_t attr, hid_t type)
{
    if (H5Tis_variable_str(type) <= 0 && H5Tget_class(type) != H5T_VLEN) return H5Tget_size(type);
    hid_t file = H5Iget_file_id(attr);
    hid_t fcpl = file >= 0 ? H5Fget_create_plist(file) : -1;
    size_t sizeof_addr = 0, sizeof_size = 0;
    if (fcpl < 0 || H5Pget_sizes(fcpl, &sizeof_addr, &sizeof_size) < 0) sizeof_addr = 0;
    snow_h5_close(fcpl);
    snow_h5_close(file);
    return sizeof_addr ? 8 + sizeof_addr : 0;
}

/* The type and number of values of an attribute, for the readers below. */
static snow_status attr_shape(hid_t attr, const char *what, hid_t *type, int64_t *count)
{
    *count = 0;
    *type = H5Aget_type(attr);
    if (*type < 0) return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read its type", what);
    hid_t space = H5Aget_space(attr);
    if (space < 0) {
        snow_status rc = snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read its shape", what);
        H5Tclose(*type);
        return rc;
    }
    *count = snow_h5_space_elements(space);
    H5Sclose(space);
    /* An attribute lives in an object header (64 KiB at most unless stored
     * densely): one declaring more would only make HDF5 allocate for it. */
    const size_t bytes = H5Tget_size(*type);
    if (*count < 0 || bytes == 0 || (uint64_t)*count > ATTR_BYTES_MAX / bytes) {
        snow_status rc = snow_fail(SNOW_ERR_FORMAT, "%s: %lld values of %zu bytes is more than the %d bytes "
                                   "an attribute may hold", what, (long long)*count, bytes, ATTR_BYTES_MAX);
        H5Tclose(*type);
        *type = -1;
        return rc;
    }
    /* H5Aread copies count x that many bytes out of the stored data without
     * comparing it with what the object header held (HDF5 1.10.8 and 1.14.6:
     * a heap overflow in H5A__read, fuzz/corpus/fixed_attr_short_storage_H5A__read_overflow.h5). */
    const size_t per_value = stored_value_size(attr, *type);
    const hsize_t stored = H5Aget_storage_size(attr);
    if (per_value == 0 || stored < (hsize_t)*count * per_value) {
        snow_status rc = snow_fail(SNOW_ERR_FORMAT, "%s: stores %llu bytes for %lld values of %zu bytes; "
                                   "the attribute is damaged", what, (unsigned long long)stored,
                                   (long long)*count, per_value);
        H5Tclose(*type);
        *type = -1;
        return rc;
    }
    return SNOW_OK;
}

snow_status snow_h5_attr_read_int(hid_t attr, const char *what, int64_t *value)
{
    hid_t type = -1;
    int64_t count = 0;
    char tname[32];
    SNOW_FORWARD(attr_shape(attr, what, &type, &count));
    snow_status rc = SNOW_OK;
    if (H5Tget_class(type) != H5T_INTEGER) {
        rc = snow_fail(SNOW_ERR_FORMAT, "%s: type %s, expected an integer", what,
                       snow_h5_type_name(type, tname, sizeof tname));
    } else if (count != 1) {
        rc = snow_fail(SNOW_ERR_FORMAT, "%s: %lld values, expected one", what, (long long)count);
    } else if (H5Tget_size(type) > 8) {
        rc = snow_fail(SNOW_ERR_FORMAT, "%s: type %s is wider than 64 bits", what,
                       snow_h5_type_name(type, tname, sizeof tname));
    } else if (H5Tget_sign(type) == H5T_SGN_NONE && H5Tget_size(type) == 8) {
        uint64_t u = 0;
        if (H5Aread(attr, H5T_NATIVE_UINT64, &u) < 0)
            rc = snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read it", what);
        else if (u > (uint64_t)INT64_MAX)
            rc = snow_fail(SNOW_ERR_FORMAT, "%s: value %llu does not fit a signed 64-bit integer",
                           what, (unsigned long long)u);
        else
            *value = (int64_t)u;
    } else if (H5Aread(attr, H5T_NATIVE_INT64, value) < 0) {
        rc = snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read it", what);
    }
    H5Tclose(type);
    return rc;
}

snow_status snow_h5_attr_read_doubles(hid_t attr, const char *what, double **values, int *count)
{
    hid_t type = -1;
    int64_t n = 0;
    char tname[32];
    *values = NULL;
    *count = 0;
    SNOW_FORWARD(attr_shape(attr, what, &type, &n));
    snow_status rc = SNOW_OK;
    if (H5Tget_class(type) != H5T_FLOAT) {
        rc = snow_fail(SNOW_ERR_FORMAT, "%s: type %s, expected a float", what,
                       snow_h5_type_name(type, tname, sizeof tname));
    } else if (n < 1 || n > INT_MAX / 8) {
        rc = snow_fail(SNOW_ERR_FORMAT, "%s: %lld values, expected 1..%d", what, (long long)n, INT_MAX / 8);
    } else if ((*values = malloc((size_t)n * sizeof(double))) == NULL) {
        rc = snow_fail(SNOW_ERR_NOMEM, "%s: out of memory for %lld values", what, (long long)n);
    } else if (H5Aread(attr, H5T_NATIVE_DOUBLE, *values) < 0) {
        rc = snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read it", what);
        free(*values);
        *values = NULL;
    } else {
        *count = (int)n;
    }
    H5Tclose(type);
    return rc;
}

static snow_status read_variable_string(hid_t attr, hid_t type, const char *what, char **value)
{
    /* The characters' own type: HDF5 1.10 sizes its conversion buffer as
     * length x character size before reading, so a corrupted character size
     * (seen: 2^31 + 1 bytes) is an allocation of gigabytes. The global heap
     * the characters come from was checked before the file was opened
     * (io_heap.c). */
    hid_t chars = H5Tget_super(type);
    size_t char_size = chars >= 0 ? H5Tget_size(chars) : 0;
    if (chars >= 0) H5Tclose(chars);
    SNOW_RETURN_IF(char_size != 1, SNOW_ERR_FORMAT,
                   "%s: variable-length string of %zu-byte characters, expected 1-byte characters", what,
                   char_size);
    hid_t mem = H5Tcopy(H5T_C_S1);
    char *raw = NULL;
    snow_status rc = SNOW_OK;
    if (mem < 0 || H5Tset_size(mem, H5T_VARIABLE) < 0 || H5Tset_cset(mem, H5Tget_cset(type)) < 0
        || H5Aread(attr, mem, &raw) < 0) {
        rc = snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read the string", what);
    } else {
        const char *s = raw ? raw : "";
        *value = malloc(strlen(s) + 1);
        if (*value == NULL) rc = snow_fail(SNOW_ERR_NOMEM, "%s: out of memory", what);
        else strcpy(*value, s);
    }
    if (raw != NULL) H5free_memory(raw);
    if (mem >= 0) H5Tclose(mem);
    return rc;
}

static snow_status read_fixed_string(hid_t attr, hid_t type, const char *what, char **value)
{
    size_t n = H5Tget_size(type);
    SNOW_RETURN_IF(n == 0 || n > (size_t)ATTR_BYTES_MAX, SNOW_ERR_FORMAT,
                   "%s: fixed string of %zu bytes is out of range", what, n);
    char *buf = malloc(n + 1);
    SNOW_RETURN_IF(buf == NULL, SNOW_ERR_NOMEM, "%s: out of memory", what);
    if (H5Aread(attr, type, buf) < 0) {
        free(buf);
        return snow_h5_fail(SNOW_ERR_FORMAT, "%s: cannot read the string", what);
    }
    buf[n] = '\0';
    if (H5Tget_strpad(type) == H5T_STR_SPACEPAD) {
        size_t len = strlen(buf);
        while (len > 0 && buf[len - 1] == ' ') buf[--len] = '\0';
    }
    *value = buf;
    return SNOW_OK;
}

snow_status snow_h5_attr_read_string(hid_t attr, const char *what, char **value)
{
    hid_t type = -1;
    int64_t count = 0;
    char tname[32];
    *value = NULL;
    SNOW_FORWARD(attr_shape(attr, what, &type, &count));
    snow_status rc;
    if (H5Tget_class(type) != H5T_STRING)
        rc = snow_fail(SNOW_ERR_FORMAT, "%s: type %s, expected a string", what,
                       snow_h5_type_name(type, tname, sizeof tname));
    else if (count != 1)
        rc = snow_fail(SNOW_ERR_FORMAT, "%s: %lld strings, expected one", what, (long long)count);
    else if (H5Tis_variable_str(type) > 0)
        rc = read_variable_string(attr, type, what, value);
    else
        rc = read_fixed_string(attr, type, what, value);
    H5Tclose(type);
    return rc;
}

/* ---- writing attributes ---- */

static snow_status write_attr(hid_t loc, const char *name, hid_t file_type, hid_t mem_type,
                              hid_t space, const void *data, const char *what)
{
    snow_status rc = SNOW_OK;
    if (space < 0) return snow_h5_fail(SNOW_ERR_IO, "%s: cannot make its dataspace", what);
    hid_t attr = H5Acreate2(loc, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (attr < 0) rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot create it", what);
    else if (H5Awrite(attr, mem_type, data) < 0) rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot write it", what);
    if (attr >= 0 && H5Aclose(attr) < 0 && rc == SNOW_OK)
        rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot close it", what);
    H5Sclose(space);
    return rc;
}

snow_status snow_h5_attr_write_int(hid_t loc, const char *name, int64_t value, const char *what)
{
    return write_attr(loc, name, H5T_STD_I64LE, H5T_NATIVE_INT64, H5Screate(H5S_SCALAR), &value, what);
}

snow_status snow_h5_attr_write_doubles(hid_t loc, const char *name, int count,
                                       const double *values, int as_array, const char *what)
{
    hsize_t dims[1] = {(hsize_t)count};
    hid_t space = (count == 1 && !as_array) ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims, NULL);
    return write_attr(loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, space, values, what);
}

snow_status snow_h5_attr_write_string(hid_t loc, const char *name, const char *value,
                                      const char *what)
{
    hid_t type = H5Tcopy(H5T_C_S1);
    if (type < 0 || H5Tset_size(type, H5T_VARIABLE) < 0 || H5Tset_cset(type, H5T_CSET_UTF8) < 0) {
        snow_status rc = snow_h5_fail(SNOW_ERR_IO, "%s: cannot make a string type", what);
        if (type >= 0) H5Tclose(type);
        return rc;
    }
    snow_status rc = write_attr(loc, name, type, type, H5Screate(H5S_SCALAR), &value, what);
    H5Tclose(type);
    return rc;
}
