/* Private to the two PNG writers (render_png.c, export_height.c): libpng's
 * error and warning handlers, set up once. */
#ifndef SNOW_PNG_WRITE_H
#define SNOW_PNG_WRITE_H

#include <setjmp.h>

#include <png.h>

/* libpng reports errors by longjmp; the message is kept for ours. */
typedef struct snow_png_failure {
    jmp_buf jump;
    char message[160];
} snow_png_failure;

/* A libpng write struct whose errors copy their text to f->message and
 * longjmp to f->jump, and whose warnings are dropped (they never change the
 * pixels). The caller setjmp()s f->jump before its first libpng call, in its
 * own frame: a longjmp cannot return into a frame that has ended. NULL, with
 * f->message set, when libpng cannot start. */
png_structp snow_png_create_write(snow_png_failure *f);

#endif
