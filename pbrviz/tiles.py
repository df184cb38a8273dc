"""Screen tiles on the host: per-tile bounding boxes, light lists and sphere lists, in NumPy.

The OpenCL launchers (:mod:`pbrviz.cl.shade`, :mod:`pbrviz.cl.raycast`) pass
these lists to the kernels; they are plain NumPy so that both the device layer
and the render pipeline can use them without importing each other.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["TILE", "CULL_MIN_LIGHTS", "cull_lights", "tile_bounds", "tile_light_lists", "sphere_tiles"]

#: pixels per tile side: kernels/shade_wide.cl TILE and kernels/tiles.cl
TILE = 16

#: From this many lights with a radius window (light-table column 10 > 0) on, a
#: frame culls its lights (per-tile lists, or per work-item in the fused pass). Time
#: only: culled or not, the bytes are the same (tests/test_frame.py); ``pbrviz bench
#: --only culling`` times the culled and the unculled pass.
CULL_MIN_LIGHTS = 8


def cull_lights(lights) -> bool:
    """Whether a frame with this light table (L, 16) culls its lights: at least
    :data:`CULL_MIN_LIGHTS` lights with a radius window. Every path asks here (the
    G-buffer shading, the composite's display pass and the fused pass).

    Examples
    --------
    >>> rows = np.zeros((8, 16)); rows[:, 10] = 2.0   # 8 windowed lights
    >>> cull_lights(rows), cull_lights(rows[:7]), cull_lights(np.zeros((0, 16)))
    (True, False, False)
    """
    L = np.asarray(lights).reshape(-1, 16)
    return int(np.sum(L[:, 10] > 0)) >= CULL_MIN_LIGHTS


def tile_bounds(position, covered, tile: int = TILE):
    """Per tile, the bounding box of its covered points: (lo, hi) (n_tiles, 3) float64
    and ``empty`` (n_tiles,) bool. NumPy; :func:`pbrviz.cl.shade.tile_bounds_cl` is the same on the device.

    Examples
    --------
    >>> pos = np.zeros((16, 32, 3)); pos[..., 0] = np.arange(32)      # two 16x16 tiles, x = column
    >>> cov = np.ones((16, 32), bool); cov[:, 16:] = False            # the right tile shows nothing
    >>> lo, hi, empty = tile_bounds(pos, cov)
    >>> lo[0].tolist(), hi[0].tolist(), empty.tolist()               # left tile: x from 0 to 15
    ([0.0, 0.0, 0.0], [15.0, 0.0, 0.0], [False, True])
    """
    H, W = covered.shape
    th, tw = -(-H // tile), -(-W // tile)
    cov = np.zeros((th * tile, tw * tile), bool)
    cov[:H, :W] = covered
    P = np.zeros((th * tile, tw * tile, 3), np.float32)
    P[:H, :W] = np.asarray(position, np.float32).reshape(H, W, 3)
    c4 = cov.reshape(th, tile, tw, tile)
    empty = ~c4.any(axis=(1, 3)).reshape(-1)
    lo = np.empty((th * tw, 3), np.float64)
    hi = np.empty((th * tw, 3), np.float64)
    for a in range(3):  # one axis at a time keeps the temporaries image-sized, not 3x
        blk = P[..., a].reshape(th, tile, tw, tile)
        lo[:, a] = np.where(c4, blk, np.inf).min(axis=(1, 3)).reshape(-1)
        hi[:, a] = np.where(c4, blk, -np.inf).max(axis=(1, 3)).reshape(-1)
    return lo, hi, empty


def tile_light_lists(position, covered, lights, tile: int = TILE, *, bounds=None):
    """Per 16x16 tile, the lights whose radius window reaches the tile's surface.

    A light is left out of a tile when its window is 0 on the whole bounding
    box of the tile's visible points (distance from the light to the box >=
    radius): its contribution there is exactly 0, so culling changes nothing
    beyond float rounding at the window's edge. Lights without a window and
    directional lights are in every list. ``bounds``: (lo, hi, empty) from
    :func:`pbrviz.cl.shade.tile_bounds_cl` (default: :func:`tile_bounds`).

    Returns (lists (n_tiles, max_per_tile) int32, counts (n_tiles,) int32, max_per_tile).

    Examples
    --------
    >>> from pbrviz.render import shade_np as s
    >>> pos = np.zeros((16, 32, 3)); pos[..., 0] = np.arange(32)
    >>> cov = np.ones((16, 32), bool); cov[:, 16:] = False
    >>> far = np.zeros(16); far[s.LIGHT_POS], far[s.LIGHT_RADIUS] = (100, 0, 0), 5.0   # window ends 95 away
    >>> near = far.copy(); near[s.LIGHT_POS] = (8, 0, 1)
    >>> sun = np.zeros(16); sun[s.LIGHT_TYPE], sun[s.LIGHT_DIR] = s.LIGHT_DIRECTIONAL, (0, 0, -1)
    >>> lists, counts, most = tile_light_lists(pos, cov, np.stack([far, near, sun]))
    >>> lists[0].tolist(), counts.tolist()           # left tile: near and sun; the empty tile: none
    ([1, 2], [2, 0])
    """
    lo, hi, empty = bounds if bounds is not None else tile_bounds(position, covered, tile)
    # float32 positions: widen the box by their rounding so no reached light is dropped
    with np.errstate(invalid="ignore"):  # empty tiles: inf boxes, dropped below
        pad = 4 * np.finfo(np.float32).eps * np.maximum(np.abs(lo), np.abs(hi))
        lo, hi = lo - pad, hi + pad
    L = np.asarray(lights, np.float64).reshape(-1, 16)
    n_t = len(lo)
    if len(L) == 0:
        return np.zeros((n_t, 1), np.int32), np.zeros(n_t, np.int32), 1
    centre, radius = L[:, 1:4], L[:, 10]
    always = (L[:, 0] == 1) | (radius <= 0)
    d2 = np.zeros((n_t, len(L)))
    for a in range(3):  # squared distance from each light to each tile's box, axis by axis
        c = centre[None, :, a]
        d2 += (np.clip(c, lo[:, a, None], hi[:, a, None]) - c) ** 2
    reach = always[None, :] | (d2 < radius[None, :] ** 2)
    reach[empty] = False
    counts = reach.sum(axis=1).astype(np.int32)
    mx = max(int(counts.max()), 1)
    lists = np.zeros((n_t, mx), np.int32)
    t_idx, l_idx = np.nonzero(reach)  # row-major: light indices ascending within a tile
    pos_in = np.arange(len(t_idx)) - np.repeat(np.concatenate([[0], np.cumsum(counts)[:-1]]), counts)
    lists[t_idx, pos_in] = l_idx
    return lists, counts, mx


def sphere_tiles(spheres, camera, width: int, height: int, tile: int = 16):
    """Per 16x16 pixel tile, the spheres whose screen bounds touch it.

    Bounds: the projection of each sphere's bounding box (its convex hull
    contains the sphere's projection), widened by a pixel; a sphere reaching
    behind the camera plane covers every tile. Lists are in ascending sphere
    index, so the kernel resolves equal t exactly as the full loop does.
    Returns (lists (n_tiles, max) int32, counts (n_tiles,) int32, max, tiles_x).

    Examples
    --------
    >>> from pbrviz.scene import Camera
    >>> cam = Camera(position=(0, 0, 10), focal_point=(0, 0, 0), view_up=(0, 1, 0), view_angle=30.0)
    >>> lists, counts, most, tiles_x = sphere_tiles(np.array([[0.0, 0.0, 0.0, 1.0]]), cam, 64, 64)
    >>> tiles_x, counts.reshape(4, 4).tolist()      # a small centred sphere: the four middle tiles
    (4, [[0, 0, 0, 0], [0, 1, 1, 0], [0, 1, 1, 0], [0, 0, 0, 0]])
    """
    sp = np.asarray(spheres, np.float64).reshape(-1, 4)
    fwd, right, up = camera.basis()
    pos = np.asarray(camera.position, np.float64)
    aspect = width / height
    d = sp[:, :3] - pos
    x, y, z = d @ right, d @ up, d @ fwd
    r = sp[:, 3]
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], np.float64)
    cx = x[:, None] + corners[None, :, 0] * r[:, None]
    cy = y[:, None] + corners[None, :, 1] * r[:, None]
    cz = z[:, None] + corners[None, :, 2] * r[:, None]
    if camera.parallel_projection:
        s = float(camera.parallel_scale)
        nx, ny = cx / (s * aspect), cy / s
        full = np.zeros(len(sp), bool)
    else:
        t = math.tan(math.radians(camera.view_angle) / 2.0)
        full = cz.min(axis=1) <= 1e-9 * (np.abs(z) + r)   # reaches behind the camera: everywhere
        with np.errstate(divide="ignore", invalid="ignore"):
            nx, ny = cx / (cz * t * aspect), cy / (cz * t)
    # ndc -> pixel index: col = (nx + 1) / 2 * W - 0.5, row = (1 - ny) / 2 * H - 0.5
    c0 = np.floor((nx.min(1) + 1) / 2 * width - 0.5) - 1
    c1 = np.ceil((nx.max(1) + 1) / 2 * width - 0.5) + 1
    r0 = np.floor((1 - ny.max(1)) / 2 * height - 0.5) - 1
    r1 = np.ceil((1 - ny.min(1)) / 2 * height - 0.5) + 1
    tw, th = -(-width // tile), -(-height // tile)
    tx0 = np.where(full, 0, np.clip(c0 // tile, 0, tw)).astype(int)
    tx1 = np.where(full, tw - 1, np.clip(c1 // tile, -1, tw - 1)).astype(int)
    ty0 = np.where(full, 0, np.clip(r0 // tile, 0, th)).astype(int)
    ty1 = np.where(full, th - 1, np.clip(r1 // tile, -1, th - 1)).astype(int)
    counts = np.zeros((th, tw), np.int32)
    for k in range(len(sp)):
        if tx0[k] <= tx1[k] and ty0[k] <= ty1[k]:
            counts[ty0[k]:ty1[k] + 1, tx0[k]:tx1[k] + 1] += 1
    mx = max(int(counts.max()) if counts.size else 0, 1)
    lists = np.zeros((th, tw, mx), np.int32)
    fill = np.zeros((th, tw), np.int32)
    for k in range(len(sp)):
        if tx0[k] <= tx1[k] and ty0[k] <= ty1[k]:
            sl = (slice(ty0[k], ty1[k] + 1), slice(tx0[k], tx1[k] + 1))
            f = fill[sl]
            ii, jj = np.indices(f.shape)
            lists[ty0[k] + ii, tx0[k] + jj, f] = k
            fill[sl] += 1
    return lists.reshape(-1, mx), counts.reshape(-1), mx, tw
