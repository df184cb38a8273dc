/* light_cull.h -- the conservative light-vs-box keep test, written once for
 * the per-tile lists (tiles.cl tile_light_lists) and the fused pass's
 * per-work-item lists (frame_cull.h), 16 lights at a time from the columns
 * tiles.cl's cull_light_table makes: both paths keep the same lights.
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

/* Do the windows of radius r around (cx, cy, cz), 16 lights, come within
 * (1 + 2^-12) r of the box (more than the rounding of the distance)? The
 * box-to-centre offsets' squares are added as PoCL's dot does, z + (x + y),
 * without fma. -1 / 0 per light. */
static PBRVIZ_FN int16 window_reaches_box16(float16 cx, float16 cy, float16 cz, float16 r, float3 mn, float3 mx)
{
#pragma OPENCL FP_CONTRACT OFF
    float16 dx = clamp(cx, mn.x, mx.x) - cx, dy = clamp(cy, mn.y, mx.y) - cy, dz = clamp(cz, mn.z, mx.z) - cz;
    return dz * dz + (dx * dx + dy * dy) < r * r * (1.0f + 0x1p-12f);
}

/* The lights whose windows may reach the (widened) box mn..mx, tested 16 at a
 * time from tiles.cl cull_light_table's columns (n_pad lights a column), in
 * ascending order into list (at most max_n; SPACE: the list's address space,
 * global for the per-tile lists, private for the fused pass's per-work-item
 * ones); returns how many. */
#define PBRVIZ_BOX_LIGHT_LIST(NAME, SPACE)                                                 \
    static PBRVIZ_FN int NAME(global const float* cull_table, int n_lights, int n_pad,      \
                              float3 mn, float3 mx, SPACE int* list, int max_n)             \
    {                                                                                        \
        int n = 0;                                                                           \
        for (int l0 = 0; l0 < n_pad; l0 += 16) {                                             \
            union { int16 v; int a[16]; } keep;                                              \
            keep.v = (vload16(0, cull_table + 4 * n_pad + l0) != 0.0f)                       \
                   | window_reaches_box16(vload16(0, cull_table + l0),                       \
                                          vload16(0, cull_table + n_pad + l0),               \
                                          vload16(0, cull_table + 2 * n_pad + l0),           \
                                          vload16(0, cull_table + 3 * n_pad + l0), mn, mx);  \
            if (!any(keep.v)) continue;                                                      \
            for (int k = 0; k < 16; ++k)                                                     \
                if (keep.a[k] && l0 + k < n_lights && n < max_n)                             \
                    list[n++] = l0 + k;                                                      \
        }                                                                                    \
        return n;                                                                            \
    }
PBRVIZ_BOX_LIGHT_LIST(box_light_list_global, global)
PBRVIZ_BOX_LIGHT_LIST(box_light_list_private, private)

#endif
