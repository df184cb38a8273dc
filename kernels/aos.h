/* aos.h -- 8 pixels of an interleaved (x y z per pixel) float array as three
 * float8, with compile-time shuffles: shade_wide.cl's G-buffer loads and
 * tiles.cl's tile boxes. Static functions only. */
#ifndef PBRVIZ_AOS_H
#define PBRVIZ_AOS_H

/* shuffle2 with a constant mask: a compile-time shuffle where the built-in
 * would be an out-of-line call (PoCL, inline.h); the same lanes either way */
#if PBRVIZ_INLINE_BUILTINS
#define SHUF_F8(a, b, ...) __builtin_shufflevector(a, b, __VA_ARGS__)
#define SHUF_U8(a, b, ...) __builtin_shufflevector(a, b, __VA_ARGS__)
#else
#define SHUF_F8(a, b, ...) shuffle2(a, b, (uint8)(__VA_ARGS__))
#define SHUF_U8(a, b, ...) shuffle2(a, b, (uchar8)(__VA_ARGS__))
#endif

/* 8 float3 (24 floats at p + 24 i) -> (x, y, z) as three float8 */
static PBRVIZ_FN void load_aos8(global const float* p, int i, float8* ox, float8* oy, float8* oz)
{
    p += 24 * i;
    float8 a = vload8(0, p), b = vload8(1, p), c = vload8(2, p);
    float8 x = SHUF_F8(a, b, 0, 3, 6, 9, 12, 15, 0, 0);
    float8 y = SHUF_F8(a, b, 1, 4, 7, 10, 13, 0, 0, 0);
    float8 z = SHUF_F8(a, b, 2, 5, 8, 11, 14, 0, 0, 0);
    x = SHUF_F8(x, c, 0, 1, 2, 3, 4, 5, 10, 13);
    y = SHUF_F8(y, c, 0, 1, 2, 3, 4, 8, 11, 14);
    z = SHUF_F8(z, c, 0, 1, 2, 3, 4, 9, 12, 15);
    *ox = x; *oy = y; *oz = z;
}

#endif
