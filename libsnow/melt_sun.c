/* Solar position from latitude, day of the year and local solar time.
 *
 * Declination: J. W. Spencer, "Fourier series representation of the
 * position of the sun", Search 2(5), 172 (1971); its maximum error is
 * 0.0006 rad (0.035 degrees). Local *solar* time is given, so the equation
 * of time is not needed: the hour angle is 15 degrees per hour from noon.
 * No refraction, no parallax: the direction is good to about 0.05 degrees
 * plus the 0.5-degree refraction near the horizon, far finer than a voxel's
 * view of the sky needs. */
#include <math.h>

#include "melt_internal.h"

static const double PI = 3.14159265358979323846;

snow_status snow_sun_direction(double latitude, int day, double hour, double dir[3])
{
    SNOW_RETURN_IF(!snow_is_finite(latitude) || latitude < -90 || latitude > 90, SNOW_ERR_ARGUMENT,
                   "latitude %g is outside the allowed range [-90, 90] degrees", latitude);
    SNOW_RETURN_IF(day < 1 || day > 366, SNOW_ERR_ARGUMENT, "day %d is outside the allowed range 1..366", day);
    SNOW_RETURN_IF(!snow_is_finite(hour), SNOW_ERR_ARGUMENT, "hour %g is not finite", hour);
    double gamma = 2.0 * PI * (day - 1) / 365.0;
    double decl = 0.006918 - 0.399912 * cos(gamma) + 0.070257 * sin(gamma) - 0.006758 * cos(2 * gamma) +
                  0.000907 * sin(2 * gamma) - 0.002697 * cos(3 * gamma) + 0.00148 * sin(3 * gamma);
    double h = (hour - 12.0) * PI / 12.0;
    double phi = latitude * PI / 180.0;
    /* Rotating the equatorial direction (hour angle h, declination decl)
     * into the local east-north-up frame. */
    dir[0] = -cos(decl) * sin(h);
    dir[1] = sin(decl) * cos(phi) - cos(decl) * sin(phi) * cos(h);
    dir[2] = sin(decl) * sin(phi) + cos(decl) * cos(phi) * cos(h);
    return SNOW_OK;
}
