/* fresnel.cl -- Fresnel reflectance F.
 *
 * cos_i is the cosine between the incident direction and the microfacet
 * normal (h.v = h.l). References: Schlick 1994; pbrt-v4 FrDielectric;
 * pbrt-v3 FrConductor, rewritten here without its two cancellations.
 */
#ifndef PBRVIZ_FRESNEL_CL
#define PBRVIZ_FRESNEL_CL
#include "common.h"

/* Schlick: f0 + (f90 - f0) (1 - cos)^5, cos clamped to [0, 1] as the seed does. */
float3 F_schlick(float cos_i, float3 f0, float3 f90)
{
    float m = 1.0f - clamp(cos_i, 0.0f, 1.0f);
    return f0 + (f90 - f0) * pow5(m);
}

/* Exact unpolarised Fresnel reflectance of a dielectric interface with
 * relative index eta (transmitted / incident side), pbrt-v4 FrDielectric. */
float F_dielectric(float cos_i, float eta)
{
    float c = clamp(cos_i, -1.0f, 1.0f);
    if (c < 0.0f) { eta = 1.0f / eta; c = -c; }   /* arriving from inside: flip the interface */
    float sin2_t = sin2_from_cos(c) / sq(eta);
    if (sin2_t >= 1.0f) return 1.0f;               /* total internal reflection */
    float cos_t = sqrt(fmax(1.0f - sin2_t, 0.0f)); /* >= 0 already; fmax absorbs rounding */
    float r_par = (eta * c - cos_t) / (eta * c + cos_t);
    float r_perp = (c - eta * cos_t) / (c + eta * cos_t);
    return 0.5f * (sq(r_par) + sq(r_perp));
}

/* One channel of the exact conductor Fresnel (complex index eta + i k).
 * With a^2 + b^2 = |(eta + ik)^2 - sin^2| and a^2 - b^2 = eta^2 - k^2 - sin^2,
 * Rs = ((a - c)^2 + b^2) / ((a + c)^2 + b^2) and
 * Rp = Rs ((a c - s^2)^2 + b^2 c^2) / ((a c + s^2)^2 + b^2 c^2):
 * pbrt-v3's t1 - t2 and t3 - t4 written as sums of squares, and a^2 / b^2
 * taken from whichever of A +- t0 does not cancel ((A - t0)(A + t0) = 4 eta^2 k^2). */
static float fr_conductor1(float c, float eta, float k)
{
    float s2 = sin2_from_cos(c);
    float t0 = sq(eta) - sq(k) - s2;
    float A = hypot(t0, 2.0f * eta * k);
    float a2, b2;
    if (t0 >= 0.0f) { a2 = 0.5f * (A + t0); b2 = (A + t0 > 0.0f) ? 2.0f * sq(eta * k) / (A + t0) : 0.0f; }
    else            { b2 = 0.5f * (A - t0); a2 = 2.0f * sq(eta * k) / (A - t0); }
    float a = sqrt(a2);
    float rs = (sq(a - c) + b2) / fmax(sq(a + c) + b2, FLT_MIN);  /* eta = k = 0, c = 0 only */
    float p = a * c, q = b2 * sq(c);
    float rp_rs = (sq(p - s2) + q) / fmax(sq(p + s2) + q, FLT_MIN);
    return 0.5f * (rs + rs * rp_rs);
}

/* Exact conductor Fresnel per RGB channel, complex index eta + i k. */
float3 F_conductor(float cos_i, float3 eta, float3 k)
{
    float c = clamp(cos_i, 0.0f, 1.0f);       /* reflection from outside only */
    return (float3)(fr_conductor1(c, eta.x, k.x), fr_conductor1(c, eta.y, k.y),
                    fr_conductor1(c, eta.z, k.z));
}

#endif
