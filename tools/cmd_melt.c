/* snowtool melt IN.h5 OUT.h5 [--preset sun|radiation] [--states DIR] [flags] (SPEC section 5).
 * A preset is applied first, whatever its place on the line; the other flags
 * then override it. Temperatures in the input file win over the --t-* values. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"

/* "HH:MM" or "HH:MM:SS" -> hours in [0, 24). */
static int parse_clock(const char *text, double *hours)
{
    int h, m, sec = 0, n;
    char tail;
    n = sscanf(text, "%d:%d:%d%c", &h, &m, &sec, &tail);
    if (n != 3 && !(n == 2 && sscanf(text, "%d:%d%c", &h, &m, &tail) == 2)) return 0;
    if (h < 0 || h > 23 || m < 0 || m > 59 || sec < 0 || sec > 59) return 0;
    *hours = h + m / 60.0 + sec / 3600.0;
    return 1;
}

/* "YYYY-MM-DD" (a leading '-' for years before 0) -> year, month, day; the
 * day's range is checked with the def. */
static int parse_date(const char *text, int *year, int *month, int *day)
{
    int y, mo, d;
    char tail;
    const char *t = text[0] == '-' ? text + 1 : text;
    if (sscanf(t, "%d-%d-%d%c", &y, &mo, &d, &tail) != 3 || y < 0) return 0;
    *year = text[0] == '-' ? -y : y;
    *month = mo;
    *day = d;
    return 1;
}

/* The summary, on stdout like every stage's (docs/conventions.md). */
static void print_breakdown(const snow_melt_profile *p)
{
    double t = p->total_s > 0 ? p->total_s : 1.0;
    printf("melt: %lld steps (%lld conduction sub-steps) in %.2f s: rays %.2f s (%.0f%%), conduction %.2f s (%.0f%%), "
            "melting %.2f s (%.0f%%), collapse %.2f s (%.0f%%); %lld rays\n"
            "melt: snow voxels %lld -> %lld (%lld melted, %lld fell out of the grid, %lld drops)\n",
            (long long)p->steps, (long long)p->substeps, p->total_s, p->rays_s, 100 * p->rays_s / t, p->conduction_s,
            100 * p->conduction_s / t, p->melting_s, 100 * p->melting_s / t, p->collapse_s, 100 * p->collapse_s / t,
            (long long)p->rays, (long long)p->initial_snow, (long long)p->remaining, (long long)p->melted,
            (long long)p->lost, (long long)p->drops);
}

/* Ctrl-C: set by the handler, read by the hook after a whole step. A signal
 * handler can only reach a static of this type (C99 7.14.1.1). */
static volatile sig_atomic_t interrupt_requested = 0;

static void on_sigint(int sig)
{
    (void)sig;
    interrupt_requested = 1;
}

/* The progress hook of snow_melt_run: frames, the progress line, and the
 * answer "stop" after Ctrl-C or a failed frame. */
typedef struct melt_hook {
    snow_progress print;
    const char *frames;
    snow_grid *grid;
    int rc;
} melt_hook;

static int melt_progress(void *user, const char *stage, int64_t done, int64_t total)
{
    melt_hook *h = user;
    if (h->frames != NULL) {
        char path[4096];
        snprintf(path, sizeof path, "%s/melt_%05lld.h5", h->frames, (long long)snow_grid_step(h->grid));
        if (snow_grid_save(h->grid, path) != SNOW_OK) {
            fprintf(stderr, "snowtool melt: frame %s: %s\n", path, snow_last_error());
            h->rc = EXIT_RUNTIME;
            return 1;
        }
    }
    int stop = h->print.fn(h->print.user, stage, done, total);
    return stop || interrupt_requested;
}

static snow_status apply_preset(void *def, const char *name) { return snow_melt_preset(def, name); }

/* --date and --start: the def's year, month, day and start_hour in the
 * forms people write them. */
static int apply_date_time(const char *date, const char *start, snow_melt_def *def)
{
    if (start != NULL && !parse_clock(start, &def->start_hour)) {
        fprintf(stderr, "snowtool melt: --start '%s' is not a time HH:MM[:SS] (allowed 00:00..23:59:59)\n", start);
        return EXIT_USAGE;
    }
    if (date != NULL && !parse_date(date, &def->year, &def->month, &def->day)) {
        fprintf(stderr, "snowtool melt: --date '%s' is not a date YYYY-MM-DD (years -2000..6000)\n", date);
        return EXIT_USAGE;
    }
    return EXIT_OK;
}

/* --frames means pictures in every stage (fall writes PNG frames); the
 * per-step scene files are --states (docs/conventions.md). */
static int refuse_frames(int argc, char **argv)
{
    for (int i = 0; i < argc && strcmp(argv[i], "--") != 0; ++i)
        if (strcmp(argv[i], "--frames") == 0 || strncmp(argv[i], "--frames=", 9) == 0) {
            fprintf(stderr, "snowtool melt: --frames is --states DIR here (the .h5 state after every step); "
                            "render them with snowtool render --sequence DIR OUT_DIR\n");
            return EXIT_USAGE;
        }
    return EXIT_OK;
}

/* The outputs can be written: OUT.h5, and DIR/melt_*.h5 with --states. */
static int check_outputs(const char *output, const char *states)
{
    int rc = cli_check_output("melt", output);
    if (rc != EXIT_OK || states == NULL) return rc;
    if ((rc = cli_prepare_dir("melt", "--states", states)) != EXIT_OK) return rc;
    char probe[4096];
    snprintf(probe, sizeof probe, "%s/melt_00000.h5", states);
    return cli_check_output("melt", probe);
}

/* Melts with Ctrl-C stopping after the step in progress: OUT.h5 then holds
 * the whole steps done, with the history entry marked interrupted
 * (docs/melt.md). A second Ctrl-C kills at once: the atomic save leaves no
 * OUT.h5. */
static int run_and_save(snow_grid *grid, snow_melt_def *def, melt_hook *hook, const char *output,
                        snow_melt_profile *profile)
{
    def->progress.fn = melt_progress;
    def->progress.user = hook;
    interrupt_requested = 0;
    void (*previous)(int) = signal(SIGINT, on_sigint);
    snow_status st = snow_melt_run(grid, def, profile);
    signal(SIGINT, previous == SIG_ERR ? SIG_DFL : previous);
    int interrupted = st == SNOW_ERR_STATE && hook->rc == EXIT_OK && interrupt_requested;
    if (hook->rc != EXIT_OK) return hook->rc;
    if (st != SNOW_OK && !interrupted) return cli_report("melt", st);
    if (interrupted) fprintf(stderr, "snowtool melt: %s; writing them to %s\n", snow_last_error(), output);
    if (snow_grid_save(grid, output) != SNOW_OK) {
        fprintf(stderr, "snowtool melt: %s\n", snow_last_error());
        return EXIT_RUNTIME;
    }
    return interrupted ? EXIT_RUNTIME : EXIT_OK;
}

int cmd_melt(int argc, char **argv)
{
    int rc = refuse_frames(argc, argv);
    if (rc != EXIT_OK) return rc;
    snow_melt_def def = snow_melt_def_default();
    const char *start = NULL, *date = NULL, *states = NULL;
    const cli_flag flags[] = {
        {"--date", CLI_STRING, &date, 0, 0, "YYYY-MM-DD", "year, month and day at once"},
        {"--start", CLI_STRING, &start, 0, 0, "HH:MM[:SS]", "start_hour as a clock time"},
        {"--states", CLI_STRING, &states, 0, 0, "DIR", "also write the scene file DIR/melt_<step>.h5 after every step"},
    };
    const cli_params params = {snow_melt_param_count, snow_melt_param, &def, "", NULL};
    const cli_preset preset = {apply_preset, snow_melt_preset_count, snow_melt_preset_name, &def};
    const cli_command cmd = {"melt", "IN.h5 OUT.h5 [--preset sun|radiation] [flags]",
                             "Melts the snow under sun, sky, warm objects and air (SPEC section 5); OUT.h5 can be melted on.",
                             2, 2, flags, (int)(sizeof flags / sizeof flags[0]), 0, &params, 1, &preset};
    cli_common common;
    rc = cli_parse(&cmd, argc, argv, &common);
    if (rc != EXIT_OK) return rc;
    if (common.help) {
        double cond, update;
        if (snow_melt_explicit_limits(&def, 0.02, &cond, &update) == SNOW_OK)
            printf("\nexplicit limits at d = 0.02 m with these values: conduction %.0f s, whole update %.0f s\n", cond,
                   update);
        return EXIT_OK;
    }
    if ((rc = apply_date_time(date, start, &def)) != EXIT_OK) return rc;
    if (snow_melt_def_validate(&def) != SNOW_OK) return cli_report("melt", SNOW_ERR_ARGUMENT);
    const char *input = common.positional[0], *output = common.positional[1];
    if ((rc = check_outputs(output, states)) != EXIT_OK) return rc;
    cli_apply_threads(&common);
    snow_grid *grid = NULL;
    if ((rc = cli_load("melt", input, &grid)) != EXIT_OK) return rc;

    cli_progress progress;
    cli_progress_init(&progress, &common);
    melt_hook hook = {cli_progress_hook(&progress), states, grid, EXIT_OK};
    snow_melt_profile profile;
    rc = run_and_save(grid, &def, &hook, output, &profile);
    cli_progress_done(&progress);
    if (rc == EXIT_OK && !common.quiet) print_breakdown(&profile);
    snow_grid_free(grid);
    return rc;
}
