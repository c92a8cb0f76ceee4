"""Mesh files -> :class:`~shaderbench.geometry.mesh.Mesh`.

Dispatch is a plain dict of loaders keyed by file suffix (:data:`LOADERS`):

- OBJ (+ MTL), glTF / GLB, PLY, STL, OFF through trimesh, imported on first use;
- FBX, COLLADA (.dae), 3DS and a few more through the ``assimp-py`` binding (assimp with
  its library bundled in the wheel), also imported on first use. Without it, reading such
  a file raises ``MeshError`` saying ``pip install assimp-py``.

Every loader flattens the file's scene into one mesh: each node's mesh is transformed by
the node's world matrix (normals by its inverse-transpose, winding flipped under a
mirroring transform). Normals stored in the file are kept as they are (trimesh is called
with ``process=False`` and *without* ``maintain_order``, which in trimesh 5.2 silently
drops an OBJ's normals and UVs); smooth area-weighted normals are computed only where a
file has none, and STL is always flat-shaded (one vertex per triangle corner). UVs are
kept in the OpenGL convention (v up); tangents are computed from them.

The diffuse texture: for OBJ (``map_Kd`` of the MTL), PLY (``comment TextureFile``) and
the assimp formats, the material's file is resolved and stored as
``Mesh.diffuse_texture``: the path as written relative to the model, else a file of that
name (case-insensitive) next to the model, else anywhere under ``project_root``, else the
path itself if it exists; so an FBX that names ``C:\\Users\\x\\Baker_house.png`` finds
``Baker_house.png`` beside it. A glTF/GLB image comes decoded by trimesh and is stored in
memory as ``Mesh.diffuse_image``; nothing is written into the project.

Finally the mesh passes :func:`~shaderbench.geometry.checks.check_mesh`. All failures are
``MeshError`` messages naming the file; no traceback reaches the user.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path, PureWindowsPath
from typing import Any

import numpy as np

from shaderbench.errors import MeshError, ShaderbenchError
from shaderbench.geometry.checks import (
    check_mesh,
    compute_tangents,
    flat_shaded,
    smooth_normals,
)
from shaderbench.geometry.mesh import Mesh

__all__ = ["ASSIMP_PACKAGE", "LOADERS", "SUPPORTED_SUFFIXES", "load_mesh", "resolve_texture"]

#: The PyPI package that provides the FBX/COLLADA/3DS loader.
ASSIMP_PACKAGE = "assimp-py"


# --------------------------------------------------------------------------- parts


@dataclass
class _Part:
    """One node's mesh in world space, before merging."""

    positions: np.ndarray  # (n, 3) float64
    indices: np.ndarray  # (m, 3) int64
    normals: np.ndarray | None = None  # (n, 3) float64, unit
    uvs: np.ndarray | None = None  # (n, 2) float64
    texture: str | None = None  # as named by the file's material
    image: Any = None  # PIL image from the file (glTF)


@dataclass
class _Loaded:
    parts: list[_Part]
    warnings: list[str] = field(default_factory=list)
    flat: bool = False  # STL: flat normals per face


def _transform_part(part: _Part, matrix: np.ndarray) -> _Part:
    """Apply a (4, 4) world matrix: positions, normals by the inverse-transpose."""
    m = np.asarray(matrix, dtype=np.float64)
    if np.allclose(m, np.eye(4)):
        return part
    lin = m[:3, :3]
    part.positions = part.positions @ lin.T + m[:3, 3]
    det = float(np.linalg.det(lin))
    if part.normals is not None and det != 0.0:
        nm = np.linalg.inv(lin).T
        n = part.normals @ nm.T
        length = np.linalg.norm(n, axis=1, keepdims=True)
        part.normals = np.where(length > 0, n / np.where(length > 0, length, 1.0), n)
    if det < 0.0:  # mirrored: keep counter-clockwise = outside
        part.indices = part.indices[:, ::-1].copy()
    return part


def _merge(label: str, loaded: _Loaded, path: Path, project_root: Path | None) -> Mesh:
    parts = [p for p in loaded.parts if len(p.indices)]
    warnings = list(loaded.warnings)
    if not parts:
        raise MeshError(f"mesh {label} has no triangles")
    # normals: keep the file's; compute smooth ones per part that has none
    missing = [p for p in parts if p.normals is None and not loaded.flat]
    for p in missing:
        p.normals = smooth_normals(p.positions, p.indices).astype(np.float64)
    if missing:
        some = "" if len(missing) == len(parts) else f" ({len(missing)} of {len(parts)} parts)"
        warnings.append(f"{label}: has no normals{some}; computed smooth (area-weighted) normals")
    have_uv = [p.uvs is not None for p in parts]
    if any(have_uv) and not all(have_uv):
        warnings.append(
            f"{label}: {have_uv.count(False)} of {len(parts)} parts have no UVs; they get (0, 0)"
        )
    offsets = np.cumsum([0] + [len(p.positions) for p in parts])
    positions = np.concatenate([p.positions for p in parts])
    indices = np.concatenate([p.indices + o for p, o in zip(parts, offsets[:-1], strict=True)])
    normals = None if loaded.flat else np.concatenate([p.normals for p in parts])
    uvs = None
    if any(have_uv):
        uvs = np.concatenate(
            [p.uvs if p.uvs is not None else np.zeros((len(p.positions), 2)) for p in parts]
        )
    mesh = Mesh(
        positions=positions.astype(np.float32),
        indices=indices.astype(np.uint32),
        normals=None if normals is None else normals.astype(np.float32),
        uvs=None if uvs is None else uvs.astype(np.float32),
        name=path.stem,
        source=path,
        warnings=warnings,
    )
    _attach_texture(mesh, parts, path, project_root)
    if loaded.flat:
        mesh = flat_shaded(mesh)
    return mesh


def _attach_texture(mesh: Mesh, parts: list[_Part], path: Path, root: Path | None) -> None:
    label = str(path)
    names = list(dict.fromkeys(p.texture for p in parts if p.texture))
    images = [p.image for p in parts if p.image is not None]
    if names:
        if len(names) > 1:
            mesh.warnings.append(
                f"{label}: the materials use {len(names)} diffuse textures; "
                f"using the first ({names[0]})"
            )
        found = resolve_texture(names[0], path.parent, root)
        if found is None:
            where = "next to the model" + (" or under the project" if root else "")
            mesh.warnings.append(
                f"{label}: diffuse texture '{names[0]}' not found (looked {where})"
            )
        mesh.diffuse_texture = found
    elif images:
        if len({id(i) for i in images}) > 1:
            mesh.warnings.append(
                f"{label}: the materials use {len(images)} embedded images; using the first"
            )
        mesh.diffuse_image = images[0]


# --------------------------------------------------------------------------- textures


def _clean_texture_name(name: str) -> str:
    return name.strip().strip('"').strip("'").strip()


def resolve_texture(name: str, model_dir: Path, project_root: Path | None = None) -> Path | None:
    """Find the file a material names, however it was written.

    Tried in order: ``name`` relative to ``model_dir`` (``\\`` read as ``/``); a file with
    the same base name next to the model (case-insensitive); one anywhere under
    ``project_root`` (case-insensitive, hidden folders skipped, the shallowest first);
    ``name`` itself when it is an existing absolute path. Returns None when nothing fits.
    """
    name = _clean_texture_name(name)
    if not name or name.startswith("*"):  # "*0": an assimp embedded-texture reference
        return None
    posix = name.replace("\\", "/")
    win = PureWindowsPath(name)
    base = win.name or Path(posix).name
    if not win.drive and not posix.startswith("/"):
        candidate = Path(os.path.normpath(model_dir / posix))
        if candidate.is_file():
            return candidate
    want = base.lower()
    try:
        for entry in sorted(model_dir.iterdir()):
            if entry.name.lower() == want and entry.is_file():
                return entry
    except OSError:
        pass
    if project_root is not None and project_root.is_dir():
        best: Path | None = None
        best_depth = 1 << 30
        for dirpath, dirnames, filenames in os.walk(project_root):
            dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
            depth = dirpath.count(os.sep)
            if depth >= best_depth:
                continue
            for f in sorted(filenames):
                if f.lower() == want:
                    best, best_depth = Path(dirpath) / f, depth
                    break
        if best is not None:
            return best
    absolute = Path(posix)
    if absolute.is_absolute() and absolute.is_file():
        return absolute
    return None


# --------------------------------------------------------------------------- trimesh


def _import_trimesh() -> Any:
    try:
        import trimesh
    except ImportError as exc:  # pragma: no cover - trimesh is a dependency
        raise MeshError(f"reading meshes needs trimesh: pip install trimesh ({exc})") from exc
    return trimesh


def _had_normals(geom: Any) -> bool:
    """Whether trimesh has vertex normals from the file (not computed on access)."""
    cache = getattr(geom, "_cache", None)
    try:
        return cache is not None and "vertex_normals" in cache
    except TypeError:  # pragma: no cover - other trimesh cache implementations
        return False


def _trimesh_scene(path: Path) -> Any:
    trimesh = _import_trimesh()
    suffix = path.suffix.lower().lstrip(".")
    load_scene = getattr(trimesh, "load_scene", None)
    if load_scene is not None:
        return load_scene(str(path), file_type=suffix, process=False)
    return trimesh.load(str(path), file_type=suffix, force="scene", process=False)


def _trimesh_parts(path: Path, *, flat: bool = False) -> _Loaded:
    trimesh = _import_trimesh()
    scene = _trimesh_scene(path)
    loaded = _Loaded(parts=[], flat=flat)
    skipped = 0
    for node in scene.graph.nodes_geometry:
        matrix, geom_name = scene.graph[node]
        geom = scene.geometry.get(geom_name)
        if not isinstance(geom, trimesh.Trimesh):
            skipped += 1
            continue
        if len(geom.faces) == 0:
            continue
        normals = None
        if not flat and _had_normals(geom):
            normals = np.asarray(geom.vertex_normals, dtype=np.float64)
        uvs = None
        image = None
        visual = geom.visual
        if getattr(visual, "kind", None) == "texture":
            uv = getattr(visual, "uv", None)
            if uv is not None and len(uv) == len(geom.vertices):
                uvs = np.asarray(uv, dtype=np.float64)[:, :2]
            # glTF's base colour image; trimesh's SimpleMaterial.image is either the
            # OBJ/PLY texture (resolved from the file instead) or a placeholder
            material = getattr(visual, "material", None)
            image = getattr(material, "baseColorTexture", None)
        part = _Part(
            positions=np.asarray(geom.vertices, dtype=np.float64),
            indices=np.asarray(geom.faces, dtype=np.int64),
            normals=normals,
            uvs=uvs,
            image=image,
        )
        loaded.parts.append(_transform_part(part, matrix))
    if skipped:
        loaded.warnings.append(f"{path}: ignored {skipped} point cloud / line part(s)")
    return loaded


_MTL_OPTION_ARGS = {
    "-blendu": 1, "-blendv": 1, "-bm": 1, "-boost": 1, "-cc": 1, "-clamp": 1,
    "-imfchan": 1, "-mm": 2, "-o": 3, "-s": 3, "-t": 3, "-texres": 1, "-type": 1,
}  # fmt: skip


def _map_kd_file(value: str) -> str:
    """The file name of an MTL ``map_Kd`` statement, options removed."""
    tokens = value.split()
    i = 0
    while i < len(tokens) and tokens[i].startswith("-") and tokens[i].lower() in _MTL_OPTION_ARGS:
        n = _MTL_OPTION_ARGS[tokens[i].lower()]
        i += 1
        # -o/-s/-t take 1 to 3 numbers
        taken = 0
        while taken < n and i < len(tokens) and re.fullmatch(r"[-+.\deE]+|on|off", tokens[i]):
            i += 1
            taken += 1
    return " ".join(tokens[i:])


def _obj_texture(path: Path) -> tuple[str | None, list[str]]:
    """The ``map_Kd`` of the first used material that has one (else of any material),
    and warnings about material libraries that cannot be read."""
    warnings: list[str] = []
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None, warnings
    libs = re.findall(r"^[ \t]*mtllib[ \t]+(.+?)[ \t]*$", text, flags=re.M)
    used = re.findall(r"^[ \t]*usemtl[ \t]+(.+?)[ \t]*$", text, flags=re.M)
    maps: dict[str, str] = {}
    for lib in libs:
        mtl = resolve_texture(lib, path.parent)
        mtl_text = None
        if mtl is not None:
            try:
                mtl_text = mtl.read_text(encoding="utf-8", errors="replace")
            except OSError:
                mtl_text = None
        if mtl_text is None:
            warnings.append(f"{path}: material library '{lib}' not found next to the model")
            continue
        current = None
        for line in mtl_text.splitlines():
            parts = line.strip().split(None, 1)
            if not parts:
                continue
            key = parts[0].lower()
            if key == "newmtl":
                current = parts[1].strip() if len(parts) > 1 else ""
            elif key == "map_kd" and current is not None and len(parts) > 1:
                name = _map_kd_file(parts[1])
                if name:
                    maps.setdefault(current, name)
    for material in used:
        if material in maps:
            return maps[material], warnings
    return next(iter(maps.values()), None), warnings


def _load_obj(path: Path) -> _Loaded:
    loaded = _trimesh_parts(path)
    texture, warnings = _obj_texture(path)
    loaded.warnings.extend(warnings)
    for p in loaded.parts:
        p.image = None  # OBJ: the texture is a file; keep its path, not trimesh's copy
        p.texture = texture
    return loaded


def _ply_texture(path: Path) -> str | None:
    """The ``comment TextureFile NAME`` of a PLY header, if any."""
    try:
        with path.open("rb") as f:
            head = f.read(1 << 16)
    except OSError:
        return None
    head = head.split(b"end_header", 1)[0].decode("latin-1")
    match = re.search(r"^comment\s+TextureFile\s+(.+?)\s*$", head, flags=re.M | re.I)
    return match.group(1) if match else None


def _load_ply(path: Path) -> _Loaded:
    loaded = _trimesh_parts(path)
    texture = _ply_texture(path)
    for p in loaded.parts:
        p.image = None
        p.texture = texture
    return loaded


def _load_trimesh(path: Path) -> _Loaded:
    return _trimesh_parts(path)


def _load_stl(path: Path) -> _Loaded:
    return _trimesh_parts(path, flat=True)


# --------------------------------------------------------------------------- assimp


def _import_assimp() -> Any:
    try:
        import assimp_py
    except ImportError as exc:
        raise MeshError(
            f"reading this format needs the assimp binding: pip install {ASSIMP_PACKAGE}"
        ) from exc
    return assimp_py


def _load_assimp(path: Path) -> _Loaded:
    ai = _import_assimp()
    flags = ai.Process_Triangulate | ai.Process_JoinIdenticalVertices
    flags |= ai.Process_ValidateDataStructure
    try:
        scene = ai.import_file(str(path), flags)
    except ValueError as exc:
        # assimp-py refuses meshes with point or line primitives
        raise MeshError(
            f"cannot read mesh {path}: it contains points or lines that {ASSIMP_PACKAGE} "
            f"cannot return ({exc})"
        ) from exc
    except RuntimeError as exc:
        message = str(exc).replace(f"'{path}'", "").replace(str(path), "").strip(" :")
        raise MeshError(f"cannot read mesh {path}: {message}") from exc
    loaded = _Loaded(parts=[])
    diffuse_types = [ai.TextureType_DIFFUSE, getattr(ai, "TextureType_BASE_COLOR", 12)]

    def material_texture(index: int) -> str | None:
        if not 0 <= index < len(scene.materials):
            return None
        textures = scene.materials[index].get("TEXTURES") or {}
        for t in diffuse_types:
            names = textures.get(t) or []
            if names:
                return str(names[0])
        return None

    embedded = False
    stack = [(scene.root_node, np.eye(4))]
    while stack:  # over the scene's nodes, not its vertices
        node, parent = stack.pop()
        world = parent @ np.asarray(node.transformation, dtype=np.float64)
        for mi in node.mesh_indices:
            m = scene.meshes[mi]
            if m.num_vertices == 0 or m.num_indices == 0:
                continue
            positions = np.frombuffer(m.vertices, dtype=np.float32).reshape(-1, 3)
            normals = None
            if m.normals is not None:
                normals = np.frombuffer(m.normals, dtype=np.float32).reshape(-1, 3)
            uvs = None
            if m.texcoords:
                comps = int(m.num_uv_components[0]) if m.num_uv_components else 2
                uv = np.frombuffer(m.texcoords[0], dtype=np.float32)
                uvs = uv.reshape(len(positions), -1)[:, :2] if comps >= 2 else None
            texture = material_texture(m.material_index)
            if texture and texture.startswith("*"):
                embedded, texture = True, None
            part = _Part(
                positions=positions.astype(np.float64),
                indices=np.frombuffer(m.indices, dtype=np.uint32).reshape(-1, 3).astype(np.int64),
                normals=None if normals is None else normals.astype(np.float64),
                uvs=None if uvs is None else uvs.astype(np.float64),
                texture=texture,
            )
            loaded.parts.append(_transform_part(part, world))
        stack.extend((child, world) for child in reversed(node.children))
    if embedded:
        loaded.warnings.append(
            f"{path}: the diffuse texture is embedded in the file, which {ASSIMP_PACKAGE} "
            "cannot extract; save it as an image next to the model"
        )
    return loaded


# --------------------------------------------------------------------------- dispatch

#: Loader for each supported suffix (lower case). Each returns the file's parts.
LOADERS: dict[str, Callable[[Path], _Loaded]] = {
    ".obj": _load_obj,
    ".gltf": _load_trimesh,
    ".glb": _load_trimesh,
    ".ply": _load_ply,
    ".off": _load_trimesh,
    ".stl": _load_stl,
    ".fbx": _load_assimp,
    ".dae": _load_assimp,
    ".3ds": _load_assimp,
    ".x": _load_assimp,
    ".lwo": _load_assimp,
    ".ase": _load_assimp,
    ".ms3d": _load_assimp,
}

#: The suffixes :func:`load_mesh` reads.
SUPPORTED_SUFFIXES: tuple[str, ...] = tuple(LOADERS)


def load_mesh(path: Path, *, project_root: Path | None = None) -> Mesh:
    """Read a mesh file into one :class:`Mesh` (scene flattened, checked, with tangents).

    ``project_root`` is where a material's texture is searched when it is not next to the
    model. Raises :class:`MeshError` naming the file for a missing or unreadable file, an
    unsupported suffix (listing the supported ones), a missing optional binding (saying
    what to install) and for meshes :func:`check_mesh` rejects.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    loader = LOADERS.get(suffix)
    if loader is None:
        raise MeshError(
            f"unsupported mesh format '{path.suffix or path.name}' for {path}; "
            f"supported: {', '.join(SUPPORTED_SUFFIXES)}"
        )
    if not path.exists():
        raise MeshError(f"mesh file not found: {path}")
    if not path.is_file():
        raise MeshError(f"mesh {path} is not a file")
    if path.stat().st_size == 0:
        raise MeshError(f"mesh {path} is empty (0 bytes)")
    try:
        with np.errstate(under="ignore"):
            loaded = loader(path)
            mesh = _merge(str(path), loaded, path, project_root)
    except ShaderbenchError:
        raise
    except IndexError as exc:
        raise MeshError(
            f"cannot read mesh {path}: a face uses a vertex that does not exist ({exc})"
        ) from exc
    except Exception as exc:
        # trimesh and friends raise anything from ValueError to KeyError on bad input
        detail = str(exc) or type(exc).__name__
        raise MeshError(f"cannot read mesh {path}: {detail}") from exc
    check_mesh(mesh, needs={"in_position", "in_normal"})
    if mesh.uvs is not None and mesh.tangents is None and mesh.normals is not None:
        mesh.tangents = compute_tangents(mesh.positions, mesh.normals, mesh.uvs, mesh.indices)
    return mesh
