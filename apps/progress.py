"""The command line's progress bar: tqdm, fed by the library's progress callbacks.

The library reports progress through plain callbacks (``progress(fraction,
label)`` from :func:`pbrviz.stress.run_stress`, ``progress(done, total,
label)`` from :func:`pbrviz.bench.run_bench` and the figure loop); :class:`Bar`
is one tqdm bar on stderr that takes either form.
"""

from __future__ import annotations

import sys

from tqdm import tqdm

__all__ = ["Bar"]

_STEPS = 1000  # the bar's resolution: fractions are shown to 0.1 %


class Bar:
    """``bar(fraction, label)`` moves the bar to ``fraction``; ``bar.step(i, n, label)``
    takes a count instead; ``bar.close()`` ends the line.

    Examples
    --------
    >>> import io
    >>> bar = Bar(stream=io.StringIO())
    >>> bar(0.5, "half way"); bar.step(3, 4, "three of four"); bar.close()
    >>> bar.fraction
    0.75
    """

    def __init__(self, stream=sys.stderr):
        self._stream, self._bar = stream, None    # nothing is written before the first report
        self.fraction = 0.0

    def __call__(self, fraction, label=""):
        self.fraction = min(max(float(fraction), 0.0), 1.0)
        if self._bar is None:
            self._bar = tqdm(total=_STEPS, file=self._stream, leave=True, dynamic_ncols=True,
                             bar_format="{l_bar}{bar}| {elapsed}")
        self._bar.n = int(round(self.fraction * _STEPS))
        self._bar.set_description_str(str(label)[:40], refresh=False)
        self._bar.refresh()

    def step(self, done: int, total: int, label: str = ""):
        self(done / max(total, 1), label)

    def close(self):
        if self._bar is not None:
            self._bar.close()
