/* common.h -- the number types, float helpers and guards of every pbrviz kernel.
 *
 * Guard values are not written here: they come in as -D defines built from
 * pbrviz/constants.py (docs/design/architecture.md), so NumPy and OpenCL use one number.
 * Helpers are static: they are implementation details, not BRDF terms, and
 * the twin rule (every non-static function has a NumPy twin) skips them.
 *
 * Width: the BRDF, light and display functions are written once in REAL and
 * REAL3 and compiled either per pixel (PBRVIZ_WIDTH=1: REAL = float, REAL3 =
 * float3, what the twins and most kernels use) or for 8 or 16 pixels at a time
 * (PBRVIZ_WIDTH=8/16: REAL = float8/16, REAL3 = three of them; shade_wide.cl).
 * PoCL does not vectorise across work-items here; explicit vectors run ~7x
 * faster (float8) and ~15x (float16 on AVX-512).
 * So the code is branch-free on per-pixel conditions: `select`, never `if`,
 * for anything that differs between pixels (compile-time choices stay `if`).
 */
#ifndef PBRVIZ_COMMON_H
#define PBRVIZ_COMMON_H

#ifndef PBRVIZ_ALPHA_MIN
#error "pbrviz kernels need the guard defines of pbrviz.constants.cl_defines()"
#endif
#ifndef PBRVIZ_WIDTH
#define PBRVIZ_WIDTH 1
#endif

/* PoCL CPU devices: inlinable, bit-identical built-ins (inline.h; the host
 * sets PBRVIZ_INLINE_BUILTINS=1 there, other drivers inline their own). */
#ifndef PBRVIZ_INLINE_BUILTINS
#define PBRVIZ_INLINE_BUILTINS 0
#endif
#if PBRVIZ_INLINE_BUILTINS
#include "inline.h"
#endif

#define PBRVIZ_PI     3.14159265358979323846f
#define PBRVIZ_INV_PI 0.31830988618379067154f

#if PBRVIZ_WIDTH == 1
typedef float REAL;
typedef int RINT;            /* what a comparison of REALs gives */
typedef float3 REAL3;
#elif PBRVIZ_WIDTH == 8
typedef float8 REAL;
typedef int8 RINT;
typedef int8 IDX;            /* one material id per pixel */
typedef uchar8 UCHARW;       /* one 8-bit value per pixel */
typedef struct { float8 x, y, z; } REAL3;
#elif PBRVIZ_WIDTH == 16
typedef float16 REAL;
typedef int16 RINT;
typedef int16 IDX;
typedef uchar16 UCHARW;
typedef struct { float16 x, y, z; } REAL3;
#else
#error "PBRVIZ_WIDTH must be 1, 8 or 16"
#endif

/* Every device function is inlined: the 8/16-wide kernel passes structs of
 * vectors (REAL3, MaterialParams), which must live in registers, not on a
 * stack (measured: 25-35 % faster in shade_wide.cl). */
#define PBRVIZ_FN __attribute__((always_inline))

static inline PBRVIZ_FN REAL sq(REAL x) { return x * x; }

/* x^5 by multiplications: exact to 3 roundings, and PoCL's pow() is slower. */
static inline PBRVIZ_FN REAL pow5(REAL x) { REAL x2 = x * x; return x2 * x2 * x; }

/* 1 - c^2 without cancellation near |c| = 1: (1 - c) is exact there (Sterbenz). */
static inline PBRVIZ_FN REAL sin2_from_cos(REAL c) { return fmax((1.0f - c) * (1.0f + c), 0.0f); }

/* c ? a : b per pixel */
static inline PBRVIZ_FN REAL where(RINT c, REAL a, REAL b) { return select(b, a, c); }

#if PBRVIZ_WIDTH > 1
/* 0xff on the lanes where c is set, 0 elsewhere: a per-pixel byte mask */
#if PBRVIZ_WIDTH == 8
static inline PBRVIZ_FN UCHARW mask_u8(RINT c) { return as_uchar8(convert_char8(c)); }
#else
static inline PBRVIZ_FN UCHARW mask_u8(RINT c) { return as_uchar16(convert_char16(c)); }
#endif

/* the smallest / largest of the lanes where keep is set (+inf / -inf when none):
 * the fused pass's per-work-item light box and the packet BVH's visit order */
static inline PBRVIZ_FN float lanes_min_where(REAL v, RINT keep)
{
    v = select((REAL)(INFINITY), v, keep);
#if PBRVIZ_WIDTH == 16
    float8 m8 = fmin(v.lo, v.hi);
#else
    float8 m8 = v;
#endif
    float4 m4 = fmin(m8.lo, m8.hi);
    float2 m2 = fmin(m4.lo, m4.hi);
    return fmin(m2.x, m2.y);
}

static inline PBRVIZ_FN float lanes_max_where(REAL v, RINT keep)
{
    return -lanes_min_where(-v, keep);
}
#endif

/* ---- REAL3: the same few operations for float3 and for three float8 ---- */
static inline PBRVIZ_FN REAL3 r3(REAL x, REAL y, REAL z) { REAL3 v; v.x = x; v.y = y; v.z = z; return v; }
static inline PBRVIZ_FN REAL3 r3_splat(REAL s) { return r3(s, s, s); }
static inline PBRVIZ_FN REAL3 r3_add(REAL3 a, REAL3 b) { return r3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline PBRVIZ_FN REAL3 r3_sub(REAL3 a, REAL3 b) { return r3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline PBRVIZ_FN REAL3 r3_mul(REAL3 a, REAL3 b) { return r3(a.x * b.x, a.y * b.y, a.z * b.z); }
static inline PBRVIZ_FN REAL3 r3_div(REAL3 a, REAL3 b) { return r3(a.x / b.x, a.y / b.y, a.z / b.z); }
static inline PBRVIZ_FN REAL3 r3_scale(REAL3 a, REAL s) { return r3(a.x * s, a.y * s, a.z * s); }
static inline PBRVIZ_FN REAL3 r3_neg(REAL3 a) { return r3(-a.x, -a.y, -a.z); }
static inline PBRVIZ_FN REAL r3_dot(REAL3 a, REAL3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline PBRVIZ_FN REAL3 r3_cross(REAL3 a, REAL3 b)
{
    return r3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline PBRVIZ_FN REAL3 r3_normalize(REAL3 a) { return r3_scale(a, 1.0f / sqrt(r3_dot(a, a))); }
/* OpenCL's mix(a, b, t) = a + (b - a) t per component */
static inline PBRVIZ_FN REAL3 r3_mix(REAL3 a, REAL3 b, REAL t) { return r3_add(a, r3_scale(r3_sub(b, a), t)); }
static inline PBRVIZ_FN REAL3 r3_where(RINT c, REAL3 a, REAL3 b)
{
    return r3(where(c, a.x, b.x), where(c, a.y, b.y), where(c, a.z, b.z));
}
/* a uniform float3 (a light's colour, a camera position) for every pixel */
static inline PBRVIZ_FN REAL3 r3_from(float3 v) { return r3((REAL)(v.x), (REAL)(v.y), (REAL)(v.z)); }

#endif
