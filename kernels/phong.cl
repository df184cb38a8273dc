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

/* Phong's lobe: max(r.v, 0)^n with r the mirror direction of the light. */
float phong_specular(float RoV, float shininess)
{
    return pow(fmax(RoV, 0.0f), shininess);
}

/* Blinn-Phong's lobe: max(n.h, 0)^n. */
float blinn_phong_specular(float NoH, float shininess)
{
    return pow(fmax(NoH, 0.0f), shininess);
}

/* Normalisation of the Phong lobe: (n + 2) / (2 pi). */
float phong_norm(float shininess)
{
    return (shininess + 2.0f) / (2.0f * PBRVIZ_PI);
}

/* Normalisation of the Blinn-Phong lobe: (n + 8) / (8 pi). */
float blinn_phong_norm(float shininess)
{
    return (shininess + 8.0f) / (8.0f * PBRVIZ_PI);
}

#endif
