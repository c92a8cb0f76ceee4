"""`shaderbench watch`: the headless hot-reload loop, as a user runs it (a subprocess)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

pytestmark = pytest.mark.gl


def start_watch(project: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "shaderbench",
            "watch",
            str(project),
            "-o",
            str(out),
            "--size",
            "32x32",
            *extra,
        ],
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for(predicate, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError("timed out")


def centre(path: Path) -> tuple[int, ...]:
    return tuple(np.asarray(Image.open(path))[16, 16, :3].tolist())


def test_watch_rerenders_on_save_and_reports_errors(project, tmp_path):
    out = tmp_path / "out"
    proc = start_watch(project, out, "--views", "N", "--count", "1")
    try:
        wait_for(lambda: (out / "final.png").exists() and (out / "N.png").exists())
        first = centre(out / "final.png")
        frag = project / "phong.frag"
        good = frag.read_text()
        # a broken save: reported, nothing rewritten
        frag.write_text(good.replace("vec3 R = reflect(L, N);", "vec3 R = reflect(L, N) +;"))
        time.sleep(1.0)
        assert centre(out / "final.png") == first
        # a good save (atomic): re-rendered, and --count 1 ends the loop
        tmp = project / ".phong.frag.tmp"
        tmp.write_text(
            good.replace("frag_color = vec4(color, 1.0);", "frag_color = vec4(0.0, 1.0, 0.0, 1.0);")
        )
        os.replace(tmp, frag)
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    err = proc.stderr.read()
    assert "phong.frag:" in err and "error:" in err and "last good image stays" in err
    assert centre(out / "final.png") == (0, 255, 0)


def test_watch_stops_cleanly_on_ctrl_c(project, tmp_path):
    out = tmp_path / "out"
    proc = start_watch(project, out)
    try:
        wait_for(lambda: (out / "final.png").exists())
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    err = proc.stderr.read()
    assert "stopped" in err and "Traceback" not in err
