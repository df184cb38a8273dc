"""Image-based lighting: environments, the Monte Carlo reference and the split sum.

:mod:`pbrviz.envmap` holds the environment convention (equirectangular,
y-up, row 0 at the top) and the maps; :mod:`pbrviz.envmap_np` and
``kernels/envmap.cl`` hold the mapping, once per language.

Examples
--------
>>> from pbrviz.ibl import Environment, environment_map
>>> environment_map(Environment(map="studio", resolution=16)).shape
(16, 32, 3)
"""

from ..envmap import (BUILTIN_MAPS, Environment, env_frame, environment_map, luminance, read_map,
                      texel_directions, texel_solid_angles)

__all__ = ["Environment", "BUILTIN_MAPS", "environment_map", "env_frame", "read_map",
           "texel_directions", "texel_solid_angles", "luminance"]
