"""Launch of the per-pixel shading kernel (kernels/shade.cl)."""

from __future__ import annotations

import numpy as np

from .device import get_context, get_queue
from .program import build_program, get_kernel

__all__ = ["shade_cl"]


def shade_cl(gb, table, lights, frame, model, display_defines, *, vis=None, options=()):
    """Shade a G-buffer in float32; returns linear (N, 3) float32 and rgb8 (N, 3) uint8."""
    import pyopencl as cl

    ctx, q = get_context(), get_queue()
    mf = cl.mem_flags
    ro = mf.READ_ONLY | mf.COPY_HOST_PTR
    pos = np.ascontiguousarray(gb.position, dtype=np.float32).reshape(-1)
    nrm = np.ascontiguousarray(gb.normal, dtype=np.float32).reshape(-1)
    ids = np.ascontiguousarray(gb.material_id, dtype=np.int32).reshape(-1)
    n = ids.size
    lin = np.empty((n, 3), np.float32)
    rgb8 = np.empty((n, 3), np.uint8)
    if n == 0:
        return lin, rgb8
    defines = dict(model.cl_defines())
    defines.update(display_defines)
    prg = build_program("shade.cl", defines, tuple(options))

    def buf(a):
        a = np.ascontiguousarray(a, dtype=np.float32).reshape(-1)
        if a.size == 0:
            a = np.zeros(1, np.float32)  # OpenCL buffers cannot be empty
        return cl.Buffer(ctx, ro, hostbuf=a)

    v = np.ones(1, np.uint8) if vis is None else np.ascontiguousarray(vis, np.uint8).reshape(-1)
    if v.size == 0:
        v = np.ones(1, np.uint8)
    b_vis = cl.Buffer(ctx, ro, hostbuf=v)
    b_lin = cl.Buffer(ctx, mf.WRITE_ONLY, lin.nbytes)
    b_rgb = cl.Buffer(ctx, mf.WRITE_ONLY, rgb8.nbytes)
    get_kernel(prg, "shade_kernel")(q, (n,), None, buf(pos), buf(nrm), cl.Buffer(ctx, ro, hostbuf=ids), np.int32(n),
                     buf(frame), buf(lights), np.int32(len(lights)), buf(table), b_vis, b_lin, b_rgb)
    cl.enqueue_copy(q, lin, b_lin)
    cl.enqueue_copy(q, rgb8, b_rgb)
    return lin, rgb8
