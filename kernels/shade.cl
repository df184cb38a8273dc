/* shade.cl -- per-pixel shading of a G-buffer: every light, the model's f_r,
 * the ambient term, then display (tone map + encode + 8-bit).
 *
 * Compiled per model (brdf.cl's MODEL_* defines) and per display choice
 * (TONEMAP, ENCODING), so a frame pays only for what it uses. Further
 * specialisations (shade_wide.cl sets them from the scene):
 *   N_LIGHTS     the light count as a constant (the loop is unrolled);
 *   LIGHT_KINDS  bit mask of the light types present (1 point, 2 directional, 4 spot, 8 sphere);
 *   CULL_LIGHTS  1: loop over a per-tile list of light indices instead of all lights;
 *   SHADOWS      1: multiply each light by its shadow-ray visibility (vis);
 *   SPHERE_LIGHTS 1: sphere lights' specular lobe from the representative point (light.cl).
 *   LAYERED      1: layered materials, shade_point_layered with a layer table, the
 *                tangent rules and (LAYER_TANGENTS) a tangent per pixel; layer.cl's defines.
 *
 * frame[] = camera position (3), ambient RGB (3), background as displayed (3),
 *           exposure, 1/gamma.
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
#ifndef LIGHT_KINDS
#define LIGHT_KINDS 7
#endif
#ifndef CULL_LIGHTS
#define CULL_LIGHTS 0
#endif
/* shade_point's visibility: per pixel, the G-buffer's bytes (vis[light]); W
 * pixels a work-item, a private array of W-lane 0 / 1 per listed light */
#if PBRVIZ_WIDTH == 1
#define SHADOW_VIS_SPACE global
#define SHADOW_VIS_T uchar
#else
#define SHADOW_VIS_SPACE
#define SHADOW_VIS_T REAL
#endif
#ifndef LIGHT_LIST_SPACE
#define LIGHT_LIST_SPACE global   /* frame.cl's culled lists are per work-item: private */
#endif

/* The cosine that multiplies f_r: VTK clamps N.L to [1e-5, 1] (a surface
 * facing away still gets a trace of light); everyone else uses max(N.L, 0). */
PBRVIZ_FN REAL shading_cosine(REAL NoL)
{
    return (MODEL_HORIZON == HORIZON_VTK) ? clamp(NoL, PBRVIZ_VTK_DOT_MIN, 1.0f) : fmax(NoL, 0.0f);
}

#if SPHERE_LIGHTS
/* What a sphere light adds to the point light at its centre (L, radiance: the
 * centre's direction and arriving radiance, as shade_point has them): its specular
 * lobe moved to Karis 2013's representative point with the energy normalisation,
 * spec(Ls) norm cos(Ls) - spec(L) cos(L); the diffuse stays the centre's (exact for a
 * Lambertian surface with the whole ball above its horizon). Phong-type models have
 * no separate specular part (spec is 0): their sphere light is the point light. */
static PBRVIZ_FN REAL3 sphere_specular(REAL3 P, REAL3 N, REAL3 V, REAL3 L, MaterialParams m, REAL3 radiance,
                                       global const float* lt)
{
    REAL3 d = r3_sub(r3_from(vload3(0, lt + LIGHT_POS)), P);
    REAL dist = sqrt(fmax(r3_dot(d, d), PBRVIZ_POINT_LIGHT_MIN_DIST2));
    REAL radius = (REAL)(lt[LIGHT_SPHERE_RADIUS]);
    REAL3 R = r3_sub(r3_scale(N, 2.0f * r3_dot(N, V)), V);          /* reflect(-V, N) */
    REAL3 Ls = sphere_representative_dir(d, R, radius);
    REAL D, G; REAL3 F, spec_c, spec_s;
    eval_model_frame(L, V, N, m, N, N, 0.0f, 0.0f, (RINT)(0), &D, &G, &F, &spec_c);
    eval_model_frame(Ls, V, N, m, N, N, 0.0f, 0.0f, (RINT)(0), &D, &G, &F, &spec_s);
    REAL3 moved = r3_scale(spec_s, sphere_spec_norm(m.alpha_d, radius, dist) * shading_cosine(r3_dot(N, Ls)));
    return r3_mul(r3_sub(moved, r3_scale(spec_c, shading_cosine(r3_dot(N, L)))), radiance);
}
#endif
/* Light row lt seen from P: the unit direction toward it (*L_out) and the radiance
 * arriving there before shadows (falloff, cone); shade_point's and shade_point_layered's. */
static PBRVIZ_FN REAL3 light_incident(global const float* lt, REAL3 P, REAL3* L_out)
{
    int type = (LIGHT_KINDS == 1) ? LIGHT_POINT : (LIGHT_KINDS == 2) ? LIGHT_DIRECTIONAL
             : (int)lt[LIGHT_TYPE];
    REAL3 radiance = r3_from(vload3(0, lt + LIGHT_RADIANCE));
    REAL3 L;
    if (type == LIGHT_DIRECTIONAL) {
        L = r3_neg(r3_from(vload3(0, lt + LIGHT_DIR)));
    } else {
        REAL3 d = r3_sub(r3_from(vload3(0, lt + LIGHT_POS)), P);
        REAL dist2 = r3_dot(d, d);
        L = r3_scale(d, 1.0f / sqrt(fmax(dist2, PBRVIZ_POINT_LIGHT_MIN_DIST2)));  /* light on the surface: any L, falloff is finite */
        /* no window (radius 0, the same for every pixel): point_falloff's window is 1 */
        radiance = r3_scale(radiance, (lt[LIGHT_RADIUS] > 0.0f)
                            ? point_falloff(dist2, (REAL)(lt[LIGHT_RADIUS]))
                            : 1.0f / fmax(dist2, PBRVIZ_POINT_LIGHT_MIN_DIST2));
        if (((LIGHT_KINDS & 4) != 0) && type == LIGHT_SPOT) {
            REAL cos_axis = r3_dot(r3_neg(L), r3_from(vload3(0, lt + LIGHT_DIR)));
            /* glTF's smooth cone where the light has one; VTK's model keeps VTK's hard cone */
            radiance = r3_scale(radiance, (MODEL_HORIZON != HORIZON_VTK && lt[LIGHT_SPOT_SCALE] > 0.0f)
                                ? spot_smooth(cos_axis, (REAL)(lt[LIGHT_SPOT_SCALE]), (REAL)(lt[LIGHT_SPOT_OFFSET]))
                                : spot_factor(cos_axis, (REAL)(lt[LIGHT_COS_CUTOFF]), (REAL)(lt[LIGHT_EXPONENT])));
        }
    }
    *L_out = L;
    return radiance;
}

/* Outgoing radiance at P toward the camera: sum over lights + ambient.
 * With CULL_LIGHTS the lights are light_index[0 .. n_lights); vis (SHADOWS)
 * holds this pixel's visibility per light (W pixels: per listed light).
 * SKIP_SHADOWED: a light whose shadow rays are blocked in all W lanes is skipped;
 * its term is f x 0 x cos, an exact +-0 for the finite f every model returns
 * (uncovered lanes have vis 1), so the sum keeps its bits. Light type and count are the same
 * for every pixel, so their branches cost nothing in the 8-wide kernel. */
PBRVIZ_FN REAL3 shade_point(REAL3 P, REAL3 N, REAL3 cam, MaterialParams m, REAL3 ambient,
                  global const float* lights, int n_lights, LIGHT_LIST_SPACE const int* light_index,
                  SHADOW_VIS_SPACE const SHADOW_VIS_T* vis)
{
    REAL3 V = r3_normalize(r3_sub(cam, P));
    REAL3 Lo = r3_splat(0.0f);
#ifdef N_LIGHTS
#pragma unroll
    for (int li = 0; li < N_LIGHTS; ++li) {
#else
    for (int li = 0; li < n_lights; ++li) {
#endif
        int gi = CULL_LIGHTS ? light_index[li] : li;
#if SHADOWS && PBRVIZ_WIDTH > 1
        if (!any(vis[li] != 0.0f)) continue;   /* SKIP_SHADOWED */
#endif
        global const float* lt = lights + gi * LIGHT_STRIDE;
        REAL3 L;
        REAL3 radiance = light_incident(lt, P, &L);
#if SHADOWS && PBRVIZ_WIDTH == 1
        radiance = r3_scale(radiance, (REAL)(vis[gi]));  /* 0 when a shadow ray was blocked */
#elif SHADOWS
        radiance = r3_scale(radiance, vis[li]);          /* the W lanes' 0 / 1 for the li-th listed light */
#endif
        REAL D, G; REAL3 F;
        REAL3 f = eval_model(L, V, N, m, &D, &G, &F);
        Lo = r3_add(Lo, r3_scale(r3_mul(f, radiance), shading_cosine(r3_dot(N, L))));
#if SPHERE_LIGHTS
        int type = (LIGHT_KINDS == 1) ? LIGHT_POINT : (LIGHT_KINDS == 2) ? LIGHT_DIRECTIONAL
                 : (int)lt[LIGHT_TYPE];
        if (type == LIGHT_SPHERE) Lo = r3_add(Lo, sphere_specular(P, N, V, L, m, radiance, lt));
#endif
    }
    REAL amb = (MODEL_KIND == KIND_MICROFACET) ? m.ao : m.ambient;  /* seed PBR: ambient*albedo*ao; seed Phong: strength*albedo */
    return r3_add(Lo, r3_scale(r3_mul(ambient, m.albedo), amb));
}

#if defined(LAYERED) && LAYERED
/* Layered materials (anisotropy, clear coat, sheen): shade_point with layer.cl's
 * eval_layered for f_r, the frame of the anisotropy from the pixel's tangent T.
 * Compiled only with -D LAYERED=1 and the model's layer defines (pbrviz.cl.shade.
 * layered_defines: the layers no material of the frame has are left out). With
 * MODEL_ANISO the kernels take each pixel's tangent by its material's rule
 * (tangent_rules[4 id ..]: axis xyz, rule; pbrviz.render.layered.tangent_rules), reading
 * the per-pixel tangents (LAYER_TANGENTS 1) only for rule 3; without it T = 0. */
#include "layer.cl"
#ifndef LAYER_TANGENTS
#define LAYER_TANGENTS 0
#endif
#define TANGENT_SPHERE 1      /* the sphere's dP/du, from the normal */
#define TANGENT_AXIS 2        /* a plane's axis_u, the row's xyz */
#define TANGENT_PIXEL 3       /* the pixel's own (a mesh's, interpolated) */

/* The tangent of a pixel by its material's rule: a sphere's dP/du = (-N.y, N.x, 0) / |N.xy|
 * (uv.cl's sphere_tangent of P - centre, which the normal is the direction of; +y on the
 * polar axis), the plane's axis, or the pixel's T (0 for materials without anisotropy). */
static PBRVIZ_FN REAL3 rule_tangent(REAL3 N, REAL3 T, REAL rule, REAL3 axis)
{
    REAL z = (REAL)(0.0f);
    REAL rxy = sqrt(N.x * N.x + N.y * N.y);
    REAL3 ts = r3_where(rxy > 0.0f, r3(-N.y / rxy, N.x / rxy, z), r3(z, (REAL)(1.0f), z));
    return r3_where(rule == (REAL)(TANGENT_SPHERE), ts, r3_where(rule == (REAL)(TANGENT_AXIS), axis, T));
}

#if PBRVIZ_WIDTH == 1
static PBRVIZ_FN REAL load_tangent_rule(global const float* tangent_rules, int id, REAL3* axis)
{
    *axis = vload3(0, tangent_rules + 4 * id);
    return tangent_rules[4 * id + 3];
}
#else
static PBRVIZ_FN REAL load_tangent_rule(global const float* tangent_rules, IDX id, REAL3* axis)
{
    IDX row = select(id, (IDX)(0), id < 0) * 4;    /* background lanes: row 0 (discarded) */
    *axis = r3(GATHER(tangent_rules, row, 0), GATHER(tangent_rules, row, 1), GATHER(tangent_rules, row, 2));
    return GATHER(tangent_rules, row, 3);
}
#endif

/* T, or where T has no part across N (0: no tangent given) a perpendicular of N:
 * (0, -N.z, N.y) = x cross N for |N.x| < 1/2, else (-N.z, 0, N.x) = N cross y (only
 * the anisotropic lobe reads the frame, and only where the material has anisotropy). */
static PBRVIZ_FN REAL3 layer_tangent(REAL3 N, REAL3 T)
{
    REAL3 c = r3_cross(N, T);
    REAL z = (REAL)(0.0f);
    REAL3 any = r3_where(fabs(N.x) < 0.5f, r3(z, -N.z, N.y), r3(-N.z, z, N.x));
    return r3_where(r3_dot(c, c) > PBRVIZ_LEN2_MIN, T, any);
}

/* shade_point for a layered material q: the same lights, shadows and ambient term
 * (the base's albedo x ao, as shade_point), f_r = eval_layered(L, V, N, T). */
PBRVIZ_FN REAL3 shade_point_layered(REAL3 P, REAL3 N, REAL3 T, REAL3 cam, MaterialParams m, LayerParams q,
                                    REAL3 ambient, global const float* lights, int n_lights,
                                    LIGHT_LIST_SPACE const int* light_index,
                                    SHADOW_VIS_SPACE const SHADOW_VIS_T* vis)
{
    REAL3 V = r3_normalize(r3_sub(cam, P));
    REAL3 Tn = layer_tangent(N, T);
    REAL3 Lo = r3_splat(0.0f);
#ifdef N_LIGHTS
#pragma unroll
    for (int li = 0; li < N_LIGHTS; ++li) {
#else
    for (int li = 0; li < n_lights; ++li) {
#endif
        int gi = CULL_LIGHTS ? light_index[li] : li;
#if SHADOWS && PBRVIZ_WIDTH > 1
        if (!any(vis[li] != 0.0f)) continue;   /* SKIP_SHADOWED */
#endif
        REAL3 L;
        REAL3 radiance = light_incident(lights + gi * LIGHT_STRIDE, P, &L);
#if SHADOWS && PBRVIZ_WIDTH == 1
        radiance = r3_scale(radiance, (REAL)(vis[gi]));  /* 0 when a shadow ray was blocked */
#elif SHADOWS
        radiance = r3_scale(radiance, vis[li]);          /* the W lanes' 0 / 1 for the li-th listed light */
#endif
        REAL D, G; REAL3 F, fb, fc, fs;
        REAL3 f = eval_layered(L, V, N, Tn, m, q, &D, &G, &F, &fb, &fc, &fs);
        Lo = r3_add(Lo, r3_scale(r3_mul(f, radiance), shading_cosine(r3_dot(N, L))));
    }
    REAL amb = (MODEL_KIND == KIND_MICROFACET) ? m.ao : m.ambient;
    return r3_add(Lo, r3_scale(r3_mul(ambient, m.albedo), amb));
}

/* A pixel of layered material id: its tangent by the material's rule (T: the pixel's own,
 * or 0), then shade_point_layered -- the one call of shade_kernel, shade_wide_kernel and
 * frame.cl's fused pass (which has no per-pixel tangents: spheres' and planes' rules only). */
#if PBRVIZ_WIDTH == 1
#define LAYER_ID int
#else
#define LAYER_ID IDX
#endif
static PBRVIZ_FN REAL3 shade_layered_pixel(REAL3 P, REAL3 N, REAL3 T, LAYER_ID id, global const float* layers,
                                           global const float* tangent_rules, REAL3 cam, MaterialParams m, REAL3 ambient,
                                           global const float* lights, int n_lights,
                                           LIGHT_LIST_SPACE const int* light_index,
                                           SHADOW_VIS_SPACE const SHADOW_VIS_T* vis)
{
#if MODEL_ANISO
    REAL3 axis;
    REAL rule = load_tangent_rule(tangent_rules, id, &axis);
    T = rule_tangent(N, T, rule, axis);
#endif
    return shade_point_layered(P, N, T, cam, m, load_layer(layers, id), ambient, lights, n_lights,
                               light_index, vis);
}
#endif

/* Exposure and tone map, as compiled: display_color before its encode. */
static inline PBRVIZ_FN REAL3 display_tonemap(REAL3 c, REAL exposure)
{
    REAL3 x = r3_scale(c, exposure);
    if (TONEMAP == TONEMAP_REINHARD) x = tonemap_reinhard(x);
    else if (TONEMAP == TONEMAP_ACES) x = tonemap_aces(x);
    return x;
}

/* Tone map + encode one linear colour, as compiled. */
PBRVIZ_FN REAL3 display_color(REAL3 c, REAL exposure, REAL inv_gamma)
{
    REAL3 x = display_tonemap(c, exposure);
    return (ENCODING == ENCODING_SRGB) ? encode_srgb(x) : encode_gamma(x, inv_gamma);
}

#if PBRVIZ_WIDTH == 1
/* One pixel per work-item, AoS G-buffer: the general kernel (any light list,
 * shadows), also the "generic" path the benchmark compares against. */
__kernel void shade_kernel(global const float* pos, global const float* nrm,
                           global const int* mat_id, int n_pix,
                           global const float* frame, global const float* lights, int n_lights,
                           global const float* materials, global const uchar* vis,
                           global float* linear_out, global uchar* rgb8_out
#if defined(LAYERED) && LAYERED
                           , global const float* layers, global const float* tangent_rules,
                           global const float* tangents
#endif
                           )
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
#if defined(LAYERED) && LAYERED
    float3 c = shade_layered_pixel(vload3(i, pos), vload3(i, nrm),
                                   LAYER_TANGENTS ? vload3(i, tangents) : (float3)(0.0f), id, layers, tangent_rules,
                                   vload3(0, frame), m, vload3(1, frame), lights, n_lights,
                                   mat_id /* unused */, vis + (SHADOWS ? i * n_lights : 0));
#else
    float3 c = shade_point(vload3(i, pos), vload3(i, nrm), vload3(0, frame), m,
                           vload3(1, frame), lights, n_lights, mat_id /* unused */,
                           vis + (SHADOWS ? i * n_lights : 0));
#endif
    vstore3(c, i, linear_out);
    vstore3(quantize8(display_color(c, frame[9], frame[10])), i, rgb8_out);
}
#endif
