"""File work of the editor: atomic saves, reading what is on disk, "save as a copy" names.

Pure Python (no imgui, no GL), so it is testable without a display.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path

__all__ = ["copy_path", "read_disk_text", "write_atomic"]


def read_disk_text(path: Path) -> str | None:
    """The file's text exactly as stored (line endings kept), or None when it is missing.

    Undecodable bytes are replaced rather than raising: the editor shows what it can and the
    compiler reports the rest.
    """
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        return None
    return data.decode("utf-8", errors="replace").removeprefix("\ufeff")


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file in the same folder.

    The temporary file is flushed and fsynced, gets the target's permission bits, and then
    replaces the target with :func:`os.replace`, so a reader (the file watcher, another
    editor, the compiler) sees the old content or the new one, never a half-written file.
    A symlinked target is written through (the link stays a link). Raises ``OSError`` with
    the path in its message when the folder is not writable.
    """
    target = Path(os.path.realpath(path))
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write {target}: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(text.encode("utf-8"))
            f.flush()
            os.fsync(f.fileno())
        with contextlib.suppress(OSError):
            os.chmod(tmp, stat.S_IMODE(target.stat().st_mode))
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def copy_path(path: Path, tag: str = "mine") -> Path:
    """A free name next to ``path`` for a copy: ``phong.frag`` -> ``phong.mine.frag``.

    Adds ``.2``, ``.3``, ... (``phong.mine.2.frag``) until the name is unused, so an earlier
    copy is never overwritten.
    """
    path = Path(path)
    stem, suffix = path.stem, path.suffix
    candidate = path.with_name(f"{stem}.{tag}{suffix}")
    n = 2
    while candidate.exists():
        candidate = path.with_name(f"{stem}.{tag}.{n}{suffix}")
        n += 1
    return candidate
