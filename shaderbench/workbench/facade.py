"""The Workbench: one open project, as both front ends (and every feature) drive it.

A thin facade over the parts in this package, each its own module: :mod:`.compile`
(preprocess and compile, the last good program kept), :mod:`.assets` (mesh and textures),
:mod:`.uniforms` (camera, model, uniform values and checked writes), :mod:`.views` (views,
instrumented programs, inspect), :mod:`.frames` (passes and frames), :mod:`.reload` (file
changes) and :mod:`.watch` (the file watcher). All share one :class:`~.session.Session`.

All GL work happens on the thread that owns the Workbench; the file watcher only queues
paths, which :meth:`Workbench.poll` applies.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Generic, TypeVar

import numpy as np

from shaderbench.core.errors import ShaderbenchError
from shaderbench.geometry.camera import Camera
from shaderbench.glsl.diagnostics import Diagnostic
from shaderbench.glsl.preprocess import Processed
from shaderbench.project import MESH_UP_AXES, Manifest, ModelTransform, load_manifest
from shaderbench.workbench.arrows import Arrows
from shaderbench.workbench.assets import Assets
from shaderbench.workbench.baseline import Baseline
from shaderbench.workbench.compile import Compiler
from shaderbench.workbench.frames import Frames
from shaderbench.workbench.gl import GlObjects
from shaderbench.workbench.interface import ProgramInterface
from shaderbench.workbench.reload import Reloader, ReloadReport, Watching, watched_files
from shaderbench.workbench.session import Session
from shaderbench.workbench.specialize import Specializer
from shaderbench.workbench.trace import DEFAULT_LIMIT, PixelTrace, StepView, Tracer
from shaderbench.workbench.uniforms import Uniforms, parse_value
from shaderbench.workbench.variant import Variant
from shaderbench.workbench.views import FINAL, InspectRow, Outputs, View, ViewError, Views

if TYPE_CHECKING:
    from shaderbench.geometry.mesh import Mesh
    from shaderbench.glsl.instrument import Probe, ShaderInfo
    from shaderbench.glsl.instrument.tracemodel import TraceTable
    from shaderbench.imaging.viewmap import MappedView
    from shaderbench.project.uniform_values import UniformEntry
    from shaderbench.render.context import Context
    from shaderbench.render.display import DisplayFrame
    from shaderbench.render.program import CompiledProgram, ProgramCache
    from shaderbench.render.renderer import Frame, Renderer
    from shaderbench.render.viewpass import DisplayView

__all__ = [
    "FINAL",
    "Camera",
    "InspectRow",
    "PixelTrace",
    "ReloadReport",
    "StepView",
    "Variant",
    "View",
    "ViewError",
    "Workbench",
    "parse_value",
]

T = TypeVar("T")
_F = TypeVar("_F", bound=Callable[..., Any])


class _Part(Generic[T]):
    """A Workbench attribute kept by one of its parts (settable when ``writable``)."""

    def __init__(self, part: str, *, writable: bool = False):
        self.part = part
        self.writable = writable
        self.name = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, obj: Any, objtype: type | None = None) -> T:
        if obj is None:  # on the class (help(), introspection): the descriptor itself
            return self  # type: ignore[return-value]
        return getattr(getattr(obj, self.part), self.name)

    def __set__(self, obj: Any, value: T) -> None:
        if not self.writable:
            raise AttributeError(f"Workbench.{self.name} cannot be set")
        setattr(getattr(obj, self.part), self.name, value)


def _gl_current(method: _F) -> _F:
    """Make the Workbench's context current before ``method`` runs GL calls (a process may
    hold several contexts, and GL calls go to the current one)."""

    @functools.wraps(method)
    def wrapper(self: Workbench, *args: Any, **kwargs: Any) -> Any:
        self._gl.make_current()
        return method(self, *args, **kwargs)

    return wrapper  # type: ignore[return-value]


def _assemble(wb: Workbench, ctx: Context | None) -> None:
    """Make the parts of ``wb`` on its session: they share it and the GL objects.

    Public parts: ``wb.specializer`` (the still uniforms folded into specialised programs,
    off until ``enabled``), ``wb.baseline`` (the program an A/B comparison holds still,
    "compare with last good") and ``wb.arrows`` (the vectors at a pixel as 3D arrows:
    ``arrows.at(x, y)``, ``arrows.draw(image, a)``).
    """
    s = wb._session
    wb._gl = gl = GlObjects(ctx, on_evict=wb._forget_program)
    wb._compiler = compiler = Compiler(s, gl)
    wb._assets = assets = Assets(s, gl, compiler)
    wb._uniforms = uniforms = Uniforms(s, assets, compiler)
    wb._views = views = Views(s, gl, compiler)
    wb.specializer = Specializer(s, gl, uniforms)
    wb._frames = frames = Frames(s, gl, compiler, assets, uniforms, views, wb.specializer)
    wb._tracer = Tracer(s, gl, compiler, assets, uniforms, frames)
    wb.baseline = Baseline(gl, compiler, frames)
    wb.arrows = Arrows(s, gl, uniforms, assets, views, frames)
    wb._reloader = Reloader(s, compiler, assets)
    wb._watching = Watching(lambda: wb.watched_files)


class Workbench:
    """One open project: manifest, compiled program (last good kept), mesh, textures, camera.

    ``ctx`` is an existing GL context (the GUI passes its own); without one, an EGL
    standalone context is made on first use. ``mesh`` overrides the manifest's mesh: a
    primitive name or a file path; ``mesh_up`` the up axis of a mesh file (one of
    ``MESH_UP_AXES``, over ``[mesh] up``). ``size`` overrides the render size (width, height).
    ``uniforms`` are session overrides of uniform values. ``variant`` is what a feature
    changes (another mesh, model matrix, defines, shader transforms, manifest fields).
    Parts of its own: ``specializer``, ``baseline``, ``arrows`` (see :func:`_assemble`).
    """

    specializer: Specializer
    baseline: Baseline
    arrows: Arrows

    # The session's state (settable ones are the session's own overrides).
    manifest: _Part[Manifest] = _Part("_session")
    mesh_override: _Part[str | Path | None] = _Part("_session", writable=True)
    mesh_up: _Part[str | None] = _Part("_session")
    size_override: _Part[tuple[int, int] | None] = _Part("_session", writable=True)
    uniform_overrides: _Part[dict[str, Any]] = _Part("_session", writable=True)
    camera_override: _Part[Camera | None] = _Part("_session", writable=True)
    model_override: _Part[ModelTransform | None] = _Part("_session", writable=True)
    time: _Part[float] = _Part("_session", writable=True)
    generation: _Part[int] = _Part("_session", writable=True)
    warnings: _Part[list[Diagnostic]] = _Part("_session", writable=True)
    variant: _Part[Variant] = _Part("_session")
    size: _Part[tuple[int, int]] = _Part("_session")
    # The program: the last good one, its sources, the latest attempt and its messages.
    program: _Part[CompiledProgram | None] = _Part("_compiler")
    stages: _Part[dict[str, Processed]] = _Part("_compiler")
    attempted: _Part[dict[str, Processed]] = _Part("_compiler")
    diagnostics: _Part[list[Diagnostic]] = _Part("_compiler")
    #: what the last good program reads (inputs, uniforms, blocks) and its bindings
    interface: _Part[ProgramInterface | None] = _Part("_compiler")
    mesh: _Part[Mesh | None] = _Part("_assets")
    camera: _Part[Camera] = _Part("_uniforms")
    model_transform: _Part[ModelTransform] = _Part("_uniforms")
    shader_info: _Part[ShaderInfo | None] = _Part("_views")
    ctx: _Part[Context] = _Part("_gl")
    renderer: _Part[Renderer] = _Part("_gl")
    cache: _Part[ProgramCache] = _Part("_gl")

    def __init__(
        self,
        project: Path | str,
        *,
        ctx: Context | None = None,
        mesh: str | Path | None = None,
        mesh_up: str | None = None,
        size: tuple[int, int] | None = None,
        uniforms: Mapping[str, Any] | None = None,
        variant: Variant | None = None,
    ):
        if mesh_up is not None and mesh_up not in MESH_UP_AXES:
            raise ValueError(f"mesh_up must be one of {', '.join(MESH_UP_AXES)}, got {mesh_up!r}")
        self._session = Session(
            load_manifest(Path(project)),
            variant or Variant(),
            mesh_override=mesh,
            mesh_up=mesh_up,
            size_override=size,
            uniform_overrides=dict(uniforms or {}),
        )
        self.root = self._session.manifest.root
        _assemble(self, ctx)

    def _forget_program(self, program: CompiledProgram) -> None:
        self._assets.forget(program)
        self._views.forget(program)
        self.specializer.forget(program)

    # -- the variant -------------------------------------------------------------------------
    @_gl_current
    def apply(self, variant: Variant) -> None:
        """Render ``variant`` of the project from now on (``Variant()``: the project as its
        files describe it). The mesh and textures are loaded again; call :meth:`compile`
        for its shaders."""
        self._session.set_variant(variant)
        self._assets.release()
        self._views.invalidate()
        self._session.changed()

    # -- compile and check -------------------------------------------------------------------
    def preprocess(self, read: Callable[[Path], str] | None = None) -> dict[str, Processed]:
        """Both stages as the driver will see them (pure text work, no GL).

        ``read`` reads a source file (default: the file as it is on disk).
        """
        return self._compiler.preprocess(read)

    def compile(self, read: Callable[[Path], str] | None = None) -> bool:
        """Preprocess and compile; keep the last good program on failure. True on success.

        ``read`` reads source files (the GUI passes its editor buffers; a reload after a file
        event passes a reader that retries a file caught mid-save).
        """
        return self._compiler.compile(read)

    @_gl_current
    def check(self) -> list[Diagnostic]:
        """Everything short of drawing; return every diagnostic (errors and warnings).

        Compiles; then checks the uniforms' values against the program, compiles the
        manifest's ``[[views]]``, and loads the mesh and the textures the program samples
        (a built-in primitive costs nothing; a mesh file is read). ``render`` would fail
        or warn on exactly these.
        """
        if not self.compile():
            return list(self.diagnostics)
        program = self._compiler.require_program()
        self._uniforms.checked(program, write=False)
        problems = self._views.check_exprs()
        try:
            self._assets.ensure_mesh()
            self._assets.ensure_textures(program)
        except ShaderbenchError as exc:
            problems.append(Diagnostic("error", str(exc), stage="assets"))
        return [*self.diagnostics, *self.warnings, *problems]

    @_gl_current
    def idle(self) -> bool:
        """Do one piece of the work left for idle time; True when something was done (call
        again until False). Front ends call it when nothing happened for a while.

        Tweak mode (``workbench.tweak``): a text shown through the twin (it differed only
        in numbers) is compiled for real and drawn once (llvmpipe makes a program's machine
        code at its first draw: the next frame need not wait for it); else the running
        program's twin is made and drawn once (ready for the first number edit).
        """
        return self._frames.idle()

    @_gl_current
    def refine_display(self, frame: DisplayFrame) -> bool:
        """Exact statistics for the views of ``frame`` rendered with ``exact=False`` (its
        kept passes are mapped again; nothing is drawn). True if any view changed."""
        return self._frames.refine_display(frame)

    @property
    def tweaking(self) -> bool:
        """Whether the image comes from tweak mode's twin: the last text differed from the
        compiled one only in numbers and waits for :meth:`idle` to be compiled."""
        return self._compiler.pending is not None

    def all_diagnostics(self) -> list[Diagnostic]:
        return [*self.diagnostics, *self.warnings]

    # -- mesh and textures -------------------------------------------------------------------
    def load_mesh(self) -> Mesh:
        """Build or load the mesh the variant, the override or the manifest names."""
        return self._assets.load_mesh()

    @_gl_current
    def set_mesh(self, mesh: str | Path | None) -> None:
        """Switch to a primitive name or a mesh file (None: the manifest's mesh)."""
        self._session.mesh_override = mesh
        self._assets.release()
        self._session.changed()

    def mesh_needs(self) -> set[str]:
        """The mesh data the program's vertex inputs read, by the GLSL contract's names
        (``in_position``, ``in_normal``...), whatever the inputs are called (bindings)."""
        return self._assets.needs(strict=False)

    @property
    def loaded_textures(self) -> tuple[str, ...]:
        """The sampler uniforms whose texture is loaded now (only those the program samples)."""
        return self._assets.texture_names

    @property
    def watched_files(self) -> set[Path]:
        """Every file whose change affects this project (for the watcher)."""
        return watched_files(self._session, self._compiler, self._assets)

    # -- camera and uniforms -----------------------------------------------------------------
    def framed_camera(self) -> Camera:
        """A camera that shows the whole mesh, with its model transform applied."""
        return self._uniforms.framed_camera()

    def set_camera(self, camera: Camera | None) -> None:
        """Override the camera for this session (None: the manifest's, or the framed one)."""
        self._session.camera_override = camera
        self._session.changed()

    def set_model_transform(self, transform: ModelTransform | None) -> None:
        """Override the model transform for this session (None: the manifest's again).

        The override survives manifest reloads; the manifest file is not touched.
        """
        self._session.model_override = transform
        self._session.changed()

    def model_matrix(self) -> np.ndarray:
        """(4, 4) float64: the model matrix drawn with."""
        return self._uniforms.model_matrix()

    def uniform_values(self) -> dict[str, Any]:
        """Manifest values with the session's overrides applied (name -> value)."""
        return self._uniforms.uniform_values()

    def system_uniforms(self) -> dict[str, Any]:
        """The values of the system uniforms (``u_model``, ``u_view``, ...) and of every
        uniform a binding feeds (``matVP``...) now."""
        return self._uniforms.system_uniforms()

    def uniform_entries(self) -> dict[str, UniformEntry]:
        """The manifest's uniform values flattened to OpenGL names (struct members and array
        elements each on their own), with where each lies in the manifest; empty before
        a compile or when a value is wrong (reported by ``check``)."""
        flat = self._uniforms.flat()
        return dict(flat.entries) if flat is not None else {}

    def set_uniform(self, name: str, value: Any) -> None:
        self._session.uniform_overrides[name] = value
        self._session.changed()

    def reset_uniform(self, name: str) -> None:
        if self._session.uniform_overrides.pop(name, None) is not None:
            self._session.changed()

    # -- render ------------------------------------------------------------------------------
    @_gl_current
    def render(
        self,
        *,
        views: Sequence[str] | None = None,
        size: tuple[int, int] | None = None,
        display: bool = False,
        overlays: bool = True,
        display_sizes: Mapping[str, tuple[int, int]] | None = None,
        exact: bool = True,
        raw_final: bool = True,
    ) -> Frame | DisplayFrame:
        """Render the final image, and the named views, with the last good program.

        ``views`` are names from :meth:`view_names` (``"final"`` is always rendered).
        All views render in one pass per batch of ``max_draw_buffers - 1``; views nobody
        asked for are not instrumented. Raises :class:`ShaderCompileError` when no program
        ever compiled, :class:`ViewError` for an unknown view, and :class:`MeshError` /
        :class:`TextureError` for unusable assets.

        With ``display=True`` the frame stays on the GPU: a :class:`DisplayFrame` whose
        ``display`` textures show each view mapped (``overlays``: NaN/Inf/negative) and
        ``final`` as rendered, whose raw values are read only when asked (a 1x1 read for
        :meth:`view_value`). It is valid until the next display render. ``display_sizes``
        maps view names to the (width, height) they are shown at, when smaller (thumbnails:
        only the pixels shown are mapped; values stay those of the view). ``exact=False``
        keeps each view's statistics (auto's choice, heat's range, the problem counts) from
        its last exact display instead of reducing the view again (a view without one gets
        them from the texels its pixels show): a GUI dragging a slider does that, the colours
        keep their scale, and it calls :meth:`refine_display` once the drag pauses.
        ``raw_final=False`` (with ``display``): the final image drawn straight into 8 bits
        for a file (``watch``), faster; its float values then raise ``RenderError``.
        """
        if display:
            args = (views, size, overlays, display_sizes, exact, raw_final)
            return self._frames.render_display(*args)
        return self._frames.render(views, size)

    @_gl_current
    def accumulate(self, uniform_sets: Sequence[Mapping[str, Any]]) -> np.ndarray:
        """The sum of one final image per set of uniform values (over the session's), added
        up on the GPU: (H, W, 4) float32."""
        return self._frames.accumulate(uniform_sets)

    @_gl_current
    def draw_pass(
        self,
        program: CompiledProgram,
        outputs: Sequence[tuple[Probe, int, str | None]],
        pixel: tuple[int, int] | None = None,
        *,
        read: bool = True,
    ) -> tuple[list[np.ndarray], float]:
        """One pass of ``program``; ``outputs`` are its view locations. (images, seconds)"""
        return self._frames.draw_pass(program, outputs, pixel, read=read)

    # -- views -------------------------------------------------------------------------------
    def views(self) -> list[View]:
        """Every view this project offers, ``final`` first, then in source order (or in the
        manifest's order when ``[[views]]`` chooses them)."""
        return self._views.views()

    def view_names(self) -> list[str]:
        return [v.name for v in self.views()]

    def view(self, name: str) -> View:
        """The view ``name``; :class:`ViewError` (with the nearest name) when unknown."""
        return self._views.view(name)

    @_gl_current
    def view_value(
        self, name: str, frame: Frame | DisplayFrame, x: int, y: int
    ) -> tuple[float | int | bool, ...] | None:
        """The exact value of view ``name`` at pixel (x, y) of ``frame`` (None: not reached)."""
        return self._views.view_value(name, frame, x, y)

    @_gl_current
    def display_view(
        self, name: str, frame: Frame | DisplayFrame, *, overlays: bool = True
    ) -> MappedView | DisplayView:
        """A view of ``frame`` mapped for display (with NaN/Inf/negative overlays): from the
        GPU for a display frame (its ``pixels`` read back), else by ``map_view``."""
        return self._views.display_view(name, frame, overlays=overlays)

    def probe_batches(self, probes: Sequence[Probe]) -> list[list[Probe]]:
        """``probes`` split into batches that fit one pass (``max_draw_buffers`` less the
        shader's own outputs)."""
        return self._views.probe_batches(probes)

    @_gl_current
    def program_for(self, probes: Sequence[Probe]) -> tuple[CompiledProgram, Outputs]:
        """The last good program instrumented for ``probes`` (itself when there are none)."""
        return self._views.program_for(probes)

    @_gl_current
    def inspect(self, x: int, y: int) -> list[InspectRow]:
        """Every instrumented statement's value at pixel (x, y) from the top-left, in source
        order, then the final output: a step-through of one pixel."""
        return self._views.inspect(x, y, self._frames.draw_pass)

    # -- traces ------------------------------------------------------------------------------
    @_gl_current
    def trace(
        self,
        x: int,
        y: int,
        *,
        limit: int = DEFAULT_LIMIT,
        watches: Sequence[str] = (),
        sink: str | None = None,
    ) -> PixelTrace:
        """Every statement pixel (x, y) (from the top-left) runs, in execution order, with
        its exact values: into helper functions and through every loop iteration (see
        docs/trace.md). At most ``limit`` records are kept (the trace says when it is cut);
        ``watches`` are expressions recorded after each statement where they are in scope."""
        return self._tracer.trace(x, y, limit=limit, watches=watches, sink=sink)

    def trace_table(self) -> TraceTable:
        """What a trace of the last good program can record: its statements, by entry id."""
        return self._tracer.table()

    @_gl_current
    def step_view(self, entry: int, execution: int, watch: str | None = None) -> StepView:
        """Trace entry ``entry``'s value (or ``watch`` evaluated there) at the
        ``execution``-th run of its statement (from 0), at every pixel."""
        return self._tracer.step_view(entry, execution, watch)

    # -- reload and watching -----------------------------------------------------------------
    @_gl_current
    def reload(self, paths: Iterable[Path] | None = None) -> ReloadReport:
        """Apply file changes: only what each change affects is redone.

        ``None`` reloads everything. A manifest that no longer loads is reported (in the
        report's errors and :attr:`diagnostics`) and the previous manifest stays in effect.
        """
        return self._reloader.reload(paths)

    def watch(self, on_change: Callable[[], None] | None = None) -> None:
        """Start watching every file the project depends on (see :meth:`poll`); called
        again, follow the files it depends on now. ``on_change`` is called from the
        watcher's thread on each event (the GUI wakes its idle loop): thread-safe things only.
        """
        self._watching.start(on_change)

    def poll(self, timeout: float = 0.0) -> ReloadReport | None:
        """Apply the file changes the watcher saw (on this, the GL thread): what the reload
        did, or None when nothing changed. With ``timeout`` > 0 wait that long for one."""
        changed = self._watching.changed(timeout)
        if not changed:
            return None
        report = self.reload(changed)
        self._watching.follow()  # a new #include, texture or mesh file
        return report

    def pending_change_delay(self) -> float | None:
        """Seconds until changes already seen can be polled (None: none pending)."""
        return self._watching.pending_delay()

    def stop_watching(self) -> None:
        self._watching.stop()

    # -- lifetime ----------------------------------------------------------------------------
    @_gl_current
    def close(self) -> None:
        """Release every GPU object, and the context when this Workbench made it."""
        self.stop_watching()
        self._assets.release()
        for part in (self.specializer, self.baseline, self.arrows):
            part.release()
        self._gl.release()
        self._compiler.drop()

    def __enter__(self) -> Workbench:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
