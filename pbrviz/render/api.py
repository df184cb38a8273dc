"""``pbrviz.render``: visibility, then shading, then display, on one backend.

Every frame's recipe is here, in :class:`Renderer`: the fused pass where it can
draw the frame, else the G-buffer (:func:`~pbrviz.render.visibility.gbuffer`),
direct light (:func:`~pbrviz.render.shading.shade`), the environment pass
(:func:`pbrviz.ibl.passes.environment_pass`) and the composite
(:func:`~pbrviz.render.shading.composite`), into a
:class:`~pbrviz.render.result.RenderResult`. How the environment lights the frame
is one :class:`pbrviz.ibl.Lighting` value, made from :func:`render`'s keywords
once. :meth:`Renderer.shade_gbuffer` is the same recipe on a G-buffer the caller
has (the explorer's). Scenes whose materials read textures or emit are drawn by
the fused pass where it can (:mod:`pbrviz.cl.fused_textures`, kernels/frame_tex.h),
else by the G-buffer path with the material pass (:mod:`pbrviz.render.texturing`)
before the direct light; scenes with layered materials by their layer rows and
tangent rules (:mod:`pbrviz.render.layered`), in the fused pass where no tangent is
needed per pixel (spheres and planes) and no environment lights them, else on the
G-buffer path (the environment's light on layers: kernels/ibl_layer.cl).

Length: the render API in one place -- the scene argument's check, Renderer's
per-frame memos beside the fused / G-buffer path choice they feed.
"""

from __future__ import annotations

import dataclasses
import os
import time

import numpy as np

from ..cache import LRU
from ..constants import REFERENCE_BATCHES, REFERENCE_SAMPLES, RENDER_BYTES_PER_PIXEL
from ..ibl.lighting import Lighting
from ..models import model as get_model, material_table
from .result import RenderResult
from ..envmap import environment_key
from ..memory import check_memory
from ..brdf.compose import MAT

__all__ = ["render", "Renderer", "RenderResult", "RENDER_BACKENDS", "RENDER_PATHS", "parse_size",
           "shared_renderer", "scene_argument", "lighting_argument"]

RENDER_BACKENDS = ("opencl", "numpy")


def parse_size(size):
    """``(w, h)``, ``"WxH"`` or an int (square) -> (w, h); ValueError otherwise.

    Only whole numbers are sizes: ``True``, ``64.7`` or ``"abc"`` are refused
    (not truncated).

    Examples
    --------
    >>> parse_size("640x480"), parse_size(64), parse_size((32.0, 16))
    ((640, 480), (64, 64), (32, 16))
    >>> parse_size((64.7, 32.2))
    Traceback (most recent call last):
    ...
    ValueError: size must be (width, height), 'WxH' or an int, each a whole number of pixels, got (64.7, 32.2)
    """
    def whole(v):
        if isinstance(v, (bool, np.bool_)):
            raise ValueError
        if isinstance(v, (int, np.integer)):
            return int(v)
        if isinstance(v, (float, np.floating)) and float(v).is_integer():
            return int(v)
        raise ValueError

    if size is None:
        return None
    if isinstance(size, str):
        parts = size.lower().split("x")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise ValueError(f"size must look like WIDTHxHEIGHT (e.g. 640x480), got {size!r}")
        w, h = int(parts[0]), int(parts[1])
    else:
        try:
            w, h = (whole(size),) * 2 if np.ndim(size) == 0 else (whole(v) for v in size)
        except (TypeError, ValueError):
            raise ValueError(f"size must be (width, height), 'WxH' or an int, each a whole "
                             f"number of pixels, got {size!r}") from None
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise ValueError(f"size must be between 1 and 16384 pixels per side, got {w}x{h}")
    return w, h


RENDER_PATHS = ("auto", "fused", "gbuffer")


def scene_argument(scene, *, caller: str = "render", progress=None):
    """The scene a call draws: a :class:`~pbrviz.scene.Scene` as it is (it checked its values,
    with the checks and messages a scene file gets, when it was made); a built-in name or
    a path is loaded (:func:`pbrviz.scene.load_scene`); anything else is refused in one line.
    :func:`render`, :func:`pbrviz.crosscheck` and :func:`~pbrviz.render.vtk_backend.render_vtk`
    take their scene through it.

    Examples
    --------
    >>> scene_argument(None, caller="crosscheck")
    Traceback (most recent call last):
    ...
    pbrviz.scene.errors.SceneError: crosscheck needs a scene: a pbrviz.scene.Scene, a built-in scene name or a .toml/.gltf/.glb path, got None
    """
    from ..scene import Scene, load_scene  # import time: loaded by the first render
    from ..scene.errors import SceneError  # import time: loaded by the first render

    if isinstance(scene, Scene):
        return scene
    if scene is None or not isinstance(scene, (str, os.PathLike)):
        raise SceneError(f"{caller} needs a scene: a pbrviz.scene.Scene, a built-in scene name "
                         f"or a .toml/.gltf/.glb path, got {scene!r}")
    if progress:
        progress(0.0, "reading the scene")
    return load_scene(scene)


def lighting_argument(lighting=None, *, ibl=None, samples: int = REFERENCE_SAMPLES,
                      batches: int = REFERENCE_BATCHES, seed: int = 0, irradiance: str = "map") -> Lighting:
    """The :class:`~pbrviz.ibl.Lighting` of a call: ``lighting`` as given, or made (and so
    checked) from :func:`render`'s loose keywords; both at once are refused.

    Examples
    --------
    >>> lighting_argument(ibl="reference", samples=64).samples
    64
    >>> lighting_argument(Lighting(mode="off"), ibl="split-sum")
    Traceback (most recent call last):
    ...
    ValueError: give lighting=Lighting(...) or the ibl keywords (ibl, ibl_samples, ibl_batches, ibl_seed, irradiance), not both
    """
    if lighting is None:
        return Lighting(mode=ibl, irradiance=irradiance, samples=samples, batches=batches, seed=seed)
    if not isinstance(lighting, Lighting):
        raise ValueError(f"lighting must be a pbrviz.ibl.Lighting, got {lighting!r}")
    if (ibl is not None or irradiance != "map" or samples != REFERENCE_SAMPLES
            or batches != REFERENCE_BATCHES or seed != 0):   # two answers to one question
        raise ValueError("give lighting=Lighting(...) or the ibl keywords (ibl, ibl_samples, "
                         "ibl_batches, ibl_seed, irradiance), not both")
    return lighting


class Renderer:
    """Draws frames and keeps what consecutive frames share.

    Kept between calls: the fused kernel's output buffers per image size and
    its device tables (:class:`pbrviz.cl.fused.FusedKernel`), the material
    tables per (model, materials) and the sphere tile lists per camera, so a
    warm frame allocates nothing and compiles nothing. An interactive loop
    keeps one ``Renderer``; :func:`render` uses a shared one.

    Examples
    --------
    >>> r = Renderer()
    >>> a = r.render("spheres", size=8, copy=False)       # OpenCL, the fused pass
    >>> a.path, a.image.shape
    ('fused', (8, 8, 3))
    >>> b = r.render("spheres", size=8, copy=False)       # a warm frame: the same buffers
    >>> bool(np.shares_memory(a.image, b.image))
    True
    >>> c = r.render("spheres", size=8)                   # copy=True (default): the caller's own
    >>> bool(np.shares_memory(c.image, b.image)), bool((c.image == b.image).all())
    (False, True)
    """

    def __init__(self):
        self._frame_kernel = None
        self._lights_memo = None
        self._geometry_memo = None
        self._textured_memo = None
        self._table_memo = (None, None, None)
        self._rules_memo = None     # (scene, exact, its tangent rules): the last layered frame's
        self._layers_memo = None     # (scene, whether it has layers), the last scene's
        self._tables = LRU(64)       # (model, materials) -> the material table
        self._environments = LRU(8)  # environment -> the fused kernel's arrays of it
        self._warnings = LRU(8)      # scene -> its warnings
        self._plans = LRU(8)         # the last few frames' launches (see _render_fused)

    def _material_table(self, scene, m, *, checked: bool = True):
        """material_table(m, the scene's materials), kept per (model, materials); ``checked``: the
        scene is this renderer's checked copy, so the same object has the same materials."""
        if checked and self._table_memo[0] is scene and self._table_memo[1] is m:  # unchanged (scene_argument)
            return self._table_memo[2]
        mats = tuple(scene.materials[n] for n in scene.material_names())
        t = self._tables.get_or_make((m, mats), lambda: material_table(m, mats))  # frozen: by value
        self._table_memo = (scene, m, t)
        return t

    def _layered(self, scene, m, *, exact: bool):
        """(base rows, layer rows, tangent rules) of a layered scene: the rows kept per (model,
        materials), the rules with the last scene (``exact``: a G-buffer naming its primitives)."""
        from .layered import layer_tables  # import time: keeps `import pbrviz` light

        mats = tuple(scene.materials[n] for n in scene.material_names())
        table, layers = self._tables.get_or_make(("layered", m, mats), lambda: layer_tables(m, scene))
        return table, layers, self._tangent_rules(scene, exact)

    def _tangent_rules(self, scene, exact: bool):
        """tangent_rules of the scene, kept with the last one (a scene is frozen)."""
        from .layered import tangent_rules  # import time: keeps `import pbrviz` light
        from .visibility import scene_geometry  # import time: keeps `import pbrviz` light

        memo = self._rules_memo
        if memo is None or memo[0] is not scene or memo[1] != exact:
            memo = self._rules_memo = (scene, exact, tangent_rules(scene, scene_geometry(scene), exact=exact))
        return memo[2]

    def _light_table(self, scene):
        """light_table(scene), kept with the checked scene's light list (see _fused_check)."""
        from .shading import light_table  # import time: loaded by the first render

        if self._lights_memo is None or self._lights_memo[0] is not scene.lights:
            self._lights_memo = (scene.lights, light_table(scene))
        return self._lights_memo[1]

    def render(self, scene, *, model=None, backend: str = "opencl", size=None, path: str = "auto",
               copy: bool = True, ibl=None, ibl_samples: int = REFERENCE_SAMPLES,
               ibl_batches: int = REFERENCE_BATCHES, ibl_seed: int = 0, irradiance: str = "map",
               lighting: Lighting | None = None, progress=None, rgba: bool = False,
               client=None) -> RenderResult:
        """Render ``scene``; arguments as :func:`render`.

        ``copy=False`` (fused path): ``image`` and ``mask`` are views of this
        renderer's buffers, overwritten by its next frame of the same size.
        """
        import warnings

        from ..scene.errors import SceneWarning  # import time: loaded by the first render

        # the cheap checks first: backend, path, lighting and size, before any scene file is read
        if backend not in RENDER_BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(RENDER_BACKENDS)}, got {backend!r}")
        if path not in RENDER_PATHS:
            raise ValueError(f"path must be one of {', '.join(RENDER_PATHS)}, got {path!r}")
        lighting = lighting_argument(lighting, ibl=ibl, samples=ibl_samples, batches=ibl_batches,
                                     seed=ibl_seed, irradiance=irradiance)
        override = parse_size(size)
        step = progress or (lambda fraction, label: None)
        scene, warned = self._checked_scene(scene, step)
        for w in warned:  # renders, but almost surely not as meant
            warnings.warn(w, SceneWarning, stacklevel=3)
        m = get_model(model if model is not None else scene.model)
        # ibl="reference" draws the sphere lights by Monte Carlo too (pbrviz.render.sphere_reference)
        sphere_ref = lighting if lighting.mode == "reference" and _has_sphere_lights(scene) else None
        # the frame's lighting, its default mode filled in (None: no environment to draw)
        lighting = (None if sphere_ref is not None and scene.environment is None
                    else lighting.resolve(environment=scene.environment is not None, model=m))
        from .layered import check_layered_lighting  # import time: keeps `import pbrviz` light

        if self._has_layers(scene):
            check_layered_lighting(scene, lighting)   # before any work: no sphere light, no ibl='vtk'
        if client is not None:   # before any work: only the reference runs as tasks
            _check_client(client, lighting, backend)
        wh = override or (int(scene.width), int(scene.height))
        check_memory(wh[0] * wh[1] * RENDER_BYTES_PER_PIXEL[backend],
                     f"render {wh[0]}x{wh[1]} ({backend})", hint="; render a smaller size")
        t0 = time.perf_counter()
        if backend == "opencl" and path != "gbuffer" and client is None:
            why, geo = self._fused_check(scene)
            if why is None and lighting is not None:
                # the split sums and the background in the fused pass; the rest on the G-buffer
                why = lighting.fused_reason(m)
            if why is None and sphere_ref is not None:
                why = "the sphere lights' Monte Carlo reference takes the G-buffer path"
            if why is None and lighting is not None and lighting.mode != "off" and self._has_layers(scene):
                why = ("the environment's light on layered materials is per pixel (kernels/ibl_layer.cl), "
                       "not in the fused pass; path='gbuffer' draws it")
            if why is None and self._textured(scene):
                from ..cl.fused_textures import fused_texture_unsupported  # import time: loaded by the first render

                why = fused_texture_unsupported(scene, m, geo, lighting is not None and lighting.split_sum)
            if why is None:
                step(0.1, "rendering")
                res = self._render_fused(scene, m, wh, geo, t0, copy, rgba, lighting)
                step(1.0, "done")
                return res
            if path == "fused":
                raise ValueError(f"the fused path cannot draw this frame: {why}")
        elif path == "fused":
            raise ValueError("the fused path needs backend='opencl'")
        from .visibility import gbuffer  # import time: loaded by the first render

        step(0.1, "visibility")
        gb = gbuffer(scene, backend=backend, width=wh[0], height=wh[1])
        t1 = time.perf_counter()
        step(0.5, "shading")
        tiles = None if client is None else (lambda done, total, label: step(0.5 + 0.5 * done / max(total, 1),
                                                                              f"{label} {done}/{total}"))
        res = self._shade(gb, scene, m, backend, lighting, t0, t1, client=client, progress=tiles,
                          sphere_ref=sphere_ref)
        step(1.0, "done")
        return res

    def shade_gbuffer(self, gb, scene, *, model=None, lighting: Lighting | None = None,
                      backend: str = "opencl") -> RenderResult:
        """The G-buffer path's frame from a G-buffer the caller has: direct light, then
        (with ``lighting``) the environment pass and the composite, as :meth:`render`
        draws it after its own ray cast (the same bytes for the same G-buffer).

        Parameters
        ----------
        gb : GBuffer
            Of ``scene`` (e.g. kept while only materials and lights change).
        scene : Scene
            A checked scene (built by the library or :func:`scene_argument`'s copy).
        model : str or BRDFModel, optional
            Defaults to the scene's own.
        lighting : Lighting, optional
            How the scene's environment lights the frame (its default mode filled in
            for ``model``); None: direct light only (the environment neither lights
            nor shows).
        backend : {"opencl", "numpy"}

        Examples
        --------
        >>> from pbrviz.render.visibility import gbuffer                      # doctest: +SKIP
        >>> gb = gbuffer(scene, width=256, height=256)                        # doctest: +SKIP
        >>> img = Renderer().shade_gbuffer(gb, scene, lighting=Lighting()).image  # doctest: +SKIP
        """
        if backend not in RENDER_BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(RENDER_BACKENDS)}, got {backend!r}")
        m = get_model(model if model is not None else scene.model)
        if lighting is not None:
            lighting = lighting.resolve(environment=scene.environment is not None, model=m)
        from .layered import check_layered_lighting  # import time: keeps `import pbrviz` light

        self._layers_memo = self._rules_memo = None   # the caller's scene may have changed in place
        if self._has_layers(scene):
            check_layered_lighting(scene, lighting)
        t0 = time.perf_counter()
        # a caller's scene may be changed in place between frames: its table is found by value
        table = self._material_table(scene, m, checked=False)
        return self._shade(gb, scene, m, backend, lighting, t0, t0, table)

    def _shade(self, gb, scene, m, backend, lighting, t0, t1, table=None, *, client=None,
               progress=None, sphere_ref=None) -> RenderResult:
        """The recipe after visibility (``t0`` its start, ``t1`` its end): direct light, then the
        environment pass and the composite when ``lighting`` (resolved) is given; the sphere
        lights by their Monte Carlo reference when ``sphere_ref`` (a Lighting) is given."""
        from .shading import composite, shade  # import time: loaded by the first render

        from .texturing import needs_material_pass  # import time: keeps `import pbrviz` light
        from .layered import pixel_tangents  # import time: keeps `import pbrviz` light

        if needs_material_pass(scene):
            if sphere_ref is not None:
                raise ValueError("the sphere lights' Monte Carlo reference draws untextured materials "
                                 "only; render this scene without ibl='reference'")
            return self._shade_textured(gb, scene, m, backend, lighting, t0, t1)
        layers = rules = None
        if self._has_layers(scene):   # the base rows, the layer rows and where the anisotropy's tangents are
            from .visibility import scene_geometry  # import time: keeps `import pbrviz` light

            table, layers, rules = self._layered(scene, m, exact=gb.prim_kind is not None)
            gb = dataclasses.replace(gb, tangent=pixel_tangents(gb, scene, scene_geometry(scene), rules))
        if table is None:
            table = self._material_table(scene, m)
        direct = scene
        reference = sphere_ref is not None or (lighting is not None and lighting.mode == "reference")
        if reference and scene.lights and not scene.shadows:
            direct = dataclasses.replace(scene, shadows=True)   # the reference's lights are occluded too
        sph = None
        if sphere_ref is not None:   # the sphere lights by Monte Carlo, the other lights as usual
            from ..scene.types import SphereLight  # import time: keeps `import pbrviz` light
            from .sphere_reference import sphere_lights_reference  # import time: keeps `import pbrviz` light

            direct = dataclasses.replace(direct, lights=[lt for lt in direct.lights
                                                         if not isinstance(lt, SphereLight)])
            sph = sphere_lights_reference(gb, scene, m, table, samples=sphere_ref.samples * sphere_ref.batches,
                                          seed=sphere_ref.seed)
        lin, img = shade(gb, direct, m, backend=backend, table=table, layers=layers, tangent_rules=rules)
        if sph is not None:
            lin = lin + sph[0]
            if lighting is None:   # no environment: display the sum as composite does
                from ..ibl.passes import EnvironmentPass  # import time: loaded by the first render

                lin, img = composite(lin, EnvironmentPass(linear=np.zeros(lin.shape), background=None), gb,
                                     scene, model=m, backend=backend)
        ep = None
        if lighting is not None:
            from ..ibl.passes import environment_pass  # import time: loaded by the first render

            occ = None
            if lighting.mode == "reference":   # the truth sees occlusion
                from .shadows import scene_occluders  # import time: keeps `import pbrviz` light

                occ = scene_occluders(scene)
            env_layers = None
            if layers is not None and lighting.mode != "off":   # each pixel's tangent, its rule resolved
                from .layered import environment_tangents  # import time: keeps `import pbrviz` light

                env_layers = (layers, environment_tangents(gb, rules))
            ep = environment_pass(gb, scene, m, lighting, backend=backend, client=client,
                                 progress=progress, occluders=occ, table=table if layers is not None else None,
                                 layered=env_layers)
            lin, img = composite(lin, ep, gb, scene, model=m, backend=backend)
        t2 = time.perf_counter()
        timings = {"visibility": t1 - t0, "shading": t2 - t1, "total": t2 - t0}
        if ep is not None:
            timings.update({f"ibl_{k}": v for k, v in ep.timings.items()})
        res = RenderResult(lin, img, gb.mask.copy(), timings, gb, m.name, backend, scene.name)
        res.scene, res.brdf_model = scene, m   # what pbrviz.probe reads a pixel back to
        if ep is not None:
            res.stderr = ep.stderr
            res.metadata["ibl"] = lighting.label()
        if sph is not None:   # independent estimates: variances add
            res.stderr = sph[1] if res.stderr is None else np.sqrt(np.square(res.stderr) + np.square(sph[1]))
            res.metadata["sphere_lights"] = "reference"
        return res

    def _shade_textured(self, gb, scene, m, backend, lighting, t0, t1) -> RenderResult:
        """:meth:`_shade` for textured or emissive materials: the material pass
        (:mod:`pbrviz.render.texturing`), then the same direct light and environment
        passes on its per-pixel rows, occlusion on the environment, emission added."""
        from ..ibl.passes import EnvironmentPass, environment_pass  # import time: keeps `import pbrviz` light
        from .shading import composite, shade  # import time: keeps `import pbrviz` light
        from .texturing import material_pass  # import time: keeps `import pbrviz` light
        from .visibility import scene_geometry  # import time: keeps `import pbrviz` light

        mp = material_pass(gb, scene, m, scene_geometry(scene), backend=backend)
        g2 = mp.gbuffer
        lin, img = shade(g2, scene, m, backend=backend, table=mp.table)
        extra = np.array(mp.emission)
        bg, ep = None, None
        if lighting is None and not extra.any():
            # direct light only: shade()'s own display (float64 on NumPy), as an untextured frame
            t2 = time.perf_counter()
            timings = {"visibility": t1 - t0, "shading": t2 - t1, "total": t2 - t0}
            res = RenderResult(lin, img, gb.mask.copy(), timings, gb, m.name, backend, scene.name)
            res.scene, res.brdf_model, res.material_pass = scene, m, mp   # the probe reads them back
            return res
        if lighting is not None:
            ep = environment_pass(g2, scene, m, lighting, backend=backend, table=mp.table)
            env = np.asarray(ep.linear, np.float64)
            occ = mp.occlusion[..., None]
            if mp.specular_occlusion is None:
                env = env * occ             # LearnOpenGL: (kD diffuse + specular) ao
            else:
                dark = np.array(mp.table)
                dark[:, MAT["albedo"]] = 0.0    # the diffuse part is kD x albedo: the specular alone
                spec = np.asarray(environment_pass(g2, scene, m, lighting, backend=backend,
                                                   table=dark).linear, np.float64)
                so = np.where(np.isnan(mp.specular_occlusion), mp.occlusion, mp.specular_occlusion)
                env = (env - spec) * occ + spec * so[..., None]
            extra = extra + env
            bg = ep.background
        lin, img = composite(lin, EnvironmentPass(extra, bg, None, {}, None), g2, scene, model=m,
                             backend=backend)
        t2 = time.perf_counter()
        timings = {"visibility": t1 - t0, "shading": t2 - t1, "total": t2 - t0}
        res = RenderResult(lin, img, gb.mask.copy(), timings, gb, m.name, backend, scene.name)
        res.scene, res.brdf_model, res.material_pass = scene, m, mp
        if ep is not None:
            res.stderr = None if ep.stderr is None else ep.stderr * mp.occlusion[..., None]
            res.metadata["ibl"] = lighting.label()
            res.timings.update({f"ibl_{k}": v for k, v in ep.timings.items()})
        return res

    def _checked_scene(self, scene, step):
        """(the scene, its warnings): a Scene as it is (checked when it was made), its warnings
        kept by value for the last few scenes; a name or a path through :func:`scene_argument`."""
        from ..scene import Scene  # import time: loaded by the first render
        from ..scene._check import scene_warnings  # import time: loaded by the first render
        if not isinstance(scene, Scene):
            scene = scene_argument(scene, caller="render", progress=step)
            self._has_layers(scene)
            return scene, scene_warnings(scene)
        self._has_layers(scene)
        return scene, self._warnings.get_or_make(scene, lambda: scene_warnings(scene))

    def _has_layers(self, scene) -> bool:
        """Whether the scene's materials in use have layers, checked (check_layered_scene) and
        kept with the last scene (a scene is frozen: a warm frame pays nothing)."""
        from .layered import check_layered_scene, needs_layers  # import time: loaded by the first render

        if self._layers_memo is None or self._layers_memo[0] is not scene:
            check_layered_scene(scene)
            self._layers_memo = (scene, needs_layers(scene))
        return self._layers_memo[1]

    def _fused_check(self, scene):
        from ..cl.fused import fused_unsupported  # import time: loaded by the first render
        from .visibility import scene_geometry  # import time: loaded by the first render

        # a scene is frozen: its geometry (0.7 ms a frame for spheres) and light table are
        # kept with it
        if self._geometry_memo is None or self._geometry_memo[0] is not scene:
            with np.errstate(invalid="ignore", divide="ignore"):  # checked in _render_fused
                self._geometry_memo = (scene, scene_geometry(scene), scene.camera.basis())
        geo = self._geometry_memo[1]
        from .layered import TANGENT_PIXEL  # import time: keeps `import pbrviz` light

        if self._has_layers(scene) and (self._tangent_rules(scene, False)[:, 3] == TANGENT_PIXEL).any():
            return ("anisotropic materials on meshes (or on several kinds of primitive) take the G-buffer "
                    "path: their tangents are found per pixel"), geo
        return fused_unsupported(geo, scene), geo

    def _textured(self, scene) -> bool:
        """needs_material_pass(scene), kept with the checked scene (a frozen value)."""
        from .texturing import needs_material_pass  # import time: keeps `import pbrviz` light

        if self._textured_memo is None or self._textured_memo[0] is not scene:
            self._textured_memo = (scene, needs_material_pass(scene))
        return self._textured_memo[1]

    def _fused_environment(self, scene, m, lighting):
        """The fused kernel's environment (a :class:`pbrviz.cl.fused.FusedEnvironment`), kept per
        environment and model: a warm frame neither rebuilds the map nor hashes it; the same
        object for the same flags (a kept frame plan knows it by identity)."""
        from ..ibl.passes import fused_environment  # import time: loaded by the first render

        env = scene.environment
        light = lighting.split_sum
        key = (environment_key(env), m if light else None, light)
        # [its arrays, the copy with the flags]
        memo = self._environments.get_or_make(key, lambda: [fused_environment(env, m, split_sum=light), None])
        flags = dict(background=bool(env.background), **lighting.kernel_flags())
        out = memo[1]
        if out is None or any(getattr(out, k) != v for k, v in flags.items()):
            out = memo[1] = dataclasses.replace(memo[0], **flags)
        return out

    def _render_fused(self, scene, m, wh, geo, t0, copy, rgba=False, lighting=None):
        from ..cl.fused import FusedKernel, frame_knobs  # import time: loaded by the first render
        from .shading import display_defines, view_constants  # import time: loaded by the first render

        environment = None if lighting is None else self._fused_environment(scene, m, lighting)
        if self._frame_kernel is None:
            self._frame_kernel = FusedKernel()
        w, h = wh
        # the launch, kept by the scene and the model (frozen values: by value), size, rgba,
        # environment arrays and the build's knobs; a few at a time (a loop may alternate
        # sizes or rgba), each holding what its key names
        key = (scene, m, wh, bool(rgba), id(environment), frame_knobs())
        memo = self._plans.get(key)
        if memo is not None and memo[0] is environment:
            plan = memo[1]
        else:
            basis = self._geometry_memo[2]        # _fused_check's, of this scene
            fwd, right, _ = basis
            if not (np.all(np.isfinite(fwd)) and np.all(np.isfinite(right))):
                raise ValueError("scene.camera: position and focal_point must differ and view_up must not "
                                 "be parallel to the view direction")
            off = None
            if scene.shadows:
                from .shadows import shadow_offset  # import time: keeps `import pbrviz` light

                off = shadow_offset(geo)
            # textured and emissive materials: the material pass per pixel (kernels/frame_tex.h)
            tex = None
            if self._textured(scene):
                from ..cl.fused_textures import fused_textures  # import time: loaded by the first render

                tex = fused_textures(scene, m, h)
            table, layered = self._material_table(scene, m), None
            if self._has_layers(scene):   # shade.cl's layered pixels, tangents by the rules of spheres and planes
                table, *layered = self._layered(scene, m, exact=False)
            plan = self._frame_kernel.prepare(
                geo, scene.camera, w, h, table=table, lights=self._light_table(scene),
                frame=view_constants(scene, scene.camera.position), model=m,
                display_defines=display_defines(scene), rgba=rgba, environment=environment, basis=basis,
                shadow_offset=off, textures=tex, layered=layered)
            self._plans.put(key, (environment, plan))
        img, mask = self._frame_kernel.launch(plan, copy=copy, alpha_mask=False)   # RGBA8: from alpha if read
        t1 = time.perf_counter()
        rgba8, img = (img, img[..., :3]) if rgba else (None, img)

        def complete():   # the G-buffer path's frame: the same bytes, and linear radiance
            from .visibility import gbuffer  # import time: loaded by the first render

            t = time.perf_counter()
            gb = gbuffer(scene, backend="opencl", width=w, height=h)
            res = self._shade(gb, scene, m, "opencl", lighting, t, time.perf_counter())
            return res.linear, res.gbuffer

        res = RenderResult(None, img, mask, {"visibility": t1 - t0, "shading": 0.0, "total": t1 - t0,
                                             "fused": t1 - t0},
                           None, m.name, "opencl", scene.name, path="fused", complete=complete)
        res._rgba = rgba8
        res.scene, res.brdf_model = scene, m
        if lighting is not None:
            res.metadata["ibl"] = lighting.label()
        return res


def _has_sphere_lights(scene) -> bool:
    """Whether a checked scene has a sphere light (the reference then draws it by Monte Carlo)."""
    from ..scene.types import SphereLight  # import time: keeps `import pbrviz` light

    return any(isinstance(lt, SphereLight) for lt in scene.lights)


def _check_client(client, lighting, backend):
    """A ``distributed.Client`` for a frame whose environment runs as tasks: the reference on
    OpenCL; anything else in one line."""
    from ..cluster import check_client  # import time: keeps `import pbrviz` light

    check_client(client, caller="render")
    mode = None if lighting is None else lighting.mode
    if mode != "reference" or backend != "opencl":
        raise ValueError(f"client= runs the Monte Carlo reference on Dask workers (ibl='reference', "
                         f"backend='opencl'), got ibl={mode!r}, backend={backend!r}")


_shared: dict = {}


def shared_renderer() -> Renderer:
    """The :class:`Renderer` that :func:`render` uses (one per process).

    Examples
    --------
    >>> shared_renderer() is shared_renderer()            # one per process
    True
    >>> isinstance(shared_renderer(), Renderer)
    True
    """
    r = _shared.get("r")
    if r is None:
        r = _shared["r"] = Renderer()
    return r


def render(scene, *, model=None, backend: str = "opencl", size=None, path: str = "auto", ibl=None,
           ibl_samples: int = REFERENCE_SAMPLES, ibl_batches: int = REFERENCE_BATCHES, ibl_seed: int = 0,
           irradiance: str = "map", lighting: Lighting | None = None, progress=None,
           rgba: bool = False, client=None) -> RenderResult:
    """Render a scene: ray-cast a G-buffer, shade every pixel, encode for display.

    Parameters
    ----------
    scene : Scene or str
        A :class:`pbrviz.scene.Scene`, a built-in name or a scene file path
        (see :func:`pbrviz.load_scene`).
    model : str or BRDFModel, optional
        Defaults to the scene's own ``model``.
    backend : {"opencl", "numpy"}
        ``opencl``: float32 kernels (the fast path); ``numpy``: the float64 reference.
    size : (w, h), "WxH" or int, optional
        Overrides the scene's image size (whole numbers of pixels, 1 to 16384 per side).
    path : {"auto", "fused", "gbuffer"}
        OpenCL only. ``fused``: ray cast, shading and display in one kernel
        writing 8-bit pixels (kernels/frame.cl; spheres, planes and meshes,
        no Monte Carlo reference, layered materials but anisotropic meshes and the
        environment's light on them); ``gbuffer``: a G-buffer, then shading (everything:
        shadows, the reference, linear output, every layered material under lights and
        environments, :mod:`pbrviz.render.layered`). ``auto``: fused
        where it can draw the scene, else the G-buffer. Both give the same
        bytes; a fused frame's ``linear`` and ``gbuffer`` are drawn on first use.
    ibl : {"split-sum", "split-sum-ms", "reference", "vtk", "off"}, optional
        How the scene's environment lights it (:mod:`pbrviz.ibl.passes`); default
        ``split-sum`` when the scene has one. The split sums and ``off`` (the
        environment as background only) run in the fused pass where it applies
        (same bytes as the G-buffer path); ``reference`` and ``vtk`` take the G-buffer path
        (``reference`` for Phong-type models). ``ibl_samples`` MIS sample pairs
        per batch (default 16), ``ibl_batches`` batches (default 32: fewer make the
        standard error's z-scores too wide, see constants.REFERENCE_BATCHES) and
        ``ibl_seed`` drive ``reference``
        (its per-pixel standard error is ``RenderResult.stderr``); ``reference`` also draws
        the scene's sphere lights by Monte Carlo (``ibl_samples`` x ``ibl_batches`` MIS
        sample pairs, :mod:`pbrviz.render.sphere_reference`), with or without an environment; ``irradiance``
        is ``map`` (convolution) or ``sh`` (9 spherical harmonics) for the split sum.
        These five make one :class:`pbrviz.ibl.Lighting`, checked before any work. A
        scene with layered materials takes ``reference``, the split sums (Filament's
        layered split sum, :mod:`pbrviz.ibl.ibl_layer_np`) and ``off``, on the G-buffer
        path; ``vtk`` is refused in one line.
    lighting : Lighting, optional
        The same five as one value (``pbrviz.ibl.Lighting(mode="reference", samples=64)``),
        instead of the keywords above (not with them).
    progress : callable, optional
        ``progress(fraction, label)`` at each stage (reading, visibility or
        rendering, shading, done).
    rgba : bool
        Fused path: the kernel writes RGBA8 (alpha 255 covered, 0 background; 4 bytes
        per pixel in one stream) and ``image`` is a view of ``RenderResult.rgba``.
        Other paths, or False: ``rgba`` is put together from ``image`` and ``mask``
        when first read. The bytes are the same either way.
    client : distributed.Client, optional
        Run the Monte Carlo reference (``ibl="reference"``, OpenCL) as tasks on this Dask
        client's workers (:mod:`pbrviz.ibl.reference`, :mod:`pbrviz.cluster`): tiles of the
        G-buffer, the environment's data sent to each worker once; the same bytes as
        without it, for any number of workers. Needs ``pip install "pbrviz[cluster]"``.

    Raises
    ------
    ValueError
        Bad input, in one line: a :class:`~pbrviz.scene.SceneError` for the scene (a
        Scene built in Python got the checks a scene file gets when it was made), a
        bad size, backend, path or lighting, or a :class:`~pbrviz.memory.MemoryLimitError` when
        the image would need more memory than the machine has available.

    Examples
    --------
    >>> import pbrviz, os, tempfile
    >>> res = pbrviz.render("spheres", size=(32, 32))        # OpenCL, the fused pass
    >>> res.image.shape, res.image.dtype.name, res.path
    ((32, 32, 3), 'uint8', 'fused')
    >>> ref = pbrviz.render("spheres", size=(32, 32), backend="numpy")   # the float64 reference
    >>> int(abs(res.image.astype(int) - ref.image).max()) <= 1          # one 8-bit level at most
    True
    >>> res.save(os.path.join(tempfile.mkdtemp(), "spheres.png")).suffix
    '.png'
    """
    return shared_renderer().render(scene, model=model, backend=backend, size=size, path=path, ibl=ibl,
                                    ibl_samples=ibl_samples, ibl_batches=ibl_batches,
                                    ibl_seed=ibl_seed, irradiance=irradiance, lighting=lighting,
                                    progress=progress, rgba=rgba, client=client)
