/* snowtool export IN.h5 OUT.{ply,obj,glb,stl,vdb,png,tif} [flags]
 * The snow as a mesh, a volume or a height map for other 3D tools
 * (docs/export.md); the format comes from OUT's extension. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "commands.h"

int cmd_export(int argc, char **argv)
{
    snow_export_def def = snow_export_def_default();
    /* format comes from OUT's extension, threads is --threads. */
    const cli_params params = {snow_export_param_count, snow_export_param, &def, "", " format threads "};
    const cli_command cmd = {"export", "IN.h5 OUT.{ply,obj,glb,stl,vdb,png,tif} [flags]",
                             "Writes the snow as a mesh, an OpenVDB volume or a height map of snow depth.", 2, 2, NULL,
                             0, 0, &params, 1, NULL};
    cli_common common;
    int rc = cli_parse(&cmd, argc, argv, &common);
    if (rc != EXIT_OK || common.help) return rc;
    /* faces 0 or >= 4, and meshoptimizer for it: the def's own checks. */
    if (snow_export_def_validate(&def) != SNOW_OK) return cli_report("export", SNOW_ERR_ARGUMENT);
    const char *in = common.positional[0], *out = common.positional[1];
    snow_export_format format = snow_export_format_of(out);
    if (format == SNOW_EXPORT_AUTO) {
        fprintf(stderr, "snowtool export: cannot tell the format of '%s': the extension must be one of "
                        ".ply .obj .glb .stl .vdb .png .tif .tiff\n", out);
        return EXIT_USAGE;
    }
    if (format == SNOW_EXPORT_VDB && !snow_export_has_vdb()) {
        fprintf(stderr, "snowtool export: '%s': this libsnow was built without OpenVDB\n", out);
        return EXIT_USAGE;
    }
    int mesh = format <= SNOW_EXPORT_STL;
    if (!mesh && (def.objects || def.faces)) {
        fprintf(stderr, "snowtool export: --objects and --faces are for meshes (.ply .obj .glb .stl), not '%s'\n",
                out);
        return EXIT_USAGE;
    }
    def.threads = common.threads;
    cli_apply_threads(&common);
    rc = cli_check_output_for("export", out, in);
    if (rc != EXIT_OK) return rc;
    snow_grid *grid = NULL;
    rc = cli_load("export", in, &grid);
    if (rc != EXIT_OK) return rc;
    double started = cli_now(), unit = 0.0;
    snow_status st = snow_export(grid, out, &def, &unit);
    snow_grid_free(grid);
    if (st != SNOW_OK) return cli_report("export", st);
    if (!common.quiet) {
        printf("%s: written in %.2f s", out, cli_now() - started);
        if (format == SNOW_EXPORT_HEIGHT_PNG) printf(", snow depth = value * %.9g m", unit);
        if (format == SNOW_EXPORT_HEIGHT_TIFF) printf(", snow depth in metres");
        printf("\n");
    }
    return EXIT_OK;
}
