"""Visibility into a G-buffer: OpenCL (float32) against the NumPy float64 reference,
the raycast.cl device functions against their twins, and the host BVH."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from pbrviz.models import Material
from pbrviz.render import raycast_np
from pbrviz.render.bvh import build_bvh, intersect_bvh
from pbrviz.render.visibility import gbuffer, plane_axes, scene_geometry
from pbrviz.scene.types import Camera, Mesh, Plane, Scene, Sphere

MATS = {"a": Material(), "b": Material(), "c": Material()}


def _have_cl() -> bool:
    try:
        from pbrviz.cl import get_context
        get_context()
        return True
    except Exception:
        return False


needs_cl = pytest.mark.skipif(not _have_cl(), reason="no OpenCL device")


def _mesh(m, material="a") -> Mesh:
    return Mesh(vertices=np.array(m.vertices, np.float64), faces=np.array(m.faces, np.int64),
                normals=np.array(m.vertex_normals, np.float64), material=material)


def _mixed_scene(parallel: bool, width=160, height=120) -> Scene:
    ico = trimesh.creation.icosphere(3, radius=0.7)
    ico.apply_translation([1.2, 0.3, 0.5])
    box = trimesh.creation.box((0.8, 0.8, 0.8))
    box.apply_translation([-1.3, -0.2, 0.4])
    cam = Camera(position=(0.5, -6.0, 3.0), focal_point=(0.0, 0.0, 0.3), view_up=(0, 0, 1),
                 view_angle=35.0, parallel_projection=parallel, parallel_scale=2.0)
    return Scene(camera=cam, width=width, height=height, materials=dict(MATS),
                 objects=[Sphere((0, 0, 0.6), 0.6, "a"), Sphere((0.2, 1.5, 0.4), 0.4, "b"),
                          Plane((0, 0, 0), (0, 0, 1), 6.0, "c"), _mesh(ico, "b"), _mesh(box, "a")])


# ---- OpenCL against NumPy -------------------------------------------------------------------

@needs_cl
@pytest.mark.parametrize("parallel", [False, True], ids=["perspective", "parallel"])
def test_opencl_matches_numpy(parallel):
    sc = _mixed_scene(parallel)
    ref = gbuffer(sc, backend="numpy")
    got = gbuffer(sc, backend="opencl")
    assert got.shape == ref.shape == (120, 160)
    assert ref.position.dtype == np.float64 and got.position.dtype == np.float32
    np.testing.assert_array_equal(got.mask, ref.mask)
    np.testing.assert_array_equal(got.material_id, ref.material_id)
    assert set(np.unique(ref.material_id)) == {-1, 0, 1, 2}   # every primitive kind is seen
    m = ref.mask
    scale = 6.0                                                 # scene size / camera distance
    np.testing.assert_allclose(got.position[m], ref.position[m], rtol=0, atol=1e-5 * scale)
    np.testing.assert_allclose(got.depth[m], ref.depth[m], rtol=1e-5)
    # normals: 1e-5 except at grazing incidence, where float32 ray/sphere hits are
    # ill-conditioned (dt ~ eps |ro| / sqrt(disc)); 1e-3 everywhere
    _, d = sc.camera.rays(sc.width, sc.height)
    facing = np.abs(np.sum(ref.normal * d, axis=-1)) > 0.1
    np.testing.assert_allclose(got.normal[m & facing], ref.normal[m & facing], atol=1e-5)
    np.testing.assert_allclose(got.normal[m], ref.normal[m], atol=1e-3)
    for g in (ref, got):
        np.testing.assert_allclose(np.linalg.norm(g.normal[m], axis=-1), 1.0, atol=1e-6)
        # two-sided: normals face the camera (interpolated mesh normals may not,
        # a little, near silhouettes: the flip follows the geometric normal)
        assert np.mean(np.sum(g.normal[m] * d[m], axis=-1) > 1e-6) < 0.02
        assert np.all(g.depth[~m] == np.inf) and np.all(g.normal[~m] == 0)
        np.testing.assert_array_equal(g.camera_position, sc.camera.position)


@pytest.mark.parametrize("backend", ["numpy", pytest.param("opencl", marks=needs_cl)])
def test_analytic_sphere_matches_fine_mesh(backend):
    ico = trimesh.creation.icosphere(5, radius=1.0)         # 20480 faces, sag ~1.5e-4
    cam = Camera(position=(0.3, -0.2, 4.0), focal_point=(0, 0, 0), view_up=(0, 1, 0), view_angle=40.0)
    w, h = 96, 72
    ana = gbuffer(Scene(camera=cam, width=w, height=h, objects=[Sphere((0, 0, 0), 1.0)]), backend=backend)
    mes = gbuffer(Scene(camera=cam, width=w, height=h, objects=[_mesh(ico, "default")]), backend=backend)
    o, d = cam.rays(w, h)
    # distance of each ray from the centre: the silhouette band is where it is ~1
    dist = np.linalg.norm(np.cross(-o, d), axis=-1)
    away = np.abs(dist - 1.0) > 2e-3
    assert ana.mask.any() and (~ana.mask).any()
    np.testing.assert_array_equal(mes.mask[away], ana.mask[away])
    interior = ana.mask & (dist < 0.95)
    np.testing.assert_allclose(mes.normal[interior], ana.normal[interior], atol=1e-2)
    np.testing.assert_allclose(mes.depth[interior], ana.depth[interior], atol=1e-3)


@pytest.mark.parametrize("backend", ["numpy", pytest.param("opencl", marks=needs_cl)])
def test_rays_hitting_nothing_are_background(backend):
    cam = Camera(position=(0, 0, 10), focal_point=(0, 0, 0), view_up=(0, 1, 0))
    behind = Scene(camera=cam, width=64, height=48,
                   objects=[Sphere((0, 0, 20), 1.0), Plane((0, 0, 30), (0, 0, 1), 5.0),
                            _mesh(trimesh.creation.box((1, 1, 1)).apply_translation([0, 0, 15]), "default")])
    for sc in (behind, Scene(camera=cam, width=64, height=48, objects=[])):
        g = gbuffer(sc, backend=backend)
        assert g.shape == (48, 64)
        assert not g.mask.any()
        assert np.all(g.material_id == -1) and g.material_id.dtype == np.int32
        assert np.all(np.isinf(g.depth))


@pytest.mark.parametrize("backend", ["numpy", pytest.param("opencl", marks=needs_cl)])
def test_back_facing_plane_normal_flipped_toward_camera(backend):
    cam = Camera(position=(0, 0, 5), focal_point=(0, 0, 0), view_up=(0, 1, 0))
    for normal in [(0, 0, -1), (0, 0, 1)]:                  # the same plane seen from its back / front
        g = gbuffer(Scene(camera=cam, width=32, height=24, objects=[Plane((0, 0, 0), normal, None)]),
                    backend=backend)
        assert g.mask.all()
        np.testing.assert_allclose(g.normal, np.broadcast_to([0, 0, 1], g.normal.shape), atol=1e-7)
        np.testing.assert_allclose(g.position[..., 2], 0.0, atol=1e-6)
    # inside a sphere: its inner face is seen, normals point inward (toward the camera)
    g = gbuffer(Scene(camera=cam, width=16, height=12, objects=[Sphere((0, 0, 5), 2.0)]), backend=backend)
    assert g.mask.all()
    inward = (np.asarray(cam.position) - g.position)
    assert np.all(np.sum(g.normal * inward, axis=-1) > 0)


@pytest.mark.parametrize("backend", ["numpy", pytest.param("opencl", marks=needs_cl)])
@pytest.mark.parametrize("parallel", [False, True], ids=["perspective", "parallel"])
def test_no_holes_along_symmetry_planes(backend, parallel):
    # odd width: the centre column of rays lies exactly in the plane x = 0, which holds
    # mesh edges and BVH slab planes (0 * inf = NaN in the slab test; cracks between
    # triangles in a non-watertight test)
    box = trimesh.creation.box((2, 2, 2)).subdivide().subdivide()
    cam = Camera(position=(0, 0, 10), focal_point=(0, 0, 0), view_up=(0, 1, 0), view_angle=20,
                 parallel_projection=parallel, parallel_scale=1.5)
    w = h = 65
    g = gbuffer(Scene(camera=cam, width=w, height=h, objects=[_mesh(box, "default")]), backend=backend)
    o, d = cam.rays(w, h)
    p = o + ((1 - o[..., 2]) / d[..., 2])[..., None] * d          # on the face z = 1
    expected = (np.abs(p[..., 0]) <= 1) & (np.abs(p[..., 1]) <= 1)
    assert expected[:, 32].any()
    np.testing.assert_array_equal(g.mask, expected)
    assert np.all(g.normal[g.mask][:, 2] > 0)                       # smooth normals, facing up


@pytest.mark.parametrize("backend", ["numpy", pytest.param("opencl", marks=needs_cl)])
def test_finite_plane_is_a_square_along_plane_axes(backend):
    for n in [(0.3, 0.5, 0.8), (0, 0, 1), (0, 1, 0), (-1, 0, 0)]:
        u, v = plane_axes(n)
        nn = np.asarray(n, float) / np.linalg.norm(n)
        np.testing.assert_allclose([u @ u, v @ v, u @ nn, v @ nn, u @ v], [1, 1, 0, 0, 0], atol=1e-12)
        np.testing.assert_allclose(np.cross(u, v), nn, atol=1e-12)
        try:                                        # the VTK backend must draw the same square
            from pbrviz.render.vtk_backend.translate import _plane_axes
        except ImportError:
            continue
        np.testing.assert_allclose(np.array(_plane_axes(n)), np.array([u, v]), atol=1e-12)
    # seen from above: the square of side 2 about the origin, tilted 30 degrees about z
    a = np.radians(30)
    nrm = (0.0, 0.0, 1.0)
    cam = Camera(position=(0, 0, 10), focal_point=(0, 0, 0), view_up=(np.sin(a), np.cos(a), 0),
                 parallel_projection=True, parallel_scale=1.5)
    g = gbuffer(Scene(camera=cam, width=61, height=61, objects=[Plane((0, 0, 0), nrm, 2.0)]), backend=backend)
    o, _ = cam.rays(61, 61)
    u, v = plane_axes(nrm)
    inside = (np.abs(o @ u) <= 1) & (np.abs(o @ v) <= 1)
    edge = np.minimum(np.abs(np.abs(o @ u) - 1), np.abs(np.abs(o @ v) - 1)) < 1e-4
    np.testing.assert_array_equal(g.mask[~edge], inside[~edge])


@pytest.mark.parametrize("backend", ["numpy", pytest.param("opencl", marks=needs_cl)])
def test_parallel_camera_gives_parallel_rays(backend):
    cam = Camera(position=(1, 2, 10), focal_point=(1, 2, 0), view_up=(0, 1, 0), parallel_projection=True,
                 parallel_scale=3.0)
    o, d = cam.rays(40, 30)
    np.testing.assert_allclose(d, np.broadcast_to([0, 0, -1], d.shape), atol=1e-15)
    assert np.ptp(o[..., 0]) > 5 and np.ptp(o[..., 1]) > 4
    g = gbuffer(Scene(camera=cam, width=40, height=30, objects=[Plane((0, 0, 0), (0, 0, 1), None)]),
                backend=backend)
    np.testing.assert_allclose(g.depth, 10.0, rtol=1e-6)                 # constant depth
    np.testing.assert_allclose(g.position[..., :2], o[..., :2], atol=1e-5)  # straight down
    # the view height spans 2 parallel_scale; row 0 is the top
    assert g.position[0, 0, 1] > g.position[-1, 0, 1]
    np.testing.assert_allclose(g.position[0, 0, 1] - g.position[-1, 0, 1], 2 * 3.0 * (29 / 30), rtol=1e-6)


def test_bad_objects_are_refused_before_the_ray_cast():
    """The ray caster trusts the scene: each value checked itself when it was made, so an
    unknown material, a bad radius or normal, a camera looking along its view up or a
    face naming no vertex never reaches it (the message names the object and the key)."""
    from pbrviz.scene import SceneError

    with pytest.raises(SceneError, match=r"^Scene 'scene': \[objects\.2\] key 'material'.*'gold'.*default, iron"):
        Scene(objects=[Sphere(), Sphere(material="gold")], materials={"default": Material(), "iron": Material()})
    with pytest.raises(ValueError, match="backend"):
        gbuffer(Scene(), backend="vulkan")
    with pytest.raises(SceneError, match=r"^Sphere: key 'radius'"):
        Sphere(radius=-1.0)
    with pytest.raises(SceneError, match=r"^Plane: key 'normal'"):
        Plane(normal=(0, 0, 0))
    with pytest.raises(SceneError, match=r"^Camera: key 'view_up': must not be parallel"):
        Camera(position=(0, 0, 1), focal_point=(0, 0, 0), view_up=(0, 0, 1))
    with pytest.raises(SceneError, match=r"^Mesh: key 'faces'"):
        Mesh(vertices=np.zeros((3, 3)), faces=np.array([[0, 1, 5]]), normals=np.zeros((3, 3)))


def test_width_height_default_to_scene():
    g = gbuffer(Scene(width=20, height=10, objects=[Sphere()]), backend="numpy")
    assert g.shape == (10, 20)
    g = gbuffer(Scene(width=20, height=10, objects=[Sphere()]), backend="numpy", width=7, height=5)
    assert g.shape == (5, 7)


@needs_cl
def test_program_specialised_and_built_once():
    from pbrviz.cl import program
    from pbrviz.cl.raycast import _defines

    sc = Scene(width=16, height=16, objects=[Sphere()])
    assert _defines(scene_geometry(sc))["HAS_MESH"] == "0"
    gbuffer(sc)
    before = program.build_stats["builds"]
    for _ in range(3):
        gbuffer(sc)
    assert program.build_stats["builds"] == before


# ---- BVH --------------------------------------------------------------------------------------

def _random_soup(n, seed=0):
    rng = np.random.default_rng(seed)
    c = rng.uniform(-1, 1, (n, 1, 3)) * [[4, 1, 2]]
    tri = c + rng.normal(0, 0.05, (n, 3, 3))
    tri[:5] = tri[:5, :1]                            # degenerate: three equal vertices
    tri[5:10, 2] = 0.5 * (tri[5:10, 0] + tri[5:10, 1])  # degenerate: collinear
    tri[10:20] = tri[10]                             # ten coincident copies
    return tri.reshape(-1, 3), np.arange(3 * n).reshape(n, 3)


@pytest.mark.parametrize("n", [1, 3, 4, 5, 17, 2000])
def test_bvh_permutation_and_bounds(n):
    v, f = _random_soup(max(n, 20))[0][:3 * n], np.arange(3 * n).reshape(n, 3)
    b = build_bvh(v, f)
    np.testing.assert_array_equal(np.sort(b.order), np.arange(n))
    tri = v[f]
    seen = np.zeros(n, int)
    # walk the tree: every leaf's triangles inside every ancestor's box
    stack = [(0, [])]
    while stack:
        node, anc = stack.pop()
        anc = anc + [node]
        lo, hi = b.bounds_min[anc], b.bounds_max[anc]
        if b.count[node] > 0:
            assert b.count[node] <= 4
            ids = b.order[b.child_or_first[node]:b.child_or_first[node] + b.count[node]]
            seen[ids] += 1
            t = tri[ids].reshape(-1, 3)
            assert np.all(t.min(0) >= lo.max(0)) and np.all(t.max(0) <= hi.min(0))
        else:
            c = int(b.child_or_first[node])
            assert c > node
            stack += [(c, anc), (c + 1, anc)]
    np.testing.assert_array_equal(seen, 1)
    # float32 device copy rounds outward
    p = b.packed_nodes()
    assert np.all(p[:, 0:3] <= b.bounds_min) and np.all(p[:, 4:7] >= b.bounds_max)
    np.testing.assert_array_equal(p.view(np.int32)[:, 7], b.count)


def test_bvh_empty_and_traversal_matches_brute_force():
    assert build_bvh(np.zeros((0, 3)), np.zeros((0, 3), int)).n_nodes == 0
    v, f = _random_soup(1500, seed=3)
    b = build_bvh(v, f)
    tris = v[f[b.order]]
    rng = np.random.default_rng(1)
    ro = rng.uniform(-5, 5, (3000, 3)) + [0, 0, 8]
    aim = tris[rng.integers(0, len(tris), 3000)].mean(axis=1) + rng.normal(0, 0.1, (3000, 3))
    aim[::3] += rng.normal(0, 2, (1000, 3))         # and some that miss
    rd = _unit(aim - ro)
    t, k, u, w = intersect_bvh(b, tris, ro, rd, chunk=700)
    r = raycast_np.intersect_triangle(ro[:, None], rd[:, None], tris[None, :, 0], tris[None, :, 1],
                                      tris[None, :, 2])
    brute = r[..., 0].min(axis=1)
    np.testing.assert_array_equal(t, brute)
    assert 300 < (t < np.inf).sum() < 2900
    hit = k >= 0
    np.testing.assert_allclose(r[hit, k[hit], 1], u[hit])


# ---- twins: raycast.cl device functions against raycast_np --------------------------------

def _unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def _f32(*a):
    return [np.asarray(x, np.float32) for x in a]


def test_twin_names_match_kernel():
    from pbrviz.kernel_source import device_functions

    cl_fns = {f.name: f for f in device_functions() if f.file == "raycast.cl"}
    assert set(cl_fns) == set(raycast_np.__all__)
    import inspect
    for name, fn in cl_fns.items():
        params = list(inspect.signature(getattr(raycast_np, name)).parameters)
        assert params == [p for _, p in fn.params], name


@needs_cl
def test_twins_camera_functions():
    from pbrviz.cl import call_function

    idx = np.arange(0, 1000, 7, dtype=np.float32)
    np.testing.assert_allclose(call_function("pixel_ndc", idx, 1000.0), raycast_np.pixel_ndc(idx, 1000.0),
                               rtol=0, atol=2e-7)
    rng = np.random.default_rng(5)
    fwd, right, up = _f32(*(_unit(rng.normal(size=(200, 3))) for _ in range(3)))
    sx, sy = _f32(rng.uniform(-1, 1, 200), rng.uniform(-1, 1, 200))
    for name in ("perspective_ray_direction", "parallel_ray_origin"):
        np.testing.assert_allclose(call_function(name, fwd, right, up, sx, sy),
                                   getattr(raycast_np, name)(fwd, right, up, sx, sy), atol=2e-6)


def test_twin_camera_functions_reproduce_camera_rays():
    for par in (False, True):
        cam = Camera(position=(1, -3, 2), focal_point=(0, 0.5, 0), view_up=(0, 0, 1), view_angle=50,
                     parallel_projection=par, parallel_scale=1.7)
        w, h = 7, 5
        o, d = cam.rays(w, h)
        fwd, right, up = cam.basis()
        x = raycast_np.pixel_ndc(np.arange(w), w)[None, :] + np.zeros((h, 1))
        y = -raycast_np.pixel_ndc(np.arange(h), h)[:, None] + np.zeros((1, w))
        s = cam.parallel_scale if par else np.tan(np.radians(cam.view_angle) / 2)
        sx, sy = x * s * (w / h), y * s
        if par:
            np.testing.assert_allclose(raycast_np.parallel_ray_origin(cam.position, right, up, sx, sy), o,
                                       atol=1e-14)
        else:
            np.testing.assert_allclose(raycast_np.perspective_ray_direction(fwd, right, up, sx, sy), d,
                                       atol=1e-14)


@needs_cl
def test_twin_intersect_sphere():
    from pbrviz.cl import call_function

    rng = np.random.default_rng(7)
    n = 4000
    c = rng.uniform(-3, 3, (n, 3))
    r = rng.uniform(0.1, 2.0, n)
    ro = rng.uniform(-6, 6, (n, 3))
    ro[:500] = c[:500] + 0.5 * r[:500, None] * _unit(rng.normal(size=(500, 3)))  # inside
    aim = c + rng.normal(0, 1, (n, 3)) * r[:, None]
    rd = _unit(aim - ro)
    ro, rd, c, r = _f32(ro, rd, c, r)
    got = call_function("intersect_sphere", ro, rd, c, r)
    ref = raycast_np.intersect_sphere(ro, rd, c, r)
    # classify by the float64 closest-approach margin; skip near-tangent rays
    f = ro.astype(np.float64) - c
    l2 = np.sum((f - np.sum(f * rd, -1, keepdims=True) * rd) ** 2, -1)
    clear = np.abs(l2 - r.astype(np.float64) ** 2) > 1e-3 * r ** 2
    assert (ref[clear] < np.inf).sum() > 1000 and (ref[clear] == np.inf).sum() > 500
    np.testing.assert_array_equal(got[clear] == np.inf, ref[clear] == np.inf)
    h = clear & (ref < np.inf)
    np.testing.assert_allclose(got[h], ref[h], rtol=2e-5, atol=1e-5)


@needs_cl
def test_intersect_sphere_small_and_far_is_accurate_in_float32():
    # a 1 mm sphere 1 km away: the textbook b^2 - c discriminant cancels completely in float32
    from pbrviz.cl import call_function

    rng = np.random.default_rng(2)
    off = rng.uniform(-0.7e-3, 0.7e-3, (500, 2))
    ro = np.zeros((500, 3))
    aim = np.column_stack([off, np.full(500, -1000.0)])
    rd = _unit(aim - ro)
    c, r = np.array([0, 0, -1000.0]), 1e-3
    ro, rd, c32, r32 = _f32(ro, rd, c, r)
    got = call_function("intersect_sphere", ro, rd, c32, r32)
    ref = raycast_np.intersect_sphere(ro, rd, c32, r32)
    ok = np.isfinite(ref)
    assert ok.sum() > 200
    assert np.all(np.isfinite(got[ok]))
    np.testing.assert_allclose(got[ok], ref[ok], rtol=1e-6)


@needs_cl
def test_twin_intersect_plane():
    from pbrviz.cl import call_function

    rng = np.random.default_rng(8)
    n = 3000
    p = rng.uniform(-2, 2, (n, 3))
    nrm = _unit(rng.normal(size=(n, 3)))
    u = _unit(np.cross(nrm, rng.normal(size=(n, 3))))
    half = np.where(np.arange(n) % 3 == 0, -1.0, rng.uniform(0.2, 2.0, n))   # a third infinite
    ro = rng.uniform(-5, 5, (n, 3))
    rd = _unit(p + rng.normal(0, 1.5, (n, 3)) - ro)
    ro, rd, p, nrm, u, half = _f32(ro, rd, p, nrm, u, half)
    got = call_function("intersect_plane", ro, rd, p, nrm, u, half)
    ref = raycast_np.intersect_plane(ro, rd, p, nrm, u, half)
    # skip rays that end within 1e-3 of the square's border
    hit = ro + np.where(np.isfinite(ref), ref, 0)[:, None] * rd - p
    v = np.cross(nrm, u)
    edge = np.minimum(np.abs(np.abs(np.sum(hit * u, -1)) - half), np.abs(np.abs(np.sum(hit * v, -1)) - half))
    clear = (half < 0) | (edge > 1e-3)
    assert (ref[clear] < np.inf).sum() > 800 and (ref[clear] == np.inf).sum() > 500
    np.testing.assert_array_equal(got[clear] == np.inf, ref[clear] == np.inf)
    h = clear & (ref < np.inf)
    np.testing.assert_allclose(got[h], ref[h], rtol=1e-4, atol=1e-5)


@needs_cl
def test_twin_intersect_triangle():
    from pbrviz.cl import call_function

    rng = np.random.default_rng(9)
    n = 4000
    v0, v1, v2 = (rng.uniform(-1, 1, (n, 3)) for _ in range(3))
    v2[:50] = v0[:50]                                # degenerate: must not crash, must agree
    ro = rng.uniform(-4, 4, (n, 3))
    bary = rng.dirichlet([1, 1, 1], n) * 1.4 - 0.2   # aim around and beyond the triangle
    rd = _unit(bary[:, :1] * v0 + bary[:, 1:2] * v1 + bary[:, 2:] * v2 - ro)
    ro, rd, v0, v1, v2 = _f32(ro, rd, v0, v1, v2)
    got = call_function("intersect_triangle", ro, rd, v0, v1, v2)
    ref = raycast_np.intersect_triangle(ro, rd, v0, v1, v2)
    assert got.shape == (n, 3) and np.all(np.isfinite(got[:, 1:]))
    margin = np.minimum.reduce([bary[:, 0], bary[:, 1], bary[:, 2]])
    clear = np.abs(margin) > 1e-3
    clear[:50] = True
    assert (ref[clear, 0] < np.inf).sum() > 1000 and (ref[clear, 0] == np.inf).sum() > 1000
    np.testing.assert_array_equal(got[clear, 0] == np.inf, ref[clear, 0] == np.inf)
    h = clear & (ref[:, 0] < np.inf)
    np.testing.assert_allclose(got[h], ref[h], rtol=1e-4, atol=1e-4)
    assert np.all(got[:50, 0] == np.inf) or np.all(np.isfinite(got[:50]))


@needs_cl
def test_twins_interpolate_normal_and_face_camera():
    from pbrviz.cl import call_function

    rng = np.random.default_rng(10)
    n = 1000
    n0, n1, n2 = _f32(*(_unit(rng.normal(size=(n, 3))) for _ in range(3)))
    uv = rng.dirichlet([1, 1, 1], n)
    u, v = _f32(uv[:, 0], uv[:, 1])
    n1[:10], n2[:10], u[:10], v[:10] = -n0[:10], n0[:10], 0.5, 0.0   # cancelling normals -> zero
    got = call_function("interpolate_normal", n0, n1, n2, u, v)
    ref = raycast_np.interpolate_normal(n0, n1, n2, u, v)
    np.testing.assert_allclose(got, ref, atol=1e-5)
    np.testing.assert_array_equal(ref[:10], 0.0)
    ng, rd = _f32(_unit(rng.normal(size=(n, 3))), _unit(rng.normal(size=(n, 3))))
    got = call_function("face_camera", n0, ng, rd)
    ref = raycast_np.face_camera(n0, ng, rd)
    np.testing.assert_array_equal(got, ref)
    assert np.all(np.sum(raycast_np.face_camera(ng, ng, rd) * rd, -1) <= 0)


@pytest.mark.parametrize("parallel", [False, True])
def test_sphere_tiles_change_nothing(parallel, monkeypatch):
    """Per-tile sphere lists (screen bounds of each sphere's bounding box) give
    the same G-buffer, bit for bit, as testing every sphere per pixel; also with
    spheres behind and around the camera."""
    import pbrviz.cl.raycast as R
    from pbrviz.scene.types import Camera, Scene, Sphere

    rng = np.random.default_rng(11)
    objs = [Sphere(center=tuple(rng.uniform(-6, 6, 3)), radius=float(rng.uniform(0.2, 1.5)), material="a")
            for _ in range(40)]
    objs.append(Sphere(center=(0, 0, 9.5), radius=1.0, material="a"))  # around the camera
    cam = Camera(position=(0, 0, 9), focal_point=(0, 0, 0), view_up=(0, 1, 0), view_angle=50,
                 parallel_projection=parallel, parallel_scale=6.0)
    sc = Scene(camera=cam, width=97, height=61, objects=objs, materials={"a": Material()})
    tiled = gbuffer(sc, backend="opencl")
    monkeypatch.setattr(R, "SPHERE_TILE_MIN", 10**9)
    full = gbuffer(sc, backend="opencl")
    assert (tiled.material_id == full.material_id).all()
    assert np.array_equal(tiled.position, full.position) and np.array_equal(tiled.normal, full.normal)
