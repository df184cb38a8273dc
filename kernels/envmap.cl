/* envmap.cl -- the equirectangular environment mapping (twin: pbrviz/ibl/envmap_np.py).
 *
 * The one place in OpenCL where a direction becomes a texel and back; the
 * convention is written in pbrviz/ibl/envmap.py. frame[] = the world-to-
 * environment rotation R (row-major 3x3, the environment's up -> local +y),
 * then the rotation about up in radians. For d = R w:
 *   theta = acos(d.y) (0 = up), phi = atan2(d.z, d.x);
 *   u = frac(0.5 + (phi + rotation) / 2pi), v = theta / pi;
 *   texel (row, col) = (floor(v H), floor(u W)), row 0 at the top (up).
 * env[] holds H*W RGB float triples, row-major from the top row.
 * Lookups are bilinear, wrapping in u, clamped in v. Per pixel (width 1) only.
 */
#ifndef PBRVIZ_ENVMAP_CL
#define PBRVIZ_ENVMAP_CL
#include "common.h"

#define ENV_FRAME_STRIDE 10
#define PBRVIZ_TWO_PI 6.28318530717958647692f

static float3 env_to_local(float3 d, global const float* frame)
{
    return (float3)(frame[0] * d.x + frame[1] * d.y + frame[2] * d.z,
                    frame[3] * d.x + frame[4] * d.y + frame[5] * d.z,
                    frame[6] * d.x + frame[7] * d.y + frame[8] * d.z);
}

float2 env_dir_to_uv(float3 d, global const float* frame)
{
    float3 l = env_to_local(d, frame);
    float theta = acos(clamp(l.y, -1.0f, 1.0f));
    float phi = atan2(l.z, l.x);
    float u = 0.5f + (phi + frame[9]) / PBRVIZ_TWO_PI;
    u = u - floor(u);
    return (float2)(u, theta / PBRVIZ_PI);
}

float3 env_uv_to_dir(float u, float v, global const float* frame)
{
    float phi = PBRVIZ_TWO_PI * (u - 0.5f) - frame[9];
    float theta = PBRVIZ_PI * v;
    float st = sin(theta);
    float3 l = (float3)(st * cos(phi), cos(theta), st * sin(phi));
    /* R^T l: R is orthonormal */
    return (float3)(frame[0] * l.x + frame[3] * l.y + frame[6] * l.z,
                    frame[1] * l.x + frame[4] * l.y + frame[7] * l.z,
                    frame[2] * l.x + frame[5] * l.y + frame[8] * l.z);
}

static float3 env_texel(global const float* env, int width, int row, int col)
{
    return vload3(row * width + col, env);
}

float3 env_lookup(global const float* env, int width, int height, global const float* frame, float3 d)
{
    float2 uv = env_dir_to_uv(d, frame);
    float x = uv.x * (float)width - 0.5f;
    float y = uv.y * (float)height - 0.5f;
    float x0 = floor(x), y0 = floor(y);
    float fx = x - x0, fy = y - y0;
    int c0 = (int)x0 % width;
    if (c0 < 0) c0 += width;
    int c1 = (c0 + 1) % width;
    int r0 = clamp((int)y0, 0, height - 1);
    int r1 = clamp((int)y0 + 1, 0, height - 1);
    float3 top = env_texel(env, width, r0, c0) * (1.0f - fx) + env_texel(env, width, r0, c1) * fx;
    float3 bot = env_texel(env, width, r1, c0) * (1.0f - fx) + env_texel(env, width, r1, c1) * fx;
    return top * (1.0f - fy) + bot * fy;
}

#endif
