"""Text and the colour legend drawn onto frames (Pillow, which imageio already needs).

Top left: the clip's label and the simulated time. Bottom right: the colour bar of
:func:`musclesim.render.paths.colour` with its quantity and end values (for example
``activation  0 … 1`` or ``force (N)  98 … 131``). Every text sits on a translucent dark panel, so it
reads on any background (a white floor, the sky, a grey arm). Frames smaller than 120 px high get
no text.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .paths import HIGH, LOW

__all__ = ["annotate", "PANEL_RGBA", "TEXT_RGB"]

PANEL_RGBA = (0, 0, 0, 180)   # behind every text: white text on white shows at contrast 8:1
TEXT_RGB = (255, 255, 255)


@lru_cache(maxsize=8)
def _font(size: int):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        return ImageFont.load_default()


def annotate(frame: np.ndarray, *, lines: tuple[str, ...] = (), legend: str | None = None,
             ends: tuple[str, str] = ("0", "1")) -> np.ndarray:
    """Draw ``lines`` (top left) and the colour legend titled ``legend`` with end labels ``ends``
    (bottom right) in place."""
    h, w = frame.shape[:2]
    if h < 120 or (not lines and legend is None):
        return frame
    size = max(10, h // 30)
    pad = max(2, size // 4)
    font = _font(size)
    img = Image.fromarray(frame).convert("RGBA")
    panel = Image.new("RGBA", img.size, (0, 0, 0, 0))
    pdraw = ImageDraw.Draw(panel)
    texts: list[tuple[tuple[int, int], str]] = []
    y = size // 2
    for text in lines:
        texts.append(((size // 2, y), text))
        y += int(size * 1.3)
    bar = None
    if legend is not None:
        bw, bh = max(40, w // 5), max(6, size // 2)
        x0, y0 = w - bw - int(pdraw.textlength(ends[1], font=font)) - 4 * pad - size // 2, h - bh - size
        bar = (x0, y0, bw, bh)
        texts.append(((x0, y0 - int(size * 1.3)), legend))
        texts.append(((x0 - int(pdraw.textlength(ends[0], font=font)) - 3 * pad, y0 - size // 4), ends[0]))
        texts.append(((x0 + bw + 3 * pad, y0 - size // 4), ends[1]))
        pdraw.rectangle((x0 - pad, y0 - pad, x0 + bw + pad, y0 + bh + pad), fill=PANEL_RGBA)
    for (x, yy), text in texts:
        l, t, r, b = pdraw.textbbox((x, yy), text, font=font)
        pdraw.rectangle((l - pad, t - pad, r + pad, b + pad), fill=PANEL_RGBA)
    img = Image.alpha_composite(img, panel).convert("RGB")
    draw = ImageDraw.Draw(img)
    for (x, yy), text in texts:
        draw.text((x, yy), text, fill=TEXT_RGB, font=font)
    if bar is not None:
        x0, y0, bw, bh = bar
        ramp = np.linspace(0.0, 1.0, bw)[:, None]
        colours = ((LOW + ramp * (HIGH - LOW)) * 255).astype(np.uint8)
        img.paste(Image.fromarray(np.ascontiguousarray(np.broadcast_to(colours[None], (bh, bw, 3)))), (x0, y0))
    frame[:] = np.asarray(img)
    return frame
