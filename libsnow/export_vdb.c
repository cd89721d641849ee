/* The .vdb writer's C side (docs/export.md, "VDB"): finds and loads the
 * OpenVDB module (export_vdb_module.h says why it is a module), and writes
 * through it atomically, as every exporter does.
 *
 * Where the module is looked for, in order: beside the libsnow that runs
 * (an installed prefix, a wheel's library folder, the build tree), then in
 * the installed library folder (a program with libsnow linked in statically). It is loaded once per process and stays loaded (dlopen of a
 * loaded module only counts it again): OpenVDB's type registry and TBB's
 * threads must not be unloaded under a running program. */
#define _GNU_SOURCE /* dladdr */
#include <dlfcn.h>
#include <stdlib.h>
#include <string.h>

#include "export_internal.h"
#include "export_vdb_module.h"

/* Why .vdb files cannot be written, for an export to `path` (or NULL: no export). */
static snow_status refuse(snow_status status, const char *path, const char *why)
{
    return snow_fail(status, "%s%s%s%s", path ? "export: '" : "", path ? path : "", path ? "': " : "", why);
}

#ifdef SNOW_HAVE_OPENVDB

/* The places to try, in order; returns how many. */
static int module_places(char places[2][4096])
{
    int n = 0;
    Dl_info info;
    /* A data object of this library: dladdr names the file it was loaded from. */
    if (dladdr(SNOW_VDB_MODULE_FILE, &info) != 0 && info.dli_fname != NULL) {
        const char *slash = strrchr(info.dli_fname, '/');
        int dir = slash ? (int)(slash - info.dli_fname) : 1;
        snprintf(places[n++], 4096, "%.*s/%s", dir, slash ? info.dli_fname : ".", SNOW_VDB_MODULE_FILE);
    }
#ifdef SNOW_VDB_MODULE_DIR
    snprintf(places[n], 4096, "%s/%s", SNOW_VDB_MODULE_DIR, SNOW_VDB_MODULE_FILE);
    n += n == 0 || strcmp(places[0], places[n]) != 0; /* once where it is both */
#endif
    return n;
}

/* The module's write function, or an error (for an export of `path`, if not
 * NULL) naming every place tried and why it failed. */
static snow_status vdb_module(const char *path, snow_vdb_write_fn *write)
{
    char places[2][4096], tried[2 * 4200] = "";
    int n = module_places(places);
    for (int i = 0; i < n; ++i) {
        void *h = dlopen(places[i], RTLD_NOW | RTLD_LOCAL);
        void *sym = h != NULL ? dlsym(h, SNOW_VDB_MODULE_ENTRY) : NULL;
        if (sym != NULL) {
            memcpy(write, &sym, sizeof *write); /* ISO C has no void * to function pointer cast */
            return SNOW_OK;
        }
        const char *why = dlerror();
        size_t at = strlen(tried);
        snprintf(tried + at, sizeof tried - at, "%s%s", at ? "; " : "", why ? why : places[i]);
    }
    char why[sizeof tried + 128];
    snprintf(why, sizeof why, "the OpenVDB module %s could not be loaded (%s)", SNOW_VDB_MODULE_FILE,
             n ? tried : "no place to look");
    return refuse(SNOW_ERR_IO, path, why);
}

snow_status export_vdb_ready(const char *path)
{
    snow_vdb_write_fn write;
    return vdb_module(path, &write);
}

snow_status export_write_vdb(const char *path, int nx, int ny, int nz, double voxel_size, const double origin[3],
                             const float *density, const float *temperature, int y_up)
{
    snow_vdb_write_fn write;
    SNOW_FORWARD(vdb_module(path, &write));
    char *tmp = NULL;
    SNOW_FORWARD(export_temp_path(path, &tmp));
    char creator[64], message[1024] = "";
    snprintf(creator, sizeof creator, "libsnow %s", snow_version());
    const snow_vdb_request request = {tmp,         nx, ny, nz, voxel_size, {origin[0], origin[1], origin[2]},
                                      density,     temperature, y_up, creator};
    if (write(&request, message, sizeof message) != 0) {
        remove(tmp);
        free(tmp);
        return snow_fail(SNOW_ERR_IO, "export: OpenVDB could not write '%s': %s", path, message);
    }
    snow_status rc = export_publish(tmp, path);
    free(tmp);
    return rc;
}

#else

snow_status export_vdb_ready(const char *path)
{
    return refuse(SNOW_ERR_ARGUMENT, path, "this libsnow was built without OpenVDB, so it cannot write .vdb files");
}

snow_status export_write_vdb(const char *path, int nx, int ny, int nz, double voxel_size, const double origin[3],
                             const float *density, const float *temperature, int y_up)
{
    (void)nx, (void)ny, (void)nz, (void)voxel_size, (void)origin, (void)density, (void)temperature, (void)y_up;
    return export_vdb_ready(path);
}

#endif

int snow_export_has_vdb(void) { return export_vdb_ready(NULL) == SNOW_OK; }
