"""The figure gallery of the documentation: one page per figure of ``pbrviz figures``.

The figures are made by :func:`pbrviz.figures.make_figure`, the function the
``pbrviz figures`` command calls, so the gallery and the command cannot show
different pictures. :func:`write_gallery_sources` writes one short
sphinx-gallery script per entry of :data:`pbrviz.figures.FIGURES` (its title
and text from the figure function's docstring) into ``_generated/gallery_src``;
a new figure in the registry gets its page without touching the docs.
sphinx-gallery runs the scripts (``make docs``) or, with ``-D plot_gallery=0``
(the fast build), only lays them out. :func:`figure_file_scraper` puts the
PNG files a script's :class:`~pbrviz.figures.Figure` record lists on its page.
"""

from __future__ import annotations

import inspect
import shutil
from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent
GALLERY_SRC = DOCS / "_generated" / "gallery_src"

#: the rendered panels' size in the docs (pixels; `pbrviz figures` defaults to 384)
GALLERY_SIZE = 256

HEADER = """\
Figure gallery
==============

Every figure of ``pbrviz figures``, made by the same function the command
calls (:func:`pbrviz.figures.make_figure`) with rendered panels of
{size} pixels. Each page shows the code that makes the figure, the figure and
its caption; ``pbrviz figures --only NAME`` writes the same files (PNG, and PDF
and SVG for the 2D plots) with a JSON sidecar holding the caption and the
parameters.
"""

SCRIPT = '''\
"""
{title}
{underline}

{text}

Made with ``pbrviz figures --only {name} --size {size}``; the function is
:func:`pbrviz.figures.{module}.{func}`.
"""

# sphinx_gallery_thumbnail_number = 1
from pbrviz.figures import make_figure

figure = make_figure("{name}", "{out}", size={size}, formats=("png",))
print(figure.caption)
'''


def _title(name: str) -> str:
    return name.replace("-", " ").capitalize().replace("Ibl", "IBL").replace("vs pbr", "vs PBR")


def write_gallery_sources(docs: Path = DOCS) -> list[Path]:
    """Write the gallery scripts (one per figure) and the gallery header; return the scripts.

    Files whose text is unchanged are left alone, so sphinx-gallery does not run them again.
    """
    from pbrviz.figures import FIGURES

    src = docs / "_generated" / "gallery_src"
    src.mkdir(parents=True, exist_ok=True)
    out = "out/figures"     # relative to the script's folder, where sphinx-gallery runs it
    wanted = {src / "GALLERY_HEADER.rst": HEADER.format(size=GALLERY_SIZE)}
    for i, (name, fn) in enumerate(FIGURES.items()):
        doc = inspect.getdoc(fn) or name
        first, _, rest = doc.partition("\n")
        text = first.strip() + ("\n\n" + rest.strip() if rest.strip() else "")
        title = _title(name)
        wanted[src / f"fig_{i:02d}_{name.replace('-', '_')}.py"] = SCRIPT.format(
            title=title, underline="=" * len(title), text=text, name=name, size=GALLERY_SIZE,
            out=out, module=fn.__module__.rsplit(".", 1)[-1], func=fn.__name__)
    for path in list(src.iterdir()):
        if path not in wanted and path.is_file():
            path.unlink()   # a figure removed from the registry loses its page
    for path, text in wanted.items():
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
    return sorted(p for p in wanted if p.suffix == ".py")


def figure_file_scraper(block, block_vars, gallery_conf):
    """sphinx-gallery image scraper: the PNGs of the ``figure`` record the script made."""
    from sphinx_gallery.scrapers import figure_rst

    glob = block_vars["example_globals"]
    rec = glob.pop("figure", None)
    if rec is None:
        return ""
    paths = []
    for f in rec.files:
        f = Path(f)
        if f.suffix != ".png":
            continue
        dest = Path(next(block_vars["image_path_iterator"]))
        shutil.copyfile(f, dest)
        paths.append(str(dest))
    return figure_rst(paths, gallery_conf["src_dir"])
