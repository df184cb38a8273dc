/* ndf.cl -- microfacet normal distribution functions D(h).
 *
 * Conventions (docs/design/conventions.md): z-up shading frame, cos_h = n.h,
 * sin2_h = |n x h|^2 (= 1 - cos_h^2 computed without cancellation), alpha is
 * the GGX/Beckmann width (alpha = roughness^2 for every preset).
 * References: Walter et al. 2007 "Microfacet Models for Refraction through
 * Rough Surfaces" (eq. 33 GGX, eq. 25 Beckmann); pbrt-v4 util/scattering.h.
 */
#ifndef PBRVIZ_NDF_CL
#define PBRVIZ_NDF_CL
#include "common.h"

/* GGX (Trowbridge-Reitz), cancellation-free:
 * D = a^2 / (pi (cos^2 a^2 + sin^2)^2)  -- the textbook cos^2 (a^2 - 1) + 1
 * rewritten with 1 - cos^2 = |n x h|^2, so the peak keeps full precision. */
PBRVIZ_FN REAL D_ggx(REAL cos_h, REAL sin2_h, REAL alpha)
{
    REAL a2 = sq(fmax(alpha, PBRVIZ_ALPHA_MIN)); /* roughness 0 is a delta: keep a finite, sharp peak */
    REAL d = sq(cos_h) * a2 + sin2_h;
    return where(cos_h > 0.0f, a2 / (PBRVIZ_PI * d * d), 0.0f); /* chi+(n.h): back-facing microfacets have no area */
}

/* GGX as the seed (LearnOpenGL) writes it: a^2 / (pi (cos^2 (a^2 - 1) + 1)^2).
 * Kept as a named variant for the stability work: in float32 the denominator
 * cancels near the peak (~3 % off at alpha = 0.002) and is exactly 0 at the
 * peak once a^2 < 2^-24 (a^2 - 1 rounds to -1), giving Inf. Not guarded on purpose. */
PBRVIZ_FN REAL D_ggx_textbook(REAL cos_h, REAL alpha)
{
    REAL a2 = sq(fmax(alpha, PBRVIZ_ALPHA_MIN));
    REAL d = sq(cos_h) * (a2 - 1.0f) + 1.0f;
    return where(cos_h > 0.0f, a2 / (PBRVIZ_PI * d * d), 0.0f); /* chi+(n.h) */
}

/* GGX in VTK's own float32 operation order (VTK 9.7.2 vtkPBRFunctions D_GGX):
 * d = (cos a^2 - cos) cos + 1, D = a^2 / max(pi d^2, 1e-8). Mathematically the
 * textbook form; it cancels near the peak like it, but with VTK's roundings,
 * so pbrviz can reproduce VTK's bytes (model variant "vtk-bytes"). Not for accuracy. */
PBRVIZ_FN REAL D_ggx_vtk(REAL cos_h, REAL alpha)
{
    REAL a2 = sq(fmax(alpha, PBRVIZ_ALPHA_MIN));
    REAL d = (cos_h * a2 - cos_h) * cos_h + 1.0f;
    /* chi+(n.h); VTK's n.h is clamped to >= 1e-5 anyway */
    return where(cos_h > 0.0f, a2 / fmax(PBRVIZ_PI * d * d, PBRVIZ_VTK_D_DENOM_MIN), 0.0f);
}

/* The seed's DistributionGGX with its guard nom / max(denom, 0.001): the
 * guard caps the peak at a^2/0.001, wrong whenever pi a^4 < 0.001 (r < 0.37). */
PBRVIZ_FN REAL D_ggx_seed(REAL cos_h, REAL alpha)
{
    REAL c = fmax(cos_h, 0.0f);               /* the seed's max(dot(N, H), 0) */
    REAL a2 = sq(fmax(alpha, PBRVIZ_ALPHA_MIN));
    REAL d = sq(c) * (a2 - 1.0f) + 1.0f;
    return a2 / fmax(PBRVIZ_PI * d * d, PBRVIZ_SEED_D_DENOM_MIN);
}

/* Beckmann: exp(-tan^2 / a^2) / (pi a^2 cos^4). */
PBRVIZ_FN REAL D_beckmann(REAL cos_h, REAL sin2_h, REAL alpha)
{
    REAL a2 = sq(fmax(alpha, PBRVIZ_ALPHA_MIN));
    REAL c2 = sq(cos_h);
    REAL e = exp(-sin2_h / (c2 * a2));
    /* chi+(n.h); e == 0: the tail underflowed (also avoids 0/0 when cos^4 underflows) */
    return where((cos_h > 0.0f) & (e > 0.0f), e / (PBRVIZ_PI * a2 * c2 * c2), 0.0f);
}

#endif
