"""Writing images: PNGs and labelled contact sheets (Pillow; no GL)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["write_png"]


def write_png(path: Path | str, rgba8: np.ndarray) -> None:
    """Write (H, W, 4) or (H, W, 3) uint8 pixels, top row first, atomically."""
    from PIL import Image

    path = Path(path)
    if path.parent and not path.parent.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
    arr = np.ascontiguousarray(rgba8, dtype=np.uint8)
    mode = "RGBA" if arr.shape[-1] == 4 else "RGB"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            Image.fromarray(arr, mode).save(f, format="PNG")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
