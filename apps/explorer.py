"""The interactive lobe explorer (``pbrviz explore``): one PyVista window, four linked panes.

=========================  =============================================
top left: the lobe         the selected term as a 3D polar plot over the
                           hemisphere (:func:`pbrviz.lobes.lobe`, OpenCL),
                           with the surface, the incident and mirror
                           directions and an angle grid; ``P`` over the
                           lobe picks a direction and reads its value
top right: pbrviz PBR      a unit sphere shaded per pixel by the OpenCL
                           renderer (:func:`pbrviz.render.shading.shade`)
                           with the selected model, material and light
bottom left: Phong         the same G-buffer shaded with the seed's Phong
                           model (shininess 2/alpha² - 2), for contrast
bottom right: VTK PBR      a ``pyvista.Sphere`` with ``pbr=True`` lit by
                           the same directional light; its readout is the
                           mean |Δ| (8-bit levels) against the pbrviz pane
=========================  =============================================

The light follows the incident angles: in the sphere panes the camera looks
down -z, x to the right and y up, and the light comes from
(sin θ cos φ, sin θ sin φ, cos θ) -- the lobe's wi for the sphere point that
faces the camera. The light is directional with intensity π (so a white
Lambertian surface facing it shows radiance 1); no ambient (VTK's PBR mode
has none without an environment). Base colours are rounded to 8 bits, as
PyVista hands colours to VTK.

All state lives in :class:`ExplorerState`; every control (slider, radio
button, checkbox, ``--set``, :meth:`Explorer.set`) goes through the same
callback in :attr:`Explorer.callbacks`. A change redraws only the panes it
affects (:data:`AFFECTS`): the lobe and the OpenCL panes at once, the VTK pane
lagging behind (applied by a timer when the window is interactive, by
:meth:`Explorer.flush_vtk` otherwise) -- it is the slow one.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import time
from dataclasses import dataclass

import numpy as np

__all__ = ["ExplorerState", "Explorer", "KEYS", "AFFECTS", "parse_setting", "parse_settings",
           "screenshot", "measure_latency"]

#: Every setting, with what its value may be (for messages).
KEYS: dict[str, str] = {
    "model": "a BRDF model preset",
    "material": "a material preset",
    "base_color": "r,g,b in [0, 1] or #rrggbb (overrides the preset's colour)",
    "roughness": "a number in [0, 1]",
    "metallic": "a number in [0, 1]",
    "theta": "incident polar angle in degrees, [0, 90]",
    "phi": "incident azimuth in degrees, [0, 360]",
    "term": "the lobe term",
    "log_scale": "true/false: plot log10(1 + x)",
    "cosine": "true/false: multiply by the cosine",
}
_ALIASES = {"log": "log_scale", "cos": "cosine", "color": "base_color", "colour": "base_color",
            "base_colour": "base_color", "theta_i": "theta", "phi_i": "phi"}

#: Which panes each setting redraws.
AFFECTS: dict[str, frozenset] = {
    "model": frozenset({"lobe", "pbr"}),
    "material": frozenset({"lobe", "pbr", "phong", "vtk"}),
    "base_color": frozenset({"lobe", "pbr", "phong", "vtk"}),
    "roughness": frozenset({"lobe", "pbr", "phong", "vtk"}),
    "metallic": frozenset({"lobe", "pbr", "vtk"}),
    "theta": frozenset({"lobe", "pbr", "phong", "vtk"}),
    "phi": frozenset({"lobe", "pbr", "phong", "vtk"}),
    "term": frozenset({"lobe"}),
    "log_scale": frozenset({"lobe"}),
    "cosine": frozenset({"lobe"}),
}
PANES = ("lobe", "pbr", "phong", "vtk")

_BG = (0.09, 0.10, 0.12)          # window background
_SPHERE_BG = (0.16, 0.17, 0.20)   # sphere panes' background (as displayed)
_TEXT = "#e6eaef"
_DIM = "#9aa3ad"
_LIGHT_INTENSITY = math.pi        # PBR panes: a white Lambertian surface facing the light shows 1
_PHONG_INTENSITY = 1.0            # the seed's Phong has no 1/pi in its diffuse term
_CAMERA_DISTANCE = 4.5
_PANEL_PX = 340                   # width of the control column


def _models():
    from pbrviz import MODELS

    return MODELS


def _materials():
    from pbrviz.scene.presets import MATERIAL_PRESETS

    return MATERIAL_PRESETS


def _terms():
    from pbrviz.lobes import TERMS

    return TERMS


def _q8(rgb) -> tuple:
    """A colour rounded to 8 bits per channel, as PyVista hands colours to VTK."""
    return tuple(float(round(min(max(float(c), 0.0), 1.0) * 255.0)) / 255.0 for c in rgb)


@dataclass
class ExplorerState:
    """What the explorer shows: model, material, light and lobe options.

    ``base_color`` / ``metallic`` of None mean the material preset's own;
    ``theta`` and ``phi`` are the incident direction in degrees (z up).
    """

    model: str = "learnopengl"
    material: str = "gold"
    base_color: tuple | None = None
    roughness: float = 0.3
    metallic: float | None = None
    theta: float = 45.0
    phi: float = 0.0
    term: str = "f_r"
    log_scale: bool = False
    cosine: bool = False

    def preset(self):
        return _materials()[self.material]

    def effective_base_color(self) -> tuple:
        return _q8(self.base_color if self.base_color is not None else self.preset().base_color)

    def effective_metallic(self) -> float:
        return float(self.preset().metallic if self.metallic is None else self.metallic)

    def material_obj(self):
        """The pbrviz Material all panes use (colour rounded to 8 bits)."""
        pre = self.preset()
        changes = dict(base_color=self.effective_base_color(), metallic=self.effective_metallic(),
                       roughness=float(self.roughness))
        if self.base_color is not None:  # a custom colour: conductor optics follow it
            changes.update(eta=None, k=None)
        return pre.replace(**changes)

    def wi(self) -> np.ndarray:
        from pbrviz.lobes import incident_direction

        return incident_direction(self.theta, self.phi)

    def phong_material(self):
        """The material for the Phong pane: shininess matched to alpha, n = 2/alpha² - 2."""
        from pbrviz.constants import ALPHA_MIN

        mat = self.material_obj()
        alpha = max(float(self.roughness) ** 2, ALPHA_MIN)
        n = min(max(2.0 / alpha**2 - 2.0, 1.0), 1.0e4)
        return mat.replace(shininess=n)


# --------------------------------------------------------------------------- settings

def _bool(text) -> bool:
    if isinstance(text, bool):
        return text
    if isinstance(text, (int, np.integer)) and int(text) in (0, 1):
        return bool(text)
    t = str(text).strip().lower()
    if t in ("1", "true", "yes", "on"):
        return True
    if t in ("0", "false", "no", "off"):
        return False
    raise ValueError(f"expected true or false, got {text!r}")


def _number(text, lo, hi) -> float:
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise ValueError(f"expected a number in [{lo:g}, {hi:g}], got {text!r}") from None
    if not math.isfinite(v) or v < lo or v > hi:
        raise ValueError(f"expected a number in [{lo:g}, {hi:g}], got {text!r}")
    return v


def _choice(text, allowed) -> str:
    t = str(text).strip()
    if t not in allowed:
        raise ValueError(f"{t!r} is not one of: {', '.join(allowed)}")
    return t


def _color(text) -> tuple | None:
    if text is None:
        return None
    if isinstance(text, str):
        t = text.strip()
        if t.lower() in ("none", "preset"):
            return None
        if t.startswith("#") and len(t) == 7:
            try:
                return tuple(int(t[i:i + 2], 16) / 255.0 for i in (1, 3, 5))
            except ValueError:
                pass
            raise ValueError(f"expected #rrggbb, got {text!r}")
        parts = [p for p in t.replace(" ", ",").split(",") if p]
    else:
        parts = list(np.broadcast_to(np.asarray(text, dtype=object), (3,)))
    if len(parts) == 1:
        parts = parts * 3
    if len(parts) != 3:
        raise ValueError(f"expected r,g,b (three numbers in [0, 1]) or #rrggbb, got {text!r}")
    return tuple(_number(p, 0.0, 1.0) for p in parts)


def _canonical_key(key: str) -> str:
    k = str(key).strip()
    k = _ALIASES.get(k, k)
    if k not in KEYS:
        raise ValueError(f"unknown setting {key!r}; the settings are: {', '.join(KEYS)}")
    return k


def parse_value(key: str, value):
    """A setting's value from text (or a Python value), validated; ValueError names the allowed ones."""
    k = _canonical_key(key)
    try:
        if k == "model":
            return _choice(value, _models())
        if k == "material":
            return _choice(value, tuple(_materials()))
        if k == "term":
            return _choice(value, _terms())
        if k == "base_color":
            return _color(value)
        if k in ("roughness", "metallic"):
            return _number(value, 0.0, 1.0)
        if k == "theta":
            return _number(value, 0.0, 90.0)
        if k == "phi":
            return _number(value, 0.0, 360.0)
        return _bool(value)
    except ValueError as e:
        raise ValueError(f"setting {k}: {e} ({k} is {KEYS[k]})") from None


def parse_setting(text: str) -> tuple[str, object]:
    """``"key=value"`` -> (key, value) with the value validated.

    Examples
    --------
    >>> parse_setting("roughness=0.3")
    ('roughness', 0.3)
    >>> parse_setting("rough=0.3")
    Traceback (most recent call last):
    ...
    ValueError: unknown setting 'rough'; the settings are: model, material, base_color, roughness, metallic, theta, phi, term, log_scale, cosine
    """
    if "=" not in str(text):
        raise ValueError(f"--set wants key=value, got {text!r}; the settings are: {', '.join(KEYS)}")
    key, value = str(text).split("=", 1)
    k = _canonical_key(key)
    return k, parse_value(k, value)


def parse_settings(items) -> dict:
    """Several ``key=value`` strings -> an ordered dict (later ones win)."""
    out: dict = {}
    for it in items or ():
        k, v = parse_setting(it)
        out.pop(k, None)
        out[k] = v
    return out


# --------------------------------------------------------------------------- the app

def _sphere_gbuffer(scene, width, height):
    """The G-buffer of the sphere scene: the library's ray caster, or an analytic fallback."""
    try:
        from pbrviz.render.visibility import gbuffer
    except ImportError:  # pragma: no cover - visibility not available
        gbuffer = None
    if gbuffer is not None:
        return gbuffer(scene, backend="numpy", width=width, height=height)
    from pbrviz.render.gbuffer import GBuffer

    org, d = scene.camera.rays(width, height)
    b = np.sum(org * d, axis=-1)
    c = np.sum(org * org, axis=-1) - 1.0
    disc = b * b - c
    hit = disc >= 0
    t = np.where(hit, -b - np.sqrt(np.maximum(disc, 0.0)), np.inf)
    hit &= t > 0
    pos = np.where(hit[..., None], org + d * np.where(hit, t, 0.0)[..., None], 0.0)
    nrm = np.where(hit[..., None], pos, 0.0)
    return GBuffer(pos, nrm, np.where(hit, 0, -1).astype(np.int32), hit, t,
                   np.asarray(scene.camera.position, float))


class Explorer:
    """The explorer window and its update logic (tests drive it through :meth:`set`).

    Parameters
    ----------
    state : ExplorerState, optional
    pane_size : int, default 512
        Pixels per side of each of the four panes (the OpenCL images are
        rendered at exactly this size, so pbrviz and VTK compare pixel for pixel).
    off_screen : bool, optional
        Passed to ``pyvista.Plotter`` (None: PyVista's default).
    lobe_resolution : (int, int)
        The lobe grid's uniform (theta, phi) intervals, refined near peaks.
    backend : {"opencl", "numpy"}
        For the lobe and the sphere shading (the numpy reference is slow).
    """

    def __init__(self, state: ExplorerState | None = None, *, pane_size: int = 512,
                 off_screen: bool | None = None, lobe_resolution=(72, 144),
                 backend: str = "opencl"):
        import pyvista as pv

        self.state = dataclasses.replace(state) if state is not None else ExplorerState()
        self.pane = int(pane_size)
        if self.pane < 64:
            raise ValueError(f"pane_size must be at least 64 pixels, got {pane_size}")
        self.lobe_resolution = lobe_resolution
        self.backend = backend
        self.frames = {p: 0 for p in PANES}        # redraw counters per pane
        self.timings: dict[str, float] = {}         # seconds of the last redraw per pane
        self.readouts: dict[str, str] = {}
        self.diff = None                            # mean |Δ| pbrviz vs VTK of the last flush
        self.picked = None
        self.images: dict[str, np.ndarray] = {}     # the OpenCL panes' rgb8 images
        self.lobe_mesh = None
        self._dirty: set = set(PANES)
        self._vtk_pending = True
        self._last_change = 0.0
        self._timer_running = False
        self._shown = False
        self._closed = False
        self.vtk_lag = 0.15                         # seconds the VTK pane waits for changes to settle
        self.callbacks = {k: self._make_callback(k) for k in KEYS}
        self._widgets: dict = {}
        self._choices: dict = {}
        self._radio: dict = {}
        self._checks: dict = {}
        from pbrviz.lobes import font_file

        self._font = font_file()
        self._texts: dict = {}
        self._needs_render = False
        self._diff_pending = False
        self._pick_dir = None

        W = 2 * self.pane + _PANEL_PX
        H = 2 * self.pane
        self.plotter = p = pv.Plotter(off_screen=off_screen, shape=(2, 3),
                                      groups=[(np.s_[:], 2)],
                                      col_weights=[self.pane, self.pane, _PANEL_PX],
                                      window_size=(W, H), border=False, lighting="light kit",
                                      title="pbrviz explorer")
        p.disable_anti_aliasing()  # MSAA would change the VTK pane's interior pixels
        p.set_background(_BG)
        self._build_sphere_scene()
        self._build_lobe_pane()
        self._build_image_pane("pbr", 0, 1)
        self._build_image_pane("phong", 1, 0)
        self._build_vtk_pane()
        self._build_controls()
        self.update()
        self.flush_vtk(render=False)

    # ------------------------------------------------------------------ building
    def _build_sphere_scene(self):
        from pbrviz.scene.types import Camera, Scene, Sphere

        self.camera = Camera(position=(0.0, 0.0, _CAMERA_DISTANCE), focal_point=(0.0, 0.0, 0.0),
                             view_up=(0.0, 1.0, 0.0), view_angle=30.0)
        base = Scene(camera=self.camera, width=self.pane, height=self.pane,
                     objects=[Sphere(center=(0.0, 0.0, 0.0), radius=1.0, material="sphere")],
                     materials={"sphere": self.state.material_obj()}, ambient=(0.0, 0.0, 0.0),
                     background=_SPHERE_BG)
        self.gbuffer = _sphere_gbuffer(base, self.pane, self.pane)
        m = np.asarray(self.gbuffer.mask, bool)
        # interior: away from the silhouette, where tessellation and MSAA-free edges agree
        inner = m.copy()
        inner[1:, :] &= m[:-1, :]
        inner[:-1, :] &= m[1:, :]
        inner[:, 1:] &= m[:, :-1]
        inner[:, :-1] &= m[:, 1:]
        inner[:28] = False   # the pane's title and readout lines: text, not shading
        inner[-28:] = False
        self.diff_mask = inner

    def _scene(self, material, intensity=_LIGHT_INTENSITY):
        from pbrviz.scene.types import DirectionalLight, Scene, Sphere

        return Scene(camera=self.camera, width=self.pane, height=self.pane,
                     lights=[DirectionalLight(direction=tuple(-self.state.wi()),
                                              intensity=intensity)],
                     objects=[Sphere(center=(0.0, 0.0, 0.0), radius=1.0, material="sphere")],
                     materials={"sphere": material}, ambient=(0.0, 0.0, 0.0),
                     background=_SPHERE_BG)

    def _build_lobe_pane(self):
        from pbrviz.lobes import add_context

        p = self.plotter
        p.subplot(0, 0)
        self.lobe_renderer = p.renderer
        p.set_background(_BG)
        self.context = add_context(p, self.state.wi(), labels=True, font_size=11)
        p.camera_position = [(1.0, -4.05, 2.35), (0.0, 0.0, 0.3), (0.0, 0.0, 1.0)]
        p.camera.view_angle = 30.0
        self.lobe_actor = None
        if "EGL" not in p.render_window.GetClassName() and "OSMesa" not in p.render_window.GetClassName():
            p.renderer.enable_anti_aliasing("fxaa")  # a real window; EGL would fall back to slow SSAA
        self._text("lobe_title", "", (0, 0), "upper_left", 13)
        self._text("lobe_info", "", (0, 0), "lower_left", 11)

    def _build_image_pane(self, name, row, col):
        """A pane showing an image pixel for pixel: a textured quad, parallel camera, nearest texels."""
        import pyvista as pv

        p = self.plotter
        p.subplot(row, col)
        p.set_background(_SPHERE_BG)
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
        setattr(self, f"{name}_image", img)
        setattr(self, f"{name}_texture", tex)
        setattr(self, f"{name}_actor", actor)
        self._text(f"{name}_title", "", (row, col), "upper_left", 12)
        self._text(f"{name}_info", "", (row, col), "lower_left", 10)

    def _build_vtk_pane(self):
        import pyvista as pv

        p = self.plotter
        p.subplot(1, 1)
        self.vtk_renderer = p.renderer
        p.set_background(_SPHERE_BG)
        p.renderer.remove_all_lights()
        self.vtk_light = pv.Light(position=tuple(10.0 * self.state.wi()), focal_point=(0, 0, 0),
                                  color="white", intensity=_LIGHT_INTENSITY, light_type="scene light")
        self.vtk_light.positional = False
        p.renderer.add_light(self.vtk_light)
        # pyvista.Sphere: theta_resolution is the azimuth, phi_resolution the polar angle
        sphere = pv.Sphere(radius=1.0, center=(0, 0, 0), theta_resolution=256, phi_resolution=128)
        mat = self.state.material_obj()
        self.vtk_actor = p.add_mesh(sphere, color=mat.base_color, pbr=True, metallic=mat.metallic,
                                    roughness=mat.roughness, smooth_shading=True, pickable=False,
                                    name="vtk-sphere")
        self.vtk_actor.GetProperty().SetBaseIOR(mat.ior)
        cam = p.camera
        cam.position = self.camera.position
        cam.focal_point = self.camera.focal_point
        cam.up = self.camera.view_up
        cam.view_angle = self.camera.view_angle
        p.renderer.ResetCameraClippingRange()
        p.renderer.SetInteractive(False)  # keep VTK's camera on pbrviz's for the comparison
        self._text("vtk_title", "VTK PBR (pyvista pbr=True)", (1, 1), "upper_left", 12)
        self._text("vtk_info", "", (1, 1), "lower_left", 10)

    _CORNERS = {"lower_left": 0, "lower_right": 1, "upper_left": 2, "upper_right": 3}

    def _text(self, name, text, where, position, size, color=_TEXT):
        """A corner readout of a pane (a vtkCornerAnnotation), updated by :meth:`_set_text`."""
        p = self.plotter
        p.subplot(*where)
        actor = p.add_text(text or " ", position=position, font_size=size, color=color, name=name,
                           render=False, font_file=self._font)
        self.readouts[name] = text
        self._texts[name] = (actor, self._CORNERS[position])
        actor.GetTextProperty().SetLineSpacing(1.3)
        return actor

    def _set_text(self, name, text):
        self.readouts[name] = text
        actor, corner = self._texts[name]
        actor.SetText(corner, text or " ")
        self._needs_render = True

    # ------------------------------------------------------------------ controls
    def _build_controls(self):
        """The control column: sliders, term radio buttons, checkboxes (positions in its pixels)."""
        p = self.plotter
        p.subplot(0, 2)
        bg = (0.12, 0.13, 0.15)
        p.set_background(bg)
        Wwin, Hwin = p.window_size
        f = Hwin / 1024.0
        self._panel = (Wwin, Hwin)
        s = self.state
        font = dict(render=False, font_file=self._font)
        p.add_text("pbrviz explorer", position=(18, Hwin - 46 * f), font_size=16, color=_TEXT,
                   **font)
        p.add_text("BRDF lobes · OpenCL vs VTK", position=(18, Hwin - 70 * f), font_size=9,
                   color=_DIM, **font)
        y = Hwin - 128 * f
        step = 70 * f
        self._choice_slider("model", "BRDF model", list(_models()), s.model, y); y -= step
        self._choice_slider("material", "material", list(_materials()), s.material, y); y -= step
        self._slider("roughness", "roughness r (α = r²)", (0.0, 1.0), s.roughness, "%.2f", y)
        y -= step
        self._slider("metallic", "metallic", (0.0, 1.0), s.effective_metallic(), "%.2f", y)
        y -= step
        self._slider("theta", "light θ (deg)", (0.0, 90.0), s.theta, "%.0f", y); y -= step
        self._slider("phi", "light φ (deg)", (0.0, 360.0), s.phi, "%.0f", y); y -= 62 * f
        p.add_text("lobe term", position=(18, y), font_size=11, color=_DIM, **font)
        y -= 40 * f
        for i, t in enumerate(_terms()):
            bx = 22 + (i % 3) * 104
            by = y - (i // 3) * 40 * f
            w = p.add_radio_button_widget(self._radio_callback(t), "term", value=(t == s.term),
                                          position=(bx, by), size=24, border_size=4,
                                          color_on="#ffb000", color_off="#4a515a",
                                          background_color=bg)
            self._radio[t] = w
            p.add_text(t, position=(bx + 32, by + 2), font_size=11, color=_TEXT, **font)
        y -= 2 * 40 * f + 14 * f
        for key, label in (("log_scale", "log scale: log10(1 + x)"), ("cosine", "× cos θ")):
            w = p.add_checkbox_button_widget(self._check_callback(key), value=bool(getattr(s, key)),
                                             position=(22, y), size=24, border_size=3,
                                             color_on="#ffb000", color_off="#4a515a",
                                             background_color=bg)
            self._checks[key] = w
            p.add_text(label, position=(54, y + 2), font_size=10, color=_TEXT, **font)
            y -= 38 * f
        p.add_text("Drag the lobe to rotate it.\nP over the lobe: its value there.\n"
                   "The VTK pane catches up\nwhen the controls pause.", position=(18, 14),
                   font_size=8, color=_DIM, **font)

    def _place(self, widget, y_px, height=0.02):
        Wwin, Hwin = self._panel
        rep = widget.GetRepresentation()
        # vtkSliderRepresentation2D: normalized display coordinates counted from the
        # origin of the widget's renderer (the control column), in units of the window
        rep.GetPoint1Coordinate().SetCoordinateSystemToNormalizedDisplay()
        rep.GetPoint1Coordinate().SetValue(30 / Wwin, y_px / Hwin)
        rep.GetPoint2Coordinate().SetCoordinateSystemToNormalizedDisplay()
        rep.GetPoint2Coordinate().SetValue((_PANEL_PX - 30) / Wwin, y_px / Hwin)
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
        s = self.state
        if key in self._widgets:
            w, label, fmt = self._widgets[key]
            rep = w.GetRepresentation()
            if key in self._choices:
                name = getattr(s, key)
                rep.SetValue(self._choices[key].index(name))
                label.SetInput(fmt(name))
            else:
                v = s.effective_metallic() if key == "metallic" else float(getattr(s, key))
                if abs(rep.GetValue() - v) > 1e-9:
                    rep.SetValue(v)
                label.SetInput(fmt(v))
        elif key == "term" and self._radio:
            for t, w in self._radio.items():
                w.GetRepresentation().SetState(int(t == s.term))
        elif key in ("log_scale", "cosine") and key in self._checks:
            self._checks[key].GetRepresentation().SetState(int(bool(getattr(s, key))))

    # ------------------------------------------------------------------ changes
    def _make_callback(self, key):
        def callback(value):
            return self._on_control(key, value)

        callback.__name__ = f"on_{key}"
        return callback

    def _on_control(self, key, value):
        """The one path of every control: validate, store, mark panes, redraw the fast ones."""
        v = parse_value(key, value)
        s = self.state
        old = getattr(s, key)
        if key == "material":
            if v == old:
                return False
            s.material = v
            s.base_color = None          # the preset's colour and metallic
            s.metallic = None
            self._sync_widget("metallic")
        else:
            if key == "metallic" and v == s.effective_metallic() and s.metallic is None:
                return False
            if v == old:
                return False
            setattr(s, key, v)
        self._sync_widget(key)
        self._dirty |= AFFECTS[key]
        self._last_change = time.perf_counter()
        if not self._timer_running:       # driven from code: redraw now
            self.update()
        return True

    def set(self, key: str, value) -> bool:
        """Change one setting through its control's callback; True when something changed."""
        return self.callbacks[_canonical_key(key)](value)

    def set_many(self, settings: dict):
        for k, v in settings.items():
            self.set(k, v)

    # ------------------------------------------------------------------ redraws
    def update(self, *, render: bool = True):
        """Redraw the dirty fast panes (lobe, pbrviz PBR, Phong); the VTK pane only gets marked."""
        dirty = self._dirty
        if "lobe" in dirty:
            self._redraw_lobe()
        if "pbr" in dirty:
            self._redraw_image("pbr")
            self._diff_pending = True
        if "phong" in dirty:
            self._redraw_image("phong")
        if "vtk" in dirty:
            self._vtk_pending = True
            self._set_text("vtk_info", "updating…")
        self._dirty = set()
        if render:
            self._render()

    def _render(self):
        if self._shown and not self._closed:
            t0 = time.perf_counter()
            self.plotter.render()
            self._needs_render = False
            self.timings["render"] = time.perf_counter() - t0

    def _redraw_lobe(self):
        from pbrviz.lobes import add_lobe, incident_arrow, lobe, mirror_arrow

        s = self.state
        t0 = time.perf_counter()
        wi = s.wi()
        mesh = lobe(s.model, s.material_obj(), s.term, wi, resolution=self.lobe_resolution,
                    scale="log" if s.log_scale else "linear", cosine=s.cosine, backend=self.backend)
        t1 = time.perf_counter()
        top = float(mesh.field_data["max_value"][0])
        p = self.plotter
        p.subplot(0, 0)
        mesh = mesh.compute_normals(cell_normals=False, split_vertices=False,
                                    consistent_normals=False, auto_orient_normals=False)
        if self.lobe_actor is None:
            self.lobe_mesh = mesh
            self.lobe_actor = add_lobe(p, mesh, scalar_bar=True, pickable=True)
            self.lobe_actor.mapper.scalar_range = (0.0, top if top > 0 else 1.0)
        else:
            self.lobe_mesh.copy_from(mesh)
            self.lobe_actor.mapper.scalar_range = (0.0, top if top > 0 else 1.0)
            sb = p.scalar_bars
            for k in list(sb.keys()):
                sb[k].SetTitle(f"{s.term}\n")
        fit = 1.0 / top if top > 0 else 1.0
        self.lobe_actor.scale = (fit, fit, fit)
        self.context["incident"].mapper.dataset.copy_from(incident_arrow(wi, length=1.25))
        self.context["mirror"].mapper.dataset.copy_from(mirror_arrow(wi, length=1.25))
        self.frames["lobe"] += 1
        self.timings["lobe"] = time.perf_counter() - t0
        self.timings["lobe_eval"] = t1 - t0
        mat = s.material_obj()
        cos = " × cos" if s.cosine else ""
        lg = "log10(1 + x), " if s.log_scale else ""
        self._set_text("lobe_title", f"{s.term}{cos} · {s.model} · {s.material}  "
                                     f"θi={s.theta:.0f}° φi={s.phi:.0f}°\n"
                                     f"r={mat.roughness:.2f} m={mat.metallic:.2f}   "
                                     f"({lg}max {top:.4g}, scaled to fit)")
        if self._pick_dir is not None:
            self.pick_direction(self._pick_dir)
        else:
            self._update_pick_text()

    def _redraw_image(self, name):
        from pbrviz import model as get_model
        from pbrviz.render.shading import shade

        s = self.state
        t0 = time.perf_counter()
        if name == "pbr":
            m, mat, inten = get_model(s.model), s.material_obj(), _LIGHT_INTENSITY
        else:
            m, mat, inten = get_model("phong"), s.phong_material(), _PHONG_INTENSITY
        _, rgb8 = shade(self.gbuffer, self._scene(mat, inten), m, backend=self.backend)
        t1 = time.perf_counter()
        self.images[name] = rgb8
        img = getattr(self, f"{name}_image")
        img.point_data["rgb"] = np.ascontiguousarray(rgb8[::-1].reshape(-1, 3))  # VTK rows: bottom first
        img.Modified()
        self.frames[name] += 1
        self.timings[name] = time.perf_counter() - t0
        self.timings[f"{name}_shade"] = t1 - t0
        if name == "pbr":
            self._set_text("pbr_title", f"pbrviz OpenCL · {m.name}")
            self._set_text("pbr_info", f"shading {1e3 * (t1 - t0):.0f} ms, {self.pane}×{self.pane}")
        else:
            self._set_text("phong_title", "Phong (OpenCL) · the seed's model")
            self._set_text("phong_info", f"shininess n = 2/α² − 2 = {mat.shininess:.4g}")

    def flush_vtk(self, *, render: bool = True, force: bool = False):
        """Let the VTK pane catch up: apply pending changes; with ``render``, render the
        frame and read the pbrviz-vs-VTK difference off it (shown from the next frame)."""
        changed = self._vtk_pending or force
        t0 = time.perf_counter()
        if changed:
            s = self.state
            mat = s.material_obj()
            prop = self.vtk_actor.prop
            prop.color = mat.base_color
            prop.metallic = mat.metallic
            prop.roughness = mat.roughness
            self.vtk_actor.GetProperty().SetBaseIOR(mat.ior)
            self.vtk_light.position = tuple(10.0 * s.wi())
            self.vtk_light.focal_point = (0.0, 0.0, 0.0)
            self._vtk_pending = False
            self.frames["vtk"] += 1
        if render and self._shown and not self._closed and (changed or self._diff_pending):
            self.plotter.render()
            self._update_diff()
        self.timings["vtk"] = time.perf_counter() - t0
        return changed

    def _update_diff(self):
        """Read the rendered VTK pane and compare it with the pbrviz pane (same pixels)."""
        self.diff = self._measure_diff()
        self._diff_pending = False
        self._set_text("vtk_info", f"vs pbrviz [{self.state.model}]: mean abs. difference "
                                   f"{self.diff:.2f} / 255 (sphere interior)")

    def vtk_pane_image(self) -> np.ndarray:
        """The VTK pane's pixels as displayed, (H, W, 3) uint8, row 0 at the top."""
        from vtkmodules.util.numpy_support import vtk_to_numpy
        from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter

        f = vtkWindowToImageFilter()
        f.SetInput(self.plotter.render_window)
        f.SetInputBufferTypeToRGB()
        f.ReadFrontBufferOff()
        f.ShouldRerenderOff()
        f.SetViewport(self.vtk_renderer.GetViewport())
        f.Update()
        out = f.GetOutput()
        w, h, _ = out.GetDimensions()
        return vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, -1)[::-1, :, :3]

    def _measure_diff(self) -> float:
        a = self.images.get("pbr")
        b = self.vtk_pane_image()
        if a is None:
            return float("nan")
        if b.shape[:2] != a.shape[:2]:  # the window was resized: compare nearest pixels
            yi = (np.arange(a.shape[0]) * b.shape[0] // a.shape[0])
            xi = (np.arange(a.shape[1]) * b.shape[1] // a.shape[1])
            b = b[yi][:, xi]
        m = self.diff_mask
        d = np.abs(a.astype(np.int16) - b.astype(np.int16))[m]
        return float(d.mean()) if d.size else 0.0

    def tick(self, *_):
        """The timer's work: redraw what changed, then let the VTK pane catch up."""
        if self._closed:
            return
        if self._dirty:
            self.update()
        settled = time.perf_counter() - self._last_change >= self.vtk_lag
        if settled and (self._vtk_pending or self._diff_pending):
            self.flush_vtk()
        if self._needs_render:
            self._render()

    def render(self):
        """Bring every pane up to date and render one complete frame (VTK pane and readouts)."""
        self._ensure_shown()
        self.update(render=False)
        self.flush_vtk(render=False, force=True)
        self.plotter.render()
        self._update_diff()
        self.plotter.render()
        self._needs_render = False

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
        v = float(lobe_values(s.model, s.material_obj(), s.term, s.wi(), d[None, :],
                              cosine=s.cosine, scale="log" if s.log_scale else "linear")[0])
        theta = math.degrees(math.acos(min(max(d[2], -1.0), 1.0)))
        phi = math.degrees(math.atan2(d[1], d[0])) % 360.0
        self.picked = (theta, phi, v)
        self._pick_dir = d
        self._update_pick_text()
        return v

    def _update_pick_text(self):
        s = self.state
        if self.picked is None:
            self._set_text("lobe_info", "P over the lobe: value along that direction")
            return
        theta, phi, v = self.picked
        self._set_text("lobe_info", f"picked θ={theta:.1f}° φ={phi:.1f}°: {s.term} = {v:.5g}")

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

            path = Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f".{path.name}.partial.png")
            try:
                Image.fromarray(np.asarray(img)).save(tmp, format="PNG")
                tmp.replace(path)
            finally:
                tmp.unlink(missing_ok=True)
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
        self.plotter.close()


# --------------------------------------------------------------------------- entry points

def screenshot(path, settings: dict | None = None, *, pane_size: int = 512) -> np.ndarray:
    """Build the explorer offscreen with ``settings``, render one frame, write ``path``."""
    state = ExplorerState()
    app = Explorer(state, pane_size=pane_size, off_screen=True)
    try:
        app.set_many(settings or {})
        # one frame for print: supersample the lobe pane only (the sphere panes stay
        # pixel-exact, so the pbrviz-vs-VTK readout is unchanged)
        app.lobe_renderer.enable_anti_aliasing("ssaa")
        return app.screenshot(path)
    finally:
        app.close()


def measure_latency(size: int = 512, n: int = 20) -> dict:
    """Median time from a control change to redrawn panes, at ``size`` × ``size`` panes.

    Each of ``n`` roughness changes is timed twice: to the lobe and both OpenCL
    panes redrawn and the frame rendered (``fast_ms``: what a user sees at
    once), and then to the VTK pane caught up, rendered and compared
    (``vtk_ms``). The parts: ``lobe_ms`` (term on the grid + mesh),
    ``lobe_eval_ms`` (the kernel alone), ``pbr_ms`` / ``phong_ms`` (OpenCL
    shading into the pane) and ``render_ms`` (one window render).
    """
    app = Explorer(ExplorerState(), pane_size=size, off_screen=True)
    try:
        app.render()
        for v in (0.2, 0.4):  # warm-up: kernel builds, first renders
            app.set("roughness", v)
            app.flush_vtk()
        rec = {k: [] for k in ("fast_ms", "vtk_ms", "lobe_ms", "lobe_eval_ms", "pbr_ms", "phong_ms",
                               "render_ms")}
        for i in range(int(n)):
            v = 0.15 + 0.7 * (i % 10) / 9.0 + 1e-3 * i
            t0 = time.perf_counter()
            app.set("roughness", v)
            t1 = time.perf_counter()
            app.flush_vtk()
            t2 = time.perf_counter()
            rec["fast_ms"].append(1e3 * (t1 - t0))
            rec["vtk_ms"].append(1e3 * (t2 - t1))
            for k in ("lobe", "lobe_eval", "pbr", "phong", "render"):
                rec[f"{k}_ms"].append(1e3 * app.timings.get(k, float("nan")))
        out = {k: statistics.median(v) for k, v in rec.items()}
        out.update(size=size, n=int(n), window=tuple(app.plotter.window_size),
                   lobe_points=int(app.lobe_mesh.n_points), diff_levels=app.diff)
        return out
    finally:
        app.close()
