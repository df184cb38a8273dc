"""Float64 NumPy twins of ``kernels/light.cl``, ``display.cl`` and ``shade.cl``.

Functions whose kernel reads compile-time model or display choices take them
as a trailing ``model`` / ``display`` argument (the kernel gets them as -D).
"""

from __future__ import annotations

import numpy as np

from ..brdf import compose
from ..brdf._util import f64
from ..constants import POINT_LIGHT_MIN_DIST2, VTK_DOT_MIN

__all__ = ["window_falloff", "point_falloff", "spot_factor", "tonemap_reinhard", "tonemap_aces",
           "encode_srgb", "encode_gamma", "shading_cosine", "shade_point", "display_color"]

# the light table layout of kernels/light.cl
LIGHT_STRIDE, LIGHT_TYPE, LIGHT_POS, LIGHT_DIR, LIGHT_RADIANCE = 16, 0, slice(1, 4), slice(4, 7), slice(7, 10)
LIGHT_RADIUS, LIGHT_COS_CUTOFF, LIGHT_EXPONENT = 10, 11, 12
LIGHT_POINT, LIGHT_DIRECTIONAL, LIGHT_SPOT = 0, 1, 2


def window_falloff(dist2, radius):
    """(1 - (d/r)^4)^2 clamped to [0, 1] (Karis 2013); radius <= 0: no window."""
    d2, r = f64(dist2), f64(radius)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = d2 / (r * r)
        w = np.clip(1.0 - x * x, 0.0, 1.0) ** 2
    return np.where(r <= 0.0, 1.0, w)


def point_falloff(dist2, radius):
    """window / max(d^2, POINT_LIGHT_MIN_DIST2): inverse square, finite at d = 0."""
    return window_falloff(dist2, radius) / np.maximum(f64(dist2), POINT_LIGHT_MIN_DIST2)


def spot_factor(cos_axis, cos_cutoff, exponent):
    """VTK's cone: cos^exponent inside the cutoff, 0 outside (a hard edge)."""
    c = f64(cos_axis)
    return np.where(c >= f64(cos_cutoff), np.power(np.maximum(c, 0.0), f64(exponent)), 0.0)


def tonemap_reinhard(c):
    """The seed's Reinhard c / (1 + c)."""
    c = f64(c)
    return c / (1.0 + c)


def tonemap_aces(c):
    """Narkowicz 2015 ACES filmic fit, clamped to [0, 1]."""
    x = np.maximum(f64(c), 0.0)
    return np.clip((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)


def encode_srgb(c):
    """IEC 61966-2-1 sRGB transfer function on [0, 1]-clamped values."""
    x = np.clip(f64(c), 0.0, 1.0)
    return np.where(x < 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def encode_gamma(c, inv_gamma):
    """Pure gamma c^(1/gamma) on [0, 1]-clamped values (the seed, VTK: gamma 2.2)."""
    return np.power(np.clip(f64(c), 0.0, 1.0), f64(inv_gamma))


def quantize8(c):
    """Round to the nearest 8-bit level (ties to even, as convert_uchar_sat_rte)."""
    return np.rint(np.clip(f64(c), 0.0, 1.0) * 255.0).astype(np.uint8)


def shading_cosine(NoL, model):
    """The cosine multiplying f_r: VTK's clamp to [1e-5, 1], else max(N.L, 0)."""
    NoL = f64(NoL)
    return np.clip(NoL, VTK_DOT_MIN, 1.0) if model.horizon == "vtk" else np.maximum(NoL, 0.0)


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def shade_point(P, N, cam, params, ambient, lights, n_lights, light_index, vis, model):
    """Outgoing radiance toward ``cam`` at points P (..., 3), sum over lights + ambient.

    ``params`` is (..., MAT_STRIDE) (per point), ``lights`` the flat light table,
    ``light_index`` the indices of the lights to use (None: the first ``n_lights``,
    as the kernel without CULL_LIGHTS), ``vis`` (..., L) shadow-ray visibility
    (0/1) or None when shadows are off.
    """
    P, N, params = f64(P), f64(N), f64(params)
    lights = f64(lights).reshape(-1, LIGHT_STRIDE)
    V = f64(cam) - P
    V = V / np.linalg.norm(V, axis=-1, keepdims=True)
    Lo = np.zeros(P.shape)
    for li in range(int(n_lights)):
        gi = li if light_index is None else int(light_index[li])
        lt = lights[gi]
        radiance = np.broadcast_to(lt[LIGHT_RADIANCE], P.shape)
        if int(lt[LIGHT_TYPE]) == LIGHT_DIRECTIONAL:
            L = np.broadcast_to(-lt[LIGHT_DIR], P.shape)
        else:
            d = lt[LIGHT_POS] - P
            dist2 = _dot(d, d)
            L = d / np.sqrt(np.maximum(dist2, POINT_LIGHT_MIN_DIST2))[..., None]
            radiance = radiance * point_falloff(dist2, lt[LIGHT_RADIUS])[..., None]
            if int(lt[LIGHT_TYPE]) == LIGHT_SPOT:
                sf = spot_factor(_dot(-L, lt[LIGHT_DIR]), lt[LIGHT_COS_CUTOFF], lt[LIGHT_EXPONENT])
                radiance = radiance * sf[..., None]
        if vis is not None:
            radiance = radiance * f64(vis)[..., gi, None]  # 0 when a shadow ray was blocked
        f, _, _, _ = compose.eval_model(L, V, N, params, model)
        Lo += f * radiance * shading_cosine(_dot(N, L), model)[..., None]
    M = compose.MAT
    amb = params[..., M["ao"]] if model.kind == "microfacet" else params[..., M["ambient"]]
    return Lo + f64(ambient) * params[..., M["albedo"]] * amb[..., None]


def display_color(c, exposure, inv_gamma, display):
    """Tone map (display.tonemap) then encode (display.encoding) linear colours."""
    x = f64(c) * exposure
    if display.tonemap == "reinhard":
        x = tonemap_reinhard(x)
    elif display.tonemap == "aces":
        x = tonemap_aces(x)
    return encode_srgb(x) if display.encoding == "srgb" else encode_gamma(x, inv_gamma)
