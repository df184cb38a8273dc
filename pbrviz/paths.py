"""Where the shipped files are: the OpenCL sources and the data folder.

Both ship inside the wheel (``pbrviz/kernels``, ``pbrviz/data``); in a source
checkout they are the top-level ``kernels/`` and ``data/`` folders. This
module imports nothing of pbrviz, so every layer (the BRDF tables, the
program builder, the built-in scenes) may ask it.

Examples
--------
>>> from pbrviz.paths import data_dir, kernel_dir
>>> (kernel_dir() / "brdf.cl").is_file(), (data_dir() / "ms_albedo.npz").is_file()
(True, True)
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["data_dir", "kernel_dir"]

_HERE = Path(__file__).resolve().parent  # pbrviz/


def _find(name: str, marker: str) -> Path:
    """``pbrviz/<name>`` (a wheel) or ``<repo>/<name>`` (a checkout), whichever holds ``marker``."""
    for cand in (_HERE / name, _HERE.parent / name):
        if (cand / marker).exists():
            return cand
    raise FileNotFoundError(
        f"pbrviz {name} not found next to {_HERE} (looked for {name}/{marker}); "
        f"reinstall pbrviz: the wheel must contain pbrviz/{name}")


def kernel_dir() -> Path:
    """The folder holding the ``.cl`` / ``.h`` files.

    Examples
    --------
    >>> (kernel_dir() / "common.h").is_file()
    True
    """
    return _find("kernels", "common.h")


def data_dir() -> Path:
    """The folder of shipped data (meshes, ``scenes/*.toml``, tables, ``SOURCES.md``).

    Examples
    --------
    >>> (data_dir() / "knot.ply").is_file()
    True
    """
    return _find("data", "scenes")
