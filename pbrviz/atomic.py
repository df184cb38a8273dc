"""Writing files whole or not at all (DESIGN rule 8: nothing is written half-way)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["write_atomic"]


def write_atomic(path, write) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it to
    ``path``; if ``write`` fails, nothing is left behind. Returns ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.partial{path.suffix}")
    try:
        write(tmp)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
