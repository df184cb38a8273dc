/* bench.cl -- micro-kernels for `pbrviz bench` (launch wrappers only, no terms).
 *
 * peak_fma: the machine's float32 peak, measured as PoCL reaches it: explicit
 * floatW vectors (PEAK_WIDTH, the device's native width), 8 independent multiply-add chains (a*b + c, since the fma()
 * built-in is far slower on PoCL), ITERS iterations each.
 */
#include "common.h"

#ifndef ITERS
#define ITERS 4096
#endif
#ifndef PEAK_WIDTH
#define PEAK_WIDTH 8
#endif
#define CAT(a, b) CAT_(a, b)
#define CAT_(a, b) a##b
#define VF CAT(float, PEAK_WIDTH)

__kernel void peak_fma(global float* out)
{
    int i = get_global_id(0);
    VF b = (VF)(0.9999f), c = (VF)(1.0e-4f);
    VF x0 = (VF)(i * 1e-9f), x1 = x0 + 1.0f, x2 = x0 + 2.0f, x3 = x0 + 3.0f;
    VF x4 = x0 + 4.0f, x5 = x0 + 5.0f, x6 = x0 + 6.0f, x7 = x0 + 7.0f;
    for (int k = 0; k < ITERS; ++k) {
        x0 = x0 * b + c; x1 = x1 * b + c; x2 = x2 * b + c; x3 = x3 * b + c;
        x4 = x4 * b + c; x5 = x5 * b + c; x6 = x6 * b + c; x7 = x7 * b + c;
    }
    VF s = ((x0 + x1) + (x2 + x3)) + ((x4 + x5) + (x6 + x7));
    out[i] = s.s0 + s.s7;
}

/* x^5 through the pow() built-in, to time against pow5()'s multiplications. */
__kernel void pow5_builtin(global const float* x, global float* out)
{
    int i = get_global_id(0);
    out[i] = pow(x[i], 5.0f);
}

__kernel void pow5_mul(global const float* x, global float* out)
{
    int i = get_global_id(0);
    out[i] = pow5(x[i]);
}

/* stream: dst = src * s over n float16 (64 B per work-item read, 64 written):
 * the memory bandwidth the roofline of `pbrviz bench` is drawn against. */
__kernel void stream_scale(global const float* src, global float* dst, float s)
{
    int i = get_global_id(0);
    vstore16(vload16(i, src) * s, i, dst);   /* host arrays: 16-byte aligned, not 64 */
}
