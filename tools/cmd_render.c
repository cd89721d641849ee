/* snowtool render IN.h5 OUT.png [flags]
 * snowtool render --sequence IN_DIR OUT_DIR [flags]   (every .h5, sorted by name,
 *                                                    -> OUT_DIR/frame_0000.png, ...)
 * Renders snow cover (SPEC section 7) to an 8-bit sRGB PNG, then the file's
 * falling /flakes over it with the flake renderer (SPEC section 6,
 * snow_flake_render_grid) unless --no-flakes; the parameters go into the
 * PNG's Comment chunk. */
#include <errno.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "cli.h"
#include "cli_states.h"
#include "commands.h"

enum { COMMENT_MAX = 4096 };

static int name_index(const char *value, const char *const *names, int count)
{
    for (int i = 0; i < count; ++i)
        if (strcmp(value, names[i]) == 0) return i;
    return -1;
}

typedef struct options {
    const char *camera, *look_at, *sun, *view, *sequence, *movie;
    int no_flakes;
    snow_flake_grid_def flakes;
} options;

static int has_flakes(const snow_grid *grid)
{
    snow_dtype dtype;
    int ndim;
    int64_t shape[4];
    return snow_grid_array(grid, "flakes/position", &dtype, &ndim, shape) != NULL;
}

/* The falling flakes over the snow-cover picture; appends their parameters
 * to the comment. Returns a status. */
static snow_status draw_flakes(const snow_grid *grid, const snow_render_def *def, const options *opt, uint8_t *rgb,
                               char *comment, size_t size, snow_flake_stats *stats)
{
    snow_flake_grid_def f = opt->flakes;
    f.threads = def->threads;
    f.progress = def->progress;
    snow_status st = snow_flake_render_grid(grid, def, &f, rgb, stats);
    if (st != SNOW_OK) return st;
    snow_flake_render_def used;
    st = snow_flake_grid_render_def(def, &f, &used);
    if (st != SNOW_OK) return st;
    size_t at = strlen(comment);
    int n = snprintf(comment + at, size - at, "flake_tc=%.9g\nflake_tg=%.9g\nflake_habit=%s\n", f.tc, f.tg,
                     snow_flake_type_name(used.type));
    if (n > 0 && (size_t)n < size - at) snow_flake_describe(&used, comment + at + n, size - at - (size_t)n);
    return SNOW_OK;
}

/* Renders one scene file to one PNG; `camera_fixed` keeps the camera of the
 * first frame of a sequence. */
static int render_one(const char *input, const char *output, snow_render_def *def, const options *opt,
                      int *camera_fixed, const cli_common *common)
{
    snow_grid *grid = NULL;
    int rc = cli_load("render", input, &grid);
    if (rc != EXIT_OK) return rc;
    static const char *const views[] = {"front", "iso", "top"};
    if (!*camera_fixed) {
        snow_status st = snow_render_view(grid, (snow_render_view_kind)name_index(opt->view, views, 3), def);
        if (st != SNOW_OK) {
            snow_grid_free(grid);
            return cli_report("render", st);
        }
        if (opt->camera) cli_parse_list(opt->camera, 3, def->camera.position);
        if (opt->look_at) cli_parse_list(opt->look_at, 3, def->camera.look_at);
        *camera_fixed = opt->sequence != NULL;
    }
    const char *sun_source = "--sun";
    if (opt->sun == NULL) {
        snow_render_def fresh = snow_render_def_default();
        def->sun_azimuth = fresh.sun_azimuth;
        def->sun_elevation = fresh.sun_elevation;
        sun_source = snow_render_sun_from_history(grid, &def->sun_azimuth, &def->sun_elevation)
                         ? "the melt clock"
                         : "the default morning sun";
    }
    /* Said, not corrected: the picture is what that sun gives (docs/conventions.md). */
    if (def->sun_elevation < 0 && !common->quiet)
        fprintf(stderr,
                "snowtool render: warning: %s: the sun (%s) is %.1f degrees below the horizon, so only the sky lights "
                "the scene and the picture looks like night; --sun AZ,EL sets a daylight sun\n",
                input, sun_source, -def->sun_elevation);
    cli_progress progress;
    cli_progress_init(&progress, common);
    def->progress = cli_progress_hook(&progress);
    size_t bytes = (size_t)def->camera.width * (size_t)def->camera.height * 3;
    uint8_t *rgb = malloc(bytes);
    if (rgb == NULL) {
        snow_grid_free(grid);
        fprintf(stderr, "snowtool render: out of memory for a %d x %d image\n", def->camera.width,
                def->camera.height);
        return EXIT_RUNTIME;
    }
    double started = cli_now();
    snow_status st = snow_render_image(grid, def, rgb);
    cli_progress_done(&progress);
    if (st != SNOW_OK) {
        snow_grid_free(grid);
        free(rgb);
        return cli_report("render", st);
    }
    double seconds = cli_now() - started;
    char comment[COMMENT_MAX];
    int used = snprintf(comment, sizeof comment, "source=%s\nwall_time_s=%.3f\n", input, seconds);
    if (used > 0 && (size_t)used < sizeof comment)
        snow_render_describe(def, comment + used, sizeof comment - (size_t)used);
    int flakes = !opt->no_flakes && has_flakes(grid);
    snow_flake_stats stats = {0, 0, 0, 0};
    double flake_seconds = 0.0;
    if (flakes) {
        started = cli_now();
        st = draw_flakes(grid, def, opt, rgb, comment, sizeof comment, &stats);
        flake_seconds = cli_now() - started;
    }
    snow_grid_free(grid);
    if (st != SNOW_OK) {
        free(rgb);
        return cli_report("render", st);
    }
    st = snow_png_save(output, def->camera.width, def->camera.height, rgb, comment);
    free(rgb);
    if (st != SNOW_OK) {
        fprintf(stderr, "snowtool render: %s\n", snow_last_error());
        return EXIT_RUNTIME;
    }
    if (!common->quiet)
        printf("%s: %d x %d, sun azimuth %.1f elevation %.1f (%s), %d spp, %.2f s\n", output, def->camera.width,
               def->camera.height, def->sun_azimuth, def->sun_elevation, sun_source, def->spp, seconds);
    if (!common->quiet && flakes)
        printf("  flakes: %lld visible (%lld marched, %lld impostors), %.2f s\n", (long long)stats.visible,
               (long long)stats.marched, (long long)stats.impostors, flake_seconds);
    return EXIT_OK;
}

extern char **environ;

/* The sequence's frames as a movie, through ffmpeg into a temporary file
 * beside `movie` that is renamed over it only when ffmpeg succeeded. */
static int encode_movie(const char *out_dir, const char *movie, int quiet)
{
    size_t n = strlen(movie);
    char tmp[4096], pattern[4096];
    const char *ext = n >= 4 ? movie + n - 4 : "";
    if (n + 16 > sizeof tmp) return EXIT_USAGE;
    /* ffmpeg picks the container from the name: keep the extension last. */
    snprintf(tmp, sizeof tmp, "%.*s.tmp-%ld%s", (int)(n - 4), movie, (long)getpid(), ext);
    snprintf(pattern, sizeof pattern, "%s/frame_%%04d.png", out_dir);
    int gif = strcmp(ext, ".gif") == 0;
    /* Even sizes for yuv420p (H.264); GIF gets its own palette. */
    char *argv_mp4[] = {"ffmpeg", "-y", "-loglevel", "error", "-framerate", "8", "-i", pattern, "-vf",
                        "scale=trunc(iw/2)*2:trunc(ih/2)*2", "-pix_fmt", "yuv420p", tmp, NULL};
    char *argv_gif[] = {"ffmpeg", "-y", "-loglevel", "error", "-framerate", "8", "-i", pattern, "-vf",
                        "split[a][b];[a]palettegen[p];[b][p]paletteuse", tmp, NULL};
    pid_t pid;
    int status = 0;
    if (posix_spawnp(&pid, "ffmpeg", NULL, NULL, gif ? argv_gif : argv_mp4, environ) != 0) {
        fprintf(stderr, "snowtool render: --movie needs ffmpeg on the PATH\n");
        return EXIT_RUNTIME;
    }
    if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0 || rename(tmp, movie) != 0) {
        unlink(tmp);
        fprintf(stderr, "snowtool render: ffmpeg could not encode '%s'\n", movie);
        return EXIT_RUNTIME;
    }
    if (!quiet) printf("%s: the frames of %s at 8 frames/s\n", movie, out_dir);
    return EXIT_OK;
}

static int run_sequence(const char *in_dir, const char *out_dir, snow_render_def *def, const options *opt,
                        const cli_common *common)
{
    int count = 0;
    char **frames = cli_list_states(in_dir, &count);
    if (count == 0) {
        fprintf(stderr, "snowtool render: --sequence %s: no .h5 files in that folder\n", in_dir);
        free(frames);
        return EXIT_BAD_INPUT;
    }
    int rc = EXIT_OK, camera_fixed = 0;
    for (int i = 0; i < count && rc == EXIT_OK; ++i) {
        char out[4096];
        snprintf(out, sizeof out, "%s/frame_%04d.png", out_dir, i);
        rc = render_one(frames[i], out, def, opt, &camera_fixed, common);
    }
    cli_free_states(frames, count);
    if (rc == EXIT_OK && opt->movie) rc = encode_movie(out_dir, opt->movie, common->quiet);
    return rc;
}

static snow_status apply_preset(void *def, const char *name) { return snow_render_preset(def, name); }

int cmd_render(int argc, char **argv)
{
    snow_render_def def = snow_render_def_default();
    options opt = {NULL, NULL, NULL, "iso", NULL, NULL, 0, snow_flake_grid_def_default()};
    const cli_flag flags[] = {
        {"--camera", CLI_STRING, &opt.camera, 0, 0, "X,Y,Z", "camera position, m (default: from --view)"},
        {"--look-at", CLI_STRING, &opt.look_at, 0, 0, "X,Y,Z", "point looked at, m (default: from --view)"},
        {"--view", CLI_STRING, &opt.view, 0, 0, "NAME", "camera preset framing the objects: front, iso, top"},
        {"--sun", CLI_STRING, &opt.sun, 0, 0, "AZ,EL",
         "sun azimuth (clockwise from north) and elevation, degrees (default: the melt clock, else 130,30)"},
        {"--sequence", CLI_STRING, &opt.sequence, 0, 0, "IN_DIR",
         "render every .h5 of IN_DIR; the positional argument is then OUT_DIR"},
        {"--movie", CLI_STRING, &opt.movie, 0, 0, "OUT.mp4|OUT.gif",
         "with --sequence: also encode the frames (ffmpeg, 8 frames/s)"},
        {"--no-flakes", CLI_SWITCH, &opt.no_flakes, 0, 0, NULL, "do not draw the file's falling /flakes"},
    };
    /* sun_azimuth and sun_elevation are --sun (absent: the melt clock),
     * threads is --threads, position and look_at --view, --camera and --look-at;
     * the falling flakes' def is --flake-NAME. */
    const cli_params params[] = {
        {snow_render_camera_param_count, snow_render_camera_param, &def.camera, "", " position look_at "},
        {snow_render_param_count, snow_render_param, &def, "", " sun_azimuth sun_elevation threads "},
        {snow_flake_grid_param_count, snow_flake_grid_param, &opt.flakes, "flake-", " threads "},
    };
    const cli_preset preset = {apply_preset, snow_render_preset_count, snow_render_preset_name, &def};
    const cli_command cmd = {"render",
                             "IN.h5 OUT.png [--preset draft|final] [flags]  |  --sequence IN_DIR OUT_DIR [flags]",
                             "Renders the snow cover of a scene (single-scattering volume rendering) to a PNG.",
                             1, 2, flags, (int)(sizeof flags / sizeof flags[0]), 0, params,
                             (int)(sizeof params / sizeof params[0]), &preset};
    cli_common common;
    int rc = cli_parse(&cmd, argc, argv, &common);
    if (rc != EXIT_OK || common.help) return rc;
    int want = opt.sequence ? 1 : 2;
    if (common.positional_count != want) {
        fprintf(stderr, "snowtool render: %s (usage: snowtool render %s)\n",
                opt.sequence ? "--sequence takes one positional argument, OUT_DIR" : "needs IN.h5 and OUT.png",
                cmd.usage);
        return EXIT_USAGE;
    }
    static const char *const views[] = {"front", "iso", "top"};
    if (opt.movie) {
        size_t n = strlen(opt.movie);
        if (!opt.sequence || n < 5 || (strcmp(opt.movie + n - 4, ".mp4") != 0 && strcmp(opt.movie + n - 4, ".gif") != 0)) {
            fprintf(stderr, "snowtool render: --movie '%s' must end in .mp4 or .gif and needs --sequence\n", opt.movie);
            return EXIT_USAGE;
        }
        if ((rc = cli_check_output("render", opt.movie)) != EXIT_OK) return rc;
    }
    if (name_index(opt.view, views, 3) < 0) {
        fprintf(stderr, "snowtool render: --view '%s' is not one of front, iso, top\n", opt.view);
        return EXIT_USAGE;
    }
    double v[3];
    if (opt.camera && !cli_parse_list(opt.camera, 3, v)) {
        fprintf(stderr, "snowtool render: --camera '%s' must be three finite numbers x,y,z (m)\n", opt.camera);
        return EXIT_USAGE;
    }
    if (opt.look_at && !cli_parse_list(opt.look_at, 3, v)) {
        fprintf(stderr, "snowtool render: --look-at '%s' must be three finite numbers x,y,z (m)\n", opt.look_at);
        return EXIT_USAGE;
    }
    if (opt.sun) {
        if (!cli_parse_list(opt.sun, 2, v)) {
            fprintf(stderr, "snowtool render: --sun '%s' must be two numbers azimuth,elevation in degrees\n", opt.sun);
            return EXIT_USAGE;
        }
        def.sun_azimuth = v[0];
        def.sun_elevation = v[1];
        /* The bounds are the table's (sun_azimuth, sun_elevation). */
        if (snow_render_def_validate(&def) != SNOW_OK) {
            fprintf(stderr, "snowtool render: --sun: %s\n", snow_last_error());
            return EXIT_USAGE;
        }
    }
    def.threads = common.threads;
    cli_apply_threads(&common);

    const char *out = common.positional[opt.sequence ? 0 : 1];
    size_t out_len = strlen(out);
    /* The input first: `render in.h5 in.h5` says what is wrong with it. */
    if (!opt.sequence && (rc = cli_check_output_for("render", out, common.positional[0])) != EXIT_OK) return rc;
    if (!opt.sequence && (out_len < 4 || strcasecmp(out + out_len - 4, ".png") != 0)) {
        fprintf(stderr, "snowtool render: %s: render writes PNG only; name the output *.png\n", out);
        return EXIT_USAGE;
    }
    char first[4096];
    snprintf(first, sizeof first, "%s/frame_0000.png", out);
    if (opt.sequence && (rc = cli_prepare_dir("render", "--sequence OUT_DIR", out)) != EXIT_OK) return rc;
    if (opt.sequence && (rc = cli_check_output("render", first)) != EXIT_OK) return rc;
    if (opt.sequence) return run_sequence(opt.sequence, out, &def, &opt, &common);
    int camera_fixed = 0;
    return render_one(common.positional[0], out, &def, &opt, &camera_fixed, &common);
}
