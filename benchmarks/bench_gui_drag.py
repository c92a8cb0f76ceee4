"""Frame time of the real workbench window while a uniform slider is dragged.

``python benchmarks/bench_gui_drag.py [--frames 60] [--project DIR]``

Opens the window ``shaderbench open`` opens (``build_runner_params``) on a private Xvfb and
drives it with the ImGui test engine: the mouse grabs the ``u_kd`` slider and moves a few
pixels every frame, for ``--frames`` frames that each show a new render, first with the
Views window showing every view, then with the Views window hidden (only the final image).
The mouse moves in every frame, as a hand drags, so every frame renders the value the
previous one set; a phase's time is the wall clock over its frames divided by their number:
everything a user waits for (the render, the views' display, ImGui, the swap).

Prints both ms/frame, the views rendered, where each phase's frame goes (the app's update:
the render, the views' display and the upload, in ``pre_new_frame``; the panels; ImGui's draw
of the window and the swap, from ``before_imgui_render`` to ``after_swap``), and as the last
line ``ratio R`` (all views / final only). Goal (issue 16): R <= 1.5.

On llvmpipe under Xvfb, ImGui's draw of the window costs about the same in both phases and
grows with the window's pixels (``--window 800x500`` shows it): software rasterization of
the panels, not the workbench's work.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, ClassVar

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SLIDER = "**/##u_kd"
VIEWS_WINDOW = "Views"


def wait_for(ctx: Any, condition: Any, what: str, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise RuntimeError(f"timed out waiting for {what}")
        ctx.yield_()


class FrameClock:
    """Timestamps from hello_imgui's callbacks: where each frame's time goes."""

    PARTS: ClassVar[dict[str, str]] = {
        "update": "the app's update (render, views' display, upload)",
        "panels": "the panels (ImGui widgets)",
        "draw": "ImGui's draw of the window and the swap",
    }

    def __init__(self) -> None:
        self.marks: list[tuple[str, float]] = []

    def hook(self, callbacks: Any) -> None:
        pre = callbacks.pre_new_frame

        def pre_new_frame() -> None:
            self.marks.append(("frame", time.perf_counter()))
            pre()
            self.marks.append(("updated", time.perf_counter()))

        callbacks.pre_new_frame = pre_new_frame
        callbacks.before_imgui_render = lambda: self.marks.append(("panels", time.perf_counter()))
        callbacks.after_swap = lambda: self.marks.append(("swapped", time.perf_counter()))

    def split(self, start: float, end: float) -> dict[str, float]:
        """Median milliseconds of each part over the frames between ``start`` and ``end``."""
        parts: dict[str, list[float]] = {k: [] for k in self.PARTS}
        last: dict[str, float] = {}
        for kind, t in self.marks:
            if not start <= t <= end:
                continue
            if kind == "updated" and "frame" in last:
                parts["update"].append(t - last["frame"])
            elif kind == "panels" and "updated" in last:
                parts["panels"].append(t - last["updated"])
            elif kind == "swapped" and "panels" in last:
                parts["draw"].append(t - last["panels"])
            last[kind] = t
        return {k: statistics.median(v) * 1000.0 if v else 0.0 for k, v in parts.items()}


def set_views_visible(visible: bool) -> None:
    from imgui_bundle import hello_imgui

    for w in hello_imgui.get_runner_params().docking_params.dockable_windows:
        if w.label == VIEWS_WINDOW:
            w.is_visible = visible
            return
    raise RuntimeError("no Views window in the layout")


Result = tuple[float, int, int, set[str], float, float]


def drag(ctx: Any, state: Any, frames: int) -> Result:
    """Drag the slider, moving every frame; (seconds, frames, renders, views rendered,
    median milliseconds of the render itself, when it started)."""
    from imgui_bundle import imgui

    info = ctx.item_info(SLIDER)
    rect = info.rect_full
    x0, x1 = rect.min.x + 8.0, rect.max.x - 8.0
    y = (rect.min.y + rect.max.y) / 2.0
    x = x0 + (x1 - x0) * 0.3
    ctx.mouse_move_to_pos((x, y))
    ctx.mouse_down(0)
    ctx.yield_(3)
    views: set[str] = set()
    renders = state.frame_id
    state.perf.render_ms.clear()
    first = imgui.get_frame_count()
    start = time.perf_counter()
    ends = [x1, x0]
    while imgui.get_frame_count() - first < frames:
        # at the test engine's normal speed the mouse glides: it moves in every frame, as a
        # hand drags, so every frame shows the value the previous one set
        ctx.mouse_move_to_pos((ends[0], y))
        ends.reverse()
        views |= set(state.frame.views)
    took = time.perf_counter() - start
    frames = imgui.get_frame_count() - first
    renders = state.frame_id - renders
    render_ms = statistics.median(state.perf.render_ms) if state.perf.render_ms else 0.0
    ctx.mouse_up(0)
    ctx.yield_(2)
    return took, frames, renders, views, render_ms, start


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--project", type=Path, default=ROOT / "projects" / "phong_sphere")
    ap.add_argument("--window", default="1600x1000", help="window size, WxH")
    args = ap.parse_args(argv)
    window = tuple(int(v) for v in args.window.lower().split("x"))
    from imgui_bundle.immapp import testing

    from shaderbench.frontends.gui.app import build_runner_params
    from shaderbench.frontends.gui.state import AppState
    from shaderbench.frontends.gui.xvfb import VirtualDisplay

    tmp = Path(tempfile.mkdtemp(prefix="sb-gui-drag-"))
    project = tmp / args.project.name
    shutil.copytree(args.project, project)
    results: dict[str, Result] = {}
    clock = FrameClock()
    errors: list[BaseException] = []

    def body(ctx: Any, state: AppState) -> None:
        from imgui_bundle import hello_imgui, imgui

        io = imgui.test_engine.get_io(hello_imgui.get_imgui_test_engine())
        io.config_watchdog_warning = io.config_watchdog_kill_test = 3600.0  # a loaded machine
        io.config_watchdog_kill_app = 3600.0
        io.mouse_speed = 120.0  # pixels per second: a slow drag, many frames per sweep
        try:
            wait_for(ctx, lambda: state.frame is not None and len(state.frame.views) > 1, "views")
            ctx.set_ref("Uniforms")
            results["all"] = drag(ctx, state, args.frames)
            set_views_visible(False)
            wait_for(ctx, lambda: not state.frame.views, "a frame without views")
            ctx.set_ref("Uniforms")
            results["final"] = drag(ctx, state, args.frames)
        except BaseException as exc:  # reported after the window closed
            errors.append(exc)

    with VirtualDisplay(window, set_env=True):
        state = AppState(project)
        params, addons = build_runner_params(state, window_size=window, fps_max=0.0)
        params.fps_idling.enable_idling = False
        clock.hook(params.callbacks)
        testing.run(
            test_function=lambda ctx: body(ctx, state),
            runner_params=params,
            add_ons_params=addons,
            run_speed=testing.TestRunSpeed.normal,
        )
    shutil.rmtree(tmp, ignore_errors=True)
    if errors:
        raise errors[0]
    (t_all, n_all, r_all, views, q_all, s_all) = results["all"]
    (t_fin, n_fin, r_fin, _, q_fin, s_fin) = results["final"]
    for what, renders, frames in (("all views", r_all, n_all), ("final only", r_fin, n_fin)):
        if renders < frames // 2:
            print(f"  note: {what}: only {renders} renders in {frames} frames")
    ms_all, ms_fin = t_all / n_all * 1000.0, t_fin / n_fin * 1000.0
    print(f"GUI slider drag, {args.project.name}, window {window[0]}x{window[1]} on Xvfb")
    print(
        f"  all views ({len(views) + 1}: final, {', '.join(sorted(views))}): "
        f"{ms_all:.1f} ms/frame over {n_all} frames ({r_all} renders; the render and its "
        f"display {q_all:.1f} ms median)"
    )
    print(
        f"  final only: {ms_fin:.1f} ms/frame over {n_fin} frames ({r_fin} renders; the "
        f"render and its display {q_fin:.1f} ms median)"
    )
    split_all, split_fin = clock.split(s_all, s_all + t_all), clock.split(s_fin, s_fin + t_fin)
    print("  median ms per frame: all views | final only")
    for key, what in FrameClock.PARTS.items():
        print(f"    {what}: {split_all[key]:.1f} | {split_fin[key]:.1f}")
    verdict = "ok" if ms_all <= 1.5 * ms_fin else "NOT MET"
    print(f"  goal: all views <= 1.5x final only: {verdict}")
    print(f"ratio {ms_all / ms_fin:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
