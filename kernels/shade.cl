/* shade.cl -- per-pixel shading of a G-buffer: every light, the model's f_r,
 * the ambient term, then display (tone map + encode + 8-bit).
 *
 * Compiled per model (brdf.cl's MODEL_* defines) and per display choice
 * (TONEMAP, ENCODING), so a frame pays only for what it uses.
 *
 * frame[] = camera position (3), ambient RGB (3), background as displayed (3),
 *           exposure, 1/gamma.
 * vis[] (when compiled with SHADOWS=1): per pixel and light, 1 if lit (raycast.cl shadow_rays).
 */
#include "brdf.cl"
#include "light.cl"
#include "display.cl"

#ifndef TONEMAP
#define TONEMAP TONEMAP_NONE
#endif
#ifndef ENCODING
#define ENCODING ENCODING_GAMMA
#endif
#ifndef SHADOWS
#define SHADOWS 0
#endif

/* The cosine that multiplies f_r: VTK clamps N.L to [1e-5, 1] (a surface
 * facing away still gets a trace of light); everyone else uses max(N.L, 0). */
float shading_cosine(float NoL)
{
    return (MODEL_HORIZON == HORIZON_VTK) ? clamp(NoL, PBRVIZ_VTK_DOT_MIN, 1.0f) : fmax(NoL, 0.0f);
}

/* Outgoing radiance at P toward the camera: sum over lights + ambient. */
float3 shade_point(float3 P, float3 N, float3 cam, MaterialParams m, float3 ambient,
                   global const float* lights, int n_lights, global const uchar* vis)
{
    float3 V = normalize(cam - P);
    float3 Lo = (float3)(0.0f);
    for (int li = 0; li < n_lights; ++li) {
        global const float* lt = lights + li * LIGHT_STRIDE;
        int type = (int)lt[LIGHT_TYPE];
        float3 radiance = vload3(0, lt + LIGHT_RADIANCE);
        float3 L;
        if (type == LIGHT_DIRECTIONAL) {
            L = -vload3(0, lt + LIGHT_DIR);
        } else {
            float3 d = vload3(0, lt + LIGHT_POS) - P;
            float dist2 = dot(d, d);
            L = d / sqrt(fmax(dist2, PBRVIZ_POINT_LIGHT_MIN_DIST2));  /* light on the surface: any L, falloff is finite */
            radiance *= point_falloff(dist2, lt[LIGHT_RADIUS]);
            if (type == LIGHT_SPOT)
                radiance *= spot_factor(dot(-L, vload3(0, lt + LIGHT_DIR)), lt[LIGHT_COS_CUTOFF], lt[LIGHT_EXPONENT]);
        }
#if SHADOWS
        radiance *= (float)vis[li];                 /* 0 when a shadow ray was blocked */
#endif
        float D, G; float3 F;
        float3 f = eval_model(L, V, N, m, &D, &G, &F);
        Lo += f * radiance * shading_cosine(dot(N, L));
    }
    float amb = (MODEL_KIND == KIND_MICROFACET) ? m.ao : m.ambient;  /* seed PBR: ambient*albedo*ao; seed Phong: strength*albedo */
    return Lo + ambient * m.albedo * amb;
}

/* Tone map + encode one linear colour, as compiled. */
float3 display_color(float3 c, float exposure, float inv_gamma)
{
    float3 x = c * exposure;
    if (TONEMAP == TONEMAP_REINHARD) x = tonemap_reinhard(x);
    else if (TONEMAP == TONEMAP_ACES) x = tonemap_aces(x);
    return (ENCODING == ENCODING_SRGB) ? encode_srgb(x) : encode_gamma(x, inv_gamma);
}

__kernel void shade_kernel(global const float* pos, global const float* nrm,
                           global const int* mat_id, int n_pix,
                           global const float* frame, global const float* lights, int n_lights,
                           global const float* materials, global const uchar* vis,
                           global float* linear_out, global uchar* rgb8_out)
{
    int i = get_global_id(0);
    if (i >= n_pix) return;
    int id = mat_id[i];
    if (id < 0) {   /* background: nothing to shade (the cheap path) */
        vstore3((float3)(0.0f), i, linear_out);
        vstore3(quantize8(vload3(2, frame)), i, rgb8_out);
        return;
    }
    MaterialParams m = load_material(materials, id);
    float3 c = shade_point(vload3(i, pos), vload3(i, nrm), vload3(0, frame), m,
                           vload3(1, frame), lights, n_lights, vis + (SHADOWS ? i * n_lights : 0));
    vstore3(c, i, linear_out);
    vstore3(quantize8(display_color(c, frame[9], frame[10])), i, rgb8_out);
}
