"""What a ``pbrviz bench`` run writes: the run time against error plot (Pareto front per
group), the roofline plot, and the JSON of :meth:`~pbrviz.bench.results.BenchReport.to_json`.

The table ``pbrviz bench`` prints is :meth:`~pbrviz.bench.results.BenchReport.table`
(the report's own text, kept with the record every area fills).

Examples
--------
>>> pareto_front([(1.0, 1e-3), (2.0, 1e-4), (3.0, 1e-3)])
[0, 1]
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..atomic import strict_json, write_atomic
from .results import BenchReport
from .roofline import roofline_points

__all__ = ["pareto_front", "plot_report", "plot_roofline", "write_outputs"]


def pareto_front(points):
    """Indices of points not dominated in (time, error) (both smaller is better).

    Examples
    --------
    >>> pareto_front([(1.0, 1e-3), (2.0, 1e-7), (3.0, 1e-3), (0.5, 1e-2)])   # (time, error)
    [0, 1, 3]
    """
    idx = []
    for i, (t, e) in enumerate(points):
        if not any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for j, (t2, e2) in enumerate(points) if j != i):
            idx.append(i)
    return idx


def plot_report(report: BenchReport):
    """Run time against error per group, Pareto front marked (matplotlib Figure).

    Examples
    --------
    >>> from pbrviz.bench import BenchReport
    >>> rep = BenchReport()
    >>> _ = rep.add("D_ggx: numpy64", "terms", 1e-3, 0.0)
    >>> _ = rep.add("D_ggx: opencl", "terms", 2.5e-4, 3e-7)
    >>> fig = plot_report(rep)                    # one panel per group (matplotlib Agg Figure)
    >>> [ax.get_title() for ax in fig.axes]
    ['terms']
    """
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
    # the ratios this run measured (an --only run has few), on a line of their own: in one
    # line with the device they ran past a one-panel figure's edges
    said = [f"{label} {r[k]:.3g}x" for k, label in (
        ("opencl_vs_numpy_shading", "OpenCL vs NumPy shading"), ("opencl_vs_vtk_frame", "vs VTK frame"),
        ("specialized_vs_generic", "specialised vs generic"), ("culled_vs_unculled", "culled"))
        if r.get(k) is not None]
    fig.suptitle(f"pbrviz bench — run time against error ({report.meta.get('device', '')})"
                 + ("\n" + ", ".join(said) if said else ""), fontsize=11)
    return fig


def plot_roofline(report: BenchReport):
    """Roofline (achieved flop/s against flop/byte, peak and bandwidth of the same run)
    and the frame's parts as stacked bars (matplotlib Figure).

    Examples
    --------
    >>> from pbrviz.bench import BenchReport
    >>> rep = BenchReport(ratios={"peak_flops": 1e11, "memory_bandwidth": 1e10}, meta={
    ...     "frame_stats": dict(pixels=64, covered=32, sphere_hits=32, sphere_tests=64, lights=1, shaded=32),
    ...     "frame_parts": {"size": 8, "kernels": {"fused": {"frame_kernel": 1e-3}, "gbuffer": {}},
    ...                     "seconds": {"fused": {"frame_kernel": 1e-3, "host": 2e-4}}}})
    >>> fig = plot_roofline(rep)                  # the roofline, and the frame's parts as bars
    >>> [ax.get_title()[:30] for ax in fig.axes]
    ['kernels of a warm spheres fram', 'where a warm spheres 8x8 frame']
    """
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


def write_outputs(report: BenchReport, out_dir: Path | None, json_path: Path | None):
    """Write the plots into ``out_dir`` and the JSON to ``json_path`` (either None: skipped).

    The time-vs-error figure only when some path has an error (a run of timing-only
    groups, such as ``--only energy``, has nothing to plot there), the roofline figure
    only when the report has ``frame_parts``; returns the written paths.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from pbrviz.bench import BenchReport
    >>> rep = BenchReport()
    >>> _ = rep.add("D_ggx: opencl", "terms", 2.5e-4, 3e-7)
    >>> out = Path(tempfile.mkdtemp())
    >>> [p.name for p in write_outputs(rep, out, out / "bench.json")]   # no frame_parts: no roofline
    ['bench_time_vs_error.png', 'bench.json']
    >>> times = BenchReport()
    >>> _ = times.add("energy: none", "energy", 1e-2, None)               # timed only
    >>> [p.name for p in write_outputs(times, out, out / "times.json")]
    ['times.json']
    """
    written = []
    if out_dir is not None:
        if any(p.error is not None for p in report.paths):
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
