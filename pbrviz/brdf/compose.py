"""The full f_r of a model composed from the terms: twin of ``kernels/brdf.cl``.

:func:`eval_model` mirrors the kernel's ``eval_model`` branch for branch; the
model choices that the kernel gets as ``-D`` defines come in as ``model``.
"""

from __future__ import annotations

import numpy as np

from ..constants import (COS_DIV_MIN, FILAMENT_MIN_NOV, INV_PI, LEN2_MIN, MS_E_MIN, SEED_SPEC_EPS,
                         VTK_DOT_MIN)
from . import aniso as aniso_, diffuse, fresnel, geometry, ndf, phong, multiscatter as ms_
from ._util import col, f64

__all__ = ["eval_model"]

_TINY = np.finfo(np.float32).tiny

# material table layout: the same numbers as kernels/brdf.cl MAT_*. alpha_d is D's
# alpha; alpha_g is whatever G takes, per the model's alpha_g option: alpha, r (VTK)
# or Schlick's k (pbrviz.models.material_params).
MAT_STRIDE = 36
MAT = dict(albedo=slice(0, 3), metallic=3, alpha_d=4, alpha_g=5, f0=slice(6, 9),
           f90=slice(9, 12), eta=slice(12, 15), k=slice(15, 18), ior=18, kd=19, ks=20,
           shininess=21, ambient=22, ao=23,
           # energy compensation (pbrviz.models.ms_row; zero without it)
           ms_r=24, ms_kc=slice(25, 28), ms_f0=slice(28, 31), ld_f0=31, ld_f90=32, ld_fms=33,
           ld_norm=34)  # 35: padding


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _unknown(choice, value):
    """Every dispatch over a model choice ends here (brdf.cl: #error)."""
    return ValueError(f"model {choice}={value!r} has no implementation in pbrviz.brdf.compose")


def model_fresnel(model, VoH, p):
    """The model's Fresnel term at cos = v.h, (..., 3) (brdf.cl's static model_fresnel)."""
    Fn = model.F
    if Fn == "schlick":
        return fresnel.F_schlick(VoH, p[..., MAT["f0"]], p[..., MAT["f90"]])
    if Fn == "dielectric":
        return np.repeat(col(fresnel.F_dielectric(VoH, p[..., MAT["ior"]])), 3, axis=-1)
    if Fn == "conductor":
        return fresnel.F_conductor(VoH, p[..., MAT["eta"]], p[..., MAT["k"]])
    if Fn == "exact":
        fd = col(fresnel.F_dielectric(VoH, p[..., MAT["ior"]]))
        fc = fresnel.F_conductor(VoH, p[..., MAT["eta"]], p[..., MAT["k"]])
        return fd + (fc - fd) * col(p[..., MAT["metallic"]])  # OpenCL mix(a, b, t) = a + (b - a) t
    if Fn == "one":  # the white furnace
        return np.ones(np.shape(VoH) + (3,), p.dtype)
    raise _unknown("F", Fn)


def model_G_vis(model, NoL, NoV, p):
    """The model's G and the visibility it uses (brdf.cl's static model_G_vis)."""
    shape = np.broadcast_shapes(np.shape(NoL), np.shape(NoV))
    ag = p[..., MAT["alpha_g"]]
    Gn, seed_denom = model.G, model.denominator == "seed"
    if model.denominator not in ("exact", "seed"):
        raise _unknown("denominator", model.denominator)
    with np.errstate(invalid="ignore", divide="ignore"):
        if Gn in ("schlick-ggx", "none") or (Gn == "smith-separable" and seed_denom):
            if Gn == "schlick-ggx":
                G = geometry.G_schlick_ggx(NoL, NoV, ag)
            elif Gn == "none":
                G = np.ones(shape, p.dtype)
            else:
                G = geometry.G_smith_separable(NoL, NoV, ag)
            Vis = (G / (4.0 * NoV * NoL + SEED_SPEC_EPS) if seed_denom
                   else G / np.maximum(4.0 * NoV * NoL, _TINY))
        else:
            if Gn == "smith-separable":
                Vis = geometry.V_smith_separable(NoL, NoV, ag)
            elif Gn == "smith-correlated":
                Vis = geometry.V_smith_correlated(NoL, NoV, ag)
            elif Gn == "smith-correlated-fast":
                Vis = geometry.V_smith_correlated_fast(NoL, NoV, ag)
            elif Gn == "vtk":
                Vis = geometry.V_vtk(NoL, NoV, ag)
            else:
                raise _unknown("G", Gn)
            G = Vis * 4.0 * NoL * NoV

    return G, Vis


def eval_model(wi, wo, n, params, model):
    """f_r(wi, wo) of ``model`` with its D, G and F, in float64.

    Parameters
    ----------
    wi, wo, n : array_like, shape (..., 3)
        Light and view directions (away from the surface) and the shading normal.
    params : array_like, shape (..., MAT_STRIDE)
        Material parameters prepared by :func:`pbrviz.models.material_params`.
    model : pbrviz.BRDFModel
        The choices the kernel receives as ``-D`` defines.

    Returns
    -------
    f : ndarray (..., 3)
        f_r without the cosine.
    D, G : ndarray (...)
    F : ndarray (..., 3)

    Examples
    --------
    >>> import numpy as np, pbrviz
    >>> from pbrviz.models import material_params
    >>> m = pbrviz.model("exact")
    >>> p = material_params(m, pbrviz.Material(base_color=0.8, roughness=0.5))   # alpha = 0.25
    >>> n = np.array([0.0, 0.0, 1.0])
    >>> f, D, G, F = eval_model(n, n, n, p, m)        # light and view along the normal
    >>> bool(np.isclose(D, 1 / (np.pi * 0.25**2)))    # the GGX peak 1/(pi alpha^2)
    True
    >>> float(G), F.round(6)                          # no masking; F = F0 = 0.04 for ior 1.5
    (1.0, array([0.04, 0.04, 0.04]))
    >>> # f = (1 - F) albedo / pi + D G F / (4 NoL NoV)
    >>> bool(np.allclose(f, 0.96 * 0.8 / np.pi + D * 0.04 / 4))
    True
    """
    return eval_model_frame(wi, wo, n, params, model)[:4]


def eval_model_frame(wi, wo, n, params, model, frame=None):
    """eval_model with an optional tangent frame (brdf.cl's static eval_model_frame).

    ``frame`` is None (the isotropic model) or (t, b, at, ab, aniso): the unit
    tangent and bitangent (..., 3), the widths, and the mask of the items that
    take the anisotropic D and visibility (``-D MODEL_ANISO=1``). Returns
    (f, D, G, F, spec), spec the specular part of f (before the diffuse).
    """
    wi, wo, n, p = f64(wi), f64(wo), f64(n), f64(params)
    shape = np.broadcast_shapes(wi.shape[:-1], wo.shape[:-1], n.shape[:-1], p.shape[:-1])
    wi, wo, n = (np.broadcast_to(x, shape + (3,)) for x in (wi, wo, n))
    p = np.broadcast_to(p, shape + (p.shape[-1],))
    albedo, metallic = p[..., MAT["albedo"]], p[..., MAT["metallic"]]
    zero3 = np.zeros(shape + (3,), p.dtype)  # the working dtype (float32 under working_dtype)

    NoL, NoV = _dot(n, wi), _dot(n, wo)
    live = np.ones(shape, dtype=bool)
    hz = model.horizon
    if hz == "zero":
        live = (NoL > 0.0) & (NoV > 0.0)  # reflection only (also catches NaN)
    elif hz == "seed":
        NoL, NoV = np.maximum(NoL, 0.0), np.maximum(NoV, 0.0)
    elif hz == "vtk":
        NoL, NoV = np.clip(NoL, VTK_DOT_MIN, 1.0), np.clip(NoV, VTK_DOT_MIN, 1.0)
    elif hz == "filament":
        live = NoL > 0.0
        NoL = np.minimum(NoL, 1.0)
        NoV = np.clip(NoV, FILAMENT_MIN_NOV, 1.0)
    else:
        raise _unknown("horizon", hz)

    hs = wi + wo
    len2 = _dot(hs, hs)
    has_h = len2 > LEN2_MIN  # wi = -wo: h undefined, specular lobe 0
    with np.errstate(invalid="ignore", divide="ignore"):
        h = np.where(has_h[..., None], hs / np.sqrt(len2)[..., None], n)
    NoH = _dot(n, h)
    nxh = np.cross(n, h)
    sin2_h = _dot(nxh, nxh)
    VoH = _dot(wo, h)

    def done(f, D, G, F, spec=None):
        f = np.where(live[..., None], f, 0.0)
        spec = zero3 if spec is None else np.where(live[..., None], spec, 0.0)
        return (f, np.where(live, D, 0.0), np.where(live, G, 0.0),
                np.where(live[..., None], F, 0.0), spec)

    kind = model.kind
    if kind != "microfacet":
        shin, kd, ks = p[..., MAT["shininess"]], p[..., MAT["kd"]], p[..., MAT["ks"]]
        if kind in ("phong", "phong-normalized"):
            RoV = 2.0 * _dot(n, wi) * _dot(n, wo) - _dot(wi, wo)  # reflect(-wi, n) . wo
            lobe = phong.phong_specular(RoV, shin)
        elif kind in ("blinn-phong", "blinn-phong-normalized"):
            lobe = np.where(has_h, phong.blinn_phong_specular(NoH, shin), 0.0)
        else:
            raise _unknown("kind", kind)
        ones = np.ones(shape, p.dtype)
        if kind in ("phong", "blinn-phong"):
            f = albedo * col(kd + ks * lobe / np.maximum(NoL, COS_DIV_MIN))
        else:
            norm = phong.phong_norm(shin) if kind == "phong-normalized" else phong.blinn_phong_norm(shin)
            f = albedo * col(kd * INV_PI + ks * norm * lobe)
        return done(f, lobe, ones, zero3)

    if hz == "seed":
        NoH, VoH = np.maximum(NoH, 0.0), np.clip(VoH, 0.0, 1.0)
    if hz == "vtk":
        NoH, VoH = np.clip(NoH, VTK_DOT_MIN, 1.0), np.clip(VoH, VTK_DOT_MIN, 1.0)

    ad = p[..., MAT["alpha_d"]]
    Dn = model.D
    if Dn == "ggx":
        D = ndf.D_ggx(NoH, sin2_h, ad)
    elif Dn == "ggx-textbook":
        D = ndf.D_ggx_textbook(NoH, ad)
    elif Dn == "ggx-seed":
        D = ndf.D_ggx_seed(NoH, ad)
    elif Dn == "ggx-vtk":
        D = ndf.D_ggx_vtk(NoH, ad)
    elif Dn == "beckmann":
        D = ndf.D_beckmann(NoH, sin2_h, ad)
    else:
        raise _unknown("D", Dn)
    D = np.where(has_h, D, 0.0)

    G, Vis = model_G_vis(model, NoL, NoV, p)
    if frame is not None:  # the anisotropic D and visibility where the material has anisotropy
        t, b, at, ab, on = frame
        t, b = np.broadcast_to(f64(t), shape + (3,)), np.broadcast_to(f64(b), shape + (3,))
        on = np.broadcast_to(np.asarray(on, bool), shape)
        ToL, BoL, ToV, BoV = _dot(t, wi), _dot(b, wi), _dot(t, wo), _dot(b, wo)
        Da = aniso_.D_ggx_aniso(_dot(t, h), _dot(b, h), NoH, at, ab)
        D = np.where(on & has_h, Da, D)
        if model.G == "smith-separable":
            Vis_a = aniso_.V_smith_separable_aniso(ToL, BoL, NoL, ToV, BoV, NoV, at, ab)
        elif model.G in ("smith-correlated", "smith-correlated-fast", "vtk"):
            Vis_a = aniso_.V_smith_correlated_aniso(ToL, BoL, NoL, ToV, BoV, NoV, at, ab)
        else:
            raise _unknown("G (anisotropic)", model.G)
        Vis = np.where(on, Vis_a, Vis)
        G = np.where(on, Vis_a * 4.0 * NoL * NoV, G)

    F = model_fresnel(model, VoH, p)

    f = col(D * Vis) * F
    if model.uses_albedo_table:  # energy compensation: the row's E(mu) curve (pbrviz.brdf.multiscatter)
        step = ms_.curve_step(model)
        curve = p[..., ms_.CURVE_AT:ms_.CURVE_AT + step * ms_.N_MU]
        cE = curve[..., 0::step]
        cEo, cEi = ms_.curve_lerp(cE, NoV), ms_.curve_lerp(cE, NoL)   # 1 - E(mu)
    ms = model.multiscatter
    if ms == "kulla-conty":
        f = f + p[..., MAT["ms_kc"]] * col(cEo * cEi)
    elif ms == "scale":
        f = f * (1.0 + p[..., MAT["ms_f0"]] * col(cEo / np.maximum(1.0 - cEo, MS_E_MIN)))
    elif ms != "none":
        raise _unknown("multiscatter", ms)
    spec = f
    dn = model.diffuse
    if dn == "lambert":
        f = f + col(1.0 - metallic) * diffuse.f_lambert(albedo)
    elif dn == "seed":
        f = f + diffuse.kD_seed(F, metallic) * diffuse.f_lambert(albedo)
    elif dn == "layered":
        if step == 1:                             # the row's curve is 1 - Es (multiscatter.curve_step)
            cEs_o, cEs_i = cEo, cEi
        else:
            Bo, Bi = ms_.curve_lerp(curve[..., 1::2], NoV), ms_.curve_lerp(curve[..., 1::2], NoL)
            f0, f90, fms = p[..., MAT["ld_f0"]], p[..., MAT["ld_f90"]], p[..., MAT["ld_fms"]]
            cEs_o = 1.0 - ms_.layered_spec_albedo(model, cEo, Bo, f0, f90, fms)
            cEs_i = 1.0 - ms_.layered_spec_albedo(model, cEi, Bi, f0, f90, fms)
        w = (1.0 - metallic) * np.maximum(cEs_o, 0.0) * np.maximum(cEs_i, 0.0)  # VTK: E > 1 at mu -> 0
        f = f + albedo * col(w * p[..., MAT["ld_norm"]])
    elif dn != "none":
        raise _unknown("diffuse", dn)
    return done(f, D, G, F, spec)
