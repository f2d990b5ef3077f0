"""Progress bars (tqdm, on stderr) for anything that takes more than a few seconds."""

from __future__ import annotations

import os
import sys
from typing import Any

from tqdm import tqdm

__all__ = ["bar"]


def bar(*, total: int, desc: str, unit: str = "it", enabled: bool = True, initial: int = 0) -> Any:
    """A tqdm bar on stderr (``initial``: already done, e.g. resumed); ``enabled=False`` or
    ``MUSCLESIM_NO_PROGRESS=1`` silences it."""
    off = not enabled or os.environ.get("MUSCLESIM_NO_PROGRESS", "") not in ("", "0")
    return tqdm(total=total, initial=initial, desc=desc, unit=unit, file=sys.stderr, disable=off, mininterval=0.5,
                dynamic_ncols=True, leave=True)
