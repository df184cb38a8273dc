"""The render and its read-back: :func:`render_vtk_frame` (image + the visible surface VTK shaded) and :func:`render_vtk`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
import numpy as np
from ...scene.types import Scene

from .model import VTKUnsupported, vtk_version
from .translate import _apply_camera, _headless_default, _polydata, _vtk_light
from .expressible import quantize_colors, vtk_expressible
from ..._pyvista import pyvista, vtk_to_numpy
from ..._pyvista import vtk as vtk_module
from ...constants import RENDER_BYTES_PER_PIXEL, SPHERE_RESOLUTION_RANGE
from ...memory import check_memory
from ...models import model as get_model
from ...scene.errors import argument
from ...validate import boolean, integer
from ..api import parse_size, scene_argument
from ..gbuffer import GBuffer
from ..result import RenderResult
from .environment import apply_environment, remove_environment
from .textures import apply_textures, vertex_tangents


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
    tangent_vc : (H, W, 3) float64 or None — the interpolated view-coordinate point tangents
        (VTK's ``tangentVCVSOutput``, not normalised) where an object's material has
        anisotropy, 0 on other objects, NaN off the surface; None when no material has it
    """

    image: np.ndarray
    position_vc: np.ndarray | None
    normal_vc: np.ndarray | None
    actor: np.ndarray | None
    triangle: np.ndarray | None
    view_matrix: np.ndarray
    vtk_version: str
    timings: dict = field(default_factory=dict)
    tangent_vc: np.ndarray | None = None

def render_vtk_frame(scene: Scene, width: int, height: int, *, surface: bool = True,
                     sphere_resolution: int = 96, mipmap: bool = False,
                     anisotropy: float | None = None) -> VTKFrame:
    """Render an expressible, colour-quantised scene with VTK; read the surface back if asked.

    The scene must already be VTK-expressible (:func:`vtk_expressible`) and
    quantised (:func:`quantize_colors`); :func:`render_vtk` is the checked entry point.
    A textured material gets its textures, uvs and tangents (:mod:`.textures`);
    ``mipmap`` lets VTK mip-map and filter them trilinearly (else level 0, bilinear),
    ``anisotropy`` sets their MaximumAnisotropicFiltering (None: VTK's default).

    The surface is read with a ``vtkValuePass`` in floating-point mode over
    the same actors, camera and window: one pass per component of the
    view-coordinate positions and normals (point arrays, so the rasteriser
    interpolates them exactly as it interpolates VTK's ``vertexVC`` and
    ``normalVC``) and one of the triangle index (a cell array).
    """
    _headless_default()
    pv, vtk = pyvista(), vtk_module()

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
            if mat.is_textured or mat.is_emissive:
                apply_textures(prop, poly, ob, pts, scene, mat, mipmap=mipmap, anisotropy=anisotropy)
            tan = _apply_layers(prop, poly, ob, pts, mat)
            ren.AddActor(actor)
            objs.append((poly, pts, tris, nrm, actor, tan))
        for lt in scene.lights:
            ren.AddLight(_vtk_light(lt))
        env = getattr(scene, "environment", None)
        if env is not None:  # VTK's image-based lighting (vtk_backend/environment.py)
            apply_environment(pl, env)
        if scene.shadows:  # VTK's shadow maps (vtkShadowMapPass, as PyVista sets it up)
            ren.enable_shadows()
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
        aniso = any(o[5] is not None for o in objs)   # VTK's tangentVC too, where it has one
        all_tan = (np.concatenate([o[5] if o[5] is not None else np.zeros_like(o[1]) for o in objs])
                   if aniso else None)
        merged = pv.PolyData.from_regular_faces(all_pts, all_tri)
        vc_all = all_pts @ R.T + Mv[:3, 3]
        nvc_all = all_nrm @ R.T            # the normal matrix of a rotation is itself
        tvc_all = None if all_tan is None else all_tan @ R.T   # VTK: normalMatrix * tangentMC
        for c in range(3):
            merged.point_data[f"_pbrviz_p{c}"] = vc_all[:, c]
            merged.point_data[f"_pbrviz_n{c}"] = nvc_all[:, c]
            if tvc_all is not None:
                merged.point_data[f"_pbrviz_t{c}"] = tvc_all[:, c]
        merged.cell_data["_pbrviz_tri"] = np.arange(len(all_tri), dtype=np.float64)
        for *_, pbr_actor, _tan in objs:
            ren.RemoveActor(pbr_actor)
        if env is not None:
            remove_environment(pl)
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
                for a in ("pnt" if aniso else "pn") for c in range(3)]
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
    if aniso:
        T = np.stack([reads[f"_pbrviz_t{c}"] for c in range(3)], axis=-1)
        T[~cov] = np.nan
        frame.tangent_vc = T
    frame.actor, frame.triangle = actor.astype(np.int32), local.astype(np.int64)
    frame.timings["vtk_surface"] = t2 - t1
    return frame


def _apply_layers(prop, poly, ob, pts, mat):
    """Hand VTK a material's clear coat and anisotropy (vtkProperty's coat and anisotropy
    settings; the object's point tangents for anisotropy, as the texture cross-check hands
    them for normal maps). Returns those tangents (world coordinates), or None."""
    if mat.clearcoat > 0.0:
        prop.SetCoatStrength(float(mat.clearcoat))
        prop.SetCoatRoughness(float(mat.clearcoat_roughness))
        prop.SetCoatIOR(float(mat.clearcoat_ior))
        prop.SetCoatColor(*map(float, mat.clearcoat_color))
    if mat.anisotropy == 0.0:
        return None
    tan = vertex_tangents(ob, pts)
    poly.point_data["Tangents"] = np.ascontiguousarray(tan, np.float32)
    poly.GetPointData().SetActiveTangents("Tangents")
    prop.SetAnisotropy(float(mat.anisotropy))
    prop.SetAnisotropyRotation(float(mat.anisotropy_rotation))
    return np.asarray(poly.point_data["Tangents"], np.float64)   # as VTK reads them (float32)


def render_vtk(scene, *, size=None, model=None, strict: bool = True, surface: bool = True,
               sphere_resolution: int = 96, shadow_maps: bool = False):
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
    shadow_maps : bool, default False
        A scene with ``shadows`` gets VTK's shadow-map pass (``vtkShadowMapPass``:
        spot and directional lights cast shadows, point lights do not; a map per
        light, so edges carry its resolution and depth bias). False: VTK draws no
        shadows and lists them as not matched.

    Returns
    -------
    RenderResult
        ``image`` is VTK's framebuffer; ``linear`` is that image decoded with
        gamma 2.2 (8-bit, so it saturates at 1); ``metadata`` holds
        ``vtk_version``, ``not_matched`` and ``quantized``.

    Raises
    ------
    ValueError
        Bad input, in one line: the arguments (size, model, strict, surface,
        sphere_resolution) first, then the scene (a :class:`~pbrviz.scene.SceneError`;
        a Scene built in Python gets the checks a scene file gets).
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
    # the arguments first, then the scene (a Scene built in Python gets a scene file's checks)
    override = parse_size(size)
    if model is not None:
        get_model(model)
    strict = argument(strict, boolean, name="strict", caller="render_vtk")
    surface = argument(surface, boolean, name="surface", caller="render_vtk")
    shadow_maps = argument(shadow_maps, boolean, name="shadow_maps", caller="render_vtk")
    lo, hi = SPHERE_RESOLUTION_RANGE
    sphere_resolution = argument(sphere_resolution, integer(lo=lo, hi=hi), name="sphere_resolution",
                                 caller="render_vtk")
    scene = scene_argument(scene, caller="render_vtk")
    s2, changes = vtk_expressible(scene, model, shadow_maps=shadow_maps)
    if strict and changes:
        raise VTKUnsupported("VTK cannot express: " + "; ".join(changes)
                             + " (use strict=False to render the nearest VTK scene)")
    s2, quantized = quantize_colors(s2)
    w, h = override or (scene.width, scene.height)
    check_memory(w * h * RENDER_BYTES_PER_PIXEL["vtk"], f"render_vtk {w}x{h}", hint="; use a smaller size")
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


def render_gltf_importer(path, width: int, height: int, *, inverse_square: bool = True) -> np.ndarray:
    """A .gltf / .glb rendered by VTK's own glTF importer (``vtkGLTFImporter``): (H, W, 3) uint8.

    The importer's camera (the file's first) and its KHR_lights_punctual lights are used,
    with two corrections where VTK 9.x's importer and glTF disagree, when ``inverse_square``:
    a point or spot light gets attenuation (0, 0, 1), the 1/d^2 glTF defines (the importer
    leaves VTK's default constant attenuation, no fall-off), and its position at the node's
    origin (the importer puts it at (0, 0, 1) in the node's frame). The clipping range is
    reset (the importer's from a file without ``zfar`` clips everything behind 0.01).
    A plain vtkRenderWindow (the importer adds its actors to the window's first renderer).
    """
    _headless_default()
    vtk = vtk_module()
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(int(width), int(height))
    win.SetMultiSamples(0)
    ren = vtk.vtkRenderer()
    win.AddRenderer(ren)
    ren.SetAutomaticLightCreation(False)
    ren.SetUseFXAA(False)
    ren.SetBackground(0.0, 0.0, 0.0)
    imp = vtk.vtkGLTFImporter()
    imp.SetFileName(str(path))
    imp.SetRenderWindow(win)
    imp.SetCamera(0)
    imp.Update()
    if inverse_square:
        lights = ren.GetLights()
        lights.InitTraversal()
        for _ in range(lights.GetNumberOfItems()):
            lt = lights.GetNextItem()
            if lt.GetPositional():
                lt.SetAttenuationValues(0.0, 0.0, 1.0)
                lt.SetPosition(0.0, 0.0, 0.0)
                lt.SetFocalPoint(0.0, 0.0, -1.0)
    ren.ResetCameraClippingRange()
    win.Render()
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.ReadFrontBufferOff()
    grab.Update()
    out = vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars()).reshape(int(height), int(width), -1)
    img = np.ascontiguousarray(out[::-1, :, :3])   # VTK's rows bottom first
    win.Finalize()
    return img
