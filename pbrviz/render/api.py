"""``pbrviz.render``: visibility, then shading, then display, on one backend."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..models import model as get_model
from .gbuffer import GBuffer

__all__ = ["render", "RenderResult", "RENDER_BACKENDS", "parse_size"]

RENDER_BACKENDS = ("opencl", "numpy")


@dataclass
class RenderResult:
    """A rendered frame.

    Attributes
    ----------
    linear : (H, W, 3) float32 linear radiance (0 on background pixels)
    image : (H, W, 3) uint8, as displayed (tone mapped, encoded, quantised)
    mask : (H, W) bool coverage
    timings : dict of seconds: ``visibility``, ``shading``, ``total``
    gbuffer : the G-buffer that was shaded
    model, backend, scene_name : what made it
    """

    linear: np.ndarray
    image: np.ndarray
    mask: np.ndarray
    timings: dict
    gbuffer: GBuffer
    model: str
    backend: str
    scene_name: str = ""
    metadata: dict = field(default_factory=dict)

    def save(self, path) -> Path:
        """Save by extension: ``.png`` (8-bit, as displayed), ``.npy`` / ``.exr`` (linear).

        The file is written whole or not at all (through a temporary file).
        """
        path = Path(path)
        ext = path.suffix.lower()
        if ext not in (".png", ".npy", ".exr"):
            raise ValueError(f"cannot save {path.name}: the extension must be .png, .npy or .exr")
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.partial{ext}")
        try:
            if ext == ".png":
                from PIL import Image, PngImagePlugin

                info = PngImagePlugin.PngInfo()
                for k, v in {"scene": self.scene_name, "model": self.model, "backend": self.backend,
                             **{k: str(v) for k, v in self.metadata.items()}}.items():
                    info.add_text(k, str(v))
                Image.fromarray(self.image).save(tmp, format="PNG", pnginfo=info)
            elif ext == ".npy":
                with open(tmp, "wb") as fh:
                    np.save(fh, self.linear)
            else:
                from .exr import write_exr

                write_exr(tmp, self.linear)
            tmp.replace(path)
        finally:
            tmp.unlink(missing_ok=True)
        return path


def parse_size(size):
    """``(w, h)``, ``"WxH"`` or an int (square) -> (w, h); ValueError otherwise."""
    if size is None:
        return None
    if isinstance(size, str):
        parts = size.lower().split("x")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise ValueError(f"size must look like WIDTHxHEIGHT (e.g. 640x480), got {size!r}")
        w, h = int(parts[0]), int(parts[1])
    elif isinstance(size, (int, np.integer)):
        w = h = int(size)
    else:
        try:
            w, h = (int(v) for v in size)
        except (TypeError, ValueError):
            raise ValueError(f"size must be (width, height), 'WxH' or an int, got {size!r}") from None
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise ValueError(f"size must be between 1 and 16384 pixels per side, got {w}x{h}")
    return w, h


def render(scene, *, model=None, backend: str = "opencl", size=None) -> RenderResult:
    """Render a scene: ray-cast a G-buffer, shade every pixel, encode for display.

    Parameters
    ----------
    scene : Scene or str
        A :class:`pbrviz.scene.Scene`, a built-in name or a scene file path
        (see :func:`pbrviz.load_scene`).
    model : str or BRDFModel, optional
        Defaults to the scene's own ``model``.
    backend : {"opencl", "numpy"}
        ``opencl``: float32 kernels (the fast path); ``numpy``: the float64 reference.
    size : (w, h), "WxH" or int, optional
        Overrides the scene's image size.

    Examples
    --------
    >>> import pbrviz
    >>> res = pbrviz.render("spheres", size=(128, 128))      # doctest: +SKIP
    >>> res.save("out/spheres.png")                          # doctest: +SKIP
    """
    from ..scene import Scene, load_scene
    from .shading import shade
    from .visibility import gbuffer

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    if backend not in RENDER_BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(RENDER_BACKENDS)}, got {backend!r}")
    m = get_model(model if model is not None else scene.model)
    wh = parse_size(size) or (scene.width, scene.height)
    t0 = time.perf_counter()
    gb = gbuffer(scene, backend=backend, width=wh[0], height=wh[1])
    t1 = time.perf_counter()
    lin, img = shade(gb, scene, m, backend=backend)
    t2 = time.perf_counter()
    return RenderResult(lin, img, gb.mask.copy(), {"visibility": t1 - t0, "shading": t2 - t1,
                                                   "total": t2 - t0},
                        gb, m.name, backend, scene.name)
