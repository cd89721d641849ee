/* snowtool info FILE.h5 [--json]: dims, voxel size, material counts,
 * temperature range, clock, extra arrays and history; --json prints the same
 * facts as one JSON object for scripts (docs/snowtool.md). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "cli.h"
#include "commands.h"

static const char *const material_names[SNOW_MATERIAL_COUNT] = {"air", "snow", "object", "ground"};
static const char *const dtype_names[] = {"uint8", "int32", "uint32", "int64", "float32", "float64"};

/* What both printers show of the grid and of its extra array `index`. */
typedef struct grid_facts {
    int nx, ny, nz;
    double origin[3];
    int64_t counts[SNOW_MATERIAL_COUNT];
} grid_facts;

typedef struct array_facts {
    const char *path;
    snow_dtype dtype;
    int ndim;
    int64_t shape[4];
} array_facts;

static grid_facts facts_of(const snow_grid *grid)
{
    grid_facts f;
    snow_grid_shape(grid, &f.nx, &f.ny, &f.nz);
    snow_grid_origin(grid, f.origin);
    snow_grid_count_materials(grid, f.counts);
    return f;
}

static array_facts array_at(const snow_grid *grid, int index)
{
    array_facts a;
    a.path = snow_grid_array_path(grid, index);
    snow_grid_array(grid, a.path, &a.dtype, &a.ndim, a.shape);
    return a;
}

/* Temperature range per material; seen[code] = 0 where the material is absent. */
typedef struct temperature_ranges {
    float lo[SNOW_MATERIAL_COUNT], hi[SNOW_MATERIAL_COUNT];
    int64_t seen[SNOW_MATERIAL_COUNT];
} temperature_ranges;

/* 0 if the grid has no temperatures. */
static int temperature_range(const snow_grid *grid, temperature_ranges *r)
{
    const float *t = snow_grid_temperature_const(grid);
    if (t == NULL) return 0;
    const uint8_t *m = snow_grid_material_const(grid);
    int64_t n = snow_grid_voxel_count(grid);
    for (int code = 0; code < SNOW_MATERIAL_COUNT; ++code) r->seen[code] = 0;
    for (int64_t i = 0; i < n; ++i) {
        int code = m[i];
        if (code >= SNOW_MATERIAL_COUNT) continue;
        if (r->seen[code] == 0 || t[i] < r->lo[code]) r->lo[code] = t[i];
        if (r->seen[code] == 0 || t[i] > r->hi[code]) r->hi[code] = t[i];
        ++r->seen[code];
    }
    return 1;
}

static void print_temperatures(const snow_grid *grid)
{
    temperature_ranges r;
    if (!temperature_range(grid, &r)) {
        printf("temperature: none\n");
        return;
    }
    printf("temperature (C):\n");
    for (int code = 0; code < SNOW_MATERIAL_COUNT; ++code)
        if (r.seen[code] > 0) printf("  %-8s %g .. %g\n", material_names[code], (double)r.lo[code], (double)r.hi[code]);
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

/* ---- JSON (RFC 8259): strings escaped, non-finite numbers as null. */
static void json_string(const char *s)
{
    putchar('"');
    for (const unsigned char *p = (const unsigned char *)s; *p; ++p) {
        if (*p == '"' || *p == '\\') printf("\\%c", *p);
        else if (*p < 0x20) printf("\\u%04x", *p);
        else putchar(*p);
    }
    putchar('"');
}

static void json_number(double v)
{
    if (isfinite(v)) printf("%.17g", v);
    else printf("null");
}

static void json_history(const snow_grid *grid)
{
    printf("\"history\": [");
    for (int i = 0; i < snow_grid_history_count(grid); ++i) {
        const snow_history_entry *e = snow_grid_history_entry(grid, i);
        printf("%s{\"name\": ", i ? ", " : "");
        json_string(snow_history_name(e));
        printf(", \"attributes\": {");
        for (int k = 0; k < snow_history_attr_count(e); ++k) {
            printf("%s", k ? ", " : "");
            json_string(snow_history_attr_key(e, k));
            printf(": ");
            snow_attr_type type = snow_history_attr_type(e, k);
            if (type == SNOW_ATTR_INT) {
                printf("%lld", (long long)snow_history_attr_int(e, k));
            } else if (type == SNOW_ATTR_STRING) {
                json_string(snow_history_attr_string(e, k));
            } else {
                int n = snow_history_attr_doubles(e, k, NULL, 0);
                double *v = malloc((size_t)(n > 0 ? n : 1) * sizeof *v);
                if (v == NULL) n = 0;
                else snow_history_attr_doubles(e, k, v, n);
                if (n != 1) printf("[");
                for (int j = 0; j < n; ++j) {
                    printf("%s", j ? ", " : "");
                    json_number(v[j]);
                }
                if (n != 1) printf("]");
                free(v);
            }
        }
        printf("}}");
    }
    printf("]");
}

static void print_json(const snow_grid *grid, const char *path)
{
    const grid_facts f = facts_of(grid);
    printf("{\"file\": ");
    json_string(path);
    printf(", \"dims\": {\"nx\": %d, \"ny\": %d, \"nz\": %d}, \"voxels\": %lld, \"voxel_size\": ", f.nx, f.ny, f.nz,
           (long long)snow_grid_voxel_count(grid));
    json_number(snow_grid_voxel_size(grid));
    printf(", \"origin\": [");
    for (int k = 0; k < 3; ++k) {
        printf("%s", k ? ", " : "");
        json_number(f.origin[k]);
    }
    printf("], \"clock\": {\"time\": ");
    json_number(snow_grid_time(grid));
    printf(", \"step\": %lld}, \"materials\": {", (long long)snow_grid_step(grid));
    for (int code = 0; code < SNOW_MATERIAL_COUNT; ++code)
        printf("%s\"%s\": %lld", code ? ", " : "", material_names[code], (long long)f.counts[code]);
    printf("}, \"temperature\": ");
    temperature_ranges r;
    if (!temperature_range(grid, &r)) {
        printf("null");
    } else {
        printf("{");
        int first = 1;
        for (int code = 0; code < SNOW_MATERIAL_COUNT; ++code) {
            if (r.seen[code] == 0) continue;
            printf("%s\"%s\": [", first ? "" : ", ", material_names[code]);
            json_number(r.lo[code]);
            printf(", ");
            json_number(r.hi[code]);
            printf("]");
            first = 0;
        }
        printf("}");
    }
    printf(", \"deposit_step\": %s, \"arrays\": [", snow_grid_deposit_step_const(grid) ? "true" : "false");
    for (int i = 0; i < snow_grid_array_count(grid); ++i) {
        const array_facts a = array_at(grid, i);
        printf("%s{\"path\": ", i ? ", " : "");
        json_string(a.path);
        printf(", \"dtype\": \"%s\", \"shape\": [", (unsigned)a.dtype < 6 ? dtype_names[a.dtype] : "unknown");
        for (int k = 0; k < a.ndim; ++k) printf("%s%lld", k ? ", " : "", (long long)a.shape[k]);
        printf("]}");
    }
    printf("], ");
    json_history(grid);
    printf("}\n");
}

static void print_text(const snow_grid *grid, const char *path)
{
    const grid_facts f = facts_of(grid);
    double d = snow_grid_voxel_size(grid);
    printf("file: %s\n", path);
    printf("dims (nx, ny, nz): %d x %d x %d = %lld voxels\n", f.nx, f.ny, f.nz, (long long)snow_grid_voxel_count(grid));
    printf("voxel size: %g m (scene %g x %g x %g m)\n", d, f.nx * d, f.ny * d, f.nz * d);
    printf("origin: %g, %g, %g m\n", f.origin[0], f.origin[1], f.origin[2]);
    printf("clock: time %g s, step %lld\n", snow_grid_time(grid), (long long)snow_grid_step(grid));
    printf("materials:\n");
    for (int code = 0; code < SNOW_MATERIAL_COUNT; ++code)
        printf("  %d %-8s %lld\n", code, material_names[code], (long long)f.counts[code]);
    print_temperatures(grid);
    printf("deposit_step: %s\n", snow_grid_deposit_step_const(grid) ? "present" : "none");
    for (int i = 0; i < snow_grid_array_count(grid); ++i) {
        const array_facts a = array_at(grid, i);
        printf("array /%s: [", a.path);
        for (int k = 0; k < a.ndim; ++k) printf("%s%lld", k ? ", " : "", (long long)a.shape[k]);
        printf("] of %zu-byte elements\n", snow_dtype_size(a.dtype));
    }
    print_history(grid);
}

int cmd_info(int argc, char **argv)
{
    const char *xdmf = NULL;
    int json = 0;
    const cli_flag flags[] = {
        {"--xdmf", CLI_STRING, &xdmf, 0, 0, "OUT.xmf", "also write an XDMF sidecar for ParaView"},
        {"--json", CLI_SWITCH, &json, 0, 0, NULL, "print one JSON object instead of text (for scripts)"},
    };
    const cli_command cmd = {"info", "FILE.h5 [--json] [--xdmf OUT.xmf]", "Describes a scene file.", 1, 1,
                             flags, (int)(sizeof flags / sizeof flags[0]), 1, NULL, 0, NULL};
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
    /* --quiet: nothing but errors; the exit code says whether the file is valid */
    if (!common.quiet) {
        if (json) print_json(grid, common.positional[0]);
        else print_text(grid, common.positional[0]);
    }
    snow_grid_free(grid);
    return EXIT_OK;
}
