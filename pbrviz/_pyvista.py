"""PyVista and VTK, imported on first use: the one module of pbrviz that imports them.

The rendering / plotting layer (:mod:`pbrviz.render.vtk_backend`,
:mod:`pbrviz.lobes`, :mod:`pbrviz.lobe_plot`, :mod:`pbrviz.figures`) gets them from here
(``pv = pyvista()``) inside the functions that draw, so importing pbrviz stays
cheap and the heavy imports sit in one place; ``tests/test_layering.py`` checks
both who imports PyVista / VTK and who imports this module.
"""

from __future__ import annotations

__all__ = ["pyvista", "vtk", "vtk_common_core", "vtk_to_numpy", "vtk_version"]


def pyvista():
    """The ``pyvista`` module.

    Examples
    --------
    >>> pv = pyvista()
    >>> pv.__name__, pv.Sphere(theta_resolution=8, phi_resolution=8).n_points   # 8 x 6 + 2 poles
    ('pyvista', 50)
    """
    import pyvista as pv

    return pv


def vtk():
    """The ``vtk`` module (all of VTK's classes).

    Examples
    --------
    >>> points = vtk().vtkPoints()
    >>> points.InsertNextPoint(1.0, 2.0, 3.0), points.GetNumberOfPoints()   # index 0; one point
    (0, 1)
    """
    import vtk as vtk_module

    return vtk_module


def vtk_common_core():
    """``vtkmodules.vtkCommonCore`` (VTK's core types and constants such as ``VTK_FLOAT``).

    Examples
    --------
    >>> core = vtk_common_core()
    >>> core.VTK_FLOAT, core.VTK_DOUBLE        # VTK's type codes (vtkType.h)
    (10, 11)
    """
    import vtkmodules.vtkCommonCore as core

    return core


def vtk_to_numpy(array):
    """``vtkmodules.util.numpy_support.vtk_to_numpy``: a NumPy view of a VTK data array.

    Examples
    --------
    >>> a = vtk_common_core().vtkDoubleArray()
    >>> for x in (0.5, 1.5):
    ...     _ = a.InsertNextValue(x)
    >>> vtk_to_numpy(a).tolist()
    [0.5, 1.5]
    """
    from vtkmodules.util.numpy_support import vtk_to_numpy as convert

    return convert(array)


def vtk_version() -> str:
    """``vtkVersion.GetVTKVersion()`` of the VTK in use, e.g. ``'9.3.1'``.

    Examples
    --------
    >>> major, minor = (int(x) for x in vtk_version().split(".")[:2])
    >>> (major, minor) >= (9, 3)                # pyproject.toml asks for vtk >= 9.3
    True
    """
    return vtk_common_core().vtkVersion.GetVTKVersion()
