"""The image-based-lighting part of ``pbrviz bench`` (one step of :func:`pbrviz.bench.run_bench`).

Paths, all timed in the same run:

* precomputation of a 1024 x 512 map on the OpenCL device (prefiltered levels
  and irradiance; the BRDF table separately, float64 on the host), and the
  same data loaded again from the disk cache (ratio ``ibl_cache_speedup``);
* a split-sum frame of the sphere grid against the 4-point-light frame at the
  same size (ratio ``ibl_split_sum_vs_point_lights``, target <= 2);
* the Monte Carlo reference at several samples per pixel, each against a run
  16 times longer: ΔE2000 p99 and seconds (the Pareto curve), and the first
  sample count whose p99 is below 1;
* the split sum's (and the compensated split sum's) error floor against a
  long reference run and its cost.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["ibl_paths"]


def _timed(fn, repeat=3):
    fn()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def ibl_paths(report, quick: bool, repeat: int):
    import dataclasses

    import pbrviz
    from ..crosscheck import delta_e_2000
    from ..render.shading import shade
    from ..render.visibility import gbuffer
    from ..scene import load_scene
    from . import cache
    from .envmap import Environment
    from .precompute import prepare
    from .shading import composite, environment_pass
    from .table import brdf_table

    # ---- precomputation (1024 x 512), then the cache
    rows = 64 if quick else 512
    env = Environment(map="studio", resolution=rows)
    t0 = time.perf_counter()
    d = prepare(env, backend="opencl", use_cache=False)
    t_pre = time.perf_counter() - t0
    report.add(f"ibl precompute {2 * rows}x{rows} (prefilter + irradiance, opencl)", "ibl", t_pre, None,
               f"prefilter {d.timings['prefilter']:.2f} s, irradiance {d.timings['irradiance']:.2f} s")
    prepare(env, backend="opencl")  # make sure the disk holds it
    t_tab0 = time.perf_counter()
    brdf_table("learnopengl", size=64, use_cache=False)
    t_tab = time.perf_counter() - t_tab0
    report.add("ibl BRDF table 64x64 (float64 quadrature, host)", "ibl", t_tab, None, "learnopengl")

    def load():
        cache.clear_memory()
        prepare(env, backend="opencl")
        brdf_table("learnopengl", size=64)

    t_load = _timed(load, repeat=repeat)
    report.add("ibl precompute + table from the disk cache", "ibl", t_load, None)
    report.ratios["ibl_cache_speedup"] = (t_pre + t_tab) / t_load

    # ---- split-sum frame vs the 4-point-light frame
    size = 128 if quick else 1024
    point = load_scene("spheres")
    envs = load_scene("spheres-studio")
    pbrviz.render(envs, size=size)  # precompute (cached) outside the timing
    t_pt = _timed(lambda: pbrviz.render(point, size=size), repeat=repeat)
    t_ss = _timed(lambda: pbrviz.render(envs, size=size), repeat=repeat)
    report.add(f"frame spheres {size}^2: 4 point lights (opencl)", "ibl", t_pt, None)
    report.add(f"frame spheres-studio {size}^2: split sum (opencl)", "ibl", t_ss, None,
               "environment pass + background + composite")
    report.ratios["ibl_split_sum_vs_point_lights"] = t_ss / t_pt

    # ---- the reference's Pareto curve: error against a 16x longer run
    px = 24 if quick else 96
    sc = dataclasses.replace(envs, lights=[])
    m = pbrviz.model(sc.model)
    gb = gbuffer(sc, width=px, height=px)
    direct, _ = shade(gb, sc, m)
    ns = (2, 8) if quick else (4, 16, 64, 256)
    curve, reached = [], None
    for n in ns:
        t0 = time.perf_counter()
        a = environment_pass(gb, sc, m, mode="reference", samples=n, batches=8, seed=1)
        t_n = time.perf_counter() - t0
        b = environment_pass(gb, sc, m, mode="reference", samples=16 * n, batches=8, seed=2)
        ia = composite(direct, a, gb, sc)[1]
        ib = composite(direct, b, gb, sc)[1]
        dE = delta_e_2000(ia, ib)[gb.material_id >= 0]
        p99 = float(np.percentile(dE, 99))
        curve.append((8 * n, t_n, p99))
        report.add(f"ibl reference {px}^2, {8 * n} samples/px", "ibl-mc", t_n, p99,
                   "error: ΔE2000 p99 vs a 16x longer run")
        if reached is None and p99 < 1.0:
            reached = (8 * n, t_n)
    report.ratios["ibl_reference_samples_for_dE99_below_1"] = None if reached is None else reached[0]
    report.ratios["ibl_reference_seconds_for_dE99_below_1"] = None if reached is None else reached[1]

    # ---- the split sum's error floor (against the longest reference above)
    ref_img = composite(direct, b, gb, sc)[1]
    for mode in ("split-sum", "split-sum-ms"):
        t = _timed(lambda mode=mode: environment_pass(gb, sc, m, mode=mode), repeat=repeat)
        ep = environment_pass(gb, sc, m, mode=mode)
        dE = delta_e_2000(composite(direct, ep, gb, sc)[1], ref_img)[gb.material_id >= 0]
        report.add(f"ibl {mode} {px}^2 (environment pass)", "ibl", t, float(np.percentile(dE, 99)),
                   f"error: ΔE2000 p99 vs the reference ({8 * 16 * ns[-1]} samples/px); "
                   f"p50 {np.percentile(dE, 50):.2f}")
    return curve
