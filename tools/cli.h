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

typedef struct cli_command {
    const char *name;          /* "scene" */
    const char *usage;         /* "NAME [flags] -o OUT.h5" */
    const char *summary;       /* one line */
    int positional_min, positional_max;
    const cli_flag *flags;
    int flag_count;
    int no_output;             /* 1: no -o/--output (a stage that writes nothing) */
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

/* "a,b[,c]": exactly `count` finite numbers separated by single commas,
 * nothing else (no empty field, no space, any length). 1 if so. */
int cli_parse_list(const char *text, int count, double *out);

/* Exit code for a library failure: file problems -> 3, bad values -> 2, else 1. */
int cli_exit_code(snow_status status);

/* Prints "snowtool CMD: <last error>" on stderr and returns cli_exit_code(). */
int cli_report(const char *cmd, snow_status status);

/* Loads an input file, reporting failures (exit code 3 via cli_report). */
int cli_load(const char *cmd, const char *path, snow_grid **out);

/* Checks an output path before any work (exit 2 if it cannot be written). */
int cli_check_output(const char *cmd, const char *path);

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
