"""Tweak mode in the Workbench: a save or an editor text that changes only numbers is drawn
by the twin (no compile), then compiled when idle, with the same image."""

from __future__ import annotations

import numpy as np
import pytest

from shaderbench.workbench import Workbench

pytestmark = pytest.mark.gl

SIZE = (96, 72)
TAIL = "frag_color = vec4(color, 1.0);"


@pytest.fixture
def wb(gl_context, project):
    with Workbench(project, ctx=gl_context, size=SIZE) as w:
        assert w.compile()
        w.render(views=["diffuse", "specular"])
        while w.idle():  # the twin, drawn once
            pass
        yield w


def save(wb: Workbench, old: str, new: str):
    frag = wb.manifest.shaders.fragment
    text = frag.read_text()
    assert old in text
    frag.write_text(text.replace(old, new, 1))
    return wb.reload({frag})


def count_compiles(monkeypatch) -> list[str]:
    import shaderbench.render.program as program

    seen: list[str] = []
    real = program.compile_program

    def counting(ctx, stages):
        seen.append(stages["fragment"].code)
        return real(ctx, stages)

    monkeypatch.setattr(program, "compile_program", counting)
    return seen


def test_literal_save_draws_without_a_compile_then_compiles_when_idle(wb, monkeypatch):
    compiles = count_compiles(monkeypatch)
    before = wb.render().final.copy()
    report = save(wb, TAIL, "frag_color = vec4(color * 0.5, 1.0);")  # structural
    assert report.compiled and not wb.tweaking and len(compiles) == 1
    while wb.idle():
        pass
    compiles.clear()
    program = wb.program
    report = save(wb, "color * 0.5", "color * 0.25")  # numbers only
    assert report.compiled and wb.tweaking
    assert compiles == [] and wb.program is program  # nothing compiled
    assert np.abs(wb.render().final - before).max() > 0.01 and compiles == []
    tweaked = wb.render(views=["diffuse"])  # a new set of views: its instrumented twin
    compiles.clear()
    sphere = np.any(before[..., :3] != before[0, 0, :3], axis=-1)  # not the background
    assert sphere.sum() > 1000
    scaled = before[..., :3] * np.float32(0.25)
    assert np.abs(tweaked.final[sphere, :3] - scaled[sphere]).max() < 1e-5
    assert wb.idle()  # now the text is compiled for real, and drawn once with the views
    # of the last frame (its instrumented copy compiled too), so the next frame waits for
    # no compile
    assert not wb.tweaking and len(compiles) == 2 and "color * 0.25" in compiles[0]
    assert "color * 0.25" in compiles[1] and compiles[1] != compiles[0]
    assert wb.program is not program
    real = wb.render(views=["diffuse"])
    np.testing.assert_allclose(real.final, tweaked.final, atol=1e-6)
    np.testing.assert_allclose(real.views["diffuse"], tweaked.views["diffuse"], atol=1e-6)
    assert not wb.idle()  # the twin still fits this text: nothing left to do


def test_every_literal_in_main_follows(wb, monkeypatch):
    compiles = count_compiles(monkeypatch)
    base = wb.render(views=["diffuse", "specular"])
    save(wb, "max(-dot(N, L), 0.0)", "max(-dot(N, L), 0.3)")
    assert wb.tweaking and compiles == []
    frame = wb.render(views=["diffuse", "specular"])
    d = frame.views["diffuse"][..., 0]
    reached = ~np.isnan(base.views["diffuse"][..., 0])
    assert d[reached].min() == pytest.approx(0.3)
    # the picked pixel's values follow too (display frames: a 1x1 read)
    kept = wb.render(views=["diffuse"], display=True)
    x, y = 48, 36
    assert wb.view_value("diffuse", kept, x, y) == wb.view_value("diffuse", frame, x, y)
    wb.idle()
    real = wb.render(views=["diffuse", "specular"])
    np.testing.assert_allclose(real.views["diffuse"], frame.views["diffuse"], atol=1e-6)
    np.testing.assert_allclose(real.final, frame.final, atol=1e-6)


@pytest.mark.parametrize(
    ("old", "new"),
    [
        (TAIL, "frag_color = vec4(color * 2.0, 1.0);"),  # code added
        (TAIL, "frag_color = vec4(color, 1);"),  # float -> int
        ("out vec4 frag_color;", "layout(location = 0) out vec4 frag_color;"),
    ],
)
def test_other_edits_compile(wb, monkeypatch, old, new):
    compiles = count_compiles(monkeypatch)
    report = save(wb, old, new)
    assert not wb.tweaking
    assert len(compiles) == 1 or not report.compiled


def test_array_size_edit_compiles(wb, monkeypatch):
    frag = wb.manifest.shaders.fragment
    text = frag.read_text().replace(
        "    frag_color = vec4(color, 1.0);",
        "    float w[2] = float[2](0.5, 0.5);\n    frag_color = vec4(color * (w[0] + w[1]), 1.0);",
    )
    frag.write_text(text)
    assert wb.reload({frag}).compiled
    while wb.idle():
        pass
    compiles = count_compiles(monkeypatch)
    frag.write_text(text.replace("w[0] + w[1]", "w[1] + w[1]"))  # an index: not a literal edit
    assert wb.reload({frag}).compiled and not wb.tweaking and len(compiles) == 1
    compiles.clear()
    frag.write_text(text.replace("float[2](0.5, 0.5)", "float[2](0.25, 0.5)"))  # a value
    assert wb.reload({frag}).compiled and wb.tweaking and compiles == []


def test_unsaved_editor_text_follows_too(wb, monkeypatch):
    frag = wb.manifest.shaders.fragment
    text = frag.read_text().replace(TAIL, "frag_color = vec4(color * 0.5, 1.0);")
    assert wb.compile(read=lambda p: text if p == frag else p.read_text())
    while wb.idle():
        pass
    compiles = count_compiles(monkeypatch)
    edited = text.replace("color * 0.5", "color * 0.9")
    assert wb.compile(read=lambda p: edited if p == frag else p.read_text())
    assert wb.tweaking and compiles == []
    generation = wb.generation
    # back to the compiled text: the real program draws again, nothing compiles
    assert wb.compile(read=lambda p: text if p == frag else p.read_text())
    assert not wb.tweaking and compiles == [] and wb.generation > generation


def test_uniforms_still_apply_through_the_twin(wb):
    save(wb, TAIL, "frag_color = vec4(color * 0.5, 1.0);")
    while wb.idle():
        pass
    save(wb, "color * 0.5", "color * 0.6")
    assert wb.tweaking
    a = wb.render().final.copy()
    wb.set_uniform("u_kd", 0.1)
    b = wb.render().final
    assert np.abs(a - b).max() > 0.05
    assert not [w for w in wb.warnings if "_sb_lit" in w.message]
