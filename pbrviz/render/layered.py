"""Layered materials in a render: what the direct light of anisotropy, clear coat and sheen needs.

A scene whose materials have layers (:attr:`pbrviz.Material.layers`) is shaded by
shade.cl's ``shade_point_layered`` (OpenCL: the fused pass, frame.cl, unless a tangent
is needed per pixel; else the G-buffer path) or its float64 twin
:func:`pbrviz.render.shade_np.shade_point_layered`, both evaluating f_r with
:func:`pbrviz.brdf.layer.eval_layered` -- the function the lobes and
:func:`pbrviz.eval_terms` evaluate. They take

* the base rows and layer rows of :func:`pbrviz.models.layered_params`
  (:func:`layer_tables`): the base row has the base's F0 seen under the coat where the
  model's coat says so;
* a tangent per pixel whose material has anisotropy: analytic for spheres and planes
  (:mod:`pbrviz.texture.uv_np`'s ``sphere_tangent``, ``plane_tangent``: the frames
  textures use), the mesh's own ``tangents`` interpolated for meshes. A material only
  spheres or a single plane use has its rule (:func:`tangent_rules`) and the kernel
  makes the tangent from the pixel's normal or the plane's axis; other pixels take
  :func:`pixel_tangents` (the texturing's surface coordinates). A mesh without tangents
  under an anisotropic material is refused (:func:`check_layered_scene`). Coat and sheen
  are isotropic: without anisotropy in the frame no tangent is made or read.

An environment lights them by kernels/ibl_layer.cl (:mod:`pbrviz.ibl.ibl_layer_np`):
the Monte Carlo reference samples every lobe and evaluates ``eval_layered``; the split
sum is Filament's for its layers; both on the G-buffer path, the tangents found on the
host (:func:`environment_tangents`).

Refused, each in one line naming the material: layered materials in a frame with
textured or emissive ones (the material pass derives per-pixel rows without the layer
rows), an anisotropic mesh without tangents, a sphere light, and ``ibl="vtk"`` (VTK's
IBL, reproduced, is its base lobe's).
"""

from __future__ import annotations

import numpy as np

from ..models import layered_params
from ..scene.errors import SceneError
from ..scene.types import Mesh, SphereLight
from ..texture import uv_np
from .gbuffer import GBuffer
from .shade_np import _layer_tangent
from .texturing import surface_coordinates

__all__ = ["needs_layers", "check_layered_scene", "check_layered_lighting", "environment_tangents", "layer_tables",
           "tangent_rules", "pixel_tangents", "rule_tangents",
           "TANGENT_NONE", "TANGENT_SPHERE", "TANGENT_AXIS", "TANGENT_PIXEL"]


def _used(scene):
    """(index, name, material) of the materials an object uses, in material_names() order."""
    names = scene.material_names()
    used = {o.material for o in scene.objects}
    return [(i, n, scene.materials[n]) for i, n in enumerate(names) if n in used]


def needs_layers(scene) -> bool:
    """Whether a material an object uses has layers (the layered shading runs).

    Examples
    --------
    >>> from pbrviz.scene import builtin_scene
    >>> needs_layers(builtin_scene("spheres"))
    False
    """
    return any(mat.layers for _, _, mat in _used(scene))


def check_layered_scene(scene) -> None:
    """Refuse, in one line, what the layered shading cannot draw: layered materials in a
    frame with textured or emissive ones (the material pass), or an anisotropic material
    on a mesh without tangents.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.scene.types import Mesh, Scene
    >>> tri = Mesh(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces=[[0, 1, 2]], normals=[[0, 0, 1]] * 3,
    ...            material="brushed")
    >>> check_layered_scene(Scene(objects=[tri], materials={"brushed": pbrviz.Material(anisotropy=0.5)}))
    Traceback (most recent call last):
    ...
    pbrviz.scene.errors.SceneError: Scene 'scene': [objects.1] key 'material': material 'brushed' has anisotropy but this mesh has no tangents: give the Mesh tangents (glTF TANGENT, or pbrviz.texture.mikktspace_tangents of its uvs), or set anisotropy 0
    """
    used = [(n, m) for _, n, m in _used(scene)]
    layered = [(n, m) for n, m in used if m.layers]
    for name, mat in layered:
        if mat.is_textured or mat.is_emissive:
            raise SceneError(f"material {name!r} has layers ({', '.join(mat.layers)}) and "
                             f"{'textures' if mat.is_textured else 'emission'}: rendering both together is "
                             "not implemented; drop one or the other", source=f"Scene {scene.name!r}",
                             table=f"materials.{name}")
    other = next((n for n, m in used if m.is_textured or m.is_emissive), None)
    if layered and other is not None:   # the material pass's per-pixel rows have no layer rows
        raise SceneError(f"material {layered[0][0]!r} has layers ({', '.join(layered[0][1].layers)}) and material "
                         f"{other!r} textures or emission: a frame with both is not implemented; render them "
                         "in separate scenes", source=f"Scene {scene.name!r}", table=f"materials.{other}")
    for i, obj in enumerate(scene.objects, 1):
        mat = scene.materials[obj.material]
        if isinstance(obj, Mesh) and "anisotropy" in mat.layers and obj.tangents is None:
            raise SceneError(f"material {obj.material!r} has anisotropy but this mesh has no tangents: "
                             "give the Mesh tangents (glTF TANGENT, or pbrviz.texture.mikktspace_tangents "
                             "of its uvs), or set anisotropy 0",
                             source=f"Scene {scene.name!r}", table=f"objects.{i}", key="material")


def check_layered_lighting(scene, lighting) -> None:
    """Refuse, in one line, what cannot light layered materials: a sphere light, and the
    ``vtk`` environment mode (VTK's IBL, reproduced, is its base lobe's). ``lighting``
    resolved; None, ``off``, ``reference``, ``split-sum`` and ``split-sum-ms`` render
    (the environment's light on the layers: :mod:`pbrviz.ibl.ibl_layer_np`).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.ibl import Lighting
    >>> from pbrviz.scene.types import PointLight, Scene, Sphere
    >>> scene = Scene(objects=[Sphere(material="car")], lights=[PointLight()],
    ...               materials={"car": pbrviz.Material(clearcoat=1.0)})
    >>> check_layered_lighting(scene, None)                       # direct light: renders
    >>> check_layered_lighting(scene, Lighting(mode="split-sum"))   # the layered split sum
    >>> check_layered_lighting(scene, Lighting(mode="vtk"))
    Traceback (most recent call last):
    ...
    ValueError: material 'car' has layers (clearcoat): ibl='vtk' reproduces VTK's IBL of the base lobe only and would drop them; layered materials take ibl='reference', 'split-sum', 'split-sum-ms' or 'off'
    """
    if any(isinstance(lt, SphereLight) for lt in scene.lights):
        for _, name, mat in _used(scene):
            if mat.layers:
                raise ValueError(f"material {name!r} has layers ({', '.join(mat.layers)}): a sphere light's "
                                 "representative point is the base lobe's and would drop them; layered materials "
                                 "render with point, spot and directional lights")
    if lighting is None or lighting.mode != "vtk":
        return
    for _, name, mat in _used(scene):
        if mat.layers:
            raise ValueError(f"material {name!r} has layers ({', '.join(mat.layers)}): ibl='vtk' reproduces "
                             "VTK's IBL of the base lobe only and would drop them; layered materials take "
                             "ibl='reference', 'split-sum', 'split-sum-ms' or 'off'")


def environment_tangents(gb: GBuffer, rules) -> np.ndarray:
    """(H, W, 3) float64: every pixel's tangent as the layered environment kernels read it
    (kernels/ibl_layer.cl): its material's rule (:func:`rule_tangents`, ``gb.tangent``
    where the rule is TANGENT_PIXEL), then shade.cl's layer_tangent (a perpendicular of
    N where there is none), so the kernels need no rule of their own.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.render.visibility import gbuffer
    >>> from pbrviz.scene.types import Scene, Sphere
    >>> gb = gbuffer(Scene(objects=[Sphere()], width=9, height=7), backend="numpy")
    >>> rows = np.array([[0.0, 0.0, 0.0, TANGENT_SPHERE], [0.0, 0.0, 0.0, TANGENT_NONE]])  # material 0, background
    >>> environment_tangents(gb, rows)[3, 4].tolist()          # the pole seen from +z: sphere_tangent's +y
    [0.0, 1.0, 0.0]
    """
    N = np.asarray(gb.normal, np.float64)
    T = np.zeros(N.shape) if gb.tangent is None else np.asarray(gb.tangent, np.float64)
    rows = np.asarray(rules, np.float64)[np.asarray(gb.material_id)]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.nan_to_num(_layer_tangent(N, rule_tangents(N, T, rows)))


def layer_tables(model, scene) -> tuple[np.ndarray, np.ndarray]:
    """(base rows (M, MAT_STRIDE), layer rows (M, LAYER_STRIDE)) of the scene's materials in
    ``scene.material_names()`` order, float64 (:func:`pbrviz.models.layered_params`; a
    material without layers keeps its :func:`pbrviz.models.material_params` row).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.brdf.layer import LAYER
    >>> from pbrviz.scene.types import Scene, Sphere
    >>> scene = Scene(objects=[Sphere(material="car")], materials={"car": pbrviz.Material(clearcoat=0.5)})
    >>> rows, lay = layer_tables(pbrviz.model("filament"), scene)
    >>> rows.shape, lay.shape, float(lay[scene.material_names().index("car"), LAYER["coat"]])
    ((1, 36), (1, 20), 0.5)
    """
    pairs = [layered_params(model, scene.materials[n]) for n in scene.material_names()]
    return np.stack([p[0] for p in pairs]), np.stack([p[1] for p in pairs])


#: tangent rules of :func:`tangent_rules` (kernels/shade.cl TANGENT_*): none (no anisotropy),
#: a sphere's dP/du from the normal, a plane's axis, the pixel's own tangent
TANGENT_NONE, TANGENT_SPHERE, TANGENT_AXIS, TANGENT_PIXEL = 0, 1, 2, 3


def tangent_rules(scene, geo, *, exact: bool = False) -> np.ndarray:
    """(M + 1, 4) float64 rows (axis xyz, rule) saying where each material's pixels take
    their tangent (the last row, id -1, and materials without anisotropy: rule 0).

    A material only spheres use: TANGENT_SPHERE, ``sphere_tangent`` of the pixel's normal
    (the direction of P - centre); only a single plane: TANGENT_AXIS, its axis_u; anything
    else, or every anisotropic material with ``exact`` (a G-buffer that names its
    primitives): TANGENT_PIXEL, the tangent :func:`pixel_tangents` finds for the pixel.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.render.visibility import scene_geometry
    >>> from pbrviz.scene.types import Plane, Scene, Sphere
    >>> scene = Scene(objects=[Sphere(material="a"), Plane(material="b")],
    ...               materials={"a": pbrviz.Material(anisotropy=0.5), "b": pbrviz.Material(anisotropy=0.5)})
    >>> tangent_rules(scene, scene_geometry(scene))[:, 3].tolist()   # a, b, background
    [1.0, 2.0, 0.0]
    """
    rows = np.zeros((len(scene.material_names()) + 1, 4))
    mesh_ids = set() if geo.mesh is None else set(np.unique(geo.mesh.tri_material).tolist())
    for mid in (i for i, _, mat in _used(scene) if "anisotropy" in mat.layers):
        planes = np.flatnonzero(geo.plane_material == mid)
        on_spheres = bool(np.any(geo.sphere_material == mid))
        if exact or mid in mesh_ids or (on_spheres and len(planes)) or len(planes) > 1:
            rows[mid, 3] = TANGENT_PIXEL
        elif on_spheres:
            rows[mid, 3] = TANGENT_SPHERE
        elif len(planes):
            rows[mid, :3], rows[mid, 3] = uv_np.plane_tangent(geo.planes[planes[0], 2, :3])[:3], TANGENT_AXIS
    return rows


def pixel_tangents(gb: GBuffer, scene, geo, rules) -> np.ndarray | None:
    """(H, W, 3) float64 tangents of the pixels whose material's rule in ``rules``
    (:func:`tangent_rules`) is TANGENT_PIXEL, 0 elsewhere; None when there are none.

    They are :func:`pbrviz.render.texturing.surface_coordinates`' tangents: analytic for
    spheres and planes, a mesh's own interpolated (a G-buffer without its primitives,
    the OpenCL ray caster's, has them found again: a float64 BVH traversal for meshes).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.render.visibility import gbuffer, scene_geometry
    >>> from pbrviz.scene.types import Scene, Sphere
    >>> scene = Scene(objects=[Sphere(material="brushed")], width=9, height=7,
    ...               materials={"brushed": pbrviz.Material(anisotropy=0.5)})
    >>> gb, geo = gbuffer(scene, backend="numpy"), scene_geometry(scene)
    >>> T = pixel_tangents(gb, scene, geo, tangent_rules(scene, geo, exact=True))
    >>> T[3, 4].tolist()                    # the sphere's pole, seen from +z: sphere_tangent's +y
    [0.0, 1.0, 0.0]
    """
    if not (rules[:, 3] == TANGENT_PIXEL).any():
        return None
    ids = np.asarray(gb.material_id).reshape(-1)
    need = rules[ids, 3] == TANGENT_PIXEL
    if not need.any():
        return None
    H, W = gb.shape
    T = np.zeros((H * W, 3))
    T[need] = surface_coordinates(gb, scene, geo, need)[2][:, :3]
    return T.reshape(H, W, 3)


def rule_tangents(N, T, rows):
    """Each pixel's tangent by its material's row (axis xyz, rule) of :func:`tangent_rules`:
    kernels/shade.cl's rule_tangent, float64. N, T (..., 3): normals and :func:`pixel_tangents`
    (0 where it has none); rows (..., 4).

    Examples
    --------
    >>> rule_tangents([[0.0, 0.6, 0.8]], [[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0, TANGENT_SPHERE]]).tolist()
    [[-1.0, 0.0, 0.0]]
    """
    N, T, rows = (np.asarray(a, np.float64) for a in (N, T, rows))
    rule = rows[..., 3, None]
    out = np.where(rule == TANGENT_AXIS, rows[..., :3], T)
    return np.where(rule == TANGENT_SPHERE, uv_np.sphere_tangent(N, np.zeros(3))[..., :3], out)
