/* diffuse.cl -- diffuse lobes and their weights. */
#ifndef PBRVIZ_DIFFUSE_CL
#define PBRVIZ_DIFFUSE_CL
#include "common.h"

/* Lambert: albedo / pi, so the directional albedo is the albedo itself. */
float3 f_lambert(float3 albedo)
{
    return albedo * PBRVIZ_INV_PI;
}

/* The seed's diffuse weight kD = (1 - kS)(1 - metallic) with kS = F. */
float3 kD_seed(float3 F, float metallic)
{
    return (1.0f - F) * (1.0f - metallic);
}

#endif
