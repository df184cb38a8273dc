"""``pbrviz bench``: every path timed in one run, with its error; ratios, not assertions."""

from __future__ import annotations

import os
from pathlib import Path

from pbrviz.atomic import check_output_dir, check_output_path

from .progress import Bar


def _cmd_bench(args):
    from pbrviz.bench import run_bench, write_outputs

    if args.json:  # every output checked before the runs start
        check_output_path(args.json, exts=(".json",), option="--json")
    check_output_dir(args.out, option="--out")
    only = None
    if args.only:
        from pbrviz.bench import BENCH_STEPS

        groups = BENCH_STEPS + ("latency",)     # latency: the explorer's, measured here (apps)
        only = [g.strip() for a in args.only for g in a.split(",") if g.strip()]
        for g in only:
            if g not in groups:
                raise ValueError(f"--only: unknown group {g!r}; the groups are: {', '.join(groups)}")
    bar = Bar()
    report = run_bench(quick=args.quick, progress=bar.step,
                       only=None if only is None else [g for g in only if g != "latency"])
    bar.close()
    if not args.quick and (only is None or "latency" in only):
        # the explorer's latency, measured here in the application layer (the library never
        # calls the GUI): a roughness change to the redrawn lobe + OpenCL panes, and to VTK's
        from .explorer import measure_latency

        lat = measure_latency(size=512, n=40)
        report.add("explorer: control change -> lobe + OpenCL panes (512^2)", "latency",
                   lat["fast_ms"] / 1e3, None,
                   f"median of a 40-step roughness sweep (p90 {lat['fast_p90_ms']:.0f}, max "
                   f"{lat['fast_max_ms']:.0f} ms): lobe {lat['lobe_ms']:.0f} ms, PBR "
                   f"{lat['pbr_ms']:.0f} ms, Phong {lat['phong_ms']:.0f} ms, window render "
                   f"{lat['render_ms']:.0f} ms (changed panes and slider row only; all "
                   f"{lat['full_render_ms']:.0f} ms); kernels compiled during the sweep: "
                   f"{lat['new_binaries']}")
        report.add("explorer: control change -> VTK pane caught up (512^2)", "latency",
                   lat["vtk_ms"] / 1e3, None, "its own render_vtk, then the window render")
        report.ratios["explorer_latency_ms"] = lat["fast_ms"]
        _web_latency(report, lat["fast_ms"])
    print(report.table())
    for p in write_outputs(report, Path(args.out), Path(args.json) if args.json else None):
        print(f"wrote {p}")


def _web_latency(report, desktop_ms):
    """The web explorer in headless Chromium: a roughness change to the lobe, pbrviz and Phong
    panes shown anew, on the page's clock, with the lobe streamed (remote) or drawn by vtk.js."""
    try:
        from .explorer.browser import measure_web_latency

        for view in ("remote", "local"):
            w = measure_web_latency(size=512, n=10, lobe_view=view)
            server = ", ".join(f"{k} {v:.0f}" for k, v in w["server"].items())
            # where each pane's time went: up (page to server), server, down (to the page), paint
            path = "; ".join(f"{k}: " + " + ".join(f"{part} {v:.0f}" for part, v in p.items())
                             for k, p in w.get("path", {}).items() if p)
            report.add(f"explorer (web, lobe {view}): control change -> panes shown "
                       f"({w.get('pane_px') or 512}^2)",
                       "latency", w["web_ms"] / 1e3, None,
                       f"page clock, median of {w['n']} (max {w['web_max_ms']:.0f} ms, "
                       f"{w['timeouts']} timed out); per pane: lobe {w['lobe_ms']:.0f}, pbrviz "
                       f"{w['pbr_ms']:.0f}, Phong {w['phong_ms']:.0f} ms; desktop "
                       f"{desktop_ms:.0f} ms (goal: desktop + 20 ms); server "
                       f"{w['server_ms']:.0f} ms ({server}); load average "
                       f"{w['load'][0]:.1f}-{w['load'][1]:.1f} on {os.cpu_count()} CPUs"
                       + (f"; ms per pane: {path}" if path else ""))
            report.ratios[f"explorer_web_{view}_ms"] = w["web_ms"]
            for pane in ("lobe", "pbr", "phong"):
                report.ratios[f"explorer_web_{view}_{pane}_ms"] = w[f"{pane}_ms"]
    except (ImportError, RuntimeError) as e:  # no trame / selenium / chromium here: say so
        print(f"explorer (web): not measured: {e}")


def add_parser(subparsers):
    p = subparsers.add_parser(
        "bench", help="time every path against its error (table, JSON, Pareto plot)",
        description="Time every path on the same inputs in one run (warm-up, then the median of "
                    "several runs; kernel builds timed separately), measure each path's error "
                    "against the float64 NumPy reference, print a table, write the run time "
                    "against error plot with the Pareto front. Speeds are ratios from this run.",
        epilog="examples: pbrviz bench --quick --json out/bench.json; pbrviz bench --only frames ibl")
    p.add_argument("--json", metavar="FILE", help="write every path and the ratios as JSON")
    p.add_argument("--quick", action="store_true", help="small sizes (what make test runs)")
    p.add_argument("--out", default="out/bench", help="folder for the plot (default out/bench)")
    p.add_argument("--only", nargs="+", metavar="GROUP",
                   help="run only these groups of paths (names or a comma list): peak, bandwidth, "
                        "shading, culling, energy, frames, parts, memory, approximations, lobes, albedo, "
                        "ibl, textures, cluster (the reference on local Dask workers; needs pbrviz[cluster]); a full "
                        "run also binaries, scaling, first-frame, cluster, latency (the explorer)")
    p.set_defaults(func=_cmd_bench)
