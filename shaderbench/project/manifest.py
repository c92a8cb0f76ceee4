"""The project manifest ``shaderbench.toml``: loading, validation, typed description.

:func:`load_manifest` reads a project folder's ``shaderbench.toml`` into a frozen
:class:`Manifest` whose paths are all absolute. Validation stops at the first bad value and
raises :class:`~shaderbench.core.errors.ProjectError` with one line that names the manifest, the
dotted key and what was expected and found::

    projects/x/shaderbench.toml: camera.near: expected a number > 0, found -0.1

The checks are table driven: every table of the manifest is a tuple of :class:`_Field` rows
(key, checker, default) and the top level is the :data:`_TOP_LEVEL` registry of section
parsers; :data:`MANIFEST_KEYS` lists the known keys of each level. A later feature adds a
section by adding its fields and one registry entry.

This module imports only the standard library (``shaderbench check`` must start fast);
:func:`save_uniform_values` imports ``tomlkit`` when it is called.
"""

from __future__ import annotations

import math
import os
import re
import struct
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from shaderbench.core.bounded import read_bounded
from shaderbench.core.errors import BadValueError, ProjectError
from shaderbench.core.fileio import write_atomic
from shaderbench.glsl.contract import SYSTEM_UNIFORMS
from shaderbench.project.binding_table import parse_bindings
from shaderbench.project.schema import (
    expect_bool,
    expect_choice,
    expect_defines,
    expect_identifier,
    expect_number,
    expect_path,
    expect_str,
    expect_table,
    expect_vec,
    fail,
    format_number,
    join_key,
    range_text,
    show,
    unknown,
)
from shaderbench.project.uniform_values import (
    SPEC_KEYS,
    WIDGETS,
    UniformEntry,
    format_path,
    leaf_value,
    parse_path,
    set_in_document,
)

__all__ = [
    "MANIFEST_KEYS",
    "MANIFEST_NAME",
    "MESH_TRANSFORMS",
    "MESH_UP_AXES",
    "PRIMITIVES",
    "SYSTEM_UNIFORMS",
    "CameraSpec",
    "ExportSpec",
    "Manifest",
    "MeshSpec",
    "ModelTransform",
    "ParamSpec",
    "RenderOptions",
    "Shaders",
    "TextureSpec",
    "UniformSpec",
    "UniformValue",
    "ViewSpec",
    "find_manifest",
    "load_manifest",
    "parse_uniform_value",
    "save_uniform_values",
    "shortest_float32",
]

#: The manifest's file name inside a project folder.
MANIFEST_NAME = "shaderbench.toml"

#: A uniform's value: bool, int, float, or a tuple of 2/3/4 (vector) or 9/16 (mat3/mat4,
#: column-major) floats.
UniformValue = bool | int | float | tuple[float, ...]


VIEW_MAPPINGS = ("auto", "signed", "unit", "abs", "heat")
VIEW_TYPES = ("float", "vec2", "vec3", "vec4", "int", "uint", "bool")
_MESH_TEXTURE = "mesh:diffuse"


_LABEL = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-]*")
_STEM = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*")


# --------------------------------------------------------------------------- descriptions


@dataclass(frozen=True)
class Shaders:
    """The program's stages (absolute paths)."""

    vertex: Path
    fragment: Path


@dataclass(frozen=True)
class ParamSpec:
    """One parameter of a built-in primitive: ``int`` or ``float``, default and range."""

    kind: type
    default: int | float
    lo: float
    hi: float | None = None
    lo_open: bool = False  # True: value must be > lo, else >= lo


#: Built-in primitives -> their parameters (in the order :attr:`MeshSpec.params` lists them).
PRIMITIVES: dict[str, dict[str, ParamSpec]] = {
    "sphere": {
        "segments": ParamSpec(int, 64, 3, 4096),
        "rings": ParamSpec(int, 32, 2, 4096),
        "radius": ParamSpec(float, 1.0, 0, lo_open=True),
    },
    "icosphere": {
        "subdivisions": ParamSpec(int, 3, 0, 8),
        "radius": ParamSpec(float, 1.0, 0, lo_open=True),
    },
    "cube": {"size": ParamSpec(float, 2.0, 0, lo_open=True)},
    "plane": {
        "size": ParamSpec(float, 2.0, 0, lo_open=True),
        "subdivisions": ParamSpec(int, 1, 1, 4096),
    },
    "torus": {
        "major_radius": ParamSpec(float, 1.0, 0, lo_open=True),
        "minor_radius": ParamSpec(float, 0.35, 0, lo_open=True),
        "segments": ParamSpec(int, 64, 3, 4096),
        "rings": ParamSpec(int, 32, 3, 4096),
    },
    "cylinder": {
        "radius": ParamSpec(float, 1.0, 0, lo_open=True),
        "height": ParamSpec(float, 2.0, 0, lo_open=True),
        "segments": ParamSpec(int, 64, 3, 4096),
    },
}


def _primitive_defaults(primitive: str) -> dict[str, int | float]:
    return {name: p.default for name, p in PRIMITIVES[primitive].items()}


#: ``[mesh] up``: "auto" (the file's own up axis) or the model's up axis.
MESH_UP_AXES = ("auto", "y", "z", "x", "-y", "-z", "-x")
#: ``[mesh] transforms``: "auto" (the file's node transforms, with the loader's rules),
#: "nodes" (exactly as the file gives them), "none" (the raw vertex data).
MESH_TRANSFORMS = ("auto", "nodes", "none")


@dataclass(frozen=True)
class MeshSpec:
    """The mesh to draw: a built-in ``primitive`` with ``params`` (every parameter, defaults
    filled in) or a mesh ``file`` (``params`` empty). Exactly one of the two is set.

    For a file, how the model is turned upright (see ``docs/mesh-loading.md``): ``up`` (one
    of :data:`MESH_UP_AXES`), ``rotate`` ((x, y, z) degrees after ``up``), ``scale``
    ((x, y, z), none zero) and ``transforms`` (one of :data:`MESH_TRANSFORMS`); the
    geometry layer's ``MeshOptions`` takes the same four fields.
    """

    primitive: str | None = "sphere"
    file: Path | None = None
    params: dict[str, int | float] = field(default_factory=lambda: _primitive_defaults("sphere"))
    up: str = "auto"
    rotate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    transforms: str = "auto"


@dataclass(frozen=True)
class CameraSpec:
    """The ``[camera]`` table: a perspective camera's description (``fov``: the vertical
    field of view in degrees). ``geometry.Camera.from_spec`` makes the camera from it."""

    position: tuple[float, float, float]
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float = 45.0
    near: float = 0.1
    far: float = 100.0


@dataclass(frozen=True)
class ModelTransform:
    """The model matrix as translate * rotate (XYZ Euler, degrees) * scale."""

    translate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class UniformSpec:
    """A user uniform: its initial ``value`` and how the GUI edits it.

    ``value``: bool, int, float, or a tuple of 2/3/4 floats (vec2/3/4) or 9/16 floats
    (mat3/mat4, column-major). ``min``/``max`` apply to every component.
    """

    name: str
    value: UniformValue
    min: float | None = None
    max: float | None = None
    step: float | None = None
    widget: str = "auto"

    @property
    def glsl_type(self) -> str:
        """The GLSL type the value suggests: bool, int, float, vec2..4, mat3 or mat4."""
        if isinstance(self.value, bool):
            return "bool"
        if isinstance(self.value, int):
            return "int"
        if isinstance(self.value, float):
            return "float"
        return {2: "vec2", 3: "vec3", 4: "vec4", 9: "mat3", 16: "mat4"}[len(self.value)]


@dataclass(frozen=True)
class TextureSpec:
    """A sampler uniform ``name`` bound to an image ``file``, or to the mesh's own diffuse
    texture (``from_mesh``; ``file`` is then None)."""

    name: str
    file: Path | None
    from_mesh: bool = False
    wrap: str = "repeat"
    filter: str = "linear"
    mipmaps: bool = True
    srgb: bool = False


@dataclass(frozen=True)
class RenderOptions:
    """Fixed-function state of the one render pass."""

    cull: str = "back"
    depth_test: bool = True
    msaa: int = 1
    wireframe: bool = False


@dataclass(frozen=True)
class ViewSpec:
    """A value shown as its own image: a local variable ``source`` of the fragment shader's
    ``main()`` or a GLSL expression ``expr`` (exactly one is set). ``range`` is the fixed
    (min, max) of the ``heat`` mapping (None: automatic)."""

    name: str
    source: str | None = None
    expr: str | None = None
    type: str | None = None
    mapping: str = "auto"
    range: tuple[float, float] | None = None


@dataclass(frozen=True)
class ExportSpec:
    """Where and how ``shaderbench export`` writes the finished shaders."""

    to: Path
    layout: str = "separate"
    name: str = "shader"
    rename: dict[str, str] = field(default_factory=dict)
    defines: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Manifest:
    """A loaded, validated ``shaderbench.toml``. Every path is absolute.

    ``reference`` names the float64 model in ``shaderbench.features.analysis`` that ``bench``
    and the tests compare the GPU against (None: no analytic reference). ``camera`` None means
    "frame the mesh automatically"; ``views`` empty means the default
    views (every local of the fragment shader's ``main()`` plus ``final``). ``defines``
    values are GLSL text. ``bench`` and ``stress`` are the raw tables, checked by their
    features.

    ``uniforms`` holds the plain values (a number, a vector, a matrix, or a spec table of
    one); ``uniform_table`` is the whole ``[uniforms]`` table as TOML gave it, structs and
    arrays included, checked against the shaders' interface when they are compiled
    (:func:`~shaderbench.project.uniform_values.flatten_uniforms`). ``bindings`` maps shader
    names to mesh attributes and system values (canonical names, see
    :mod:`shaderbench.glsl.bindings`).
    """

    path: Path
    root: Path
    name: str
    shaders: Shaders
    reference: str | None = None
    mesh: MeshSpec = field(default_factory=MeshSpec)
    camera: CameraSpec | None = None
    model: ModelTransform = field(default_factory=ModelTransform)
    uniforms: dict[str, UniformSpec] = field(default_factory=dict)
    uniform_table: dict[str, Any] = field(default_factory=dict)
    bindings: dict[str, str] = field(default_factory=dict)
    textures: dict[str, TextureSpec] = field(default_factory=dict)
    include_paths: tuple[Path, ...] = ()
    defines: dict[str, str] = field(default_factory=dict)
    size: tuple[int, int] = (512, 512)
    clear_color: tuple[float, float, float, float] = (0.08, 0.08, 0.1, 1.0)
    render: RenderOptions = field(default_factory=RenderOptions)
    views: tuple[ViewSpec, ...] = ()
    export: ExportSpec | None = None
    bench: dict[str, Any] = field(default_factory=dict)
    stress: dict[str, Any] = field(default_factory=dict)

    def source_files(self) -> tuple[Path, ...]:
        """The shader files named by the manifest: (vertex, fragment)."""
        return (self.shaders.vertex, self.shaders.fragment)

    def referenced_files(self) -> tuple[Path, ...]:
        """Every file the project is made of, as the manifest names them: the manifest, the
        shaders, the mesh file and the texture files (included GLSL files are found by the
        preprocessor, not here)."""
        files = [self.path, *self.source_files()]
        if self.mesh.file is not None:
            files.append(self.mesh.file)
        files.extend(t.file for t in self.textures.values() if t.file is not None)
        return tuple(dict.fromkeys(files))


# --------------------------------------------------------------------------- table reading

_REQUIRED = object()
_Check = Callable[[Any, str, Path], Any]


@dataclass(frozen=True)
class _Field:
    """One known key of a table: its checker ``(value, key, root) -> value`` and default."""

    name: str
    check: _Check
    default: Any = _REQUIRED
    what: str = ""  # for "missing" messages of required keys


def _names(fields: Sequence[_Field]) -> tuple[str, ...]:
    return tuple(f.name for f in fields)


def _read_fields(
    table: Mapping[str, Any], key: str, fields: Sequence[_Field], root: Path
) -> dict[str, Any]:
    """Check ``table``'s keys in file order against ``fields``; fill in defaults."""
    by_name = {f.name: f for f in fields}
    out: dict[str, Any] = {}
    for name, value in table.items():
        spec = by_name.get(name)
        if spec is None:
            raise unknown(name, key, _names(fields), top_level=_TOP_LEVEL)
        out[name] = spec.check(value, join_key(key, name), root)
    for spec in fields:
        if spec.name in out:
            continue
        if spec.default is _REQUIRED:
            raise BadValueError(
                join_key(key, spec.name), f"missing required key; expected {spec.what}"
            )
        out[spec.name] = spec.default
    return out


def _num(**kw: Any) -> _Check:
    return lambda v, k, root: expect_number(v, k, **kw)


def _vec(sizes: int | tuple[int, ...], labels: str = "", **kw: Any) -> _Check:
    return lambda v, k, root: expect_vec(v, k, sizes, labels=labels, **kw)


def _choice(*choices: Any) -> _Check:
    return lambda v, k, root: expect_choice(v, k, choices)


def _path(kind: str) -> _Check:
    return lambda v, k, root: expect_path(v, k, root, kind)


def _bool(v: Any, k: str, root: Path) -> bool:
    return expect_bool(v, k)


def _identifier(v: Any, k: str, root: Path) -> str:
    return expect_identifier(v, k)


def _defines(v: Any, k: str, root: Path) -> dict[str, str]:
    return expect_defines(v, k)


def _scale(v: Any, k: str, root: Path) -> tuple[float, float, float]:
    if isinstance(v, list):
        values = expect_vec(v, k, 3, labels="[x, y, z]")
    else:
        values = (expect_number(v, k, note="or an array of 3 numbers"),) * 3
    for i, x in enumerate(values):
        if x == 0:
            where = f"{k}[{i}]" if isinstance(v, list) else k
            fail(where, "a non-zero number (negative mirrors)", x)
    return values  # type: ignore[return-value]


_VEC3 = _vec(3, "[x, y, z]")

_SHADER_FIELDS = (
    _Field("vertex", _path("file"), what='the vertex shader file, e.g. "shader.vert"'),
    _Field("fragment", _path("file"), what='the fragment shader file, e.g. "shader.frag"'),
)

_CAMERA_FIELDS = (
    _Field("position", _VEC3, what="the camera position [x, y, z]"),
    _Field("target", _VEC3, (0.0, 0.0, 0.0)),
    _Field("up", _VEC3, (0.0, 1.0, 0.0)),
    _Field("fov", _num(lo=1, hi=179, note="degrees"), 45.0),
    _Field("near", _num(lo=0, lo_open=True), 0.1),
    _Field("far", _num(lo=0, lo_open=True), 100.0),
)

_MODEL_FIELDS = (
    _Field("translate", _VEC3, (0.0, 0.0, 0.0)),
    _Field("rotate", _vec(3, "[x, y, z] (degrees)"), (0.0, 0.0, 0.0)),
    _Field("scale", _scale, (1.0, 1.0, 1.0)),
)

_RENDER_FIELDS = (
    _Field("cull", _choice("back", "front", "none"), "back"),
    _Field("depth_test", _bool, True),
    _Field("msaa", _choice(1, 2, 4, 8), 1),
    _Field("wireframe", _bool, False),
)


def parse_uniform_value(v: Any, k: str, root: Path = Path()) -> UniformValue:
    what = "a number, true/false, or an array of 2, 3, 4, 9 or 16 numbers"
    if isinstance(v, bool):
        return v
    if isinstance(v, int):
        if not -(2**31) <= v < 2**31:
            fail(k, "an integer that fits in a 32-bit GLSL int", v)
        return v
    if isinstance(v, float):
        return expect_number(v, k, note="the uniform's value")
    if isinstance(v, list):
        if not v or len(v) not in (2, 3, 4, 9, 16):
            n = len(v)
            fail(k, f"{what} (vec2/3/4, mat3/mat4)", v, f" ({n} item{'s' * (n != 1)})")
        return tuple(
            expect_number(x, f"{k}[{i}]", note="all components are numbers")
            for i, x in enumerate(v)
        )
    fail(k, what, v)


_UNIFORM_FIELDS = (
    _Field("value", parse_uniform_value, what="the uniform's value, e.g. value = 0.5"),
    _Field("min", _num(), None),
    _Field("max", _num(), None),
    _Field("step", _num(lo=0, lo_open=True), None),
    _Field("widget", _choice(*WIDGETS), "auto"),
)


def _texture_file(v: Any, k: str, root: Path) -> Path | None:
    """A texture file, or None for ``"mesh:diffuse"`` (the mesh's own diffuse texture)."""
    if isinstance(v, str) and v.startswith("mesh:"):
        if v != _MESH_TEXTURE:
            fail(k, f'an image file or "{_MESH_TEXTURE}"', v)
        return None
    return expect_path(v, k, root, "file")


_TEXTURE_FIELDS = (
    _Field("file", _texture_file, what=f'an image file or "{_MESH_TEXTURE}"'),
    _Field("wrap", _choice("repeat", "clamp"), "repeat"),
    _Field("filter", _choice("linear", "nearest"), "linear"),
    _Field("mipmaps", _bool, True),
    _Field("srgb", _bool, False),
)


def _view_name(v: Any, k: str, root: Path) -> str:
    if not isinstance(v, str) or not _LABEL.fullmatch(v):
        fail(k, "a view name (letters, digits, _ . -, not starting with a digit)", v)
    return v


def _view_expr(v: Any, k: str, root: Path) -> str:
    text = expect_str(v, k, "a GLSL expression")
    if ";" in text:
        fail(k, "a GLSL expression (no ';')", v)
    return text


def _view_range(v: Any, k: str, root: Path) -> tuple[float, float]:
    lo, hi = expect_vec(v, k, 2, labels="[min, max]")
    if not lo < hi:
        fail(k, "[min, max] with min < max", v)
    return (lo, hi)


_VIEW_FIELDS = (
    _Field("name", _view_name, what='the view\'s name, e.g. name = "diffuse"'),
    _Field("source", _identifier, None),
    _Field("expr", _view_expr, None),
    _Field("type", _choice(*VIEW_TYPES), None),
    _Field("mapping", _choice(*VIEW_MAPPINGS), "auto"),
    _Field("range", _view_range, None),
)


def _export_name(v: Any, k: str, root: Path) -> str:
    if not isinstance(v, str) or not _STEM.fullmatch(v) or v.endswith("."):
        fail(k, "a file stem (letters, digits, _ . -, no folders)", v)
    return v


def _rename(v: Any, k: str, root: Path) -> dict[str, str]:
    table = expect_table(v, k, 'a table of old_name = "new_name"')
    out: dict[str, str] = {}
    for old, new in table.items():
        rkey = join_key(k, old)
        expect_identifier(old, rkey, "a GLSL identifier to rename")
        out[old] = expect_identifier(new, rkey, "a new GLSL identifier")
    targets: dict[str, str] = {}
    for old, new in out.items():
        if new in targets:
            fail(join_key(k, old), f"a name not already used (by {targets[new]!r})", new)
        targets[new] = old
    return out


_EXPORT_FIELDS = (
    _Field("to", _path("out_dir"), what='the target folder, e.g. to = "../engine/shaders"'),
    _Field("layout", _choice("separate", "combined"), "separate"),
    _Field("name", _export_name, None),
    _Field("rename", _rename, {}),
    _Field("defines", _defines, {}),
)


# --------------------------------------------------------------------------- sections


def _parse_name(v: Any, k: str, root: Path) -> str:
    return expect_str(v, k, "a project name")


def _parse_reference(v: Any, k: str, root: Path) -> str:
    name = expect_str(v, k, 'the name of a float64 reference model, e.g. reference = "phong"')
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise BadValueError(k, f'expected a model name like "phong", found {show(name)}')
    return name


def _parse_shaders(v: Any, k: str, root: Path) -> Shaders:
    return Shaders(**_read_fields(expect_table(v, k), k, _SHADER_FIELDS, root))


def _mesh_rotate(v: Any, k: str, root: Path) -> tuple[float, float, float]:
    if isinstance(v, list):
        return expect_vec(v, k, 3, labels="[x, y, z] (degrees)")  # type: ignore[return-value]
    angle = expect_number(v, k, note="degrees about the up axis, or [x, y, z]")
    return (0.0, angle, 0.0)


#: The options of ``[mesh]`` with a ``file`` (the rest of a file table is ``file`` itself).
_MESH_FILE_FIELDS = (
    _Field("up", lambda v, k, root: expect_choice(v, k, MESH_UP_AXES), "auto"),
    _Field("rotate", _mesh_rotate, (0.0, 0.0, 0.0)),
    _Field("scale", _scale, (1.0, 1.0, 1.0)),
    _Field("transforms", lambda v, k, root: expect_choice(v, k, MESH_TRANSFORMS), "auto"),
)


def _parse_mesh_file(table: dict[str, Any], k: str, root: Path) -> MeshSpec:
    every_param = {p for params in PRIMITIVES.values() for p in params}
    options = {name: value for name, value in table.items() if name != "file"}
    for name in options:
        if name in every_param:
            hint = "a mesh file takes no parameters; its options: " + ", ".join(
                _names(_MESH_FILE_FIELDS)
            )
            raise unknown(name, k, ("file", *_names(_MESH_FILE_FIELDS)), hint, top_level=_TOP_LEVEL)
    fields = _read_fields(options, k, _MESH_FILE_FIELDS, root)
    file = expect_path(table["file"], join_key(k, "file"), root, "file")
    return MeshSpec(primitive=None, file=file, params={}, **fields)


def _parse_mesh(v: Any, k: str, root: Path) -> MeshSpec:
    table = expect_table(v, k)
    primitive = None
    if "primitive" in table:
        primitive = expect_choice(table["primitive"], join_key(k, "primitive"), tuple(PRIMITIVES))
    has_file = "file" in table
    if primitive is not None and has_file:
        raise BadValueError(k, "expected either 'primitive' or 'file', found both")
    if primitive is None and not has_file:
        every_param = sorted({p for params in PRIMITIVES.values() for p in params})
        for name in table:
            if name not in every_param:
                raise unknown(name, k, ("primitive", "file"), top_level=_TOP_LEVEL)
        choices = ", ".join(PRIMITIVES)
        raise BadValueError(k, f"expected 'primitive' (one of {choices}) or 'file', found neither")
    if has_file:
        return _parse_mesh_file(table, k, root)
    params = PRIMITIVES[primitive]
    values = _primitive_defaults(primitive)
    for name, value in table.items():
        if name == "primitive":
            continue
        spec = params.get(name)
        if spec is None:
            hint = f"parameters of {primitive!r}"
            if name in _names(_MESH_FILE_FIELDS):
                hint += f"; {name!r} is for a mesh file: a primitive takes [model] rotate/scale"
            raise unknown(name, k, ("primitive", *params), hint, top_level=_TOP_LEVEL)
        values[name] = expect_number(
            value,
            join_key(k, name),
            lo=spec.lo,
            hi=spec.hi,
            lo_open=spec.lo_open,
            integer=spec.kind is int,
        )
    return MeshSpec(primitive=primitive, file=None, params=values)


def _parse_camera(v: Any, k: str, root: Path) -> CameraSpec:
    cam = CameraSpec(**_read_fields(expect_table(v, k), k, _CAMERA_FIELDS, root))
    if not cam.far > cam.near:
        fail(join_key(k, "far"), f"a number > near ({format_number(cam.near)})", cam.far)
    view = tuple(t - p for t, p in zip(cam.target, cam.position, strict=True))
    if not any(view):
        fail(join_key(k, "position"), "a position different from target", list(cam.position))
    if not any(cam.up):
        fail(join_key(k, "up"), "a non-zero vector", list(cam.up))
    cross = (
        view[1] * cam.up[2] - view[2] * cam.up[1],
        view[2] * cam.up[0] - view[0] * cam.up[2],
        view[0] * cam.up[1] - view[1] * cam.up[0],
    )
    if math.hypot(*cross) <= 1e-6 * math.hypot(*view) * math.hypot(*cam.up):
        what = "a vector not parallel to the view direction (target - position)"
        fail(join_key(k, "up"), what, list(cam.up))
    return cam


def _parse_model(v: Any, k: str, root: Path) -> ModelTransform:
    return ModelTransform(**_read_fields(expect_table(v, k), k, _MODEL_FIELDS, root))


def _parse_render(v: Any, k: str, root: Path) -> RenderOptions:
    return RenderOptions(**_read_fields(expect_table(v, k), k, _RENDER_FIELDS, root))


def _uniform_name(name: str, k: str, what: str) -> None:
    """A uniform's name, or an OpenGL path into one (``material.shininess``,
    ``lights[1].color``) whose first part is a uniform's name."""
    first = name
    if "." in name or "[" in name:
        try:
            first = str(parse_path(name)[0])
        except ValueError:
            fail(k, f"{what} or a path like material.shininess", name)
    expect_identifier(first, k, what)
    if first in SYSTEM_UNIFORMS:
        raise BadValueError(
            k, f"{name!r} is a system uniform set by shaderbench; choose another name"
        )


def _check_uniform(u: UniformSpec, k: str) -> None:
    """The rules that relate a uniform's value, range and widget."""
    value = u.value
    components = value if isinstance(value, tuple) else (value,)
    if isinstance(value, bool):
        for key in ("min", "max", "step"):
            if getattr(u, key) is not None:
                raise BadValueError(
                    join_key(k, key), f"does not apply to a true/false value ({key} is set)"
                )
    if u.min is not None and u.max is not None and not u.min < u.max:
        fail(join_key(k, "max"), f"a number > min ({format_number(u.min)})", u.max)
    lo = -math.inf if u.min is None else u.min
    hi = math.inf if u.max is None else u.max
    if not isinstance(value, bool) and not all(lo <= c <= hi for c in components):
        found = list(value) if isinstance(value, tuple) else value
        what = "every component" if isinstance(value, tuple) else "a value"
        bounds = range_text(u.min, u.max, False, False)
        fail(join_key(k, "value"), f"{what}{bounds} (min/max)", found)
    need = {
        "checkbox": ((bool,), None, "true or false"),
        "color": ((tuple,), (3, 4), "an array of 3 or 4 numbers"),
        "direction": ((tuple,), (3,), "an array of 3 numbers"),
        "slider": ((int, float, tuple), (2, 3, 4), "a number or an array of 2, 3 or 4 numbers"),
        "log": ((int, float, tuple), (2, 3, 4), "a number or an array of 2, 3 or 4 numbers"),
        "drag": ((int, float, tuple), (2, 3, 4), "a number or an array of 2, 3 or 4 numbers"),
    }.get(u.widget)
    if need is not None:
        types, sizes, what = need
        bad_type = not isinstance(value, types) or (bool not in types and isinstance(value, bool))
        bad_size = isinstance(value, tuple) and sizes is not None and len(value) not in sizes
        if bad_type or bad_size:
            found = list(value) if isinstance(value, tuple) else value
            fail(join_key(k, "value"), f'{what} for widget "{u.widget}"', found)
    if u.widget == "direction" and not any(components):
        fail(join_key(k, "value"), 'a non-zero vector for widget "direction"', list(components))
    if u.widget in ("slider", "log"):
        for key in ("min", "max"):
            if getattr(u, key) is None:
                raise BadValueError(
                    join_key(k, key), f'missing; widget "{u.widget}" needs min and max'
                )
    if u.widget == "log" and u.min is not None and u.min <= 0:
        fail(join_key(k, "min"), 'a number > 0 for widget "log"', u.min)


def _is_plain(entry: Any) -> bool:
    """A value the manifest checks by itself: a number, a bool, a vector or matrix of
    numbers, or a spec table of one. Tables of members (structs), arrays of tables and
    arrays of other lengths are checked against the shaders' interface at compile time."""
    if isinstance(entry, dict):
        return "value" in entry or all(key in SPEC_KEYS for key in entry)
    if isinstance(entry, list):
        nested = any(isinstance(x, (list, dict)) for x in entry)
        return len(entry) in (2, 3, 4, 9, 16) and not nested
    return True


def _check_tree(entry: Any, k: str) -> None:
    """Only numbers, bools, arrays and tables inside a struct or array value (a spec
    table's widget aside: the whole spec is checked with the shaders)."""
    if isinstance(entry, dict) and "value" in entry and all(k in SPEC_KEYS for k in entry):
        _check_tree(entry["value"], join_key(k, "value"))
    elif isinstance(entry, dict):
        for name, item in entry.items():
            _check_tree(item, join_key(k, name))
    elif isinstance(entry, list):
        for i, item in enumerate(entry):
            _check_tree(item, f"{k}[{i}]")
    elif isinstance(entry, bool) or isinstance(entry, (int, float)):
        if isinstance(entry, float) and not math.isfinite(entry):
            fail(k, "a finite number", entry)
    else:
        fail(k, "a number, true/false, an array or a table of members", entry)


def _parse_uniforms(v: Any, k: str, root: Path) -> dict[str, UniformSpec]:
    table = expect_table(v, k)
    out: dict[str, UniformSpec] = {}
    for name, entry in table.items():
        ukey = join_key(k, name)
        _uniform_name(name, ukey, "a uniform name that is a GLSL identifier")
        if not _is_plain(entry):
            _check_tree(entry, ukey)
            continue
        if isinstance(entry, dict):
            spec = UniformSpec(name, **_read_fields(entry, ukey, _UNIFORM_FIELDS, root))
        else:
            spec = UniformSpec(name, parse_uniform_value(entry, ukey))
        _check_uniform(spec, ukey)
        out[name] = spec
    return out


def _parse_textures(v: Any, k: str, root: Path) -> dict[str, TextureSpec]:
    table = expect_table(v, k)
    out: dict[str, TextureSpec] = {}
    for name, entry in table.items():
        tkey = join_key(k, name)
        _uniform_name(name, tkey, "a sampler uniform name that is a GLSL identifier")
        name = format_path(parse_path(name))
        if isinstance(entry, dict):
            fields = _read_fields(entry, tkey, _TEXTURE_FIELDS, root)
        else:
            fields = {f.name: f.default for f in _TEXTURE_FIELDS[1:]}
            fields["file"] = _texture_file(entry, tkey, root)
        out[name] = TextureSpec(name=name, from_mesh=fields["file"] is None, **fields)
    return out


def _parse_views(v: Any, k: str, root: Path) -> tuple[ViewSpec, ...]:
    if not isinstance(v, list):
        fail(k, 'an array of view names or [[views]] tables, e.g. views = ["N", "L"]', v)
    views: list[ViewSpec] = []
    seen: dict[str, int] = {}
    for i, entry in enumerate(v):
        vkey = f"{k}[{i}]"
        if isinstance(entry, str):
            name = expect_identifier(entry, vkey, "a view name that is a fragment-shader local")
            view = ViewSpec(name=name, source=name)
        elif isinstance(entry, dict):
            f = _read_fields(entry, vkey, _VIEW_FIELDS, root)
            if f["source"] is not None and f["expr"] is not None:
                raise BadValueError(
                    join_key(vkey, "expr"), "expected either 'source' or 'expr', found both"
                )
            if f["type"] is not None and f["expr"] is None:
                raise BadValueError(join_key(vkey, "type"), "only applies to a view with 'expr'")
            if f["range"] is not None and f["mapping"] != "heat":
                mapping = show(f["mapping"])
                detail = f'only applies with mapping = "heat", found mapping = {mapping}'
                raise BadValueError(join_key(vkey, "range"), detail)
            if f["source"] is None and f["expr"] is None:
                what = "a GLSL identifier as name when neither 'source' nor 'expr' is given"
                f["source"] = expect_identifier(f["name"], join_key(vkey, "name"), what)
            view = ViewSpec(**f)
        else:
            fail(vkey, "a view name or a [[views]] table", entry)
        if view.name in seen:
            where = join_key(vkey, "name") if isinstance(entry, dict) else vkey
            fail(where, f"a unique view name (views[{seen[view.name]}] has it too)", view.name)
        seen[view.name] = i
        views.append(view)
    return tuple(views)


def _parse_export(v: Any, k: str, root: Path) -> ExportSpec:
    return ExportSpec(**_read_fields(expect_table(v, k), k, _EXPORT_FIELDS, root))


def _parse_include_paths(v: Any, k: str, root: Path) -> tuple[Path, ...]:
    if not isinstance(v, list):
        fail(k, 'an array of folders, e.g. include_paths = ["../common"]', v)
    return tuple(expect_path(p, f"{k}[{i}]", root, "dir") for i, p in enumerate(v))


def _parse_size(v: Any, k: str, root: Path) -> tuple[int, int]:
    return expect_vec(v, k, 2, labels="[width, height]", lo=1, hi=8192, integer=True)  # type: ignore[return-value]


def _parse_clear_color(v: Any, k: str, root: Path) -> tuple[float, float, float, float]:
    rgba = expect_vec(v, k, (3, 4), labels="[r, g, b] or [r, g, b, a]")
    return (*rgba, 1.0) if len(rgba) == 3 else rgba  # type: ignore[return-value]


def _raw_table(v: Any, k: str, root: Path) -> dict[str, Any]:
    return dict(expect_table(v, k))


#: Top-level key -> parser ``(value, key, root) -> Manifest field value``. Each key is also
#: the name of the :class:`Manifest` field it fills. bench/stress stay raw tables here.
_TOP_LEVEL: dict[str, _Check] = {
    "name": _parse_name,
    "reference": _parse_reference,
    "shaders": _parse_shaders,
    "mesh": _parse_mesh,
    "camera": _parse_camera,
    "model": _parse_model,
    "uniforms": _parse_uniforms,
    "bindings": lambda v, k, root: parse_bindings(v, k),
    "textures": _parse_textures,
    "include_paths": _parse_include_paths,
    "defines": _defines,
    "size": _parse_size,
    "clear_color": _parse_clear_color,
    "render": _parse_render,
    "views": _parse_views,
    "export": _parse_export,
    "bench": _raw_table,
    "stress": _raw_table,
}

#: Known keys at each level of the manifest ("" = top level; ``<name>`` = a user's name).
#: bench and stress are raw tables, checked by their own features.
MANIFEST_KEYS: dict[str, tuple[str, ...]] = {
    "": tuple(_TOP_LEVEL),
    "shaders": _names(_SHADER_FIELDS),
    "mesh": (
        "primitive",
        "file",
        *_names(_MESH_FILE_FIELDS),
        *dict.fromkeys(p for ps in PRIMITIVES.values() for p in ps),
    ),
    "camera": _names(_CAMERA_FIELDS),
    "model": _names(_MODEL_FIELDS),
    "uniforms.<name>": _names(_UNIFORM_FIELDS),
    "textures.<name>": _names(_TEXTURE_FIELDS),
    "render": _names(_RENDER_FIELDS),
    "views[]": _names(_VIEW_FIELDS),
    "export": _names(_EXPORT_FIELDS),
}


def _safe_stem(name: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9_.\-]+", "_", name).strip(".") or "shader"
    return stem if _STEM.fullmatch(stem) else f"_{stem}"


def _manifest_from_data(data: dict[str, Any], path: Path) -> Manifest:
    root = path.parent
    if not data:
        raise BadValueError(
            "",
            'the manifest is empty; the minimum is a [shaders] table with vertex = "<file>.vert" '
            'and fragment = "<file>.frag"',
        )
    parsed: dict[str, Any] = {}
    for key, value in data.items():
        parse = _TOP_LEVEL.get(key)
        if parse is None:
            raise unknown(key, "", tuple(_TOP_LEVEL), top_level=_TOP_LEVEL)
        parsed[key] = parse(value, key, root)
    if "shaders" not in parsed:
        raise BadValueError(
            "shaders",
            'expected a [shaders] table with vertex = "<file>.vert" and fragment = '
            '"<file>.frag", found nothing',
        )
    parsed.setdefault("name", root.name)
    if "uniforms" in data:
        parsed["uniform_table"] = dict(data["uniforms"])
    manifest = Manifest(path=path, root=root, **parsed)

    # Rules that relate sections.
    for name, tex in manifest.textures.items():
        tkey = join_key("textures", name)
        if tex.from_mesh and manifest.mesh.file is None:
            if isinstance(data["textures"][name], dict):
                tkey = join_key(tkey, "file")
            detail = (
                f'expected a mesh file ([mesh] file = ...) for "{_MESH_TEXTURE}", '
                f"found the primitive {show(manifest.mesh.primitive)}"
            )
            raise BadValueError(tkey, detail)
        if name in manifest.uniforms:
            raise BadValueError(tkey, f"{name!r} is already a uniform in [uniforms]")
    if manifest.export is not None and manifest.export.name is None:
        manifest = replace(
            manifest, export=replace(manifest.export, name=_safe_stem(manifest.name))
        )
    return manifest


# --------------------------------------------------------------------------- loading


def _locate(project: Path | str) -> tuple[Path, str]:
    """(absolute manifest path, the path as the user would write it)."""
    given = Path(project)
    if given.is_dir():
        candidate = given / MANIFEST_NAME
        if not candidate.is_file():
            raise ProjectError(
                f"{given}: not a shaderbench project: {candidate} does not exist",
                file=str(candidate.absolute()),
            )
        return candidate.resolve(), str(candidate)
    if given.is_file():
        return given.resolve(), str(given)
    if given.suffix == ".toml":
        raise ProjectError(f"{given}: no such manifest file", file=str(given.absolute()))
    raise ProjectError(
        f"{given}: no such project folder (expected a folder with a {MANIFEST_NAME})",
        file=str(given.absolute()),
    )


def find_manifest(project: Path | str) -> Path:
    """The absolute path of a project's manifest; ``project`` is its folder or the file.

    Raises ProjectError when neither exists.
    """
    return _locate(project)[0]


_BOM = b"\xef\xbb\xbf"


#: A manifest larger than this is refused unread (real ones are a few KiB).
MAX_MANIFEST_BYTES = 1 << 20
#: Arrays and inline tables nested deeper than this are refused (Python's parser recurses).
MAX_TOML_NESTING = 100


def _read_text(path: Path, display: str) -> tuple[str, bytes]:
    """The manifest's text and its byte-order mark (b"" when it has none).

    Only a regular file of at most :data:`MAX_MANIFEST_BYTES` is read (a FIFO or device
    is refused without waiting)."""
    try:
        raw = read_bounded(path, MAX_MANIFEST_BYTES, what="manifest")
    except OSError as exc:
        raise ProjectError(f"{display}: cannot read: {exc.strerror}", file=str(path)) from None
    try:
        return raw.decode("utf-8-sig"), _BOM if raw.startswith(_BOM) else b""
    except UnicodeDecodeError as exc:
        raise ProjectError(
            f"{display}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start})",
            file=str(path),
        ) from None


def _nesting_error(text: str, display: str, path: Path) -> ProjectError:
    """The error for arrays or inline tables nested past :data:`MAX_TOML_NESTING`, at the
    line and column where they pass it (strings and comments skipped)."""
    depth, line, col, quote = 0, 1, 0, ""
    i = 0
    while i < len(text):
        c = text[i]
        col += 1
        if c == "\n":
            line, col = line + 1, 0
        elif quote:
            if c == "\\" and quote == '"':
                i += 1
            elif c == quote:
                quote = ""
        elif c in "\"'":
            quote = c
        elif c == "#":
            nl = text.find("\n", i)
            i = len(text) if nl < 0 else nl
            continue
        elif c in "[{":
            depth += 1
            if depth > MAX_TOML_NESTING:
                break
        elif c in "]}":
            depth -= 1
        i += 1
    return ProjectError(
        f"{display}:{line}:{col}: arrays or tables nested more than {MAX_TOML_NESTING} deep",
        file=str(path),
    )


_KEY_PART = r"""(?:[A-Za-z0-9_-]+|"[^"\n]*"|'[^'\n]*')"""
#: A dotted key (or table header) of more than MAX_TOML_NESTING parts: Python's TOML
#: parser takes time quadratic in their number.
_DEEP_KEY = re.compile(
    rf"^[ \t]*\[{{0,2}}[ \t]*(?:{_KEY_PART}[ \t]*\.[ \t]*){{{MAX_TOML_NESTING},}}", re.M
)


def _parse_text(text: str, path: Path, display: str) -> Manifest:
    deep = _DEEP_KEY.search(text)
    if deep is not None:
        line = text.count("\n", 0, deep.start()) + 1
        raise ProjectError(
            f"{display}:{line}:1: a dotted key of more than {MAX_TOML_NESTING} parts",
            file=str(path),
        )
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise _nesting_error(text, display, path) from None
    except tomllib.TOMLDecodeError as exc:
        # "Message (at line 3, column 7)" or "Message (at end of document)" -> path:3:7: ...
        message = str(exc)
        where = re.search(r"\s*\(at (?:line (\d+), column (\d+)|end of document)\)\s*$", message)
        if where is None:
            raise ProjectError(f"{display}: not valid TOML: {message}", file=str(path)) from None
        if where[1]:
            line, column = int(where[1]), int(where[2])
        else:
            lines = text.split("\n")
            line, column = len(lines), len(lines[-1]) + 1
        message = f"{message[: where.start()]}{' at end of file' if not where[1] else ''}"
        raise ProjectError(
            f"{display}:{line}:{column}: not valid TOML: {message}", file=str(path)
        ) from None
    try:
        return _manifest_from_data(data, path)
    except BadValueError as exc:
        raise exc.to_error(display, path) from None
    except RecursionError:
        raise _nesting_error(text, display, path) from None


def load_manifest(project: Path | str) -> Manifest:
    """Load and validate a project's ``shaderbench.toml``.

    ``project`` is the project folder or the manifest file itself. Raises ProjectError on
    the first problem, with one line naming the file, the key and what was expected/found.
    """
    path, display = _locate(project)
    return _parse_text(_read_text(path, display)[0], path, display)


# --------------------------------------------------------------------------- saving


def shortest_float32(x: float) -> float:
    """The shortest decimal that is the same float32 as ``x`` (uniforms are float32 on the
    GPU), so a slider's 0.10000000149011612 is saved as 0.1."""
    try:
        target = struct.pack("<f", x)
    except OverflowError:
        return x
    for digits in range(1, 10):
        short = float(f"{x:.{digits}g}")
        if struct.pack("<f", short) == target:
            return short
    return x


def _saved_value(new: object, old: UniformValue, key: str) -> UniformValue:
    """``new`` in the shape of ``old`` (numpy scalars/arrays accepted), as TOML will hold it."""
    if hasattr(new, "tolist"):  # numpy scalar or array, without importing numpy
        new = new.tolist()
    if isinstance(new, tuple):
        new = list(new)
    if isinstance(old, bool):
        return expect_bool(new, key)
    if isinstance(old, tuple):
        vec = expect_vec(new, key, len(old), labels="(the shape of the current value)")
        return tuple(shortest_float32(x) for x in vec)
    number = expect_number(new, key, note="the current value is a number")
    return int(number) if isinstance(old, int) and number.is_integer() else shortest_float32(number)


def _set_toml_value(container: Any, key: str, value: UniformValue) -> None:
    """Replace ``container[key]`` keeping its comments; arrays are changed element-wise."""
    current = container[key]
    if isinstance(value, tuple) and isinstance(current, list) and len(current) == len(value):
        for i, x in enumerate(value):
            if _same(current[i], x):
                continue
            current[i] = x
    elif not _same(current, value):
        container[key] = value


def _same(old: object, new: object) -> bool:
    """Same TOML value (so ``32`` stays ``32`` when 32.0 is saved into a float uniform)."""
    return isinstance(old, bool) == isinstance(new, bool) and old == new


def _saved_leaf(new: object, entry: UniformEntry) -> Any:
    """``new`` checked against a struct member's or array element's type, floats written
    as their shortest float32 text."""
    value = leaf_value(new, entry.glsl_type, entry.key)
    if isinstance(value, tuple):
        return tuple(shortest_float32(x) if type(x) is float else x for x in value)
    return shortest_float32(value) if type(value) is float else value


def save_uniform_values(
    manifest_path: Path | str,
    values: Mapping[str, object],
    entries: Mapping[str, UniformEntry] | None = None,
) -> Manifest:
    """Write new uniform ``values`` into the manifest and return the re-loaded Manifest.

    ``manifest_path`` is the manifest or its project folder; ``values`` maps uniform names
    (already in ``[uniforms]``) to values of the same shape (numbers, bools, sequences or
    numpy arrays). Only those values change -- in the ``u_x = ...`` shorthand or in
    ``[uniforms.u_x] value = ...`` -- comments and formatting stay as they are. The new text
    is validated before the file is replaced atomically; on any error the file is untouched.

    A struct member or array element (``material.shininess``, ``lights[1].color``) is
    saved where ``entries`` (the flattened values,
    :func:`~shaderbench.project.uniform_values.flatten_uniforms`) says it lies.
    """
    import tomlkit  # only this feature needs it; keeps `shaderbench check` fast

    path, display = _locate(manifest_path)
    path = Path(os.path.realpath(path))  # write through a symlink, do not replace it
    text, bom = _read_text(path, display)
    current = _parse_text(text, path, display)
    doc = tomlkit.parse(text)
    try:
        for name, new in values.items():
            key = join_key("uniforms", name)
            spec = current.uniforms.get(name)
            entry = (entries or {}).get(name)
            if spec is None and entry is not None:
                set_in_document(doc["uniforms"], entry, _saved_leaf(new, entry))
                continue
            if spec is None:
                raise unknown(
                    name,
                    "uniforms",
                    tuple(current.uniforms),
                    "no such uniform",
                    top_level=_TOP_LEVEL,
                )
            value = _saved_value(new, spec.value, key)
            table = doc["uniforms"]
            if isinstance(table[name], dict):
                _set_toml_value(table[name], "value", value)
            else:
                _set_toml_value(table, name, value)
    except BadValueError as exc:
        raise exc.to_error(display, path) from None
    new_text = tomlkit.dumps(doc)
    if new_text == text:
        return current  # nothing changed: leave the file (and its mtime) alone
    manifest = _parse_text(new_text, path, display)  # e.g. a value outside [min, max]
    try:
        write_atomic(path, bom + new_text.encode("utf-8"))
    except OSError as exc:
        raise ProjectError(f"{display}: cannot write: {exc}", file=str(path)) from None
    return manifest
