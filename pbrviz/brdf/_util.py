"""Small float64 helpers shared by the NumPy twins (static helpers in common.h)."""

from __future__ import annotations

import numpy as np


def f64(x):
    """``x`` as a float64 array (no copy when it already is one)."""
    return np.asarray(x, dtype=np.float64)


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
