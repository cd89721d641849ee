/* libpng's error set-up for the PNG writers (png_write.h). */
#include <stdio.h>

#include "png_write.h"

static void on_error(png_structp png, png_const_charp msg)
{
    snow_png_failure *f = png_get_error_ptr(png);
    snprintf(f->message, sizeof f->message, "%s", msg);
    longjmp(f->jump, 1);
}

static void on_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg;
}

png_structp snow_png_create_write(snow_png_failure *f)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, f, on_error, on_warning);
    if (png == NULL) snprintf(f->message, sizeof f->message, "libpng could not start");
    return png;
}
