/* The melt's ray traversal alone (issue 13 point 4): nanoseconds per ray of
 * melt_trace (bit grid, tile-top jumps, empty-block jumps, escape box)
 * against the same traversal without the empty-block jumps and against a
 * plain Amanatides-Woo loop over the material bytes, on the same rays in the
 * same run, one thread. Rays "up": the 64 upper cached directions of every
 * snow voxel under air of the built-in lantern with a 10-voxel layer, from
 * its top face; "surface": every cached direction in the hemisphere of the
 * open face of every snow voxel with air beside it (+z first, then the
 * sides, then -z), from that face (what a newly exposed voxel casts).
 * Every voxel's directions are turned about z by an angle of its own, as the
 * melt turns them (so the signs of a voxel's rays follow no pattern a branch
 * predictor could learn from the voxel before it).
 * All three must give the same hit voxel for every ray (the run fails if not).
 *
 * usage: bench_trace SIZE REPEATS [MELT_STEPS [up|surface]]
 * MELT_STEPS: sun-preset melt steps first (the pitted surface of a melt).
 * prints "size,melt_steps,rays,trace_ns,plain_ns,speedup,mismatches,set,noblock_ns"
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


/* Direction d turned about z by voxel i's angle (a hash of i: any angle
 * will do, it need only differ from voxel to voxel as the melt's does). */
static void turned(const double d[3], int64_t i, double out[3])
{
    uint64_t h = (uint64_t)i * 0x9e3779b97f4a7c15u;
    h ^= h >> 31;
    h *= 0xbf58476d1ce4e5b9u;
    h ^= h >> 29;
    double a = 6.283185307179586 * (double)(h >> 11) / 9007199254740992.0, c = cos(a), s = sin(a);
    out[0] = d[0] * c - d[1] * s;
    out[1] = d[1] * c + d[0] * s;
    out[2] = d[2];
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The rays of set `surface` (see the top): origins o[3 * k], directions d[3 * k]. */
static int64_t surface_rays(const snow_melt *m, const uint8_t *mat, double **o_out, double **d_out)
{
    static const int order[6] = {5, 0, 1, 2, 3, 4}; /* +z, -x, +x, -y, +y, -z */
    static const int off[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
    int64_t cap = 1 << 16, n = 0;
    double *o = malloc((size_t)cap * 3 * sizeof *o);
    double *d = malloc((size_t)cap * 3 * sizeof *d);
    for (int z = 0; z < m->nz; ++z)
        for (int y = 0; y < m->ny; ++y)
            for (int x = 0; x < m->nx; ++x) {
                if (o == NULL || d == NULL || mat[((int64_t)z * m->ny + y) * m->nx + x] != SNOW_SNOW) continue;
                int face = -1;
                for (int q = 0; q < 6 && face < 0; ++q) {
                    int k = order[q], a = x + off[k][0], b = y + off[k][1], c = z + off[k][2];
                    if (a < 0 || b < 0 || c < 0 || a >= m->nx || b >= m->ny || c >= m->nz) continue;
                    if (mat[((int64_t)c * m->ny + b) * m->nx + a] == SNOW_AIR) face = k;
                }
                if (face < 0) continue;
                double at[3] = {x + 0.5, y + 0.5, z + 0.5};
                at[face >> 1] += face & 1 ? 0.499 : -0.499;
                const int64_t voxel = ((int64_t)z * m->ny + y) * m->nx + x;
                for (int j = 0; j < m->samples; ++j) {
                    double dj[3];
                    turned(m->dirs + 3 * j, voxel, dj);
                    if ((face & 1 ? dj[face >> 1] : -dj[face >> 1]) <= 0) continue;
                    if (n == cap) {
                        cap *= 2;
                        double *o2 = realloc(o, (size_t)cap * 3 * sizeof *o);
                        double *d2 = realloc(d, (size_t)cap * 3 * sizeof *d);
                        if (o2 != NULL) o = o2;
                        if (d2 != NULL) d = d2;
                        if (o2 == NULL || d2 == NULL) return -1;
                    }
                    memcpy(o + 3 * n, at, sizeof at);
                    memcpy(d + 3 * n++, dj, sizeof dj);
                }
            }
    *o_out = o;
    *d_out = d;
    return o != NULL && d != NULL ? n : -1;
}

int main(int argc, char **argv)
{
    if (argc < 3 || argc > 5 || (argc == 5 && strcmp(argv[4], "up") != 0 && strcmp(argv[4], "surface") != 0)) {
        fprintf(stderr, "usage: bench_trace SIZE REPEATS [MELT_STEPS [up|surface]]\n");
        return 2;
    }
    int size = atoi(argv[1]), repeats = atoi(argv[2]), melt_steps = argc >= 4 ? atoi(argv[3]) : 0;
    const char *set = argc == 5 ? argv[4] : "up";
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
    double *o = NULL;
    double *dir = NULL;
    int64_t n_rays = 0;
    if (strcmp(set, "surface") == 0) {
        n_rays = surface_rays(m, mat, &o, &dir);
    } else {
        const int half = m->samples / 2; /* directions half..samples-1 point up */
        for (int64_t i = 0; i + m->plane < g->count; ++i)
            n_rays += (mat[i] == SNOW_SNOW && mat[i + m->plane] == SNOW_AIR) * half;
        o = malloc((size_t)n_rays * 3 * sizeof *o);
        dir = malloc((size_t)n_rays * 3 * sizeof *dir);
        int64_t k = 0;
        for (int64_t i = 0; o != NULL && dir != NULL && i + m->plane < g->count; ++i) {
            if (mat[i] != SNOW_SNOW || mat[i + m->plane] != SNOW_AIR) continue;
            for (int j = 0; j < half; ++j, ++k) {
                o[3 * k] = (double)(i % nx) + 0.5;
                o[3 * k + 1] = (double)(i / nx % ny) + 0.5;
                o[3 * k + 2] = (double)(i / m->plane) + 0.999;
                turned(m->dirs + 3 * (half + j), i, dir + 3 * k);
            }
        }
    }
    int64_t *hit = malloc((size_t)n_rays * sizeof *hit), *ref = malloc((size_t)n_rays * sizeof *ref),
            *nob = malloc((size_t)n_rays * sizeof *nob);
    double *t_trace = malloc((size_t)repeats * sizeof *t_trace), *t_plain = malloc((size_t)repeats * sizeof *t_plain),
           *t_nob = malloc((size_t)repeats * sizeof *t_nob);
    if (n_rays <= 0 || !o || !dir || !hit || !ref || !nob || !t_trace || !t_plain || !t_nob) return 1;
    melt_bounds no_blocks = m->bounds;
    no_blocks.block_solid = NULL;
    for (int r = 0; r < repeats; ++r) {
        double dist, t0 = omp_get_wtime();
        for (int64_t i = 0; i < n_rays; ++i) hit[i] = melt_trace(mat, nx, ny, nz, &m->bounds, o + 3 * i, dir + 3 * i, &dist);
        double t1 = omp_get_wtime();
        for (int64_t i = 0; i < n_rays; ++i) nob[i] = melt_trace(mat, nx, ny, nz, &no_blocks, o + 3 * i, dir + 3 * i, &dist);
        double t2 = omp_get_wtime();
        for (int64_t i = 0; i < n_rays; ++i) ref[i] = plain_trace(mat, nx, ny, nz, o + 3 * i, dir + 3 * i);
        double t3 = omp_get_wtime();
        t_trace[r] = t1 - t0;
        t_nob[r] = t2 - t1;
        t_plain[r] = t3 - t2;
    }
    int64_t mismatches = 0;
    for (int64_t i = 0; i < n_rays; ++i) mismatches += hit[i] != ref[i] || nob[i] != ref[i];
    qsort(t_trace, (size_t)repeats, sizeof *t_trace, cmp_double);
    qsort(t_plain, (size_t)repeats, sizeof *t_plain, cmp_double);
    qsort(t_nob, (size_t)repeats, sizeof *t_nob, cmp_double);
    double a = 1e9 * t_trace[repeats / 2] / (double)n_rays, b = 1e9 * t_plain[repeats / 2] / (double)n_rays,
           c = 1e9 * t_nob[repeats / 2] / (double)n_rays;
    printf("%d,%d,%lld,%.1f,%.1f,%.2f,%lld,%s,%.1f\n", size, melt_steps, (long long)n_rays, a, b, b / a,
           (long long)mismatches, set, c);
    snow_melt_free(m);
    snow_grid_free(g);
    free(o);
    free(dir);
    free(hit);
    free(ref);
    free(nob);
    free(t_trace);
    free(t_plain);
    free(t_nob);
    return mismatches != 0;
}
