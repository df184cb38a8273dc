/* geometry.cl -- masking-shadowing G and visibility V = G / (4 NoL NoV).
 *
 * cos arguments are n.l / n.v; alpha is the GGX width the model passes for
 * its G (alpha = r^2 for smith*, r for VTK, k for Schlick-GGX).
 * References: Walter et al. 2007 eq. 34 (G1 exact); Heitz 2014
 * "Understanding the Masking-Shadowing Function" (Lambda, height-correlated);
 * Hammon 2017 (fast approximation); Karis 2013 / LearnOpenGL (Schlick-GGX).
 */
#ifndef PBRVIZ_GEOMETRY_CL
#define PBRVIZ_GEOMETRY_CL
#include "common.h"

/* Smith G1 for GGX, exact: 2 / (1 + sqrt(1 + a^2 tan^2))
 * = 2 cos / (cos + sqrt(a^2 + (1 - a^2) cos^2)) -- no tan, no cancellation. */
PBRVIZ_FN REAL G1_smith_ggx(REAL cos_t, REAL alpha)
{
    REAL a2 = sq(alpha);
    REAL g = 2.0f * cos_t / (cos_t + sqrt(a2 + (1.0f - a2) * sq(cos_t)));
    return where(cos_t > 0.0f, g, 0.0f);      /* below the horizon: fully masked */
}

/* Smith Lambda for GGX: (sqrt(1 + x) - 1) / 2 with x = a^2 tan^2, written as
 * x / (2 (1 + sqrt(1 + x))) so small x keeps its precision. */
PBRVIZ_FN REAL Lambda_ggx(REAL cos_t, REAL alpha)
{
    REAL x = sq(alpha) * sin2_from_cos(cos_t) / sq(cos_t);
    REAL l = x / (2.0f * (1.0f + sqrt(1.0f + x)));
    return where(cos_t > 0.0f, l, INFINITY);  /* below the horizon: G = 1/(1 + Lambda) = 0 */
}

/* Separable Smith: G1(l) G1(v) (pbrt-v3, Mitsuba 3). */
PBRVIZ_FN REAL G_smith_separable(REAL NoL, REAL NoV, REAL alpha)
{
    return G1_smith_ggx(NoL, alpha) * G1_smith_ggx(NoV, alpha);
}

/* Height-correlated Smith: 1 / (1 + Lambda(l) + Lambda(v)) (Heitz 2014 eq. 99). */
PBRVIZ_FN REAL G_smith_correlated(REAL NoL, REAL NoV, REAL alpha)
{
    REAL g = 1.0f / (1.0f + Lambda_ggx(NoL, alpha) + Lambda_ggx(NoV, alpha));
    return where((NoL > 0.0f) & (NoV > 0.0f), g, 0.0f);  /* below the horizon */
}

/* Separable Smith as a visibility: G1(l)/(2 NoL) * G1(v)/(2 NoV), with the
 * cosines cancelled analytically so grazing angles never divide 0 by 0. */
PBRVIZ_FN REAL V_smith_separable(REAL NoL, REAL NoV, REAL alpha)
{
    REAL a2 = sq(alpha);
    REAL gl = NoL + sqrt(a2 + (1.0f - a2) * sq(NoL));
    REAL gv = NoV + sqrt(a2 + (1.0f - a2) * sq(NoV));
    return where((NoL > 0.0f) & (NoV > 0.0f), 1.0f / (gl * gv), 0.0f);  /* below the horizon */
}

/* Height-correlated Smith as a visibility (Filament's V_SmithGGXCorrelated):
 * 0.5 / (NoL sqrt(NoV^2 (1 - a^2) + a^2) + NoV sqrt(NoL^2 (1 - a^2) + a^2)). */
PBRVIZ_FN REAL V_smith_correlated(REAL NoL, REAL NoV, REAL alpha)
{
    REAL a2 = sq(alpha);
    REAL gv = NoL * sqrt(sq(NoV) * (1.0f - a2) + a2);
    REAL gl = NoV * sqrt(sq(NoL) * (1.0f - a2) + a2);
    REAL v = 0.5f / fmax(gv + gl, FLT_MIN);   /* both cosines denormal: keep V finite */
    return where((NoL > 0.0f) & (NoV > 0.0f), v, 0.0f);  /* below the horizon */
}

/* Hammon 2017's fast approximation 0.5 / mix(2 NoL NoV, NoL + NoV, a):
 * always at or below V_smith_correlated (up to 27 % at alpha = 0.05). */
PBRVIZ_FN REAL V_smith_correlated_fast(REAL NoL, REAL NoV, REAL alpha)
{
    REAL m = 2.0f * NoL * NoV * (1.0f - alpha) + (NoL + NoV) * alpha;
    REAL v = 0.5f / fmax(m, FLT_MIN);         /* both cosines denormal: keep V finite */
    return where((NoL > 0.0f) & (NoV > 0.0f), v, 0.0f);  /* below the horizon */
}

/* Schlick-GGX G1 = cos / (cos (1 - k) + k), the seed's GeometrySchlickGGX. */
PBRVIZ_FN REAL G1_schlick_ggx(REAL cos_t, REAL k)
{
    REAL c = fmax(cos_t, 0.0f);              /* the seed's max(dot(N, V), 0) */
    return c / (c * (1.0f - k) + k);
}

/* The seed's GeometrySmith: G1(l) G1(v) with Schlick-GGX. */
PBRVIZ_FN REAL G_schlick_ggx(REAL NoL, REAL NoV, REAL k)
{
    return G1_schlick_ggx(NoL, k) * G1_schlick_ggx(NoV, k);
}

/* k for analytic (direct) lights in the seed: (r + 1)^2 / 8 (Karis 2013). */
PBRVIZ_FN REAL k_schlick_direct(REAL roughness)
{
    return sq(roughness + 1.0f) / 8.0f;
}

/* k for image-based lighting in the seed: alpha / 2. */
PBRVIZ_FN REAL k_schlick_ibl(REAL alpha)
{
    return alpha / 2.0f;
}

/* VTK's visibility (vtkPBRFunctions): height-correlated Smith evaluated with
 * the perceptual roughness r where alpha = r^2 belongs, on cosines clamped to
 * [1e-5, 1] as VTK clamps them. The alpha mismatch with VTK's D is real. */
PBRVIZ_FN REAL V_vtk(REAL NoL, REAL NoV, REAL roughness)
{
    REAL l = clamp(NoL, PBRVIZ_VTK_DOT_MIN, 1.0f);
    REAL v = clamp(NoV, PBRVIZ_VTK_DOT_MIN, 1.0f);
    REAL r2 = sq(roughness);
    REAL gv = l * sqrt(sq(v) * (1.0f - r2) + r2);
    REAL gl = v * sqrt(sq(l) * (1.0f - r2) + r2);
    return 0.5f / (gv + gl);
}

#endif
