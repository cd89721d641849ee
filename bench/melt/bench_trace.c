/* The melt's ray traversal alone (issue 13 point 4): nanoseconds per ray of
 * melt_trace (bit grid, tile-top jumps, escape box) against a plain
 * Amanatides-Woo loop over the material bytes, on the same rays in the same
 * run: the 64 upper cached directions of every snow voxel under air of the
 * built-in lantern with a 10-voxel layer, from its top face, one thread.
 * Both must give the same hit voxel for every ray (the run fails if not).
 *
 * usage: bench_trace SIZE REPEATS [MELT_STEPS]
 * MELT_STEPS: sun-preset melt steps first (the pitted surface of a melt).
 * prints "size,melt_steps,rays,trace_ns,plain_ns,speedup,mismatches"
 * (medians over REPEATS). */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "melt_internal.h"
#include "snow/melt.h"
#include "snow/scene.h"

/* The textbook traversal: every voxel crossing, the material bytes, no skipping. */
static int64_t plain_trace(const uint8_t *mat, int nx, int ny, int nz, const double o[3], const double d[3])
{
    int v[3], step[3], n[3] = {nx, ny, nz};
    double t_max[3], t_delta[3];
    for (int a = 0; a < 3; ++a) {
        v[a] = (int)floor(o[a]);
        step[a] = d[a] > 0 ? 1 : d[a] < 0 ? -1 : 0;
        double inv = d[a] != 0 ? 1.0 / d[a] : INFINITY; /* the crossings as melt_trace rounds them */
        t_delta[a] = fabs(inv);
        t_max[a] = d[a] > 0 ? (v[a] + 1 - o[a]) * inv : d[a] < 0 ? (v[a] - o[a]) * inv : INFINITY;
    }
    for (;;) {
        int a = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
        v[a] += step[a];
        t_max[a] += t_delta[a];
        if (v[a] < 0 || v[a] >= n[a]) return a == 2 && v[a] < 0 ? MELT_RAY_BOTTOM : MELT_RAY_SKY;
        int64_t idx = ((int64_t)v[2] * ny + v[1]) * nx + v[0];
        if (mat[idx] != SNOW_AIR) return idx;
    }
}


static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    if (argc != 3 && argc != 4) {
        fprintf(stderr, "usage: bench_trace SIZE REPEATS [MELT_STEPS]\n");
        return 2;
    }
    int size = atoi(argv[1]), repeats = atoi(argv[2]), melt_steps = argc == 4 ? atoi(argv[3]) : 0;
    snow_scene_def sd = snow_scene_def_default();
    sd.name = "lantern";
    sd.size = size;
    sd.snow_depth = 10;
    snow_grid *g = NULL;
    snow_melt *m = NULL;
    snow_melt_def md = snow_melt_def_default();
    md.steps = melt_steps;
    snow_melt_preset(&md, "sun");
    md.steps = melt_steps;
    /* A melt of melt_steps, then a fresh one on its grid for exact bounds. */
    if (snow_scene_build(&sd, &g) != SNOW_OK || snow_melt_run(g, &md, NULL) != SNOW_OK ||
        snow_melt_create(g, &md, &m) != SNOW_OK) {
        fprintf(stderr, "bench_trace: %s\n", snow_last_error());
        return 1;
    }
    const uint8_t *mat = g->material;
    int nx = g->nx, ny = g->ny, nz = g->nz;
    int64_t n_orig = 0;
    for (int64_t i = 0; i + m->plane < g->count; ++i)
        if (mat[i] == SNOW_SNOW && mat[i + m->plane] == SNOW_AIR) ++n_orig;
    const int half = m->samples / 2; /* directions half..samples-1 point up */
    int64_t n_rays = n_orig * half;
    double *o = malloc((size_t)n_orig * 3 * sizeof *o);
    int64_t *hit = malloc((size_t)n_rays * sizeof *hit), *ref = malloc((size_t)n_rays * sizeof *ref);
    double *t_trace = malloc((size_t)repeats * sizeof *t_trace), *t_plain = malloc((size_t)repeats * sizeof *t_plain);
    if (!o || !hit || !ref || !t_trace || !t_plain) return 1;
    int64_t k = 0;
    for (int64_t i = 0; i + m->plane < g->count; ++i) {
        if (mat[i] != SNOW_SNOW || mat[i + m->plane] != SNOW_AIR) continue;
        o[3 * k] = (double)(i % nx) + 0.5;
        o[3 * k + 1] = (double)(i / nx % ny) + 0.5;
        o[3 * k + 2] = (double)(i / m->plane) + 0.999;
        ++k;
    }
    for (int r = 0; r < repeats; ++r) {
        double t0 = omp_get_wtime();
        for (int64_t v = 0; v < n_orig; ++v)
            for (int j = 0; j < half; ++j) {
                double dist;
                hit[v * half + j] = melt_trace(mat, nx, ny, nz, &m->bounds, o + 3 * v, m->dirs + 3 * (half + j), &dist);
            }
        double t1 = omp_get_wtime();
        for (int64_t v = 0; v < n_orig; ++v)
            for (int j = 0; j < half; ++j)
                ref[v * half + j] = plain_trace(mat, nx, ny, nz, o + 3 * v, m->dirs + 3 * (half + j));
        double t2 = omp_get_wtime();
        t_trace[r] = t1 - t0;
        t_plain[r] = t2 - t1;
    }
    int64_t mismatches = 0;
    for (int64_t i = 0; i < n_rays; ++i) mismatches += hit[i] != ref[i];
    qsort(t_trace, (size_t)repeats, sizeof *t_trace, cmp_double);
    qsort(t_plain, (size_t)repeats, sizeof *t_plain, cmp_double);
    double a = 1e9 * t_trace[repeats / 2] / (double)n_rays, b = 1e9 * t_plain[repeats / 2] / (double)n_rays;
    printf("%d,%d,%lld,%.1f,%.1f,%.2f,%lld\n", size, melt_steps, (long long)n_rays, a, b, b / a,
           (long long)mismatches);
    snow_melt_free(m);
    snow_grid_free(g);
    free(o);
    free(hit);
    free(ref);
    free(t_trace);
    free(t_plain);
    return mismatches != 0;
}
