"""What textures cost (step ``textures``): the ``textured`` scene against its mean factors."""

from __future__ import annotations

from .results import BenchReport, rel_err
from .timing import time_interleaved
from ..render.api import Renderer
from ..render.texturing import mean_factor_scene
from ..scene import load_scene

__all__ = ["texture_paths"]


def texture_paths(report: BenchReport, quick: bool, repeat: int):
    """The built-in ``textured`` scene through the fused pass (its textures read per pixel in
    the frame kernel, kernels/frame_tex.h) and through the material pass (the G-buffer path)
    against the same scene with each texture replaced by its mean factor, fused and G-buffer
    path, at 1024^2 (512^2 quick), with a warm :class:`Renderer`: the two fused frames in the
    same interleaved rounds, then the two G-buffer frames likewise.

    Ratios: ``textured_vs_mean_factors`` (the textured fused pass against the mean factors'
    fused pass: what reading the textures costs a frame), ``textured_vs_mean_factors_gbuffer``
    (the material pass against the mean factors, both the G-buffer path) and
    ``textured_gbuffer_vs_fused`` (the material pass against the fused pass, same scene).

    Examples
    --------
    >>> from pbrviz.bench import BenchReport
    >>> BenchReport().ratios.get("textured_vs_mean_factors") is None   # filled in by a run
    True
    """
    size = 512 if quick else 1024
    r = Renderer()
    tex = load_scene("textured")
    flat = mean_factor_scene(tex)
    wh = (size, size)
    # the compared paths in the same interleaved rounds (a loaded machine reaches both alike);
    # the fused frames are cheap, so more rounds of them, the G-buffer ones without settling calls
    t = time_interleaved({"textured": lambda: r.render(tex, size=wh), "fused": lambda: r.render(flat, size=wh)},
                         repeat=repeat if quick else max(repeat, 15))
    t.update(time_interleaved({"textured_gbuffer": lambda: r.render(tex, size=wh, path="gbuffer"),
                               "gbuffer": lambda: r.render(flat, size=wh, path="gbuffer")},
                              repeat=repeat, warmup=1, settle=False))
    # errors against the float64 reference at a small size (the NumPy material pass is slow)
    ref = 128 if quick else 256

    def err(scene, **kw):
        a = r.render(scene, size=(ref, ref), backend="numpy")
        b = r.render(scene, size=(ref, ref), path="gbuffer", **kw)   # linear radiance: the G-buffer path's
        cov = a.mask & b.mask
        return rel_err(b.linear[cov], a.linear[cov])

    e_tex, e_flat = err(tex), err(flat)
    report.add(f"frame textured {size}^2: textures, fused pass", "textures", t["textured"], None,
               "25 maps of 128^2, trilinear, read per pixel in the frame kernel; 8-bit output, within one "
               "level of the G-buffer path's bytes (tests/test_fused_textures.py)")
    report.add(f"frame textured {size}^2: material pass, G-buffer path", "textures", t["textured_gbuffer"], e_tex,
               f"per-pixel rows on the host; error at {ref}^2")
    report.add(f"frame textured {size}^2: mean factors, fused pass", "textures", t["fused"], e_flat,
               f"each texture replaced by factor x its mean; error at {ref}^2")
    report.add(f"frame textured {size}^2: mean factors, G-buffer path", "textures", t["gbuffer"], None)
    report.ratios["textured_vs_mean_factors"] = t["textured"] / t["fused"]
    report.ratios["textured_vs_mean_factors_gbuffer"] = t["textured_gbuffer"] / t["gbuffer"]
    report.ratios["textured_gbuffer_vs_fused"] = t["textured_gbuffer"] / t["textured"]
