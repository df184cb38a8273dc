"""The pixel probe (pbrviz.probe): one pixel of a render read back to its shading's numbers.

Two independent checks per probed pixel:

* the terms: the probe's D, G, F, f_r per light equal :func:`pbrviz.eval_terms` at the
  pixel's directions as this test derives them from the scene itself (the light objects,
  not the renderer's light table; a shading frame of its own, turned about the normal:
  the models here are isotropic, so the frame's tangent must not matter);
* the sum: what the probe says each light, the ambient term and the environment add is
  the render's own linear radiance at that pixel (float64 reference, kept as float32:
  to float32's rounding, 3e-7 relative; the float32 kernels: to the rounding of a few
  float32 operations, 2e-5 relative).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import pbrviz
from pbrviz.scene import BUILTIN_SCENES, builtin_scene
from pbrviz.scene.types import DirectionalLight, PointLight, Scene, SpotLight, Sphere

SIZE = (40, 30)


def _pixels(mask, n=6):
    """Up to ``n`` covered pixels (x, y), spread over the image (deterministic)."""
    yx = np.argwhere(mask)
    if len(yx) == 0:
        return []
    pick = yx[np.linspace(0, len(yx) - 1, min(n, len(yx))).astype(int)]
    return [(int(x), int(y)) for y, x in pick]


def _own_frame(n, turn):
    """A shading frame z = n whose tangent is turned by ``turn`` radians about n."""
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    t = a - np.dot(a, n) * n
    t /= np.linalg.norm(t)
    b = np.cross(n, t)
    t, b = math.cos(turn) * t + math.sin(turn) * b, -math.sin(turn) * t + math.cos(turn) * b
    return np.stack([t, b, n])


def _toward_light(light, P):
    if isinstance(light, DirectionalLight):
        d = -np.asarray(light.direction, float)
    else:
        d = np.asarray(light.position, float) - P
    return d / np.linalg.norm(d)


def _check_pixel(res, x, y, backend, normal=None, material=None):
    """``normal``, ``material``: what the shading read at the pixel where it is not the
    G-buffer's normal and the scene's material (a textured pixel's)."""
    p = pbrviz.probe(res, x, y)
    scene, gb = res.scene, res.gbuffer
    assert p.hit and p.backend == backend
    P = np.asarray(gb.position[y, x], float)
    N = np.asarray(gb.normal[y, x] if normal is None else normal, float)
    N /= np.linalg.norm(N)
    V = np.asarray(gb.camera_position, float) - P
    V /= np.linalg.norm(V)
    name = scene.material_names()[int(gb.material_id[y, x])]
    assert p.material_name == name
    assert p.material == (scene.materials[name] if material is None else material)
    np.testing.assert_allclose(p.view, V, atol=1e-12)
    np.testing.assert_allclose(p.normal, N, atol=1e-12)
    assert abs(np.dot(p.tangent, N)) < 1e-12 and abs(np.linalg.norm(p.tangent) - 1) < 1e-12
    frame = _own_frame(N, 0.7)
    wo = frame @ V
    tol = dict(rtol=1e-9, atol=1e-12) if backend == "numpy" else dict(rtol=2e-4, atol=2e-6)
    assert len(p.lights) == len(scene.lights)
    for lt, light in zip(p.lights, scene.lights):
        L = _toward_light(light, P)
        np.testing.assert_allclose(lt.direction, L, atol=1e-12)
        assert lt.n_dot_l == pytest.approx(float(np.dot(N, L)), abs=1e-12)
        t = pbrviz.eval_terms(res.brdf_model, p.material, (frame @ L)[None], wo[None],
                              backend=backend)
        np.testing.assert_allclose([lt.D, lt.G], [t.D[0], t.G[0]], **tol)
        np.testing.assert_allclose(lt.F, t.F[0], **tol)
        np.testing.assert_allclose(lt.f_r, t.f_r[0], **tol)
    # the parts add up to the render's pixel (an environment's part is the rest: >= 0)
    sum_tol = dict(rtol=3e-7, atol=1e-9) if backend == "numpy" else dict(rtol=2e-5, atol=1e-6)
    np.testing.assert_allclose(p.radiance, res.linear[y, x], **sum_tol)
    if p.environment is not None:
        assert np.all(p.environment.radiance >= -1e-6), p.environment
    else:
        direct = sum((lt.radiance for lt in p.lights), np.zeros(3)) + p.ambient
        if p.emission is not None:
            direct = direct + p.emission
        np.testing.assert_allclose(direct, res.linear[y, x], **sum_tol)
    return p


def _is_textured(name):
    return any(m.is_textured for m in builtin_scene(name).materials.values())


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
@pytest.mark.parametrize("name", sorted(n for n in BUILTIN_SCENES if not _is_textured(n)))
def test_probe_numbers_are_eval_terms_at_the_pixels_inputs(name, backend):
    scene = builtin_scene(name)
    if scene.environment is not None and scene.environment.resolution > 64:
        # the same probe on a 64-row map (as tests/test_render.py): the float64 NumPy prefilter
        # of the built-in 256-row map is this test's cold cost, not the probe's
        scene = dataclasses.replace(scene, environment=dataclasses.replace(scene.environment, resolution=64))
    res = pbrviz.render(scene, size=SIZE, backend=backend)
    pixels = _pixels(res.mask)
    assert pixels, f"{name}: no surface in the frame"
    for x, y in pixels:
        p = _check_pixel(res, x, y, backend)
    scene = builtin_scene(name)
    assert (p.environment is not None) == (scene.environment is not None)


def test_probe_on_a_mesh_scene_and_a_fused_frame():
    """knot (a mesh, a spot, a directional and a point light) drawn by the fused pass:
    the probe draws the G-buffer itself and reads the mesh's interpolated normal."""
    res = pbrviz.render("knot", size=SIZE, backend="opencl")
    assert res.path == "fused"
    mesh_ids = {i for i, o in enumerate(res.scene.objects) if type(o).__name__ == "Mesh"}
    assert mesh_ids
    names = {res.scene.objects[i].material for i in mesh_ids}
    hits = 0
    for x, y in _pixels(res.mask, 12):
        p = _check_pixel(res, x, y, "opencl")
        hits += p.material_name in names
    assert hits > 0, "no probed pixel on the mesh"
    kinds = [lt.kind for lt in p.lights]
    assert kinds == ["spot", "directional", "point"]


def test_probe_with_shadows_says_which_light_is_blocked():
    """A sphere over a plane, shadows on: the plane right under the sphere is shadowed from
    the light overhead (visible 0, no radiance from it), and the sum is still the pixel."""
    scene = Scene(objects=[Sphere(center=(0, 0.2, 0), radius=0.5, material="m")],
                  lights=[PointLight(position=(0, 4, 0), intensity=20.0)],
                  materials={"m": pbrviz.Material(base_color=0.8, roughness=0.5)},
                  width=32, height=32, shadows=True)
    from pbrviz.scene.types import Camera, Plane

    scene = dataclasses.replace(scene, objects=list(scene.objects) + [
        Plane(point=(0, -0.5, 0), normal=(0, 1, 0), material="m")],
        camera=Camera(position=(0, 3, 3), focal_point=(0, -0.5, 0)))
    for backend in ("numpy", "opencl"):
        res = pbrviz.render(scene, backend=backend)
        shadowed = 0
        for x, y in _pixels(res.mask, 40):
            p = _check_pixel(res, x, y, backend)
            lt = p.lights[0]
            assert lt.visible in (0.0, 1.0)
            if lt.visible == 0.0:
                shadowed += 1
                assert not lt.radiance.any() and not lt.irradiance_color.any()
        assert shadowed > 0, "no probed pixel in the sphere's shadow"


def test_background_pixel_says_there_is_nothing_there():
    res = pbrviz.render("spheres", size=SIZE, backend="numpy")
    y, x = np.argwhere(~res.mask)[0]
    p = pbrviz.probe(res, int(x), int(y))
    assert p.hit is False and p.lights == () and p.material is None
    assert str(p) == f"pixel ({x}, {y}): background (no surface there)"
    with pytest.raises(ValueError, match=r"^no lobe: pixel .*background"):
        pbrviz.lobe(p, "f_r")


@pytest.mark.parametrize("xy, match", [
    ((40, 0), r"^probe: pixel \(40, 0\) is outside the 40x30 image \(x in \[0, 39\], y in \[0, 29\]\)$"),
    ((0, -1), r"^probe: pixel \(0, -1\) is outside the 40x30 image"),
    ((1.5, 0), r"^probe: x must be a whole pixel index, got 1.5$"),
    ((0, True), r"^probe: y must be a whole pixel index, got True$"),
])
def test_pixel_out_of_range_is_one_line(xy, match):
    res = pbrviz.render("spheres", size=SIZE, backend="numpy")
    with pytest.raises(ValueError, match=match) as e:
        pbrviz.probe(res, *xy)
    assert "\n" not in str(e.value)


def test_a_result_without_its_scene_is_refused_in_one_line():
    res = pbrviz.render("spheres", size=SIZE, backend="numpy")
    res.scene = None
    with pytest.raises(ValueError, match=r"^probe: this result does not know its scene"):
        pbrviz.probe(res, 20, 15)


def test_lobe_takes_the_probe():
    """pbrviz.lobe(probe, term) is lobe(model, material, term, wi) with the pixel's own;
    light=None: wi = the view direction (the lobe of light reaching the viewer)."""
    scene = Scene(objects=[Sphere(material="m")], width=24, height=24,
                  materials={"m": pbrviz.Material(base_color=(0.9, 0.6, 0.2), metallic=1.0,
                                                  roughness=0.4)},
                  lights=[SpotLight(position=(2, 3, 6), direction=(-2, -3, -6), cone_angle=40),
                          DirectionalLight(direction=(1, 0, -1))])
    res = pbrviz.render(scene, backend="numpy")
    p = pbrviz.probe(res, 10, 11)
    for light, wi in ((0, p.lights[0].wi), (1, p.lights[1].wi), (None, p.wo)):
        a = pbrviz.lobe(p, "f_r", light=light, resolution=(8, 16))
        b = pbrviz.lobe(res.brdf_model, p.material, "f_r", wi, resolution=(8, 16))
        np.testing.assert_array_equal(a.point_data["value"], b.point_data["value"])
    d = pbrviz.lobe(p, term="D", resolution=(8, 16))
    assert d.field_data["term"][0] == "D"
    with pytest.raises(ValueError, match=r"^light must be a light index in \[0, 1\] or None"):
        pbrviz.lobe(p, "f_r", light=2)
    with pytest.raises(TypeError, match="the probe gives the material"):
        pbrviz.lobe(p, p.material, "f_r")


def test_probe_text_names_every_number():
    res = pbrviz.render("phong-vs-pbr", size=SIZE, backend="numpy")
    x, y = _pixels(res.mask)[2]
    text = str(pbrviz.probe(res, x, y))
    for word in ("material", "n·l=", "D=", "G=", "F=", "f_r=", "radiance", "sum"):
        assert word in text, (word, text)


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
def test_probe_of_a_textured_pixel_reads_the_material_after_textures(backend):
    """The textured scene's spheres on the G-buffer path: the probe's material is the row the
    shading read (this test's own material pass over the frame's G-buffer: material_params of
    the probe's material is that pixel's row), its normal the normal-mapped one, its tangent
    the sphere's analytic one (uv_np.sphere_tangent, docs/textures.md) made orthogonal to it;
    the terms are eval_terms at those inputs and the parts add up to the pixel (_check_pixel)."""
    from pbrviz.models import material_params
    from pbrviz.render.texturing import material_pass
    from pbrviz.render.visibility import scene_geometry
    from pbrviz.texture import uv_np

    res = pbrviz.render("textured", size=(48, 16), backend=backend, path="gbuffer")
    scene, m = res.scene, res.brdf_model
    mp = material_pass(res.gbuffer, scene, m, scene_geometry(scene), backend=backend)
    moved = 0
    for x, y in _pixels(res.mask, 8):
        row = int(mp.gbuffer.material_id[y, x])
        p = pbrviz.probe(res, x, y)
        assert not p.material.is_textured and p.extra["textured"]
        np.testing.assert_allclose(material_params(m, p.material), mp.table[row], rtol=1e-12, atol=1e-15)
        _check_pixel(res, x, y, backend, normal=mp.gbuffer.normal[y, x], material=p.material)
        factor = scene.materials[p.material_name]
        moved += p.material.base_color != factor.base_color and p.material.roughness != factor.roughness
        sphere = next(o for o in scene.objects if o.material == p.material_name)
        t = uv_np.sphere_tangent(p.position[None], np.asarray(sphere.center, float)[None])[0, :3]
        t = t - np.dot(t, p.normal) * p.normal
        np.testing.assert_allclose(p.tangent, t / np.linalg.norm(t), atol=1e-6)
        assert "(after textures)" in p.lines()[1]
    assert moved > 0, "no probed pixel's material differs from its factors: textures not read"


def test_probe_of_an_emissive_pixel_adds_its_emission():
    """An emissive sphere (no texture): its emission, emissive x strength (glTF's
    KHR_materials_emissive_strength), is part of the probe's sum, which is still the
    render's pixel; without a material pass (a fused frame) the probe finds the same."""
    mat = pbrviz.Material(base_color=0.5, roughness=0.5, emissive=(0.5, 0.25, 0.125), emissive_strength=2.0)
    scene = Scene(objects=[Sphere(material="m")], materials={"m": mat}, width=16, height=16,
                  lights=[PointLight(position=(2, 2, 5))])
    res = pbrviz.render(scene, backend="numpy")
    x, y = _pixels(res.mask)[2]
    p = _check_pixel(res, x, y, "numpy")
    np.testing.assert_array_equal(p.emission, [1.0, 0.5, 0.25])
    assert "emission: radiance (1, 0.5, 0.25)" in p.lines()
    res.material_pass = None    # as a fused frame (no material pass kept): the same numbers
    q = pbrviz.probe(res, x, y)
    np.testing.assert_array_equal(q.emission, p.emission)
    np.testing.assert_array_equal(q.radiance, p.radiance)


def test_probe_refuses_a_fused_textured_frame_in_one_line():
    """A fused frame textures its pixels in the kernel and keeps no per-pixel material: the
    probe says how to get one (path='gbuffer') rather than report the untextured factors."""
    res = pbrviz.render("textured", size=(48, 16), backend="opencl")
    if res.path != "fused":
        pytest.skip("the fused path is not available on this device")
    x, y = _pixels(res.mask)[0]
    with pytest.raises(ValueError, match=r"^probe: pixel \(\d+, \d+\) has the textured material '\w+' and a "
                                         r"fused frame .* render it with path='gbuffer' to probe it$") as e:
        pbrviz.probe(res, x, y)
    assert "\n" not in str(e.value)
