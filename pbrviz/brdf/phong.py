"""Phong / Blinn-Phong lobes and normalisations, twins of ``kernels/phong.cl``."""

from __future__ import annotations

import numpy as np

from ..constants import PI
from ._util import f64

__all__ = ["phong_specular", "blinn_phong_specular", "phong_norm", "blinn_phong_norm"]


def phong_specular(RoV, shininess):
    """Phong's lobe max(r.v, 0)^n (r.v clamped to 1: non-unit input cannot overflow).

    Examples
    --------
    >>> float(phong_specular(1.0, 32.0))         # mirror direction: the lobe's peak 1
    1.0
    >>> float(phong_specular(0.5, 2.0))          # (r.v)^n
    0.25
    >>> float(phong_specular(-0.5, 2.0))         # behind the lobe: clamped to 0
    0.0
    """
    return np.power(np.clip(f64(RoV), 0.0, 1.0), f64(shininess))


def blinn_phong_specular(NoH, shininess):
    """Blinn-Phong's lobe max(n.h, 0)^n (n.h clamped to 1, as for Phong).

    Examples
    --------
    >>> float(blinn_phong_specular(1.0, 32.0))   # h along n: the peak 1
    1.0
    >>> float(blinn_phong_specular(1.5, 4.0))    # n.h clamped to 1: no overflow
    1.0
    """
    return np.power(np.clip(f64(NoH), 0.0, 1.0), f64(shininess))


def phong_norm(shininess):
    """(n + 2) / (2 pi): makes the Phong lobe reflect at most what it receives.

    Examples
    --------
    >>> bool(np.isclose(phong_norm(0.0), 1 / np.pi))   # n = 0 is Lambert's 1/pi
    True
    >>> bool(np.isclose(phong_norm(30.0), 32 / (2 * np.pi)))
    True
    """
    return (f64(shininess) + 2.0) / (2.0 * PI)


def blinn_phong_norm(shininess):
    """(n + 8) / (8 pi), the Blinn-Phong counterpart (Real-Time Rendering).

    Examples
    --------
    >>> bool(np.isclose(blinn_phong_norm(0.0), 1 / np.pi))   # n = 0: 8 / (8 pi), Lambert's 1/pi
    True
    >>> bool(blinn_phong_norm(32.0) < phong_norm(32.0))   # its lobe in h is wider: a smaller norm
    True
    """
    return (f64(shininess) + 8.0) / (8.0 * PI)
