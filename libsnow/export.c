/* The export entry points (docs/export.md): the snow mesh, the object
 * surfaces, the height map and snow_export's dispatch to the writers.
 *
 * Every field here is the renderer's (render_blurred_indicator): the snow
 * occupancy blurred by def->smoothing. Its 0.5 level set is the middle of
 * the renderer's surface band (the smoothstep over RENDER_BAND_LO..HI is 0.5
 * there), and on a flat face it lies exactly on the voxel face, so the
 * mesh's volume is the snow voxels' volume but for rounded edges. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "export_internal.h"
#include "render_internal.h"

#ifdef SNOW_HAVE_MESHOPTIMIZER
#include <meshoptimizer.h>
#endif

static const double ISO = 0.5;

static int threads_of(const snow_export_def *def) { return def->threads > 0 ? def->threads : omp_get_max_threads(); }

static snow_status check_grid(const snow_grid *grid, const snow_export_def *def)
{
    SNOW_RETURN_IF(grid == NULL, SNOW_ERR_ARGUMENT, "export: grid is NULL");
    return snow_export_def_validate(def);
}

/* The blurred indicator `what` in a new array (caller frees). */
static snow_status blurred(const snow_grid *grid, const snow_export_def *def, render_indicator what, float **out)
{
    *out = NULL;
    float *f = malloc((size_t)snow_grid_voxel_count(grid) * sizeof(float));
    SNOW_RETURN_IF(f == NULL, SNOW_ERR_NOMEM, "export: out of memory for the snow field");
    snow_status rc = render_blurred_indicator(grid, what, def->smoothing, threads_of(def), f);
    if (rc != SNOW_OK) {
        free(f);
        return rc;
    }
    *out = f;
    return SNOW_OK;
}

/* The renderer's snow field: the blurred occupancy of snow and the opaque
 * voxels touching it, cut to 0 in the opaque voxels (where the renderer's
 * extinction is 0 too). The level set then meets an object's or the
 * ground's voxel faces where the snow lies on them, and runs flat up to a
 * wall as the rendered surface does. */
static snow_status snow_field(const snow_grid *grid, const snow_export_def *def, float **out)
{
    SNOW_FORWARD(blurred(grid, def, RENDER_SNOW_AND_CONTACT, out));
    const uint8_t *m = snow_grid_material_const(grid);
    const size_t n = (size_t)snow_grid_voxel_count(grid);
    for (size_t i = 0; i < n; ++i)
        if (m[i] == SNOW_OBJECT || m[i] == SNOW_GROUND) (*out)[i] = 0.0f;
    return SNOW_OK;
}

int snow_export_has_decimation(void)
{
#ifdef SNOW_HAVE_MESHOPTIMIZER
    return 1;
#else
    return 0;
#endif
}

snow_status export_decimate(snow_export_mesh *mesh, int64_t faces)
{
    if (faces <= 0 || mesh->triangle_count <= faces) return SNOW_OK;
#ifdef SNOW_HAVE_MESHOPTIMIZER
    size_t count = (size_t)mesh->triangle_count * 3;
    unsigned int *kept = malloc(count * sizeof(unsigned int));
    int64_t *remap = malloc((size_t)mesh->vertex_count * sizeof(int64_t));
    if (kept == NULL || remap == NULL) {
        free(kept);
        free(remap);
        return snow_fail(SNOW_ERR_NOMEM, "export: out of memory for the decimation");
    }
    /* int32 and unsigned int share their representation for indices >= 0. */
    float error = 0.0f;
    /* target_error 1 (the mesh's whole extent): the face budget decides. */
    size_t n = meshopt_simplify(kept, (const unsigned int *)mesh->triangles, count, mesh->vertices,
                                (size_t)mesh->vertex_count, 3 * sizeof(float), (size_t)faces * 3, 1.0f, 0, &error);
    /* Unused vertices out, in order of first use (deterministic). */
    for (int64_t v = 0; v < mesh->vertex_count; ++v) remap[v] = -1;
    int64_t nv = 0;
    for (size_t i = 0; i < n; ++i) {
        unsigned int v = kept[i];
        if (remap[v] < 0) remap[v] = nv++;
    }
    /* First-use order is not index order: the kept vertices go to new arrays. */
    float *v3 = malloc((size_t)nv * 3 * sizeof(float)), *n3 = malloc((size_t)nv * 3 * sizeof(float));
    float *tp = mesh->temperature ? malloc((size_t)nv * sizeof(float)) : NULL;
    float *ag = mesh->age ? malloc((size_t)nv * sizeof(float)) : NULL;
    if (v3 == NULL || n3 == NULL || (mesh->temperature && tp == NULL) || (mesh->age && ag == NULL)) {
        free(v3);
        free(n3);
        free(tp);
        free(ag);
        free(kept);
        free(remap);
        return snow_fail(SNOW_ERR_NOMEM, "export: out of memory for the decimation");
    }
    for (int64_t v = 0; v < mesh->vertex_count; ++v) {
        int64_t to = remap[v];
        if (to < 0) continue;
        memcpy(&v3[3 * to], &mesh->vertices[3 * v], 3 * sizeof(float));
        memcpy(&n3[3 * to], &mesh->normals[3 * v], 3 * sizeof(float));
        if (tp) tp[to] = mesh->temperature[v];
        if (ag) ag[to] = mesh->age[v];
    }
    for (size_t i = 0; i < n; ++i) mesh->triangles[i] = (int32_t)remap[kept[i]];
    free(kept);
    free(remap);
    free(mesh->vertices);
    free(mesh->normals);
    free(mesh->temperature);
    free(mesh->age);
    mesh->vertices = v3;
    mesh->normals = n3;
    mesh->temperature = tp;
    mesh->age = ag;
    mesh->vertex_count = nv;
    mesh->triangle_count = (int64_t)(n / 3);
    return SNOW_OK;
#else
    return snow_fail(SNOW_ERR_ARGUMENT, "export: faces = %lld needs meshoptimizer, and this libsnow was built without it",
                     (long long)faces);
#endif
}

snow_status snow_export_snow_mesh(const snow_grid *grid, const snow_export_def *def, snow_export_mesh *out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "export: mesh is NULL");
    memset(out, 0, sizeof *out);
    SNOW_FORWARD(check_grid(grid, def));
    float *field;
    SNOW_FORWARD(snow_field(grid, def, &field));
    const float *temperature = def->attributes ? snow_grid_temperature_const(grid) : NULL;
    const uint32_t *deposit = def->attributes ? snow_grid_deposit_step_const(grid) : NULL;
    snow_status rc = export_level_set(grid, field, ISO, 1, temperature, deposit, out);
    free(field);
    if (rc == SNOW_OK) rc = export_decimate(out, def->faces);
    if (rc != SNOW_OK) snow_export_mesh_free(out);
    return rc;
}

/* A copy of the grid's surface/ arrays, if it has them (1), else 0. */
static int surface_arrays(const snow_grid *grid, snow_export_mesh *out, snow_status *rc)
{
    snow_dtype tv, tn, tt;
    int dv, dn, dt;
    int64_t sv[4], sn[4], st[4];
    const float *v = snow_grid_array(grid, "surface/vertices", &tv, &dv, sv);
    const float *n = snow_grid_array(grid, "surface/normals", &tn, &dn, sn);
    const int32_t *t = snow_grid_array(grid, "surface/triangles", &tt, &dt, st);
    *rc = SNOW_OK;
    if (v == NULL && t == NULL) return 0;
    if (v == NULL || t == NULL || n == NULL || tv != SNOW_DTYPE_F32 || tn != SNOW_DTYPE_F32 ||
        tt != SNOW_DTYPE_I32 || dv != 2 || dn != 2 || dt != 2 || sv[1] != 3 || sn[1] != 3 || st[1] != 3 ||
        sn[0] != sv[0] || sv[0] > INT32_MAX) {
        *rc = snow_fail(SNOW_ERR_FORMAT, "export: the grid's surface/ arrays are incomplete or of the wrong "
                                         "type or shape (vertices and normals F32 [n][3], triangles I32 [m][3])");
        return 1;
    }
    for (int64_t i = 0; i < 3 * st[0]; ++i)
        if (t[i] < 0 || t[i] >= sv[0]) {
            *rc = snow_fail(SNOW_ERR_FORMAT, "export: surface/triangles[%lld] = %d is outside 0..%lld",
                            (long long)(i / 3), (int)t[i], (long long)sv[0] - 1);
            return 1;
        }
    out->vertices = malloc((size_t)sv[0] * 3 * sizeof(float) + 1);
    out->normals = malloc((size_t)sv[0] * 3 * sizeof(float) + 1);
    out->triangles = malloc((size_t)st[0] * 3 * sizeof(int32_t) + 1);
    if (out->vertices == NULL || out->normals == NULL || out->triangles == NULL) {
        snow_export_mesh_free(out);
        *rc = snow_fail(SNOW_ERR_NOMEM, "export: out of memory for the object surfaces");
        return 1;
    }
    memcpy(out->vertices, v, (size_t)sv[0] * 3 * sizeof(float));
    memcpy(out->normals, n, (size_t)sv[0] * 3 * sizeof(float));
    memcpy(out->triangles, t, (size_t)st[0] * 3 * sizeof(int32_t));
    out->vertex_count = sv[0];
    out->triangle_count = st[0];
    return 1;
}

snow_status snow_export_object_mesh(const snow_grid *grid, const snow_export_def *def, snow_export_mesh *out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "export: mesh is NULL");
    memset(out, 0, sizeof *out);
    SNOW_FORWARD(check_grid(grid, def));
    snow_status rc;
    if (surface_arrays(grid, out, &rc)) return rc;
    float *field;
    SNOW_FORWARD(blurred(grid, def, RENDER_SOLID, &field));
    rc = export_level_set(grid, field, ISO, 0, NULL, NULL, out);
    free(field);
    return rc;
}

snow_status snow_height_map(const snow_grid *grid, const snow_export_def *def, float *depth)
{
    SNOW_FORWARD(check_grid(grid, def));
    SNOW_RETURN_IF(depth == NULL, SNOW_ERR_ARGUMENT, "export: depth is NULL");
    float *field;
    SNOW_FORWARD(blurred(grid, def, RENDER_SNOW, &field));
    int nx, ny, nz;
    snow_grid_shape(grid, &nx, &ny, &nz);
    const double d = snow_grid_voxel_size(grid);
    const size_t layer = (size_t)nx * (size_t)ny;
    for (size_t i = 0; i < layer; ++i) {
        double sum = 0.0;
        for (int z = 0; z < nz; ++z) sum += field[(size_t)z * layer + i];
        depth[i] = (float)(sum * d);
    }
    free(field);
    return SNOW_OK;
}

static snow_status export_vdb(const snow_grid *grid, const char *path, const snow_export_def *def)
{
    SNOW_FORWARD(export_vdb_ready(path)); /* before the field's work */
    float *field;
    SNOW_FORWARD(snow_field(grid, def, &field));
    /* The renderer's density at the voxel centres: the band's smoothstep. */
    const size_t n = (size_t)snow_grid_voxel_count(grid);
    for (size_t i = 0; i < n; ++i) {
        double t = (field[i] - RENDER_BAND_LO) / (RENDER_BAND_HI - RENDER_BAND_LO);
        t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
        field[i] = (float)(t * t * (3.0 - 2.0 * t));
    }
    int nx, ny, nz;
    snow_grid_shape(grid, &nx, &ny, &nz);
    double origin[3];
    snow_grid_origin(grid, origin);
    snow_status rc = export_write_vdb(path, nx, ny, nz, snow_grid_voxel_size(grid), origin, field,
                                      snow_grid_temperature_const(grid),
                                      export_up(def, SNOW_EXPORT_VDB) == SNOW_UP_Y);
    free(field);
    return rc;
}

snow_status snow_export(const snow_grid *grid, const char *path, const snow_export_def *def, double *metres_per_unit)
{
    if (metres_per_unit) *metres_per_unit = 0.0;
    SNOW_FORWARD(check_grid(grid, def));
    SNOW_RETURN_IF(path == NULL, SNOW_ERR_ARGUMENT, "export: path is NULL");
    snow_export_format format = snow_export_format_of(path);
    if (def->format != SNOW_EXPORT_AUTO) format = (snow_export_format)def->format;
    SNOW_RETURN_IF(format == SNOW_EXPORT_AUTO, SNOW_ERR_ARGUMENT,
                   "export: cannot tell the format of '%s' (extensions: .ply .obj .glb .stl .vdb .png .tif)", path);
    SNOW_FORWARD(snow_check_output_path(path));
    if (format == SNOW_EXPORT_VDB) return export_vdb(grid, path, def);
    if (format == SNOW_EXPORT_HEIGHT_PNG || format == SNOW_EXPORT_HEIGHT_TIFF) {
        int nx, ny, nz;
        snow_grid_shape(grid, &nx, &ny, &nz);
        float *depth = malloc((size_t)nx * (size_t)ny * sizeof(float));
        SNOW_RETURN_IF(depth == NULL, SNOW_ERR_NOMEM, "export: out of memory for the height map");
        snow_status rc = snow_height_map(grid, def, depth);
        if (rc == SNOW_OK) rc = export_write_height(path, format, grid, depth, def->metres_per_unit, metres_per_unit);
        free(depth);
        return rc;
    }
    snow_export_mesh meshes[2];
    memset(meshes, 0, sizeof meshes);
    snow_status rc = snow_export_snow_mesh(grid, def, &meshes[0]);
    if (rc == SNOW_OK && def->objects) rc = snow_export_object_mesh(grid, def, &meshes[1]);
    if (rc == SNOW_OK && export_up(def, format) == SNOW_UP_Y) {
        export_mesh_y_up(&meshes[0]);
        export_mesh_y_up(&meshes[1]);
    }
    static const char *const names[2] = {"snow", "objects"};
    if (rc == SNOW_OK) rc = export_write_mesh(path, format, meshes, names, def->objects ? 2 : 1);
    snow_export_mesh_free(&meshes[0]);
    snow_export_mesh_free(&meshes[1]);
    return rc;
}
