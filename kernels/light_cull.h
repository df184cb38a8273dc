/* light_cull.h -- the conservative light-vs-box keep test, written once for
 * the per-tile lists (tiles.cl tile_light_lists) and the fused pass's
 * per-work-item lists (frame_cull.h): both paths keep the same lights.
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

/* may the light (a 16-float row of the light table) light a point of the box?
 * Directional and unwindowed lights always; a windowed one while the box comes
 * within (1 + 2^-12) of its radius (more than the rounding of the distance). */
static PBRVIZ_FN int light_may_reach_box(global const float* lt, float3 mn, float3 mx)
{
    float r = lt[10];
    int keep = ((int)lt[0] == 1) || !(r > 0.0f);
    if (!keep) {
        float3 c = vload3(0, lt + 1);
        float3 d = clamp(c, mn, mx) - c;
        keep = dot(d, d) < r * r * (1.0f + 0x1p-12f);
    }
    return keep;
}

#endif
