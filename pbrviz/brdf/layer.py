"""Layers on the base lobe: anisotropy conventions (and, below, clear coat and sheen).

Anisotropy: a material's ``anisotropy`` a and ``anisotropy_rotation`` (turns,
counter-clockwise about n from the tangent, as VTK and glTF rotate it) become
the GGX widths (at, ab) along the rotated tangent and the bitangent by one of
three conventions (:data:`ANISOTROPY_CONVENTIONS`), each what its renderer does:

* ``filament`` (Kulla & Conty 2017, "Revisiting Physically Based Shading at
  Imageworks"; Filament's ``anisotropicLobe``): at = max(alpha (1 + a), m),
  ab = max(alpha (1 - a), m), m = 0.045^2 (Filament's MIN_ROUGHNESS), a in [-1, 1];
* ``gltf`` (KHR_materials_anisotropy): at = mix(alpha, 1, a^2), ab = alpha,
  a (the strength) in [0, 1];
* ``vtk`` (vtkOpenGLPolyDataMapper, after Burley 2012 / OSPRay): aspect =
  sqrt(1 - 0.9 a), at = max(alpha / aspect, 0.001), ab = max(alpha aspect, 0.001),
  a in [0, 1].

a = 0 gives at = ab = alpha exactly in every convention.

Clear coat (``clearcoat`` choice of the model): an isotropic GGX lobe of the
coat's roughness on top of the base, Fresnel from the coat's IOR (Schlick,
f90 = 1), the base attenuated by what the coat reflects:

* ``filament`` (Filament's ``surfaceShading``): f = f_base (1 - Fc) + D V_kelemen Fc,
  Fc = c F_schlick(f0_c, 1, l.h); the base's F0 re-derived for an interface
  under the coat (the exact form of Filament's ``f0ClearCoatToSurface``), mixed by c;
* ``gltf`` (KHR_materials_clearcoat's ``fresnel_coat``): f = f_base (1 - c Fr) +
  c Fr D V, Fr = F_schlick(f0_c, 1, n.v) at the coat normal, V height-correlated Smith;
* ``vtk`` (vtkOpenGLPolyDataMapper): coat = c D V_vtk F_c (VTK's own D and V, V
  with alpha = r as in its base), Fc = c F_c, base diffuse x (1 - Fc), base
  specular x (1 - Fc)^2, both x mix(1, coat colour, c); the dielectric base F0
  mixed by c toward the base-to-coat interface's ((ior - ior_c)/(ior + ior_c))^2.

Sheen (``sheen`` choice): the Charlie distribution (Estevez & Kulla 2017) with
Filament's Neubelt visibility and base scaling 1 - max(sheen) E(n.v)
(``filament``), or glTF's Charlie visibility and min over both directions
(``gltf``); E(mu, r) is the sheen's directional albedo, tabulated in float64
(``data/sheen_albedo.npz``, :mod:`pbrviz.energy_tables`).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..constants import (ALPHA_MIN, FILAMENT_MIN_NOV, FILAMENT_MIN_ROUGHNESS, INV_PI, LEN2_MIN,
                         VTK_DOT_MIN)
from ..paths import data_dir
from . import compose, fresnel, geometry, ndf
from ._util import f64, sq
from .compose import MAT
from .multiscatter import ms_bilinear

__all__ = ["ANISOTROPY_CONVENTIONS", "ANISOTROPY_RANGE", "anisotropic_alphas", "rotated_tangent",
           "LAYER", "LAYER_STRIDE", "layer_rows", "f0_under_coat", "SHEEN_VARIANTS", "SHEEN_TABLE_FILE",
           "SHEEN_TABLE_CODES", "sheen_albedo", "V_kelemen", "D_charlie", "V_neubelt", "Lambda_charlie",
           "V_charlie", "eval_layered"]
#: the twins of kernels/layer.cl (pbrviz.brdf exports them)
TWINS = ("V_kelemen", "D_charlie", "V_neubelt", "Lambda_charlie", "V_charlie", "eval_layered")

# layer row layout: the same numbers as kernels/layer.cl LAY_*. aniso is the
# material's anisotropy (0: the isotropic D and G of the model, bit for bit);
# coat_g is what the coat's G takes (alpha, or r for VTK's visibility);
# sheen_r is the sheen albedo table's roughness coordinate.
LAYER_STRIDE = 20
LAYER = dict(aniso=0, at=1, ab=2, rot_c=3, rot_s=4, coat=5, coat_alpha=6, coat_g=7, coat_f0=8,
             coat_tint=slice(9, 12), sheen_color=slice(12, 15), sheen_alpha=15, sheen_max=16,
             sheen_r=17)  # 18, 19: padding

#: the anisotropy conventions, in the order BRDFModel.options lists them
ANISOTROPY_CONVENTIONS = ("filament", "gltf", "vtk")
#: the range of ``anisotropy`` each convention defines
ANISOTROPY_RANGE = {"filament": (-1.0, 1.0), "gltf": (0.0, 1.0), "vtk": (0.0, 1.0)}

_FILAMENT_MIN_ALPHA = FILAMENT_MIN_ROUGHNESS ** 2  # Filament's MIN_ROUGHNESS (0.045^2)
_VTK_MIN_ALPHA = 0.001                              # VTK's max(r2 / aspect, 0.001)


def anisotropic_alphas(alpha: float, anisotropy: float, convention: str) -> tuple[float, float]:
    """The GGX widths (at, ab) along the tangent and the bitangent, float64.

    Parameters
    ----------
    alpha : float
        The isotropic width (roughness², as the model's row holds it).
    anisotropy : float
        In the convention's range (:data:`ANISOTROPY_RANGE`).
    convention : {"filament", "gltf", "vtk"}

    Examples
    --------
    >>> anisotropic_alphas(0.25, 0.5, "filament")       # alpha (1 +- a)
    (0.375, 0.125)
    >>> anisotropic_alphas(0.25, 0.5, "gltf")           # mix(alpha, 1, a^2), alpha
    (0.4375, 0.25)
    >>> [round(x, 6) for x in anisotropic_alphas(0.25, 0.5, "vtk")]   # alpha / aspect, alpha aspect
    [0.3371, 0.185405]
    >>> anisotropic_alphas(0.25, 0.0, "vtk")            # a = 0: isotropic, exactly
    (0.25, 0.25)
    """
    a, x = float(anisotropy), float(alpha)
    if convention not in ANISOTROPY_RANGE:
        raise ValueError(f"anisotropy convention {convention!r} is not one of: "
                         f"{', '.join(ANISOTROPY_CONVENTIONS)}")
    lo, hi = ANISOTROPY_RANGE[convention]
    if not lo <= a <= hi:
        raise ValueError(f"anisotropy {a} is outside [{lo:g}, {hi:g}], the {convention} convention's range")
    if a == 0.0:
        return x, x  # isotropic: the same width both ways, bit for bit
    if convention == "filament":
        return max(x * (1.0 + a), _FILAMENT_MIN_ALPHA), max(x * (1.0 - a), _FILAMENT_MIN_ALPHA)
    if convention == "gltf":
        s2 = a * a
        return x * (1.0 - s2) + s2, x  # GLSL mix(x, 1, s2) = x (1 - s2) + 1 s2
    aspect = math.sqrt(1.0 - 0.9 * a)
    return max(x / aspect, _VTK_MIN_ALPHA), max(x * aspect, _VTK_MIN_ALPHA)


def rotated_tangent(n, t, rotation):
    """The tangent t, made orthogonal to n and turned by ``rotation`` turns about n.

    Counter-clockwise seen from above (toward b = n x t), as VTK's
    ``anisotropyRotation`` (in turns) and glTF's ``anisotropyRotation`` (in radians)
    turn it. Returns the unit (t', b') with b' = n x t'.

    Examples
    --------
    >>> t, b = rotated_tangent([0, 0, 1], [1, 0, 0], 0.25)   # a quarter turn: t -> y
    >>> t.round(12), b.round(12)
    (array([0., 1., 0.]), array([-1.,  0.,  0.]))
    """
    n = np.asarray(n, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    t = t - np.sum(t * n, axis=-1, keepdims=True) * n
    t = t / np.linalg.norm(t, axis=-1, keepdims=True)
    phi = 2.0 * np.pi * np.asarray(rotation, dtype=np.float64)[..., None]
    tr = np.cos(phi) * t + np.sin(phi) * np.cross(n, t)
    return tr, np.cross(n, tr)


def f0_under_coat(f0, coat_ior):
    """A base's F0 against air, turned into its F0 under a coat of index ``coat_ior``.

    n = (1 + sqrt f0) / (1 - sqrt f0), then ((n - n_c) / (n + n_c))^2: the exact
    form of Filament's ``f0ClearCoatToSurface`` polynomial (fitted for n_c = 1.5).
    F0 is kept below 0.9999 so a white conductor stays finite.

    Examples
    --------
    >>> round(float(f0_under_coat(0.04, 1.5)), 6)     # ior 1.5 under ior 1.5: no interface
    0.0
    >>> round(float(f0_under_coat(0.04, 1.0)), 6)     # under "air": unchanged
    0.04
    """
    r = np.sqrt(np.clip(np.asarray(f0, dtype=np.float64), 0.0, 0.9999))  # finite n for f0 -> 1
    n = (1.0 + r) / (1.0 - r)
    return ((n - coat_ior) / (n + coat_ior)) ** 2


def _f90(m, f0, material):
    """Schlick's f90 from F0 by the model's rule (as pbrviz.models.material_params makes it)."""
    if m.f90 == "one":
        return np.ones(3)
    occl = min(max(16.5 * float(np.sum(f0)), 0.0), 1.0)  # clamp(dot(F0, vec3(50 * 0.33)), 0, 1)
    f90 = np.full(3, occl)
    if m.f90 == "occlusion-edge-tint":
        f90 = f90 + (np.asarray(material.edge_tint) - f90) * material.metallic
    return f90


def layer_rows(m, material, row):
    """(base row, layer row) of ``material`` for model ``m``, both float64.

    ``row`` is the material's :func:`pbrviz.models.material_params`; a copy is
    returned with F0 (and f90) changed where the model's coat changes the base.
    The caller has checked that the model has each layer the material has
    (:func:`pbrviz.models.check_material_layers`).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.models import material_params
    >>> mat = pbrviz.Material(roughness=0.5, clearcoat=1.0, clearcoat_roughness=0.2)
    >>> m = pbrviz.model("filament")
    >>> row, lay = layer_rows(m, mat, material_params(m, mat))
    >>> round(float(lay[LAYER["coat_f0"]]), 6), round(float(lay[LAYER["coat_alpha"]]), 6)
    (0.04, 0.04)
    >>> round(float(row[MAT["f0"]][0]), 6)     # F0 0.04 under a coat of the same ior 1.5: 0
    0.0
    """
    row = np.array(row, dtype=np.float64)
    lay = np.zeros(LAYER_STRIDE, dtype=np.float64)
    lay[LAYER["coat_tint"]] = 1.0
    alpha = float(row[MAT["alpha_d"]])
    a = float(material.anisotropy)
    at, ab = anisotropic_alphas(alpha, a, m.anisotropy) if a != 0.0 else (alpha, alpha)
    phi = 2.0 * math.pi * float(material.anisotropy_rotation)
    lay[LAYER["aniso"]], lay[LAYER["at"]], lay[LAYER["ab"]] = a, at, ab
    lay[LAYER["rot_c"]], lay[LAYER["rot_s"]] = math.cos(phi), math.sin(phi)
    c = float(material.clearcoat)
    if c > 0.0:
        rc = max(float(material.clearcoat_roughness), m.min_roughness)  # Filament: >= 0.045
        ac = max(rc * rc, ALPHA_MIN)
        lay[LAYER["coat"]], lay[LAYER["coat_alpha"]] = c, ac
        lay[LAYER["coat_g"]] = rc if m.clearcoat == "vtk" else ac
        ior_c = float(material.clearcoat_ior)
        lay[LAYER["coat_f0"]] = ((ior_c - 1.0) / (ior_c + 1.0)) ** 2
        base = np.asarray(material.base_color)
        if m.clearcoat == "filament":
            f0 = row[MAT["f0"]]
            row[MAT["f0"]] = f0 + (f0_under_coat(f0, ior_c) - f0) * c
        elif m.clearcoat == "vtk":
            ior = float(material.ior)
            f0_air, f0_coat = ((ior - 1.0) / (ior + 1.0)) ** 2, ((ior - ior_c) / (ior + ior_c)) ** 2
            f0_d = f0_air * (1.0 - c) + f0_coat * c          # vtkProperty::ComputeReflectanceOfBaseLayer
            row[MAT["f0"]] = f0_d + (base - f0_d) * material.metallic
            lay[LAYER["coat_tint"]] = 1.0 + (np.asarray(material.clearcoat_color) - 1.0) * c
        row[MAT["f90"]] = _f90(m, row[MAT["f0"]], material)
    sheen = np.asarray(material.sheen_color, dtype=np.float64)
    if sheen.max() > 0.0:
        rs = max(float(material.sheen_roughness), m.min_roughness)
        lay[LAYER["sheen_color"]] = sheen
        lay[LAYER["sheen_alpha"]] = max(rs * rs, ALPHA_MIN)  # Charlie's 1/alpha stays finite
        lay[LAYER["sheen_max"]] = sheen.max()
        lay[LAYER["sheen_r"]] = rs
    return row, lay


# --------------------------------------------------------------------------- sheen terms

_TINY = np.finfo(np.float32).tiny  # FLT_MIN, the kernels' last-resort denominator floor


def V_kelemen(LoH):
    """Kelemen 2001 visibility 1 / (4 (l.h)^2), Filament's clear coat V.

    Examples
    --------
    >>> float(V_kelemen(1.0))             # 1/4 at normal incidence, as every visibility
    0.25
    """
    c = f64(LoH)
    return 0.25 / np.maximum(sq(c), _TINY)


def D_charlie(cos_h, sin2_h, alpha):
    """Charlie sheen D = (2 + 1/alpha) (sin^2 theta_h)^(1/(2 alpha)) / (2 pi) (Estevez & Kulla 2017).

    Examples
    --------
    >>> round(float(D_charlie(0.6, 0.64, 0.5)), 6)   # (2 + 2) 0.64^1 / (2 pi)
    0.407437
    >>> float(D_charlie(1.0, 0.0, 0.5))               # h = n: no fibre faces the normal
    0.0
    """
    c, s2, a = f64(cos_h), f64(sin2_h), f64(alpha)
    inv = 1.0 / a
    d = (2.0 + inv) * np.power(s2, 0.5 * inv) * (0.5 * INV_PI)
    return np.where(c > 0.0, d, 0.0)


def V_neubelt(NoL, NoV):
    """Neubelt & Pettineo 2013 sheen visibility 1 / (4 (NoL + NoV - NoL NoV)).

    The same formula as Ashikhmin & Premoze 2007's (KHR_materials_sheen names it so).

    Examples
    --------
    >>> float(V_neubelt(1.0, 1.0))        # 1/4 at the normal
    0.25
    >>> float(V_neubelt(0.0, 0.5))        # below the horizon
    0.0
    """
    l, v = f64(NoL), f64(NoV)
    out = 0.25 / np.maximum(l + v * (1.0 - l), _TINY)
    return np.where((l > 0.0) & (v > 0.0), out, 0.0)


def _charlie_L(x, alpha):
    t = sq(1.0 - alpha)
    a = 21.5473 + (25.3245 - 21.5473) * t
    b = 3.82987 + (3.32435 - 3.82987) * t
    c = 0.19823 + (0.16801 - 0.19823) * t
    d = -1.97760 + (-1.27393 + 1.97760) * t
    e = -4.32054 + (-4.85967 + 4.32054) * t
    return a / (1.0 + b * np.power(x, c)) + d * x + e


def Lambda_charlie(cos_t, alpha):
    """Estevez & Kulla 2017's fitted Charlie Lambda (KHR_materials_sheen's ``lambdaSheen``).

    exp(L(cos)) below cos 0.5, exp(2 L(0.5) - L(1 - cos)) above, L(x) = a / (1 + b x^c)
    + d x + e with the paper's coefficients mixed by (1 - alpha)^2.

    Examples
    --------
    >>> bool(Lambda_charlie(0.9, 0.3) < Lambda_charlie(0.1, 0.3))   # more masking toward grazing
    True
    >>> bool(Lambda_charlie(1.0 + 2e-16, 0.3) == Lambda_charlie(1.0, 0.3))   # a rounded cosine past 1: as 1
    True
    """
    c, a = np.minimum(np.abs(f64(cos_t)), 1.0), f64(alpha)   # a rounded n.v of 1 + ulp: no NaN from 1 - c < 0
    with np.errstate(over="ignore"):
        return np.where(c < 0.5, np.exp(_charlie_L(c, a)),
                        np.exp(2.0 * _charlie_L(0.5, a) - _charlie_L(1.0 - c, a)))


def V_charlie(NoL, NoV, alpha):
    """Charlie visibility 1 / ((1 + Lambda(v) + Lambda(l)) 4 NoV NoL) (KHR_materials_sheen).

    Examples
    --------
    >>> lam = Lambda_charlie(1.0, 0.3)
    >>> bool(np.isclose(V_charlie(1.0, 1.0, 0.3), 1 / ((1 + 2 * lam) * 4)))
    True
    """
    l, v, a = f64(NoL), f64(NoV), f64(alpha)
    with np.errstate(over="ignore", invalid="ignore"):
        den = (1.0 + Lambda_charlie(v, a) + Lambda_charlie(l, a)) * 4.0 * v * l
        out = 1.0 / np.maximum(den, _TINY)
    return np.where((l > 0.0) & (v > 0.0), out, 0.0)


# --------------------------------------------------------------------------- sheen albedo table

#: the sheen albedo tables: the visibility each is computed with (Charlie D, F = 1, white)
SHEEN_VARIANTS = ("neubelt", "charlie")
#: the kernels' codes (-D MODEL_SHEEN_TABLE), 0 = no table
SHEEN_TABLE_CODES = {name: i + 1 for i, name in enumerate(SHEEN_VARIANTS)}
#: the shipped table, in pbrviz.paths.data_dir()
SHEEN_TABLE_FILE = "sheen_albedo.npz"
#: the model's sheen choice -> the table variant it reads
SHEEN_OF_MODEL = {"filament": "neubelt", "gltf": "charlie"}


@functools.lru_cache(maxsize=2)
def _sheen_load(path: str, stamp) -> dict:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def sheen_table_key():
    """The sheen table file and when it was written (ns), as the albedo tables' key."""
    path = data_dir() / SHEEN_TABLE_FILE
    return str(path), path.stat().st_mtime_ns


def sheen_albedo(variant: str) -> np.ndarray:
    """E(mu, r) of the sheen lobe alone, (64, 64) float64: Charlie D, the variant's
    visibility, F = 1, colour 1, on the energy tables' grid (sqrt(mu), sqrt(r) uniform,
    :func:`pbrviz.brdf.multiscatter.mu_grid`); ``pbrviz tables --sheen`` writes it.
    Neither visibility conserves energy toward grazing at small roughness: E > 1 for
    mu < 0.09 (neubelt) / 0.05 (charlie) there, up to 38 / 18 at mu = 0, r = 0.

    Examples
    --------
    >>> from pbrviz.brdf.multiscatter import mu_grid
    >>> E = sheen_albedo("charlie")
    >>> E.shape, bool(0.0 <= E.min() and E[mu_grid() >= 0.1].max() < 1.0)
    ((64, 64), True)
    """
    if variant not in SHEEN_VARIANTS:
        raise ValueError(f"unknown sheen table {variant!r}; the tables are: {', '.join(SHEEN_VARIANTS)}")
    return _sheen_load(*sheen_table_key())[f"{variant}_E"]


# --------------------------------------------------------------------------- the layered f_r

def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _layer_cosines(model, NoL, NoV):
    """The model's cosines for the layers, as eval_model answers the horizon."""
    hz = model.horizon
    live = np.ones(np.shape(NoL), bool)
    if hz == "zero":
        live = (NoL > 0.0) & (NoV > 0.0)
    elif hz == "seed":
        NoL, NoV = np.maximum(NoL, 0.0), np.maximum(NoV, 0.0)
    elif hz == "vtk":
        NoL, NoV = np.clip(NoL, VTK_DOT_MIN, 1.0), np.clip(NoV, VTK_DOT_MIN, 1.0)
    elif hz == "filament":
        live = NoL > 0.0
        NoL, NoV = np.minimum(NoL, 1.0), np.clip(NoV, FILAMENT_MIN_NOV, 1.0)
    else:
        raise ValueError(f"model horizon={hz!r} has no implementation in pbrviz.brdf.layer")
    return NoL, NoV, live


def eval_layered(wi, wo, n, t, params, layer, model):
    """f_r of a layered material and its parts, float64 (twin of layer.cl's eval_layered).

    Parameters
    ----------
    wi, wo, n, t : array_like (..., 3)
        Light and view directions, the shading normal and a tangent (made
        orthogonal to n, then turned by the layer row's rotation).
    params, layer : array_like (..., MAT_STRIDE), (..., LAYER_STRIDE)
        The rows of :func:`pbrviz.models.layered_params`.
    model : pbrviz.BRDFModel

    Returns
    -------
    f, D, G, F, base, coat, sheen
        f = base + sheen + coat (each (..., 3), the base attenuated by the layers
        above it); D, G and F of the base lobe.

    Examples
    --------
    >>> import numpy as np, pbrviz
    >>> from pbrviz.models import layered_params
    >>> m = pbrviz.model("filament")
    >>> row, lay = layered_params(m, pbrviz.Material(roughness=0.5, clearcoat=1.0))
    >>> n, t = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    >>> f, D, G, F, base, coat, sheen = eval_layered(n, n, n, t, row, lay, m)
    >>> bool(np.allclose(f, base + coat)), bool(coat[0] > 0)
    (True, True)
    """
    wi, wo, n, t = f64(wi), f64(wo), f64(n), f64(t)
    p, q = f64(params), f64(layer)
    shape = np.broadcast_shapes(wi.shape[:-1], wo.shape[:-1], n.shape[:-1], t.shape[:-1],
                                p.shape[:-1], q.shape[:-1])
    wi, wo, n, t = (np.broadcast_to(x, shape + (3,)) for x in (wi, wo, n, t))
    q = np.broadcast_to(q, shape + (q.shape[-1],))
    t0 = t - _dot(t, n)[..., None] * n
    t0 = t0 / np.sqrt(_dot(t0, t0))[..., None]
    tr = t0 * q[..., LAYER["rot_c"], None] + np.cross(n, t0) * q[..., LAYER["rot_s"], None]
    b = np.cross(n, tr)
    frame = None  # -D MODEL_ANISO=0: the model has no anisotropic form compiled
    if model.anisotropy != "none" and model.kind == "microfacet" and model.D in ("ggx", "ggx-vtk") \
            and model.G in ("smith-separable", "smith-correlated", "smith-correlated-fast", "vtk"):
        frame = (tr, b, q[..., LAYER["at"]], q[..., LAYER["ab"]], q[..., LAYER["aniso"]] != 0.0)
    base, D, G, F, spec = compose.eval_model_frame(wi, wo, n, p, model, frame)

    NoL, NoV, live = _layer_cosines(model, _dot(n, wi), _dot(n, wo))
    hs = wi + wo
    len2 = _dot(hs, hs)
    has_h = len2 > LEN2_MIN  # wi = -wo: h undefined, no coat or sheen lobe
    with np.errstate(invalid="ignore", divide="ignore"):
        h = np.where(has_h[..., None], hs / np.sqrt(len2)[..., None], n)
    NoH = _dot(n, h)
    nxh = np.cross(n, h)
    sin2_h = _dot(nxh, nxh)
    LoH = np.clip(_dot(wi, h), 0.0, 1.0)
    lobe = live & has_h
    zero3 = np.zeros(shape + (3,))

    sheen = zero3
    if model.sheen != "none":
        variant = SHEEN_OF_MODEL.get(model.sheen)
        if variant is None:
            raise ValueError(f"model sheen={model.sheen!r} has no implementation in pbrviz.brdf.layer")
        E = sheen_albedo(variant)
        smax, sr, sa = q[..., LAYER["sheen_max"]], q[..., LAYER["sheen_r"]], q[..., LAYER["sheen_alpha"]]
        if model.sheen == "filament":
            Vs = V_neubelt(NoL, NoV)
            scale = 1.0 - smax * ms_bilinear(E, NoV, sr)
        else:
            Vs = V_charlie(NoL, NoV, sa)
            scale = np.minimum(1.0 - smax * ms_bilinear(E, NoV, sr), 1.0 - smax * ms_bilinear(E, NoL, sr))
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            Ds = np.where(lobe, D_charlie(NoH, sin2_h, np.maximum(sa, ALPHA_MIN)), 0.0)
        sheen = q[..., LAYER["sheen_color"]] * (Ds * Vs)[..., None]
        base = base * np.maximum(scale, 0.0)[..., None]  # E > 1 at grazing, small r: dim to 0, never negate

    coat = zero3
    if model.clearcoat != "none":
        c, f0c = q[..., LAYER["coat"]], q[..., LAYER["coat_f0"]][..., None]
        ac, gc = q[..., LAYER["coat_alpha"]], q[..., LAYER["coat_g"]]
        one = np.ones(shape + (3,))
        if model.clearcoat == "filament":
            Fc = c * fresnel.F_schlick(LoH, f0c, one)[..., 0]
            Dc = ndf.D_ggx(NoH, sin2_h, ac)
            cv = np.where(lobe, Dc * V_kelemen(LoH) * Fc, 0.0)
            base, sheen = base * (1.0 - Fc)[..., None], sheen * (1.0 - Fc)[..., None]
        elif model.clearcoat == "gltf":
            Fr = fresnel.F_schlick(np.clip(NoV, 0.0, 1.0), f0c, one)[..., 0]
            Dc = ndf.D_ggx(NoH, sin2_h, ac)
            cv = np.where(lobe, c * Fr * Dc * geometry.V_smith_correlated(NoL, NoV, gc), 0.0)
            base, sheen = base * (1.0 - c * Fr)[..., None], sheen * (1.0 - c * Fr)[..., None]
        elif model.clearcoat == "vtk":
            cNoH = np.clip(NoH, VTK_DOT_MIN, 1.0)
            cHoL = np.clip(_dot(wi, h), VTK_DOT_MIN, 1.0)
            Fraw = fresnel.F_schlick(cHoL, f0c, one)[..., 0]
            Dc = ndf.D_ggx_vtk(cNoH, ac)
            cv = np.where(live, c * Dc * geometry.V_vtk(NoL, NoV, gc) * Fraw, 0.0)
            Fc = (c * Fraw)[..., None]
            base = q[..., LAYER["coat_tint"]] * ((base - spec * Fc) * (1.0 - Fc))
        else:
            raise ValueError(f"model clearcoat={model.clearcoat!r} has no implementation in pbrviz.brdf.layer")
        coat = np.where((c > 0.0)[..., None], cv[..., None] * one, 0.0)
    return base + sheen + coat, D, G, F, base, coat, sheen
