"""``shaderbench open``: the workbench window (hello_imgui docking app) around one Workbench.

:func:`run_gui` is what the CLI calls. :func:`build_runner_params` builds the whole app
around an :class:`~shaderbench.frontends.gui.state.AppState` without running it, so tests and
``scripts/gui_screenshot.py`` drive the very same window with the ImGui test engine.

GL: hello_imgui creates the window's OpenGL context; ``post_init`` wraps it
(``render.context.wrap_current_context``) for the Workbench (which renders offscreen) and
the texture cache (``render.resources.TextureCache``); ``before_exit`` frees both while the
context still exists. No module of ``gui/`` makes a GL call itself.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shaderbench.core.errors import ContextError, NoDisplayError

if TYPE_CHECKING:
    from imgui_bundle import hello_imgui, immapp

    from shaderbench.frontends.gui.state import AppState

__all__ = ["NoDisplayError", "build_runner_params", "display_problem", "run_gui"]

WINDOW_TITLE = "shaderbench"
DIAGNOSTICS = "Diagnostics"
INSPECTOR = "Inspector"  # raised by update.py when a pixel is picked
UNSAVED_POPUP = "Unsaved edits"

_HEADLESS_HINT = (
    "Without a display, use `shaderbench render PROJECT -o out.png` for one image (add "
    "--views for every term) or `shaderbench watch PROJECT -o DIR` to re-render on every "
    "save; or run the workbench under a virtual display: `xvfb-run shaderbench open PROJECT`."
)


def display_problem(environ: Mapping[str, str] | None = None) -> str | None:
    """Why no window can be opened here, or None when a display seems available.

    On Linux (and other X11/Wayland systems) a window needs ``$DISPLAY`` or
    ``$WAYLAND_DISPLAY``; Windows and macOS always have a display session.
    """
    env = os.environ if environ is None else environ
    if sys.platform.startswith(("win", "darwin")):
        return None
    if env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"):
        return None
    return "shaderbench open needs a display, and neither $DISPLAY nor $WAYLAND_DISPLAY is set."


def run_gui(
    project: Path | str,
    *,
    mesh: str | Path | None = None,
    mesh_up: str | None = None,
    size: tuple[int, int] | None = None,
    uniforms: Mapping[str, Any] | None = None,
    window_size: tuple[int, int] = (1600, 1000),
    fps_idle: float = 0.5,
) -> int:
    """Open the workbench window on ``project`` and return the exit code (0) when closed.

    Raises :class:`NoDisplayError` (a :class:`~shaderbench.core.errors.ContextError`, so the CLI
    prints it) with a pointer to ``render`` and ``watch`` when no window can be opened, and
    :class:`~shaderbench.core.errors.ProjectError` for a project that does not load.
    """
    problem = display_problem()
    if problem is not None:
        raise NoDisplayError(f"{problem} {_HEADLESS_HINT}")
    from shaderbench.project import load_manifest

    load_manifest(Path(project))  # a bad project fails here, before any window opens

    try:
        from imgui_bundle import immapp
    except ImportError as exc:
        raise ContextError(
            f"the workbench window needs imgui-bundle ({exc}): pip install imgui-bundle "
            f"(wheels exist for Python 3.11 and newer). {_HEADLESS_HINT}"
        ) from None

    from shaderbench.frontends.gui.state import AppState

    state = AppState(
        Path(project),
        mesh=mesh,
        mesh_up=mesh_up,
        size=size,
        uniforms=dict(uniforms or {}),
        fps_idle=fps_idle,
    )
    params, addons = build_runner_params(state, window_size=window_size, persist_layout=True)
    try:
        immapp.run(params, addons)
    except RuntimeError as exc:
        if not state.started:  # the window or its GL context could not be made
            raise NoDisplayError(f"cannot open a window: {exc}. {_HEADLESS_HINT}") from None
        raise
    return 0


def build_runner_params(
    state: AppState,
    *,
    window_size: tuple[int, int] = (1600, 1000),
    persist_layout: bool = False,
    fps_max: float = 60.0,
) -> tuple[hello_imgui.RunnerParams, immapp.AddOnsParams]:
    """The complete app (callbacks, docking layout, theme, idling) around ``state``.

    ``persist_layout`` keeps the user's window layout in the user config folder (off for
    tests and screenshots, which must start from the default layout).
    """
    from imgui_bundle import hello_imgui, immapp

    p = hello_imgui.RunnerParams()
    p.app_window_params.window_title = WINDOW_TITLE
    p.app_window_params.window_geometry.size = window_size
    p.app_window_params.restore_previous_geometry = persist_layout
    # No multisampled window: hello_imgui asks for 8x MSAA by default, which Dear ImGui does
    # not need (its shapes carry their own anti-aliased edges; text and images are textured
    # quads). On a software rasteriser (llvmpipe) it doubles every frame: 1600x1000 under
    # Xvfb, ~35 ms of ImGui's draw and swap with 8 samples, ~11 ms without; screenshots of
    # the two differ only on the edges of the small pixel-marker circles.
    p.renderer_backend_options.open_gl_options.anti_aliasing_samples = 0

    p.imgui_window_params.default_imgui_window_type = (
        hello_imgui.DefaultImGuiWindowType.provide_full_screen_dock_space
    )
    p.imgui_window_params.show_menu_bar = True
    p.imgui_window_params.show_menu_app = False
    p.imgui_window_params.show_menu_view = False  # drawn by _show_menus, after File
    p.imgui_window_params.show_status_bar = True
    p.imgui_window_params.show_status_fps = False
    p.imgui_window_params.remember_theme = False
    p.imgui_window_params.tweaked_theme.theme = hello_imgui.ImGuiTheme_.darcula_darker
    p.imgui_window_params.tweaked_theme.tweaks.rounding = 3.0

    p.docking_params = _layout(state)

    if persist_layout:
        p.ini_folder_type = hello_imgui.IniFolderType.app_user_config_folder
        p.ini_filename = "shaderbench/workbench.ini"
    else:
        p.ini_disable = True

    # Idle at about 1 fps when nothing happens; a file change wakes the app at once
    # (the Workbench's watcher calls hello_imgui.request_refresh from its thread).
    p.fps_idling.fps_idle = state.fps_idle
    p.fps_idling.enable_idling = True
    p.fps_idling.fps_max = fps_max

    cb = p.callbacks
    cb.load_additional_fonts = lambda: _load_fonts(state)
    cb.post_init = lambda: _post_init(state)
    cb.before_exit = lambda: _before_exit(state)
    cb.pre_new_frame = lambda: _pre_new_frame(state)
    cb.show_gui = lambda: _show_gui(state)
    cb.show_menus = lambda: _show_menus(state)
    cb.show_status = lambda: _show_status(state)
    cb.confirm_exit = lambda: _confirm_exit(state)

    addons = immapp.AddOnsParams()
    addons.with_implot = True
    return p, addons


# -- layout ---------------------------------------------------------------------------------
def _layout(state: AppState) -> hello_imgui.DockingParams:
    """Editor left (diagnostics under it); viewport and views right; panels below them.

    ::

        ┌──────────────┬────────────┬─────────────────────┐
        │ Editor       │ Viewport   │ Views               │
        │              │            │                     │
        │              ├────────┬───┴───────┬─────────────┤
        ├──────────────┤Uniforms│ Inspector │ Debugger    │
        │ Diagnostics  │        │ Perform.. │             │
        └──────────────┴────────┴───────────┴─────────────┘

    The Diagnostics stay in view under the editor (no tab to raise, so typing never loses
    the focus to them); the Inspector, then the Debugger (the pixel's trace), come to the
    front when a pixel is picked.
    """
    from imgui_bundle import hello_imgui, imgui

    from shaderbench.frontends.gui.debugger_panel import DEBUGGER, draw_debugger
    from shaderbench.frontends.gui.diagnostics_panel import draw_diagnostics
    from shaderbench.frontends.gui.editor import draw_editor
    from shaderbench.frontends.gui.inspector import draw_inspector
    from shaderbench.frontends.gui.perf_panel import draw_perf
    from shaderbench.frontends.gui.uniforms_panel import draw_uniforms
    from shaderbench.frontends.gui.viewport import draw_viewport
    from shaderbench.frontends.gui.views_panel import draw_views

    def split(initial: str, new: str, direction: Any, ratio: float) -> hello_imgui.DockingSplit:
        s = hello_imgui.DockingSplit()
        s.initial_dock, s.new_dock, s.direction, s.ratio = initial, new, direction, ratio
        return s

    splits = [
        split("MainDockSpace", "EditorSpace", imgui.Dir.left, 0.40),
        split("EditorSpace", "DiagnosticsSpace", imgui.Dir.down, 0.22),
        split("MainDockSpace", "PanelSpace", imgui.Dir.down, 0.40),
        split("MainDockSpace", "ViewsSpace", imgui.Dir.right, 0.45),
        split("PanelSpace", "InspectorSpace", imgui.Dir.right, 0.70),
        split("InspectorSpace", "DebuggerSpace", imgui.Dir.right, 0.55),
    ]

    def window(label: str, space: str, gui: Any, **kw: Any) -> hello_imgui.DockableWindow:
        w = hello_imgui.DockableWindow()
        w.label, w.dock_space_name = label, space
        flags = kw.get("flags", 0)

        def gui_function() -> None:
            _skip_docked_background(label, flags)
            gui(state)

        w.gui_function = gui_function
        w.can_be_closed = kw.get("can_be_closed", True)
        w.imgui_window_flags = flags
        return w

    no_scroll = imgui.WindowFlags_.no_scrollbar | imgui.WindowFlags_.no_scroll_with_mouse
    docking = hello_imgui.DockingParams()
    docking.docking_splits = splits
    docking.dockable_windows = [
        window("Editor", "EditorSpace", draw_editor, can_be_closed=False),
        window(DIAGNOSTICS, "DiagnosticsSpace", draw_diagnostics),
        window("Viewport", "MainDockSpace", draw_viewport, can_be_closed=False, flags=no_scroll),
        window("Views", "ViewsSpace", draw_views, flags=no_scroll),
        window("Uniforms", "PanelSpace", draw_uniforms),
        window(INSPECTOR, "InspectorSpace", draw_inspector),
        window(DEBUGGER, "DebuggerSpace", draw_debugger),
        window("Performance", "InspectorSpace", draw_perf),
    ]
    docking.layout_condition = hello_imgui.DockingLayoutCondition.first_use_ever
    # No pass-through central node: with it, the dock space paints its background around
    # the central node every frame (a near full-screen fill, costly on software GL).
    docking.main_dock_space_node_flags = imgui.DockNodeFlags_.none
    return docking


def _skip_docked_background(label: str, flags: int) -> None:
    """Docked windows draw no background of their own: the window's clear colour (the
    theme's window background, see :func:`_match_clear_color`) shows through.

    The docked windows tile the whole window, so their backgrounds are one full-screen
    fill per frame; on a software renderer (Mesa llvmpipe under Xvfb) that fill is about a
    third of an idle frame's cost. Floating windows keep their background.
    """
    from imgui_bundle import hello_imgui, imgui

    wanted = flags | (imgui.WindowFlags_.no_background if imgui.is_window_docked() else 0)
    w = hello_imgui.get_runner_params().docking_params.dockable_window_of_name(label)
    if w is not None and w.imgui_window_flags != wanted:
        w.imgui_window_flags = wanted  # applies from the next frame


def _match_clear_color() -> None:
    """Clear the window with the theme's (opaque) window background colour."""
    from imgui_bundle import hello_imgui, imgui

    c = imgui.get_style().color_(imgui.Col_.window_bg)
    params = hello_imgui.get_runner_params().imgui_window_params
    bg = params.background_color
    if (bg.x, bg.y, bg.z, bg.w) != (c.x, c.y, c.z, 1.0):
        params.background_color = imgui.ImVec4(c.x, c.y, c.z, 1.0)


# -- callbacks ------------------------------------------------------------------------------
def _load_fonts(state: AppState) -> None:
    from imgui_bundle import hello_imgui

    hello_imgui.load_font_ttf_with_font_awesome_icons("fonts/DroidSans.ttf", 16.0)
    state.code_font = hello_imgui.load_font("fonts/Inconsolata-Medium.ttf", 16.0)


def _post_init(state: AppState) -> None:
    from imgui_bundle import hello_imgui

    from shaderbench.frontends.gui import recovery_ui
    from shaderbench.frontends.gui.editor import sync_buffers
    from shaderbench.render.context import wrap_current_context
    from shaderbench.render.resources import TextureCache
    from shaderbench.workbench import Workbench

    state.started = True
    state.ctx = wrap_current_context()  # the window's context; hello_imgui owns it
    state.textures = TextureCache(state.ctx)
    wb = Workbench(
        state.project,
        ctx=state.ctx,
        mesh=state.mesh,
        mesh_up=state.mesh_up,
        size=state.size,
        uniforms=state.uniforms,
    )
    state.wb = wb
    wb.specializer.enabled = state.perf.specialize
    wb.compile()
    sync_buffers(state)
    recovery_ui.start(state)  # unsaved edits a crash left are offered back
    try:  # update() drains the changes with wb.poll(); the wake-up is thread-safe
        wb.watch(on_change=hello_imgui.request_refresh)
    except Exception as exc:  # no watcher: saves from the editor still reload
        state.message(f"file watching is off: {exc}", "warning")


def _before_exit(state: AppState) -> None:
    from shaderbench.frontends.gui import recovery_ui

    recovery_ui.finish(state)
    if state.textures is not None:
        state.textures.release()
        state.textures = None
    if state.wb is not None:
        state.wb.close()


def _pre_new_frame(state: AppState) -> None:
    from shaderbench.frontends.gui.update import update

    update(state)


def _show_gui(state: AppState) -> None:
    """Runs inside the full-screen dock space, before the dockable windows."""
    from shaderbench.frontends.gui import recovery_ui
    from shaderbench.frontends.gui.editor import draw_conflict_modal
    from shaderbench.frontends.gui.perf_panel import record_frame_time
    from shaderbench.frontends.gui.views_panel import begin_views_frame

    _match_clear_color()  # follows a theme chosen in the View menu
    record_frame_time(state)
    begin_views_frame(state)
    draw_conflict_modal(state)
    _draw_unsaved_modal(state)
    recovery_ui.draw_modal(state)


def _show_status(state: AppState) -> None:
    import time

    from imgui_bundle import hello_imgui, imgui

    from shaderbench.frontends.gui.views_panel import end_views_frame

    # The status bar is drawn after every dockable window: the views drawn are known now.
    end_views_frame(state)
    wb = state.wb
    if wb is None:
        return
    errors = sum(d.is_error for d in wb.diagnostics)
    if errors:
        imgui.text_colored(imgui.ImVec4(1.0, 0.45, 0.4, 1.0), f"{errors} error(s)")
    else:
        imgui.text_colored(imgui.ImVec4(0.45, 0.85, 0.45, 1.0), "compiled")
    imgui.same_line()
    imgui.text_disabled(f"| {wb.manifest.name} | {state.relative(wb.manifest.path)}")
    _show_mesh_status(wb)
    if state.messages:
        m = state.messages[-1]
        if time.monotonic() - m.at < 8.0:
            imgui.same_line()
            imgui.text(f"| {m.text}")
    params = hello_imgui.get_runner_params()
    imgui.same_line(imgui.get_window_width() - imgui.get_font_size() * 9)
    idle = " idle" if params.fps_idling.is_idling else ""
    imgui.text_disabled(f"{hello_imgui.frame_rate():5.1f} fps{idle}")


def _show_mesh_status(wb: Any) -> None:
    """The mesh file, its parts and how it was stood up (the whole note on hover)."""
    from imgui_bundle import imgui

    mesh = wb.mesh
    if mesh is None or not mesh.orientation_note:
        return
    name, _, why = mesh.orientation_note.partition(": ")
    parts = len(mesh.draw_parts())
    imgui.same_line()
    short = why.split(";")[0].split(" (")[0]  # "Y-up from the file", the rest on hover
    imgui.text_disabled(f"| {name}: {parts} part{'s' if parts != 1 else ''}, {short}")
    imgui.set_item_tooltip(mesh.orientation_note)


def _show_menus(state: AppState) -> None:
    from imgui_bundle import hello_imgui, imgui

    from shaderbench.frontends.gui.editor import save_all, save_buffer
    from shaderbench.frontends.gui.uniforms_panel import save_uniforms

    if imgui.begin_menu("File"):
        buf = state.buffers.get(state.active_file) if state.active_file else None
        if imgui.menu_item_simple("Save", "Ctrl+S", enabled=buf is not None and buf.dirty):
            assert buf is not None
            save_buffer(state, buf)
        if imgui.menu_item_simple("Save all", enabled=any(b.dirty for b in state.buffers.values())):
            save_all(state)
        if imgui.menu_item_simple("Save uniforms to project", enabled=state.wb is not None):
            save_uniforms(state)
        imgui.separator()
        if imgui.menu_item_simple("Reload project", enabled=state.wb is not None):
            from shaderbench.frontends.gui.editor import after_reload

            assert state.wb is not None
            after_reload(state, state.wb.reload(None))
        imgui.separator()
        if imgui.menu_item_simple("Quit"):
            if _confirm_exit(state):
                hello_imgui.get_runner_params().app_shall_exit = True
        imgui.end_menu()
    hello_imgui.show_view_menu(hello_imgui.get_runner_params())


def _confirm_exit(state: AppState) -> bool:
    """Closing the window with unsaved edits asks first (a modal, drawn by show_gui)."""
    if any(b.dirty for b in state.buffers.values()):
        state.confirm_quit = True
        return False
    return True


def _draw_unsaved_modal(state: AppState) -> None:
    from imgui_bundle import hello_imgui, imgui

    from shaderbench.frontends.gui.editor import save_all

    if not state.confirm_quit:
        return
    if not imgui.is_popup_open(UNSAVED_POPUP):
        imgui.open_popup(UNSAVED_POPUP)
    opened, _ = imgui.begin_popup_modal(UNSAVED_POPUP, None, imgui.WindowFlags_.always_auto_resize)
    if not opened:
        return
    names = ", ".join(b.label for b in state.buffers.values() if b.dirty)
    imgui.text(f"Unsaved edits in {names}.")
    quit_now = False
    if imgui.button("Save all and quit"):
        save_all(state)
        quit_now = not any(b.dirty for b in state.buffers.values())
        state.confirm_quit = False
        imgui.close_current_popup()
    imgui.same_line()
    if imgui.button("Quit without saving"):
        quit_now = True
        imgui.close_current_popup()
    imgui.same_line()
    if imgui.button("Cancel"):
        state.confirm_quit = False
        imgui.close_current_popup()
    imgui.end_popup()
    if quit_now:
        hello_imgui.get_runner_params().app_shall_exit = True
