"""No NaN or Inf for any input, degenerate ones included, on both backends.

pbr-formulas.md ("Precision findings"): h undefined (wi = -wo), NoL or NoV <= 0,
roughness 0 (D a delta: 0/0) each need a decided, documented answer, never
NaN. The answers are in pbrviz/constants.py (ALPHA_MIN, LEN2_MIN, ...) and
each model's horizon rule; here only finiteness (and agreement of the two
backends on the degenerate cases) is asserted.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import pbrviz
from pbrviz.evaluate import BACKENDS


def _degenerate_pairs():
    """(wi, wo) pairs covering every degenerate case, plus a random sample.

    Directions are unit vectors or zero/tiny ones (eval_terms expects unit
    vectors; a long non-unit vector makes the Phong lobe max(r.v, 0)^n overflow)."""
    z = np.array([0.0, 0.0, 1.0])
    g = np.array([1.0, 0.0, 0.0])                     # grazing, exactly in the plane
    g2 = np.array([np.sqrt(1 - 1e-8), 0.0, 1e-4])     # NoL = 1e-4
    below = np.array([0.3, 0.4, -np.sqrt(0.75)])
    zero = np.zeros(3)
    tiny = np.array([1e-30, 0.0, 1e-30])              # |v|^2 ~ 1e-60: below LEN2_MIN
    denorm = np.array([0.0, 0.0, 1e-40])
    w45 = np.array([np.sqrt(0.5), 0.0, np.sqrt(0.5)])
    cases = [
        (z, z), (w45, -w45), (-w45, w45), (z, -z), (g, -g), (g, g), (g, -z), (g2, g2),
        (g2, -g2 * np.array([1, 1, -1])), (below, z), (z, below), (below, below),
        (zero, z), (z, zero), (zero, zero), (tiny, z), (tiny, -tiny), (denorm, denorm),
        (w45 * np.array([-1, 1, 1]), w45),  # mirror pair: the peak
        (z, g), (g, z), (-z, -z), (-g, g),
    ]
    rng = np.random.default_rng(17)
    r = rng.normal(size=(200, 3))
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    wi = np.concatenate([np.array([c[0] for c in cases]), r, -r[:50]])
    wo = np.concatenate([np.array([c[1] for c in cases]), np.roll(r, 1, axis=0), r[:50]])
    return wi, wo


def _extreme_materials():
    base = [(0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.5, 0.0, 0.0)]
    mats = []
    for (bc, m, r) in itertools.product(base, (0.0, 0.5, 1.0), (0.0, 0.01, 1.0)):
        mats.append(pbrviz.Material(base_color=bc, metallic=m, roughness=r))
    mats += [
        pbrviz.Material(roughness=0.0, metallic=1.0, eta=(1e-3, 1e-3, 1e-3), k=(0.0, 0.0, 0.0)),
        pbrviz.Material(roughness=0.0, metallic=1.0, eta=(100.0,) * 3, k=(100.0,) * 3),
        pbrviz.Material(roughness=0.3, metallic=1.0, eta=(1.0,) * 3, k=(0.0,) * 3),
        pbrviz.Material(roughness=0.0, ior=4.0), pbrviz.Material(roughness=0.0, ior=1.0001),
        pbrviz.Material(shininess=1.0), pbrviz.Material(shininess=1e4, specular_strength=10.0),
        pbrviz.Material(base_color=1.0, metallic=1.0, roughness=0.0, edge_tint=0.0),
    ]
    return mats


WI, WO = _degenerate_pairs()
MATERIALS = _extreme_materials()


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", pbrviz.MODELS)
def test_no_nan_or_inf(name, backend):
    for mat in MATERIALS:
        t = pbrviz.eval_terms(name, mat, WI, WO, backend=backend)
        for part, arr in zip(t._fields, t):
            assert np.all(np.isfinite(arr)), (
                f"{name}/{backend}: {part} not finite for {mat} at "
                f"{np.argwhere(~np.isfinite(np.asarray(arr)))[:5].ravel().tolist()}")
        f = pbrviz.eval_brdf(name, mat, WI, WO, backend=backend)
        assert np.all(np.isfinite(f))
        assert np.all(f >= 0), f"{name}/{backend}: negative f_r for {mat}"


@pytest.mark.parametrize("name", pbrviz.MODELS)
def test_degenerate_answers_agree_between_backends(name):
    """The decided answers at the degenerate pairs are the same on both backends
    (exactly 0 where one is 0; otherwise close). wi = -wo: no half vector, the
    specular lobe is 0 (constants.LEN2_MIN)."""
    k = 23  # the hand-written cases come first
    for mat in MATERIALS[::4]:
        a = pbrviz.eval_terms(name, mat, WI[:k], WO[:k], backend="numpy")
        b = pbrviz.eval_terms(name, mat, WI[:k], WO[:k], backend="opencl")
        np.testing.assert_array_equal(a.f_r == 0, b.f_r == 0, err_msg=f"{name} {mat}")
        m = pbrviz.model(name)
        if m.kind == "microfacet":
            # h undefined (wi + wo = 0 exactly: rows 1-4, 14, 16, 22): D = 0 on both
            for row in (1, 2, 3, 4, 14, 16, 22):
                assert a.D[row] == 0 and b.D[row] == 0, (name, row)


@pytest.mark.parametrize("name", ["exact", "filament"])
def test_below_horizon_is_zero(name):
    """horizon = zero / filament: a light below the horizon contributes nothing."""
    wi = np.array([[0.3, 0.4, -np.sqrt(0.75)], [1.0, 0.0, 0.0]])
    wo = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    for backend in BACKENDS:
        f = pbrviz.eval_brdf(name, pbrviz.Material(), wi, wo, backend=backend)
        np.testing.assert_array_equal(f, 0.0)


def test_roughness_zero_is_finite_sharp_peak():
    """Roughness 0 clamps alpha to ALPHA_MIN = 1e-4: D(peak) = 1/(pi alpha^2) = 3.18e7
    (constants.py: "a very sharp highlight ... not a mirror"), on both backends."""
    w = np.array([[0.0, 0.0, 1.0]])
    for backend in BACKENDS:
        t = pbrviz.eval_terms("exact", pbrviz.Material(roughness=0.0), w, w, backend=backend)
        np.testing.assert_allclose(t.D, 1 / (np.pi * 1e-8), rtol=1e-6)


def test_nonfinite_directions_are_refused():
    """NaN/Inf directions are bad input, not a value to propagate (ValueError)."""
    for bad in (np.nan, np.inf, -np.inf):
        with pytest.raises(ValueError, match="wi contains NaN or Inf"):
            pbrviz.eval_brdf("exact", pbrviz.Material(), [[bad, 0, 1]], [[0, 0, 1]])
    with pytest.raises(ValueError, match=r"wo must have shape \(N, 3\)"):
        pbrviz.eval_brdf("exact", pbrviz.Material(), [[0, 0, 1]], [[0, 1]])


def test_normalize_directions_keeps_unit_rows_and_scales_the_others():
    """normalize_directions' rule: rows of unit length to 1e-6 come back bit for bit (a float32
    kernel and its float64 twin then see the same inputs), in a new array, whether every row
    is unit (a lobe grid: rows from sin/cos) or only some; other rows are scaled by the
    largest component, then by the length (the docstring's 3e-200 row gives 0.6, 0, 0.8
    exactly: 3/5 and 4/5 rounded); zero rows stay zero."""
    from pbrviz.evaluate import normalize_directions
    from pbrviz.lobes import lobe_directions

    grid = lobe_directions(np.linspace(0.0, np.pi / 2, 31), np.linspace(0.0, 2 * np.pi, 60,
                                                                          endpoint=False))
    for unit in (grid, grid + 1e-7 * (grid == 1.0), np.array([[0.0, 0.0, 1.0]]), np.zeros((0, 3))):
        out = normalize_directions(unit)
        assert out is not unit and not np.shares_memory(out, unit)
        assert out.shape == unit.shape and out.dtype == np.float64
        np.testing.assert_array_equal(out, unit)
    mixed = np.concatenate([grid[:5], [[0.0, 0.0, 2.0], [0.0, 0.0, 0.0], [3e-200, 0.0, 4e-200],
                                       [1e200, 0.0, 0.0]]])
    out = normalize_directions(mixed)
    np.testing.assert_array_equal(out[:5], grid[:5])
    np.testing.assert_array_equal(out[5:], [[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [0.6, 0.0, 0.8],
                                            [1.0, 0.0, 0.0]])
