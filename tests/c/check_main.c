/* Shared main and helpers for the Check test executables: each test file
 * defines make_suite(); this runs it and returns non-zero on any failure. */
#include <stdlib.h>

#include "check_suite.h"

int main(void)
{
    SRunner *runner = srunner_create(make_suite());
    srunner_run_all(runner, CK_ENV);
    int failed = srunner_ntests_failed(runner);
    srunner_free(runner);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}

snow_grid *test_grid_new(int nx, int ny, int nz, double d)
{
    snow_grid_def def = snow_grid_def_default();
    def.nx = nx;
    def.ny = ny;
    def.nz = nz;
    def.voxel_size = d;
    snow_grid *g = NULL;
    ck_assert_msg(snow_grid_create(&def, &g) == SNOW_OK, "%s", snow_last_error());
    return g;
}

snow_grid *test_scene_new(const char *name, int size, int snow_depth)
{
    snow_scene_def def = snow_scene_def_default();
    def.name = name;
    def.size = size;
    def.snow_depth = snow_depth;
    snow_grid *g = NULL;
    ck_assert_msg(snow_scene_build(&def, &g) == SNOW_OK, "%s", snow_last_error());
    return g;
}
