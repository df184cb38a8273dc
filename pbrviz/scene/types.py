"""Scene description: camera, lights, objects, display settings (plain dataclasses).

Units and conventions: world space is right-handed; a point light of
intensity I and colour c gives irradiance I c cos(theta) / d^2 at distance d;
directional lights give I c cos(theta); colours are linear RGB except
``background``, which is given as displayed (display-encoded, in [0, 1]).
The camera follows VTK's (position, focal point, view up, vertical view angle
in degrees, optional parallel projection with ``parallel_scale`` = half the
view height in world units), so a scene renders the same in VTK.

Validation: these dataclasses are plain and mutable, so they are checked when
used, not when made: :func:`pbrviz.render` passes a Scene built in Python
through :func:`pbrviz.scene._check.validate_scene` once per render, which
applies the very checks (and messages) of a TOML file, including the float32
range of every value (docs/reports/stability.md, "The float32 range of scene values"). A
:class:`~pbrviz.Material` is frozen and checks itself when made.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..ibl.envmap import Environment
from ..models import Material

__all__ = ["Camera", "PointLight", "DirectionalLight", "SpotLight", "Sphere", "Plane", "Mesh",
           "Display", "Scene", "Environment", "LIGHT_STRIDE", "LIGHT_POINT", "LIGHT_DIRECTIONAL", "LIGHT_SPOT"]


def _vec3(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64).reshape(3)


@dataclass
class Camera:
    """A VTK-compatible pinhole (or parallel) camera.

    Examples
    --------
    >>> cam = Camera(position=(0, 0, 10), focal_point=(0, 0, 0), view_up=(0, 1, 0))
    >>> o, d = cam.rays(4, 2)
    >>> d.shape
    (2, 4, 3)
    """

    position: tuple = (0.0, 0.0, 10.0)
    focal_point: tuple = (0.0, 0.0, 0.0)
    view_up: tuple = (0.0, 1.0, 0.0)
    view_angle: float = 30.0
    parallel_projection: bool = False
    parallel_scale: float = 1.0

    def basis(self):
        """(forward, right, up) unit vectors, as VTK orthogonalises view up."""
        pos, fp = _vec3(self.position), _vec3(self.focal_point)
        fwd = fp - pos
        fwd = fwd / np.linalg.norm(fwd)
        right = np.cross(fwd, _vec3(self.view_up))
        right = right / np.linalg.norm(right)
        up = np.cross(right, fwd)
        return fwd, right, up

    def rays(self, width: int, height: int):
        """Ray origins and unit directions through pixel centres, (H, W, 3) float64.

        Row 0 is the top of the image (as ``Plotter.screenshot`` returns it).
        """
        fwd, right, up = self.basis()
        j = (np.arange(width) + 0.5) / width * 2.0 - 1.0   # left .. right
        i = 1.0 - (np.arange(height) + 0.5) / height * 2.0  # top .. bottom
        x, y = np.meshgrid(j, i)
        aspect = width / height
        pos = _vec3(self.position)
        if self.parallel_projection:
            s = self.parallel_scale
            org = pos + (x * s * aspect)[..., None] * right + (y * s)[..., None] * up
            d = np.broadcast_to(fwd, org.shape).copy()
            return org, d
        t = np.tan(np.radians(self.view_angle) / 2.0)
        d = fwd + (x * t * aspect)[..., None] * right + (y * t)[..., None] * up
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        return np.broadcast_to(pos, d.shape).copy(), d


# flat light table layout (kernels/shade.cl LIGHT_*): 16 floats per light
LIGHT_STRIDE = 16
LIGHT_POINT, LIGHT_DIRECTIONAL, LIGHT_SPOT = 0, 1, 2


@dataclass
class PointLight:
    """Inverse-square point light: irradiance I c cos(theta) / d^2.

    ``radius`` (optional) windows the light smoothly to 0 at that distance,
    (1 - (d/radius)^4)^2 (Karis 2013), so far pixels can skip it.

    Examples
    --------
    >>> from pbrviz.scene import scene_from_dict
    >>> light = PointLight(position=(0.0, 0.0, 5.0), intensity=100.0)
    >>> scene_from_dict({"lights": [{"type": "point", "position": [0, 0, 5],
    ...                              "intensity": 100}]}).lights[0] == light
    True
    """

    position: tuple = (0.0, 0.0, 10.0)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    radius: float | None = None


@dataclass
class DirectionalLight:
    """A light at infinity travelling along ``direction``: irradiance I c cos(theta).

    Examples
    --------
    >>> import pbrviz
    >>> sun = DirectionalLight(direction=(0.0, 0.0, -1.0), intensity=3.0)   # straight down
    >>> scene = Scene(width=16, height=16, lights=[sun], objects=[Sphere(radius=1.0)],
    ...               ambient=(0.0, 0.0, 0.0))
    >>> bool(pbrviz.render(scene, backend="numpy").mask.any())
    True
    """

    direction: tuple = (0.0, 0.0, -1.0)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0


@dataclass
class SpotLight:
    """A point light limited to a cone around ``direction`` (half angle ``cone_angle``
    in degrees), scaled by cos(angle to the axis)^exponent inside it, as VTK does.

    Examples
    --------
    >>> from pbrviz.scene import scene_from_dict
    >>> spot = scene_from_dict({"lights": [{"type": "spot", "position": [0, 0, 5],
    ...                                     "focal_point": [0, 0, 0], "cone_angle": 20}]}).lights[0]
    >>> spot.direction, spot.cone_angle          # a focal point gives the direction
    ((0.0, 0.0, -5.0), 20.0)
    """

    position: tuple = (0.0, 0.0, 10.0)
    direction: tuple = (0.0, 0.0, -1.0)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    cone_angle: float = 30.0
    exponent: float = 1.0
    radius: float | None = None


@dataclass
class Sphere:
    """An analytic sphere (ray cast exactly; VTK gets a fine tessellation of it).

    Examples
    --------
    >>> Sphere(center=(0.0, 0.0, 1.0), radius=0.5, material="gold").radius
    0.5
    """

    center: tuple = (0.0, 0.0, 0.0)
    radius: float = 1.0
    material: str = "default"


@dataclass
class Plane:
    """A plane through ``point`` with ``normal``; a ``size`` x ``size`` square when size is
    given (VTK needs finite geometry), else infinite.

    Examples
    --------
    >>> from pbrviz.scene import scene_from_dict
    >>> scene_from_dict({"objects": [{"type": "plane", "size": 10}]}).objects[0]
    Plane(point=(0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0), size=10.0, material='default')
    """

    point: tuple = (0.0, 0.0, 0.0)
    normal: tuple = (0.0, 0.0, 1.0)
    size: float | None = None
    material: str = "default"


@dataclass
class Mesh:
    """A triangle mesh with smooth per-vertex normals (unit length).

    ``source`` is the file it came from (for messages and round trips); when
    ``transform`` is not None the arrays are that file as loaded, then scaled
    and translated by ``transform`` (``{"scale": s or [sx, sy, sz],
    "translate": [x, y, z]}``, keys optional), so a scene file can refer to the
    file again instead of copying the arrays. ``transform=None`` means the
    arrays stand on their own (built in code, or taken from a glTF node).

    Examples
    --------
    >>> import numpy as np, pbrviz
    >>> tri = Mesh(vertices=np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]]),
    ...            faces=np.array([[0, 1, 2]]), normals=np.tile([0.0, 0.0, 1.0], (3, 1)))
    >>> scene = Scene(width=8, height=8, objects=[tri], lights=[DirectionalLight()])
    >>> int(pbrviz.render(scene, backend="numpy").mask.sum()) > 0
    True
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    material: str = "default"
    source: str | None = None  # file it came from, for messages and round-trips
    transform: dict | None = None  # scale/translate applied to `source` as loaded


@dataclass
class Display:
    """How linear radiance becomes displayed bytes.

    tonemap: "none" | "reinhard" (the seed's c / (1 + c)) | "aces" (Narkowicz 2015 filmic fit);
    encoding: "srgb" (IEC 61966-2-1 curve) | "gamma" (pure c^(1/gamma), the seed and VTK);
    exposure multiplies radiance before tone mapping.

    Examples
    --------
    >>> from pbrviz.scene import scene_from_dict
    >>> scene_from_dict({"display": {"tonemap": "aces", "encoding": "srgb"}}).display
    Display(tonemap='aces', encoding='srgb', gamma=2.2, exposure=1.0)
    """

    tonemap: str = "none"
    encoding: str = "gamma"
    gamma: float = 2.2
    exposure: float = 1.0


@dataclass
class Scene:
    """Everything a render needs. Objects name their material in ``materials``.

    Examples
    --------
    >>> import pbrviz
    >>> scene = Scene(width=16, height=16, objects=[Sphere(radius=1.0, material="gold")],
    ...               materials={"gold": pbrviz.scene.material_preset("gold")},
    ...               lights=[PointLight(position=(0.0, 0.0, 10.0), intensity=100.0)])
    >>> res = pbrviz.render(scene, backend="numpy")
    >>> res.image.shape, int(res.mask.sum()) > 0
    ((16, 16, 3), True)
    """

    camera: Camera = field(default_factory=Camera)
    width: int = 512
    height: int = 512
    lights: list = field(default_factory=list)
    objects: list = field(default_factory=list)
    materials: dict = field(default_factory=lambda: {"default": Material()})
    ambient: tuple = (0.03, 0.03, 0.03)
    display: Display = field(default_factory=Display)
    background: tuple = (0.0, 0.0, 0.0)
    shadows: bool = False
    model: str = "learnopengl"
    name: str = "scene"
    environment: Environment | None = None  # image-based lighting (pbrviz.ibl.envmap)

    def material_names(self) -> list[str]:
        """Material names in table order (material id = index)."""
        return list(self.materials)
