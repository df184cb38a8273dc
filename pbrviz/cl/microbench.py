"""Device side of the micro-benchmarks in kernels/bench.cl (timed by :mod:`pbrviz.bench`).

Each function builds its kernel and buffers once and returns a zero-argument
``run`` callable that launches once and waits, so the timing loop stays in
:func:`pbrviz.bench.time_call` and pyopencl stays inside :mod:`pbrviz.cl`.
"""

from __future__ import annotations

import numpy as np

from .device import get_context, get_queue
from .program import build_program, get_kernel

__all__ = ["peak_fma_runner", "pow5_runner"]


def peak_fma_runner(*, iters: int, n: int, width: int):
    """``run()`` launching ``peak_fma``: n work-items, ``iters`` x 8 float``width`` multiply-adds each.

    Examples
    --------
    >>> run = peak_fma_runner(iters=16, n=64, width=4)   # doctest: +SKIP
    >>> run()                                             # doctest: +SKIP
    """
    import pyopencl as cl

    prg = build_program("bench.cl", {"ITERS": str(iters), "PEAK_WIDTH": str(width)})
    ctx, q = get_context(), get_queue()
    out = cl.Buffer(ctx, cl.mem_flags.WRITE_ONLY, 4 * n)
    k = get_kernel(prg, "peak_fma")

    def run():
        k(q, (n,), None, out)
        q.finish()

    return run


def pow5_runner(x: np.ndarray, kernel: str):
    """``(run, fetch)`` for ``kernel`` (``pow5_builtin`` or ``pow5_mul``) on float32 ``x``.

    ``run()`` launches once and waits; ``fetch()`` returns the output of the last run.

    Examples
    --------
    >>> run, fetch = pow5_runner(np.float32([0.5]), "pow5_mul")   # doctest: +SKIP
    >>> run(); fetch()                                             # doctest: +SKIP
    array([0.03125], dtype=float32)
    """
    import pyopencl as cl

    x = np.ascontiguousarray(x, dtype=np.float32)
    prg = build_program("bench.cl")
    ctx, q = get_context(), get_queue()
    bx = cl.Buffer(ctx, cl.mem_flags.READ_ONLY | cl.mem_flags.COPY_HOST_PTR, hostbuf=x)
    bo = cl.Buffer(ctx, cl.mem_flags.WRITE_ONLY, x.nbytes)
    kern = get_kernel(prg, kernel)

    def run():
        kern(q, (x.size,), None, bx, bo)
        q.finish()

    def fetch():
        out = np.empty_like(x)
        cl.enqueue_copy(q, out, bo)
        return out

    return run, fetch
