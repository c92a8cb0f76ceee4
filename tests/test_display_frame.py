"""Frames kept on the GPU (Workbench.render(display=True)): the same values and displays
as the frames read back, the picked pixel by a 1x1 read, and stale frames refused."""

from __future__ import annotations

import numpy as np
import pytest

from shaderbench.core.errors import RenderError, ViewError
from shaderbench.workbench import Workbench

pytestmark = pytest.mark.gl

SIZE = (96, 72)


@pytest.fixture
def wb(gl_context, phong_project):
    with Workbench(phong_project, ctx=gl_context, size=SIZE) as w:
        assert w.compile()
        yield w


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32).view(np.uint32)


def test_display_frame_holds_what_the_read_back_frame_holds(wb):
    names = wb.view_names()[1:]
    eager = wb.render(views=names)
    kept = wb.render(views=names, display=True)
    assert kept.size == eager.size == SIZE
    assert set(kept.views) == set(eager.views) == set(names)
    assert set(kept.display) == {"final", *names}
    np.testing.assert_array_equal(bits(kept.final), bits(eager.final))
    for name in names:  # not-reached markers (from the depth) included, bit for bit
        np.testing.assert_array_equal(bits(kept.views[name]), bits(eager.views[name]))
    assert np.abs(kept.rgba8.astype(int) - eager.rgba8).max() <= 1


def test_gpu_display_equals_map_view(wb):
    names = wb.view_names()[1:]
    eager = wb.render(views=names)
    kept = wb.render(views=names, display=True)
    for name in names:
        cpu, gpu = wb.display_view(name, eager), wb.display_view(name, kept)
        assert gpu is kept.display[name]  # the GPU's, not recomputed
        assert np.abs(cpu.pixels.astype(int) - gpu.pixels).max() <= 1, name
        assert (cpu.mapping, cpu.nan, cpu.inf, cpu.negative, cpu.not_reached) == (
            gpu.mapping,
            gpu.nan,
            gpu.inf,
            gpu.negative,
            gpu.not_reached,
        )
        assert gpu.label == cpu.label
    assert kept.display["N"].not_reached > 0  # the background: found from the depth
    without = wb.render(views=names, display=True, overlays=False)
    off = wb.display_view("N", without, overlays=False).pixels.astype(int)
    assert np.abs(off - wb.display_view("N", eager, overlays=False).pixels).max() <= 1
    # a display asked with other overlays than rendered comes from the raw values
    assert wb.display_view("N", without, overlays=True).label == "signed [-1, 1]"


def test_picked_pixel_is_exact(wb):
    names = wb.view_names()[1:]
    eager = wb.render(views=names)
    kept = wb.render(views=names, display=True)
    for x, y in [(48, 36), (0, 0), (70, 20), (95, 71)]:
        for name in ["final", *names]:
            assert wb.view_value(name, kept, x, y) == wb.view_value(name, eager, x, y)
    assert wb.view_value("N", kept, 0, 0) is None  # background: not reached
    with pytest.raises(ViewError, match="outside"):
        wb.view_value("N", kept, 96, 0)


def test_picked_pixel_after_a_uniform_change(wb):
    names = ["diffuse", "specular"]
    before = wb.view_value("specular", wb.render(views=names, display=True), 40, 30)
    wb.set_uniform("u_shininess", 4.0)
    kept = wb.render(views=names, display=True)
    eager = wb.render(views=names)
    after = wb.view_value("specular", kept, 40, 30)
    assert after == wb.view_value("specular", eager, 40, 30)
    assert after != before


def test_other_draws_leave_the_kept_frame_alone(wb):
    kept = wb.render(views=["diffuse"], display=True)
    value = wb.view_value("diffuse", kept, 48, 36)
    wb.render(views=["diffuse"])  # a read-back render
    wb.inspect(48, 36)  # passes of its own
    assert wb.view_value("diffuse", kept, 48, 36) == value
    wb.render(views=["diffuse"], display=True)  # the next display frame draws over it
    with pytest.raises(RenderError, match="drawn over"):
        wb.view_value("diffuse", kept, 48, 36)


def test_thumbnails_while_dragging_keep_their_statistics_then_refine(wb):
    names = wb.view_names()[1:]
    sizes = {n: (24, 18) for n in names}
    first = wb.render(views=names, display=True, display_sizes=sizes)
    assert all(first.display[n].exact and first.display[n].size == (24, 18) for n in names)
    heat_before = first.display["color"].range
    wb.set_uniform("u_kd", 0.2)  # the colour's range shrinks
    dragging = wb.render(views=names, display=True, display_sizes=sizes, exact=False)
    shown = dragging.display["color"]
    assert not shown.exact and shown.range == heat_before  # kept while dragging
    assert wb.refine_display(dragging)
    exact = dragging.display["color"]
    assert exact.exact and exact.range != heat_before
    full = wb.display_view("color", wb.render(views=names))
    assert exact.range == pytest.approx(full.range, rel=1e-5)
    assert exact.not_reached == full.not_reached
    assert not wb.refine_display(dragging)  # nothing left to refine


def test_a_view_without_statistics_yet_samples_its_thumbnail(wb):
    names = ["diffuse"]
    frame = wb.render(views=names, display=True, display_sizes={"diffuse": (24, 18)}, exact=False)
    shown = frame.display["diffuse"]
    assert not shown.exact and shown.mapping == "unit"
    eager = wb.render(views=names)
    # the estimate of the not-reached count is of the right size (every 4th texel, x16)
    exact = wb.display_view("diffuse", eager).not_reached
    assert abs(shown.not_reached - exact) < 0.1 * exact


def test_membership_reads_nothing_back(wb, monkeypatch):
    from shaderbench.render.renderer import PassTargets

    kept = wb.render(views=["N", "diffuse"], display=True)

    def no_read(self, location):
        raise AssertionError("a membership test read a view back")

    monkeypatch.setattr(PassTargets, "read", no_read)
    assert "N" in kept.views and "diffuse" in kept.views
    assert "final" not in kept.views and "specular" not in kept.views
    assert "N" in kept.views.keys() and sorted(kept.views) == ["N", "diffuse"]


@pytest.mark.parametrize("views", [[], ["N", "specular"]])
@pytest.mark.parametrize("msaa", [1, 4])
def test_final_straight_into_8_bits_is_the_display_pass_image(wb, views, msaa):
    from dataclasses import replace

    if msaa > 1:
        m = wb.manifest
        wb._session.set_loaded(replace(m, render=replace(m.render, msaa=msaa)))
        wb._session.changed()
    full = wb.render(views=views, display=True)
    want = full.rgba8
    straight = wb.render(views=views, display=True, raw_final=False)
    got = straight.rgba8
    assert got.shape == want.shape == (SIZE[1], SIZE[0], 4)
    assert got.std() > 10  # a lit sphere, not a flat image
    # the same GL conversion to 8 bits, from the pass itself instead of a display pass;
    # with MSAA the samples are averaged after it (in 8 bits), not before: within 1/255
    if msaa == 1:
        np.testing.assert_array_equal(got, want)
    else:
        assert np.abs(got.astype(int) - want).max() <= 1
        assert (got != want).mean() < 0.05
    for name in views:  # the views of the pass are float and mapped as before
        np.testing.assert_array_equal(straight.display[name].pixels, full.display[name].pixels)
        assert wb.view_value(name, straight, 48, 36) == wb.view_value(name, full, 48, 36)
    with pytest.raises(RenderError, match="8 bits"):
        straight.final  # noqa: B018
    with pytest.raises(RenderError, match="8 bits"):
        straight.texel("final", 48, 36)


def test_views_are_shaded_at_their_thumbnails_size_while_dragging(wb):
    names = wb.view_names()[1:]
    sizes = {n: (24, 18) for n in names}
    exact = wb.render(views=names, display=True, display_sizes=sizes)
    assert exact.shaded is None and exact.passes == 1
    eager = wb.render(views=names)
    dragging = wb.render(views=names, display=True, display_sizes=sizes, exact=False)
    assert dragging.shaded == (24, 18) and dragging.passes == 2  # the final alone, the views
    for name in names:
        targets, _ = dragging.sources[name]
        assert targets.size == (24, 18)
        shown, want = dragging.display[name], exact.display[name]
        assert shown.size == want.size == (24, 18) and not shown.exact
        diff = np.abs(shown.pixels.astype(int) - want.pixels).max(axis=-1)
        assert np.mean(diff <= 8) > 0.85, name  # shaded a little off the texel centres
    # the final image is drawn in full, exactly
    np.testing.assert_array_equal(bits(dragging.final), bits(eager.final))
    assert wb.view_value("final", dragging, 48, 36) == wb.view_value("final", eager, 48, 36)
    # a view's texel is the sample of the grid covering the pixel: near the exact value
    near = np.array(wb.view_value("N", dragging, 48, 36))
    assert np.abs(near - np.array(wb.view_value("N", eager, 48, 36))).max() < 0.1
    with pytest.raises(RenderError, match="outside the 96x72 image"):
        dragging.texel("N", 96, 0)
    # when the drag pauses the views are drawn in full: the exact frame, in place
    assert wb.refine_display(dragging)
    assert dragging.shaded is None and dragging.sources["N"][0].size == SIZE
    for name in names:
        np.testing.assert_array_equal(dragging.display[name].pixels, exact.display[name].pixels)
    assert wb.view_value("N", dragging, 48, 36) == wb.view_value("N", eager, 48, 36)
    assert not wb.refine_display(dragging)


def test_views_shaded_smaller_keep_their_targets_from_frame_to_frame(wb):
    names = ["N", "diffuse"]
    sizes = {n: (24, 18) for n in names}
    frames = []
    for k in range(3):
        wb.set_uniform("u_kd", 0.3 + 0.1 * k)
        frames.append(wb.render(views=names, display=True, display_sizes=sizes, exact=False))
        assert frames[-1].shaded == (24, 18)
    textures = [(f.sources["N"][0].textures[1], f.sources["final"][0].textures[0]) for f in frames]
    assert textures[0] == textures[1] == textures[2]  # nothing made again while dragging
    assert wb.refine_display(frames[-1])


def test_large_thumbnails_share_the_final_images_pass(wb):
    names = ["N", "diffuse"]
    big = {n: (60, 45) for n in names}  # more than half the image: one pass is cheaper
    frame = wb.render(views=names, display=True, display_sizes=big, exact=False)
    assert frame.shaded is None and frame.passes == 1
    unsized = wb.render(views=names, display=True, exact=False)
    assert unsized.shaded is None


def test_u_resolution_is_the_pass_size_when_shaded_smaller(gl_context, tmp_path, phong_project):
    import shutil

    project = tmp_path / "p"
    shutil.copytree(phong_project, project)
    frag = project / "phong.frag"
    text = frag.read_text().replace(
        "uniform float u_shininess;", "uniform float u_shininess;\nuniform vec2 u_resolution;"
    )
    text = text.replace(
        "    vec3 color =", "    vec2 screen = gl_FragCoord.xy / u_resolution;\n    vec3 color ="
    )
    frag.write_text(text)
    with Workbench(project, ctx=gl_context, size=SIZE) as w:
        assert w.compile()
        sizes = {"screen": (24, 18)}
        eager = w.render(views=["screen"])
        dragging = w.render(views=["screen"], display=True, display_sizes=sizes, exact=False)
        assert dragging.shaded == (24, 18)
        small = dragging.views["screen"]
        assert small.shape == (18, 24, 4)
        # the same place on screen: the grid's value near the full image's there
        for x, y in [(48, 36), (30, 30), (60, 40)]:
            got = np.array(w.view_value("screen", dragging, x, y))[:2]
            want = np.array(w.view_value("screen", eager, x, y))[:2]
            assert np.abs(got - want).max() < 0.05, (x, y, got, want)


def test_the_final_image_does_not_change_when_a_drag_pauses_with_msaa(wb):
    from dataclasses import replace

    m = wb.manifest
    wb._session.set_loaded(replace(m, render=replace(m.render, msaa=4)))
    wb._session.changed()
    names = ["N", "diffuse"]
    sizes = {n: (24, 18) for n in names}
    dragging = wb.render(views=names, display=True, display_sizes=sizes, exact=False)
    assert dragging.shaded is not None
    during = dragging.rgba8.copy()
    assert wb.refine_display(dragging)
    np.testing.assert_array_equal(dragging.rgba8, during)  # no edge smoothing appears
