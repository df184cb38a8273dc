"""A minimal OpenEXR writer/reader (scanline, uncompressed, 32-bit float RGB).

Enough to hand linear renders to any EXR viewer without an extra dependency.
Layout per the OpenEXR file format spec ("Technical Introduction", "OpenEXR
File Layout"): magic, version 2, header attributes, line offset table, then
one block per scanline with channels in alphabetical order (B, G, R).
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

__all__ = ["write_exr", "read_exr"]

_MAGIC = 20000630


def _attr(name: str, typ: str, payload: bytes) -> bytes:
    return name.encode() + b"\0" + typ.encode() + b"\0" + struct.pack("<i", len(payload)) + payload


def write_exr(path, rgb) -> None:
    """Write an (H, W, 3) linear image as float32 OpenEXR.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "tiny.exr")
    >>> img = np.arange(2 * 3 * 3, dtype=np.float32).reshape(2, 3, 3) / 8
    >>> write_exr(path, img)
    >>> bool((read_exr(path) == img).all())         # float32 round trip, bit for bit
    True
    """
    img = np.asarray(rgb, dtype=np.float32)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"write_exr needs an (H, W, 3) image, got shape {img.shape}")
    h, w, _ = img.shape
    chans = b"".join(c.encode() + b"\0" + struct.pack("<iB3xii", 2, 0, 1, 1) for c in "BGR") + b"\0"
    box = struct.pack("<iiii", 0, 0, w - 1, h - 1)
    header = (_attr("channels", "chlist", chans) + _attr("compression", "compression", b"\0")
              + _attr("dataWindow", "box2i", box) + _attr("displayWindow", "box2i", box)
              + _attr("lineOrder", "lineOrder", b"\0")
              + _attr("pixelAspectRatio", "float", struct.pack("<f", 1.0))
              + _attr("screenWindowCenter", "v2f", struct.pack("<ff", 0.0, 0.0))
              + _attr("screenWindowWidth", "float", struct.pack("<f", 1.0)) + b"\0")
    start = 8 + len(header) + 8 * h
    block = 8 + w * 3 * 4
    offsets = struct.pack(f"<{h}Q", *[start + y * block for y in range(h)])
    rows = []
    for y in range(h):
        data = np.ascontiguousarray(img[y][:, [2, 1, 0]].T).astype("<f4").tobytes()
        rows.append(struct.pack("<ii", y, len(data)) + data)
    Path(path).write_bytes(struct.pack("<ii", _MAGIC, 2) + header + offsets + b"".join(rows))


def read_exr(path) -> np.ndarray:
    """Read back a file written by :func:`write_exr` (uncompressed float BGR).

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "grey.exr")
    >>> write_exr(path, np.full((4, 8, 3), 0.25))
    >>> im = read_exr(path)
    >>> im.shape, im.dtype.name, float(im[0, 0, 0])
    ((4, 8, 3), 'float32', 0.25)
    """
    buf = Path(path).read_bytes()
    magic, _ = struct.unpack_from("<ii", buf, 0)
    if magic != _MAGIC:
        raise ValueError(f"{path}: not an OpenEXR file")
    pos, attrs = 8, {}
    while buf[pos] != 0:
        e = buf.index(b"\0", pos)
        name = buf[pos:e].decode()
        e2 = buf.index(b"\0", e + 1)
        (size,) = struct.unpack_from("<i", buf, e2 + 1)
        attrs[name] = buf[e2 + 5:e2 + 5 + size]
        pos = e2 + 5 + size
    pos += 1
    if attrs.get("compression") != b"\0":
        raise ValueError(f"{path}: only uncompressed EXR is supported")
    x0, y0, x1, y1 = struct.unpack("<iiii", attrs["dataWindow"])
    w, h = x1 - x0 + 1, y1 - y0 + 1
    offsets = struct.unpack_from(f"<{h}Q", buf, pos)
    out = np.empty((h, w, 3), np.float32)
    for off in offsets:
        y, n = struct.unpack_from("<ii", buf, off)
        bgr = np.frombuffer(buf, "<f4", count=w * 3, offset=off + 8).reshape(3, w)
        out[y - y0] = bgr[[2, 1, 0]].T
    return out
