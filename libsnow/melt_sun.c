/* Solar position: the Solar Position Algorithm (SPA) of I. Reda and
 * A. Andreas, "Solar position algorithm for solar radiation applications",
 * Solar Energy 76(5), 577-589 (2004); NREL/TP-560-34302 (revised 2008).
 * Its uncertainty is +-0.0003 degrees for the years -2000..6000. Step
 * numbers in the comments are the paper's sections (3.1 Julian day ...
 * 3.15 azimuth).
 *
 * Also the melt stage's earlier model, snow_sun_direction (Spencer 1971
 * declination, local solar time), kept for the history entries it wrote. */
#include <float.h>
#include <math.h>
#include <string.h>

#include "melt_internal.h"
#include "param_internal.h"
#include "melt_sun_tables.h"

static const double PI = 3.14159265358979323846;
static const double DEG = 3.14159265358979323846 / 180.0;

#define ROWS(a) ((int)(sizeof(a) / sizeof((a)[0])))

/* x mod 360 in [0, 360). */
static double wrap360(double x)
{
    double r = fmod(x, 360.0);
    return r < 0 ? r + 360.0 : r;
}

static int leap_year(int y)
{
    /* Gregorian from 1583, Julian before: the calendars of SPA's Julian day (3.1.1). */
    return y > 1582 ? (y % 4 == 0 && (y % 100 != 0 || y % 400 == 0)) : y % 4 == 0;
}

static int days_in_month(int year, int month)
{
    static const int days[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    return month == 2 && leap_year(year) ? 29 : days[month - 1];
}

/* 3.1.1: Julian day of a UT date; `d` is the day of the month with the
 * fraction of the day (the formula is linear in it, so any real works). */
static double julian_day(int year, int month, double d)
{
    int y = year, m = month;
    if (m <= 2) {
        y -= 1;
        m += 12;
    }
    double jd = floor(365.25 * (y + 4716.0)) + floor(30.6001 * (m + 1)) + d - 1524.5;
    if (jd > 2299160.0) {
        double a = floor(y / 100.0);
        jd += 2.0 - a + floor(a / 4.0);
    }
    return jd;
}

/* TT - UT in seconds when none is given: the Espenak-Meeus polynomial for
 * 2005-2050 and their long-term parabola elsewhere (NASA eclipse web site,
 * 2006). A minute of error moves the sun by 0.0004 degrees. */
static double delta_t_estimate(int year, int month)
{
    double y = year + (month - 0.5) / 12.0;
    if (y >= 2005.0 && y < 2050.0) {
        double t = y - 2000.0;
        return 62.92 + 0.32217 * t + 0.005589 * t * t;
    }
    double u = (y - 1820.0) / 100.0;
    return -20.0 + 32.0 * u * u;
}

/* 3.2.1-3.2.4: sum over k of jme^k sum_i A cos(B + C jme), / 1e8 (radians). */
typedef struct earth_term {
    const double (*t)[3];
    int rows;
} earth_term;

static double earth_series(const earth_term *terms, int n, double jme)
{
    double v = 0.0, p = 1.0;
    for (int k = 0; k < n; ++k) {
        double s = 0.0;
        for (int i = 0; i < terms[k].rows; ++i) s += terms[k].t[i][0] * cos(terms[k].t[i][1] + terms[k].t[i][2] * jme);
        v += s * p;
        p *= jme;
    }
    return v / 1e8;
}

/* Polynomial a[0] + a[1] x + ... (Horner). */
static double poly(const double *a, int n, double x)
{
    double v = 0.0;
    for (int i = n - 1; i >= 0; --i) v = v * x + a[i];
    return v;
}

#define SNOW_PARAM_STRUCT snow_sun_def
static const snow_param_info sun_params[] = {SNOW_SUN_PARAMS(SNOW_PARAM_ROW)};
SNOW_PARAM_ACCESSORS(sun, sun_params)
#undef SNOW_PARAM_STRUCT

snow_sun_def snow_sun_def_default(void)
{
    snow_sun_def d;
    memset(&d, 0, sizeof d);
    snow_param_table_defaults(sun_params, snow_sun_param_count(), &d);
    d.cookie = SNOW_COOKIE;
    return d;
}

snow_status snow_sun_def_validate(const snow_sun_def *d)
{
    SNOW_CHECK_DEF(d, "snow_sun_def");
    SNOW_FORWARD(snow_param_table_check(sun_params, snow_sun_param_count(), d, "sun"));
    return melt_sun_day_check(d, "sun");
}

snow_status melt_sun_day_check(const snow_sun_def *d, const char *who)
{
    /* The table bounds the day by 31; the month bounds it further. */
    int dim = days_in_month(d->year, d->month);
    SNOW_RETURN_IF(d->day > dim, SNOW_ERR_ARGUMENT, "%s day = %d is outside the allowed range 1..%d of %04d-%02d",
                   who, d->day, dim, d->year, d->month);
    return SNOW_OK;
}

snow_status snow_sun_position(const snow_sun_def *d, double seconds, snow_sun *out)
{
    SNOW_FORWARD(snow_sun_def_validate(d));
    SNOW_RETURN_IF(out == NULL, SNOW_ERR_ARGUMENT, "snow_sun_position: out is NULL");
    SNOW_RETURN_IF(!snow_is_finite(seconds) || fabs(seconds) > 1e11, SNOW_ERR_ARGUMENT,
                   "sun seconds = %g is outside the allowed range [-1e11, 1e11]", seconds);
    /* 3.1: Julian day (UT) and the ephemeris (TT) times. */
    double jd = julian_day(d->year, d->month, d->day + (d->hour - d->utc_offset) / 24.0) + seconds / 86400.0;
    double delta_t = isnan(d->delta_t) ? delta_t_estimate(d->year, d->month) : d->delta_t;
    double jde = jd + delta_t / 86400.0;
    double jc = (jd - 2451545.0) / 36525.0, jce = (jde - 2451545.0) / 36525.0, jme = jce / 10.0;

    /* 3.2: heliocentric longitude, latitude, radius of the Earth. */
    const earth_term lt[] = {{SPA_L0, ROWS(SPA_L0)}, {SPA_L1, ROWS(SPA_L1)}, {SPA_L2, ROWS(SPA_L2)},
                             {SPA_L3, ROWS(SPA_L3)}, {SPA_L4, ROWS(SPA_L4)}, {SPA_L5, ROWS(SPA_L5)}};
    const earth_term bt[] = {{SPA_B0, ROWS(SPA_B0)}, {SPA_B1, ROWS(SPA_B1)}};
    const earth_term rt[] = {{SPA_R0, ROWS(SPA_R0)}, {SPA_R1, ROWS(SPA_R1)}, {SPA_R2, ROWS(SPA_R2)},
                             {SPA_R3, ROWS(SPA_R3)}, {SPA_R4, ROWS(SPA_R4)}};
    double L = wrap360(earth_series(lt, ROWS(lt), jme) / DEG);
    double B = earth_series(bt, ROWS(bt), jme) / DEG;
    double R = earth_series(rt, ROWS(rt), jme);

    /* 3.3: geocentric longitude and latitude of the sun. */
    double theta = wrap360(L + 180.0), beta = -B;

    /* 3.4: nutation in longitude and obliquity. */
    static const double X0[] = {297.85036, 445267.111480, -0.0019142, 1.0 / 189474.0};
    static const double X1[] = {357.52772, 35999.050340, -0.0001603, -1.0 / 300000.0};
    static const double X2[] = {134.96298, 477198.867398, 0.0086972, 1.0 / 56250.0};
    static const double X3[] = {93.27191, 483202.017538, -0.0036825, 1.0 / 327270.0};
    static const double X4[] = {125.04452, -1934.136261, 0.0020708, 1.0 / 450000.0};
    const double x[5] = {poly(X0, 4, jce), poly(X1, 4, jce), poly(X2, 4, jce), poly(X3, 4, jce), poly(X4, 4, jce)};
    double dpsi = 0.0, deps = 0.0;
    for (int i = 0; i < ROWS(SPA_NUTATION_Y); ++i) {
        double arg = 0.0;
        for (int j = 0; j < 5; ++j) arg += x[j] * SPA_NUTATION_Y[i][j];
        arg *= DEG;
        dpsi += (SPA_NUTATION_ABCD[i][0] + SPA_NUTATION_ABCD[i][1] * jce) * sin(arg);
        deps += (SPA_NUTATION_ABCD[i][2] + SPA_NUTATION_ABCD[i][3] * jce) * cos(arg);
    }
    dpsi /= 36000000.0;
    deps /= 36000000.0;

    /* 3.5: true obliquity of the ecliptic (arc seconds polynomial in U = JME/10). */
    static const double E0[] = {84381.448, -4680.93, -1.55, 1999.25, -51.38, -249.67,
                                -39.05,    7.12,     27.87, 5.79,    2.45};
    double eps = poly(E0, ROWS(E0), jme / 10.0) / 3600.0 + deps;

    /* 3.6-3.7: aberration, apparent longitude of the sun. */
    double lambda = theta + dpsi - 20.4898 / (3600.0 * R);

    /* 3.8: apparent sidereal time at Greenwich. */
    double nu0 = wrap360(280.46061837 + 360.98564736629 * (jd - 2451545.0) + 0.000387933 * jc * jc -
                         jc * jc * jc / 38710000.0);
    double nu = nu0 + dpsi * cos(eps * DEG);

    /* 3.9-3.10: geocentric right ascension and declination. */
    double lr = lambda * DEG, er = eps * DEG, br = beta * DEG;
    double alpha = wrap360(atan2(sin(lr) * cos(er) - tan(br) * sin(er), cos(lr)) / DEG);
    double delta = asin(sin(br) * cos(er) + cos(br) * sin(er) * sin(lr));

    /* 3.11: local hour angle (longitude east positive). */
    double H = wrap360(nu + d->longitude - alpha) * DEG;

    /* 3.12: topocentric right ascension and declination (parallax). */
    double xi = 8.794 / (3600.0 * R) * DEG;
    double phi = d->latitude * DEG;
    double u = atan(0.99664719 * tan(phi));
    double xt = cos(u) + d->elevation / 6378140.0 * cos(phi);
    double yt = 0.99664719 * sin(u) + d->elevation / 6378140.0 * sin(phi);
    double dalpha = atan2(-xt * sin(xi) * sin(H), cos(delta) - xt * sin(xi) * cos(H));
    double delta_p = atan2((sin(delta) - yt * sin(xi)) * cos(dalpha), cos(delta) - xt * sin(xi) * cos(H));

    /* 3.13: topocentric local hour angle. */
    double Hp = H - dalpha;

    /* 3.14: topocentric elevation, refraction (applied while the sun's upper limb can be up), zenith. */
    double e0 = asin(sin(phi) * sin(delta_p) + cos(phi) * cos(delta_p) * cos(Hp)) / DEG;
    double de = 0.0;
    if (d->refraction && e0 >= -(0.26667 + 0.5667))
        de = d->pressure / 1010.0 * 283.0 / (273.0 + d->temperature) * 1.02 /
             (60.0 * tan((e0 + 10.3 / (e0 + 5.11)) * DEG));
    double e = e0 + de;

    /* 3.15: azimuth, eastward from north. */
    double gamma = atan2(sin(Hp), cos(Hp) * sin(phi) - tan(delta_p) * cos(phi)) / DEG;
    out->elevation = e;
    out->zenith = 90.0 - e;
    out->azimuth = wrap360(gamma + 180.0);
    out->declination = delta_p / DEG;
    double hp = wrap360(Hp / DEG);
    out->hour_angle = hp > 180.0 ? hp - 360.0 : hp;
    out->julian_day = jd;
    double az = out->azimuth * DEG, el = e * DEG;
    out->direction[0] = cos(el) * sin(az);
    out->direction[1] = cos(el) * cos(az);
    out->direction[2] = sin(el);
    return SNOW_OK;
}

snow_status snow_sun_direction(double latitude, int day, double hour, double dir[3])
{
    SNOW_RETURN_IF(!snow_is_finite(latitude) || latitude < -90 || latitude > 90, SNOW_ERR_ARGUMENT,
                   "latitude %g is outside the allowed range [-90, 90] degrees", latitude);
    SNOW_RETURN_IF(day < 1 || day > 366, SNOW_ERR_ARGUMENT, "day %d is outside the allowed range 1..366", day);
    SNOW_RETURN_IF(!snow_is_finite(hour), SNOW_ERR_ARGUMENT, "hour %g is not finite", hour);
    /* Spencer, "Fourier series representation of the position of the sun",
     * Search 2(5), 172 (1971): 0.15-0.29 degrees off SPA (it ignores the year
     * and the hour). */
    double g = 2.0 * PI * (day - 1) / 365.0;
    double decl = 0.006918 - 0.399912 * cos(g) + 0.070257 * sin(g) - 0.006758 * cos(2 * g) +
                  0.000907 * sin(2 * g) - 0.002697 * cos(3 * g) + 0.00148 * sin(3 * g);
    double h = (hour - 12.0) * PI / 12.0;
    double phi = latitude * PI / 180.0;
    dir[0] = -cos(decl) * sin(h);
    dir[1] = sin(decl) * cos(phi) - cos(decl) * sin(phi) * cos(h);
    dir[2] = sin(decl) * sin(phi) + cos(decl) * cos(phi) * cos(h);
    return SNOW_OK;
}
