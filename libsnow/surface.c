/* Object surfaces in the grid's extra arrays: checks and accessors. */
#include <math.h>
#include <string.h>

#include "mesh_internal.h"

static const char *const paths[5] = {SNOW_SURFACE_VERTICES, SNOW_SURFACE_NORMALS, SNOW_SURFACE_TRIANGLES,
                                     SNOW_SURFACE_PART, SNOW_SURFACE_PART_MATERIAL};

/* Normals are stored as float: 1e-3 allows their rounding and nothing else. */
static const double NORMAL_TOLERANCE = 1e-3;

int snow_surface_present(const snow_grid *g)
{
    for (int i = 0; i < 5; ++i) {
        snow_dtype dt;
        int nd;
        int64_t shape[4];
        if (snow_grid_array(g, paths[i], &dt, &nd, shape) != NULL) return 1;
    }
    return 0;
}

/* One array of the expected type, shape [n] (columns 0) or [n][columns]. */
static snow_status fetch(const snow_grid *g, const char *path, snow_dtype want, int columns, const void **data,
                         int64_t *rows)
{
    SNOW_FORWARD(snow_grid_typed_array(g, path, want, columns, data, rows));
    SNOW_RETURN_IF(*data == NULL, SNOW_ERR_FORMAT,
                   "/%s is missing (a surface needs all of vertices, normals, triangles, part, part_material)", path);
    return SNOW_OK;
}

static snow_status check_view(const snow_surface_view *s, snow_status bad)
{
    const int64_t nv = s->vertex_count, nt = s->triangle_count, np = s->part_count;
    SNOW_RETURN_IF(nv < 0 || nt < 0 || np < 0, bad, "surface: negative count (vertices %lld, triangles %lld, parts %lld)",
                   (long long)nv, (long long)nt, (long long)np);
    SNOW_RETURN_IF(nv > INT32_MAX, bad, "/%s: %lld vertices, more than an i32 index can name", SNOW_SURFACE_VERTICES,
                   (long long)nv);
    for (int64_t i = 0; i < 3 * nv; ++i)
        SNOW_RETURN_IF(!snow_is_finite(s->vertices[i]), bad, "/%s[%lld][%d] is not finite", SNOW_SURFACE_VERTICES,
                       (long long)(i / 3), (int)(i % 3));
    for (int64_t i = 0; i < nv; ++i) {
        const float *n = s->normals + 3 * i;
        double len = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
        SNOW_RETURN_IF(!(fabs(len - 1.0) <= NORMAL_TOLERANCE), bad,
                       "/%s[%lld] has length %g, expected a unit vector (1 +- %g)", SNOW_SURFACE_NORMALS,
                       (long long)i, len, NORMAL_TOLERANCE);
    }
    for (int64_t i = 0; i < 3 * nt; ++i)
        SNOW_RETURN_IF(s->triangles[i] < 0 || s->triangles[i] >= nv, bad,
                       "/%s[%lld][%d] = %d is not a vertex index (allowed 0..%lld)", SNOW_SURFACE_TRIANGLES,
                       (long long)(i / 3), (int)(i % 3), (int)s->triangles[i], (long long)nv - 1);
    for (int64_t i = 0; i < nt; ++i)
        SNOW_RETURN_IF(s->part[i] < 0 || s->part[i] >= np, bad, "/%s[%lld] = %d is not a part index (allowed 0..%lld)",
                       SNOW_SURFACE_PART, (long long)i, (int)s->part[i], (long long)np - 1);
    for (int64_t i = 0; i < np; ++i)
        SNOW_RETURN_IF(s->part_material[i] != SNOW_OBJECT && s->part_material[i] != SNOW_GROUND, bad,
                       "/%s[%lld] = %u is not a solid material (allowed %d object, %d ground)",
                       SNOW_SURFACE_PART_MATERIAL, (long long)i, (unsigned)s->part_material[i], SNOW_OBJECT,
                       SNOW_GROUND);
    return SNOW_OK;
}

static snow_status view_of(const snow_grid *g, snow_surface_view *s)
{
    memset(s, 0, sizeof *s);
    const void *p[5];
    int64_t rows[5];
    SNOW_FORWARD(fetch(g, paths[0], SNOW_DTYPE_F32, 3, &p[0], &rows[0]));
    SNOW_FORWARD(fetch(g, paths[1], SNOW_DTYPE_F32, 3, &p[1], &rows[1]));
    SNOW_FORWARD(fetch(g, paths[2], SNOW_DTYPE_I32, 3, &p[2], &rows[2]));
    SNOW_FORWARD(fetch(g, paths[3], SNOW_DTYPE_I32, 0, &p[3], &rows[3]));
    SNOW_FORWARD(fetch(g, paths[4], SNOW_DTYPE_U8, 0, &p[4], &rows[4]));
    SNOW_RETURN_IF(rows[1] != rows[0], SNOW_ERR_FORMAT, "/%s has %lld rows, /%s %lld: one normal per vertex",
                   paths[1], (long long)rows[1], paths[0], (long long)rows[0]);
    SNOW_RETURN_IF(rows[3] != rows[2], SNOW_ERR_FORMAT, "/%s has %lld rows, /%s %lld: one part per triangle",
                   paths[3], (long long)rows[3], paths[2], (long long)rows[2]);
    s->vertex_count = rows[0];
    s->triangle_count = rows[2];
    s->part_count = rows[4];
    s->vertices = p[0];
    s->normals = p[1];
    s->triangles = p[2];
    s->part = p[3];
    s->part_material = p[4];
    return SNOW_OK;
}

snow_status snow_surface_validate(const snow_grid *g)
{
    SNOW_RETURN_IF(g == NULL, SNOW_ERR_ARGUMENT, "snow_surface_validate: grid is NULL");
    if (!snow_surface_present(g)) return SNOW_OK;
    snow_surface_view s;
    SNOW_FORWARD(view_of(g, &s));
    return check_view(&s, SNOW_ERR_FORMAT);
}

snow_status snow_surface_get(const snow_grid *g, snow_surface_view *out)
{
    SNOW_RETURN_IF(g == NULL || out == NULL, SNOW_ERR_ARGUMENT, "snow_surface_get: grid or out is NULL");
    memset(out, 0, sizeof *out);
    SNOW_RETURN_IF(!snow_surface_present(g), SNOW_ERR_STATE, "the scene has no object surfaces (/surface)");
    snow_surface_view s;
    SNOW_FORWARD(view_of(g, &s));
    SNOW_FORWARD(check_view(&s, SNOW_ERR_FORMAT));
    *out = s;
    return SNOW_OK;
}

void snow_surface_drop(snow_grid *g)
{
    for (int i = 0; i < 5; ++i) snow_grid_drop_array(g, paths[i]);
}

snow_status snow_surface_set(snow_grid *g, const snow_surface_view *s)
{
    SNOW_RETURN_IF(g == NULL || s == NULL, SNOW_ERR_ARGUMENT, "snow_surface_set: grid or surface is NULL");
    SNOW_RETURN_IF((s->vertex_count > 0 && (s->vertices == NULL || s->normals == NULL))
                       || (s->triangle_count > 0 && (s->triangles == NULL || s->part == NULL))
                       || (s->part_count > 0 && s->part_material == NULL),
                   SNOW_ERR_ARGUMENT, "snow_surface_set: an array with a non-zero count is NULL");
    SNOW_FORWARD(check_view(s, SNOW_ERR_ARGUMENT));
    const int64_t v3[2] = {s->vertex_count, 3}, t3[2] = {s->triangle_count, 3};
    const int64_t t1[1] = {s->triangle_count}, p1[1] = {s->part_count};
    snow_status rc = snow_grid_set_array(g, paths[0], SNOW_DTYPE_F32, 2, v3, s->vertices);
    if (rc == SNOW_OK) rc = snow_grid_set_array(g, paths[1], SNOW_DTYPE_F32, 2, v3, s->normals);
    if (rc == SNOW_OK) rc = snow_grid_set_array(g, paths[2], SNOW_DTYPE_I32, 2, t3, s->triangles);
    if (rc == SNOW_OK) rc = snow_grid_set_array(g, paths[3], SNOW_DTYPE_I32, 1, t1, s->part);
    if (rc == SNOW_OK) rc = snow_grid_set_array(g, paths[4], SNOW_DTYPE_U8, 1, p1, s->part_material);
    if (rc != SNOW_OK) snow_surface_drop(g); /* never half a surface */
    return rc;
}
