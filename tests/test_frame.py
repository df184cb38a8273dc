"""The fused frame kernel (kernels/frame.cl) against the G-buffer path.

Expected values: ``pbrviz.render(..., path="gbuffer")`` (raycast.cl, then
shade_wide.cl; for environment scenes then ibl.cl's split_sum_kernel and
background_kernel and the composite), whose accuracy against the float64
reference the other tests establish. The fused path must give the same bytes,
pixel for pixel.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("pyopencl")

import pbrviz  # noqa: E402
from pbrviz.models import MODELS  # noqa: E402
from pbrviz.scene import BUILTIN_SCENES, load_scene  # noqa: E402
from _scenes import shiny_meshes  # noqa: E402


def _fused_available() -> bool:
    from pbrviz.cl.program import inline_builtins

    return inline_builtins()


needs_fused = pytest.mark.skipif("not _fused_available()", reason="fused path needs the PoCL CPU device")


#: presets for the scenes past the sphere grid: the shading code is the one the
#: ``spheres`` grid (49 materials, metallic x roughness) checks under all 8 presets;
#: what another scene adds (planes, meshes: the packet BVH traversal and mesh_surface
#: per lane; directional and spot lights) does not depend on the model. A microfacet,
#: a sharp Phong-type and VTK's model, one fused binary each (frame.cl compiles
#: slowly); every preset on every scene is the slow variant (make test-all).
FEW_MODELS = ("learnopengl", "blinn-phong", "vtk")
#: the scene whose every preset the quick suite checks
EVERY_MODEL_SCENE = "spheres"


def _few_models(scene_name):
    """Two of FEW_MODELS per scene, turning with the scene's place in BUILTIN_SCENES: each
    scene's features with a microfacet model and a Phong-type one, each of FEW_MODELS on
    some scene (every (scene, model) pair is a fused build and a G-buffer build; the full
    product is the slow ``every-model`` cases)."""
    k = list(BUILTIN_SCENES).index(scene_name)
    micro, phong_type = (FEW_MODELS[0], FEW_MODELS[2])[k % 2], FEW_MODELS[1]
    return micro, phong_type


def _textured(scene) -> bool:
    from pbrviz.render.texturing import needs_material_pass

    return needs_material_pass(scene)


@needs_fused
# scenes lit by an environment: test_fused_environment_bytes_equal_gbuffer_path; textured
# scenes: tests/test_fused_textures.py (within one level of the G-buffer path's bytes)
@pytest.mark.parametrize("scene_name, every", [
    pytest.param(n, every, marks=[pytest.mark.slow] if every else [], id=f"{n}-every-model" if every else n)
    for n in BUILTIN_SCENES if load_scene(n).environment is None and not _textured(load_scene(n))
    for every in (False, True) if not (every and n == EVERY_MODEL_SCENE)])
def test_fused_bytes_equal_gbuffer_path_every_model(scene_name, every):
    scene = load_scene(scene_name)
    for m in (MODELS if every or scene_name == EVERY_MODEL_SCENE else _few_models(scene_name)):
        a = pbrviz.render(scene, model=m, size=(96, 64), path="gbuffer")
        b = pbrviz.render(scene, model=m, size=(96, 64))
        assert b.path == "fused", (scene_name, m)       # meshes too (kernels/bvh_packet.h)
        assert np.array_equal(a.mask, b.mask), (scene_name, m)
        bad = np.flatnonzero((a.image != b.image).any(axis=2))
        assert bad.size == 0, f"{scene_name}/{m}: {bad.size} pixels differ, first at {bad[:5]}"


@needs_fused
@pytest.mark.parametrize("size", [(37, 23), (200, 17)])
def test_fused_odd_sizes_and_parallel_projection(size):
    base = load_scene("phong-vs-pbr")
    for parallel in (False, True):
        scene = dataclasses.replace(base, camera=dataclasses.replace(
            base.camera, parallel_projection=parallel, parallel_scale=3.0))
        a = pbrviz.render(scene, size=size, path="gbuffer")
        b = pbrviz.render(scene, size=size, path="fused")
        assert a.image.shape == b.image.shape == (size[1], size[0], 3)
        assert np.array_equal(a.image, b.image) and np.array_equal(a.mask, b.mask)


@needs_fused
def test_fused_result_draws_linear_and_gbuffer_on_demand():
    a = pbrviz.render("spheres", size=(64, 48), path="gbuffer")
    b = pbrviz.render("spheres", size=(64, 48))
    assert b.path == "fused" and b._linear is None
    assert np.array_equal(b.linear, a.linear)
    assert np.array_equal(b.gbuffer.material_id, a.gbuffer.material_id)


@needs_fused
def test_renderer_reuses_its_buffers_between_frames():
    from pbrviz.render.api import Renderer

    r = Renderer()
    scene = load_scene("spheres")
    f1 = r.render(scene, size=(64, 48), copy=False).image
    first = f1.copy()
    name = scene.material_names()[0]
    scene = dataclasses.replace(scene, materials={
        **scene.materials, name: dataclasses.replace(scene.materials[name], roughness=0.9)})
    f2 = r.render(scene, size=(64, 48), copy=False).image
    assert np.shares_memory(f1, f2)                     # the same persistent output
    ref = pbrviz.render(scene, size=(64, 48), path="gbuffer").image
    assert np.array_equal(f2, ref) and not np.array_equal(first, ref)  # and the new material is drawn


@needs_fused
def test_renderer_draws_changed_lights_and_objects():
    """The Renderer keeps the light table and the geometry arrays of the last scene (a
    frozen value): a moved light, a moved sphere, an added light are each drawn
    (expected: the G-buffer path's render of the changed scene, which keeps nothing)."""
    from pbrviz.render.api import Renderer
    from pbrviz.scene.types import PointLight

    r = Renderer()
    scene = load_scene("spheres")
    size = (64, 48)
    base = r.render(scene, size=size).image
    assert np.array_equal(r.render(scene, size=size).image, base)      # unchanged: the same bytes
    changes = [lambda s: dataclasses.replace(s, lights=[dataclasses.replace(s.lights[0], position=(2.0, -3.0, 6.0)),
                                                        *s.lights[1:]]),
               lambda s: dataclasses.replace(s, lights=[*s.lights, PointLight((0.0, -2.0, 3.0), (1.0, 0.2, 0.2), 8.0)]),
               lambda s: dataclasses.replace(s, objects=[dataclasses.replace(s.objects[0], center=(0.3, 0.1, 0.5)),
                                                         *s.objects[1:]])]
    for change in changes:
        scene = change(scene)
        got = r.render(scene, size=size).image
        assert np.array_equal(got, pbrviz.render(scene, size=size, path="gbuffer").image)
        assert not np.array_equal(got, base)
        base = got


@needs_fused
def test_renderer_keeps_a_frames_launch_until_something_it_depends_on_changes(monkeypatch):
    """A warm frame of an unchanged scene is launched from the kept plan
    (FusedKernel.prepare is not called again); a new plan is made for another
    size, model, scene, rgba, a changed scene, a changed build knob (an environment
    variable the build reads, here PBRVIZ_DISPLAY_LUT) and after clear_program_cache;
    the last few plans are kept (a frame drawn before is launched again as it was).
    Expected bytes: the G-buffer path's render (which keeps no plan), or the first
    frame's where only the knob changed (the display tables give the computed bytes).
    Kernel variants as test_display_lut's and the rgba test's (no new binaries)."""
    from pbrviz.cl import fused as cf
    from pbrviz.cl.program import clear_program_cache
    from pbrviz.render.api import Renderer

    calls = []
    prepare = cf.FusedKernel.prepare
    monkeypatch.setattr(cf.FusedKernel, "prepare", lambda self, *a, **k: calls.append(self) or prepare(self, *a, **k))
    r = Renderer()

    class Made:  # the plans r's own FusedKernel made (the G-buffer references use another)
        def __len__(self):
            return sum(c is r._frame_kernel for c in calls)

    made = Made()
    scene, other = load_scene("spheres"), load_scene("phong-vs-pbr")
    size, kw = (64, 48), dict(model="vtk")
    ref = pbrviz.render(scene, size=size, path="gbuffer", **kw).image
    assert np.array_equal(r.render(scene, size=size, **kw).image, ref) and len(made) == 1
    for _ in range(2):
        assert np.array_equal(r.render(scene, size=size, **kw).image, ref)
        assert np.array_equal(r.render(scene, size=size, copy=False, **kw).image, ref)   # copy: the launch's
    assert len(made) == 1, "an unchanged frame made its plan again"
    gb = lambda sc, **k: pbrviz.render(sc, path="gbuffer", **k).image   # noqa: E731
    steps = [("size", lambda: r.render(scene, size=(61, 48), **kw).image, lambda: gb(scene, size=(61, 48), **kw)),
             ("model", lambda: r.render(scene, size=size).image, lambda: gb(scene, size=size)),
             ("scene", lambda: r.render(other, size=size).image, lambda: gb(other, size=size)),
             ("rgba", lambda: r.render(other, size=size, rgba=True).image, lambda: gb(other, size=size))]
    for what, got, want in steps:
        n = len(made)
        assert np.array_equal(got(), want()), what
        assert len(made) == n + 1, f"{what}: no new plan"
    for what, got, want in steps:                        # each drawn again: the plans were kept
        assert np.array_equal(got(), want()), what
    assert np.array_equal(r.render(scene, size=size, **kw).image, ref) and len(made) == 5, "kept plans"
    monkeypatch.setenv("PBRVIZ_DISPLAY_LUT", "0")
    assert np.array_equal(r.render(scene, size=size, **kw).image, ref) and len(made) == 6, "a knob changed"
    monkeypatch.delenv("PBRVIZ_DISPLAY_LUT")
    assert np.array_equal(r.render(scene, size=size, **kw).image, ref) and len(made) == 6, "the knob back"
    clear_program_cache()
    assert np.array_equal(r.render(scene, size=size, **kw).image, ref) and len(made) == 7, "programs cleared"
    scene = dataclasses.replace(scene, camera=dataclasses.replace(
        scene.camera, position=tuple(np.add(scene.camera.position, (0.5, 0, 0)))))
    got = r.render(scene, size=size, **kw).image
    assert len(made) == 8 and np.array_equal(got, gb(scene, size=size, **kw)) and not np.array_equal(got, ref)
    # an environment: the plan is kept per environment part (the split sum, or the background alone)
    studio = load_scene("spheres-studio")
    for ibl in (None, None, "off", "off", None):
        assert np.array_equal(r.render(studio, size=size, ibl=ibl).image, gb(studio, size=size, ibl=ibl)), ibl
    assert len(made) == 10, "environment frames: one plan per environment part"


@needs_fused
@pytest.mark.parametrize("scene_name", BUILTIN_SCENES)
def test_wide_gbuffer_equals_the_scalar_ray_caster(scene_name):
    """pbrviz.render's G-buffer (frame.cl with FRAME_GBUFFER=1, W pixels a work-item)
    holds exactly what raycast.cl's one-pixel kernel writes (expected: raycast_cl's
    arrays, compared bit for bit: position, normal, material id, depth), perspective
    and parallel, at a size with row padding and one without."""
    from pbrviz.cl.fused import gbuffer_wide_cl
    from pbrviz.cl.raycast import raycast_cl
    from pbrviz.render.visibility import scene_geometry

    scene = load_scene(scene_name)
    geo = scene_geometry(scene)
    for size in [(96, 64), (37, 23)]:
        for parallel in (False, True):
            cam = dataclasses.replace(scene.camera, parallel_projection=parallel, parallel_scale=4.0)
            a, b = raycast_cl(geo, cam, *size), gbuffer_wide_cl(geo, cam, *size)
            assert set(a) == set(b)
            for k in a:
                assert a[k].dtype == b[k].dtype and a[k].shape == b[k].shape, (k, size, parallel)
                assert np.array_equal(a[k].view(np.uint32), b[k].view(np.uint32)), (k, size, parallel)
            assert (a["material"] >= 0).any(), "the view sees the scene"


@needs_fused
def test_wide_gbuffer_arrays_are_the_callers():
    """The G-buffer arrays come from a pool: a result (or a view of it) still held is
    never written by a later G-buffer; dropped ones are reused (expected: the first
    G-buffer's values, copied before the later calls)."""
    from pbrviz.cl.fused import gbuffer_wide_cl
    from pbrviz.render.visibility import scene_geometry

    scene = load_scene("spheres")
    geo, size = scene_geometry(scene), (64, 48)
    first = gbuffer_wide_cl(geo, scene.camera, *size)
    kept = {k: v.copy() for k, v in first.items()}
    view = first["normal"][10:20]
    del first
    moved = dataclasses.replace(scene.camera, position=tuple(np.add(scene.camera.position, (3.0, 0, 0))))
    other = gbuffer_wide_cl(geo, moved, *size)
    assert not np.array_equal(other["normal"], kept["normal"])         # a different view ...
    assert np.array_equal(view, kept["normal"][10:20])                 # ... not written over the held one
    ids = [id(other["position"])]
    del other
    again = gbuffer_wide_cl(geo, moved, *size)
    assert id(again["position"]) in ids                                 # dropped: reused


@needs_fused
@pytest.mark.parametrize("size", [(64, 48), (61, 48)])   # the kernel's arrays handed out; a cropped copy
def test_copied_frames_are_the_callers_and_dropped_ones_are_reused(size):
    """copy=True hands out arrays the caller owns: results held at once keep their own
    pixels (expected: the G-buffer path's render of each scene); the memory of a result
    nothing refers to any more (no result, no view) is reused by a later frame."""
    from pbrviz.render.api import Renderer

    r = Renderer()
    scene = load_scene("spheres")
    name = scene.material_names()[0]
    held, refs = [], []
    for rough in (0.1, 0.5, 0.9):
        scene = dataclasses.replace(scene, materials={
            **scene.materials, name: dataclasses.replace(scene.materials[name], roughness=rough)})
        held.append(r.render(scene, size=size))
        refs.append(pbrviz.render(scene, size=size, path="gbuffer"))
    view = held[1].image[10:20]                       # a view keeps its array from reuse
    addrs = {h.image.__array_interface__["data"][0] for h in held}
    assert len(addrs) == 3
    for h, ref in zip(held, refs):
        assert np.array_equal(h.image, ref.image) and np.array_equal(h.mask, ref.mask)
    a0 = held[0].image.__array_interface__["data"][0]
    del held[0]                                       # nothing refers to the first any more
    new = r.render(scene, size=size)
    assert new.image.__array_interface__["data"][0] == a0     # its memory, reused
    assert np.array_equal(new.image, refs[2].image)
    assert np.array_equal(held[0].image, refs[1].image) and np.array_equal(view, refs[1].image[10:20])
    assert np.array_equal(held[1].image, refs[2].image)
    # a result's mask alone keeps its frame's arrays from reuse (new and view hold the others)
    kept_mask = held[1].mask
    del held[1], h                                    # (h: the loop's name for it above)
    for _ in range(3):
        other = r.render(scene, size=size)
        assert not np.shares_memory(other.mask, kept_mask) and not np.shares_memory(other.image, view)


def _mixed_packets(scene, w, h, width=16) -> int:
    """How many W-pixel groups hold rays of different watertight permutations (kz, flip)."""
    _, d = scene.camera.rays(w, h)
    d = np.asarray(d).reshape(h, w, 3)
    ad = np.abs(d)
    kz = np.where((ad[..., 0] >= ad[..., 1]) & (ad[..., 0] >= ad[..., 2]), 0, np.where(ad[..., 1] >= ad[..., 2], 1, 2))
    dom = np.take_along_axis(d, kz[..., None], axis=2)[..., 0]
    code = kz + 3 * (dom < 0)
    pad = -(-w // width) * width
    code = np.pad(code, ((0, 0), (0, pad - w)), mode="edge").reshape(h, -1, width)
    return int((code != code[..., :1]).any(axis=-1).sum())


@needs_fused
def test_fused_meshes_bytes_equal_gbuffer_path():
    """Shiny Phong meshes (fp64-refined hits): a diagonal view whose 16-ray packets
    mix dominant axes (the per-lane permutation of the watertight test), the
    usual view, a parallel projection, and row padding (an odd width)."""
    for position, parallel, size in (((6, -6, 1.0), False, (96, 64)), ((0.5, -6, 3), False, (37, 23)),
                                     ((0.5, -6, 3), True, (96, 64))):
        scene = shiny_meshes(position)
        scene = dataclasses.replace(scene, camera=dataclasses.replace(
            scene.camera, parallel_projection=parallel, parallel_scale=2.5))
        if position[0] == 6:
            assert _mixed_packets(scene, *size) > 0     # the case is really exercised
        a = pbrviz.render(scene, size=size, path="gbuffer")
        b = pbrviz.render(scene, size=size)
        assert b.path == "fused"
        assert a.mask.mean() > 0.1
        assert np.array_equal(a.mask, b.mask), (position, parallel)
        bad = np.flatnonzero((a.image != b.image).any(axis=2))
        assert bad.size == 0, f"{position} parallel={parallel}: {bad.size} pixels differ, first at {bad[:5]}"


def test_fused_path_refuses_what_it_cannot_draw():
    with pytest.raises(ValueError, match="fused path needs backend='opencl'"):
        pbrviz.render("knot", size=(32, 24), path="fused", backend="numpy")
    with pytest.raises(ValueError, match="path must be one of"):
        pbrviz.render("spheres", size=(32, 24), path="fast")


@needs_fused
def test_fused_path_refuses_what_it_cannot_texture():
    # the textured spheres are drawn by the fused pass (tests/test_fused_textures.py); a model
    # that reads the albedo tables cannot take textured base colours (refused on both paths)
    scene = load_scene("textured")
    assert pbrviz.render(scene, size=(32, 24)).path == "fused"
    ms = pbrviz.model("exact").replace(multiscatter="kulla-conty", name="exact-kc")
    with pytest.raises(ValueError, match="reads the albedo tables"):
        pbrviz.render(scene, model=ms, size=(32, 24), path="fused")


@needs_fused
def test_fused_culled_many_lights_bytes_equal_gbuffer_path():
    """48 windowed lights (the scene of test_perf_paths' light-list test): the fused
    pass culls per work-item (kernels/frame_cull.h), the G-buffer path per 16x16
    tile; a light either drops contributes an exact 0, so the bytes agree."""
    from pbrviz.tiles import cull_lights
    from pbrviz.render.shading import light_table
    from pbrviz.scene.types import PointLight

    scene = load_scene("spheres")
    rng = np.random.default_rng(7)
    scene = dataclasses.replace(scene, lights=[PointLight((float(x), float(y), 1.6), (1.0, 0.9, 0.8), 3.0,
                                                          radius=2.5)
                                               for x, y in rng.uniform(-8.5, 8.5, (48, 2))])
    assert cull_lights(light_table(scene))
    a = pbrviz.render(scene, size=(150, 96), path="gbuffer")
    b = pbrviz.render(scene, size=(150, 96))
    assert b.path == "fused"
    assert np.array_equal(a.mask, b.mask)
    assert a.image[a.mask].max() > 40                    # lit: the lights reach the spheres
    bad = np.flatnonzero((a.image != b.image).any(axis=2))
    assert bad.size == 0, f"{bad.size} pixels differ, first at {bad[:5]}"


@needs_fused
def test_fused_rgba8_output_same_bytes():
    """rgba=True: the fused kernel writes one RGBA8 stream (kernels/frame_out.h); its
    colour bytes are the RGB ones, its alpha the coverage (255 / 0)."""
    from pbrviz.render.api import Renderer

    scene = load_scene("phong-vs-pbr")
    a = pbrviz.render(scene, size=(37, 23), path="gbuffer")
    b = pbrviz.render(scene, size=(37, 23), rgba=True)
    assert b.path == "fused" and b.rgba.shape == (23, 37, 4) and b.rgba.dtype == np.uint8
    assert a.mask.any() and (~a.mask).any()
    assert np.array_equal(b.image, a.image) and np.array_equal(b.mask, a.mask)
    assert np.array_equal(b.rgba[..., 3], np.where(a.mask, 255, 0))
    assert np.array_equal(b.rgba, a.rgba)               # the G-buffer path's, put together on the host
    r = Renderer()
    c = r.render(scene, size=(64, 48), copy=False, rgba=True)
    assert np.shares_memory(c.image, c.rgba)            # one persistent buffer, no copy
    assert np.array_equal(c.image, pbrviz.render(scene, size=(64, 48), path="gbuffer").image)


ENV_SCENES = [n for n in BUILTIN_SCENES if load_scene(n).environment is not None]
SPLIT_SUM_MODELS = [m for m in MODELS if pbrviz.model(m).kind == "microfacet"]


def _same_bytes(a, b, what):
    assert np.array_equal(a.mask, b.mask), what
    bad = np.flatnonzero((a.image != b.image).any(axis=2))
    assert bad.size == 0, f"{what}: {bad.size} pixels differ, first at {bad[:5]}"


@needs_fused
@pytest.mark.parametrize("scene_name, every", [pytest.param(n, n == "spheres-studio", id=n) for n in ENV_SCENES] + [
    pytest.param(n, True, marks=pytest.mark.slow, id=f"{n}-every-part") for n in ENV_SCENES if n != "spheres-studio"])
def test_fused_environment_bytes_equal_gbuffer_path(scene_name, every):
    """The split sum (ibl.cl's ibl_split_sum, one definition for both paths) and the
    environment background in the fused pass give the G-buffer path's bytes: every
    split-sum model on spheres-studio, the scene's own model elsewhere; the SH-9
    irradiance, the compensated split sum, the background alone (ibl="off") and the
    scene's background colour on spheres-studio's model. Size and models as the tests of
    the G-buffer path (no new binaries there); the fused variants add one per (scene
    features, model, environment part)."""
    scene = load_scene(scene_name)
    # every model and every environment part on spheres-studio; the other maps (another
    # environment, the furnace's constant one) with the scene's own model and split sum
    # (their every part: slow)
    runs = [dict(model=m) for m in (SPLIT_SUM_MODELS if scene_name == "spheres-studio" else [None])]
    runs += [dict(irradiance="sh"), dict(ibl="split-sum-ms"), dict(ibl="off")] if every else []
    for kw in runs:
        a = pbrviz.render(scene, size=(96, 64), path="gbuffer", **kw)
        b = pbrviz.render(scene, size=(96, 64), **kw)
        assert b.path == "fused", (scene_name, kw)
        _same_bytes(a, b, f"{scene_name} {kw}")
    if not every:
        return
    # the scene's background colour instead of the environment behind
    scene = dataclasses.replace(scene, environment=scene.environment.replace(background=False))
    _same_bytes(pbrviz.render(scene, size=(96, 64), path="gbuffer"), pbrviz.render(scene, size=(96, 64)),
                f"{scene_name} background=False")


@needs_fused
def test_fused_environment_with_lights_rotation_odd_size_and_parallel():
    """Point lights + a rotated, tilted environment (direct + split sum in one pass), an
    image width that is not a multiple of 16, and a parallel camera."""
    base = dataclasses.replace(load_scene("spheres"), environment=load_scene("spheres-studio").environment.replace(
        rotation=30.0, up=(0.2, 1.0, 0.1)))
    for parallel in (False, True):
        scene = dataclasses.replace(base, camera=dataclasses.replace(
            base.camera, parallel_projection=parallel, parallel_scale=4.0))
        a = pbrviz.render(scene, size=(37, 23), path="gbuffer")
        b = pbrviz.render(scene, size=(37, 23))
        assert b.path == "fused" and b.metadata["ibl"] == "split-sum"
        _same_bytes(a, b, f"parallel={parallel}")
        # the linear radiance of a fused frame is drawn on demand by the G-buffer path
        assert np.array_equal(b.linear, a.linear)


def test_shade_gbuffer_is_the_gbuffer_paths_recipe():
    """Renderer.shade_gbuffer on a G-buffer the caller has (the explorer's way) draws what
    render(path="gbuffer") draws after its own ray cast: the same bytes, linear radiance and
    standard error, for the split sum, VTK's IBL and the reference; without a lighting value
    the direct light alone (shade()'s bytes: the environment neither lights nor shows)."""
    from pbrviz.ibl import Lighting
    from pbrviz.render.api import Renderer
    from pbrviz.render.shading import shade

    # the studio map at 64 rows (as tests/test_render.py): the recipe is the same at any size,
    # and the float64 NumPy prefilter of the 256-row map is the test's cold cost
    scene = load_scene("spheres-studio")
    scene = dataclasses.replace(scene, environment=dataclasses.replace(scene.environment, resolution=64))
    mine = dataclasses.replace(scene)          # the caller's own copy of the scene
    r = Renderer()
    for backend in ("opencl", "numpy"):
        for lighting in (Lighting(), Lighting(mode="vtk"), Lighting(mode="reference", samples=2, batches=2)):
            a = pbrviz.render(scene, size=(20, 12), path="gbuffer", backend=backend, lighting=lighting)
            b = r.shade_gbuffer(a.gbuffer, mine, lighting=lighting, backend=backend)
            what = f"{backend} {lighting.mode}"
            _same_bytes(a, b, what)
            assert np.array_equal(a.linear, b.linear) and b.metadata == a.metadata, what
            assert (a.stderr is None) == (b.stderr is None), what
            if a.stderr is not None:
                assert np.array_equal(a.stderr, b.stderr), what
        direct = r.shade_gbuffer(a.gbuffer, mine, backend=backend)
        _, rgb8 = shade(a.gbuffer, mine, pbrviz.model(mine.model), backend=backend)
        assert np.array_equal(direct.image, rgb8) and "ibl" not in direct.metadata
        assert not np.array_equal(direct.image, a.image)     # the environment lit (and showed in) a


@needs_fused
def test_fused_environment_leaves_the_reference_to_the_gbuffer_path():
    scene = load_scene("spheres-studio")
    kw = dict(size=(16, 16), ibl="reference", ibl_samples=2, ibl_batches=2)
    assert pbrviz.render(scene, **kw).path == "gbuffer"
    with pytest.raises(ValueError, match="fused path cannot draw this frame: the Monte Carlo reference"):
        pbrviz.render(scene, path="fused", **kw)
