"""Hot reload: real file events against a running watcher, through Workbench.poll().

Each test edits a copy of phong_sphere the way an editor saves, polls until the reload
arrives (generous timeouts: machines are shared), and checks that what renders last is the
file's final content and which reloads each event caused.
"""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from shaderbench.workbench import Workbench

pytestmark = pytest.mark.gl

SIZE = (24, 24)
TAIL = "    frag_color = vec4(color, 1.0);"


@pytest.fixture
def wb(project, gl_context):
    w = Workbench(project, ctx=gl_context, size=SIZE)
    assert w.compile()
    w.render()
    w.watch()
    yield w
    w.close()


def constant_output(project: Path, value: float) -> str:
    """The fragment shader with its output replaced by a constant grey ``value``."""
    text = (project / "phong.frag").read_text()
    head = text[: text.index(TAIL)] if TAIL in text else text[: text.rindex("frag_color")]
    return head + f"    frag_color = vec4(vec3({value:.4f}), 1.0);\n}}\n"


def wait_reload(wb: Workbench, timeout: float = 5.0):
    """Poll until a reload happened; return the merged reports."""
    deadline = time.monotonic() + timeout
    reports = []
    while time.monotonic() < deadline:
        r = wb.poll(timeout=0.05)
        if r is not None:
            reports.append(r)
            # collect a trailing report of the same burst, if any
            while (more := wb.poll(timeout=0.1)) is not None:
                reports.append(more)
            return reports
    raise AssertionError("no reload within the timeout")


def centre(wb: Workbench) -> float:
    frame = wb.render()
    return float(frame.final[SIZE[1] // 2, SIZE[0] // 2, 0])


def atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def test_plain_write(wb, project):
    (project / "phong.frag").write_text(constant_output(project, 0.25))
    reports = wait_reload(wb)
    assert any(r.compiled for r in reports) and not any(r.mesh for r in reports)
    assert centre(wb) == pytest.approx(0.25, abs=1e-6)


def test_atomic_replace(wb, project):
    atomic_write(project / "phong.frag", constant_output(project, 0.5))
    reports = wait_reload(wb)
    assert reports[0].compiled and not reports[0].manifest
    assert centre(wb) == pytest.approx(0.5, abs=1e-6)


def test_vim_style_save(wb, project):
    frag = project / "phong.frag"
    text = constant_output(project, 0.125)
    (project / "4913").write_text("")  # vim's probe file
    (project / "4913").unlink()
    os.rename(frag, project / "phong.frag~")
    frag.write_text(text)
    (project / "phong.frag~").unlink()
    wait_reload(wb)
    assert centre(wb) == pytest.approx(0.125, abs=1e-6)
    assert wb.diagnostics == []


def test_delete_then_recreate(wb, project):
    frag = project / "phong.frag"
    good = centre(wb)
    text = constant_output(project, 0.75)
    frag.unlink()
    reports = wait_reload(wb)
    assert any(r.errors for r in reports)  # the file is gone: reported...
    assert centre(wb) == good  # ...and the last good program keeps rendering
    frag.write_text(text)
    wait_reload(wb)
    assert wb.diagnostics == []
    assert centre(wb) == pytest.approx(0.75, abs=1e-6)


def test_fifty_rapid_writes_end_on_the_final_content(wb, project):
    frag = project / "phong.frag"
    compiles_before = wb.cache.compiles
    for i in range(50):
        frag.write_text(constant_output(project, i / 100))
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        wb.poll(timeout=0.2)
        if wb.pending_change_delay() is None and abs(centre(wb) - 0.49) < 1e-6:
            break
    assert centre(wb) == pytest.approx(0.49, abs=1e-6)
    assert wb.cache.compiles - compiles_before < 50  # coalesced, not one compile per write


def test_include_change_recompiles(wb, project):
    (project / "lib").mkdir()
    inc = project / "lib" / "tone.glsl"
    inc.write_text("float tone(float x) { return x; }\n")
    text = (
        (project / "phong.frag")
        .read_text()
        .replace("out vec4 frag_color;", '#include "lib/tone.glsl"\nout vec4 frag_color;')
        .replace(TAIL, "    frag_color = vec4(vec3(tone(0.2)), 1.0);")
    )
    atomic_write(project / "phong.frag", text)
    wait_reload(wb)
    assert centre(wb) == pytest.approx(0.2, abs=1e-6)
    assert inc.resolve() in wb.watched_files
    atomic_write(inc, "float tone(float x) { return x * 3.0; }\n")
    reports = wait_reload(wb)
    assert reports[0].changed == {inc.resolve()} and reports[0].compiled
    assert centre(wb) == pytest.approx(0.6, abs=1e-6)


def test_compile_error_keeps_last_good_image_then_clears(wb, project):
    before = wb.render().final.copy()
    frag = project / "phong.frag"
    good = frag.read_text()
    atomic_write(frag, good.replace("vec3 R = reflect(L, N);", "vec3 R = reflect(L, N) +;"))
    reports = wait_reload(wb)
    assert reports[-1].errors and reports[-1].errors[0].file == frag.resolve()
    assert np.array_equal(wb.render().final, before)
    atomic_write(frag, good)
    wait_reload(wb)
    assert wb.diagnostics == []


def test_manifest_change_reapplies_only_what_changed(wb, project):
    manifest = project / "shaderbench.toml"
    compiles = wb.cache.compiles
    text = manifest.read_text().replace("u_kd = { value = 0.9", "u_kd = { value = 0.2")
    atomic_write(manifest, text)
    (r,) = wait_reload(wb)
    assert r.manifest and not r.mesh and not r.compiled
    assert wb.cache.compiles == compiles  # a uniform change does not recompile
    assert wb.uniform_values()["u_kd"] == pytest.approx(0.2)
    atomic_write(manifest, text.replace("segments = 96", "segments = 12"))
    (r,) = wait_reload(wb)
    assert r.mesh and not r.compiled
    wb.render()
    assert wb.mesh is not None and wb.mesh.n_vertices < 1000


def test_bad_manifest_keeps_the_previous_one(wb, project):
    manifest = project / "shaderbench.toml"
    good = manifest.read_text()
    atomic_write(manifest, good.replace("fov = 45.0", 'fov = "wide"'))
    (r,) = wait_reload(wb)
    assert r.errors and "camera.fov" in r.errors[0].message
    assert wb.manifest.camera is not None and wb.manifest.camera.fov == 45.0
    wb.render()  # still renders with the previous manifest
    atomic_write(manifest, good)
    (r,) = wait_reload(wb)
    assert r.manifest and not r.errors


def test_unrelated_file_is_ignored(wb, project):
    (project / "notes.txt").write_text("hello")
    assert wb.poll(timeout=0.3) is None


def test_texture_change_reloads_only_the_texture(tmp_path, gl_context):
    from conftest import PROJECTS
    from PIL import Image

    proj = tmp_path / "house"
    shutil.copytree(PROJECTS / "baker_house", proj)
    w = Workbench(proj, ctx=gl_context, size=(48, 40))
    before = w.render().final.copy()
    w.watch()
    try:
        compiles = w.cache.compiles
        tex = proj / "house_diffuse.png"
        Image.new("RGB", (8, 8), (0, 255, 0)).save(proj / "tmp.png")
        os.replace(proj / "tmp.png", tex)
        (r,) = wait_reload(w)
        assert r.textures == {"u_diffuse_map"} and not r.compiled and not r.mesh
        assert w.cache.compiles == compiles
        after = w.render().final
        covered = np.abs(after - before).sum(axis=-1) > 0.05
        assert covered.sum() > 50
        assert (after[covered][:, 1] > after[covered][:, 0]).mean() > 0.9  # green now
    finally:
        w.close()


def test_mesh_change_brings_its_own_new_texture(tmp_path, gl_context):
    from conftest import PROJECTS
    from PIL import Image

    proj = tmp_path / "house"
    shutil.copytree(PROJECTS / "baker_house", proj)
    w = Workbench(proj, ctx=gl_context, size=(48, 40))
    w.render()
    w.watch()
    try:
        Image.new("RGB", (8, 8), (0, 0, 255)).save(proj / "blue.png")
        mtl = proj / "house.mtl"
        mtl.write_text(mtl.read_text().replace("house_diffuse.png", "blue.png"))
        obj = proj / "house.obj"
        atomic_write(obj, obj.read_text())  # the model is saved again with the new material
        reports = wait_reload(w)
        assert any(r.mesh for r in reports) and any("u_diffuse_map" in r.textures for r in reports)
        after = w.render().final
        covered = np.abs(after[..., :3] - np.array([0.55, 0.68, 0.82])).sum(axis=-1) > 0.05
        assert (after[covered][:, 2] > after[covered][:, 0]).mean() > 0.9  # blue now
    finally:
        w.close()
