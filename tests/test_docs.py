"""The documentation site: it builds with no warning, and its numbers come from the data.

The fast build (``make docs-fast``: everything but running the gallery) fails on
any Sphinx warning, so a broken API reference or a bad docstring fails the suite.
The report pages (``docs/reports/*.md``) are generated from the recorded JSON in
``data/`` by ``docs/_ext/pbrviz_reports.py``; they are committed so the README
can link to them, and must be what the data gives.
"""

from __future__ import annotations

import copy
import importlib
import json
import re
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "docs" / "_ext"))
sys.path.insert(0, str(REPO / "apps" / "tools"))

reports = importlib.import_module("pbrviz_reports")


def test_fast_build_has_no_warning(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("sphinx_gallery")
    build_docs = importlib.import_module("build_docs")
    out = tmp_path / "html"
    assert build_docs.build(fast=True, out=out) == 0, "sphinx-build -W failed (its warnings are above)"
    for page in ("index", "api/pbrviz", "reports/performance", "reports/stability",
                 "reports/crosscheck", "reports/accuracy", "gallery/index", "design/formulas"):
        assert (out / f"{page}.html").is_file(), f"{page}.html was not built"
    # an API page has the functions' own signatures (autodoc ran, not an empty stub)
    render = (out / "api" / "_autosummary" / "pbrviz.render.html").read_text()
    assert "ibl_samples" in render


def test_report_pages_are_what_the_data_gives():
    pages = reports.render_reports(REPO / "data")
    for name, text in pages.items():
        committed = REPO / "docs" / "reports" / f"{name}.md"
        assert committed.is_file() and committed.read_text() == text, (
            f"docs/reports/{name}.md is not what data/ gives: run python docs/_ext/pbrviz_reports.py")


def _bench():
    return json.loads((REPO / "data" / "bench.json").read_text())


def test_performance_numbers_are_read_from_the_json():
    bench = _bench()
    bench["ratios"]["opencl_vs_vtk_frame"] = 12.3456
    page = reports.performance_page(bench)
    assert "12.3×" in page and "| `opencl_vs_vtk_frame` | 12.3 |" in page
    bench["paths"][0]["seconds"] = 0.0777
    assert "77.7 ms" in reports.performance_page(bench)


def test_goals_are_judged_from_the_measurement():
    bench = _bench()
    rows = {what: verdict for what, _, _, verdict in reports.goal_rows(bench)}
    key = next(w for k, w, *_ in reports.GOALS if k == "culled_vs_unculled")
    for value, verdict in ((9.0, "**not met**"), (10.0, "met"), (25.0, "met")):
        b = copy.deepcopy(bench)
        b["ratios"]["culled_vs_unculled"] = value
        assert {w: v for w, _, _, v in reports.goal_rows(b)}[key] == verdict
    frame = next(w for k, w, *_ in reports.GOALS if k.startswith("path:"))
    b = copy.deepcopy(bench)
    b["paths"] = [p for p in b["paths"] if p["name"] != reports.GOALS[1][0][5:]]
    assert {w: v for w, _, _, v in reports.goal_rows(b)}[frame] == "-"   # not in that run
    assert set(rows) == {w for _, w, *_ in reports.GOALS}


def test_stability_page_reads_the_stress_json():
    stress = json.loads((REPO / "data" / "stress.json").read_text())
    stress["nan_count"] = 7
    assert "**7 NaN," in reports.stability_page(stress)
    import pbrviz.constants as c
    assert reports.fmt_num(c.ALPHA_MIN) in reports.stability_page(None)   # guards from the code


def test_crosscheck_page_has_every_recorded_scene():
    files = sorted((REPO / "data" / "crosscheck").glob("*.json"))
    assert files, "no recorded cross-checks in data/crosscheck (make crosscheck-data)"
    page = reports.crosscheck_page([json.loads(f.read_text()) for f in files])
    for f in files:
        assert f"`{f.stem}`" in page


def test_number_formats():
    assert reports.fmt_time(0.00954) == "9.54 ms" and reports.fmt_time(2.5e-5) == "25 µs"
    assert reports.fmt_time(3.38) == "3.38 s" and reports.fmt_time(None) == "-"
    assert reports.fmt_num(1e-4) == "1e-4" and reports.fmt_num(5.28e-8) == "5.28e-8"
    assert reports.fmt_num(float("inf")) == "∞" and reports.fmt_num(55.4275) == "55.4"


def test_readme_lists_every_command():
    from pbrviz_apps.cli import build_parser

    snippets = importlib.import_module("pbrviz_snippets")
    readme = (REPO / "README.md").read_text()
    for name, _, _ in snippets._subparsers(build_parser()):
        assert re.search(rf"^\| `pbrviz {re.escape(name)}[ `]", readme, re.M), (
            f"README's command table has no row for pbrviz {name}")


def test_readme_types_no_measurement():
    # the measured numbers live in the generated reports; the README links to them
    readme = (REPO / "README.md").read_text()
    found = re.findall(r"\d(?:\.\d+)?(?:×|x\b| ?ms\b| ?µs\b| ?GFLOP/s| ?GB/s| ?MiB| ?%)", readme)
    assert not found, f"README types measured numbers {found}; link to docs/reports/ instead"
    for page in ("stability", "accuracy", "crosscheck", "performance"):
        assert f"docs/reports/{page}.md" in readme


def test_gallery_has_a_page_per_figure(tmp_path):
    from pbrviz.figures import FIGURES

    gallery = importlib.import_module("pbrviz_gallery")
    scripts = gallery.write_gallery_sources(tmp_path)
    assert len(scripts) == len(FIGURES)
    for name, script in zip(FIGURES, scripts):
        assert f'make_figure("{name}"' in script.read_text()


def test_api_pages_cover_the_public_names(tmp_path):
    import pbrviz

    snippets = importlib.import_module("pbrviz_snippets")
    text = "\n".join(p.read_text() for p in snippets.write_api_pages(tmp_path))
    for name in pbrviz.__all__:
        if name != "__version__":
            assert re.search(rf"^   {name}$|^\.\. autodata:: {name}$", text, re.M), name


CODE = ("pbrviz", "apps", "tests", "kernels")
SOURCES = (".py", ".cl", ".h")


def _code_files():
    for top in CODE:
        for p in sorted((REPO / top).rglob("*")):
            if p.suffix in SOURCES and "__pycache__" not in p.parts:
                yield p


def test_citations_point_into_the_repository():
    """Code and tests cite the repository's own pages (and the papers), nothing outside it."""
    # the names of the development notes outside the repository, spelled in pieces so that
    # this file does not itself read as a citation of them
    notes = ("DESIGN" + " rule", "DESIGN" + r"\.md", "STYLE" + r"\.md", "reference" + r"/[\w-]+\.md",
             r"\.\./" + "shared", "/work" + "/", r"\bissue \d+", r"\bissue #\d+")
    outside = re.compile("|".join(notes))
    cited = re.compile(r"\b((?:docs|data|tests|kernels|pbrviz|apps)/[\w./-]+\.(?:md|py|cl|h|json|toml))")
    bad, missing = [], []
    for p in _code_files():
        if p == Path(__file__).resolve():
            continue                 # this test spells the patterns it looks for
        text = p.read_text(errors="replace")
        rel = p.relative_to(REPO).as_posix()
        bad += [f"{rel}: {m.group(0)}" for m in outside.finditer(text)]
        missing += [f"{rel}: {m.group(1)}" for m in cited.finditer(text)
                    if "*" not in m.group(1) and not (REPO / m.group(1)).exists()]
    assert not bad, f"citations of things outside the repository: {bad}"
    assert not missing, f"cited files that are not in the repository: {missing}"
