/* uv.cl -- analytic texture coordinates and tangents of spheres and planes
 * (twin: pbrviz/texture/uv_np.py; the convention is written out in docs/textures.md).
 *
 * (u, v) follow glTF: (0, 0) is the top-left of the image, v grows downward.
 * Tangent = dP/du normalised; its w is the glTF handedness sign with which
 * B = cross(N, T) w points up the image (toward -dP/dv), +1 for both maps
 * here, as neither mirrors the image.
 *
 * Sphere (polar axis world +z, as the scenes are z-up): with d = P - centre,
 *   u = frac(atan2(d.y, d.x) / 2 pi),   v = atan2(|d.xy|, d.z) / pi,
 * the numbers vtkTextureMapToSphere gives as (s, t) with PreventSeam off
 * (PyVista's texture_map_to_sphere(prevent_seam=False)): +z, v = 0, is the top
 * row of the image, u runs east (counter-clockwise seen from +z). VTK reads t
 * from the bottom of the image, so a VTK render of the same map takes
 * t = 1 - v. T = (-sin phi, cos phi, 0) (east).
 *
 * Plane through `point` with unit `normal` and in-plane axis axis_u
 * (pbrviz.render.visibility.plane_axes), axis_v = cross(normal, axis_u):
 *   u = 0.5 + dot(P - point, axis_u) / scale,  v = 0.5 - dot(P - point, axis_v) / scale,
 * so a finite square of side `scale` spans [0, 1]^2 with image up along
 * axis_v; VTK's (s, t) = (u, 1 - v) are vtkTextureMapToPlane's with origin the
 * corner point - h axis_u - h axis_v, point1 along axis_u, point2 along axis_v.
 * T = axis_u.
 *
 * uv density = uv area per world area, for the ray-cone level of detail
 * (texture.cl, texture_lod_constant).
 */
#ifndef PBRVIZ_UV_CL
#define PBRVIZ_UV_CL
#include "common.h"

#if PBRVIZ_WIDTH != 1
#error "uv.cl is written per pixel (PBRVIZ_WIDTH 1)"
#endif

#pragma OPENCL FP_CONTRACT OFF

/* (u, v) of a point of the sphere about `center`. */
float2 sphere_uv(float3 position, float3 center)
{
    float3 d = position - center;
    float rxy = sqrt(d.x * d.x + d.y * d.y);
    float u = atan2(d.y, d.x) * (0.5f * PBRVIZ_INV_PI);  /* atan2(0, 0) = 0: u = 0 on the axis */
    u = u - floor(u);                      /* [0, 1]; 1 only where rounding meets the seam (the same texel under repeat) */
    float v = atan2(rxy, d.z) * PBRVIZ_INV_PI;            /* atan2, not acos(d.z / r): accurate at the poles too */
    return (float2)(u, v);
}

/* (T, w) of the sphere at `position`: T = dP/du normalised = (-d.y, d.x, 0) / |d.xy|, w = +1. */
float4 sphere_tangent(float3 position, float3 center)
{
    float3 d = position - center;
    float rxy = sqrt(d.x * d.x + d.y * d.y);
    /* on the axis dP/du = 0: the limit along phi = 0 (u = 0 there, sphere_uv), +y */
    if (!(rxy > 0.0f)) return (float4)(0.0f, 1.0f, 0.0f, 1.0f);
    return (float4)(-d.y / rxy, d.x / rxy, 0.0f, 1.0f);
}

/* uv area per world area of the sphere at `position`: du dv = dphi dtheta / (2 pi^2)
 * over dA = r^2 sin(theta) dtheta dphi, i.e. 1 / (2 pi^2 |d| |d.xy|).
 * At the poles (|d.xy| = 0) inf: the coarsest level (the map pinches there). */
float sphere_uv_density(float3 position, float3 center)
{
    float3 d = position - center;
    float rxy = sqrt(d.x * d.x + d.y * d.y);
    return 1.0f / (2.0f * PBRVIZ_PI * PBRVIZ_PI * length(d) * rxy);
}

/* (u, v) of a point of the plane: `scale` world units per texture repeat. */
float2 plane_uv(float3 position, float3 point, float3 normal, float3 axis_u, float scale)
{
    float3 d = position - point;
    float3 axis_v = cross(normal, axis_u);
    return (float2)(0.5f + dot(d, axis_u) / scale, 0.5f - dot(d, axis_v) / scale);
}

/* (T, w) of the plane: T = dP/du normalised = axis_u (unit, in the plane), w = +1
 * (B = cross(N, T) = axis_v, image up). */
float4 plane_tangent(float3 axis_u)
{
    return (float4)(axis_u, 1.0f);
}

/* uv area per world area of the plane: 1 / scale^2. */
float plane_uv_density(float scale)
{
    return 1.0f / (scale * scale);
}

#endif
