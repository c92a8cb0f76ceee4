"""The workbench window (``shaderbench open``), driven for real under Xvfb.

Each GUI test opens the actual window (``build_runner_params``, the app ``run_gui``
runs) on a private Xvfb, drives it with the ImGui test engine (mouse, keyboard), and the
app exits when the test function returns. Projects are copied to ``tmp_path`` first.
Waits count frames and have generous deadlines: nothing here depends on the machine's
speed. Pure helpers (no display) are tested at the end.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import os
import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from imagecheck import assert_images_close

ROOT = Path(__file__).resolve().parent.parent
PHONG = ROOT / "projects" / "phong_sphere"
WINDOW = (1600, 1000)
DEADLINE_S = 30.0


# -- fixtures and helpers ---------------------------------------------------------------------
@pytest.fixture(scope="session")
def xvfb_server():
    """A private Xvfb for the session (``Xvfb :N -screen 0 1600x1000x24``, a free N)."""
    pytest.importorskip("imgui_bundle", reason="the GUI needs imgui-bundle")
    from shaderbench.frontends.gui.xvfb import VirtualDisplay, XvfbError

    if not VirtualDisplay.available():
        pytest.skip("Xvfb is not installed (apt-get install xvfb): the GUI tests need it")
    server = VirtualDisplay(WINDOW, set_env=False)
    try:
        server.start()
    except XvfbError as exc:
        pytest.skip(f"cannot start Xvfb: {exc}")
    yield server.display
    server.stop()


@pytest.fixture
def xvfb(xvfb_server, monkeypatch):
    """``$DISPLAY`` is the private Xvfb during one test (and only then)."""
    monkeypatch.setenv("DISPLAY", xvfb_server)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    return xvfb_server


@pytest.fixture
def project(tmp_path: Path) -> Path:
    """A writable copy of projects/phong_sphere."""
    dest = tmp_path / "phong_sphere"
    shutil.copytree(PHONG, dest)
    return dest


@contextlib.contextmanager
def no_current_egl_context():
    """Release this thread's current EGL context (if any) while the window runs, then
    restore it.

    The session's EGL context (conftest's ``gl_context``) stays current on the test thread;
    GLX then refuses to make the window's context current (X error BadAccess, which ends
    the process). ``shaderbench open`` itself never holds another context. A context that
    was destroyed while current (a CLI test's) ends when released: nothing to restore.
    """
    try:
        egl = ctypes.CDLL("libEGL.so.1")
    except OSError:  # no EGL: no EGL context can be current
        yield
        return
    egl.eglGetCurrentDisplay.restype = ctypes.c_void_p
    egl.eglGetCurrentContext.restype = ctypes.c_void_p
    egl.eglGetCurrentSurface.restype = ctypes.c_void_p
    egl.eglGetCurrentSurface.argtypes = [ctypes.c_int]
    egl.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
    egl.eglMakeCurrent.restype = ctypes.c_uint
    display, context = egl.eglGetCurrentDisplay(), egl.eglGetCurrentContext()
    if not display or not context:
        yield
        return
    draw, read = egl.eglGetCurrentSurface(0x3059), egl.eglGetCurrentSurface(0x305A)
    assert egl.eglMakeCurrent(display, None, None, None), "cannot release the EGL context"
    try:
        yield
    finally:
        if not egl.eglMakeCurrent(display, draw, read, context):
            # EGL_BAD_CONTEXT: the context had been destroyed by its owner (a command's
            # Workbench, closed) and stayed alive only while current; unbinding it ended it
            error = egl.eglGetError()
            assert error == 0x3006, f"cannot restore the EGL context (EGL error {error:#x})"


def drive(
    project: Path,
    body: Callable[[Any, Any], None],
    *,
    idle: bool = False,
    **state_kw: Any,
) -> tuple[Any, np.ndarray]:
    """Open the workbench on ``project``, run ``body(ctx, state)`` in the test engine, close.

    Returns the app state and the last frame's screenshot ``(H, W, 3) uint8``. An exception
    (or failed assert) in ``body`` is re-raised here after the window closed.
    """
    from imgui_bundle import hello_imgui
    from imgui_bundle.immapp import testing

    from shaderbench.frontends.gui.app import build_runner_params
    from shaderbench.frontends.gui.state import AppState

    state = AppState(project, **state_kw)
    state.read_back = True  # frame.final is read here, on the test engine's thread
    params, addons = build_runner_params(state, window_size=WINDOW, fps_max=0.0)
    params.fps_idling.enable_idling = idle
    with no_current_egl_context():
        testing.run(
            test_function=lambda ctx: body(ctx, state),
            runner_params=params,
            add_ons_params=addons,
            run_speed=testing.TestRunSpeed.fast,
        )
    return state, np.array(hello_imgui.final_app_window_screenshot())


def wait_for(ctx: Any, condition: Callable[[], Any], what: str, timeout_s: float = DEADLINE_S):
    """Yield frames until ``condition()`` is true (a deadline only against hangs)."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s:.0f} s waiting for {what}")
        ctx.yield_()


def first_frame(ctx: Any, state: Any) -> np.ndarray:
    wait_for(ctx, lambda: state.frame is not None and state.textures.get("final"), "a frame")
    return state.frame.final.copy()


def line_of(path: Path, needle: str) -> int:
    """1-based number of the first line of ``path`` containing ``needle``."""
    for i, line in enumerate(path.read_text().splitlines(), 1):
        if needle in line:
            return i
    raise AssertionError(f"{needle!r} not in {path}")


def headless(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    """Run Python in a fresh process (EGL, no display): the headless reference."""
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    return subprocess.run(
        [sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=120
    )


# -- GUI scenarios ----------------------------------------------------------------------------
@pytest.mark.gui
def test_shininess_slider_changes_the_final_image(xvfb, project):
    seen: dict[str, Any] = {}

    def body(ctx, state):
        seen["before"] = first_frame(ctx, state)
        frame_id = state.frame_id
        ctx.set_ref("Uniforms")
        ctx.item_input_value("**/##u_shininess", 8.0)
        wait_for(ctx, lambda: state.frame_id > frame_id, "a new frame after the slider moved")
        seen["value"] = state.wb.uniform_values()["u_shininess"]
        seen["after"] = state.frame.final.copy()

    drive(project, body)
    before, after = seen["before"], seen["after"]
    assert seen["value"] == pytest.approx(8.0)
    diff = np.abs(after[..., :3] - before[..., :3]).max(axis=-1)
    # A lower exponent widens the highlight: many sphere pixels brighten, by a lot.
    assert diff.max() > 0.2
    assert (diff > 0.02).sum() > 1000
    # The background (no fragment of the sphere) is untouched.
    assert np.array_equal(after[0, 0], before[0, 0])


@pytest.mark.gui
def test_broken_shader_shows_marker_and_keeps_last_good_image(xvfb, project):
    frag = (project / "phong.frag").resolve()
    original = frag.read_text()
    line = line_of(frag, "vec3 N = normalize")
    seen: dict[str, Any] = {}

    def body(ctx, state):
        from imgui_bundle import imgui

        from shaderbench.frontends.gui.state import TextEditor

        seen["before"] = first_frame(ctx, state)
        seen["generation"] = state.wb.generation
        state.goto(frag, line, 5)  # column 5: the start of "vec3"
        wait_for(ctx, lambda: state.pending_goto is None, "the editor to show the line")
        ctx.yield_()
        ctx.key_chars("oops ")
        buf = state.buffers[frag]
        wait_for(ctx, lambda: buf.dirty, "the typed text in the buffer")
        ctx.key_press(imgui.Key.mod_ctrl | imgui.Key.s)
        wait_for(ctx, lambda: any(d.is_error for d in state.wb.diagnostics), "a compile error")
        for _ in range(3):
            ctx.yield_()
        seen["disk_broken"] = frag.read_text()
        seen["errors"] = [d for d in state.wb.diagnostics if d.is_error]
        seen["has_markers"] = buf.editor.has_markers()
        seen["marked_lines"] = {m[2] for m in buf.marked}
        seen["during"] = state.frame.final.copy()
        seen["generation_during"] = state.wb.generation

        # A click on the diagnostic jumps to its line.
        buf.editor.set_cursor(TextEditor.DocPos(0, 0))
        ctx.yield_()
        ctx.item_click("//Diagnostics/**/error##diag0")
        wait_for(ctx, lambda: state.pending_goto is None, "the jump to the error")
        ctx.yield_()
        seen["cursor_line"] = buf.editor.get_main_cursor_position().line + 1

        # Fix it: delete what was typed, save again.
        state.goto(frag, line, 5)
        wait_for(ctx, lambda: state.pending_goto is None, "the editor to show the line")
        ctx.yield_()
        ctx.key_press(imgui.Key.delete, 5)
        ctx.key_press(imgui.Key.mod_ctrl | imgui.Key.s)
        wait_for(ctx, lambda: not state.wb.diagnostics, "a clean compile")
        ctx.yield_()
        seen["disk_fixed"] = frag.read_text()
        seen["has_markers_fixed"] = buf.editor.has_markers()
        seen["fixed"] = state.frame.final.copy()

    drive(project, body)
    assert "oops vec3 N" in seen["disk_broken"]
    assert seen["errors"] and seen["errors"][0].line == line
    assert seen["has_markers"] and seen["marked_lines"] == {line}
    # The last good image stays, and nothing was re-rendered.
    assert np.array_equal(seen["during"], seen["before"])
    assert seen["generation_during"] == seen["generation"]
    assert seen["cursor_line"] == line
    assert seen["disk_fixed"] == original
    assert not seen["has_markers_fixed"]
    assert np.array_equal(seen["fixed"], seen["before"])


@pytest.mark.gui
def test_compile_as_you_type_compiles_the_unsaved_text(xvfb, project):
    frag = (project / "phong.frag").resolve()
    original = frag.read_text()
    line = line_of(frag, "float diffuse = max")
    column = original.splitlines()[line - 1].index("max(") + 1
    seen: dict[str, Any] = {}

    def body(ctx, state):
        from imgui_bundle import imgui

        seen["before"] = first_frame(ctx, state)
        ctx.item_check("//Editor/as you type")
        wait_for(ctx, lambda: state.compile_as_you_type, "compile-as-you-type on")
        state.goto(frag, line, column)
        wait_for(ctx, lambda: state.pending_goto is None, "the editor to show the line")
        ctx.yield_()
        ctx.key_chars("oops ")  # no Ctrl+S
        wait_for(ctx, lambda: any(d.is_error for d in state.wb.diagnostics), "a compile error")
        seen["errors"] = [d for d in state.wb.diagnostics if d.is_error]
        seen["disk"] = frag.read_text()
        ctx.key_press(imgui.Key.backspace, 5)
        ctx.key_chars("0.5 * ")  # a valid edit that darkens the diffuse term
        wait_for(ctx, lambda: not state.wb.diagnostics, "a clean compile of the edit")
        wait_for(ctx, lambda: not np.array_equal(state.frame.final, seen["before"]), "a frame")
        seen["after"] = state.frame.final.copy()
        seen["dirty"] = state.buffers[frag].dirty

    drive(project, body)
    assert seen["errors"][0].line == line
    assert seen["disk"] == original  # compiled from the editor, nothing saved
    assert seen["dirty"]
    assert seen["after"][..., :3].mean() < seen["before"][..., :3].mean()


@pytest.mark.gui
def test_alt_drag_scrubs_a_number_without_a_compile(xvfb, project):
    frag = (project / "phong.frag").resolve()
    text = frag.read_text()
    line_k = line_of(frag, "float diffuse = max")
    column_k = text.splitlines()[line_k - 1].index("0.0") + 1  # max(-dot(N, L), 0.0)
    seen: dict[str, Any] = {}

    def body(ctx, state):
        from imgui_bundle import imgui

        from shaderbench.frontends.gui.state import TextEditor

        seen["before"] = first_frame(ctx, state)
        wait_for(ctx, lambda: state.wb._compiler.tweaks.twin is not None, "the twin (idle)")
        program = state.wb.program
        state.goto(frag, line_k, column_k)
        wait_for(ctx, lambda: state.pending_goto is None, "the editor to show the line")
        ctx.yield_(2)
        ed = state.buffers[frag].editor
        p = ed.doc_pos2_screen_pos(TextEditor.DocPos(line_k - 1, column_k))  # inside "0.0"
        ctx.mouse_move_to_pos((p.x, p.y + 4))
        ctx.key_down(imgui.Key.mod_alt)
        ctx.mouse_down(0)
        frame_id = state.frame_id
        for dx in (8, 16, 24, 40):  # 4 px a step: 0.0 -> 0.2, ..., 1.0
            ctx.mouse_move_to_pos((p.x + dx, p.y + 4))
            ctx.yield_(2)
        seen["text"] = ed.get_line_text(line_k - 1)
        seen["tweaking"] = state.wb.tweaking
        seen["program_kept"] = state.wb.program is program
        seen["frames"] = state.frame_id - frame_id
        wait_for(ctx, lambda: state.rendered_key[0] == state.wb.generation, "the last value")
        seen["scrubbed"] = state.frame.final.copy()
        ctx.mouse_up(0)
        ctx.key_up(imgui.Key.mod_alt)
        wait_for(ctx, lambda: not state.wb.tweaking, "the real compile when idle")
        wait_for(ctx, lambda: state.rendered_key[0] == state.wb.generation, "its frame")
        seen["compiled"] = state.frame.final.copy()
        seen["dirty"] = state.buffers[frag].dirty

    drive(project, body)
    assert "max(-dot(N, L), 1.0)" in seen["text"]
    assert seen["tweaking"] and seen["program_kept"]  # no compile while dragging
    assert seen["frames"] >= 2  # the image followed the drag
    assert seen["dirty"] and frag.read_text() == text  # an unsaved edit
    before, scrubbed = seen["before"], seen["scrubbed"]
    assert scrubbed[..., :3].mean() > before[..., :3].mean() + 0.02  # diffuse at least 1
    np.testing.assert_allclose(seen["compiled"], scrubbed, atol=1e-5)


@pytest.mark.gui
def test_file_changed_on_disk_with_unsaved_edits_is_never_overwritten(xvfb, project):
    from shaderbench.frontends.gui.editor import CONFLICT_POPUP

    frag = (project / "phong.frag").resolve()
    original = frag.read_text()
    theirs = original.replace("u_kd * u_diffuse_color", "0.5 * u_kd * u_diffuse_color")
    assert theirs != original
    seen: dict[str, Any] = {}

    def external_write(text: str) -> None:
        tmp = frag.with_name(".external.tmp")
        tmp.write_text(text)
        os.replace(tmp, frag)  # an atomic save by another editor

    def body(ctx, state):
        from imgui_bundle import imgui

        first_frame(ctx, state)
        buf = state.buffers[frag]
        state.goto(frag, 1, 1)
        wait_for(ctx, lambda: state.pending_goto is None, "the editor to show line 1")
        ctx.yield_()
        ctx.key_chars("// mine\n")
        wait_for(ctx, lambda: buf.dirty, "the unsaved edit")

        # 1. Someone else saves: the modal asks; "Keep mine" keeps both versions apart.
        external_write(theirs)
        wait_for(ctx, lambda: state.conflict is not None, "the conflict modal")
        ctx.item_click(f"//{CONFLICT_POPUP}/Keep mine")
        wait_for(ctx, lambda: state.conflict is None, "the modal to close")
        seen["disk_after_keep"] = frag.read_text()
        seen["editor_after_keep"] = buf.editor.get_text()
        ctx.key_press(imgui.Key.mod_ctrl | imgui.Key.s)  # the user chose: save mine
        wait_for(ctx, lambda: not buf.dirty, "the save")
        seen["disk_after_save"] = frag.read_text()

        # 2. Edit again, the disk changes again: "Save mine as a copy".
        ctx.key_chars("// second\n")
        wait_for(ctx, lambda: buf.dirty, "the second edit")
        external_write(theirs)
        wait_for(ctx, lambda: state.conflict is not None, "the second conflict")
        ctx.item_click(f"//{CONFLICT_POPUP}/Save mine as a copy")
        wait_for(ctx, lambda: state.conflict is None, "the modal to close")
        seen["copy"] = frag.with_name("phong.mine.frag").read_text()
        seen["editor_after_copy"] = buf.editor.get_text()
        seen["dirty_after_copy"] = buf.dirty

        # 3. Ctrl+S right after an external write, before any reload: refused, modal.
        ctx.key_chars("// third\n")
        wait_for(ctx, lambda: buf.dirty, "the third edit")
        external_write(original)
        ctx.key_press(imgui.Key.mod_ctrl | imgui.Key.s)
        wait_for(ctx, lambda: state.conflict is not None, "the third conflict")
        seen["disk_after_refused_save"] = frag.read_text()
        ctx.item_click(f"//{CONFLICT_POPUP}/Reload from disk")
        wait_for(ctx, lambda: state.conflict is None, "the modal to close")
        seen["editor_after_reload"] = buf.editor.get_text()
        seen["dirty_after_reload"] = buf.dirty

        # Closing the window with unsaved edits asks first; "Cancel" keeps it open.
        from imgui_bundle import hello_imgui

        from shaderbench.frontends.gui.app import UNSAVED_POPUP

        ctx.key_chars("// unsaved\n")
        wait_for(ctx, lambda: buf.dirty, "an unsaved edit")
        seen["exit_allowed"] = hello_imgui.get_runner_params().callbacks.confirm_exit()
        wait_for(ctx, lambda: ctx.item_exists(f"//{UNSAVED_POPUP}/Cancel"), "the quit modal")
        ctx.item_click(f"//{UNSAVED_POPUP}/Cancel")
        wait_for(ctx, lambda: not state.confirm_quit, "the quit modal to close")
        seen["still_dirty"] = buf.dirty

    drive(project, body)
    assert seen["disk_after_keep"] == theirs
    assert seen["editor_after_keep"].startswith("// mine\n")
    assert seen["disk_after_save"].startswith("// mine\n")
    assert "// second" in seen["copy"] and "// mine" in seen["copy"]
    assert seen["editor_after_copy"] == theirs
    assert not seen["dirty_after_copy"]
    assert seen["disk_after_refused_save"] == original
    assert seen["editor_after_reload"] == original
    assert not seen["dirty_after_reload"]
    assert seen["exit_allowed"] is False and seen["still_dirty"]
    assert frag.read_text() == original  # "Cancel" saved nothing


@pytest.mark.gui
def test_save_uniforms_to_project_keeps_comments(xvfb, project):
    from shaderbench.project import load_manifest

    manifest = project / "shaderbench.toml"
    before = manifest.read_text()
    seen: dict[str, Any] = {}

    def body(ctx, state):
        first_frame(ctx, state)
        ctx.set_ref("Uniforms")
        ctx.item_input_value("**/##u_shininess", 96.0)
        wait_for(ctx, lambda: "u_shininess" in state.wb.uniform_overrides, "the override")
        ctx.item_click("**/Save to project")
        wait_for(
            ctx,
            lambda: (
                not state.wb.uniform_overrides
                and state.wb.manifest.uniforms["u_shininess"].value == 96.0
            ),
            "the saved manifest to be reloaded",
        )
        seen["messages"] = [m.text for m in state.messages]

    drive(project, body)
    after = manifest.read_text()
    changed = [
        (a, b) for a, b in zip(before.splitlines(), after.splitlines(), strict=True) if a != b
    ]
    assert len(changed) == 1 and "u_shininess" in changed[0][1] and "96" in changed[0][1]
    assert "# L points from the light: this light shines from the upper left" in after
    assert after.startswith("# Per-fragment Phong on a UV sphere")
    reread = load_manifest(project)
    assert reread.uniforms["u_shininess"].value == 96.0
    assert reread.uniforms["u_kd"].value == pytest.approx(0.9)
    assert any("saved 1 uniform" in m for m in seen["messages"])


@pytest.mark.gui
def test_struct_uniforms_are_grouped_and_saved_where_they_were_written(xvfb, tmp_path):
    """An imported shader's struct and array-of-struct uniforms: a tree node per uniform
    and per element, a row per member; "Save to project" writes the member back into its
    [uniforms.material] table, comments kept."""
    from shaderbench.features.importing import import_sources
    from shaderbench.project import load_manifest

    project = tmp_path / "lights"
    import_sources([ROOT / "tests" / "data" / "import" / "multiple_lights"], project)
    manifest = project / "shaderbench.toml"
    before = manifest.read_text()
    seen: dict[str, Any] = {}

    def body(ctx, state):
        first_frame(ctx, state)
        ctx.set_ref("Uniforms")
        ctx.item_open("**/material")
        ctx.item_open("**/pointLights")
        ctx.item_open("**/pointLights[2]")
        ctx.item_input_value("**/##material.shininess", 64.0)
        wait_for(ctx, lambda: "material.shininess" in state.wb.uniform_overrides, "the override")
        seen["light"] = ctx.item_exists("**/##pointLights[2].quadratic")
        ctx.item_click("**/Save to project")
        wait_for(
            ctx,
            lambda: (
                not state.wb.uniform_overrides
                and state.wb.uniform_entries()["material.shininess"].value == 64.0
            ),
            "the saved manifest to be reloaded",
        )

    drive(project, body)
    assert seen["light"]
    after = manifest.read_text()
    changed = [
        (a, b) for a, b in zip(before.splitlines(), after.splitlines(), strict=True) if a != b
    ]
    assert len(changed) == 1 and changed[0][1].startswith("shininess = {value = 64.0")
    assert changed[0][1].endswith("# shininess 32")  # the comment stays
    assert load_manifest(project).uniform_table["material"]["shininess"]["value"] == 64.0


def test_group_rows_of_structs_and_arrays():
    from shaderbench.frontends.gui.uniforms_panel import group_rows

    rows = [
        ("viewPos", "vec3"),
        ("material.shininess", "float"),
        ("pointLights[0].position", "vec3"),
        ("pointLights[1].position", "vec3"),
        ("weights[0]", "float"),
        ("k", "float"),
    ]
    assert group_rows(rows) == [
        (None, [("viewPos", "vec3")]),
        ("material", [("material.shininess", "float")]),
        ("pointLights", [("pointLights[0].position", "vec3"), ("pointLights[1].position", "vec3")]),
        ("weights", [("weights[0]", "float")]),
        (None, [("k", "float")]),
    ]


@pytest.mark.gui
def test_viewport_shows_exactly_the_headless_render(xvfb, project, tmp_path):
    size = (256, 192)
    seen: dict[str, Any] = {}

    def body(ctx, state):
        first_frame(ctx, state)
        ctx.item_uncheck("//Viewport/fit")  # 1:1 pixels
        wait_for(ctx, lambda: not state.viewport.fit, "1:1 display")
        ctx.mouse_move_to_pos((WINDOW[0] - 5, WINDOW[1] - 5))  # no tooltip over the image
        for _ in range(3):
            ctx.yield_()
        seen["rect"] = state.viewport.image_rect

    _, shot = drive(project, body, size=size)
    ref_png = tmp_path / "ref.png"
    r = headless(
        "-m", "shaderbench", "render", str(project), "-o", str(ref_png), "--size", "256x192"
    )
    assert r.returncode == 0, r.stderr
    from PIL import Image

    ref = np.asarray(Image.open(ref_png).convert("RGB"), dtype=np.float64) / 255.0
    x, y, w, h = (int(v) for v in seen["rect"])
    assert (w, h) == size
    region = shot[y : y + h, x : x + w, :3].astype(np.float64) / 255.0
    assert_images_close(region, ref, atol=1.5 / 255.0, name="gui_viewport_vs_headless")


@pytest.mark.gui
def test_a_model_file_shows_its_orientation_and_draws_as_headless(xvfb, tmp_path):
    """--mesh-up reaches the window's Workbench; the orientation note is listed in the
    Diagnostics window; the viewport shows the headless render made with the same flag."""
    from fbxwrite import course_house_fbx

    house = ROOT / "projects" / "baker_house"
    project = tmp_path / "house"
    shutil.copytree(house, project)
    fbx = course_house_fbx(house / "house.obj", tmp_path / "BakerHouse.fbx", "house_diffuse.png")
    size = (192, 160)
    seen: dict[str, Any] = {}

    def body(ctx, state):
        first_frame(ctx, state)
        ctx.item_uncheck("//Viewport/fit")  # 1:1 pixels
        wait_for(ctx, lambda: not state.viewport.fit, "1:1 display")
        ctx.mouse_move_to_pos((WINDOW[0] - 5, WINDOW[1] - 5))
        for _ in range(3):
            ctx.yield_()
        seen["rect"] = state.viewport.image_rect
        seen["notes"] = [d.message for d in state.wb.all_diagnostics() if d.severity == "note"]
        index = [d.severity for d in state.wb.all_diagnostics()].index("note")
        seen["listed"] = ctx.item_exists(f"//Diagnostics/**/note##diag{index}")

    _, shot = drive(project, body, size=size, mesh=str(fbx), mesh_up="z")
    note = 'BakerHouse.fbx: up = "z" from --mesh-up, turned onto +Y; Blender'
    assert len(seen["notes"]) == 1 and seen["notes"][0].startswith(note)
    assert seen["listed"]
    ref_png = tmp_path / "ref.png"
    r = headless(
        "-m", "shaderbench", "render", str(project), "-o", str(ref_png), "--size", "192x160",
        "--mesh", str(fbx), "--mesh-up", "z",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert f"note: {seen['notes'][0]} [mesh]" in r.stderr
    from PIL import Image

    ref = np.asarray(Image.open(ref_png).convert("RGB"), dtype=np.float64) / 255.0
    x, y, w, h = (int(v) for v in seen["rect"])
    region = shot[y : y + h, x : x + w, :3].astype(np.float64) / 255.0
    assert_images_close(region, ref, atol=1.5 / 255.0, name="gui_mesh_up_vs_headless")


@pytest.mark.gui
def test_pick_pixel_lists_the_same_values_as_inspect(xvfb, project):
    frag = (project / "phong.frag").resolve()
    size = (256, 256)
    pixel = (100, 90)  # on the sphere, in its lit upper left
    seen: dict[str, Any] = {}

    def body(ctx, state):
        from imgui_bundle import imgui

        first_frame(ctx, state)
        x0, y0, w, h = state.viewport.image_rect
        pos = (x0 + (pixel[0] + 0.5) * w / size[0], y0 + (pixel[1] + 0.5) * h / size[1])
        ctx.mouse_move_to_pos(pos)
        ctx.mouse_click(imgui.MouseButton_.right)
        wait_for(ctx, lambda: state.inspector.rows is not None, "the inspector's rows")
        seen["pixel"] = state.inspector.pixel
        seen["rows"] = list(state.inspector.rows)
        # Stepping through the list highlights each statement's line in the editor.
        ctx.item_click("//Inspector/**/Next >")
        ctx.item_click("//Inspector/**/Next >")
        wait_for(ctx, lambda: state.pending_goto is None and state.active_file == frag, "a jump")
        ctx.yield_()
        buf = state.buffers[frag]
        sel = buf.editor.get_main_cursor_selection()
        seen["selected"] = state.inspector.selected
        seen["selection_lines"] = (sel.start.line + 1, sel.end.line + 1)

    drive(project, body, size=size)
    assert seen["pixel"] == pixel
    code = (
        "import json, sys\n"
        "from shaderbench.workbench import Workbench\n"
        f"wb = Workbench(sys.argv[1], size={size!r})\n"
        f"print(json.dumps([r.to_dict() for r in wb.inspect(*{pixel!r})]))\n"
    )
    r = headless("-c", code, str(project))
    assert r.returncode == 0, r.stderr
    expected = json.loads(r.stdout)
    rows = seen["rows"]
    assert [row.variable for row in rows] == [e["variable"] for e in expected]
    n_gui = next(row for row in rows if row.variable == "N")
    n_ref = next(e for e in expected if e["variable"] == "N")
    assert n_gui.line == n_ref["line"] == line_of(frag, "vec3 N = normalize")
    np.testing.assert_allclose(n_gui.value, n_ref["value"], atol=1e-5)
    assert np.linalg.norm(n_gui.value) == pytest.approx(1.0, abs=1e-3)
    second = rows[1]
    assert seen["selected"] == 1
    assert seen["selection_lines"][0] == second.line


@pytest.mark.gui
def test_only_visible_views_are_rendered(xvfb, project):
    seen: dict[str, Any] = {}

    def body(ctx, state):
        first_frame(ctx, state)
        wait_for(ctx, lambda: len(state.frame.views) > 1, "the views grid to render")
        seen["grid"] = set(state.frame.views)
        seen["names"] = list(state.views.names)
        ctx.item_click("//Views/**/##view:diffuse")
        wait_for(ctx, lambda: state.views.enlarged == "diffuse", "the enlarged view")
        wait_for(ctx, lambda: set(state.frame.views) == {"diffuse"}, "a render of one view")
        seen["enlarged"] = set(state.frame.views)
        seen["live"] = state.perf.live_views

    drive(project, body)
    assert seen["names"][:7] == ["final", "N", "L", "V", "R", "diffuse", "specular"]
    assert {"N", "L", "V", "R", "diffuse", "specular"} <= seen["grid"]
    assert seen["enlarged"] == {"diffuse"}
    assert seen["live"] == ("final", "diffuse")


@pytest.mark.gui
def test_viewport_orbit_zoom_reset_mesh_and_model_transform(xvfb, project):
    seen: dict[str, Any] = {}

    def distance(camera) -> float:
        return float(np.linalg.norm(np.subtract(camera.position, camera.target)))

    def body(ctx, state):
        wb = state.wb
        seen["start"] = first_frame(ctx, state)
        cam0 = wb.camera
        x0, y0, w, h = state.viewport.image_rect
        ctx.mouse_move_to_pos((x0 + w / 2, y0 + h / 2))
        ctx.mouse_drag_with_delta((120.0, 40.0))
        wait_for(ctx, lambda: wb.camera_override is not None, "the orbit")
        seen["orbited"] = wb.camera
        ctx.mouse_move_to_pos((x0 + w / 2, y0 + h / 2))
        ctx.mouse_wheel_y(2.0)
        wait_for(ctx, lambda: distance(wb.camera) < distance(seen["orbited"]) - 1e-6, "zoom")
        seen["zoomed"] = wb.camera
        ctx.item_click("//Viewport/Reset camera")
        wait_for(ctx, lambda: wb.camera_override is None, "the camera reset")
        seen["cam0"], seen["reset"] = cam0, wb.camera
        frame_id = state.frame_id
        ctx.set_ref("Viewport")
        ctx.combo_click("mesh/cube")  # ComboClick splits "combo/item" at the first '/'
        wait_for(ctx, lambda: wb.mesh_override == "cube" and state.frame_id > frame_id, "cube")
        seen["cube"] = state.frame.final.copy()
        ctx.item_open("Model transform")
        frame_id = state.frame_id
        ctx.item_input_value("Model transform/scale##model/$$1", 0.5)  # the y component
        wait_for(ctx, lambda: state.frame_id > frame_id, "the scaled model's frame")
        seen["model"] = wb.model_transform
        seen["scaled"] = state.frame.final.copy()

    drive(project, body)
    cam0, orbited, zoomed = seen["cam0"], seen["orbited"], seen["zoomed"]
    assert not np.allclose(orbited.position, cam0.position, atol=1e-3)
    assert distance(orbited) == pytest.approx(distance(cam0), rel=1e-6)  # an orbit
    assert distance(zoomed) == pytest.approx(distance(orbited) * 0.9**2, rel=1e-4)
    assert seen["reset"] == cam0
    lit = lambda img: (img[..., :3].max(axis=-1) > 0.2).sum()  # noqa: E731
    assert lit(seen["cube"]) != lit(seen["start"])
    assert seen["model"].scale == pytest.approx((1.0, 0.5, 1.0))
    assert lit(seen["scaled"]) < 0.75 * lit(seen["cube"])


@pytest.mark.gui
def test_idle_app_wakes_at_once_on_a_file_change(xvfb, project):
    """Idling at 0.1 fps (a frame every 10 s), an external save is shown at once."""
    from imgui_bundle import hello_imgui, immapp

    from shaderbench.frontends.gui.app import build_runner_params
    from shaderbench.frontends.gui.state import AppState

    frag = project / "phong.frag"
    state = AppState(project, fps_idle=0.1)
    params, addons = build_runner_params(state, window_size=WINDOW, fps_max=0.0)
    params.fps_idling.time_active_after_last_event = 0.5
    t: dict[str, float] = {}
    start = time.monotonic()
    last_frame = [start]

    def writer() -> None:
        # No frame for a second: the app is idling. Then another editor saves.
        while time.monotonic() - start < DEADLINE_S:
            if state.frame_id and time.monotonic() - last_frame[0] > 1.0:
                text = frag.read_text()
                frag.write_text(text.replace("vec4(color, 1.0);", "vec4(1.0);"))
                t["written"] = time.monotonic()
                return
            time.sleep(0.05)

    inner = params.callbacks.show_gui

    def show_gui() -> None:
        inner()
        now = last_frame[0] = time.monotonic()
        if "written" in t and "shown" not in t and state.frame is not None:
            w, h = state.frame.size
            if np.allclose(state.frame.final[h // 2, w // 2], 1.0):  # the new shader: white
                t["shown"] = now
        if "shown" in t or now - start > DEADLINE_S:
            hello_imgui.get_runner_params().app_shall_exit = True

    params.callbacks.show_gui = show_gui
    thread = threading.Thread(target=writer, daemon=True)
    thread.start()
    with no_current_egl_context():
        immapp.run(params, addons)
    thread.join(timeout=5)
    assert "written" in t, "the app never went idle"
    assert "shown" in t, "the external save was never shown"
    assert t["shown"] - t["written"] < 5.0  # an idle frame would only come after 10 s


# -- no display -------------------------------------------------------------------------------
def test_open_without_a_display_points_to_render_and_watch(monkeypatch):
    pytest.importorskip("imgui_bundle")
    from shaderbench.frontends.gui import NoDisplayError, display_problem, run_gui

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if sys.platform.startswith(("win", "darwin")):
        pytest.skip("Windows and macOS always have a display")
    assert display_problem() is not None
    assert display_problem({"WAYLAND_DISPLAY": "wayland-0"}) is None
    with pytest.raises(NoDisplayError) as info:
        run_gui(PHONG)
    message = str(info.value)
    assert "$DISPLAY" in message
    assert "shaderbench render" in message and "shaderbench watch" in message


def test_cli_open_without_a_display(monkeypatch, capsys):
    from shaderbench.frontends.cli import main

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["open", str(PHONG)]) == 1
    err = capsys.readouterr().err
    assert "display" in err and "shaderbench render" in err and "shaderbench watch" in err


_CRASH_CHILD = """
import sys
from pathlib import Path

sys.path.insert(0, sys.argv[3])
from test_gui import drive, first_frame, wait_for

project, marker = Path(sys.argv[1]), sys.argv[2]


def body(ctx, state):
    first_frame(ctx, state)
    frag = (project / "phong.frag").resolve()
    state.goto(frag, 1, 1)
    wait_for(ctx, lambda: state.pending_goto is None, "the editor to show line 1")
    ctx.yield_()
    ctx.key_chars(marker + chr(10))
    wait_for(ctx, lambda: state.buffers[frag].dirty, "the unsaved edit")
    rec = state.recovery.path
    wait_for(ctx, lambda: rec.is_file() and marker in rec.read_text(), "the autosave", 60)
    print("AUTOSAVED", flush=True)
    while True:  # typing done, nothing saved: the test kills this process here
        ctx.yield_()


drive(project, body)
"""


@pytest.mark.gui
def test_unsaved_edits_survive_a_crash_and_are_offered_back(xvfb, project):
    """Type without saving, kill the process (SIGKILL: no exit handler runs), reopen: the
    typed text is offered back and lands in the editor, unsaved, the disk untouched."""
    import signal

    from shaderbench.frontends.gui.recovery import RecoveryFile
    from shaderbench.frontends.gui.recovery_ui import RECOVERY_POPUP

    frag = (project / "phong.frag").resolve()
    original = frag.read_text()
    marker = "// typed before the crash"
    env = dict(os.environ, DISPLAY=xvfb, PYTHONPATH=str(ROOT))
    child = subprocess.Popen(
        [sys.executable, "-c", _CRASH_CHILD, str(project), marker, str(ROOT / "tests")],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        line = ""
        while "AUTOSAVED" not in line and time.monotonic() < deadline and child.poll() is None:
            line = child.stdout.readline()
        assert "AUTOSAVED" in line, child.stderr.read()[-2000:]
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
    assert child.returncode == -signal.SIGKILL  # a crash: nothing ran at exit
    assert frag.read_text() == original
    assert marker in RecoveryFile(project).path.read_text()
    seen: dict[str, Any] = {}

    def body(ctx, state):
        wait_for(ctx, lambda: ctx.item_exists(f"//{RECOVERY_POPUP}/Recover"), "the offer")
        seen["offered"] = [b.path for b in state.recovery_offer.buffers]
        ctx.item_click(f"//{RECOVERY_POPUP}/Recover")
        wait_for(ctx, lambda: state.recovery_offer is None, "the offer to close")
        ctx.yield_()
        buf = state.buffers[frag]
        seen["text"] = buf.editor.get_text()
        seen["dirty"] = buf.dirty
        seen["disk"] = frag.read_text()

    drive(project, body)
    assert seen["offered"] == [frag]
    assert seen["text"].startswith(marker + "\n") and seen["text"].endswith(original)
    assert seen["dirty"] and seen["disk"] == original


# -- pure helpers -----------------------------------------------------------------------------
def test_direction_angles_round_trip():
    from shaderbench.frontends.gui.mathutil import (
        angles_to_direction,
        direction_to_angles,
        normalized,
    )

    for v in [(0.6, -0.6, -0.55), (1, 0, 0), (0, 0, 1), (0, 1, 0), (0.1, -2, 0.3)]:
        az, el = direction_to_angles(v)
        np.testing.assert_allclose(angles_to_direction(az, el), normalized(v), atol=1e-9)
    assert direction_to_angles((1, 0, 0)) == pytest.approx((90.0, 0.0))
    assert direction_to_angles((0, -1, 0)) == pytest.approx((0.0, -90.0))
    assert normalized((0, 0, 0)) == (0.0, 0.0, -1.0)
    assert np.linalg.norm(angles_to_direction(33.0, -71.0)) == pytest.approx(1.0)


def test_fit_size_and_rounding():
    from shaderbench.frontends.gui.mathutil import fit_size, format_value, rounded_value

    assert fit_size((512, 256), (100, 100)) == (100.0, 50.0)
    assert fit_size((256, 512), (300, 100)) == (50.0, 100.0)
    assert rounded_value(np.float32(0.3).item()) == 0.3
    assert rounded_value((np.float32(0.1).item(), 1.0)) == (0.1, 1.0)
    assert rounded_value(np.array([0.25, 0.5], np.float32)) == (0.25, 0.5)
    assert rounded_value(True) is True and rounded_value(3) == 3
    assert format_value((0.5, float("nan"), float("-inf"))) == "(0.5, nan, -inf)"


def test_write_atomic_keeps_mode_and_leaves_no_temp_file(tmp_path):
    from shaderbench.frontends.gui.files import copy_path, read_disk_text, write_atomic

    target = tmp_path / "a.frag"
    target.write_text("old\r\n")
    target.chmod(0o640)
    write_atomic(target, "new\r\nline\n")
    assert target.read_bytes() == b"new\r\nline\n"
    assert (target.stat().st_mode & 0o777) == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.frag"]
    assert read_disk_text(target) == "new\r\nline\n"
    assert read_disk_text(tmp_path / "missing.frag") is None
    link = tmp_path / "link.frag"
    link.symlink_to(target)
    write_atomic(link, "through the link\n")
    assert link.is_symlink() and target.read_text() == "through the link\n"
    assert copy_path(target) == tmp_path / "a.mine.frag"
    (tmp_path / "a.mine.frag").write_text("x")
    assert copy_path(target) == tmp_path / "a.mine.2.frag"
    with pytest.raises(OSError, match="cannot write"):
        write_atomic(tmp_path / "no" / "such" / "dir.frag", "x")


@pytest.mark.gui
def test_dragging_a_slider_shades_the_views_small_then_in_full(xvfb, project):
    seen: dict[str, Any] = {}

    def body(ctx, state):
        first_frame(ctx, state)
        wait_for(ctx, lambda: len(state.frame.views) >= 6, "the views")
        ctx.set_ref("Uniforms")
        info = ctx.item_info("**/##u_kd")
        rect = info.rect_full
        x0, x1 = rect.min.x + 8.0, rect.max.x - 8.0
        y = (rect.min.y + rect.max.y) / 2.0
        ctx.mouse_move_to_pos((x0 + 0.3 * (x1 - x0), y))
        ctx.mouse_down(0)
        frame_id = state.frame_id
        ctx.mouse_move_to_pos((x0 + 0.7 * (x1 - x0), y))
        wait_for(ctx, lambda: state.frame_id > frame_id, "a frame while dragging")
        frame = state.frame
        seen["shaded"] = frame.shaded
        seen["view_size"] = frame.sources["N"][0].size
        seen["final_size"] = frame.sources["final"][0].size
        ctx.mouse_up(0)
        wait_for(ctx, lambda: state.frame.shaded is None, "the views drawn in full")
        seen["exact"] = all(v.exact for v in state.frame.display.values())
        seen["refined_size"] = state.frame.sources["N"][0].size

    drive(project, body)
    full = (512, 512)
    assert seen["shaded"] is not None and seen["shaded"][0] <= full[0] // 2
    assert seen["view_size"] == seen["shaded"] and seen["final_size"] == full
    assert seen["exact"] and seen["refined_size"] == full
