"""Generate the Baker-style house sample asset: house.obj, house.mtl, house_diffuse.png.

    python scripts/make_baker_house.py [--out projects/baker_house]

A small brick cottage about 2 units wide, standing on y = 0 and centred on the origin in
x and z, its front (door) facing +Z. Everything is built in code and deterministic (a
seeded RNG, fixed float formatting), so re-running the script reproduces the same files
byte for byte.

The model: a plinth, brick walls with gable ends, a pitched roof of two thick slabs with
overhangs and a ridge cap, a stone chimney with a cap, a plank door with a step, and
framed windows with sills. Every face is flat-shaded (its own normal), wound
counter-clockwise seen from outside, and UV-mapped into one 1024 x 1024 atlas:

    +-----------------+--------+--------+-----------------+   y (pixels, top-down)
    |                 | door   | window | chimney stone   |   0
    |  bricks         | planks | glass  |                 |
    |  (walls, 240    +--------+--------+-----------------+   256
    |   px per unit)  | wood trim       | concrete        |
    +-----------------+-----------------+-----------------+   512
    |  roof tiles (240 px per unit)     | soot / filler   |
    |                                   |                 |
    +-----------------------------------+-----------------+   1024

Walls, roof and chimney use one texel density (240 px per unit), so bricks and tiles keep their
size on every face.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image

SIZE = 1024
DENSITY = 240.0  # texels per unit on walls, roof and chimney
SEED = 20240611

# atlas regions: (x0, y0, x1, y1) in pixels, y down
BRICK = (0, 0, 512, 512)
DOOR = (512, 0, 640, 256)
WINDOW = (640, 0, 768, 128)
WINDOW_SPARE = (640, 128, 768, 256)
STONE = (768, 0, 1024, 256)
WOOD = (512, 256, 768, 512)
CONCRETE = (768, 256, 1024, 512)
ROOF = (0, 512, 768, 1024)
SOOT = (768, 512, 1024, 1024)

# house dimensions (units)
WIDTH = 2.0  # x
DEPTH = 1.5  # z
PLINTH = 0.08
WALL_TOP = PLINTH + 1.1
RISE = 0.75  # ridge above the wall top
RIDGE = WALL_TOP + RISE
ROOF_T = 0.06  # roof slab thickness
EAVE_OVERHANG = 0.16  # along the slope, past the walls
GABLE_OVERHANG = 0.12  # along x, past the gable walls
OFFSET = 0.012  # doors and windows stand this far off the wall


# --------------------------------------------------------------------------- texture


def _region(img: np.ndarray, r: tuple[int, int, int, int]) -> np.ndarray:
    x0, y0, x1, y1 = r
    return img[y0:y1, x0:x1]


def _value_noise(rng: np.random.Generator, h: int, w: int, cell: int) -> np.ndarray:
    """Smooth noise in [-1, 1]: random values on a coarse grid, bilinearly interpolated."""
    gh, gw = h // cell + 2, w // cell + 2
    grid = rng.uniform(-1.0, 1.0, (gh, gw))
    y = np.arange(h) / cell
    x = np.arange(w) / cell
    y0, x0 = np.floor(y).astype(int), np.floor(x).astype(int)
    fy, fx = (y - y0)[:, None], (x - x0)[None, :]
    fy, fx = fy * fy * (3 - 2 * fy), fx * fx * (3 - 2 * fx)
    a = grid[y0][:, x0]
    b = grid[y0][:, x0 + 1]
    c = grid[y0 + 1][:, x0]
    d = grid[y0 + 1][:, x0 + 1]
    return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy


def _grain(rng: np.random.Generator, h: int, w: int, scale: float = 1.0) -> np.ndarray:
    """Fine per-pixel grain in [-1, 1], quantized a little so the PNG stays compact."""
    return np.round(rng.uniform(-1.0, 1.0, (h, w)) * 3) / 3 * scale


def paint_bricks(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    bh, bw, mortar = 16, 40, 3
    y, x = np.mgrid[0:h, 0:w]
    row = y // bh
    xs = x + (row % 2) * (bw // 2)
    col = xs // bw
    ly, lx = y % bh, xs % bw
    in_mortar = (ly < mortar) | (lx < mortar)
    tint = rng.uniform(0.78, 1.12, (row.max() + 1, col.max() + 1))
    hue = rng.uniform(-0.06, 0.06, (row.max() + 1, col.max() + 1))
    t = tint[row, col][..., None]
    base = np.array([0.62, 0.27, 0.18]) + hue[row, col][..., None] * np.array([1.0, 0.4, 0.0])
    brick = base * t
    # brick faces: slightly darker along their lower and right edges (a hint of relief)
    edge = ((ly >= bh - 2) | (lx >= bw - 2))[..., None]
    brick = np.where(edge, brick * 0.82, brick)
    brick = brick * (1.0 + 0.06 * _value_noise(rng, h, w, 6)[..., None])
    mortar_c = np.array([0.74, 0.71, 0.66]) * (1.0 + 0.05 * _value_noise(rng, h, w, 4))[..., None]
    out = np.where(in_mortar[..., None], mortar_c, brick)
    return out * (1.0 + 0.04 * _grain(rng, h, w)[..., None])


def paint_roof(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    tw, th, k = 32, 26, 9  # tile width, row height, scallop depth
    y, x = np.mgrid[0:h, 0:w]
    row = y // th
    ly = y % th

    def shape(r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        xs = x + (r % 2) * (tw // 2)
        lx = xs % tw
        s = np.sqrt(np.clip(1.0 - ((lx - tw / 2) / (tw / 2)) ** 2, 0.0, 1.0))
        return xs // tw, lx, s

    col, lx, s = shape(row)
    col_up, lx_up, s_up = shape(row - 1)
    # the rounded lower end of the tile in the row above hangs over this row
    from_above = ly < k * s_up
    trow = np.where(from_above, row - 1, row)
    tcol = np.where(from_above, col_up, col)
    tlx = np.where(from_above, lx_up, lx)
    tly = np.where(from_above, ly + th, ly)
    ts = np.where(from_above, s_up, s)
    tint = rng.uniform(0.8, 1.15, (row.max() + 2, col.max() + 2))
    t = tint[trow + 1, tcol]
    base = np.array([0.52, 0.20, 0.13])
    # along the slope: tucked under the row above (dark) to the lit rounded end
    along = np.clip(tly / (th + k * ts + 1e-6), 0.0, 1.0)
    light = 0.55 + 0.6 * along
    # across: a barrel tile, bright in the middle, dark at the joints
    across = 0.72 + 0.35 * np.sin(np.pi * np.clip(tlx / tw, 0.0, 1.0))
    col_rgb = base * (t * light * across)[..., None]
    # a dark shadow line just under each tile's rounded edge
    edge_dist = (th + k * ts) - tly
    shadow = (edge_dist >= 0) & (edge_dist < 2.0)
    col_rgb = np.where(shadow[..., None], col_rgb * 0.45, col_rgb)
    col_rgb *= (1.0 + 0.05 * _value_noise(rng, h, w, 10))[..., None]
    return col_rgb * (1.0 + 0.03 * _grain(rng, h, w)[..., None])


def _wood_boards(
    rng: np.random.Generator, h: int, w: int, board: int, vertical: bool, base: np.ndarray
) -> np.ndarray:
    """Planks with grain; ``vertical`` planks run along y."""
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    across, along = (x, y) if vertical else (y, x)
    idx = (across // board).astype(int)
    n_boards = int(idx.max()) + 1
    phase = rng.uniform(0, 2 * np.pi, n_boards)[idx]
    freq = rng.uniform(0.8, 1.3, n_boards)[idx]
    tint = rng.uniform(0.85, 1.1, n_boards)[idx]
    wobble = 3.0 * _value_noise(rng, h, w, 24)
    grain = np.sin((across % board) * 0.9 * freq + wobble + phase + 0.05 * along)
    grain = 0.5 + 0.5 * grain
    rings = 0.88 + 0.12 * grain**3
    wood = base * (tint * rings)[..., None]
    gap = (across % board) < 2
    wood = np.where(gap[..., None], wood * 0.45, wood)
    return wood * (1.0 + 0.03 * _grain(rng, h, w)[..., None])


def paint_door(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    door = _wood_boards(rng, h, w, 21, True, np.array([0.45, 0.27, 0.13]))
    y, x = np.mgrid[0:h, 0:w]
    # two horizontal braces and a darker frame
    for yc in (int(h * 0.22), int(h * 0.72)):
        brace = (y > yc - 9) & (y < yc + 9)
        door = np.where(brace[..., None], door * 0.8, door)
        door = np.where(((y == yc - 9) | (y == yc + 8))[..., None], door * 0.6, door)
    frame = (x < 8) | (x >= w - 8) | (y < 8)
    door = np.where(frame[..., None], np.array([0.30, 0.18, 0.09]), door)
    # a brass knob
    knob = (x - (w - 22)) ** 2 + (y - h * 0.52) ** 2 < 36
    knob_hi = (x - (w - 23.5)) ** 2 + (y - h * 0.52 + 1.5) ** 2 < 5
    door = np.where(knob[..., None], np.array([0.75, 0.6, 0.22]), door)
    return np.where(knob_hi[..., None], np.array([0.98, 0.9, 0.6]), door)


def paint_window(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    glass_top = np.array([0.55, 0.70, 0.85])
    glass_bottom = np.array([0.20, 0.30, 0.42])
    t = (y / h)[..., None]
    glass = glass_top * (1 - t) + glass_bottom * t
    streak = np.abs((x + y) - w * 0.8) < 7
    streak |= np.abs((x + y) - w * 1.05) < 3
    glass = np.where(streak[..., None], glass * 0.6 + 0.4, glass)
    frame_w, bar = 12, 6
    frame = (x < frame_w) | (x >= w - frame_w) | (y < frame_w) | (y >= h - frame_w)
    bars = (np.abs(x - w / 2) < bar / 2) | (np.abs(y - h / 2) < bar / 2)
    wood = np.array([0.93, 0.91, 0.84]) * (1.0 + 0.03 * _grain(rng, h, w))[..., None]
    out = np.where((frame | bars)[..., None], wood, glass)
    # a thin shadow where the glass meets the frame
    inner = (
        (np.abs(x - frame_w) < 1.5)
        | (np.abs(y - frame_w) < 1.5)
        | ((np.abs(x - w / 2 - bar / 2) < 1.5) & ~frame)
        | ((np.abs(y - h / 2 - bar / 2) < 1.5) & ~frame)
    )
    return np.where((inner & ~frame & ~bars)[..., None], out * 0.6, out)


def paint_stone(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    out = np.zeros((h, w, 3))
    mortar = np.array([0.30, 0.29, 0.27])
    out[:] = mortar
    y0 = 0
    while y0 < h:  # rows of stones (a few dozen, not per pixel)
        rh = int(rng.integers(22, 32))
        x0 = -int(rng.integers(0, 30))
        while x0 < w:
            sw = int(rng.integers(30, 62))
            grey = rng.uniform(0.42, 0.62)
            warm = rng.uniform(-0.04, 0.05)
            colour = np.array([grey + warm, grey, grey - warm])
            ys, ye = max(y0 + 2, 0), min(y0 + rh - 1, h)
            xs, xe = max(x0 + 2, 0), min(x0 + sw - 1, w)
            if ye > ys and xe > xs:
                yy, xx = np.mgrid[ys:ye, xs:xe]
                # rounded corners and a lit top-left edge
                cy, cx = (ys + ye) / 2, (xs + xe) / 2
                ry, rx = (ye - ys) / 2, (xe - xs) / 2
                d = ((yy - cy) / ry) ** 6 + ((xx - cx) / rx) ** 6
                shade = 1.0 + 0.18 * ((cy - yy) / ry + (cx - xx) / rx) / 2
                patch = colour * shade[..., None]
                inside = d < 1.0
                region = out[ys:ye, xs:xe]
                region[inside] = patch[inside]
            x0 += sw
        y0 += rh
    out *= (1.0 + 0.08 * _value_noise(rng, h, w, 5))[..., None]
    return out * (1.0 + 0.05 * _grain(rng, h, w)[..., None])


def paint_concrete(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    base = np.array([0.60, 0.59, 0.56])
    n = 0.06 * _value_noise(rng, h, w, 16) + 0.04 * _value_noise(rng, h, w, 4)
    out = base * (1.0 + n)[..., None]
    speck = rng.random((h, w)) < 0.02
    out = np.where(speck[..., None], out * 0.75, out)
    return out * (1.0 + 0.02 * _grain(rng, h, w)[..., None])


def paint_texture(seed: int = SEED) -> np.ndarray:
    """The 1024 x 1024 atlas as (h, w, 3) uint8, row 0 at the top."""
    rng = np.random.default_rng(seed)
    img = np.zeros((SIZE, SIZE, 3))
    for region, painter in (
        (BRICK, paint_bricks),
        (ROOF, paint_roof),
        (DOOR, paint_door),
        (WINDOW, paint_window),
        (WINDOW_SPARE, paint_window),
        (STONE, paint_stone),
        (CONCRETE, paint_concrete),
    ):
        x0, y0, x1, y1 = region
        img[y0:y1, x0:x1] = painter(rng, y1 - y0, x1 - x0)
    x0, y0, x1, y1 = WOOD
    img[y0:y1, x0:x1] = _wood_boards(rng, y1 - y0, x1 - x0, 28, False, np.array([0.40, 0.27, 0.16]))
    x0, y0, x1, y1 = SOOT
    soot = (
        np.array([0.10, 0.09, 0.085])
        * (1.0 + 0.3 * _value_noise(rng, y1 - y0, x1 - x0, 8))[..., None]
    )
    img[y0:y1, x0:x1] = soot
    return (np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


# --------------------------------------------------------------------------- geometry


def _uv(
    region: tuple[int, int, int, int], a: np.ndarray, b: np.ndarray, density: float = DENSITY
) -> np.ndarray:
    """Planar mapping at DENSITY: local (a right, b up) in units -> atlas UV.

    (0, 0) lands at the region's bottom-left corner (plus a 2-texel inset); raises if the
    face does not fit its region.
    """
    x0, y0, x1, y1 = region
    px = x0 + 2 + np.asarray(a) * density
    py = y1 - 2 - np.asarray(b) * density
    if px.min() < x0 - 1e-6 or px.max() > x1 + 1e-6 or py.min() < y0 - 1e-6 or py.max() > y1:
        raise ValueError(f"face of {np.ptp(a):.2f} x {np.ptp(b):.2f} units overflows {region}")
    return np.stack([px / SIZE, 1.0 - py / SIZE], axis=-1)


def _fit_uv(region: tuple[int, int, int, int], a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Stretch local coordinates over the whole region (doors, windows, sills)."""
    x0, y0, x1, y1 = region
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    ua = (a - a.min()) / max(np.ptp(a), 1e-12)
    vb = (b - b.min()) / max(np.ptp(b), 1e-12)
    px = x0 + 1 + ua * (x1 - x0 - 2)
    py = y1 - 1 - vb * (y1 - y0 - 2)
    return np.stack([px / SIZE, 1.0 - py / SIZE], axis=-1)


@dataclass
class Builder:
    """Accumulates flat-shaded, counter-clockwise polygons."""

    positions: list[np.ndarray] = field(default_factory=list)
    normals: list[np.ndarray] = field(default_factory=list)
    uvs: list[np.ndarray] = field(default_factory=list)
    faces: list[np.ndarray] = field(default_factory=list)
    count: int = 0

    def polygon(
        self, points, region, *, fit: bool = False, origin=None, density: float = DENSITY
    ) -> None:
        """A planar convex polygon, corners counter-clockwise seen from outside.

        UVs: planar in the polygon's own frame (a along its first edge, b perpendicular,
        in the plane), at DENSITY unless ``fit`` stretches it over the region. ``origin``
        shifts the local frame (so neighbouring faces continue the pattern).
        """
        p = np.asarray(points, dtype=np.float64)
        n = np.cross(p[1] - p[0], p[2] - p[0])
        n /= np.linalg.norm(n)
        # the frame: "up" is the world-up projected into the plane (or -Z on flat faces)
        up = np.array([0.0, 1.0, 0.0])
        if abs(n @ up) > 0.99:
            up = np.array([0.0, 0.0, -1.0]) if n[1] > 0 else np.array([0.0, 0.0, 1.0])
        b_axis = up - n * (n @ up)
        b_axis /= np.linalg.norm(b_axis)
        a_axis = np.cross(b_axis, n)  # right-handed: a x b = n
        rel = p - (p.min(axis=0) if origin is None else np.asarray(origin))
        a, b = rel @ a_axis, rel @ b_axis
        if fit:
            uv = _fit_uv(region, a, b)
        else:
            if origin is None:
                a, b = a - a.min(), b - b.min()
            uv = _uv(region, a, b, density)
        k = len(p)
        self.positions.append(p)
        self.normals.append(np.tile(n, (k, 1)))
        self.uvs.append(uv)
        fan = [(0, i, i + 1) for i in range(1, k - 1)]
        self.faces.append(np.array(fan) + self.count)
        self.count += k

    def box(self, lo, hi, region, *, skip=(), fit: bool = False, density: float = DENSITY) -> None:
        """An axis-aligned box; ``skip`` names faces to leave out (+x -x +y -y +z -z)."""
        x0, y0, z0 = lo
        x1, y1, z1 = hi
        faces = {
            "+x": [(x1, y0, z1), (x1, y0, z0), (x1, y1, z0), (x1, y1, z1)],
            "-x": [(x0, y0, z0), (x0, y0, z1), (x0, y1, z1), (x0, y1, z0)],
            "+y": [(x0, y1, z1), (x1, y1, z1), (x1, y1, z0), (x0, y1, z0)],
            "-y": [(x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)],
            "+z": [(x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)],
            "-z": [(x1, y0, z0), (x0, y0, z0), (x0, y1, z0), (x1, y1, z0)],
        }
        for name, quad in faces.items():
            if name not in skip:
                self.polygon(quad, region, fit=fit, density=density)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return (
            np.concatenate(self.positions),
            np.concatenate(self.normals),
            np.concatenate(self.uvs),
            np.concatenate(self.faces),
        )


def _window(bld: Builder, centre, normal_axis: str, width: float, height: float) -> None:
    """A framed window standing OFFSET off the wall, and a concrete sill under it."""
    cx, cy, cz = centre
    w2, h2 = width / 2, height / 2
    if normal_axis == "+z":
        quad = [
            (cx - w2, cy - h2, cz),
            (cx + w2, cy - h2, cz),
            (cx + w2, cy + h2, cz),
            (cx - w2, cy + h2, cz),
        ]
        sill_lo, sill_hi = (
            (cx - w2 - 0.04, cy - h2 - 0.05, cz - OFFSET),
            (cx + w2 + 0.04, cy - h2, cz + 0.06),
        )
    elif normal_axis == "-z":
        quad = [
            (cx + w2, cy - h2, cz),
            (cx - w2, cy - h2, cz),
            (cx - w2, cy + h2, cz),
            (cx + w2, cy + h2, cz),
        ]
        sill_lo, sill_hi = (
            (cx - w2 - 0.04, cy - h2 - 0.05, cz - 0.06),
            (cx + w2 + 0.04, cy - h2, cz + OFFSET),
        )
    elif normal_axis == "+x":
        quad = [
            (cx, cy - h2, cz + w2),
            (cx, cy - h2, cz - w2),
            (cx, cy + h2, cz - w2),
            (cx, cy + h2, cz + w2),
        ]
        sill_lo, sill_hi = (
            (cx - OFFSET, cy - h2 - 0.05, cz - w2 - 0.04),
            (cx + 0.06, cy - h2, cz + w2 + 0.04),
        )
    else:  # "-x"
        quad = [
            (cx, cy - h2, cz - w2),
            (cx, cy - h2, cz + w2),
            (cx, cy + h2, cz + w2),
            (cx, cy + h2, cz - w2),
        ]
        sill_lo, sill_hi = (
            (cx - 0.06, cy - h2 - 0.05, cz - w2 - 0.04),
            (cx + OFFSET, cy - h2, cz + w2 + 0.04),
        )
    bld.polygon(quad, WINDOW, fit=True)
    bld.box(sill_lo, sill_hi, CONCRETE, fit=True)


def build_house() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """positions (n, 3), normals (n, 3), uvs (n, 2), faces (m, 3) of the whole house."""
    bld = Builder()
    hx, hz = WIDTH / 2, DEPTH / 2

    # plinth: a slab a little wider than the walls
    bld.box(
        (-hx - 0.05, 0.0, -hz - 0.05),
        (hx + 0.05, PLINTH, hz + 0.05),
        CONCRETE,
        skip=("-y",),
        density=110.0,
    )

    # walls: front and back rectangles, gable ends as pentagons (brick at one density)
    y0 = PLINTH
    bld.polygon([(-hx, y0, hz), (hx, y0, hz), (hx, WALL_TOP, hz), (-hx, WALL_TOP, hz)], BRICK)
    bld.polygon([(hx, y0, -hz), (-hx, y0, -hz), (-hx, WALL_TOP, -hz), (hx, WALL_TOP, -hz)], BRICK)
    bld.polygon(
        [(hx, y0, hz), (hx, y0, -hz), (hx, WALL_TOP, -hz), (hx, RIDGE, 0.0), (hx, WALL_TOP, hz)],
        BRICK,
    )
    bld.polygon(
        [
            (-hx, y0, -hz),
            (-hx, y0, hz),
            (-hx, WALL_TOP, hz),
            (-hx, RIDGE, 0.0),
            (-hx, WALL_TOP, -hz),
        ],
        BRICK,
    )

    # roof: two slabs meeting at the ridge plane z = 0
    run, rise = hz, RISE
    slope_len = np.hypot(run, rise)
    dz, dy = run / slope_len, -rise / slope_len  # down the slope, front side
    nz, ny = -dy, dz  # slab normal (pointing up and out), front side
    x_lo, x_hi = -hx - GABLE_OVERHANG, hx + GABLE_OVERHANG
    for side in (1.0, -1.0):  # front (+z), back (-z)
        bottom_ridge = np.array([0.0, RIDGE])  # (z, y)
        bottom_eave = np.array([side * (run + EAVE_OVERHANG * dz), WALL_TOP + EAVE_OVERHANG * dy])
        top_eave = bottom_eave + ROOF_T * np.array([side * nz, ny])
        top_ridge = np.array([0.0, RIDGE + ROOF_T / ny])
        # corners (z, y) of the slab's cross-section, counter-clockwise seen from +x
        # for the front slab: bottom ridge, bottom eave, top eave, top ridge

        def at(x: float, zy: np.ndarray) -> tuple[float, float, float]:
            return (x, float(zy[1]), float(zy[0]))

        if side > 0:
            top = [at(x_lo, top_eave), at(x_hi, top_eave), at(x_hi, top_ridge), at(x_lo, top_ridge)]
            under = [
                at(x_lo, bottom_ridge),
                at(x_hi, bottom_ridge),
                at(x_hi, bottom_eave),
                at(x_lo, bottom_eave),
            ]
            fascia = [
                at(x_lo, bottom_eave),
                at(x_hi, bottom_eave),
                at(x_hi, top_eave),
                at(x_lo, top_eave),
            ]
            end_hi = [
                at(x_hi, bottom_ridge),
                at(x_hi, top_ridge),
                at(x_hi, top_eave),
                at(x_hi, bottom_eave),
            ]
            end_lo = [
                at(x_lo, bottom_ridge),
                at(x_lo, bottom_eave),
                at(x_lo, top_eave),
                at(x_lo, top_ridge),
            ]
        else:
            top = [at(x_hi, top_eave), at(x_lo, top_eave), at(x_lo, top_ridge), at(x_hi, top_ridge)]
            under = [
                at(x_hi, bottom_ridge),
                at(x_lo, bottom_ridge),
                at(x_lo, bottom_eave),
                at(x_hi, bottom_eave),
            ]
            fascia = [
                at(x_hi, bottom_eave),
                at(x_lo, bottom_eave),
                at(x_lo, top_eave),
                at(x_hi, top_eave),
            ]
            end_hi = [
                at(x_hi, bottom_ridge),
                at(x_hi, bottom_eave),
                at(x_hi, top_eave),
                at(x_hi, top_ridge),
            ]
            end_lo = [
                at(x_lo, bottom_ridge),
                at(x_lo, top_ridge),
                at(x_lo, top_eave),
                at(x_lo, bottom_eave),
            ]
        bld.polygon(top, ROOF)
        bld.polygon(under, WOOD, density=105.0)
        bld.polygon(fascia, WOOD, fit=True)
        bld.polygon(end_hi, WOOD, fit=True)
        bld.polygon(end_lo, WOOD, fit=True)

    # ridge cap: a diamond-section beam sitting on the ridge (its two upper faces + ends)
    cap_y = RIDGE + ROOF_T / ny
    c = 0.055
    for side in (1.0, -1.0):
        low = (cap_y - c * 0.35, side * c)
        high = (cap_y + c, 0.0)
        quad = [
            (x_lo, low[0], low[1]),
            (x_hi, low[0], low[1]),
            (x_hi, high[0], high[1]),
            (x_lo, high[0], high[1]),
        ]
        if side < 0:
            quad = [quad[1], quad[0], quad[3], quad[2]]
        bld.polygon(quad, ROOF, fit=True)
    for x, sgn in ((x_hi, 1.0), (x_lo, -1.0)):
        tri = [(x, cap_y - c * 0.35, c), (x, cap_y - c * 0.35, -c), (x, cap_y + c, 0.0)]
        if sgn < 0:
            tri = [tri[1], tri[0], tri[2]]
        bld.polygon(tri, WOOD, fit=True)

    # chimney on the back slope, towards +x; its foot hidden inside the roof
    cx0, cx1, cz0, cz1 = 0.42, 0.70, -0.52, -0.24
    foot, top_y = WALL_TOP + 0.2, RIDGE + 0.42
    bld.box((cx0, foot, cz0), (cx1, top_y, cz1), STONE, skip=("-y", "+y"))
    # cap slab and the dark flue
    bld.box(
        (cx0 - 0.03, top_y, cz0 - 0.03),
        (cx1 + 0.03, top_y + 0.05, cz1 + 0.03),
        CONCRETE,
        skip=("-y",),
        fit=True,
    )
    bld.polygon(
        [(cx0 + 0.05, top_y + 0.0501, cz1 - 0.05), (cx1 - 0.05, top_y + 0.0501, cz1 - 0.05),
         (cx1 - 0.05, top_y + 0.0501, cz0 + 0.05), (cx0 + 0.05, top_y + 0.0501, cz0 + 0.05)],
        SOOT, fit=True,
    )  # fmt: skip

    # door, centred on the front, with a step
    dw, dh = 0.38, 0.70
    z = hz + OFFSET
    bld.polygon(
        [(-dw / 2, y0, z), (dw / 2, y0, z), (dw / 2, y0 + dh, z), (-dw / 2, y0 + dh, z)],
        DOOR,
        fit=True,
    )
    bld.box(
        (-dw / 2 - 0.08, 0.0, hz + 0.05),
        (dw / 2 + 0.08, PLINTH * 0.6, hz + 0.28),
        CONCRETE,
        skip=("-y", "-z"),
        fit=True,
    )

    # windows: two each side of the door, two at the back, one in each gable wall
    wy = y0 + 0.62
    for x in (-0.62, 0.62):
        _window(bld, (x, wy, hz + OFFSET), "+z", 0.36, 0.40)
        _window(bld, (x, wy, -hz - OFFSET), "-z", 0.36, 0.40)
    _window(bld, (hx + OFFSET, wy, 0.0), "+x", 0.36, 0.40)
    _window(bld, (-hx - OFFSET, wy, 0.0), "-x", 0.36, 0.40)
    _window(bld, (hx + OFFSET, WALL_TOP + 0.3, 0.0), "+x", 0.22, 0.22)
    _window(bld, (-hx - OFFSET, WALL_TOP + 0.3, 0.0), "-x", 0.22, 0.22)
    positions, normals, uvs, faces = bld.arrays()
    # centre the footprint (the door step makes it deeper at the front)
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    positions = positions - [(lo[0] + hi[0]) / 2, 0.0, (lo[2] + hi[2]) / 2]
    return positions, normals, uvs, faces


# --------------------------------------------------------------------------- output


def _dedupe(a: np.ndarray, decimals: int) -> tuple[np.ndarray, np.ndarray]:
    """Unique rows after rounding, and each input row's index into them."""
    r = np.round(a, decimals) + 0.0  # + 0.0 turns -0.0 into 0.0
    unique, inverse = np.unique(r, axis=0, return_inverse=True)
    return unique, inverse.reshape(-1)


def obj_text(positions, normals, uvs, faces) -> str:
    v, vi = _dedupe(positions, 5)
    vn, ni = _dedupe(normals, 5)
    vt, ti = _dedupe(uvs, 6)
    lines = [
        "# Baker-style house, generated by scripts/make_baker_house.py (do not edit)",
        "mtllib house.mtl",
        "o house",
    ]
    lines += [f"v {x:.5f} {y:.5f} {z:.5f}" for x, y, z in v]
    lines += [f"vt {s:.6f} {t:.6f}" for s, t in vt]
    lines += [f"vn {x:.5f} {y:.5f} {z:.5f}" for x, y, z in vn]
    lines += ["usemtl house", "s off"]
    for tri in faces:
        lines.append("f " + " ".join(f"{vi[k] + 1}/{ti[k] + 1}/{ni[k] + 1}" for k in tri))
    return "\n".join(lines) + "\n"


MTL = """# Baker-style house material, generated by scripts/make_baker_house.py
newmtl house
Ka 1.000 1.000 1.000
Kd 1.000 1.000 1.000
Ks 0.100 0.100 0.100
Ns 16.0
d 1.0
illum 2
map_Kd house_diffuse.png
"""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    root = Path(__file__).resolve().parent.parent
    parser.add_argument("--out", type=Path, default=root / "projects" / "baker_house")
    args = parser.parse_args(argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    positions, normals, uvs, faces = build_house()
    (out / "house.obj").write_text(obj_text(positions, normals, uvs, faces))
    (out / "house.mtl").write_text(MTL)
    Image.fromarray(paint_texture(), "RGB").save(out / "house_diffuse.png", optimize=True)
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    print(
        f"wrote {out}/house.obj ({len(faces)} triangles, bounds {np.round(lo, 3)} .. "
        f"{np.round(hi, 3)}), house.mtl, house_diffuse.png ({SIZE}x{SIZE})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
