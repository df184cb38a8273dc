"""The ``pbrviz`` command line: a thin layer over the library.

Every subcommand validates its input and, on bad input, prints one line
``pbrviz: error: ...`` and exits with status 2 (no traceback, no partial files).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["main", "UsageError"]


class UsageError(Exception):
    """Bad input from the user: reported in one line, exit status 2."""


def _cmd_devices(args):
    from pbrviz.cl import device_report

    print(device_report())


def _cmd_models(args):
    import pbrviz

    for name in pbrviz.MODELS:
        m = pbrviz.model(name)
        print(f"{name:24s} {m.description}")


def _write_atomic(path: Path, write):
    """Write through a temporary file so a failure leaves nothing half-written."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{path.suffix}")
    try:
        write(tmp)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def _cmd_demo(args):
    from pbrviz.plots import plot_lobe_slices

    out = Path(args.out)
    written = []
    fig = plot_lobe_slices(roughness=(0.1, 0.3, 0.6), theta_i=45.0)
    p = out / "lobes_f_r.png"
    _write_atomic(p, lambda t: fig.savefig(t, format="png"))
    written.append(p)
    fig = plot_lobe_slices(roughness=(0.1, 0.3, 0.6), theta_i=45.0, term="D", scale="log")
    p = out / "lobes_D.png"
    _write_atomic(p, lambda t: fig.savefig(t, format="png"))
    written.append(p)
    for p in written:
        print(f"wrote {p}")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="pbrviz",
        description="See, check and measure physically based shading: BRDF lobes, "
                    "OpenCL and VTK renders, figures, stability and speed.",
        epilog="Run 'pbrviz COMMAND --help' for each command's options.")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    p = sub.add_parser("devices", help="list OpenCL platforms/devices and the one in use",
                       description="List OpenCL platforms and devices; mark the one pbrviz uses "
                                   "(PYOPENCL_CTX if set, else PoCL's CPU device).")
    p.set_defaults(func=_cmd_devices)
    p = sub.add_parser("models", help="list the BRDF model presets",
                       description="List the BRDF model presets and what each computes.")
    p.set_defaults(func=_cmd_models)
    p = sub.add_parser("demo", help="the main job: write the demo images",
                       description="Write the demo images (lobe slices of every preset) into --out.")
    p.add_argument("--out", default="out", help="output folder (default: out)")
    p.set_defaults(func=_cmd_demo)
    return ap


def main(argv=None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    if not getattr(args, "func", None):
        ap.print_help()
        return 2
    try:
        args.func(args)
    except (UsageError, ValueError, FileNotFoundError) as e:
        msg = e.args[0] if e.args else str(e)
        print(f"pbrviz {args.command}: error: {msg}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
