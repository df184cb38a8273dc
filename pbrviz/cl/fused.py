"""The fused frame kernel (kernels/frame.cl) with persistent, zero-copy buffers.

:class:`FusedKernel` keeps, between frames: the output arrays per image size
(host memory the device writes in place: ``USE_HOST_PTR`` buffers are
zero-copy on a CPU device, so a frame neither allocates nor page-faults),
the small per-scene tables as device buffers keyed by their bytes, the
per-tile sphere lists keyed by geometry, camera and size, and the kernel
objects keyed by their defines (a dict hit per frame, no source hashing),
and the output arrays ``copy=True`` frames handed out (the kernel wrote them,
the result owns them: no copy), reused once nothing refers to them (a fresh
array page-faults as the kernel first touches it).
Launches use a fixed local size over a padded global size, so a new image
size never recompiles the kernel and never drops to local size 1.
A frame is :meth:`FusedKernel.prepare` (kernel, launch size, arguments: a
:class:`FusedPlan` a caller may keep) then :meth:`FusedKernel.launch`; the
same kernel with ``FRAME_GBUFFER=1`` writes the G-buffer instead
(:func:`gbuffer_wide_cl`).

Length: one kernel's host side in one place -- its plan, its launch, the
G-buffer variant, and the buffer, output and table caches both share.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..cache import LRU, ArrayPool
from ..tiles import cull_lights
from .device import get_context, get_queue
from .display_lut import display_lut_args
from .program import (LOCAL_2D, build_program, enqueue_kept, get_kernel, grid_launch, inline_builtins,
                      program_generation, read_back)
from .raycast import SPHERE_TILE_MIN, _defines as _raycast_defines, _has_fp64, _mesh_buffers, sphere_tiles
from .shade import TILE, layered_defines, light_kinds, sphere_light_defines, wide_width, cull_table_cl
from ..models import model as get_model

__all__ = ["FusedKernel", "FusedPlan", "FusedEnvironment", "frame_knobs", "gbuffer_wide_cl",
           "fused_unsupported", "bilinear_cells", "shadow_spheres", "LOCAL_SIZE"]

#: work-items per work-group (groups of W pixels x rows): the 2-D launch size of
#: every image kernel (pbrviz.cl.program.grid_launch pads the global size to it)
LOCAL_SIZE = LOCAL_2D


def _new_outputs(width_pad: int, height: int, rgba: bool) -> list:
    """[rgb (H, width_pad, 3 or 4) uint8, mask, their USE_HOST_PTR device buffers]: the
    device writes the host arrays in place (zero-copy on a CPU device)."""
    import pyopencl as cl

    rgb = np.zeros((height, width_pad, 4 if rgba else 3), np.uint8)
    mask = np.zeros(4 if rgba else (height, width_pad), np.uint8)
    f = cl.mem_flags.READ_WRITE | cl.mem_flags.USE_HOST_PTR
    return [rgb, mask, cl.Buffer(get_context(), f, hostbuf=rgb), cl.Buffer(get_context(), f, hostbuf=mask)]


@dataclass(frozen=True, eq=False)
class FusedEnvironment:
    """What the fused kernel reads of an environment: the split sum's and the background's
    arrays (those split_sum_kernel and background_kernel read, kernels/ibl.cl) and flags.

    Made by :func:`pbrviz.ibl.passes.fused_environment`; compared by identity (a
    :class:`FusedPlan` made with one is valid for that object: arrays are not compared).

    Attributes
    ----------
    frame : (10,) float32, the environment frame (:func:`pbrviz.envmap.env_frame`)
    env : (H, W, 3) float32, the map (drawn behind the scene with ``background``)
    light : bool, the split sum lights the scene (then the five arrays below are set)
    background : bool, the map is drawn behind the scene
    levels, level_info : the packed prefiltered levels and their (offset, width, height)
    brdf_table : (n, n, 2) float32, the split sum's table
    irradiance : (h, w, 3) float32, the convolved irradiance map
    sh : (9, 3) float32, its 9 spherical-harmonic coefficients
    irr_mode : 0 the irradiance map, 1 SH-9 (:meth:`pbrviz.ibl.lighting.Lighting.kernel_flags`)
    ms : 0 or 1, Fdez-Aguera's multiple-scattering compensation
    Examples
    --------
    >>> from pbrviz.envmap import env_frame
    >>> fe = FusedEnvironment(frame=np.asarray(env_frame(), np.float32), env=np.ones((4, 8, 3), np.float32))
    >>> fe.light, fe.background, fe.irr_mode, fe.ms   # the map only: no split sum, nothing behind
    (False, False, 0, 0)
    """

    frame: np.ndarray
    env: np.ndarray
    light: bool = False
    background: bool = False
    levels: np.ndarray | None = None
    level_info: np.ndarray | None = None
    brdf_table: np.ndarray | None = None
    irradiance: np.ndarray | None = None
    sh: np.ndarray | None = None
    irr_mode: int = 0
    ms: int = 0


class FusedPlan:
    """A frame's launch but its output buffers (:meth:`FusedKernel.prepare`): the kernel, its
    (global, local) size, the arguments before and after the two outputs, the image size,
    its padded width and ``rgba``. Valid while :func:`frame_knobs` is what it was when made.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.models import material_table
    >>> from pbrviz.render.shading import display_defines, light_table, view_constants
    >>> from pbrviz.render.visibility import gbuffer, scene_geometry
    >>> from pbrviz.scene.types import PointLight, Scene, Sphere
    >>> scene = Scene(objects=[Sphere()], lights=[PointLight(position=(0, 0, 5))], width=9, height=7)
    >>> m, geo = pbrviz.model("learnopengl"), scene_geometry(scene)
    >>> kw = dict(table=material_table(m, [scene.materials[n] for n in scene.material_names()]),
    ...           lights=light_table(scene), frame=view_constants(scene, scene.camera.position), model=m,
    ...           display_defines=display_defines(scene))
    >>> fk = FusedKernel()
    >>> plan = fk.prepare(geo, scene.camera, 9, 7, **kw)
    >>> plan.width, plan.height, plan.width_pad >= plan.width, plan.rgba   # the width padded to whole work-items
    (9, 7, True, False)
    >>> bool((fk.launch(plan)[0] == fk.render(geo, scene.camera, 9, 7, **kw)[0]).all())   # render = launch(prepare)
    True
    """

    __slots__ = ("kernel", "launch", "args", "after", "width", "height", "width_pad", "rgba")

    def __init__(self, kernel, launch, args, after, width, height, width_pad, rgba):
        self.kernel, self.launch, self.args, self.after = kernel, launch, args, after
        self.width, self.height, self.width_pad, self.rgba = width, height, width_pad, rgba


#: the environment variables a frame's build or arguments read (pbrviz.cl.program, shade,
#: raycast, display_lut): a plan made under other values is stale
_KNOB_VARS = ("PBRVIZ_INLINE_BUILTINS", "PBRVIZ_WIDE_WIDTH", "PBRVIZ_NO_FP64", "PBRVIZ_DISPLAY_LUT")


def frame_knobs() -> tuple:
    """What a :class:`FusedPlan` depends on beside its inputs: the context (a new device), the
    environment variables the build reads (tests and tools set them at run time) and the
    program cache's generation (:func:`pbrviz.cl.program.clear_program_cache` after an edit).

    Examples
    --------
    >>> k = frame_knobs()
    >>> k == frame_knobs(), len(k)   # unchanged between calls; context, generation, 4 variables
    (True, 6)
    """
    import os

    return (id(get_context()), program_generation(), *(os.environ.get(k) for k in _KNOB_VARS))


def fused_unsupported(geo, scene) -> str | None:
    """Why the fused kernel cannot draw this frame byte-identically (None: it can).

    Examples
    --------
    >>> from pbrviz.cl.program import inline_builtins
    >>> from pbrviz.render.visibility import scene_geometry
    >>> from pbrviz.scene.types import PointLight, Scene, Sphere
    >>> scene = Scene(objects=[Sphere()], lights=[PointLight()], shadows=True)
    >>> fused_unsupported(scene_geometry(scene), scene) is None or not inline_builtins()   # shadows too
    True
    """
    if not inline_builtins():
        return "the fused kernel's bit-identity needs the inlined built-ins (PoCL CPU devices)"
    if geo is not None and getattr(geo, "alpha_mask", None) is not None:
        return "alpha masks take the G-buffer path"
    return None


def shadow_spheres(spheres, width: int) -> np.ndarray:
    """The spheres (n, 4) as frame.cl's shadow rays read them: the (centre, radius) rows,
    then x, y, z and r of each, padded to a multiple of ``width`` with spheres at 1e18
    (W spheres a test: frame.cl spheres_chunk), then the box of each chunk of ``width``
    spheres, lo x, y, z and hi x, y, z, the chunk count padded to a multiple of
    ``width`` with boxes at 1e18 (W chunks a test: frame.cl chunks_near_segment).

    Examples
    --------
    >>> a = shadow_spheres(np.array([[1.0, 2.0, 3.0, 0.5]]), 8)
    >>> a.shape, a[4:6].tolist(), a[4 + 24:4 + 26].tolist()   # 4 + 4 x 8 floats: x..., then r
    ((84,), [1.0, 1e+18], [0.5, 0.0])
    >>> a[36::8].tolist()   # then 6 x 8 floats: the one chunk's box, lo x, y, z, hi x, y, z
    [0.5, 1.5, 2.5, 1.5, 2.5, 3.5]
    """
    s = np.asarray(spheres, np.float64).reshape(-1, 4)
    n_pad = -(-len(s) // width) * width
    soa = np.zeros((4, n_pad))
    soa[:3] = 1e18          # far away, radius 0 (squares stay finite in float32)
    soa[:, :len(s)] = s.T
    n_chunks = n_pad // width
    n_cpad = -(-n_chunks // width) * width
    boxes = np.full((6, n_cpad), 1e18)      # lo x, y, z, hi x, y, z of each chunk's spheres
    for i in range(n_chunks):
        c = s[i * width:(i + 1) * width]
        boxes[:3, i] = (c[:, :3] - c[:, 3:]).min(0)
        boxes[3:, i] = (c[:, :3] + c[:, 3:]).max(0)
    return np.concatenate([s.reshape(-1), soa.reshape(-1), boxes.reshape(-1)])


def bilinear_cells(m) -> np.ndarray:
    """A map (H, W, 3) in the layout the 8/16-wide kernels read (kernels/envmap.cl, env_cell).

    ((H + 1) W, 16) float32: cell (y0 + 1) W + x0 (y0 = -1 .. H - 1) holds the four
    texels a bilinear read at (x0, y0) mixes, RGB each (rows y0, y0 + 1 clamped to the
    map, columns x0, x0 + 1 wrapped), then 4 floats of padding: one 64-byte load per
    pixel. The values are the map's own, so the lookups equal the per-pixel kernels'.

    Examples
    --------
    >>> m = np.arange(2 * 4 * 3, dtype=np.float32).reshape(2, 4, 3)
    >>> c = bilinear_cells(m)
    >>> c.shape, c[4 + 3, :12].reshape(4, 3).tolist() == [m[0, 3].tolist(), m[0, 0].tolist(),
    ...                                                   m[1, 3].tolist(), m[1, 0].tolist()]
    ((12, 16), True)
    """
    m = np.asarray(m, np.float32)
    H, W = m.shape[:2]
    r0 = np.clip(np.arange(-1, H), 0, H - 1)
    r1 = np.clip(np.arange(0, H + 1), 0, H - 1)
    c0 = np.arange(W)
    c1 = (c0 + 1) % W
    out = np.zeros((H + 1, W, 16), np.float32)
    out[..., 0:3] = m[r0][:, c0]
    out[..., 3:6] = m[r0][:, c1]
    out[..., 6:9] = m[r1][:, c0]
    out[..., 9:12] = m[r1][:, c1]
    return out.reshape(-1, 16)


def _level_cells(levels, level_info):
    """Prefiltered levels (packed texels + (offset, w, h) each) as cells + cell offsets."""
    parts, info, off = [], [], 0
    for o, w, h in np.asarray(level_info, np.int64):
        parts.append(bilinear_cells(np.asarray(levels)[o:o + w * h].reshape(h, w, 3)))
        info.append((off, w, h))
        off += len(parts[-1])
    return np.concatenate(parts), np.asarray(info, np.int32)


class FusedKernel:
    """Fused ray cast + shade + display on the OpenCL device, buffers kept between frames.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.models import material_table
    >>> from pbrviz.render.shading import display_defines, light_table, view_constants
    >>> from pbrviz.render.visibility import gbuffer, scene_geometry
    >>> from pbrviz.scene.types import PointLight, Scene, Sphere
    >>> scene = Scene(objects=[Sphere()], lights=[PointLight(position=(0, 0, 5))], width=9, height=7)
    >>> m, geo = pbrviz.model("learnopengl"), scene_geometry(scene)
    >>> kw = dict(table=material_table(m, [scene.materials[n] for n in scene.material_names()]),
    ...           lights=light_table(scene), frame=view_constants(scene, scene.camera.position), model=m,
    ...           display_defines=display_defines(scene))
    >>> fk = FusedKernel()
    >>> rgb8, mask = fk.render(geo, scene.camera, 9, 7, **kw)
    >>> rgb8.shape, bool((mask == gbuffer(scene, backend="numpy").mask).all())   # the twin's coverage
    ((7, 9, 3), True)
    >>> rgb8[0, 0].tolist(), bool(rgb8[mask].max() > 0)   # black background, the lit sphere
    ([0, 0, 0], True)
    """

    def __init__(self, *, max_cached: int = 64):
        self._outputs = LRU(8)              # size -> the copy=False output arrays (a few sizes)
        self._handed = ArrayPool(keys=16)   # arrays handed out (copy=True outputs, copies, G-buffers)
        self._small = LRU(8 * max_cached)   # device tables by bytes, and what is made from big arrays
        self._tiles = LRU(max_cached)       # sphere tile lists by geometry, camera and size
        self.frames = 0
        self._dummies = None

    # ---- caches ---------------------------------------------------------------
    def _buf(self, a, dtype):
        """A read-only device buffer holding ``a``, shared by every frame with the same bytes."""
        import pyopencl as cl

        a = np.ascontiguousarray(a, dtype).reshape(-1)
        if a.size == 0:
            a = np.zeros(4, dtype)  # OpenCL buffers cannot be empty; the kernel never reads it
        return self._small.get_or_make(
            (a.dtype.str, a.tobytes()),
            lambda: cl.Buffer(get_context(), cl.mem_flags.READ_ONLY | cl.mem_flags.COPY_HOST_PTR, hostbuf=a))

    def _dummy(self, dtype):
        """A 4-element zero buffer for an argument the frame does not read (one per dtype)."""
        if self._dummies is None:
            self._dummies = {d: self._buf(np.zeros(4, d), d) for d in (np.float32, np.int32, np.uint8)}
        return self._dummies[dtype]

    def _cull_table(self, lights, cull: bool):
        """The culled pass's light columns (kernels/tiles.cl cull_light_table, made on
        the device once per light table) and their padded count; a dummy when not culling."""
        if not cull:
            return self._dummy(np.float32), np.int32(16)

        got = self._small.get_or_make(("cull", lights.tobytes()),
                                      lambda: cull_table_cl(self._buf(lights, np.float32), len(lights), keep=True))
        return got[0], np.int32(got[1])

    def _big_buf(self, a, dtype):
        """A read-only device buffer for a large array that is never changed in place (the
        environment's maps, the display tables): keyed by the array object, kept alive with it, no hashing of bytes."""
        import pyopencl as cl

        key = ("obj", id(a), dtype)
        got = self._small.get(key)
        if got is None or got[0] is not a:
            h = np.ascontiguousarray(a, dtype).reshape(-1)
            if h.size == 0:
                h = np.zeros(4, dtype)
            got = (a, cl.Buffer(get_context(), cl.mem_flags.READ_ONLY | cl.mem_flags.COPY_HOST_PTR, hostbuf=h))
            self._small.put(key, got)
        return got[1]

    def outputs(self, width_pad: int, height: int, rgba: bool = False):
        """(rgb (H, width_pad, 3) uint8, mask (H, width_pad) uint8, their device buffers), kept per size;
        ``rgba``: (rgba (H, width_pad, 4) uint8, an unused 4-byte mask, buffers)."""
        key = (id(get_context()), width_pad, height, bool(rgba))
        return self._outputs.get_or_make(key, lambda: tuple(_new_outputs(width_pad, height, rgba)))

    def _handoff(self, width_pad: int, height: int, rgba: bool):
        """Output arrays a ``copy=True`` frame hands out as they are (no copy), reused once
        nothing refers to them (:class:`pbrviz.cache.ArrayPool`; a copy cost 1-2 ms of a
        1024^2 frame)."""
        def make():
            entry = _new_outputs(width_pad, height, rgba)
            return (entry[0], entry[1]), entry

        return self._handed.get((id(get_context()), width_pad, height, bool(rgba)), make)

    def _sphere_tiles(self, spheres, camera, width, height):
        cam = (tuple(np.asarray(camera.position, float).ravel()), tuple(np.asarray(camera.focal_point, float).ravel()),
               tuple(np.asarray(camera.view_up, float).ravel()), float(camera.view_angle),
               bool(camera.parallel_projection), float(camera.parallel_scale))
        key = (np.ascontiguousarray(spheres).tobytes(), cam, width, height)
        return self._tiles.get_or_make(key, lambda: sphere_tiles(spheres, camera, width, height))

    def _cells(self, m, levels_info=None):
        """The cell layout of a map (or of packed levels), made once per array object."""
        key = ("cells", id(m))
        got = self._small.get(key)
        if got is None or got[0] is not m:
            cells = bilinear_cells(m) if levels_info is None else _level_cells(m, levels_info)
            got = (m, cells)
            self._small.put(key, got)
        return got[1]

    def _is_level0(self, E, levels, level_info) -> bool:
        """Whether prefiltered level 0 holds exactly the map E (its cells are then E's)."""
        key = ("level0", id(E), id(levels))
        got = self._small.get(key)
        if got is None or got[0] is not E or got[1] is not levels:
            o, w, h = (int(v) for v in np.asarray(level_info)[0])
            same = (o == 0 and (h, w) == E.shape[:2]
                    and np.array_equal(np.asarray(levels, np.float32)[:w * h].reshape(h, w, 3), np.asarray(E, np.float32)))
            got = (E, levels, same)
            self._small.put(key, got)
        return got[2]

    def _environment_args(self, env: FusedEnvironment | None):
        """frame_kernel's ibl_* arguments (placeholders when the frame has no environment);
        the maps go in their cell layout (:func:`bilinear_cells`)."""
        i32 = np.int32
        z, zi = self._dummy(np.float32), self._dummy(np.int32)
        if env is not None and env.light:
            T, irr = env.brdf_table, env.irradiance
            lv, li = self._cells(env.levels, env.level_info)
            light = (self._big_buf(lv, np.float32), self._buf(li, np.int32),
                     i32(len(li)), self._big_buf(T, np.float32), i32(T.shape[0]),
                     self._big_buf(self._cells(irr), np.float32), i32(irr.shape[1]), i32(irr.shape[0]),
                     self._buf(env.sh, np.float32))
        else:
            light = (z, zi, i32(0), z, i32(0), z, i32(0), i32(0), z)
        if env is None:
            return (*light, z, i32(0), i32(0), z, i32(0), i32(0))
        fr = self._buf(env.frame, np.float32)
        mode = (i32(env.irr_mode), i32(env.ms))
        if env.background:
            E = env.env
            if env.light and self._is_level0(E, env.levels, env.level_info):
                # the mirror level is the map itself (no reduction): one copy in the cache, not two
                bg = (light[0], i32(E.shape[1]), i32(E.shape[0]))
            else:
                bg = (self._big_buf(self._cells(E), np.float32), i32(E.shape[1]), i32(E.shape[0]))
        else:
            bg = (z, i32(0), i32(0))
        return (*light, fr, *mode, *bg)

    # ---- a frame --------------------------------------------------------------
    def render(self, geo, camera, width: int, height: int, *, table, lights, frame, model, display_defines,
               copy: bool = True, extra_defines: dict | None = None, rgba: bool = False,
               environment: FusedEnvironment | None = None, basis=None, shadow_offset: float | None = None,
               textures=None):
        """Draw one frame; returns rgb8 (H, W, 3) uint8 and mask (H, W) bool.

        ``rgba=True``: the kernel writes one RGBA8 stream (kernels/frame_out.h;
        alpha 255 covered, 0 background) and this returns rgba8 (H, W, 4) uint8
        (same colour bytes) and the mask read from its alpha.

        ``extra_defines``: e.g. ``{"FRAME_RAYS_ONLY": "1"}`` (the benchmark's
        visibility-only variant: normals as colours, no shading).

        ``environment``: the split sum and/or the environment background, a
        :class:`FusedEnvironment`.

        ``textures``: the scene's textured and emissive materials, a
        :class:`pbrviz.cl.fused_textures.FusedTextures` (kernels/frame_tex.h).

        ``copy=False`` returns views of the persistent output arrays, valid
        until the next frame of the same size (what an interactive loop wants).
        ``basis``: ``camera.basis()`` when the caller has it.

        ``render(...)`` is ``launch(prepare(...), copy=copy)``: a caller that draws
        the same frame again keeps the plan and launches it (see :meth:`prepare`).
        """
        return self.launch(self.prepare(geo, camera, width, height, table=table, lights=lights, frame=frame,
                                        model=model, display_defines=display_defines,
                                        extra_defines=extra_defines, rgba=rgba, environment=environment,
                                        basis=basis, shadow_offset=shadow_offset, textures=textures), copy=copy)

    def prepare(self, geo, camera, width: int, height: int, *, table, lights, frame, model, display_defines,
                extra_defines: dict | None = None, rgba: bool = False,
                environment: FusedEnvironment | None = None, basis=None,
                shadow_offset: float | None = None, textures=None, layered=None) -> FusedPlan:
        """Everything a frame's launch needs but its output buffers, arguments as :meth:`render`.

        ``shadow_offset``: where ``display_defines`` has ``SHADOWS=1``, how far the shadow
        rays start above their surface (:func:`pbrviz.render.shadows.shadow_offset`).
        ``layered``: (layer rows, tangent rules) of layered materials, ``table`` then their
        base rows (:mod:`pbrviz.render.layered`; no rule may need per-pixel tangents).

        The kernel (built or looked up by its defines), its launch size and its
        arguments, with the device buffers of the tables made or found by their
        bytes. A plan is valid while its inputs hold the same values and
        :func:`frame_knobs` is what it was then (the device, the program cache and
        the environment variables the build reads); :meth:`launch` draws it.
        pbrviz.render.Renderer keeps them per checked scene: a warm frame of an
        unchanged scene costs a launch (~0.15 ms of host work instead of ~1.2).
        """
        from pyopencl import cltypes

        vw = wide_width()
        groups_x = -(-width // vw)
        launch = grid_launch(groups_x, height, LOCAL_SIZE)
        lights = np.ascontiguousarray(lights, np.float32).reshape(-1, 16)
        fp64 = _has_fp64()
        tiles = (self._sphere_tiles(geo.spheres, camera, width, height)
                 if len(geo.spheres) >= SPHERE_TILE_MIN else None)
        defines = dict(model.cl_defines())
        defines.update(display_defines)
        if defines.pop("SHADOWS", "0") != "0" and len(lights):
            if shadow_offset is None:
                raise ValueError("a shadowed frame needs shadow_offset "
                                 "(pbrviz.render.shadows.shadow_offset of its geometry)")
            # shadow rays per lane (frame.cl frame_shadows); their offset is frame[11]
            defines.update(SHADOWS="1", SHADOW_MAX_LIGHTS=str(len(lights)))
            frame = np.append(np.asarray(frame, np.float64).reshape(-1)[:11], float(shadow_offset))
        defines.update({k: str(v) for k, v in geo.features.items()})
        defines.update(PBRVIZ_WIDTH=str(vw), PBRVIZ_FP64="1" if fp64 else "0", N_LIGHTS=str(len(lights)),
                       LIGHT_KINDS=str(light_kinds(lights)), SPHERE_TILES="1" if tiles is not None else "0")
        defines.update(sphere_light_defines(lights))
        if cull_lights(lights):  # a light list per work-item (kernels/frame_cull.h), not a light-count loop
            del defines["N_LIGHTS"]
            defines.update(CULL_LIGHTS="1", FRAME_CULL="1", LIGHT_LIST_SPACE="private",
                           FRAME_MAX_LIGHTS=str(len(lights)))
        if geo.mesh is not None:  # the BVH's stack size and far-t scale, as the ray caster has them
            rc = _raycast_defines(geo)
            defines.update(BVH_STACK_SIZE=rc["BVH_STACK_SIZE"], PBRVIZ_BVH_TFAR_SCALE=rc["PBRVIZ_BVH_TFAR_SCALE"])
        if rgba:
            defines["FRAME_RGBA8"] = "1"
        env = environment
        if env is not None and env.light:
            defines["ENV_LIGHT"] = "1"
        if env is not None and env.background:
            defines["ENV_BACKGROUND"] = "1"
        lut_defines, lut = display_lut_args(display_defines, frame)
        defines.update(lut_defines)
        if textures is not None:
            defines.update(textures.defines)
        if layered is not None:
            defines.update(layered_defines(model, layered[0], None))
        defines.update(extra_defines or {})
        kern = get_kernel(build_program("frame.cl", defines), "frame_kernel")

        fwd, right, up = camera.basis() if basis is None else basis
        parallel = bool(camera.parallel_projection)
        scale = float(camera.parallel_scale) if parallel else math.tan(math.radians(camera.view_angle) / 2.0)
        cam_d = np.concatenate([np.asarray(camera.position, np.float64).reshape(3), fwd, right, up,
                                [scale, width / height]])

        def f4(v):
            v = np.asarray(v, np.float64).reshape(3)
            return cltypes.make_float4(float(v[0]), float(v[1]), float(v[2]), 0.0)

        if tiles is not None:
            t_list, t_count, t_max, t_x = tiles
        else:
            t_list = t_count = None
            t_max, t_x = 1, 1
        if geo.mesh is not None:
            import pyopencl as cl

            nodes, tris, tri_n, tri_m = _mesh_buffers(cl, get_context(), geo.mesh)  # uploaded once per mesh
        else:
            nodes = tris = tri_n = self._dummy(np.float32)
            tri_m = self._dummy(np.int32)
        i32 = np.int32
        args = (f4(camera.position), f4(fwd), f4(right), f4(up), np.float32(scale), i32(parallel),
                i32(width), i32(height), i32(groups_x),
                i32(len(geo.spheres)), self._buf(shadow_spheres(geo.spheres, vw) if "SHADOWS" in defines
                                                 else geo.spheres, np.float32),
                self._buf(geo.sphere_material, np.int32),
                i32(len(geo.planes)), self._buf(geo.planes, np.float32), self._buf(geo.plane_material, np.int32),
                nodes, tris, tri_n, tri_m,
                self._buf(cam_d, np.float64 if fp64 else np.float32),
                *((self._buf(t_list, np.int32), self._buf(t_count, np.int32)) if t_list is not None
                  else (self._dummy(np.int32),) * 2), i32(t_max), i32(t_x),
                self._buf(frame, np.float32), self._buf(lights, np.float32), i32(len(lights)),
                self._buf(table, np.float32),
                self._dummy(np.int32), self._dummy(np.int32), i32(1),
                *self._cull_table(lights, defines.get("FRAME_CULL") == "1"))
        z = self._dummy(np.float32)   # FRAME_GBUFFER's outputs (gbuffer_launch passes its own)
        after = (*self._environment_args(env), self._big_buf(lut, np.uint32), z, z, self._dummy(np.int32), z)
        if textures is not None:   # frame_tex.h's tx_* arguments, after the G-buffer outputs
            after = after + (self._big_buf(textures.texels, np.float32), self._buf(textures.desc, np.int32),
                             self._buf(textures.levels, np.int32), self._buf(textures.mats, np.float32))
        if layered is not None:    # the layer rows and tangent rules, last (frame.cl's order)
            after = after + (self._buf(layered[0], np.float32), self._buf(layered[1], np.float32))
        return FusedPlan(kern, launch, args, after, width, height, groups_x * vw, bool(rgba))

    def launch(self, plan: FusedPlan, *, copy: bool = True, alpha_mask: bool = True):
        """Draw a frame :meth:`prepare` made: (rgb8 or rgba8, mask) as :meth:`render` returns them.

        ``alpha_mask=False``: an RGBA8 frame comes with None for its mask (reading it
        from the alpha channel is ~0.6 ms at 1024^2; a caller that may not need it
        reads ``rgba[..., 3] != 0`` itself, as :class:`pbrviz.render.RenderResult` does).
        """
        q = get_queue()
        width, height, width_pad, rgba = plan.width, plan.height, plan.width_pad, plan.rgba
        handoff = copy and width_pad == width     # no row padding to crop: hand the arrays out
        rgb, mask, b_rgb, b_mask = (self._handoff if handoff else self.outputs)(width_pad, height, rgba)
        enqueue_kept(plan.kernel, q, *plan.launch, (*plan.args, b_rgb, b_mask, *plan.after))
        read_back(q, ((b_rgb, rgb), (b_mask, mask)))   # visible in the host arrays (no copy on a CPU)
        self.frames += 1
        if handoff:
            return rgb, ((rgb[..., 3] != 0 if alpha_mask else None) if rgba else mask.view(bool))
        if rgba:
            img = rgb[:, :width]
            if copy or width_pad != width:
                img = self._copy_out(img) if copy else np.ascontiguousarray(img)
            return img, (img[..., 3] != 0 if alpha_mask else None)
        img, cov = rgb[:, :width], mask[:, :width]
        if copy or width_pad != width:
            return (np.ascontiguousarray(img) if not copy else self._copy_out(img)), \
                self._copy_out(cov.view(bool))
        return img, cov.view(bool)

    def gbuffer_launch(self, plan: FusedPlan) -> dict:
        """raycast.cl's G-buffer from a plan :meth:`prepare` made with
        ``FRAME_GBUFFER=1``: position, normal (H, W, 3) float32, material (H, W)
        int32 (-1 background) and depth (H, W) float32 (inf background), as
        :func:`pbrviz.cl.raycast.raycast_cl` returns them, written in place.
        The caller owns the arrays: they come from a pool per size and are
        written again only once nothing refers to them (fresh ones cost ~13 ms
        of page faults at 1024^2); cropped sizes are copies."""
        import pyopencl as cl

        q = get_queue()
        h, w, wp = plan.height, plan.width, plan.width_pad

        def make():
            out = dict(position=np.empty((h, wp, 3), np.float32), normal=np.empty((h, wp, 3), np.float32),
                       material=np.empty((h, wp), np.int32), depth=np.empty((h, wp), np.float32))
            f = cl.mem_flags.WRITE_ONLY | cl.mem_flags.USE_HOST_PTR
            return tuple(out.values()), (out, [cl.Buffer(get_context(), f, hostbuf=a) for a in out.values()])

        out, bufs = self._handed.get(("gbuffer", id(get_context()), wp, h), make)
        u8 = self._dummy(np.uint8)
        enqueue_kept(plan.kernel, q, *plan.launch, (*plan.args, u8, u8, *plan.after[:-4], *bufs))
        read_back(q, zip(bufs, out.values()))
        if wp != w:                                  # the row padding cropped
            return {k: np.ascontiguousarray(a[:, :w]) for k, a in out.items()}
        return dict(out)

    def _copy_out(self, src):
        """A copy of ``src`` that the caller owns (``copy=True``): into an array this
        renderer handed out before and that nothing refers to any more (no result, no
        view of it), else into a new one, from the same :class:`pbrviz.cache.ArrayPool` as
        the outputs. A new array costs page faults as the copy first touches it (~0.4 ms
        per MiB here: 1.5-5 ms of a 1024^2 frame)."""
        def make():
            out = np.empty(src.shape, src.dtype)
            return (out,), out

        out = self._handed.get(("copy", src.shape, src.dtype.str), make)
        np.copyto(out, src)
        return out


#: the model and display a G-buffer launch is built with: frame.cl needs one to
#: compile, FRAME_GBUFFER stops before shading (one binary per geometry, not per model)
_GBUFFER_MODEL = "learnopengl"
_GBUFFER_DISPLAY = {"TONEMAP": "TONEMAP_NONE", "ENCODING": "ENCODING_GAMMA"}
_gbuffer_kernels: dict = {}


def gbuffer_wide_cl(geo, camera, width: int, height: int, *, basis=None) -> dict:
    """:func:`pbrviz.cl.raycast.raycast_cl`'s G-buffer (same dict, same values, bit for
    bit) from the fused kernel's visibility, W pixels a work-item (frame.cl with
    ``FRAME_GBUFFER=1``): the scalar ray caster took ~21 ms for a 1024^2 spheres frame.

    Where :func:`fused_unsupported` would refuse (the bit-identity needs the
    inlined built-ins) the caller uses raycast_cl.

    Examples
    --------
    >>> from pbrviz.render.visibility import scene_geometry
    >>> from pbrviz.scene.types import Scene, Sphere
    >>> scene = Scene(objects=[Sphere()])
    >>> out = gbuffer_wide_cl(scene_geometry(scene), scene.camera, 64, 48)
    >>> out["position"].shape, out["material"].dtype.name
    ((48, 64, 3), 'int32')
    """
    fk = _gbuffer_kernels.get("fk")
    if fk is None:
        fk = _gbuffer_kernels["fk"] = FusedKernel()
    frame = np.zeros(11, np.float32)
    frame[9], frame[10] = 1.0, 1.0 / 2.2   # exposure, 1/gamma (render.shading.VIEW_*)
    plan = fk.prepare(geo, camera, width, height, table=np.zeros((1, 1), np.float32),
                      lights=np.zeros((0, 16), np.float32), frame=frame, model=get_model(_GBUFFER_MODEL),
                      display_defines=_GBUFFER_DISPLAY, extra_defines={"FRAME_GBUFFER": "1"}, basis=basis)
    return fk.gbuffer_launch(plan)
