"""Normal distribution functions D(h), float64 twins of ``kernels/ndf.cl``.

``cos_h`` = n.h, ``sin2_h`` = |n x h|^2, ``alpha`` the GGX/Beckmann width
(alpha = roughness^2). Walter et al. 2007, eqs. 25 and 33.
"""

from __future__ import annotations

import numpy as np

from ..constants import ALPHA_MIN, PI, SEED_D_DENOM_MIN, VTK_D_DENOM_MIN
from ._util import f64, sq

__all__ = ["D_ggx", "D_ggx_textbook", "D_ggx_vtk", "D_ggx_seed", "D_beckmann"]


def D_ggx(cos_h, sin2_h, alpha):
    """GGX (Trowbridge-Reitz) D in the cancellation-free form.

    D = a^2 / (pi (cos^2 a^2 + sin^2)^2), the textbook cos^2 (a^2 - 1) + 1
    with 1 - cos^2 replaced by ``|n x h|^2``.

    Examples
    --------
    >>> import numpy as np
    >>> float(D_ggx(1.0, 0.0, 0.5)) == 1 / (np.pi * 0.25)   # peak 1/(pi a^2)
    True
    """
    c, s2 = f64(cos_h), f64(sin2_h)
    a2 = sq(np.maximum(f64(alpha), ALPHA_MIN))  # roughness 0 is a delta: keep a finite peak
    d = sq(c) * a2 + s2
    with np.errstate(divide="ignore", invalid="ignore"):
        out = a2 / (PI * d * d)
    return np.where(c > 0.0, out, 0.0)  # chi+(n.h)


def D_ggx_textbook(cos_h, alpha):
    """GGX as the seed writes it, a^2 / (pi (cos^2 (a^2 - 1) + 1)^2).

    Exact in float64; its float32 kernel loses precision near the peak (the
    stability work's comparison point).

    Examples
    --------
    >>> a = 0.5
    >>> bool(np.isclose(D_ggx_textbook(1.0, a), 1 / (np.pi * a**2)))   # peak at n = h: 1/(pi a^2)
    True
    >>> bool(np.isclose(D_ggx_textbook(0.8, a), D_ggx(0.8, 1 - 0.8**2, a)))  # the same D as D_ggx
    True
    >>> float(D_ggx_textbook(-0.5, a))                   # h below the surface: chi+(n.h) = 0
    0.0
    """
    c = f64(cos_h)
    a2 = sq(np.maximum(f64(alpha), ALPHA_MIN))
    d = sq(c) * (a2 - 1.0) + 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        out = a2 / (PI * d * d)
    return np.where(c > 0.0, out, 0.0)


def D_ggx_vtk(cos_h, alpha):
    """GGX in VTK's operation order, a^2 / max(pi ((cos a^2 - cos) cos + 1)^2, 1e-8).

    VTK 9.7.2's ``D_GGX`` (vtkPBRFunctions); equal to :func:`D_ggx_textbook`
    except for the guard. The float32 kernel reproduces VTK's roundings.

    Examples
    --------
    >>> round(float(D_ggx_vtk(1.0, 0.5)), 6) == round(1 / (np.pi * 0.25), 6)
    True
    """
    c = f64(cos_h)
    a2 = sq(np.maximum(f64(alpha), ALPHA_MIN))
    d = (c * a2 - c) * c + 1.0
    out = a2 / np.maximum(PI * d * d, VTK_D_DENOM_MIN)
    return np.where(c > 0.0, out, 0.0)


def D_ggx_seed(cos_h, alpha):
    """The seed's DistributionGGX with ``nom / max(denom, 0.001)``.

    Examples
    --------
    >>> a = 0.5
    >>> bool(np.isclose(D_ggx_seed(1.0, a), 1 / (np.pi * a**2)))       # peak 1/(pi a^2), as GGX
    True
    >>> round(float(D_ggx_seed(-1.0, 0.2)), 6)   # n.h clamped to 0: a^2 / pi, not 0 as in D_ggx
    0.012732
    >>> round(float(D_ggx_seed(1.0, 0.1)), 9)   # guard: peak a^2 / 0.001, not 1/(pi a^2) = 31.8
    10.0
    """
    c = np.maximum(f64(cos_h), 0.0)
    a2 = sq(np.maximum(f64(alpha), ALPHA_MIN))
    d = sq(c) * (a2 - 1.0) + 1.0
    return a2 / np.maximum(PI * d * d, SEED_D_DENOM_MIN)


def D_beckmann(cos_h, sin2_h, alpha):
    """Beckmann D = exp(-tan^2 / a^2) / (pi a^2 cos^4).

    Examples
    --------
    >>> a = 0.5
    >>> bool(np.isclose(D_beckmann(1.0, 0.0, a), 1 / (np.pi * a**2)))  # peak 1/(pi a^2), as GGX
    True
    >>> c = np.cos(np.radians(30.0))          # tan^2 = 1/3: exp(-1/(3 a^2)) / (pi a^2 cos^4)
    >>> bool(np.isclose(D_beckmann(c, 1 - c**2, a), np.exp(-4 / 3) / (np.pi * a**2 * c**4)))
    True
    """
    c, s2 = f64(cos_h), f64(sin2_h)
    a2 = sq(np.maximum(f64(alpha), ALPHA_MIN))
    c2 = sq(c)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        e = np.exp(-s2 / (c2 * a2))
        out = e / (PI * a2 * c2 * c2)
    return np.where((c > 0.0) & (e > 0.0), out, 0.0)
