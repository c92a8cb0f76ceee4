"""The PNG encoder: every level decodes to the same pixels, with Pillow as the reader."""

from __future__ import annotations

import io
import zlib

import numpy as np
import pytest
from PIL import Image

from shaderbench.imaging.png import PARALLEL_MIN_BYTES, deflate, encode_png


@pytest.mark.parametrize("level", [0, 1, 3, 4, 6, 9])
@pytest.mark.parametrize("channels", [4, 3, 0])
def test_round_trip(rng, level, channels):
    shape = (37, 53, channels) if channels else (37, 53)
    pixels = rng.integers(0, 256, shape, dtype=np.uint8)
    pixels[:10] = 7  # something to compress
    data = encode_png(pixels, level)
    assert data.startswith(b"\x89PNG\r\n\x1a\n")
    with Image.open(io.BytesIO(data)) as im:
        im.load()
        assert im.size == (53, 37)
        assert im.mode == {4: "RGBA", 3: "RGB", 0: "L"}[channels]
        np.testing.assert_array_equal(np.asarray(im), pixels)


def test_fast_level_is_not_larger_than_no_compression(rng):
    pixels = np.zeros((64, 64, 4), np.uint8)
    pixels[..., 0] = np.arange(64, dtype=np.uint8)
    assert len(encode_png(pixels, 1)) < len(encode_png(pixels, 0)) / 4
    assert len(encode_png(pixels, 9)) <= len(encode_png(pixels, 1))


@pytest.mark.parametrize("level", [-1, 10, 1.5, "1"])
def test_bad_level(level):
    with pytest.raises(ValueError, match="level must be 0 to 9"):
        encode_png(np.zeros((2, 2, 4), np.uint8), level)


@pytest.mark.parametrize("shape", [(2, 2, 2), (0, 4, 4), (2, 2, 4, 1)])
def test_bad_shape(shape):
    with pytest.raises(ValueError, match="expected"):
        encode_png(np.zeros(shape, np.uint8))


@pytest.mark.parametrize("level", [0, 1, 2, 3, 6, 9])
@pytest.mark.parametrize("pieces", [1, 2, 3, 4])
def test_deflate_in_pieces_is_one_zlib_stream(rng, level, pieces):
    data = rng.integers(0, 256, PARALLEL_MIN_BYTES + 12345, dtype=np.uint8).tobytes()
    data = data[:100_000] + bytes(len(data) - 100_000)  # a compressible tail too
    stream = deflate(data, level, pieces)
    assert stream[:2] == zlib.compress(b"", level)[:2]  # the header zlib itself writes
    assert zlib.decompress(stream) == data
    whole = zlib.decompressobj()
    assert whole.decompress(stream) == data and whole.eof and not whole.unused_data


def test_large_image_deflated_in_pieces_decodes_in_pillow(rng):
    pixels = rng.integers(0, 256, (300, 512, 4), dtype=np.uint8)
    pixels[100:] = (20, 20, 26, 255)
    data = encode_png(pixels, 1)
    with Image.open(io.BytesIO(data)) as im:
        np.testing.assert_array_equal(np.asarray(im), pixels)
    assert len(data) < len(encode_png(pixels, 0))  # the flat part compressed


def test_small_data_is_zlibs_own_result():
    data = bytes(range(256)) * 100
    assert deflate(data, 1, 4) == zlib.compress(data, 1)


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="POSIX fork")
def test_deflate_in_pieces_works_in_a_forked_child(rng):
    import os

    data = rng.integers(0, 4, PARALLEL_MIN_BYTES * 2, dtype=np.uint8).tobytes()
    assert zlib.decompress(deflate(data, 1, 2)) == data  # the parent's pool exists now
    pid = os.fork()
    if pid == 0:  # the child: its copy of the pool has no threads
        ok = zlib.decompress(deflate(data, 1, 2)) == data
        os._exit(0 if ok else 1)
    import signal
    import time

    deadline = time.monotonic() + 30.0  # a pool without threads waits forever: fail instead
    while (done := os.waitpid(pid, os.WNOHANG))[0] == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    if done[0] == 0:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        pytest.fail("deflate hung in a forked child")
    assert os.WIFEXITED(done[1]) and os.WEXITSTATUS(done[1]) == 0
