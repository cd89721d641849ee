/* snowtool export IN.h5 OUT.{ply,obj,glb,stl,vdb,png,tif,xmf} [flags]
 * snowtool export IN_DIR OUT.xmf
 * The snow as a mesh, a volume or a height map for other 3D tools
 * (docs/export.md); the format comes from OUT's extension. An .xmf is an
 * XDMF sidecar for ParaView: of one scene file, or the temporal collection
 * of a folder of them (melt --states). */
#include <sys/stat.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "cli.h"
#include "cli_states.h"
#include "commands.h"

static int is_xmf(const char *path)
{
    size_t n = strlen(path);
    return n > 4 && strcasecmp(path + n - 4, ".xmf") == 0;
}

/* OUT.xmf: the sidecar of one scene file, or the temporal collection of
 * the .h5 files of a folder, sorted by their time. */
static int export_xdmf(const char *in, const char *out, int quiet)
{
    int rc = cli_check_output_for("export", out, in);
    if (rc != EXIT_OK) return rc;
    struct stat st;
    snow_status status;
    int count = 1;
    if (stat(in, &st) == 0 && S_ISDIR(st.st_mode)) {
        char **states = cli_list_states(in, &count);
        if (count == 0) {
            fprintf(stderr, "snowtool export: %s: no .h5 files in that folder\n", in);
            cli_free_states(states, count);
            return EXIT_BAD_INPUT;
        }
        status = snow_write_xdmf_series((const char *const *)states, count, out);
        cli_free_states(states, count);
    } else {
        snow_grid *grid = NULL;
        if ((rc = cli_load("export", in, &grid)) != EXIT_OK) return rc;
        status = snow_write_xdmf(grid, in, out);
        snow_grid_free(grid);
    }
    if (status != SNOW_OK) return cli_report("export", status);
    if (!quiet) printf("%s: XDMF of %d scene file%s\n", out, count, count == 1 ? "" : "s");
    return EXIT_OK;
}

int cmd_export(int argc, char **argv)
{
    snow_export_def def = snow_export_def_default();
    /* format comes from OUT's extension, threads is --threads. */
    const cli_params params = {snow_export_param_count, snow_export_param, &def, "", " format threads "};
    const cli_command cmd = {"export", "IN.h5 OUT.{ply,obj,glb,stl,vdb,png,tif,xmf} [flags]  |  IN_DIR OUT.xmf",
                             "Writes the snow as a mesh, an OpenVDB volume or a height map of snow depth; "
                             "OUT.xmf: an XDMF file for ParaView (of IN_DIR: the states as a time series).", 2, 2, NULL,
                             0, 0, &params, 1, NULL};
    cli_common common;
    int rc = cli_parse(&cmd, argc, argv, &common);
    if (rc != EXIT_OK || common.help) return rc;
    /* faces 0 or >= 4, and meshoptimizer for it: the def's own checks. */
    if (snow_export_def_validate(&def) != SNOW_OK) return cli_report("export", SNOW_ERR_ARGUMENT);
    const char *in = common.positional[0], *out = common.positional[1];
    if (is_xmf(out)) {
        /* The mesh and height map rows must keep their defaults. */
        snow_export_def plain = snow_export_def_default();
        if (def.objects != plain.objects || def.faces != plain.faces || def.attributes != plain.attributes ||
            def.up != plain.up || def.metres_per_unit != plain.metres_per_unit || def.smoothing != plain.smoothing) {
            fprintf(stderr, "snowtool export: '%s': an XDMF file takes none of the mesh and height map flags\n", out);
            return EXIT_USAGE;
        }
        return export_xdmf(in, out, common.quiet);
    }
    snow_export_format format = snow_export_format_of(out);
    if (format == SNOW_EXPORT_AUTO) {
        fprintf(stderr, "snowtool export: cannot tell the format of '%s': the extension must be one of "
                        ".ply .obj .glb .stl .vdb .png .tif .tiff .xmf\n", out);
        return EXIT_USAGE;
    }
    if (format == SNOW_EXPORT_VDB && !snow_export_has_vdb()) {
        fprintf(stderr, "snowtool export: '%s': %s\n", out, snow_last_error());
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
