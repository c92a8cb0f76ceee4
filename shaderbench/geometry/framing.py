"""Framing a mesh: a camera that shows all of it, in pure numpy.

Conventions (OpenGL): right-handed world, Y up; the camera looks down its -Z axis;
clip = P @ V @ M @ (x, y, z, 1) with column vectors; NDC x, y, z in [-1, 1] and window
depth = z_ndc * 0.5 + 0.5 in [0, 1] (the default ``glDepthRange``).

Every matrix here is a row-major numpy array in the mathematical sense: ``m[row, col]``
and ``m @ v`` transforms the column vector ``v``. OpenGL reads ``mat4`` uniforms
column-major, so the renderer uploads ``m.T.astype(np.float32).tobytes()`` (equivalently
``m.astype(np.float32).tobytes(order="F")``).
"""

from __future__ import annotations

import math

import numpy as np

from shaderbench.geometry.transforms import as_vec3, look_at

__all__ = ["DEFAULT_VIEW_DIRECTION", "FRAME_MARGIN", "frame_mesh"]

#: From the target towards the camera: in front (+Z), a little to the right and above,
#: a three-quarter view that shows two sides and the top of a model.
DEFAULT_VIEW_DIRECTION = (0.5, 0.4, 1.0)
#: The framed box fills at most 1 / FRAME_MARGIN of the view (in the tangent of the
#: half-angle) along its limiting direction.
FRAME_MARGIN = 1.1


def frame_mesh(
    bounds_min: object,
    bounds_max: object,
    fov_deg: float,
    aspect: float,
    *,
    direction: object = DEFAULT_VIEW_DIRECTION,
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Camera that shows the whole box ``bounds_min``..``bounds_max``.

    The camera looks at the centre of the box from ``direction`` (from the target towards
    the camera; default a three-quarter view from the front, slightly above), at the
    smallest distance where all eight corners project inside the narrower of the vertical
    and horizontal fields of view shrunk by :data:`FRAME_MARGIN`. ``near`` and ``far``
    bracket the corners' depths and scale with the box, so a model 0.03 units wide and
    one 300 units wide both render completely with usable depth precision.

    bounds_min, bounds_max : (3,) float
    returns : position (3,) float64, target (3,) float64, near, far
    """
    lo, hi = as_vec3(bounds_min, "bounds_min"), as_vec3(bounds_max, "bounds_max")
    if np.any(hi < lo):
        raise ValueError(f"frame_mesh: bounds_max {hi} is below bounds_min {lo}")
    if not 0.0 < fov_deg < 180.0:
        raise ValueError(f"frame_mesh: fov_deg must be in (0, 180), got {fov_deg}")
    if not aspect > 0.0 or not math.isfinite(aspect):
        raise ValueError(f"frame_mesh: aspect must be positive, got {aspect}")
    d = as_vec3(direction, "direction")
    if np.linalg.norm(d) == 0.0:
        raise ValueError("frame_mesh: direction must not be zero")
    d = d / np.linalg.norm(d)

    centre = (lo + hi) / 2.0
    half = (hi - lo) / 2.0
    if not np.any(half > 0.0):  # a single point: frame a unit box around it
        half = np.full(3, 0.5)
    # the camera basis for looking along -d (the rotation part of look_at)
    rot = look_at(d, np.zeros(3))[:3, :3]
    signs = np.array(list(np.ndindex(2, 2, 2))) * 2.0 - 1.0
    corners = (signs * half) @ rot.T  # (8, 3) in camera axes, +z towards the camera
    tan_v = math.tan(math.radians(fov_deg) / 2.0) / FRAME_MARGIN
    tan_h = tan_v * aspect
    # a corner at camera-space (x, y, z) relative to the target sits at depth
    # distance - z; it is inside when |x| <= tan_h * depth and |y| <= tan_v * depth
    need = np.maximum(np.abs(corners[:, 0]) / tan_h, np.abs(corners[:, 1]) / tan_v)
    distance = float(np.max(corners[:, 2] + need))
    size = float(np.linalg.norm(hi - lo)) or 1.0
    distance = max(distance, float(np.max(corners[:, 2])) + 1e-3 * size)
    nearest = distance - float(np.max(corners[:, 2]))
    farthest = distance - float(np.min(corners[:, 2]))
    near = max(0.5 * nearest, 1e-4 * farthest)
    far = 1.5 * farthest
    return centre + d * distance, centre, near, far
