/* frame_cull.h -- light culling inside the fused frame pass (FRAME_CULL=1).
 *
 * The G-buffer path culls per 16x16 tile from the tile's box of visible
 * points (tiles.cl tile_light_lists), which needs the whole tile's G-buffer
 * first. The fused pass knows its own W points only, so each work-item makes
 * its own list from the box of its covered points: the same keep test as
 * tile_light_lists (light_cull.h: the box widened by 8 float32 ulps, lights kept up to
 * (1 + 2^-12) radius, directional and unwindowed lights always; 16 lights at a
 * time from cull_light_table's columns), ascending light order. A light left out has a window of exactly 0 at every point of
 * the box, so it would have added an exact 0 to the sum: the per-work-item
 * list, the per-tile lists and no culling give the same bytes (the bench's
 * culling entry checks the last two; tests/test_frame.py the fused one).
 * A W-pixel box is smaller than a tile's: fewer lights per pixel.
 *
 * The list is private (shade.cl's LIGHT_LIST_SPACE) and FRAME_MAX_LIGHTS
 * long (the scene's light count). Static functions only.
 */
#ifndef PBRVIZ_FRAME_CULL_H
#define PBRVIZ_FRAME_CULL_H
#include "light_cull.h"          /* the keep test, shared with tiles.cl */
#if defined(FRAME_CULL) && FRAME_CULL
#if !CULL_LIGHTS
#error "FRAME_CULL needs CULL_LIGHTS=1 (shade_point loops over the list)"
#endif

/* The lights that may reach this work-item's covered points, into list;
 * returns how many. The lights are tested 16 at a time from the columns of
 * tiles.cl's cull_light_table (n_pad lights a column), as tile_light_lists. */
static PBRVIZ_FN int frame_light_list(REAL3 pos, RINT cov, global const float* cull_table, int n_lights,
                                      int n_pad, private int* list)
{
    float3 mn = (float3)(lanes_min_where(pos.x, cov), lanes_min_where(pos.y, cov), lanes_min_where(pos.z, cov));
    float3 mx = (float3)(lanes_max_where(pos.x, cov), lanes_max_where(pos.y, cov), lanes_max_where(pos.z, cov));
    if (!(mn.x <= mx.x)) return 0;                 /* no covered pixel */
    widen_cull_box(&mn, &mx);
    return box_light_list_private(cull_table, n_lights, n_pad, mn, mx, list, n_lights);
}

#endif
#endif
