"""Small float64 helpers shared by the NumPy twins (static helpers in common.h).

Every twin converts its inputs with :func:`f64`, so the working precision of
all twins is set in one place. It is float64 (the reference) unless a caller
asks otherwise with :func:`working_dtype`: the stability sweep
(:mod:`pbrviz.stress`) runs the very same twin code in float32 that way, as a
third evaluation beside the OpenCL float32 kernels. The switch is a context
variable (thread- and task-local), so it never leaks into other callers.
"""

from __future__ import annotations

import contextlib
import contextvars

import numpy as np

_WORK_DTYPE = contextvars.ContextVar("pbrviz_twin_dtype", default=np.float64)


@contextlib.contextmanager
def working_dtype(dtype):
    """Evaluate the NumPy twins in ``dtype`` (float32 or float64) inside the block.

    Examples
    --------
    >>> from pbrviz.brdf import D_ggx
    >>> with working_dtype(np.float32):
    ...     D_ggx([1.0], [0.0], [0.5]).dtype
    dtype('float32')
    >>> D_ggx([1.0], [0.0], [0.5]).dtype
    dtype('float64')
    """
    dt = np.dtype(dtype).type
    if dt not in (np.float32, np.float64):
        raise ValueError(f"working_dtype must be float32 or float64, got {dtype!r}")
    token = _WORK_DTYPE.set(dt)
    try:
        yield
    finally:
        _WORK_DTYPE.reset(token)


def f64(x):
    """``x`` as an array of the working float type (float64 unless :func:`working_dtype`)."""
    return np.asarray(x, dtype=_WORK_DTYPE.get())


def sq(x):
    return x * x


def pow5(x):
    x2 = x * x
    return x2 * x2 * x


def sin2_from_cos(c):
    """1 - c^2 without cancellation near |c| = 1 (twin of common.h's helper)."""
    return np.maximum((1.0 - c) * (1.0 + c), 0.0)


def col(x):
    """A per-item scalar broadcast against (..., 3) colour arrays."""
    return f64(x)[..., None]
