/* snowtool info FILE.h5: dims, voxel size, material counts, temperature
 * range, clock, extra arrays and history. */
#include <stdio.h>
#include <stdlib.h>

#include "cli.h"
#include "commands.h"

static const char *const material_names[SNOW_MATERIAL_COUNT] = {"air", "snow", "object", "ground"};

static void print_temperatures(const snow_grid *grid)
{
    const float *t = snow_grid_temperature_const(grid);
    if (t == NULL) {
        printf("temperature: none\n");
        return;
    }
    const uint8_t *m = snow_grid_material_const(grid);
    int64_t n = snow_grid_voxel_count(grid);
    printf("temperature (C):\n");
    for (int code = 0; code < SNOW_MATERIAL_COUNT; ++code) {
        float lo = 0, hi = 0;
        int64_t seen = 0;
        for (int64_t i = 0; i < n; ++i) {
            if (m[i] != code) continue;
            if (seen == 0 || t[i] < lo) lo = t[i];
            if (seen == 0 || t[i] > hi) hi = t[i];
            ++seen;
        }
        if (seen > 0) printf("  %-8s %g .. %g\n", material_names[code], (double)lo, (double)hi);
    }
}

static void print_history(const snow_grid *grid)
{
    int count = snow_grid_history_count(grid);
    printf("history: %d entr%s\n", count, count == 1 ? "y" : "ies");
    for (int i = 0; i < count; ++i) {
        const snow_history_entry *e = snow_grid_history_entry(grid, i);
        printf("  %s\n", snow_history_name(e));
        for (int k = 0; k < snow_history_attr_count(e); ++k) {
            int need = snow_history_attr_format(e, k, NULL, 0);
            char *text = malloc((size_t)need + 1);
            if (text == NULL) continue;
            snow_history_attr_format(e, k, text, (size_t)need + 1);
            printf("    %s = %s\n", snow_history_attr_key(e, k), text);
            free(text);
        }
    }
}

int cmd_info(int argc, char **argv)
{
    const char *xdmf = NULL;
    const cli_flag flags[] = {
        {"--xdmf", CLI_STRING, &xdmf, 0, 0, "OUT.xmf", "also write an XDMF sidecar for ParaView"},
    };
    const cli_command cmd = {"info", "FILE.h5 [--xdmf OUT.xmf]", "Describes a scene file.", 1, 1, flags, 1};
    cli_common common;
    int rc = cli_parse(&cmd, argc, argv, &common);
    if (rc != EXIT_OK || common.help) return rc;
    snow_grid *grid = NULL;
    if (xdmf != NULL && (rc = cli_check_output_for("info", xdmf, common.positional[0])) != EXIT_OK) return rc;
    rc = cli_load("info", common.positional[0], &grid);
    if (rc != EXIT_OK) return rc;
    if (xdmf != NULL) {
        snow_status st = snow_write_xdmf(grid, common.positional[0], xdmf);
        if (st != SNOW_OK) {
            snow_grid_free(grid);
            fprintf(stderr, "snowtool info: %s\n", snow_last_error());
            return EXIT_RUNTIME;
        }
    }

    int nx, ny, nz;
    snow_grid_shape(grid, &nx, &ny, &nz);
    double origin[3];
    snow_grid_origin(grid, origin);
    double d = snow_grid_voxel_size(grid);
    printf("file: %s\n", common.positional[0]);
    printf("dims (nx, ny, nz): %d x %d x %d = %lld voxels\n", nx, ny, nz, (long long)snow_grid_voxel_count(grid));
    printf("voxel size: %g m (scene %g x %g x %g m)\n", d, nx * d, ny * d, nz * d);
    printf("origin: %g, %g, %g m\n", origin[0], origin[1], origin[2]);
    printf("clock: time %g s, step %lld\n", snow_grid_time(grid), (long long)snow_grid_step(grid));
    int64_t counts[4];
    snow_grid_count_materials(grid, counts);
    printf("materials:\n");
    for (int code = 0; code < SNOW_MATERIAL_COUNT; ++code)
        printf("  %d %-8s %lld\n", code, material_names[code], (long long)counts[code]);
    print_temperatures(grid);
    printf("deposit_step: %s\n", snow_grid_deposit_step_const(grid) ? "present" : "none");
    for (int i = 0; i < snow_grid_array_count(grid); ++i) {
        int ndim;
        int64_t shape[4];
        snow_dtype dtype;
        const char *path = snow_grid_array_path(grid, i);
        snow_grid_array(grid, path, &dtype, &ndim, shape);
        printf("array /%s: [", path);
        for (int k = 0; k < ndim; ++k) printf("%s%lld", k ? ", " : "", (long long)shape[k]);
        printf("] of %zu-byte elements\n", snow_dtype_size(dtype));
    }
    print_history(grid);
    snow_grid_free(grid);
    return EXIT_OK;
}
