"""Figure ``energy``: directional albedo, Phong gains energy, microfacet models conserve it (white furnace).
"""

from __future__ import annotations

from pathlib import Path
import numpy as np

from .common import Figure, _save_mpl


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
