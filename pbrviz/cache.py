"""In-process caches: one bounded LRU for values kept by key, one pool for arrays handed out.

:class:`LRU` keeps up to ``maxsize`` entries and drops the least recently used
one past that: the renderer's frame plans, material tables and scene warnings
(keyed by the scene itself: scenes are frozen and hashable), the fused kernel's
device tables and tile lists, the ray caster's mesh BVHs. An interactive loop
meets a few keys again and again; the bound keeps a long session's memory flat.

:class:`ArrayPool` hands out arrays the caller owns (a frame's output, a
G-buffer) and reuses one once nothing outside the pool refers to it any more
(no result, no view): a fresh array costs page faults as it is first written
(~0.4 ms per MiB here), a frame loop that drops its results reuses two or three.

Examples
--------
>>> c = LRU(2)
>>> c.get_or_make("a", lambda: 1), c.get_or_make("b", lambda: 2), c.get_or_make("a", lambda: 9)
(1, 2, 1)
>>> c.put("c", 3); sorted(c.keys())        # "b" was the least recently used
['a', 'c']
"""

from __future__ import annotations

import sys
from collections import OrderedDict

__all__ = ["LRU", "ArrayPool"]

_NONE = object()


class LRU:
    """A dict of at most ``maxsize`` entries, dropping the least recently used (get or put).

    Parameters
    ----------
    maxsize : int
        Entries kept; a put past it drops the oldest.

    Examples
    --------
    >>> c = LRU(2)
    >>> c.put("a", 1); c.put("b", 2)
    >>> c.get("a")                  # "a" is now the most recent
    1
    >>> c.put("c", 3)               # past maxsize: drops the least recently used, "b"
    >>> c.get("b"), c.get("a"), c.get("c")
    (None, 1, 3)
    """

    __slots__ = ("maxsize", "_d")

    def __init__(self, maxsize: int):
        if maxsize < 1:
            raise ValueError(f"LRU maxsize must be at least 1, got {maxsize}")
        self.maxsize = int(maxsize)
        self._d: OrderedDict = OrderedDict()

    def get(self, key, default=None):
        """The value kept under ``key`` (now the most recent), else ``default``."""
        v = self._d.get(key, _NONE)
        if v is _NONE:
            return default
        self._d.move_to_end(key)
        return v

    def put(self, key, value) -> None:
        """Keep ``value`` under ``key`` (the most recent), dropping the oldest past ``maxsize``."""
        self._d[key] = value
        self._d.move_to_end(key)
        while len(self._d) > self.maxsize:
            self._d.popitem(last=False)

    def get_or_make(self, key, make):
        """The value under ``key``, or ``make()``'s, kept under it."""
        v = self._d.get(key, _NONE)
        if v is _NONE:
            v = make()
            self.put(key, v)
        else:
            self._d.move_to_end(key)
        return v

    def keys(self):
        return self._d.keys()

    def clear(self) -> None:
        self._d.clear()

    def __contains__(self, key) -> bool:
        return key in self._d

    def __len__(self) -> int:
        return len(self._d)


def _refs(arrays) -> list:
    # one count per array, taken the same way when an entry is pooled and when it is looked at
    return [sys.getrefcount(a) for a in arrays]


class ArrayPool:
    """Sets of arrays handed out to callers and reused once nothing else refers to them.

    An entry is made by ``make()``, which returns ``(arrays, payload)``: the arrays
    whose references are counted and what the caller gets (the arrays, maybe with
    their device buffers). The entry's reference counts are taken when it is pooled;
    it is handed out again only while they are what they were then (only the pool,
    and what the payload itself holds, refer to the arrays: no result, no view).
    Up to ``per_key`` entries a key, ``keys`` keys (least recently used dropped).

    Examples
    --------
    >>> import numpy as np
    >>> pool = ArrayPool()
    >>> make = lambda: (lambda a: ((a,), a))(np.zeros(3))
    >>> a = pool.get("k", make)
    >>> pool.get("k", make) is a                # a is still held: a new one
    False
    >>> first = id(a); del a
    >>> id(pool.get("k", make)) == first        # nothing holds the first any more: reused
    True
    """

    def __init__(self, *, per_key: int = 4, keys: int = 8):
        self.per_key = int(per_key)
        self._pools = LRU(keys)

    def get(self, key, make):
        """A payload of pool ``key`` nothing outside the pool refers to, else ``make()``'s."""
        pool = self._pools.get(key)
        if pool is None:
            pool = []
            self._pools.put(key, pool)
        for arrays, payload, n in pool:
            if _refs(arrays) == n:
                return payload
        arrays, payload = make()
        if len(pool) < self.per_key:
            entry = [arrays, payload, None]
            pool.append(entry)
            entry[2] = _refs(arrays)   # counted as the lookup above counts: the entry in the pool
        return payload
