"""Rendering layered materials (anisotropy, clear coat, sheen) with direct lights: OpenCL
against the float64 NumPy twin, a pixel against pbrviz.eval_terms by hand, materials without
layers unchanged to the byte, and the refusals (ibl='vtk', sphere lights, textures, meshes
without tangents, the fused path) in one line each (the environment's light on the layers:
tests/test_ibl_layered.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pbrviz
from pbrviz.render.shading import shade
from pbrviz.render.layered import layer_tables, pixel_tangents, rule_tangents, tangent_rules
from pbrviz.render.visibility import gbuffer, scene_geometry
from pbrviz.scene import load_scene
from pbrviz.scene.types import DirectionalLight, Mesh, Plane, PointLight, Scene, Sphere, SpotLight
from pbrviz.texture import uv_np

SIZE = dict(width=64, height=48)


def _materials(model):
    sheen = (0.9, 0.9, 0.9) if model != "vtk" else (0.0, 0.0, 0.0)   # VTK's model has no sheen
    return {"brushed": pbrviz.Material(base_color=(0.9, 0.6, 0.2), metallic=1.0, roughness=0.4,
                                       anisotropy=0.6, anisotropy_rotation=0.1),
            "car": pbrviz.Material(base_color=(0.8, 0.1, 0.1), metallic=1.0, roughness=0.5, clearcoat=1.0,
                                   clearcoat_roughness=0.1),
            "cloth": pbrviz.Material(base_color=(0.2, 0.2, 0.6), roughness=0.8, sheen_color=sheen,
                                     sheen_roughness=0.5, anisotropy=0.4),
            "floor": pbrviz.Material(base_color=0.5, roughness=0.3, anisotropy=0.6, clearcoat=0.5)}


def _scene(model, *, shadows=True):
    """Spheres and a plane of every layer, a mesh with its own tangents, the three light kinds."""
    tri = Mesh(vertices=[[-1.0, 1.2, 0.0], [1.0, 1.2, 0.0], [0.0, 2.6, 0.5]], faces=[[0, 1, 2]],
               normals=[[0.0, 0.0, 1.0]] * 3, tangents=[[1.0, 0.0, 0.0, 1.0]] * 3, material="brushed")
    objects = [Sphere(center=(-2.2, 0.0, 0.0), material="brushed"), Sphere(material="car"),
               Sphere(center=(2.2, 0.0, 0.0), material="cloth"),
               Plane(point=(0.0, -1.0, 0.0), normal=(0.0, 1.0, 0.0), material="floor"), tri]
    lights = [PointLight(position=(2.0, 3.0, 6.0), intensity=40.0),
              SpotLight(position=(-3.0, 4.0, 5.0), direction=(3.0, -4.0, -5.0), intensity=30.0, cone_angle=30.0),
              DirectionalLight(direction=(0.3, -1.0, -0.5), intensity=0.8)]
    return Scene(objects=objects, lights=lights, materials=_materials(model), model=model, shadows=shadows,
                 **SIZE)


def _agree(a, b, rel=1e-4):
    """tests/test_render.py's bound for an OpenCL render against the float64 one: linear
    radiance within 1e-4 relative or 1e-6 absolute on covered pixels, one 8-bit level."""
    assert (a.mask == b.mask).all()
    cov = a.mask
    err = np.abs(a.linear[cov].astype(np.float64) - b.linear[cov])
    worst = float((err / np.maximum(rel * np.abs(a.linear[cov]), 1e-6)).max())
    assert worst <= 1.0, f"worst pixel at {worst:.2f} x the bound"
    assert np.abs(a.image.astype(int) - b.image.astype(int)).max() <= 1


@pytest.mark.parametrize("model", ["filament", "exact", "vtk"])
def test_opencl_layered_render_matches_numpy(model):
    """The three presets that have layers, each its own coat (and sheen) form; shadows on."""
    sc = _scene(model)
    a = pbrviz.render(sc, backend="numpy")
    b = pbrviz.render(sc, backend="opencl")
    assert a.path == b.path == "gbuffer"
    assert a.mask.any() and float(a.linear.max()) > 0.5
    _agree(b, a)


def test_generic_and_wide_kernels_and_the_twin_agree_on_one_gbuffer():
    """shade.cl's per-pixel kernel, shade_wide.cl and the NumPy twin on the same float32
    G-buffer: only the float32 arithmetic differs (the render bound holds)."""
    sc = _scene("filament")
    m = pbrviz.model("filament")
    gb, geo = gbuffer(sc, backend="opencl"), scene_geometry(sc)
    rules = tangent_rules(sc, geo)
    assert set(rules[:, 3]) == {0, 1, 2, 3}                  # every rule: none, sphere, plane, the mesh's
    gb = dataclasses.replace(gb, tangent=pixel_tangents(gb, sc, geo, rules))
    table, layers = layer_tables(m, sc)
    ref, _ = shade(gb, sc, m, backend="numpy", table=table, layers=layers, tangent_rules=rules)
    cov = gb.mask
    for kernel in ("generic", "wide"):
        lin, _ = shade(gb, sc, m, backend="opencl", kernel=kernel, table=table, layers=layers, tangent_rules=rules)
        err = np.abs(lin[cov].astype(np.float64) - ref[cov])
        assert float((err / np.maximum(1e-4 * np.abs(ref[cov]), 1e-6)).max()) <= 1.0, kernel


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
def test_layerless_materials_keep_their_bytes_in_a_layered_frame(backend):
    """anisotropy 0, clearcoat 0, no sheen: eval_layered's base is eval_model's, bit for bit
    (the selects keep the isotropic D and V; + 0 coat and sheen, x 1 attenuation), so every
    pixel of those materials is the unlayered kernel's, to the byte."""
    plain = {k: v.replace(anisotropy=0.0, clearcoat=0.0, sheen_color=(0.0, 0.0, 0.0))
             for k, v in _materials("filament").items()}
    base = dataclasses.replace(_scene("filament"), materials=plain)
    small = Sphere(center=(0.0, 3.0, 0.0), radius=0.5, material="x")
    layered = dataclasses.replace(base, objects=base.objects + (small,),
                                  materials={**plain, "x": pbrviz.Material(clearcoat=1.0)})
    unlayered = dataclasses.replace(layered, materials={**plain, "x": pbrviz.Material()})
    a = pbrviz.render(layered, backend=backend, path="gbuffer")
    b = pbrviz.render(unlayered, backend=backend, path="gbuffer")
    ids = a.gbuffer.material_id
    keep = (ids >= 0) & (ids != layered.material_names().index("x"))
    assert keep.sum() > 500
    assert (a.linear[keep] == b.linear[keep]).all()
    assert (a.image[keep] == b.image[keep]).all()


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
@pytest.mark.parametrize("model", ["filament", "exact"])
def test_a_pixel_is_eval_terms_times_cosine_times_the_light(model, backend):
    """Lo = f_r(wi, wo) (n.l) I / d^2 for one point light and no ambient (the conventions:
    f_r without the cosine, no pi on lights), f_r from pbrviz.eval_terms in the pixel's
    shading frame, the tangent the sphere's dP/du (uv_np.sphere_tangent, docs/textures.md)."""
    mat = pbrviz.Material(base_color=(0.9, 0.5, 0.3), metallic=1.0, roughness=0.45, anisotropy=0.7,
                          anisotropy_rotation=0.15, clearcoat=0.8, clearcoat_roughness=0.2,
                          sheen_color=(0.3, 0.4, 0.5), sheen_roughness=0.6)
    light = PointLight(position=(1.5, 2.0, 4.0), intensity=20.0, color=(1.0, 0.9, 0.8))
    sc = Scene(objects=[Sphere(radius=2.5, material="m")], materials={"m": mat}, lights=[light], ambient=0.0,
               model=model, **SIZE)
    res = pbrviz.render(sc, backend=backend)
    m = pbrviz.model(model)
    checked = 0
    for y, x in [(20, 30), (26, 40), (10, 28), (34, 18)]:
        assert res.mask[y, x]
        P = np.asarray(res.gbuffer.position[y, x], np.float64)
        N = np.asarray(res.gbuffer.normal[y, x], np.float64)
        T = uv_np.sphere_tangent(P, np.zeros(3))[:3]
        t = T - np.dot(T, N) * N
        t /= np.linalg.norm(t)
        local = np.stack([t, np.cross(N, t), N])            # world -> (t, b, n)
        V = np.asarray(sc.camera.position, np.float64) - P
        d = np.asarray(light.position, np.float64) - P
        L = d / np.linalg.norm(d)
        f = pbrviz.eval_terms(m, mat, (local @ L)[None], (local @ (V / np.linalg.norm(V)))[None]).f_r[0]
        want = f * np.asarray(light.color) * light.intensity / np.dot(d, d) * max(np.dot(N, L), 0.0)
        rel = 1e-6 if backend == "numpy" else 1e-4   # float32 storage of the float64 result / the kernel
        assert np.allclose(res.linear[y, x], want, rtol=rel, atol=1e-7), (x, y)
        checked += want.max() > 0.01
    assert checked >= 3
    probe = pbrviz.probe(res, 30, 20)                        # the probe reads the pixel back the same way
    assert np.allclose(probe.radiance, res.linear[20, 30], rtol=1e-4, atol=1e-7)


def test_the_tangents_are_the_surface_frames():
    """Spheres: sphere_tangent of the point; planes: the plane's axis_u; meshes: their tangents;
    pixels of materials without anisotropy: 0 (no tangent is read there)."""
    sc = _scene("filament", shadows=False)
    geo = scene_geometry(sc)
    names = sc.material_names()
    for backend in ("numpy", "opencl"):
        gb = gbuffer(sc, backend=backend)
        for exact in (True, False):
            rows = tangent_rules(sc, geo, exact=exact)
            own = pixel_tangents(gb, sc, geo, rows)
            T = rule_tangents(gb.normal, np.zeros(gb.shape + (3,)) if own is None else own,
                              rows[gb.material_id])
            _check_tangents(sc, gb, geo, T)


def _check_tangents(sc, gb, geo, T):
    names = sc.material_names()
    ids = gb.material_id
    car = ids == names.index("car")
    assert car.any() and (T[car] == 0.0).all()
    y, x = np.argwhere(ids == names.index("floor"))[0]
    assert np.allclose(T[y, x], geo.planes[0, 2, :3])
    y, x = np.argwhere((ids == names.index("brushed")) & (gb.position[..., 1] > 1.3))[0]   # the mesh
    assert np.allclose(T[y, x], [1.0, 0.0, 0.0])
    for name, centre in (("brushed", -2.2), ("cloth", 2.2)):                          # the spheres
        y, x = np.argwhere((ids == names.index(name)) & (gb.position[..., 1] < 0.9))[0]
        want = uv_np.sphere_tangent(np.asarray(gb.position[y, x], np.float64), [centre, 0.0, 0.0])[:3]
        assert np.allclose(T[y, x], want, atol=1e-5)


def test_environment_light_on_layered_materials_takes_the_gbuffer_path_and_vtk_is_refused():
    sc = load_scene("furnace")
    name = sc.objects[0].material
    sc = dataclasses.replace(sc, model="filament",
                             materials={**sc.materials, name: sc.materials[name].replace(clearcoat=1.0)})
    with pytest.raises(ValueError) as e:
        pbrviz.render(sc, size=(16, 12), path="fused")          # the default: the split sum
    msg = str(e.value)
    assert "\n" not in msg and "kernels/ibl_layer.cl" in msg and "path='gbuffer' draws it" in msg
    assert pbrviz.render(sc, size=(16, 12)).path == "gbuffer"   # auto: the layered split sum
    with pytest.raises(ValueError) as e:
        pbrviz.render(sc, size=(16, 12), ibl="vtk")
    msg = str(e.value)
    assert "\n" not in msg and f"material {name!r} has layers (clearcoat)" in msg and "ibl='reference'" in msg
    res = pbrviz.render(sc, size=(16, 12), ibl="off")       # the environment as the background only
    assert res.path == "fused" and res.mask.any() and not res.mask.all()
    assert np.array_equal(res.image, pbrviz.render(sc, size=(16, 12), ibl="off", path="gbuffer").image)


def test_sphere_lights_on_layered_materials_are_refused_in_one_line():
    # the representative point (kernels/light.cl) moves the base lobe only: a coat would be dropped
    from pbrviz.scene.sphere_light import SphereLight

    sc = Scene(objects=[Sphere(material="car")], lights=[SphereLight(position=(0, 0, 5), radius=0.5)],
               materials={"car": pbrviz.Material(clearcoat=1.0)}, model="filament")
    for backend in ("opencl", "numpy"):
        with pytest.raises(ValueError) as e:
            pbrviz.render(sc, size=(16, 12), backend=backend)
        msg = str(e.value)
        assert "\n" not in msg and "material 'car' has layers (clearcoat)" in msg and "sphere light" in msg
    plain = dataclasses.replace(sc, materials={"car": pbrviz.Material()})
    assert pbrviz.render(plain, size=(16, 12)).mask.any()   # the same scene without the layer renders


def test_textured_layered_materials_and_tangentless_meshes_are_refused_in_one_line():
    tex = load_scene("textured")
    name = next(n for n, m in tex.materials.items() if m.is_textured)
    bad = dataclasses.replace(tex, model="filament",
                              materials={**tex.materials, name: tex.materials[name].replace(clearcoat=1.0)})
    with pytest.raises(ValueError, match=f"material {name!r} has layers \\(clearcoat\\) and textures"):
        pbrviz.render(bad, size=(16, 12))
    mixed = dataclasses.replace(tex, model="filament", objects=tex.objects + (Sphere(material="coated"),),
                                materials={**tex.materials, "coated": pbrviz.Material(clearcoat=1.0)})
    with pytest.raises(ValueError, match="material 'coated' has layers .* textures or emission: a frame with both"):
        pbrviz.render(mixed, size=(16, 12))
    tri = Mesh(vertices=[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], faces=[[0, 1, 2]],
               normals=[[0.0, 0.0, 1.0]] * 3, material="brushed")
    sc = Scene(objects=[tri], materials={"brushed": pbrviz.Material(anisotropy=0.5)}, model="filament",
               lights=[PointLight()], **SIZE)
    with pytest.raises(ValueError, match="has anisotropy but this mesh has no tangents") as e:
        pbrviz.render(sc)
    assert "\n" not in str(e.value)
    coated = dataclasses.replace(sc, materials={"brushed": pbrviz.Material(clearcoat=1.0)})
    assert pbrviz.render(coated).mask.any()                   # an isotropic layer needs no tangent


@pytest.mark.parametrize("model", ["filament", "vtk"])
def test_the_fused_pass_draws_layered_spheres_and_planes_with_the_gbuffer_bytes(model):
    """Spheres' and single planes' tangents come from their rules (no per-pixel tangent):
    the fused pass draws them, shadows too, with the G-buffer path's bytes, as every frame."""
    sc = dataclasses.replace(_scene(model), objects=_scene(model).objects[:4])   # no mesh
    a = pbrviz.render(sc)
    b = pbrviz.render(sc, path="gbuffer")
    assert a.path == "fused" and b.path == "gbuffer"
    assert np.array_equal(a.image, b.image) and np.array_equal(a.mask, b.mask)


def test_anisotropic_meshes_take_the_gbuffer_path_and_say_why():
    sc = _scene("filament", shadows=False)
    assert pbrviz.render(sc).path == "gbuffer"
    with pytest.raises(ValueError, match="anisotropic materials on meshes .* take the G-buffer path") as e:
        pbrviz.render(sc, path="fused")
    assert "\n" not in str(e.value)


def test_a_layer_the_model_has_not_is_refused_when_rendering():
    """learnopengl (the spheres' model) has no coat: the material's own one-line refusal."""
    sc = dataclasses.replace(_scene("filament"), model="learnopengl")
    with pytest.raises(ValueError, match="needs a model with a anisotropy layer; model 'learnopengl' has none"):
        pbrviz.render(sc)
