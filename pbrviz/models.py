"""Materials, BRDF models as data, and the named presets.

Conventions (written once, here and in docs/design/conventions.md):

* BRDFs are evaluated in a z-up shading frame; ``wi`` points toward the light
  and ``wo`` toward the viewer, both away from the surface.
* f_r is returned **without** the cosine factor.
* Roughness ``r`` is perceptual roughness in [0, 1]; the microfacet width is
  ``alpha = r**2`` (:func:`roughness_to_alpha`, the one place it is defined).
* Colours are linear RGB in [0, 1]; display encoding is chosen explicitly later.

Length: the material row in one place -- the presets, their choices and the
float64 row both backends shade with, the energy-compensation fields
(:func:`ms_row`) included, so nothing else builds a row.

Examples
--------
>>> import pbrviz
>>> gold = pbrviz.Material(base_color=(1.0, 0.78, 0.34), metallic=1.0, roughness=0.3)
>>> pbrviz.model("learnopengl").D
'ggx'
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from . import validate
from .brdf import multiscatter as ms_
from .texture.types import TextureRef
from .material_fields import (ALPHA_MODES, DEFAULT_CHANNELS, LAYERS, SPECULAR_OCCLUSION, TEXTURE_SLOTS,
                              _check_layers, _rgb, _scalar, _texture_slot, layer_unsupported)
from .brdf.compose import MAT, MAT_STRIDE, model_fresnel
from .brdf.geometry import k_schlick_direct, k_schlick_ibl
from .constants import (ALPHA_MIN, FILAMENT_MIN_ROUGHNESS, GULBRANDSEN_R_MAX, GULBRANDSEN_R_MIN,
                        MS_ONE_MINUS_AVG_MIN)
from .brdf.layer import SHEEN_OF_MODEL, SHEEN_TABLE_CODES
from .brdf.layer import ANISOTROPY_RANGE
from .brdf.layer import layer_rows

__all__ = ["Material", "TEXTURE_SLOTS", "ALPHA_MODES", "SPECULAR_OCCLUSION", "BRDFModel", "model", "MODELS", "roughness_to_alpha", "phong_shininess",
           "phong_alpha",
           "material_params", "material_table", "gulbrandsen_eta_k", "MAT_STRIDE", "LAYERS",
           "check_material_layers", "layered_params", "layer_unsupported"]


def roughness_to_alpha(roughness):
    """alpha = roughness², the mapping every preset uses (Burley 2012, Karis 2013).

    Examples
    --------
    >>> roughness_to_alpha(0.5)
    0.25
    >>> roughness_to_alpha(-1)
    Traceback (most recent call last):
    ...
    pbrviz.validate.Invalid: roughness must be a finite number in [0, 1], got -1
    """
    if np.ndim(roughness) == 0:
        return validate.named(roughness, _ROUGHNESS, "roughness") ** 2
    try:
        a = np.asarray(roughness, dtype=np.float64)
    except (TypeError, ValueError):
        a = None
    if a is None or not np.all(np.isfinite(a)) or np.any(a < 0) or np.any(a > 1):
        raise validate.Invalid(f"roughness must be a finite number in [0, 1], got "
                               f"{validate.show(roughness)}", key="roughness")
    return a ** 2


_ROUGHNESS = validate.number(lo=0.0, hi=1.0, what="a finite number in [0, 1]")


#: The Phong exponents a Material accepts (its ``shininess`` range).
SHININESS_RANGE = (1.0, 1.0e4)


def phong_shininess(alpha):
    """The Phong exponent of about the same lobe width as GGX ``alpha``: n = 2/alpha² - 2.

    The Beckmann-Phong correspondence (Walter et al. 2007, eq. 33: alpha_p =
    2 alpha_b^-2 - 2), used for GGX too as a width match. ``alpha`` is floored
    at ``ALPHA_MIN`` (a mirror has no finite exponent) and n is clamped to
    :data:`SHININESS_RANGE`, the range a Material accepts. The inverse is
    :func:`phong_alpha`.

    Examples
    --------
    >>> phong_shininess(0.09)          # roughness 0.3
    244.9135802469136
    >>> phong_shininess(1.0)           # 2/1 - 2 = 0, clamped to the smallest exponent
    1.0
    """
    a = max(float(alpha), ALPHA_MIN)
    lo, hi = SHININESS_RANGE
    return min(max(2.0 / (a * a) - 2.0, lo), hi)


def phong_alpha(shininess):
    """The GGX / Beckmann width of about the same lobe as Phong exponent n: sqrt(2 / (n + 2)).

    The inverse of :func:`phong_shininess` (before its clamps).

    Examples
    --------
    >>> round(phong_alpha(phong_shininess(0.09)), 12)
    0.09
    >>> phong_alpha(np.array([0.0, 6.0]))          # arrays element-wise (the IBL sampling twin)
    array([1. , 0.5])
    """
    if np.ndim(shininess):
        return np.sqrt(2.0 / (np.asarray(shininess, dtype=np.float64) + 2.0))
    return math.sqrt(2.0 / (float(shininess) + 2.0))


@dataclass(frozen=True)
class Material:
    """A surface: the metallic-roughness parameters plus optional exact optics.

    Parameters
    ----------
    base_color : float or (3,) floats, default (0.5, 0.0, 0.0)
        Linear RGB albedo (diffuse colour; F0 of metals), each in [0, 1].
    metallic : float, default 0.0
        In [0, 1]; blends dielectric and conductor behaviour.
    roughness : float, default 0.5
        Perceptual roughness in [0, 1]; alpha = roughness².
    ior : float, default 1.5
        Dielectric index of refraction in (1, 4]; F0 = ((ior - 1)/(ior + 1))² (0.04 at 1.5).
    eta, k : (3,) floats or None
        Complex index eta + i k of a conductor per RGB channel (``exact`` model).
        When omitted, derived from base_color and edge_tint (Gulbrandsen 2014).
    edge_tint : (3,) floats, default white
        Grazing-angle colour of metals (VTK's EdgeTint; Gulbrandsen's g).
    ao : float, default 1.0
        Ambient occlusion in [0, 1] for the seed's ambient term.
    diffuse_strength, specular_strength, shininess, ambient_strength :
        Phong / Blinn-Phong parameters (the seed's 1.0, 0.5, 32 and 0.1).
    base_color_texture, metallic_texture, roughness_texture, normal_texture, occlusion_texture, \
emissive_texture : TextureRef or str, optional
        Textures of the scene's ``textures`` table (a name means ``TextureRef(name)``),
        combined as glTF 2.0 does (value = factor x texel): base colour x texel RGB
        (decoded to linear), roughness and metallic x texel[channel] (default channels
        1 and 2: glTF's metallicRoughness, the ORM layout), occlusion = 1 + strength
        (texel[channel] - 1) (channel 0) times ``ao``, emissive x emissive_strength x
        texel RGB, and a tangent-space normal map (glTF 3.9.3).
    normal_scale : float, default 1.0
        glTF ``normalTexture.scale``: x and y of the decoded normal times it, in [-100, 100].
    occlusion_strength : float, default 1.0
        glTF ``occlusionTexture.strength``, in [0, 1].
    emissive : float or (3,) floats, default (0, 0, 0)
        Linear RGB emission factor in [0, 1] (glTF ``emissiveFactor``); radiance added.
    emissive_strength : float, default 1.0
        KHR_materials_emissive_strength, >= 0 (at most 1e6).
    alpha, alpha_mode, alpha_cutoff : float, str, float
        Base colour alpha factor in [0, 1], glTF's alphaMode (opaque | mask | blend)
        and alphaCutoff in [0, 1].
    specular_occlusion : {"ao", "none", "lagarde"}
        How occlusion reaches the specular ambient / environment term
        (:data:`SPECULAR_OCCLUSION`); "ao" is LearnOpenGL's (kD diffuse + specular) ao.
    name : str, optional
    anisotropy : float, default 0.0
        In [-1, 1]: > 0 stretches the highlight along the tangent, < 0 along the
        bitangent (the model's convention maps it to (alpha_t, alpha_b); glTF's and
        VTK's take [0, 1]: :func:`pbrviz.brdf.layer.anisotropic_alphas`).
    anisotropy_rotation : float, default 0.0
        Turns in [0, 1] of the tangent about the normal, counter-clockwise (VTK's unit).
    clearcoat : float, default 0.0
        Strength in [0, 1] of a clear coat (an isotropic GGX lobe on top).
    clearcoat_roughness : float, default 0.0
        The coat's perceptual roughness in [0, 1].
    clearcoat_ior : float, default 1.5
        The coat's index of refraction in (1, 4] (F0 = 0.04 at 1.5).
    clearcoat_color : (3,) floats, default white
        VTK's coat colour, tinting what passes through the coat (vtk models only).
    sheen_color : (3,) floats, default black (no sheen)
        Sheen colour, each in [0, 1] (Charlie sheen, Estevez & Kulla 2017).
    sheen_roughness : float, default 0.0
        The sheen's perceptual roughness in [0, 1].

    Examples
    --------
    >>> Material(base_color=0.8, roughness=0.2).base_color
    (0.8, 0.8, 0.8)
    >>> Material(roughness=1.5)
    Traceback (most recent call last):
    ...
    pbrviz.validate.Invalid: Material roughness must be in [0.0, 1.0], got 1.5
    >>> Material(roughness=1.0, roughness_texture="rust_orm").textures()
    {'roughness_texture': TextureRef(texture='rust_orm', channel=1, tex_coord=0, offset=(0.0, 0.0), rotation=0.0, scale=(1.0, 1.0))}
    """

    base_color: tuple = (0.5, 0.0, 0.0)
    metallic: float = 0.0
    roughness: float = 0.5
    ior: float = 1.5
    eta: tuple | None = None
    k: tuple | None = None
    edge_tint: tuple = (1.0, 1.0, 1.0)
    ao: float = 1.0
    diffuse_strength: float = 1.0
    specular_strength: float = 0.5
    shininess: float = 32.0
    ambient_strength: float = 0.1
    base_color_texture: TextureRef | None = None
    metallic_texture: TextureRef | None = None
    roughness_texture: TextureRef | None = None
    normal_texture: TextureRef | None = None
    occlusion_texture: TextureRef | None = None
    emissive_texture: TextureRef | None = None
    normal_scale: float = 1.0
    occlusion_strength: float = 1.0
    emissive: tuple = (0.0, 0.0, 0.0)
    emissive_strength: float = 1.0
    alpha: float = 1.0
    alpha_mode: str = "opaque"
    alpha_cutoff: float = 0.5
    specular_occlusion: str = "ao"
    name: str | None = None
    # layers (pbrviz.brdf.layer); at their defaults a material has none
    anisotropy: float = 0.0
    anisotropy_rotation: float = 0.0
    clearcoat: float = 0.0
    clearcoat_roughness: float = 0.0
    clearcoat_ior: float = 1.5
    clearcoat_color: tuple = (1.0, 1.0, 1.0)
    sheen_color: tuple = (0.0, 0.0, 0.0)
    sheen_roughness: float = 0.0

    def __post_init__(self):
        s = object.__setattr__
        s(self, "base_color", _rgb("base_color", self.base_color, 0.0, 1.0))
        s(self, "metallic", _scalar("metallic", self.metallic, 0.0, 1.0))
        s(self, "roughness", _scalar("roughness", self.roughness, 0.0, 1.0))
        s(self, "ior", _scalar("ior", self.ior, 1.0, 4.0, lo_open=True))
        if (self.eta is None) != (self.k is None):
            raise validate.Invalid("Material eta and k go together: give both (complex index eta + i k) "
                                   "or neither", key="eta" if self.eta is not None else "k")
        if self.eta is not None:
            s(self, "eta", _rgb("eta", self.eta, 1e-3, 100.0))
            s(self, "k", _rgb("k", self.k, 0.0, 100.0))
        s(self, "edge_tint", _rgb("edge_tint", self.edge_tint, 0.0, 1.0))
        s(self, "ao", _scalar("ao", self.ao, 0.0, 1.0))
        s(self, "diffuse_strength", _scalar("diffuse_strength", self.diffuse_strength, 0.0, 10.0))
        s(self, "specular_strength", _scalar("specular_strength", self.specular_strength, 0.0, 10.0))
        s(self, "shininess", _scalar("shininess", self.shininess, *SHININESS_RANGE))
        s(self, "ambient_strength", _scalar("ambient_strength", self.ambient_strength, 0.0, 1.0))
        _check_layers(self)
        for slot in TEXTURE_SLOTS:
            s(self, slot, _texture_slot(slot, getattr(self, slot)))
        s(self, "normal_scale", _scalar("normal_scale", self.normal_scale, -100.0, 100.0))
        s(self, "occlusion_strength", _scalar("occlusion_strength", self.occlusion_strength, 0.0, 1.0))
        s(self, "emissive", _rgb("emissive", self.emissive, 0.0, 1.0))
        s(self, "emissive_strength", _scalar("emissive_strength", self.emissive_strength, 0.0, 1e6))
        s(self, "alpha", _scalar("alpha", self.alpha, 0.0, 1.0))
        s(self, "alpha_cutoff", _scalar("alpha_cutoff", self.alpha_cutoff, 0.0, 1.0))
        for key, allowed in (("alpha_mode", ALPHA_MODES), ("specular_occlusion", SPECULAR_OCCLUSION)):
            if getattr(self, key) not in allowed:
                raise validate.Invalid(f"Material {key} must be one of {', '.join(allowed)}, got "
                                       f"{getattr(self, key)!r}", key=key)

    def textures(self) -> dict:
        """The texture slots in use, slot -> TextureRef, scalar slots with their channel filled in."""
        out = {}
        for slot in TEXTURE_SLOTS:
            ref = getattr(self, slot)
            if ref is not None and ref.channel is None and slot in DEFAULT_CHANNELS:
                ref = dataclasses.replace(ref, channel=DEFAULT_CHANNELS[slot])
            if ref is not None:
                out[slot] = ref
        return out

    @property
    def is_textured(self) -> bool:
        """Whether any texture slot is used."""
        return any(getattr(self, slot) is not None for slot in TEXTURE_SLOTS)

    @property
    def is_emissive(self) -> bool:
        """Whether the material adds emitted radiance (a non-zero factor and strength)."""
        return any(self.emissive) and self.emissive_strength > 0.0

    @property
    def layers(self) -> tuple[str, ...]:
        """The layers this material has: ``anisotropy``, ``clearcoat``, ``sheen`` (none at the defaults).

        Examples
        --------
        >>> Material(anisotropy=0.5, clearcoat=1.0).layers
        ('anisotropy', 'clearcoat')
        >>> Material().layers
        ()
        """
        have = {"anisotropy": self.anisotropy != 0.0, "clearcoat": self.clearcoat > 0.0,
                "sheen": max(self.sheen_color) > 0.0}
        return tuple(k for k in LAYERS if have[k])

    def replace(self, **changes) -> "Material":
        """A copy with some parameters changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """The parameters as plain Python values (None entries left out; a TextureRef as
        its name when it has only defaults besides, else as a dict of its fields)."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out = {}
        for k, v in d.items():
            if isinstance(v, TextureRef):
                ref = {f.name: getattr(v, f.name) for f in dataclasses.fields(v)}
                plain = {"texture": v.texture, **{kk: vv for kk, vv in ref.items() if kk != "texture"
                                                  and vv != getattr(TextureRef, kk, None)}}
                v = v.texture if len(plain) == 1 else {kk: (list(vv) if isinstance(vv, tuple) else vv)
                                                       for kk, vv in plain.items()}
            if v is not None:
                out[k] = list(v) if isinstance(v, tuple) else v
        return out


_CHOICES = {
    "kind": ("microfacet", "phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized"),
    "D": ("ggx", "ggx-textbook", "ggx-seed", "beckmann", "ggx-vtk"),
    "G": ("smith-separable", "smith-correlated", "smith-correlated-fast", "schlick-ggx", "vtk", "none"),
    "F": ("schlick", "dielectric", "conductor", "exact", "one"),
    "diffuse": ("none", "lambert", "seed", "layered"),
    "horizon": ("zero", "seed", "vtk", "filament"),
    "denominator": ("exact", "seed"),
    "alpha_g": ("alpha", "roughness", "k-direct", "k-ibl"),
    "f90": ("one", "occlusion", "occlusion-edge-tint"),
    "multiscatter": ("none", "kulla-conty", "scale"),
    # how each layer is computed (pbrviz.brdf.layer); none: the model has no such layer
    "anisotropy": ("none", "filament", "gltf", "vtk"),
    "clearcoat": ("none", "filament", "gltf", "vtk"),
    "sheen": ("none", "filament", "gltf"),
}

# the names kernels/brdf.cl gives the same choices
_CL_CODES = {
    "kind": ("KIND_MICROFACET", "KIND_PHONG", "KIND_BLINN_PHONG", "KIND_PHONG_NORMALIZED",
             "KIND_BLINN_PHONG_NORMALIZED"),
    "D": ("D_GGX", "D_GGX_TEXTBOOK", "D_GGX_SEED", "D_BECKMANN", "D_GGX_VTK"),
    "G": ("G_SMITH_SEPARABLE", "G_SMITH_CORRELATED", "G_SMITH_CORRELATED_FAST", "G_SCHLICK_GGX",
          "G_VTK", "G_NONE"),
    "F": ("F_SCHLICK", "F_DIELECTRIC", "F_CONDUCTOR", "F_EXACT_MIX", "F_ONE"),
    "diffuse": ("DIFFUSE_NONE", "DIFFUSE_LAMBERT", "DIFFUSE_SEED", "DIFFUSE_LAYERED"),
    "horizon": ("HORIZON_ZERO", "HORIZON_SEED", "HORIZON_VTK", "HORIZON_FILAMENT"),
    "denominator": ("DENOM_EXACT", "DENOM_SEED"),
    "multiscatter": ("MS_NONE", "MS_KULLA_CONTY", "MS_SCALE"),
}
_CL_MACRO = {"kind": "MODEL_KIND", "D": "MODEL_D", "G": "MODEL_G", "F": "MODEL_F",
             "diffuse": "MODEL_DIFFUSE", "horizon": "MODEL_HORIZON", "denominator": "MODEL_DENOM"}


@dataclass(frozen=True)
class BRDFModel:
    """A BRDF model as data: which D, G, F and diffuse it uses, and its guards.

    Use :func:`model` for the presets and :meth:`replace` to vary one choice,
    e.g. ``model("exact").replace(F="one", diffuse="none")`` for a white furnace.

    Attributes
    ----------
    kind : microfacet | phong | blinn-phong | phong-normalized | blinn-phong-normalized
    D : ggx | ggx-textbook | ggx-seed | beckmann | ggx-vtk (VTK's float32 operation order)
    G : smith-separable | smith-correlated | smith-correlated-fast | schlick-ggx | vtk | none
    F : schlick | dielectric | conductor | exact (dielectric/conductor mixed by metallic) | one
    diffuse : none | lambert (weight 1 - metallic) | seed (kD = (1 - F)(1 - metallic)), or
        layered (Lambert weighted by (1 - Es(mu_o))(1 - Es(mu_i)) / (1 - Es_avg), Es the
        specular albedo: energy-conserving, Kulla & Conty 2017; :mod:`pbrviz.brdf.multiscatter`)
    horizon : how cosines at or below 0 are answered (zero | seed | vtk | filament)
    denominator : exact 4 NoL NoV, or the seed's 4 NoL NoV + 0.0001
    alpha_g : what G receives in the material row's ``alpha_g`` slot (despite the name,
        not always an alpha): alpha (Smith forms), roughness r (VTK's visibility), or
        Schlick's k, k-direct = (r + 1)^2 / 8 or k-ibl = alpha / 2 (Schlick-GGX)
    f90 : Schlick's grazing reflectance: one, occlusion (clamp(16.5 sum F0)), occlusion-edge-tint (VTK)
    min_roughness : perceptual roughness floor of the model (Filament 0.045)
    multiscatter : multiple-scattering energy compensation of the specular lobe:
        none (single scattering) | kulla-conty (added lobe, Kulla & Conty 2017), or
        scale (specular x (1 + F0 (1/E(mu_o) - 1)), Fdez-Aguera 2019 / Filament).
        Microfacet models with a shipped albedo table only
        (:data:`pbrviz.brdf.multiscatter.VARIANTS`); Phong models refuse it.
    anisotropy, clearcoat, sheen : how the model computes each layer of a material
        (:mod:`pbrviz.brdf.layer`): anisotropy's convention filament | gltf | vtk; the
        coat as filament | gltf | vtk layer it; sheen as filament (Neubelt visibility,
        base scaled by 1 - max(sheen) E(mu_o)) or gltf (Charlie visibility, the
        min over both directions); none: the model has no such layer. A material
        with a layer the model cannot compute (none, a Phong kind, or anisotropy
        with a D or G that has no anisotropic form) is refused when it is evaluated
        (:func:`layer_unsupported`). Phong models have none.

    The allowed values of every choice: :meth:`options`.

    Examples
    --------
    >>> import pbrviz
    >>> m = pbrviz.model("exact").replace(G="smith-correlated", name="exact-correlated")
    >>> m.name, m.D, m.G, m.F
    ('exact-correlated', 'ggx', 'smith-correlated', 'exact')
    >>> pbrviz.model("exact").replace(G="smith")
    Traceback (most recent call last):
    ...
    ValueError: BRDFModel G='smith' is not one of: smith-separable, smith-correlated, smith-correlated-fast, schlick-ggx, vtk, none
    """

    name: str
    kind: str = "microfacet"
    D: str = "ggx"
    G: str = "smith-separable"
    F: str = "schlick"
    diffuse: str = "seed"
    horizon: str = "zero"
    denominator: str = "exact"
    alpha_g: str = "alpha"
    f90: str = "one"
    min_roughness: float = 0.0
    multiscatter: str = "none"
    reciprocal: bool = True
    energy_conserving: bool = True
    description: str = ""
    anisotropy: str = "none"
    clearcoat: str = "none"
    sheen: str = "none"

    def __post_init__(self):
        for key, allowed in _CHOICES.items():
            v = getattr(self, key)
            if v not in allowed:
                raise ValueError(f"BRDFModel {key}={v!r} is not one of: {', '.join(allowed)}")
        if not 0.0 <= self.min_roughness <= 1.0:
            raise ValueError(f"BRDFModel min_roughness must be in [0, 1], got {self.min_roughness}")
        if self.uses_albedo_table:
            ms_.variant_of(self)  # ValueError for Phong models and lobes without a table

    @staticmethod
    def options() -> dict[str, tuple[str, ...]]:
        """Every choice field and its allowed values (for UIs and CLIs).

        Examples
        --------
        >>> BRDFModel.options()["multiscatter"]
        ('none', 'kulla-conty', 'scale')
        """
        return dict(_CHOICES)

    @property
    def uses_albedo_table(self) -> bool:
        """True when the model reads the albedo tables (a compensation or the layered diffuse)."""
        return self.multiscatter != "none" or self.diffuse == "layered"

    def replace(self, **changes) -> "BRDFModel":
        """A copy with some choices changed; the name gets a ``+`` suffix unless given."""
        if "name" not in changes:
            changes["name"] = self.name + "+" + ",".join(f"{k}={v}" for k, v in changes.items())
        return dataclasses.replace(self, **changes)

    def cl_defines(self) -> dict[str, str]:
        """The model's choices as the ``-D`` defines kernels/brdf.cl expects."""
        d = {_CL_MACRO[k]: _CL_CODES[k][_CHOICES[k].index(getattr(self, k))] for k in _CL_MACRO}
        if self.uses_albedo_table:  # absent: MS_NONE and no table (kernels/brdf.cl)
            d["MODEL_MS"] = _CL_CODES["multiscatter"][_CHOICES["multiscatter"].index(self.multiscatter)]
            d["MODEL_MS_TABLE"] = str(ms_.TABLE_CODES[ms_.variant_of(self)])
        return d

    def layer_defines(self) -> dict[str, str]:
        """The layer choices as the ``-D`` defines kernels/layer.cl expects (with cl_defines).

        Only programs that evaluate layers take them; without them layer.cl compiles
        no layer and brdf.cl no anisotropy.

        Examples
        --------
        >>> model("filament").layer_defines()["MODEL_COAT"]
        'COAT_FILAMENT'
        >>> model("vtk").layer_defines()["MODEL_SHEEN"]
        'SHEEN_NONE'
        """
        d = {"MODEL_ANISO": "1" if layer_unsupported(self, "anisotropy") is None else "0",
             "MODEL_COAT": "COAT_" + self.clearcoat.upper(), "MODEL_SHEEN": "SHEEN_" + self.sheen.upper()}
        if self.sheen != "none":
            d["MODEL_SHEEN_TABLE"] = str(SHEEN_TABLE_CODES[SHEEN_OF_MODEL[self.sheen]])
        return d


_PRESETS = {
    "learnopengl": BRDFModel(
        "learnopengl", D="ggx", G="schlick-ggx", alpha_g="k-direct", F="schlick", f90="one",
        diffuse="seed", horizon="seed", denominator="seed",
        description="The seed (LearnOpenGL PBR): GGX, Schlick-GGX k=(r+1)^2/8, Schlick F, "
                    "kD=(1-F)(1-metallic), DGF/(4 NoV NoL + 0.0001)."),
    "vtk": BRDFModel(
        "vtk", D="ggx", G="vtk", alpha_g="roughness", F="schlick", f90="occlusion-edge-tint",
        diffuse="seed", horizon="vtk", anisotropy="vtk", clearcoat="vtk",
        description="VTK's PBR mode: GGX with alpha=r^2, height-correlated visibility with "
                    "alpha=r (sic), f90 specular occlusion and edge tint, cosines in [1e-5, 1]."),
    "filament": BRDFModel(
        "filament", D="ggx", G="smith-correlated", F="schlick", f90="occlusion",
        diffuse="lambert", horizon="filament", min_roughness=FILAMENT_MIN_ROUGHNESS,
        anisotropy="filament", clearcoat="filament", sheen="filament",
        description="Filament: GGX, height-correlated Smith (alpha=r^2), Schlick with f90 "
                    "occlusion, Lambert diffuse, roughness >= 0.045, NoV >= 1e-4."),
    "exact": BRDFModel(
        "exact", D="ggx", G="smith-separable", F="exact", diffuse="seed", horizon="zero",
        anisotropy="filament", clearcoat="gltf", sheen="gltf",
        description="pbrt-v3 / Mitsuba 3 microfacet: GGX, exact separable Smith, exact "
                    "Fresnel (dielectric from ior, conductor from eta/k, mixed by metallic)."),
    "phong": BRDFModel(
        "phong", kind="phong", reciprocal=False, energy_conserving=False,
        description="The seed's Phong: (kd NoL + ks max(r.v,0)^n) * color, as an f_r."),
    "blinn-phong": BRDFModel(
        "blinn-phong", kind="blinn-phong", reciprocal=False, energy_conserving=False,
        description="The seed's Blinn-Phong: (kd NoL + ks max(n.h,0)^n) * color, as an f_r."),
    "phong-normalized": BRDFModel(
        "phong-normalized", kind="phong-normalized", energy_conserving=False,
        description="Energy-normalised Phong: color (kd/pi + ks (n+2)/(2pi) max(r.v,0)^n); "
                    "conserves energy when kd + ks <= 1."),
    "blinn-phong-normalized": BRDFModel(
        "blinn-phong-normalized", kind="blinn-phong-normalized", energy_conserving=False,
        description="Energy-normalised Blinn-Phong: color (kd/pi + ks (n+8)/(8pi) max(n.h,0)^n)."),
}

#: The preset names, in the order the docs list them.
MODELS: tuple[str, ...] = tuple(_PRESETS)


def model(name) -> BRDFModel:
    """The named preset (see :data:`MODELS`); a BRDFModel is returned as is.

    Examples
    --------
    >>> model("vtk").alpha_g
    'roughness'
    >>> model("cook")
    Traceback (most recent call last):
    ...
    ValueError: unknown model 'cook'; the presets are: learnopengl, vtk, filament, exact, phong, blinn-phong, phong-normalized, blinn-phong-normalized
    """
    if isinstance(name, BRDFModel):
        return name
    try:
        return _PRESETS[str(name)]
    except KeyError:
        raise ValueError(f"unknown model {name!r}; the presets are: {', '.join(MODELS)}") from None


def gulbrandsen_eta_k(reflectivity, edge_tint):
    """Complex index (eta, k) from F0 and edge tint (Gulbrandsen 2014, JCGT 3(4)).

    n = g (1 - r)/(1 + r) + (1 - g)(1 + sqrt r)/(1 - sqrt r),
    k = sqrt((r (n + 1)² - (n - 1)²) / (1 - r)); r is kept in [1e-4, 0.9999]
    so a black or perfectly white channel still gives a finite index.

    Examples
    --------
    >>> eta, k = gulbrandsen_eta_k([0.9, 0.5, 0.2], [1.0, 1.0, 1.0])
    >>> f0 = ((eta - 1)**2 + k**2) / ((eta + 1)**2 + k**2)
    >>> bool(np.allclose(f0, [0.9, 0.5, 0.2]))
    True
    """
    r = np.clip(np.asarray(reflectivity, dtype=np.float64), GULBRANDSEN_R_MIN, GULBRANDSEN_R_MAX)  # finite n, k
    g = np.clip(np.asarray(edge_tint, dtype=np.float64), 0.0, 1.0)
    sr = np.sqrt(r)
    n = g * (1 - r) / (1 + r) + (1 - g) * (1 + sr) / (1 - sr)
    k = np.sqrt(np.maximum(r * (n + 1) ** 2 - (n - 1) ** 2, 0.0) / (1 - r))
    return n, k


def material_params(model_, material: Material) -> np.ndarray:
    """The flat float64 parameter row both backends shade with: ``MAT_STRIDE`` floats, and
    for a model that compensates its E(mu) curve after them (:func:`pbrviz.brdf.multiscatter.row_length`).

    Everything derived from a material for a model is computed here once, in
    float64: alpha, what G receives, F0, F90 and the conductor index. The
    OpenCL backend rounds this row to float32; the NumPy one uses it as is.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.brdf.compose import MAT
    >>> p = material_params("exact", pbrviz.Material(base_color=0.8, roughness=0.5))
    >>> p.shape                                  # MAT_STRIDE floats
    (36,)
    >>> float(p[MAT["alpha_d"]])                 # alpha = roughness^2
    0.25
    >>> p[MAT["f0"]].round(6)                    # dielectric F0 = ((ior - 1)/(ior + 1))^2, ior 1.5
    array([0.04, 0.04, 0.04])
    >>> gold = pbrviz.Material(base_color=(1.0, 0.78, 0.34), metallic=1.0, roughness=0.3)
    >>> material_params("exact", gold)[MAT["f0"]]          # a metal's F0 is its base colour
    array([1.  , 0.78, 0.34])
    """
    m = model(model_)
    p = np.zeros(ms_.row_length(m), dtype=np.float64)
    base = np.asarray(material.base_color)
    metal = material.metallic
    r = max(material.roughness, m.min_roughness)
    alpha = max(roughness_to_alpha(r), ALPHA_MIN)  # the same clamp D applies (constants.ALPHA_MIN)
    p[MAT["albedo"]] = base
    p[MAT["metallic"]] = metal
    p[MAT["alpha_d"]] = alpha
    p[MAT["alpha_g"]] = {"alpha": alpha, "roughness": r, "k-direct": float(k_schlick_direct(r)),
                         "k-ibl": float(k_schlick_ibl(alpha))}[m.alpha_g]
    f0_d = ((material.ior - 1.0) / (material.ior + 1.0)) ** 2
    f0 = f0_d + (base - f0_d) * metal
    if m.f90 == "one":
        f90 = np.ones(3)
    else:
        occl = min(max(16.5 * float(np.sum(f0)), 0.0), 1.0)  # clamp(dot(F0, vec3(50 * 0.33)), 0, 1)
        f90 = np.full(3, occl)
        if m.f90 == "occlusion-edge-tint":
            f90 = f90 + (np.asarray(material.edge_tint) - f90) * metal
    p[MAT["f0"]] = f0
    p[MAT["f90"]] = f90
    if material.eta is not None:
        eta, k = np.asarray(material.eta), np.asarray(material.k)
    else:
        eta, k = gulbrandsen_eta_k(base, material.edge_tint)
    p[MAT["eta"]] = eta
    p[MAT["k"]] = k
    p[MAT["ior"]] = material.ior
    p[MAT["kd"]] = material.diffuse_strength
    p[MAT["ks"]] = material.specular_strength
    p[MAT["shininess"]] = material.shininess
    p[MAT["ambient"]] = material.ambient_strength
    p[MAT["ao"]] = material.ao
    if m.uses_albedo_table:
        ms_row(m, material, p)
    return p


def ms_row(m, material, p):
    """Fill the compensation fields of a material row ``p`` (float64, in place).

    Everything a kernel needs besides the E(mu, r) lookups
    (:mod:`pbrviz.brdf.multiscatter`), per material: ``ms_r`` the table's
    roughness coordinate, ``ms_kc`` = F_ms / (pi (1 - E_avg)) (kulla-conty),
    ``ms_f0`` = F at normal incidence (scale), and for the layered diffuse the
    Schlick bound (F0', f90') of the dielectric Fresnel, its F_ms and
    1 / (pi (1 - Es_avg)), and after the 36 fields the curve the kernels lerp in mu:
    1 - E at the table's ``N_MU`` nodes and this roughness (B beside each for the layered
    diffuse; 1 - Es instead for the layered diffuse under an uncompensated lobe,
    :func:`pbrviz.brdf.multiscatter.curve_step`),
    :func:`pbrviz.brdf.multiscatter.table_column`. Rows of models without
    compensation keep zeros there and have no curve.
    """
    t = ms_.albedo_table(ms_.variant_of(m))
    r = max(material.roughness, m.min_roughness)
    p[MAT["ms_r"]] = r
    # the E(mu) curve at this roughness (and B beside it for the layered diffuse): the
    # 2D tables' own interpolant, so the kernels lerp in mu only
    step = ms_.curve_step(m)
    at = ms_.CURVE_AT
    p[at:at + step * ms_.N_MU:step] = ms_.table_column(ms_.one_minus_E(t.variant), r)
    if step == 2:
        p[at + 1:at + 2 * ms_.N_MU:2] = ms_.table_column(t.B, r)
    sr, sg = np.sqrt(r), np.sqrt(t.r)             # linear in sqrt(r): exact for the bilinear interpolant
    E_avg = float(np.interp(sr, sg, t.E_avg))
    B_avg = float(np.interp(sr, sg, t.B_avg))
    gl_x, gl_w = np.polynomial.legendre.leggauss(64)
    c = 0.5 * (gl_x + 1)
    w2 = 0.5 * gl_w * 2 * c                       # 2 ∫ F(c) c dc

    def fresnel_of(row):
        return model_fresnel(m, c, np.broadcast_to(row, (c.size, row.size)))

    def f_ms(F_avg, e_avg):
        return F_avg**2 * e_avg / (1.0 - F_avg * (1.0 - e_avg))

    F_avg = w2 @ fresnel_of(p)                    # (3,)
    if m.multiscatter == "kulla-conty":
        p[MAT["ms_kc"]] = f_ms(F_avg, E_avg) / (np.pi * max(1.0 - E_avg, MS_ONE_MINUS_AVG_MIN))
    if m.multiscatter == "scale":
        p[MAT["ms_f0"]] = model_fresnel(m, np.ones(1), p[None, :])[0]
    if m.diffuse != "layered":
        return p
    # the dielectric part's Fresnel (metallic 0) and a Schlick curve above it
    pd = material_params(m.replace(diffuse="lambert", multiscatter="none", name="_dielectric"),
                         material.replace(metallic=0.0))
    cc = np.linspace(1e-3, 1.0, 4000)
    Fd = np.max(model_fresnel(m, cc, np.broadcast_to(pd, (cc.size, pd.size))), axis=-1)
    f90 = float(np.max(model_fresnel(m, np.zeros(1), pd[None, :])))
    w = (1.0 - cc) ** 5
    f0 = float(np.max((Fd - f90 * w) / (1.0 - w)))
    f0 = min(max(f0, 0.0), 1.0)
    Fd_avg = float(np.max(w2 @ fresnel_of(pd)))
    fms_d = float(f_ms(Fd_avg, E_avg)) if m.multiscatter == "kulla-conty" else 0.0
    p[MAT["ld_f0"]], p[MAT["ld_f90"]], p[MAT["ld_fms"]] = f0, f90, fms_d
    if step == 1:                                 # uncompensated lobe: the curve is 1 - Es
        p[at:at + ms_.N_MU] = ms_.es_curve(m, p[at:at + ms_.N_MU], ms_.table_column(t.B, r), f0, f90)

    def Es(mu):
        cE = ms_.ms_bilinear(ms_.one_minus_E(t.variant), mu, r)
        B = ms_.ms_bilinear(t.B, mu, r)
        return ms_.layered_spec_albedo(m, cE, B, f0, f90, fms_d)

    Es_avg = float(ms_.hemi_average(Es)) if m.multiscatter == "scale" else \
        f0 * (E_avg - B_avg) + f90 * B_avg + fms_d * (1.0 - E_avg)
    p[MAT["ld_norm"]] = 1.0 / (np.pi * max(1.0 - Es_avg, MS_ONE_MINUS_AVG_MIN))
    return p


def material_table(model_, materials) -> np.ndarray:
    """(M, MAT_STRIDE) float64 rows for a sequence of materials.

    Examples
    --------
    >>> import pbrviz
    >>> mats = [pbrviz.Material(roughness=0.2), pbrviz.Material(roughness=0.8, metallic=1.0)]
    >>> t = material_table("exact", mats)
    >>> t.shape                                  # one MAT_STRIDE row per material
    (2, 36)
    >>> bool((t[1] == material_params("exact", mats[1])).all())
    True
    >>> material_table("exact", []).shape
    (0, 36)
    """
    rows = [material_params(model_, mat) for mat in materials]
    return np.stack(rows) if rows else np.zeros((0, ms_.row_length(model(model_))))


def check_material_layers(model_, material: Material) -> None:
    """Refuse, in one line naming the key, a layer the model cannot compute.

    Examples
    --------
    >>> check_material_layers("filament", Material(clearcoat=1.0))      # Filament has a coat
    >>> check_material_layers("phong", Material(clearcoat=1.0))
    Traceback (most recent call last):
    ...
    pbrviz.validate.Invalid: Material clearcoat=1.0 needs a model with a clearcoat layer; model 'phong' has none
    >>> check_material_layers("vtk", Material(anisotropy=-0.5))
    Traceback (most recent call last):
    ...
    pbrviz.validate.Invalid: Material anisotropy=-0.5 is outside [0, 1], the range of model 'vtk''s anisotropy convention (vtk)
    """
    m = model(model_)
    for key in material.layers:
        why = layer_unsupported(m, key)
        if why is not None:
            value = material.sheen_color if key == "sheen" else getattr(material, key)
            name = "sheen_color" if key == "sheen" else key
            raise validate.Invalid(f"Material {name}={validate.show(value)} needs a model with a {key} layer; "
                                   f"model {m.name!r} {why}", key=name)
    if "anisotropy" in material.layers:
        lo, hi = ANISOTROPY_RANGE[m.anisotropy]
        if not lo <= material.anisotropy <= hi:
            raise validate.Invalid(f"Material anisotropy={material.anisotropy} is outside [{lo:g}, {hi:g}], "
                                   f"the range of model {m.name!r}'s anisotropy convention ({m.anisotropy})",
                                   key="anisotropy")


def layered_params(model_, material: Material) -> tuple[np.ndarray, np.ndarray]:
    """The material row and the layer row (``LAYER_STRIDE`` floats) of a layered material.

    The base row is :func:`material_params`' with the base's F0 seen under the
    coat where the model's coat says so (:func:`pbrviz.brdf.layer.layer_rows`);
    a material without layers gets exactly :func:`material_params` and a row of
    zeros with white coat tint.

    Examples
    --------
    >>> from pbrviz.brdf.layer import LAYER
    >>> row, lay = layered_params("filament", Material(roughness=0.5, anisotropy=0.5))
    >>> float(lay[LAYER["at"]]), float(lay[LAYER["ab"]])     # alpha (1 +- a), alpha = 0.25
    (0.375, 0.125)
    >>> bool((row == material_params("filament", Material(roughness=0.5))).all())
    True
    """
    m = model(model_)
    check_material_layers(m, material)
    return layer_rows(m, material, material_params(m, material))
