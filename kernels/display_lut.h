/* display_lut.h -- the displayed 8-bit value of a tone-mapped channel, looked up.
 *
 * encode_u8(x) = quantize8(encode(x)) of x = clamp(c, 0, 1) (display.cl's
 * encode, the per-channel part of display_color) steps up by one at 255
 * thresholds. pbrviz.cl.display_lut finds them on this device with
 * display_lut.cl, which runs this file's encode_u8: the table is of the
 * device's own log2/exp2, so the looked-up bytes are encode_u8's bytes.
 * A bucket is the float bits of x shifted right by 15 (exponent and top 8
 * mantissa bits, 0.4 % wide at most); it holds at most one threshold (the
 * host checks, else no table: DISPLAY_LUT=0) and its word is
 * byte-at-its-start << 16 | the threshold's offset in ulps (0x8000: none).
 * One gather per channel replaces PoCL's out-of-line log2 + exp2, a quarter of
 * a spheres frame's kernel time (measured: 12-14 -> 8.5-9.7 ms with the
 * encode removed).
 * Where encode_u8 is not monotone next to a threshold (its log2/exp2 are
 * not correctly rounded: sRGB has one such float of 2^32 here), the host
 * records the widest such band in ulps and values inside one go through
 * encode_u8 itself. Every float gives encode_u8's byte: checked over all 2^32
 * by `pbrviz stress`, around every threshold in the tests.
 *
 * Table, uint: [0] first bucket, [1] n buckets, [2] band (ulps, 0 when the
 * encode is monotone), [3] unused, then n + 1 bucket words; the last is a
 * sentinel (byte 0, no threshold) for what is above 1: a NaN clamp() let pass.
 */
#ifndef PBRVIZ_DISPLAY_LUT_H
#define PBRVIZ_DISPLAY_LUT_H
#if PBRVIZ_WIDTH == 1
#error "display_lut.h is for the wide kernels (PBRVIZ_WIDTH 8 or 16)"
#endif
#ifndef ENCODING
#error "display_lut.h needs -D ENCODING (pbrviz.render.shading.display_defines)"
#endif

#if PBRVIZ_WIDTH == 8
#define LUT_AS_INT(x) as_int8(x)
#define LUT_CONVERT_U8(x) convert_uchar8(x)
#define LUT_GATHER(t, r) ((uint8)(t[r.s0], t[r.s1], t[r.s2], t[r.s3], t[r.s4], t[r.s5], t[r.s6], t[r.s7]))
typedef uint8 LUT_UINTW;
#define AS_LUT_UINTW(x) as_uint8(x)
#define LUT_AS_REAL(x) as_float8(x)
#else
#define LUT_AS_INT(x) as_int16(x)
#define LUT_CONVERT_U8(x) convert_uchar16(x)
#define LUT_GATHER(t, r) ((uint16)(t[r.s0], t[r.s1], t[r.s2], t[r.s3], t[r.s4], t[r.s5], t[r.s6], t[r.s7], \
                                   t[r.s8], t[r.s9], t[r.sa], t[r.sb], t[r.sc], t[r.sd], t[r.se], t[r.sf]))
typedef uint16 LUT_UINTW;
#define AS_LUT_UINTW(x) as_uint16(x)
#define LUT_AS_REAL(x) as_float16(x)
#endif

/* one channel of display.cl's encode_srgb / encode_gamma, as display_color runs them */
static inline PBRVIZ_FN REAL encode1(REAL x, REAL inv_gamma)
{
#if ENCODING == ENCODING_SRGB
    return srgb1(x);
#else
    return gamma1(x, inv_gamma);
#endif
}

/* the displayed byte of one tone-mapped channel, computed */
static inline PBRVIZ_FN UCHARW encode_u8(REAL x, REAL inv_gamma) { return quantize8(encode1(x, inv_gamma)); }

/* the same byte, looked up in a table made of encode_u8 (see the top of the file) */
static inline PBRVIZ_FN UCHARW encode_u8_lut(REAL c, REAL inv_gamma, global const uint* lut)
{
    REAL x = clamp(c, 0.0f, 1.0f);
    int base = (int)lut[0], n = (int)lut[1], band = (int)lut[2];
    RINT xi = max(LUT_AS_INT(x), (RINT)(0));                  /* -0 (and a negative NaN): bucket 0, byte 0 */
    RINT j = min(max((xi >> 15) - base, (RINT)(0)), (RINT)(n));  /* below the first bucket: byte 0 there */
    global const uint* words = lut + 4;
    RINT w = LUT_AS_INT(LUT_GATHER(words, j));
    RINT rel = min(xi - ((j + base) << 15), (RINT)(0x7fff));   /* ulps into the bucket; above 1: the sentinel */
    RINT off = w & 0xffff;
    UCHARW b = LUT_CONVERT_U8((w >> 16) - (rel >= off));    /* a true comparison is -1 */
    if (band > 0) {                                         /* a uniform branch: the table's own */
        RINT amb = AS_LUT_UINTW(rel - off) < (LUT_UINTW)((uint)band);   /* 0 <= rel - off < band */
        if (any(amb)) b = select(b, encode_u8(c, inv_gamma), mask_u8(amb));
    }
    return b;
}
#endif
