/* light.cl -- how much light arrives: falloff, windowing, spot cones.
 *
 * Radiometry (docs/design/conventions.md): a point light of intensity I, colour c
 * gives irradiance I c cos(theta) / d^2; directional lights I c cos(theta).
 * No pi on lights (as the seed and VTK).
 */
#ifndef PBRVIZ_LIGHT_CL
#define PBRVIZ_LIGHT_CL
#include "common.h"

#define LIGHT_STRIDE 16
#define LIGHT_TYPE 0
#define LIGHT_POS 1
#define LIGHT_DIR 4
#define LIGHT_RADIANCE 7
#define LIGHT_RADIUS 10
#define LIGHT_COS_CUTOFF 11
#define LIGHT_EXPONENT 12
#define LIGHT_POINT 0
#define LIGHT_DIRECTIONAL 1
#define LIGHT_SPOT 2

/* Smooth range window (Karis 2013): (1 - (d/r)^4)^2 clamped to [0, 1];
 * radius <= 0 means no window. */
PBRVIZ_FN REAL window_falloff(REAL dist2, REAL radius)
{
    REAL x = dist2 / sq(radius);                     /* (d/r)^2 */
    REAL w = clamp(1.0f - x * x, 0.0f, 1.0f);
    return where(radius <= 0.0f, 1.0f, w * w);
}

/* Inverse-square falloff with the optional window; d^2 is floored so a
 * light on the surface stays finite (constants.POINT_LIGHT_MIN_DIST2). */
PBRVIZ_FN REAL point_falloff(REAL dist2, REAL radius)
{
    return window_falloff(dist2, radius) / fmax(dist2, PBRVIZ_POINT_LIGHT_MIN_DIST2);
}

/* VTK's spot cone: a hard edge at the cutoff, cos(angle)^exponent inside. */
PBRVIZ_FN REAL spot_factor(REAL cos_axis, REAL cos_cutoff, REAL exponent)
{
    return where(cos_axis >= cos_cutoff, pow(fmax(cos_axis, 0.0f), exponent), 0.0f);
}

#endif
