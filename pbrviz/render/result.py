"""The result of a frame: :class:`RenderResult`, whichever path or backend drew it.

:func:`pbrviz.render`, :meth:`pbrviz.render.Renderer.render` and
:func:`pbrviz.render.vtk_backend.render_vtk` all return one; it is importable as
``pbrviz.RenderResult`` and ``pbrviz.render.api.RenderResult`` too.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["RenderResult"]


class RenderResult:
    """A rendered frame.

    Attributes
    ----------
    linear : (H, W, 3) float32 linear radiance (0 on background pixels)
    image : (H, W, 3) uint8, as displayed (tone mapped, encoded, quantised)
    mask : (H, W) bool coverage
    timings : dict of seconds: ``visibility``, ``shading``, ``total`` (the fused
        path has one pass: ``fused`` holds it, ``visibility`` + ``shading`` = ``total``
        there with ``shading`` 0)
    gbuffer : the G-buffer that was shaded
    model, backend, scene_name : what made it
    path : ``"gbuffer"`` or ``"fused"`` (8-bit pixels in one pass, no G-buffer)
    rgba : (H, W, 4) uint8, ``image`` with alpha 255 on covered pixels, 0 on
        background: written by the fused kernel itself with ``rgba=True``
        (then ``image`` is a view of it), else put together on first use
    scene, brdf_model : the checked Scene and the BRDFModel that drew it (None from
        VTK's own render): what :func:`pbrviz.probe` reads a pixel back to
    material_pass : the G-buffer path's :class:`~pbrviz.render.texturing.MaterialPass` of a
        textured or emissive frame (its per-pixel materials, what the probe reads), else None

    A frame drawn by the fused path has no G-buffer and no linear radiance;
    reading ``linear`` or ``gbuffer`` draws them once, by the G-buffer path
    (whose 8-bit pixels are byte-identical to the fused ones).

    Examples
    --------
    >>> import pbrviz
    >>> res = pbrviz.render("phong-vs-pbr", size=(24, 16), backend="numpy")
    >>> res.image.shape, res.linear.shape, res.mask.shape, res.rgba.shape
    ((16, 24, 3), (16, 24, 3), (16, 24), (16, 24, 4))
    >>> res.model, res.backend, res.path
    ('learnopengl', 'numpy', 'gbuffer')
    >>> bool((res.rgba[..., 3] == 255).sum() == res.mask.sum())   # alpha is the coverage
    True
    """

    def __init__(self, linear, image, mask, timings, gbuffer, model, backend, scene_name="", metadata=None,
                 *, path: str = "gbuffer", complete=None):
        self._linear = linear
        self.image = image
        self._mask = mask              # None with an RGBA8 frame: read from its alpha when asked
        self.timings = timings
        self._gbuffer = gbuffer
        self.model = model
        self.backend = backend
        self.scene_name = scene_name
        self.metadata = {} if metadata is None else metadata
        self.path = path
        self._complete = complete
        self.stderr = None  # per-pixel standard error (the IBL Monte Carlo reference)
        self._rgba = None
        self.scene = None      # the pixel probe reads the frame back to them
        self.brdf_model = None
        self.material_pass = None

    @property
    def mask(self):
        if self._mask is None and self._rgba is not None:
            self._mask = self._rgba[..., 3] != 0
        return self._mask

    @mask.setter
    def mask(self, value):
        self._mask = value

    @property
    def rgba(self):
        if self._rgba is None:
            self._rgba = np.dstack([self.image, np.where(self.mask, 255, 0).astype(np.uint8)])
        return self._rgba

    def _fill(self):
        if self._complete is not None:
            self._linear, self._gbuffer = self._complete()
            self._complete = None

    @property
    def linear(self):
        if self._linear is None:
            self._fill()
        return self._linear

    @linear.setter
    def linear(self, value):
        self._linear = value

    @property
    def gbuffer(self):
        if self._gbuffer is None:
            self._fill()
        return self._gbuffer

    @gbuffer.setter
    def gbuffer(self, value):
        self._gbuffer = value

    def __repr__(self) -> str:
        h, w = self.image.shape[:2]
        return (f"RenderResult({self.scene_name!r}, {w}x{h}, model={self.model!r}, backend={self.backend!r}, "
                f"path={self.path!r})")

    def save(self, path, *, alpha: bool = False) -> Path:
        """Save by extension: ``.png`` (8-bit, as displayed), ``.npy`` / ``.exr`` (linear).

        ``alpha``: a PNG with :attr:`rgba` (alpha 255 on the scene, 0 on the background),
        e.g. ``pbrviz.render("spheres", rgba=True).save("s.png", alpha=True)``. The file is
        written whole or not at all (through a temporary file).
        """
        path = Path(path)
        ext = path.suffix.lower()
        if ext not in (".png", ".npy", ".exr"):
            raise ValueError(f"cannot save {path.name}: the extension must be .png, .npy or .exr")
        if alpha and ext != ".png":
            raise ValueError(f"cannot save {path.name} with alpha: only .png has an alpha channel here "
                             "(.npy and .exr keep linear radiance)")
        from ..atomic import write_atomic  # import time: loaded by the first save

        def write(tmp):
            if ext == ".png":
                from PIL import Image, PngImagePlugin

                info = PngImagePlugin.PngInfo()
                for k, v in {"scene": self.scene_name, "model": self.model, "backend": self.backend,
                             **{k: str(v) for k, v in self.metadata.items()}}.items():
                    info.add_text(k, str(v))
                Image.fromarray(self.rgba if alpha else self.image).save(tmp, format="PNG", pnginfo=info)
            elif ext == ".npy":
                with open(tmp, "wb") as fh:
                    np.save(fh, self.linear)
            else:
                from .exr import write_exr  # import time: loaded by the first save

                write_exr(tmp, self.linear)

        return write_atomic(path, write)
