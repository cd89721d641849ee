/* Private HDF5 helpers shared by the scene reader and writer (io_read.c,
 * io_write.c): the quiet guard for HDF5's automatic error printing, turning
 * HDF5's error stack into our message, closing ids, listing names in a
 * stable order, and reading/writing the attribute kinds of the format.
 *
 * Messages made here carry no file path: the public entry points prefix it
 * once (snow_error_prefix). Never call any of this inside an OpenMP region. */
#ifndef SNOW_IO_COMMON_H
#define SNOW_IO_COMMON_H

#include <hdf5.h>
#include <stdint.h>

#include "internal.h"

/* HDF5's automatic error printer as it was before our call; restored on end,
 * so a host program's own setting is left as it found it. */
typedef struct snow_h5_quiet {
    H5E_auto2_t func;
    void *data;
    int saved;
} snow_h5_quiet;

void snow_h5_quiet_begin(snow_h5_quiet *q);
void snow_h5_quiet_end(const snow_h5_quiet *q);

/* The top of HDF5's current error stack as text ("" if empty). Call right
 * after the failing HDF5 call: the next HDF5 call clears the stack. */
void snow_h5_error_text(char *buf, size_t size);

/* Records "<what> (HDF5: <error stack>)" and returns `status`. */
snow_status snow_h5_fail(snow_status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Closes any HDF5 id by its kind; ignores ids < 0. Returns < 0 on failure. */
herr_t snow_h5_close(hid_t id);

/* Names directly below a group (links) or on an object (attributes), in
 * creation order where the file tracks it, else in name order; *by_creation
 * says which. Free with snow_h5_names_free. `what` names the object in a
 * failure message. */
typedef struct snow_h5_names {
    char **names;
    int count;
    int by_creation;
} snow_h5_names;

snow_status snow_h5_link_names(hid_t group, const char *what, snow_h5_names *out);
snow_status snow_h5_attr_names(hid_t obj, const char *what, snow_h5_names *out);
void snow_h5_names_free(snow_h5_names *names);

/* A new group that keeps the creation order of its links and attributes;
 * SNOW_ERR_IO with HDF5's reason on failure. */
snow_status snow_h5_group_create(hid_t loc, const char *name, const char *what, hid_t *out);

/* Elements in an attribute's or dataset's dataspace; -1 on failure. */
int64_t snow_h5_space_elements(hid_t space);

/* "u8", "f64", "string", "compound", ... for messages. */
const char *snow_h5_type_name(hid_t type, char *buf, size_t size);

/* Reading attributes; `what` names the attribute in failure messages
 * ("root attribute 'step'"); failures are SNOW_ERR_FORMAT. */
snow_status snow_h5_attr_read_int(hid_t attr, const char *what, int64_t *value);
/* One or more values of any float type, as double; *values is malloc'd. */
snow_status snow_h5_attr_read_doubles(hid_t attr, const char *what, double **values, int *count);
/* A scalar string, fixed or variable length; *value is malloc'd. */
snow_status snow_h5_attr_read_string(hid_t attr, const char *what, char **value);

/* Writing attributes (int64 scalar; float64 scalar when count == 1 and not
 * `as_array`, else 1-D; variable-length UTF-8 string). Failures are
 * SNOW_ERR_IO with HDF5's reason; `what` names the attribute. */
snow_status snow_h5_attr_write_int(hid_t loc, const char *name, int64_t value, const char *what);
snow_status snow_h5_attr_write_doubles(hid_t loc, const char *name, int count,
                                       const double *values, int as_array, const char *what);
snow_status snow_h5_attr_write_string(hid_t loc, const char *name, const char *value,
                                      const char *what);

/* ---- output files (io_atomic.c) ---- */

/* The folder part of `path` ("a/b.h5" -> "a", "b.h5" -> ".", "/b.h5" -> "/"); malloc'd. */
char *snow_path_folder(const char *path);

/* The file an output path names: `path` itself, or the final target of a
 * symlink (written through); malloc'd. A dangling symlink is SNOW_ERR_IO. */
snow_status snow_output_target(const char *path, char **out);

/* Replaces `path` with `size` bytes of `data` atomically: an exclusive
 * temporary beside the (symlink-resolved) target, the target's mode kept,
 * fsync, rename; the temporary is removed on any failure. No path prefix in
 * the message. */
snow_status snow_write_file_atomic(const char *path, const void *data, size_t size);

/* Walks every global heap collection of the HDF5 file at `path` (superblock
 * at byte `base`) and refuses, SNOW_ERR_FORMAT, one that HDF5 would read out
 * of bounds or forever (io_heap.c). Call before HDF5 opens the file. */
snow_status snow_h5_check_global_heaps(const char *path, long long base);

#endif
