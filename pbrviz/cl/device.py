"""Choosing the OpenCL device: ``PYOPENCL_CTX`` if set, else PoCL's CPU device.

Never prompts (``interactive=False``), never runs at import time.
"""

from __future__ import annotations

import os
import threading

_lock = threading.Lock()
_state: dict = {}


class NoDeviceError(RuntimeError):
    """No usable OpenCL device: says what was looked for and how to fix it."""


def _cl():
    try:
        import pyopencl as cl
    except ImportError as e:  # pragma: no cover - dependency missing
        raise NoDeviceError(f"pyopencl is not importable ({e}); pip install pyopencl "
                            "pocl-binary-distribution") from e
    return cl


def _choose(cl):
    if os.environ.get("PYOPENCL_CTX"):
        ctx = cl.create_some_context(interactive=False)
        return ctx, f"PYOPENCL_CTX={os.environ['PYOPENCL_CTX']}"
    platforms = cl.get_platforms()
    for p in platforms:  # PoCL's CPU device first: the default this project is built on
        if "portable computing language" in p.name.lower() or "pocl" in p.name.lower():
            devs = p.get_devices(device_type=cl.device_type.CPU) or p.get_devices()
            if devs:
                return cl.Context([devs[0]]), "PoCL CPU device (default)"
    for p in platforms:
        devs = p.get_devices()
        if devs:
            return cl.Context([devs[0]]), "first device found (no PoCL platform)"
    raise NoDeviceError("no OpenCL device found; install pocl-binary-distribution for a CPU "
                        "device, or set PYOPENCL_CTX to choose one")


def get_context():
    """The process-wide OpenCL context (made on first call).

    Examples
    --------
    >>> ctx = get_context()            # doctest: +SKIP
    >>> ctx.devices[0].name            # doctest: +SKIP
    'cpu-...'
    """
    with _lock:
        if "ctx" not in _state:
            cl = _cl()
            try:
                ctx, why = _choose(cl)
            except cl.Error as e:
                raise NoDeviceError(f"could not create an OpenCL context: {e}") from e
            _state.update(ctx=ctx, why=why, queue=cl.CommandQueue(ctx))
        return _state["ctx"]


def get_queue():
    """The command queue on :func:`get_context`'s device."""
    get_context()
    return _state["queue"]


def list_devices() -> list[dict]:
    """Every platform and device with its main properties (no context is made)."""
    cl = _cl()
    out = []
    for pi, p in enumerate(cl.get_platforms()):
        for di, d in enumerate(p.get_devices()):
            out.append(dict(platform_index=pi, device_index=di, platform=p.name,
                            platform_version=p.version, device=d.name,
                            type=cl.device_type.to_string(d.type),
                            compute_units=d.max_compute_units,
                            global_mem_mib=d.global_mem_size // 2**20,
                            opencl_c=d.opencl_c_version))
    return out


def device_report() -> str:
    """A human-readable listing for ``pbrviz devices``, marking the device in use."""
    devs = list_devices()
    ctx = get_context()
    used = ctx.devices[0]
    lines = []
    for d in devs:
        mark = "*" if (d["device"] == used.name and d["platform"] == used.platform.name) else " "
        lines.append(f"{mark} [{d['platform_index']}:{d['device_index']}] {d['platform']} "
                     f"({d['platform_version']}) / {d['device']} - {d['type']}, "
                     f"{d['compute_units']} compute units, {d['global_mem_mib']} MiB, {d['opencl_c']}")
    lines.append(f"* in use: {used.name} — chosen by {_state['why']}; set PYOPENCL_CTX='P:D' "
                 "to pick platform P, device D")
    return "\n".join(lines)
