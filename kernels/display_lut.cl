/* display_lut.cl -- what pbrviz.cl.display_lut makes the display tables of
 * (display_lut.h), and what the tests compare them with: encode_u8 and
 * encode_u8_lut over arrays, and encode_u8's 255 thresholds. W values per
 * work-item, built with the frame's PBRVIZ_WIDTH and ENCODING. */
#include "display.cl"
#include "display_lut.h"

#if PBRVIZ_WIDTH == 8
#define DL_LOAD(i, p) vload8(i, p)
#define DL_STORE_U8(v, i, p) vstore8(v, i, p)
#define DL_STORE_F(v, i, p) vstore8(v, i, p)
#define DL_CONVERT_INT(x) convert_int8(x)
#define DL_LANES ((int8)(0, 1, 2, 3, 4, 5, 6, 7))
#else
#define DL_LOAD(i, p) vload16(i, p)
#define DL_STORE_U8(v, i, p) vstore16(v, i, p)
#define DL_STORE_F(v, i, p) vstore16(v, i, p)
#define DL_CONVERT_INT(x) convert_int16(x)
#define DL_LANES ((int16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15))
#endif

/* encode_u8 of x (n_groups * W values): the bytes the tables stand for */
__kernel void encode_u8_kernel(global const float* x, int n_groups, float inv_gamma, global uchar* out)
{
    int i = get_global_id(0);
    if (i >= n_groups) return;
    DL_STORE_U8(encode_u8(DL_LOAD(i, x), (REAL)(inv_gamma)), i, out);
}

/* encode_u8_lut of x: what the frame and shading kernels write */
__kernel void encode_u8_lut_kernel(global const float* x, int n_groups, float inv_gamma, global const uint* lut,
                                   global uchar* out)
{
    int i = get_global_id(0);
    if (i >= n_groups) return;
    DL_STORE_U8(encode_u8_lut(DL_LOAD(i, x), (REAL)(inv_gamma), lut), i, out);
}

/* t_out[k - 1], k = 1..255: float bits in [0, 1] where encode_u8 first reaches k,
 * by bisection (31 halvings of [0, bits of 1.0]; encode_u8(1) = 255). Where
 * encode_u8 is not monotone the host looks around each one (display_lut.py). */
__kernel void encode_u8_thresholds_kernel(float inv_gamma, int n_groups, global uint* t_out)
{
    int i = get_global_id(0);
    if (i >= n_groups) return;
    RINT k = (RINT)(i * PBRVIZ_WIDTH + 1) + DL_LANES;
    RINT lo = (RINT)(0), hi = (RINT)(0x3f800000);
    for (int step = 0; step < 31; step++) {
        RINT mid = (lo + hi) >> 1;
        RINT big = DL_CONVERT_INT(encode_u8(LUT_AS_REAL(mid), (REAL)(inv_gamma))) >= k;
        hi = select(hi, mid, big);
        lo = select(mid + 1, lo, big);
    }
    DL_STORE_F(LUT_AS_REAL(lo), i, (global float*)t_out);   /* the bits as they are */
}
