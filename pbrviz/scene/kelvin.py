"""Light colour from a colour temperature (kelvin), with colour-science.

The colour of a light given as ``temperature = T`` is computed as:

1. Planck's law: the blackbody spectral radiance at T, 360-830 nm every 1 nm
   (``colour.sd_blackbody``, on the grid of the colour matching functions);
2. CIE 1931 2° standard observer: spectrum -> XYZ by plain integration
   (``colour.sd_to_XYZ(..., method="Integration")``, illuminant E, i.e. the
   spectrum is treated as emitted light);
3. XYZ -> linear sRGB / Rec. 709 primaries, D65 white, **without** chromatic
   adaptation (``colour.XYZ_to_RGB(..., chromatic_adaptation_transform=None)``),
   so 6500 K comes out close to white and lower temperatures are redder;
4. negative channels (far outside the sRGB gamut, below about 1900 K for
   blue) are clipped to 0, then the colour is scaled so its largest channel
   is 1: the temperature sets the hue, the light's ``intensity`` its strength.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["kelvin_to_rgb", "TEMPERATURE_RANGE"]

#: Temperatures accepted for lights, in kelvin (candle flame to blue sky).
TEMPERATURE_RANGE = (1000.0, 40000.0)


@lru_cache(maxsize=256)
def _kelvin_to_rgb(temperature: float) -> tuple:
    import colour  # lazy: colour-science takes about a second to import

    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]  # 360-830 nm, 1 nm
    sd = colour.sd_blackbody(temperature, cmfs.shape)  # on the CMFs' grid: nothing to align
    xyz = colour.sd_to_XYZ(sd, cmfs=cmfs, method="Integration")  # scale irrelevant: normalised
    rgb = colour.XYZ_to_RGB(xyz, "sRGB", illuminant=None, chromatic_adaptation_transform=None,
                            apply_cctf_encoding=False)
    rgb = np.clip(np.asarray(rgb, dtype=np.float64), 0.0, None)  # out of gamut: no negative light
    return tuple(float(c) for c in rgb / rgb.max())


def kelvin_to_rgb(temperature) -> tuple:
    """Linear sRGB colour of a blackbody at ``temperature`` kelvin, max channel 1.

    Parameters
    ----------
    temperature : float
        In kelvin, within :data:`TEMPERATURE_RANGE` (1000-40000 K).

    Returns
    -------
    tuple of 3 floats
        Linear RGB (Rec. 709 primaries), each in [0, 1], the largest exactly 1.

    Raises
    ------
    ValueError
        For a temperature outside the range or not a finite number.

    Examples
    --------
    >>> r, g, b = kelvin_to_rgb(6500)
    >>> min(r, g, b) > 0.9
    True
    >>> r, g, b = kelvin_to_rgb(2000)
    >>> r == 1.0 and b < 0.1
    True
    """
    lo, hi = TEMPERATURE_RANGE
    t = float(temperature)
    if not lo <= t <= hi:  # also refuses NaN; Planck's law is fine there but hues saturate
        raise ValueError(f"colour temperature must be in [{lo:g}, {hi:g}] K, got {temperature!r}")
    return _kelvin_to_rgb(t)
