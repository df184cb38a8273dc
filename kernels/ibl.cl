/* ibl.cl -- image-based lighting: sampling, the Monte Carlo reference, the split sum
 * and its precomputation (twins: pbrviz/ibl/ibl_np.py).
 *
 * Per pixel (PBRVIZ_WIDTH 1), except the split sum (its lookups, sh9_irradiance,
 * ibl_split_sum), which is written in REAL / REAL3 for any width: frame.cl
 * includes this file at 8 or 16 pixels per work-item. Directions are world space unless named
 * *_local (the shading frame of onb(): z = n). The environment mapping is
 * envmap.cl's; f_r is brdf.cl's eval_model (so every model works here).
 *
 * Sources: Heitz 2018 "Sampling the GGX Distribution of Visible Normals"
 * (JCGT 7(4)); Karis 2013 "Real Shading in Unreal Engine 4" (split sum,
 * prefiltering); GPU Gems 3 ch. 20 (filtered importance sampling: mip level
 * from the sample's solid angle); Ramamoorthi & Hanrahan 2001 (SH-9
 * irradiance); Fdez-Aguera 2019 (multiple scattering for the split sum);
 * Duff et al. 2017 "Building an Orthonormal Basis, Revisited" (onb).
 */
#ifndef PBRVIZ_IBL_CL
#define PBRVIZ_IBL_CL
#include "brdf.cl"
#include "envmap.cl"

#if PBRVIZ_WIDTH == 1
#include "raycast.cl"        /* the reference's visibility: raycast.cl's shadow-ray test */

/* What a reference sample may hit on its way to the environment: the scene's
 * spheres, planes and BVH (raycast.cl's layouts; HAS_SPHERES / HAS_PLANES /
 * HAS_MESH compile them in), rays from ro = P + offset N (the shadow rays'
 * offset, pbrviz.render.shadows.shadow_offset). active 0: nothing is tested. */
typedef struct {
    float3 ro;
    int active, n_spheres, n_planes;
    global const float4* spheres;
    global const float4* planes;
    global const float4* nodes;
    global const float4* tris;
#if HAS_ALPHA_MASK && HAS_MESH                  /* masked texels block no sample (raycast.cl) */
    global const float* mask_uv;
    global const int* mask_tri_mat;
    global const float* mask_mat;
    global const int* mask_tex;
    global const float4* mask_texels;
    global const int* mask_levels;
#define OCC_MASK_ARGS , occ->mask_uv, occ->mask_tri_mat, occ->mask_mat, occ->mask_tex, occ->mask_texels, \
    occ->mask_levels
#else
#define OCC_MASK_ARGS
#endif
} Occluders;

/* 1 when the ray from occ->ro along l reaches the environment (nothing in the way) */
static int sample_visible(const Occluders* occ, float3 l)
{
    if (!occ->active) return 1;
    return unoccluded(occ->ro, l, INFINITY, occ->n_spheres, occ->spheres, occ->n_planes, occ->planes,
                      occ->nodes, occ->tris OCC_MASK_ARGS);
}

/* The reference kernels' occluders of the pixel at P (normal N), from their arguments. */
static Occluders make_occluders(float3 P, float3 N, float offset, int occlusion, int n_spheres,
                                global const float4* spheres, int n_planes, global const float4* planes,
                                global const float4* nodes, global const float4* tris MASK_PARAMS)
{
    Occluders occ;
    occ.ro = P + offset * N;
    occ.active = occlusion;
    occ.n_spheres = n_spheres; occ.n_planes = n_planes;
    occ.spheres = spheres; occ.planes = planes; occ.nodes = nodes; occ.tris = tris;
#if HAS_ALPHA_MASK && HAS_MESH
    occ.mask_uv = mask_uv; occ.mask_tri_mat = mask_tri_mat; occ.mask_mat = mask_mat;
    occ.mask_tex = mask_tex; occ.mask_texels = mask_texels; occ.mask_levels = mask_levels;
#endif
    return occ;
}

/* ---------------------------------------------------------------- random numbers */

/* PCG-RXS-M-XS 32-bit hash (Jarzynski & Olano 2020, "Hash Functions for GPU Rendering"). */
uint pcg_hash(uint x)
{
    uint state = x * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

/* A uniform number in [0, 1) from (seed, pixel, dimension): 24 bits, exact in float. */
float rand_u01(uint seed, uint pixel, uint dim)
{
    uint h = pcg_hash(seed ^ pcg_hash(pixel ^ pcg_hash(dim + 2654435769u)));
    return (float)(h >> 8) * (1.0f / 16777216.0f);
}

/* Van der Corput radical inverse in base 2 (24 bits). */
float radical_inverse2(uint i)
{
    i = (i << 16) | (i >> 16);
    i = ((i & 0x00ff00ffu) << 8) | ((i & 0xff00ff00u) >> 8);
    i = ((i & 0x0f0f0f0fu) << 4) | ((i & 0xf0f0f0f0u) >> 4);
    i = ((i & 0x33333333u) << 2) | ((i & 0xccccccccu) >> 2);
    i = ((i & 0x55555555u) << 1) | ((i & 0xaaaaaaaau) >> 1);
    return (float)(i >> 8) * (1.0f / 16777216.0f);
}

/* Sample k of n of a pixel: (k + 1/2)/n, the radical inverse and the golden-ratio point,
 * each under one of the pixel's Cranley-Patterson shifts s[0..4] (rand_u01 of dimensions
 * 0-4), as the reference kernels draw them. */
static void shifted_sample(int k, int n, const float* s, float* u)
{
    float a = ((float)k + 0.5f) / (float)n;
    float b = radical_inverse2((uint)k);
    float g = (float)k * 0.6180339887498949f;
    u[0] = a + s[0]; u[0] -= floor(u[0]);
    u[1] = b + s[1]; u[1] -= floor(u[1]);
    u[2] = g + s[2]; u[2] -= floor(u[2]);
    u[3] = a + s[3]; u[3] -= floor(u[3]);
    u[4] = b + s[4]; u[4] -= floor(u[4]);
}

/* ---------------------------------------------------------------- frames, sampling */

/* Duff et al. 2017: t, b with (t, b, n) right-handed orthonormal. */
static void onb(float3 n, float3* t, float3* b)
{
    float s = copysign(1.0f, n.z);
    float a = -1.0f / (s + n.z);
    float c = n.x * n.y * a;
    *t = (float3)(1.0f + s * n.x * n.x * a, s * c, -s * n.x);
    *b = (float3)(c, s + n.y * n.y * a, -n.y);
}

/* Heitz 2018: a GGX visible normal for wo_local (z up, wo_local.z > 0), isotropic alpha. */
float3 sample_ggx_vndf(float3 wo_local, float alpha, float u1, float u2)
{
    float3 vh = normalize((float3)(alpha * wo_local.x, alpha * wo_local.y, wo_local.z));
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
    return normalize((float3)(alpha * nh.x, alpha * nh.y, fmax(nh.z, 0.0f)));
}

/* Solid-angle pdf of l reflected about a VNDF-sampled h: G1(v) D(h) / (4 NoV) (VoH > 0). */
float pdf_ggx_vndf(float NoV, float NoH, float sin2_h, float alpha)
{
    return G1_smith_ggx(NoV, alpha) * D_ggx(NoH, sin2_h, alpha) / (4.0f * NoV);
}

/* The BRDF strategy's lobe choice and width for material m (the reference's only tuning). */
static float sampling_alpha(MaterialParams m)
{
    if (MODEL_KIND != KIND_MICROFACET)  /* a GGX about as wide as the Phong lobe */
        return sqrt(2.0f / (m.shininess + 2.0f));
    return m.alpha_d;
}

static float sampling_p_spec(MaterialParams m)
{
    if (MODEL_KIND != KIND_MICROFACET) return 0.5f;
    if (MODEL_DIFFUSE == DIFFUSE_NONE) return 1.0f;
    return 1.0f - 0.5f * (1.0f - m.metallic);
}

/* Solid-angle pdf of the BRDF strategy (specular VNDF with probability p_spec, else cosine). */
float brdf_strategy_pdf(float3 N, float3 V, float3 l, float alpha, float p_spec)
{
    float NoL = dot(N, l), NoV = dot(N, V);
    if (!(NoL > 0.0f) || !(NoV > 0.0f)) return 0.0f;
    float3 hs = l + V;
    float3 h = normalize(hs);
    float NoH = dot(N, h), VoH = dot(V, h);
    float3 nxh = cross(N, h);
    float spec = (VoH > 0.0f && NoH > 0.0f) ? pdf_ggx_vndf(NoV, NoH, dot(nxh, nxh), alpha) : 0.0f;
    return p_spec * spec + (1.0f - p_spec) * NoL * PBRVIZ_INV_PI;
}

/* ---------------------------------------------------------------- environment sampling */

/* cdf_marg: H + 1 row CDF (0 .. 1) of luminance x sin(theta); cdf_cond: per row W + 1 column CDF. */
static int cdf_find(global const float* cdf, int n, float u)
{
    int lo = 0, hi = n - 1;               /* first i in [0, n) with cdf[i + 1] > u */
    while (lo < hi) {
        int mid = (lo + hi) >> 1;
        if (cdf[mid + 1] <= u) lo = mid + 1; else hi = mid;
    }
    return lo;
}

/* A direction drawn from the map's luminance x sin(theta), and its solid-angle pdf. */
float3 env_sample(global const float* cdf_marg, global const float* cdf_cond, int width, int height,
                  global const float* frame, float u1, float u2, float* pdf_out)
{
    int row = cdf_find(cdf_marg, height, u1);
    float pr = cdf_marg[row + 1] - cdf_marg[row];
    global const float* cc = cdf_cond + row * (width + 1);
    int col = cdf_find(cc, width, u2);
    float pc = cc[col + 1] - cc[col];
    float fv = clamp((u1 - cdf_marg[row]) / pr, 0.0f, 1.0f);
    float fu = clamp((u2 - cc[col]) / pc, 0.0f, 1.0f);
    float v = ((float)row + fv) / (float)height;
    float u = ((float)col + fu) / (float)width;
    float st = fmax(sin(PBRVIZ_PI * v), 1.0e-7f);  /* a pole: the pdf is large, not infinite */
    *pdf_out = pr * pc * (float)(width * height) / (2.0f * PBRVIZ_PI * PBRVIZ_PI * st);
    return env_uv_to_dir(u, v, frame);
}

/* The solid-angle pdf with which env_sample draws direction l. */
float env_pdf(global const float* cdf_marg, global const float* cdf_cond, int width, int height,
              global const float* frame, float3 l)
{
    float2 uv = env_dir_to_uv(l, frame);
    int row = min((int)(uv.y * (float)height), height - 1);
    int col = min((int)(uv.x * (float)width), width - 1);
    float pr = cdf_marg[row + 1] - cdf_marg[row];
    global const float* cc = cdf_cond + row * (width + 1);
    float pc = cc[col + 1] - cc[col];
    float st = fmax(sin(PBRVIZ_PI * uv.y), 1.0e-7f);
    return pr * pc * (float)(width * height) / (2.0f * PBRVIZ_PI * PBRVIZ_PI * st);
}

/* ---------------------------------------------------------------- the Monte Carlo reference */

static float3 mis_term(float3 N, float3 V, MaterialParams m, float3 l, float pdf_other, float pdf_self_known,
                       int self_is_env, global const float* env, int width, int height,
                       global const float* frame, global const float* cdf_marg,
                       global const float* cdf_cond, int env_sampling, float alpha, float p_spec,
                       const Occluders* occ)
{
    float NoL = dot(N, l);
    if (!(NoL > 0.0f)) return (float3)(0.0f);
    float pb = self_is_env ? brdf_strategy_pdf(N, V, l, alpha, p_spec) : pdf_self_known;
    float pe = self_is_env ? pdf_self_known
             : (env_sampling ? env_pdf(cdf_marg, cdf_cond, width, height, frame, l) : 0.0f);
    float denom = pb + pe;
    if (!(denom > 0.0f) || !isfinite(denom)) return (float3)(0.0f);
    /* blocked by the scene: the sample sees no environment (its pdfs, and so the
     * MIS weights of both strategies, are those of the unoccluded integrand) */
    if (!sample_visible(occ, l)) return (float3)(0.0f);
    float D, G; float3 F;
    float3 f = eval_model(l, V, N, m, &D, &G, &F);
    float3 Le = env_lookup(env, width, height, frame, l);
    return f * Le * (NoL / denom);
}

/* One sample of each strategy (BRDF: u1, u2 place it, u3 picks the lobe; environment:
 * u4, u5), combined by the balance heuristic (Veach & Guibas 1995, "Optimally
 * Combining Sampling Techniques for Monte Carlo Rendering"; Veach 1997 ch. 9):
 * sum of V(l) f L cos / (p_brdf + p_env), V(l) = 0 where occ blocks the sample. */
float3 ibl_reference_estimate(float3 N, float3 V, MaterialParams m, global const float* env,
                              int width, int height, global const float* frame,
                              global const float* cdf_marg, global const float* cdf_cond,
                              int env_sampling, float u1, float u2, float u3, float u4, float u5,
                              const Occluders* occ)
{
    float NoV = dot(N, V);
    if (!(NoV > 0.0f)) return (float3)(0.0f);
    float alpha = sampling_alpha(m);
    float p_spec = sampling_p_spec(m);
    float3 t, b;
    onb(N, &t, &b);
    float3 wo = (float3)(dot(V, t), dot(V, b), NoV);
    float3 ll;
    if (u3 < p_spec) {
        float3 h = sample_ggx_vndf(wo, alpha, u1, u2);
        ll = 2.0f * dot(wo, h) * h - wo;
    } else {
        float r = sqrt(u1), phi = 2.0f * PBRVIZ_PI * u2;
        ll = (float3)(r * cos(phi), r * sin(phi), sqrt(fmax(1.0f - u1, 0.0f)));
    }
    float3 l1 = normalize(ll.x * t + ll.y * b + ll.z * N);
    float3 out = mis_term(N, V, m, l1, 0.0f, brdf_strategy_pdf(N, V, l1, alpha, p_spec), 0,
                          env, width, height, frame, cdf_marg, cdf_cond, env_sampling, alpha, p_spec, occ);
    if (env_sampling) {
        float pe;
        float3 l2 = env_sample(cdf_marg, cdf_cond, width, height, frame, u4, u5, &pe);
        out += mis_term(N, V, m, l2, 0.0f, pe, 1, env, width, height, frame, cdf_marg, cdf_cond,
                        env_sampling, alpha, p_spec, occ);
    }
    return out;
}

/* ---------------------------------------------------------------- precomputation */

/* GGX-prefiltered radiance toward R (n = v = R, Karis 2013), n_samples Hammersley
 * points, each read at the mip level of its solid angle (GPU Gems 3, 20.4);
 * mips = the map and its 2x2 box reductions, mip_info = (offset, width, height) each. */
float3 prefilter_texel(global const float* mips, global const int* mip_info, int n_mips,
                       global const float* frame, float3 R, float alpha, int n_samples)
{
    float3 t, b;
    onb(R, &t, &b);
    float3 sum = (float3)(0.0f);
    float wsum = 0.0f;
    float a2 = alpha * alpha;
    /* solid angle of one texel of the finest map (its mean: 4 pi / (W H)) */
    float omega_p = 4.0f * PBRVIZ_PI / (float)(mip_info[1] * mip_info[2]);
    for (int i = 0; i < n_samples; ++i) {
        float u1 = ((float)i + 0.5f) / (float)n_samples;
        float u2 = radical_inverse2((uint)i);
        float c2 = (1.0f - u1) / (1.0f + (a2 - 1.0f) * u1);   /* cos^2 theta_h of D cos sampling */
        float ch = sqrt(c2), sh = sqrt(fmax(1.0f - c2, 0.0f));
        float phi = 2.0f * PBRVIZ_PI * u2;
        float3 h = sh * cos(phi) * t + sh * sin(phi) * b + ch * R;
        float VoH = dot(R, h);
        float3 l = 2.0f * VoH * h - R;
        float NoL = dot(R, l);
        if (!(NoL > 0.0f)) continue;
        float D = D_ggx(ch, sh * sh, alpha);
        float omega_s = 4.0f / (fmax(D, 1.0e-30f) * (float)n_samples);  /* 1 / (n pdf), pdf = D / 4 */
        float lod = clamp(0.5f * log2(omega_s / omega_p) + 1.0f, 0.0f, (float)(n_mips - 1));
        int k0 = (int)floor(lod);
        int k1 = min(k0 + 1, n_mips - 1);
        float fk = lod - (float)k0;
        float3 c0 = env_lookup(mips + 3 * mip_info[3 * k0], mip_info[3 * k0 + 1], mip_info[3 * k0 + 2], frame, l);
        float3 c1 = env_lookup(mips + 3 * mip_info[3 * k1], mip_info[3 * k1 + 1], mip_info[3 * k1 + 2], frame, l);
        sum += (c0 + (c1 - c0) * fk) * NoL;
        wsum += NoL;
    }
    return sum / fmax(wsum, 1.0e-30f);
}

/* Irradiance E(n) = sum over texels of L max(0, n.l) dOmega (a direct convolution). */
float3 irradiance_texel(global const float* env, int width, int height, global const float* frame,
                        float3 n)
{
    float3 sum = (float3)(0.0f);
    float dphi = 2.0f * PBRVIZ_PI / (float)width;
    for (int row = 0; row < height; ++row) {
        float v = ((float)row + 0.5f) / (float)height;
        float domega = dphi * (cos(PBRVIZ_PI * (float)row / (float)height)
                               - cos(PBRVIZ_PI * (float)(row + 1) / (float)height));
        float3 acc = (float3)(0.0f);
        for (int col = 0; col < width; ++col) {
            float3 l = env_uv_to_dir(((float)col + 0.5f) / (float)width, v, frame);
            acc += vload3(row * width + col, env) * fmax(dot(n, l), 0.0f);
        }
        sum += acc * domega;
    }
    return sum;
}

#endif /* PBRVIZ_WIDTH == 1 */

/* ---------------------------------------------------------------- the split sum */

/* log and cbrt at every width as PoCL's 16-wide built-ins (as envmap.cl's env_acos:
 * its scalar and 16-wide forms differ in the last bit) */
#if PBRVIZ_INLINE_BUILTINS && PBRVIZ_WIDTH == 1
static inline PBRVIZ_FN float ibl_log(float x) { return log((float16)(x)).s0; }
static inline PBRVIZ_FN float ibl_cbrt(float x) { return cbrt((float16)(x)).s0; }
#elif PBRVIZ_INLINE_BUILTINS && PBRVIZ_WIDTH == 8
static inline PBRVIZ_FN float8 ibl_log(float8 x) { return log((float16)(x, x)).lo; }
static inline PBRVIZ_FN float8 ibl_cbrt(float8 x) { return cbrt((float16)(x, x)).lo; }
#else
#define ibl_log log
#define ibl_cbrt cbrt
#endif

/* one (A, B) node of the table per pixel: node i * size + j */
#if PBRVIZ_WIDTH == 1
#define TABLE_NODE(t, n, A, B) { float2 ab_ = vload2(n, t); A = ab_.x; B = ab_.y; }
#else
#define TABLE_NODE(t, n, A, B) { RINT n2_ = 2 * (n); A = ENV_GATHER(t, n2_, 0); B = ENV_GATHER(t, n2_, 1); }
#endif

/* The table read at any width (brdf_table_lookup's body, for W pixels at once). */
static PBRVIZ_FN void table_ab(global const float* table, int size, REAL mu, REAL roughness, REAL* A, REAL* B)
{
    REAL r = fmin(fmax(roughness, PBRVIZ_IBL_TABLE_R_MIN), 1.0f);   /* fmax: NaN -> the edge */
    REAL m = fmin(fmax(mu, PBRVIZ_IBL_MU_MIN), 1.0f);
    REAL c = PBRVIZ_IBL_TABLE_MU_WARP * r * r;
    float n1 = (float)(size - 1);
    REAL x = clamp(ibl_log((m + c) / (PBRVIZ_IBL_MU_MIN + c)) / ibl_log((1.0f + c) / (PBRVIZ_IBL_MU_MIN + c)) * n1,
                   0.0f, n1);
    REAL y = clamp(ibl_cbrt((r - PBRVIZ_IBL_TABLE_R_MIN) / (1.0f - PBRVIZ_IBL_TABLE_R_MIN)) * n1, 0.0f, n1);
    RINT i0 = min(ENV_INT(x), size - 2), j0 = min(ENV_INT(y), size - 2);
    REAL fx = x - ENV_FLOAT(i0), fy = y - ENV_FLOAT(j0);
    REAL a00, b00, a10, b10, a01, b01, a11, b11;
    TABLE_NODE(table, i0 * size + j0, a00, b00);
    TABLE_NODE(table, (i0 + 1) * size + j0, a10, b10);
    TABLE_NODE(table, i0 * size + j0 + 1, a01, b01);
    TABLE_NODE(table, (i0 + 1) * size + j0 + 1, a11, b11);
    REAL ax = a00 * (1.0f - fx) + a10 * fx, bx = b00 * (1.0f - fx) + b10 * fx;
    REAL ay = a01 * (1.0f - fx) + a11 * fx, by = b01 * (1.0f - fx) + b11 * fx;
    *A = ax * (1.0f - fy) + ay * fy;
    *B = bx * (1.0f - fy) + by * fy;
}

#if PBRVIZ_WIDTH == 1
/* Bilinear (A, B) of the BRDF table [mu][roughness][2] (size x size nodes): rows uniform in
 * log((mu + c) / (mu_min + c)), c = WARP r^2, columns uniform in cbrt((r - r_min) / (1 - r_min)),
 * mu and r clamped to the table (pbrviz/ibl/table.py: table_coords, the one layout rule).
 * The one table read of every split-sum path: table_ab above is its body, written once for
 * every width (frame.cl includes this file at 8 or 16 pixels per work-item). */
float2 brdf_table_lookup(global const float* table, int size, float mu, float roughness)
{
    float A, B;
    table_ab(table, size, mu, roughness, &A, &B);
    return (float2)(A, B);
}
#endif

/* the smallest lane of v (v itself per pixel) */
static PBRVIZ_FN int lanes_min(RINT v)
{
#if PBRVIZ_WIDTH == 1
    return v;
#else
#if PBRVIZ_WIDTH == 16
    int8 h8 = min(v.lo, v.hi);
#else
    int8 h8 = v;
#endif
    int4 h4 = min(h8.lo, h8.hi);
    int2 h2 = min(h4.lo, h4.hi);
    return min(h2.x, h2.y);
#endif
}

/* Irradiance from 9 SH coefficients (sh: 9 RGB triples, l = 0..2 in the order
 * Y00, Y1-1, Y10, Y11, Y2-2, Y2-1, Y20, Y21, Y22 over the map's local axes),
 * each band convolved with the clamped cosine (pi, 2pi/3, pi/4). */
PBRVIZ_FN REAL3 sh9_irradiance(REAL3 n, global const float* sh, global const float* frame)
{
    REAL3 d = env_to_local(n, frame);
    REAL x = d.x, y = d.y, z = d.z;
    float A0 = PBRVIZ_PI, A1 = 2.0f * PBRVIZ_PI / 3.0f, A2 = PBRVIZ_PI / 4.0f;
    REAL Y[9] = {(REAL)(0.282094792f), 0.488602512f * y, 0.488602512f * z, 0.488602512f * x,
                 1.092548431f * x * y, 1.092548431f * y * z, 0.315391565f * (3.0f * z * z - 1.0f),
                 1.092548431f * x * z, 0.546274215f * (x * x - y * y)};
    float A[9] = {A0, A1, A1, A1, A2, A2, A2, A2, A2};
    REAL3 e = r3_splat(0.0f);
    for (int k = 0; k < 9; ++k) e = r3_add(e, r3_scale(r3_from(vload3(k, sh)), A[k] * Y[k]));
    return r3(fmax(e.x, 0.0f), fmax(e.y, 0.0f), fmax(e.z, 0.0f));
}

/* Prefiltered radiance toward R at roughness r: levels k = 0 .. n-1 hold r_k = k / (n - 1),
 * read at the two nearest levels and mixed by alpha = r^2 (the lobe's width), not by r
 * (level_info = (offset, width, height) each; offsets count texels per pixel, cells
 * at 8 or 16 pixels: envmap.cl's env_cell). R's (u, v) is found once; a W-wide group
 * reads each level pair its pixels need (one pair inside an object). */
PBRVIZ_FN REAL3 prefiltered_lookup(global const float* levels, global const int* level_info, int n_levels,
                         global const float* frame, REAL3 R, REAL roughness)
{
    REAL rr = clamp(roughness, 0.0f, 1.0f);
    REAL lod = rr * (float)(n_levels - 1);
    RINT k0 = min(ENV_INT(lod), n_levels - 1);
    RINT k1 = min(k0 + 1, n_levels - 1);
    REAL r0 = ENV_FLOAT(k0) / (float)(n_levels - 1), r1 = ENV_FLOAT(k1) / (float)(n_levels - 1);
    REAL fk = where(k1 > k0, (rr * rr - r0 * r0) / (r1 * r1 - r0 * r0), (REAL)(0.0f));
    REAL u, v;
    env_uv(R, frame, &u, &v);
    REAL3 c0, c1;
#if PBRVIZ_WIDTH == 1
    int q0 = k0, q1 = k1;
#else
    c0 = r3_splat(0.0f); c1 = r3_splat(0.0f);
    RINT todo = (RINT)(-1);
    while (any(todo)) {
        int q0 = lanes_min(select((RINT)(n_levels), k0, todo));
        int q1 = min(q0 + 1, n_levels - 1);
        RINT here = k0 == q0;
#endif
        REAL3 a0 = env_bilinear(levels + ENV_TEXEL_STRIDE * level_info[3 * q0], level_info[3 * q0 + 1],
                                level_info[3 * q0 + 2], u, v);
        REAL3 a1 = env_bilinear(levels + ENV_TEXEL_STRIDE * level_info[3 * q1], level_info[3 * q1 + 1],
                                level_info[3 * q1 + 2], u, v);
#if PBRVIZ_WIDTH == 1
        c0 = a0; c1 = a1;
#else
        c0 = r3_where(here, a0, c0);
        c1 = r3_where(here, a1, c1);
        todo &= ~here;
    }
#endif
    return r3_add(c0, r3_scale(r3_sub(c1, c0), fk));
}

/* Split-sum radiance toward V: prefiltered(R, r) (F0 A + f90 B) + kD albedo / pi E(n).
 * irr_mode 0: E from the irradiance map irr (irr_width x irr_height); 1: from the SH-9 sh.
 * ms 1: Fdez-Aguera 2019 multiple scattering (Ess = A + B, Favg = F0 + (1 - F0) / 21).
 * Any width (the per-pixel split_sum_kernel and the fused frame). */
PBRVIZ_FN REAL3 ibl_split_sum(REAL3 N, REAL3 V, MaterialParams m, global const float* levels,
                    global const int* level_info, int n_levels, global const float* table,
                    int table_size, global const float* irr, int irr_width, int irr_height,
                    global const float* sh, global const float* frame, int irr_mode, int ms)
{
    REAL NoV = clamp(r3_dot(N, V), PBRVIZ_IBL_MU_MIN, 1.0f);  /* a silhouette pixel reads the table's edge */
    REAL r = sqrt(m.alpha_d);
    REAL3 R = r3_sub(r3_scale(N, 2.0f * r3_dot(N, V)), V);
    REAL A, B;
    table_ab(table, table_size, NoV, r, &A, &B);
    REAL3 f0 = m.f0, f90 = m.f90;
    if (MODEL_F != F_SCHLICK) { f0 = model_fresnel((REAL)(1.0f), m); f90 = r3_splat(1.0f); }
    REAL3 fss = r3_add(r3_scale(f0, A), r3_scale(f90, B));
    REAL3 spec_w = fss;
    REAL3 diff_w;
    REAL kd = 1.0f - m.metallic;
    if (ms) {
        REAL ess = A + B;
        REAL3 favg = r3_add(f0, r3_div(r3_sub(r3_splat(1.0f), f0), r3_splat(21.0f)));
        REAL3 fms = r3_div(r3_mul(fss, favg), r3_sub(r3_splat(1.0f), r3_scale(favg, 1.0f - ess)));
        spec_w = r3_add(fss, r3_scale(fms, 1.0f - ess));
        diff_w = r3_scale(r3_sub(r3_splat(1.0f), spec_w), kd);
    } else if (MODEL_DIFFUSE == DIFFUSE_SEED) {
        /* LearnOpenGL's fresnelSchlickRoughness(NoV, F0, r) for kD */
        REAL p5 = pow5(1.0f - NoV);
        REAL3 fr = r3_add(f0, r3_scale(r3_sub(r3(fmax(1.0f - r, f0.x), fmax(1.0f - r, f0.y), fmax(1.0f - r, f0.z)),
                                              f0), p5));
        diff_w = r3_scale(r3_sub(r3_splat(1.0f), fr), kd);
    } else {
        diff_w = r3_splat(kd);
    }
    if (MODEL_DIFFUSE == DIFFUSE_NONE) diff_w = r3_splat(0.0f);
    REAL3 spec = r3_mul(prefiltered_lookup(levels, level_info, n_levels, frame, R, r), spec_w);
    REAL3 E = irr_mode ? sh9_irradiance(N, sh, frame) : env_lookup(irr, irr_width, irr_height, frame, N);
    return r3_add(spec, r3_mul(r3_scale(r3_mul(diff_w, m.albedo), PBRVIZ_INV_PI), E));
}

#if PBRVIZ_WIDTH == 1
/* ---------------------------------------------------------------- launch wrappers */

/* one output texel of a prefiltered level (the map's own frame) */
__kernel void prefilter_kernel(global const float* mips, global const int* mip_info, int n_mips,
                               global const float* frame, int out_w, int out_h, float alpha,
                               int n_samples, global float* out)
{
    int i = get_global_id(0);
    if (i >= out_w * out_h) return;
    int row = i / out_w, col = i - row * out_w;
    float3 R = env_uv_to_dir(((float)col + 0.5f) / (float)out_w, ((float)row + 0.5f) / (float)out_h, frame);
    vstore3(prefilter_texel(mips, mip_info, n_mips, frame, R, alpha, n_samples), i, out);
}

__kernel void irradiance_kernel(global const float* env, int width, int height,
                                global const float* frame, int out_w, int out_h, global float* out)
{
    int i = get_global_id(0);
    if (i >= out_w * out_h) return;
    int row = i / out_w, col = i - row * out_w;
    float3 n = env_uv_to_dir(((float)col + 0.5f) / (float)out_w, ((float)row + 0.5f) / (float)out_h, frame);
    vstore3(irradiance_texel(env, width, height, frame, n), i, out);
}

/* n_samples stratified MIS sample pairs per covered pixel: (u1, u2) and (u4, u5) are
 * Hammersley points (i / n, radical inverse of i), u3 the golden-ratio sequence,
 * each dimension moved by its own per-pixel random shift (Cranley-Patterson) from
 * seed. Writes the mean; independent seeds give independent batches. The samples'
 * rays leave from P + offset N through the scene's geometry (raycast's buffers;
 * occlusion 0: none is tested). */
__kernel void reference_kernel(global const float* pos, global const float* nrm,
                               global const int* mat_id, int n_pix, global const float* cam,
                               global const float* materials, global const float* env,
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
    float3 P = vload3(i, pos), N = vload3(i, nrm);
    float3 V = normalize(vload3(0, cam) - P);
    Occluders occ = make_occluders(P, N, offset, occlusion, n_spheres, spheres, n_planes, planes, nodes,
                                   tris MASK_ARGS);
    /* the random shifts follow the pixel's index in the whole frame, so a tile of it
     * (px_offset: the index of its first pixel) draws the numbers the whole frame draws */
    uint px = (uint)i + px_offset;
    float s[5], u[5];
    for (uint d = 0u; d < 5u; ++d) s[d] = rand_u01(seed, px, d);
    float3 acc = (float3)(0.0f);
    for (int k = 0; k < n_samples; ++k) {
        shifted_sample(k, n_samples, s, u);
        acc += ibl_reference_estimate(N, V, m, env, width, height, frame, cdf_marg, cdf_cond,
                                      env_sampling, u[0], u[1], u[2], u[3], u[4], &occ);
    }
    vstore3(acc / (float)n_samples, i, out);
}

__kernel void split_sum_kernel(global const float* pos, global const float* nrm,
                               global const int* mat_id, int n_pix, global const float* cam,
                               global const float* materials, global const float* levels,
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
    float3 P = vload3(i, pos), N = vload3(i, nrm);
    float3 V = normalize(vload3(0, cam) - P);
    vstore3(ibl_split_sum(N, V, m, levels, level_info, n_levels, table, table_size, irr, irr_width,
                          irr_height, sh, frame, irr_mode, ms), i, out);
}

/* The environment seen through each background pixel: cam[] = position, forward,
 * right, up (3 each), tan(half view angle), aspect, parallel (0/1). */
__kernel void background_kernel(global const int* mat_id, int width, int height,
                                global const float* cam, global const float* env, int env_w,
                                int env_h, global const float* frame, global float* out)
{
    int i = get_global_id(0);
    if (i >= width * height) return;
    if (mat_id[i] >= 0) { vstore3((float3)(0.0f), i, out); return; }
    int row = i / width, col = i - row * width;
    float x = ((float)col + 0.5f) / (float)width * 2.0f - 1.0f;
    float y = 1.0f - ((float)row + 0.5f) / (float)height * 2.0f;
    float3 fwd = vload3(1, cam), right = vload3(2, cam), up = vload3(3, cam);
    float t = cam[12], aspect = cam[13];
    float3 d = (cam[14] > 0.5f) ? fwd : normalize(fwd + (x * t * aspect) * right + (y * t) * up);
    vstore3(env_lookup(env, env_w, env_h, frame, d), i, out);
}

#endif /* PBRVIZ_WIDTH == 1 */

#endif
