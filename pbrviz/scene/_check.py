"""Reading one table of a scene description, key by key, with messages for people.

:class:`Table` wraps a dict from TOML (or Python) and hands out validated
values; each parser below returns plain Python values (floats, tuples of
floats) or raises :class:`SceneError` naming the file, table and key.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from numbers import Integral, Real

from ..constants import SCENE_COLOR_MAX, SCENE_COORD_MAX, SCENE_POSITIVE_MIN, SCENE_VALUE_MAX
from .errors import SceneError

__all__ = ["Table", "number", "integer", "boolean", "string", "choice", "vec3", "rgb", "custom",
           "MISSING", "validate_scene", "scene_warnings", "argument"]

#: said after a float32 bound, so the reader knows why a finite number is refused
_F32 = "(the float32 kernels' range)"


class _Missing:
    def __repr__(self):
        return "MISSING"


MISSING = _Missing()


def _show(value) -> str:
    """A short repr of a bad value for a message (long lists cut)."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_number(value) -> bool:
    # bool is an int in Python, but `true` is never meant as 1 in a scene file
    return isinstance(value, Real) and not isinstance(value, bool)


class Table:
    """One table of a scene: typed access to its keys, and an unknown-key check.

    Parameters
    ----------
    data : dict
        The table's keys and values.
    source : str
        File name (or ``"<dict>"``) for messages.
    name : str or None
        The table as written in the file (``"camera"``, ``"lights.2"``); None at the top level.
    allowed : iterable of str
        Every key this table may have, for :meth:`check_keys`.

    Examples
    --------
    >>> t = Table({"view_angle": 30}, source="s.toml", name="camera", allowed=["view_angle"])
    >>> t.get("view_angle", number(lo=0, hi=180, lo_open=True, hi_open=True), 30.0)
    30.0
    >>> Table({"fov": 30}, source="s.toml", name="camera", allowed=["view_angle"]).check_keys()
    Traceback (most recent call last):
    ...
    pbrviz.scene.errors.SceneError: s.toml: [camera] unknown key 'fov'; allowed keys: view_angle
    """

    def __init__(self, data, *, source: str, name: str | None, allowed):
        if not isinstance(data, dict):
            # a table written as a value (camera = 3) cannot be read key by key
            raise SceneError(f"must be a table (key = value pairs), got {_show(data)}",
                             source=source, table=name)
        self.data = data
        self.source = source
        self.name = name
        self.allowed = tuple(allowed)

    def error(self, key, message) -> SceneError:
        """A SceneError located at ``key`` of this table."""
        return SceneError(message, source=self.source, table=self.name, key=key)

    def check_keys(self, allowed=None):
        """Raise on the first key that is not allowed, listing the allowed ones."""
        allowed = tuple(self.allowed if allowed is None else allowed)
        for key in self.data:
            if key not in allowed:
                close = difflib.get_close_matches(str(key), allowed, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                where = f"[{self.name}] " if self.name else "top level: "
                raise SceneError(f"{where}unknown key {key!r}{hint}; allowed keys: "
                                 f"{', '.join(allowed)}", source=self.source)

    def has(self, key) -> bool:
        return key in self.data

    def get(self, key, parse, default=MISSING):
        """The value of ``key`` through ``parse``; ``default`` when absent (required if MISSING)."""
        if key not in self.data:
            if default is MISSING:
                raise self.error(key, "is required")
            return default
        try:
            return parse(self.data[key])
        except _Bad as e:
            raise self.error(key, f"{e.args[0]}, got {_show(self.data[key])}") from None


class _Bad(Exception):
    """A parser's complaint, turned into a located SceneError by Table.get."""


def number(*, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False):
    """Parser for one finite real number in a range (bools refused).

    An open end is bounded by what float32 kernels carry: magnitudes above
    ``SCENE_VALUE_MAX`` (1e15) are refused, and so are positive numbers
    (``lo=0, lo_open=True``) below ``SCENE_POSITIVE_MIN`` (1e-6).

    Examples
    --------
    >>> number(lo=0)(3)
    3.0
    >>> number(lo=0)(1e300)
    Traceback (most recent call last):
    ...
    pbrviz.scene._check._Bad: must be a finite number >= 0, at most 1e+15 (the float32 kernels' range)
    """
    def rng():
        if lo == -math.inf and hi == math.inf:
            return ""
        if hi == math.inf:
            return f" {'>' if lo_open else '>='} {lo:g}"
        if lo == -math.inf:
            return f" {'<' if hi_open else '<='} {hi:g}"
        return f" in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"

    def parse(value):
        if not _is_number(value):
            raise _Bad(f"must be a number{rng()}")
        v = float(value)
        if not math.isfinite(v):
            raise _Bad(f"must be a finite number{rng()}")
        if v < lo or v > hi or (lo_open and v <= lo) or (hi_open and v >= hi):
            raise _Bad(f"must be a finite number{rng()}")
        if hi == math.inf and v > SCENE_VALUE_MAX:
            raise _Bad(f"must be a finite number{rng()}, at most {SCENE_VALUE_MAX:g} {_F32}")
        if lo == -math.inf and v < -SCENE_VALUE_MAX:
            raise _Bad(f"must be a finite number{rng()}, at least {-SCENE_VALUE_MAX:g} {_F32}")
        if lo == 0.0 and lo_open and v < SCENE_POSITIVE_MIN:
            raise _Bad(f"must be a finite number{rng()}, at least {SCENE_POSITIVE_MIN:g} {_F32}")
        return v
    return parse


def integer(*, lo, hi):
    """Parser for an integer in [lo, hi] (a float with an integral value is accepted).

    Examples
    --------
    >>> integer(lo=1, hi=10)(4.0)
    4
    """
    def parse(value):
        ok = isinstance(value, Integral) and not isinstance(value, bool)
        if isinstance(value, float) and math.isfinite(value) and value.is_integer():
            ok, value = True, int(value)
        if not ok or not lo <= value <= hi:
            raise _Bad(f"must be an integer in [{lo}, {hi}]")
        return int(value)
    return parse


def boolean(value):
    """Parser for true / false (TOML booleans only: 0 and 1 are refused)."""
    if not isinstance(value, bool):
        raise _Bad("must be true or false")
    return value


def string(value):
    """Parser for a non-empty string."""
    if not isinstance(value, str) or not value:
        raise _Bad("must be a non-empty string")
    return value


def choice(options):
    """Parser for one of the given strings.

    Examples
    --------
    >>> choice(("none", "aces"))("aces")
    'aces'
    """
    options = tuple(options)

    def parse(value):
        if value not in options:
            raise _Bad(f"must be one of: {', '.join(map(repr, options))}")
        return value
    return parse


def _triple(value, what):
    if hasattr(value, "tolist") and not isinstance(value, (list, tuple)):
        value = value.tolist()  # a NumPy array from Python code: its values, not its type
    if (not isinstance(value, (list, tuple)) or len(value) != 3
            or not all(_is_number(v) for v in value)):
        raise _Bad(f"must be {what}")
    out = tuple(float(v) for v in value)
    if not all(math.isfinite(v) for v in out):
        raise _Bad(f"must be {what} (finite)")
    return out


def vec3(*, nonzero=False):
    """Parser for three finite numbers ``[x, y, z]``, each within +-``SCENE_COORD_MAX`` (1e6);
    ``nonzero`` refuses vectors shorter than ``SCENE_POSITIVE_MIN`` (1e-6): a direction.

    Examples
    --------
    >>> vec3()([0, 1, 2])
    (0.0, 1.0, 2.0)
    >>> vec3(nonzero=True)([0, 0, 1e-320])
    Traceback (most recent call last):
    ...
    pbrviz.scene._check._Bad: must be 3 numbers [x, y, z], not all zero (length at least 1e-06)
    """
    what = "3 numbers [x, y, z]" + (", not all zero" if nonzero else "")

    def parse(value):
        out = _triple(value, what)
        if max(abs(v) for v in out) > SCENE_COORD_MAX:
            raise _Bad(f"must be {what}, each in [{-SCENE_COORD_MAX:g}, {SCENE_COORD_MAX:g}] "
                       f"{_F32}")
        if nonzero and math.hypot(*out) < SCENE_POSITIVE_MIN:
            # a direction or a normal of (about) length 0 has no direction
            raise _Bad(f"must be {what} (length at least {SCENE_POSITIVE_MIN:g})")
        return out
    return parse


def rgb(*, lo=0.0, hi=math.inf, scalar_ok=False):
    """Parser for a colour ``[r, g, b]`` with every channel in [lo, hi]; one number means grey
    when ``scalar_ok``.

    Examples
    --------
    >>> rgb(hi=1.0, scalar_ok=True)(0.5)
    (0.5, 0.5, 0.5)
    """
    rng = f">= {lo:g}" if hi == math.inf else f"in [{lo:g}, {hi:g}]"
    what = ("one number or " if scalar_ok else "") + f"3 numbers [r, g, b], each {rng}"

    def parse(value):
        if scalar_ok and _is_number(value):
            value = [value] * 3
        out = _triple(value, what)
        if any(v < lo or v > hi for v in out):
            raise _Bad(f"must be {what}")
        if hi == math.inf and max(out) > SCENE_COLOR_MAX:
            raise _Bad(f"must be {what}, at most {SCENE_COLOR_MAX:g} {_F32}; use the intensity "
                       "for brightness")
        return out
    return parse


def custom(check, message):
    """Parser from a predicate: ``check(value)`` returns the parsed value or raises ValueError."""
    def parse(value):
        try:
            return check(value)
        except (ValueError, TypeError, _Bad):
            raise _Bad(message) from None
    return parse


def argument(value, parse, *, name: str, caller: str):
    """A keyword argument of a library call through one of the parsers above: the
    parsed value, or one :class:`SceneError` naming the call, the argument, what
    is allowed and what was given.

    Examples
    --------
    >>> argument(2, integer(lo=0, hi=64), name="erode", caller="crosscheck")
    2
    >>> argument(float("nan"), integer(lo=0, hi=64), name="erode", caller="crosscheck")
    Traceback (most recent call last):
    ...
    pbrviz.scene.errors.SceneError: crosscheck(): argument 'erode': must be an integer in [0, 64], got nan
    """
    try:
        return parse(value)
    except _Bad as e:
        raise SceneError(f"{caller}(): argument {name!r}: {e.args[0]}, got {_show(value)}") from None


# --------------------------------------------------------------------------- scenes built in Python

def _raw_scene(scene) -> dict:
    """A Scene as the TOML-shaped dict it would have been read from, values untouched
    (no float() or int(): a string, a bool or NaN stays what it is, for the checks)."""
    from ..models import BRDFModel, Material
    from .types import (Camera, DirectionalLight, Display, Mesh, Plane, PointLight, Sphere,
                        SpotLight)

    def fields(obj, names):
        return {k: getattr(obj, k) for k in names if getattr(obj, k) is not None}

    def light(lt, i):
        if isinstance(lt, PointLight):
            return {"type": "point", **fields(lt, ("position", "color", "intensity", "radius"))}
        if isinstance(lt, DirectionalLight):
            return {"type": "directional", **fields(lt, ("direction", "color", "intensity"))}
        if isinstance(lt, SpotLight):
            return {"type": "spot", **fields(lt, ("position", "direction", "color", "intensity",
                                                  "cone_angle", "exponent", "radius"))}
        raise SceneError(f"must be a PointLight, DirectionalLight or SpotLight, got "
                         f"{_show(lt)}", source=_source(scene), table=f"lights.{i}")

    def obj(o, i):
        if isinstance(o, Sphere):
            return {"type": "sphere", **fields(o, ("center", "radius", "material"))}
        if isinstance(o, Plane):
            return {"type": "plane", **fields(o, ("point", "normal", "size", "material"))}
        if isinstance(o, Mesh):
            return {"type": "mesh", "vertices": o.vertices, "faces": o.faces,
                    "normals": o.normals, "material": o.material}
        raise SceneError(f"must be a Sphere, Plane or Mesh, got {_show(o)}",
                         source=_source(scene), table=f"objects.{i}")

    def material(m, name):
        if not isinstance(m, Material):  # a Material checks its own values when it is made
            raise SceneError(f"must be a pbrviz.Material, got {_show(m)}", source=_source(scene),
                             table=f"materials.{name}")
        return {k: v for k, v in m.to_dict().items() if k != "name"}

    def seq(value, what):
        if not isinstance(value, (list, tuple)):
            raise SceneError(f"must be a list of {what}, got {_show(value)}",
                             source=_source(scene), key=what)
        return value

    cam, disp = scene.camera, scene.display
    if not isinstance(cam, Camera):
        raise SceneError(f"must be a Camera, got {_show(cam)}", source=_source(scene),
                         key="camera")
    if not isinstance(disp, Display):
        raise SceneError(f"must be a Display, got {_show(disp)}", source=_source(scene),
                         key="display")
    if not isinstance(scene.materials, dict):
        raise SceneError(f"must be a dict of name -> Material, got {_show(scene.materials)}",
                         source=_source(scene), key="materials")
    model = scene.model.name if isinstance(scene.model, BRDFModel) else scene.model
    extra = {}
    env = getattr(scene, "environment", None)
    if env is not None:
        from ..envmap import BUILTIN_MAPS

        if getattr(env, "data", None) is None and env.map in BUILTIN_MAPS:
            # a built-in map: every value checked as its [environment] table would be
            # (a map file or an array given in code is kept as it is, checked where it is read)
            extra["environment"] = fields(env, ("map", "intensity", "rotation", "background",
                                                "up", "color", "resolution", "sun_direction",
                                                "sun_radius", "sun_irradiance"))
    return {**extra,
        "name": scene.name, "model": model, "width": scene.width, "height": scene.height,
        "ambient": scene.ambient, "background": scene.background, "shadows": scene.shadows,
        "camera": fields(cam, ("position", "focal_point", "view_up", "view_angle",
                               "parallel_projection", "parallel_scale")),
        "display": fields(disp, ("tonemap", "encoding", "gamma", "exposure")),
        "materials": {n: material(m, n) for n, m in scene.materials.items()},
        "lights": [light(lt, i) for i, lt in enumerate(seq(scene.lights, "lights"), 1)],
        "objects": [obj(o, i) for i, o in enumerate(seq(scene.objects, "objects"), 1)],
    }


def _source(scene) -> str:
    return f"Scene {getattr(scene, 'name', '?')!r}"


def validate_scene(scene, *, source=None):
    """Check a :class:`~pbrviz.scene.Scene` built in Python with the very checks (and
    messages) a TOML file gets; raise the one :class:`SceneError` on the first problem.

    The scene is written as the TOML-shaped dict it would have been read from,
    its values untouched, and read back by :func:`pbrviz.scene.scene_from_dict`:
    one validator for files, dicts and Python objects. Tables in arrays are
    numbered from 1 as in files (``[lights.1]`` is ``scene.lights[0]``).
    :func:`pbrviz.render` calls it once per render (the dataclasses are plain
    and mutable, so they are checked when used, not when made; a
    :class:`~pbrviz.Material` is frozen and checks itself when made).

    Parameters
    ----------
    scene : Scene
    source : str, optional
        Where it came from, for messages (default ``Scene 'NAME'``).

    Returns
    -------
    Scene
        The scene as read back (normalised values: floats, tuples).

    Examples
    --------
    >>> from pbrviz.scene import Scene, PointLight
    >>> validate_scene(Scene(lights=[PointLight(intensity=float("nan"))]))
    Traceback (most recent call last):
    ...
    pbrviz.scene.errors.SceneError: Scene 'scene': [lights.1] key 'intensity': must be a finite number >= 0, got nan
    """
    from . import Scene, scene_from_dict

    if not isinstance(scene, Scene):
        raise SceneError(f"expected a pbrviz.scene.Scene, got {_show(scene)}")
    raw = _raw_scene(scene)
    out = scene_from_dict(raw, source=source or _source(scene), default_name=scene.name)
    for a, b in zip(out.objects, scene.objects):  # where meshes came from, for messages
        if hasattr(b, "source") and hasattr(a, "source"):
            a.source, a.transform = b.source, b.transform
    for f in dataclasses.fields(scene):  # what the checks above do not rebuild, kept as given
        if f.name not in _REBUILT:
            setattr(out, f.name, getattr(scene, f.name))
    return out


_last_checked = None  # the last scene checked: (its pickle, the checked copy, that copy's pickle)


def validate_scene_once(scene):
    """:func:`validate_scene` (scene), or its last result when the scene is the same as then.

    A frame loop draws one scene again and again, and the check reads every value
    as a file is read (5-7 ms a frame for the 49 spheres of ``spheres``). The scene
    is the same when its pickle is (exact: floats, arrays, strings; ~0.2 ms); the
    copy handed out is reused only while its own pickle is unchanged. A scene that
    cannot be pickled is checked every time.
    """
    import pickle

    global _last_checked
    dump = lambda x: pickle.dumps(x, protocol=pickle.HIGHEST_PROTOCOL)  # noqa: E731
    try:
        key = dump(scene)
    except Exception:  # noqa: BLE001 - anything unpicklable: no memo, just the check
        return validate_scene(scene)
    last = _last_checked
    if last is not None and last[0] == key and dump(last[1]) == last[2]:
        return last[1]
    out = validate_scene(scene)
    _last_checked = (key, out, dump(out))
    return out


#: the Scene fields validate_scene rebuilds from their checked values
_REBUILT = ("name", "model", "width", "height", "ambient", "background", "shadows", "camera",
            "display", "materials", "lights", "objects")


def scene_warnings(scene) -> list[str]:
    """What makes an accepted scene render as nobody means it (empty, unlit, zero-area
    meshes), one line each; :func:`pbrviz.render` issues them as :class:`SceneWarning`.

    Examples
    --------
    >>> from pbrviz.scene import Scene
    >>> scene_warnings(Scene(name="empty"))
    ["scene 'empty' has no objects: the image is the background only"]
    """
    import numpy as np

    from .types import Mesh

    out = []
    name = getattr(scene, "name", "scene")
    if not scene.objects:
        out.append(f"scene {name!r} has no objects: the image is the background only")
    has_env = getattr(scene, "environment", None) is not None
    if scene.objects and not scene.lights and not has_env:
        lit = "only the ambient term lights it" if max(scene.ambient) > 0 else "it renders black"
        out.append(f"scene {name!r} has no lights: {lit}")
    for i, o in enumerate(scene.objects, 1):
        if isinstance(o, Mesh) and len(o.faces):
            v = np.asarray(o.vertices, dtype=np.float64)
            f = np.asarray(o.faces)
            area = np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]),
                                  axis=1)
            if not np.any(area > 0):
                out.append(f"scene {name!r}: [objects.{i}] mesh has zero area (every triangle "
                           f"degenerate): it is invisible")
    return out
