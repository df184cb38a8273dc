"""BRDF lobes (pbrviz.lobes, kernels/lobe.cl, pbrviz.lobe_np): values, quadrature, backends.

The mesh radius along each direction must be exactly what eval_terms reports
for the same pair of directions; the projected D must integrate to 1 on the
lobe's own grid (which is what "the grid resolves narrow lobes" means); the
float32 kernel must agree with the float64 twins on float32-rounded inputs.
"""

from __future__ import annotations

import io
import subprocess
import sys

import numpy as np
import pytest

import pbrviz
from pbrviz.lobes import (TERMS, add_context, angle_labels, grid_values, hemisphere_grid,
                          incident_arrow, incident_direction, lobe, lobe_axes, lobe_slice,
                          lobe_values, lobes, mirror_arrow, mirror_direction, surface_disc)

pv = pytest.importorskip("pyvista")

#: one preset per horizon rule and G form (zero/seed/vtk/filament; separable, Schlick-GGX,
#: VTK's, correlated) plus a Phong model
MODELS = ("exact", "learnopengl", "vtk", "filament", "blinn-phong")
N = np.array([0.0, 0.0, 1.0])


def _mat(roughness, metallic=0.5):
    return pbrviz.Material(base_color=(0.9, 0.6, 0.2), metallic=metallic, roughness=roughness)


def _eval_terms_value(model, mat, term, wi, d):
    """What eval_terms says the lobe's radius must be along each direction d."""
    if term == "D":
        return pbrviz.eval_terms(model, mat, d, d).D            # the pair whose half vector is d
    if term == "G1":
        return pbrviz.eval_terms(model, mat, np.broadcast_to(N, d.shape), d).G
    t = pbrviz.eval_terms(model, mat, np.broadcast_to(wi, d.shape), d)
    return {"G": t.G, "F": t.F.mean(axis=1), "f_r": t.f_r.mean(axis=1)}[term]


@pytest.mark.parametrize("term", TERMS)
@pytest.mark.parametrize("model", MODELS)
def test_radius_matches_eval_terms(model, term):
    rng = np.random.default_rng(7)
    for r, theta in ((0.3, 45.0), (0.08, 70.0)):
        mat, wi = _mat(r), incident_direction(theta, 25.0)
        mesh = lobe(model, mat, term, wi, resolution=(24, 48))
        idx = rng.choice(mesh.n_points, size=300, replace=False)
        d = mesh.point_data["direction"][idx]
        radius = np.linalg.norm(mesh.points[idx], axis=1)
        ref = _eval_terms_value(model, mat, term, wi, d)
        np.testing.assert_allclose(radius, ref, rtol=1e-12, atol=1e-300)
        assert np.allclose(mesh.points[idx], d * ref[:, None], rtol=1e-12, atol=1e-15)


def _hemisphere_integral(mesh, name="linear"):
    """∫ v dω on the lobe's own (theta, phi) grid: trapezoid in theta, periodic in phi."""
    theta, phi, v = grid_values(mesh, name)
    dphi = np.diff(np.concatenate([phi, [phi[0] + 2 * np.pi]]))
    w_phi = 0.5 * (dphi + np.roll(dphi, 1))                       # periodic trapezoid weights
    ring = (v * w_phi).sum(axis=1) * np.sin(theta)
    return float(np.sum(0.5 * (ring[1:] + ring[:-1]) * np.diff(theta)))


@pytest.mark.parametrize("model", ["exact", "learnopengl", "filament",
                                   pbrviz.model("exact").replace(D="beckmann")])
@pytest.mark.parametrize("roughness", [0.02, 0.1, 0.3, 0.6, 1.0])
def test_projected_D_integrates_to_one(model, roughness):
    """∫ D(h) cos θh dωh = 1 on the lobe's grid: the refinement resolves even alpha = 4e-4."""
    mesh = lobe(model, _mat(roughness), "D", incident_direction(30.0), cosine=True)
    assert _hemisphere_integral(mesh) == pytest.approx(1.0, abs=2e-3)


def test_projected_D_integrates_to_one_opencl():
    mesh = lobe("exact", _mat(0.2), "D", incident_direction(30.0), cosine=True, backend="opencl")
    assert _hemisphere_integral(mesh) == pytest.approx(1.0, abs=2e-3)


def test_grid_refines_narrow_lobes():
    """Near the peak the spacing is alpha/12; far away it is the coarse spacing."""
    r = 0.05
    alpha = r * r
    theta, phi = lobe_axes("exact", _mat(r), "D", incident_direction(30.0), resolution=(90, 180))
    assert theta[0] == 0.0 and theta[-1] == pytest.approx(np.pi / 2)
    assert np.diff(theta)[0] == pytest.approx(alpha / 12, rel=0.05)
    assert np.diff(theta).max() <= np.pi / 2 / 90 * 1.0001
    theta, phi = lobe_axes("exact", _mat(r), "f_r", incident_direction(50.0, 20.0))
    i = np.argmin(np.abs(theta - np.radians(50.0)))
    assert theta[i] == pytest.approx(np.radians(50.0)) and np.diff(theta)[i] < alpha
    # the plane of incidence is two columns of every grid
    for term in TERMS:
        _, phi = lobe_axes("exact", _mat(r), term, incident_direction(50.0, 20.0))
        assert np.any(np.isclose(phi, np.radians(20.0)))
        assert np.any(np.isclose(phi, np.radians(200.0)))


@pytest.mark.parametrize("term", TERMS)
@pytest.mark.parametrize("model", MODELS)
def test_opencl_matches_numpy(model, term):
    """float32 kernel vs float64 twins on identical float32-rounded inputs: 1e-5 of the peak."""
    for r in (0.05, 0.5):
        mat = _mat(r)
        for theta in (0.0, 60.0, 85.0):
            wi = incident_direction(theta, 30.0).astype(np.float32).astype(np.float64)
            d = lobe(model, mat, term, wi, resolution=(20, 40)).point_data["direction"]
            d = d.astype(np.float32).astype(np.float64)
            for cosine in (False, True):
                cl = lobe_values(model, mat, term, wi, d, cosine=cosine, backend="opencl")
                ref = lobe_values(model, mat, term, wi, d, cosine=cosine)
                assert cl.dtype == np.float32 and np.isfinite(cl).all()
                top = max(float(np.abs(ref).max()), 1e-30)
                err = float(np.abs(cl - ref).max()) / top
                assert err <= 1e-5, (model, term, r, theta, cosine, err)


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
def test_log_scale_is_log10_one_plus_x(backend):
    mat, wi = _mat(0.2), incident_direction(40.0)
    for term in ("D", "f_r"):
        lin = lobe("learnopengl", mat, term, wi, resolution=(24, 48), backend=backend)
        log = lobe("learnopengl", mat, term, wi, resolution=(24, 48), scale="log", backend=backend)
        v = lin.point_data["value"]
        np.testing.assert_allclose(log.point_data["value"], np.log10(1.0 + v), rtol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(log.points, axis=1), np.log10(1.0 + v),
                                   rtol=1e-12, atol=1e-300)
        np.testing.assert_allclose(log.point_data["linear"], v, rtol=0)
    # the kernel's own log (log1p in float32) agrees with the host's
    d = lin.point_data["direction"]
    k = lobe_values("learnopengl", mat, "f_r", wi, d, scale="log", backend=backend)
    np.testing.assert_allclose(k, np.log10(1.0 + lobe_values("learnopengl", mat, "f_r", wi, d,
                                                              backend=backend).astype(float)),
                               rtol=2e-6, atol=1e-7)


def test_nan_free_at_extremes():
    """Roughness 0 and 1, the light at the normal and on the horizon: finite everywhere."""
    for model in pbrviz.MODELS:
        for r in (0.0, 1.0):
            for theta in (0.0, 90.0):
                wi = incident_direction(theta, 0.0)
                for term in TERMS:
                    for scale, cosine in (("linear", False), ("log", True)):
                        mesh = lobe(model, _mat(r, 1.0), term, wi, resolution=(12, 24),
                                    scale=scale, cosine=cosine)
                        assert np.isfinite(mesh.points).all(), (model, r, theta, term)
                        assert int(mesh.field_data["nonfinite"][0]) == 0
                        assert (mesh.point_data["value"] >= 0).all()


def test_nan_free_at_extremes_opencl():
    for model in ("learnopengl", "vtk", "exact"):
        for r in (0.0, 1.0):
            for theta in (0.0, 90.0):
                for term in TERMS:
                    mesh = lobe(model, _mat(r, 1.0), term, incident_direction(theta), backend="opencl",
                                resolution=(12, 24))
                    assert np.isfinite(mesh.points).all() and int(mesh.field_data["nonfinite"][0]) == 0


def test_mesh_layout():
    mesh = lobe("exact", _mat(0.3), "f_r", incident_direction(45.0, 10.0), resolution=(10, 20),
                refine=False)
    assert mesh.n_points == 1 + 10 * 20 and mesh.is_all_triangles
    assert mesh.n_cells == 20 + 2 * 20 * 9
    for name in ("value", "linear", "theta", "phi", "direction"):
        assert name in mesh.point_data
    assert mesh.field_data["term"][0] == "f_r" and mesh.field_data["model"][0] == "exact"
    d = mesh.point_data["direction"]
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, rtol=1e-12)
    assert (d[:, 2] >= -1e-12).all()


def test_overlay_of_models_and_terms():
    mb = lobes(["learnopengl", "exact"], _mat(0.3), ["D", "f_r"], incident_direction(45.0),
               resolution=(12, 24))
    assert isinstance(mb, pv.MultiBlock)
    assert mb.keys() == ["learnopengl:D", "learnopengl:f_r", "exact:D", "exact:f_r"]


def test_plane_of_incidence_slice_uses_the_mesh_numbers():
    from pbrviz.plots import plot_lobe_polar

    wi = incident_direction(45.0, 30.0)
    mesh = lobe("exact", _mat(0.3), "f_r", wi, resolution=(30, 60))
    ang, val = lobe_slice(mesh)
    assert ang[0] == pytest.approx(-90.0) and ang[-1] == pytest.approx(90.0)
    assert np.all(np.diff(ang) >= 0)
    # the mirror side carries the specular peak: the slice's maximum is near +45°
    assert ang[np.argmax(val)] == pytest.approx(45.0, abs=6.0)
    # every slice value is a value of the mesh itself
    assert np.isin(val, mesh.point_data["value"]).all()
    fig = plot_lobe_polar(lobes(["learnopengl", "exact"], _mat(0.3), "f_r", wi, resolution=(30, 60)))
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    assert buf.getvalue()[:8] == b"\x89PNG\r\n\x1a\n"


def test_context_geometry():
    wi = incident_direction(60.0, 45.0)
    arrow = incident_arrow(wi, length=1.25)
    # the arrow runs from 1.25 wi to the origin: its far end is at 1.25 wi
    far = arrow.points[np.argmax(arrow.points @ wi)]
    assert far @ wi == pytest.approx(1.25, abs=0.05)
    m = mirror_arrow(wi, length=1.25)
    tip = m.points[np.argmax(m.points @ mirror_direction(wi))]
    assert tip @ mirror_direction(wi) == pytest.approx(1.25, abs=1e-6)
    assert mirror_direction(wi) == pytest.approx(np.array([-wi[0], -wi[1], wi[2]]))
    disc = surface_disc(1.3)
    assert np.allclose(disc.points[:, 2], 0.0) and disc.bounds[1] == pytest.approx(1.3)
    grid = hemisphere_grid(1.0, theta_step=30.0, phi_step=90.0)
    assert grid.n_lines == 3 + 4
    np.testing.assert_allclose(np.linalg.norm(grid.points, axis=1), 1.0, rtol=1e-12)
    pts, labels = angle_labels(1.0)
    assert len(pts) == len(labels) and "θ 30°" in labels and "φ 90°" in labels
    p = pv.Plotter(off_screen=True, window_size=(200, 200))
    try:
        actors = add_context(p, wi)
        assert {"disc", "grid", "incident", "mirror", "labels"} <= set(actors)
        assert all(not actors[k].GetPickable() for k in ("disc", "grid", "incident", "mirror"))
    finally:
        p.close()


def test_bad_input_is_reported():
    wi = incident_direction(30.0)
    with pytest.raises(ValueError, match="term must be one of D, G1, G, F, f_r"):
        lobe("exact", _mat(0.3), "V", wi)
    with pytest.raises(ValueError, match="scale must be one of linear, log"):
        lobe("exact", _mat(0.3), "D", wi, scale="db")
    with pytest.raises(ValueError, match="backend must be one of"):
        lobe("exact", _mat(0.3), "D", wi, backend="cuda")
    with pytest.raises(ValueError, match="upper hemisphere"):
        lobe("exact", _mat(0.3), "f_r", [0.0, 0.5, -0.5])
    with pytest.raises(ValueError, match="finite non-zero"):
        lobe("exact", _mat(0.3), "f_r", [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="resolution"):
        lobe("exact", _mat(0.3), "f_r", wi, resolution=(1, 2))


def test_import_pbrviz_does_not_import_pyvista():
    code = ("import sys, pbrviz, pbrviz.lobes, pbrviz.plots; "
            "assert 'pyvista' not in sys.modules and 'vtk' not in sys.modules, 'pyvista imported'")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)
