/* Command-line parsing and reporting shared by the snowtool subcommands. */
#ifndef SNOWTOOL_CLI_H
#define SNOWTOOL_CLI_H

#include <stdint.h>
#include "snow/snow.h"

/* Exit codes, pinned and documented in docs/snowtool.md. */
enum {
    EXIT_OK = 0,
    EXIT_RUNTIME = 1,   /* the work failed */
    EXIT_USAGE = 2,     /* bad flag or value (the message gives the allowed range) */
    EXIT_BAD_INPUT = 3  /* an input file is missing or invalid */
};

/* CLI_SEED: a uint64_t seed, 0..2^63 - 1 (the history's int64 holds it
 * exactly); min and max unused. */
typedef enum cli_kind { CLI_INT, CLI_DOUBLE, CLI_STRING, CLI_SWITCH, CLI_VEC3, CLI_SEED } cli_kind;

typedef struct cli_flag {
    const char *name;     /* "--size" */
    cli_kind kind;
    void *target;         /* int*, double*, const char**, int* (switch), double[3], uint64_t* (seed) */
    double min, max;      /* allowed range for CLI_INT and CLI_DOUBLE */
    const char *metavar;  /* "N" */
    const char *help;     /* one line; the default is appended */
} cli_flag;

/* A def's parameter table as flags (include/snow/param.h): the field
 * "t_sun" is --t-sun VALUE (with `prefix`: --PREFIXt-sun), a BOOL both
 * --NAME and --no-NAME. The values go through snow_param_set_text, so the
 * flag's bounds, help and default are the table's. */
typedef struct cli_params {
    int (*count)(void);
    snow_status (*get)(int index, snow_param_info *info);
    void *def;
    const char *prefix;   /* "" or e.g. "camera-" */
    const char *skip;     /* " a b " : fields that are no flag here (set another way), or NULL */
} cli_params;

/* --preset NAME: applied before every other flag, wherever it stands (the
 * last one given wins); the names come from the stage's preset list. */
typedef struct cli_preset {
    snow_status (*apply)(void *def, const char *name);
    int (*count)(void);
    const char *(*name)(int index);
    void *def;
} cli_preset;

typedef struct cli_command {
    const char *name;          /* "scene" */
    const char *usage;         /* "NAME [flags] -o OUT.h5" */
    const char *summary;       /* one line */
    int positional_min, positional_max;
    const cli_flag *flags;
    int flag_count;
    int no_output;             /* 1: no -o/--output (a stage that writes nothing) */
    const cli_params *params;  /* parameter tables, or NULL */
    int params_count;
    const cli_preset *preset;  /* --preset, or NULL */
} cli_command;

/* Options every subcommand takes. */
typedef struct cli_common {
    int quiet;
    int threads;    /* 0 = OpenMP's default */
    int help;
    const char *output;   /* -o/--output, appended to positional[] by cli_parse */
    const char *positional[8];
    int positional_count;
} cli_common;

/* Parses argv (after the subcommand name). Returns EXIT_OK, or EXIT_USAGE
 * after printing what is wrong. With --help it prints the help, sets
 * common->help and returns EXIT_OK: the caller may add to it, then exits 0. */
int cli_parse(const cli_command *cmd, int argc, char **argv, cli_common *common);
void cli_print_help(const cli_command *cmd);

/* "a,b[,c]": exactly `count` finite numbers (snow_param_parse_list). */
#define cli_parse_list snow_param_parse_list

/* Exit code for a library failure: file problems -> 3, bad values -> 2, else 1. */
int cli_exit_code(snow_status status);

/* Prints "snowtool CMD: <last error>" on stderr and returns cli_exit_code(). */
int cli_report(const char *cmd, snow_status status);

/* Loads an input file, reporting failures (exit code 3 via cli_report). */
int cli_load(const char *cmd, const char *path, snow_grid **out);

/* Checks an output path before any work (exit 2 if it cannot be written). */
int cli_check_output(const char *cmd, const char *path);

/* cli_check_output, and the output is not the input file (same path, hard
 * link or symlink): exit 2. For every stage that does not write in place. */
int cli_check_output_for(const char *cmd, const char *path, const char *input);

/* Makes the output folder `dir` of `flag` (e.g. "--frames") if it does not
 * exist yet (its parent must); exit 2 if it cannot be made or is a file. */
int cli_prepare_dir(const char *cmd, const char *flag, const char *dir);

/* Progress on stderr unless --quiet: on a terminal one line rewritten in
 * place, "stage: done/total (rate/s, ETA)"; otherwise a line at every 10 %
 * of each stage, "stage:  40% done/total (elapsed s, ETA s)". */
typedef struct cli_progress {
    int enabled;
    int terminal;     /* stderr is a terminal */
    double started;   /* monotonic seconds, at the current stage's first report */
    double last_print;
    char stage[32];   /* the stage being reported */
    int tenths;       /* tenths of the stage printed so far (not a terminal) */
} cli_progress;

void cli_progress_init(cli_progress *p, const cli_common *common);
snow_progress cli_progress_hook(cli_progress *p);
void cli_progress_done(cli_progress *p);
double cli_now(void);

/* Applies --threads. */
void cli_apply_threads(const cli_common *common);

#endif
