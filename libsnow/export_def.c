/* The export def: its table (include/snow/snowout.h), defaults, checks, formats by extension and the per-format
 * up axis (docs/export.md, "Axes"). */
#include <ctype.h>
#include <string.h>

#include "export_internal.h"
#include "param_internal.h"
#include "snow/io.h"

#define SNOW_PARAM_STRUCT snow_export_def
static const snow_param_info export_params[] = {SNOW_EXPORT_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(export, export_params)
#undef SNOW_PARAM_STRUCT

snow_export_def snow_export_def_default(void)
{
    snow_export_def d;
    memset(&d, 0, sizeof d);
    snow_param_table_defaults(export_params, snow_export_param_count(), &d);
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

snow_status snow_export_def_validate(const snow_export_def *def)
{
    SNOW_CHECK_DEF(def, "snow_export_def");
    SNOW_FORWARD(snow_param_table_check(export_params, snow_export_param_count(), def, "export"));
    SNOW_RETURN_IF(def->faces != 0 && def->faces < 4, SNOW_ERR_ARGUMENT,
                   "export faces = %lld is outside the allowed range 0 (keep all) or 4..%d", (long long)def->faces,
                   (int)SNOW_EXPORT_FACES_MAX);
    SNOW_RETURN_IF(def->faces != 0 && !snow_export_has_decimation(), SNOW_ERR_ARGUMENT,
                   "export faces = %lld needs meshoptimizer, and this libsnow was built without it",
                   (long long)def->faces);
    return SNOW_OK;
}

snow_export_up export_up(const snow_export_def *def, snow_export_format format)
{
    if (def->up != SNOW_UP_DEFAULT) return (snow_export_up)def->up;
    /* glTF 2.0 is y-up by its spec; OBJ has no axis field, and y-up is what
     * its importers (Blender's included) assume by default. */
    return format == SNOW_EXPORT_GLB || format == SNOW_EXPORT_OBJ ? SNOW_UP_Y : SNOW_UP_Z;
}
