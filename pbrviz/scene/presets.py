"""Named material presets: measured metals and common dielectrics.

Metals carry their complex index of refraction ``eta + i k`` sampled at three
wavelengths standing for the RGB channels, **R = 650 nm, G = 550 nm,
B = 450 nm**, linearly interpolated between the two nearest tabulated samples
of the measured data (the luxpop.com tables Mitsuba 0.6 ships as
``data/ior/<metal>.{eta,k}.spd``; see ``data/SOURCES.md`` for every number).
Their ``base_color`` is the normal-incidence reflectance F0 of that index,

    F0 = ((eta - 1)^2 + k^2) / ((eta + 1)^2 + k^2),

so the ``exact`` model (conductor Fresnel from eta, k) and the Schlick
models (F0 = base_color) agree at normal incidence.

Dielectrics carry a real index ``ior`` (F0 = ((ior - 1)/(ior + 1))^2).
Transmission is not modelled: clear ones (glass, water, diamond) get a black
``base_color`` so only their surface reflection shows.

Examples
--------
>>> gold = material_preset("gold")
>>> gold.metallic, round(gold.base_color[0], 3)
(1.0, 0.94)
>>> material_preset("gold").replace(roughness=0.6).roughness
0.6
"""

from __future__ import annotations

import numpy as np

from ..models import Material

__all__ = ["MATERIAL_PRESETS", "material_preset", "conductor_f0", "RGB_WAVELENGTHS_NM",
           "METAL_OPTICS"]

#: Wavelengths (nm) at which the RGB channels of eta and k are sampled.
RGB_WAVELENGTHS_NM = (650.0, 550.0, 450.0)

#: Complex index of refraction per RGB channel: name -> (eta, k), at RGB_WAVELENGTHS_NM.
#: Linear interpolation of Mitsuba 0.6's data/ior/*.spd tables (luxpop.com); data/SOURCES.md.
METAL_OPTICS = {
    "gold": ((0.1678, 0.3504, 1.5085), (3.1378, 2.7141, 1.8788)),       # Au
    "silver": ((0.1394, 0.1248, 0.1517), (4.1288, 3.3396, 2.4704)),     # Ag
    "copper": ((0.2166, 0.9582, 1.1658), (3.6377, 2.5771, 2.3939)),     # Cu
    "aluminium": ((1.4748, 0.9586, 0.6180), (7.7941, 6.6870, 5.4694)),  # Al
    "chromium": ((3.6375, 3.1158, 1.9277), (4.3644, 4.4228, 4.1675)),   # Cr (Palik, via luxpop)
}

# name -> (ior, base_color, roughness); ior sources in data/SOURCES.md
_DIELECTRICS = {
    "plastic": (1.49, (0.8, 0.8, 0.8), 0.4),      # PMMA n_d
    "rubber": (1.52, (0.05, 0.05, 0.05), 0.85),   # natural rubber, typical handbook value
    "glass": (1.5168, (0.0, 0.0, 0.0), 0.05),     # Schott N-BK7 n_d
    "water": (1.333, (0.0, 0.0, 0.0), 0.02),      # at 589 nm, 20 °C
    "diamond": (2.417, (0.0, 0.0, 0.0), 0.02),    # at 589 nm
}

_METAL_ROUGHNESS = 0.25


def conductor_f0(eta, k) -> np.ndarray:
    """Normal-incidence reflectance of a conductor, ((eta-1)² + k²) / ((eta+1)² + k²).

    Examples
    --------
    >>> conductor_f0([1.5], [0.0]).round(4).tolist()   # a dielectric's 0.04
    [0.04]
    """
    eta = np.asarray(eta, dtype=np.float64)
    k = np.asarray(k, dtype=np.float64)
    return ((eta - 1.0) ** 2 + k ** 2) / ((eta + 1.0) ** 2 + k ** 2)


def _metal(name: str) -> Material:
    eta, k = METAL_OPTICS[name]
    f0 = np.clip(conductor_f0(eta, k), 0.0, 1.0)  # always in [0, 1) for k >= 0; clip for rounding
    return Material(base_color=tuple(f0.tolist()), metallic=1.0, roughness=_METAL_ROUGHNESS,
                    eta=eta, k=k, name=name)


def _dielectric(name: str) -> Material:
    ior, base, rough = _DIELECTRICS[name]
    return Material(base_color=base, metallic=0.0, roughness=rough, ior=ior, name=name)


#: Every preset by name: the metals of METAL_OPTICS, then the dielectrics.
MATERIAL_PRESETS: dict[str, Material] = {
    **{name: _metal(name) for name in METAL_OPTICS},
    **{name: _dielectric(name) for name in _DIELECTRICS},
}


def material_preset(name) -> Material:
    """The named preset (see :data:`MATERIAL_PRESETS`).

    Parameters
    ----------
    name : str
        A preset name, e.g. ``"gold"``, ``"glass"``.

    Returns
    -------
    Material
        Frozen; use ``.replace(roughness=...)`` for a variant.

    Raises
    ------
    ValueError
        For an unknown name; the message lists the known ones.

    Examples
    --------
    >>> material_preset("water").ior
    1.333
    >>> material_preset("unobtainium")
    Traceback (most recent call last):
    ...
    ValueError: unknown material preset 'unobtainium'; the presets are: gold, silver, copper, aluminium, chromium, plastic, rubber, glass, water, diamond
    """
    try:
        return MATERIAL_PRESETS[str(name)]
    except KeyError:
        raise ValueError(f"unknown material preset {name!r}; the presets are: "
                         f"{', '.join(MATERIAL_PRESETS)}") from None
