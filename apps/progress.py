"""The one text progress bar of the command line (stderr, no dependency)."""

from __future__ import annotations

import sys
import time

__all__ = ["Bar"]


class Bar:
    """``bar(fraction, label)`` redraws one line on stderr; ``bar.step(i, n, label)``
    takes a count instead; ``bar.close()`` ends the line."""

    def __init__(self, stream=sys.stderr, width: int = 30):
        self.stream, self.width, self.t0, self.last = stream, width, time.perf_counter(), ""

    def __call__(self, fraction, label=""):
        f = min(max(float(fraction), 0.0), 1.0)
        n = int(round(f * self.width))
        line = (f"\r[{'#' * n}{'.' * (self.width - n)}] {f:4.0%} {time.perf_counter() - self.t0:5.0f} s  "
                f"{label[:40]:40s}")
        if line != self.last:
            self.stream.write(line)
            self.stream.flush()
            self.last = line

    def step(self, done: int, total: int, label: str = ""):
        self(done / max(total, 1), label)

    def close(self):
        self.stream.write("\n")
        self.stream.flush()
