/* Solid primitives painted into a grid, and the initial snow layer. */
#include <math.h>
#include <string.h>

#include "internal.h"

static snow_status check_material(uint8_t material)
{
    SNOW_RETURN_IF(material >= SNOW_MATERIAL_COUNT, SNOW_ERR_ARGUMENT,
                   "material %u is not a material code (allowed 0..3)", (unsigned)material);
    return SNOW_OK;
}

static snow_status check_finite(const double *v, int n, const char *what)
{
    for (int i = 0; i < n; ++i)
        SNOW_RETURN_IF(!snow_is_finite(v[i]), SNOW_ERR_ARGUMENT, "%s is not finite", what);
    return SNOW_OK;
}

/* Index range [lo, hi) of voxels whose centres may lie in [a, b] along an axis. */
static void axis_range(const snow_grid *g, int axis, double a, double b, int n, int *lo, int *hi)
{
    double d = g->voxel_size;
    double first = ceil((a - g->origin[axis]) / d - 0.5);
    double last = floor((b - g->origin[axis]) / d - 0.5);
    *lo = first < 0 ? 0 : first > n ? n : (int)first;
    *hi = last < 0 ? 0 : last + 1 > n ? n : (int)last + 1;
}

static double centre(const snow_grid *g, int axis, int i)
{
    return g->origin[axis] + g->voxel_size * (i + 0.5);
}

snow_status snow_grid_fill_box(snow_grid *g, const double lo[3], const double hi[3], uint8_t material)
{
    SNOW_FORWARD(check_material(material));
    SNOW_FORWARD(check_finite(lo, 3, "box lower corner"));
    SNOW_FORWARD(check_finite(hi, 3, "box upper corner"));
    int x0, x1, y0, y1, z0, z1;
    axis_range(g, 0, lo[0], hi[0], g->nx, &x0, &x1);
    axis_range(g, 1, lo[1], hi[1], g->ny, &y0, &y1);
    axis_range(g, 2, lo[2], hi[2], g->nz, &z0, &z1);
    for (int z = z0; z < z1; ++z)
        for (int y = y0; y < y1; ++y)
            if (x1 > x0) memset(g->material + snow_index(g, x0, y, z), material, (size_t)(x1 - x0));
    return SNOW_OK;
}

snow_status snow_grid_fill_frustum(snow_grid *g, const double base[3], double r_bottom, double r_top,
                                   double height, uint8_t material)
{
    SNOW_FORWARD(check_material(material));
    SNOW_FORWARD(check_finite(base, 3, "frustum base"));
    const double dims[3] = {r_bottom, r_top, height};
    SNOW_FORWARD(check_finite(dims, 3, "frustum radius or height"));
    SNOW_RETURN_IF(r_bottom < 0 || r_top < 0 || height < 0, SNOW_ERR_ARGUMENT,
                   "frustum radii (%g, %g) and height %g must be >= 0", r_bottom, r_top, height);
    double r_max = r_bottom > r_top ? r_bottom : r_top;
    int x0, x1, y0, y1, z0, z1;
    axis_range(g, 0, base[0] - r_max, base[0] + r_max, g->nx, &x0, &x1);
    axis_range(g, 1, base[1] - r_max, base[1] + r_max, g->ny, &y0, &y1);
    axis_range(g, 2, base[2], base[2] + height, g->nz, &z0, &z1);
    for (int z = z0; z < z1; ++z) {
        double t = height > 0 ? (centre(g, 2, z) - base[2]) / height : 0.0;
        double r = r_bottom + (r_top - r_bottom) * t;
        for (int y = y0; y < y1; ++y) {
            double dy = centre(g, 1, y) - base[1];
            for (int x = x0; x < x1; ++x) {
                double dx = centre(g, 0, x) - base[0];
                if (dx * dx + dy * dy <= r * r) g->material[snow_index(g, x, y, z)] = material;
            }
        }
    }
    return SNOW_OK;
}

snow_status snow_grid_fill_sphere(snow_grid *g, const double c[3], double radius, uint8_t material)
{
    SNOW_FORWARD(check_material(material));
    SNOW_FORWARD(check_finite(c, 3, "sphere centre"));
    SNOW_RETURN_IF(!(radius >= 0) || !snow_is_finite(radius), SNOW_ERR_ARGUMENT,
                   "sphere radius %g must be finite and >= 0", radius);
    int x0, x1, y0, y1, z0, z1;
    axis_range(g, 0, c[0] - radius, c[0] + radius, g->nx, &x0, &x1);
    axis_range(g, 1, c[1] - radius, c[1] + radius, g->ny, &y0, &y1);
    axis_range(g, 2, c[2] - radius, c[2] + radius, g->nz, &z0, &z1);
    for (int z = z0; z < z1; ++z) {
        double dz = centre(g, 2, z) - c[2];
        for (int y = y0; y < y1; ++y) {
            double dy = centre(g, 1, y) - c[1];
            for (int x = x0; x < x1; ++x) {
                double dx = centre(g, 0, x) - c[0];
                if (dx * dx + dy * dy + dz * dz <= radius * radius)
                    g->material[snow_index(g, x, y, z)] = material;
            }
        }
    }
    return SNOW_OK;
}

/* Height (z index) of the topmost solid non-snow voxel of column (x, y), or -1. */
static int column_top(const snow_grid *g, int x, int y)
{
    for (int z = g->nz - 1; z >= 0; --z) {
        uint8_t m = g->material[snow_index(g, x, y, z)];
        if (m == SNOW_OBJECT || m == SNOW_GROUND) return z;
        if (m == SNOW_SNOW) return -1; /* already snow-covered: nothing to add under it */
    }
    return -1;
}

snow_status snow_grid_lay_snow(snow_grid *g, int depth)
{
    SNOW_RETURN_IF(depth < 0 || depth >= g->nz, SNOW_ERR_ARGUMENT,
                   "snow depth %d voxels is outside the allowed range 0..%d (the grid is %d voxels high)",
                   depth, g->nz - 1, g->nz);
    if (depth == 0) return SNOW_OK;
    /* Check every column first so that a failure changes nothing. */
    for (int y = 0; y < g->ny; ++y)
        for (int x = 0; x < g->nx; ++x) {
            int top = column_top(g, x, y);
            SNOW_RETURN_IF(top >= 0 && top + depth >= g->nz, SNOW_ERR_ARGUMENT,
                           "snow depth %d voxels: the layer on the surface at (x=%d, y=%d, z=%d) would rise above the grid top (allowed here: 0..%d)",
                           depth, x, y, top, g->nz - 1 - top);
        }
    for (int y = 0; y < g->ny; ++y)
        for (int x = 0; x < g->nx; ++x) {
            int top = column_top(g, x, y);
            if (top < 0) continue;
            for (int z = top + 1; z <= top + depth; ++z) g->material[snow_index(g, x, y, z)] = SNOW_SNOW;
        }
    return SNOW_OK;
}
