/* Status codes and the thread-local last-error message.
 *
 * Every fallible call returns a snow_status. The codes are pinned forever:
 * a published number never changes meaning. On failure the calling thread's
 * last-error message says what was wrong (file, dataset, parameter, range). */
#ifndef SNOW_STATUS_H
#define SNOW_STATUS_H

#include "snow/export.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum snow_status {
    SNOW_OK = 0,
    SNOW_ERR_ARGUMENT = 1,      /* a parameter is outside its allowed range */
    SNOW_ERR_DEF = 2,           /* a def struct was not made by its default function */
    SNOW_ERR_NOMEM = 3,         /* an allocation failed */
    SNOW_ERR_IO = 4,            /* a file cannot be opened, read, written or renamed */
    SNOW_ERR_FORMAT = 5,        /* a file's content breaks the format (SPEC section 2) */
    SNOW_ERR_LIMIT = 6,         /* dimensions overflow or exceed the memory limit */
    SNOW_ERR_UNSTABLE = 7,      /* the chosen step breaks a scheme's stability limit */
    SNOW_ERR_STATE = 8,         /* the grid lacks what the call needs */
    SNOW_ERR_INTERNAL = 9       /* a bug or a library (HDF5) failure we cannot name */
} snow_status;

/* Short constant name of a status, e.g. "SNOW_ERR_FORMAT". */
SNOW_API const char *snow_status_name(snow_status status);

/* The calling thread's message for its most recent failure ("" if none).
 * Valid until the thread's next libsnow call. */
SNOW_API const char *snow_last_error(void);

/* Clears the calling thread's message. */
SNOW_API void snow_clear_error(void);

/* Library version, "MAJOR.MINOR.PATCH". */
SNOW_API const char *snow_version(void);

#ifdef __cplusplus
}
#endif

#endif
