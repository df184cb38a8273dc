"""Checked values: the small checkers every value a person gives pbrviz goes through.

A checker is a *parser*: called with a value it returns the value normalised
(a float, an int, a tuple of floats) or raises :class:`Refused` saying what is
allowed (``must be a finite number >= 0``). Whoever knows where the value came
from adds that, and what was given:

* a frozen value checking itself when made (a scene's :class:`~pbrviz.scene.Camera`,
  lights and objects, an :class:`~pbrviz.ibl.Environment`) names its field
  (``PointLight: key 'intensity': ...``) -- :func:`check` gives the
  :class:`Invalid` error carrying that key;
* a scene file's reader names the file, the table and the key it is reading
  (``scene.toml: [lights.2] key 'intensity': ...``, :class:`pbrviz.scene._check.Table`),
  and relocates a value's own :class:`Invalid` by its ``key``;
* a library call names itself and the argument
  (:func:`pbrviz.scene.errors.argument`, which raises the located kind).

So a value gets the same words whichever way it came. Numbers bound to what the
float32 kernels carry (open ends at ``SCENE_VALUE_MAX``, positives from
``SCENE_POSITIVE_MIN``, coordinates within ``SCENE_COORD_MAX``, colours up to
``SCENE_COLOR_MAX``: :mod:`pbrviz.constants`) say so in the message.

Examples
--------
>>> number(lo=0)(3)
3.0
>>> check(-3, number(lo=0), key="intensity")
Traceback (most recent call last):
...
pbrviz.validate.Invalid: must be a finite number >= 0, got -3
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

from .constants import SCENE_COLOR_MAX, SCENE_COORD_MAX, SCENE_POSITIVE_MIN, SCENE_VALUE_MAX

__all__ = ["Refused", "Invalid", "check", "named", "store", "show", "is_number", "number", "integer",
           "boolean", "string", "choice", "vector", "vec3", "rgb", "rows", "numbers", "optional", "custom",
           "MISSING", "F32"]

#: said after a float32 bound, so the reader knows why a finite number is refused
F32 = "(the float32 kernels' range)"


class _Missing:
    def __repr__(self):
        return "MISSING"


#: a key that is not there (for readers whose keys may be required)
MISSING = _Missing()


class Refused(Exception):
    """A checker's complaint: what is allowed (``must be ...``), not yet where or what was given.

    ``reason`` is ``"type"`` (not the kind of value asked for), ``"finite"`` (NaN or
    infinite) or ``"range"`` (outside the range or another rule); ``got`` replaces
    the shown value in the message (``""`` for none) when the value itself is too big
    to show (an array).

    Examples
    --------
    >>> e = Refused("must be a finite number >= 0")
    >>> e.reason, e.message(-3)   # "range" by default; the given value appended
    ('range', 'must be a finite number >= 0, got -3')
    """

    def __init__(self, allowed: str, *, reason: str = "range", got: str | None = None):
        super().__init__(allowed)
        self.allowed, self.reason, self.got = allowed, reason, got

    def message(self, value) -> str:
        """``allowed, got VALUE`` in one line."""
        got = show(value) if self.got is None else self.got
        return f"{self.allowed}, got {got}" if got else self.allowed


class Invalid(ValueError):
    """A value refused, in one line: ``detail`` (what is wrong and allowed, and what was
    given) and the ``key`` (the field or argument) it was given as.

    A reader that knows more of where the value came from (a scene file's table) reads
    ``key`` and ``detail`` to say it in its own words
    (:class:`pbrviz.scene.SceneError` is the located kind).

    Examples
    --------
    >>> e = Invalid("must be true or false, got 1", key="visible")
    >>> e.key, e.detail == str(e)   # no detail given: the message is the detail
    ('visible', True)
    """

    def __init__(self, message: str, *, key: str | None = None, detail: str | None = None):
        super().__init__(message)
        self.key = key
        self.detail = message if detail is None else detail


def show(value) -> str:
    """A short repr of a bad value for a message (long ones cut).

    Examples
    --------
    >>> show(list(range(40)))
    '[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16...'
    """
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def is_number(value) -> bool:
    """A real number: an int, a float, a NumPy number or a 0-d numeric array.

    A bool is not a number here (``true`` is never meant as 1 in a scene), nor is a
    string, even one that reads as a number.

    Examples
    --------
    >>> is_number(2), is_number(np.float32(0.5)), is_number(np.array(1.0))
    (True, True, True)
    >>> is_number(True), is_number("1"), is_number(np.ones(2))   # a bool, a string, not 0-d
    (False, False, False)
    """
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, np.ndarray):
        return value.ndim == 0 and value.dtype.kind in "iuf"
    return isinstance(value, Real)


def check(value, parse, *, key: str | None = None):
    """``parse(value)``, or one :class:`Invalid` saying what is allowed and what was given.

    Examples
    --------
    >>> check(2, number(lo=0), key="intensity")   # accepted: normalised to a float
    2.0
    >>> try:
    ...     check(-3, number(lo=0), key="intensity")
    ... except Invalid as e:
    ...     print(e.key, "|", e)
    intensity | must be a finite number >= 0, got -3
    """
    try:
        return parse(value)
    except Refused as e:
        raise Invalid(e.message(value), key=key) from None


def named(value, parse, name: str):
    """``parse(value)``, or one :class:`Invalid` saying ``NAME must be ..., got VALUE``: a
    function's argument, or a field in its class's words (``Environment rotation``).

    Examples
    --------
    >>> named(100, number(lo=0, hi=90), "theta_deg")
    Traceback (most recent call last):
    ...
    pbrviz.validate.Invalid: theta_deg must be a finite number in [0, 90], got 100
    """
    try:
        return parse(value)
    except Refused as e:
        raise Invalid(f"{name} {e.message(value)}", key=name.split()[-1],
                      detail=e.message(value)) from None


def store(obj, key: str, parse, fail):
    """Check field ``key`` of the frozen value ``obj`` with ``parse`` and store the normalised
    value (in ``__post_init__``); a refusal becomes ``fail(key, detail)``, the error the
    value's class raises (``detail``: what is allowed and what was given).

    Examples
    --------
    >>> class Light:
    ...     intensity = 3
    >>> light = Light()
    >>> store(light, "intensity", number(lo=0), lambda key, detail: ValueError(key, detail))
    >>> light.intensity   # normalised and stored back
    3.0
    >>> light.intensity = -1
    >>> store(light, "intensity", number(lo=0), lambda key, detail: ValueError(key, detail))
    Traceback (most recent call last):
    ...
    ValueError: ('intensity', 'must be a finite number >= 0, got -1')
    """
    value = getattr(obj, key)
    try:
        out = parse(value)
    except Refused as e:
        raise fail(key, e.message(value)) from None
    object.__setattr__(obj, key, out)


# --------------------------------------------------------------------------- numbers

def _range_text(lo, hi, lo_open, hi_open) -> str:
    if lo == -math.inf and hi == math.inf:
        return ""
    if hi == math.inf:
        return f" {'>' if lo_open else '>='} {lo:g}"
    if lo == -math.inf:
        return f" {'<' if hi_open else '<='} {hi:g}"
    return f" in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def number(*, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False, what: str | None = None,
           f32: bool = True):
    """Checker for one finite real number in a range (bools and strings refused).

    An open end is bounded by what float32 kernels carry (``f32``, default): magnitudes
    above ``SCENE_VALUE_MAX`` (1e15) are refused, and so are positive numbers
    (``lo=0, lo_open=True``) below ``SCENE_POSITIVE_MIN`` (1e-6). ``what``, when
    given, is said for every refusal instead (``"a finite number of degrees"``).

    Examples
    --------
    >>> number(lo=0)(3)
    3.0
    >>> number(lo=0)(1e300)
    Traceback (most recent call last):
    ...
    pbrviz.validate.Refused: must be a finite number >= 0, at most 1e+15 (the float32 kernels' range)
    """
    rng = _range_text(lo, hi, lo_open, hi_open)

    def bad(words, reason):
        return Refused(f"must be {what}" if what else words, reason=reason)

    def parse(value):
        if not is_number(value):
            raise bad(f"must be a number{rng}", "type")
        v = float(value)
        if not math.isfinite(v):
            raise bad(f"must be a finite number{rng}", "finite")
        if v < lo or v > hi or (lo_open and v <= lo) or (hi_open and v >= hi):
            raise bad(f"must be a finite number{rng}", "range")
        if not f32:
            return v
        if hi == math.inf and v > SCENE_VALUE_MAX:
            raise bad(f"must be a finite number{rng}, at most {SCENE_VALUE_MAX:g} {F32}", "range")
        if lo == -math.inf and v < -SCENE_VALUE_MAX:
            raise bad(f"must be a finite number{rng}, at least {-SCENE_VALUE_MAX:g} {F32}", "range")
        if lo == 0.0 and lo_open and v < SCENE_POSITIVE_MIN:
            raise bad(f"must be a finite number{rng}, at least {SCENE_POSITIVE_MIN:g} {F32}", "range")
        return v
    return parse


def integer(*, lo, hi):
    """Checker for an integer in [lo, hi] (a float with an integral value is accepted).

    Examples
    --------
    >>> integer(lo=1, hi=10)(4.0)
    4
    """
    def parse(value):
        ok = isinstance(value, Integral) and not isinstance(value, (bool, np.bool_))
        if isinstance(value, float) and math.isfinite(value) and value.is_integer():
            ok, value = True, int(value)
        if not ok or not lo <= value <= hi:
            raise Refused(f"must be an integer in [{lo}, {hi}]", reason="range" if ok else "type")
        return int(value)
    return parse


def boolean(value):
    """Checker for true / false (booleans only: 0 and 1 are refused).

    Examples
    --------
    >>> boolean(np.bool_(True))
    True
    >>> check(1, boolean)
    Traceback (most recent call last):
    ...
    pbrviz.validate.Invalid: must be true or false, got 1
    """
    if not isinstance(value, (bool, np.bool_)):
        raise Refused("must be true or false", reason="type")
    return bool(value)


def string(value):
    """Checker for a non-empty string.

    Examples
    --------
    >>> string("sphere")
    'sphere'
    >>> check("", string)
    Traceback (most recent call last):
    ...
    pbrviz.validate.Invalid: must be a non-empty string, got ''
    """
    if not isinstance(value, str) or not value:
        raise Refused("must be a non-empty string", reason="type")
    return value


def choice(options, *, what: str | None = None):
    """Checker for one of the given strings (``what``: the allowed ones in other words).

    Examples
    --------
    >>> choice(("none", "aces"))("aces")
    'aces'
    """
    options = tuple(options)
    words = f"must be {what}" if what else f"must be one of: {', '.join(map(repr, options))}"

    def parse(value):
        if not isinstance(value, str) or value not in options:
            raise Refused(words)
        return value
    return parse


def optional(parse):
    """``parse``, with None accepted (and kept) as "not given".

    Examples
    --------
    >>> optional(number(lo=0))(None) is None, optional(number(lo=0))(2)
    (True, 2.0)
    """
    def opt(value):
        return None if value is None else parse(value)
    return opt


def custom(test, allowed: str):
    """Checker from a function: ``test(value)`` returns the parsed value or raises
    ValueError / TypeError, which become ``must be`` ``allowed``.

    Examples
    --------
    >>> hexcolour = custom(lambda v: int(v, 16), "must be a hex number")
    >>> hexcolour("ff")   # 0xff
    255
    >>> check("zz", hexcolour)
    Traceback (most recent call last):
    ...
    pbrviz.validate.Invalid: must be a hex number, got 'zz'
    """
    def parse(value):
        try:
            return test(value)
        except (ValueError, TypeError, Refused):
            raise Refused(allowed) from None
    return parse


# --------------------------------------------------------------------------- vectors

def _floats(value, n, what, finite=" (finite)"):
    if hasattr(value, "tolist") and not isinstance(value, (list, tuple)):
        value = value.tolist()  # a NumPy array from Python code: its values, not its type
    if (not isinstance(value, (list, tuple)) or len(value) != n
            or not all(is_number(v) for v in value)):
        raise Refused(f"must be {what}", reason="type")
    out = tuple(float(v) for v in value)
    if not all(math.isfinite(v) for v in out):
        raise Refused(f"must be {what}{finite}", reason="finite")
    return out


def vector(n: int = 3, *, nonzero: bool = False, limit: float | None = SCENE_COORD_MAX,
           what: str | None = None):
    """Checker for ``n`` finite numbers, as a tuple of floats: each within +-``limit``
    (default ``SCENE_COORD_MAX``, 1e6; None: any finite value); ``nonzero`` refuses
    vectors shorter than ``SCENE_POSITIVE_MIN`` (1e-6): a direction. ``what``, when
    given, is said for every refusal.

    Examples
    --------
    >>> vector(3)([0, 1, 2])
    (0.0, 1.0, 2.0)
    >>> vector(3, nonzero=True)([0, 0, 1e-320])
    Traceback (most recent call last):
    ...
    pbrviz.validate.Refused: must be 3 numbers [x, y, z], not all zero (length at least 1e-06)
    """
    names = {2: "[x, y]", 3: "[x, y, z]", 4: "[x, y, z, w]"}.get(n, "")
    finite = "" if what else " (finite)"   # a given `what` is said for every refusal
    what = what or (f"{n} numbers {names}".rstrip() + (", not all zero" if nonzero else ""))

    def parse(value):
        out = _floats(value, n, what, finite)
        if limit is not None and max(abs(v) for v in out) > limit:
            raise Refused(f"must be {what}, each in [{-limit:g}, {limit:g}] {F32}")
        if nonzero and math.hypot(*out) < SCENE_POSITIVE_MIN:
            # a direction or a normal of (about) length 0 has no direction
            raise Refused(f"must be {what} (length at least {SCENE_POSITIVE_MIN:g})")
        return out
    return parse


def vec3(*, nonzero=False):
    """Checker for a point or direction ``[x, y, z]`` within +-``SCENE_COORD_MAX``
    (:func:`vector` of 3).

    Examples
    --------
    >>> vec3()([1, 2, 3])
    (1.0, 2.0, 3.0)
    >>> vec3(nonzero=True)([0, 0, 0])
    Traceback (most recent call last):
    ...
    pbrviz.validate.Refused: must be 3 numbers [x, y, z], not all zero (length at least 1e-06)
    """
    return vector(3, nonzero=nonzero)


def rgb(*, lo=0.0, hi=math.inf, scalar_ok=False):
    """Checker for a colour ``[r, g, b]`` with every channel in [lo, hi]; one number means
    grey when ``scalar_ok``.

    Examples
    --------
    >>> rgb(hi=1.0, scalar_ok=True)(0.5)
    (0.5, 0.5, 0.5)
    """
    rng = f">= {lo:g}" if hi == math.inf else f"in [{lo:g}, {hi:g}]"
    what = ("one number or " if scalar_ok else "") + f"3 numbers [r, g, b], each {rng}"

    def parse(value):
        if scalar_ok and is_number(value):
            value = [value] * 3
        out = _floats(value, 3, what)
        if any(v < lo or v > hi for v in out):
            raise Refused(f"must be {what}")
        if hi == math.inf and max(out) > SCENE_COLOR_MAX:
            raise Refused(f"must be {what}, at most {SCENE_COLOR_MAX:g} {F32}; use the intensity "
                          "for brightness")
        return out
    return parse


def rows(n: int = 3):
    """Checker for an (N, ``n``) array of finite numbers (one row ``(n,)`` reads as N = 1),
    as float64: a batch of directions.

    Examples
    --------
    >>> rows(3)([0, 0, 1]).shape
    (1, 3)
    >>> named([[0, float("nan"), 1]], rows(3), "wi")
    Traceback (most recent call last):
    ...
    pbrviz.validate.Invalid: wi contains NaN or Inf; directions must be finite
    """
    def parse(value):
        try:
            a = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise Refused(f"must be an (N, {n}) array of numbers", reason="type", got="") from None
        if a.ndim == 1:
            a = a[None, :]
        if a.ndim != 2 or a.shape[1] != n:
            raise Refused(f"must have shape (N, {n}) (or ({n},))", reason="type",
                          got=str(np.shape(value)))
        if not np.all(np.isfinite(a)):
            raise Refused("contains NaN or Inf; directions must be finite", reason="finite", got="")
        return a
    return parse


def numbers(n: int, *, lo=-SCENE_COORD_MAX, hi=SCENE_COORD_MAX, nonzero=False):
    """Checker for a list of ``n`` finite numbers, each in [lo, hi] (none within
    ``SCENE_POSITIVE_MIN`` of 0 with ``nonzero``), as a list of floats: the entries of a
    file's matrix, scale or colour.

    Examples
    --------
    >>> numbers(2, lo=0.0, hi=1.0)([0, 0.5])
    [0.0, 0.5]
    """
    what = (f"{n} finite numbers, each in [{lo:g}, {hi:g}]"
            + (f", none within {SCENE_POSITIVE_MIN:g} of 0" if nonzero else ""))

    def parse(value):
        if (not isinstance(value, list) or len(value) != n
                or not all(is_number(v) for v in value)):
            raise Refused(f"must be {what}", reason="type")
        out = [float(v) for v in value]
        if not all(math.isfinite(v) and lo <= v <= hi for v in out):
            raise Refused(f"must be {what}")
        if nonzero and min(abs(v) for v in out) < SCENE_POSITIVE_MIN:
            raise Refused(f"must be {what}")  # a zero scale flattens: the matrix is singular
        return out
    return parse
