"""A glTF 2.0 file (``.gltf`` or ``.glb``) as a pbrviz scene.

What is read:

* **Meshes** — every triangle primitive, with its node's world transform
  applied (vertices by the matrix, normals by its inverse transpose, winding
  flipped under a mirroring transform), through trimesh. Normals are the
  file's ``NORMAL`` attribute when present, else trimesh's smooth vertex
  normals; always re-normalised. Lines and points are skipped.
* **Materials** — the metallic-roughness factors: ``baseColorFactor`` (RGB,
  linear as glTF defines it; alpha ignored) -> ``base_color``,
  ``metallicFactor`` -> ``metallic``, ``roughnessFactor`` -> ``roughness``,
  and ``KHR_materials_ior`` -> ``ior``. The factors are read from the file's
  JSON (trimesh rounds base colours to 8 bits); a primitive without a material
  gets glTF's default (white, metallic 1, roughness 1). **Textures, emission,
  alpha and every other extension are ignored**: a textured model renders
  with its factors only.
* **Camera** — the first node with a camera: perspective ``yfov`` ->
  ``view_angle`` (degrees, vertical as in VTK), ``aspectRatio`` -> image
  width; orthographic ``ymag`` -> ``parallel_scale``. The camera looks down
  its node's -Z with +Y up; the focal point is put at the model's centre
  depth along that line.
* **Lights** — ``KHR_lights_punctual``: point (intensity in candela, so the
  irradiance I cos(theta)/d^2 is our convention as it is), directional (lux),
  spot (the outer cone angle becomes ``cone_angle`` with ``exponent`` 1; glTF's
  smooth inner-to-outer edge is not reproduced); ``range`` -> ``radius``.

When the file has no camera, :func:`framing_camera` frames the model's
bounding sphere (view angle 30°, seen from the front, +Z, 20° above, +Y up
as glTF is). When it has no lights, :func:`default_light_rig` adds three
point lights (key, fill, back) around the bounding sphere at 2.5 radii from
its centre, with intensities ``E * d^2`` so the irradiance at the centre
(key 3, fill 1, back 2) does not depend on the model's size.

The scene uses the ``filament`` model (the BRDF glTF's specification
describes: GGX, height-correlated Smith, Schlick Fresnel, Lambert diffuse).

Examples
--------
>>> import tempfile, os, trimesh
>>> p = os.path.join(tempfile.mkdtemp(), "ball.glb")
>>> _ = trimesh.creation.icosphere(subdivisions=2).export(p)
>>> scene = load_gltf(p)
>>> len(scene.objects), len(scene.lights), scene.model
(1, 3, 'filament')
"""

from __future__ import annotations

import json
import math
import os
import struct
from pathlib import Path

import numpy as np

from ..models import Material
from .errors import SceneError
from .meshes import normalize_rows
from .types import Camera, DirectionalLight, Display, Mesh, PointLight, Scene, SpotLight

__all__ = ["load_gltf", "read_gltf_json", "framing_camera", "default_light_rig",
           "bounding_sphere"]

_GLB_MAGIC = b"glTF"
_CHUNK_JSON = 0x4E4F534A
_DEFAULT_MATERIAL = "gltf_default"
_RIG = (  # (name, direction in the camera frame (right, up, toward the camera), irradiance)
    ("key", (1.0, 1.0, 1.0), 3.0),
    ("fill", (-1.0, 0.25, 1.0), 1.0),
    ("back", (0.0, 1.0, -1.0), 2.0),
)
_RIG_DISTANCE = 2.5  # in bounding-sphere radii from the centre


def read_gltf_json(path) -> dict:
    """The JSON part of a ``.gltf`` file or of a ``.glb`` file's first chunk.

    Raises
    ------
    ValueError
        When the file is neither.
    """
    data = Path(path).read_bytes()
    if data[:4] == _GLB_MAGIC:
        if len(data) < 20:
            raise ValueError("truncated GLB header")
        length, kind = struct.unpack_from("<II", data, 12)
        if kind != _CHUNK_JSON:  # the spec puts the JSON chunk first
            raise ValueError("GLB file whose first chunk is not JSON")
        return json.loads(data[20:20 + length].decode("utf-8"))
    return json.loads(data.decode("utf-8"))


def bounding_sphere(points) -> tuple[np.ndarray, float]:
    """Centre (of the bounding box) and radius (largest distance to it) of points.

    Examples
    --------
    >>> c, r = bounding_sphere([[0, 0, 0], [2, 0, 0]])
    >>> c.tolist(), r
    ([1.0, 0.0, 0.0], 1.0)
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    c = 0.5 * (p.min(axis=0) + p.max(axis=0))
    r = float(np.max(np.linalg.norm(p - c, axis=1)))
    return c, max(r, 1e-9)  # a single point still gets a camera distance


def framing_camera(center, radius, *, view_angle=30.0, elevation=20.0, margin=1.05) -> Camera:
    """A camera in front (+Z) of a bounding sphere, ``elevation`` degrees above, +Y up,
    at the distance where the sphere fills the vertical view angle (times ``margin``).

    Examples
    --------
    >>> cam = framing_camera([0, 0, 0], 1.0)
    >>> round(float(np.linalg.norm(cam.position)), 3)   # 1.05 / sin(15 deg)
    4.057
    """
    c = np.asarray(center, dtype=np.float64)
    d = margin * radius / math.sin(math.radians(view_angle) / 2.0)
    e = math.radians(elevation)
    pos = c + d * np.array([0.0, math.sin(e), math.cos(e)])
    return Camera(position=tuple(pos.tolist()), focal_point=tuple(c.tolist()),
                  view_up=(0.0, 1.0, 0.0), view_angle=float(view_angle))


def default_light_rig(center, radius, camera: Camera) -> list:
    """Key, fill and back point lights around a bounding sphere, relative to the camera.

    Each sits at 2.5 radii from the centre, in a direction given in the
    camera's frame (right, up, toward the camera): key (1, 1, 1), fill
    (-1, 0.25, 1), back (0, 1, -1); its intensity is ``E * d^2`` with E = 3,
    1 and 2, so the irradiance at the centre, and the look, do not depend on
    the model's size.

    Examples
    --------
    >>> cam = framing_camera([0, 0, 0], 10.0)
    >>> [round(l.intensity / 25.0**2, 6) for l in default_light_rig([0, 0, 0], 10.0, cam)]
    [3.0, 1.0, 2.0]
    """
    fwd, right, up = camera.basis()
    c = np.asarray(center, dtype=np.float64)
    d = _RIG_DISTANCE * radius
    lights = []
    for _name, (a, b, t), irradiance in _RIG:
        w = a * right + b * up - t * fwd
        pos = c + d * w / np.linalg.norm(w)
        lights.append(PointLight(position=tuple(pos.tolist()), color=(1.0, 1.0, 1.0),
                                 intensity=float(irradiance * d * d)))
    return lights


def load_gltf(path) -> Scene:
    """A glTF 2.0 file as a scene (see the module docstring for what is read).

    Parameters
    ----------
    path : str or Path
        A ``.gltf`` (with its buffers beside it) or ``.glb`` file.

    Returns
    -------
    Scene
        Named after the file; meshes keep ``source = "file#node"`` and
        ``transform = None`` (their arrays stand on their own).

    Raises
    ------
    SceneError
        For a missing or unreadable file, or one without triangles.
    """
    import trimesh  # lazy: keeps `import pbrviz` cheap

    path = Path(path)
    source = os.fspath(path)
    if not path.is_file():
        raise SceneError(f"glTF file not found (looked at {path.absolute()})", source=source)
    try:
        header = read_gltf_json(path)
        tscene = trimesh.load(str(path), force="scene")
    except Exception as e:  # json, struct and trimesh errors alike: the file is unreadable
        raise SceneError(f"cannot read the glTF file: {e}", source=source) from None

    json_materials = [_material_from_json(m, i) for i, m in enumerate(header.get("materials", []))]
    materials: dict[str, Material] = {}
    objects = []
    for node in tscene.graph.nodes_geometry:
        transform, geom_name = tscene.graph[node]
        geom = tscene.geometry[geom_name]
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue  # lines and points have no surface to shade
        mat = _match_material(getattr(geom.visual, "material", None), json_materials)
        name = _material_name(mat, materials)
        objects.append(_world_mesh(geom, np.asarray(transform, dtype=np.float64),
                                   material=name, source=f"{source}#{node}"))
    if not objects:
        raise SceneError("the glTF file holds no triangle meshes", source=source)

    center, radius = bounding_sphere(np.concatenate([o.vertices for o in objects]))
    worlds = _node_world_matrices(header)
    width, height = 512, 512
    camera = None
    for i, node in enumerate(header.get("nodes", [])):
        if "camera" in node and i in worlds:
            try:
                camera, aspect = _camera_from_json(header["cameras"][node["camera"]], worlds[i],
                                                   center, radius)
            except (KeyError, IndexError, TypeError, ValueError):
                continue  # an incomplete camera: keep looking, else frame the model
            if aspect:
                width = max(1, int(round(height * aspect)))
            break
    if camera is None:
        camera = framing_camera(center, radius)
    lights = _lights_from_json(header, worlds)
    if not lights:
        lights = default_light_rig(center, radius, camera)
    return Scene(camera=camera, width=width, height=height, lights=lights, objects=objects,
                 materials=materials, ambient=(0.03, 0.03, 0.03),
                 display=Display(tonemap="reinhard", encoding="gamma", gamma=2.2),
                 model="filament", name=path.stem)


# --------------------------------------------------------------------------- materials

def _material_from_json(m: dict, index: int):
    """(name, Material) from a glTF material's factors; None for one we cannot use."""
    pbr = m.get("pbrMetallicRoughness", {})
    base = pbr.get("baseColorFactor", [1.0, 1.0, 1.0, 1.0])
    kw = {"base_color": tuple(float(np.clip(c, 0.0, 1.0)) for c in base[:3]),
          "metallic": float(np.clip(pbr.get("metallicFactor", 1.0), 0.0, 1.0)),
          "roughness": float(np.clip(pbr.get("roughnessFactor", 1.0), 0.0, 1.0))}
    ior = m.get("extensions", {}).get("KHR_materials_ior", {}).get("ior")
    # Material's ior is in (1, 4]: ior 1 (no reflection at all) is left at the default
    if ior is not None and 1.0 < float(ior) <= 4.0:
        kw["ior"] = float(ior)
    name = m.get("name") or f"material_{index}"
    try:
        return name, Material(**kw, name=name), m.get("name")
    except ValueError:
        return None


def _match_material(tmat, json_materials):
    """The file's material a trimesh material came from: same name, same 8-bit colour."""
    if tmat is None:
        return (_DEFAULT_MATERIAL, Material(base_color=1.0, metallic=1.0, roughness=1.0,
                                            name=_DEFAULT_MATERIAL), None)
    factors = _trimesh_factors(tmat)
    for entry in json_materials:
        if entry is None:
            continue
        name, mat, raw_name = entry
        if (raw_name or None) != (getattr(tmat, "name", None) or None):
            continue
        q = np.round(np.asarray(mat.base_color) * 255.0)
        if factors is None or np.all(np.abs(q - factors[0]) <= 1.0):
            return entry
    # not found in the JSON (a format trimesh converted): its own, 8-bit, factors
    if factors is None:
        return (_DEFAULT_MATERIAL, Material(base_color=1.0, metallic=1.0, roughness=1.0,
                                            name=_DEFAULT_MATERIAL), None)
    rgb, metal, rough = factors
    name = getattr(tmat, "name", None) or "material"
    return name, Material(base_color=tuple((rgb / 255.0).tolist()), metallic=metal,
                          roughness=rough, name=name), name


def _trimesh_factors(tmat):
    color = getattr(tmat, "baseColorFactor", None)
    if color is None:
        return None
    rgb = np.asarray(color, dtype=np.float64)[:3]
    if rgb.max() <= 1.0 and np.asarray(color).dtype.kind == "f":
        rgb = rgb * 255.0
    metal = getattr(tmat, "metallicFactor", None)
    rough = getattr(tmat, "roughnessFactor", None)
    return (rgb, float(np.clip(1.0 if metal is None else metal, 0.0, 1.0)),
            float(np.clip(1.0 if rough is None else rough, 0.0, 1.0)))


def _material_name(entry, materials: dict) -> str:
    """Register a (name, Material) in the scene's table under a unique name."""
    name, mat, _ = entry
    for existing, m in materials.items():
        if m == mat.replace(name=existing):
            return existing  # the same material used by several primitives: one entry
    unique, n = name, 1
    while unique in materials:
        n += 1
        unique = f"{name}_{n}"
    materials[unique] = mat.replace(name=unique)
    return unique


# --------------------------------------------------------------------------- geometry

def _world_mesh(geom, transform: np.ndarray, *, material: str, source: str) -> Mesh:
    v = np.asarray(geom.vertices, dtype=np.float64)
    f = np.asarray(geom.faces, dtype=np.int64)
    n = np.asarray(geom.vertex_normals, dtype=np.float64)
    lin = transform[:3, :3]
    v = v @ lin.T + transform[:3, 3]
    n = normalize_rows(n @ np.linalg.inv(lin))  # rows: n' = (L^-T n)^T = n^T L^-1
    if np.linalg.det(lin) < 0.0:
        f = f[:, [0, 2, 1]]  # a mirroring transform turns the winding inside out
    return Mesh(vertices=v, faces=f, normals=n, material=material, source=source, transform=None)


def _quat_matrix(q) -> np.ndarray:
    x, y, z, w = (float(c) for c in q)  # glTF stores XYZW
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _local_matrix(node: dict) -> np.ndarray:
    if "matrix" in node:
        return np.asarray(node["matrix"], dtype=np.float64).reshape(4, 4).T  # column-major
    m = np.eye(4)
    m[:3, :3] = _quat_matrix(node.get("rotation", [0, 0, 0, 1])) @ np.diag(
        np.asarray(node.get("scale", [1, 1, 1]), dtype=np.float64))
    m[:3, 3] = node.get("translation", [0, 0, 0])
    return m  # T * R * S, as the spec composes them


def _node_world_matrices(header: dict) -> dict:
    """World matrix of every node reachable from the default scene's roots."""
    nodes = header.get("nodes", [])
    scenes = header.get("scenes", [])
    if scenes:
        roots = scenes[header.get("scene", 0)].get("nodes", [])
    else:
        roots = range(len(nodes))
    out = {}
    stack = [(int(r), np.eye(4)) for r in roots]
    while stack:
        i, parent = stack.pop()
        if i in out or not 0 <= i < len(nodes):
            continue  # a cycle or a bad index: glTF forbids both, skip rather than loop
        world = parent @ _local_matrix(nodes[i])
        out[i] = world
        stack.extend((int(c), world) for c in nodes[i].get("children", []))
    return out


def _camera_from_json(cam: dict, world: np.ndarray, center, radius):
    pos = world[:3, 3]
    fwd = world[:3, :3] @ np.array([0.0, 0.0, -1.0])
    up = world[:3, :3] @ np.array([0.0, 1.0, 0.0])
    fwd = fwd / np.linalg.norm(fwd)
    depth = float(np.dot(np.asarray(center) - pos, fwd))
    depth = depth if depth > 1e-6 * radius else radius  # model behind the camera: any point ahead
    focal = pos + depth * fwd
    common = {"position": tuple(pos.tolist()), "focal_point": tuple(focal.tolist()),
              "view_up": tuple(normalize_rows(up[None])[0].tolist())}
    if cam.get("type") == "orthographic":
        o = cam["orthographic"]
        ymag, xmag = float(o["ymag"]), float(o["xmag"])
        return (Camera(**common, parallel_projection=True, parallel_scale=abs(ymag)),
                abs(xmag / ymag) if ymag else None)
    p = cam["perspective"]
    view_angle = math.degrees(float(p["yfov"]))
    if not 0.0 < view_angle < 180.0:
        raise ValueError("yfov out of range")
    aspect = p.get("aspectRatio")
    return Camera(**common, view_angle=view_angle), (float(aspect) if aspect else None)


def _lights_from_json(header: dict, worlds: dict) -> list:
    defs = header.get("extensions", {}).get("KHR_lights_punctual", {}).get("lights", [])
    lights = []
    for i, node in enumerate(header.get("nodes", [])):
        ref = node.get("extensions", {}).get("KHR_lights_punctual", {}).get("light")
        if ref is None or i not in worlds or not 0 <= int(ref) < len(defs):
            continue
        d = defs[int(ref)]
        world = worlds[i]
        pos = tuple(world[:3, 3].tolist())
        direction = tuple((world[:3, :3] @ np.array([0.0, 0.0, -1.0])).tolist())
        color = tuple(float(max(c, 0.0)) for c in d.get("color", [1.0, 1.0, 1.0])[:3])
        intensity = float(max(d.get("intensity", 1.0), 0.0))
        radius = float(d["range"]) if d.get("range", 0) > 0 else None
        kind = d.get("type")
        if kind == "point":
            lights.append(PointLight(position=pos, color=color, intensity=intensity,
                                     radius=radius))
        elif kind == "directional":
            lights.append(DirectionalLight(direction=direction, color=color, intensity=intensity))
        elif kind == "spot":
            outer = float(d.get("spot", {}).get("outerConeAngle", math.pi / 4.0))
            lights.append(SpotLight(position=pos, direction=direction, color=color,
                                    intensity=intensity, radius=radius, exponent=1.0,
                                    cone_angle=min(max(math.degrees(outer), 1e-3), 89.999)))
    return lights
