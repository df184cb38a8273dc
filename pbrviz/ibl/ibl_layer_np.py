"""Float64 NumPy twins of ``kernels/ibl_layer.cl``: the environment's light on layered
materials (anisotropy, clear coat, sheen), the Monte Carlo reference and the split sum.

The kernel file's header says what each approximation is and where it comes from; in
short:

* the reference evaluates the full layered f_r (:func:`pbrviz.brdf.layer.eval_layered`)
  for one sample of a mixture -- the base lobe's anisotropic GGX visible normals (Heitz
  2018 with the view stretched by (at, ab)), the coat's isotropic GGX visible normals, a
  cosine lobe for the diffuse and the sheen -- whose pdf is the mixture's (the one-sample
  model, Veach 1997 sec. 9.2.4), and for one environment sample, the two combined by the
  balance heuristic as :func:`pbrviz.ibl.ibl_np.ibl_reference_estimate` combines its two;
* the split sum is Filament's for its standard model: the base's specular along the
  reflection about the bent normal (``getReflectedVector``), the sheen's directional
  albedo times a prefiltered lookup at the sheen's roughness, the coat's Fresnel times a
  lookup at the coat's roughness, the layers below x (1 - F_coat).

Arguments are the kernel's, in its order (arrays of points; ``params`` and ``layer`` for
the MaterialParams and LayerParams rows of :func:`pbrviz.models.layered_params`; ``T``
each point's tangent), plus ``model`` for the compile-time choices.

Examples
--------
>>> h = sample_ggx_vndf_aniso(np.array([0.0, 0.0, 1.0]), 0.3, 0.3, np.array([0.4]), np.array([0.7]))
>>> from pbrviz.ibl.ibl_np import sample_ggx_vndf
>>> bool(np.allclose(h, sample_ggx_vndf(np.array([0.0, 0.0, 1.0]), 0.3, np.array([0.4]), np.array([0.7]))))
True
"""

from __future__ import annotations

import numpy as np

from ..brdf import compose
from ..brdf.aniso import D_ggx_aniso, G1_smith_ggx_aniso
from ..brdf.fresnel import F_schlick
from ..brdf.layer import LAYER, SHEEN_OF_MODEL, eval_layered, sheen_albedo
from ..brdf.multiscatter import ms_bilinear
from ..constants import IBL_MU_MIN, INV_PI, PI
from ..envmap_np import env_lookup
from ..material_fields import layer_unsupported
from .ibl_np import (_sample_vndf, _sampling, env_pdf, env_sample, ibl_split_sum, pdf_ggx_vndf, prefiltered_lookup,
                     sample_ggx_vndf)

__all__ = ["sample_ggx_vndf_aniso", "pdf_ggx_vndf_aniso", "layered_strategy_pdf", "ibl_reference_layered",
           "bent_reflection", "ibl_split_sum_layered"]


def _f(x):
    return np.asarray(x, dtype=np.float64)


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _normalize(a):
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


# ------------------------------------------------------------------ anisotropic visible normals

def sample_ggx_vndf_aniso(wo_local, ax, ay, u1, u2):
    """Heitz 2018 (Listing 1): a visible normal (..., 3) of the GGX of widths (ax, ay)
    along the local x and y axes, for wo_local (z up); ax = ay is
    :func:`pbrviz.ibl.ibl_np.sample_ggx_vndf`.

    Examples
    --------
    >>> u2 = (np.arange(50) * 0.618034) % 1.0
    >>> h = sample_ggx_vndf_aniso(np.array([0.0, 0.0, 1.0]), 0.8, 0.05, np.linspace(0.05, 0.95, 50), u2)
    >>> bool(np.abs(h[:, 1]).max() < 0.2 < 0.9 < np.abs(h[:, 0]).max())   # narrow along y, wide along x
    True
    """
    return _sample_vndf(wo_local, ax, ay, u1, u2)


def pdf_ggx_vndf_aniso(ToV, BoV, NoV, ToH, BoH, NoH, at, ab):
    """G1(v) D(h) / (4 NoV): the solid-angle pdf of l reflected about an anisotropic
    VNDF sample h (Heitz 2018 eq. 3 and the reflection's Jacobian 1 / (4 v.h)).

    Examples
    --------
    >>> a = 0.5   # at = ab: the isotropic pdf, 1 / (4 pi a^2) at normal incidence
    >>> bool(np.isclose(pdf_ggx_vndf_aniso(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, a, a), 1 / (4 * np.pi * a * a)))
    True
    """
    NoV = _f(NoV)
    return G1_smith_ggx_aniso(ToV, BoV, NoV, at, ab) * D_ggx_aniso(ToH, BoH, NoH, at, ab) / (4.0 * NoV)


# ------------------------------------------------------------------ the layered reference

def _layer_frame(n, t, q):
    """eval_layered's frame: t made orthogonal to n, turned by the row's rotation."""
    t0 = _normalize(t - _dot(t, n)[..., None] * n)
    tr = t0 * q[..., LAYER["rot_c"], None] + np.cross(n, t0) * q[..., LAYER["rot_s"], None]
    return tr, np.cross(n, tr)


def _base_widths(p, q, model):
    """(at, ab) of the base lobe: the row's where it is anisotropic, else alpha."""
    alpha = p[..., compose.MAT["alpha_d"]]
    if layer_unsupported(model, "anisotropy") is not None:
        return alpha, alpha
    on = q[..., LAYER["aniso"]] != 0.0
    return np.where(on, q[..., LAYER["at"]], alpha), np.where(on, q[..., LAYER["ab"]], alpha)


def _mixture(p, q, model):
    """(p_base, p_coat) of the mixture (ibl_layer.cl's layer_mixture)."""
    _, p_spec = _sampling(p, model)
    if model.sheen != "none":
        p_spec = np.where(q[..., LAYER["sheen_max"]] > 0.0, np.minimum(p_spec, 0.75), p_spec)
    pc = np.zeros(np.shape(p_spec))
    if model.clearcoat != "none":
        pc = 0.5 * np.clip(q[..., LAYER["coat"]], 0.0, 1.0)
    return (1.0 - pc) * p_spec, pc


def layered_strategy_pdf(N, V, l, tr, b, at, ab, coat_alpha, p_base, p_coat):
    """Solid-angle pdf (...) of the mixture: p_base VNDF(at, ab) + p_coat VNDF(coat_alpha)
    + (1 - p_base - p_coat) cosine, in the frame (tr, b, N).

    Examples
    --------
    >>> z, x, y = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    >>> bool(np.isclose(layered_strategy_pdf(z, z, z, x, y, 0.5, 0.5, 0.1, 0.0, 0.0), 1 / np.pi))  # cosine
    True
    >>> float(layered_strategy_pdf(z, z, -z, x, y, 0.5, 0.5, 0.1, 0.5, 0.25))   # below the surface: 0
    0.0
    """
    N, V, l, tr, b = _f(N), _f(V), _f(l), _f(tr), _f(b)
    at, ab, ca, p_base, p_coat = _f(at), _f(ab), _f(coat_alpha), _f(p_base), _f(p_coat)
    NoL, NoV = _dot(N, l), _dot(N, V)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        h = _normalize(l + V)
        NoH, VoH = _dot(N, h), _dot(V, h)
        up = (VoH > 0) & (NoH > 0)
        pb = np.where(up, pdf_ggx_vndf_aniso(_dot(tr, V), _dot(b, V), NoV, _dot(tr, h), _dot(b, h), NoH,
                                             at, ab), 0.0)
        nxh = np.cross(N, h)
        pc = np.where(up & (p_coat > 0), pdf_ggx_vndf(NoV, NoH, _dot(nxh, nxh), ca), 0.0)
        out = p_base * pb + p_coat * pc + (1.0 - p_base - p_coat) * NoL * INV_PI
    return np.where((NoL > 0) & (NoV > 0), np.nan_to_num(out, nan=0.0), 0.0)


def ibl_reference_layered(N, V, T, params, layer, env, width, height, frame, cdf_marg, cdf_cond,
                          env_sampling, u1, u2, u3, u4, u5, occ, model):
    """One sample of the mixture (u3 picks base / coat / cosine) and one of the
    environment, balance heuristic: sum vis(l) f_layered L cos / (p_mix + p_env).

    Points are rows of N, V, T (..., 3), params, layer and u1..u5 (...); ``occ`` as
    :func:`pbrviz.ibl.ibl_np.ibl_reference_estimate` takes it.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> from pbrviz.models import layered_params
    >>> m = pbrviz.model("filament")
    >>> d = prepare(Environment(map="uniform", resolution=8), m, backend="numpy", split_sum=False,
    ...             use_cache=False)   # radiance 1 everywhere
    >>> row, lay = layered_params(m, pbrviz.Material(base_color=1.0, metallic=1.0, roughness=0.5,
    ...                                              anisotropy=0.7, clearcoat=1.0))
    >>> N = V = np.array([[0.0, 0.0, 1.0]] * 256)
    >>> T = np.array([1.0, 0.0, 0.0])
    >>> u = [np.linspace(0.001, 0.999, 256), (np.arange(256) * 0.618034) % 1.0, (np.arange(256) * 0.7548777) % 1.0]
    >>> est = ibl_reference_layered(N, V, T, row, lay, d.env, 16, 8, d.frame, d.cdf_marg, d.cdf_cond,
    ...                             d.env_sampling, *u, u[1], u[0], None, m).mean(axis=0)
    >>> bool((0.85 < est).all() and (est < 1.0).all())   # coated white metal in a furnace: just under 1
    True
    """
    N, V, T, p, q = _f(N), _f(V), _f(T), _f(params), _f(layer)
    shape = np.broadcast_shapes(N.shape[:-1], V.shape[:-1], T.shape[:-1], p.shape[:-1], q.shape[:-1],
                                np.shape(u1))
    N, V, T = (np.broadcast_to(x, shape + (3,)) for x in (N, V, T))
    p = np.broadcast_to(p, shape + (p.shape[-1],))
    q = np.broadcast_to(q, shape + (q.shape[-1],))
    u1, u2, u3, u4, u5 = (np.broadcast_to(_f(u), shape) for u in (u1, u2, u3, u4, u5))
    NoV = _dot(N, V)
    tr, b = _layer_frame(N, T, q)
    at, ab = _base_widths(p, q, model)
    p_base, p_coat = _mixture(p, q, model)
    ca = q[..., LAYER["coat_alpha"]]
    wo = np.stack([_dot(V, tr), _dot(V, b), NoV], -1)
    with np.errstate(invalid="ignore", divide="ignore"):
        wo_up = np.where((NoV > 0)[..., None], wo, [0.0, 0.0, 1.0])
        hb = sample_ggx_vndf_aniso(wo_up, at, ab, u1, u2)
        hc = sample_ggx_vndf(wo_up, np.where(p_coat > 0, ca, 1.0), u1, u2)
        h = np.where((u3 < p_base)[..., None], hb, hc)
        l_spec = 2.0 * _dot(wo, h)[..., None] * h - wo
        r, phi = np.sqrt(u1), 2.0 * PI * u2
        l_cos = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(1.0 - u1, 0.0))], -1)
        ll = np.where((u3 < p_base + p_coat)[..., None], l_spec, l_cos)
        l1 = _normalize(ll[..., :1] * tr + ll[..., 1:2] * b + ll[..., 2:] * N)
    W, H = int(width), int(height)

    def term(l, denom):
        NoL = _dot(N, l)
        ok = (NoL > 0) & (denom > 0) & np.isfinite(denom) & (NoV > 0)
        if occ is not None:   # blocked by the scene: no environment along l
            ok = ok & np.asarray(occ(l), bool).reshape(ok.shape)
        f = eval_layered(l, V, N, T, p, q, model)[0]
        Le = env_lookup(env, W, H, frame, l)
        with np.errstate(invalid="ignore", divide="ignore"):
            w = np.where(ok, NoL / np.where(ok, denom, 1.0), 0.0)
        return np.where(ok[..., None], np.nan_to_num(f) * Le * w[..., None], 0.0)

    l1 = np.nan_to_num(l1)
    pe1 = env_pdf(cdf_marg, cdf_cond, W, H, frame, l1) if env_sampling else np.zeros(shape)
    out = term(l1, layered_strategy_pdf(N, V, l1, tr, b, at, ab, ca, p_base, p_coat) + pe1)
    if env_sampling:
        l2, pe2 = env_sample(cdf_marg, cdf_cond, W, H, frame, u4, u5)
        out = out + term(l2, layered_strategy_pdf(N, V, l2, tr, b, at, ab, ca, p_base, p_coat) + pe2)
    return out


# ------------------------------------------------------------------ the layered split sum

def bent_reflection(N, V, tr, b, aniso, at, ab, roughness):
    """Filament's ``getReflectedVector`` with anisotropy: the reflection of V about n bent
    toward the anisotropic normal of the direction across the longer axis (b where
    at >= ab) by |a| saturate(5 r). (..., 3).

    Examples
    --------
    >>> z, x, y = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    >>> bent_reflection(z, z, x, y, 0.0, 0.5, 0.5, 0.5).tolist()   # no anisotropy: the mirror direction
    [0.0, 0.0, 1.0]
    >>> V = np.array([0.6, 0.0, 0.8])   # bent fully toward the normal across b seen from V: V itself
    >>> bool(np.allclose(bent_reflection(z, V, x, y, 1.0, 0.6, 0.1, 0.5), V))
    True
    """
    N, V, tr, b = _f(N), _f(V), _f(tr), _f(b)
    at, ab = _f(at), _f(ab)
    d = np.where((at >= ab)[..., None], b, tr)
    an = np.cross(np.cross(d, V), d)
    k = (np.abs(_f(aniso)) * np.clip(5.0 * _f(roughness), 0.0, 1.0))[..., None]
    bn = _normalize(N + (an - N) * k)
    return 2.0 * _dot(bn, V)[..., None] * bn - V


def ibl_split_sum_layered(N, V, T, params, layer, levels, level_info, n_levels, table, table_size, irr,
                          irr_width, irr_height, sh, frame, irr_mode, ms, model):
    """Split-sum radiance (..., 3) of a layered material toward V (kernels/ibl_layer.cl,
    branch for branch): :func:`pbrviz.ibl.ibl_np.ibl_split_sum`'s base, its specular
    along the bent reflection where the material is anisotropic, under the sheen and
    the coat.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> from pbrviz.ibl.table import brdf_table
    >>> from pbrviz.models import layered_params
    >>> m = pbrviz.model("filament")
    >>> d = prepare(Environment(map="uniform", resolution=8), m, backend="numpy", prefilter_samples=16,
    ...             use_cache=False)   # radiance 1 everywhere
    >>> row, lay = layered_params(m, pbrviz.Material(base_color=1.0, metallic=1.0, roughness=0.5, clearcoat=1.0))
    >>> z = np.array([[0.0, 0.0, 1.0]])
    >>> t, irr = brdf_table(m, size=16), d.irradiance
    >>> c = ibl_split_sum_layered(z, z, np.array([[1.0, 0.0, 0.0]]), row, lay, d.levels, d.level_info,
    ...                           d.n_levels, t, 16, irr, irr.shape[1], irr.shape[0], d.sh, d.frame, 0, 0, m)
    >>> bool((0.8 < c).all() and (c < 1.0).all())   # coated white metal in a furnace: just under 1
    True
    """
    N, V, T, p, q = _f(N), _f(V), _f(T), _f(params), _f(layer)
    args = (levels, level_info, n_levels, table, table_size, irr, irr_width, irr_height, sh, frame,
            irr_mode, ms, model)
    base = ibl_split_sum(N, V, p, *args)
    shape = base.shape[:-1]
    q = np.broadcast_to(q, shape + (q.shape[-1],))
    NoV = np.clip(_dot(N, V), IBL_MU_MIN, 1.0)
    R = 2.0 * _dot(N, V)[..., None] * N - V
    if layer_unsupported(model, "anisotropy") is None and (q[..., LAYER["aniso"]] != 0.0).any():
        on = (q[..., LAYER["aniso"]] != 0.0)[..., None]
        tr, b = _layer_frame(np.broadcast_to(N, shape + (3,)), np.broadcast_to(T, shape + (3,)), q)
        r = np.sqrt(np.broadcast_to(p[..., compose.MAT["alpha_d"]], shape))
        Rb = bent_reflection(N, V, tr, b, q[..., LAYER["aniso"]], q[..., LAYER["at"]], q[..., LAYER["ab"]], r)
        p0 = np.array(np.broadcast_to(p, shape + (p.shape[-1],)))
        p0[..., compose.MAT["albedo"]] = 0.0   # the base's specular alone
        spec = ibl_split_sum(N, V, p0, *args)
        pR = prefiltered_lookup(levels, level_info, n_levels, frame, R, r)
        pB = prefiltered_lookup(levels, level_info, n_levels, frame, Rb, r)
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.where(pR > 0.0, pB / np.where(pR > 0.0, pR, 1.0), 0.0)   # a black R: no specular
        base = np.where(on, base + spec * (ratio - 1.0), base)
    sheen = np.zeros(shape + (3,))
    if model.sheen != "none":
        smax, sr = q[..., LAYER["sheen_max"]], q[..., LAYER["sheen_r"]]
        on = smax > 0.0
        E = ms_bilinear(sheen_albedo(SHEEN_OF_MODEL[model.sheen]), NoV, sr)
        lit = prefiltered_lookup(levels, level_info, n_levels, frame, R, sr)
        sheen = np.where(on[..., None], q[..., LAYER["sheen_color"]] * E[..., None] * lit, 0.0)
        base = np.where(on[..., None], base * np.maximum(1.0 - smax * E, 0.0)[..., None], base)
    if model.clearcoat != "none":
        c = q[..., LAYER["coat"]]
        on = (c > 0.0)[..., None]
        one = np.ones(shape + (3,))
        Fc = (c * F_schlick(NoV, q[..., LAYER["coat_f0"]][..., None] * one, one)[..., 0])[..., None]
        coat = Fc * prefiltered_lookup(levels, level_info, n_levels, frame, R, np.sqrt(q[..., LAYER["coat_alpha"]]))
        att = 1.0 - Fc
        tint = q[..., LAYER["coat_tint"]] if model.clearcoat == "vtk" else one
        base = np.where(on, base * att * tint, base)
        sheen = np.where(on, sheen * att, sheen)
        return base + sheen + np.where(on, coat, 0.0)
    return base + sheen
