/* texture.cl -- textures sampled by pbrviz's own arithmetic (twin: pbrviz/texture/texture_np.py).
 *
 * A texture is a plain buffer of float4 texels (RGBA, linear values, float32),
 * row-major, row 0 = the top row of the image. A mip pyramid is its levels one
 * after another in one buffer, described by an int table
 * levels[3 k + 0, 1, 2] = (offset in texels, width, height), level 0 first,
 * each level half the one before (pbrviz/texture/mip.py builds it). No device
 * sampler or image object is used, so the OpenCL and NumPy results agree
 * texel for texel (the same texels, the same weights).
 *
 * Conventions (glTF 2.0 specification; OpenGL 4.6 core, section 8.14, for
 * the texel arithmetic glTF's samplers refer to):
 *  - (u, v) = (0, 0) is the top-left corner of the image and (1, 1) the
 *    bottom-right (glTF 3.8.3 "Images");
 *  - texel centres sit at ((col + 0.5) / width, (row + 0.5) / height): a
 *    bilinear read mixes columns floor(u w - 0.5) and floor(u w - 0.5) + 1
 *    with weight frac(u w - 0.5), rows likewise (OpenGL 8.14.2); a nearest
 *    read takes column floor(u w);
 *  - wrap modes per axis, applied to the integer texel index, with glTF's
 *    (WebGL's) enum values (glTF 3.8.4.3 "Wrapping"): REPEAT 10497,
 *    CLAMP_TO_EDGE 33071, MIRRORED_REPEAT 33648;
 *  - trilinear = LINEAR_MIPMAP_LINEAR: bilinear in the two levels around the
 *    level of detail, mixed by its fraction (glTF 3.8.4.2 "Filtering").
 *
 * Interpolation is written a + (b - a) f, so a constant texture reads back
 * exactly that constant at every weight and level. Contraction to fma is off
 * here, so the float32 roundings are the ones written.
 *
 * Per pixel only (PBRVIZ_WIDTH 1); every non-static function has a float64
 * NumPy twin of the same name and arguments.
 */
#ifndef PBRVIZ_TEXTURE_CL
#define PBRVIZ_TEXTURE_CL
#include "common.h"

#if PBRVIZ_WIDTH != 1
#error "texture.cl is written per pixel (PBRVIZ_WIDTH 1)"
#endif

#pragma OPENCL FP_CONTRACT OFF

/* glTF sampler wrap modes (WebGL enums); pbrviz.texture.types has the same numbers */
#define TEXTURE_WRAP_REPEAT 10497
#define TEXTURE_WRAP_CLAMP_TO_EDGE 33071
#define TEXTURE_WRAP_MIRRORED_REPEAT 33648
/* texture_sample's filters; pbrviz.texture.types.FILTER_CODES has the same numbers */
#define TEXTURE_FILTER_NEAREST 0
#define TEXTURE_FILTER_BILINEAR 1
#define TEXTURE_FILTER_TRILINEAR 2

/* ---- addressing --------------------------------------------------------- */

/* Texel index i (any int) of an axis of n >= 1 texels under wrap mode `mode`:
 * repeat i mod n; clamp-to-edge clamp(i, 0, n - 1); mirrored repeat
 * (n - 1) - mirror((i mod 2n) - n), mirror(a) = a >= 0 ? a : -(1 + a)
 * (OpenGL 4.6 Table 8.20). An unknown mode gives -1. */
int texel_wrap(int i, int n, int mode)
{
    if (mode == TEXTURE_WRAP_REPEAT) {
        int r = i % n;
        return r < 0 ? r + n : r;          /* C's % keeps the sign of i */
    }
    if (mode == TEXTURE_WRAP_CLAMP_TO_EDGE)
        return clamp(i, 0, n - 1);
    if (mode == TEXTURE_WRAP_MIRRORED_REPEAT) {
        int m = i % (2 * n);
        if (m < 0) m += 2 * n;             /* C's % keeps the sign of i */
        int a = m - n;
        return (n - 1) - (a >= 0 ? a : -(1 + a));
    }
    return -1;                             /* unknown mode: texel_fetch reads NaN (the host validates modes) */
}

/* The texel at column x, row y (any ints), wrapped per axis. */
float4 texel_fetch(global const float4* texels, int width, int height, int wrap_s, int wrap_t, int x, int y)
{
    int col = texel_wrap(x, width, wrap_s);
    int row = texel_wrap(y, height, wrap_t);
    if (col < 0 || row < 0) return (float4)(NAN);   /* an unknown wrap mode shows, never a silent default */
    return texels[row * width + col];
}

/* u n - shift, the texel-space coordinate of u on an axis of n texels */
static inline float texel_coord(float u, int n, float shift)
{
    if (!isfinite(u)) u = 0.0f;            /* a NaN / infinite coordinate (a degenerate hit) reads texel 0, not wild memory */
    float x = u * (float)n - shift;
    return clamp(x, -0x1p24f, 0x1p24f);    /* past 2^24 a float has no fraction left; keeps floor(x) + 1 an int */
}

/* ---- filtering ---------------------------------------------------------- */

/* The texel whose area holds (u, v): column floor(u w), row floor(v h), wrapped. */
float4 texture_nearest(global const float4* texels, int width, int height, int wrap_s, int wrap_t,
                       float u, float v)
{
    float x = floor(texel_coord(u, width, 0.0f));
    float y = floor(texel_coord(v, height, 0.0f));
    return texel_fetch(texels, width, height, wrap_s, wrap_t, (int)x, (int)y);
}

/* Bilinear read of one level at (u, v): the four texels around u w - 0.5,
 * v h - 0.5 (texel centres at half-integers), weighted by the fractions. */
float4 texture_bilinear(global const float4* texels, int width, int height, int wrap_s, int wrap_t,
                        float u, float v)
{
    float x = texel_coord(u, width, 0.5f);
    float y = texel_coord(v, height, 0.5f);
    float x0 = floor(x), y0 = floor(y);
    float fx = x - x0, fy = y - y0;        /* exact: x0 <= x < x0 + 1 */
    int i = (int)x0, j = (int)y0;
    float4 t00 = texel_fetch(texels, width, height, wrap_s, wrap_t, i, j);
    float4 t10 = texel_fetch(texels, width, height, wrap_s, wrap_t, i + 1, j);
    float4 t01 = texel_fetch(texels, width, height, wrap_s, wrap_t, i, j + 1);
    float4 t11 = texel_fetch(texels, width, height, wrap_s, wrap_t, i + 1, j + 1);
    float4 top = t00 + (t10 - t00) * fx;
    float4 bot = t01 + (t11 - t01) * fx;
    return top + (bot - top) * fy;
}

/* Trilinear read of a pyramid at level of detail `lod`: lod is clamped to
 * [0, n_levels - 1]; at an integer level (magnification, lod <= 0, included)
 * one bilinear read, else the two levels around lod mixed by its fraction. */
float4 texture_trilinear(global const float4* texels, global const int* levels, int n_levels,
                         int wrap_s, int wrap_t, float u, float v, float lod)
{
    /* fmax(NaN, 0) = 0: a footprint without information (0 * inf) reads level 0 */
    float l = fmin(fmax(lod, 0.0f), (float)(n_levels - 1));
    float l0 = floor(l);
    float f = l - l0;
    int k = (int)l0;
    float4 a = texture_bilinear(texels + levels[3 * k], levels[3 * k + 1], levels[3 * k + 2],
                                wrap_s, wrap_t, u, v);
    if (f == 0.0f) return a;               /* on a level: no second read (level 0 exactly when magnified) */
    float4 b = texture_bilinear(texels + levels[3 * k + 3], levels[3 * k + 4], levels[3 * k + 5],
                                wrap_s, wrap_t, u, v);
    return a + (b - a) * f;
}

/* One read with the texture's filter: nearest or bilinear read level 0,
 * trilinear reads the pyramid at `lod`. An unknown filter reads NaN. */
float4 texture_sample(global const float4* texels, global const int* levels, int n_levels,
                      int wrap_s, int wrap_t, int filter, float u, float v, float lod)
{
    if (filter == TEXTURE_FILTER_TRILINEAR)
        return texture_trilinear(texels, levels, n_levels, wrap_s, wrap_t, u, v, lod);
    if (filter == TEXTURE_FILTER_BILINEAR)
        return texture_bilinear(texels + levels[0], levels[1], levels[2], wrap_s, wrap_t, u, v);
    if (filter == TEXTURE_FILTER_NEAREST)
        return texture_nearest(texels + levels[0], levels[1], levels[2], wrap_s, wrap_t, u, v);
    return (float4)(NAN);                  /* unknown filter: shows, never a silent default (the host validates) */
}

/* ---- level of detail: ray cones ----------------------------------------- */
/* Akenine-Moeller, Nilsson, Andersson, Barre-Brisebois, Toth, Karras, "Texture
 * Level of Detail Strategies for Real-Time Ray Tracing", Ray Tracing Gems
 * (2019), ch. 20, the ray-cone method:
 *   lambda = Delta_0 + log2|W| - log2|n . d|,   Delta_0 = 0.5 log2(t_a / p_a),
 * t_a = w h |(t1x - t0x)(t2y - t0y) - (t2x - t0x)(t1y - t0y)| (twice the
 * triangle's area in texels), p_a = |(P1 - P0) x (P2 - P0)| (twice its world
 * area), W = the cone's width at the hit, n . d the cosine between the normal
 * and the ray. Here t_a / p_a = w h rho with rho = uv area per world area
 * (the "uv density"), so analytic surfaces (uv.cl) give rho directly. */

/* Spread angle of a primary ray cone, gamma = atan(2 tan(fov_y / 2) / height):
 * one pixel's angle for a vertical field of view fov_y (radians) over height pixels. */
float ray_cone_spread_angle(float fov_y, int height)
{
    return atan(2.0f * tan(0.5f * fov_y) / (float)height);
}

/* The cone's width after travelling t: W = W_0 + gamma t (a primary ray starts at W_0 = 0). */
float ray_cone_width(float width, float spread_angle, float t)
{
    return width + spread_angle * t;
}

/* rho = t_a / (p_a w h) of a triangle: |uv cross| / |position cross|. A
 * degenerate triangle (p_a = 0) gives inf: the coarsest level. */
float triangle_uv_density(float3 p0, float3 p1, float3 p2, float2 uv0, float2 uv1, float2 uv2)
{
    float2 a = uv1 - uv0, b = uv2 - uv0;
    float ta = fabs(a.x * b.y - b.x * a.y);
    float pa = length(cross(p1 - p0, p2 - p0));
    return ta / pa;
}

/* Delta_0 = 0.5 log2(rho w h) of a surface with uv density rho, for a width x height level 0. */
float texture_lod_constant(float uv_density, int width, int height)
{
    return 0.5f * log2(uv_density * (float)width * (float)height);
}

/* lambda = Delta_0 + log2|W| - log2|cos|: grazing (cos -> 0) gives +inf, the
 * coarsest level; texture_trilinear clamps. */
float ray_cone_lod(float lod_constant, float cone_width, float cos_theta)
{
    return lod_constant + log2(fabs(cone_width)) - log2(fabs(cos_theta));
}

/* ---- decoding ------------------------------------------------------------ */

/* IEC 61966-2-1 sRGB decode (glTF 3.9.2: base colour and emissive texels are
 * sRGB-encoded): c <= 0.04045 -> c / 12.92, else ((c + 0.055) / 1.055)^2.4. */
static inline float srgb_decode1(float c)
{
    return c <= 0.04045f ? c / 12.92f : pow((c + 0.055f) / 1.055f, 2.4f);
}

float3 decode_srgb(float3 c)
{
    return (float3)(srgb_decode1(c.x), srgb_decode1(c.y), srgb_decode1(c.z));
}

/* A tangent-space normal from a normal-texture texel (glTF 3.9.3): x, y, z =
 * 2 c - 1 (+x right, +y up in the image, +z out of the surface), x and y
 * times normal_scale, then normalised. */
float3 decode_normal_texel(float3 texel, float normal_scale)
{
    float3 n = (texel * 2.0f - 1.0f) * (float3)(normal_scale, normal_scale, 1.0f);
    /* a zero vector (texel (0.5, 0.5, 0.5), or scale 0 over blue 0.5) has no direction:
     * the unperturbed normal (NaN texels are refused on the host) */
    if (!(dot(n, n) > 0.0f)) return (float3)(0.0f, 0.0f, 1.0f);
    return normalize(n);
}

/* World normal of tangent-space n_ts in the frame (T, B, N): N = normalize(normal),
 * T = tangent.xyz made orthogonal to N (Gram-Schmidt; an interpolated tangent
 * need not be) and normalised, B = cross(N, T) * w with w = the sign of
 * tangent.w (glTF 3.7.2.1: bitangent = cross(normal, tangent.xyz) * tangent.w),
 * result normalize(T x + B y + N z). */
float3 tangent_to_world(float3 n_ts, float3 normal, float4 tangent)
{
    float3 N = normalize(normal);
    float3 T = tangent.xyz - N * dot(N, tangent.xyz);
    /* a tangent along the normal (or zero) spans no tangent plane: the map cannot be oriented, keep N */
    if (!(dot(T, T) > 0.0f)) return N;
    T = normalize(T);
    float w = tangent.w < 0.0f ? -1.0f : 1.0f;   /* glTF requires +-1; 0 counts as +1, not as a zero bitangent */
    float3 B = cross(N, T) * w;
    return normalize(T * n_ts.x + B * n_ts.y + N * n_ts.z);
}

/* The shading normal a normal-texture texel gives: decode_normal_texel, then tangent_to_world. */
float3 shading_normal_from_map(float3 texel, float normal_scale, float3 normal, float4 tangent)
{
    return tangent_to_world(decode_normal_texel(texel, normal_scale), normal, tangent);
}

/* glTF metallicRoughnessTexture (3.9.2): blue = metallic, green = roughness,
 * each times its factor; returned in the order of the name, (metallic, roughness). */
float2 unpack_metallic_roughness(float4 texel, float metallic_factor, float roughness_factor)
{
    return (float2)(texel.z * metallic_factor, texel.y * roughness_factor);
}

/* An ORM texel (red = occlusion, green = roughness, blue = metallic: glTF's
 * occlusion and metallicRoughness textures in one image, as VTK's ORM texture):
 * (occlusion, roughness, metallic) with occlusion = 1 + strength (red - 1)
 * (glTF 3.9.3) and roughness, metallic times their factors. */
float3 unpack_orm(float4 texel, float occlusion_strength, float roughness_factor, float metallic_factor)
{
    return (float3)(1.0f + occlusion_strength * (texel.x - 1.0f), texel.y * roughness_factor,
                    texel.z * metallic_factor);
}

#endif
