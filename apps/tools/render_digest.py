"""Digest of every built-in scene x model preset x path: SHA-256 of the 8-bit pixels.

A refactoring that must not change what pbrviz draws is checked by writing the
digests before and after and comparing the two files::

    python apps/tools/render_digest.py -o before.json        # on the old code
    python apps/tools/render_digest.py --compare before.json  # on the new code

Each entry renders at a small size (``--size``, default 64) so the whole matrix
takes about a minute: the OpenCL fused and G-buffer paths, every environment
mode for scenes that have an environment (a short Monte Carlo reference), and
the NumPy float64 backend at a smaller size. ``--compare`` exits 1 and lists
the entries whose bytes differ. ``--shadows`` renders every scene with its
shadow rays on (the built-in scenes have them off), for changes to the shadow
rays.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import sys


def _digest(res) -> str:
    h = hashlib.sha256()
    h.update(res.image.tobytes())
    h.update(res.mask.tobytes())
    return h.hexdigest()[:16]


def _render_digest(pbrviz, name, **kw) -> str:
    # a combination the library refuses is part of its behaviour too: its message is the digest
    try:
        return _digest(pbrviz.render(name, **kw))
    except ValueError as e:
        return f"refused: {e}"


def digests(size: int = 64, numpy_size: int = 24, shadows: bool = False, scenes=None,
            models=None) -> dict[str, str]:
    """``{"scene|model|backend|path|ibl": digest}`` for the whole matrix (``shadows``: every
    scene with its shadow rays on; ``scenes``, ``models``: only these built-in scenes, presets)."""
    import pbrviz
    from pbrviz.scene.builtin import BUILTIN_SCENES, builtin_scene

    out: dict[str, str] = {}
    for name in scenes or BUILTIN_SCENES:
        has_env = builtin_scene(name).environment is not None
        scene = dataclasses.replace(builtin_scene(name), shadows=True) if shadows else name
        ibls = ("split-sum", "split-sum-ms", "off", "reference") if has_env else (None,)
        for model in models or pbrviz.MODELS:
            for ibl in ibls:
                kw = dict(model=model, ibl=ibl)
                if ibl == "reference":
                    kw.update(ibl_samples=2, ibl_batches=2)
                paths = ("gbuffer",) if ibl == "reference" else ("fused", "gbuffer")
                for path in paths:
                    key = f"{name}|{model}|opencl|{path}|{ibl}"
                    out[key] = _render_digest(pbrviz, scene, size=size, path=path, **kw)
                if ibl in (None, "split-sum"):
                    out[f"{name}|{model}|numpy|gbuffer|{ibl}"] = _render_digest(
                        pbrviz, scene, size=numpy_size, backend="numpy", **kw)
            print(f"{name} {model}: {len(out)} digests", file=sys.stderr, flush=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", help="write the digests to this JSON file")
    ap.add_argument("--compare", metavar="JSON", help="compare with digests written earlier")
    ap.add_argument("--size", type=int, default=64, help="OpenCL image side in pixels (default 64)")
    ap.add_argument("--shadows", action="store_true", help="every scene with its shadow rays on")
    ap.add_argument("--scenes", nargs="+", metavar="NAME", help="only these built-in scenes")
    ap.add_argument("--models", nargs="+", metavar="NAME", help="only these model presets")
    args = ap.parse_args(argv)
    d = digests(args.size, shadows=args.shadows, scenes=args.scenes, models=args.models)
    if args.output:
        with open(args.output, "w") as f:
            json.dump(d, f, indent=1, sort_keys=True)
        print(f"wrote {len(d)} digests to {args.output}")
    if args.compare:
        with open(args.compare) as f:
            old = json.load(f)
        bad = sorted(k for k in old.keys() | d.keys() if old.get(k) != d.get(k))
        for k in bad:
            print(f"DIFFERS: {k}: {old.get(k)} -> {d.get(k)}")
        print(f"{len(d) - len(bad)} of {len(old.keys() | d.keys())} digests equal")
        return 1 if bad else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
