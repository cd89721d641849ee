/* The built-in scenes (data/scenes.inc) at any grid size. */
#include <math.h>
#include <string.h>

#include "mesh_internal.h"
#include "param_internal.h"

enum shape { BOX, FRUSTUM, SPHERE };
enum part_use { VOXELS_ONLY = 1, SURFACE_ONLY = 2 };

typedef struct part {
    const char *scene;
    enum shape shape;
    uint8_t material;
    double p[8];
} part;

static const part parts[] = {
#define PART(scene, shape, material, a, b, c, d, e, f, g, h) {scene, shape, material, {a, b, c, d, e, f, g, h}},
#include "scenes.inc"
#undef PART
};

static const struct {
    const char *name;
    const char *description;
} scenes[] = {
    {"ground", "flat ground"},
    {"post", "a square post (0.3 of the grid wide, top at half height) on flat ground"},
    {"lantern", "a Japanese stone lantern (base, shaft, fire box, wide roof, finial) on flat ground"},
    {"cylinder", "an upright cylinder (radius 0.1 of the grid) on flat ground"},
};

enum { SCENE_COUNT = sizeof scenes / sizeof scenes[0] };

/* Thickness of the ground slab as a fraction of the grid edge. */
static const double GROUND_FRACTION = 0.04;

int snow_scene_count(void) { return SCENE_COUNT; }

const char *snow_scene_name(int index)
{
    return index >= 0 && index < SCENE_COUNT ? scenes[index].name : NULL;
}

const char *snow_scene_description(int index)
{
    return index >= 0 && index < SCENE_COUNT ? scenes[index].description : NULL;
}

#define SNOW_PARAM_STRUCT snow_scene_def
static const snow_param_info scene_params[] = {SNOW_SCENE_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(scene, scene_params)
#undef SNOW_PARAM_STRUCT

snow_scene_def snow_scene_def_default(void)
{
    snow_scene_def def;
    memset(&def, 0, sizeof def);
    snow_param_table_defaults(scene_params, snow_scene_param_count(), &def);
    def.cookie = SNOW_COOKIE;
    return def;
}

static int scene_index(const char *name)
{
    for (int i = 0; i < SCENE_COUNT; ++i)
        if (strcmp(scenes[i].name, name) == 0) return i;
    return -1;
}

snow_status snow_scene_def_validate(const snow_scene_def *def)
{
    SNOW_CHECK_DEF(def, "snow_scene_def");
    SNOW_RETURN_IF(def->name == NULL, SNOW_ERR_ARGUMENT, "scene name is NULL");
    SNOW_RETURN_IF(scene_index(def->name) < 0, SNOW_ERR_ARGUMENT,
                   "unknown scene '%s' (built-in scenes: ground, post, lantern, cylinder)", def->name);
    SNOW_FORWARD(snow_param_table_check(scene_params, snow_scene_param_count(), def, "scene"));
    SNOW_RETURN_IF(def->snow_depth >= def->size, SNOW_ERR_ARGUMENT,
                   "scene snow_depth = %d voxels is outside the allowed range 0..%d (the grid is %d voxels high)",
                   def->snow_depth, def->size - 1, def->size);
    return SNOW_OK;
}

static snow_status paint(snow_grid *g, const part *pt, double edge, double ground_top)
{
    const double *p = pt->p;
    if (p[7] == SURFACE_ONLY) return SNOW_OK;
    if (pt->shape == BOX) {
        const double lo[3] = {p[0] * edge, p[1] * edge, ground_top + p[2] * edge};
        const double hi[3] = {p[3] * edge, p[4] * edge, ground_top + p[5] * edge};
        return snow_grid_fill_box(g, lo, hi, pt->material);
    }
    const double at[3] = {p[0] * edge, p[1] * edge, ground_top + p[2] * edge};
    if (pt->shape == FRUSTUM)
        return snow_grid_fill_frustum(g, at, p[3] * edge, p[4] * edge, p[5] * edge, pt->material);
    return snow_grid_fill_sphere(g, at, p[3] * edge, pt->material);
}

/* The part's surface, in the same metres as paint() uses. */
static void tessellate(snow_tris *s, const part *pt, double edge, double ground_top, double voxel)
{
    const double *p = pt->p;
    if (p[7] == VOXELS_ONLY || pt->material == SNOW_AIR) return;
    snow_tris_part(s, pt->material);
    if (pt->shape == BOX) {
        const double lo[3] = {p[0] * edge, p[1] * edge, ground_top + p[2] * edge};
        const double hi[3] = {p[3] * edge, p[4] * edge, ground_top + p[5] * edge};
        snow_tess_box(s, lo, hi);
        return;
    }
    const double at[3] = {p[0] * edge, p[1] * edge, ground_top + p[2] * edge};
    double r = (p[3] > p[4] || pt->shape == SPHERE ? p[3] : p[4]) * edge;
    int segments = snow_tess_segments(r / voxel);
    if (pt->shape == FRUSTUM) snow_tess_frustum(s, at, p[3] * edge, p[4] * edge, p[5] * edge, segments);
    else snow_tess_sphere(s, at, p[3] * edge, segments);
}

/* The ground slab and every part as triangles in the grid's surface arrays. */
static snow_status write_surface(snow_grid *g, const char *name, double edge, double ground_top)
{
    snow_tris s;
    memset(&s, 0, sizeof s);
    const double lo[3] = {0, 0, 0}, hi[3] = {edge, edge, ground_top};
    snow_tris_part(&s, SNOW_GROUND);
    snow_tess_box(&s, lo, hi);
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; ++i)
        if (strcmp(parts[i].scene, name) == 0) tessellate(&s, &parts[i], edge, ground_top, g->voxel_size);
    snow_status rc = snow_tris_status(&s);
    if (rc == SNOW_OK) {
        snow_surface_view v = snow_tris_view(&s);
        rc = snow_surface_set(g, &v);
    }
    snow_tris_free(&s);
    return rc;
}

snow_status snow_scene_build(const snow_scene_def *def, snow_grid **out)
{
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "snow_scene_build: out is NULL");
    *out = NULL;
    SNOW_FORWARD(snow_scene_def_validate(def));

    snow_grid_def gd = snow_grid_def_default();
    gd.nx = gd.ny = gd.nz = def->size;
    gd.voxel_size = def->voxel_size;
    snow_grid *g;
    SNOW_FORWARD(snow_grid_create(&gd, &g));

    double edge = def->size * def->voxel_size;
    int ground_voxels = (int)lround(GROUND_FRACTION * def->size);
    if (ground_voxels < 1) ground_voxels = 1;
    double ground_top = ground_voxels * def->voxel_size;
    const double lo[3] = {0, 0, 0}, hi[3] = {edge, edge, ground_top};
    snow_status rc = snow_grid_fill_box(g, lo, hi, SNOW_GROUND);
    for (size_t i = 0; rc == SNOW_OK && i < sizeof parts / sizeof parts[0]; ++i)
        if (strcmp(parts[i].scene, def->name) == 0) rc = paint(g, &parts[i], edge, ground_top);
    if (rc == SNOW_OK) rc = write_surface(g, def->name, edge, ground_top);
    if (rc == SNOW_OK) rc = snow_grid_lay_snow(g, def->snow_depth);
    snow_history_entry *h = NULL;
    if (rc == SNOW_OK) rc = snow_grid_history_append(g, "scene", &h);
    if (rc == SNOW_OK) rc = snow_param_table_record(scene_params, snow_scene_param_count(), def, h);
    if (rc != SNOW_OK) {
        snow_grid_free(g);
        return rc;
    }
    *out = g;
    return SNOW_OK;
}
