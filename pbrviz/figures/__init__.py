"""The figure gallery: every figure of pbrviz as a function, headless and reproducible.

Each figure function takes an output folder and a base ``size`` (pixels of
the rendered panels) and returns a :class:`Figure` record with the files it
wrote, a caption and the parameters that made it. The same record is written
next to the images as ``NAME.json`` and into the PNG text chunks, so every
image says how it was made. Seeds are fixed and no timestamps are written:
the same call twice gives the same bytes.

Where figures live
------------------
Here, in the library, one module per figure (``pbrviz.figures.lobes`` makes
``lobes``, ...), with the record and the deterministic writers in
:mod:`pbrviz.figures.common` and the registry :data:`FIGURES` in this module.
A figure builds on the library's own stress sweep, bench and cross-check, so
it belongs on the library side of the apps boundary; the apps only parse
arguments (``pbrviz figures``, :mod:`pbrviz_apps.figures_cmd`). There are no
per-figure scripts: ``pbrviz figures NAME`` (or :func:`make_figure`) makes any
one of them. To add a figure, add a module with one ``fig_*`` function
returning a :class:`Figure` and list it in :data:`FIGURES`.

Examples
--------
>>> from pbrviz.figures import FIGURES, make_figure
>>> sorted(FIGURES)[:2]
['bench', 'crosscheck']
>>> rec = make_figure("radiometry", "out/figures")       # doctest: +SKIP
>>> rec.files                                            # doctest: +SKIP
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from ..atomic import strict_json, write_atomic
from .common import FORMATS, Figure, _wanted
from .bench import fig_bench, fig_roofline
from .crosscheck import fig_crosscheck
from .energy import fig_energy
from .layered import fig_layered_ibl, fig_layered_lobes, fig_layered_render
from .lobes import fig_lobes
from .phong_vs_pbr import fig_phong_vs_pbr
from .radiometry import fig_radiometry
from .sphere_grid import fig_sphere_grid
from .stability import fig_stability
from .ibl import fig_ibl, fig_ibl_error, fig_ibl_furnace, fig_ibl_occlusion, fig_ibl_table
from .textures import fig_normal_map, fig_roughness_map, fig_textured
from ..cluster import run_tasks

__all__ = ["FIGURES", "Figure", "make_figure", "make_figures", "figure_names"]

#: name -> figure function; ``pbrviz figures --list`` prints them in this order.
FIGURES: dict[str, Callable[..., Figure]] = {
    "lobes": fig_lobes,
    "sphere-grid": fig_sphere_grid,
    "phong-vs-pbr": fig_phong_vs_pbr,
    "energy": fig_energy,
    "radiometry": fig_radiometry,
    "crosscheck": fig_crosscheck,
    "stability": fig_stability,
    "bench": fig_bench,
    "roofline": fig_roofline,
    "ibl": fig_ibl,
    "ibl-table": fig_ibl_table,
    "ibl-error": fig_ibl_error,
    "ibl-furnace": fig_ibl_furnace,
    "ibl-occlusion": fig_ibl_occlusion,
    "textured": fig_textured,
    "normal-map": fig_normal_map,
    "roughness-map": fig_roughness_map,
    "layered-lobes": fig_layered_lobes,
    "layered-render": fig_layered_render,
    "layered-ibl": fig_layered_ibl,
}


def figure_names() -> list[str]:
    """The names :func:`make_figure` takes, in :data:`FIGURES`' order.

    Examples
    --------
    >>> figure_names()[:3]
    ['lobes', 'sphere-grid', 'phong-vs-pbr']
    >>> len(figure_names()) == len(FIGURES)
    True
    """
    return list(FIGURES)


def make_figure(name: str, out_dir, *, size: int = 384, formats=FORMATS) -> Figure:
    """Make one figure into ``out_dir`` and write its ``NAME.json`` sidecar.

    ``formats``: the files of the 2D plots, a subset of ``("png", "pdf", "svg")``
    (None: all); PNG is always written (rendered panels are PNG only).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> rec = make_figure("phong-vs-pbr", tempfile.mkdtemp(), size=16, formats="png")   # ~1 s
    >>> [Path(f).name for f in rec.files]          # the image and its NAME.json sidecar
    ['phong_vs_pbr.png', 'phong-vs-pbr.json']
    >>> rec.params["size"]
    16
    >>> make_figure("nope", tempfile.mkdtemp())    # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: unknown figure 'nope'; the figures are: lobes, sphere-grid, ...
    """
    if name not in FIGURES:
        raise ValueError(f"unknown figure {name!r}; the figures are: {', '.join(FIGURES)}")
    if not (16 <= int(size) <= 4096):
        raise ValueError(f"size must be between 16 and 4096 pixels, got {size}")
    formats = FORMATS if formats is None else (formats,) if isinstance(formats, str) else tuple(formats)
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        raise ValueError(f"formats must be some of {', '.join(FORMATS)}, got {formats!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    token = _wanted.set(formats)
    try:
        rec = FIGURES[name](out, size=int(size))
    finally:
        _wanted.reset(token)
    side = out / f"{name}.json"
    write_atomic(side, lambda t: t.write_text(strict_json(rec.sidecar(), indent=2,
                                                          sort_keys=True) + "\n"))
    rec.files.append(side)
    return rec


def _figure_task(name, *, size, formats):
    """One figure made in a folder of its own on a Dask worker: (caption, params, [(file name,
    bytes), ...]) in the order :func:`make_figure` wrote them (module level: workers
    unpickle it by name)."""
    import shutil
    import tempfile

    tmp = Path(tempfile.mkdtemp(prefix="pbrviz-figure-"))
    try:
        rec = make_figure(name, tmp, size=size, formats=formats)
        return rec.caption, rec.params, [(Path(f).name, Path(f).read_bytes()) for f in rec.files]
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def make_figures(names, out_dir, *, size: int = 384, formats=FORMATS, client=None, progress=None) -> list:
    """:func:`make_figure` of each name, in order; a list of :class:`Figure` records.

    ``client`` (a ``distributed.Client``): each figure is a task made on a worker in a
    folder of its own; its files come back as bytes and are written here
    (:func:`~pbrviz.atomic.write_atomic`), the same bytes as without a client.
    ``progress(done, total, label)`` after each figure.

    Examples
    --------
    >>> import tempfile
    >>> recs = make_figures(["phong-vs-pbr"], tempfile.mkdtemp(), size=16, formats="png")
    >>> [Path(f).name for f in recs[0].files]
    ['phong_vs_pbr.png', 'phong-vs-pbr.json']
    """
    names = list(names)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ValueError(f"unknown figure {unknown[0]!r}; the figures are: {', '.join(FIGURES)}")
    out = Path(out_dir)
    if client is None:
        recs = []
        for i, name in enumerate(names):
            if progress:
                progress(i, len(names), name)
            recs.append(make_figure(name, out, size=size, formats=formats))
        if progress:
            progress(len(names), len(names), "done")
        return recs
    formats = FORMATS if formats is None else (formats,) if isinstance(formats, str) else tuple(formats)
    made = run_tasks(client, _figure_task, names, shared=dict(size=int(size), formats=formats),
                     progress=progress, label="figures", key="pbrviz-figure")
    out.mkdir(parents=True, exist_ok=True)
    recs = []
    for name, (caption, params, files) in zip(names, made):
        paths = [write_atomic(out / fname, lambda t, data=data: Path(t).write_bytes(data))
                 for fname, data in files]
        recs.append(Figure(name, files=paths, caption=caption, params=params))
    return recs
