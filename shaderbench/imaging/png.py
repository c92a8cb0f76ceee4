"""PNG encoding with a choice of speed or size (zlib; Pillow for the small files).

Pillow chooses a filter per row (adaptive filtering), which makes small files but costs
most of the time at the fast zlib levels (~11 ms for a 512x512 RGBA image at level 1 on
a 2-core machine). For levels 0 to 3 :func:`encode_png` writes unfiltered rows through zlib
itself (~4 ms, and at level 1 a file no larger than Pillow's); levels 4 to 9 go through
Pillow's adaptive filters at that zlib level, for the smallest files.

A large image at a fast level is deflated in pieces on several threads (zlib lets other
threads run while it compresses), as pigz does: each piece is a raw deflate stream ended
by a sync flush (byte aligned, not final), the last one finished, and the pieces joined
under one zlib header and the Adler-32 of the whole, so the result is one ordinary zlib
stream any PNG reader decodes. Each piece starts with an empty window, which costs a few
hundred bytes per piece (~0.5 % at 512x512).
"""

from __future__ import annotations

import io
import os
import struct
import threading
import zlib
from concurrent.futures import ThreadPoolExecutor

import numpy as np

__all__ = ["DEFAULT_LEVEL", "FAST_LEVELS", "deflate", "encode_png"]

#: The level ``watch`` and ``render`` write at unless told: fast.
DEFAULT_LEVEL = 1
#: Levels written unfiltered (fast); the others use Pillow's adaptive filters (small).
FAST_LEVELS = range(0, 4)

#: Below this many bytes of rows one thread deflates them (a thread's start costs more).
PARALLEL_MIN_BYTES = 256 * 1024
_MAX_THREADS = 4

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_COLOR_TYPES = {1: 0, 3: 2, 4: 6}  # channels -> PNG colour type (grey, RGB, RGBA)


def _chunk(kind: bytes, data: bytes) -> bytes:
    crc = zlib.crc32(kind + data) & 0xFFFFFFFF
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)


def encode_png(pixels: np.ndarray, level: int = DEFAULT_LEVEL) -> bytes:
    """The PNG file of ``pixels``: (H, W, 4), (H, W, 3) or (H, W) uint8, top row first.

    ``level`` is zlib's compression level, 0 (none) to 9 (smallest); see the module's
    docstring for which encoder each uses. Raises ValueError for another shape or level.
    """
    if not (isinstance(level, int) and 0 <= level <= 9):
        raise ValueError(f"PNG compression level must be 0 to 9, not {level!r}")
    arr = np.ascontiguousarray(pixels, dtype=np.uint8)
    if arr.ndim == 2:
        arr = arr[..., None]
    if arr.ndim != 3 or arr.shape[2] not in _COLOR_TYPES or 0 in arr.shape[:2]:
        raise ValueError(f"expected (H, W, 4), (H, W, 3) or (H, W) pixels, got {pixels.shape}")
    h, w, c = arr.shape
    if level not in FAST_LEVELS:
        from PIL import Image

        buf = io.BytesIO()
        mode = {1: "L", 3: "RGB", 4: "RGBA"}[c]
        Image.fromarray(arr[..., 0] if c == 1 else arr, mode).save(
            buf, format="PNG", compress_level=level
        )
        return buf.getvalue()
    rows = np.empty((h, w * c + 1), dtype=np.uint8)
    rows[:, 0] = 0  # filter type None for every row
    rows[:, 1:] = arr.reshape(h, w * c)
    header = struct.pack(">IIBBBBB", w, h, 8, _COLOR_TYPES[c], 0, 0, 0)
    return b"".join(
        (
            _SIGNATURE,
            _chunk(b"IHDR", header),
            _chunk(b"IDAT", deflate(memoryview(rows.reshape(-1)), level)),
            _chunk(b"IEND", b""),
        )
    )


_pool: ThreadPoolExecutor | None = None
_pool_lock = threading.Lock()


def _forget_pool() -> None:
    """In a forked child the pool's threads are gone: a new pool is made on first use."""
    global _pool
    _pool = None


if hasattr(os, "register_at_fork"):  # POSIX
    os.register_at_fork(after_in_child=_forget_pool)


def _threads() -> int:
    return max(1, min(_MAX_THREADS, os.cpu_count() or 1))


def _executor() -> ThreadPoolExecutor:
    global _pool
    with _pool_lock:
        if _pool is None:
            _pool = ThreadPoolExecutor(_threads(), thread_name_prefix="shaderbench-png")
        return _pool


def _zlib_header(level: int) -> bytes:
    """The two bytes zlib.compress starts with at ``level`` (32 KiB window, deflate)."""
    cmf = 0x78
    flevel = 0 if level < 2 else 1 if level < 6 else 2 if level == 6 else 3
    flg = flevel << 6
    flg += (31 - (cmf * 256 + flg) % 31) % 31
    return bytes((cmf, flg))


def deflate(data: memoryview | bytes, level: int, pieces: int | None = None) -> bytes:
    """``data`` as one zlib stream at ``level``: ``zlib.compress``'s result for small data,
    else deflated in ``pieces`` (default: one per core, at most 4) on threads and joined
    (see the module's docstring). Any zlib reader decodes either."""
    view = memoryview(data).cast("B")
    n = _threads() if pieces is None else max(1, int(pieces))
    if n == 1 or len(view) < PARALLEL_MIN_BYTES:
        return zlib.compress(view, level)
    step = -(-len(view) // n)
    parts = [view[i : i + step] for i in range(0, len(view), step)]
    last = len(parts) - 1

    def piece(i: int) -> bytes:
        raw = zlib.compressobj(level, zlib.DEFLATED, -zlib.MAX_WBITS)
        end = zlib.Z_FINISH if i == last else zlib.Z_SYNC_FLUSH
        return raw.compress(parts[i]) + raw.flush(end)

    body = list(_executor().map(piece, range(len(parts))))
    return b"".join([_zlib_header(level), *body, struct.pack(">I", zlib.adler32(view))])
