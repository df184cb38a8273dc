"""The equirectangular mapping, in float64: twin of ``kernels/envmap.cl``.

This module and ``kernels/envmap.cl`` are the one place per language where a
direction becomes a texel and back (the convention is written in
:mod:`pbrviz.envmap`). Every function takes the environment's ``frame``:
10 floats, the world-to-environment rotation R (row-major 3 x 3, so that the
environment's up axis becomes local +y) and the rotation about up in radians
(:func:`pbrviz.envmap.env_frame` builds it).

For a local direction d = R w:
theta = arccos(d_y) in [0, pi] (0 = up), phi = atan2(d_z, d_x) in (-pi, pi];
u = frac(0.5 + (phi + rotation) / (2 pi)), v = theta / pi; texel (row, col) =
(floor(v H), floor(u W)), texel centres at ((row + 0.5) / H, (col + 0.5) / W),
row 0 at the top (up). Lookups are bilinear, wrapping in u, clamped in v.

Examples
--------
>>> import numpy as np
>>> frame = np.r_[np.eye(3).ravel(), 0.0]
>>> u, v = env_dir_to_uv(np.array([1.0, 0.0, 0.0]), frame)
>>> float(u), float(v)
(0.5, 0.5)
>>> np.round(env_uv_to_dir(0.5, 0.0, frame), 12).tolist()
[0.0, 1.0, 0.0]
"""

from __future__ import annotations

import numpy as np

__all__ = ["env_dir_to_uv", "env_uv_to_dir", "env_lookup"]

TWO_PI = 2.0 * np.pi


def _f64(x):
    return np.asarray(x, dtype=np.float64)


def env_dir_to_uv(d, frame):
    """(u, v) in [0, 1) x [0, 1] of world directions ``d`` (..., 3) (unit length).

    Returns a pair of arrays of shape (...); the kernel returns them as a float2.

    Examples
    --------
    >>> from pbrviz.envmap import env_frame
    >>> f = env_frame()                             # y up, no rotation
    >>> u, v = env_dir_to_uv(np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]), f)
    >>> v.tolist(), u[1].item()                     # up: the top row v = 0; +x: the horizon, u = 1/2
    ([0.0, 0.5], 0.5)
    """
    d, frame = _f64(d), _f64(frame)
    R = frame[:9].reshape(3, 3)
    loc = d @ R.T
    y = np.clip(loc[..., 1], -1.0, 1.0)
    theta = np.arccos(y)
    phi = np.arctan2(loc[..., 2], loc[..., 0])
    u = 0.5 + (phi + frame[9]) / TWO_PI
    u = u - np.floor(u)
    return u, theta / np.pi


def env_uv_to_dir(u, v, frame):
    """The world direction (..., 3) at map coordinates (u, v) (the inverse of env_dir_to_uv).

    Examples
    --------
    >>> from pbrviz.envmap import env_frame
    >>> f = env_frame(rotation=30.0)
    >>> d = np.array([0.6, 0.0, 0.8])
    >>> u, v = env_dir_to_uv(d, f)
    >>> bool(np.allclose(env_uv_to_dir(u, v, f), d))   # the inverse of env_dir_to_uv
    True
    """
    u, v, frame = _f64(u), _f64(v), _f64(frame)
    R = frame[:9].reshape(3, 3)
    phi = TWO_PI * (u - 0.5) - frame[9]
    theta = np.pi * v
    st = np.sin(theta)
    loc = np.stack(np.broadcast_arrays(st * np.cos(phi), np.cos(theta), st * np.sin(phi)), -1)
    return loc @ R  # R is orthonormal: R^T loc, written for row vectors


def env_lookup(env, width, height, frame, d):
    """Bilinear radiance (..., 3) of the map ``env`` (H*W*3 floats, row 0 = up) toward ``d``.

    Wraps in u (columns), clamps in v (rows); texel centres sit at half-integers.

    Examples
    --------
    >>> from pbrviz.envmap import env_frame
    >>> env = np.tile([1.0, 0.5, 0.25], 4 * 8)          # a constant 4 x 8 map, flat H*W*3
    >>> env_lookup(env, 8, 4, env_frame(), np.array([0.0, 0.6, 0.8])).tolist()   # bilinear of a constant
    [1.0, 0.5, 0.25]
    """
    W, H = int(width), int(height)
    L = _f64(env).reshape(H, W, 3)
    u, v = env_dir_to_uv(d, frame)
    x = u * W - 0.5
    y = v * H - 0.5
    x0 = np.floor(x)
    y0 = np.floor(y)
    fx = (x - x0)[..., None]
    fy = (y - y0)[..., None]
    c0 = np.mod(x0.astype(np.int64), W)
    c1 = np.mod(c0 + 1, W)
    r0 = np.clip(y0.astype(np.int64), 0, H - 1)
    r1 = np.clip(y0.astype(np.int64) + 1, 0, H - 1)
    top = L[r0, c0] * (1.0 - fx) + L[r0, c1] * fx
    bot = L[r1, c0] * (1.0 - fx) + L[r1, c1] * fx
    return top * (1.0 - fy) + bot * fy
