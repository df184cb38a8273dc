"""The fused frame kernel (kernels/frame.cl) against the G-buffer path.

Expected values: ``pbrviz.render(..., path="gbuffer")`` (raycast.cl, then
shade_wide.cl), whose accuracy against the float64 reference the other tests
establish. The fused path must give the same bytes, pixel for pixel.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("pyopencl")

import pbrviz  # noqa: E402
from pbrviz.models import MODELS  # noqa: E402
from pbrviz.scene import BUILTIN_SCENES, load_scene  # noqa: E402


def _fused_available() -> bool:
    from pbrviz.cl.program import inline_builtins

    return inline_builtins()


needs_fused = pytest.mark.skipif("not _fused_available()", reason="fused path needs the PoCL CPU device")


@needs_fused
# scenes lit by an environment are drawn by the G-buffer path (pbrviz.ibl): not fused
@pytest.mark.parametrize("scene_name", [n for n in BUILTIN_SCENES if load_scene(n).environment is None])
def test_fused_bytes_equal_gbuffer_path_every_model(scene_name):
    scene = load_scene(scene_name)
    for m in MODELS:
        a = pbrviz.render(scene, model=m, size=(96, 64), path="gbuffer")
        b = pbrviz.render(scene, model=m, size=(96, 64))
        has_mesh = any(type(o).__name__ == "Mesh" for o in scene.objects)
        assert b.path == ("gbuffer" if has_mesh else "fused"), (scene_name, m)
        assert np.array_equal(a.mask, b.mask), (scene_name, m)
        bad = np.flatnonzero((a.image != b.image).any(axis=2))
        assert bad.size == 0, f"{scene_name}/{m}: {bad.size} pixels differ, first at {bad[:5]}"


@needs_fused
@pytest.mark.parametrize("size", [(37, 23), (200, 17)])
def test_fused_odd_sizes_and_parallel_projection(size):
    scene = load_scene("phong-vs-pbr")
    for parallel in (False, True):
        scene.camera.parallel_projection = parallel
        scene.camera.parallel_scale = 3.0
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
    scene.materials[name] = dataclasses.replace(scene.materials[name], roughness=0.9)
    f2 = r.render(scene, size=(64, 48), copy=False).image
    assert np.shares_memory(f1, f2)                     # the same persistent output
    ref = pbrviz.render(scene, size=(64, 48), path="gbuffer").image
    assert np.array_equal(f2, ref) and not np.array_equal(first, ref)  # and the new material is drawn


def test_fused_path_refuses_what_it_cannot_draw():
    with pytest.raises(ValueError, match="fused path"):
        pbrviz.render("knot", size=(32, 24), path="fused")
    with pytest.raises(ValueError, match="path must be one of"):
        pbrviz.render("spheres", size=(32, 24), path="fast")
