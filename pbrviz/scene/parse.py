"""Scene dicts (the TOML schema, :mod:`pbrviz.scene.schema`) parsed and checked into :class:`~pbrviz.scene.types.Scene`.

Every problem raises one :class:`~pbrviz.scene.SceneError` naming the source,
the table and the key (see :mod:`pbrviz.scene.load`).
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
import numpy as np
from ..models import MODELS, Material
from . import _check as ck
from ._environment import parse_environment
from .errors import SceneError
from .kelvin import TEMPERATURE_RANGE, kelvin_to_rgb
from .meshes import load_mesh_file, smooth_normals, transform_mesh
from .presets import MATERIAL_PRESETS
from .types import (Camera, DirectionalLight, Display, Mesh, Plane, PointLight, Scene, Sphere,
                    SpotLight)

from .schema import (_CAMERA_KEYS, _DEFAULT_MATERIAL, _DISPLAY_KEYS, _LIGHT_KEYS, _MATERIAL_FIELDS,
                     _MATERIAL_KEYS, _MATERIAL_RGB, _OBJECT_KEYS, _TOP_KEYS, _TRANSFORM_KEYS, ENCODINGS,
                     LIGHT_TYPES, MAX_IMAGE_SIDE, OBJECT_TYPES, TONEMAPS)


_positive = ck.number(lo=0.0, lo_open=True)
_nonneg = ck.number(lo=0.0)
_any_number = ck.number()

def scene_from_dict(d, *, source="<dict>", base_dir=None, default_name="scene") -> Scene:
    """A scene from a dict with the structure of the TOML schema (:mod:`pbrviz.scene.schema`).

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
    # the small tables first: a bad [camera] is reported before a million objects are read
    width, height = _size(top)
    camera = _camera(top)
    display = _display(top)
    cheap = dict(
        ambient=top.get("ambient", ck.rgb(scalar_ok=True), (0.03, 0.03, 0.03)),
        background=top.get("background", ck.rgb(hi=1.0, scalar_ok=True), (0.0, 0.0, 0.0)),
        shadows=top.get("shadows", ck.boolean, False),
        model=top.get("model", ck.choice(MODELS), "learnopengl"),
        name=top.get("name", ck.string, default_name),
    )
    materials = _materials(top)
    lights = [_light(t, source=source, index=i) for i, t in enumerate(_array(top, "lights"), 1)]
    objects = [_object(t, source=source, index=i, base_dir=base_dir)
               for i, t in enumerate(_array(top, "objects"), 1)]
    _check_material_refs(objects, materials, source=source)
    return Scene(
        camera=camera,
        width=width,
        height=height,
        lights=lights,
        objects=objects,
        materials=materials,
        display=display,
        environment=parse_environment(top, base_dir=base_dir),
        **cheap,
    )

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
    if len(v) and np.max(np.abs(v)) > ck.SCENE_COORD_MAX:
        raise t.error("file", f"the mesh (after its transform) reaches {np.max(np.abs(v)):g}; "
                              f"vertices must be within +-{ck.SCENE_COORD_MAX:g} (the float32 "
                              "kernels' range)")
    return Mesh(vertices=v, faces=f, normals=n, material=material, source=os.fspath(path),
                transform=transform)


def _scale(value):
    s = _positive(value) if ck._is_number(value) else ck.vec3()(value)
    if min(np.atleast_1d(s)) <= 0.0:  # a zero or negative scale flattens or mirrors the mesh
        raise ValueError("scale must be > 0")
    return s


def _mesh_inline(t: ck.Table, *, material) -> Mesh:
    v = t.get("vertices", ck.custom(_vertex_array, "must be a list of [x, y, z] finite numbers "
                                                   f"within +-{ck.SCENE_COORD_MAX:g} (at least 3 "
                                                   "vertices)"))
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
    if np.max(np.abs(a)) > ck.SCENE_COORD_MAX:  # float32 kernels: as every coordinate
        raise ValueError("vertices beyond the float32 range")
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
    a = np.array(_vertex_array(value), dtype=np.float64)  # a copy: never the caller's array
    norm = np.linalg.norm(a, axis=1)
    if a.shape[0] != n_vertices or np.any(norm == 0.0):
        raise ValueError("bad normals")
    # unit rows stay bit for bit (round trips); others are normalised
    off = np.abs(norm - 1.0) > 1e-12
    a[off] = a[off] / norm[off, None]
    return a
