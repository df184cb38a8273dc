/* common.h -- float helpers and guards shared by every pbrviz kernel.
 *
 * Guard values are not written here: they come in as -D defines built from
 * pbrviz/constants.py (DESIGN rule 2), so NumPy and OpenCL use one number.
 * Helpers are static: they are implementation details, not BRDF terms, and
 * the twin rule (every non-static function has a NumPy twin) skips them.
 */
#ifndef PBRVIZ_COMMON_H
#define PBRVIZ_COMMON_H

#ifndef PBRVIZ_ALPHA_MIN
#error "pbrviz kernels need the guard defines of pbrviz.constants.cl_defines()"
#endif

#define PBRVIZ_PI     3.14159265358979323846f
#define PBRVIZ_INV_PI 0.31830988618379067154f

static inline float sq(float x) { return x * x; }

/* x^5 by multiplications: exact to 3 roundings, and PoCL's pow() is slower. */
static inline float pow5(float x) { float x2 = x * x; return x2 * x2 * x; }

/* 1 - c^2 without cancellation near |c| = 1: (1 - c) is exact there (Sterbenz). */
static inline float sin2_from_cos(float c) { return fmax((1.0f - c) * (1.0f + c), 0.0f); }

static inline float3 vload3_at(global const float* p, int i) { return vload3(i, p); }

#endif
