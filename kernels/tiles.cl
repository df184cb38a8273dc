/* tiles.cl -- per-tile bounding boxes of the visible surface, for light culling.
 * One work-item per TILE x TILE tile; background pixels are skipped; a tile
 * without a covered pixel gets lo = +inf, hi = -inf. */
#include "common.h"
#include "light_cull.h"
#include "aos.h"                 /* load_aos8: 8 pixels' positions at a time */

#ifndef TILE
#define TILE 16
#endif

/* The lights' culling columns, 16 lights a row-chunk: table[k * n_pad + l] holds
 * light l's centre x, y, z (k = 0, 1, 2), window radius (3) and 1 where it is
 * always kept (4; light_cull.h's light_always_kept); lights n_lights .. n_pad
 * are never kept. One work-item per light. */
__kernel void cull_light_table(global const float* lights, int n_lights, int n_pad, global float* table)
{
    int l = get_global_id(0);
    if (l >= n_pad) return;
    int real = l < n_lights;
    global const float* lt = lights + (real ? l : 0) * 16;
    table[l] = real ? lt[1] : 0.0f;
    table[n_pad + l] = real ? lt[2] : 0.0f;
    table[2 * n_pad + l] = real ? lt[3] : 0.0f;
    table[3 * n_pad + l] = real ? lt[10] : 0.0f;
    table[4 * n_pad + l] = (real && light_always_kept(lt)) ? 1.0f : 0.0f;
}

/* the box of the covered points of rows y0 .. y1 - 1, columns x0 .. x1 - 1:
 * 8 pixels at a time (load_aos8, uncovered lanes +-inf), the row's last
 * x1 - x0 mod 8 pixels one at a time; mn = +inf, mx = -inf when none is covered */
static PBRVIZ_FN void covered_box(global const float* position, global const int* material, int width,
                                  int x0, int x1, int y0, int y1, float3* lo, float3* hi)
{
    float8 lx = (float8)(INFINITY), ly = lx, lz = lx, hx = (float8)(-INFINITY), hy = hx, hz = hx;
    float3 mn = (float3)(INFINITY), mx = (float3)(-INFINITY);
    for (int y = y0; y < y1; ++y) {
        int x = x0;
        for (; x + 8 <= x1; x += 8) {
            int p = y * width + x;
            int8 cov = vload8(0, material + p) >= 0;
            float8 px, py, pz;
            load_aos8(position + 3 * p, 0, &px, &py, &pz);
            lx = fmin(lx, select((float8)(INFINITY), px, cov));
            ly = fmin(ly, select((float8)(INFINITY), py, cov));
            lz = fmin(lz, select((float8)(INFINITY), pz, cov));
            hx = fmax(hx, select((float8)(-INFINITY), px, cov));
            hy = fmax(hy, select((float8)(-INFINITY), py, cov));
            hz = fmax(hz, select((float8)(-INFINITY), pz, cov));
        }
        for (; x < x1; ++x) {
            int p = y * width + x;
            if (material[p] >= 0) {
                float3 v = vload3(p, position);
                mn = fmin(mn, v);
                mx = fmax(mx, v);
            }
        }
    }
    float4 a = fmin(lx.lo, lx.hi), b = fmin(ly.lo, ly.hi), c = fmin(lz.lo, lz.hi);
    float4 d = fmax(hx.lo, hx.hi), e = fmax(hy.lo, hy.hi), f = fmax(hz.lo, hz.hi);
    float2 a2 = fmin(a.lo, a.hi), b2 = fmin(b.lo, b.hi), c2 = fmin(c.lo, c.hi);
    float2 d2 = fmax(d.lo, d.hi), e2 = fmax(e.lo, e.hi), f2 = fmax(f.lo, f.hi);
    *lo = fmin(mn, (float3)(fmin(a2.x, a2.y), fmin(b2.x, b2.y), fmin(c2.x, c2.y)));
    *hi = fmax(mx, (float3)(fmax(d2.x, d2.y), fmax(e2.x, e2.y), fmax(f2.x, f2.y)));
}

__kernel void tile_bounds(global const float* position, global const int* material,
                          int width, int height, int tiles_x, int n_tiles,
                          global float* lo, global float* hi)
{
    int t = get_global_id(0);
    if (t >= n_tiles) return;
    int x0 = (t % tiles_x) * TILE, y0 = (t / tiles_x) * TILE;
    float3 mn, mx;
    covered_box(position, material, width, x0, min(x0 + TILE, width), y0, min(y0 + TILE, height), &mn, &mx);
    vstore3(mn, t, lo);
    vstore3(mx, t, hi);
}

/* Per tile: its box (covered_box, as tile_bounds) and the list of lights whose radius
 * window reaches it, made on the device (the per-tile light loops of
 * shade_wide.cl then run over tile_count[t] lights). Tiles are numbered over
 * tiles_x_out columns (the shading kernel's grid over padded rows; extra
 * columns get count 0). A light is left out only where its window is 0 on
 * the whole box: the box is widened by 8 float32 ulps of its coordinates and
 * the test keeps lights up to (1 + 2^-12) radius, more than the float
 * rounding of the box and of the distance, so a light the shading would see
 * is never dropped (pbrviz.tiles.tile_light_lists is the float64 host form;
 * the device lists hold every light the host lists hold, in ascending order).
 * The lights are tested 16 at a time from cull_light_table's columns. */
__kernel void tile_light_lists(global const float* position, global const int* material,
                               int width, int height, int tiles_x, int tiles_y, int tiles_x_out,
                               global const float* cull_table, int n_lights, int n_pad, int max_per_tile,
                               global int* lists, global int* counts)
{
    int t = get_global_id(0);
    if (t >= tiles_x_out * tiles_y) return;
    int tx = t % tiles_x_out, ty = t / tiles_x_out;
    if (tx >= tiles_x) { counts[t] = 0; return; }
    int x0 = tx * TILE, y0 = ty * TILE;
    float3 mn, mx;
    covered_box(position, material, width, x0, min(x0 + TILE, width), y0, min(y0 + TILE, height), &mn, &mx);
    if (!(mn.x <= mx.x)) { counts[t] = 0; return; }      /* no covered pixel */
    widen_cull_box(&mn, &mx);
    int n = box_light_list_global(cull_table, n_lights, n_pad, mn, mx, lists + t * max_per_tile, max_per_tile);
    counts[t] = n;
}
