"""pbrviz's textured materials handed to VTK's PBR mode: the same texels, uvs and tangents.

VTK's textured PBR (vtkProperty, VTK >= 9.0): ``SetBaseColorTexture`` (albedo,
sRGB: ``vtkTexture.UseSRGBColorSpaceOn``, decoded by the GPU before filtering,
as pbrviz decodes before building its pyramid), ``SetORMTexture`` (R occlusion,
G roughness, B metallic, times the property's roughness and metallic),
``SetNormalTexture`` with ``SetNormalScale`` (the polydata's tangents; VTK
builds B = cross(N, T), handedness +1), ``SetEmissiveTexture`` (sRGB) with
``SetEmissiveFactor``, ``SetOcclusionStrength``.

What goes to VTK is level 0 of each pbrviz texture as 8 bits: a colour texture
re-encoded to sRGB (the inverse of pbrviz's decode of an 8-bit file: the same
bytes), a data or normal texture as round(255 x). VTK's image rows start at the
bottom, and its texture coordinate t at the bottom: rows are flipped and
t = 1 - v (docs/textures.md), so a texel lands where pbrviz puts it. The uv of
each vertex is pbrviz's own: the plane's and the sphere's analytic maps
(:mod:`pbrviz.texture.uv_np`) at the vertices, a mesh's ``uvs``; tangents likewise.

What VTK cannot take is refused (:class:`VTKUnsupported`): slots with different
uv sets or transforms (VTK has one texture coordinate array), a left-handed
tangent (w = -1), an ORM whose occlusion / roughness / metallic textures differ
in size, uv set or transform.
"""

from __future__ import annotations

import numpy as np

from .model import VTKUnsupported
from ..._pyvista import pyvista
from ..._pyvista import vtk as vtk_module
from ...scene.types import Mesh, Plane, Sphere
from ...texture import uv_np
from ..visibility import plane_axes

__all__ = ["texture_bytes", "vertex_uv_tangents", "vertex_tangents", "apply_textures"]


def _encode_srgb(c):
    c = np.clip(np.asarray(c, np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def texture_bytes(tex, *, channels=3) -> np.ndarray:
    """Level 0 of a pbrviz Texture as (H, W, channels) uint8, row 0 the top: sRGB re-encoded
    for an sRGB texture (RGB; alpha linear), else round(255 x).

    Examples
    --------
    >>> import numpy as np
    >>> from pbrviz.texture.io import texture_from_image
    >>> grey = np.full((2, 2, 3), 128 / 255)
    >>> texture_bytes(texture_from_image(grey, name="g"))[0, 0].tolist()   # decoded, then encoded back
    [128, 128, 128]
    """
    a = np.asarray(tex.levels[0], np.float64)[..., :channels].copy()
    if tex.colour_space == "srgb":
        a[..., :min(3, channels)] = _encode_srgb(a[..., :min(3, channels)])
    return np.clip(np.rint(a * 255.0), 0, 255).astype(np.uint8)


def _vtk_texture(img: np.ndarray, *, srgb: bool, wrap: int, mipmap: bool, interpolate: bool,
                 anisotropy: float | None = None):
    vtk, pv = vtk_module(), pyvista()
    h, w, c = img.shape
    data = pv.ImageData(dimensions=(w, h, 1))
    data.point_data["texels"] = np.ascontiguousarray(img[::-1]).reshape(-1, c)   # VTK: bottom row first
    data.point_data.active_scalars_name = "texels"
    t = vtk.vtkTexture()
    t.SetInputData(data)
    t.SetInterpolate(bool(interpolate))
    t.SetMipmap(bool(mipmap))
    if srgb:
        t.UseSRGBColorSpaceOn()
    t.SetColorModeToDirectScalars()
    if anisotropy is not None:   # VTK's default 4 applies with mip-maps (llvmpipe: probes along the long axis)
        t.SetMaximumAnisotropicFiltering(float(anisotropy))
    if wrap == 33071:
        t.SetWrap(vtk.vtkTexture.ClampToEdge)
    elif wrap == 33648:
        t.SetWrap(vtk.vtkTexture.MirroredRepeat)
    else:
        t.SetWrap(vtk.vtkTexture.Repeat)
    return t


def vertex_uv_tangents(ob, pts: np.ndarray, ref):
    """(uv (N, 2) glTF's, tangents (N, 3)) at the polydata points of one object.

    Examples
    --------
    >>> import numpy as np
    >>> from pbrviz.scene.types import Plane
    >>> from pbrviz.texture.types import TextureRef
    >>> p = Plane(point=(0, 0, 0), normal=(0, 0, 1), size=2.0)
    >>> uv, t = vertex_uv_tangents(p, np.array([[0.0, 0.0, 0.0]]), TextureRef("x"))
    >>> uv.tolist()
    [[0.5, 0.5]]
    """
    if isinstance(ob, Plane):
        n = np.asarray(ob.normal, np.float64)
        n = n / np.linalg.norm(n)
        u, _ = plane_axes(n)
        uv = uv_np.plane_uv(pts, ob.point, n, u, float(ob.size))
        tan = np.tile(u, (len(pts), 1))
    elif isinstance(ob, Sphere):
        uv = uv_np.sphere_uv(pts, ob.center)
        tan = uv_np.sphere_tangent(pts, ob.center)[:, :3]
    elif isinstance(ob, Mesh):
        a = ob.uvs if ref.tex_coord == 0 else ob.uvs1
        if a is None:
            raise VTKUnsupported(f"mesh {ob.source or ''}: no uv set {ref.tex_coord}")
        uv = np.asarray(a, np.float64)
        if ob.tangents is not None:
            if np.any(ob.tangents[:, 3] < 0):
                raise VTKUnsupported("a left-handed tangent (w = -1): VTK's PBR mode builds "
                                     "B = cross(N, T) only")
            tan = np.asarray(ob.tangents[:, :3], np.float64)
        else:
            tan = np.tile([1.0, 0.0, 0.0], (len(pts), 1))
    else:
        raise TypeError(f"{type(ob).__name__} is not a pbrviz scene object")
    if ref.has_transform:
        uv = ref.apply(uv)
    return uv, tan


def vertex_tangents(ob, pts: np.ndarray) -> np.ndarray:
    """(N, 3) tangents at the polydata points of one object, as pbrviz's layered shading
    takes them: a plane's axis_u, a sphere's dP/du (``uv_np.sphere_tangent``), a mesh's own
    (VTK builds B = cross(N, T): a left-handed one is refused).

    Examples
    --------
    >>> import numpy as np
    >>> from pbrviz.scene.types import Sphere
    >>> vertex_tangents(Sphere(), np.array([[1.0, 0.0, 0.0]])).tolist()   # +x on the equator: dP/du = +y
    [[-0.0, 1.0, 0.0]]
    """
    if isinstance(ob, Plane):
        n = np.asarray(ob.normal, np.float64)
        u, _ = plane_axes(n / np.linalg.norm(n))
        return np.tile(u, (len(pts), 1))
    if isinstance(ob, Sphere):
        return uv_np.sphere_tangent(pts, ob.center)[:, :3]
    if isinstance(ob, Mesh) and ob.tangents is not None:
        if np.any(ob.tangents[:, 3] < 0):
            raise VTKUnsupported("a left-handed tangent (w = -1): VTK's PBR mode builds B = cross(N, T) only")
        return np.asarray(ob.tangents[:, :3], np.float64)
    raise VTKUnsupported(f"{type(ob).__name__} without tangents: VTK's anisotropy needs point tangents")


def _one_uv_frame(refs: dict) -> object:
    first = next(iter(refs.values()))
    key = lambda r: (r.tex_coord, r.offset, r.rotation, r.scale)   # noqa: E731
    if any(key(r) != key(first) for r in refs.values()):
        raise VTKUnsupported("texture slots with different uv sets or transforms: VTK's PBR mode "
                             "has one texture coordinate array")
    return first


def apply_textures(prop, poly, ob, pts: np.ndarray, scene, mat, *, mipmap: bool = False,
                   anisotropy: float | None = None) -> None:
    """Give VTK the material's textures: tcoords (u, 1 - v) and tangents on ``poly``, the
    textures and factors on ``prop`` (see the module docstring). ``mipmap``: VTK builds
    mip-maps and filters trilinearly (else bilinear, level 0 only); ``anisotropy``: VTK's
    MaximumAnisotropicFiltering (None: VTK's default, 4, which it applies with mip-maps)."""
    refs = mat.textures()
    prop.SetEmissiveFactor(*(float(c) * float(mat.emissive_strength) for c in mat.emissive))
    if not refs:
        return  # emission alone
    ref = _one_uv_frame(refs)
    uv, tan = vertex_uv_tangents(ob, pts, ref)
    st = np.stack([uv[:, 0], 1.0 - uv[:, 1]], -1)
    poly.point_data["Texture Coordinates"] = np.ascontiguousarray(st, np.float32)
    poly.GetPointData().SetActiveTCoords("Texture Coordinates")
    poly.point_data["Tangents"] = np.ascontiguousarray(tan, np.float32)
    poly.GetPointData().SetActiveTangents("Tangents")
    tex = scene.textures

    def make(name, srgb, channels=3):
        t = tex[name]
        return _vtk_texture(texture_bytes(t, channels=channels), srgb=srgb, wrap=t.wrap_s,
                            mipmap=mipmap and t.filter == "trilinear", interpolate=t.filter != "nearest",
                            anisotropy=anisotropy)

    if "base_color_texture" in refs:
        prop.SetBaseColorTexture(make(refs["base_color_texture"].texture, True))
    if "emissive_texture" in refs:
        prop.SetEmissiveTexture(make(refs["emissive_texture"].texture, True))
    if "normal_texture" in refs:
        prop.SetNormalTexture(make(refs["normal_texture"].texture, False))
        prop.SetNormalScale(float(mat.normal_scale))
    orm = {k: refs[k] for k in ("occlusion_texture", "roughness_texture", "metallic_texture") if k in refs}
    if orm:
        sizes = {tex[r.texture].size for r in orm.values()}
        if len(sizes) != 1:
            raise VTKUnsupported("occlusion, roughness and metallic textures of different sizes: "
                                 "VTK takes them as one ORM texture")
        w, h = sizes.pop()
        img = np.full((h, w, 3), 255, np.uint8)
        for c, slot in enumerate(("occlusion_texture", "roughness_texture", "metallic_texture")):
            if slot in orm:
                img[..., c] = texture_bytes(tex[orm[slot].texture], channels=4)[..., orm[slot].channel]
        first = tex[next(iter(orm.values())).texture]
        prop.SetORMTexture(_vtk_texture(img, srgb=False, wrap=first.wrap_s,
                                        mipmap=mipmap and first.filter == "trilinear",
                                        interpolate=first.filter != "nearest", anisotropy=anisotropy))
        prop.SetOcclusionStrength(float(mat.occlusion_strength))
