"""The gallery: every figure builds at a tiny size, twice to the same bytes,
and the CLI's --only / --list / bad names behave."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pbrviz.figures import FIGURES, make_figure

TINY = 48


#: the first run writes PDF and SVG only for these two, whose plots cover what the
#: vector writers draw (images, log axes, text); the others write PNG: matplotlib's
#: vector writers take most of a figure's time, and their determinism (no dates,
#: fixed SVG ids) is the writer's, not the figure's
VECTOR = ("radiometry", "sphere-grid")

#: the quick suite builds these a second time and compares the bytes: each source of
#: a figure's numbers is among them (OpenCL renders, the Monte Carlo reference with and
#: without occlusion, VTK, textures, layered lobes, matplotlib line and image plots).
#: The five left out (lobes, energy, stability, bench, ibl-table: 15 of the second
#: run's 25 s of CPU, measured with the fixture's calls on a warm cache) are rebuilt by
#: the slow test below.
TWICE_QUICK = tuple(n for n in FIGURES if n not in ("lobes", "energy", "stability", "bench", "ibl-table"))


def _formats(name):
    return None if name in VECTOR else ("png",)


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    a, b = tmp_path_factory.mktemp("a"), tmp_path_factory.mktemp("b")
    recs = {}
    for name in FIGURES:
        recs[name] = make_figure(name, a, size=TINY, formats=_formats(name))
        if name in TWICE_QUICK:
            make_figure(name, b, size=TINY, formats=_formats(name))
    return a, b, recs


def _same_bytes(a, b, recs, names, suffixes=(".png", ".pdf", ".svg")):
    """Every file of these suffixes the first run wrote for ``names`` (and their sidecars)
    was written to ``b`` too, byte for byte."""
    written_twice = sorted(p.name for p in b.iterdir())
    assert written_twice == sorted({Path(f).name for n in names for f in recs[n].files
                                    if Path(f).suffix in suffixes} | {f"{n}.json" for n in names})
    for f in written_twice:
        if f.endswith(".json") and suffixes == (".png",):   # it lists the files written
            ja, jb = (json.loads((d / f).read_text()) for d in (a, b))
            assert [x for x in ja.pop("files") if x.endswith((".png", ".json"))] == jb.pop("files") and ja == jb, f
            continue
        assert (a / f).read_bytes() == (b / f).read_bytes(), f
    return written_twice


def test_every_figure_builds_with_caption_and_params(two_runs):
    a, _, recs = two_runs
    for name, rec in recs.items():
        assert rec.files, name
        assert rec.caption and isinstance(rec.params, dict), name
        side = json.loads((a / f"{name}.json").read_text())
        assert side["caption"] == rec.caption and side["name"] == name
        for f in rec.files:
            assert f.exists() and f.stat().st_size > 200, f


def test_same_command_twice_gives_the_same_bytes(two_runs):
    a, b, recs = two_runs
    written = _same_bytes(a, b, recs, TWICE_QUICK)
    assert {Path(f).suffix for f in written} >= {".png", ".pdf", ".svg", ".json"}


@pytest.mark.slow
def test_every_figure_twice_gives_the_same_bytes(two_runs, tmp_path):
    """Every figure's PNGs a second time. PNG only: a vector file written again after
    other figures in one process can differ from the first (seen: one id inside
    radiometry.svg), while two ``pbrviz figures --only radiometry`` commands write the
    same SVG bytes; the quick test above writes the VECTOR figures twice in a row."""
    a, _, recs = two_runs
    for name in FIGURES:
        make_figure(name, tmp_path, size=TINY, formats=("png",))
    _same_bytes(a, tmp_path, recs, FIGURES, suffixes=(".png",))


def test_png_metadata_holds_the_caption(two_runs):
    from PIL import Image

    a, _, recs = two_runs
    img = Image.open(a / "sphere_grid.png")
    assert img.text["Description"] == recs["sphere-grid"].caption
    assert json.loads(img.text["Comment"])["scene"] == "spheres"


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "pbrviz_apps.cli", "figures", *args],
                          capture_output=True, text=True)


def test_cli_list_and_only(tmp_path):
    r = _cli("--list")
    assert r.returncode == 0 and all(n in r.stdout for n in FIGURES)
    r = _cli("--only", "radiometry", "--size", str(TINY), "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["radiometry.json", "radiometry.pdf",
                                                          "radiometry.png", "radiometry.svg"]


def test_cli_bad_name_is_one_clear_line(tmp_path):
    r = _cli("--only", "nosuchfigure", "--out", str(tmp_path / "x"))
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "nosuchfigure" in r.stderr and "--list" in r.stderr
    assert not (tmp_path / "x").exists()


def test_writers_leave_nothing_behind_on_failure(tmp_path):
    """The figure writers go through pbrviz.atomic.write_atomic: a write that fails
    leaves neither the file nor a partial file (the hand-written copies left the temporary)."""
    import numpy as np

    from pbrviz.figures.common import _save_rgb

    with pytest.raises(Exception):
        _save_rgb(np.zeros((4, 4, 5), np.uint8), tmp_path / "bad", "caption", {}, "bad")  # 5 channels
    assert list(tmp_path.iterdir()) == []


def test_formats_are_checked(tmp_path):
    with pytest.raises(ValueError, match="formats must be some of png, pdf, svg"):
        make_figure("radiometry", tmp_path, formats=("png", "jpg"))
    r = _cli("--only", "radiometry", "--format", "png,gif", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "'gif'" in r.stderr and r.stderr.strip().count("\n") == 0
    assert not (tmp_path / "x").exists()
