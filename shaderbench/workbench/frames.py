"""Drawing: one pass of a program with the session's mesh, textures and uniforms, and a
frame of the final image with the views asked for (one pass per batch of views)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from shaderbench.imaging.viewmap import components
from shaderbench.imaging.viewstats import scaled_counts
from shaderbench.workbench.views import FINAL

if TYPE_CHECKING:
    from shaderbench.glsl.instrument import Probe
    from shaderbench.render.display import DisplayFrame
    from shaderbench.render.program import CompiledProgram
    from shaderbench.render.renderer import DrawOptions, Frame, PassTargets
    from shaderbench.workbench.assets import Assets
    from shaderbench.workbench.compile import Compiler
    from shaderbench.workbench.gl import GlObjects
    from shaderbench.workbench.session import Session
    from shaderbench.workbench.specialize import Specializer
    from shaderbench.workbench.uniforms import Uniforms
    from shaderbench.workbench.views import Views

__all__ = ["Frames"]


class Frames:
    """Draws passes and frames from the parts of a Workbench."""

    def __init__(
        self,
        session: Session,
        gl: GlObjects,
        compiler: Compiler,
        assets: Assets,
        uniforms: Uniforms,
        views: Views,
        specializer: Specializer,
    ):
        self._session = session
        self._specializer = specializer
        self._gl = gl
        self._compiler = compiler
        self._assets = assets
        self._uniforms = uniforms
        self._views = views
        #: (view, channels) -> the statistics of its last exact display (kept while dragging)
        self._last_stats: dict[tuple[str, int], Any] = {}
        #: whether the last display frame drew its final image into 8 bits (warm does too)
        self._last_straight = False

    def _prepare(
        self,
        program: CompiledProgram,
        outputs: Sequence[tuple[Probe, int, str | None]],
        report: bool = True,
        final_rgba8: bool = False,
        size: tuple[int, int] | None = None,
        single_sample: bool = False,
    ) -> tuple[dict[str, Any], DrawOptions, list[int]]:
        """Mesh, textures and uniforms ready for ``program``: (draw arguments, options,
        channels of each location). ``report=False``: the uniform checks leave the
        session's warnings alone (a program drawn beside the one in use). ``final_rgba8``:
        the options draw the final image into 8 bits (``DrawOptions.final_rgba8``).
        ``size``: the pass's pixels when not the session's (``u_resolution`` follows).
        ``single_sample``: without the manifest's MSAA."""
        from shaderbench.render.renderer import DrawOptions

        gpu = self._assets.ensure_mesh()
        textures = self._assets.ensure_textures(program)
        ranges = self._assets.draw_ranges(program)  # one per part of the mesh
        folded = self._specializer.folded_for(program)
        self._uniforms.checked(program, folded=folded, report=report, size=size)
        m = self._session.manifest
        opts = m.render
        msaa = 1 if single_sample else opts.msaa
        options = DrawOptions(
            opts.cull, opts.depth_test, msaa, opts.wireframe, m.clear_color, final_rgba8
        )
        n = 1 + max((loc for _, loc, _ in outputs), default=0)
        comps = [4] * n  # the user's own outputs: RGBA
        for _, loc, glsl_type in outputs:
            c = components(glsl_type)
            comps[loc] = 4 if c > 2 else c  # RGB32F is not color-renderable everywhere
        self._assets.needs()  # an input nothing feeds: one clear error, not a GL one
        iface = self._compiler.interface
        args = {
            "program": program,
            "gpu": gpu,
            "textures": textures,
            "ranges": ranges,
            "attributes": iface.attribute_map if iface is not None else None,
        }
        return args, options, comps

    def draw_pass(
        self,
        program: CompiledProgram,
        outputs: Sequence[tuple[Probe, int, str | None]],
        pixel: tuple[int, int] | None = None,
        *,
        read: bool = True,
        report: bool = True,
        final_rgba8: bool = False,
    ) -> tuple[list[np.ndarray], float]:
        """One pass of ``program``; ``outputs`` are its view locations. (images, seconds)
        ``report=False``: the session's uniform warnings are left alone. ``final_rgba8``
        (with ``read=False``): the final image drawn into 8 bits (``DrawOptions``)."""
        args, options, comps = self._prepare(program, outputs, report, final_rgba8)
        renderer = self._gl.renderer
        return renderer.timed(
            renderer.draw,
            **args,
            size=self._session.size,
            outputs=comps,
            options=options,
            pixel=pixel,
            read=read,
        )

    def kept_pass(
        self,
        program: CompiledProgram,
        outputs: Sequence[tuple[Probe, int, str | None]],
        slot: int,
        final_rgba8: bool = False,
        size: tuple[int, int] | None = None,
        single_sample: bool = False,
    ) -> PassTargets:
        """One pass of ``program`` left on the GPU in the display slot ``slot``
        (``final_rgba8``: its final image straight into 8 bits, see ``DrawOptions``;
        ``size``: drawn at that size, of the image's aspect, instead of the image's;
        ``single_sample``: without the manifest's MSAA, as a pass with views draws)."""
        args, options, comps = self._prepare(
            program, outputs, final_rgba8=final_rgba8, size=size, single_sample=single_sample
        )
        return self._gl.renderer.draw_kept(
            **args,
            size=size or self._session.size,
            outputs=comps,
            options=options,
            slot=("frame", slot),
        )

    def accumulate(self, uniform_sets: Sequence[Mapping[str, Any]]) -> np.ndarray:
        """The sum of the final images of one draw per set of uniform values (each over the
        session's values): (H, W, 4) float32, added up on the GPU and read back once; 0
        where nothing was drawn. The general program draws (no views, no MSAA)."""
        from shaderbench.render.renderer import DrawOptions

        program = self._compiler.require_program()
        gpu = self._assets.ensure_mesh()
        textures = self._assets.ensure_textures(program)
        ranges = self._assets.draw_ranges(program)

        def before(i: int) -> None:
            if i == 0:  # every uniform once, then only those that change
                self._uniforms.checked(program, values=uniform_sets[0])
            else:
                self._uniforms.write(program, uniform_sets[i])

        m = self._session.manifest
        opts = m.render
        options = DrawOptions(opts.cull, opts.depth_test, 1, False, m.clear_color)
        return self._gl.renderer.accumulate(
            program,
            gpu,
            textures,
            size=self._session.size,
            count=len(uniform_sets),
            before=before,
            options=options,
            ranges=ranges,
        )

    def render(self, views: Sequence[str] | None, size: tuple[int, int] | None) -> Frame:
        """The final image and the named views, with the last good program (see
        :meth:`Workbench.render`)."""
        from shaderbench.render.renderer import Frame

        batches = self._batches(views, size)
        frame = Frame(final=np.zeros((0, 0, 4), np.float32))
        special = self._specializer
        special.begin_frame()
        if not batches:
            program, outputs = self._views.program_for(())
            (final,), seconds = self.draw_pass(special.swap(program), outputs)
            frame.final, frame.render_s, frame.pass_s = final, seconds, [seconds]
            return frame
        frame.passes = len(batches)
        for batch in batches:
            program, outputs = self._views.program_for(batch)
            images, seconds = self.draw_pass(special.swap(program), outputs)
            frame.pass_s.append(seconds)
            if not frame.final.size:
                frame.final = images[0]
            for probe, location, _ in outputs:
                frame.views[probe.name] = images[location]
        frame.render_s = sum(frame.pass_s)
        return frame

    def _batches(
        self, views: Sequence[str] | None, size: tuple[int, int] | None
    ) -> list[list[Probe]]:
        self._compiler.require_program()
        if size is not None and size != self._session.size:
            self._session.size_override = size
        wanted = [self._views.view(n) for n in (views or ()) if n != FINAL]
        batches = self._views.probe_batches([v.probe for v in wanted if v.probe is not None])
        self._views.last_batches = batches
        return batches

    def idle(self) -> bool:
        """One step of the compiler's idle work (see :meth:`Workbench.idle`), and the
        program it made drawn once; whether there was one."""
        c = self._compiler
        done = c.idle()
        twin = c.tweaks.twin
        if done == "twin" and twin is not None:
            self.warm(twin.program, twin.stages)
        elif done == "compiled" and c.program is not None:
            self._views.shader_info  # noqa: B018 - read the new text's locals now, not at a save
            self.warm(c.program, c.stages)
        return done is not None

    def warm(self, program: CompiledProgram, stages: dict[str, Any]) -> None:
        """Draw ``program`` (and its instrumented copies for the last frame's views) once,
        reading nothing: llvmpipe compiles a program's machine code at its first draw, so
        a later frame does not wait for it. Into targets of the last display frame's
        formats: the machine code is made for those (an 8-bit final image is another)."""
        for k, batch in enumerate(self._views.last_batches or [[]]):
            prog, outputs = self._views.program_for(batch, base=(program, stages))
            straight = k == 0 and self._last_straight
            self.draw_pass(prog, outputs, read=False, final_rgba8=straight)

    def render_display(
        self,
        views: Sequence[str] | None,
        size: tuple[int, int] | None,
        overlays: bool,
        display_sizes: Mapping[str, tuple[int, int]] | None = None,
        exact: bool = True,
        raw_final: bool = True,
    ) -> DisplayFrame:
        """The final image and the named views drawn, mapped and kept on the GPU (see
        :meth:`Workbench.render`). Not ``exact`` (a drag), with every view shown at most
        half the image's size: the final image is drawn alone and the views in passes of
        their own at the size they are shown (``DisplayFrame.shaded``), a fraction of the
        pixels; :meth:`refine_display` draws them in full when the drag pauses."""
        from shaderbench.render.display import DisplayFrame
        from shaderbench.render.timing import wall_timed

        sizes = dict(display_sizes or {})
        batches = self._batches(views, size) or [[]]
        shade = None if exact else self._shade_size(batches, sizes)
        # (display slot, probes, pass size)
        if shade is None:
            plan = [(k, b, None) for k, b in enumerate(batches)]
        else:  # the final image alone, in full; the views at the shading size
            plan = [(0, [], None), *((k + 1, b, shade) for k, b in enumerate(batches))]
        frame = DisplayFrame(self._session.size, passes=len(plan), overlays=overlays)
        frame.shaded, frame.request = shade, (tuple(views or ()), sizes)
        self._last_straight = not raw_final
        self._specializer.begin_frame()
        for slot, batch, at in plan:
            program, outputs = self._views.program_for(batch)
            program = self._specializer.swap(program)  # the specialised copy, when ready

            def one_pass(program=program, outputs=outputs, slot=slot, at=at) -> None:
                self._display_pass(frame, program, outputs, slot, at, exact, raw_final)

            _, seconds = wall_timed(self._gl.ctx, one_pass)
            frame.pass_s.append(seconds)
        frame.render_s = sum(frame.pass_s)
        self._gl.display.drop(set(frame.sources))  # the display textures in use
        return frame

    def _shade_size(
        self, batches: list[list[Probe]], sizes: Mapping[str, tuple[int, int]]
    ) -> tuple[int, int] | None:
        """The size to shade the views at while dragging: the image's, scaled down to hold
        the largest display of them; None when one has no display size or it is not at most
        half the image's (then one pass draws everything)."""
        shown = [sizes.get(p.name) for b in batches for p in b]
        if not shown or any(s is None for s in shown):
            return None
        w, h = self._session.size
        scale = max(max(s[0] / w, s[1] / h) for s in shown if s is not None)
        if scale > 0.5:
            return None
        return (max(1, math.ceil(w * scale)), max(1, math.ceil(h * scale)))

    def _display_pass(
        self,
        frame: DisplayFrame,
        program: CompiledProgram,
        outputs: Sequence[tuple[Probe, int, str | None]],
        slot: int,
        at: tuple[int, int] | None,
        exact: bool,
        raw_final: bool,
    ) -> None:
        """One kept pass of ``frame`` (``at``: drawn at that size, for its views only),
        its final image and views mapped for display."""
        from shaderbench.render.viewpass import DisplayView

        straight = not raw_final and slot == 0
        # the final image drawn alone beside views shaded smaller is single-sampled, as the
        # pass with the views draws it when the drag pauses: the image does not change then
        alone = frame.shaded is not None and slot == 0
        targets = self.kept_pass(
            program, outputs, slot, final_rgba8=straight, size=at, single_sample=alone
        )
        sizes = frame.request[1]
        if straight:  # drawn as the display shows it: the target is the display
            frame.display[FINAL] = DisplayView(targets.textures[0], "rgb", (0.0, 1.0))
        elif slot == 0:
            frame.sources[FINAL] = (targets, 0)
            frame.display[FINAL] = self._gl.display.show_final(
                FINAL, targets.textures[0], sizes.get(FINAL)
            )
        for probe, location, glsl_type in outputs:
            frame.sources[probe.name] = (targets, location)
            frame.shown[probe.name] = (components(glsl_type), sizes.get(probe.name))
            self._show(frame, probe.name, exact)

    def _show(self, frame: DisplayFrame, name: str, exact: bool) -> None:
        """Map view ``name`` of ``frame`` into its display texture. Not ``exact``: the view
        keeps the statistics (so the mapping and range) of its last exact display, or, for a
        view without one, gets them from one texel per display pixel; nothing is read back."""
        from dataclasses import replace

        targets, location = frame.sources[name]
        comps, shown_at = frame.shown[name]
        view = self._views.view(name)
        texture = targets.textures[location]
        display = self._gl.display
        last = self._last_stats.get((name, comps))
        if not exact and last is not None:
            stats = replace(last, exact=False)
        else:
            stride = 1
            w, h = texture.size
            if not exact and shown_at is not None:
                stride = max(1, min(w // max(1, shown_at[0]), h // max(1, shown_at[1])))
            stats = display.stats(texture, comps, depth=targets.depth, stride=stride)
            if targets.size != frame.size:  # shaded smaller: the counts estimate the view's
                stats = scaled_counts(stats, frame.size[0] * frame.size[1] / (w * h))
            if stats.exact:
                self._last_stats[(name, comps)] = stats
        frame.display[name] = display.show(
            name,
            texture,
            comps,
            view.mapping,
            view.range,
            overlays=frame.overlays,
            depth=targets.depth,
            stats=stats,
            size=shown_at,
        )

    def refine_display(self, frame: DisplayFrame) -> bool:
        """Give the views of ``frame`` whose statistics were sampled their exact ones (the
        passes kept on the GPU are mapped again, nothing is drawn; views shaded smaller
        while dragging are drawn again in full, with the final image); True if any was."""
        names = [n for n, v in frame.display.items() if not getattr(v, "exact", True)]
        if not names or not all(frame.sources[n][0].current for n in names):
            return False
        if frame.shaded is not None:
            views, sizes = frame.request
            raw_final = FINAL in frame.sources
            frame.adopt(self.render_display(views, None, frame.overlays, sizes, True, raw_final))
            return True
        for name in names:
            self._show(frame, name, True)
        return True
