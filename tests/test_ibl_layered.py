"""The environment's light on layered materials (kernels/ibl_layer.cl and its twin
pbrviz.ibl.ibl_layer_np): the reference against an independent quadrature, the white
furnace, kernel against twin, the split sum's reductions, and the render's routing.

Where the expected numbers come from:
* the directional albedo of a layered material, integral of eval_layered(l, v) (n.l) over
  the hemisphere, is a midpoint rule over (cos theta, phi) here, evaluated directly (no
  sampling, no pdf): a wrong mixture pdf or MIS weight biases the reference against it;
* the anisotropic VNDF's pdf is checked against the fraction of its samples in each cell
  of a (cos theta, phi) grid (the cell's integral of the pdf, a midpoint rule), with the
  binomial standard deviation of each fraction;
* with every layer at 0 the layered split sum is ibl_split_sum exactly (the layers add 0
  and attenuate by 1), and in a uniform furnace (radiance 1: every prefiltered lookup is 1)
  the coat's split sum is Fc + (1 - Fc) base, Fc = c F_schlick(f0_c, 1, n.v) (Filament's
  evaluateClearCoatIBL, worked by hand).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pbrviz
from pbrviz.brdf.fresnel import F_schlick
from pbrviz.brdf.layer import LAYER, Lambda_charlie, eval_layered
from pbrviz.cl.program import call_function
from pbrviz.envmap import Environment
from pbrviz.ibl import Lighting, ibl_layer_np, ibl_np
from pbrviz.ibl.passes import environment_pass
from pbrviz.ibl.precompute import prepare
from pbrviz.ibl.table import brdf_table
from pbrviz.models import Material, layered_params
from pbrviz.render.gbuffer import GBuffer
from pbrviz.paths import data_dir
from pbrviz.scene import Scene, load_scene

MODEL = pbrviz.model("filament")
#: one material per layer and all three together, on white metal (the furnace's bound is 1:
#: Filament's Lambert diffuse is not dimmed by the specular, so a white dielectric base
#: reflects more than 1 without any layer), and a red car paint (diffuse under the coat)
LAYERED = {"coat": Material(base_color=1.0, metallic=1.0, roughness=0.5, clearcoat=1.0, clearcoat_roughness=0.3),
           "aniso": Material(base_color=1.0, metallic=1.0, roughness=0.5, anisotropy=0.6,
                             anisotropy_rotation=0.1),
           "sheen": Material(base_color=1.0, metallic=1.0, roughness=0.7, sheen_color=1.0, sheen_roughness=0.5),
           "all": Material(base_color=1.0, metallic=1.0, roughness=0.5, anisotropy=0.6, clearcoat=1.0,
                           clearcoat_roughness=0.3, sheen_color=1.0, sheen_roughness=0.5),
           "car": Material(base_color=(0.8, 0.1, 0.1), roughness=0.5, clearcoat=1.0, clearcoat_roughness=0.3)}
WHITE = ["coat", "aniso", "sheen", "all"]
MUS = np.array([0.2, 0.6, 0.95])


def _gbuffer(N, V, T, ids):
    """A 1 x M G-buffer (pixel i: normal N[i], view V[i]) and its (1, M, 3) tangents."""
    N = np.asarray(N, float) / np.linalg.norm(N, axis=-1, keepdims=True)
    V = np.asarray(V, float) / np.linalg.norm(V, axis=-1, keepdims=True)
    M = len(V)
    cam = np.zeros(3)
    gb = GBuffer(position=(cam - 5.0 * V).reshape(1, M, 3), normal=N.reshape(1, M, 3).copy(),
                 material_id=np.asarray(ids, np.int32).reshape(1, M), mask=np.ones((1, M), bool),
                 depth=np.full((1, M), 5.0), camera_position=cam)
    return gb, np.broadcast_to(np.asarray(T, float), (M, 3)).reshape(1, M, 3).copy()


def _furnace_pixels(names):
    """Pixels of normal +y, views at MUS in the x-y plane, tangent +x, per material."""
    s = np.sqrt(1 - MUS**2)
    V = np.tile(np.stack([s, MUS, np.zeros_like(MUS)], -1), (len(names), 1))
    ids = np.repeat(np.arange(len(names)), len(MUS))
    return _gbuffer(np.tile([0.0, 1.0, 0.0], (len(V), 1)), V, [1.0, 0.0, 0.0], ids)


def _rows(names, model=MODEL):
    pairs = [layered_params(model, LAYERED[n]) for n in names]
    return np.stack([p[0] for p in pairs]), np.stack([p[1] for p in pairs])


def _albedo_quadrature(row, lay, mu, model, n=250):
    """∫ eval_layered(l, v) (n.l) dl, n = +y, t = +x, v at cos mu in the x-y plane: the
    midpoint rule on an n x 2n grid of (cos theta, phi) (within 3e-4 of n = 1000 for
    every LAYERED material and MUS, measured)."""
    c = (np.arange(n) + 0.5) / n
    ph = (np.arange(2 * n) + 0.5) / (2 * n) * 2 * np.pi
    C, P = np.meshgrid(c, ph, indexing="ij")
    st = np.sqrt(1 - C * C)
    wi = np.stack([st * np.cos(P), C, st * np.sin(P)], -1).reshape(-1, 3)
    wo = np.array([np.sqrt(1 - mu * mu), mu, 0.0])
    f = eval_layered(wi, wo, np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]), row, lay, model)[0]
    return np.sum(f * wi[:, 1:2], axis=0) * (1.0 / n) * (np.pi / n)


@pytest.fixture(scope="module", params=["filament", "exact"])
def furnace(request):
    """(model, names, reference, its stderr, quadrature) of every LAYERED material at MUS in
    a uniform white furnace, NumPy: filament (Filament's coat and sheen) and exact (glTF's)."""
    model = pbrviz.model(request.param)
    names = list(LAYERED)
    gb, T = _furnace_pixels(names)
    rows, lays = _rows(names, model)
    scene = Scene(objects=[], lights=[], materials={n: LAYERED[n] for n in names}, model=model,
                  ambient=(0, 0, 0), environment=Environment(map="uniform", resolution=8))
    ep = environment_pass(gb, scene, model, Lighting(mode="reference", samples=128, batches=8, seed=3),
                          backend="numpy", table=rows, layered=(lays, T))
    want = np.array([[_albedo_quadrature(rows[i], lays[i], mu, model) for mu in MUS] for i in range(len(names))])
    shape = (len(names), len(MUS), 3)
    return model, names, ep.linear[0].reshape(shape), ep.stderr[0].reshape(shape), want


def test_reference_is_the_quadrature_of_the_layered_brdf(furnace):
    """Unbiased: within 4 standard errors (plus the midpoint rule's 1e-3) of the quadrature."""
    model, names, got, se, want = furnace
    err = np.abs(got - want)
    assert np.all(err <= 4 * se + 1e-3), [(n, got[i, :, 0], want[i, :, 0], se[i, :, 0])
                                          for i, n in enumerate(names)]


def test_white_furnace_stays_at_or_below_one(furnace):
    """White metal under each layer reflects at most what arrives; single scattering loses
    8-36 % (measured, the quadrature: ``exact`` 0.64-0.91, ``filament`` 0.71-0.98 for one
    layer). Filament's coat is the exception with a second layer below it: toward grazing
    its Kelemen visibility (no masking) and the l.h Fresnel that attenuates the base give
    more than 1 (mu = 0.2: coat + sheen 1.09, all three 1.13), which the reference shows
    as the quadrature does; glTF's coat (Smith visibility, Fresnel at n.v) stays below."""
    model, names, got, se, want = furnace
    w = [names.index(n) for n in (WHITE if model.clearcoat == "gltf" else ["coat", "aniso", "sheen"])]
    assert np.all(want[w] <= 1.0) and np.all(got[w] <= 1.0 + 4 * se[w])
    assert np.all(want[w] > 0.6)          # and not a dark lobe: every layer reflects most of it
    if model.clearcoat == "filament":
        assert want[names.index("all"), 0, 0] > 1.05


def test_aniso_vndf_is_sampled_by_its_pdf():
    rng = np.random.default_rng(0)
    for wo, at, ab in [((0.6, 0.0, 0.8), 0.6, 0.1), ((0.3, 0.9, 0.3), 0.2, 0.7)]:
        wo = np.asarray(wo) / np.linalg.norm(wo)
        u = rng.random((2, 200_000))
        h = ibl_layer_np.sample_ggx_vndf_aniso(wo, at, ab, u[0], u[1])
        l = 2 * (h @ wo)[:, None] * h - wo
        n = 8
        ci = np.minimum((l[:, 2] * n).astype(int), n - 1)
        pj = np.minimum(((np.arctan2(l[:, 1], l[:, 0]) % (2 * np.pi)) / (2 * np.pi) * n).astype(int), n - 1)
        up = l[:, 2] > 0
        frac = np.zeros((n, n))
        np.add.at(frac, (ci[up], pj[up]), 1.0 / len(l))
        m = 48      # m x m midpoints per cell
        c = (np.arange(n * m) + 0.5) / (n * m)
        ph = (np.arange(n * m) + 0.5) / (n * m) * 2 * np.pi
        C, P = np.meshgrid(c, ph, indexing="ij")
        s = np.sqrt(1 - C * C)
        L = np.stack([s * np.cos(P), s * np.sin(P), C], -1)
        z, x, y = np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
        pdf = ibl_layer_np.layered_strategy_pdf(z, wo, L, x, y, at, ab, 0.1, 1.0, 0.0)
        cell = pdf.reshape(n, m, n, m).sum(axis=(1, 3)) * (1.0 / (n * m)) * (2 * np.pi / (n * m))
        sd = np.sqrt(cell * (1 - cell) / len(l))
        assert np.all(np.abs(frac - cell) <= 5 * sd + 2e-4), np.abs(frac - cell).max()


def test_aniso_vndf_kernel_is_its_twin_and_isotropic_at_equal_widths():
    rng = np.random.default_rng(1)
    n = 256
    wo = rng.normal(size=(n, 3))
    wo[:, 2] = np.abs(wo[:, 2]) + 0.05
    wo /= np.linalg.norm(wo, axis=1, keepdims=True)
    ax, ay, u1, u2 = rng.uniform(0.02, 1.0, n), rng.uniform(0.02, 1.0, n), rng.random(n), rng.random(n)
    f32 = [np.asarray(a, np.float32).astype(np.float64) for a in (wo, ax, ay, u1, u2)]
    opts = tuple(f"-D{k}={v}" for k, v in MODEL.cl_defines().items())
    got = call_function("sample_ggx_vndf_aniso", *f32, options=opts)
    # unit vectors after ~40 float32 operations: a few hundred ulps of 1 at most
    assert np.abs(got - ibl_layer_np.sample_ggx_vndf_aniso(*f32)).max() < 2e-5
    iso = ibl_layer_np.sample_ggx_vndf_aniso(f32[0], f32[1], f32[1], f32[3], f32[4])
    assert np.array_equal(iso, ibl_np.sample_ggx_vndf(f32[0], f32[1], f32[3], f32[4]))   # the same ops


def _studio_pixels():
    names = list(LAYERED)
    rng = np.random.default_rng(5)
    n = 48
    N = rng.normal(size=(n, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    V = N + 0.6 * rng.normal(size=(n, 3))
    V = np.where((np.sum(V * N, 1) > 0.1)[:, None], V, N)
    T = np.cross(N, rng.normal(size=(n, 3)))
    gb, _ = _gbuffer(N, V, [1.0, 0.0, 0.0], np.arange(n) % len(names))
    scene = Scene(objects=[], lights=[], materials={k: LAYERED[k] for k in names}, model=MODEL,
                  ambient=(0, 0, 0), environment=Environment(map="studio", resolution=32))
    return gb, T.reshape(1, n, 3), scene, _rows(names)


def test_reference_kernel_is_its_twin():
    gb, T, scene, (rows, lays) = _studio_pixels()
    lt = Lighting(mode="reference", samples=16, batches=2, seed=7)
    a = environment_pass(gb, scene, MODEL, lt, backend="numpy", table=rows, layered=(lays, T))
    b = environment_pass(gb, scene, MODEL, lt, backend="opencl", table=rows, layered=(lays, T))
    # the same samples: float32 rounding only (a rare sample may change texel or branch),
    # test_ibl.py's bound for the base reference
    rel = np.abs(a.linear - b.linear) / (np.abs(a.linear) + 1e-3)
    assert np.median(rel) < 1e-4 and np.mean(rel < 1e-2) > 0.95, np.max(rel)


def test_split_sum_kernel_is_its_twin_and_reduces_to_the_base():
    gb, T, scene, (rows, lays) = _studio_pixels()
    for mode in ("split-sum", "split-sum-ms"):
        a = environment_pass(gb, scene, MODEL, mode, backend="numpy", table=rows, layered=(lays, T))
        b = environment_pass(gb, scene, MODEL, mode, backend="opencl", table=rows, layered=(lays, T))
        # float32 lookups of the same texels: test_ibl.py's split-sum bound
        assert np.allclose(a.linear, b.linear, rtol=1e-4, atol=1e-5), np.abs(a.linear - b.linear).max()
    base = environment_pass(gb, scene, MODEL, "split-sum", backend="numpy", table=rows)
    zero = np.zeros_like(lays)
    zero[:, LAYER["rot_c"]] = 1.0
    none = environment_pass(gb, scene, MODEL, "split-sum", backend="numpy", table=rows, layered=(zero, T))
    assert np.array_equal(none.linear, base.linear)


def test_split_sum_coat_in_a_furnace_is_filaments_formula():
    gb, T = _furnace_pixels(["coat"])
    rows, lays = _rows(["coat"])
    scene = Scene(objects=[], lights=[], materials={"coat": LAYERED["coat"]}, model=MODEL, ambient=(0, 0, 0),
                  environment=Environment(map="uniform", resolution=8))
    got = environment_pass(gb, scene, MODEL, "split-sum", backend="numpy", table=rows, layered=(lays, T))
    base = environment_pass(gb, scene, MODEL, "split-sum", backend="numpy", table=rows)
    Fc = F_schlick(MUS, np.full(3, lays[0, LAYER["coat_f0"]]), np.ones(3))[:, 0][:, None]
    assert np.allclose(got.linear[0], Fc + (1 - Fc) * base.linear[0], rtol=1e-12)


def test_bent_reflection_is_filaments():
    """Filament's getReflectedVector by hand: a = 0.5, r = 0.1 bends by 0.25 toward the
    anisotropic normal cross(cross(b, v), b) of b = +y (b: at > ab), v less its y part."""
    z, x, y = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    V = np.array([0.6, 0.48, 0.64])
    an = np.array([0.6, 0.0, 0.64])          # cross(cross(y, V), y) = V less its y part
    bn = z + 0.25 * (an - z)
    bn /= np.linalg.norm(bn)
    assert np.allclose(ibl_layer_np.bent_reflection(z, V, x, y, 0.5, 0.3, 0.1, 0.1), 2 * (bn @ V) * bn - V)


def _layered_scene():
    """data/scenes/layered.toml (brushed metal, car paint, cloth, lacquered wood) at 64 x 20,
    its studio map at 32 rows (the other tests' map)."""
    sc = load_scene(data_dir() / "scenes" / "layered.toml")
    return dataclasses.replace(sc, width=64, height=20,
                               environment=dataclasses.replace(sc.environment, resolution=32))


def test_render_draws_layers_under_an_environment_on_the_gbuffer_path():
    sc = _layered_scene()
    ss = pbrviz.render(sc, ibl="split-sum")                 # auto: the G-buffer path, which has the layers
    assert ss.path == "gbuffer" and np.isfinite(ss.linear).all()
    with pytest.raises(ValueError) as e:
        pbrviz.render(sc, ibl="split-sum", path="fused")
    assert "\n" not in str(e.value) and "path='gbuffer' draws it" in str(e.value)
    ref = pbrviz.render(sc, ibl="reference", ibl_samples=4, ibl_batches=4)   # occluded by the other spheres
    cov = ref.mask
    assert ref.path == "gbuffer" and ref.stderr is not None and np.isfinite(ref.linear).all()
    assert (ref.stderr[cov] > 0).mean() > 0.9       # every material's pixels are estimated
    with pytest.raises(ValueError, match="ibl='vtk' reproduces VTK's IBL of the base lobe only"):
        pbrviz.render(sc, ibl="vtk")


def test_charlie_lambda_takes_a_rounded_cosine_past_one():
    """n.v of two float32 unit vectors may round to 1 + ulp: glTF's sheen Lambda reads it as 1
    (before, pow(1 - c < 0, .) was NaN, and fmax(NaN, FLT_MIN) made the visibility 1/FLT_MIN:
    the reference of a glTF sheen at the sphere's centre pixel came out 1e36)."""
    one_up = np.nextafter(np.float32(1.0), np.float32(2.0))
    opts = tuple(f"-D{k}={v}" for k, v in pbrviz.model("exact").cl_defines().items())
    got = call_function("Lambda_charlie", [one_up, 1.0], [0.25, 0.25], options=opts)
    assert np.isfinite(got).all() and got[0] == got[1]
    assert Lambda_charlie(float(one_up), 0.25) == Lambda_charlie(1.0, 0.25)
