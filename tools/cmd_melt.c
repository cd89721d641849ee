/* snowtool melt IN.h5 OUT.h5 [--preset sun|radiation] [--states DIR] [flags] (SPEC section 5).
 * A preset is applied first, whatever its place on the line; the other flags
 * then override it. Temperatures in the input file win over the --t-* values. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "commands.h"

/* The value of --preset anywhere on the line, or NULL. */
static const char *find_preset(int argc, char **argv)
{
    const char *found = NULL;
    for (int i = 0; i < argc; ++i) {
        if (strcmp(argv[i], "--") == 0) break;
        if (strcmp(argv[i], "--preset") == 0 && i + 1 < argc) found = argv[++i];
        else if (strncmp(argv[i], "--preset=", 9) == 0) found = argv[i] + 9;
    }
    return found;
}

/* "HH:MM" -> hours in [0, 24). */
static int parse_clock(const char *text, double *hours)
{
    int h, m;
    char tail;
    if (sscanf(text, "%d:%d%c", &h, &m, &tail) != 2 || h < 0 || h > 23 || m < 0 || m > 59) return 0;
    *hours = h + m / 60.0;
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

int cmd_melt(int argc, char **argv)
{
    /* --frames means pictures in every stage (fall writes PNG frames); the
     * per-step scene files are --states (docs/conventions.md). */
    for (int i = 0; i < argc && strcmp(argv[i], "--") != 0; ++i)
        if (strcmp(argv[i], "--frames") == 0 || strncmp(argv[i], "--frames=", 9) == 0) {
            fprintf(stderr, "snowtool melt: --frames is --states DIR here (the .h5 state after every step); "
                            "render them with snowtool render --sequence DIR OUT_DIR\n");
            return EXIT_USAGE;
        }
    snow_melt_def def = snow_melt_def_default();
    const char *preset = find_preset(argc, argv);
    if (preset != NULL && snow_melt_preset(&def, preset) != SNOW_OK) {
        fprintf(stderr, "snowtool melt: --preset: %s\n", snow_last_error());
        return EXIT_USAGE;
    }
    const char *preset_flag = NULL, *start = NULL, *frames = NULL;
    int no_sun = 0, no_sky = 0, no_objects = 0, no_air = 0, no_collapse = 0;
    uint64_t seed = def.seed;
    const cli_flag flags[] = {
        {"--preset", CLI_STRING, &preset_flag, 0, 0, "NAME", "thesis Table 1 preset: sun (Fig. 12) or radiation (Fig. 13)"},
        {"--steps", CLI_INT, &def.steps, 0, SNOW_MELT_STEPS_MAX, "N", "steps to run"},
        {"--dt", CLI_DOUBLE, &def.dt, 1e-6, 1e7, "S", "step in seconds"},
        {"--start", CLI_STRING, &start, 0, 0, "HH:MM", "local solar time at melt clock 0 (default 09:00)"},
        {"--latitude", CLI_DOUBLE, &def.latitude, -90, 90, "DEG", "latitude, degrees north"},
        {"--day", CLI_INT, &def.day, 1, 366, "N", "day of the year"},
        {"--sky-rays", CLI_INT, &def.sky_rays, 1, SNOW_MELT_RAYS_MAX, "N", "n of eq. 8: sky weight n/(n+1); rays with --fresh-rays"},
        {"--object-rays", CLI_INT, &def.object_rays, 1, SNOW_MELT_RAYS_MAX, "M", "m of eq. 9: object rays with --fresh-rays"},
        {"--samples", CLI_INT, &def.samples, 1, SNOW_MELT_SAMPLES_MAX, "N", "cached hemisphere rays per surface voxel"},
        {"--t-sun", CLI_DOUBLE, &def.t_sun, -100, 1000, "C", "direct sun temperature"},
        {"--t-sky", CLI_DOUBLE, &def.t_sky, -100, 1000, "C", "diffuse sky temperature"},
        {"--t-ground", CLI_DOUBLE, &def.t_ground, -100, 1000, "C", "ground temperature (where the file has none)"},
        {"--t-object", CLI_DOUBLE, &def.t_object, -100, 1000, "C", "object temperature (where the file has none)"},
        {"--t-air", CLI_DOUBLE, &def.t_air, -100, 1000, "C", "air temperature"},
        {"--t-snow-initial", CLI_DOUBLE, &def.t_snow_initial, -100, -1e-9, "C", "snow temperature (where the file has none)"},
        {"--snow-conductivity", CLI_DOUBLE, &def.snow_conductivity, 1e-12, 1e4, "W/mK", "snow conductivity lambda"},
        {"--snow-density", CLI_DOUBLE, &def.snow_density, 1e-9, 1e5, "KG/M3", "snow density rho"},
        {"--snow-heat-capacity", CLI_DOUBLE, &def.snow_heat_capacity, 1e-9, 1e7, "J/KGK", "snow specific heat c_p"},
        {"--object-conductivity", CLI_DOUBLE, &def.object_conductivity, 0, 1e4, "W/mK", "object conductivity"},
        {"--ground-conductivity", CLI_DOUBLE, &def.ground_conductivity, 0, 1e4, "W/mK", "ground conductivity"},
        {"--air-transfer", CLI_DOUBLE, &def.air_transfer, 0, 1e4, "W/mK", "h of eq. 11 (an air face conducts h*d W/K)"},
        {"--nu", CLI_DOUBLE, &def.nu, 0, 1e4, "W/K", "sun and sky coefficient nu of eq. 10"},
        {"--xi", CLI_DOUBLE, &def.xi, 0, 1e4, "W/K", "object coefficient xi of eq. 10"},
        {"--c", CLI_DOUBLE, &def.c, 1e-12, 1e12, "VOX2", "distance constant c of eq. 9, voxels^2"},
        {"--no-sun", CLI_SWITCH, &no_sun, 0, 0, NULL, "no direct sun"},
        {"--no-sky", CLI_SWITCH, &no_sky, 0, 0, NULL, "no diffuse sky"},
        {"--no-objects", CLI_SWITCH, &no_objects, 0, 0, NULL, "no radiation from objects and ground"},
        {"--no-air", CLI_SWITCH, &no_air, 0, 0, NULL, "no exchange with the air"},
        {"--no-collapse", CLI_SWITCH, &no_collapse, 0, 0, NULL, "floating clumps stay where they are"},
        {"--explicit", CLI_SWITCH, &def.explicit_update, 0, 0, NULL, "the thesis's explicit update (refused beyond its limit)"},
        {"--fresh-rays", CLI_SWITCH, &def.fresh_rays, 0, 0, NULL, "new random rays every step (the thesis)"},
        {"--full-work", CLI_SWITCH, &def.full_work, 0, 0, NULL, "no shortcuts (same result, slower)"},
        {"--latent-heat", CLI_SWITCH, &def.latent_heat, 0, 0, NULL, "a voxel melts only after absorbing L*m"},
        {"--latent-heat-value", CLI_DOUBLE, &def.latent_heat_value, 1e-9, 1e8, "J/KG", "L"},
        {"--max-substeps", CLI_INT, &def.max_substeps, 1, SNOW_MELT_SUBSTEPS_MAX, "N", "refuse a dt needing more sub-steps"},
        {"--substep", CLI_DOUBLE, &def.substep, 1e-6, 1e7, "S", "longest sub-step of the default scheme (accuracy)"},
        {"--seed", CLI_SEED, &seed, 0, 0, "N", "seed of the random rays (keep it when resuming)"},
        {"--states", CLI_STRING, &frames, 0, 0, "DIR", "also write the scene file DIR/melt_<step>.h5 after every step"},
    };
    const cli_command cmd = {"melt", "IN.h5 OUT.h5 [--preset sun|radiation] [flags]",
                             "Melts the snow under sun, sky, warm objects and air (SPEC section 5); OUT.h5 can be melted on.",
                             2, 2, flags, (int)(sizeof flags / sizeof flags[0]), 0};
    cli_common common;
    int rc = cli_parse(&cmd, argc, argv, &common);
    if (rc != EXIT_OK) return rc;
    if (common.help) {
        double cond, update;
        if (snow_melt_explicit_limits(&def, 0.02, &cond, &update) == SNOW_OK)
            printf("\nexplicit limits at d = 0.02 m with these values: conduction %.0f s, whole update %.0f s\n", cond,
                   update);
        return EXIT_OK;
    }
    if (start != NULL && !parse_clock(start, &def.start_hour)) {
        fprintf(stderr, "snowtool melt: --start '%s' is not a time HH:MM (allowed 00:00..23:59)\n", start);
        return EXIT_USAGE;
    }
    def.sun = !no_sun;
    def.sky = !no_sky;
    def.objects = !no_objects;
    def.air = !no_air;
    def.collapse = !no_collapse;
    def.seed = seed;
    if (snow_melt_def_validate(&def) != SNOW_OK) return cli_report("melt", SNOW_ERR_ARGUMENT);
    const char *input = common.positional[0], *output = common.positional[1];
    rc = cli_check_output("melt", output);
    if (rc != EXIT_OK) return rc;
    if (frames != NULL && (rc = cli_prepare_dir("melt", "--states", frames)) != EXIT_OK) return rc;
    if (frames != NULL) {
        char probe[4096];
        snprintf(probe, sizeof probe, "%s/melt_00000.h5", frames);
        rc = cli_check_output("melt", probe);
        if (rc != EXIT_OK) return rc;
    }
    cli_apply_threads(&common);
    snow_grid *grid = NULL;
    rc = cli_load("melt", input, &grid);
    if (rc != EXIT_OK) return rc;

    cli_progress progress;
    cli_progress_init(&progress, &common);
    melt_hook hook = {cli_progress_hook(&progress), frames, grid, EXIT_OK};
    def.progress.fn = melt_progress;
    def.progress.user = &hook;
    /* Ctrl-C stops after the step in progress: OUT.h5 then holds the whole
     * steps done, with the history entry marked interrupted (docs/melt.md). A
     * second Ctrl-C kills at once: the atomic save leaves no OUT.h5. */
    interrupt_requested = 0;
    void (*previous)(int) = signal(SIGINT, on_sigint);
    snow_melt_profile profile;
    snow_status st = snow_melt_run(grid, &def, &profile);
    signal(SIGINT, previous == SIG_ERR ? SIG_DFL : previous);
    cli_progress_done(&progress);
    int interrupted = st == SNOW_ERR_STATE && hook.rc == EXIT_OK && interrupt_requested;
    if (hook.rc != EXIT_OK) rc = hook.rc;
    else if (st != SNOW_OK && !interrupted) rc = cli_report("melt", st);
    if (interrupted) fprintf(stderr, "snowtool melt: %s; writing them to %s\n", snow_last_error(), output);
    if (rc == EXIT_OK) {
        st = snow_grid_save(grid, output);
        if (st != SNOW_OK) {
            fprintf(stderr, "snowtool melt: %s\n", snow_last_error());
            rc = EXIT_RUNTIME;
        } else if (interrupted) {
            rc = EXIT_RUNTIME;
        }
    }
    if (rc == EXIT_OK && !common.quiet) print_breakdown(&profile);
    snow_grid_free(grid);
    return rc;
}
