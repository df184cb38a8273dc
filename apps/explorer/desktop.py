"""The explorer as one PyVista window (``pbrviz explore``): four panes and a control column.

=========================  =============================================
top left: the lobe         the selected term as a 3D polar plot over the
                           hemisphere, with the surface, the incident and
                           mirror directions and an angle grid; ``P`` over
                           the lobe picks a direction and reads its value
top right: pbrviz PBR      the sphere scene shaded per pixel by pbrviz
bottom left: Phong         the same scene with the seed's Phong model
bottom right: VTK PBR      the same scene rendered by VTK's PBR mode
                           (:func:`pbrviz.render.vtk_backend.render_vtk`);
                           its readout is the mean |Δ| against pbrviz
=========================  =============================================

What each pane shows is computed in :mod:`.panes`; which panes a change
redraws is decided in :mod:`.state` (:class:`~.state.Controller`). This
module only displays: the three sphere panes are images shown pixel for pixel
(copied into the window's framebuffer, :mod:`.image_blit`; textured quads with
nearest texels where a copy cannot stand for them), the lobe is a mesh. Every control (slider,
radio button, checkbox, ``--set``, :meth:`Explorer.set`) goes through the
controller; the VTK pane catches up when the controls pause (a timer in a
real window, :meth:`Explorer.flush_vtk` otherwise).

Length: one window class; its length is the VTK widget layout (sliders, radio
buttons, checkboxes placed in pixels) and the latency measurement beside it.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from .state import FAST_PANES, PANES, Controller, ExplorerState, canonical_key

__all__ = ["Explorer", "screenshot", "measure_latency", "PANEL_PX"]

_BG = (0.09, 0.10, 0.12)          # window background


def lobe_context(p, wi, *, labels: bool, **kw) -> dict:
    """The lobe pane's context (surface disc, angle grid, arrows) and camera, for the
    window and the web page alike: :func:`pbrviz.lobes.add_context`, made opaque
    (the translucent disc and grid pre-blended over the background they are seen
    against, so the pane has no translucent geometry to sort or peel)."""
    from pbrviz.lobes import add_context

    context = add_context(p, wi, labels=labels, **kw)
    for key in ("disc", "grid"):
        prop = context[key].prop
        a = float(prop.opacity)
        c = np.asarray(prop.color.float_rgb, dtype=np.float64)
        prop.color = tuple(a * c + (1.0 - a) * np.asarray(_BG))
        prop.opacity = 1.0
    p.camera_position = [(1.0, -4.05, 2.35), (0.0, 0.0, 0.3), (0.0, 0.0, 1.0)]
    p.camera.view_angle = 30.0
    return context
_TEXT = "#e6eaef"
_DIM = "#9aa3ad"
PANEL_PX = 340                    # width of the control column
_WHERE = {"lobe": (0, 0), "pbr": (0, 1), "phong": (1, 0), "vtk": (1, 1)}


class Explorer:
    """The explorer window over a :class:`~.state.Controller` (tests drive it through :meth:`set`).

    Parameters
    ----------
    state : ExplorerState, optional
    pane_size : int, default 512
        Pixels per side of each of the four panes (the sphere images are
        rendered at exactly this size and shown pixel for pixel).
    off_screen : bool, optional
        Passed to ``pyvista.Plotter`` (None: PyVista's default).
    lobe_resolution : (int, int)
        The lobe grid's uniform (theta, phi) intervals, refined near peaks.
    backend : {"opencl", "numpy"}
        For the lobe and the sphere shading (the numpy reference is slow).
    """

    def __init__(self, state: ExplorerState | None = None, *, pane_size: int = 512,
                 off_screen: bool | None = None, lobe_resolution=None,
                 backend: str = "opencl", controller: Controller | None = None):
        import pyvista as pv
        from pbrviz.lobes import font_file

        self.ctl = controller or Controller(state, pane_size=pane_size, backend=backend,
                                            lobe_resolution=lobe_resolution)
        self.state = self.ctl.state
        self.pane = self.ctl.pane
        self.readouts: dict[str, str] = {}
        self.timings: dict[str, float] = {}
        self.picked = None
        self._pick_dir = None
        self.lobe_mesh = None
        self.lobe_actor = None
        self._arrows_wi = None            # the incident direction the arrows show
        self._timer_running = False
        self._shown = False
        self._closed = False
        self._needs_render = False
        self._stale: set = set(PANES)     # renderers (panes, control rows) changed since the last render
        self.partial = True               # window renders draw only the stale panes (and controls)
        self._font = font_file()
        self._texts: dict = {}
        self._widgets: dict = {}
        self._rows: dict = {}             # slider key -> its row's height in the column (pixels)
        self._choices: dict = {}
        self._radio: dict = {}
        self._checks: dict = {}
        self._blits: dict = {}            # sphere pane -> its ImageBlit
        self.callbacks = {k: self._make_callback(k) for k in self.ctl.table}

        W, H = 2 * self.pane + PANEL_PX, 2 * self.pane
        self.plotter = p = pv.Plotter(off_screen=off_screen, shape=(2, 3),
                                      groups=[(np.s_[:], 2)],
                                      col_weights=[self.pane, self.pane, PANEL_PX],
                                      window_size=(W, H), border=False, lighting="light kit",
                                      title="pbrviz explorer")
        p.disable_anti_aliasing()  # the sphere panes are images: no filtering of their pixels
        p.set_background(_BG)
        self._build_lobe_pane()
        for name in ("pbr", "phong", "vtk"):
            self._build_image_pane(name, *_WHERE[name])
        self._build_controls()
        self._stale = set(self._renderers)
        self.ctl.listen(self._on_event)
        self.update(render=False)

    # ------------------------------------------------------------------ what tests read
    @property
    def frames(self) -> dict:
        return self.ctl.frames

    @property
    def images(self) -> dict:
        return {n: self.ctl.image(n) for n in ("pbr", "phong", "vtk") if self.ctl.image(n) is not None}

    @property
    def diff(self) -> float:
        return self.ctl.diff()

    # ------------------------------------------------------------------ building
    def _build_lobe_pane(self):

        p = self.plotter
        p.subplot(0, 0)
        self.lobe_renderer = p.renderer
        self._renderers = {"lobe": p.renderer}
        p.set_background(_BG)
        self.context = lobe_context(p, self.state.wi(), labels=True, font_size=11)
        from pbrviz.lobe_plot import FlatLitColour

        # the disc unlit, in the colour the light kit gives it (the same pixels, ~2 ms less)
        self._disc = FlatLitColour(self.context["disc"], p.renderer, (0.0, 0.0, 1.0))
        if "EGL" not in p.render_window.GetClassName() and "OSMesa" not in p.render_window.GetClassName():
            p.renderer.enable_anti_aliasing("fxaa")  # a real window; EGL would fall back to slow SSAA
        self._text("lobe_title", "", (0, 0), "upper_left", 13)
        self._text("lobe_info", "", (0, 0), "lower_left", 11)

    def _build_image_pane(self, name, row, col):
        """A pane showing an image pixel for pixel: copied into the framebuffer
        (:class:`~.image_blit.ImageBlit`), else a textured quad (parallel camera, nearest texels)."""
        import pyvista as pv

        p = self.plotter
        p.subplot(row, col)
        p.set_background(_BG)
        n = self.pane
        img = pv.ImageData(dimensions=(n, n, 1))
        img.point_data["rgb"] = np.zeros((n * n, 3), np.uint8)
        tex = pv.Texture(img)
        tex.interpolate = False
        tex.mipmap = False
        tex.repeat = False
        quad = pv.Plane(center=(n / 2.0, n / 2.0, 0.0), direction=(0, 0, 1), i_size=n, j_size=n,
                        i_resolution=1, j_resolution=1)
        quad.texture_map_to_plane(origin=(0, 0, 0), point_u=(n, 0, 0), point_v=(0, n, 0),
                                  inplace=True)
        actor = p.add_mesh(quad, texture=tex, lighting=False, show_scalar_bar=False,
                           pickable=False, name=f"{name}-image", color="white")
        cam = p.camera
        cam.parallel_projection = True
        cam.focal_point = (n / 2.0, n / 2.0, 0.0)
        cam.position = (n / 2.0, n / 2.0, 10.0 * n)
        cam.up = (0.0, 1.0, 0.0)
        cam.parallel_scale = n / 2.0
        p.renderer.ResetCameraClippingRange()
        p.renderer.SetInteractive(False)  # a picture, not a scene: no rotating it by accident
        from .image_blit import ImageBlit

        # the image copied into the framebuffer where that gives the quad's pixels (~2 ms less)
        self._blits[name] = ImageBlit(p.renderer, n, actor, img)
        setattr(self, f"{name}_image", img)
        setattr(self, f"{name}_renderer", p.renderer)
        self._renderers[name] = p.renderer
        self._text(f"{name}_title", "", (row, col), "upper_left", 12)
        self._text(f"{name}_info", "", (row, col), "lower_left", 10)

    def _text(self, name, text, where, position, size, color=_TEXT):
        """A corner readout of a pane (:class:`~.corner_text.CornerText`: what
        ``add_text(position=<corner>)`` draws), updated by :meth:`_set_text`."""
        import pyvista as pv

        from .corner_text import CornerText

        p = self.plotter
        p.subplot(*where)
        prop = pv.TextProperty(color=color, font_file=self._font, shadow=False)
        prop.SetLineSpacing(1.3)
        readout = CornerText(p.renderer, position, size, prop)
        readout.set(text)
        self.readouts[name] = text
        self._texts[name] = readout
        return readout

    def _set_text(self, name, text):
        if self.readouts.get(name) != text:
            self._stale.add(name.split("_")[0])
        self.readouts[name] = text
        self._texts[name].set(text)
        self._needs_render = True

    # ------------------------------------------------------------------ controls
    def _build_controls(self):
        """The control column, generic over the settings: numbers and long choices as sliders,
        the lobe term as radio buttons, flags as checkboxes (positions in its pixels)."""
        p = self.plotter
        p.subplot(0, 2)
        bg = (0.12, 0.13, 0.15)
        p.set_background(bg)
        self._renderers["controls"] = p.renderer
        Wwin, Hwin = p.window_size
        f = Hwin / 1024.0
        self._panel = (Wwin, Hwin)
        font = dict(render=False, font_file=self._font)
        p.add_text("pbrviz explorer", position=(18, Hwin - 46 * f), font_size=16, color=_TEXT,
                   **font)
        p.add_text("BRDF lobes · OpenCL vs VTK", position=(18, Hwin - 70 * f), font_size=9,
                   color=_DIM, **font)
        table = self.ctl.table
        sliders = [s for s in table.values() if s.kind == "number" or
                   (s.kind == "choice" and s.key != "term")]
        step = min(70.0, 560.0 / max(len(sliders), 1)) * f
        y = Hwin - 128 * f
        for s in sliders:
            if s.kind == "number":
                self._slider(s.key, s.label, (s.lo, s.hi), self.state.get(s.key),
                             "%.2f" if s.step < 1 else "%.0f", y)
            else:
                self._choice_slider(s.key, s.label, list(s.choices), self.state.get(s.key), y)
            self._rows[s.key] = y
            y -= step
        self._split_rows(step)
        y += step - 62 * f
        p.add_text("lobe term", position=(18, y), font_size=11, color=_DIM, **font)
        y -= 40 * f
        for i, t in enumerate(table["term"].choices):
            bx = 22 + (i % 3) * 104
            by = y - (i // 3) * 40 * f
            w = p.add_radio_button_widget(self._radio_callback(t), "term",
                                          value=(t == self.state.term), position=(bx, by), size=24,
                                          border_size=4, color_on="#ffb000", color_off="#4a515a",
                                          background_color=bg)
            self._radio[t] = w
            p.add_text(t, position=(bx + 32, by + 2), font_size=11, color=_TEXT, **font)
        y -= 2 * 40 * f + 14 * f
        for s in (s for s in table.values() if s.kind == "flag"):
            w = p.add_checkbox_button_widget(self._check_callback(s.key),
                                             value=bool(self.state.get(s.key)), position=(22, y),
                                             size=24, border_size=3, color_on="#ffb000",
                                             color_off="#4a515a", background_color=bg)
            self._checks[s.key] = w
            p.add_text(s.label, position=(54, y + 2), font_size=10, color=_TEXT, **font)
            y -= 38 * f
        p.add_text("Drag the lobe to rotate it.\nP over the lobe: its value there.\n"
                   "The VTK pane catches up\nwhen the controls pause.", position=(18, 14),
                   font_size=8, color=_DIM, **font)

    #: a slider row gets its own renderer when rows are at least this many pixels apart
    #: (its label, ~24 px of text 16 px above the slider, must fit in its band)
    ROW_SPLIT_PX = 60.0

    def _split_rows(self, step):
        """Give each slider row (slider and its label) a renderer of its own over the column.

        A control change then redraws one band of ~70 x 340 pixels instead of the whole
        column (~1.5 instead of ~5 ms on llvmpipe). The same pixels at 512² panes: the
        band has the column's background, the label keeps its pixel position, and the
        slider's widths (fractions of its renderer's height) are rescaled to the band's
        height (where rows fall between pixels, e.g. 440² panes, a tube's edge row may
        differ by one pixel). Only when the rows are far enough apart for a band to hold
        one (:attr:`ROW_SPLIT_PX`); smaller windows keep one column renderer. A
        render of the whole column draws its bands again (it clears them).
        """
        if step < self.ROW_SPLIT_PX or not self._rows:
            return
        from vtkmodules.vtkRenderingCore import vtkRenderer

        Wwin, Hwin = self._panel
        column = self._renderers["controls"]
        x0 = column.GetViewport()[0]
        for key, y in self._rows.items():
            w, label, _ = self._widgets[key]
            b0, b1 = math.floor(y - 0.35 * step), math.floor(y + 0.65 * step)   # whole pixels
            band = vtkRenderer()
            band.SetViewport(x0, b0 / Hwin, 1.0, b1 / Hwin)
            band.SetBackground(column.GetBackground())
            band.SetLayer(column.GetLayer())
            self.plotter.render_window.AddRenderer(band)
            column.RemoveViewProp(label)
            band.AddViewProp(label)
            lx, ly = label.GetPosition()
            label.SetPosition(lx, ly - b0)
            rep = w.GetRepresentation()
            w.Off()
            w.SetCurrentRenderer(band)
            w.SetDefaultRenderer(band)
            for c in (rep.GetPoint1Coordinate(), rep.GetPoint2Coordinate()):
                vx, vy, vz = c.GetValue()
                c.SetValue(vx, vy - b0 / Hwin, vz)   # counted from its renderer's origin
            k = Hwin / (b1 - b0)
            rep.SetTubeWidth(rep.GetTubeWidth() * k)
            rep.SetSliderWidth(rep.GetSliderWidth() * k)
            rep.SetEndCapWidth(rep.GetEndCapWidth() * k)
            w.On()
            self._renderers[f"controls:{key}"] = band

    def _place(self, widget, y_px, height=0.02):
        Wwin, Hwin = self._panel
        rep = widget.GetRepresentation()
        # vtkSliderRepresentation2D: normalized display coordinates counted from the
        # origin of the widget's renderer (the control column), in units of the window
        rep.GetPoint1Coordinate().SetCoordinateSystemToNormalizedDisplay()
        rep.GetPoint1Coordinate().SetValue(30 / Wwin, y_px / Hwin)
        rep.GetPoint2Coordinate().SetCoordinateSystemToNormalizedDisplay()
        rep.GetPoint2Coordinate().SetValue((PANEL_PX - 30) / Wwin, y_px / Hwin)
        rep.SetTitleHeight(height)
        rep.SetLabelHeight(0.017)
        rep.SetSliderLength(0.018)
        rep.SetSliderWidth(0.022)
        rep.SetTubeWidth(0.005)
        rep.SetEndCapLength(0.004)
        rep.SetEndCapWidth(0.018)
        rep.GetSliderProperty().SetColor(1.0, 0.69, 0.0)
        rep.GetTubeProperty().SetColor(0.42, 0.46, 0.52)
        rep.GetCapProperty().SetColor(0.42, 0.46, 0.52)
        if self._font:
            for tp in (rep.GetTitleProperty(), rep.GetLabelProperty()):
                tp.SetFontFamily(4)  # VTK_FONT_FILE
                tp.SetFontFile(self._font)
                tp.BoldOff()
                tp.ShadowOff()

    def _slider(self, key, title, rng, value, fmt, y_px):
        cb = self.callbacks[key]
        w = self.plotter.add_slider_widget(lambda v: cb(float(v)), rng, value=value, title="",
                                           color=_TEXT, interaction_event="always",
                                           pass_widget=False)
        w.GetRepresentation().ShowSliderLabelOff()
        self._place(w, y_px)
        label = self.plotter.add_text(" ", position=(18, y_px + 16 * self._panel[1] / 1024.0),
                                      font_size=10, color=_TEXT, render=False,
                                      font_file=self._font)
        self._widgets[key] = (w, label, lambda v: f"{title}   {fmt % v}")
        self._sync_widget(key)

    def _choice_slider(self, key, title, names, value, y_px):
        cb = self.callbacks[key]

        def on_slide(v, widget):
            i = int(round(float(v)))
            widget.GetRepresentation().SetValue(i)  # snap to the item
            cb(names[i])

        w = self.plotter.add_slider_widget(on_slide, (0, len(names) - 1), value=names.index(value),
                                           title="", color=_TEXT, interaction_event="always",
                                           pass_widget=True)
        w.GetRepresentation().ShowSliderLabelOff()
        self._place(w, y_px)
        label = self.plotter.add_text(" ", position=(18, y_px + 16 * self._panel[1] / 1024.0),
                                      font_size=10, color=_TEXT, render=False,
                                      font_file=self._font)
        self._widgets[key] = (w, label, lambda v: f"{title}   {v}")
        self._choices[key] = names
        self._sync_widget(key)

    def _radio_callback(self, term):
        cb = self.callbacks["term"]
        return lambda: cb(term)

    def _check_callback(self, key):
        cb = self.callbacks[key]
        return lambda v: cb(bool(v))

    def _sync_widget(self, key):
        """Show the state's value on its widget (and the slider's label)."""
        v = self.state.get(key)
        band = f"controls:{key}"
        self._stale.add(band if band in self._renderers else "controls")
        if key in self._widgets:
            w, label, fmt = self._widgets[key]
            rep = w.GetRepresentation()
            if key in self._choices:
                rep.SetValue(self._choices[key].index(v))
                label.SetInput(fmt(v))
            else:
                if abs(rep.GetValue() - float(v)) > 1e-9:
                    rep.SetValue(float(v))
                label.SetInput(fmt(float(v)))
        elif key == "term" and self._radio:
            for t, w in self._radio.items():
                w.GetRepresentation().SetState(int(t == v))
        elif key in self._checks:
            self._checks[key].GetRepresentation().SetState(int(bool(v)))

    # ------------------------------------------------------------------ changes
    def _make_callback(self, key):
        def callback(value):
            return self._on_control(key, value)

        callback.__name__ = f"on_{key}"
        return callback

    def _on_control(self, key, value):
        """The one path of every control: the controller validates and marks; redraw the fast panes."""
        changed = self.ctl.set(key, value)
        if changed and not self._timer_running:   # driven from code: redraw now
            self.update()
        return changed

    def set(self, key: str, value) -> bool:
        """Change one setting through its control's callback; True when something changed."""
        return self.callbacks[canonical_key(key, self.ctl.table)](value)

    def set_many(self, settings: dict):
        for k, v in settings.items():
            self.set(k, v)

    def _on_event(self, what, payload):
        """The controller's news: a setting changed (move its widget) or a pane was recomputed."""
        if what == "state":
            self._sync_widget(payload)
            if "vtk" in self.ctl.dirty:
                self._set_text("vtk_info", "updating…")
        elif what == "lobe":
            self._show_lobe(payload)
        elif what in ("pbr", "phong", "vtk"):
            self._show_image(what, payload)
        elif what == "diff":
            from .panes import vtk_caption

            self._set_text("vtk_info", vtk_caption(self.ctl))

    # ------------------------------------------------------------------ redraws
    def update(self, *, render: bool = True):
        """Redraw the out-of-date fast panes (lobe, pbrviz, Phong); the VTK pane waits."""
        t0 = time.perf_counter()
        self.ctl.update(FAST_PANES)
        self.timings["fast"] = time.perf_counter() - t0
        if render:
            self._render()

    def _render(self, *, full: bool = False):
        """Render the window; unless ``full``, only the panes that changed are drawn.

        The window renders into VTK's own framebuffer, which keeps the pixels of
        a renderer that is not drawn (``SetDraw(False)``), so an unchanged pane
        or control row costs nothing (nor does PyVista's empty overlay layer);
        the control column itself is drawn only when a control outside the
        slider rows changed (its bands with it); every other render (the interactor's, on expose or when
        the lobe is rotated) draws every pane as usual.
        """
        if not self._shown or self._closed:
            return
        t0 = time.perf_counter()
        skip, panes = [], []
        if not full and self.partial:
            stale = set(self._stale)
            if "controls" in stale:     # the column clears its bands: they are drawn again too
                stale.update(n for n in self._renderers if n.startswith("controls:"))
            panes = [n for n in PANES if n not in stale]
            skip = [r for n, r in self._renderers.items() if n not in stale] + self._empty_layers()
        for ren in skip:
            ren.SetDraw(False)
        try:
            self.plotter.render()
        finally:
            for ren in skip:
                ren.SetDraw(True)
        self._stale = set()
        self._needs_render = False
        self.timings["render"] = time.perf_counter() - t0
        self.timings["drawn"] = len(PANES) - len(panes)

    def _empty_layers(self) -> list:
        """The window's renderers above layer 0 that hold nothing (PyVista's overlay
        renderer): drawing one only clears depth after everything else is drawn, ~1 ms."""
        rens = self.plotter.render_window.GetRenderers()
        out = []
        for i in range(rens.GetNumberOfItems()):
            ren = rens.GetItemAsObject(i)
            if ren.GetLayer() > 0 and ren.GetViewProps().GetNumberOfItems() == 0:
                out.append(ren)
        return out

    def _lobe_normals(self, mesh):
        """``mesh`` (shallow-copied) with point normals: ``compute_normals(cell_normals=False,
        split_vertices=False, consistent_normals=False, auto_orient_normals=False)``.

        With splitting, consistency and orientation off, vtkPolyDataNormals computes
        them with two functions of its own, ``GetCellNormals`` then
        ``GetPointNormals`` (the same arrays, bit for bit: tested); called directly,
        without the filter's pipeline pass and its two copies of the mesh
        (~1 ms less per change).
        """
        import pyvista as pv
        from vtkmodules.vtkFiltersCore import vtkPolyDataNormals

        out = pv.PolyData()
        out.shallow_copy(mesh)
        cells = vtkPolyDataNormals.GetCellNormals(out)
        out.GetPointData().SetNormals(vtkPolyDataNormals.GetPointNormals(out, cells, 1.0))
        return out

    def _show_lobe(self, res):
        from pbrviz.lobes import add_lobe, incident_arrow, mirror_arrow

        t0 = time.perf_counter()
        s = self.state
        p = self.plotter
        p.subplot(0, 0)
        mesh = self._lobe_normals(res.mesh)
        top = res.top
        if self.lobe_actor is None:
            self.lobe_mesh = mesh
            self.lobe_actor = add_lobe(p, mesh, scalar_bar=True, pickable=True)
            # the shown mesh straight into the mapper: it has its normals and active scalars
            # already, which PyVista's two Python pipeline stages (smooth shading, active
            # scalars) would otherwise re-check on every change (~1.5 ms)
            self.lobe_actor.mapper.SetInputData(self.lobe_mesh)
        else:
            self.lobe_mesh.shallow_copy(mesh)   # the arrays are this step's own: no copy
            for sb in p.scalar_bars.values():
                sb.SetTitle(f"{s.term}\n")
        self._stale.add("lobe")
        self.lobe_actor.mapper.scalar_range = (0.0, top if top > 0 else 1.0)
        fit = 1.0 / top if top > 0 else 1.0
        self.lobe_actor.scale = (fit, fit, fit)
        wi = tuple(float(x) for x in res.wi)
        if wi != self._arrows_wi:   # the arrows follow the light only (most changes leave it)
            self.context["incident"].mapper.dataset.copy_from(incident_arrow(res.wi, length=1.25))
            self.context["mirror"].mapper.dataset.copy_from(mirror_arrow(res.wi, length=1.25))
            self._arrows_wi = wi
        self._set_text("lobe_title", res.title)
        if self._pick_dir is not None:
            self.pick_direction(self._pick_dir)
        else:
            self._update_pick_text()
        self.timings["lobe_eval"] = res.timings["lobe_eval"]
        self.timings["lobe"] = self.ctl.timings.get("lobe", 0.0) + time.perf_counter() - t0

    def _show_image(self, name, res):
        self._blits[name].set(res.image)
        self._stale.add(name)
        self._set_text(f"{name}_title", res.title)
        if name != "vtk":
            self._set_text(f"{name}_info", res.info)
        for k, v in res.timings.items():
            self.timings[k] = v
        self.timings[name] = self.ctl.timings.get(name, 0.0)

    def flush_vtk(self, *, render: bool = True, force: bool = True):
        """Let the VTK pane catch up now (``force``) or once the controls have paused; True if redrawn."""
        changed = self.ctl.catch_up(force=force)
        if changed and render:
            self._render()
        return changed

    def tick(self, *_):
        """The timer's work: redraw what changed, then let the VTK pane catch up once settled."""
        if self._closed:
            return
        if set(FAST_PANES) & self.ctl.dirty:
            self.update()
        if self.ctl.catch_up():
            self._needs_render = True
        if self._needs_render:
            self._render()

    def render(self):
        """Bring every pane up to date and render one complete frame."""
        self._ensure_shown()
        self.ctl.refresh()
        self._render(full=True)

    def _ensure_shown(self):
        if not self._shown:
            self.plotter.show(auto_close=False)
            self._shown = True

    # ------------------------------------------------------------------ picking
    def pick_direction(self, direction):
        """The value of the current lobe along ``direction`` (any length, upper hemisphere)."""
        from pbrviz.lobes import lobe_values

        d = np.asarray(direction, dtype=np.float64).reshape(3)
        n = float(np.linalg.norm(d))
        if not math.isfinite(n) or n == 0.0:
            raise ValueError("pick_direction needs a non-zero direction")
        d = d / n
        d[2] = max(d[2], 0.0)
        d = d / np.linalg.norm(d)
        s = self.state
        v = float(lobe_values(s.brdf_model(), self.ctl.scene().materials["sphere"], s.term, s.wi(), d[None, :],
                              cosine=s.cosine, scale="log" if s.log_scale else "linear")[0])
        theta = math.degrees(math.acos(min(max(d[2], -1.0), 1.0)))
        phi = math.degrees(math.atan2(d[1], d[0])) % 360.0
        self.picked = (theta, phi, v)
        self._pick_dir = d
        self._update_pick_text()
        return v

    def _update_pick_text(self):
        if self.picked is None:
            self._set_text("lobe_info", "P over the lobe: value along that direction")
            return
        theta, phi, v = self.picked
        self._set_text("lobe_info", f"picked θ={theta:.1f}° φ={phi:.1f}°: {self.state.term} = {v:.5g}")

    def _on_pick(self, point, *_):
        if point is None:
            return
        self.pick_direction(np.asarray(point, float))
        self._render()

    # ------------------------------------------------------------------ windows
    def screenshot(self, path=None) -> np.ndarray:
        """Render one complete frame and return it (and write it when ``path`` is given)."""
        self.render()
        img = self.plotter.screenshot(None, return_img=True)
        if path is not None:
            from pathlib import Path

            from PIL import Image

            from pbrviz.atomic import write_atomic

            path = Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            write_atomic(path, lambda t: Image.fromarray(np.asarray(img)).save(t, format="PNG"))
        return img

    def _enable_picking(self):
        p = self.plotter
        p.subplot(0, 0)
        p.enable_point_picking(callback=self._on_pick, show_message=False, show_point=True,
                               color="#5ab4ff", point_size=12, left_clicking=False,
                               use_picker=False)

    def start_timer(self, ms: int = 40):
        """The repeating timer that coalesces control changes and lets the VTK pane catch up."""
        iren = self.plotter.iren
        if iren is None:
            return False
        iren.add_observer("TimerEvent", self.tick)
        iren.interactor.CreateRepeatingTimer(int(ms))
        self._timer_running = True
        return True

    def open(self):
        """Open the real window without blocking (``show(interactive_update=True)``)."""
        self._enable_picking()
        self.plotter.show(auto_close=False, interactive_update=True)
        self._shown = True
        self.start_timer()
        self.render()

    def show(self):
        """Open the window and run its event loop until it is closed."""
        self.open()
        self.plotter.iren.start()  # returns when the window is closed
        self.close()

    def close(self):
        if self._closed and self.plotter.render_window is None:
            return
        self._closed = True
        self._timer_running = False
        for blit in self._blits.values():
            blit.release()
        self.plotter.close()


# --------------------------------------------------------------------------- entry points

def screenshot(path, settings: dict | None = None, *, pane_size: int = 512) -> np.ndarray:
    """Build the explorer offscreen with ``settings``, render one frame, write ``path``."""
    app = Explorer(ExplorerState(), pane_size=pane_size, off_screen=True)
    try:
        app.set_many(settings or {})
        # one frame for print: supersample the lobe pane only (the sphere panes are images)
        app.lobe_renderer.enable_anti_aliasing("ssaa")
        return app.screenshot(path)
    finally:
        app.close()


def _pocl_binaries() -> int:
    """How many kernel binaries PoCL has compiled into its cache (one per kernel and local
    size; None when the cache folder is unknown)."""
    import os
    from pathlib import Path

    root = os.environ.get("POCL_CACHE_DIR")
    if not root or not Path(root).is_dir():
        return None
    return sum(1 for _ in Path(root).rglob("*.so"))


def measure_latency(size: int = 512, n: int = 40, *, vtk_every: int = 8) -> dict:
    """Time a roughness sweep of ``n`` steps through the explorer at ``size`` × ``size`` panes.

    Each step is one control change, timed to the lobe and both OpenCL panes
    redrawn and the window rendered (``fast_ms``: what a user sees at once;
    median, 90th percentile and maximum). Every ``vtk_every`` steps the VTK
    pane is then made to catch up (``vtk_ms``: its own render_vtk plus the
    window render). The parts (medians): ``lobe_ms`` (lobe computed and
    shown, normals included), ``lobe_eval_ms`` (:func:`pbrviz.lobes.lobe`
    alone), ``pbr_ms`` / ``phong_ms`` (shading into the pane), ``render_ms``
    (the window render: only the changed panes and the changed slider row
    drawn, and the step ends with their new pixels in the window's
    framebuffer) and ``full_render_ms`` (every pane and the whole control
    column drawn). ``new_binaries`` counts the kernel binaries PoCL compiled during
    the sweep (a new local size compiles the kernel again): 0 means no step
    recompiled anything.
    """
    app = Explorer(ExplorerState(), pane_size=size, off_screen=True)
    try:
        app.render()
        for v in (0.2, 0.4):  # warm-up: kernel builds, first renders
            app.set("roughness", v)
            app.flush_vtk()
        full = []
        for _ in range(3):
            t0 = time.perf_counter()
            app._render(full=True)
            full.append(1e3 * (time.perf_counter() - t0))
        bins0 = _pocl_binaries()
        rec = {k: [] for k in ("fast_ms", "lobe_ms", "lobe_eval_ms", "pbr_ms", "phong_ms",
                               "render_ms")}
        vtk = []
        for i in range(int(n)):
            v = round(0.05 + 0.9 * i / max(int(n) - 1, 1), 4)
            t0 = time.perf_counter()
            app.set("roughness", v)
            rec["fast_ms"].append(1e3 * (time.perf_counter() - t0))
            for k in ("lobe", "lobe_eval", "pbr", "phong", "render"):
                rec[f"{k}_ms"].append(1e3 * app.timings.get(k, float("nan")))
            if vtk_every and i % int(vtk_every) == 0:
                t1 = time.perf_counter()
                app.flush_vtk()
                vtk.append(1e3 * (time.perf_counter() - t1))
        bins1 = _pocl_binaries()
        fast = sorted(rec["fast_ms"])
        out = {k: statistics.median(v) for k, v in rec.items()}
        out.update(fast_p90_ms=fast[min(len(fast) - 1, int(0.9 * len(fast)))], fast_max_ms=fast[-1],
                   vtk_ms=statistics.median(vtk) if vtk else float("nan"),
                   full_render_ms=statistics.median(full),
                   new_binaries=None if bins0 is None else bins1 - bins0,
                   size=size, n=int(n), window=tuple(app.plotter.window_size),
                   lobe_points=int(app.lobe_mesh.n_points), diff_levels=app.diff)
        return out
    finally:
        app.close()
