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

/* The preset must be applied before the other flags override it. */
static const char *find_preset(int argc, char **argv)
{
    for (int i = 0; i < argc; ++i) {
        if (strcmp(argv[i], "--") == 0) return NULL;
        if (strcmp(argv[i], "--preset") == 0) return i + 1 < argc ? argv[i + 1] : NULL;
        if (strncmp(argv[i], "--preset=", 9) == 0) return argv[i] + 9;
    }
    return NULL;
}

int cmd_fall(int argc, char **argv)
{
    snow_fall_def def = snow_fall_def_default();
    const char *preset = find_preset(argc, argv);
    if (preset != NULL && snow_fall_def_preset(&def, preset) != SNOW_OK) {
        fprintf(stderr, "snowtool fall: --preset %s is unknown (allowed: calm, storm)\n", preset);
        return EXIT_USAGE;
    }
    const char *integrator = snow_fall_integrator_name(def.integrator);
    const char *frames_dir = NULL, *view = "iso";
    snow_flake_grid_def flake_def = snow_flake_grid_def_default();
    uint64_t seed = def.seed;
    int no_respawn = 0, log_profile = 0, frame_every = 10;
    const cli_flag flags[] = {
        {"--preset", CLI_STRING, &preset, 0, 0, "NAME", "calm (thesis Fig. 3) or storm (Fig. 4), applied first"},
        {"--flakes", CLI_INT, &def.flakes, 1, SNOW_FALL_FLAKES_MAX, "N", "number of flakes"},
        {"--steps", CLI_INT, &def.steps, 0, 2147483647, "K", "time steps"},
        {"--dt", CLI_DOUBLE, &def.dt, 1e-9, 1e4, "S", "time step in seconds"},
        {"--integrator", CLI_STRING, &integrator, 0, 0, "NAME", "euler, semi-implicit, exponential or rk4"},
        {"--seed", CLI_SEED, &seed, 0, 0, "S", "random seed"},
        {"--mass", CLI_DOUBLE, &def.mass, 1e-15, 1e3, "M", "flake mass in kg"},
        {"--drag", CLI_DOUBLE, &def.drag, 1e-15, 1e3, "C", "drag coefficient in kg/s (terminal speed M g / C)"},
        {"--gravity", CLI_DOUBLE, &def.gravity, 0, 1e3, "G", "gravity in m/s^2"},
        {"--random", CLI_DOUBLE, &def.random_force, 0, 1e3, "SIGMA",
         "random force: per-step std SIGMA/sqrt(dt), N s^0.5"},
        {"--wind", CLI_VEC3, def.wind, -1000, 1000, "WX,WY,WZ", "laminar wind in m/s"},
        {"--log-profile", CLI_SWITCH, &log_profile, 0, 0, NULL, "logarithmic height profile of the horizontal wind"},
        {"--roughness", CLI_DOUBLE, &def.roughness, 1e-9, 1e3, "Z0", "log profile roughness length in m"},
        {"--reference-height", CLI_DOUBLE, &def.reference_height, 1e-9, 1e6, "H",
         "log profile: height above the grid bottom where the wind is --wind, m"},
        {"--vortices", CLI_INT, &def.vortices, 0, SNOW_FALL_VORTICES_MAX, "N", "target vortex population (0 = laminar only)"},
        {"--radius-min", CLI_DOUBLE, &def.radius_min, 1e-6, 1e4, "R", "core radius of a new vortex, min, m"},
        {"--radius-max", CLI_DOUBLE, &def.radius_max, 1e-6, 1e4, "R", "core radius of a new vortex, max, m"},
        {"--speed-min", CLI_DOUBLE, &def.speed_min, 1e-9, 1e3, "V", "peak speed of a new vortex, min, m/s"},
        {"--speed-max", CLI_DOUBLE, &def.speed_max, 1e-9, 1e3, "V", "peak speed of a new vortex, max, m/s"},
        {"--window", CLI_DOUBLE, &def.window, 1.5, 10, "K", "a vortex acts within K core radii"},
        {"--decay", CLI_DOUBLE, &def.decay, 0, 1e3, "RATE", "vortex angular speed decay rate, 1/s (> growth)"},
        {"--growth", CLI_DOUBLE, &def.growth, 0, 1e3, "RATE", "vortex radius growth rate, 1/s"},
        {"--death-speed", CLI_DOUBLE, &def.death_speed, 0, 1e3, "V", "a vortex dies below this peak speed, m/s"},
        {"--start", CLI_VEC3, def.start, -1e6, 1e6, "X,Y,Z", "every flake starts here (m) instead of at random"},
        {"--velocity", CLI_VEC3, def.velocity, -1000, 1000, "VX,VY,VZ",
         "every flake starts with this velocity (m/s) instead of wind + terminal fall"},
        {"--no-respawn", CLI_SWITCH, &no_respawn, 0, 0, NULL, "landed and lost flakes stay (no steady snowfall)"},
        {"--allow-unstable", CLI_SWITCH, &def.allow_unstable, 0, 0, NULL,
         "run euler/rk4 beyond their stability limit anyway"},
        {"--frames", CLI_STRING, &frames_dir, 0, 0, "DIR",
         "write a 480x360 PNG every --frame-every steps: the snow cover with the falling flakes rendered over it"},
        {"--frame-every", CLI_INT, &frame_every, 1, 1000000, "N", "steps between frames"},
        {"--view", CLI_STRING, &view, 0, 0, "NAME", "frames: camera preset framing the objects: front, iso, top"},
        {"--flake-tc", CLI_DOUBLE, &flake_def.tc, -100, 100, "C", "frames: cloud temperature, flake habit (Nakaya)"},
        {"--flake-tg", CLI_DOUBLE, &flake_def.tg, -100, 100, "C", "frames: ground air temperature (> 0: wet aggregates)"},
        {"--flake-radius", CLI_DOUBLE, &flake_def.radius, 1e-4, 1, "M", "frames: flake radius, m"},
        {"--shutter", CLI_DOUBLE, &flake_def.shutter, 0, 10, "S", "frames: motion blur shutter time, s (0: none)"},
    };
    const cli_command cmd = {"fall", "IN.h5 OUT.h5 [flags]",
                             "Lets snow fall through a wind of laminar flow and Rankine vortices (SPEC 3).", 2, 2,
                             flags, (int)(sizeof flags / sizeof flags[0]), 0};
    cli_common common;
    int rc = cli_parse(&cmd, argc, argv, &common);
    if (rc != EXIT_OK || common.help) return rc;
    def.integrator = snow_fall_integrator_parse(integrator);
    if (def.integrator < 0) {
        fprintf(stderr, "snowtool fall: --integrator %s is unknown (allowed: euler, semi-implicit, exponential, rk4)\n",
                integrator);
        return EXIT_USAGE;
    }
    static const char *const views[] = {"front", "iso", "top"};
    int view_kind = -1;
    for (int i = 0; i < 3; ++i)
        if (strcmp(view, views[i]) == 0) view_kind = i;
    if (view_kind < 0) {
        fprintf(stderr, "snowtool fall: --view '%s' is not one of front, iso, top\n", view);
        return EXIT_USAGE;
    }
    def.seed = seed;
    def.respawn = !no_respawn;
    def.wind_profile = log_profile ? SNOW_FALL_PROFILE_LOG : SNOW_FALL_PROFILE_UNIFORM;
    def.use_start = has_flag(argc, argv, "--start");
    def.use_velocity = has_flag(argc, argv, "--velocity");
    const char *input = common.positional[0], *output = common.positional[1];
    rc = cli_check_output("fall", output);
    if (rc != EXIT_OK) return rc;
    if (frames_dir != NULL && (rc = cli_prepare_dir("fall", "--frames", frames_dir)) != EXIT_OK) return rc;
    cli_apply_threads(&common);

    snow_grid *grid = NULL;
    rc = cli_load("fall", input, &grid);
    if (rc != EXIT_OK) return rc;
    double started = cli_now();
    fall_frames frames;
    int use_frames = frames_dir != NULL;
    if (use_frames) {
        snow_status fst = fall_frames_init(&frames, grid, frames_dir, frame_every, view_kind, &flake_def,
                                           common.threads);
        if (fst != SNOW_OK) {
            rc = fst == SNOW_ERR_NOMEM ? EXIT_RUNTIME : cli_report("fall", fst);
            fall_frames_free(&frames);
            snow_grid_free(grid);
            return rc == EXIT_BAD_INPUT ? EXIT_RUNTIME : rc;
        }
        def.on_step = fall_frames_step;
        def.on_step_user = &frames;
    }
    cli_progress progress;
    cli_progress_init(&progress, &common);
    def.progress = cli_progress_hook(&progress);
    snow_fall *sim = NULL;
    snow_status st = snow_fall_create(grid, &def, &sim);
    if (use_frames) frames.sim = sim;
    if (st == SNOW_OK && use_frames &&
        fall_frames_step(&frames, 0, snow_fall_flake_count(sim), snow_fall_positions(sim), snow_fall_states(sim)) != 0)
        st = SNOW_ERR_STATE;
    if (st == SNOW_OK) st = snow_fall_advance(sim, def.steps);
    cli_progress_done(&progress);
    if (st == SNOW_OK) st = snow_fall_store(sim, grid, cli_now() - started);
    if (st == SNOW_OK) st = snow_grid_save(grid, output);
    if (st != SNOW_OK) {
        if (use_frames && frames.error[0] != '\0') {
            fprintf(stderr, "snowtool fall: %s\n", frames.error);
            rc = EXIT_RUNTIME;
        } else {
            rc = cli_report("fall", st);
            /* The input was read already: an I/O failure now is the output's. */
            if (rc == EXIT_BAD_INPUT) rc = EXIT_RUNTIME;
        }
    } else if (!common.quiet) {
        double h_var, drift;
        snow_fall_summary(sim, &h_var, &drift);
        /* Landings and losses are events: with respawn a flake that lands
         * or leaves starts again at the top, so they exceed the flake count. */
        printf("%s: %lld flakes, %d steps of %g s (%s); events over the run: %lld landings, %lld exits from the "
               "grid%s; %d vortices at the end; horizontal velocity variance %.4g m^2/s^2, landing drift rms %.4g m",
               output, (long long)snow_fall_flake_count(sim), def.steps, def.dt,
               snow_fall_integrator_name(def.integrator), (long long)snow_fall_landing_count(sim),
               (long long)snow_fall_lost_count(sim), def.respawn ? " (each flake respawned at the top)" : "",
               snow_fall_vortices(sim, NULL, 0), h_var, drift);
        if (use_frames)
            printf(", %d frames in %s (background %.2f s, %.1f ms per frame)", frames.written, frames_dir,
                   frames.background_s, frames.written ? 1e3 * frames.frames_s / frames.written : 0.0);
        printf("\n");
    }
    snow_fall_free(sim);
    if (use_frames) fall_frames_free(&frames);
    snow_grid_free(grid);
    return rc;
}
