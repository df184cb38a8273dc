"""Memory a job needs against what the machine has, checked before allocating.

A render of 16384 x 16384 pixels needs ~24 GiB on the OpenCL backend (the
G-buffer, shading inputs and the float32 / uint8 images): on a smaller machine
it is refused at once with one line, instead of swapping or being killed
after minutes. The per-pixel figures are in :mod:`pbrviz.constants`.
"""

from __future__ import annotations

import os
import time

__all__ = ["available_bytes", "check_memory", "MemoryLimitError"]


class MemoryLimitError(ValueError):
    """A job that would need more memory than the machine has available (one line; the CLI
    exits 2).

    Examples
    --------
    >>> issubclass(MemoryLimitError, ValueError)      # the CLI reports it in one line, exits 2
    True
    >>> try:
    ...     check_memory(1e18, "a huge job")           # an exabyte: more than any machine has
    ... except MemoryLimitError as e:
    ...     print(str(e).startswith("a huge job needs about"))
    ... else:
    ...     print(available_bytes() is None)           # (only where the memory is unknown)
    True
    """


def available_bytes() -> int | None:
    """Memory available to a new allocation without swapping: ``MemAvailable`` from
    /proc/meminfo (Linux), else free physical pages; None when unknown.

    Examples
    --------
    >>> n = available_bytes()
    >>> n is None or n > 0
    True
    """
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _gib(n: float) -> str:
    return f"{n / 2**30:.1f} GiB" if n >= 2**30 else f"{n / 2**20:.0f} MiB"


_last_reading = (0.0, None, None)   # (monotonic time, available bytes, the function that read it)


def check_memory(nbytes: float, what: str, *, hint: str = "") -> None:
    """Raise :class:`MemoryLimitError` when ``nbytes`` exceeds :func:`available_bytes`.

    Examples
    --------
    >>> check_memory(1024, "a tiny job")
    >>> check_memory(2.0**70, "render 10^9 x 10^9")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pbrviz.memory.MemoryLimitError: render 10^9 x 10^9 needs about ... of memory, more than the ... available on this machine
    """
    global _last_reading
    now = time.monotonic()
    t, avail, reader = _last_reading
    # a frame loop asks for a few MiB against GiBs: /proc/meminfo read again once a
    # second (0.15 ms a read), or at once for a request above a quarter of the last reading
    if reader is not available_bytes or now - t > 1.0 or avail is None or nbytes > avail / 4:
        avail = available_bytes()
        _last_reading = (now, avail, available_bytes)
    if avail is not None and nbytes > avail:
        raise MemoryLimitError(f"{what} needs about {_gib(nbytes)} of memory, more than the "
                               f"{_gib(avail)} available on this machine{hint}")
