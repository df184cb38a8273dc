"""Launches of the BRDF kernels (eval.cl) on arrays of directions."""

from __future__ import annotations

import numpy as np

from .device import get_context, get_queue
from .program import build_program, get_kernel, linear_launch

__all__ = ["eval_brdf_cl"]


def eval_brdf_cl(model, params, mat_id, wi, wo, *, options: tuple[str, ...] = ()):
    """f_r and the terms of ``model`` in float32 on the OpenCL device.

    Parameters
    ----------
    model : BRDFModel
    params : (M, MAT_STRIDE) material table (rounded to float32 here)
    mat_id : (N,) int material index per direction pair
    wi, wo : (N, 3) directions in the z-up shading frame

    Returns
    -------
    f : (N, 3) float32, terms : (N, 5) float32 (D, G, F.r, F.g, F.b)
    Examples
    --------
    >>> import numpy as np, pbrviz
    >>> from pbrviz.models import material_params
    >>> m = pbrviz.model("exact")
    >>> p = material_params(m, pbrviz.Material(base_color=0.8, roughness=1.0))[None]
    >>> z = np.array([[0.0, 0.0, 1.0]])
    >>> f, terms = eval_brdf_cl(m, p, np.array([0]), z, z)
    >>> terms[0, :3].astype(float).round(6).tolist()   # head-on, alpha = 1: D = 1/pi, G = 1, F = F0 = 0.04
    [0.31831, 1.0, 0.04]
    """
    import pyopencl as cl

    wi = np.ascontiguousarray(wi, dtype=np.float32).reshape(-1)
    wo = np.ascontiguousarray(wo, dtype=np.float32).reshape(-1)
    n = wi.size // 3
    f = np.empty((n, 3), np.float32)
    terms = np.empty((n, 5), np.float32)
    if n == 0:
        return f, terms
    table = np.ascontiguousarray(params, dtype=np.float32).reshape(-1)
    ids = np.ascontiguousarray(np.broadcast_to(np.asarray(mat_id, np.int32), (n,)))
    prg = build_program("eval.cl", model.cl_defines(), tuple(options))
    ctx, q = get_context(), get_queue()
    mf = cl.mem_flags
    ro = mf.READ_ONLY | mf.COPY_HOST_PTR
    b_wi, b_wo = cl.Buffer(ctx, ro, hostbuf=wi), cl.Buffer(ctx, ro, hostbuf=wo)
    b_m, b_id = cl.Buffer(ctx, ro, hostbuf=table), cl.Buffer(ctx, ro, hostbuf=ids)
    b_f = cl.Buffer(ctx, mf.WRITE_ONLY, f.nbytes)
    b_t = cl.Buffer(ctx, mf.WRITE_ONLY, terms.nbytes)
    get_kernel(prg, "eval_brdf_kernel")(q, *linear_launch(n), b_wi, b_wo, b_m, b_id, np.int32(n), b_f, b_t)
    cl.enqueue_copy(q, f, b_f)
    cl.enqueue_copy(q, terms, b_t)
    return f, terms
