/* Provenance entries (SPEC section 2, /history/<n>_<stage>). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "internal.h"

void snow_history_entry_clear(snow_history_entry *e)
{
    for (int i = 0; i < e->attr_count; ++i) {
        free(e->attrs[i].d);
        free(e->attrs[i].s);
    }
    free(e->attrs);
    memset(e, 0, sizeof *e);
}

snow_status snow_history_adopt(snow_grid *g, const char *name, snow_history_entry **out)
{
    SNOW_RETURN_IF(strlen(name) >= sizeof(((snow_history_entry *)0)->name), SNOW_ERR_ARGUMENT,
                   "history entry name '%s' is too long", name);
    if (g->history_count == g->history_capacity) {
        int cap = g->history_capacity ? 2 * g->history_capacity : 8;
        snow_history_entry *grown = realloc(g->history, (size_t)cap * sizeof *grown);
        SNOW_RETURN_IF(grown == NULL, SNOW_ERR_NOMEM, "out of memory for history");
        g->history = grown;
        g->history_capacity = cap;
    }
    snow_history_entry *e = &g->history[g->history_count++];
    memset(e, 0, sizeof *e);
    strcpy(e->name, name);
    *out = e;
    return SNOW_OK;
}

static int valid_stage(const char *stage)
{
    size_t n = strlen(stage);
    if (n < 1 || n > 32) return 0;
    for (size_t i = 0; i < n; ++i) {
        char c = stage[i];
        if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return 0;
    }
    return 1;
}

snow_status snow_grid_history_append(snow_grid *g, const char *stage, snow_history_entry **out)
{
    SNOW_RETURN_IF(g == NULL || stage == NULL || out == NULL, SNOW_ERR_ARGUMENT,
                   "snow_grid_history_append: NULL argument");
    SNOW_RETURN_IF(!valid_stage(stage), SNOW_ERR_ARGUMENT,
                   "history stage '%s' must be 1..32 characters of [a-z0-9_]", stage);
    /* The next number after the largest any entry carries, not the entry
     * count: a file whose "0_scene" was deleted holds "1_x" and "2_y", and a
     * count-based "2_melt" would collide with it at save time. */
    long long next = 0;
    for (int i = 0; i < g->history_count; ++i) {
        const char *n = g->history[i].name;
        long long v = 0;
        int digits = 0;
        for (; *n >= '0' && *n <= '9' && digits < 18; ++n, ++digits) v = 10 * v + (*n - '0');
        if (digits > 0 && v >= next) next = v + 1;
    }
    char name[64];
    snprintf(name, sizeof name, "%lld_%s", next, stage);
    for (int i = 0; i < g->history_count; ++i) /* "123456789012345678999_x": give up cleanly */
        SNOW_RETURN_IF(strcmp(g->history[i].name, name) == 0, SNOW_ERR_LIMIT,
                       "history entry '%s' already exists", name);
    snow_history_entry *e;
    SNOW_FORWARD(snow_history_adopt(g, name, &e));
    char created[32];
    time_t now = time(NULL);
    struct tm utc;
    gmtime_r(&now, &utc);
    strftime(created, sizeof created, "%Y-%m-%dT%H:%M:%SZ", &utc);
    SNOW_FORWARD(snow_history_set_string(e, "stage", stage));
    SNOW_FORWARD(snow_history_set_string(e, "libsnow_version", snow_version()));
    SNOW_FORWARD(snow_history_set_string(e, "created", created));
    *out = e;
    return SNOW_OK;
}

int snow_grid_history_count(const snow_grid *g) { return g->history_count; }

const snow_history_entry *snow_grid_history_entry(const snow_grid *g, int index)
{
    return index >= 0 && index < g->history_count ? &g->history[index] : NULL;
}

snow_history_entry *snow_grid_history_entry_mut(snow_grid *g, int index)
{
    return index >= 0 && index < g->history_count ? &g->history[index] : NULL;
}

/* The attr for `key`, made empty (new or cleared) for the caller to fill. */
static snow_status slot(snow_history_entry *e, const char *key, snow_attr **out)
{
    SNOW_RETURN_IF(e == NULL || key == NULL, SNOW_ERR_ARGUMENT, "history: NULL argument");
    size_t n = strlen(key);
    SNOW_RETURN_IF(n < 1 || n >= sizeof(((snow_attr *)0)->key) || strchr(key, '/') != NULL,
                   SNOW_ERR_ARGUMENT, "history key '%s' must be 1..63 characters without '/'", key);
    int i = snow_history_find(e, key);
    if (i < 0) {
        if (e->attr_count == e->attr_capacity) {
            int cap = e->attr_capacity ? 2 * e->attr_capacity : 16;
            snow_attr *grown = realloc(e->attrs, (size_t)cap * sizeof *grown);
            SNOW_RETURN_IF(grown == NULL, SNOW_ERR_NOMEM, "out of memory for history");
            e->attrs = grown;
            e->attr_capacity = cap;
        }
        i = e->attr_count++;
    } else {
        free(e->attrs[i].d);
        free(e->attrs[i].s);
    }
    snow_attr *a = &e->attrs[i];
    memset(a, 0, sizeof *a);
    strcpy(a->key, key);
    a->count = 1;
    *out = a;
    return SNOW_OK;
}

snow_status snow_history_set_int(snow_history_entry *e, const char *key, int64_t value)
{
    snow_attr *a = NULL;
    SNOW_FORWARD(slot(e, key, &a));
    a->type = SNOW_ATTR_INT;
    a->i = value;
    return SNOW_OK;
}

snow_status snow_history_set_double(snow_history_entry *e, const char *key, double value)
{
    return snow_history_set_doubles(e, key, 1, &value);
}

snow_status snow_history_set_doubles(snow_history_entry *e, const char *key, int count,
                                     const double *values)
{
    SNOW_RETURN_IF(count < 1 || values == NULL, SNOW_ERR_ARGUMENT,
                   "history key '%s': needs at least one value", key ? key : "");
    snow_attr *a = NULL;
    SNOW_FORWARD(slot(e, key, &a));
    a->type = SNOW_ATTR_DOUBLE;
    a->d = malloc((size_t)count * sizeof(double));
    if (a->d == NULL) {
        a->type = SNOW_ATTR_INT; /* leave a valid attr behind */
        return snow_fail(SNOW_ERR_NOMEM, "out of memory for history");
    }
    memcpy(a->d, values, (size_t)count * sizeof(double));
    a->count = count;
    return SNOW_OK;
}

snow_status snow_history_set_string(snow_history_entry *e, const char *key, const char *value)
{
    SNOW_RETURN_IF(value == NULL, SNOW_ERR_ARGUMENT, "history key '%s': string is NULL", key ? key : "");
    snow_attr *a = NULL;
    SNOW_FORWARD(slot(e, key, &a));
    a->type = SNOW_ATTR_STRING;
    a->s = malloc(strlen(value) + 1);
    if (a->s == NULL) {
        a->type = SNOW_ATTR_INT;
        return snow_fail(SNOW_ERR_NOMEM, "out of memory for history");
    }
    strcpy(a->s, value);
    return SNOW_OK;
}

const char *snow_history_name(const snow_history_entry *e) { return e->name; }
int snow_history_attr_count(const snow_history_entry *e) { return e->attr_count; }

const char *snow_history_attr_key(const snow_history_entry *e, int index)
{
    return index >= 0 && index < e->attr_count ? e->attrs[index].key : NULL;
}

snow_attr_type snow_history_attr_type(const snow_history_entry *e, int index)
{
    return e->attrs[index].type;
}

int snow_history_find(const snow_history_entry *e, const char *key)
{
    for (int i = 0; i < e->attr_count; ++i)
        if (strcmp(e->attrs[i].key, key) == 0) return i;
    return -1;
}

int64_t snow_history_attr_int(const snow_history_entry *e, int index) { return e->attrs[index].i; }

int snow_history_attr_doubles(const snow_history_entry *e, int index, double *values, int capacity)
{
    const snow_attr *a = &e->attrs[index];
    if (a->type != SNOW_ATTR_DOUBLE) return 0;
    for (int k = 0; k < a->count && k < capacity; ++k) values[k] = a->d[k];
    return a->count;
}

const char *snow_history_attr_string(const snow_history_entry *e, int index)
{
    return e->attrs[index].type == SNOW_ATTR_STRING ? e->attrs[index].s : NULL;
}

int snow_history_attr_format(const snow_history_entry *e, int index, char *buf, size_t size)
{
    const snow_attr *a = &e->attrs[index];
    if (a->type == SNOW_ATTR_INT) return snprintf(buf, size, "%lld", (long long)a->i);
    if (a->type == SNOW_ATTR_STRING) return snprintf(buf, size, "%s", a->s);
    size_t used = 0;
    int total = 0;
    for (int k = 0; k < a->count; ++k) {
        int w = snprintf(used < size ? buf + used : NULL, used < size ? size - used : 0,
                         k ? ",%.17g" : "%.17g", a->d[k]);
        total += w;
        used += (size_t)w;
    }
    return total;
}
