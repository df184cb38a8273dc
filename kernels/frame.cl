/* frame.cl -- the fused frame: ray cast + shade + tone map + encode in one
 * pass, W = 8 or 16 pixels of one row per work-item (PBRVIZ_WIDTH), 8-bit
 * RGB and a coverage byte out; no G-buffer round trip through memory.
 *
 * Byte-identical to the G-buffer path (raycast.cl, then shade_wide.cl): every
 * step below is the same operation, in the same order and with the same
 * contractions, as the scalar ray caster, done for W pixels at once, and the
 * shading is shade_wide.cl's own shade_point / display_color on the values
 * the G-buffer would have held (tests/test_frame.py compares the bytes on
 * every built-in scene and model). The built-ins have to be bit-identical
 * between their scalar and vector forms, which kernels/inline.h guarantees:
 * the host uses this kernel only with PBRVIZ_INLINE_BUILTINS=1.
 *
 * Primitives: analytic spheres (per-16x16-tile sphere lists when there are
 * many, SPHERE_TILES) with the float64 refinement of raycast.cl, planes, and
 * meshes through the BVH (HAS_MESH: bvh_packet.h, a packet traversal, and
 * raycast.cl's mesh_surface per hit lane). SHADOWS=1: shadow rays per lane
 * and light (frame_shadows), the G-buffer path's shadow_rays bit for bit.
 * New per-pixel lighting terms belong in shade_point (shade.cl): both paths
 * call it.
 *
 * Environments: ENV_LIGHT=1 adds the split sum (ibl.cl's
 * ibl_split_sum, written once for every width; the per-pixel split_sum_kernel
 * calls the same function) to the direct light, ENV_BACKGROUND=1 draws the
 * environment (envmap.cl's env_lookup) through background pixels. The map,
 * levels, table and irradiance come as the ibl_* arguments (unused otherwise).
 *
 * Layout: work-item (g, row) shades pixels [g W, g W + W) of `row`; the
 * output rows are padded to groups_x W pixels (padding is background).
 *
 * HAS_TEXTURES=1: textured and emissive materials, the material pass per lane
 * (frame_tex.h; its tx_* arguments are passed only then).
 *
 * FRAME_GBUFFER=1: no shading; the work-item writes raycast.cl's G-buffer of
 * its W pixels instead (gb_position, gb_normal, gb_material, gb_depth over
 * row-padded images; pbrviz.cl.fused.gbuffer_wide_cl): the values the frame
 * shades are the ones the scalar ray caster stores (tests/test_frame.py
 * compares them exactly), W pixels a work-item.
 */
#if PBRVIZ_WIDTH != 8 && PBRVIZ_WIDTH != 16
#error "frame.cl is compiled with -DPBRVIZ_WIDTH=8 or 16"
#endif
#include "shade_wide.cl"
#include "raycast.cl"
#include "bvh_packet.h"          /* meshes: the W rays traverse the BVH together */
#include "frame_cull.h"          /* FRAME_CULL: a light list per work-item */
#ifndef ENV_LIGHT
#define ENV_LIGHT 0
#endif
#ifndef ENV_BACKGROUND
#define ENV_BACKGROUND 0
#endif
#if ENV_LIGHT || ENV_BACKGROUND
#include "ibl.cl"
#endif
#ifndef HAS_TEXTURES
#define HAS_TEXTURES 0
#endif

#if PBRVIZ_WIDTH == 8
#define AS_RINT as_int8
#define AS_RUINT as_uint8
#define AS_REAL as_float8
#define AS_DINT as_long8
#define AS_DUINT as_ulong8
#define AS_DREAL as_double8
#define CONVERT_REAL convert_float8
#define CONVERT_DREAL convert_double8
#define CONVERT_DINT convert_long8
#define VSTOREW_U8 vstore8
#define VSTOREW_F vstore8
#define LANES ((int8)(0, 1, 2, 3, 4, 5, 6, 7))
typedef double8 DREAL;
typedef long8 DINT;
#else
#define AS_RINT as_int16
#define AS_RUINT as_uint16
#define AS_REAL as_float16
#define AS_DINT as_long16
#define AS_DUINT as_ulong16
#define AS_DREAL as_double16
#define CONVERT_REAL convert_float16
#define CONVERT_DREAL convert_double16
#define CONVERT_DINT convert_long16
#define VSTOREW_U8 vstore16
#define VSTOREW_F vstore16
#define LANES ((int16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15))
typedef double16 DREAL;
typedef long16 DINT;
#endif

/* one int per lane from t[r] (brdf.cl's GATHER is the float version, t[r + k]) */
#if PBRVIZ_WIDTH == 8
#define GATHER_I(t, r) ((int8)(t[r.s0], t[r.s1], t[r.s2], t[r.s3], t[r.s4], t[r.s5], t[r.s6], t[r.s7]))
#else
#define GATHER_I(t, r) ((int16)(t[r.s0], t[r.s1], t[r.s2], t[r.s3], t[r.s4], t[r.s5], t[r.s6], t[r.s7], \
                                t[r.s8], t[r.s9], t[r.sa], t[r.sb], t[r.sc], t[r.sd], t[r.se], t[r.sf]))
#endif
#include "frame_out.h"           /* RGB8 + coverage, or RGBA8 (FRAME_RGBA8) */
#if HAS_TEXTURES
#include "frame_tex.h"           /* textured and emissive materials: the material pass per lane */
#define FRAME_TEX_ENV(c) r3_scale(c, tex_occlusion)
#else
#define FRAME_TEX_ENV(c) c
#endif

/* ---- the built-ins of the scalar ray caster, for W lanes ----------------------- */

/* dot(a, b) as the built-in: products, then (x + y) + z, no fma */
static PBRVIZ_FN REAL vdot(REAL3 a, REAL3 b)
{
#pragma OPENCL FP_CONTRACT OFF
    REAL mx = a.x * b.x, my = a.y * b.y, mz = a.z * b.z;
    return mz + (mx + my);
}

static PBRVIZ_FN REAL vcopysign(REAL x, REAL y)
{
    return AS_REAL((AS_RUINT(x) & 0x7fffffffu) | (AS_RUINT(y) & 0x80000000u));
}

/* +-1 for an infinite component, +-0 otherwise (normalize of an infinite vector) */
static PBRVIZ_FN REAL vinf_sign(REAL c)
{
    return select(vcopysign((REAL)(0.0f), c), vcopysign((REAL)(1.0f), c),
                  (AS_RINT(c) & 0x7fffffff) == 0x7f800000);
}

/* normalize(v) as the built-in (inline.h's pb_normalize), lane by lane:
 * zero stays zero; tiny lengths are scaled up by 2^86, huge ones down by
 * 2^-66, infinite components become +-1 (the others +-0). */
static PBRVIZ_FN REAL3 vnormalize(REAL3 v)
{
    RINT zero = (v.x == 0.0f) & (v.y == 0.0f) & (v.z == 0.0f);
    REAL l2 = vdot(v, v);
    RINT tiny = l2 < FLT_MIN;
    RINT huge = (!(l2 < INFINITY)) & (l2 == l2);
    if (any(tiny | huge)) {
        REAL s = select(select((REAL)(1.0f), (REAL)(0x1p86f), tiny), (REAL)(0x1p-66f), huge);
        REAL3 w = r3_where(tiny | huge, r3_scale(v, s), v);
        REAL l2s = vdot(w, w);
        RINT inf2 = huge & (!(l2s < INFINITY)) & (l2s == l2s);
        REAL3 u = r3(vinf_sign(w.x), vinf_sign(w.y), vinf_sign(w.z));
        v = r3_where(inf2, u, w);
        l2 = select(l2s, vdot(u, u), inf2);
    }
    REAL3 r = r3_scale(v, 1.0f / sqrt(l2));
    return r3_where(zero, v, r);
}

/* intersect_sphere (raycast.cl) for W rays: same roots, INFINITY for a miss */
static PBRVIZ_FN REAL vintersect_sphere(REAL3 ro, REAL3 rd, float3 center, float radius)
{
    REAL3 f = r3_sub(ro, r3_from(center));
    REAL b = -vdot(f, rd);
    REAL3 l = r3(f.x + b * rd.x, f.y + b * rd.y, f.z + b * rd.z);
    float r2 = radius * radius;
    REAL disc = r2 - vdot(l, l);
    RINT miss = disc < 0.0f;
    REAL c = vdot(f, f) - r2;
    REAL q = b + vcopysign(sqrt(disc), b);
    miss |= q == 0.0f;
    REAL t0 = c / q, t1 = q;
    REAL tn = fmin(t0, t1), tf = fmax(t0, t1);
    REAL t = select(select((REAL)(INFINITY), tf, tf > 0.0f), tn, tn > 0.0f);
    return select(t, (REAL)(INFINITY), miss);
}

/* intersect_plane (raycast.cl) for W rays */
static PBRVIZ_FN REAL vintersect_plane(REAL3 ro, REAL3 rd, float3 point, float3 normal, float3 axis_u,
                                       float half_size)
{
    REAL denom = vdot(rd, r3_from(normal));
    RINT miss = denom == 0.0f;
    REAL t = vdot(r3_sub(r3_from(point), ro), r3_from(normal)) / denom;
    miss |= !((t > 0.0f) & (t < INFINITY));
    if (half_size > 0.0f) {
        REAL3 d = r3(ro.x + t * rd.x - point.x, ro.y + t * rd.y - point.y, ro.z + t * rd.z - point.z);
        float3 axis_v = cross(normal, axis_u);
        REAL du = vdot(d, r3_from(axis_u)), dv = vdot(d, r3_from(axis_v));
        miss |= !((fabs(du) <= half_size) & (fabs(dv) <= half_size));
    }
    return select(t, (REAL)(INFINITY), miss);
}

/* ---- float64 lanes, for the sphere-hit refinement -------------------------------- */
#if PBRVIZ_FP64
typedef struct { DREAL x, y, z; } DREAL3;
static PBRVIZ_FN DREAL3 d3(DREAL x, DREAL y, DREAL z) { DREAL3 v; v.x = x; v.y = y; v.z = z; return v; }
static PBRVIZ_FN DREAL ddot(DREAL3 a, DREAL3 b)
{
#pragma OPENCL FP_CONTRACT OFF
    DREAL mx = a.x * b.x, my = a.y * b.y, mz = a.z * b.z;
    return mz + (mx + my);
}
static PBRVIZ_FN DREAL3 dwhere(DINT c, DREAL3 a, DREAL3 b)
{
    return d3(select(b.x, a.x, c), select(b.y, a.y, c), select(b.z, a.z, c));
}
static PBRVIZ_FN DREAL dcopysign(DREAL x, DREAL y)
{
    return AS_DREAL((AS_DUINT(x) & 0x7fffffffffffffffUL) | (AS_DUINT(y) & 0x8000000000000000UL));
}
static PBRVIZ_FN DREAL dinf_sign(DREAL c)
{
    return select(dcopysign((DREAL)(0.0), c), dcopysign((DREAL)(1.0), c),
                  (AS_DINT(c) & 0x7fffffffffffffffL) == 0x7ff0000000000000L);
}
/* normalize(double3) as the built-in, lane by lane (2^563 up, 2^-514 down) */
static PBRVIZ_FN DREAL3 dnormalize(DREAL3 v)
{
    DINT zero = (v.x == 0.0) & (v.y == 0.0) & (v.z == 0.0);
    DREAL l2 = ddot(v, v);
    DINT tiny = l2 < DBL_MIN;
    DINT huge = (!(l2 < INFINITY)) & (l2 == l2);
    if (any(tiny | huge)) {
        DREAL s = select(select((DREAL)(1.0), (DREAL)(0x1p563), tiny), (DREAL)(0x1p-514), huge);
        DREAL3 w = dwhere(tiny | huge, d3(v.x * s, v.y * s, v.z * s), v);
        DREAL l2s = ddot(w, w);
        DINT inf2 = huge & (!(l2s < INFINITY)) & (l2s == l2s);
        DREAL3 u = d3(dinf_sign(w.x), dinf_sign(w.y), dinf_sign(w.z));
        v = dwhere(inf2, u, w);
        l2 = select(l2s, ddot(u, u), inf2);
    }
    DREAL k = 1.0 / sqrt(l2);
    return dwhere(zero, v, d3(v.x * k, v.y * k, v.z * k));
}
#endif

#if SHADOWS
/* raycast.cl's shadow_rays for the W lanes, from the same shadow_ray (light.cl)
 * and the same intersections (vintersect_*, the packet BVH), so each lane's
 * answer is the G-buffer path's: vis[li] = 1 where the li-th listed light
 * reaches the lane's point, 0 where something is in the way (lanes outside
 * cov trace nothing). offset: frame[11], pbrviz.render.shadows.shadow_offset. */
/* The spheres that can block a shadow ray of the work-item, W spheres at a
 * time: the lanes' origins lie within reach of c, so each lane's segment (or
 * ray) toward the light lies within reach of the one from c along dir up to
 * t_end; a sphere farther than its radius + reach from that segment meets none
 * of them. A relative margin of 1e-4 covers the float rounding of both tests:
 * the skipped spheres are ones every lane misses, so the answer is unchanged.
 * soa: x, y, z, r of the spheres, n_pad (a multiple of W) each, padded with
 * spheres at 1e18 (pbrviz.cl.fused; the caller skips them). */
typedef union { RINT v; int a[PBRVIZ_WIDTH]; } sh_int;
#if PBRVIZ_WIDTH == 8
#define VLOADW vload8
#else
#define VLOADW vload16
#endif

typedef struct { REAL fx, fy, fz, rr2; } near_chunk;

/* The part of the test that no light changes: the W spheres' centres from c, and the
 * squared reach rr^2 with its margins */
static PBRVIZ_FN near_chunk spheres_chunk(float3 c, float reach, global const float* soa, int n_pad, int k0)
{
    near_chunk ch;
    ch.fx = VLOADW(0, soa + k0) - c.x;
    ch.fy = VLOADW(0, soa + n_pad + k0) - c.y;
    ch.fz = VLOADW(0, soa + 2 * n_pad + k0) - c.z;
    REAL r = VLOADW(0, soa + 3 * n_pad + k0);
    REAL af = fmax(fmax(fabs(ch.fx), fabs(ch.fy)), fabs(ch.fz));
    REAL rr = (r + reach) * 1.0001f + 1e-4f * af;
    ch.rr2 = rr * rr;
    return ch;
}

/* Whether the segment from c along dir up to t_end comes near each of W chunks' boxes
 * (boxes: lo x, y, z then hi x, y, z of the chunks' spheres, n_cpad each): a slab test
 * on the boxes grown by reach and a margin that holds every sphere chunk_near_segment
 * passes (its rr is at most (r + reach) 1.0001 + 1e-4 af, r and af within the box's
 * af), so the chunks left out hold no sphere that test would pass. A zero direction
 * component: 1e30 for its inverse (finite: a slab the segment lies in stays whole). */
static PBRVIZ_FN RINT chunks_near_segment(float3 c, float3 dir, float t_end, float reach,
                                          global const float* boxes, int n_cpad, int g0)
{
    REAL lx = VLOADW(0, boxes + g0) - c.x, ly = VLOADW(0, boxes + n_cpad + g0) - c.y;
    REAL lz = VLOADW(0, boxes + 2 * n_cpad + g0) - c.z, hx = VLOADW(0, boxes + 3 * n_cpad + g0) - c.x;
    REAL hy = VLOADW(0, boxes + 4 * n_cpad + g0) - c.y, hz = VLOADW(0, boxes + 5 * n_cpad + g0) - c.z;
    REAL af = fmax(fmax(fmax(fabs(lx), fabs(hx)), fmax(fabs(ly), fabs(hy))), fmax(fabs(lz), fabs(hz)));
    REAL e = reach * 1.001f + 1e-3f * af;
    float ix = dir.x != 0.0f ? 1.0f / dir.x : 1e30f, iy = dir.y != 0.0f ? 1.0f / dir.y : 1e30f;
    float iz = dir.z != 0.0f ? 1.0f / dir.z : 1e30f;
    REAL ax = (lx - e) * ix, bx = (hx + e) * ix, ay = (ly - e) * iy, by = (hy + e) * iy;
    REAL az = (lz - e) * iz, bz = (hz + e) * iz;
    REAL t0 = fmax(fmax(fmin(ax, bx), fmin(ay, by)), fmax(fmin(az, bz), 0.0f));
    REAL t1 = fmin(fmin(fmax(ax, bx), fmax(ay, by)), fmin(fmax(az, bz), t_end));
    return t0 <= t1;
}

/* Whether each of the chunk's spheres comes within its reach of the segment from c along
 * dir up to t_end */
static PBRVIZ_FN RINT chunk_near_segment(const near_chunk* ch, float3 dir, float t_end)
{
    REAL t = clamp(ch->fx * dir.x + ch->fy * dir.y + ch->fz * dir.z, 0.0f, t_end);
    REAL qx = ch->fx - t * dir.x, qy = ch->fy - t * dir.y, qz = ch->fz - t * dir.z;
    return qx * qx + qy * qy + qz * qz <= ch->rr2;
}

static PBRVIZ_FN void frame_shadows(REAL3 pos, REAL3 n, RINT cov, float offset, global const float* lights,
                                    int nl, LIGHT_LIST_SPACE const int* list,
                                    int n_spheres, global const float4* spheres,
                                    int n_planes, global const float4* planes,
                                    global const float4* nodes, global const float4* tris, REAL* vis)
{
    /* every light's ray leaves from the same origin, P + offset N (shadow_ray); first each
     * light's direction, length and the lanes that need no ray */
    RINT blocked[SHADOW_MAX_LIGHTS];
    REAL3 rds[SHADOW_MAX_LIGHTS];
    REAL tms[SHADOW_MAX_LIGHTS];
    REAL3 ro = pos;
    for (int li = 0; li < nl; ++li) {
        int gi = CULL_LIGHTS ? list[li] : li;
        ro = shadow_ray(pos, n, (REAL)(offset), lights + gi * LIGHT_STRIDE, &rds[li], &tms[li]);
        blocked[li] = !cov;                    /* nothing to trace: counted as done */
#if MODEL_HORIZON != HORIZON_VTK
        /* a lane facing away from the light gets nothing from it (shading_cosine is
         * max(N.L, 0) = 0, whatever vis says): no ray. The margin, 4 offsets (the ray
         * starts one offset above P), keeps every lane whose N.L at P may be > 0;
         * a directional light's rd is shade_point's L, bit for bit. */
        blocked[li] |= r3_dot(n, rds[li]) * tms[li] < -4.0f * offset;
#endif
    }
#if HAS_SPHERES
    {
        /* one box of the covered lanes' origins, its centre c and half diagonal reach, for
         * every light (a superset of each light's lanes still to trace: the same spheres
         * pass chunk_near_segment, or more); each light's segment from c */
        float3 lo = (float3)(lanes_min_where(ro.x, cov), lanes_min_where(ro.y, cov), lanes_min_where(ro.z, cov));
        float3 hi = (float3)(lanes_max_where(ro.x, cov), lanes_max_where(ro.y, cov), lanes_max_where(ro.z, cov));
        float3 c = 0.5f * (lo + hi);
        float3 ext = hi - lo;
        float reach = 0.5f * sqrt(dot(ext, ext));   /* (length is an out-of-line call in PoCL) */
        float3 dirs[SHADOW_MAX_LIGHTS];
        float t_ends[SHADOW_MAX_LIGHTS];
        int open = 0;                          /* lights with lanes still to trace */
        for (int li = 0; li < nl; ++li) {
            global const float* lt = lights + (CULL_LIGHTS ? list[li] : li) * LIGHT_STRIDE;
            t_ends[li] = INFINITY;
            if ((int)lt[LIGHT_TYPE] == LIGHT_DIRECTIONAL) {
                dirs[li] = -vload3(0, lt + LIGHT_DIR);
            } else {
                float3 d = vload3(0, lt + LIGHT_POS) - c;
                t_ends[li] = sqrt(dot(d, d));
                dirs[li] = d / fmax(t_ends[li], FLT_MIN);
            }
            open += !all(blocked[li]);
        }
        /* W chunks of W spheres at a time: the chunks whose box an open light's segment
         * meets (chunks_near_segment), then in each, the spheres' part of the near test
         * that no light changes, each open light's test (chunk_near_segment), the hits */
        int n_pad = (n_spheres + PBRVIZ_WIDTH - 1) / PBRVIZ_WIDTH * PBRVIZ_WIDTH;
        int n_chunks = n_pad / PBRVIZ_WIDTH;
        int n_cpad = (n_chunks + PBRVIZ_WIDTH - 1) / PBRVIZ_WIDTH * PBRVIZ_WIDTH;
        global const float* soa = (global const float*)(spheres + n_spheres);
        global const float* boxes = soa + 4 * n_pad;
        for (int g0 = 0; g0 < n_chunks && open > 0; g0 += PBRVIZ_WIDTH) {
            sh_int cand;                           /* the W chunks' boxes any open light's segment meets */
            cand.v = (RINT)(0);
            for (int li = 0; li < nl; ++li)
                cand.v |= chunks_near_segment(c, dirs[li], t_ends[li], reach, boxes, n_cpad, g0)
                          & (RINT)(-!all(blocked[li]));
            if (!any(cand.v)) continue;
            for (int jc = 0; jc < PBRVIZ_WIDTH && g0 + jc < n_chunks && open > 0; ++jc) {
                if (!cand.a[jc]) continue;
                int k0 = (g0 + jc) * PBRVIZ_WIDTH;
                near_chunk ch = spheres_chunk(c, reach, soa, n_pad, k0);
                RINT nears[SHADOW_MAX_LIGHTS];     /* every light's test first: one branch per chunk */
                RINT any_near = (RINT)(0);
                for (int li = 0; li < nl; ++li) {
                    nears[li] = chunk_near_segment(&ch, dirs[li], t_ends[li]) & (RINT)(-!all(blocked[li]));
                    any_near |= nears[li];
                }
                if (!any(any_near)) continue;
                for (int li = 0; li < nl; ++li) {
                    sh_int near;
                    near.v = nears[li];
                    if (!any(near.v)) continue;
                    RINT b = blocked[li];
                    for (int j = 0; j < PBRVIZ_WIDTH && k0 + j < n_spheres; ++j) {   /* not the padding */
                        if (!near.a[j]) continue;
                        float4 sk = spheres[k0 + j];
                        b |= vintersect_sphere(ro, rds[li], sk.xyz, sk.w) < tms[li];
                    }
                    blocked[li] = b;
                    open -= all(b);
                }
            }
        }
    }
#endif
    for (int li = 0; li < nl; ++li) {
        REAL3 rd = rds[li];
        REAL t_max = tms[li];
        RINT bl = blocked[li];
#if HAS_PLANES
        for (int k = 0; k < n_planes && !all(bl); ++k) {
            float4 a = planes[3 * k];
            bl |= vintersect_plane(ro, rd, a.xyz, planes[3 * k + 1].xyz, planes[3 * k + 2].xyz, a.w) < t_max;
        }
#endif
#if HAS_MESH
        if (!all(bl)) {
            REAL tb = select(t_max, (REAL)(-1.0f), bl);   /* done lanes reach no box */
            RINT kd = (RINT)(0), ix = (RINT)(-1);
            trace_bvh_packet(ro, rd, nodes, tris, &tb, &kd, &ix);
            bl |= kd == 3;
        }
#endif
        vis[li] = select((REAL)(1.0f), (REAL)(0.0f), bl & cov);
    }
}
#endif

/* ---- entry point -------------------------------------------------------------- */

/* Arguments as raycast (geometry, camera, sphere tiles) and shade_wide_kernel
 * (frame constants, lights, materials, light tiles); out: rgb8_out (3 bytes
 * per pixel) and mask_out (1 covered, 0 background) over groups_x W columns,
 * or RGBA8 in rgb8_out (FRAME_RGBA8, frame_out.h); then the environment (ibl_*:
 * split_sum_kernel's and background_kernel's arguments), read only with
 * ENV_LIGHT / ENV_BACKGROUND. */
__kernel void frame_kernel(float4 cam_pos, float4 cam_fwd, float4 cam_right, float4 cam_up,
                           float cam_scale, int parallel, int width, int height, int groups_x,
                           int n_spheres, global const float4* spheres, global const int* sphere_mat,
                           int n_planes, global const float4* planes, global const int* plane_mat,
                           global const float4* nodes, global const float4* tris,
                           global const float* tri_normals, global const int* tri_mat,
                           global const CAM_D_TYPE* cam_d,
                           global const int* tile_spheres, global const int* tile_scount,
                           int max_spheres, int tiles_x,
                           global const float* frame, global const float* lights, int n_lights,
                           global const float* materials,
                           global const int* tile_lights, global const int* tile_lcount, int max_lights,
                           global const float* cull_table, int cull_n_pad,
                           global uchar* rgb8_out, global uchar* mask_out,
                           global const float* ibl_levels, global const int* ibl_level_info, int ibl_n_levels,
                           global const float* ibl_table, int ibl_table_size, global const float* ibl_irr,
                           int ibl_irr_w, int ibl_irr_h, global const float* ibl_sh,
                           global const float* ibl_frame, int ibl_irr_mode, int ibl_ms,
                           global const float* ibl_env, int ibl_env_w, int ibl_env_h,
                           global const uint* display_lut,
                           global float* gb_position, global float* gb_normal, global int* gb_material,
                           global float* gb_depth
#if HAS_TEXTURES
                           , global const float4* tx_texels, global const int* tx_desc,
                           global const int* tx_levels, global const float* tx_mats
#endif
#if defined(LAYERED) && LAYERED   /* layered materials (shade.cl): layer rows, tangent rules */
                           , global const float* layers, global const float* tangent_rules
#endif
                           )
{
    int g = get_global_id(0), row = get_global_id(1);
    if (g >= groups_x || row >= height) return;
    int col0 = g * PBRVIZ_WIDTH;
    RINT icol = col0 + LANES;

    /* rays through the pixel centres, as raycast.cl */
    float aspect = (float)width / (float)height;
    REAL x = (CONVERT_REAL(icol) + 0.5f) / (REAL)((float)width) * 2.0f - 1.0f;   /* pixel_ndc */
    float y = -pixel_ndc((float)row, (float)height);
    REAL sx = x * cam_scale * aspect;
    REAL sy = (REAL)(y * cam_scale);
    REAL3 ro, rd;
    if (parallel) {
        ro = r3(cam_pos.x + sx * cam_right.x + sy * cam_up.x, cam_pos.y + sx * cam_right.y + sy * cam_up.y,
                cam_pos.z + sx * cam_right.z + sy * cam_up.z);
        rd = r3_from(cam_fwd.xyz);
    } else {
        ro = r3_from(cam_pos.xyz);
        rd = vnormalize(r3(cam_fwd.x + sx * cam_right.x + sy * cam_up.x, cam_fwd.y + sx * cam_right.y + sy * cam_up.y,
                           cam_fwd.z + sx * cam_right.z + sy * cam_up.z));
    }

    REAL t_best = (REAL)(INFINITY);
    RINT kind = (RINT)(0), index = (RINT)(-1);   /* 1 sphere, 2 plane */
#if HAS_SPHERES
#if SPHERE_TILES
    int stile = (row / 16) * tiles_x + col0 / 16;
    global const int* slist = tile_spheres + stile * max_spheres;
    int n_s = tile_scount[stile];
    for (int q = 0; q < n_s; ++q) {
        int k = slist[q];
#else
    for (int k = 0; k < n_spheres; ++k) {
#endif
        float4 s = spheres[k];
        REAL t = vintersect_sphere(ro, rd, s.xyz, s.w);
        RINT closer = t < t_best;
        t_best = select(t_best, t, closer);
        kind = select(kind, (RINT)(1), closer);
        index = select(index, (RINT)(k), closer);
    }
#endif
#if HAS_PLANES
    for (int k = 0; k < n_planes; ++k) {
        float4 a = planes[3 * k];
        REAL t = vintersect_plane(ro, rd, a.xyz, planes[3 * k + 1].xyz, planes[3 * k + 2].xyz, a.w);
        RINT closer = t < t_best;
        t_best = select(t_best, t, closer);
        kind = select(kind, (RINT)(2), closer);
        index = select(index, (RINT)(k), closer);
    }
#endif
#if HAS_MESH
    trace_bvh_packet(ro, rd, nodes, tris, &t_best, &kind, &index);   /* kind 3: a triangle */
#endif
    kind = select(kind, (RINT)(0), icol >= width);   /* row padding is background */

    RINT hit = kind != 0;
    REAL3 pos = r3(ro.x + t_best * rd.x, ro.y + t_best * rd.y, ro.z + t_best * rd.z);
    REAL3 ng = r3_splat(0.0f);
    IDX mat = (IDX)(-1);
#if HAS_SPHERES
    RINT is_s = kind == 1;
    if (any(is_s)) {
        RINT si = select((RINT)(0), index, is_s);
        global const float* sf = (global const float*)spheres;
        RINT s4 = 4 * si;
        REAL cx = GATHER(sf, s4, 0), cy = GATHER(sf, s4, 1), cz = GATHER(sf, s4, 2), cr = GATHER(sf, s4, 3);
        IDX sm = GATHER_I(sphere_mat, si);
        REAL3 ps, ns;
#if PBRVIZ_FP64
        /* ray_dir_f64 / ray_org_f64 / sphere_hit_f64 of raycast.cl, lane by lane */
        double3 dpos = vload3(0, cam_d), dfwd = vload3(1, cam_d), dright = vload3(2, cam_d),
                dup = vload3(3, cam_d);
        DREAL dsx = CONVERT_DREAL(x) * cam_d[12] * cam_d[13];
        DREAL dsy = (DREAL)((double)y * cam_d[12]);
        DREAL3 dro, drd;
        if (parallel) {
            dro = d3(dpos.x + dsx * dright.x + dsy * dup.x, dpos.y + dsx * dright.y + dsy * dup.y,
                     dpos.z + dsx * dright.z + dsy * dup.z);
            drd = d3((DREAL)(dfwd.x), (DREAL)(dfwd.y), (DREAL)(dfwd.z));
        } else {
            dro = d3((DREAL)(dpos.x), (DREAL)(dpos.y), (DREAL)(dpos.z));
            drd = dnormalize(d3(dfwd.x + dsx * dright.x + dsy * dup.x, dfwd.y + dsx * dright.y + dsy * dup.y,
                                dfwd.z + dsx * dright.z + dsy * dup.z));
        }
        DREAL3 c = d3(CONVERT_DREAL(cx), CONVERT_DREAL(cy), CONVERT_DREAL(cz));
        DREAL r = CONVERT_DREAL(cr);
        DREAL3 f = d3(dro.x - c.x, dro.y - c.y, dro.z - c.z);
        DREAL b = -ddot(f, drd);
        DREAL3 l = d3(f.x + b * drd.x, f.y + b * drd.y, f.z + b * drd.z);
        DREAL disc = fmax(r * r - ddot(l, l), 0.0);
        DREAL q = b + dcopysign(sqrt(disc), b);
        DREAL t0 = (ddot(f, f) - r * r) / q, t1 = q;
        DREAL tn = fmin(t0, t1), tf = fmax(t0, t1);
        DREAL t = select(tf, tn, tn > 0.0);
        DREAL3 p = d3(dro.x + t * drd.x, dro.y + t * drd.y, dro.z + t * drd.z);
        DREAL3 dn = dnormalize(d3(p.x - c.x, p.y - c.y, p.z - c.z));
        ps = r3(CONVERT_REAL(p.x), CONVERT_REAL(p.y), CONVERT_REAL(p.z));
        ns = r3(CONVERT_REAL(dn.x), CONVERT_REAL(dn.y), CONVERT_REAL(dn.z));
#else
        ps = pos;
        ns = vnormalize(r3(pos.x - cx, pos.y - cy, pos.z - cz));
#endif
        pos = r3_where(is_s, ps, pos);
        ng = r3_where(is_s, ns, ng);
        mat = select(mat, sm, is_s);
    }
#endif
#if HAS_PLANES
    RINT is_p = kind == 2;
    if (any(is_p)) {
        RINT pi = select((RINT)(0), index, is_p);
        global const float* pf = (global const float*)planes;
        RINT p12 = 12 * pi + 4;                   /* the plane's normal: its second float4 */
        REAL nx = GATHER(pf, p12, 0), ny = GATHER(pf, p12, 1), nz = GATHER(pf, p12, 2);
        IDX pm = GATHER_I(plane_mat, pi);
        ng = r3_where(is_p, r3(nx, ny, nz), ng);
        mat = select(mat, pm, is_p);
    }
#endif
    /* two-sided, as face_camera: turned toward the camera */
    REAL3 n = r3_where(vdot(ng, rd) > 0.0f, r3_neg(ng), ng);
#if HAS_MESH
    if (any(kind == 3))
        mesh_lanes(kind == 3, index, ro, rd, x, y, parallel, cam_d, tris, tri_normals, tri_mat, &pos, &n, &mat);
#endif
    pos = r3_where(hit, pos, r3_splat(0.0f));
    n = r3_where(hit, n, r3_splat(0.0f));
#if defined(FRAME_GBUFFER) && FRAME_GBUFFER
    {   /* raycast.cl's outputs: the point, the normal turned to the camera, the id, t */
        int jg = row * groups_x + g;
        store_aos(pos, gb_position, jg);
        store_aos(n, gb_normal, jg);
        VSTOREW_F(AS_REAL(select((RINT)(-1), mat, hit)), jg, (global float*)gb_material);   /* the bits */
        VSTOREW_F(t_best, jg, gb_depth);
        return;
    }
#endif

    /* shading and display: shade_wide_kernel on these values */
    IDX id = mat;
    RINT cov = id >= 0;
    int j = row * groups_x + g;            /* W-pixel group in the padded image */
    UCHARW bx, by, bz;
    background_u8(frame, &bx, &by, &bz);
    UCHARW msk = mask_u8(cov);
#if ENV_BACKGROUND
    /* the environment through the background pixels, as background_kernel; displayed with
     * the covered pixels' colours below (one display per group) */
    REAL3 env_bg = r3_splat(0.0f);
    if (!all(cov)) env_bg = env_lookup(ibl_env, ibl_env_w, ibl_env_h, ibl_frame, rd);
    if (!any(cov)) {
        UCHARW er, eg, eb;
        display_u8(env_bg, (REAL)(frame[9]), (REAL)(frame[10]), display_lut, &er, &eg, &eb);
        frame_store(er, eg, eb, msk, rgb8_out, mask_out, j);
        return;
    }
#endif
    if (!any(cov)) {
        frame_store(bx, by, bz, msk, rgb8_out, mask_out, j);
        return;
    }
#if defined(FRAME_RAYS_ONLY) && FRAME_RAYS_ONLY
    /* the benchmark's split of the frame: visibility alone (normals as colours) */
    frame_store(quantize8(n.x * 0.5f + 0.5f), quantize8(n.y * 0.5f + 0.5f), quantize8(n.z * 0.5f + 0.5f), msk,
                rgb8_out, mask_out, j);
    return;
#endif
    MaterialParams m = load_material(materials, id);
#if HAS_TEXTURES
    REAL3 tex_emission;
    REAL tex_occlusion;
    frame_textures(pos, rd, t_best, kind, index, id, cov, parallel, spheres, planes, tx_texels, tx_desc,
                   tx_levels, tx_mats, &m, &n, &tex_emission, &tex_occlusion);
#endif
#if defined(FRAME_CULL) && FRAME_CULL
    int list[FRAME_MAX_LIGHTS];
    int nl = frame_light_list(pos, cov, cull_table, n_lights, cull_n_pad, list);
#else
    int nl = n_lights;
    global const int* list = tile_lights;
    if (CULL_LIGHTS) {
        int width_pad = groups_x * PBRVIZ_WIDTH;
        int tile = (row / TILE) * ((width_pad + TILE - 1) / TILE) + col0 / TILE;
        nl = tile_lcount[tile];
        list = tile_lights + tile * max_lights;
    }
#endif
#if SHADOWS
    REAL vis[SHADOW_MAX_LIGHTS];
    frame_shadows(pos, n, cov, frame[11], lights, nl, list, n_spheres, spheres, n_planes, planes, nodes, tris, vis);
#else
    const REAL* vis = 0;
#endif
#if defined(LAYERED) && LAYERED
    REAL3 c = shade_layered_pixel(pos, n, r3_splat(0.0f), id, layers, tangent_rules, r3_from(vload3(0, frame)), m,
                                  r3_from(vload3(1, frame)), lights, nl, list, vis);
#else
    REAL3 c = shade_point(pos, n, r3_from(vload3(0, frame)), m, r3_from(vload3(1, frame)), lights, nl, list,
                          vis);
#endif
#if ENV_LIGHT
    /* + the split sum toward the camera, as split_sum_kernel on the G-buffer's values */
    REAL3 V = vnormalize(r3_sub(r3_from(cam_pos.xyz), pos));
    c = r3_add(c, FRAME_TEX_ENV(ibl_split_sum(n, V, m, ibl_levels, ibl_level_info, ibl_n_levels, ibl_table,
                                              ibl_table_size, ibl_irr, ibl_irr_w, ibl_irr_h, ibl_sh, ibl_frame,
                                              ibl_irr_mode, ibl_ms)));   /* x the texture's occlusion */
#endif
#if HAS_TEXTURES
    c = r3_add(c, tex_emission);   /* emission, before display */
#endif
#if ENV_BACKGROUND
    UCHARW dr, dg, db;
    display_u8(r3_where(cov, c, env_bg), (REAL)(frame[9]), (REAL)(frame[10]), display_lut, &dr, &dg, &db);
    frame_store(dr, dg, db, msk, rgb8_out, mask_out, j);
#else
    c = r3_where(cov, c, r3_splat(0.0f));
    UCHARW dr, dg, db;
    display_u8(c, (REAL)(frame[9]), (REAL)(frame[10]), display_lut, &dr, &dg, &db);
    frame_store(select(bx, dr, msk), select(by, dg, msk), select(bz, db, msk), msk, rgb8_out, mask_out, j);
#endif
}
