"""How ``pbrviz bench`` times a path: the median of repeated calls, or paths interleaved.

The bottom of :mod:`pbrviz.bench`: plain callables in, seconds out; nothing
here knows what a path computes. Paths that are compared are timed with
:func:`time_interleaved` (one call of each in turn, round by round, in the
orders of :func:`balanced_orders`), so a busy machine slows them alike.

Examples
--------
>>> from pbrviz.bench.timing import time_interleaved
>>> t = time_interleaved({"a": lambda: None, "b": lambda: None}, repeat=3)
>>> sorted(t)
['a', 'b']
"""

from __future__ import annotations

import statistics
import time

__all__ = ["time_call", "time_interleaved", "balanced_orders"]


def time_call(fn, *, repeat: int = 5, warmup: int = 1) -> float:
    """Median wall time of ``fn()`` over ``repeat`` calls after ``warmup`` calls.

    Examples
    --------
    >>> import time
    >>> t = time_call(lambda: time.sleep(0.002), repeat=3)      # the median of 3 timed calls
    >>> 0.002 <= t < 1.0
    True
    """
    for _ in range(warmup):
        fn()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def balanced_orders(n: int) -> list[list[int]]:
    """Orders of ``n`` paths in which each path comes right after every other one
    equally often (a row-complete Latin square, Williams 1949): n rows for even n,
    2n for odd n (each row and its reverse).

    Rotating one order (round r starting at path r) keeps every path behind the
    same one: ``pbrviz.render`` followed VTK's render in 3 of 4 rounds that way and
    paid for llvmpipe's threads winding down in its median (render() 13.7 ms beside
    the Renderer's 9.9 ms, the same frame).

    Examples
    --------
    >>> balanced_orders(4)
    [[0, 1, 3, 2], [1, 2, 0, 3], [2, 3, 1, 0], [3, 0, 2, 1]]
    """
    first, lo, hi = [0], 1, n - 1
    while len(first) < n:            # 0, 1, n-1, 2, n-2, ...
        first.append(lo)
        lo += 1
        if len(first) < n:
            first.append(hi)
            hi -= 1
    rows = [[(v + i) % n for v in first] for i in range(n)]
    return rows if n % 2 == 0 else rows + [r[::-1] for r in rows]


def time_interleaved(paths: dict, *, repeat: int = 7, warmup: int = 2, settle: bool = True) -> dict:
    """Median seconds of each callable in ``paths``, one call of each in turn per round.

    The rounds go through :func:`balanced_orders` (each path follows every other
    path in as many rounds), and with ``settle`` each timed call comes right after
    an untimed call of the same path: what a loop drawing that path pays, not what
    the path before left behind (VTK's render leaves the caches cold and its render
    threads winding down; the G-buffer path leaves fresh pages: the Renderer's
    frame read 11.2-12.9 ms beside render()'s 9.4-10.3 ms for the same frame without
    it, in the rounds' order the boundaries between rounds still repeat). Slow drift
    of the machine still reaches every path alike through the interleaving.

    Examples
    --------
    >>> import time
    >>> t = time_interleaved({"sleep": lambda: time.sleep(0.002), "none": lambda: None}, repeat=3)
    >>> sorted(t), t["none"] < 0.002 <= t["sleep"]                # median seconds per path
    (['none', 'sleep'], True)
    """
    for _ in range(warmup):
        for fn in paths.values():
            fn()
    keys = list(paths)
    orders = balanced_orders(len(keys))
    ts: dict = {k: [] for k in paths}
    for r in range(repeat):
        for i in orders[r % len(orders)]:
            k = keys[i]
            if settle:
                paths[k]()
            t0 = time.perf_counter()
            paths[k]()
            ts[k].append(time.perf_counter() - t0)
    return {k: statistics.median(v) for k, v in ts.items()}
