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
