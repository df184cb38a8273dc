"""Image-based lighting: environments, the Monte Carlo reference and the split sum.

:mod:`pbrviz.envmap` holds the environment convention (equirectangular,
y-up, row 0 at the top) and the maps; :mod:`pbrviz.envmap_np` and
``kernels/envmap.cl`` hold the mapping, once per language. This package holds
the passes over them: the precomputation (:mod:`~.precompute`, :mod:`~.table`),
the environment's light on a G-buffer (:mod:`~.passes`, lit as a
:class:`~.lighting.Lighting` says) and VTK's IBL reproduced (:mod:`~.vtk_model`).
It sits below :mod:`pbrviz.render`, which composes the frames.

Examples
--------
>>> from pbrviz.ibl import Environment, environment_map
>>> environment_map(Environment(map="studio", resolution=16)).shape
(16, 32, 3)
"""

from ..envmap import (BUILTIN_MAPS, Environment, env_frame, environment_map, luminance, read_map,
                      texel_directions, texel_solid_angles)
from .lighting import IBL_MODES, IRRADIANCE_MODES, Lighting

__all__ = ["Environment", "BUILTIN_MAPS", "environment_map", "env_frame", "read_map",
           "texel_directions", "texel_solid_angles", "luminance", "Lighting", "IBL_MODES",
           "IRRADIANCE_MODES"]
