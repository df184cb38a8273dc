"""What VTK's PBR mode can express (:func:`vtk_unsupported`, :func:`vtk_expressible`) and PyVista's 8-bit colour rounding (:func:`quantize_colors`).
"""

from __future__ import annotations

import dataclasses
import numpy as np
from ...models import model as get_model
from ...scene.types import DirectionalLight, Display, Plane, PointLight, Scene, SphereLight

from .model import is_vtk_model
from ..._pyvista import pyvista


# ---------------------------------------------------------------------------- what VTK can express

def vtk_unsupported(scene: Scene, model=None) -> list[str]:
    """The features of ``scene`` (rendered with ``model``, default the scene's) VTK cannot express.

    Each entry names the feature and says what :func:`vtk_expressible` does about it.

    Examples
    --------
    >>> from pbrviz.scene import Scene, PointLight
    >>> s = Scene(lights=[PointLight()], model="vtk", ambient=(0.03, 0.03, 0.03))
    >>> vtk_unsupported(s)
    ['ambient (0.03, 0.03, 0.03): VTK has no ambient term without an environment map (compared with ambient = 0)']
    """
    return _expressible(scene, model)[1]


def vtk_expressible(scene: Scene, model=None, *, shadow_maps: bool = False) -> tuple[Scene, list[str]]:
    """The variant of ``scene`` VTK can render, and what was changed to get it.

    Nonzero ambient -> 0; tone mapping -> none; sRGB or other gamma -> pure
    gamma 2.2; exposure -> 1; shadows -> off (``shadow_maps=True``: kept, drawn by
    VTK's shadow-map pass, which casts shadows of spot and directional lights
    only: each point light is listed); light radius windows -> none; sphere lights ->
    point lights of the same intensity at their centres (VTK has no area lights);
    infinite planes -> a large finite square; sheen -> none (VTK has clear coat and
    anisotropy, which it gets, but no sheen);
    no lights -> one zero-intensity light; a non-VTK model -> ``vtk``.

    Returns
    -------
    scene2 : Scene
        A copy (the input is not modified); ``scene2.model`` is ``"vtk"``.
    changes : list of str
        One line per change, empty when the scene was VTK-expressible already.
    """
    return _expressible(scene, model, shadow_maps)


def _fmt(v):
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    return "(" + ", ".join(f"{x:g}" for x in a) + ")" if a.size > 1 else f"{float(a[0]):g}"


def _expressible(scene: Scene, model=None, shadow_maps: bool = False) -> tuple[Scene, list[str]]:
    changes: list[str] = []
    m = get_model(model if model is not None else scene.model)
    amb = np.broadcast_to(np.asarray(scene.ambient, dtype=np.float64), (3,))
    if np.any(amb != 0.0):
        changes.append(f"ambient {_fmt(amb)}: VTK has no ambient term without an environment "
                       f"map (compared with ambient = 0)")
    d = scene.display
    if d.tonemap != "none":
        changes.append(f"tonemap {d.tonemap!r}: VTK does no tone mapping (compared with none)")
    if d.encoding != "gamma" or d.gamma != 2.2:
        what = "sRGB encoding" if d.encoding != "gamma" else f"gamma {d.gamma:g}"
        changes.append(f"{what}: VTK encodes with pure gamma 2.2 (compared with gamma 2.2)")
    if d.exposure != 1.0:
        changes.append(f"exposure {d.exposure:g}: VTK has no exposure (compared with 1)")
    if scene.shadows and not shadow_maps:
        changes.append("shadows: VTK's PBR mode casts no shadows here (compared without)")
    elif scene.shadows:
        # vtkShadowMapBakerPass bakes a map for spot and directional lights only (a
        # positional light with a 180-degree cone would need a cube map)
        changes += [f"lights[{i}]: a point light casts no shadow in VTK's shadow-map pass"
                    for i, lt in enumerate(scene.lights) if type(lt).__name__ == "PointLight"]
    lights = []
    for i, lt in enumerate(scene.lights):
        if isinstance(lt, SphereLight):
            changes.append(f"lights[{i}]: a sphere light (radius {lt.radius:g}): VTK has no area lights "
                           f"(compared with a point light of the same intensity at its centre)")
            lights.append(PointLight(position=lt.position, color=lt.color, intensity=lt.intensity))
            continue
        if getattr(lt, "radius", None):
            changes.append(f"lights[{i}].radius {lt.radius:g}: VTK has no windowed lights "
                           f"(compared with plain 1/d²)")
            lt = dataclasses.replace(lt, radius=None)
        lights.append(lt)
    if not lights:
        if getattr(scene, "environment", None) is None:  # lit by the environment alone: fine
            changes.append("no lights: VTK would add its own headlight (compared with one light "
                           "of intensity 0)")
        lights.append(DirectionalLight(intensity=0.0))
    objects = []
    for i, ob in enumerate(scene.objects):
        if isinstance(ob, Plane) and not ob.size:
            size = _big_plane_size(scene, ob)
            changes.append(f"objects[{i}]: infinite plane: VTK needs finite geometry (compared "
                           f"with a {size:g} x {size:g} square)")
            ob = dataclasses.replace(ob, size=size)
        objects.append(ob)
    if not is_vtk_model(m):
        changes.append(f"model {m.name!r}: VTK renders only its own model (compared with 'vtk')")
    materials = dict(scene.materials)
    for name in sorted({ob.material for ob in scene.objects}):
        mat = materials[name]
        if "sheen" in mat.layers:   # clear coat and anisotropy go to VTK's mapper (vtk_render)
            changes.append(f"materials[{name!r}]: sheen: VTK's PBR mode has no sheen layer (compared without)")
            materials[name] = mat.replace(sheen_color=(0.0, 0.0, 0.0))
    s2 = dataclasses.replace(scene, lights=lights, objects=objects, ambient=(0.0, 0.0, 0.0), materials=materials,
                             display=Display(tonemap="none", encoding="gamma", gamma=2.2,
                                             exposure=1.0),
                             shadows=bool(scene.shadows and shadow_maps), model="vtk")
    return s2, changes


def _big_plane_size(scene: Scene, plane: Plane) -> float:
    """A square big enough to reach the horizon of the view for practical purposes."""
    cam = scene.camera
    dist = float(np.linalg.norm(np.asarray(cam.position, float) - np.asarray(plane.point, float)))
    return float(f"{max(100.0 * max(dist, 1.0), 100.0):.3g}")


def quantize_colors(scene: Scene) -> tuple[Scene, list[str]]:
    """``scene`` with material base colours and light colours rounded to 8 bits, as PyVista does.

    PyVista's colour parsing (``pv.Color``) stores 8 bits per channel: 0.5
    becomes 128/255. Returns the quantised copy and one note per colour that changed.
    """
    notes = []
    mats = {}
    for name, mat in scene.materials.items():
        q = _q8(mat.base_color)
        if q != tuple(mat.base_color):
            notes.append(f"materials[{name!r}].base_color {_fmt(mat.base_color)} -> "
                         f"{_fmt(q)} (8-bit)")
        mats[name] = mat.replace(base_color=q)
    lights = []
    for i, lt in enumerate(scene.lights):
        q = _q8(lt.color)
        if q != tuple(np.asarray(lt.color, dtype=np.float64).tolist()):
            notes.append(f"lights[{i}].color {_fmt(lt.color)} -> {_fmt(q)} (8-bit)")
        lights.append(dataclasses.replace(lt, color=q))
    return dataclasses.replace(scene, materials=mats, lights=lights), notes


def _q8(c) -> tuple:
    """PyVista's 8-bit colour rounding of an RGB triple in [0, 1] (``pv.Color(c).float_rgb``)."""
    pv = pyvista()

    a = np.clip(np.broadcast_to(np.asarray(c, dtype=np.float64), (3,)), 0.0, 1.0)
    return tuple(float(v) for v in pv.Color(tuple(a.tolist())).float_rgb)
