/* Each test_<name>.c defines make_suite(); check_main.c runs it. */
#ifndef SNOW_CHECK_SUITE_H
#define SNOW_CHECK_SUITE_H

#include <check.h>

Suite *make_suite(void);

#include "snow/snow.h"

/* A new all-AIR grid of nx*ny*nz voxels of edge d metres (asserts success). */
snow_grid *test_grid_new(int nx, int ny, int nz, double d);

/* A built-in scene (asserts success). */
snow_grid *test_scene_new(const char *name, int size, int snow_depth);

/* A scratch path under the test's working folder. */
#define SNOW_TEST_PATH(name) ("scratch_" name)

#endif
