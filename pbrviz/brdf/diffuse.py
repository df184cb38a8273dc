"""Diffuse lobes and weights, float64 twins of ``kernels/diffuse.cl``."""

from __future__ import annotations

from ..constants import INV_PI
from ._util import col, f64

__all__ = ["f_lambert", "kD_seed"]


def f_lambert(albedo):
    """Lambert's f_r = albedo / pi (directional albedo = albedo)."""
    return f64(albedo) * INV_PI


def kD_seed(F, metallic):
    """The seed's diffuse weight (1 - F)(1 - metallic) per channel."""
    return (1.0 - f64(F)) * col(1.0 - f64(metallic))
