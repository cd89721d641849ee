/* Each test_<name>.c defines make_suite(); check_main.c runs it. */
#ifndef SNOW_CHECK_SUITE_H
#define SNOW_CHECK_SUITE_H

#include <check.h>

Suite *make_suite(void);

/* A scratch path under the test's working folder. */
#define SNOW_TEST_PATH(name) ("scratch_" name)

#endif
