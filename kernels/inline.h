/* inline.h -- inlinable, bit-identical replacements for the OpenCL built-ins
 * that PoCL 3.0 (LLVM 14, the pip pocl-binary-distribution) leaves as
 * out-of-line calls in the compiled kernels.
 *
 * Why: PoCL links its built-in library after the kernel is optimised, so
 * `select`, `sqrt`, `fmax`, `clamp`, `dot`, `normalize`, `vload8` ... stay
 * calls. Every call passes vectors through memory and spills the live AVX-512
 * registers (the wide shading kernel held 564 calls; `pbrviz bench` counts
 * them in the compiled binaries). Other OpenCL drivers inline their own
 * built-ins, so the host sets -DPBRVIZ_INLINE_BUILTINS=1 only for PoCL CPU
 * devices (pbrviz.cl.program.inline_builtins).
 *
 * Each function below computes exactly what PoCL's built-in computes on this
 * target, read off its disassembly (same operations, same order, no
 * contraction into fma where the built-in has none), so results are
 * bit-identical: tests/test_inline.py compares renders, the twins' kernels
 * and edge cases (NaN, +-0, inf, subnormals) with and without this header.
 *
 * Mechanism: overloadable static always-inline functions pb_<name>, then
 * `#define <name>(...) pb_<name>(...)` so the kernels keep the standard names
 * (PoCL's own headers define them as macros of its _cl_ functions: #undef first).
 * shuffle2 takes a run-time mask in OpenCL; kernels that shuffle with
 * constant masks use the SHUFFLE2_* macros of shade_wide.cl instead.
 */
#ifndef PBRVIZ_INLINE_H
#define PBRVIZ_INLINE_H

#define PB_INL static inline __attribute__((overloadable, always_inline))

#ifdef cl_khr_fp64
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#define PB_HAS_DOUBLE 1
#else
#define PB_HAS_DOUBLE 0
#endif

/* ---- sqrt: correctly rounded (vsqrtps); per lane, the vectoriser packs it ---- */
PB_INL float pb_sqrt(float x) { return __builtin_sqrtf(x); }
/* lanes written out (a run-time loop over x[i] is not unrolled: stack traffic) */
#define PB_L2(S, x) S(x.s0), S(x.s1)
#define PB_L3(S, x) S(x.s0), S(x.s1), S(x.s2)
#define PB_L4(S, x) S(x.s0), S(x.s1), S(x.s2), S(x.s3)
#define PB_L8(S, x) S(x.s0), S(x.s1), S(x.s2), S(x.s3), S(x.s4), S(x.s5), S(x.s6), S(x.s7)
#define PB_L16(S, x) PB_L8(S, x), S(x.s8), S(x.s9), S(x.sa), S(x.sb), S(x.sc), S(x.sd), S(x.se), S(x.sf)
#define PB_SQRT_V(T, N, S) PB_INL T pb_sqrt(T x) { return (T)(PB_L##N(S, x)); }
PB_SQRT_V(float2, 2, __builtin_sqrtf)
PB_SQRT_V(float3, 3, __builtin_sqrtf)
PB_SQRT_V(float4, 4, __builtin_sqrtf)
PB_SQRT_V(float8, 8, __builtin_sqrtf)
PB_SQRT_V(float16, 16, __builtin_sqrtf)

/* ---- fmax / fmin: PoCL gives x where y is NaN, else (x > y ? x : y) ------------ */
/* (vmaxss y, x; then x where unord(y, y)): ties (+0, -0) give y, as PoCL. */
#define PB_MINMAX(T, S)                                                          \
    PB_INL T pb_fmax(T x, T y) { return (x > y || y != y) ? x : y; }             \
    PB_INL T pb_fmin(T x, T y) { return (x < y || y != y) ? x : y; }
#define PB_MINMAX_V(T, S)                                                        \
    PB_INL T pb_fmax(T x, T y) { return ((x > y) | (y != y)) ? x : y; }          \
    PB_INL T pb_fmin(T x, T y) { return ((x < y) | (y != y)) ? x : y; }          \
    PB_INL T pb_fmax(T x, S y) { return pb_fmax(x, (T)(y)); }                    \
    PB_INL T pb_fmin(T x, S y) { return pb_fmin(x, (T)(y)); }
PB_MINMAX(float, float)
PB_MINMAX_V(float2, float)
PB_MINMAX_V(float3, float)
PB_MINMAX_V(float4, float)
PB_MINMAX_V(float8, float)
PB_MINMAX_V(float16, float)

/* ---- clamp: fmin(fmax(x, lo), hi) with the fmax / fmin above (PoCL's,
 * NaN bounds ignored; with constant bounds it compiles to vmaxps, vminps) ---- */
#define PB_CLAMP(T, S)                                                           \
    PB_INL T pb_clamp(T x, T lo, T hi) { return pb_fmin(pb_fmax(x, lo), hi); }
#define PB_CLAMP_V(T, S)                                                         \
    PB_CLAMP(T, S)                                                               \
    PB_INL T pb_clamp(T x, S lo, S hi) { return pb_clamp(x, (T)(lo), (T)(hi)); }
PB_CLAMP(float, float)
PB_CLAMP_V(float2, float)
PB_CLAMP_V(float3, float)
PB_CLAMP_V(float4, float)
PB_CLAMP_V(float8, float)
PB_CLAMP_V(float16, float)

/* ---- copysign: |x| with the sign bit of y -------------------------------------- */
PB_INL float pb_copysign(float x, float y) { return as_float((as_uint(x) & 0x7fffffffu) | (as_uint(y) & 0x80000000u)); }

/* ---- select(a, b, c): b where c (scalar: c != 0; vector: the MSB of c) ------------ */
PB_INL float pb_select(float a, float b, int c) { return c ? b : a; }
PB_INL float pb_select(float a, float b, uint c) { return c ? b : a; }
PB_INL int pb_select(int a, int b, int c) { return c ? b : a; }
#define PB_SELECT_V(T, C)                                                        \
    PB_INL T pb_select(T a, T b, C c) { return (c < (C)(0)) ? b : a; }
#define PB_SELECT_VU(T, C, U)                                                    \
    PB_INL T pb_select(T a, T b, U c) { return (CONCAT_INL(as_, C)(c) < (C)(0)) ? b : a; }
#define CONCAT_INL(a, b) a##b
PB_SELECT_V(float2, int2)
PB_SELECT_V(float3, int3)
PB_SELECT_V(float4, int4)
PB_SELECT_V(float8, int8)
PB_SELECT_V(float16, int16)
PB_SELECT_V(int2, int2)
PB_SELECT_V(int3, int3)
PB_SELECT_V(int4, int4)
PB_SELECT_V(int8, int8)
PB_SELECT_V(int16, int16)
PB_SELECT_VU(uchar8, char8, uchar8)
PB_SELECT_VU(uchar16, char16, uchar16)
PB_SELECT_V(uchar8, char8)
PB_SELECT_V(uchar16, char16)

/* ---- integer max/min, all -------------------------------------------------------- */
PB_INL int pb_max(int a, int b) { return a > b ? a : b; }
PB_INL int pb_min(int a, int b) { return a < b ? a : b; }
#define PB_IMAX_V(T)                                                             \
    PB_INL T pb_max(T a, T b) { return (a > b) ? a : b; }                        \
    PB_INL T pb_min(T a, T b) { return (a < b) ? a : b; }
PB_IMAX_V(int2)
PB_IMAX_V(int4)
PB_IMAX_V(int8)
PB_IMAX_V(int16)
PB_INL int pb_all(int8 c) { return ((c.s0 & c.s1 & c.s2 & c.s3 & c.s4 & c.s5 & c.s6 & c.s7) < 0) ? 1 : 0; }
PB_INL int pb_all(int16 c) { return pb_all(c.lo & c.hi); }
PB_INL int pb_any(int2 c) { return ((c.s0 | c.s1) < 0) ? 1 : 0; }
PB_INL int pb_any(int4 c) { return pb_any(c.lo | c.hi); }
PB_INL int pb_any(int8 c) { return pb_any(c.lo | c.hi); }
PB_INL int pb_any(int16 c) { return pb_any(c.lo | c.hi); }

/* ---- dot and normalize of 3-vectors: PoCL multiplies, then adds (x + y) + z
 * without fma; normalize rescales tiny, huge and infinite vectors first ---------- */
PB_INL float pb_dot(float3 a, float3 b)
{
#pragma OPENCL FP_CONTRACT OFF
    float3 m = a * b;
    return m.z + (m.x + m.y);
}
PB_INL float3 pb_normalize(float3 v)
{
    if (v.x == 0.0f && v.y == 0.0f && v.z == 0.0f) return v;
    float l2 = pb_dot(v, v);
    if (l2 < FLT_MIN) {                        /* subnormal length: scale up by 2^86 */
        v = v * 0x1p86f;
        l2 = pb_dot(v, v);
    } else if (!(l2 < INFINITY) && l2 == l2) { /* overflow: scale down by 2^-66 */
        v = v * 0x1p-66f;
        l2 = pb_dot(v, v);
        if (!(l2 < INFINITY) && l2 == l2) {    /* an infinite component: its sign, others 0 */
            float3 one = (float3)(pb_copysign(1.0f, v.x), pb_copysign(1.0f, v.y), pb_copysign(1.0f, v.z));
            float3 zero = (float3)(pb_copysign(0.0f, v.x), pb_copysign(0.0f, v.y), pb_copysign(0.0f, v.z));
            v = ((as_int3(v) & 0x7fffffff) == 0x7f800000) ? one : zero;
            l2 = pb_dot(v, v);
        }
    }
    return v * (1.0f / pb_sqrt(l2));
}

/* ---- cross: products then differences, no fma (as PoCL's) -------------------------- */
PB_INL float3 pb_cross(float3 a, float3 b)
{
#pragma OPENCL FP_CONTRACT OFF
    float3 p = a.yzx * b.zxy, q = a.zxy * b.yzx;
    return p - q;
}

/* ---- fabs, isnan (bit tests), rsqrt (1 / sqrt, correctly rounded steps) ------------ */
PB_INL float pb_fabs(float x) { return as_float(as_uint(x) & 0x7fffffffu); }
PB_INL float3 pb_fabs(float3 x) { return as_float3(as_uint3(x) & 0x7fffffffu); }
PB_INL float8 pb_fabs(float8 x) { return as_float8(as_uint8(x) & 0x7fffffffu); }
PB_INL float16 pb_fabs(float16 x) { return as_float16(as_uint16(x) & 0x7fffffffu); }
PB_INL int pb_isnan(float x) { return (as_uint(x) & 0x7fffffffu) > 0x7f800000u; }
PB_INL int3 pb_isnan(float3 x) { return (as_uint3(x) & 0x7fffffffu) > 0x7f800000u; }
PB_INL int8 pb_isnan(float8 x) { return (as_uint8(x) & 0x7fffffffu) > 0x7f800000u; }
PB_INL int16 pb_isnan(float16 x) { return (as_uint16(x) & 0x7fffffffu) > 0x7f800000u; }
PB_INL float pb_rsqrt(float x) { return 1.0f / __builtin_sqrtf(x); }

/* ---- vload / vstore: unaligned loads and stores of a packed struct ---------------- */
typedef struct __attribute__((packed)) { float2 v; } pb_f2;
typedef struct __attribute__((packed)) { float8 v; } pb_f8;
typedef struct __attribute__((packed)) { float16 v; } pb_f16;
typedef struct __attribute__((packed)) { int8 v; } pb_i8;
typedef struct __attribute__((packed)) { int16 v; } pb_i16;
typedef struct __attribute__((packed)) { uchar8 v; } pb_u8;
typedef struct __attribute__((packed)) { uchar16 v; } pb_u16;
PB_INL float3 pb_vload3(size_t i, const global float* p) { p += 3 * i; return (float3)(p[0], p[1], p[2]); }
PB_INL float3 pb_vload3(size_t i, const private float* p) { p += 3 * i; return (float3)(p[0], p[1], p[2]); }
PB_INL float3 pb_vload3(size_t i, const constant float* p) { p += 3 * i; return (float3)(p[0], p[1], p[2]); }
PB_INL int3 pb_vload3(size_t i, const global int* p) { p += 3 * i; return (int3)(p[0], p[1], p[2]); }
PB_INL void pb_vstore3(float3 v, size_t i, global float* p) { p += 3 * i; p[0] = v.x; p[1] = v.y; p[2] = v.z; }
PB_INL void pb_vstore3(uchar3 v, size_t i, global uchar* p) { p += 3 * i; p[0] = v.x; p[1] = v.y; p[2] = v.z; }
PB_INL float2 pb_vload2(size_t i, const global float* p) { return ((const global pb_f2*)(p + 2 * i))->v; }
PB_INL float8 pb_vload8(size_t i, const global float* p) { return ((const global pb_f8*)(p + 8 * i))->v; }
PB_INL float16 pb_vload16(size_t i, const global float* p) { return ((const global pb_f16*)(p + 16 * i))->v; }
PB_INL int8 pb_vload8(size_t i, const global int* p) { return ((const global pb_i8*)(p + 8 * i))->v; }
PB_INL int16 pb_vload16(size_t i, const global int* p) { return ((const global pb_i16*)(p + 16 * i))->v; }
PB_INL void pb_vstore8(float8 v, size_t i, global float* p) { ((global pb_f8*)(p + 8 * i))->v = v; }
PB_INL void pb_vstore16(float16 v, size_t i, global float* p) { ((global pb_f16*)(p + 16 * i))->v = v; }
PB_INL void pb_vstore8(uchar8 v, size_t i, global uchar* p) { ((global pb_u8*)(p + 8 * i))->v = v; }
PB_INL void pb_vstore16(uchar16 v, size_t i, global uchar* p) { ((global pb_u16*)(p + 16 * i))->v = v; }

#if PB_HAS_DOUBLE
PB_INL double pb_sqrt(double x) { return __builtin_sqrt(x); }
PB_SQRT_V(double3, 3, __builtin_sqrt)
PB_SQRT_V(double8, 8, __builtin_sqrt)
PB_SQRT_V(double16, 16, __builtin_sqrt)
PB_MINMAX(double, double)
PB_MINMAX_V(double3, double)
PB_MINMAX_V(double8, double)
PB_MINMAX_V(double16, double)
PB_INL double pb_copysign(double x, double y)
{
    return as_double((as_ulong(x) & 0x7fffffffffffffffUL) | (as_ulong(y) & 0x8000000000000000UL));
}
PB_SELECT_V(double8, long8)
PB_SELECT_V(double16, long16)
PB_INL int pb_any(long2 c) { return ((c.s0 | c.s1) < 0) ? 1 : 0; }
PB_INL int pb_any(long4 c) { return pb_any(c.lo | c.hi); }
PB_INL int pb_any(long8 c) { return pb_any(c.lo | c.hi); }
PB_INL int pb_any(long16 c) { return pb_any(c.lo | c.hi); }
PB_INL double pb_fabs(double x) { return as_double(as_ulong(x) & 0x7fffffffffffffffUL); }
PB_INL double3 pb_fabs(double3 x) { return as_double3(as_ulong3(x) & 0x7fffffffffffffffUL); }
PB_INL double pb_dot(double3 a, double3 b)
{
#pragma OPENCL FP_CONTRACT OFF
    double3 m = a * b;
    return m.z + (m.x + m.y);
}
PB_INL double3 pb_normalize(double3 v)
{
    if (v.x == 0.0 && v.y == 0.0 && v.z == 0.0) return v;
    double l2 = pb_dot(v, v);
    if (l2 < DBL_MIN) {                        /* subnormal length: scale up by 2^563 */
        v = v * 0x1p563;
        l2 = pb_dot(v, v);
    } else if (!(l2 < INFINITY) && l2 == l2) { /* overflow: scale down by 2^-514 */
        v = v * 0x1p-514;
        l2 = pb_dot(v, v);
        if (!(l2 < INFINITY) && l2 == l2) {
            double3 one = (double3)(pb_copysign(1.0, v.x), pb_copysign(1.0, v.y), pb_copysign(1.0, v.z));
            double3 zero = (double3)(pb_copysign(0.0, v.x), pb_copysign(0.0, v.y), pb_copysign(0.0, v.z));
            v = ((as_long3(v) & 0x7fffffffffffffffL) == 0x7ff0000000000000L) ? one : zero;
            l2 = pb_dot(v, v);
        }
    }
    return v * (1.0 / pb_sqrt(l2));
}
PB_INL double3 pb_vload3(size_t i, const global double* p) { p += 3 * i; return (double3)(p[0], p[1], p[2]); }
#endif

#undef sqrt
#define sqrt(x) pb_sqrt(x)
#undef fmax
#define fmax(x, y) pb_fmax(x, y)
#undef fmin
#define fmin(x, y) pb_fmin(x, y)
#undef clamp
#define clamp(x, lo, hi) pb_clamp(x, lo, hi)
#undef copysign
#define copysign(x, y) pb_copysign(x, y)
#undef select
#define select(a, b, c) pb_select(a, b, c)
#undef max
#define max(a, b) pb_max(a, b)
#undef min
#define min(a, b) pb_min(a, b)
#undef all
#define all(c) pb_all(c)
#undef any
#define any(c) pb_any(c)
#undef cross
#define cross(a, b) pb_cross(a, b)
#undef fabs
#define fabs(x) pb_fabs(x)
#undef isnan
#define isnan(x) pb_isnan(x)
#undef rsqrt
#define rsqrt(x) pb_rsqrt(x)
#undef dot
#define dot(a, b) pb_dot(a, b)
#undef normalize
#define normalize(v) pb_normalize(v)
#undef vload2
#define vload2(i, p) pb_vload2(i, p)
#undef vload3
#define vload3(i, p) pb_vload3(i, p)
#undef vload8
#define vload8(i, p) pb_vload8(i, p)
#undef vload16
#define vload16(i, p) pb_vload16(i, p)
#undef vstore3
#define vstore3(v, i, p) pb_vstore3(v, i, p)
#undef vstore8
#define vstore8(v, i, p) pb_vstore8(v, i, p)
#undef vstore16
#define vstore16(v, i, p) pb_vstore16(v, i, p)

#endif
