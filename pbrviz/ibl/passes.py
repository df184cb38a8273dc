"""The environment's light on a G-buffer: a separate pass after direct lighting.

Lighting modes (:data:`IBL_MODES`):

``reference``     Monte Carlo integration of f_r L cos over the hemisphere, any model:
                  one BRDF sample (GGX visible normals, Heitz 2018, or cosine for the
                  diffuse lobe) and one environment sample (luminance x sin(theta) CDF)
                  per pair, balance heuristic (Veach & Guibas 1995), each sample's ray
                  traced through the scene's ``occluders`` (a blocked sample sees no
                  environment: contact shadows; :func:`pbrviz.render` always passes
                  them, and its direct light gets shadow rays too); ``samples``
                  stratified pairs per batch
                  (Hammersley points with per-pixel random shifts), ``batches``
                  independent batches (seeds). The value is the batches' mean; its
                  standard error is their spread / sqrt(batches) (defaults 16 x 32:
                  batch means are skewed, so few batches give too-wide z-scores;
                  constants.REFERENCE_BATCHES). Same seed, same image.
``split-sum``     prefiltered radiance x (F0 A + f90 B) + kD albedo / pi x irradiance
                  (Karis 2013; LearnOpenGL "Specular IBL"); ``irradiance="map"`` (direct
                  convolution) or ``"sh"`` (9 spherical harmonics, as VTK).
``split-sum-ms``  the split sum with Fdez-Aguera's (2019) multiple-scattering
                  compensation from the same table (Ess = A + B).
``vtk``           VTK's own IBL as VTK 9.7 computes it for ``pbr=True`` actors (its 512²
                  16-bit BRDF LUT, SH-9 irradiance, 5-level half-float prefiltered cube
                  read at level 4r, Fdez-Aguera multiple scattering, 0.96 diffuse):
                  :func:`pbrviz.ibl.vtk_model.vtk_environment_pass`, float64 NumPy on
                  both backends (a reproduction of VTK, not a kernel), the model's own
                  direct light added. Matches ``render_vtk`` within 2 levels.
``off``           no environment light (the background is still drawn).

Both backends run the same estimator with the same random numbers: the NumPy
twins in float64, the OpenCL kernels in float32.

The passes here know nothing of a frame: :func:`environment_pass` lights a
G-buffer (with a :class:`~pbrviz.ibl.lighting.Lighting`) and
:func:`fused_environment` prepares an environment for the fused kernel. The
frame's recipe (G-buffer or fused pass, direct light, this pass, the
composite, the result) is :class:`pbrviz.render.Renderer`'s.

Examples
--------
>>> import pbrviz
>>> from pbrviz.scene import builtin_scene
>>> res = pbrviz.render(builtin_scene("furnace"), size=16, backend="numpy", ibl="split-sum")  # doctest: +SKIP
>>> from pbrviz.render.visibility import gbuffer                                             # doctest: +SKIP
>>> scene = builtin_scene("furnace")                                                        # doctest: +SKIP
>>> ep = environment_pass(gbuffer(scene, width=16, height=16), scene, pbrviz.model("filament"),
...                       Lighting(mode="reference", samples=8, batches=4))                 # doctest: +SKIP
>>> ep.stderr.shape                                                                         # doctest: +SKIP
(16, 16, 3)
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..models import BRDFModel, material_table
from . import ibl_layer_np, ibl_np
from .lighting import IBL_MODES, IRRADIANCE_MODES, NO_ENVIRONMENT, Lighting
from .precompute import IBLData, prepare
from .table import brdf_table, table_model, TABLE_SIZE
from ..cl import ibl as clibl
from ..cl.fused import FusedEnvironment
from ..cl.ibl import background_cl
from ..envmap_np import env_lookup
from .vtk_model import vtk_environment_pass
from .reference import reference_frame

__all__ = ["IBL_MODES", "IRRADIANCE_MODES", "Lighting", "EnvironmentPass", "environment_pass",
           "fused_environment", "batch_seed", "reference_numpy", "camera_row"]


@dataclass
class EnvironmentPass:
    """What the environment adds to a frame.

    linear : (H, W, 3) float64, covered pixels' reflected environment light (0 elsewhere)
    background : (H, W, 3) float64 or None, the environment through background pixels
    stderr : (H, W, 3) or None, the reference's per-pixel standard error
    timings : seconds: ``precompute`` (cache hits are cheap), ``shading``, ``background``

    Examples
    --------
    >>> black = EnvironmentPass(linear=np.zeros((6, 8, 3)), background=None)
    >>> black.linear.shape, black.background is None, black.timings   # nothing behind, no timings
    ((6, 8, 3), True, {})
    """

    linear: np.ndarray
    background: np.ndarray | None
    stderr: np.ndarray | None = None
    timings: dict = field(default_factory=dict)
    data: IBLData | None = None


def batch_seed(seed: int, batch: int) -> int:
    """The 32-bit seed of batch ``batch`` of a run seeded ``seed``.

    Examples
    --------
    >>> batch_seed(0, 1) == batch_seed(0, 1), batch_seed(0, 0) != batch_seed(0, 1)   # fixed; per batch
    (True, True)
    >>> 0 <= batch_seed(7, 3) < 2 ** 32
    True
    """
    return int(ibl_np.pcg_hash(np.uint32((int(seed) * 1000003 + int(batch)) & 0xFFFFFFFF)))


def camera_row(camera, width, height) -> np.ndarray:
    """position, forward, right, up, tan(view angle / 2), aspect, parallel (15 floats).

    Examples
    --------
    >>> from pbrviz.scene.types import Camera
    >>> row = camera_row(Camera(position=(0, 0, 10), view_angle=90.0), 8, 4)
    >>> row[3:6].tolist(), row[12:].round(12).tolist()   # looks down -z; tan(45 deg) = 1, aspect 2
    ([0.0, 0.0, -1.0], [1.0, 2.0, 0.0])
    """
    fwd, right, up = camera.basis()
    t = np.tan(np.radians(camera.view_angle) / 2.0)
    return np.concatenate([np.asarray(camera.position, float), fwd, right, up,
                           [t, width / height, 1.0 if camera.parallel_projection else 0.0]])


def reference_numpy(P, N, cam, params, data: IBLData, model: BRDFModel, *, seed: int, samples: int,
                    pixel_index=None, chunk: int = 1 << 16, occluders=None, layered=None):
    """One batch of the reference in float64: the kernel's estimator point for point. (M, 3).

    ``occluders``: the scene's (:func:`pbrviz.render.shadows.scene_occluders`); a sample
    whose ray from P + ``occluders.offset`` N meets them sees no environment (None:
    nothing blocks). ``layered``: (layer rows (M, LAYER_STRIDE), tangents (M, 3)) of
    layered materials, ``params`` their base rows (kernels/ibl_layer.cl's estimator).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.models import Material, material_params
    >>> from pbrviz.ibl.precompute import prepare
    >>> m = pbrviz.model("exact")
    >>> data = prepare(Environment(map="uniform", resolution=8), m, backend="numpy", split_sum=False,
    ...                use_cache=False)
    >>> params = np.tile(material_params(m, Material(base_color=1.0, metallic=1.0, roughness=0.5)), (2, 1))
    >>> P, N = np.zeros((2, 3)), np.array([[0.0, 0.0, 1.0]] * 2)
    >>> est = reference_numpy(P, N, (0.0, 0.0, 5.0), params, data, m, seed=batch_seed(0, 0), samples=64)
    >>> est.shape, bool(((est > 0.8) & (est < 1.0)).all())   # white furnace: single scattering loses a little
    ((2, 3), True)
    """
    M = len(P)
    V = np.asarray(cam, float) - P
    V = V / np.linalg.norm(V, axis=-1, keepdims=True)
    px = np.arange(M, dtype=np.uint32) if pixel_index is None else np.asarray(pixel_index, np.uint32)
    s = [ibl_np.rand_u01(np.uint32(seed), px, np.uint32(d)) for d in range(5)]
    k = np.arange(samples)
    a = (k + 0.5) / samples
    b = ibl_np.radical_inverse2(k.astype(np.uint32))
    g = (k * 0.6180339887498949) % 1.0
    H, W = data.env.shape[:2]
    acc = np.zeros((M, 3))
    per = max(1, chunk // max(samples, 1))
    for s0 in range(0, M, per):
        sl = slice(s0, s0 + per)
        m = len(P[sl])

        def u(base, shift):
            x = base[None, :] + shift[sl][:, None]
            return x - np.floor(x)

        occ = None
        if occluders is not None:
            ro = np.broadcast_to((P[sl] + occluders.offset * N[sl])[:, None], (m, samples, 3))

            def occ(l, ro=ro):
                return occluders.unoccluded(ro.reshape(-1, 3), np.asarray(l).reshape(-1, 3), np.inf)
        us = (u(a, s[0]), u(b, s[1]), u(g, s[2]), u(a, s[3]), u(b, s[4]))
        if layered is None:
            est = ibl_np.ibl_reference_estimate(
                N[sl][:, None], V[sl][:, None], params[sl][:, None], data.env, W, H, data.frame,
                data.cdf_marg, data.cdf_cond, data.env_sampling, *us, occ, model)
        else:
            est = ibl_layer_np.ibl_reference_layered(
                N[sl][:, None], V[sl][:, None], np.asarray(layered[1])[sl][:, None], params[sl][:, None],
                np.asarray(layered[0])[sl][:, None], data.env, W, H, data.frame, data.cdf_marg, data.cdf_cond,
                data.env_sampling, *us, occ, model)
        acc[sl] = est.reshape(m, samples, 3).mean(axis=1)
    return acc


def environment_pass(gb, scene, model: BRDFModel, lighting: Lighting | str = "split-sum", *,
                     backend: str = "opencl", data: IBLData | None = None,
                     table_size: int | None = None, table=None, client=None, progress=None,
                     occluders=None, layered=None) -> EnvironmentPass:
    """The environment's contribution to a G-buffer and its background (see the module docstring).

    Parameters
    ----------
    gb : GBuffer
    scene : Scene, with ``scene.environment`` set
    model : BRDFModel
    lighting : Lighting or str
        The mode and the reference's samples, batches and seed, the split sum's
        irradiance; a mode name is ``Lighting(mode=name)``. Without a mode, the
        default for ``model`` (:meth:`Lighting.resolve`).
    backend : "opencl" | "numpy"
    data : IBLData, optional — precomputed data to reuse (else :func:`prepare`, cached)
    table_size : int, optional — the BRDF table's size (default: the table's own)
    table : (M, MAT_STRIDE) array, optional — the material rows ``gb.material_id`` indexes
        (default: the scene's materials in ``scene.material_names()`` order; the material
        pass of textured scenes gives one row per pixel)
    client : distributed.Client, optional — ``reference`` on OpenCL: its tiles run as this
        client's tasks (:mod:`pbrviz.ibl.reference`; the same bytes as without one)
    progress : callable, optional — ``progress(done, total, label)`` per reference tile
    occluders : optional — the scene's geometry for the reference's samples
        (:func:`pbrviz.render.shadows.scene_occluders`, as :func:`pbrviz.render` passes
        it): a blocked sample sees no environment. None: nothing blocks.
    layered : optional — (layer rows (M, LAYER_STRIDE), tangents (H, W, 3)) of layered
        materials, ``table`` then their base rows (:func:`pbrviz.models.layered_params`,
        the tangents by :mod:`pbrviz.render.layered`'s rules): the reference and the split
        sum of kernels/ibl_layer.cl (``vtk`` is refused: VTK's IBL is the base lobe's).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.models import Material
    >>> from pbrviz.render.visibility import gbuffer
    >>> from pbrviz.scene.types import Scene, Sphere
    >>> scene = Scene(objects=[Sphere()], materials={"default": Material(base_color=1.0, roughness=1.0)},
    ...               width=9, height=7, environment=Environment(map="uniform", resolution=8))
    >>> gb = gbuffer(scene, backend="numpy")
    >>> env = environment_pass(gb, scene, pbrviz.model("exact"), "split-sum", backend="numpy")
    >>> env.background[0, 0].tolist()   # the uniform map (radiance 1) behind the sphere
    [1.0, 1.0, 1.0]
    >>> bool(0.9 < env.linear[3, 4, 0] <= 1.0)   # a white surface in a furnace: about 1, never more
    True
    """
    env = scene.environment
    if env is None:
        raise ValueError(NO_ENVIRONMENT)
    if isinstance(lighting, str):
        lighting = Lighting(mode=lighting)
    elif not isinstance(lighting, Lighting):
        raise ValueError(f"lighting must be a pbrviz.ibl.Lighting or one of {', '.join(IBL_MODES)}, "
                         f"got {lighting!r}")
    lighting = lighting.resolve(environment=True, model=model)
    mode = lighting.mode
    if backend not in ("opencl", "numpy"):
        raise ValueError(f"backend must be 'opencl' or 'numpy', got {backend!r}")
    if client is not None and (mode != "reference" or backend != "opencl"):   # the only pass with tasks
        raise ValueError(f"client= runs the Monte Carlo reference on OpenCL workers (ibl='reference', "
                         f"backend='opencl'), got ibl={mode!r}, backend={backend!r}")
    if layered is not None and mode == "vtk":
        raise ValueError("ibl='vtk' reproduces VTK's IBL of the base lobe only; layered materials take "
                         "ibl='reference', 'split-sum', 'split-sum-ms' or 'off'")
    split = lighting.split_sum
    if split:
        table_model(model)  # a clear error for Phong-type models before any work
    H, W = gb.shape
    timings = {}
    if mode == "vtk":     # VTK's IBL reproduced in float64 (pure NumPy: no VTK needed)
        t0 = time.perf_counter()
        lin, bg = vtk_environment_pass(gb, scene)
        timings["shading"] = time.perf_counter() - t0
        lin = np.where((np.asarray(gb.material_id) >= 0)[..., None], lin, 0.0)
        return EnvironmentPass(np.asarray(lin, np.float64).reshape(H, W, 3),
                               None if bg is None else np.asarray(bg, np.float64).reshape(H, W, 3),
                               None, timings, data)
    t0 = time.perf_counter()
    if data is None or (split and data.levels is None):
        data = prepare(env, model, backend=backend, split_sum=split)
    T = None
    if split:
        T = brdf_table(model, size=table_size or TABLE_SIZE)
    timings["precompute"] = time.perf_counter() - t0

    samples, batches, seed = lighting.samples, lighting.batches, lighting.seed
    occ = occluders if mode == "reference" else None
    mats = [scene.materials[n] for n in scene.material_names()]
    mt = material_table(model, mats) if table is None else np.asarray(table, np.float64)
    ids = gb.material_id.reshape(-1)
    cov = ids >= 0
    lin = np.zeros((H * W, 3))
    stderr = None
    t0 = time.perf_counter()
    if mode == "off" or not cov.any():
        pass
    elif backend == "opencl":
        if mode == "reference":   # tile by tile, here or as Dask tasks: the same bytes
            lin, stderr = reference_frame(gb, mt, model, data, lighting, client=client, progress=progress,
                                          occluders=occ, layered=layered)
        elif layered is not None:
            lin = clibl.split_sum_layered_cl(gb, np.asarray(layered[1]).reshape(-1, 3), mt, layered[0], model,
                                             data, np.asarray(T, np.float32),
                                             **lighting.kernel_flags()).astype(np.float64)
        else:
            lin = clibl.split_sum_cl(gb, mt, model, data, T, **lighting.kernel_flags()).astype(np.float64)
    else:
        P = np.asarray(gb.position, np.float64).reshape(-1, 3)[cov]
        Nn = np.asarray(gb.normal, np.float64).reshape(-1, 3)[cov]
        prm = mt[ids[cov]]
        lay = None
        if layered is not None:   # each pixel's layer row and tangent
            lay = (np.asarray(layered[0], np.float64)[ids[cov]],
                   np.asarray(layered[1], np.float64).reshape(-1, 3)[cov])
        if mode == "reference":
            idx = np.flatnonzero(cov)
            runs = np.stack([reference_numpy(P, Nn, gb.camera_position, prm, data, model,
                                             seed=batch_seed(seed, k), samples=samples,
                                             pixel_index=idx, occluders=occ, layered=lay)
                             for k in range(batches)])
            lin[cov] = runs.mean(axis=0)
            se = np.zeros((H * W, 3))
            se[cov] = runs.std(axis=0, ddof=1) / np.sqrt(batches)
            stderr = se.reshape(H, W, 3)
        else:
            V = np.asarray(gb.camera_position, float) - P
            V = V / np.linalg.norm(V, axis=-1, keepdims=True)
            flags = lighting.kernel_flags()
            args = (data.levels, data.level_info, data.n_levels, T, T.shape[0], data.irradiance,
                    data.irradiance.shape[1], data.irradiance.shape[0], data.sh, data.frame,
                    flags["irr_mode"], flags["ms"], model)
            if lay is None:
                lin[cov] = ibl_np.ibl_split_sum(Nn, V, prm, *args)
            else:
                lin[cov] = ibl_layer_np.ibl_split_sum_layered(Nn, V, lay[1], prm, lay[0], *args)
    timings["shading"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    bg = None
    if env.background and (~cov).any():
        eh, ew = data.env.shape[:2]
        if backend == "opencl":
            bg = background_cl(gb.material_id, camera_row(scene.camera, W, H), data).astype(np.float64)
        else:
            _, d = scene.camera.rays(W, H)
            bg = np.zeros((H * W, 3))
            bg[~cov] = env_lookup(data.env, ew, eh, data.frame, d.reshape(-1, 3)[~cov])
        bg = bg.reshape(H, W, 3)
    timings["background"] = time.perf_counter() - t0
    return EnvironmentPass(lin.reshape(H, W, 3), bg, stderr, timings, data)


def fused_environment(env, model: BRDFModel, *, split_sum: bool):
    """The fused kernel's environment for ``model``: a :class:`pbrviz.cl.fused.FusedEnvironment`
    with the map and its frame and, with ``split_sum``, the prefiltered levels, the
    irradiance map, its SH-9 and the BRDF table (:func:`prepare`, cached on disk).

    Its flags (``background``, ``irr_mode``, ``ms``) are left at their defaults: the
    caller sets them from the environment and :meth:`Lighting.kernel_flags`
    (``dataclasses.replace``), so one preparation serves every flag.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> fe = fused_environment(Environment(map="uniform", resolution=8), pbrviz.model("exact"), split_sum=False)
    >>> fe.env.shape, fe.frame.dtype.name, fe.light   # the map (H, 2H, 3); no split-sum tables
    ((8, 16, 3), 'float32', False)
    """
    data = prepare(env, model, backend="opencl", split_sum=split_sum)
    arrays = {}
    if split_sum:
        arrays = dict(levels=data.levels, level_info=np.asarray(data.level_info, np.int32),
                      brdf_table=np.asarray(brdf_table(model, size=TABLE_SIZE), np.float32),
                      irradiance=data.irradiance, sh=data.sh)
    return FusedEnvironment(frame=np.asarray(data.frame, np.float32), env=data.env, light=bool(split_sum),
                            **arrays)
