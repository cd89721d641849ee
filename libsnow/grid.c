/* The voxel grid: creation, accessors, optional arrays, validation. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"
#include "param_internal.h"

int snow_is_finite(double v) { return isfinite(v) != 0; }

snow_status snow_check_range(const char *stage, const char *name, double v, double lo, double hi, const char *unit)
{
    SNOW_RETURN_IF(!snow_is_finite(v) || v < lo || v > hi, SNOW_ERR_ARGUMENT,
                   "%s: %s = %g is outside the allowed range %g..%g%s", stage, name, v, lo, hi, unit);
    return SNOW_OK;
}

#define SNOW_PARAM_STRUCT snow_grid_def
static const snow_param_info grid_params[] = {SNOW_GRID_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(grid, grid_params)
#undef SNOW_PARAM_STRUCT

snow_grid_def snow_grid_def_default(void)
{
    snow_grid_def def;
    memset(&def, 0, sizeof def);
    snow_param_table_defaults(grid_params, snow_grid_param_count(), &def);
    def.cookie = SNOW_COOKIE;
    return def;
}

snow_status snow_grid_def_validate(const snow_grid_def *def)
{
    SNOW_CHECK_DEF(def, "snow_grid_def");
    SNOW_FORWARD(snow_param_table_check(grid_params, snow_grid_param_count(), def, "snow_grid_def"));
    return snow_check_dims(def->nx, def->ny, def->nz, def->max_voxels, "snow_grid_def");
}

snow_status snow_check_dims(int64_t nx, int64_t ny, int64_t nz, int64_t max_voxels,
                            const char *what)
{
    const int64_t dims[3] = {nx, ny, nz};
    const char *names = "xyz";
    for (int a = 0; a < 3; ++a)
        SNOW_RETURN_IF(dims[a] < 1 || dims[a] > SNOW_GRID_DIM_MAX, SNOW_ERR_LIMIT,
                       "%s: n%c = %lld is outside the allowed range 1..%d", what, names[a],
                       (long long)dims[a], SNOW_GRID_DIM_MAX);
    /* Each factor is <= 2^16, so the product of three fits in int64. */
    int64_t count = nx * ny * nz;
    SNOW_RETURN_IF(count > max_voxels, SNOW_ERR_LIMIT,
                   "%s: %lld x %lld x %lld = %lld voxels exceeds the memory limit of %lld voxels",
                   what, (long long)nx, (long long)ny, (long long)nz, (long long)count,
                   (long long)max_voxels);
    return SNOW_OK;
}

snow_status snow_grid_create(const snow_grid_def *def, snow_grid **out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "snow_grid_create: out is NULL");
    *out = NULL;
    SNOW_CHECK_DEF(def, "snow_grid_def");
    /* Dimensions first: a grid too large is SNOW_ERR_LIMIT, as it always was. */
    if (def->max_voxels >= 1) SNOW_FORWARD(snow_check_dims(def->nx, def->ny, def->nz, def->max_voxels, "snow_grid_def"));
    SNOW_FORWARD(snow_grid_def_validate(def));

    snow_grid *g = calloc(1, sizeof *g);
    SNOW_RETURN_IF(g == NULL, SNOW_ERR_NOMEM, "out of memory for the grid");
    g->nx = def->nx;
    g->ny = def->ny;
    g->nz = def->nz;
    g->count = (int64_t)def->nx * def->ny * def->nz;
    g->voxel_size = def->voxel_size;
    memcpy(g->origin, def->origin, sizeof g->origin);
    g->material = calloc((size_t)g->count, 1);
    if (g->material == NULL) {
        int64_t count = g->count;
        free(g);
        return snow_fail(SNOW_ERR_NOMEM, "out of memory for %lld voxels", (long long)count);
    }
    *out = g;
    return SNOW_OK;
}

static snow_status copy_block(void **dst, const void *src, size_t bytes)
{
    *dst = NULL;
    if (src == NULL) return SNOW_OK;
    *dst = malloc(bytes ? bytes : 1);
    SNOW_RETURN_IF(*dst == NULL, SNOW_ERR_NOMEM, "out of memory copying %zu bytes", bytes);
    memcpy(*dst, src, bytes);
    return SNOW_OK;
}

snow_status snow_grid_clone(const snow_grid *src, snow_grid **out)
{
    SNOW_RETURN_IF(src == NULL || out == NULL, SNOW_ERR_ARGUMENT, "snow_grid_clone: NULL argument");
    SNOW_FORWARD(snow_grid_validate(src)); /* a copy of a broken state would only fail later */
    snow_grid_def def = snow_grid_def_default();
    def.nx = src->nx;
    def.ny = src->ny;
    def.nz = src->nz;
    def.voxel_size = src->voxel_size;
    def.max_voxels = src->count;
    memcpy(def.origin, src->origin, sizeof def.origin);
    snow_grid *g;
    SNOW_FORWARD(snow_grid_create(&def, &g));
    size_t n = (size_t)src->count;
    memcpy(g->material, src->material, n);
    g->time = src->time;
    g->step = src->step;
    snow_status rc = copy_block((void **)&g->temperature, src->temperature, n * sizeof(float));
    if (rc == SNOW_OK)
        rc = copy_block((void **)&g->deposit_step, src->deposit_step, n * sizeof(uint32_t));
    for (int i = 0; rc == SNOW_OK && i < src->array_count; ++i) {
        const snow_array *a = &src->arrays[i];
        rc = snow_grid_set_array(g, a->path, a->dtype, a->ndim, a->shape, a->data);
    }
    for (int i = 0; rc == SNOW_OK && i < src->history_count; ++i) {
        const snow_history_entry *e = &src->history[i];
        snow_history_entry *copy;
        rc = snow_history_adopt(g, e->name, &copy);
        for (int k = 0; rc == SNOW_OK && k < e->attr_count; ++k) {
            const snow_attr *at = &e->attrs[k];
            if (at->type == SNOW_ATTR_INT) rc = snow_history_set_int(copy, at->key, at->i);
            else if (at->type == SNOW_ATTR_DOUBLE) rc = snow_history_set_doubles(copy, at->key, at->count, at->d);
            else rc = snow_history_set_string(copy, at->key, at->s);
        }
    }
    if (rc != SNOW_OK) {
        snow_grid_free(g);
        return rc;
    }
    *out = g;
    return SNOW_OK;
}

void snow_grid_free(snow_grid *g)
{
    if (g == NULL) return;
    for (int i = 0; i < g->history_count; ++i) snow_history_entry_clear(&g->history[i]);
    free(g->history);
    for (int i = 0; i < g->array_count; ++i) free(g->arrays[i].data);
    free(g->arrays);
    free(g->material);
    free(g->temperature);
    free(g->deposit_step);
    free(g);
}

void snow_grid_shape(const snow_grid *g, int *nx, int *ny, int *nz)
{
    if (nx) *nx = g->nx;
    if (ny) *ny = g->ny;
    if (nz) *nz = g->nz;
}

int64_t snow_grid_voxel_count(const snow_grid *g) { return g->count; }
double snow_grid_voxel_size(const snow_grid *g) { return g->voxel_size; }
void snow_grid_origin(const snow_grid *g, double origin[3]) { memcpy(origin, g->origin, 3 * sizeof(double)); }

snow_status snow_grid_set_origin(snow_grid *g, const double origin[3])
{
    for (int a = 0; a < 3; ++a)
        SNOW_RETURN_IF(!snow_is_finite(origin[a]), SNOW_ERR_ARGUMENT, "origin[%d] is not finite", a);
    memcpy(g->origin, origin, sizeof g->origin);
    return SNOW_OK;
}

double snow_grid_time(const snow_grid *g) { return g->time; }
int64_t snow_grid_step(const snow_grid *g) { return g->step; }

snow_status snow_grid_set_clock(snow_grid *g, double time, int64_t step)
{
    SNOW_RETURN_IF(!snow_is_finite(time), SNOW_ERR_ARGUMENT, "time = %g is not finite", time);
    SNOW_RETURN_IF(step < 0, SNOW_ERR_ARGUMENT, "step = %lld must be >= 0", (long long)step);
    g->time = time;
    g->step = step;
    return SNOW_OK;
}

uint8_t *snow_grid_material(snow_grid *g) { return g->material; }
const uint8_t *snow_grid_material_const(const snow_grid *g) { return g->material; }
float *snow_grid_temperature(snow_grid *g) { return g->temperature; }
const float *snow_grid_temperature_const(const snow_grid *g) { return g->temperature; }
uint32_t *snow_grid_deposit_step(snow_grid *g) { return g->deposit_step; }
const uint32_t *snow_grid_deposit_step_const(const snow_grid *g) { return g->deposit_step; }

snow_status snow_grid_add_temperature(snow_grid *g, float fill)
{
    if (g->temperature != NULL) return SNOW_OK;
    SNOW_RETURN_IF(!snow_is_finite(fill), SNOW_ERR_ARGUMENT, "temperature fill %g is not finite", (double)fill);
    g->temperature = malloc((size_t)g->count * sizeof(float));
    SNOW_RETURN_IF(g->temperature == NULL, SNOW_ERR_NOMEM, "out of memory for temperatures");
    for (int64_t i = 0; i < g->count; ++i) g->temperature[i] = fill;
    return SNOW_OK;
}

void snow_grid_drop_temperature(snow_grid *g)
{
    free(g->temperature);
    g->temperature = NULL;
}

snow_status snow_grid_add_deposit_step(snow_grid *g)
{
    if (g->deposit_step != NULL) return SNOW_OK;
    g->deposit_step = calloc((size_t)g->count, sizeof(uint32_t));
    SNOW_RETURN_IF(g->deposit_step == NULL, SNOW_ERR_NOMEM, "out of memory for deposit steps");
    return SNOW_OK;
}

void snow_grid_drop_deposit_step(snow_grid *g)
{
    free(g->deposit_step);
    g->deposit_step = NULL;
}

void snow_grid_count_materials(const snow_grid *g, int64_t counts[4])
{
    int64_t c[256] = {0};
    for (int64_t i = 0; i < g->count; ++i) ++c[g->material[i]];
    for (int m = 0; m < SNOW_MATERIAL_COUNT; ++m) counts[m] = c[m];
}

/* Voxels per block of the validation pass: both arrays of a block are
 * checked while they are in cache; the bad voxel is searched for only in a
 * block that failed. */
enum { VALIDATE_BLOCK = 4096, VALIDATE_PARALLEL = 1 << 20 };

static snow_status bad_voxel(const snow_grid *g, int64_t i)
{
    int64_t x = i % g->nx, y = (i / g->nx) % g->ny, z = i / ((int64_t)g->nx * g->ny);
    if (g->material[i] >= SNOW_MATERIAL_COUNT)
        return snow_fail(SNOW_ERR_FORMAT,
                         "/voxels/material: code %u at [z=%lld, y=%lld, x=%lld] is not a material (allowed 0..3: AIR, SNOW, OBJECT, GROUND)",
                         (unsigned)g->material[i], (long long)z, (long long)y, (long long)x);
    return snow_fail(SNOW_ERR_FORMAT, "/voxels/temperature: value %g at [z=%lld, y=%lld, x=%lld] is not finite",
                     (double)g->temperature[i], (long long)z, (long long)y, (long long)x);
}

snow_status grid_validate(const snow_grid *g, int parallel)
{
    SNOW_RETURN_IF(g == NULL, SNOW_ERR_ARGUMENT, "snow_grid_validate: grid is NULL");
    const uint8_t *m = g->material;
    const float *t = g->temperature;
    const int64_t blocks = (g->count + VALIDATE_BLOCK - 1) / VALIDATE_BLOCK;
    int64_t first = blocks; /* the first block that fails: its first bad voxel is reported, whatever the threads */
#pragma omp parallel for schedule(static) reduction(min : first) if (parallel && g->count >= VALIDATE_PARALLEL)
    for (int64_t k = 0; k < blocks; ++k) {
        if (k > first) continue; /* this thread found an earlier one */
        int64_t b = k * VALIDATE_BLOCK, e = b + VALIDATE_BLOCK < g->count ? b + VALIDATE_BLOCK : g->count;
        /* Branch-free reductions (they vectorise): any code >= 4 sets a bit
         * above the low two; |t| <= FLT_MAX is false for NaN and inf. */
        unsigned high = 0;
        for (int64_t i = b; i < e; ++i) high |= m[i];
        int bad = (high & ~3u) != 0;
        if (t != NULL) {
            int finite = 1;
            for (int64_t i = b; i < e; ++i) finite &= fabsf(t[i]) <= FLT_MAX;
            bad |= !finite;
        }
        if (bad && k < first) first = k;
    }
    for (int64_t i = first * VALIDATE_BLOCK; first < blocks && i < g->count; ++i)
        if (m[i] >= SNOW_MATERIAL_COUNT || (t != NULL && !snow_is_finite(t[i]))) return bad_voxel(g, i);
    return SNOW_OK;
}

/* On one thread: a contained load validates in a forked child, where the
 * parent's OpenMP threads do not exist and a parallel region can hang. */
snow_status snow_grid_validate(const snow_grid *g) { return grid_validate(g, 0); }

/* ---- extra arrays ---- */

size_t snow_dtype_size(snow_dtype dtype)
{
    switch (dtype) {
    case SNOW_DTYPE_U8: return 1;
    case SNOW_DTYPE_I32: case SNOW_DTYPE_U32: case SNOW_DTYPE_F32: return 4;
    case SNOW_DTYPE_I64: case SNOW_DTYPE_F64: return 8;
    }
    return 0;
}

static int find_array(const snow_grid *g, const char *path)
{
    for (int i = 0; i < g->array_count; ++i)
        if (strcmp(g->arrays[i].path, path) == 0) return i;
    return -1;
}

/* "group/name" with one slash, [A-Za-z0-9_], not the reserved groups. */
static snow_status check_array_path(const char *path)
{
    SNOW_RETURN_IF(path == NULL, SNOW_ERR_ARGUMENT, "array path is NULL");
    size_t n = strlen(path), slashes = 0;
    SNOW_RETURN_IF(n < 3 || n >= sizeof(((snow_array *)0)->path), SNOW_ERR_ARGUMENT,
                   "array path '%s' must be 3..127 characters", path);
    for (size_t i = 0; i < n; ++i) {
        char c = path[i];
        if (c == '/') { ++slashes; continue; }
        SNOW_RETURN_IF(!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_'),
                       SNOW_ERR_ARGUMENT, "array path '%s' may hold only letters, digits, '_' and one '/'", path);
    }
    SNOW_RETURN_IF(slashes != 1 || path[0] == '/' || path[n - 1] == '/', SNOW_ERR_ARGUMENT,
                   "array path '%s' must be 'group/name'", path);
    SNOW_RETURN_IF(strncmp(path, "voxels/", 7) == 0 || strncmp(path, "history/", 8) == 0, SNOW_ERR_ARGUMENT,
                   "array path '%s' is in a reserved group (voxels, history)", path);
    return SNOW_OK;
}

snow_status snow_grid_set_array(snow_grid *g, const char *path, snow_dtype dtype, int ndim,
                                const int64_t *shape, const void *data)
{
    SNOW_FORWARD(check_array_path(path));
    SNOW_RETURN_IF(snow_dtype_size(dtype) == 0, SNOW_ERR_ARGUMENT, "array '%s': unknown dtype %d", path, (int)dtype);
    SNOW_RETURN_IF(ndim < 1 || ndim > 4, SNOW_ERR_ARGUMENT, "array '%s': ndim %d outside 1..4", path, ndim);
    int64_t count = 1;
    for (int k = 0; k < ndim; ++k) {
        SNOW_RETURN_IF(shape[k] < 0 || (shape[k] > 0 && count > INT64_MAX / 8 / shape[k]), SNOW_ERR_LIMIT,
                       "array '%s': dimension %d = %lld is out of range", path, k, (long long)shape[k]);
        count *= shape[k];
    }
    SNOW_RETURN_IF(count > 0 && data == NULL, SNOW_ERR_ARGUMENT, "array '%s': data is NULL", path);
    void *copy = NULL;
    SNOW_FORWARD(copy_block(&copy, count > 0 ? data : "", (size_t)count * snow_dtype_size(dtype)));
    int i = find_array(g, path);
    if (i < 0) {
        if (g->array_count == g->array_capacity) {
            int cap = g->array_capacity ? 2 * g->array_capacity : 8;
            snow_array *grown = realloc(g->arrays, (size_t)cap * sizeof *grown);
            if (grown == NULL) {
                free(copy);
                return snow_fail(SNOW_ERR_NOMEM, "out of memory for array '%s'", path);
            }
            g->arrays = grown;
            g->array_capacity = cap;
        }
        i = g->array_count++;
        memset(&g->arrays[i], 0, sizeof g->arrays[i]);
        strcpy(g->arrays[i].path, path);
    }
    snow_array *a = &g->arrays[i];
    free(a->data);
    a->data = copy;
    a->dtype = dtype;
    a->ndim = ndim;
    for (int k = 0; k < 4; ++k) a->shape[k] = k < ndim ? shape[k] : 0;
    return SNOW_OK;
}

void *snow_grid_array_data(snow_grid *g, const char *path, snow_dtype *dtype, int *ndim, int64_t shape[4])
{
    int i = path ? find_array(g, path) : -1;
    if (ndim) *ndim = i < 0 ? 0 : g->arrays[i].ndim;
    if (i < 0) return NULL;
    if (dtype) *dtype = g->arrays[i].dtype;
    if (shape) memcpy(shape, g->arrays[i].shape, 4 * sizeof(int64_t));
    return g->arrays[i].data;
}

const void *snow_grid_array(const snow_grid *g, const char *path, snow_dtype *dtype, int *ndim,
                            int64_t shape[4])
{
    /* The one lookup; this entry point hands the data out read-only. */
    return snow_grid_array_data((snow_grid *)g, path, dtype, ndim, shape);
}

void snow_grid_drop_array(snow_grid *g, const char *path)
{
    int i = path ? find_array(g, path) : -1;
    if (i < 0) return;
    free(g->arrays[i].data);
    memmove(&g->arrays[i], &g->arrays[i + 1], (size_t)(g->array_count - i - 1) * sizeof g->arrays[0]);
    --g->array_count;
}

int snow_grid_array_count(const snow_grid *g) { return g->array_count; }

const char *snow_grid_array_path(const snow_grid *g, int index)
{
    return index >= 0 && index < g->array_count ? g->arrays[index].path : NULL;
}

static const char *dtype_name(snow_dtype d)
{
    switch (d) {
    case SNOW_DTYPE_U8: return "u8";
    case SNOW_DTYPE_I32: return "i32";
    case SNOW_DTYPE_U32: return "u32";
    case SNOW_DTYPE_I64: return "i64";
    case SNOW_DTYPE_F32: return "f32";
    case SNOW_DTYPE_F64: return "f64";
    }
    return "unknown";
}

snow_status snow_grid_typed_array(const snow_grid *g, const char *path, snow_dtype want, int columns,
                                  const void **data, int64_t *rows)
{
    snow_dtype dtype = SNOW_DTYPE_U8;
    int ndim = 0;
    int64_t shape[4] = {0, 0, 0, 0};
    *data = snow_grid_array(g, path, &dtype, &ndim, shape);
    *rows = 0;
    if (*data == NULL) return SNOW_OK;
    const int want_ndim = columns > 0 ? 2 : 1;
    if (dtype != want || ndim != want_ndim || (columns > 0 && shape[1] != columns)) {
        char has[96] = "";
        size_t used = 0;
        for (int k = 0; k < ndim && k < 4 && used < sizeof has; ++k)
            used += (size_t)snprintf(has + used, sizeof has - used, "[%lld]", (long long)shape[k]);
        char wants[32];
        snprintf(wants, sizeof wants, columns > 0 ? "[n][%d]" : "[n]", columns);
        *data = NULL;
        return snow_fail(SNOW_ERR_FORMAT, "/%s has dtype %s and shape %s, expected dtype %s and shape %s", path,
                         dtype_name(dtype), ndim > 0 ? has : "[] (a scalar)", dtype_name(want), wants);
    }
    *rows = shape[0];
    return SNOW_OK;
}

snow_status snow_flakes_get(const snow_grid *g, snow_flakes_view *out)
{
    memset(out, 0, sizeof *out);
    for (int i = 0; i < g->array_count && !out->present; ++i)
        out->present = strncmp(g->arrays[i].path, "flakes/", 7) == 0;
    if (!out->present) return SNOW_OK;
    static const char *const names[3] = {"flakes/position", "flakes/velocity", "flakes/landed"};
    const void *data[3];
    for (int a = 0; a < 3; ++a) {
        int64_t rows;
        SNOW_FORWARD(snow_grid_typed_array(g, names[a], a < 2 ? SNOW_DTYPE_F32 : SNOW_DTYPE_U8, a < 2 ? 3 : 0,
                                           &data[a], &rows));
        SNOW_RETURN_IF(data[a] == NULL, SNOW_ERR_FORMAT,
                       "/%s is missing; a /flakes group holds position, velocity and landed", names[a]);
        SNOW_RETURN_IF(a > 0 && rows != out->count, SNOW_ERR_FORMAT, "/%s has %lld rows but /%s has %lld", names[a],
                       (long long)rows, names[0], (long long)out->count);
        out->count = rows;
    }
    out->position = data[0];
    out->velocity = data[1];
    out->landed = data[2];
    return SNOW_OK;
}
