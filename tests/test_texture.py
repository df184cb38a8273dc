"""kernels/texture.cl and kernels/uv.cl against their float64 twins, and known answers.

Every kernel input is generated in float32 and the same values, widened
exactly, go to the twin, so a difference is the kernel's float32 evaluation
error only; each tolerance below says what bounds that error. u = 2^-24 is the
unit roundoff of float32.

Known answers (each from its definition, not from the code): wrap modes at
the edges worked by hand from OpenGL 4.6 Table 8.20; sRGB decode values from
IEC 61966-2-1 (and colour-science as an outside implementation); a constant
texture reads back exactly at every level; a flat normal texel gives the
geometric normal; a normal map built from a sine height field matches that
surface's analytic normal; magnified reads are level 0; the ray-cone level of
detail of a plane seen head on is log2 of the texels across the pixel cone.
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pbrviz.texture import texture_np as T
from pbrviz.texture import uv_np as UV
from pbrviz.texture.mip import build_levels, pack_levels
from pbrviz.texture.procedural import height_to_normal_map
from pbrviz.texture.types import FILTER_CODES, WRAP_MODES

F32 = np.float32
U = 2.0**-24
N = 3000
MODES = tuple(WRAP_MODES.values())
REPEAT, CLAMP, MIRROR = WRAP_MODES["repeat"], WRAP_MODES["clamp_to_edge"], WRAP_MODES["mirrored_repeat"]


def cl(name, *args):
    from pbrviz.cl.texture import call_texture_function

    return call_texture_function(name, *args).astype(np.float64)


def _rng(tag: str):
    """A generator seeded by the test's tag (stable across runs and processes)."""
    return np.random.default_rng(zlib.crc32(tag.encode()))


def _unit(rng, n):
    v = rng.normal(size=(n, 3))
    return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(F32)


# ----------------------------------------------------------------- the kernel constants

def test_kernel_wrap_and_filter_numbers_are_the_python_ones():
    """texture.cl #defines the glTF enums and filter codes; pbrviz.texture.types holds them once for Python."""
    import re

    from pbrviz.kernel_source import kernel_dir

    src = (kernel_dir() / "texture.cl").read_text()
    defs = {m.group(1): int(m.group(2)) for m in re.finditer(r"#define TEXTURE_(\w+) (\d+)", src)}
    assert {f"WRAP_{k.upper()}": v for k, v in WRAP_MODES.items()} == \
        {k: v for k, v in defs.items() if k.startswith("WRAP_")}
    assert {f"FILTER_{k.upper()}": v for k, v in FILTER_CODES.items()} == \
        {k: v for k, v in defs.items() if k.startswith("FILTER_")}
    # glTF 2.0 sampler.schema.json: CLAMP_TO_EDGE 33071, MIRRORED_REPEAT 33648, REPEAT 10497
    assert (REPEAT, CLAMP, MIRROR) == (10497, 33071, 33648)


# ----------------------------------------------------------------- addressing: known answers

# an axis of 4 texels; i = -5 .. 8, worked by hand from OpenGL 4.6 Table 8.20
_I = list(range(-5, 9))
_WRAPPED = {
    REPEAT: [3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0],
    CLAMP: [0, 0, 0, 0, 0, 0, 1, 2, 3, 3, 3, 3, 3, 3],
    MIRROR: [3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0],
}


@pytest.mark.parametrize("mode", MODES)
def test_texel_wrap_by_hand(mode):
    assert T.texel_wrap(_I, 4, mode).tolist() == _WRAPPED[mode]
    assert cl("texel_wrap", np.array(_I, np.int32), 4, mode).astype(int).tolist() == _WRAPPED[mode]


def test_unknown_wrap_mode_raises_in_numpy_and_reads_nan_in_opencl():
    tex = np.ones((2, 2, 4), F32)
    with pytest.raises(ValueError, match="not a glTF wrap mode"):
        T.texture_bilinear(tex, 2, 2, 9729, REPEAT, 0.5, 0.5)
    assert cl("texel_wrap", np.array([0], np.int32), 2, 9729).tolist() == [-1]
    assert np.isnan(cl("texture_bilinear", tex, 2, 2, 9729, REPEAT, [0.5], [0.5])).all()
    lv = pack_levels(build_levels(np.ones((2, 2, 3))))
    assert np.isnan(cl("texture_sample", *lv, 2, REPEAT, REPEAT, 7, [0.5], [0.5], [0.0])).all()
    with pytest.raises(ValueError, match="filter code 7 is unknown"):
        T.texture_sample(*lv, 2, REPEAT, REPEAT, 7, 0.5, 0.5, 0.0)


# a 4 x 1 ramp 0, 1, 2, 3 (red); bilinear at u with x = 4u - 1/2 (texel centres at half-integers)
_RAMP = np.zeros((1, 4, 4), F32)
_RAMP[0, :, 0] = [0, 1, 2, 3]
_EDGES_U = [0.0, 1.0, -0.25, 1.25, 0.125, 0.875]
_EDGES = {   # x = -0.5, 3.5, -1.5, 4.5, 0, 3: the two texels and the weight, wrapped by hand
    REPEAT: [1.5, 1.5, 2.5, 0.5, 0.0, 3.0],
    CLAMP: [0.0, 3.0, 0.0, 3.0, 0.0, 3.0],
    MIRROR: [0.0, 3.0, 0.5, 2.5, 0.0, 3.0],
}


@pytest.mark.parametrize("mode", MODES)
def test_bilinear_wrap_at_the_edges(mode):
    u = np.array(_EDGES_U, F32)
    v = np.full_like(u, 0.5)
    assert T.texture_bilinear(_RAMP, 4, 1, mode, CLAMP, u, v)[:, 0].tolist() == _EDGES[mode]
    assert cl("texture_bilinear", _RAMP, 4, 1, mode, CLAMP, u, v)[:, 0].tolist() == _EDGES[mode]


def test_texel_centres_read_their_texel_exactly():
    """glTF / OpenGL convention: the centre of texel (r, c) is ((c + 0.5) / w, (r + 0.5) / h)
    (power-of-two sizes, so the centres are exact in float32 and the weights exactly 0)."""
    rng = _rng("centres")
    tex = rng.random((4, 8, 4)).astype(F32)
    r, c = np.meshgrid(np.arange(4), np.arange(8), indexing="ij")
    u = ((c + 0.5) / 8).astype(F32).ravel()
    v = ((r + 0.5) / 4).astype(F32).ravel()
    want = tex.reshape(-1, 4)
    for mode in MODES:
        assert np.array_equal(T.texture_bilinear(tex, 8, 4, mode, mode, u, v), want)
        assert np.array_equal(cl("texture_bilinear", tex, 8, 4, mode, mode, u, v), want)
        assert np.array_equal(T.texture_nearest(tex, 8, 4, mode, mode, u, v), want)
        assert np.array_equal(cl("texture_nearest", tex, 8, 4, mode, mode, u, v), want)


def test_non_finite_coordinates_read_texel_zero():
    tex = np.arange(16, dtype=F32).reshape(2, 2, 4)
    u = np.array([np.nan, np.inf, -np.inf], F32)
    for fn in ("texture_nearest", "texture_bilinear"):
        want = getattr(T, fn)(tex, 2, 2, REPEAT, REPEAT, np.zeros(3), np.zeros(3))
        assert np.array_equal(getattr(T, fn)(tex, 2, 2, REPEAT, REPEAT, u, u), want)
        assert np.array_equal(cl(fn, tex, 2, 2, REPEAT, REPEAT, u, u), want)


# ----------------------------------------------------------------- filtering: kernel vs twin

def _coords(rng, n, lo=-3.0, hi=4.0):
    return rng.uniform(lo, hi, n).astype(F32), rng.uniform(lo, hi, n).astype(F32)


def _bilinear_bound(u, v, w, h, spread):
    """|kernel - twin| of a bilinear read: x = u w - 1/2 carries <= 2u (|u| w + 1) of rounding
    (two operations), which moves the result by <= that times the largest texel step
    ``spread``; the three lerps add <= 8 u of the values (in [0, 1] here)."""
    return 2 * U * ((np.abs(u) * w + 1) + (np.abs(v) * h + 1)) * spread + 8 * U


@pytest.mark.parametrize("mode_s, mode_t", [(REPEAT, REPEAT), (CLAMP, MIRROR), (MIRROR, REPEAT)])
def test_bilinear_matches_twin(mode_s, mode_t):
    rng = _rng(f"bilinear{mode_s}{mode_t}")
    tex = rng.random((7, 13, 4)).astype(F32)
    u, v = _coords(rng, N)
    got = cl("texture_bilinear", tex, 13, 7, mode_s, mode_t, u, v)
    want = T.texture_bilinear(tex, 13, 7, mode_s, mode_t, u, v)
    bound = _bilinear_bound(u, v, 13, 7, 1.0)[:, None]
    assert np.all(np.abs(got - want) <= bound), np.max(np.abs(got - want) / bound)


def test_nearest_matches_twin_away_from_texel_edges():
    """Exact, except where u w lies within float32 rounding of a texel edge (left out:
    there the kernel's fl(u w) may round onto the next texel, a true tie of the two)."""
    rng = _rng("nearest")
    tex = rng.random((7, 13, 4)).astype(F32)
    u, v = _coords(rng, N)
    x, y = u.astype(np.float64) * 13, v.astype(np.float64) * 7
    far = (np.abs(x - np.rint(x)) > 4 * U * np.abs(x)) & (np.abs(y - np.rint(y)) > 4 * U * np.abs(y))
    assert far.mean() > 0.99
    for mode in MODES:
        got = cl("texture_nearest", tex, 13, 7, mode, mode, u, v)
        assert np.array_equal(got[far], T.texture_nearest(tex, 13, 7, mode, mode, u, v)[far])


def test_trilinear_and_sample_match_twin():
    """Per level the bilinear bound (level 0's, the widest); the level mix adds <= 4 u."""
    rng = _rng("trilinear")
    levels = build_levels(rng.random((19, 12, 3)))   # odd and even sizes: 12x19, 6x9, 3x4, 1x2, 1x1
    texels, table = pack_levels(levels)
    u, v = _coords(rng, N)
    lod = rng.uniform(-1.0, 5.5, N).astype(F32)
    lod[:40] = np.round(lod[:40])                    # on a level: one read
    bound = (_bilinear_bound(u, v, 12, 19, 1.0) + 4 * U)[:, None]
    for filt in FILTER_CODES.values():
        got = cl("texture_sample", texels, table, len(levels), REPEAT, MIRROR, filt, u, v, lod)
        want = T.texture_sample(texels, table, len(levels), REPEAT, MIRROR, filt, u, v, lod)
        if filt == FILTER_CODES["nearest"]:
            x, y = u.astype(np.float64) * 12, v.astype(np.float64) * 19
            far = (np.abs(x - np.rint(x)) > 4 * U * np.abs(x)) & (np.abs(y - np.rint(y)) > 4 * U * np.abs(y))
            assert np.array_equal(got[far], want[far])
        else:
            assert np.all(np.abs(got - want) <= bound), (filt, np.max(np.abs(got - want) / bound))
    got = cl("texture_trilinear", texels, table, len(levels), CLAMP, REPEAT, u, v, lod)
    want = T.texture_trilinear(texels, table, len(levels), CLAMP, REPEAT, u, v, lod)
    assert np.all(np.abs(got - want) <= bound)


# ----------------------------------------------------------------- filtering: known answers

def test_constant_texture_reads_the_constant_at_every_level():
    """a + (b - a) f with a = b is a exactly; the box filter of a constant is the constant
    (float64 sums rounded once to float32), for odd and even sizes."""
    c = np.array([0.3, 0.7, 0.11, 1.0], F32)
    levels = build_levels(np.broadcast_to(c[:3].astype(np.float64), (9, 14, 3)))
    for lv in levels:
        assert np.all(lv == c)
    texels, table = pack_levels(levels)
    rng = _rng("constant")
    u, v = _coords(rng, 500)
    lod = rng.uniform(-2, 6, 500).astype(F32)
    for mode in MODES:
        assert np.all(T.texture_trilinear(texels, table, len(levels), mode, mode, u, v, lod) == c)
        assert np.all(cl("texture_trilinear", texels, table, len(levels), mode, mode, u, v, lod) == c)


def test_magnification_reads_level_zero():
    """lod <= 0 (the pixel cone narrower than a texel) is level 0's bilinear read, exactly;
    lod past the last level is the 1 x 1 level (the mean)."""
    rng = _rng("magnify")
    levels = build_levels(rng.random((8, 8, 4)))
    texels, table = pack_levels(levels)
    u, v = _coords(rng, 400)
    level0 = T.texture_bilinear(levels[0], 8, 8, REPEAT, REPEAT, u, v)
    for lod in (-7.5, -0.001, 0.0, np.nan):
        got = T.texture_trilinear(texels, table, 4, REPEAT, REPEAT, u, v, np.full(400, lod, F32))
        assert np.array_equal(got, level0)
        got_cl = cl("texture_trilinear", texels, table, 4, REPEAT, REPEAT, u, v, np.full(400, lod, F32))
        assert np.array_equal(got_cl, cl("texture_bilinear", levels[0], 8, 8, REPEAT, REPEAT, u, v))
    for lod in (3.0, 9.0, np.inf):
        got = T.texture_trilinear(texels, table, 4, REPEAT, REPEAT, u, v, np.full(400, lod))
        assert np.allclose(got, levels[3][0, 0], rtol=0, atol=1e-7)


def test_trilinear_mixes_the_two_levels_by_the_fraction():
    levels = build_levels(np.arange(16.0).reshape(4, 4))   # level 0 ramps, level 1 2x2, level 2 the mean
    texels, table = pack_levels(levels)
    a = T.texture_bilinear(levels[1], 2, 2, CLAMP, CLAMP, 0.3, 0.6)
    b = T.texture_bilinear(levels[2], 1, 1, CLAMP, CLAMP, 0.3, 0.6)
    got = T.texture_trilinear(texels, table, 3, CLAMP, CLAMP, 0.3, 0.6, 1.25)
    assert np.allclose(got, a + 0.25 * (b - a), rtol=0, atol=1e-12)
    assert float(b[0]) == 7.5   # the mean of 0..15


@settings(max_examples=60, deadline=None)
@given(st.integers(-2**20, 2**20), st.integers(1, 64))
def test_wrap_properties(i, n):
    """Every mode lands in [0, n); repeat has period n, mirrored repeat period 2n and is
    symmetric about the left edge (-1 - i reads i); clamp leaves in-range indices alone."""
    for mode in MODES:
        assert 0 <= int(T.texel_wrap(i, n, mode)) < n
    assert T.texel_wrap(i + n, n, REPEAT) == T.texel_wrap(i, n, REPEAT)
    assert T.texel_wrap(i + 2 * n, n, MIRROR) == T.texel_wrap(i, n, MIRROR)
    assert T.texel_wrap(-1 - i, n, MIRROR) == T.texel_wrap(i, n, MIRROR)
    assert T.texel_wrap(i % n, n, CLAMP) == i % n


@settings(max_examples=60, deadline=None)
@given(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.sampled_from(MODES), st.integers(0, 2**31 - 1))
def test_bilinear_stays_within_the_texel_range(u, v, mode, seed):
    """A bilinear read is a convex combination of texels: inside [min, max] per channel."""
    tex = np.random.default_rng(seed).uniform(-2, 3, (3, 5, 4))
    got = T.texture_bilinear(tex, 5, 3, mode, mode, u, v)
    lo, hi = tex.reshape(-1, 4).min(0), tex.reshape(-1, 4).max(0)
    assert np.all(got >= lo - 1e-12) and np.all(got <= hi + 1e-12)


# ----------------------------------------------------------------- level of detail

def test_ray_cone_functions_match_twins():
    """atan / tan / log2: OpenCL's full-profile bounds are a few ulp each; the sums are
    bounded by 8 u times the sum of the magnitudes of their terms."""
    rng = _rng("cones")
    fov = rng.uniform(0.05, 2.5, N).astype(F32)
    h = rng.integers(16, 4096, N).astype(np.int32)
    got = cl("ray_cone_spread_angle", fov, h)
    want = T.ray_cone_spread_angle(fov, h)
    assert np.all(np.abs(got - want) <= 1e-6 * want)
    w0, g, t = (rng.uniform(0, 1e-2, N).astype(F32), rng.uniform(1e-4, 1e-2, N).astype(F32),
                rng.uniform(0.1, 100, N).astype(F32))
    assert np.all(np.abs(cl("ray_cone_width", w0, g, t) - T.ray_cone_width(w0, g, t))
                  <= 4 * U * T.ray_cone_width(w0, g, t))
    rho = 10 ** rng.uniform(-4, 2, N).astype(F32)
    d0 = cl("texture_lod_constant", rho, 512, 256)
    want = T.texture_lod_constant(rho, 512, 256)
    assert np.all(np.abs(d0 - want) <= 8 * U * (np.abs(want) + 1))
    width, cos = (10 ** rng.uniform(-5, 0, N)).astype(F32), rng.uniform(1e-3, 1, N).astype(F32)
    d0 = d0.astype(F32)
    got = cl("ray_cone_lod", d0, width, cos)
    want = T.ray_cone_lod(d0, width, cos)
    mag = np.abs(d0) + np.abs(np.log2(width)) + np.abs(np.log2(cos))
    assert np.all(np.abs(got - want) <= 8 * U * (mag + 1))


def test_triangle_uv_density_matches_twin():
    """Random, well-shaped triangles (no slivers: area >= 5 % of the longest edge squared):
    the edge differences and cross products stay within a few u."""
    rng = _rng("tri")
    p = rng.uniform(-2, 2, (N, 3, 3)).astype(F32)
    uv = rng.uniform(-1, 2, (N, 3, 2)).astype(F32)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    area = np.linalg.norm(np.cross(e1, e2), axis=1)
    edge = np.maximum(np.linalg.norm(e1, axis=1), np.linalg.norm(e2, axis=1))
    t1, t2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    uarea = np.abs(t1[:, 0] * t2[:, 1] - t2[:, 0] * t1[:, 1])
    ok = (area >= 0.05 * edge**2) & (uarea >= 0.05 * np.maximum(np.sum(t1**2, 1), np.sum(t2**2, 1)))
    args = [p[ok, 0], p[ok, 1], p[ok, 2], uv[ok, 0], uv[ok, 1], uv[ok, 2]]
    got, want = cl("triangle_uv_density", *args), T.triangle_uv_density(*args)
    assert np.all(np.abs(got / want - 1) <= 2e-5)


def test_lod_of_a_plane_seen_head_on():
    """A 256^2 texture repeating every 2 world units, a pixel cone of width W at the hit:
    W / 2 of the texture across the cone, 256 W / 2 texels, lambda = log2 of that;
    tilting the plane by 60 degrees stretches the footprint by 1 / cos = 2: one level more."""
    fov, height = np.radians(30.0), 480
    gamma = T.ray_cone_spread_angle(fov, height)
    t = 4.0 / (gamma * 128.0)                      # W = gamma t = 4 / 128 world units: 4 texels
    W = T.ray_cone_width(0.0, gamma, t)
    d0 = T.texture_lod_constant(UV.plane_uv_density(2.0), 256, 256)
    assert float(T.ray_cone_lod(d0, W, 1.0)) == pytest.approx(2.0, abs=1e-12)
    assert float(T.ray_cone_lod(d0, W, 0.5)) == pytest.approx(3.0, abs=1e-12)
    assert float(T.ray_cone_lod(d0, W, 0.0)) == np.inf                     # grazing: coarsest
    # the same plane as two triangles: the triangle route gives the same density
    rho = T.triangle_uv_density([0, 0, 0], [2, 0, 0], [0, 2, 0], [0, 1], [1, 1], [0, 0])
    assert float(rho) == UV.plane_uv_density(2.0)
    # the cone angle is one pixel's: 2 tan(fov / 2) / height to first order
    assert gamma == pytest.approx(2 * np.tan(fov / 2) / height, rel=1e-5)


# ----------------------------------------------------------------- sRGB

def test_decode_srgb_known_values():
    """IEC 61966-2-1: 0.5 -> ((0.5 + 0.055) / 1.055)^2.4 = 0.214041140482232...; the linear
    segment up to and including 0.04045. colour-science's eotf_sRGB as an outside
    implementation, except at the breakpoint: it switches at 12.92 * 0.0031308 =
    0.040449936 (the two branches differ there by 7e-7 relative)."""
    import colour

    c = np.array([0.0, 0.02, 0.04045, 0.5, 128 / 255, 1.0])
    want = np.array([0.0, 0.02 / 12.92, 0.04045 / 12.92, 0.21404114048223255, 0.21586050011389926, 1.0])
    assert np.allclose(T.decode_srgb(c), want, rtol=1e-15, atol=0)
    x = np.concatenate([np.linspace(0, 0.0404, 50), np.linspace(0.0405, 1, 200), np.arange(256) / 255])
    assert np.allclose(T.decode_srgb(x), colour.models.eotf_sRGB(x), rtol=1e-12, atol=1e-15)


def test_decode_srgb_matches_twin():
    """OpenCL's pow is within 16 ulp (full profile); with the division and the add:
    <= 20 u relative."""
    rng = _rng("srgb")
    c = np.concatenate([rng.random((N, 3)), np.arange(256)[:, None].repeat(3, 1) / 255]).astype(F32)
    got, want = cl("decode_srgb", c), T.decode_srgb(c)
    assert np.all(np.abs(got - want) <= 20 * U * want)


# ----------------------------------------------------------------- normals

def _texels_and_frames(rng, n):
    texel = rng.random((n, 3)).astype(F32)
    pre = 2 * texel.astype(np.float64) - 1
    normal = (_unit(rng, n) * rng.uniform(0.5, 2, (n, 1))).astype(F32)
    tangent = np.concatenate([rng.normal(size=(n, 3)), rng.choice([-1.0, 1.0], (n, 1))], 1).astype(F32)
    nn = normal / np.linalg.norm(normal, axis=1, keepdims=True)
    tperp = tangent[:, :3] - nn * np.sum(nn * tangent[:, :3], 1, keepdims=True)
    ok = (np.linalg.norm(pre, axis=1) > 0.25) & \
        (np.linalg.norm(tperp, axis=1) > 0.2 * np.linalg.norm(tangent[:, :3], axis=1))
    return texel[ok], normal[ok], tangent[ok]


def test_normal_decoding_matches_twin():
    """Unit vectors: |kernel - twin| <= 2e-6 per component where the decoded vector before
    normalising is >= 0.25 long and the tangent >= 0.2 off the normal (the normalisations
    and the Gram-Schmidt step divide rounding errors of ~4 u by those lengths)."""
    rng = _rng("normals")
    texel, normal, tangent = _texels_and_frames(rng, N)
    scale = rng.uniform(0.2, 2.0, len(texel)).astype(F32)
    assert np.all(np.abs(cl("decode_normal_texel", texel, scale) - T.decode_normal_texel(texel, scale)) <= 2e-6)
    n_ts = T.decode_normal_texel(texel, scale).astype(F32)
    assert np.all(np.abs(cl("tangent_to_world", n_ts, normal, tangent)
                         - T.tangent_to_world(n_ts, normal, tangent)) <= 4e-6)
    assert np.all(np.abs(cl("shading_normal_from_map", texel, scale, normal, tangent)
                         - T.shading_normal_from_map(texel, scale, normal, tangent)) <= 4e-6)


def test_flat_normal_texel_gives_the_geometric_normal():
    """(0.5, 0.5, 1) decodes to (0, 0, 1) exactly: the result is normalize(N), whatever T."""
    rng = _rng("flat")
    _, normal, tangent = _texels_and_frames(rng, 500)
    flat = np.broadcast_to(np.array([0.5, 0.5, 1.0], F32), normal.shape)
    want = normal / np.linalg.norm(normal.astype(np.float64), axis=1, keepdims=True)
    for scale in (0.0, 1.0, 3.0):
        assert np.allclose(T.shading_normal_from_map(flat, scale, normal, tangent), want, rtol=0, atol=1e-15)
        assert np.allclose(cl("shading_normal_from_map", flat, scale, normal, tangent), want, rtol=0, atol=3e-7)


def test_normal_texel_axes_follow_gltf():
    """glTF 3.9.3: red +1 tilts toward +x = T, green +1 toward +y = image up =
    cross(N, T) w; the handedness w flips only the green axis; scale multiplies x and y."""
    N_, Tg = [0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]
    s = np.sqrt(0.5)
    assert np.allclose(T.shading_normal_from_map([1.0, 0.5, 1.0], 1.0, N_, Tg), [s, 0, s])
    assert np.allclose(T.shading_normal_from_map([0.5, 1.0, 1.0], 1.0, N_, Tg), [0, s, s])
    assert np.allclose(T.shading_normal_from_map([0.5, 1.0, 1.0], 1.0, N_, [1, 0, 0, -1]), [0, -s, s])
    assert np.allclose(T.shading_normal_from_map([1.0, 0.5, 1.0], 0.5, N_, Tg), np.array([0.5, 0, 1]) / np.sqrt(1.25))
    # the degenerate cases keep the unperturbed normal
    assert T.decode_normal_texel([0.5, 0.5, 0.5], 1.0).tolist() == [0.0, 0.0, 1.0]
    assert T.tangent_to_world([s, 0, s], N_, [0.0, 0.0, 2.0, 1.0]).tolist() == [0.0, 0.0, 1.0]
    assert cl("tangent_to_world", np.array([[s, 0, s]], F32), [0.0, 0.0, 1.0],
              [0.0, 0.0, 2.0, 1.0]).tolist() == [[0.0, 0.0, 1.0]]


def _bump_error(n: int) -> float:
    """Largest angle (degrees) between the normal read from the normal map of the height
    field z = a sin(2 pi m u) sin(2 pi m v) (n^2 texels, m = 2 periods, slope amplitude
    a 2 pi m = 0.5) on a plane and the analytic normal of that surface."""
    m, amp = 2, 0.5 / (2 * np.pi * 2)
    c = (np.arange(n) + 0.5) / n
    uu, vv = np.meshgrid(c, c)
    k = 2 * np.pi * m
    normals = height_to_normal_map(amp * np.sin(k * uu) * np.sin(k * vv))
    tex = np.concatenate([normals, np.ones((n, n, 1))], -1)
    rng = _rng("bump")
    u, v = rng.random(4000), rng.random(4000)
    texel = T.texture_bilinear(tex, n, n, REPEAT, REPEAT, u, v)[:, :3]
    # the plane z = 0 with u along +x and image up (-v) along +y: N = z, T = x, w = +1
    got = T.shading_normal_from_map(texel, 1.0, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0])
    # world (x, y) = (u, -v): n = normalize(-dz/dx, -dz/dy, 1) = normalize(-dz/du, dz/dv, 1)
    dzdu = amp * k * np.cos(k * u) * np.sin(k * v)
    dzdv = amp * k * np.sin(k * u) * np.cos(k * v)
    want = np.stack([-dzdu, dzdv, np.ones_like(u)], -1)
    want /= np.linalg.norm(want, axis=1, keepdims=True)
    return float(np.degrees(np.max(np.arccos(np.clip(np.sum(got * want, 1), -1, 1)))))


def test_normal_map_of_a_sine_bump_matches_its_analytic_normal():
    """Central differences err by (k h)^2 / 6 in the slope, bilinear interpolation by about
    (k h)^2 / 8 (h = 1 texel, k h = 2 pi / 32 at 64 texels over 2 periods): a slope error of
    (1/6 + 1/8) 0.0386 = 1.1 % of the largest slope 0.5 sqrt(2), 0.45 degrees; halving the
    texel quarters it (second order)."""
    e64, e128 = _bump_error(64), _bump_error(128)
    assert e64 < 0.46, e64
    assert e64 / e128 > 3.5, (e64, e128)


# ----------------------------------------------------------------- metallic-roughness, ORM

def test_metallic_roughness_and_orm_unpack():
    """glTF 3.9.2: green = roughness, blue = metallic; 3.9.3: occlusion = 1 + s (red - 1)."""
    texel = [0.2, 0.4, 0.8, 0.5]
    assert T.unpack_metallic_roughness(texel, 1.0, 1.0).tolist() == [0.8, 0.4]
    assert T.unpack_metallic_roughness(texel, 0.5, 0.25).tolist() == [0.4, 0.1]
    assert T.unpack_orm(texel, 1.0, 1.0, 1.0).tolist() == pytest.approx([0.2, 0.4, 0.8])
    assert T.unpack_orm(texel, 0.0, 1.0, 1.0).tolist()[0] == 1.0          # strength 0: no occlusion
    rng = _rng("orm")
    t4 = rng.random((N, 4)).astype(F32)
    f = rng.random((3, N)).astype(F32)
    assert np.allclose(cl("unpack_metallic_roughness", t4, f[0], f[1]),
                       T.unpack_metallic_roughness(t4, f[0], f[1]), rtol=2 * U, atol=0)
    assert np.allclose(cl("unpack_orm", t4, f[0], f[1], f[2]), T.unpack_orm(t4, f[0], f[1], f[2]),
                       rtol=2 * U, atol=4 * U)


# ----------------------------------------------------------------- analytic uv and tangents

def _sphere_points(rng, n, center, radius, min_xy=0.1):
    d = _unit(rng, 4 * n).astype(np.float64)
    d = d[np.hypot(d[:, 0], d[:, 1]) >= min_xy][:n]
    return (np.asarray(center) + radius * d).astype(F32)


def test_sphere_and_plane_uv_match_twins():
    """Centres within 2, radii >= 0.5, |d_xy| >= 0.1 r: P - C carries <= 2 u 3 of rounding,
    atan2 a few ulp, so u and v (modulo 1) agree to 2e-6, tangents to 4e-6, densities to
    4e-6 relative; plane coordinates |P| <= 4 over scale >= 1: 1e-6."""
    rng = _rng("uv")
    c = np.array([0.3, -1.2, 0.8], F32)
    p = _sphere_points(rng, N, c, 1.7)
    got, want = cl("sphere_uv", p, c), UV.sphere_uv(p, c)
    du = np.abs(got[:, 0] - want[:, 0])
    assert np.all(np.minimum(du, 1 - du) <= 2e-6) and np.all(np.abs(got[:, 1] - want[:, 1]) <= 2e-6)
    assert np.all(np.abs(cl("sphere_tangent", p, c) - UV.sphere_tangent(p, c)) <= 4e-6)
    assert np.all(np.abs(cl("sphere_uv_density", p, c) / UV.sphere_uv_density(p, c) - 1) <= 4e-6)
    q = rng.uniform(-4, 4, (N, 3)).astype(F32)
    n_, a = np.array([0, 0, 1], F32), np.array([0, 1, 0], F32)
    scale = rng.uniform(1, 5, N).astype(F32)
    assert np.all(np.abs(cl("plane_uv", q, c, n_, a, scale) - UV.plane_uv(q, c, n_, a, scale)) <= 1e-6)
    assert np.array_equal(cl("plane_tangent", a), UV.plane_tangent(a))
    assert np.allclose(cl("plane_uv_density", scale), UV.plane_uv_density(scale), rtol=4 * U, atol=0)


def test_sphere_uv_matches_vtk_texture_map_to_sphere():
    """(u, v) are vtkTextureMapToSphere's (s, t) with PreventSeam off, through PyVista's
    texture_map_to_sphere (away from the seam and the poles, where VTK's acos-based
    formula loses digits)."""
    pv = pytest.importorskip("pyvista")
    rng = _rng("vtk sphere")
    c = np.array([0.5, -0.25, 1.0])
    p = _sphere_points(rng, 400, c, 2.0, min_xy=0.2).astype(np.float64)
    uv = UV.sphere_uv(p, c)
    keep = (uv[:, 0] > 1e-3) & (uv[:, 0] < 1 - 1e-3)
    poly = pv.PolyData(p[keep])
    st_ = np.asarray(poly.texture_map_to_sphere(center=tuple(c), prevent_seam=False).active_texture_coordinates)
    assert np.allclose(st_, uv[keep], rtol=0, atol=1e-7)   # VTK stores float32 coordinates


def test_plane_uv_matches_vtk_texture_map_to_plane():
    """VTK's (s, t) = (u, 1 - v) with origin at the corner point - h axis_u - h axis_v,
    point1 = origin + size axis_u, point2 = origin + size axis_v (a square of side size)."""
    pytest.importorskip("pyvista")
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk, vtk_to_numpy

    from pbrviz.render.visibility import plane_axes

    normal = np.array([0.3, -0.2, 0.9]) / np.linalg.norm([0.3, -0.2, 0.9])
    au, av = plane_axes(normal)
    centre, size = np.array([1.0, 2.0, -0.5]), 3.0
    rng = _rng("vtk plane")
    p = centre + rng.uniform(-1.5, 1.5, (300, 1)) * au + rng.uniform(-1.5, 1.5, (300, 1)) * av
    o = centre - 1.5 * au - 1.5 * av
    poly = vtk.vtkPolyData()
    pts = vtk.vtkPoints()
    pts.SetData(numpy_to_vtk(p))
    poly.SetPoints(pts)
    f = vtk.vtkTextureMapToPlane()
    f.SetInputData(poly)
    f.SetOrigin(*o)
    f.SetPoint1(*(o + size * au))
    f.SetPoint2(*(o + size * av))
    f.AutomaticPlaneGenerationOff()
    f.Update()
    st_ = vtk_to_numpy(f.GetOutput().GetPointData().GetTCoords())
    uv = UV.plane_uv(p, centre, normal, au, size)
    assert st_.dtype == np.float32                              # VTK stores float32 coordinates
    assert np.allclose(st_[:, 0], uv[:, 0], rtol=0, atol=1e-7)
    assert np.allclose(st_[:, 1], 1 - uv[:, 1], rtol=0, atol=1e-7)


def _surface_frame_checks(uv_of, p, tangent, normal, density):
    """T moves u forward and not v; B = cross(N, T) w moves v backward (image up); the
    density is the uv Jacobian's determinant over an orthonormal surface frame (first
    differences, step 1e-6: agreement to ~1e-5)."""
    eps = 1e-6
    T_, w = tangent[:, :3], tangent[:, 3:]
    B = np.cross(normal, T_) * w
    d_t = (uv_of(p + eps * T_) - uv_of(p - eps * T_)) / (2 * eps)
    d_b = (uv_of(p + eps * B) - uv_of(p - eps * B)) / (2 * eps)
    assert np.all(d_t[:, 0] > 0) and np.allclose(d_t[:, 1], 0, atol=1e-6)
    assert np.all(d_b[:, 1] < 0) and np.allclose(d_b[:, 0], 0, atol=1e-6)
    jac = np.abs(d_t[:, 0] * d_b[:, 1] - d_t[:, 1] * d_b[:, 0])
    assert np.allclose(jac, density, rtol=1e-5)


def test_sphere_tangent_is_du_and_handedness_points_up_the_image():
    rng = _rng("sphere frame")
    c = np.array([0.2, 0.1, -0.3])
    p = _sphere_points(rng, 300, c, 1.5).astype(np.float64)
    p = p[np.abs(UV.sphere_uv(p, c)[:, 0] - 0.5) < 0.45]        # off the seam
    n = (p - c) / 1.5
    _surface_frame_checks(lambda q: UV.sphere_uv(q, c), p, UV.sphere_tangent(p, c), n,
                          UV.sphere_uv_density(p, c))
    assert np.all(UV.sphere_tangent(p, c)[:, 3] == 1.0)
    # on the axis: the phi = 0 limit, +y; at (1, 0, 0) east is +y too
    assert UV.sphere_tangent([0.2, 0.1, 1.2], c).tolist() == [0.0, 1.0, 0.0, 1.0]


def test_plane_tangent_is_du_and_handedness_points_up_the_image():
    from pbrviz.render.visibility import plane_axes

    normal = np.array([-0.4, 0.5, 0.7]) / np.linalg.norm([-0.4, 0.5, 0.7])
    au, _ = plane_axes(normal)
    point = np.array([0.5, 0.0, 2.0])
    rng = _rng("plane frame")
    p = point + rng.uniform(-3, 3, (200, 3))
    p -= np.outer((p - point) @ normal, normal)                 # onto the plane
    tan = np.broadcast_to(UV.plane_tangent(au), (200, 4))
    _surface_frame_checks(lambda q: UV.plane_uv(q, point, normal, au, 2.5), p, tan,
                          np.broadcast_to(normal, (200, 3)), UV.plane_uv_density(2.5))


def test_sphere_uv_density_integrates_to_one():
    """The map covers the unit uv square once: the integral of rho over the sphere is 1
    (midpoint rule in theta, phi; the integrand rho dA is constant, so it is exact)."""
    r, nt, nphi = 1.3, 200, 64
    th = (np.arange(nt) + 0.5) * np.pi / nt
    ph = (np.arange(nphi) + 0.5) * 2 * np.pi / nphi
    TH, PH = np.meshgrid(th, ph, indexing="ij")
    p = r * np.stack([np.sin(TH) * np.cos(PH), np.sin(TH) * np.sin(PH), np.cos(TH)], -1)
    dA = r * r * np.sin(TH) * (np.pi / nt) * (2 * np.pi / nphi)
    assert np.sum(UV.sphere_uv_density(p, [0, 0, 0]) * dA) == pytest.approx(1.0, rel=1e-12)
