/* Private to the library: the grid's layout, error helpers and checks shared
 * by the stages. Never installed. */
#ifndef SNOW_INTERNAL_H
#define SNOW_INTERNAL_H

#include <stddef.h>
#include <stdio.h>
#include <stdint.h>
#include "snow/snow.h"

#define SNOW_COOKIE 0x534e4f57u /* "SNOW" */

/* Records a message for the calling thread and returns `status`. Never call
 * inside an OpenMP region: workers record a code, the caller reports. */
snow_status snow_fail(snow_status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Prefixes the calling thread's message with "context: ". */
void snow_error_prefix(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

#define SNOW_RETURN_IF(cond, status, ...) \
    do { if (cond) return snow_fail((status), __VA_ARGS__); } while (0)
#define SNOW_FORWARD(expr) \
    do { snow_status snow_fwd_rc_ = (expr); if (snow_fwd_rc_ != SNOW_OK) return snow_fwd_rc_; } while (0)
#define SNOW_CHECK_DEF(def, what) \
    SNOW_RETURN_IF((def) == NULL || (def)->cookie != SNOW_COOKIE, SNOW_ERR_DEF, \
                   "%s: not initialised by its default function", (what))

typedef struct snow_attr {
    char key[64];
    snow_attr_type type;
    int count;            /* doubles held (1 for int and string) */
    int64_t i;
    double *d;
    char *s;
} snow_attr;

struct snow_history_entry {
    char name[48];        /* "<n>_<stage>" */
    int attr_count, attr_capacity;
    snow_attr *attrs;
};

typedef struct snow_array {
    char path[128];
    snow_dtype dtype;
    int ndim;
    int64_t shape[4];
    void *data;
} snow_array;

struct snow_grid {
    int nx, ny, nz;
    int64_t count;        /* nx*ny*nz */
    double voxel_size;
    double origin[3];
    double time;
    int64_t step;
    uint8_t *material;
    float *temperature;       /* NULL if absent */
    uint32_t *deposit_step;   /* NULL if absent */
    int history_count, history_capacity;
    snow_history_entry *history;
    int array_count, array_capacity;
    snow_array *arrays;
};

/* Inlined wherever it is called, so that constant arguments specialise it
 * (a plain inline where the compiler has no such attribute). */
#if defined(__GNUC__) || defined(__clang__)
#define SNOW_ALWAYS_INLINE static inline __attribute__((always_inline))
#else
#define SNOW_ALWAYS_INLINE static inline
#endif

/* A hint that *p will be read soon (nothing where the compiler has no such builtin). */
#if defined(__GNUC__) || defined(__clang__)
#define SNOW_PREFETCH(p) __builtin_prefetch(p)
#else
#define SNOW_PREFETCH(p) ((void)(p))
#endif

/* Linear index of (x, y, z) in the [z][y][x] layout. */
static inline size_t snow_index(const snow_grid *g, int x, int y, int z)
{
    return ((size_t)z * (size_t)g->ny + (size_t)y) * (size_t)g->nx + (size_t)x;
}

/* nx*ny*nz without overflow, against a limit; the message names `what`. */
snow_status snow_check_dims(int64_t nx, int64_t ny, int64_t nz, int64_t max_voxels,
                            const char *what);

/* snow_grid_validate, on all threads when `parallel` and the grid is large
 * (the melt checks its grid before every step); never in a forked child. */
snow_status grid_validate(const snow_grid *g, int parallel);
/* Adds an already-filled history entry (used by the reader). */
snow_status snow_history_adopt(snow_grid *g, const char *name, snow_history_entry **out);
/* snow_grid_array, writable: for a stage that keeps its state in the grid and
 * updates it in place (the dtype, ndim and shape outputs may be NULL). */
void *snow_grid_array_data(snow_grid *g, const char *path, snow_dtype *dtype, int *ndim, int64_t shape[4]);
void snow_history_entry_clear(snow_history_entry *e);

int snow_is_finite(double v);

/* SNOW_ERR_ARGUMENT unless v is finite and in lo..hi: "<stage>: <name> = v is
 * outside the allowed range lo..hi<unit>" (unit: "" or e.g. " voxels"). */
snow_status snow_check_range(const char *stage, const char *name, double v, double lo, double hi,
                             const char *unit);

/* ---- typed extra arrays (grid.c) ----
 * The extra array at `path` if its dtype is `want` and its shape [n]
 * (columns 0) or [n][columns]: *data and *rows (n). An absent array is
 * *data = NULL and SNOW_OK: what a missing array means (a broken file, a
 * stage not run yet) is the caller's to say. A wrong dtype or shape is
 * SNOW_ERR_FORMAT naming "/path", what it has and what is expected. */
snow_status snow_grid_typed_array(const snow_grid *g, const char *path, snow_dtype want, int columns,
                                  const void **data, int64_t *rows);

/* The snowfall's state (/flakes, docs/format.md): position and velocity f32
 * [count][3], landed u8 [count]. No array under flakes/ at all: SNOW_OK with
 * present = 0 (the caller says whether that is an error). Any under it:
 * all three, of those dtypes and shapes, with the same rows, else
 * SNOW_ERR_FORMAT naming the dataset. The values are not checked. */
typedef struct snow_flakes_view {
    int present;
    int64_t count;
    const float *position, *velocity;
    const uint8_t *landed;
} snow_flakes_view;
snow_status snow_flakes_get(const snow_grid *g, snow_flakes_view *out);

/* ---- output files (io_atomic.c) ----
 * An output file gathered in memory (a stream from open_memstream) and
 * written by snow_write_file_atomic only once every byte is there, for the
 * writers that print to a FILE (exporters, PNG): they stream to `f`. */
typedef struct snow_output {
    FILE *f;
    char *data;
    size_t size;
} snow_output;

/* SNOW_ERR_NOMEM if the stream cannot be opened. */
snow_status snow_output_open(snow_output *out);
/* Closes the stream; if `ok` and every write reached it, replaces `path`
 * with its bytes (snow_write_file_atomic), else leaves `path` as it was.
 * Always frees. No path prefix in the message. */
snow_status snow_output_commit(snow_output *out, int ok, const char *path);

#endif
