"""Drawing: one pass of a program with the session's mesh, textures and uniforms, and a
frame of the final image with the views asked for (one pass per batch of views)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from shaderbench.imaging.viewmap import components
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
    ) -> tuple[dict[str, Any], DrawOptions, list[int]]:
        """Mesh, textures and uniforms ready for ``program``: (draw arguments, options,
        channels of each location). ``report=False``: the uniform checks leave the
        session's warnings alone (a program drawn beside the one in use). ``final_rgba8``:
        the options draw the final image into 8 bits (``DrawOptions.final_rgba8``)."""
        from shaderbench.render.renderer import DrawOptions

        gpu = self._assets.ensure_mesh()
        textures = self._assets.ensure_textures(program)
        ranges = self._assets.draw_ranges(program)  # one per part of the mesh
        folded = self._specializer.folded_for(program)
        self._uniforms.checked(program, folded=folded, report=report)
        m = self._session.manifest
        opts = m.render
        options = DrawOptions(
            opts.cull, opts.depth_test, opts.msaa, opts.wireframe, m.clear_color, final_rgba8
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
    ) -> PassTargets:
        """One pass of ``program`` left on the GPU in the display slot ``slot``
        (``final_rgba8``: its final image straight into 8 bits, see ``DrawOptions``)."""
        args, options, comps = self._prepare(program, outputs, final_rgba8=final_rgba8)
        return self._gl.renderer.draw_kept(
            **args, size=self._session.size, outputs=comps, options=options, slot=("frame", slot)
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
        :meth:`Workbench.render`)."""
        from shaderbench.render.display import DisplayFrame
        from shaderbench.render.timing import wall_timed
        from shaderbench.render.viewpass import DisplayView

        sizes = display_sizes or {}
        batches = self._batches(views, size) or [[]]
        frame = DisplayFrame(self._session.size, passes=len(batches), overlays=overlays)
        self._last_straight = not raw_final
        special = self._specializer
        special.begin_frame()
        for slot, batch in enumerate(batches):
            program, outputs = self._views.program_for(batch)
            program = special.swap(program)  # the specialised copy, when one is ready

            def one_pass(program=program, outputs=outputs, slot=slot) -> None:
                straight = not raw_final and slot == 0
                targets = self.kept_pass(program, outputs, slot, final_rgba8=straight)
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

            _, seconds = wall_timed(self._gl.ctx, one_pass)
            frame.pass_s.append(seconds)
        frame.render_s = sum(frame.pass_s)
        self._gl.display.drop(set(frame.sources))  # the display textures in use
        return frame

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
            if not exact and shown_at is not None:
                w, h = texture.size
                stride = max(1, min(w // max(1, shown_at[0]), h // max(1, shown_at[1])))
            stats = display.stats(texture, comps, depth=targets.depth, stride=stride)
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
        passes kept on the GPU are mapped again, nothing is drawn); True if any was."""
        names = [n for n, v in frame.display.items() if not getattr(v, "exact", True)]
        if not names or not all(frame.sources[n][0].current for n in names):
            return False
        for name in names:
            self._show(frame, name, True)
        return True
