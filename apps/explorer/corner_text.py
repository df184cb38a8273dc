"""A pane's corner readout drawn as ``vtkCornerAnnotation`` draws it, at a fraction of its cost.

``plotter.add_text(text, position="upper_left", font_size=s)`` makes a
``vtkCornerAnnotation``, which picks its font size from the text and the
viewport: it steps the size one point at a time, laying the text out at each
size, until the text would fill 90 % of the viewport's width or height (or a
line would be taller than the viewport), and then draws at
``int(fit ** 0.35 * (s // 2))`` points. It does that on every change of the
text, starting from the size it drew at last — 20 to 80 layouts per change,
about 6 ms on llvmpipe, and a roughness step changes four readouts.

:class:`CornerText` draws the same pixels (a ``vtkTextMapper`` on a
``vtkActor2D`` at 5 pixels from the corner, the same size rule) but starts the
search from the size the rule gave last time, which is one or two layouts
for a text that changed a few digits; it refits when the viewport changes size.
"""

from __future__ import annotations

__all__ = ["CornerText", "annotation_font_size"]

#: vtkCornerAnnotation's defaults (VTK 9): size = int(fit ** NONLINEAR * linear), at most
#: MAXIMUM; nothing is drawn under MINIMUM points
NONLINEAR, MAXIMUM, MINIMUM = 0.35, 200, 6
_UPPER = {"upper_left": True, "lower_left": False}


def annotation_font_size(mapper, viewport, text: str, linear: float, start: int = 12):
    """The font size vtkCornerAnnotation draws ``text`` at in ``viewport``; also its fit.

    Returns ``(size, fit)``: ``fit`` is the largest size at which the text
    stays within 90 % of the viewport (and each line within its height), the
    search starting at ``start`` (its result does not depend on the start as
    long as the text's extent grows with the size).
    """
    tp = mapper.GetTextProperty()
    vw, vh = viewport.GetSize()
    tx, ty = int(0.9 * vw), int(0.9 * vh)
    lines = text.count("\n") + 1 if text else 0
    line_max = int(vh * 1.0) * (lines or 1)      # MaximumLineHeight 1.0
    wh = [0, 0]
    seen = {}      # size -> extent: the search steps back onto a size it measured (one layout less)

    def extent(s):
        if s not in seen:
            tp.SetFontSize(s)
            mapper.GetSize(viewport, wh)
            seen[s] = (wh[0], wh[1])
        return seen[s]

    s = max(int(start), 0)
    w, h = extent(s)
    while h < ty and w < tx and h < line_max and s < 100:
        s += 1
        w, h = extent(s)
    while (h > ty or w > tx or h > line_max) and s > 0:
        s -= 1
        w, h = extent(s)
    return min(int(s ** NONLINEAR * linear), MAXIMUM), s


class CornerText:
    """One corner readout of a renderer (``upper_left`` or ``lower_left``).

    Parameters
    ----------
    renderer : vtkRenderer
    position : {"upper_left", "lower_left"}
    font_size : int
        As for ``plotter.add_text`` with a corner position (the annotation's
        linear scale factor is ``font_size // 2``).
    prop : vtkTextProperty
        Colour, font file, line spacing (justification is set here).

    Examples
    --------
    >>> import pyvista as pv                                            # doctest: +SKIP
    >>> p = pv.Plotter(off_screen=True)                                 # doctest: +SKIP
    >>> t = CornerText(p.renderer, "upper_left", 12, pv.TextProperty())  # doctest: +SKIP
    >>> t.set("hello")                                                  # doctest: +SKIP
    """

    def __init__(self, renderer, position: str, font_size: int, prop):
        from vtkmodules.vtkRenderingCore import vtkActor2D, vtkTextMapper

        if position not in _UPPER:
            raise ValueError(f"position must be one of {', '.join(_UPPER)}, got {position!r}")
        self.renderer = renderer
        self.position = position
        self.linear = font_size // 2
        self.mapper = vtkTextMapper()
        self.mapper.SetTextProperty(prop)
        prop.SetJustificationToLeft()
        if _UPPER[position]:
            prop.SetVerticalJustificationToTop()
        else:
            prop.SetVerticalJustificationToBottom()
        self.actor = vtkActor2D()
        self.actor.SetMapper(self.mapper)
        self.actor.SetPickable(False)
        self.text = None
        self.font_size = None
        self._fit = 12
        self._size = None
        renderer.AddViewProp(self.actor)
        renderer.AddObserver("StartEvent", self._on_start)

    def set(self, text: str):
        """Show ``text`` (refitted only when it changed)."""
        text = text or " "
        if text != self.text:
            self.text = text
            self.mapper.SetInput(text)
            self._layout()

    def _layout(self):
        size = tuple(self.renderer.GetSize())
        self._size = size
        if self.text is None or 0 in size:
            return
        fs, self._fit = annotation_font_size(self.mapper, self.renderer, self.text, self.linear,
                                             start=self._fit)
        self.font_size = fs
        self.mapper.GetTextProperty().SetFontSize(fs)
        self.actor.SetVisibility(fs >= MINIMUM)
        self.actor.SetPosition(5, size[1] - 5 if _UPPER[self.position] else 5)

    def _on_start(self, renderer, _event):
        if tuple(renderer.GetSize()) != self._size:   # the window was resized: refit
            self._layout()
