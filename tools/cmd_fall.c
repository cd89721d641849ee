/* snowtool fall IN.h5 OUT.h5 [flags]: snowfall through the vortex field
 * (SPEC 3); writes /flakes, /landings, /vortices and a history entry.
 * --frames DIR draws the snowfall with the renderers (cmd_fall_frames.c). */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "cmd_fall_frames.h"
#include "commands.h"

static int has_flag(int argc, char **argv, const char *name)
{
    size_t len = strlen(name);
    for (int i = 0; i < argc; ++i) {
        if (strcmp(argv[i], "--") == 0) return 0;
        if (strncmp(argv[i], name, len) == 0 && (argv[i][len] == '\0' || argv[i][len] == '=')) return 1;
    }
    return 0;
}

static snow_status apply_preset(void *def, const char *name) { return snow_fall_def_preset(def, name); }

/* What --frames draws with: not fall parameters. */
typedef struct frame_options {
    const char *dir;
    const char *view;
    int view_kind;  /* 0 front, 1 iso, 2 top */
    int every;
    snow_flake_grid_def flakes;
} frame_options;

/* Flags into `def` and `frames`; --start X,Y,Z and --velocity VX,VY,VZ
 * also switch use_start / use_velocity on. */
static int parse(int argc, char **argv, snow_fall_def *def, frame_options *frames, cli_common *common)
{
    frames->dir = NULL;
    frames->view = "iso";
    frames->every = 10;
    frames->flakes = snow_flake_grid_def_default();
    const cli_flag flags[] = {
        {"--frames", CLI_STRING, &frames->dir, 0, 0, "DIR",
         "write a 480x360 PNG every --frame-every steps: the snow cover with the falling flakes rendered over it"},
        {"--frame-every", CLI_INT, &frames->every, 1, 1000000, "N", "steps between frames"},
        {"--view", CLI_STRING, &frames->view, 0, 0, "NAME", "frames: camera preset framing the objects: front, iso, top"},
    };
    /* The frames' flakes: --flake-NAME for every row but threads (--threads), as in render. */
    const cli_params params[] = {{snow_fall_param_count, snow_fall_param, def, "", NULL},
                                 {snow_flake_grid_param_count, snow_flake_grid_param, &frames->flakes, "flake-",
                                  " threads "}};
    const cli_preset preset = {apply_preset, snow_fall_preset_count, snow_fall_preset_name, def};
    const cli_command cmd = {"fall", "IN.h5 OUT.h5 [--preset calm|storm] [flags]",
                             "Lets snow fall through a wind of laminar flow and Rankine vortices (SPEC 3).", 2, 2,
                             flags, (int)(sizeof flags / sizeof flags[0]), 0, params, 2, &preset};
    int rc = cli_parse(&cmd, argc, argv, common);
    if (rc != EXIT_OK || common->help) return rc;
    static const char *const views[] = {"front", "iso", "top"};
    frames->view_kind = -1;
    for (int i = 0; i < 3; ++i)
        if (strcmp(frames->view, views[i]) == 0) frames->view_kind = i;
    if (frames->view_kind < 0) {
        fprintf(stderr, "snowtool fall: --view '%s' is not one of front, iso, top\n", frames->view);
        return EXIT_USAGE;
    }
    def->use_start = def->use_start || has_flag(argc, argv, "--start");
    def->use_velocity = def->use_velocity || has_flag(argc, argv, "--velocity");
    return EXIT_OK;
}

/* Renders the background and hooks the frames into the def's per-step
 * callback. */
static int open_frames(fall_frames *frames, const frame_options *o, snow_grid *grid, snow_fall_def *def,
                       int threads)
{
    snow_status st = fall_frames_init(frames, grid, o->dir, o->every, o->view_kind, &o->flakes, threads);
    if (st != SNOW_OK) {
        int rc = st == SNOW_ERR_NOMEM ? EXIT_RUNTIME : cli_report("fall", st);
        return rc == EXIT_BAD_INPUT ? EXIT_RUNTIME : rc;
    }
    def->on_step = fall_frames_step;
    def->on_step_user = frames;
    return EXIT_OK;
}

/* create, frame 0, advance, store, save: the first failure. */
static snow_status simulate(snow_grid *grid, const snow_fall_def *def, fall_frames *frames, const char *output,
                            const cli_common *common, snow_fall **sim)
{
    double started = cli_now();
    cli_progress progress;
    cli_progress_init(&progress, common);
    snow_fall_def run = *def;
    run.progress = cli_progress_hook(&progress);
    snow_status st = snow_fall_create(grid, &run, sim);
    if (frames != NULL) frames->sim = *sim;
    if (st == SNOW_OK && frames != NULL &&
        fall_frames_step(frames, 0, snow_fall_flake_count(*sim), snow_fall_positions(*sim), snow_fall_states(*sim)) != 0)
        st = SNOW_ERR_STATE;
    if (st == SNOW_OK) st = snow_fall_advance(*sim, run.steps);
    cli_progress_done(&progress);
    if (st == SNOW_OK) st = snow_fall_store(*sim, grid, cli_now() - started);
    if (st == SNOW_OK) st = snow_grid_save(grid, output);
    return st;
}

/* The exit code of a failed run: a frame's own message, or the library's. */
static int report_failure(snow_status st, const fall_frames *frames)
{
    if (frames != NULL && frames->error[0] != '\0') {
        fprintf(stderr, "snowtool fall: %s\n", frames->error);
        return EXIT_RUNTIME;
    }
    int rc = cli_report("fall", st);
    /* The input was read already: an I/O failure now is the output's. */
    return rc == EXIT_BAD_INPUT ? EXIT_RUNTIME : rc;
}

static void print_summary(const snow_fall *sim, const snow_fall_def *def, const fall_frames *frames,
                          const char *output)
{
    double h_var, drift;
    snow_fall_summary(sim, &h_var, &drift);
    /* Landings and losses are events: with respawn a flake that lands
     * or leaves starts again at the top, so they exceed the flake count. */
    printf("%s: %lld flakes, %d steps of %g s (%s); events over the run: %lld landings, %lld exits from the "
           "grid%s; %d vortices at the end; horizontal velocity variance %.4g m^2/s^2, landing drift rms %.4g m",
           output, (long long)snow_fall_flake_count(sim), def->steps, def->dt,
           snow_fall_integrator_name(def->integrator), (long long)snow_fall_landing_count(sim),
           (long long)snow_fall_lost_count(sim), def->respawn ? " (each flake respawned at the top)" : "",
           snow_fall_vortices(sim, NULL, 0), h_var, drift);
    if (frames != NULL)
        printf(", %d frames in %s (background %.2f s, %.1f ms per frame)", frames->written, frames->dir,
               frames->background_s, frames->written ? 1e3 * frames->frames_s / frames->written : 0.0);
    printf("\n");
}

int cmd_fall(int argc, char **argv)
{
    snow_fall_def def = snow_fall_def_default();
    frame_options options;
    cli_common common;
    int rc = parse(argc, argv, &def, &options, &common);
    if (rc != EXIT_OK || common.help) return rc;
    const char *input = common.positional[0], *output = common.positional[1];
    if ((rc = cli_check_output_for("fall", output, input)) != EXIT_OK) return rc;
    if (options.dir != NULL && (rc = cli_prepare_dir("fall", "--frames", options.dir)) != EXIT_OK) return rc;
    cli_apply_threads(&common);
    snow_grid *grid = NULL;
    if ((rc = cli_load("fall", input, &grid)) != EXIT_OK) return rc;

    fall_frames frames_store;
    fall_frames *frames = options.dir != NULL ? &frames_store : NULL;
    snow_fall *sim = NULL;
    if (frames != NULL) rc = open_frames(frames, &options, grid, &def, common.threads);
    if (rc == EXIT_OK) {
        snow_status st = simulate(grid, &def, frames, output, &common, &sim);
        if (st != SNOW_OK) rc = report_failure(st, frames);
        else if (!common.quiet) print_summary(sim, &def, frames, output);
    }
    snow_fall_free(sim);
    if (frames != NULL) fall_frames_free(frames);
    snow_grid_free(grid);
    return rc;
}
