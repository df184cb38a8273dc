"""What is drawn around a BRDF lobe, and the lobe in a plotter: arrows, surface, angle grid, labels.

The lobe meshes themselves come from :mod:`pbrviz.lobes` (which re-exports
these names). Everything here builds PyVista objects; PyVista is imported on
first use (:mod:`pbrviz._pyvista`).

Examples
--------
>>> from pbrviz.lobe_plot import surface_disc     # doctest: +SKIP
>>> surface_disc().n_points > 0                   # doctest: +SKIP
True
"""

from __future__ import annotations

import math

import numpy as np

from ._pyvista import pyvista
from .lobes import _check_wi, lobe, mirror_direction
from .models import Material

_HALF_PI = 0.5 * math.pi

__all__ = ["font_file", "incident_arrow", "mirror_arrow", "surface_disc", "hemisphere_grid",
           "angle_labels", "add_context", "add_lobe", "plot_lobe"]


# --------------------------------------------------------------------------- context geometry

def font_file() -> str | None:
    """A TrueType font with Greek letters (matplotlib's DejaVu Sans) for VTK text; None if absent.

    VTK's built-in fonts have no θ or φ.
    """
    from pathlib import Path

    try:
        import matplotlib

        f = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"
    except Exception:  # pragma: no cover - matplotlib is a dependency
        return None
    return str(f) if f.is_file() else None


def incident_arrow(wi, *, length: float = 1.25):
    """An arrow from ``length * wi`` to the origin: the light arriving."""
    pv = pyvista()

    w = _check_wi(wi)
    return pv.Arrow(start=w * length, direction=-w, scale=length, tip_length=0.14,
                    tip_radius=0.035, shaft_radius=0.009)


def mirror_arrow(wi, *, length: float = 1.25, start: float = 1.0):
    """A short arrow along the mirror direction of ``wi``, from radius ``start`` to ``length``.

    It starts outside the unit hemisphere so that it points at a narrow specular
    lobe (drawn to radius 1) without hiding it.
    """
    pv = pyvista()

    m = mirror_direction(_check_wi(wi))
    return pv.Arrow(start=m * start, direction=m, scale=length - start, tip_length=0.4,
                    tip_radius=0.12, shaft_radius=0.04)


def surface_disc(radius: float = 1.3, *, resolution: int = 96):
    """The surface: a disc in the z = 0 plane around the origin."""
    pv = pyvista()

    return pv.Disc(center=(0.0, 0.0, 0.0), inner=0.0, outer=radius, normal=(0.0, 0.0, 1.0),
                   r_res=1, c_res=resolution)


def hemisphere_grid(radius: float = 1.0, *, theta_step: float = 15.0, phi_step: float = 30.0,
                    resolution: int = 90):
    """Parallels every ``theta_step`` and meridians every ``phi_step`` degrees, as lines.

    Note: these are the BRDF angles (theta polar from z, phi azimuth), not
    ``pyvista.Sphere``'s (there ``theta`` is the azimuth and ``phi`` the polar angle).
    """
    pv = pyvista()

    lines, pts = [], []

    def polyline(p):
        start = sum(len(q) for q in pts)
        pts.append(p)
        lines.append(np.concatenate([[len(p)], start + np.arange(len(p))]))

    u = np.linspace(0.0, 2.0 * math.pi, 4 * resolution + 1)
    for t in np.radians(np.arange(theta_step, 90.0 + 1e-9, theta_step)):
        polyline(radius * np.stack([math.sin(t) * np.cos(u), math.sin(t) * np.sin(u),
                                    np.full_like(u, math.cos(t))], -1))
    v = np.linspace(0.0, _HALF_PI, resolution + 1)
    for p in np.radians(np.arange(0.0, 360.0 - 1e-9, phi_step)):
        polyline(radius * np.stack([np.sin(v) * math.cos(p), np.sin(v) * math.sin(p), np.cos(v)], -1))
    return pv.PolyData(np.concatenate(pts), lines=np.concatenate(lines))


def angle_labels(radius: float = 1.0, *, theta_step: float = 30.0, phi_step: float = 90.0,
                 phi_label: float = 90.0):
    """Label positions and texts: theta along the meridian at ``phi_label`` and phi on the rim.

    Returns ``(points (K, 3), labels list[str])``.
    """
    pts, labels = [], []
    pl = math.radians(phi_label)
    for td in np.arange(theta_step, 90.0 + 1e-9, theta_step):
        t = math.radians(td)
        pts.append(1.04 * radius * np.array([math.sin(t) * math.cos(pl), math.sin(t) * math.sin(pl),
                                             math.cos(t)]))
        labels.append(f"θ {td:g}°")
    for pd in np.arange(0.0, 360.0 - 1e-9, phi_step):
        p = math.radians(pd)
        pts.append(1.18 * radius * np.array([math.cos(p), math.sin(p), 0.0]))
        labels.append(f"φ {pd:g}°")
    return np.array(pts), labels


def add_context(plotter, wi, *, radius: float = 1.0, labels: bool = True, font_size: int = 12):
    """Add the surface disc, the hemisphere grid, the incident and mirror arrows.

    Returns a dict of the actors (``disc``, ``grid``, ``incident``, ``mirror``,
    ``labels``), none of them pickable. To follow a new ``wi``, copy
    :func:`incident_arrow` / :func:`mirror_arrow` into the arrows' datasets
    (``actors["incident"].mapper.dataset.copy_from(...)``).
    """
    out = {}
    out["disc"] = plotter.add_mesh(surface_disc(1.3 * radius), color="#9aa3ad", opacity=0.30,
                                   pickable=False, name="ctx-disc", show_scalar_bar=False)
    out["grid"] = plotter.add_mesh(hemisphere_grid(radius), color="#c8ced6", opacity=0.35,
                                   line_width=1, pickable=False, name="ctx-grid")
    out["incident"] = plotter.add_mesh(incident_arrow(wi, length=1.25 * radius), color="#ffb000",
                                       pickable=False, name="ctx-incident")
    out["mirror"] = plotter.add_mesh(mirror_arrow(wi, length=1.25 * radius), color="#5ab4ff",
                                     pickable=False, name="ctx-mirror")
    if labels:
        pts, text = angle_labels(radius)
        out["labels"] = plotter.add_point_labels(pts, text, font_size=font_size, text_color="#dde3ea",
                                                 shape=None, show_points=False, always_visible=True,
                                                 name="ctx-labels", pickable=False,
                                                 font_file=font_file())
    return out


def add_lobe(plotter, mesh, *, cmap: str = "inferno", clim=None, scalar_bar: bool = True,
             name: str = "lobe", **kwargs):
    """Add a lobe coloured by its value (smooth shading); returns the actor."""
    v = np.asarray(mesh.point_data["value"])
    top = float(v.max()) if v.size else 1.0
    clim = clim or (0.0, top if top > 0 else 1.0)
    sbar = dict(title=f"{mesh.field_data['term'][0]}\n",
                n_labels=3, fmt="%.3g", vertical=True, position_x=0.83, position_y=0.07,
                height=0.36, width=0.045, color="#dde3ea", title_font_size=12, label_font_size=11)
    return plotter.add_mesh(mesh, scalars="value", cmap=cmap, clim=clim, smooth_shading=True,
                            show_scalar_bar=scalar_bar, scalar_bar_args=sbar if scalar_bar else None,
                            name=name, **kwargs)


def plot_lobe(model, material: Material, term: str, wi, *, plotter=None, off_screen=None,
              **kwargs):
    """One lobe with its context in a new (or given) Plotter; returns the plotter.

    Examples
    --------
    >>> import pbrviz
    >>> p = plot_lobe("vtk", pbrviz.Material(roughness=0.3), "f_r", incident_direction(45),
    ...               off_screen=True)                                   # doctest: +SKIP
    >>> p.screenshot("lobe.png")                                         # doctest: +SKIP
    """
    pv = pyvista()

    mesh = lobe(model, material, term, wi, **kwargs)
    p = plotter or pv.Plotter(off_screen=off_screen)
    top = float(mesh.field_data["max_value"][0])
    actor = add_lobe(p, mesh)
    if top > 0:
        actor.scale = (1.0 / top,) * 3  # fit the lobe into the unit hemisphere of the context
    add_context(p, wi)
    p.camera_position = [(2.6, -3.6, 2.4), (0.0, 0.0, 0.3), (0.0, 0.0, 1.0)]
    return p
