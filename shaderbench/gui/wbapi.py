"""The parts of the Workbench API the GUI uses that are still being added, in one place.

Each function uses the Workbench's own method when it has it and otherwise does the most
that the current API allows (final image only, no per-statement values, ...), so the GUI
works at every step of the Workbench's growth. Views, inspection, watching and compiling
unsaved text are in the Workbench now; a model-transform setter is still to come.
No GL and no GLSL logic lives here.
"""

from __future__ import annotations

import dataclasses
import inspect as _inspect
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from shaderbench.errors import ShaderbenchError

if TYPE_CHECKING:
    from shaderbench.project import ModelTransform
    from shaderbench.render.renderer import Frame
    from shaderbench.workbench import ReloadReport, Workbench

__all__ = [
    "FINAL",
    "FileWatch",
    "ProbeRow",
    "ViewInfo",
    "compile_buffers",
    "display_view",
    "has_views",
    "inspect_pixel",
    "render",
    "set_model_transform",
    "supports_buffer_compile",
    "supports_inspect",
    "view_names",
    "view_value",
]

#: The name of the shader's own output among the views.
FINAL = "final"


def _accepts(func: Callable[..., Any], name: str) -> bool:
    try:
        params = _inspect.signature(func).parameters
    except (TypeError, ValueError):
        return False
    return name in params or any(p.kind is p.VAR_KEYWORD for p in params.values())


# -- views ------------------------------------------------------------------------------------
def has_views(wb: Workbench) -> bool:
    """True when the Workbench renders instrumented views (``render(views=...)``)."""
    return hasattr(wb, "views") and _accepts(wb.render, "views")


def view_names(wb: Workbench) -> list[str]:
    """``final`` and then every view the Workbench offers, in source order."""
    if not has_views(wb):
        return [FINAL]
    try:
        names = [str(n) for n in wb.view_names()]
    except ShaderbenchError:  # no program yet: no views to list
        names = []
    return [FINAL, *[n for n in names if n != FINAL]]


def render(wb: Workbench, views: Sequence[str]) -> Frame:
    """Render the final image and the requested views (only those: the rest is not
    instrumented at all). Views the program no longer has are left out."""
    if not has_views(wb):
        return wb.render()
    known = set(view_names(wb))
    return wb.render(views=[v for v in views if v != FINAL and v in known])


@dataclass(frozen=True)
class ViewInfo:
    """How a view is shown: the display ``mapping`` used, the value ``range`` it maps, and
    how many pixels are NaN, Inf, negative or not reached."""

    mapping: str
    range: tuple[float, float] | None
    nan: int = 0
    inf: int = 0
    negative: int = 0
    not_reached: int = 0

    def label(self) -> str:
        if self.range is None:
            return self.mapping
        lo, hi = self.range
        return f"{self.mapping} [{lo:.3g}, {hi:.3g}]"

    def problems(self) -> str:
        """``2 NaN, 10 negative`` (empty when there are none)."""
        parts = [f"{n} {what}" for n, what in ((self.nan, "NaN"), (self.inf, "Inf"))]
        parts += [f"{self.negative} negative"] if self.mapping != "signed" else []
        parts += [f"{self.not_reached} not reached"]
        return ", ".join(p for p in parts if not p.startswith("0 "))


def display_view(
    wb: Workbench, name: str, frame: Frame, *, overlays: bool = True
) -> tuple[np.ndarray, ViewInfo]:
    """The view as ``(H, W, 4) uint8`` for display (mapped, with NaN/Inf/negative overlays)
    and how it was mapped. ``final`` is shown as rendered (what ``shaderbench render``
    writes), so the viewport matches the headless image exactly."""
    if name == FINAL or not has_views(wb):
        return frame.rgba8, ViewInfo("rgb", (0.0, 1.0))
    mapped = wb.display_view(name, frame, overlays=overlays)
    rng = mapped.range
    info = ViewInfo(
        str(mapped.mapping),
        None if rng is None else (float(rng[0]), float(rng[1])),
        int(mapped.nan),
        int(mapped.inf),
        int(mapped.negative),
        int(mapped.not_reached),
    )
    return np.asarray(mapped.pixels), info


def view_value(
    wb: Workbench, name: str, frame: Frame, x: int, y: int
) -> tuple[float | int | bool, ...] | None:
    """The exact value of a view at pixel (x, y) (top-left origin), decoded by the view's
    GLSL type; None where the statement never ran."""
    image = frame.final if name == FINAL else frame.views.get(name)
    if image is None or not (0 <= y < image.shape[0] and 0 <= x < image.shape[1]):
        return None
    if name == FINAL or not has_views(wb):
        return tuple(float(c) for c in image[y, x])
    if hasattr(wb, "view_value"):
        return wb.view_value(name, frame, x, y)  # type: ignore[attr-defined]
    from shaderbench.display import decode_value

    return decode_value(image[y, x], wb.view(name).glsl_type)


# -- pixel inspector ----------------------------------------------------------------------------
@dataclass(frozen=True)
class ProbeRow:
    """One instrumented statement's value at the inspected pixel."""

    file: Path | None
    line: int | None
    variable: str
    type: str
    value: tuple[float | int | bool, ...] | None  # None: the statement did not run here
    text: str = ""

    @staticmethod
    def from_any(row: Any) -> ProbeRow:
        """From the Workbench's :class:`~shaderbench.workbench.InspectRow` (or a dict)."""

        def get(key: str, default: Any = None) -> Any:
            if isinstance(row, Mapping):
                return row.get(key, default)
            return getattr(row, key, default)

        file = get("file")
        line = get("line")
        value = get("value")
        return ProbeRow(
            Path(file) if file is not None else None,
            int(line) if line is not None else None,
            str(get("variable", "?")),
            str(get("glsl_type", get("type", ""))),
            None if value is None else tuple(value),
            str(get("text", get("statement", ""))),
        )


def supports_inspect(wb: Workbench) -> bool:
    return hasattr(wb, "inspect")


def inspect_pixel(wb: Workbench, x: int, y: int) -> list[ProbeRow] | None:
    """Every instrumented statement's value at (x, y), in source order, then the final
    output; None when the Workbench cannot inspect."""
    if not supports_inspect(wb):
        return None
    return [ProbeRow.from_any(r) for r in wb.inspect(x, y)]


# -- compile ------------------------------------------------------------------------------------
def supports_buffer_compile(wb: Workbench) -> bool:
    """True when the Workbench compiles unsaved editor text (``compile(read=...)``)."""
    return _accepts(wb.compile, "read") or _accepts(wb.compile, "buffers")


def compile_buffers(wb: Workbench, buffers: Mapping[Path, str]) -> bool:
    """Compile with ``buffers`` (path -> unsaved text) in place of those files' contents."""
    texts = {Path(p).resolve(): t for p, t in buffers.items()}
    if _accepts(wb.compile, "read"):

        def read(path: Path) -> str:
            text = texts.get(Path(path).resolve())
            return text if text is not None else Path(path).read_text(encoding="utf-8")

        return bool(wb.compile(read=read))  # type: ignore[call-arg]
    if _accepts(wb.compile, "buffers"):
        return bool(wb.compile(buffers=texts))  # type: ignore[call-arg]
    raise NotImplementedError("this Workbench cannot compile unsaved text")


# -- model transform ----------------------------------------------------------------------------
def set_model_transform(wb: Workbench, transform: ModelTransform) -> None:
    """Change the model transform for this session (the manifest file is not touched)."""
    if hasattr(wb, "set_model_transform"):
        wb.set_model_transform(transform)  # type: ignore[attr-defined]
        return
    # Until the Workbench has a setter: the session's manifest is a frozen dataclass that
    # the Workbench reads on every render, so a replaced copy is the override.
    wb.manifest = dataclasses.replace(wb.manifest, model=transform)
    wb.generation += 1


# -- file changes -------------------------------------------------------------------------------
class FileWatch:
    """Drains file changes on the GL thread and applies them through the Workbench.

    Uses the Workbench's own watcher (``wb.watch(on_change)`` / ``wb.poll()``) when it has
    one; otherwise runs a :class:`~shaderbench.watch.ProjectWatcher` over
    ``wb.watched_files`` itself and applies changes with ``wb.reload``. ``wake`` is called
    on the watcher's thread when something changed (it must be thread-safe: the GUI passes
    ``hello_imgui.request_refresh``).
    """

    def __init__(self, wb: Workbench, wake: Callable[[], None] | None = None):
        self.wb = wb
        self._own: Any = None
        if hasattr(wb, "watch") and hasattr(wb, "poll"):
            wb.watch(on_change=wake)  # type: ignore[attr-defined]
        else:
            from shaderbench.watch import ProjectWatcher

            self._own = ProjectWatcher(sorted(wb.watched_files), on_change=wake)
            self._own.start()

    def poll(self) -> ReloadReport | None:
        """Apply the settled changes; the report of what was reloaded, or None."""
        if self._own is None:
            return self.wb.poll()  # type: ignore[attr-defined]
        changed = self._own.poll()
        if not changed:
            return None
        report = self.wb.reload(changed)
        self._own.watch(sorted(self.wb.watched_files))  # includes may have changed
        return report

    def pending(self) -> bool:
        """True while changes were seen but are not settled yet (keep polling soon)."""
        if self._own is not None:
            delay = self._own.pending_delay()
        elif hasattr(self.wb, "pending_change_delay"):
            delay = self.wb.pending_change_delay()  # type: ignore[attr-defined]
        else:
            return False
        return delay is not None and math.isfinite(delay)

    def close(self) -> None:
        if self._own is not None:
            self._own.stop()
            self._own = None
        elif hasattr(self.wb, "stop_watching"):
            self.wb.stop_watching()  # type: ignore[attr-defined]
