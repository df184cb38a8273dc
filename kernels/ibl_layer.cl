/* ibl_layer.cl -- the environment's light on layered materials (anisotropy, clear coat,
 * sheen): the Monte Carlo reference and the split sum (twins: pbrviz/ibl/ibl_layer_np.py).
 *
 * Built only for a frame that has layered materials and an environment light: ibl.cl's
 * programs (every other frame's) do not include this file, so their bytes do not change.
 * It takes ibl.cl's defines plus the layer defines of pbrviz.cl.shade.layered_defines
 * (MODEL_ANISO, MODEL_COAT, MODEL_SHEEN, MODEL_SHEEN_TABLE). Per pixel (PBRVIZ_WIDTH 1).
 *
 * Every pixel has its tangent (the host resolves the materials' tangent rules,
 * pbrviz.render.layered), turned as eval_layered turns it: the frame (tr, b, n) of the
 * anisotropic lobe, with at along tr and ab along b.
 *
 * The reference: f_r is layer.cl's eval_layered (the full layered BRDF). The BRDF sample
 * is one sample of a mixture (u3 picks): the base lobe's anisotropic GGX visible normals
 * (Heitz 2018, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4): the
 * isotropic routine with the view stretched by (at, ab)), the coat's isotropic GGX
 * visible normals, and a cosine lobe (the diffuse and the sheen); its pdf is the
 * mixture's, sum_k p_k pdf_k(l) (the one-sample model, Veach 1997 sec. 9.2.4). That
 * sample and one environment sample are combined by the balance heuristic, as ibl.cl's
 * reference does.
 *
 * The split sum: Filament's indirect light for the standard model (Filament's
 * documentation, "Image based lights": anisotropy, clear coat, sheen): the base's
 * specular read along the reflection about the bent normal (getReflectedVector: n bent
 * toward the anisotropic normal by |a| saturate(5 r), the direction across the longer
 * axis); the sheen as sheen_color E_sheen(NoV) x prefiltered(R, sheen roughness), the base
 * scaled by 1 - max(sheen) E_sheen (E_sheen: the sheen's directional albedo, the table
 * eval_layered reads, standing for Filament's DFG third channel); the coat as
 * Fc prefiltered(R, coat roughness), Fc = coat F_schlick(coat_f0, 1, NoV), the base and
 * the sheen x (1 - Fc) (VTK's coat also x its tint).
 */
#ifndef PBRVIZ_IBL_LAYER_CL
#define PBRVIZ_IBL_LAYER_CL
#include "ibl.cl"
#include "layer.cl"

#if PBRVIZ_WIDTH == 1

/* ---------------------------------------------------------------- anisotropic visible normals */

/* Heitz 2018, Listing 1: a visible normal of the GGX of widths (ax, ay) along the local
 * x and y axes, for wo_local (z up, wo_local.z > 0). ax = ay: sample_ggx_vndf. */
float3 sample_ggx_vndf_aniso(float3 wo_local, float ax, float ay, float u1, float u2)
{
    float3 vh = normalize((float3)(ax * wo_local.x, ay * wo_local.y, wo_local.z));
    float lensq = vh.x * vh.x + vh.y * vh.y;
    float3 t1 = lensq > 0.0f ? (float3)(-vh.y, vh.x, 0.0f) * rsqrt(lensq) : (float3)(1.0f, 0.0f, 0.0f);
    float3 t2 = cross(vh, t1);
    float r = sqrt(u1);
    float phi = 2.0f * PBRVIZ_PI * u2;
    float p1 = r * cos(phi);
    float p2 = r * sin(phi);
    float s = 0.5f * (1.0f + vh.z);
    p2 = (1.0f - s) * sqrt(fmax(1.0f - p1 * p1, 0.0f)) + s * p2;
    float3 nh = p1 * t1 + p2 * t2 + sqrt(fmax(1.0f - p1 * p1 - p2 * p2, 0.0f)) * vh;
    return normalize((float3)(ax * nh.x, ay * nh.y, fmax(nh.z, 0.0f)));
}

/* Solid-angle pdf of l reflected about an anisotropic VNDF sample h:
 * G1(v) D(h) / (4 NoV) (Heitz 2018 eq. 3 and the reflection's Jacobian 1 / (4 v.h)). */
float pdf_ggx_vndf_aniso(float ToV, float BoV, float NoV, float ToH, float BoH, float NoH,
                         float at, float ab)
{
    return G1_smith_ggx_aniso(ToV, BoV, NoV, at, ab) * D_ggx_aniso(ToH, BoH, NoH, at, ab) / (4.0f * NoV);
}

/* ---------------------------------------------------------------- the layered reference */

/* The frame of eval_layered: t made orthogonal to n, turned by the row's rotation. */
static void layer_frame(float3 n, float3 t, LayerParams q, float3* tr, float3* b)
{
    float3 t0 = normalize(t - n * dot(t, n));
    *tr = t0 * q.rot_c + cross(n, t0) * q.rot_s;
    *b = cross(n, *tr);
}

/* The base lobe's GGX widths along (tr, b): the row's (at, ab) where the lobe is
 * anisotropic, else the isotropic alpha (eval_layered's choice). */
static void base_widths(MaterialParams m, LayerParams q, float* at, float* ab)
{
    *at = m.alpha_d; *ab = m.alpha_d;
#if MODEL_ANISO
    if (q.aniso != 0.0f) { *at = q.at; *ab = q.ab; }
#endif
}

/* The mixture's probabilities (the reference's only tuning): the coat's lobe c / 2,
 * the rest split as ibl.cl's BRDF strategy splits it (specular / cosine), the cosine
 * at least 1/4 under a sheen. */
static void layer_mixture(MaterialParams m, LayerParams q, float* p_base, float* p_coat)
{
    float p_spec = sampling_p_spec(m);
#if MODEL_SHEEN != SHEEN_NONE
    if (q.sheen_max > 0.0f) p_spec = fmin(p_spec, 0.75f);
#endif
    float pc = 0.0f;
#if MODEL_COAT != COAT_NONE
    pc = 0.5f * clamp(q.coat, 0.0f, 1.0f);
#endif
    *p_coat = pc;
    *p_base = (1.0f - pc) * p_spec;
}

/* Solid-angle pdf of the mixture: p_base VNDF(at, ab) + p_coat VNDF(coat_alpha)
 * + (1 - p_base - p_coat) cosine, in the frame (tr, b, N). */
float layered_strategy_pdf(float3 N, float3 V, float3 l, float3 tr, float3 b, float at, float ab,
                           float coat_alpha, float p_base, float p_coat)
{
    float NoL = dot(N, l), NoV = dot(N, V);
    if (!(NoL > 0.0f) || !(NoV > 0.0f)) return 0.0f;
    float3 h = normalize(l + V);
    float NoH = dot(N, h), VoH = dot(V, h);
    float pb = 0.0f, pc = 0.0f;
    if (VoH > 0.0f && NoH > 0.0f) {
        pb = pdf_ggx_vndf_aniso(dot(tr, V), dot(b, V), NoV, dot(tr, h), dot(b, h), NoH, at, ab);
        float3 nxh = cross(N, h);
        pc = p_coat > 0.0f ? pdf_ggx_vndf(NoV, NoH, dot(nxh, nxh), coat_alpha) : 0.0f;
    }
    return p_base * pb + p_coat * pc + (1.0f - p_base - p_coat) * NoL * PBRVIZ_INV_PI;
}

/* One term of the balance heuristic: V(l) f_layered L cos / (p_mix + p_env). */
static float3 layered_term(float3 N, float3 V, float3 T, MaterialParams m, LayerParams q, float3 l,
                           float denom, global const float* env, int width, int height,
                           global const float* frame, const Occluders* occ)
{
    float NoL = dot(N, l);
    if (!(NoL > 0.0f) || !(denom > 0.0f) || !isfinite(denom)) return (float3)(0.0f);
    if (!sample_visible(occ, l)) return (float3)(0.0f);
    float D, G; float3 F, fb, fc, fs;
    float3 f = eval_layered(l, V, N, T, m, q, &D, &G, &F, &fb, &fc, &fs);
    return f * env_lookup(env, width, height, frame, l) * (NoL / denom);
}

/* One sample of the mixture (u1, u2 place it, u3 picks base / coat / cosine) and one of
 * the environment (u4, u5), balance heuristic: sum V(l) f L cos / (p_mix + p_env). */
float3 ibl_reference_layered(float3 N, float3 V, float3 T, MaterialParams m, LayerParams q,
                             global const float* env, int width, int height, global const float* frame,
                             global const float* cdf_marg, global const float* cdf_cond, int env_sampling,
                             float u1, float u2, float u3, float u4, float u5, const Occluders* occ)
{
    float NoV = dot(N, V);
    if (!(NoV > 0.0f)) return (float3)(0.0f);
    float3 tr, b;
    layer_frame(N, T, q, &tr, &b);
    float at, ab, p_base, p_coat;
    base_widths(m, q, &at, &ab);
    layer_mixture(m, q, &p_base, &p_coat);
    float3 wo = (float3)(dot(V, tr), dot(V, b), NoV);
    float3 ll;
    if (u3 < p_base) {
        float3 h = sample_ggx_vndf_aniso(wo, at, ab, u1, u2);
        ll = 2.0f * dot(wo, h) * h - wo;
    } else if (u3 < p_base + p_coat) {
        float3 h = sample_ggx_vndf(wo, q.coat_alpha, u1, u2);
        ll = 2.0f * dot(wo, h) * h - wo;
    } else {
        float r = sqrt(u1), phi = 2.0f * PBRVIZ_PI * u2;
        ll = (float3)(r * cos(phi), r * sin(phi), sqrt(fmax(1.0f - u1, 0.0f)));
    }
    float3 l1 = normalize(ll.x * tr + ll.y * b + ll.z * N);
    float pb1 = layered_strategy_pdf(N, V, l1, tr, b, at, ab, q.coat_alpha, p_base, p_coat);
    float pe1 = env_sampling ? env_pdf(cdf_marg, cdf_cond, width, height, frame, l1) : 0.0f;
    float3 out = layered_term(N, V, T, m, q, l1, pb1 + pe1, env, width, height, frame, occ);
    if (env_sampling) {
        float pe2;
        float3 l2 = env_sample(cdf_marg, cdf_cond, width, height, frame, u4, u5, &pe2);
        float pb2 = layered_strategy_pdf(N, V, l2, tr, b, at, ab, q.coat_alpha, p_base, p_coat);
        out += layered_term(N, V, T, m, q, l2, pb2 + pe2, env, width, height, frame, occ);
    }
    return out;
}

/* ---------------------------------------------------------------- the layered split sum */

/* Filament's getReflectedVector with anisotropy: n bent toward the anisotropic normal of
 * the direction across the longer axis (b where at >= ab), by |a| saturate(5 r). */
float3 bent_reflection(float3 N, float3 V, float3 tr, float3 b, float aniso, float at, float ab,
                       float roughness)
{
    float3 dir = at >= ab ? b : tr;
    float3 an = cross(cross(dir, V), dir);
    float k = fabs(aniso) * clamp(5.0f * roughness, 0.0f, 1.0f);
    float3 bn = normalize(N + (an - N) * k);
    return 2.0f * dot(bn, V) * bn - V;
}

/* The split sum of a layered material (ibl_split_sum's base, with the bent reflection,
 * under the sheen and the coat as the file's header says). */
float3 ibl_split_sum_layered(float3 N, float3 V, float3 T, MaterialParams m, LayerParams q,
                             global const float* levels, global const int* level_info, int n_levels,
                             global const float* table, int table_size, global const float* irr,
                             int irr_width, int irr_height, global const float* sh,
                             global const float* frame, int irr_mode, int ms)
{
    float3 base = ibl_split_sum(N, V, m, levels, level_info, n_levels, table, table_size, irr, irr_width,
                                irr_height, sh, frame, irr_mode, ms);
    float NoV = clamp(dot(N, V), PBRVIZ_IBL_MU_MIN, 1.0f);
    float3 R = 2.0f * dot(N, V) * N - V;
#if MODEL_ANISO
    if (q.aniso != 0.0f) {
        /* the base's specular read along the bent reflection instead of R: spec, the split
         * sum of the base without its albedo, is that specular (spec_w prefiltered(R)) alone */
        float3 tr, b;
        layer_frame(N, T, q, &tr, &b);
        float r = sqrt(m.alpha_d);
        float3 Rb = bent_reflection(N, V, tr, b, q.aniso, q.at, q.ab, r);
        MaterialParams m0 = m;
        m0.albedo = (float3)(0.0f);
        float3 spec = ibl_split_sum(N, V, m0, levels, level_info, n_levels, table, table_size, irr,
                                    irr_width, irr_height, sh, frame, irr_mode, ms);
        float3 pR = prefiltered_lookup(levels, level_info, n_levels, frame, R, r);
        float3 pB = prefiltered_lookup(levels, level_info, n_levels, frame, Rb, r);
        float3 ratio = select((float3)(0.0f), pB / pR, pR > (float3)(0.0f));  /* a black R: no specular */
        base += spec * (ratio - 1.0f);
    }
#endif
    float3 sheen = (float3)(0.0f);
#if MODEL_SHEEN != SHEEN_NONE
    if (q.sheen_max > 0.0f) {
        float E = ms_bilinear(SHEEN_E, NoV, q.sheen_r);
        sheen = q.sheen_color * E * prefiltered_lookup(levels, level_info, n_levels, frame, R, q.sheen_r);
        base *= fmax(1.0f - q.sheen_max * E, 0.0f);
    }
#endif
    float3 coat = (float3)(0.0f);
#if MODEL_COAT != COAT_NONE
    if (q.coat > 0.0f) {
        float Fc = q.coat * F_schlick(NoV, (float3)(q.coat_f0), (float3)(1.0f)).x;
        coat = Fc * prefiltered_lookup(levels, level_info, n_levels, frame, R, sqrt(q.coat_alpha));
        base *= 1.0f - Fc;
        sheen *= 1.0f - Fc;
#if MODEL_COAT == COAT_VTK
        base *= q.coat_tint;
#endif
    }
#endif
    return base + sheen + coat;
}

/* ---------------------------------------------------------------- launch wrappers */

/* reference_kernel for layered materials: the same samples, shifts and occlusion, with
 * each pixel's tangent (tan) and its material's layer row (layers). */
__kernel void reference_layered_kernel(global const float* pos, global const float* nrm,
                                       global const float* tan, global const int* mat_id, int n_pix,
                                       global const float* cam, global const float* materials,
                                       global const float* layers, global const float* env,
                                       int width, int height, global const float* frame,
                                       global const float* cdf_marg, global const float* cdf_cond,
                                       int env_sampling, uint seed, int n_samples, uint px_offset,
                                       global float* out,
                                       int occlusion, float offset, int n_spheres, global const float4* spheres,
                                       int n_planes, global const float4* planes,
                                       global const float4* nodes, global const float4* tris MASK_PARAMS)
{
    int i = get_global_id(0);
    if (i >= n_pix) return;
    int id = mat_id[i];
    if (id < 0) { vstore3((float3)(0.0f), i, out); return; }
    MaterialParams m = load_material(materials, id);
    LayerParams q = load_layer(layers, id);
    float3 P = vload3(i, pos), N = vload3(i, nrm), T = vload3(i, tan);
    float3 V = normalize(vload3(0, cam) - P);
    Occluders occ = make_occluders(P, N, offset, occlusion, n_spheres, spheres, n_planes, planes, nodes,
                                   tris MASK_ARGS);
    uint px = (uint)i + px_offset;
    float s[5], u[5];
    for (uint d = 0u; d < 5u; ++d) s[d] = rand_u01(seed, px, d);
    float3 acc = (float3)(0.0f);
    for (int k = 0; k < n_samples; ++k) {
        shifted_sample(k, n_samples, s, u);
        acc += ibl_reference_layered(N, V, T, m, q, env, width, height, frame, cdf_marg, cdf_cond,
                                     env_sampling, u[0], u[1], u[2], u[3], u[4], &occ);
    }
    vstore3(acc / (float)n_samples, i, out);
}

/* split_sum_kernel for layered materials (tan, layers as reference_layered_kernel). */
__kernel void split_sum_layered_kernel(global const float* pos, global const float* nrm,
                                       global const float* tan, global const int* mat_id, int n_pix,
                                       global const float* cam, global const float* materials,
                                       global const float* layers, global const float* levels,
                                       global const int* level_info, int n_levels,
                                       global const float* table, int table_size, global const float* irr,
                                       int irr_width, int irr_height, global const float* sh,
                                       global const float* frame, int irr_mode, int ms, global float* out)
{
    int i = get_global_id(0);
    if (i >= n_pix) return;
    int id = mat_id[i];
    if (id < 0) { vstore3((float3)(0.0f), i, out); return; }
    MaterialParams m = load_material(materials, id);
    float3 P = vload3(i, pos), N = vload3(i, nrm), T = vload3(i, tan);
    float3 V = normalize(vload3(0, cam) - P);
    vstore3(ibl_split_sum_layered(N, V, T, m, load_layer(layers, id), levels, level_info, n_levels, table,
                                  table_size, irr, irr_width, irr_height, sh, frame, irr_mode, ms), i, out);
}

#endif /* PBRVIZ_WIDTH == 1 */
#endif
