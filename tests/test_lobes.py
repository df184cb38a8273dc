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
from pbrviz.lobe_plot import (add_context, angle_labels, hemisphere_grid, incident_arrow, mirror_arrow,
                              surface_disc)
from pbrviz.lobes import (TERMS, grid_values, incident_direction, lobe, lobe_axes, lobe_slice,
                          lobe_values, lobes, mirror_direction)

pv = pytest.importorskip("pyvista")

#: one preset per horizon rule and G form (zero/seed/vtk/filament; separable, Schlick-GGX,
#: VTK's, correlated) plus a Phong model
MODELS = ("exact", "learnopengl", "vtk", "filament", "blinn-phong")
N = np.array([0.0, 0.0, 1.0])


def _mat(roughness, metallic=0.5):
    return pbrviz.Material(base_color=(0.9, 0.6, 0.2), metallic=metallic, roughness=roughness)


@pytest.mark.parametrize("term", TERMS)
@pytest.mark.parametrize("model", MODELS)
def test_mesh_radius_is_the_lobe_value(model, term):
    """The mesh point along each direction d is d * lobe_values(d): the mesh draws the numbers."""
    rng = np.random.default_rng(7)
    for r, theta in ((0.3, 45.0), (0.08, 70.0)):
        mat, wi = _mat(r), incident_direction(theta, 25.0)
        mesh = lobe(model, mat, term, wi, resolution=(24, 48))
        idx = rng.choice(mesh.n_points, size=300, replace=False)
        d = mesh.point_data["direction"][idx]
        radius = np.linalg.norm(mesh.points[idx], axis=1)
        ref = lobe_values(model, mat, term, wi, d)
        np.testing.assert_allclose(radius, ref, rtol=1e-12, atol=1e-300)
        assert np.allclose(mesh.points[idx], d * ref[:, None], rtol=1e-12, atol=1e-15)


# ---------------------------------------------------------------- independent values
# Each lobe term written out here from docs/design/formulas.md (and VTK's
# vtkPBRFunctions.glsl for its visibility), not through pbrviz: tan, Lambda and the
# seed's k are spelled as in the references, so a wrong dispatch in pbrviz (a D, G
# or F other than the model's) cannot agree with them.

def _angles(d):
    c = np.clip(d[:, 2], -1.0, 1.0)
    return c, np.sqrt(np.maximum(1.0 - c * c, 0.0)) / c      # cos, tan


def _ggx(c, t, a):            # alpha^2 / (pi cos^4 (alpha^2 + tan^2)^2)
    return a * a / (np.pi * c ** 4 * (a * a + t * t) ** 2)


def _beckmann(c, t, a):       # exp(-tan^2 / alpha^2) / (pi alpha^2 cos^4)
    return np.exp(-(t * t) / (a * a)) / (np.pi * a * a * c ** 4)


def _lam(t, a):               # Smith Lambda for GGX
    return (np.sqrt(1.0 + a * a * t * t) - 1.0) / 2.0


def _expected(model, term, r, wi, d):
    """The lobe value from the reference formulas, for the cases listed in CASES."""
    a = r * r
    c, t = _angles(d)
    ci, ti = _angles(wi[None, :])
    if term == "D":
        if model in ("exact", "vtk-bytes"):
            return _ggx(c, t, a)
        if model == "beckmann":
            return _beckmann(c, t, a)
        if model == "blinn-phong":          # D holds the specular lobe NoH^shininess, here h = d
            return c ** 32.0
    if term == "G1":
        if model == "exact":                # 2 / (1 + sqrt(1 + alpha^2 tan^2))
            return 2.0 / (1.0 + np.sqrt(1.0 + a * a * t * t))
        if model == "learnopengl":          # x / (x (1 - k) + k), k = (r + 1)^2 / 8
            k = (r + 1.0) ** 2 / 8.0
            return c / (c * (1.0 - k) + k)
        if model == "vtk":                  # 4 NoL NoV V with VTK's a2 = r^2 (alpha = r), NoL = 1
            a2 = r * r
            return 2.0 * c / (np.sqrt(c * c * (1.0 - a2) + a2) + c)
    if term == "G":
        if model == "filament":             # height-correlated 1 / (1 + Lambda(wi) + Lambda(wo))
            return 1.0 / (1.0 + _lam(ti, a) + _lam(t, a))
        if model == "exact":
            return 2.0 / (1.0 + np.sqrt(1.0 + a * a * ti * ti)) * 2.0 / (1.0 + np.sqrt(1.0 + a * a * t * t))
    h = wi[None, :] + d
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    voh, noh = np.sum(d * h, axis=1), h[:, 2]
    albedo, metal = np.array([0.9, 0.6, 0.2]), 0.5
    f0 = 0.04 + (albedo - 0.04) * metal     # mix(0.04, albedo, metallic)
    F = f0[None, :] + (1.0 - f0[None, :]) * (1.0 - voh[:, None]) ** 5
    if term == "F" and model == "learnopengl":
        return F.mean(axis=1)
    if term == "f_r" and model == "learnopengl":
        k = (r + 1.0) ** 2 / 8.0
        g1 = lambda x: x / (x * (1.0 - k) + k)  # noqa: E731
        tn = np.sqrt(1.0 - noh * noh) / noh
        spec = _ggx(noh, tn, a)[:, None] * (g1(ci) * g1(c))[:, None] * F / (4.0 * c * ci + 1e-4)[:, None]
        return (spec + (1.0 - F) * (1.0 - metal) * albedo[None, :] / np.pi).mean(axis=1)
    raise AssertionError(f"no reference for {model} {term}")


CASES = [("exact", "D"), ("vtk-bytes", "D"), ("beckmann", "D"), ("blinn-phong", "D"),
         ("exact", "G1"), ("learnopengl", "G1"), ("vtk", "G1"), ("filament", "G"), ("exact", "G"),
         ("learnopengl", "F"), ("learnopengl", "f_r")]


def _case_model(name):
    from pbrviz.render.vtk_backend import vtk_bytes_model

    if name == "vtk-bytes":
        return vtk_bytes_model()
    if name == "beckmann":
        return pbrviz.model("exact").replace(D="beckmann")
    return name


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
@pytest.mark.parametrize("model,term", CASES)
def test_lobe_values_match_reference_formulas(model, term, backend):
    """Each term against its closed form (not against pbrviz's own composition)."""
    rng = np.random.default_rng(3)
    ct = rng.uniform(np.cos(np.radians(80.0)), 1.0, 64)        # directions above 10 degrees
    ph = rng.uniform(0.0, 2 * np.pi, 64)
    st = np.sqrt(1.0 - ct * ct)
    d = np.stack([st * np.cos(ph), st * np.sin(ph), ct], axis=1)
    wi = incident_direction(35.0, 20.0)
    if backend == "opencl":          # the kernel sees float32 inputs: give the reference the same
        d = d.astype(np.float32).astype(np.float64)
        wi = wi.astype(np.float32).astype(np.float64)
    r = 0.3
    got = lobe_values(_case_model(model), _mat(r), term, wi, d, backend=backend)
    ref = _expected(model, term, r, wi, d)
    rtol = 1e-10 if backend == "numpy" else 2e-5
    np.testing.assert_allclose(got, ref, rtol=rtol, atol=1e-300 if backend == "numpy" else 1e-7)


def test_ggx_vtk_lobe_is_ggx_not_beckmann():
    """A bug once found: vtk-bytes' D lobe at theta_h = 0.3 rad, r = 0.3 drew a
    Beckmann lobe on OpenCL (3.5e-4) and raised KeyError on NumPy; GGX gives 0.28735."""
    from pbrviz.render.vtk_backend import vtk_bytes_model

    h = np.array([[np.sin(0.3), 0.0, np.cos(0.3)]])
    a2 = 0.3 ** 4
    ggx = a2 / (np.pi * ((a2 - 1.0) * np.cos(0.3) ** 2 + 1.0) ** 2)     # 0.2873477...
    for backend in ("numpy", "opencl"):
        v = lobe_values(vtk_bytes_model(), pbrviz.Material(roughness=0.3), "D", [0.0, 0.0, 1.0], h,
                        backend=backend)
        assert v[0] == pytest.approx(ggx, rel=2e-6), backend


def _all_models():
    from pbrviz.render.vtk_backend import vtk_bytes_model

    return list(pbrviz.MODELS) + [vtk_bytes_model()]


#: the quick suite's (model, term) pairs besides every model's f_r (which runs its D, G
#: and F together): each term on the models whose form of it is their own. Every pair
#: is a kernel build (LOBE_TERM is a define): the full product, 72 builds, is slow
QUICK_TERMS = {("vtk-bytes", "D"), ("learnopengl", "D"), ("filament", "G1"), ("vtk", "G1"),
               ("learnopengl", "G"), ("exact", "G"), ("exact", "F"), ("filament", "f_base"),
               ("vtk", "f_coat"), ("exact", "f_coat"), ("exact", "f_sheen"), ("filament", "f_sheen")}


def _model_terms():
    for m in _all_models():
        name = getattr(m, "name", m)
        for term in TERMS:
            quick = term == "f_r" or (name, term) in QUICK_TERMS
            yield pytest.param(m, term, id=f"{name}-{term}", marks=() if quick else pytest.mark.slow)


@pytest.mark.parametrize("model, term", _model_terms())
def test_every_model_every_term_opencl_matches_numpy(model, term):
    """Every preset (and vtk-bytes) x every term: the float32 kernel (lobe.cl, terms from
    eval_model) against the float64 twin (lobe_np, terms from compose.eval_model), on the
    same float32-rounded inputs, within 1e-5 of the lobe's peak. D forms written in the
    textbook order (ggx-vtk, ggx-textbook, ggx-seed: pbrviz.stress.KNOWN_UNSTABLE) cancel
    near the peak, where their condition number in cos theta_h is ~4 / alpha^2 (the
    conditioning section of pbrviz.stress): they get 16 u / alpha^2 (u = 2^-24), 1.2e-4 here."""
    r = 0.3
    mat = _mat(r)
    textbook = getattr(pbrviz.model(model), "D", "") in ("ggx-vtk", "ggx-textbook", "ggx-seed")
    tol = 16 * 2.0 ** -24 / r ** 4 if textbook and term in ("D", "f_r", "f_base") else 1e-5
    wi = incident_direction(50.0, 30.0).astype(np.float32).astype(np.float64)
    d = lobe(model, mat, term, wi, resolution=(12, 24)).point_data["direction"]
    d = d.astype(np.float32).astype(np.float64)
    cl = lobe_values(model, mat, term, wi, d, backend="opencl")
    ref = lobe_values(model, mat, term, wi, d)
    assert cl.dtype == np.float32 and np.isfinite(cl).all()
    top = max(float(np.abs(ref).max()), 1e-30)
    assert float(np.abs(cl - ref).max()) / top <= tol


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


@pytest.mark.parametrize("model, term", _model_terms())
def test_nan_free_at_extremes_opencl(model, term):
    """The kernels of test_every_model_every_term_opencl_matches_numpy's pairs (the same
    builds), at roughness 0 and 1 with the light at the normal and on the horizon."""
    for r in (0.0, 1.0):
        for theta in (0.0, 90.0):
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


def test_angle_labels_draw_what_the_label_placement_mapper_draws():
    """AngleLabels (a text mapper per label, placed in Python before each render) against
    what it replaced: ``add_point_labels(..., shape=None, always_visible=True)`` (a
    vtkLabelPlacementMapper). The same pixels from three views, overlapping labels left
    out alike (from the default view "φ 90°" sits on "θ 90°"), and the labels follow the
    camera."""
    from pbrviz.lobe_plot import font_file

    p = pv.Plotter(off_screen=True, window_size=(256, 256), lighting="light kit")
    try:
        p.disable_anti_aliasing()
        p.set_background("black")
        ctx = add_context(p, incident_direction(45.0), labels=True, font_size=11)
        new = ctx["labels"]
        pts, text = angle_labels(1.0)
        old = p.add_point_labels(pts, text, font_size=11, text_color="#dde3ea", shape=None,
                                 show_points=False, always_visible=True, name="old",
                                 pickable=False, font_file=font_file())
        p.show(auto_close=False)

        def frame(old_on, new_on):
            old.SetVisibility(old_on)
            new.visible = new_on
            p.render_window.Render()
            return np.asarray(p.screenshot(None, return_img=True)).astype(int)

        p.camera_position = [(1.0, -4.05, 2.35), (0.0, 0.0, 0.3), (0.0, 0.0, 1.0)]
        placed = []
        for azimuth in (0.0, 70.0, -150.0):
            p.camera.Azimuth(azimuth)
            p.renderer.ResetCameraClippingRange()
            a, b, none = frame(True, False), frame(False, True), frame(False, False)
            assert np.abs(a - none).max() > 100                 # the labels are drawn ...
            np.testing.assert_array_equal(a, b)                  # ... and drawn alike
            frame(False, True)
            placed.append({i: tuple(new.actors[i].GetPosition()) for i in new.placed})
        assert 4 not in placed[0] and 2 in placed[0]             # φ 90° left out, θ 90° kept
        assert placed[0] != placed[1] != placed[2]               # they follow the camera
        assert all(not a.GetPickable() for a in new.actors)
    finally:
        p.close()


def test_flat_lit_colour_draws_what_the_lights_draw():
    """The disc unlit in FlatLitColour's colour against the disc lit by the light kit (VTK's
    per-pixel lighting): the same pixels from above, from a turned camera and from below
    (two-sided lighting); the colour changes with the view as the lit one does."""
    from pbrviz.lobe_plot import FlatLitColour

    p = pv.Plotter(off_screen=True, window_size=(160, 160), lighting="light kit")
    try:
        p.disable_anti_aliasing()
        disc = add_context(p, incident_direction(45.0), labels=False)["disc"]
        disc.prop.opacity = 1.0
        p.show(auto_close=False)
        p.camera_position = [(1.0, -4.05, 2.35), (0.0, 0.0, 0.3), (0.0, 0.0, 1.0)]
        a0, c0 = disc.prop.ambient, disc.prop.color
        flat = FlatLitColour(disc, p.renderer, (0.0, 0.0, 1.0))
        colours = []
        for azimuth, elevation in ((0.0, 0.0), (80.0, 25.0), (-120.0, -70.0)):
            p.camera.Azimuth(azimuth)                 # moved, then drawn unlit at once
            p.camera.Elevation(elevation)
            p.renderer.ResetCameraClippingRange()
            p.render_window.Render()
            ours = np.asarray(p.screenshot(None, return_img=True)).astype(int)
            assert not disc.prop.lighting
            p.renderer.RemoveObserver(flat._observer)   # the same view lit, for reference
            disc.prop.lighting, disc.prop.ambient, disc.prop.color = True, a0, c0
            p.render_window.Render()
            lit = np.asarray(p.screenshot(None, return_img=True)).astype(int)
            np.testing.assert_array_equal(lit, ours)
            colours.append(flat.colour)
            disc.prop.lighting, disc.prop.ambient, disc.prop.color = False, 0.0, flat.colour
            flat._observer = p.renderer.AddObserver("StartEvent", flat._on_start)
        assert len(set(colours)) == 3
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


def test_lobe_faces_are_the_fan_and_the_quads_between_rows():
    """The lobe's connectivity (pbrviz.lobes._faces, cached per grid size): the pole fan
    (0, 1 + j, 1 + (j + 1) % n_phi), then for the quad of rows r, r + 1 at column j every
    (a, d, c) triangle, then every (a, c, b), a/b = row r at j / j + 1, d/c = row r + 1: the
    legacy cell array written here with NumPy's stacking, byte for byte, read-only."""
    from pbrviz.lobes import _faces

    def written_out(nt_rows, nphi):
        j = np.arange(nphi)
        jn = (j + 1) % nphi
        fan = np.stack([np.zeros(nphi, int), 1 + j, 1 + jn], -1)
        r = np.arange(nt_rows - 1)[:, None]
        a, b = 1 + r * nphi + j, 1 + r * nphi + jn
        c, d = 1 + (r + 1) * nphi + jn, 1 + (r + 1) * nphi + j
        quads = np.concatenate([np.stack([a, d, c], -1).reshape(-1, 3),
                                np.stack([a, c, b], -1).reshape(-1, 3)])
        tris = np.concatenate([fan, quads])
        return np.hstack([np.full((len(tris), 1), 3), tris]).ravel()

    for nt_rows, nphi in ((1, 4), (2, 4), (3, 6), (91, 180), (117, 250)):
        got = _faces.__wrapped__(nt_rows, nphi)
        ref = written_out(nt_rows, nphi)
        assert got.dtype == ref.dtype == np.int64 and not got.flags.writeable
        np.testing.assert_array_equal(got, ref)
    mesh = lobe("learnopengl", pbrviz.Material(roughness=0.3), "f_r", incident_direction(40.0))
    n_theta, n_phi = len(mesh.field_data["theta_axis"]), len(mesh.field_data["phi_axis"])
    np.testing.assert_array_equal(mesh.faces, written_out(n_theta - 1, n_phi))
