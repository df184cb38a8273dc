"""The one exception bad scene input raises (errors are for people: docs/design/architecture.md).

Every message names where the problem is (file, table, key), what is allowed
and what was found, in one line, e.g.::

    scene.toml: [lights.2] key 'intensity': must be a finite number >= 0, got -3

Tables inside arrays (``[[lights]]``, ``[[objects]]``) are numbered from 1 in
the order they appear in the file.
"""

from __future__ import annotations

from ..validate import Invalid, Refused

__all__ = ["SceneError", "SceneWarning", "argument"]


class SceneError(Invalid):
    """Bad scene input: a file, a table, a key or a value that cannot be used.

    A :class:`ValueError` (the located :class:`pbrviz.validate.Invalid`), so the CLI
    reports it in one line and exits with status 2 (no traceback). ``detail`` is the
    message after the location.

    Parameters
    ----------
    message : str
        What is wrong and what is allowed.
    source : str, optional
        The file (or ``"<dict>"``, or a built-in scene's name) it came from.
    table : str, optional
        The table, written as in the file: ``"camera"``, ``"lights.2"``,
        ``"materials.gold"``; ``None`` for the top level.
    key : str, optional
        The key inside the table.

    Examples
    --------
    >>> err = SceneError("must be a finite number >= 0, got -3", source="scene.toml",
    ...                  table="lights.2", key="intensity")
    >>> str(err)
    "scene.toml: [lights.2] key 'intensity': must be a finite number >= 0, got -3"
    >>> err.key
    'intensity'
    """

    def __init__(self, message: str, *, source: str | None = None, table: str | None = None,
                 key: str | None = None):
        self.source = source
        self.table = table
        super().__init__(format_location(source=source, table=table, key=key) + message, key=key,
                         detail=message)


def format_location(*, source=None, table=None, key=None) -> str:
    """The ``file: [table] key 'k': `` prefix of a message (empty parts left out).

    Examples
    --------
    >>> format_location(source="a.toml", table="camera", key="view_angle")
    "a.toml: [camera] key 'view_angle': "
    >>> format_location(source="a.toml", key="width")
    "a.toml: key 'width': "
    """
    parts = []
    if source:
        parts.append(f"{source}:")
    if table:
        parts.append(f"[{table}]")
    if key is not None:
        parts.append(f"key {key!r}:")
    return " ".join(parts) + (" " if parts else "")


class SceneWarning(UserWarning):
    """A scene that renders, but almost surely not as meant (no objects, no light, a mesh
    of zero area): the CLI prints it as one ``warning:`` line on stderr and goes on.

    Examples
    --------
    >>> import warnings, pbrviz
    >>> from pbrviz.scene import Scene
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     _ = pbrviz.render(Scene(width=8, height=8), backend="numpy")
    >>> [str(w.message) for w in caught if w.category is SceneWarning]
    ["scene 'scene' has no objects: the image is the background only"]
    """


def argument(value, parse, *, name: str, caller: str):
    """A keyword argument of a library call through a checker: the parsed value, or one
    :class:`~pbrviz.scene.SceneError` naming the call, the argument, what is allowed and
    what was given.

    Examples
    --------
    >>> from pbrviz.validate import integer
    >>> argument(2, integer(lo=0, hi=64), name="erode", caller="crosscheck")
    2
    >>> argument(float("nan"), integer(lo=0, hi=64), name="erode", caller="crosscheck")
    Traceback (most recent call last):
    ...
    pbrviz.scene.errors.SceneError: crosscheck(): argument 'erode': must be an integer in [0, 64], got nan
    """
    try:
        return parse(value)
    except Refused as e:
        raise SceneError(f"{caller}(): argument {name!r}: {e.message(value)}") from None
