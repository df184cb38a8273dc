"""Choosing the OpenCL device: ``PYOPENCL_CTX`` if set, else PoCL's CPU device.

Never prompts (``interactive=False``), never runs at import time. Every way
of not finding a device (pyopencl missing, no ICD/platform at all, a
``PYOPENCL_CTX`` that matches nothing, a context that cannot be made) raises
one :class:`NoDeviceError` whose message says what was looked for, what
exists and what to do; :func:`device_report` never raises.
"""

from __future__ import annotations

import os
import threading

_lock = threading.Lock()
_state: dict = {}

__all__ = ["NoDeviceError", "get_context", "get_queue", "list_devices", "device_report",
           "device_problem"]


class NoDeviceError(RuntimeError):
    """No usable OpenCL device: says what was looked for and how to fix it.

    Examples
    --------
    >>> issubclass(NoDeviceError, RuntimeError)   # what get_context raises when no device is usable
    True
    >>> device_problem() is None                  # None: a device is usable here
    True
    """


def _cl():
    try:
        import pyopencl as cl
    except ImportError as e:  # pragma: no cover - dependency missing
        raise NoDeviceError(f"pyopencl is not importable ({e}); pip install pyopencl "
                            "pocl-binary-distribution") from e
    return cl


def _platforms(cl):
    """The platforms, or [] when the ICD loader finds none (PLATFORM_NOT_FOUND_KHR)."""
    try:
        return cl.get_platforms()
    except cl.Error:
        return []


def _devices(cl, p, **kw):
    try:
        return p.get_devices(**kw)
    except cl.Error:  # a platform with no device of that type
        return []


def _where_icd() -> str:
    v = os.environ.get("OCL_ICD_VENDORS")
    return f" (OCL_ICD_VENDORS={v!r})" if v else ""


def _known(cl) -> str:
    rows = [f"{pi}:{di} {p.name} / {d.name}" for pi, p in enumerate(_platforms(cl))
            for di, d in enumerate(_devices(cl, p))]
    return "; ".join(rows) if rows else "none"


def _from_env(cl, value: str):
    """The device PYOPENCL_CTX names: 'P', 'P:D' (indices) or a platform name substring."""
    platforms = _platforms(cl)
    if not platforms:
        raise NoDeviceError(f"PYOPENCL_CTX={value!r}, but no OpenCL platform is installed"
                            f"{_where_icd()}")
    parts = value.split(":")
    try:
        if len(parts) > 2 or not parts[0]:
            raise ValueError
        if parts[0].isdigit():
            p = platforms[int(parts[0])]
        else:
            p = next(p for p in platforms if parts[0].lower() in p.name.lower())
        devs = _devices(cl, p)
        d = devs[int(parts[1]) if len(parts) == 2 and parts[1] else 0]
    except (ValueError, IndexError, StopIteration):
        raise NoDeviceError(f"PYOPENCL_CTX={value!r} matches no OpenCL device; the devices are: "
                            f"{_known(cl)} (set PYOPENCL_CTX='P:D' to one of them, or unset it)"
                            ) from None
    return cl.Context([d]), f"PYOPENCL_CTX={value}"


def _choose(cl):
    if os.environ.get("PYOPENCL_CTX"):
        return _from_env(cl, os.environ["PYOPENCL_CTX"])
    platforms = _platforms(cl)
    for p in platforms:  # PoCL's CPU device first: the default this project is built on
        if "portable computing language" in p.name.lower() or "pocl" in p.name.lower():
            devs = _devices(cl, p, device_type=cl.device_type.CPU) or _devices(cl, p)
            if devs:
                return cl.Context([devs[0]]), "PoCL CPU device (default)"
    for p in platforms:
        devs = _devices(cl, p)
        if devs:
            return cl.Context([devs[0]]), "first device found (no PoCL platform)"
    raise NoDeviceError(f"no OpenCL device found{_where_icd()}; install "
                        "pocl-binary-distribution for a CPU device, or set PYOPENCL_CTX to "
                        "choose one")


def get_context():
    """The process-wide OpenCL context (made on first call).

    Raises
    ------
    NoDeviceError
        One line: what was looked for, what exists, what to do.

    Examples
    --------
    >>> ctx = get_context()
    >>> len(ctx.devices)               # one device: PoCL's CPU device unless PYOPENCL_CTX says
    1
    >>> get_context() is ctx           # made once per process
    True
    """
    with _lock:
        if "ctx" not in _state:
            cl = _cl()
            try:
                ctx, why = _choose(cl)
                queue = cl.CommandQueue(ctx)
            except cl.Error as e:
                raise NoDeviceError(f"could not create an OpenCL context: {e}") from None
            _state.update(ctx=ctx, why=why, queue=queue)
        return _state["ctx"]


def get_queue():
    """The command queue on :func:`get_context`'s device.

    Examples
    --------
    >>> q = get_queue()
    >>> q.context == get_context() and q.device == get_context().devices[0]   # one queue, that device
    True
    >>> get_queue() is q                          # made once per process
    True
    """
    get_context()
    return _state["queue"]


def list_devices() -> list[dict]:
    """Every platform and device with its main properties (no context is made); [] when
    no platform is installed.

    Examples
    --------
    >>> devs = list_devices()
    >>> {"platform", "device", "type", "compute_units", "opencl_c"} <= set(devs[0])
    True
    >>> any(d["device"] == get_context().devices[0].name for d in devs)   # the one in use is listed
    True
    """
    cl = _cl()
    out = []
    for pi, p in enumerate(_platforms(cl)):
        for di, d in enumerate(_devices(cl, p)):
            out.append(dict(platform_index=pi, device_index=di, platform=p.name,
                            platform_version=p.version, device=d.name,
                            type=cl.device_type.to_string(d.type),
                            compute_units=d.max_compute_units,
                            global_mem_mib=d.global_mem_size // 2**20,
                            opencl_c=d.opencl_c_version))
    return out


def device_problem() -> str | None:
    """Why no device can be used (the :class:`NoDeviceError` message), or None when one can.

    Examples
    --------
    >>> device_problem() is None                  # a device is usable (else: why not, in one line)
    True
    """
    try:
        get_context()
    except NoDeviceError as e:
        return str(e)
    return None


def device_report(*, say_problem: bool = True) -> str:
    """A human-readable listing for ``pbrviz devices``, marking the device in use.

    Never raises: when no device can be used, the last line says why
    (see :func:`device_problem`), unless ``say_problem=False`` (the caller
    reports it itself, as the CLI does on stderr: said once, not twice).

    Examples
    --------
    >>> report = device_report()
    >>> "* [" in report                          # '* [P:D]': the platform:device in use
    True
    >>> "in use: " + get_context().devices[0].name in report
    True
    """
    try:
        devs = list_devices()
    except NoDeviceError as e:
        return f"no OpenCL: {e}" if say_problem else ""
    problem = device_problem()
    used = None if problem else _state["ctx"].devices[0]
    lines = []
    if not devs and say_problem:
        lines.append(f"no OpenCL platform found{_where_icd()}")
    for d in devs:
        mark = "*" if (used is not None and d["device"] == used.name
                       and d["platform"] == used.platform.name) else " "
        lines.append(f"{mark} [{d['platform_index']}:{d['device_index']}] {d['platform']} "
                     f"({d['platform_version']}) / {d['device']} - {d['type']}, "
                     f"{d['compute_units']} compute units, {d['global_mem_mib']} MiB, {d['opencl_c']}")
    if used is not None:
        lines.append(f"* in use: {used.name} — chosen by {_state['why']}; set PYOPENCL_CTX='P:D' "
                     "to pick platform P, device D")
    elif say_problem:
        lines.append(f"no device in use: {problem}")
    return "\n".join(lines)
