"""The renderer: one draw of a mesh with a program into float32 targets, read back as arrays.

This package is the only one that imports moderngl. Everything it returns is numpy:
images are ``(H, W, 4) float32``, top row first (flipped from GL's bottom-up in
:func:`_read_rgba32f`, the one place that flips read-backs). :meth:`Renderer.draw_kept`
leaves a pass on the GPU instead (:class:`PassTargets`: shown from there by
``render/viewpass``, read a texel or an image at a time).

A draw is one pass: the targets cleared once, then one draw call per :class:`DrawRange`
(a model's material parts, each with its own textures; one range covering the whole
mesh otherwise), the same state for all.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import moderngl
import numpy as np

from shaderbench.core.errors import RenderError
from shaderbench.geometry.mesh import ATTRIBUTES, MESH_ATTRIBUTE_NAMES, Mesh
from shaderbench.glsl.instrument import NOT_REACHED_BITS
from shaderbench.render.program import CompiledProgram, UniformInfo
from shaderbench.render.resources import TEXTURE_ANISOTROPY, GpuMesh, TextureOptions, make_texture
from shaderbench.render.timing import wall_timed

__all__ = [
    "TEXTURE_ANISOTROPY",
    "DrawOptions",
    "DrawRange",
    "Frame",
    "GpuMesh",
    "PassTargets",
    "Renderer",
    "TextureOptions",
    "to_rgba8",
    "uniform_bytes",
]

#: The float whose bits are ``glsl.instrument.NOT_REACHED_BITS`` (a quiet-NaN payload).
_NOT_REACHED = float(np.array([NOT_REACHED_BITS], dtype=np.uint32).view(np.float32)[0])


@dataclass(frozen=True)
class DrawOptions:
    """Fixed-function state of a draw."""

    cull: str = "back"  # "back" | "front" | "none"
    depth_test: bool = True
    msaa: int = 1
    wireframe: bool = False
    clear_color: tuple[float, float, float, float] = (0.08, 0.08, 0.1, 1.0)
    #: location 0 (the final image) drawn straight into RGBA8, as a file shows it (clamped,
    #: rounded; GL's float to unsigned-normalized conversion, the one the display pass
    #: writes through; with MSAA the samples are averaged after it, within 1/255): no
    #: float values kept, about half the cost of a float32 target mapped afterwards. For
    #: images only written out; reading location 0 raises.
    final_rgba8: bool = False


@dataclass(frozen=True)
class DrawRange:
    """One run of the index buffer drawn with its own textures (a model's material part).

    first    : the first index (3 per triangle) into the uint32 index buffer
    count    : the number of indices; -1: to the end of the buffer
    textures : sampler uniform name -> texture, bound for this range over the draw's own
    """

    first: int = 0
    count: int = -1
    textures: Mapping[str, moderngl.Texture] = field(default_factory=dict)


#: The whole index buffer with the draw's own textures.
WHOLE = DrawRange()


@dataclass
class Frame:
    """One rendered frame.

    final : (H, W, 4) float32, the program's own output (location 0), top row first
    views : name -> (H, W, 4) float32 raw view values (see ``glsl.instrument`` for encoding)
    render_s : wall time of the draw calls and read-backs, seconds (``ctx.finish()`` included)
    pass_s : the same for each pass (one pass per batch of views)
    """

    final: np.ndarray
    views: dict[str, np.ndarray] = field(default_factory=dict)
    render_s: float = 0.0
    passes: int = 1
    pass_s: list[float] = field(default_factory=list)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height)."""
        return int(self.final.shape[1]), int(self.final.shape[0])

    @property
    def rgba8(self) -> np.ndarray:
        """The final image as (H, W, 4) uint8, clamped and rounded (alpha kept)."""
        return to_rgba8(self.final)


def to_rgba8(image: np.ndarray) -> np.ndarray:
    """(H, W, 4) float in [0, 1] -> uint8, rounding to nearest; NaN becomes 0."""
    img = np.nan_to_num(np.asarray(image, dtype=np.float32), nan=0.0, posinf=1.0, neginf=0.0)
    return (np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


@dataclass
class _Target:
    size: tuple[int, int]
    components: tuple[int, ...]  # channels of each color attachment (location order)
    samples: int
    fbo: moderngl.Framebuffer
    first: moderngl.Framebuffer | None  # location 0 alone, to clear it apart from the views
    textures: list[moderngl.Texture]
    resolve: moderngl.Framebuffer | None
    objects: list[object]
    depth: moderngl.Texture | None = None  # the depth as a texture (not with MSAA)
    drawn: int = 0  # the serial of the last draw into it
    masked: bool = False  # the views' not-reached pixels are where the depth kept 1.0
    final_rgba8: bool = False  # location 0 is RGBA8 (DrawOptions.final_rgba8)

    def release(self) -> None:
        for obj in self.objects:
            obj.release()  # type: ignore[attr-defined]


@dataclass
class PassTargets:
    """One pass left on the GPU by :meth:`Renderer.draw_kept`.

    ``textures[k]`` holds location ``k`` (``components[k]`` channels, GL's rows: bottom row
    first); ``depth`` is the depth texture when the views' not-reached pixels are to be
    found from it (it kept its clear value 1.0), else None. Valid while :attr:`current`:
    the next kept draw into the same slot draws over it.
    """

    _target: _Target
    serial: int

    @property
    def current(self) -> bool:
        return self._target.drawn == self.serial

    @property
    def size(self) -> tuple[int, int]:
        return self._target.size

    @property
    def components(self) -> tuple[int, ...]:
        return self._target.components

    @property
    def textures(self) -> list[moderngl.Texture]:
        return self._target.textures

    @property
    def depth(self) -> moderngl.Texture | None:
        return self._target.depth if self._target.masked else None

    def _check(self, location: int | None = None) -> None:
        if not self.current:
            raise RenderError("this frame was drawn over by a later one: render it again")
        if self._target.final_rgba8 and location in (0, None):
            raise RenderError(
                "this pass's final image was drawn into 8 bits (DrawOptions.final_rgba8): "
                "it has no float values to read"
            )

    def read(self, location: int) -> np.ndarray:
        """Location ``location`` as (H, W, 4) float32, top row first (views widened and
        not-reached pixels marked, as :meth:`Renderer.draw` returns them)."""
        self._check(location)
        image = _read_rgba32f(self.textures[location])
        if location and self.depth is not None:
            image[_empty(self._fbo(), None, self.size)] = _NOT_REACHED
        return image

    def read_texel(self, location: int, x: int, y: int) -> np.ndarray:
        """The texel (4,) float32 of location ``location`` at (x, y) from the top-left."""
        self._check(location)
        w, h = self.size
        if not (0 <= x < w and 0 <= y < h):
            raise RenderError(f"pixel ({x}, {y}) is outside the {w}x{h} image")
        viewport = (x, h - 1 - y, 1, 1)
        c = self.components[location]
        raw = self._fbo().read(viewport=viewport, components=c, attachment=location, dtype="f4")
        texel = _widen(np.frombuffer(raw, dtype=np.float32).reshape(1, 1, c))[0, 0]
        if location and self.depth is not None and _empty(self._fbo(), viewport, (1, 1)).any():
            texel[:] = _NOT_REACHED
        return texel

    def read_all(self, pixel: tuple[int, int] | None = None) -> list[np.ndarray]:
        """Every location as (H, W, 4) float32, or only texel ``pixel`` as (1, 1, 4)."""
        self._check()
        n = len(self.components)
        if pixel is not None:
            return [self.read_texel(k, *pixel)[None, None].copy() for k in range(n)]
        images = [_read_rgba32f(t) for t in self.textures]
        if self.depth is not None and n > 1:
            empty = _empty(self._fbo(), None, self.size)
            if empty.any():
                for img in images[1:]:
                    img[empty] = _NOT_REACHED
        return images

    def _fbo(self) -> moderngl.Framebuffer:
        return self._target.resolve or self._target.fbo


def _empty(
    fbo: moderngl.Framebuffer, viewport: tuple[int, int, int, int] | None, size: tuple[int, int]
) -> np.ndarray:
    """(h, w) bool, top row first: where the depth kept its clear value (no fragment)."""
    w, h = size
    raw = fbo.read(viewport=viewport, components=1, attachment=-1, dtype="f4")
    return (np.frombuffer(raw, dtype=np.float32).reshape(h, w) == 1.0)[::-1]


def _check_fits(size: tuple[int, int], components: tuple[int, ...], samples: int) -> None:
    """Refuse, with a clear message, a target that cannot fit in this machine's memory.

    Counts the float32 attachments (times the samples with MSAA), the depth buffer and the
    read-back copies (each view is widened to (H, W, 4) float32 in numpy).
    """
    w, h = size
    texels = w * h
    need = texels * (sum(4 * c for c in components) * (samples + (samples > 1)) + 4)
    need += texels * 16 * len(components) * 2  # read-back and widened arrays
    try:
        total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return
    if need > 0.6 * total:
        raise RenderError(
            f"a {w}x{h} render with {len(components)} float32 target(s) needs about "
            f"{need / 2**30:.1f} GiB, more than this machine can spare "
            f"({total / 2**30:.0f} GiB in all); try a smaller --size or fewer views"
        )


def _read_rgba32f(texture: moderngl.Texture) -> np.ndarray:
    """Read a float32 texture as (H, W, 4) float32, top row first (the one flip)."""
    w, h = texture.size
    c = texture.components
    data = np.frombuffer(texture.read(), dtype=np.float32).reshape(h, w, c)
    return _widen(data[::-1])


def _widen(data: np.ndarray) -> np.ndarray:
    """(H, W, c) with c in 1, 2, 4 -> (H, W, 4) in the views' vec4 encoding (a copy)."""
    c = data.shape[-1]
    if c == 4:
        return data.copy()
    out = np.empty((*data.shape[:2], 4), dtype=np.float32)
    out[..., 3] = 1.0
    if c == 1:
        out[..., :3] = data
    else:
        out[..., :2] = data
        out[..., 2] = 0.0
    return out


#: One draw call of a pass: (first index, index count, sampler name -> texture).
_Call = tuple[int, int, Mapping[str, "moderngl.Texture"]]


def _texture_units(
    program: CompiledProgram,
    textures: Mapping[str, moderngl.Texture],
    ranges: Sequence[DrawRange],
) -> dict[str, int]:
    """Sampler name -> texture unit for every sampler the program reads among the draw's
    and the ranges' textures; each sampler uniform is pointed at its unit."""
    names = dict.fromkeys([*textures, *(n for r in ranges for n in r.textures)])
    units: dict[str, int] = {}
    for name in names:
        if name in program.uniforms:
            program.program[name].value = len(units)
            units[name] = len(units)
    return units


class Renderer:
    """Draws :class:`CompiledProgram` s onto :class:`GpuMesh` es into float32 targets.

    Holds the GPU objects it made (vertex buffers, vertex arrays, textures, targets) and
    reuses them while their inputs stay the same.
    """

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.max_draw_buffers = int(ctx.info.get("GL_MAX_DRAW_BUFFERS", 8))
        self._targets: dict[tuple[tuple[int, int], tuple[int, ...], int, object, bool], _Target]
        self._targets = {}
        self._sizes: list[tuple[int, int]] = []  # the target sizes drawn last, newest first
        self._last: _Target | None = None  # the target of the latest draw (its depth)
        self._unbound: moderngl.Framebuffer | None = None
        self._serial = 0
        self.uploads = 0  # vertex-attribute uploads, for the "skip what is not needed" bench

    # -- meshes --------------------------------------------------------------------------
    def upload_mesh(self, mesh: Mesh) -> GpuMesh:
        """Make the index buffer; attribute buffers follow on first use by a program."""
        indices = np.ascontiguousarray(mesh.indices, dtype=np.uint32)
        return GpuMesh(mesh, self.ctx.buffer(indices.tobytes()))

    def _attribute_buffer(self, gpu: GpuMesh, attribute: str) -> tuple[moderngl.Buffer, int]:
        """The buffer of a mesh attribute (``position``, ``bitangent``...) and its
        components, uploaded on first use."""
        held = gpu.buffers.get(attribute)
        data = None
        if held is None:
            data = gpu.mesh.attribute_data(attribute)
            if data is None:
                raise ValueError(f"mesh {gpu.mesh.name!r} has no data for attribute {attribute}")
            held = self.ctx.buffer(np.ascontiguousarray(data, dtype=np.float32).tobytes())
            gpu.buffers[attribute] = held
            gpu.components[attribute] = int(data.shape[1])
            self.uploads += 1
        return held, gpu.components[attribute]

    def vertex_array(
        self,
        program: CompiledProgram,
        gpu: GpuMesh,
        attributes: Mapping[str, str] | None = None,
    ) -> moderngl.VertexArray:
        """A VAO binding exactly the attributes ``program`` reads (kept on ``gpu``).

        ``attributes`` maps the program's vertex inputs to mesh attributes (``aPos`` ->
        ``position``, see glsl/bindings.py); without it, inputs must carry the GLSL
        contract's names (``in_position``...). An input with more components than the
        data gets GL's defaults (0, 0, 1 for the missing y, z, w).
        """
        builtin = {glsl: value for value, glsl in MESH_ATTRIBUTE_NAMES.items() if glsl}
        mapping = dict(attributes) if attributes is not None else builtin
        held = gpu.vaos.get(id(program.program))
        if held is not None and held[0] is program.program:
            if gpu.vao_bindings.get(id(program.program)) == mapping:
                return held[1]
            gpu.forget(program)  # the bindings changed: a new VAO
        content = []
        for name in sorted(program.attributes):
            value = mapping.get(name)
            if value is None:
                raise ValueError(
                    f"the vertex shader reads attribute {name!r}, which no mesh provides "
                    f"(known: {', '.join(ATTRIBUTES)}; or bind it in [bindings])"
                )
            buf, comps = self._attribute_buffer(gpu, value)
            content.append((buf, f"{comps}f", name))
        vao = self.ctx.vertex_array(program.program, content, gpu.index_buffer, 4)
        gpu.vaos[id(program.program)] = (program.program, vao)
        gpu.vao_bindings[id(program.program)] = mapping
        return vao

    # -- textures ------------------------------------------------------------------------
    def make_texture(self, pixels: np.ndarray, options: TextureOptions) -> moderngl.Texture:
        """Upload (H, W, 4) uint8 top-down pixels. UV (0, 0) is the image's bottom-left."""
        return make_texture(self.ctx, pixels, options)

    # -- targets -------------------------------------------------------------------------
    def _target(
        self,
        size: tuple[int, int],
        components: tuple[int, ...],
        samples: int,
        slot: object = None,
        final_rgba8: bool = False,
    ) -> _Target:
        key = (size, components, samples, slot, final_rgba8)
        if size in self._sizes:
            self._sizes.remove(size)
        self._sizes.insert(0, size)
        tgt = self._targets.get(key)
        if tgt is not None:
            return tgt
        # Keep the targets of the two sizes drawn last (the image's, and its views' while a
        # GUI shades them at their thumbnails' size); drop the others: a resize must not
        # pile up framebuffers.
        del self._sizes[2:]
        for k in [k for k in self._targets if k[0] not in self._sizes]:
            self._targets.pop(k).release()
        _check_fits(size, components, samples)
        try:
            return self._make_target(key, size, components, samples)
        except moderngl.Error as exc:
            w, h = size
            raise RenderError(
                f"cannot make {len(components)} float32 render target(s) of {w}x{h} "
                f"({exc}); try a smaller --size or fewer views"
            ) from None

    def _make_target(
        self,
        key: tuple[tuple[int, int], tuple[int, ...], int, object, bool],
        size: tuple[int, int],
        components: tuple[int, ...],
        samples: int,
    ) -> _Target:
        ctx = self.ctx
        objects: list[object] = []
        dtypes = ["f1" if k == 0 and key[4] else "f4" for k in range(len(components))]
        textures = [ctx.texture(size, c, dtype=d) for c, d in zip(components, dtypes, strict=True)]
        for t in textures:
            t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        objects.extend(textures)
        if samples > 1:
            rbs = [
                ctx.renderbuffer(size, c, samples=samples, dtype=d)
                for c, d in zip(components, dtypes, strict=True)
            ]
            depth = ctx.depth_renderbuffer(size, samples=samples)
            fbo = ctx.framebuffer(rbs, depth)
            resolve = ctx.framebuffer(textures)
            objects.extend([*rbs, depth, fbo, resolve])
        else:
            depth = ctx.depth_texture(size)  # a texture: the display pass reads it
            depth.filter = (moderngl.NEAREST, moderngl.NEAREST)
            depth.compare_func = ""  # its values, not comparisons
            fbo = ctx.framebuffer(textures, depth)
            resolve = None
            objects.extend([depth, fbo])
        first = None
        if len(components) > 1:
            first = ctx.framebuffer(textures[:1], depth)
            objects.append(first)
        tgt = _Target(size, components, samples, fbo, first, textures, resolve, objects)
        tgt.final_rgba8 = key[4]
        tgt.depth = depth if samples == 1 else None
        self._targets[key] = tgt
        return tgt

    # -- drawing -------------------------------------------------------------------------
    def draw(
        self,
        program: CompiledProgram,
        gpu: GpuMesh,
        textures: Mapping[str, moderngl.Texture],
        *,
        size: tuple[int, int],
        outputs: int | Sequence[int] = 1,
        options: DrawOptions = DrawOptions(),
        pixel: tuple[int, int] | None = None,
        read: bool = True,
        ranges: Sequence[DrawRange] = (WHOLE,),
        attributes: Mapping[str, str] | None = None,
    ) -> list[np.ndarray]:
        """Draw once; return one image per location 0..n-1, each (H, W, 4) float32.

        ``outputs`` is the number of RGBA32F targets, or the channel count (1, 2 or 4) of
        each: a view that carries a float needs only an R32F target, a quarter of the
        bandwidth. Fewer channels are widened on read-back to the views' vec4 encoding
        (``glsl.instrument``): 1 -> (v, v, v, 1), 2 -> (x, y, 0, 1).

        With ``pixel=(x, y)`` (from the top-left) only that texel is read back: (1, 1, 4);
        with ``read=False`` nothing is (benchmarks time the pass alone).
        Pixels no fragment reached read the views' not-reached marker at locations above 0.

        The program's uniforms are written beforehand (with :func:`uniform_bytes`);
        ``textures`` maps sampler uniform names to textures. ``ranges`` are the draw calls
        of the pass: each a run of the index buffer with the textures bound for it (a
        model's material parts); by default one call over the whole mesh. ``attributes``
        maps the vertex inputs to mesh attributes (see :meth:`vertex_array`).
        """
        tgt = self._drawn(program, gpu, textures, size, outputs, options, None, ranges, attributes)
        if not read:
            return []
        return PassTargets(tgt, tgt.drawn).read_all(pixel)

    def draw_kept(
        self,
        program: CompiledProgram,
        gpu: GpuMesh,
        textures: Mapping[str, moderngl.Texture],
        *,
        size: tuple[int, int],
        outputs: int | Sequence[int] = 1,
        options: DrawOptions = DrawOptions(),
        slot: object = "kept",
        ranges: Sequence[DrawRange] = (WHOLE,),
        attributes: Mapping[str, str] | None = None,
    ) -> PassTargets:
        """Draw once and read nothing back: the pass stays on the GPU (see :meth:`draw`).

        Each ``slot`` has targets of its own, which :meth:`draw` never draws into: a GUI
        keeps its frame's passes (one slot per batch of views) for the picked pixel's
        values while other draws (inspect, benchmarks) come and go.
        """
        tgt = self._drawn(program, gpu, textures, size, outputs, options, slot, ranges, attributes)
        return PassTargets(tgt, tgt.drawn)

    def _drawn(
        self,
        program: CompiledProgram,
        gpu: GpuMesh,
        textures: Mapping[str, moderngl.Texture],
        size: tuple[int, int],
        outputs: int | Sequence[int],
        options: DrawOptions,
        slot: object,
        ranges: Sequence[DrawRange],
        attributes: Mapping[str, str] | None,
    ) -> _Target:
        ctx = self.ctx
        previous = ctx.fbo  # the GUI's screen: bound again when this draw is done
        try:
            vao = self.vertex_array(program, gpu, attributes)
            units, calls = self._draw_calls(program, textures, ranges)
            return self._draw(vao, units, calls, size, outputs, options, slot)
        finally:
            if previous is not None and not isinstance(previous.mglo, moderngl.InvalidObject):
                previous.use()
            else:  # standalone: bind no target, so releasing ours never leaves a dead binding
                if self._unbound is None:
                    self._unbound = ctx.detect_framebuffer(0)
                self._unbound.use()

    def _draw(
        self,
        vao: moderngl.VertexArray,
        units: Mapping[str, int],
        calls: Sequence[_Call],
        size: tuple[int, int],
        outputs: int | Sequence[int],
        options: DrawOptions,
        slot: object,
    ) -> _Target:
        ctx = self.ctx
        comps = (4,) * outputs if isinstance(outputs, int) else tuple(outputs)
        samples = max(1, options.msaa) if len(comps) == 1 else 1
        tgt = self._target(size, comps, samples, slot, options.final_rgba8)
        self._last = tgt
        ctx.viewport = (0, 0, *size)
        views = tgt.first is not None
        # Views must read "not reached" where no fragment lands (background, discard). With
        # the depth test on, the depth buffer tells where nothing landed (it keeps its clear
        # value 1.0, which a LESS test never lets a fragment write), so the view targets
        # need no clear: that saves a quarter of a views pass's bandwidth. Without it,
        # the views are cleared to the marker.
        mask_by_depth = views and options.depth_test
        if views and not mask_by_depth:
            tgt.fbo.clear(*(_NOT_REACHED,) * 4, depth=1.0)
        (tgt.first or tgt.fbo).clear(*options.clear_color, depth=1.0)
        tgt.fbo.use()
        self._render(vao, options, units, calls)
        if tgt.resolve is not None:
            ctx.copy_framebuffer(tgt.resolve, tgt.fbo)
        self._serial += 1
        tgt.drawn = self._serial
        tgt.masked = mask_by_depth
        return tgt

    def _draw_calls(
        self,
        program: CompiledProgram,
        textures: Mapping[str, moderngl.Texture],
        ranges: Sequence[DrawRange] = (WHOLE,),
    ) -> tuple[dict[str, int], list[_Call]]:
        """The texture units of a pass and its draw calls: (first index, index count, the
        textures bound for it) per range (a model's material parts)."""
        units = _texture_units(program, textures, ranges)
        return units, [(r.first, r.count, {**textures, **r.textures}) for r in ranges]

    def _render(
        self,
        vao: moderngl.VertexArray,
        options: DrawOptions,
        units: Mapping[str, int],
        calls: Sequence[_Call],
        also: int = moderngl.NOTHING,
    ) -> None:
        """The draw calls of one pass with ``options``' depth test, culling and wireframe
        (and the ``also`` flags, e.g. blending), each with its textures bound (a texture
        already on its unit is not bound again)."""
        ctx = self.ctx
        flags = also | (moderngl.DEPTH_TEST if options.depth_test else moderngl.NOTHING)
        if options.cull != "none":
            flags |= moderngl.CULL_FACE
            ctx.front_face = "ccw"
            ctx.cull_face = options.cull
        ctx.enable_only(flags)
        ctx.wireframe = options.wireframe
        bound: dict[str, moderngl.Texture] = {}
        for first, count, textures in calls:
            if count == 0:
                continue
            for name, tex in textures.items():
                if name in units and bound.get(name) is not tex:
                    tex.use(location=units[name])
                    bound[name] = tex
            vao.render(moderngl.TRIANGLES, vertices=count, first=first)
        ctx.wireframe = False

    def accumulate(
        self,
        program: CompiledProgram,
        gpu: GpuMesh,
        textures: Mapping[str, moderngl.Texture],
        *,
        size: tuple[int, int],
        count: int,
        before: Callable[[int], None],
        options: DrawOptions = DrawOptions(),
        ranges: Sequence[DrawRange] = (WHOLE,),
    ) -> np.ndarray:
        """The sum of ``count`` draws of ``program``: (H, W, 4) float32, top row first,
        read back once (0 where nothing was drawn; no MSAA).

        ``before(i)`` writes draw ``i``'s uniforms. The draws add up on the GPU (blending
        ONE, ONE into an RGBA32F target); the depth test passes equal depths, so every
        draw of the same geometry lands. A white furnace's hundreds of light directions
        cost one read-back instead of one each. ``textures`` and ``ranges`` as in
        :meth:`draw`."""
        ctx = self.ctx
        previous = ctx.fbo
        tgt = self._target(size, (4,), 1)
        self._last = tgt
        vao = self.vertex_array(program, gpu)
        units, calls = self._draw_calls(program, textures, ranges)
        try:
            ctx.viewport = (0, 0, *size)
            tgt.fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            tgt.fbo.use()
            ctx.blend_func = moderngl.ONE, moderngl.ONE
            ctx.depth_func = "<="
            for i in range(count):
                before(i)
                self._render(vao, options, units, calls, also=moderngl.BLEND)
            return _read_rgba32f(tgt.textures[0])
        finally:
            ctx.depth_func = "<"
            ctx.blend_func = moderngl.DEFAULT_BLENDING
            ctx.enable_only(moderngl.NOTHING)
            if previous is not None and not isinstance(previous.mglo, moderngl.InvalidObject):
                previous.use()
            else:  # standalone: bind no target, so releasing ours never leaves a dead binding
                if self._unbound is None:
                    self._unbound = ctx.detect_framebuffer(0)
                self._unbound.use()

    def read_depth(self, pixel: tuple[int, int], radius: int = 1) -> np.ndarray:
        """The depth buffer of the latest draw around ``pixel`` (x, y from the top-left):
        (2 radius + 1, 2 radius + 1) float32, top row first, 0..1 (1.0: nothing drawn; NaN
        outside the image). Raises RenderError when there was no draw, or when it was
        multisampled (its depth cannot be read back; a views pass never is)."""
        tgt = self._last
        if tgt is None or not any(t is tgt for t in self._targets.values()):
            raise RenderError("no draw to read the depth of")
        if tgt.samples > 1:
            raise RenderError("the latest draw was multisampled: its depth cannot be read")
        w, h = tgt.size
        x, y = pixel
        n = 2 * radius + 1
        out = np.full((n, n), np.nan, np.float32)
        x0, x1 = max(0, x - radius), min(w, x + radius + 1)
        y0, y1 = max(0, y - radius), min(h, y + radius + 1)
        if x0 >= x1 or y0 >= y1:
            return out
        viewport = (x0, h - y1, x1 - x0, y1 - y0)  # GL rows count from the bottom
        raw = tgt.fbo.read(viewport=viewport, components=1, attachment=-1, dtype="f4")
        block = np.frombuffer(raw, dtype=np.float32).reshape(y1 - y0, x1 - x0)[::-1]
        out[y0 - y + radius : y1 - y + radius, x0 - x + radius : x1 - x + radius] = block
        return out

    def timed(self, fn, *args, **kwargs):  # type: ignore[no-untyped-def]
        """Run ``fn`` and ``ctx.finish()``; return (result, seconds). Wall clock: llvmpipe's
        timer queries do not measure real time."""
        return wall_timed(self.ctx, lambda: fn(*args, **kwargs))

    def release(self) -> None:
        self._last = None
        for tgt in self._targets.values():
            tgt.release()
        self._targets.clear()


_DTYPES = {"u": "u4", "i": "i4", "b": "i4", "d": "f8", "s": "i4"}


def uniform_bytes(info: UniformInfo, dimension: int, value: object) -> bytes:
    """``value`` as the bytes of a uniform of ``info``'s type (``dimension`` components).

    numpy matrices are transposed for GL here. Raises ValueError, with what the uniform
    needs, when the number of components does not match, or when an int, uint or bool
    uniform is given a number that is not a whole number (it is never silently rounded).
    """
    t = info.glsl_type
    dtype = _DTYPES.get(t[0], "f4") if not t.startswith("mat") else "f4"
    arr = np.asarray(value)
    if arr.ndim == 2 and t.startswith("mat"):
        arr = arr.T  # row-major numpy, column vectors -> GL's column-major
    try:
        flat = np.ascontiguousarray(arr, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"uniform {info.name} is {t}; {value!r} is not a number") from None
    expected = dimension * info.array_length
    shape = f"{t}[{info.array_length}]" if info.array_length > 1 else t
    if flat.size != expected:
        n = "1 value" if expected == 1 else f"{expected} values"
        raise ValueError(f"uniform {info.name} is {shape} ({n}) but got {flat.size}")
    if dtype != "f4" and not (np.isfinite(flat).all() and (flat == np.round(flat)).all()):
        raise ValueError(f"uniform {info.name} is {shape}: {value!r} is not a whole number")
    if dtype == "u4" and (flat < 0).any():
        raise ValueError(f"uniform {info.name} is {shape}: {value!r} is negative")
    return flat.astype(dtype).tobytes()
