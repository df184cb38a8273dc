"""Texture values, pyramids, files and the shipped procedural sets (NumPy only).

Expected numbers come from the definitions: the box filter's weights worked by
hand, 8- and 16-bit dequantisation c / (2^bits - 1), the IEC 61966-2-1 sRGB
decode, Wellons' lowbias32 hash recomputed here with Python integers.
"""

from __future__ import annotations

import dataclasses
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pbrviz.memory
from pbrviz.texture import io as tio
from pbrviz.texture import procedural as P
from pbrviz.texture.mip import build_levels, downsample, pack_levels, to_rgba
from pbrviz.texture.texture_np import decode_srgb
from pbrviz.texture.types import (MAX_TEXTURE_SIZE, Texture, TextureError, filter_from_gltf, level_sizes,
                                  pyramid_bytes, wrap_code)

ROOT = Path(__file__).resolve().parents[1]
TOOL = ROOT / "apps" / "tools" / "make_textures.py"


# ----------------------------------------------------------------- pyramids

def test_level_sizes_halve_down_to_one():
    """OpenGL / glTF level sizes: max(1, floor(n / 2)) per axis until 1 x 1."""
    assert level_sizes(256, 64)[-3:] == [(4, 1), (2, 1), (1, 1)]
    assert len(level_sizes(256, 64)) == 9
    assert level_sizes(7, 5) == [(7, 5), (3, 2), (1, 1)]
    assert level_sizes(1, 1) == [(1, 1)]
    assert pyramid_bytes(4, 4) == 16 * (16 + 4 + 1)


def test_box_filter_weights_by_hand():
    """Even: (a0 + a1) / 2. Odd n = 5 (m = 2): (2 a0 + 2 a1 + a2) / 5 and (a2 + 2 a3 + 2 a4) / 5,
    each output the area average over its 5/2 input texels."""
    a = np.array([1.0, 2.0, 4.0, 8.0, 16.0])[None, :, None]
    assert downsample(a)[0, :, 0].tolist() == pytest.approx([(2 + 4 + 4) / 5, (4 + 16 + 32) / 5], rel=1e-15)
    assert downsample(np.array([[[1.0], [3.0]]]))[0, 0, 0] == 2.0
    img = np.arange(4 * 6, dtype=float).reshape(4, 6, 1)
    assert np.array_equal(downsample(img)[..., 0],
                          img[..., 0].reshape(2, 2, 3, 2).mean(axis=(1, 3)))   # 2 x 2 boxes


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 37), st.integers(1, 37), st.integers(0, 2**31 - 1))
def test_every_level_keeps_the_mean(w, h, seed):
    """An exact box filter conserves the mean at every level, odd sizes included (no row
    or column dropped); float64 levels, so to 1e-12."""
    img = np.random.default_rng(seed).random((h, w, 3))
    level = to_rgba(img)
    for _ in range(len(level_sizes(w, h)) - 1):
        nxt = downsample(level)
        assert nxt.shape[:2] == (max(1, level.shape[0] // 2), max(1, level.shape[1] // 2))
        assert np.allclose(nxt.mean(axis=(0, 1)), level.mean(axis=(0, 1)), rtol=1e-12, atol=1e-12)
        level = nxt


def test_colour_textures_average_light_not_encoded_values():
    """A black / white sRGB checker's 1 x 1 level is linear 0.5 (half the light), not
    decode(0.5) = 0.214: the texels are decoded before the box filter (glTF 3.9.2)."""
    img = np.array([[[0.0] * 3, [1.0] * 3], [[1.0] * 3, [0.0] * 3]])
    t = tio.texture_from_image(img, name="checker")                      # colour: sRGB
    assert t.colour_space == "srgb" and t.levels[1][0, 0, :3].tolist() == [0.5, 0.5, 0.5]
    grey = tio.texture_from_image(np.full((2, 2, 3), 0.5), name="grey")
    assert grey.levels[0][0, 0, 0] == np.float32(0.21404114048223255)
    data = tio.texture_from_image(np.full((2, 2, 3), 0.5), name="rough", role="data")
    assert data.colour_space == "linear" and data.levels[0][0, 0, 0] == 0.5


def test_grey_and_alpha_expand_to_rgba():
    assert to_rgba(np.array([[0.25]]))[0, 0].tolist() == [0.25, 0.25, 0.25, 1.0]
    assert to_rgba(np.array([[[0.25, 0.5]]]))[0, 0].tolist() == [0.25, 0.25, 0.25, 0.5]
    # sRGB decodes colour, never alpha
    t = tio.texture_from_image(np.array([[[0.5, 0.5, 0.5, 0.5]]]), name="rgba", filter="bilinear")
    assert t.levels[0][0, 0, 3] == 0.5 and t.levels[0][0, 0, 0] < 0.22


def test_pack_levels_offsets():
    texels, table = pack_levels(build_levels(np.zeros((3, 5))))
    assert table.dtype == np.int32 and table.tolist() == [0, 5, 3, 15, 2, 1, 17, 1, 1]
    assert texels.shape == (18, 4) and texels.dtype == np.float32


# ----------------------------------------------------------------- the Texture value

def _tex(**kw):
    kw.setdefault("levels", build_levels(np.full((4, 4, 3), 0.5)))
    return Texture(name=kw.pop("name", "t"), **kw)


def test_texture_is_frozen_read_only_and_equal_by_content():
    mine = np.full((1, 1, 4), 0.5, np.float32)
    t = Texture(name="mine", levels=(mine,), filter="nearest")
    mine[0, 0, 0] = 1.0                                     # the caller's array was copied
    assert t.levels[0][0, 0, 0] == 0.5
    levels = build_levels(np.zeros((2, 2)))
    assert Texture(name="kept", levels=levels).levels[0] is levels[0]   # read-only and owned: kept
    t = _tex(wrap_s="clamp_to_edge", wrap_t=33648)
    assert (t.wrap_s, t.wrap_t, t.n_levels, t.size, t.filter_code) == (33071, 33648, 3, (4, 4), 2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        t.filter = "nearest"
    with pytest.raises(ValueError, match="read-only"):
        t.levels[0][0, 0, 0] = 1.0
    assert t == _tex(name="other", wrap_s=33071, wrap_t="mirrored_repeat") and hash(t) == hash(_tex(
        wrap_s=33071, wrap_t=33648))
    assert t != _tex(wrap_s="repeat", wrap_t=33648)


@pytest.mark.parametrize("kw, message", [
    (dict(wrap_s=9729), r"wrap_s 9729 is not a glTF wrap mode; allowed: repeat \(10497\)"),
    (dict(filter="anisotropic"), "filter 'anisotropic' is unknown; allowed: nearest, bilinear, trilinear"),
    (dict(colour_space="rec709"), "colour_space 'rec709' is unknown"),
    (dict(role="normal", channels=1), "a normal map must be RGB"),
    (dict(role="normal", colour_space="srgb", channels=3), "a normal map holds linear values"),
    (dict(levels=(np.zeros((4, 4, 4)),), filter="bilinear"), "must be a .height, width, 4. float32 array"),
    (dict(levels=(np.zeros((4, 4, 4), np.float32), np.zeros((1, 1, 4), np.float32))), "not a pyramid"),
    (dict(levels=(np.zeros((4, 4, 4), np.float32),)), "a trilinear texture needs all 3 levels"),
    (dict(name=""), "texture name must be a non-empty string"),
])
def test_texture_validation_messages(kw, message):
    with pytest.raises(TextureError, match=message) as e:
        _tex(**kw)
    assert "\n" not in str(e.value)


def test_nan_texel_is_named():
    lv = list(build_levels(np.full((4, 4, 3), 0.5)))
    bad = lv[0].copy()
    bad[2, 3, 1] = np.nan
    with pytest.raises(TextureError, match=r"level 0 holds NaN at texel \(row 2, column 3\)"):
        Texture(name="t", levels=(bad, *lv[1:]))
    with pytest.raises(TextureError, match=r"pixel \(row 1, column 0\) is not finite"):
        tio.texture_from_image(np.where(np.arange(4)[:, None, None] == 1, np.inf, 0.5) * np.ones((4, 4, 3)),
                               name="t")


def test_texture_size_limit():
    with pytest.raises(TextureError, match=f"the largest allowed side is {MAX_TEXTURE_SIZE}"):
        Texture(name="wide", levels=(np.zeros((1, MAX_TEXTURE_SIZE + 1, 4), np.float32),), filter="nearest")


def test_gltf_sampler_values():
    assert [wrap_code(x) for x in ("repeat", "CLAMP_TO_EDGE", 33648)] == [10497, 33071, 33648]
    assert filter_from_gltf(9728) == "nearest" and filter_from_gltf(9985) == "trilinear"
    with pytest.raises(TextureError, match="minFilter 1234 is unknown"):
        filter_from_gltf(1234)


# ----------------------------------------------------------------- files

def _png8(path, arr):
    from PIL import Image

    Image.fromarray(arr).save(path)
    return path


def test_png8_colour_decodes_srgb_data_stays_linear(tmp_path):
    rng = np.random.default_rng(1)
    px = rng.integers(0, 256, (6, 5, 3), dtype=np.uint8)
    path = _png8(tmp_path / "a.png", px)
    colour = tio.load_texture(path)
    assert colour.name == "a.png" and colour.channels == 3 and colour.colour_space == "srgb"
    assert np.array_equal(colour.levels[0][..., :3], decode_srgb(px / 255.0).astype(np.float32))
    data = tio.load_texture(path, role="data")
    assert np.array_equal(data.levels[0][..., :3], (px / 255.0).astype(np.float32))
    assert np.all(data.levels[0][..., 3] == 1.0)


def test_png_grey_palette_and_rgba(tmp_path):
    from PIL import Image

    grey = tio.load_texture(_png8(tmp_path / "g.png", np.array([[0, 51], [102, 255]], np.uint8)), role="data")
    assert grey.channels == 1 and grey.levels[0][0, 1].tolist() == pytest.approx([0.2, 0.2, 0.2, 1.0])
    pal = Image.fromarray(np.array([[0, 1], [1, 0]], np.uint8), mode="P")
    pal.putpalette([255, 0, 0, 0, 0, 255] + [0] * 762)
    pal.save(tmp_path / "p.png")
    t = tio.load_texture(tmp_path / "p.png", role="data", filter="nearest")
    assert t.levels[0][0, 0].tolist() == [1, 0, 0, 1] and t.levels[0][0, 1].tolist() == [0, 0, 1, 1]
    rgba = np.zeros((2, 2, 4), np.uint8)
    rgba[..., 3] = 128
    t = tio.load_texture(_png8(tmp_path / "rgba.png", rgba), filter="bilinear")
    assert t.channels == 4 and t.levels[0][0, 0, 3] == np.float32(128 / 255)   # alpha linear


def test_png16_keeps_sixteen_bits(tmp_path):
    """Pillow would read a 16-bit RGB PNG as 8 bits; the loader reads all 16 (OpenCV)."""
    import cv2

    rng = np.random.default_rng(2)
    px = rng.integers(0, 65536, (5, 7, 3), dtype=np.uint16)
    cv2.imwrite(str(tmp_path / "n16.png"), px[..., ::-1])          # OpenCV writes BGR
    t = tio.load_texture(tmp_path / "n16.png", role="normal")
    assert tio.image_info(tmp_path / "n16.png")["bits"] == 16
    assert np.array_equal(t.levels[0][..., :3], (px / 65535.0).astype(np.float32))
    g = rng.integers(0, 65536, (3, 4), dtype=np.uint16)
    cv2.imwrite(str(tmp_path / "g16.png"), g)
    tg = tio.load_texture(tmp_path / "g16.png", role="data")
    assert tg.channels == 1 and np.array_equal(tg.levels[0][..., 0], (g / 65535.0).astype(np.float32))


def test_jpeg_by_its_bytes_whatever_the_suffix(tmp_path):
    from PIL import Image

    px = np.full((8, 8, 3), (200, 100, 50), np.uint8)
    Image.fromarray(px).save(tmp_path / "looks_like.png", format="JPEG", quality=95)
    assert tio.sniff_format(tmp_path / "looks_like.png") == "jpeg"
    t = tio.load_texture(tmp_path / "looks_like.png", role="data")
    assert np.allclose(t.levels[0][..., :3], px / 255.0, atol=3 / 255)     # JPEG is lossy


def test_exr_is_linear_float(tmp_path):
    import OpenEXR

    rgb = np.random.default_rng(3).uniform(0, 4, (4, 6, 3)).astype(np.float32)
    hdr = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    # contiguous channel arrays: the bindings read a strided view's buffer as if it were packed
    channels = {c: np.ascontiguousarray(rgb[..., i]) for i, c in enumerate("RGB")}
    OpenEXR.File(hdr, channels).write(str(tmp_path / "e.exr"))
    t = tio.load_texture(tmp_path / "e.exr")                     # a colour texture, but EXR: linear
    assert t.colour_space == "linear" and np.array_equal(t.levels[0][..., :3], rgb)
    with pytest.raises(TextureError, match="OpenEXR holds linear values"):
        tio.load_texture(tmp_path / "e.exr", colour_space="srgb")


@pytest.mark.parametrize("head, message", [
    (b"\xabKTX 20\xbb\r\n\x1a\n" + bytes(60), "KTX2 textures are not supported; convert it to PNG .* `ktx extract`"),
    (b"sB" + bytes(60), r"Basis Universal \(.basis\) textures are not supported; .*`basisu -unpack`"),
    (b"DDS " + bytes(60), "DDS textures are not supported"),
    (b"RIFF\0\0\0\0WEBPVP8 " + bytes(40), "WebP textures are not supported"),
    (b"hello, world" + bytes(20), "not a PNG, JPEG or OpenEXR file"),
])
def test_unsupported_formats_say_how_to_convert(tmp_path, head, message):
    path = tmp_path / "t.png"
    path.write_bytes(head)
    with pytest.raises(TextureError, match=message) as e:
        tio.load_texture(path)
    assert "\n" not in str(e.value) and str(path) in str(e.value)


def test_missing_file(tmp_path):
    with pytest.raises(TextureError, match="texture file not found"):
        tio.load_texture(tmp_path / "nope.png")


def _png_header(w, h, bits=8, ctype=2):
    import struct
    import zlib

    ihdr = struct.pack(">IIBBBBB", w, h, bits, ctype, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + b"IHDR" + ihdr
            + struct.pack(">I", zlib.crc32(b"IHDR" + ihdr)))


def test_too_large_is_refused_from_the_header(tmp_path, monkeypatch):
    """Only the header is read: a file claiming 20000 x 20000 texels (and holding none)
    fails on its size, and one that does not fit in memory fails before decoding."""
    big = tmp_path / "big.png"
    big.write_bytes(_png_header(20000, 20000))
    with pytest.raises(TextureError, match=f"20000 x 20000 texels; the largest allowed side is {MAX_TEXTURE_SIZE}"):
        tio.load_texture(big)
    ok = tmp_path / "ok.png"
    ok.write_bytes(_png_header(4096, 4096))
    monkeypatch.setattr(pbrviz.memory, "available_bytes", lambda: 2**20)          # a 1 MiB machine

    def never(*a, **k):
        raise AssertionError("decoded before the memory check")

    monkeypatch.setattr(tio, "_read_pillow", never)
    with pytest.raises(pbrviz.memory.MemoryLimitError, match=r"loading texture .*ok.png \(4096 x 4096\) needs"):
        tio.load_texture(ok)
    # the estimate: 8-bit samples, two float64 copies of them, two float64 RGBA working
    # levels, the float32 pyramid
    assert tio.load_bytes(4096, 4096, 3, 8) == 4096**2 * (3 + 2 * 3 * 8 + 2 * 32) + pyramid_bytes(4096, 4096)


def test_normal_map_must_be_rgb(tmp_path):
    path = _png8(tmp_path / "height.png", np.zeros((4, 4), np.uint8))
    with pytest.raises(TextureError, match="a normal map must be RGB .* got 1 .*height or roughness map"):
        tio.load_texture(path, role="normal")


# ----------------------------------------------------------------- procedural

def _lowbias32_ref(x: int) -> int:
    """Wellons' lowbias32 in plain Python integers (the C definition, mod 2^32)."""
    x &= 0xFFFFFFFF
    x ^= x >> 16
    x = (x * 0x7FEB352D) & 0xFFFFFFFF
    x ^= x >> 15
    x = (x * 0x846CA68B) & 0xFFFFFFFF
    x ^= x >> 16
    return x


def test_hash_is_lowbias32():
    xs = np.array([0, 1, 2, 12345, 0xFFFFFFFF, 0x9E3779B9], dtype=np.uint64)
    assert P._lowbias32(xs).tolist() == [_lowbias32_ref(int(x)) for x in xs]
    v = P._hash01(7, -3, 5)
    inner = _lowbias32_ref((-3 & 0xFFFFFFFF) ^ _lowbias32_ref(5 + 0x9E3779B9))
    assert float(v) == _lowbias32_ref(7 ^ inner) / 2**32


def test_procedural_maps_are_deterministic_and_tile():
    """The same call gives the same texels; across the wrap edge a map steps no more than
    between neighbours inside (it repeats seamlessly)."""
    for img in (P.value_noise(64, cells=4, octaves=3, seed=9), P.bricks(64)["height"],
                P.value_noise(64, cells=4, stretch=(4.0, 0.5), seed=2)):
        inside = max(np.abs(np.diff(img, axis=1)).max(), np.abs(np.diff(img, axis=0)).max())
        assert np.abs(img[:, 0] - img[:, -1]).max() <= inside + 1e-12
        assert np.abs(img[0, :] - img[-1, :]).max() <= inside + 1e-12
    assert np.array_equal(P.texture_set("wall", 32)["albedo"], P.texture_set("wall", 32)["albedo"])
    noise = P.value_noise(64, seed=1)
    assert 0.0 <= noise.min() and noise.max() <= 1.0 and noise.std() > 0.05
    assert not np.array_equal(noise, P.value_noise(64, seed=2))


def test_bricks_and_their_normal_map():
    """Running bond: 8 rows of 4 bricks, odd rows shifted by half a brick; the normal map of
    the bevels tilts away from the mortar (toward +x at a brick's left edge)."""
    b = P.bricks(128, rows=8, columns=4)
    assert len(np.unique(b["brick"])) == 32 and 0.05 < b["mortar"].mean() < 0.3
    n = P.height_to_normal_map(b["height"], scale=0.01) * 2 - 1
    row = 8                                             # inside brick row 0 (texel rows 0..15)
    left_edge = int(np.argmax(~b["mortar"][row, 1:])) + 1   # first brick texel after the joint at u = 0
    assert n[row, left_edge + 1, 0] < -0.05             # height rises to the right: normal leans left (-x)
    flat = P.height_to_normal_map(np.full((4, 4), 0.3))
    assert np.array_equal(flat, np.broadcast_to([0.5, 0.5, 1.0], (4, 4, 3)))


def test_texture_sets_load_with_their_roles():
    from pbrviz.data import __file__ as data_init

    root = Path(data_init).parent / "textures"
    for name in P.TEXTURE_SETS:
        albedo = tio.load_texture(root / name / "albedo.png")
        normal = tio.load_texture(root / name / "normal.png", role="normal")
        rough = tio.load_texture(root / name / "roughness.png", role="data")
        assert albedo.colour_space == "srgb" and albedo.size == (128, 128) and albedo.n_levels == 8
        assert normal.channels == 3 and rough.channels == 1
        # tangent-space normals point out of the surface: blue > 0.5 everywhere
        assert normal.levels[0][..., 2].min() > 0.5
    total = sum(p.stat().st_size for p in root.rglob("*.png"))
    assert total < 400_000, total


def test_make_textures_check(tmp_path):
    """--check passes on the shipped files, allows one level, and names a pixel moved by two
    and a missing file."""
    r = subprocess.run([sys.executable, str(TOOL), "--check"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "up to date (25 images)" in r.stdout, r.stdout + r.stderr
    copy = tmp_path / "textures"
    shutil.copytree(ROOT / "data" / "textures", copy)
    from PIL import Image

    path = copy / "gold" / "roughness.png"
    px = np.asarray(Image.open(path)).copy()
    step = 1 if px[3, 4] < 128 else -1
    original = int(px[3, 4])
    px[3, 4] = original + step
    Image.fromarray(px).save(path)
    r = subprocess.run([sys.executable, str(TOOL), "--check", "--out", str(copy)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stdout
    px[3, 4] = original + 2 * step
    Image.fromarray(px).save(path)
    (copy / "wall" / "ao.png").unlink()
    r = subprocess.run([sys.executable, str(TOOL), "--check", "--out", str(copy)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 1
    assert "gold/roughness.png: 1 pixels differ by up to" in r.stdout and "wall/ao.png: missing" in r.stdout
