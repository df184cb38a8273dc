"""The report pages of the documentation, written from the recorded JSON at build time.

Four pages: ``reports/performance.md`` (from ``data/bench.json``, written by
``pbrviz bench --json``), ``reports/stability.md`` and ``reports/accuracy.md``
(from ``data/stress.json``, written by ``pbrviz stress --json``, and the
bench's error columns), and ``reports/crosscheck.md`` (from
``data/crosscheck/*.json``, written by ``pbrviz crosscheck --json``). Every
measured number on these pages is read from those files when the docs are
built, so it appears once and cannot disagree with itself; the prose around
the tables names mechanisms, not numbers. Guard values come from
:mod:`pbrviz.constants`, the source the kernels get them from.

Each ``*_page`` function takes the parsed JSON and returns the Markdown text
(the tests call them on small inputs); :func:`write_reports` writes the pages,
leaving a file alone when its text is unchanged, so Sphinx rebuilds only what
changed. The pages are committed (the README links to them) and
``tests/test_docs.py`` checks they are what the data gives; after a new recorded
run, ``python docs/_ext/pbrviz_reports.py`` rewrites them (``make docs`` does too).
"""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

REPORTS = ("performance", "stability", "accuracy", "crosscheck")


# --------------------------------------------------------------------------- formatting

def fmt_time(s) -> str:
    """Seconds as µs / ms / s with three significant digits (``-`` for none)."""
    if s is None or (isinstance(s, float) and not math.isfinite(s)):
        return "-"
    if s == 0:
        return "0"
    if s < 1e-3:
        return f"{s * 1e6:.3g} µs"
    if s < 1:
        return f"{s * 1e3:.3g} ms"
    return f"{s:.3g} s"


def fmt_num(x, digits: int = 3) -> str:
    """A number with ``digits`` significant digits, scientific below 1e-3 and above 1e5."""
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if not math.isfinite(x):
        return "∞" if x > 0 else ("−∞" if x < 0 else "NaN")
    if x == 0:
        return "0"
    if abs(x) < 1e-3 or abs(x) >= 1e5:
        m, e = f"{x:.{digits - 1}e}".split("e")
        m = m.rstrip("0").rstrip(".") if "." in m else m
        return f"{m}e{int(e)}"
    if abs(x) >= 10 ** digits:     # 1142, not 1.14e+03
        return f"{x:.0f}"
    return f"{x:.{digits}g}"


def fmt_pct(x, digits: int = 2) -> str:
    """A fraction as a percentage; a fraction below 1 never shows as 100 % (more digits)."""
    if x is None:
        return "-"
    text = f"{100 * x:.{digits}f}"
    while x < 1 and float(text) >= 100 and digits < 8:
        digits += 1
        text = f"{100 * x:.{digits}f}"
    return f"{text} %"


def table(header, rows) -> str:
    """A Markdown table; ``|`` inside cells is escaped."""
    def cell(v):
        return str(v).replace("|", "\\|").replace("\n", " ")
    out = ["| " + " | ".join(cell(h) for h in header) + " |",
           "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(out)


def _source(what: str, command: str) -> str:
    return (f"```{{admonition}} Where these numbers come from\n{what}, written by\n"
            f"`{command}`. This page is generated from it (`docs/_ext/pbrviz_reports.py`): "
            "after a new run, `python docs/_ext/pbrviz_reports.py` (or `make docs`) rewrites "
            "the page.\n```\n")


def _missing(name: str, command: str) -> str:
    return (f"```{{note}}\nThis checkout has no `{name}`. Make it with `{command}` and build "
            "the documentation again.\n```\n")


# --------------------------------------------------------------------------- performance

#: The performance goals of the project, as (ratio key or path name, how to read it,
#: comparison, goal, stretch goal or None, unit). The measured side is always read
#: from ``data/bench.json``; a goal is a number the project chose, not a measurement.
GOALS = [
    ("opencl_vs_vtk_frame", "warm `spheres` frame 1024², `pbrviz.render` against VTK's PBR render",
     ">=", 40, 50, "×"),
    ("path:frame spheres 1024^2: pbrviz opencl, render() (fused pass)",
     "warm `spheres` frame 1024², `pbrviz.render`", "<=", 14e-3, 10e-3, "s"),
    ("opencl_vs_numpy_shading", "OpenCL wide shading against NumPy float64 (1920×1080 G-buffer)",
     ">=", 100, None, "×"),
    ("culled_vs_unculled", "256 windowed lights: culled against unculled", ">=", 10, None, "×"),
    ("pixel_lights_per_second_256_culled", "(covered pixel, light) pairs per second, culled",
     ">=", 5e8, None, "/s"),
    ("ibl_split_sum_vs_point_lights", "split-sum frame (`spheres-studio`) against the 4-light frame",
     "<=", 2, None, "×"),
    ("ibl_cache_speedup", "IBL precomputation: computed against loaded from the disk cache",
     ">=", 20, None, "×"),
    ("first_frame_seconds", "first frame of a fresh process (cache warm), beyond the imports",
     "<=", 1, None, "s"),
    ("explorer_latency_ms", "explorer: control change to the lobe and OpenCL panes redrawn (512²)",
     "<=", 50, None, "ms"),
    ("rss_growth_mib_per_1000_frames", "resident memory growth over 1000 warm frames",
     "<=", 1, None, "MiB"),
]


def _path(bench: dict, name: str):
    return next((p for p in bench.get("paths", []) if p["name"] == name), None)


def _goal_value(bench, key):
    if key.startswith("path:"):
        p = _path(bench, key[5:])
        return None if p is None else p["seconds"]
    return bench.get("ratios", {}).get(key)


def _fmt_unit(v, unit):
    if v is None:
        return "not in this run"
    if unit == "×":
        return f"{fmt_num(v)}×"
    if unit == "s":
        return fmt_time(v)
    if unit == "ms":
        return f"{fmt_num(v)} ms"
    if unit == "MiB":
        return f"{fmt_num(v)} MiB"
    return f"{fmt_num(v)} {unit}"


def goal_rows(bench: dict) -> list:
    """(what, measured, goal, verdict) for every entry of :data:`GOALS`."""
    rows = []
    for key, what, cmp, goal, stretch, unit in GOALS:
        v = _goal_value(bench, key)
        goal_txt = ("≥ " if cmp == ">=" else "≤ ") + _fmt_unit(goal, unit)
        if stretch is not None:
            goal_txt += ", stretch " + _fmt_unit(stretch, unit)
        if v is None:
            verdict = "-"
        else:
            ok = v >= goal if cmp == ">=" else v <= goal
            verdict = "met" if ok else "**not met**"
            if ok and stretch is not None:
                verdict = "stretch met" if (v >= stretch if cmp == ">=" else v <= stretch) else "met"
        rows.append((what, _fmt_unit(v, unit), goal_txt, verdict))
    return rows


GROUP_TITLES = {
    "peak": "Machine peak", "shading": "Shading a G-buffer", "culling": "Light culling",
    "energy": "Energy compensation", "frame": "Whole frames", "parts": "A frame's parts",
    "memory": "Memory over many frames", "approx": "Approximations (time and error)",
    "lobe": "Lobe grids", "albedo": "Directional albedo", "ibl": "Image-based lighting",
    "ibl-mc": "The Monte Carlo reference", "binaries": "Calls left in the kernel binaries",
    "latency": "The explorer",
}


def performance_page(bench: dict | None) -> str:
    """The performance report (Markdown) from the parsed ``data/bench.json``."""
    cmd = "pbrviz bench --json data/bench.json --out out/bench"
    L = ["# Performance", ""]
    if bench is None:
        return "\n".join(L + [_missing("data/bench.json", cmd)])
    meta, ratios = bench.get("meta", {}), bench.get("ratios", {})
    L += [_source("Every number below is from `data/bench.json`", cmd), ""]
    L += ["`pbrviz bench` times every path on the same inputs in one run: a warm-up, then the "
          "median of several runs; paths that are compared are timed in the same interleaved "
          "rounds (each timed call right after an untimed call of the same path, rounds in a "
          "balanced order), so a ratio is a same-run ratio. Each path's error against the "
          "float64 NumPy reference is beside its time. Speed is measured here and never "
          "asserted in the tests.", ""]
    L += ["## The run", ""]
    rows = [("device", meta.get("device", "-")), ("platform", meta.get("platform", "-")),
            ("CPU cores", meta.get("cores", "-")), ("Python", meta.get("python", "-")),
            ("quick run", fmt_num(bool(meta.get("quick", False))))]
    if "peak_flops" in ratios:
        rows.append(("measured peak (float16 multiply-add)", f"{ratios['peak_flops'] / 1e9:.1f} GFLOP/s"))
    if "memory_bandwidth" in ratios:
        rows.append(("measured memory bandwidth", f"{ratios['memory_bandwidth'] / 1e9:.1f} GB/s"))
    L += [table(("", "value"), rows), ""]
    L += ["The machine's speed varies between runs (a shared machine most of all); the ratios "
          "of paths timed in the same rounds move much less than the times themselves.", ""]

    L += ["## Goals", "", "The project's goals for a few of these numbers, and this run against "
          "them:", "", table(("measure", "this run", "goal", ""), goal_rows(bench)), ""]

    L += ["## Ratios", "", "Every ratio the run recorded (`ratios` in the JSON):", ""]
    L += [table(("ratio", "value"), [(f"`{k}`", fmt_num(v)) for k, v in ratios.items()]), ""]

    groups: dict = {}
    for p in bench.get("paths", []):
        groups.setdefault(p["group"], []).append(p)
    L += ["## Every path", "", "Time is the median wall time of one call; error is the path's "
          "largest relative error against the float64 reference (or what the note says).", ""]
    for g, paths in groups.items():
        L += [f"### {GROUP_TITLES.get(g, g)}", ""]
        L += [table(("path", "time", "error", "note"),
                    [(p["name"], fmt_time(p["seconds"]) if g != "binaries" else "-",
                      fmt_num(p["error"]), p.get("note") or "") for p in paths]), ""]

    fp = meta.get("frame_parts")
    if fp:
        L += ["## Where a frame's time goes", "",
              f"A warm `spheres` frame at {fp.get('size', '?')}², the fused pass and the G-buffer "
              "path, split into device time per kernel (OpenCL profiling events) and host time "
              "(wall time minus device time):", ""]
        for path, parts in fp.get("seconds", {}).items():
            total = fp.get("totals", {}).get(path)
            rows = [(k, fmt_time(v)) for k, v in parts.items()]
            if total is not None:
                rows.append(("**total**", fmt_time(total)))
            L += [f"**{path}**", "", table(("part", "time"), rows), ""]
    roof = meta.get("roofline")
    if roof:
        peak, bw = ratios.get("peak_flops"), ratios.get("memory_bandwidth")
        L += ["## Against the roofline", "",
              "Each kernel's achieved flop rate (hand-counted flops) and DRAM traffic, against "
              "the peak and bandwidth measured in the same run (figure `roofline`):", ""]
        rows = []
        for r in roof:
            rows.append((r["kernel"], r.get("path", ""), fmt_time(r["seconds"]),
                         f"{r['flop_per_s'] / 1e9:.1f}",
                         fmt_pct(r["flop_per_s"] / peak, 1) if peak else "-",
                         f"{r['bytes_per_s'] / 1e9:.2f}",
                         fmt_pct(r["bytes_per_s"] / bw, 1) if bw else "-"))
        L += [table(("kernel", "path", "time", "GFLOP/s", "of peak", "GB/s", "of bandwidth"), rows), ""]
    sc = bench.get("scaling")
    if sc:
        L += ["## Scaling", "", meta.get("scaling_notes", ""), ""]
        for what, series in sc.items():
            L += [table((what, "time"), [(fmt_num(int(k)), fmt_time(v)) for k, v in series.items()]), ""]
    mem = meta.get("memory")
    if mem:
        L += ["## Memory", "", "Resident set size (start, middle, end) and page faults per frame "
              "over many warm frames: a flat line means no per-frame allocation.", ""]
        L += [table(("loop", "frames", "size", "RSS MiB", "faults/frame"),
                    [(k, v.get("frames"), v.get("size"),
                      " → ".join(f"{x:.1f}" for x in v.get("rss_mib", [])),
                      fmt_num(v.get("faults_per_frame"))) for k, v in mem.items()]), ""]
    bc = meta.get("binary_calls")
    if bc:
        L += ["## Out-of-line calls in the kernel binaries", "",
              "Calls PoCL leaves in each kernel's machine code (counted in its cache with "
              "`objdump -d`), with PoCL's own built-ins and with `kernels/inline.h`:", ""]
        names = sorted(set(bc.get("builtin", {})) | set(bc.get("inline", {})))
        def n(side, k):
            v = bc.get(side, {}).get(k)
            return "-" if v is None else v["calls"]
        L += [table(("kernel", "PoCL's built-ins", "inline.h"), [(k, n("builtin", k), n("inline", k))
                                                                  for k in names]), ""]
    L += [WHAT_MAKES_A_FRAME_FAST, ""]
    return "\n".join(L)


WHAT_MAKES_A_FRAME_FAST = """\
## What makes a frame fast

- **One fused pass** (`kernels/frame.cl`): ray cast, shading, tone map and
  encode in one kernel, 16 pixels per work-item, per-tile sphere lists, the
  float64 hit refinement vectorised, 8-bit pixels out. Meshes go through the
  BVH with the 16 rays of a work-item traversing it together
  (`kernels/bvh_packet.h`); many lights are culled per work-item from the box
  of its 16 points (`kernels/frame_cull.h`); environments lit by the split sum
  or drawn as the background run in the same pass. `pbrviz.render` takes it
  wherever it can draw the scene (no shadows, not the Monte Carlo reference)
  and it gives the G-buffer path's bytes exactly (`tests/test_frame.py`). A
  fused frame's `linear` and `gbuffer` are drawn on first use by the G-buffer
  path, which also serves shadows, `.npy`/`.exr` output and the VTK
  cross-check.
- **Inlined built-ins** (`kernels/inline.h`): PoCL leaves `select`, `sqrt`,
  `fmax`, `clamp`, `dot`, `normalize`, vector loads and shuffles as out-of-line
  calls that spill the vector registers. The header replaces them with
  inlinable code computing the same bits, on PoCL CPU devices only
  (`-DPBRVIZ_INLINE_BUILTINS=1`, `pbrviz.cl.program.inline_builtins`;
  `tests/test_inline.py` compares special values and whole renders byte for
  byte). The calls left are in the table above.
- **Display bytes looked up** (`kernels/display_lut.h`,
  `pbrviz.cl.display_lut`): the 8-bit value of a tone-mapped channel steps up
  by one at 255 thresholds, so the kernels read it from a table made on the
  device from their own encode instead of calling `log2`/`exp2`. Where the
  encode is not monotone next to a step those floats are computed as before;
  `pbrviz stress` checks every float32 for the built-in displays (the
  stability report), and `PBRVIZ_DISPLAY_LUT=0` turns the tables off.
- **Little host work per frame**: a `Renderer` keeps each frame's launch
  (`FusedKernel.prepare` → `FusedPlan`) per checked scene, model, size and
  options; the scene's check is kept by one pickle of the scene; the fused
  kernel's arguments are set only where they changed
  (`pbrviz.cl.program.enqueue_kept`); `pbrviz.render` hands out the kernel's
  own output arrays from a pool per size.
- **No per-frame allocation**: zero-copy (`USE_HOST_PTR`) output buffers per
  size, device tables by content, sphere tiles per camera, material tables per
  model and materials; program look-up is a dict hit by name; a fixed local
  size and a padded global size. The memory table above shows it.
- **Light culling on the device** (`kernels/tiles.cl`): tile boxes and light
  lists in one kernel, kept on the device; the shading loop is bounded by each
  tile's own count.

What still limits a frame is arithmetic, not memory: the kernels sit far
below the memory roof (the roofline table), and the hottest instructions in a
`perf` profile of a warm frame loop are divides and square roots.
"""


# --------------------------------------------------------------------------- stability

#: Why each guard of pbrviz.constants exists and what a user sees at its limit (words;
#: the values are read from pbrviz.constants, the measured changes from the stress JSON).
GUARDS = [
    ("ALPHA_MIN", "alpha ≥ {v}", "roughness 0 makes D a delta (0/0 at the peak)",
     "roughness 0 is a very sharp highlight, not a mirror; a point light shows as a pin-point"),
    ("SEED_SPEC_EPS", "4 NoV NoL + {v}", "the seed's guard (`learnopengl` only)",
     "specular goes smoothly to 0 at grazing angles"),
    ("SEED_D_DENOM_MIN", "max(denom, {v})", "the seed's DistributionGGX guard (variant `ggx-seed` only)",
     "caps the peak for small roughness: wrong, and shown as such"),
    ("VTK_DOT_MIN", "cosines in [{v}, 1]", "VTK's clamps (`vtk` preset only)",
     "surfaces facing away from a light still get a trace of it, as in VTK"),
    ("VTK_D_DENOM_MIN", "max(π d², {v})", "VTK's D guard (the `vtk-bytes` variant only)",
     "caps VTK's peak at very small roughness"),
    ("FILAMENT_MIN_ROUGHNESS", "r ≥ {v}", "Filament's fp32 limit (`filament` only)",
     "smaller roughness renders as this one"),
    ("FILAMENT_MIN_NOV", "NoV ≥ {v}", "Filament's silhouette clamp (`filament` only)",
     "the visibility term stays finite at the silhouette"),
    ("COS_DIV_MIN", "{v}", "the seed's Phong written as an f_r divides by NoL",
     "a light at the horizon contributes nothing"),
    ("LEN2_MIN", "|wi + wo|² > {v}", "wi = −wo leaves the half vector undefined",
     "the specular term is 0 there, the diffuse term stays"),
    ("POINT_LIGHT_MIN_DIST2", "d² ≥ {v}", "1/d² at d = 0",
     "a light on the surface is very bright but finite"),
    ("MS_E_MIN", "E ≥ {v}", "the scale compensation divides by the albedo E(μ)",
     "the factor is held at grazing views of strongly shadowing models"),
]

#: The float32 range of scene values (pbrviz.constants), with the reason in words.
SCENE_RANGE = [
    ("SCENE_COORD_MAX", "coordinates: positions, centres, points, focal points, translations, "
     "mesh vertices", "each within ±{v}", "the ray terms square them; float32 still resolves "
     "a small fraction of a unit there"),
    ("SCENE_VALUE_MAX", "other numbers without a tighter range: intensities, radii, sizes, "
     "exposure, scales", "at most {v}", "intensity × colour × 1/d² stays far below float32's "
     "largest number, leaving room for the BRDF"),
    ("SCENE_POSITIVE_MIN", "positive lengths, scales, exposure; direction vectors' length",
     "at least {v}", "their square and 1/square stay normal float32 numbers"),
    ("SCENE_COLOR_MAX", "light colours, ambient (channels)", "in [0, {v}]",
     "a tint; brightness goes in `intensity`"),
]


def _err(v) -> float:
    """An error from the strict JSON, where an infinite error is written as ``null``."""
    return math.inf if v is None else float(v)


def _where(at: dict) -> str:
    """The inputs of a worst case (the measures beside them left out)."""
    return ", ".join(f"{k} = {_short(v)}" for k, v in at.items()
                     if k not in ("max_rel", "underestimates", "rel"))


def _constant(name):
    import pbrviz.constants as c

    return getattr(c, name, None)


def _short(v) -> str:
    if isinstance(v, float):
        return fmt_num(v)
    if isinstance(v, list):
        return "(" + ", ".join(_short(x) for x in v[:3]) + ")"
    return str(v)


def stability_page(stress: dict | None) -> str:
    """The stability report (Markdown) from the parsed ``data/stress.json``."""
    cmd = "pbrviz stress --json data/stress.json --out out/stress"
    L = ["# Stability", ""]
    L += ["Every guard pbrviz applies, and what float32 does to every kernel at the edges of "
          "its domain. The guard values are those of `pbrviz/constants.py` (the kernels get "
          "the same values as `-D` defines); the measurements are from `pbrviz stress`.", ""]
    L += ["## The guards", ""]
    rows = []
    for name, value, why, seen in GUARDS:
        v = _constant(name)
        if v is None:
            continue
        rows.append((f"`{name}`", value.format(v=fmt_num(v)), why, seen))
    L += [table(("guard", "value", "why", "what you see at the limit"), rows), ""]
    L += ["Two more decisions are formulas, not constants: GGX's D computes 1 − NoH² as "
          "\\|n × h\\|² (no cancellation near the peak; the textbook form `D_ggx_textbook` is "
          "kept for comparison), and every model answers below the horizon by its own rule "
          "(`exact` and Phong: f_r = 0 when NoL ≤ 0 or NoV ≤ 0; the seed: max(·, 0); VTK: its "
          "clamps; Filament: its NoV clamp), never with NaN.", ""]
    L += ["## The float32 range of scene values", "",
          "Every number a scene gives reaches the float32 kernels; the scene validator accepts "
          "only values whose products in the kernels stay finite (`tests/test_bad_scenes.py` "
          "renders scenes at these bounds on both backends):", ""]
    rows = [(what, acc.format(v=fmt_num(_constant(name))), why) for name, what, acc, why in SCENE_RANGE
            if _constant(name) is not None]
    bpp = _constant("RENDER_BYTES_PER_PIXEL") or {}
    rows.append(("image side", "1 … 16384 px, within the memory available ("
                 + ", ".join(f"{b} B/px {k}" for k, b in bpp.items()) + ")", "refused before allocating"))
    L += [table(("value", "accepted", "why"), rows), ""]

    if stress is None:
        return "\n".join(L + [_missing("data/stress.json", cmd)])
    L += ["## Float32 against float64", "", _source("The tables below are from `data/stress.json`", cmd), ""]
    d = stress.get("definitions", {})
    L += [f"Every term kernel and every preset's f_r is evaluated in float32 twice (`opencl`: the "
          f"kernel; `numpy32`: the NumPy twin in float32) against the float64 twin on identical "
          f"float32-rounded inputs, in named regimes. A result is **flagged** when "
          f"{d.get('unstable', 'its error exceeds what the conditioning explains')}, the "
          f"explained error being {d.get('explained', '')}: then the error comes from how the "
          f"formula is written, not from the problem. Relative error is "
          f"{d.get('relative_error', '')}; the accuracy domain is {d.get('accuracy_domain', '')}.",
          ""]
    mode = "quick" if stress.get("quick") else "full"
    L += [f"This run: {mode}, seed {stress.get('seed')}, {fmt_num(stress.get('seconds'))} s.", ""]
    rows_by_fn: dict = {}
    for r in stress.get("regimes", []):
        rows_by_fn.setdefault(r["function"], []).append(r)
    out = []
    for fn, rs in rows_by_fn.items():
        worst = max(rs, key=lambda r: (_err(r["max_rel"]), r["flagged"]))
        per = {b: max((_err(r["max_rel"]) for r in rs if r["backend"] == b), default=None)
               for b in ("opencl", "numpy32")}
        dom = max(_err(r["max_rel_domain"]) for r in rs)
        ulps = max(_err(r["max_ulps"]) for r in rs)
        nan, inf = sum(r["nan"] for r in rs), sum(r["inf"] for r in rs)
        flagged = sorted({f"{r['regime']} ({r['backend']})" for r in rs if r["flagged"]})
        out.append((f"`{fn}`", worst["regime"], fmt_num(per["opencl"]), fmt_num(per["numpy32"]),
                    fmt_num(dom), fmt_num(ulps, 2), f"{nan} / {inf}",
                    ", ".join(flagged) if flagged else "no"))
    L += [table(("function", "worst regime", "max rel. error opencl", "numpy32", "in the domain",
                 "ulps", "NaN / Inf", "flagged"), out), ""]
    L += [f"Composite f_r of every preset on valid input, both float32 paths: "
          f"**{stress.get('nan_count')} NaN, {stress.get('inf_count')} Inf**. (`Lambda_ggx` is "
          "Inf below the horizon by design.)", ""]
    us = stress.get("unstable", [])
    if us:
        best: dict = {}
        for u in us:
            key = (u["function"], u["regime"])
            r = u["ratio"] if u["ratio"] is not None else math.inf
            if key not in best or r > (best[key]["ratio"] or math.inf):
                best[key] = u
        L += ["### The flagged results", "", "The worst input of each flagged function and regime: "
              "the observed error, the error the conditioning explains, and where.", ""]
        rows = []
        for u in sorted(best.values(), key=lambda u: -(u["ratio"] if u["ratio"] is not None else math.inf)):
            at = ", ".join(f"{k} = {_short(v)}" for k, v in (u.get("at") or {}).items())
            rows.append((f"`{u['function']}`", u["regime"], u["backend"], fmt_num(u["observed"]),
                         fmt_num(u["explained"]) + ("" if u.get("relative", True) else " (abs.)"),
                         "∞" if u["ratio"] is None else f"×{u['ratio']:.0f}", at))
        L += [table(("function", "regime", "backend", "observed", "explained", "ratio", "at"), rows), ""]
    g = stress.get("guards")
    if g:
        L += ["## What each guard changes", "", "Guarded against unguarded evaluation in float64: "
              "the largest relative change \\|a − b\\| / max(\\|a\\|, \\|b\\|) and where it happens.", ""]
        rows = [(f"`{k}`", fmt_num(v.get("max_rel_change")),
                 ", ".join(f"{a} = {_short(b)}" for a, b in (v.get("where") or {}).items()),
                 v.get("at_limit", "")) for k, v in g.items()]
        L += [table(("guard", "max change", "where", "at the limit"), rows), ""]
    dl = (stress.get("approximations") or {}).get("display_lut")
    if dl:
        L += ["## The display tables", "", "Bytes looked up in `kernels/display_lut.h` against "
              "the bytes the kernels compute, on the device:", ""]
        rows = []
        for r in dl:
            what = "every float32 (2³²)" if "floats" not in r else f"{fmt_num(r['floats'])} floats around the steps"
            choice = "sRGB" if r["encoding"] == "srgb" else f"gamma, 1/γ = {r['inv_gamma']:.6g}"
            rows.append((choice, what, r["mismatches"] if r["table"] else "no table (computed)",
                         r.get("band_ulps", "-")))
        L += [table(("encoding", "floats checked", "differ", "computed band (ulps)"), rows), ""]
    L += ["The heat maps of `pbrviz stress` (written to `out/stress/`) are in the gallery: "
          "[Stability](../gallery/fig_06_stability)."]
    return "\n".join(L) + "\n"


# --------------------------------------------------------------------------- accuracy

def accuracy_page(stress: dict | None, bench: dict | None) -> str:
    """The accuracy report: approximations against exact forms, energy, quadratures, IBL."""
    L = ["# Accuracy", ""]
    L += ["How far each approximation pbrviz offers is from the exact formula or the ground "
          "truth, measured in float64 (these are modelling errors, not rounding; rounding is "
          "the [stability report](stability)).", ""]
    if stress is None and bench is None:
        return "\n".join(L + [_missing("data/stress.json", "pbrviz stress --json data/stress.json")])
    ap = (stress or {}).get("approximations") or {}
    if ap:
        L += ["## Approximate terms", "", _source("From `data/stress.json`",
                                                 "pbrviz stress --json data/stress.json"), ""]
        rows = []
        v = ap.get("V_smith_correlated_fast")
        if v:
            w = v.get("worst", {})
            under = all(r.get("underestimates") for r in v.get("by_alpha", []))
            rows.append(("`V_smith_correlated_fast` (Hammon 2017) against `V_smith_correlated`",
                         fmt_pct(v["max_rel"], 1),
                         _where(w), "always below the exact value" if under else "on both sides"))
        f = ap.get("F_schlick")
        if f:
            w = f.get("worst", {})
            rows.append(("`F_schlick` against `F_dielectric` (ior 1.5)", fmt_pct(f["max_rel"], 1),
                         _where(w), ""))
        L += [table(("approximation", "max relative error", "worst at", ""), rows), ""]
        if v and v.get("by_alpha"):
            L += ["The fast visibility by alpha:", "",
                  table(("alpha", "max relative error"),
                        [(fmt_num(r["alpha"]), fmt_pct(r["max_rel"], 1)) for r in v["by_alpha"]]), ""]
        dp = ap.get("D_ggx_near_peak_float32")
        if dp:
            L += ["### GGX D next to its peak, float32", "",
                  "Max relative error over sin²θ_h ≤ 1e-4, by roughness (OpenCL / NumPy float32):", ""]
            rs = sorted({r["roughness"] for rows_ in dp.values() for r in rows_})
            rows = []
            for name, rows_ in dp.items():
                by = {r["roughness"]: r for r in rows_}
                rows.append([f"`{name}`"] + [f"{fmt_num(by[r]['opencl'], 2)} / {fmt_num(by[r]['numpy32'], 2)}"
                                             if r in by else "-" for r in rs])
            L += [table(["formula"] + [f"r = {fmt_num(r)}" for r in rs], rows), ""]
    en = (stress or {}).get("energy")
    if en:
        L += ["## Energy: the white furnace", "",
              "The largest directional albedo E(μ) with F = 1 and no diffuse (a model that gains "
              "energy would exceed 1 by more than the quadrature error), and with each energy "
              "compensation the largest \\|E − 1\\|:", ""]
        rows = []
        for name, rec in en.items():
            for b in ("numpy", "opencl"):
                e = rec.get(b)
                if e:
                    rows.append((f"`{name}`", b, "single scattering", fmt_num(e["max_E"], 5),
                                 f"r = {_short(e['at'].get('roughness'))}, μ = {_short(e['at'].get('mu'))}"))
            for mode, by in (rec.get("compensated") or {}).items():
                for b, e in by.items():
                    rows.append((f"`{name}`", b, mode, f"|E − 1| = {fmt_num(e['max_dev'], 2)}",
                                 f"r = {_short(e['at'].get('roughness'))}, μ = {_short(e['at'].get('mu'))}"))
        L += [table(("model", "backend", "scattering", "max E", "at"), rows), ""]
    ie = ap.get("ibl_edges")
    if ie:
        L += ["## Image-based lighting at its edges", ""]
        rows = []
        for a, e in (ie.get("mirror") or {}).items():
            rows.append((f"prefilter at alpha {fmt_num(float(a))} against the mirror lookup (max relative difference)", fmt_num(e.get("numpy_max_rel"), 2),
                         fmt_num(e.get("opencl_max_rel"), 2)))
        for k, v in (ie.get("bright_suns") or {}).items():
            m = re.fullmatch(r"r([0-9.e+-]+)_E([0-9.e+-]+)", k)
            sun = f"a sun of radius {m.group(1)}° and irradiance {m.group(2)}" if m else f"sun {k}"
            rows.append((f"{sun}: irradiance map against the exact sum", fmt_pct(v["irradiance_map_rel_err"]), ""))
            rows.append((f"{sun}: SH-9 irradiance against the exact sum", fmt_pct(v["sh9_rel_err"], 1), ""))
        for r, v in (ie.get("table_r0") or {}).items():
            rows.append((f"BRDF table at r = {fmt_num(float(r))}, μ = 0.5: 1 − (A + B)",
                         fmt_num(v["one_minus_E"], 2), ""))
        L += [table(("check", "NumPy", "OpenCL"), rows), ""]
    if bench is not None:
        groups: dict = {}
        for p in bench.get("paths", []):
            if p["group"] in ("approx", "lobe", "albedo", "ibl-mc") or (p["group"] == "ibl" and p["error"] is not None):
                groups.setdefault(p["group"], []).append(p)
        if groups:
            L += ["## Error against cost", "", _source("From `data/bench.json`",
                                                      "pbrviz bench --json data/bench.json"), ""]
            L += ["The bench records each path's error beside its time (the figure `bench` plots "
                  "them with the Pareto front):", ""]
            for g, paths in groups.items():
                L += [f"### {GROUP_TITLES.get(g, g)}", "",
                      table(("path", "time", "error", "what the error is"),
                            [(p["name"], fmt_time(p["seconds"]), fmt_num(p["error"]), p.get("note") or "")
                             for p in paths]), ""]
    L += ["The split sum's error map against the Monte Carlo reference, by roughness and view "
          "angle, is the gallery's [IBL error](../gallery/fig_11_ibl_error) figure; "
          "`python -c \"from pbrviz.ibl_report import compare_paths; "
          "print(compare_paths('spheres-studio', model='filament', size=96).stats)\"` "
          "prints its ΔE statistics for one model. The energy-compensation tables are checked "
          "by `pbrviz tables --check` and measured in the white furnace by "
          "`pbrviz tables --furnace`.", ""]
    return "\n".join(L)


# --------------------------------------------------------------------------- cross-check

def crosscheck_page(reports: list[dict]) -> str:
    """The VTK cross-check report from the parsed ``data/crosscheck/*.json`` (one per scene)."""
    cmd = "make crosscheck-data"
    L = ["# VTK cross-check", ""]
    L += ["`pbrviz crosscheck SCENE` renders the scene with VTK's PBR mode (offscreen, no "
          "anti-aliasing, known lights only), shades **VTK's own visible surface** (read back "
          "with a `vtkValuePass`) with pbrviz's `vtk` model, and compares the interior pixels "
          "(silhouettes and object boundaries eroded away) byte for byte and in CIE ΔE 2000. "
          "The [user guide](../guide/crosscheck) says what pbrviz reproduces to get there.", ""]
    if not reports:
        return "\n".join(L + [_missing("data/crosscheck/*.json", cmd)])
    L += [_source("Every row is one file of `data/crosscheck/`", cmd), ""]
    vtk = sorted({r.get("vtk_version", "?") for r in reports})
    L += [f"VTK {', '.join(vtk)}.", ""]
    rows = []
    for r in reports:
        env = re.search(r"map='([^']*)'", r.get("environment") or "")
        rows.append((f"`{r['scene_name']}`", "×".join(map(str, r["size"])), env.group(1) if env else "-",
                     fmt_num(r["interior_pixels"]), fmt_pct(r["identical_fraction"]),
                     fmt_pct(r.get("within_1_fraction")), fmt_pct(r.get("within_2_fraction")),
                     r["max_byte_diff"], f"{fmt_num(r['delta_e_mean'], 2)} / {fmt_num(r['delta_e_p99'], 2)}"))
    L += [table(("scene", "size", "environment", "interior pixels", "identical", "within 1",
                 "within 2", "max diff", "ΔE mean / p99"), rows), ""]
    L += ["## How far the alternatives are", "",
          "The mean ΔE 2000 between VTK's image and two other models shaded on the same surface: "
          "`vtk-consistent` (VTK's model with alpha = r² in the visibility term too: the one "
          "inconsistency fixed) and `filament`:", ""]
    L += [table(("scene", "vtk-consistent", "filament"),
                [(f"`{r['scene_name']}`", fmt_num(r.get("consistent_model_delta_e_mean"), 2),
                  fmt_num(r.get("filament_delta_e_mean"), 2)) for r in reports]), ""]
    nm = [(r["scene_name"], c) for r in reports for c in r.get("not_matched", [])]
    if nm:
        L += ["## Compared without", "", "Scene features VTK cannot express, left out of both "
              "images for the comparison:", ""]
        L += [table(("scene", "feature"), [(f"`{s}`", c) for s, c in nm]), ""]
    return "\n".join(L)


# --------------------------------------------------------------------------- writing

def _read(path: Path):
    return json.loads(path.read_text()) if path.is_file() else None


def data_dir() -> Path:
    """The shipped ``data/`` folder (:func:`pbrviz.paths.data_dir`)."""
    from pbrviz.paths import data_dir as _data_dir

    return _data_dir()


def render_reports(data: Path | None = None) -> dict[str, str]:
    """{page name: Markdown} for the four report pages, from the JSON in ``data``."""
    data = data_dir() if data is None else Path(data)
    bench = _read(data / "bench.json")
    stress = _read(data / "stress.json")
    cc = [json.loads(p.read_text()) for p in sorted((data / "crosscheck").glob("*.json"))]
    return {"performance": performance_page(bench), "stability": stability_page(stress),
            "accuracy": accuracy_page(stress, bench), "crosscheck": crosscheck_page(cc)}


def write_reports(out_dir: Path, data: Path | None = None) -> list[Path]:
    """Write ``out_dir/<page>.md`` for every report, leaving unchanged files alone."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in render_reports(data).items():
        p = out_dir / f"{name}.md"
        if not p.exists() or p.read_text() != text:
            p.write_text(text)
        written.append(p)
    return written


if __name__ == "__main__":
    for p in write_reports(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parents[1] / "reports"):
        print(f"wrote {p}")
