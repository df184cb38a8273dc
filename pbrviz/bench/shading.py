"""Shading one fixed G-buffer: NumPy float64 and float32 against the OpenCL kernels (step
``shading``), and the cost of each energy compensation (step ``energy``).

The G-buffer is the `spheres` scene's, float32-rounded, shaded by every path;
:func:`shade_inputs` builds the tables the OpenCL shading kernels take (the
culling and scaling steps shade with them too).
"""

from __future__ import annotations

import time

import numpy as np

import pbrviz
from .results import BenchReport, rel_err
from .timing import time_call, time_interleaved
from ..brdf._util import working_dtype
from ..cl.program import build_stats
from ..cl.shade import shade_cl, shade_wide_cl, wide_width
from ..models import material_table
from ..render.shading import display_defines, light_table, shade, view_constants
from ..render.visibility import gbuffer
from ..scene import load_scene

__all__ = ["shade_inputs", "shading_paths", "energy_paths"]


def shade_inputs(scene, gb, m):
    """What the shading paths take for ``scene`` drawn with model ``m``: (material table,
    light table, view constants at ``gb``'s camera, display defines).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.render.visibility import gbuffer
    >>> scene = pbrviz.load_scene("spheres")
    >>> gb = gbuffer(scene, width=8, height=8)
    >>> table, lights, frame, defines = shade_inputs(scene, gb, pbrviz.model("learnopengl"))
    >>> table.shape == (len(scene.material_names()), 36)       # one material row per material
    True
    """
    table = material_table(m, [scene.materials[n] for n in scene.material_names()])
    return table, light_table(scene), view_constants(scene, gb.camera_position), display_defines(scene)


def shading_paths(report: BenchReport, quick: bool, repeat: int):
    """Shading one fixed G-buffer (the `spheres` scene, 4 point lights, learnopengl).

    Examples
    --------
    A run shades 480x270 six ways (~1.5 s at ``quick``), so this shows its building
    block: one small G-buffer shaded by NumPy (float64) and OpenCL (float32).

    >>> import numpy as np
    >>> import pbrviz
    >>> from pbrviz.render.shading import shade
    >>> from pbrviz.render.visibility import gbuffer
    >>> scene, m = pbrviz.load_scene("spheres"), pbrviz.model("learnopengl")
    >>> gb = gbuffer(scene, width=16, height=16)
    >>> ref, _ = shade(gb, scene, m, backend="numpy")
    >>> cl, _ = shade(gb, scene, m, backend="opencl")
    >>> bool(np.abs(cl - ref).max() <= 1e-5 * ref.max())   # float32 rounding only
    True
    """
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
    report.add("shade G-buffer: numpy float32", "shading", t32, rel_err(out32[cov], ref[cov]))
    outs = {"numpy float32": (out32, None)}
    table, lights, frame, dd = shade_inputs(scene, gb, m)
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
        err = rel_err(lin.reshape(h, w, 3)[cov], ref[cov])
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


def energy_paths(report: BenchReport, quick: bool, repeat: int):
    """Energy compensation: the 4-light sphere grid frame shaded by the
    specialised wide kernel with each compensation, against "none" (same run).

    Examples
    --------
    A run shades 480x270 five ways (~2.6 s at ``quick``), so this shows what it
    compares, on a small G-buffer: Kulla-Conty compensation only adds light.

    >>> import pbrviz
    >>> from pbrviz.render.shading import shade
    >>> from pbrviz.render.visibility import gbuffer
    >>> scene, m = pbrviz.load_scene("spheres"), pbrviz.model("learnopengl")
    >>> gb = gbuffer(scene, width=16, height=16)
    >>> none, _ = shade(gb, scene, m, backend="numpy")
    >>> kc, _ = shade(gb, scene, m.replace(multiscatter="kulla-conty"), backend="numpy")
    >>> bool(kc.sum() > none.sum())                # the energy single scattering loses, put back
    True
    """
    w, h = (480, 270) if quick else (1920, 1080)
    scene = load_scene("spheres")
    gb = gbuffer(scene, backend="opencl", width=w, height=h)
    gb.position = np.asarray(gb.position, np.float32)
    gb.normal = np.asarray(gb.normal, np.float32)
    base = pbrviz.model("learnopengl")
    variants = {"none": base, "kulla-conty": base.replace(multiscatter="kulla-conty"),
                "scale": base.replace(multiscatter="scale"), "layered diffuse": base.replace(diffuse="layered"),
                "kulla-conty + layered": base.replace(multiscatter="kulla-conty", diffuse="layered")}
    paths = {}
    for label, m in variants.items():
        table, lights, frame, dd = shade_inputs(scene, gb, m)
        out = (np.empty((h * w, 3), np.float32), np.empty((h * w, 3), np.uint8))   # as an interactive loop
        paths[label] = (lambda m=m, table=table, lights=lights, frame=frame, dd=dd, out=out:
                        shade_wide_cl(gb, table, lights, frame, m, dd, out=out))
        paths[label]()  # build
    times = time_interleaved(paths, repeat=max(repeat, 7))   # same rounds: the ratios compare
    for label, t in times.items():
        report.add(f"energy: learnopengl, multiscatter/diffuse {label}", "energy", t, None,
                   f"{w}x{h} spheres, 4 point lights, wide specialised; {t / times['none']:.3f} x none")
    report.ratios["kulla_conty_vs_none"] = times["kulla-conty"] / times["none"]
    report.ratios["scale_vs_none"] = times["scale"] / times["none"]
    report.ratios["layered_vs_none"] = times["layered diffuse"] / times["none"]
    report.ratios["kulla_conty_layered_vs_none"] = times["kulla-conty + layered"] / times["none"]
