"""``pbrviz crosscheck``: VTK's PBR mode against pbrviz's ``vtk`` model, byte for byte.

A thin layer over :func:`pbrviz.crosscheck.crosscheck`: loads the scene,
prints the agreement figures as a small table, optionally writes the JSON
report and the difference heatmap. Bad input raises ValueError with one clear
message (``apps/cli.py`` prints it and exits 2), before anything is written.
"""

from __future__ import annotations

from pbrviz.atomic import check_output_path

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``crosscheck`` on the ``pbrviz`` subparsers."""
    p = subparsers.add_parser(
        "crosscheck", help="compare VTK's own PBR render with pbrviz's vtk model",
        description="Render SCENE with VTK's PBR mode (offscreen) and shade the very surface "
                    "VTK rasterised with pbrviz's 'vtk' model; report the fraction of "
                    "byte-identical interior pixels, the largest byte difference and CIE "
                    "dE2000. Scene features VTK cannot express (ambient, tone mapping, "
                    "shadows, ...) are compared without and listed.")
    p.add_argument("scene", metavar="SCENE", help="built-in scene name or scene file (.toml, .gltf/.glb)")
    p.add_argument("--json", metavar="FILE", help="write the report as JSON")
    p.add_argument("-o", "--output", metavar="PNG", help="write the difference heatmap figure")
    p.add_argument("--size", metavar="WxH", help="image size (default: the scene's)")
    p.add_argument("--erode", type=int, default=2, metavar="N",
                   help="pixels excluded along silhouettes and object boundaries (default 2)")
    p.set_defaults(func=run)
    return p


def run(args):
    from pbrviz.crosscheck import crosscheck
    from pbrviz.render.api import parse_size
    from pbrviz.scene import load_scene

    size = parse_size(args.size) if args.size else None
    if not 0 <= args.erode <= 64:
        raise ValueError(f"--erode must be between 0 and 64 pixels, got {args.erode}")
    if args.json:
        check_output_path(args.json, exts=(".json",), option="--json")
    if args.output:
        check_output_path(args.output, exts=(".png",), option="-o")
    scene = load_scene(args.scene)
    report = crosscheck(scene, size=size, erode=args.erode)
    if report.interior_pixels == 0:
        # every figure would be a mean over nothing
        raise ValueError(f"no interior pixels to compare (size {report.size[0]}x{report.size[1]}, "
                         f"--erode {args.erode}); use a larger --size or a smaller --erode")
    print(report.summary())
    if args.json:
        report.to_json(args.json)
        print(f"wrote {args.json}")
    if args.output:
        report.save_heatmap(args.output)
        print(f"wrote {args.output}")
    return report
