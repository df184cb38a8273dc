"""Find, read and scan the OpenCL C sources in ``kernels/`` (no pyopencl here).

The kernels ship inside the wheel as ``pbrviz/kernels``; in a source checkout
they are the top-level ``kernels/`` folder. :func:`kernel_dir` finds either.
:func:`device_functions` parses the non-static device functions and their
signatures: the twin test and the generic test launcher use it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

__all__ = ["kernel_dir", "read_source", "device_functions", "DeviceFunction", "TWIN_MODULES"]

#: The modules holding the NumPy float64 twins of the kernels (DESIGN rule 1),
#: each with an ``__all__`` naming its twins: ``pbrviz.brdf`` for the BRDF
#: terms, ``pbrviz.render.raycast_np`` for ``raycast.cl`` and
#: ``pbrviz.render.shade_np`` for ``shade.cl`` and the light/display helpers,
#: ``pbrviz.lobe_np`` for ``lobe.cl``, ``pbrviz.ibl.envmap_np`` for ``envmap.cl``,
#: ``pbrviz.ibl.ibl_np`` for ``ibl.cl``, ``pbrviz.texture.texture_np`` / ``uv_np`` for ``texture.cl`` / ``uv.cl``.
#: ``tests/test_twins.py`` checks names and signatures in both directions.
TWIN_MODULES = ("pbrviz.brdf", "pbrviz.render.raycast_np", "pbrviz.render.shade_np", "pbrviz.lobe_np",
                "pbrviz.ibl.envmap_np", "pbrviz.ibl.ibl_np", "pbrviz.texture.texture_np", "pbrviz.texture.uv_np")


def kernel_dir() -> Path:
    """The folder holding the ``.cl`` / ``.h`` files.

    Examples
    --------
    >>> (kernel_dir() / "brdf.cl").is_file()
    True
    """
    here = Path(__file__).resolve().parent
    for cand in (here / "kernels", here.parent / "kernels"):
        if (cand / "common.h").is_file():
            return cand
    raise FileNotFoundError(
        f"pbrviz kernels not found next to {here} (looked for kernels/common.h); "
        "reinstall pbrviz: the wheel must contain pbrviz/kernels")


_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$', re.M)


def read_source(name: str) -> str:
    """The text of ``kernels/name`` with its ``#include "..."`` lines inlined.

    Inlining (each file once) makes the program text, and so every cache key,
    cover the whole source, includes and all. The result is kept until a file
    in ``kernels/`` changes (a frame asks for its programs every time).
    """
    kdir = kernel_dir()
    stamp = tuple((p.name, p.stat().st_mtime_ns) for p in sorted(kdir.glob("*.[ch]*")))
    return _read_source(name, str(kdir), stamp)


@lru_cache(maxsize=64)
def _read_source(name: str, kdir_s: str, stamp) -> str:
    seen: set[str] = set()
    kdir = Path(kdir_s)

    def expand(fname: str) -> str:
        if fname in seen:
            return ""
        seen.add(fname)
        path = kdir / fname
        if not path.is_file():
            raise FileNotFoundError(f"kernel source {fname!r} not found in {kdir}")
        text = path.read_text()
        return _INCLUDE.sub(lambda m: expand(m.group(1)), text)

    return expand(name)


@dataclass(frozen=True)
class DeviceFunction:
    """A non-static, non-kernel OpenCL device function found in ``kernels/``."""

    name: str
    return_type: str
    params: tuple[tuple[str, str], ...]  # (type, name)
    file: str

    @property
    def scalar_signature(self) -> bool:
        """True when every parameter and the result is ``float`` or ``float3``."""
        ok = {"float", "float3"}
        return self.return_type in ok and all(t in ok for t, _ in self.params)


_FUNC = re.compile(
    r"^(?P<static>static\s+(?:inline\s+)?)?(?P<ret>[A-Za-z_][\w]*)\s+(?P<name>[A-Za-z_]\w*)\s*"
    r"\((?P<params>[^)]*)\)\s*\{", re.M)


#: common.h's width-generic types, as they are in the per-pixel build the
#: twins are compared with (PBRVIZ_WIDTH=1)
_WIDTH1 = {"REAL": "float", "REAL3": "float3", "RINT": "int"}


def _scalar_type(typ: str) -> str:
    return " ".join(_WIDTH1.get(t, t) for t in typ.split())


@lru_cache(maxsize=1)
def device_functions() -> tuple[DeviceFunction, ...]:
    """Every non-static device function in ``kernels/*.cl`` and ``*.h``.

    ``__kernel`` entry points are launch wrappers, not terms, and are skipped;
    so are ``static`` helpers (DESIGN rule 1 covers non-static functions).
    """
    out = []
    for path in sorted(kernel_dir().glob("*.[ch]*")):
        if path.suffix not in (".cl", ".h"):
            continue
        text = re.sub(r"/\*.*?\*/", "", path.read_text(), flags=re.S)
        text = re.sub(r"//[^\n]*", "", text)
        text = text.replace("PBRVIZ_FN ", "")  # common.h's always-inline marker
        for m in _FUNC.finditer(text):
            if m.group("static") or m.group("ret") in ("__kernel", "kernel", "void", "return"):
                continue
            line_start = text.rfind("\n", 0, m.start()) + 1
            if "__kernel" in text[line_start:m.start()]:
                continue
            params = []
            for p in m.group("params").split(","):
                p = p.strip()
                if not p:
                    continue
                *typ, pname = p.replace("*", " * ").split()
                params.append((_scalar_type(" ".join(typ)), pname))
            out.append(DeviceFunction(m.group("name"), _scalar_type(m.group("ret")), tuple(params),
                                      path.name))
    return tuple(out)
