'''Scenes from TOML files, Python dicts, glTF files and built-in names, and back to dicts.

:func:`load_scene` takes a built-in name (:data:`pbrviz.scene.BUILTIN_SCENES`),
a ``.toml`` file or a ``.gltf`` / ``.glb`` file; :func:`scene_from_dict` takes
the same structure as the TOML, as a dict; :func:`scene_to_dict` gives it
back, so ``scene_from_dict(scene_to_dict(s))`` equals ``s``.

Every problem raises one :class:`~pbrviz.scene.SceneError` naming the file,
the table and the key (tables in ``[[lights]]`` / ``[[objects]]`` arrays are
numbered from 1): unknown keys (the message lists the allowed ones), wrong
types, values out of range, NaN or infinity, a mesh file that is not there
(the message gives the path tried), a material name no table defines.

Conventions are those of :mod:`pbrviz.scene.types`: right-handed world,
linear RGB everywhere except ``background`` (given as displayed), point
lights give irradiance I c cos(theta) / d^2, the camera is VTK's.

The TOML schema
---------------
Every key is optional unless marked *required*; defaults are those of the
dataclasses in :mod:`pbrviz.scene.types`.

.. code-block:: toml

    name = "studio"              # default: the file name without .toml
    model = "learnopengl"        # a BRDF preset: pbrviz.MODELS
    size = [640, 480]            # or width = 640, height = 480; each in [1, 16384]
    ambient = 0.03               # linear ambient light: one number or [r, g, b], >= 0
    background = [0.1, 0.1, 0.1] # as displayed (display-encoded), each in [0, 1]
    shadows = false

    [camera]                     # VTK's camera
    position = [0.0, -8.0, 4.0]
    focal_point = [0.0, 0.0, 0.5]    # must differ from position
    view_up = [0.0, 0.0, 1.0]        # must not be parallel to the view direction
    view_angle = 30.0                # vertical, degrees, in (0, 180)
    parallel_projection = false
    parallel_scale = 1.0             # half the view height in world units, > 0

    [display]
    tonemap = "reinhard"         # none | reinhard (c / (1 + c)) | aces (Narkowicz 2015)
    encoding = "gamma"           # gamma (c^(1/gamma)) | srgb (IEC 61966-2-1)
    gamma = 2.2                  # in (0, 10]
    exposure = 1.0               # radiance multiplier before tone mapping, > 0

    [materials.gold]             # one table per material; objects refer to it by name
    preset = "gold"              # start from pbrviz.scene.MATERIAL_PRESETS ...
    roughness = 0.3              # ... and change some keys

    [materials.red_plastic]      # every pbrviz.Material keyword, with its range:
    base_color = [0.5, 0.0, 0.0] # linear RGB in [0, 1] (one number = grey)
    metallic = 0.0               # [0, 1]
    roughness = 0.4              # [0, 1], perceptual (alpha = roughness^2)
    ior = 1.5                    # (1, 4]
    # eta = [..], k = [..]       # conductor index per RGB channel, both or neither
    # edge_tint, ao, diffuse_strength, specular_strength, shininess, ambient_strength

    [[lights]]
    type = "point"               # required: point | directional | spot
    position = [4.0, -4.0, 6.0]  # required for point and spot
    intensity = 60.0             # >= 0
    color = [1.0, 0.9, 0.8]      # linear RGB, each >= 0 ...
    radius = 30.0                # optional, > 0: smooth cut-off distance

    [[lights]]
    type = "directional"
    direction = [-1.0, 1.0, -2.0]    # required: the way the light travels
    intensity = 1.5
    temperature = 5500           # ... or a colour temperature in kelvin, [1000, 40000]

    [[lights]]
    type = "spot"
    position = [0.0, -6.0, 6.0]
    focal_point = [0.0, 0.0, 0.0]    # or direction = [...] (exactly one of the two)
    cone_angle = 25.0            # half angle, degrees, in (0, 90)
    exponent = 2.0               # cos(angle to axis)^exponent inside the cone, >= 0
    intensity = 80.0

    [[objects]]
    type = "sphere"              # required: sphere | plane | mesh
    center = [0.0, 0.0, 1.0]
    radius = 1.0                 # > 0
    material = "gold"            # a [materials.NAME] table; default "default"

    [[objects]]
    type = "plane"
    point = [0.0, 0.0, 0.0]
    normal = [0.0, 0.0, 1.0]     # not all zero
    size = 20.0                  # optional, > 0: a size x size square (VTK needs finite planes)
    material = "red_plastic"

    [[objects]]
    type = "mesh"
    file = "knot.ply"            # relative to the scene file; OBJ, PLY, STL, glTF/GLB ...
    transform = { scale = 0.5, translate = [0.0, 0.0, 1.0] }  # scale: > 0, one or 3 numbers
    material = "gold"
    # or, instead of file: vertices = [[x, y, z], ...], faces = [[i, j, k], ...],
    # normals = [[nx, ny, nz], ...] (optional; smooth normals are computed when absent)

Light colours given as ``temperature`` are converted by
:func:`pbrviz.scene.kelvin.kelvin_to_rgb` (Planck spectrum -> CIE 1931 XYZ ->
linear sRGB without chromatic adaptation, clipped at 0 and scaled to a
largest channel of 1). Mesh files are read with trimesh, forced to one
triangle mesh with merged vertices and smooth area-weighted unit normals
(:mod:`pbrviz.scene.meshes`). A material called ``default`` (``pbrviz.Material()``)
exists without a table when an object uses it.

Examples
--------
>>> scene = scene_from_dict({
...     "model": "learnopengl",
...     "materials": {"gold": {"preset": "gold", "roughness": 0.3}},
...     "lights": [{"type": "point", "position": [0, 0, 10], "intensity": 100}],
...     "objects": [{"type": "sphere", "radius": 1.0, "material": "gold"}],
... })
>>> scene.material_names(), scene.lights[0].intensity
(['gold'], 100.0)
>>> scene_from_dict(scene_to_dict(scene)) == scene
True
>>> scene_from_dict({"lights": [{"type": "point", "position": [0, 0, 1], "intensity": -3}]},
...                 source="scene.toml")
Traceback (most recent call last):
...
pbrviz.scene.errors.SceneError: scene.toml: [lights.1] key 'intensity': must be a finite number >= 0, got -3
'''

from __future__ import annotations

import dataclasses
import math
import os
import re
import tomllib
from pathlib import Path

import numpy as np

from ..models import MODELS, Material
from . import _check as ck
from .errors import SceneError
from .kelvin import TEMPERATURE_RANGE, kelvin_to_rgb
from .meshes import load_mesh_file, smooth_normals, transform_mesh
from .presets import MATERIAL_PRESETS
from .types import (Camera, DirectionalLight, Display, Mesh, Plane, PointLight, Scene, Sphere,
                    SpotLight)

__all__ = ["load_scene", "load_toml", "scene_from_dict", "scene_to_dict", "TONEMAPS",
           "ENCODINGS", "LIGHT_TYPES", "OBJECT_TYPES"]

TONEMAPS = ("none", "reinhard", "aces")
ENCODINGS = ("gamma", "srgb")
LIGHT_TYPES = ("point", "directional", "spot")
OBJECT_TYPES = ("sphere", "plane", "mesh")
MAX_IMAGE_SIDE = 16384

_TOP_KEYS = ("name", "model", "width", "height", "size", "ambient", "background", "shadows",
             "camera", "display", "materials", "lights", "objects")
_CAMERA_KEYS = tuple(f.name for f in dataclasses.fields(Camera))
_DISPLAY_KEYS = tuple(f.name for f in dataclasses.fields(Display))
_MATERIAL_FIELDS = tuple(f.name for f in dataclasses.fields(Material) if f.name != "name")
_MATERIAL_KEYS = ("preset",) + _MATERIAL_FIELDS
_MATERIAL_RGB = ("base_color", "eta", "k", "edge_tint")
_LIGHT_KEYS = {
    "point": ("type", "position", "intensity", "color", "temperature", "radius"),
    "directional": ("type", "direction", "intensity", "color", "temperature"),
    "spot": ("type", "position", "direction", "focal_point", "intensity", "color", "temperature",
             "cone_angle", "exponent", "radius"),
}
_OBJECT_KEYS = {
    "sphere": ("type", "center", "radius", "material"),
    "plane": ("type", "point", "normal", "size", "material"),
    "mesh": ("type", "file", "transform", "vertices", "faces", "normals", "material"),
}
_TRANSFORM_KEYS = ("scale", "translate")
_DEFAULT_MATERIAL = "default"

_positive = ck.number(lo=0.0, lo_open=True)
_nonneg = ck.number(lo=0.0)
_any_number = ck.number()


# --------------------------------------------------------------------------- entry points

def load_scene(name_or_path) -> Scene:
    """A scene from a built-in name, a ``.toml`` file or a ``.gltf`` / ``.glb`` file.

    Parameters
    ----------
    name_or_path : str, os.PathLike or Scene
        A name in :data:`pbrviz.scene.BUILTIN_SCENES` (e.g. ``"spheres"``), or
        a path. A :class:`Scene` is returned as it is.

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        For an unknown name (the message lists the built-in ones), a missing
        or unreadable file, or anything wrong inside it.

    Examples
    --------
    >>> len(load_scene("spheres").objects)
    49
    >>> load_scene("spheeres")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pbrviz.scene.errors.SceneError: unknown scene 'spheeres' (did you mean 'spheres'?): not a built-in scene and not a .toml, .gltf or .glb file; the built-in scenes are: ...
    """
    from .builtin import BUILTIN_SCENES, builtin_scene  # builtin.py builds on this module

    if isinstance(name_or_path, Scene):
        return name_or_path
    text = os.fspath(name_or_path)
    if text in BUILTIN_SCENES:
        return builtin_scene(text)
    path = Path(text)
    suffix = path.suffix.lower()
    if suffix == ".toml":
        return load_toml(path)
    if suffix in (".gltf", ".glb"):
        from .gltf import load_gltf

        return load_gltf(path)
    if path.is_file():
        raise SceneError(f"unsupported scene file type {suffix or '(none)'!r}; a scene file is "
                         ".toml, .gltf or .glb", source=text)
    import difflib

    close = difflib.get_close_matches(text, list(BUILTIN_SCENES), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise SceneError(f"unknown scene {text!r}{hint}: not a built-in scene and not a .toml, .gltf "
                     f"or .glb file; the built-in scenes are: {', '.join(BUILTIN_SCENES)}")


def load_toml(path) -> Scene:
    """A scene from a TOML file (schema in this module's docstring).

    Mesh files are looked up relative to the TOML file's folder; the scene's
    name defaults to the file name without ``.toml``.

    Examples
    --------
    >>> import tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "one.toml")
    >>> _ = open(p, "w").write('[[objects]]\\ntype = "sphere"\\n')
    >>> load_toml(p).name
    'one'
    """
    path = Path(path)
    source = os.fspath(path)
    if not path.is_file():
        raise SceneError(f"scene file not found (looked at {path.absolute()})", source=source)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"not valid TOML: {e}", source=source) from None
    except (OSError, UnicodeDecodeError) as e:
        raise SceneError(f"cannot read the file: {e}", source=source) from None
    return scene_from_dict(data, source=source, base_dir=path.parent, default_name=path.stem)


def scene_from_dict(d, *, source="<dict>", base_dir=None, default_name="scene") -> Scene:
    """A scene from a dict with the structure of the TOML schema (see the module docstring).

    Parameters
    ----------
    d : dict
        As ``tomllib`` would return for a scene file.
    source : str, default "<dict>"
        Where it came from, for messages.
    base_dir : str or Path, optional
        Folder that relative mesh paths start from (default: the working directory).
    default_name : str, default "scene"
        The scene's name when ``d`` has no ``name``.

    Returns
    -------
    Scene

    Raises
    ------
    SceneError

    Examples
    --------
    >>> s = scene_from_dict({"size": [320, 200], "display": {"tonemap": "aces"}})
    >>> s.width, s.height, s.display.tonemap
    (320, 200, 'aces')
    """
    base_dir = Path.cwd() if base_dir is None else Path(base_dir)
    top = ck.Table(d, source=source, name=None, allowed=_TOP_KEYS)
    top.check_keys()
    width, height = _size(top)
    materials = _materials(top)
    objects = [_object(t, source=source, index=i, base_dir=base_dir)
               for i, t in enumerate(_array(top, "objects"), 1)]
    _check_material_refs(objects, materials, source=source)
    return Scene(
        camera=_camera(top),
        width=width,
        height=height,
        lights=[_light(t, source=source, index=i) for i, t in enumerate(_array(top, "lights"), 1)],
        objects=objects,
        materials=materials,
        ambient=top.get("ambient", ck.rgb(scalar_ok=True), (0.03, 0.03, 0.03)),
        display=_display(top),
        background=top.get("background", ck.rgb(hi=1.0, scalar_ok=True), (0.0, 0.0, 0.0)),
        shadows=top.get("shadows", ck.boolean, False),
        model=top.get("model", ck.choice(MODELS), "learnopengl"),
        name=top.get("name", ck.string, default_name),
    )


def scene_to_dict(scene: Scene, *, base_dir=None) -> dict:
    """The scene as plain Python values in the TOML schema; :func:`scene_from_dict` reads it back.

    Parameters
    ----------
    scene : Scene
    base_dir : str or Path, optional
        Mesh file paths are written relative to this folder when possible
        (pass the folder the dict will be saved in); absolute otherwise.

    Returns
    -------
    dict
        Only str, bool, int, float, lists and dicts (no None): ready for a
        TOML writer. Meshes loaded from a file are written as ``file`` plus
        ``transform``; other meshes (built in code, from glTF) as inline
        ``vertices`` / ``faces`` / ``normals`` lists.

    Examples
    --------
    >>> d = scene_to_dict(Scene(objects=[Sphere(radius=2.0)]))
    >>> d["objects"]
    [{'type': 'sphere', 'center': [0.0, 0.0, 0.0], 'radius': 2.0, 'material': 'default'}]
    """
    cam = scene.camera
    out = {
        "name": scene.name,
        "model": scene.model if isinstance(scene.model, str) else scene.model.name,
        "width": int(scene.width),
        "height": int(scene.height),
        "ambient": _floats(scene.ambient),
        "background": _floats(scene.background),
        "shadows": bool(scene.shadows),
        "camera": {
            "position": _floats(cam.position),
            "focal_point": _floats(cam.focal_point),
            "view_up": _floats(cam.view_up),
            "view_angle": float(cam.view_angle),
            "parallel_projection": bool(cam.parallel_projection),
            "parallel_scale": float(cam.parallel_scale),
        },
        "display": {k: getattr(scene.display, k) for k in _DISPLAY_KEYS},
        "materials": {name: _material_to_dict(m) for name, m in scene.materials.items()},
        "lights": [_light_to_dict(light) for light in scene.lights],
        "objects": [_object_to_dict(o, base_dir=base_dir) for o in scene.objects],
    }
    return out


# --------------------------------------------------------------------------- top-level parts

def _array(top: ck.Table, key: str) -> list:
    value = top.data.get(key, [])
    if not isinstance(value, list) or not all(isinstance(t, dict) for t in value):
        raise top.error(key, f"must be an array of tables ([[{key}]] in TOML), got "
                             f"{ck._show(value)}")
    return value


def _size(top: ck.Table):
    side = ck.integer(lo=1, hi=MAX_IMAGE_SIDE)
    if top.has("size"):
        if top.has("width") or top.has("height"):
            # two ways of saying one thing could disagree
            raise top.error("size", "give either size = [w, h] or width and height, not both")
        def pair(v):
            if not isinstance(v, (list, tuple)) or len(v) != 2:
                raise ValueError("not two values")
            return side(v[0]), side(v[1])

        return top.get("size", ck.custom(
            pair, f"must be [width, height], two integers in [1, {MAX_IMAGE_SIDE}]"))
    return top.get("width", side, 512), top.get("height", side, 512)


def _camera(top: ck.Table) -> Camera:
    t = ck.Table(top.data.get("camera", {}), source=top.source, name="camera",
                 allowed=_CAMERA_KEYS)
    t.check_keys()
    d = Camera()
    cam = Camera(
        position=t.get("position", ck.vec3(), d.position),
        focal_point=t.get("focal_point", ck.vec3(), d.focal_point),
        view_up=t.get("view_up", ck.vec3(nonzero=True), d.view_up),
        view_angle=t.get("view_angle", ck.number(lo=0.0, hi=180.0, lo_open=True, hi_open=True),
                         d.view_angle),
        parallel_projection=t.get("parallel_projection", ck.boolean, d.parallel_projection),
        parallel_scale=t.get("parallel_scale", _positive, d.parallel_scale),
    )
    fwd = np.subtract(cam.focal_point, cam.position)
    if np.linalg.norm(fwd) == 0.0:
        # the view direction is focal_point - position: it needs two distinct points
        raise t.error("focal_point", f"must differ from position {list(cam.position)}, got "
                                     f"{list(cam.focal_point)}")
    up = np.asarray(cam.view_up)
    if np.linalg.norm(np.cross(fwd / np.linalg.norm(fwd), up / np.linalg.norm(up))) < 1e-9:
        # VTK orthogonalises view_up against the view direction: parallel leaves nothing
        raise t.error("view_up", f"must not be parallel to the view direction "
                                 f"(focal_point - position), got {list(cam.view_up)}")
    return cam


def _display(top: ck.Table) -> Display:
    t = ck.Table(top.data.get("display", {}), source=top.source, name="display",
                 allowed=_DISPLAY_KEYS)
    t.check_keys()
    d = Display()
    return Display(
        tonemap=t.get("tonemap", ck.choice(TONEMAPS), d.tonemap),
        encoding=t.get("encoding", ck.choice(ENCODINGS), d.encoding),
        gamma=t.get("gamma", ck.number(lo=0.0, hi=10.0, lo_open=True), d.gamma),
        exposure=t.get("exposure", _positive, d.exposure),
    )


# --------------------------------------------------------------------------- materials

def _number_or_rgb(value):
    if ck._is_number(value):
        return _any_number(value)
    return ck.vec3()(value)


_MATERIAL_MSG = re.compile(r"^Material (\w+)")


def _materials(top: ck.Table) -> dict:
    tables = top.data.get("materials", {})
    if not isinstance(tables, dict):
        raise top.error("materials", f"must be a table of tables ([materials.NAME] in TOML), "
                                     f"got {ck._show(tables)}")
    out = {}
    for name, data in tables.items():
        out[name] = _material(ck.Table(data, source=top.source, name=f"materials.{name}",
                                       allowed=_MATERIAL_KEYS), name)
    if not out:
        out[_DEFAULT_MATERIAL] = Material(name=_DEFAULT_MATERIAL)
    return out


def _material(t: ck.Table, name: str) -> Material:
    t.check_keys()
    base = t.get("preset", ck.choice(MATERIAL_PRESETS), None)
    kw = {}
    for key in _MATERIAL_FIELDS:
        if t.has(key):
            # types here (a string or a bool is not a number); ranges in Material itself
            parse = (ck.custom(_number_or_rgb, "must be a number or 3 numbers [r, g, b]")
                     if key in _MATERIAL_RGB else _any_number)
            kw[key] = t.get(key, parse)
    try:
        if base is None:
            return Material(**kw, name=name)
        return MATERIAL_PRESETS[base].replace(**kw, name=name)
    except ValueError as e:
        msg = str(e)
        m = _MATERIAL_MSG.match(msg)
        key = m.group(1) if m else None
        if key in ("eta", "k") and key not in kw:  # "eta and k go together": name the one given
            key = "k" if "k" in kw else "eta"
        raise t.error(key, msg) from None


def _material_to_dict(m: Material) -> dict:
    d = m.to_dict()
    d.pop("name", None)  # the table's name is the material's name
    return {k: (_floats(v) if isinstance(v, list) else float(v)) for k, v in d.items()}


def _check_material_refs(objects, materials: dict, *, source):
    for i, obj in enumerate(objects, 1):
        if obj.material in materials:
            continue
        if obj.material == _DEFAULT_MATERIAL:
            materials[_DEFAULT_MATERIAL] = Material(name=_DEFAULT_MATERIAL)
            continue
        raise SceneError(f"unknown material {obj.material!r}; the scene defines: "
                         f"{', '.join(materials)} (add a [materials.{obj.material}] table)",
                         source=source, table=f"objects.{i}", key="material")


# --------------------------------------------------------------------------- lights

def _typed(data, *, source, name, types, allowed_by_type):
    t = ck.Table(data, source=source, name=name, allowed=("type",))
    kind = t.get("type", ck.choice(types))
    t.allowed = allowed_by_type[kind]
    t.check_keys()
    return t, kind


def _light_color(t: ck.Table):
    if t.has("temperature"):
        if t.has("color"):
            # two colours for one light: which one was meant?
            raise t.error("temperature", "give either color or temperature, not both")
        lo, hi = TEMPERATURE_RANGE
        kelvin = t.get("temperature", ck.number(lo=lo, hi=hi))
        return kelvin_to_rgb(kelvin)
    return t.get("color", ck.rgb(scalar_ok=True), (1.0, 1.0, 1.0))


def _light(data, *, source, index):
    t, kind = _typed(data, source=source, name=f"lights.{index}", types=LIGHT_TYPES,
                     allowed_by_type=_LIGHT_KEYS)
    common = {"color": _light_color(t), "intensity": t.get("intensity", _nonneg, 1.0)}
    if kind == "directional":
        return DirectionalLight(direction=t.get("direction", ck.vec3(nonzero=True)), **common)
    position = t.get("position", ck.vec3())
    radius = t.get("radius", _positive, None)
    if kind == "point":
        return PointLight(position=position, radius=radius, **common)
    if t.has("direction") == t.has("focal_point"):
        # a spot needs exactly one way of saying where it points
        raise t.error("direction", "a spot light needs either direction or focal_point "
                                   "(exactly one)")
    if t.has("direction"):
        direction = t.get("direction", ck.vec3(nonzero=True))
    else:
        fp = t.get("focal_point", ck.vec3())
        direction = tuple(float(a - b) for a, b in zip(fp, position))
        if math.hypot(*direction) == 0.0:
            raise t.error("focal_point", f"must differ from position {list(position)}")
    return SpotLight(position=position, direction=direction, radius=radius,
                     cone_angle=t.get("cone_angle", ck.number(lo=0.0, hi=90.0, lo_open=True,
                                                              hi_open=True), 30.0),
                     exponent=t.get("exponent", _nonneg, 1.0), **common)


def _light_to_dict(light) -> dict:
    if isinstance(light, PointLight):
        d = {"type": "point", "position": _floats(light.position)}
    elif isinstance(light, DirectionalLight):
        d = {"type": "directional", "direction": _floats(light.direction)}
    elif isinstance(light, SpotLight):
        d = {"type": "spot", "position": _floats(light.position),
             "direction": _floats(light.direction), "cone_angle": float(light.cone_angle),
             "exponent": float(light.exponent)}
    else:
        raise TypeError(f"not a light: {light!r}")
    d["intensity"] = float(light.intensity)
    d["color"] = _floats(light.color)
    if getattr(light, "radius", None) is not None:
        d["radius"] = float(light.radius)
    return d


# --------------------------------------------------------------------------- objects

def _object(data, *, source, index, base_dir: Path):
    t, kind = _typed(data, source=source, name=f"objects.{index}", types=OBJECT_TYPES,
                     allowed_by_type=_OBJECT_KEYS)
    material = t.get("material", ck.string, _DEFAULT_MATERIAL)
    if kind == "sphere":
        return Sphere(center=t.get("center", ck.vec3(), (0.0, 0.0, 0.0)),
                      radius=t.get("radius", _positive, 1.0), material=material)
    if kind == "plane":
        return Plane(point=t.get("point", ck.vec3(), (0.0, 0.0, 0.0)),
                     normal=t.get("normal", ck.vec3(nonzero=True), (0.0, 0.0, 1.0)),
                     size=t.get("size", _positive, None), material=material)
    if t.has("file"):
        for key in ("vertices", "faces", "normals"):
            if t.has(key):
                # the file and the inline arrays could disagree
                raise t.error(key, "give either file or inline vertices/faces, not both")
        return _mesh_file(t, material=material, base_dir=base_dir)
    if t.has("transform"):
        raise t.error("transform", "only applies to a mesh file (key 'file')")
    return _mesh_inline(t, material=material)


def _mesh_file(t: ck.Table, *, material, base_dir: Path) -> Mesh:
    file = t.get("file", ck.string)
    path = Path(file)
    if not path.is_absolute():
        path = base_dir / path
    path = Path(os.path.abspath(path))
    if not path.is_file():
        raise t.error("file", f"mesh file not found: {path} (a relative path starts at "
                              f"{Path(os.path.abspath(base_dir))}), got {file!r}")
    tr = ck.Table(t.data.get("transform", {}), source=t.source, name=f"{t.name}.transform",
                  allowed=_TRANSFORM_KEYS)
    tr.check_keys()
    transform = {}
    if tr.has("scale"):
        transform["scale"] = tr.get("scale", ck.custom(
            _scale, "must be a number > 0 or 3 numbers [sx, sy, sz], each > 0"))
    if tr.has("translate"):
        transform["translate"] = tr.get("translate", ck.vec3())
    try:
        v, f, n = load_mesh_file(path)
    except (ValueError, OSError) as e:
        raise t.error("file", f"cannot load the mesh: {e}") from None
    v, n = transform_mesh(v, n, scale=transform.get("scale", 1.0),
                          translate=transform.get("translate", (0.0, 0.0, 0.0)))
    return Mesh(vertices=v, faces=f, normals=n, material=material, source=os.fspath(path),
                transform=transform)


def _scale(value):
    s = _positive(value) if ck._is_number(value) else ck.vec3()(value)
    if min(np.atleast_1d(s)) <= 0.0:  # a zero or negative scale flattens or mirrors the mesh
        raise ValueError("scale must be > 0")
    return s


def _mesh_inline(t: ck.Table, *, material) -> Mesh:
    v = t.get("vertices", ck.custom(_vertex_array, "must be a list of [x, y, z] finite numbers "
                                                   "(at least 3 vertices)"))
    f = t.get("faces", ck.custom(lambda x: _face_array(x, len(v)),
                                 f"must be a list of [i, j, k] integers in [0, {len(v) - 1}] "
                                 "(at least 1 face)"))
    if t.has("normals"):
        n = t.get("normals", ck.custom(lambda x: _normal_array(x, len(v)),
                                       f"must be {len(v)} non-zero [nx, ny, nz], one per vertex"))
    else:
        n = smooth_normals(v, f)
    return Mesh(vertices=v, faces=f, normals=n, material=material)


def _vertex_array(value):
    a = np.asarray(value, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < 3 or not np.all(np.isfinite(a)):
        raise ValueError("bad vertices")
    return a


def _face_array(value, n_vertices):
    a = np.asarray(value)
    if a.dtype.kind == "f" and np.all(np.isfinite(a)) and np.all(a == np.round(a)):
        a = a.astype(np.int64)
    if (a.dtype.kind not in "iu" or a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < 1
            or a.min() < 0 or a.max() >= n_vertices):
        raise ValueError("bad faces")
    return a.astype(np.int64)


def _normal_array(value, n_vertices):
    a = _vertex_array(value)
    norm = np.linalg.norm(a, axis=1)
    if a.shape[0] != n_vertices or np.any(norm == 0.0):
        raise ValueError("bad normals")
    # unit rows stay bit for bit (round trips); others are normalised
    off = np.abs(norm - 1.0) > 1e-12
    a[off] = a[off] / norm[off, None]
    return a


def _object_to_dict(obj, *, base_dir=None) -> dict:
    if isinstance(obj, Sphere):
        return {"type": "sphere", "center": _floats(obj.center), "radius": float(obj.radius),
                "material": obj.material}
    if isinstance(obj, Plane):
        d = {"type": "plane", "point": _floats(obj.point), "normal": _floats(obj.normal)}
        if obj.size is not None:
            d["size"] = float(obj.size)
        d["material"] = obj.material
        return d
    if isinstance(obj, Mesh):
        d = {"type": "mesh"}
        if obj.source is not None and obj.transform is not None:
            d["file"] = _rel_path(obj.source, base_dir)
            if obj.transform:
                d["transform"] = {k: (_floats(v) if np.ndim(v) else float(v))
                                  for k, v in obj.transform.items()}
        else:
            d["vertices"] = np.asarray(obj.vertices, dtype=np.float64).tolist()
            d["faces"] = np.asarray(obj.faces, dtype=np.int64).tolist()
            d["normals"] = np.asarray(obj.normals, dtype=np.float64).tolist()
        d["material"] = obj.material
        return d
    raise TypeError(f"not a scene object: {obj!r}")


def _rel_path(path, base_dir) -> str:
    if base_dir is None:
        return os.fspath(path)
    try:
        return os.path.relpath(path, base_dir)
    except ValueError:  # another drive (Windows): no relative path exists
        return os.fspath(path)


def _floats(v) -> list:
    return [float(x) for x in np.ravel(v)]
