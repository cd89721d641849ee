/* Height maps of snow depth (docs/export.md, "Height map"): a 16-bit grey
 * PNG (depth = value * metres_per_unit, the unit in a tEXt chunk) or a
 * 32-bit float TIFF in metres. One pixel per voxel column, seen from above:
 * image row 0 is the north edge (y = ny - 1), column 0 the west edge. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "export_internal.h"
#include "png_write.h"

typedef struct png16_job {
    int width, height;
    const uint16_t *grey;     /* [height][width], row 0 north */
    const char *comment;
    unsigned char *row;       /* width * 2 bytes */
} png16_job;

static void encode16(png_structp png, png_infop info, void *arg)
{
    png16_job *job = arg;
    png_set_IHDR(png, info, (png_uint_32)job->width, (png_uint_32)job->height, 16, PNG_COLOR_TYPE_GRAY,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_text text;
    memset(&text, 0, sizeof text);
    text.compression = PNG_TEXT_COMPRESSION_NONE;
    text.key = "Comment";
    text.text = (char *)job->comment;
    png_set_text(png, info, &text, 1);
    png_write_info(png, info);
    unsigned char *row = job->row;
    for (int y = 0; y < job->height; ++y) {
        /* PNG samples are big-endian. */
        for (int x = 0; x < job->width; ++x) {
            uint16_t v = job->grey[(size_t)y * (size_t)job->width + (size_t)x];
            row[2 * x] = (unsigned char)(v >> 8);
            row[2 * x + 1] = (unsigned char)v;
        }
        png_write_row(png, row);
    }
}

static void put16(unsigned char *p, uint16_t v)
{
    p[0] = (unsigned char)v;
    p[1] = (unsigned char)(v >> 8);
}

static void put32(unsigned char *p, uint32_t v)
{
    put16(p, (uint16_t)v);
    put16(p + 2, (uint16_t)(v >> 16));
}

/* Baseline little-endian TIFF, one strip, no compression, SampleFormat 3
 * (IEEE float): what GDAL, QGIS, Blender and the game-engine terrain
 * importers read. */
static int write_tiff(FILE *f, int width, int height, const float *rows, const char *description)
{
    enum { ENTRIES = 11 };
    size_t desc_len = strlen(description) + 1;
    uint32_t ifd = 8, desc_at = ifd + 2 + ENTRIES * 12 + 4;
    uint32_t data_at = (uint32_t)((desc_at + desc_len + 3) & ~3u);
    uint32_t data_bytes = (uint32_t)width * (uint32_t)height * 4;
    unsigned char head[8] = {'I', 'I', 42, 0, 0, 0, 0, 0};
    put32(head + 4, ifd);
    if (fwrite(head, 1, 8, f) != 8) return 0;
    /* Tags in ascending order: tag, type (3 SHORT, 4 LONG, 2 ASCII), count, value. */
    const uint32_t tags[ENTRIES][4] = {
        {256, 4, 1, (uint32_t)width}, {257, 4, 1, (uint32_t)height}, {258, 3, 1, 32},
        {259, 3, 1, 1},               {262, 3, 1, 1},                {270, 2, (uint32_t)desc_len, desc_at},
        {273, 4, 1, data_at},         {277, 3, 1, 1},                {278, 4, 1, (uint32_t)height},
        {279, 4, 1, data_bytes},      {339, 3, 1, 3},
    };
    unsigned char entry[12], count[2];
    put16(count, ENTRIES);
    if (fwrite(count, 1, 2, f) != 2) return 0;
    for (int e = 0; e < ENTRIES; ++e) {
        memset(entry, 0, sizeof entry);
        put16(entry, (uint16_t)tags[e][0]);
        put16(entry + 2, (uint16_t)tags[e][1]);
        put32(entry + 4, tags[e][2]);
        if (tags[e][1] == 3) put16(entry + 8, (uint16_t)tags[e][3]);
        else put32(entry + 8, tags[e][3]);
        if (fwrite(entry, 1, 12, f) != 12) return 0;
    }
    unsigned char next[4] = {0, 0, 0, 0};
    if (fwrite(next, 1, 4, f) != 4 || fwrite(description, 1, desc_len, f) != desc_len) return 0;
    for (uint32_t p = desc_at + (uint32_t)desc_len; p < data_at; ++p)
        if (fputc(0, f) == EOF) return 0;
    for (size_t i = 0; i < (size_t)width * (size_t)height; ++i) {
        uint32_t v;
        memcpy(&v, &rows[i], 4);
        unsigned char b[4];
        put32(b, v);
        if (fwrite(b, 1, 4, f) != 4) return 0;
    }
    return 1;
}

snow_status export_write_height(const char *path, snow_export_format format, const snow_grid *grid,
                                const float *depth, double metres_per_unit, double *unit_used)
{
    int nx, ny, nz;
    snow_grid_shape(grid, &nx, &ny, &nz);
    SNOW_RETURN_IF(format == SNOW_EXPORT_HEIGHT_TIFF && (int64_t)nx * ny * 4 > (int64_t)UINT32_MAX - 4096,
                   SNOW_ERR_LIMIT, "export: a %d x %d height map is too large for a baseline TIFF", nx, ny);
    size_t n = (size_t)nx * (size_t)ny;
    double deepest = 0.0;
    for (size_t i = 0; i < n; ++i) deepest = depth[i] > deepest ? depth[i] : deepest;
    double unit = format == SNOW_EXPORT_HEIGHT_TIFF ? 1.0
                                                    : (metres_per_unit > 0.0 ? metres_per_unit
                                                                             : (deepest > 0.0 ? deepest / 65535.0
                                                                                              : 1.0 / 65535.0));
    SNOW_RETURN_IF(format == SNOW_EXPORT_HEIGHT_PNG && deepest / unit > 65535.5, SNOW_ERR_ARGUMENT,
                   "export: metres_per_unit = %.9g is too small for the deepest snow (%.9g m): at least %.9g",
                   metres_per_unit, deepest, deepest / 65535.0);
    char comment[512];
    double origin[3];
    snow_grid_origin(grid, origin);
    snprintf(comment, sizeof comment,
             "libsnow %s snow depth; metres_per_unit=%.9g; pixel_size_m=%.9g; origin_m=%.9g,%.9g; "
             "row 0 = north (y max), column 0 = west (x min)",
             snow_version(), unit, snow_grid_voxel_size(grid), origin[0], origin[1]);
    if (unit_used) *unit_used = unit;
    /* Rows flipped to north-up. */
    void *rows = malloc(n * (format == SNOW_EXPORT_HEIGHT_TIFF ? sizeof(float) : sizeof(uint16_t)));
    SNOW_RETURN_IF(rows == NULL, SNOW_ERR_NOMEM, "export: out of memory for the height map");
    for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) {
            size_t from = (size_t)y * (size_t)nx + (size_t)x, to = (size_t)(ny - 1 - y) * (size_t)nx + (size_t)x;
            if (format == SNOW_EXPORT_HEIGHT_TIFF) ((float *)rows)[to] = depth[from];
            else ((uint16_t *)rows)[to] = (uint16_t)lround(depth[from] / unit);
        }
    export_file out;
    snow_status rc = export_file_open(&out, path);
    if (rc != SNOW_OK) {
        free(rows);
        return rc;
    }
    int ok;
    if (format == SNOW_EXPORT_HEIGHT_TIFF) {
        ok = write_tiff(out.f, nx, ny, rows, comment);
    } else {
        png16_job job;
        memset(&job, 0, sizeof job);
        job.width = nx;
        job.height = ny;
        job.grey = rows;
        job.comment = comment;
        job.row = malloc((size_t)nx * 2);
        char why[160];
        ok = job.row != NULL && snow_png_write(out.f, encode16, &job, why, sizeof why);
        free(job.row);
    }
    free(rows);
    if (!ok) {
        export_file_commit(&out, 0);
        return snow_fail(SNOW_ERR_IO, "export: writing the height map '%s' failed", path);
    }
    return export_file_commit(&out, 1);
}
