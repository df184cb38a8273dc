"""The pixel probe: why one pixel of a render looks as it does, in numbers.

:func:`probe` reads one pixel of a :class:`~pbrviz.render.result.RenderResult`
back to the inputs its shading had — the visible point, the shading normal and
tangent, the view direction, the material — and evaluates, for every light,
its direction, n·l, the terms D, G, F and f_r (:func:`pbrviz.eval_terms`, the
same functions the renderer's kernels and twins compute) and the radiance it
contributes; then the ambient term and, when an environment lights the frame,
what it adds. The directions are given in the world and in the pixel's z-up
shading frame, the frame :func:`pbrviz.eval_terms` and :func:`pbrviz.lobe` take,
so ``pbrviz.lobe(probe(result, x, y), "f_r")`` plots that pixel's lobe.

The probe needs the frame's G-buffer and scene. A frame drawn by the G-buffer
path (``pbrviz.render(..., path="gbuffer")``, the numpy backend, or
:meth:`pbrviz.render.Renderer.shade_gbuffer`) keeps its G-buffer; a fused frame
(the OpenCL default) draws it once on the first probe, as reading
``result.gbuffer`` does (the same bytes, one more frame of work).

A textured (or emissive) pixel is read from the G-buffer path's material pass
(:mod:`pbrviz.render.texturing`, kept as ``result.material_pass``): its material
after textures (base colour, metallic, roughness, occlusion and emission with
the texels in place of the factors), its normal after the normal map and the
surface tangent the map was decoded in. A fused textured frame textures its
pixels in the kernel and keeps none of them: render it with ``path="gbuffer"``
to probe it.

Examples
--------
>>> import pbrviz
>>> res = pbrviz.render("phong-vs-pbr", size=(64, 64), backend="numpy")
>>> p = pbrviz.probe(res, 20, 32)
>>> p.hit, p.material_name, len(p.lights)
(True, 'gold', 4)
>>> bool(abs(p.radiance - res.linear[32, 20]).max() < 1e-5)   # the parts add up to the pixel
True
>>> print(pbrviz.probe(res, 0, 0))
pixel (0, 0): background (no surface there)
>>> tex = pbrviz.render("textured", size=(24, 8), backend="numpy")   # the G-buffer path
>>> print(pbrviz.probe(tex, 4, 4).lines()[1])                         # the texels read in
material rusted_iron: base (0.408, 0.38, 0.383) r=0.397 m=0.837 ao=0.972 (after textures) · learnopengl
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from ..evaluate import eval_terms
from ..models import TEXTURE_SLOTS, material_params
from ..brdf.compose import MAT

__all__ = ["probe", "PixelProbe", "LightProbe", "EnvironmentProbe", "pixel_material",
           "shading_frame", "lobe_arguments", "lobe_call"]


@dataclass(frozen=True)
class LightProbe:
    """One light at the probed pixel.

    Attributes
    ----------
    index : int, its place in ``scene.lights``
    kind : ``"point"``, ``"spot"`` or ``"directional"``
    direction : (3,) unit vector toward the light, world space
    wi : (3,) the same in the pixel's shading frame (z = the shading normal)
    n_dot_l : float, cos of the angle between the shading normal and ``direction``
    cosine : float, the cosine that multiplies f_r (the model's horizon rule)
    irradiance_color : (3,) radiance arriving (colour x intensity x falloff x cone x shadow)
    visible : float or None, 1 lit, 0 shadowed (None: the scene has no shadows)
    D, G : float; F, f_r : (3,)  the terms at (wi, wo) (:func:`pbrviz.eval_terms`)
    radiance : (3,) what this light adds to the pixel: f_r x irradiance_color x cosine

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.scene.types import PointLight, Scene, Sphere
    >>> res = pbrviz.render(Scene(objects=[Sphere()], lights=[PointLight(position=(0, 0, 5))],
    ...                           width=9, height=9), backend="numpy")
    >>> lt = pbrviz.probe(res, 4, 4).lights[0]         # the pole, the light 4 units above it
    >>> lt.kind, lt.direction.tolist(), round(float(lt.irradiance_color[0]), 6)   # 1 / 4^2
    ('point', [0.0, 0.0, 1.0], 0.0625)
    """

    index: int
    kind: str
    direction: np.ndarray
    wi: np.ndarray
    n_dot_l: float
    cosine: float
    irradiance_color: np.ndarray
    visible: float | None
    D: float
    G: float
    F: np.ndarray
    f_r: np.ndarray
    radiance: np.ndarray


@dataclass(frozen=True)
class EnvironmentProbe:
    """The environment at the probed pixel: which map, how it lights (``RenderResult.metadata
    ["ibl"]``) and the radiance it adds (the pixel's linear radiance less the direct light).

    Examples
    --------
    >>> import pbrviz
    >>> res = pbrviz.render("spheres-sky", size=16, path="gbuffer")     # OpenCL, the G-buffer kept
    >>> e = pbrviz.probe(res, 8, 8).environment
    >>> e.map, e.lighting, bool((e.radiance > 0).all())
    ('sky', 'split-sum', True)
    """

    map: str
    lighting: str
    radiance: np.ndarray


@dataclass(frozen=True)
class PixelProbe:
    """What :func:`probe` returns: one pixel's inputs and the numbers of its shading.

    ``hit`` is False on a background pixel (then only ``x``, ``y`` and ``message`` are
    set). ``print(p)`` shows the numbers as lines of text (what the explorer shows).

    Attributes
    ----------
    x, y : int, the pixel (column, row; row 0 at the top)
    hit : bool
    message : str, one line: what is there
    position, normal, tangent, bitangent, view : (3,) world space (``view`` toward the camera)
    wo : (3,) the view direction in the shading frame
    material_name : str; material : Material (after textures); model : BRDFModel
    backend : the backend that evaluated the terms
    lights : tuple of LightProbe
    ambient : (3,) the ambient term's radiance
    environment : EnvironmentProbe or None
    radiance : (3,) the sum: lights, ambient, environment
    linear : (3,) the render's own linear radiance at the pixel
    emission : (3,) the radiance the material emits (after its emissive texture), or None

    Examples
    --------
    >>> import pbrviz
    >>> p = pbrviz.probe(pbrviz.render("phong-vs-pbr", size=32, backend="numpy"), 16, 12)
    >>> p.hit, p.material_name, type(p.material).__name__
    (True, 'gold', 'Material')
    >>> print(p.lines()[1])
    material gold: base (0.94, 0.847, 0.386) r=0.3 m=1 ao=1 · learnopengl
    """

    x: int
    y: int
    hit: bool
    message: str
    position: np.ndarray | None = None
    normal: np.ndarray | None = None
    tangent: np.ndarray | None = None
    bitangent: np.ndarray | None = None
    view: np.ndarray | None = None
    wo: np.ndarray | None = None
    material_name: str = ""
    material: object = None
    model: object = None
    backend: str = ""
    lights: tuple = ()
    ambient: np.ndarray | None = None
    environment: EnvironmentProbe | None = None
    radiance: np.ndarray | None = None
    linear: np.ndarray | None = None
    emission: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    def lines(self) -> list[str]:
        """The numbers as short lines of text (the explorer's readout)."""
        if not self.hit:
            return [self.message]

        def v3(a):
            return "(" + ", ".join(f"{float(c):.3g}" for c in a) + ")"

        m = self.material
        out = [self.message,
               f"material {self.material_name}: base {v3(m.base_color)} r={m.roughness:.3g} "
               f"m={m.metallic:.3g} ao={m.ao:.3g}" + (" (after textures)" if self.extra.get("textured") else "")
               + f" · {self.model.name}",
               f"n {v3(self.normal)}  t {v3(self.tangent)}",
               f"v {v3(self.view)}  (shading frame {v3(self.wo)})"]
        for lt in self.lights:
            shadow = "" if lt.visible is None else ("" if lt.visible > 0 else " (shadowed)")
            out.append(f"light {lt.index} ({lt.kind}){shadow}: l {v3(lt.wi)} n·l={lt.n_dot_l:.3g}")
            out.append(f"  D={lt.D:.4g} G={lt.G:.4g} F={v3(lt.F)} f_r={v3(lt.f_r)}")
            out.append(f"  radiance {v3(lt.radiance)}")
        if self.environment is not None:
            e = self.environment
            out.append(f"environment {e.map} ({e.lighting}): radiance {v3(e.radiance)}")
        if np.any(self.ambient):
            out.append(f"ambient: radiance {v3(self.ambient)}")
        if self.emission is not None and np.any(self.emission):
            out.append(f"emission: radiance {v3(self.emission)}")
        out.append(f"sum {v3(self.radiance)} (render: {v3(self.linear)})")
        return out

    def __str__(self) -> str:
        return "\n".join(self.lines())


def pixel_material(scene, gb, y: int, x: int):
    """(name, Material) shading pixel (x, y) of a G-buffer: the material of the surface
    there, as the scene has it (a textured one before its textures: :func:`probe` reads
    those from the material pass).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.render.visibility import gbuffer
    >>> scene = pbrviz.load_scene("phong-vs-pbr")
    >>> gb = gbuffer(scene, backend="numpy", width=32, height=32)
    >>> pixel_material(scene, gb, 12, 16)[0]
    'gold'
    """
    name = scene.material_names()[int(gb.material_id[y, x])]
    return name, scene.materials[name]


def shading_frame(normal, tangent=None):
    """(T, B, N): the pixel's shading frame, z along the unit ``normal``.

    ``tangent`` (3 or 4 values, glTF's xyz and handedness w), when the surface has
    one, is made orthogonal to the normal; otherwise T is the one isotropic models
    do not depend on: normalize(cross(+y, N)), or +x where N is along +y.

    Examples
    --------
    >>> t, b, n = shading_frame([0.0, 0.0, 1.0])
    >>> t.tolist(), b.tolist()
    ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    """
    n = np.asarray(normal, np.float64)[:3]
    n = n / np.linalg.norm(n)
    w = 1.0
    if tangent is not None:
        t4 = np.asarray(tangent, np.float64).reshape(-1)
        t = t4[:3] - np.dot(t4[:3], n) * n
        w = -1.0 if len(t4) > 3 and t4[3] < 0 else 1.0
    else:
        t = np.cross([0.0, 1.0, 0.0], n)
    if np.linalg.norm(t) < 1e-9:    # the tangent (or +y) along the normal spans no frame
        t = np.cross(n, [0.0, 0.0, 1.0]) if abs(n[1]) > 0.5 else np.cross([0.0, 1.0, 0.0], n)
        if np.linalg.norm(t) < 1e-9:
            t = np.array([1.0, 0.0, 0.0]) - n[0] * n
    t = t / np.linalg.norm(t)
    return t, w * np.cross(n, t), n


def _pixel_index(result, x, y):
    h, w = result.image.shape[:2]
    for name, v in (("x", x), ("y", y)):
        if isinstance(v, (bool, np.bool_)) or not float(v).is_integer():   # bool is an int
            raise ValueError(f"probe: {name} must be a whole pixel index, got {v!r}")
    x, y = int(x), int(y)
    if not (0 <= x < w and 0 <= y < h):
        raise ValueError(f"probe: pixel ({x}, {y}) is outside the {w}x{h} image "
                         f"(x in [0, {w - 1}], y in [0, {h - 1}])")
    return x, y


_KINDS = {0: "point", 1: "directional", 2: "spot"}


def probe(result, x, y, *, backend: str | None = None) -> PixelProbe:
    """The numbers behind pixel (``x``, ``y``) of a render (column, row; row 0 at the top).

    Parameters
    ----------
    result : RenderResult
        A frame of :func:`pbrviz.render` (or :meth:`~pbrviz.render.Renderer.shade_gbuffer`).
        Its G-buffer is read (a fused frame draws it on first use: see the module
        docstring; ``path="gbuffer"`` keeps it from the start).
    x, y : int
    backend : {"numpy", "opencl"}, optional
        Evaluates the terms (:func:`pbrviz.eval_terms`); default the frame's own.

    Returns
    -------
    PixelProbe
        ``hit=False`` with a one-line ``message`` on a background pixel.

    Raises
    ------
    ValueError
        (one line) ``x``, ``y`` outside the image or not whole numbers; a result
        that does not know its scene; a textured pixel of a fused frame (render with
        ``path="gbuffer"``); a scene with a sphere light.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.scene.types import PointLight, Scene, Sphere
    >>> scene = Scene(objects=[Sphere()], lights=[PointLight(position=(0, 0, 5))],
    ...               width=9, height=9)                   # the camera and the light on +z
    >>> res = pbrviz.render(scene, path="gbuffer")          # keeps its G-buffer
    >>> p = pbrviz.probe(res, 4, 4)                         # the sphere's pole, seen head on
    >>> p.wo.round(6).tolist(), p.lights[0].wi.round(6).tolist(), round(p.lights[0].n_dot_l, 6)
    ([0.0, 0.0, 1.0], [0.0, 0.0, 1.0], 1.0)
    >>> bool(abs(p.lights[0].radiance - p.lights[0].f_r * p.lights[0].irradiance_color).max() < 1e-12)
    True
    >>> pbrviz.probe(res, 9, 0)
    Traceback (most recent call last):
    ...
    ValueError: probe: pixel (9, 0) is outside the 9x9 image (x in [0, 8], y in [0, 8])
    """
    from . import shade_np as S  # import time: keeps `import pbrviz` light
    from .shading import light_table  # import time: keeps `import pbrviz` light

    x, y = _pixel_index(result, x, y)
    scene = getattr(result, "scene", None)
    m = getattr(result, "brdf_model", None)
    if scene is None or m is None:
        raise ValueError("probe: this result does not know its scene (make it with pbrviz.render "
                         "or Renderer.shade_gbuffer)")
    backend = backend or (result.backend if result.backend in ("numpy", "opencl") else "numpy")
    gb = result.gbuffer
    if int(gb.material_id[y, x]) < 0:
        return PixelProbe(x, y, False, f"pixel ({x}, {y}): background (no surface there)")
    name, mat = pixel_material(scene, gb, y, x)
    emission = None
    tangent = None
    if mat.is_textured or mat.is_emissive:   # the material as the material pass made it
        gb, mat, tangent, emission = _textured_pixel(result, gb, y, x, name, mat)
    P = np.asarray(gb.position[y, x], np.float64)
    if "anisotropy" in mat.layers:   # the frame the layered shading turned the anisotropy in
        tangent = _layered_tangent(scene, gb, y, x)
    T, B, N = shading_frame(gb.normal[y, x], tangent)
    V = np.asarray(gb.camera_position, np.float64) - P
    V = V / np.linalg.norm(V)
    local = np.stack([T, B, N])          # world -> shading frame
    wo = local @ V
    rows = light_table(scene)
    if np.any(rows[:, S.LIGHT_TYPE] == S.LIGHT_SPHERE):
        # the shading adds the diffuse part at the centre and the specular part alone at the
        # representative point: no one f_r of pbrviz.eval_terms times one cosine to show
        raise ValueError("probe: the scene has a sphere light; the probe breaks down point, spot and "
                         "directional lights only (render it with a point light at the centre to probe)")
    vis = None
    if scene.shadows and len(rows):
        from .shadows import shadow_visibility  # import time: keeps `import pbrviz` light

        vis = shadow_visibility(scene, _one_pixel(gb, y, x), rows, backend=backend).reshape(-1)
    lights = []
    total = np.zeros(3)
    # the shading's own light loop (shade_np's twin of light.cl): directions, falloff, cones, shadows
    for i, (L, arriving, row) in enumerate(S._incident(P, rows, len(rows), None, vis, m)):
        L, arriving = np.array(L, np.float64), np.array(arriving, np.float64)
        visible = None if vis is None else float(vis[i])
        wi = local @ L
        t = eval_terms(m, mat, wi[None], wo[None], backend=backend)
        NoL = float(np.dot(N, L))
        cos = float(S.shading_cosine(NoL, m))
        f = np.asarray(t.f_r[0], np.float64)
        rad = f * arriving * cos
        total += rad
        lights.append(LightProbe(i, _KINDS.get(int(row[S.LIGHT_TYPE]), "light"), L, wi, NoL, cos,
                                 arriving, visible, float(t.D[0]), float(t.G[0]),
                                 np.asarray(t.F[0], np.float64), f, rad))
    params = material_params(m, mat)
    occ = params[MAT["ao"]] if m.kind == "microfacet" else params[MAT["ambient"]]
    ambient = np.asarray(scene.ambient, np.float64) * params[MAT["albedo"]] * occ
    total += ambient
    if emission is not None:
        total = total + emission
    linear = np.asarray(result.linear[y, x], np.float64)
    env = None
    if scene.environment is not None and "ibl" in result.metadata:
        lighting = str(result.metadata["ibl"])
        if lighting != "off":       # "off": the environment only as background
            e_rad = linear - total
            env = EnvironmentProbe(str(scene.environment.map), lighting, e_rad)
            total = total + e_rad
    msg = f"pixel ({x}, {y}): {name} at ({P[0]:.3g}, {P[1]:.3g}, {P[2]:.3g})"
    return PixelProbe(x, y, True, msg, P, N, T, B, V, wo, name, mat, m, backend, tuple(lights),
                      ambient, env, total, linear, emission,
                      {"textured": bool(scene.materials[name].is_textured)})


def _textured_pixel(result, gb, y, x, name, mat):
    """(G-buffer, Material, tangent, emission) of a textured or emissive pixel as the material
    pass handed them to shading (:mod:`pbrviz.render.texturing`): its G-buffer with the mapped
    normal, the material with the textured values in place of its factors (no textures), the
    surface tangent the normal map was decoded in, the emitted radiance. An untextured emissive
    material needs no pass (its emission is the same at every pixel)."""
    mp = getattr(result, "material_pass", None)
    if mp is None and not mat.is_textured:   # emissive only: the same emission at every pixel
        return gb, mat, None, np.asarray(mat.emissive, np.float64) * mat.emissive_strength
    if mp is None:
        how = ("a fused frame textures its pixels in the kernel and keeps none of them"
               if result.path == "fused" else "this frame kept no material pass")
        raise ValueError(f"probe: pixel ({x}, {y}) has the textured material {name!r} and {how}; "
                         "render it with path='gbuffer' to probe it")
    g2 = mp.gbuffer
    row = int(g2.material_id[y, x])
    emission = np.asarray(mp.emission[y, x], np.float64)
    changes = {slot: None for slot in TEXTURE_SLOTS}
    tangent = None
    if mat.is_textured:
        def unit(v):   # float32 texels may round a hair outside [0, 1], which a Material refuses
            return np.clip(np.asarray(v, np.float64), 0.0, 1.0)

        changes.update(base_color=tuple(float(c) for c in unit(mp.base_color[row])),
                       metallic=float(unit(mp.metallic[row])), roughness=float(unit(mp.roughness[row])),
                       ao=float(unit(mat.ao * mp.occlusion[y, x])))
        tangent = None if mp.tangent is None else np.asarray(mp.tangent[row], np.float64)
    if mat.emissive_strength > 0.0:   # emissive x strength x texel: the texel moved into the factor
        changes["emissive"] = tuple(float(c) for c in np.clip(emission / mat.emissive_strength, 0.0, 1.0))
    return g2, mat.replace(**changes), tangent, emission


def _layered_tangent(scene, gb, y, x):
    """The tangent the layered shading used at pixel (x, y) (:mod:`pbrviz.render.layered`)."""
    from .layered import rule_tangents, tangent_rules  # import time: keeps `import pbrviz` light
    from .visibility import scene_geometry  # import time: keeps `import pbrviz` light

    rows = tangent_rules(scene, scene_geometry(scene), exact=gb.prim_kind is not None)
    own = np.zeros(3) if gb.tangent is None else np.asarray(gb.tangent[y, x], np.float64)
    return rule_tangents(np.asarray(gb.normal[y, x], np.float64), own, rows[int(gb.material_id[y, x])])


def _one_pixel(gb, y, x):
    """The 1x1 G-buffer of pixel (x, y) (its shadow rays only)."""
    import dataclasses

    s = np.s_[y:y + 1, x:x + 1]
    return dataclasses.replace(gb, position=np.ascontiguousarray(gb.position[s]),
                               normal=np.ascontiguousarray(gb.normal[s]),
                               material_id=np.ascontiguousarray(gb.material_id[s]),
                               mask=np.ascontiguousarray(gb.mask[s]),
                               depth=np.ascontiguousarray(gb.depth[s]))


def lobe_arguments(p: PixelProbe, light=0):
    """(model, material, wi) of a probed pixel's lobe, for :func:`pbrviz.lobe`.

    ``light``: the index of the light whose direction is ``wi``; None (or a pixel
    lit by no light) takes the view direction ``wo`` as ``wi``: by reciprocity the
    lobe is then f_r over the directions light can come from to reach the viewer
    (the environment's view of the pixel).

    Examples
    --------
    >>> import pbrviz
    >>> res = pbrviz.render("phong-vs-pbr", size=(64, 64), backend="numpy")
    >>> m, mat, wi = lobe_arguments(pbrviz.probe(res, 20, 32), light=None)
    >>> bool((wi == pbrviz.probe(res, 20, 32).wo).all())
    True
    """
    if not isinstance(p, PixelProbe):
        raise TypeError(f"lobe_arguments needs a PixelProbe, got {type(p).__name__}")
    if not p.hit:
        raise ValueError(f"no lobe: {p.message}")
    if light is None or not p.lights:
        return p.model, p.material, p.wo
    n = len(p.lights)
    if isinstance(light, bool) or not isinstance(light, (int, np.integer)) or not 0 <= light < n:
        raise ValueError(f"light must be a light index in [0, {n - 1}] or None (the view), got {light!r}")
    lt = p.lights[int(light)]
    if lt.wi[2] <= 0.0:
        raise ValueError(f"light {light} is below the surface at pixel ({p.x}, {p.y}) "
                         f"(n·l = {lt.n_dot_l:.3g}); light=None plots the lobe seen from the view")
    return p.model, p.material, lt.wi


def lobe_call(model, material, term, wi, light=0):
    """:func:`pbrviz.lobe`'s (model, material, term, wi): as given, or a probe's own
    (``lobe(probe, "f_r")`` or ``lobe(probe, term="f_r")``, :func:`lobe_arguments`).

    Examples
    --------
    >>> import pbrviz
    >>> lobe_call("exact", pbrviz.Material(), "D", (0, 0, 1))[2:]
    ('D', (0, 0, 1))
    >>> lobe_call("exact", None, "D", None)
    Traceback (most recent call last):
    ...
    TypeError: lobe() needs model, material, term and wi (or a probe and a term)
    """
    if isinstance(model, PixelProbe):   # lobe(probe, term): the pixel's model, material, light
        if term is None and isinstance(material, str):
            material, term = None, material
        if material is not None or wi is not None:
            raise TypeError("lobe(probe, term): the probe gives the material and wi")
        model, material, wi = lobe_arguments(model, light)
    if material is None or term is None or wi is None:
        raise TypeError("lobe() needs model, material, term and wi (or a probe and a term)")
    return model, material, term, wi
