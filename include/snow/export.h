/* Symbol export for libsnow: the library is built with hidden visibility and
 * only what is marked SNOW_API is exported. */
#ifndef SNOW_EXPORT_H
#define SNOW_EXPORT_H

#if defined(_WIN32) && defined(SNOW_BUILDING_LIBRARY)
#define SNOW_API __declspec(dllexport)
#elif defined(_WIN32)
#define SNOW_API __declspec(dllimport)
#elif defined(__GNUC__) && defined(SNOW_BUILDING_LIBRARY)
#define SNOW_API __attribute__((visibility("default")))
#else
#define SNOW_API
#endif

#endif
