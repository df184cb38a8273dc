"""The lobe explorer: panes and controls over the library's scene -> render -> VTK path.

=============  ==================================================================
``state``      settings, their validation (the library's validators), the state,
               and the controller that knows what each change recomputes
``panes``      what each pane shows, computed by the library (lobes, render, VTK)
``lobe_view``  the lobe pane's scene (context, camera, fit), shared by both views
``desktop``    the PyVista window (``pbrviz explore``); ``layout``: its control column
``latency``    the window's latency, a timed roughness sweep (``pbrviz bench``)
``web``        the same as a trame page (``pbrviz explore --web``; :func:`explorer`
               in a notebook)
``browser``    driving that page from headless Chromium (tests, ``pbrviz bench``)
=============  ==================================================================

The views (the desktop window here; a web page can be another) display what
the one controller computes; none of them computes anything itself.
"""

from __future__ import annotations

from .desktop import Explorer, screenshot
from .latency import measure_latency
from .layout import PANEL_PX
from .state import (FAST_PANES, PANES, Controller, ExplorerState, parse_setting, parse_settings,
                    parse_value, settings)
from .web import explorer, serve  # trame is imported only when a page is built

__all__ = ["Explorer", "ExplorerState", "Controller", "settings", "parse_value", "parse_setting",
           "parse_settings", "screenshot", "measure_latency", "explorer", "serve", "PANES",
           "FAST_PANES", "PANEL_PX", "KEYS"]


def __getattr__(name):
    if name == "KEYS":  # every setting and what its value may be (built on first use)
        return {k: s.describe for k, s in settings().items()}
    raise AttributeError(name)
