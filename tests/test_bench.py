"""`pbrviz bench --quick` asserts correctness only (speed is reported, never asserted):
every path within its documented error of the float64 reference, specialised and
generic kernels agree, culling changes nothing beyond float rounding."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from pbrviz.bench import pareto_front, run_bench


@pytest.fixture(scope="module")
def report():
    return run_bench(quick=True)


def test_every_shading_path_is_within_its_bound(report):
    # float32 shading of a float32 G-buffer: the per-term bound 1e-5 of the
    # foundation issue, composed over 4 lights (relative, covered pixels)
    shading = [p for p in report.paths if p.group == "shading"]
    assert len(shading) >= 6
    for p in shading:
        assert p.error is not None and p.error <= 2e-5, (p.name, p.error)


def test_specialised_and_generic_kernels_agree(report):
    # the same formulas in the same float32 operation order: identical bits
    assert report.meta["specialized_vs_generic_identical"], report.meta["specialized_vs_generic_max_abs_diff"]


def test_culling_changes_nothing_beyond_rounding(report):
    # a light is culled only where its window is exactly 0 on the tile's box
    assert report.meta["culling_max_abs_diff"] <= 1e-6
    assert report.meta["culling_bytes_identical"]


def test_frames_and_approximations(report):
    frame = [p for p in report.paths if p.group == "frame" and "opencl" in p.name]
    assert frame and frame[0].error <= 1e-4   # the render bound of the scene issue
    exact = [p for p in report.paths if p.group == "approx" and p.note.startswith("exact form")]
    assert all(p.error <= 1e-5 for p in exact)
    approx = {p.name: p.error for p in report.paths if p.group == "approx" and p.note.startswith("vs")}
    # the approximations are approximations: errors of percent size (pbr-formulas.md)
    assert 0.01 < approx["visibility: V_smith_correlated_fast"] < 0.35
    assert 0.01 < approx["Fresnel: F_schlick"] < 0.5


def test_fused_frame_parts_memory_and_roofline(report):
    # the fused pass draws the G-buffer path's bytes; the parts and the roofline are filled in
    assert report.meta["frame_fused_bytes_identical"]
    parts = report.meta["frame_parts"]["seconds"]
    assert set(parts) == {"fused", "gbuffer"} and all(v >= 0 for p in parts.values() for v in p.values())
    pts = {(p["kernel"], p["path"]) for p in report.meta["roofline"]}
    assert ("frame_kernel", "fused") in pts and ("raycast", "gbuffer") in pts
    assert report.ratios["memory_bandwidth"] > 0
    mem = report.meta["memory"]["Renderer(copy=False)"]
    assert mem["frames"] >= 100 and len(mem["rss_mib"]) == 3


def test_json_has_the_required_keys(report):
    js = report.to_json()
    for p in js["paths"]:
        assert {"name", "seconds", "error"} <= set(p)
    for k in ("opencl_vs_numpy_shading", "opencl_vs_vtk_frame", "specialized_vs_generic",
              "culled_vs_unculled", "pixel_lights_per_second", "peak_flops", "peak_fraction",
              "first_frame_seconds"):
        assert k in js["ratios"]
    json.dumps(js)


def test_pareto_front():
    # (time, error): (1, 1) dominates (2, 2); (3, 0.5) and (0.5, 3) are on the front
    pts = [(1, 1), (2, 2), (3, 0.5), (0.5, 3)]
    assert sorted(pareto_front(pts)) == [0, 2, 3]


def test_cli_bench_quick(tmp_path):
    r = subprocess.run([sys.executable, "-m", "pbrviz_apps.cli", "bench", "--quick", "--json",
                        str(tmp_path / "b.json"), "--out", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "ratios (same run)" in r.stdout
    assert (tmp_path / "bench_time_vs_error.png").stat().st_size > 10000
    assert "opencl_vs_numpy_shading" in json.loads((tmp_path / "b.json").read_text())["ratios"]


def test_mesh_and_culled_frames_fused_bytes_identical(report):
    # the fused pass on a mesh scene (packet BVH) and on a culled many-light scene
    # draws the G-buffer path's bytes; their time ratios are reported, not asserted
    assert report.meta["mesh_frame_fused_bytes_identical"]
    assert report.meta["culled_frame_fused_bytes_identical"]
    assert report.ratios["fused_vs_gbuffer_mesh_frame"] > 0 and report.ratios["fused_vs_gbuffer_culled_frame"] > 0
