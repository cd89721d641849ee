/* Frames of `snowtool fall --frames DIR`: the real renderers, the same
 * library calls as `snowtool render` (snow cover, then
 * snow_flake_render_grid over it), written by the library's libpng writer.
 * The snow cover does not change during a snowfall, so its picture, the
 * depth buffer and the flake texel are made once. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cmd_fall_frames.h"

snow_status fall_frames_init(fall_frames *f, snow_grid *grid, const char *dir, int every, int view,
                             const snow_flake_grid_def *flakes, int threads)
{
    memset(f, 0, sizeof *f);
    f->dir = dir;
    f->every = every;
    f->grid = grid;
    f->render = snow_render_def_default();
    f->render.camera.width = FALL_FRAME_WIDTH;
    f->render.camera.height = FALL_FRAME_HEIGHT;
    f->render.threads = threads;
    snow_status st = snow_render_view(grid, (snow_render_view_kind)view, &f->render);
    if (st != SNOW_OK) return st;
    snow_render_sun_from_history(grid, &f->render.sun_azimuth, &f->render.sun_elevation);
    f->flakes = *flakes;
    f->flakes.threads = threads;
    size_t pixels = (size_t)FALL_FRAME_WIDTH * FALL_FRAME_HEIGHT;
    f->background = malloc(pixels * 3);
    f->image = malloc(pixels * 3);
    f->depth = malloc(pixels * sizeof *f->depth);
    if (f->background == NULL || f->image == NULL || f->depth == NULL) {
        fprintf(stderr, "snowtool fall: out of memory for %dx%d frames\n", FALL_FRAME_WIDTH, FALL_FRAME_HEIGHT);
        return SNOW_ERR_NOMEM;
    }
    double started = cli_now();
    st = snow_render_image(grid, &f->render, f->background);
    if (st == SNOW_OK) st = snow_flake_depth(grid, &f->render.camera, f->depth);
    if (st == SNOW_OK) st = snow_flake_grid_texel(&f->flakes, &f->texel);
    f->background_s = cli_now() - started;
    f->flakes.texel = f->texel;
    f->flakes.depth = f->depth;
    return st;
}

void fall_frames_free(fall_frames *f)
{
    snow_flake_texel_free(f->texel);
    free(f->background);
    free(f->image);
    free(f->depth);
}

int fall_frames_step(void *user, int64_t step, int64_t flakes, const double *position, const uint8_t *state)
{
    fall_frames *f = user;
    if (step % f->every != 0) return 0;
    double started = cli_now();
    char path[4096];
    snprintf(path, sizeof path, "%s/fall_%05lld.png", f->dir, (long long)(step / f->every));
    memcpy(f->image, f->background, (size_t)FALL_FRAME_WIDTH * FALL_FRAME_HEIGHT * 3);
    (void)flakes, (void)position, (void)state; /* the same state, read through the simulation */
    snow_status st = snow_flake_grid_set_fall(f->grid, f->sim);
    if (st == SNOW_OK) st = snow_flake_render_grid(f->grid, &f->render, &f->flakes, f->image, NULL);
    if (st == SNOW_OK) st = snow_png_save(path, FALL_FRAME_WIDTH, FALL_FRAME_HEIGHT, f->image, NULL);
    f->frames_s += cli_now() - started;
    if (st != SNOW_OK) {
        snprintf(f->error, sizeof f->error, "frame %s: %s", path, snow_last_error());
        return 1;
    }
    f->written++;
    return 0;
}
