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
    const char *up = "default";
    int objects = 0, no_attributes = 0;
    double faces = 0;
    const cli_flag flags[] = {
        {"--faces", CLI_DOUBLE, &faces, 0, SNOW_EXPORT_FACES_MAX, "N",
         "decimate the snow mesh to at most N triangles (0 = keep all; meshoptimizer)"},
        {"--objects", CLI_SWITCH, &objects, 0, 0, NULL,
         "also write the object surfaces (the scene's surface mesh, else the objects' voxels' level set)"},
        {"--up", CLI_STRING, &up, 0, 0, "AXIS",
         "up axis of the written coordinates: z or y (default: y for .glb and .obj, z otherwise)"},
        {"--smoothing", CLI_DOUBLE, &def.smoothing, 0, 3, "VOXELS", "blur of the snow occupancy, sigma (the renderer's)"},
        {"--no-attributes", CLI_SWITCH, &no_attributes, 0, 0, NULL,
         "no per-vertex temperature and deposit age (.ply, .glb)"},
        {"--metres-per-unit", CLI_DOUBLE, &def.metres_per_unit, 0, 1000, "M",
         "16-bit PNG height map: depth of one unit, m (0 = the deepest snow is 65535)"},
    };
    const cli_command cmd = {"export", "IN.h5 OUT.{ply,obj,glb,stl,vdb,png,tif,xmf} [flags]  |  IN_DIR OUT.xmf",
                             "Writes the snow as a mesh, an OpenVDB volume or a height map of snow depth; "
                             "OUT.xmf: an XDMF file for ParaView (of IN_DIR: the states as a time series).", 2, 2, flags,
                             (int)(sizeof flags / sizeof flags[0]), 0};
    cli_common common;
    int rc = cli_parse(&cmd, argc, argv, &common);
    if (rc != EXIT_OK || common.help) return rc;
    const char *in = common.positional[0], *out = common.positional[1];
    if (faces != (double)(int64_t)faces || (faces != 0 && faces < 4)) {
        fprintf(stderr, "snowtool export: --faces %g must be a whole number, 0 or 4..%d\n", faces,
                (int)SNOW_EXPORT_FACES_MAX);
        return EXIT_USAGE;
    }
    def.faces = (int64_t)faces;
    if (strcmp(up, "z") == 0) def.up = SNOW_UP_Z;
    else if (strcmp(up, "y") == 0) def.up = SNOW_UP_Y;
    else if (strcmp(up, "default") != 0) {
        fprintf(stderr, "snowtool export: --up '%s' is not one of z, y\n", up);
        return EXIT_USAGE;
    }
    if (is_xmf(out)) {
        if (objects || def.faces || no_attributes || def.up != SNOW_UP_DEFAULT || def.metres_per_unit != 0 ||
            def.smoothing != snow_export_def_default().smoothing) {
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
        fprintf(stderr, "snowtool export: '%s': this libsnow was built without OpenVDB\n", out);
        return EXIT_USAGE;
    }
    if (def.faces && !snow_export_has_decimation()) {
        fprintf(stderr, "snowtool export: --faces needs meshoptimizer, and this libsnow was built without it\n");
        return EXIT_USAGE;
    }
    int mesh = format <= SNOW_EXPORT_STL;
    if (!mesh && (objects || def.faces)) {
        fprintf(stderr, "snowtool export: --objects and --faces are for meshes (.ply .obj .glb .stl), not '%s'\n",
                out);
        return EXIT_USAGE;
    }
    def.objects = objects;
    def.attributes = !no_attributes;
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
