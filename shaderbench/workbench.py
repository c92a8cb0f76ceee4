"""The Workbench: one open project, its state, reload, render and inspect.

Both front ends (``cli`` and ``gui``) drive this class and nothing below it: a feature
exists once, here or in the layers it calls. All GL work happens on the thread that owns the
Workbench; the file watcher only queues paths, which :meth:`Workbench.poll` applies.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from shaderbench.errors import (
    ProjectError,
    ShaderCompileError,
    TextureError,
)
from shaderbench.geometry.transforms import look_at, model_matrix, normal_matrix, perspective
from shaderbench.glsl.diagnostics import Diagnostic
from shaderbench.glsl.preprocess import Processed, preprocess
from shaderbench.project import Manifest, load_manifest

if TYPE_CHECKING:
    import moderngl

    from shaderbench.geometry.mesh import Mesh
    from shaderbench.render.program import CompiledProgram, ProgramCache
    from shaderbench.render.renderer import Frame, GpuMesh, Renderer

__all__ = ["Camera", "ReloadReport", "Workbench", "parse_value"]

#: System uniforms the workbench sets when a program declares them (docs/glsl-contract.md).
SYSTEM_UNIFORMS = (
    "u_model",
    "u_view",
    "u_projection",
    "u_normal_matrix",
    "u_camera_pos",
    "u_time",
    "u_resolution",
)


@dataclass(frozen=True)
class Camera:
    """A perspective camera. ``position``/``target``/``up``: (3,) world-space vectors."""

    position: tuple[float, float, float]
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float = 45.0
    near: float = 0.1
    far: float = 100.0

    def view_matrix(self) -> np.ndarray:
        return look_at(self.position, self.target, self.up)

    def projection_matrix(self, aspect: float) -> np.ndarray:
        return perspective(self.fov, aspect, self.near, self.far)

    def orbit(self, yaw_deg: float, pitch_deg: float) -> Camera:
        """Rotate the position about the target: yaw about ``up``, pitch about the side axis."""
        pos = np.asarray(self.position, dtype=np.float64)
        tgt = np.asarray(self.target, dtype=np.float64)
        offset = pos - tgt
        r = float(np.linalg.norm(offset))
        up = np.asarray(self.up, dtype=np.float64)
        up /= np.linalg.norm(up)
        # Spherical coordinates about the up axis.
        elev = math.asin(max(-1.0, min(1.0, float(np.dot(offset, up)) / r)))
        side = np.cross(up, offset)
        if np.linalg.norm(side) < 1e-12:
            side = np.cross(up, [1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.cross(up, [0, 0, 1.0])
        ground = offset - np.dot(offset, up) * up
        if np.linalg.norm(ground) < 1e-12:
            ground = np.cross(side, up)
        ground /= np.linalg.norm(ground)
        az = math.radians(yaw_deg)
        ground = ground * math.cos(az) + np.cross(up, ground) * math.sin(az)
        elev = max(-math.radians(89.0), min(math.radians(89.0), elev + math.radians(pitch_deg)))
        new = tgt + r * (math.cos(elev) * ground + math.sin(elev) * up)
        return replace(self, position=tuple(float(x) for x in new))  # type: ignore[arg-type]

    def zoom(self, factor: float) -> Camera:
        """Move towards (factor < 1) or away from (factor > 1) the target."""
        pos = np.asarray(self.position, dtype=np.float64)
        tgt = np.asarray(self.target, dtype=np.float64)
        new = tgt + (pos - tgt) * factor
        return replace(self, position=tuple(float(x) for x in new))  # type: ignore[arg-type]


@dataclass
class ReloadReport:
    """What one :meth:`Workbench.reload` did, for status lines and tests."""

    changed: set[Path] = field(default_factory=set)
    manifest: bool = False
    compiled: bool = False
    mesh: bool = False
    textures: set[str] = field(default_factory=set)
    errors: list[Diagnostic] = field(default_factory=list)

    @property
    def anything(self) -> bool:
        return self.manifest or self.compiled or self.mesh or bool(self.textures)


def parse_value(text: str) -> float | int | bool | tuple[float, ...]:
    """Parse a ``--set`` value: ``0.5``, ``3``, ``true``, ``1,0.5,0`` (vector)."""
    t = text.strip()
    if t.lower() in ("true", "false"):
        return t.lower() == "true"
    parts = [p for p in t.replace("(", "").replace(")", "").replace(" ", ",").split(",") if p]
    try:
        if len(parts) == 1:
            v = parts[0]
            return int(v) if v.lstrip("+-").isdigit() else float(v)
        if 2 <= len(parts) <= 16:
            return tuple(float(p) for p in parts)
    except ValueError:
        pass
    raise ValueError(f"cannot read {text!r} as a number, a bool or a vector like 1,0.5,0")


class Workbench:
    """One open project: manifest, compiled program (last good kept), mesh, textures, camera.

    ``ctx`` is an existing moderngl context (the GUI passes its own); without one, an EGL
    standalone context is made on first use. ``mesh`` overrides the manifest's mesh: a
    primitive name or a file path. ``size`` overrides the render size (width, height).
    """

    def __init__(
        self,
        project: Path | str,
        *,
        ctx: moderngl.Context | None = None,
        mesh: str | Path | None = None,
        size: tuple[int, int] | None = None,
        uniforms: Mapping[str, Any] | None = None,
    ):
        self.manifest: Manifest = load_manifest(Path(project))
        self.root = self.manifest.root
        self._ctx = ctx
        self._renderer: Renderer | None = None
        self._cache: ProgramCache | None = None
        self.mesh_override = mesh
        self.size_override = size
        self.uniform_overrides: dict[str, Any] = dict(uniforms or {})
        self.program: CompiledProgram | None = None  # the last good program
        self.stages: dict[str, Processed] = {}  # the sources of the last good program
        self.attempted: dict[str, Processed] = {}  # the sources of the latest compile
        self.diagnostics: list[Diagnostic] = []  # of the latest compile attempt
        self.warnings: list[Diagnostic] = []  # mesh, texture and uniform problems
        self.mesh: Mesh | None = None
        self._gpu_mesh: GpuMesh | None = None
        self._textures: dict[str, Any] = {}  # uniform name -> moderngl.Texture
        self.camera_override: Camera | None = None
        self.time = 0.0
        self.generation = 0  # bumped on every change that can alter the image

    # -- GL objects, made on first use ---------------------------------------------------
    @property
    def ctx(self) -> moderngl.Context:
        if self._ctx is None:
            from shaderbench.render.context import create_context

            self._ctx = create_context()
        return self._ctx

    @property
    def renderer(self) -> Renderer:
        if self._renderer is None:
            from shaderbench.render.renderer import Renderer

            self._renderer = Renderer(self.ctx)
        return self._renderer

    @property
    def cache(self) -> ProgramCache:
        if self._cache is None:
            from shaderbench.render.program import ProgramCache

            self._cache = ProgramCache(self.ctx)
        return self._cache

    # -- settings ------------------------------------------------------------------------
    @property
    def size(self) -> tuple[int, int]:
        return self.size_override or self.manifest.size

    @property
    def watched_files(self) -> set[Path]:
        """Every file whose change affects this project (for the watcher)."""
        files = {self.manifest.path}
        for p in [*self.stages.values(), *self.attempted.values()]:
            files.update(p.files)
        files.update((self.manifest.shaders.vertex, self.manifest.shaders.fragment))
        mesh_file = self._mesh_file()
        if mesh_file is not None:
            files.add(mesh_file)
        for spec in self.manifest.textures.values():
            if spec.file is not None:
                files.add(spec.file)
        if self.mesh is not None and self.mesh.diffuse_texture is not None:
            files.add(self.mesh.diffuse_texture)
        return {f.resolve() for f in files}

    def _mesh_file(self) -> Path | None:
        if self.mesh_override is not None:
            from shaderbench.geometry.primitives import PRIMITIVES

            if str(self.mesh_override) in PRIMITIVES:
                return None
            return Path(self.mesh_override).resolve()
        return self.manifest.mesh.file

    # -- compile -------------------------------------------------------------------------
    def preprocess(self) -> dict[str, Processed]:
        """Both stages as the driver will see them (pure text work, no GL)."""
        m = self.manifest
        out = {}
        for stage, path in (("vertex", m.shaders.vertex), ("fragment", m.shaders.fragment)):
            try:
                out[stage] = preprocess(
                    path,
                    root=m.root,
                    include_paths=m.include_paths,
                    defines=m.defines,
                    stage=stage,
                )
            except (OSError, UnicodeDecodeError) as exc:
                raise ProjectError(f"{path}: cannot read {stage} shader: {exc}") from None
        return out

    def compile(self) -> bool:
        """Preprocess and compile; keep the last good program on failure. True on success."""
        try:
            stages = self.preprocess()
        except ProjectError as exc:
            self.diagnostics = [Diagnostic("error", str(exc))]
            return False
        try:
            program = self.cache.get(stages)
        except ShaderCompileError as exc:
            self.diagnostics = exc.diagnostics
            self.attempted = stages
            return False
        self.diagnostics = [d for p in stages.values() for d in p.diagnostics]
        self.attempted = stages
        if program is not self.program:
            if self.program is not None:
                self.cache.unpin(self.program.key)
            self.cache.pin(program.key)
            self.program = program
            self.generation += 1
        self.stages = stages
        return True

    def check(self) -> list[Diagnostic]:
        """Compile only; return every diagnostic (errors and warnings)."""
        self.compile()
        return list(self.diagnostics)

    # -- mesh, textures ------------------------------------------------------------------
    def load_mesh(self) -> Mesh:
        """Build or load the mesh the manifest (or the override) names."""
        from shaderbench.geometry.primitives import PRIMITIVES, make_primitive

        spec = self.manifest.mesh
        override = self.mesh_override
        if override is not None and str(override) in PRIMITIVES:
            return make_primitive(str(override))
        path = Path(override) if override is not None else spec.file
        if path is not None:
            from shaderbench.geometry.loaders import load_mesh

            return load_mesh(path, project_root=self.root)
        assert spec.primitive is not None
        return make_primitive(spec.primitive, **spec.params)

    def _ensure_mesh(self) -> GpuMesh:
        if self._gpu_mesh is None:
            from shaderbench.geometry.checks import check_mesh

            mesh = self.load_mesh()
            needs = set(self.program.attributes) if self.program is not None else set()
            warnings = check_mesh(mesh, needs=needs)
            self.warnings = [w for w in self.warnings if w.stage != "mesh"] + [
                Diagnostic("warning", w, mesh.source, stage="mesh") for w in warnings
            ]
            self.mesh = mesh
            self._gpu_mesh = self.renderer.upload_mesh(mesh)
        return self._gpu_mesh

    def _ensure_textures(self) -> dict[str, Any]:
        """Load the textures the program samples (and only those)."""
        from shaderbench.render.renderer import TextureOptions
        from shaderbench.textures import load_image

        assert self.program is not None
        wanted = {n for n, u in self.program.uniforms.items() if "sampler" in u.glsl_type}
        for name in list(self._textures):
            if name not in wanted:
                self._textures.pop(name).release()
        for name in sorted(wanted):
            if name in self._textures:
                continue
            spec = self.manifest.textures.get(name)
            if spec is None:
                self._warn_once(
                    f"sampler {name} has no texture in [textures] of shaderbench.toml; "
                    "it samples black",
                    "texture",
                )
                continue
            source: Any = spec.file
            if spec.from_mesh:
                mesh = self.mesh
                source = None
                if mesh is not None:
                    source = getattr(mesh, "diffuse_image", None) or mesh.diffuse_texture
                if source is None:
                    raise TextureError(
                        f"{self.manifest.path}: textures.{name}: the mesh has no diffuse texture"
                    )
            image = load_image(source)
            options = TextureOptions(spec.wrap, spec.filter, spec.mipmaps, spec.srgb)
            self._textures[name] = self.renderer.make_texture(image.pixels, options)
        return self._textures

    def _warn_once(self, message: str, stage: str) -> None:
        if not any(w.message == message for w in self.warnings):
            self.warnings.append(Diagnostic("warning", message, self.manifest.path, stage=stage))

    # -- camera and uniforms -------------------------------------------------------------
    @property
    def camera(self) -> Camera:
        if self.camera_override is not None:
            return self.camera_override
        c = self.manifest.camera
        if c is not None:
            return Camera(c.position, c.target, c.up, c.fov, c.near, c.far)
        return self.framed_camera()

    def framed_camera(self) -> Camera:
        """A camera that shows the whole mesh, with its model transform applied."""
        from shaderbench.geometry.framing import frame_mesh

        self._ensure_mesh()
        assert self.mesh is not None
        lo, hi = self.mesh.bounds()
        corners = np.array(
            [[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        world = (self.model_matrix() @ corners.T).T[:, :3]
        w, h = self.size
        fov = self.manifest.camera.fov if self.manifest.camera else 45.0
        pos, tgt, near, far = frame_mesh(world.min(axis=0), world.max(axis=0), fov, w / h)
        return Camera(tuple(pos), tuple(tgt), (0.0, 1.0, 0.0), fov, near, far)

    def model_matrix(self) -> np.ndarray:
        t = self.manifest.model
        return model_matrix(t.translate, t.rotate, t.scale)

    def uniform_values(self) -> dict[str, Any]:
        """Manifest values with the session's overrides applied (name -> value)."""
        values = {name: spec.value for name, spec in self.manifest.uniforms.items()}
        values.update(self.uniform_overrides)
        return values

    def system_uniforms(self) -> dict[str, Any]:
        w, h = self.size
        cam = self.camera
        model = self.model_matrix()
        return {
            "u_model": model,
            "u_view": cam.view_matrix(),
            "u_projection": cam.projection_matrix(w / h),
            "u_normal_matrix": normal_matrix(model),
            "u_camera_pos": cam.position,
            "u_time": self.time,
            "u_resolution": (float(w), float(h)),
        }

    def set_uniform(self, name: str, value: Any) -> None:
        self.uniform_overrides[name] = value
        self.generation += 1

    def reset_uniform(self, name: str) -> None:
        if self.uniform_overrides.pop(name, None) is not None:
            self.generation += 1

    def set_camera(self, camera: Camera | None) -> None:
        self.camera_override = camera
        self.generation += 1

    # -- render --------------------------------------------------------------------------
    def render(self, *, size: tuple[int, int] | None = None) -> Frame:
        """Render the final image with the last good program.

        Raises :class:`ShaderCompileError` when no program ever compiled, and
        :class:`MeshError` / :class:`TextureError` for unusable assets.
        """
        from shaderbench.render.renderer import DrawOptions, Frame

        if self.program is None and not self.compile():
            raise ShaderCompileError(
                "the shaders do not compile and there is no earlier good program",
                self.diagnostics,
            )
        assert self.program is not None
        if size is not None and size != self.size:
            self.size_override = size
        gpu = self._ensure_mesh()
        textures = self._ensure_textures()
        uniforms = self._checked_uniforms(self.program)
        opts = self.manifest.render
        options = DrawOptions(
            opts.cull, opts.depth_test, opts.msaa, opts.wireframe, self.manifest.clear_color
        )
        (images,), seconds = self.renderer.timed(
            lambda: (
                self.renderer.draw(
                    self.program, gpu, uniforms, textures, size=self.size, options=options
                ),
            )
        )
        return Frame(final=images[0], render_s=seconds)

    def _checked_uniforms(self, program: CompiledProgram) -> dict[str, Any]:
        """System + user uniforms the program declares, with mismatches reported."""
        from shaderbench.render.renderer import write_uniform

        values = {**self.uniform_values(), **self.system_uniforms()}
        out = {}
        self.warnings = [w for w in self.warnings if w.stage != "uniforms"]
        for name, info in program.uniforms.items():
            if "sampler" in info.glsl_type:
                continue
            if name not in values:
                self.warnings.append(
                    Diagnostic(
                        "warning",
                        f"uniform {info.glsl_type} {name} has no value in [uniforms] of "
                        "shaderbench.toml; it stays 0",
                        self.manifest.path,
                        stage="uniforms",
                    )
                )
                continue
            try:
                write_uniform(program.program[name], info, values[name])
            except ValueError as exc:
                self.warnings.append(
                    Diagnostic(
                        "error", f"uniforms.{name}: {exc}", self.manifest.path, stage="uniforms"
                    )
                )
                continue
            out[name] = values[name]
        return out

    # -- reload --------------------------------------------------------------------------
    def reload(self, paths: Iterable[Path] | None = None) -> ReloadReport:
        """Apply file changes: only what each change affects is redone.

        ``None`` reloads everything. A manifest that no longer loads is reported (in the
        report's errors and :attr:`diagnostics`) and the previous manifest stays in effect.
        """
        report = ReloadReport()
        changed = None if paths is None else {Path(p).resolve() for p in paths}
        report.changed = changed or set()
        everything = changed is None
        manifest_path = self.manifest.path.resolve()
        if everything or manifest_path in changed:  # type: ignore[operator]
            try:
                new = load_manifest(manifest_path)
            except ProjectError as exc:
                d = Diagnostic("error", str(exc), manifest_path, stage="manifest")
                report.errors.append(d)
                self.diagnostics = [d]
                return report
            old, self.manifest = self.manifest, new
            report.manifest = True
            self.generation += 1
            if everything or (old.mesh != new.mesh or old.model != new.model):
                self._drop_mesh()
                report.mesh = True
            if old.textures != new.textures:
                self._drop_textures()
                report.textures.update(new.textures)
            stage_inputs = lambda m: (m.shaders, m.include_paths, m.defines)  # noqa: E731
            if everything or stage_inputs(old) != stage_inputs(new):
                report.compiled = self.compile()
        if changed is not None:
            stages = [*self.stages.values(), *self.attempted.values()]
            shader_files = {f.resolve() for p in stages for f in p.files}
            shader_files |= {
                self.manifest.shaders.vertex.resolve(),
                self.manifest.shaders.fragment.resolve(),
            }
            if changed & shader_files and not report.compiled:
                ok = self.compile()
                report.compiled = ok
                if not ok:
                    report.errors.extend(d for d in self.diagnostics if d.is_error)
            mesh_file = self._mesh_file()
            if mesh_file is not None and mesh_file.resolve() in changed:
                self._drop_mesh()
                report.mesh = True
                self.generation += 1
            for name, spec in self.manifest.textures.items():
                files = {spec.file.resolve()} if spec.file is not None else set()
                if spec.from_mesh and self.mesh is not None and self.mesh.diffuse_texture:
                    files.add(self.mesh.diffuse_texture.resolve())
                if files & changed and name in self._textures:
                    self._textures.pop(name).release()
                    report.textures.add(name)
                    self.generation += 1
        elif not report.compiled:
            report.compiled = self.compile()
        return report

    def _drop_mesh(self) -> None:
        if self._gpu_mesh is not None:
            self.renderer.forget(gpu=self._gpu_mesh)
            self._gpu_mesh.release()
        self._gpu_mesh = None
        self.mesh = None

    def _drop_textures(self) -> None:
        for tex in self._textures.values():
            tex.release()
        self._textures.clear()

    def set_mesh(self, mesh: str | Path | None) -> None:
        """Switch to a primitive name or a mesh file (None: the manifest's mesh)."""
        self.mesh_override = mesh
        self._drop_mesh()
        self._drop_textures()
        self.generation += 1

    def all_diagnostics(self) -> list[Diagnostic]:
        return [*self.diagnostics, *self.warnings]

    def close(self) -> None:
        self._drop_mesh()
        self._drop_textures()
        if self._renderer is not None:
            self._renderer.release()
        if self._cache is not None:
            self._cache.release()
