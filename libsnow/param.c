/* Parameter tables (include/snow/param.h): ranges as text, values as text
 * and back, bounds checks, defaults and history records, the same for every
 * def. */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "param_internal.h"

static void *field(const snow_param_info *p, void *def) { return (char *)def + p->offset; }
static const void *cfield(const snow_param_info *p, const void *def) { return (const char *)def + p->offset; }

/* Drops an exponent's "+" and leading zeros: 1e+07 -> 1e7, 2.5e-09 -> 2.5e-9. */
static void tidy_exponent(char *buf)
{
    char *e = strchr(buf, 'e');
    if (e == NULL) return;
    char *p = e + 1, *q = e + 1;
    if (*p == '+') ++p;
    else if (*p == '-') *q++ = *p++;
    while (*p == '0' && p[1] != '\0') ++p;
    memmove(q, p, strlen(p) + 1);
}

/* A number as people write it: the shortest text that reads back as `v`,
 * plain (360, 8000, 0.0025) or with an exponent where that is shorter by
 * two or more (1e7, 1e-9). */
static void format_number(double v, char *out, size_t size)
{
    char general[48] = "", plain[48] = "";
    for (int digits = 1; digits <= 17; ++digits) {
        snprintf(general, sizeof general, "%.*g", digits, v);
        if (strtod(general, NULL) == v || !snow_is_finite(v)) break;
    }
    tidy_exponent(general);
    if (snow_is_finite(v) && fabs(v) < 1e17)
        for (int decimals = 0; decimals <= 20; ++decimals) {
            snprintf(plain, sizeof plain, "%.*f", decimals, v);
            if (strtod(plain, NULL) == v) break;
            plain[0] = '\0';
        }
    snprintf(out, size, "%s", plain[0] != '\0' && strlen(plain) <= strlen(general) + 1 ? plain : general);
}

/* The i-th name of "a|b|c" into out; 0 if there is none. */
static int choice_name(const char *choices, int index, char *out, size_t size)
{
    const char *p = choices;
    for (int i = 0; i < index && p != NULL; ++i) {
        p = strchr(p, '|');
        if (p != NULL) ++p;
    }
    if (p == NULL || index < 0) return 0;
    size_t n = strcspn(p, "|");
    snprintf(out, size, "%.*s", (int)n, p);
    return n > 0;
}

static int choice_index(const char *choices, const char *name)
{
    size_t len = strlen(name);
    int i = 0;
    for (const char *p = choices; p != NULL; ++i) {
        size_t n = strcspn(p, "|");
        if (n == len && strncmp(p, name, n) == 0) return i;
        p = strchr(p, '|');
        if (p != NULL) ++p;
    }
    return -1;
}

int snow_param_format_range(const snow_param_info *p, char *buf, size_t size)
{
    char lo[40], hi[40];
    switch (p->type) {
    case SNOW_PARAM_INT:
    case SNOW_PARAM_INT64:
        return snprintf(buf, size, "%.0f..%.0f", p->lower, p->upper);
    case SNOW_PARAM_SEED:
        return snprintf(buf, size, "0..%" PRId64, INT64_MAX);
    case SNOW_PARAM_BOOL:
        return snprintf(buf, size, "true|false");
    case SNOW_PARAM_CHOICE: {
        /* The names lower..upper: a table may leave out values its enum
         * does not allow (mesh material: object|ground of the codes). */
        int n = 0;
        char name[64];
        if (size > 0) buf[0] = '\0';
        for (int i = (int)p->lower; i <= (int)p->upper && choice_name(p->choices, i, name, sizeof name); ++i)
            n += snprintf(size > (size_t)n ? buf + n : NULL, size > (size_t)n ? size - (size_t)n : 0, "%s%s",
                          i > (int)p->lower ? "|" : "", name);
        return n;
    }
    case SNOW_PARAM_STRING:
        return snprintf(buf, size, "any text");
    case SNOW_PARAM_DOUBLE:
    case SNOW_PARAM_VEC3:
        break;
    }
    format_number(p->lower, lo, sizeof lo);
    format_number(p->upper, hi, sizeof hi);
    return snprintf(buf, size, "%s%s, %s%s%s%s", p->lower_open ? "(" : "[", lo, hi, p->upper_open ? ")" : "]",
                    p->type == SNOW_PARAM_VEC3 ? " each" : "", p->nan_allowed ? " or NaN" : "");
}

int snow_param_format_value(const snow_param_info *p, const void *def, char *buf, size_t size)
{
    const void *f = cfield(p, def);
    char a[40], b[40], c[40];
    switch (p->type) {
    case SNOW_PARAM_INT: return snprintf(buf, size, "%d", *(const int *)f);
    case SNOW_PARAM_INT64: return snprintf(buf, size, "%" PRId64, *(const int64_t *)f);
    case SNOW_PARAM_SEED: return snprintf(buf, size, "%" PRIu64, *(const uint64_t *)f);
    case SNOW_PARAM_BOOL: return snprintf(buf, size, "%s", *(const bool *)f ? "true" : "false");
    case SNOW_PARAM_STRING: {
        const char *s = *(const char *const *)f;
        return snprintf(buf, size, "%s", s != NULL ? s : "");
    }
    case SNOW_PARAM_CHOICE:
        if (!choice_name(p->choices, *(const int *)f, a, sizeof a)) snprintf(a, sizeof a, "%d", *(const int *)f);
        return snprintf(buf, size, "%s", a);
    case SNOW_PARAM_DOUBLE:
        format_number(*(const double *)f, a, sizeof a);
        return snprintf(buf, size, "%s", a);
    case SNOW_PARAM_VEC3: {
        const double *v = f;
        format_number(v[0], a, sizeof a);
        format_number(v[1], b, sizeof b);
        format_number(v[2], c, sizeof c);
        return snprintf(buf, size, "%s,%s,%s", a, b, c);
    }
    }
    return snprintf(buf, size, "?");
}

int snow_param_parse_list(const char *text, int count, double *out)
{
    /* Reads in place, so no length limit cuts a value; an empty field, a
     * leading or trailing comma or a space fails strtod or the separator. */
    const char *p = text;
    for (int k = 0; k < count; ++k) {
        char *end;
        errno = 0;
        double v = strtod(p, &end);
        if (end == p || errno == ERANGE || !snow_is_finite(v) || *p == ' ' || *p == '\t') return 0;
        out[k] = v;
        p = end;
        if (k + 1 < count) {
            if (*p != ',') return 0;
            ++p;
        }
    }
    return *p == '\0';
}

static int parse_bool(const char *t, bool *out)
{
    static const char *const yes[] = {"true", "1", "yes", "on"}, *const no[] = {"false", "0", "no", "off"};
    for (int i = 0; i < 4; ++i) {
        if (strcmp(t, yes[i]) == 0) return *out = true, 1;
        if (strcmp(t, no[i]) == 0) return *out = false, 1;
    }
    return 0;
}

static int parse_integer(const char *t, long long lo, long long hi, long long *out)
{
    char *end;
    errno = 0;
    long long v = strtoll(t, &end, 10);
    if (end == t || *end != '\0' || errno == ERANGE || v < lo || v > hi) return 0;
    *out = v;
    return 1;
}

static int parse_double(const char *t, bool nan_allowed, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(t, &end);
    if (end == t || *end != '\0' || errno == ERANGE) return 0;
    if (!snow_is_finite(v) && !(nan_allowed && isnan(v))) return 0;
    *out = v;
    return 1;
}

static const char *type_words(snow_param_type t)
{
    switch (t) {
    case SNOW_PARAM_INT: case SNOW_PARAM_INT64: case SNOW_PARAM_SEED: return "an integer";
    case SNOW_PARAM_DOUBLE: return "a number";
    case SNOW_PARAM_VEC3: return "three numbers x,y,z";
    case SNOW_PARAM_BOOL: return "true or false";
    case SNOW_PARAM_CHOICE: return "one of the names";
    case SNOW_PARAM_STRING: return "text";
    }
    return "a value";
}

snow_status snow_param_set_text(const snow_param_info *p, void *def, const char *text)
{
    SNOW_RETURN_IF(p == NULL || def == NULL || text == NULL, SNOW_ERR_ARGUMENT,
                   "snow_param_set_text: info, def and text must not be NULL");
    void *f = field(p, def);
    int ok = 0;
    long long i = 0;
    switch (p->type) {
    case SNOW_PARAM_INT:
        if ((ok = parse_integer(text, INT32_MIN, INT32_MAX, &i))) *(int *)f = (int)i;
        break;
    case SNOW_PARAM_INT64:
        if ((ok = parse_integer(text, INT64_MIN, INT64_MAX, &i))) *(int64_t *)f = (int64_t)i;
        break;
    case SNOW_PARAM_SEED:
        /* strtoll refuses a minus sign's wrap-around that strtoull allows. */
        if ((ok = parse_integer(text, 0, INT64_MAX, &i))) *(uint64_t *)f = (uint64_t)i;
        break;
    case SNOW_PARAM_DOUBLE: ok = parse_double(text, p->nan_allowed, f); break;
    case SNOW_PARAM_VEC3: {
        double v[3];
        if ((ok = snow_param_parse_list(text, 3, v))) memcpy(f, v, sizeof v);
        break;
    }
    case SNOW_PARAM_BOOL: ok = parse_bool(text, f); break;
    case SNOW_PARAM_CHOICE: {
        int k = choice_index(p->choices, text);
        if ((ok = k >= 0)) *(int *)f = k;
        break;
    }
    case SNOW_PARAM_STRING: *(const char **)f = text; ok = 1; break;
    }
    if (!ok) {
        char range[128];
        snow_param_format_range(p, range, sizeof range);
        return snow_fail(SNOW_ERR_ARGUMENT, "%s '%s' is not %s (allowed %s%s%s)", p->name, text,
                         type_words(p->type), range, p->unit[0] ? " " : "", p->unit);
    }
    return snow_param_check(p, def, NULL);
}

static int in_bounds(const snow_param_info *p, double v)
{
    if (isnan(v)) return p->nan_allowed;
    if (!snow_is_finite(v)) return 0;
    return (p->lower_open ? v > p->lower : v >= p->lower) && (p->upper_open ? v < p->upper : v <= p->upper);
}

snow_status snow_param_check(const snow_param_info *p, const void *def, const char *stage)
{
    SNOW_RETURN_IF(p == NULL || def == NULL, SNOW_ERR_ARGUMENT, "snow_param_check: info and def must not be NULL");
    const void *f = cfield(p, def);
    int ok = 1;
    switch (p->type) {
    case SNOW_PARAM_INT: ok = in_bounds(p, *(const int *)f); break;
    case SNOW_PARAM_INT64: ok = in_bounds(p, (double)*(const int64_t *)f); break;
    case SNOW_PARAM_SEED: ok = *(const uint64_t *)f <= (uint64_t)INT64_MAX; break;
    case SNOW_PARAM_DOUBLE: ok = in_bounds(p, *(const double *)f); break;
    case SNOW_PARAM_VEC3:
        for (int k = 0; k < 3; ++k) ok = ok && in_bounds(p, ((const double *)f)[k]);
        break;
    case SNOW_PARAM_CHOICE: ok = in_bounds(p, *(const int *)f); break;
    case SNOW_PARAM_BOOL:
    case SNOW_PARAM_STRING: break;
    }
    if (ok) return SNOW_OK;
    char value[128], range[128];
    snow_param_format_value(p, def, value, sizeof value);
    snow_param_format_range(p, range, sizeof range);
    return snow_fail(SNOW_ERR_ARGUMENT, "%s%s%s = %s is outside the allowed range %s%s%s", stage ? stage : "",
                     stage ? " " : "", p->name, value, range, p->unit[0] ? " " : "", p->unit);
}

snow_status snow_param_table_get(const snow_param_info *table, int count, int index, snow_param_info *info,
                                 const char *stage)
{
    SNOW_RETURN_IF(info == NULL, SNOW_ERR_ARGUMENT, "snow_%s_param: info is NULL", stage);
    SNOW_RETURN_IF(index < 0 || index >= count, SNOW_ERR_ARGUMENT,
                   "snow_%s_param: index %d is outside the allowed range 0..%d", stage, index, count - 1);
    *info = table[index];
    return SNOW_OK;
}

void snow_param_table_defaults(const snow_param_info *table, int count, void *def)
{
    for (int i = 0; i < count; ++i) {
        const snow_param_info *p = &table[i];
        void *f = field(p, def);
        double v = p->default_value[0];
        switch (p->type) {
        case SNOW_PARAM_INT: case SNOW_PARAM_CHOICE: *(int *)f = (int)v; break;
        case SNOW_PARAM_INT64: *(int64_t *)f = (int64_t)v; break;
        case SNOW_PARAM_SEED: *(uint64_t *)f = (uint64_t)v; break;
        case SNOW_PARAM_DOUBLE: *(double *)f = v; break;
        case SNOW_PARAM_VEC3: memcpy(f, p->default_value, 3 * sizeof(double)); break;
        case SNOW_PARAM_BOOL: *(bool *)f = v != 0; break;
        case SNOW_PARAM_STRING: *(const char **)f = p->default_text; break;
        }
    }
}

snow_status snow_param_table_check(const snow_param_info *table, int count, const void *def, const char *stage)
{
    for (int i = 0; i < count; ++i) SNOW_FORWARD(snow_param_check(&table[i], def, stage));
    return SNOW_OK;
}

snow_status snow_param_table_record(const snow_param_info *table, int count, const void *def,
                                    snow_history_entry *e)
{
    for (int i = 0; i < count; ++i) {
        const snow_param_info *p = &table[i];
        const void *f = cfield(p, def);
        switch (p->type) {
        case SNOW_PARAM_INT: case SNOW_PARAM_CHOICE:
            SNOW_FORWARD(snow_history_set_int(e, p->name, *(const int *)f));
            break;
        case SNOW_PARAM_INT64: SNOW_FORWARD(snow_history_set_int(e, p->name, *(const int64_t *)f)); break;
        case SNOW_PARAM_SEED: SNOW_FORWARD(snow_history_set_int(e, p->name, (int64_t)*(const uint64_t *)f)); break;
        case SNOW_PARAM_BOOL: SNOW_FORWARD(snow_history_set_int(e, p->name, *(const bool *)f ? 1 : 0)); break;
        case SNOW_PARAM_DOUBLE: SNOW_FORWARD(snow_history_set_double(e, p->name, *(const double *)f)); break;
        case SNOW_PARAM_VEC3: SNOW_FORWARD(snow_history_set_doubles(e, p->name, 3, f)); break;
        case SNOW_PARAM_STRING: {
            const char *s = *(const char *const *)f;
            SNOW_FORWARD(snow_history_set_string(e, p->name, s != NULL ? s : ""));
            break;
        }
        }
    }
    return SNOW_OK;
}

void snow_preset_list(const char *const *names, int count, char *buf, size_t size)
{
    size_t used = 0;
    buf[0] = '\0';
    for (int i = 0; i < count && used < size; ++i)
        used += (size_t)snprintf(buf + used, size - used, "%s%s", i ? ", " : "", names[i]);
}

/* 1 if `name` is a word of " a b c " (NULL: none). */
static int listed(const char *skip, const char *name)
{
    if (skip == NULL) return 0;
    size_t n = strlen(name);
    for (const char *p = strstr(skip, name); p != NULL; p = strstr(p + 1, name))
        if ((p == skip || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return 1;
    return 0;
}

int snow_param_table_describe(const snow_param_info *table, int count, const void *def, const char *prefix,
                              const char *skip, char *buf, size_t size)
{
    int total = 0;
    char value[256];
    for (int i = 0; i < count; ++i) {
        if (listed(skip, table[i].name)) continue;
        snow_param_format_value(&table[i], def, value, sizeof value);
        size_t at = (size_t)total < size ? (size_t)total : size;
        total += snprintf(size > at ? buf + at : NULL, size - at, "%s%s=%s\n", prefix, table[i].name, value);
    }
    return total;
}
