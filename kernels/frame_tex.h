/* frame_tex.h -- textured and emissive materials in the fused frame (frame.cl,
 * HAS_TEXTURES=1; host: pbrviz/cl/fused_textures.py). A scene without them
 * never defines HAS_TEXTURES and compiles none of this.
 *
 * Per covered lane whose material reads a texture, what the G-buffer path's
 * material pass (pbrviz/render/texturing.py, the float64 reference) does per
 * pixel, in float32, W lanes at a time:
 *  1. uv, tangent and uv density of the hit: uv.cl's sphere_* / plane_* formulas
 *     written out for W lanes (atan2 a polynomial: tx_atan2);
 *  2. per slot: its KHR_texture_transform (the 2 x 3 matrix of TextureRef.matrix),
 *     the level of detail from the primary ray cone (texture.cl's
 *     texture_lod_constant + ray_cone_lod, W = ray_cone_width(0, gamma, t) or one
 *     pixel's height for a parallel camera), one read with texture.cl's
 *     arithmetic (texture_sample: nearest, bilinear or trilinear, its wrap modes);
 *  3. glTF's arithmetic (base colour x texel RGB, metallic and roughness x their
 *     channel, occlusion 1 + strength (texel - 1), emission x texel RGB, the
 *     normal map as shading_normal_from_map with normal_scale);
 *  4. the lane's material row from those values with textured_rows' arithmetic.
 *     A value equal to its factor keeps the row's own numbers (derived on the host
 *     in float64), so a texel of 1 draws the untextured frame's bytes.
 * The lane then shades with that row and the mapped normal (shadows and the
 * environment included); the texture's occlusion multiplies the split sum
 * (the row's ao the ambient term, as textured_rows has it) and the emission is
 * added before display, as the G-buffer path's composite.
 *
 * One code path: a group's lanes are taken one (material, object) at a time (the
 * usual group has one), and the slots one after another in a loop that is not
 * unrolled, so the footprint and the texel reads are inlined once, not once a slot
 * (each inlined copy is CPU time in every cold build of a textured frame). The footprint
 * (levels, texel indices, weights) is made once for the slots that share a
 * texture size, filter, wrap and uv map, and a texture's texels read once for the
 * slots that read it (the host merges a material's metallic, roughness and
 * occlusion maps of one footprint into one texture).
 *
 * Layouts (pbrviz.cl.fused_textures): the scene's textures packed as
 * texturing.cl reads them (tx_texels, tx_desc 6 ints a texture, tx_levels);
 * tx_mats = TEXM_HEADER floats (the ray cone: gamma, or the parallel camera's
 * pixel height), then TEXM_STRIDE floats per material: flags (1 textured,
 * 2 emits, 4 a slot reads a texture's alpha), emission (3), base colour (3),
 * metallic, roughness, occlusion strength, ao, normal scale, dielectric F0, edge
 * tint (3), 1 where eta is derived from the base colour, the model's minimum
 * roughness, then per slot of
 * TEXTURE_SLOTS' order TEXM_SLOT floats: texture (-1 none), channel, 1 with a
 * transform, abs(det) of its scale, the 2 x 3 matrix row-major.
 *
 * Length: one feature's kernel side in one place.
 */
#ifndef PBRVIZ_FRAME_TEX_H
#define PBRVIZ_FRAME_TEX_H

/* texture.cl's wrap and filter codes (its functions are per pixel; none is called here) */
#if PBRVIZ_WIDTH == 8
#define FRAME_TEX_WIDTH 8
#else
#define FRAME_TEX_WIDTH 16
#endif
#undef PBRVIZ_WIDTH
#define PBRVIZ_WIDTH 1
#include "texture.cl"
#undef PBRVIZ_WIDTH
#define PBRVIZ_WIDTH FRAME_TEX_WIDTH
/* texture.cl turns contraction off for what follows: the frame's own code keeps the default */
#pragma OPENCL FP_CONTRACT ON

#define TEXM_HEADER 4
#define TEXM_STRIDE 84
#define TEXM_SLOTS 24
#define TEXM_SLOT 10
#define TX_BASE 0
#define TX_METALLIC 1
#define TX_ROUGHNESS 2
#define TX_NORMAL 3
#define TX_OCCLUSION 4
#define TX_EMISSIVE 5
#define TX_N_SLOTS 6

#ifndef TX_ALPHA_G
#error "frame_tex.h needs TX_ALPHA_G (0 alpha, 1 roughness, 2 k-direct, 3 k-ibl) and TX_F90"
#endif

typedef union { RINT v; int a[PBRVIZ_WIDTH]; } tx_i;

/* conversions and floor inlined (PoCL leaves the built-ins as calls, which spill the
 * live vectors): truncation toward zero, as convert_int / convert_float */
#define TX_CONVERT_INT(x) __builtin_convertvector(x, RINT)
#define TX_CONVERT_REAL(x) __builtin_convertvector(x, REAL)

/* floor(x) lane by lane, bit for bit but the sign of a zero: below 2^23 truncate and
 * step down where that rounded up; from 2^23 on (and NaN) every float is its own floor */
static PBRVIZ_FN REAL tx_floor(REAL x)
{
    REAL t = TX_CONVERT_REAL(TX_CONVERT_INT(x));
    t = t - select((REAL)(0.0f), (REAL)(1.0f), t > x);
    return select(x, t, fabs(x) < 0x1p23f);
}

/* tx_floor for |x| <= 2^24 (texel coordinates, clamped; a level; u in [-1/2, 1/2]): there
 * truncation is exact, so no case for the large floats */
static PBRVIZ_FN REAL tx_floor_small(REAL x)
{
    REAL t = TX_CONVERT_REAL(TX_CONVERT_INT(x));
    return t - select((REAL)(0.0f), (REAL)(1.0f), t > x);
}

/* atan2(y, x) for W lanes without a call (PoCL's vector atan2 is one per lane): the angle of
 * min / max in [0, 1], reduced to [-tan(pi/8), tan(pi/8)] by (min - max) / (min + max) + pi/4
 * (one division either way), where Cephes' atanf polynomial holds to about 2e-7 (Moshier, Cephes
 * Math Library, atanf.c), then the octant and quadrant from |y| > |x| and the signs, as atan2
 * (atan2(+-0, -0) = +-pi). */
static PBRVIZ_FN REAL tx_atan2(REAL y, REAL x)
{
    REAL ax = fabs(x), ay = fabs(y);
    REAL mx = fmax(ax, ay), mn = fmin(ax, ay);
    RINT big = mn > 0.41421356237309503f * mx;
    REAL r = select(mn, mn - mx, big) / select(mx, mn + mx, big);
    r = select(r, (REAL)(0.0f), mx == 0.0f);
    REAL z = r * r;
    REAL a = ((((8.05374449538e-2f * z - 1.38776856032e-1f) * z + 1.99777106478e-1f) * z - 3.33329491539e-1f)
              * z * r + r) + select((REAL)(0.0f), (REAL)(0.78539816339744830962f), big);
    a = select(a, 1.57079632679489661923f - a, ay > ax);
    a = select(a, PBRVIZ_PI - a, AS_RINT(x) < 0);
    return select(a, -a, AS_RINT(y) < 0);
}

/* log2(x) for W lanes without a call (PoCL's vector log2 is one): x = m 2^e with m in
 * [sqrt(1/2), sqrt(2)), log2 m = (2 / ln 2) atanh(s), s = (m - 1) / (m + 1), |s| <= 0.172, by its
 * series to s^9 (the rest under 2e-8: a level of detail, whose fraction weighs two texels).
 * 0 and subnormals give -inf, inf gives inf and NaN NaN, as log2 where it matters here
 * (tx_footprint clamps the level; fmax(NaN, 0) = 0). */
static PBRVIZ_FN REAL tx_log2(REAL x)
{
    RINT b = AS_RINT(x);
    RINT ex = (b >> 23) & 0xff;
    REAL m = AS_REAL((b & 0x007fffff) | 0x3f800000);   /* [1, 2) */
    RINT up = m > 1.41421356237309505f;
    m = select(m, m * 0.5f, up);
    REAL e = TX_CONVERT_REAL(ex - 127 - up);          /* up is -1 where true */
    REAL s = (m - 1.0f) / (m + 1.0f);
    REAL s2 = s * s;
    REAL p = s * (2.88539008177792681f + s2 * (0.961796693925975604f + s2 * (0.577078016355585363f
                 + s2 * (0.412198583111132402f + s2 * 0.320598897975325202f))));
    REAL l = e + p;
    l = select(l, (REAL)(-INFINITY), ex == 0);
    return select(l, x, ex == 0xff);
}

/* tx_gulbrandsen (pbrviz.models.gulbrandsen_eta_k in float32), one channel of W lanes */
static PBRVIZ_FN void tx_gulbrandsen_w(REAL reflectivity, float edge_tint, REAL* eta, REAL* k)
{
    REAL r = clamp(reflectivity, PBRVIZ_GULBRANDSEN_R_MIN, PBRVIZ_GULBRANDSEN_R_MAX);
    float g = clamp(edge_tint, 0.0f, 1.0f);
    REAL sr = sqrt(r);
    REAL n = g * (1.0f - r) / (1.0f + r) + (1.0f - g) * (1.0f + sr) / (1.0f - sr);
    *eta = n;
    *k = sqrt(fmax(r * (n + 1.0f) * (n + 1.0f) - (n - 1.0f) * (n - 1.0f), 0.0f) / (1.0f - r));
}

/* ---- the texel footprint: texture.cl's addressing for W lanes ----------------- */

/* texel indices in the texture, weights; win: the group's lanes read within the 3 x 2 texels
 * at m, m + 1, m + 2 and those + s, a lane's i00 = m + d (tx_window) */
typedef struct { RINT i00, i10, i01, i11; REAL fx, fy; RINT d; int win, m, s, dmax; } TxBil;
typedef struct { TxBil a, b; REAL f; } TxTri;                      /* two levels, mixed by f */

/* texel_wrap for W lanes (n per lane: lanes may sit on different levels) */
static PBRVIZ_FN RINT tx_wrap(RINT i, RINT n, int mode, int pow2)
{
    if (mode == TEXTURE_WRAP_CLAMP_TO_EDGE) return min(max(i, (RINT)(0)), n - 1);
    RINT p = mode == TEXTURE_WRAP_MIRRORED_REPEAT ? 2 * n : n;
    RINT r;
    if (pow2) {
        r = i & (p - 1);                   /* i mod p for a power of two, negative i too */
    } else {   /* i mod p, by a float quotient corrected by one step either way (|i| <= 2^24 + 1) */
        r = i - TX_CONVERT_INT(tx_floor(TX_CONVERT_REAL(i) / TX_CONVERT_REAL(p))) * p;
        r = select(r, r + p, r < 0);
        r = select(r, r - p, r >= p);
    }
    if (mode == TEXTURE_WRAP_REPEAT) return r;
    RINT a = r - n;
    return (n - 1) - select(-(1 + a), a, a >= 0);
}

/* texel_coord for W lanes */
static PBRVIZ_FN REAL tx_coord(REAL u, RINT n, float shift)
{
    u = select(u, (REAL)(0.0f), isnan(u) | (fabs(u) == INFINITY));
    return clamp(u * TX_CONVERT_REAL(n) - shift, -0x1p24f, 0x1p24f);
}

/* the smallest of the lanes' values where keep (INT_MAX where none) */
static PBRVIZ_FN int tx_lanes_min(RINT x, RINT keep)
{
    x = select((RINT)(INT_MAX), x, keep);
#if PBRVIZ_WIDTH == 16
    int8 a8 = min(x.lo, x.hi);
#else
    int8 a8 = x;
#endif
    int4 a4 = min(a8.lo, a8.hi);
    int2 a2 = min(a4.lo, a4.hi);
    return min(a2.x, a2.y);
}

/* Whether the group's lanes (the others read what they like) read their four texels within
 * two rows of three neighbours: the magnified usual group, whose 8 or 16 pixels fall within
 * one or two texels a row. Then tx_bilinear_read loads those 6 texels once and picks a lane's
 * four by its offset d (the same texels as the lane's own loads, so the same numbers). */
static PBRVIZ_FN void tx_window(TxBil* b, RINT lanes)
{
    b->m = tx_lanes_min(b->i00, lanes);
    RINT st = b->i01 - b->i00;
    b->s = tx_lanes_min(st, lanes);
    b->d = b->i00 - b->m;
    RINT ok = ((b->d == 0) | (b->d == 1)) & (b->i10 == b->i00 + 1) & (st == b->s) & (b->i11 == b->i10 + st);
    b->win = all(ok | ~lanes);
    b->d = select((RINT)(0), b->d, lanes);
    b->dmax = any(b->d == 1) ? 1 : 0;
}

/* texture_bilinear's four texels and weights in one level (off, w, h per lane); nearest:
 * texture_nearest's texel four times with weights 0, which reads it exactly */
static PBRVIZ_FN void tx_bilinear_at(REAL u, REAL v, RINT off, RINT w, RINT h, int ws, int wt, int pow2,
                                     int nearest, RINT lanes, TxBil* b)
{
#pragma OPENCL FP_CONTRACT OFF
    float shift = nearest ? 0.0f : 0.5f;
    REAL x = tx_coord(u, w, shift), y = tx_coord(v, h, shift);
    REAL x0 = tx_floor_small(x), y0 = tx_floor_small(y);
    RINT i = TX_CONVERT_INT(x0), j = TX_CONVERT_INT(y0);
    RINT c0, c1, r0, r1;
    if (ws == TEXTURE_WRAP_REPEAT && wt == TEXTURE_WRAP_REPEAT && pow2) {
        /* the usual texture (glTF's default wrap, a power-of-two size): i mod n by a mask. Its own
         * branch: the compiler would otherwise compute every wrap mode (a division among them) and
         * select */
        RINT mw = w - 1, mh = h - 1;
        c0 = i & mw; c1 = (i + 1) & mw;
        r0 = off + (j & mh) * w; r1 = off + ((j + 1) & mh) * w;
    } else {
        c0 = tx_wrap(i, w, ws, pow2); c1 = tx_wrap(i + 1, w, ws, pow2);
        r0 = off + tx_wrap(j, h, wt, pow2) * w; r1 = off + tx_wrap(j + 1, h, wt, pow2) * w;
    }
    b->i00 = r0 + c0;
    if (nearest) {
        b->fx = b->fy = (REAL)(0.0f);
        b->i10 = b->i01 = b->i11 = b->i00;
        b->win = 0;
        return;
    }
    b->fx = x - x0;
    b->fy = y - y0;
    b->i10 = r0 + c1; b->i01 = r1 + c0; b->i11 = r1 + c1;
    tx_window(b, lanes);
}

/* texture_sample's footprint at (u, v) for a level of detail lod = 0.5 log2(rho_n / rho_d)
 * (rho = the texels per pixel squared, texture_lod_constant + ray_cone_lod): trilinear the two
 * levels around lod (clamped to the pyramid), bilinear and nearest level 0. Where every lane of
 * the group has rho_n <= rho_d (magnified, lod <= 0: level 0 alone) neither the division nor the
 * log2 is taken, and the texel addresses wait for the uv only (the branch is predicted: most
 * groups are magnified). */
static PBRVIZ_FN void tx_footprint(global const int* lv, int n_levels, int ws, int wt, int filter,
                                   REAL u, REAL v, REAL rho_n, REAL rho_d, RINT lanes, TxTri* t)
{
#pragma OPENCL FP_CONTRACT OFF
    int pow2 = (lv[1] & (lv[1] - 1)) == 0 && (lv[2] & (lv[2] - 1)) == 0;   /* then every level's size is */
    int nearest = filter == TEXTURE_FILTER_NEAREST;
    if (filter != TEXTURE_FILTER_TRILINEAR || all((rho_n <= rho_d) | ~lanes)) {
        t->f = (REAL)(0.0f);
        tx_bilinear_at(u, v, (RINT)(lv[0]), (RINT)(lv[1]), (RINT)(lv[2]), ws, wt, pow2, nearest, lanes, &t->a);
        return;
    }
    REAL rho = rho_n / rho_d;   /* a grazing ray or the sphere's pole: inf, the coarsest level */
    /* fmax(NaN, 0) = 0: a footprint without information (0 * inf) reads level 0 */
    REAL l = fmin(fmax(0.5f * tx_log2(rho), 0.0f), (float)(n_levels - 1));
    REAL l0 = tx_floor_small(l);
    t->f = l - l0;
    RINT k3 = 3 * TX_CONVERT_INT(l0);
    global const int* lv1 = lv + 1;
    global const int* lv2 = lv + 2;
#pragma nounroll
    for (int level = 0; level < 2; ++level) {   /* the level below lod, then the one above */
        RINT off, w, h;
        if (all(k3 == (RINT)(k3.s0))) {   /* every lane on one level */
            int k = k3.s0;
            off = (RINT)(lv[k]); w = (RINT)(lv[k + 1]); h = (RINT)(lv[k + 2]);
        } else {
            off = GATHER_I(lv, k3); w = GATHER_I(lv1, k3); h = GATHER_I(lv2, k3);
        }
        tx_bilinear_at(u, v, off, w, h, ws, wt, pow2, nearest, lanes, level ? &t->b : &t->a);
        if (all(t->f == 0.0f)) return;   /* no second level read (tx_read_w) */
        k3 = min(k3 + 3, (RINT)(3 * (n_levels - 1)));
    }
}

/* ---- texel reads: four channels of W lanes ------------------------------------ */

typedef struct { REAL x, y, z, w; } TxTexel;

/* the float4 texels t[i] of 8 lanes, transposed into channels: two lanes' texels a
 * 256-bit register, then a 4 x 4 transpose in each half */
static PBRVIZ_FN void tx_load8(global const float4* t, int8 i, float8* x, float8* y, float8* z, float8* w)
{
    float8 a = (float8)(t[i.s0], t[i.s4]), b = (float8)(t[i.s1], t[i.s5]);
    float8 c = (float8)(t[i.s2], t[i.s6]), d = (float8)(t[i.s3], t[i.s7]);
    float8 ab0 = __builtin_shufflevector(a, b, 0, 8, 1, 9, 4, 12, 5, 13);     /* x0 x1 y0 y1 | x4 x5 y4 y5 */
    float8 ab1 = __builtin_shufflevector(a, b, 2, 10, 3, 11, 6, 14, 7, 15);   /* z0 z1 w0 w1 | ... */
    float8 cd0 = __builtin_shufflevector(c, d, 0, 8, 1, 9, 4, 12, 5, 13);
    float8 cd1 = __builtin_shufflevector(c, d, 2, 10, 3, 11, 6, 14, 7, 15);
    *x = __builtin_shufflevector(ab0, cd0, 0, 1, 8, 9, 4, 5, 12, 13);
    *y = __builtin_shufflevector(ab0, cd0, 2, 3, 10, 11, 6, 7, 14, 15);
    *z = __builtin_shufflevector(ab1, cd1, 0, 1, 8, 9, 4, 5, 12, 13);
    *w = __builtin_shufflevector(ab1, cd1, 2, 3, 10, 11, 6, 7, 14, 15);
}

static PBRVIZ_FN void tx_corner(global const float4* t, RINT i, TxTexel* c)
{
#if PBRVIZ_WIDTH == 8
    tx_load8(t, i, &c->x, &c->y, &c->z, &c->w);
#else
    float8 x0, y0, z0, w0, x1, y1, z1, w1;
    tx_load8(t, i.lo, &x0, &y0, &z0, &w0);
    tx_load8(t, i.hi, &x1, &y1, &z1, &w1);
    c->x = (float16)(x0, x1); c->y = (float16)(y0, y1); c->z = (float16)(z0, z1); c->w = (float16)(w0, w1);
#endif
}

/* a + (b - a) f per channel, as texture.cl writes it (contraction off); alpha only with four */
static PBRVIZ_FN void tx_lerp(TxTexel* a, TxTexel* b, REAL f, int four, TxTexel* out)
{
#pragma OPENCL FP_CONTRACT OFF
    out->x = a->x + (b->x - a->x) * f;
    out->y = a->y + (b->y - a->y) * f;
    out->z = a->z + (b->z - a->z) * f;
    out->w = four ? a->w + (b->w - a->w) * f : (REAL)(0.0f);
}

/* the lanes' texel of two neighbours: a, or b where one */
static PBRVIZ_FN void tx_pick(float4 a, float4 b, RINT one, int four, TxTexel* out)
{
    out->x = select((REAL)(a.x), (REAL)(b.x), one);
    out->y = select((REAL)(a.y), (REAL)(b.y), one);
    out->z = select((REAL)(a.z), (REAL)(b.z), one);
    out->w = four ? select((REAL)(a.w), (REAL)(b.w), one) : (REAL)(0.0f);
}

/* bilinear in one level; four: with the alpha channel (else it reads 0) */
static PBRVIZ_FN void tx_bilinear_read(global const float4* t, TxBil* b, int four, TxTexel* out)
{
    TxTexel t00, t10, t01, t11, top, bot;
    if (b->win) {   /* 6 texels (4 when no lane is one on), each lane's four picked by d */
        global const float4* p = t + b->m;
        global const float4* q = p + b->s;
        float4 a0 = p[0], a1 = p[1], a2 = p[1 + b->dmax], b0 = q[0], b1 = q[1], b2 = q[1 + b->dmax];
        RINT one = b->d == 1;
        tx_pick(a0, a1, one, four, &t00);
        tx_pick(a1, a2, one, four, &t10);
        tx_pick(b0, b1, one, four, &t01);
        tx_pick(b1, b2, one, four, &t11);
    } else {
        tx_corner(t, b->i00, &t00);
        tx_corner(t, b->i10, &t10);
        tx_corner(t, b->i01, &t01);
        tx_corner(t, b->i11, &t11);
    }
    tx_lerp(&t00, &t10, b->fx, four, &top);
    tx_lerp(&t01, &t11, b->fx, four, &bot);
    tx_lerp(&top, &bot, b->fy, four, out);
}

/* the texels of the texture that starts at t under footprint fp, W lanes */
static PBRVIZ_FN void tx_read_w(global const float4* t, TxTri* fp, int four, TxTexel* out)
{
    tx_bilinear_read(t, &fp->a, four, out);
    if (all(fp->f == 0.0f)) return;     /* on a level: no second read */
    TxTexel b, mix;
    tx_bilinear_read(t, &fp->b, four, &b);
    tx_lerp(out, &b, fp->f, four, &mix);
    RINT on = fp->f == 0.0f;
    out->x = select(mix.x, out->x, on); out->y = select(mix.y, out->y, on);
    out->z = select(mix.z, out->z, on); out->w = select(mix.w, out->w, on);
}

/* shading_normal_from_map for W lanes. Only the result's direction counts, so neither the
 * tangent-space normal nor the tangent is normalised first: with T the tangent made orthogonal
 * to N and B = N x T (both of length |T|), T x + B y + N z |T| points where normalize(T) x +
 * normalize(B) y + N z does. N is the frame's normal, normalised where it was made. */
static PBRVIZ_FN REAL3 tx_normal_from_map(REAL3 texel, float scale, REAL3 N, REAL3 tangent)
{
    REAL3 nt = r3((texel.x * 2.0f - 1.0f) * scale, (texel.y * 2.0f - 1.0f) * scale, texel.z * 2.0f - 1.0f);
    REAL3 T = r3_sub(tangent, r3_scale(N, r3_dot(N, tangent)));
    REAL t2 = r3_dot(T, T);
    /* a tangent along the normal (or zero) spans no tangent plane, and a zero tangent-space vector
     * has no direction: the unperturbed normal, as tangent_to_world and decode_normal_texel */
    RINT ok = (t2 > 0.0f) & (r3_dot(nt, nt) > 0.0f);
    REAL3 o = r3_add(r3_add(r3_scale(T, nt.x), r3_scale(r3_cross(N, T), nt.y)), r3_scale(N, nt.z * sqrt(t2)));
    REAL o2 = r3_dot(o, o);
    ok &= o2 > 0.0f;
    return r3_where(ok, r3_scale(o, 1.0f / sqrt(select((REAL)(1.0f), o2, ok))), N);
}

/* ---- one material on one sphere or plane ------------------------------------- */

/* The lanes `lanes` (all of material tm, on object `index` of kind 1 sphere or 2 plane):
 * m, n, emission and occlusion as the material pass gives them. */
static PBRVIZ_FN void tx_wide(REAL3 P, REAL3 N, REAL3 d, REAL t, int kind, int index, int parallel, float cone_k,
                              RINT lanes, global const float* tm, global const float4* spheres,
                              global const float4* planes, global const float4* texels, global const int* desc,
                              global const int* levels, MaterialParams* m, REAL3* n, REAL3* emission,
                              REAL* occlusion)
{
    float3 e = vload3(0, tm + 1);
    *emission = r3_where(lanes, r3(e.x, e.y, e.z), *emission);
    if (!((int)tm[0] & 1)) return;   /* emits, reads no texture */
    /* the uv density rho = rho_n / rho_d, a division only where a level of detail needs it */
    REAL u = (REAL)(0.0f), v = (REAL)(0.0f), rho_n = (REAL)(1.0f), rho_d = (REAL)(1.0f);
    REAL3 tangent = r3((REAL)(1.0f), (REAL)(0.0f), (REAL)(0.0f));   /* its length is the normal map's affair */
    if (kind == 1) {   /* uv.cl's sphere_uv, sphere_tangent, sphere_uv_density */
        float4 c = spheres[index];
        REAL dx = P.x - c.x, dy = P.y - c.y, dz = P.z - c.z;
        REAL rxy = sqrt(dx * dx + dy * dy);
        u = tx_atan2(dy, dx) * (0.5f * PBRVIZ_INV_PI);
        u = u - tx_floor_small(u);
        v = tx_atan2(rxy, dz) * PBRVIZ_INV_PI;
        RINT axis = !(rxy > 0.0f);
        tangent = r3(select(-dy, (REAL)(0.0f), axis), select(dx, (REAL)(1.0f), axis), (REAL)(0.0f));
        /* 1 / (2 pi^2 |d| |d.xy|), |d| the radius on the surface (to rounding: a level of detail) */
        rho_d = (2.0f * PBRVIZ_PI * PBRVIZ_PI * c.w) * rxy;
    } else if (kind == 2) {   /* plane_uv, plane_tangent, plane_uv_density */
        float4 a = planes[3 * index];
        float3 nrm = planes[3 * index + 1].xyz, au = planes[3 * index + 2].xyz, av = cross(nrm, au);
        float size = a.w > 0.0f ? 2.0f * a.w : 1.0f;   /* half size; infinite: 1 unit a repeat */
        REAL dx = P.x - a.x, dy = P.y - a.y, dz = P.z - a.z;
        u = 0.5f + (dx * au.x + dy * au.y + dz * au.z) / size;
        v = 0.5f - (dx * av.x + dy * av.y + dz * av.z) / size;
        tangent = r3((REAL)(au.x), (REAL)(au.y), (REAL)(au.z));
        rho_n = (REAL)(1.0f / (size * size));
    }
    REAL W = parallel ? (REAL)(cone_k) : cone_k * t;
    /* ray_cone_lod's log2 W - log2 abs(cos) and texture_lod_constant's 0.5 log2(rho det w h) in one
     * log2 per footprint (tx_footprint): 0.5 log2(rho det w h W^2 / cos^2) */
    REAL cos_v = r3_dot(N, d);
    rho_n = rho_n * (W * W);
    rho_d = rho_d * (cos_v * cos_v);
    u = select((REAL)(0.0f), u, lanes);     /* lanes outside the group read texel 0 */
    v = select((REAL)(0.0f), v, lanes);

    /* the slots' values: RGB, or the slot's channel in .x */
    REAL gx[TX_N_SLOTS], gy[TX_N_SLOTS], gz[TX_N_SLOTS];
    int has = 0;
    TxTri fp;
    TxTexel got;
    /* the footprint's key: size, levels, wrap, filter, det (-1: none yet; a transformed slot its own) */
    int fw = -1, fh = -1, fn = -1, fs = -1, ft = -1, ff = -1, fdet = -1;
    int read_tex = -1;
    int four = (int)tm[0] & 4;   /* a slot reads a texture's alpha */
    global const float* sl = tm + TEXM_SLOTS;
#pragma nounroll
    for (int i = 0; i < TX_N_SLOTS; ++i) {
        /* TEXTURE_SLOTS' order but the occlusion before the normal: the slots that may share
         * the host's merged texture one after another, so it is read once */
        int s = i == 3 ? TX_OCCLUSION : i == 4 ? TX_NORMAL : i;
        global const float* q = sl + s * TEXM_SLOT;
        int tex = (int)q[0];
        if (tex < 0) continue;
        has |= 1 << s;
        global const int* dd = desc + 6 * tex;
        global const int* lv = levels + dd[1];
        int w = lv[1], h = lv[2], det = as_int(q[3]);
        int moved = q[2] != 0.0f;
        if (moved | (w != fw) | (h != fh) | (dd[2] != fn) | (dd[3] != fs) | (dd[4] != ft) | (dd[5] != ff)
            | (det != fdet)) {
            REAL uu = u, vv = v;
            if (moved) { uu = (q[4] * u + q[5] * v) + q[6]; vv = (q[7] * u + q[8] * v) + q[9]; }
            tx_footprint(lv, dd[2], dd[3], dd[4], dd[5], uu, vv, rho_n * (q[3] * (float)w * (float)h), rho_d,
                         lanes, &fp);
            fw = moved ? -2 : w; fh = h; fn = dd[2]; fs = dd[3]; ft = dd[4]; ff = dd[5]; fdet = det;
            read_tex = -1;
        }
        if (tex != read_tex) {
            tx_read_w(texels + dd[0], &fp, four, &got);
            read_tex = tex;
        }
        int ch = (int)q[1];
        gx[s] = s == TX_BASE || s == TX_NORMAL || s == TX_EMISSIVE || ch == 0 ? got.x
                : ch == 1 ? got.y : ch == 2 ? got.z : got.w;
        gy[s] = got.y;
        gz[s] = got.z;
    }
#define TX_HAS(s) (has & (1 << (s)))
    REAL3 base = m->albedo;
    REAL metal = m->metallic;
    RINT changed = (RINT)(0);
    if (TX_HAS(TX_BASE)) {
        float3 bf = vload3(0, tm + 4);
        base = r3(bf.x * gx[TX_BASE], bf.y * gy[TX_BASE], bf.z * gz[TX_BASE]);
        changed = (base.x != bf.x) | (base.y != bf.y) | (base.z != bf.z);
    }
    if (TX_HAS(TX_METALLIC)) {
        metal = tm[7] * gx[TX_METALLIC];
        changed |= metal != tm[7];
    }
    changed &= lanes;
    if (any(changed)) {   /* textured_rows: albedo, metallic, F0, F90 and the conductor index */
        REAL f0_d = (REAL)(tm[12]);
        REAL3 f0 = r3(f0_d + (base.x - f0_d) * metal, f0_d + (base.y - f0_d) * metal, f0_d + (base.z - f0_d) * metal);
        m->albedo = r3_where(changed, base, m->albedo);
        m->metallic = select(m->metallic, metal, changed);
        m->f0 = r3_where(changed, f0, m->f0);
#if TX_F90 == 0
        m->f90 = r3_where(changed, r3_splat(1.0f), m->f90);
#else
        REAL o = fmin(fmax(16.5f * (f0.x + f0.y + f0.z), 0.0f), 1.0f);
        REAL3 f90 = r3(o, o, o);
#if TX_F90 == 2
        float3 et = vload3(0, tm + 13);
        f90 = r3(o + (et.x - o) * metal, o + (et.y - o) * metal, o + (et.z - o) * metal);
#endif
        m->f90 = r3_where(changed, f90, m->f90);
#endif
#if MODEL_F == F_CONDUCTOR || MODEL_F == F_EXACT_MIX   /* only these Fresnel terms read the index */
        if (TX_HAS(TX_BASE) && tm[16] != 0.0f) {
            float3 et = vload3(0, tm + 13);
            REAL3 eta, k;
            tx_gulbrandsen_w(base.x, et.x, &eta.x, &k.x);
            tx_gulbrandsen_w(base.y, et.y, &eta.y, &k.y);
            tx_gulbrandsen_w(base.z, et.z, &eta.z, &k.z);
            m->eta = r3_where(changed, eta, m->eta);
            m->k = r3_where(changed, k, m->k);
        }
#endif
    }
    if (TX_HAS(TX_ROUGHNESS)) {
        REAL rough = tm[8] * gx[TX_ROUGHNESS];
        RINT ch = lanes & (rough != tm[8]);
        REAL r = fmax(rough, tm[17]);
        REAL alpha = fmax(r * r, PBRVIZ_ALPHA_MIN);   /* the clamp D applies, as material_params */
        m->alpha_d = select(m->alpha_d, alpha, ch);
#if TX_ALPHA_G == 0
        m->alpha_g = select(m->alpha_g, alpha, ch);
#elif TX_ALPHA_G == 1
        m->alpha_g = select(m->alpha_g, r, ch);
#elif TX_ALPHA_G == 2
        m->alpha_g = select(m->alpha_g, (r + 1.0f) * (r + 1.0f) / 8.0f, ch);   /* k_schlick_direct */
#else
        m->alpha_g = select(m->alpha_g, alpha / 2.0f, ch);                     /* k_schlick_ibl */
#endif
    }
    if (TX_HAS(TX_OCCLUSION)) {
        REAL occ = 1.0f + tm[9] * (gx[TX_OCCLUSION] - 1.0f);
        *occlusion = select(*occlusion, occ, lanes);
        m->ao = select(m->ao, tm[10] * occ, lanes & (occ != 1.0f));
    }
    if (TX_HAS(TX_EMISSIVE))
        *emission = r3_where(lanes, r3_mul(*emission, r3(gx[TX_EMISSIVE], gy[TX_EMISSIVE], gz[TX_EMISSIVE])),
                             *emission);
    if (TX_HAS(TX_NORMAL))
        *n = r3_where(lanes, tx_normal_from_map(r3(gx[TX_NORMAL], gy[TX_NORMAL], gz[TX_NORMAL]), tm[11], N, tangent),
                      *n);
#undef TX_HAS
}

/* The W lanes: m and n become the textured row and the mapped normal of every
 * covered lane whose material reads a texture; emission and occlusion (the
 * texture's, 1 without) come back for the caller to add / multiply. */
static PBRVIZ_FN void frame_textures(REAL3 pos, REAL3 rd, REAL t, RINT kind, RINT index, IDX id, RINT cov,
                                     int parallel, global const float4* spheres, global const float4* planes,
                                     global const float4* texels, global const int* desc,
                                     global const int* levels, global const float* tx_mats,
                                     MaterialParams* m, REAL3* n, REAL3* emission, REAL* occlusion)
{
    *emission = r3_splat(0.0f);
    *occlusion = (REAL)(1.0f);
    global const float* mats = tx_mats + TEXM_HEADER;
    RINT ids = select((RINT)(-1), id, cov);
    /* the lanes whose material is textured or emits (flags != 0) */
    RINT todo = (ids >= 0) & (GATHER(mats, select((RINT)(0), ids * TEXM_STRIDE, ids >= 0), 0) != 0.0f);
    REAL3 N = *n;
    while (any(todo)) {   /* one (material, object) at a time: the usual group has one */
        tx_i td, ii, kd, ix;
        td.v = todo; ii.v = ids; kd.v = kind; ix.v = index;
        int j0 = 0;
        while (!td.a[j0]) ++j0;
        RINT lanes = todo & (ids == ii.a[j0]) & (kind == kd.a[j0]) & (index == ix.a[j0]);
        tx_wide(pos, N, rd, t, kd.a[j0], ix.a[j0], parallel, tx_mats[0], lanes, mats + ii.a[j0] * TEXM_STRIDE,
                spheres, planes, texels, desc, levels, m, n, emission, occlusion);
        todo &= ~lanes;
    }
}

#endif
