"""Primary visibility: a scene and its camera into a :class:`~pbrviz.render.gbuffer.GBuffer`.

Two backends with the same inputs and the same result type (docs/design/architecture.md):

* ``"opencl"`` -- ``kernels/raycast.cl`` in float32, one work-item per pixel,
  compiled for the primitive kinds the scene has (``-DHAS_SPHERES`` ...);
* ``"numpy"`` -- the float64 reference: spheres and planes vectorised over
  pixels, meshes through the same BVH (:mod:`pbrviz.render.bvh`) with a
  vectorised breadth-first traversal of (ray, node) pairs, pruned by the
  nearest hit so far. That is fast enough for the reference at modest
  resolution even for large meshes (~0.2 s for an 82k-triangle mesh at
  160x120 on 2 CPU cores); it does not depend on trimesh's ray module (which
  wants rtree / embree).

Conventions (as the kernel's): rays through pixel centres exactly as
:meth:`Camera.rays` (row 0 at the top); the nearest hit with t > 0 wins;
``depth`` is that t (distance along the unit ray, ``inf`` for background);
surfaces are two-sided as in VTK: when the geometric normal faces away from
the camera (``dot(ng, d) > 0``) both it and the shading normal are flipped;
mesh shading normals are the vertex normals interpolated barycentrically and
renormalised. Background pixels have ``material_id`` -1, ``mask`` False and
zero position and normal. Finite planes are ``size`` x ``size`` squares centred
on ``point`` with edges along :func:`plane_axes` (the VTK backend's square).

Every mesh of a scene goes into one BVH; it is built once per distinct mesh
content (cached by a hash of the arrays), not per frame.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from ..constants import LEN2_MIN
from ..scene.types import Mesh, Plane, Sphere
from .bvh import BVH, build_bvh, intersect_bvh
from .gbuffer import GBuffer
from .raycast_np import face_camera, interpolate_normal, intersect_plane, intersect_sphere

__all__ = ["gbuffer", "plane_axes", "SceneGeometry", "MeshGeometry", "scene_geometry"]

BACKENDS = ("opencl", "numpy")


def plane_axes(normal) -> tuple[np.ndarray, np.ndarray]:
    """In-plane unit axes (u, v) of a finite plane's square, v = cross(normal, u).

    u = normalize(cross(n, e)) with e the world axis least aligned with n (the
    first such axis on ties), as the VTK backend builds the square, so both
    draw the same one. For n = +z the edges run along y and -x.
    """
    n = np.asarray(normal, np.float64).reshape(3)
    n = n / np.linalg.norm(n)
    e = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(n, e)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


@dataclass
class MeshGeometry:
    """Every mesh triangle of a scene in BVH order (float64) and the BVH itself."""

    tris: np.ndarray          # (F, 3, 3) vertex positions
    tri_normals: np.ndarray   # (F, 3, 3) unit vertex normals
    tri_material: np.ndarray  # (F,) int32
    bvh: BVH
    key: str                  # content hash: device buffers are cached under it
    device_cache: dict = field(default_factory=dict, repr=False)


@dataclass
class SceneGeometry:
    """A scene's primitives as flat float64 tables (what both backends consume)."""

    spheres: np.ndarray       # (S, 4) centre, radius
    sphere_material: np.ndarray
    planes: np.ndarray        # (P, 3, 4) (point, half_size), (unit normal, 0), (axis_u, 0)
    plane_material: np.ndarray
    mesh: MeshGeometry | None

    @property
    def features(self) -> dict[str, int]:
        return dict(HAS_SPHERES=int(len(self.spheres) > 0), HAS_PLANES=int(len(self.planes) > 0),
                    HAS_MESH=int(self.mesh is not None))


_MESH_CACHE: OrderedDict = OrderedDict()
_MESH_CACHE_SIZE = 4


def _finite(x, what: str, shape=None):
    a = np.asarray(x, dtype=np.float64)
    if shape is not None:
        try:
            a = a.reshape(shape)
        except ValueError:
            raise ValueError(f"{what} must have shape {shape}, got {np.shape(x)}") from None
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be finite, got {x!r}")
    return a


def _material_id(obj, i: int, names: list[str]) -> int:
    try:
        return names.index(obj.material)
    except ValueError:
        raise ValueError(f"objects[{i}] ({type(obj).__name__}): material {obj.material!r} is not in "
                         f"scene.materials (known: {', '.join(names) or 'none'})") from None


def _mesh_arrays(obj: Mesh, i: int):
    what = f"objects[{i}] (Mesh{' from ' + obj.source if obj.source else ''})"
    v = np.asarray(obj.vertices, np.float64)
    f = np.asarray(obj.faces)
    n = np.asarray(obj.normals, np.float64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"{what}: vertices must be (V, 3), got shape {v.shape}")
    if f.size and (f.ndim != 2 or f.shape[1] != 3 or not np.issubdtype(f.dtype, np.integer)):
        raise ValueError(f"{what}: faces must be (F, 3) integers, got shape {f.shape} dtype {f.dtype}")
    if n.shape != v.shape:
        raise ValueError(f"{what}: normals must match vertices {v.shape}, got {n.shape}")
    f = f.reshape(-1, 3).astype(np.int64)
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError(f"{what}: face indices must be in [0, {len(v) - 1}], got [{f.min()}, {f.max()}]")
    if not (np.all(np.isfinite(v)) and np.all(np.isfinite(n))):
        raise ValueError(f"{what}: vertices and normals must be finite")
    return v, f, n


def _mesh_geometry(meshes: list[tuple[np.ndarray, np.ndarray, np.ndarray, int]]) -> MeshGeometry | None:
    meshes = [m for m in meshes if len(m[1])]
    if not meshes:
        return None
    h = hashlib.blake2b(digest_size=16)
    for v, f, n, mat in meshes:
        for a in (v, f, n):
            h.update(str(a.shape).encode())
            h.update(np.ascontiguousarray(a).data)
        h.update(str(mat).encode())
    key = h.hexdigest()
    got = _MESH_CACHE.get(key)
    if got is not None:
        _MESH_CACHE.move_to_end(key)
        return got
    verts, faces, norms, mats, base = [], [], [], [], 0
    for v, f, n, mat in meshes:
        verts.append(v)
        norms.append(n)
        faces.append(f + base)
        mats.append(np.full(len(f), mat, np.int32))
        base += len(v)
    v, f, n = np.concatenate(verts), np.concatenate(faces), np.concatenate(norms)
    bvh = build_bvh(v, f)
    fo = f[bvh.order]
    geo = MeshGeometry(tris=v[fo], tri_normals=n[fo], tri_material=np.concatenate(mats)[bvh.order],
                       bvh=bvh, key=key)
    _MESH_CACHE[key] = geo
    while len(_MESH_CACHE) > _MESH_CACHE_SIZE:
        _MESH_CACHE.popitem(last=False)
    return geo


def scene_geometry(scene) -> SceneGeometry:
    """Validate the scene's objects and pack them into flat tables.

    Raises
    ------
    ValueError
        Naming the object (``objects[i] (Sphere)``) for an unknown material,
        a non-positive radius or size, a zero normal or malformed mesh arrays.
    """
    names = scene.material_names()
    spheres, s_mat, planes, p_mat, meshes = [], [], [], [], []
    for i, obj in enumerate(scene.objects):
        what = f"objects[{i}] ({type(obj).__name__})"
        if isinstance(obj, Sphere):
            c = _finite(obj.center, f"{what} center", (3,))
            r = float(obj.radius)
            if not (np.isfinite(r) and r > 0):
                raise ValueError(f"{what}: radius must be a finite number > 0, got {obj.radius!r}")
            spheres.append([*c, r])
            s_mat.append(_material_id(obj, i, names))
        elif isinstance(obj, Plane):
            pt = _finite(obj.point, f"{what} point", (3,))
            nrm = _finite(obj.normal, f"{what} normal", (3,))
            ln = np.linalg.norm(nrm)
            if not ln > 0:
                raise ValueError(f"{what}: normal must be non-zero, got {obj.normal!r}")
            nrm = nrm / ln
            if obj.size is None:
                half = -1.0
            else:
                size = float(obj.size)
                if not (np.isfinite(size) and size > 0):
                    raise ValueError(f"{what}: size must be a finite number > 0 or None (infinite), "
                                     f"got {obj.size!r}")
                half = 0.5 * size
            u, _ = plane_axes(nrm)
            planes.append([[*pt, half], [*nrm, 0.0], [*u, 0.0]])
            p_mat.append(_material_id(obj, i, names))
        elif isinstance(obj, Mesh):
            v, f, n = _mesh_arrays(obj, i)
            meshes.append((v, f, n, _material_id(obj, i, names)))
        else:
            raise ValueError(f"{what}: not a Sphere, Plane or Mesh")
    return SceneGeometry(spheres=np.array(spheres, np.float64).reshape(-1, 4),
                         sphere_material=np.array(s_mat, np.int32),
                         planes=np.array(planes, np.float64).reshape(-1, 3, 4),
                         plane_material=np.array(p_mat, np.int32),
                         mesh=_mesh_geometry(meshes))


def _gbuffer_numpy(geo: SceneGeometry, camera, width: int, height: int) -> GBuffer:
    org, dirs = camera.rays(width, height)
    ro, rd = org.reshape(-1, 3), dirs.reshape(-1, 3)
    n = len(ro)
    t_best = np.full(n, np.inf)
    kind = np.zeros(n, np.int8)                  # 1 sphere, 2 plane, 3 triangle
    index = np.full(n, -1, np.int64)
    for k, s in enumerate(geo.spheres):
        t = intersect_sphere(ro, rd, s[:3], s[3])
        closer = t < t_best
        t_best[closer], kind[closer], index[closer] = t[closer], 1, k
    for k, p in enumerate(geo.planes):
        t = intersect_plane(ro, rd, p[0, :3], p[1, :3], p[2, :3], p[0, 3])
        closer = t < t_best
        t_best[closer], kind[closer], index[closer] = t[closer], 2, k
    hu = hv = None
    if geo.mesh is not None:
        t, tri, hu, hv = intersect_bvh(geo.mesh.bvh, geo.mesh.tris, ro, rd, t_best)
        closer = tri >= 0
        t_best[closer], kind[closer], index[closer] = t[closer], 3, tri[closer]

    pos = np.zeros((n, 3))
    nrm = np.zeros((n, 3))
    ng = np.zeros((n, 3))
    mat = np.full(n, -1, np.int32)
    hit = kind != 0
    pos[hit] = ro[hit] + t_best[hit, None] * rd[hit]
    m = kind == 1
    if m.any():
        d = pos[m] - geo.spheres[index[m], :3]
        ng[m] = d / np.linalg.norm(d, axis=1, keepdims=True)
        nrm[m] = ng[m]
        mat[m] = geo.sphere_material[index[m]]
    m = kind == 2
    if m.any():
        ng[m] = geo.planes[index[m], 1, :3]
        nrm[m] = ng[m]
        mat[m] = geo.plane_material[index[m]]
    m = kind == 3
    if m.any():
        k = index[m]
        tv, tn = geo.mesh.tris[k], geo.mesh.tri_normals[k]
        c = np.cross(tv[:, 1] - tv[:, 0], tv[:, 2] - tv[:, 0])
        l2 = np.sum(c * c, axis=1, keepdims=True)
        sn = interpolate_normal(tn[:, 0], tn[:, 1], tn[:, 2], hu[m], hv[m])
        with np.errstate(invalid="ignore", divide="ignore"):
            g = np.where(l2 > LEN2_MIN, c / np.sqrt(np.where(l2 > 0, l2, 1.0)), sn)
        zero = np.sum(sn * sn, axis=1) == 0.0
        sn[zero] = g[zero]
        ng[m], nrm[m] = g, sn
        mat[m] = geo.mesh.tri_material[k]
    nrm = face_camera(nrm, ng, rd)
    shape = (height, width)
    return GBuffer(position=pos.reshape(*shape, 3), normal=nrm.reshape(*shape, 3),
                   material_id=mat.reshape(shape), mask=hit.reshape(shape),
                   depth=t_best.reshape(shape),
                   camera_position=np.asarray(camera.position, np.float64).reshape(3).copy())


def gbuffer(scene, *, backend: str = "opencl", width: int | None = None,
            height: int | None = None) -> GBuffer:
    """Ray-cast the scene's visible surfaces through every pixel centre.

    Parameters
    ----------
    scene : pbrviz.scene.Scene
        Camera and objects (:class:`Sphere`, :class:`Plane`, :class:`Mesh`);
        each object's ``material`` must name an entry of ``scene.materials``
        (its id is the index in :meth:`Scene.material_names`).
    backend : {"opencl", "numpy"}, default "opencl"
        ``"opencl"``: float32 kernel (``kernels/raycast.cl``); ``"numpy"``: the
        float64 reference.
    width, height : int, optional
        Image size in pixels; default ``scene.width`` / ``scene.height``.

    Returns
    -------
    GBuffer
        float32 arrays for ``"opencl"``, float64 for ``"numpy"``; see the module
        docstring for the conventions.

    Raises
    ------
    ValueError
        For an unknown backend, a bad size, or an object that cannot be drawn
        (the message names the object, e.g. an unknown material and the known ones).

    Examples
    --------
    >>> from pbrviz.scene.types import Scene, Sphere
    >>> g = gbuffer(Scene(objects=[Sphere()], width=8, height=6), backend="numpy")
    >>> g.mask.shape, bool(g.mask[3, 4]), int(g.material_id[0, 0])
    ((6, 8), True, -1)
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    w = int(scene.width if width is None else width)
    h = int(scene.height if height is None else height)
    if w < 1 or h < 1:
        raise ValueError(f"width and height must be >= 1, got {w} x {h}")
    with np.errstate(invalid="ignore", divide="ignore"):
        fwd, right, up = scene.camera.basis()
    if not (np.all(np.isfinite(fwd)) and np.all(np.isfinite(right))):
        raise ValueError("scene.camera: position and focal_point must differ and view_up must not "
                         "be parallel to the view direction")
    geo = scene_geometry(scene)
    if backend == "numpy":
        return _gbuffer_numpy(geo, scene.camera, w, h)
    from ..cl.frame import gbuffer_wide_cl
    from ..cl.program import inline_builtins
    from ..cl.raycast import raycast_cl

    # W pixels a work-item where the fused kernel's bit-identity holds (PoCL CPU), else one
    out = (gbuffer_wide_cl(geo, scene.camera, w, h, basis=(fwd, right, up)) if inline_builtins()
           else raycast_cl(geo, scene.camera, w, h))
    mat = out["material"]
    return GBuffer(position=out["position"], normal=out["normal"], material_id=mat, mask=mat >= 0,
                   depth=out["depth"],
                   camera_position=np.asarray(scene.camera.position, np.float64).reshape(3).copy())
