"""Textured and emissive materials in the fused frame (``kernels/frame_tex.h``).

:func:`fused_textures` packs what the fused kernel reads of a scene's textured
materials: its textures as the material pass's sampler has them
(:func:`pbrviz.cl.texturing.pack_textures`) and one descriptor row per material
(factors, slots, uv transforms; the layout is written in frame_tex.h), plus the
ray cone's constant for the frame's camera and height.
:func:`fused_texture_unsupported` says which textured frames keep the G-buffer
path's material pass (:mod:`pbrviz.render.texturing`), the float64 reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from ..cache import LRU
from ..constants import GULBRANDSEN_R_MAX, GULBRANDSEN_R_MIN
from ..material_fields import TEXTURE_SLOTS
from ..models import model as get_model
from ..scene.types import Mesh
from ..texture import texture_np as tnp
from .texturing import pack_textures

__all__ = ["FusedTextures", "fused_textures", "fused_texture_unsupported", "TEXM_HEADER", "TEXM_STRIDE"]

#: frame_tex.h's layout: header floats, floats per material, where the slots start, floats per slot
TEXM_HEADER, TEXM_STRIDE, TEXM_SLOTS, TEXM_SLOT = 4, 84, 24, 10
#: a few scenes' packed textures, by the textures' content
_PACKED = LRU(4)
#: what G receives (BRDFModel.alpha_g) and the F90 rule (BRDFModel.f90) as frame_tex.h's codes
_ALPHA_G_CODES = {"alpha": 0, "roughness": 1, "k-direct": 2, "k-ibl": 3}
_F90_CODES = {"one": 0, "occlusion": 1, "occlusion-edge-tint": 2}


@dataclass(frozen=True, eq=False)
class FusedTextures:
    """What frame_tex.h reads: packed texels (N, 4) float32, descriptors (T, 6) and level
    tables int32, the material rows (TEXM_HEADER + M TEXM_STRIDE,) float32 and the defines.

    Examples
    --------
    >>> from pbrviz.scene import builtin_scene
    >>> ft = fused_textures(builtin_scene("textured"), "learnopengl")
    >>> ft.mats.shape == (TEXM_HEADER + 5 * TEXM_STRIDE,), ft.defines["HAS_TEXTURES"]
    (True, '1')
    """

    texels: np.ndarray
    desc: np.ndarray
    levels: np.ndarray
    mats: np.ndarray
    defines: dict


#: the single-channel slots frame_tex.h may read from one merged texture
_SCALAR_SLOTS = ("metallic_texture", "roughness_texture", "occlusion_texture")


def _footprint_key(tex, ref):
    """What makes two slots' reads the same footprint (size, levels, wrap, filter, uv map)."""
    return (tex.size, tex.n_levels, tex.wrap_s, tex.wrap_t, tex.filter_code, ref.tex_coord,
            tuple(ref.matrix().reshape(-1)))


def _merged(mat, textures):
    """(slot -> channel, merged texture) when two or more of the material's metallic, roughness
    and occlusion slots read one footprint: their channels side by side in one RGBA pyramid
    (the same texels, so the same trilinear arithmetic per channel), read by one float4 load a
    texel in frame_tex.h instead of one per slot; else None."""
    refs = mat.textures()
    slots = [s for s in _SCALAR_SLOTS if s in refs]
    if len(slots) < 2 or len({_footprint_key(textures[refs[s].texture], refs[s]) for s in slots}) != 1:
        return None
    first = textures[refs[slots[0]].texture]
    levels = []
    for k in range(first.n_levels):
        chans = [np.asarray(textures[refs[s].texture].levels[k], np.float32)[..., refs[s].channel or 0]
                 for s in slots]
        levels.append(np.stack(chans + [np.zeros_like(chans[0])] * (4 - len(chans)), -1))
    merged = SimpleNamespace(levels=levels, n_levels=first.n_levels, wrap_s=first.wrap_s, wrap_t=first.wrap_t,
                             filter_code=first.filter_code)
    return {s: i for i, s in enumerate(slots)}, merged


def _material_row(mat, textures, model_, merged_index=None, merged_channels=None) -> np.ndarray:
    names = list(textures)
    row = np.zeros(TEXM_STRIDE)
    refs = mat.textures()
    alpha = any(ref.channel == 3 and slot in _SCALAR_SLOTS and not (merged_channels and slot in merged_channels)
                for slot, ref in refs.items())
    # flags: 1 reads textures, 2 emits, 4 a slot reads a texture's alpha (frame_tex.h)
    row[0] = (1 if refs else 0) + (2 if mat.is_emissive or "emissive_texture" in refs else 0) + (4 if alpha else 0)
    row[1:4] = np.asarray(mat.emissive, np.float64) * mat.emissive_strength
    row[4:7] = mat.base_color
    row[7], row[8], row[9], row[10], row[11] = (mat.metallic, mat.roughness, mat.occlusion_strength, mat.ao,
                                                mat.normal_scale)
    row[12] = ((mat.ior - 1.0) / (mat.ior + 1.0)) ** 2
    row[13:16] = mat.edge_tint
    row[16] = 1.0 if mat.eta is None else 0.0
    row[17] = model_.min_roughness
    for k, slot in enumerate(TEXTURE_SLOTS):
        s = row[TEXM_SLOTS + k * TEXM_SLOT:TEXM_SLOTS + (k + 1) * TEXM_SLOT]
        ref = refs.get(slot)
        if ref is None:
            s[0] = -1.0
            continue
        if merged_channels is not None and slot in merged_channels:
            s[0], s[1] = merged_index, merged_channels[slot]
        else:
            s[0] = names.index(ref.texture)
            s[1] = ref.channel if ref.channel is not None else 0
        s[2] = 1.0 if ref.has_transform else 0.0
        s[3] = abs(ref.scale[0] * ref.scale[1])     # texture_lod: a rotation keeps areas
        s[4:10] = ref.matrix().reshape(-1)
    return row


def _pack(textures, mats):
    """pack_textures of the scene's textures, then the materials' merged ones: (texels, desc,
    levels, per material (merged texture index, slot -> channel) or (None, None))."""
    extra, merges = [], []
    for mat in mats:
        got = _merged(mat, textures)
        if got is None:
            merges.append((None, None))
        else:
            merges.append((len(textures) + len(extra), got[0]))
            extra.append(got[1])
    return (*pack_textures(list(textures.values()) + extra), merges)


def fused_textures(scene, model_, height: int | None = None) -> FusedTextures:
    """The fused kernel's textures and material rows for ``scene`` (its materials in
    ``scene.material_names()`` order) drawn ``height`` pixels high (default the scene's).

    Examples
    --------
    >>> from pbrviz.scene import builtin_scene
    >>> ft = fused_textures(builtin_scene("textured"), "learnopengl", 256)
    >>> len(ft.desc), round(float(ft.mats[0]), 6)   # 25 maps; gamma = atan(2 tan 10 deg / 256)
    (25, 0.001378)
    """
    m = get_model(model_)
    names = list(scene.textures)
    cam = scene.camera
    H = int(scene.height if height is None else height)
    header = np.zeros(TEXM_HEADER)
    if cam.parallel_projection:
        header[0] = 2.0 * cam.parallel_scale / H          # ray_cone_terms: one pixel's height
    else:
        header[0] = tnp.ray_cone_spread_angle(math.radians(cam.view_angle), H)
    mats = [scene.materials[n] for n in scene.material_names()]
    if names:   # the same array objects for the same textures: the kernel's buffer is found by identity
        key = (tuple(scene.textures[n].digest for n in names), tuple(mats))
        texels, desc, levels, merges = _PACKED.get_or_make(key, lambda: _pack(scene.textures, mats))
        rows = [_material_row(mat, scene.textures, m, *merges[i]) for i, mat in enumerate(mats)]
    else:
        texels, desc, levels = np.zeros((1, 4), np.float32), np.zeros((1, 6), np.int32), np.zeros(3, np.int32)
        rows = [_material_row(mat, scene.textures, m) for mat in mats]
    defines = {"HAS_TEXTURES": "1", "TX_ALPHA_G": str(_ALPHA_G_CODES[m.alpha_g]), "TX_F90": str(_F90_CODES[m.f90]),
               "PBRVIZ_GULBRANDSEN_R_MIN": f"{GULBRANDSEN_R_MIN:.8e}f",
               "PBRVIZ_GULBRANDSEN_R_MAX": f"{GULBRANDSEN_R_MAX:.8e}f"}
    mats = np.concatenate([header, *rows]).astype(np.float32)
    return FusedTextures(texels, desc, levels, mats, defines)


def fused_texture_unsupported(scene, model_, geo, environment_light: bool) -> str | None:
    """Why the fused kernel cannot draw this scene's textured or emissive materials as the
    material pass does (None: it can; the caller has checked that the scene has some).

    Examples
    --------
    >>> from pbrviz.scene import builtin_scene
    >>> from pbrviz.render.visibility import scene_geometry
    >>> s = builtin_scene("textured")
    >>> fused_texture_unsupported(s, "learnopengl", scene_geometry(s), False) is None
    True
    >>> fused_texture_unsupported(s, "exact-ms", scene_geometry(s), False)
    'textured base colour, metallic or roughness under a model that reads the albedo tables take the G-buffer path'
    """
    m = get_model(model_)
    used = {o.material for o in scene.objects}
    textured = [scene.materials[n] for n in sorted(used) if scene.materials[n].is_textured]
    if m.uses_albedo_table and any({"base_color_texture", "metallic_texture", "roughness_texture"}
                                   & set(t.textures()) for t in textured):
        return ("textured base colour, metallic or roughness under a model that reads the albedo tables "
                "take the G-buffer path")
    if any(r.tex_coord != 0 for t in textured for r in t.textures().values()):
        return "a second uv set (tex_coord 1) takes the G-buffer path"
    if geo.mesh is not None:
        mesh_mats = {o.material for o in scene.objects if isinstance(o, Mesh)}
        if any(scene.materials[n].is_textured for n in mesh_mats):
            return "textured meshes take the G-buffer path"
    if environment_light and any(t.specular_occlusion != "ao" for t in textured):
        return "specular occlusion other than 'ao' under an environment takes the G-buffer path"
    return None
