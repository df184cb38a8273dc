"""VTK's own messages on the command line: errors only.

VTK prints warnings through its logger (``vtkLogger``) and output window
(``vtkOutputWindow``) on stderr, e.g. ``vtkXOpenGLRenderWindow ... WARN| bad X
server connection`` every time an offscreen window is made without an X
display (it then falls back to EGL/OSMesa and works). Such lines mean nothing
to a user of ``pbrviz demo`` / ``figures`` / ``explore --screenshot`` and break
the progress bar's line, so the CLI keeps VTK's errors and drops its
warnings; set ``PBRVIZ_VTK_LOG=1`` to see everything VTK says.
"""

from __future__ import annotations

import os

__all__ = ["quiet_vtk_warnings"]


def quiet_vtk_warnings() -> bool:
    """Let only VTK's errors reach stderr (no-op with ``PBRVIZ_VTK_LOG=1``); True if applied.

    Examples
    --------
    >>> quiet_vtk_warnings() in (True, False)
    True
    """
    if os.environ.get("PBRVIZ_VTK_LOG") == "1":
        return False
    try:
        from vtkmodules.vtkCommonCore import vtkLogger, vtkObject
    except ImportError:  # pragma: no cover - no VTK: nothing to quiet
        return False
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_ERROR)
    vtkObject.GlobalWarningDisplayOff()  # vtkWarningMacro; vtkErrorMacro still reports
    return True
