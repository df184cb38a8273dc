"""Energy compensation: the albedo tables, Kulla-Conty, scale and the
layered diffuse, on both backends.

Where the expected numbers come from:

* white furnace: with F = 1 and no diffuse, a compensated lobe has E(mu) = 1
  by construction (Kulla & Conty 2017; Fdez-Agüera 2019); what is left is the
  table's interpolation error (measured < 3e-4 at N_MU x N_R = 32 x 64) and
  the quadrature error of the check (``method="gauss"``, ~1e-7): bound 2e-3
  (pbrviz's bound).
* the shipped table against an independent float64 quadrature (scipy's
  adaptive Gauss-Kronrod over the light direction's cosine, a periodic
  trapezoid rule over its azimuth): 1e-4 (pbrviz's bound).
* 1 - ln 2 = 0.306853 at mu = 1, r = 1 (closed form for alpha = 1, every
  Smith variant; Blender Cycles' table has the same value).
"""

from __future__ import annotations

import numpy as np
import pytest

import pbrviz
from pbrviz import energy_tables as et
from pbrviz.brdf import multiscatter as ms
from pbrviz.brdf.compose import MAT
from pbrviz.models import material_params

MODES = ("kulla-conty", "scale")
PRESETS = ("exact", "filament", "learnopengl", "vtk")
GAUSS = 2 * 40 * 40        # directional_albedo(method="gauss") samples: converged to ~1e-7 here


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _furnace(name, mode):
    return pbrviz.model(name).replace(F="one", diffuse="none", multiscatter=mode)


def _white(r):
    return pbrviz.Material(base_color=1.0, metallic=1.0, roughness=r)


# ------------------------------------------------------------------ the option

def test_default_is_none_and_defines_unchanged():
    for name in pbrviz.MODELS:
        m = pbrviz.model(name)
        assert m.multiscatter == "none" and not m.uses_albedo_table
        assert "MODEL_MS" not in m.cl_defines()
    m = pbrviz.model("exact").replace(multiscatter="kulla-conty")
    assert m.cl_defines()["MODEL_MS"] == "MS_KULLA_CONTY"
    assert m.cl_defines()["MODEL_MS_TABLE"] == str(ms.TABLE_CODES["exact"])
    assert pbrviz.BRDFModel.options()["multiscatter"] == ("none", "kulla-conty", "scale")
    assert "layered" in pbrviz.BRDFModel.options()["diffuse"]


def test_refused_where_not_applicable():
    with pytest.raises(ValueError, match="microfacet models only, not kind='phong'"):
        pbrviz.model("phong").replace(multiscatter="scale")
    with pytest.raises(ValueError, match="microfacet models only"):
        pbrviz.model("blinn-phong-normalized").replace(diffuse="layered")
    with pytest.raises(ValueError, match=r"no albedo table for D=beckmann, G=smith-separable.*the tables are: exact"):
        pbrviz.model("exact").replace(D="beckmann", multiscatter="kulla-conty")
    with pytest.raises(ValueError, match="BRDFModel multiscatter='yes' is not one of: none, kulla-conty, scale"):
        pbrviz.model("exact").replace(multiscatter="yes")


def test_every_microfacet_preset_has_a_table():
    for name in pbrviz.MODELS:
        m = pbrviz.model(name)
        if m.kind == "microfacet":
            assert ms.variant_of(m) == name


# ------------------------------------------------------------------ the tables

def test_table_shape_and_closed_form():
    for name in ms.VARIANTS:
        t = ms.albedo_table(name)
        assert t.E.shape == t.B.shape == (ms.N_MU, ms.N_R) and t.E_avg.shape == (ms.N_R,)
        assert np.all(np.isfinite(t.E)) and t.E.min() >= 0
        # energy-conserving lobes stay <= 1; VTK's cosine clamps gain energy at mu -> 0
        # (E = 1.17 at mu = 1e-4, r = 0), which the compensations leave alone (1 - E clamped at 0)
        assert t.E[t.mu >= 0.05].max() <= 1 + 1e-6
        assert np.all(t.B >= -1e-9) and np.all(t.B <= t.E + 1e-9)
        if name != "learnopengl":   # the seed's + 0.0001 in the denominator: no closed form
            assert abs(t.E[-1, -1] - (1 - np.log(2))) < 1e-7, name      # mu = 1, r = 1
        # E_avg is 1 - the hemispherical average of the interpolated (clamped) 1 - E
        j = 40
        mu = np.linspace(0, 1, 200001)
        cE = ms.ms_bilinear(ms.clamped_one_minus(t.E), mu, np.full_like(mu, t.r[j]))
        assert abs(t.E_avg[j] - (1 - np.trapezoid(2 * mu * cE, mu))) < 1e-8


def _independent_E(model, material, mu, n_phi=512):
    """E(mu) = ∫_0^1 [∫_0^2pi f cos dphi] dmu_i: scipy's adaptive quad over mu_i
    (split at the mirror direction), trapezoid over the periodic azimuth."""
    from scipy.integrate import quad

    wo = np.array([np.sqrt(1 - mu * mu), 0.0, mu])
    phi = np.linspace(0, 2 * np.pi, n_phi, endpoint=False)

    def inner(mi):
        si = np.sqrt(max(1 - mi * mi, 0.0))
        wi = np.stack([si * np.cos(phi), si * np.sin(phi), np.full_like(phi, mi)], -1)
        f = pbrviz.eval_brdf(model, material, wi, np.broadcast_to(wo, wi.shape))
        return float(np.mean(f[:, 0]) * 2 * np.pi * mi)

    pts = [mu] if 0 < mu < 1 else None
    val, _ = quad(inner, 0.0, 1.0, points=pts, epsabs=1e-9, epsrel=1e-9, limit=200)
    return val


@pytest.mark.parametrize("variant,i,j", [("exact", 45, 45), ("learnopengl", 20, 63), ("vtk", 63, 32),
                                         ("filament", 32, 55)])
def test_table_matches_independent_quadrature(variant, i, j):
    t = ms.albedo_table(variant)
    m = et.variant_model(variant)
    E = _independent_E(m, pbrviz.Material(base_color=1.0, metallic=1.0, roughness=float(t.r[j])),
                       float(t.mu[i]))
    assert abs(E - t.E[i, j]) <= 1e-4, (variant, t.mu[i], t.r[j], E, t.E[i, j])


def test_regenerating_reproduces_the_shipped_values():
    """A few entries recomputed by the generator (pbrviz.energy_tables, `pbrviz tables`)."""
    for name, i, j in (("exact", 5, 9), ("learnopengl", 63, 0), ("vtk", 0, 63)):
        t = ms.albedo_table(name)
        E, B, _ = et.compute_entries(name, t.mu[i:i + 1], t.r[j:j + 1])
        assert abs(E[0, 0] - t.E[i, j]) <= 1e-12 and abs(B[0, 0] - t.B[i, j]) <= 1e-12


# ------------------------------------------------------------------ the kernels' tables

_COPY_TABLES = """
__kernel void copy_tables(global float* one_minus_e, global float* b)
{
    int i = get_global_id(0);
    one_minus_e[i] = MS_1ME[i];
    b[i] = MS_B[i];
}
"""


def _compensated(variant):
    return et.variant_model(variant).replace(multiscatter="kulla-conty")


@pytest.mark.parametrize("variant", list(ms.VARIANTS))
def test_kernel_table_is_the_npz(variant):
    """The table a compensating program holds, read back from the device, is the
    npz's: max(1 - E, 0) and B of its variant, row-major (mu, r), each float64
    value rounded to float32 and written to 8 significant digits (the
    quadrature's ~1e-8), so bit for bit float32(f"{float32(x):.8g}"). That is
    within one float32 ulp of float32(x) (the 8 digits round 690 of the 40960
    entries one ulp away), checked too, so the rule itself is pinned."""
    import pyopencl as cl

    from pbrviz.cl import build_program, get_context, get_queue
    from pbrviz.kernel_source import read_source

    defines = _compensated(variant).cl_defines()
    prg = build_program(read_source("eval.cl", defines=defines) + _COPY_TABLES, defines, from_text=True)
    n = ms.N_MU * ms.N_R
    got = [np.empty(n, np.float32), np.empty(n, np.float32)]
    bufs = [cl.Buffer(get_context(), cl.mem_flags.WRITE_ONLY, a.nbytes) for a in got]
    q = get_queue()
    cl.Kernel(prg, "copy_tables")(q, (n,), None, *bufs)
    for a, b in zip(got, bufs):
        cl.enqueue_copy(q, a, b)
    q.finish()
    with np.load(ms.data_dir() / ms.TABLE_FILE) as z:
        want64 = [np.maximum(1.0 - z[f"{variant}/E"], 0.0).ravel(), z[f"{variant}/B"].ravel()]
    for a, w in zip(got, want64):
        w32 = w.astype(np.float32)
        expect = np.array([np.float32(f"{float(v):.8g}") for v in w32], np.float32)
        assert np.array_equal(a.view(np.uint32), expect.view(np.uint32)), variant
        ulps = np.abs(a.view(np.int32).astype(np.int64) - w32.view(np.int32))
        assert ulps.max() <= 1, (variant, ulps.max())


def test_program_without_compensation_has_no_table():
    """The table reaches a program only where its defines select one: every
    preset (none compensates) reads without it, a compensating model gets its
    own variant's table once, and there is no header file to include instead."""
    from pbrviz.kernel_source import kernel_dir, read_source

    assert not (kernel_dir() / "ms_tables.h").exists()
    programs = ("eval.cl", "frame.cl", "shade.cl", "shade_wide.cl", "lobe.cl", "ibl.cl")
    for name in pbrviz.MODELS:
        for prog in programs:
            text = read_source(prog, defines=pbrviz.model(name).cl_defines())
            assert "MS_1ME" in text and "constant float MS_" not in text, (name, prog)   # the lookup, no data
    texts = {}
    for variant in ms.VARIANTS:
        text = read_source("frame.cl", defines=_compensated(variant).cl_defines())
        assert text.count("constant float MS_1ME[4096]") == 1 and text.count("constant float MS_B[4096]") == 1
        texts[variant] = text
    assert len(set(texts.values())) == len(ms.VARIANTS)       # so the program cache keys differ too


def test_program_read_without_its_defines_fails_clearly():
    """Text read without the defines but built with a table selected: the build
    stops at the reader's #error, not at an undeclared table."""
    from pbrviz.cl import build_program
    from pbrviz.cl.program import KernelBuildError
    from pbrviz.kernel_source import read_source

    with pytest.raises(KernelBuildError, match="read the program with pbrviz.kernel_source.read_source"):
        build_program(read_source("eval.cl"), _compensated("exact").cl_defines(), from_text=True)
    with pytest.raises(ValueError, match=r"MODEL_MS_TABLE=9 names no albedo table; the codes are: 1 \(exact\)"):
        read_source("eval.cl", defines={"MODEL_MS_TABLE": "9"})


def test_rewritten_tables_reach_the_programs(tmp_path, monkeypatch):
    """The read source (and so the program cache key) follows the npz: a copy
    with one entry changed gives a program text with the new value."""
    import shutil

    from pbrviz import kernel_source

    shutil.copy(ms.data_dir() / ms.TABLE_FILE, tmp_path / ms.TABLE_FILE)
    monkeypatch.setattr(ms, "data_dir", lambda: tmp_path)
    defines = _compensated("exact").cl_defines()
    before = kernel_source.read_source("eval.cl", defines=defines)
    with np.load(tmp_path / ms.TABLE_FILE) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["exact/B"] = arrays["exact/B"].copy()
    arrays["exact/B"][0, 0] = 0.125
    np.savez(tmp_path / "new.npz", **arrays)
    (tmp_path / "new.npz").replace(tmp_path / ms.TABLE_FILE)
    after = kernel_source.read_source("eval.cl", defines=defines)
    assert "constant float MS_B[4096] = {\n    0.125f," in after
    assert "constant float MS_B[4096] = {\n    0.125f," not in before


@pytest.mark.slow
def test_write_tables_writes_the_npz_only(tmp_path):
    """Regenerating one variant (a coarse rule: ~30 s) rewrites the npz and
    nothing else: the other variants are kept bit for bit, no header is written."""
    import shutil

    shutil.copy(ms.data_dir() / ms.TABLE_FILE, tmp_path / ms.TABLE_FILE)
    path = et.write_tables(data_dir=tmp_path, variants=["vtk"], samples=2 * 8 * 8)
    assert path == tmp_path / ms.TABLE_FILE and [p.name for p in tmp_path.iterdir()] == [ms.TABLE_FILE]
    with np.load(path) as new, np.load(ms.data_dir() / ms.TABLE_FILE) as old:
        assert sorted(new.files) == sorted(old.files)
        assert all(np.array_equal(new[k], old[k]) for k in old.files if not k.startswith("vtk/"))
        assert not np.array_equal(new["vtk/E"], old["vtk/E"])      # recomputed with the coarse rule


# ------------------------------------------------------------------ white furnace

@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("mode", MODES)
def test_white_furnace_numpy(name, mode):
    m = _furnace(name, mode)
    worst = 0.0
    for r in (0.05, 0.25, 0.5, 0.75, 1.0):
        res = pbrviz.directional_albedo(m, _white(r), [0.05, 0.2, 0.5, 0.8, 1.0], samples=GAUSS, method="gauss")
        worst = max(worst, float(np.max(np.abs(res.E - 1) - res.error)))
    assert worst <= 2e-3, f"{name} {mode}: max |E - 1| = {worst:.2e}"


@pytest.mark.parametrize("mode", MODES)
def test_white_furnace_opencl(mode):
    for name in ("exact", "learnopengl"):
        m = _furnace(name, mode)
        for r, mu in ((1.0, 0.05), (0.5, 0.5), (0.15, 1.0)):
            res = pbrviz.directional_albedo(m, _white(r), mu, samples=2 * 32 * 32, method="gauss",
                                            backend="opencl")
            assert np.all(np.abs(res.E - 1) <= 2e-3 + res.error), (name, mode, r, mu, res.E)


def test_uncompensated_unchanged():
    """multiscatter="none" is the single-scattering lobe (the table's own quantity)."""
    t = ms.albedo_table("exact")
    res = pbrviz.directional_albedo(_furnace("exact", "none"), _white(1.0), 1.0, samples=GAUSS, method="gauss")
    assert abs(res.E[0, 0] - (1 - np.log(2))) < 1e-6 and abs(t.E[-1, -1] - res.E[0, 0]) < 1e-6


# ------------------------------------------------------------------ properties

def _pairs(rng, n):
    wi = _unit(rng.normal(size=(n, 3)))
    wo = _unit(rng.normal(size=(n, 3)))
    wi[:, 2], wo[:, 2] = np.abs(wi[:, 2]), np.abs(wo[:, 2])
    wi[: n // 8, 2] *= 1e-3                     # grazing
    return _unit(wi), _unit(wo)


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
def test_kulla_conty_reciprocal_and_non_negative(backend):
    rng = np.random.default_rng(14)
    wi, wo = _pairs(rng, 3000)
    gold = pbrviz.Material(base_color=(1.0, 0.78, 0.34), metallic=1.0, roughness=0.6)
    for name in PRESETS:
        m = pbrviz.model(name).replace(multiscatter="kulla-conty")
        a = pbrviz.eval_brdf(m, gold, wi, wo, backend=backend)
        b = pbrviz.eval_brdf(m, gold, wo, wi, backend=backend)
        assert np.all(a >= 0)
        tol = 1e-12 if backend == "numpy" else 2e-6
        # exact is reciprocal without the lobe too; filament where its NoV >= 1e-4 clamp is idle
        ok = np.ones(len(wi), bool) if name == "exact" else (np.minimum(wi[:, 2], wo[:, 2]) >= 1e-4)
        if name in ("exact", "filament"):
            np.testing.assert_allclose(a[ok], b[ok], rtol=tol, atol=1e-30)
    for mode in ("scale",):
        for name in PRESETS:
            f = pbrviz.eval_brdf(pbrviz.model(name).replace(multiscatter=mode, diffuse="layered"), gold, wi, wo,
                                 backend=backend)
            assert np.all(f >= 0)


def test_coloured_conductor_below_white_furnace():
    """E of gold (exact Fresnel from eta, k) with kulla-conty <= E with F = 1 (which is 1)."""
    gold = pbrviz.Material(base_color=1.0, metallic=1.0, roughness=0.8, eta=(0.143, 0.374, 1.442),
                           k=(3.983, 2.385, 1.603))
    m = pbrviz.model("exact").replace(diffuse="none", multiscatter="kulla-conty")
    for r in (0.3, 0.8, 1.0):
        res = pbrviz.directional_albedo(m, gold.replace(roughness=r), [0.05, 0.3, 1.0], samples=GAUSS,
                                        method="gauss")
        white = pbrviz.directional_albedo(_furnace("exact", "kulla-conty"), _white(r), [0.05, 0.3, 1.0],
                                          samples=GAUSS, method="gauss")
        assert np.all(res.E <= white.E + res.error + white.error)
        # and it gained energy over single scattering
        ss = pbrviz.directional_albedo(m.replace(multiscatter="none"), gold.replace(roughness=r), 0.3,
                                       samples=GAUSS, method="gauss")
        assert np.all(res.E[1] > ss.E[0])


@pytest.mark.parametrize("name", ["exact", "filament", "learnopengl"])
@pytest.mark.parametrize("mode", ["none", "kulla-conty", "scale"])
def test_layered_white_dielectric_conserves(name, mode):
    """A white dielectric with diffuse="layered": E <= 1 + its error (the seed's kD
    split reaches ~1.1, test_seed_split_gains_energy). "Its error": the
    quadrature's estimate plus the table's interpolation error (< 5e-4 measured
    at mu >= 0.05, module docstring). With Schlick's F (filament, learnopengl)
    the layering is exact, E = 1 to that error; with the exact dielectric Fresnel
    the Schlick curve above it (F0' = 0.061 for ior 1.5) keeps E <= 1 at the cost
    of up to ~4 % at grazing views."""
    m = pbrviz.model(name).replace(diffuse="layered", multiscatter=mode)
    lowest = 0.95 if name == "exact" else 1 - 1e-3
    for r in (0.05, 0.5, 1.0):
        res = pbrviz.directional_albedo(m, pbrviz.Material(base_color=1.0, metallic=0.0, roughness=r),
                                        [0.05, 0.3, 0.7, 1.0], samples=GAUSS, method="gauss")
        assert np.all(res.E <= 1 + res.error + 5e-4), (r, res.E[:, 0])
        assert np.all(res.E >= lowest), (r, res.E[:, 0])     # and it does not simply drop energy


def test_seed_split_gains_energy():
    """The problem the layered diffuse solves: the seed's kD = 1 - F(v.h) gives a
    white dielectric E > 1 at grazing views (~1.1, measured by this test)."""
    res = pbrviz.directional_albedo(pbrviz.model("exact"), pbrviz.Material(base_color=1.0, roughness=0.5),
                                    0.05, samples=GAUSS, method="gauss")
    assert res.E[0, 0] > 1.02


# ------------------------------------------------------------------ float32 vs float64, stress

@pytest.mark.parametrize("mode", ["kulla-conty", "scale", "layered"])
def test_opencl_matches_numpy(mode):
    """The foundation bound rel <= 1e-5 + 1e-6/alpha (test_precision.test_fr_opencl_matches_numpy)."""
    rng = np.random.default_rng(7)
    wi, wo = _pairs(rng, 1500)
    wi, wo = wi.astype(np.float32), wo.astype(np.float32)
    keep = np.linalg.norm(wi.astype(float) + wo, axis=1) >= 0.1
    wi, wo = wi[keep], wo[keep]
    for name in PRESETS:
        m = pbrviz.model(name).replace(**({"diffuse": "layered"} if mode == "layered" else {"multiscatter": mode}))
        for mat in (pbrviz.Material(base_color=(0.9, 0.5, 0.1), metallic=0.3, roughness=0.4),
                    pbrviz.Material(base_color=1.0, metallic=1.0, roughness=1.0),
                    pbrviz.Material(base_color=0.8, metallic=0.0, roughness=0.05)):
            alpha = material_params(m, mat)[4]
            a = pbrviz.eval_brdf(m, mat, wi, wo, backend="numpy")
            b = pbrviz.eval_brdf(m, mat, wi, wo, backend="opencl")
            live = np.abs(a) > 1e-30
            e = np.abs(b - a)[live] / np.abs(a)[live]
            assert e.max() <= 1e-5 + 1e-6 / alpha, (name, mode, mat, e.max())


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
def test_no_nan_at_table_edges(backend):
    """r -> 0, r = 1, mu -> 0 (grazing, at and below the horizon), wi = -wo."""
    mus = np.array([0.0, 1e-7, 1e-4, 0.03, 0.5, 1.0])
    s = np.sqrt(1 - mus**2)
    dirs = np.concatenate([np.stack([s, 0 * s, mus], -1), [[0, 0, -1.0], [1.0, 0, -1e-7]]])
    wi = np.repeat(dirs, len(dirs), 0)
    wo = np.tile(dirs, (len(dirs), 1))
    wi = np.concatenate([wi, [[0.6, 0, 0.8]]])
    wo = np.concatenate([wo, [[-0.6, 0, -0.8]]])
    for name in PRESETS:
        for kw in ({"multiscatter": "kulla-conty"}, {"multiscatter": "scale"}, {"diffuse": "layered"},
                   {"diffuse": "layered", "multiscatter": "scale"}):
            m = pbrviz.model(name).replace(**kw)
            for r in (0.0, 1e-4, 0.01, 0.045, 1.0):
                for mat in (pbrviz.Material(base_color=1.0, metallic=1.0, roughness=r),
                            pbrviz.Material(base_color=1.0, metallic=0.0, roughness=r, ior=4.0)):
                    f = pbrviz.eval_brdf(m, mat, wi, wo, backend=backend)
                    assert np.all(np.isfinite(f)) and np.all(f >= 0), (name, kw, r)


def test_lookup_twin_edges():
    t = ms.albedo_table("exact").E
    assert ms.ms_bilinear(t, 0.0, 0.0) == t[0, 0]
    assert ms.ms_bilinear(t, 1.0, 1.0) == t[-1, -1]
    assert ms.ms_bilinear(t, np.nan, np.nan) == t[0, 0]
    assert ms.ms_bilinear(t, 2.0, -1.0) == t[-1, 0]
    x = ms.mu_grid()[7]
    assert abs(ms.ms_bilinear(t, x, ms.r_grid()[5]) - t[7, 5]) < 1e-15


@pytest.mark.parametrize("diffuse", ["seed", "layered"])
def test_row_curve_is_the_table_interpolant(diffuse):
    """The material row's E(mu) curve, lerped in x = sqrt(mu), is the 2D tables' bilinear
    lookup at the material's roughness (the roughness step done once): equal to float64
    rounding at random cosines and roughnesses, off-node and at the table's edges."""
    m = pbrviz.model("learnopengl").replace(multiscatter="kulla-conty", diffuse=diffuse)
    t = ms.albedo_table(ms.variant_of(m))
    rng = np.random.default_rng(3)
    mu = np.concatenate([rng.random(200), [0.0, 1.0, np.nan, 1e-6]])
    step = ms.curve_step(m)
    for r in (0.0, 0.05, 0.37, 1.0):
        row = material_params(m, pbrviz.Material(roughness=r))
        assert row.shape == (ms.row_length(m),) == (36 + 64 * step,)
        curve = row[ms.CURVE_AT:]
        rr = np.full(mu.shape, r)
        got = ms.curve_lerp(curve[0::step], mu)
        assert np.max(np.abs(got - ms.ms_bilinear(ms.one_minus_E(t.variant), mu, rr))) < 1e-15
        if step == 2:
            assert np.max(np.abs(ms.curve_lerp(curve[1::2], mu) - ms.ms_bilinear(t.B, mu, rr))) < 1e-15
    assert material_params(pbrviz.model("learnopengl"), pbrviz.Material()).shape == (36,)   # no curve without


def test_row_curve_of_the_uncompensated_layered_diffuse_is_one_minus_Es():
    """Under an uncompensated lobe the layered diffuse's row holds one curve, 1 - Es =
    1 - F0' (E - B) - f90' B at the nodes: affine in the two table curves, so its lerp
    is 1 - Es of the bilinear lookups (to float64 rounding), with the row's own F0', f90'."""
    m = pbrviz.model("learnopengl").replace(diffuse="layered")
    t = ms.albedo_table(ms.variant_of(m))
    mu = np.concatenate([np.random.default_rng(4).random(200), [0.0, 1.0, 1e-6]])
    for r in (0.0, 0.37, 1.0):
        row = material_params(m, pbrviz.Material(roughness=r, metallic=0.2))
        assert row.shape == (ms.row_length(m),) == (36 + 64,)
        rr = np.full(mu.shape, r)
        Es = ms.layered_spec_albedo(m, ms.ms_bilinear(ms.one_minus_E(t.variant), mu, rr), ms.ms_bilinear(t.B, mu, rr),
                                    row[MAT["ld_f0"]], row[MAT["ld_f90"]], 0.0)
        assert np.max(np.abs(ms.curve_lerp(row[ms.CURVE_AT:], mu) - (1.0 - Es))) < 1e-15


# ------------------------------------------------------------------ command line

def test_cli_multiscatter_and_tables(tmp_path, capsys):
    from pbrviz_apps.cli import main

    out = tmp_path / "r.png"
    assert main(["render", "spheres", "--model", "exact", "--multiscatter", "kulla-conty", "--size", "48x32",
                 "-o", str(out)]) == 0
    assert out.is_file() and "exact+multiscatter=kulla-conty" in capsys.readouterr().out
    bad = tmp_path / "bad.png"
    assert main(["render", "spheres", "--model", "phong", "--multiscatter", "scale", "--size", "48x32",
                 "-o", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "microfacet models only" in err and len(err.strip().splitlines()) == 1 and not bad.exists()
    with pytest.raises(SystemExit) as e:
        main(["render", "spheres", "--multiscatter", "sometimes", "-o", str(bad)])
    assert e.value.code == 2 and "invalid choice" in capsys.readouterr().err
    assert main(["tables", "--check", "--points", "0"]) == 2
    assert "--points must be at least 1" in capsys.readouterr().err
    assert main(["tables", "--check", "--points", "1"]) == 0
    assert "max |recomputed - shipped|" in capsys.readouterr().out
