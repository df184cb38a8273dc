"""What each explorer pane shows, computed by the library and nothing else.

=========  ==================================================================
``lobe``   the selected term as a 3D polar plot (:func:`pbrviz.lobes.lobe`)
``pbr``    the sphere scene (:meth:`.ExplorerState.scene`) shaded by pbrviz
           (:meth:`pbrviz.render.Renderer.shade_gbuffer`: the ray-cast G-buffer,
           direct light, the environment pass, the composite) with the selected model,
           the chosen environment through the split sum (for VTK's models through
           ``ibl="vtk"``, VTK's IBL reproduced)
``phong``  the same scene and G-buffer shaded with the seed's ``phong`` model,
           its exponent matched to the roughness
           (:func:`pbrviz.models.phong_shininess`), for contrast
``vtk``    the same scene rendered by VTK's own PBR mode through the library's
           translation (:func:`pbrviz.render.vtk_backend.render_vtk`; an environment
           through VTK's own IBL), and its mean difference from the ``pbr`` pane
           in 8-bit levels
=========  ==================================================================

Each pane is a function of the controller's state returning a small result
(an image or a mesh plus its caption lines); the views only display them.
The G-buffer is computed once per pane size (the camera never moves).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["PaneCache", "ImagePane", "LobePane", "compute", "pane_difference",
           "VTK_SPHERE_RESOLUTION"]

#: Tessellation of the VTK pane's sphere (``pv.Sphere`` theta and phi resolution):
#: fine enough that VTK's interpolated normals match the analytic sphere to
#: well under one 8-bit level over the interior at 512².
VTK_SPHERE_RESOLUTION = 256


@dataclass
class ImagePane:
    """A sphere pane: its pixels (row 0 at the top) and caption lines."""

    image: np.ndarray
    title: str
    info: str
    timings: dict = field(default_factory=dict)
    result: object = None       # the RenderResult (pbrviz, Phong): what the pixel probe reads


@dataclass
class LobePane:
    """The lobe pane: the mesh (:func:`pbrviz.lobes.lobe`), its largest value, caption lines."""

    mesh: object
    top: float
    title: str
    wi: np.ndarray
    timings: dict = field(default_factory=dict)
    tangent: np.ndarray | None = None   # the turned tangent of an anisotropic lobe, else None
    wo: np.ndarray | None = None  # the probed pixel's view direction (None: no pixel probed)
    probe: object = None          # the probed pixel (pbrviz.render.probe.PixelProbe) or None


_GBUFFERS: dict = {}   # (pane size, scene file) -> G-buffer: the camera and geometry never change
_GBUFFERS32: dict = {}  # the same -> the G-buffer as the OpenCL shading kernels read it
#: G-buffers kept per process: a web page resized again and again renders a few sizes in
#: turn (~15 MB each at 512²), the oldest is dropped
GBUFFERS_KEPT = 4


def _keep(cache: dict, key, value):
    while len(cache) >= GBUFFERS_KEPT:
        cache.pop(next(iter(cache)))
    cache[key] = value
    return value


class PaneCache:
    """What does not change with the controls: the sphere's G-buffer and interior mask."""

    def __init__(self, size: int, key=None):
        self.size = int(size)
        self.key = (self.size, key)   # key: the scene file (None: the sphere)
        self._mask = None

    def gbuffer(self, scene):
        """The G-buffer of the sphere scene at the pane size (the library's float64 ray caster).

        Computed once per size and process (read-only afterwards): the sphere
        panes' camera and geometry are fixed, only materials and light change.
        """
        gb = _GBUFFERS.get(self.key)
        if gb is None:
            from pbrviz.render.visibility import gbuffer

            # a scene file's meshes: the OpenCL ray caster (the float64 one takes seconds)
            gb = _keep(_GBUFFERS, self.key, gbuffer(scene, backend="numpy" if self.key[1] is None
                                                    else "opencl", width=self.size, height=self.size))
        return gb

    def shading_gbuffer(self, scene, backend: str = "opencl"):
        """The G-buffer handed to :func:`pbrviz.render.shading.shade`.

        For OpenCL, :meth:`gbuffer` with its positions and normals rounded to
        float32 once (the kernels read float32: ``shade_wide_cl`` would round
        the same float64 arrays to the same values on every call, ~2.4 ms per
        512² pane); the shaded pixels are the same bytes. For the numpy
        backend (float64 shading), :meth:`gbuffer` itself.
        """
        gb = self.gbuffer(scene)
        if backend != "opencl":
            return gb
        g32 = _GBUFFERS32.get(self.key)
        if g32 is None:
            import dataclasses

            def rounded(a, dtype):
                a = np.ascontiguousarray(a, dtype=dtype)
                a.flags.writeable = False
                return a

            g32 = _keep(_GBUFFERS32, self.key, dataclasses.replace(
                gb, position=rounded(gb.position, np.float32), normal=rounded(gb.normal, np.float32),
                material_id=rounded(gb.material_id, np.int32)))
        return g32

    def interior(self, scene) -> np.ndarray:
        """Sphere pixels whose four neighbours are sphere pixels too (no silhouette).

        At the silhouette VTK's tessellated sphere and pbrviz's analytic one
        cover slightly different pixels; the comparison leaves them out.
        """
        if self._mask is None:
            m = np.asarray(self.gbuffer(scene).mask, bool)
            inner = m.copy()
            inner[1:, :] &= m[:-1, :]
            inner[:-1, :] &= m[1:, :]
            inner[:, 1:] &= m[:, :-1]
            inner[:, :-1] &= m[:, 1:]
            self._mask = inner
        return self._mask


def _lobe(ctl) -> LobePane:
    from pbrviz.lobes import lobe

    s = ctl.state
    t0 = time.perf_counter()
    probed = ctl.probe_now()
    if probed is not None:
        return _probed_lobe(ctl, probed, t0)
    base = ctl.material()
    mat = s.lobe_material(base)
    wi = s.wi()
    mesh = lobe(s.brdf_model(), mat, s.term, wi, resolution=ctl.lobe_resolution,
                scale="log" if s.log_scale else "linear", cosine=s.cosine, backend=ctl.backend)
    t1 = time.perf_counter()
    top = float(mesh.field_data["max_value"][0])
    cos = " × cos" if s.cosine else ""
    lg = "log10(1 + x), " if s.log_scale else ""
    layers = "".join(f" {k}" for k in mat.layers) + "".join(f" ({k} n/a for {s.model})"
                                                             for k in s.ignored_layers(base))
    title = (f"{s.term}{cos} · {s.model} · {s.material}  θi={s.theta:.0f}° φi={s.phi:.0f}°\n"
             f"r={mat.roughness:.2f} m={mat.metallic:.2f}{layers}   ({lg}max {top:.4g}, scaled to fit)")
    tangent = np.asarray(mesh.field_data["tangent"]) if "anisotropy" in mat.layers else None
    return LobePane(mesh, top, title, wi, {"lobe_eval": t1 - t0}, tangent)


def _probed_lobe(ctl, p, t0) -> LobePane:
    """The lobe of a probed pixel of the pbrviz pane: its material, model and shading
    frame, ``wi`` its light's (the view's, by reciprocity, where no light reaches it)."""
    from pbrviz.lobes import lobe
    from pbrviz.render.probe import lobe_arguments

    s = ctl.state
    lit = bool(p.lights) and p.lights[0].wi[2] > 0.0
    m, mat, wi = lobe_arguments(p, 0 if lit else None)
    mesh = lobe(m, mat, s.term, wi, resolution=ctl.lobe_resolution,
                scale="log" if s.log_scale else "linear", cosine=s.cosine, backend=ctl.backend)
    t1 = time.perf_counter()
    top = float(mesh.field_data["max_value"][0])
    cos = " × cos" if s.cosine else ""
    whose = "light 0" if lit else "the view (no light reaches it)"
    title = (f"{s.term}{cos} at pixel ({p.x}, {p.y}) · {m.name} · {p.material_name}\n"
             f"wi: {whose}; r={mat.roughness:.2f} m={mat.metallic:.2f}   (max {top:.4g})")
    return LobePane(mesh, top, title, np.asarray(wi, float), {"lobe_eval": t1 - t0},
                    wo=np.asarray(p.wo, float), probe=p)


def _shaded(ctl, name) -> ImagePane:
    from pbrviz import model as get_model
    from pbrviz.ibl import Lighting
    from pbrviz.render.api import shared_renderer

    s = ctl.state
    scene = ctl.scene()
    m = s.brdf_model() if name == "pbr" else get_model("phong")
    lighting, env_note = None, []     # None: the direct light only (the Phong pane, no environment)
    if name == "pbr" and scene.environment is not None:
        if m.kind == "microfacet":   # precomputed maps and tables are cached on disk
            # VTK's models: VTK's own IBL reproduced (the pane then compares like with like);
            # the others the default, the split sum
            lighting = Lighting(mode="vtk" if s.model in ("vtk", "vtk-bytes") else None)
            lighting = lighting.resolve(environment=True, model=m)
            env_note = [f"{s.environment} environment: "
                        + ("VTK's IBL" if lighting.mode == "vtk" else "split sum")]
        else:   # the reference is the only IBL of Phong models: far too slow for a slider
            env_note = [f"{s.environment} environment n/a for {s.model} (split sum: microfacet only)"]
    t0 = time.perf_counter()
    # the renderer's own G-buffer recipe (direct light, environment pass, composite) on the
    # pane's G-buffer, rounded to float32 once for the OpenCL kernels
    res = shared_renderer().shade_gbuffer(ctl.cache.shading_gbuffer(scene, ctl.backend), scene, model=m,
                                          lighting=lighting, backend=ctl.backend)
    rgb8 = res.image
    dt = time.perf_counter() - t0
    if name == "pbr":
        opts = [f"{k}={getattr(m, k)}" for k in s.options if k not in s.ignored_options()
                and getattr(m, k) != "none"]
        skipped = [f"{k} n/a for {s.model}" for k in s.ignored_options()] + env_note
        if s.scene_file is not None:   # its own materials and lights: only the model is the control's
            skipped = [f"scene {scene.name}: its own materials and lights"] + skipped
        return ImagePane(rgb8, f"pbrviz OpenCL · {s.model}" + "".join(f" · {o}" for o in opts),
                         f"shading {1e3 * dt:.0f} ms, {ctl.pane}×{ctl.pane}"
                         + "".join(f"; {x}" for x in skipped), {"pbr_shade": dt}, result=res)
    if s.scene_file is not None:
        return ImagePane(rgb8, f"Phong (OpenCL) · scene {scene.name}", "its own materials' shininess",
                         {"phong_shade": dt}, result=res)
    mat = scene.materials["sphere"]
    return ImagePane(rgb8, "Phong (OpenCL) · the seed's model, no 1/π",
                     f"shininess n = 2/α² − 2 = {mat.shininess:.4g}", {"phong_shade": dt}, result=res)


def _vtk(ctl) -> ImagePane:
    return vtk_pane(ctl.scene(), ctl.pane)


def vtk_pane(scene, size: int) -> ImagePane:
    """The VTK pane for ``scene`` at ``size``²: a function of its arguments only, so a view
    may compute it away from its event loop (the web page does, in a worker thread)."""
    from pbrviz.render.vtk_backend import render_vtk

    t0 = time.perf_counter()
    # the scene is VTK-expressible as built; strict=False only swaps a non-VTK model for
    # `vtk` (VTK renders nothing else), which the caption says
    res = render_vtk(scene, size=(size, size), model="vtk", strict=False,
                     surface=False, sphere_resolution=VTK_SPHERE_RESOLUTION)
    dt = time.perf_counter() - t0
    return ImagePane(res.image, "VTK PBR (VTK's own renderer)", "", {"vtk_render": dt})


def compute(name, ctl):
    """Recompute one pane for the controller's current state."""
    if name == "lobe":
        return _lobe(ctl)
    if name in ("pbr", "phong"):
        return _shaded(ctl, name)
    if name == "vtk":
        return _vtk(ctl)
    raise ValueError(f"unknown pane {name!r}; the panes are: lobe, pbr, phong, vtk")


def pane_difference(ctl) -> float:
    """Mean |pbrviz − VTK| (8-bit levels) over the sphere's interior; NaN until both are drawn."""
    a, b = ctl.image("pbr"), ctl.image("vtk")
    if a is None or b is None:
        return float("nan")
    m = ctl.cache.interior(ctl.scene())
    d = np.abs(a.astype(np.int16) - b.astype(np.int16))[m]
    return float(d.mean()) if d.size else 0.0


def vtk_caption(ctl) -> str:
    """The VTK pane's readout: its difference from the pbrviz pane, and what it compares."""
    d = pane_difference(ctl)
    if not np.isfinite(d):
        return "updating…"
    stale = "vtk" in ctl.dirty
    model = ctl.state.model
    what = f"vs pbrviz [{model}]" + ("" if model in ("vtk", "vtk-bytes") else " (VTK: its own model)")
    return ("(catching up) " if stale else "") + f"{what}: mean abs. difference {d:.2f} / 255"
