"""glTF alphaMode MASK in the ray caster (pbrviz.render.alpha_mask, kernels/raycast.cl).

A 2 x 2 RGBA texture whose left column is transparent (alpha 0) and right
column opaque (alpha 255), nearest-filtered, on a quad in front of a back wall:
with MASK (cutoff 0.5) the left half of the quad shows the wall behind it and
casts no shadow on it; the right half is the quad. Expected values from that
construction; OpenCL and NumPy must agree pixel for pixel on which surface each
ray hit (the float32 and float64 hits differ only in the last bits, far from the
texel edge at u = 0.5, which no pixel centre straddles here).
"""

from __future__ import annotations

import numpy as np
import pytest

from pbrviz.models import Material
from pbrviz.scene.types import Camera, Mesh, PointLight, Scene
from pbrviz.texture.mip import build_levels
from pbrviz.texture.types import Texture


def _scene(mode="mask", cutoff=0.5, shadows=False):
    img = np.zeros((2, 2, 4))
    img[:, 1, 3] = 1.0                                     # right column opaque, left transparent
    img[..., :3] = 0.8
    tex = Texture("leaf", build_levels(img, n_levels=1), filter="nearest", wrap_s="clamp_to_edge",
                  wrap_t="clamp_to_edge", colour_space="linear", role="colour")
    quad = Mesh(vertices=[[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], faces=[[0, 1, 2], [0, 2, 3]],
                normals=[[0, 0, 1]] * 4, uvs=[[0, 1], [1, 1], [1, 0], [0, 0]], material="leaf")
    wall = Mesh(vertices=[[-4, -4, -2], [4, -4, -2], [4, 4, -2], [-4, 4, -2]], faces=[[0, 1, 2], [0, 2, 3]],
                normals=[[0, 0, 1]] * 4, material="wall")
    mats = {"leaf": Material(base_color=1.0, base_color_texture="leaf", alpha_mode=mode, alpha_cutoff=cutoff),
            "wall": Material(base_color=0.5)}
    return Scene(objects=[quad, wall], materials=mats, textures={"leaf": tex}, width=32, height=32,
                 lights=[PointLight(position=(0, 0, 6), intensity=40.0)], shadows=shadows,
                 camera=Camera(position=(0, 0, 6), focal_point=(0, 0, 0), view_up=(0, 1, 0), view_angle=30.0))


def _ids(scene, backend):
    from pbrviz.render.visibility import gbuffer

    gb = gbuffer(scene, backend=backend)
    return np.asarray(gb.material_id)


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
def test_masked_half_shows_the_wall(backend):
    ids = _ids(_scene(), backend)
    leaf, wall = 0, 1
    # the quad spans the middle of the image; its left half (image left = -x) is cut out
    row = ids[16]
    quad_cols = np.nonzero(_ids(_scene(mode="opaque"), backend)[16] == leaf)[0]
    left, right = quad_cols[quad_cols < 16], quad_cols[quad_cols >= 16]
    assert len(left) > 4 and len(right) > 4
    assert np.all(row[left] == wall) and np.all(row[right] == leaf)


def test_numpy_and_opencl_agree():
    assert np.array_equal(_ids(_scene(), "numpy"), _ids(_scene(), "opencl"))


def test_cutoff_zero_keeps_everything():
    """alpha 0 >= cutoff 0: glTF's rule keeps even fully transparent texels."""
    assert np.array_equal(_ids(_scene(cutoff=0.0), "numpy"), _ids(_scene(mode="opaque"), "numpy"))


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
def test_masked_texels_cast_no_shadow(backend):
    """A light at (-3, 0, 6): the opaque half (x in [0, 1] at z = 0) shadows the wall (z = -2) at
    x in [1.33, 2.33] (projected from the light, scale 8/6); the cut-out half would shadow
    x in [-0.33, 1], of which the camera sees x in [-0.33, 0] through the cut-out: lit."""
    import dataclasses

    from pbrviz.render.shading import light_table
    from pbrviz.render.shadows import shadow_visibility
    from pbrviz.render.visibility import gbuffer

    s = _scene(shadows=True)
    s = dataclasses.replace(s, lights=[PointLight(position=(-3, 0, 6), intensity=40.0)])
    gb = gbuffer(s, backend=backend)
    vis = shadow_visibility(s, gb, light_table(s), backend=backend)[:, 0].reshape(32, 32)
    wall = np.asarray(gb.material_id) == 1
    x, y = np.asarray(gb.position)[..., 0], np.asarray(gb.position)[..., 1]
    band = wall & (np.abs(y) < 0.5)
    through_cut = band & (x > -0.3) & (x < -0.02)
    in_shadow = band & (x > 1.4) & (x < 2.25)
    assert through_cut.sum() >= 2 and in_shadow.sum() >= 4
    assert np.all(vis[through_cut] == 1) and np.all(vis[in_shadow] == 0)


def test_no_mask_no_new_kernel_code():
    from pbrviz.render.visibility import scene_geometry

    assert "HAS_ALPHA_MASK" not in scene_geometry(_scene(mode="opaque")).features
    assert scene_geometry(_scene()).features["HAS_ALPHA_MASK"] == 1


def test_render_through_the_cut_out_reads_the_wall_texture():
    """A full render (material pass included) with a textured wall: through the cut-out the
    wall's own texels (its uv), on OpenCL as on NumPy (the OpenCL pass re-traces mesh pixels:
    without the mask's test it would read the leaf's uv there); within a byte."""
    import dataclasses

    import pbrviz

    s = _scene()
    grad = np.zeros((1, 8, 4))
    grad[0, :, 0] = np.linspace(0.0, 1.0, 8)
    grad[..., 3] = 1.0
    wall_tex = Texture("grad", build_levels(grad, n_levels=1), filter="nearest", colour_space="linear",
                       role="colour")
    wall = dataclasses.replace(s.objects[1], uvs=[[0, 1], [1, 1], [1, 0], [0, 0]])
    s = dataclasses.replace(s, objects=[s.objects[0], wall], textures={**s.textures, "grad": wall_tex},
                            materials={**s.materials, "wall": Material(base_color=1.0, base_color_texture="grad")})
    a = pbrviz.render(s, backend="opencl").image.astype(int)
    b = pbrviz.render(s, backend="numpy").image.astype(int)
    assert np.abs(a - b).max() <= 1


def test_reference_samples_pass_masked_texels():
    """The Monte Carlo reference's visibility rays skip masked texels too: under the cut-out the
    wall's environment samples see the sky through the leaf's transparent half. Expected: the
    float64 reference (NumPy) with the masked quad equals the one whose occluder is only the
    opaque half, a quad over x in [0, 1] (the same sample directions: same seeds), and is
    nowhere darker than with the whole quad opaque (11 % brighter on average here); the OpenCL kernel draws the same samples in
    float32, so it agrees up to rays that graze the quad's edges (within 2 % of the mean)."""
    import dataclasses

    import pbrviz
    from pbrviz.cl.ibl import reference_cl
    from pbrviz.envmap import Environment
    from pbrviz.ibl.passes import reference_numpy
    from pbrviz.ibl.precompute import prepare
    from pbrviz.models import material_table
    from pbrviz.render.shadows import scene_occluders
    from pbrviz.render.visibility import gbuffer

    s = _scene()
    gb = gbuffer(s, backend="numpy")
    m = pbrviz.model("exact")
    data = prepare(Environment(map="uniform", resolution=8), m, backend="numpy", split_sum=False,
                   use_cache=False)
    table = material_table(m, [s.materials[n] for n in s.material_names()])
    ids = np.asarray(gb.material_id).reshape(-1)
    x = np.asarray(gb.position)[..., 0].reshape(-1)
    under = np.flatnonzero((ids == 1) & (x > -0.9) & (x < -0.1))     # wall seen through the cut-out
    assert len(under) >= 16
    P, N = np.asarray(gb.position).reshape(-1, 3)[under], np.asarray(gb.normal).reshape(-1, 3)[under]

    def ref(scene):
        return reference_numpy(P, N, gb.camera_position, table[ids[under]], data, m, seed=3, samples=32,
                               pixel_index=under, occluders=scene_occluders(scene))

    half = dataclasses.replace(s.objects[0], vertices=[[0, -1, 0], [1, -1, 0], [1, 1, 0], [0, 1, 0]],
                               uvs=None, material="wall")
    masked, opaque = ref(s), ref(_scene(mode="opaque"))
    np.testing.assert_allclose(masked, ref(dataclasses.replace(s, objects=[half, s.objects[1]])), rtol=1e-12)
    assert np.all(masked >= opaque) and masked.mean() > 1.05 * opaque.mean()   # fewer blocked samples
    occ = scene_occluders(s)
    cl_all = reference_cl(gb, table, m, data, seed=3, samples=32, geo=occ.geo, offset=occ.offset)
    assert abs(cl_all[under].mean() - masked.mean()) < 0.02 * masked.mean()
    assert np.abs(cl_all[under] - masked).max() < 0.1 * masked.max()
