"""The lobe explorer (apps/explorer/): settings, controller, panes, the window, screenshot, CLI.

Every test that drives the app builds its own (the ``app`` fixture): no test
sees another's changes. The sphere panes' G-buffer is computed once per pane
size and process (it never changes), so a fresh app costs about a second.
The real-window test runs the explorer in a child process on an Xvfb display.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pv = pytest.importorskip("pyvista")

from pbrviz_apps import explorer as ex  # noqa: E402
from pbrviz_apps.cli import main  # noqa: E402
from pbrviz_apps.explorer import panes as P  # noqa: E402
from pbrviz_apps.explorer.state import Controller, ExplorerState, settings  # noqa: E402

PANE = 160


@pytest.fixture
def app():
    a = ex.Explorer(ex.ExplorerState(), pane_size=PANE, off_screen=True)
    a.render()
    yield a
    a.close()


def _snapshot(a):
    return dict(frames=dict(a.frames), points=np.array(a.lobe_mesh.points, copy=True),
                pbr=a.images["pbr"].copy(), phong=a.images["phong"].copy(),
                vtk=a.images["vtk"].copy(), vtk_scene=a.state.scene())


def _changed(before, a):
    """Which panes were redrawn since ``before`` (by the redraw counters)."""
    return {p for p in ex.PANES if a.frames[p] != before["frames"][p]}


def test_settings_parse_and_report_allowed_values():
    assert ex.parse_setting("roughness=0.3") == ("roughness", 0.3)
    assert ex.parse_setting("term=D") == ("term", "D")
    assert ex.parse_setting("log=on") == ("log_scale", True)
    assert ex.parse_setting("base_color=#ff8000")[1] == pytest.approx((1.0, 128 / 255, 0.0))
    assert ex.parse_setting("base_color=0.9,0.6,0.2") == ("base_color", (0.9, 0.6, 0.2))
    with pytest.raises(ValueError, match="unknown setting 'shine'; the settings are: model, material"):
        ex.parse_setting("shine=3")
    with pytest.raises(ValueError, match=r"term: must be one of: 'D', 'G1', 'G', 'F', 'f_r', 'f_base', 'f_coat', 'f_sheen', got 'X'"):
        ex.parse_setting("term=X")
    with pytest.raises(ValueError, match=r"roughness: must be a finite number in \[0, 1\], got 1.5"):
        ex.parse_setting("roughness=1.5")
    with pytest.raises(ValueError, match=r"roughness: must be a number in \[0, 1\], got 'abc'"):
        ex.parse_setting("roughness=abc")
    with pytest.raises(ValueError, match=r"log_scale: must be true or false, got 'maybe'"):
        ex.parse_setting("log=maybe")
    with pytest.raises(ValueError, match=r"base_color: must be one number or 3 numbers"):
        ex.parse_setting("base_color=2,0,0")
    with pytest.raises(ValueError, match="theta"):
        ex.parse_setting("theta=91")
    with pytest.raises(ValueError, match="must be one of: 'learnopengl', 'vtk'"):
        ex.parse_setting("model=cook")
    with pytest.raises(ValueError, match="key=value"):
        ex.parse_setting("roughness")


def test_roughness_redraws_lobe_and_opencl_panes_vtk_lags(app):
    before = _snapshot(app)
    assert app.set("roughness", 0.6)
    assert _changed(before, app) == {"lobe", "pbr", "phong"}       # the VTK pane lags behind
    assert not np.allclose(app.lobe_mesh.points.shape, before["points"].shape) or \
        not np.allclose(app.lobe_mesh.points, before["points"])
    assert np.any(app.images["pbr"] != before["pbr"])
    assert np.any(app.images["phong"] != before["phong"])
    assert np.array_equal(app.images["vtk"], before["vtk"])
    assert "vtk" in app.ctl.dirty
    assert app.flush_vtk()                                           # ... and catches up
    assert app.frames["vtk"] == before["frames"]["vtk"] + 1
    assert np.any(app.images["vtk"] != before["vtk"])
    assert not app.flush_vtk()                                       # nothing pending now


@pytest.mark.parametrize("key,value,start", [("term", "D", {}), ("log_scale", True, {}),
                                             ("cosine", True, {}), ("term", "G1", {}),
                                             ("log_scale", False, {"log_scale": True}),
                                             ("cosine", False, {"cosine": True})])
def test_lobe_options_change_only_the_lobe(app, key, value, start):
    app.set_many(start)
    before = _snapshot(app)
    assert app.set(key, value)
    assert _changed(before, app) == {"lobe"}
    assert np.array_equal(app.images["pbr"], before["pbr"])
    assert app.lobe_mesh.field_data["term"][0] == app.state.term
    assert app.lobe_mesh.field_data["scale"][0] == ("log" if app.state.log_scale else "linear")


def test_model_changes_lobe_and_pbr_only(app):
    before = _snapshot(app)
    assert app.set("model", "exact")
    assert _changed(before, app) == {"lobe", "pbr"}
    assert app.lobe_mesh.field_data["model"][0] == "exact"
    assert app.readouts["pbr_title"].endswith("exact")


def test_light_follows_the_incident_angles(app):
    before = _snapshot(app)
    app.set("theta", 70.0)
    app.set("phi", 120.0)
    assert _changed(before, app) == {"lobe", "pbr", "phong"}
    app.flush_vtk()
    wi = app.state.wi()
    light = app.state.scene().lights[0]        # the one light every sphere pane renders
    np.testing.assert_allclose(-np.array(light.direction), wi, atol=1e-12)
    assert np.any(app.images["vtk"] != before["vtk"])
    np.testing.assert_allclose(app.lobe_mesh.field_data["wi"], wi, atol=1e-12)
    assert np.any(app.images["pbr"] != before["pbr"])


def test_material_preset_and_metallic(app):
    app.set("material", "copper")
    assert app.state.metallic is None and app.state.effective_metallic() == 1.0
    app.set("metallic", 0.25)
    mat = app.state.material_obj()
    assert mat.metallic == 0.25 and mat.name == "copper"
    app.set("base_color", "0.2,0.4,0.8")
    assert app.state.material_obj().base_color == pytest.approx((51 / 255, 102 / 255, 204 / 255))
    assert app.state.scene().materials["sphere"].metallic == 0.25
    app.set("material", "gold")
    assert app.state.base_color is None and app.state.metallic is None


def test_widgets_call_the_same_callbacks(app):
    """A slider, a radio button and a checkbox, operated as VTK operates them."""
    w, _, _ = app._widgets["roughness"]
    w.GetRepresentation().SetValue(0.42)
    w.InvokeEvent("InteractionEvent")
    assert app.state.roughness == pytest.approx(0.42)
    radio = app._radio["F"]
    radio.GetRepresentation().SetState(1)
    radio.InvokeEvent("StateChangedEvent")
    assert app.state.term == "F" and app.lobe_mesh.field_data["term"][0] == "F"
    assert all(app._radio[t].GetRepresentation().GetState() == int(t == "F") for t in app._radio)
    box = app._checks["log_scale"]
    box.GetRepresentation().SetState(1)
    box.InvokeEvent("StateChangedEvent")
    assert app.state.log_scale is True
    app.set("log_scale", False)
    assert box.GetRepresentation().GetState() == 0                    # set() moves the widget
    app.set("theta", 33.0)
    assert app._widgets["theta"][0].GetRepresentation().GetValue() == pytest.approx(33.0)
    assert "33" in app._widgets["theta"][1].GetInput()


def test_bad_values_through_set_are_rejected(app):
    with pytest.raises(ValueError, match="roughness"):
        app.set("roughness", 2.0)
    with pytest.raises(ValueError, match="unknown setting"):
        app.set("shininess", 3)


@pytest.mark.parametrize("values", [dict(roughness=0.0, theta=90.0), dict(roughness=1.0, theta=90.0),
                                    dict(roughness=0.0, theta=0.0, log_scale=True, cosine=True)])
def test_extreme_settings_stay_finite(app, values):
    app.set_many(values)
    for term in settings()["term"].choices:
        app.set("term", term)
        assert np.isfinite(app.lobe_mesh.points).all()
        assert int(app.lobe_mesh.field_data["nonfinite"][0]) == 0
        assert np.isfinite(app.lobe_actor.scale).all()
    app.render()
    assert np.isfinite(app.diff)
    for name in ("pbr", "phong"):
        assert app.images[name].dtype == np.uint8


def test_lobe_normals_are_the_normals_filters(app):
    """The shown lobe's point normals are what PyVista's compute_normals (vtkPolyDataNormals,
    splitting, consistency and orientation off) gives the lobe mesh, bit for bit, for lobes of
    several grid sizes; the controller's mesh itself gets no normals."""
    for key, value in (("roughness", 0.05), ("term", "D"), ("theta", 80.0), ("roughness", 0.9)):
        app.set(key, value)
        mesh = app.ctl.results["lobe"].mesh
        ref = mesh.compute_normals(cell_normals=False, split_vertices=False,
                                   consistent_normals=False, auto_orient_normals=False)
        shown = app.lobe_mesh.point_data
        assert shown.GetNormals().GetName() == "Normals" and "Normals" not in mesh.point_data
        np.testing.assert_array_equal(shown["Normals"], ref.point_data["Normals"])
        assert shown["Normals"].dtype == ref.point_data["Normals"].dtype == np.float32
        assert list(shown.keys()) == list(ref.point_data.keys())
        np.testing.assert_array_equal(app.lobe_mesh.points, ref.points)


def test_pick_reads_the_lobe_value(app):
    from pbrviz.lobes import lobe_values, mirror_direction

    s = app.state
    d = mirror_direction(s.wi())
    v = app.pick_direction(3.0 * d)               # a picked point on the (scaled) lobe
    ref = lobe_values(s.model, s.material_obj(), s.term, s.wi(), d[None, :])[0]
    assert v == pytest.approx(ref, rel=1e-12)
    assert f"{s.term} = " in app.readouts["lobe_info"]
    app.set("roughness", 0.5)                     # the readout follows the lobe
    assert app.picked[2] == pytest.approx(
        lobe_values(s.model, s.material_obj(), s.term, s.wi(), d[None, :])[0], rel=1e-9)


def test_vtk_pane_matches_pbrviz_vtk_model(app):
    app.set("model", "vtk")
    app.render()
    assert app.diff < 0.1, app.diff               # mean abs. difference in 8-bit levels
    assert "mean abs. difference" in app.readouts["vtk_info"]


def test_screenshot_has_the_panes(app, tmp_path):
    img = np.asarray(app.screenshot(tmp_path / "shot.png"))
    H, W = img.shape[:2]
    assert (H, W) == (2 * PANE, 2 * PANE + ex.PANEL_PX)
    assert (tmp_path / "shot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    quads = {"lobe": img[:PANE, :PANE], "pbr": img[:PANE, PANE:2 * PANE],
             "phong": img[PANE:, :PANE], "vtk": img[PANE:, PANE:2 * PANE],
             "controls": img[:, 2 * PANE:]}
    for name, q in quads.items():
        assert q.reshape(-1, 3).std(axis=0).max() > 8, f"{name} pane is blank"
    # the sphere panes show the sphere: the centre differs from the corner background
    for name in ("pbr", "phong", "vtk"):
        q = quads[name].astype(int)
        assert np.abs(q[PANE // 2 - 10:PANE // 2 + 10, PANE // 2 - 10:PANE // 2 + 10].mean((0, 1))
                      - q[PANE - 4, PANE - 4]).max() > 5 or name == "phong"
    # the pbrviz pane is exactly the OpenCL image (no resampling)
    assert np.array_equal(quads["pbr"][20:-20, 20:-20], app.images["pbr"][20:-20, 20:-20])


def _framebuffer(a):
    """The window's pixels as they are now (no render first), row 0 at the top."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter

    f = vtkWindowToImageFilter()
    f.SetInput(a.plotter.render_window)
    f.SetShouldRerender(False)
    f.ReadFrontBufferOff()
    f.SetInputBufferTypeToRGB()
    f.Update()
    img = f.GetOutput()
    w, h, _ = img.GetDimensions()
    return vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)[::-1].copy()


def test_a_control_change_leaves_the_new_pixels_in_the_window(app):
    """The timed step (set -> fast panes recomputed -> window rendered, only changed panes
    drawn) leaves in the framebuffer what a full render of every pane then draws."""
    P = PANE
    quads = {"lobe": np.s_[:P, :P], "pbr": np.s_[:P, P:2 * P], "phong": np.s_[P:, :P],
             "controls": np.s_[:, 2 * P:]}
    app.set("roughness", 0.6)
    app.flush_vtk()
    app.set("roughness", 0.5)                            # the VTK readout: "updating…"
    before = _framebuffer(app)
    app.set("roughness", 0.35)
    assert app.timings["drawn"] == 3                     # lobe, pbrviz, Phong (not VTK)
    step = _framebuffer(app)
    np.testing.assert_array_equal(step[P:, P:2 * P], before[P:, P:2 * P])   # VTK: waits
    np.testing.assert_array_equal(step[:P, P:2 * P][20:-20, 20:-20],
                                  app.images["pbr"][20:-20, 20:-20])
    app._render(full=True)
    full = _framebuffer(app)
    for name, q in quads.items():
        assert np.any(step[q] != before[q]), f"{name}: the step drew nothing new"
        np.testing.assert_array_equal(step[q], full[q], err_msg=name)


def _zbuffer(a, pane):
    """The window's depth over one pane's viewport (no render first)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkCommonCore import vtkFloatArray

    r = a._renderers[pane]
    (x0, y0), (w, h) = r.GetOrigin(), r.GetSize()
    z = vtkFloatArray()
    a.plotter.render_window.GetZbufferData(x0, y0, x0 + w - 1, y0 + h - 1, z)
    return vtk_to_numpy(z)


def test_sphere_panes_copied_into_the_framebuffer_draw_the_quads_pixels(app):
    """The sphere panes' images are copied into the framebuffer (ImageBlit) where their
    viewport is the image's size: a fast step leaves in the window, pixel for pixel, what
    the textured quads (blits disabled) then draw for the same panes and readouts (no
    recompute in between: the pbrviz readout holds the shading time); the pane's depth is
    what the renderer's clear leaves (1), not the quad's."""
    P = PANE
    quads = {"pbr": np.s_[:P, P:2 * P], "phong": np.s_[P:, :P], "vtk": np.s_[P:, P:2 * P]}

    def blits(copy):
        for b in app._blits.values():
            b.enabled = copy

    # depth first (GetZbufferData reads 1 everywhere once the VTK pane's own window has rendered),
    # copied with the colour, or set by a scissored clear (each after the quad's)
    for copy in (True, False, "clear", False, True):
        blits(bool(copy))
        for b in app._blits.values():
            if b.copy_depth != (copy != "clear"):
                b.release()
                b.copy_depth = copy != "clear"
        app._render(full=True)
        for n in quads:
            z = _zbuffer(app, n)
            if copy:      # 1 where the picture is, 0 under the readouts
                assert set(np.unique(z)) <= {0.0, 1.0} and np.mean(z == 1.0) > 0.9, n
            else:         # the quad's own depth
                assert 0.0 < np.median(z) < 1.0, n
    app.set("phi", 60.0)            # light off the horizontal plane: the images are not symmetric
    app.set("roughness", 0.6)
    app.flush_vtk()
    assert np.any(app.images["pbr"] != app.images["pbr"][::-1])
    app.set("roughness", 0.5)       # the VTK readout: "updating…"
    app.set("roughness", 0.4)       # a fast step: pbrviz and Phong copied
    assert app.timings["drawn"] == 3 and app._blits["pbr"].copied and app._blits["phong"].copied
    step = _framebuffer(app)
    blits(False)
    app._render(full=True)          # every pane drawn, the sphere panes as quads
    assert not any(b.copied or not b.quad.GetVisibility() for b in app._blits.values())
    quad = _framebuffer(app)
    for name, q in quads.items():
        np.testing.assert_array_equal(step[q], quad[q], err_msg=name)
    blits(True)
    app._render(full=True)          # every pane drawn, the sphere panes copied
    assert all(b.copied and not b.quad.GetVisibility() for b in app._blits.values())
    np.testing.assert_array_equal(_framebuffer(app), quad)
    b = app._blits["pbr"]           # depth copied with the colour (else a scissored clear)
    assert b._depth is not None
    b.release()
    b.copy_depth = False
    app._render(full=True)
    assert b.copied and b._depth is None
    np.testing.assert_array_equal(_framebuffer(app), quad)
    np.testing.assert_array_equal(step[:P, P:2 * P][20:-20, 20:-20],
                                  app.images["pbr"][20:-20, 20:-20])


def test_image_blit_falls_back_to_the_quad_off_its_size(app):
    """A viewport of another size than the image (a resized window) draws the quad, with
    the newest image in its texture; a wrong image is refused."""
    from pbrviz_apps.explorer.image_blit import ImageBlit

    b = app._blits["pbr"]
    assert isinstance(b, ImageBlit) and b.copied
    app.plotter.window_size = (2 * PANE + ex.PANEL_PX + 40, 2 * PANE + 40)
    app.set("roughness", 0.55)
    assert not b.copied and b.quad.GetVisibility() and app.pbr_renderer.GetErase()
    shown = np.asarray(app.pbr_image.point_data["rgb"]).reshape(PANE, PANE, 3)[::-1]
    np.testing.assert_array_equal(shown, app.images["pbr"])
    with pytest.raises(ValueError, match=r"\(160, 160, 3\) uint8"):
        b.set(np.zeros((PANE, PANE, 4), np.uint8))


def test_slider_rows_have_renderers_of_their_own(monkeypatch):
    """At window heights where a slider row fits a band of its own (440² panes and up), a
    roughness step draws the roughness row only, not the whole control column; the column
    looks as it does drawn as one renderer (ROW_SPLIT_PX beyond reach), pixel for pixel at
    the default 512² panes (rows on whole pixels; at other sizes a slider's tube edge may
    differ by a pixel)."""
    P = 512
    apps = {}
    try:
        for split in (True, False):
            if not split:
                monkeypatch.setattr(ex.Explorer, "ROW_SPLIT_PX", 1e9)
            a = apps[split] = ex.Explorer(ex.ExplorerState(), pane_size=P, off_screen=True)
            a.render()
            a.set("roughness", 0.6)
        a = apps[True]
        rows = [n for n in a._renderers if n.startswith("controls:")]
        assert len(rows) == len(a._rows) == 8 and "controls:roughness" in rows
        assert not any(n.startswith("controls:") for n in apps[False]._renderers)
        shots = {k: np.asarray(v.screenshot())[:, 2 * P:] for k, v in apps.items()}
        np.testing.assert_array_equal(shots[True], shots[False])
        drawn = []
        for name in ("controls", "controls:roughness", "controls:theta"):
            a._renderers[name].AddObserver("StartEvent", lambda *_, n=name: drawn.append(n))
        a.set("roughness", 0.3)
        assert drawn == ["controls:roughness"]
        step = _framebuffer(a)[:, 2 * P:]
        a._render(full=True)
        np.testing.assert_array_equal(step, _framebuffer(a)[:, 2 * P:])
        assert "0.30" in a._widgets["roughness"][1].GetInput()
    finally:
        for v in apps.values():
            v.close()


def test_readouts_are_corner_texts_at_the_pane_corners(app):
    from pbrviz_apps.explorer.corner_text import CornerText

    assert set(app._texts) == {f"{p}_{k}" for p in ex.PANES for k in ("title", "info")}
    for name, r in app._texts.items():
        assert isinstance(r, CornerText)
        assert r.renderer is app._renderers[name.split("_")[0]]
        assert r.mapper.GetInput() == (app.readouts[name] or " ")
        upper = name.endswith("_title")
        assert tuple(r.actor.GetPosition()) == ((5.0, PANE - 5.0) if upper else (5.0, 5.0))
        tp = r.mapper.GetTextProperty()
        assert tp.GetVerticalJustificationAsString() == ("Top" if upper else "Bottom")
        assert tp.GetLineSpacing() == pytest.approx(1.3) and r.actor.GetVisibility()
    app.set("roughness", 0.45)
    assert "r=0.45" in app._texts["lobe_title"].mapper.GetInput()


@pytest.mark.parametrize("position", ["upper_left", "lower_left"])
def test_corner_text_draws_what_a_corner_annotation_draws(position):
    """CornerText against ``add_text(position=<corner>)`` (a vtkCornerAnnotation): the
    same pixels for a short text (drawn large), two lines, and one long enough to be
    shrunk to fit, each set after another (the size search starts from the last fit)."""
    from pbrviz.lobe_plot import font_file
    from pbrviz_apps.explorer.corner_text import CornerText

    p = pv.Plotter(off_screen=True, window_size=(200, 160))
    try:
        p.set_background("black")
        ann = p.add_text(" ", position=position, font_size=12, color="white",
                         font_file=font_file(), render=False)
        ann.GetTextProperty().SetLineSpacing(1.3)
        prop = pv.TextProperty(color="white", font_file=font_file(), shadow=False)
        prop.SetLineSpacing(1.3)
        ours = CornerText(p.renderer, position, 12, prop)
        p.show(auto_close=False)
        sizes = []
        for text in ("updating…", "r=0.30 m=1.00\n(max 12.04)",
                     "vs pbrviz [learnopengl] (VTK: its own model): mean abs. difference 2.24"):
            ann.SetText({"upper_left": 2, "lower_left": 0}[position], text)
            ours.set(text)
            shots = []
            for use_ours in (False, True):
                ann.SetVisibility(not use_ours)
                ours.actor.SetVisibility(use_ours)
                p.render_window.Render()
                shots.append(np.asarray(p.screenshot(None, return_img=True)).astype(int))
            assert shots[0].max() > 100, text                 # something is drawn ...
            np.testing.assert_array_equal(shots[0], shots[1], err_msg=text)   # ... alike
            sizes.append(ours.font_size)
        assert sizes[0] > sizes[1] > sizes[2]     # the annotation's rule: longer text, smaller
    finally:
        p.close()


def test_corner_text_size_search_lays_each_size_out_once():
    """annotation_font_size steps up from its start while the text fits, then back down: the
    size it steps back onto was measured already and is not laid out again (a changed readout
    costs two layouts, not three); the sizes found are those of the plain search (every step
    measured), for starts below, at and above the fit."""
    from pbrviz.lobe_plot import font_file
    from pbrviz_apps.explorer.corner_text import annotation_font_size

    class Counting:
        """A vtkTextMapper that counts its layouts (GetSize calls) per font size."""

        def __init__(self, mapper):
            self.mapper, self.calls = mapper, []

        def GetTextProperty(self):
            return self.mapper.GetTextProperty()

        def GetSize(self, viewport, wh):
            self.calls.append(self.mapper.GetTextProperty().GetFontSize())
            return self.mapper.GetSize(viewport, wh)

    def plain(mapper, viewport, text, start):     # the rule, every step laid out
        tp, (vw, vh) = mapper.GetTextProperty(), viewport.GetSize()
        tx, ty, wh = int(0.9 * vw), int(0.9 * vh), [0, 0]
        line_max = vh * (text.count("\n") + 1)

        def ext(s):
            tp.SetFontSize(s)
            mapper.GetSize(viewport, wh)
            return tuple(wh)

        s = start
        w, h = ext(s)
        while h < ty and w < tx and h < line_max and s < 100:
            s += 1
            w, h = ext(s)
        while (h > ty or w > tx or h > line_max) and s > 0:
            s -= 1
            w, h = ext(s)
        return s

    from vtkmodules.vtkRenderingCore import vtkTextMapper

    p = pv.Plotter(off_screen=True, window_size=(226, 160))   # fits strictly (w < 0.9 x 226)
    try:
        p.show(auto_close=False)
        m = vtkTextMapper()
        m.SetTextProperty(pv.TextProperty(font_file=font_file(), shadow=False))
        for text in ("updating…", "r=0.30 m=1.00\n(max 12.04)"):
            m.SetInput(text)
            fit = plain(m, p.renderer, text, 12)
            assert 6 < fit < 100
            for start in (fit - 3, fit, fit + 1, fit + 4):
                c = Counting(m)
                size, got = annotation_font_size(c, p.renderer, text, 6, start=start)
                assert got == plain(m, p.renderer, text, start) == fit
                assert size == int(fit ** 0.35 * 6)
                assert len(c.calls) == len(set(c.calls)), (start, c.calls)
                assert set(c.calls) == set(range(min(start, fit), max(start, fit + 1) + 1))
                if start == fit:
                    assert c.calls == [fit, fit + 1]      # the plain search: fit, fit + 1, fit
    finally:
        p.close()


def test_cli_screenshot_writes_png(tmp_path, capsys):
    out = tmp_path / "explore.png"
    rc = main(["explore", "--screenshot", str(out), "--set", "roughness=0.3", "--set", "term=D",
               "--pane-size", "128"])
    assert rc == 0, capsys.readouterr().err
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from PIL import Image

    assert Image.open(out).size == (2 * 128 + ex.PANEL_PX, 2 * 128)
    assert "wrote" in capsys.readouterr().out


def test_cli_bad_setting_exits_2(tmp_path, capsys):
    out = tmp_path / "x.png"
    assert main(["explore", "--screenshot", str(out), "--set", "rough=0.3"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown setting 'rough'" in err and "roughness" in err
    assert main(["explore", "--screenshot", str(out), "--set", "term=V"]) == 2
    assert "'D', 'G1', 'G', 'F', 'f_r'" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("blocked", ["trame", "trame_vtk"])
def test_cli_web_without_the_web_extra_says_how_to_install_it(monkeypatch, capsys, blocked):
    """A module of the extra that cannot be imported (None in sys.modules: `import` raises
    ImportError, as on an install without it): one line with the pip command, exit 2."""
    monkeypatch.setitem(sys.modules, blocked, None)
    assert main(["explore", "--web", "--port", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert blocked.replace("_", "-") in err and 'pip install "pbrviz[web]"' in err, err


def test_cli_web_without_trame_in_a_fresh_interpreter():
    """The same from the command line, trame's import blocked before pbrviz loads: no traceback."""
    code = ("import sys, importlib.abc\n"
            "class Block(importlib.abc.MetaPathFinder):\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name.split('.')[0] == 'trame':\n"
            "            raise ModuleNotFoundError(f'No module named {name!r}')\n"
            "sys.meta_path.insert(0, Block())\n"
            "from pbrviz_apps.cli import main\n"
            "sys.exit(main(['explore', '--web']))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr and out.stderr.count("\n") == 1, out.stderr
    assert out.stderr.startswith("pbrviz explore: error: the web explorer needs trame"), out.stderr
    assert 'pip install "pbrviz[web]"' in out.stderr and out.stdout == ""


def test_one_light_for_every_pane_phong_model_matches_phong_pane(app):
    """Bug fixed: the pbrviz pane lit its sphere with intensity pi, the Phong pane with 1, so
    with model=phong the two showed the same model pi times apart (mean 139.6 vs 106.1 of 255 at
    256², and the VTK readout said 163/255). Now every pane renders the one scene."""
    app.set("model", "phong")
    scene = app.state.scene()
    assert [lt.intensity for lt in scene.lights] == [pytest.approx(math.pi)]
    assert np.array_equal(app.images["pbr"], app.images["phong"])


def test_phong_exponent_is_the_librarys(app):
    from pbrviz.models import phong_alpha, phong_shininess, roughness_to_alpha

    app.set("roughness", 0.4)
    n = app.state.material_obj().shininess
    assert n == phong_shininess(roughness_to_alpha(0.4)) == pytest.approx(2 / 0.16**2 - 2)
    assert phong_alpha(n) == pytest.approx(0.16, rel=1e-12)
    assert f"{n:.4g}" in app.readouts["phong_info"]
    assert phong_shininess(0.0) == 1.0e4 and phong_shininess(1.0) == 1.0  # Material's range


def test_panes_are_the_librarys_renders():
    """The pbrviz pane is pbrviz's render of the state's scene (against the float64 reference:
    float32 shading, at most 1 level off) and the VTK pane is render_vtk of the same scene."""
    import pbrviz
    from pbrviz.render.vtk_backend import render_vtk

    ctl = Controller(ExplorerState(roughness=0.45, theta=30.0, phi=60.0), pane_size=96)
    ctl.refresh()
    scene = ctl.state.scene()
    ref = pbrviz.render(scene, backend="numpy", size=96).image
    d = np.abs(ctl.image("pbr").astype(int) - ref.astype(int))
    assert d.max() <= 1, d.max()
    vtk = render_vtk(scene, size=96, model="vtk", strict=False, surface=False,
                     sphere_resolution=P.VTK_SPHERE_RESOLUTION).image
    assert np.array_equal(ctl.image("vtk"), vtk)


def test_sphere_panes_shade_a_float32_gbuffer_to_the_same_bytes():
    """The OpenCL sphere panes are shaded from the G-buffer rounded to float32 once
    (PaneCache.shading_gbuffer): the bytes of shading the float64 G-buffer itself (which
    the OpenCL kernels round to float32 on every call); numpy shading keeps float64."""
    from pbrviz import model as get_model
    from pbrviz.render.shading import shade

    ctl = Controller(ExplorerState(roughness=0.45, theta=30.0, phi=60.0), pane_size=96)
    ctl.refresh()
    scene = ctl.scene()
    gb = ctl.cache.gbuffer(scene)
    g32 = ctl.cache.shading_gbuffer(scene, "opencl")
    assert g32 is ctl.cache.shading_gbuffer(scene, "opencl")      # rounded once
    assert ctl.cache.shading_gbuffer(scene, "numpy") is gb
    assert g32.position.dtype == g32.normal.dtype == np.float32 and g32.material_id.dtype == np.int32
    np.testing.assert_array_equal(g32.position, gb.position.astype(np.float32))
    np.testing.assert_array_equal(g32.normal, gb.normal.astype(np.float32))
    assert not g32.position.flags.writeable and gb.position.dtype == np.float64
    for name, m in (("pbr", ctl.state.brdf_model()), ("phong", get_model("phong"))):
        lin64, rgb64 = shade(gb, scene, m, backend="opencl")
        lin32, rgb32 = shade(g32, scene, m, backend="opencl")
        np.testing.assert_array_equal(lin32, lin64)
        np.testing.assert_array_equal(rgb32, rgb64)
        np.testing.assert_array_equal(ctl.image(name), rgb64)


def test_model_options_become_settings_by_themselves():
    """A BRDFModel choice field listed as a model option gets a validated setting that redraws
    the lobe and pbrviz panes (here the F field stands in for multiscatter)."""
    ctl = Controller(pane_size=64, model_options=("F",))
    spec = ctl.table["F"]
    assert spec.kind == "choice" and "exact" in spec.choices and spec.affects == {"lobe", "pbr"}
    ctl.dirty.clear()
    assert ctl.set("F", "exact")
    assert ctl.state.brdf_model().F == "exact" and ctl.dirty == {"lobe", "pbr"}
    with pytest.raises(ValueError, match="setting F: must be one of: .*got 'fresnel'"):
        ctl.set("F", "fresnel")
    assert ctl.state.brdf_model().F == "exact"


def test_refusals_are_shown_and_change_nothing():
    ctl = Controller(pane_size=64)
    seen = []
    ctl.listen(lambda what, payload: seen.append((what, payload)))
    msg = ctl.try_set("roughness", "-1")
    assert msg.startswith("setting roughness: must be a finite number in [0, 1], got -1.0"), msg
    assert ("error", msg) in seen and ctl.state.roughness == 0.3 and ctl.error == msg
    assert ctl.try_set("roughness", "0.5") is None and ctl.error is None


def test_roughness_sweep_launches_the_lobe_kernel_at_one_local_size(monkeypatch):
    """A new local size makes PoCL compile the kernel again (20-100 ms); the lobe grid's size
    changes with roughness (19 sizes over 40 steps), so lobe_cl pads the global size to a
    multiple of a fixed local size instead of letting the driver choose (measured, fresh PoCL
    cache, 40-step sweep: 14 kernel binaries compiled before, 0 after)."""
    import pyopencl as cl

    from pbrviz.cl import program as cl_program

    calls = []
    real = cl.Kernel.__call__

    def spy(self, queue, global_size, local_size, *args, **kwargs):
        if self.function_name == "lobe_kernel":
            calls.append((tuple(global_size), None if local_size is None else tuple(local_size)))
        return real(self, queue, global_size, local_size, *args, **kwargs)

    monkeypatch.setattr(cl.Kernel, "__call__", spy)
    ctl = Controller(pane_size=128)
    sizes = set()
    for r in np.linspace(0.05, 0.95, 12):
        ctl.set("roughness", float(r))
        ctl.update(("lobe",))
        sizes.add(ctl.results["lobe"].mesh.n_points)
    assert len(sizes) > 3                       # the grid did change size ...
    L = cl_program.LOCAL_1D
    assert calls and all(loc == (L,) and g[0] % L == 0 for g, loc in calls), calls  # ... the launch did not


def test_multiscatter_is_a_control_and_phong_models_ignore_it_visibly(app):
    """The model option that engineer energy added to BRDFModel appears by itself (no
    explorer code names it): a validated setting redrawing the lobe and pbrviz panes."""
    if "multiscatter" not in ex.settings():
        pytest.skip("this library has no BRDFModel.multiscatter")
    before = _snapshot(app)
    assert app.set("multiscatter", "kulla-conty")
    assert _changed(before, app) == {"lobe", "pbr"}
    assert app.state.brdf_model().multiscatter == "kulla-conty"
    assert np.any(app.images["pbr"] != before["pbr"])      # gold at r = 0.3 gains energy
    assert "multiscatter=kulla-conty" in app.readouts["pbr_title"]
    with pytest.raises(ValueError, match="setting multiscatter: must be one of: 'none'"):
        app.set("multiscatter", "on")
    app.set("model", "phong")                                # Phong refuses the option:
    assert app.state.brdf_model().multiscatter == "none"     # not applied, and said so
    assert "multiscatter n/a for phong" in app.readouts["pbr_info"]


# --------------------------------------------------------------------------- a real window

@pytest.fixture(scope="module")
def xvfb_display():
    exe = shutil.which("Xvfb")
    if exe is None:
        pytest.skip("Xvfb not found (make test installs it: apt-get install xvfb)")
    for n in range(99, 130):
        if Path(f"/tmp/.X{n}-lock").exists() or Path(f"/tmp/.X11-unix/X{n}").exists():
            continue
        proc = subprocess.Popen([exe, f":{n}", "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for _ in range(100):
            if Path(f"/tmp/.X11-unix/X{n}").exists() or proc.poll() is not None:
                break
            time.sleep(0.05)
        if proc.poll() is None and Path(f"/tmp/.X11-unix/X{n}").exists():
            yield f":{n}"
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
            return
        proc.kill()
    pytest.skip("Xvfb could not be started on any display :99-:129")


_GUI_SCRIPT = r"""
import sys
from pbrviz_apps.explorer import Explorer, ExplorerState
app = Explorer(ExplorerState(), pane_size=160, off_screen=False)
app.open()
cls = app.plotter.render_window.GetClassName()
app.set("roughness", 0.6)
app.set("term", "D")
for _ in range(5):
    app.plotter.update()
    app.tick()
app.flush_vtk()
ok = app.frames["lobe"] >= 2 and app.state.term == "D"
app.close()
print("WINDOW", cls, "OK" if ok else "BAD")
"""


@pytest.mark.gui
def test_real_window_under_xvfb(xvfb_display):
    env = dict(os.environ, DISPLAY=xvfb_display, PYVISTA_OFF_SCREEN="false")
    # the offscreen tests in this process may have asked VTK for EGL windows (vtk_backend)
    env.pop("VTK_DEFAULT_OPENGL_WINDOW", None)
    res = subprocess.run([sys.executable, "-c", _GUI_SCRIPT], env=env, capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    line = [l for l in res.stdout.splitlines() if l.startswith("WINDOW")][-1]
    assert line.endswith("OK"), res.stdout + res.stderr[-2000:]
    assert "XOpenGL" in line, line          # a real X window, not the EGL offscreen fallback


def test_environment_choice_lights_the_pbrviz_and_vtk_panes():
    """The environment setting (none/uniform/studio/sky) redraws the pbrviz and VTK panes only;
    the pbrviz pane is pbrviz.render of the state's scene with the split sum (float32 vs the
    float64 twin: at most 2 levels), the VTK pane render_vtk of the same scene (VTK's IBL)."""
    import pbrviz
    from pbrviz.render.vtk_backend import render_vtk

    ctl = Controller(ExplorerState(roughness=0.3, theta=30.0), pane_size=96)
    assert ctl.table["environment"].choices == ("none", "uniform", "studio", "sky")
    ctl.refresh()
    plain = ctl.image("pbr").copy(), ctl.image("vtk").copy()
    assert ctl.set("environment", "studio") and ctl.dirty == {"pbr", "vtk"}
    ctl.refresh()
    scene = ctl.state.scene()
    assert scene.environment is not None and scene.environment.map == "studio"
    ref = pbrviz.render(scene, backend="numpy", size=96, ibl="split-sum").image
    d = np.abs(ctl.image("pbr").astype(int) - ref.astype(int))
    assert d.max() <= 2, d.max()
    vtk = render_vtk(scene, size=96, model="vtk", strict=False, surface=False,
                     sphere_resolution=P.VTK_SPHERE_RESOLUTION).image
    assert np.array_equal(ctl.image("vtk"), vtk)
    inner = ctl.cache.interior(scene)
    for k, img in enumerate((ctl.image("pbr"), ctl.image("vtk"))):   # the environment adds light
        assert img[inner].astype(float).mean() > plain[k][inner].astype(float).mean() + 2
    with pytest.raises(ValueError, match=r"environment: must be one of: 'none', 'uniform', 'studio', "
                                         r"'sky', got 'beach'"):
        ctl.set("environment", "beach")
    assert ctl.state.environment == "studio"
    ctl.set("model", "vtk")     # VTK's model: VTK's IBL reproduced, so the panes agree
    ctl.refresh()
    assert "VTK's IBL" in ctl.results["pbr"].info and ctl.diff() < 1.0, ctl.diff()
    ctl.set("model", "phong")   # no split sum for Phong models: said in the caption, not hidden
    ctl.update()
    assert "n/a for phong" in ctl.results["pbr"].info
    ctl.set("environment", "none")
    assert ctl.state.scene().environment is None


def test_environment_is_a_window_control(app):
    """The window's choice slider for the environment, operated as VTK operates it."""
    w, label, _ = app._widgets["environment"]
    w.GetRepresentation().SetValue(2.2)          # snaps to item 2
    w.InvokeEvent("InteractionEvent")
    assert app.state.environment == "studio"
    assert "studio" in label.GetInput()
    app.set("environment", "none")
    assert app._widgets["environment"][0].GetRepresentation().GetValue() == 0


def test_click_on_the_pbrviz_pane_shows_that_pixels_lobe(app):
    """A click on the pbrviz pane (window pixels, VTK's origin bottom left) probes that pixel:
    the lobe is f_r for the pixel's own shading frame (pbrviz.lobe of the probe), the view
    arrow appears, the numbers are in the lobe pane; a term button still switches the term;
    the background says there is nothing there and gives the light's lobe back."""
    import pbrviz

    n = PANE
    x0, y0, _, _ = app.pbr_renderer.GetViewport()
    W, H = app.plotter.window_size
    col, row = n // 3, n // 2                   # left of the sphere's centre, on the sphere
    assert app.pane_pixel(x0 * W + col + 0.5, y0 * H + (n - 1 - row) + 0.5) == ("pbr", col, row)
    assert app.click(x0 * W + col + 0.5, y0 * H + (n - 1 - row) + 0.5)
    assert app.ctl.probed == (col, row)
    p = pbrviz.probe(app.ctl.results["pbr"].result, col, row)
    want = pbrviz.lobe(p, "f_r", resolution=app.ctl.lobe_resolution, backend="opencl")
    np.testing.assert_allclose(app.lobe_mesh.point_data["value"], want.point_data["value"])
    assert app.context["view"].visibility
    np.testing.assert_allclose(app.context["view"].mapper.dataset.bounds[1::2],
                               np.maximum(1.25 * p.wo, 0), atol=0.05)   # up to the tip's width
    info = app.readouts["lobe_info"]
    assert f"pixel ({col}, {row})" in info and "D=" in info and "f_r=" in info, info
    assert f"pixel ({col}, {row})" in app.readouts["lobe_title"]
    app.set("term", "D")
    want = pbrviz.lobe(p, "D", resolution=app.ctl.lobe_resolution, backend="opencl")
    np.testing.assert_allclose(app.lobe_mesh.point_data["value"], want.point_data["value"])
    app.set("roughness", 0.6)                  # the probe follows the pixel through changes
    assert "r=0.60" in app.readouts["lobe_title"] and app.ctl.probed == (col, row)
    app.probe(2, 2)                            # the corner: background
    assert app.ctl.probed is None and not app.context["view"].visibility
    assert "pixel (2, 2): background (no surface there)" in app.readouts["lobe_info"]
    assert "pixel" not in app.readouts["lobe_title"]
    assert not app.click(x0 * W - 5, y0 * H + 5)   # not on the pbrviz pane: nothing probed
    with pytest.raises(ValueError, match=r"^probe: pixel \(160, 0\) is outside the 160x160 image"):
        app.probe(n, 0)


def test_scene_file_in_the_image_panes_and_its_pixels_probed(tmp_path, capsys):
    """`pbrviz explore --scene studio`: the image panes render the studio scene (its own
    materials, lights and camera; the model control applies), and a click on a pixel
    probes it: the lobe is that pixel's material's (pbrviz.probe of the pane's frame)."""
    import pbrviz

    n = 128
    a = ex.Explorer(ex.ExplorerState(scene_file="studio"), pane_size=n, off_screen=True)
    try:
        a.render()
        want = pbrviz.render(a.ctl.scene(), size=(n, n), path="gbuffer")
        assert np.abs(a.images["pbr"].astype(int) - want.image).max() <= 1
        assert "scene studio" in a.readouts["pbr_info"]
        mask = a.ctl.results["pbr"].result.mask
        row, col = np.argwhere(mask)[len(np.argwhere(mask)) // 2]
        p = a.probe(int(col), int(row))
        assert p.hit and p.material_name in a.ctl.scene().materials
        assert len(p.lights) == len(a.ctl.scene().lights) == 3
        assert f"pixel ({col}, {row})" in a.readouts["lobe_title"]
        assert p.material_name in a.readouts["lobe_title"]
        a.set("model", "filament")                 # the model control re-renders the scene
        assert a.ctl.results["pbr"].result.brdf_model.name == "filament"
    finally:
        a.close()
    out = tmp_path / "studio.png"
    assert main(["explore", "--scene", "studio", "--screenshot", str(out), "--pane-size", "96"]) == 0
    assert out.exists()
    assert main(["explore", "--scene", "nowhere", "--screenshot", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nowhere" in err, err


def test_a_textured_scenes_pixel_is_probed_after_its_textures():
    """`pbrviz explore --scene textured`: the image panes shade by the G-buffer path
    (Renderer.shade_gbuffer), which keeps the material pass, so a probed pixel of a textured
    sphere reads its material after textures: material_params of it is that pixel's row of
    the pane frame's own material pass (the row the shading read), and the lobe follows."""
    from pbrviz.models import material_params

    ctl = Controller(ExplorerState(scene_file="textured"), pane_size=64)
    ctl.update()
    res = ctl.results["pbr"].result
    yx = np.argwhere(res.mask)
    row, col = (int(v) for v in yx[len(yx) // 2])
    p = ctl.probe(col, row)
    assert p.hit and p.extra["textured"] and "(after textures)" in p.lines()[1]
    mp = res.material_pass
    np.testing.assert_allclose(material_params(res.brdf_model, p.material),
                               mp.table[int(mp.gbuffer.material_id[row, col])], rtol=1e-12, atol=1e-15)
    ctl.update(("lobe",))
    assert f"pixel ({col}, {row})" in ctl.results["lobe"].title


def test_bench_reports_the_web_latency_per_pane_beside_the_desktops(monkeypatch):
    """pbrviz bench's web line: each fast pane's latency, the server's parts, the desktop's
    number and the load average, from what measure_web_latency returns (faked here: the
    browser run itself is tests/test_web.py's)."""
    from pbrviz_apps import bench_cmd
    from pbrviz_apps.explorer import browser

    def fake(size, n, lobe_view):
        return {"web_ms": 120.0, "web_max_ms": 150.0, "timeouts": 0, "lobe_ms": 118.0,
                "pbr_ms": 101.0, "phong_ms": 102.0, "server_ms": 60.0, "n": n,
                "server": {"lobe_view": 30.0, "pbr_compute": 9.0}, "load": (1.5, 2.0)}

    class Report:
        def __init__(self):
            self.rows, self.ratios = [], {}

        def add(self, name, group, seconds, error, note):
            self.rows.append((name, seconds, note))

    monkeypatch.setattr(browser, "measure_web_latency", fake)
    rep = Report()
    bench_cmd._web_latency(rep, 91.0)
    assert [r[0] for r in rep.rows] == [
        "explorer (web, lobe remote): control change -> panes shown (512^2)",
        "explorer (web, lobe local): control change -> panes shown (512^2)"]
    note = rep.rows[0][2]
    for part in ("lobe 118", "pbrviz 101", "Phong 102 ms", "desktop 91 ms", "server 60 ms",
                 "lobe_view 30", "load average 1.5-2.0"):
        assert part in note, (part, note)
    assert rep.ratios["explorer_web_remote_pbr_ms"] == 101.0


def test_layer_controls_redraw_the_lobe_and_show_the_tangent():
    """The layer settings (anisotropy, rotation, coat, sheen) are numbers of the shared table
    (the web page builds its sliders from it) that redraw only the lobe pane: its material
    gets them, its caption names them, its tangent is the rotated one; a layer the model
    cannot show (learnopengl has none) is left out and said so."""
    ctl = Controller(ExplorerState(model="filament", material="gold"), pane_size=64,
                     lobe_resolution=(12, 24))
    for key in ("anisotropy", "anisotropy_rotation", "clearcoat", "clearcoat_roughness", "sheen",
                "sheen_roughness"):
        spec = ctl.table[key]
        assert spec.kind == "number" and spec.affects == {"lobe"}, key
    ctl.dirty.clear()
    assert ctl.set("anisotropy", "0.8") and ctl.dirty == {"lobe"}
    ctl.set("anisotropy_rotation", "0.25")
    ctl.set("clearcoat", "1")
    res = P.compute("lobe", ctl)
    np.testing.assert_allclose(res.tangent, [0.0, 1.0, 0.0], atol=1e-12)
    assert "anisotropy clearcoat" in res.title
    with pytest.raises(ValueError, match="setting anisotropy: must be a finite number in \\[-1, 1\\]"):
        ctl.set("anisotropy", "2")
    ctl.set("model", "learnopengl")
    res = P.compute("lobe", ctl)
    assert res.tangent is None and "anisotropy n/a for learnopengl" in res.title
    assert ctl.state.lobe_material(ctl.scene().materials["sphere"]).layers == ()
    ctl.set("model", "vtk")
    ctl.set("anisotropy", "-0.5")       # outside VTK's [0, 1]: left out, the coat kept
    assert ctl.state.lobe_material(ctl.scene().materials["sphere"]).layers == ("clearcoat",)
