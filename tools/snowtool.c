/* snowtool: every libsnow stage from the command line.
 * `snowtool STAGE [args]`; see `snowtool --help` and docs/snowtool.md. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "commands.h"

static const struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} commands[] = {
    {"scene", cmd_scene, "build a built-in scene: snowtool scene NAME OUT.h5"},
    {"info", cmd_info, "describe a scene file: snowtool info FILE.h5 [--json]"},
    {"accumulate", cmd_accumulate, "drop virtual snow particles: snowtool accumulate IN.h5 OUT.h5"},
    {"fall", cmd_fall, "let snow fall through vortex wind: snowtool fall IN.h5 OUT.h5"},
    {"melt", cmd_melt, "melt the snow under sun, sky and warm objects: snowtool melt IN.h5 OUT.h5"},
    {"render", cmd_render, "render the snow cover to a PNG: snowtool render IN.h5 OUT.png"},
};

enum { COMMAND_COUNT = sizeof commands / sizeof commands[0] };

static void usage(FILE *out)
{
    fprintf(out, "usage: snowtool STAGE [args] [--quiet] [--threads N]\n\nstages:\n");
    for (int i = 0; i < COMMAND_COUNT; ++i) fprintf(out, "  %-12s %s\n", commands[i].name, commands[i].summary);
    fprintf(out, "\nThe output is the last argument or -o OUT. `snowtool STAGE --help` describes a stage's flags.\n"
                 "--version prints the version. Conventions: docs/conventions.md\n"
                 "exit codes: 0 success, 1 runtime failure, 2 usage error, 3 bad input file\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return EXIT_USAGE;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "help") == 0) {
        usage(stdout);
        return EXIT_OK;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("snowtool %s\n", snow_version());
        return EXIT_OK;
    }
    for (int i = 0; i < COMMAND_COUNT; ++i)
        if (strcmp(argv[1], commands[i].name) == 0) return commands[i].run(argc - 2, argv + 2);
    fprintf(stderr, "snowtool: unknown stage '%s'\n", argv[1]);
    usage(stderr);
    return EXIT_USAGE;
}
