/* Private to the two PNG writers (render_png.c, export_height.c): libpng's
 * set-up, error handling and clean-up, written once. */
#ifndef SNOW_PNG_WRITE_H
#define SNOW_PNG_WRITE_H

#include <stddef.h>
#include <stdio.h>

#include <png.h>

/* Sets the header and text chunks and writes the info and every row of one
 * image. It may fail only through png_error (which does not return), so it
 * must hold nothing that needs freeing: the job owns all buffers. */
typedef void (*snow_png_body)(png_structp png, png_infop info, void *job);

/* Writes one PNG to `file` by `body`: 1 on success; 0 with libpng's reason
 * in message[size] on any libpng error (warnings are dropped: they never
 * change the pixels). */
int snow_png_write(FILE *file, snow_png_body body, void *job, char *message, size_t size);

#endif
