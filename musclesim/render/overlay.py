"""Text and the colour legend drawn onto frames (Pillow, which imageio already needs).

Top left: the clip's label and the simulated time. Bottom right: the colour bar of
:func:`musclesim.render.paths.colour` with its quantity and end values (for example
``activation  0 … 1`` or ``force / 600 N  0 … 1``). Frames smaller than 120 px high get no text.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .paths import HIGH, LOW

__all__ = ["annotate"]


@lru_cache(maxsize=8)
def _font(size: int):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        return ImageFont.load_default()


def annotate(frame: np.ndarray, *, lines: tuple[str, ...] = (), legend: str | None = None) -> np.ndarray:
    """Draw ``lines`` (top left) and the colour legend titled ``legend`` (bottom right) in place."""
    h, w = frame.shape[:2]
    if h < 120 or (not lines and legend is None):
        return frame
    size = max(10, h // 30)
    font = _font(size)
    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img)
    y = size // 2
    for text in lines:
        draw.text((size // 2, y), text, fill=(255, 255, 255), font=font, stroke_width=1, stroke_fill=(0, 0, 0))
        y += int(size * 1.3)
    if legend is not None:
        bw, bh = max(40, w // 5), max(6, size // 2)
        x0, y0 = w - bw - size, h - bh - size
        ramp = np.linspace(0.0, 1.0, bw)[:, None]
        bar = ((LOW + ramp * (HIGH - LOW)) * 255).astype(np.uint8)
        frame_bar = np.broadcast_to(bar[None], (bh, bw, 3))
        img.paste(Image.fromarray(np.ascontiguousarray(frame_bar)), (x0, y0))
        draw.rectangle((x0 - 1, y0 - 1, x0 + bw, y0 + bh), outline=(255, 255, 255))
        draw.text((x0, y0 - int(size * 1.25)), legend, fill=(255, 255, 255), font=font, stroke_width=1,
                  stroke_fill=(0, 0, 0))
        draw.text((x0 - int(size * 0.8), y0 - size // 4), "0", fill=(255, 255, 255), font=font)
        draw.text((x0 + bw + 3, y0 - size // 4), "1", fill=(255, 255, 255), font=font)
    frame[:] = np.asarray(img)
    return frame
