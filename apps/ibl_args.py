"""The command-line options for environments and image-based lighting (render, compare).

``--environment NAME|FILE`` lights any scene (TOML, glTF, built-in) with a
built-in map (uniform, studio, sky) or an equirectangular .hdr / .exr file,
replacing the scene's own ``[environment]``; ``--ibl`` picks how it lights
(``pbrviz.ibl.IBL_MODES``). The lighting options become one :class:`pbrviz.ibl.Lighting`
(:func:`ibl_kwargs`), the value the library checks and draws.
"""

from __future__ import annotations

from pbrviz.constants import REFERENCE_BATCHES, REFERENCE_SAMPLES

__all__ = ["add_ibl_args", "scene_with_environment", "ibl_kwargs"]


def add_ibl_args(p):
    from pbrviz.envmap import BUILTIN_MAPS
    from pbrviz.ibl import IBL_MODES, IRRADIANCE_MODES

    g = p.add_argument_group("image-based lighting")
    g.add_argument("--environment", default=None, metavar="NAME|FILE",
                   help=f"light the scene with an environment: {', '.join(BUILTIN_MAPS)} or an "
                        "equirectangular .hdr / .exr file (replaces the scene's [environment])")
    g.add_argument("--env-intensity", type=float, default=None, metavar="X",
                   help="multiply the environment's radiance (default: the scene's, or 1)")
    g.add_argument("--env-rotation", type=float, default=None, metavar="DEG",
                   help="rotate the environment about its up axis, degrees")
    g.add_argument("--ibl", default=None, choices=IBL_MODES,
                   help="how the environment lights the scene: split-sum (default), split-sum-ms "
                        "(with multiple-scattering compensation), reference (Monte Carlo ground "
                        "truth, slow), vtk (VTK's own IBL reproduced in float64) or off")
    g.add_argument("--ibl-samples", type=int, default=REFERENCE_SAMPLES, metavar="N",
                   help=f"reference: MIS sample pairs per pixel and batch ({REFERENCE_BATCHES} batches; "
                        f"default {REFERENCE_SAMPLES})")
    g.add_argument("--irradiance", default="map", choices=IRRADIANCE_MODES,
                   help="split sum's diffuse: map (convolution, default) or sh (9 spherical harmonics, as VTK)")


def scene_with_environment(scene, args):
    """The scene (loaded) with the command line's environment options applied."""
    import dataclasses

    import pbrviz
    from pbrviz.envmap import Environment, read_map

    sc = pbrviz.load_scene(scene)
    env = sc.environment
    if args.environment is not None:
        env = Environment(map=args.environment)
        if env.is_file:
            read_map(env.map)  # a bad file: one clear error before any work
    if env is not None and (args.env_intensity is not None or args.env_rotation is not None):
        env = env.replace(**{k: v for k, v in (("intensity", args.env_intensity),
                                               ("rotation", args.env_rotation)) if v is not None})
    if env is None and args.ibl not in (None, "off"):
        raise ValueError(f"--ibl {args.ibl}: the scene has no environment; add --environment "
                         "NAME|FILE (or an [environment] table)")
    if args.ibl_samples < 1:
        raise ValueError(f"--ibl-samples must be at least 1, got {args.ibl_samples}")
    return dataclasses.replace(sc, environment=env)


def ibl_kwargs(args) -> dict:
    """``{"lighting": Lighting(...)}`` of the command line, for :func:`pbrviz.render`."""
    from pbrviz.ibl import Lighting

    return {"lighting": Lighting(mode=args.ibl, samples=args.ibl_samples, irradiance=args.irradiance)}
