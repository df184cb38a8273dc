"""Reading one table of a scene description, key by key, with messages for people.

:class:`Table` wraps a dict from TOML (or Python) and hands out validated
values; each parser below returns plain Python values (floats, tuples of
floats) or raises :class:`SceneError` naming the file, table and key.
"""

from __future__ import annotations

import difflib
import math
from numbers import Integral, Real

from .errors import SceneError

__all__ = ["Table", "number", "integer", "boolean", "string", "choice", "vec3", "rgb", "custom",
           "MISSING"]


class _Missing:
    def __repr__(self):
        return "MISSING"


MISSING = _Missing()


def _show(value) -> str:
    """A short repr of a bad value for a message (long lists cut)."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_number(value) -> bool:
    # bool is an int in Python, but `true` is never meant as 1 in a scene file
    return isinstance(value, Real) and not isinstance(value, bool)


class Table:
    """One table of a scene: typed access to its keys, and an unknown-key check.

    Parameters
    ----------
    data : dict
        The table's keys and values.
    source : str
        File name (or ``"<dict>"``) for messages.
    name : str or None
        The table as written in the file (``"camera"``, ``"lights.2"``); None at the top level.
    allowed : iterable of str
        Every key this table may have, for :meth:`check_keys`.

    Examples
    --------
    >>> t = Table({"view_angle": 30}, source="s.toml", name="camera", allowed=["view_angle"])
    >>> t.get("view_angle", number(lo=0, hi=180, lo_open=True, hi_open=True), 30.0)
    30.0
    >>> Table({"fov": 30}, source="s.toml", name="camera", allowed=["view_angle"]).check_keys()
    Traceback (most recent call last):
    ...
    pbrviz.scene.errors.SceneError: s.toml: [camera] unknown key 'fov'; allowed keys: view_angle
    """

    def __init__(self, data, *, source: str, name: str | None, allowed):
        if not isinstance(data, dict):
            # a table written as a value (camera = 3) cannot be read key by key
            raise SceneError(f"must be a table (key = value pairs), got {_show(data)}",
                             source=source, table=name)
        self.data = data
        self.source = source
        self.name = name
        self.allowed = tuple(allowed)

    def error(self, key, message) -> SceneError:
        """A SceneError located at ``key`` of this table."""
        return SceneError(message, source=self.source, table=self.name, key=key)

    def check_keys(self, allowed=None):
        """Raise on the first key that is not allowed, listing the allowed ones."""
        allowed = tuple(self.allowed if allowed is None else allowed)
        for key in self.data:
            if key not in allowed:
                close = difflib.get_close_matches(str(key), allowed, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                where = f"[{self.name}] " if self.name else "top level: "
                raise SceneError(f"{where}unknown key {key!r}{hint}; allowed keys: "
                                 f"{', '.join(allowed)}", source=self.source)

    def has(self, key) -> bool:
        return key in self.data

    def get(self, key, parse, default=MISSING):
        """The value of ``key`` through ``parse``; ``default`` when absent (required if MISSING)."""
        if key not in self.data:
            if default is MISSING:
                raise self.error(key, "is required")
            return default
        try:
            return parse(self.data[key])
        except _Bad as e:
            raise self.error(key, f"{e.args[0]}, got {_show(self.data[key])}") from None


class _Bad(Exception):
    """A parser's complaint, turned into a located SceneError by Table.get."""


def number(*, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False):
    """Parser for one finite real number in a range (bools refused).

    Examples
    --------
    >>> number(lo=0)(3)
    3.0
    """
    def rng():
        if lo == -math.inf and hi == math.inf:
            return ""
        if hi == math.inf:
            return f" {'>' if lo_open else '>='} {lo:g}"
        if lo == -math.inf:
            return f" {'<' if hi_open else '<='} {hi:g}"
        return f" in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"

    def parse(value):
        if not _is_number(value):
            raise _Bad(f"must be a number{rng()}")
        v = float(value)
        if not math.isfinite(v):
            raise _Bad(f"must be a finite number{rng()}")
        if v < lo or v > hi or (lo_open and v <= lo) or (hi_open and v >= hi):
            raise _Bad(f"must be a finite number{rng()}")
        return v
    return parse


def integer(*, lo, hi):
    """Parser for an integer in [lo, hi] (a float with an integral value is accepted).

    Examples
    --------
    >>> integer(lo=1, hi=10)(4.0)
    4
    """
    def parse(value):
        ok = isinstance(value, Integral) and not isinstance(value, bool)
        if isinstance(value, float) and math.isfinite(value) and value.is_integer():
            ok, value = True, int(value)
        if not ok or not lo <= value <= hi:
            raise _Bad(f"must be an integer in [{lo}, {hi}]")
        return int(value)
    return parse


def boolean(value):
    """Parser for true / false (TOML booleans only: 0 and 1 are refused)."""
    if not isinstance(value, bool):
        raise _Bad("must be true or false")
    return value


def string(value):
    """Parser for a non-empty string."""
    if not isinstance(value, str) or not value:
        raise _Bad("must be a non-empty string")
    return value


def choice(options):
    """Parser for one of the given strings.

    Examples
    --------
    >>> choice(("none", "aces"))("aces")
    'aces'
    """
    options = tuple(options)

    def parse(value):
        if value not in options:
            raise _Bad(f"must be one of: {', '.join(map(repr, options))}")
        return value
    return parse


def _triple(value, what):
    if (not isinstance(value, (list, tuple)) or len(value) != 3
            or not all(_is_number(v) for v in value)):
        raise _Bad(f"must be {what}")
    out = tuple(float(v) for v in value)
    if not all(math.isfinite(v) for v in out):
        raise _Bad(f"must be {what} (finite)")
    return out


def vec3(*, nonzero=False):
    """Parser for three finite numbers ``[x, y, z]``; ``nonzero`` refuses the zero vector.

    Examples
    --------
    >>> vec3()([0, 1, 2])
    (0.0, 1.0, 2.0)
    """
    what = "3 numbers [x, y, z]" + (", not all zero" if nonzero else "")

    def parse(value):
        out = _triple(value, what)
        if nonzero and math.hypot(*out) == 0.0:
            # a direction or a normal of length 0 has no direction
            raise _Bad(f"must be {what}")
        return out
    return parse


def rgb(*, lo=0.0, hi=math.inf, scalar_ok=False):
    """Parser for a colour ``[r, g, b]`` with every channel in [lo, hi]; one number means grey
    when ``scalar_ok``.

    Examples
    --------
    >>> rgb(hi=1.0, scalar_ok=True)(0.5)
    (0.5, 0.5, 0.5)
    """
    rng = f">= {lo:g}" if hi == math.inf else f"in [{lo:g}, {hi:g}]"
    what = ("one number or " if scalar_ok else "") + f"3 numbers [r, g, b], each {rng}"

    def parse(value):
        if scalar_ok and _is_number(value):
            value = [value] * 3
        out = _triple(value, what)
        if any(v < lo or v > hi for v in out):
            raise _Bad(f"must be {what}")
        return out
    return parse


def custom(check, message):
    """Parser from a predicate: ``check(value)`` returns the parsed value or raises ValueError."""
    def parse(value):
        try:
            return check(value)
        except (ValueError, TypeError, _Bad):
            raise _Bad(message) from None
    return parse
