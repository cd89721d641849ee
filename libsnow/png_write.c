/* libpng's set-up for the PNG writers (png_write.h). libpng reports errors
 * by longjmp: the setjmp is here, in the frame that outlives `body`, and
 * the message is kept for ours. */
#include <setjmp.h>

#include "png_write.h"

typedef struct png_failure {
    jmp_buf jump;
    char message[160];
} png_failure;

static void on_error(png_structp png, png_const_charp msg)
{
    png_failure *f = png_get_error_ptr(png);
    snprintf(f->message, sizeof f->message, "%s", msg);
    longjmp(f->jump, 1);
}

static void on_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg;
}

int snow_png_write(FILE *file, snow_png_body body, void *job, char *message, size_t size)
{
    png_failure f;
    snprintf(f.message, sizeof f.message, "libpng could not start");
    /* png and info are not changed after setjmp, so they need no volatile. */
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &f, on_error, on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (info == NULL || setjmp(f.jump)) {
        if (png) png_destroy_write_struct(&png, info ? &info : NULL);
        snprintf(message, size, "%s", f.message);
        return 0;
    }
    png_init_io(png, file);
    body(png, info, job);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return 1;
}
