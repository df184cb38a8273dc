"""Build the documentation site with warnings as errors.

    python apps/tools/build_docs.py            # make docs: everything, the gallery run
    python apps/tools/build_docs.py --fast     # make docs-fast: the gallery not run

The full build runs in ``docs/`` and writes ``docs/_build/html``; the figures
the gallery makes go to ``docs/_generated/gallery_src/out/figures``. The fast build copies the
hand-written sources of ``docs/`` into a temporary folder and builds there with
``-D plot_gallery=0`` (sphinx-gallery lays the gallery out without running
it), so it never touches the full build's generated pages; it writes
``docs/_build/html-fast`` unless ``--out`` says otherwise. Either exits with
Sphinx's status: non-zero on any warning (``-W``; ``--keep-going`` lists them all).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"

#: what conf.py generates (and a build leaves behind): not copied into the fast build
GENERATED = ("_build", "_generated", "gallery", "_autosummary")


def _ignore(folder, names):
    here = Path(folder)
    out = {n for n in names if n in GENERATED}
    if here == DOCS / "api":
        out |= {n for n in names if n.endswith(".rst")}
    return out


def sphinx(src: Path, out: Path, doctrees: Path, *extra: str) -> int:
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
           "-d", str(doctrees), *extra, str(src), str(out)]
    return subprocess.call(cmd, cwd=ROOT)


def build(*, fast: bool, out: Path | None = None) -> int:
    """Build the site; return Sphinx's exit status."""
    if not fast:
        out = out or DOCS / "_build" / "html"
        # autosummary's stubs are remade on every build; stale ones (a name that left an
        # __all__) would be pages outside every toctree
        shutil.rmtree(DOCS / "api" / "_autosummary", ignore_errors=True)
        return sphinx(DOCS, out, DOCS / "_build" / "doctrees")
    out = out or DOCS / "_build" / "html-fast"
    with tempfile.TemporaryDirectory(prefix="pbrviz-docs-") as tmp:
        src = Path(tmp) / "docs"
        shutil.copytree(DOCS, src, ignore=_ignore)
        for item in ROOT.iterdir():   # the pages include files beside docs/ (data/, CHANGELOG.md)
            if item.name != "docs" and not item.name.startswith("."):
                (Path(tmp) / item.name).symlink_to(item)
        return sphinx(src, out, Path(tmp) / "doctrees", "-D", "plot_gallery=0")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fast", action="store_true", help="do not run the gallery (a copy of docs/)")
    ap.add_argument("--out", type=Path, default=None, help="HTML folder")
    args = ap.parse_args(argv)
    rc = build(fast=args.fast, out=args.out)
    if rc == 0:
        print(f"built {args.out or ('docs/_build/html-fast' if args.fast else 'docs/_build/html')}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
