/* diffuse.cl -- diffuse lobes and their weights. */
#ifndef PBRVIZ_DIFFUSE_CL
#define PBRVIZ_DIFFUSE_CL
#include "common.h"

/* Lambert: albedo / pi, so the directional albedo is the albedo itself. */
PBRVIZ_FN REAL3 f_lambert(REAL3 albedo)
{
    return r3_scale(albedo, PBRVIZ_INV_PI);
}

/* The seed's diffuse weight kD = (1 - kS)(1 - metallic) with kS = F. */
PBRVIZ_FN REAL3 kD_seed(REAL3 F, REAL metallic)
{
    return r3_scale(r3_sub(r3_splat(1.0f), F), 1.0f - metallic);
}

#endif
