"""Environments: the equirectangular convention, its OpenCL twin, files and scene tables.

Expected numbers come from the convention written in pbrviz/envmap.py
(theta from +y, phi = atan2(z, x), u = 0.5 + (phi + rotation)/2pi, v = theta/pi).
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from pbrviz.envmap import (BUILTIN_MAPS, Environment, env_frame, environment_map, make_builtin,
                               read_map, texel_directions, texel_solid_angles)
from pbrviz.envmap_np import env_dir_to_uv, env_lookup, env_uv_to_dir
from pbrviz.scene import SceneError, scene_from_dict, scene_to_dict


def _unit(n, seed=0):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("d, uv", [((0, 1, 0), (None, 0.0)), ((0, -1, 0), (None, 1.0)),
                                   ((1, 0, 0), (0.5, 0.5)), ((0, 0, 1), (0.75, 0.5)),
                                   ((0, 0, -1), (0.25, 0.5)), ((-1, 0, 1e-300), (0.0, 0.5))])
def test_mapping_fixed_directions(d, uv):
    u, v = env_dir_to_uv(np.array(d, float), env_frame())
    if uv[0] is not None:
        assert float(u) == pytest.approx(uv[0] % 1.0, abs=1e-12)
    assert float(v) == pytest.approx(uv[1], abs=1e-12)


def test_rotation_shifts_u_and_up_turns_the_map():
    d = _unit(500)
    u0, v0 = env_dir_to_uv(d, env_frame())
    u1, v1 = env_dir_to_uv(d, env_frame(rotation=90.0))
    assert np.allclose((u1 - u0) % 1.0, 0.25) and np.allclose(v0, v1)
    # up = +z: the direction +z maps to the top row
    assert float(env_dir_to_uv(np.array([0.0, 0.0, 1.0]), env_frame((0, 0, 1)))[1]) == pytest.approx(0.0)
    for up in ((0, 0, 1), (1, 2, 3), (0, -1, 0)):
        f = env_frame(up, 33.0)
        assert np.allclose(env_uv_to_dir(*env_dir_to_uv(d, f), f), d, atol=1e-12)


def test_texel_centres_and_solid_angles():
    H = 8
    d = texel_directions(H)
    u, v = env_dir_to_uv(d, env_frame())
    assert np.allclose(v * H, np.arange(H)[:, None] + 0.5)
    assert np.allclose(u * 2 * H, np.arange(2 * H)[None, :] + 0.5)
    assert texel_solid_angles(H).sum() * 2 * H == pytest.approx(4 * np.pi, rel=1e-14)


def test_lookup_hits_texels_wraps_and_clamps():
    H, W = 4, 8
    L = np.arange(H * W * 3, dtype=np.float64).reshape(H, W, 3)
    f = env_frame()
    assert np.allclose(env_lookup(L, W, H, f, texel_directions(H)), L)  # centres: exact
    # halfway between the last and the first column: the mean of both (wrap in u)
    d = env_uv_to_dir(0.0, (1 + 0.5) / H, f)
    assert np.allclose(env_lookup(L, W, H, f, d), 0.5 * (L[1, 0] + L[1, W - 1]))
    # above the first row's centre: the first row (clamp in v)
    d = env_uv_to_dir((2 + 0.5) / W, 0.01, f)
    assert np.allclose(env_lookup(L, W, H, f, d), L[0, 2])


def test_opencl_twin_matches_numpy():
    cl = pytest.importorskip("pbrviz.cl.envmap")
    d = _unit(2000).astype(np.float32)
    f = env_frame((0.2, 1.0, 0.3), 47.0).astype(np.float32)
    uv = cl.env_dir_to_uv_cl(d, f)
    u, v = env_dir_to_uv(d, f)
    du = np.abs(uv[:, 0] - u)
    assert np.all(np.minimum(du, 1 - du) < 2e-6) and np.allclose(uv[:, 1], v, atol=2e-6)
    back = cl.env_uv_to_dir_cl(u, v, f)
    assert np.allclose(back, env_uv_to_dir(u, v, f), atol=2e-6)
    L = make_builtin("studio", 16).astype(np.float32)
    got = cl.env_lookup_cl(L, f, d)
    want = env_lookup(L, 32, 16, f, d)
    # away from the seam the bilinear weights agree to float32 rounding of u
    assert np.allclose(got, want, atol=2e-4 * L.max())


def test_builtins_finite_and_sun_energy():
    for name in BUILTIN_MAPS:
        L = environment_map(Environment(map=name, resolution=16))
        assert L.shape == (16, 32, 3) and np.all(np.isfinite(L)) and L.min() >= 0
    s = np.array([0.3, 0.6, 0.74]) / np.linalg.norm([0.3, 0.6, 0.74])
    for radius in (0.01, 0.5, 5.0):  # smaller than a texel up to many texels
        sun = make_builtin("sky", 32, sun_direction=s, sun_radius=radius, sun_irradiance=2.0) \
            - make_builtin("sky", 32, sun_direction=s, sun_irradiance=0.0)
        E = np.sum(sun[..., 1] * (texel_directions(32) @ s).clip(0) * texel_solid_angles(32)[:, None])
        assert E == pytest.approx(2.0, rel=1e-9)


def _write_rgbe(path, rgb):
    """A flat (uncompressed) Radiance RGBE file written here, by Ward's recipe
    (Graphics Gems II, "Real pixels"): independent of the reader under test."""
    H, W, _ = rgb.shape
    m = rgb.max(axis=-1)
    e = np.where(m > 1e-32, np.floor(np.log2(np.maximum(m, 1e-32))) + 1, -128)
    scale = np.where(m > 1e-32, 256.0 / np.exp2(e), 0.0)
    mant = np.floor(rgb * scale[..., None]).clip(0, 255).astype(np.uint8)
    rgbe = np.concatenate([mant, (e + 128).clip(0, 255).astype(np.uint8)[..., None]], -1)
    with open(path, "wb") as fh:
        fh.write(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n" + f"-Y {H} +X {W}\n".encode())
        fh.write(rgbe.tobytes())
    # decoded as Walter's rgbe.c (which OpenCV uses): mantissa * 2^(e - 8), no half-step offset
    return mant.astype(np.float64) * np.exp2(e - 8)[..., None] * (m > 1e-32)[..., None]


def test_hdr_file_written_elsewhere(tmp_path):
    rgb = make_builtin("sky", 16, sun_radius=5.0)
    decoded = _write_rgbe(tmp_path / "sky.hdr", rgb)
    L = read_map(tmp_path / "sky.hdr")
    assert L.shape == (16, 32, 3) and L.dtype == np.float32
    assert np.allclose(L, decoded, rtol=1e-6, atol=0)     # RGBE decoding, bit for bit in float32
    # 8-bit mantissas with a shared exponent: each channel within 2^-7 of the pixel's largest
    assert np.all(np.abs(L - rgb) <= rgb.max(axis=-1, keepdims=True) / 128 * (1 + 1e-6))


def test_exr_file_written_elsewhere(tmp_path):
    from pbrviz.render.exr import write_exr  # pbrviz's own minimal writer, not OpenEXR

    rgb = make_builtin("studio", 8).astype(np.float32)
    write_exr(tmp_path / "s.exr", rgb)
    assert np.array_equal(read_map(tmp_path / "s.exr"), rgb)


@pytest.mark.parametrize("content, name, match", [
    (b"not an image", "bad.hdr", "cannot read the environment"),
    (b"garbage", "bad.exr", "cannot read the environment"),
    (None, "missing.hdr", "not found"),
    (b"", "x.png", "must be .hdr"),
])
def test_bad_files_one_clear_error(tmp_path, content, name, match):
    p = tmp_path / name
    if content is not None:
        p.write_bytes(content)
    with pytest.raises(ValueError, match=match) as e:
        read_map(p)
    assert "\n" not in str(e.value)


def test_non_equirectangular_file_refused(tmp_path):
    from pbrviz.render.exr import write_exr

    write_exr(tmp_path / "sq.exr", np.ones((8, 8, 3), np.float32))
    with pytest.raises(ValueError, match=r"\(H, 2H, 3\)"):
        read_map(tmp_path / "sq.exr")


def test_scene_table_round_trip_and_errors(tmp_path):
    from pbrviz.render.exr import write_exr

    write_exr(tmp_path / "env.exr", make_builtin("sky", 8).astype(np.float32))
    s = scene_from_dict({"environment": {"map": "env.exr", "intensity": 2.0, "rotation": 30}},
                        base_dir=tmp_path)
    assert s.environment.is_file and s.environment.intensity == 2.0
    assert scene_from_dict(scene_to_dict(s, base_dir=tmp_path), base_dir=tmp_path) == s
    s2 = scene_from_dict({"environment": {"map": "studio", "background": False}})
    assert scene_from_dict(scene_to_dict(s2)) == s2
    assert scene_from_dict({}).environment is None
    bad = [({"map": "nope"}, "key 'map': must be one of"),
           ({"map": "gone.hdr"}, "key 'map': .*not found"),
           ({"intensity": -1}, "key 'intensity'"),
           ({"up": [0, 0, 0]}, "key 'up'"),
           ({"mapp": "sky"}, "unknown key 'mapp' \\(did you mean 'map'\\?\\)"),
           ({"background": 1}, "key 'background': must be true or false")]
    for table, match in bad:
        with pytest.raises(SceneError, match=match):
            scene_from_dict({"environment": table}, source="s.toml", base_dir=tmp_path)


def test_environment_object_validation():
    for kw, match in [(dict(map="x.png"), "map must be"), (dict(intensity=math.inf), "intensity"),
                      (dict(sun_radius=90), "sun_radius"), (dict(resolution=1), "resolution"),
                      (dict(data=np.ones((4, 4, 3))), r"\(H, 2H, 3\)"),
                      (dict(data=np.full((2, 4, 3), np.nan)), "finite")]:
        with pytest.raises(ValueError, match=match):
            Environment(**kw)
    env = Environment(map="mine", data=np.full((2, 4, 3), 0.5), intensity=2.0)
    assert np.allclose(environment_map(env), 1.0)
