"""Identities every implementation must satisfy (docs/design/formulas.md,
"Check values and identities the tests use"), spot values with their
sources, and the honesty of directional_albedo's error estimate.

float64 NumPy throughout; OpenCL too where it is cheap.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from scipy import integrate

import pbrviz
import pbrviz.brdf as B
from pbrviz.cl import call_function
from pbrviz.models import material_params

ALPHAS = (1e-3, 0.01, 0.05, 0.2, 0.5, 1.0)


@functools.lru_cache(maxsize=None)
def _legendre(n):
    # the nodes on [-1, 1] once per n: the furnace integrals below ask for them per theta
    # node (13 weak-white-furnace cases: 30 s of CPU before this cache, 3 s after)
    return np.polynomial.legendre.leggauss(n)


def _gauss(n, a, b):
    x, w = _legendre(n)
    return 0.5 * (b - a) * x + 0.5 * (b + a), 0.5 * (b - a) * w


def _theta_nodes(alpha, n=400, split=None):
    """Nodes/weights in theta_h for integrals over the hemisphere of a lobe of
    width alpha: theta = atan(alpha tan psi), psi Gauss-Legendre on [0, pi/2).
    x = tan(theta)/alpha = tan(psi) maps the GGX integrand 2x/(1+x^2)^2 to a
    smooth function of psi, so the peak is resolved at every alpha. ``split``:
    a theta where the integrand has a kink; each side gets its own rule."""
    edges = [0.0, np.pi / 2]
    if split is not None and 0 < split < np.pi / 2:
        edges = [0.0, float(np.arctan(np.tan(split) / alpha)), np.pi / 2]
    parts = [_gauss(n, a, b) for a, b in zip(edges[:-1], edges[1:])]
    psi = np.concatenate([p for p, _ in parts])
    w = np.concatenate([q for _, q in parts])
    theta = np.arctan(alpha * np.tan(psi))
    dtheta = alpha / np.cos(psi) ** 2 / (1 + (alpha * np.tan(psi)) ** 2)
    return theta, w * dtheta


# ------------------------------------------------------------ normalization of D

@pytest.mark.parametrize("D", ["D_ggx", "D_beckmann"])
@pytest.mark.parametrize("alpha", ALPHAS)
def test_ndf_normalized_quad(D, alpha):
    """∫ D(h) (n.h) dω_h = 1 (the microfacet area projects to the macro-surface;
    Walter et al. 2007 eq. 4), by scipy.integrate.quad in theta with break
    points at the lobe width."""
    fn = getattr(B, D)

    def integrand(t):
        return 2 * np.pi * float(fn(np.cos(t), np.sin(t) ** 2, alpha)) * np.cos(t) * np.sin(t)

    val, err = integrate.quad(integrand, 0, np.pi / 2, points=[alpha / 10, alpha, 3 * alpha,
                                                               10 * alpha], limit=400,
                              epsabs=1e-13, epsrel=1e-12)
    assert abs(val - 1) < 1e-9, (D, alpha, val, err)


@pytest.mark.parametrize("D", ["D_ggx", "D_beckmann"])
def test_ndf_normalized_opencl(D):
    """The same identity with the float32 kernel (Gauss-Legendre in psi, sum in
    float64): equal to 1 within float32 accuracy (the terms have rel error <= 1e-5)."""
    for alpha in ALPHAS:
        theta, w = _theta_nodes(alpha)
        c, s2 = np.cos(theta).astype(np.float32), (np.sin(theta) ** 2).astype(np.float32)
        d = call_function(D, c, s2, np.full_like(c, alpha)).astype(np.float64)
        val = np.sum(2 * np.pi * d * np.cos(theta) * np.sin(theta) * w)
        assert abs(val - 1) < 2e-5, (D, alpha, val)


# ------------------------------------------------------------ weak white furnace

def _visible_normal_integral(alpha, theta_o, n=160):
    """∫ D(h) max(0, wo.h) dω_h over the hemisphere, exactly resolved: for each
    theta_h the region wo.h > 0 is |phi| < phi0 with
    cos(phi0) = -cot(theta_o) cot(theta_h), so the phi integrand is smooth; in
    theta_h the integrand has a kink at theta_h = pi/2 - theta_o (where the
    whole circle |phi| < pi becomes visible): the theta rule is split there."""
    th, wt = _theta_nodes(alpha, n, split=np.pi / 2 - theta_o)
    so, co = np.sin(theta_o), np.cos(theta_o)
    total = 0.0
    for t, w in zip(th, wt):
        st, ct = np.sin(t), np.cos(t)
        if so * st == 0:
            phi0 = np.pi
        else:
            phi0 = np.arccos(np.clip(-co * ct / (so * st), -1.0, 1.0))
        phi, wp = _gauss(64, 0.0, phi0)
        woh = so * st * np.cos(phi) + co * ct
        d = B.D_ggx(ct, st * st, alpha)
        total += 2 * w * st * d * np.sum(wp * np.maximum(woh, 0.0))
    return total


@pytest.mark.parametrize("alpha", (0.05, 0.3, 1.0))
@pytest.mark.parametrize("theta_o_deg", (0.0, 30.0, 60.0, 80.0))
def test_weak_white_furnace(alpha, theta_o_deg):
    """∫ G1(wo, h) D(h) max(0, wo.h) dω_h = n.wo: the projected area of the visible
    microfacets equals that of the macro-surface (Heitz 2014, "Understanding the
    Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT 3(2), the
    weak white furnace test). Smith's G1(wo, h) = chi+(wo.h) G1(wo) does not
    depend on h otherwise, so G1_smith_ggx(n.wo) multiplies the integral."""
    t = np.radians(theta_o_deg)
    lhs = float(B.G1_smith_ggx(np.cos(t), alpha)) * _visible_normal_integral(alpha, t)
    assert abs(lhs - np.cos(t)) < 1e-8, (alpha, theta_o_deg, lhs, np.cos(t))


def test_weak_white_furnace_fails_for_wrong_g1():
    """Sanity of the test itself: the Schlick-GGX G1 with the seed's
    k = (r+1)^2/8 is not the Smith G1 of GGX and misses the identity."""
    r, t = 0.7, np.radians(60.0)
    alpha = r * r
    k = float(B.k_schlick_direct(r))
    lhs = float(B.G1_schlick_ggx(np.cos(t), k)) * _visible_normal_integral(alpha, t)
    assert abs(lhs - np.cos(t)) > 1e-3


# ------------------------------------------------------------ reciprocity

def _pairs(rng, n):
    a = rng.normal(size=(n, 3))
    b = rng.normal(size=(n, 3))
    a[:, 2], b[:, 2] = np.abs(a[:, 2]) + 1e-3, np.abs(b[:, 2]) + 1e-3
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    return a, b


RECIPROCAL = [n for n in pbrviz.MODELS if pbrviz.model(n).reciprocal]


@pytest.mark.parametrize("name", RECIPROCAL)
def test_reciprocity(name):
    """f(wi, wo) = f(wo, wi) (Helmholtz reciprocity) for models flagged reciprocal,
    both directions above the horizon (n.w >= 1e-3: Filament's max(NoV, 1e-4)
    acts on NoV only). float64: the formulas are symmetric up to v.h vs l.h
    rounding; float32: the same pairs with |wi + wo| >= 0.1 (where kD = 1 - F
    is well conditioned, see test_precision.test_fr_back_scatter)."""
    rng = np.random.default_rng(3)
    wi, wo = _pairs(rng, 2000)
    for mat in (pbrviz.Material(base_color=(0.9, 0.5, 0.1), metallic=m, roughness=r, ior=1.7)
                for m in (0.0, 0.5, 1.0) for r in (0.0, 0.1, 0.6, 1.0)):
        f1 = pbrviz.eval_brdf(name, mat, wi, wo)
        f2 = pbrviz.eval_brdf(name, mat, wo, wi)
        np.testing.assert_allclose(f1, f2, rtol=1e-12, atol=0, err_msg=f"{name} {mat}")
        keep = np.linalg.norm(wi + wo, axis=1) >= 0.1
        g1 = pbrviz.eval_brdf(name, mat, wi[keep], wo[keep], backend="opencl")
        g2 = pbrviz.eval_brdf(name, mat, wo[keep], wi[keep], backend="opencl")
        np.testing.assert_allclose(g1, g2, rtol=1e-5, atol=0, err_msg=f"{name} {mat}")


@pytest.mark.parametrize("name", [n for n in pbrviz.MODELS if not pbrviz.model(n).reciprocal])
def test_non_reciprocal_flag_is_true(name):
    """The seed's Phong / Blinn-Phong divide the lobe by NoL to be an f_r
    ((kd NoL + ks lobe) color / NoL), which is not symmetric: the flag is right."""
    wi = np.array([[0.0, 0.6, 0.8]])
    wo = np.array([[0.0, -0.28, 0.96]])
    mat = pbrviz.Material(base_color=1.0, shininess=8.0)
    for backend in ("numpy", "opencl"):
        f1 = pbrviz.eval_brdf(name, mat, wi, wo, backend=backend)
        f2 = pbrviz.eval_brdf(name, mat, wo, wi, backend=backend)
        assert np.max(np.abs(f1 - f2) / f1) > 1e-2


# ------------------------------------------------------------ white furnace

CONSERVING = [n for n in pbrviz.MODELS if pbrviz.model(n).energy_conserving]


@pytest.mark.parametrize("name", CONSERVING)
def test_white_furnace_at_most_one(name):
    """F = 1, no diffuse: E(mu) = ∫ f_r cos dωi <= 1 (+ its error estimate) for
    every energy-conserving model, mu in (0, 1], roughness in [0, 1]. Default
    sample count (16384): at 4096 the error estimate can be ~1.4x too small
    (see test_directional_albedo_error_estimate_is_honest)."""
    m = pbrviz.model(name).replace(F="one", diffuse="none")
    mu = np.array([0.02, 0.5, 1.0])
    for r in (0.0, 0.05, 0.3, 1.0):
        res = pbrviz.directional_albedo(m, pbrviz.Material(roughness=r), mu)
        assert np.all(res.E <= 1 + res.error), (name, r, res.E[:, 0], res.error[:, 0])
        assert np.all(res.E > 0)


@pytest.mark.parametrize("name", ["exact", "filament"])
def test_single_scattering_loses_energy_with_roughness(name):
    """Single-scattering GGX misses the light that bounces between microfacets,
    more the rougher the surface (Heitz et al. 2016; Kulla & Conty 2017):
    E(mu = 0.5) decreases with roughness, by more than the error estimates."""
    m = pbrviz.model(name).replace(F="one", diffuse="none")
    rs = (0.2, 0.4, 0.6, 0.8, 1.0)
    res = [pbrviz.directional_albedo(m, pbrviz.Material(roughness=r), 0.5, samples=4096) for r in rs]
    E = np.array([x.E[0, 0] for x in res])
    err = np.array([x.error[0, 0] for x in res])
    assert np.all(np.diff(E) < -(err[:-1] + err[1:])), (E, err)
    assert E[-1] < 0.6  # rough GGX loses ~half at mu = 0.5 (measured 0.41 / 0.45)


def test_white_furnace_opencl_matches_numpy():
    m = pbrviz.model("exact").replace(F="one", diffuse="none")
    mat = pbrviz.Material(roughness=0.4)
    a = pbrviz.directional_albedo(m, mat, [0.3, 0.9], samples=1024)
    b = pbrviz.directional_albedo(m, mat, [0.3, 0.9], samples=1024, backend="opencl")
    np.testing.assert_allclose(a.E, b.E, rtol=1e-5)


@pytest.mark.parametrize("name, mu, r", [
    ("filament", 0.5, 0.0),      # alpha = 0.045^2: the former single-difference estimate
    ("learnopengl", 0.5, 0.045),  # |E(n) - E(n/4)| was 1.7x too small for these two
    ("filament", 1.0, 0.5),
    ("exact", 0.2, 0.3),         # the grid-difference estimate was 27x too small here
])
def test_directional_albedo_error_estimate_is_honest(name, mu, r):
    """|E(default 16384 samples) - E(2^20 samples)| <= error(default) + error(2^20).

    Both are means over 8 randomly shifted grids (sides 45 and 362), so the
    fine run is an independent, far more accurate estimate: the check is not circular."""
    m = pbrviz.model(name).replace(F="one", diffuse="none")
    mat = pbrviz.Material(roughness=r)
    c = pbrviz.directional_albedo(m, mat, mu)
    f = pbrviz.directional_albedo(m, mat, mu, samples=2**20)
    assert np.all(np.abs(c.E - f.E) <= c.error + f.error), (c.E, f.E, c.error, f.error)


def test_lambert_albedo_is_base_color():
    """∫ (albedo/pi) cos dω = albedo (Lambert). Directly with f_lambert and through
    directional_albedo of the normalised Phong with no specular (f = kd albedo/pi)."""
    albedo = np.array([0.9, 0.5, 0.1])
    val, _ = integrate.quad(lambda t: 2 * np.pi * np.cos(t) * np.sin(t), 0, np.pi / 2)
    np.testing.assert_allclose(B.f_lambert(albedo) * val, albedo, rtol=1e-12)
    mat = pbrviz.Material(base_color=tuple(albedo), specular_strength=0.0)
    for backend in ("numpy", "opencl"):
        res = pbrviz.directional_albedo("phong-normalized", mat, [0.1, 0.5, 1.0], samples=1024,
                                        backend=backend)
        np.testing.assert_allclose(res.E, np.broadcast_to(albedo, res.E.shape),
                                   atol=1e-5 + float(res.error.max()))


# ------------------------------------------------------------ Fresnel

@pytest.mark.parametrize("n", (1.2, 1.33, 1.5, 1.7, 2.0, 2.4))
def test_dielectric_f0_and_grazing(n):
    """F(normal) = ((n - 1)/(n + 1))^2 (Fresnel's equations at 0°; 0.04 for n = 1.5),
    F(grazing) = 1, on both backends."""
    f0 = ((n - 1) / (n + 1)) ** 2
    assert abs(float(B.F_dielectric(1.0, n)) - f0) < 1e-15
    assert float(B.F_dielectric(0.0, n)) == 1.0
    cl = call_function("F_dielectric", [1.0, 0.0], [n, n])
    np.testing.assert_allclose(cl, [f0, 1.0], rtol=1e-6)
    if n == 1.5:
        assert abs(f0 - 0.04) < 1e-15


def test_schlick_hemispherical_average():
    """2 ∫0^1 F(mu) mu dmu = F0 + (1 - F0) 2 ∫ (1 - mu)^5 mu dmu = F0 + (1 - F0) 2 B(2, 6)
    = F0 + (1 - F0)/21 = (1 + 20 F0)/21. Gauss-Legendre with 8 nodes is exact for
    this degree-6 polynomial."""
    mu, w = _gauss(8, 0.0, 1.0)
    for f0 in (0.0, 0.04, 0.5, 0.9):
        F = B.F_schlick(mu, [f0] * 3, [1.0] * 3)[:, 0]
        assert abs(2 * np.sum(w * F * mu) - (1 + 20 * f0) / 21) < 1e-14
        Fc = call_function("F_schlick", mu, np.full((8, 3), f0), np.ones((8, 3)))[:, 0]
        assert abs(2 * np.sum(w * Fc * mu) - (1 + 20 * f0) / 21) < 1e-6


def test_conductor_f0():
    """F(normal) = ((n - 1)^2 + k^2)/((n + 1)^2 + k^2) for eta + i k (|(N - 1)/(N + 1)|^2)."""
    eta = np.array([[0.143, 0.374, 1.442], [0.2, 0.924, 1.102], [1.0, 2.0, 3.0]])
    k = np.array([[3.983, 2.385, 1.603], [3.912, 2.452, 2.142], [0.0, 1.0, 5.0]])
    f0 = ((eta - 1) ** 2 + k**2) / ((eta + 1) ** 2 + k**2)
    np.testing.assert_allclose(B.F_conductor(np.ones(3), eta, k), f0, rtol=1e-13)
    np.testing.assert_allclose(call_function("F_conductor", np.ones(3), eta, k), f0, rtol=1e-6)
    # grazing: F = 1 for any real interface (the third row's eta = 1, k = 0 red
    # channel is index-matched: no interface, F = 0 at every angle)
    np.testing.assert_allclose(B.F_conductor(np.zeros(2), eta[:2], k[:2]), 1.0, rtol=1e-13)
    assert float(B.F_conductor(0.0, eta[2], k[2])[0]) == 0.0
    # k = 0 reduces to the dielectric with eta
    c = np.linspace(0.05, 1, 20)
    np.testing.assert_allclose(B.F_conductor(c, np.full(3, 1.5), np.zeros(3))[:, 0],
                               B.F_dielectric(c, 1.5), rtol=1e-12)


# ------------------------------------------------------------ spot values

def test_spot_values():
    # GGX peak D(n.h = 1) = alpha^2 / (pi (alpha^2)^2) = 1 / (pi alpha^2) (Walter 2007 eq. 33)
    for a in (0.01, 0.25, 1.0):
        assert abs(float(B.D_ggx(1.0, 0.0, a)) - 1 / (np.pi * a * a)) < 1e-12 / (a * a)
        assert abs(float(call_function("D_ggx", [1.0], [0.0], [a])[0]) * np.pi * a * a - 1) < 1e-6
    # Beckmann peak exp(0) / (pi alpha^2) (Walter 2007 eq. 25)
    assert abs(float(B.D_beckmann(1.0, 0.0, 0.5)) - 1 / (np.pi * 0.25)) < 1e-12
    # Smith G1 at alpha = 1: 2c / (c + sqrt(1 + 0 c^2)) = 2c / (1 + c) (Walter 2007 eq. 34)
    c = np.linspace(0.01, 1, 50)
    np.testing.assert_allclose(B.G1_smith_ggx(c, 1.0), 2 * c / (1 + c), rtol=1e-14)
    np.testing.assert_allclose(call_function("G1_smith_ggx", c, np.ones(50)), 2 * c / (1 + c),
                               rtol=1e-6)
    # G1 = 1 at normal incidence for every alpha; Lambda = 0 there
    assert float(B.G1_smith_ggx(1.0, 0.7)) == 1.0 and float(B.Lambda_ggx(1.0, 0.7)) == 0.0
    # the seed's k = (r + 1)^2 / 8 for direct light (LearnOpenGL, Karis 2013): r = 0.5 -> 0.28125
    assert float(B.k_schlick_direct(0.5)) == 0.28125
    assert float(call_function("k_schlick_direct", [0.5])[0]) == 0.28125
    assert float(B.k_schlick_ibl(0.5)) == 0.25            # k = alpha / 2 for IBL
    # Phong / Blinn-Phong normalisations (n + 2)/(2 pi), (n + 8)/(8 pi) at n = 32
    assert abs(float(B.phong_norm(32.0)) - 34 / (2 * np.pi)) < 1e-15
    assert abs(float(B.blinn_phong_norm(32.0)) - 40 / (8 * np.pi)) < 1e-15


def test_vtk_f90_rule():
    """VTK (vtkPBRFunctions / vtk-pbr-model.md): f90 = clamp(16.5 (F0.r + F0.g + F0.b), 0, 1),
    F90 = mix(f90, EdgeTint, metallic), F0 = mix(((ior-1)/(ior+1))^2, albedo, metallic)."""
    p = material_params("vtk", pbrviz.Material(base_color=0.5, metallic=0.0, ior=1.5))
    np.testing.assert_allclose(p[6:9], 0.04)
    np.testing.assert_allclose(p[9:12], 1.0)             # 16.5 * 0.12 = 1.98 -> clamped to 1
    p = material_params("vtk", pbrviz.Material(base_color=0.5, metallic=0.0, ior=1.05))
    f0 = (0.05 / 2.05) ** 2                               # 5.949e-4
    np.testing.assert_allclose(p[9:12], 16.5 * 3 * f0, rtol=1e-12)   # 0.02945
    p = material_params("vtk", pbrviz.Material(base_color=(0.9, 0.5, 0.1), metallic=1.0,
                                              edge_tint=(0.2, 0.4, 0.6)))
    np.testing.assert_allclose(p[6:9], (0.9, 0.5, 0.1))
    np.testing.assert_allclose(p[9:12], (0.2, 0.4, 0.6))  # metallic 1: the edge tint
    # VTK's visibility uses alpha = r (not r^2) -- vtk-pbr-model.md
    p = material_params("vtk", pbrviz.Material(roughness=0.3))
    assert p[5] == 0.3 and abs(p[4] - 0.09) < 1e-15


def test_learnopengl_hand_computed():
    """LearnOpenGL's Cook-Torrance at one configuration, by hand.

    albedo (0.5, 0, 0), metallic 0, roughness 0.5; wi = (0, 0.6, 0.8),
    wo = (0, -0.6, 0.8) (the mirror pair): h = (0, 0, 1), NoH = 1,
    NoL = NoV = VoH = 0.8.
      alpha = 0.25, alpha^2 = 0.0625; D = alpha^2 / (pi (1 (alpha^2 - 1) + 1)^2)
        = 1 / (pi alpha^2) = 5.0929582
      k = (0.5 + 1)^2 / 8 = 0.28125; G1(0.8) = 0.8 / (0.8 * 0.71875 + 0.28125)
        = 0.8 / 0.85625 = 0.93430657; G = G1^2 = 0.87292877
      F0 = mix(0.04, albedo, 0) = 0.04; F = 0.04 + 0.96 * 0.2^5 = 0.0403072
      specular = D G F / (4 * 0.8 * 0.8 + 0.0001) = 0.17920... / 2.5601 = 0.06999622
      kD = (1 - F)(1 - 0) = 0.9596928; diffuse = kD * albedo / pi = (0.15273985, 0, 0)
      f_r = (0.22273608, 0.06999622, 0.06999622)
    """
    D = 1 / (np.pi * 0.0625)
    G = (0.8 / 0.85625) ** 2
    F = 0.04 + 0.96 * 0.2**5
    spec = D * G * F / 2.5601
    diff = (1 - F) * 0.5 / np.pi
    want = np.array([diff + spec, spec, spec])
    np.testing.assert_allclose(want, [0.22273608, 0.06999622, 0.06999622], rtol=1e-7)
    mat = pbrviz.Material(base_color=(0.5, 0.0, 0.0), metallic=0.0, roughness=0.5)
    wi, wo = [0.0, 0.6, 0.8], [0.0, -0.6, 0.8]
    np.testing.assert_allclose(pbrviz.eval_brdf("learnopengl", mat, wi, wo)[0], want, rtol=1e-13)
    np.testing.assert_allclose(pbrviz.eval_brdf("learnopengl", mat, wi, wo, backend="opencl")[0],
                               want, rtol=1e-6)
    t = pbrviz.eval_terms("learnopengl", mat, wi, wo)
    np.testing.assert_allclose([t.D[0], t.G[0], t.F[0, 0]], [D, G, F], rtol=1e-13)
