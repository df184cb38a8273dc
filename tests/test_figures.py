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


#: the second run writes every figure's PNG (each figure's content), and PDF and SVG
#: for a few whose plots cover the writers (images, log axes, text): matplotlib's
#: vector writers take most of a figure's time, and their determinism (no dates,
#: fixed SVG ids) is the writer's, not the figure's
VECTOR_TWICE = ("radiometry", "sphere-grid", "bench")


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    a, b = tmp_path_factory.mktemp("a"), tmp_path_factory.mktemp("b")
    recs = {}
    for name in FIGURES:
        recs[name] = make_figure(name, a, size=TINY)
        make_figure(name, b, size=TINY, formats=None if name in VECTOR_TWICE else ("png",))
    return a, b, recs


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
    written_twice = sorted(p.name for p in b.iterdir())
    # every PNG and sidecar, and all the files of VECTOR_TWICE, were written twice
    assert written_twice == sorted({p.name for p in a.iterdir() if p.suffix in (".png", ".json")}
                                   | {Path(f).name for n in VECTOR_TWICE for f in recs[n].files})
    assert {Path(f).suffix for f in written_twice} >= {".png", ".pdf", ".svg", ".json"}
    for f in written_twice:
        if f.endswith(".json") and f[:-5] not in VECTOR_TWICE:
            # the sidecar lists the files written (PNG only the second time); the rest is the same
            ja, jb = (json.loads((d / f).read_text()) for d in (a, b))
            assert [x for x in ja.pop("files") if x.endswith((".png", ".json"))] == jb.pop("files") and ja == jb, f
            continue
        assert (a / f).read_bytes() == (b / f).read_bytes(), f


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
