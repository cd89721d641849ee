/* snowtool scene NAME [--size N] [--voxel-size M] [--snow-depth K] OUT.h5 (or -o OUT.h5) */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "commands.h"

int cmd_scene(int argc, char **argv)
{
    snow_scene_def def = snow_scene_def_default();
    const cli_flag flags[] = {
        {"--size", CLI_INT, &def.size, SNOW_SCENE_SIZE_MIN, SNOW_SCENE_SIZE_MAX, "N", "grid edge in voxels"},
        {"--voxel-size", CLI_DOUBLE, &def.voxel_size, 1e-6, 1e3, "M", "voxel edge in metres"},
        {"--snow-depth", CLI_INT, &def.snow_depth, 0, SNOW_SCENE_SIZE_MAX, "K",
         "voxels of snow on every upward surface open to the sky"},
    };
    const cli_command cmd = {"scene", "NAME [--size N] [--voxel-size M] [--snow-depth K] OUT.h5",
                             "Builds a built-in scene (ground, post, lantern, cylinder) and writes it.",
                             1, 2, flags, (int)(sizeof flags / sizeof flags[0]), 0};
    cli_common common;
    int rc = cli_parse(&cmd, argc, argv, &common);
    if (rc != EXIT_OK) return rc;
    if (common.help) {
        printf("\nscenes:\n");
        for (int i = 0; i < snow_scene_count(); ++i)
            printf("  %-10s %s\n", snow_scene_name(i), snow_scene_description(i));
        return EXIT_OK;
    }
    if (common.positional_count < 2) {
        fprintf(stderr, "snowtool scene: the output OUT.h5 is required (usage: snowtool scene %s)\n", cmd.usage);
        return EXIT_USAGE;
    }
    const char *output = common.positional[1];
    rc = cli_check_output("scene", output);
    if (rc != EXIT_OK) return rc;
    cli_apply_threads(&common);
    def.name = common.positional[0];

    double started = cli_now();
    snow_grid *grid = NULL;
    snow_status st = snow_scene_build(&def, &grid);
    if (st != SNOW_OK) return cli_report("scene", st);
    snow_history_entry *entry = snow_grid_history_entry_mut(grid, snow_grid_history_count(grid) - 1);
    snow_history_set_double(entry, "wall_time_s", cli_now() - started);
    st = snow_grid_save(grid, output);
    if (st != SNOW_OK) {
        fprintf(stderr, "snowtool scene: %s\n", snow_last_error());
        snow_grid_free(grid);
        return EXIT_RUNTIME;
    }
    if (!common.quiet) {
        int64_t counts[4];
        snow_grid_count_materials(grid, counts);
        printf("%s: %s %d^3, %lld object, %lld ground, %lld snow voxels\n", output, def.name, def.size,
               (long long)counts[SNOW_OBJECT], (long long)counts[SNOW_GROUND], (long long)counts[SNOW_SNOW]);
    }
    snow_grid_free(grid);
    return EXIT_OK;
}
