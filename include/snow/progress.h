/* Progress reporting for long stages. A stage calls the callback from the
 * calling thread only (never inside a parallel region), at most a few times
 * a second's worth of work; returning non-zero asks the stage to stop early
 * with SNOW_ERR_STATE ("interrupted"). */
#ifndef SNOW_PROGRESS_H
#define SNOW_PROGRESS_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef int (*snow_progress_fn)(void *user, const char *stage, int64_t done, int64_t total);

typedef struct snow_progress {
    snow_progress_fn fn;  /* NULL: no reports */
    void *user;           /* passed back to fn */
} snow_progress;

#ifdef __cplusplus
}
#endif

#endif
