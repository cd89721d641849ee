/* Philox4x32-10 against the Random123 known-answer vectors, and the
 * statistics of the derived uniform and normal draws. */
#include <math.h>

#include "check_suite.h"
#include "internal.h"

START_TEST(philox_known_answers)
{
    /* Random123 kat_vectors: philox4x32 10 rounds. */
    static const uint32_t ctr[3][4] = {
        {0, 0, 0, 0},
        {0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu},
        {0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u}};
    static const uint32_t key[3][2] = {{0, 0}, {0xffffffffu, 0xffffffffu}, {0xa4093822u, 0x299f31d0u}};
    static const uint32_t expect[3][4] = {
        {0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u},
        {0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu},
        {0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u}};
    for (int v = 0; v < 3; ++v) {
        uint32_t out[4];
        snow_philox4x32(ctr[v], key[v], out);
        for (int k = 0; k < 4; ++k) ck_assert_uint_eq(out[k], expect[v][k]);
    }
}
END_TEST

START_TEST(keys_separate_streams)
{
    uint32_t a[4], b[4], c[4], d[4];
    snow_rng_u32x4(1, 2, 3, a);
    snow_rng_u32x4(1, 2, 3, b);
    snow_rng_u32x4(1, 3, 3, c);
    snow_rng_u32x4(2, 2, 3, d);
    for (int k = 0; k < 4; ++k) ck_assert_uint_eq(a[k], b[k]);
    ck_assert(a[0] != c[0] || a[1] != c[1]);
    ck_assert(a[0] != d[0] || a[1] != d[1]);
}
END_TEST

START_TEST(uniform_moments)
{
    const int n = 200000;
    double sum = 0, sum2 = 0, lo = 1, hi = 0;
    for (int i = 0; i < n; ++i) {
        double u[2];
        snow_rng_uniform2(7, 11, (uint64_t)i, u);
        for (int k = 0; k < 2; ++k) {
            ck_assert(u[k] >= 0.0 && u[k] < 1.0);
            sum += u[k];
            sum2 += u[k] * u[k];
            lo = fmin(lo, u[k]);
            hi = fmax(hi, u[k]);
        }
    }
    double m = sum / (2.0 * n), var = sum2 / (2.0 * n) - m * m;
    /* Standard error of the mean: sqrt(1/12 / 4e5) = 4.6e-4; allow 5 of them. */
    ck_assert_double_le(fabs(m - 0.5), 2.3e-3);
    ck_assert_double_le(fabs(var - 1.0 / 12.0), 1e-3);
    ck_assert_double_le(lo, 1e-4);
    ck_assert_double_ge(hi, 1 - 1e-4);
}
END_TEST

START_TEST(normal_moments)
{
    const int n = 200000;
    double sum = 0, sum2 = 0, sum4 = 0, cross = 0;
    for (int i = 0; i < n; ++i) {
        double z[2];
        snow_rng_normal2(3, 5, (uint64_t)i, z);
        ck_assert(isfinite(z[0]) && isfinite(z[1]));
        for (int k = 0; k < 2; ++k) {
            sum += z[k];
            sum2 += z[k] * z[k];
            sum4 += z[k] * z[k] * z[k] * z[k];
        }
        cross += z[0] * z[1];
    }
    double N = 2.0 * n;
    ck_assert_double_le(fabs(sum / N), 5 * sqrt(1.0 / N));
    ck_assert_double_le(fabs(sum2 / N - 1.0), 5 * sqrt(2.0 / N));
    ck_assert_double_le(fabs(sum4 / N - 3.0), 5 * sqrt(96.0 / N));
    ck_assert_double_le(fabs(cross / n), 5 * sqrt(1.0 / n));
}
END_TEST

Suite *make_suite(void)
{
    Suite *s = suite_create("rng");
    TCase *tc = tcase_create("philox");
    tcase_add_test(tc, philox_known_answers);
    tcase_add_test(tc, keys_separate_streams);
    tcase_add_test(tc, uniform_moments);
    tcase_add_test(tc, normal_moments);
    tcase_set_timeout(tc, 120);
    suite_add_tcase(s, tc);
    return s;
}
