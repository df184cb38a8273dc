"""The explorer's latency: a roughness sweep through the window, each step timed (``pbrviz bench``).

:func:`measure_latency` drives an offscreen :class:`~.desktop.Explorer`, so it
lives with the application: the library's bench never calls the GUI;
``pbrviz bench`` (a full run, or ``--only latency``) adds what it returns to
its report.
"""

from __future__ import annotations

import statistics
import time

from .desktop import Explorer
from .state import ExplorerState

__all__ = ["measure_latency"]


def _pocl_binaries() -> int | None:
    """How many kernel binaries PoCL has compiled into its cache (one per kernel and local
    size; None when the cache folder is unknown)."""
    import os
    from pathlib import Path

    root = os.environ.get("POCL_CACHE_DIR")
    if not root or not Path(root).is_dir():
        return None
    return sum(1 for _ in Path(root).rglob("*.so"))


def measure_latency(size: int = 512, n: int = 40, *, vtk_every: int = 8) -> dict:
    """Time a roughness sweep of ``n`` steps through the explorer at ``size`` × ``size`` panes.

    Each step is one control change, timed to the lobe and both OpenCL panes
    redrawn and the window rendered (``fast_ms``: what a user sees at once;
    median, 90th percentile and maximum). Every ``vtk_every`` steps the VTK
    pane is then made to catch up (``vtk_ms``: its own render_vtk plus the
    window render). The parts (medians): ``lobe_ms`` (lobe computed and
    shown, normals included), ``lobe_eval_ms`` (:func:`pbrviz.lobes.lobe`
    alone), ``pbr_ms`` / ``phong_ms`` (shading into the pane), ``render_ms``
    (the window render: only the changed panes and the changed slider row
    drawn, and the step ends with their new pixels in the window's
    framebuffer) and ``full_render_ms`` (every pane and the whole control
    column drawn). ``new_binaries`` counts the kernel binaries PoCL compiled during
    the sweep (a new local size compiles the kernel again): 0 means no step
    recompiled anything.
    """
    app = Explorer(ExplorerState(), pane_size=size, off_screen=True)
    try:
        app.render()
        for v in (0.2, 0.4):  # warm-up: kernel builds, first renders
            app.set("roughness", v)
            app.flush_vtk()
        full = []
        for _ in range(3):
            t0 = time.perf_counter()
            app._render(full=True)
            full.append(1e3 * (time.perf_counter() - t0))
        bins0 = _pocl_binaries()
        rec = {k: [] for k in ("fast_ms", "lobe_ms", "lobe_eval_ms", "pbr_ms", "phong_ms",
                               "render_ms")}
        vtk = []
        for i in range(int(n)):
            v = round(0.05 + 0.9 * i / max(int(n) - 1, 1), 4)
            t0 = time.perf_counter()
            app.set("roughness", v)
            rec["fast_ms"].append(1e3 * (time.perf_counter() - t0))
            for k in ("lobe", "lobe_eval", "pbr", "phong", "render"):
                rec[f"{k}_ms"].append(1e3 * app.timings.get(k, float("nan")))
            if vtk_every and i % int(vtk_every) == 0:
                t1 = time.perf_counter()
                app.flush_vtk()
                vtk.append(1e3 * (time.perf_counter() - t1))
        bins1 = _pocl_binaries()
        fast = sorted(rec["fast_ms"])
        out = {k: statistics.median(v) for k, v in rec.items()}
        out.update(fast_p90_ms=fast[min(len(fast) - 1, int(0.9 * len(fast)))], fast_max_ms=fast[-1],
                   vtk_ms=statistics.median(vtk) if vtk else float("nan"),
                   full_render_ms=statistics.median(full),
                   new_binaries=None if bins0 is None else bins1 - bins0,
                   size=size, n=int(n), window=tuple(app.plotter.window_size),
                   lobe_points=int(app.lobe_mesh.n_points), diff_levels=app.diff)
        return out
    finally:
        app.close()
