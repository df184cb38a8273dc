"""Float64 NumPy twins of ``kernels/lobe.cl``: one BRDF term over directions.

Each function mirrors the kernel function of the same name: one call of the
model's :func:`pbrviz.brdf.compose.eval_model` for one pair of directions, one
of its outputs returned (no model choice is made here). The model's choices
(``-D MODEL_*`` for the kernel) come in as the trailing ``model``. ``params`` is the material row of :func:`pbrviz.models.material_params`.
Directions broadcast: ``w`` is (..., 3), ``wi`` (3,) or (..., 3).

What each term is over the direction ``w`` (z-up shading frame, ``wi``
toward the light; every value is what :func:`pbrviz.eval_terms` reports):

* ``lobe_D``: over half vectors, the D of the pair (w, w) (its half vector is w);
* ``lobe_G1``: the G of the pair (n, w) = Smith G1(w) for every G of the models;
* ``lobe_G``: G(wi, w) over outgoing directions;
* ``lobe_F``: F at the angle between w and the half vector of (wi, w), channel mean;
* ``lobe_f_r``: f_r(wi, w) without cosine, channel mean.
"""

from __future__ import annotations

import numpy as np

from .brdf import compose
from .brdf._util import f64

__all__ = ["lobe_D", "lobe_G1", "lobe_G", "lobe_F", "lobe_f_r", "log10_1p"]

_N = np.array([0.0, 0.0, 1.0])
_INV_LN10 = 1.0 / np.log(10.0)


def _pair(l, v, params, model):
    """eval_model's (f, D, G, F) for the pair (l, v) about the normal z."""
    l, v = np.broadcast_arrays(f64(l), f64(v))
    return compose.eval_model(l, v, _N, params, model)


def lobe_D(w, params, model):
    """D over half-vector directions: the D of the pair (w, w), whose half vector is w."""
    return _pair(w, w, params, model)[1]


def lobe_G1(w, params, model):
    """Smith G1 over directions: the G of the pair (n, w)."""
    return _pair(_N, w, params, model)[2]


def lobe_G(wi, w, params, model):
    """G(wi, w) over outgoing directions for the fixed incident direction."""
    return _pair(wi, w, params, model)[2]


def lobe_F(wi, w, params, model):
    """F(w . h), h the half vector of (wi, w), mean of the channels (0 for Phong models)."""
    return _pair(wi, w, params, model)[3].mean(axis=-1)


def lobe_f_r(wi, w, params, model):
    """f_r(wi, w) without the cosine, mean of the channels (the full model)."""
    return _pair(wi, w, params, model)[0].mean(axis=-1)


def log10_1p(x):
    """BRDF Explorer's log scale log10(1 + x), through log1p (small x keep their digits)."""
    return np.log1p(f64(x)) * _INV_LN10
