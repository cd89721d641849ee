/* Vortex advection cost (issue 18 point 8): seconds per step of the vortex
 * update (births, decay, advection, bounce, rehash) against the free-vortex
 * count, with the block-kernel advection and the old per-vortex scalar
 * lookup measured in the same run on the same simulation state, and a check
 * that both give bitwise the same vortices.
 *
 * usage: bench_vortex SIZE VORTICES STEPS RADIUS_MIN RADIUS_MAX
 * prints "size,vortices,alive,threads,block_s,plain_s,bitwise_same";
 * bench_vortex.py drives it and writes bench/results/fall_vortices.csv. */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fall_internal.h"
#include "snow/fall.h"
#include "snow/scene.h"

static double one_step(snow_fall *sim, int plain)
{
    sim->field.plain_advection = plain;
    double t0 = omp_get_wtime();
    if (fall_field_update(&sim->field, sim, sim->def.dt) != SNOW_OK) {
        fprintf(stderr, "bench_vortex: %s\n", snow_last_error());
        exit(1);
    }
    return omp_get_wtime() - t0;
}

static snow_fall *make(const snow_grid *grid, int vortices, double rmin, double rmax)
{
    snow_fall_def d = snow_fall_def_default();
    snow_fall_def_preset(&d, "storm");
    d.flakes = 1;
    d.vortices = vortices;
    d.radius_min = rmin;
    d.radius_max = rmax;
    snow_fall *sim;
    if (snow_fall_create(grid, &d, &sim) != SNOW_OK) {
        fprintf(stderr, "bench_vortex: %s\n", snow_last_error());
        exit(1);
    }
    return sim;
}

static int same_field(const fall_field *a, const fall_field *b)
{
    if (a->count != b->count) return 0;
    size_t n = (size_t)a->count * sizeof(double);
    return memcmp(a->cx, b->cx, n) == 0 && memcmp(a->cy, b->cy, n) == 0 && memcmp(a->cz, b->cz, n) == 0 &&
           memcmp(a->radius, b->radius, n) == 0 && memcmp(a->omega, b->omega, n) == 0;
}

int main(int argc, char **argv)
{
    if (argc != 6) {
        fprintf(stderr, "usage: bench_vortex SIZE VORTICES STEPS RADIUS_MIN RADIUS_MAX\n");
        return 2;
    }
    int size = atoi(argv[1]), vortices = atoi(argv[2]), steps = atoi(argv[3]);
    double rmin = atof(argv[4]), rmax = atof(argv[5]);
    snow_scene_def sd = snow_scene_def_default();
    sd.name = "lantern";
    sd.size = size;
    snow_grid *grid;
    if (snow_scene_build(&sd, &grid) != SNOW_OK) {
        fprintf(stderr, "bench_vortex: %s\n", snow_last_error());
        return 1;
    }
    snow_fall *a = make(grid, vortices, rmin, rmax), *b = make(grid, vortices, rmin, rmax);
    /* One untimed step each (first touch of the memory, the OpenMP team),
     * then the two paths step by step in alternating order, so that load
     * from other jobs on the machine falls on both alike. */
    one_step(a, 0);
    one_step(b, 1);
    double block = 0, plain = 0;
    for (int s = 0; s < steps; ++s) {
        if (s % 2 == 0) {
            block += one_step(a, 0);
            plain += one_step(b, 1);
        } else {
            plain += one_step(b, 1);
            block += one_step(a, 0);
        }
    }
    block /= steps;
    plain /= steps;
    int same = same_field(&a->field, &b->field);
    printf("%d,%d,%d,%d,%.6f,%.6f,%d\n", size, vortices, a->field.count, omp_get_max_threads(), block, plain, same);
    snow_fall_free(a);
    snow_fall_free(b);
    snow_grid_free(grid);
    return same ? 0 : 1;
}
