/* 8-bit sRGB PNG output through libpng, written atomically: a temporary
 * file beside the target, renamed over it only after a successful close. */
#include <errno.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "png_write.h"
#include "render_internal.h"

/* Everything libpng touches, so the longjmp target needs no volatile locals. */
typedef struct png_job {
    FILE *file;
    int width, height;
    const uint8_t *rgb;
    const char *comment;
    snow_png_failure failure;
} png_job;

static int encode(png_job *job)
{
    png_structp png = snow_png_create_write(&job->failure);
    if (png == NULL) return 0;
    png_infop info = png_create_info_struct(png);
    if (info == NULL || setjmp(job->failure.jump)) {
        png_destroy_write_struct(&png, info ? &info : NULL);
        return 0;
    }
    png_init_io(png, job->file);
    /* zlib level 3 instead of the default 6: a 1280x720 frame is 3 % larger
     * and writes in half the time (0.032 s instead of 0.067 s), which
     * counts against a draft frame's second. The pixels are the same. */
    png_set_compression_level(png, 3);
    png_set_IHDR(png, info, (png_uint_32)job->width, (png_uint_32)job->height, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_text text[2];
    memset(text, 0, sizeof text);
    char software[64];
    snprintf(software, sizeof software, "libsnow %s", snow_version());
    text[0].compression = PNG_TEXT_COMPRESSION_NONE;
    text[0].key = "Software";
    text[0].text = software;
    int count = 1;
    if (job->comment != NULL) {
        text[1].compression = PNG_TEXT_COMPRESSION_zTXt;
        text[1].key = "Comment";
        text[1].text = (char *)job->comment;
        count = 2;
    }
    png_set_text(png, info, text, count);
    png_write_info(png, info);
    for (int y = 0; y < job->height; ++y)
        png_write_row(png, job->rgb + (size_t)y * (size_t)job->width * 3);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return 1;
}

snow_status snow_png_save(const char *path, int width, int height, const uint8_t *rgb, const char *comment)
{
    SNOW_RETURN_IF(path == NULL || rgb == NULL, SNOW_ERR_ARGUMENT, "snow_png_save: NULL argument");
    SNOW_RETURN_IF(width < 1 || width > SNOW_RENDER_SIZE_MAX || height < 1 || height > SNOW_RENDER_SIZE_MAX,
                   SNOW_ERR_ARGUMENT, "snow_png_save: image %d x %d is outside the allowed range 1..%d per axis",
                   width, height, SNOW_RENDER_SIZE_MAX);
    size_t n = strlen(path);
    char *tmp = malloc(n + 16);
    SNOW_RETURN_IF(tmp == NULL, SNOW_ERR_NOMEM, "snow_png_save: out of memory");
    snprintf(tmp, n + 16, "%s.tmp-XXXXXX", path);
    int fd = mkstemp(tmp);
    if (fd < 0) {
        int err = errno;
        free(tmp);
        return snow_fail(SNOW_ERR_IO, "cannot create a temporary file beside '%s': %s", path, strerror(err));
    }
    /* mkstemp makes the file private; a picture is for everyone to read. */
    mode_t mask = umask(0);
    umask(mask);
    fchmod(fd, 0666 & ~mask);
    png_job job;
    memset(&job, 0, sizeof job);
    job.file = fdopen(fd, "wb");
    job.width = width;
    job.height = height;
    job.rgb = rgb;
    job.comment = comment;
    if (job.file == NULL) {
        int err = errno;
        close(fd);
        unlink(tmp);
        free(tmp);
        return snow_fail(SNOW_ERR_IO, "cannot write '%s': %s", path, strerror(err));
    }
    int ok = encode(&job);
    int closed = fclose(job.file) == 0;
    if (!ok || !closed || rename(tmp, path) != 0) {
        int err = errno;
        unlink(tmp);
        free(tmp);
        if (!ok) return snow_fail(SNOW_ERR_IO, "cannot write PNG '%s': %s", path, job.failure.message);
        return snow_fail(SNOW_ERR_IO, "cannot write PNG '%s': %s", path, strerror(err));
    }
    free(tmp);
    return SNOW_OK;
}
