/* layer.cl -- the layers on a model's base lobe: anisotropy, clear coat, sheen.
 *
 * A program that evaluates layers includes this file and gets the model's
 * layer choices as -D defines (pbrviz.models.BRDFModel.layer_defines):
 * MODEL_ANISO 0/1, MODEL_COAT COAT_*, MODEL_SHEEN SHEEN_* and, for a sheen,
 * MODEL_SHEEN_TABLE (which sheen albedo table sheen_table.h holds). Programs
 * without layers never include it. The formulas and their sources are in
 * pbrviz/brdf/layer.py (the NumPy twins).
 *
 * Conventions as brdf.cl: wi toward the light, wo toward the viewer, n the
 * shading normal, t a tangent (made orthogonal to n here, then turned by the
 * layer row's rotation); f_r without the cosine.
 */
#ifndef PBRVIZ_LAYER_CL
#define PBRVIZ_LAYER_CL
#include "brdf.cl"

#define COAT_NONE 0
#define COAT_FILAMENT 1
#define COAT_GLTF 2
#define COAT_VTK 3
#define SHEEN_NONE 0
#define SHEEN_FILAMENT 1
#define SHEEN_GLTF 2
#ifndef MODEL_COAT
#define MODEL_COAT COAT_NONE
#endif
#ifndef MODEL_SHEEN
#define MODEL_SHEEN SHEEN_NONE
#endif
#ifndef MODEL_SHEEN_TABLE
#define MODEL_SHEEN_TABLE 0
#endif
#if (MODEL_SHEEN != SHEEN_NONE) && (MODEL_SHEEN_TABLE == 0)
#error "a sheen needs its albedo table: -D MODEL_SHEEN_TABLE (BRDFModel.layer_defines)"
#endif
#if MODEL_SHEEN_TABLE != 0
#include "sheen_table.h"
#endif

/* the layer row, LAY_STRIDE floats per material (pbrviz.brdf.layer.LAYER) */
#define LAY_STRIDE 20
#define LAY_ANISO 0
#define LAY_AT 1
#define LAY_AB 2
#define LAY_ROT_C 3
#define LAY_ROT_S 4
#define LAY_COAT 5
#define LAY_COAT_ALPHA 6
#define LAY_COAT_G 7
#define LAY_COAT_F0 8
#define LAY_COAT_TINT 9
#define LAY_SHEEN_COLOR 12
#define LAY_SHEEN_ALPHA 15
#define LAY_SHEEN_MAX 16
#define LAY_SHEEN_R 17

typedef struct {
    REAL aniso, at, ab, rot_c, rot_s, coat, coat_alpha, coat_g, coat_f0, sheen_alpha, sheen_max, sheen_r;
    REAL3 coat_tint, sheen_color;
} LayerParams;

/* The fields of a layer row, read with ONE(offset) / THREE(offset) (as brdf.cl's MATERIAL_FIELDS). */
#define LAYER_FIELDS(q, ONE, THREE) \
    q.aniso = ONE(LAY_ANISO); q.at = ONE(LAY_AT); q.ab = ONE(LAY_AB); \
    q.rot_c = ONE(LAY_ROT_C); q.rot_s = ONE(LAY_ROT_S); \
    q.coat = ONE(LAY_COAT); q.coat_alpha = ONE(LAY_COAT_ALPHA); q.coat_g = ONE(LAY_COAT_G); \
    q.coat_f0 = ONE(LAY_COAT_F0); q.coat_tint = THREE(LAY_COAT_TINT); \
    q.sheen_color = THREE(LAY_SHEEN_COLOR); q.sheen_alpha = ONE(LAY_SHEEN_ALPHA); \
    q.sheen_max = ONE(LAY_SHEEN_MAX); q.sheen_r = ONE(LAY_SHEEN_R)

#if PBRVIZ_WIDTH == 1
static PBRVIZ_FN LayerParams load_layer(global const float* table, int id)
{
    global const float* p = table + id * LAY_STRIDE;
    LayerParams q;
#define SC1(k) (p[k])
#define SC3(k) vload3(0, p + (k))
    LAYER_FIELDS(q, SC1, SC3);
#undef SC1
#undef SC3
    return q;
}
#else
/* 8 or 16 pixels (shade_wide.cl): load_material's rule -- one load per field when the
 * lanes share a row, else brdf.cl's GATHER of each lane's row; background lanes
 * (id < 0) take the group's largest id (their results are discarded). */
static PBRVIZ_FN LayerParams load_layer(global const float* table, IDX id)
{
    LayerParams q;
#if PBRVIZ_WIDTH == 16
    int8 h8 = max(id.lo, id.hi);
#else
    int8 h8 = id;
#endif
    int4 h4 = max(h8.lo, h8.hi);
    int2 h2 = max(h4.lo, h4.hi);
    int top = max(max(h2.x, h2.y), 0);
    IDX row = select(id, (IDX)(top), id < 0) * LAY_STRIDE;
    if (all(row == (IDX)(row.s0))) {
        global const float* p = table + row.s0;
#define LD1(k) ((REAL)(p[k]))
#define LD3(k) r3(LD1(k), LD1((k) + 1), LD1((k) + 2))
        LAYER_FIELDS(q, LD1, LD3);
#undef LD1
#undef LD3
        return q;
    }
#define GA1(k) GATHER(table, row, k)
#define GA3(k) r3(GA1(k), GA1((k) + 1), GA1((k) + 2))
    LAYER_FIELDS(q, GA1, GA3);
#undef GA1
#undef GA3
    return q;
}
#endif

/* whether a layer is on in any of the W pixels: a branch per work-item around a layer's
 * terms (with it off in every pixel they add 0 and attenuate by 1, exactly: skipping them
 * gives the same bits) */
#if PBRVIZ_WIDTH == 1
#define LAYER_ANY(c) (c)
#else
#define LAYER_ANY(c) any(c)
#endif

/* Kelemen 2001 visibility 1 / (4 (l.h)^2), Filament's clear coat V. */
PBRVIZ_FN REAL V_kelemen(REAL LoH)
{
    return 0.25f / fmax(sq(LoH), FLT_MIN);    /* l.h -> 0 only at wi = -wo: keep V finite */
}

/* Charlie sheen D = (2 + 1/alpha) sin^(1/alpha)(theta_h) / (2 pi) (Estevez & Kulla 2017),
 * with sin^2 = |n x h|^2 as D_ggx takes it: (sin^2)^(1/(2 alpha)). */
PBRVIZ_FN REAL D_charlie(REAL cos_h, REAL sin2_h, REAL alpha)
{
    REAL inv = 1.0f / alpha;
    REAL d = (2.0f + inv) * pow(sin2_h, 0.5f * inv) * (0.5f * PBRVIZ_INV_PI);
    return where(cos_h > 0.0f, d, 0.0f);      /* chi+(n.h) */
}

/* Neubelt & Pettineo 2013 sheen visibility 1 / (4 (NoL + NoV - NoL NoV)) -- the same
 * formula as Ashikhmin & Premoze 2007's (glTF names it so); NoV (1 - NoL) >= 0, no cancellation. */
PBRVIZ_FN REAL V_neubelt(REAL NoL, REAL NoV)
{
    REAL v = 0.25f / fmax(NoL + NoV * (1.0f - NoL), FLT_MIN);  /* both cosines denormal: keep V finite */
    return where((NoL > 0.0f) & (NoV > 0.0f), v, 0.0f);        /* below the horizon */
}

/* Estevez & Kulla 2017's fit of the Charlie Lambda (KHR_materials_sheen's lambdaSheen):
 * L(x) = a / (1 + b x^c) + d x + e, coefficients mixed by (1 - alpha)^2; Lambda = exp(L(cos))
 * below cos 0.5, exp(2 L(0.5) - L(1 - cos)) above. */
static PBRVIZ_FN REAL charlie_L(REAL x, REAL alpha)
{
    REAL t = sq(1.0f - alpha);
    REAL a = 21.5473f + (25.3245f - 21.5473f) * t, b = 3.82987f + (3.32435f - 3.82987f) * t;
    REAL c = 0.19823f + (0.16801f - 0.19823f) * t, d = -1.97760f + (-1.27393f + 1.97760f) * t;
    REAL e = -4.32054f + (-4.85967f + 4.32054f) * t;
    return a / (1.0f + b * pow(x, c)) + d * x + e;
}

PBRVIZ_FN REAL Lambda_charlie(REAL cos_t, REAL alpha)
{
    REAL c = fmin(fabs(cos_t), 1.0f);   /* a rounded n.v of 1 + ulp: pow(1 - c < 0, .) would be NaN */
    return where(c < 0.5f, exp(charlie_L(c, alpha)),
                 exp(2.0f * charlie_L(0.5f, alpha) - charlie_L(1.0f - c, alpha)));
}

/* Charlie visibility 1 / ((1 + Lambda(v) + Lambda(l)) 4 NoV NoL) (KHR_materials_sheen). */
PBRVIZ_FN REAL V_charlie(REAL NoL, REAL NoV, REAL alpha)
{
    REAL den = (1.0f + Lambda_charlie(NoV, alpha) + Lambda_charlie(NoL, alpha)) * 4.0f * NoV * NoL;
    return where((NoL > 0.0f) & (NoV > 0.0f), 1.0f / fmax(den, FLT_MIN), 0.0f);  /* below the horizon */
}

/* The model's cosines for the layers, as eval_model answers the horizon. */
static PBRVIZ_FN RINT layer_cosines(REAL* NoL, REAL* NoV)
{
    RINT live = (RINT)(-1);
#if MODEL_HORIZON == HORIZON_ZERO
    live = (*NoL > 0.0f) & (*NoV > 0.0f);
#elif MODEL_HORIZON == HORIZON_SEED
    *NoL = fmax(*NoL, 0.0f); *NoV = fmax(*NoV, 0.0f);
#elif MODEL_HORIZON == HORIZON_VTK
    *NoL = clamp(*NoL, PBRVIZ_VTK_DOT_MIN, 1.0f); *NoV = clamp(*NoV, PBRVIZ_VTK_DOT_MIN, 1.0f);
#elif MODEL_HORIZON == HORIZON_FILAMENT
    live = *NoL > 0.0f;
    *NoL = fmin(*NoL, 1.0f); *NoV = clamp(*NoV, PBRVIZ_FILAMENT_MIN_NOV, 1.0f);
#else
#error "MODEL_HORIZON must be HORIZON_ZERO, HORIZON_SEED, HORIZON_VTK or HORIZON_FILAMENT"
#endif
    return live;
}

/* f_r of the layered material: the base (anisotropic where the row says so), the
 * sheen and the clear coat on top, as the model's choices combine them. D, G, F are
 * the base lobe's; base_out, coat_out and sheen_out are the three parts of f as
 * they are summed (the base already attenuated by the sheen and the coat). */
PBRVIZ_FN REAL3 eval_layered(REAL3 wi, REAL3 wo, REAL3 n, REAL3 t, MaterialParams m, LayerParams q,
                             REAL* D_out, REAL* G_out, REAL3* F_out,
                             REAL3* base_out, REAL3* coat_out, REAL3* sheen_out)
{
    REAL3 zero3 = r3_splat(0.0f);
    /* the tangent frame: t made orthogonal to n, turned about n by the row's rotation */
    REAL3 t0 = r3_normalize(r3_sub(t, r3_scale(n, r3_dot(t, n))));
    REAL3 tr = r3_add(r3_scale(t0, q.rot_c), r3_scale(r3_cross(n, t0), q.rot_s));
    REAL3 b = r3_cross(n, tr);
    REAL3 spec;
    REAL3 base = eval_model_frame(wi, wo, n, m, tr, b, q.at, q.ab, q.aniso != 0.0f,
                                  D_out, G_out, F_out, &spec);

    REAL NoL = r3_dot(n, wi), NoV = r3_dot(n, wo);
    RINT live = layer_cosines(&NoL, &NoV);
    REAL3 hs = r3_add(wi, wo);
    REAL len2 = r3_dot(hs, hs);
    RINT has_h = len2 > PBRVIZ_LEN2_MIN;      /* wi = -wo: h undefined, no coat or sheen lobe */
    REAL3 h = r3_where(has_h, r3_scale(hs, 1.0f / sqrt(len2)), n);
    REAL NoH = r3_dot(n, h);
    REAL3 nxh = r3_cross(n, h);
    REAL sin2_h = r3_dot(nxh, nxh);
    REAL LoH = clamp(r3_dot(wi, h), 0.0f, 1.0f);
    RINT lobe = live & has_h;

    REAL3 sheen = zero3;
#if MODEL_SHEEN != SHEEN_NONE
    if (LAYER_ANY(q.sheen_max > 0.0f)) {
#if MODEL_SHEEN == SHEEN_FILAMENT
        REAL Vs = V_neubelt(NoL, NoV);
        REAL scale = 1.0f - q.sheen_max * ms_bilinear(SHEEN_E, NoV, q.sheen_r);
#elif MODEL_SHEEN == SHEEN_GLTF
        REAL Vs = V_charlie(NoL, NoV, q.sheen_alpha);
        REAL scale = fmin(1.0f - q.sheen_max * ms_bilinear(SHEEN_E, NoV, q.sheen_r),
                          1.0f - q.sheen_max * ms_bilinear(SHEEN_E, NoL, q.sheen_r));
#else
#error "MODEL_SHEEN must be SHEEN_NONE, SHEEN_FILAMENT or SHEEN_GLTF"
#endif
        /* sheen_alpha >= ALPHA_MIN keeps 1/alpha finite; no sheen (colour 0): scale = 1, sheen 0 */
        REAL Ds = where(lobe, D_charlie(NoH, sin2_h, fmax(q.sheen_alpha, PBRVIZ_ALPHA_MIN)), 0.0f);
        sheen = r3_scale(q.sheen_color, Ds * Vs);
        /* E > 1 at grazing and small roughness (neither visibility conserves energy there,
         * pbrviz.sheen_table): the base is dimmed to 0, never negated */
        base = r3_scale(base, fmax(scale, 0.0f));
    }
#endif

    REAL3 coat = zero3;
#if MODEL_COAT != COAT_NONE
    if (LAYER_ANY(q.coat > 0.0f)) {
        REAL c = q.coat;
#if MODEL_COAT == COAT_FILAMENT
        REAL Fc = c * F_schlick(LoH, r3_splat(q.coat_f0), r3_splat(1.0f)).x;
        REAL Dc = D_ggx(NoH, sin2_h, q.coat_alpha);
        coat = r3_splat(where(lobe, Dc * V_kelemen(LoH) * Fc, 0.0f));
        base = r3_scale(base, 1.0f - Fc);
        sheen = r3_scale(sheen, 1.0f - Fc);
#elif MODEL_COAT == COAT_GLTF
        /* KHR_materials_clearcoat's fresnel_coat: Schlick at n.v, not at the half vector */
        REAL Fr = F_schlick(clamp(NoV, 0.0f, 1.0f), r3_splat(q.coat_f0), r3_splat(1.0f)).x;
        REAL Dc = D_ggx(NoH, sin2_h, q.coat_alpha);
        coat = r3_splat(where(lobe, c * Fr * Dc * V_smith_correlated(NoL, NoV, q.coat_g), 0.0f));
        base = r3_scale(base, 1.0f - c * Fr);
        sheen = r3_scale(sheen, 1.0f - c * Fr);
#elif MODEL_COAT == COAT_VTK
        /* VTK's SpecularIsotropic for the coat (its D, its V with alpha = r), n.h and h.l
         * clamped to [1e-5, 1]; diffuse x (1 - Fc), specular x (1 - Fc)^2, both x tint */
        REAL cNoH = clamp(NoH, PBRVIZ_VTK_DOT_MIN, 1.0f), cHoL = clamp(r3_dot(wi, h), PBRVIZ_VTK_DOT_MIN, 1.0f);
        REAL Fraw = F_schlick(cHoL, r3_splat(q.coat_f0), r3_splat(1.0f)).x;
        REAL Dc = D_ggx_vtk(cNoH, q.coat_alpha);
        coat = r3_splat(where(live, c * Dc * V_vtk(NoL, NoV, q.coat_g) * Fraw, 0.0f));
        REAL Fc = c * Fraw;
        base = r3_mul(q.coat_tint, r3_scale(r3_sub(base, r3_scale(spec, Fc)), 1.0f - Fc));
#else
#error "MODEL_COAT must be COAT_NONE, COAT_FILAMENT, COAT_GLTF or COAT_VTK"
#endif
        coat = r3_where(c > 0.0f, coat, zero3);  /* no coat: no coat lobe (and Fc = 0 above) */
    }
#endif
    *base_out = base; *coat_out = coat; *sheen_out = sheen;
    return r3_add(r3_add(base, sheen), coat);
}

#endif
