"""VTK's own PBR mode against pbrviz's ``vtk`` model, byte for byte on VTK's surface.

Every test renders offscreen (EGL / Mesa llvmpipe here) at a modest size.
The bar pbrviz sets itself: on interior pixels, >= 99.9 % byte-identical and no
channel off by more than 1 (the rest are rounding ties of VTK's GLSL pow /
framebuffer conversion against PoCL's float32).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

pv = pytest.importorskip("pyvista")

from pbrviz.crosscheck import REPORT_KEYS, crosscheck, delta_e_2000, interior_mask  # noqa: E402
from pbrviz.models import Material  # noqa: E402
from pbrviz.render.vtk_backend import (VTKUnsupported, quantize_colors, render_vtk,  # noqa: E402
                                       vtk_expressible, vtk_unsupported)
from pbrviz.scene.types import (Camera, DirectionalLight, Display, Mesh, Plane,  # noqa: E402
                                PointLight, Scene, Sphere, SpotLight)

SIZE = (200, 150)


def _spheres_grid() -> Scene:
    """The seed's 7x7 grid: metallic = row/7, roughness = clamp(col/7, 0.05, 1), albedo
    (0.5, 0, 0), four 300-intensity point lights, ambient 0.03, Reinhard."""
    mats, objs = {}, []
    for row in range(7):
        for col in range(7):
            name = f"m{row}{col}"
            mats[name] = Material(base_color=(0.5, 0.0, 0.0), metallic=row / 7,
                                  roughness=min(max(col / 7, 0.05), 1.0))
            objs.append(Sphere(((col - 3) * 2.5, (row - 3) * 2.5, 0.0), 1.0, name))
    lights = [PointLight((x, y, 10.0), intensity=300.0) for x in (-10, 10) for y in (-10, 10)]
    return Scene(camera=Camera(position=(0, 0, 24), view_angle=45), lights=lights, objects=objs,
                 materials=mats, ambient=(0.03, 0.03, 0.03), display=Display(tonemap="reinhard"),
                 model="learnopengl", name="grid")


def _torus(offset=(0, 0, 0), major=1.0, minor=0.4):
    import trimesh

    tm = trimesh.creation.torus(major_radius=major, minor_radius=minor, major_sections=48,
                                minor_sections=24)
    return (np.asarray(tm.vertices) + offset, np.asarray(tm.faces), np.asarray(tm.vertex_normals))


def _spot_and_point() -> Scene:
    """A spot light with a visible cone edge and a point light; dielectric torus mesh on a floor."""
    v, f, n = _torus(offset=(0.0, 0.0, 0.4))
    mats = {"plastic": Material(base_color=(0.2, 0.5, 0.8), roughness=0.15, ior=1.45),
            "floor": Material(base_color=(0.7, 0.7, 0.65), roughness=0.6),
            "rubber": Material(base_color=(0.05, 0.05, 0.05), roughness=0.85, ior=1.52)}
    objs = [Mesh(v, f, n, "plastic"), Plane((0, 0, 0), (0, 0, 1), 10.0, "floor"),
            Sphere((-2.2, 1.0, 0.8), 0.8, "rubber")]
    lights = [SpotLight((0.5, -1.0, 5.0), (0.0, 0.2, -1.0), intensity=40.0, cone_angle=25.0,
                        exponent=2.0),
              PointLight((-4.0, -3.0, 3.0), color=(1.0, 0.8, 0.6), intensity=15.0)]
    return Scene(camera=Camera(position=(0, -7, 5), focal_point=(0, 0, 0.3), view_up=(0, 0, 1),
                               view_angle=40), lights=lights, objects=objs, materials=mats,
                 ambient=0.0, model="vtk", name="spot-point")


def _metals_directional() -> Scene:
    """Metals from mirror-like to rough under two directional lights (one coloured)."""
    mats, objs = {}, []
    for i, r in enumerate((0.05, 0.12, 0.3, 0.6)):
        for j, (c, tint) in enumerate((((0.95, 0.64, 0.54), (1, 1, 1)),
                                       ((1.0, 0.78, 0.34), (1.0, 0.9, 0.7)))):
            name = f"metal{i}{j}"
            mats[name] = Material(base_color=c, metallic=1.0, roughness=r, edge_tint=tint)
            objs.append(Sphere(((i - 1.5) * 2.2, (j - 0.5) * 2.2, 0.0), 1.0, name))
    lights = [DirectionalLight((-0.4, -0.6, -1.0), intensity=3.0),
              DirectionalLight((1.0, 0.2, -0.3), color=(0.6, 0.7, 1.0), intensity=1.5)]
    return Scene(camera=Camera(position=(0, -2, 12), view_angle=45), lights=lights, objects=objs,
                 materials=mats, ambient=0.0, model="vtk", name="metals-directional")


def _parallel_mixed() -> Scene:
    """Parallel projection, a plane seen from its back face, a metal icosphere mesh,
    a half-metallic sphere and all three light kinds."""
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    v = np.asarray(ico.vertices) + (1.3, 0, 0)
    mats = {"steel": Material(base_color=(0.56, 0.57, 0.58), metallic=1.0, roughness=0.25),
            "half": Material(base_color=(0.9, 0.2, 0.1), metallic=0.5, roughness=0.4, ior=1.6),
            "wall": Material(base_color=(0.3, 0.6, 0.3), roughness=0.5)}
    objs = [Mesh(v, np.asarray(ico.faces), np.asarray(ico.vertex_normals), "steel"),
            Sphere((-1.3, 0, 0), 1.0, "half"),
            Plane((0, 0, -1.5), (0, 0, -1), 8.0, "wall")]   # normal away from the camera
    lights = [PointLight((3, 4, 6), intensity=40.0),
              DirectionalLight((0.2, 0.5, -1.0), intensity=1.0),
              SpotLight((-3, -3, 5), (0.4, 0.4, -1), intensity=30.0, cone_angle=30.0, exponent=1.0)]
    return Scene(camera=Camera(position=(0.5, -3, 8), focal_point=(0, 0, 0), view_up=(0, 1, 0),
                               parallel_projection=True, parallel_scale=2.6),
                 lights=lights, objects=objs, materials=mats, ambient=0.0, model="vtk",
                 name="parallel-mixed")


def _assert_bytes_match(rep):
    assert rep.interior_pixels > 2000, rep.summary()
    assert rep.identical_fraction >= 0.999, rep.summary()
    assert rep.max_byte_diff <= 1, rep.summary()
    assert rep.delta_e_p99 < 0.5, rep.summary()
    assert rep.vtk_version.count(".") == 2


@pytest.fixture(scope="module")
def grid_report():
    return crosscheck(_spheres_grid(), size=SIZE)


def test_spheres_grid_matches_vtk_bytes(grid_report):
    rep = grid_report
    _assert_bytes_match(rep)
    # the seed's ambient and Reinhard (and its model) are compared without, and said so
    said = " ".join(rep.not_matched)
    assert "ambient" in said and "reinhard" in said and "learnopengl" in said
    # PyVista's 8-bit colours: albedo 0.5 reached VTK as 128/255 and pbrviz used the same
    assert any("0.501961" in q for q in rep.quantized)
    # VTK's visibility alpha = r moves the image visibly; with alpha = r² it would differ
    assert rep.consistent_model_delta_e_mean > 0.05
    assert rep.filament_delta_e_mean > rep.delta_e_mean


@pytest.mark.parametrize("make", [_spot_and_point, _metals_directional, _parallel_mixed],
                         ids=lambda f: f.__name__.strip("_"))
def test_scenes_match_vtk_bytes(make):
    rep = crosscheck(make(), size=SIZE)
    _assert_bytes_match(rep)
    assert rep.not_matched == []


def test_spot_cone_edge_is_excluded():
    """The spot's hard cone edge is a discontinuity like a silhouette: the band around it
    is left out of the interior (the same scene with a point light instead keeps it)."""
    import dataclasses

    scene = _spot_and_point()
    rep = crosscheck(scene, size=SIZE)
    spot = scene.lights[0]
    no_cone = dataclasses.replace(scene, lights=[PointLight(spot.position, intensity=40.0),
                                                 scene.lights[1]])
    rep2 = crosscheck(no_cone, size=SIZE)
    assert np.all(rep2.interior[rep.interior])
    band = rep2.interior & ~rep.interior
    assert 50 < band.sum() < 0.2 * rep2.interior.sum()
    # the band is where VTK's spot light switches on: bright and dark pixels in it
    lum = rep.vtk_image[band].astype(int).sum(-1)
    assert lum.max() - lum.min() > 60


def test_back_faces_are_lit_as_vtk_lights_them():
    # the plane of _parallel_mixed faces away from the camera: VTK negates the normal
    # (gl_FrontFacing); the wall then shows lit, and matches
    rep = crosscheck(_parallel_mixed(), size=(120, 90))
    corner = rep.vtk_image[5:15, 5:15].astype(int)
    assert corner.sum() > 0
    assert rep.max_byte_diff <= 1


def test_json_keys_and_heatmap(grid_report, tmp_path):
    rep = grid_report
    data = json.loads(rep.to_json(tmp_path / "report.json"))
    assert set(REPORT_KEYS) <= set(data)
    assert json.loads((tmp_path / "report.json").read_text()) == data
    assert data["size"] == list(SIZE) and data["not_matched"]
    png = rep.save_heatmap(tmp_path / "heat.png")
    head = png.read_bytes()[:8]
    assert head == b"\x89PNG\r\n\x1a\n"
    from PIL import Image

    w, h = Image.open(png).size
    assert w > 4 * SIZE[0] and h > SIZE[1]
    with pytest.raises(ValueError, match="png"):
        rep.save_heatmap(tmp_path / "heat.jpg")


@pytest.mark.parametrize("change, word", [
    (dict(ambient=(0.03, 0.03, 0.03)), "ambient"),
    (dict(display=Display(tonemap="reinhard")), "reinhard"),
    (dict(display=Display(encoding="srgb")), "sRGB"),
    (dict(shadows=True), "shadows"),
    (dict(lights=[PointLight((3, 4, 6), intensity=40.0, radius=12.0)]), "radius"),
    (dict(objects=[Sphere(material="half"), Plane((0, 0, -1.5), (0, 0, 1), material="wall")]),
     "infinite plane"),
    (dict(model="filament"), "filament"),
])
def test_inexpressible_features_are_refused_or_listed(change, word):
    import dataclasses

    base = dataclasses.replace(_parallel_mixed(), width=64, height=48)
    assert vtk_unsupported(base) == []
    scene = dataclasses.replace(base, **change)
    with pytest.raises(VTKUnsupported, match=word):
        render_vtk(scene)
    assert isinstance(VTKUnsupported("x"), ValueError)
    res = render_vtk(scene, strict=False, surface=False)
    assert any(word in c for c in res.metadata["not_matched"])
    assert res.image.shape == (48, 64, 3)
    s2, changes = vtk_expressible(scene)
    assert changes and vtk_unsupported(s2) == []


def test_render_vtk_result_and_surface():
    scene = _metals_directional()
    res = render_vtk(scene, size=(96, 72))
    assert res.image.shape == (72, 96, 3) and res.image.dtype == np.uint8
    assert res.backend == "vtk" and res.metadata["vtk_version"].startswith("9.")
    gb = res.gbuffer
    cov = gb.mask
    assert cov.mean() > 0.1
    # VTK's surface in world coordinates: on a sphere of radius 1 (tessellated), unit normals
    n = np.linalg.norm(gb.normal[cov], axis=-1)
    assert np.allclose(n, 1.0, atol=1e-5)
    c = np.asarray([o.center for o in scene.objects])
    d = np.linalg.norm(gb.position[cov][:, None, :] - c[None], axis=-1).min(axis=1)
    assert np.all(np.abs(d - 1.0) < 2e-3)
    # background pixels are the background, covered ones lit
    assert np.all(res.image[~cov] == 0)


def test_quantize_colors_matches_pyvista():
    s = Scene(lights=[PointLight(color=(1.0, 0.5, 0.2))],
              materials={"a": Material(base_color=(0.5, 0.3, 0.123))})
    q, notes = quantize_colors(s)
    assert q.materials["a"].base_color == tuple(pv.Color((0.5, 0.3, 0.123)).float_rgb)
    assert q.materials["a"].base_color[0] == 128 / 255
    assert q.lights[0].color == tuple(pv.Color((1.0, 0.5, 0.2)).float_rgb)
    assert len(notes) == 2


def test_delta_e_is_zero_for_equal_and_positive_otherwise():
    a = np.array([[10, 120, 250], [0, 0, 0]], np.uint8)
    assert np.all(delta_e_2000(a, a) == 0)
    b = a.copy()
    b[0, 1] += 1
    assert 0 < delta_e_2000(a, b)[0] < 1


def test_d_ggx_vtk_is_the_textbook_ggx():
    from pbrviz.brdf import D_ggx, D_ggx_textbook, D_ggx_vtk

    c = np.linspace(0.01, 1.0, 200)
    for a in (0.01, 0.2, 0.7, 1.0):
        ref = D_ggx(c, (1 - c) * (1 + c), a)
        assert np.allclose(D_ggx_vtk(c, a), D_ggx_textbook(c, a), rtol=1e-9)
        assert np.allclose(D_ggx_vtk(c, a), ref, rtol=1e-6)


def _cli(argv, capsys):
    from pbrviz_apps.cli import main

    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.parametrize("argv", [["crosscheck", "no-such-scene"],
                                  ["crosscheck", "spheres", "--size", "12y"],
                                  ["crosscheck", "spheres", "--size", "0x10"],
                                  ["crosscheck", "spheres", "--erode", "-1"],
                                  ["crosscheck", "spheres", "-o", "heat.jpg"]])
def test_cli_bad_input_exits_2_with_one_line(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = _cli(argv, capsys)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pbrviz crosscheck: error:"), err
    assert "Traceback" not in err and list(tmp_path.iterdir()) == []


def test_cli_writes_json_and_heatmap(capsys, tmp_path):
    rc, out, err = _cli(["crosscheck", "metals", "--size", "120x90", "--json",
                         str(tmp_path / "r.json"), "-o", str(tmp_path / "h.png")], capsys)
    assert rc == 0, err
    assert "byte-identical" in out and "max byte diff" in out
    data = json.loads((tmp_path / "r.json").read_text())
    assert set(REPORT_KEYS) <= set(data)
    assert data["max_byte_diff"] <= 1 and data["identical_fraction"] >= 0.999
    assert (tmp_path / "h.png").stat().st_size > 1000
