"""pbrviz: see, check and measure physically based shading.

Conventions (the same everywhere in pbrviz):

* BRDFs live in a z-up shading frame; ``wi`` points toward the light, ``wo``
  toward the viewer, both away from the surface.
* ``f_r`` is returned without the cosine factor.
* ``roughness`` is perceptual, in [0, 1]; ``alpha = roughness**2``
  (:func:`pbrviz.roughness_to_alpha`).
* Colours are linear RGB; display encoding (sRGB curve or pure gamma 2.2) is
  chosen explicitly when an image is made.
* A point light of intensity I gives irradiance I cos(theta) / d^2.

Importing pbrviz is cheap: no OpenCL context, VTK window or kernel build
happens until something asks for it.

Structure (layers; each imports only those before it, ``tests/test_layering.py``):
:mod:`pbrviz.constants` (every guard), :mod:`pbrviz.brdf` (NumPy float64 twins
of the kernel functions) and :mod:`pbrviz.models` (presets, materials);
:mod:`pbrviz.envmap` (the Environment value and its maps); :mod:`pbrviz.scene`
(dataclasses, file format, loading); :mod:`pbrviz.tiles` (host-side tile lists);
:mod:`pbrviz.cl` (the OpenCL runtime, the only user of pyopencl);
:mod:`pbrviz.evaluate`; :mod:`pbrviz.ibl` (precomputation, the split sum, the
Monte Carlo reference and VTK's IBL reproduced, as passes over a G-buffer);
:mod:`pbrviz.render` (every frame's recipe: visibility, shading, the environment
pass, display; ``render.vtk_backend`` renders with VTK); :mod:`pbrviz.lobes` and
:mod:`pbrviz.plots` (PyVista / matplotlib); and the tools built on all of it:
:mod:`pbrviz.stress`, :mod:`pbrviz.bench`, :mod:`pbrviz.crosscheck`,
:mod:`pbrviz.ibl_report`, :mod:`pbrviz.figures`. The command line and the
explorer are ``pbrviz_apps``.

Examples
--------
>>> import numpy as np, pbrviz
>>> mat = pbrviz.Material(base_color=(0.9, 0.6, 0.2), metallic=1.0, roughness=0.3)
>>> wi = np.array([[0.0, 0.6, 0.8]]); wo = np.array([[0.0, -0.6, 0.8]])
>>> f = pbrviz.eval_brdf("learnopengl", mat, wi, wo)          # (1, 3) float64
>>> f.shape
(1, 3)
"""

from .evaluate import (BACKENDS, DirectionalAlbedo, Terms, directional_albedo, eval_brdf,
                       eval_terms)
from .models import MODELS, BRDFModel, Material, model, roughness_to_alpha
# the function pbrviz.render shadows the subpackage's name on purpose: import
# the rendering modules as `from pbrviz.render.shading import shade`
from .render.api import RenderResult, render

__version__ = "0.1.0"


def __getattr__(name):
    # load_scene pulls in the scene package (trimesh, colour-science) on first use only
    if name == "load_scene":
        from .scene import load_scene

        return load_scene
    if name in ("lobe", "lobe_values", "incident_direction", "plot_lobe"):
        import importlib

        # the lobe layer imports pyvista; pbrviz.lobes (the module) also holds lobes() for overlays
        return getattr(importlib.import_module("pbrviz.lobes"), name)
    raise AttributeError(f"module 'pbrviz' has no attribute {name!r}")

__all__ = ["Material", "BRDFModel", "model", "MODELS", "roughness_to_alpha", "eval_brdf",
           "eval_terms", "directional_albedo", "Terms", "DirectionalAlbedo", "BACKENDS",
           "render", "load_scene", "RenderResult", "lobe", "lobe_values",
           "incident_direction", "plot_lobe", "__version__"]
