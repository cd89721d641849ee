/* The pinhole camera (SPEC section 7, "Camera and output"): checks, rays,
 * and the view presets that frame a scene's objects. */
#include <math.h>
#include <string.h>

#include "render_internal.h"

static const double DEG = 3.14159265358979323846 / 180.0;

static int is_opaque(uint8_t m) { return m == SNOW_OBJECT || m == SNOW_GROUND; }

static void normalize(double v[3])
{
    double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int k = 0; k < 3; ++k) v[k] /= l;
}

static void cross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

snow_status render_view_setup(const snow_render_ctx *c, const snow_render_camera *cam, render_view *v)
{
    SNOW_FORWARD(snow_render_camera_def_validate(cam));
    double f[3];
    for (int k = 0; k < 3; ++k) f[k] = cam->look_at[k] - cam->position[k];
    double dist = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    SNOW_RETURN_IF(!(dist > 1e-9 * c->voxel_size), SNOW_ERR_ARGUMENT,
                   "render: camera look_at (%g, %g, %g) m must differ from its position", cam->look_at[0],
                   cam->look_at[1], cam->look_at[2]);
    for (int k = 0; k < 3; ++k) v->origin[k] = (cam->position[k] - c->origin[k]) / c->voxel_size;
    const int n[3] = {c->nx, c->ny, c->nz};
    int inside = 1, cell[3];
    for (int k = 0; k < 3; ++k) {
        cell[k] = (int)floor(v->origin[k]);
        if (!(v->origin[k] >= 0.0 && v->origin[k] < n[k])) inside = 0;
    }
    if (inside) {
        uint8_t m = c->material[render_index(c, cell[0], cell[1], cell[2])];
        SNOW_RETURN_IF(is_opaque(m), SNOW_ERR_ARGUMENT,
                       "render: camera position (%g, %g, %g) m is inside %s voxel [z=%d, y=%d, x=%d]; "
                       "place the camera in air or snow",
                       cam->position[0], cam->position[1], cam->position[2],
                       m == SNOW_OBJECT ? "an OBJECT" : "a GROUND", cell[2], cell[1], cell[0]);
    }
    normalize(f);
    /* Up is +z; looking straight up or down, north (+y) is up in the picture. */
    double world_up[3] = {0.0, 0.0, 1.0};
    if (fabs(f[2]) > 1.0 - 1e-12) {
        world_up[1] = 1.0;
        world_up[2] = 0.0;
    }
    cross(f, world_up, v->right);
    normalize(v->right);
    cross(v->right, f, v->up);
    memcpy(v->forward, f, sizeof f);
    v->tan_half = tan(0.5 * cam->fov * DEG);
    v->width = cam->width;
    v->height = cam->height;
    return SNOW_OK;
}

void render_view_ray(const render_view *v, int px, int py, double sx, double sy, double dir[3])
{
    double aspect = (double)v->width / (double)v->height;
    double x = (2.0 * (px + sx) / v->width - 1.0) * v->tan_half * aspect;
    double y = (1.0 - 2.0 * (py + sy) / v->height) * v->tan_half;
    for (int k = 0; k < 3; ++k) dir[k] = v->forward[k] + x * v->right[k] + y * v->up[k];
    normalize(dir);
}

/* The box to frame: the objects, widened by a fifth of their size each way
 * so caps that overhang stay in the picture, up to the highest snow or
 * object voxel above that footprint; the whole grid if there is no object. */
static void frame_box(const snow_grid *grid, double lo[3], double hi[3])
{
    int nx, ny, nz;
    snow_grid_shape(grid, &nx, &ny, &nz);
    const uint8_t *m = snow_grid_material_const(grid);
    int b0[3] = {nx, ny, nz}, b1[3] = {-1, -1, -1};
    for (int z = 0; z < nz; ++z)
        for (int y = 0; y < ny; ++y)
            for (int x = 0; x < nx; ++x) {
                if (m[((size_t)z * ny + y) * nx + x] != SNOW_OBJECT) continue;
                const int v[3] = {x, y, z};
                for (int a = 0; a < 3; ++a) {
                    if (v[a] < b0[a]) b0[a] = v[a];
                    if (v[a] > b1[a]) b1[a] = v[a];
                }
            }
    if (b1[0] < 0) {
        lo[0] = lo[1] = lo[2] = 0.0;
        hi[0] = nx;
        hi[1] = ny;
        hi[2] = nz;
        return;
    }
    const int n[3] = {nx, ny, nz};
    for (int a = 0; a < 2; ++a) {
        int grow = (b1[a] - b0[a] + 1) / 5 + 1;
        b0[a] = b0[a] - grow < 0 ? 0 : b0[a] - grow;
        b1[a] = b1[a] + grow >= n[a] ? n[a] - 1 : b1[a] + grow;
    }
    int top = b1[2];
    for (int z = b1[2] + 1; z < nz; ++z)
        for (int y = b0[1]; y <= b1[1]; ++y)
            for (int x = b0[0]; x <= b1[0]; ++x)
                if (m[((size_t)z * ny + y) * nx + x] != SNOW_AIR) top = z;
    int grow_z = (top - b0[2] + 1) / 20 + 1;
    lo[0] = b0[0];
    lo[1] = b0[1];
    lo[2] = b0[2] - grow_z < 0 ? 0 : b0[2] - grow_z;
    hi[0] = b1[0] + 1;
    hi[1] = b1[1] + 1;
    hi[2] = top + 1;
}

snow_status snow_render_view(const snow_grid *grid, snow_render_view_kind view, snow_render_def *def)
{
    SNOW_RETURN_IF(grid == NULL, SNOW_ERR_ARGUMENT, "snow_render_view: grid is NULL");
    SNOW_CHECK_DEF(def, "snow_render_def");
    SNOW_RETURN_IF(view != SNOW_RENDER_VIEW_FRONT && view != SNOW_RENDER_VIEW_ISO && view != SNOW_RENDER_VIEW_TOP,
                   SNOW_ERR_ARGUMENT, "render: view %d is not one of front (0), iso (1), top (2)", (int)view);
    SNOW_FORWARD(snow_render_camera_def_validate(&def->camera)); /* the fov frames the objects */
    double lo[3], hi[3], origin[3];
    frame_box(grid, lo, hi);
    snow_grid_origin(grid, origin);
    const double d = snow_grid_voxel_size(grid);
    double centre[3], radius = 0.0;
    for (int a = 0; a < 3; ++a) {
        centre[a] = origin[a] + d * 0.5 * (lo[a] + hi[a]);
        double h = 0.5 * d * (hi[a] - lo[a]);
        radius += h * h;
    }
    radius = sqrt(radius);
    /* Where the camera stands as seen from the centre: a compass bearing
     * and an elevation. */
    double azimuth = 180.0, elevation = 12.0;
    if (view == SNOW_RENDER_VIEW_ISO) {
        azimuth = 225.0;
        elevation = 30.0;
    } else if (view == SNOW_RENDER_VIEW_TOP) {
        elevation = 90.0;
    }
    double dir[3] = {sin(azimuth * DEG) * cos(elevation * DEG), cos(azimuth * DEG) * cos(elevation * DEG),
                     sin(elevation * DEG)};
    if (view == SNOW_RENDER_VIEW_TOP) dir[0] = dir[1] = 0.0, dir[2] = 1.0;
    /* The bounding sphere fills the vertical field of view. */
    double distance = radius / sin(0.5 * def->camera.fov * DEG);
    for (int a = 0; a < 3; ++a) {
        def->camera.look_at[a] = centre[a];
        def->camera.position[a] = centre[a] + distance * dir[a];
    }
    return SNOW_OK;
}
