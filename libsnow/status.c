/* Status names and the thread-local last-error message. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "internal.h"
#include "snow_config.h"
#include "snow/version.h"

enum { MESSAGE_CAPACITY = 1024 };

static SNOW_THREAD_LOCAL char last_message[MESSAGE_CAPACITY];

const char *snow_status_name(snow_status status)
{
    switch (status) {
    case SNOW_OK: return "SNOW_OK";
    case SNOW_ERR_ARGUMENT: return "SNOW_ERR_ARGUMENT";
    case SNOW_ERR_DEF: return "SNOW_ERR_DEF";
    case SNOW_ERR_NOMEM: return "SNOW_ERR_NOMEM";
    case SNOW_ERR_IO: return "SNOW_ERR_IO";
    case SNOW_ERR_FORMAT: return "SNOW_ERR_FORMAT";
    case SNOW_ERR_LIMIT: return "SNOW_ERR_LIMIT";
    case SNOW_ERR_UNSTABLE: return "SNOW_ERR_UNSTABLE";
    case SNOW_ERR_STATE: return "SNOW_ERR_STATE";
    case SNOW_ERR_INTERNAL: return "SNOW_ERR_INTERNAL";
    }
    return "SNOW_ERR_UNKNOWN";
}

const char *snow_last_error(void) { return last_message; }

void snow_clear_error(void) { last_message[0] = '\0'; }

const char *snow_version(void) { return SNOW_VERSION_STRING; }

snow_status snow_fail(snow_status status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(last_message, sizeof last_message, fmt, ap);
    va_end(ap);
    return status;
}

void snow_error_prefix(const char *fmt, ...)
{
    char joined[MESSAGE_CAPACITY];
    va_list ap;
    va_start(ap, fmt);
    int used = vsnprintf(joined, sizeof joined, fmt, ap);
    va_end(ap);
    if (used < 0 || (size_t)used + 2 >= sizeof joined) return;
    size_t rest = sizeof joined - (size_t)used;
    joined[used] = ':';
    joined[used + 1] = ' ';
    memcpy(joined + used + 2, last_message, rest - 2);
    joined[sizeof joined - 1] = '\0';
    memcpy(last_message, joined, sizeof last_message);
}
