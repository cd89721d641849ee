/* snowtool accumulate IN.h5 OUT.h5 [--tc C] [--tg C] [--particles N] ...
 * Drops virtual snow particles on a scene (SPEC section 4), on top of the
 * snow it already holds, and writes the result. */
#include <stdio.h>

#include "cli.h"
#include "commands.h"

/* Drops the particles and writes OUT.h5; the summary line unless quiet. */
static int run_and_save(snow_grid *grid, snow_accumulate_def *def, const cli_common *common, const char *output)
{
    cli_progress progress;
    cli_progress_init(&progress, common);
    def->progress = cli_progress_hook(&progress);
    snow_accumulate_result result;
    snow_status st = snow_accumulate(grid, def, &result);
    cli_progress_done(&progress);
    if (st != SNOW_OK) return cli_report("accumulate", st);
    if (snow_grid_save(grid, output) != SNOW_OK) {
        fprintf(stderr, "snowtool accumulate: %s\n", snow_last_error());
        return EXIT_RUNTIME;
    }
    if (!common->quiet)
        printf("%s: %lld particles deposited, %lld lost (D = %.3g moves, A = %.6g steps), step %lld\n", output,
               (long long)result.deposited, (long long)result.lost, result.migration_limit, result.adhesion_time,
               (long long)result.last_step);
    return EXIT_OK;
}

int cmd_accumulate(int argc, char **argv)
{
    snow_accumulate_def def = snow_accumulate_def_default();
    const cli_params params = {snow_accumulate_param_count, snow_accumulate_param, &def, "", NULL};
    const cli_command cmd = {"accumulate", "IN.h5 OUT.h5 [flags]",
                             "Drops virtual snow particles (thesis ch. 3) on a scene, on top of its snow.",
                             2, 2, NULL, 0, 0, &params, 1, NULL};
    cli_common common;
    int rc = cli_parse(&cmd, argc, argv, &common);
    if (rc != EXIT_OK || common.help) return rc;
    if (snow_accumulate_def_validate(&def) != SNOW_OK) return cli_report("accumulate", SNOW_ERR_ARGUMENT);
    const char *input = common.positional[0], *output = common.positional[1];
    if ((rc = cli_check_output_for("accumulate", output, input)) != EXIT_OK) return rc;
    cli_apply_threads(&common);
    snow_grid *grid = NULL;
    if ((rc = cli_load("accumulate", input, &grid)) != EXIT_OK) return rc;
    rc = run_and_save(grid, &def, &common, output);
    snow_grid_free(grid);
    return rc;
}
