"""Cross-check pbrviz's ``vtk`` model against VTK's own PBR mode, pixel by pixel.

Length: one module on purpose: the cross-check is one recipe (VTK's frame, the
shared surface, pbrviz's shading of it -- textured or not -- and the byte and
ΔE comparison), and its report names every step.

:func:`crosscheck` renders a scene with VTK (:mod:`pbrviz.render.vtk_backend`)
and shades **the same visible surface** with pbrviz, then counts bytes.

The shared surface
------------------
VTK's rasteriser decides which triangle each pixel sees and interpolates
position and normal across it; ray casting the analytic sphere instead would
compare two different surfaces (a tessellated sphere is not a sphere). So
the surface is read back from VTK itself: after the PBR render, a
``vtkValuePass`` in floating-point mode renders, over the same actors,
camera and window, the view-coordinate position and normal of every vertex
as point arrays (one component per pass) and the triangle index as a cell
array. The rasteriser interpolates those exactly as it interpolates the
``vertexVC`` / ``normalVC`` varyings of the PBR shader, so pbrviz shades the
very fragments VTK shaded. Normals are renormalised and negated on back
faces (from the triangle's winding, as ``gl_FrontFacing``); material ids come
from the object each triangle belongs to.

The G-buffer and the scene's lights are kept in VTK's **view coordinates**
(camera at the origin, lights moved by the same view matrix VTK uses), which
is where VTK's shader computes; the BRDF is invariant under the rotation, and
float32 rounding then follows VTK's. The shading is
:func:`pbrviz.render.shading.shade` with the OpenCL backend and the model
``vtk-bytes`` (``vtk`` with VTK's own float32 operation order for D).

Which pixels count
------------------
Interior pixels: covered pixels whose whole (2 erode + 1)² neighbourhood is
covered by the same object (silhouettes and places where two objects meet are
excluded: there a pixel centre's coverage is a coin toss between rasterisers),
and, for spot lights, at least ``erode`` pixels from the cone's hard edge.

Colour difference
-----------------
VTK writes pow(Lo, 1/2.2): bytes are decoded with gamma 2.2 (not the sRGB
curve) to linear RGB with sRGB/Rec. 709 primaries, then to XYZ
(``colour.sRGB_to_XYZ(..., apply_cctf_decoding=False)``, D65), to CIE Lab
(``colour.XYZ_to_Lab``, D65) and compared with CIE ΔE 2000 (``colour.delta_E``).

Environments (image-based lighting)
------------------------------------
When the scene has an ``environment``, VTK renders it through its IBL
(``set_environment_texture``, :mod:`pbrviz.render.vtk_backend.environment`) and pbrviz adds
the ``vtk`` IBL variant (:func:`pbrviz.ibl.vtk_model.vtk_ibl_radiance`: VTK's
BRDF table, spherical harmonics and prefiltered cube map, reproduced in
float64) to the lights' radiance on the same surface, in world coordinates,
before VTK's ``pow(x, 1/2.2)``. The report adds the fractions within 1 and 2
levels (``within_1_fraction``, ``within_2_fraction``), the environment and
VTK's IBL parameters (``ibl``).

Textures
--------
A textured material goes to VTK with the same texels, uvs and tangents
(:mod:`pbrviz.render.vtk_backend.textures`: base colour and emissive flagged sRGB,
one ORM texture, the normal map with the polydata's tangents, the factors);
pbrviz runs its material pass (:mod:`pbrviz.render.texturing`) on VTK's
fragments moved back to world coordinates, spheres and planes by the object VTK
drew (textured meshes are refused: the fragments' barycentrics are not read back
yet), and shades the per-pixel rows in view coordinates. ``mipmap=False`` (the
default) has VTK read level 0 bilinearly: where the texture is magnified that is
pbrviz's read exactly, and the bytes differ only by llvmpipe's 8-bit filter
weights (tests/test_crosscheck_textures.py says by how much). ``mipmap=True``
compares the two level-of-detail rules where the texture is minified: VTK's
from screen-space derivatives (the longer axis of the footprint), pbrviz's from
the isotropic ray cone.

Layers
------
A material's clear coat and anisotropy go to VTK as VTK's own settings
(``SetCoatStrength``, ``SetCoatRoughness``, ``SetCoatIOR``, ``SetCoatColor``,
``SetAnisotropy``, ``SetAnisotropyRotation``), an anisotropic object with its point
tangents (a sphere's dP/du, a plane's axis, a mesh's own), read back with the surface
as VTK's shader interpolates them; pbrviz shades the ``vtk`` coat and anisotropy
(:mod:`pbrviz.brdf.layer`) with those tangents. Term by term against VTK's shader
(vtkOpenGLPolyDataMapper, vtkPBRFunctions.glsl): the coat lobe c D V F_c with VTK's D
and its visibility of alpha = r, n.h and h.l clamped as the base's; Fc = c F_c; base
diffuse x (1 - Fc), base specular x (1 - Fc)², both x mix(1, coat colour, c); the base
F0 from ``ComputeReflectanceOfBaseLayer``; anisotropy's aspect sqrt(1 - 0.9 a) with
alpha / aspect and alpha aspect floored at 0.001, the anisotropic visibility with
those widths (not r), the tangent turned by the rotation about the normal, then made
orthogonal to it (pbrviz: the other order, the same frame). The differences left:
pbrviz keeps the coat's alpha >= ``ALPHA_MIN`` (VTK's D has no floor: one pixel one
level off at coat roughness 0); VTK has no sheen (dropped, and said); VTK reads no
coat normal map here (pbrviz has none).

The physically consistent model
-------------------------------
VTK's visibility term uses alpha = r where its D uses alpha = r².
``consistent_model_delta_e_mean`` is the ΔE between VTK's image and the
``vtk`` model with that one inconsistency fixed
(``model("vtk").replace(alpha_g="alpha")``), shaded on the same G-buffer: it
isolates exactly how far the mismatch moves the image. ``filament_delta_e_mean``
does the same for the ``filament`` preset (which also differs in diffuse
weight, f90 and horizon handling): how far the nearest other preset is.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .models import model as get_model
from .scene.types import DirectionalLight, PointLight, Scene, SpotLight
from .atomic import strict_json, write_atomic
from .constants import RENDER_BYTES_PER_PIXEL, SPHERE_RESOLUTION_RANGE
from .ibl import vtk_model
from .memory import check_memory
from .render.api import parse_size, scene_argument
from .render.gbuffer import GBuffer
from .render.shade_np import encode_gamma, quantize8
from .render.shading import shade
from .render.vtk_backend import (environment as vtk_environment, quantize_colors, render_vtk_frame,
                                 vtk_bytes_model, vtk_expressible)
from .scene.errors import argument
from .validate import integer
from .render.texturing import needs_material_pass
from .render.texturing import PLANE, SPHERE, material_pass
from .render.visibility import scene_geometry
from .render.layered import TANGENT_PIXEL, check_layered_scene, layer_tables, needs_layers
from .render.vtk_backend import VTKUnsupported
from .scene.types import Plane, Sphere

__all__ = ["crosscheck", "CrosscheckReport", "interior_mask", "delta_e_2000", "REPORT_KEYS",
           "consistent_model"]

#: Keys every :meth:`CrosscheckReport.to_json` has.
REPORT_KEYS = ("identical_fraction", "max_byte_diff", "delta_e_mean", "delta_e_p99",
               "interior_pixels", "vtk_version", "consistent_model_delta_e_mean",
               "within_1_fraction", "within_2_fraction")


def consistent_model():
    """The ``vtk`` model with alpha = r² in the visibility term too (VTK's one inconsistency fixed).

    Examples
    --------
    >>> m = consistent_model()
    >>> m.name, m.alpha_g                   # VTK's model, with alpha = r^2 in V as in D
    ('vtk-consistent', 'alpha')
    >>> get_model("vtk").alpha_g            # VTK itself hands V the roughness r
    'roughness'
    """
    return get_model("vtk").replace(alpha_g="alpha", name="vtk-consistent")


@dataclass
class CrosscheckReport:
    """Agreement between VTK's PBR image and pbrviz's ``vtk`` model on VTK's own surface.

    Attributes
    ----------
    identical_fraction : float — interior pixels with all three bytes equal
    max_byte_diff : int — largest ``|difference|`` of one channel over interior pixels
    delta_e_mean, delta_e_p99 : float — CIE ΔE 2000 over interior pixels
    interior_pixels : int
    vtk_version : str
    consistent_model, consistent_model_delta_e_mean : the consistent model and its
        mean ΔE to VTK on interior pixels; filament_delta_e_mean likewise for ``filament``
    byte_diff_histogram : list of int — interior pixel counts by max channel difference
    scene_name, size, model, not_matched, quantized, timings
    vtk_image, pbrviz_image, interior, delta_e : the arrays (not in the JSON)

    Examples
    --------
    >>> import dataclasses
    >>> [f.name for f in dataclasses.fields(CrosscheckReport)][:4]   # what crosscheck() measures
    ['identical_fraction', 'max_byte_diff', 'delta_e_mean', 'delta_e_p99']
    """

    identical_fraction: float
    max_byte_diff: int
    delta_e_mean: float
    delta_e_p99: float
    interior_pixels: int
    vtk_version: str
    consistent_model: str
    consistent_model_delta_e_mean: float
    filament_delta_e_mean: float
    byte_diff_histogram: list
    scene_name: str
    size: tuple
    model: str
    erode: int
    not_matched: list
    quantized: list
    timings: dict
    vtk_image: np.ndarray = field(repr=False)
    pbrviz_image: np.ndarray = field(repr=False)
    interior: np.ndarray = field(repr=False)
    delta_e: np.ndarray = field(repr=False)
    consistent_image: np.ndarray = field(repr=False, default=None)
    within_1_fraction: float = math.nan
    within_2_fraction: float = math.nan
    environment: str | None = None
    ibl: dict | None = None

    def to_dict(self) -> dict:
        """The figures as plain JSON-able values (no arrays)."""
        skip = {"vtk_image", "pbrviz_image", "interior", "delta_e", "consistent_image"}
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in skip}
        d["size"] = list(self.size)
        return d

    def to_json(self, path=None, *, indent: int = 2) -> str:
        """The report as strict JSON text (a figure over no pixels is ``null``); also written to
        ``path`` (whole or not at all) when given."""
        text = strict_json(self.to_dict(), indent=indent, sort_keys=False) + "\n"
        if path is not None:
            write_atomic(Path(path), lambda p: p.write_text(text))
        return text

    def summary(self) -> str:
        """A small table of the agreement figures."""
        rows = [("scene", self.scene_name), ("size", "x".join(map(str, self.size))),
                ("vtk version", self.vtk_version), ("interior pixels", f"{self.interior_pixels}"),
                ("byte-identical", f"{100 * self.identical_fraction:.3f} %"),
                ("within 1 / 2 levels", f"{100 * self.within_1_fraction:.3f} % / "
                                        f"{100 * self.within_2_fraction:.3f} %"),
                ("max byte diff", f"{self.max_byte_diff}"),
                ("dE2000 mean", f"{self.delta_e_mean:.4f}"),
                ("dE2000 p99", f"{self.delta_e_p99:.4f}"),
                (f"dE mean {self.consistent_model}", f"{self.consistent_model_delta_e_mean:.3f}"),
                ("dE mean filament", f"{self.filament_delta_e_mean:.3f}")]
        if self.environment is not None:
            rows.insert(2, ("environment", f"{self.environment} (VTK's IBL vs the 'vtk' IBL "
                                           f"variant)"))
        w = max(len(k) for k, _ in rows)
        lines = [f"{k:<{w}}  {v}" for k, v in rows]
        if self.not_matched:
            lines.append("not matched (compared without):")
            lines += [f"  - {c}" for c in self.not_matched]
        return "\n".join(lines)

    def figure(self):
        """VTK, pbrviz, the ``|difference|`` heatmap and the ΔE map, as a matplotlib Figure (Agg, no window)."""
        from matplotlib.figure import Figure

        diff = np.abs(self.vtk_image.astype(np.int16) - self.pbrviz_image.astype(np.int16)).max(-1)
        fig = Figure(figsize=(17, 4.8), dpi=100, layout="constrained")
        axs = fig.subplots(1, 4)
        axs[0].imshow(self.vtk_image, interpolation="nearest")
        axs[0].set_title(f"VTK {self.vtk_version} PBR")
        axs[1].imshow(self.pbrviz_image, interpolation="nearest")
        ibl = " + 'vtk' IBL variant" if self.environment is not None else ""
        axs[1].set_title(f"pbrviz '{self.model}'{ibl}, same surface")
        im = axs[2].imshow(diff, cmap="magma", vmin=0, vmax=max(1, int(diff.max())),
                           interpolation="nearest")
        if self.interior.any():
            axs[2].contour(self.interior, levels=[0.5], colors="c", linewidths=0.6)
        axs[2].set_title("|byte diff| (max channel)\ncyan: edge of the interior")
        fig.colorbar(im, ax=axs[2], shrink=0.8)
        de = np.ma.masked_where(~self.interior, self.delta_e)
        top = float(de.max()) if self.interior.any() else 0.0
        im = axs[3].imshow(de, cmap="viridis", vmin=0, vmax=max(0.1, top),
                           interpolation="nearest")
        axs[3].set_facecolor("0.85")
        axs[3].set_title("ΔE2000 on interior pixels\n(grey: excluded)")
        fig.colorbar(im, ax=axs[3], shrink=0.8)
        for a in axs:
            a.set_xticks([])
            a.set_yticks([])
        w, h = self.size
        fig.suptitle(f"{self.scene_name} ({w}x{h}): {100 * self.identical_fraction:.3f} % of "
                     f"{self.interior_pixels} interior pixels byte-identical, max diff "
                     f"{self.max_byte_diff}, ΔE2000 mean {self.delta_e_mean:.4f} / p99 "
                     f"{self.delta_e_p99:.4f}\n{self.consistent_model} (alpha = r² in V too): "
                     f"ΔE mean {self.consistent_model_delta_e_mean:.3f};  filament: ΔE mean "
                     f"{self.filament_delta_e_mean:.3f}")
        return fig

    def save_heatmap(self, path) -> Path:
        """Write :meth:`figure` as a PNG (whole or not at all)."""
        path = Path(path)
        if path.suffix.lower() != ".png":
            raise ValueError(f"heatmap file {path.name}: the extension must be .png")
        fig = self.figure()
        write_atomic(path, lambda p: fig.savefig(p, format="png"))
        return path


def _window_all(ok: np.ndarray, r: int) -> np.ndarray:
    """True where every pixel of the (2r+1)² window is True (outside the image counts False)."""
    if r <= 0:
        return ok.copy()
    H, W = ok.shape
    pad = np.zeros((H + 2 * r, W + 2 * r), dtype=bool)
    pad[r:r + H, r:r + W] = ok
    out = np.ones_like(ok)
    for dy in range(2 * r + 1):
        for dx in range(2 * r + 1):
            out &= pad[dy:dy + H, dx:dx + W]
    return out


def interior_mask(actor: np.ndarray, erode: int = 2) -> np.ndarray:
    """Covered pixels whose (2 erode + 1)² neighbourhood is all covered by the same object.

    Examples
    --------
    >>> a = -np.ones((7, 7), int); a[1:6, 1:6] = 0; a[1:6, 4:6] = 1
    >>> interior_mask(a, erode=1).astype(int)[3]
    array([0, 0, 1, 0, 0, 0, 0])
    """
    actor = np.asarray(actor)
    r = int(erode)
    inner = actor >= 0
    if r <= 0:
        return inner
    H, W = actor.shape
    pad = np.full((H + 2 * r, W + 2 * r), -1, dtype=actor.dtype)
    pad[r:r + H, r:r + W] = actor
    for dy in range(2 * r + 1):
        for dx in range(2 * r + 1):
            inner &= pad[dy:dy + H, dx:dx + W] == actor
    return inner


def delta_e_2000(rgb8_a, rgb8_b) -> np.ndarray:
    """CIE ΔE 2000 between two 8-bit images encoded with pure gamma 2.2 (as VTK writes).

    Bytes -> (b/255)^2.2 linear RGB (sRGB primaries) -> XYZ (D65) -> Lab (D65) -> ΔE2000.

    Examples
    --------
    >>> a = np.array([[10, 20, 30], [0, 0, 0]], dtype=np.uint8)
    >>> b = np.array([[10, 20, 30], [255, 255, 255]], dtype=np.uint8)
    >>> delta_e_2000(a, b).round(3).tolist()   # equal bytes: 0; black to white: L* 0 -> 100
    [0.0, 100.0]
    """
    import colour

    def lab(x):
        lin = (np.asarray(x, dtype=np.float64) / 255.0) ** 2.2
        xyz = colour.sRGB_to_XYZ(lin, apply_cctf_decoding=False)
        return colour.XYZ_to_Lab(xyz)

    return np.asarray(colour.delta_E(lab(rgb8_a), lab(rgb8_b), method="CIE 2000"))


def _to_view(scene: Scene, Mv: np.ndarray) -> Scene:
    """The scene's lights moved into view coordinates (camera at the origin)."""
    R, t = Mv[:3, :3], Mv[:3, 3]
    lights = []
    for lt in scene.lights:
        if isinstance(lt, DirectionalLight):
            d = np.asarray(lt.direction, float)
            lights.append(dataclasses.replace(lt, direction=tuple(R @ (d / np.linalg.norm(d)))))
        elif isinstance(lt, SpotLight):
            d = np.asarray(lt.direction, float)
            lights.append(dataclasses.replace(lt, position=tuple(R @ np.asarray(lt.position, float) + t),
                                              direction=tuple(R @ (d / np.linalg.norm(d)))))
        elif isinstance(lt, PointLight):
            lights.append(dataclasses.replace(lt, position=tuple(R @ np.asarray(lt.position, float) + t)))
        else:
            raise TypeError(f"{type(lt).__name__} is not a pbrviz light")
    return dataclasses.replace(scene, lights=lights)


def _cone_edges(scene_vc: Scene, P: np.ndarray, cov: np.ndarray, erode: int) -> np.ndarray:
    """Pixels within ``erode`` of a spot light's hard cone edge (True = keep)."""
    keep = np.ones(cov.shape, dtype=bool)
    for lt in scene_vc.lights:
        if not isinstance(lt, SpotLight) or lt.cone_angle >= 90.0:
            continue
        d = np.asarray(lt.direction, float)
        L = P - np.asarray(lt.position, float)
        with np.errstate(invalid="ignore"):
            cosa = np.sum(L * d, axis=-1) / np.linalg.norm(L, axis=-1)
        inside = np.where(cov, cosa >= math.cos(math.radians(lt.cone_angle)), False)
        r = max(int(erode), 1)
        keep &= _window_all(inside, r) | _window_all(~inside, r)
    return keep


def crosscheck(scene, *, size=None, erode: int = 2, sphere_resolution: int = 96,
               model=None, mipmap: bool = False, anisotropy: float | None = None) -> CrosscheckReport:
    """Render ``scene`` with VTK and with pbrviz's ``vtk`` model on VTK's surface; compare bytes.

    Parameters
    ----------
    scene : Scene or str
        A Scene, a built-in name or a scene file (:func:`pbrviz.scene.load_scene`).
        Features VTK cannot express are replaced by :func:`~pbrviz.render.vtk_backend.vtk_expressible`
        on both sides and listed in ``report.not_matched``.
    size : (w, h), "WxH" or int, optional
        Image size; defaults to the scene's.
    erode : int, default 2
        Interior pixels are ``erode`` pixels away from silhouettes, object
        boundaries and spot-cone edges.
    sphere_resolution : int, default 96
        Tessellation of spheres for VTK.
    model : str or BRDFModel, optional
        pbrviz's side; default ``vtk-bytes`` (the ``vtk`` model with VTK's
        float32 operation order).
    mipmap : bool, default False
        Textured scenes: VTK mip-maps its textures and filters them trilinearly
        (pbrviz: its own pyramid at the ray-cone level of detail); off, VTK reads
        level 0 bilinearly, which is pbrviz's read wherever the texture is
        magnified (see "Textures" in the module docstring).
    anisotropy : float, optional
        VTK's MaximumAnisotropicFiltering of those textures (None: VTK's default, 4,
        which it applies with mip-maps; pbrviz's filtering is isotropic, 1).

    Returns
    -------
    CrosscheckReport

    Examples
    --------
    >>> rep = crosscheck("spheres", size=64)                 # VTK offscreen vs the vtk-bytes model
    >>> bool(rep.interior_pixels > 0 and rep.max_byte_diff <= 1)   # VTK's bytes within one level
    True
    >>> rep.model, rep.vtk_image.shape == rep.pbrviz_image.shape == (64, 64, 3)
    ('vtk-bytes', True)
    """
    # the arguments first, then the scene (a Scene built in Python gets a scene file's checks)
    erode = argument(erode, integer(lo=0, hi=64), name="erode", caller="crosscheck")
    lo, hi = SPHERE_RESOLUTION_RANGE
    sphere_resolution = argument(sphere_resolution, integer(lo=lo, hi=hi), name="sphere_resolution",
                                 caller="crosscheck")
    override = parse_size(size)
    m = get_model(model) if model is not None else _default_model()
    scene = scene_argument(scene, caller="crosscheck")
    w, h = override or (scene.width, scene.height)
    check_memory(w * h * RENDER_BYTES_PER_PIXEL["crosscheck"], f"crosscheck {w}x{h}", hint="; use a smaller size")
    t0 = time.perf_counter()
    s2, changes = vtk_expressible(scene)
    s2, quantized = quantize_colors(s2)
    fr = render_vtk_frame(s2, w, h, surface=True, sphere_resolution=sphere_resolution, mipmap=mipmap,
                          anisotropy=anisotropy)
    t1 = time.perf_counter()

    cov = fr.actor >= 0
    names = s2.material_names()
    mat_of_obj = np.array([names.index(o.material) for o in s2.objects] + [-1], dtype=np.int32)
    mid = np.where(cov, mat_of_obj[fr.actor], -1).astype(np.int32)
    P = np.where(cov[..., None], np.nan_to_num(fr.position_vc), 0.0)
    N = np.where(cov[..., None], np.nan_to_num(fr.normal_vc), 0.0)
    gb = GBuffer(P, N, mid, cov, np.where(cov, np.linalg.norm(P, axis=-1), np.inf), np.zeros(3))
    svc = _to_view(s2, fr.view_matrix)
    cm = consistent_model()
    if needs_material_pass(s2):   # the material pass on VTK's surface, in world coordinates
        (lin, img), (lin_c, img_c), (lin_f, img_f) = (
            _textured_shade(gb, s2, svc, fr, mm) for mm in (m, cm, get_model("filament")))
    elif needs_layers(s2):        # clear coat and anisotropy, VTK's tangents
        (lin, img), (lin_c, img_c), (lin_f, img_f) = (
            _layered_shade(gb, s2, svc, fr, mm) for mm in (m, cm, get_model("filament")))
    else:
        lin, img = shade(gb, svc, m, backend="opencl")
        lin_c, img_c = shade(gb, svc, cm, backend="opencl")
        lin_f, img_f = shade(gb, svc, get_model("filament"), backend="opencl")
    env = getattr(s2, "environment", None)
    env_desc = ibl_info = None
    if env is not None:
        # VTK's IBL term on VTK's own surface, in world coordinates, added to every
        # model's lights before VTK's pow(x, 1/2.2) (so the consistent / filament
        # figures still isolate the direct-light differences)
        Rv = fr.view_matrix[:3, :3]
        with np.errstate(invalid="ignore", divide="ignore"):
            V = -P / np.linalg.norm(P, axis=-1, keepdims=True)
        ibl = vtk_model.vtk_ibl_radiance(s2, N @ Rv, np.nan_to_num(V) @ Rv, mid)
        back = vtk_environment.vtk_background(s2, w, h)   # VTK's skybox, or the background colour
        img, img_c, img_f = (_vtk_bytes(x + ibl, np.where(cov[..., None], im, back), cov)
                             for x, im in ((lin, img), (lin_c, img_c), (lin_f, img_f)))
        env_desc = repr(env) if not isinstance(env, np.ndarray) else f"array {env.shape}"
        ibl_info = {**vtk_model.VTK_IBL, "anisotropy": vtk_environment.ENV_ANISOTROPY}
    t2 = time.perf_counter()

    inner = interior_mask(fr.actor, erode) & _cone_edges(svc, P, cov, erode)
    vimg = fr.image
    diff = np.abs(vimg.astype(np.int16) - img.astype(np.int16)).max(-1)
    n_in = int(inner.sum())
    de = np.zeros(cov.shape)
    de[cov] = delta_e_2000(vimg[cov], img[cov])
    if n_in:
        d_in = diff[inner]
        ident = float(np.mean(d_in == 0))
        mx = int(d_in.max())
        hist = np.bincount(d_in, minlength=2).tolist()
        w1, w2 = float(np.mean(d_in <= 1)), float(np.mean(d_in <= 2))
        de_mean, de_p99 = float(de[inner].mean()), float(np.percentile(de[inner], 99))
        dc = float(delta_e_2000(vimg[inner], img_c[inner]).mean())
        dfil = float(delta_e_2000(vimg[inner], img_f[inner]).mean())
    else:
        ident, mx, hist, de_mean, de_p99, dc, dfil = math.nan, 0, [], math.nan, math.nan, math.nan, math.nan
        w1 = w2 = math.nan
    t3 = time.perf_counter()
    return CrosscheckReport(
        identical_fraction=ident, max_byte_diff=mx, delta_e_mean=de_mean, delta_e_p99=de_p99,
        interior_pixels=n_in, vtk_version=fr.vtk_version, consistent_model=cm.name,
        consistent_model_delta_e_mean=dc, filament_delta_e_mean=dfil,
        byte_diff_histogram=hist, scene_name=scene.name, size=(w, h), model=m.name,
        erode=erode, not_matched=list(changes), quantized=list(quantized),
        timings={"vtk": t1 - t0, "pbrviz": t2 - t1, "compare": t3 - t2, "total": t3 - t0},
        vtk_image=vimg, pbrviz_image=img, interior=inner, delta_e=de, consistent_image=img_c,
        within_1_fraction=w1, within_2_fraction=w2, environment=env_desc, ibl=ibl_info)


def _textured_shade(gb, s2, svc, fr, m):
    """(linear, bytes) of a textured scene on VTK's surface: the material pass on the G-buffer
    moved back to world coordinates (the primitives are the scene's: spheres and planes by
    the object VTK drew at each pixel), shading in view coordinates with its per-pixel rows,
    emission added before VTK's pow(x, 1/2.2)."""
    R, t = fr.view_matrix[:3, :3], fr.view_matrix[:3, 3]
    cov = gb.mask
    kind = np.zeros(cov.shape, np.int8)
    index = np.full(cov.shape, -1, np.int64)
    n_s = n_p = 0
    for i, ob in enumerate(s2.objects):
        at = fr.actor == i
        if isinstance(ob, Sphere):
            kind[at], index[at], n_s = SPHERE, n_s, n_s + 1
        elif isinstance(ob, Plane):
            kind[at], index[at], n_p = PLANE, n_p, n_p + 1
        elif at.any() and (s2.materials[ob.material].is_textured):
            raise VTKUnsupported("textured meshes: the cross-check has VTK's triangle but not its "
                                 "barycentrics yet (spheres and planes only)")
    Pw = (np.asarray(gb.position, np.float64) - t) @ R      # R^T (P - t), row by row
    Nw = np.asarray(gb.normal, np.float64) @ R
    cam = np.asarray(s2.camera.position, np.float64)
    gw = GBuffer(Pw, Nw, gb.material_id, cov, gb.depth, cam, prim_kind=kind, prim_index=index)
    mp = material_pass(gw, s2, m, scene_geometry(s2), backend="numpy")
    g2 = mp.gbuffer
    gv = GBuffer(gb.position, np.asarray(g2.normal, np.float64) @ R.T, g2.material_id, cov, gb.depth,
                 np.zeros(3))
    lin, img = shade(gv, svc, m, backend="opencl", table=mp.table)
    lin = np.asarray(lin, np.float64) + mp.emission
    return lin, _vtk_bytes(lin, img, cov)


def _layered_shade(gb, s2, svc, fr, m):
    """(linear, bytes) of a scene with layered materials on VTK's surface: the layer rows of
    model ``m`` and, for anisotropic materials, VTK's own interpolated tangents (view
    coordinates; pbrviz makes them orthogonal to the normal and turns them by the material's
    rotation, as VTK's shader does in the other order: the same frame)."""
    check_layered_scene(s2)
    rows, lay = layer_tables(m, s2)
    rules = np.zeros((len(rows) + 1, 4))
    for i, name in enumerate(s2.material_names()):
        if s2.materials[name].anisotropy != 0.0:
            rules[i, 3] = TANGENT_PIXEL
    if fr.tangent_vc is None:
        rules[:, 3] = 0.0
        g = gb
    else:
        g = dataclasses.replace(gb, tangent=np.where(gb.mask[..., None], np.nan_to_num(fr.tangent_vc), 0.0))
    return shade(g, svc, m, backend="opencl", table=rows, layers=lay, tangent_rules=rules)


def _vtk_bytes(linear, image, cov):
    """VTK's output encoding of linear radiance: pow(x, 1/2.2), 8 bits; background bytes kept."""
    out = np.array(image, copy=True)
    out[cov] = quantize8(encode_gamma(np.asarray(linear, np.float64)[cov], 1.0 / 2.2))
    return out


def _default_model():
    return vtk_bytes_model()
