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
PBRVIZ_FN REAL3 tonemap_reinhard(REAL3 c)
{
    return r3_div(c, r3_add(c, r3_splat(1.0f)));
}

static inline PBRVIZ_FN REAL aces1(REAL c)
{
    REAL x = fmax(c, 0.0f);
    return clamp((x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f), 0.0f, 1.0f);
}

/* Narkowicz 2015's fit of the ACES filmic curve, clamped to [0, 1]. */
PBRVIZ_FN REAL3 tonemap_aces(REAL3 c)
{
    return r3(aces1(c.x), aces1(c.y), aces1(c.z));
}

/* x^p for x in [0, 1], p > 0, as exp2(p log2 x): PoCL's pow() handles every
 * sign and special case and was ~2x slower for the whole 8-wide frame
 * (measured); log2(0) = -inf gives exp2(-inf) = 0 exactly. */
static inline PBRVIZ_FN REAL pow01(REAL x, REAL p) { return exp2(p * log2(x)); }

static inline PBRVIZ_FN REAL srgb1(REAL c)
{
    REAL x = clamp(c, 0.0f, 1.0f);
    return where(x < 0.0031308f, 12.92f * x, 1.055f * pow01(x, (REAL)(1.0f / 2.4f)) - 0.055f);
}

/* The sRGB transfer function (IEC 61966-2-1) on values clamped to [0, 1]. */
PBRVIZ_FN REAL3 encode_srgb(REAL3 c)
{
    return r3(srgb1(c.x), srgb1(c.y), srgb1(c.z));
}

static inline PBRVIZ_FN REAL gamma1(REAL c, REAL inv_gamma) { return pow01(clamp(c, 0.0f, 1.0f), inv_gamma); }

/* Pure gamma c^(1/gamma) (the seed and VTK use gamma = 2.2), clamped to [0, 1].
 * Takes 1/gamma, rounded once on the host, as GLSL folds the constant 1.0/2.2. */
PBRVIZ_FN REAL3 encode_gamma(REAL3 c, REAL inv_gamma)
{
    return r3(gamma1(c.x, inv_gamma), gamma1(c.y, inv_gamma), gamma1(c.z, inv_gamma));
}

#if PBRVIZ_WIDTH == 1
/* Round to the nearest 8-bit level, as an OpenGL unorm8 framebuffer stores it. */
static inline PBRVIZ_FN uchar3 quantize8(float3 c)
{
    return convert_uchar3_sat_rte(clamp(c, 0.0f, 1.0f) * 255.0f);
}
#elif PBRVIZ_WIDTH == 8
static inline PBRVIZ_FN uchar8 quantize8(float8 c)
{
    return convert_uchar8_sat_rte(clamp(c, 0.0f, 1.0f) * 255.0f);
}
#else
static inline PBRVIZ_FN uchar16 quantize8(float16 c)
{
    return convert_uchar16_sat_rte(clamp(c, 0.0f, 1.0f) * 255.0f);
}
#endif

#endif
