/* A scene from meshes: the grid around them, a ground slab, their voxels,
 * surfaces and temperatures (docs/mesh.md, "Scenes from models"). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_internal.h"
#include "param_internal.h"

/* Ground slab thickness as a fraction of the grid's wider horizontal edge
 * (the built-in scenes' GROUND_FRACTION), at least one voxel. */
static const double GROUND_FRACTION = 0.04;
/* Automatic margin: this fraction of the models' longest edge ... */
static const double MARGIN_FRACTION = 0.1;
/* ... and at least this many voxels. */
static const double MARGIN_VOXELS = 8;

#define SNOW_PARAM_STRUCT snow_mesh_scene_def
static const snow_param_info mesh_scene_params[] = {SNOW_MESH_SCENE_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(mesh_scene, mesh_scene_params)
#undef SNOW_PARAM_STRUCT

snow_mesh_scene_def snow_mesh_scene_def_default(void)
{
    snow_mesh_scene_def d;
    memset(&d, 0, sizeof d);
    snow_param_table_defaults(mesh_scene_params, snow_mesh_scene_param_count(), &d);
    d.cookie = SNOW_COOKIE;
    return d;
}

snow_status snow_mesh_scene_def_validate(const snow_mesh_scene_def *def)
{
    SNOW_CHECK_DEF(def, "snow_mesh_scene_def");
    return snow_param_table_check(mesh_scene_params, snow_mesh_scene_param_count(), def, "mesh scene");
}

static snow_status check(const snow_mesh_scene_def *def, const snow_mesh *const *meshes, int count)
{
    SNOW_FORWARD(snow_mesh_scene_def_validate(def));
    SNOW_RETURN_IF(count < 1 || meshes == NULL, SNOW_ERR_ARGUMENT, "a mesh scene needs at least one mesh (got %d)",
                   count);
    for (int i = 0; i < count; ++i)
        SNOW_RETURN_IF(meshes[i] == NULL, SNOW_ERR_ARGUMENT, "mesh %d is NULL", i);
    return SNOW_OK;
}

static snow_status record(snow_grid *g, const snow_mesh_scene_def *def, const snow_mesh *const *meshes, int count,
                          double margin)
{
    size_t len = 1;
    for (int i = 0; i < count; ++i) len += strlen(meshes[i]->name) + 1;
    char *names = malloc(len);
    SNOW_RETURN_IF(names == NULL, SNOW_ERR_NOMEM, "out of memory for the history");
    names[0] = '\0';
    for (int i = 0; i < count; ++i) {
        if (i) strcat(names, ";");
        strcat(names, meshes[i]->name);
    }
    snow_history_entry *h = NULL;
    snow_status rc = snow_grid_history_append(g, "scene", &h);
    if (rc == SNOW_OK) rc = snow_history_set_string(h, "name", "mesh");
    if (rc == SNOW_OK) rc = snow_history_set_string(h, "meshes", names);
    if (rc == SNOW_OK) rc = snow_param_table_record(mesh_scene_params, snow_mesh_scene_param_count(), def, h);
    /* The voxel size and margin used, the ground by name (as before the table). */
    if (rc == SNOW_OK) rc = snow_history_set_double(h, "voxel_size", g->voxel_size);
    if (rc == SNOW_OK) rc = snow_history_set_double(h, "margin", margin);
    if (rc == SNOW_OK) rc = snow_history_set_string(h, "ground", def->ground == SNOW_MESH_GROUND_NONE ? "none" : "auto");
    free(names);
    return rc;
}

/* Paints the meshes (ground ones first) and writes their surfaces. */
static snow_status paint_all(snow_grid *g, const snow_mesh *const *meshes, int count, snow_tris *s)
{
    for (int pass = 0; pass < 2; ++pass)
        for (int i = 0; i < count; ++i) {
            const snow_mesh *m = meshes[i];
            if ((m->def.material == SNOW_GROUND) != (pass == 0)) continue;
            float t = (float)m->def.temperature;
            SNOW_FORWARD(snow_mesh_paint(m, g, (uint8_t)m->def.material, &t));
        }
    for (int i = 0; i < count && !s->oom; ++i) {
        const snow_mesh *m = meshes[i];
        uint8_t *flip = malloc((size_t)m->nt);
        SNOW_RETURN_IF(flip == NULL, SNOW_ERR_NOMEM, "%s: out of memory orienting its triangles", m->name);
        snow_mesh_orient(m, g, flip);
        snow_mesh_surface(m, flip, (uint8_t)m->def.material, s);
        free(flip);
    }
    return snow_tris_status(s);
}

/* Temperatures: the meshes' own where they set one, melt's defaults elsewhere. */
static void fill_temperatures(snow_grid *g)
{
    snow_melt_def md = snow_melt_def_default();
    const float fill[SNOW_MATERIAL_COUNT] = {(float)md.t_air, (float)md.t_snow_initial, (float)md.t_object,
                                             (float)md.t_ground};
    for (int64_t i = 0; i < g->count; ++i) {
        uint8_t k = g->material[i];
        if (isnan(g->temperature[i]) || k == SNOW_AIR || k == SNOW_SNOW) g->temperature[i] = fill[k];
    }
}

snow_status snow_mesh_scene_build(const snow_mesh_scene_def *def, const snow_mesh *const *meshes, int count,
                                  snow_grid **out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "snow_mesh_scene_build: out is NULL");
    *out = NULL;
    SNOW_FORWARD(check(def, meshes, count));
    double lo[3], hi[3];
    int ground_mesh = 0, warm = 0;
    snow_mesh_bounds(meshes[0], lo, hi);
    for (int i = 0; i < count; ++i) {
        for (int k = 0; k < 3; ++k) {
            lo[k] = fmin(lo[k], meshes[i]->lo[k]);
            hi[k] = fmax(hi[k], meshes[i]->hi[k]);
        }
        ground_mesh |= meshes[i]->def.material == SNOW_GROUND;
        warm |= !isnan(meshes[i]->def.temperature);
    }
    double longest = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
    double d = def->voxel_size > 0 ? def->voxel_size : longest / def->size;
    SNOW_RETURN_IF(!(d > 0), SNOW_ERR_ARGUMENT, "the models have no extent (longest edge %g m)", longest);
    double margin = def->margin >= 0 ? def->margin : fmax(MARGIN_FRACTION * longest, MARGIN_VOXELS * d);
    double n[3];
    /* Extents within 1e-4 voxel of a whole number (float model files) round down. */
    for (int k = 0; k < 3; ++k) n[k] = ceil((hi[k] - lo[k] + (k < 2 ? 2 : 1) * margin) / d - 1e-4);
    int slab = def->ground == SNOW_MESH_GROUND_AUTO && !ground_mesh;
    double ground = slab ? fmax(1, round(GROUND_FRACTION * fmax(n[0], n[1]))) : 0;
    n[2] += ground;
    for (int k = 0; k < 3; ++k)
        SNOW_RETURN_IF(n[k] > SNOW_GRID_DIM_MAX, SNOW_ERR_LIMIT,
                       "the grid would be %.0f voxels along %c (allowed 1..%d): use a larger voxel size", n[k],
                       "xyz"[k], SNOW_GRID_DIM_MAX);
    snow_grid_def gd = snow_grid_def_default();
    gd.nx = n[0] < 1 ? 1 : (int)n[0];
    gd.ny = n[1] < 1 ? 1 : (int)n[1];
    gd.nz = n[2] < 1 ? 1 : (int)n[2];
    gd.voxel_size = d;
    gd.origin[0] = lo[0] - margin;
    gd.origin[1] = lo[1] - margin;
    gd.origin[2] = lo[2] - ground * d;
    gd.max_voxels = def->max_voxels;
    snow_grid *g;
    SNOW_FORWARD(snow_grid_create(&gd, &g));
    snow_tris s;
    memset(&s, 0, sizeof s);
    snow_status rc = SNOW_OK;
    if (warm) { /* NaN marks "melt's default": filled once the snow is laid */
        rc = snow_grid_add_temperature(g, 0.0f);
        for (int64_t i = 0; rc == SNOW_OK && i < g->count; ++i) g->temperature[i] = NAN;
    }
    if (rc == SNOW_OK && slab) {
        const double blo[3] = {gd.origin[0], gd.origin[1], gd.origin[2]};
        const double bhi[3] = {gd.origin[0] + gd.nx * d, gd.origin[1] + gd.ny * d, lo[2]};
        rc = snow_grid_fill_box(g, blo, bhi, SNOW_GROUND);
        snow_tris_part(&s, SNOW_GROUND);
        snow_tess_box(&s, blo, bhi);
    }
    if (rc == SNOW_OK) rc = paint_all(g, meshes, count, &s);
    if (rc == SNOW_OK) {
        snow_surface_view v = snow_tris_view(&s);
        rc = snow_surface_set(g, &v);
    }
    snow_tris_free(&s);
    if (rc == SNOW_OK) rc = snow_grid_lay_snow(g, def->snow_depth < g->nz ? def->snow_depth : g->nz);
    if (rc == SNOW_OK && warm) fill_temperatures(g);
    if (rc == SNOW_OK) rc = record(g, def, meshes, count, margin);
    if (rc != SNOW_OK) {
        snow_grid_free(g);
        return rc;
    }
    *out = g;
    return SNOW_OK;
}
