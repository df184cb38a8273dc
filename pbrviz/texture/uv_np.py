"""Float64 NumPy twins of ``kernels/uv.cl``: analytic (u, v) and tangents of spheres and planes.

(u, v) follow glTF: (0, 0) is the top-left of the image, v grows downward.
The tangent is dP/du normalised, with the glTF handedness w for which
B = cross(N, T) w points up the image (toward -dP/dv): +1 for both maps, as
neither mirrors the image.

Sphere (polar axis world +z; the scenes are z-up), d = P - centre:
u = frac(atan2(d_y, d_x) / 2 pi), v = atan2(|d_xy|, d_z) / pi. These are the
numbers ``vtkTextureMapToSphere`` gives as (s, t) with PreventSeam off
(PyVista: ``texture_map_to_sphere(prevent_seam=False)``; PyVista's default
mirrors u at the seam, which a tiling texture cannot use). Read with glTF's
top-left origin, +z (v = 0) is the image's top row and u runs east
(counter-clockwise seen from +z), so an image appears upright and unmirrored
seen from outside; VTK reads t from the bottom row, so a VTK render of the
same map needs t = 1 - v. T = (-sin phi, cos phi, 0) (east).

Plane through ``point`` with unit ``normal`` and unit in-plane ``axis_u``
(:func:`pbrviz.render.visibility.plane_axes`), axis_v = cross(normal, axis_u):
u = 0.5 + (P - point).axis_u / scale, v = 0.5 - (P - point).axis_v / scale. A
finite square of side ``scale`` spans [0, 1]^2, image up along axis_v; VTK's
(s, t) = (u, 1 - v) are ``vtkTextureMapToPlane``'s with the origin at the
corner point - h axis_u - h axis_v, point1 along axis_u, point2 along axis_v.
T = axis_u.

uv density = uv area per world area (the ray-cone level of detail,
:func:`pbrviz.texture.texture_np.texture_lod_constant`).

Examples
--------
>>> import numpy as np
>>> u, v = sphere_uv([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.0, 0.0, 0.0]).T
>>> u.tolist(), v.tolist()
([0.0, 0.25, 0.0], [0.5, 0.5, 0.0])
"""

from __future__ import annotations

import numpy as np

__all__ = ["sphere_uv", "sphere_tangent", "sphere_uv_density", "plane_uv", "plane_tangent",
           "plane_uv_density"]


def _a(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def _dot(a, b) -> np.ndarray:
    return np.sum(a * b, axis=-1)


def sphere_uv(position, center):
    """(u, v) (..., 2) of points of the sphere about ``center``; u in [0, 1), v in [0, 1].

    Examples
    --------
    >>> # -y is three quarters east of +x; the south pole is the bottom row (v = 1)
    >>> sphere_uv([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0]], [0.0, 0.0, 0.0]).tolist()
    [[0.75, 0.5], [0.0, 1.0]]
    """
    d = _a(position) - _a(center)
    rxy = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1])
    u = np.arctan2(d[..., 1], d[..., 0]) * (0.5 / np.pi)   # arctan2(0, 0) = 0: u = 0 on the axis
    u = u - np.floor(u)
    v = np.arctan2(rxy, d[..., 2]) / np.pi                  # arctan2, not arccos(d_z / r): accurate at the poles
    return np.stack([u, v], -1)


def sphere_tangent(position, center):
    """(T, w) (..., 4): T = dP/du normalised = (-d_y, d_x, 0) / |d_xy|, w = +1.

    On the polar axis dP/du = 0: the limit along phi = 0 (where sphere_uv puts u = 0), +y.

    Examples
    --------
    >>> sphere_tangent([[1.0, 0.0, 0.0], [0.0, 0.0, 2.0]], [0.0, 0.0, 0.0]).tolist()
    [[-0.0, 1.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0]]
    """
    d = _a(position) - _a(center)
    rxy = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1])
    ok = rxy > 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.stack([-d[..., 1] / rxy, d[..., 0] / rxy, np.zeros_like(rxy), np.ones_like(rxy)], -1)
    return np.where(ok[..., None], t, np.array([0.0, 1.0, 0.0, 1.0]))


def sphere_uv_density(position, center):
    """uv area per world area, 1 / (2 pi^2 |d| |d_xy|) (du dv = dphi dtheta / 2 pi^2 over
    dA = r^2 sin(theta) dtheta dphi); inf at the poles, where the map pinches.

    Examples
    --------
    >>> import numpy as np
    >>> # the map's uv area 1 over the sphere's 4 pi r^2, at the equator pi/2 times the mean
    >>> bool(np.isclose(sphere_uv_density([1.0, 0.0, 0.0], [0, 0, 0]), 1 / (2 * np.pi**2)))
    True
    """
    d = _a(position) - _a(center)
    rxy = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1])
    with np.errstate(divide="ignore"):
        return 1.0 / (2.0 * np.pi * np.pi * np.sqrt(_dot(d, d)) * rxy)


def plane_uv(position, point, normal, axis_u, scale):
    """(u, v) (..., 2) of points of the plane: ``scale`` world units per texture repeat.

    Examples
    --------
    >>> plane_uv([[1.0, 0.0, 0.0]], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], 4.0).tolist()
    [[0.75, 0.5]]
    """
    d = _a(position) - _a(point)
    axis_u = _a(axis_u)
    axis_v = np.cross(_a(normal), axis_u)
    s = _a(scale)
    return np.stack(np.broadcast_arrays(0.5 + _dot(d, axis_u) / s, 0.5 - _dot(d, axis_v) / s), -1)


def plane_tangent(axis_u):
    """(T, w) (4,) or (..., 4) of the plane: T = axis_u, w = +1 (B = cross(N, T) = axis_v, image up).

    Examples
    --------
    >>> plane_tangent([1.0, 0.0, 0.0]).tolist()
    [1.0, 0.0, 0.0, 1.0]
    """
    a = _a(axis_u)
    return np.concatenate([a, np.ones(a.shape[:-1] + (1,))], -1)


def plane_uv_density(scale):
    """uv area per world area of the plane, 1 / scale^2.

    Examples
    --------
    >>> float(plane_uv_density(4.0))   # one repeat per 4 x 4 world units: 1 / 16
    0.0625
    """
    s = _a(scale)
    return 1.0 / (s * s)
