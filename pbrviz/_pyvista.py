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
    """The ``pyvista`` module."""
    import pyvista as pv

    return pv


def vtk():
    """The ``vtk`` module (all of VTK's classes)."""
    import vtk as vtk_module

    return vtk_module


def vtk_common_core():
    """``vtkmodules.vtkCommonCore`` (VTK's core types and constants such as ``VTK_FLOAT``)."""
    import vtkmodules.vtkCommonCore as core

    return core


def vtk_to_numpy(array):
    """``vtkmodules.util.numpy_support.vtk_to_numpy``: a NumPy view of a VTK data array."""
    from vtkmodules.util.numpy_support import vtk_to_numpy as convert

    return convert(array)


def vtk_version() -> str:
    """``vtkVersion.GetVTKVersion()`` of the VTK in use, e.g. ``'9.3.1'``."""
    return vtk_common_core().vtkVersion.GetVTKVersion()
