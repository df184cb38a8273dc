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
PBRVIZ_FN REAL3 F_schlick(REAL cos_i, REAL3 f0, REAL3 f90)
{
    REAL m = 1.0f - clamp(cos_i, 0.0f, 1.0f);
    return r3_add(f0, r3_scale(r3_sub(f90, f0), pow5(m)));
}

/* Exact unpolarised Fresnel reflectance of a dielectric interface with
 * relative index eta (transmitted / incident side), pbrt-v4 FrDielectric. */
PBRVIZ_FN REAL F_dielectric(REAL cos_i, REAL eta)
{
    REAL c = clamp(cos_i, -1.0f, 1.0f);
    eta = where(c < 0.0f, 1.0f / eta, eta);        /* arriving from inside: flip the interface */
    c = fabs(c);
    REAL sin2_t = sin2_from_cos(c) / sq(eta);
    REAL cos_t = sqrt(fmax(1.0f - sin2_t, 0.0f));  /* fmax absorbs rounding (and TIR, answered below) */
    REAL r_par = (eta * c - cos_t) / (eta * c + cos_t);
    REAL r_perp = (c - eta * cos_t) / (c + eta * cos_t);
    return where(sin2_t >= 1.0f, 1.0f, 0.5f * (sq(r_par) + sq(r_perp)));  /* total internal reflection */
}

/* One channel of the exact conductor Fresnel (complex index eta + i k).
 * With a^2 + b^2 = |(eta + ik)^2 - sin^2| and a^2 - b^2 = eta^2 - k^2 - sin^2,
 * Rs = ((a - c)^2 + b^2) / ((a + c)^2 + b^2) and
 * Rp = Rs ((a c - s^2)^2 + b^2 c^2) / ((a c + s^2)^2 + b^2 c^2):
 * pbrt-v3's t1 - t2 and t3 - t4 written as sums of squares, and a^2 / b^2
 * taken from whichever of A +- t0 does not cancel ((A - t0)(A + t0) = 4 eta^2 k^2). */
static PBRVIZ_FN REAL fr_conductor1(REAL c, REAL eta, REAL k)
{
    REAL s2 = sin2_from_cos(c);
    REAL t0 = sq(eta) - sq(k) - s2;
    REAL A = hypot(t0, 2.0f * eta * k);
    REAL ek2 = 2.0f * sq(eta * k);
    RINT pos = t0 >= 0.0f;
    REAL a2 = where(pos, 0.5f * (A + t0), ek2 / (A - t0));
    REAL b2 = where(pos, where(A + t0 > 0.0f, ek2 / (A + t0), 0.0f), 0.5f * (A - t0));
    REAL a = sqrt(a2);
    REAL rs = (sq(a - c) + b2) / fmax(sq(a + c) + b2, FLT_MIN);  /* eta = k = 0, c = 0 only */
    REAL p = a * c, q = b2 * sq(c);
    REAL rp_rs = (sq(p - s2) + q) / fmax(sq(p + s2) + q, FLT_MIN);
    return 0.5f * (rs + rs * rp_rs);
}

/* Exact conductor Fresnel per RGB channel, complex index eta + i k. */
PBRVIZ_FN REAL3 F_conductor(REAL cos_i, REAL3 eta, REAL3 k)
{
    REAL c = clamp(cos_i, 0.0f, 1.0f);        /* reflection from outside only */
    return r3(fr_conductor1(c, eta.x, k.x), fr_conductor1(c, eta.y, k.y), fr_conductor1(c, eta.z, k.z));
}

#endif
