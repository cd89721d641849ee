/* snowtool accumulate IN.h5 OUT.h5 [--tc C] [--tg C] [--particles N] ...
 * Drops virtual snow particles on a scene (SPEC section 4), on top of the
 * snow it already holds, and writes the result. */
#include <stdio.h>

#include "cli.h"
#include "commands.h"

int cmd_accumulate(int argc, char **argv)
{
    snow_accumulate_def def = snow_accumulate_def_default();
    int particles = (int)def.particles;
    uint64_t seed = def.seed;
    const cli_flag flags[] = {
        {"--tc", CLI_DOUBLE, &def.tc, SNOW_ACCUMULATE_TEMP_MIN, SNOW_ACCUMULATE_TEMP_MAX, "C",
         "cloud temperature Tc (sets the migration limit D, eq. 4)"},
        {"--tg", CLI_DOUBLE, &def.tg, SNOW_ACCUMULATE_TEMP_MIN, SNOW_ACCUMULATE_TEMP_MAX, "C",
         "ground air temperature Tg (sets the adhesion time A, eq. 6)"},
        {"--particles", CLI_INT, &particles, 0, 2147483647, "N", "particles to drop (one per time step)"},
        {"--wind", CLI_VEC3, def.wind, -SNOW_ACCUMULATE_WIND_MAX, SNOW_ACCUMULATE_WIND_MAX, "WX,WY,WZ",
         "wind (east, north, up) in units of the fall speed; WZ <= 0.9"},
        {"--seed", CLI_SEED, &seed, 0, 0, "S", "random seed"},
        {"--reference", CLI_SWITCH, &def.reference, 0, 0, NULL, "run the plain algorithm (same result, slower)"},
        {"--ts", CLI_DOUBLE, &def.ts, SNOW_ACCUMULATE_TEMP_MIN, SNOW_ACCUMULATE_TEMP_MAX, "C",
         "Ts, highest crystal-forming temperature (eq. 4)"},
        {"--td", CLI_DOUBLE, &def.td, SNOW_ACCUMULATE_TEMP_MIN, SNOW_ACCUMULATE_TEMP_MAX, "C",
         "Td, highest temperature snow reaches the ground unmelted (eq. 6)"},
        {"--alpha", CLI_DOUBLE, &def.alpha, -10, 10, "A", "alpha of eq. 4, per degree C"},
        {"--beta", CLI_DOUBLE, &def.beta, -10, 10, "B", "beta of eq. 6, per degree C"},
        {"--ka", CLI_DOUBLE, &def.ka, 1, SNOW_ACCUMULATE_K_MAX, "VOXELS", "Ka, the object's characteristic length (eq. 4)"},
        {"--kb", CLI_DOUBLE, &def.kb, 0, SNOW_ACCUMULATE_K_MAX, "VOXELS", "Kb of eq. 6; 0 = the grid's nx"},
        {"--slide-threshold", CLI_DOUBLE, &def.slide_threshold, 0, 10, "G",
         "migration stops at a force <= this, units of |g|"},
        {"--catch-factor", CLI_DOUBLE, &def.catch_factor, 1, SNOW_ACCUMULATE_CATCH_MAX, "F",
         "a moving particle is caught only by snow older than F * A (1 = the thesis's single A)"},
        {"--shelter", CLI_INT, &def.shelter_length, 0, SNOW_ACCUMULATE_SHELTER_MAX, "VOXELS",
         "lee eddy: no wind on a particle with a solid at or above it this close upwind (0 = off)"},
        {"--landing-fall", CLI_INT, &def.landing_fall, 0, SNOW_ACCUMULATE_K_MAX, "VOXELS",
         "a fall this long below the last landing is a new landing: moves restart (0 = off)"},
    };
    const cli_command cmd = {"accumulate", "IN.h5 OUT.h5 [flags]",
                             "Drops virtual snow particles (thesis ch. 3) on a scene, on top of its snow.",
                             2, 2, flags, (int)(sizeof flags / sizeof flags[0]), 0};
    cli_common common;
    int rc = cli_parse(&cmd, argc, argv, &common);
    if (rc != EXIT_OK || common.help) return rc;
    if (def.wind[2] > 0.9) {
        fprintf(stderr, "snowtool accumulate: --wind up component %g must be <= 0.9 (particles must descend)\n",
                def.wind[2]);
        return EXIT_USAGE;
    }
    const char *input = common.positional[0], *output = common.positional[1];
    rc = cli_check_output("accumulate", output);
    if (rc != EXIT_OK) return rc;
    cli_apply_threads(&common);
    def.particles = particles;
    def.seed = seed;

    snow_grid *grid = NULL;
    rc = cli_load("accumulate", input, &grid);
    if (rc != EXIT_OK) return rc;
    cli_progress progress;
    cli_progress_init(&progress, &common);
    def.progress = cli_progress_hook(&progress);
    snow_accumulate_result result;
    snow_status st = snow_accumulate(grid, &def, &result);
    cli_progress_done(&progress);
    if (st != SNOW_OK) {
        rc = cli_report("accumulate", st);
        snow_grid_free(grid);
        return rc;
    }
    st = snow_grid_save(grid, output);
    if (st != SNOW_OK) {
        fprintf(stderr, "snowtool accumulate: %s\n", snow_last_error());
        snow_grid_free(grid);
        return EXIT_RUNTIME;
    }
    if (!common.quiet)
        printf("%s: %lld particles deposited, %lld lost (D = %.3g moves, A = %.6g steps), step %lld\n", output,
               (long long)result.deposited, (long long)result.lost, result.migration_limit, result.adhesion_time,
               (long long)result.last_step);
    snow_grid_free(grid);
    return EXIT_OK;
}
