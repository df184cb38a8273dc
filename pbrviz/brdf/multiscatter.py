"""Multiple-scattering energy compensation: the albedo tables and their lookup.

Single-scattering microfacet BRDFs lose the light that bounces more than once
between microfacets: with F = 1 the directional albedo E(mu) falls below 1
(to 1 - ln 2 = 0.307 at r = 1, mu = 1). pbrviz tabulates, per *specular
variant* (the choices that shape the single-scattering lobe: D, G, what G
receives, the denominator and the horizon rule),

* ``E(mu, r)``: the directional albedo with F = 1 (the white furnace),
* ``B(mu, r)``: the same with F = (1 - v.h)^5, so that a Schlick Fresnel
  F0 + (f90 - F0)(1 - v.h)^5 has albedo F0 (E - B) + f90 B (the split-sum
  factors A = E - B and B of Karis 2013),
* ``E_avg(r) = 2 ∫ E mu dmu`` and ``B_avg(r)``, integrated from the
  interpolated table itself (so the compensation integrates to exactly
  1 - E(mu) of the table),

computed in float64 by :func:`pbrviz.directional_albedo` with its converged
Gauss-Legendre rule (``method="gauss"``, :mod:`pbrviz.energy_tables`) and
shipped in ``data/ms_albedo.npz``. A program that compensates gets its
variant's 1 - E and B as float32 constants when it is built
(:func:`pbrviz.kernel_source.ms_tables_source`, from the same arrays); other
programs carry no table. Regenerate the file with ``pbrviz tables`` (the check
``pbrviz tables --check`` recomputes a few entries and compares).

Grid: ``N_MU`` = 64 nodes uniform in x = sqrt(mu) (E changes fastest at
grazing angles), ``N_R`` = 64 nodes uniform in y = sqrt(r), perceptual
roughness r in [0, 1] (the knee of E at small r). Lookup: bilinear in
(x, y), indices clamped to the table
(:func:`ms_bilinear`, the twin of ``kernels/multiscatter.cl``). The node
mu = 0 holds E at mu = ``MU_NODE0`` (mu = 0 exactly is a direction in the
surface, where the integral is 0/0).

A material's roughness is fixed, so the shading kernels do the roughness step
once per material, on the host: the material row of a compensated model holds
its curve, 1 - E (and B, for the layered diffuse under a compensated lobe; under
an uncompensated one the layered diffuse's 1 - Es alone, :func:`curve_step`) at the
``N_MU`` mu nodes interpolated to its roughness (:func:`table_column`, :func:`row_length`), and a
lookup lerps between two nodes of it (:func:`curve_lerp`; brdf.cl's
``ms_curve``): the same interpolant as the bilinear lookup (equal to ~1e-16 in
float64), two loads per pixel instead of four and no roughness arithmetic.

The compensations (``BRDFModel.multiscatter``; ``diffuse="layered"``):

* ``"kulla-conty"`` (Kulla & Conty 2017, "Revisiting Physically Based Shading
  at Imageworks"): adds f_ms = F_ms (1 - E(mu_o))(1 - E(mu_i)) / (pi (1 - E_avg)),
  F_ms = F_avg^2 E_avg / (1 - F_avg (1 - E_avg)), F_avg = 2 ∫ F(mu) mu dmu
  per channel (1 for F = 1). Reciprocal; its albedo is F_ms (1 - E(mu_o)).
* ``"scale"`` (Fdez-Agüera 2019; Filament's ``energyCompensation``): the
  specular lobe times 1 + F0 (1 / E(mu_o) - 1), F0 = the model's F at
  normal incidence. Not reciprocal (it depends on mu_o only).
* ``diffuse="layered"`` (Kulla & Conty 2017's layering; Filament weights its
  IBL diffuse by 1 - E_spec the same way): Lambert under the specular layer,
  (1 - metallic) albedo / pi * (1 - Es(mu_o))(1 - Es(mu_i)) / (1 - Es_avg),
  Es the albedo of the dielectric specular lobe (with its compensation).
  Es uses a Schlick bound F0' + (f90' - F0')(1 - c)^5 >= the model's
  dielectric Fresnel (F0' fitted on the host), so the total never exceeds 1.

Per-material numbers (the r coordinate, F_ms / (pi (1 - E_avg)), F0, the
layered diffuse's F0', f90', F_ms and 1 / (pi (1 - Es_avg))) are computed in
float64 with the material row (:func:`pbrviz.models.material_params`).

Examples
--------
>>> from pbrviz.brdf import multiscatter as ms
>>> t = ms.albedo_table("exact")
>>> t.E.shape, t.E_avg.shape
((64, 64), (64,))
>>> round(float(ms.ms_bilinear(t.E, 1.0, 1.0)), 4)      # 1 - ln 2
0.3069
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from ..paths import data_dir
from ._util import f64
from ..constants import MS_E_MIN

__all__ = ["ms_bilinear"]

#: table size: mu nodes (uniform in sqrt(mu)) and roughness nodes (uniform in r)
N_MU, N_R = 64, 64
#: where the mu = 0 node is evaluated (mu = 0 is in the surface: 0/0)
MU_NODE0 = 1.0e-4

#: the specular variants with a shipped table: name -> the BRDFModel choices
#: that shape the single-scattering lobe (everything else leaves E unchanged)
VARIANT_KEYS = ("D", "G", "alpha_g", "denominator", "horizon")
VARIANTS = {
    "exact": dict(D="ggx", G="smith-separable", alpha_g="alpha", denominator="exact", horizon="zero"),
    "correlated": dict(D="ggx", G="smith-correlated", alpha_g="alpha", denominator="exact", horizon="zero"),
    "filament": dict(D="ggx", G="smith-correlated", alpha_g="alpha", denominator="exact", horizon="filament"),
    "learnopengl": dict(D="ggx", G="schlick-ggx", alpha_g="k-direct", denominator="seed", horizon="seed"),
    "vtk": dict(D="ggx", G="vtk", alpha_g="roughness", denominator="exact", horizon="vtk"),
}
#: the kernels' table codes (-D MODEL_MS_TABLE, BRDFModel.cl_defines), 0 = no table
TABLE_CODES = {name: i + 1 for i, name in enumerate(VARIANTS)}

#: the shipped tables, in pbrviz.paths.data_dir()
TABLE_FILE = "ms_albedo.npz"


class AlbedoTable(NamedTuple):
    """One variant's tables: grids, E and B (N_MU, N_R), E_avg and B_avg (N_R,).

    ``E[i, j]`` is the albedo at mu = ``mu[i]`` (x = sqrt(mu) uniform) and
    roughness ``r[j]``; ``error`` bounds the quadrature error of E and B.
    """

    variant: str
    mu: np.ndarray
    r: np.ndarray
    E: np.ndarray
    B: np.ndarray
    E_avg: np.ndarray
    B_avg: np.ndarray
    error: np.ndarray


def mu_grid() -> np.ndarray:
    """The table's mu nodes: x = sqrt(mu) uniform on [0, 1] (node 0 is mu = 0)."""
    return np.linspace(0.0, 1.0, N_MU) ** 2


def r_grid() -> np.ndarray:
    """The table's roughness nodes: sqrt(r) uniform on [0, 1] (E's knee at small
    roughness and grazing angles needs them dense there)."""
    return np.linspace(0.0, 1.0, N_R) ** 2


def variant_of(model) -> str:
    """The shipped table variant matching ``model``'s specular lobe, or ValueError.

    Examples
    --------
    >>> import pbrviz
    >>> variant_of(pbrviz.model("learnopengl"))
    'learnopengl'
    """
    if model.kind != "microfacet":
        raise ValueError(f"BRDFModel multiscatter={model.multiscatter!r}, diffuse={model.diffuse!r}: energy "
                         f"compensation and the layered diffuse apply to microfacet models only, "
                         f"not kind={model.kind!r}")
    key = {k: getattr(model, k) for k in VARIANT_KEYS}
    for name, v in VARIANTS.items():
        if v == key:
            return name
    have = "; ".join(f"{n} ({', '.join(f'{k}={v[k]}' for k in VARIANT_KEYS)})" for n, v in VARIANTS.items())
    raise ValueError(f"no albedo table for {', '.join(f'{k}={key[k]}' for k in VARIANT_KEYS)} "
                     f"(energy compensation needs one); the tables are: {have}")


def tables_key():
    """The table file and when it was written (ns): what keeps anything read
    from it (here, the kernels' source) keys by this, so a rewrite is seen."""
    path = data_dir() / TABLE_FILE
    return str(path), path.stat().st_mtime_ns


@functools.lru_cache(maxsize=1)
def _load(path: str, stamp) -> dict:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def albedo_table(variant) -> AlbedoTable:
    """The shipped albedo tables of a variant (a name of :data:`VARIANTS` or a model).

    This is the API for other energy-aware code (e.g. split-sum image-based
    lighting with compensation): ``E = ms_bilinear(t.E, mu, r)`` is the
    kernels' lookup; ``1 + F0 (1/E - 1)`` the scale compensation.

    Examples
    --------
    >>> t = albedo_table("filament")
    >>> bool(t.E.min() >= 0 and t.E.max() <= 1 + 1e-6)
    True
    """
    name = variant if isinstance(variant, str) else variant_of(variant)
    if name not in VARIANTS:
        raise ValueError(f"unknown albedo table variant {name!r}; the variants are: {', '.join(VARIANTS)}")
    d = _load(*tables_key())
    return AlbedoTable(name, d["mu"], d["r"], d[f"{name}/E"], d[f"{name}/B"], d[f"{name}/E_avg"],
                       d[f"{name}/B_avg"], d[f"{name}/error"])


def ms_bilinear(t, mu, r):
    """Bilinear lookup of a (N_MU, N_R) table at (mu, r); twin of multiscatter.cl.

    x = sqrt(mu) and y = sqrt(r) (each clamped to [0, 1], NaN to 0) are
    scaled to node units; the cell index is clamped so mu = 1 and r = 1 use the
    last cell with weight 1.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(N_MU * N_R, dtype=float).reshape(N_MU, N_R)
    >>> bool(ms_bilinear(t, 1.0, 1.0) == t[-1, -1])
    True
    """
    t = np.asarray(t, dtype=np.float64)
    mu, r = f64(mu), f64(r)
    x = np.sqrt(np.fmin(np.fmax(mu, 0.0), 1.0)) * (N_MU - 1)   # fmax/fmin: NaN -> 0
    y = np.sqrt(np.fmin(np.fmax(r, 0.0), 1.0)) * (N_R - 1)
    x0 = np.minimum(np.floor(x), N_MU - 2)
    y0 = np.minimum(np.floor(y), N_R - 2)
    tx, ty = x - x0, y - y0
    i, j = x0.astype(np.int64), y0.astype(np.int64)
    e00, e01, e10, e11 = t[i, j], t[i, j + 1], t[i + 1, j], t[i + 1, j + 1]
    a = e00 + (e01 - e00) * ty          # OpenCL mix(a, b, t) = a + (b - a) t
    b = e10 + (e11 - e10) * ty
    return (a + (b - a) * tx).astype(mu.dtype)


# ------------------------------------------------------------------ per-material curves

#: where a compensated model's material row holds its E(mu) curve (after the 36 fields)
CURVE_AT = 36


def curve_step(model) -> int:
    """Floats per mu node of a row's curve: 1 - E, and B beside it for the layered diffuse
    under a compensated lobe. Under the uncompensated lobe the layered diffuse needs
    only 1 - Es = 1 - F0' (E - B) - f90' B (:func:`es_curve`), affine in the two
    curves, so the row holds that one curve (its lerp is the lerps' 1 - Es exactly).

    Examples
    --------
    >>> import pbrviz
    >>> m = pbrviz.model("exact").replace(diffuse="layered")
    >>> curve_step(pbrviz.model("exact")), curve_step(m), curve_step(m.replace(multiscatter="scale"))
    (1, 1, 2)
    """
    return 2 if model.diffuse == "layered" and model.multiscatter != "none" else 1


def es_curve(model, cE, B, f0, f90):
    """1 - Es at the nodes for the layered diffuse under an uncompensated lobe: the one
    curve its rows carry (:func:`curve_step`), from the 1 - E and B curves ``cE``, ``B``.

    Examples
    --------
    >>> import pbrviz
    >>> # E = 0.75, B = 0.0625: Es = 0.04 (0.75 - 0.0625) + 0.0625
    >>> round(float(es_curve(pbrviz.model("exact").replace(diffuse="layered"), 0.25, 0.0625, 0.04, 1.0)), 4)
    0.91
    """
    return 1.0 - layered_spec_albedo(model, cE, B, f0, f90, 0.0)


def row_length(model) -> int:
    """Floats in a material row of ``model``: 36, plus the curve (N_MU nodes) where it compensates.

    Examples
    --------
    >>> import pbrviz
    >>> m = pbrviz.model("learnopengl")
    >>> row_length(m), row_length(m.replace(multiscatter="kulla-conty")), row_length(m.replace(diffuse="layered"))
    (36, 100, 100)
    >>> row_length(m.replace(diffuse="layered", multiscatter="kulla-conty"))   # 1 - E and B
    164
    """
    return CURVE_AT + (N_MU * curve_step(model) if model.uses_albedo_table else 0)


def table_column(t, r):
    """A (N_MU, N_R) table interpolated in roughness at ``r``: (N_MU,) float64.

    Step one of :func:`ms_bilinear` (linear in y = sqrt(r), the same clamps), so
    lerping this column in x = sqrt(mu) between its nodes is the bilinear lookup
    itself: a material's curve reproduces the 2D table's interpolant exactly.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.random.default_rng(0).random((N_MU, N_R))
    >>> mu = np.linspace(0.0, 1.0, 7)
    >>> c = table_column(t, 0.3)
    >>> bool(np.allclose(curve_lerp(c, mu), ms_bilinear(t, mu, np.full(7, 0.3)), rtol=0, atol=1e-15))
    True
    """
    t = np.asarray(t, dtype=np.float64)
    y = np.sqrt(np.fmin(np.fmax(float(r), 0.0), 1.0)) * (N_R - 1)
    y0 = min(np.floor(y), N_R - 2)
    j, ty = int(y0), y - y0
    return t[:, j] + (t[:, j + 1] - t[:, j]) * ty          # OpenCL mix(a, b, t) = a + (b - a) t


def curve_cell(mu):
    """The cell index and weight of cosines ``mu`` on the curve's nodes (x = sqrt(mu)
    uniform; mu clamped to [0, 1], NaN to 0): brdf.cl's ms_curve arithmetic.

    Examples
    --------
    >>> i, t = curve_cell([0.0, 0.25, 1.0, float("nan")])     # x = 0, 31.5, 63 (the last cell), 0
    >>> i.tolist(), t.tolist()
    ([0, 31, 62, 0], [0.0, 0.5, 1.0, 0.0])
    """
    mu = f64(mu)
    x = np.sqrt(np.fmin(np.fmax(mu, 0.0), 1.0)) * (N_MU - 1)
    i = np.minimum(x.astype(np.int64), N_MU - 2)              # x >= 0: truncation is floor
    return i, x - i.astype(x.dtype)


def curve_lerp(c, mu):
    """A curve ``c`` (..., N_MU) of node values lerped at ``mu`` (...,): c_i + (c_{i+1} - c_i) t.

    Examples
    --------
    >>> import numpy as np
    >>> c = np.linspace(0.0, 1.0, N_MU)                      # linear in x = sqrt(mu)
    >>> curve_lerp(c, [0.0, 0.25, 1.0]).tolist()
    [0.0, 0.5, 1.0]
    """
    mu = f64(mu)
    c = np.asarray(c, dtype=mu.dtype)
    i, tx = curve_cell(mu)
    c = np.broadcast_to(c, np.shape(tx) + c.shape[-1:])
    c0 = np.take_along_axis(c, i[..., None], axis=-1)[..., 0]
    c1 = np.take_along_axis(c, i[..., None] + 1, axis=-1)[..., 0]
    return c0 + (c1 - c0) * tx


# ------------------------------------------------------------------ averages

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)


def _cell_points():
    """Points and weights of 2 ∫_0^1 g(mu) mu dmu = 4 ∫_0^1 g(x^2) x^3 dx, 8-point
    Gauss-Legendre per table cell in x (exact for the interpolant's polynomials)."""
    edges = np.linspace(0.0, 1.0, N_MU)
    a, b = edges[:-1, None], edges[1:, None]
    x = 0.5 * (b - a) * (_GL_X + 1) + a
    w = 0.5 * (b - a) * _GL_W * 4 * x**3
    return (x * x).ravel(), w.ravel()


def hemi_average(fn):
    """2 ∫_0^1 fn(mu) mu dmu for a function of mu given on the table's cells."""
    mu, w = _cell_points()
    return np.tensordot(w, fn(mu), axes=(0, 0))


# ------------------------------------------------------------------ the compensations

def one_minus_E(variant):
    """1 - E of a variant's table, float64 (what the kernels interpolate: accurate
    where E is close to 1, as the compensations need)."""
    return _one_minus_E(tables_key(), variant)


@functools.lru_cache(maxsize=16)
def _one_minus_E(key, variant):
    return clamped_one_minus(albedo_table(variant).E)


def clamped_one_minus(E):
    """max(1 - E, 0): a lobe that gains energy somewhere (VTK's cosine clamps give
    E up to 1 + 5e-5 at grazing views of a mirror) gets no compensation there,
    so every compensated lobe stays >= 0."""
    return np.maximum(1.0 - np.asarray(E, dtype=np.float64), 0.0)


def scale_factor(cE):
    """1/E - 1 computed as (1 - E) / max(E, MS_E_MIN) from cE = 1 - E."""
    return cE / np.maximum(1.0 - cE, MS_E_MIN)


def layered_spec_albedo(model, cE, B, f0, f90, fms):
    """The dielectric specular albedo the layered diffuse sits under (the
    kernel's static ms_layered_spec): F0' (E - B) + f90' B with E = 1 - cE,
    plus the compensation of ``model.multiscatter``."""
    Es = f0 * ((1.0 - cE) - B) + f90 * B
    if model.multiscatter == "kulla-conty":
        return Es + fms * cE
    if model.multiscatter == "scale":
        return Es * (1.0 + f0 * scale_factor(cE))
    if model.multiscatter == "none":
        return Es
    raise ValueError(f"unknown multiscatter {model.multiscatter!r}")
