"""Figure ``bench``: run time against error from data/bench.json.
"""

from __future__ import annotations

import json
from pathlib import Path

from .common import Figure, _save_mpl


def fig_bench(out: Path, *, size: int = 384) -> Figure:
    """Run time against error with the Pareto front, from the recorded benchmark (data/bench.json)."""
    from pbrviz.bench import BenchReport, PathResult, plot_report

    from pbrviz.scene.builtin import data_dir

    src = data_dir() / "bench.json"  # a recorded full run: timings vary, the figure must not
    data = json.loads(src.read_text())
    rep = BenchReport([PathResult(p["name"], p.get("group", ""), p["seconds"], p["error"], p.get("note", ""))
                       for p in data["paths"]], data.get("ratios", {}), data.get("scaling", {}),
                      data.get("meta", {}))
    fig = plot_report(rep)
    caption = ("Run time against max relative error (vs the float64 NumPy reference) for each group of "
               "paths of one `pbrviz bench` run, Pareto front in red; numbers from data/bench.json "
               f"({rep.meta.get('device', '')}).")
    params = {"source": "data/bench.json", "device": rep.meta.get("device", "")}
    files = _save_mpl(fig, out / "bench_time_vs_error", caption, params, "bench", formats=("png", "pdf", "svg"))
    return Figure("bench", files, caption, params)
