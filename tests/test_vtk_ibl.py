"""VTK's image-based lighting and its reproduction, the ``vtk`` IBL variant
(pbrviz/ibl/vtk_model.py; the VTK side in pbrviz/render/vtk_backend/environment.py).

Three kinds of check:

* the pieces against numbers that do not come from the reproduction: VTK's
  source formulas (sample counts), an independent float64 quadrature of the
  BRDF table (reference/ibl-and-energy.md) and the closed-form SH-9
  irradiance of a clamped-cosine sky;
* the reproduction's tables against VTK's own, read back from the GPU
  (``vtkTextureObject.Download``) after a render;
* VTK's image against the variant on VTK's own surface (``pbrviz.crosscheck``),
  on the built-in environments, the issue's bar: >= 99 % of interior pixels
  within 2 levels.

Maps and images are small (32-row maps, <= 96² images) to keep the suite fast.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pbrviz.ibl import vtk_model as vi
from pbrviz.render.vtk_backend import environment as ve


def _cos_sky(H):
    """L(w) = max(0, w . up) as an equirectangular (H, 2H, 3) map (row 0 = up)."""
    th = (np.arange(H) + 0.5) / H * np.pi
    return np.repeat(np.maximum(np.cos(th), 0.0)[:, None, None], 2 * H, 1).repeat(3, 2)


# ----------------------------------------------------------------------------- pieces, no VTK

def test_hammersley_and_sample_counts_follow_vtk_source():
    # vtkPBRPrefilterTexture.cxx: nbSamples = r * 512 / (0.65 r + 0.35) + 1 at r = mip / 5
    # by hand: 0.2*512/0.48 + 1 = 214.3, 0.4*512/0.61 + 1 = 336.7, 0.6: 416.1, 0.8: 471.8
    assert [vi.prefilter_samples(k / 5) for k in range(5)] == [1, 214, 336, 416, 471]
    h = vi.hammersley(8)
    assert h[:, 0].tolist() == [k / 8 for k in range(8)]
    # radical inverse in base 2: 0, .5, .25, .75, .125, .625, .375, .875
    assert h[:, 1].tolist() == [0, 0.5, 0.25, 0.75, 0.125, 0.625, 0.375, 0.875]


@pytest.mark.parametrize("mu, r, A, B", [(0.5, 0.5, 0.72853, 0.018546),
                                         (0.9, 0.25, 0.98716, 5.933e-5),
                                         (0.1, 1.0, 0.54436, 0.013552)])
def test_lut_is_learnopengl_table_within_its_sampling_error(mu, r, A, B):
    """VTK's table (Schlick-GGX k = r²/2, 1024 Hammersley samples, RG16) against the float64
    quadrature in reference/ibl-and-energy.md. Measured: |dA| <= 1.6e-3, |dB| <= 6.1e-5 (the
    1024-point estimate plus bilinear lookup); a wrong k ((r+1)²/8) moves A by > 1e-2."""
    a, b = vi.vtk_lut_lookup(np.array([mu]), r)[0]
    assert abs(a - A) < 2.5e-3
    assert abs(b - B) < 1e-4


def test_sh_irradiance_of_cosine_sky_is_ramamoorthi_closed_form():
    """L = max(0, w.up): the SH-9 irradiance over pi at n = up is 1/4 + 1/3 + 5/64 = 127/192
    (exact irradiance: E/pi = 2/3, so SH-9 is 0.78 % low there); at the horizon 1/4 - 5/128.
    The 32-row map's own discretisation error is < 1e-3."""
    u = vi.vtk_sh_uniforms(vi.vtk_sh9(_cos_sky(32)))
    e = vi.vtk_sh_irradiance(u, np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]))
    np.testing.assert_allclose(e[:, 0], [127 / 192, 1 / 4 - 5 / 128, 0.0], atol=1e-3)
    assert np.allclose(e[:, 0], e[:, 1]) and np.allclose(e[:, 0], e[:, 2])


def test_cube_faces_round_trip():
    rng = np.random.default_rng(3)
    d = rng.normal(size=(500, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    face, s, t = vi._cube_face_st(d)
    back = np.zeros_like(d)
    for f in range(6):
        sel = face == f
        back[sel] = vi.cube_face_dirs(f, s[sel], t[sel])
    back /= np.linalg.norm(back, axis=-1, keepdims=True)
    np.testing.assert_allclose(back, d, atol=1e-12)


def test_cube_sampling_of_a_constant_map_is_exact_and_seamless():
    lv = [np.full((6, n, n, 3), 0.25) for n in (8, 4, 2)]
    rng = np.random.default_rng(4)
    d = rng.normal(size=(300, 3))
    out = vi.cube_sample_lod(lv, d, rng.uniform(0, 2, 300))
    np.testing.assert_allclose(out, 0.25, rtol=0, atol=1e-15)


def test_uniform_map_prefilter_and_sh_are_constant():
    """A constant map: the prefilter is exactly constant; VTK's SH is not quite: the sin-weighted
    midpoint sum over rows leaks into the l = 2 terms, an error ~ 1/H² that VTK has too (measured:
    0.84 % at 8 rows, 0.20 % at 16, 0.050 % at 32; up (y) brighter, the horizon darker)."""
    for H, tol in ((8, 9e-3), (32, 6e-4)):
        L = np.full((H, 2 * H, 3), 0.5, np.float32)
        tb = vi.vtk_ibl_tables(L)
        for lv in tb.prefilter:
            np.testing.assert_allclose(lv, 0.5, rtol=0, atol=1e-12)   # 0.5 is exact in half floats
        e = vi.vtk_sh_irradiance(tb.sh_uniforms, np.eye(3))
        np.testing.assert_allclose(e, 0.5, rtol=tol)
        assert e[1, 0] > 0.5 > e[0, 0]


def test_shading_has_no_nan_for_one_bright_pixel_map():
    L = np.zeros((8, 16, 3), np.float32)
    L[2, 5] = 1e4
    tb = vi.vtk_ibl_tables(L)
    rng = np.random.default_rng(5)
    N = rng.normal(size=(200, 3))
    N /= np.linalg.norm(N, axis=-1, keepdims=True)
    for r in (0.0, 0.3, 1.0):
        c = vi.shade_vtk_ibl(tb, N, np.broadcast_to([0.0, 0.0, 1.0], N.shape),
                             albedo=(0.5, 0.5, 0.5), metallic=0.5, roughness=r)
        assert np.all(np.isfinite(c)) and np.all(c >= 0)


def test_environment_matrix_matches_pbrviz_convention():
    """pbrviz looks d up at u = 0.5 + (phi(R d) + rotation)/2 pi (pbrviz.ibl); VTK at phi(M d)."""
    envmap = pytest.importorskip("pbrviz.envmap_np")
    from pbrviz.ibl import env_frame

    rng = np.random.default_rng(6)
    d = rng.normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    ident = env_frame()
    for up, rot in (((0, 1, 0), 0.0), ((0, 1, 0), 90.0), ((0, 1, 0), -33.0), ((0, 0, 1), 40.0)):
        frame = env_frame(up, rot)
        M = vi.vtk_environment_matrix(frame)
        u1, v1 = envmap.env_dir_to_uv(d, frame)
        u2, v2 = envmap.env_dir_to_uv(d @ M.T, ident)
        du = (u1 - u2 + 0.5) % 1.0 - 0.5
        np.testing.assert_allclose(du, 0.0, atol=1e-12)
        np.testing.assert_allclose(v1, v2, atol=1e-12)


# ----------------------------------------------------------------------------- against VTK

pv = pytest.importorskip("pyvista")


def _sky_map(H=32):
    pytest.importorskip("pbrviz.ibl")
    from pbrviz.ibl import Environment, environment_map

    return environment_map(Environment(map="sky", resolution=H))


def test_tables_equal_vtks_own_gpu_tables():
    """VTK's LUT, SH and prefiltered cube read back from the GPU after one render.

    SH: computed on the CPU in both, equal in float32. Prefilter: equal up to
    half-float rounding and llvmpipe's 8-bit bilinear weights (|diff| <= max(L)/256,
    measured <= 0.08 for a sun of 30 on the 32-row map). LUT: within 1.5/65535 (RG16
    rounding) where roughness >= 0.1; at the first NdV columns of smaller roughness
    VTK's float32 differs by up to ~60/65535 (grazing NdV = 0.001, silhouettes only)."""
    L = _sky_map(32)
    g = ve.vtk_gpu_tables(L)
    assert (g["lut_size"], g["lut_samples"], g["levels"], g["max_samples"]) == (512, 1024, 5, 512)
    assert g["prefilter_size"] == 32                      # the map's height
    tb = vi.vtk_ibl_tables(L)
    # same double sums; only the summation order (VTK's SMP threads) differs: ~1e-16 on zeros
    np.testing.assert_allclose(tb.sh, g["sh"], rtol=1e-6, atol=1e-12)
    assert [p.shape for p in g["prefilter"]] == [p.shape for p in tb.prefilter]
    bound = float(L.max()) / 256.0
    for k, (mine, gpu) in enumerate(zip(tb.prefilter, g["prefilter"])):
        d = np.abs(mine - gpu)
        assert d.max() <= bound + 2e-3 * np.abs(gpu).max(), (k, d.max())
        assert np.mean(d <= 1e-3 * np.maximum(np.abs(gpu), 1e-3)) > 0.3   # many bit-equal-ish
    rows = [52, 100, 256, 511]
    d = np.abs(vi.vtk_lut_rows(rows) - g["lut"][rows]) * 65535
    assert d.max() < 1.5


def _env_scene(env, *, size=72):
    from pbrviz.models import Material
    from pbrviz.scene.types import Camera, Scene, Sphere

    mats = {"mirror": Material(base_color=(0.95, 0.95, 0.95), metallic=1.0, roughness=0.05),
            "plastic": Material(base_color=(0.8, 0.3, 0.2), metallic=0.0, roughness=0.5),
            "gold": Material(base_color=(1.0, 0.78, 0.34), metallic=1.0, roughness=0.35),
            "chalk": Material(base_color=(0.3, 0.5, 0.8), metallic=0.0, roughness=1.0)}
    objs = [Sphere((-1.1, 1.1, 0), 1.0, "mirror"), Sphere((1.1, 1.1, 0), 1.0, "plastic"),
            Sphere((-1.1, -1.1, 0), 1.0, "gold"), Sphere((1.1, -1.1, 0), 1.0, "chalk")]
    return Scene(camera=Camera(position=(0, 0, 8.5)), lights=[], objects=objs, materials=mats,
                 ambient=0.0, model="vtk", environment=env, width=size, height=size,
                 name="env-spheres")


@pytest.mark.parametrize("name", ["uniform", "studio", "sky"])
def test_crosscheck_builtin_environments(name):
    """The issue's target on the built-in maps: >= 99 % of interior pixels within 2 levels.

    Measured at 72² with 32-row maps (0.0 % of pixels are off by more than 1 level):
    uniform 100 % byte-identical; studio and sky >= 97 % identical, 100 % within 1.
    """
    ibl = pytest.importorskip("pbrviz.ibl")
    from pbrviz.crosscheck import crosscheck

    bg = name == "sky"        # drawn behind the scene (VTK: a vtkSkybox; pbrviz: vtk_background)
    rep = crosscheck(_env_scene(ibl.Environment(map=name, resolution=32, background=bg)),
                     size=(72, 72))
    assert rep.interior_pixels > 1500
    assert rep.environment is not None and rep.ibl["prefilter_levels"] == 5
    assert rep.within_2_fraction >= 0.99
    assert rep.max_byte_diff <= 2
    if name == "uniform":
        assert rep.identical_fraction >= 0.999
    else:
        assert rep.identical_fraction >= 0.9
    if bg:  # the image's top rows are background: VTK's skybox, orientation and gamma included
        d = np.abs(rep.vtk_image[:6].astype(int) - rep.pbrviz_image[:6].astype(int)).max(-1)
        assert rep.vtk_image[:6].std() > 2 and np.mean(d <= 1) >= 0.99


def test_bright_patch_lands_where_pbrviz_says():
    """Orientation, independently of the reproduction: a map black but for one bright patch,
    a mirror sphere rendered by VTK; every bright pixel's reflection direction (VTK's own
    normals) must look up the patch in pbrviz's convention (pbrviz.ibl env_dir_to_uv), also
    with rotation about up and with another up axis."""
    ibl = pytest.importorskip("pbrviz.ibl")
    from pbrviz.envmap_np import env_dir_to_uv
    from pbrviz.models import Material
    from pbrviz.render.vtk_backend import render_vtk_frame
    from pbrviz.scene.types import Camera, Scene, Sphere

    H = 32
    L = np.zeros((H, 2 * H, 3), np.float32)
    L[9:13, 38:44] = 50.0                      # theta 51-73 deg, phi 34-68 deg
    mats = {"m": Material(base_color=(1.0, 1.0, 1.0), metallic=1.0, roughness=0.0)}
    for up, rot in (((0, 1, 0), 0.0), ((0, 1, 0), 60.0), ((0, 0, 1), 30.0)):
        env = ibl.Environment(map="uniform", data=L, rotation=rot, up=up, background=False)
        sc = Scene(camera=Camera(position=(0, 0, 5)), lights=[], objects=[Sphere(material="m")],
                   materials=mats, ambient=0.0, model="vtk", environment=env)
        fr = render_vtk_frame(sc, 64, 64)
        bright = (fr.image.min(-1) > 200) & (fr.actor >= 0)
        assert bright.sum() >= 3, (up, rot)
        R = fr.view_matrix[:3, :3]
        N = fr.normal_vc[bright] @ R
        V = -fr.position_vc[bright]
        V = (V / np.linalg.norm(V, axis=-1, keepdims=True)) @ R
        refl = 2 * np.sum(N * V, -1)[:, None] * N - V
        u, v = env_dir_to_uv(refl, env.frame())
        rows, cols = np.floor(v * H), np.floor(u * 2 * H)
        # two bilinear steps (map -> cube texels -> pixel) blur the patch by up to ~2 texels
        assert np.all((rows >= 7) & (rows <= 14) & (cols >= 36) & (cols <= 45)), (up, rot)


@pytest.mark.slow
def test_vtk_default_anisotropy_is_what_breaks_agreement():
    """With vtkTexture's default MaximumAnisotropicFiltering of 4, llvmpipe filters the
    prefilter's textureLod lookups anisotropically from the full-screen pass's derivatives
    (GLSL defines them as zero there), which this reproduction does not (and need not) model.
    Measured at 72², 32-row studio map: 87.7 % within 2 levels (max 48 levels off) instead of
    100 %; at 128² with 128-row maps 93.4 % (studio) and 92.3 % (sky)."""
    ibl = pytest.importorskip("pbrviz.ibl")
    from pbrviz.crosscheck import crosscheck

    scene = _env_scene(ibl.Environment(map="studio", resolution=32, background=False))
    old = ve.ENV_ANISOTROPY
    try:
        ve.ENV_ANISOTROPY = 4.0
        worse = crosscheck(scene, size=(72, 72))
    finally:
        ve.ENV_ANISOTROPY = old
    good = crosscheck(scene, size=(72, 72))
    assert good.within_2_fraction >= 0.99
    assert worse.within_2_fraction < 0.95 and worse.max_byte_diff > 10


def test_environment_pass_on_world_gbuffer_matches_vtk():
    """vtk_environment_pass (the entry point for a render path, world coordinates, V from the
    camera position) on the world-space G-buffer render_vtk reads back from VTK: VTK's image
    again (>= 99 % of interior pixels within 2 levels), and the skybox behind."""
    ibl = pytest.importorskip("pbrviz.ibl")
    from pbrviz.crosscheck import interior_mask
    from pbrviz.render.shade_np import encode_gamma, quantize8
    from pbrviz.render.vtk_backend import quantize_colors, render_vtk

    scene = _env_scene(ibl.Environment(map="studio", resolution=32, rotation=25.0,
                                       background=True), size=64)
    res = render_vtk(scene, size=(64, 64))
    lin, bg = vi.vtk_environment_pass(res.gbuffer, quantize_colors(scene)[0])
    mine = quantize8(encode_gamma(np.where(res.mask[..., None], lin, bg), 1 / 2.2))
    d = np.abs(mine.astype(int) - res.image.astype(int)).max(-1)
    ids = np.where(res.mask, res.gbuffer.material_id, -1)
    inner = interior_mask(ids, 2)
    assert inner.sum() > 800
    assert np.mean(d[inner] <= 2) >= 0.99
    assert np.mean(d[~res.mask] <= 1) >= 0.99


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
def test_ibl_vtk_render_mode_matches_vtk(backend):
    """``pbrviz.render(..., ibl="vtk")``: VTK's IBL as a render mode (G-buffer, the vtk variant,
    composite) gives VTK's own image: >= 99 % of interior pixels within 2 levels (the
    crosscheck bound; measured 100 % at 64² on this scene), the skybox behind within 1."""
    ibl = pytest.importorskip("pbrviz.ibl")
    import pbrviz
    from pbrviz.crosscheck import interior_mask
    from pbrviz.render.vtk_backend import quantize_colors, render_vtk

    scene = quantize_colors(_env_scene(ibl.Environment(map="studio", resolution=32, rotation=25.0,
                                                       background=True), size=64))[0]
    ref = render_vtk(scene, size=(64, 64))
    res = pbrviz.render(scene, size=64, backend=backend, ibl="vtk")
    assert res.metadata["ibl"] == "vtk" and res.stderr is None
    d = np.abs(res.image.astype(int) - ref.image.astype(int)).max(-1)
    inner = interior_mask(np.where(ref.mask, ref.gbuffer.material_id, -1), 2)
    assert inner.sum() > 800
    assert np.mean(d[inner] <= 2) >= 0.99, np.mean(d[inner] <= 2)
    assert np.mean(d[~ref.mask] <= 1) >= 0.99


def test_cli_ibl_vtk(tmp_path):
    from pbrviz_apps.cli import main

    out = tmp_path / "v.png"
    assert main(["render", "furnace", "--size", "24x16", "--ibl", "vtk", "-o", str(out)]) == 0
    assert out.is_file()
