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
    """D over half-vector directions: the D of the pair (w, w), whose half vector is w.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.models import material_params
    >>> m = pbrviz.model("exact")
    >>> p = material_params(m, pbrviz.Material(roughness=0.5))          # alpha = 0.25
    >>> w = np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 0.8]])
    >>> d = lobe_D(w, p, m)
    >>> bool(np.isclose(d[0], 1 / (np.pi * 0.25**2)))   # at the pole the GGX peak 1/(pi alpha^2)
    True
    >>> bool(d[1] < d[0])
    True
    """
    return _pair(w, w, params, model)[1]


def lobe_G1(w, params, model):
    """Smith G1 over directions: the G of the pair (n, w).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.models import material_params
    >>> m = pbrviz.model("exact")
    >>> p = material_params(m, pbrviz.Material(roughness=0.5))
    >>> g = lobe_G1(np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 0.8]]), p, m)
    >>> g.round(6)                                # 1 at the pole, the Smith G1 elsewhere
    array([1.      , 0.991362])
    >>> bool(np.isclose(g[1], pbrviz.brdf.G1_smith_ggx(0.8, 0.25)))
    True
    """
    return _pair(_N, w, params, model)[2]


def lobe_G(wi, w, params, model):
    """G(wi, w) over outgoing directions for the fixed incident direction.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.models import material_params
    >>> m = pbrviz.model("exact")
    >>> p = material_params(m, pbrviz.Material(roughness=0.5))
    >>> wi = np.array([0.0, 0.0, 1.0])                  # light along the normal: G(n, w) = G1(w)
    >>> w = np.array([0.6, 0.0, 0.8])
    >>> bool(np.isclose(lobe_G(wi, w, p, m), lobe_G1(w, p, m)))
    True
    """
    return _pair(wi, w, params, model)[2]


def lobe_F(wi, w, params, model):
    """F(w . h), h the half vector of (wi, w), mean of the channels (0 for Phong models).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.models import material_params
    >>> m = pbrviz.model("exact")
    >>> p = material_params(m, pbrviz.Material(roughness=0.5))          # ior 1.5
    >>> n = np.array([0.0, 0.0, 1.0])
    >>> round(float(lobe_F(n, n, p, m)), 6)       # normal incidence: F0 = ((1.5 - 1)/(1.5 + 1))^2
    0.04
    """
    return _pair(wi, w, params, model)[3].mean(axis=-1)


def lobe_f_r(wi, w, params, model):
    """f_r(wi, w) without the cosine, mean of the channels (the full model).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.models import material_params
    >>> m = pbrviz.model("exact")
    >>> p = material_params(m, pbrviz.Material(base_color=0.8, roughness=0.5))
    >>> n = np.array([0.0, 0.0, 1.0])
    >>> f, D, G, F = pbrviz.brdf.eval_model(n, n, n, p, m)
    >>> bool(np.isclose(lobe_f_r(n, n, p, m), f.mean()))   # eval_model's f_r, channel mean
    True
    """
    return _pair(wi, w, params, model)[0].mean(axis=-1)


def log10_1p(x):
    """BRDF Explorer's log scale log10(1 + x), through log1p (small x keep their digits).

    Examples
    --------
    >>> log10_1p(np.array([0.0, 9.0, 99.0]))      # log10(1 + x)
    array([0., 1., 2.])
    >>> # small x keep their digits: x / ln 10 (log10(1 + 1e-20) would give 0)
    >>> bool(np.isclose(log10_1p(1e-20), 1e-20 / np.log(10), rtol=1e-15, atol=0))
    True
    """
    return np.log1p(f64(x)) * _INV_LN10
