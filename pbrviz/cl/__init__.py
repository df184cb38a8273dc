"""The OpenCL runtime: the only package of pbrviz that imports pyopencl.

Nothing happens at import: the context is made on first use
(:func:`get_context`), programs are built on first use and cached in-process
and on disk (:func:`build_program`).
"""

from .device import device_report, get_context, get_queue, list_devices
from .program import KernelBuildError, build_program, call_function

__all__ = ["get_context", "get_queue", "list_devices", "device_report", "build_program",
           "call_function", "KernelBuildError"]
