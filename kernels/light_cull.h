/* light_cull.h -- the conservative light-vs-box keep test, written once for
 * the per-tile lists (tiles.cl tile_light_lists, 16 lights at a time from the
 * cull_light_table rows) and the fused pass's per-work-item lists
 * (frame_cull.h, one light at a time): both paths keep the same lights.
 * Float64 host form: pbrviz.tiles.tile_light_lists. Static functions only. */
#ifndef PBRVIZ_LIGHT_CULL_H
#define PBRVIZ_LIGHT_CULL_H

/* the box widened by 8 float32 ulps of its coordinates: more than the float
 * rounding of the points it bounds */
static PBRVIZ_FN void widen_cull_box(float3* mn, float3* mx)
{
    float3 pad = 8.0f * FLT_EPSILON * fmax(fabs(*mn), fabs(*mx));
    *mn -= pad;
    *mx += pad;
}

/* directional and unwindowed lights (a 16-float row of the light table) reach
 * every point: never left out */
static PBRVIZ_FN int light_always_kept(global const float* lt)
{
    return ((int)lt[0] == 1) || !(lt[10] > 0.0f);
}

/* Does the window of radius r around (cx, cy, cz) come within (1 + 2^-12) r
 * of the box (more than the rounding of the distance)? The box-to-centre
 * offsets' squares are added as PoCL's dot does, z + (x + y), without fma;
 * one expression for one light (float) and for 16 (float16, the lanes' keep
 * flags as int16 -1 / 0). */
#define PBRVIZ_WINDOW_REACHES_BOX(NAME, T, TI)                                            \
    static PBRVIZ_FN TI NAME(T cx, T cy, T cz, T r, float3 mn, float3 mx)   \
    {                                                                                      \
        _Pragma("OPENCL FP_CONTRACT OFF")                                                  \
        T dx = clamp(cx, mn.x, mx.x) - cx, dy = clamp(cy, mn.y, mx.y) - cy,                \
          dz = clamp(cz, mn.z, mx.z) - cz;                                                 \
        return dz * dz + (dx * dx + dy * dy) < r * r * (1.0f + 0x1p-12f);                  \
    }
PBRVIZ_WINDOW_REACHES_BOX(window_reaches_box, float, int)
PBRVIZ_WINDOW_REACHES_BOX(window_reaches_box16, float16, int16)

/* may the light (a 16-float row of the light table) light a point of the box? */
static PBRVIZ_FN int light_may_reach_box(global const float* lt, float3 mn, float3 mx)
{
    return light_always_kept(lt) || window_reaches_box(lt[1], lt[2], lt[3], lt[10], mn, mx);
}

#endif
