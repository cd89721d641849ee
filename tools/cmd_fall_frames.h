/* Frames of falling flakes for `snowtool fall --frames DIR`, drawn by the
 * library's renderers: the snow cover once (snow_render_image), then every
 * frame the falling flakes over it (snow_flake_render_grid), written with
 * snow_png_save. */
#ifndef SNOWTOOL_CMD_FALL_FRAMES_H
#define SNOWTOOL_CMD_FALL_FRAMES_H

#include <stdint.h>
#include "snow/snow.h"

enum { FALL_FRAME_WIDTH = 480, FALL_FRAME_HEIGHT = 360 }; /* draft frames: quick */

typedef struct fall_frames {
    const char *dir;        /* folder the PNGs go to */
    int every;              /* a frame every this many steps */
    snow_grid *grid;        /* the snowfall's grid: its /flakes arrays are rewritten for every frame */
    const snow_fall *sim;   /* the snowfall drawn (set after snow_fall_create) */
    snow_render_def render; /* camera and sun of every frame */
    snow_flake_grid_def flakes; /* flake parameters; its texel and depth are the ones below */
    snow_flake_texel *texel;/* built once */
    float *depth;           /* [height][width] built once */
    uint8_t *background;    /* [height][width][3] the snow-cover picture */
    uint8_t *image;         /* [height][width][3] scratch */
    int written;
    double background_s;    /* wall time of the snow-cover picture, s */
    double frames_s;        /* wall time of all flake frames (drawing and writing), s */
    char error[4200];       /* why a frame failed (holds a full path) */
} fall_frames;

/* Renders the snow-cover background of `grid` through `view` (front, iso,
 * top) and builds the flake texel of `flakes` (tc, tg). Returns a status;
 * on failure fall_frames_free still has to be called. */
snow_status fall_frames_init(fall_frames *f, snow_grid *grid, const char *dir, int every, int view,
                             const snow_flake_grid_def *flakes, int threads);
void fall_frames_free(fall_frames *f);
/* snow_fall_step_fn: writes DIR/fall_NNNNN.png on every `every`-th step. */
int fall_frames_step(void *user, int64_t step, int64_t flakes, const double *position, const uint8_t *state);

#endif
