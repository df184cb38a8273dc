/* brdf.cl -- the full f_r of every model, composed from the term functions.
 *
 * A model is data (pbrviz.models.BRDFModel); the host compiles this file with
 * its choices as -D defines (MODEL_KIND, MODEL_D, MODEL_G, MODEL_F,
 * MODEL_DIFFUSE, MODEL_HORIZON, MODEL_DENOM), so a kernel contains only the
 * terms its model uses. Each choice is made once, here, as a preprocessor
 * chain that ends in #error (lobe.cl and the shading kernels call eval_model).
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
#include "aniso.cl"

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
#define DIFFUSE_LAYERED 3

#define HORIZON_ZERO 0
#define HORIZON_SEED 1
#define HORIZON_VTK 2
#define HORIZON_FILAMENT 3

#define DENOM_EXACT 0
#define DENOM_SEED 1

/* Every choice below is a preprocessor chain ending in #error: a model code
 * without an implementation fails the build instead of falling back. */
#if !defined(MODEL_KIND) || !defined(MODEL_D) || !defined(MODEL_G) || !defined(MODEL_F) || \
    !defined(MODEL_DIFFUSE) || !defined(MODEL_HORIZON) || !defined(MODEL_DENOM)
#error "brdf.cl needs the model's -D MODEL_* defines (pbrviz.models.BRDFModel.cl_defines)"
#endif
#if (MODEL_DENOM != DENOM_EXACT) && (MODEL_DENOM != DENOM_SEED)
#error "MODEL_DENOM must be DENOM_EXACT or DENOM_SEED"
#endif

/* energy compensation (pbrviz.brdf.multiscatter); BRDFModel.cl_defines gives
 * MODEL_MS and MODEL_MS_TABLE only to models that read the albedo tables */
#define MS_NONE 0
#define MS_KULLA_CONTY 1
#define MS_SCALE 2
#ifndef MODEL_MS
#define MODEL_MS MS_NONE
#endif
#ifndef MODEL_MS_TABLE
#define MODEL_MS_TABLE 0
#endif
#if ((MODEL_MS != MS_NONE) || (MODEL_DIFFUSE == DIFFUSE_LAYERED)) && (MODEL_MS_TABLE == 0)
#error "energy compensation needs an albedo table: -D MODEL_MS_TABLE (BRDFModel.cl_defines)"
#endif
#include "multiscatter.cl"

/* flat material table layout, MAT_STRIDE floats per material (pbrviz.models.MAT_*).
 * A model that reads the albedo tables has its material's E(mu) curve after the 36
 * fields (pbrviz.brdf.multiscatter.row_length): 1 - E at the table's MS_N_MU nodes
 * and the material's roughness, with B beside each node for the layered diffuse. */
#if MODEL_MS_TABLE != 0
#if MODEL_DIFFUSE == DIFFUSE_LAYERED && MODEL_MS != MS_NONE
#define MS_CURVE_STEP 2
#else
#define MS_CURVE_STEP 1
#endif
#define MAT_MS_CURVE 36
#define MAT_STRIDE (MAT_MS_CURVE + MS_N_MU * MS_CURVE_STEP)
#else
#define MAT_STRIDE 36
#endif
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
#define MAT_MS_R 24
#define MAT_MS_KC 25
#define MAT_MS_F0 28
#define MAT_LD_F0 31
#define MAT_LD_F90 32
#define MAT_LD_FMS 33
#define MAT_LD_NORM 34

/* alpha_d is D's alpha (= r^2, clamped). alpha_g is the argument G receives,
 * which the model's alpha_g option picks (pbrviz.models.material_params): alpha
 * for the Smith forms, r itself for VTK's visibility (VTK's a2 = r^2, sic), or
 * Schlick's k for Schlick-GGX ((r + 1)^2 / 8 direct, alpha / 2 IBL). */
typedef struct {
    REAL3 albedo, f0, f90, eta, k;
    REAL metallic, alpha_d, alpha_g, ior, kd, ks, shininess, ambient, ao;
    REAL3 ms_kc, ms_f0;                       /* energy compensation (0 without it) */
    REAL ms_r, ld_f0, ld_f90, ld_fms, ld_norm;
#if MODEL_MS_TABLE != 0
    global const float* ms_tab;               /* the material table and, per pixel, where */
    RINT ms_at;                               /* its row's curve starts (ms_curve) */
#endif
} MaterialParams;

/* The fields of a material row, read with ONE(offset) / THREE(offset): the one
 * list of them, for the scalar load, the shared-row load and the gather. */
#define MATERIAL_FIELDS(m, ONE, THREE) \
    m.albedo = THREE(MAT_ALBEDO); m.f0 = THREE(MAT_F0); m.f90 = THREE(MAT_F90); \
    m.eta = THREE(MAT_ETA); m.k = THREE(MAT_K); \
    m.metallic = ONE(MAT_METALLIC); m.alpha_d = ONE(MAT_ALPHA_D); m.alpha_g = ONE(MAT_ALPHA_G); \
    m.ior = ONE(MAT_IOR); m.kd = ONE(MAT_KD); m.ks = ONE(MAT_KS); \
    m.shininess = ONE(MAT_SHININESS); m.ambient = ONE(MAT_AMBIENT); m.ao = ONE(MAT_AO); \
    m.ms_kc = THREE(MAT_MS_KC); m.ms_f0 = THREE(MAT_MS_F0); m.ms_r = ONE(MAT_MS_R); \
    m.ld_f0 = ONE(MAT_LD_F0); m.ld_f90 = ONE(MAT_LD_F90); m.ld_fms = ONE(MAT_LD_FMS); \
    m.ld_norm = ONE(MAT_LD_NORM)

#if PBRVIZ_WIDTH == 1
static PBRVIZ_FN MaterialParams load_material(global const float* table, int id)
{
    global const float* p = table + id * MAT_STRIDE;
    MaterialParams m;
#define SC1(k) (p[k])
#define SC3(k) vload3(0, p + (k))
    MATERIAL_FIELDS(m, SC1, SC3);
#undef SC1
#undef SC3
#if MODEL_MS_TABLE != 0
    m.ms_tab = table; m.ms_at = id * MAT_STRIDE + MAT_MS_CURVE;
#endif
    return m;
}
#else
/* 8 or 16 pixels: one load per parameter when they share a material (the
 * usual case inside an object), else a gather of each lane's row. */
#if PBRVIZ_WIDTH == 8
#define GATHER(t, r, k) ((float8)(t[r.s0 + k], t[r.s1 + k], t[r.s2 + k], t[r.s3 + k], \
                                  t[r.s4 + k], t[r.s5 + k], t[r.s6 + k], t[r.s7 + k]))
#else
#define GATHER(t, r, k) ((float16)(t[r.s0 + k], t[r.s1 + k], t[r.s2 + k], t[r.s3 + k], \
                                   t[r.s4 + k], t[r.s5 + k], t[r.s6 + k], t[r.s7 + k], \
                                   t[r.s8 + k], t[r.s9 + k], t[r.sa + k], t[r.sb + k], \
                                   t[r.sc + k], t[r.sd + k], t[r.se + k], t[r.sf + k]))
#endif

static PBRVIZ_FN MaterialParams load_material(global const float* table, IDX id)
{
    MaterialParams m;
    /* background lanes (id < 0) take the group's largest id, so a group at an
     * object's edge still loads one material (their results are discarded) */
#if PBRVIZ_WIDTH == 16
    int8 h8 = max(id.lo, id.hi);
#else
    int8 h8 = id;
#endif
    int4 h4 = max(h8.lo, h8.hi);
    int2 h2 = max(h4.lo, h4.hi);
    int top = max(max(h2.x, h2.y), 0);
    IDX row = select(id, (IDX)(top), id < 0) * MAT_STRIDE;
#if MODEL_MS_TABLE != 0
    m.ms_tab = table; m.ms_at = row + MAT_MS_CURVE;
#endif
    if (all(row == (IDX)(row.s0))) {
        global const float* p = table + row.s0;
#define LD1(k) ((REAL)(p[k]))
#define LD3(k) r3(LD1(k), LD1((k) + 1), LD1((k) + 2))
        MATERIAL_FIELDS(m, LD1, LD3);
#undef LD1
#undef LD3
        return m;
    }
#define GA1(k) GATHER(table, row, k)
#define GA3(k) r3(GA1(k), GA1((k) + 1), GA1((k) + 2))
    MATERIAL_FIELDS(m, GA1, GA3);
#undef GA1
#undef GA3
    return m;
}
#endif

/* The compiled model's Fresnel term at cos = v.h (also used by lobe.cl). */
static PBRVIZ_FN REAL3 model_fresnel(REAL VoH, MaterialParams m)
{
#if MODEL_F == F_SCHLICK
    return F_schlick(VoH, m.f0, m.f90);
#elif MODEL_F == F_DIELECTRIC
    return r3_splat(F_dielectric(VoH, m.ior));
#elif MODEL_F == F_CONDUCTOR
    return F_conductor(VoH, m.eta, m.k);
#elif MODEL_F == F_EXACT_MIX
    return r3_mix(r3_splat(F_dielectric(VoH, m.ior)), F_conductor(VoH, m.eta, m.k), m.metallic);
#elif MODEL_F == F_ONE
    return r3_splat(1.0f);                    /* the white furnace */
#else
#error "MODEL_F must be F_SCHLICK, F_DIELECTRIC, F_CONDUCTOR, F_EXACT_MIX or F_ONE"
#endif
}

/* The compiled model's masking-shadowing G and the visibility Vis it uses in
 * D F Vis (G / (4 NoL NoV), with the seed's + 0.0001 where the model says so);
 * for the visibility forms G = 4 NoL NoV Vis (also used by lobe.cl). */
static PBRVIZ_FN REAL model_G_vis(REAL NoL, REAL NoV, MaterialParams m, REAL* Vis_out)
{
    REAL G, Vis;
#if MODEL_G == G_SCHLICK_GGX
    G = G_schlick_ggx(NoL, NoV, m.alpha_g);
    Vis = (MODEL_DENOM == DENOM_SEED) ? G / (4.0f * NoV * NoL + PBRVIZ_SEED_SPEC_EPS)
                                      : G / fmax(4.0f * NoV * NoL, FLT_MIN);
#elif MODEL_G == G_NONE
    G = 1.0f;
    Vis = (MODEL_DENOM == DENOM_SEED) ? 1.0f / (4.0f * NoV * NoL + PBRVIZ_SEED_SPEC_EPS)
                                      : 1.0f / fmax(4.0f * NoV * NoL, FLT_MIN);
#elif (MODEL_G == G_SMITH_SEPARABLE) && (MODEL_DENOM == DENOM_SEED)
    G = G_smith_separable(NoL, NoV, m.alpha_g);
    Vis = G / (4.0f * NoV * NoL + PBRVIZ_SEED_SPEC_EPS);
#else
#if MODEL_G == G_SMITH_SEPARABLE
    Vis = V_smith_separable(NoL, NoV, m.alpha_g);
#elif MODEL_G == G_SMITH_CORRELATED
    Vis = V_smith_correlated(NoL, NoV, m.alpha_g);
#elif MODEL_G == G_SMITH_CORRELATED_FAST
    Vis = V_smith_correlated_fast(NoL, NoV, m.alpha_g);
#elif MODEL_G == G_VTK
    Vis = V_vtk(NoL, NoV, m.alpha_g);
#else
#error "MODEL_G must be G_SMITH_SEPARABLE, G_SMITH_CORRELATED, G_SMITH_CORRELATED_FAST, G_SCHLICK_GGX, G_VTK or G_NONE"
#endif
    G = Vis * 4.0f * NoL * NoV;
#endif

    *Vis_out = Vis;
    return G;
}

#if MODEL_MS_TABLE != 0
/* The material's curve at cosine mu: 1 - E (returned) and, for the layered diffuse, B
 * (*B_out), lerped between the two nodes around x = sqrt(mu) (uniform nodes, mu clamped
 * to [0, 1], NaN -> 0): the 2D table's bilinear lookup with its roughness step done on
 * the host (pbrviz.brdf.multiscatter.curve_lerp is the NumPy side). x >= 0, so
 * truncation is floor, inline (PoCL's floor is an out-of-line call). Width-generic: a
 * gather of each lane's nodes from its row, (1 - E_i, 1 - E_i+1) or
 * (1 - E_i, B_i, 1 - E_i+1, B_i+1), adjacent floats. `pbrviz bench --only energy`
 * measures it against the frame without compensation. */
#if MS_CURVE_STEP == 2
typedef float4 MS_NODES;
#define MS_NODES_AT(t, k) ((float4)((t)[k], (t)[(k) + 1], (t)[(k) + 2], (t)[(k) + 3]))
#else
typedef float2 MS_NODES;
#define MS_NODES_AT(t, k) ((float2)((t)[k], (t)[(k) + 1]))
#endif
static PBRVIZ_FN REAL ms_curve(MaterialParams m, REAL mu, REAL* B_out)
{
    REAL x = sqrt(fmin(fmax(mu, 0.0f), 1.0f)) * (REAL)(MS_N_MU - 1);
    RINT ix = min(MS_INT(x), (RINT)(MS_N_MU - 2));
    REAL tx = x - MS_REAL(ix);
    RINT at = m.ms_at + ix * MS_CURVE_STEP;
    global const float* t = m.ms_tab;
#if PBRVIZ_WIDTH == 1
    MS_NODES q = MS_NODES_AT(t, at);
#define MS_Q(c) (q.c)
#elif PBRVIZ_WIDTH == 8
    MS_NODES q[8] = {MS_NODES_AT(t, at.s0), MS_NODES_AT(t, at.s1), MS_NODES_AT(t, at.s2), MS_NODES_AT(t, at.s3),
                     MS_NODES_AT(t, at.s4), MS_NODES_AT(t, at.s5), MS_NODES_AT(t, at.s6), MS_NODES_AT(t, at.s7)};
#define MS_Q(c) ((REAL)(q[0].c, q[1].c, q[2].c, q[3].c, q[4].c, q[5].c, q[6].c, q[7].c))
#else
    MS_NODES q[16] = {MS_NODES_AT(t, at.s0), MS_NODES_AT(t, at.s1), MS_NODES_AT(t, at.s2), MS_NODES_AT(t, at.s3),
                      MS_NODES_AT(t, at.s4), MS_NODES_AT(t, at.s5), MS_NODES_AT(t, at.s6), MS_NODES_AT(t, at.s7),
                      MS_NODES_AT(t, at.s8), MS_NODES_AT(t, at.s9), MS_NODES_AT(t, at.sa), MS_NODES_AT(t, at.sb),
                      MS_NODES_AT(t, at.sc), MS_NODES_AT(t, at.sd), MS_NODES_AT(t, at.se), MS_NODES_AT(t, at.sf)};
#define MS_Q(c) ((REAL)(q[0].c, q[1].c, q[2].c, q[3].c, q[4].c, q[5].c, q[6].c, q[7].c, \
                        q[8].c, q[9].c, q[10].c, q[11].c, q[12].c, q[13].c, q[14].c, q[15].c))
#endif
#if MS_CURVE_STEP == 2
    REAL c0 = MS_Q(x), b0 = MS_Q(y), c1 = MS_Q(z), b1 = MS_Q(w);
    *B_out = b0 + (b1 - b0) * tx;
#else
    REAL c0 = MS_Q(x), c1 = MS_Q(y);
    *B_out = 0.0f;
#endif
#undef MS_Q
    return c0 + (c1 - c0) * tx;                        /* OpenCL mix(a, b, t) = a + (b - a) t */
}
#endif

#if MODEL_DIFFUSE == DIFFUSE_LAYERED
/* the dielectric specular albedo under which the layered diffuse sits:
 * F0' (E - B) + f90' B plus the compiled compensation (multiscatter.py's
 * layered_spec_albedo) */
static PBRVIZ_FN REAL ms_layered_spec(REAL cE, REAL B, MaterialParams m)
{
    REAL Es = m.ld_f0 * ((1.0f - cE) - B) + m.ld_f90 * B;
#if MODEL_MS == MS_KULLA_CONTY
    Es = Es + m.ld_fms * cE;
#elif MODEL_MS == MS_SCALE
    Es = Es * (1.0f + m.ld_f0 * (cE / fmax(1.0f - cE, PBRVIZ_MS_E_MIN)));
#endif
    return Es;
}
#endif

/* MODEL_ANISO 1 (pbrviz.models.BRDFModel.layer_defines, only for a model with an
 * anisotropy convention and a program that evaluates layers): eval_model_frame
 * takes the anisotropic D and visibility of aniso.cl where `aniso` is set. Without
 * it the frame arguments are unused and the code is eval_model's alone. */
#ifndef MODEL_ANISO
#define MODEL_ANISO 0
#endif

/* f_r(wi, wo) of the compiled model, and its D, G and F for eval_terms.
 * G is reported as the masking-shadowing factor (V * 4 NoL NoV for the
 * visibility forms); for Phong models D holds the specular lobe, G = 1, F = 0.
 * Everything that depends on the pixel is a select, so the same code runs on
 * 8 or 16 pixels at once (common.h); `live` is the model's horizon rule. */
static PBRVIZ_FN REAL3 eval_model_frame(REAL3 wi, REAL3 wo, REAL3 n, MaterialParams m,
                                        REAL3 t, REAL3 b, REAL at, REAL ab, RINT aniso,
                                        REAL* D_out, REAL* G_out, REAL3* F_out, REAL3* spec_out)
{
    REAL NoL = r3_dot(n, wi);
    REAL NoV = r3_dot(n, wo);
    RINT live = (RINT)(-1);                                    /* all pixels */
#if MODEL_HORIZON == HORIZON_ZERO
    live = (NoL > 0.0f) & (NoV > 0.0f);                        /* reflection only: nothing below the horizon (also catches NaN) */
#elif MODEL_HORIZON == HORIZON_SEED
    NoL = fmax(NoL, 0.0f); NoV = fmax(NoV, 0.0f);              /* the seed's max(dot, 0) */
#elif MODEL_HORIZON == HORIZON_VTK
    NoL = clamp(NoL, PBRVIZ_VTK_DOT_MIN, 1.0f);                /* VTK clamps, never zeroes */
    NoV = clamp(NoV, PBRVIZ_VTK_DOT_MIN, 1.0f);
#elif MODEL_HORIZON == HORIZON_FILAMENT
    live = NoL > 0.0f;                                         /* Filament skips lights below the horizon */
    NoL = fmin(NoL, 1.0f);
    NoV = clamp(NoV, PBRVIZ_FILAMENT_MIN_NOV, 1.0f);           /* Filament's clampNoV */
#else
#error "MODEL_HORIZON must be HORIZON_ZERO, HORIZON_SEED, HORIZON_VTK or HORIZON_FILAMENT"
#endif

    /* half vector; wi = -wo leaves it undefined: the specular lobe is 0 there */
    REAL3 hs = r3_add(wi, wo);
    REAL len2 = r3_dot(hs, hs);
    RINT has_h = len2 > PBRVIZ_LEN2_MIN;
    REAL3 h = r3_where(has_h, r3_scale(hs, 1.0f / sqrt(len2)), n);
    REAL NoH = r3_dot(n, h);
    REAL3 nxh = r3_cross(n, h);
    REAL sin2_h = r3_dot(nxh, nxh);
    REAL VoH = r3_dot(wo, h);
    REAL3 zero3 = r3_splat(0.0f);

#if MODEL_KIND != KIND_MICROFACET
    {
        REAL lobe;
#if (MODEL_KIND == KIND_PHONG) || (MODEL_KIND == KIND_PHONG_NORMALIZED)
        REAL RoV = 2.0f * r3_dot(n, wi) * r3_dot(n, wo) - r3_dot(wi, wo); /* reflect(-wi, n) . wo */
        lobe = phong_specular(RoV, m.shininess);
#elif (MODEL_KIND == KIND_BLINN_PHONG) || (MODEL_KIND == KIND_BLINN_PHONG_NORMALIZED)
        lobe = where(has_h, blinn_phong_specular(NoH, m.shininess), 0.0f);
#else
#error "MODEL_KIND must be KIND_MICROFACET, KIND_PHONG, KIND_BLINN_PHONG, KIND_PHONG_NORMALIZED or KIND_BLINN_PHONG_NORMALIZED"
#endif
        REAL3 f;
        if ((MODEL_KIND == KIND_PHONG) | (MODEL_KIND == KIND_BLINN_PHONG)) {
            /* the seed's (kd NoL + ks lobe) * color, divided by NoL to be an f_r */
            f = r3_scale(m.albedo, m.kd + m.ks * lobe / fmax(NoL, PBRVIZ_COS_DIV_MIN));
        } else {
            REAL norm = (MODEL_KIND == KIND_PHONG_NORMALIZED) ? phong_norm(m.shininess)
                                                              : blinn_phong_norm(m.shininess);
            f = r3_scale(m.albedo, m.kd * PBRVIZ_INV_PI + m.ks * norm * lobe);
        }
        *D_out = where(live, lobe, 0.0f); *G_out = where(live, (REAL)(1.0f), 0.0f); *F_out = zero3;
        *spec_out = zero3;
        return r3_where(live, f, zero3);
    }
#else

    if (MODEL_HORIZON == HORIZON_SEED) { NoH = fmax(NoH, 0.0f); VoH = clamp(VoH, 0.0f, 1.0f); }
    if (MODEL_HORIZON == HORIZON_VTK) { NoH = clamp(NoH, PBRVIZ_VTK_DOT_MIN, 1.0f); VoH = clamp(VoH, PBRVIZ_VTK_DOT_MIN, 1.0f); }

#if MODEL_D == D_GGX
    REAL D = D_ggx(NoH, sin2_h, m.alpha_d);
#elif MODEL_D == D_GGX_TEXTBOOK
    REAL D = D_ggx_textbook(NoH, m.alpha_d);
#elif MODEL_D == D_GGX_SEED
    REAL D = D_ggx_seed(NoH, m.alpha_d);
#elif MODEL_D == D_GGX_VTK
    REAL D = D_ggx_vtk(NoH, m.alpha_d);
#elif MODEL_D == D_BECKMANN
    REAL D = D_beckmann(NoH, sin2_h, m.alpha_d);
#else
#error "MODEL_D must be D_GGX, D_GGX_TEXTBOOK, D_GGX_SEED, D_GGX_VTK or D_BECKMANN"
#endif
    D = where(has_h, D, 0.0f);

    REAL Vis;
    REAL G = model_G_vis(NoL, NoV, m, &Vis);
#if MODEL_ANISO
#if PBRVIZ_WIDTH == 1
    if (aniso) {
#else
    if (any(aniso)) {   /* uniform per work-item: W pixels without anisotropy skip it */
#endif
        /* the anisotropic D and visibility where the material has anisotropy: elsewhere
         * the selects keep the isotropic values above, bit for bit */
        REAL ToL = r3_dot(t, wi), BoL = r3_dot(b, wi), ToV = r3_dot(t, wo), BoV = r3_dot(b, wo);
        D = where(aniso & has_h, D_ggx_aniso(r3_dot(t, h), r3_dot(b, h), NoH, at, ab), D);
#if MODEL_G == G_SMITH_SEPARABLE
        REAL Vis_a = V_smith_separable_aniso(ToL, BoL, NoL, ToV, BoV, NoV, at, ab);
#elif (MODEL_G == G_SMITH_CORRELATED) || (MODEL_G == G_SMITH_CORRELATED_FAST) || (MODEL_G == G_VTK)
        /* Filament and VTK use the full height-correlated form for anisotropy */
        REAL Vis_a = V_smith_correlated_aniso(ToL, BoL, NoL, ToV, BoV, NoV, at, ab);
#else
#error "MODEL_ANISO needs MODEL_G G_SMITH_SEPARABLE, G_SMITH_CORRELATED, G_SMITH_CORRELATED_FAST or G_VTK"
#endif
        Vis = where(aniso, Vis_a, Vis);
        G = where(aniso, Vis_a * 4.0f * NoL * NoV, G);
    }
#endif

    REAL3 F = model_fresnel(VoH, m);

    REAL3 fr = r3_scale(F, D * Vis);
#if MODEL_MS_TABLE != 0
    /* energy compensation: 1 - E of the tabulated single-scattering albedo at
     * both cosines, from the material's curve (1 - E: exact where E is close to 1) */
    REAL Bo, Bi;
    REAL cEo = ms_curve(m, NoV, &Bo), cEi = ms_curve(m, NoL, &Bi);
#endif
#if MODEL_MS == MS_KULLA_CONTY
    fr = r3_add(fr, r3_scale(m.ms_kc, cEo * cEi));                    /* Kulla & Conty 2017 */
#elif MODEL_MS == MS_SCALE
    /* Fdez-Aguera 2019 / Filament: 1 + F0 (1/E - 1), 1/E - 1 = (1 - E)/E */
    fr = r3_mul(fr, r3_add(r3_splat(1.0f), r3_scale(m.ms_f0, cEo / fmax(1.0f - cEo, PBRVIZ_MS_E_MIN))));
#elif MODEL_MS != MS_NONE
#error "MODEL_MS must be MS_NONE, MS_KULLA_CONTY or MS_SCALE"
#endif
    *spec_out = r3_where(live, fr, zero3);
#if MODEL_DIFFUSE == DIFFUSE_LAMBERT
    fr = r3_add(fr, r3_scale(f_lambert(m.albedo), 1.0f - m.metallic));
#elif MODEL_DIFFUSE == DIFFUSE_SEED
    fr = r3_add(fr, r3_mul(kD_seed(F, m.metallic), f_lambert(m.albedo)));
#elif MODEL_DIFFUSE == DIFFUSE_LAYERED
    {
        /* 1 - Es >= 0: VTK's clamps give E > 1 (and B > E) at mu -> 0. Under the
         * uncompensated lobe the curve is 1 - Es itself (multiscatter.curve_step) */
#if MS_CURVE_STEP == 1
        REAL w = (1.0f - m.metallic) * fmax(cEo, 0.0f) * fmax(cEi, 0.0f);
#else
        REAL w = (1.0f - m.metallic) * fmax(1.0f - ms_layered_spec(cEo, Bo, m), 0.0f)
                                     * fmax(1.0f - ms_layered_spec(cEi, Bi, m), 0.0f);
#endif
        fr = r3_add(fr, r3_scale(m.albedo, w * m.ld_norm));            /* Kulla & Conty 2017 layering */
    }
#elif MODEL_DIFFUSE != DIFFUSE_NONE
#error "MODEL_DIFFUSE must be DIFFUSE_NONE, DIFFUSE_LAMBERT, DIFFUSE_SEED or DIFFUSE_LAYERED"
#endif

    *D_out = where(live, D, 0.0f); *G_out = where(live, G, 0.0f); *F_out = r3_where(live, F, zero3);
    return r3_where(live, fr, zero3);
#endif
}

/* f_r(wi, wo) of the compiled model with its D, G and F (eval_model_frame without
 * a tangent frame: the isotropic model). */
PBRVIZ_FN REAL3 eval_model(REAL3 wi, REAL3 wo, REAL3 n, MaterialParams m,
                 REAL* D_out, REAL* G_out, REAL3* F_out)
{
    REAL3 spec;
    return eval_model_frame(wi, wo, n, m, n, n, 0.0f, 0.0f, (RINT)(0), D_out, G_out, F_out, &spec);
}

#endif
