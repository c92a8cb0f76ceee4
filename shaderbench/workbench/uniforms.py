"""What the program reads besides the mesh: the camera, the model transform, the system
uniforms and the user's uniform values, written with checks."""

from __future__ import annotations

from collections.abc import Collection, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from shaderbench.core.errors import BadValueError
from shaderbench.geometry.camera import Camera
from shaderbench.geometry.transforms import model_matrix, normal_matrix
from shaderbench.glsl.contract import RESERVED_PREFIX, SYSTEM_UNIFORMS
from shaderbench.glsl.diagnostics import Diagnostic

if TYPE_CHECKING:
    from shaderbench.project import ModelTransform
    from shaderbench.project.uniform_values import FlatUniforms
    from shaderbench.render.program import CompiledProgram
    from shaderbench.workbench.assets import Assets
    from shaderbench.workbench.compile import Compiler
    from shaderbench.workbench.interface import ProgramInterface
    from shaderbench.workbench.session import Session

__all__ = ["Uniforms", "parse_value"]


def parse_value(text: str) -> float | int | bool | tuple[float, ...]:
    """Parse a ``--set`` value: ``0.5``, ``3``, ``true``, ``1,0.5,0`` (vector)."""
    from shaderbench.project.uniform_values import parse_value_text

    return parse_value_text(text)  # type: ignore[return-value]


class Uniforms:
    """The camera, model matrix and uniform values of a session."""

    def __init__(self, session: Session, assets: Assets, compiler: Compiler):
        self._session = session
        self._assets = assets
        self._compiler = compiler
        self._flat_key: tuple[int, int] | None = None
        self._flat: FlatUniforms | None = None
        #: the ProjectError a wrong struct or array value raised (reported by ``checked``)
        self.flat_error: Exception | None = None

    # -- camera and model ------------------------------------------------------------------
    @property
    def camera(self) -> Camera:
        """The override, else the manifest's ``[camera]``, else one framing the mesh."""
        s = self._session
        if s.camera_override is not None:
            return s.camera_override
        if s.manifest.camera is not None:
            return Camera.from_spec(s.manifest.camera)
        return self.framed_camera()

    def framed_camera(self) -> Camera:
        """A camera that shows the whole mesh, with its model transform applied."""
        from shaderbench.geometry.framing import frame_mesh

        self._assets.ensure_mesh()
        lo, hi = self._assets.bounds
        corners = np.array(
            [[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        world = (self.model_matrix() @ corners.T).T[:, :3]
        w, h = self._session.size
        spec = self._session.manifest.camera
        fov = spec.fov if spec else 45.0
        pos, tgt, near, far = frame_mesh(world.min(axis=0), world.max(axis=0), fov, w / h)
        return Camera(tuple(pos), tuple(tgt), (0.0, 1.0, 0.0), fov, near, far)

    @property
    def model_transform(self) -> ModelTransform:
        """The session's model transform: the override, else the manifest's ``[model]``."""
        return self._session.model_override or self._session.manifest.model

    def model_matrix(self) -> np.ndarray:
        """(4, 4) float64: the variant's matrix, else the model transform's."""
        model = self._session.variant.model
        if model is not None:
            return model.copy()
        t = self.model_transform
        return model_matrix(t.translate, t.rotate, t.scale)

    # -- values ----------------------------------------------------------------------------
    def flat(self) -> FlatUniforms | None:
        """The manifest's ``[uniforms]`` checked against the program's interface and
        flattened to OpenGL names (None before a compile, or when a value is wrong: see
        :attr:`flat_error`)."""
        s = self._session
        iface = self._compiler.interface
        if iface is None:
            return None
        key = (id(s.manifest), id(iface))
        if self._flat_key != key:
            from shaderbench.project.uniform_values import flatten_uniforms

            self._flat_key, self._flat, self.flat_error = key, None, None
            try:
                self._flat = flatten_uniforms(
                    s.manifest.uniform_table, iface.interface, bound=iface.bound_uniforms
                )
            except BadValueError as exc:
                self.flat_error = exc.to_error(str(s.manifest.path), s.manifest.path)
        return self._flat

    def uniform_values(self) -> dict[str, Any]:
        """Manifest values with the session's overrides applied: plain uniforms by name,
        struct members and array elements by their OpenGL names (``material.shininess``,
        ``lights[1].color``) once the shaders compiled."""
        s = self._session
        values: dict[str, Any] = {name: spec.value for name, spec in s.manifest.uniforms.items()}
        flat = self.flat()
        if flat is not None:
            values.update({name: e.value for name, e in flat.entries.items()})
        values.update(s.uniform_overrides)
        return values

    def system_uniforms(self, size: tuple[int, int] | None = None) -> dict[str, Any]:
        """The uniforms the workbench provides: its own names (``glsl.contract``) and every
        uniform a binding feeds (``matVP`` -> view_projection), in its declared type.
        ``size``: the pixels of a pass drawn at another size than the session's (of the
        same aspect: views shaded at their thumbnails' size)."""
        from shaderbench.geometry.system_values import system_values, value_for

        s = self._session
        w, h = size or s.size
        cam = self.camera
        model = self.model_matrix()
        view, projection = cam.view_matrix(), cam.projection_matrix(w / h)
        out: dict[str, Any] = {
            "u_model": model,
            "u_view": view,
            "u_projection": projection,
            "u_normal_matrix": normal_matrix(model),
            "u_camera_pos": cam.position,
            "u_time": s.time,
            "u_resolution": (float(w), float(h)),
        }
        iface = self._compiler.interface
        if iface is not None and iface.bindings.uniforms:
            every = system_values(
                view=view,
                projection=projection,
                model=model,
                camera_pos=cam.position,
                size=(w, h),
                time=s.time,
            )
            for name, b in iface.bindings.uniforms.items():
                out[name] = value_for(b.value, b.glsl_type, every)
        return out

    def checked(
        self,
        program: CompiledProgram,
        *,
        write: bool = True,
        folded: Collection[str] = (),
        report: bool = True,
        values: Mapping[str, Any] | None = None,
        size: tuple[int, int] | None = None,
    ) -> dict[str, Any]:
        """Write the system and user uniforms ``program`` declares (uniform blocks laid
        out std140 included); report mismatches (in the session's ``uniforms`` warnings).
        With ``write=False`` only check them.

        ``folded`` are uniforms a specialised program holds as constants (not missing);
        ``report=False`` leaves the warnings as they are (a program drawn beside the one in
        use, such as the A/B baseline). ``size``: the pass's pixels (see
        :meth:`system_uniforms`). Returns the values written (name -> value; an array by its
        base name).
        """
        from shaderbench.render.renderer import uniform_bytes

        given = values or {}
        literals = self._session.literals
        values = {**self.uniform_values(), **given, **self.system_uniforms(size), **literals}
        problems = self._unmatched(program, folded)
        out = {}
        missing: list[tuple[str, str]] = []
        for name, info in program.uniforms.items():
            if "sampler" in info.glsl_type or (
                name.startswith(RESERVED_PREFIX) and name not in values
            ):
                continue  # samplers get texture units; _sb_ uniforms other than tweak
                # mode's literals are the tracer's
            value = values.get(name)
            if value is None and info.array_length > 1:
                value = self._array_value(name, info.array_length, values, problems)
                if value is False:  # some elements have values: reported there
                    continue
            if value is None:
                missing.append((name, info.glsl_type))
                continue
            try:
                data = uniform_bytes(info, program.uniform_components(name), value)
            except ValueError as exc:
                problems.append(self._bad_value(name, exc))
                continue
            if write:
                program.write_uniform(name, data)
            out[name] = value
        problems.extend(self._missing(missing))
        problems.extend(self._blocks(program, values, write))
        if report:
            self._session.set_warnings("uniforms", problems)
        return out

    def write(self, program: CompiledProgram, values: Mapping[str, Any]) -> None:
        """Write just ``values`` (name -> value) that ``program`` declares, after a full
        :meth:`checked` write: the draws of a sweep that change a few uniforms. Raises
        ValueError for a value that does not fit its uniform."""
        from shaderbench.render.renderer import uniform_bytes

        for name, value in values.items():
            info = program.uniforms.get(name)
            if info is not None:
                data = uniform_bytes(info, program.uniform_components(name), value)
                program.write_uniform(name, data)

    def _missing(self, missing: list[tuple[str, str]]) -> list[Diagnostic]:
        """One warning per uniform without a value; a struct or array's parts together."""
        groups: dict[str, list[tuple[str, str]]] = {}
        for name, glsl_type in missing:
            groups.setdefault(name.split(".")[0].split("[")[0], []).append((name, glsl_type))
        out = []
        for top, parts in groups.items():
            if len(parts) == 1 and parts[0][0] == top:
                what = f"uniform {parts[0][1]} {top} has no value"
            else:
                names = ", ".join(n for n, _ in parts[:3]) + (", ..." if len(parts) > 3 else "")
                what = f"{len(parts)} part(s) of uniform {top} have no value ({names})"
            stays = "it stays" if len(parts) == 1 else "they stay"
            out.append(
                self._manifest_warning(f"{what} in [uniforms] of shaderbench.toml; {stays} 0")
            )
        return out

    def _array_value(
        self, name: str, length: int, values: dict[str, Any], problems: list[Diagnostic]
    ) -> list[Any] | bool | None:
        """The elements ``name[0..length-1]`` of a basic-type array as one flat list; None
        when none has a value, False when only some have (reported in ``problems``)."""
        parts = [values.get(f"{name}[{i}]") for i in range(length)]
        if all(p is None for p in parts):
            return None
        missing = [f"{name}[{i}]" for i, p in enumerate(parts) if p is None]
        if missing:
            problems.append(
                self._manifest_warning(f"{', '.join(missing)} have no value; they stay 0")
            )
        flat: list[Any] = []
        for p in parts:
            if p is None:
                continue
            flat.extend(
                np.asarray(p, dtype=np.float64).ravel().tolist() if not isinstance(p, bool) else [p]
            )
        return flat if not missing else None

    def _blocks(
        self, program: CompiledProgram, values: dict[str, Any], write: bool
    ) -> list[Diagnostic]:
        """Fill the program's std140 uniform blocks from ``values``; report the others.

        A ``shared`` or ``packed`` block (the default) has the driver's offsets; when the
        driver's block size is the std140 size, it is filled as std140 (what Mesa and the
        desktop drivers do), with a note saying so.
        """
        from dataclasses import replace

        from shaderbench.glsl.std140 import block_layout, pack_block

        iface = self._compiler.interface
        if iface is None or not program.blocks:
            return []
        out = []
        for binding, block in enumerate(
            b for b in iface.interface.blocks if b.name in program.blocks
        ):
            try:
                if block.packing == "std140":
                    layout = block_layout(block)
                else:
                    layout = block_layout(replace(block, layout=(*block.layout, "std140")))
                    if layout.size != program.blocks[block.name]:
                        block_layout(block)  # raises: offsets that are the driver's own
                    out.append(
                        Diagnostic(
                            "note",
                            f"uniform block {block.name} is {block.packing}: filled as std140, "
                            f"whose size ({layout.size} bytes) the driver's matches; declare it "
                            "layout(std140) to be sure",
                            self._session.manifest.path,
                            stage="uniforms",
                        )
                    )
                data = pack_block(layout, values)
            except ValueError as exc:
                out.append(self._manifest_warning(f"{exc}; its members stay 0"))
                continue
            for entry in layout.entries:
                if entry.gl_name not in values:
                    out.append(
                        self._manifest_warning(
                            f"uniform block {block.name}: {entry.gl_name} ({entry.type}) has no "
                            "value in [uniforms] or [bindings]; it stays 0"
                        )
                    )
            if write:
                program.write_block(block.name, data, binding)
        return out

    def _unmatched(self, program: CompiledProgram, folded: Collection[str]) -> list[Diagnostic]:
        """``--set`` names the program does not have; ``[uniforms]`` it does not use."""
        s = self._session
        out = []
        flat = self.flat()
        if self.flat_error is not None:
            out.append(Diagnostic("error", str(self.flat_error), stage="uniforms"))
        iface = self._compiler.interface
        for name, value in s.uniform_overrides.items():
            if name in folded:
                continue  # a constant of the specialised program
            problem = self._override_problem(program, name, value)
            if problem is not None:
                out.append(Diagnostic("error", f"--set {name}: {problem}", stage="uniforms"))
        active = set(program.uniforms) | set(program.blocks)
        names = list(s.manifest.uniforms)
        if flat is not None:
            names = [*flat.unused, *(e.gl_name for e in flat.entries.values())]
            names = list(dict.fromkeys(names))
        for name in names:
            if _is_active(name, active, program) or name in s.uniform_overrides:
                continue
            if name in folded:
                continue
            if iface is not None and _in_block(name, iface):
                continue
            out.append(
                self._manifest_warning(
                    f"uniforms.{name}: the shaders do not use this uniform (declared and "
                    "used in the code? the compiler drops unused ones)"
                )
            )
        return out

    def _override_problem(self, program: CompiledProgram, name: str, value: Any) -> str | None:
        """Why ``--set name=value`` cannot be applied, or None."""
        iface = self._compiler.interface
        if _is_active(name, set(program.uniforms), program):
            return None
        first = name.split(".")[0].split("[")[0]
        if iface is not None and iface.interface.uniform(first) is not None:
            from shaderbench.project.uniform_values import override_entry

            try:
                override_entry(name, value, iface.interface)
            except BadValueError as exc:
                return exc.detail
            return None  # declared, but dropped by the compiler: nothing to write
        active = ", ".join(
            n
            for n in program.uniforms
            if n not in SYSTEM_UNIFORMS and not n.startswith(RESERVED_PREFIX)
        )
        return f"the program has no active uniform {name} (active: {active or 'none'})"

    def _manifest_warning(self, message: str) -> Diagnostic:
        return Diagnostic("warning", message, self._session.manifest.path, stage="uniforms")

    def _bad_value(self, name: str, exc: ValueError) -> Diagnostic:
        if name in self._session.uniform_overrides:
            return Diagnostic("error", f"--set {name}: {exc}", stage="uniforms")
        path = self._session.manifest.path
        return Diagnostic("error", f"uniforms.{name}: {exc}", path, stage="uniforms")


def _is_active(name: str, active: set[str], program: CompiledProgram) -> bool:
    """``name`` is an active uniform, or an element of an active array (``w[1]`` of ``w``)."""
    if name in active:
        return True
    base, bracket, rest = name.rpartition("[")
    if not bracket or not rest.endswith("]") or not rest[:-1].isdigit():
        return False
    info = program.uniforms.get(base)
    return info is not None and int(rest[:-1]) < info.array_length


def _in_block(name: str, iface: ProgramInterface) -> bool:
    first = name.split(".")[0].split("[")[0]
    for block in iface.interface.blocks:
        if (block.instance and first == block.name) or (
            not block.instance and any(m.name == first for m in block.members)
        ):
            return True
    return False
