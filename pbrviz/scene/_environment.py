"""The ``[environment]`` table of a scene file, read and written back.

.. code-block:: toml

    [environment]
    map = "studio"          # uniform | studio | sky, or a .hdr / .exr file (relative to the scene file)
    intensity = 1.0         # radiance multiplier, >= 0
    rotation = 0.0          # degrees about the up axis
    background = true       # draw the environment behind the scene
    up = [0.0, 1.0, 0.0]    # the map's up axis in world space
    color = [1.0, 1.0, 1.0] # uniform: its radiance; otherwise a tint; each >= 0
    resolution = 128        # built-ins: rows H of the map (W = 2H), in [2, 8192]
    sun_direction = [0.0, 0.57, 0.82]  # sky: toward the sun (map frame, y up)
    sun_radius = 2.0        # sky: angular radius in degrees, (0, 45]
    sun_irradiance = 3.0    # sky: irradiance on a surface facing the sun, >= 0

The convention of the map itself is in :mod:`pbrviz.envmap`.

Examples
--------
>>> from pbrviz.scene import scene_from_dict
>>> scene_from_dict({"environment": {"map": "sky", "sun_radius": 0.5}}).environment.sun_radius
0.5
>>> scene_from_dict({"environment": {"map": "sky", "sun_radius": 0}}, source="s.toml")
Traceback (most recent call last):
...
pbrviz.scene.errors.SceneError: s.toml: [environment] key 'sun_radius': must be a finite number in (0, 45], got 0
"""

from __future__ import annotations

import os
from pathlib import Path

from .. import validate as v
from ..envmap import BUILTIN_MAPS, MAP_SUFFIXES, MAP_WORDS, Environment, read_map
from . import _check as ck

__all__ = ["parse_environment", "environment_to_dict", "ENVIRONMENT_KEYS"]

ENVIRONMENT_KEYS = ("map", "intensity", "rotation", "background", "up", "color", "resolution",
                    "sun_direction", "sun_radius", "sun_irradiance")


def _map_name(value):
    if not isinstance(value, str) or not value:
        raise ValueError("not a string")
    if value not in BUILTIN_MAPS and Path(value).suffix.lower() not in MAP_SUFFIXES:
        raise ValueError("not a map")
    return value


def parse_environment(top: ck.Table, *, base_dir: Path):
    """The scene's Environment from its ``[environment]`` table, or None when absent.

    A map file is found relative to ``base_dir`` and read now (a bad file is the
    scene's error); every other value is the Environment's to check.

    Examples
    --------
    >>> top = ck.Table({"environment": {"map": "sky", "intensity": 2.0}}, source="s.toml", name=None,
    ...                allowed=["environment"])
    >>> env = parse_environment(top, base_dir=Path("."))
    >>> env.map, env.intensity, env.rotation   # the rest at the Environment's defaults
    ('sky', 2.0, 0.0)
    >>> parse_environment(ck.Table({}, source="s.toml", name=None, allowed=[]), base_dir=Path(".")) is None
    True
    """
    if "environment" not in top.data:
        return None
    t = ck.Table(top.data["environment"], source=top.source, name="environment",
                 allowed=ENVIRONMENT_KEYS)
    t.check_keys()
    name = t.get("map", v.custom(_map_name, MAP_WORDS), Environment.map)
    if name not in BUILTIN_MAPS:
        path = Path(name)
        if not path.is_absolute():
            path = Path(base_dir) / path
        path = Path(os.path.abspath(path))
        try:
            read_map(path)  # a bad file is the scene's error, found now
        except ValueError as e:
            raise t.error("map", str(e)) from None
        name = os.fspath(path)
    return t.made(Environment, map=name, **t.given(ENVIRONMENT_KEYS[1:]))


def environment_to_dict(env, *, base_dir=None) -> dict:
    """The environment as TOML-ready values (a map given as ``data`` cannot be written).

    Examples
    --------
    >>> d = environment_to_dict(Environment(map="uniform", color=(0.5, 0.5, 0.5)))
    >>> d["map"], d["color"], sorted(d) == sorted(ENVIRONMENT_KEYS)   # every key a file may give
    ('uniform', [0.5, 0.5, 0.5], True)
    """
    if env.data is not None:
        raise ValueError(f"environment {env.map!r} was given as an array in code; "
                         "save it as .exr or .hdr to write the scene")
    name = env.map
    if env.is_file and base_dir is not None:
        try:
            name = os.path.relpath(name, base_dir)
        except ValueError:  # another drive: keep it absolute
            pass
    return {"map": name, "intensity": env.intensity, "rotation": env.rotation,
            "background": env.background, "up": list(env.up), "color": list(env.color),
            "resolution": env.resolution, "sun_direction": list(env.sun_direction),
            "sun_radius": env.sun_radius, "sun_irradiance": env.sun_irradiance}
