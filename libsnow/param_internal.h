/* Private: a def's snow_param_info table from its X-macro, and the work
 * every def does with it (include/snow/param.h). In a *_def.c:
 *
 *   #define SNOW_PARAM_STRUCT snow_melt_def
 *   static const snow_param_info melt_params[] = {SNOW_MELT_PARAMS(SNOW_PARAM_ROW)};
 *   SNOW_PARAM_ACCESSORS(melt, melt_params)
 */
#ifndef SNOW_PARAM_INTERNAL_H
#define SNOW_PARAM_INTERNAL_H

#include <math.h>
#include <stddef.h>

#include "internal.h"

#define SNOW_PARAM_EXPAND(...) __VA_ARGS__

/* The default as the info's double[3] and text. */
#define SNOW_PARAM_DV_INT(v) {(double)(v), 0, 0}
#define SNOW_PARAM_DV_INT64(v) {(double)(v), 0, 0}
#define SNOW_PARAM_DV_SEED(v) {(double)(v), 0, 0}
#define SNOW_PARAM_DV_DOUBLE(v) {(double)(v), 0, 0}
#define SNOW_PARAM_DV_VEC3(v) {SNOW_PARAM_EXPAND v}
#define SNOW_PARAM_DV_BOOL(v) {(v) ? 1.0 : 0.0, 0, 0}
#define SNOW_PARAM_DV_CHOICE(v) {(double)(v), 0, 0}
#define SNOW_PARAM_DV_STRING(v) {0, 0, 0}
#define SNOW_PARAM_DT_INT(v) NULL
#define SNOW_PARAM_DT_INT64(v) NULL
#define SNOW_PARAM_DT_SEED(v) NULL
#define SNOW_PARAM_DT_DOUBLE(v) NULL
#define SNOW_PARAM_DT_VEC3(v) NULL
#define SNOW_PARAM_DT_BOOL(v) NULL
#define SNOW_PARAM_DT_CHOICE(v) NULL
#define SNOW_PARAM_DT_STRING(v) v
/* CHOICE rows keep their names in the unit column. */
#define SNOW_PARAM_UNIT_INT(u) u
#define SNOW_PARAM_UNIT_INT64(u) u
#define SNOW_PARAM_UNIT_SEED(u) u
#define SNOW_PARAM_UNIT_DOUBLE(u) u
#define SNOW_PARAM_UNIT_VEC3(u) u
#define SNOW_PARAM_UNIT_BOOL(u) u
#define SNOW_PARAM_UNIT_CHOICE(u) ""
#define SNOW_PARAM_UNIT_STRING(u) u
#define SNOW_PARAM_CHOICES_INT(u) ""
#define SNOW_PARAM_CHOICES_INT64(u) ""
#define SNOW_PARAM_CHOICES_SEED(u) ""
#define SNOW_PARAM_CHOICES_DOUBLE(u) ""
#define SNOW_PARAM_CHOICES_VEC3(u) ""
#define SNOW_PARAM_CHOICES_BOOL(u) ""
#define SNOW_PARAM_CHOICES_CHOICE(u) u
#define SNOW_PARAM_CHOICES_STRING(u) ""

/* BOUNDS: lower open, upper open, NaN allowed. */
#define SNOW_PARAM_B_CC false, false, false
#define SNOW_PARAM_B_CO false, true, false
#define SNOW_PARAM_B_OC true, false, false
#define SNOW_PARAM_B_OO true, true, false
#define SNOW_PARAM_B_NCC false, false, true
#define SNOW_PARAM_B_NCO false, true, true
#define SNOW_PARAM_B_NOC true, false, true
#define SNOW_PARAM_B_NOO true, true, true

#define SNOW_PARAM_ROW(T, name, dflt, B, lo, hi, unit, help)                                                      \
    {#name, SNOW_PARAM_##T, offsetof(SNOW_PARAM_STRUCT, name), (double)(lo), (double)(hi), SNOW_PARAM_B_##B,   \
     SNOW_PARAM_DV_##T(dflt), SNOW_PARAM_DT_##T(dflt), SNOW_PARAM_UNIT_##T(unit), SNOW_PARAM_CHOICES_##T(unit), \
     help},

/* snow_<stage>_param_count() and snow_<stage>_param(i, &info). */
#define SNOW_PARAM_ACCESSORS(stage, table)                                                \
    int snow_##stage##_param_count(void) { return (int)(sizeof table / sizeof table[0]); } \
    snow_status snow_##stage##_param(int index, snow_param_info *info)                     \
    {                                                                                      \
        return snow_param_table_get(table, snow_##stage##_param_count(), index, info, #stage); \
    }

/* Row `index` of a table, or SNOW_ERR_ARGUMENT naming the allowed range. */
snow_status snow_param_table_get(const snow_param_info *table, int count, int index, snow_param_info *info,
                                 const char *stage);

/* Every row's default into `def` (the other bytes are left as they are). */
void snow_param_table_defaults(const snow_param_info *table, int count, void *def);

/* snow_param_check for every row, in table order: the first failure. */
snow_status snow_param_table_check(const snow_param_info *table, int count, const void *def, const char *stage);

/* Every row as a history attribute (numbers as int or double, VEC3 as three
 * doubles, BOOL and CHOICE as int, STRING as text). */
snow_status snow_param_table_record(const snow_param_info *table, int count, const void *def,
                                    snow_history_entry *entry);

/* Every row but those in `skip` (" a b ", or NULL) as "PREFIXname=value"
 * lines (snow_param_format_value), for provenance text; returns the length
 * it needed, like snprintf (buf may be NULL when size is 0). */
int snow_param_table_describe(const snow_param_info *table, int count, const void *def, const char *prefix,
                              const char *skip, char *buf, size_t size);

/* A preset's name list: snow_<stage>_preset_count/_preset_name from an
 * array of names. */
#define SNOW_PRESET_ACCESSORS(stage, names)                                                     \
    int snow_##stage##_preset_count(void) { return (int)(sizeof names / sizeof names[0]); }      \
    const char *snow_##stage##_preset_name(int index)                                           \
    {                                                                                           \
        return index >= 0 && index < snow_##stage##_preset_count() ? names[index] : NULL;       \
    }

/* "a, b, c" of a preset list, for messages. */
void snow_preset_list(const char *const *names, int count, char *buf, size_t size);

#endif
