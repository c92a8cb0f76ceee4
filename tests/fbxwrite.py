"""A binary FBX 7.4 writer for test fixtures, and a course-like Baker house FBX.

The course's ``BakerHouse.fbx`` is a Blender export: one Model node carrying
``Lcl Rotation`` (-90, 0, 0) and ``Lcl Scaling`` (100, 100, 100) over geometry that is
already Y-up, normals and UVs per polygon vertex, and a diffuse texture named by the
absolute Windows path of the machine it was made on. :func:`course_house_fbx` writes
``projects/baker_house/house.obj`` in that shape.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["FbxLong", "course_house_fbx", "p70", "write_binary_fbx"]

# The records are written by the one FBX writer of the tests (binary 7.x, as the SDK writes).
from fbxwriter import Long as FbxLong
from fbxwriter import geometry, write_binary_fbx


def p70(name: str, kind: str, *values: object) -> tuple:
    """One ``P`` entry of a ``Properties70`` block."""
    return ("P", [name, kind, "", "A", *values], None)


def _read_obj(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[list[tuple]]]:
    """(positions (n, 3), uvs (k, 2), normals (m, 3), faces: per face its corners'
    (v, vt, vn) zero-based indices) of a plain OBJ whose faces are all ``v/vt/vn``."""
    vs, vts, vns, faces = [], [], [], []
    for line in path.read_text().splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            vs.append([float(x) for x in parts[1:4]])
        elif parts[0] == "vt":
            vts.append([float(x) for x in parts[1:3]])
        elif parts[0] == "vn":
            vns.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            faces.append([tuple(int(i) - 1 for i in c.split("/")) for c in parts[1:]])
    return np.array(vs), np.array(vts), np.array(vns), faces


def _house_geometry(obj: Path) -> tuple:
    """The house's Geometry: normals and UVs per polygon vertex, one material."""
    positions, uvs, normals, faces = _read_obj(obj)
    corners = [corner for face in faces for corner in face]
    return geometry(
        100,
        "house",
        positions,
        [[v for v, _, _ in face] for face in faces],
        normals=np.array([normals[vn] for _, _, vn in corners]),
        uvs=np.array([uvs[vt] for _, vt, _ in corners]),
        slots=0,
    )


def course_house_fbx(obj: Path, fbx: Path, texture: str, *, scaling: float | None = 100.0) -> Path:
    """Write the house of ``obj`` as ``fbx``, the way Blender exported the course's
    BakerHouse.fbx; ``texture`` is the file name the material names (written as an
    absolute Windows path); ``scaling`` is the Model's Lcl Scaling (None: none written,
    as in the scale-less re-export of the same house). Returns ``fbx``."""
    transform = [p70("Lcl Rotation", "Lcl Rotation", -90.0, 0.0, 0.0)]
    if scaling is not None:
        transform.append(p70("Lcl Scaling", "Lcl Scaling", scaling, scaling, scaling))
    model = (
        "Model",
        [FbxLong(200), "house\x00\x01Model", "Mesh"],
        [
            ("Version", [232], None),
            ("Properties70", [], transform),
        ],
    )
    material = (
        "Material",
        [FbxLong(300), "house\x00\x01Material", ""],
        [("Properties70", [], [p70("DiffuseColor", "Color", 0.8, 0.8, 0.8)])],
    )
    windows_path = f"C:\\Users\\student\\Desktop\\BakerHouse\\{texture}"
    tex = (
        "Texture",
        [FbxLong(400), "house_diffuse\x00\x01Texture", ""],
        [
            ("Type", ["TextureVideoClip"], None),
            ("FileName", [windows_path], None),
            ("RelativeFilename", [texture], None),
        ],
    )
    settings = [
        p70("UpAxis", "int", 1),
        p70("UpAxisSign", "int", 1),
        p70("FrontAxis", "int", 2),
        p70("FrontAxisSign", "int", 1),
        p70("CoordAxis", "int", 0),
        p70("CoordAxisSign", "int", 1),
        p70("UnitScaleFactor", "double", 1.0),
    ]
    connections = [
        ("C", ["OO", FbxLong(100), FbxLong(200)], None),
        ("C", ["OO", FbxLong(200), FbxLong(0)], None),
        ("C", ["OO", FbxLong(300), FbxLong(200)], None),
        ("C", ["OP", FbxLong(400), FbxLong(300), "DiffuseColor"], None),
    ]
    write_binary_fbx(
        fbx,
        [
            (
                "FBXHeaderExtension",
                [],
                [
                    ("FBXHeaderVersion", [1003], None),
                    ("FBXVersion", [7400], None),
                    ("Creator", ["Blender (stable FBX IO) - 2.79 (sub 0) - 3.7.13"], None),
                ],
            ),
            ("GlobalSettings", [], [("Version", [1000], None), ("Properties70", [], settings)]),
            ("Objects", [], [_house_geometry(obj), model, material, tex]),
            ("Connections", [], connections),
        ],
    )
    return fbx
