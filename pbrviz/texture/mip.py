"""Mip pyramids: box-filtered levels down to 1 x 1, and their packing into one buffer.

Each level halves the one before per axis, max(1, floor(n / 2)) (the OpenGL /
glTF level sizes), and each of its texels is the exact area average (a box
filter) of the texels of the level before that its footprint covers:

* an even axis: texels 2i and 2i + 1, weights 1/2, 1/2 (the 2 x 2 box);
* an odd axis n = 2m + 1 (m = n // 2 texels out, each covering n / m > 2
  input texels): texels 2i, 2i + 1, 2i + 2 with weights (m - i) / n, m / n,
  (i + 1) / n -- the overlaps of [i n/m, (i + 1) n/m) with the input texels
  over n/m (a 3-tap polyphase box), so no column or row is dropped and every
  level has the mean of level 0;
* an axis of 1 stays 1.

Axes are filtered one after the other (the box is separable). The input is
linear (an sRGB file is decoded first, :mod:`pbrviz.texture.io`), so colour
textures average light; alpha is averaged as it is (straight, not
premultiplied). Normal maps average their encoded vectors, which the sampler
renormalises after filtering. Levels are computed in float64 from the float64
level before, and each is rounded to float32 once.

Examples
--------
>>> import numpy as np
>>> levels = build_levels(np.arange(9.0).reshape(3, 3, 1))
>>> [lv.shape for lv in levels]
[(3, 3, 4), (1, 1, 4)]
>>> float(levels[1][0, 0, 0])       # the mean of 0..8: no row or column dropped
4.0
"""

from __future__ import annotations

import numpy as np

from .types import level_sizes

__all__ = ["to_rgba", "downsample", "build_levels", "pack_levels"]


def to_rgba(image) -> np.ndarray:
    """(H, W, 4) float64 of an (H, W), (H, W, 1), (H, W, 2), (H, W, 3) or (H, W, 4) image.

    Grey goes to R, G and B (so any channel reads it); missing alpha is 1.

    Examples
    --------
    >>> to_rgba([[0.25]]).tolist()                 # grey: R = G = B, alpha 1
    [[[0.25, 0.25, 0.25, 1.0]]]
    >>> to_rgba([[[0.25, 0.5]]]).tolist()          # grey + alpha keeps its alpha
    [[[0.25, 0.25, 0.25, 0.5]]]
    """
    a = np.asarray(image, dtype=np.float64)
    if a.ndim == 2:
        a = a[..., None]
    if a.ndim != 3 or a.shape[2] not in (1, 2, 3, 4):
        raise ValueError(f"an image must be (H, W) or (H, W, C) with C in 1..4, got shape {a.shape}")
    c = a.shape[2]
    one = np.ones(a.shape[:2] + (1,))
    if c == 1:
        return np.concatenate([a, a, a, one], -1)
    if c == 2:
        return np.concatenate([a[..., :1]] * 3 + [a[..., 1:]], -1)
    if c == 3:
        return np.concatenate([a, one], -1)
    return a.copy()


def _down_axis(a: np.ndarray, axis: int) -> np.ndarray:
    n = a.shape[axis]
    if n == 1:
        return a
    m = n // 2
    x = np.moveaxis(a, axis, 0)
    if n % 2 == 0:
        out = (x[0::2] + x[1::2]) * 0.5
    else:
        i = np.arange(m, dtype=np.float64).reshape((m,) + (1,) * (x.ndim - 1))
        out = ((m - i) / n) * x[0:2 * m:2] + (m / n) * x[1:2 * m + 1:2] + ((i + 1) / n) * x[2::2]
    return np.moveaxis(out, 0, axis)


def downsample(level) -> np.ndarray:
    """The next level (float64) of an (H, W, C) level: the box filter above, columns then rows.

    Examples
    --------
    >>> import numpy as np
    >>> downsample(np.array([[[1.0], [2.0], [3.0], [4.0]]]))[..., 0].tolist()
    [[1.5, 3.5]]
    >>> downsample(np.array([[[0.0], [3.0], [6.0]]]))[..., 0].tolist()   # odd: one texel, the mean
    [[3.0]]
    """
    return _down_axis(_down_axis(np.asarray(level, dtype=np.float64), 1), 0)


def build_levels(image, *, n_levels: int | None = None) -> tuple[np.ndarray, ...]:
    """The float32 RGBA pyramid of a linear image, level 0 first, down to 1 x 1.

    Parameters
    ----------
    image : array_like
        (H, W) or (H, W, C), C in 1..4, linear values (see :func:`to_rgba`).
    n_levels : int, optional
        Stop after this many levels (1: level 0 only, for nearest / bilinear
        textures); default all of them.

    Returns
    -------
    tuple of numpy.ndarray
        (H_k, W_k, 4) float32 levels, read-only.

    Examples
    --------
    >>> levels = build_levels(np.ones((4, 8)))       # grey (H, W): RGB = grey, alpha 1
    >>> [lv.shape for lv in levels]                  # down to 1 x 1, each RGBA float32
    [(4, 8, 4), (2, 4, 4), (1, 2, 4), (1, 1, 4)]
    >>> levels[-1][0, 0].tolist(), levels[0].flags.writeable   # a box filter keeps a constant
    ([1.0, 1.0, 1.0, 1.0], False)
    >>> len(build_levels(np.ones((4, 8)), n_levels=1))
    1
    """
    level = to_rgba(image)
    sizes = level_sizes(level.shape[1], level.shape[0])
    count = len(sizes) if n_levels is None else max(1, min(int(n_levels), len(sizes)))
    out = [_frozen32(level)]
    for _ in range(count - 1):
        level = downsample(level)
        out.append(_frozen32(level))
    return tuple(out)


def _frozen32(level: np.ndarray) -> np.ndarray:
    """A new read-only float32 copy (no other view of it exists, so a Texture can keep it
    without copying again)."""
    a = level.astype(np.float32)
    a.flags.writeable = False
    return a


def pack_levels(levels) -> tuple[np.ndarray, np.ndarray]:
    """(texels, table): every level's texels one after another as (N, 4) float32, and
    the int32 table (offset in texels, width, height) per level that kernels/texture.cl reads.

    Examples
    --------
    >>> import numpy as np
    >>> texels, table = pack_levels(build_levels(np.zeros((2, 4, 3))))
    >>> texels.shape, table.tolist()
    ((11, 4), [0, 4, 2, 8, 2, 1, 10, 1, 1])
    """
    parts, table, offset = [], [], 0
    for lv in levels:
        a = np.asarray(lv, dtype=np.float32)
        h, w = a.shape[:2]
        parts.append(a.reshape(h * w, 4))
        table += [offset, w, h]
        offset += h * w
    return np.ascontiguousarray(np.concatenate(parts)), np.asarray(table, dtype=np.int32)
