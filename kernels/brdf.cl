/* brdf.cl -- the full f_r of every model, composed from the term functions.
 *
 * A model is data (pbrviz.models.BRDFModel); the host compiles this file with
 * its choices as -D defines (MODEL_KIND, MODEL_D, MODEL_G, MODEL_F,
 * MODEL_DIFFUSE, MODEL_HORIZON, MODEL_DENOM), so a kernel contains only the
 * terms its model uses. The choices are plain `if`s on constants: the
 * compiler folds them away.
 *
 * Conventions: wi toward the light, wo toward the viewer, both pointing away
 * from the surface, n the shading normal (z in the shading frame); f_r is
 * returned without the cosine.
 */
#ifndef PBRVIZ_BRDF_CL
#define PBRVIZ_BRDF_CL
#include "common.h"
#include "ndf.cl"
#include "geometry.cl"
#include "fresnel.cl"
#include "diffuse.cl"
#include "phong.cl"

/* option codes; the same names are in pbrviz/models.py (_CL_CODES) */
#define KIND_MICROFACET 0
#define KIND_PHONG 1
#define KIND_BLINN_PHONG 2
#define KIND_PHONG_NORMALIZED 3
#define KIND_BLINN_PHONG_NORMALIZED 4

#define D_GGX 0
#define D_GGX_TEXTBOOK 1
#define D_GGX_SEED 2
#define D_BECKMANN 3
#define D_GGX_VTK 4

#define G_SMITH_SEPARABLE 0
#define G_SMITH_CORRELATED 1
#define G_SMITH_CORRELATED_FAST 2
#define G_SCHLICK_GGX 3
#define G_VTK 4
#define G_NONE 5

#define F_SCHLICK 0
#define F_DIELECTRIC 1
#define F_CONDUCTOR 2
#define F_EXACT_MIX 3
#define F_ONE 4

#define DIFFUSE_NONE 0
#define DIFFUSE_LAMBERT 1
#define DIFFUSE_SEED 2

#define HORIZON_ZERO 0
#define HORIZON_SEED 1
#define HORIZON_VTK 2
#define HORIZON_FILAMENT 3

#define DENOM_EXACT 0
#define DENOM_SEED 1

/* flat material table layout, MAT_STRIDE floats per material (pbrviz.models.MAT_*) */
#define MAT_STRIDE 24
#define MAT_ALBEDO 0
#define MAT_METALLIC 3
#define MAT_ALPHA_D 4
#define MAT_ALPHA_G 5
#define MAT_F0 6
#define MAT_F90 9
#define MAT_ETA 12
#define MAT_K 15
#define MAT_IOR 18
#define MAT_KD 19
#define MAT_KS 20
#define MAT_SHININESS 21
#define MAT_AMBIENT 22
#define MAT_AO 23

typedef struct {
    float3 albedo, f0, f90, eta, k;
    float metallic, alpha_d, alpha_g, ior, kd, ks, shininess, ambient, ao;
} MaterialParams;

static MaterialParams load_material(global const float* table, int id)
{
    global const float* p = table + id * MAT_STRIDE;
    MaterialParams m;
    m.albedo = vload3(0, p + MAT_ALBEDO);
    m.f0 = vload3(0, p + MAT_F0);
    m.f90 = vload3(0, p + MAT_F90);
    m.eta = vload3(0, p + MAT_ETA);
    m.k = vload3(0, p + MAT_K);
    m.metallic = p[MAT_METALLIC];
    m.alpha_d = p[MAT_ALPHA_D];
    m.alpha_g = p[MAT_ALPHA_G];
    m.ior = p[MAT_IOR];
    m.kd = p[MAT_KD];
    m.ks = p[MAT_KS];
    m.shininess = p[MAT_SHININESS];
    m.ambient = p[MAT_AMBIENT];
    m.ao = p[MAT_AO];
    return m;
}

/* f_r(wi, wo) of the compiled model, and its D, G and F for eval_terms.
 * G is reported as the masking-shadowing factor (V * 4 NoL NoV for the
 * visibility forms); for Phong models D holds the specular lobe, G = 1, F = 0. */
float3 eval_model(float3 wi, float3 wo, float3 n, MaterialParams m,
                  float* D_out, float* G_out, float3* F_out)
{
    *D_out = 0.0f; *G_out = 0.0f; *F_out = (float3)(0.0f);
    float NoL = dot(n, wi);
    float NoV = dot(n, wo);

    if (MODEL_HORIZON == HORIZON_ZERO) {
        if (!(NoL > 0.0f && NoV > 0.0f)) return (float3)(0.0f); /* reflection only: nothing below the horizon (also catches NaN) */
    } else if (MODEL_HORIZON == HORIZON_SEED) {
        NoL = fmax(NoL, 0.0f); NoV = fmax(NoV, 0.0f);          /* the seed's max(dot, 0) */
    } else if (MODEL_HORIZON == HORIZON_VTK) {
        NoL = clamp(NoL, PBRVIZ_VTK_DOT_MIN, 1.0f);            /* VTK clamps, never zeroes */
        NoV = clamp(NoV, PBRVIZ_VTK_DOT_MIN, 1.0f);
    } else { /* HORIZON_FILAMENT */
        if (!(NoL > 0.0f)) return (float3)(0.0f);              /* Filament skips lights below the horizon */
        NoL = fmin(NoL, 1.0f);
        NoV = clamp(NoV, PBRVIZ_FILAMENT_MIN_NOV, 1.0f);       /* Filament's clampNoV */
    }

    /* half vector; wi = -wo leaves it undefined: the specular lobe is 0 there */
    float3 hs = wi + wo;
    float len2 = dot(hs, hs);
    int has_h = len2 > PBRVIZ_LEN2_MIN;
    float3 h = has_h ? hs / sqrt(len2) : n;
    float NoH = dot(n, h);
    float3 nxh = cross(n, h);
    float sin2_h = dot(nxh, nxh);
    float VoH = dot(wo, h);

    if (MODEL_KIND != KIND_MICROFACET) {
        float lobe;
        if ((MODEL_KIND == KIND_PHONG) | (MODEL_KIND == KIND_PHONG_NORMALIZED)) {
            float RoV = 2.0f * dot(n, wi) * dot(n, wo) - dot(wi, wo); /* reflect(-wi, n) . wo */
            lobe = phong_specular(RoV, m.shininess);
        } else {
            lobe = has_h ? blinn_phong_specular(NoH, m.shininess) : 0.0f;
        }
        *D_out = lobe; *G_out = 1.0f;
        if ((MODEL_KIND == KIND_PHONG) | (MODEL_KIND == KIND_BLINN_PHONG)) {
            /* the seed's (kd NoL + ks lobe) * color, divided by NoL to be an f_r */
            return m.albedo * (m.kd + m.ks * lobe / fmax(NoL, PBRVIZ_COS_DIV_MIN));
        }
        float norm = (MODEL_KIND == KIND_PHONG_NORMALIZED) ? phong_norm(m.shininess)
                                                           : blinn_phong_norm(m.shininess);
        return m.albedo * (m.kd * PBRVIZ_INV_PI + m.ks * norm * lobe);
    }

    if (MODEL_HORIZON == HORIZON_SEED) { NoH = fmax(NoH, 0.0f); VoH = clamp(VoH, 0.0f, 1.0f); }
    if (MODEL_HORIZON == HORIZON_VTK) { NoH = clamp(NoH, PBRVIZ_VTK_DOT_MIN, 1.0f); VoH = clamp(VoH, PBRVIZ_VTK_DOT_MIN, 1.0f); }

    float D;
    if (MODEL_D == D_GGX) D = D_ggx(NoH, sin2_h, m.alpha_d);
    else if (MODEL_D == D_GGX_TEXTBOOK) D = D_ggx_textbook(NoH, m.alpha_d);
    else if (MODEL_D == D_GGX_SEED) D = D_ggx_seed(NoH, m.alpha_d);
    else if (MODEL_D == D_GGX_VTK) D = D_ggx_vtk(NoH, m.alpha_d);
    else D = D_beckmann(NoH, sin2_h, m.alpha_d);
    if (!has_h) D = 0.0f;

    float G, Vis;
    if (MODEL_G == G_SCHLICK_GGX) {
        G = G_schlick_ggx(NoL, NoV, m.alpha_g);
        Vis = (MODEL_DENOM == DENOM_SEED) ? G / (4.0f * NoV * NoL + PBRVIZ_SEED_SPEC_EPS)
                                          : G / fmax(4.0f * NoV * NoL, FLT_MIN);
    } else if (MODEL_G == G_NONE) {
        G = 1.0f;
        Vis = (MODEL_DENOM == DENOM_SEED) ? 1.0f / (4.0f * NoV * NoL + PBRVIZ_SEED_SPEC_EPS)
                                          : 1.0f / fmax(4.0f * NoV * NoL, FLT_MIN);
    } else if ((MODEL_G == G_SMITH_SEPARABLE) & (MODEL_DENOM == DENOM_SEED)) {
        G = G_smith_separable(NoL, NoV, m.alpha_g);
        Vis = G / (4.0f * NoV * NoL + PBRVIZ_SEED_SPEC_EPS);
    } else {
        if (MODEL_G == G_SMITH_SEPARABLE) Vis = V_smith_separable(NoL, NoV, m.alpha_g);
        else if (MODEL_G == G_SMITH_CORRELATED) Vis = V_smith_correlated(NoL, NoV, m.alpha_g);
        else if (MODEL_G == G_SMITH_CORRELATED_FAST) Vis = V_smith_correlated_fast(NoL, NoV, m.alpha_g);
        else Vis = V_vtk(NoL, NoV, m.alpha_g);
        G = Vis * 4.0f * NoL * NoV;
    }

    float3 F;
    if (MODEL_F == F_SCHLICK) F = F_schlick(VoH, m.f0, m.f90);
    else if (MODEL_F == F_DIELECTRIC) F = (float3)(F_dielectric(VoH, m.ior));
    else if (MODEL_F == F_CONDUCTOR) F = F_conductor(VoH, m.eta, m.k);
    else if (MODEL_F == F_EXACT_MIX) F = mix((float3)(F_dielectric(VoH, m.ior)), F_conductor(VoH, m.eta, m.k), m.metallic);
    else F = (float3)(1.0f);

    float3 fr = D * Vis * F;
    if (MODEL_DIFFUSE == DIFFUSE_LAMBERT) fr += (1.0f - m.metallic) * f_lambert(m.albedo);
    else if (MODEL_DIFFUSE == DIFFUSE_SEED) fr += kD_seed(F, m.metallic) * f_lambert(m.albedo);

    *D_out = D; *G_out = G; *F_out = F;
    return fr;
}

#endif
