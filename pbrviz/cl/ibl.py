"""Launches of the IBL kernels (kernels/ibl.cl): prefiltering, irradiance, the
Monte Carlo reference, the split sum and the environment background."""

from __future__ import annotations

import numpy as np

from .device import get_context, get_queue
from .program import build_program, get_kernel, linear_launch
from ..envmap import env_frame
from ..models import model as get_model
from .raycast import _defines
from .raycast import _mask_buffers, _mesh_buffers
from .shade import layered_defines

__all__ = ["prefilter_level_cl", "irradiance_map_cl", "reference_cl", "split_sum_cl",
           "background_cl", "ibl_program", "ibl_layered_program", "reference_layered_cl", "split_sum_layered_cl"]

#: any microfacet model compiles the precomputation kernels; they do not call eval_model
_PRECOMPUTE_MODEL = "exact"


def ibl_program(model, geo=None):
    """ibl.cl built for ``model`` (a BRDFModel or its name), cached by its defines;
    with ``geo`` (a :class:`pbrviz.render.visibility.SceneGeometry`) also for its
    primitives, which the reference's samples are traced against.

    Examples
    --------
    >>> import pbrviz
    >>> ibl_program("exact") is ibl_program(pbrviz.model("exact"))   # built once per model
    True
    """
    d = get_model(model).cl_defines()
    if geo is not None:
        d = {**d, **_defines(geo)}
    return build_program("ibl.cl", d)


def ibl_layered_program(model, layers, geo=None):
    """ibl_layer.cl built for ``model``, the layers its rows ``layers`` (M, LAYER_STRIDE) use
    (:func:`pbrviz.cl.shade.layered_defines`) and, with ``geo``, the scene's primitives:
    only frames with layered materials under an environment build it.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.models import layered_params
    >>> m = pbrviz.model("filament")
    >>> lay = layered_params(m, pbrviz.Material(clearcoat=1.0))[1][None]
    >>> ibl_layered_program(m, lay) is ibl_layered_program(m, lay)   # built once per defines
    True
    """
    m = get_model(model)
    d = {**m.cl_defines(), **layered_defines(m, layers, None)}
    if geo is not None:
        d = {**d, **_defines(geo)}
    return build_program("ibl_layer.cl", d)


def _ro(a, dtype=np.float32):
    import pyopencl as cl

    a = np.ascontiguousarray(a, dtype=dtype).reshape(-1)
    if a.size == 0:
        a = np.zeros(1, dtype)
    return cl.Buffer(get_context(), cl.mem_flags.READ_ONLY | cl.mem_flags.COPY_HOST_PTR, hostbuf=a)


def _out(n3):
    import pyopencl as cl

    host = np.empty((max(n3, 1), 3), np.float32)
    return host, cl.Buffer(get_context(), cl.mem_flags.WRITE_ONLY, host.nbytes)


def _read(host, buf, n):
    import pyopencl as cl

    cl.enqueue_copy(get_queue(), host, buf)
    return host[:n]


def _identity_frame():
    return env_frame().astype(np.float32)


def prefilter_level_cl(mips_packed, mip_info, rows, alpha, samples):
    """One prefiltered level (rows, 2 rows, 3) float32 in the map's own frame.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> m = pbrviz.model("exact")
    >>> d = prepare(Environment(map="uniform", resolution=8), m, backend="numpy", prefilter_samples=16,
    ...             use_cache=False)   # radiance 1 everywhere
    >>> from pbrviz.ibl.precompute import mip_chain, pack_levels
    >>> mips, info = pack_levels(mip_chain(d.env))
    >>> lvl = prefilter_level_cl(mips, info, 4, 0.25, 16)
    >>> lvl.shape, bool(np.allclose(lvl, 1.0))   # a normalised filter of a constant map: the constant
    ((4, 8, 3), True)
    """
    prg = ibl_program(_PRECOMPUTE_MODEL)
    W, H = 2 * int(rows), int(rows)
    host, ob = _out(W * H)
    info = np.asarray(mip_info, np.int32)
    get_kernel(prg, "prefilter_kernel")(
        get_queue(), *linear_launch(W * H), _ro(mips_packed), _ro(info, np.int32), np.int32(len(info)),
        _ro(_identity_frame()), np.int32(W), np.int32(H), np.float32(alpha), np.int32(samples), ob)
    return _read(host, ob, W * H).reshape(H, W, 3).copy()


def irradiance_map_cl(src, rows):
    """The convolution irradiance map (rows, 2 rows, 3) of ``src`` (h, 2h, 3), own frame.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> m = pbrviz.model("exact")
    >>> d = prepare(Environment(map="uniform", resolution=8), m, backend="numpy", prefilter_samples=16,
    ...             use_cache=False)   # radiance 1 everywhere
    >>> E = irradiance_map_cl(d.env, 4)
    >>> E.shape, bool(np.allclose(E, np.pi, atol=0.05))   # L = 1: E = pi (up to the 8-row quadrature)
    ((4, 8, 3), True)
    """
    prg = ibl_program(_PRECOMPUTE_MODEL)
    W, H = 2 * int(rows), int(rows)
    host, ob = _out(W * H)
    get_kernel(prg, "irradiance_kernel")(
        get_queue(), *linear_launch(W * H), _ro(src), np.int32(src.shape[1]), np.int32(src.shape[0]),
        _ro(_identity_frame()), np.int32(W), np.int32(H), ob)
    return _read(host, ob, W * H).reshape(H, W, 3).copy()


def _gbuf(gb):
    pos = np.ascontiguousarray(gb.position, np.float32).reshape(-1, 3)
    nrm = np.ascontiguousarray(gb.normal, np.float32).reshape(-1, 3)
    ids = np.ascontiguousarray(gb.material_id, np.int32).reshape(-1)
    return pos, nrm, ids


def reference_cl(gb, table, model, data, *, seed: int, samples: int, px_offset: int = 0,
                 geo=None, offset: float = 0.0):
    """One batch of the Monte Carlo reference: mean of ``samples`` MIS pairs per pixel, (N, 3).

    ``gb`` is a G-buffer or a run of its pixels (anything with ``position``, ``normal``,
    ``material_id`` and ``camera_position``); ``px_offset``: the frame index of its first
    pixel, which seeds the random shifts (a tile draws what the whole frame draws there).
    ``geo``: the scene's geometry (:func:`pbrviz.render.visibility.scene_geometry`): a
    sample whose ray from P + ``offset`` N meets it sees no environment; None: no
    occlusion.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> m = pbrviz.model("exact")
    >>> d = prepare(Environment(map="uniform", resolution=8), m, backend="numpy", prefilter_samples=16,
    ...             use_cache=False)   # radiance 1 everywhere
    >>> from pbrviz.models import Material, material_table
    >>> from pbrviz.render.visibility import gbuffer
    >>> from pbrviz.scene.types import Scene, Sphere
    >>> scene = Scene(objects=[Sphere()], width=9, height=7,
    ...               materials={"default": Material(base_color=1.0, metallic=1.0, roughness=0.5)})
    >>> gb = gbuffer(scene, backend="numpy")
    >>> table = material_table(m, [scene.materials[n] for n in scene.material_names()])
    >>> est = reference_cl(gb, table, m, d, seed=1, samples=64)
    >>> est.shape, est[0].tolist(), bool((0.8 < est[31]).all() and (est[31] < 1.0).all())
    ((63, 3), [0.0, 0.0, 0.0], True)

    Background pixels get 0; white metal in the furnace reflects just under 1 (single scattering).
    """
    prg = ibl_program(model, geo)
    pos, nrm, ids = _gbuf(gb)
    n = ids.size
    host, ob = _out(n)
    get_kernel(prg, "reference_kernel")(
        get_queue(), *linear_launch(n), _ro(pos), _ro(nrm), _ro(ids, np.int32), np.int32(n),
        _ro(gb.camera_position), _ro(table), *_reference_args(data, seed, samples, px_offset), ob,
        *_occluder_args(geo, offset))
    return _read(host, ob, n)


def _reference_args(data, seed, samples, px_offset):
    """The reference kernels' environment and sampling arguments."""
    H, W = data.env.shape[:2]
    return (_ro(data.env), np.int32(W), np.int32(H), _ro(data.frame), _ro(data.cdf_marg), _ro(data.cdf_cond),
            np.int32(data.env_sampling), np.uint32(seed & 0xFFFFFFFF), np.int32(samples), np.uint32(px_offset))


def _occluder_args(geo, offset):
    """The reference kernels' occlusion arguments (geo None: none is tested)."""
    mask = ()
    if geo is not None and geo.mesh is not None:
        import pyopencl as cl

        nodes, tris, _, _ = _mesh_buffers(cl, get_context(), geo.mesh)
        mask = _mask_buffers(cl, get_context(), geo)   # masked texels block no sample (MASK_ARGS)
    else:
        nodes = tris = _ro(np.zeros(4))
    spheres = geo.spheres if geo is not None else np.zeros((0, 4))
    planes = geo.planes if geo is not None else np.zeros((0, 3, 4))
    return (np.int32(geo is not None), np.float32(offset), np.int32(len(spheres)), _ro(spheres),
            np.int32(len(planes)), _ro(planes), nodes, tris, *mask)


def reference_layered_cl(gb, tangents, table, layers, model, data, *, seed: int, samples: int,
                         px_offset: int = 0, geo=None, offset: float = 0.0):
    """:func:`reference_cl` for layered materials (kernels/ibl_layer.cl): ``tangents``
    (N, 3) each pixel's tangent, ``table`` and ``layers`` the base and layer rows of
    :func:`pbrviz.models.layered_params`. (N, 3) float32.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> from pbrviz.models import layered_params
    >>> from pbrviz.render.visibility import gbuffer
    >>> from pbrviz.scene.types import Scene, Sphere
    >>> m = pbrviz.model("filament")
    >>> d = prepare(Environment(map="uniform", resolution=8), m, backend="numpy", split_sum=False,
    ...             use_cache=False)   # radiance 1 everywhere
    >>> row, lay = layered_params(m, pbrviz.Material(base_color=1.0, metallic=1.0, roughness=0.5, clearcoat=1.0))
    >>> gb = gbuffer(Scene(objects=[Sphere()], width=9, height=7), backend="numpy")
    >>> T = np.tile([1.0, 0.0, 0.0], (63, 1))
    >>> est = reference_layered_cl(gb, T, row[None], lay[None], m, d, seed=1, samples=64)
    >>> est[0].tolist(), bool((0.8 < est[31]).all() and (est[31] < 1.0).all())   # background 0; furnace < 1
    ([0.0, 0.0, 0.0], True)
    """
    prg = ibl_layered_program(model, layers, geo)
    pos, nrm, ids = _gbuf(gb)
    n = ids.size
    host, ob = _out(n)
    get_kernel(prg, "reference_layered_kernel")(
        get_queue(), *linear_launch(n), _ro(pos), _ro(nrm), _ro(tangents), _ro(ids, np.int32), np.int32(n),
        _ro(gb.camera_position), _ro(table), _ro(layers), *_reference_args(data, seed, samples, px_offset), ob,
        *_occluder_args(geo, offset))
    return _read(host, ob, n)


def split_sum_cl(gb, table, model, data, brdf_table, *, irr_mode: int = 0, ms: int = 0):
    """Split-sum radiance (N, 3) of every covered pixel (0 elsewhere); ``irr_mode`` and ``ms``
    as :meth:`pbrviz.ibl.lighting.Lighting.kernel_flags` gives them.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> m = pbrviz.model("exact")
    >>> d = prepare(Environment(map="uniform", resolution=8), m, backend="numpy", prefilter_samples=16,
    ...             use_cache=False)   # radiance 1 everywhere
    >>> from pbrviz.models import Material, material_table
    >>> from pbrviz.render.visibility import gbuffer
    >>> from pbrviz.scene.types import Scene, Sphere
    >>> scene = Scene(objects=[Sphere()], width=9, height=7,
    ...               materials={"default": Material(base_color=1.0, metallic=1.0, roughness=0.5)})
    >>> gb = gbuffer(scene, backend="numpy")
    >>> table = material_table(m, [scene.materials[n] for n in scene.material_names()])
    >>> from pbrviz.ibl.table import brdf_table
    >>> c = split_sum_cl(gb, table, m, d, np.asarray(brdf_table(m, size=32), np.float32))
    >>> c.shape, c[0].tolist(), bool((0.8 < c[31]).all() and (c[31] < 1.0).all())   # as reference_cl
    ((63, 3), [0.0, 0.0, 0.0], True)
    """
    prg = ibl_program(model)
    pos, nrm, ids = _gbuf(gb)
    n = ids.size
    host, ob = _out(n)
    ih, iw = data.irradiance.shape[:2]
    get_kernel(prg, "split_sum_kernel")(
        get_queue(), *linear_launch(n), _ro(pos), _ro(nrm), _ro(ids, np.int32), np.int32(n),
        _ro(gb.camera_position), _ro(table), _ro(data.levels), _ro(data.level_info, np.int32),
        np.int32(data.n_levels), _ro(brdf_table), np.int32(brdf_table.shape[0]),
        _ro(data.irradiance), np.int32(iw), np.int32(ih), _ro(data.sh), _ro(data.frame),
        np.int32(irr_mode), np.int32(ms), ob)
    return _read(host, ob, n)


def split_sum_layered_cl(gb, tangents, table, layers, model, data, brdf_table, *, irr_mode: int = 0,
                         ms: int = 0):
    """:func:`split_sum_cl` for layered materials (kernels/ibl_layer.cl; ``tangents``,
    ``table``, ``layers`` as :func:`reference_layered_cl`). (N, 3) float32.

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> from pbrviz.ibl.table import brdf_table
    >>> from pbrviz.models import layered_params
    >>> from pbrviz.render.visibility import gbuffer
    >>> from pbrviz.scene.types import Scene, Sphere
    >>> m = pbrviz.model("filament")
    >>> d = prepare(Environment(map="uniform", resolution=8), m, backend="numpy", prefilter_samples=16,
    ...             use_cache=False)   # radiance 1 everywhere
    >>> row, lay = layered_params(m, pbrviz.Material(base_color=1.0, metallic=1.0, roughness=0.5, clearcoat=1.0))
    >>> gb = gbuffer(Scene(objects=[Sphere()], width=9, height=7), backend="numpy")
    >>> T = np.tile([1.0, 0.0, 0.0], (63, 1))
    >>> c = split_sum_layered_cl(gb, T, row[None], lay[None], m, d, np.asarray(brdf_table(m, size=32), np.float32))
    >>> c[0].tolist(), bool((0.8 < c[31]).all() and (c[31] < 1.0).all())   # as reference_layered_cl
    ([0.0, 0.0, 0.0], True)
    """
    prg = ibl_layered_program(model, layers)
    pos, nrm, ids = _gbuf(gb)
    n = ids.size
    host, ob = _out(n)
    ih, iw = data.irradiance.shape[:2]
    get_kernel(prg, "split_sum_layered_kernel")(
        get_queue(), *linear_launch(n), _ro(pos), _ro(nrm), _ro(tangents), _ro(ids, np.int32), np.int32(n),
        _ro(gb.camera_position), _ro(table), _ro(layers), _ro(data.levels), _ro(data.level_info, np.int32),
        np.int32(data.n_levels), _ro(brdf_table), np.int32(brdf_table.shape[0]),
        _ro(data.irradiance), np.int32(iw), np.int32(ih), _ro(data.sh), _ro(data.frame),
        np.int32(irr_mode), np.int32(ms), ob)
    return _read(host, ob, n)


def background_cl(mat_id, cam_row, data):
    """Environment radiance (H*W, 3) through every background pixel (0 on covered ones).

    Examples
    --------
    >>> import pbrviz
    >>> from pbrviz.envmap import Environment
    >>> from pbrviz.ibl.precompute import prepare
    >>> m = pbrviz.model("exact")
    >>> d = prepare(Environment(map="uniform", resolution=8), m, backend="numpy", prefilter_samples=16,
    ...             use_cache=False)   # radiance 1 everywhere
    >>> from pbrviz.ibl.passes import camera_row
    >>> from pbrviz.scene.types import Camera
    >>> ids = np.full((7, 9), -1, np.int32)
    >>> ids[3, 4] = 0   # one covered pixel
    >>> bg = background_cl(ids, camera_row(Camera(), 9, 7), d)
    >>> bg.shape, bg[0].tolist(), bg[31].tolist()   # the uniform map behind; 0 on the covered pixel
    ((63, 3), [1.0, 1.0, 1.0], [0.0, 0.0, 0.0])
    """
    prg = ibl_program(_PRECOMPUTE_MODEL)
    ids = np.ascontiguousarray(mat_id, np.int32)
    Hh, Ww = ids.shape
    host, ob = _out(Hh * Ww)
    H, W = data.env.shape[:2]
    get_kernel(prg, "background_kernel")(
        get_queue(), *linear_launch(Hh * Ww), _ro(ids, np.int32), np.int32(Ww), np.int32(Hh), _ro(cam_row),
        _ro(data.env), np.int32(W), np.int32(H), _ro(data.frame), ob)
    return _read(host, ob, Hh * Ww)
