"""Launchers of the environment mapping (kernels/envmap.cl), for tests and tools."""

from __future__ import annotations

import numpy as np

from ..kernel_source import read_source
from .device import get_context, get_queue
from .program import build_program, get_kernel, linear_launch

__all__ = ["env_dir_to_uv_cl", "env_lookup_cl", "env_uv_to_dir_cl"]

_SRC = r"""
__kernel void k_dir_to_uv(global const float* d, global const float* frame, global float* out, int n)
{
    int i = get_global_id(0);
    if (i >= n) return;
    vstore2(env_dir_to_uv(vload3(i, d), frame), i, out);
}
__kernel void k_uv_to_dir(global const float* uv, global const float* frame, global float* out, int n)
{
    int i = get_global_id(0);
    if (i >= n) return;
    vstore3(env_uv_to_dir(uv[2 * i], uv[2 * i + 1], frame), i, out);
}
__kernel void k_lookup(global const float* env, int width, int height, global const float* frame,
                       global const float* d, global float* out, int n)
{
    int i = get_global_id(0);
    if (i >= n) return;
    vstore3(env_lookup(env, width, height, frame, vload3(i, d)), i, out);
}
"""


def _prg():
    return build_program(read_source("envmap.cl") + _SRC, from_text=True)


def _buf(a):
    import pyopencl as cl

    a = np.ascontiguousarray(a, dtype=np.float32).reshape(-1)
    if a.size == 0:
        a = np.zeros(1, np.float32)
    return cl.Buffer(get_context(), cl.mem_flags.READ_ONLY | cl.mem_flags.COPY_HOST_PTR, hostbuf=a)


def _run(name, out_cols, n, *args):
    import pyopencl as cl

    out = np.empty((max(n, 1), out_cols), np.float32)
    ob = cl.Buffer(get_context(), cl.mem_flags.WRITE_ONLY, out.nbytes)
    get_kernel(_prg(), name)(get_queue(), *linear_launch(n), *args, ob, np.int32(n))
    cl.enqueue_copy(get_queue(), out, ob)
    return out[:n]


def env_dir_to_uv_cl(d, frame):
    """(u, v) of directions (..., 3) in float32 on the device: (..., 2).

    Examples
    --------
    >>> import numpy as np
    >>> from pbrviz.envmap import env_frame
    >>> env_dir_to_uv_cl(np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]), env_frame()).tolist()   # up: v = 0
    [[0.5, 0.0], [0.5, 0.5]]
    """
    d = np.asarray(d, np.float32)
    shape = d.shape[:-1]
    n = int(np.prod(shape, dtype=np.int64))
    return _run("k_dir_to_uv", 2, n, _buf(d), _buf(frame)).reshape(shape + (2,))


def env_uv_to_dir_cl(u, v, frame):
    """Directions (..., 3) at (u, v) in float32 on the device.

    Examples
    --------
    >>> import numpy as np
    >>> from pbrviz.envmap import env_frame
    >>> d = env_uv_to_dir_cl(np.array([0.5]), np.array([0.5]), env_frame())
    >>> (np.round(d, 6) + 0.0).tolist()   # the inverse of env_dir_to_uv_cl: (0.5, 0.5) is +x
    [[1.0, 0.0, 0.0]]
    """
    u, v = np.broadcast_arrays(np.asarray(u, np.float32), np.asarray(v, np.float32))
    n = u.size
    return _run("k_uv_to_dir", 3, n, _buf(np.stack([u, v], -1)), _buf(frame)).reshape(u.shape + (3,))


def env_lookup_cl(env, frame, d):
    """Bilinear radiance (..., 3) of the (H, W, 3) map toward directions d (..., 3), on the device.

    Examples
    --------
    >>> import numpy as np
    >>> from pbrviz.envmap import env_frame
    >>> env = np.full((4, 8, 3), 0.25, np.float32)
    >>> env_lookup_cl(env, env_frame(), np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])).tolist()   # constant map
    [[0.25, 0.25, 0.25], [0.25, 0.25, 0.25]]
    """
    env = np.asarray(env, np.float32)
    H, W = env.shape[:2]
    d = np.asarray(d, np.float32)
    shape = d.shape[:-1]
    n = int(np.prod(shape, dtype=np.int64))
    return _run("k_lookup", 3, n, _buf(env), np.int32(W), np.int32(H), _buf(frame), _buf(d)).reshape(shape + (3,))
