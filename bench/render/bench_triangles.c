/* Render times with the objects' triangles on and off (issue 14.4).
 *
 *   build/bench/render/bench_render_triangles SCENE.h5 [REPS] [PNG_PREFIX]
 *
 * SCENE.h5 is a built-in lantern (bench_render.py's lantern with its
 * accumulated crown, or any `snowtool scene lantern` output). Until the
 * mesh stage writes the built-in scenes' surfaces, this tessellates the
 * lantern's primitives (data/scenes.inc: boxes, frustums, the finial's
 * sphere; the fire box with its windows as six boxes) into the grid's
 * surface arrays. Draft and final 1280x720 iso frames, 2 threads, the two
 * variants interleaved in one run (the machine is shared: compare the
 * ratio); prints CSV rows: variant, quality, median wall s, median CPU s. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "snow/grid.h"
#include "snow/io.h"
#include "snow/render.h"
#include "snow/scene.h"
#include "surface_shapes.h"

enum { MAX_V = 200000, MAX_T = 400000 };

typedef struct part_def {
    const char *scene;
    int shape, material;
    double p[8];
} part_def;

enum { BOX, FRUSTUM, SPHERE };
static const part_def parts[] = {
#define PART(scene, shape, material, a, b, c, d, e, f, g, h) {scene, shape, material, {a, b, c, d, e, f, g, h}},
#include "scenes.inc"
#undef PART
};

/* The lantern's surface, in metres, for a grid of edge `edge` m whose ground
 * is `ground` m thick. The fire box and its windows become six boxes. */
static void lantern(surface_mesh *m, double edge, double ground)
{
    const double glo[3] = {0, 0, 0}, ghi[3] = {edge, edge, ground};
    surface_box(m, glo, ghi, 3);
    for (size_t i = 0; i < sizeof parts / sizeof parts[0]; ++i) {
        const part_def *pt = &parts[i];
        if (strcmp(pt->scene, "lantern") != 0 || pt->material == SNOW_AIR) continue;
        const double *p = pt->p;
        const double at[3] = {p[0] * edge, p[1] * edge, ground + p[2] * edge};
        if (pt->shape == FRUSTUM) {
            surface_frustum(m, at, p[3] * edge, p[4] * edge, p[5] * edge, 96, SNOW_OBJECT);
        } else if (pt->shape == SPHERE) {
            surface_sphere(m, at, p[3] * edge, 48, SNOW_OBJECT);
        } else {
            /* The fire box minus the two window boxes (from scenes.inc). */
            const double x0 = p[0], x1 = p[3], z0 = p[2], z1 = p[5], wz0 = 0.40, wz1 = 0.47, w0 = 0.46, w1 = 0.54;
            const double slabs[2][2] = {{z0, wz0}, {wz1, z1}};
            for (int s = 0; s < 2; ++s) {
                double lo[3] = {x0 * edge, x0 * edge, ground + slabs[s][0] * edge};
                double hi[3] = {x1 * edge, x1 * edge, ground + slabs[s][1] * edge};
                surface_box(m, lo, hi, SNOW_OBJECT);
            }
            const double cols[2][2] = {{x0, w0}, {w1, x1}};
            for (int a = 0; a < 2; ++a)
                for (int b = 0; b < 2; ++b) {
                    double lo[3] = {cols[a][0] * edge, cols[b][0] * edge, ground + wz0 * edge};
                    double hi[3] = {cols[a][1] * edge, cols[b][1] * edge, ground + wz1 * edge};
                    surface_box(m, lo, hi, SNOW_OBJECT);
                }
        }
    }
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s SCENE.h5 [REPS] [PNG_PREFIX]\n", argv[0]);
        return 2;
    }
    const int reps = argc > 2 ? atoi(argv[2]) : 3;
    snow_grid *with = NULL, *without = NULL;
    if (snow_grid_load(argv[1], NULL, &without) != SNOW_OK || snow_grid_load(argv[1], NULL, &with) != SNOW_OK) {
        fprintf(stderr, "%s\n", snow_last_error());
        return 3;
    }
    int nx, ny, nz;
    snow_grid_shape(with, &nx, &ny, &nz);
    const double d = snow_grid_voxel_size(with), edge = nx * d;
    surface_mesh m;
    if (surface_mesh_init(&m, MAX_V, MAX_T) != 0) return 1;
    /* The ground slab of the built-in scenes: round(0.04 n) voxels. */
    lantern(&m, edge, lround(0.04 * nx) * d);
    if (surface_store(with, &m) != SNOW_OK) {
        fprintf(stderr, "%s\n", snow_last_error());
        return 1;
    }
    printf("# %d triangles, %d vertices\nvariant,quality,threads,width,height,wall_s,cpu_s,prepare_s\n", m.nt, m.nv);
    uint8_t *rgb = malloc(1280 * 720 * 3);
    for (int q = 0; q < 2; ++q) {
        double wall[2][64], cpu[2][64], prep[2][64];
        for (int r = 0; r < reps && r < 64; ++r)
            for (int v = 0; v < 2; ++v) {
                snow_render_def def = snow_render_def_default();
                snow_render_view(without, SNOW_RENDER_VIEW_ISO, &def);
                def.camera.width = 1280;
                def.camera.height = 720;
                def.threads = 2;
                snow_render_set_quality(&def, q ? SNOW_RENDER_FINAL : SNOW_RENDER_DRAFT);
                clock_t c0 = clock();
                double t0 = now();
                snow_render_ctx *ctx;
                if (snow_render_prepare(v ? with : without, &def, &ctx) != SNOW_OK) {
                    fprintf(stderr, "%s\n", snow_last_error());
                    return 1;
                }
                double t1 = now();
                snow_render_draw(ctx, &def.camera, rgb);
                wall[v][r] = now() - t0;
                prep[v][r] = t1 - t0;
                cpu[v][r] = (double)(clock() - c0) / CLOCKS_PER_SEC;
                snow_render_free(ctx);
                if (r == 0 && argc > 3) {
                    char path[512];
                    snprintf(path, sizeof path, "%s_%s_%s.png", argv[3], v ? "triangles" : "voxels",
                             q ? "final" : "draft");
                    snow_png_save(path, 1280, 720, rgb, NULL);
                }
            }
        for (int v = 0; v < 2; ++v) {
            int n = reps < 64 ? reps : 64;
            qsort(wall[v], n, sizeof(double), cmp);
            qsort(cpu[v], n, sizeof(double), cmp);
            qsort(prep[v], n, sizeof(double), cmp);
            printf("%s,%s,2,1280,720,%.3f,%.3f,%.3f\n", v ? "triangles" : "voxels", q ? "final" : "draft",
                   wall[v][n / 2], cpu[v][n / 2], prep[v][n / 2]);
            fflush(stdout);
        }
    }
    free(rgb);
    surface_mesh_free(&m);
    snow_grid_free(with);
    snow_grid_free(without);
    return 0;
}
