"""Environment map files: the Radiance RGBE reader (round trip, orientation, bad files) and the shared maps."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from inei.errors import InputError
from inei.io.envmap import read_envmap, read_radiance_hdr
from tests.paths import ASSETS


def test_real_envmaps_load():
    garden = read_envmap(ASSETS / "gltf-render-fidelity/public/env_maps/chinese_garden_1k.hdr")
    museum = read_envmap(ASSETS / "mitsuba-data/common/textures/museum.exr")
    assert garden.shape == (512, 1024, 3) and garden.dtype == np.float32
    assert museum.shape[2] == 3 and np.all(museum >= 0)
    assert garden.max() > 1000   # the sun is there


# --- the Radiance reader ---------------------------------------------------------------------

def _rgbe(pixels: np.ndarray) -> np.ndarray:
    """float RGB (H, W, 3) to RGBE bytes (Ward's float2rgbe)."""
    peak = pixels.max(axis=-1)
    mantissa, exponent = np.frexp(peak)
    scale = np.where(peak > 1e-32, mantissa * 256.0 / np.where(peak > 0, peak, 1), 0.0)
    out = np.zeros(pixels.shape[:-1] + (4,), np.uint8)
    out[..., :3] = np.clip(pixels * scale[..., None], 0, 255).astype(np.uint8)
    out[..., 3] = np.where(peak > 1e-32, exponent + 128, 0)
    return out


def _rle_channel(values: np.ndarray) -> bytes:
    """New-style run-length encoding of one channel of a scanline."""
    out = bytearray()
    i = 0
    while i < len(values):
        run = 1
        while i + run < len(values) and values[i + run] == values[i] and run < 127:
            run += 1
        if run >= 3:
            out += bytes([128 + run, values[i]])
            i += run
            continue
        start = i
        while i < len(values) and i - start < 128 and not (
                i + 2 < len(values) and values[i] == values[i + 1] == values[i + 2]):
            i += 1
        out += bytes([i - start]) + bytes(values[start:i])
    return bytes(out)


def write_hdr(path: Path, pixels: np.ndarray, rle: bool, orientation: str = "-Y") -> np.ndarray:
    rgbe = _rgbe(pixels)
    height, width = pixels.shape[:2]
    rows = rgbe if orientation == "-Y" else rgbe[::-1]
    body = bytearray()
    for row in rows:
        if rle:
            body += bytes([2, 2, width >> 8, width & 0xFF])
            for c in range(4):
                body += _rle_channel(row[:, c])
        else:
            body += row.tobytes()
    header = f"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\nEXPOSURE=1.0\n\n{orientation} {height} +X {width}\n".encode()
    path.write_bytes(header + bytes(body))
    exponent = rgbe[..., 3].astype(int)
    return np.where(exponent[..., None] > 0, rgbe[..., :3] * np.ldexp(1.0, exponent - 136)[..., None], 0.0)


@pytest.mark.parametrize("rle", [False, True])
@pytest.mark.parametrize("orientation", ["-Y", "+Y"])
def test_radiance_reader_round_trip(tmp_path, rle, orientation):
    rng = np.random.default_rng(7)
    pixels = (rng.random((6, 40, 3)) ** 4 * 50).astype(np.float32)
    pixels[:, 10:30] = pixels[:, 10:11]       # runs for the encoder
    pixels[2, 5] = 0.0
    expected = write_hdr(tmp_path / "map.hdr", pixels, rle, orientation)
    image = read_radiance_hdr(tmp_path / "map.hdr")
    np.testing.assert_allclose(image, expected, rtol=1e-6)
    # RGBE keeps 8 bits of mantissa relative to each pixel's brightest channel
    assert np.all(np.abs(image - pixels) <= pixels.max(axis=-1, keepdims=True) / 128 + 1e-30)


def test_radiance_reader_rejects_bad_files(tmp_path):
    good = tmp_path / "good.hdr"
    write_hdr(good, np.ones((4, 16, 3), np.float32), rle=True)
    data = good.read_bytes()
    cases = {
        "no_signature.hdr": b"P6\n" + data,
        "truncated.hdr": data[:-10],
        "xyze.hdr": data.replace(b"32-bit_rle_rgbe", b"32-bit_rle_xyze"),
        "no_blank_line.hdr": b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n",
        "transposed.hdr": data.replace(b"-Y 4 +X 16", b"+X 16 -Y 4"),
    }
    for name, content in cases.items():
        (tmp_path / name).write_bytes(content)
        with pytest.raises(InputError) as error:
            read_radiance_hdr(tmp_path / name)
        assert name in str(error.value)
    with pytest.raises(InputError):
        read_envmap(tmp_path / "missing.hdr")


# --- hostile headers -------------------------------------------------------------------------

HEADER = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n"


def test_a_header_promising_3e10_floats_is_refused_before_allocating(tmp_path):
    path = tmp_path / "bomb.hdr"
    path.write_bytes(HEADER + b"-Y 100000 +X 100000\n" + b"\x02\x02" * 10)
    with pytest.raises(InputError) as info:
        read_radiance_hdr(path)
    assert "truncated" in info.value.problem and "100000 x 100000" in info.value.problem


def test_a_large_map_past_the_memory_budget_is_refused(tmp_path):
    from inei.budget import memory_limit

    path = tmp_path / "large.hdr"
    path.write_bytes(HEADER + b"-Y 64 +X 64\n" + bytes([128, 128, 128, 129]) * 64 * 64)
    assert read_radiance_hdr(path).shape == (64, 64, 3)
    with memory_limit(64 * 64 * 10), pytest.raises(InputError, match="64 x 64 environment map would take"):
        read_radiance_hdr(path)


@pytest.mark.parametrize("line", [b"-Y " + b"9" * 5000 + b" +X 4", b"-Y 2 +X -4", b"+X 2 +Y 2 " + b"s" * 100])
def test_bad_resolution_lines_give_one_short_line(tmp_path, line):
    path = tmp_path / "bad.hdr"
    path.write_bytes(HEADER + line + b"\n" + b"\0" * 64)
    with pytest.raises(InputError) as info:
        read_radiance_hdr(path)
    assert "resolution line" in info.value.problem and len(info.value.problem) < 100


def test_a_fifo_map_is_refused(tmp_path):
    import os

    fifo = tmp_path / "sky.hdr"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="not a regular file"):
        read_envmap(fifo)
