"""Figures ``layered-lobes`` (an anisotropic lobe, its ellipse and tangent, and a coat's and a
sheen's lobes), ``layered-render`` (layered materials rendered with direct light) and
``layered-ibl`` (the layered split sum against the Monte Carlo reference).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from .common import Figure, _save_mpl, _save_rgb
from .ibl import _display
from ..envmap import Environment
from ..ibl import Lighting
from ..ibl.passes import environment_pass
from ..render.layered import (environment_tangents, layer_tables, needs_layers, pixel_tangents,
                              tangent_rules)
from ..render.visibility import gbuffer, scene_geometry
from .._pyvista import pyvista
import pbrviz
from pbrviz.lobe_plot import add_context, tangent_arrow
from pbrviz.lobes import incident_direction, lobe
from pbrviz.render.montage import side_by_side
from pbrviz.scene.types import Camera, PointLight, Scene, Sphere


def fig_layered_lobes(out: Path, *, size: int = 384) -> Figure:
    """Filament's layers as 3D polar plots: the anisotropic D and f_r with the tangent drawn,
    then the base, coat and summed f_r of a clear-coated material, and a sheen at grazing."""
    pv = pyvista()

    theta = 60.0
    wi = incident_direction(theta, 0.0)
    brushed = pbrviz.Material(base_color=(0.91, 0.92, 0.92), metallic=1.0, roughness=0.45,
                              anisotropy=0.8, anisotropy_rotation=0.125)
    coated = pbrviz.Material(base_color=(0.6, 0.05, 0.05), metallic=0.0, roughness=0.6, clearcoat=1.0,
                             clearcoat_roughness=0.3)
    cloth = pbrviz.Material(base_color=(0.2, 0.25, 0.6), roughness=0.9, sheen_color=(0.9, 0.9, 0.9),
                            sheen_roughness=0.4)
    panels = [(brushed, "D", "anisotropic D (a = 0.8, rotation 1/8)"),
              (brushed, "f_r", "anisotropic f_r"),
              (coated, "f_base", "coated: base"), (coated, "f_coat", "coated: coat"),
              (coated, "f_r", "coated: sum"), (cloth, "f_sheen", "sheen at grazing")]
    res = (48, 96) if size >= 128 else (16, 32)
    cell = max(size // 2, 64)
    imgs = []
    for mat, term, _ in panels:
        log = mat is coated   # log10(1 + x): the coat's peak and the base's dome both visible
        mesh = lobe("filament", mat, term, wi, resolution=res, cosine=term != "D",
                    scale="log" if log else "linear")
        vmax = float(np.max(mesh["value"])) or 1.0
        mesh = mesh.scale(1.0 / vmax, inplace=False)  # every lobe drawn to the same height
        p = pv.Plotter(off_screen=True, window_size=(cell, cell), lighting="light_kit")
        p.add_mesh(mesh, scalars="value", cmap="inferno", clim=[0.0, vmax], show_scalar_bar=False,
                   smooth_shading=True)
        add_context(p, wi, labels=False)
        if "anisotropy" in mat.layers:
            p.add_mesh(tangent_arrow(mesh.field_data["tangent"]), color="#2a9d3a")
        p.camera_position = [(0.4, -3.6, 3.0), (0, 0, 0.3), (0, 0, 1)]
        p.set_background("white")
        imgs.append(p.screenshot(return_img=True))
        p.close()
    grid = np.concatenate([side_by_side(imgs[:3], [c for _, _, c in panels[:3]]),
                           side_by_side(imgs[3:], [c for _, _, c in panels[3:]])], axis=0)
    caption = (f"Filament's layers as 3D polar plots (θi = {theta:g}°, each lobe scaled to the same "
               "height; green: the tangent, turned by the material's rotation). Brushed metal "
               "(anisotropy 0.8, alpha (1 ± a)): D over half vectors is an ellipse stretched along the "
               "tangent, and so is the f_r × cos θi highlight. A clear coat (roughness 0.3) on a rough red "
               "dielectric, log10(1 + x): the base lobe, attenuated by 1 − Fc, the coat's sharp lobe, "
               "and their sum. "
               "A sheen (Charlie, roughness 0.4): its lobe leans toward grazing.")
    params = {"model": "filament", "theta_i": theta, "resolution": list(res), "cell": cell,
              "materials": {"brushed": brushed.to_dict(), "coated": coated.to_dict(), "cloth": cloth.to_dict()}}
    files = [_save_rgb(grid, out / "layered_lobes", caption, params, "layered-lobes")]
    return Figure("layered-lobes", files, caption, params)


def layered_spheres_scene(size: int = 384):
    """The ``layered-render`` figure's scene: brushed steel with anisotropy 0, 0.3, 0.6 and 0.9
    (top row), red metal without and with a clear coat, blue cloth without and with a sheen
    (bottom row), seen from the front with the spheres' poles up (their tangents run east),
    two point lights, Filament's model.

    Examples
    --------
    >>> scene = layered_spheres_scene(64)
    >>> (scene.width, scene.height), scene.materials["red_metal_coat"].layers
    ((64, 32), ('clearcoat',))
    """
    steel = pbrviz.Material(base_color=(0.9, 0.9, 0.92), metallic=1.0, roughness=0.35)
    red = pbrviz.Material(base_color=(0.8, 0.08, 0.06), metallic=1.0, roughness=0.55)
    cloth = pbrviz.Material(base_color=(0.12, 0.16, 0.45), roughness=0.9)
    mats = {f"aniso_{a:g}": steel.replace(anisotropy=a) for a in (0.0, 0.3, 0.6, 0.9)}
    mats.update({"red_metal": red, "red_metal_coat": red.replace(clearcoat=1.0, clearcoat_roughness=0.08),
                 "cloth": cloth, "cloth_sheen": cloth.replace(sheen_color=(0.9, 0.9, 0.9), sheen_roughness=0.4)})
    names = list(mats)
    objects = [Sphere(center=(-3.75 + 2.5 * (i % 4), 0.0, 1.25 if i < 4 else -1.25), radius=1.0, material=n)
               for i, n in enumerate(names)]
    camera = Camera(position=(0.0, -14.0, 1.5), focal_point=(0.0, 0.0, 0.0), view_up=(0.0, 0.0, 1.0),
                    view_angle=22.0)
    lights = [PointLight(position=(-6.0, -8.0, 7.0), intensity=120.0),
              PointLight(position=(7.0, -6.0, 2.0), intensity=60.0)]
    return Scene(name="layered-spheres", objects=objects, materials=mats, lights=lights, camera=camera,
                 ambient=0.02, model="filament", width=size, height=size // 2, shadows=False)


def fig_layered_render(out: Path, *, size: int = 384) -> Figure:
    """Layered materials rendered with direct light: an anisotropy sweep, a clear coat over
    red metal, a sheen on cloth (pbrviz.render, OpenCL, the fused pass)."""
    scene = layered_spheres_scene(max(2 * size, 64))
    res = pbrviz.render(scene)
    caption = ("Layered materials under two point lights, rendered with pbrviz.render (Filament's model, "
               "OpenCL; f_r is the lobes' eval_layered times n·l). Top: brushed steel (roughness 0.35) "
               "with anisotropy 0, 0.3, 0.6, 0.9: alpha_t = alpha (1 + a) along the tangent, the spheres' "
               "dP/du (east about the vertical polar axis), so the highlights stretch east-west. "
               "Bottom: red metal, the same with a clear coat (roughness 0.08: a sharp second highlight, "
               "the base under it seen through 1 − Fc), blue cloth, the same with a white Charlie sheen "
               "(roughness 0.4: brighter toward the silhouette).")
    params = {"model": "filament", "size": [scene.width, scene.height], "backend": "opencl",
              "materials": {k: m.to_dict() for k, m in scene.materials.items() if k != "default"}}
    files = [_save_rgb(res.image, out / "layered_render", caption, params, "layered-render")]
    return Figure("layered-render", files, caption, params)


def layered_ibl_scene(size: int = 384):
    """The ``layered-ibl`` figure's scene: a clear-coated red paint, brushed steel (anisotropy
    0.8) and blue cloth with a white sheen, lit only by the studio environment (Filament's
    model), and the same spheres without their layers.

    Examples
    --------
    >>> layered, bare = layered_ibl_scene(48)
    >>> [layered.materials[o.material].layers for o in layered.objects], bare.materials["paint"].layers
    ([('clearcoat',), ('anisotropy',), ('sheen',)], ())
    """
    mats = {"paint": pbrviz.Material(base_color=(0.7, 0.05, 0.04), roughness=0.5, clearcoat=1.0,
                                     clearcoat_roughness=0.1),
            "brushed": pbrviz.Material(base_color=(0.9, 0.9, 0.92), metallic=1.0, roughness=0.4, anisotropy=0.8),
            "cloth": pbrviz.Material(base_color=(0.12, 0.16, 0.45), roughness=0.8, sheen_color=(0.9, 0.9, 0.9),
                                     sheen_roughness=0.4)}
    objects = [Sphere(center=(-2.4 + 2.4 * i, 0.0, 0.0), radius=1.0, material=n) for i, n in enumerate(mats)]
    camera = Camera(position=(0.0, -9.0, 1.5), focal_point=(0.0, 0.0, 0.0), view_up=(0.0, 0.0, 1.0),
                    view_angle=28.0)
    layered = Scene(name="layered-ibl", objects=objects, materials=mats, lights=[], camera=camera, ambient=0.0,
                    model="filament", width=size, height=max(size // 3, 16), shadows=False,
                    environment=Environment(map="studio", resolution=64))
    bare = dataclasses.replace(layered, name="layered-ibl-bare", materials={
        k: m.replace(clearcoat=0.0, anisotropy=0.0, sheen_color=0.0) for k, m in mats.items()})
    return layered, bare


def _environment_light(scene, mode: str, samples: int, batches: int):
    """(material ids (H, W), linear (H, W, 3) with the background, covered mask) of the
    environment's light alone on ``scene`` (OpenCL, the G-buffer), no occlusion: the
    reference traces no ray through the other spheres, as the split sum does not (the
    ``ibl-occlusion`` figure shows that cost), so the error is the approximation's."""
    m = pbrviz.model(scene.model)
    gb = gbuffer(scene)
    table = layered = None
    if needs_layers(scene):   # the base and layer rows, each pixel's tangent (pbrviz.render's own)
        geo = scene_geometry(scene)
        table, layers = layer_tables(m, scene)
        rules = tangent_rules(scene, geo, exact=gb.prim_kind is not None)
        gb = dataclasses.replace(gb, tangent=pixel_tangents(gb, scene, geo, rules))
        layered = (layers, environment_tangents(gb, rules))
    ep = environment_pass(gb, scene, m, Lighting(mode=mode, samples=samples, batches=batches), table=table,
                          layered=layered)
    cov = np.asarray(gb.material_id) >= 0
    lin = np.where(cov[..., None], ep.linear, 0.0 if ep.background is None else ep.background)
    return np.asarray(gb.material_id), lin, cov


def _per_sphere_rms(ids, lin, ref, scene):
    """Relative RMS error (linear, all channels) over each sphere's pixels, by material name."""
    names = scene.material_names()
    out = {}
    for o in scene.objects:
        sel = ids == names.index(o.material)
        d = lin[sel] - ref[sel]
        out[o.material] = float(np.sqrt(np.mean(d * d)) / max(np.sqrt(np.mean(ref[sel] ** 2)), 1e-12))
    return out


def fig_layered_ibl(out: Path, *, size: int = 384) -> Figure:
    """What the layered split sum costs: split sum against the Monte Carlo reference for a
    clear-coated, an anisotropic and a sheen sphere under the studio environment, with the
    same spheres' bases (layers removed) for comparison; relative RMS per sphere."""
    from matplotlib.figure import Figure as MplFigure

    px = max(48, min(size, 288))
    samples, batches = (64, 8) if size >= 128 else (4, 4)
    layered, bare = layered_ibl_scene(px)
    rows, rms = [], {}
    for label, sc in (("layered", layered), ("base only", bare)):
        ids, ref, cov = _environment_light(sc, "reference", samples, batches)
        _, ss, _ = _environment_light(sc, "split-sum", samples, batches)
        rows.append((label, ref, ss, cov))
        rms[label] = _per_sphere_rms(ids, ss, ref, sc)
    fig = MplFigure(figsize=(12, 4.6), dpi=100, layout="constrained")
    axs = fig.subplots(2, 3)
    for i, (label, ref, ss, cov) in enumerate(rows):
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.where(cov, (ss.sum(-1) - ref.sum(-1)) / np.maximum(ref.sum(-1), 1e-6), np.nan)
        axs[i, 0].imshow(_display(ref))
        axs[i, 0].set_title(f"{label}: reference ({samples} x {batches} pairs / px)", fontsize=9)
        axs[i, 1].imshow(_display(ss))
        axs[i, 1].set_title(f"{label}: split sum", fontsize=9)
        im = axs[i, 2].imshow(rel, cmap="RdBu_r", vmin=-0.5, vmax=0.5)
        axs[i, 2].set_title(f"{label}: (split sum - reference) / reference\nrel. RMS "
                            + ", ".join(f"{k} {100 * v:.1f} %" for k, v in rms[label].items()), fontsize=9)
        fig.colorbar(im, ax=axs[i, 2], shrink=0.8)
        for ax in axs[i]:
            ax.axis("off")
    caption = ("The environment's light on layered materials (Filament's model, studio map only, no lights, "
               "no occlusion between the spheres; OpenCL): the Monte Carlo reference, which samples the base's anisotropic "
               "GGX visible normals, the coat's lobe and a cosine lobe and evaluates the full layered f_r, "
               "against Filament's split sum for the layers (the coat's Fc(n.v) x a second prefiltered "
               "lookup, the anisotropic reflection about the bent normal, the sheen's albedo x a lookup at "
               "its roughness). Top: a clear-coated red paint, brushed steel (anisotropy 0.8), cloth with a "
               "sheen; bottom: the same bases without their layers, the split sum's own error. Relative RMS "
               "of the split sum: " + "; ".join(f"{lab}: " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in r.items())
                                                for lab, r in rms.items()) + ".")
    params = {"model": "filament", "size": [layered.width, layered.height], "samples": samples, "batches": batches,
              "relative_rms": {lab: {k: round(v, 4) for k, v in r.items()} for lab, r in rms.items()},
              "materials": {k: m.to_dict() for k, m in layered.materials.items() if k != "default"}}
    files = _save_mpl(fig, out / "layered_ibl", caption, params, "layered-ibl")
    return Figure("layered-ibl", files, caption, params)
