/* Counter-based random numbers: Philox4x32-10 (Salmon et al., SC'11).
 *
 * A draw is a pure function of (seed, stream, counter): no state is carried,
 * so every flake, particle or ray can draw its numbers in any order on any
 * thread and the results stay bitwise identical. Convention used by every
 * stage: stream = the object's id (flake, particle, voxel), counter = the
 * step, with the stage's own tag mixed into the stream's high bits. */
#ifndef SNOW_RNG_H
#define SNOW_RNG_H

#include <stdint.h>
#include "snow/export.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The raw Philox4x32-10 block function: 4 counter words, 2 key words. */
SNOW_API void snow_philox4x32(const uint32_t counter[4], const uint32_t key[2],
                              uint32_t out[4]);

/* Four 32-bit words keyed by (seed, stream, counter). */
SNOW_API void snow_rng_u32x4(uint64_t seed, uint64_t stream, uint64_t counter,
                             uint32_t out[4]);

/* Two uniform doubles in [0, 1) with 53 random bits each. */
SNOW_API void snow_rng_uniform2(uint64_t seed, uint64_t stream, uint64_t counter,
                                double out[2]);

/* Two independent standard normal deviates (Box-Muller on the two uniforms). */
SNOW_API void snow_rng_normal2(uint64_t seed, uint64_t stream, uint64_t counter,
                               double out[2]);

#ifdef __cplusplus
}
#endif

#endif
