"""The environment's light on a G-buffer: a separate pass after direct lighting.

Lighting modes (:data:`IBL_MODES`):

``reference``     Monte Carlo integration of f_r L cos over the hemisphere, any model:
                  one BRDF sample (GGX visible normals, Heitz 2018, or cosine for the
                  diffuse lobe) and one environment sample (luminance x sin(theta) CDF)
                  per pair, balance heuristic; ``samples`` stratified pairs per batch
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

Examples
--------
>>> import pbrviz
>>> from pbrviz.scene import builtin_scene
>>> res = pbrviz.render(builtin_scene("furnace"), size=16, backend="numpy", ibl="split-sum")  # doctest: +SKIP
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..constants import REFERENCE_BATCHES, REFERENCE_SAMPLES
from ..models import BRDFModel, material_table
from . import ibl_np
from .precompute import IBLData, prepare
from .table import brdf_table, table_model

__all__ = ["IBL_MODES", "IRRADIANCE_MODES", "EnvironmentPass", "environment_pass", "batch_seed",
           "reference_numpy", "camera_row", "composite", "render_environment"]

IBL_MODES = ("split-sum", "split-sum-ms", "reference", "vtk", "off")
IRRADIANCE_MODES = ("map", "sh")


@dataclass
class EnvironmentPass:
    """What the environment adds to a frame.

    linear : (H, W, 3) float64, covered pixels' reflected environment light (0 elsewhere)
    background : (H, W, 3) float64 or None, the environment through background pixels
    stderr : (H, W, 3) or None, the reference's per-pixel standard error
    timings : seconds: ``precompute`` (cache hits are cheap), ``shading``, ``background``
    """

    linear: np.ndarray
    background: np.ndarray | None
    stderr: np.ndarray | None = None
    timings: dict = field(default_factory=dict)
    data: IBLData | None = None


def batch_seed(seed: int, batch: int) -> int:
    """The 32-bit seed of batch ``batch`` of a run seeded ``seed``."""
    return int(ibl_np.pcg_hash(np.uint32((int(seed) * 1000003 + int(batch)) & 0xFFFFFFFF)))


def camera_row(camera, width, height) -> np.ndarray:
    """position, forward, right, up, tan(view angle / 2), aspect, parallel (15 floats)."""
    fwd, right, up = camera.basis()
    t = np.tan(np.radians(camera.view_angle) / 2.0)
    return np.concatenate([np.asarray(camera.position, float), fwd, right, up,
                           [t, width / height, 1.0 if camera.parallel_projection else 0.0]])


def reference_numpy(P, N, cam, params, data: IBLData, model: BRDFModel, *, seed: int, samples: int,
                    pixel_index=None, chunk: int = 1 << 16):
    """One batch of the reference in float64: the kernel's estimator point for point. (M, 3)."""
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

        est = ibl_np.ibl_reference_estimate(
            N[sl][:, None], V[sl][:, None], params[sl][:, None], data.env, W, H, data.frame,
            data.cdf_marg, data.cdf_cond, data.env_sampling, u(a, s[0]), u(b, s[1]), u(g, s[2]),
            u(a, s[3]), u(b, s[4]), model)
        acc[sl] = est.reshape(m, samples, 3).mean(axis=1)
    return acc


def environment_pass(gb, scene, model: BRDFModel, *, mode: str = "split-sum", backend: str = "opencl",
                     samples: int = REFERENCE_SAMPLES, batches: int = REFERENCE_BATCHES, seed: int = 0,
                     irradiance: str = "map",
                     data: IBLData | None = None, table_size: int | None = None) -> EnvironmentPass:
    """The environment's contribution to a G-buffer and its background (see the module docstring).

    Parameters
    ----------
    gb : GBuffer
    scene : Scene, with ``scene.environment`` set
    model : BRDFModel
    mode : one of :data:`IBL_MODES`
    backend : "opencl" | "numpy"
    samples, batches, seed : the reference's sample pairs per batch, batches, seed
    irradiance : "map" | "sh" (split sum only)
    data : IBLData, optional — precomputed data to reuse (else :func:`prepare`, cached)
    """
    env = scene.environment
    if env is None:
        raise ValueError("the scene has no environment: add an [environment] table or "
                         "scene.environment = pbrviz.scene.Environment(...)")
    if mode not in IBL_MODES:
        raise ValueError(f"ibl mode must be one of {', '.join(IBL_MODES)}, got {mode!r}")
    if irradiance not in IRRADIANCE_MODES:
        raise ValueError(f"irradiance must be one of {', '.join(IRRADIANCE_MODES)}, got {irradiance!r}")
    if backend not in ("opencl", "numpy"):
        raise ValueError(f"backend must be 'opencl' or 'numpy', got {backend!r}")
    for name, v, lo in (("samples", samples, 1), ("batches", batches, 2)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    split = mode in ("split-sum", "split-sum-ms")
    if split:
        table_model(model)  # a clear error for Phong-type models before any work
    H, W = gb.shape
    timings = {}
    if mode == "vtk":     # VTK's IBL reproduced in float64 (pure NumPy: no VTK needed)
        from .vtk_model import vtk_environment_pass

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
        from .table import TABLE_SIZE

        T = brdf_table(model, size=table_size or TABLE_SIZE)
    timings["precompute"] = time.perf_counter() - t0

    mats = [scene.materials[n] for n in scene.material_names()]
    mt = material_table(model, mats)
    ids = gb.material_id.reshape(-1)
    cov = ids >= 0
    lin = np.zeros((H * W, 3))
    stderr = None
    t0 = time.perf_counter()
    if mode == "off" or not cov.any():
        pass
    elif backend == "opencl":
        from ..cl import ibl as clibl

        if mode == "reference":
            runs = np.stack([clibl.reference_cl(gb, mt, model, data, seed=batch_seed(seed, k),
                                                samples=samples) for k in range(batches)])
            lin = runs.mean(axis=0).astype(np.float64)
            stderr = (runs.std(axis=0, ddof=1) / np.sqrt(batches)).reshape(H, W, 3)
        else:
            lin = clibl.split_sum_cl(gb, mt, model, data, T, irradiance=irradiance,
                                     ms=mode == "split-sum-ms").astype(np.float64)
    else:
        P = np.asarray(gb.position, np.float64).reshape(-1, 3)[cov]
        Nn = np.asarray(gb.normal, np.float64).reshape(-1, 3)[cov]
        prm = mt[ids[cov]]
        if mode == "reference":
            idx = np.flatnonzero(cov)
            runs = np.stack([reference_numpy(P, Nn, gb.camera_position, prm, data, model,
                                             seed=batch_seed(seed, k), samples=samples,
                                             pixel_index=idx) for k in range(batches)])
            lin[cov] = runs.mean(axis=0)
            se = np.zeros((H * W, 3))
            se[cov] = runs.std(axis=0, ddof=1) / np.sqrt(batches)
            stderr = se.reshape(H, W, 3)
        else:
            V = np.asarray(gb.camera_position, float) - P
            V = V / np.linalg.norm(V, axis=-1, keepdims=True)
            lin[cov] = ibl_np.ibl_split_sum(
                Nn, V, prm, data.levels, data.level_info, data.n_levels, T, T.shape[0],
                data.irradiance, data.irradiance.shape[1], data.irradiance.shape[0], data.sh,
                data.frame, 1 if irradiance == "sh" else 0, 1 if mode == "split-sum-ms" else 0, model)
    timings["shading"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    bg = None
    if env.background and (~cov).any():
        eh, ew = data.env.shape[:2]
        if backend == "opencl":
            from ..cl.ibl import background_cl

            bg = background_cl(gb.material_id, camera_row(scene.camera, W, H), data).astype(np.float64)
        else:
            from ..envmap_np import env_lookup

            _, d = scene.camera.rays(W, H)
            bg = np.zeros((H * W, 3))
            bg[~cov] = env_lookup(data.env, ew, eh, data.frame, d.reshape(-1, 3)[~cov])
        bg = bg.reshape(H, W, 3)
    timings["background"] = time.perf_counter() - t0
    return EnvironmentPass(lin.reshape(H, W, 3), bg, stderr, timings, data)


def composite(direct_linear, env_pass: EnvironmentPass, gb, scene, *, model: BRDFModel | None = None,
              backend: str = "numpy"):
    """Direct light + environment light, the environment behind, displayed (linear, rgb8).

    ``backend="opencl"`` (with ``model``; scenes without shadows): the sum in float32 and
    the display by the device's wide display kernel, the fused frame's operations, so the
    G-buffer path gives the fused path's bytes; else the sum and display in float64.
    """
    from ..render import shade_np
    from ..render.shading import display_defines, frame_constants, light_table
    from ..tiles import cull_lights

    cov = gb.material_id >= 0
    frame = frame_constants(scene, gb.camera_position)
    if backend == "opencl" and model is not None and not scene.shadows:
        from ..cl.shade import display_wide_cl

        lin = np.asarray(direct_linear, np.float32) + np.asarray(env_pass.linear, np.float32)
        if env_pass.background is not None:
            lin = np.where(cov[..., None], lin, np.asarray(env_pass.background, np.float32))
        lights = light_table(scene)
        rgb8 = np.array(display_wide_cl(lin, frame, model, display_defines(scene), lights,
                                        cull=cull_lights(lights)))   # as shade() chose
        if env_pass.background is None:
            rgb8[~cov] = shade_np.quantize8(frame[6:9])
        return lin, rgb8
    lin = np.asarray(direct_linear, np.float64) + env_pass.linear
    disp = shade_np.display_color(lin, frame[9], frame[10], scene.display)
    rgb8 = shade_np.quantize8(disp)
    if env_pass.background is not None:
        lin = np.where(cov[..., None], lin, env_pass.background)
        rgb8 = np.where(cov[..., None], rgb8,
                        shade_np.quantize8(shade_np.display_color(env_pass.background, frame[9],
                                                                  frame[10], scene.display)))
    else:
        rgb8[~cov] = shade_np.quantize8(frame[6:9])
    return lin.astype(np.float32), rgb8.astype(np.uint8)


def render_environment(renderer, scene, m, backend, wh, t0, *, ibl=None, samples=REFERENCE_SAMPLES,
                       batches=REFERENCE_BATCHES, seed=0,
                       irradiance="map"):
    """A frame with an environment: G-buffer, direct light, the environment pass, composite.

    Called by :meth:`pbrviz.render.api.Renderer.render`; returns its RenderResult.
    """
    from ..render.api import RenderResult

    lin, img, gb, t1 = renderer._render_gbuffer(scene, m, backend, wh, t0)
    # the split sum is microfacet-only: other models are lit by the reference
    mode = ibl or ("split-sum" if m.kind == "microfacet" else "reference")
    ep = environment_pass(gb, scene, m, mode=mode, backend=backend, samples=samples, batches=batches,
                          seed=seed, irradiance=irradiance)
    lin, img = composite(lin, ep, gb, scene, model=m, backend=backend)
    t2 = time.perf_counter()
    res = RenderResult(lin, img, gb.mask.copy(),
                       {"visibility": t1 - t0, "shading": t2 - t1, "total": t2 - t0,
                        **{f"ibl_{k}": v for k, v in ep.timings.items()}},
                       gb, m.name, backend, scene.name)
    res.stderr = ep.stderr
    res.metadata["ibl"] = (f"reference ({samples} x {batches} samples, seed {seed})"
                           if mode == "reference" else mode)
    return res
