"""How a frame's environment lights it: one frozen value, resolved and checked once.

:class:`Lighting` holds the five choices that travel together from the command
line (``--ibl``, ``--ibl-samples``, ``--irradiance``), :func:`pbrviz.render`'s
keywords (``ibl``, ``ibl_samples``, ``ibl_batches``, ``ibl_seed``, ``irradiance``)
or the explorer to the kernels: the mode (:data:`IBL_MODES`, described in
:mod:`pbrviz.ibl.passes`), the split sum's irradiance (:data:`IRRADIANCE_MODES`)
and the Monte Carlo reference's samples, batches and seed. Making one checks
every field; :meth:`Lighting.resolve` fills in the default mode for a scene and
model; :meth:`Lighting.fused_reason` says whether the fused pass can draw it and
:meth:`Lighting.kernel_flags` gives the kernels' integer switches.

Examples
--------
>>> from pbrviz import model
>>> Lighting().resolve(environment=True, model=model("filament")).mode
'split-sum'
>>> Lighting().resolve(environment=True, model=model("phong")).mode   # no split sum for Phong
'reference'
>>> Lighting(mode="split-sum-ms", irradiance="sh").kernel_flags()
{'irr_mode': 1, 'ms': 1}
>>> Lighting(mode="split-sum").fused_reason(model("filament")) is None
True
>>> Lighting(mode="reference").fused_reason(model("filament"))
'the Monte Carlo reference takes the G-buffer path'
>>> Lighting(mode="mirror")
Traceback (most recent call last):
...
ValueError: ibl mode must be one of split-sum, split-sum-ms, reference, vtk, off, got 'mirror'
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..constants import REFERENCE_BATCHES, REFERENCE_SAMPLES

__all__ = ["IBL_MODES", "IRRADIANCE_MODES", "Lighting", "NO_ENVIRONMENT"]

IBL_MODES = ("split-sum", "split-sum-ms", "reference", "vtk", "off")
IRRADIANCE_MODES = ("map", "sh")
#: what a mode asked of a scene without an environment is told
NO_ENVIRONMENT = ("the scene has no environment: add an [environment] table or "
                  "scene.environment = pbrviz.scene.Environment(...)")
#: the modes the fused pass draws (the split sums in the kernel, ``off``: the background only)
FUSED_MODES = ("split-sum", "split-sum-ms", "off")


def _whole(name: str, value, lo: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < lo:
        raise ValueError(f"{name} must be an integer >= {lo}, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class Lighting:
    """How the environment lights a frame (see the module docstring).

    Parameters
    ----------
    mode : str or None
        One of :data:`IBL_MODES`; None: the default for the scene and model
        (:meth:`resolve`).
    irradiance : {"map", "sh"}
        The split sum's diffuse light: the convolved map or 9 spherical harmonics.
    samples : int, default 16
        The reference's MIS sample pairs per pixel and batch (>= 1).
    batches : int, default 32
        The reference's independent batches (>= 2: its standard error needs two;
        fewer than 32 make the z-scores too wide, see constants.REFERENCE_BATCHES).
    seed : int, default 0
        The reference's seed (same seed, same image).

    Raises
    ------
    ValueError
        A field out of its range, in one line naming it and what is allowed.

    Examples
    --------
    >>> import pbrviz
    >>> light = Lighting()                           # mode None: chosen per scene and model
    >>> light.resolve(environment=True, model=pbrviz.model("exact")).mode   # microfacet: split sum
    'split-sum'
    >>> light.resolve(environment=True, model=pbrviz.model("phong")).mode   # Phong: the MC reference
    'reference'
    >>> light.resolve(environment=False, model=pbrviz.model("exact")) is None   # nothing to light with
    True
    >>> Lighting(samples=0)
    Traceback (most recent call last):
    ...
    ValueError: samples must be an integer >= 1, got 0
    """

    mode: str | None = None
    irradiance: str = "map"
    samples: int = REFERENCE_SAMPLES
    batches: int = REFERENCE_BATCHES
    seed: int = 0

    def __post_init__(self):
        if self.mode is not None and self.mode not in IBL_MODES:
            raise ValueError(f"ibl mode must be one of {', '.join(IBL_MODES)}, got {self.mode!r}")
        if self.irradiance not in IRRADIANCE_MODES:
            raise ValueError(f"irradiance must be one of {', '.join(IRRADIANCE_MODES)}, got {self.irradiance!r}")
        object.__setattr__(self, "samples", _whole("samples", self.samples, 1))
        object.__setattr__(self, "batches", _whole("batches", self.batches, 2))
        if isinstance(self.seed, (bool, np.bool_)) or not isinstance(self.seed, (int, np.integer)):
            raise ValueError(f"seed must be an integer, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))

    def resolve(self, *, environment: bool, model) -> Lighting | None:
        """This lighting for a scene with (or without) an environment, drawn with ``model``.

        The default mode is the split sum for microfacet models and the Monte
        Carlo reference for the others (the split sum's table is microfacet-only).
        Without an environment there is nothing to draw: None for no mode or
        ``off``, an error for any other mode.

        Examples
        --------
        >>> from pbrviz import model
        >>> Lighting(mode="off").resolve(environment=False, model=model("vtk")) is None
        True
        >>> Lighting(mode="vtk").resolve(environment=False, model=model("vtk"))
        Traceback (most recent call last):
        ...
        ValueError: the scene has no environment: add an [environment] table or scene.environment = pbrviz.scene.Environment(...)
        """
        if not environment:
            if self.mode in (None, "off"):   # nothing to light and nothing behind
                return None
            raise ValueError(NO_ENVIRONMENT)
        if self.mode is not None:
            return self
        return dataclasses.replace(self, mode="split-sum" if model.kind == "microfacet" else "reference")

    @property
    def split_sum(self) -> bool:
        """Whether the mode is a split sum (it needs the prefiltered maps and the BRDF table)."""
        return self.mode in ("split-sum", "split-sum-ms")

    def fused_reason(self, model) -> str | None:
        """Why the fused pass cannot draw this (resolved) lighting with ``model``; None: it can."""
        if self.mode is None:   # the default depends on the scene: resolve() first
            raise ValueError("Lighting.fused_reason needs a mode: call resolve() first")
        if self.mode == "reference":
            return "the Monte Carlo reference takes the G-buffer path"
        if self.mode not in FUSED_MODES:
            return f"ibl={self.mode!r} takes the G-buffer path"
        if self.mode != "off" and model.kind != "microfacet":
            return f"model {model.name!r} has no split sum"   # the G-buffer path says why in full
        return None

    def kernel_flags(self) -> dict:
        """The split sum kernels' switches: ``irr_mode`` (0 the map, 1 SH-9) and ``ms``
        (1: multiple-scattering compensation), as kernels/ibl.cl reads them."""
        return {"irr_mode": 1 if self.irradiance == "sh" else 0, "ms": 1 if self.mode == "split-sum-ms" else 0}

    def label(self) -> str:
        """How a result names it (``RenderResult.metadata["ibl"]``)."""
        if self.mode == "reference":
            return f"reference ({self.samples} x {self.batches} samples, seed {self.seed})"
        return str(self.mode)
