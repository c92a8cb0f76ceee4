"""A frame kept on the GPU: display textures for a GUI, raw values read only when asked.

:class:`DisplayFrame` is what ``Workbench.render(display=True)`` returns. Its ``display``
textures (RGBA8, one per view and ``final``) are drawn as they are; the picked pixel's exact
values come from 1x1 reads of the kept passes (:meth:`DisplayFrame.texel`), and the whole
raw arrays (``final``, ``views``) are read on first use, so code written for
:class:`~shaderbench.render.renderer.Frame` works on it too. The kept passes are drawn over
by the next display frame: reading an older frame then raises ``RenderError``.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields

import numpy as np

from shaderbench.core.errors import RenderError
from shaderbench.render.renderer import PassTargets
from shaderbench.render.viewpass import DisplayView

__all__ = ["DisplayFrame"]


class _KeptViews(Mapping[str, np.ndarray]):
    """The raw views of a display frame, each read from the GPU on first use."""

    def __init__(self, frame: DisplayFrame):
        self._frame = frame
        self._read: dict[str, np.ndarray] = {}

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "final" or name not in self._frame.sources:
            raise KeyError(name)
        held = self._read.get(name)
        if held is None:
            targets, location = self._frame.sources[name]
            held = self._read[name] = targets.read(location)
        return held

    def __contains__(self, name: object) -> bool:
        # Mapping's own __contains__ would look the item up: read the whole view back
        return name != "final" and name in self._frame.sources

    def __iter__(self) -> Iterator[str]:
        return (n for n in self._frame.sources if n != "final")

    def __len__(self) -> int:
        return sum(1 for n in self._frame.sources if n != "final")


@dataclass
class DisplayFrame:
    """One frame left on the GPU.

    size : (width, height)
    display : name -> :class:`DisplayView` (``final`` and each view): RGBA8 textures and
        what their mappings did
    sources : name -> (pass, location) where the raw values are (no ``final`` when it was
        drawn straight into 8 bits: ``Workbench.render(raw_final=False)``)
    shown : view name -> (value channels, display size or None): how it was mapped
    render_s, passes, pass_s : as :class:`Frame` (the display passes included)
    overlays : whether the views' displays show the NaN/Inf/negative overlays
    shaded : (width, height) the views were drawn at when smaller than the image (a GUI's
        drag, their thumbnails' size: their raw values and texels are of that grid), None
        when at the image's size
    request : (views, display sizes) the frame was rendered for
    """

    size: tuple[int, int]
    display: dict[str, DisplayView] = field(default_factory=dict)
    sources: dict[str, tuple[PassTargets, int]] = field(default_factory=dict)
    shown: dict[str, tuple[int, tuple[int, int] | None]] = field(default_factory=dict)
    render_s: float = 0.0
    passes: int = 1
    pass_s: list[float] = field(default_factory=list)
    overlays: bool = True
    shaded: tuple[int, int] | None = None
    request: tuple[tuple[str, ...], dict[str, tuple[int, int]]] = ((), {})
    _final: np.ndarray | None = None
    _views: _KeptViews | None = None

    @property
    def final(self) -> np.ndarray:
        """(H, W, 4) float32, the program's output, read back on first use."""
        if self._final is None:
            targets, location = self._source("final")
            self._final = targets.read(location)
        return self._final

    @property
    def views(self) -> Mapping[str, np.ndarray]:
        """name -> (H, W, 4) float32 raw view values, each read back on first use."""
        if self._views is None:
            self._views = _KeptViews(self)
        return self._views

    @property
    def rgba8(self) -> np.ndarray:
        """The final image as (H, W, 4) uint8 (``to_rgba8`` on the GPU), read back."""
        return self.display["final"].pixels

    def texel(self, name: str, x: int, y: int) -> np.ndarray:
        """The raw (4,) float32 of view ``name`` (or ``final``) at (x, y) from the top-left:
        a 1x1 read of the kept pass (of a view shaded smaller, the texel of its grid that
        covers (x, y))."""
        targets, location = self._source(name)
        (w, h), (tw, th) = self.size, targets.size
        if (tw, th) != (w, h):
            if not (0 <= x < w and 0 <= y < h):  # named at the image's size, not the grid's
                raise RenderError(f"pixel ({x}, {y}) is outside the {w}x{h} image")
            x, y = x * tw // w, y * th // h
        return targets.read_texel(location, x, y)

    def adopt(self, other: DisplayFrame) -> None:
        """Become ``other`` (a frame drawn again in its place: a GUI holds this one)."""
        for f in fields(self):
            setattr(self, f.name, getattr(other, f.name))
        self._final = self._views = None

    def _source(self, name: str) -> tuple[PassTargets, int]:
        held = self.sources.get(name)
        if held is None and name == "final" and "final" in self.display:
            raise RenderError(
                "this frame's final image was drawn into 8 bits for a file (raw_final=False):"
                " it has no float values to read"
            )
        if held is None:
            raise KeyError(name)
        return held
