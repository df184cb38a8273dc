"""Side-by-side labelled images (for ``pbrviz compare`` and figures). PIL only."""

from __future__ import annotations

import numpy as np

__all__ = ["side_by_side"]


def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has only the fixed bitmap font
        return ImageFont.load_default()


def side_by_side(images, labels, *, gap: int = 4, label_height: int | None = None,
                 background=(255, 255, 255)) -> np.ndarray:
    """Put (H, W, 3) uint8 images in a row, each with its label above it.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.zeros((20, 30, 3), np.uint8)
    >>> side_by_side([a, a], ["phong", "learnopengl"]).shape[1]
    64
    """
    from PIL import Image, ImageDraw

    if len(images) != len(labels):
        raise ValueError(f"side_by_side needs one label per image ({len(images)} images, {len(labels)} labels)")
    h = max(im.shape[0] for im in images)
    lh = label_height or max(14, min(32, h // 12))
    w = sum(im.shape[1] for im in images) + gap * (len(images) - 1)
    canvas = Image.new("RGB", (w, h + lh), tuple(background))
    draw = ImageDraw.Draw(canvas)
    font = _font(int(lh * 0.75))
    x = 0
    for im, lab in zip(images, labels):
        canvas.paste(Image.fromarray(np.ascontiguousarray(im)), (x, lh))
        tw = draw.textlength(lab, font=font)
        draw.text((x + (im.shape[1] - tw) / 2, lh * 0.1), lab, fill=(0, 0, 0), font=font)
        x += im.shape[1] + gap
    return np.asarray(canvas)
