"""Device-side light lists and the float64 refinement of mesh hits.

Expected values: the host's float64 light lists (pbrviz.tiles.tile_light_lists)
and unculled shading for the lists; the float64 NumPy renderer for mesh hits,
with the render bound of the built-in scenes (|err| <= max(1e-4 |ref|, 1e-6)).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyopencl")

import pbrviz  # noqa: E402
from pbrviz.scene import load_scene  # noqa: E402
from pbrviz.scene.types import PointLight  # noqa: E402
from _scenes import shiny_meshes  # noqa: E402


def test_device_light_lists_hold_the_host_lists_and_change_no_byte():
    from pbrviz.bench import _shade_inputs
    from pbrviz.cl.shade import shade_wide_cl, tile_light_lists_cl
    from pbrviz.render.visibility import gbuffer
    from pbrviz.tiles import tile_light_lists

    scene = load_scene("spheres")
    rng = np.random.default_rng(7)
    scene.lights = [PointLight((float(x), float(y), 1.6), (1.0, 0.9, 0.8), 3.0, radius=2.5)
                    for x, y in rng.uniform(-8.5, 8.5, (48, 2))]
    gb = gbuffer(scene, width=150, height=96)          # 150: rows padded to the wide kernel's groups
    m = pbrviz.model("learnopengl")
    table, lights, frame, dd = _shade_inputs(scene, gb, m)
    hl, hc, _ = tile_light_lists(gb.position, gb.mask, lights)
    dl, dc, _ = tile_light_lists_cl(gb.position, gb.material_id, lights)
    for t in range(len(hc)):
        got = list(dl[t, :dc[t]])
        assert got == sorted(got) and set(hl[t, :hc[t]]) <= set(got), t
    assert dc.sum() <= hc.sum() + 0.01 * hc.sum() + 8     # culls as much as the host, edge cases aside
    a, ia = shade_wide_cl(gb, table, lights, frame, m, dd, specialize=False)
    b, ib = shade_wide_cl(gb, table, lights, frame, m, dd, cull=True)
    assert np.array_equal(ia, ib) and np.array_equal(a, b)


def test_mixed_lights_always_kept_and_unpadded_counts():
    """37 lights (not a multiple of the 16 the keep test takes at a time): 2
    directional and 3 unwindowed point lights are in every covered tile's device
    list (tiles.cl cull_light_table's always-kept column), the windowed ones as the
    host lists have them; culled, unculled and the fused pass give the same bytes."""
    from pbrviz.bench import _shade_inputs
    from pbrviz.tiles import cull_lights
    from pbrviz.cl.shade import shade_wide_cl, tile_light_lists_cl
    from pbrviz.render.visibility import gbuffer
    from pbrviz.scene.types import DirectionalLight
    from pbrviz.tiles import tile_light_lists

    scene = load_scene("spheres")
    rng = np.random.default_rng(11)
    win = [PointLight((float(x), float(y), 1.6), (1.0, 0.9, 0.8), 3.0, radius=2.5)
           for x, y in rng.uniform(-8.5, 8.5, (32, 2))]
    always = [DirectionalLight((0.3, 0.2, -1.0), (1.0, 1.0, 1.0), 0.4),
              PointLight((0.0, -3.0, 5.0), (1.0, 1.0, 1.0), 4.0),
              PointLight((4.0, 2.0, 4.0), (0.5, 0.6, 1.0), 3.0),
              DirectionalLight((-0.5, 0.1, -1.0), (1.0, 0.8, 0.6), 0.2),
              PointLight((-4.0, 1.0, 3.0), (1.0, 1.0, 1.0), 2.0)]
    scene.lights = win[:20] + always[:2] + win[20:] + always[2:]      # always-kept ones at 20, 21, 34..36
    keep_idx = {20, 21, 34, 35, 36}
    gb = gbuffer(scene, width=96, height=64)
    m = pbrviz.model("learnopengl")
    table, lights, frame, dd = _shade_inputs(scene, gb, m)
    assert len(lights) == 37 and cull_lights(lights)
    hl, hc, _ = tile_light_lists(gb.position, gb.mask, lights)
    dl, dc, _ = tile_light_lists_cl(gb.position, gb.material_id, lights)
    covered = hc > 0
    for t in np.flatnonzero(covered):
        got = set(dl[t, :dc[t]])
        assert keep_idx <= got and set(hl[t, :hc[t]]) <= got, t
    a, ia = shade_wide_cl(gb, table, lights, frame, m, dd)
    b, ib = shade_wide_cl(gb, table, lights, frame, m, dd, cull=True)
    assert np.array_equal(ia, ib) and np.array_equal(a, b)
    g = pbrviz.render(scene, size=(96, 64), path="gbuffer")
    f = pbrviz.render(scene, size=(96, 64))
    assert f.path == "fused" and np.array_equal(g.image, f.image) and np.array_equal(g.mask, f.mask)


def test_mesh_hits_refined_in_fp64_meet_the_render_bound():
    from pbrviz.cl.raycast import _has_fp64

    if not _has_fp64():
        pytest.skip("the device has no fp64: mesh hits stay float32")
    scene = shiny_meshes()
    # before the refinement 0.07 % of these pixels were outside the bound (max 5e-4 relative)
    a = pbrviz.render(scene)
    b = pbrviz.render(scene, backend="numpy")
    cov = a.mask & b.mask
    assert cov.mean() > 0.2
    err = np.abs(a.linear[cov].astype(np.float64) - b.linear[cov])
    assert np.all(err <= np.maximum(1e-4 * np.abs(b.linear[cov]), 1e-6))
