"""The performance panel: GUI frame time, render time per pass, and which views are live."""

from __future__ import annotations

import numpy as np
from imgui_bundle import hello_imgui, imgui, implot

from shaderbench.gui.state import AppState

__all__ = ["draw_perf", "record_frame_time"]


def record_frame_time(state: AppState) -> None:
    """Call once per frame: the time since the previous frame (includes idle sleeps)."""
    dt = imgui.get_io().delta_time
    if dt > 0:
        state.perf.frame_ms.append(dt * 1000.0)


def draw_perf(state: AppState) -> None:
    """The Performance window."""
    perf = state.perf
    params = hello_imgui.get_runner_params()
    idling = params.fps_idling.is_idling
    imgui.text(
        f"GUI {hello_imgui.frame_rate():.1f} fps"
        + (f"  (idle: {params.fps_idling.fps_idle:g} fps)" if idling else "")
    )
    passes = max(1, perf.passes)
    imgui.text(
        f"render {perf.last_render_ms:.1f} ms in {passes} pass(es): "
        f"{perf.last_render_ms / passes:.1f} ms per pass · {perf.renders} render(s)"
    )
    imgui.text_wrapped("live views: " + (", ".join(perf.live_views) or "none"))
    imgui.set_item_tooltip("Only views that are visible are instrumented and rendered")
    height = max(80.0, (imgui.get_content_region_avail().y - imgui.get_style().item_spacing.y) / 2)
    if perf.render_ms and implot.begin_plot("render (ms)##perf", imgui.ImVec2(-1, height)):
        implot.setup_axes("render #", "ms", 0, implot.AxisFlags_.auto_fit)
        ys = np.asarray(perf.render_ms, dtype=np.float64)
        implot.setup_axis_limits(implot.ImAxis_.x1, 0, max(len(ys), 2), implot.Cond_.always)
        implot.plot_line("render", ys)
        implot.plot_line("per pass", ys / passes)
        implot.end_plot()
    if perf.frame_ms and implot.begin_plot("GUI frame (ms)##perf", imgui.ImVec2(-1, height)):
        implot.setup_axes("frame #", "ms", 0, implot.AxisFlags_.auto_fit)
        ys = np.asarray(perf.frame_ms, dtype=np.float64)
        implot.setup_axis_limits(implot.ImAxis_.x1, 0, max(len(ys), 2), implot.Cond_.always)
        implot.plot_line("frame", ys)
        implot.end_plot()
