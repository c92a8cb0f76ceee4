"""Views shown from the GPU: display mapping and statistics as fullscreen passes.

A view's raw float target stays on the GPU. :class:`ViewDisplay` reduces it to the few
numbers the mapping needs (a pass writing one texel per 16x16 block, read back and finished
by ``imaging.viewstats``), then maps it to an RGBA8 texture (``resources/viewmap.glsl``, the
same mappings and overlays as ``imaging.viewmap.map_view``) that a GUI draws as it is.
Only the blocks' numbers come back to the CPU, and the display pixels when asked for
(:meth:`ViewDisplay.read`, for headless images).
"""

from __future__ import annotations

import functools
import importlib.resources
from dataclasses import dataclass

import moderngl
import numpy as np

from shaderbench.imaging.viewstats import ViewStats, choose_mapping, combine_blocks, view_label

__all__ = ["BLOCK", "DisplayView", "ViewDisplay", "viewmap_glsl"]

#: View texels per side of a statistics block (a 512x512 view: 128x128 blocks, which
#: llvmpipe shades in several tiles at once).
BLOCK = 4
_MODES = {"signed": 0, "unit": 1, "abs": 2, "heat": 3}
_FINAL_MODE = 4


@functools.lru_cache(maxsize=1)
def viewmap_glsl() -> str:
    """The display passes' source (package data ``resources/viewmap.glsl``)."""
    return (
        importlib.resources.files("shaderbench")
        .joinpath("resources", "viewmap.glsl")
        .read_text(encoding="utf-8")
    )


def _source(section: str, defines: dict[str, int]) -> str:
    lines = [f"#define {section}", *(f"#define SB_{k.upper()} {v}" for k, v in defines.items())]
    return "#version 330 core\n" + "\n".join(lines) + f"\n#line 1\n{viewmap_glsl()}"


def _display_size(view: tuple[int, int], asked: tuple[int, int] | None) -> tuple[int, int]:
    """The display's size: ``asked`` kept within 1 .. the view's size, None: the view's."""
    if asked is None:
        return view
    return (max(1, min(int(asked[0]), view[0])), max(1, min(int(asked[1]), view[1])))


def _set_scale(prog: moderngl.Program, view: tuple[int, int], out: tuple[int, int]) -> None:
    if "_sb_scale" in prog:
        prog["_sb_scale"].value = (view[0] / out[0], view[1] / out[1])


@dataclass
class DisplayView:
    """A view mapped for display, and what the mapping did (as ``MappedView`` says it).

    ``texture`` is RGBA8 of the view's size in GL's row order (bottom row first: draw it
    with v flipped); it belongs to the :class:`ViewDisplay` and is rewritten by its next
    ``show`` of the same name.
    """

    texture: moderngl.Texture
    mapping: str
    range: tuple[float, float] | None
    nan: int = 0
    inf: int = 0
    negative: int = 0
    not_reached: int = 0
    exact: bool = True  # the statistics read every texel (else a strided sample)

    @property
    def label(self) -> str:
        return view_label(self.mapping, self.range)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height)."""
        return int(self.texture.size[0]), int(self.texture.size[1])

    @property
    def pixels(self) -> np.ndarray:
        """The display pixels read back, (H, W, 4) uint8, top row first."""
        w, h = self.size
        data = np.frombuffer(self.texture.read(), dtype=np.uint8).reshape(h, w, 4)
        return np.ascontiguousarray(data[::-1])


class ViewDisplay:
    """The display passes of one context, their targets and the display textures by name."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        #: (section, defines) -> program and its VAO; each variant is compiled on first use
        self._programs: dict[tuple, tuple[moderngl.Program, moderngl.VertexArray]] = {}
        self._outputs: dict[str, tuple[moderngl.Texture, moderngl.Framebuffer]] = {}
        self._blocks: tuple[tuple[int, int], list[moderngl.Texture], moderngl.Framebuffer] | None
        self._blocks = None
        self._unbound: moderngl.Framebuffer | None = None

    # -- statistics ----------------------------------------------------------------------
    def stats(
        self,
        source: moderngl.Texture,
        components: int = 4,
        *,
        depth: moderngl.Texture | None = None,
        stride: int = 1,
    ) -> ViewStats:
        """Ranges and counts of a view target (R32F, RG32F or RGBA32F, ``components`` of
        the value's channels in use); ``depth``: the pass's depth texture, texels at 1.0
        being not reached. ``stride`` > 1 reads only every ``stride``-th texel of each row
        and column (``stride``² times less work): the counts then estimate the view's (each
        sample counted for ``stride``² texels) and ``exact`` is False."""
        stride = max(1, int(stride))
        w, h = source.size
        span = BLOCK * stride
        bw, bh = -(-w // span), -(-h // span)
        if self._blocks is None or self._blocks[0] != (bw, bh):
            self._drop_blocks()
            textures = [self.ctx.texture((bw, bh), 4, dtype="f4") for _ in range(2)]
            self._blocks = ((bw, bh), textures, self.ctx.framebuffer(textures))
        _, textures, fbo = self._blocks
        _, vao = self._variant("SB_STATS", source, components, depth, block=BLOCK, stride=stride)
        self._run(fbo, (bw, bh), vao)
        ranges, counts = (
            np.frombuffer(t.read(), dtype=np.float32).reshape(bh, bw, 4) for t in textures
        )
        return combine_blocks(ranges, counts, weight=stride * stride)

    # -- display -------------------------------------------------------------------------
    def show(
        self,
        name: str,
        source: moderngl.Texture,
        components: int = 4,
        mapping: str = "auto",
        value_range: tuple[float, float] | None = None,
        *,
        overlays: bool = True,
        depth: moderngl.Texture | None = None,
        stats: ViewStats | None = None,
        size: tuple[int, int] | None = None,
    ) -> DisplayView:
        """Map a view target into the display texture ``name`` (made or re-used).

        ``stats`` (from :meth:`stats`) saves the reduction when already known; ``auto`` and
        heat's automatic range need it, the other mappings only for the counts. ``size``
        makes a smaller display (a thumbnail; each pixel shows the texel at its centre:
        only the pixels shown are mapped); the statistics are of the whole view.
        """
        if mapping not in ("auto", *_MODES):
            raise ValueError(f"unknown mapping {mapping!r}; expected auto, {', '.join(_MODES)}")
        if stats is None:
            stats = self.stats(source, components, depth=depth)
        chosen, rng = choose_mapping(stats, mapping, value_range)
        out = _display_size(source.size, size)
        texture, fbo = self._output(name, out)
        prog, vao = self._variant(
            "SB_MAP", source, components, depth, mode=_MODES[chosen], overlays=int(overlays)
        )
        if "_sb_range" in prog:
            prog["_sb_range"].value = rng
        _set_scale(prog, source.size, out)
        self._run(fbo, out, vao)
        return DisplayView(
            texture,
            chosen,
            rng,
            stats.nan,
            stats.inf,
            stats.negative,
            stats.not_reached,
            stats.exact,
        )

    def show_final(
        self, name: str, source: moderngl.Texture, size: tuple[int, int] | None = None
    ) -> DisplayView:
        """The final image as rendered (``to_rgba8``: clamped, NaN as 0, alpha kept) into
        the display texture ``name`` (``size``: smaller, point sampled); no statistics."""
        out = _display_size(source.size, size)
        texture, fbo = self._output(name, out)
        prog, vao = self._variant("SB_MAP", source, 4, None, mode=_FINAL_MODE, overlays=0)
        _set_scale(prog, source.size, out)
        self._run(fbo, out, vao)
        return DisplayView(texture, "rgb", (0.0, 1.0), 0, 0, 0, 0)

    def read(self, view: DisplayView) -> np.ndarray:
        """The display pixels, (H, W, 4) uint8, top row first."""
        return view.pixels

    def drop(self, keep: set[str]) -> None:
        """Release the display textures whose names are not in ``keep``."""
        for name in [n for n in self._outputs if n not in keep]:
            for obj in reversed(self._outputs.pop(name)):
                obj.release()

    def release(self) -> None:
        self.drop(set())
        self._drop_blocks()
        for prog, vao in self._programs.values():
            vao.release()
            prog.release()
        self._programs.clear()

    # -- internals -----------------------------------------------------------------------
    def _output(
        self, name: str, size: tuple[int, int]
    ) -> tuple[moderngl.Texture, moderngl.Framebuffer]:
        held = self._outputs.get(name)
        if held is not None and held[0].size == size:
            return held
        if held is not None:
            self.drop({n for n in self._outputs if n != name})  # this one: of another size
        texture = self.ctx.texture(size, 4)
        texture.filter = (moderngl.LINEAR, moderngl.NEAREST)  # shrunk smooth, enlarged exact
        texture.repeat_x = texture.repeat_y = False
        held = (texture, self.ctx.framebuffer([texture]))
        self._outputs[name] = held
        return held

    def _drop_blocks(self) -> None:
        if self._blocks is not None:
            _, textures, fbo = self._blocks
            fbo.release()
            for t in textures:
                t.release()
            self._blocks = None

    def _variant(
        self,
        section: str,
        source: moderngl.Texture,
        components: int,
        depth: moderngl.Texture | None,
        **defines: int,
    ) -> tuple[moderngl.Program, moderngl.VertexArray]:
        """The pass's program for these inputs (compiled once), its textures bound."""
        stored = int(source.components)
        if stored not in (1, 2, 4):
            raise ValueError(f"a view target has 1, 2 or 4 channels, not {stored}")
        full = {"stored": stored, "n": int(components), "depth": int(depth is not None)}
        full.update(defines)
        key = (section, tuple(sorted(full.items())))
        held = self._programs.get(key)
        if held is None:
            prog = self.ctx.program(
                vertex_shader=_source("SB_VERTEX", {}), fragment_shader=_source(section, full)
            )
            held = (prog, self.ctx.vertex_array(prog, []))
            self._programs[key] = held
        prog = held[0]
        source.use(location=0)
        prog["_sb_src"].value = 0
        if depth is not None:
            depth.compare_func = ""  # read the depth values themselves
            depth.use(location=1)
            prog["_sb_depth"].value = 1
        return held

    def _run(
        self, fbo: moderngl.Framebuffer, size: tuple[int, int], vao: moderngl.VertexArray
    ) -> None:
        ctx = self.ctx
        previous = ctx.fbo
        try:
            fbo.use()
            ctx.viewport = (0, 0, *size)
            ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
            vao.render(moderngl.TRIANGLES, vertices=3)
        finally:
            if previous is not None and not isinstance(previous.mglo, moderngl.InvalidObject):
                previous.use()
            else:
                if self._unbound is None:
                    self._unbound = ctx.detect_framebuffer(0)
                self._unbound.use()
