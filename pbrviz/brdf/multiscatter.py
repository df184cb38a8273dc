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
Gauss-Legendre rule (``method="gauss"``), shipped in ``data/ms_albedo.npz``
and compiled into the kernels as constants (``kernels/ms_tables.h``, generated
from the same arrays). Regenerate both with ``pbrviz tables`` (the check
``pbrviz tables --check`` recomputes a few entries and compares).

Grid: ``N_MU`` = 64 nodes uniform in x = sqrt(mu) (E changes fastest at
grazing angles), ``N_R`` = 64 nodes uniform in y = sqrt(r), perceptual
roughness r in [0, 1] (the knee of E at small r). Lookup: bilinear in
(x, y), indices clamped to the table
(:func:`ms_bilinear`, the twin of ``kernels/multiscatter.cl``). The node
mu = 0 holds E at mu = ``MU_NODE0`` (mu = 0 exactly is a direction in the
surface, where the integral is 0/0).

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
layered diffuse's F0', f90', F_ms and 1 / (pi (1 - Es_avg))) are computed here
in float64 and travel in the material row (:func:`ms_row`).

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
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ._util import f64

__all__ = ["ms_bilinear"]

#: table size: mu nodes (uniform in sqrt(mu)) and roughness nodes (uniform in r)
N_MU, N_R = 64, 64
#: where the mu = 0 node is evaluated (mu = 0 is in the surface: 0/0)
MU_NODE0 = 1.0e-4
#: Gauss-Legendre order of the table quadrature (directional_albedo "gauss"; the
#: error estimate compares with half the order): converged to ~1e-8 for mu >= 0.05
QUAD_SAMPLES = 2 * 64 * 64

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
#: the kernels' table codes (kernels/ms_tables.h MS_TABLE_*), 0 = no table
TABLE_CODES = {name: i + 1 for i, name in enumerate(VARIANTS)}

TABLE_FILE = "ms_albedo.npz"
HEADER_FILE = "ms_tables.h"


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


def _data_file() -> Path:
    from ..scene.builtin import data_dir

    return data_dir() / TABLE_FILE


@functools.lru_cache(maxsize=1)
def _load(path: str) -> dict:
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
    d = _load(str(_data_file()))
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


# ------------------------------------------------------------------ material row

#: what the material row carries for the compensations (pbrviz.brdf.compose.MAT)
ROW_FIELDS = ("ms_r", "ms_kc", "ms_f0", "ld_f0", "ld_f90", "ld_fms", "ld_norm")


def ms_row(model, material, p):
    """Fill the compensation fields of a material row ``p`` (float64, in place).

    Everything a kernel needs besides the E(mu, r) lookups, per material:
    ``ms_r`` the table's roughness coordinate, ``ms_kc`` = F_ms / (pi (1 - E_avg))
    (kulla-conty), ``ms_f0`` = F at normal incidence (scale), and for the
    layered diffuse the Schlick bound (F0', f90') of the dielectric Fresnel,
    its F_ms and 1 / (pi (1 - Es_avg)). Rows of models without compensation
    keep zeros there.
    """
    from ..constants import MS_ONE_MINUS_AVG_MIN
    from .compose import MAT, model_fresnel

    t = albedo_table(variant_of(model))
    r = max(material.roughness, model.min_roughness)
    p[MAT["ms_r"]] = r
    sr, sg = np.sqrt(r), np.sqrt(t.r)             # linear in sqrt(r): exact for the bilinear interpolant
    E_avg = float(np.interp(sr, sg, t.E_avg))
    B_avg = float(np.interp(sr, sg, t.B_avg))
    gl_x, gl_w = np.polynomial.legendre.leggauss(64)
    c = 0.5 * (gl_x + 1)
    w2 = 0.5 * gl_w * 2 * c                       # 2 ∫ F(c) c dc

    def fresnel_of(row):
        return model_fresnel(model, c, np.broadcast_to(row, (c.size, row.size)))

    def f_ms(F_avg, e_avg):
        return F_avg**2 * e_avg / (1.0 - F_avg * (1.0 - e_avg))

    F_avg = w2 @ fresnel_of(p)                    # (3,)
    if model.multiscatter == "kulla-conty":
        p[MAT["ms_kc"]] = f_ms(F_avg, E_avg) / (np.pi * max(1.0 - E_avg, MS_ONE_MINUS_AVG_MIN))
    if model.multiscatter == "scale":
        p[MAT["ms_f0"]] = model_fresnel(model, np.ones(1), p[None, :])[0]
    if model.diffuse != "layered":
        return p
    # the dielectric part's Fresnel (metallic 0) and a Schlick curve above it
    from ..models import material_params

    pd = material_params(model.replace(diffuse="lambert", multiscatter="none", name="_dielectric"),
                         material.replace(metallic=0.0))
    cc = np.linspace(1e-3, 1.0, 4000)
    Fd = np.max(model_fresnel(model, cc, np.broadcast_to(pd, (cc.size, pd.size))), axis=-1)
    f90 = float(np.max(model_fresnel(model, np.zeros(1), pd[None, :])))
    w = (1.0 - cc) ** 5
    f0 = float(np.max((Fd - f90 * w) / (1.0 - w)))
    f0 = min(max(f0, 0.0), 1.0)
    Fd_avg = float(np.max(w2 @ fresnel_of(pd)))
    fms_d = float(f_ms(Fd_avg, E_avg)) if model.multiscatter == "kulla-conty" else 0.0
    p[MAT["ld_f0"]], p[MAT["ld_f90"]], p[MAT["ld_fms"]] = f0, f90, fms_d

    def Es(mu):
        cE = ms_bilinear(one_minus_E(t.variant), mu, r)
        B = ms_bilinear(t.B, mu, r)
        return layered_spec_albedo(model, cE, B, f0, f90, fms_d)

    Es_avg = float(hemi_average(Es)) if model.multiscatter == "scale" else \
        f0 * (E_avg - B_avg) + f90 * B_avg + fms_d * (1.0 - E_avg)
    p[MAT["ld_norm"]] = 1.0 / (np.pi * max(1.0 - Es_avg, MS_ONE_MINUS_AVG_MIN))
    return p


def one_minus_E(variant):
    """1 - E of a variant's table, float64 (what the kernels interpolate: accurate
    where E is close to 1, as the compensations need)."""
    return _one_minus_E(str(_data_file()), variant)


@functools.lru_cache(maxsize=None)
def _one_minus_E(path, variant):
    return clamped_one_minus(albedo_table(variant).E)


def clamped_one_minus(E):
    """max(1 - E, 0): a lobe that gains energy somewhere (VTK's cosine clamps give
    E up to 1 + 5e-5 at grazing views of a mirror) gets no compensation there,
    so every compensated lobe stays >= 0."""
    return np.maximum(1.0 - np.asarray(E, dtype=np.float64), 0.0)


def scale_factor(cE):
    """1/E - 1 computed as (1 - E) / max(E, MS_E_MIN) from cE = 1 - E."""
    from ..constants import MS_E_MIN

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


# ------------------------------------------------------------------ generation

def variant_model(name):
    """The model whose white furnace a table holds: the variant's lobe, Schlick F
    with f90 = 1 (so F0 = 1 gives E and F0 = 0 gives B), no diffuse."""
    from ..models import BRDFModel

    return BRDFModel(f"ms-table-{name}", F="schlick", f90="one", diffuse="none", **VARIANTS[name])


def compute_entries(name, mu, r, *, samples=QUAD_SAMPLES):
    """E, B and their error at the nodes mu (M,) x r (R,), float64, by
    :func:`pbrviz.directional_albedo` (method "gauss", numpy backend).

    One material per roughness, base colour (1, 0, 0), metallic 1: channel 0
    has F = 1 (E), channel 1 has F = (1 - v.h)^5 (B).
    """
    from ..evaluate import directional_albedo
    from ..models import Material

    m = variant_model(name)
    mu_eval = np.maximum(np.asarray(mu, dtype=np.float64), MU_NODE0)
    E = np.empty((len(mu_eval), len(r)))
    B = np.empty_like(E)
    err = np.empty_like(E)
    for j, rj in enumerate(r):
        mat = Material(base_color=(1.0, 0.0, 0.0), metallic=1.0, roughness=float(rj))
        res = directional_albedo(m, mat, mu_eval, samples=samples, method="gauss")
        E[:, j], B[:, j] = res.E[:, 0], res.E[:, 1]
        err[:, j] = np.maximum(res.error[:, 0], res.error[:, 1])
    return E, B, err


def averages(E):
    """2 ∫ E(mu, r_j) mu dmu of the interpolant in x = sqrt(mu), (N_R,)."""
    r = r_grid()
    return np.array([hemi_average(lambda mu, j=j: ms_bilinear(E, mu, np.full_like(mu, r[j])))
                     for j in range(N_R)])


def e_average(E):
    """E_avg(r_j) = 1 - 2 ∫ max(1 - E, 0) mu dmu: the average the compensations
    integrate to (they use the clamped 1 - E, :func:`clamped_one_minus`)."""
    return 1.0 - averages(clamped_one_minus(E))


def compute_table(name, *, samples=QUAD_SAMPLES, progress=None) -> dict:
    """All arrays of one variant, as stored in ``data/ms_albedo.npz``."""
    mu, r = mu_grid(), r_grid()
    E = np.empty((N_MU, N_R))
    B = np.empty_like(E)
    err = np.empty_like(E)
    for j in range(N_R):
        E[:, j:j + 1], B[:, j:j + 1], err[:, j:j + 1] = compute_entries(name, mu, r[j:j + 1], samples=samples)
        if progress:
            progress(j + 1, N_R)
    return {f"{name}/E": E, f"{name}/B": B, f"{name}/E_avg": e_average(E), f"{name}/B_avg": averages(B),
            f"{name}/error": err}


def _cl_float(v) -> str:
    """An OpenCL float literal, 8 significant digits (the table is good to ~1e-8)."""
    t = f"{float(v):.8g}"
    return (t if ("." in t or "e" in t) else t + ".0") + "f"


def header_text(arrays: dict) -> str:
    """``kernels/ms_tables.h``: the tables as float32 constants, one variant compiled in."""
    L = ["/* ms_tables.h -- GENERATED by `pbrviz tables` from data/ms_albedo.npz; do not edit.",
         " *",
         " * The directional albedo tables of pbrviz.brdf.multiscatter as float32",
         " * constants: MS_1ME = 1 - E (E: F = 1) and MS_B (F = (1 - v.h)^5), row-major (mu, r),",
         f" * {N_MU} mu nodes uniform in sqrt(mu), {N_R} roughness nodes uniform in sqrt(r).",
         " * MODEL_MS_TABLE (a -D define from BRDFModel.cl_defines) picks the variant. */",
         "#ifndef PBRVIZ_MS_TABLES_H", "#define PBRVIZ_MS_TABLES_H",
         f"#define MS_N_MU {N_MU}", f"#define MS_N_R {N_R}"]
    for name, code in TABLE_CODES.items():
        L.append(f"#define MS_TABLE_{name.upper().replace('-', '_')} {code}")
    for k, (name, code) in enumerate(TABLE_CODES.items()):
        L.append(("#if" if k == 0 else "#elif") + f" MODEL_MS_TABLE == MS_TABLE_{name.upper().replace('-', '_')}")
        for tab in ("1ME", "B"):   # 1 - E: the compensations use it, accurate near E = 1
            a = np.asarray(arrays[f"{name}/{'E' if tab == '1ME' else 'B'}"], dtype=np.float64)
            vals = (clamped_one_minus(a) if tab == "1ME" else a).astype(np.float32).ravel()
            L.append(f"constant float MS_{tab}[{vals.size}] = {{")
            for i in range(0, vals.size, 8):
                L.append("    " + ", ".join(_cl_float(v) for v in vals[i:i + 8]) + ",")
            L.append("};")
    L += ["#else", '#error "MODEL_MS_TABLE names no table of ms_tables.h"', "#endif", "#endif", ""]
    return "\n".join(L)


def write_tables(*, data_dir=None, kernel_dir=None, variants=None, samples=QUAD_SAMPLES, progress=None):
    """Compute the tables and write ``ms_albedo.npz`` and ``ms_tables.h``.

    ``variants`` (default all) are recomputed; the others are kept from the
    existing file. Returns the two paths.
    """
    from .. import kernel_source
    from ..atomic import write_atomic
    from ..scene.builtin import data_dir as ddir

    data_dir = Path(data_dir) if data_dir is not None else ddir()
    kernel_dir = Path(kernel_dir) if kernel_dir is not None else kernel_source.kernel_dir()
    names = list(VARIANTS) if variants is None else list(variants)
    for n in names:
        if n not in VARIANTS:
            raise ValueError(f"unknown albedo table variant {n!r}; the variants are: {', '.join(VARIANTS)}")
    path = data_dir / TABLE_FILE
    arrays = dict(_load(str(path))) if path.is_file() else {}
    arrays["mu"], arrays["r"] = mu_grid(), r_grid()
    for k, n in enumerate(names):
        arrays.update(compute_table(n, samples=samples,
                                    progress=(lambda i, tot, k=k, n=n: progress(k * tot + i, len(names) * tot, n))
                                    if progress else None))
    missing = [n for n in VARIANTS if f"{n}/E" not in arrays]
    if missing:
        raise ValueError(f"no table yet for {', '.join(missing)}: compute them too (variants=None)")
    import io

    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    data = buf.getvalue()
    write_atomic(path, lambda tmp: Path(tmp).write_bytes(data))
    _load.cache_clear()
    return path, write_header(data_dir=data_dir, kernel_dir=kernel_dir)


def write_header(*, data_dir=None, kernel_dir=None):
    """Write ``kernels/ms_tables.h`` from ``data/ms_albedo.npz`` (no quadrature)."""
    from .. import kernel_source
    from ..atomic import write_atomic
    from ..scene.builtin import data_dir as ddir

    data_dir = Path(data_dir) if data_dir is not None else ddir()
    kernel_dir = Path(kernel_dir) if kernel_dir is not None else kernel_source.kernel_dir()
    text = header_text(_load(str(data_dir / TABLE_FILE)))
    return write_atomic(kernel_dir / HEADER_FILE, lambda tmp: Path(tmp).write_text(text))


def check_tables(*, n_points=6, seed=0):
    """Recompute ``n_points`` random shipped entries per variant; the largest
    difference and the largest of their quadrature error estimates (float64)."""
    rng = np.random.default_rng(seed)
    worst, err = 0.0, 0.0
    for name in VARIANTS:
        t = albedo_table(name)
        for _ in range(n_points):
            i, j = int(rng.integers(0, N_MU)), int(rng.integers(0, N_R))
            E, B, e = compute_entries(name, t.mu[i:i + 1], t.r[j:j + 1])
            worst = max(worst, abs(E[0, 0] - t.E[i, j]), abs(B[0, 0] - t.B[i, j]))
            err = max(err, float(e[0, 0]))
    return worst, err


#: the white-furnace grid of pbrviz tables --furnace: r and mu in [0.05, 1]
FURNACE_R = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
FURNACE_MU = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


def white_furnace(*, presets=None, modes=("none", "kulla-conty", "scale"), backend="numpy",
                  rs=FURNACE_R, mus=FURNACE_MU, samples=2 * 48 * 48):
    """max |E(mu) - 1| over the grid for each microfacet preset and compensation.

    E by :func:`pbrviz.directional_albedo` (``method="gauss"``, error ~1e-7)
    with F = 1 and no diffuse (the white furnace). Returns
    ``{preset: {mode: (max |E - 1|, r, mu)}}``; for ``"none"`` it is the
    single-scattering loss.

    Examples
    --------
    >>> wf = white_furnace(presets=["exact"], modes=["kulla-conty"], rs=[1.0], mus=[1.0])
    >>> wf["exact"]["kulla-conty"][0] < 2e-3
    True
    """
    from ..evaluate import directional_albedo
    from ..models import MODELS, Material, model as get_model

    names = [n for n in (presets or MODELS) if get_model(n).kind == "microfacet"]
    out = {}
    for name in names:
        out[name] = {}
        for mode in modes:
            m = get_model(name).replace(F="one", diffuse="none", multiscatter=mode)
            worst = (0.0, None, None)
            for r in rs:
                res = directional_albedo(m, Material(base_color=1.0, metallic=1.0, roughness=r), list(mus),
                                         samples=samples, method="gauss", backend=backend)
                d = np.abs(res.E[:, 0] - 1.0)
                k = int(np.argmax(d))
                if d[k] >= worst[0]:
                    worst = (float(d[k]), float(r), float(mus[k]))
            out[name][mode] = worst
    return out


def main(argv=None) -> int:
    """``python -m pbrviz.brdf.multiscatter`` (also ``pbrviz tables``): regenerate
    or check the albedo tables."""
    import argparse
    import time

    ap = argparse.ArgumentParser(
        prog="python -m pbrviz.brdf.multiscatter",
        description="Compute the energy-compensation albedo tables E(mu, r), B(mu, r) in float64 "
                    "(directional_albedo, method 'gauss') and write data/ms_albedo.npz and "
                    "kernels/ms_tables.h; or check the shipped ones.",
        epilog="example: python -m pbrviz.brdf.multiscatter --check")
    ap.add_argument("--check", action="store_true",
                    help="recompute a few random entries per variant and compare (quick); writes nothing")
    ap.add_argument("--header", action="store_true", help="only rewrite kernels/ms_tables.h from the .npz")
    ap.add_argument("--variants", default=None,
                    help=f"comma-separated variants to recompute (default all: {','.join(VARIANTS)})")
    a = ap.parse_args(argv)
    if a.check:
        worst, err = check_tables()
        print(f"max |recomputed - shipped| = {worst:.2e} (quadrature error estimate <= {err:.2e})")
        return 0 if worst <= 1e-9 else 1
    if a.header:
        print(f"wrote {write_header()}")
        return 0
    names = None if a.variants is None else [v.strip() for v in a.variants.split(",") if v.strip()]
    t0 = time.perf_counter()

    def progress(i, n, name):
        if i % 16 == 0 or i == n:
            print(f"  {name}: {i}/{n} roughness columns, {time.perf_counter() - t0:.0f} s", flush=True)

    for p in write_tables(variants=names, progress=progress):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
