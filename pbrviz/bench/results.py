"""What one ``pbrviz bench`` run measured: each path's time and error, ratios, meta.

Every area of the bench adds its paths to one :class:`BenchReport`;
:meth:`BenchReport.to_json` is the schema of ``data/bench.json`` and
:meth:`BenchReport.table` the table ``pbrviz bench`` prints. :func:`rel_err`
is the error every path reports against its float64 reference.

Examples
--------
>>> r = BenchReport()
>>> p = r.add("a path", "group", 0.002, 0.0)
>>> sorted(r.to_json())
['meta', 'paths', 'ratios', 'scaling']
>>> rel_err([1.0, 2.5], [1.0, 2.0])
0.25
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["BenchReport", "PathResult", "rel_err"]


@dataclass
class PathResult:
    """One timed path: median seconds per call and its error against the reference.

    Examples
    --------
    >>> p = PathResult("D_ggx: opencl", "terms", seconds=2.5e-4, error=3e-7, note="float32")
    >>> p.group, p.error
    ('terms', 3e-07)
    """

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

    Examples
    --------
    >>> rep = BenchReport()
    >>> _ = rep.add("D_ggx: numpy64", "terms", 1e-3, 0.0)          # error 0.0: the reference
    >>> _ = rep.add("D_ggx: opencl", "terms", 2.5e-4, 3e-7)
    >>> rep.get("D_ggx: opencl").seconds
    0.00025
    >>> rep.table().splitlines()[2].split()          # path, group, time, error: formatted
    ['D_ggx:', 'opencl', 'terms', '250.0', 'us', '3.00e-07']
    >>> [p["name"] for p in rep.to_json()["paths"]]
    ['D_ggx: numpy64', 'D_ggx: opencl']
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


def rel_err(got, ref, floor=1e-6):
    """Largest relative error ``max |got - ref| / max(|ref|, floor)`` (0 for empty arrays).

    Examples
    --------
    >>> rel_err([1.0, 2.2], [1.0, 2.0])         # max |got - ref| / max(|ref|, floor)
    0.10000000000000009
    >>> rel_err([1e-9], [0.0])                  # a zero reference: against the floor 1e-6
    0.001
    """
    got, ref = np.asarray(got, np.float64), np.asarray(ref, np.float64)
    return float(np.max(np.abs(got - ref) / np.maximum(np.abs(ref), floor))) if ref.size else 0.0
