"""The mesh every loader and primitive produces: indexed triangles with named attributes."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import PIL.Image

__all__ = ["ATTRIBUTES", "Mesh"]

#: GLSL attribute name -> (Mesh field, components). The GLSL contract's vertex attributes.
ATTRIBUTES: dict[str, tuple[str, int]] = {
    "in_position": ("positions", 3),
    "in_normal": ("normals", 3),
    "in_uv": ("uvs", 2),
    "in_tangent": ("tangents", 4),
}


@dataclass
class Mesh:
    """Indexed triangle mesh.

    positions : (n, 3) float32
    normals   : (n, 3) float32 or None, unit length
    uvs       : (n, 2) float32 or None
    tangents  : (n, 4) float32 or None, xyz unit and orthogonal to the normal, w = ±1
                (bitangent = w * cross(normal, tangent))
    indices   : (m, 3) uint32, counter-clockwise front faces (seen from outside)
    diffuse_texture : the file named by the source's material, if any (resolved, existing)
    diffuse_image   : the material's diffuse image when the file carries it (glTF/GLB):
                      a PIL image held in memory, never written into the project; None otherwise
    warnings  : non-fatal problems found while loading (shown to the user)
    """

    positions: np.ndarray
    indices: np.ndarray
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    tangents: np.ndarray | None = None
    name: str = "mesh"
    source: Path | None = None
    diffuse_texture: Path | None = None
    diffuse_image: PIL.Image.Image | None = None
    warnings: list[str] = field(default_factory=list)

    @property
    def n_vertices(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_triangles(self) -> int:
        return int(self.indices.shape[0])

    def attribute(self, glsl_name: str) -> np.ndarray | None:
        """The array for a GLSL vertex attribute name (``in_normal``...), or None."""
        spec = ATTRIBUTES.get(glsl_name)
        if spec is None:
            return None
        return getattr(self, spec[0])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) corners, each (3,) float64, over the finite positions."""
        p = np.asarray(self.positions, dtype=np.float64)
        p = p[np.isfinite(p).all(axis=1)]
        if len(p) == 0:
            z = np.zeros(3)
            return z, z
        return p.min(axis=0), p.max(axis=0)
