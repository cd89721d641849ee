/* XDMF sidecar: a small XML file that lets ParaView and VisIt open a scene
 * file's voxel arrays (SPEC section 2) as a uniform grid of cells. */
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

snow_status snow_write_xdmf(const snow_grid *g, const char *h5_path, const char *xmf_path)
{
    SNOW_RETURN_IF(g == NULL || h5_path == NULL, SNOW_ERR_ARGUMENT, "snow_write_xdmf: NULL argument");
    SNOW_FORWARD(snow_check_output_path(xmf_path));
    /* The sidecar names the .h5 relative to itself when both share a folder. */
    const char *slash = strrchr(h5_path, '/');
    const char *h5_name = slash ? slash + 1 : h5_path;
    const char *xslash = strrchr(xmf_path, '/');
    size_t hdir = slash ? (size_t)(slash - h5_path) : 0, xdir = xslash ? (size_t)(xslash - xmf_path) : 0;
    if (hdir != xdir || strncmp(h5_path, xmf_path, hdir) != 0) h5_name = h5_path;

    /* The text is made in memory and written like a scene file: exclusive
     * temporary, mode kept, symlink written through, rename (io_atomic.c). */
    char *text = NULL;
    size_t text_size = 0;
    FILE *f = open_memstream(&text, &text_size);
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
    int bad = ferror(f) != 0;
    bad |= fclose(f) != 0;
    snow_status rc = bad ? snow_fail(SNOW_ERR_NOMEM, "out of memory for the XDMF text")
                         : snow_write_file_atomic(xmf_path, text, text_size);
    free(text);
    if (rc != SNOW_OK) snow_error_prefix("%s", xmf_path);
    return rc;
}
