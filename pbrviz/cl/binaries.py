"""What the device compiler made of the kernels: call instructions left in the binaries.

PoCL's CPU devices keep each compiled work-group function as a shared object
in their kernel cache (``$POCL_CACHE_DIR/<..>/<kernel>/<local size>/<kernel>.so``).
:func:`binary_call_counts` builds the frame kernels in a fresh process with a
fresh, private cache directory, with or without ``kernels/inline.h``, and
counts the ``call`` instructions ``objdump -d`` finds in each kernel's binary
(every call there is an out-of-line built-in: the pbrviz helpers are all
always-inline). Devices that keep no such files (GPU drivers) give ``None``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["binary_call_counts", "count_calls"]

_CODE = """
import pbrviz
from pbrviz.render.api import render
render("spheres", size=(64, 48), path="gbuffer")
render("knot", size=(64, 48), path="gbuffer")
try:
    render("spheres", size=(64, 48), path="fused")
except ValueError:
    pass
"""


def count_calls(so_path) -> tuple[int, dict[str, int]]:
    """Call instructions in a shared object: (total, {callee: count}), by ``objdump -d``.

    Examples
    --------
    >>> import math, shutil
    >>> so = math.__file__   # any shared object: here CPython's math extension
    >>> n, callees = count_calls(so) if shutil.which("objdump") else (0, {})
    >>> n == sum(callees.values())   # every call counted once, under its callee
    True

    A kernel binary from PoCL's cache reads like
    ``(28, {'_Z8_cl_exp2Dv16_f': 9, '_Z8_cl_log2Dv16_f': 9, ...})``.
    """
    out = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(so_path)], capture_output=True, text=True,
                         check=True).stdout
    callees: dict[str, int] = {}
    n = 0
    for line in out.splitlines():
        parts = line.split("\t")
        if len(parts) >= 2 and parts[1].startswith("call"):
            n += 1
            tgt = line.rsplit("<", 1)[-1].rstrip(">") if "<" in line else "?"
            callees[tgt] = callees.get(tgt, 0) + 1
    return n, callees


def binary_call_counts(*, inline: bool, timeout: float = 600.0) -> dict | None:
    """Per kernel name, the calls in its compiled binary (largest over local sizes).

    Renders ``spheres`` and ``knot`` at 64x48 (G-buffer path: raycast,
    shade_wide; then the fused frame kernel) in a
    subprocess whose PoCL kernel cache is a new temporary folder.

    Returns
    -------
    dict or None
        ``{kernel: {"calls": n, "callees": {name: count}}}``; None when the
        device leaves no binaries to read or ``objdump`` is missing.

    Examples
    --------
    Skipped: two renders in a fresh process and kernel cache take ~12 s.

    >>> sorted(binary_call_counts(inline=True))        # doctest: +SKIP
    ['encode_u8_kernel', 'encode_u8_thresholds_kernel', 'frame_kernel', 'shade_wide_kernel']
    """
    if shutil.which("objdump") is None:
        return None
    with tempfile.TemporaryDirectory(prefix="pbrviz-calls-") as tmp:
        env = dict(os.environ, POCL_CACHE_DIR=str(Path(tmp) / "pocl"), PBRVIZ_CACHE_DIR=str(Path(tmp) / "pbrviz"),
                   PBRVIZ_INLINE_BUILTINS="1" if inline else "0")
        subprocess.run([sys.executable, "-c", _CODE], env=env, check=True, capture_output=True, timeout=timeout)
        found: dict = {}
        for so in Path(tmp, "pocl").rglob("*.so"):
            kernel = so.parent.parent.name
            n, callees = count_calls(so)
            if kernel not in found or n > found[kernel]["calls"]:
                found[kernel] = {"calls": n, "callees": dict(sorted(callees.items(), key=lambda kv: -kv[1]))}
        return found or None
