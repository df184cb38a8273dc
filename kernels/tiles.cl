/* tiles.cl -- per-tile bounding boxes of the visible surface, for light culling.
 * One work-item per TILE x TILE tile; background pixels are skipped; a tile
 * without a covered pixel gets lo = +inf, hi = -inf. */
#include "common.h"

#ifndef TILE
#define TILE 16
#endif

__kernel void tile_bounds(global const float* position, global const int* material,
                          int width, int height, int tiles_x, int n_tiles,
                          global float* lo, global float* hi)
{
    int t = get_global_id(0);
    if (t >= n_tiles) return;
    int x0 = (t % tiles_x) * TILE, y0 = (t / tiles_x) * TILE;
    float3 mn = (float3)(INFINITY), mx = (float3)(-INFINITY);
    for (int y = y0; y < min(y0 + TILE, height); ++y) {
        for (int x = x0; x < min(x0 + TILE, width); ++x) {
            int p = y * width + x;
            if (material[p] >= 0) {
                float3 v = vload3(p, position);
                mn = fmin(mn, v);
                mx = fmax(mx, v);
            }
        }
    }
    vstore3(mn, t, lo);
    vstore3(mx, t, hi);
}
