"""The ``vtk`` backend: a pbrviz Scene rendered by VTK's own PBR mode, offscreen.

This module (with :mod:`pbrviz.lobes` and ``apps/``) is the only place that
imports PyVista / VTK, and it does so inside functions, so importing pbrviz
stays cheap.

What VTK renders (see ``reference/vtk-pbr-model.md``; the GLSL VTK 9.7.2 runs
is quoted in :data:`VTK_GLSL`): the ``vtk`` BRDF model, per fragment in float32
in view coordinates, summed over the lights, no ambient, no shadows, no tone
mapping, ``pow(Lo, 1/2.2)`` and an 8-bit framebuffer.

How a Scene is translated
-------------------------
* camera: position, focal point, view up, vertical view angle, parallel
  projection and parallel scale are VTK's own camera parameters; the window is
  exactly ``size`` pixels, anti-aliasing off, ``Plotter(lighting="none")``.
* lights: ``PointLight`` -> positional scene light, cone angle 180 (>= 90 means
  "no cone" to VTK), attenuation (0, 0, 1) = 1/d²; ``SpotLight`` -> positional,
  cone angle and exponent, attenuation (0, 0, 1); ``DirectionalLight`` ->
  non-positional scene light from ``-direction`` toward the origin. VTK's
  radiance is DiffuseColor x Intensity x attenuation (no pi), the same as
  pbrviz's ``color * intensity / d²``, so colour and intensity pass as they are.
* materials: interpolation PBR, metallic, roughness, BaseIOR = ``ior``,
  EdgeTint = ``edge_tint`` (doubles), base colour through PyVista's colour
  parsing.
* geometry: spheres as ``pv.Sphere`` (``sphere_resolution`` x
  ``sphere_resolution`` with VTK's analytic normals), finite planes as a
  two-triangle ``pv.Plane`` with the plane normal, meshes as their triangles
  with their own vertex normals as the active point normals (nothing is
  recomputed, winding is kept). Each object is one actor with a plain
  ``vtkPolyDataMapper``.

8-bit colour quantisation
-------------------------
PyVista parses every colour into 8 bits per channel (``pv.Color``): a
base colour of 0.5 reaches VTK as 128/255 = 0.50196, and a light colour
likewise. :func:`quantize_colors` applies exactly that rounding to a Scene;
:func:`render_vtk` and :func:`pbrviz.crosscheck.crosscheck` use the quantised
scene on the pbrviz side too, so both shade the same numbers. The notes go to
``metadata["quantized"]``. Edge tint is passed as doubles (PyVista has no
parameter for it), so it is not quantised.

What VTK cannot express
-----------------------
:func:`vtk_unsupported` lists the features of a scene that VTK's PBR mode has
no equivalent for: a nonzero ambient term, tone mapping other than ``none``,
sRGB encoding or a gamma other than 2.2, exposure other than 1, shadows,
radius-windowed lights, spot cones of 90° or more (VTK then drops the cone and
the exponent), infinite planes, a scene without lights (VTK would light it
with its own headlight), and models other than ``vtk``. ``render_vtk(strict=True)``
raises :class:`VTKUnsupported` naming them; with ``strict=False`` it renders
:func:`vtk_expressible`'s variant of the scene instead and lists every change
in ``result.metadata["not_matched"]``. Nothing is dropped silently.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..models import BRDFModel, model as get_model
from ..scene.types import (Camera, DirectionalLight, Display, Mesh, Plane, PointLight, Scene,
                           Sphere, SpotLight)

__all__ = ["VTKUnsupported", "render_vtk", "vtk_unsupported", "vtk_expressible",
           "quantize_colors", "vtk_version", "vtk_bytes_model", "VTK_GLSL", "VTKFrame",
           "render_vtk_frame", "is_vtk_model"]

#: GLSL VTK 9.7.2 runs for the PBR terms, read from the shader program
#: (``ren_win.GetShaderCache().GetLastShaderBound().GetFragmentShader().GetSource()``)
#: after a render on Mesa llvmpipe. pbrviz's ``vtk`` model computes the same
#: terms; the variant ``vtk-bytes`` (:func:`vtk_bytes_model`) also follows VTK's
#: float32 operation order for D (kernels/ndf.cl ``D_ggx_vtk``), which matters
#: near the highlight peak of smooth surfaces. V_vtk's order
#: (``l sqrt(v^2 (1 - r^2) + r^2)`` vs VTK's ``l sqrt(r^2 + v (v - r^2 v))``),
#: Schlick's ``pow5`` vs ``pow(x, 5.0)`` and the point light's ``1/d^2`` vs
#: ``1/(len len)`` were left as they are: switching each to VTK's form changed
#: no pixel on the test scenes at 400x300 (and writing the normalisations as
#: ``v * rsqrt(v.v)`` matched slightly fewer pixels). What still differs (one
#: level, on 0-0.05 % of pixels) are rounding ties at the 8-bit step: llvmpipe
#: presumably evaluates GLSL pow() as exp2(y log2 x) with its own approximations.
VTK_GLSL = """\
const float PI = 3.14159265359;
const float recPI = 0.31830988618;
float D_GGX(float NdH, float roughness)
{
  float a = roughness * roughness;
  float a2 = a * a;
  float d = (NdH * a2 - NdH) * NdH + 1.0;
  float denom = max(PI * d * d, 1e-8);
  return a2 / denom;
}
float V_SmithCorrelated(float NdV, float NdL, float roughness)
{
  float a2 = roughness * roughness;
  float ggxV = NdL * sqrt(a2 + NdV * (NdV - a2 * NdV));
  float ggxL = NdV * sqrt(a2 + NdL * (NdL - a2 * NdL));
  return 0.5 / (ggxV + ggxL);
}
vec3 F_Schlick(vec3 F0, vec3 F90, float HdL)
{
  return F0 + (F90 - F0) * pow(1.0 - HdL, 5.0);
}
  ...
  vec3 N = normalVCVSOutput;            // normalize(interpolated), negated if !gl_FrontFacing
  vec3 V = normalize(-vertexVC.xyz);    // view coordinates: the camera is the origin
  float NdV = clamp(dot(N, V), 1e-5, 1.0);
  vec3 F0 = mix(vec3(baseF0Uniform), albedo, metallic);
  float f90 = clamp(dot(F0, vec3(50.0 * 0.33)), 0.0, 1.0);
  vec3 F90 = mix(vec3(f90), edgeTintUniform, metallic);
  // per light (positional):
    L = lightPositionVC0 - vertexVC.xyz;  distanceVC = length(L);  L = normalize(L);
    attenuation = 1.0 / (lightAttenuation0.x + lightAttenuation0.y * distanceVC
                         + lightAttenuation0.z * distanceVC * distanceVC);
    if (lightConeAngle0 < 90.0) { coneDot = dot(-L, lightDirectionVC0);
      attenuation *= coneDot >= cos(radians(lightConeAngle0)) ? pow(coneDot, lightExponent0) : 0.0; }
  // per light (directional): L = -lightDirectionVC0; attenuation = 1.0;
  H = normalize(V + L);
  NdL = clamp(dot(N, L), 1e-5, 1.0);  NdH = clamp(dot(N, H), 1e-5, 1.0);  HdL = clamp(dot(H, L), 1e-5, 1.0);
  radiance = lightColor0 * attenuation;
  specular = (D_GGX(NdH, r) * V_SmithCorrelated(NdV, NdL, r)) * F_Schlick(F0, F90, HdL);
  diffuse = (1.0 - metallic) * (1.0 - F) * (albedo * recPI);
  Lo += radiance * (diffuse + specular) * NdL;
  ...
  color = Lo;  color = mix(color, color * ao, aoStrengthUniform);  // ao = 1
  fragOutput0.rgb = pow(color, vec3(1.0/2.2));
"""


class VTKUnsupported(ValueError):
    """The scene uses a feature VTK's PBR mode cannot express (named in the message)."""


def vtk_version() -> str:
    """``vtk.vtkVersion.GetVTKVersion()`` of the VTK in use."""
    from vtkmodules.vtkCommonCore import vtkVersion

    return vtkVersion.GetVTKVersion()


def vtk_bytes_model() -> BRDFModel:
    """The ``vtk`` model with VTK's own float32 operation order for D: ``vtk-bytes``.

    ``model("vtk")`` uses the cancellation-free GGX D; VTK evaluates the
    textbook form ``(NdH a2 - NdH) NdH + 1``, which in float32 loses digits
    near the highlight peak of smooth surfaces. ``D="ggx-vtk"`` (kernels/ndf.cl
    ``D_ggx_vtk``) reproduces VTK's roundings there, which is what a
    byte-for-byte comparison needs (measured: one pixel 79 levels off with the
    cancellation-free D on the 7x7 spheres grid at 400x300, none with this).
    """
    return get_model("vtk").replace(D="ggx-vtk", name="vtk-bytes",
                                    description="VTK's PBR mode with VTK's own float32 operation "
                                                "order for D (textbook GGX, max(pi d², 1e-8)).")


_PHYSICS = ("kind", "D", "G", "F", "diffuse", "horizon", "denominator", "alpha_g", "f90",
            "min_roughness")


def is_vtk_model(m) -> bool:
    """True for the ``vtk`` preset and its byte-exact variant ``vtk-bytes`` (any name)."""
    m = get_model(m)
    ref = get_model("vtk")
    return all(getattr(m, k) == getattr(ref, k) for k in _PHYSICS if k != "D") and \
        m.D in ("ggx", "ggx-vtk", "ggx-textbook")  # equal in exact arithmetic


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


def vtk_expressible(scene: Scene, model=None) -> tuple[Scene, list[str]]:
    """The variant of ``scene`` VTK can render, and what was changed to get it.

    Nonzero ambient -> 0; tone mapping -> none; sRGB or other gamma -> pure
    gamma 2.2; exposure -> 1; shadows -> off; light radius windows -> none;
    spot cones >= 90° -> 89.9°; infinite planes -> a large finite square;
    no lights -> one zero-intensity light; a non-VTK model -> ``vtk``.

    Returns
    -------
    scene2 : Scene
        A copy (the input is not modified); ``scene2.model`` is ``"vtk"``.
    changes : list of str
        One line per change, empty when the scene was VTK-expressible already.
    """
    return _expressible(scene, model)


def _fmt(v):
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    return "(" + ", ".join(f"{x:g}" for x in a) + ")" if a.size > 1 else f"{float(a[0]):g}"


def _expressible(scene: Scene, model=None) -> tuple[Scene, list[str]]:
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
    if scene.shadows:
        changes.append("shadows: VTK's PBR mode casts no shadows here (compared without)")
    lights = []
    for i, lt in enumerate(scene.lights):
        lt = dataclasses.replace(lt)
        if getattr(lt, "radius", None):
            changes.append(f"lights[{i}].radius {lt.radius:g}: VTK has no windowed lights "
                           f"(compared with plain 1/d²)")
            lt.radius = None
        if isinstance(lt, SpotLight) and lt.cone_angle >= 90.0:
            changes.append(f"lights[{i}].cone_angle {lt.cone_angle:g}: VTK ignores cones of 90° "
                           f"or more (compared with 89.9°)")
            lt.cone_angle = 89.9
        lights.append(lt)
    if not lights:
        changes.append("no lights: VTK would add its own headlight (compared with one light of "
                       "intensity 0)")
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
    s2 = dataclasses.replace(scene, lights=lights, objects=objects, ambient=(0.0, 0.0, 0.0),
                             display=Display(tonemap="none", encoding="gamma", gamma=2.2,
                                             exposure=1.0),
                             shadows=False, model="vtk", materials=dict(scene.materials))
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
    import pyvista as pv

    a = np.clip(np.broadcast_to(np.asarray(c, dtype=np.float64), (3,)), 0.0, 1.0)
    return tuple(float(v) for v in pv.Color(tuple(a.tolist())).float_rgb)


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
    import pyvista as pv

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


# ---------------------------------------------------------------------------- rendering

@dataclass
class VTKFrame:
    """One VTK render and, optionally, the visible surface VTK shaded, in view coordinates.

    Attributes
    ----------
    image : (H, W, 3) uint8, VTK's framebuffer as ``Plotter.screenshot()`` returns it (row 0 top)
    position_vc, normal_vc : (H, W, 3) float64 — the interpolated view-coordinate position
        and unit normal (negated on back faces, as VTK's shader does); NaN off the surface
    actor : (H, W) int — object index (``scene.objects``) per pixel, -1 for background
    triangle : (H, W) int — triangle index within that object, -1 for background
    view_matrix : (4, 4) float64 — world -> view coordinates (VTK's model-view matrix)
    vtk_version, timings
    """

    image: np.ndarray
    position_vc: np.ndarray | None
    normal_vc: np.ndarray | None
    actor: np.ndarray | None
    triangle: np.ndarray | None
    view_matrix: np.ndarray
    vtk_version: str
    timings: dict = field(default_factory=dict)


def _vtk_light(lt):
    import pyvista as pv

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


def render_vtk_frame(scene: Scene, width: int, height: int, *, surface: bool = True,
                     sphere_resolution: int = 96) -> VTKFrame:
    """Render an expressible, colour-quantised scene with VTK; read the surface back if asked.

    The scene must already be VTK-expressible (:func:`vtk_expressible`) and
    quantised (:func:`quantize_colors`); :func:`render_vtk` is the checked entry point.

    The surface is read with a ``vtkValuePass`` in floating-point mode over
    the same actors, camera and window: one pass per component of the
    view-coordinate positions and normals (point arrays, so the rasteriser
    interpolates them exactly as it interpolates VTK's ``vertexVC`` and
    ``normalVC``) and one of the triangle index (a cell array).
    """
    _headless_default()
    import pyvista as pv
    import vtk
    from vtkmodules.util.numpy_support import vtk_to_numpy

    t0 = time.perf_counter()
    pl = pv.Plotter(off_screen=True, lighting="none", window_size=(int(width), int(height)))
    try:
        pl.disable_anti_aliasing()
        ren = pl.renderer
        ren.SetAutomaticLightCreation(False)
        ren.SetUseFXAA(False)
        bg = np.broadcast_to(np.asarray(scene.background, dtype=np.float64), (3,))
        ren.SetBackground(*map(float, bg))
        ren.SetBackgroundAlpha(1.0)
        ren.GradientBackgroundOff()
        names = scene.material_names()
        objs = []
        for i, ob in enumerate(scene.objects):
            poly, pts, tris, nrm = _polydata(ob, sphere_resolution)
            if ob.material not in scene.materials:
                raise ValueError(f"objects[{i}] uses material {ob.material!r}, which the scene "
                                 f"does not define (it has: {', '.join(names)})")
            mat = scene.materials[ob.material]
            mapper = vtk.vtkPolyDataMapper()
            mapper.SetInputData(poly)
            mapper.ScalarVisibilityOff()
            mapper.SetVBOShiftScaleMethod(mapper.DISABLE_SHIFT_SCALE)  # same vertices as the value pass
            actor = vtk.vtkActor()
            actor.SetMapper(mapper)
            prop = actor.GetProperty()
            prop.SetInterpolationToPBR()
            prop.SetColor(*map(float, mat.base_color))  # quantised already (8-bit, as PyVista)
            prop.SetDiffuse(1.0)
            prop.SetOpacity(1.0)
            prop.SetMetallic(float(mat.metallic))
            prop.SetRoughness(float(mat.roughness))
            prop.SetBaseIOR(float(mat.ior))
            prop.SetEdgeTint(*map(float, mat.edge_tint))
            ren.AddActor(actor)
            objs.append((poly, pts, tris, nrm, actor))
        for lt in scene.lights:
            ren.AddLight(_vtk_light(lt))
        vcam = ren.GetActiveCamera()
        _apply_camera(vcam, scene.camera)
        pl.camera_set = True
        ren.ResetCameraClippingRange()
        img = np.ascontiguousarray(pl.screenshot(return_img=True)[..., :3])
        t1 = time.perf_counter()
        M = vcam.GetModelViewTransformMatrix()
        Mv = np.array([[M.GetElement(i, j) for j in range(4)] for i in range(4)])
        frame = VTKFrame(img, None, None, None, None, Mv, vtk_version(),
                         {"vtk_render": t1 - t0})
        H, W = int(height), int(width)
        if not objs:
            surface = False
            nan = np.full((H, W, 3), np.nan)
            frame.position_vc, frame.normal_vc = nan, nan.copy()
            frame.actor = np.full((H, W), -1, np.int32)
            frame.triangle = np.full((H, W), -1, np.int64)
        if not surface:
            return frame
        R = Mv[:3, :3]
        n_tri = np.cumsum([0] + [len(o[2]) for o in objs])
        if n_tri[-1] >= 2 ** 24:
            raise ValueError(f"{n_tri[-1]} triangles: too many to index exactly in a float32 "
                             f"value pass (at most 2^24); lower sphere_resolution")
        # One merged actor for the value passes: vtkValuePass reuses the first actor's
        # value buffer for every actor (VTK 9.7.2), so per-actor arrays come out wrong.
        # The merged mesh has the very same vertices and triangles, so it rasterises
        # to the same fragments (shift-scale is off on every mapper).
        n_pts = np.cumsum([0] + [len(o[1]) for o in objs])
        all_pts = np.concatenate([o[1] for o in objs]) if objs else np.zeros((0, 3))
        all_nrm = np.concatenate([o[3] for o in objs]) if objs else np.zeros((0, 3))
        all_tri = (np.concatenate([o[2] + n_pts[k] for k, o in enumerate(objs)])
                   if objs else np.zeros((0, 3), np.int64))
        merged = pv.PolyData.from_regular_faces(all_pts, all_tri)
        vc_all = all_pts @ R.T + Mv[:3, 3]
        nvc_all = all_nrm @ R.T            # the normal matrix of a rotation is itself
        for c in range(3):
            merged.point_data[f"_pbrviz_p{c}"] = vc_all[:, c]
            merged.point_data[f"_pbrviz_n{c}"] = nvc_all[:, c]
        merged.cell_data["_pbrviz_tri"] = np.arange(len(all_tri), dtype=np.float64)
        for *_, pbr_actor in objs:
            ren.RemoveActor(pbr_actor)
        mmap = vtk.vtkPolyDataMapper()
        mmap.SetInputData(merged)
        mmap.SetVBOShiftScaleMethod(mmap.DISABLE_SHIFT_SCALE)
        mmap.ScalarVisibilityOn()
        mact = vtk.vtkActor()
        mact.SetMapper(mmap)
        ren.AddActor(mact)
        vp = vtk.vtkValuePass()
        passes = vtk.vtkRenderPassCollection()
        passes.AddItem(vp)
        seq = vtk.vtkSequencePass()
        seq.SetPasses(passes)
        cpass = vtk.vtkCameraPass()
        cpass.SetDelegatePass(seq)
        ren.SetPass(cpass)
        reads = {}
        jobs = [(f"_pbrviz_{a}{c}", vtk.VTK_SCALAR_MODE_USE_POINT_FIELD_DATA)
                for a in "pn" for c in range(3)]
        jobs.append(("_pbrviz_tri", vtk.VTK_SCALAR_MODE_USE_CELL_FIELD_DATA))
        for name, mode in jobs:
            vp.SetInputArrayToProcess(mode, name)
            vp.SetInputComponentToProcess(0)
            pl.ren_win.Render()
            a = vtk_to_numpy(vp.GetFloatImageDataArray(ren)).reshape(H, W)
            reads[name] = np.asarray(a[::-1], dtype=np.float64)  # bottom-first -> top-first
        ren.SetPass(None)
        t2 = time.perf_counter()
    finally:
        pl.close()

    tri = reads["_pbrviz_tri"]
    cov = np.isfinite(tri)
    gtri = np.where(cov, tri, -1).astype(np.int64)
    actor = np.where(cov, np.searchsorted(n_tri, gtri, side="right") - 1, -1)
    local = np.where(cov, gtri - n_tri[np.clip(actor, 0, len(objs))], -1)
    P = np.stack([reads[f"_pbrviz_p{c}"] for c in range(3)], axis=-1)
    N = np.stack([reads[f"_pbrviz_n{c}"] for c in range(3)], axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        N = N / np.linalg.norm(N, axis=-1, keepdims=True)
    # gl_FrontFacing: counter-clockwise in window coordinates, i.e. the triangle's
    # right-handed normal points toward the camera (origin of view coordinates)
    front = np.ones(cov.shape, dtype=bool)
    if cov.any():
        t = all_tri[gtri[cov]]
        fn = np.cross(vc_all[t[:, 1]] - vc_all[t[:, 0]], vc_all[t[:, 2]] - vc_all[t[:, 0]])
        parallel = bool(scene.camera.parallel_projection)
        front[cov] = fn[:, 2] > 0.0 if parallel else np.sum(fn * vc_all[t[:, 0]], axis=-1) < 0.0
    N = np.where(front[..., None], N, -N)
    P[~cov] = np.nan
    N[~cov] = np.nan
    frame.position_vc, frame.normal_vc = P, N
    frame.actor, frame.triangle = actor.astype(np.int32), local.astype(np.int64)
    frame.timings["vtk_surface"] = t2 - t1
    return frame


def render_vtk(scene, *, size=None, model=None, strict: bool = True, surface: bool = True,
               sphere_resolution: int = 96):
    """Render a Scene with VTK's own PBR mode (PyVista, offscreen) into a RenderResult.

    Parameters
    ----------
    scene : Scene or str
        A Scene, a built-in name or a scene file (:func:`pbrviz.scene.load_scene`).
    size : (w, h), "WxH" or int, optional
        Overrides the scene's image size; the VTK window has exactly this size.
    model : str or BRDFModel, optional
        Must be ``vtk`` (or its variant ``vtk-bytes``): VTK renders only its
        own model. Defaults to the scene's model.
    strict : bool, default True
        Raise :class:`VTKUnsupported` for any feature VTK cannot express; with
        False, render :func:`vtk_expressible`'s variant and list the changes
        in ``metadata["not_matched"]``.
    surface : bool, default True
        Also read VTK's visible surface back (value passes) into
        ``result.gbuffer`` (world coordinates); False leaves it None.
    sphere_resolution : int, default 96
        Theta and phi resolution of the ``pv.Sphere`` standing for each sphere.

    Returns
    -------
    RenderResult
        ``image`` is VTK's framebuffer; ``linear`` is that image decoded with
        gamma 2.2 (8-bit, so it saturates at 1); ``metadata`` holds
        ``vtk_version``, ``not_matched`` and ``quantized``.

    Raises
    ------
    VTKUnsupported
        In strict mode, naming every feature VTK cannot express.

    Examples
    --------
    >>> from pbrviz.scene import Scene, Sphere, PointLight, Camera
    >>> s = Scene(camera=Camera(position=(0, 0, 6)), lights=[PointLight((5, 5, 5), intensity=50)],
    ...           objects=[Sphere()], ambient=0, model="vtk")
    >>> res = render_vtk(s, size=(64, 48))                # doctest: +SKIP
    >>> res.image.shape                                   # doctest: +SKIP
    (48, 64, 3)
    """
    from .api import RenderResult, parse_size
    from .gbuffer import GBuffer

    if not isinstance(scene, Scene):
        from ..scene import load_scene

        scene = load_scene(scene)
    s2, changes = vtk_expressible(scene, model)
    if strict and changes:
        raise VTKUnsupported("VTK cannot express: " + "; ".join(changes)
                             + " (use strict=False to render the nearest VTK scene)")
    s2, quantized = quantize_colors(s2)
    w, h = parse_size(size) or (scene.width, scene.height)
    t0 = time.perf_counter()
    fr = render_vtk_frame(s2, w, h, surface=surface, sphere_resolution=sphere_resolution)
    t1 = time.perf_counter()
    gb = None
    if surface:
        mask = fr.actor >= 0
        Rinv = fr.view_matrix[:3, :3].T
        cam = -Rinv @ fr.view_matrix[:3, 3]
        P = np.where(mask[..., None], (np.nan_to_num(fr.position_vc) - fr.view_matrix[:3, 3]) @ Rinv.T, 0.0)
        N = np.where(mask[..., None], np.nan_to_num(fr.normal_vc) @ Rinv.T, 0.0)
        names = s2.material_names()
        mat_of_obj = np.array([names.index(o.material) for o in s2.objects] + [-1], dtype=np.int32)
        mid = np.where(mask, mat_of_obj[fr.actor], -1).astype(np.int32)
        depth = np.where(mask, np.linalg.norm(P - cam, axis=-1), np.inf)
        gb = GBuffer(P, N, mid, mask, depth, cam)
        mask_out = mask
    else:
        mask_out = np.any(fr.image != _bg8(s2.background), axis=-1)
    lin = ((fr.image.astype(np.float64) / 255.0) ** 2.2).astype(np.float32)
    lin[~mask_out] = 0.0
    meta = {"vtk_version": fr.vtk_version, "not_matched": list(changes),
            "quantized": list(quantized)}
    return RenderResult(lin, fr.image, mask_out,
                        {"vtk": t1 - t0, **fr.timings, "total": t1 - t0},
                        gb, "vtk", "vtk", scene.name, meta)


def _bg8(bg):
    return np.rint(np.clip(np.broadcast_to(np.asarray(bg, float), (3,)), 0, 1) * 255).astype(np.uint8)
