"""An image shown pixel for pixel in a renderer's viewport, copied into the framebuffer.

The explorer's sphere panes are pictures: a 512² RGB image shown at its own
size. Drawn as a textured quad (what :meth:`.Explorer._build_image_pane`
builds), llvmpipe runs VTK's polygon fragment shader over every pixel of the
pane, ~2.4 ms a pane, every time the pane is drawn. :class:`ImageBlit` copies
the image into the window's render framebuffer instead, with one
``glBlitFramebuffer`` from a texture holding it (same size, same 8-bit RGBA
format, nearest: a plain copy, ~0.3 ms), at the start of the renderer's
render; the renderer then skips its clear (the image covers its viewport) and
draws what lies over the image (the corner readouts) as before.

The same pixels: where the viewport is exactly the image's size, the quad's
nearest texels are the image's pixels, and the framebuffer's alpha is 1 under
both (the quad is opaque). Depth is set to 1 over the viewport, as the
renderer's clear does (the quad left its own depth there; nothing in a
picture pane reads it): copied in the same blit from a depth texture of the
framebuffer's format cleared once (llvmpipe draws a scissored clear as a quad
and waits for it, ~1.3 ms), else by that clear. Where the copy cannot stand for the quad (a viewport of
another size, e.g. a resized window, or a multisampled or flipped framebuffer)
the quad is drawn as before.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ImageBlit"]

# OpenGL enums (GL/glext.h)
_GL_READ_FRAMEBUFFER = 0x8CA8
_GL_FRAMEBUFFER = 0x8D40
_GL_SCISSOR_TEST = 0x0C11
_GL_COLOR_BUFFER_BIT = 0x4000
_GL_DEPTH_BUFFER_BIT = 0x0100
_GL_NEAREST = 0x2600
_VTK_UNSIGNED_CHAR = 3
#: GL depth formats -> vtkTextureObject's depth format enum (Fixed16, Fixed24, Fixed32, Float32);
#: the texture's own format is checked after allocation
_DEPTH_FORMATS = {0x81A5: 2, 0x81A6: 3, 0x81A7: 4, 0x8CAC: 5}


class ImageBlit:
    """Show an ``(n, n, 3)`` uint8 image in ``renderer``'s viewport by a framebuffer copy.

    Parameters
    ----------
    renderer : vtkRenderer
        The pane's renderer (its viewport is where the image goes).
    size : int
        The image's pixels per side.
    quad : vtkActor
        The textured quad that shows the image otherwise (kept, hidden while the
        copy stands for it).
    texture_image : pyvista.ImageData
        The quad's texture image; filled with the image only when the quad is drawn.

    Examples
    --------
    >>> blit = ImageBlit(renderer, 512, quad_actor, quad_image)   # doctest: +SKIP
    >>> blit.set(rgb)            # shown at the renderer's next render  # doctest: +SKIP
    """

    def __init__(self, renderer, size: int, quad, texture_image):
        self.renderer = renderer
        self.size = int(size)
        self.quad = quad
        self.texture_image = texture_image
        self.enabled = True                 # False: always the quad (tests compare the two)
        self.copied = None                  # whether the last render of the pane copied
        self._rgba = np.full((self.size, self.size, 4), 255, np.uint8)   # row 0 at the bottom
        self._image = None                  # the image as given (row 0 at the top)
        self._uploaded = False              # the texture holds _rgba
        self._quad_stale = True             # the quad's texture image lags the image
        self._texture = self._fbo = self._depth = None
        self.copy_depth = True              # False: depth by a scissored clear (tests compare)
        renderer.AddObserver("StartEvent", self._on_start)

    def set(self, image):
        """The image to show from the next render on (row 0 at the top)."""
        image = np.asarray(image)
        if image.shape != (self.size, self.size, 3) or image.dtype != np.uint8:
            raise ValueError(f"ImageBlit needs a ({self.size}, {self.size}, 3) uint8 image, "
                             f"got {image.shape} {image.dtype}")
        self._image = image
        for c in range(3):                   # GL rows: bottom first; one channel at a time is
            self._rgba[::-1, :, c] = image[:, :, c]   # ~4x faster than [..., :3] in one go
        self._uploaded = False
        self._quad_stale = True

    def can_copy(self) -> bool:
        """Whether a copy gives the quad's pixels here: viewport of the image's size,
        a single-sampled, unflipped render framebuffer."""
        rw = self.renderer.GetRenderWindow()
        if not self.enabled or rw is None or not hasattr(rw, "GetRenderFramebuffer"):
            return False
        fb = rw.GetRenderFramebuffer()
        return (tuple(self.renderer.GetSize()) == (self.size, self.size)
                and fb is not None and fb.GetMultiSamples() == 0 and not rw.GetFramebufferFlipY())

    def _on_start(self, renderer, _event):
        copy = self._image is not None and self.can_copy()
        self.copied = copy
        renderer.SetErase(not copy)
        self.quad.SetVisibility(not copy)
        if copy:
            self._copy(renderer)
        elif self._quad_stale and self._image is not None:
            self.texture_image.point_data["rgb"] = np.ascontiguousarray(
                self._image[::-1].reshape(-1, 3))
            self.texture_image.Modified()
            self._quad_stale = False

    def _copy(self, renderer):
        from vtkmodules.vtkRenderingOpenGL2 import vtkOpenGLFramebufferObject, vtkTextureObject

        rw = renderer.GetRenderWindow()
        state = rw.GetState()
        n = self.size
        if self._texture is None:
            self._texture = vtkTextureObject()
            self._texture.SetContext(rw)
            self._fbo = vtkOpenGLFramebufferObject()
            self._fbo.SetContext(rw)
            self._depth = self._depth_source(rw, vtkTextureObject)
        if not self._uploaded:
            self._texture.Create2DFromRaw(n, n, 4, _VTK_UNSIGNED_CHAR, self._rgba)
            state.PushFramebufferBindings()
            self._fbo.Bind(_GL_FRAMEBUFFER)
            self._fbo.AddColorAttachment(0, self._texture)
            if self._depth is not None:
                self._fbo.AddDepthAttachment(self._depth)
                state.vtkglDisable(_GL_SCISSOR_TEST)      # the whole of it: a plain fill
                state.vtkglClearDepth(1.0)
                state.vtkglDepthMask(True)
                state.vtkglClear(_GL_DEPTH_BUFFER_BIT)
            state.PopFramebufferBindings()
            self._uploaded = True
        x0, y0 = renderer.GetOrigin()
        state.vtkglEnable(_GL_SCISSOR_TEST)
        state.vtkglScissor(x0, y0, n, n)
        bits = _GL_COLOR_BUFFER_BIT
        if self._depth is not None:
            bits |= _GL_DEPTH_BUFFER_BIT     # depth 1, as the renderer's clear leaves it
        else:
            # what the renderer's clear does to depth (llvmpipe draws a scissored clear)
            state.vtkglClearDepth(1.0)
            state.vtkglDepthMask(True)
            state.vtkglColorMask(True, True, True, True)
            state.vtkglClear(_GL_DEPTH_BUFFER_BIT)
        state.PushReadFramebufferBinding()
        self._fbo.Bind(_GL_READ_FRAMEBUFFER)
        self._fbo.ActivateReadBuffer(0)
        state.vtkglBlitFramebuffer(0, 0, n, n, x0, y0, x0 + n, y0 + n, bits, _GL_NEAREST)
        state.PopReadFramebufferBinding()

    def _depth_source(self, rw, vtkTextureObject):
        """A depth texture of the render framebuffer's own format, cleared to 1 once: the
        copy then sets the pane's depth too (a plain copy, where llvmpipe draws a
        scissored clear, ~1.3 ms); None where the formats cannot be matched."""
        target = rw.GetRenderFramebuffer().GetDepthAttachmentAsTextureObject()
        if target is None or not self.copy_depth:
            return None
        fmt = target.GetInternalFormat(target.GetVTKDataType(), 1, False)
        depth = vtkTextureObject()
        depth.SetContext(rw)
        depth.AllocateDepth(self.size, self.size, _DEPTH_FORMATS.get(fmt, -1))
        if _DEPTH_FORMATS.get(fmt) is None or depth.GetInternalFormat(
                depth.GetVTKDataType(), 1, False) != fmt:
            depth.ReleaseGraphicsResources(rw)
            return None
        return depth

    def release(self):
        """Free the GL objects (before the window closes)."""
        rw = self.renderer.GetRenderWindow()
        for o in (self._fbo, self._texture, self._depth):
            if o is not None and rw is not None:
                o.ReleaseGraphicsResources(rw)
        self._texture = self._fbo = self._depth = None
        self._uploaded = False
