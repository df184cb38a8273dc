/* display.cl -- linear radiance to displayed values: tone map, then encode.
 * The kernel that uses them picks one of each with -DTONEMAP / -DENCODING. */
#ifndef PBRVIZ_DISPLAY_CL
#define PBRVIZ_DISPLAY_CL
#include "common.h"

#define TONEMAP_NONE 0
#define TONEMAP_REINHARD 1
#define TONEMAP_ACES 2
#define ENCODING_SRGB 0
#define ENCODING_GAMMA 1

/* The seed's Reinhard operator c / (1 + c). */
float3 tonemap_reinhard(float3 c)
{
    return c / (1.0f + c);
}

/* Narkowicz 2015's fit of the ACES filmic curve, clamped to [0, 1]. */
float3 tonemap_aces(float3 c)
{
    float3 x = fmax(c, 0.0f);
    return clamp((x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f), 0.0f, 1.0f);
}

/* The sRGB transfer function (IEC 61966-2-1) on values clamped to [0, 1]. */
float3 encode_srgb(float3 c)
{
    float3 x = clamp(c, 0.0f, 1.0f);
    float3 lo = 12.92f * x;
    float3 hi = 1.055f * pow(x, (float3)(1.0f / 2.4f)) - 0.055f;
    return select(hi, lo, isless(x, (float3)(0.0031308f)));
}

/* Pure gamma c^(1/gamma) (the seed and VTK use gamma = 2.2), clamped to [0, 1].
 * Takes 1/gamma, rounded once on the host, as GLSL folds the constant 1.0/2.2. */
float3 encode_gamma(float3 c, float inv_gamma)
{
    return pow(clamp(c, 0.0f, 1.0f), (float3)(inv_gamma));
}

/* Round to the nearest 8-bit level, as an OpenGL unorm8 framebuffer stores it. */
static inline uchar3 quantize8(float3 c)
{
    return convert_uchar3_sat_rte(clamp(c, 0.0f, 1.0f) * 255.0f);
}

#endif
