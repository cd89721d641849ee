/* Shared main for the Check test executables: each test file defines
 * make_suite(); this runs it and returns non-zero on any failure. */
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
