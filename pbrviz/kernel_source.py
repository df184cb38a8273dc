"""Find, read and scan the OpenCL C sources in ``kernels/`` (no pyopencl here).

The kernels ship inside the wheel as ``pbrviz/kernels``; in a source checkout
they are the top-level ``kernels/`` folder (:func:`pbrviz.paths.kernel_dir`
finds either). :func:`read_source` inlines the includes of a program, the
generated ones made from its ``-D`` defines (:data:`GENERATED_HEADERS`).
:func:`device_functions` parses the non-static device functions and their
signatures: the twin test and the generic test launcher use it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from .paths import kernel_dir
from .brdf import multiscatter as ms
from .brdf.multiscatter import tables_key
from .brdf import layer as lay

__all__ = ["kernel_dir", "read_source", "device_functions", "DeviceFunction", "TWIN_MODULES",
           "GENERATED_HEADERS", "ms_tables_source", "sheen_table_source"]

#: The modules holding the NumPy float64 twins of the kernels (docs/design/twins.md),
#: each with an ``__all__`` naming its twins: ``pbrviz.brdf`` for the BRDF
#: terms, ``pbrviz.render.raycast_np`` for ``raycast.cl`` and
#: ``pbrviz.render.shade_np`` for ``shade.cl`` and the light/display helpers,
#: ``pbrviz.lobe_np`` for ``lobe.cl`` (``pbrviz.lobe_layer_np`` for ``lobe_layer.cl``), ``pbrviz.envmap_np`` for ``envmap.cl``,
#: ``pbrviz.ibl.ibl_np`` for ``ibl.cl`` (``pbrviz.ibl.ibl_layer_np`` for ``ibl_layer.cl``), ``pbrviz.texture.texture_np`` / ``uv_np`` for ``texture.cl`` / ``uv.cl``.
#: ``tests/test_twins.py`` checks names and signatures in both directions.
TWIN_MODULES = ("pbrviz.brdf", "pbrviz.render.raycast_np", "pbrviz.render.shade_np", "pbrviz.lobe_np",
                "pbrviz.lobe_layer_np",
                "pbrviz.envmap_np", "pbrviz.ibl.ibl_np", "pbrviz.ibl.ibl_layer_np", "pbrviz.texture.texture_np", "pbrviz.texture.uv_np")

_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$', re.M)


def read_source(name: str, *, defines: dict | None = None) -> str:
    """The text of ``kernels/name`` with its ``#include "..."`` lines inlined.

    Inlining (each file once) makes the program text, and so every cache key,
    cover the whole source, includes and all. A generated header
    (:data:`GENERATED_HEADERS`) becomes the text its define in ``defines``
    selects: pass the ``-D`` defines the program will be built with. The result
    is kept until a file in ``kernels/`` or the albedo tables change (a frame
    asks for its programs every time).

    Examples
    --------
    >>> import pbrviz
    >>> plain = read_source("eval.cl", defines=pbrviz.model("exact").cl_defines())
    >>> "MS_1ME[" in plain
    False
    >>> kc = pbrviz.model("exact").replace(multiscatter="kulla-conty")
    >>> read_source("eval.cl", defines=kc.cl_defines()).count("constant float MS_1ME[")
    1
    """
    kdir = kernel_dir()
    stamp = tuple((p.name, p.stat().st_mtime_ns) for p in sorted(kdir.glob("*.[ch]*")))
    picks = tuple((h, (defines or {}).get(key)) for h, (key, _) in GENERATED_HEADERS.items())
    return _read_source(name, str(kdir), stamp, picks, _tables_stamp())


@lru_cache(maxsize=64)
def _read_source(name: str, kdir_s: str, stamp, picks, tables_stamp) -> str:
    seen: set[str] = set()
    kdir = Path(kdir_s)
    picked = dict(picks)

    def expand(fname: str) -> str:
        if fname in seen:
            return ""
        seen.add(fname)
        if fname in GENERATED_HEADERS:
            return _generated(fname, picked[fname])
        path = kdir / fname
        if not path.is_file():
            raise FileNotFoundError(f"kernel source {fname!r} not found in {kdir}")
        text = path.read_text()
        return _INCLUDE.sub(lambda m: expand(m.group(1)), text)

    return expand(name)


def _generated(fname: str, value) -> str:
    """A generated header's text for its define's ``value`` (None: not defined)."""
    key, make = GENERATED_HEADERS[fname]
    if value is None or str(value) == "0":
        # read without the define (or with none selected): a build that does select
        # one stops here, not at an undeclared table further on
        return (f"#if defined({key}) && ({key} != 0)\n"
                f'#error "{fname} is generated from the -D defines: read the program with '
                f'pbrviz.kernel_source.read_source(name, defines=...)"\n#endif\n')
    return make(str(value))


def _tables_stamp():
    """The albedo tables' file and when it was written (a read source keeps their text)."""
    return tables_key()


def cl_float_literal(v) -> str:
    """An OpenCL float literal of ``v`` to 8 significant digits (the albedo
    tables' quadrature is good to ~1e-8).

    8 digits do not round-trip every float32: 690 of the 40960 table entries
    compile one ulp away from float32(x), far inside that error. The kernels'
    results are pinned to these literals (tests/test_multiscatter.py).

    >>> cl_float_literal(0.5), cl_float_literal(1), cl_float_literal(1.0 / 3.0)
    ('0.5f', '1.0f', '0.33333333f')
    """
    t = f"{float(v):.8g}"
    return (t if ("." in t or "e" in t) else t + ".0") + "f"


def ms_tables_source(code: str) -> str:
    """``ms_tables.h`` for ``-D MODEL_MS_TABLE=code``: that variant's albedo tables
    from ``data/ms_albedo.npz`` as float32 constants.

    ``MS_1ME`` = max(1 - E, 0) (what the compensations use: accurate near E = 1)
    and ``MS_B``, row-major (mu, r), each value rounded to float32 and written
    with :func:`cl_float_literal`. Codes are
    :data:`pbrviz.brdf.multiscatter.TABLE_CODES`; another one is a ValueError.

    Examples
    --------
    >>> from pbrviz.brdf.multiscatter import TABLE_CODES
    >>> text = ms_tables_source(str(TABLE_CODES["vtk"]))
    >>> text.count("constant float MS_"), "#define MS_N_MU 64" in text
    (2, True)
    """
    return _ms_tables_source(str(code), _tables_stamp())


@lru_cache(maxsize=8)
def _ms_tables_source(code: str, tables_stamp) -> str:
    names = {str(c): n for n, c in ms.TABLE_CODES.items()}
    if code not in names:
        have = ", ".join(f"{c} ({n})" for c, n in names.items())
        raise ValueError(f"MODEL_MS_TABLE={code} names no albedo table; the codes are: {have}")
    t = ms.albedo_table(names[code])
    L = [f"/* ms_tables.h for MODEL_MS_TABLE={code} ({names[code]}): generated by "
         "pbrviz.kernel_source.ms_tables_source",
         f" * from data/ms_albedo.npz; {ms.N_MU} mu nodes uniform in sqrt(mu), {ms.N_R} roughness "
         "nodes uniform in sqrt(r). */",
         "#ifndef PBRVIZ_MS_TABLES_H", "#define PBRVIZ_MS_TABLES_H",
         f"#define MS_N_MU {ms.N_MU}", f"#define MS_N_R {ms.N_R}"]
    for tab, a in (("1ME", ms.clamped_one_minus(t.E)), ("B", t.B)):
        vals = np.asarray(a, dtype=np.float64).astype(np.float32).ravel()
        L.append(f"constant float MS_{tab}[{vals.size}] = {{")
        for i in range(0, vals.size, 8):
            L.append("    " + ", ".join(cl_float_literal(v) for v in vals[i:i + 8]) + ",")
        L.append("};")
    L += ["#endif", ""]
    return "\n".join(L)


def sheen_table_source(code: str) -> str:
    """``sheen_table.h`` for ``-D MODEL_SHEEN_TABLE=code``: that sheen albedo table
    (:func:`pbrviz.brdf.layer.sheen_albedo`) as the float32 constant ``SHEEN_E``, on
    the energy tables' grid (so ``ms_bilinear`` reads it).

    Examples
    --------
    >>> text = sheen_table_source("2")
    >>> text.count("constant float SHEEN_E[4096]")
    1
    """
    names = {str(c): n for n, c in lay.SHEEN_TABLE_CODES.items()}
    if str(code) not in names:
        have = ", ".join(f"{c} ({n})" for c, n in names.items())
        raise ValueError(f"MODEL_SHEEN_TABLE={code} names no sheen table; the codes are: {have}")
    vals = lay.sheen_albedo(names[str(code)]).astype(np.float32).ravel()
    out = [f"/* sheen_table.h for MODEL_SHEEN_TABLE={code} ({names[str(code)]}): generated by "
           "pbrviz.kernel_source.sheen_table_source from data/sheen_albedo.npz */",
           "#ifndef PBRVIZ_SHEEN_TABLE_H", "#define PBRVIZ_SHEEN_TABLE_H",
           f"#if (MS_N_MU != {ms.N_MU}) || (MS_N_R != {ms.N_R})",
           '#error "the sheen table is on the energy tables grid"', "#endif",
           f"constant float SHEEN_E[{vals.size}] = {{"]
    for i in range(0, vals.size, 8):
        out.append("    " + ", ".join(cl_float_literal(v) for v in vals[i:i + 8]) + ",")
    out += ["};", "#endif", ""]
    return "\n".join(out)


#: Included names that are not files in ``kernels/``: name -> (the ``-D`` define
#: that selects the text, the function of its value that makes it). A program
#: gets only what its defines select; one without the define gets none.
GENERATED_HEADERS = {"ms_tables.h": ("MODEL_MS_TABLE", ms_tables_source),
                     "sheen_table.h": ("MODEL_SHEEN_TABLE", sheen_table_source)}


@dataclass(frozen=True)
class DeviceFunction:
    """A non-static, non-kernel OpenCL device function found in ``kernels/``.

    Examples
    --------
    >>> f = {f.name: f for f in device_functions()}["D_ggx"]
    >>> f.file, f.return_type, [name for _, name in f.params]
    ('ndf.cl', 'float', ['cos_h', 'sin2_h', 'alpha'])
    >>> f.scalar_signature                          # float/float3 only: pbrviz.cl.call_function runs it
    True
    """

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
    so are ``static`` helpers (the twin rule, docs/design/twins.md, covers non-static functions).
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
