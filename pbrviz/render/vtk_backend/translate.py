"""A pbrviz Scene translated into VTK objects: geometry as PolyData, lights, camera, the headless window default.
"""

from __future__ import annotations

import numpy as np
from ...scene.types import Camera, DirectionalLight, Mesh, Plane, PointLight, Sphere, SpotLight

from .model import VTKUnsupported
from ..._pyvista import pyvista


# ---------------------------------------------------------------------------- geometry

def _plane_axes(normal):
    """(u, v) spanning a plane: u = normalize(cross(normal, e)) with e the world axis
    least aligned with the normal, v = cross(normal, u)."""
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    e = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = np.cross(n, e)
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _polydata(ob, sphere_resolution: int):
    """A triangulated pv.PolyData with point normals for one scene object."""
    pv = pyvista()

    if isinstance(ob, Sphere):
        poly = pv.Sphere(radius=float(ob.radius), center=tuple(float(x) for x in ob.center),
                         theta_resolution=int(sphere_resolution),
                         phi_resolution=int(sphere_resolution))
        nrm = np.asarray(poly.point_data["Normals"], dtype=np.float64)
        pts, tris = np.asarray(poly.points, dtype=np.float64), poly.regular_faces
    elif isinstance(ob, Plane):
        if not ob.size:
            raise VTKUnsupported("infinite plane: VTK needs finite geometry (give the plane a size)")
        n = np.asarray(ob.normal, dtype=np.float64)
        n = n / np.linalg.norm(n)
        u, v = _plane_axes(n)
        h = 0.5 * float(ob.size)
        c = np.asarray(ob.point, dtype=np.float64)
        pts = np.array([c - h * u - h * v, c + h * u - h * v, c + h * u + h * v, c - h * u + h * v])
        tris = np.array([[0, 1, 2], [0, 2, 3]])  # counter-clockwise seen from the normal side
        nrm = np.tile(n, (4, 1))
    elif isinstance(ob, Mesh):
        pts = np.asarray(ob.vertices, dtype=np.float64).reshape(-1, 3)
        tris = np.asarray(ob.faces, dtype=np.int64)
        if tris.ndim != 2 or tris.shape[1] != 3:
            raise ValueError(f"mesh {ob.source or ''}: faces must be (F, 3) triangles, "
                             f"got shape {tris.shape}")
        nrm = np.asarray(ob.normals, dtype=np.float64).reshape(-1, 3)
    else:
        raise TypeError(f"{type(ob).__name__} is not a pbrviz scene object")
    poly = pv.PolyData.from_regular_faces(pts, np.asarray(tris, dtype=np.int64))
    poly.point_data["Normals"] = nrm
    poly.point_data.active_normals_name = "Normals"
    return poly, pts, np.asarray(tris, dtype=np.int64), nrm

def _vtk_light(lt):
    pv = pyvista()

    color = tuple(float(c) for c in np.broadcast_to(np.asarray(lt.color, float), (3,)))
    if isinstance(lt, DirectionalLight):
        d = np.asarray(lt.direction, dtype=np.float64)
        light = pv.Light(position=tuple((-d).tolist()), focal_point=(0.0, 0.0, 0.0),
                         light_type="scene light", positional=False)
    elif isinstance(lt, SpotLight):
        p = np.asarray(lt.position, dtype=np.float64)
        d = np.asarray(lt.direction, dtype=np.float64)
        light = pv.Light(position=tuple(p.tolist()), focal_point=tuple((p + d).tolist()),
                         light_type="scene light", positional=True,
                         cone_angle=float(lt.cone_angle), exponent=float(lt.exponent),
                         attenuation_values=(0.0, 0.0, 1.0))
    elif isinstance(lt, PointLight):
        p = np.asarray(lt.position, dtype=np.float64)
        light = pv.Light(position=tuple(p.tolist()), focal_point=tuple((p - (0, 0, 1)).tolist()),
                         light_type="scene light", positional=True, cone_angle=180.0,
                         attenuation_values=(0.0, 0.0, 1.0))
    else:
        raise TypeError(f"{type(lt).__name__} is not a pbrviz light")
    light.SetDiffuseColor(color)   # already quantised by quantize_colors (PyVista's 8 bits)
    light.SetSpecularColor(color)
    light.SetIntensity(float(lt.intensity))
    return light


def _headless_default():
    """Without an X display, make VTK open an EGL window directly (no X warning)."""
    import os
    import sys

    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


def _apply_camera(vcam, cam: Camera):
    vcam.SetPosition(*map(float, cam.position))
    vcam.SetFocalPoint(*map(float, cam.focal_point))
    vcam.SetViewUp(*map(float, cam.view_up))
    vcam.SetViewAngle(float(cam.view_angle))
    vcam.SetParallelProjection(bool(cam.parallel_projection))
    vcam.SetParallelScale(float(cam.parallel_scale))
    vcam.OrthogonalizeViewUp()
