"""Float64 NumPy twins of the device functions of ``kernels/texture.cl``.

Same names, same arguments, same order of operations, each broadcasting over
leading axes: a ``float`` / ``int`` argument is an array of shape (...), a
``floatN`` one (..., N); a texel buffer ``texels`` is (N, 4) (or (H, W, 4),
read row-major) and ``levels`` the flat int table (offset, width, height) per
level, level 0 first (:func:`pbrviz.texture.mip.pack_levels` builds both).

Conventions (glTF 2.0 specification; OpenGL 4.6 core section 8.14 for the
texel arithmetic):

* (u, v) = (0, 0) is the top-left corner of the image, (1, 1) the
  bottom-right (glTF 3.8.3 "Images"); row 0 of ``texels`` is the top row;
* texel centres at ((col + 0.5) / width, (row + 0.5) / height): a bilinear
  read mixes columns floor(u w - 0.5) and +1 with weight frac(u w - 0.5)
  (OpenGL 8.14.2); a nearest read takes column floor(u w);
* wrap modes per axis on the integer texel index (glTF 3.8.4.3): REPEAT 10497,
  CLAMP_TO_EDGE 33071, MIRRORED_REPEAT 33648 (the WebGL enums glTF uses);
* trilinear is LINEAR_MIPMAP_LINEAR (glTF 3.8.4.2): bilinear in the two levels
  around the level of detail, mixed by its fraction, the level of detail
  clamped to [0, n_levels - 1] (NaN reads level 0);
* level of detail from ray cones (Akenine-Moeller, Nilsson, Andersson,
  Barre-Brisebois, Toth, Karras, "Texture Level of Detail Strategies for
  Real-Time Ray Tracing", Ray Tracing Gems, 2019, ch. 20):
  lambda = Delta_0 + log2|W| - log2|n.d| with Delta_0 = 0.5 log2(t_a / p_a),
  t_a / p_a = w h rho, rho the uv area per world area.

Unlike the kernel, which has no way to raise, an unknown wrap mode or filter
raises ValueError here (the kernel reads NaN for it).

Examples
--------
>>> import numpy as np
>>> tex = np.zeros((2, 2, 4)); tex[0, 1] = 1.0          # one white texel, top right
>>> texture_bilinear(tex, 2, 2, 10497, 10497, 0.5, 0.5)   # the centre: a quarter of it
array([0.25, 0.25, 0.25, 0.25])
>>> float(decode_srgb([0.5, 0.5, 0.5])[0])
0.21404114048223255
"""

from __future__ import annotations

import numpy as np

from .types import FILTER_CODES, WRAP_MODES

__all__ = ["texel_wrap", "texel_fetch", "texture_nearest", "texture_bilinear", "texture_trilinear",
           "texture_sample", "ray_cone_spread_angle", "ray_cone_width", "triangle_uv_density",
           "texture_lod_constant", "ray_cone_lod", "decode_srgb", "decode_normal_texel",
           "tangent_to_world", "shading_normal_from_map", "unpack_metallic_roughness", "unpack_orm"]

REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT = WRAP_MODES["repeat"], WRAP_MODES["clamp_to_edge"], \
    WRAP_MODES["mirrored_repeat"]
_COORD_MAX = 2.0**24   # as the kernel: past 2^24 a float32 has no fraction left


def _a(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def _dot(a, b) -> np.ndarray:
    return np.sum(a * b, axis=-1)


def _normalize(v) -> np.ndarray:
    return v / np.sqrt(_dot(v, v))[..., None]


def _mode(mode) -> int:
    m = int(mode)
    if m not in (REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT):
        raise ValueError(f"wrap mode {m} is not a glTF wrap mode; allowed: 10497 (repeat), "
                         "33071 (clamp_to_edge), 33648 (mirrored_repeat)")
    return m


# ------------------------------------------------------------------ addressing

def texel_wrap(i, n, mode):
    """Texel index ``i`` (any integers) of an axis of ``n`` >= 1 texels under ``mode``.

    Repeat: i mod n; clamp-to-edge: clamp(i, 0, n - 1); mirrored repeat:
    (n - 1) - mirror((i mod 2n) - n), mirror(a) = a if a >= 0 else -(1 + a)
    (OpenGL 4.6 Table 8.20).

    Examples
    --------
    >>> texel_wrap([-2, -1, 0, 3, 4, 5], 4, 10497).tolist()      # repeat
    [2, 3, 0, 3, 0, 1]
    >>> texel_wrap([-2, -1, 0, 3, 4, 5], 4, 33071).tolist()      # clamp to edge
    [0, 0, 0, 3, 3, 3]
    >>> texel_wrap([-2, -1, 0, 3, 4, 5], 4, 33648).tolist()      # mirrored repeat
    [1, 0, 0, 3, 3, 2]
    """
    i = np.asarray(i, dtype=np.int64)
    n = np.asarray(n, dtype=np.int64)
    m = _mode(mode)
    if m == REPEAT:
        return np.mod(i, n)              # NumPy's mod is already non-negative for n > 0
    if m == CLAMP_TO_EDGE:
        return np.clip(i, 0, n - 1)
    a = np.mod(i, 2 * n) - n
    return (n - 1) - np.where(a >= 0, a, -(1 + a))


def _rows(texels) -> np.ndarray:
    t = _a(texels)
    return t.reshape(-1, t.shape[-1])


def texel_fetch(texels, width, height, wrap_s, wrap_t, x, y):
    """The texel (..., 4) at column ``x``, row ``y`` (any integers), wrapped per axis.

    Examples
    --------
    >>> import numpy as np
    >>> tex = np.arange(16.0).reshape(4, 4)   # a 2 x 2 texture, texel i holds 4i .. 4i + 3
    >>> texel_fetch(tex, 2, 2, 10497, 10497, 3, 0).tolist()   # column 3 repeats to column 1
    [4.0, 5.0, 6.0, 7.0]
    >>> texel_fetch(tex, 2, 2, 33071, 33071, -5, 9).tolist()  # clamped: column 0, row 1
    [8.0, 9.0, 10.0, 11.0]
    """
    col = texel_wrap(x, width, wrap_s)
    row = texel_wrap(y, height, wrap_t)
    return _rows(texels)[row * int(width) + col]


def _texel_coord(u, n, shift):
    u = _a(u)
    u = np.where(np.isfinite(u), u, 0.0)   # a NaN / infinite coordinate reads texel 0, as the kernel
    return np.clip(u * float(n) - shift, -_COORD_MAX, _COORD_MAX)


# ------------------------------------------------------------------ filtering

def texture_nearest(texels, width, height, wrap_s, wrap_t, u, v):
    """The texel (..., 4) whose area holds (u, v): column floor(u w), row floor(v h), wrapped.

    Examples
    --------
    >>> import numpy as np
    >>> ramp = np.zeros((4, 4)); ramp[:, 0] = [0.0, 1.0, 2.0, 3.0]   # 4 x 1, red = column
    >>> texture_nearest(ramp, 4, 1, 10497, 10497, [0.1, 0.6, 1.3], 0.5)[:, 0].tolist()
    [0.0, 2.0, 1.0]
    """
    x = np.floor(_texel_coord(u, width, 0.0)).astype(np.int64)
    y = np.floor(_texel_coord(v, height, 0.0)).astype(np.int64)
    return texel_fetch(texels, width, height, wrap_s, wrap_t, x, y)


def texture_bilinear(texels, width, height, wrap_s, wrap_t, u, v):
    """Bilinear read (..., 4) of one level at (u, v): texel centres at half-integers.

    Examples
    --------
    >>> import numpy as np
    >>> ramp = np.zeros((1, 4, 4)); ramp[0, :, 0] = [0.0, 1.0, 2.0, 3.0]
    >>> float(texture_bilinear(ramp, 4, 1, 33071, 33071, 0.5, 0.5)[0])   # between texels 1 and 2
    1.5
    >>> float(texture_bilinear(ramp, 4, 1, 33071, 33071, 0.01, 0.5)[0])  # clamped at the edge
    0.0
    """
    x = _texel_coord(u, width, 0.5)
    y = _texel_coord(v, height, 0.5)
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    i, j = x0.astype(np.int64), y0.astype(np.int64)
    t00 = texel_fetch(texels, width, height, wrap_s, wrap_t, i, j)
    t10 = texel_fetch(texels, width, height, wrap_s, wrap_t, i + 1, j)
    t01 = texel_fetch(texels, width, height, wrap_s, wrap_t, i, j + 1)
    t11 = texel_fetch(texels, width, height, wrap_s, wrap_t, i + 1, j + 1)
    top = t00 + (t10 - t00) * fx
    bot = t01 + (t11 - t01) * fx
    return top + (bot - top) * fy


def _level(texels, levels, k):
    """(texels of level k, width, height) for integer arrays k."""
    lv = np.asarray(levels, dtype=np.int64).reshape(-1, 3)
    return lv[k, 0], lv[k, 1], lv[k, 2]


def _bilinear_levels(texels, levels, k, wrap_s, wrap_t, u, v):
    """texture_bilinear of level k (an array, one level per sample)."""
    rows = _rows(texels)
    k = np.asarray(k, dtype=np.int64)
    u, v, k = np.broadcast_arrays(_a(u), _a(v), k)
    out = np.empty(u.shape + (rows.shape[-1],))
    for level in np.unique(k):
        off, w, h = _level(texels, levels, level)
        sel = k == level
        out[sel] = texture_bilinear(rows[off:off + w * h], w, h, wrap_s, wrap_t, u[sel], v[sel])
    return out


def texture_trilinear(texels, levels, n_levels, wrap_s, wrap_t, u, v, lod):
    """Trilinear read (..., 4) of a pyramid at level of detail ``lod``.

    ``lod`` is clamped to [0, n_levels - 1] (NaN -> 0, as ``fmax`` in the
    kernel: a footprint without information reads level 0); at an integer
    level -- magnification (lod <= 0) included -- one bilinear read, else the
    two levels around it mixed by the fraction.

    Examples
    --------
    >>> import numpy as np
    >>> tex = np.zeros((5, 4)); tex[4] = 1.0     # level 0: 2 x 2 of zeros; level 1: 1 x 1 one
    >>> levels = [[0, 2, 2], [4, 1, 1]]          # (offset, width, height) per level
    >>> texture_trilinear(tex, levels, 2, 10497, 10497, 0.5, 0.5, [0.0, 0.25, 1.0, 7.0])[:, 0].tolist()
    [0.0, 0.25, 1.0, 1.0]
    """
    l = np.fmin(np.fmax(_a(lod), 0.0), float(int(n_levels) - 1))
    l0 = np.floor(l)
    f = l - l0
    k = l0.astype(np.int64)
    u, v, f, k = np.broadcast_arrays(_a(u), _a(v), f, k)
    a = _bilinear_levels(texels, levels, k, wrap_s, wrap_t, u, v)
    on_level = f == 0.0
    k1 = np.where(on_level, k, k + 1)   # no second read on a level (the kernel returns early)
    b = _bilinear_levels(texels, levels, k1, wrap_s, wrap_t, u, v)
    return np.where(on_level[..., None], a, a + (b - a) * f[..., None])


def texture_sample(texels, levels, n_levels, wrap_s, wrap_t, filter, u, v, lod):
    """One read (..., 4) with the texture's filter code (:data:`pbrviz.texture.types.FILTER_CODES`):
    nearest or bilinear read level 0, trilinear reads the pyramid at ``lod``.

    Examples
    --------
    >>> import numpy as np
    >>> tex = np.zeros((5, 4)); tex[4] = 1.0     # level 0: 2 x 2 of zeros; level 1: 1 x 1 one
    >>> levels = [0, 2, 2, 4, 1, 1]              # (offset, width, height) per level, flat
    >>> [float(texture_sample(tex, levels, 2, 10497, 10497, FILTER_CODES[f], 0.5, 0.5, 0.5)[0])
    ...  for f in ("nearest", "bilinear", "trilinear")]   # only trilinear reads level 1
    [0.0, 0.0, 0.5]
    """
    code = int(filter)
    off, w, h = (int(x) for x in np.asarray(levels, dtype=np.int64)[:3])
    rows = _rows(texels)
    if code == FILTER_CODES["trilinear"]:
        return texture_trilinear(texels, levels, n_levels, wrap_s, wrap_t, u, v, lod)
    if code == FILTER_CODES["bilinear"]:
        return texture_bilinear(rows[off:off + w * h], w, h, wrap_s, wrap_t, u, v)
    if code == FILTER_CODES["nearest"]:
        return texture_nearest(rows[off:off + w * h], w, h, wrap_s, wrap_t, u, v)
    raise ValueError(f"filter code {code} is unknown; allowed: "
                     + ", ".join(f"{c} ({n})" for n, c in FILTER_CODES.items()))


# ------------------------------------------------------------------ level of detail

def ray_cone_spread_angle(fov_y, height):
    """Spread angle of a primary ray cone: atan(2 tan(fov_y / 2) / height), fov_y in radians.

    Examples
    --------
    >>> import numpy as np
    >>> round(float(ray_cone_spread_angle(np.pi / 2, 1000)), 12)   # 90 degrees over 1000 rows
    0.001999997333
    """
    return np.arctan(2.0 * np.tan(0.5 * _a(fov_y)) / _a(height))


def ray_cone_width(width, spread_angle, t):
    """The cone's width after travelling ``t``: W = W_0 + gamma t.

    Examples
    --------
    >>> float(ray_cone_width(0.0, 0.002, 10.0))   # a pinhole's cone: 0 + 0.002 * 10
    0.02
    """
    return _a(width) + _a(spread_angle) * _a(t)


def triangle_uv_density(p0, p1, p2, uv0, uv1, uv2):
    """uv area per world area of triangles, |uv cross| / |position cross| (= t_a / (p_a w h)).

    A degenerate triangle (zero world area) gives inf: the coarsest level.

    Examples
    --------
    >>> float(triangle_uv_density([0, 0, 0], [2, 0, 0], [0, 2, 0], [0, 0], [1, 0], [0, 1]))
    0.25
    """
    a = _a(uv1) - _a(uv0)
    b = _a(uv2) - _a(uv0)
    ta = np.abs(a[..., 0] * b[..., 1] - b[..., 0] * a[..., 1])
    pa = np.linalg.norm(np.cross(_a(p1) - _a(p0), _a(p2) - _a(p0)), axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return ta / pa


def texture_lod_constant(uv_density, width, height):
    """Delta_0 = 0.5 log2(rho w h) of a surface of uv density rho, for a width x height level 0.

    Examples
    --------
    >>> float(texture_lod_constant(0.25, 256, 256))   # 0.5 log2(2^14)
    7.0
    """
    with np.errstate(divide="ignore"):
        return 0.5 * np.log2(_a(uv_density) * float(width) * float(height))


def ray_cone_lod(lod_constant, cone_width, cos_theta):
    """lambda = Delta_0 + log2|W| - log2|cos theta| (grazing gives +inf: the coarsest level).

    Examples
    --------
    >>> # a 256^2 texture over a 2 x 2 plane, a cone 1/32 wide, head on: 4 texels per width
    >>> float(ray_cone_lod(texture_lod_constant(0.25, 256, 256), 1 / 32, 1.0))
    2.0
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return _a(lod_constant) + np.log2(np.abs(_a(cone_width))) - np.log2(np.abs(_a(cos_theta)))


# ------------------------------------------------------------------ decoding

def decode_srgb(c):
    """IEC 61966-2-1 sRGB decode per channel: c <= 0.04045 -> c / 12.92, else ((c + 0.055) / 1.055)^2.4.

    Examples
    --------
    >>> decode_srgb([0.0, 0.04045, 1.0]).tolist()
    [0.0, 0.0031308049535603713, 1.0]
    """
    c = _a(c)
    with np.errstate(invalid="ignore"):
        return np.where(c <= 0.04045, c / 12.92, np.power((c + 0.055) / 1.055, 2.4))


def decode_normal_texel(texel, normal_scale):
    """Tangent-space normal (..., 3) of a normal-texture texel: normalize((2c - 1) (s, s, 1)).

    +x is right and +y up in the image, +z out of the surface (glTF 3.9.3); a
    zero vector has no direction and gives the unperturbed (0, 0, 1).

    Examples
    --------
    >>> decode_normal_texel([0.5, 0.5, 1.0], 1.0).tolist()
    [0.0, 0.0, 1.0]
    """
    s = _a(normal_scale)[..., None]
    n = (_a(texel) * 2.0 - 1.0) * np.concatenate(np.broadcast_arrays(s, s, np.ones_like(s)), -1)
    n2 = _dot(n, n)
    ok = n2 > 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = n / np.sqrt(n2)[..., None]
    return np.where(ok[..., None], unit, np.array([0.0, 0.0, 1.0]))


def tangent_to_world(n_ts, normal, tangent):
    """World normal (..., 3) of tangent-space ``n_ts`` in the frame (T, B, N).

    N = normalize(normal); T = tangent.xyz made orthogonal to N and normalised;
    B = cross(N, T) w, w the sign of tangent.w (0 counts as +1; glTF 3.7.2.1:
    bitangent = cross(normal, tangent.xyz) * tangent.w); result
    normalize(T x + B y + N z). A tangent along the normal spans no tangent
    plane and gives N.

    Examples
    --------
    >>> # tangent-space +x is the tangent; a negative w flips the bitangent
    >>> tangent_to_world([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]).tolist()
    [1.0, 0.0, 0.0]
    >>> tangent_to_world([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0, -1.0]).tolist()
    [0.0, -1.0, 0.0]
    """
    n_ts, tangent = _a(n_ts), _a(tangent)
    N = _normalize(_a(normal))
    t = tangent[..., :3]
    T = t - N * _dot(N, t)[..., None]
    t2 = _dot(T, T)
    ok = t2 > 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        T = T / np.sqrt(t2)[..., None]
    w = np.where(tangent[..., 3] < 0.0, -1.0, 1.0)[..., None]
    B = np.cross(N, T) * w
    n = T * n_ts[..., 0:1] + B * n_ts[..., 1:2] + N * n_ts[..., 2:3]
    with np.errstate(invalid="ignore", divide="ignore"):
        n = _normalize(n)
    return np.where(ok[..., None], n, N)


def shading_normal_from_map(texel, normal_scale, normal, tangent):
    """The shading normal (..., 3) of a normal-texture texel: decode_normal_texel, then tangent_to_world.

    Examples
    --------
    >>> # a flat texel leaves the geometric normal as it is
    >>> shading_normal_from_map([0.5, 0.5, 1.0], 1.0, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]).tolist()
    [0.0, 0.0, 1.0]
    """
    return tangent_to_world(decode_normal_texel(texel, normal_scale), normal, tangent)


def unpack_metallic_roughness(texel, metallic_factor, roughness_factor):
    """(metallic, roughness) (..., 2) of a glTF metallicRoughnessTexture texel: blue, green, times the factors.

    Examples
    --------
    >>> unpack_metallic_roughness([1.0, 0.5, 0.25, 1.0], 1.0, 0.5).tolist()   # (0.25 * 1, 0.5 * 0.5)
    [0.25, 0.25]
    """
    t = _a(texel)
    return np.stack(np.broadcast_arrays(t[..., 2] * _a(metallic_factor), t[..., 1] * _a(roughness_factor)), -1)


def unpack_orm(texel, occlusion_strength, roughness_factor, metallic_factor):
    """(occlusion, roughness, metallic) (..., 3) of an ORM texel (red, green, blue).

    occlusion = 1 + strength (red - 1) (glTF 3.9.3); roughness and metallic times their factors.

    Examples
    --------
    >>> unpack_orm([0.5, 0.25, 1.0, 1.0], 0.5, 1.0, 1.0).tolist()
    [0.75, 0.25, 1.0]
    """
    t = _a(texel)
    occ = 1.0 + _a(occlusion_strength) * (t[..., 0] - 1.0)
    return np.stack(np.broadcast_arrays(occ, t[..., 1] * _a(roughness_factor), t[..., 2] * _a(metallic_factor)), -1)
