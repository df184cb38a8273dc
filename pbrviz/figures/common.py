"""The figure record and the deterministic writers every figure uses.

No dates, fixed SVG ids and the caption + parameters in the PNG text chunks:
the same call twice gives the same bytes.
"""

from __future__ import annotations

import contextvars
import json
from dataclasses import dataclass, field
from pathlib import Path
import numpy as np

from ..atomic import write_atomic


@dataclass
class Figure:
    """What a figure function made: files, caption and the parameters used.

    Examples
    --------
    >>> rec = Figure("demo", files=["out/demo.png"], caption="A demo.", params={"size": 16})
    >>> rec.sidecar()                       # what NAME.json holds: file names, not paths
    {'name': 'demo', 'caption': 'A demo.', 'params': {'size': 16}, 'files': ['demo.png']}
    """

    name: str
    files: list = field(default_factory=list)
    caption: str = ""
    params: dict = field(default_factory=dict)

    def sidecar(self) -> dict:
        return {"name": self.name, "caption": self.caption, "params": self.params,
                "files": [Path(f).name for f in self.files]}


# ----------------------------------------------------------------- writers

def _png_meta(fig_name: str, caption: str, params: dict) -> dict:
    return {"Title": fig_name, "Description": caption, "Comment": json.dumps(params, sort_keys=True),
            "Software": "pbrviz"}


#: the vector formats wanted (make_figure(formats=...)); PNG is always written
FORMATS = ("png", "pdf", "svg")
_wanted = contextvars.ContextVar("pbrviz_figure_formats", default=FORMATS)


def _save_mpl(fig, path: Path, caption: str, params: dict, name: str, formats=("png",)) -> list:
    """Save a matplotlib Figure deterministically (no dates, fixed SVG ids), in those of
    ``formats`` that make_figure was asked for."""
    import matplotlib

    out = []
    for ext in [f for f in formats if f == "png" or f in _wanted.get()]:
        p = path.with_suffix("." + ext)
        if ext == "png":
            meta = _png_meta(name, caption, params)
        elif ext == "pdf":
            meta = {"Title": name, "Subject": caption, "Creator": "pbrviz", "Producer": "pbrviz",
                    "CreationDate": None, "ModDate": None}
        else:
            meta = {"Title": name, "Description": caption, "Date": None, "Creator": "pbrviz"}
        with matplotlib.rc_context({"svg.hashsalt": "pbrviz", "pdf.compression": 6}):
            write_atomic(p, lambda tmp: fig.savefig(tmp, format=ext, metadata=meta))
        out.append(p)
    return out


def _save_rgb(img: np.ndarray, path: Path, caption: str, params: dict, name: str) -> Path:
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    for k, v in _png_meta(name, caption, params).items():
        info.add_text(k, v)
    return write_atomic(path.with_suffix(".png"), lambda tmp: Image.fromarray(
        np.ascontiguousarray(img)).save(tmp, format="PNG", pnginfo=info))

def _add_png_text(path: Path, caption: str, params: dict, name: str):
    """Rewrite a PNG with the caption and parameters in its text chunks."""
    from PIL import Image

    img = np.asarray(Image.open(path).convert("RGB"))
    _save_rgb(img, path, caption, params, name)
