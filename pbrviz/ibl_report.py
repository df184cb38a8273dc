"""How far each IBL path is from the Monte Carlo ground truth, measured.

It sits above :mod:`pbrviz.render` and :mod:`pbrviz.ibl`: whole frames (a
G-buffer, direct light, the environment passes, the composite) compared.

:func:`compare_paths` renders one scene with the reference (long run) and
every approximation on the same G-buffer and reports ΔE2000 of the displayed
images (colour-science, :func:`pbrviz.crosscheck.delta_e_2000`) and the
relative error of linear radiance over the covered pixels.
:func:`split_sum_error_grid` measures the split sum against the reference
over roughness x view angle on a synthetic G-buffer (normals spread over the
sphere), which is the split sum's own approximation error (n = v = r and the
factorisation) plus its table / prefilter discretisation.

The reference integrates the BRDF the split sum approximates: the model with
the table's G (:func:`pbrviz.ibl.table.table_model`). For ``learnopengl`` that
is its IBL Schlick-GGX k = r^2 / 2; its direct-light k = (r + 1)^2 / 8 is a
different, much darker BRDF at grazing angles (0.34 instead of 0.66 for a
white metal of roughness 0.5 at mu = 0.1 in a uniform environment).

Examples
--------
>>> from pbrviz.ibl_report import compare_paths
>>> rep = compare_paths("spheres-studio", size=32, samples=16, batches=4)   # doctest: +SKIP
>>> sorted(rep.stats)                                                       # doctest: +SKIP
['split-sum', 'split-sum-ms', 'split-sum-sh']
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .crosscheck import delta_e_2000
from .ibl import Lighting
from .ibl.passes import environment_pass
from .ibl.table import table_model
from .models import Material
from .render.api import parse_size
from .render.gbuffer import GBuffer
from .render.shading import composite, shade
from .render.visibility import gbuffer
from .scene import Scene
import pbrviz
from .render.shadows import scene_occluders

__all__ = ["PathReport", "compare_paths", "split_sum_error_grid", "error_stats"]


@dataclass
class PathReport:
    """What :func:`compare_paths` measured: the images, linear radiance and ΔE2000 maps per
    path (``"reference"`` among the images), their :func:`error_stats`, and timings.

    Examples
    --------
    >>> import numpy as np
    >>> r = PathReport("s", "filament", (1, 1), images={}, linear={}, delta_e={}, stats={})
    >>> r.timings, r.mask is None              # filled in by compare_paths
    ({}, True)
    """

    scene: str
    model: str
    size: tuple
    images: dict                 # name -> rgb8 (H, W, 3)
    linear: dict                 # name -> linear (H, W, 3)
    delta_e: dict                # name -> ΔE2000 map vs the reference (H, W)
    stats: dict                  # name -> {"dE_p50", "dE_p99", "dE_max", "rel_mean", ...}
    reference_stderr: np.ndarray | None = None
    timings: dict = field(default_factory=dict)
    mask: np.ndarray | None = None


def error_stats(dE, lin, ref, mask) -> dict:
    """Percentiles of the ΔE2000 map ``dE`` and of the relative radiance error
    sum|lin - ref| / sum ref over the pixels of ``mask``.

    Examples
    --------
    >>> import numpy as np
    >>> dE = np.array([[0.0, 1.0], [2.0, 3.0]])
    >>> lin, ref = np.ones((2, 2, 3)), np.ones((2, 2, 3))
    >>> lin[0, 1] *= 1.5                                  # one pixel 50 % too bright
    >>> mask = np.array([[True, True], [False, True]])   # pixel (1, 0) not covered
    >>> s = error_stats(dE, lin, ref, mask)
    >>> s["pixels"], s["dE_max"], s["dE_p50"], round(s["rel_mean"], 6)   # rel: (0 + 0.5 + 0) / 3
    (3, 3.0, 1.0, 0.166667)
    """
    m = mask
    d = dE[m]
    rel = np.abs(lin[m] - ref[m]).sum(-1) / np.maximum(ref[m].sum(-1), 1e-6)
    return {"dE_p50": float(np.percentile(d, 50)), "dE_p99": float(np.percentile(d, 99)),
            "dE_max": float(d.max()), "dE_mean": float(d.mean()),
            "rel_mean": float(rel.mean()), "rel_p99": float(np.percentile(rel, 99)),
            "pixels": int(m.sum())}


def _reference_model(m):
    """The BRDF the split sum approximates: the model with the table's G (LearnOpenGL's IBL
    k = r^2 / 2, the exact denominator; pbrviz.ibl.table.table_model); Phong types as they are."""
    return table_model(m) if m.kind == "microfacet" else m


def compare_paths(scene="spheres-studio", *, model=None, size=128, samples=256, batches=8, seed=0,
                  backend="opencl", paths=("split-sum", "split-sum-ms", "split-sum-sh"),
                  direct_light: bool = False) -> PathReport:
    """The reference and each approximation on one G-buffer, with ΔE2000 maps against it.

    ``paths``: ``split-sum``, ``split-sum-ms`` (compensated), ``split-sum-sh``
    (SH-9 irradiance). Only the environment lights the scene unless
    ``direct_light``.

    Examples
    --------
    A scene object works as its name does; here spheres-studio on a 32-row map (the NumPy
    prefilter of its own 256-row map takes ~10 s):

    >>> import dataclasses
    >>> sc = pbrviz.load_scene("spheres-studio")
    >>> sc = dataclasses.replace(sc, environment=sc.environment.replace(resolution=32))
    >>> rep = compare_paths(sc, size=8, samples=8, batches=2, backend="numpy", paths=("split-sum",))
    >>> sorted(rep.images), rep.size, rep.delta_e["split-sum"].shape
    (['reference', 'split-sum'], (8, 8), (8, 8))
    >>> rep.stats["split-sum"]["pixels"] == int(rep.mask.sum())
    True
    """
    import dataclasses

    sc = pbrviz.load_scene(scene)
    if not direct_light:
        sc = dataclasses.replace(sc, lights=[])
    m = pbrviz.model(model if model is not None else sc.model)
    mr = _reference_model(m)
    w, h = parse_size(size)
    gb = gbuffer(sc, backend=backend, width=w, height=h)
    direct, _ = shade(gb, sc, m, backend=backend)
    images, linear, timings = {}, {}, {}
    t0 = time.perf_counter()
    ref = environment_pass(gb, sc, mr, Lighting(mode="reference", samples=samples, batches=batches,
                                                seed=seed), backend=backend, occluders=scene_occluders(sc))
    timings["reference"] = time.perf_counter() - t0
    linear["reference"], images["reference"] = composite(direct, ref, gb, sc)
    data = None
    for p in paths:
        mode = {"split-sum": "split-sum", "split-sum-ms": "split-sum-ms", "split-sum-sh": "split-sum"}[p]
        t0 = time.perf_counter()
        ep = environment_pass(gb, sc, m, Lighting(mode=mode, irradiance="sh" if p == "split-sum-sh" else "map"),
                              backend=backend, data=data)
        timings[p] = time.perf_counter() - t0
        data = ep.data
        linear[p], images[p] = composite(direct, ep, gb, sc)
    mask = gb.material_id >= 0
    dE, stats = {}, {}
    for p in paths:
        dE[p] = delta_e_2000(images[p], images["reference"])
        stats[p] = error_stats(dE[p], linear[p], linear["reference"], mask)
    return PathReport(sc.name, m.name, (w, h), images, linear, dE, stats, ref.stderr, timings, mask)


def split_sum_error_grid(env, *, model="filament", roughness=(0.05, 0.25, 0.5, 0.75, 1.0),
                         mus=(0.1, 0.3, 0.5, 0.7, 0.9, 1.0), normals: int = 64, samples=256,
                         batches=8, metallic=1.0, backend="opencl", seed=0, mode="split-sum"):
    """Mean relative error |split sum - reference| / reference over ``normals`` normals
    spread over the sphere, per (roughness, mu): arrays (len(r), len(mu)), plus the
    reference's mean relative standard error. ``split-sum-ms`` is compared with the
    Kulla-Conty compensated BRDF (pbrviz's ``multiscatter``) where the model has a table.

    Examples
    --------
    >>> from pbrviz.envmap import Environment
    >>> err, se = split_sum_error_grid(Environment(map="uniform", resolution=8), roughness=(0.5,),
    ...                                mus=(0.5, 1.0), normals=4, samples=16, batches=2,
    ...                                backend="numpy")
    >>> # a uniform environment leaves only the table's discretisation: within the reference's noise
    >>> err.shape, bool((err < 2 * se).all())
    ((1, 2), True)
    """
    m = pbrviz.model(model)
    k = np.arange(normals) + 0.5
    z = 1 - 2 * k / normals
    phi = k * np.pi * (3 - np.sqrt(5))             # a Fibonacci sphere of normals
    N = np.stack([np.sqrt(1 - z * z) * np.cos(phi), z, np.sqrt(1 - z * z) * np.sin(phi)], -1)
    t = np.cross(N, [0.3, 0.1, 0.95])
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    err = np.zeros((len(roughness), len(mus)))
    se = np.zeros_like(err)
    mats = {f"r{i}": Material(base_color=(0.95, 0.64, 0.54) if metallic else (0.6, 0.2, 0.1),
                              metallic=metallic, roughness=r) for i, r in enumerate(roughness)}
    sc = Scene(lights=[], objects=[], materials=mats, ambient=(0, 0, 0), model=m.name, environment=env)
    cols = []
    for mu in mus:
        V = mu * N + np.sqrt(max(1 - mu * mu, 0)) * t
        cols.append(V)
    Vall = np.concatenate(cols)                     # (len(mu) * normals, 3)
    Nall = np.tile(N, (len(mus), 1))
    for i in range(len(roughness)):
        M = len(Vall)
        P = -Vall * 5.0
        gb = GBuffer(position=P.reshape(1, M, 3), normal=Nall.reshape(1, M, 3),
                     material_id=np.full((1, M), i, np.int32), mask=np.ones((1, M), bool),
                     depth=np.full((1, M), 5.0), camera_position=np.zeros(3))
        mr = _reference_model(m)
        if mode == "split-sum-ms":  # compare with the energy-compensated BRDF where it has a table
            try:
                mr = mr.replace(multiscatter="kulla-conty")
                pbrviz.models.material_params(mr, mats["r0"])
            except ValueError:
                mr = _reference_model(m)
        ref = environment_pass(gb, sc, mr, Lighting(mode="reference", samples=samples, batches=batches,
                                                    seed=seed), backend=backend)
        ss = environment_pass(gb, sc, m, mode, backend=backend)
        r_lin = ref.linear.reshape(len(mus), normals, 3).sum(-1)
        s_lin = ss.linear.reshape(len(mus), normals, 3).sum(-1)
        r_se = ref.stderr.reshape(len(mus), normals, 3).sum(-1)
        err[i] = np.mean(np.abs(s_lin - r_lin) / np.maximum(r_lin, 1e-6), axis=1)
        se[i] = np.mean(r_se / np.maximum(r_lin, 1e-6), axis=1)
    return err, se
