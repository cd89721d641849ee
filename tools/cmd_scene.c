/* snowtool scene NAME [--size N] [--voxel-size M] [--snow-depth K] OUT.h5
 * snowtool scene --mesh FILE [mesh flags] [--mesh FILE ...] [--size N | --voxel-size M]
 *                [--margin M] [--ground auto|none] [--max-voxels N] [--snow-depth K] OUT.h5
 * The flags are the tables of snow_scene_def, snow_mesh_scene_def and, per
 * --mesh, snow_mesh_def.
 * (OUT.h5 or -o OUT.h5, docs/conventions.md) */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"

enum { MESH_MAX = 64 };

/* One --mesh and the mesh flags after it (before the first --mesh: defaults for all). */
typedef struct mesh_arg {
    const char *path;
    snow_mesh_def def;
} mesh_arg;

static int is_flag(const char *arg, const char *name)
{
    size_t n = strlen(name);
    return strncmp(arg, name, n) == 0 && (arg[n] == '\0' || arg[n] == '=');
}

/* --mesh, or a flag of the mesh table (--up, --scale, --material, --temperature). */
static int is_mesh_flag(const char *arg)
{
    if (is_flag(arg, "--mesh")) return 1;
    for (int i = 0; i < snow_mesh_param_count(); ++i) {
        snow_param_info p;
        char name[64];
        snow_mesh_param(i, &p);
        snprintf(name, sizeof name, "--%s", p.name);
        for (char *c = name + 2; *c; ++c)
            if (*c == '_') *c = '-';
        if (is_flag(arg, name)) return 1;
    }
    return 0;
}

/* Takes --mesh and the mesh flags out of argv (into meshes), the rest into rest. */
static int split_args(int argc, char **argv, mesh_arg *meshes, int *count, char **rest, int *rest_count)
{
    mesh_arg defaults = {NULL, snow_mesh_def_default()};
    *count = 0;
    *rest_count = 0;
    for (int i = 0; i < argc; ++i) {
        if (strcmp(argv[i], "--") == 0 || !is_mesh_flag(argv[i])) {
            rest[(*rest_count)++] = argv[i];
            continue;
        }
        int is_mesh = is_flag(argv[i], "--mesh");
        if (is_mesh && *count == MESH_MAX) {
            fprintf(stderr, "snowtool scene: more than %d --mesh files\n", MESH_MAX);
            return EXIT_USAGE;
        }
        mesh_arg *m = is_mesh ? &meshes[(*count)++] : *count ? &meshes[*count - 1] : &defaults;
        if (is_mesh) *m = defaults;
        const cli_flag flags[] = {{"--mesh", CLI_STRING, &m->path, 0, 0, "FILE", ""}};
        const cli_params params = {snow_mesh_param_count, snow_mesh_param, &m->def, "", NULL};
        const cli_command one = {"scene", "", "", 0, 0, flags, 1, 1, &params, 1, NULL};
        char *pair[2] = {argv[i], i + 1 < argc ? argv[i + 1] : NULL};
        int has_value = strchr(argv[i], '=') == NULL;
        cli_common ignored;
        int rc = cli_parse(&one, has_value && pair[1] ? 2 : 1, pair, &ignored);
        if (rc != EXIT_OK) return rc;
        i += has_value;
    }
    return EXIT_OK;
}

static int build_from_meshes(const mesh_arg *args, int count, const snow_mesh_scene_def *def, snow_grid **out)
{
    snow_mesh *meshes[MESH_MAX] = {NULL};
    int rc = EXIT_OK;
    for (int i = 0; i < count && rc == EXIT_OK; ++i) {
        snow_status st = snow_mesh_load(args[i].path, &args[i].def, &meshes[i]);
        if (st != SNOW_OK) rc = st == SNOW_ERR_NOMEM ? cli_report("scene", st) : (cli_report("scene", st), EXIT_BAD_INPUT);
    }
    if (rc == EXIT_OK) {
        snow_status st = snow_mesh_scene_build(def, (const snow_mesh *const *)meshes, count, out);
        if (st != SNOW_OK) rc = cli_report("scene", st);
    }
    for (int i = 0; i < count; ++i) snow_mesh_free(meshes[i]);
    return rc;
}

int cmd_scene(int argc, char **argv)
{
    snow_scene_def def = snow_scene_def_default();
    snow_mesh_scene_def mdef = snow_mesh_scene_def_default();
    mesh_arg meshes[MESH_MAX];
    int mesh_count = 0, rest_count = 0;
    char **rest = malloc((size_t)(argc + 1) * sizeof *rest);
    if (rest == NULL) return EXIT_RUNTIME;
    int rc = split_args(argc, argv, meshes, &mesh_count, rest, &rest_count);
    int voxel_given = 0, size_given = 0;
    for (int i = 0; i < rest_count; ++i) {
        voxel_given |= is_flag(rest[i], "--voxel-size");
        size_given |= is_flag(rest[i], "--size");
    }
    const cli_flag flags[] = {
        {"--mesh", CLI_STRING, NULL, 0, 0, "FILE",
         "a model (OBJ, PLY, STL, glTF/GLB) instead of NAME; repeat for more; the mesh flags (--up, --scale, "
         "--material, --temperature) after it are its own"},
    };
    /* NAME is the positional argument; with --mesh, size, voxel_size and
     * snow_depth go to the mesh scene's def. */
    snow_mesh_def mesh_help = snow_mesh_def_default();
    const cli_params params[] = {
        {snow_scene_param_count, snow_scene_param, &def, "", " name "},
        {snow_mesh_scene_param_count, snow_mesh_scene_param, &mdef, "", " size voxel_size snow_depth "},
        {snow_mesh_param_count, snow_mesh_param, &mesh_help, "", NULL}, /* taken out by split_args: for --help */
    };
    const cli_command cmd = {"scene", "NAME | --mesh FILE [--mesh FILE ...] [flags] OUT.h5",
                             "Builds a built-in scene (ground, post, lantern, cylinder) or one from model files.",
                             0, 2, flags, (int)(sizeof flags / sizeof flags[0]), 0, params, 3, NULL};
    cli_common common;
    if (rc == EXIT_OK) rc = cli_parse(&cmd, rest_count, rest, &common);
    free(rest);
    if (rc != EXIT_OK) return rc;
    if (common.help) {
        printf("\nscenes:\n");
        for (int i = 0; i < snow_scene_count(); ++i)
            printf("  %-10s %s\n", snow_scene_name(i), snow_scene_description(i));
        return EXIT_OK;
    }
    const int want = mesh_count > 0 ? 1 : 2; /* [NAME] OUT.h5 */
    if (common.positional_count < want) {
        fprintf(stderr, "snowtool scene: %s (usage: snowtool scene %s)\n",
                common.positional_count == 0 && mesh_count == 0 ? "give a scene NAME or --mesh FILE, and OUT.h5"
                                                                 : "the output OUT.h5 is required",
                cmd.usage);
        return EXIT_USAGE;
    }
    if (common.positional_count > want) {
        fprintf(stderr, "snowtool scene: give a scene NAME or --mesh FILE, not both (usage: snowtool scene %s)\n",
                cmd.usage);
        return EXIT_USAGE;
    }
    const char *output = common.positional[want - 1];
    if (mesh_count > 0 && voxel_given && size_given) {
        fprintf(stderr, "snowtool scene: give --size or --voxel-size, not both\n");
        return EXIT_USAGE;
    }
    rc = cli_check_output("scene", output);
    if (rc != EXIT_OK) return rc;
    cli_apply_threads(&common);

    double started = cli_now();
    snow_grid *grid = NULL;
    const char *what = mesh_count ? "mesh" : common.positional[0];
    if (mesh_count) {
        mdef.size = def.size;
        mdef.voxel_size = voxel_given ? def.voxel_size : 0;
        mdef.snow_depth = def.snow_depth;
        rc = build_from_meshes(meshes, mesh_count, &mdef, &grid);
        if (rc != EXIT_OK) return rc;
    } else {
        def.name = common.positional[0];
        snow_status st = snow_scene_build(&def, &grid);
        if (st != SNOW_OK) return cli_report("scene", st);
    }
    snow_history_entry *entry = snow_grid_history_entry_mut(grid, snow_grid_history_count(grid) - 1);
    snow_history_set_double(entry, "wall_time_s", cli_now() - started);
    snow_status st = snow_grid_save(grid, output);
    if (st != SNOW_OK) {
        fprintf(stderr, "snowtool scene: %s\n", snow_last_error());
        snow_grid_free(grid);
        return EXIT_RUNTIME;
    }
    if (!common.quiet) {
        int64_t counts[4];
        int nx, ny, nz;
        snow_grid_count_materials(grid, counts);
        snow_grid_shape(grid, &nx, &ny, &nz);
        printf("%s: %s %dx%dx%d of %g m, %lld object, %lld ground, %lld snow voxels\n", output, what, nx, ny, nz,
               snow_grid_voxel_size(grid), (long long)counts[SNOW_OBJECT], (long long)counts[SNOW_GROUND],
               (long long)counts[SNOW_SNOW]);
    }
    snow_grid_free(grid);
    return EXIT_OK;
}
