/* Philox4x32-10 (Salmon, Moraes, Dror, Shaw: "Parallel random numbers: as
 * easy as 1, 2, 3", SC'11). Checked against the Random123 known-answer
 * vectors in tests/c/test_rng.c. */
#include <math.h>

#include "internal.h"

#define PHILOX_M0 0xD2511F53u
#define PHILOX_M1 0xCD9E8D57u
#define PHILOX_W0 0x9E3779B9u
#define PHILOX_W1 0xBB67AE85u

static inline uint32_t mulhilo(uint32_t a, uint32_t b, uint32_t *hi)
{
    uint64_t p = (uint64_t)a * (uint64_t)b;
    *hi = (uint32_t)(p >> 32);
    return (uint32_t)p;
}

void snow_philox4x32(const uint32_t counter[4], const uint32_t key[2], uint32_t out[4])
{
    uint32_t c0 = counter[0], c1 = counter[1], c2 = counter[2], c3 = counter[3];
    uint32_t k0 = key[0], k1 = key[1];
    for (int round = 0; round < 10; ++round) {
        uint32_t hi0, hi1;
        uint32_t lo0 = mulhilo(PHILOX_M0, c0, &hi0);
        uint32_t lo1 = mulhilo(PHILOX_M1, c2, &hi1);
        uint32_t n0 = hi1 ^ c1 ^ k0;
        uint32_t n2 = hi0 ^ c3 ^ k1;
        c0 = n0; c1 = lo1; c2 = n2; c3 = lo0;
        k0 += PHILOX_W0;
        k1 += PHILOX_W1;
    }
    out[0] = c0; out[1] = c1; out[2] = c2; out[3] = c3;
}

void snow_rng_u32x4(uint64_t seed, uint64_t stream, uint64_t counter, uint32_t out[4])
{
    const uint32_t ctr[4] = {(uint32_t)counter, (uint32_t)(counter >> 32),
                             (uint32_t)stream, (uint32_t)(stream >> 32)};
    const uint32_t key[2] = {(uint32_t)seed, (uint32_t)(seed >> 32)};
    snow_philox4x32(ctr, key, out);
}

void snow_rng_uniform2(uint64_t seed, uint64_t stream, uint64_t counter, double out[2])
{
    uint32_t w[4];
    snow_rng_u32x4(seed, stream, counter, w);
    /* 53 bits from each pair of words: (a >> 5, b >> 6) as in genrand_res53. */
    out[0] = ((double)(w[0] >> 5) * 67108864.0 + (double)(w[1] >> 6)) * (1.0 / 9007199254740992.0);
    out[1] = ((double)(w[2] >> 5) * 67108864.0 + (double)(w[3] >> 6)) * (1.0 / 9007199254740992.0);
}

void snow_rng_normal2(uint64_t seed, uint64_t stream, uint64_t counter, double out[2])
{
    double u[2];
    snow_rng_uniform2(seed, stream, counter, u);
    /* 1 - u lies in (0, 1], so the log is finite. */
    double radius = sqrt(-2.0 * log(1.0 - u[0]));
    double angle = 6.283185307179586 * u[1];
    out[0] = radius * cos(angle);
    out[1] = radius * sin(angle);
}
