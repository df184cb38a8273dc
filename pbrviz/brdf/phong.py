"""Phong / Blinn-Phong lobes and normalisations, twins of ``kernels/phong.cl``."""

from __future__ import annotations

import numpy as np

from ..constants import PI
from ._util import f64

__all__ = ["phong_specular", "blinn_phong_specular", "phong_norm", "blinn_phong_norm"]


def phong_specular(RoV, shininess):
    """Phong's lobe max(r.v, 0)^n (r.v clamped to 1: non-unit input cannot overflow)."""
    return np.power(np.clip(f64(RoV), 0.0, 1.0), f64(shininess))


def blinn_phong_specular(NoH, shininess):
    """Blinn-Phong's lobe max(n.h, 0)^n (n.h clamped to 1, as for Phong)."""
    return np.power(np.clip(f64(NoH), 0.0, 1.0), f64(shininess))


def phong_norm(shininess):
    """(n + 2) / (2 pi): makes the Phong lobe reflect at most what it receives."""
    return (f64(shininess) + 2.0) / (2.0 * PI)


def blinn_phong_norm(shininess):
    """(n + 8) / (8 pi), the Blinn-Phong counterpart (Real-Time Rendering)."""
    return (f64(shininess) + 8.0) / (8.0 * PI)
