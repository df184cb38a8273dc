"""The material pass: a G-buffer's textured materials into per-pixel material rows.

Between visibility and shading, for a scene whose materials read textures (or
emit): per covered pixel

1. texture coordinates, tangent and uv density of the surface hit -- analytic
   for spheres and planes (:mod:`pbrviz.texture.uv_np`, docs/textures.md), the
   mesh's ``uvs`` / ``uvs1`` / ``tangents`` interpolated barycentrically, and for
   triangles the density of :func:`~pbrviz.texture.texture_np.triangle_uv_density`;
2. each slot's uv through its KHR_texture_transform (:meth:`TextureRef.apply`;
   the density times the transform's abs(det)), the level of detail from the
   primary ray cone (Akenine-Moeller et al., Ray Tracing Gems 2019, ch. 20:
   lambda = Delta_0 + log2 W - log2 abs(n.d), W = gamma t, or one pixel's height for
   a parallel camera), one read per slot (:func:`texture_sample`, trilinear in
   the pyramid) -- float64 NumPy twins for ``backend="numpy"``, ``kernels/texturing.cl``
   (float32, one packed float4 buffer and a descriptor table) for ``"opencl"``;
3. glTF's arithmetic: base colour x texel RGB, roughness x texel[channel],
   metallic x texel[channel], occlusion 1 + strength (texel[channel] - 1) times
   the material's ``ao``, emission = emissive x strength x texel RGB, the
   normal map decoded into the tangent frame with ``normal_scale``;
4. the material row of every pixel derived from those values in float64 with
   :func:`pbrviz.models.material_params`'s arithmetic (:func:`textured_rows`).

The pass hands shading a G-buffer whose ``material_id`` is the pixel's row in
that per-pixel table and whose normal is the mapped one, so every shading and
environment kernel runs unchanged, and the emission to add before display.
A scene without textures and emission never gets here: its bytes are those of
the untextured renderer.

Occlusion (``ao`` times the texture's) multiplies the ambient term (the row's
``ao``, as before) and the environment light: ``specular_occlusion="ao"``
multiplies both its parts, LearnOpenGL's (kD diffuse + specular) ao; "none"
only the diffuse part; "lagarde" the specular part by Lagarde & de Rousiers
2014's clamp((NoV + ao)^exp2(-16 r - 1) - 1 + ao, 0, 1) (Moving Frostbite to
PBR, eq. in section 4.10.2) -- the parts are split by a second environment pass
with zero albedo, which leaves the specular part alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..brdf.compose import MAT
from ..brdf.geometry import k_schlick_direct, k_schlick_ibl
from ..constants import ALPHA_MIN
from ..models import TEXTURE_SLOTS, gulbrandsen_eta_k, model as get_model
from ..scene.types import Mesh
from ..texture import texture_np as tnp
from ..texture import uv_np
from ..texture.mip import pack_levels
from .gbuffer import GBuffer
from .bvh import intersect_bvh
from ..models import material_table
from ..cl.texturing import TextureSampler

__all__ = ["needs_material_pass", "surface_coordinates", "ray_cone_terms", "texture_lod", "textured_rows",
           "MaterialPass", "material_pass", "specular_occlusion_lagarde", "mean_factor_scene"]

#: primitive kinds of the G-buffer's ``prim_kind`` (kernels/frame.cl's numbering)
SPHERE, PLANE, TRIANGLE = 1, 2, 3


def needs_material_pass(scene) -> bool:
    """Whether a material in use reads a texture or emits (the material pass runs).

    Examples
    --------
    >>> from pbrviz.scene import builtin_scene
    >>> needs_material_pass(builtin_scene("spheres")), needs_material_pass(builtin_scene("textured"))
    (False, True)
    """
    used = {o.material for o in scene.objects}
    return any(scene.materials[m].is_textured or scene.materials[m].is_emissive for m in used)


def _identify_primitives(gb: GBuffer, geo, camera):
    """(kind, index, bary) of each pixel of a G-buffer without them (the OpenCL ray
    caster stores none), covered pixels only: the sphere or plane of the pixel's
    material whose surface is nearest the hit point, or the triangle the float64 BVH
    traversal of the pixel's ray hits (:func:`pbrviz.render.bvh.intersect_bvh`) when
    its hit is nearer still."""
    ids = gb.material_id.reshape(-1)
    P = np.asarray(gb.position, np.float64).reshape(-1, 3)
    kind = np.zeros(ids.shape, np.int8)
    index = np.full(ids.shape, -1, np.int64)
    bary = np.zeros((ids.size, 2))
    best = np.full(ids.shape, np.inf)
    for k, s in enumerate(geo.spheres):
        sel = ids == geo.sphere_material[k]
        d = np.abs(np.linalg.norm(P[sel] - s[:3], axis=1) - s[3])
        closer = d < best[sel]
        w = np.flatnonzero(sel)[closer]
        best[w], kind[w], index[w] = d[closer], SPHERE, k
    for k, p in enumerate(geo.planes):
        sel = ids == geo.plane_material[k]
        d = np.abs((P[sel] - p[0, :3]) @ p[1, :3])
        closer = d < best[sel]
        w = np.flatnonzero(sel)[closer]
        best[w], kind[w], index[w] = d[closer], PLANE, k
    if geo.mesh is not None:
        sel = np.flatnonzero(np.isin(ids, np.unique(geo.mesh.tri_material)))
        H, W = gb.shape
        org, dirs = camera.rays(W, H)
        ro, rd = org.reshape(-1, 3)[sel], dirs.reshape(-1, 3)[sel]
        keep = getattr(geo, "alpha_mask", None)   # the ray caster skipped masked texels: so does this
        t, tri, hu, hv = intersect_bvh(geo.mesh.bvh, geo.mesh.tris, ro, rd,
                                       keep=None if keep is None else keep.keep)
        hit = tri >= 0
        d = np.where(hit, np.linalg.norm(ro + np.where(hit, t, 0.0)[:, None] * rd - P[sel], axis=1), np.inf)
        closer = d < best[sel]
        w = sel[closer]
        best[w], kind[w], index[w] = d[closer], TRIANGLE, tri[closer]
        bary[w, 0], bary[w, 1] = hu[closer], hv[closer]
    return kind, index, bary


def surface_coordinates(gb: GBuffer, scene, geo, cov):
    """uv set 0 (P, 2), set 1 (P, 2) or None, tangent (P, 4) and uv density (P,) of the
    covered pixels ``cov`` (flat bool), float64.

    Spheres: :func:`uv_np.sphere_uv` / ``sphere_tangent`` / ``sphere_uv_density``;
    planes: ``plane_uv`` with scale = the square's size (1 for an infinite plane);
    triangles: the vertex arrays interpolated at the hit's barycentrics.
    """
    if gb.prim_kind is not None:
        kind = gb.prim_kind.reshape(-1)[cov]
        index = gb.prim_index.reshape(-1)[cov]
        bary_all = gb.bary
    else:
        k, i, bary_all = _identify_primitives(gb, geo, scene.camera)
        kind, index = k[cov], i[cov]
    P = np.asarray(gb.position, np.float64).reshape(-1, 3)[cov]
    n = len(P)
    uv = np.zeros((n, 2))
    uv1 = None
    tangent = np.tile([1.0, 0.0, 0.0, 1.0], (n, 1))
    density = np.ones(n)
    m = kind == SPHERE
    if m.any():
        c = geo.spheres[index[m], :3]
        uv[m] = uv_np.sphere_uv(P[m], c)
        tangent[m] = uv_np.sphere_tangent(P[m], c)
        with np.errstate(divide="ignore"):
            density[m] = uv_np.sphere_uv_density(P[m], c)
    m = kind == PLANE
    if m.any():
        pl = geo.planes[index[m]]
        size = np.where(pl[:, 0, 3] > 0.0, 2.0 * pl[:, 0, 3], 1.0)   # half size; infinite: 1 unit a repeat
        uv[m] = uv_np.plane_uv(P[m], pl[:, 0, :3], pl[:, 1, :3], pl[:, 2, :3], size)
        tangent[m] = uv_np.plane_tangent(pl[:, 2, :3])
        density[m] = uv_np.plane_uv_density(size)
    m = kind == TRIANGLE
    if m.any():
        mg = geo.mesh
        tri = index[m]
        b = bary_all.reshape(-1, 2)[cov][m]
        w = np.stack([1.0 - b[:, 0] - b[:, 1], b[:, 0], b[:, 1]], -1)[..., None]
        if mg.tri_uvs is not None:
            tu = mg.tri_uvs[tri]
            uv[m] = np.sum(w * tu, axis=1)
            with np.errstate(divide="ignore", invalid="ignore"):
                density[m] = tnp.triangle_uv_density(*(mg.tris[tri][:, j] for j in range(3)),
                                                     *(tu[:, j] for j in range(3)))
        if mg.tri_uvs1 is not None:
            uv1 = np.zeros((n, 2))
            uv1[m] = np.sum(w * mg.tri_uvs1[tri], axis=1)
        if mg.tri_tangents is not None:
            tt = mg.tri_tangents[tri]
            t = np.sum(w * tt[..., :3], axis=1)
            tangent[m] = np.concatenate([t, np.where(tt[:, 0, 3:] < 0.0, -1.0, 1.0)], -1)
    return uv, uv1, tangent, density


def ray_cone_terms(scene, gb: GBuffer, cov):
    """log2 W - log2 abs(n.d) (P,) of the covered pixels ``cov``: the part of every slot's
    level of detail that does not depend on the texture (docs/textures.md).

    W = gamma t (gamma = ray_cone_spread_angle(view angle, image height)) or, for a
    parallel camera, one pixel's height 2 parallel_scale / height; n the shading
    normal before the normal map, d the ray.
    """
    cam = scene.camera
    H = gb.shape[0]
    t = np.asarray(gb.depth, np.float64).reshape(-1)[cov]
    if cam.parallel_projection:
        W = np.full(t.shape, 2.0 * cam.parallel_scale / H)
        d = np.broadcast_to(cam.basis()[0], (len(t), 3))
    else:
        W = tnp.ray_cone_width(0.0, tnp.ray_cone_spread_angle(math.radians(cam.view_angle), H), t)
        P = np.asarray(gb.position, np.float64).reshape(-1, 3)[cov]
        d = P - np.asarray(gb.camera_position, np.float64)
        d = d / np.linalg.norm(d, axis=1, keepdims=True)
    N = np.asarray(gb.normal, np.float64).reshape(-1, 3)[cov]
    cos = np.sum(N * d, axis=1)
    return tnp.ray_cone_lod(0.0, W, cos)


def texture_lod(cone, density, tex_size, ref):
    """Level of detail (P,) of one slot: texture_lod_constant(rho abs(det S), w, h) + ``cone``
    (:func:`ray_cone_terms`); S the slot's uv scale (a rotation keeps areas)."""
    det = abs(ref.scale[0] * ref.scale[1])
    return tnp.texture_lod_constant(density * det, tex_size[0], tex_size[1]) + cone


def specular_occlusion_lagarde(NoV, ao, roughness):
    """Lagarde & de Rousiers 2014: clamp((NoV + ao)^exp2(-16 r - 1) - 1 + ao, 0, 1).

    Examples
    --------
    >>> float(specular_occlusion_lagarde(1.0, 1.0, 0.5))    # no occlusion: 1
    1.0
    >>> float(specular_occlusion_lagarde(0.8, 0.0, 0.5))    # fully occluded: 0
    0.0
    """
    NoV, ao, r = (np.asarray(x, np.float64) for x in (NoV, ao, roughness))
    return np.clip(np.power(NoV + ao, np.exp2(-16.0 * r - 1.0)) - 1.0 + ao, 0.0, 1.0)


def textured_rows(model_, material, row, base_color=None, metallic=None, roughness=None, occlusion=None):
    """Per-pixel material rows (P, MAT_STRIDE) float64 from the material's own ``row``
    with the textured values (None: the factor, as the row has it).

    The arithmetic of :func:`pbrviz.models.material_params` per pixel, so a texel of 1
    (or a value equal to the factor) gives the row bit for bit. Models that read the
    albedo tables (energy compensation, the layered diffuse) are refused for textured
    base colour, metallic or roughness: their rows need per-material integrals.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.models import material_params
    >>> mat = pbrviz.Material(base_color=0.8, roughness=0.5)
    >>> row = material_params("exact", mat)
    >>> rows = textured_rows("exact", mat, row, roughness=np.array([0.5, 0.25]))
    >>> bool((rows[0] == row).all()), float(rows[1, 4])     # alpha = 0.25^2
    (True, 0.0625)
    """
    m = get_model(model_)
    n = len(next(x for x in (base_color, metallic, roughness, occlusion, np.zeros((1,))) if x is not None))
    out = np.tile(np.asarray(row, np.float64), (n, 1))
    if m.uses_albedo_table and any(x is not None for x in (base_color, metallic, roughness)):
        raise ValueError(f"model {m.name!r} reads the albedo tables (multiscatter={m.multiscatter!r}, "
                         f"diffuse={m.diffuse!r}): textured base colour, metallic or roughness need a "
                         "model without them")
    if roughness is not None:
        r = np.maximum(np.asarray(roughness, np.float64), m.min_roughness)
        alpha = np.maximum(r ** 2, ALPHA_MIN)   # the clamp D applies, as material_params
        out[:, MAT["alpha_d"]] = alpha
        out[:, MAT["alpha_g"]] = {"alpha": lambda: alpha, "roughness": lambda: r,
                                  "k-direct": lambda: k_schlick_direct(r),
                                  "k-ibl": lambda: k_schlick_ibl(alpha)}[m.alpha_g]()
    if base_color is not None or metallic is not None:
        base = out[:, MAT["albedo"]] if base_color is None else np.asarray(base_color, np.float64)
        metal = out[:, MAT["metallic"]] if metallic is None else np.asarray(metallic, np.float64)
        out[:, MAT["albedo"]] = base
        out[:, MAT["metallic"]] = metal
        f0_d = ((material.ior - 1.0) / (material.ior + 1.0)) ** 2
        f0 = f0_d + (base - f0_d) * metal[:, None]
        if m.f90 == "one":
            f90 = np.ones_like(f0)
        else:
            occl = np.minimum(np.maximum(16.5 * np.sum(f0, axis=1), 0.0), 1.0)
            f90 = np.repeat(occl[:, None], 3, axis=1)
            if m.f90 == "occlusion-edge-tint":
                f90 = f90 + (np.asarray(material.edge_tint) - f90) * metal[:, None]
        out[:, MAT["f0"]] = f0
        out[:, MAT["f90"]] = f90
        if material.eta is None and base_color is not None:
            eta, k = gulbrandsen_eta_k(base, material.edge_tint)
            out[:, MAT["eta"]] = eta
            out[:, MAT["k"]] = k
    if occlusion is not None:
        out[:, MAT["ao"]] = material.ao * np.asarray(occlusion, np.float64)
    return out


@dataclass
class MaterialPass:
    """What the material pass hands shading.

    Attributes
    ----------
    gbuffer : GBuffer
        The input's, with ``material_id`` the row of each covered pixel in ``table``
        (-1 elsewhere) and ``normal`` the normal-mapped shading normal.
    table : (P, MAT_STRIDE) float64
        One material row per covered pixel, textured values derived in.
    emission : (H, W, 3) float64
        Emitted radiance, added before display.
    specular_occlusion : (H, W) float64 or None
        Per covered pixel the factor of the environment's specular part where a
        material asks for something else than its occlusion ("none", "lagarde").
    occlusion : (H, W) float64
        The texture occlusion (1 without), for the environment light (the ambient term
        takes ``ao`` times it through the row).
    base_color, metallic, roughness : (P, 3), (P,), (P,) float64 or None
        Row by row of ``table``: the values the rows were derived from (the factor where
        the slot has no texture), what :func:`pbrviz.probe` reports as the pixel's material.
    tangent : (P, 4) float64 or None
        Row by row: the surface tangent (xyz, handedness w) the normal map was decoded in
        (None: no material of the frame reads a texture).
    """

    gbuffer: GBuffer
    table: np.ndarray
    emission: np.ndarray
    specular_occlusion: np.ndarray | None
    occlusion: np.ndarray
    base_color: np.ndarray | None = None
    metallic: np.ndarray | None = None
    roughness: np.ndarray | None = None
    tangent: np.ndarray | None = None


def _sample_numpy(tex, uv, lod, normal=None, tangent=None, scale=1.0):
    texels, levels = pack_levels(tex.levels)
    t64 = np.asarray(texels, np.float64)
    val = tnp.texture_sample(t64, levels, tex.n_levels, tex.wrap_s, tex.wrap_t, tex.filter_code,
                             uv[:, 0], uv[:, 1], lod)
    if normal is None:
        return val
    return tnp.shading_normal_from_map(val[:, :3], scale, normal, tangent)


def material_pass(gb: GBuffer, scene, model_, geo, *, backend: str = "numpy") -> MaterialPass:
    """Run the material pass on a G-buffer (see the module docstring).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.render.visibility import gbuffer, scene_geometry
    >>> from pbrviz.scene import builtin_scene
    >>> import dataclasses
    >>> scene = dataclasses.replace(builtin_scene("textured"), width=24, height=12)
    >>> gb = gbuffer(scene, backend="numpy")
    >>> mp = material_pass(gb, scene, "learnopengl", scene_geometry(scene))
    >>> mp.table.shape == (int(gb.mask.sum()), 36), int(mp.gbuffer.material_id.max()) + 1 == len(mp.table)
    (True, True)
    """
    m = get_model(model_)
    names = scene.material_names()
    base_table = material_table(m, [scene.materials[n] for n in names])
    H, W = gb.shape
    ids = gb.material_id.reshape(-1)
    cov = ids >= 0
    cidx = np.flatnonzero(cov)
    cids = ids[cov]
    nP = len(cidx)
    table = base_table[cids] if nP else np.zeros((0, base_table.shape[1]))
    normal = np.asarray(gb.normal, np.float64).reshape(-1, 3).copy()
    emission = np.zeros((H * W, 3))
    occlusion = np.ones(H * W)
    spec = None
    used = {scene.materials[names[i]].is_textured for i in np.unique(cids)}
    mats = [scene.materials[n] for n in names]   # the factors, per row: replaced where a texture is read
    base_px = np.array([mt.base_color for mt in mats], np.float64).reshape(-1, 3)[cids]
    metal_px = np.array([mt.metallic for mt in mats], np.float64)[cids]
    rough_px = np.array([mt.roughness for mt in mats], np.float64)[cids]
    uv0 = uv1 = tangent = density = None
    if True in used:
        uv0, uv1, tangent, density = surface_coordinates(gb, scene, geo, cov)
    Nc = normal[cov]
    cone = ray_cone_terms(scene, gb, cov) if True in used else None
    if backend == "opencl" and True in used:   # (an emissive-only scene has no textures to pack)
        sampler = TextureSampler(scene.textures)
    for mid in np.unique(cids):
        mat = scene.materials[names[mid]]
        sel = cids == mid
        at = cidx[sel]
        if mat.is_emissive:
            emission[at] = np.asarray(mat.emissive) * mat.emissive_strength
        refs = mat.textures()
        if not refs:
            continue
        requests = []
        uv_m = {0: uv0[sel], 1: None if uv1 is None else uv1[sel]}
        for slot, ref in refs.items():
            tex = scene.textures[ref.texture]
            uvs = ref.apply(uv_m[ref.tex_coord]) if ref.has_transform else uv_m[ref.tex_coord]
            lod = texture_lod(cone[sel], density[sel], tex.size, ref)
            is_normal = slot == "normal_texture"
            args = (Nc[sel], tangent[sel], mat.normal_scale) if is_normal else (None, None, 1.0)
            requests.append((ref.texture, uvs, lod, *args))
        if backend == "opencl":
            read = sampler.sample_many(requests)
        else:
            read = [_sample_numpy(scene.textures[r[0]], *r[1:]) for r in requests]
        values = dict(zip(refs, read))
        ch = {s: r.channel for s, r in refs.items()}
        base = metal = rough = occ = None
        if "base_color_texture" in values:
            base = np.asarray(mat.base_color) * values["base_color_texture"][:, :3]
        if "metallic_texture" in values:
            metal = mat.metallic * values["metallic_texture"][:, ch["metallic_texture"]]
        if "roughness_texture" in values:
            rough = mat.roughness * values["roughness_texture"][:, ch["roughness_texture"]]
        if "occlusion_texture" in values:
            occ = 1.0 + mat.occlusion_strength * (values["occlusion_texture"][:, ch["occlusion_texture"]] - 1.0)
        if "emissive_texture" in values:
            emission[at] = (np.asarray(mat.emissive) * mat.emissive_strength) * values["emissive_texture"][:, :3]
        if "normal_texture" in values:
            normal[at] = values["normal_texture"][:, :3]
        row = base_table[mid]
        table[sel] = textured_rows(m, mat, row, base, metal, rough, occ)
        for px, v in ((base_px, base), (metal_px, metal), (rough_px, rough)):
            if v is not None:
                px[sel] = v
        if occ is not None:   # the environment takes the texture's occlusion (the ambient term ao x it)
            occlusion[at] = occ
        if mat.specular_occlusion != "ao":
            if spec is None:
                spec = np.full(H * W, np.nan)    # NaN: the pixel's specular part takes `occlusion`
            if mat.specular_occlusion == "none":
                spec[at] = 1.0
            else:
                V = np.asarray(gb.camera_position, np.float64) - np.asarray(gb.position, np.float64).reshape(-1, 3)[at]
                V /= np.linalg.norm(V, axis=1, keepdims=True)
                NoV = np.clip(np.sum(normal[at] * V, axis=1), 0.0, 1.0)
                r = mat.roughness if rough is None else rough
                spec[at] = specular_occlusion_lagarde(NoV, occlusion[at], r)
    new_ids = np.full(H * W, -1, np.int32)
    new_ids[cidx] = np.arange(nP, dtype=np.int32)
    nrm = normal.reshape(H, W, 3).astype(np.asarray(gb.normal).dtype)
    out = replace(gb, material_id=new_ids.reshape(H, W), normal=nrm)
    return MaterialPass(out, table, emission.reshape(H, W, 3),
                        None if spec is None else spec.reshape(H, W), occlusion.reshape(H, W),
                        base_px, metal_px, rough_px, tangent)


def mean_factor_scene(scene):
    """The scene with every texture slot replaced by its mean: factor x the texture's mean
    (its pyramid's 1 x 1 level; level 0's mean for a single-level texture), no normal map,
    no textures: what the textures cost is the difference (``pbrviz bench --only textures``).

    Examples
    --------
    >>> from pbrviz.scene import builtin_scene
    >>> flat = mean_factor_scene(builtin_scene("textured"))
    >>> needs_material_pass(flat), len(flat.textures), round(flat.materials["gold"].metallic, 3)
    (False, 0, 1.0)
    """
    mats = {}
    for name, m in scene.materials.items():
        kw = {slot: None for slot in TEXTURE_SLOTS}
        for slot, ref in m.textures().items():
            tex = scene.textures[ref.texture]
            lv = tex.levels[-1] if tex.n_levels > 1 or tex.size == (1, 1) else tex.levels[0]
            mean = np.asarray(lv, np.float64).reshape(-1, 4).mean(axis=0)
            if slot == "base_color_texture":
                kw["base_color"] = tuple(np.clip(np.asarray(m.base_color) * mean[:3], 0.0, 1.0))
            elif slot == "roughness_texture":
                kw["roughness"] = float(np.clip(m.roughness * mean[ref.channel], 0.0, 1.0))
            elif slot == "metallic_texture":
                kw["metallic"] = float(np.clip(m.metallic * mean[ref.channel], 0.0, 1.0))
            elif slot == "occlusion_texture":
                kw["ao"] = float(np.clip(m.ao * (1.0 + m.occlusion_strength * (mean[ref.channel] - 1.0)), 0.0, 1.0))
            elif slot == "emissive_texture":
                kw["emissive"] = tuple(np.clip(np.asarray(m.emissive) * mean[:3], 0.0, 1.0))
        mats[name] = m.replace(**kw)
    return replace(scene, materials=mats, textures={})
