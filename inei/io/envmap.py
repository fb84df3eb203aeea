"""Environment map files: Radiance RGBE (.hdr, .pic) and OpenEXR (.exr) as linear float RGB.

The Radiance picture format (Ward, "Real Pixels", Graphics Gems II, 1991; the Radiance
file format reference) is a text header, a blank line, a resolution line and scanlines:

* header lines start with ``#?RADIANCE`` (or ``#?RGBE``); ``FORMAT=32-bit_rle_rgbe`` is
  the only format read (``32-bit_rle_xyze`` is refused); ``EXPOSURE=`` is ignored, as
  Mitsuba and stb_image do;
* the resolution line ``-Y H +X W`` (standard: rows top to bottom) or ``+Y H +X W``
  (bottom to top); column-major orientations are refused;
* every scanline is either flat (4 bytes R, G, B, E per pixel) or new-style run-length
  encoded: the bytes ``2 2 hi lo`` (hi·256 + lo = W), then each of the four channels in
  turn as runs: a count c > 128 repeats the next byte c − 128 times, c ≤ 128 copies c
  literal bytes.

A pixel is (R, G, B) · 2^(E − 136) (mantissas m/256 · 2^(E−128)), 0 when E = 0.
EXR files go through :func:`inei.io.images.read_image` (the OpenEXR package).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numba import njit

from ..budget import require
from ..errors import InputError
from .inputs import quoted, read_input_bytes

RADIANCE_SIGNATURES = (b"#?RADIANCE", b"#?RGBE")
RGBE_FORMAT = b"32-bit_rle_rgbe"
RGBE_EXPONENT_BIAS = 136            # 128 for the exponent, 8 for the mantissa's 8 bits
RLE_MIN_WIDTH, RLE_MAX_WIDTH = 8, 0x7FFF
RLE_RUN_FLAG = 128
MAX_HEADER_BYTES = 64 * 1024
MAX_RESOLUTION_DIGITS = 9
DECODED_BYTES_PER_PIXEL = 4 + 4 + 24 + 8 + 12  # RGBE bytes, exponent, float64 RGB and factor, float32 RGB

# Error codes of the scanline decoder
DECODE_OK = 0
DECODE_TRUNCATED = 1
DECODE_BAD_RUN = 2
DECODE_WIDTH_MISMATCH = 3


@njit(cache=True)
def _decode_scanlines(data, start, width, height, out):
    """Decode ``height`` scanlines of RGBE bytes from ``data[start:]`` into ``out`` (H, W, 4) uint8."""
    pos = start
    size = data.shape[0]
    for y in range(height):
        if pos + 4 > size:
            return DECODE_TRUNCATED
        new_rle = (RLE_MIN_WIDTH <= width <= RLE_MAX_WIDTH and data[pos] == 2 and data[pos + 1] == 2
                   and (data[pos + 2] & 0x80) == 0)
        if not new_rle:
            # Flat scanline: 4 bytes per pixel
            if pos + 4 * width > size:
                return DECODE_TRUNCATED
            for x in range(width):
                for c in range(4):
                    out[y, x, c] = data[pos + 4 * x + c]
            pos += 4 * width
            continue
        if (int(data[pos + 2]) << 8 | int(data[pos + 3])) != width:
            return DECODE_WIDTH_MISMATCH
        pos += 4
        for c in range(4):
            x = 0
            while x < width:
                if pos >= size:
                    return DECODE_TRUNCATED
                count = int(data[pos])
                pos += 1
                if count > RLE_RUN_FLAG:
                    count -= RLE_RUN_FLAG
                    if count == 0 or x + count > width or pos >= size:
                        return DECODE_BAD_RUN
                    value = data[pos]
                    pos += 1
                    for k in range(count):
                        out[y, x + k, c] = value
                else:
                    if count == 0 or x + count > width or pos + count > size:
                        return DECODE_BAD_RUN
                    for k in range(count):
                        out[y, x + k, c] = data[pos + k]
                    pos += count
                x += count
    return DECODE_OK


def rgbe_to_float(rgbe: np.ndarray) -> np.ndarray:
    """(…, 4) uint8 RGBE to (…, 3) float32 linear RGB: m · 2^(E − 136), 0 where E = 0."""
    exponent = rgbe[..., 3].astype(np.int32)
    factor = np.where(exponent > 0, np.ldexp(1.0, exponent - RGBE_EXPONENT_BIAS), 0.0)
    return (rgbe[..., :3].astype(np.float64) * factor[..., None]).astype(np.float32)


def read_radiance_hdr(path: str | os.PathLike) -> np.ndarray:
    """Read a Radiance RGBE picture as float32 (H, W, 3), row 0 at the top.

    Raises
    ------
    InputError
        ``(path, "image", problem)`` for a missing, truncated or malformed file.
    """
    path = Path(path)
    data = read_input_bytes(path, "image")
    if not data.startswith(RADIANCE_SIGNATURES):
        raise InputError(path, "image", "not a Radiance HDR file (no #?RADIANCE signature)")
    # Header: lines up to the first empty one
    header_end = data.find(b"\n\n", 0, MAX_HEADER_BYTES)
    if header_end < 0:
        raise InputError(path, "image", "Radiance header does not end (no blank line)")
    for line in data[:header_end].split(b"\n")[1:]:
        if line.startswith(b"FORMAT="):
            value = line[len(b"FORMAT="):].strip()
            if value != RGBE_FORMAT:
                raise InputError(path, "image", f"unsupported Radiance format {quoted(value.decode(errors='replace'))}")
    resolution_end = data.find(b"\n", header_end + 2)
    if resolution_end < 0:
        raise InputError(path, "image", "missing resolution line")
    tokens = data[header_end + 2:resolution_end].split()
    if len(tokens) != 4 or tokens[0] not in (b"-Y", b"+Y") or tokens[2] != b"+X":
        raise InputError(path, "image", "unsupported resolution line (expected -Y H +X W or +Y H +X W)")
    if not all(token.isdigit() and len(token) <= MAX_RESOLUTION_DIGITS for token in (tokens[1], tokens[3])):
        raise InputError(path, "image", "malformed resolution line")
    height, width = int(tokens[1]), int(tokens[3])
    if width < 1 or height < 1:
        raise InputError(path, "image", f"empty image ({width}x{height})")
    # a flat scanline takes 4 bytes a pixel; an encoded one its 4-byte start and 2 bytes a run
    least = height * min(4 * width, 4 + 4 * 2 * -(-width // (RLE_RUN_FLAG - 1)))
    if least > len(data) - resolution_end - 1:
        raise InputError(path, "image", f"corrupt Radiance HDR: file is truncated ({width} x {height} pixels "
                                        f"cannot fit in {len(data) - resolution_end - 1} bytes)")
    require(width * height * DECODED_BYTES_PER_PIXEL, f"a {width} x {height} environment map", path, "image")
    rgbe = np.zeros((height, width, 4), np.uint8)
    status = _decode_scanlines(np.frombuffer(data, np.uint8), resolution_end + 1, width, height, rgbe)
    if status != DECODE_OK:
        problem = {DECODE_TRUNCATED: "file is truncated", DECODE_BAD_RUN: "corrupt run-length data",
                   DECODE_WIDTH_MISMATCH: "scanline width does not match the header"}[status]
        raise InputError(path, "image", f"corrupt Radiance HDR: {problem}")
    image = rgbe_to_float(rgbe)
    if tokens[0] == b"+Y":
        image = image[::-1]
    return np.ascontiguousarray(image)


ENVMAP_READERS = {".hdr": read_radiance_hdr, ".pic": read_radiance_hdr}
"""Lower-case suffix -> reader; anything else goes to :func:`inei.io.images.read_image`."""


def read_envmap(path: str | os.PathLike) -> np.ndarray:
    """An equirectangular environment map as float32 (H, W, 3) linear RGB.

    Raises
    ------
    InputError
        Missing or unreadable file, unknown format, negative or non-finite values.
    """
    from .images import read_image

    path = Path(path)
    reader = ENVMAP_READERS.get(path.suffix.lower(), read_image)
    image = np.asarray(reader(path), dtype=np.float32)
    if image.ndim != 3 or image.shape[2] != 3 or image.shape[0] < 2 or image.shape[1] < 2:
        raise InputError(path, "image", f"an environment map needs at least 2x2 RGB pixels, got shape {image.shape}")
    if not np.all(np.isfinite(image)):
        raise InputError(path, "image", "environment map has non-finite values")
    if np.any(image < 0):
        raise InputError(path, "image", "environment map has negative values")
    return image
