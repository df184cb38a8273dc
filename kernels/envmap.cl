/* envmap.cl -- the equirectangular environment mapping (twin: pbrviz/envmap_np.py).
 *
 * The one place in OpenCL where a direction becomes a texel and back; the
 * convention is written in pbrviz/envmap.py. frame[] = the world-to-
 * environment rotation R (row-major 3x3, the environment's up -> local +y),
 * then the rotation about up in radians. For d = R w:
 *   theta = acos(d.y) (0 = up), phi = atan2(d.z, d.x);
 *   u = frac(0.5 + (phi + rotation) / 2pi), v = theta / pi;
 *   texel (row, col) = (floor(v H), floor(u W)), row 0 at the top (up).
 * env[] holds H*W RGB float triples, row-major from the top row.
 * Lookups are bilinear, wrapping in u, clamped in v; env_lookup at any width.
 */
#ifndef PBRVIZ_ENVMAP_CL
#define PBRVIZ_ENVMAP_CL
#include "common.h"

#define ENV_FRAME_STRIDE 10
#define PBRVIZ_TWO_PI 6.28318530717958647692f

/* Written once in REAL / REAL3 (common.h): per pixel (PBRVIZ_WIDTH 1, every
 * kernel in ibl.cl) and 8 or 16 pixels at a time (the fused frame, frame.cl),
 * the same operations in the same order at every width, so the fused frame's
 * lookups are bit-identical to the per-pixel kernels'. */

/* acos and atan2 at every width as PoCL's 16-wide built-ins (inline.h hosts): its
 * scalar and 16-wide libm differ in the last bit (measured: 12292 of 4.2e6 acos
 * values), and the lanes of a 16-wide call do not depend on each other. Other
 * drivers take their own built-ins (the fused frame runs on PoCL only). */
#if PBRVIZ_INLINE_BUILTINS && PBRVIZ_WIDTH == 1
static inline PBRVIZ_FN float env_acos(float x) { return acos((float16)(x)).s0; }
static inline PBRVIZ_FN float env_atan2(float y, float x) { return atan2((float16)(y), (float16)(x)).s0; }
#elif PBRVIZ_INLINE_BUILTINS && PBRVIZ_WIDTH == 8
static inline PBRVIZ_FN float8 env_acos(float8 x) { return acos((float16)(x, x)).lo; }
static inline PBRVIZ_FN float8 env_atan2(float8 y, float8 x) { return atan2((float16)(y, y), (float16)(x, x)).lo; }
#else
#define env_acos acos
#define env_atan2 atan2
#endif

#if PBRVIZ_WIDTH == 1
#define ENV_INT(x) ((int)(x))
#define ENV_FLOAT(x) ((float)(x))
#elif PBRVIZ_WIDTH == 8
#define ENV_INT(x) convert_int8(x)
#define ENV_FLOAT(x) convert_float8(x)
#define ENV_GATHER(t, r, k) ((float8)(t[r.s0 + k], t[r.s1 + k], t[r.s2 + k], t[r.s3 + k], \
                                      t[r.s4 + k], t[r.s5 + k], t[r.s6 + k], t[r.s7 + k]))
#else
#define ENV_INT(x) convert_int16(x)
#define ENV_FLOAT(x) convert_float16(x)
#define ENV_GATHER(t, r, k) ((float16)(t[r.s0 + k], t[r.s1 + k], t[r.s2 + k], t[r.s3 + k], \
                                       t[r.s4 + k], t[r.s5 + k], t[r.s6 + k], t[r.s7 + k], \
                                       t[r.s8 + k], t[r.s9 + k], t[r.sa + k], t[r.sb + k], \
                                       t[r.sc + k], t[r.sd + k], t[r.se + k], t[r.sf + k]))
#endif

/* floor(x), bit for bit (-0 stays -0, NaN and |x| >= 2^23 pass through): PoCL leaves
 * floor as an out-of-line call (see inline.h) */
#if PBRVIZ_INLINE_BUILTINS
static inline PBRVIZ_FN REAL env_floor(REAL x)
{
    REAL t = ENV_FLOAT(ENV_INT(x));          /* exact for |x| < 2^23 */
    t = where(t > x, t - 1.0f, t);
    t = where(t == 0.0f, x * 0.0f, t);       /* floor(-0) = -0, floor(0.3) = +0 */
    return where(fabs(x) < 0x1p23f, t, x);
}
#else
#define env_floor floor
#endif

static PBRVIZ_FN REAL3 env_to_local(REAL3 d, global const float* frame)
{
    return r3(frame[0] * d.x + frame[1] * d.y + frame[2] * d.z,
              frame[3] * d.x + frame[4] * d.y + frame[5] * d.z,
              frame[6] * d.x + frame[7] * d.y + frame[8] * d.z);
}

/* (u, v) of direction d, any width */
static PBRVIZ_FN void env_uv(REAL3 d, global const float* frame, REAL* u_out, REAL* v_out)
{
    REAL3 l = env_to_local(d, frame);
    REAL theta = env_acos(clamp(l.y, -1.0f, 1.0f));
    REAL phi = env_atan2(l.z, l.x);
    REAL u = 0.5f + (phi + frame[9]) / PBRVIZ_TWO_PI;
    *u_out = u - env_floor(u);
    *v_out = theta / PBRVIZ_PI;
}

#if PBRVIZ_WIDTH == 1
float2 env_dir_to_uv(float3 d, global const float* frame)
{
    float u, v;
    env_uv(d, frame, &u, &v);
    return (float2)(u, v);
}

float3 env_uv_to_dir(float u, float v, global const float* frame)
{
    float phi = PBRVIZ_TWO_PI * (u - 0.5f) - frame[9];
    float theta = PBRVIZ_PI * v;
    float st = sin(theta);
    float3 l = (float3)(st * cos(phi), cos(theta), st * sin(phi));
    /* R^T l: R is orthonormal */
    return (float3)(frame[0] * l.x + frame[3] * l.y + frame[6] * l.z,
                    frame[1] * l.x + frame[4] * l.y + frame[7] * l.z,
                    frame[2] * l.x + frame[5] * l.y + frame[8] * l.z);
}
#endif

#if PBRVIZ_WIDTH == 1
#define ENV_TEXEL_STRIDE 3
static PBRVIZ_FN REAL3 env_texel(global const float* env, int width, RINT row, RINT col)
{
    return vload3(row * width + col, env);
}
#else
/* 8 or 16 pixels read a map in its bilinear-cell layout (pbrviz.cl.fused.bilinear_cells):
 * cell (y0 + 1) * W + x0, y0 in [-1, H - 1], holds the 4 texels a bilinear read at
 * (x0, y0) mixes (t00, t01, t10, t11: RGB each, wrap in u and clamp in v applied;
 * 4 floats of padding): one 64-byte load per pixel instead of 12 scalar ones, the same
 * values in the same order as the per-pixel texel reads. */
#define ENV_TEXEL_STRIDE 16
#if PBRVIZ_WIDTH == 16 && PBRVIZ_INLINE_BUILTINS
/* 16 cells, one per pixel -> out[j] = (cell_0[j], ..., cell_15[j]): a 16 x 16 transpose */
static PBRVIZ_FN void env_transpose16(float16 a0, float16 a1, float16 a2, float16 a3, float16 a4, float16 a5,
                                      float16 a6, float16 a7, float16 a8, float16 a9, float16 a10,
                                      float16 a11, float16 a12, float16 a13, float16 a14, float16 a15,
                                      float16* out)
{
    float16 s1_0 = __builtin_shufflevector(a0, a8, 0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23);
    float16 s1_1 = __builtin_shufflevector(a1, a9, 0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23);
    float16 s1_2 = __builtin_shufflevector(a2, a10, 0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23);
    float16 s1_3 = __builtin_shufflevector(a3, a11, 0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23);
    float16 s1_4 = __builtin_shufflevector(a4, a12, 0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23);
    float16 s1_5 = __builtin_shufflevector(a5, a13, 0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23);
    float16 s1_6 = __builtin_shufflevector(a6, a14, 0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23);
    float16 s1_7 = __builtin_shufflevector(a7, a15, 0, 1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 21, 22, 23);
    float16 s1_8 = __builtin_shufflevector(a0, a8, 8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31);
    float16 s1_9 = __builtin_shufflevector(a1, a9, 8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31);
    float16 s1_10 = __builtin_shufflevector(a2, a10, 8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31);
    float16 s1_11 = __builtin_shufflevector(a3, a11, 8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31);
    float16 s1_12 = __builtin_shufflevector(a4, a12, 8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31);
    float16 s1_13 = __builtin_shufflevector(a5, a13, 8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31);
    float16 s1_14 = __builtin_shufflevector(a6, a14, 8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31);
    float16 s1_15 = __builtin_shufflevector(a7, a15, 8, 9, 10, 11, 12, 13, 14, 15, 24, 25, 26, 27, 28, 29, 30, 31);
    float16 s2_0 = __builtin_shufflevector(s1_0, s1_4, 0, 1, 2, 3, 16, 17, 18, 19, 8, 9, 10, 11, 24, 25, 26, 27);
    float16 s2_1 = __builtin_shufflevector(s1_1, s1_5, 0, 1, 2, 3, 16, 17, 18, 19, 8, 9, 10, 11, 24, 25, 26, 27);
    float16 s2_2 = __builtin_shufflevector(s1_2, s1_6, 0, 1, 2, 3, 16, 17, 18, 19, 8, 9, 10, 11, 24, 25, 26, 27);
    float16 s2_3 = __builtin_shufflevector(s1_3, s1_7, 0, 1, 2, 3, 16, 17, 18, 19, 8, 9, 10, 11, 24, 25, 26, 27);
    float16 s2_4 = __builtin_shufflevector(s1_0, s1_4, 4, 5, 6, 7, 20, 21, 22, 23, 12, 13, 14, 15, 28, 29, 30, 31);
    float16 s2_5 = __builtin_shufflevector(s1_1, s1_5, 4, 5, 6, 7, 20, 21, 22, 23, 12, 13, 14, 15, 28, 29, 30, 31);
    float16 s2_6 = __builtin_shufflevector(s1_2, s1_6, 4, 5, 6, 7, 20, 21, 22, 23, 12, 13, 14, 15, 28, 29, 30, 31);
    float16 s2_7 = __builtin_shufflevector(s1_3, s1_7, 4, 5, 6, 7, 20, 21, 22, 23, 12, 13, 14, 15, 28, 29, 30, 31);
    float16 s2_8 = __builtin_shufflevector(s1_8, s1_12, 0, 1, 2, 3, 16, 17, 18, 19, 8, 9, 10, 11, 24, 25, 26, 27);
    float16 s2_9 = __builtin_shufflevector(s1_9, s1_13, 0, 1, 2, 3, 16, 17, 18, 19, 8, 9, 10, 11, 24, 25, 26, 27);
    float16 s2_10 = __builtin_shufflevector(s1_10, s1_14, 0, 1, 2, 3, 16, 17, 18, 19, 8, 9, 10, 11, 24, 25, 26, 27);
    float16 s2_11 = __builtin_shufflevector(s1_11, s1_15, 0, 1, 2, 3, 16, 17, 18, 19, 8, 9, 10, 11, 24, 25, 26, 27);
    float16 s2_12 = __builtin_shufflevector(s1_8, s1_12, 4, 5, 6, 7, 20, 21, 22, 23, 12, 13, 14, 15, 28, 29, 30, 31);
    float16 s2_13 = __builtin_shufflevector(s1_9, s1_13, 4, 5, 6, 7, 20, 21, 22, 23, 12, 13, 14, 15, 28, 29, 30, 31);
    float16 s2_14 = __builtin_shufflevector(s1_10, s1_14, 4, 5, 6, 7, 20, 21, 22, 23, 12, 13, 14, 15, 28, 29, 30, 31);
    float16 s2_15 = __builtin_shufflevector(s1_11, s1_15, 4, 5, 6, 7, 20, 21, 22, 23, 12, 13, 14, 15, 28, 29, 30, 31);
    float16 s3_0 = __builtin_shufflevector(s2_0, s2_2, 0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29);
    float16 s3_1 = __builtin_shufflevector(s2_1, s2_3, 0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29);
    float16 s3_2 = __builtin_shufflevector(s2_0, s2_2, 2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31);
    float16 s3_3 = __builtin_shufflevector(s2_1, s2_3, 2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31);
    float16 s3_4 = __builtin_shufflevector(s2_4, s2_6, 0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29);
    float16 s3_5 = __builtin_shufflevector(s2_5, s2_7, 0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29);
    float16 s3_6 = __builtin_shufflevector(s2_4, s2_6, 2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31);
    float16 s3_7 = __builtin_shufflevector(s2_5, s2_7, 2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31);
    float16 s3_8 = __builtin_shufflevector(s2_8, s2_10, 0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29);
    float16 s3_9 = __builtin_shufflevector(s2_9, s2_11, 0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29);
    float16 s3_10 = __builtin_shufflevector(s2_8, s2_10, 2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31);
    float16 s3_11 = __builtin_shufflevector(s2_9, s2_11, 2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31);
    float16 s3_12 = __builtin_shufflevector(s2_12, s2_14, 0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29);
    float16 s3_13 = __builtin_shufflevector(s2_13, s2_15, 0, 1, 16, 17, 4, 5, 20, 21, 8, 9, 24, 25, 12, 13, 28, 29);
    float16 s3_14 = __builtin_shufflevector(s2_12, s2_14, 2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31);
    float16 s3_15 = __builtin_shufflevector(s2_13, s2_15, 2, 3, 18, 19, 6, 7, 22, 23, 10, 11, 26, 27, 14, 15, 30, 31);
    float16 s4_0 = __builtin_shufflevector(s3_0, s3_1, 0, 16, 2, 18, 4, 20, 6, 22, 8, 24, 10, 26, 12, 28, 14, 30);
    float16 s4_1 = __builtin_shufflevector(s3_0, s3_1, 1, 17, 3, 19, 5, 21, 7, 23, 9, 25, 11, 27, 13, 29, 15, 31);
    float16 s4_2 = __builtin_shufflevector(s3_2, s3_3, 0, 16, 2, 18, 4, 20, 6, 22, 8, 24, 10, 26, 12, 28, 14, 30);
    float16 s4_3 = __builtin_shufflevector(s3_2, s3_3, 1, 17, 3, 19, 5, 21, 7, 23, 9, 25, 11, 27, 13, 29, 15, 31);
    float16 s4_4 = __builtin_shufflevector(s3_4, s3_5, 0, 16, 2, 18, 4, 20, 6, 22, 8, 24, 10, 26, 12, 28, 14, 30);
    float16 s4_5 = __builtin_shufflevector(s3_4, s3_5, 1, 17, 3, 19, 5, 21, 7, 23, 9, 25, 11, 27, 13, 29, 15, 31);
    float16 s4_6 = __builtin_shufflevector(s3_6, s3_7, 0, 16, 2, 18, 4, 20, 6, 22, 8, 24, 10, 26, 12, 28, 14, 30);
    float16 s4_7 = __builtin_shufflevector(s3_6, s3_7, 1, 17, 3, 19, 5, 21, 7, 23, 9, 25, 11, 27, 13, 29, 15, 31);
    float16 s4_8 = __builtin_shufflevector(s3_8, s3_9, 0, 16, 2, 18, 4, 20, 6, 22, 8, 24, 10, 26, 12, 28, 14, 30);
    float16 s4_9 = __builtin_shufflevector(s3_8, s3_9, 1, 17, 3, 19, 5, 21, 7, 23, 9, 25, 11, 27, 13, 29, 15, 31);
    float16 s4_10 = __builtin_shufflevector(s3_10, s3_11, 0, 16, 2, 18, 4, 20, 6, 22, 8, 24, 10, 26, 12, 28, 14, 30);
    float16 s4_11 = __builtin_shufflevector(s3_10, s3_11, 1, 17, 3, 19, 5, 21, 7, 23, 9, 25, 11, 27, 13, 29, 15, 31);
    float16 s4_12 = __builtin_shufflevector(s3_12, s3_13, 0, 16, 2, 18, 4, 20, 6, 22, 8, 24, 10, 26, 12, 28, 14, 30);
    float16 s4_13 = __builtin_shufflevector(s3_12, s3_13, 1, 17, 3, 19, 5, 21, 7, 23, 9, 25, 11, 27, 13, 29, 15, 31);
    float16 s4_14 = __builtin_shufflevector(s3_14, s3_15, 0, 16, 2, 18, 4, 20, 6, 22, 8, 24, 10, 26, 12, 28, 14, 30);
    float16 s4_15 = __builtin_shufflevector(s3_14, s3_15, 1, 17, 3, 19, 5, 21, 7, 23, 9, 25, 11, 27, 13, 29, 15, 31);
    out[0] = s4_0;
    out[1] = s4_1;
    out[2] = s4_2;
    out[3] = s4_3;
    out[4] = s4_4;
    out[5] = s4_5;
    out[6] = s4_6;
    out[7] = s4_7;
    out[8] = s4_8;
    out[9] = s4_9;
    out[10] = s4_10;
    out[11] = s4_11;
    out[12] = s4_12;
    out[13] = s4_13;
    out[14] = s4_14;
    out[15] = s4_15;
}
#endif

static PBRVIZ_FN void env_cell(global const float* env, RINT cell, REAL3* t00, REAL3* t01, REAL3* t10, REAL3* t11)
{
#if PBRVIZ_WIDTH == 16 && PBRVIZ_INLINE_BUILTINS
    float16 o[16];
    env_transpose16(vload16(cell.s0, env), vload16(cell.s1, env), vload16(cell.s2, env), vload16(cell.s3, env),
                    vload16(cell.s4, env), vload16(cell.s5, env), vload16(cell.s6, env), vload16(cell.s7, env),
                    vload16(cell.s8, env), vload16(cell.s9, env), vload16(cell.sa, env), vload16(cell.sb, env),
                    vload16(cell.sc, env), vload16(cell.sd, env), vload16(cell.se, env), vload16(cell.sf, env), o);
    *t00 = r3(o[0], o[1], o[2]); *t01 = r3(o[3], o[4], o[5]);
    *t10 = r3(o[6], o[7], o[8]); *t11 = r3(o[9], o[10], o[11]);
#else
    RINT i = 16 * cell;
    *t00 = r3(ENV_GATHER(env, i, 0), ENV_GATHER(env, i, 1), ENV_GATHER(env, i, 2));
    *t01 = r3(ENV_GATHER(env, i, 3), ENV_GATHER(env, i, 4), ENV_GATHER(env, i, 5));
    *t10 = r3(ENV_GATHER(env, i, 6), ENV_GATHER(env, i, 7), ENV_GATHER(env, i, 8));
    *t11 = r3(ENV_GATHER(env, i, 9), ENV_GATHER(env, i, 10), ENV_GATHER(env, i, 11));
#endif
}
#endif

/* The bilinear texel mix at (u, v): wrapping in u, clamped in v (any width; 8 or 16
 * pixels read the map's cell layout, see env_cell). */
static PBRVIZ_FN REAL3 env_bilinear(global const float* env, int width, int height, REAL u, REAL v)
{
    REAL x = u * (float)width - 0.5f;
    REAL y = v * (float)height - 0.5f;
    REAL x0 = env_floor(x), y0 = env_floor(y);
    REAL fx = x - x0, fy = y - y0;
    /* u in [0, 1] puts x0 in [-1, W - 1]: the wrap is one select each way, not an integer
     * division (16 scalar ones in a 16-wide group); the clamp keeps a NaN direction in the map */
    RINT c0 = ENV_INT(x0);
    c0 = min(max(select(c0, c0 + width, c0 < 0), 0), width - 1);
    RINT yi = ENV_INT(y0);
    REAL3 t00, t01, t10, t11;
#if PBRVIZ_WIDTH == 1
    RINT c1 = select(c0 + 1, (RINT)(0), c0 + 1 >= width);
    RINT r0 = min(max(yi, 0), height - 1);      /* clamp: inline.h has no integer clamp */
    RINT r1 = min(max(yi + 1, 0), height - 1);
    t00 = env_texel(env, width, r0, c0); t01 = env_texel(env, width, r0, c1);
    t10 = env_texel(env, width, r1, c0); t11 = env_texel(env, width, r1, c1);
#else
    env_cell(env, (min(max(yi, -1), height - 1) + 1) * width + c0, &t00, &t01, &t10, &t11);
#endif
    REAL3 top = r3_add(r3_scale(t00, 1.0f - fx), r3_scale(t01, fx));
    REAL3 bot = r3_add(r3_scale(t10, 1.0f - fx), r3_scale(t11, fx));
    return r3_add(r3_scale(top, 1.0f - fy), r3_scale(bot, fy));
}

PBRVIZ_FN REAL3 env_lookup(global const float* env, int width, int height, global const float* frame, REAL3 d)
{
    REAL u, v;
    env_uv(d, frame, &u, &v);
    return env_bilinear(env, width, height, u, v);
}

#endif
