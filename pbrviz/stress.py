"""Numerical stability sweep: every kernel against its float64 twin, on purpose at the edges.

:func:`run_stress` evaluates every BRDF term function (D, G / V / Lambda, F,
diffuse, Phong lobes, light falloff) and the composite f_r of every model
preset three times on **identical float32-rounded inputs**:

* ``opencl``  -- the float32 kernel on the OpenCL device
  (:func:`pbrviz.cl.program.call_function`, :func:`pbrviz.eval_terms`);
* ``numpy32`` -- the very same NumPy twin run in float32
  (:func:`pbrviz.brdf._util.working_dtype`; every twin converts its inputs
  through one helper, so one switch changes the precision of all of them);
* ``numpy64`` -- the twin in float64: the reference.

Inputs come from named *regimes* (seeded random samples plus adversarial lists):
roughness from 0 through values whose alpha² underflows float32, cosines from 1
down to 1e-7, exactly 0 and slightly negative, half vectors next to the normal
(sin² θ_h ~ 1e-14..1e-6), wi = −wo, unnormalised and zero vectors, conductor
eta/k extremes and point lights close to the surface with huge intensities.

Error measures per (function, backend, regime): max and 99th-percentile
relative error where the reference is above 1e-30 (absolute error below that),
error in float32 ulps of the reference, and counts of NaN, Inf and negative
results. Inputs are *valid* inside the documented domain of the public API
(unit directions, roughness in [0, 1], finite parameters in the Material
ranges); the *accuracy domain* is the narrower roughness >= 0.01
(alpha >= 1e-4) and cosines >= 1e-4.

Conditioning (when is an error the formula's fault?)
----------------------------------------------------
For f with natural inputs x_j (angles, cosines, roughness, ...; for D the
half-vector angle θ_h, not cos θ_h) the relative condition numbers
κ_j = |x_j ∂f/∂x_j / f| are estimated in float64 by central differences
(relative step 1e-6). A float32 evaluation that is backward stable has an error
of about ``(Σκ_j + C_OPS) · 2^-24`` relative (input rounding plus a few
operations; C_OPS = 8), plus ``C_OPS · FLT_MIN`` absolute where results leave
float32's normal range. A (function, backend, regime) is flagged **unstable**
when the observed error exceeds that bound by more than FLAG_FACTOR = 10 at
some valid input: the error comes from how the formula is written, not from the
problem. The textbook GGX denominator cos²(α²−1)+1 is the classic case.
Approximations (Hammon's fast V, Schlick's Fresnel) are measured separately
against the exact formula in float64: that error is a modelling choice, not
rounding.

Examples
--------
>>> from pbrviz.stress import run_stress                      # doctest: +SKIP
>>> rep = run_stress(quick=True)                               # doctest: +SKIP
>>> print(rep.table())                                         # doctest: +SKIP
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from . import constants
from .brdf import compose, diffuse, fresnel, geometry, ndf, phong
from .brdf._util import working_dtype
from .models import MODELS, Material, material_params, model as get_model
from .render import shade_np

__all__ = ["run_stress", "StressReport", "write_heatmaps", "U32", "C_OPS", "FLAG_FACTOR",
           "TERM_FUNCTIONS", "BACKENDS"]

#: float32 unit roundoff
U32 = 2.0 ** -24
#: operations allowance in the explained error (Σκ + C_OPS)·2^-24
C_OPS = 8.0
#: observed / explained above this: the formulation is flagged unstable
FLAG_FACTOR = 10.0
FACTOR_EXPLAINED = FLAG_FACTOR
#: references at or below this are compared by absolute error
TINY_REF = 1e-30
#: the two float32 evaluations compared with the float64 reference
BACKENDS = ("opencl", "numpy32")

_F32 = np.finfo(np.float32)
_DELTA = 1e-6  # relative step of the central differences

# roughness from 0 through alpha^2 underflowing float32 (r < 3.3e-10) up to 1
R_SWEEP = (0.0, 1e-12, 1e-10, 3e-10, 1e-9, 1e-7, 1e-5, 1e-3, 3e-3, 0.01, 0.02, 0.045, 0.05,
           0.1, 0.2, 0.3, 0.5, 0.7, 1.0)
# cosines from 1 down to 1e-7, exactly 0 and slightly negative
COS_GRAZING = (1.0, 0.5, 0.1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 0.0, -1e-7, -1e-4, -1e-2)
R_DOMAIN_MIN = 0.01   # alpha >= 1e-4
COS_DOMAIN_MIN = 1e-4


# --------------------------------------------------------------------------- inputs

@dataclass
class Case:
    """One regime's inputs: natural variables (float64) and per-sample masks."""

    regime: str
    nat: dict
    valid: np.ndarray
    domain: np.ndarray


def _logu(rng, lo, hi, n):
    return np.exp(rng.uniform(np.log(lo), np.log(hi), n))


def _cos_mix(rng, n, lo=COS_DOMAIN_MIN):
    """Cosines in [lo, 1]: half log-uniform, half uniform."""
    h = n // 2
    return np.concatenate([_logu(rng, lo, 1.0, h), rng.uniform(lo, 1.0, n - h)])


def _tile(lst, n):
    a = np.asarray(lst, dtype=np.float64)
    return np.resize(a, n)


def _mask(n, v=True):
    return np.full(n, v, dtype=bool)


def _cases_ndf(rng, n):
    out = []
    # random: cos log/uniform, plus a share of sin2 log-uniform down to 1e-8
    r = rng.uniform(R_DOMAIN_MIN, 1.0, n)
    h = n // 2
    th = np.concatenate([np.arccos(_cos_mix(rng, h)), np.arcsin(np.sqrt(_logu(rng, 1e-8, 1.0, n - h)))])
    out.append(Case("random", dict(theta=th, r=r), _mask(n), _mask(n)))
    # near the peak: sin2_h ~ 1e-14..1e-6 (cos_h rounds to 1 in float32) and exactly 0
    s2 = _logu(rng, 1e-14, 1e-6, n)
    s2[: n // 20] = 0.0
    r = np.concatenate([_tile((0.01, 0.02, 0.03, 0.045, 0.05, 0.07, 0.1), n // 2),
                        _logu(rng, R_DOMAIN_MIN, 1.0, n - n // 2)])
    out.append(Case("near_peak", dict(theta=np.arcsin(np.sqrt(s2)), r=r), _mask(n), _mask(n)))
    # roughness sweep, 0 and alpha^2-underflowing values included
    r = _tile(R_SWEEP, n)
    th = np.where(rng.random(n) < 0.5, np.arcsin(np.sqrt(_logu(rng, 1e-14, 1.0, n))),
                  np.arccos(_cos_mix(rng, n)))
    out.append(Case("roughness", dict(theta=th, r=r), _mask(n), r >= R_DOMAIN_MIN))
    # grazing: cos_h from 1 to 1e-7, 0 and negative
    c = _tile(COS_GRAZING, n)
    out.append(Case("grazing", dict(theta=np.arccos(c), r=rng.uniform(R_DOMAIN_MIN, 1.0, n)),
                    _mask(n), c >= COS_DOMAIN_MIN))
    return out


def _cases_g1(rng, n):
    out = [Case("random", dict(cos=_cos_mix(rng, n), r=rng.uniform(R_DOMAIN_MIN, 1.0, n)),
                _mask(n), _mask(n))]
    r = _tile(R_SWEEP, n)
    out.append(Case("roughness", dict(cos=_cos_mix(rng, n), r=r), _mask(n), r >= R_DOMAIN_MIN))
    c = _tile(COS_GRAZING, n)
    out.append(Case("grazing", dict(cos=c, r=rng.uniform(R_DOMAIN_MIN, 1.0, n)), _mask(n),
                    c >= COS_DOMAIN_MIN))
    return out


def _cases_g2(rng, n):
    out = [Case("random", dict(NoL=_cos_mix(rng, n), NoV=rng.permutation(_cos_mix(rng, n)),
                               r=rng.uniform(R_DOMAIN_MIN, 1.0, n)), _mask(n), _mask(n))]
    r = _tile(R_SWEEP, n)
    out.append(Case("roughness", dict(NoL=_cos_mix(rng, n), NoV=_cos_mix(rng, n), r=r), _mask(n),
                    r >= R_DOMAIN_MIN))
    g = np.asarray(COS_GRAZING)
    l, v = np.meshgrid(g, g, indexing="ij")
    l, v = _tile(l.ravel(), n), _tile(v.ravel(), n)
    out.append(Case("grazing", dict(NoL=l, NoV=v, r=rng.uniform(R_DOMAIN_MIN, 1.0, n)), _mask(n),
                    (l >= COS_DOMAIN_MIN) & (v >= COS_DOMAIN_MIN)))
    return out


def _cases_k(rng, n):
    r = _tile(R_SWEEP, n)
    return [Case("random", dict(r=rng.uniform(R_DOMAIN_MIN, 1.0, n)), _mask(n), _mask(n)),
            Case("roughness", dict(r=r), _mask(n), r >= R_DOMAIN_MIN)]


def _cases_schlick(rng, n):
    f0 = rng.random((n, 3))
    f90 = np.where(rng.random((n, 1)) < 0.5, 1.0, f0 + (1.0 - f0) * rng.random((n, 3)))  # f90 >= f0
    c = _tile(COS_GRAZING, n)
    lo = rng.random((n, 3))
    return [Case("random", dict(cos=_cos_mix(rng, n), f0=f0, f90=f90), _mask(n), _mask(n)),
            Case("grazing", dict(cos=c, f0=rng.random((n, 3)), f90=np.ones((n, 3))), _mask(n),
                 c >= COS_DOMAIN_MIN),
            # f90 below f0 (a dark edge tint): valid, outside the accuracy domain (f0 + (f90 - f0) m^5 cancels)
            Case("f90_below_f0", dict(cos=_cos_mix(rng, n, 1e-7), f0=lo + (1 - lo) * rng.random((n, 3)), f90=lo),
                 _mask(n), _mask(n, False))]


def _cases_dielectric(rng, n):
    c = _tile(COS_GRAZING, n)
    out = [Case("random", dict(cos=_cos_mix(rng, n), eta=rng.uniform(1.0001, 4.0, n)), _mask(n), _mask(n)),
           Case("grazing", dict(cos=c, eta=rng.uniform(1.0001, 4.0, n)), _mask(n), c >= COS_DOMAIN_MIN)]
    # eta from 1.0001 to 10 (the Material range ends at 4), from both sides (cos < 0: inside)
    eta = _logu(rng, 1.0001, 10.0, n)
    cs = np.concatenate([_cos_mix(rng, n // 2), -_cos_mix(rng, n - n // 2)])
    out.append(Case("ior_extreme", dict(cos=cs, eta=eta), eta <= 4.0, (eta <= 4.0) & (np.abs(cs) >= COS_DOMAIN_MIN)))
    return out


def _cases_conductor(rng, n):
    c = _tile(COS_GRAZING, n)
    out = [Case("random", dict(cos=_cos_mix(rng, n), eta=rng.uniform(0.1, 3.0, (n, 3)),
                               k=rng.uniform(1.0, 8.0, (n, 3))), _mask(n), _mask(n)),
           Case("grazing", dict(cos=c, eta=rng.uniform(0.1, 3.0, (n, 3)), k=rng.uniform(1.0, 8.0, (n, 3))),
                _mask(n), c >= COS_DOMAIN_MIN)]
    eta = _logu(rng, 0.01, 10.0, (n, 3))
    k = rng.uniform(0.0, 20.0, (n, 3))
    k[rng.random((n, 3)) < 0.25] = 0.0
    cs = np.concatenate([_cos_mix(rng, n // 2, 1e-7), _tile(COS_GRAZING, n - n // 2)])
    out.append(Case("conductor_extreme", dict(cos=cs, eta=eta, k=k), _mask(n), cs >= COS_DOMAIN_MIN))
    return out


def _cases_lambert(rng, n):
    return [Case("random", dict(albedo=rng.random((n, 3))), _mask(n), _mask(n))]


def _cases_kd(rng, n):
    F = rng.random((n, 3))
    Fe = 1.0 - _logu(rng, 1e-7, 1e-2, (n, 3))
    me = 1.0 - _logu(rng, 1e-7, 1e-2, n)
    return [Case("random", dict(F=F, metallic=rng.random(n)), _mask(n), _mask(n)),
            Case("near_one", dict(F=Fe, metallic=me), _mask(n), _mask(n))]


def _cases_lobe(rng, n):
    c = _tile(COS_GRAZING, n)
    return [Case("random", dict(cos=_cos_mix(rng, n), n=rng.uniform(1.0, 128.0, n)), _mask(n), _mask(n)),
            Case("grazing", dict(cos=c, n=rng.uniform(1.0, 128.0, n)), _mask(n), c >= COS_DOMAIN_MIN),
            Case("high_shininess", dict(cos=1.0 - _logu(rng, 1e-7, 1e-1, n), n=_logu(rng, 100.0, 1e4, n)),
                 _mask(n), _mask(n))]


def _cases_norm(rng, n):
    return [Case("random", dict(n=_logu(rng, 1.0, 1e4, n)), _mask(n), _mask(n))]


def _cases_falloff(rng, n):
    rad = np.where(rng.random(n) < 0.3, 0.0, _logu(rng, 1e-3, 1e3, n))
    d0 = _logu(rng, 1e-12, 1e-2, n)
    d0[: n // 20] = 0.0
    return [Case("random", dict(d=rng.uniform(0.0, 100.0, n), radius=rad), _mask(n), _mask(n)),
            Case("light_near", dict(d=d0, radius=rad), _mask(n), _mask(n)),
            Case("light_far", dict(d=_logu(rng, 1e2, 1e18, n), radius=rad), _mask(n), _mask(n))]


def _cases_irradiance(rng, n):
    d0 = _logu(rng, 1e-12, 1e2, n)
    d0[: n // 20] = 0.0
    return [Case("random", dict(d=rng.uniform(0.1, 100.0, n), I=_logu(rng, 1e-3, 1e4, n)), _mask(n), _mask(n)),
            Case("light_extreme", dict(d=d0, I=_logu(rng, 1.0, 1e38, n)), _mask(n), _mask(n))]


def _cases_spot(rng, n):
    cut = rng.uniform(-1.0, 1.0, n)
    return [Case("random", dict(cos=rng.uniform(-1.0, 1.0, n), cutoff=cut, e=rng.uniform(0.0, 128.0, n)),
                 _mask(n), _mask(n)),
            Case("cone_edge", dict(cos=np.clip(cut * (1.0 + rng.normal(0, 1e-7, n)), -1, 1), cutoff=cut,
                                   e=rng.uniform(0.0, 128.0, n)), _mask(n), _mask(n))]


# --------------------------------------------------------------------------- the term functions

@dataclass(frozen=True)
class TermSpec:
    """A kernel term, its twin, and how its arguments come from the natural variables."""

    name: str
    twin: Callable
    args: Callable
    cases: Callable
    note: str = ""


def _a(r):
    return r * r


def _ndf_sc(u):
    return (np.cos(u["theta"]), np.sin(u["theta"]) ** 2, _a(u["r"]))


def _ndf_c(u):
    return (np.cos(u["theta"]), _a(u["r"]))


def _point_irradiance(dist2, radius, I):  # not a kernel: radiance * point_falloff as shade.cl multiplies
    return shade_np.point_falloff(dist2, radius) * I


TERM_FUNCTIONS: tuple[TermSpec, ...] = (
    TermSpec("D_ggx", ndf.D_ggx, _ndf_sc, _cases_ndf, "natural inputs: theta_h, roughness"),
    TermSpec("D_ggx_textbook", ndf.D_ggx_textbook, _ndf_c, _cases_ndf, "the seed's denominator cos^2(a^2-1)+1"),
    TermSpec("D_ggx_seed", ndf.D_ggx_seed, _ndf_c, _cases_ndf, "textbook form + max(denom, 0.001)"),
    TermSpec("D_beckmann", ndf.D_beckmann, _ndf_sc, _cases_ndf),
) + tuple(  # VTK's operation order, once its twin exists
    TermSpec("D_ggx_vtk", ndf.D_ggx_vtk, _ndf_c, _cases_ndf, "VTK's textbook-order GGX + max(denom, 1e-8)")
    for _ in range(hasattr(ndf, "D_ggx_vtk"))
) + (
    TermSpec("G1_smith_ggx", geometry.G1_smith_ggx, lambda u: (u["cos"], _a(u["r"])), _cases_g1),
    TermSpec("Lambda_ggx", geometry.Lambda_ggx, lambda u: (u["cos"], _a(u["r"])), _cases_g1,
             "Inf below the horizon by design"),
    TermSpec("G1_schlick_ggx", geometry.G1_schlick_ggx,
             lambda u: (u["cos"], geometry.k_schlick_direct(u["r"])), _cases_g1),
    TermSpec("G_smith_separable", geometry.G_smith_separable,
             lambda u: (u["NoL"], u["NoV"], _a(u["r"])), _cases_g2),
    TermSpec("G_smith_correlated", geometry.G_smith_correlated,
             lambda u: (u["NoL"], u["NoV"], _a(u["r"])), _cases_g2),
    TermSpec("V_smith_separable", geometry.V_smith_separable,
             lambda u: (u["NoL"], u["NoV"], _a(u["r"])), _cases_g2),
    TermSpec("V_smith_correlated", geometry.V_smith_correlated,
             lambda u: (u["NoL"], u["NoV"], _a(u["r"])), _cases_g2),
    TermSpec("V_smith_correlated_fast", geometry.V_smith_correlated_fast,
             lambda u: (u["NoL"], u["NoV"], _a(u["r"])), _cases_g2),
    TermSpec("G_schlick_ggx", geometry.G_schlick_ggx,
             lambda u: (u["NoL"], u["NoV"], geometry.k_schlick_direct(u["r"])), _cases_g2),
    TermSpec("V_vtk", geometry.V_vtk, lambda u: (u["NoL"], u["NoV"], u["r"]), _cases_g2),
    TermSpec("k_schlick_direct", geometry.k_schlick_direct, lambda u: (u["r"],), _cases_k),
    TermSpec("k_schlick_ibl", geometry.k_schlick_ibl, lambda u: (_a(u["r"]),), _cases_k),
    TermSpec("F_schlick", fresnel.F_schlick, lambda u: (u["cos"], u["f0"], u["f90"]), _cases_schlick),
    TermSpec("F_dielectric", fresnel.F_dielectric, lambda u: (u["cos"], u["eta"]), _cases_dielectric),
    TermSpec("F_conductor", fresnel.F_conductor, lambda u: (u["cos"], u["eta"], u["k"]), _cases_conductor),
    TermSpec("f_lambert", diffuse.f_lambert, lambda u: (u["albedo"],), _cases_lambert),
    TermSpec("kD_seed", diffuse.kD_seed, lambda u: (u["F"], u["metallic"]), _cases_kd),
    TermSpec("phong_specular", phong.phong_specular, lambda u: (u["cos"], u["n"]), _cases_lobe),
    TermSpec("blinn_phong_specular", phong.blinn_phong_specular, lambda u: (u["cos"], u["n"]), _cases_lobe),
    TermSpec("phong_norm", phong.phong_norm, lambda u: (u["n"],), _cases_norm),
    TermSpec("blinn_phong_norm", phong.blinn_phong_norm, lambda u: (u["n"],), _cases_norm),
    TermSpec("window_falloff", shade_np.window_falloff, lambda u: (u["d"] ** 2, u["radius"]), _cases_falloff),
    TermSpec("point_falloff", shade_np.point_falloff, lambda u: (u["d"] ** 2, u["radius"]), _cases_falloff),
    TermSpec("spot_factor", shade_np.spot_factor, lambda u: (u["cos"], u["cutoff"], u["e"]), _cases_spot),
    TermSpec("point_irradiance", _point_irradiance, lambda u: (u["d"] ** 2, np.zeros_like(u["d"]), u["I"]),
             _cases_irradiance, "I * point_falloff(d^2, 0) in float32, as shade.cl multiplies"),
)

#: formulations kept on purpose as bad examples (not held to the accuracy bound)
KNOWN_UNSTABLE = ("D_ggx_textbook", "D_ggx_seed", "D_ggx_vtk")


# --------------------------------------------------------------------------- error measures

def _ulp32(x):
    """float32 ulp of |x| (x float64); Inf where x is beyond float32's range."""
    ax = np.abs(x)
    with np.errstate(over="ignore", invalid="ignore"):
        x32 = ax.astype(np.float32)
    sp = np.spacing(np.where(np.isfinite(x32), x32, np.float32(1.0))).astype(np.float64)
    return np.where(np.isfinite(x32), np.maximum(sp, 2.0 ** -149), np.inf)


def _errors(out, ref):
    """abs error, rel error (NaN where |ref| <= TINY_REF), and a mask of comparable samples."""
    out = np.asarray(out, dtype=np.float64)
    both_nan = np.isnan(out) & np.isnan(ref)
    same_inf = np.isinf(out) & np.isinf(ref) & (np.sign(out) == np.sign(ref))
    with np.errstate(invalid="ignore", over="ignore"):
        err = np.abs(out - ref)
    err = np.where(both_nan | same_inf, 0.0, err)
    err = np.where(np.isnan(err), np.inf, err)
    # a reference beyond float32's range cannot be represented: counted as overflow, not error
    unrep = np.isfinite(ref) & (np.abs(ref) > _F32.max)
    comparable = np.isfinite(ref) & ~unrep
    big = comparable & (np.abs(ref) > TINY_REF)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(big, err / np.abs(np.where(big, ref, 1.0)), np.nan)
    return err, rel, comparable, big, unrep


def _rowwise(a, n):
    """Reduce per-sample (n, ...) arrays to (n,) by max over trailing axes."""
    a = np.asarray(a)
    return a.reshape(n, -1).max(axis=1) if a.ndim > 1 else a


def _stats(out, ref, expl, valid, domain, nat, backend, fname, regime, tol=1e-5):
    """One row: error measures of ``out`` against ``ref`` (see the module docstring).

    ``accuracy_ratio`` is the max over the accuracy domain of
    rel_err / max(tol, FLAG_FACTOR * explained_rel): at most 1 when the result is
    within ``tol`` or within what the conditioning explains.
    """
    n = valid.shape[0]
    err, rel, comparable, big, unrep = _errors(out, ref)
    out64 = np.asarray(out, dtype=np.float64)
    shape = err.shape
    bc = (lambda m: np.broadcast_to(m.reshape((n,) + (1,) * (len(shape) - 1)), shape))
    V, Dm = bc(valid), bc(valid & domain)

    def mx(a, m):
        a = a[m & np.isfinite(a)] if np.issubdtype(a.dtype, np.floating) else a[m]
        return float(a.max()) if a.size else 0.0

    def relmax(m):
        sel = m & big
        if not np.any(sel):
            return 0.0
        return float(np.max(rel[sel]))

    def relp99(m):
        sel = m & big
        return float(np.percentile(rel[sel], 99, method="higher")) if np.any(sel) else 0.0

    with np.errstate(all="ignore"):
        ulps = np.where(comparable, err / _ulp32(ref), np.nan)
        ratio = np.where(comparable, err / expl, np.nan)
    sel = V & comparable
    worst = None
    if np.any(sel):
        r_flat = np.where(sel, ratio, -1.0).ravel()
        k = int(np.argmax(r_flat))
        i = np.unravel_index(k, shape)[0]
        refk = float(ref.ravel()[k])
        worst = dict(ratio=float(r_flat[k]),
                     observed=float(err.ravel()[k] / abs(refk)) if abs(refk) > TINY_REF else float(err.ravel()[k]),
                     explained=float(expl.ravel()[k] / abs(refk)) if abs(refk) > TINY_REF else float(expl.ravel()[k]),
                     relative=abs(refk) > TINY_REF,
                     at={key: _jsonable(np.asarray(v)[i]) for key, v in nat.items()},
                     reference=refk, value=float(out64.ravel()[k]))
    flagged = bool(worst is not None and worst["ratio"] > FLAG_FACTOR)
    tolb = np.broadcast_to(np.reshape(np.asarray(tol, float), (-1,) + (1,) * (len(shape) - 1)) if np.ndim(tol)
                           else np.asarray(tol, float), shape)
    with np.errstate(all="ignore"):
        expl_rel = expl / np.abs(ref)
        acc = rel / np.maximum(tolb, FACTOR_EXPLAINED * expl_rel)
    sel = Dm & big
    acc_ratio = float(np.max(np.where(np.isnan(acc[sel]), np.inf, acc[sel]))) if np.any(sel) else 0.0
    with np.errstate(all="ignore"):
        tr = rel[sel] / tolb[sel]
    tol_ratio = float(np.max(np.where(np.isnan(tr), np.inf, tr))) if np.any(sel) else 0.0
    worst_rel = None
    sel = V & big
    if np.any(sel):  # the valid sample with the largest relative error, and what the conditioning allows there
        rr = np.where(sel, np.where(np.isnan(rel), np.inf, rel), -1.0).ravel()
        k = int(np.argmax(rr))
        i = np.unravel_index(k, shape)[0]
        worst_rel = dict(rel=float(rr[k]), explained=float(expl_rel.ravel()[k]), domain=bool(Dm.ravel()[k]),
                         at={key: _jsonable(np.asarray(v)[i]) for key, v in nat.items()},
                         reference=float(ref.ravel()[k]), value=float(out64.ravel()[k]))
    return dict(
        function=fname, backend=backend, regime=regime, n=int(n), n_valid=int(valid.sum()),
        max_rel=relmax(V), p99_rel=relp99(V), max_rel_domain=relmax(Dm), accuracy_ratio=acc_ratio, tol_ratio=tol_ratio,
        max_rel_all=relmax(bc(np.ones(n, bool))),
        max_abs_tiny=mx(err, V & comparable & ~big), max_ulps=mx(ulps, V & comparable),
        nan=int(np.isnan(out64[V]).sum()), inf=int(np.isinf(out64[V]).sum()),
        neg=int((out64[V] < 0).sum()), overflow=int(unrep[V].sum()),
        nan_invalid=int(np.isnan(out64[~V]).sum()), inf_invalid=int(np.isinf(out64[~V]).sum()),
        flagged=flagged, worst=worst, worst_rel=worst_rel)


def _jsonable(v):
    v = np.asarray(v)
    if v.ndim == 0:
        x = float(v)
        return x if math.isfinite(x) else str(x)
    return [_jsonable(x) for x in v]


def _kappa_sum(f, args_of, nat, ref0):
    """Σ_j |x_j ∂f/∂x_j / f| by central differences in float64, per output element."""
    total = np.zeros(np.shape(ref0))
    with np.errstate(all="ignore"):
        for key, x in nat.items():
            up = dict(nat)
            dn = dict(nat)
            up[key] = x * (1.0 + _DELTA)
            dn[key] = x * (1.0 - _DELTA)
            gp, gm = np.asarray(f(*args_of(up)), float), np.asarray(f(*args_of(dn)), float)
            k = np.abs(gp - gm) / (2.0 * _DELTA * np.abs(ref0))
            k = np.where(np.isfinite(k), k, np.where(gp == gm, 0.0, np.inf))
            total = total + np.broadcast_to(k, total.shape)
    return total


def _explained(kappa, ref):
    """The error a backward-stable float32 evaluation may show: (Σκ + C_OPS)·u·|f| + C_OPS·FLT_MIN."""
    with np.errstate(invalid="ignore", over="ignore"):
        e = (kappa + C_OPS) * U32 * np.abs(ref) + C_OPS * float(_F32.tiny)
    return np.where(np.isnan(e), np.inf, e)


def _eval_term(spec, case):
    from .cl.program import call_function

    args64 = [np.asarray(a, dtype=np.float64) for a in spec.args(case.nat)]
    n = case.valid.shape[0]
    args64 = [np.broadcast_to(a, (n,) + a.shape[1:]) if a.ndim else np.full(n, float(a)) for a in args64]
    with np.errstate(over="ignore"):
        args32 = [a.astype(np.float32) for a in args64]
    with np.errstate(all="ignore"):
        ref = np.asarray(spec.twin(*[a.astype(np.float64) for a in args32]), dtype=np.float64)
        with working_dtype(np.float32):
            o_np = np.asarray(spec.twin(*args32))
        if spec.name == "point_irradiance":
            o_cl = call_function("point_falloff", args32[0], args32[1]) * args32[2]
        else:
            o_cl = call_function(spec.name, *args32)
        ref0 = np.asarray(spec.twin(*args64), dtype=np.float64)
        kappa = _kappa_sum(spec.twin, spec.args, case.nat, ref0)
    if o_np.dtype != np.float32:
        raise AssertionError(f"the float32 twin of {spec.name} returned {o_np.dtype}")
    expl = _explained(kappa, ref)
    return {"opencl": o_cl, "numpy32": o_np}, ref, expl


# --------------------------------------------------------------------------- composite models

def _sph(cos_t, phi):
    s = np.sqrt(np.maximum(1.0 - cos_t * cos_t, 0.0))
    return np.stack([s * np.cos(phi), s * np.sin(phi), cos_t], -1)


def _rot_small(w, ang, rng):
    """w tilted by angle ang (rad) toward a random perpendicular direction."""
    t = rng.normal(size=w.shape)
    t -= np.sum(t * w, -1, keepdims=True) * w
    t /= np.linalg.norm(t, axis=-1, keepdims=True)
    return np.cos(ang)[:, None] * w + np.sin(ang)[:, None] * t


def _model_regimes(rng, per, n_mat, quick):
    """(regime, valid, domain, [(Material, wi, wo, domain_mask)])"""
    def mats(rs, metal=None, **kw):
        out = []
        for j, r in enumerate(rs):
            m = float(rng.choice([0.0, 1.0, rng.random()])) if metal is None else metal
            out.append(Material(base_color=tuple(rng.uniform(0.05, 1.0, 3)), metallic=m, roughness=float(r),
                                shininess=float(rng.uniform(1.0, 128.0)), **kw))
        return out

    def dirs(k, lo=COS_DOMAIN_MIN):
        wi = _sph(_cos_mix(rng, k, lo), rng.uniform(0, 2 * np.pi, k))
        wo = _sph(_cos_mix(rng, k, lo), rng.uniform(0, 2 * np.pi, k))
        return wi, wo

    def mirror_of(wo):
        return np.stack([-wo[:, 0], -wo[:, 1], wo[:, 2]], -1)

    regs = []
    # random materials and directions in the accuracy domain
    items = []
    for m in mats(rng.uniform(R_DOMAIN_MIN, 1.0, n_mat)):
        wi, wo = dirs(per)
        items.append((m, wi, wo, _mask(per)))
    regs.append(("random", True, True, items))
    # roughness sweep: half the directions close to the mirror configuration
    items = []
    for j, r in enumerate(R_SWEEP if not quick else R_SWEEP[::2] + (0.01,)):
        m = mats([r])[0]
        wi, wo = dirs(per)
        h = per // 2
        wi[:h] = _rot_small(mirror_of(wo[:h]), _logu(rng, 1e-7, 1e-1, h), rng)
        items.append((m, wi, wo, _mask(per, r >= R_DOMAIN_MIN) & (wi[:, 2] >= COS_DOMAIN_MIN)))
    regs.append(("roughness", True, True, items))
    # near the peak: wi next to the mirror of wo (sin theta_h ~ 1e-7..1e-3)
    items = []
    for m in mats((0.01, 0.02, 0.045, 0.05, 0.1, 0.3)[: max(3, n_mat // 2)]):
        wo = _sph(rng.uniform(0.2, 1.0, per), rng.uniform(0, 2 * np.pi, per))
        wi = _rot_small(mirror_of(wo), _logu(rng, 1e-7, 1e-3, per), rng)
        items.append((m, wi, wo, wi[:, 2] >= COS_DOMAIN_MIN))
    regs.append(("near_peak", True, True, items))
    # grazing: both cosines from 1 to 1e-7, 0 and slightly negative
    items = []
    g = np.asarray(COS_GRAZING)
    ci, co = np.meshgrid(g, g, indexing="ij")
    ci, co = ci.ravel(), co.ravel()
    for m in mats(rng.uniform(R_DOMAIN_MIN, 1.0, max(2, n_mat // 2))):
        wi = _sph(ci, rng.uniform(0, 2 * np.pi, ci.size))
        wo = _sph(co, rng.uniform(0, 2 * np.pi, co.size))
        items.append((m, wi, wo, (ci >= COS_DOMAIN_MIN) & (co >= COS_DOMAIN_MIN)))
    regs.append(("grazing", True, True, items))
    # wi = -wo: the half vector is undefined
    items = []
    for m in mats(rng.uniform(0.0, 1.0, max(2, n_mat // 2))):
        wo = _sph(np.concatenate([_cos_mix(rng, per // 2, 1e-7), -_cos_mix(rng, per - per // 2, 1e-7)]),
                  rng.uniform(0, 2 * np.pi, per))
        items.append((m, -wo, wo, _mask(per, False)))
    regs.append(("opposite", True, False, items))
    # conductor eta/k extremes (eta 0.01..10, k 0..20)
    items = []
    for j in range(max(2, n_mat // 2)):
        eta = tuple(_logu(rng, 0.01, 10.0, 3))
        k = tuple(rng.uniform(0.0, 20.0, 3) * (rng.random(3) > 0.25))
        m = mats([rng.uniform(R_DOMAIN_MIN, 1.0)], metal=1.0, eta=eta, k=k)[0]
        wi, wo = dirs(per, 1e-7)
        items.append((m, wi, wo, (wi[:, 2] >= COS_DOMAIN_MIN) & (wo[:, 2] >= COS_DOMAIN_MIN)))
    regs.append(("conductor_extreme", True, True, items))
    # outside the domain: unnormalised and zero vectors
    items = []
    for m in mats(rng.uniform(0.0, 1.0, max(2, n_mat // 2))):
        wi, wo = dirs(per)
        wi = wi * _logu(rng, 1e-3, 1e3, per)[:, None]
        wo = wo * _logu(rng, 1e-3, 1e3, per)[:, None]
        items.append((m, wi, wo, _mask(per, False)))
    regs.append(("unnormalised", False, False, items))
    items = []
    for m in mats(rng.uniform(0.0, 1.0, 2)):
        wi, wo = dirs(per)
        q = per // 3
        wi[:q] = 0.0
        wo[q:2 * q] = 0.0
        wi[2 * q:] = 0.0
        wo[2 * q:] = 0.0
        items.append((m, wi, wo, _mask(per, False)))
    regs.append(("zero_vector", False, False, items))
    return regs


_PARAM_GROUPS = ("albedo", "metallic", "alpha_d", "alpha_g", "f0", "f90", "eta", "k", "ior", "kd", "ks",
                 "shininess")


def _composite_kappa(m, wi, wo, params, ref0):
    nvec = np.array([0.0, 0.0, 1.0])
    total = np.zeros(ref0.shape)

    def g(a, b, p):
        return compose.eval_model(a, b, nvec, p, m)[0]

    with np.errstate(all="ignore"):
        for which in (0, 1):
            for c in range(3):
                vals = []
                for s in (1.0 + _DELTA, 1.0 - _DELTA):
                    a, b = wi.copy(), wo.copy()
                    (a if which == 0 else b)[:, c] *= s
                    vals.append(g(a, b, params))
                k = np.abs(vals[0] - vals[1]) / (2 * _DELTA * np.abs(ref0))
                total += np.where(np.isfinite(k), k, np.where(vals[0] == vals[1], 0.0, np.inf))
        for grp in _PARAM_GROUPS:
            sl = compose.MAT[grp]
            vals = []
            for s in (1.0 + _DELTA, 1.0 - _DELTA):
                p = params.copy()
                p[sl] = p[sl] * s
                vals.append(g(wi, wo, p))
            k = np.abs(vals[0] - vals[1]) / (2 * _DELTA * np.abs(ref0))
            total += np.where(np.isfinite(k), k, np.where(vals[0] == vals[1], 0.0, np.inf))
    return total


def _eval_model_item(mname, mat, wi, wo):
    """(outs by backend, ref, explained) for one material and direction arrays."""
    from .evaluate import eval_terms

    m = get_model(mname)
    wi32, wo32 = wi.astype(np.float32), wo.astype(np.float32)
    p64 = material_params(m, mat)
    p32 = p64.astype(np.float32)
    nvec = np.array([0.0, 0.0, 1.0])
    with np.errstate(all="ignore"):
        ref = compose.eval_model(wi32.astype(np.float64), wo32.astype(np.float64), nvec,
                                 p32.astype(np.float64), m)[0]
        with working_dtype(np.float32):
            o_np = compose.eval_model(wi32, wo32, nvec.astype(np.float32), p32, m)[0]
        o_cl = eval_terms(m, mat, wi32, wo32, backend="opencl").f_r
        ref0 = compose.eval_model(wi, wo, nvec, p64, m)[0]
        kappa = _composite_kappa(m, wi, wo, p64, ref0)
    if o_np.dtype != np.float32:
        raise AssertionError(f"the float32 twin of f_r[{mname}] returned {o_np.dtype}")
    return {"opencl": o_cl, "numpy32": o_np}, ref, _explained(kappa, ref)


def composite_tolerance(mname, mat) -> float:
    """The accuracy bound for a model's f_r: 1e-5 + 1e-6 / alpha.

    alpha is the model's D width (after its clamps); for Phong models the GGX
    width of about the same lobe, sqrt(2 / (shininess + 2)). Near the mirror
    direction the half vector's float32 rounding is amplified ~1/alpha.
    """
    m = get_model(mname)
    if m.kind == "microfacet":
        alpha = float(material_params(m, mat)[compose.MAT["alpha_d"]])
    else:
        alpha = math.sqrt(2.0 / (mat.shininess + 2.0))
    return 1e-5 + 1e-6 / alpha


# --------------------------------------------------------------------------- energy, guards, approximations

MICROFACET_PRESETS = tuple(n for n in MODELS if get_model(n).kind == "microfacet")


def _energy(quick, progress):
    from .evaluate import directional_albedo

    rs = (0.05, 0.3, 0.6, 1.0) if quick else (0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.85, 1.0)
    mus = (0.05, 0.3, 0.7, 1.0) if quick else (0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.85, 1.0)
    samples = 1024 if quick else 16384
    out = {}
    for j, name in enumerate(MICROFACET_PRESETS):
        m = get_model(name).replace(F="one", diffuse="none")
        rec = {"model": m.name, "energy_conserving": get_model(name).energy_conserving, "samples": samples,
               "roughness": list(rs), "mu": list(mus)}
        for backend in ("numpy", "opencl"):
            E = np.zeros((len(rs), len(mus)))
            err = np.zeros_like(E)
            for a, r in enumerate(rs):
                res = directional_albedo(m, Material(base_color=1.0, roughness=r), np.asarray(mus),
                                         backend=backend, samples=samples)
                E[a] = res.E[:, 0]
                err[a] = res.error[:, 0]
            tol = np.maximum(2e-3, 3.0 * err)
            gain = E > 1.0 + tol
            a, b = np.unravel_index(int(np.argmax(E)), E.shape)
            rec[backend] = dict(max_E=float(E.max()), at=dict(roughness=rs[a], mu=mus[b]),
                                gain=bool(gain.any()), n_gain=int(gain.sum()),
                                tolerance=float(tol[a, b]), E=E.round(6).tolist())
        out[name] = rec
        if progress:
            progress((j + 1) / len(MICROFACET_PRESETS))
    return out


def _where(grid_vals, idx):
    return {k: _jsonable(v.ravel()[idx]) for k, v in grid_vals.items()}


def _sym_change(a, b):
    """|a - b| / max(|a|, |b|) in [0, 1] (0 where both are 0; 1 where one is NaN or Inf and the other not)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    with np.errstate(all="ignore"):
        r = np.abs(a - b) / np.maximum(np.abs(a), np.abs(b))
    r = np.where((a == b) | (np.isnan(a) & np.isnan(b)), 0.0, r)
    return np.where(np.isnan(r), 1.0, r)


def _rel_change(a, b):
    """|a - b| / |b| with the convention 0 where both are 0 and Inf where only b is 0."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    with np.errstate(all="ignore"):
        r = np.abs(a - b) / np.abs(b)
    r = np.where((a == b) | (np.isnan(a) & np.isnan(b)), 0.0, r)
    return np.where(np.isnan(r), np.inf, r)


def _max_at(change, grid):
    c = np.where(np.isfinite(change), change, -1.0)
    k = int(np.argmax(c))
    return float(change.ravel()[k]), _where(grid, k)


def _guards():
    """For each guard in pbrviz.constants: the guarded result against the unguarded formula (float64)."""
    out = {}
    th = np.arcsin(np.sqrt(np.concatenate([[0.0], np.logspace(-14, 0, 141)])))
    # ALPHA_MIN: D_ggx with alpha clamped at 1e-4 against the raw alpha = r^2
    r = np.concatenate([np.logspace(-6, -2, 41), [0.0]])
    T, R = np.meshgrid(th, r, indexing="ij")
    c, s2, a = np.cos(T), np.sin(T) ** 2, R * R
    with np.errstate(all="ignore"):
        raw = a * a / (np.pi * (c * c * a * a + s2) ** 2)
    guarded = ndf.D_ggx(c, s2, a)
    ch = _sym_change(guarded, raw)
    sel = R > 0
    v, at = _max_at(np.where(sel, ch, -1.0), dict(roughness=R, theta_h=T))
    peak = {f"{rr:g}": float(ndf.D_ggx(1.0, 0.0, rr * rr) * np.pi * (rr * rr) ** 2) for rr in (1e-3, 3e-3, 0.01)}
    out["ALPHA_MIN"] = dict(value=constants.ALPHA_MIN, compares="D_ggx with alpha >= 1e-4 vs raw alpha = r^2 (r < 0.01)",
                            max_rel_change=v, where=at, peak_guarded_over_raw=peak,
                            at_limit=f"r = 0: peak D = 1/(pi 1e-8) = {ndf.D_ggx(1.0, 0.0, 0.0):.3g} (unguarded 0/0 = NaN, "
                                     f"a delta); off the peak both ~0")
    # SEED_D_DENOM_MIN: D_ggx_seed against D_ggx (the same D without the cap)
    r = np.logspace(-3, 0, 61)
    T, R = np.meshgrid(th, r, indexing="ij")
    c, s2, a = np.cos(T), np.sin(T) ** 2, R * R
    ch = _sym_change(ndf.D_ggx_seed(c, a), ndf.D_ggx(c, s2, a))
    v, at = _max_at(ch, dict(roughness=R, theta_h=T))
    peak_ratio = float(ndf.D_ggx_seed(1.0, 0.045 ** 2) / ndf.D_ggx(1.0, 0.0, 0.045 ** 2))
    rc = float(((constants.SEED_D_DENOM_MIN / np.pi) ** 0.25) ** 0.5)
    out["SEED_D_DENOM_MIN"] = dict(value=constants.SEED_D_DENOM_MIN, compares="D_ggx_seed (max(denom, 0.001)) vs D_ggx",
                                   max_rel_change=v, where=at,
                                   at_limit=f"caps the peak for r < {rc:.3f}; at r = 0.045 the peak is "
                                            f"{peak_ratio:.2e} of the true one")
    # SEED_SPEC_EPS: learnopengl's 4 NoV NoL + 1e-4 against the exact 4 NoV NoL (specular only)
    g = np.logspace(-7, 0, 71)
    L, V = np.meshgrid(g, g, indexing="ij")
    ch = _sym_change(4 * L * V / (4 * L * V + constants.SEED_SPEC_EPS), np.ones_like(L))
    v, at = _max_at(ch, dict(NoL=L, NoV=V))
    out["SEED_SPEC_EPS"] = dict(value=constants.SEED_SPEC_EPS,
                                compares="specular DGF/(4 NoV NoL + 1e-4) vs DGF/(4 NoV NoL) (learnopengl)",
                                max_rel_change=v, where=at,
                                at_limit=f"-{1e-4 / (4 + 1e-4):.1e} at normal incidence, -50 % where 4 NoV NoL = 1e-4 "
                                         "(e.g. both cosines 0.005); specular -> 0 at grazing instead of diverging")
    # FILAMENT_MIN_ROUGHNESS: filament at r < 0.045 vs the same model without the floor
    fil = get_model("filament")
    nofloor = fil.replace(min_roughness=0.0)
    rs = np.logspace(-3, np.log10(0.045), 21)
    best = (0.0, None)
    wo = np.array([[0.6, 0.0, 0.8]])
    for rr in rs:
        mat = Material(base_color=0.5, roughness=float(rr))
        tilt = np.arcsin(np.sqrt(np.concatenate([[0.0], np.logspace(-12, -1, 45)])))
        wi = _rot_small(np.repeat(np.array([[-0.6, 0.0, 0.8]]), tilt.size, 0), tilt, np.random.default_rng(0))
        a_ = compose.eval_model(wi, wo, np.array([0, 0, 1.0]), material_params(fil, mat), fil)[0][:, 0]
        b_ = compose.eval_model(wi, wo, np.array([0, 0, 1.0]), material_params(nofloor, mat), nofloor)[0][:, 0]
        ch = _sym_change(a_, b_)
        k = int(np.argmax(np.where(np.isfinite(ch), ch, -1)))
        if ch[k] > best[0]:
            best = (float(ch[k]), dict(roughness=float(rr), theta_h_rad=float(tilt[k] / 2)))
    out["FILAMENT_MIN_ROUGHNESS"] = dict(value=constants.FILAMENT_MIN_ROUGHNESS,
                                         compares="filament f_r with r >= 0.045 vs without the floor (view at 37 deg)",
                                         max_rel_change=best[0], where=best[1],
                                         at_limit="r < 0.045 renders as 0.045: the peak is capped at 1/(pi 0.045^4) "
                                                  "and the lobe is wider than asked")
    # FILAMENT_MIN_NOV: V_smith_correlated with NoV >= 1e-4 vs the raw NoV
    nov = np.logspace(-9, -3, 61)
    l = np.array([1.0, 0.5, 0.1, 1e-2, 1e-3])
    rr = np.array([0.045, 0.1, 0.5, 1.0])
    NV, NL, RR = np.meshgrid(nov, l, rr, indexing="ij")
    ch = _sym_change(geometry.V_smith_correlated(NL, np.maximum(NV, constants.FILAMENT_MIN_NOV), RR ** 2),
                     geometry.V_smith_correlated(NL, NV, RR ** 2))
    v, at = _max_at(ch, dict(NoV=NV, NoL=NL, roughness=RR))
    out["FILAMENT_MIN_NOV"] = dict(value=constants.FILAMENT_MIN_NOV, compares="V_smith_correlated with NoV >= 1e-4 vs raw NoV",
                                   max_rel_change=v, where=at,
                                   at_limit="the silhouette (NoV -> 0) keeps V finite: at most 0.5/(NoL alpha 1e-4 + ...) "
                                            "instead of growing as 1/NoV")
    # VTK_DOT_MIN: V_vtk (cosines clamped to [1e-5, 1]) vs the same formula on the raw cosines
    g = np.logspace(-9, 0, 91)
    L, V, RR = np.meshgrid(g, g, np.array([0.05, 0.3, 1.0]), indexing="ij")
    r2 = RR ** 2
    raw = 0.5 / (L * np.sqrt(V * V * (1 - r2) + r2) + V * np.sqrt(L * L * (1 - r2) + r2))
    ch = _sym_change(geometry.V_vtk(L, V, RR), raw)
    v, at = _max_at(ch, dict(NoL=L, NoV=V, roughness=RR))
    trace = float(geometry.V_vtk(-0.5, 0.5, 0.5))
    out["VTK_DOT_MIN"] = dict(value=constants.VTK_DOT_MIN, compares="V_vtk with cosines in [1e-5, 1] vs raw cosines (> 0)",
                              max_rel_change=v, where=at,
                              at_limit=f"below the horizon VTK answers with the cosine 1e-5, not 0: V(NoL=-0.5, NoV=0.5, "
                                       f"r=0.5) = {trace:.3g} and the shading cosine is 1e-5 (a faint trace)")
    # COS_DIV_MIN: seed Phong's ks lobe / max(NoL, 1e-7) vs lobe / NoL
    nol = np.logspace(-12, -5, 71)
    ch = _sym_change(1.0 / np.maximum(nol, constants.COS_DIV_MIN), 1.0 / nol)
    v, at = _max_at(ch, dict(NoL=nol))
    out["COS_DIV_MIN"] = dict(value=constants.COS_DIV_MIN, compares="Phong f_r spec/max(NoL, 1e-7) vs spec/NoL",
                              max_rel_change=v, where=at,
                              at_limit="only NoL < 1e-7 changes; the irradiance factor NoL makes the light's contribution "
                                       "spec * NoL / 1e-7 <= spec there (no 1/0)")
    # LEN2_MIN: the half vector of wi = -wo (+ tiny offsets) with and without the zero-length test
    m = get_model("exact")
    mat = Material(base_color=0.5, roughness=0.3)
    p = material_params(m, mat)
    wo = np.array([0.0, 0.6, 0.8])
    eps = np.concatenate([[0.0], np.logspace(-20, -10, 41)])
    wi = -wo[None, :] + eps[:, None] * np.array([1.0, 0.0, 0.0])
    f_g = compose.eval_model(wi, wo, np.array([0, 0, 1.0]), p, m)[0][:, 0]
    hs = wi + wo
    with np.errstate(all="ignore"):
        h = hs / np.linalg.norm(hs, axis=1, keepdims=True)
        c = h[:, 2]
        D = ndf.D_ggx(c, 1 - c * c, p[4])
        # NoL < 0 here: exact answers 0 anyway; the unguarded h gives NaN at eps = 0 through 0/0
    nan_unguarded = bool(np.isnan(h[0]).any())
    out["LEN2_MIN"] = dict(value=constants.LEN2_MIN, compares="f_r at wi = -wo (+eps) with and without |wi+wo|^2 > 1e-30",
                           max_rel_change=0.0 if np.all(f_g == 0) else float("nan"),
                           where=dict(eps=0.0), unguarded_nan=nan_unguarded,
                           at_limit="wi = -wo: the guarded h is n and the specular term 0 (the diffuse term stays); "
                                    f"without the test h = 0/0 = NaN (NaN: {nan_unguarded}); |wi+wo| above 1e-15 "
                                    "normalises normally")
    # VTK_D_DENOM_MIN: VTK's D = a^2 / max(pi d^2, 1e-8) against the uncapped form (float64)
    if hasattr(constants, "VTK_D_DENOM_MIN"):
        r = np.logspace(-3, 0, 61)
        T, R = np.meshgrid(th, r, indexing="ij")
        c, s2, a = np.cos(T), np.sin(T) ** 2, R * R
        a2 = np.maximum(a, constants.ALPHA_MIN) ** 2
        dd = c * c * a2 + s2
        ch = _sym_change(a2 / np.maximum(np.pi * dd * dd, constants.VTK_D_DENOM_MIN), a2 / (np.pi * dd * dd))
        v, at = _max_at(ch, dict(roughness=R, theta_h=T))
        rc = float((constants.VTK_D_DENOM_MIN / np.pi) ** 0.125)
        out["VTK_D_DENOM_MIN"] = dict(value=constants.VTK_D_DENOM_MIN,
                                      compares="VTK's D = a^2/max(pi d^2, 1e-8) vs a^2/(pi d^2) (float64)",
                                      max_rel_change=v, where=at,
                                      at_limit=f"caps the peak at a^2/1e-8 for r < {rc:.3f}")
    # POINT_LIGHT_MIN_DIST2: 1/max(d^2, 1e-8) vs 1/d^2
    d = np.logspace(-12, -2, 101)
    ch = _sym_change(shade_np.point_falloff(d * d, 0.0), 1.0 / (d * d))
    v, at = _max_at(ch, dict(d=d))
    out["POINT_LIGHT_MIN_DIST2"] = dict(value=constants.POINT_LIGHT_MIN_DIST2,
                                        compares="point_falloff 1/max(d^2, 1e-8) vs 1/d^2",
                                        max_rel_change=v, where=at,
                                        at_limit="d < 1e-4 is treated as d = 1e-4: a light on the surface gives "
                                                 "irradiance I * 1e8 (finite); with I > 3.4e30 that overflows float32")
    for name in constants.cl_defines():  # a guard added later without a comparison here: say so
        name = name.removeprefix("PBRVIZ_")
        if name not in out:
            out[name] = dict(value=getattr(constants, name), compares="(no comparison defined in pbrviz.stress yet)",
                             max_rel_change=float("nan"), where={}, at_limit="not measured")
    return out


def _d_near_peak():
    """Max float32 error of both GGX forms near the peak (sin^2 theta_h <= 1e-4) per roughness, OpenCL and NumPy."""
    from .cl.program import call_function

    s2 = np.concatenate([[0.0], np.logspace(-14, -4, 2001)])
    out = {}
    for name in ("D_ggx_textbook", "D_ggx"):
        rows = []
        for r in (0.01, 0.02, 0.045, 0.1, 0.2, 0.5):
            c32 = np.sqrt(1.0 - s2).astype(np.float32)
            s32 = s2.astype(np.float32)
            a32 = np.full(s2.size, r * r, np.float32)
            args = (c32, s32, a32) if name == "D_ggx" else (c32, a32)
            with np.errstate(all="ignore"):
                ref = getattr(ndf, name)(*[a.astype(np.float64) for a in args])
                o = call_function(name, *args)
                with working_dtype(np.float32):
                    o2 = getattr(ndf, name)(*args)
            e1, e2 = _rel_change(o, ref), _rel_change(o2, ref)
            k = int(np.argmax(np.where(np.isfinite(e1), e1, 1e300)))
            rows.append(dict(roughness=r, alpha=r * r, opencl=float(e1.max()), numpy32=float(e2.max()),
                             sin2_h=float(s2[k])))
        out[name] = rows
    return out


def _approximations():
    """Approximation errors (float64, exact formula as reference): fast V, Schlick F."""
    out = {}
    g = np.logspace(-4, 0, 161)
    L, V = np.meshgrid(g, g, indexing="ij")
    rows = []
    worst = (0.0, None)
    for r in np.sqrt(np.array([0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0])):
        a = r * r
        e = geometry.V_smith_correlated_fast(L, V, a)
        x = geometry.V_smith_correlated(L, V, a)
        rel = np.abs(e - x) / x
        k = int(np.argmax(rel))
        rows.append(dict(alpha=float(a), max_rel=float(rel.max()), NoL=float(L.ravel()[k]), NoV=float(V.ravel()[k]),
                         underestimates=bool(np.all(e <= x * (1 + 1e-12)))))
        if rel.max() > worst[0]:
            worst = (float(rel.max()), rows[-1])
    out["V_smith_correlated_fast"] = dict(reference="V_smith_correlated", max_rel=worst[0], worst=worst[1], by_alpha=rows)
    c = np.logspace(-4, 0, 401)
    rows = []
    for ior in (1.1, 1.33, 1.5, 2.0, 3.0):
        f0 = ((ior - 1) / (ior + 1)) ** 2
        s = fresnel.F_schlick(c, [f0] * 3, [1.0] * 3)[:, 0]
        x = fresnel.F_dielectric(c, ior)
        rel = np.abs(s - x) / x
        k = int(np.argmax(rel))
        rows.append(dict(ior=ior, max_rel=float(rel.max()), cos=float(c[k])))
    r15 = next(r for r in rows if r["ior"] == 1.5)
    out["F_schlick"] = dict(reference="F_dielectric", max_rel=r15["max_rel"], worst=r15, by_ior=rows)
    return out


# --------------------------------------------------------------------------- the report

@dataclass
class StressReport:
    """Everything :func:`run_stress` measured. ``rows`` holds one dict per (function, backend, regime)."""

    rows: list
    energy: dict
    guards: dict
    approximations: dict
    seconds: float
    quick: bool
    seed: int
    meta: dict = field(default_factory=dict)

    # ---- summaries
    def _by(self, key):
        out = {}
        for r in self.rows:
            out.setdefault(r[key], []).append(r)
        return out

    def max_rel_err(self, *, domain=True) -> dict:
        """{function: {backend: max relative error}} over the accuracy domain (or all valid input)."""
        k = "max_rel_domain" if domain else "max_rel"
        out = {}
        for r in self.rows:
            d = out.setdefault(r["function"], {})
            d[r["backend"]] = max(d.get(r["backend"], 0.0), r[k])
        return out

    def unstable(self) -> list:
        """The flagged (function, backend, regime): observed error vs the conditioning's explanation."""
        out = []
        for r in self.rows:
            if r["flagged"]:
                w = r["worst"]
                out.append(dict(function=r["function"], backend=r["backend"], regime=r["regime"],
                                observed=w["observed"], explained=w["explained"], ratio=w["ratio"],
                                relative=w["relative"], at=w["at"]))
        return out

    def is_flagged(self, function, regime=None, backend=None) -> bool:
        return any(r["flagged"] for r in self.rows if r["function"] == function
                   and (regime is None or r["regime"] == regime) and (backend is None or r["backend"] == backend))

    def nan_inf(self):
        """NaN / Inf counts of the composite f_r on valid input, every model and evaluation together."""
        nan = inf = 0
        by_model = {}
        for r in self.rows:
            if r["function"].startswith("f_r["):
                nan += r["nan"]
                inf += r["inf"]
                d = by_model.setdefault(r["function"], {"nan": 0, "inf": 0})
                d["nan"] += r["nan"]
                d["inf"] += r["inf"]
        return nan, inf, by_model

    def to_json(self) -> dict:
        """A JSON-serialisable dict (see the module docstring for the measures)."""
        nan, inf, by_model = self.nan_inf()
        return dict(
            pbrviz_stress=1, quick=self.quick, seed=self.seed, seconds=round(self.seconds, 2),
            definitions=dict(
                relative_error="|x32 - x64| / |x64| where |x64| > 1e-30 (absolute error below: max_abs_tiny)",
                valid="unit directions, roughness in [0, 1], finite parameters in the Material ranges",
                accuracy_domain="valid and roughness >= 0.01 (alpha >= 1e-4), cosines >= 1e-4",
                explained=f"(sum_j kappa_j + {C_OPS:g}) * 2^-24 relative + {C_OPS:g} FLT_MIN absolute, kappa_j = "
                          "|x_j df/dx_j / f| by central differences in float64 over the natural inputs",
                unstable=f"observed error > {FLAG_FACTOR:g} x explained at some valid input",
                backends="opencl = float32 kernel, numpy32 = the NumPy twin in float32; reference numpy64"),
            nan_count=nan, inf_count=inf, nan_inf_by_model=by_model,
            max_rel_err=self.max_rel_err(domain=True), max_rel_err_valid=self.max_rel_err(domain=False),
            unstable=self.unstable(), energy=self.energy, guards=self.guards,
            approximations=self.approximations, regimes=self.rows, meta=self.meta)

    def save_json(self, path):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(self.to_json(), indent=1, default=_json_default))

    def worst_rows(self):
        """Per (function, backend) the row of the regime with the largest relative error on valid input."""
        best = {}
        for r in self.rows:
            key = (r["function"], r["backend"])
            if key not in best or (r["max_rel"], r["flagged"]) > (best[key]["max_rel"], best[key]["flagged"]):
                best[key] = r
        return best

    def table(self) -> str:
        """A plain-text summary for the terminal."""
        L = []
        mode = "quick" if self.quick else "full"
        L.append(f"pbrviz stress ({mode}, seed {self.seed}, {self.seconds:.1f} s): float32 vs the float64 twin "
                 "on identical float32-rounded inputs")
        L.append(f"unstable = error > {FLAG_FACTOR:g} x (sum kappa + {C_OPS:g}) 2^-24 (conditioning); "
                 "domain = r >= 0.01, cos >= 1e-4")
        L.append("")
        hdr = (f"{'function':26s} {'worst regime (valid)':20s} {'opencl':>9s} {'numpy32':>9s} {'ulps':>9s} "
               f"{'domain max':>10s} {'NaN/Inf/neg':>12s}  flagged")
        L.append(hdr)
        L.append("-" * len(hdr))
        best = self.worst_rows()
        funcs = list(dict.fromkeys(r["function"] for r in self.rows))
        for fn in funcs:
            rc, rn = best.get((fn, "opencl")), best.get((fn, "numpy32"))
            w = rc if rc["max_rel"] >= rn["max_rel"] else rn
            rows = [r for r in self.rows if r["function"] == fn]
            dom = max(r["max_rel_domain"] for r in rows)
            ulps = max(r["max_ulps"] for r in rows)
            nan = sum(r["nan"] for r in rows)
            inf = sum(r["inf"] for r in rows)
            neg = sum(r["neg"] for r in rows)
            fl = {}
            for r in rows:
                if r["flagged"]:
                    fl.setdefault(r["regime"], set()).add(r["backend"])
            flg = [g if len(b) == len(BACKENDS) else f"{g}[{next(iter(b))}]" for g, b in sorted(fl.items())]
            L.append(f"{fn:26s} {w['regime']:20s} {rc['max_rel']:9.2e} {rn['max_rel']:9.2e} {_fmt_ulps(ulps):>9s} "
                     f"{dom:10.2e} {f'{nan}/{inf}/{neg}':>12s}  {'UNSTABLE ' + ','.join(flg) if flg else '-'}")
        nan, inf, _ = self.nan_inf()
        L.append("")
        L.append(f"composite f_r on valid input, all models and evaluations: NaN {nan}, Inf {inf}")
        us = self.unstable()
        if us:
            L.append("")
            L.append("flagged (worst input per function and regime, either backend): observed error vs explained")
            best = {}
            for u in us:
                key = (u["function"], u["regime"])
                if key not in best or u["ratio"] > best[key]["ratio"]:
                    best[key] = u
            for u in sorted(best.values(), key=lambda u: -u["ratio"])[:16]:
                at = ", ".join(f"{k}={_short(v)}" for k, v in u["at"].items())
                kind = "" if u["relative"] else " abs"
                ratio = "inf" if not math.isfinite(u["ratio"]) else f"{u['ratio']:.0f}"
                L.append(f"  {u['function'][:24]:24s} {u['regime']:14s} {u['observed']:.2e} vs {u['explained']:.1e}"
                         f"{kind} (x{ratio}) at {at}")
        L.append("")
        L.append("approximations (float64, against the exact formula)")
        v = self.approximations["V_smith_correlated_fast"]
        L.append(f"  V_smith_correlated_fast vs V_smith_correlated: up to {v['max_rel']:.1%} "
                 f"(alpha {v['worst']['alpha']:g}, NoL {v['worst']['NoL']:.3g}, NoV {v['worst']['NoV']:.3g}); "
                 "always below: " + str(all(r["underestimates"] for r in v["by_alpha"])))
        f = self.approximations["F_schlick"]
        L.append(f"  F_schlick vs F_dielectric (ior 1.5): up to {f['max_rel']:.1%} at cos {f['worst']['cos']:.3g}")
        a05 = next((r for r in v["by_alpha"] if abs(r["alpha"] - 0.05) < 1e-9), None)
        if a05:
            L.append(f"  V_smith_correlated_fast at alpha 0.05: up to {a05['max_rel']:.1%}")
        dp = self.approximations.get("D_ggx_near_peak_float32")
        if dp:
            L.append("")
            L.append("GGX D near the peak (sin^2 theta_h <= 1e-4), float32 vs float64, max over theta_h (opencl / numpy32)")
            for name, rows in dp.items():
                L.append(f"  {name:16s} " + "  ".join(f"r={r['roughness']:g}: {r['opencl']:.1e}/{r['numpy32']:.1e}"
                                                      for r in rows))
        L.append("")
        L.append("energy: max directional albedo E(mu) with F = 1, no diffuse (white furnace)")
        for name, rec in self.energy.items():
            parts = []
            for b in ("numpy", "opencl"):
                e = rec[b]
                parts.append(f"{b} {e['max_E']:.4f} at r={e['at']['roughness']:g}, mu={e['at']['mu']:g}"
                             + ("  GAIN" if e["gain"] else ""))
            L.append(f"  {name:12s} " + ";  ".join(parts))
        L.append("")
        L.append("guards: guarded vs unguarded (float64), max relative change and where")
        for name, g in self.guards.items():
            at = ", ".join(f"{k}={_short(v)}" for k, v in (g.get("where") or {}).items())
            L.append(f"  {name:22s} {g['max_rel_change']:9.3g}  at {at}")
            L.append(f"  {'':22s} {g['at_limit']}")
        return "\n".join(L)


def _fmt_ulps(u):
    return "inf" if not math.isfinite(u) else (f"{u:.0f}" if u < 1e6 else f"{u:.1e}")


def _short(v):
    if isinstance(v, float):
        return f"{v:.3g}"
    if isinstance(v, list):  # an RGB triple: its first channel is enough for a table
        return _short(v[0]) + ",.." if v else "()"
    return str(v)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(type(o))


# --------------------------------------------------------------------------- the sweep

def run_stress(*, quick: bool = False, seed: int = 0, progress: Callable | None = None) -> StressReport:
    """Sweep every term kernel and every model's f_r at the numerical edges.

    Parameters
    ----------
    quick : bool, default False
        Fewer samples per regime (2 000 instead of 40 000 per term, fewer
        materials, 1 024 instead of 16 384 samples per albedo): the test suite's
        variant, about 20 s on two CPU cores.
    seed : int, default 0
        Seeds every random input generator (the adversarial lists are fixed).
    progress : callable(fraction, label), optional
        Called as the sweep advances (fraction in [0, 1]).

    Returns
    -------
    StressReport
        ``.to_json()`` for the numbers, ``.table()`` for the terminal;
        :func:`write_heatmaps` draws the figures.

    See Also
    --------
    pbrviz.eval_terms, pbrviz.directional_albedo
    """
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    n = 2000 if quick else 40000
    per, n_mat = (60, 6) if quick else (400, 16)
    # progress weights: terms 0.45, models 0.35, energy 0.15, guards 0.05
    report = progress or (lambda f, label: None)
    rows = []
    for i, spec in enumerate(TERM_FUNCTIONS):
        report(0.45 * i / len(TERM_FUNCTIONS), spec.name)
        srng = np.random.default_rng([seed, i])
        for case in spec.cases(srng, n):
            outs, ref, expl = _eval_term(spec, case)
            for b in BACKENDS:
                rows.append(_stats(outs[b], ref, expl, case.valid, case.domain, case.nat, b, spec.name, case.regime))
    mrng = np.random.default_rng([seed, 1000])
    regimes = _model_regimes(mrng, per, n_mat, quick)
    for j, mname in enumerate(MODELS):
        report(0.45 + 0.35 * j / len(MODELS), f"f_r[{mname}]")
        for regime, valid, dom_ok, items in regimes:
            acc = {b: [] for b in BACKENDS}
            refs, expls, doms, nats, tols = [], [], [], [], []
            for mat, wi, wo, dmask in items:
                tols.append(np.full(wi.shape[0], composite_tolerance(mname, mat)))
                outs, ref, expl = _eval_model_item(mname, mat, wi, wo)
                for b in BACKENDS:
                    acc[b].append(outs[b])
                refs.append(ref)
                expls.append(expl)
                doms.append(dmask & dom_ok)
                k = wi.shape[0]
                nats.append(dict(roughness=np.full(k, mat.roughness), metallic=np.full(k, mat.metallic),
                                 cos_i=wi[:, 2], cos_o=wo[:, 2]))
            ref = np.concatenate(refs)
            expl = np.concatenate(expls)
            dom = np.concatenate(doms)
            nat = {k: np.concatenate([d[k] for d in nats]) for k in nats[0]}
            vmask = np.full(ref.shape[0], valid)
            for b in BACKENDS:
                rows.append(_stats(np.concatenate(acc[b]), ref, expl, vmask, dom, nat, b, f"f_r[{mname}]", regime,
                                   tol=np.concatenate(tols)))
    report(0.8, "energy (white furnace)")
    energy = _energy(quick, lambda f: report(0.8 + 0.15 * f, "energy (white furnace)"))
    report(0.95, "guards")
    guards = _guards()
    approx = _approximations()
    approx["D_ggx_near_peak_float32"] = _d_near_peak()
    report(1.0, "done")
    from .cl.device import get_context

    try:
        dev = get_context().devices[0]
        meta = dict(device=f"{dev.name.strip()} ({dev.platform.name.strip()})")
    except Exception:  # pragma: no cover - the report must not fail on a device query
        meta = {}
    meta.update(samples_per_regime=n, model_directions=per, model_materials=n_mat)
    return StressReport(rows, energy, guards, approx, time.perf_counter() - t0, quick, seed, meta)


# --------------------------------------------------------------------------- figures

_TH_MIN, _R_MIN = 1e-7, 1e-3


def _d_grid(nx=220, ny=130):
    th = np.logspace(np.log10(_TH_MIN), np.log10(np.pi / 2 * 0.999), nx)
    r = np.logspace(np.log10(_R_MIN), 0, ny)
    T, R = np.meshgrid(th, r)
    return th, r, T, R


def _d_err(name, T, R):
    from .cl.program import call_function

    c32 = np.cos(T).astype(np.float32).ravel()
    s32 = (np.sin(T) ** 2).astype(np.float32).ravel()
    a32 = (R * R).astype(np.float32).ravel()
    if name == "D_ggx":
        o = call_function("D_ggx", c32, s32, a32)
        x = ndf.D_ggx(c32.astype(float), s32.astype(float), a32.astype(float))
    else:
        o = call_function(name, c32, a32)
        x = getattr(ndf, name)(c32.astype(float), a32.astype(float))
    return (_rel_change(o, x)).reshape(T.shape)


_BOX = dict(facecolor="black", alpha=0.55, lw=0, pad=1.5)


def _log10(x, floor):
    return np.log10(np.maximum(np.where(np.isfinite(x), x, 1e30), floor))


def _decades(axis, lo, hi):
    """Integer-decade ticks labelled 10^k on an axis drawn in log10 units."""
    from matplotlib.ticker import FixedLocator, FuncFormatter

    ks = np.arange(math.ceil(lo - 1e-9), math.floor(hi + 1e-9) + 1)
    step = max(1, int(math.ceil(ks.size / 8)))
    axis.set_major_locator(FixedLocator(ks[::-1][::step][::-1]))
    axis.set_major_formatter(FuncFormatter(lambda v, _: "1" if v == 0 else f"$10^{{{int(round(v))}}}$"))
    minor = [k + math.log10(m) for k in range(int(ks[0]) - 1, int(ks[-1]) + 1) for m in range(2, 10)]
    axis.set_minor_locator(FixedLocator([m for m in minor if lo <= m <= hi] if step == 1 else []))


def _heat(ax, x, y, z, *, vmin, vmax, title, xlabel, ylabel, cmap="magma", cbar_label=None, fig=None, ylog=True):
    """A heat map on log-spaced x (and y) samples, drawn as an image in log10 coordinates (fast ticks)."""
    lx = np.log10(x)
    ly = np.log10(y) if ylog else np.asarray(y, float)
    im = ax.imshow(z, origin="lower", aspect="auto", interpolation="nearest", vmin=vmin, vmax=vmax, cmap=cmap,
                   extent=(lx[0], lx[-1], ly[0], ly[-1]))
    _decades(ax.xaxis, lx[0], lx[-1])
    if ylog:
        _decades(ax.yaxis, ly[0], ly[-1])
    ax.set_title(title, fontsize=11)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if fig is not None:
        cb = fig.colorbar(im, ax=ax)
        cb.set_label(cbar_label or "log10 relative error")
    return im


def _panel_d(ax, fig, name, T, R, th, r):
    z = _log10(_d_err(name, T, R), 1e-9)
    pretty = {"D_ggx_textbook": "textbook GGX D: cos²(α²−1)+1",
              "D_ggx": "cancellation-free GGX D: cos²α²+|n×h|²"}[name]
    _heat(ax, np.degrees(th), r, z, vmin=-9, vmax=0, title=f"{pretty}\nfloat32 (OpenCL) vs float64",
          xlabel="half-vector angle θ_h from the normal (degrees)", ylabel="roughness r (α = r²)", fig=fig,
          cbar_label="log10 relative error")
    x0 = np.log10(np.degrees(th[0])) + 0.15
    for rr, label in ((0.045, "r = 0.045 (Filament's floor)"), (0.01, "r = 0.01: α = 1e-4 (ALPHA_MIN)")):
        ax.axhline(np.log10(rr), color="w", lw=0.8, ls="--")
        ax.text(x0, np.log10(rr) + 0.03, label, color="w", fontsize=8, bbox=_BOX, va="bottom")
    e_peak = float(_d_err(name, np.array([[0.0]]), np.array([[0.045]]))[0, 0])
    ax.text(x0, np.log10(0.045) - 0.06, f"peak (θ_h = 0) error at r = 0.045: {e_peak:.1e}", color="w", fontsize=8,
            bbox=_BOX, va="top")


def _panel_seed(ax, fig, th, r, T, R):
    a = R * R
    z = _log10(_rel_change(ndf.D_ggx_seed(np.cos(T), a), ndf.D_ggx(np.cos(T), np.sin(T) ** 2, a)), 1e-9)
    _heat(ax, np.degrees(th), r, z, vmin=-9, vmax=0,
          title="seed's guard D = a²/max(π d², 0.001)\nrelative change vs unguarded (float64)",
          xlabel="half-vector angle θ_h from the normal (degrees)", ylabel="roughness r (α = r²)", fig=fig,
          cbar_label="log10 relative change", cmap="viridis")
    rc = (constants.SEED_D_DENOM_MIN / np.pi) ** 0.125
    ax.axhline(np.log10(rc), color="w", lw=0.8, ls="--")
    ax.text(np.log10(np.degrees(th[0])) + 0.15, np.log10(rc) + 0.03, f"r = {rc:.2f}: below it the peak is capped",
            color="w", fontsize=8, bbox=_BOX, va="bottom")


def _panel_vfast(ax, fig):
    c = np.logspace(-4, 0, 200)
    r = np.logspace(-2, 0, 120)
    NL = np.logspace(-4, 0, 81)
    z = np.zeros((r.size, c.size))
    for i, rr in enumerate(r):
        a = rr * rr
        L, V = np.meshgrid(NL, c, indexing="ij")
        e = geometry.V_smith_correlated_fast(L, V, a)
        x = geometry.V_smith_correlated(L, V, a)
        z[i] = (np.abs(e - x) / x).max(axis=0)
    _heat(ax, c, r, np.log10(np.maximum(z, 1e-6)), vmin=-4, vmax=0,
          title="fast V (Hammon 2017) vs exact height-correlated V\nworst over NoL, float64 (approximation)",
          xlabel="cos θ_o = n·v", ylabel="roughness r (α = r²)", fig=fig, cmap="viridis",
          cbar_label="log10 relative error")
    ax.axhline(np.log10(np.sqrt(0.05)), color="w", lw=0.8, ls="--")
    ax.text(-3.9, np.log10(np.sqrt(0.05)) + 0.02, "α = 0.05", color="w", fontsize=8, bbox=_BOX, va="bottom")


def _panel_fresnel_line(ax):
    c = np.logspace(-4, 0, 400)
    for ior in (1.33, 1.5, 2.0):
        f0 = ((ior - 1) / (ior + 1)) ** 2
        s = fresnel.F_schlick(c, [f0] * 3, [1.0] * 3)[:, 0]
        x = fresnel.F_dielectric(c, ior)
        ax.plot(c, 100 * (s - x) / x, lw=2 if ior == 1.5 else 1, label=f"ior {ior}" + (" (F0 = 0.04)" if ior == 1.5 else ""))
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xscale("log")
    ax.set_xlabel("cos θ = h·v")
    ax.set_ylabel("(Schlick − exact) / exact  [%]")
    ax.set_title("Schlick vs exact dielectric Fresnel\nfloat64 (approximation)", fontsize=11)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def _panel_fresnel_heat(ax, fig):
    c = np.logspace(-4, 0, 200)
    ior = np.linspace(1.05, 3.0, 120)
    C, N = np.meshgrid(c, ior)
    f0 = ((N - 1) / (N + 1)) ** 2
    s = f0 + (1 - f0) * (1 - C) ** 5
    x = fresnel.F_dielectric(C, N)
    _heat(ax, c, ior, np.log10(np.maximum(np.abs(s - x) / x, 1e-6)), vmin=-4, vmax=0,
          title="Schlick vs exact dielectric Fresnel\nover index of refraction", xlabel="cos θ = h·v",
          ylabel="index of refraction (ior)", fig=fig, cmap="viridis", cbar_label="log10 relative error",
          ylog=False)
    ax.axhline(1.5, color="w", lw=0.8, ls="--")
    ax.text(-3.9, 1.52, "ior 1.5 (F0 = 0.04)", color="w", fontsize=8, bbox=_BOX, va="bottom")


def write_heatmaps(out_dir, *, dpi: int = 110) -> list:
    """Write the stability figures (one PNG per comparison plus a combined panel) into ``out_dir``.

    Uses matplotlib's Agg ``Figure`` API (no pyplot state, no display needed).
    Returns the list of written paths.
    """
    from matplotlib.figure import Figure

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    th, r, T, R = _d_grid()
    written = []

    def save(fig, name):
        p = out / name
        tmp = p.with_name(f".{p.name}.tmp.png")
        fig.savefig(tmp, dpi=dpi)
        tmp.replace(p)
        written.append(p)

    fig = Figure(figsize=(13, 5), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    _panel_d(ax1, fig, "D_ggx_textbook", T, R, th, r)
    _panel_d(ax2, fig, "D_ggx", T, R, th, r)
    fig.suptitle("GGX D in float32: the textbook denominator cancels near the highlight", fontsize=13)
    save(fig, "stress_D_textbook_vs_cancellation_free.png")

    fig = Figure(figsize=(7, 5), layout="constrained")
    _panel_seed(fig.subplots(), fig, th, r, T, R)
    save(fig, "stress_D_seed_guard.png")

    fig = Figure(figsize=(7, 5), layout="constrained")
    _panel_vfast(fig.subplots(), fig)
    save(fig, "stress_V_fast_vs_exact.png")

    fig = Figure(figsize=(13, 5), layout="constrained")
    a1, a2 = fig.subplots(1, 2)
    _panel_fresnel_line(a1)
    _panel_fresnel_heat(a2, fig)
    save(fig, "stress_F_schlick_vs_exact.png")

    fig = Figure(figsize=(19, 10.5), layout="constrained")
    axs = fig.subplots(2, 3)
    _panel_d(axs[0, 0], fig, "D_ggx_textbook", T, R, th, r)
    _panel_d(axs[0, 1], fig, "D_ggx", T, R, th, r)
    _panel_seed(axs[0, 2], fig, th, r, T, R)
    _panel_vfast(axs[1, 0], fig)
    _panel_fresnel_line(axs[1, 1])
    _panel_fresnel_heat(axs[1, 2], fig)
    fig.suptitle("pbrviz stress: where float32 and approximations lose accuracy", fontsize=14)
    save(fig, "stress_panel.png")
    return written
