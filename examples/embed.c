/* Embedding libsnow in a C program: build a scene from primitives through
 * the public API, lay snow on it, and save it as a libsnow scene file.
 *
 *   cc embed.c $(pkg-config --cflags --libs libsnow) -o embed
 *   ./embed out.h5
 */
#include <stdio.h>

#include <snow/snow.h>

static int fail(const char *what, snow_status rc)
{
    fprintf(stderr, "embed: %s failed (%s): %s\n", what, snow_status_name(rc), snow_last_error());
    return 1;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: embed OUT.h5\n");
        return 2;
    }
    snow_grid_def def = snow_grid_def_default();
    def.nx = 48;
    def.ny = 32;
    def.nz = 40;
    def.voxel_size = 0.02; /* the grid is 0.96 x 0.64 x 0.80 m */

    snow_grid *grid = NULL;
    snow_status rc = snow_grid_create(&def, &grid);
    if (rc != SNOW_OK) return fail("snow_grid_create", rc);

    const double ground_lo[3] = {0.0, 0.0, 0.0}, ground_hi[3] = {0.96, 0.64, 0.06};
    const double stump[3] = {0.30, 0.32, 0.06};
    const double ball[3] = {0.70, 0.32, 0.20};
    if ((rc = snow_grid_fill_box(grid, ground_lo, ground_hi, SNOW_GROUND)) != SNOW_OK ||
        (rc = snow_grid_fill_frustum(grid, stump, 0.12, 0.10, 0.30, SNOW_OBJECT)) != SNOW_OK ||
        (rc = snow_grid_fill_sphere(grid, ball, 0.12, SNOW_OBJECT)) != SNOW_OK ||
        (rc = snow_grid_lay_snow(grid, 3)) != SNOW_OK) {
        snow_grid_free(grid);
        return fail("building the scene", rc);
    }

    snow_history_entry *entry = NULL;
    if ((rc = snow_grid_history_append(grid, "embed_example", &entry)) != SNOW_OK ||
        (rc = snow_history_set_int(entry, "snow_depth", 3)) != SNOW_OK ||
        (rc = snow_grid_save(grid, argv[1])) != SNOW_OK) {
        snow_grid_free(grid);
        return fail("saving", rc);
    }

    int64_t counts[SNOW_MATERIAL_COUNT];
    snow_grid_count_materials(grid, counts);
    printf("%s: %lld object, %lld ground, %lld snow voxels\n", argv[1], (long long)counts[SNOW_OBJECT],
           (long long)counts[SNOW_GROUND], (long long)counts[SNOW_SNOW]);
    snow_grid_free(grid);
    return 0;
}
