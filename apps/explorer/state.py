"""The explorer's state and controller: its settings, their validation, and what each change redraws.

This is the one layer the desktop window (:mod:`.desktop`) and the web page
(:mod:`.web`) share. It knows no widgets and imports no GUI toolkit:

* :data:`SETTINGS` (built by :func:`settings`) lists every control — its kind
  (choice, number, flag, colour), allowed values, and the panes a change of it
  redraws. Values are checked by the library's own checkers
  (:mod:`pbrviz.validate`, the ones scene files go through), so ``--set``,
  a slider, a notebook call and a web-socket message get the same refusal.
* :class:`ExplorerState` holds the values and turns them into the library's
  objects: one :class:`pbrviz.scene.Scene` (sphere, camera, one directional
  light) that every sphere pane renders, its material, the model.
* :class:`Controller` applies changes (:meth:`Controller.set`), tracks which
  panes are out of date, and recomputes them through :mod:`.panes`. The VTK
  pane is slow (~0.1 s): it is never redrawn on the fast path, only by
  :meth:`Controller.catch_up` when the controls pause.

Model options (the fields of :class:`pbrviz.BRDFModel` listed in
:data:`MODEL_OPTIONS` that exist in the installed library, e.g. the
multiple-scattering choice) become choice settings by themselves: their
allowed values come from the library's own table of model choices.

Length: one layer on purpose — the settings table, their parsing, the state and
the controller are read together when a control is added; most of the lines are
docstrings.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Setting", "settings", "ExplorerState", "Controller", "parse_value", "parse_setting",
           "parse_settings", "canonical_key", "PANES", "FAST_PANES", "MODEL_OPTIONS",
           "LIGHT_INTENSITY", "CAMERA", "ENVIRONMENTS", "LAYER_SETTINGS"]

#: The four panes: the lobe, pbrviz's OpenCL sphere, the seed's Phong, VTK's PBR sphere.
PANES = ("lobe", "pbr", "phong", "vtk")
#: The panes a control change redraws at once; ``vtk`` catches up when the controls pause.
FAST_PANES = ("lobe", "pbr", "phong")

#: The layer controls (key, label, range, what): Material fields of the same name, but
#: ``sheen`` is the grey level of ``sheen_color``. The lobe pane draws them.
LAYER_SETTINGS = (
    ("anisotropy", "anisotropy a", -1.0, 1.0, " (glTF's and VTK's conventions: [0, 1])"),
    ("anisotropy_rotation", "anisotropy rotation (turns)", 0.0, 1.0, ""),
    ("clearcoat", "clear coat", 0.0, 1.0, ""),
    ("clearcoat_roughness", "coat roughness", 0.0, 1.0, ""),
    ("sheen", "sheen (grey)", 0.0, 1.0, ""),
    ("sheen_roughness", "sheen roughness", 0.0, 1.0, ""),
)

#: BRDFModel fields offered as controls when the installed library has them.
MODEL_OPTIONS = ("multiscatter",)

#: The directional light of the sphere panes: intensity pi, so that a white Lambertian
#: surface facing it shows radiance 1 (f_r = 1/pi). Every pane — pbrviz, Phong and VTK —
#: renders this one light (the seed's Phong has no 1/pi, so it shows pi times the
#: diffuse of the PBR models, as ``pbrviz compare phong-vs-pbr`` does).
LIGHT_INTENSITY = math.pi
#: The sphere panes' camera: looking down -z at the unit sphere, x right, y up.
CAMERA = dict(position=(0.0, 0.0, 4.5), focal_point=(0.0, 0.0, 0.0), view_up=(0.0, 1.0, 0.0),
              view_angle=30.0)
SPHERE_BACKGROUND = (0.16, 0.17, 0.20)
#: The environment choices of the sphere panes: none, or a built-in map
#: (:class:`pbrviz.ibl.Environment`) lighting the pbrviz pane (split sum) and the VTK
#: pane (VTK's own IBL, ``set_environment_texture``) besides the directional light.
ENVIRONMENTS = ("none", "uniform", "studio", "sky")
#: Rows of the environment map (twice as many columns): VTK's prefilter cube has faces
#: of this size, and 64 keeps the VTK pane's IBL set-up well under a second.
ENVIRONMENT_ROWS = 64

_FILE_SCENES: dict = {}   # scene_file -> the loaded scene (a file is read once per process)
_ALIASES = {"log": "log_scale", "cos": "cosine", "color": "base_color", "colour": "base_color",
            "base_colour": "base_color", "theta_i": "theta", "phi_i": "phi"}
_ALL = frozenset(PANES)


@dataclass(frozen=True)
class Setting:
    """One control: what it accepts and which panes a change of it redraws.

    ``kind`` is ``"choice"`` (``choices``), ``"number"`` (``lo``..``hi``,
    ``step`` for sliders), ``"flag"`` or ``"color"`` (r,g,b or None for the
    preset's own). ``describe`` is the allowed values in words, for messages.
    """

    key: str
    label: str
    kind: str
    describe: str
    affects: frozenset
    choices: tuple = ()
    lo: float = 0.0
    hi: float = 1.0
    step: float = 0.01
    model_option: bool = False

    def parser(self):
        """The library checker (:mod:`pbrviz.validate`) for this setting."""
        from pbrviz import validate

        if self.kind == "choice":
            return validate.choice(self.choices)
        if self.kind == "number":
            return validate.number(lo=self.lo, hi=self.hi)
        if self.kind == "flag":
            return validate.boolean
        if self.kind == "color":
            return validate.rgb(hi=1.0, scalar_ok=True)
        raise ValueError(f"setting {self.key}: unknown kind {self.kind!r}")


def _model_option_choices() -> dict[str, tuple]:
    from pbrviz import models

    table = getattr(models, "_CHOICES", {})
    fields = {f.name for f in dataclasses.fields(models.BRDFModel)}
    return {k: tuple(table[k]) for k in MODEL_OPTIONS if k in table and k in fields}


_SETTINGS: dict[str, Setting] | None = None


def settings(extra_model_options=()) -> dict[str, Setting]:
    """Every setting, in the order the controls show them (built once, on first use).

    ``extra_model_options`` adds BRDFModel choice fields (by name) for this call
    only — how a test checks that a model option becomes a control by itself.
    """
    global _SETTINGS
    if _SETTINGS is not None and not extra_model_options:
        return _SETTINGS
    from pbrviz import MODELS, models
    from pbrviz.lobes import TERMS
    from pbrviz.scene.presets import MATERIAL_PRESETS

    lobe = frozenset({"lobe"})
    spheres = frozenset({"lobe", "pbr", "phong", "vtk"})
    out = {
        "model": Setting("model", "BRDF model", "choice", "a BRDF model preset",
                         frozenset({"lobe", "pbr"}), choices=tuple(MODELS)),
        "material": Setting("material", "material", "choice", "a material preset", spheres,
                            choices=tuple(MATERIAL_PRESETS)),
        "base_color": Setting("base_color", "base colour", "color",
                              "r,g,b in [0, 1] or #rrggbb (overrides the preset's colour)", spheres),
        "roughness": Setting("roughness", "roughness r (α = r²)", "number", "a number in [0, 1]",
                             spheres, lo=0.0, hi=1.0, step=0.01),
        "metallic": Setting("metallic", "metallic", "number", "a number in [0, 1]",
                            frozenset({"lobe", "pbr", "vtk"}), lo=0.0, hi=1.0, step=0.01),
        "theta": Setting("theta", "light θ (deg)", "number",
                         "incident polar angle in degrees, [0, 90]", spheres, lo=0.0, hi=90.0,
                         step=1.0),
        "phi": Setting("phi", "light φ (deg)", "number", "incident azimuth in degrees, [0, 360]",
                       spheres, lo=0.0, hi=360.0, step=1.0),
        "term": Setting("term", "lobe term", "choice", "the lobe term", lobe, choices=tuple(TERMS)),
        "log_scale": Setting("log_scale", "log scale: log10(1 + x)", "flag",
                             "true/false: plot log10(1 + x)", lobe),
        "cosine": Setting("cosine", "× cos θ", "flag", "true/false: multiply by the cosine", lobe),
        "environment": Setting("environment", "environment", "choice",
                               "none or a built-in environment map", frozenset({"pbr", "vtk"}),
                               choices=ENVIRONMENTS),
    }
    # the layers (pbrviz.Material's fields): the lobe pane shows them; the sphere panes
    # render the base material (their environment light has no layered form)
    for key, label, lo, hi, what in LAYER_SETTINGS:
        out[key] = Setting(key, label, "number", f"a number in [{lo:g}, {hi:g}]{what}", lobe,
                           lo=lo, hi=hi, step=0.01)
    opts = dict(_model_option_choices())
    table = getattr(models, "_CHOICES", {})
    for k in extra_model_options:
        opts[k] = tuple(table[k])
    for k, choices in opts.items():
        out[k] = Setting(k, k.replace("_", " "), "choice", f"a {k} choice of the model",
                         frozenset({"lobe", "pbr"}), choices=choices, model_option=True)
    if not extra_model_options:
        _SETTINGS = out
    return out


def canonical_key(key, table=None) -> str:
    """The setting's own name for ``key`` (aliases such as ``log``, ``colour``); ValueError if none."""
    table = table or settings()
    k = str(key).strip()
    k = _ALIASES.get(k, k)
    if k not in table:
        raise ValueError(f"unknown setting {key!r}; the settings are: {', '.join(table)}")
    return k


_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


def _from_text(s: Setting, value):
    """Text (from ``--set`` or a web form) to the Python value the validator checks.

    Only the spelling changes (``"0.3"`` -> 0.3, ``"on"`` -> True, ``"#ff8000"`` ->
    (1, 0.5, 0)); anything that does not read as the kind is passed on as it
    is, for the validator to refuse with its own message.
    """
    if not isinstance(value, str):
        if s.kind == "flag" and isinstance(value, (int, np.integer)) and not isinstance(value, bool) \
                and int(value) in (0, 1):
            return bool(value)
        if s.kind == "color" and value is not None and not np.isscalar(value):
            return list(value)
        if isinstance(value, np.generic):
            return value.item()
        return value
    t = value.strip()
    if s.kind == "number":
        try:
            return float(t)
        except ValueError:
            return t
    if s.kind == "flag":
        return True if t.lower() in _TRUE else False if t.lower() in _FALSE else t
    if s.kind == "color":
        if t.startswith("#") and len(t) == 7:
            try:
                return [int(t[i:i + 2], 16) / 255.0 for i in (1, 3, 5)]
            except ValueError:
                return t
        parts = [p for p in t.replace(" ", ",").split(",") if p]
        try:
            nums = [float(p) for p in parts]
        except ValueError:
            return t
        return nums[0] if len(nums) == 1 else nums
    return t


def parse_value(key, value, table=None):
    """A setting's value from text or a Python value, checked by the library's validators.

    Raises ValueError (a :class:`pbrviz.scene.SceneError`) naming the setting,
    what is wrong and what is allowed.

    Examples
    --------
    >>> parse_value("roughness", "0.25")
    0.25
    >>> parse_value("roughness", "1.5")
    Traceback (most recent call last):
    ...
    pbrviz.scene.errors.SceneError: setting roughness: must be a finite number in [0, 1], got 1.5 (roughness is a number in [0, 1])
    """
    from pbrviz.scene.errors import SceneError
    from pbrviz.validate import Invalid, check

    table = table or settings()
    k = canonical_key(key, table)
    s = table[k]
    v = _from_text(s, value)
    if s.kind == "color" and (v is None or (isinstance(v, str) and v.lower() in ("none", "preset"))):
        return None
    try:
        out = check(v, s.parser(), key=k)
    except Invalid as e:
        raise SceneError(f"{e.detail} ({k} is {s.describe})", source=f"setting {k}") from None
    return out


def parse_setting(text, table=None) -> tuple[str, object]:
    """``"key=value"`` -> (key, value) with the value validated.

    Examples
    --------
    >>> parse_setting("roughness=0.3")
    ('roughness', 0.3)
    >>> parse_setting("rough=0.3")
    Traceback (most recent call last):
    ...
    ValueError: unknown setting 'rough'; the settings are: model, material, base_color, roughness, metallic, theta, phi, term, log_scale, cosine, environment, anisotropy, anisotropy_rotation, clearcoat, clearcoat_roughness, sheen, sheen_roughness, multiscatter
    """
    table = table or settings()
    if "=" not in str(text):
        raise ValueError(f"--set wants key=value, got {text!r}; the settings are: {', '.join(table)}")
    key, value = str(text).split("=", 1)
    k = canonical_key(key, table)
    return k, parse_value(k, value, table)


def parse_settings(items, table=None) -> dict:
    """Several ``key=value`` strings -> an ordered dict (later ones win)."""
    out: dict = {}
    for it in items or ():
        k, v = parse_setting(it, table)
        out.pop(k, None)
        out[k] = v
    return out


@dataclass
class ExplorerState:
    """What the explorer shows: model (and its options), material, light and lobe options.

    ``base_color`` / ``metallic`` of None mean the material preset's own;
    ``theta`` and ``phi`` are the incident direction in degrees (z up);
    ``options`` holds the model options (:data:`MODEL_OPTIONS`) that were set;
    ``environment`` is one of :data:`ENVIRONMENTS`; ``scene_file`` (a built-in scene name
    or a scene file, ``pbrviz explore --scene``), when given, is what the image panes
    render instead of the sphere (:meth:`scene`).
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
    environment: str = "none"
    options: dict = field(default_factory=dict)
    scene_file: str | None = None
    anisotropy: float = 0.0
    anisotropy_rotation: float = 0.0
    clearcoat: float = 0.0
    clearcoat_roughness: float = 0.1
    sheen: float = 0.0
    sheen_roughness: float = 0.5

    def get(self, key):
        """A setting's current value (the preset's own for an unset metallic)."""
        if key == "metallic":
            return self.effective_metallic()
        if key in self.options or not hasattr(self, key):
            return self.options.get(key, getattr(self.brdf_model(with_options=False), key, None))
        return getattr(self, key)

    def preset(self):
        from pbrviz.scene.presets import MATERIAL_PRESETS

        return MATERIAL_PRESETS[self.material]

    def effective_metallic(self) -> float:
        return float(self.preset().metallic if self.metallic is None else self.metallic)

    def brdf_model(self, *, with_options: bool = True):
        """The BRDF model of the lobe and pbrviz panes: the preset with the options set.

        Options the model refuses (multiple scattering on a Phong model) are left out;
        :meth:`ignored_options` names them, and the pbrviz pane's caption says so.
        """
        from pbrviz import model

        m = model(self.model)
        if not with_options or not self.options:
            return m
        try:
            return m.replace(**self.options)
        except ValueError:
            ok = {}
            for k, v in self.options.items():
                try:
                    m.replace(**{**ok, k: v})
                    ok[k] = v
                except ValueError:
                    pass
            return m.replace(**ok) if ok else m

    def ignored_options(self) -> list[str]:
        """The options set that the current model refuses (shown, not applied)."""
        m = self.brdf_model()
        return [k for k, v in self.options.items() if getattr(m, k, None) != v]

    def wi(self) -> np.ndarray:
        from pbrviz.lobes import incident_direction

        return incident_direction(self.theta, self.phi)

    def scene(self):
        """The scene the image panes render: :meth:`file_scene` when :attr:`scene_file`
        is given, else :meth:`sphere_scene`."""
        return self.sphere_scene() if self.scene_file is None else self.file_scene()

    def file_scene(self):
        """:attr:`scene_file` loaded (once per process), with its own materials, lights,
        camera and environment, the model chosen (:attr:`model`), colours rounded to 8
        bits as the VTK pane gets them."""
        import dataclasses as dc

        from pbrviz.render.vtk_backend import quantize_colors

        base = _FILE_SCENES.get(self.scene_file)
        if base is None:
            from pbrviz.render.api import scene_argument

            base = _FILE_SCENES[self.scene_file] = scene_argument(self.scene_file, caller="explore")
        return quantize_colors(dc.replace(base, model=self.model))[0]

    def sphere_scene(self):
        """The scene every sphere pane renders: the unit sphere, :data:`CAMERA`, one
        directional light from :meth:`wi`, no ambient, colours rounded to 8 bits as
        the VTK pane gets them (the library's :func:`~pbrviz.render.vtk_backend.quantize_colors`).

        The material is the preset with the chosen colour, metallic and roughness;
        its Phong exponent follows the roughness (:func:`pbrviz.models.phong_shininess`),
        so the Phong models and the Phong pane follow the same slider. With an
        :attr:`environment` other than ``none`` the scene has that built-in map
        (:data:`ENVIRONMENT_ROWS` rows, not drawn as the background).
        """
        from pbrviz.models import phong_shininess, roughness_to_alpha
        from pbrviz.render.vtk_backend import quantize_colors
        from pbrviz.scene.types import Camera, DirectionalLight, Scene, Sphere

        pre = self.preset()
        changes = dict(metallic=self.effective_metallic(), roughness=float(self.roughness),
                       shininess=phong_shininess(roughness_to_alpha(float(self.roughness))))
        if self.base_color is not None:  # a custom colour: conductor optics follow it
            changes.update(base_color=tuple(self.base_color), eta=None, k=None)
        mat = pre.replace(**changes)
        scene = Scene(camera=Camera(**CAMERA), width=64, height=64,
                      lights=[DirectionalLight(direction=tuple(-self.wi()),
                                               intensity=LIGHT_INTENSITY)],
                      objects=[Sphere(center=(0.0, 0.0, 0.0), radius=1.0, material="sphere")],
                      materials={"sphere": mat}, ambient=(0.0, 0.0, 0.0),
                      background=SPHERE_BACKGROUND, model=self.model, name="explorer",
                      environment=self.environment_obj())
        return quantize_colors(scene)[0]

    def environment_obj(self):
        """The :class:`pbrviz.ibl.Environment` of :attr:`environment`, or None for ``none``."""
        if self.environment == "none":
            return None
        from pbrviz.ibl import Environment

        return Environment(map=self.environment, resolution=ENVIRONMENT_ROWS, background=False)

    def layer_fields(self) -> dict:
        """The Material layer fields of the controls (``sheen`` as a grey ``sheen_color``)."""
        return dict(anisotropy=float(self.anisotropy), anisotropy_rotation=float(self.anisotropy_rotation),
                    clearcoat=float(self.clearcoat), clearcoat_roughness=float(self.clearcoat_roughness),
                    sheen_color=(float(self.sheen),) * 3, sheen_roughness=float(self.sheen_roughness))

    def lobe_material(self, base):
        """``base`` with the layer controls, less the layers the model cannot compute
        (:meth:`ignored_layers` names them; the lobe pane's caption says so)."""
        from pbrviz.brdf.layer import ANISOTROPY_RANGE

        mat = base.replace(**self.layer_fields())
        m = self.brdf_model()
        drop = {"anisotropy": dict(anisotropy=0.0), "clearcoat": dict(clearcoat=0.0),
                "sheen": dict(sheen_color=(0.0, 0.0, 0.0))}
        for layer in mat.layers:
            ok = getattr(m, layer, "none") != "none"
            if ok and layer == "anisotropy":  # a = -0.5 is outside glTF's and VTK's [0, 1]
                lo, hi = ANISOTROPY_RANGE[m.anisotropy]
                ok = lo <= mat.anisotropy <= hi
            if not ok:
                mat = mat.replace(**drop[layer])
        return mat

    def ignored_layers(self, base) -> list[str]:
        """The layers set by the controls that the current model cannot show."""
        want = base.replace(**self.layer_fields()).layers
        have = self.lobe_material(base).layers
        return [k for k in want if k not in have]

    def material_obj(self):
        """The material of the controls (the sphere's, colour rounded to 8 bits)."""
        return self.sphere_scene().materials["sphere"]


class Controller:
    """The explorer's logic: settings in, out-of-date panes tracked, panes recomputed.

    Parameters
    ----------
    state : ExplorerState, optional
    pane_size : int, default 512
        Pixels per side of the sphere panes (the images are rendered at this size).
    backend : {"opencl", "numpy"}
        For the lobe and the sphere shading (numpy: the float64 reference, slow).
    lobe_resolution : (int, int), optional
        The lobe grid's uniform (theta, phi) intervals, refined near peaks.
        Default: sized for the pane, (pane / 8, pane / 4) clipped to [24, 72] x
        [48, 144] — (64, 128) at 512²: about one grid line per 8 pane pixels
        at the lobe's typical extent, finer than that is not seen.
    vtk_lag : float, default 0.15
        Seconds the VTK pane waits for the controls to pause.
    model_options : tuple of str
        BRDFModel choice fields offered as settings besides :data:`MODEL_OPTIONS`.

    Views register with :meth:`listen`; each is called as ``view(pane, result)``
    after a pane is recomputed (``result`` from :mod:`.panes`), and as
    ``view("state", key)`` after a setting changed.
    """

    def __init__(self, state: ExplorerState | None = None, *, pane_size: int = 512,
                 backend: str = "opencl", lobe_resolution=None, vtk_lag: float = 0.15,
                 model_options=()):
        from . import panes

        self.state = dataclasses.replace(state, options=dict(state.options)) if state is not None \
            else ExplorerState()
        self.pane = int(pane_size)
        if not 64 <= self.pane <= 4096:
            raise ValueError(f"pane_size must be in [64, 4096] pixels, got {pane_size}")
        self.backend = backend
        if lobe_resolution is None:
            nt = min(max(self.pane // 8, 24), 72)
            lobe_resolution = (nt, 2 * nt)
        self.lobe_resolution = tuple(lobe_resolution)
        self._scene = None                        # the state's scene, until the next change
        self.table = settings(tuple(model_options))
        self.frames = {p: 0 for p in PANES}      # recompute counters per pane
        self.timings: dict[str, float] = {}       # seconds of the last recompute of each part
        self.results: dict[str, object] = {}      # the last result of each pane
        self.dirty: set = set(PANES)
        self.vtk_lag = float(vtk_lag)             # seconds the VTK pane waits for changes to settle
        self.last_change = 0.0
        self.error: str | None = None             # the last refused change, for the views to show
        self._listeners: list = []
        self.cache = panes.PaneCache(self.pane, key=self.state.scene_file)
        self.probed: tuple | None = None          # the pbrviz pane's probed pixel (x, y), or None
        self.probe_message = ""                   # what the last probe found (one line)

    # ------------------------------------------------------------------ views
    def listen(self, fn):
        """Call ``fn(pane, result)`` after each recompute, ``fn("state", key)`` after a change."""
        self._listeners.append(fn)
        return fn

    def _emit(self, what, payload):
        for fn in list(self._listeners):
            fn(what, payload)

    # ------------------------------------------------------------------ changes
    def set(self, key, value) -> bool:
        """Validate and apply one setting; True when something changed (panes then marked dirty).

        A refused value raises ValueError (the same message as ``--set``) and
        changes nothing.
        """
        k = canonical_key(key, self.table)
        v = parse_value(k, value, self.table)
        s = self.state
        spec = self.table[k]
        if k == "material":
            if v == s.material:
                return False
            s.material, s.base_color, s.metallic = v, None, None   # the preset's own colour, metallic
            changed_keys = ("material", "metallic", "base_color")
        elif spec.model_option:
            if s.get(k) == v:
                return False
            s.options[k] = v
            changed_keys = (k,)
        else:
            if k == "metallic" and s.metallic is None and v == s.effective_metallic():
                return False
            if v == getattr(s, k):
                return False
            setattr(s, k, v)
            changed_keys = (k,)
        self.dirty |= spec.affects
        self._scene = None
        self.last_change = time.perf_counter()
        self.error = None
        for ck in changed_keys:
            self._emit("state", ck)
        return True

    def try_set(self, key, value) -> str | None:
        """:meth:`set` for views that show a refusal rather than raise: the message, or None."""
        try:
            self.set(key, value)
        except ValueError as e:
            self.error = str(e.args[0] if e.args else e)
            self._emit("error", self.error)
            return self.error
        return None

    def set_many(self, values: dict):
        for k, v in values.items():
            self.set(k, v)

    def resize(self, pane_size: int) -> bool:
        """Render the sphere panes at ``pane_size``² from now on (the web page's panes follow
        the space the page has); True when the size changed (every pane is then out of date).
        A probed pixel keeps its place on the sphere (scaled to the new size)."""
        from . import panes

        n = int(pane_size)
        if not 64 <= n <= 4096:
            raise ValueError(f"pane_size must be in [64, 4096] pixels, got {pane_size}")
        if n == self.pane:
            return False
        if self.probed is not None:
            self.probed = tuple(min(int(v * n / self.pane), n - 1) for v in self.probed)
        self.pane = n
        self.cache = panes.PaneCache(n, key=self.state.scene_file)
        self.dirty.update(PANES)
        self.last_change = time.perf_counter()
        return True

    # ------------------------------------------------------------------ the pixel probe
    def probe(self, x, y):
        """Probe pixel (``x``, ``y``) of the pbrviz pane (column, row; row 0 at the top):
        the lobe pane then shows that pixel's lobe (:func:`pbrviz.probe`), and follows
        it through later changes. A background pixel clears the probe (the lobe goes
        back to the light's); :attr:`probe_message` says what was found. Returns the
        :class:`pbrviz.render.probe.PixelProbe`; ValueError (one line) off the pane.
        """
        import pbrviz

        if "pbr" not in self.results or "pbr" in self.dirty:   # the probe reads the drawn frame
            self.update(("pbr",))
        p = pbrviz.probe(self.results["pbr"].result, x, y)
        self.probed = (p.x, p.y) if p.hit else None
        self.probe_message = p.message
        self.dirty.add("lobe")
        self._emit("probe", p)
        return p

    def clear_probe(self):
        """Back to the light's lobe (no pixel probed)."""
        if self.probed is not None:
            self.probed = None
            self.probe_message = ""
            self.dirty.add("lobe")

    def probe_now(self):
        """The probed pixel read from the current pbrviz frame (None when none is probed)."""
        if self.probed is None or "pbr" not in self.results:
            return None
        import pbrviz

        return pbrviz.probe(self.results["pbr"].result, *self.probed)

    # ------------------------------------------------------------------ recomputing
    def scene(self):
        """The state's scene (:meth:`ExplorerState.scene`), built once per change."""
        if self._scene is None:
            self._scene = self.state.scene()
        return self._scene

    def material(self):
        """The controls' material (the sphere's; with a scene file, the lobe's without a probe)."""
        if self.state.scene_file is None:
            return self.scene().materials["sphere"]
        return self.state.material_obj()

    def update(self, panes=FAST_PANES) -> set:
        """Recompute the dirty panes among ``panes`` (the fast ones by default); returns them."""
        from . import panes as P

        done = set()
        # a probed pixel's lobe reads the pbrviz frame: that one first
        order = ("pbr", "lobe", "phong", "vtk") if self.probed is not None else PANES
        for name in order:
            if name in panes and name in self.dirty:
                t0 = time.perf_counter()
                res = P.compute(name, self)
                self.timings[name] = time.perf_counter() - t0
                self.apply(name, res, diff=False)
                done.add(name)
        if "vtk" in done or ("pbr" in done and "vtk" not in self.dirty):  # both up to date
            self._emit("diff", self.diff())
        return done

    def apply(self, name, res, *, fresh: bool = True, diff: bool = True):
        """Take a pane's result computed elsewhere (``fresh``: for the current state; a stale
        one is shown but the pane stays out of date) and tell the views."""
        self.results[name] = res
        self.frames[name] += 1
        if fresh:
            self.dirty.discard(name)
        self._emit(name, res)
        if diff and name == "vtk" and fresh:
            self._emit("diff", self.diff())

    def settled(self) -> bool:
        """True when the controls have paused for :attr:`vtk_lag` seconds."""
        return time.perf_counter() - self.last_change >= self.vtk_lag

    def catch_up(self, *, force: bool = False) -> bool:
        """Let the slow VTK pane catch up (now with ``force``, else once settled); True if redrawn."""
        if "vtk" not in self.dirty or not (force or self.settled()):
            return False
        self.update(panes=("vtk",))
        return True

    def refresh(self):
        """Every pane up to date (the VTK one included), as for a screenshot."""
        self.update(panes=PANES)

    def diff(self) -> float:
        """Mean |pbrviz - VTK| in 8-bit levels over the sphere's interior (NaN until both exist)."""
        from . import panes as P

        return P.pane_difference(self)

    def image(self, name) -> np.ndarray | None:
        """The (H, W, 3) uint8 image of a sphere pane (None before its first redraw)."""
        res = self.results.get(name)
        return None if res is None else res.image
