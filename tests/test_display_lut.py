"""The display tables (kernels/display_lut.h, pbrviz.cl.display_lut): the bytes the
wide kernels look up are the bytes they compute, float for float.

Expected values: ``encode_u8`` -- the kernels' own computed display bytes
(display.cl's encode, then quantize8), what every frame wrote before the
tables; a float64 NumPy gamma curve as an independent anchor (within one
8-bit level: float32 rounding on the way); and whole frames rendered with
``PBRVIZ_DISPLAY_LUT=0`` (the kernels compute) on the same scenes.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("pyopencl")

import pbrviz  # noqa: E402
from pbrviz.cl import display_lut as dl  # noqa: E402
from pbrviz.scene import load_scene  # noqa: E402

#: the built-in displays, a linear one, a flatter and a steeper gamma (1/gamma 0.5 and 2)
CHOICES = [("gamma", 1 / 2.2), ("srgb", 1 / 2.2), ("gamma", 1.0), ("gamma", 1 / 1.8), ("gamma", 0.5),
           ("gamma", 2.0)]


@pytest.mark.parametrize("encoding, inv_gamma", CHOICES)
def test_looked_up_bytes_are_the_computed_ones(encoding, inv_gamma):
    # every float within 4096 ulps of each step, the specials, 2^18 random bit patterns
    r = dl.check_thresholds(encoding, inv_gamma)
    assert r["table"], f"no display table for {encoding} 1/gamma={inv_gamma}"
    assert r["mismatches"] == 0, r["first"]


@pytest.mark.parametrize("encoding, inv_gamma", CHOICES[:2])
def test_table_against_float64_and_numpy_reading(encoding, inv_gamma):
    lut = dl.display_lut(encoding, inv_gamma)
    x = np.linspace(0.0, 1.0, 200_001, dtype=np.float32)
    dev = dl.encode_u8_lut(x, encoding, inv_gamma, lut)
    x64 = x.astype(np.float64)
    if encoding == "srgb":  # IEC 61966-2-1
        y = np.where(x64 < 0.0031308, 12.92 * x64, 1.055 * x64 ** (1 / 2.4) - 0.055)
    else:
        y = x64 ** float(np.float32(inv_gamma))
    ref = np.rint(np.clip(y, 0, 1) * 255)
    assert np.max(np.abs(dev.astype(int) - ref)) <= 1
    assert np.mean(dev == ref) > 0.999          # a step off only within float32 rounding of a step
    # NumPy's reading of the table is the device's, outside the computed bands
    npb, band = dl.lut_bytes(x, lut)
    assert np.array_equal(npb[~band], dev[~band])
    assert np.array_equal(dl.lut_bytes(np.float32([np.nan, -0.0, -1.0, np.inf]), lut)[0], [0, 0, 0, 255])


def test_values_in_a_band_are_computed():
    # a table whose every word is wrong, but whose band covers every bucket from its
    # step on: those floats must come from encode_u8 itself (the kernels' slow branch)
    lut = dl.display_lut("gamma", 1 / 2.2).copy()
    lut[4:] = (lut[4:] & 0xFFFF0000) ^ (7 << 16)       # wrong bytes, every step at its bucket's start
    lut[4:-1] &= 0xFFFF0000
    lut[2] = 0x8000
    x = np.random.default_rng(1).random(1 << 16).astype(np.float32)
    x = x[x.view(np.int32) >> 15 >= int(lut[0])]        # inside the table's buckets
    assert np.array_equal(dl.encode_u8_lut(x, "gamma", 1 / 2.2, lut), dl.encode_u8(x, "gamma", 1 / 2.2))
    lut[2] = 0                                           # no band: the wrong bytes show
    assert not np.array_equal(dl.encode_u8_lut(x, "gamma", 1 / 2.2, lut), dl.encode_u8(x, "gamma", 1 / 2.2))


def test_no_table_where_two_steps_share_a_bucket():
    # gamma 0.1 (1/gamma 10): near 1 a step every 1/2550, five per 0.2 %-wide bucket
    assert dl.display_lut("gamma", 10.0) is None
    defines, arr = dl.display_lut_args({"ENCODING": "ENCODING_GAMMA"}, np.r_[np.zeros(10), 10.0])
    assert defines == {"DISPLAY_LUT": "0"} and arr.size == 4


def _scene(name, **display):
    s = load_scene(name)
    return dataclasses.replace(s, display=dataclasses.replace(s.display, **display))


#: (scene, model, display, path): the bench's frame; sRGB with its band through the G-buffer
#: path's shading kernel; a choice without a table; an environment's background and split sum
#: in the fused pass and through the G-buffer path's display kernel; sRGB with exposure, fused
FRAMES = [("spheres", "vtk", {}, "auto"),
          ("spheres", "learnopengl", {"encoding": "srgb", "tonemap": "aces"}, "gbuffer"),
          ("spheres", "filament", {"tonemap": "none", "gamma": 0.1}, "auto"),
          ("spheres-studio", None, {}, "auto"), ("spheres-studio", None, {}, "gbuffer"),
          ("spheres", "exact", {"encoding": "srgb", "tonemap": "reinhard", "exposure": 3.0}, "auto")]


@pytest.mark.parametrize("name, model, display, path", FRAMES)
def test_frames_same_bytes_with_and_without_tables(monkeypatch, name, model, display, path):
    scene = _scene(name, **display)
    kw = dict(model=model, size=(97, 64), path=path)
    a = pbrviz.render(scene, **kw)
    monkeypatch.setenv("PBRVIZ_DISPLAY_LUT", "0")
    b = pbrviz.render(scene, **kw)
    assert a.path == b.path and (path == "auto" or a.path == "gbuffer")   # auto: fused where it can
    assert np.array_equal(a.image, b.image) and np.array_equal(a.mask, b.mask)


def test_tables_kept_on_disk(monkeypatch, tmp_path):
    # expected: the table read back is the one made; a damaged file is made again
    monkeypatch.setenv("PBRVIZ_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(dl, "_tables", {})
    made = dl.display_lut("gamma", 1 / 1.8)
    files = list((tmp_path / "display").glob("lut-*.npy"))
    assert len(files) == 1 and np.array_equal(np.load(files[0]), made)
    calls = []
    monkeypatch.setattr(dl, "_build", lambda *a: calls.append(a) or made)
    monkeypatch.setattr(dl, "_tables", {})
    assert np.array_equal(dl.display_lut("gamma", 1 / 1.8), made) and calls == []   # read, not made
    files[0].write_bytes(b"not an array")
    monkeypatch.setattr(dl, "_tables", {})
    assert np.array_equal(dl.display_lut("gamma", 1 / 1.8), made) and len(calls) == 1
    assert np.array_equal(np.load(files[0]), made)
    # no table for the choice: stored as such, read back as None
    monkeypatch.setattr(dl, "_build", lambda *a: None)
    monkeypatch.setattr(dl, "_tables", {})
    assert dl.display_lut("gamma", 10.0) is None
    monkeypatch.setattr(dl, "_build", lambda *a: 1 / 0)
    monkeypatch.setattr(dl, "_tables", {})
    assert dl.display_lut("gamma", 10.0) is None
