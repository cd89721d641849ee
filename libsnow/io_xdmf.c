/* XDMF sidecar: a small XML file that lets ParaView and VisIt open a scene
 * file's voxel arrays (SPEC section 2) as a uniform grid of cells. */
/* realpath is XSI, beyond the project's _POSIX_C_SOURCE. */
#define _XOPEN_SOURCE 700
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "io_common.h"
#include "snow/snowout.h"

/* What the XML says of one scene file: its box, time and voxel arrays. */
typedef struct grid_info {
    int nx, ny, nz, temperature, deposit_step;
    double time, voxel_size, origin[3];
} grid_info;

static grid_info info_of(const snow_grid *g)
{
    return (grid_info){g->nx, g->ny, g->nz, g->temperature != NULL, g->deposit_step != NULL,
                       g->time, g->voxel_size, {g->origin[0], g->origin[1], g->origin[2]}};
}

static void write_attribute(FILE *f, const char *name, const char *number_type, int precision,
                            const grid_info *g, const char *h5_name, int indent)
{
    const char *pad = "        ";
    fprintf(f,
            "%.*s  <Attribute Name=\"%s\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
            "%.*s    <DataItem Dimensions=\"%d %d %d\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">%s:/voxels/%s</DataItem>\n"
            "%.*s  </Attribute>\n",
            indent, pad, name, indent, pad, g->nz, g->ny, g->nx, number_type, precision, h5_name, name, indent, pad);
}

/* The absolute, symlink-free form of `path`'s folder joined with its last
 * component (the file itself need not exist). */
static char *absolute(const char *path)
{
    const char *slash = strrchr(path, '/');
    char *dir = slash == NULL ? strdup(".") : (slash == path ? strdup("/") : strndup(path, (size_t)(slash - path)));
    if (dir == NULL) return NULL;
    char *real = realpath(dir, NULL);
    free(dir);
    if (real == NULL) return NULL;
    const char *base = slash ? slash + 1 : path;
    size_t n = strlen(real) + strlen(base) + 2;
    char *out = malloc(n);
    if (out != NULL) snprintf(out, n, "%s/%s", strcmp(real, "/") == 0 ? "" : real, base);
    free(real);
    return out;
}

/* `target` as a path relative to the folder of `from` (both made absolute). */
static snow_status relative_to_folder_of(const char *from, const char *target, char **out)
{
    *out = NULL;
    char *a = absolute(from), *b = absolute(target);
    if (a == NULL || b == NULL) {
        free(a);
        free(b);
        return snow_fail(SNOW_ERR_IO, "snow_write_xdmf: cannot resolve the folders of '%s' and '%s'", from, target);
    }
    /* Longest common folder prefix, at a '/' boundary. */
    size_t common = 0;
    for (size_t i = 0; a[i] && a[i] == b[i]; ++i)
        if (a[i] == '/') common = i + 1;
    size_t ups = 0;
    for (const char *p = a + common; *p; ++p) ups += *p == '/';
    size_t n = 3 * ups + strlen(b + common) + 1;
    char *rel = malloc(n);
    if (rel != NULL) {
        rel[0] = '\0';
        for (size_t k = 0; k < ups; ++k) strcat(rel, "../");
        strcat(rel, b + common);
    }
    free(a);
    free(b);
    SNOW_RETURN_IF(rel == NULL, SNOW_ERR_NOMEM, "out of memory");
    *out = rel;
    return SNOW_OK;
}

/* One uniform grid: the file's time, its box and its voxel arrays as cell
 * data. `indent` is the grid's depth in the XML, two spaces a level. */
static void write_grid(FILE *f, const grid_info *g, const char *h5_name, const char *name, int indent)
{
    const char *pad = "        ";
    int n = 2 * indent;
    double d = g->voxel_size;
    fprintf(f,
            "%.*s<Grid Name=\"%s\" GridType=\"Uniform\">\n"
            "%.*s  <Time Value=\"%.17g\"/>\n"
            "%.*s  <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"%d %d %d\"/>\n"
            "%.*s  <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
            "%.*s    <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">%.17g %.17g %.17g</DataItem>\n"
            "%.*s    <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">%.17g %.17g %.17g</DataItem>\n"
            "%.*s  </Geometry>\n",
            n, pad, name, n, pad, g->time, n, pad, g->nz + 1, g->ny + 1, g->nx + 1, n, pad, n, pad, g->origin[2],
            g->origin[1], g->origin[0], n, pad, d, d, d, n, pad);
    write_attribute(f, "material", "UChar", 1, g, h5_name, n);
    if (g->temperature) write_attribute(f, "temperature", "Float", 4, g, h5_name, n);
    if (g->deposit_step) write_attribute(f, "deposit_step", "UInt", 4, g, h5_name, n);
    fprintf(f, "%.*s</Grid>\n", n, pad);
}

/* Writes the text gathered in `out` to `xmf_path` like a scene file:
 * exclusive temporary, mode kept, symlink written through, rename
 * (snow_output_commit, io_atomic.c). */
static snow_status finish(snow_output *out, int ok, const char *xmf_path)
{
    snow_status rc = snow_output_commit(out, ok, xmf_path);
    if (rc != SNOW_OK) snow_error_prefix("%s", xmf_path);
    return rc;
}

static const char *HEAD = "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n";
static const char *TAIL = "  </Domain>\n</Xdmf>\n";

snow_status snow_write_xdmf(const snow_grid *g, const char *h5_path, const char *xmf_path)
{
    SNOW_RETURN_IF(g == NULL || h5_path == NULL, SNOW_ERR_ARGUMENT, "snow_write_xdmf: NULL argument");
    SNOW_FORWARD(snow_check_output_path(xmf_path));
    /* XDMF readers resolve the .h5 against the .xmf's folder, not the
     * working directory: name it relative to that folder. */
    char *h5_name = NULL;
    SNOW_FORWARD(relative_to_folder_of(xmf_path, h5_path, &h5_name));
    snow_output out;
    snow_status rc = snow_output_open(&out);
    if (rc != SNOW_OK) {
        free(h5_name);
        snow_error_prefix("%s", xmf_path);
        return rc;
    }
    fputs(HEAD, out.f);
    const grid_info info = info_of(g);
    write_grid(out.f, &info, h5_name, "scene", 2);
    fputs(TAIL, out.f);
    free(h5_name);
    return finish(&out, 1, xmf_path);
}

/* A state of a temporal collection: its path and time. */
typedef struct series_item {
    const char *path;
    grid_info info;
    int index;
} series_item;

static int by_time(const void *a, const void *b)
{
    const series_item *x = a, *y = b;
    if (x->info.time != y->info.time) return x->info.time < y->info.time ? -1 : 1;
    return x->index - y->index; /* stable: qsort is not */
}

/* The last path component without its extension, XML-safe: the grid's name. */
static void grid_name(const char *path, char *out, size_t size)
{
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    size_t k = 0;
    for (; *base && *base != '.' && k + 1 < size; ++base)
        out[k++] = (*base == '<' || *base == '>' || *base == '&' || *base == '"') ? '_' : *base;
    out[k] = '\0';
}

snow_status snow_write_xdmf_series(const char *const *h5_paths, int count, const char *xmf_path)
{
    SNOW_RETURN_IF(h5_paths == NULL || xmf_path == NULL, SNOW_ERR_ARGUMENT, "snow_write_xdmf_series: NULL argument");
    SNOW_RETURN_IF(count < 1, SNOW_ERR_ARGUMENT, "snow_write_xdmf_series: %d scene files; at least 1", count);
    SNOW_FORWARD(snow_check_output_path(xmf_path));
    series_item *items = calloc((size_t)count, sizeof *items);
    SNOW_RETURN_IF(items == NULL, SNOW_ERR_NOMEM, "%s: out of memory for %d states", xmf_path, count);
    /* Every file loads (validated like any input), one at a time in memory. */
    snow_status rc = SNOW_OK;
    for (int i = 0; i < count && rc == SNOW_OK; ++i) {
        snow_grid *g = NULL;
        rc = snow_grid_load(h5_paths[i], NULL, &g);
        if (rc != SNOW_OK) break;
        items[i] = (series_item){h5_paths[i], info_of(g), i};
        snow_grid_free(g);
    }
    /* ParaView plays the collection in time order and keeps one grid per
     * time: order by time, refuse two states at one time. */
    if (rc == SNOW_OK) qsort(items, (size_t)count, sizeof *items, by_time);
    for (int i = 1; i < count && rc == SNOW_OK; ++i)
        if (items[i].info.time == items[i - 1].info.time)
            rc = snow_fail(SNOW_ERR_FORMAT,
                           "%s: '%s' and '%s' are both at time %.17g s: a temporal collection needs one state a time",
                           xmf_path, items[i - 1].path, items[i].path, items[i].info.time);
    snow_output out = {NULL, NULL, 0};
    if (rc == SNOW_OK) {
        rc = snow_output_open(&out);
        if (rc != SNOW_OK) snow_error_prefix("%s", xmf_path);
    }
    FILE *f = out.f;
    if (rc == SNOW_OK) {
        fputs(HEAD, f);
        fputs("    <Grid Name=\"states\" GridType=\"Collection\" CollectionType=\"Temporal\">\n", f);
    }
    for (int i = 0; i < count && rc == SNOW_OK; ++i) {
        char *h5_name = NULL;
        rc = relative_to_folder_of(xmf_path, items[i].path, &h5_name);
        if (rc == SNOW_OK) {
            char name[256];
            grid_name(items[i].path, name, sizeof name);
            write_grid(f, &items[i].info, h5_name, name, 3);
        }
        free(h5_name);
    }
    free(items);
    if (f == NULL) return rc;
    if (rc != SNOW_OK) {
        finish(&out, 0, xmf_path); /* frees; the first failure's message stands */
        return rc;
    }
    fputs("    </Grid>\n", f);
    fputs(TAIL, f);
    return finish(&out, 1, xmf_path);
}
