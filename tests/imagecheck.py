"""Image assertions: compare with a tolerance, write a diff PNG on failure."""

from __future__ import annotations

from pathlib import Path

import numpy as np

FAILURES = Path(__file__).resolve().parent / "_failures"


def save_diff(name: str, actual: np.ndarray, expected: np.ndarray) -> Path:
    from PIL import Image

    FAILURES.mkdir(exist_ok=True)
    a = np.nan_to_num(np.asarray(actual, np.float64)[..., :3])
    e = np.nan_to_num(np.asarray(expected, np.float64)[..., :3])
    diff = np.abs(a - e)
    scale = diff.max() or 1.0
    row = np.concatenate([a, e, diff / scale], axis=1)
    out = FAILURES / f"{name}.png"
    Image.fromarray((np.clip(row, 0, 1) * 255).astype(np.uint8)).save(out)
    return out


def assert_images_close(actual, expected, *, atol: float, name: str, mask=None) -> None:
    """``|actual - expected| <= atol`` on every channel (where ``mask``), else a diff PNG."""
    a = np.asarray(actual, np.float64)
    e = np.asarray(expected, np.float64)
    assert a.shape == e.shape, f"shape {a.shape} != {e.shape}"
    diff = np.abs(a - e)
    if mask is not None:
        diff = diff[mask]
    worst = float(diff.max()) if diff.size else 0.0
    if not worst <= atol:
        path = save_diff(name, actual, expected)
        raise AssertionError(f"{name}: max abs difference {worst:.6g} > {atol:.6g} (diff: {path})")


def assert_reasonable_image(img: np.ndarray, *, min_colors: int = 16) -> None:
    """Not all black, not one flat colour: the image shows something."""
    rgb = np.asarray(img)[..., :3]
    assert rgb.max() > rgb.min(), "image is one flat colour"
    n = len(np.unique(rgb.reshape(-1, 3), axis=0))
    assert n >= min_colors, f"image has only {n} distinct colours"
