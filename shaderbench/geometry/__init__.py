"""Geometry: built-in primitives and mesh files as :class:`Mesh` (numpy; no GL)."""

from shaderbench.geometry.mesh import ATTRIBUTES, Mesh

__all__ = ["ATTRIBUTES", "Mesh"]
