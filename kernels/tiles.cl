/* tiles.cl -- per-tile bounding boxes of the visible surface, for light culling.
 * One work-item per TILE x TILE tile; background pixels are skipped; a tile
 * without a covered pixel gets lo = +inf, hi = -inf. */
#include "common.h"
#include "light_cull.h"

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

/* Per tile: its box (as tile_bounds) and the list of lights whose radius
 * window reaches it, made on the device (the per-tile light loops of
 * shade_wide.cl then run over tile_count[t] lights). Tiles are numbered over
 * tiles_x_out columns (the shading kernel's grid over padded rows; extra
 * columns get count 0). A light is left out only where its window is 0 on
 * the whole box: the box is widened by 8 float32 ulps of its coordinates and
 * the test keeps lights up to (1 + 2^-12) radius, more than the float
 * rounding of the box and of the distance, so a light the shading would see
 * is never dropped (pbrviz.tiles.tile_light_lists is the float64 host form;
 * the device lists hold every light the host lists hold, in ascending order). */
__kernel void tile_light_lists(global const float* position, global const int* material,
                               int width, int height, int tiles_x, int tiles_y, int tiles_x_out,
                               global const float* lights, int n_lights, int max_per_tile,
                               global int* lists, global int* counts)
{
    int t = get_global_id(0);
    if (t >= tiles_x_out * tiles_y) return;
    int tx = t % tiles_x_out, ty = t / tiles_x_out;
    if (tx >= tiles_x) { counts[t] = 0; return; }
    int x0 = tx * TILE, y0 = ty * TILE;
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
    if (!(mn.x <= mx.x)) { counts[t] = 0; return; }      /* no covered pixel */
    widen_cull_box(&mn, &mx);
    int n = 0;
    for (int l = 0; l < n_lights; ++l)
        if (light_may_reach_box(lights + l * 16, mn, mx) && n < max_per_tile)
            lists[t * max_per_tile + n++] = l;
    counts[t] = n;
}
