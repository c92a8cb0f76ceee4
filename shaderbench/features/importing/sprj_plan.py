"""A SHADERed project as an import plan: one GLSL pass, its item, camera and clear colour.

The pass imported is the first active GLSL shader pass that draws into the window and has
a geometry or model item (SHADERed's final picture); every other pass is listed as not
imported, with the reason (HLSL, compute, audio, renders into a render texture, inactive).
From that pass:

- geometry items become primitives (``Cube`` a cube, ``Sphere`` a sphere, ``Plane`` and the
  screen quads a plane, turned as SHADERed draws them); a model item becomes the mesh (the
  file is copied, an OBJ with its ``.mtl`` and the textures it names); the item's position,
  rotation and scale become ``[model]``;
- system variables become bindings (``matVP`` -> ``view_projection``); other variables
  uniforms with their values (an item's own values, ``<itemvalues>``, win);
- the input layout binds vertex inputs by location (or declaration order);
- texture objects bound to the pass become ``[textures]`` (slot k: the sampler with
  ``binding = k``, else the k-th sampler the fragment shader declares);
- active macros become ``[defines]``; render states before the item ``[render]``;
- the camera (arc-ball or first-person) and the clear colour are kept.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace
from pathlib import Path
from typing import Any

from shaderbench.core.errors import ProjectError
from shaderbench.features.importing.defaults import Scene
from shaderbench.features.importing.plan import ImportPlan, ImportReport, read_shader
from shaderbench.features.importing.sprj import (
    SprjItem,
    SprjPass,
    SprjProject,
    SprjVariable,
    read_sprj,
)
from shaderbench.glsl.bindings import (
    SHADERED_ATTRIBUTES,
    SHADERED_SYSTEM_VALUES,
    SHADERED_UNSUPPORTED,
    SYSTEM_VALUES,
)
from shaderbench.glsl.interface import ShaderInterface, merge_interfaces, read_interface
from shaderbench.project import shortest_float32

__all__ = ["HLSL_SUFFIXES", "sprj_plan"]

HLSL_SUFFIXES = (".hlsl", ".fx", ".hlsli", ".cg")
Mat3 = list[list[float]]


# --------------------------------------------------------------------------- rotations


def _rx(a: float) -> Mat3:
    c, s = math.cos(a), math.sin(a)
    return [[1, 0, 0], [0, c, -s], [0, s, c]]


def _ry(a: float) -> Mat3:
    c, s = math.cos(a), math.sin(a)
    return [[c, 0, s], [0, 1, 0], [-s, 0, c]]


def _rz(a: float) -> Mat3:
    c, s = math.cos(a), math.sin(a)
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def _mul(a: Mat3, b: Mat3) -> Mat3:
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def _apply(m: Mat3, v: tuple[float, float, float]) -> tuple[float, float, float]:
    return tuple(sum(m[i][k] * v[k] for k in range(3)) for i in range(3))  # type: ignore[return-value]


def _yaw_pitch_roll(yaw: float, pitch: float, roll: float) -> Mat3:
    """glm::yawPitchRoll (radians): Ry(yaw) * Rx(pitch) * Rz(roll)."""
    return _mul(_mul(_ry(yaw), _rx(pitch)), _rz(roll))


def _euler_xyz_degrees(r: Mat3) -> list[float]:
    """Angles (x, y, z) in degrees with r = Rz(z) Ry(y) Rx(x): ``[model] rotate``."""
    sy = -r[2][0]
    sy = max(-1.0, min(1.0, sy))
    y = math.asin(sy)
    if abs(math.cos(y)) > 1e-6:
        x = math.atan2(r[2][1], r[2][2])
        z = math.atan2(r[1][0], r[0][0])
    else:  # gimbal lock: put it all in x
        x = math.atan2(-r[1][2], r[1][1])
        z = 0.0
    return [_tidy(math.degrees(a)) for a in (x, y, z)]


def _tidy(x: float) -> float:
    return round(x, 4) + 0.0


# --------------------------------------------------------------------------- the item


_BASE_PLANE = _rx(-math.pi / 2)  # our plane (XZ, facing +Y) -> SHADERed's (XY, facing -Z)


def _geometry(
    item: SprjItem, report: ImportReport
) -> tuple[dict[str, Any], Mat3, list[float], float]:
    """(mesh table, base rotation, extra scale, bounding radius) for a geometry item."""
    kind = item.fields.get("type", "Cube")
    w, h, d = (item.number(k, 1.0) for k in ("width", "height", "depth"))
    identity: Mat3 = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    if kind == "Cube":
        return (
            {"primitive": "cube", "size": 1.0},
            identity,
            [w, h, d],
            0.5 * math.sqrt(w * w + h * h + d * d),
        )
    if kind == "Sphere":
        return {"primitive": "sphere", "radius": w}, identity, [1.0, 1.0, 1.0], w
    if kind in ("Plane", "ScreenQuad", "ScreenQuadNDC"):
        if kind != "Plane":
            w = h = 2.0
            report.unsupported.append(
                f"item {item.name}: {kind} is drawn as a 2x2 plane facing the camera's default "
                "side (shaderbench has no screen-quad pass); a vertex shader that writes its "
                "positions to clip space still fills the view"
            )
        return {"primitive": "plane", "size": 1.0}, _BASE_PLANE, [w, 1.0, h], 0.5 * math.hypot(w, h)
    report.unsupported.append(
        f"item {item.name}: geometry {kind} has no primitive here; a plane is drawn"
    )
    return {"primitive": "plane", "size": 1.0}, _BASE_PLANE, [w, 1.0, h], 0.5 * math.hypot(w, h)


def _model_table(item: SprjItem, base: Mat3, extra: list[float]) -> dict[str, Any] | None:
    """``[model]`` from the item's position, rotation (radians) and scale: the matrix
    T * yawPitchRoll * S * diag(extra) * base, written as translate * rotate * scale."""
    rot = _mul(
        _yaw_pitch_roll(
            item.number("yaw", 0.0), item.number("pitch", 0.0), item.number("roll", 0.0)
        ),
        base,
    )
    s = [
        item.number("scaleX", 1.0) * extra[0],
        item.number("scaleY", 1.0) * extra[1],
        item.number("scaleZ", 1.0) * extra[2],
    ]
    # base^T * diag(s) * base is diagonal for an axis rotation: permute the scale with it.
    scale = [0.0, 0.0, 0.0]
    for i in range(3):
        axis = max(range(3), key=lambda r: abs(base[r][i]))
        scale[i] = s[axis]
    table: dict[str, Any] = {}
    t = [item.number(k, 0.0) for k in "xyz"]
    if any(t):
        table["translate"] = [_tidy(x) for x in t]
    angles = _euler_xyz_degrees(rot)
    if any(angles):
        table["rotate"] = angles
    if any(abs(x - 1.0) > 1e-9 for x in scale):
        table["scale"] = [_tidy(x) for x in scale]
    return table or None


def _copy_model(project: SprjProject, item: SprjItem, plan: ImportPlan) -> float:
    """Add the model file (and an OBJ's materials and textures) to ``plan.files``."""
    rel = item.fields.get("filepath", "").replace("\\", "/")
    source = (project.folder / rel).resolve()
    if not rel or not source.is_file():
        raise ProjectError(
            f"{project.path}: item {item.name!r} (model) <filepath>: the file "
            f"{rel or '(empty)'} does not exist",
            file=str(project.path),
            key=f"item[@name='{item.name}']/filepath",
        )
    plan.files[source.name] = source
    plan.mesh = {"file": source.name}
    plan.report.kept.append(f"model {rel} (copied as {source.name})")
    if item.flag("grouponly"):
        plan.report.unsupported.append(
            f"item {item.name}: only group {item.fields.get('group', '?')!r} drawn in SHADERed; "
            "the whole model is drawn here"
        )
    if source.suffix.lower() == ".obj":
        _copy_obj_sidecars(source, plan)
    return _mesh_radius(source)


def _copy_obj_sidecars(obj: Path, plan: ImportPlan) -> None:
    try:
        text = obj.read_text("utf-8", errors="replace")
    except OSError:
        return
    for mtl_name in re.findall(r"^\s*mtllib\s+(.+?)\s*$", text, re.MULTILINE):
        mtl = (obj.parent / mtl_name).resolve()
        if not mtl.is_file() or mtl.parent != obj.parent:
            continue
        plan.files[mtl.name] = mtl
        mtl_text = mtl.read_text("utf-8", errors="replace")
        for tex in re.findall(r"^\s*map_\w+\s+(?:-\S+\s+\S+\s+)*(.+?)\s*$", mtl_text, re.MULTILINE):
            path = (obj.parent / tex.replace("\\", "/")).resolve()
            if path.is_file() and path.parent == obj.parent:
                plan.files[path.name] = path


def _mesh_radius(path: Path) -> float:
    """Half the diagonal of the model's bounding box (1 when it cannot be loaded here)."""
    try:
        from shaderbench.geometry import load_mesh

        mesh = load_mesh(path)
        lo, hi = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
        return float(max(0.5 * math.dist(lo.tolist(), hi.tolist()), 1e-6))
    except Exception:  # only a default value depends on it
        return 1.0


# --------------------------------------------------------------------------- camera


def _camera(project: SprjProject) -> dict[str, Any] | None:
    """SHADERed's camera as ``[camera]``: arc-ball (distance, pitch, yaw, roll in degrees,
    looking at the origin) or first person (position, yaw, pitch); fov 45, near 0.1, far
    1000 as SHADERed projects."""
    cam = project.camera
    if cam is None:
        return None

    def num(*tags: str, default: float = 0.0) -> float:
        for tag in tags:
            try:
                return float(cam[tag])
            except (KeyError, ValueError):
                continue
        return default

    if cam.get("fp", "false").lower() == "true":
        pos = (num("positionX"), num("positionY"), num("positionZ", default=7.0))
        r = _yaw_pitch_roll(math.radians(num("yaw")), math.radians(num("pitch")), 0.0)
        fwd = _apply(r, (0.0, 0.0, 1.0))
        target = tuple(p - f for p, f in zip(pos, fwd, strict=True))
        up = (0.0, 1.0, 0.0)
    else:
        distance = min(max(num("distance", default=7.0), 2.0), 50.0)
        # version 1 wrote rotationX/Y/Z for yaw/pitch/roll
        r = _yaw_pitch_roll(
            math.radians(num("yaw", "rotationX")),
            math.radians(num("pitch", "rotationY")),
            math.radians(num("roll", "rotationZ")),
        )
        pos = _apply(r, (0.0, 0.0, -distance))
        target = (0.0, 0.0, 0.0)
        up = _apply(r, (0.0, 1.0, 0.0))
    return {
        "position": [_tidy(x) for x in pos],
        "target": [_tidy(x) for x in target],
        "up": [_tidy(x) for x in up],
        "fov": 45.0,
        "near": 0.1,
        "far": 1000.0,
    }


def _scene(camera: dict[str, Any] | None, radius: float) -> Scene:
    if camera is None:
        return Scene(radius=radius)
    front = [p - t for p, t in zip(camera["position"], camera["target"], strict=True)]
    n = math.sqrt(sum(x * x for x in front)) or 1.0
    return Scene(tuple(x / n for x in front), tuple(camera["up"]), radius)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- the pass


def _language(project: SprjProject, p: SprjPass) -> str | None:
    """Why this pass cannot be imported, or None."""
    if not p.active:
        return "inactive"
    if p.kind != "shader":
        return f"a {p.kind} pass"
    vs, ps = p.shader("vs"), p.shader("ps")
    if vs is None or ps is None:
        return "no vertex and pixel shader"
    if any(Path(s.path).suffix.lower() in HLSL_SUFFIXES for s in (vs, ps)):
        return "HLSL shaders (only GLSL is imported)"
    if not p.to_window:
        names = ", ".join(t for t in p.targets if t)
        return f"renders into the render texture {names}"
    if not any(i.kind in ("geometry", "model") for i in p.items):
        return "no geometry or model item"
    return None


def _choose_pass(project: SprjProject, report: ImportReport) -> SprjPass:
    reasons: list[str] = []
    chosen = None
    for p in project.passes:
        why = _language(project, p)
        if chosen is None and why is None:
            chosen = p
            continue
        why = why or "a second window pass (one pass is imported)"
        reasons.append(f"pass {p.name!r}: {why}")
        report.unsupported.append(f"pass {p.name}: {why}")
    if chosen is None:
        found = "; ".join(reasons) or "no passes"
        raise ProjectError(
            f"{project.path}: pipeline: no GLSL shader pass that draws a geometry or model "
            f"item into the window ({found})",
            file=str(project.path),
            key="pipeline",
        )
    return chosen


def _shader_path(project: SprjProject, p: SprjPass, stage: str) -> Path:
    shader = p.shader(stage)
    assert shader is not None
    path = (project.folder / shader.path).resolve()
    if not path.is_file():
        raise ProjectError(
            f'{project.path}: pass {p.name!r} <shader type="{stage}">: the file '
            f"{shader.path} does not exist",
            file=str(project.path),
            key=f"pass[@name='{p.name}']/shader[@type='{stage}']",
        )
    return path


_SHADERED_TYPES = {
    "bool": ("bool", 1),
    "bool2": ("bvec2", 2),
    "bool3": ("bvec3", 3),
    "bool4": ("bvec4", 4),
    "int": ("int", 1),
    "int2": ("ivec2", 2),
    "int3": ("ivec3", 3),
    "int4": ("ivec4", 4),
    "float": ("float", 1),
    "float2": ("vec2", 2),
    "float3": ("vec3", 3),
    "float4": ("vec4", 4),
    "float2x2": ("mat2", 4),
    "float3x3": ("mat3", 9),
    "float4x4": ("mat4", 16),
}


def _value(var: SprjVariable, values: tuple[str, ...]) -> Any:
    """A variable's values (texts) as a uniform value of its type; None when unreadable."""
    glsl, n = _SHADERED_TYPES.get(var.type, (None, 0))
    if glsl is None or len(values) < n:
        return None
    try:
        if glsl.startswith(("b", "bool")):
            items: list[Any] = [v.lower() in ("true", "1") for v in values[:n]]
        elif glsl.startswith(("i", "int")):
            items = [int(float(v)) for v in values[:n]]
        else:
            items = [shortest_float32(float(v)) for v in values[:n]]
    except ValueError:
        return None
    return items[0] if n == 1 else tuple(items)


def _gl_names(interface: ShaderInterface) -> dict[str, str]:
    """A variable's name -> the OpenGL name it has: itself for a plain uniform,
    ``Block.member`` for a member of a uniform block with an instance name."""
    out = {u.name: u.name for u in interface.uniforms}
    for block in interface.blocks:
        for m in block.members:
            out.setdefault(m.name, f"{block.name}.{m.name}" if block.instance else m.name)
    return out


def _variables(p: SprjPass, item: SprjItem, interface: ShaderInterface, plan: ImportPlan) -> None:
    declared = _gl_names(interface)
    item_values = {var: vals for var, owner, vals in p.item_values if owner == item.name}
    for var in p.variables:
        if var.name not in declared:
            plan.report.unsupported.append(f"variable {var.name}: not declared in the shaders")
            continue
        if declared[var.name] != var.name:
            var = replace(var, name=declared[var.name])  # a uniform block's member
        if var.system:
            _system_variable(var, plan)
            continue
        values = item_values.get(var.name, var.values)
        if var.function == "MatrixIdentity":
            n = {"float2x2": 2, "float3x3": 3, "float4x4": 4}.get(var.type, 4)
            plan.values[var.name] = tuple(
                1.0 if i == j else 0.0 for i in range(n) for j in range(n)
            )
            continue
        if var.function:
            plan.report.unsupported.append(
                f"variable {var.name}: SHADERed's function {var.function} has no equivalent; "
                "it gets a default value"
            )
            continue
        value = _value(var, values)
        if value is None:
            plan.report.warnings.append(
                f"variable {var.name}: its {var.type} value could not be read; a default is used"
            )
            continue
        plan.values[var.name] = value
        where = f" (item {item.name}'s value)" if var.name in item_values else ""
        plan.report.kept.append(f"variable {var.name} = {_show(value)}{where}")
    for var, owner, _ in p.item_values:
        if owner != item.name:
            plan.report.unsupported.append(
                f"the value of {var} for item {owner} (only item {item.name} is drawn)"
            )


def _show(value: Any) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in value) + "]"
    return f"{value:g}" if isinstance(value, float) else str(value)


def _system_variable(var: SprjVariable, plan: ImportPlan) -> None:
    system = var.system or ""
    if system in SHADERED_UNSUPPORTED:
        plan.report.unsupported.append(
            f"variable {var.name}: system value {system} ({SHADERED_UNSUPPORTED[system]}); "
            "it gets a default value"
        )
        return
    value = SHADERED_SYSTEM_VALUES.get(system)
    if value is None:
        plan.report.unsupported.append(
            f"variable {var.name}: unknown system value {system!r}; it gets a default value"
        )
        return
    why = f"SHADERed system value {system}"
    if var.invert:
        inverse = f"{value}_inverse"
        if inverse not in SYSTEM_VALUES:
            plan.report.unsupported.append(
                f"variable {var.name}: the inverse of {system} has no equivalent; {value} is bound"
            )
        else:
            value, why = inverse, f"{why}, inverted"
    if var.last_frame:
        plan.report.unsupported.append(
            f"variable {var.name}: the previous frame's {system}; this frame's is bound"
        )
    plan.bindings[var.name] = (value, why)


def _layout(p: SprjPass, interface: ShaderInterface, plan: ImportPlan) -> None:
    """Input layout item k feeds the input at location k, else the k-th declared input."""
    inputs = list(interface.inputs)
    by_location = {i.location: i for i in inputs if i.location is not None}
    for k, value in enumerate(p.layout):
        attribute = SHADERED_ATTRIBUTES.get(value)
        inp = by_location.get(k) or (
            inputs[k] if k < len(inputs) and inputs[k].location is None else None
        )
        if inp is None:
            continue
        if attribute is None:
            plan.report.unsupported.append(
                f"input layout item {k}: {value!r} has no mesh attribute here"
            )
            continue
        plan.bindings[inp.name] = (attribute, f"SHADERed input layout item {k} ({value})")


def _textures(
    project: SprjProject,
    p: SprjPass,
    fragment: ShaderInterface,
    interface: ShaderInterface,
    plan: ImportPlan,
) -> None:
    samplers = [leaf for leaf in fragment.samplers] or list(interface.samplers)
    by_binding = {}
    for u in interface.uniforms:
        if u.binding is not None and u.is_sampler:
            by_binding[u.binding] = u.name
    for obj in project.objects:
        slots = [slot for slot, name in obj.binds if name == p.name]
        if not slots:
            if obj.binds:
                plan.report.unsupported.append(f"{obj.kind} {obj.name}: bound to other passes only")
            continue
        if obj.kind != "texture" or obj.cube or obj.attributes.get("keyboard_texture") == "true":
            what = "cube map" if obj.cube else obj.kind
            plan.report.unsupported.append(
                f"{what} {obj.name} (slot {slots[0]}): no equivalent; the sampler samples a checker"
            )
            continue
        source = (project.folder / obj.name).resolve()
        if not source.is_file():
            raise ProjectError(
                f'{project.path}: <object type="texture" path="{obj.name}">: the file does '
                "not exist",
                file=str(project.path),
                key=f"object[@path='{obj.name}']",
            )
        for slot in slots:
            sampler = by_binding.get(slot) or (
                samplers[slot].gl_name if slot < len(samplers) else None
            )
            if sampler is None:
                plan.report.unsupported.append(
                    f"texture {obj.name} at slot {slot}: the shaders have no sampler for it"
                )
                continue
            plan.files[source.name] = source
            plan.textures[sampler] = source.name


def _render_state(p: SprjPass, item: SprjItem, plan: ImportPlan) -> None:
    state: dict[str, Any] = {}
    for other in p.items:
        if other is item:
            break
        if other.kind != "renderstate":
            continue
        if other.flag("wireframe"):
            state["wireframe"] = True
        if not other.flag("cull", True):
            state["cull"] = "none"
        elif other.flag("cullfront"):
            state["cull"] = "front"
        if "depthtest" in other.fields and not other.flag("depthtest", True):
            state["depth_test"] = False
        for tag in ("blend", "stenciltest"):
            if other.flag(tag):
                plan.report.unsupported.append(
                    f"render state {other.name}: {tag} has no equivalent"
                )
        if "ccw" in other.fields and not other.flag("ccw", True):
            plan.report.unsupported.append(
                f"render state {other.name}: clockwise front faces are not supported"
            )
    if state:
        plan.render = state


def sprj_plan(path: Path | str, name: str | None = None) -> ImportPlan:
    """The plan for a SHADERed project (see the module docs)."""
    project = read_sprj(path)
    report = ImportReport(str(path))
    p = _choose_pass(project, report)
    plan = ImportPlan(
        name or project.path.stem,
        _shader_path(project, p, "vs"),
        _shader_path(project, p, "ps"),
        report,
    )
    for shader in p.shaders:
        if shader.stage not in ("vs", "ps") and shader.used:
            report.unsupported.append(
                f"pass {p.name}: the {shader.stage} shader {shader.path} (only vertex and pixel "
                "shaders are imported)"
            )
    report.kept.append(f"pass {p.name}")
    plan.defines = {n: (v or "1") for n, v, active in p.macros if active and n}
    for n, _, active in p.macros:
        if not active:
            report.unsupported.append(f"macro {n}: inactive in SHADERed; left out")
    vs = read_interface(read_shader(plan.vertex, "vertex shader"), plan.defines)
    fs = read_interface(read_shader(plan.fragment, "fragment shader"), plan.defines)
    interface = merge_interfaces(vs, fs)
    drawable = [i for i in p.items if i.kind in ("geometry", "model")]
    item = drawable[0]
    for other in p.items:
        if other.kind not in ("geometry", "model", "renderstate"):
            report.unsupported.append(f"item {other.name}: a {other.kind} item has no equivalent")
    for other in drawable[1:]:
        report.unsupported.append(f"item {other.name}: one item is drawn ({item.name})")
    if item.flag("instanced"):
        report.unsupported.append(f"item {item.name}: instancing (one instance is drawn)")
    if item.fields.get("topology", "TriangleList") != "TriangleList":
        report.unsupported.append(
            f"item {item.name}: topology {item.fields['topology']} (drawn as triangles)"
        )
    if item.kind == "model":
        radius = _copy_model(project, item, plan)
        base, extra = [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]], [1.0, 1.0, 1.0]
    else:
        plan.mesh, base, extra, radius = _geometry(item, report)
        report.kept.append(
            f"item {item.name}: {item.fields.get('type', 'Cube')} as the "
            f"{plan.mesh['primitive']} primitive"
        )
    plan.model = _model_table(item, base, extra)
    plan.camera = _camera(project)
    if plan.camera is not None:
        report.kept.append("the camera (SHADERed's fov 45, near 0.1, far 1000)")
    scale = max((abs(x) for x in (plan.model or {}).get("scale", [1.0])), default=1.0)
    plan.scene = _scene(plan.camera, radius * scale)
    if project.clear_color is not None:
        plan.clear_color = [shortest_float32(c) for c in project.clear_color[:3]]
        report.kept.append(f"clear colour {plan.clear_color} (alpha left at 1)")
    _variables(p, item, interface, plan)
    _layout(p, interface, plan)
    _textures(project, p, fs, interface, plan)
    _render_state(p, item, plan)
    if project.include_paths:
        report.unsupported.append(
            f"include paths {', '.join(project.include_paths)}: files next to the shaders are "
            "copied"
        )
    return plan
