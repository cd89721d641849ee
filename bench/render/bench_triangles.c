/* Render times with the objects' triangles on and off (issue 14.4).
 *
 *   build/bench/render/bench_render_triangles SCENE.h5 [REPS] [PNG_PREFIX]
 *
 * SCENE.h5: a built-in lantern with its surface arrays (the mesh stage
 * writes them for every built-in scene), e.g. bench_render.py's lantern
 * with its accumulated crown, saved. "voxels" is the same grid with the
 * surface arrays dropped. Draft and final 1280x720 iso frames, 2 threads,
 * the two variants interleaved in one run (the machine is shared: compare
 * the ratio); prints CSV rows: variant, quality, median wall s, median CPU
 * s, median prepare s. */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "snow/grid.h"
#include "snow/io.h"
#include "snow/render.h"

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
    snow_dtype dtype;
    int ndim;
    int64_t shape[4];
    if (snow_grid_array(with, "surface/triangles", &dtype, &ndim, shape) == NULL) {
        fprintf(stderr, "%s has no surface arrays\n", argv[1]);
        return 3;
    }
    static const char *arrays[] = {"surface/vertices", "surface/normals", "surface/triangles", "surface/part",
                                   "surface/part_material"};
    for (int k = 0; k < 5; ++k) snow_grid_drop_array(without, arrays[k]);
    printf("# %lld triangles\nvariant,quality,threads,width,height,wall_s,cpu_s,prepare_s\n", (long long)shape[0]);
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
    snow_grid_free(with);
    snow_grid_free(without);
    return 0;
}
