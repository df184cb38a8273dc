/* phong.cl -- Phong and Blinn-Phong specular lobes and their normalisations.
 *
 * The seed (LearnOpenGL "Basic Lighting" / "Advanced Lighting") uses the raw
 * lobes pow(max(r.v, 0), n) and pow(max(n.h, 0), n); the energy-normalised
 * forms multiply them by (n + 2) / 2pi (Phong, Lafortune & Willems 1994) and
 * (n + 8) / 8pi (Blinn-Phong, Akenine-Moeller et al., RTR) so a white lobe
 * reflects at most what it receives.
 */
#ifndef PBRVIZ_PHONG_CL
#define PBRVIZ_PHONG_CL
#include "common.h"

/* Phong's lobe: max(r.v, 0)^n with r the mirror direction of the light;
 * r.v is clamped to 1 so non-unit input cannot overflow the power. */
PBRVIZ_FN REAL phong_specular(REAL RoV, REAL shininess)
{
    return pow(clamp(RoV, 0.0f, 1.0f), shininess);
}

/* Blinn-Phong's lobe: max(n.h, 0)^n (n.h clamped to 1, as for Phong). */
PBRVIZ_FN REAL blinn_phong_specular(REAL NoH, REAL shininess)
{
    return pow(clamp(NoH, 0.0f, 1.0f), shininess);
}

/* Normalisation of the Phong lobe: (n + 2) / (2 pi). */
PBRVIZ_FN REAL phong_norm(REAL shininess)
{
    return (shininess + 2.0f) / (2.0f * PBRVIZ_PI);
}

/* Normalisation of the Blinn-Phong lobe: (n + 8) / (8 pi). */
PBRVIZ_FN REAL blinn_phong_norm(REAL shininess)
{
    return (shininess + 8.0f) / (8.0f * PBRVIZ_PI);
}

#endif
