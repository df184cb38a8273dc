"""Launch of the lobe kernel (kernels/lobe.cl): one term over many directions."""

from __future__ import annotations

import numpy as np

from .device import get_context, get_queue
from .program import build_program, linear_launch

__all__ = ["lobe_cl", "LOBE_TERM_CODES"]

_kernels: dict = {}  # program -> its lobe_kernel, retrieved once (pyopencl: retrieval is costly)

#: pbrviz.lobes term name -> the -D LOBE_TERM value lobe.cl expects
LOBE_TERM_CODES = {"D": "TERM_D", "G1": "TERM_G1", "G": "TERM_G", "F": "TERM_F", "f_r": "TERM_FR"}


def lobe_cl(model, params, term: str, wi, dirs, *, cosine: bool = False, log_scale: bool = False,
            options: tuple[str, ...] = ()) -> np.ndarray:
    """The term's value at each direction, float32 (N,), on the OpenCL device.

    The program is compiled for the model and the term only (``-D LOBE_TERM``),
    built once and cached (:func:`pbrviz.cl.build_program`).
    Examples
    --------
    >>> import numpy as np, pbrviz
    >>> from pbrviz.models import material_params
    >>> m = pbrviz.model("exact")
    >>> p = material_params(m, pbrviz.Material(roughness=0.5))   # alpha = 0.25
    >>> d = lobe_cl(m, p, "D", np.array([0.0, 0.0, 1.0]), np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 0.8]]))
    >>> bool(np.isclose(d[0], 1 / (np.pi * 0.25**2), rtol=1e-6)), bool(d[1] < d[0])   # the GGX peak at the pole
    (True, True)
    """
    import pyopencl as cl

    dirs = np.ascontiguousarray(dirs, dtype=np.float32).reshape(-1)
    n = dirs.size // 3
    out = np.empty(n, np.float32)
    if n == 0:
        return out
    defines = dict(model.cl_defines())
    defines["LOBE_TERM"] = LOBE_TERM_CODES[term]
    prg = build_program("lobe.cl", defines, tuple(options))
    ctx, q = get_context(), get_queue()
    mf = cl.mem_flags
    ro = mf.READ_ONLY | mf.COPY_HOST_PTR
    b_d = cl.Buffer(ctx, ro, hostbuf=dirs)
    b_wi = cl.Buffer(ctx, ro, hostbuf=np.ascontiguousarray(wi, dtype=np.float32).reshape(3))
    b_m = cl.Buffer(ctx, ro, hostbuf=np.ascontiguousarray(params, dtype=np.float32).reshape(-1))
    b_o = cl.Buffer(ctx, mf.WRITE_ONLY, out.nbytes)
    knl = _kernels.get(prg)
    if knl is None:
        knl = _kernels[prg] = cl.Kernel(prg, "lobe_kernel")
    # a fixed local size (pbrviz.cl.program.LOCAL_1D): a roughness sweep in the explorer
    # changes the direction count, and each new local size would be a PoCL compile (20-100 ms)
    knl(q, *linear_launch(n), b_d, np.int32(n), b_wi, b_m, np.int32(bool(cosine)),
        np.int32(bool(log_scale)), b_o)
    cl.enqueue_copy(q, out, b_o)
    return out
