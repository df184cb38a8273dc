"""The figure gallery: every figure of pbrviz as a function, headless and reproducible.

Each figure function takes an output folder and a base ``size`` (pixels of
the rendered panels) and returns a :class:`Figure` record with the files it
wrote, a caption and the parameters that made it. The same record is written
next to the images as ``NAME.json`` and into the PNG text chunks, so every
image says how it was made. Seeds are fixed and no timestamps are written:
the same call twice gives the same bytes.

Examples
--------
>>> from pbrviz.figures import FIGURES, make_figure
>>> sorted(FIGURES)[:2]                                  # doctest: +SKIP
['crosscheck', 'energy']
>>> rec = make_figure("radiometry", "out/figures")       # doctest: +SKIP
>>> rec.files                                            # doctest: +SKIP
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

__all__ = ["FIGURES", "Figure", "make_figure", "figure_names"]


@dataclass
class Figure:
    """What a figure function made: files, caption and the parameters used."""

    name: str
    files: list = field(default_factory=list)
    caption: str = ""
    params: dict = field(default_factory=dict)

    def sidecar(self) -> dict:
        return {"name": self.name, "caption": self.caption, "params": self.params,
                "files": [Path(f).name for f in self.files]}


# ----------------------------------------------------------------- writers

def _png_meta(fig_name: str, caption: str, params: dict) -> dict:
    return {"Title": fig_name, "Description": caption, "Comment": json.dumps(params, sort_keys=True),
            "Software": "pbrviz"}


def _save_mpl(fig, path: Path, caption: str, params: dict, name: str, formats=("png",)) -> list:
    """Save a matplotlib Figure deterministically (no dates, fixed SVG ids)."""
    import matplotlib

    out = []
    for ext in formats:
        p = path.with_suffix("." + ext)
        tmp = p.with_name(f".{p.name}.partial.{ext}")
        if ext == "png":
            meta = _png_meta(name, caption, params)
        elif ext == "pdf":
            meta = {"Title": name, "Subject": caption, "Creator": "pbrviz", "Producer": "pbrviz",
                    "CreationDate": None, "ModDate": None}
        else:
            meta = {"Title": name, "Description": caption, "Date": None, "Creator": "pbrviz"}
        with matplotlib.rc_context({"svg.hashsalt": "pbrviz", "pdf.compression": 6}):
            fig.savefig(tmp, format=ext, metadata=meta)
        tmp.replace(p)
        out.append(p)
    return out


def _save_rgb(img: np.ndarray, path: Path, caption: str, params: dict, name: str) -> Path:
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    for k, v in _png_meta(name, caption, params).items():
        info.add_text(k, v)
    p = path.with_suffix(".png")
    tmp = p.with_name(f".{p.name}.partial.png")
    Image.fromarray(np.ascontiguousarray(img)).save(tmp, format="PNG", pnginfo=info)
    tmp.replace(p)
    return p


# ----------------------------------------------------------------- figures

GRID_MODELS = ("learnopengl", "vtk", "exact", "filament")


def fig_sphere_grid(out: Path, *, size: int = 384) -> Figure:
    """The seed's 7x7 sphere grid under each model, and where the models differ."""
    from matplotlib.figure import Figure as MplFigure

    import pbrviz

    scene = pbrviz.load_scene("spheres")
    res = {m: pbrviz.render(scene, model=m, size=(size, size)) for m in GRID_MODELS}
    ref = res["learnopengl"].linear
    n = len(GRID_MODELS)
    fig = MplFigure(figsize=(3.2 * n, 6.6), dpi=100, layout="constrained")
    axes = fig.subplots(2, n)
    lum = np.array([0.2126, 0.7152, 0.0722])
    im = None
    for j, m in enumerate(GRID_MODELS):
        ax = axes[0, j]
        ax.imshow(res[m].image)
        ax.set_title(m, fontsize=11)
        ax.axis("off")
        ax = axes[1, j]
        d = np.abs((res[m].linear - ref) @ lum) / np.maximum(ref @ lum, 1e-3)
        im = ax.imshow(np.log10(np.maximum(d, 1e-6)), vmin=-4, vmax=0, cmap="magma")
        ax.set_title("same as learnopengl" if m == "learnopengl" else f"|{m} − learnopengl| / learnopengl",
                     fontsize=9)
        ax.axis("off")
    fig.colorbar(im, ax=axes[1, :].tolist(), shrink=0.8, label="log10 relative luminance difference")
    fig.suptitle("The seed's sphere grid (metallic by row, roughness by column) under four models",
                 fontsize=12)
    caption = ("The seed's 7×7 grid (metallic = row/7 bottom to top, roughness = clamp(col/7, 0.05, 1) "
               "left to right, albedo (0.5, 0, 0), four point lights of 300 at (±10, ±10, 10)) rendered "
               "with the OpenCL backend under learnopengl, vtk, exact and filament; bottom row: relative "
               "luminance difference to learnopengl.")
    params = {"scene": "spheres", "models": list(GRID_MODELS), "size": size, "backend": "opencl"}
    files = _save_mpl(fig, out / "sphere_grid", caption, params, "sphere-grid")
    return Figure("sphere-grid", files, caption, params)


def fig_phong_vs_pbr(out: Path, *, size: int = 384) -> Figure:
    """The same object under the same lights: Phong, Blinn-Phong and two microfacet models."""
    import pbrviz
    from pbrviz.render.montage import side_by_side

    models = ("phong", "blinn-phong", "phong-normalized", "learnopengl", "exact")
    scene = pbrviz.load_scene("phong-vs-pbr")
    results = [pbrviz.render(scene, model=m, size=(size, size)) for m in models]
    img = side_by_side([r.image for r in results], list(models))
    caption = ("One gold-like sphere on a grey floor under the seed's four point lights, rendered with "
               "the seed's Phong and Blinn-Phong, the energy-normalised Phong, the seed's PBR "
               "(learnopengl) and the exact microfacet model: same lights, same radiometry.")
    params = {"scene": "phong-vs-pbr", "models": list(models), "size": size, "backend": "opencl"}
    return Figure("phong-vs-pbr", [_save_rgb(img, out / "phong_vs_pbr", caption, params, "phong-vs-pbr")],
                  caption, params)


def fig_energy(out: Path, *, size: int = 384) -> Figure:
    """Directional albedo: Phong gains energy, microfacet models conserve (white furnace)."""
    from matplotlib.figure import Figure as MplFigure

    import pbrviz

    samples = 4096 if size >= 128 else 256
    mu = np.linspace(0.05, 1.0, 12 if size >= 128 else 5)
    fig = MplFigure(figsize=(11, 4.2), dpi=100, layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    white = pbrviz.Material(base_color=1.0, metallic=0.0, roughness=0.5, diffuse_strength=1.0,
                            specular_strength=0.5, shininess=32)
    for name, label in (("phong", "Phong (seed: kd 1, ks 0.5)"), ("blinn-phong", "Blinn-Phong (seed)"),
                        ("phong-normalized", "Phong normalised, kd + ks = 1"),
                        ("blinn-phong-normalized", "Blinn-Phong normalised, kd + ks = 1")):
        mat = white if "normalized" not in name else white.replace(diffuse_strength=0.5)
        E = pbrviz.directional_albedo(name, mat, mu, samples=samples).E[:, 0]
        ax1.plot(mu, E, marker="o", ms=3, label=label)
    for name in ("learnopengl", "exact"):
        E = pbrviz.directional_albedo(name, white, mu, samples=samples).E[:, 0]
        ax1.plot(mu, E, marker="s", ms=3, label=f"{name} (white dielectric)")
    ax1.axhline(1.0, color="k", lw=0.8, ls="--")
    ax1.set_yscale("log")
    ax1.set_xlabel("cos θo")
    ax1.set_ylabel("directional albedo E(μ)")
    ax1.set_title("white material: what comes back out", fontsize=10)
    ax1.legend(fontsize=7)
    for r in (0.1, 0.3, 0.5, 0.7, 1.0):
        m = pbrviz.model("exact").replace(F="one", diffuse="none")
        E = pbrviz.directional_albedo(m, pbrviz.Material(base_color=1.0, metallic=1.0, roughness=r), mu,
                                      samples=samples).E[:, 0]
        ax2.plot(mu, E, label=f"r = {r:g}")
    ax2.axhline(1.0, color="k", lw=0.8, ls="--")
    ax2.set_ylim(0.4, 1.05)
    ax2.set_xlabel("cos θo")
    ax2.set_ylabel("E(μ) with F = 1")
    ax2.set_title("white furnace, exact GGX + Smith: single scattering loses energy", fontsize=10)
    ax2.legend(fontsize=8)
    caption = ("Left: directional albedo of a white material: the seed's Phong and Blinn-Phong reflect "
               "up to π times more than they receive; the normalised forms stay below 1 and the microfacet "
               "models near 1 (the seed's split kD = (1 − F(h·v))(1 − metallic) is not exactly energy "
               "conserving: a white dielectric reaches about 1.1 at grazing). Right: white furnace (F = 1, no diffuse) of GGX with exact Smith G: energy is "
               "lost to multiple scattering as roughness grows.")
    params = {"samples": samples, "mu": [round(float(x), 6) for x in mu]}
    files = _save_mpl(fig, out / "energy", caption, params, "energy", formats=("png", "pdf", "svg"))
    return Figure("energy", files, caption, params)


def fig_radiometry(out: Path, *, size: int = 384) -> Figure:
    """The seed's radiometry: inverse-square falloff and Lambert's cosine law."""
    from matplotlib.figure import Figure as MplFigure

    from pbrviz.render.shade_np import point_falloff

    fig = MplFigure(figsize=(11, 4.0), dpi=100, layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    d = np.logspace(-1, 2, 300)
    ax1.loglog(d, 300 * point_falloff(d * d, 0.0), label="I / d² (I = 300, the seed's lights)")
    ax1.loglog(d, 300 * point_falloff(d * d, 20.0), ls="--", label="windowed, radius 20: (1 − (d/r)⁴)² I / d²")
    ax1.axvline(np.sqrt(281), color="0.5", lw=0.8)
    ax1.annotate("grid centre to a light, d = √281", (np.sqrt(281), 3), fontsize=8, rotation=90,
                 xytext=(3, 0), textcoords="offset points")
    ax1.set_xlabel("distance d")
    ax1.set_ylabel("irradiance at normal incidence")
    ax1.set_title("inverse-square falloff", fontsize=10)
    ax1.legend(fontsize=8)
    th = np.linspace(0, 90, 181)
    ax2.plot(th, np.cos(np.radians(th)), label="E / E⊥ = cos θ (Lambert)")
    ax2.plot(th, np.cos(np.radians(th)) ** 0 * (th < 90), ls=":", label="no cosine (wrong)")
    ax2.set_xlabel("angle between light and normal θ [degrees]")
    ax2.set_ylabel("relative irradiance")
    ax2.set_title("the cosine law: light spreads over a larger area", fontsize=10)
    ax2.legend(fontsize=8)
    caption = ("Radiometry as the seed uses it: a point light of intensity I gives irradiance "
               "I cos θ / d² (left: the 1/d² falloff, with the optional smooth window that lets far "
               "pixels skip a light; right: the cosine factor).")
    params = {"intensity": 300, "window_radius": 20}
    files = _save_mpl(fig, out / "radiometry", caption, params, "radiometry", formats=("png", "pdf", "svg"))
    return Figure("radiometry", files, caption, params)


def fig_stability(out: Path, *, size: int = 384) -> Figure:
    """Where float32 and approximations lose accuracy (the stress heatmaps)."""
    from pbrviz.stress import write_heatmaps

    files = [Path(p) for p in write_heatmaps(out, dpi=110 if size >= 128 else 40)]
    caption = ("log10 relative error over (angle, roughness): the textbook GGX denominator against the "
               "cancellation-free form in float32, the seed's max(denom, 0.001) guard, Hammon's fast "
               "visibility and Schlick's Fresnel against the exact forms.")
    params = {"dpi": 110 if size >= 128 else 40}
    return Figure("stability", files, caption, params)


def fig_lobes(out: Path, *, size: int = 384) -> Figure:
    """The lobe gallery: D, G1, F and f_r across roughness as 3D polar plots, and models overlaid in 2D."""
    import pyvista as pv

    import pbrviz
    from pbrviz.lobes import add_context, incident_direction, lobe
    from pbrviz.plots import plot_lobe_slices
    from pbrviz.render.montage import side_by_side

    theta = 45.0
    wi = incident_direction(theta)
    mat = pbrviz.Material(base_color=(0.95, 0.64, 0.54), metallic=1.0)
    terms = ("D", "G1", "F", "f_r")
    rough = (0.2, 0.5, 0.8)
    res = (48, 96) if size >= 128 else (16, 32)
    cell = max(size // 2, 64)
    rows = []
    for term in terms:
        imgs = []
        for r in rough:
            mesh = lobe("exact", mat.replace(roughness=r), term, wi, resolution=res,
                        cosine=term in ("D", "f_r"))
            vmax = float(np.max(mesh["value"])) or 1.0
            mesh = mesh.scale(1.0 / vmax, inplace=False)  # every lobe drawn to the same height
            p = pv.Plotter(off_screen=True, window_size=(cell, cell), lighting="light_kit")
            p.add_mesh(mesh, scalars="value", cmap="inferno", clim=[0.0, vmax], show_scalar_bar=False,
                       smooth_shading=True)  # colour from 0 to the lobe's maximum
            add_context(p, wi, labels=False)
            p.camera_position = [(3.2, -2.6, 1.9), (0, 0, 0.35), (0, 0, 1)]
            p.set_background("white")
            imgs.append(p.screenshot(return_img=True))
            p.close()
        rows.append(side_by_side(imgs, [f"{term}, r = {r:g}" for r in rough]))
    grid = np.concatenate(rows, axis=0)
    caption3 = (f"3D polar plots of the exact model's terms (copper, θi = {theta:g}°): the radius along each "
                "direction is the term's value, scaled so each lobe has the same height. D (× cos θh) over "
                "half vectors, G1 over directions, F over the angle to the half vector, f_r × cos θi over "
                "outgoing directions; roughness widens D and f_r and lowers G1 at grazing angles.")
    params3 = {"model": "exact", "theta_i": theta, "roughness": list(rough), "terms": list(terms),
               "resolution": list(res), "cell": cell}
    files = [_save_rgb(grid, out / "lobes_3d", caption3, params3, "lobes")]
    fig = plot_lobe_slices(("learnopengl", "vtk", "filament", "exact"), roughness=rough, theta_i=theta,
                           term="f_r", scale="log")
    caption2 = ("f_r × cos θi in the plane of incidence, log10(1 + x), four models overlaid: VTK's "
                "visibility with alpha = r instead of r² darkens its lobe at high roughness.")
    files += _save_mpl(fig, out / "lobes_slices", caption2, {"roughness": list(rough), "theta_i": theta},
                       "lobes", formats=("png", "pdf", "svg"))
    return Figure("lobes", files, caption3 + " " + caption2, params3)


def fig_crosscheck(out: Path, *, size: int = 384) -> Figure:
    """pbrviz's vtk model against VTK's own PBR render of the sphere grid: the difference heatmap."""
    from pbrviz.crosscheck import crosscheck

    w = size
    rep = crosscheck("spheres", size=(w, int(w * 0.75)))
    p = out / "crosscheck_spheres.png"
    rep.save_heatmap(p)
    d = rep.to_dict()
    caption = (f"VTK {d['vtk_version']} PBR render of the sphere grid against pbrviz's vtk model on VTK's "
               f"own surface: {100 * d['identical_fraction']:.3f} % of {d['interior_pixels']} interior pixels "
               f"byte-identical, max difference {d['max_byte_diff']}; the physically consistent visibility "
               f"moves the image by ΔE2000 {d['consistent_model_delta_e_mean']:.2f} on average.")
    params = {"scene": "spheres", "size": [w, int(w * 0.75)],
              **{k: d[k] for k in ("identical_fraction", "max_byte_diff", "interior_pixels")}}
    _add_png_text(p, caption, params, "crosscheck")
    return Figure("crosscheck", [p], caption, params)


def fig_bench(out: Path, *, size: int = 384) -> Figure:
    """Run time against error with the Pareto front, from the recorded benchmark (data/bench.json)."""
    from pbrviz.bench import BenchReport, PathResult, plot_report

    from pbrviz.scene.builtin import data_dir

    src = data_dir() / "bench.json"  # a recorded full run: timings vary, the figure must not
    data = json.loads(src.read_text())
    rep = BenchReport([PathResult(p["name"], p.get("group", ""), p["seconds"], p["error"], p.get("note", ""))
                       for p in data["paths"]], data.get("ratios", {}), data.get("scaling", {}),
                      data.get("meta", {}))
    fig = plot_report(rep)
    caption = ("Run time against max relative error (vs the float64 NumPy reference) for each group of "
               "paths of one `pbrviz bench` run, Pareto front in red; numbers from data/bench.json "
               f"({rep.meta.get('device', '')}).")
    params = {"source": "data/bench.json", "device": rep.meta.get("device", "")}
    files = _save_mpl(fig, out / "bench_time_vs_error", caption, params, "bench", formats=("png", "pdf", "svg"))
    return Figure("bench", files, caption, params)


def _add_png_text(path: Path, caption: str, params: dict, name: str):
    """Rewrite a PNG with the caption and parameters in its text chunks."""
    from PIL import Image

    img = np.asarray(Image.open(path).convert("RGB"))
    _save_rgb(img, path, caption, params, name)


#: name -> figure function; ``pbrviz figures --list`` prints them in this order.
FIGURES: dict[str, Callable[..., Figure]] = {
    "lobes": fig_lobes,
    "sphere-grid": fig_sphere_grid,
    "phong-vs-pbr": fig_phong_vs_pbr,
    "energy": fig_energy,
    "radiometry": fig_radiometry,
    "crosscheck": fig_crosscheck,
    "stability": fig_stability,
    "bench": fig_bench,
}


def figure_names() -> list[str]:
    return list(FIGURES)


def make_figure(name: str, out_dir, *, size: int = 384) -> Figure:
    """Make one figure into ``out_dir`` and write its ``NAME.json`` sidecar."""
    if name not in FIGURES:
        raise ValueError(f"unknown figure {name!r}; the figures are: {', '.join(FIGURES)}")
    if not (16 <= int(size) <= 4096):
        raise ValueError(f"size must be between 16 and 4096 pixels, got {size}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rec = FIGURES[name](out, size=int(size))
    side = out / f"{name}.json"
    side.write_text(json.dumps(rec.sidecar(), indent=2, sort_keys=True) + "\n")
    rec.files.append(side)
    return rec
