"""``pbrviz bench``: run time against error, every path timed in one run.

Each path is run once to warm up (kernel builds are timed separately), then
``repeat`` times; the median is reported. Each path's error is measured
against the float64 NumPy reference on the same inputs. Speed claims are
ratios of paths timed in the same run — never asserted in tests.

Examples
--------
>>> from pbrviz.bench import run_bench
>>> report = run_bench(quick=True)                 # doctest: +SKIP
>>> print(report.table())                          # doctest: +SKIP
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .atomic import strict_json, write_atomic

__all__ = ["run_bench", "BenchReport", "PathResult", "time_call", "time_interleaved", "plot_roofline",
           "roofline_points"]


@dataclass
class PathResult:
    """One timed path: median seconds per call and its error against the reference."""

    name: str
    group: str
    seconds: float
    error: float | None
    note: str = ""
    extra: dict = field(default_factory=dict)


@dataclass
class BenchReport:
    """What one bench run measured: paths, ratios (same run), scaling, meta.

    ``outputs``: the raw arrays every reported error, flag and count was
    computed from (images, masks, inputs), so a reader can recompute them;
    filled only by ``run_bench(keep_outputs=True)`` and never written to JSON.
    """

    paths: list = field(default_factory=list)
    ratios: dict = field(default_factory=dict)
    scaling: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    outputs: dict = field(default_factory=dict, repr=False)
    keep_outputs: bool = field(default=False, repr=False)

    def keep(self, group: str, **arrays) -> None:
        """Keep the raw arrays behind ``group``'s numbers (when asked to)."""
        if self.keep_outputs:
            self.outputs.setdefault(group, {}).update(arrays)

    def add(self, *a, **kw) -> PathResult:
        p = PathResult(*a, **kw)
        self.paths.append(p)
        return p

    def get(self, name: str) -> PathResult | None:
        return next((p for p in self.paths if p.name == name), None)

    def to_json(self) -> dict:
        return {"paths": [{"name": p.name, "group": p.group, "seconds": p.seconds,
                           "error": p.error, "note": p.note, **({"extra": p.extra} if p.extra else {})}
                          for p in self.paths],
                "ratios": self.ratios, "scaling": self.scaling, "meta": self.meta}

    def table(self) -> str:
        lines = [f"{'path':44s} {'group':10s} {'time':>12s} {'max rel err':>12s}  note"]
        for p in self.paths:
            err = "ref" if p.error == 0.0 else ("-" if p.error is None else f"{p.error:.2e}")
            lines.append(f"{p.name:44s} {p.group:10s} {_fmt_t(p.seconds):>12s} {err:>12s}  {p.note}")
        lines.append("")
        lines.append("ratios (same run):")
        for k, v in self.ratios.items():
            lines.append(f"  {k:34s} {'n/a' if v is None else f'{v:,.3g}'}")
        return "\n".join(lines)


def _fmt_t(s: float) -> str:
    if s >= 1:
        return f"{s:.3f} s"
    if s >= 1e-3:
        return f"{s * 1e3:.2f} ms"
    return f"{s * 1e6:.1f} us"


def time_call(fn, *, repeat: int = 5, warmup: int = 1) -> float:
    """Median wall time of ``fn()`` over ``repeat`` calls after ``warmup`` calls."""
    for _ in range(warmup):
        fn()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def _rel_err(got, ref, floor=1e-6):
    got, ref = np.asarray(got, np.float64), np.asarray(ref, np.float64)
    return float(np.max(np.abs(got - ref) / np.maximum(np.abs(ref), floor))) if ref.size else 0.0


# --------------------------------------------------------------------------- paths

def _peak_flops(report: BenchReport, quick: bool):
    """float32 peak from explicit float8 multiply-adds (2 flops each)."""
    from .cl.microbench import peak_fma_runner
    from .cl.shade import wide_width

    iters = 1024 if quick else 4096
    vw = wide_width()
    n = 1 << (14 if quick else 16)
    t = time_call(peak_fma_runner(iters=iters, n=n, width=vw), repeat=3)
    flops = n * iters * 8 * vw * 2 / t
    report.add(f"peak: float{vw} multiply-add", "peak", t, None, f"{flops / 1e9:.1f} GFLOP/s",
               extra={"n": n, "iters": iters, "width": vw})
    report.ratios["peak_flops"] = flops
    return flops


def _shade_inputs(scene, gb, m):
    from .models import material_table
    from .render.shading import display_defines, frame_constants, light_table

    table = material_table(m, [scene.materials[n] for n in scene.material_names()])
    return table, light_table(scene), frame_constants(scene, gb.camera_position), display_defines(scene)


def _shading_paths(report: BenchReport, quick: bool, repeat: int):
    """Shading one fixed G-buffer (the `spheres` scene, 4 point lights, learnopengl)."""
    import pbrviz
    from .brdf._util import working_dtype
    from .cl.program import build_stats
    from .cl.shade import shade_cl, shade_wide_cl, wide_width
    from .render.shading import shade
    from .render.visibility import gbuffer
    from .scene import load_scene

    w, h = (480, 270) if quick else (1920, 1080)
    scene = load_scene("spheres")
    gb = gbuffer(scene, backend="opencl", width=w, height=h)
    # every path shades the same float32-rounded G-buffer
    gb.position = np.asarray(gb.position, np.float32)
    gb.normal = np.asarray(gb.normal, np.float32)
    m = pbrviz.model("learnopengl")
    cov = gb.mask
    n_eval = int(cov.sum()) * len(scene.lights)
    t_np = time_call(lambda: shade(gb, scene, m, backend="numpy"), repeat=1 if not quick else 2, warmup=0)
    ref, _ = shade(gb, scene, m, backend="numpy")
    note = f"{w}x{h}, {len(scene.lights)} point lights, {cov.mean():.0%} covered"
    report.add("shade G-buffer: numpy float64", "shading", t_np, 0.0, note)
    with working_dtype(np.float32):
        t32 = time_call(lambda: shade(gb, scene, m, backend="numpy"), repeat=1, warmup=0)
        out32, _ = shade(gb, scene, m, backend="numpy")
    report.add("shade G-buffer: numpy float32", "shading", t32, _rel_err(out32[cov], ref[cov]))
    outs = {"numpy float32": (out32, None)}
    table, lights, frame, dd = _shade_inputs(scene, gb, m)
    vw = wide_width()
    paths = {
        "opencl generic (1 pixel/work-item, run-time lights)":
            lambda: shade_cl(gb, table, lights, frame, m, dd),
        f"opencl wide x{vw}, run-time lights":
            lambda: shade_wide_cl(gb, table, lights, frame, m, dd, specialize=False),
        f"opencl wide x{vw}, specialised (4 point lights)":
            lambda: shade_wide_cl(gb, table, lights, frame, m, dd),
        f"opencl wide x{vw}, specialised, -cl-fast-relaxed-math":
            lambda: shade_wide_cl(gb, table, lights, frame, m, dd, options=("-cl-fast-relaxed-math",)),
    }
    for label, fn in paths.items():
        b0 = build_stats["seconds"]
        t0 = time.perf_counter()
        fn()
        first = time.perf_counter() - t0
        t = time_call(fn, repeat=repeat, warmup=0)
        lin, img = fn()
        outs[label] = (lin, img)
        err = _rel_err(lin.reshape(h, w, 3)[cov], ref[cov])
        report.add(f"shade G-buffer: {label}", "shading", t, err,
                   f"first call {first:.2f} s (build {build_stats['seconds'] - b0:.2f} s)")
    gen = report.paths[-4]
    rt, spec = report.paths[-3], report.paths[-2]
    lg, ig = outs[gen.name.split(": ", 1)[1]]
    ls_, is_ = outs[spec.name.split(": ", 1)[1]]
    report.keep("shading", reference=ref, mask=cov, paths=outs)
    report.meta["specialized_vs_generic_identical"] = bool(np.array_equal(lg, ls_) and np.array_equal(ig, is_))
    report.meta["specialized_vs_generic_max_abs_diff"] = float(np.abs(lg - ls_).max())
    report.ratios["opencl_vs_numpy_shading"] = t_np / spec.seconds
    report.ratios["specialized_vs_generic"] = gen.seconds / spec.seconds
    report.ratios["specialized_vs_runtime_wide"] = rt.seconds / spec.seconds
    report.ratios["pixel_lights_per_second"] = n_eval / spec.seconds
    report.meta["shading_pixel_lights"] = n_eval
    return n_eval


def _energy_paths(report: BenchReport, quick: bool, repeat: int):
    """Energy compensation (issue 14): the 4-light sphere grid frame shaded by the
    specialised wide kernel with each compensation, against "none" (same run)."""
    import pbrviz
    from .cl.shade import shade_wide_cl
    from .render.visibility import gbuffer
    from .scene import load_scene

    w, h = (480, 270) if quick else (1920, 1080)
    scene = load_scene("spheres")
    gb = gbuffer(scene, backend="opencl", width=w, height=h)
    gb.position = np.asarray(gb.position, np.float32)
    gb.normal = np.asarray(gb.normal, np.float32)
    base = pbrviz.model("learnopengl")
    variants = {"none": base, "kulla-conty": base.replace(multiscatter="kulla-conty"),
                "scale": base.replace(multiscatter="scale"), "layered diffuse": base.replace(diffuse="layered"),
                "kulla-conty + layered": base.replace(multiscatter="kulla-conty", diffuse="layered")}
    times = {}
    for label, m in variants.items():
        table, lights, frame, dd = _shade_inputs(scene, gb, m)
        fn = lambda: shade_wide_cl(gb, table, lights, frame, m, dd)  # noqa: E731
        fn()  # build
        times[label] = time_call(fn, repeat=repeat, warmup=0)
    for label, t in times.items():
        report.add(f"energy: learnopengl, multiscatter/diffuse {label}", "energy", t, None,
                   f"{w}x{h} spheres, 4 point lights, wide specialised; {t / times['none']:.3f} x none")
    report.ratios["kulla_conty_vs_none"] = times["kulla-conty"] / times["none"]
    report.ratios["scale_vs_none"] = times["scale"] / times["none"]
    report.ratios["layered_vs_none"] = times["layered diffuse"] / times["none"]
    report.ratios["kulla_conty_layered_vs_none"] = times["kulla-conty + layered"] / times["none"]


def _culling_paths(report: BenchReport, quick: bool, repeat: int):
    """256 windowed point lights over the sphere grid: per-tile culling against none.

    Both paths are what ``pbrviz.render.shading.shade(..., cull=...)`` runs on
    the same G-buffer (the wide kernel, light count and types compiled in
    without culling, light types with it), writing into the same persistent
    output arrays (as an interactive loop does), timed interleaved.
    """
    import pbrviz
    from .cl.shade import shade_wide_cl
    from .tiles import tile_light_lists
    from .render.visibility import gbuffer
    from .scene import load_scene
    from .scene.types import PointLight

    scene = load_scene("spheres")
    rng = np.random.default_rng(5)
    n_l = 64 if quick else 256
    xy = rng.uniform(-8.5, 8.5, (n_l, 2))
    scene.lights = [PointLight((float(x), float(y), 1.6), (1.0, 0.9, 0.8), 3.0, radius=2.5) for x, y in xy]
    w, h = (384, 384) if quick else (1024, 1024)
    gb = gbuffer(scene, backend="opencl", width=w, height=h)
    m = pbrviz.model("learnopengl")
    table, lights, frame, dd = _shade_inputs(scene, gb, m)
    outs = {k: (np.empty((w * h, 3), np.float32), np.empty((w * h, 3), np.uint8)) for k in ("off", "on")}
    times = time_interleaved({
        "off": lambda: shade_wide_cl(gb, table, lights, frame, m, dd, out=outs["off"]),
        "on": lambda: shade_wide_cl(gb, table, lights, frame, m, dd, cull=True, out=outs["on"])},
        repeat=max(repeat, 5 if quick else 11))
    t_off, t_on = times["off"], times["on"]
    a, ia = shade_wide_cl(gb, table, lights, frame, m, dd)
    b, ib = shade_wide_cl(gb, table, lights, frame, m, dd, cull=True)
    _, counts, mx = tile_light_lists(gb.position, gb.mask, lights)
    diff = float(np.abs(a - b).max())
    report.add(f"{n_l} windowed lights: no culling", "culling", t_off, None, f"{w}x{h}")
    report.add(f"{n_l} windowed lights: per-tile culling", "culling", t_on, None,
               f"device tile lists; mean {counts[counts > 0].mean():.1f}, max {mx} lights per 16x16 tile; "
               f"max |diff| {diff:.1e}, 8-bit identical {bool(np.array_equal(ia, ib))}")
    report.ratios["culled_vs_unculled"] = t_off / t_on
    # pixel-light evaluations per second on this scene: every (covered pixel, light)
    # pair the frame accounts for, culled or not (the culled pairs are exact zeros)
    n_cov = int(gb.mask.sum())
    report.ratios["pixel_lights_per_second_256_culled"] = n_cov * n_l / t_on
    report.ratios["pixel_lights_per_second_256_unculled"] = n_cov * n_l / t_off
    report.meta["culling_lists"] = "device (kernels/tiles.cl tile_light_lists)"
    report.meta["culling_max_abs_diff"] = diff
    report.meta["culling_bytes_identical"] = bool(np.array_equal(ia, ib))
    report.keep("culling", unculled=(a, ia), culled=(b, ib))


def _frame_paths(report: BenchReport, quick: bool, repeat: int):
    """Whole frames of `spheres`: the fused pass, the G-buffer path, NumPy, VTK's PBR render.

    Paths are timed interleaved (one frame of each in turn, medians), VTK's
    render among them, so a busy machine slows them alike and the ratio to VTK
    compares frames of the same rounds.
    """
    import pbrviz
    from .render.api import Renderer
    from .render.vtk_backend import render_vtk, vtk_expressible
    from .scene import load_scene

    size = 256 if quick else 1024
    scene = load_scene("spheres")
    vscene, _ = vtk_expressible(scene)
    m = "vtk"
    keep = Renderer()
    paths = {"fused": lambda: pbrviz.render(vscene, model=m, size=size),
             "renderer": lambda: keep.render(vscene, model=m, size=size, copy=False),
             "gbuffer": lambda: pbrviz.render(vscene, model=m, size=size, path="gbuffer"),
             "vtk": lambda: render_vtk(vscene, size=(size, size), surface=False)}
    times = time_interleaved(paths, repeat=max(repeat, 7 if quick else 15))
    ref = pbrviz.render(vscene, model=m, size=size, backend="numpy")
    t_np = time_call(lambda: pbrviz.render(vscene, model=m, size=size, backend="numpy"), repeat=1, warmup=0)
    gb_res = pbrviz.render(vscene, model=m, size=size, path="gbuffer")
    fu_res = pbrviz.render(vscene, model=m, size=size)
    cov = ref.mask & gb_res.mask
    err = _rel_err(gb_res.linear[cov], ref.linear[cov])
    same = bool(np.array_equal(fu_res.image, gb_res.image) and np.array_equal(fu_res.mask, gb_res.mask))
    px8 = int(np.abs(gb_res.image.astype(int) - ref.image).max())
    report.add(f"frame spheres {size}^2: pbrviz opencl, render() (fused pass)", "frame", times["fused"], err,
               f"{fu_res.path}; bytes identical to the G-buffer path: {same}; max 8-bit diff vs float64 {px8}")
    report.add(f"frame spheres {size}^2: pbrviz opencl, Renderer (kept buffers, no copy)", "frame", times["renderer"], err,
               "what an interactive loop pays")
    report.add(f"frame spheres {size}^2: pbrviz opencl, G-buffer path", "frame", times["gbuffer"], err,
               "ray cast -> G-buffer -> shade + encode")
    report.add(f"frame spheres {size}^2: pbrviz numpy", "frame", t_np, 0.0)
    t_vtk = times["vtk"]
    report.add(f"frame spheres {size}^2: VTK PBR (offscreen, llvmpipe)", "frame", t_vtk, None,
               "plotter build + render + read back; timed in the same rounds as the OpenCL paths")
    report.ratios["opencl_vs_vtk_frame"] = t_vtk / times["fused"]
    report.ratios["gbuffer_path_vs_vtk_frame"] = t_vtk / times["gbuffer"]
    report.ratios["fused_vs_gbuffer_frame"] = times["gbuffer"] / times["fused"]
    report.ratios["opencl_vs_numpy_frame"] = t_np / times["fused"]
    report.meta["frame_fused_bytes_identical"] = same
    report.keep("frame", fused={"image": fu_res.image, "mask": fu_res.mask},
                gbuffer={"image": gb_res.image, "mask": gb_res.mask, "linear": gb_res.linear},
                numpy={"image": ref.image, "mask": ref.mask, "linear": ref.linear})
    report.meta["frame_size"] = size


def _mesh_frame_paths(report: BenchReport, quick: bool, repeat: int):
    """Whole frames of the mesh scene `knot` (10240 triangles through the BVH): the
    fused pass (packet traversal, kernels/bvh_packet.h) against the G-buffer
    path, timed interleaved in the same run; the load average beside them (the
    machine may be shared: the ratio is what compares)."""
    import pbrviz
    from .scene import load_scene

    size = 256 if quick else 1024
    scene = load_scene("knot")
    paths = {"fused": lambda: pbrviz.render(scene, size=size),
             "gbuffer": lambda: pbrviz.render(scene, size=size, path="gbuffer")}
    load0 = os.getloadavg()[0]
    times = time_interleaved(paths, repeat=max(repeat, 7 if quick else 15))
    load = (load0, os.getloadavg()[0])
    a, b = pbrviz.render(scene, size=size, path="gbuffer"), pbrviz.render(scene, size=size)
    same = bool(np.array_equal(a.image, b.image) and np.array_equal(a.mask, b.mask))
    note = f"load average {load[0]:.1f} -> {load[1]:.1f}"
    report.add(f"frame knot {size}^2 (mesh, BVH): pbrviz opencl, render() (fused pass)", "frame", times["fused"],
               None, f"{b.path}, packet BVH traversal; bytes identical to the G-buffer path: {same}; {note}")
    report.add(f"frame knot {size}^2 (mesh, BVH): pbrviz opencl, G-buffer path", "frame", times["gbuffer"], None,
               f"ray cast (one ray per work-item) -> G-buffer -> shade + encode; {note}")
    report.ratios["fused_vs_gbuffer_mesh_frame"] = times["gbuffer"] / times["fused"]
    report.meta["mesh_frame_fused_bytes_identical"] = same
    report.keep("mesh_frame", fused={"image": b.image, "mask": b.mask}, gbuffer={"image": a.image, "mask": a.mask})
    report.meta["mesh_frame_load_average"] = list(load)


def _culled_frame_paths(report: BenchReport, quick: bool, repeat: int):
    """Whole frames of the culling entry's many-light scene (256 windowed lights
    over the sphere grid): the fused pass, culling per work-item from the box
    of its 16 points (kernels/frame_cull.h), against the G-buffer path with the
    device's per-tile lists; interleaved, with the load average."""
    import pbrviz
    from .scene import load_scene
    from .scene.types import PointLight

    scene = load_scene("spheres")
    rng = np.random.default_rng(5)
    n_l = 64 if quick else 256
    xy = rng.uniform(-8.5, 8.5, (n_l, 2))
    scene.lights = [PointLight((float(x), float(y), 1.6), (1.0, 0.9, 0.8), 3.0, radius=2.5) for x, y in xy]
    size = 384 if quick else 1024
    paths = {"fused": lambda: pbrviz.render(scene, size=size),
             "gbuffer": lambda: pbrviz.render(scene, size=size, path="gbuffer")}
    load0 = os.getloadavg()[0]
    times = time_interleaved(paths, repeat=max(repeat, 7))
    note = f"load average {load0:.1f} -> {os.getloadavg()[0]:.1f}"
    a, b = pbrviz.render(scene, size=size, path="gbuffer"), pbrviz.render(scene, size=size)
    same = bool(np.array_equal(a.image, b.image) and np.array_equal(a.mask, b.mask))
    report.add(f"frame {n_l} windowed lights {size}^2: fused pass, a light list per work-item", "culling",
               times["fused"], None, f"{b.path}; bytes identical to the G-buffer path: {same}; {note}")
    report.add(f"frame {n_l} windowed lights {size}^2: G-buffer path, per-tile device lists", "culling",
               times["gbuffer"], None, note)
    report.ratios["fused_vs_gbuffer_culled_frame"] = times["gbuffer"] / times["fused"]
    report.meta["culled_frame_fused_bytes_identical"] = same
    report.keep("culled_frame", fused={"image": b.image, "mask": b.mask}, gbuffer={"image": a.image, "mask": a.mask})


def _rgba_frame_paths(report: BenchReport, quick: bool, repeat: int):
    """The fused pass writing RGB8 + a coverage byte (two streams) against one RGBA8
    stream (kernels/frame_out.h), warm `spheres` frames through a kept Renderer
    (copy=False: the persistent buffers themselves), interleaved."""
    from .render.api import Renderer
    from .scene import load_scene

    size = 256 if quick else 1024
    scene = load_scene("spheres")
    keep = Renderer()
    paths = {"rgb8": lambda: keep.render(scene, size=size, copy=False),
             "rgba8": lambda: keep.render(scene, size=size, copy=False, rgba=True)}
    load0 = os.getloadavg()[0]
    times = time_interleaved(paths, repeat=max(repeat, 7 if quick else 15))
    note = f"load average {load0:.1f} -> {os.getloadavg()[0]:.1f}"
    a, b = keep.render(scene, size=size), keep.render(scene, size=size, rgba=True)
    same = bool(np.array_equal(a.rgba, b.rgba))
    report.add(f"frame spheres {size}^2: fused pass, RGB8 + coverage byte", "frame", times["rgb8"], None,
               f"Renderer(copy=False); {note}")
    report.add(f"frame spheres {size}^2: fused pass, RGBA8 (rgba=True)", "frame", times["rgba8"], None,
               f"one 4 B/px stream; same bytes as RGB8 + coverage: {same}; {note}")
    report.ratios["rgba8_vs_rgb8_frame"] = times["rgba8"] / times["rgb8"]
    report.meta["rgba8_frame_bytes_identical"] = same
    report.keep("rgba_frame", rgb8={"image": a.image, "mask": a.mask}, rgba8={"rgba": b.rgba})


def _frame_parts(report: BenchReport, quick: bool, repeat: int):
    """Where a warm spheres frame's time goes: device time per kernel (OpenCL
    profiling events) and the host's share (wall time of the same calls minus
    their device time), for the fused and the G-buffer path."""
    import pbrviz
    from .cl.frame import FrameKernel
    from .cl.microbench import kernel_times
    from .render.api import Renderer
    from .render.shading import display_defines, frame_constants, light_table
    from .render.visibility import scene_geometry
    from .scene import load_scene

    size = 256 if quick else 1024
    scene = load_scene("spheres")
    m = pbrviz.model(scene.model)
    r = Renderer()
    rep = max(repeat, 5)
    parts: dict = {}
    k_f = kernel_times(lambda: r.render(scene, size=size, copy=False), repeat=rep)
    t_f = k_f.pop("wall")
    # the fused kernel with its shading compiled out: visibility alone
    fk, geo = FrameKernel(), scene_geometry(scene)
    kw = dict(table=r._material_table(scene, m), lights=light_table(scene),
              frame=frame_constants(scene, scene.camera.position), model=m, display_defines=display_defines(scene),
              copy=False)
    k_v = kernel_times(lambda: fk.render(geo, scene.camera, size, size, extra_defines={"FRAME_RAYS_ONLY": "1"},
                                         **kw), repeat=rep)
    k_v.pop("wall")
    kf, kv = k_f.get("frame_kernel", 0.0), k_v.get("frame_kernel", 0.0)
    parts["fused"] = {"visibility (in the fused kernel)": kv, "shading + display (in the fused kernel)": max(kf - kv, 0.0),
                      "host (Python, tables, launch)": max(t_f - kf, 0.0)}
    k_g = kernel_times(lambda: pbrviz.render(scene, size=size, path="gbuffer"), repeat=rep)
    t_g = k_g.pop("wall")
    dev = sum(k_g.values())
    parts["gbuffer"] = {**{f"kernel {k}": v for k, v in k_g.items()}, "host (copies, tables, launch)": max(t_g - dev, 0.0)}
    report.meta["frame_parts"] = {"size": size, "seconds": parts,
                                  "kernels": {"fused": k_f, "fused_rays_only": k_v, "gbuffer": k_g},
                                  "totals": {"fused": t_f, "gbuffer": t_g}}
    for k, v in parts["fused"].items():
        report.add(f"frame part (fused): {k}", "parts", v, None, f"spheres {size}^2")
    for k, v in parts["gbuffer"].items():
        report.add(f"frame part (G-buffer): {k}", "parts", v, None, f"spheres {size}^2")
    return parts


def _memory_paths(report: BenchReport, quick: bool):
    """RSS and page faults over many warm frames (a Renderer, as the explorer keeps one;
    and pbrviz.render, which copies each frame out)."""
    import resource

    import pbrviz
    from .render.api import Renderer
    from .scene import load_scene

    n = 100 if quick else 1000
    size = 128 if quick else 256
    scene = load_scene("spheres")

    def rss_mib():
        try:
            with open("/proc/self/statm") as fh:
                return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
        except OSError:
            return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    out = {}
    r = Renderer()
    for name, fn in (("Renderer(copy=False)", lambda: r.render(scene, size=size, copy=False)),
                     ("pbrviz.render", lambda: pbrviz.render(scene, size=size))):
        for _ in range(10):
            fn()
        rss0, f0 = rss_mib(), resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        t0 = time.perf_counter()
        rss_mid = None
        for i in range(n):
            fn()
            if i == n // 2:
                rss_mid = rss_mib()
        dt = time.perf_counter() - t0
        rss1, f1 = rss_mib(), resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        out[name] = {"frames": n, "size": size, "rss_mib": [rss0, rss_mid, rss1], "faults_per_frame": (f1 - f0) / n}
        report.add(f"{n} frames {size}^2: {name}", "memory", dt / n, None,
                   f"RSS {rss0:.1f} -> {rss_mid:.1f} -> {rss1:.1f} MiB, {(f1 - f0) / n:.1f} page faults/frame")
    report.meta["memory"] = out
    report.ratios["rss_growth_mib_per_1000_frames"] = (
        (out["Renderer(copy=False)"]["rss_mib"][2] - out["Renderer(copy=False)"]["rss_mib"][0]) * 1000 / n)


def _binary_paths(report: BenchReport):
    """Call instructions left in the compiled kernels, with and without kernels/inline.h."""
    from .cl.binaries import binary_call_counts

    got = {}
    for inline in (False, True):
        got["inline" if inline else "builtin"] = binary_call_counts(inline=inline)
    report.meta["binary_calls"] = got
    if got["builtin"] is None or got["inline"] is None:
        report.meta["binary_calls_note"] = "the device keeps no binaries to read (or objdump is missing)"
        return
    for k in sorted(set(got["builtin"]) | set(got["inline"])):
        a = got["builtin"].get(k, {}).get("calls")
        b = got["inline"].get(k, {}).get("calls")
        left = ", ".join(f"{n} x {c}" for c, n in list(got["inline"].get(k, {}).get("callees", {}).items())[:4])
        report.add(f"calls in binary: {k}", "binaries", 0.0, None,
                   f"{a if a is not None else '- (needs inline.h)'} with PoCL's built-ins -> "
                   f"{b if b is not None else '-'} with kernels/inline.h" + (f" (left: {left})" if left else ""))


def balanced_orders(n: int) -> list[list[int]]:
    """Orders of ``n`` paths in which each path comes right after every other one
    equally often (a row-complete Latin square, Williams 1949): n rows for even n,
    2n for odd n (each row and its reverse).

    Rotating one order (round r starting at path r) keeps every path behind the
    same one: ``pbrviz.render`` followed VTK's render in 3 of 4 rounds that way and
    paid for llvmpipe's threads winding down in its median (render() 13.7 ms beside
    the Renderer's 9.9 ms, the same frame).

    Examples
    --------
    >>> balanced_orders(4)
    [[0, 1, 3, 2], [1, 2, 0, 3], [2, 3, 1, 0], [3, 0, 2, 1]]
    """
    first, lo, hi = [0], 1, n - 1
    while len(first) < n:            # 0, 1, n-1, 2, n-2, ...
        first.append(lo)
        lo += 1
        if len(first) < n:
            first.append(hi)
            hi -= 1
    rows = [[(v + i) % n for v in first] for i in range(n)]
    return rows if n % 2 == 0 else rows + [r[::-1] for r in rows]


def time_interleaved(paths: dict, *, repeat: int = 7, warmup: int = 2, settle: bool = True) -> dict:
    """Median seconds of each callable in ``paths``, one call of each in turn per round.

    The rounds go through :func:`balanced_orders` (each path follows every other
    path in as many rounds), and with ``settle`` each timed call comes right after
    an untimed call of the same path: what a loop drawing that path pays, not what
    the path before left behind (VTK's render leaves the caches cold and its render
    threads winding down; the G-buffer path leaves fresh pages: the Renderer's
    frame read 11.2-12.9 ms beside render()'s 9.4-10.3 ms for the same frame without
    it, in the rounds' order the boundaries between rounds still repeat). Slow drift
    of the machine still reaches every path alike through the interleaving.
    """
    for _ in range(warmup):
        for fn in paths.values():
            fn()
    keys = list(paths)
    orders = balanced_orders(len(keys))
    ts: dict = {k: [] for k in paths}
    for r in range(repeat):
        for i in orders[r % len(orders)]:
            k = keys[i]
            if settle:
                paths[k]()
            t0 = time.perf_counter()
            paths[k]()
            ts[k].append(time.perf_counter() - t0)
    return {k: statistics.median(v) for k, v in ts.items()}


def _bandwidth(report: BenchReport, quick: bool):
    """Memory bandwidth: a float16 scale-copy over buffers far larger than the caches."""
    from .cl.microbench import stream_runner

    n_bytes = (16 if quick else 128) << 20
    t = time_call(stream_runner(n_bytes=n_bytes), repeat=5)
    bw = 2 * n_bytes / t
    report.add("memory bandwidth: float16 scale-copy", "peak", t, None,
               f"{bw / 1e9:.1f} GB/s ({n_bytes >> 20} MiB read + written)", extra={"bytes": n_bytes})
    report.ratios["memory_bandwidth"] = bw
    return bw


#: Hand counts (floating-point operations per pixel) behind the roofline's
#: x axis and achieved flop/s, from kernels/frame.cl, raycast.cl, shade.cl
#: (sqrt and divide count 1): a perspective ray with its normalisation; one
#: ray/sphere test; the float64 refinement of a sphere hit (two normalisations,
#: the root, the point); display (tone map, encode, quantise, 3 channels).
RAY_FLOPS, SPHERE_TEST_FLOPS, FP64_REFINE_FLOPS, DISPLAY_FLOPS = 20, 25, 90, 45


def roofline_points(report: BenchReport) -> list[dict]:
    """Per kernel of the warm spheres frame: device seconds, flops, bytes moved, achieved rates.

    Flops are the hand counts above times the frame's own pixel counts
    (covered pixels, sphere tests from its tile lists, lights); bytes are what
    each kernel must read and write in DRAM (G-buffer 32 B/pixel, 8-bit RGB +
    coverage 4 B/pixel, ...), ignoring the small tables.
    """
    fp = report.meta.get("frame_parts")
    st = report.meta.get("frame_stats")
    if not fp or not st:
        return []
    px, cov, sph, tests, nl = st["pixels"], st["covered"], st["sphere_hits"], st["sphere_tests"], st["lights"]
    vis = RAY_FLOPS * px + SPHERE_TEST_FLOPS * tests + FP64_REFINE_FLOPS * sph
    shade = (FLOPS_PER_PIXEL_LIGHT * nl + DISPLAY_FLOPS) * st["shaded"]
    # shaded groups read the G-buffer and write both outputs; background-only groups
    # read their ids and write both outputs
    shade_wide = (shade, (28 + 15) * st["shaded"] + (4 + 15) * (px - st["shaded"]))
    models = {"fused": {"frame_kernel": (vis + shade, 4 * px)},
              # the G-buffer's ray cast: frame.cl with FRAME_GBUFFER=1 (W pixels a work-item) where
              # the fused kernel's bit-identity holds, else raycast.cl; 32 B/pixel out either way
              "gbuffer": {"frame_kernel": (vis, 32 * px), "raycast": (vis, 32 * px),
                          "shade_wide_kernel": shade_wide}}
    out = []
    for path, ks in (("fused", fp["kernels"]["fused"]), ("gbuffer", fp["kernels"]["gbuffer"])):
        model = models[path]
        for k, t in ks.items():
            if k not in model or t <= 0:
                continue
            fl, by = model[k]
            out.append({"kernel": k, "path": path, "seconds": t, "flops": fl, "bytes": by,
                        "flop_per_s": fl / t, "bytes_per_s": by / t})
    return out


def _frame_stats(report: BenchReport, quick: bool):
    """Pixel counts of the spheres frame the roofline's flop model needs."""
    from .render.visibility import gbuffer, scene_geometry
    from .scene import load_scene
    from .tiles import sphere_tiles

    size = 256 if quick else 1024
    scene = load_scene("spheres")
    gb = gbuffer(scene, width=size, height=size)
    geo = scene_geometry(scene)
    lists, counts, _, tw = sphere_tiles(geo.spheres, scene.camera, size, size)
    th = len(counts) // tw
    c2 = counts.reshape(th, tw)
    per_px = np.repeat(np.repeat(c2, 16, axis=0), 16, axis=1)[:size, :size]
    vw = 16
    ids = gb.material_id.reshape(size, -1, vw) if size % vw == 0 else gb.material_id[:, : size // vw * vw].reshape(size, -1, vw)
    shaded = int((ids >= 0).any(axis=2).sum()) * vw
    report.meta["frame_stats"] = {"pixels": size * size, "covered": int(gb.mask.sum()),
                                  "sphere_hits": int(gb.mask.sum()), "sphere_tests": int(per_px.sum()),
                                  "lights": len(scene.lights), "shaded": shaded}


def plot_roofline(report: BenchReport):
    """Roofline (achieved flop/s against flop/byte, peak and bandwidth of the same run)
    and the frame's parts as stacked bars (matplotlib Figure)."""
    from matplotlib.figure import Figure

    pts = roofline_points(report)
    peak = report.ratios.get("peak_flops")
    bw = report.ratios.get("memory_bandwidth")
    fig = Figure(figsize=(13, 5.2), dpi=100, layout="constrained")
    ax = fig.add_subplot(1, 2, 1)
    if peak and bw:
        x = np.logspace(-2, 4, 200)
        ax.plot(x, np.minimum(peak, bw * x) / 1e9, color="0.3", lw=1.5,
                label=f"roofline: {peak / 1e9:.0f} GFLOP/s, {bw / 1e9:.1f} GB/s (this run)")
    # each point numbered beside its marker, described in the legend (labels beside the
    # points overlapped where two kernels reach similar rates)
    pts = [p for p in pts if p["flops"] > 0]
    for i, p in enumerate(pts):
        ai = p["flops"] / p["bytes"]
        ax.scatter(ai, p["flop_per_s"] / 1e9, s=60, zorder=3, color="C3" if p["path"] == "fused" else "C0",
                   marker="o" if p["path"] == "fused" else "s",
                   label=f"{i + 1}: {p['kernel']} ({p['path']}), {p['seconds'] * 1e3:.1f} ms, "
                         f"{p['flop_per_s'] / 1e9:.0f} GFLOP/s, {p['bytes_per_s'] / 1e9:.2f} GB/s")
        ax.annotate(str(i + 1), (ai, p["flop_per_s"] / 1e9), fontsize=9, fontweight="bold",
                    xytext=(6, 4), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("arithmetic intensity [flop / DRAM byte] (hand-counted flops)")
    ax.set_ylabel("achieved GFLOP/s")
    ax.set_title("kernels of a warm spheres frame against this machine's roofline", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax2 = fig.add_subplot(1, 2, 2)
    fp = report.meta.get("frame_parts", {}).get("seconds", {})
    names = [k for k in ("fused", "gbuffer") if k in fp]
    for xi, name in enumerate(names):
        bottom = 0.0
        for j, (part, t) in enumerate(fp[name].items()):
            ax2.bar(xi, t * 1e3, bottom=bottom, color=f"C{j + (0 if name == 'fused' else 3)}", width=0.6,
                    label=f"{name}: {part}")
            if t * 1e3 > 0.5:
                ax2.text(xi, bottom + t * 1e3 / 2, f"{t * 1e3:.1f}", ha="center", va="center", fontsize=8)
            bottom += t * 1e3
        ax2.text(xi, bottom, f"{bottom:.1f} ms", ha="center", va="bottom", fontsize=9)
    ax2.set_xticks(range(len(names)), ["fused pass" if n == "fused" else "G-buffer path" for n in names])
    ax2.set_ylabel("ms per frame (device time per kernel; host = wall - device)")
    size = report.meta.get("frame_parts", {}).get("size", "")
    ax2.set_title(f"where a warm spheres {size}x{size} frame's time goes", fontsize=10)
    ax2.legend(fontsize=7, loc="upper left")
    ax2.grid(True, axis="y", alpha=0.3)
    fig.suptitle(f"pbrviz bench — roofline and frame parts ({report.meta.get('device', '')})", fontsize=11)
    return fig


def _scaling(report: BenchReport, quick: bool):
    """Time against pixel count, light count and triangle count."""
    import trimesh

    import pbrviz
    from .cl.shade import shade_wide_cl
    from .render.visibility import gbuffer
    from .scene import load_scene
    from .scene.types import Camera, Mesh, PointLight, Scene

    scene = load_scene("spheres")
    px = {}
    for s in ((128, 256, 512) if quick else (256, 512, 1024, 2048)):
        px[s * s] = time_call(lambda: pbrviz.render(scene, size=s), repeat=3)
    m = pbrviz.model("learnopengl")
    gb = gbuffer(scene, backend="opencl", width=512, height=512)
    nl = {}
    for n in ((1, 4, 16) if quick else (1, 4, 16, 64, 256)):
        sc = load_scene("spheres")
        sc.lights = [PointLight((10 * np.cos(k), 10 * np.sin(k), 10), (1, 1, 1), 300 / n) for k in range(n)]
        table, lights, frame, dd = _shade_inputs(sc, gb, m)
        nl[n] = time_call(lambda: shade_wide_cl(gb, table, lights, frame, m, dd), repeat=3)
    tri = {}
    for sub in ((2, 4, 5) if quick else (3, 5, 7, 8)):
        ico = trimesh.creation.icosphere(subdivisions=sub)
        v = np.asarray(ico.vertices)
        mesh = Mesh(vertices=v, faces=np.asarray(ico.faces), normals=v / np.linalg.norm(v, axis=1, keepdims=True))
        sc = Scene(camera=Camera(position=(0, 0, 4)), objects=[mesh], width=512, height=512)
        gbuffer(sc, backend="opencl")  # BVH build and upload, cached
        tri[len(ico.faces)] = time_call(lambda: gbuffer(sc, backend="opencl"), repeat=3)
    report.scaling = {"pixels": px, "lights": nl, "triangles": tri}
    report.meta["scaling_notes"] = ("pixels: whole spheres frames (opencl); lights: wide shading of a "
                                    "512x512 spheres G-buffer; triangles: ray casting an icosphere at 512x512")


def _approximation_paths(report: BenchReport, quick: bool, repeat: int):
    """Approximations against their exact forms, on the same 1M inputs."""
    from . import brdf
    from .cl import call_function

    n = 1 << (16 if quick else 20)
    rng = np.random.default_rng(7)
    c = rng.uniform(1e-3, 1.0, n).astype(np.float32)
    c2 = rng.uniform(1e-3, 1.0, n).astype(np.float32)
    a = rng.uniform(0.01, 1.0, n).astype(np.float32)
    f0 = np.full((n, 3), 0.04, np.float32)
    f90 = np.ones((n, 3), np.float32)
    eta = np.full(n, 1.5, np.float32)

    def pair(name_a, args_a, ref_a, name_b, args_b, ref_b, label):
        ta = time_call(lambda: call_function(name_a, *args_a), repeat=repeat)
        tb = time_call(lambda: call_function(name_b, *args_b), repeat=repeat)
        exact = np.asarray(ref_b, np.float64)
        approx_err = _rel_err(np.asarray(ref_a, np.float64).reshape(exact.shape), exact, 1e-30)
        report.add(f"{label}: {name_a}", "approx", ta, approx_err, f"vs {name_b} (the exact form)")
        got_b = call_function(name_b, *args_b)
        report.add(f"{label}: {name_b}", "approx", tb, _rel_err(got_b, exact, 1e-30), "exact form, float32")
        report.keep("approx", **{f"opencl {name_b}": got_b})

    report.keep("approx", inputs={"cos_i": c, "cos_o": c2, "alpha": a, "eta": eta})
    pair("F_schlick", (c, f0, f90), brdf.F_schlick(c, f0, f90)[:, 0],
         "F_dielectric", (c, eta), brdf.F_dielectric(c, eta), "Fresnel")
    k = (a / 2).astype(np.float32)  # Schlick-GGX approximates Smith with k = alpha/2
    pair("G_schlick_ggx", (c, c2, k), brdf.G_schlick_ggx(c, c2, k),
         "G_smith_separable", (c, c2, a), brdf.G_smith_separable(c, c2, a), "Smith G")
    pair("V_smith_correlated_fast", (c, c2, a), brdf.V_smith_correlated_fast(c, c2, a),
         "V_smith_correlated", (c, c2, a), brdf.V_smith_correlated(c, c2, a), "visibility")

    # pow(x, 5) built-in against pow5's multiplications
    from .cl.microbench import pow5_runner

    x = (1.0 - c).astype(np.float32)
    ref = x.astype(np.float64) ** 5
    for kname in ("pow5_builtin", "pow5_mul"):
        run, fetch = pow5_runner(x, kname)
        t = time_call(run, repeat=repeat)
        got = np.array(fetch())
        report.add(f"x^5: {kname}", "approx", t, _rel_err(got, ref, 1e-30))
        report.keep("approx", **{f"opencl {kname}": got}, pow5_x=x)


def _lobe_paths(report: BenchReport, quick: bool):
    """Lobe resolution: time to build the D lobe mesh, and the error of the
    projected integral of D (exactly 1) by the midpoint rule on a grid of that
    resolution (the numbers a coarse lobe is drawn from)."""
    import pbrviz
    from .lobes import incident_direction, lobe, lobe_values

    mat = pbrviz.Material(roughness=0.3)
    wi = incident_direction(40.0)
    res_list = ((16, 32), (32, 64), (64, 128)) if quick else ((16, 32), (32, 64), (64, 128), (128, 256))
    for nt, nph in res_list:
        t = time_call(lambda: lobe("exact", mat, "D", wi, resolution=(nt, nph), cosine=True), repeat=3)
        th = (np.arange(nt) + 0.5) * (np.pi / 2) / nt
        ph = (np.arange(nph) + 0.5) * 2 * np.pi / nph
        T, P = np.meshgrid(th, ph, indexing="ij")
        d = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
        v = lobe_values("exact", mat, "D", wi, d, cosine=True).reshape(nt, nph)
        integral = float(np.sum(v * np.sin(T)) * (np.pi / 2 / nt) * (2 * np.pi / nph))
        report.add(f"lobe D: {nt}x{nph} grid", "lobe", t, abs(integral - 1.0),
                   "error: |projected integral of D - 1| (midpoint rule)")


def _albedo_paths(report: BenchReport, quick: bool):
    """Directional albedo: sample count against error (reference: 4x the largest count)."""
    import pbrviz

    mat = pbrviz.Material(base_color=1.0, metallic=1.0, roughness=0.2)
    m = pbrviz.model("exact").replace(F="one", diffuse="none")
    counts = (256, 1024, 4096) if quick else (256, 1024, 4096, 16384)
    ref = pbrviz.directional_albedo(m, mat, 0.5, samples=counts[-1] * 16).E[0, 0]
    for s in counts:
        t = time_call(lambda: pbrviz.directional_albedo(m, mat, 0.5, samples=s), repeat=1, warmup=0)
        e = pbrviz.directional_albedo(m, mat, 0.5, samples=s).E[0, 0]
        report.add(f"directional albedo: {s} samples", "albedo", t, abs(e - ref) / ref,
                   "exact GGX, r = 0.2, mu = 0.5")


def _first_frame(report: BenchReport):
    """A fresh process with the kernel cache warm: seconds beyond Python imports."""
    code = ("import time, pbrviz, pbrviz.render.api, pbrviz.render.visibility, pbrviz.render.shading, "
            "pbrviz.scene, pyopencl\nt0 = time.perf_counter()\n"
            "pbrviz.render('spheres', size=(512, 512))\nprint(time.perf_counter() - t0)\n")
    env = dict(os.environ)
    subprocess.run([sys.executable, "-c", code], capture_output=True, env=env, check=True)  # warm the caches
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    t = float(out.stdout.strip().splitlines()[-1])
    report.add("first frame, fresh process (cache warm)", "frame", t, None, "spheres 512x512, after imports")
    report.ratios["first_frame_seconds"] = t


# ------------------------------------------------------------------------ driver

def _ibl_paths(report: BenchReport, quick: bool, repeat: int):
    """Image-based lighting: precomputation, cache, split-sum frame, the reference's Pareto curve."""
    from .ibl_bench import ibl_paths

    ibl_paths(report, quick, repeat)


#: the groups of benchmarks run_bench runs, in order (``only=`` / ``pbrviz bench --only``);
#: the last three only in a full run
BENCH_STEPS = ("peak", "bandwidth", "shading", "culling", "energy", "frames", "parts", "memory",
               "approximations", "lobes", "albedo", "ibl", "binaries", "scaling", "first-frame")


def run_bench(*, quick: bool = False, progress=None, repeat: int | None = None,
              keep_outputs: bool = False, only=None) -> BenchReport:
    """Run every benchmark path and return the report (no files written).

    ``keep_outputs``: keep the raw arrays behind the errors and flags in
    ``report.outputs`` (tests/test_bench.py recomputes them).
    ``only``: a subset of :data:`BENCH_STEPS` to run (default: all); ratios
    whose paths did not run are None.

    >>> run_bench(only=("nosuch",))
    Traceback (most recent call last):
    ...
    ValueError: bench: unknown group 'nosuch'; the groups are: peak, bandwidth, shading, culling, energy, frames, parts, memory, approximations, lobes, albedo, ibl, binaries, scaling, first-frame
    """
    wanted = set(BENCH_STEPS) if only is None else set(only)
    for name in sorted(wanted - set(BENCH_STEPS)):
        raise ValueError(f"bench: unknown group {name!r}; the groups are: {', '.join(BENCH_STEPS)}")
    report = BenchReport(keep_outputs=keep_outputs)
    rep = repeat or (3 if quick else 5)
    from .cl import get_context

    dev = get_context().devices[0]
    report.meta = {"device": dev.name, "platform": dev.platform.name, "python": platform.python_version(),
                   "machine": platform.machine(), "cores": os.cpu_count(), "quick": quick}
    steps = [("peak", lambda: _peak_flops(report, quick)),
             ("bandwidth", lambda: _bandwidth(report, quick)),
             ("shading", lambda: _shading_paths(report, quick, rep)),
             ("culling", lambda: _culling_paths(report, quick, rep)),
             ("energy", lambda: _energy_paths(report, quick, rep)),
             ("frames", lambda: (_frame_paths(report, quick, rep), _mesh_frame_paths(report, quick, rep),
                                 _culled_frame_paths(report, quick, rep), _rgba_frame_paths(report, quick, rep))),
             ("parts", lambda: (_frame_parts(report, quick, rep), _frame_stats(report, quick))),
             ("memory", lambda: _memory_paths(report, quick)),
             ("approximations", lambda: _approximation_paths(report, quick, rep)),
             ("lobes", lambda: _lobe_paths(report, quick)),
             ("albedo", lambda: _albedo_paths(report, quick)),
             ("ibl", lambda: _ibl_paths(report, quick, rep))]
    if not quick:
        steps += [("binaries", lambda: _binary_paths(report)),
                  ("scaling", lambda: _scaling(report, quick)),
                  ("first-frame", lambda: _first_frame(report))]
    assert tuple(n for n, _ in steps) == BENCH_STEPS[:len(steps)]   # one list of names
    steps = [(n, fn) for n, fn in steps if n in wanted]
    for i, (name, fn) in enumerate(steps):
        if progress:
            progress(i, len(steps), name)
        fn()
    if progress:
        progress(len(steps), len(steps), "done")
    flops = report.ratios.get("peak_flops")
    ple = report.ratios.get("pixel_lights_per_second")
    if flops and ple:
        report.ratios["peak_fraction"] = ple * FLOPS_PER_PIXEL_LIGHT / flops
        report.meta["flops_per_pixel_light"] = FLOPS_PER_PIXEL_LIGHT
    report.meta["roofline"] = roofline_points(report)
    for k in ("opencl_vs_numpy_shading", "opencl_vs_vtk_frame", "specialized_vs_generic",
              "culled_vs_unculled", "pixel_lights_per_second", "peak_flops", "peak_fraction",
              "first_frame_seconds", "ibl_cache_speedup", "ibl_split_sum_vs_point_lights",
              "ibl_split_sum_gbuffer_vs_point_lights",
              "ibl_reference_samples_for_dE99_below_1", "ibl_reference_seconds_for_dE99_below_1"):
        report.ratios.setdefault(k, None)
    return report


#: Floating-point operations of one learnopengl pixel-light evaluation, counted
#: by hand from kernels/shade.cl + brdf.cl (vector setup, normalisations with
#: one sqrt and divide each counted as 1, D, G, F per channel, diffuse, accumulate).
FLOPS_PER_PIXEL_LIGHT = 110


def pareto_front(points):
    """Indices of points not dominated in (time, error) (both smaller is better)."""
    idx = []
    for i, (t, e) in enumerate(points):
        if not any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for j, (t2, e2) in enumerate(points) if j != i):
            idx.append(i)
    return idx


def plot_report(report: BenchReport):
    """Run time against error per group, Pareto front marked (matplotlib Figure)."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    groups = [g for g in dict.fromkeys(p.group for p in report.paths)
              if any(q.group == g and q.error is not None for q in report.paths)]
    ncol = min(3, max(len(groups), 1))
    nrow = -(-len(groups) // ncol)
    fig = Figure(figsize=(5.6 * ncol, 4.4 * nrow), dpi=100, layout="constrained")
    for gi, g in enumerate(groups):
        ax = fig.add_subplot(nrow, ncol, gi + 1)
        ps = [p for p in report.paths if p.group == g and p.error is not None]
        pts = [(p.seconds, max(p.error, 1e-17)) for p in ps]
        front = set(pareto_front(pts))
        for i, (p, (t, e)) in enumerate(zip(ps, pts)):
            ax.scatter(t, e, s=40, color="C3" if i in front else "C0", zorder=3)
            label = p.name.split(": ", 1)[-1].replace("opencl ", "").replace(" (1 pixel/work-item, run-time lights)", "")
            ax.annotate(label, (t, e), fontsize=7, xytext=(5, 4 + 9 * (i % 3)), textcoords="offset points",
                        arrowprops=dict(arrowstyle="-", color="0.7", lw=0.5))
        fp = sorted(pts[i] for i in front)
        if fp:
            ax.step([t for t, _ in fp], [e for _, e in fp], where="post", color="C3", lw=1, label="Pareto front")
            ax.legend(fontsize=8, loc="lower left")
        ax.set_xscale("log")
        ax.set_yscale("log")
        for vals, setlim in (([t for t, _ in pts], ax.set_xlim), ([e for _, e in pts], ax.set_ylim)):
            lo, hi = min(vals), max(vals)
            if hi < 10 * lo:  # under a decade: matplotlib labels the minor ticks, which crowd
                mid = math.sqrt(lo * hi)
                setlim(mid / 4, mid * 4)
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("median time per call [s]")
        ax.set_ylabel("max relative error vs float64 (1e-17: the reference)")
        ax.set_title(g, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    r = report.ratios
    fmt = lambda k: "n/a" if r.get(k) is None else f"{r[k]:.3g}"  # noqa: E731
    fig.suptitle(f"pbrviz bench — run time against error ({report.meta.get('device', '')}); OpenCL vs NumPy "
                 f"shading {fmt('opencl_vs_numpy_shading')}x, vs VTK frame {fmt('opencl_vs_vtk_frame')}x, "
                 f"specialised vs generic {fmt('specialized_vs_generic')}x, culled {fmt('culled_vs_unculled')}x",
                 fontsize=11)
    return fig


def write_outputs(report: BenchReport, out_dir: Path | None, json_path: Path | None):
    written = []
    if out_dir is not None:
        p = out_dir / "bench_time_vs_error.png"
        write_atomic(p, lambda t: plot_report(report).savefig(t, format="png"))
        written.append(p)
        if report.meta.get("frame_parts"):
            p = out_dir / "bench_roofline.png"
            write_atomic(p, lambda t: plot_roofline(report).savefig(t, format="png"))
            written.append(p)
    if json_path is not None:
        write_atomic(json_path, lambda t: t.write_text(strict_json(report.to_json(), indent=2)))
        written.append(json_path)
    return written
