"""The Monte Carlo reference of a frame, tile by tile: in this process or as Dask tasks.

A frame's pixels are cut into runs of :data:`~pbrviz.constants.REFERENCE_TILE_PIXELS`
(:func:`pixel_tiles`); each tile is every batch of the estimator over its pixels
(:func:`reference_tile`), and the frame is the tiles put back in order. The
result does not depend on how the frame was cut, on how many workers ran it nor
on the order they finished in:

* the random numbers follow the pixel, not the launch: batch ``k`` is seeded
  :func:`~pbrviz.ibl.passes.batch_seed` (seed, k) and each pixel's shifts come
  from its index in the whole frame (the kernel's ``px_offset``);
* the batches are summed in batch order, one pixel at a time
  (:func:`batch_mean_std`: NumPy's two-pass mean and standard deviation with the
  order written out), so a tile of 1 pixel sums as a tile of 4096 does.

With a Dask ``client`` (:mod:`pbrviz.cluster`) each tile is a task that carries its
pixels (position, normal, material id: 28 bytes a pixel), the material table and
the model; the environment's data (the map and its sampling tables) goes to each
worker once. Every worker builds its own OpenCL context and kernels on its first
task. The bytes are those of the single-process render.

Examples
--------
>>> pixel_tiles(10, tile=4)
[(0, 4), (4, 8), (8, 10)]
>>> runs = np.arange(12, dtype=np.float32).reshape(4, 3)    # 4 batches of 3 values
>>> mean, std = batch_mean_std(runs)
>>> mean.tolist(), bool(np.array_equal(std, runs.std(axis=0, ddof=1)))
([4.5, 5.5, 6.5], True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import REFERENCE_TILE_PIXELS
from ..cl import ibl as clibl
from .precompute import IBLData
from ..cluster import run_tasks, share

__all__ = ["PixelTile", "pixel_tiles", "batch_mean_std", "reference_tile", "reference_frame"]


@dataclass(frozen=True)
class PixelTile:
    """A run of a G-buffer's pixels, as the reference kernel reads them.

    position, normal : (n, 3) float32; material_id : (n,) int32 (-1: background);
    camera_position : (3,) float32; offset : the frame index of the first pixel;
    tangent : (n, 3) float32 or None, each pixel's tangent (layered materials only).
    It has what :func:`pbrviz.cl.ibl.reference_cl` reads of a G-buffer.
    """

    position: np.ndarray
    normal: np.ndarray
    material_id: np.ndarray
    camera_position: np.ndarray
    offset: int
    tangent: np.ndarray | None = None

    @property
    def nbytes(self) -> int:
        t = 0 if self.tangent is None else self.tangent.nbytes
        return int(self.position.nbytes + self.normal.nbytes + self.material_id.nbytes + t)


def pixel_tiles(n: int, *, tile: int = REFERENCE_TILE_PIXELS) -> list:
    """``[(start, stop), ...]``: ``n`` pixels in runs of ``tile`` (the last one shorter)."""
    return [(s, min(s + tile, n)) for s in range(0, n, tile)]


def tiles_of(gb, *, tile: int = REFERENCE_TILE_PIXELS, tangents=None) -> list:
    """The :class:`PixelTile` runs of a G-buffer (float32 copies of its pixels), with
    ``tangents`` (H, W, 3) for layered materials."""
    pos = np.ascontiguousarray(gb.position, np.float32).reshape(-1, 3)
    nrm = np.ascontiguousarray(gb.normal, np.float32).reshape(-1, 3)
    ids = np.ascontiguousarray(gb.material_id, np.int32).reshape(-1)
    tan = None if tangents is None else np.ascontiguousarray(tangents, np.float32).reshape(-1, 3)
    cam = np.asarray(gb.camera_position, np.float32)
    return [PixelTile(pos[a:b].copy(), nrm[a:b].copy(), ids[a:b].copy(), cam, a,
                      None if tan is None else tan[a:b].copy())
            for a, b in pixel_tiles(ids.size, tile=tile)]


def batch_mean_std(runs):
    """(mean, standard deviation with ddof 1) over axis 0 of ``runs`` (batches, ...), in its
    dtype, each sum taken in batch order: ``np.mean`` / ``np.std`` as NumPy computes them
    on a wide array, for any width (NumPy may sum a narrow one pairwise)."""
    runs = np.asarray(runs)
    b = runs.shape[0]
    total = runs[0].copy()
    for k in range(1, b):
        total += runs[k]
    mean = np.true_divide(total, b, out=total, casting="unsafe")
    sq = np.zeros_like(mean)
    for k in range(b):
        d = runs[k] - mean
        sq += d * d
    var = np.true_divide(sq, max(b - 1, 0), out=sq, casting="unsafe")
    return mean, np.sqrt(var, out=var)


def reference_tile(tile: PixelTile, *, data, table, model, samples: int, batches: int, seed: int,
                   occluders=None, layers=None):
    """(mean, std) (n, 3) float32 over the batches of the reference on one tile (0 where no
    pixel is covered); the OpenCL kernel, built on first use in this process.
    ``occluders``: the scene's (:func:`pbrviz.render.shadows.scene_occluders`), which block
    the samples; None: nothing blocks. ``layers``: the layer rows of layered materials
    (``table`` their base rows, the tile's tangents set): kernels/ibl_layer.cl's reference."""
    from .passes import batch_seed  # cycle: ibl.reference -> ibl.passes -> ibl.reference

    n = tile.material_id.size
    if not (tile.material_id >= 0).any():   # only background: nothing to estimate
        z = np.zeros((n, 3), np.float32)
        return z, z.copy()
    geo = None if occluders is None else occluders.geo
    off = 0.0 if occluders is None else occluders.offset

    def batch(k):
        if layers is not None:
            return clibl.reference_layered_cl(tile, tile.tangent, table, layers, model, data,
                                              seed=batch_seed(seed, k), samples=samples, px_offset=tile.offset,
                                              geo=geo, offset=off)
        return clibl.reference_cl(tile, table, model, data, seed=batch_seed(seed, k), samples=samples,
                                  px_offset=tile.offset, geo=geo, offset=off)
    runs = np.stack([batch(k) for k in range(batches)])
    return batch_mean_std(runs)


def _tile_task(tile, *, data, table, model, samples, batches, seed, occluders=None, layers=None):
    """One Dask task: :func:`reference_tile` (module level: the workers unpickle it by name)."""
    return reference_tile(tile, data=data, table=table, model=model, samples=samples, batches=batches,
                          seed=seed, occluders=occluders, layers=layers)


def _reference_data(data):
    """What the reference reads of an environment's data (no split-sum levels): sent once
    to each worker."""
    return IBLData(env=np.asarray(data.env, np.float32), frame=data.frame, cdf_marg=data.cdf_marg,
                   cdf_cond=data.cdf_cond, env_sampling=data.env_sampling)


def reference_frame(gb, table, model, data, lighting, *, client=None, progress=None,
                    tile: int = REFERENCE_TILE_PIXELS, occluders=None, layered=None):
    """(linear (H*W, 3) float64, stderr (H, W, 3)) of the reference over a G-buffer.

    ``occluders``: the scene's, which block the samples (sent to each worker once).
    ``layered``: (layer rows (M, LAYER_STRIDE), tangents (H, W, 3)) of layered materials
    (``table`` their base rows).
    ``client``: a ``distributed.Client``; the tiles run as its tasks
    (:func:`pbrviz.cluster.run_tasks`). ``progress(done, total, label)`` per tile.
    The same bytes with and without a client, for any ``tile``.
    """
    H, W = gb.shape
    tiles = tiles_of(gb, tile=tile, tangents=None if layered is None else layered[1])
    kw = dict(table=np.asarray(table), model=model, samples=lighting.samples, batches=lighting.batches,
              seed=lighting.seed, layers=None if layered is None else np.asarray(layered[0]))
    if client is None:
        parts = []
        for i, t in enumerate(tiles):
            parts.append(reference_tile(t, data=data, occluders=occluders, **kw))
            if progress:
                progress(i + 1, len(tiles), "reference tiles")
    else:
        shared = dict(kw, data=share(client, _reference_data(data)),
                      occluders=None if occluders is None else share(client, occluders))
        parts = run_tasks(client, _tile_task, tiles, shared=shared, progress=progress,
                          label="reference tiles", key="pbrviz-reference")
    mean = np.concatenate([p[0] for p in parts]) if parts else np.zeros((0, 3), np.float32)
    std = np.concatenate([p[1] for p in parts]) if parts else np.zeros((0, 3), np.float32)
    return mean.astype(np.float64), (std / np.sqrt(lighting.batches)).reshape(H, W, 3)
