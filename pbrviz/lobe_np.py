"""Float64 NumPy twins of ``kernels/lobe.cl``: one BRDF term over directions.

Each function mirrors the kernel function of the same name branch for branch;
the model's choices (``-D MODEL_*`` for the kernel) come in as the trailing
``model``. ``params`` is the material row of :func:`pbrviz.models.material_params`.
Directions broadcast: ``w`` is (..., 3), ``wi`` (3,) or (..., 3).

What each term is over the direction ``w`` (z-up shading frame, ``wi``
toward the light; every value is what :func:`pbrviz.eval_terms` reports):

* ``lobe_D``: over half vectors, the D of the pair (w, w) (its half vector is w);
* ``lobe_G1``: the G of the pair (n, w) = Smith G1(w) for every G of the models;
* ``lobe_G``: G(wi, w) over outgoing directions;
* ``lobe_F``: F at the angle between w and the half vector of (wi, w), channel mean;
* ``lobe_f_r``: f_r(wi, w) without cosine, channel mean.
"""

from __future__ import annotations

import numpy as np

from .brdf import compose, ndf, phong
from .brdf._util import f64
from .brdf.compose import MAT, model_fresnel, model_G_vis
from .constants import FILAMENT_MIN_NOV, LEN2_MIN, VTK_DOT_MIN

__all__ = ["lobe_D", "lobe_G1", "lobe_G", "lobe_F", "lobe_f_r", "log10_1p"]

_N = np.array([0.0, 0.0, 1.0])
_INV_LN10 = 1.0 / np.log(10.0)


def _horizon(NoL, NoV, model):
    """(live, NoL, NoV) after the model's horizon rule (the kernel's lobe_horizon)."""
    hz = model.horizon
    if hz == "zero":
        return (NoL > 0.0) & (NoV > 0.0), NoL, NoV
    live = np.ones(np.broadcast_shapes(np.shape(NoL), np.shape(NoV)), dtype=bool)
    if hz == "seed":
        return live, np.maximum(NoL, 0.0), np.maximum(NoV, 0.0)
    if hz == "vtk":
        return live, np.clip(NoL, VTK_DOT_MIN, 1.0), np.clip(NoV, VTK_DOT_MIN, 1.0)
    return NoL > 0.0, np.minimum(NoL, 1.0), np.clip(NoV, FILAMENT_MIN_NOV, 1.0)  # filament


def _G_pair(l, v, params, model):
    """G of the pair (l, v) as eval_model reports it (the kernel's lobe_G_pair)."""
    p = f64(params)
    NoL, NoV = f64(l)[..., 2], f64(v)[..., 2]
    live, NoL, NoV = _horizon(NoL, NoV, model)
    shape = np.broadcast_shapes(NoL.shape, NoV.shape)
    if model.kind != "microfacet":
        return np.where(live, 1.0, 0.0) * np.ones(shape)
    G, _ = model_G_vis(model, NoL, NoV, p)
    return np.where(live, G, 0.0)


def lobe_D(w, params, model):
    """D over half-vector directions: the D of the pair (w, w)."""
    w, p = f64(w), f64(params)
    NoL = NoV = w[..., 2]
    live, _, _ = _horizon(NoL, NoV, model)
    hs = w + w
    len2 = np.sum(hs * hs, axis=-1)
    has_h = len2 > LEN2_MIN  # w = 0: no half vector
    with np.errstate(invalid="ignore", divide="ignore"):
        h = hs / np.sqrt(len2)[..., None]
    NoH = h[..., 2]
    sin2_h = h[..., 1] * h[..., 1] + h[..., 0] * h[..., 0]  # |n x h|^2 with n = z
    if model.kind != "microfacet":
        shin = p[..., MAT["shininess"]]
        if model.kind in ("phong", "phong-normalized"):
            D = phong.phong_specular(2.0 * w[..., 2] * w[..., 2] - np.sum(w * w, axis=-1), shin)
        else:
            D = phong.blinn_phong_specular(NoH, shin)
    else:
        if model.horizon == "seed":
            NoH = np.maximum(NoH, 0.0)
        elif model.horizon == "vtk":
            NoH = np.clip(NoH, VTK_DOT_MIN, 1.0)
        ad = p[..., MAT["alpha_d"]]
        with np.errstate(invalid="ignore", divide="ignore"):
            D = {"ggx": lambda: ndf.D_ggx(NoH, sin2_h, ad),
                 "ggx-textbook": lambda: ndf.D_ggx_textbook(NoH, ad),
                 "ggx-seed": lambda: ndf.D_ggx_seed(NoH, ad),
                 "beckmann": lambda: ndf.D_beckmann(NoH, sin2_h, ad)}[model.D]()
    return np.where(live & has_h, D, 0.0)


def lobe_G1(w, params, model):
    """Smith G1 over directions: the G of the pair (n, w)."""
    return _G_pair(_N, w, params, model)


def lobe_G(wi, w, params, model):
    """G(wi, w) over outgoing directions for the fixed incident direction."""
    return _G_pair(wi, w, params, model)


def lobe_F(wi, w, params, model):
    """F(w . h), h the half vector of (wi, w), mean of the channels."""
    wi, w, p = f64(wi), f64(w), f64(params)
    wi, w = np.broadcast_arrays(wi, w)
    live, _, _ = _horizon(wi[..., 2], w[..., 2], model)
    if model.kind != "microfacet":  # Phong models have no F
        return np.zeros(live.shape)
    hs = wi + w
    len2 = np.sum(hs * hs, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        h = np.where((len2 > LEN2_MIN)[..., None], hs / np.sqrt(len2)[..., None], _N)
    VoH = np.sum(w * h, axis=-1)
    if model.horizon == "seed":
        VoH = np.clip(VoH, 0.0, 1.0)
    elif model.horizon == "vtk":
        VoH = np.clip(VoH, VTK_DOT_MIN, 1.0)
    F = model_fresnel(model, VoH, p)
    return np.where(live, F.mean(axis=-1), 0.0)


def lobe_f_r(wi, w, params, model):
    """f_r(wi, w) without the cosine, mean of the channels (the full model)."""
    f, _, _, _ = compose.eval_model(wi, w, _N, params, model)
    return f.mean(axis=-1)


def log10_1p(x):
    """BRDF Explorer's log scale log10(1 + x), through log1p (small x keep their digits)."""
    return np.log1p(f64(x)) * _INV_LN10
