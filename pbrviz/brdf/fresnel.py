"""Fresnel reflectance, float64 twins of ``kernels/fresnel.cl``.

Schlick 1994; pbrt-v4 ``FrDielectric``; pbrt-v3 ``FrConductor`` rewritten
without cancellation (see the kernel's comment for the algebra).
"""

from __future__ import annotations

import numpy as np

from ._util import col, f64, pow5, sin2_from_cos, sq

__all__ = ["F_schlick", "F_dielectric", "F_conductor"]

_TINY = np.finfo(np.float32).tiny


def F_schlick(cos_i, f0, f90):
    """Schlick: f0 + (f90 - f0)(1 - cos)^5 per channel, cos clamped to [0, 1].

    Examples
    --------
    >>> F_schlick(1.0, [0.04] * 3, [1.0] * 3)   # normal incidence gives f0
    array([0.04, 0.04, 0.04])
    """
    m = 1.0 - np.clip(f64(cos_i), 0.0, 1.0)
    f0, f90 = f64(f0), f64(f90)
    return f0 + (f90 - f0) * col(pow5(m))


def F_dielectric(cos_i, eta):
    """Exact unpolarised dielectric Fresnel, eta = eta_t / eta_i (pbrt-v4).

    Examples
    --------
    >>> round(float(F_dielectric(1.0, 1.5)), 12)   # ((n-1)/(n+1))^2
    0.04
    """
    c = np.clip(f64(cos_i), -1.0, 1.0)
    eta = np.broadcast_to(f64(eta), np.broadcast_shapes(c.shape, np.shape(eta))).copy()
    c = np.broadcast_to(c, eta.shape).copy()
    inside = c < 0.0
    eta[inside] = 1.0 / eta[inside]  # arriving from inside: flip the interface
    c[inside] = -c[inside]
    sin2_t = sin2_from_cos(c) / sq(eta)
    cos_t = np.sqrt(np.maximum(1.0 - sin2_t, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        r_par = (eta * c - cos_t) / (eta * c + cos_t)
        r_perp = (c - eta * cos_t) / (c + eta * cos_t)
        out = 0.5 * (sq(r_par) + sq(r_perp))
    return np.where(sin2_t >= 1.0, 1.0, out)  # total internal reflection


def _fr_conductor1(c, eta, k):
    s2 = sin2_from_cos(c)
    t0 = sq(eta) - sq(k) - s2
    A = np.hypot(t0, 2.0 * eta * k)
    ek2 = 2.0 * sq(eta * k)
    with np.errstate(invalid="ignore", divide="ignore"):
        pos = t0 >= 0.0
        a2 = np.where(pos, 0.5 * (A + t0), ek2 / (A - t0))
        b2 = np.where(pos, np.where(A + t0 > 0.0, ek2 / (A + t0), 0.0), 0.5 * (A - t0))
        a = np.sqrt(a2)
        rs = (sq(a - c) + b2) / np.maximum(sq(a + c) + b2, _TINY)
        p, q = a * c, b2 * sq(c)
        rp_rs = (sq(p - s2) + q) / np.maximum(sq(p + s2) + q, _TINY)
    return 0.5 * (rs + rs * rp_rs)


def F_conductor(cos_i, eta, k):
    """Exact conductor Fresnel per channel for the complex index eta + i k.

    Examples
    --------
    >>> eta, k = np.array([0.2, 0.9, 1.1]), np.array([3.9, 2.4, 1.8])
    >>> f0 = ((eta - 1)**2 + k**2) / ((eta + 1)**2 + k**2)
    >>> bool(np.allclose(F_conductor(1.0, eta, k), f0))
    True
    """
    c = col(np.clip(f64(cos_i), 0.0, 1.0))
    return _fr_conductor1(c, f64(eta), f64(k))
