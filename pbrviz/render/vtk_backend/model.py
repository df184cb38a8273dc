"""The VTK side's model: :func:`vtk_bytes_model`, :func:`is_vtk_model`, :class:`VTKUnsupported`, :func:`vtk_version`.
"""

from __future__ import annotations

from ...models import BRDFModel, model as get_model
from ..._pyvista import vtk_version as _vtk_version


class VTKUnsupported(ValueError):
    """The scene uses a feature VTK's PBR mode cannot express (named in the message)."""


def vtk_version() -> str:
    """``vtk.vtkVersion.GetVTKVersion()`` of the VTK in use."""
    return _vtk_version()


def vtk_bytes_model() -> BRDFModel:
    """The ``vtk`` model with VTK's own float32 operation order for D: ``vtk-bytes``.

    ``model("vtk")`` uses the cancellation-free GGX D; VTK evaluates the
    textbook form ``(NdH a2 - NdH) NdH + 1``, which in float32 loses digits
    near the highlight peak of smooth surfaces. ``D="ggx-vtk"`` (kernels/ndf.cl
    ``D_ggx_vtk``) reproduces VTK's roundings there, which is what a
    byte-for-byte comparison needs (measured: one pixel 79 levels off with the
    cancellation-free D on the 7x7 spheres grid at 400x300, none with this).
    """
    return get_model("vtk").replace(D="ggx-vtk", name="vtk-bytes",
                                    description="VTK's PBR mode with VTK's own float32 operation "
                                                "order for D (textbook GGX, max(pi d², 1e-8)).")


_PHYSICS = ("kind", "D", "G", "F", "diffuse", "horizon", "denominator", "alpha_g", "f90",
            "min_roughness")


def is_vtk_model(m) -> bool:
    """True for the ``vtk`` preset and its byte-exact variant ``vtk-bytes`` (any name)."""
    m = get_model(m)
    ref = get_model("vtk")
    return all(getattr(m, k) == getattr(ref, k) for k in _PHYSICS if k != "D") and \
        m.D in ("ggx", "ggx-vtk", "ggx-textbook")  # equal in exact arithmetic
