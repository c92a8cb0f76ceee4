"""Float64 reference evaluations of the shipped shading models (pure numpy).

Each function takes per-pixel inputs as arrays (the same interpolated normals and positions
the GPU saw, or exact ones from an analytic ray cast) and returns float64 results, so a
GPU render can be checked against the equation it claims to implement.

Arrays: ``normals``, ``positions``: (..., 3); uniforms as in ``shaderbench.toml``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["PhongTerms", "normalize", "phong", "reflect"]


def normalize(v: np.ndarray) -> np.ndarray:
    """GLSL ``normalize`` in float64: (..., n) -> (..., n); zero vectors give NaN, as GLSL."""
    v = np.asarray(v, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def reflect(incident: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """GLSL ``reflect(I, N) = I - 2 (N.I) N``."""
    d = np.sum(incident * normal, axis=-1, keepdims=True)
    return incident - 2.0 * d * normal


@dataclass(frozen=True)
class PhongTerms:
    """Every intermediate term of the seed's per-fragment Phong, (..., k) float64."""

    N: np.ndarray
    L: np.ndarray
    V: np.ndarray
    R: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray
    color: np.ndarray


def phong(
    normals: np.ndarray,
    positions: np.ndarray,
    camera_pos: Sequence[float],
    uniforms: Mapping[str, object],
    diffuse_color: np.ndarray | None = None,
) -> PhongTerms:
    """The Phong equation of DESIGN.md, term by term.

    ``normals`` need not be unit (they are re-normalized, as the shader does);
    ``diffuse_color`` (..., 3) overrides ``u_diffuse_color`` (a sampled texture).
    """
    u = {k: np.asarray(v, dtype=np.float64) for k, v in uniforms.items()}
    N = normalize(normals)
    L = np.broadcast_to(normalize(u["u_light_dir"]), N.shape)
    V = normalize(np.asarray(camera_pos, dtype=np.float64) - np.asarray(positions, np.float64))
    R = reflect(L, N)
    diffuse = np.maximum(-np.sum(N * L, axis=-1), 0.0)
    vr = np.maximum(np.sum(V * R, axis=-1), 0.0)
    with np.errstate(divide="ignore", invalid="ignore", under="ignore"):
        specular = np.where(diffuse > 0.0, vr ** u["u_shininess"], 0.0)
    cd = u["u_diffuse_color"] if diffuse_color is None else np.asarray(diffuse_color, np.float64)
    cl = u["u_light_color"]
    color = (
        u["u_ambient_color"] * cd
        + u["u_kd"] * cd * cl * diffuse[..., None]
        + u["u_ks"] * cl * specular[..., None]
    )
    return PhongTerms(N, L, V, R, diffuse, specular, color)
