/* Frames of falling flakes for `snowtool fall --frames DIR`. */
#ifndef SNOWTOOL_CMD_FALL_FRAMES_H
#define SNOWTOOL_CMD_FALL_FRAMES_H

#include <stdint.h>
#include "snow/snow.h"

/* A side view from the south (x to the right, z up): the scene's solids as a
 * depth-shaded silhouette behind depth-cued flake dots. */
typedef struct fall_frames {
    const char *dir;        /* folder the PNGs go to */
    int every;              /* a frame every this many steps */
    int width, height, scale;
    int nx, ny, nz;
    double d, origin[3];
    uint8_t *background;    /* [height][width][3] */
    int *depth;             /* [nz][nx]: y index of the first solid seen, ny if none */
    uint8_t *image;         /* [height][width][3] scratch */
    int written;
    char error[4200];       /* why a frame could not be written (holds a full path) */
} fall_frames;

/* Prepares the background of `grid`. Returns 0, or -1 (out of memory). */
int fall_frames_init(fall_frames *f, const snow_grid *grid, const char *dir, int every);
void fall_frames_free(fall_frames *f);
/* snow_fall_step_fn: writes DIR/fall_NNNNN.png on every `every`-th step. */
int fall_frames_step(void *user, int64_t step, int64_t flakes, const double *position, const uint8_t *state);

#endif
