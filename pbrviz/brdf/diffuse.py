"""Diffuse lobes and weights, float64 twins of ``kernels/diffuse.cl``."""

from __future__ import annotations

from ..constants import INV_PI
from ._util import col, f64

__all__ = ["f_lambert", "kD_seed"]


def f_lambert(albedo):
    """Lambert's f_r = albedo / pi (directional albedo = albedo).

    Examples
    --------
    >>> import numpy as np
    >>> bool(np.isclose(f_lambert(0.8), 0.8 / np.pi))   # albedo / pi
    True
    >>> # reflects its albedo: the cosine-weighted hemisphere integral of 1/pi is 1
    >>> f_lambert(np.array([1.0, 0.5, 0.0])) * np.pi
    array([1. , 0.5, 0. ])
    """
    return f64(albedo) * INV_PI


def kD_seed(F, metallic):
    """The seed's diffuse weight (1 - F)(1 - metallic) per channel.

    Examples
    --------
    >>> import numpy as np
    >>> kD_seed(np.array([0.04, 0.04, 0.04]), 0.0)       # dielectric: 1 - F per channel
    array([0.96, 0.96, 0.96])
    >>> kD_seed(np.array([0.04, 0.04, 0.04]), 1.0)       # metals have no diffuse lobe
    array([0., 0., 0.])
    """
    return (1.0 - f64(F)) * col(1.0 - f64(metallic))
