"""Float64 NumPy twins of ``kernels/ibl.cl``: sampling, the Monte Carlo reference,
the split sum and its precomputation.

Each function takes the kernel's arguments in the kernel's order (arrays of
points where the kernel takes one; ``params`` for the MaterialParams row)
plus ``model`` where the kernel reads compile-time model choices; outputs
through pointers are returned. Random numbers are arguments (u1 ... u5), so
kernel and twin can be compared point by point.

Length: one twin per function of ``kernels/ibl.cl``, kept in one module as the kernel
file is (the twin rule pairs them by file); most lines are docstring examples.

Examples
--------
>>> import numpy as np
>>> int(pcg_hash(np.uint32(1)))
2831084092
>>> float(radical_inverse2(np.uint32(1)))
0.5
"""

from __future__ import annotations

import numpy as np

from ..brdf import compose
from ..brdf.geometry import G1_smith_ggx
from ..brdf.ndf import D_ggx
from ..constants import IBL_MU_MIN, INV_PI, PI
from ..models import phong_alpha
from ..envmap_np import env_dir_to_uv, env_lookup, env_uv_to_dir
from .table import table_lookup

__all__ = ["pcg_hash", "rand_u01", "radical_inverse2", "sample_ggx_vndf", "pdf_ggx_vndf",
           "brdf_strategy_pdf", "env_sample", "env_pdf", "ibl_reference_estimate",
           "prefilter_texel", "irradiance_texel", "sh9_irradiance", "brdf_table_lookup",
           "prefiltered_lookup", "ibl_split_sum"]


def _f(x):
    return np.asarray(x, dtype=np.float64)


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _normalize(a):
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


# ------------------------------------------------------------------ random numbers

def pcg_hash(x):
    """PCG-RXS-M-XS 32-bit hash (Jarzynski & Olano 2020), uint32 arithmetic.

    Examples
    --------
    >>> int(pcg_hash(0)), pcg_hash([1, 2]).tolist()   # fixed values: the kernels' hash, bit for bit
    (129708002, [2831084092, 2055130248])
    """
    x = np.asarray(x, dtype=np.uint32)
    with np.errstate(over="ignore"):
        state = x * np.uint32(747796405) + np.uint32(2891336453)
        word = ((state >> ((state >> np.uint32(28)) + np.uint32(4))) ^ state) * np.uint32(277803737)
    return (word >> np.uint32(22)) ^ word


def rand_u01(seed, pixel, dim):
    """Uniform in [0, 1) from (seed, pixel, dimension), 24 bits.

    Examples
    --------
    >>> u = rand_u01(1, np.arange(1000), 0)
    >>> bool(((u >= 0) & (u < 1)).all()), round(float(u.mean()), 1)   # uniform: mean about 1/2
    (True, 0.5)
    """
    seed, pixel, dim = (np.asarray(a, dtype=np.uint32) for a in (seed, pixel, dim))
    with np.errstate(over="ignore"):
        h = pcg_hash(seed ^ pcg_hash(pixel ^ pcg_hash(dim + np.uint32(2654435769))))
    return (h >> np.uint32(8)).astype(np.float64) / 16777216.0


def radical_inverse2(i):
    """Van der Corput radical inverse in base 2, 24 bits.

    Examples
    --------
    >>> radical_inverse2(np.arange(4, dtype=np.uint32)).tolist()   # bits of i mirrored: 0, .1, .01, .11
    [0.0, 0.5, 0.25, 0.75]
    """
    i = np.asarray(i, dtype=np.uint32)
    i = (i << np.uint32(16)) | (i >> np.uint32(16))
    i = ((i & np.uint32(0x00ff00ff)) << np.uint32(8)) | ((i & np.uint32(0xff00ff00)) >> np.uint32(8))
    i = ((i & np.uint32(0x0f0f0f0f)) << np.uint32(4)) | ((i & np.uint32(0xf0f0f0f0)) >> np.uint32(4))
    i = ((i & np.uint32(0x33333333)) << np.uint32(2)) | ((i & np.uint32(0xcccccccc)) >> np.uint32(2))
    i = ((i & np.uint32(0x55555555)) << np.uint32(1)) | ((i & np.uint32(0xaaaaaaaa)) >> np.uint32(1))
    return (i >> np.uint32(8)).astype(np.float64) / 16777216.0


# ------------------------------------------------------------------ frames, sampling

def _onb(n):
    """Duff et al. 2017 (ibl.cl's static onb)."""
    s = np.where(n[..., 2] >= 0.0, 1.0, -1.0)  # copysign(1, z); z = -0 is rare enough
    a = -1.0 / (s + n[..., 2])
    c = n[..., 0] * n[..., 1] * a
    t = np.stack([1.0 + s * n[..., 0] ** 2 * a, s * c, -s * n[..., 0]], -1)
    b = np.stack([c, s + n[..., 1] ** 2 * a, -n[..., 1]], -1)
    return t, b


def sample_ggx_vndf(wo_local, alpha, u1, u2):
    """Heitz 2018: a visible GGX normal (..., 3) for wo_local (z up), isotropic alpha.

    Examples
    --------
    >>> h = sample_ggx_vndf(np.array([0.0, 0.0, 1.0]), 0.5, np.array([0.3, 0.7]), np.array([0.2, 0.9]))
    >>> np.linalg.norm(h, axis=-1).round(12).tolist(), bool((h[:, 2] > 0).all())   # unit, upper hemisphere
    ([1.0, 1.0], True)
    """
    return _sample_vndf(wo_local, alpha, alpha, u1, u2)


def _sample_vndf(wo_local, ax, ay, u1, u2):
    """Heitz 2018's visible-normal sample for widths (ax, ay): the isotropic sampler above
    and the anisotropic one of the layered reference (ibl_layer_np) are this with ax = ay
    and with their own two widths."""
    wo = _f(wo_local)
    shape = np.broadcast_shapes(wo.shape[:-1], np.shape(ax), np.shape(ay), np.shape(u1), np.shape(u2))
    wo = np.broadcast_to(wo, shape + (3,))
    ax, ay, u1, u2 = (np.broadcast_to(_f(x), shape) for x in (ax, ay, u1, u2))
    vh = _normalize(np.stack([ax * wo[..., 0], ay * wo[..., 1], wo[..., 2]], -1))
    lensq = vh[..., 0] ** 2 + vh[..., 1] ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        inv = 1.0 / np.sqrt(lensq)
        t1 = np.where((lensq > 0)[..., None],
                      np.stack([-vh[..., 1] * inv, vh[..., 0] * inv, np.zeros(shape)], -1),
                      np.array([1.0, 0.0, 0.0]))
    t2 = np.cross(vh, t1)
    r = np.sqrt(u1)
    phi = 2.0 * PI * u2
    p1, p2 = r * np.cos(phi), r * np.sin(phi)
    s = 0.5 * (1.0 + vh[..., 2])
    p2 = (1.0 - s) * np.sqrt(np.maximum(1.0 - p1 * p1, 0.0)) + s * p2
    nh = (p1[..., None] * t1 + p2[..., None] * t2
          + np.sqrt(np.maximum(1.0 - p1 * p1 - p2 * p2, 0.0))[..., None] * vh)
    return _normalize(np.stack([ax * nh[..., 0], ay * nh[..., 1], np.maximum(nh[..., 2], 0.0)], -1))


def pdf_ggx_vndf(NoV, NoH, sin2_h, alpha):
    """G1(v) D(h) / (4 NoV): the solid-angle pdf of l reflected about a VNDF sample.

    Examples
    --------
    >>> a = 0.5   # normal incidence, h = n: G1 = 1, D = 1 / (pi a^2), so 1 / (4 pi a^2)
    >>> bool(np.isclose(pdf_ggx_vndf(1.0, 1.0, 0.0, a), 1 / (4 * np.pi * a * a)))
    True
    """
    NoV = _f(NoV)
    return G1_smith_ggx(NoV, alpha) * D_ggx(NoH, sin2_h, alpha) / (4.0 * NoV)


def _sampling(params, model):
    p = _f(params)
    M = compose.MAT
    if model.kind != "microfacet":
        alpha = np.asarray(phong_alpha(p[..., M["shininess"]]), dtype=np.float64)
        p_spec = np.full(np.shape(alpha), 0.5)
    else:
        alpha = p[..., M["alpha_d"]]
        p_spec = (np.ones(np.shape(alpha)) if model.diffuse == "none"
                  else 1.0 - 0.5 * (1.0 - p[..., M["metallic"]]))
    return alpha, p_spec


def brdf_strategy_pdf(N, V, l, alpha, p_spec):
    """Solid-angle pdf of the BRDF strategy: p_spec VNDF + (1 - p_spec) cosine.

    Examples
    --------
    >>> z = [0.0, 0.0, 1.0]
    >>> bool(np.isclose(brdf_strategy_pdf(z, z, z, 0.5, 0.0), 1 / np.pi))   # p_spec 0: cosine, cos / pi
    True
    >>> float(brdf_strategy_pdf(z, z, [0.0, 0.0, -1.0], 0.5, 0.5))   # below the surface: 0
    0.0
    """
    N, V, l, alpha, p_spec = _f(N), _f(V), _f(l), _f(alpha), _f(p_spec)
    NoL, NoV = _dot(N, l), _dot(N, V)
    with np.errstate(invalid="ignore", divide="ignore"):
        h = _normalize(l + V)
        NoH, VoH = _dot(N, h), _dot(V, h)
        nxh = np.cross(N, h)
        spec = np.where((VoH > 0) & (NoH > 0), pdf_ggx_vndf(NoV, NoH, _dot(nxh, nxh), alpha), 0.0)
        out = p_spec * spec + (1.0 - p_spec) * NoL * INV_PI
    return np.where((NoL > 0) & (NoV > 0), np.nan_to_num(out, nan=0.0), 0.0)


# ------------------------------------------------------------------ environment sampling

def _cdf_find(cdf, n, u):
    """First i in [0, n) with cdf[i + 1] > u, for each row of cdf (..., n + 1) and u (...)."""
    cdf = np.asarray(cdf)
    idx = np.sum(cdf[..., 1:] <= u[..., None], axis=-1)
    return np.minimum(idx, n - 1)


def env_sample(cdf_marg, cdf_cond, width, height, frame, u1, u2):
    """A direction (..., 3) from the luminance x sin(theta) CDF and its solid-angle pdf (...).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> d = prepare(Environment(map="uniform", resolution=8), pbrviz.model("exact"), backend="numpy",
    ...             prefilter_samples=16, use_cache=False)   # radiance 1 everywhere
    >>> H, W = d.env.shape[:2]
    >>> l, pdf = env_sample(d.cdf_marg, d.cdf_cond, W, H, d.frame, np.array([0.3]), np.array([0.6]))
    >>> np.linalg.norm(l, axis=-1).round(12).tolist(), bool(0.8 < pdf[0] * 4 * np.pi < 1.2)
    ([1.0], True)

    A uniform map: about 1 / (4 pi), piecewise constant over the 8 rows.
    """
    W, H = int(width), int(height)
    cm = _f(cdf_marg).reshape(H + 1)
    cc = _f(cdf_cond).reshape(H, W + 1)
    u1, u2 = _f(u1), _f(u2)
    row = _cdf_find(cm, H, u1)
    pr = cm[row + 1] - cm[row]
    crow = cc[row]
    col = _cdf_find(crow, W, u2)
    c0 = np.take_along_axis(crow, col[..., None], -1)[..., 0]
    c1 = np.take_along_axis(crow, col[..., None] + 1, -1)[..., 0]
    pc = c1 - c0
    with np.errstate(invalid="ignore", divide="ignore"):
        fv = np.clip((u1 - cm[row]) / pr, 0.0, 1.0)
        fu = np.clip((u2 - c0) / pc, 0.0, 1.0)
    v = (row + fv) / H
    u = (col + fu) / W
    st = np.maximum(np.sin(PI * v), 1e-7)
    pdf = pr * pc * (W * H) / (2.0 * PI * PI * st)
    return env_uv_to_dir(u, v, frame), pdf


def env_pdf(cdf_marg, cdf_cond, width, height, frame, l):
    """The solid-angle pdf with which :func:`env_sample` draws directions l (..., 3).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> d = prepare(Environment(map="uniform", resolution=8), pbrviz.model("exact"), backend="numpy",
    ...             prefilter_samples=16, use_cache=False)   # radiance 1 everywhere
    >>> H, W = d.env.shape[:2]
    >>> l, pdf = env_sample(d.cdf_marg, d.cdf_cond, W, H, d.frame, np.array([0.3]), np.array([0.6]))
    >>> bool(np.isclose(env_pdf(d.cdf_marg, d.cdf_cond, W, H, d.frame, l), pdf).all())   # env_sample's pdf
    True
    """
    W, H = int(width), int(height)
    cm = _f(cdf_marg).reshape(H + 1)
    cc = _f(cdf_cond).reshape(H, W + 1)
    u, v = env_dir_to_uv(l, frame)
    row = np.minimum((v * H).astype(np.int64), H - 1)
    col = np.minimum((u * W).astype(np.int64), W - 1)
    pr = cm[row + 1] - cm[row]
    pc = cc[row, col + 1] - cc[row, col]
    st = np.maximum(np.sin(PI * v), 1e-7)
    return pr * pc * (W * H) / (2.0 * PI * PI * st)


# ------------------------------------------------------------------ the Monte Carlo reference

def ibl_reference_estimate(N, V, params, env, width, height, frame, cdf_marg, cdf_cond,
                           env_sampling, u1, u2, u3, u4, u5, occ, model):
    """One BRDF and one environment sample, balance heuristic (Veach & Guibas 1995):
    sum vis(l) f L cos / (p_b + p_e).

    Points are rows of N, V (..., 3), params (..., MAT_STRIDE) and u1..u5 (...).
    ``occ``: None (nothing blocks a sample) or a function of the sample directions
    (..., 3) giving (...) bool, True where the environment is seen (the kernel's
    ``Occluders``: rays from P + offset N through the scene).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> d = prepare(Environment(map="uniform", resolution=8), pbrviz.model("exact"), backend="numpy",
    ...             prefilter_samples=16, use_cache=False)   # radiance 1 everywhere
    >>> H, W = d.env.shape[:2]
    >>> from pbrviz.models import Material, material_params
    >>> m = pbrviz.model("exact")
    >>> p = material_params(m, Material(base_color=1.0, metallic=1.0, roughness=0.5))[None]
    >>> N = V = np.array([[0.0, 0.0, 1.0]])
    >>> u = [np.array([x]) for x in (0.1, 0.2, 0.3, 0.4, 0.5)]
    >>> est = ibl_reference_estimate(N, V, p, d.env, W, H, d.frame, d.cdf_marg, d.cdf_cond, d.env_sampling,
    ...                              *u, None, m)
    >>> est.shape, bool((0.8 < est).all() and (est < 1.0).all())   # white furnace: one sample, near 1
    ((1, 3), True)
    """
    N, V, p = _f(N), _f(V), _f(params)
    shape = np.broadcast_shapes(N.shape[:-1], V.shape[:-1], p.shape[:-1], np.shape(u1))
    N, V = np.broadcast_to(N, shape + (3,)), np.broadcast_to(V, shape + (3,))
    p = np.broadcast_to(p, shape + (p.shape[-1],))
    u1, u2, u3, u4, u5 = (np.broadcast_to(_f(u), shape) for u in (u1, u2, u3, u4, u5))
    NoV = _dot(N, V)
    alpha, p_spec = _sampling(p, model)
    t, b = _onb(N)
    wo = np.stack([_dot(V, t), _dot(V, b), NoV], -1)
    with np.errstate(invalid="ignore", divide="ignore"):
        h = sample_ggx_vndf(np.where((NoV > 0)[..., None], wo, [0.0, 0.0, 1.0]), alpha, u1, u2)
        l_spec = 2.0 * _dot(wo, h)[..., None] * h - wo
        r, phi = np.sqrt(u1), 2.0 * PI * u2
        l_cos = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(1.0 - u1, 0.0))], -1)
        ll = np.where((u3 < p_spec)[..., None], l_spec, l_cos)
        l1 = _normalize(ll[..., :1] * t + ll[..., 1:2] * b + ll[..., 2:] * N)
    W, H = int(width), int(height)

    def term(l, pb, pe):
        NoL = _dot(N, l)
        denom = pb + pe
        ok = (NoL > 0) & (denom > 0) & np.isfinite(denom) & (NoV > 0)
        if occ is not None:   # blocked by the scene: no environment along l
            ok = ok & np.asarray(occ(l), bool).reshape(ok.shape)
        f, _, _, _ = compose.eval_model(l, V, N, p, model)
        Le = env_lookup(env, W, H, frame, l)
        with np.errstate(invalid="ignore", divide="ignore"):
            w = np.where(ok, NoL / np.where(ok, denom, 1.0), 0.0)
        return np.where(ok[..., None], f * Le * w[..., None], 0.0)

    pb1 = brdf_strategy_pdf(N, V, l1, alpha, p_spec)
    pe1 = env_pdf(cdf_marg, cdf_cond, W, H, frame, l1) if env_sampling else np.zeros(shape)
    out = term(np.nan_to_num(l1), pb1, pe1)
    if env_sampling:
        l2, pe2 = env_sample(cdf_marg, cdf_cond, W, H, frame, u4, u5)
        out = out + term(l2, brdf_strategy_pdf(N, V, l2, alpha, p_spec), pe2)
    return out


# ------------------------------------------------------------------ precomputation

def _mip(mips, mip_info, k):
    off, w, h = (int(x) for x in np.asarray(mip_info).reshape(-1, 3)[k])
    return _f(mips).reshape(-1, 3)[off:off + w * h], w, h


def prefilter_texel(mips, mip_info, n_mips, frame, R, alpha, n_samples):
    """GGX-prefiltered radiance toward R (..., 3) with n = v = R, mip level per sample.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> d = prepare(Environment(map="uniform", resolution=8), pbrviz.model("exact"), backend="numpy",
    ...             prefilter_samples=16, use_cache=False)   # radiance 1 everywhere
    >>> H, W = d.env.shape[:2]
    >>> from pbrviz.ibl.precompute import mip_chain, pack_levels
    >>> chain = mip_chain(d.env)
    >>> mips, info = pack_levels(chain)
    >>> prefilter_texel(mips, info, len(chain), d.frame, np.array([[0.0, 0.0, 1.0]]), 0.25, 16).round(12).tolist()
    [[1.0, 1.0, 1.0]]

    A normalised filter of a constant map is the constant.
    """
    R = _f(R)
    alpha = float(alpha)
    n = int(n_samples)
    info = np.asarray(mip_info).reshape(-1, 3)
    t, b = _onb(R)
    i = np.arange(n)
    u1 = (i + 0.5) / n
    u2 = radical_inverse2(i.astype(np.uint32))
    a2 = alpha * alpha
    c2 = (1.0 - u1) / (1.0 + (a2 - 1.0) * u1)
    ch, sh = np.sqrt(c2), np.sqrt(np.maximum(1.0 - c2, 0.0))
    phi = 2.0 * PI * u2
    h = ((sh * np.cos(phi))[:, None, None] * t + (sh * np.sin(phi))[:, None, None] * b
         + ch[:, None, None] * R) if R.ndim > 1 else \
        ((sh * np.cos(phi))[:, None] * t + (sh * np.sin(phi))[:, None] * b + ch[:, None] * R)
    VoH = _dot(R, h)
    l = 2.0 * VoH[..., None] * h - R
    NoL = _dot(R, l)
    D = D_ggx(ch, sh * sh, alpha)
    omega_s = 4.0 / (np.maximum(D, 1e-30) * n)
    omega_p = 4.0 * PI / (info[0, 1] * info[0, 2])
    lod = np.clip(0.5 * np.log2(omega_s / omega_p) + 1.0, 0.0, n_mips - 1)
    k0 = np.floor(lod).astype(int)
    k1 = np.minimum(k0 + 1, n_mips - 1)
    fk = lod - k0
    col = np.zeros(l.shape)
    for k in range(int(n_mips)):
        m, w, hh = _mip(mips, mip_info, k)
        sel0, sel1 = k0 == k, k1 == k
        # a sample's level depends on its D alone (axis 0): read each level only for the
        # samples that weigh it -- the others added c x 0 = 0 (a finite map), so the sums
        # are the same bits at a fraction of the reads (the NumPy prefilter of "sky": 5x fewer)
        at = np.flatnonzero(sel0 | sel1)
        if not at.size:
            continue
        c = env_lookup(m, w, hh, frame, l[at])
        wgt = (np.where(sel0, 1.0 - fk, 0.0) + np.where(sel1, fk, 0.0))[at]
        col[at] += c * (wgt[:, None] if l.ndim == 2 else wgt.reshape(wgt.shape + (1,) * (l.ndim - wgt.ndim)))
    wgt = np.where(NoL > 0, NoL, 0.0)
    num = np.sum(col * wgt[..., None], axis=0)
    return num / np.maximum(np.sum(wgt, axis=0), 1e-30)[..., None]


def irradiance_texel(env, width, height, frame, n):
    """E(n) (..., 3) = sum over texels of L max(0, n.l) dOmega (direct convolution).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> d = prepare(Environment(map="uniform", resolution=8), pbrviz.model("exact"), backend="numpy",
    ...             prefilter_samples=16, use_cache=False)   # radiance 1 everywhere
    >>> H, W = d.env.shape[:2]
    >>> E = irradiance_texel(d.env, W, H, d.frame, np.array([[0.0, 1.0, 0.0]]))
    >>> bool(abs(E[0, 0] - np.pi) < 0.1)   # L = 1: E = pi (up to the 8-row quadrature)
    True
    """
    W, H = int(width), int(height)
    L = _f(env).reshape(H, W, 3)
    v = (np.arange(H) + 0.5) / H
    u = (np.arange(W) + 0.5) / W
    uu, vv = np.meshgrid(u, v)
    dirs = env_uv_to_dir(uu, vv, frame).reshape(-1, 3)
    t = np.arange(H + 1) * PI / H
    dA = np.repeat((2.0 * PI / W) * (np.cos(t[:-1]) - np.cos(t[1:])), W)
    n = _f(n)
    cos = np.maximum(n.reshape(-1, 3) @ dirs.T, 0.0)
    return (cos @ (L.reshape(-1, 3) * dA[:, None])).reshape(n.shape)


_SH_A = np.array([PI] + [2.0 * PI / 3.0] * 3 + [PI / 4.0] * 5)


def sh9_basis(d):
    """The 9 real SH functions (..., 9) at unit vectors d (..., 3) (ibl.cl's order)."""
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    return np.stack([np.full_like(x, 0.282094792), 0.488602512 * y, 0.488602512 * z,
                     0.488602512 * x, 1.092548431 * x * y, 1.092548431 * y * z,
                     0.315391565 * (3.0 * z * z - 1.0), 1.092548431 * x * z,
                     0.546274215 * (x * x - y * y)], -1)


def sh9_irradiance(n, sh, frame):
    """Irradiance (..., 3) from 9 SH coefficients (9 RGB triples) over the map's local axes.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> d = prepare(Environment(map="uniform", resolution=8), pbrviz.model("exact"), backend="numpy",
    ...             prefilter_samples=16, use_cache=False)   # radiance 1 everywhere
    >>> H, W = d.env.shape[:2]
    >>> E = sh9_irradiance(np.array([[0.0, 1.0, 0.0]]), d.sh, d.frame)
    >>> bool(abs(E[0, 0] - np.pi) < 0.1)   # L = 1: E = pi
    True
    """
    n, frame = _f(n), _f(frame)
    d = n @ frame[:9].reshape(3, 3).T
    e = (sh9_basis(d) * _SH_A) @ _f(sh).reshape(9, 3)
    return np.maximum(e, 0.0)


# ------------------------------------------------------------------ the split sum

def brdf_table_lookup(table, size, mu, roughness):
    """Bilinear (A, B) (..., 2) of the BRDF table at (mu, roughness): the layout of
    :func:`pbrviz.ibl.table.table_lookup` (one rule, used here).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.ibl.table import brdf_table
    >>> t = brdf_table(pbrviz.model("exact"), size=16)
    >>> ab = brdf_table_lookup(t, 16, np.array([1.0]), np.array([0.0]))
    >>> round(float(ab.sum()), 6)   # a mirror seen head-on loses nothing: A + B = 1
    1.0
    """
    n = int(size)
    return table_lookup(_f(table).reshape(n, n, 2), mu, roughness)


def prefiltered_lookup(levels, level_info, n_levels, frame, R, roughness):
    """Prefiltered radiance (..., 3) toward R at roughness r: the two nearest levels
    (r_k = k / (n - 1)) mixed by alpha = r^2, the lobe's width.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> d = prepare(Environment(map="uniform", resolution=8), pbrviz.model("exact"), backend="numpy",
    ...             prefilter_samples=16, use_cache=False)   # radiance 1 everywhere
    >>> H, W = d.env.shape[:2]
    >>> R = np.array([[0.0, 0.0, 1.0]])
    >>> prefiltered_lookup(d.levels, d.level_info, d.n_levels, d.frame, R, np.array([0.5])).round(6).tolist()
    [[1.0, 1.0, 1.0]]

    Every level of a constant map is the constant, so any mix of two is too.
    """
    n = int(n_levels)
    rr = np.clip(_f(roughness), 0.0, 1.0)
    lod = rr * (n - 1)
    k0 = np.minimum(lod.astype(int), n - 1)
    k1 = np.minimum(k0 + 1, n - 1)
    r0, r1 = k0 / (n - 1), k1 / (n - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        fk = np.where(k1 > k0, (rr * rr - r0 * r0) / (r1 * r1 - r0 * r0), 0.0)[..., None]
    out = np.zeros(np.shape(R))
    for k in range(n):
        s0, s1 = k0 == k, k1 == k
        if not (np.any(s0) or np.any(s1)):
            continue
        m, w, h = _mip(levels, level_info, k)
        c = env_lookup(m, w, h, frame, R)
        out = out + c * (np.where(s0[..., None], 1.0 - fk, 0.0) + np.where(s1[..., None], fk, 0.0))
    return out


def ibl_split_sum(N, V, params, levels, level_info, n_levels, table, table_size, irr, irr_width,
                  irr_height, sh, frame, irr_mode, ms, model):
    """Split-sum radiance (..., 3) toward V (kernels/ibl.cl ibl_split_sum, branch for branch).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> d = prepare(Environment(map="uniform", resolution=8), pbrviz.model("exact"), backend="numpy",
    ...             prefilter_samples=16, use_cache=False)   # radiance 1 everywhere
    >>> H, W = d.env.shape[:2]
    >>> from pbrviz.models import Material, material_params
    >>> m = pbrviz.model("exact")
    >>> p = material_params(m, Material(base_color=1.0, metallic=1.0, roughness=0.5))[None]
    >>> N = V = np.array([[0.0, 0.0, 1.0]])
    >>> from pbrviz.ibl.table import brdf_table
    >>> t = brdf_table(m, size=16)
    >>> irr = d.irradiance
    >>> c = ibl_split_sum(N, V, p, d.levels, d.level_info, d.n_levels, t, 16, irr, irr.shape[1], irr.shape[0],
    ...                   d.sh, d.frame, 0, 0, m)
    >>> bool((0.8 < c).all() and (c < 1.0).all())   # white metal in a furnace: just under 1 (single scattering)
    True
    """
    N, V, p = _f(N), _f(V), _f(params)
    M = compose.MAT
    NoV = np.clip(_dot(N, V), IBL_MU_MIN, 1.0)
    r = np.sqrt(p[..., M["alpha_d"]])
    R = 2.0 * _dot(N, V)[..., None] * N - V
    ab = brdf_table_lookup(table, table_size, NoV, r)
    f0, f90 = p[..., M["f0"]], p[..., M["f90"]]
    if model.F != "schlick":
        f0 = compose.model_fresnel(model, np.ones(np.shape(NoV)), p)
        f90 = np.ones_like(f0)
    fss = f0 * ab[..., :1] + f90 * ab[..., 1:]
    metal = p[..., M["metallic"]][..., None]
    if ms:
        ess = (ab[..., 0] + ab[..., 1])[..., None]
        favg = f0 + (1.0 - f0) / 21.0
        fms = fss * favg / (1.0 - (1.0 - ess) * favg)
        spec_w = fss + fms * (1.0 - ess)
        diff_w = (1.0 - spec_w) * (1.0 - metal)
    elif model.diffuse == "seed":
        fr = f0 + (np.maximum(1.0 - r[..., None], f0) - f0) * ((1.0 - NoV) ** 5)[..., None]
        spec_w = fss
        diff_w = (1.0 - fr) * (1.0 - metal)
    else:
        spec_w = fss
        diff_w = np.broadcast_to(1.0 - metal, fss.shape)
    if model.diffuse == "none":
        diff_w = np.zeros_like(fss)
    spec = prefiltered_lookup(levels, level_info, n_levels, frame, R, r) * spec_w
    E = sh9_irradiance(N, sh, frame) if irr_mode else env_lookup(irr, irr_width, irr_height, frame, N)
    return spec + diff_w * p[..., M["albedo"]] * INV_PI * E
