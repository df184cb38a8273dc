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
    """Exact Smith G1 for GGX: 2 cos / (cos + sqrt(a^2 + (1 - a^2) cos^2))."""
    c, a2 = f64(cos_t), sq(f64(alpha))
    with np.errstate(invalid="ignore", divide="ignore"):
        out = 2.0 * c / (c + np.sqrt(a2 + (1.0 - a2) * sq(c)))
    return np.where(c > 0.0, out, 0.0)


def Lambda_ggx(cos_t, alpha):
    """Smith Lambda for GGX, x / (2 (1 + sqrt(1 + x))) with x = a^2 tan^2."""
    c = f64(cos_t)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        x = sq(f64(alpha)) * sin2_from_cos(c) / sq(c)
        out = x / (2.0 * (1.0 + np.sqrt(1.0 + x)))
    return np.where(c > 0.0, out, np.inf)


def G_smith_separable(NoL, NoV, alpha):
    """Separable Smith G1(l) G1(v)."""
    return G1_smith_ggx(NoL, alpha) * G1_smith_ggx(NoV, alpha)


def G_smith_correlated(NoL, NoV, alpha):
    """Height-correlated Smith 1 / (1 + Lambda(l) + Lambda(v)) (Heitz 2014)."""
    l, v = f64(NoL), f64(NoV)
    with np.errstate(invalid="ignore"):
        out = 1.0 / (1.0 + Lambda_ggx(l, alpha) + Lambda_ggx(v, alpha))
    return np.where((l > 0.0) & (v > 0.0), out, 0.0)


def V_smith_separable(NoL, NoV, alpha):
    """Separable Smith as a visibility, 1 / ((NoL + sqrt(..)) (NoV + sqrt(..)))."""
    l, v, a2 = f64(NoL), f64(NoV), sq(f64(alpha))
    with np.errstate(invalid="ignore", divide="ignore"):
        gl = l + np.sqrt(a2 + (1.0 - a2) * sq(l))
        gv = v + np.sqrt(a2 + (1.0 - a2) * sq(v))
        out = 1.0 / (gl * gv)
    return np.where((l > 0.0) & (v > 0.0), out, 0.0)


def V_smith_correlated(NoL, NoV, alpha):
    """Height-correlated Smith visibility (Filament's V_SmithGGXCorrelated)."""
    l, v, a2 = f64(NoL), f64(NoV), sq(f64(alpha))
    with np.errstate(invalid="ignore", divide="ignore"):
        gv = l * np.sqrt(sq(v) * (1.0 - a2) + a2)
        gl = v * np.sqrt(sq(l) * (1.0 - a2) + a2)
        out = 0.5 / np.maximum(gv + gl, _TINY)
    return np.where((l > 0.0) & (v > 0.0), out, 0.0)


def V_smith_correlated_fast(NoL, NoV, alpha):
    """Hammon 2017: 0.5 / mix(2 NoL NoV, NoL + NoV, alpha)."""
    l, v, a = f64(NoL), f64(NoV), f64(alpha)
    with np.errstate(invalid="ignore", divide="ignore"):
        m = 2.0 * l * v * (1.0 - a) + (l + v) * a
        out = 0.5 / np.maximum(m, _TINY)
    return np.where((l > 0.0) & (v > 0.0), out, 0.0)


def G1_schlick_ggx(cos_t, k):
    """The seed's Schlick-GGX G1 = cos / (cos (1 - k) + k), cos clamped at 0."""
    c, k = np.maximum(f64(cos_t), 0.0), f64(k)
    with np.errstate(invalid="ignore", divide="ignore"):
        return c / (c * (1.0 - k) + k)


def G_schlick_ggx(NoL, NoV, k):
    """The seed's GeometrySmith, G1(l) G1(v) with Schlick-GGX."""
    return G1_schlick_ggx(NoL, k) * G1_schlick_ggx(NoV, k)


def k_schlick_direct(roughness):
    """k = (r + 1)^2 / 8 for analytic lights (the seed, Karis 2013)."""
    return sq(f64(roughness) + 1.0) / 8.0


def k_schlick_ibl(alpha):
    """k = alpha / 2 for image-based lighting (the seed)."""
    return f64(alpha) / 2.0


def V_vtk(NoL, NoV, roughness):
    """VTK's visibility: height-correlated Smith with alpha = r, cosines in [1e-5, 1]."""
    l = np.clip(f64(NoL), VTK_DOT_MIN, 1.0)
    v = np.clip(f64(NoV), VTK_DOT_MIN, 1.0)
    r2 = sq(f64(roughness))
    gv = l * np.sqrt(sq(v) * (1.0 - r2) + r2)
    gl = v * np.sqrt(sq(l) * (1.0 - r2) + r2)
    return 0.5 / (gv + gl)
