/* Provenance: every stage that touches a scene appends an entry with its full
 * parameter set, seed, library version and wall time (SPEC section 2,
 * /history/<n>_<stage>). Entries read from a file are kept and written back. */
#ifndef SNOW_HISTORY_H
#define SNOW_HISTORY_H

#include <stddef.h>
#include <stdint.h>
#include "snow/export.h"
#include "snow/grid.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct snow_history_entry snow_history_entry;

typedef enum snow_attr_type {
    SNOW_ATTR_INT = 0,      /* int64 */
    SNOW_ATTR_DOUBLE = 1,   /* float64, one or more values */
    SNOW_ATTR_STRING = 2
} snow_attr_type;

/* Appends "<n>_<stage>" (n = entries so far) with attrs `stage`,
 * `libsnow_version` and `created` (UTC, ISO 8601) already set. The entry is
 * owned by the grid. `stage` is 1..32 characters of [a-z0-9_]. */
SNOW_API snow_status snow_grid_history_append(snow_grid *grid, const char *stage,
                                              snow_history_entry **out);
SNOW_API int snow_grid_history_count(const snow_grid *grid);
SNOW_API const snow_history_entry *snow_grid_history_entry(const snow_grid *grid, int index);
SNOW_API snow_history_entry *snow_grid_history_entry_mut(snow_grid *grid, int index);

/* Setting an existing key replaces its value. Keys: 1..63 chars, no '/'. */
SNOW_API snow_status snow_history_set_int(snow_history_entry *entry, const char *key, int64_t value);
SNOW_API snow_status snow_history_set_double(snow_history_entry *entry, const char *key, double value);
SNOW_API snow_status snow_history_set_doubles(snow_history_entry *entry, const char *key,
                                              int count, const double *values);
SNOW_API snow_status snow_history_set_string(snow_history_entry *entry, const char *key,
                                             const char *value);

SNOW_API const char *snow_history_name(const snow_history_entry *entry); /* "<n>_<stage>" */
SNOW_API int snow_history_attr_count(const snow_history_entry *entry);
SNOW_API const char *snow_history_attr_key(const snow_history_entry *entry, int index);
SNOW_API snow_attr_type snow_history_attr_type(const snow_history_entry *entry, int index);
/* Index of `key`, or -1. */
SNOW_API int snow_history_find(const snow_history_entry *entry, const char *key);
SNOW_API int64_t snow_history_attr_int(const snow_history_entry *entry, int index);
/* Number of doubles; copies up to `capacity` of them into `values`. */
SNOW_API int snow_history_attr_doubles(const snow_history_entry *entry, int index,
                                       double *values, int capacity);
SNOW_API const char *snow_history_attr_string(const snow_history_entry *entry, int index);
/* "value" as text (doubles with %.17g, lists comma separated); returns the
 * length it needed, like snprintf. */
SNOW_API int snow_history_attr_format(const snow_history_entry *entry, int index,
                                      char *buf, size_t size);

#ifdef __cplusplus
}
#endif

#endif
