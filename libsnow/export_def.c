/* The export def: defaults, checks, formats by extension and the per-format
 * up axis (docs/export.md, "Axes"). */
#include <ctype.h>
#include <string.h>

#include "export_internal.h"
#include "snow/io.h"

snow_export_def snow_export_def_default(void)
{
    snow_export_def d;
    memset(&d, 0, sizeof d);
    d.format = SNOW_EXPORT_AUTO;
    d.up = SNOW_UP_DEFAULT;
    d.smoothing = 1.25; /* the renderer's default (snow_render_def_default) */
    d.faces = 0;
    d.objects = 0;
    d.attributes = 1;
    d.metres_per_unit = 0.0;
    d.threads = 0;
    d.cookie = SNOW_COOKIE;
    return d;
}

static int ends_with(const char *path, const char *ext)
{
    size_t n = strlen(path), e = strlen(ext);
    if (n <= e) return 0;
    for (size_t i = 0; i < e; ++i)
        if (tolower((unsigned char)path[n - e + i]) != ext[i]) return 0;
    return 1;
}

snow_export_format snow_export_format_of(const char *path)
{
    static const struct {
        const char *ext;
        snow_export_format format;
    } table[] = {
        {".ply", SNOW_EXPORT_PLY}, {".obj", SNOW_EXPORT_OBJ}, {".glb", SNOW_EXPORT_GLB},
        {".stl", SNOW_EXPORT_STL}, {".vdb", SNOW_EXPORT_VDB}, {".png", SNOW_EXPORT_HEIGHT_PNG},
        {".tif", SNOW_EXPORT_HEIGHT_TIFF}, {".tiff", SNOW_EXPORT_HEIGHT_TIFF},
    };
    if (path == NULL) return SNOW_EXPORT_AUTO;
    for (size_t i = 0; i < sizeof table / sizeof table[0]; ++i)
        if (ends_with(path, table[i].ext)) return table[i].format;
    return SNOW_EXPORT_AUTO;
}

snow_status export_check_def(const snow_export_def *def)
{
    SNOW_CHECK_DEF(def, "snow_export_def");
    SNOW_RETURN_IF(def->format < SNOW_EXPORT_AUTO || def->format > SNOW_EXPORT_HEIGHT_TIFF, SNOW_ERR_ARGUMENT,
                   "export: format = %d is not a snow_export_format (0..7)", (int)def->format);
    SNOW_RETURN_IF(def->up < SNOW_UP_DEFAULT || def->up > SNOW_UP_Y, SNOW_ERR_ARGUMENT,
                   "export: up = %d is not a snow_export_up (0 default, 1 z, 2 y)", (int)def->up);
    SNOW_FORWARD(snow_check_range("export", "smoothing", def->smoothing, 0.0, 3.0, " voxels"));
    SNOW_RETURN_IF(def->faces != 0 && (def->faces < 4 || def->faces > SNOW_EXPORT_FACES_MAX), SNOW_ERR_ARGUMENT,
                   "export: faces = %lld is outside the allowed range 0 (keep all) or 4..%d", (long long)def->faces,
                   (int)SNOW_EXPORT_FACES_MAX);
    SNOW_RETURN_IF(def->faces != 0 && !snow_export_has_decimation(), SNOW_ERR_ARGUMENT,
                   "export: faces = %lld needs meshoptimizer, and this libsnow was built without it",
                   (long long)def->faces);
    SNOW_RETURN_IF(def->objects != 0 && def->objects != 1, SNOW_ERR_ARGUMENT, "export: objects = %d is not 0 or 1",
                   def->objects);
    SNOW_RETURN_IF(def->attributes != 0 && def->attributes != 1, SNOW_ERR_ARGUMENT,
                   "export: attributes = %d is not 0 or 1", def->attributes);
    SNOW_FORWARD(snow_check_range("export", "metres_per_unit", def->metres_per_unit, 0.0, 1e3, " m"));
    SNOW_RETURN_IF(def->threads < 0, SNOW_ERR_ARGUMENT, "export: threads = %d must be >= 0 (0 = OpenMP's default)",
                   def->threads);
    return SNOW_OK;
}

snow_export_up export_up(const snow_export_def *def, snow_export_format format)
{
    if (def->up != SNOW_UP_DEFAULT) return def->up;
    /* glTF 2.0 is y-up by its spec; OBJ has no axis field, and y-up is what
     * its importers (Blender's included) assume by default. */
    return format == SNOW_EXPORT_GLB || format == SNOW_EXPORT_OBJ ? SNOW_UP_Y : SNOW_UP_Z;
}
