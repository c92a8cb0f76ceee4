"""Camera and model matrices (OpenGL conventions, column vectors), pure numpy.

Every matrix here is a row-major numpy ``(4, 4) float64`` array ``M`` that acts on column
vectors, ``p' = M @ p``. OpenGL wants column-major data, so the renderer uploads ``M.T``;
that transpose happens in exactly one place (``render``'s uniform writer).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["look_at", "model_matrix", "normal_matrix", "perspective", "rotation_xyz"]


def look_at(eye: Sequence[float], target: Sequence[float], up: Sequence[float]) -> np.ndarray:
    """The view matrix of a camera at ``eye`` looking at ``target``: (4, 4) float64."""
    eye_v = np.asarray(eye, dtype=np.float64)
    f = np.asarray(target, dtype=np.float64) - eye_v
    f /= np.linalg.norm(f)
    s = np.cross(f, np.asarray(up, dtype=np.float64))
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye_v
    return m


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """A ``gluPerspective`` projection: (4, 4) float64, depth to NDC [-1, 1]."""
    f = 1.0 / np.tan(np.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def rotation_xyz(degrees: Sequence[float]) -> np.ndarray:
    """Rotation about X, then Y, then Z (``Rz @ Ry @ Rx``): (3, 3) float64."""
    ax, ay, az = np.radians(np.asarray(degrees, dtype=np.float64))
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def model_matrix(
    translate: Sequence[float] = (0.0, 0.0, 0.0),
    rotate: Sequence[float] = (0.0, 0.0, 0.0),
    scale: float | Sequence[float] = 1.0,
) -> np.ndarray:
    """``T @ R @ S``: scale first, then rotate (XYZ Euler degrees), then translate."""
    s = np.broadcast_to(np.asarray(scale, dtype=np.float64), (3,))
    m = np.eye(4)
    m[:3, :3] = rotation_xyz(rotate) @ np.diag(s)
    m[:3, 3] = np.asarray(translate, dtype=np.float64)
    return m


def normal_matrix(model: np.ndarray) -> np.ndarray:
    """Inverse-transpose of the model matrix's upper 3x3: (3, 3) float64."""
    return np.linalg.inv(np.asarray(model, dtype=np.float64)[:3, :3]).T
