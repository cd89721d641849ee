/* XDMF sidecar: a small XML file that lets ParaView and VisIt open a scene
 * file's voxel arrays (SPEC section 2) as a uniform grid of cells. */
/* realpath is XSI, beyond the project's _POSIX_C_SOURCE. */
#define _XOPEN_SOURCE 700
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "io_common.h"

static void write_attribute(FILE *f, const char *name, const char *number_type, int precision,
                            const snow_grid *g, const char *h5_name)
{
    fprintf(f,
            "      <Attribute Name=\"%s\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
            "        <DataItem Dimensions=\"%d %d %d\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">%s:/voxels/%s</DataItem>\n"
            "      </Attribute>\n",
            name, g->nz, g->ny, g->nx, number_type, precision, h5_name, name);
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

snow_status snow_write_xdmf(const snow_grid *g, const char *h5_path, const char *xmf_path)
{
    SNOW_RETURN_IF(g == NULL || h5_path == NULL, SNOW_ERR_ARGUMENT, "snow_write_xdmf: NULL argument");
    SNOW_FORWARD(snow_check_output_path(xmf_path));
    /* XDMF readers resolve the .h5 against the .xmf's folder, not the
     * working directory: name it relative to that folder. */
    char *h5_name = NULL;
    SNOW_FORWARD(relative_to_folder_of(xmf_path, h5_path, &h5_name));

    /* The text is made in memory and written like a scene file: exclusive
     * temporary, mode kept, symlink written through, rename (io_atomic.c). */
    char *text = NULL;
    size_t text_size = 0;
    FILE *f = open_memstream(&text, &text_size);
    if (f == NULL) free(h5_name);
    SNOW_RETURN_IF(f == NULL, SNOW_ERR_NOMEM, "%s: out of memory for the XDMF text", xmf_path);
    double d = g->voxel_size;
    fprintf(f,
            "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n"
            "    <Grid Name=\"scene\" GridType=\"Uniform\">\n"
            "      <Time Value=\"%.17g\"/>\n"
            "      <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"%d %d %d\"/>\n"
            "      <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
            "        <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">%.17g %.17g %.17g</DataItem>\n"
            "        <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">%.17g %.17g %.17g</DataItem>\n"
            "      </Geometry>\n",
            g->time, g->nz + 1, g->ny + 1, g->nx + 1, g->origin[2], g->origin[1], g->origin[0], d, d, d);
    write_attribute(f, "material", "UChar", 1, g, h5_name);
    if (g->temperature) write_attribute(f, "temperature", "Float", 4, g, h5_name);
    if (g->deposit_step) write_attribute(f, "deposit_step", "UInt", 4, g, h5_name);
    fprintf(f, "    </Grid>\n  </Domain>\n</Xdmf>\n");
    free(h5_name);
    int bad = ferror(f) != 0;
    bad |= fclose(f) != 0;
    snow_status rc = bad ? snow_fail(SNOW_ERR_NOMEM, "out of memory for the XDMF text")
                         : snow_write_file_atomic(xmf_path, text, text_size);
    free(text);
    if (rc != SNOW_OK) snow_error_prefix("%s", xmf_path);
    return rc;
}
