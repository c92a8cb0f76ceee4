"""Mesh files (OBJ, glTF/GLB, PLY, STL via trimesh; FBX via assimp-py) and mesh checks."""

from __future__ import annotations

import builtins
import struct
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from fbxwriter import Long as _Long
from fbxwriter import geometry, p70, write_binary_fbx

from shaderbench.core.errors import MeshError
from shaderbench.geometry import (
    Mesh,
    check_mesh,
    load_mesh,
    resolve_texture,
    smooth_normals,
    triangle_normals,
    uv_sphere,
)


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _png(path: Path, color=(200, 100, 50)) -> Path:
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    Image.new("RGB", (4, 4), color).save(path)
    return path


# A quad whose vertex normals are deliberately tilted away from the face normal (+Z).
QUAD_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float64)
QUAD_VT = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float64)
QUAD_VN = np.array([[0.6, 0, 0.8], [0, 0.6, 0.8], [-0.6, 0, 0.8], [0, -0.48, 0.6]])


def _obj_text(mtl: str | None = None, material: str = "wall", normals: bool = True) -> str:
    lines = [f"mtllib {mtl}"] if mtl else []
    lines += ["o quad"] + [f"v {x} {y} {z}" for x, y, z in QUAD_V]
    lines += [f"vt {u} {v}" for u, v in QUAD_VT]
    if normals:
        lines += [f"vn {x} {y} {z}" for x, y, z in QUAD_VN]
        face = "f 1/1/1 2/2/2 3/3/3 4/4/4"
    else:
        face = "f 1/1 2/2 3/3 4/4"
    if mtl:
        lines.append(f"usemtl {material}")
    lines.append(face)
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- OBJ


def test_obj_with_mtl_texture_and_file_normals(tmp_path):
    tex = _png(tmp_path / "textures" / "wall.png")
    (tmp_path / "quad.mtl").write_text(
        "newmtl other\nKd 1 0 0\n\nnewmtl wall\nKd 1 1 1\nmap_Kd -s 1 1 1 textures/wall.png\n"
    )
    (tmp_path / "quad.obj").write_text(_obj_text("quad.mtl"))
    m = load_mesh(tmp_path / "quad.obj")
    assert m.source == tmp_path / "quad.obj"
    assert m.name == "quad"
    assert m.diffuse_texture == tex
    assert m.diffuse_image is None
    assert m.n_vertices == 4 and m.n_triangles == 2
    # positions, UVs and the tilted normals exactly as in the file (only re-normalized)
    order = np.lexsort(m.positions.T[::-1])
    ref = np.lexsort(QUAD_V.T[::-1])
    np.testing.assert_allclose(m.positions[order], QUAD_V[ref], atol=1e-7)
    np.testing.assert_allclose(m.uvs[order], QUAD_VT[ref], atol=1e-7)
    np.testing.assert_allclose(m.normals[order], _unit(QUAD_VN)[ref], atol=1e-6)
    assert not np.allclose(m.normals, [0, 0, 1])  # not replaced by face normals
    assert m.tangents is not None and m.tangents.shape == (4, 4)
    np.testing.assert_allclose(np.sum(m.tangents[:, :3] * m.normals, axis=1), 0, atol=1e-6)
    # the file's last normal has length 0.768
    assert m.warnings == [
        f"{tmp_path / 'quad.obj'}: 1 normal(s) were not unit length; re-normalized"
    ]


def test_obj_without_normals_gets_smooth_normals(tmp_path):
    # an octahedron with shared vertices: smooth normals are the (unit) positions
    v = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])
    faces = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    text = "".join(f"v {x} {y} {z}\n" for x, y, z in v)
    text += "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces)
    (tmp_path / "octa.obj").write_text(text)
    m = load_mesh(tmp_path / "octa.obj")
    assert m.n_vertices == 6 and m.n_triangles == 8
    np.testing.assert_allclose(m.normals, m.positions, atol=1e-6)
    assert m.uvs is None and m.tangents is None
    assert any("computed smooth" in w for w in m.warnings)


def test_obj_texture_found_by_name_under_the_project(tmp_path):
    project = tmp_path / "proj"
    tex = _png(project / "assets" / "img" / "Wall_Diffuse.PNG")
    model_dir = project / "models"
    model_dir.mkdir(parents=True)
    (model_dir / "quad.mtl").write_text("newmtl wall\nmap_Kd C:\\Users\\x\\wall_diffuse.png\n")
    (model_dir / "quad.obj").write_text(_obj_text("quad.mtl"))
    m = load_mesh(model_dir / "quad.obj", project_root=project)
    assert m.diffuse_texture == tex
    # without the project root the texture is reported missing, not fatal
    m2 = load_mesh(model_dir / "quad.obj")
    assert m2.diffuse_texture is None
    assert any("wall_diffuse.png' not found" in w for w in m2.warnings)


def test_resolve_texture_order(tmp_path):
    a = _png(tmp_path / "m" / "t.png")
    b = _png(tmp_path / "deep" / "er" / "T.png")
    assert resolve_texture("t.png", tmp_path / "m", tmp_path) == a
    assert resolve_texture("..\\deep\\er\\T.png", tmp_path / "m", tmp_path) == b
    # by name anywhere under the project: the shallowest match wins
    assert resolve_texture("D:\\art\\T.PNG", tmp_path / "other", tmp_path) == a
    assert resolve_texture("D:\\art\\T.PNG", tmp_path / "other", tmp_path / "deep") == b
    assert resolve_texture("nothing.png", tmp_path / "m", tmp_path) is None
    assert resolve_texture("*0", tmp_path / "m", tmp_path) is None
    assert resolve_texture(str(b), tmp_path / "nowhere", None) == b


# --------------------------------------------------------------------------- glTF / GLB


def _two_node_scene(transform):
    import trimesh
    from PIL import Image

    img = Image.new("RGB", (8, 8), (10, 200, 30))
    mat = trimesh.visual.material.PBRMaterial(baseColorTexture=img)
    quad = trimesh.Trimesh(
        QUAD_V,
        [[0, 1, 2], [0, 2, 3]],
        vertex_normals=QUAD_VN,
        visual=trimesh.visual.TextureVisuals(uv=QUAD_VT, material=mat),
        process=False,
    )
    scene = trimesh.Scene()
    scene.add_geometry(quad, node_name="moved", geom_name="quad", transform=transform)
    scene.add_geometry(quad, node_name="still", geom_name="quad2", transform=np.eye(4))
    return scene


@pytest.mark.parametrize("suffix", [".gltf", ".glb"])
def test_gltf_node_transforms_are_applied(tmp_path, suffix):
    T = np.diag([2.0, 1.0, 1.0, 1.0])  # non-uniform: normals need the inverse-transpose
    T[:3, 3] = [0.0, 5.0, -1.0]
    scene = _two_node_scene(T)
    if suffix == ".gltf":
        for name, data in scene.export(file_type="gltf").items():
            (tmp_path / name).write_bytes(data)
    else:
        (tmp_path / "model.glb").write_bytes(scene.export(file_type="glb"))
    m = load_mesh(tmp_path / f"model{suffix}")
    assert m.n_vertices == 8 and m.n_triangles == 4
    moved = m.positions[:, 1] >= 4.0
    assert moved.sum() == 4
    expected = QUAD_V * [2, 1, 1] + [0, 5, -1]
    got = m.positions[moved]
    np.testing.assert_allclose(got[np.lexsort(got.T[::-1])], expected[np.lexsort(expected.T[::-1])])
    n_expected = _unit(QUAD_VN * [0.5, 1.0, 1.0])
    pairs = {tuple(np.round(p, 4)): n for p, n in zip(got, m.normals[moved], strict=True)}
    for p, n in zip(expected, n_expected, strict=True):
        np.testing.assert_allclose(pairs[tuple(np.round(p, 4))], n, atol=1e-5)
    # the untransformed copy keeps the file's normals
    np.testing.assert_allclose(
        np.sort(m.normals[~moved], axis=0), np.sort(_unit(QUAD_VN), axis=0), atol=1e-6
    )
    assert m.diffuse_image is not None and m.diffuse_image.size == (8, 8)
    assert m.diffuse_texture is None
    assert m.uvs is not None and m.tangents is not None
    assert not any(p.suffix in (".png", ".jpg") for p in tmp_path.iterdir())


def test_gltf_mirroring_transform_keeps_outward_winding(tmp_path):
    T = np.diag([-1.0, 1.0, 1.0, 1.0])
    (tmp_path / "m.glb").write_bytes(_two_node_scene(T).export(file_type="glb"))
    m = load_mesh(tmp_path / "m.glb")
    geo = _unit(triangle_normals(m.positions, m.indices))
    mean_n = m.normals[m.indices].mean(axis=1)
    assert np.all(np.sum(geo * mean_n, axis=1) > 0)


# --------------------------------------------------------------------------- PLY / STL


def test_ply_keeps_normals_uvs_and_texture_comment(tmp_path):
    _png(tmp_path / "skin.png")
    header = (
        "ply\nformat ascii 1.0\ncomment TextureFile skin.png\nelement vertex 4\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property float nx\nproperty float ny\nproperty float nz\n"
        "property float s\nproperty float t\nelement face 2\n"
        "property list uchar int vertex_indices\nend_header\n"
    )
    rows = [
        " ".join(map(str, [*p, *n, *t])) for p, n, t in zip(QUAD_V, QUAD_VN, QUAD_VT, strict=True)
    ]
    (tmp_path / "q.ply").write_text(header + "\n".join(rows) + "\n3 0 1 2\n3 0 2 3\n")
    m = load_mesh(tmp_path / "q.ply")
    np.testing.assert_allclose(m.normals, _unit(QUAD_VN), atol=1e-6)
    np.testing.assert_allclose(m.uvs, QUAD_VT, atol=1e-6)
    assert m.diffuse_texture == tmp_path / "skin.png"


def test_stl_is_flat_shaded(tmp_path):
    import trimesh

    box = trimesh.creation.box(extents=(1, 2, 3))
    (tmp_path / "box.stl").write_bytes(box.export(file_type="stl"))
    m = load_mesh(tmp_path / "box.stl")
    assert m.n_triangles == 12 and m.n_vertices == 36
    geo = _unit(triangle_normals(m.positions, m.indices))
    np.testing.assert_allclose(m.normals[m.indices[:, 0]], geo, atol=1e-6)
    np.testing.assert_allclose(m.normals[m.indices[:, 2]], geo, atol=1e-6)
    assert m.uvs is None


# --------------------------------------------------------------------------- FBX


def _p70(name: str, kind: str, *values) -> tuple:
    return p70(name, kind, "", "A", *values)


CUBE_V = np.array(
    [
        [-1, -1, -1],
        [1, -1, -1],
        [1, 1, -1],
        [-1, 1, -1],
        [-1, -1, 1],
        [1, -1, 1],
        [1, 1, 1],
        [-1, 1, 1],
    ],
    dtype=np.float64,
)
CUBE_QUADS = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [0, 4, 7, 3]]


def _fbx_cube(path: Path, texture: str, *, scale=(2.0, 2.0, 2.0), translate=(0.0, 5.0, 0.0)):
    """A textured cube under a parent node: parent translation, child (mesh) scaling."""
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]] * 6, dtype=np.float64)
    mesh = geometry(100, "Cube", CUBE_V, CUBE_QUADS, uvs=uv, slots=0)  # flat normals
    parent = (
        "Model",
        [_Long(200), "Parent\x00\x01Model", "Null"],
        [("Properties70", [], [_p70("Lcl Translation", "Lcl Translation", *translate)])],
    )
    child = (
        "Model",
        [_Long(300), "Cube\x00\x01Model", "Mesh"],
        [("Properties70", [], [_p70("Lcl Scaling", "Lcl Scaling", *scale)])],
    )
    material = (
        "Material",
        [_Long(400), "Brick\x00\x01Material", ""],
        [("Properties70", [], [_p70("DiffuseColor", "Color", 1.0, 1.0, 1.0)])],
    )
    tex = (
        "Texture",
        [_Long(500), "Tex\x00\x01Texture", ""],
        [
            ("Type", ["TextureVideoClip"], None),
            ("FileName", [texture], None),
            ("RelativeFilename", [texture], None),
        ],
    )
    connections = [
        ("C", ["OO", _Long(100), _Long(300)], None),
        ("C", ["OO", _Long(300), _Long(200)], None),
        ("C", ["OO", _Long(200), _Long(0)], None),
        ("C", ["OO", _Long(400), _Long(300)], None),
        ("C", ["OP", _Long(500), _Long(400), "DiffuseColor"], None),
    ]
    write_binary_fbx(
        path,
        [
            (
                "FBXHeaderExtension",
                [],
                [("FBXHeaderVersion", [1003], None), ("FBXVersion", [7400], None)],
            ),
            (
                "GlobalSettings",
                [],
                [("Properties70", [], [_p70("UnitScaleFactor", "double", 1.0)])],
            ),
            ("Objects", [], [mesh, parent, child, material, tex]),
            ("Connections", [], connections),
        ],
    )


@pytest.fixture
def assimp():
    return pytest.importorskip(
        "assimp_py", reason="assimp-py (pip install assimp-py) not installed"
    )


def test_fbx_binary_cube_with_node_transforms_and_windows_texture_path(tmp_path, assimp):
    tex = _png(tmp_path / "Baker_house.png")
    _fbx_cube(tmp_path / "house.fbx", "C:\\Users\\x\\Baker_house.png")
    m = load_mesh(tmp_path / "house.fbx")
    assert m.n_triangles == 12
    assert m.n_vertices == 24  # corners shared within a face, split between faces
    lo, hi = m.bounds()
    np.testing.assert_allclose(lo, [-2, 3, -2], atol=1e-6)  # scale 2 then translate +5 Y
    np.testing.assert_allclose(hi, [2, 7, 2], atol=1e-6)
    # flat normals from the file, outward, and agreeing with the winding
    centre = np.array([0.0, 5.0, 0.0])
    geo = _unit(triangle_normals(m.positions, m.indices))
    np.testing.assert_allclose(m.normals[m.indices[:, 0]], geo, atol=1e-6)
    face_centres = m.positions[m.indices].mean(axis=1) - centre
    assert np.all(np.sum(geo * face_centres, axis=1) > 0)
    assert m.uvs is not None and sorted(np.unique(m.uvs)) == [0.0, 1.0]
    assert m.tangents is not None
    assert m.diffuse_texture == tex
    assert m.warnings == []


def test_fbx_texture_in_another_folder_is_found_under_the_project(tmp_path, assimp):
    tex = _png(tmp_path / "textures" / "brick.png")
    (tmp_path / "models").mkdir()
    _fbx_cube(tmp_path / "models" / "c.fbx", "..\\..\\old_place\\Brick.png")
    assert load_mesh(tmp_path / "models" / "c.fbx", project_root=tmp_path).diffuse_texture == tex


def test_fbx_corrupt_file(tmp_path, assimp):
    (tmp_path / "bad.fbx").write_bytes(b"Kaydara FBX Binary  \x00\x1a\x00" + b"\xff" * 40)
    with pytest.raises(MeshError, match=r"bad\.fbx: not a valid FBX file \(FBX-\w+ \("):
        load_mesh(tmp_path / "bad.fbx")


def test_fbx_without_binding_says_what_to_install(tmp_path, monkeypatch):
    (tmp_path / "c.fbx").write_bytes(b"x" * 10)
    real_import = builtins.__import__

    def fake_import(name, *args, **kwargs):
        if name == "assimp_py":
            raise ImportError("No module named 'assimp_py'")
        return real_import(name, *args, **kwargs)

    monkeypatch.delitem(sys.modules, "assimp_py", raising=False)
    monkeypatch.setattr(builtins, "__import__", fake_import)
    with pytest.raises(MeshError, match=r"pip install assimp-py"):
        load_mesh(tmp_path / "c.fbx")


# --------------------------------------------------------------------------- bad files


def test_missing_file(tmp_path):
    with pytest.raises(MeshError, match=r"mesh file not found: .*nope\.obj"):
        load_mesh(tmp_path / "nope.obj")


def test_unsupported_suffix_lists_formats(tmp_path):
    (tmp_path / "m.xyz3").write_text("1 2 3\n")
    with pytest.raises(
        MeshError, match=r"unsupported mesh format '\.xyz3'.*m\.xyz3.*\.obj, .*\.fbx"
    ):
        load_mesh(tmp_path / "m.xyz3")


def test_empty_file(tmp_path):
    (tmp_path / "e.obj").write_text("")
    with pytest.raises(MeshError, match=r"e\.obj is empty"):
        load_mesh(tmp_path / "e.obj")


def test_obj_without_faces(tmp_path):
    (tmp_path / "pts.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(MeshError, match=r"pts\.obj has no triangles"):
        load_mesh(tmp_path / "pts.obj")


def test_corrupt_glb(tmp_path):
    (tmp_path / "bad.glb").write_bytes(b"glTF" + b"\x02\x00\x00\x00" + b"\x00" * 30)
    with pytest.raises(MeshError, match=r"bad\.glb: not a valid GLB file \(the first chunk is not"):
        load_mesh(tmp_path / "bad.glb")


def test_obj_with_nan_vertex(tmp_path):
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n")
    with pytest.raises(MeshError, match=r"nan\.obj: 1 vertex position\(s\) are NaN.*vertex 2"):
        load_mesh(tmp_path / "nan.obj")


def test_obj_with_only_degenerate_faces(tmp_path):
    (tmp_path / "flat.obj").write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")
    with pytest.raises(MeshError, match=r"flat\.obj: all 1 triangles are degenerate"):
        load_mesh(tmp_path / "flat.obj")


def test_obj_face_with_missing_vertex(tmp_path):
    (tmp_path / "oor.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n")
    with pytest.raises(
        MeshError,
        match=r"oor\.obj: not a valid OBJ file \(a face uses a vertex that does not exist\)$",
    ):
        load_mesh(tmp_path / "oor.obj")


def test_obj_missing_material_library_is_a_warning(tmp_path):
    (tmp_path / "q.obj").write_text(_obj_text("gone.mtl"))
    m = load_mesh(tmp_path / "q.obj")
    assert m.diffuse_texture is None
    assert f"{tmp_path / 'q.obj'}: material library 'gone.mtl' not found next to the model" in (
        m.warnings
    )


def test_directory_is_not_a_mesh(tmp_path):
    (tmp_path / "dir.obj").mkdir()
    with pytest.raises(MeshError, match=r"dir\.obj is not a file \(it is a directory\)$"):
        load_mesh(tmp_path / "dir.obj")


def _gltf_doc(**over) -> dict:
    """A one-triangle glTF document whose buffer is a data URI; ``over`` replaces keys."""
    import base64

    blob = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32).tobytes()
    doc = {
        "asset": {"version": "2.0"},
        "buffers": [
            {
                "byteLength": len(blob),
                "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode(),
            }
        ],
        "bufferViews": [{"buffer": 0, "byteLength": len(blob)}],
        "accessors": [
            {
                "bufferView": 0,
                "count": 3,
                "type": "VEC3",
                "componentType": 5126,
                "min": [0, 0, 0],
                "max": [1, 1, 0],
            }
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
    }
    doc.update(over)
    return doc


def _glb(doc: dict, *, cut: int = 0) -> bytes:
    import json

    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    body = struct.pack("<II", len(js), 0x4E4F534A) + js
    data = b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body
    return data[: len(data) - cut]


def _ply_header(props: str, fmt: str = "ascii", faces: int = 1) -> bytes:
    return (
        f"ply\nformat {fmt} 1.0\nelement vertex 3\n{props}"
        f"element face {faces}\nproperty list uchar int vertex_indices\nend_header\n"
    ).encode()


XYZ = "property float x\nproperty float y\nproperty float z\n"
OBJ_TRIANGLE = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"

# (file name, its bytes, what the message must say after "<file>: ")
BAD_FILES = [
    # OBJ: random bytes (trimesh would ask charset_normalizer), Latin-1 text, no vertices
    ("rand.obj", bytes(np.random.default_rng(7).integers(0, 256, 3000, dtype=np.uint8)),
     r"not a valid OBJ file \(not a text file\)"),
    ("latin.obj", "# modèle\n".encode("latin-1") + OBJ_TRIANGLE,
     r"not a valid OBJ file \(not UTF-8 text: byte 0xe8 at offset 5\)"),
    ("words.obj", b"hello world\n", r"not a valid OBJ file \(no vertices"),
    ("rand.off", b"OFF\n\x00\x01\x02" * 10, r"not a valid OFF file \(not a text file\)"),
    # glTF / GLB
    ("ref.gltf", _gltf_doc(accessors=[{"bufferView": 5, "count": 3, "type": "VEC3",
                                        "componentType": 5126}]),
     r"not a valid glTF file \(accessor 0 refers to bufferView 5, which does not exist\)"),
    ("attr.gltf", _gltf_doc(meshes=[{"primitives": [{"attributes": {"POSITION": 3}}]}]),
     r"not a valid glTF file \(mesh 0 primitive 0 attribute POSITION refers to accessor 3,"),
    ("json.gltf", b'{"asset": {"version": "2.0"},',
     r"not a valid glTF file \(not JSON: Expecting property name .* line 1, column 30\)"),
    ("notgltf.gltf", b'{"meshes": []}', r"not a valid glTF file \(no asset\.version"),
    ("v1.gltf", _gltf_doc(asset={"version": "1.0"}), r"glTF file \(glTF version 1\.0; only 2"),
    ("bin.gltf", _gltf_doc(buffers=[{"byteLength": 36, "uri": "gone.bin"}]),
     r"not a valid glTF file \(buffer 0's file 'gone\.bin' not found next to the model\)"),
    ("view.gltf", _gltf_doc(bufferViews=[{"buffer": 0, "byteOffset": 12, "byteLength": 36}]),
     r"glTF file \(bufferView 0 ends at byte 48, past buffer 0\)"),
    ("magic.glb", b"GLTF" + b"\x00" * 40, r"GLB file \(does not start with the GLB magic"),
    ("cut.glb", _glb(_gltf_doc(), cut=10), r"GLB file \(truncated: \d+ of the \d+ bytes"),
    ("ref.glb", _glb(_gltf_doc(nodes=[{"mesh": 2}])),
     r"not a valid GLB file \(node 0 refers to mesh 2, which does not exist\)"),
    # PLY
    ("noy.ply", _ply_header("property float x\n") + b"1\n2\n3\n3 0 1 2\n",
     r"not a valid PLY file \(missing vertex property y\)"),
    ("short.ply", _ply_header(XYZ) + b"0 0 0\n1 0 0\n",
     r"not a valid PLY file \(truncated: the header declares 3 vertex and 1 face rows, only 2"),
    ("short_bin.ply", _ply_header(XYZ, "binary_little_endian") + b"\x00" * 20,
     r"not a valid PLY file \(truncated or corrupt\)"),
    ("noend.ply", b"ply\nformat ascii 1.0\nelement vertex 3\n",
     r"not a valid PLY file \(the header has no 'end_header' line"),
    ("notply.ply", b"solid x\n", r"not a valid PLY file \(does not start with 'ply'\)"),
    # STL: OBJ text, random bytes of the wrong size, an ASCII solid without facets
    ("objtext.stl", OBJ_TRIANGLE * 2,
     r"not a valid STL file \(neither ASCII \(it does not start with 'solid'\) nor binary "
     r"\(64 bytes, shorter than the 84-byte header\)\)"),
    ("size.stl", b"\x01" * 80 + struct.pack("<I", 2) + b"\x00" * 99,
     r"STL file \(neither ASCII .* nor binary \(183 bytes is not 84 \+ 50 \* n for the n = 2"),
    ("nofacet.stl", b"solid empty\nendsolid empty\n",
     r"not a valid STL file \(an ASCII STL \('solid \.\.\.'\) without a single 'facet'\)"),
]  # fmt: skip

LEAKS = ("No module named", "local variable", "'y'", "Error(", "Traceback")


def _assert_clear(message: str, path: Path, says: str) -> None:
    import re

    assert message.startswith(f"{path}: "), message
    assert re.search(says, message[len(str(path)) + 2 :]), message
    for leak in LEAKS:
        assert leak not in message, message


@pytest.mark.parametrize(("name", "content", "says"), BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_bad_file_is_named_with_a_plain_reason(tmp_path, name, content, says):
    import json

    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else json.dumps(content).encode())
    with pytest.raises(MeshError) as info:
        load_mesh(path)
    _assert_clear(str(info.value), path, says)


def test_valid_files_pass_the_sanity_checks(tmp_path):
    """The checks above must not reject sound files: glTF/GLB with the same document, a
    binary STL whose header starts with 'solid', a short ASCII PLY that is complete."""
    import json

    (tmp_path / "ok.gltf").write_text(json.dumps(_gltf_doc()))
    assert load_mesh(tmp_path / "ok.gltf").n_triangles == 1
    doc = _gltf_doc()
    blob = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32).tobytes()
    doc["buffers"] = [{"byteLength": len(blob)}]
    glb = bytearray(_glb(doc))
    glb += struct.pack("<II", len(blob), 0x004E4942) + blob
    glb[8:12] = struct.pack("<I", len(glb))
    (tmp_path / "ok.glb").write_bytes(bytes(glb))
    assert load_mesh(tmp_path / "ok.glb").n_triangles == 1
    tri = struct.pack("<12f", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0) + b"\x00\x00"
    (tmp_path / "solid.stl").write_bytes(b"solid binary".ljust(80) + struct.pack("<I", 1) + tri)
    assert load_mesh(tmp_path / "solid.stl").n_triangles == 1
    (tmp_path / "ok.ply").write_bytes(_ply_header(XYZ) + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    assert load_mesh(tmp_path / "ok.ply").n_triangles == 1


def test_reader_exceptions_become_plain_reasons(tmp_path, monkeypatch):
    """Whatever slips past the sanity checks is still reported without Python internals."""
    import shaderbench.geometry.loaders as loaders

    path = tmp_path / "m.obj"
    path.write_bytes(OBJ_TRIANGLE)
    cases = [
        (ModuleNotFoundError("No module named 'charset_normalizer'", name="charset_normalizer"),
         r"not a valid OBJ file \(not a text file\)$"),
        (UnicodeDecodeError("utf-8", b"\xff", 0, 1, "invalid start byte"),
         r"not a valid OBJ file \(not a text file\)$"),
        (KeyError("y"), r"not a valid OBJ file \(missing property y\)$"),
        (struct.error("unpack requires a buffer of 12 bytes"), r"\(truncated or corrupt\)$"),
        (ValueError("setting an array element with a sequence."), r"\(truncated or corrupt\)$"),
        (IndexError("list index out of range"), r"\(truncated or corrupt\)$"),
        (UnboundLocalError("cannot access local variable 'access'"),
         r"\(corrupt, or uses a feature the reader does not support\)$"),
    ]  # fmt: skip
    for exc, says in cases:

        def boom(_path, exc=exc):
            raise exc

        monkeypatch.setitem(loaders.LOADERS, ".obj", boom)
        with pytest.raises(MeshError) as info:
            load_mesh(path)
        _assert_clear(str(info.value), path, says)
        assert info.value.__cause__ is exc  # kept for whoever debugs it

    def needs_lxml(_path):
        raise ModuleNotFoundError("No module named 'lxml'", name="lxml")

    monkeypatch.setitem(loaders.LOADERS, ".obj", needs_lxml)
    with pytest.raises(MeshError, match=r"m\.obj needs the Python package lxml: pip install lxml$"):
        load_mesh(path)


def test_symlink_loop(tmp_path):
    loop = tmp_path / "m.obj"
    loop.symlink_to("m.obj")
    with pytest.raises(MeshError, match=r"m\.obj: symlink loop \(m\.obj -> m\.obj\)$"):
        load_mesh(loop)
    (tmp_path / "a.obj").symlink_to("b.obj")
    (tmp_path / "b.obj").symlink_to("a.obj")
    with pytest.raises(MeshError, match=r"a\.obj: symlink loop \(a\.obj -> b\.obj\)$"):
        load_mesh(tmp_path / "a.obj")


def test_broken_symlink(tmp_path):
    (tmp_path / "m.obj").symlink_to("gone.obj")
    with pytest.raises(MeshError, match=r"m\.obj is a broken symlink \(m\.obj -> gone\.obj\)$"):
        load_mesh(tmp_path / "m.obj")


@pytest.mark.parametrize("empty", ["", Path("")], ids=["str", "Path"])
def test_empty_path(empty):
    with pytest.raises(MeshError, match=r"^no mesh file given: the mesh path is empty$"):
        load_mesh(empty)


def test_directory_without_suffix_is_not_called_a_format(tmp_path):
    (tmp_path / "models").mkdir()
    with pytest.raises(MeshError, match=r"models is not a file \(it is a directory\)$"):
        load_mesh(tmp_path / "models")


# --------------------------------------------------------------------------- check_mesh


def _tri_mesh(**kw):
    base = dict(
        positions=np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=np.float32),
        indices=np.array([[0, 1, 2], [1, 3, 2]], dtype=np.uint32),
        source=Path("/p/m.obj"),
    )
    base.update(kw)
    return Mesh(**base)


def test_check_empty_and_out_of_range():
    with pytest.raises(MeshError, match=r"mesh /p/m\.obj: has no triangles"):
        check_mesh(_tri_mesh(indices=np.zeros((0, 3), dtype=np.uint32)), needs=set())
    bad = np.array([[0, 1, 2], [1, 7, 2]], dtype=np.uint32)
    with pytest.raises(MeshError, match=r"index 7 out of range at triangle 1 .*4 vertices"):
        check_mesh(_tri_mesh(indices=bad), needs=set())


def test_check_nan_inf_positions():
    p = np.array([[0, 0, 0], [1, 0, np.inf], [0, 1, 0], [np.nan, 1, 0]], dtype=np.float32)
    with pytest.raises(MeshError, match=r"2 vertex position\(s\) are NaN or infinite .*vertex 1\)"):
        check_mesh(_tri_mesh(positions=p), needs=set())


def test_check_uvs_required():
    with pytest.raises(MeshError, match=r"^mesh /p/m\.obj has no UVs but the shader reads in_uv$"):
        check_mesh(_tri_mesh(), needs={"in_position", "in_uv"})
    with pytest.raises(MeshError, match=r"has no UVs but the shader reads in_tangent"):
        check_mesh(_tri_mesh(), needs={"in_tangent"})
    with pytest.raises(MeshError, match=r"unknown vertex attribute"):
        check_mesh(_tri_mesh(), needs={"in_colour"})


def test_check_repairs_normals_and_drops_degenerates():
    normals = np.array([[0, 0, 2], [0, 0, 0], [np.nan, 0, 1], [0, 0, 1]], dtype=np.float32)
    idx = np.array([[0, 1, 2], [1, 3, 2], [0, 0, 3], [0, 1, 1]], dtype=np.uint32)
    m = _tri_mesh(normals=normals, indices=idx, name="q")
    warnings = check_mesh(m, needs={"in_normal"})
    assert m.n_triangles == 2
    np.testing.assert_allclose(m.normals, np.tile([0, 0, 1], (4, 1)), atol=1e-7)
    joined = "\n".join(warnings)
    assert "/p/m.obj: dropped 2 degenerate triangle(s)" in joined
    assert "2 zero-length or non-finite normal(s) replaced" in joined
    assert "1 normal(s) were not unit length; re-normalized" in joined
    assert m.warnings[-len(warnings) :] == warnings


def test_check_computes_missing_normals_and_tangents():
    uv = np.array([[0, 0], [1, 0], [0, 1], [1, 1]], dtype=np.float32)
    m = _tri_mesh(uvs=uv)
    check_mesh(m, needs={"in_normal", "in_tangent", "in_uv"})
    np.testing.assert_allclose(m.normals, np.tile([0, 0, 1], (4, 1)), atol=1e-7)
    np.testing.assert_allclose(m.tangents, np.tile([1, 0, 0, 1], (4, 1)), atol=1e-6)
    # mirrored V: the handedness flips
    m2 = _tri_mesh(uvs=uv * [1, -1] + [0, 1])
    check_mesh(m2, needs={"in_tangent"})
    np.testing.assert_allclose(m2.tangents[:, 3], -1.0)


def test_check_names_a_primitive_by_name():
    m = Mesh(positions=np.zeros((3, 3), np.float32), indices=np.zeros((0, 3), np.uint32), name="s")
    with pytest.raises(MeshError, match=r"mesh 's': has no triangles"):
        check_mesh(m, needs=set())


def test_smooth_normals_are_area_weighted():
    # a big triangle in z = 0 and a small one tilted, sharing vertex 0
    p = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [0, -1, 0], [0, 0, -1]], dtype=np.float32)
    idx = np.array([[0, 1, 2], [0, 3, 4]])
    n = smooth_normals(p, idx)
    a = np.cross(p[1] - p[0], p[2] - p[0])
    b = np.cross(p[3] - p[0], p[4] - p[0])
    np.testing.assert_allclose(n[0], _unit(a + b), atol=1e-6)


def test_million_triangles_check_quickly():
    m = uv_sphere(segments=1000, rings=501)
    assert m.n_triangles >= 1_000_000
    m.normals = None
    m.tangents = None
    start = time.perf_counter()
    check_mesh(m, needs={"in_position", "in_normal", "in_uv", "in_tangent"})
    elapsed = time.perf_counter() - start
    assert m.tangents is not None and m.normals is not None
    np.testing.assert_allclose(np.linalg.norm(m.normals, axis=1), 1.0, atol=1e-5)
    assert elapsed < 8.0, f"check_mesh on 1M triangles took {elapsed:.1f} s"


def test_million_triangle_file_loads_quickly(tmp_path):
    import trimesh

    s = uv_sphere(segments=1000, rings=501)
    t = trimesh.Trimesh(s.positions, s.indices, vertex_normals=s.normals, process=False)
    (tmp_path / "big.ply").write_bytes(t.export(file_type="ply"))
    start = time.perf_counter()
    m = load_mesh(tmp_path / "big.ply")
    elapsed = time.perf_counter() - start
    assert m.n_triangles == s.n_triangles
    np.testing.assert_allclose(m.normals, s.normals, atol=1e-6)
    assert elapsed < 10.0, f"loading a 1M-triangle PLY took {elapsed:.1f} s"


DAE = """<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Y_UP</up_axis></asset>
  <library_geometries>
    <geometry id="tri" name="tri"><mesh>
      <source id="pos"><float_array id="pos-a" count="12">0 0 0 1 0 0 1 1 0 0 1 0</float_array>
        <technique_common><accessor source="#pos-a" count="4" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="verts"><input semantic="POSITION" source="#pos"/></vertices>
      <polylist count="1"><input semantic="VERTEX" source="#verts" offset="0"/>
        <vcount>4</vcount><p>0 1 2 3</p></polylist>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="s">
    <node id="n"><translate>0 0 3</translate><instance_geometry url="#tri"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"""


def test_collada_through_assimp(tmp_path, assimp):
    (tmp_path / "quad.dae").write_text(DAE)
    m = load_mesh(tmp_path / "quad.dae")
    assert m.n_triangles == 2  # the quad polygon is triangulated
    np.testing.assert_allclose(m.positions[:, 2], 3.0)  # node translation applied
    np.testing.assert_allclose(m.normals, np.tile([0, 0, 1], (m.n_vertices, 1)), atol=1e-6)
    assert any("computed smooth" in w for w in m.warnings)


# --------------------------------------------------------------------------- the house

ROOT = Path(__file__).resolve().parent.parent
HOUSE = ROOT / "projects" / "baker_house"


def test_baker_house_asset_is_sound():
    m = load_mesh(HOUSE / "house.obj", project_root=HOUSE)
    assert m.warnings == []
    assert m.diffuse_texture == HOUSE / "house_diffuse.png"
    lo, hi = m.bounds()
    assert lo[1] == pytest.approx(0.0, abs=1e-6)  # standing on the ground
    assert abs(lo[0] + hi[0]) < 1e-4 and abs(lo[2] + hi[2]) < 1e-4  # centred
    assert 1.8 < hi[0] - lo[0] < 2.5 and 1.5 < hi[2] - lo[2] < 2.5 and 2.0 < hi[1] < 2.6
    assert m.uvs.min() >= 0.0 and m.uvs.max() <= 1.0
    # flat shaded, counter-clockwise: every corner's normal is its face's geometric normal
    geo = _unit(triangle_normals(m.positions, m.indices))
    for k in range(3):
        np.testing.assert_allclose(m.normals[m.indices[:, k]], geo, atol=1e-4)
    # the big vertical faces (walls, plinth) face away from the centre
    centres = m.positions[m.indices].mean(axis=1)
    area = np.linalg.norm(triangle_normals(m.positions, m.indices), axis=1) / 2
    walls = (np.abs(geo[:, 1]) < 1e-6) & (area > 0.05) & (centres[:, 1] < 1.1)
    assert walls.sum() >= 10
    assert np.all(np.sum(geo[walls, ::2] * centres[walls, ::2], axis=1) > 0)
    from shaderbench.imaging.decode import load_image

    assert load_image(m.diffuse_texture).size == (1024, 1024)


def test_baker_house_script_reproduces_the_asset(monkeypatch):
    import importlib.util

    from PIL import Image

    spec = importlib.util.spec_from_file_location(
        "make_baker_house", ROOT / "scripts" / "make_baker_house.py"
    )
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "make_baker_house", mod)  # for its dataclass
    spec.loader.exec_module(mod)
    assert mod.obj_text(*mod.build_house()) == (HOUSE / "house.obj").read_text()
    assert mod.MTL == (HOUSE / "house.mtl").read_text()
    with Image.open(HOUSE / "house_diffuse.png") as im:
        np.testing.assert_array_equal(mod.paint_texture(), np.asarray(im))
