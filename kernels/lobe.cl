/* lobe.cl -- one BRDF term over a grid of directions (pbrviz.lobes.lobe).
 *
 * Compiled for one model (brdf.cl's MODEL_* defines) and one term,
 * -D LOBE_TERM=TERM_D | TERM_G1 | TERM_G | TERM_F | TERM_FR, so a lobe
 * computes only the term on screen: the other lobe_* functions are dead
 * code for the compiler.
 *
 * What each term is over the direction w of the grid (z-up shading frame,
 * wi toward the light, every value as eval_terms would report it):
 *   D    over half vectors h = w: the D of the pair (w, w), whose half vector is w;
 *   G1   over directions: the G of the pair (n, w), i.e. Smith G1(w) (G(n, w) = G1(w)
 *        for every G of brdf.cl, the correlated forms included, since Lambda(n) = 0);
 *   G    over outgoing w for the fixed wi: G(wi, w);
 *   F    over outgoing w for the fixed wi: F at the angle between w and the half
 *        vector of (wi, w), mean of the RGB channels;
 *   f_r  over outgoing w for the fixed wi, mean of the RGB channels, without cosine.
 * The NumPy twins are in pbrviz/lobe_np.py.
 */
#include "brdf.cl"

#define TERM_D 0
#define TERM_G1 1
#define TERM_G 2
#define TERM_F 3
#define TERM_FR 4

#ifndef LOBE_TERM
#error "lobe.cl needs -D LOBE_TERM=TERM_D|TERM_G1|TERM_G|TERM_F|TERM_FR"
#endif

#define LOBE_INV_LN10 0.43429448190325182765f

/* The model's horizon rule on the pair's cosines, as eval_model applies it;
 * returns 0 when the pair gets no value (eval_model's early return). */
static int lobe_horizon(float* NoL, float* NoV)
{
    if (MODEL_HORIZON == HORIZON_ZERO) {
        if (!(*NoL > 0.0f && *NoV > 0.0f)) return 0;            /* reflection only */
    } else if (MODEL_HORIZON == HORIZON_SEED) {
        *NoL = fmax(*NoL, 0.0f); *NoV = fmax(*NoV, 0.0f);
    } else if (MODEL_HORIZON == HORIZON_VTK) {
        *NoL = clamp(*NoL, PBRVIZ_VTK_DOT_MIN, 1.0f);
        *NoV = clamp(*NoV, PBRVIZ_VTK_DOT_MIN, 1.0f);
    } else { /* HORIZON_FILAMENT */
        if (!(*NoL > 0.0f)) return 0;
        *NoL = fmin(*NoL, 1.0f);
        *NoV = clamp(*NoV, PBRVIZ_FILAMENT_MIN_NOV, 1.0f);
    }
    return 1;
}

/* G of the pair (l, v) exactly as eval_model reports it (G = 4 NoL NoV V for
 * the visibility forms; 1 for the Phong models). */
static float lobe_G_pair(float3 l, float3 v, MaterialParams m)
{
    float NoL = l.z, NoV = v.z;
    if (!lobe_horizon(&NoL, &NoV)) return 0.0f;
    if (MODEL_KIND != KIND_MICROFACET) return 1.0f;
    float Vis;
    return model_G_vis(NoL, NoV, m, &Vis);
}

/* D over half-vector directions: the D of the pair (w, w). */
float lobe_D(float3 w, MaterialParams m)
{
    float NoL = w.z, NoV = w.z;
    if (!lobe_horizon(&NoL, &NoV)) return 0.0f;
    float3 hs = w + w;
    float len2 = dot(hs, hs);
    if (!(len2 > PBRVIZ_LEN2_MIN)) return 0.0f;               /* w = 0: no half vector */
    float3 h = hs / sqrt(len2);
    float NoH = h.z;
    float sin2_h = h.y * h.y + h.x * h.x;                     /* |n x h|^2 with n = z */
    if (MODEL_KIND != KIND_MICROFACET) {
        if ((MODEL_KIND == KIND_PHONG) | (MODEL_KIND == KIND_PHONG_NORMALIZED))
            return phong_specular(2.0f * w.z * w.z - dot(w, w), m.shininess); /* reflect(-w, n) . w */
        return blinn_phong_specular(NoH, m.shininess);
    }
    if (MODEL_HORIZON == HORIZON_SEED) NoH = fmax(NoH, 0.0f);
    if (MODEL_HORIZON == HORIZON_VTK) NoH = clamp(NoH, PBRVIZ_VTK_DOT_MIN, 1.0f);
    if (MODEL_D == D_GGX) return D_ggx(NoH, sin2_h, m.alpha_d);
    if (MODEL_D == D_GGX_TEXTBOOK) return D_ggx_textbook(NoH, m.alpha_d);
    if (MODEL_D == D_GGX_SEED) return D_ggx_seed(NoH, m.alpha_d);
    return D_beckmann(NoH, sin2_h, m.alpha_d);
}

/* Smith G1 over directions: the G of the pair (n, w). */
float lobe_G1(float3 w, MaterialParams m)
{
    return lobe_G_pair((float3)(0.0f, 0.0f, 1.0f), w, m);
}

/* G(wi, w) over outgoing directions for the fixed incident direction. */
float lobe_G(float3 wi, float3 w, MaterialParams m)
{
    return lobe_G_pair(wi, w, m);
}

/* F(w . h) with h the half vector of (wi, w), mean of the channels. */
float lobe_F(float3 wi, float3 w, MaterialParams m)
{
    float NoL = wi.z, NoV = w.z;
    if (!lobe_horizon(&NoL, &NoV)) return 0.0f;
    if (MODEL_KIND != KIND_MICROFACET) return 0.0f;           /* Phong models have no F */
    float3 hs = wi + w;
    float len2 = dot(hs, hs);
    float3 h = (len2 > PBRVIZ_LEN2_MIN) ? hs / sqrt(len2) : (float3)(0.0f, 0.0f, 1.0f);
    float VoH = dot(w, h);
    if (MODEL_HORIZON == HORIZON_SEED) VoH = clamp(VoH, 0.0f, 1.0f);
    if (MODEL_HORIZON == HORIZON_VTK) VoH = clamp(VoH, PBRVIZ_VTK_DOT_MIN, 1.0f);
    float3 F = model_fresnel(VoH, m);
    return (F.x + F.y + F.z) / 3.0f;
}

/* f_r(wi, w) without the cosine, mean of the channels (the full model). */
float lobe_f_r(float3 wi, float3 w, MaterialParams m)
{
    float D, G; float3 F;
    float3 f = eval_model(wi, w, (float3)(0.0f, 0.0f, 1.0f), m, &D, &G, &F);
    return (f.x + f.y + f.z) / 3.0f;
}

/* BRDF Explorer's log scale log10(1 + x), through log1p so small x keep their digits. */
float log10_1p(float x)
{
    return log1p(x) * LOBE_INV_LN10;
}

/* The optional cosine: the direction's own cos for D and G1 (projected forms:
 * D cos integrates to 1), N.L = cos(theta_i) for the terms with a light. */
static float lobe_cosine(float3 wi, float3 w)
{
    return ((LOBE_TERM == TERM_D) | (LOBE_TERM == TERM_G1)) ? fmax(w.z, 0.0f) : fmax(wi.z, 0.0f);
}

__kernel void lobe_kernel(global const float* dirs, int n_dirs, global const float* wi_in,
                          global const float* materials, int cosine, int log_scale,
                          global float* out)
{
    int i = get_global_id(0);
    if (i >= n_dirs) return;
    float3 w = vload3(i, dirs);
    float3 wi = vload3(0, wi_in);
    MaterialParams m = load_material(materials, 0);
    float v;
    if (LOBE_TERM == TERM_D) v = lobe_D(w, m);
    else if (LOBE_TERM == TERM_G1) v = lobe_G1(w, m);
    else if (LOBE_TERM == TERM_G) v = lobe_G(wi, w, m);
    else if (LOBE_TERM == TERM_F) v = lobe_F(wi, w, m);
    else v = lobe_f_r(wi, w, m);
    if (cosine) v *= lobe_cosine(wi, w);
    if (log_scale) v = log10_1p(v);
    out[i] = v;
}
