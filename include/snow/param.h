/* Parameter tables: every stage's def is written once, as an X-macro table
 * of rows
 *
 *   X(TYPE, name, default, BOUNDS, lower, upper, "unit", "help")
 *
 * and the struct's fields, its default function, its validation, its
 * history record, snowtool's flags and --help, Python's keywords and the
 * tables in docs/ are all made from it (docs/conventions.md, "Parameters").
 *
 * TYPE    INT (int), INT64 (int64_t), SEED (uint64_t, 0..2^63-1 so the
 *         history's int64 holds it), DOUBLE, VEC3 (double[3], the bounds hold
 *         for each component; default written (x, y, z)), BOOL (bool),
 *         CHOICE (int 0..n-1; "unit" lists the n names, "a|b|c"), STRING
 *         (const char *; default a literal or NULL).
 * BOUNDS  CC [lower, upper], CO [lower, upper), OC (lower, upper],
 *         OO (lower, upper); NCC, NOC, ...: the same, and NaN also allowed
 *         (it then means "chosen for you", as the help says). Numbers must
 *         be finite otherwise. BOOL, CHOICE and STRING use CC.
 *
 * The bounds are queryable (snow_<stage>_param(i, &info)), like zstd's
 * ZSTD_cParam_getBounds: a caller can clamp or build a UI from them. */
#ifndef SNOW_PARAM_H
#define SNOW_PARAM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "snow/export.h"
#include "snow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum snow_param_type {
    SNOW_PARAM_INT = 0,
    SNOW_PARAM_INT64 = 1,
    SNOW_PARAM_SEED = 2,
    SNOW_PARAM_DOUBLE = 3,
    SNOW_PARAM_VEC3 = 4,
    SNOW_PARAM_BOOL = 5,
    SNOW_PARAM_CHOICE = 6,
    SNOW_PARAM_STRING = 7
} snow_param_type;

/* One row of a def's table. */
typedef struct snow_param_info {
    const char *name;        /* the def's field, e.g. "dt" */
    snow_param_type type;
    size_t offset;           /* offsetof(def, field) */
    double lower, upper;     /* bounds (each component of a VEC3; CHOICE: 0, n-1) */
    bool lower_open, upper_open;
    bool nan_allowed;        /* NaN is a value ("chosen for you") */
    double default_value[3]; /* the default (VEC3: x, y, z; others: [0]) */
    const char *default_text; /* STRING: the default, or NULL */
    const char *unit;        /* "s", "C", "W/(m K)", "" (none) */
    const char *choices;     /* CHOICE: "a|b|c" (value i is the i-th name); else "" */
    const char *help;        /* one line */
} snow_param_info;

/* Writes the allowed values as every interface shows them: "(0, 1e+07]",
 * "0..81", "true|false", "euler|rk4|exact", "any text"; with ", or NaN"
 * when NaN is allowed. Returns the length it needed (snprintf's rule). */
SNOW_API int snow_param_format_range(const snow_param_info *info, char *buf, size_t size);

/* Writes the field's value in `def` as text that snow_param_set_text reads
 * back to the same value ("%.17g" shortened where that round-trips; VEC3
 * "x,y,z"; BOOL "true"/"false"; CHOICE its name; STRING the text or "").
 * Returns the length it needed. */
SNOW_API int snow_param_format_value(const snow_param_info *info, const void *def, char *buf, size_t size);

/* Parses `text` as the field's type (a number; "x,y,z"; true/false/1/0/
 * yes/no/on/off; a choice's name) into `def`, then checks the bounds.
 * SNOW_ERR_ARGUMENT names the parameter and its allowed values. A STRING
 * keeps the pointer `text` (it must outlive the def). */
SNOW_API snow_status snow_param_set_text(const snow_param_info *info, void *def, const char *text);

/* SNOW_OK if the field's value in `def` lies within its bounds; else
 * SNOW_ERR_ARGUMENT with "<stage> <name> = <value> is outside the allowed
 * range <range> <unit>". */
SNOW_API snow_status snow_param_check(const snow_param_info *info, const void *def, const char *stage);

/* "a,b[,c]": exactly `count` finite numbers separated by single commas,
 * nothing else (no empty field, no space, any length). 1 if so. */
SNOW_API int snow_param_parse_list(const char *text, int count, double *out);

/* The C type of a row, and its array length (VEC3: [3]). */
#define SNOW_PARAM_CTYPE_INT int
#define SNOW_PARAM_CTYPE_INT64 int64_t
#define SNOW_PARAM_CTYPE_SEED uint64_t
#define SNOW_PARAM_CTYPE_DOUBLE double
#define SNOW_PARAM_CTYPE_VEC3 double
#define SNOW_PARAM_CTYPE_BOOL bool
#define SNOW_PARAM_CTYPE_CHOICE int
#define SNOW_PARAM_CTYPE_STRING const char *
#define SNOW_PARAM_CDIM_INT
#define SNOW_PARAM_CDIM_INT64
#define SNOW_PARAM_CDIM_SEED
#define SNOW_PARAM_CDIM_DOUBLE
#define SNOW_PARAM_CDIM_VEC3 [3]
#define SNOW_PARAM_CDIM_BOOL
#define SNOW_PARAM_CDIM_CHOICE
#define SNOW_PARAM_CDIM_STRING

/* A struct's fields from its table: SNOW_MELT_PARAMS(SNOW_PARAM_FIELD). */
#define SNOW_PARAM_FIELD(T, name, dflt, B, lo, hi, unit, help) SNOW_PARAM_CTYPE_##T name SNOW_PARAM_CDIM_##T;

#ifdef __cplusplus
}
#endif

#endif
