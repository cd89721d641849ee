/* Private to the accumulation stage: the rules of one particle. */
#ifndef SNOW_ACCUMULATE_PARTICLE_H
#define SNOW_ACCUMULATE_PARTICLE_H

#include "accumulate_world.h"

/* The spawn voxel of step t (a pure function of the seed and t). */
void acc_spawn(const acc_world *w, int64_t t, int start[3]);

/* Runs the particle of step t from its start voxel (acc_spawn, or one a
 * test picks): fall, migrate, support, deposit; returns 1 if it laid a
 * voxel, 0 if it was lost. */
int acc_particle_from(acc_world *w, int64_t t, int x, int y, int z);

/* Migration force at an air voxel: the tangential part of gravity + wind
 * on the surface whose normal is -grad S / |grad S| (3D Sobel, SPEC 4);
 * units of |g|. *wind_drives (may be NULL): the wind's part alone exceeds
 * the slide threshold. Exposed for the tests. */
void acc_migration_force(const acc_world *w, int x, int y, int z, double force[3], int *wind_drives);

#endif
