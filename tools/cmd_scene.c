/* snowtool scene NAME [--size N] [--voxel-size M] [--snow-depth K] OUT.h5
 * snowtool scene --mesh FILE [mesh flags] [--mesh FILE ...] [--size N | --voxel-size M]
 *                [--margin M] [--ground auto|none] [--snow-depth K] OUT.h5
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
    const char *up;        /* "y" or "z" */
    const char *material;  /* "object" or "ground" */
    double scale;
    double temperature;    /* -1000: none */
} mesh_arg;

static const double NO_TEMPERATURE = -1000;

static int is_flag(const char *arg, const char *name)
{
    size_t n = strlen(name);
    return strncmp(arg, name, n) == 0 && (arg[n] == '\0' || arg[n] == '=');
}

static const char *const mesh_flag_names[] = {"--mesh", "--up", "--scale", "--material", "--temperature"};

/* Takes --mesh and the mesh flags out of argv (into meshes), the rest into rest. */
static int split_args(int argc, char **argv, mesh_arg *meshes, int *count, char **rest, int *rest_count)
{
    mesh_arg defaults = {NULL, "y", "object", 1.0, NO_TEMPERATURE};
    *count = 0;
    *rest_count = 0;
    for (int i = 0; i < argc; ++i) {
        int which = -1;
        for (int k = 0; k < 5; ++k)
            if (is_flag(argv[i], mesh_flag_names[k])) which = k;
        if (which < 0 || strcmp(argv[i], "--") == 0) {
            rest[(*rest_count)++] = argv[i];
            continue;
        }
        if (which == 0 && *count == MESH_MAX) {
            fprintf(stderr, "snowtool scene: more than %d --mesh files\n", MESH_MAX);
            return EXIT_USAGE;
        }
        mesh_arg *m = which == 0 ? &meshes[(*count)++] : *count ? &meshes[*count - 1] : &defaults;
        if (which == 0) *m = defaults;
        const cli_flag flags[] = {
            {"--mesh", CLI_STRING, &m->path, 0, 0, "FILE", ""},
            {"--up", CLI_STRING, &m->up, 0, 0, "y|z", ""},
            {"--scale", CLI_DOUBLE, &m->scale, 1e-9, 1e9, "S", ""},
            {"--material", CLI_STRING, &m->material, 0, 0, "object|ground", ""},
            {"--temperature", CLI_DOUBLE, &m->temperature, -100, 1000, "C", ""},
        };
        const cli_command one = {"scene", "", "", 0, 0, flags, 5, 1};
        char *pair[2] = {argv[i], i + 1 < argc ? argv[i + 1] : NULL};
        int has_value = strchr(argv[i], '=') == NULL;
        cli_common ignored;
        int rc = cli_parse(&one, has_value && pair[1] ? 2 : 1, pair, &ignored);
        if (rc != EXIT_OK) return rc;
        i += has_value;
    }
    return EXIT_OK;
}

static int mesh_def_of(const mesh_arg *a, snow_mesh_def *d)
{
    *d = snow_mesh_def_default();
    if (strcmp(a->up, "y") == 0 || strcmp(a->up, "z") == 0) d->up = a->up[0] == 'y' ? SNOW_MESH_UP_Y : SNOW_MESH_UP_Z;
    else {
        fprintf(stderr, "snowtool scene: --up '%s' for %s: allowed y or z\n", a->up, a->path);
        return EXIT_USAGE;
    }
    if (strcmp(a->material, "object") == 0 || strcmp(a->material, "ground") == 0)
        d->material = a->material[0] == 'o' ? SNOW_OBJECT : SNOW_GROUND;
    else {
        fprintf(stderr, "snowtool scene: --material '%s' for %s: allowed object or ground\n", a->material, a->path);
        return EXIT_USAGE;
    }
    d->scale = a->scale;
    if (a->temperature != NO_TEMPERATURE) d->temperature = a->temperature;
    return EXIT_OK;
}

static int build_from_meshes(const mesh_arg *args, int count, const snow_mesh_scene_def *def, snow_grid **out)
{
    snow_mesh *meshes[MESH_MAX] = {NULL};
    int rc = EXIT_OK;
    for (int i = 0; i < count && rc == EXIT_OK; ++i) {
        snow_mesh_def d;
        rc = mesh_def_of(&args[i], &d);
        if (rc == EXIT_OK) {
            snow_status st = snow_mesh_load(args[i].path, &d, &meshes[i]);
            if (st != SNOW_OK) rc = st == SNOW_ERR_NOMEM ? cli_report("scene", st) : (cli_report("scene", st), EXIT_BAD_INPUT);
        }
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
    const char *ground = "auto";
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
         "a model (OBJ, PLY, STL, glTF/GLB) instead of NAME; repeat for more; the mesh flags after it are its own"},
        {"--up", CLI_STRING, NULL, 0, 0, "y|z", "mesh flag: the model's up axis (default y: glTF's and Blender's)"},
        {"--scale", CLI_DOUBLE, NULL, 1e-9, 1e9, "S", "mesh flag: metres per model unit (default 1)"},
        {"--material", CLI_STRING, NULL, 0, 0, "object|ground", "mesh flag: what its voxels are (default object)"},
        {"--temperature", CLI_DOUBLE, NULL, -100, 1000, "C", "mesh flag: its temperature (default: melt's)"},
        {"--margin", CLI_DOUBLE, &mdef.margin, -1, 1e4, "M",
         "with --mesh: metres of air beside and above the models; -1: 10% of the longest edge, >= 8 voxels"},
        {"--ground", CLI_STRING, &ground, 0, 0, "auto|none",
         "with --mesh: a ground slab under the models unless one is --material ground"},
    };
    /* NAME is the positional argument; with --mesh, size, voxel_size and
     * snow_depth go to the mesh scene's def. */
    const cli_params params = {snow_scene_param_count, snow_scene_param, &def, "", " name "};
    const cli_command cmd = {"scene", "NAME | --mesh FILE [--mesh FILE ...] [flags] OUT.h5",
                             "Builds a built-in scene (ground, post, lantern, cylinder) or one from model files.",
                             0, 2, flags, (int)(sizeof flags / sizeof flags[0]), 0, &params, 1, NULL};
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
    if (strcmp(ground, "auto") != 0 && strcmp(ground, "none") != 0) {
        fprintf(stderr, "snowtool scene: --ground '%s': allowed auto or none\n", ground);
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
        mdef.ground = ground[0] == 'a' ? SNOW_MESH_GROUND_AUTO : SNOW_MESH_GROUND_NONE;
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
