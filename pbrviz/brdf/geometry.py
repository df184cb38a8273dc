"""Masking-shadowing G and visibility V = G / (4 NoL NoV), float64 twins of
``kernels/geometry.cl``. Walter et al. 2007; Heitz 2014; Hammon 2017; Karis 2013.
"""

from __future__ import annotations

import numpy as np

from ..constants import VTK_DOT_MIN
from ._util import f64, sin2_from_cos, sq

__all__ = [
    "G1_smith_ggx", "Lambda_ggx", "G_smith_separable", "G_smith_correlated",
    "V_smith_separable", "V_smith_correlated", "V_smith_correlated_fast",
    "G1_schlick_ggx", "G_schlick_ggx", "k_schlick_direct", "k_schlick_ibl", "V_vtk",
]

_TINY = np.finfo(np.float32).tiny  # FLT_MIN, the kernels' last-resort denominator floor


def G1_smith_ggx(cos_t, alpha):
    """Exact Smith G1 for GGX: 2 cos / (cos + sqrt(a^2 + (1 - a^2) cos^2)).

    Examples
    --------
    >>> float(G1_smith_ggx(1.0, 0.5))              # no masking seen along the normal
    1.0
    >>> round(float(G1_smith_ggx(0.5, 1.0)), 12)   # alpha = 1: 2 cos / (cos + 1) = 2/3
    0.666666666667
    >>> bool(np.isclose(G1_smith_ggx(0.5, 0.3), 1 / (1 + Lambda_ggx(0.5, 0.3))))  # G1 = 1/(1 + Lambda)
    True
    """
    c, a2 = f64(cos_t), sq(f64(alpha))
    with np.errstate(invalid="ignore", divide="ignore"):
        out = 2.0 * c / (c + np.sqrt(a2 + (1.0 - a2) * sq(c)))
    return np.where(c > 0.0, out, 0.0)


def Lambda_ggx(cos_t, alpha):
    """Smith Lambda for GGX, x / (2 (1 + sqrt(1 + x))) with x = a^2 tan^2.

    Examples
    --------
    >>> float(Lambda_ggx(1.0, 0.5))                # tan = 0 at the normal: no masking
    0.0
    >>> float(Lambda_ggx(0.0, 0.5))                # grazing: the kernel's +inf
    inf
    """
    c = f64(cos_t)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        x = sq(f64(alpha)) * sin2_from_cos(c) / sq(c)
        out = x / (2.0 * (1.0 + np.sqrt(1.0 + x)))
    return np.where(c > 0.0, out, np.inf)


def G_smith_separable(NoL, NoV, alpha):
    """Separable Smith G1(l) G1(v).

    Examples
    --------
    >>> float(G_smith_separable(1.0, 1.0, 0.5))     # both along the normal: unshadowed
    1.0
    >>> bool(np.isclose(G_smith_separable(0.5, 0.8, 0.3), G1_smith_ggx(0.5, 0.3) * G1_smith_ggx(0.8, 0.3)))
    True
    """
    return G1_smith_ggx(NoL, alpha) * G1_smith_ggx(NoV, alpha)


def G_smith_correlated(NoL, NoV, alpha):
    """Height-correlated Smith 1 / (1 + Lambda(l) + Lambda(v)) (Heitz 2014).

    Examples
    --------
    >>> float(G_smith_correlated(1.0, 1.0, 0.5))
    1.0
    >>> # correlated masking shadows less than the separable product (Heitz 2014)
    >>> bool(G_smith_correlated(0.3, 0.4, 0.5) > G_smith_separable(0.3, 0.4, 0.5))
    True
    """
    l, v = f64(NoL), f64(NoV)
    with np.errstate(invalid="ignore"):
        out = 1.0 / (1.0 + Lambda_ggx(l, alpha) + Lambda_ggx(v, alpha))
    return np.where((l > 0.0) & (v > 0.0), out, 0.0)


def V_smith_separable(NoL, NoV, alpha):
    """Separable Smith as a visibility, 1 / ((NoL + sqrt(..)) (NoV + sqrt(..))).

    Examples
    --------
    >>> float(V_smith_separable(1.0, 1.0, 0.5))     # V = G / (4 NoL NoV) = 1/4 at the normal
    0.25
    >>> l, v, a = 0.5, 0.8, 0.3
    >>> bool(np.isclose(V_smith_separable(l, v, a), G_smith_separable(l, v, a) / (4 * l * v)))
    True
    """
    l, v, a2 = f64(NoL), f64(NoV), sq(f64(alpha))
    with np.errstate(invalid="ignore", divide="ignore"):
        gl = l + np.sqrt(a2 + (1.0 - a2) * sq(l))
        gv = v + np.sqrt(a2 + (1.0 - a2) * sq(v))
        out = 1.0 / (gl * gv)
    return np.where((l > 0.0) & (v > 0.0), out, 0.0)


def V_smith_correlated(NoL, NoV, alpha):
    """Height-correlated Smith visibility (Filament's V_SmithGGXCorrelated).

    Examples
    --------
    >>> float(V_smith_correlated(1.0, 1.0, 0.5))    # V = G / (4 NoL NoV) = 1/4 at the normal
    0.25
    >>> l, v, a = 0.5, 0.8, 0.3
    >>> bool(np.isclose(V_smith_correlated(l, v, a), G_smith_correlated(l, v, a) / (4 * l * v)))
    True
    """
    l, v, a2 = f64(NoL), f64(NoV), sq(f64(alpha))
    with np.errstate(invalid="ignore", divide="ignore"):
        gv = l * np.sqrt(sq(v) * (1.0 - a2) + a2)
        gl = v * np.sqrt(sq(l) * (1.0 - a2) + a2)
        out = 0.5 / np.maximum(gv + gl, _TINY)
    return np.where((l > 0.0) & (v > 0.0), out, 0.0)


def V_smith_correlated_fast(NoL, NoV, alpha):
    """Hammon 2017: 0.5 / mix(2 NoL NoV, NoL + NoV, alpha).

    Examples
    --------
    >>> float(V_smith_correlated_fast(1.0, 1.0, 0.5))   # exact at the normal: 1/4
    0.25
    >>> # an approximation elsewhere: about 9 % below the exact V here, exact again at alpha = 1
    >>> round(float(V_smith_correlated_fast(0.5, 0.8, 0.3) / V_smith_correlated(0.5, 0.8, 0.3)), 3)
    0.906
    >>> bool(np.isclose(V_smith_correlated_fast(0.5, 0.8, 1.0), V_smith_correlated(0.5, 0.8, 1.0)))
    True
    """
    l, v, a = f64(NoL), f64(NoV), f64(alpha)
    with np.errstate(invalid="ignore", divide="ignore"):
        m = 2.0 * l * v * (1.0 - a) + (l + v) * a
        out = 0.5 / np.maximum(m, _TINY)
    return np.where((l > 0.0) & (v > 0.0), out, 0.0)


def G1_schlick_ggx(cos_t, k):
    """The seed's Schlick-GGX G1 = cos / (cos (1 - k) + k), cos clamped at 0.

    Examples
    --------
    >>> float(G1_schlick_ggx(1.0, 0.25))            # cos / (cos (1 - k) + k) = 1 at the normal
    1.0
    >>> float(G1_schlick_ggx(0.5, 1.0))             # k = 1: G1 = cos
    0.5
    """
    c, k = np.maximum(f64(cos_t), 0.0), f64(k)
    with np.errstate(invalid="ignore", divide="ignore"):
        return c / (c * (1.0 - k) + k)


def G_schlick_ggx(NoL, NoV, k):
    """The seed's GeometrySmith, G1(l) G1(v) with Schlick-GGX.

    Examples
    --------
    >>> float(G_schlick_ggx(0.5, 0.5, 1.0))         # k = 1: G = NoL NoV
    0.25
    """
    return G1_schlick_ggx(NoL, k) * G1_schlick_ggx(NoV, k)


def k_schlick_direct(roughness):
    """k = (r + 1)^2 / 8 for analytic lights (the seed, Karis 2013).

    Examples
    --------
    >>> float(k_schlick_direct(1.0))                # (1 + 1)^2 / 8
    0.5
    >>> float(k_schlick_direct(0.0))                # (0 + 1)^2 / 8: never below 1/8
    0.125
    """
    return sq(f64(roughness) + 1.0) / 8.0


def k_schlick_ibl(alpha):
    """k = alpha / 2 for image-based lighting (the seed).

    Examples
    --------
    >>> float(k_schlick_ibl(0.25))                  # alpha / 2
    0.125
    """
    return f64(alpha) / 2.0


def V_vtk(NoL, NoV, roughness):
    """VTK's visibility: height-correlated Smith with alpha = r, cosines in [1e-5, 1].

    Examples
    --------
    >>> float(V_vtk(1.0, 1.0, 0.5))                 # 1/4 at the normal, as every visibility
    0.25
    >>> # alpha = roughness here: V_smith_correlated with alpha = r, cosines clamped
    >>> bool(np.isclose(V_vtk(0.5, 0.8, 0.3), V_smith_correlated(0.5, 0.8, 0.3)))
    True
    >>> bool(np.isfinite(V_vtk(0.0, 0.0, 0.3)))     # cosines floored at 1e-5: no 0/0
    True
    """
    l = np.clip(f64(NoL), VTK_DOT_MIN, 1.0)
    v = np.clip(f64(NoV), VTK_DOT_MIN, 1.0)
    r2 = sq(f64(roughness))
    gv = l * np.sqrt(sq(v) * (1.0 - r2) + r2)
    gl = v * np.sqrt(sq(l) * (1.0 - r2) + r2)
    return 0.5 / (gv + gl)
